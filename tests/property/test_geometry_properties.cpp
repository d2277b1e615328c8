// RapidCheck properties of the geometric core, element construction, bond detection and the
// element file. Seed and case count come from RC_PARAMS (tests/CMakeLists.txt); a failure prints
// the reproduce string.
#include <gtest/gtest.h>

#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>
#include <tuple>

#include "core/geom/gnomonic.hpp"
#include "core/geom/intersection.hpp"
#include "core/geom/polygon.hpp"
#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/bond_detection.hpp"
#include "core/model/element.hpp"
#include "core/model/element_file.hpp"
#include "tests/support/generators.hpp"

namespace qusi {
namespace {

using geom::kEarthRadius_m;
using geom::Mat3;
using geom::Quat;
using geom::Vec2;
using geom::Vec3;
using testing::gen_convex_polygon_km;
using testing::gen_convex_polygon_m;
using testing::gen_uniform;

constexpr double kEps = std::numeric_limits<double>::epsilon();

double size_of(const std::vector<Vec2>& p, const std::vector<Vec2>& q) {
  double s = 0.0;
  for (const Vec2& v : p) s = std::max(s, v.cwiseAbs().maxCoeff());
  for (const Vec2& v : q) s = std::max(s, v.cwiseAbs().maxCoeff());
  return s;
}

double overlap_area(const std::vector<Vec2>& p, const std::vector<Vec2>& q) {
  geom::Intersection x;
  geom::intersect_convex(p, q, x);
  return x.area_m2;
}

// ---- quaternions and frames --------------------------------------------------------------------

// The exponential retraction is the one place that moves an element: |p| stays 1 to rounding
// over many steps. 1e-15 is ~4.5 ulps of 1: a normalised product is within ~2 ulps.
RC_GTEST_PROP(Quaternion, ExponentialRetractionKeepsUnitNorm, ()) {
  Quat p = *testing::gen_unit_quaternion();
  const Vec3 omega(*gen_uniform(-1e-2, 1e-2), *gen_uniform(-1e-2, 1e-2), *gen_uniform(-1e-2, 1e-2));
  const double dt = *gen_uniform(0.0, 1e3);
  for (int step = 0; step < 100; ++step) {
    p = geom::move_element(p, omega, dt, geom::Retraction::exponential);
    RC_ASSERT(std::abs(p.norm() - 1.0) <= 1e-15);
  }
}

// The text's eq 45-46 (Euler + renormalise) ends with the same normalisation: same bound.
RC_GTEST_PROP(Quaternion, EulerRetractionKeepsUnitNorm, ()) {
  Quat p = *testing::gen_unit_quaternion();
  const Vec3 omega(*gen_uniform(-1e-3, 1e-3), *gen_uniform(-1e-3, 1e-3), *gen_uniform(-1e-3, 1e-3));
  const double dt = *gen_uniform(0.0, 1e2);
  for (int step = 0; step < 100; ++step) {
    p = geom::move_element(p, omega, dt, geom::Retraction::euler_renormalise);
    RC_ASSERT(std::abs(p.norm() - 1.0) <= 1e-15);
  }
}

// eq 42 as a matrix: columns orthonormal and right-handed. Each entry of the rotation matrix is a
// sum of ~3 rounded products of unit-size numbers, and RᵀR adds three more: 10 ulps (2.2e-15).
RC_GTEST_PROP(Quaternion, LocalFrameIsOrthonormalAndRightHanded, ()) {
  const Quat p = *testing::gen_unit_quaternion();
  const Mat3 f = geom::local_frame(p);
  RC_ASSERT((f.transpose() * f - Mat3::Identity()).cwiseAbs().maxCoeff() <= 10 * kEps);
  RC_ASSERT(std::abs(f.determinant() - 1.0) <= 10 * kEps);
  RC_ASSERT((f.col(2) - geom::centroid_unit(p)).norm() <= 10 * kEps);
}

// East/north/up: orthonormal, right-handed, up is the point itself, north has z >= 0.
RC_GTEST_PROP(Sphere, EastNorthUpIsOrthonormal, ()) {
  const Vec3 u = *testing::gen_unit_vector();
  const Mat3 f = geom::east_north_up(u);
  RC_ASSERT((f.transpose() * f - Mat3::Identity()).cwiseAbs().maxCoeff() <= 10 * kEps);
  RC_ASSERT(std::abs(f.determinant() - 1.0) <= 10 * kEps);
  RC_ASSERT((f.col(2) - u.normalized()).norm() <= 10 * kEps);
  RC_ASSERT(f.col(0).z() == 0.0);         // east is horizontal by construction
  RC_ASSERT(f.col(1).z() >= -10 * kEps);  // north points towards the north pole
}

// eq 38-40: the initial attitude carries the north pole to the centroid along a great circle, so
// its axis is horizontal. The image of e_z goes through sin/cos of the half angle and a rotation
// (~6 rounded products per component): 2e-15 (9 ulps) for the unit-vector comparison.
RC_GTEST_PROP(Quaternion, InitialAttitudeMapsNorthPoleToCentroid, ()) {
  const Vec3 c = *testing::gen_unit_vector();
  const double scale = *gen_uniform(1e-3, 1e7);  // centroid need not be normalised
  const Quat p = geom::initial_attitude(scale * c);
  RC_ASSERT(std::abs(p.norm() - 1.0) <= 1e-15);
  RC_ASSERT((geom::centroid_unit(p) - c.normalized()).norm() <= 2e-15);
  RC_ASSERT(std::abs(p.vec().z()) <= 1e-15);  // axis perpendicular to the pole
}

// ---- projections and distances -----------------------------------------------------------------

// eq 47-48 geometry: plane -> sphere -> plane returns the point, relative to its distance from
// the tangent point (the brief's 1e-12; rounding alone gives ~1e-15).
RC_GTEST_PROP(Gnomonic, PlaneRoundTrip, ()) {
  const double r_m = *gen_uniform(1.0, 1e8);
  const double rho = *gen_uniform(0.0, std::tan(geom::deg_to_rad(60.0)));
  const double phi = *gen_uniform(-geom::kPi, geom::kPi);
  const Vec2 x(r_m * rho * std::cos(phi), r_m * rho * std::sin(phi));
  const Vec2 back = geom::gnomonic_forward(geom::gnomonic_inverse(x, r_m), r_m);
  RC_ASSERT((back - x).norm() <= 1e-12 * std::max(x.norm(), 1e-300));
}

// sphere -> plane -> sphere returns the direction to rounding (1e-15 rad, ~ 4.5 ulps).
RC_GTEST_PROP(Gnomonic, SphereRoundTrip, ()) {
  const Vec3 u = *testing::gen_unit_vector();
  RC_PRE(u.z() >= 0.5);  // within 60° of the tangent point (gen: half of all points qualify)
  const double r_m = *gen_uniform(1.0, 1e8);
  const Vec3 back = geom::gnomonic_inverse(geom::gnomonic_forward(u, r_m), r_m);
  RC_ASSERT(geom::central_angle(back, u) <= 1e-15);
}

// lon/lat -> unit -> lon/lat. Longitude error is measured along the parallel (times cos lat),
// latitude error directly; 1e-15 rad is ~5 ulps of pi.
RC_GTEST_PROP(Sphere, LonLatRoundTrip, ()) {
  const double lon = *gen_uniform(-geom::kPi, geom::kPi);
  const double lat = *gen_uniform(-0.5 * geom::kPi, 0.5 * geom::kPi);
  const geom::LonLat back = geom::lonlat_from_unit(geom::unit_from_lonlat({lon, lat}));
  RC_ASSERT(std::abs(back.lat_rad - lat) <= 1e-15);
  const double dlon = std::remainder(back.lon_rad - lon, 2.0 * geom::kPi);
  RC_ASSERT(std::abs(dlon) * std::cos(lat) <= 1e-15);
}

// Great-circle distance is a metric: symmetric (exactly: |a x b| = |b x a| bit for bit), zero on
// the diagonal, triangle inequality up to rounding of three atan2 calls (1e-15 of pi R).
RC_GTEST_PROP(Sphere, GreatCircleDistanceIsAMetric, ()) {
  const Vec3 a = *testing::gen_unit_vector();
  const Vec3 b = *testing::gen_unit_vector();
  const Vec3 c = *testing::gen_unit_vector();
  const double r = kEarthRadius_m;
  RC_ASSERT(geom::great_circle_distance(a, b, r) == geom::great_circle_distance(b, a, r));
  RC_ASSERT(geom::great_circle_distance(a, a, r) == 0.0);
  RC_ASSERT(geom::great_circle_distance(a, c, r) <= geom::great_circle_distance(a, b, r) +
                                                        geom::great_circle_distance(b, c, r) +
                                                        1e-15 * geom::kPi * r);
}

// ---- polygons and intersection -----------------------------------------------------------------

// Area, centroid and polar moment are invariant under a rigid motion (the centroid moves with
// it). The motion shifts a metre-scale polygon by up to 1 km, so coordinates carry absolute
// rounding ~1e3 eps: the bound 1e-10 relative covers that with a factor ~500.
RC_GTEST_PROP(Polygon, MassPropertiesInvariantUnderRigidMotion, ()) {
  const std::vector<Vec2> p = *gen_convex_polygon_m();
  const testing::RigidMotion2 m = *testing::gen_rigid_motion(1e3);
  const std::vector<Vec2> q = m.apply(p);
  const geom::AreaMoments a = geom::area_moments(p);
  const geom::AreaMoments b = geom::area_moments(q);
  RC_ASSERT(a.area_m2 > 0.0);
  RC_ASSERT(std::abs(b.area_m2 - a.area_m2) <= 1e-10 * a.area_m2);
  RC_ASSERT((b.centroid_m - m.apply(a.centroid_m)).norm() <= 1e-10 * (1.0 + m.shift_m.norm()));
  RC_ASSERT(std::abs(b.polar_m4() - a.polar_m4()) <= 1e-10 * a.polar_m4());
  RC_ASSERT(geom::check_convex_polygon(q).ok());
}

// Points closer than kRelTol = 1e-12 of the pair's size to a side are classified as on it, which
// can move the overlap by ~1e-12 size² per side; 1e-10 size² covers the <= 16 sides involved.
double area_tol(const std::vector<Vec2>& p, const std::vector<Vec2>& q) {
  const double s = size_of(p, q);
  return 1e-10 * s * s;
}

RC_GTEST_PROP(Intersection, AreaIsSymmetric, ()) {
  const bool km = *rc::gen::arbitrary<bool>();
  const std::vector<Vec2> p = km ? *gen_convex_polygon_km() : *gen_convex_polygon_m();
  const std::vector<Vec2> q = km ? *gen_convex_polygon_km() : *gen_convex_polygon_m();
  const double apq = overlap_area(p, q);
  const double aqp = overlap_area(q, p);
  RC_CLASSIFY(apq > 0.0, "overlapping");
  RC_ASSERT(std::abs(apq - aqp) <= area_tol(p, q));
}

RC_GTEST_PROP(Intersection, AreaWithinZeroAndSmallerArea, ()) {
  const std::vector<Vec2> p = *gen_convex_polygon_m();
  const std::vector<Vec2> q = *gen_convex_polygon_m();
  geom::Intersection x;
  geom::intersect_convex(p, q, x);
  RC_ASSERT(x.area_m2 >= 0.0);
  RC_ASSERT(x.area_m2 <= std::min(geom::signed_area(p), geom::signed_area(q)) + area_tol(p, q));
  if (x.overlaps()) {
    // The overlap polygon itself is convex and counter-clockwise, and its area is its shoelace.
    RC_ASSERT(std::abs(geom::signed_area(x.polygon()) - x.area_m2) <= area_tol(p, q));
    RC_ASSERT(!geom::separated(p, q));
  }
}

// A polygon against itself: the overlap is the polygon, every side is shared (`both`, weight ½),
// and the area gradient is zero (the average of the one-sided derivatives -w and +w).
RC_GTEST_PROP(Intersection, SelfOverlapIsThePolygonWithSharedSides, ()) {
  const std::vector<Vec2> p = *gen_convex_polygon_m();
  geom::Intersection x;
  geom::intersect_convex(p, p, x);
  RC_ASSERT(std::abs(x.area_m2 - geom::signed_area(p)) <= area_tol(p, p));
  RC_ASSERT(x.n == static_cast<int>(p.size()));
  RC_ASSERT(x.n_chords == x.n);
  for (int c = 0; c < x.n_chords; ++c) RC_ASSERT(x.chord[c].weight == 0.5);
  // Σ ½ (t_y, -t_x) over a closed polygon cancels to rounding of the side vectors (size ~ 2 m).
  RC_ASSERT(geom::area_gradient_translation_q(x).norm() <= 1e-13);
}

// A common rigid motion of both polygons leaves the overlap area unchanged (up to the shifted
// coordinates' rounding and the classification tolerance).
RC_GTEST_PROP(Intersection, AreaInvariantUnderCommonRigidMotion, ()) {
  const std::vector<Vec2> p = *gen_convex_polygon_m();
  const std::vector<Vec2> q = *gen_convex_polygon_m();
  const testing::RigidMotion2 m = *testing::gen_rigid_motion(10.0);
  const double a0 = overlap_area(p, q);
  const double a1 = overlap_area(m.apply(p), m.apply(q));
  // Shifts of up to 10 m add ~10 eps absolute rounding per coordinate: 1e-12 m² on top.
  RC_ASSERT(std::abs(a1 - a0) <= area_tol(p, q) + 1e-12);
}

// DESIGN.md item 5: the chords give the gradient of the overlap area under a translation of Q.
// Between breakpoints (a vertex crossing a side) the area is exactly quadratic in the translation,
// so the central difference is exact up to rounding: eps A / h ~ 1e-10 with h = 1e-6 m. The
// bound 1e-7 m also absorbs the rare case of a breakpoint within h (probability ~1e-5 per case).
RC_GTEST_PROP(Intersection, ChordGradientEqualsFiniteDifference, ()) {
  const std::vector<Vec2> p = *gen_convex_polygon_m();
  const std::vector<Vec2> q = *gen_convex_polygon_m();
  geom::Intersection x;
  geom::intersect_convex(p, q, x);
  RC_CLASSIFY(x.overlaps() && !x.contained(), "crossing");
  RC_CLASSIFY(x.contained(), "contained");
  const Vec2 g = geom::area_gradient_translation_q(x);
  const double h = 1e-6;
  for (int axis = 0; axis < 2; ++axis) {
    const Vec2 d = h * Vec2::Unit(axis);
    std::vector<Vec2> qp = q, qm = q;
    for (Vec2& v : qp) v += d;
    for (Vec2& v : qm) v -= d;
    const double fd = (overlap_area(p, qp) - overlap_area(p, qm)) / (2.0 * h);
    RC_ASSERT(std::abs(fd - g[axis]) <= 1e-7);
  }
}

// separated() is a proof of disjoint interiors: never true for an overlapping pair, and the SAT
// over both polygons' sides is complete for convex polygons, so it is true whenever there is no
// overlap and the polygons do not touch.
RC_GTEST_PROP(Intersection, SeparatedIffNoOverlap, ()) {
  const std::vector<Vec2> p = *gen_convex_polygon_m();
  const std::vector<Vec2> q =
      testing::RigidMotion2{0.0, Vec2(*gen_uniform(-6.0, 6.0), 0.0)}.apply(*gen_convex_polygon_m());
  const double a = overlap_area(p, q);
  RC_CLASSIFY(a > 0.0, "overlapping");
  RC_ASSERT(geom::separated(p, q) == (a == 0.0));
}

// ---- elements ----------------------------------------------------------------------------------

// make_element: the planar area centroid of the local outline is at the origin, the outline stays
// convex and counter-clockwise, and mapping the local vertices back gives the input vertices
// (1e-15 rad). The centroid bound is the noise floor of the local coordinates, not 1e-9 m: they
// are R times components of rotated unit vectors, so each carries ~R eps = 7e-10 m of rounding
// on Earth whatever the element's size; 10 R eps leaves room for the centroid's weighted sum.
RC_GTEST_PROP(Element, MakeElementCentresOutlineAndKeepsVertices, ()) {
  const std::vector<Vec2> poly = *gen_convex_polygon_km();
  const Vec3 at = *testing::gen_unit_vector();
  const Mat3 enu = geom::east_north_up(at);
  const double r = kEarthRadius_m;
  std::vector<Vec3> units;
  for (const Vec2& v : poly) {
    units.push_back((v.x() * enu.col(0) + v.y() * enu.col(1) + r * enu.col(2)).normalized());
  }
  const model::Element e = model::make_element(units, r, model::ElementKind::ice, 0, {});
  RC_ASSERT(geom::area_moments(e.vertices_m).centroid_m.norm() <= 10 * r * kEps);
  RC_ASSERT(geom::check_convex_polygon(e.vertices_m).ok());
  for (std::size_t k = 0; k < units.size(); ++k) {
    RC_ASSERT(geom::central_angle(model::vertex_unit(e, e.attitude0, static_cast<int>(k), r),
                                  units[k]) <= 1e-15);
  }
  // The tangent plane moved from `at` to the centroid, a few km: the gnomonic area changes by
  // O((size/R)²) ~ 1e-6 relative.
  RC_ASSERT(std::abs(e.area_m2() - geom::signed_area(poly)) <= 1e-5 * geom::signed_area(poly));
}

// ---- bond detection ----------------------------------------------------------------------------

std::vector<model::Element> patch_elements(const testing::Patch& p) {
  std::vector<model::Element> out;
  for (const auto& units : p.elements) {
    out.push_back(model::make_element(units, kEarthRadius_m, model::ElementKind::ice, 0, {}));
  }
  return out;
}

using BondKey = std::tuple<int, int, int, int>;

std::set<BondKey> bond_keys(const model::BondDetectionResult& r) {
  std::set<BondKey> s;
  for (const model::Bond& b : r.bonds) s.insert({b.i, b.j, b.side_i, b.side_j});
  return s;
}

// The lattice's own adjacency, independent of detect_bonds.
std::set<BondKey> lattice_bonds(const testing::Patch& p) {
  std::set<BondKey> s;
  for (int iy = 0; iy < p.ny; ++iy) {
    for (int ix = 0; ix < p.nx; ++ix) {
      const int e = iy * p.nx + ix;
      if (ix + 1 < p.nx) s.insert({e, e + 1, 1, 3});
      if (iy + 1 < p.ny) s.insert({e, e + p.nx, 2, 0});
    }
  }
  return s;
}

void check_patch_bonds(testing::PatchSite site) {
  const testing::Patch p = *testing::gen_patch(site, kEarthRadius_m);
  const std::vector<model::Element> el = patch_elements(p);
  const model::BondDetectionResult r = model::detect_bonds(el, {}, kEarthRadius_m);
  RC_ASSERT(bond_keys(r) == lattice_bonds(p));
  RC_ASSERT(static_cast<int>(r.bonds.size()) == p.expected_bonds());
  RC_ASSERT(r.violations.empty());
  // Shared corners are the same unit vectors. Global positions are R times unit vectors that went
  // through the element's plane and back (two rotations, a projection): a few R eps = 7e-10 m
  // each. 64 R eps = 4.5e-8 m is still 200 times below the smallest tolerance (1e-5 m at 10 m).
  RC_ASSERT(r.max_mismatch_m <= 64 * kEarthRadius_m * kEps);
}

RC_GTEST_PROP(BondDetection, FindsLatticeSidesAnywhere, ()) {
  check_patch_bonds(testing::PatchSite::anywhere);
}
RC_GTEST_PROP(BondDetection, FindsLatticeSidesOnTheAntimeridian, ()) {
  check_patch_bonds(testing::PatchSite::antimeridian);
}
RC_GTEST_PROP(BondDetection, FindsLatticeSidesAtTheNorthPole, ()) {
  check_patch_bonds(testing::PatchSite::north_pole);
}
RC_GTEST_PROP(BondDetection, FindsLatticeSidesNearTheSouthPole, ()) {
  check_patch_bonds(testing::PatchSite::near_south_pole);
}

rc::Gen<testing::PatchSite> gen_site() {
  return rc::gen::element(testing::PatchSite::anywhere, testing::PatchSite::antimeridian,
                          testing::PatchSite::north_pole, testing::PatchSite::near_south_pole);
}

RC_GTEST_PROP(BondDetection, CellListEqualsBruteForce, ()) {
  const testing::Patch p = *rc::gen::mapcat(
      gen_site(), [](testing::PatchSite s) { return testing::gen_patch(s, kEarthRadius_m); });
  const std::vector<model::Element> el = patch_elements(p);
  model::BondDetectionParams brute;
  brute.search = model::CandidateSearch::brute_force;
  const model::BondDetectionResult a = model::detect_bonds(el, {}, kEarthRadius_m);
  const model::BondDetectionResult b = model::detect_bonds(el, {}, kEarthRadius_m, brute);
  RC_ASSERT(a.bonds == b.bonds);
  RC_ASSERT(a.violations == b.violations);
  RC_ASSERT(a.candidate_pairs == b.candidate_pairs);
}

// Bonds do not depend on the order of the elements: permute, detect, map back.
RC_GTEST_PROP(BondDetection, SymmetricUnderElementOrder, ()) {
  const testing::Patch p = *rc::gen::mapcat(
      gen_site(), [](testing::PatchSite s) { return testing::gen_patch(s, kEarthRadius_m); });
  const std::vector<model::Element> el = patch_elements(p);
  const int n = static_cast<int>(el.size());
  std::vector<int> perm(static_cast<std::size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  perm = *rc::gen::apply(
      [perm](std::vector<int> keys) {
        std::vector<int> out = perm;
        std::stable_sort(out.begin(), out.end(),
                         [&keys](int a, int b) { return keys[a] < keys[b]; });
        return out;
      },
      rc::gen::container<std::vector<int>>(static_cast<std::size_t>(n), testing::gen_int(0, 1000)));
  std::vector<model::Element> shuffled;
  for (int k : perm) shuffled.push_back(el[static_cast<std::size_t>(k)]);
  const model::BondDetectionResult a = model::detect_bonds(el, {}, kEarthRadius_m);
  const model::BondDetectionResult b = model::detect_bonds(shuffled, {}, kEarthRadius_m);
  std::set<BondKey> mapped;
  for (const model::Bond& x : b.bonds) {
    int i = perm[static_cast<std::size_t>(x.i)], j = perm[static_cast<std::size_t>(x.j)];
    int si = x.side_i, sj = x.side_j;
    if (i > j) {
      std::swap(i, j);
      std::swap(si, sj);
    }
    mapped.insert({i, j, si, sj});
  }
  RC_ASSERT(mapped == bond_keys(a));
}

// A rotation of the whole sphere (every attitude premultiplied) changes no bond: the detection
// has no preferred direction, antimeridian or pole.
RC_GTEST_PROP(BondDetection, InvariantUnderGlobalRotation, ()) {
  const testing::Patch p = *rc::gen::mapcat(
      gen_site(), [](testing::PatchSite s) { return testing::gen_patch(s, kEarthRadius_m); });
  const Quat g = *testing::gen_unit_quaternion();
  std::vector<model::Element> el = patch_elements(p);
  const model::BondDetectionResult a = model::detect_bonds(el, {}, kEarthRadius_m);
  for (model::Element& e : el) e.attitude0 = (g * e.attitude0).normalized();
  const model::BondDetectionResult b = model::detect_bonds(el, {}, kEarthRadius_m);
  RC_ASSERT(bond_keys(a) == bond_keys(b));
  RC_ASSERT(b.violations.empty());
}

// ---- element file ------------------------------------------------------------------------------

bool same_record(const model::ElementRecord& a, const model::ElementRecord& b) {
  return a.kind == b.kind && a.group == b.group && a.vertices == b.vertices &&
         a.velocity_en_m_s == b.velocity_en_m_s && a.spin_rad_s == b.spin_rad_s &&
         a.bond == b.bond && a.material.thickness_m == b.material.thickness_m &&
         a.material.density_kg_m3 == b.material.density_kg_m3 &&
         a.material.youngs_modulus_Pa == b.material.youngs_modulus_Pa &&
         a.material.shear_modulus_Pa == b.material.shear_modulus_Pa;
}

// write -> read reproduces every record bit for bit, and writing again gives the same bytes.
RC_GTEST_PROP(ElementFile, WriteReadRoundTripIsExact, ()) {
  const testing::Patch p = *rc::gen::mapcat(
      gen_site(), [](testing::PatchSite s) { return testing::gen_patch(s, kEarthRadius_m); });
  model::ElementFile f;
  f.source = "roundtrip.toml";
  f.defaults.thickness_m = *gen_uniform(0.1, 10.0);
  for (const auto& units : p.elements) {
    model::ElementRecord r;
    r.kind = *rc::gen::element(model::ElementKind::ice, model::ElementKind::coast,
                               model::ElementKind::control);
    r.group = *testing::gen_int(0, 3);
    for (const Vec3& u : units) {
      const geom::LonLat ll = geom::lonlat_from_unit(u);
      r.vertices.push_back({geom::rad_to_deg(ll.lon_rad), geom::rad_to_deg(ll.lat_rad)});
    }
    r.material = f.defaults;
    if (*rc::gen::arbitrary<bool>()) r.material.density_kg_m3 = *gen_uniform(800.0, 1000.0);
    r.velocity_en_m_s = Vec2(*gen_uniform(-1.0, 1.0), *gen_uniform(-1.0, 1.0));
    r.spin_rad_s = *gen_uniform(-1e-3, 1e-3);
    r.bond = *rc::gen::arbitrary<bool>();
    f.records.push_back(r);
  }
  const std::string text = model::format_element_file(f);
  const model::ElementFile back = model::parse_element_file(text, f.source);
  RC_ASSERT(back.records.size() == f.records.size());
  for (std::size_t i = 0; i < f.records.size(); ++i) {
    RC_ASSERT(same_record(back.records[i], f.records[i]));
  }
  RC_ASSERT(model::format_element_file(back) == text);
}

}  // namespace
}  // namespace qusi
