#include "core/model/bond_detection.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <tuple>

#include "core/geom/quaternion.hpp"
#include "core/model/broad_phase.hpp"

namespace qusi::model {
namespace {

// Global 3-D geometry of every element at its initial attitude, in metres.
struct Geometry {
  std::vector<Vec3> vertex;      // all vertices, element by element
  std::vector<int> first;        // element e's vertices are vertex[first[e] .. first[e+1])
  std::vector<Vec3> centre;      // centroid on the sphere
  std::vector<double> radius;    // bounding-ball radius about centre (3-D)
  std::vector<double> tol;       // rel_tol * mean side length
  std::vector<std::uint8_t> on;  // may bond

  int n_vertices(int e) const noexcept { return first[e + 1] - first[e]; }
  const Vec3& v(int e, int k) const noexcept { return vertex[first[e] + k % n_vertices(e)]; }
};

Geometry build_geometry(std::span<const Element> elements, std::span<const std::uint8_t> bondable,
                        double radius_m, double rel_tol) {
  const int n = static_cast<int>(elements.size());
  Geometry g;
  g.first.resize(n + 1);
  g.centre.resize(n);
  g.radius.resize(n);
  g.tol.resize(n);
  g.on.resize(n);
  g.first[0] = 0;
  for (int e = 0; e < n; ++e)
    g.first[e + 1] = g.first[e] + static_cast<int>(elements[e].vertices_m.size());
  g.vertex.resize(g.first[n]);
  for (int e = 0; e < n; ++e) {
    const Element& el = elements[e];
    g.on[e] = bondable.empty() ? 1 : bondable[e];
    g.centre[e] = radius_m * geom::centroid_unit(el.attitude0);
    double r2 = 0.0;
    for (int k = 0; k < g.n_vertices(e); ++k) {
      const Vec3 x = radius_m * vertex_unit(el, el.attitude0, k, radius_m);
      g.vertex[g.first[e] + k] = x;
      r2 = std::max(r2, (x - g.centre[e]).squaredNorm());
    }
    // A spherical cap is geodesically convex, so the ball through the farthest vertex holds the
    // whole outline (every side is a great-circle arc between two vertices).
    g.radius[e] = std::sqrt(r2);
    g.tol[e] = rel_tol * el.mean_side_m();
  }
  return g;
}

// Two elements can share (part of) a side only if their bounding balls come within the larger
// tolerance of each other.
bool balls_touch(const Geometry& g, int a, int b) noexcept {
  const double reach = g.radius[a] + g.radius[b] + std::max(g.tol[a], g.tol[b]);
  return (g.centre[a] - g.centre[b]).squaredNorm() <= reach * reach;
}

// Candidate pairs from the shared broad phase (core/model/broad_phase.hpp), with each ball grown
// by its element's tolerance, then kept when they come within the larger tolerance.
std::vector<std::pair<int, int>> candidates(const Geometry& g, CandidateSearch search) {
  const std::size_t n = g.centre.size();
  std::vector<double> reach(n);
  for (std::size_t e = 0; e < n; ++e) reach[e] = g.radius[e] + g.tol[e];
  const BroadPhaseMethod method = search == CandidateSearch::brute_force
                                      ? BroadPhaseMethod::brute_force
                                      : BroadPhaseMethod::cell_list;
  std::vector<std::pair<int, int>> out = touching_balls(g.centre, reach, g.on, method);
  std::erase_if(out,
                [&](const std::pair<int, int>& p) { return !balls_touch(g, p.first, p.second); });
  return out;
}

// Length along which side (a, b) and side (c, d) overlap, if they lie on one great circle to
// within tol; 0 otherwise. The great circle through a and b is the plane through the sphere's
// centre with normal a x b, so the on-circle test is exact however long the side; the overlap is
// measured along the chord, which differs from the arc by O(L (L/R)²).
double collinear_overlap(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d,
                         double tol) noexcept {
  const Vec3 ab = b - a;
  const double len = ab.norm();
  const Vec3 cd = d - c;
  const double half_reach = 0.5 * (len + cd.norm()) + tol;
  if ((0.5 * (a + b) - 0.5 * (c + d)).squaredNorm() > half_reach * half_reach) return 0.0;
  const Vec3 normal = a.cross(b).normalized();
  if (std::abs(c.dot(normal)) > tol || std::abs(d.dot(normal)) > tol) return 0.0;
  const Vec3 t = ab / len;
  const double sc = (c - a).dot(t);
  const double sd = (d - a).dot(t);
  return std::max(0.0, std::min(len, std::max(sc, sd)) - std::max(0.0, std::min(sc, sd)));
}

}  // namespace

const char* to_string(BondViolationKind kind) noexcept {
  switch (kind) {
    case BondViolationKind::unaligned:
      return "collinear sides whose vertex pairs do not coincide";
    case BondViolationKind::same_direction:
      return "collinear sides traversed in the same direction (the elements overlap)";
    case BondViolationKind::ambiguous:
      return "side coincides with more than one other side";
  }
  return "unknown";
}

BondDetectionResult detect_bonds(std::span<const Element> elements,
                                 std::span<const std::uint8_t> bondable, double radius_m,
                                 const BondDetectionParams& params) {
  if (!bondable.empty() && bondable.size() != elements.size()) {
    throw std::invalid_argument(
        "detect_bonds: bondable must be empty or hold one flag per element");
  }
  const Geometry g = build_geometry(elements, bondable, radius_m, params.rel_tol);
  const std::vector<std::pair<int, int>> pairs = candidates(g, params.search);
  BondDetectionResult result;
  result.candidate_pairs = pairs.size();
  std::vector<Bond> matches;
  for (const auto& [i, j] : pairs) {
    const double tol = std::min(g.tol[i], g.tol[j]);
    const int ni = g.n_vertices(i);
    const int nj = g.n_vertices(j);
    for (int k = 0; k < ni; ++k) {
      const Vec3& a = g.v(i, k);
      const Vec3& b = g.v(i, k + 1);
      for (int l = 0; l < nj; ++l) {
        const Vec3& c = g.v(j, l);
        const Vec3& d = g.v(j, l + 1);
        const double d_ad = (a - d).norm();
        const double d_bc = (b - c).norm();
        if (d_ad <= tol && d_bc <= tol) {
          matches.push_back({i, j, k, l, std::max(d_ad, d_bc)});
          continue;
        }
        const double overlap = collinear_overlap(a, b, c, d, tol);
        if (overlap > tol) {
          const bool opposite = (b - a).dot(d - c) < 0.0;
          result.violations.push_back(
              {opposite ? BondViolationKind::unaligned : BondViolationKind::same_direction, i, j, k,
               l, overlap});
        }
      }
    }
  }
  // A side may bond once. Count the matches of every (element, side) and refuse shared ones.
  std::vector<int> uses(g.vertex.size(), 0);
  for (const Bond& m : matches) {
    ++uses[g.first[m.i] + m.side_i];
    ++uses[g.first[m.j] + m.side_j];
  }
  for (const Bond& m : matches) {
    if (uses[g.first[m.i] + m.side_i] > 1 || uses[g.first[m.j] + m.side_j] > 1) {
      result.violations.push_back(
          {BondViolationKind::ambiguous, m.i, m.j, m.side_i, m.side_j, 0.0});
    } else {
      result.bonds.push_back(m);
      result.max_mismatch_m = std::max(result.max_mismatch_m, m.mismatch_m);
    }
  }
  // Pairs are visited in sorted order and sides in index order, so bonds are already sorted;
  // violations mix two passes.
  std::sort(result.violations.begin(), result.violations.end(),
            [](const BondViolation& x, const BondViolation& y) {
              return std::tie(x.i, x.j, x.side_i, x.side_j, x.kind) <
                     std::tie(y.i, y.j, y.side_i, y.side_j, y.kind);
            });
  return result;
}

}  // namespace qusi::model
