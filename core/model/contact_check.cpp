#include "core/model/contact_check.hpp"

#include <algorithm>
#include <sstream>
#include <utility>

#include "core/geom/intersection.hpp"
#include "core/geom/quaternion.hpp"
#include "core/model/broad_phase.hpp"
#include "core/model/errors.hpp"

namespace qusi::model {

namespace {

using PairKey = std::pair<int, int>;

// Overlap area of e_j's outline (rotated into e_i's frame by r) with e_i's, as the collision law
// measures it (contact/collision.cpp: separating axes, then the clipped polygon); 0 when the
// interiors are disjoint.
double overlap_area(const Element& ei, const Element& ej, const Mat3& r, double radius,
                    std::vector<Vec2>& outline, geom::Intersection& scratch) {
  outline.resize(ej.vertices_m.size());
  for (std::size_t k = 0; k < ej.vertices_m.size(); ++k) {
    outline[k] = project_into_plane(r, radius, ej.vertices_m[k]);
  }
  if (geom::separated(ei.outline(), outline)) return 0.0;
  geom::intersect_convex(ei.outline(), outline, scratch);
  return scratch.overlaps() ? scratch.area_m2 : 0.0;
}

}  // namespace

std::vector<ContactViolation> check_contacts(const World& world, double t, const Vector& y) {
  const int n = world.size();
  const double radius = world.params().planet.radius_m;
  std::vector<PairKey> covered;
  covered.reserve(world.bonds().size() + world.collisions().size());
  for (const BondContact& b : world.bonds()) covered.emplace_back(b.i, b.j);
  for (const CollisionContact& c : world.collisions()) covered.emplace_back(c.i, c.j);
  std::sort(covered.begin(), covered.end());

  std::vector<Mat3> frame(n);
  for (int e = 0; e < n; ++e) frame[e] = world.attitude(e, t, y).toRotationMatrix();
  std::vector<ContactViolation> out;
  std::vector<Vec2> outline;
  geom::Intersection scratch;
  for (int i = 0; i < n; ++i) {
    const Vec3 ci = radius * frame[i].col(2);
    for (int j = i + 1; j < n; ++j) {
      if (world.motion(i) == Motion::fixed && world.motion(j) == Motion::fixed) continue;
      // The outlines lie in the balls about the centroids through the farthest vertex (a cap is
      // geodesically convex), so balls that do not touch hold no overlap.
      const double reach = world.body(i).bounding_radius_m + world.body(j).bounding_radius_m;
      if ((ci - radius * frame[j].col(2)).squaredNorm() > reach * reach) continue;
      const double area = overlap_area(world.element(i), world.element(j),
                                       frame[i].transpose() * frame[j], radius, outline, scratch);
      if (!(area > 0.0)) continue;
      if (std::binary_search(covered.begin(), covered.end(), PairKey{i, j})) continue;
      out.push_back({i, j, area});
    }
  }
  return out;
}

void require_contacts(const World& world, double t, const Vector& y) {
  const std::vector<ContactViolation> v = check_contacts(world, t, y);
  if (v.empty()) return;
  const ContactViolation& first = v.front();
  const double smaller = std::min(world.body(first.i).area_m2, world.body(first.j).area_m2);
  std::ostringstream msg;
  msg.precision(6);
  msg << "missed contact at t = " << t << " s: element " << first.i << " and element " << first.j
      << " overlap by " << first.overlap_area_m2 << " m2 (" << first.overlap_area_m2 / smaller
      << " of the smaller element's area) with neither a bond nor a collision candidate, so no "
         "force acts between them";
  if (v.size() > 1) msg << " (" << v.size() << " such pairs)";
  msg << " [--check-contacts]";
  throw RunFault(msg.str());
}

std::optional<InitialOverlap> find_initial_overlap(std::span<const Element> elements,
                                                   double radius_m, double tolerance) {
  const int n = static_cast<int>(elements.size());
  std::vector<Vec3> centres(n);
  std::vector<double> reach(n);
  std::vector<Mat3> frame(n);
  for (int e = 0; e < n; ++e) {
    frame[e] = elements[e].attitude0.toRotationMatrix();
    centres[e] = radius_m * frame[e].col(2);
    reach[e] = elements[e].bounding_radius_m();
  }
  std::optional<InitialOverlap> found;
  std::vector<Vec2> outline;
  geom::Intersection scratch;
  visit_touching_balls(centres, reach, [&](int i, int j) {
    const double area = overlap_area(elements[i], elements[j], frame[i].transpose() * frame[j],
                                     radius_m, outline, scratch);
    const double smaller = std::min(elements[i].area_m2(), elements[j].area_m2());
    if (!(area > tolerance * smaller)) return true;
    found = InitialOverlap{i, j, area, area / smaller};
    return false;
  });
  return found;
}

std::string describe(const InitialOverlap& o, double tolerance) {
  std::ostringstream msg;
  msg.precision(4);
  msg << "element " << o.i << " and element " << o.j << " overlap at t = 0 by " << o.overlap_area_m2
      << " m2, " << o.fraction << " of the smaller element's area; allowed: at most " << tolerance
      << " of it (elements may share sides but not overlap: overlapping elements have no bond, no "
         "resolvable collision and make a candidate pair each)";
  return msg.str();
}

}  // namespace qusi::model
