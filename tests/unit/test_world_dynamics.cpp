// Physical pins of the model's right-hand side and discrete step (core/model/world_dynamics):
// directions of forcing and Coriolis, the energy budget of a bonded pair, bond failure and its
// energy accounting, control elements, and the two equations of motion.
#include <gtest/gtest.h>

#include <cmath>

#include "cases/builders.hpp"
#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/world.hpp"
#include "core/model/world_dynamics.hpp"
#include "integrators/driver.hpp"
#include "integrators/registry.hpp"
#include "integrators/text_euler.hpp"

namespace qusi::model {
namespace {

WorldSpec hexagon_row(int count, double gap_m, double lat_deg = 80.0) {
  WorldSpec ws;
  const cases::BuilderParams p{
      {"count", count}, {"gap_m", gap_m}, {"lat_deg", lat_deg}, {"side_m", 1000.0}};
  ws.elements = make_elements(cases::build_elements("hexagon-row", p, ws.params.planet.radius_m),
                              ws.params.planet.radius_m);
  ws.params.coriolis = false;
  return ws;
}

Vec2 velocity_en(const World& w, int e, const Vector& y) {
  return velocity_en_from_omega(w.attitude(e, 0.0, y), w.omega(e, 0.0, y),
                                w.params().planet.radius_m);
}

TEST(WorldDynamics, WindFromTheWestPushesEast) {
  WorldSpec ws = hexagon_row(1, 0.0);
  FieldConfig wind;
  wind.label = "wind";
  wind.uniform = {10.0, 0.0};
  ws.forcing.wind = make_forcing_field(wind);
  World world(std::move(ws));
  WorldDynamics dyn(world);
  Vector y = world.initial_state(), f;
  dyn.rhs(0.0, y, f);
  // dΩ/dt maps to an eastward acceleration: apply it for a tiny step and read the velocity.
  y.segment<3>(world.layout().omega_offset()) += 1.0 * f.segment<3>(world.layout().omega_offset());
  const Vec2 v = velocity_en(world, 0, y);
  // ρ C A |W| W / m = 1.3·1.2e-3·100 / (900·1) = 1.73e-4 m/s² along east.
  EXPECT_NEAR(v.x(), 1.3 * 1.2e-3 * 100.0 / 900.0, 1e-9);
  EXPECT_NEAR(v.y(), 0.0, 1e-12);
  EXPECT_GT(f[world.layout().aux_offset() + static_cast<int>(Channel::wind_work)], -1e-300);
}

// Northern hemisphere: Coriolis turns a moving floe to the right (clockwise inertial circles).
TEST(WorldDynamics, CoriolisTurnsRightInTheNorth) {
  WorldSpec ws = hexagon_row(1, 0.0, 60.0);
  ws.params.coriolis = true;
  ws.elements[0].omega0_rad_s =
      omega_from_velocity(ws.elements[0].attitude0, {0.1, 0.0}, 0.0, ws.params.planet.radius_m);
  World world(std::move(ws));
  WorldDynamics dyn(world);
  Vector y = world.initial_state(), f;
  dyn.rhs(0.0, y, f);
  y.segment<3>(world.layout().omega_offset()) +=
      100.0 * f.segment<3>(world.layout().omega_offset());
  const Vec2 v = velocity_en(world, 0, y);
  const double fcor = 2.0 * 7.2921159e-5 * std::sin(geom::deg_to_rad(60.0));
  EXPECT_LT(v.y(), 0.0);                          // eastward motion deflected south
  EXPECT_NEAR(v.y(), -fcor * 0.1 * 100.0, 1e-7);  // dv = −f u dt
}

// Two bonded hexagons pulled apart: the bond pulls them back; with the text's scheme the energy
// budget closes to its first-order error, which halves with dt.
TEST(WorldDynamics, BondedPairOscillatesAndBudgetConvergesFirstOrder) {
  double residual[2];
  for (int run = 0; run < 2; ++run) {
    WorldSpec ws = hexagon_row(2, 0.0);
    const double radius = ws.params.planet.radius_m;
    ws.elements[1].omega0_rad_s =
        omega_from_velocity(ws.elements[1].attitude0, geom::Vec2(0.0, 0.0), 0.0, radius);
    // Element 1 moves away from element 0 along the row at 0.01 m/s.
    const Vec3 c0 = geom::centroid_unit(ws.elements[0].attitude0);
    const Vec3 c1 = geom::centroid_unit(ws.elements[1].attitude0);
    const Mat3 enu = geom::east_north_up(c1);
    const Vec3 away = (c1 - c0).normalized();
    ws.elements[1].omega0_rad_s =
        omega_from_velocity(ws.elements[1].attitude0,
                            0.01 * Vec2(away.dot(enu.col(0)), away.dot(enu.col(1))), 0.0, radius);
    World world(std::move(ws));
    ASSERT_EQ(world.bonds().size(), 1u);
    WorldDynamics dyn(world);
    Vector y = world.initial_state();
    const EnergySnapshot e0 = dyn.energies(0.0, y);
    integrators::TextEuler st;
    const double dt = run == 0 ? 0.02 : 0.01;
    integrators::integrate(st, dyn, y, 0.0, 20.0, dt);
    const EnergySnapshot e = dyn.energies(20.0, y);
    EXPECT_GT(e.bond_J, 0.0);  // the bond has been stretched
    residual[run] = (e.total_J() - e0.total_J()) - e.inputs_J() + e.losses_J();
    EXPECT_LT(std::abs(residual[run]), 1e-2 * e0.total_J());
  }
  // First order: halving dt halves the residual (ratio 2 within 10 %).
  EXPECT_NEAR(residual[0] / residual[1], 2.0, 0.2);
}

// A bond pulled by a prescribed element fails in tension; the energy released is accounted
// (budget closes), an event is logged, and no collision contact replaces it.
TEST(WorldDynamics, TensileFailureIsLoggedAndAccounted) {
  double gap[2];
  const double dts[2] = {0.01, 0.0025};
  for (int run = 0; run < 2; ++run) {
    WorldSpec ws = hexagon_row(2, 0.0);
    const double radius = ws.params.planet.radius_m;
    ws.params.bond.strength.tensile_Pa = -1e3;
    ws.params.bond.strength.mode = contact::DurabilityMode::abrupt;
    ws.motion = {Motion::fixed, Motion::prescribed};
    const Vec3 c0 = geom::centroid_unit(ws.elements[0].attitude0);
    const Vec3 c1 = geom::centroid_unit(ws.elements[1].attitude0);
    const Mat3 enu = geom::east_north_up(c1);
    const Vec3 away = (c1 - c0).normalized();
    ws.prescribed_omega = {
        Vec3::Zero(),
        omega_from_velocity(ws.elements[1].attitude0,
                            0.01 * Vec2(away.dot(enu.col(0)), away.dot(enu.col(1))), 0.0, radius)};
    World world(std::move(ws));
    ASSERT_EQ(world.bonds().size(), 1u);
    WorldDynamics dyn(world);
    Vector y = world.initial_state();
    integrators::TextEuler st;
    integrators::integrate(st, dyn, y, 0.0, 1.0, dts[run]);
    ASSERT_EQ(world.events().size(), 1u);
    EXPECT_EQ(world.events()[0].mode, contact::FailureMode::tension);
    EXPECT_FALSE(world.events()[0].became_collision);
    EXPECT_TRUE(world.bonds().empty());
    // σ_n = −k* δ / h reaches σ_t = −1 kPa at δ = σ h / k* with k* = E h / (2 d), d = 500√3 m:
    // δ = 1.73 mm, t = δ / v = 0.173 s, seen at the end of the step that crosses it.
    const double t_fail = 1e3 * 2.0 * 500.0 * std::sqrt(3.0) / 1e9 / 0.01;
    EXPECT_GE(world.events()[0].t_s, t_fail - 1e-9);
    EXPECT_LE(world.events()[0].t_s, t_fail + dts[run] + 1e-9);
    // Nothing else moves: the work of the prescribed element went into the bond and then out
    // through the damage channel. The work is integrated by forward Euler, ½kv²N(N−1)dt² against
    // ½kv²N²dt² stored: a relative gap of 1/N = dt/t_fail, first order in dt.
    const EnergySnapshot e = dyn.energies(1.0, y);
    const double w_in = e.channels_J[static_cast<int>(Channel::prescribed_work)];
    gap[run] = (world.damage_loss_J() - w_in) / world.damage_loss_J();
    EXPECT_GT(gap[run], 0.0);
    EXPECT_LT(gap[run], 1.2 * dts[run] / t_fail);
  }
  EXPECT_NEAR(gap[0] / gap[1], 4.0, 0.6);  // first order: dt/4 gives a quarter of the gap
}

// A control element holds the target normal stress on its bonded face (Sect. 2.5).
TEST(WorldDynamics, ControlElementStressConvergesToTarget) {
  WorldSpec ws = hexagon_row(2, 0.0);
  ws.elements[0].kind = ElementKind::coast;
  ws.elements[1].kind = ElementKind::control;
  ws.params.control.target_stress_Pa = 5e4;
  ws.params.control.gain = 1.0;
  ws.params.control.damping_rate_per_s = 2.0;
  World world(std::move(ws));
  ASSERT_EQ(world.bonds().size(), 1u);
  EXPECT_TRUE(world.bonds()[0].permanent);
  WorldDynamics dyn(world);
  Vector y = world.initial_state();
  integrators::TextEuler st;
  integrators::integrate(st, dyn, y, 0.0, 60.0, 0.01);
  const auto rows = dyn.contact_rows(60.0, y);
  ASSERT_EQ(rows.size(), 1u);
  // Converged to 0.1 % (the damped approach has time constant ~1/c = 0.5 s; 60 s is 120 of them).
  EXPECT_NEAR(rows[0].sigma_n_Pa, 5e4, 50.0);
}

// Unit vector in east/north at element `from`'s centroid pointing towards element `to`.
Vec2 towards_en(const WorldSpec& ws, int from, int to) {
  const Vec3 c0 = geom::centroid_unit(ws.elements[from].attitude0);
  const Vec3 c1 = geom::centroid_unit(ws.elements[to].attitude0);
  const Mat3 enu = geom::east_north_up(c0);
  const Vec3 d = (c1 - c0).normalized();
  return Vec2(d.dot(enu.col(0)), d.dot(enu.col(1))).normalized();
}

// The control channels' power (Sect. 2.5, issue 11) against the control forces by hand, with the
// control element in either place of its bond (e_i: force in its own plane; e_j: mapped by Rᵀ
// and ξ). The bond starts unstretched (σ_n = 0), so the traction is σ_target (1 + κ) over
// w_b h = 1000 m × 1 m, along the bond normal, towards the neighbour. Control element velocity:
// u = 0.3 m/s towards the neighbour plus 0.2 m/s across, spin 2e-4 rad/s. Hand values:
//   traction power  P_t = σ_target (1 + κ) w_b h u
//   damping loss    P_d = c (m |V|² + I ω_z²), m = ρ h (3√3/2) s², I = ρ h (5√3/8) s⁴.
TEST(WorldDynamics, ControlChannelsBookTractionWorkAndDampingLoss) {
  const double sigma = 2e4, kappa = 0.5, c = 3.0, u = 0.3, across = 0.2, spin = 2e-4;
  const double s = 1000.0, rho_h = 900.0;
  const double traction_power = sigma * (1.0 + kappa) * s * 1.0 * u;
  const double mass = rho_h * 1.5 * std::sqrt(3.0) * s * s;
  const double inertia = rho_h * 0.625 * std::sqrt(3.0) * s * s * s * s;
  const double damping_power = c * (mass * (u * u + across * across) + inertia * spin * spin);
  for (const int control : {0, 1}) {
    WorldSpec ws = hexagon_row(2, 0.0);
    const int other = 1 - control;
    ws.elements[other].kind = ElementKind::coast;
    ws.elements[control].kind = ElementKind::control;
    ws.params.control = {sigma, kappa, c};
    const Vec2 t = towards_en(ws, control, other);
    const Vec2 v = u * t + across * Vec2(-t.y(), t.x());
    ws.elements[control].omega0_rad_s =
        omega_from_velocity(ws.elements[control].attitude0, v, spin, ws.params.planet.radius_m);
    World world(std::move(ws));
    ASSERT_EQ(world.bonds().size(), 1u);
    WorldDynamics dyn(world);
    const Vector y = world.initial_state();
    Vector f;
    dyn.rhs(0.0, y, f, kControl);
    const int aux = world.layout().aux_offset();
    // Sphere: the bond normal and the centroid line differ by O(L/R) ~ 1.6e-4 rad, a relative
    // O(1e-8) in the cosine, and the element's mass and inertia (from its outline on the sphere)
    // differ from the flat hexagon's by O((L/R)²) ~ 3e-8 relative; 1e-7 leaves room for both.
    EXPECT_NEAR(f[aux + static_cast<int>(Channel::control_traction_work)], traction_power,
                1e-7 * traction_power)
        << "control element " << control;
    EXPECT_NEAR(f[aux + static_cast<int>(Channel::control_damping_loss)], damping_power,
                1e-7 * damping_power)
        << "control element " << control;
    EXPECT_TRUE(is_loss(Channel::control_damping_loss));
    EXPECT_FALSE(is_loss(Channel::control_traction_work));
    // The kControl group moves nothing else: every other channel is zero.
    for (int ch = 0; ch < kChannelCount; ++ch) {
      const auto cc = static_cast<Channel>(ch);
      if (cc == Channel::control_traction_work || cc == Channel::control_damping_loss) continue;
      EXPECT_EQ(f[aux + ch], 0.0) << to_string(cc);
    }
  }
}

// Control element, free ice element, coast element in a row (Sect. 2.5): the control element
// drives the pair of bonds to σ_target. Closed form at rest: each bond is compressed uniformly
// to σ_n = k* δ/h = σ_target, so it stores W = ½ k* w δ² = w σ² h d/E (k* = E h/(2d), d = 500√3 m
// the apothem), and the net control work (traction work − damping loss) is 2W. The budget
// closes with the high-order adaptive integrator to its tolerance.
TEST(WorldDynamics, ControlDrivenRowBudgetClosesAndNetWorkIsStoredBondEnergy) {
  const double sigma = 2e4;
  WorldSpec ws = hexagon_row(3, 0.0);
  ws.elements[0].kind = ElementKind::control;
  ws.elements[2].kind = ElementKind::coast;
  ws.params.control = {sigma, 1.0, 2.0};
  World world(std::move(ws));
  ASSERT_EQ(world.bonds().size(), 2u);
  WorldDynamics dyn(world);
  Vector y = world.initial_state();
  const EnergySnapshot e0 = dyn.energies(0.0, y);
  const auto st = integrators::make_stepper("arkode-erk-adaptive");
  const double t_end = 200.0;
  integrators::integrate(*st, dyn, y, 0.0, t_end, 0.05);
  const EnergySnapshot e = dyn.energies(t_end, y);
  const double traction = e.channels_J[static_cast<int>(Channel::control_traction_work)];
  const double damping = e.channels_J[static_cast<int>(Channel::control_damping_loss)];
  const double residual = (e.total_J() - e0.total_J()) - e.inputs_J() + e.losses_J();
  const double scale = std::max({traction, damping, e.total_J()});
  // rtol 1e-8 per step over ~4000 steps of a smooth, damped motion: 1e-6 of the largest term
  // is a hundredfold above the accumulated error and far below the ~1e0 of the unbooked traction.
  EXPECT_LT(std::abs(residual), 1e-6 * scale) << "residual " << residual << " J";
  EXPECT_GT(damping, 0.0);
  const double d = 500.0 * std::sqrt(3.0);
  const double w_bond = 1000.0 * sigma * sigma * 1.0 * d / 1e9;
  // 200 s is 400 damping times: the rest state is reached to far below 1e-4.
  EXPECT_NEAR(e.bond_J, 2.0 * w_bond, 1e-4 * w_bond);
  EXPECT_NEAR(traction - damping, 2.0 * w_bond, 1e-4 * w_bond);
  EXPECT_LT(e.kinetic_J, 1e-6 * w_bond);
}

// The paper's eq 37 drops the gyroscopic term: a spinning free floe leaves its great circle;
// the rigid-body equations keep it on it (DESIGN.md "Two formulations").
TEST(WorldDynamics, SpinningDriftStaysOnGreatCircleOnlyWithRigidEquations) {
  double off[2];
  for (int k = 0; k < 2; ++k) {
    WorldSpec ws = hexagon_row(1, 0.0, 10.0);
    ws.params.equations = k == 0 ? Equations::rigid : Equations::paper;
    const double radius = ws.params.planet.radius_m;
    ws.elements[0].omega0_rad_s =
        omega_from_velocity(ws.elements[0].attitude0, {0.1, 0.0}, 1e-3, radius);
    const Vec3 c0 = geom::centroid_unit(ws.elements[0].attitude0);
    // The great circle through c0 heading east: its pole is c0 × east.
    const Vec3 pole = c0.cross(geom::east_north_up(c0).col(0)).normalized();
    World world(std::move(ws));
    WorldDynamics dyn(world);
    Vector y = world.initial_state();
    integrators::TextEuler st;
    integrators::integrate(st, dyn, y, 0.0, 2000.0, 1.0);
    off[k] = radius * std::abs(geom::centroid_unit(world.attitude(0, 2000.0, y)).dot(pole));
  }
  // Paper: a small circle of radius ~ v/Ω_z = 100 m: after 2000 s (a third of a turn) the floe is
  // ~ tens of metres off the great circle. Rigid: only the scheme's error.
  EXPECT_GT(off[1], 20.0);
  EXPECT_LT(off[0], 0.1 * off[1]);
}

}  // namespace
}  // namespace qusi::model
