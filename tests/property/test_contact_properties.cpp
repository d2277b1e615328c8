// Property tests of the contact laws (contact/): forces are exact gradients of their energies,
// action equals reaction, the laws are objective, dissipation is never negative, friction never
// reverses sliding, durability never increases, and the transition hits its targets.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "contact/bond.hpp"
#include "contact/collision.hpp"
#include "contact/failure.hpp"
#include "contact/transition.hpp"
#include "tests/support/contact_fixtures.hpp"

namespace qusi::testing {
namespace {

using contact::Body;
using contact::PairWrench;

// ---------------------------------------------------------------------------------------------
// Collision: generators and finite differences

struct CollisionCase {
  Outline local1, local2;
  Pose p1, p2;
  contact::CollisionSpec spec;
  contact::CollisionState state;
};

// Two random convex polygons (metre scale) with element 2 pushed into element 1 from a random
// direction, by a random fraction of the sum of their bounding radii.
rc::Gen<CollisionCase> gen_collision(double min_depth, double max_depth) {
  return rc::gen::exec([=] {
    CollisionCase cc;
    cc.local1 = *gen_convex(*rc::gen::inRange(5, 30) / 10.0);
    cc.local2 = *gen_convex(*rc::gen::inRange(5, 30) / 10.0);
    const double r1 = geom::max_vertex_distance(cc.local1, Vec2::Zero());
    const double r2 = geom::max_vertex_distance(cc.local2, Vec2::Zero());
    const double dir = *rc::gen::inRange(0, 6283) / 1000.0;
    const double frac =
        *rc::gen::inRange(static_cast<int>(min_depth * 1000), static_cast<int>(max_depth * 1000)) /
        1000.0;
    cc.p1 = {Vec2(*rc::gen::inRange(-50, 50) / 10.0, *rc::gen::inRange(-50, 50) / 10.0),
             *rc::gen::inRange(0, 6283) / 1000.0};
    cc.p2 = {cc.p1.c + frac * (r1 + r2) * Vec2(std::cos(dir), std::sin(dir)),
             *rc::gen::inRange(0, 6283) / 1000.0};
    cc.spec.k_N_m2 = 1.0e6 * *rc::gen::inRange(1, 100);
    cc.spec.mean_side_m =
        0.5 * (geom::mean_side_length(cc.local1) + geom::mean_side_length(cc.local2));
    cc.spec.thickness_m = 1.0;
    cc.state.durability = *rc::gen::inRange(10, 101) / 100.0;
    cc.state.overlap_offset_m2 = 0.0;
    return cc;
  });
}

contact::CollisionResult evaluate(const CollisionCase& cc, const Pose& p1, const Pose& p2,
                                  geom::Intersection& x, const Body* b1 = nullptr,
                                  const Body* b2 = nullptr) {
  const Outline w1 = place(cc.local1, p1);
  const Outline w2 = place(cc.local2, p2);
  contact::CollisionInput in{w1, w2, b1 ? *b1 : body_at(p1, 1.0, 1.0),
                             b2 ? *b2 : body_at(p2, 1.0, 1.0)};
  return contact::collision_force(cc.spec, cc.state, in, x);
}

double energy_at(const CollisionCase& cc, const Pose& p1, const Pose& p2) {
  geom::Intersection x;
  return evaluate(cc, p1, p2, x).energy_J;
}

// Generalised forces −∂W/∂(x1, y1, θ1, x2, y2, θ2) by Richardson-extrapolated central differences
// (steps h and h/2, error O(h⁴)) with h in metres and h/size in radians. The caller picks h from
// the length scale over which the energy changes (the overlap depth for a collision, the element
// size for a bond). Nearly parallel crossing sides magnify the higher derivatives of the overlap
// area by 1/angle, which is why plain central differences are not enough; rounding stays at
// O(1e-16 W/(h F)).
template <class EnergyFn>
std::array<double, 6> fd_wrench(EnergyFn energy, const Pose& p1, const Pose& p2, double size,
                                double h) {
  std::array<double, 6> g{};
  const auto central = [&](int i, double step) {
    const double angle = step / size;
    const auto shift = [&](double sgn) -> std::pair<Pose, Pose> {
      switch (i) {
        case 0:
          return {perturbed(p1, {sgn * step, 0}, 0), p2};
        case 1:
          return {perturbed(p1, {0, sgn * step}, 0), p2};
        case 2:
          return {perturbed(p1, {0, 0}, sgn * angle), p2};
        case 3:
          return {p1, perturbed(p2, {sgn * step, 0}, 0)};
        case 4:
          return {p1, perturbed(p2, {0, sgn * step}, 0)};
        default:
          return {p1, perturbed(p2, {0, 0}, sgn * angle)};
      }
    };
    const auto [ap, bp] = shift(1.0);
    const auto [am, bm] = shift(-1.0);
    const double denom = 2.0 * ((i == 2 || i == 5) ? angle : step);
    return -(energy(ap, bp) - energy(am, bm)) / denom;
  };
  for (int i = 0; i < 6; ++i) g[i] = (4.0 * central(i, 0.5 * h) - central(i, h)) / 3.0;
  return g;
}

// Relative error of a wrench against finite differences: forces relative to |F|, torques relative
// to |F| times the element size (the natural torque scale, so near-zero torques are not divided
// by zero).
double wrench_error(const PairWrench& w, const std::array<double, 6>& fd, double size) {
  const double f = std::max(w.force1_N.norm(), w.force2_N.norm());
  const double e_f1 = (w.force1_N - Vec2(fd[0], fd[1])).norm() / f;
  const double e_f2 = (w.force2_N - Vec2(fd[3], fd[4])).norm() / f;
  const double e_t1 = std::abs(w.torque1_N_m - fd[2]) / (f * size);
  const double e_t2 = std::abs(w.torque2_N_m - fd[5]) / (f * size);
  return std::max({e_f1, e_f2, e_t1, e_t2});
}

double pair_size(const CollisionCase& cc) {
  return std::max(geom::max_vertex_distance(cc.local1, Vec2::Zero()),
                  geom::max_vertex_distance(cc.local2, Vec2::Zero()));
}

RC_GTEST_PROP(CollisionProperty, ForceAndTorqueAreMinusEnergyGradient, ()) {
  const CollisionCase cc = *gen_collision(0.55, 0.98);
  geom::Intersection x;
  const auto r = evaluate(cc, cc.p1, cc.p2, x);
  RC_PRE(r.overlap && !r.contained && r.normal_force_N > 0.0);
  const double size = pair_size(cc);
  // A corner-first overlap has depth ~ sqrt(A): h = 1e-5 sqrt(A) keeps (h/depth)⁴ negligible.
  const auto fd = fd_wrench([&](const Pose& a, const Pose& b) { return energy_at(cc, a, b); },
                            cc.p1, cc.p2, size, 1e-5 * std::sqrt(r.area_m2));
  RC_CLASSIFY(x.n_crossings >= 4, "4+ crossings");
  RC_ASSERT(wrench_error(r.elastic, fd, size) <= 1e-6);
}

// Deep, nearly concentric overlaps of similar polygons: four or more boundary crossings.
RC_GTEST_PROP(CollisionProperty, GradientHoldsWithFourOrMoreCrossings, ()) {
  const int n = *rc::gen::inRange(3, 9);
  const double r = *rc::gen::inRange(5, 30) / 10.0;
  CollisionCase cc;
  cc.local1 = centred(regular_polygon(n, r));
  cc.local2 =
      centred(regular_polygon(*rc::gen::inRange(3, 9), r * *rc::gen::inRange(85, 115) / 100.0));
  cc.p1 = {Vec2::Zero(), *rc::gen::inRange(0, 6283) / 1000.0};
  cc.p2 = {Vec2(*rc::gen::inRange(-100, 100), *rc::gen::inRange(-100, 100)) * (r / 1000.0),
           *rc::gen::inRange(0, 6283) / 1000.0};
  cc.spec.k_N_m2 = 1e7;
  cc.spec.mean_side_m =
      0.5 * (geom::mean_side_length(cc.local1) + geom::mean_side_length(cc.local2));
  cc.spec.thickness_m = 1.0;
  geom::Intersection x;
  const auto res = evaluate(cc, cc.p1, cc.p2, x);
  RC_PRE(res.overlap && !res.contained && x.n_crossings >= 4 && res.normal_force_N > 0.0);
  const double size = pair_size(cc);
  const auto fd = fd_wrench([&](const Pose& a, const Pose& b) { return energy_at(cc, a, b); },
                            cc.p1, cc.p2, size, 1e-5 * std::sqrt(res.area_m2));
  // The summed force can nearly cancel for near-concentric pairs; measure against the force
  // scale of one chord instead (D_c k (A − A_o)/s̄ times the element size).
  const double scale = cc.spec.k_N_m2 * res.area_m2 / cc.spec.mean_side_m * size;
  std::array<double, 6> ours = {res.elastic.force1_N.x(), res.elastic.force1_N.y(),
                                res.elastic.torque1_N_m,  res.elastic.force2_N.x(),
                                res.elastic.force2_N.y(), res.elastic.torque2_N_m};
  for (int i = 0; i < 6; ++i) {
    const double denom = (i == 2 || i == 5) ? scale * size : scale;
    RC_ASSERT(std::abs(ours[i] - fd[i]) / denom <= 1e-6);
  }
}

RC_GTEST_PROP(CollisionProperty, ActionEqualsReactionAndNoNetTorque, ()) {
  const CollisionCase cc = *gen_collision(0.4, 0.98);
  const Body b1 = body_at(cc.p1, 2.0, 1.5, Vec2(0.3, -0.2), 0.4);
  const Body b2 = body_at(cc.p2, 1.0, 0.7, Vec2(-0.1, 0.5), -0.3);
  CollisionCase c2 = cc;
  c2.spec.friction_coefficient = 0.5;
  c2.spec.viscous_coefficient = 0.3;
  c2.spec.cap_time_s = 0.01;
  geom::Intersection x;
  const auto r = evaluate(c2, cc.p1, cc.p2, x, &b1, &b2);
  RC_PRE(r.overlap && !r.contained);
  for (const PairWrench* w : {&r.elastic, &r.friction, &r.viscous}) {
    const double f = std::max(1.0, w->force1_N.norm());
    RC_ASSERT((w->force1_N + w->force2_N).norm() <= 1e-12 * f);
    // Total torque about an arbitrary common point q (here the origin and a far point).
    for (const Vec2& q : {Vec2(0, 0), Vec2(37.0, -11.0)}) {
      const double t = w->torque1_N_m + geom::cross(b1.centroid_m - q, w->force1_N) +
                       w->torque2_N_m + geom::cross(b2.centroid_m - q, w->force2_N);
      RC_ASSERT(std::abs(t) <= 1e-11 * f * (1.0 + q.norm() + cc.p1.c.norm()));
    }
  }
}

RC_GTEST_PROP(CollisionProperty, ForceTurnsWithRotatedPair, ()) {
  const CollisionCase cc = *gen_collision(0.4, 0.98);
  geom::Intersection x;
  const auto r = evaluate(cc, cc.p1, cc.p2, x);
  RC_PRE(r.overlap && !r.contained);
  const double a = *rc::gen::inRange(0, 6283) / 1000.0;
  const Vec2 shift(*rc::gen::inRange(-100, 100) / 3.0, *rc::gen::inRange(-100, 100) / 3.0);
  const Pose q1{rotate(cc.p1.c, a) + shift, cc.p1.theta + a};
  const Pose q2{rotate(cc.p2.c, a) + shift, cc.p2.theta + a};
  const auto s = evaluate(cc, q1, q2, x);
  const double f = r.elastic.force1_N.norm();
  // Rounding in the placed coordinates (|c| up to ~40 m) limits agreement to ~1e-13 relative.
  RC_ASSERT((s.elastic.force1_N - rotate(r.elastic.force1_N, a)).norm() <= 1e-9 * f);
  RC_ASSERT(std::abs(s.elastic.torque1_N_m - r.elastic.torque1_N_m) <= 1e-9 * f * pair_size(cc));
  RC_ASSERT(std::abs(s.energy_J - r.energy_J) <= 1e-9 * r.energy_J);
}

RC_GTEST_PROP(CollisionProperty, DissipationIsNonNegativeAndMatchesWrenchPower, ()) {
  CollisionCase cc = *gen_collision(0.5, 0.98);
  cc.spec.friction_coefficient = *rc::gen::inRange(0, 100) / 100.0;
  cc.spec.viscous_coefficient = *rc::gen::inRange(0, 100) / 100.0;
  cc.spec.cap_time_s = 1e-3 * *rc::gen::inRange(1, 100);
  const Body b1 = body_at(cc.p1, *rc::gen::inRange(1, 10), *rc::gen::inRange(1, 10),
                          Vec2(*rc::gen::inRange(-10, 10), *rc::gen::inRange(-10, 10)) / 10.0,
                          *rc::gen::inRange(-10, 10) / 10.0);
  const Body b2 = body_at(cc.p2, *rc::gen::inRange(1, 10), *rc::gen::inRange(1, 10),
                          Vec2(*rc::gen::inRange(-10, 10), *rc::gen::inRange(-10, 10)) / 10.0,
                          *rc::gen::inRange(-10, 10) / 10.0);
  geom::Intersection x;
  const auto r = evaluate(cc, cc.p1, cc.p2, x, &b1, &b2);
  RC_PRE(r.overlap && !r.contained);
  RC_ASSERT(r.friction_power_W >= 0.0);
  RC_ASSERT(r.viscous_power_W >= 0.0);
  // The power the forces deliver to the bodies is exactly minus what the law says it dissipates.
  const double scale = 1e-12 * (1.0 + r.friction_power_W + r.viscous_power_W);
  RC_ASSERT(std::abs(r.friction.power_W(b1, b2) + r.friction_power_W) <= scale);
  RC_ASSERT(std::abs(r.viscous.power_W(b1, b2) + r.viscous_power_W) <= scale);
}

// One explicit step of the friction force alone changes the relative sliding velocity at the
// contact point; it may bring it to zero but never past zero (eq 21-22 cap).
RC_GTEST_PROP(CollisionProperty, FrictionNeverReversesSlidingWithinAStep, ()) {
  CollisionCase cc = *gen_collision(0.5, 0.98);
  cc.spec.friction_coefficient = *rc::gen::inRange(1, 200) / 100.0;
  cc.spec.cap_time_s = 1e-3 * *rc::gen::inRange(1, 1000);
  const double m1 = *rc::gen::inRange(1, 100) / 10.0, m2 = *rc::gen::inRange(1, 100) / 10.0;
  const double i1 = *rc::gen::inRange(1, 100) / 10.0, i2 = *rc::gen::inRange(1, 100) / 10.0;
  const Body b1 =
      body_at(cc.p1, m1, i1, Vec2(*rc::gen::inRange(-10, 10), *rc::gen::inRange(-10, 10)) / 10.0,
              *rc::gen::inRange(-10, 10) / 10.0);
  const Body b2 =
      body_at(cc.p2, m2, i2, Vec2(*rc::gen::inRange(-10, 10), *rc::gen::inRange(-10, 10)) / 10.0,
              *rc::gen::inRange(-10, 10) / 10.0);
  geom::Intersection x;
  const auto r = evaluate(cc, cc.p1, cc.p2, x, &b1, &b2);
  RC_PRE(r.overlap && !r.contained && r.normal_force_N > 0.0);
  const Vec2 xc = r.contact_point_m;
  const Vec2 t = geom::perp(r.normal);
  const double vt0 = (b2.point_velocity(xc) - b1.point_velocity(xc)).dot(t);
  RC_PRE(std::abs(vt0) > 1e-6);
  const double dt = cc.spec.cap_time_s;
  Body n1 = b1, n2 = b2;
  n1.velocity_m_s += dt * r.friction.force1_N / m1;
  n1.spin_rad_s += dt * r.friction.torque1_N_m / i1;
  n2.velocity_m_s += dt * r.friction.force2_N / m2;
  n2.spin_rad_s += dt * r.friction.torque2_N_m / i2;
  const double vt1 = (n2.point_velocity(xc) - n1.point_velocity(xc)).dot(t);
  // Same sign or zero (to rounding of a velocity of order 1 m/s), and never faster.
  RC_ASSERT(vt1 * vt0 >= -1e-12);
  RC_ASSERT(std::abs(vt1) <= std::abs(vt0) * (1.0 + 1e-12));
}

// ---------------------------------------------------------------------------------------------
// Bonds

struct BondCase {
  BondedPair bp;
  Pose p1, p2;  // stressed poses
  contact::BondSpec spec;
  double durability = 1.0;
  double size = 1.0;
};

rc::Gen<BondCase> gen_bond(contact::BondNormal normal, double max_strain,
                           contact::BondCouple couple) {
  return rc::gen::exec([=] {
    BondCase bc;
    const Outline poly = *gen_convex(*rc::gen::inRange(5, 30) / 10.0);
    const int side = *rc::gen::inRange(0, static_cast<int>(poly.size()));
    bc.bp = make_bonded_pair(poly, side, *rc::gen::inRange(50, 200) / 100.0,
                             *rc::gen::inRange(-50, 50) / 100.0);
    bc.size = geom::max_vertex_distance(poly, Vec2::Zero());
    const double e = max_strain * bc.size;
    const auto small = [&] { return *rc::gen::inRange(-1000, 1000) / 1000.0; };
    const Pose base1{Vec2(small() * 10, small() * 10), small() * 3};
    bc.p1 = base1;
    // Element 2 at rest relative to element 1, then disturbed.
    const Pose rest2{place_point(bc.bp.pose2.c, base1), base1.theta + bc.bp.pose2.theta};
    bc.p2 = perturbed(rest2, Vec2(small() * e, small() * e), small() * max_strain);
    bc.p1 = perturbed(bc.p1, Vec2(small() * e, small() * e), small() * max_strain);
    const auto n1 = static_cast<int>(bc.bp.local1.size());
    bc.spec.width_m = (bc.bp.local1[(side + 1) % n1] - bc.bp.local1[side]).norm();
    bc.spec.k_normal_N_m2 = 1e6 * *rc::gen::inRange(1, 100);
    bc.spec.k_shear_N_m2 =
        1e6 * *rc::gen::inRange(1, 100);  // ≠ k_n: exercises the orientation terms
    bc.spec.thickness_m = 1.0;
    bc.spec.normal = normal;
    bc.spec.couple = couple;
    bc.durability = *rc::gen::inRange(10, 101) / 100.0;
    return bc;
  });
}

contact::BondResult evaluate_bond(const BondCase& bc, const Pose& p1, const Pose& p2,
                                  const Body* b1 = nullptr, const Body* b2 = nullptr) {
  const Body d1 = b1 ? *b1 : body_at(p1, 1.0, 1.0);
  const Body d2 = b2 ? *b2 : body_at(p2, 1.0, 1.0);
  return contact::bond_force(bc.spec, bond_geometry(bc.bp, p1, p2, d1, d2), bc.durability);
}

// Either bond normal and either couple law (DESIGN.md item 3), drawn per test case.
contact::BondNormal any_normal() {
  return *rc::gen::element(contact::BondNormal::joint_centric,
                           contact::BondNormal::element_centric);
}
contact::BondCouple any_couple() {
  return *rc::gen::element(contact::BondCouple::distributed, contact::BondCouple::corner_springs);
}

// The wrench is −∇W_b to 1e-6 of the force scale (torques of the force times the size). fd_wrench
// is Richardson-extrapolated central differences with a step of 1e-6 of the element size: its
// truncation error is O(step⁴), negligible, and its rounding error is that of W over the step,
// ~1e-9 of the force (vertices ~10 m from the origin carry 1e-15 m of rounding against
// displacements of 1e-2 of the size). 1e-6 leaves a factor 1000 over that, while a missing
// orientation term is O(strain) = 1e-2 and corner forces of the wrong couple law are O(1) in the
// torques.
void check_bond_gradient(contact::BondNormal normal, contact::BondCouple couple) {
  const BondCase bc = *gen_bond(normal, 1e-2, couple);
  const auto r = evaluate_bond(bc, bc.p1, bc.p2);
  RC_PRE(r.elastic.force1_N.norm() > 0.0);
  const auto fd =
      fd_wrench([&](const Pose& a, const Pose& b) { return evaluate_bond(bc, a, b).energy_J; },
                bc.p1, bc.p2, bc.size, 1e-6 * bc.size);
  RC_ASSERT(wrench_error(r.elastic, fd, bc.size) <= 1e-6);
}

RC_GTEST_PROP(BondProperty, JointCentricForceIsMinusEnergyGradient, ()) {
  check_bond_gradient(contact::BondNormal::joint_centric, contact::BondCouple::distributed);
}

RC_GTEST_PROP(BondProperty, ElementCentricForceIsMinusEnergyGradient, ()) {
  check_bond_gradient(contact::BondNormal::element_centric, contact::BondCouple::distributed);
}

RC_GTEST_PROP(BondProperty, JointCentricCornerSpringsForceIsMinusEnergyGradient, ()) {
  check_bond_gradient(contact::BondNormal::joint_centric, contact::BondCouple::corner_springs);
}

RC_GTEST_PROP(BondProperty, ElementCentricCornerSpringsForceIsMinusEnergyGradient, ()) {
  check_bond_gradient(contact::BondNormal::element_centric, contact::BondCouple::corner_springs);
}

// W⊥_b (eq 33) is the k_n part of W_b: W_b − W⊥_b is the same bond's energy with k_n = 0.
RC_GTEST_PROP(BondProperty, NormalEnergyIsTheNormalSpringPart, ()) {
  const BondCase bc = *gen_bond(any_normal(), 1e-2, any_couple());
  const auto r = evaluate_bond(bc, bc.p1, bc.p2);
  BondCase shear_only = bc;
  shear_only.spec.k_normal_N_m2 = 0.0;
  const auto s = evaluate_bond(shear_only, bc.p1, bc.p2);
  RC_ASSERT(std::abs(r.energy_J - r.normal_energy_J - s.energy_J) <= 1e-12 * r.energy_J);
  RC_ASSERT(s.normal_energy_J == 0.0);
  RC_ASSERT(r.normal_energy_J >= 0.0);
}

// Eq 13 and eq 15-16 do not depend on the couple law: the corner forces sum to w_b D_b K Δ̄.
RC_GTEST_PROP(BondProperty, StressesAreTheSameForBothCouples, ()) {
  BondCase bc = *gen_bond(any_normal(), 1e-2, contact::BondCouple::distributed);
  const auto a = evaluate_bond(bc, bc.p1, bc.p2);
  bc.spec.couple = contact::BondCouple::corner_springs;
  const auto b = evaluate_bond(bc, bc.p1, bc.p2);
  const double scale = std::abs(a.sigma_n_Pa) + std::abs(a.sigma_s_Pa);
  RC_ASSERT(std::abs(a.sigma_n_Pa - b.sigma_n_Pa) <= 1e-12 * scale);
  RC_ASSERT(std::abs(a.sigma_s_Pa - b.sigma_s_Pa) <= 1e-12 * scale);
  RC_ASSERT(std::abs(a.normal_force_N - b.normal_force_N) <=
            1e-12 * scale * bc.spec.width_m * bc.spec.thickness_m);
}

RC_GTEST_PROP(BondProperty, ActionEqualsReactionAndNoNetTorque, ()) {
  BondCase bc = *gen_bond(any_normal(), 1e-2, any_couple());
  bc.spec.viscosity_N_s_m3 = 1e3;
  const Body b1 = body_at(bc.p1, 2.0, 1.0, Vec2(0.1, 0.2), 0.05);
  const Body b2 = body_at(bc.p2, 1.0, 3.0, Vec2(-0.3, 0.1), -0.02);
  const auto r = evaluate_bond(bc, bc.p1, bc.p2, &b1, &b2);
  for (const PairWrench* w : {&r.elastic, &r.viscous}) {
    const double f = std::max(1e-6, w->force1_N.norm());
    RC_ASSERT((w->force1_N + w->force2_N).norm() <= 1e-12 * f);
    for (const Vec2& q : {Vec2(0, 0), Vec2(-23.0, 41.0)}) {
      const double t = w->torque1_N_m + geom::cross(b1.centroid_m - q, w->force1_N) +
                       w->torque2_N_m + geom::cross(b2.centroid_m - q, w->force2_N);
      RC_ASSERT(std::abs(t) <= 1e-11 * f * (1.0 + q.norm() + bc.p1.c.norm() + bc.size));
    }
  }
}

// A rigid motion of a bonded pair at rest gives no bond force; a rigid motion of a stressed pair
// turns its force.
RC_GTEST_PROP(BondProperty, ObjectiveUnderRigidMotion, ()) {
  const BondCase bc = *gen_bond(any_normal(), 1e-2, any_couple());
  const double a = *rc::gen::inRange(0, 6283) / 1000.0;
  const Vec2 shift(*rc::gen::inRange(-100, 100) / 7.0, *rc::gen::inRange(-100, 100) / 7.0);
  const auto move = [&](const Pose& p) { return Pose{rotate(p.c, a) + shift, p.theta + a}; };
  const Pose rest1{};
  const Pose rest2 = bc.bp.pose2;
  const auto at_rest = evaluate_bond(bc, move(rest1), move(rest2));
  const double scale = bc.spec.k_normal_N_m2 * bc.spec.width_m * bc.size;  // force of unit strain
  RC_ASSERT(at_rest.elastic.force1_N.norm() <= 1e-12 * scale);
  RC_ASSERT(at_rest.energy_J <= 1e-20 * scale * bc.size);
  const auto r = evaluate_bond(bc, bc.p1, bc.p2);
  const auto s = evaluate_bond(bc, move(bc.p1), move(bc.p2));
  const double f = r.elastic.force1_N.norm();
  RC_ASSERT((s.elastic.force1_N - rotate(r.elastic.force1_N, a)).norm() <= 1e-8 * f);
  RC_ASSERT(std::abs(s.energy_J - r.energy_J) <= 1e-8 * r.energy_J);
}

// A relative rotation about the bond midpoint costs energy (no zero-energy hinge, DESIGN.md 3).
// Turning element 1 by +φ and element 2 by −φ about the midpoint moves the paired corners apart by
// Δ_1 = −Δ_2 = (R(−φ) − R(φ))(∓ w/2 t̂), |Δ_c| = w sin φ exactly, so W_b = c w D_b Δ_1ᵀKΔ_1 with
// c = 1/6 (distributed: (w D/6)(δ² − δ² + δ²) per component) or 1/2 (corner springs), bracketed
// by k_min and k_max. Tolerance 1e-9: vertex rounding (1e-16 of metre-scale positions) on
// displacements ≥ 1e-5 m.
RC_GTEST_PROP(BondProperty, CounterRotationAboutMidpointCostsEnergy, ()) {
  const auto couple = any_couple();
  const BondCase bc = *gen_bond(any_normal(), 1e-2, couple);
  const double phi = *rc::gen::inRange(1, 100) * 1e-5;  // rad
  const int n1 = static_cast<int>(bc.bp.local1.size());
  const Vec2 mid = 0.5 * (bc.bp.local1[bc.bp.side1] + bc.bp.local1[(bc.bp.side1 + 1) % n1]);
  const auto about_mid = [&](const Pose& p, double ang) {
    return Pose{mid + rotate(p.c - mid, ang), p.theta + ang};
  };
  const auto r = evaluate_bond(bc, about_mid(Pose{}, phi), about_mid(bc.bp.pose2, -phi));
  const double k_min = std::min(bc.spec.k_normal_N_m2, bc.spec.k_shear_N_m2);
  const double k_max = std::max(bc.spec.k_normal_N_m2, bc.spec.k_shear_N_m2);
  const double w = bc.spec.width_m;
  const double c = couple == contact::BondCouple::distributed ? 1.0 / 6.0 : 0.5;
  const double d2 = std::pow(w * std::sin(phi), 2);
  RC_ASSERT(r.energy_J >= c * w * bc.durability * k_min * d2 * (1.0 - 1e-9));
  RC_ASSERT(r.energy_J <= c * w * bc.durability * k_max * d2 * (1.0 + 1e-9));
}

RC_GTEST_PROP(BondProperty, ViscousDissipationIsNonNegativeAndZeroForRigidMotion, ()) {
  BondCase bc = *gen_bond(contact::BondNormal::joint_centric, 1e-2, any_couple());
  bc.spec.viscosity_N_s_m3 = *rc::gen::inRange(1, 1000) * 10.0;
  const Body b1 =
      body_at(bc.p1, 2.0, 1.0, Vec2(*rc::gen::inRange(-9, 9), 0.3), 0.1 * *rc::gen::inRange(-9, 9));
  const Body b2 = body_at(bc.p2, 1.0, 3.0, Vec2(-0.3, *rc::gen::inRange(-9, 9)), -0.02);
  const auto r = evaluate_bond(bc, bc.p1, bc.p2, &b1, &b2);
  RC_ASSERT(r.viscous_power_W >= 0.0);
  RC_ASSERT(std::abs(r.viscous.power_W(b1, b2) + r.viscous_power_W) <=
            1e-12 * (1.0 + r.viscous_power_W));
  // Rigid rotation of the pair about the origin at rate w: point velocities agree at coincident
  // corners, so only the (small) corner separation is damped.
  const double w = 0.3;
  const auto rigid = [&](const Pose& p) { return body_at(p, 1.0, 1.0, w * geom::perp(p.c), w); };
  const Pose rest2 = bc.bp.pose2;
  const auto g = bond_geometry(bc.bp, Pose{}, rest2, rigid(Pose{}), rigid(rest2));
  const auto rv = contact::bond_force(bc.spec, g, 1.0);
  RC_ASSERT(rv.viscous_power_W <= 1e-20 * bc.spec.viscosity_N_s_m3);
}

// ---------------------------------------------------------------------------------------------
// Durability, transition, weakening

rc::Gen<contact::Strength> gen_strength() {
  return rc::gen::exec([] {
    contact::Strength s;
    s.compressive_Pa = 1e5 * *rc::gen::inRange(1, 100);
    s.tensile_Pa = -1e5 * *rc::gen::inRange(1, 100);
    s.friction_coefficient = *rc::gen::inRange(1, 150) / 100.0;
    s.failure_rate_per_s = *rc::gen::inRange(1, 1000) / 100.0;
    s.mode = *rc::gen::element(contact::DurabilityMode::gradual, contact::DurabilityMode::abrupt);
    s.threshold = *rc::gen::inRange(0, 50) / 100.0;
    return s;
  });
}

RC_GTEST_PROP(DurabilityProperty, NeverIncreasesAndStopsAtThreshold, ()) {
  const contact::Strength s = *gen_strength();
  const double d0 = s.threshold + (1.0 - s.threshold) * *rc::gen::inRange(1, 1001) / 1000.0;
  const double sn = 1e5 * *rc::gen::inRange(-200, 200);
  const double ss = 1e5 * *rc::gen::inRange(-200, 200);
  const double dt = 1e-3 * *rc::gen::inRange(1, 1000);
  const auto step = contact::advance_durability(d0, sn, ss, s, dt);
  RC_ASSERT(step.durability <= d0);
  RC_ASSERT(step.durability >= s.threshold);
  RC_ASSERT(step.rate_per_s <= 0.0);
  RC_ASSERT(step.failed ==
            (step.durability <= s.threshold && step.mode != contact::FailureMode::none));
}

RC_GTEST_PROP(WeakeningProperty, CollisionDurabilityMonotoneAndResidualBelowThreshold, ()) {
  contact::WeakeningParams p;
  p.gamma = *rc::gen::inRange(1, 300) / 100.0;
  p.residual_threshold = *rc::gen::inRange(1, 50) / 100.0;
  const double sc = 1e5 * *rc::gen::inRange(1, 100), st = -1e5 * *rc::gen::inRange(1, 100);
  double d = *rc::gen::inRange(1, 150) / 100.0;
  for (int i = 0; i < 50; ++i) {
    const double sn = 1e5 * *rc::gen::inRange(-100, 200);
    const auto w = contact::advance_collision_durability(d, sn, sc, st, 2.0, p, 0.05);
    RC_ASSERT(w.durability <= d);
    if (d <= p.residual_threshold) {
      RC_ASSERT(w.durability == d);  // residual: no further loss of stiffness
      RC_ASSERT(w.reset_offset == (sn > sc * d));
    } else {
      RC_ASSERT(!w.reset_offset);
      RC_ASSERT(w.durability >= p.residual_threshold);
    }
    d = w.durability;
  }
}

// Random bond states and collision geometry: the transition imposes α F⊥_b exactly and β W⊥_b
// unless that would need A_o < 0, in which case the energy is below β W⊥_b.
RC_GTEST_PROP(TransitionProperty, HitsForceAndEnergyTargets, ()) {
  contact::TransitionInput in;
  in.bond_normal_force_N = 1e3 * *rc::gen::inRange(1, 10000);
  in.bond_normal_energy_J = 1e1 * *rc::gen::inRange(1, 10000);
  in.overlap_area_m2 = 1e-4 * *rc::gen::inRange(1, 10000);
  in.normal_chord_m = 1e-2 * *rc::gen::inRange(1, 1000);
  in.k_N_m2 = 1e6 * *rc::gen::inRange(1, 1000);
  in.mean_side_m = 1e-2 * *rc::gen::inRange(10, 1000);
  contact::TransitionParams p;
  p.alpha = *rc::gen::inRange(1, 101) / 100.0;
  p.beta = *rc::gen::inRange(1, 101) / 100.0;
  p.durability = contact::TransitionDurability::uncapped;  // the plain solution of eq 32-33
  const auto r = contact::bond_to_collision(in, p);
  RC_ASSERT(r.matched);
  RC_ASSERT(r.state.overlap_offset_m2 >= 0.0);
  RC_ASSERT(std::abs(r.normal_force_N - p.alpha * in.bond_normal_force_N) <=
            1e-12 * p.alpha * in.bond_normal_force_N);
  const double target = p.beta * in.bond_normal_energy_J;
  if (r.clamped) {
    RC_ASSERT(r.energy_J < target);
  } else {
    RC_ASSERT(std::abs(r.energy_J - target) <= 1e-12 * target);
  }
  // The same state seen through eq 31 directly. A_i − A_o is recomputed from the stored A_o, so
  // it carries a rounding error of ~ε A_i: relative 2ε A_i/(A_i − A_o) in the squared excess.
  contact::CollisionSpec spec;
  spec.k_N_m2 = in.k_N_m2;
  spec.mean_side_m = in.mean_side_m;
  const double excess = in.overlap_area_m2 - r.state.overlap_offset_m2;
  const double tol = 8.0 * 2.2e-16 * (in.overlap_area_m2 / excess) * r.energy_J;
  RC_ASSERT(std::abs(contact::collision_energy(spec, r.state, in.overlap_area_m2) - r.energy_J) <=
            tol);
}

RC_GTEST_PROP(TransitionProperty, Eq34LiteralGivesHalfTheEnergy, ()) {
  contact::TransitionInput in;
  in.bond_normal_force_N = 1e6;
  in.bond_normal_energy_J = 1e3 * *rc::gen::inRange(1, 100);
  in.overlap_area_m2 = 10.0;  // large: no clamp
  in.normal_chord_m = 1e-2 * *rc::gen::inRange(10, 1000);
  in.k_N_m2 = 1e8;
  in.mean_side_m = 5.0;
  contact::TransitionParams p;
  p.alpha = *rc::gen::inRange(1, 101) / 100.0;
  p.beta = *rc::gen::inRange(1, 101) / 100.0;
  p.rule = contact::TransitionRule::eq34_literal;
  p.durability = contact::TransitionDurability::uncapped;
  const auto r = contact::bond_to_collision(in, p);
  RC_PRE(!r.clamped);
  RC_ASSERT(std::abs(r.normal_force_N - p.alpha * in.bond_normal_force_N) <=
            1e-12 * in.bond_normal_force_N);
  const double half = 0.5 * p.beta * in.bond_normal_energy_J;
  RC_ASSERT(std::abs(r.energy_J - half) <= 1e-12 * half);
}

// The default D_c ≤ 1 (contact/transition.hpp): for random bond states and either rule, D_c ≤ 1,
// A_o ≥ 0, force ≤ α F⊥_b and energy ≤ the rule's energy target (β W⊥_b, or β W⊥_b/2 for
// eq34-literal); when the plain solution already has D_c ≤ 1 it is returned unchanged, and when
// the cap acts without the A_o clamp the energy target is met exactly.
RC_GTEST_PROP(TransitionProperty, CappedDurabilityNeverExceedsOneNorTheEnergyTarget, ()) {
  contact::TransitionInput in;
  in.bond_normal_force_N = 1e3 * *rc::gen::inRange(1, 10000);
  in.bond_normal_energy_J = 1e1 * *rc::gen::inRange(1, 10000);
  in.overlap_area_m2 = 1e-4 * *rc::gen::inRange(1, 10000);
  in.normal_chord_m = 1e-2 * *rc::gen::inRange(1, 1000);
  in.k_N_m2 = 1e6 * *rc::gen::inRange(1, 1000);
  in.mean_side_m = 1e-2 * *rc::gen::inRange(10, 1000);
  contact::TransitionParams p;
  p.alpha = *rc::gen::inRange(1, 101) / 100.0;
  p.beta = *rc::gen::inRange(1, 101) / 100.0;
  if (*rc::gen::arbitrary<bool>()) p.rule = contact::TransitionRule::eq34_literal;
  const auto r = contact::bond_to_collision(in, p);
  contact::TransitionParams pu = p;
  pu.durability = contact::TransitionDurability::uncapped;
  const auto u = contact::bond_to_collision(in, pu);
  RC_ASSERT(r.matched);
  RC_ASSERT(r.state.durability <= 1.0);
  RC_ASSERT(r.state.overlap_offset_m2 >= 0.0);
  const double target = (p.rule == contact::TransitionRule::eq34_literal ? 0.5 : 1.0) * p.beta *
                        in.bond_normal_energy_J;
  // Rounding: a few operations on each side, ~1e-15 relative.
  RC_ASSERT(r.energy_J <= target * (1.0 + 1e-12));
  RC_ASSERT(r.normal_force_N <= p.alpha * in.bond_normal_force_N * (1.0 + 1e-12));
  RC_CLASSIFY(r.capped, "capped");
  if (u.state.durability <= 1.0) {
    RC_ASSERT(!r.capped);
    RC_ASSERT(r.state.durability == u.state.durability);
    RC_ASSERT(r.state.overlap_offset_m2 == u.state.overlap_offset_m2);
  } else {
    RC_ASSERT(r.capped);
    RC_ASSERT(r.state.durability == 1.0);
    if (!r.clamped) RC_ASSERT(std::abs(r.energy_J - target) <= 1e-12 * target);
  }
}

}  // namespace
}  // namespace qusi::testing
