// Unit tests of the contact laws against hand-computed values: contact kinematics, γ consistency
// (eq 24-26), the regimes of eq 27, stiffness and strength scaling (eq 28-29), the transition on
// real geometry (eq 32-35), friction caps (eq 21), containment.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "contact/bond.hpp"
#include "contact/collision.hpp"
#include "contact/failure.hpp"
#include "contact/registry.hpp"
#include "contact/stiffness.hpp"
#include "contact/transition.hpp"
#include "tests/support/contact_fixtures.hpp"

namespace qusi::testing {
namespace {

using contact::Body;

TEST(ContactKinematics, PointVelocityIsVPlusOmegaCrossR) {
  // Known rotation: spin 2 rad/s about a centroid at (1, 0); the point (1, 1) is 1 m north of it,
  // so it moves west at 2 m/s. v + ω·r (the peer-code bug) would give (2, 2) instead.
  Body b;
  b.centroid_m = {1.0, 0.0};
  b.velocity_m_s = {0.5, 0.0};
  b.spin_rad_s = 2.0;
  const Vec2 v = b.point_velocity({1.0, 1.0});
  EXPECT_DOUBLE_EQ(v.x(), 0.5 - 2.0);
  EXPECT_DOUBLE_EQ(v.y(), 0.0);
  const Vec2 east = b.point_velocity({2.0, 0.0});  // 1 m east: moves north at 2 m/s
  EXPECT_DOUBLE_EQ(east.x(), 0.5);
  EXPECT_DOUBLE_EQ(east.y(), 2.0);
}

TEST(BondStiffness, SeriesSpringsEq9And10) {
  // eq 9: k = E1h1E2h2 / (E1h1 d2 + E2h2 d1). Identical sides halve each side's E h / d.
  EXPECT_DOUBLE_EQ(contact::series_stiffness(1e9, 1.0, 500.0, 1e9, 1.0, 500.0), 1e9 / 1000.0);
  // Hand value: E1h1 = 2e9, E2h2 = 3e9, d1 = 100, d2 = 300: 6e18 / (6e11 + 3e11).
  EXPECT_DOUBLE_EQ(contact::series_stiffness(1e9, 2.0, 100.0, 1.5e9, 2.0, 300.0), 6e18 / 9e11);
  const contact::BondSide s1{1e9, 4e8, 1.0, 200.0};
  const contact::BondSide s2{2e9, 7e8, 2.0, 100.0};
  const auto spec = contact::make_bond_spec(s1, s2, 50.0, 0.0, contact::BondNormal::joint_centric);
  EXPECT_DOUBLE_EQ(spec.k_normal_N_m2, 1e9 * 4e9 / (1e9 * 100.0 + 4e9 * 200.0));
  EXPECT_DOUBLE_EQ(spec.k_shear_N_m2, 4e8 * 1.4e9 / (4e8 * 100.0 + 1.4e9 * 200.0));
  EXPECT_DOUBLE_EQ(spec.thickness_m, 1.0);
}

// Two squares of side a sharing the side x = a/2; element 2 displaced by d2 and turned by dtheta2.
struct SquarePair {
  double a = 1.0;
  Outline sq;
  contact::BondSpec spec;
  explicit SquarePair(double side = 1.0,
                      contact::BondCouple couple = contact::BondCouple::distributed)
      : a(side) {
    const double h = 0.5 * a;
    sq = {{-h, -h}, {h, -h}, {h, h}, {-h, h}};
    spec.width_m = a;
    spec.k_normal_N_m2 = 3e6;
    spec.k_shear_N_m2 = 1e6;
    spec.thickness_m = 0.5;
    spec.couple = couple;
  }
  // element 1's side 1 runs (a/2,-a/2) -> (a/2,a/2); element 2's side 3 runs back down it
  contact::BondResult eval(const Vec2& d2, double dtheta2, double durability) const {
    const Pose p1{};
    const Pose p2{Vec2(a, 0.0) + d2, dtheta2};
    contact::BondGeometry g;
    g.a1 = place_point(sq[1], p1);
    g.b1 = place_point(sq[2], p1);
    g.a2 = place_point(sq[3], p2);
    g.b2 = place_point(sq[0], p2);
    g.body1 = body_at(p1, 1.0, 1.0);
    g.body2 = body_at(p2, 1.0, 1.0);
    return contact::bond_force(spec, g, durability);
  }
  // Element 2 turned by φ about the bond midpoint (a/2, 0): its corners move by ∓(a/2) sin φ
  // along the normal (and O(φ²) along the side).
  contact::BondResult turn_about_midpoint(double phi) const {
    const Vec2 mid(0.5 * a, 0.0);
    const Vec2 c2 = mid + rotate(Vec2(0.5 * a, 0.0), phi);
    return eval(c2 - Vec2(a, 0.0), phi, 1.0);
  }
};

TEST(Bond, TensionAndShearMatchEq13And15And16) {
  for (const auto couple :
       {contact::BondCouple::distributed, contact::BondCouple::corner_springs}) {
    const SquarePair sp(1.0, couple);
    const double d = 1e-3;
    const auto t = sp.eval({d, 0.0}, 0.0, 1.0);
    // eq 13: F = k_n w δ on element 1 towards element 2; eq 15: σ_n = −F/(w h) (tensile
    // negative). A uniform Δ stores ½ k w δ² in either couple law.
    EXPECT_NEAR(t.elastic.force1_N.x(), 3e6 * d, 1e-9);
    EXPECT_NEAR(t.elastic.force1_N.y(), 0.0, 1e-9);
    EXPECT_NEAR(t.sigma_n_Pa, -3e6 * d / 0.5, 1e-6);
    EXPECT_NEAR(t.energy_J, 0.5 * 3e6 * d * d, 1e-12);
    EXPECT_NEAR(t.normal_energy_J, 0.5 * 3e6 * d * d, 1e-12);
    const auto s = sp.eval({0.0, d}, 0.0, 1.0);
    EXPECT_NEAR(s.elastic.force1_N.y(), 1e6 * d, 1e-9);
    EXPECT_NEAR(std::abs(s.sigma_s_Pa), 1e6 * d / 0.5, 1e-6);
    EXPECT_NEAR(s.sigma_n_Pa, 0.0, 1e-9);
    EXPECT_NEAR(s.normal_energy_J, 0.0, 1e-15);
    // eq 28: durability scales the stiffness.
    const auto half = sp.eval({d, 0.0}, 0.0, 0.5);
    EXPECT_NEAR(half.elastic.force1_N.x(), 0.5 * t.elastic.force1_N.x(), 1e-12);
  }
}

TEST(Bond, CounterRotationMakesACoupleWithoutNetForce) {
  // Turning element 2 about the bond midpoint (0.5, 0) moves its corners ∓φ/2 along x: δ_n,1 =
  // −δ_n,2 = δ = φ/2, so the mean displacement (eq 11) is zero and only the couple acts.
  const SquarePair sp;
  const double phi = 1e-4;
  const auto r = sp.turn_about_midpoint(phi);
  // Distributed: (w k_n/6)(δ² − δ² + δ²) = 3e6 · (1e-4/2)² / 6.
  EXPECT_NEAR(r.energy_J, 3e6 * (phi / 2) * (phi / 2) / 6.0, 1e-3 * r.energy_J);
  EXPECT_LT(r.elastic.force1_N.norm(), 1e-3 * 3e6 * phi);
  EXPECT_GT(std::abs(r.elastic.torque2_N_m), 0.0);
  // Corner springs: 2 · ½ (k_n w/2) δ², three times as much.
  const SquarePair cs(1.0, contact::BondCouple::corner_springs);
  const auto c = cs.turn_about_midpoint(phi);
  EXPECT_NEAR(c.energy_J, 2.0 * 0.5 * (3e6 * 0.5) * (phi / 2) * (phi / 2), 1e-3 * c.energy_J);
}

// DESIGN.md item 3: the rotational stiffness of a bond about its midpoint, by hand from the two
// energies with corners at s = ±w/2 moving by s φ along the normal:
//   distributed: W = ½ ∫ k_n (s φ)² ds over [−w/2, w/2] = ½ (k_n w³/12) φ²  → κ = k_n w³/12,
//   corner springs: W = 2 · ½ (k_n w/2)(w φ/2)² = ½ (k_n w³/4) φ²            → κ = k_n w³/4.
// With k_n = 3e6 N/m² and w = 2 m: κ = 2e6 and 6e6 N m/rad. Measured as the restoring torque on
// element 2 about the midpoint per radian (the shear springs see O(φ²) only); φ = 1e-6 leaves
// O(φ²) = 1e-12 of nonlinearity and ~1e-10 of rounding, so 1e-8 relative.
TEST(Bond, CoupleStiffnessIsKW3Over12DistributedAndKW3Over4CornerSprings) {
  const double phi = 1e-6;
  const std::pair<contact::BondCouple, double> rows[] = {
      {contact::BondCouple::distributed, 3e6 * 8.0 / 12.0},
      {contact::BondCouple::corner_springs, 3e6 * 8.0 / 4.0},
  };
  for (const auto& [couple, kappa] : rows) {
    const SquarePair sp(2.0, couple);
    const auto r = sp.turn_about_midpoint(phi);
    const Vec2 mid(1.0, 0.0);
    const Vec2 c2 = mid + rotate(Vec2(1.0, 0.0), phi);
    const double torque_mid = r.elastic.torque2_N_m + geom::cross(c2 - mid, r.elastic.force2_N);
    EXPECT_NEAR(-torque_mid / phi, kappa, 1e-8 * kappa);
    EXPECT_NEAR(r.energy_J / (0.5 * phi * phi), kappa, 1e-8 * kappa);
  }
}

TEST(Failure, CriteriaAndRatesOfEq17To18And27) {
  contact::Strength s;
  s.compressive_Pa = 2e6;
  s.tensile_Pa = -5e5;
  s.friction_coefficient = 0.5;
  s.failure_rate_per_s = 0.2;
  using contact::FailureMode;
  EXPECT_EQ(contact::failure_mode(0.0, 0.0, 1.0, s), FailureMode::none);
  EXPECT_EQ(contact::failure_mode(-6e5, 0.0, 1.0, s), FailureMode::tension);
  EXPECT_EQ(contact::failure_mode(2.1e6, 0.0, 1.0, s), FailureMode::compression);
  // Coulomb: |σ_s| > μ (σ_n − σ_t): at σ_n = −1e5 the limit is 0.5·4e5 = 2e5.
  EXPECT_EQ(contact::failure_mode(-1e5, 1.9e5, 1.0, s), FailureMode::none);
  EXPECT_EQ(contact::failure_mode(-1e5, 2.1e5, 1.0, s), FailureMode::shear);
  EXPECT_EQ(contact::failure_mode(1e5, -3.1e5, 1.0, s), FailureMode::compressive_shear);
  // eq 29: at D_b = 0.5 the strengths halve.
  EXPECT_EQ(contact::failure_mode(1.1e6, 0.0, 0.5, s), FailureMode::compression);
  EXPECT_EQ(contact::failure_mode(-2.6e5, 0.0, 0.5, s), FailureMode::tension);
  EXPECT_EQ(contact::failure_mode(-2.4e5, 0.0, 0.5, s), FailureMode::none);
  // eq 27 regimes, with |σ_t| in the compressive/shear rate (DESIGN.md item 2).
  EXPECT_DOUBLE_EQ(contact::durability_rate(FailureMode::none, s), 0.0);
  EXPECT_DOUBLE_EQ(contact::durability_rate(FailureMode::tension, s), -0.2);
  EXPECT_DOUBLE_EQ(contact::durability_rate(FailureMode::compression, s), -0.2 * 5e5 / 2e6);
  EXPECT_DOUBLE_EQ(contact::durability_rate(FailureMode::shear, s), -0.2 * 0.25);
  EXPECT_DOUBLE_EQ(contact::durability_rate(FailureMode::compressive_shear, s), -0.05);
}

TEST(Failure, GradualWeakensAbruptFailsInOneStep) {
  contact::Strength s;
  s.compressive_Pa = 2e6;
  s.tensile_Pa = -5e5;
  s.failure_rate_per_s = 0.2;
  s.threshold = 0.1;
  const auto g = contact::advance_durability(1.0, -6e5, 0.0, s, 0.5);
  EXPECT_DOUBLE_EQ(g.durability, 0.9);  // 1 − 0.2·0.5
  EXPECT_FALSE(g.failed);
  s.mode = contact::DurabilityMode::abrupt;
  const auto a = contact::advance_durability(1.0, -6e5, 0.0, s, 1e-6);
  EXPECT_TRUE(a.failed);
  EXPECT_DOUBLE_EQ(a.durability, 0.1);
  const auto quiet = contact::advance_durability(1.0, -1e5, 0.0, s, 1.0);
  EXPECT_FALSE(quiet.failed);
  EXPECT_DOUBLE_EQ(quiet.durability, 1.0);
}

// eq 24-26: identical regular hexagons, aligned sides, the same small normal compression δ give
// the same normal force bonded and in collision, up to the text's approximations A_i ≈ δ w_b and
// b_w ≈ w_b, which are O(δ/w) relative.
TEST(GammaConsistency, BondedAndCollidingHexagonsPushBackAlike) {
  const double s = 1000.0;  // side, m
  const Outline hex = regular_polygon(6, s, 0.0);
  const double apothem = s * std::sqrt(3.0) / 2.0;
  const double e = 1e9, h = 1.0, delta = 1e-4 * s;
  // Side 0 of hex runs from angle 0 to 60°; its outward normal points at 30°.
  const Vec2 nrm(std::cos(geom::kPi / 6), std::sin(geom::kPi / 6));
  const Pose p1{};
  // Turned 180°: its side 0 (vertices 0 -> 1) faces element 1's side 0, vertex 0 on vertex 1.
  const Pose p2{(2.0 * apothem - delta) * nrm, geom::kPi};
  const Outline w1 = place(hex, p1);
  const Outline w2 = place(hex, p2);

  const contact::BondSide side{e, e / 2.6, h, apothem};
  const auto bspec =
      contact::make_bond_spec(side, side, s, 0.0, contact::BondNormal::joint_centric);
  contact::BondGeometry g;
  g.a1 = w1[0];
  g.b1 = w1[1];
  g.a2 = w2[0];
  g.b2 = w2[1];
  g.body1 = body_at(p1, 1.0, 1.0);
  g.body2 = body_at(p2, 1.0, 1.0);
  const auto bond = contact::bond_force(bspec, g, 1.0);
  EXPECT_NEAR(bond.normal_force_N, bspec.k_normal_N_m2 * s * delta, 1e-9 * bond.normal_force_N);

  const contact::CollisionSide cside{e, h, 2.0 * geom::signed_area(hex) / geom::perimeter(hex), s};
  const auto cspec = contact::make_collision_spec(cside, cside);
  EXPECT_NEAR(cspec.k_N_m2, bspec.k_normal_N_m2, 1e-9 * bspec.k_normal_N_m2);  // apothem lever
  geom::Intersection x;
  const auto col = contact::collision_force(cspec, {}, {w1, w2, g.body1, g.body2}, x);
  ASSERT_TRUE(col.overlap);
  EXPECT_GT(col.normal.dot(nrm), 1.0 - 1e-12);
  // A_i = δ w + O(δ²), b_w = w + O(δ): the forces agree to a few δ/w = 1e-4.
  EXPECT_NEAR(col.normal_force_N / bond.normal_force_N, 1.0, 5.0 * delta / s);
  // And the energies: W_c = k A²/(2 s̄) ≈ ½ k w δ² = W_b.
  EXPECT_NEAR(col.energy_J / bond.energy_J, 1.0, 5.0 * delta / s);
}

// eq 32-35 on real geometry: a compressed bonded hexagon pair fails; the collision contact that
// replaces it pushes back with α F⊥_b along the bond normal and stores β W⊥_b.
TEST(Transition, RealGeometryHitsAlphaForceAndBetaEnergy) {
  const double s = 100.0;
  const Outline hex = regular_polygon(6, s, 0.0);
  const double apothem = s * std::sqrt(3.0) / 2.0;
  const Vec2 nrm(std::cos(geom::kPi / 6), std::sin(geom::kPi / 6));
  const Pose p1{};
  const Pose p2{(2.0 * apothem - 0.02) * nrm + Vec2(0.003, -0.001), geom::kPi + 1e-5};
  const Outline w1 = place(hex, p1), w2 = place(hex, p2);
  const contact::BondSide side{1e9, 4e8, 1.0, apothem};
  const auto bspec =
      contact::make_bond_spec(side, side, s, 0.0, contact::BondNormal::joint_centric);
  contact::BondGeometry g{w1[0], w1[1], w2[0], w2[1], body_at(p1, 1, 1), body_at(p2, 1, 1)};
  const auto bond = contact::bond_force(bspec, g, 1.0);
  ASSERT_GT(bond.normal_force_N, 0.0);

  const contact::CollisionSide cside{1e9, 1.0, apothem, s};
  const auto cspec = contact::make_collision_spec(cside, cside);
  geom::Intersection x;
  const auto before = contact::collision_force(cspec, {}, {w1, w2, g.body1, g.body2}, x);
  ASSERT_TRUE(before.overlap);

  for (const double alpha : {1.0, 0.6}) {
    for (const double beta : {1.0, 0.3, 0.05}) {
      contact::TransitionInput in;
      in.bond_normal_force_N = bond.normal_force_N;
      in.bond_normal_energy_J = bond.normal_energy_J;
      in.overlap_area_m2 = before.area_m2;
      in.normal_chord_m = -before.area_gradient.dot(bond.normal);
      in.k_N_m2 = cspec.k_N_m2;
      in.mean_side_m = cspec.mean_side_m;
      // The plain solution of eq 32-33 (D_c may exceed 1 here: β = 0.3 needs D_c ~ 3).
      const auto tr =
          contact::bond_to_collision(in, {alpha, beta, contact::TransitionRule::solve_32_33,
                                          contact::TransitionDurability::uncapped});
      ASSERT_TRUE(tr.matched);
      EXPECT_GE(tr.state.overlap_offset_m2, 0.0);
      const auto after = contact::collision_force(cspec, tr.state, {w1, w2, g.body1, g.body2}, x);
      const double f_along = -after.elastic.force1_N.dot(bond.normal);
      EXPECT_NEAR(f_along, alpha * bond.normal_force_N, 1e-12 * bond.normal_force_N)
          << "alpha " << alpha << " beta " << beta;
      if (tr.clamped) {
        EXPECT_LT(after.energy_J, beta * bond.normal_energy_J);
      } else {
        EXPECT_NEAR(after.energy_J, beta * bond.normal_energy_J, 1e-12 * bond.normal_energy_J);
      }
    }
  }
}

// D_c ≤ 1 by default (contact/transition.hpp, docs/equations.md). Numbers chosen by hand:
// k* = 1e6 N/m², s̄ = 1 m, g = 1 m, F⊥_b = 1000 N, α = 1, β = 0.5. The force-matching excess at
// D_c = 1 is e_f = α F s̄/(k* g) = 1e-3 m², the eq 33 excess e_s = 2 g β W/(α F).
TEST(Transition, DurabilityCappedAtOneKeepsEnergyBoundAndGivesUpForce) {
  contact::TransitionInput in;
  in.bond_normal_force_N = 1000.0;
  in.normal_chord_m = 1.0;
  in.k_N_m2 = 1e6;
  in.mean_side_m = 1.0;
  const auto run = [&](double w, double area, contact::TransitionRule rule,
                       contact::TransitionDurability cap) {
    in.bond_normal_energy_J = w;
    in.overlap_area_m2 = area;
    return contact::bond_to_collision(in, {1.0, 0.5, rule, cap});
  };
  using R = contact::TransitionRule;
  using D = contact::TransitionDurability;
  {
    // W = 0.25 J: e_s = 2.5e-4 m², so eq 35 gives D_c = e_f/e_s = 4 (uncapped: force 1000 N,
    // energy β W = 0.125 J). Capped: D_c = 1, e = √(e_f e_s) = 5e-4 m², force k* g e/s̄ = 500 N
    // = α F/√4, energy k* e²/(2 s̄) = 0.125 J = β W.
    const auto u = run(0.25, 10.0, R::solve_32_33, D::uncapped);
    EXPECT_NEAR(u.state.durability, 4.0, 1e-12);
    EXPECT_NEAR(u.normal_force_N, 1000.0, 1e-9);
    EXPECT_NEAR(u.energy_J, 0.125, 1e-13);
    EXPECT_FALSE(u.capped);
    const auto c = run(0.25, 10.0, R::solve_32_33, D::capped);
    EXPECT_TRUE(c.matched);
    EXPECT_TRUE(c.capped);
    EXPECT_FALSE(c.clamped);
    EXPECT_EQ(c.state.durability, 1.0);
    EXPECT_NEAR(c.state.overlap_offset_m2, 10.0 - 5e-4, 1e-12);
    EXPECT_NEAR(c.normal_force_N, 500.0, 1e-8);
    EXPECT_NEAR(c.energy_J, 0.125, 1e-13);
    // The default is the cap.
    EXPECT_EQ(contact::TransitionParams{}.durability, D::capped);
  }
  {
    // eq34-literal: e_s = 1.25e-4 m² (D_c = 8 uncapped); capped: e = √(1.25e-7) m², force
    // 1e6 √(1.25e-7) = 353.553... N, energy 0.0625 J = β W/2.
    const auto c = run(0.25, 10.0, R::eq34_literal, D::capped);
    EXPECT_EQ(c.state.durability, 1.0);
    EXPECT_NEAR(c.normal_force_N, 353.5533905932738, 1e-8);
    EXPECT_NEAR(c.energy_J, 0.0625, 1e-13);
    EXPECT_NEAR(run(0.25, 10.0, R::eq34_literal, D::uncapped).state.durability, 8.0, 1e-12);
  }
  {
    // Capped and A_o ≥ 0 clamped: A_i = 3e-4 m² < 5e-4 m²: e = A_i, A_o = 0, D_c = 1, force
    // 300 N, energy 1e6 · 9e-8/2 = 0.045 J < β W.
    const auto c = run(0.25, 3e-4, R::solve_32_33, D::capped);
    EXPECT_TRUE(c.capped);
    EXPECT_TRUE(c.clamped);
    EXPECT_EQ(c.state.durability, 1.0);
    EXPECT_EQ(c.state.overlap_offset_m2, 0.0);
    EXPECT_NEAR(c.normal_force_N, 300.0, 1e-9);
    EXPECT_NEAR(c.energy_J, 0.045, 1e-14);
  }
  {
    // W = 4 J: e_s = 4e-3 m², D_c = 0.25 ≤ 1, so the cap changes nothing: force 1000 N, energy
    // 2 J. With A_i = 2e-3 m² (clamped, ≥ e_f): e = A_i, D_c = e_f/A_i = 0.5, force 1000 N,
    // energy 0.5 · 1e6 · 4e-6/2 = 1 J. With A_i = 5e-4 m² < e_f: uncapped D_c = 2; capped
    // D_c = 1, e = A_i, force 500 N, energy 0.125 J.
    const auto a = run(4.0, 10.0, R::solve_32_33, D::capped);
    EXPECT_FALSE(a.capped);
    EXPECT_NEAR(a.state.durability, 0.25, 1e-15);
    EXPECT_NEAR(a.normal_force_N, 1000.0, 1e-9);
    EXPECT_NEAR(a.energy_J, 2.0, 1e-12);
    const auto b = run(4.0, 2e-3, R::solve_32_33, D::capped);
    EXPECT_FALSE(b.capped);
    EXPECT_TRUE(b.clamped);
    EXPECT_NEAR(b.state.durability, 0.5, 1e-15);
    EXPECT_NEAR(b.normal_force_N, 1000.0, 1e-9);
    EXPECT_NEAR(b.energy_J, 1.0, 1e-12);
    const auto c = run(4.0, 5e-4, R::solve_32_33, D::capped);
    EXPECT_TRUE(c.capped);
    EXPECT_EQ(c.state.durability, 1.0);
    EXPECT_EQ(c.state.overlap_offset_m2, 0.0);
    EXPECT_NEAR(c.normal_force_N, 500.0, 1e-9);
    EXPECT_NEAR(c.energy_J, 0.125, 1e-13);
    EXPECT_NEAR(run(4.0, 5e-4, R::solve_32_33, D::uncapped).state.durability, 2.0, 1e-12);
  }
}

TEST(Transition, NoMatchForTensileFailureStartsForceFree) {
  contact::TransitionInput in;
  in.bond_normal_force_N = -5.0;  // tensile
  in.bond_normal_energy_J = 1.0;
  in.overlap_area_m2 = 0.3;
  in.normal_chord_m = 1.0;
  in.k_N_m2 = 1e6;
  in.mean_side_m = 1.0;
  const auto r = contact::bond_to_collision(in, {});
  EXPECT_FALSE(r.matched);
  EXPECT_DOUBLE_EQ(r.state.overlap_offset_m2, 0.3);  // A_o = A_i: no force, no energy
  contact::CollisionSpec spec;
  spec.k_N_m2 = 1e6;
  spec.mean_side_m = 1.0;
  EXPECT_DOUBLE_EQ(contact::collision_energy(spec, r.state, 0.3), 0.0);
}

TEST(Collision, ContainmentIsReportedNotSilentlyZero) {
  const Outline big = regular_polygon(6, 10.0);
  const Outline small = regular_polygon(4, 1.0);
  geom::Intersection x;
  contact::CollisionSpec spec;
  spec.k_N_m2 = 1e6;
  spec.mean_side_m = 5.0;
  const auto r = contact::collision_force(spec, {}, {big, small, Body{}, Body{}}, x);
  EXPECT_TRUE(r.overlap);
  EXPECT_TRUE(r.contained);
  EXPECT_NEAR(r.area_m2, 2.0, 1e-12);
}

// eq 21 as printed caps friction with min(m1, m2); for equal masses that stops the relative
// sliding twice over and reverses it. The default effective-mass cap brings it exactly to rest.
TEST(Collision, Eq21MinMassCapReversesSlidingForEqualMasses) {
  const Outline sq = {{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}};
  const Pose p1{}, p2{{0.0, 0.98}, 0.0};
  const Outline w1 = place(sq, p1), w2 = place(sq, p2);
  // Huge inertia: translation only, so the effective mass is m/2.
  const Body b1 = body_at(p1, 2.0, 1e30, Vec2(0.0, 0.0));
  const Body b2 = body_at(p2, 2.0, 1e30, Vec2(0.1, 0.0));
  for (const auto cap :
       {contact::FrictionCap::effective_mass, contact::FrictionCap::eq21_min_mass}) {
    contact::CollisionSpec spec;
    spec.k_N_m2 = 1e6;
    spec.mean_side_m = 1.0;
    spec.thickness_m = 1.0;
    spec.friction_coefficient = 1e6;  // Coulomb limit far above the cap
    spec.cap_time_s = 0.01;
    spec.cap = cap;
    spec.law = contact::FrictionLaw::eq21_cap;  // the printed law: the cap is reached exactly
    spec.mass1_kg = spec.mass2_kg = 2.0;
    geom::Intersection x;
    const auto r = contact::collision_force(spec, {}, {w1, w2, b1, b2}, x);
    const double dv =
        0.1 + spec.cap_time_s * (r.friction.force2_N.x() / 2.0 - r.friction.force1_N.x() / 2.0);
    if (cap == contact::FrictionCap::effective_mass) {
      EXPECT_NEAR(dv, 0.0, 1e-12);
    } else {
      EXPECT_NEAR(dv, -0.1, 1e-12);  // reversed
    }
  }
}

// The two shapes of eq 21-22 in the relative velocity v, against their formulas: the pair slides
// at v = 0.1 m/s along x, translation only (m_eff = m1 m2/(m1 + m2) = 1 kg), the Coulomb limit
// f_max = λ F_n is set to the linear rate's force m_eff v/τ = 10 N, where the two laws differ
// most: eq21-cap gives min(10, 10) = 10 N, the regularised law 10 tanh(1) N; at a tenth of the
// velocity the regularised law is within (1/10)²/3 of the linear rate (tanh x = x − x³/3 + ...).
TEST(Collision, RegularisedFrictionIsTanhOfTheCapWithTheSameSlopeAndLimit) {
  const Outline sq = {{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}};
  const Pose p1{}, p2{{0.0, 0.98}, 0.0};
  const Outline w1 = place(sq, p1), w2 = place(sq, p2);
  const double tau = 0.01, m_eff = 1.0;
  for (const double v : {0.1, 0.01}) {
    const Body b1 = body_at(p1, 2.0, 1e30, Vec2(0.0, 0.0));
    const Body b2 = body_at(p2, 2.0, 1e30, Vec2(v, 0.0));
    for (const auto law : {contact::FrictionLaw::eq21_cap, contact::FrictionLaw::regularised}) {
      contact::CollisionSpec spec;
      spec.k_N_m2 = 1e6;
      spec.mean_side_m = 1.0;
      spec.thickness_m = 1.0;
      spec.cap_time_s = tau;
      spec.law = law;
      geom::Intersection x;
      spec.friction_coefficient = 1.0;
      const double f_n = contact::collision_force(spec, {}, {w1, w2, b1, b2}, x).normal_force_N;
      ASSERT_GT(f_n, 0.0);
      spec.friction_coefficient = m_eff * 0.1 / tau / f_n;  // f_max = 10 N
      const auto r = contact::collision_force(spec, {}, {w1, w2, b1, b2}, x);
      const double f_max = 10.0, f_lin = m_eff * v / tau;
      const double want = law == contact::FrictionLaw::eq21_cap ? std::min(f_max, f_lin)
                                                                : f_max * std::tanh(f_lin / f_max);
      // Element 1 is dragged along +x by element 2 sliding past it; rounding only.
      EXPECT_NEAR(r.friction.force1_N.x(), want, 1e-12 * f_max);
      EXPECT_NEAR(r.friction.force1_N.y(), 0.0, 1e-12 * f_max);
      EXPECT_NEAR(r.friction_power_W, want * v, 1e-12 * f_max * v);
      if (v < 0.05) {
        EXPECT_NEAR(r.friction.force1_N.x() / f_lin, 1.0, 0.01 / 3.0 + 1e-6);
      }
    }
  }
}

TEST(Registry, NamesRoundTripAndCoverEveryEquation) {
  for (const auto& row : contact::transition_rule_names()) {
    EXPECT_EQ(contact::find_variant(contact::transition_rule_names(), row.name), row.value);
  }
  for (const auto& row : contact::transition_durability_names()) {
    EXPECT_EQ(contact::find_variant(contact::transition_durability_names(), row.name), row.value);
  }
  EXPECT_FALSE(contact::find_variant(contact::bond_normal_names(), "sideways").has_value());
  EXPECT_EQ(
      contact::variant_name(contact::bond_normal_names(), contact::BondNormal::element_centric),
      "element-centric");
  EXPECT_EQ(contact::laws().size(), 10u);
}

}  // namespace
}  // namespace qusi::testing
