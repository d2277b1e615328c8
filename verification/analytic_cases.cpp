#include "verification/analytic_cases.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>

#include "cases/case_library.hpp"
#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/errors.hpp"
#include "integrators/driver.hpp"
#include "verification/point_mass.hpp"

namespace qusi::verification {

namespace {

using geom::Mat3;
using geom::Quat;
using geom::Vec2;
using geom::Vec3;
using model::Vector;
using model::World;

// Properties of the builder's regular hexagon from its parameters alone (not from the model),
// so that a reference never reuses what it checks.
struct Hexagon {
  double side_m, thickness_m, density_kg_m3, youngs_Pa;
  double area_m2() const { return 1.5 * std::sqrt(3.0) * side_m * side_m; }
  double mass_kg() const { return density_kg_m3 * thickness_m * area_m2(); }
  double apothem_m() const { return 0.5 * std::sqrt(3.0) * side_m; }
  /// Polar moment of the lamina about its centre: (5√3/8) s⁴ ρ h.
  double spin_inertia_kg_m2() const {
    return 0.625 * std::sqrt(3.0) * std::pow(side_m, 4) * density_kg_m3 * thickness_m;
  }
  /// Bond stiffness of two identical hexagons sharing a side: eq 9 with d = apothem, times w_b.
  double bond_stiffness_N_m() const {
    return youngs_Pa * thickness_m / (2.0 * apothem_m()) * side_m;
  }
};

double param(const cases::CaseConfig& c, const char* key, double fallback) {
  auto it = c.elements.builder_params.find(key);
  return it == c.elements.builder_params.end() ? fallback : it->second;
}

Hexagon hexagon(const cases::CaseConfig& c) {
  return {param(c, "side_m", 1000.0), param(c, "thickness_m", 1.0), model::Material{}.density_kg_m3,
          param(c, "youngs_modulus_Pa", 1.0e9)};
}

// The builder's square (square-row) from its parameters alone, like Hexagon.
struct Square {
  double side_m, thickness_m, density_kg_m3, youngs_Pa;
  double mass_kg() const { return density_kg_m3 * thickness_m * side_m * side_m; }
  /// Polar moment of the lamina about its centre: m (a² + a²)/12.
  double spin_inertia_kg_m2() const { return mass_kg() * side_m * side_m / 6.0; }
};

Square square(const cases::CaseConfig& c) {
  return {param(c, "side_m", 1000.0), param(c, "thickness_m", 1.0), model::Material{}.density_kg_m3,
          param(c, "youngs_modulus_Pa", 1.0e9)};
}

double radius(const World& w) {
  return w.params().planet.radius_m;
}

Vec3 centroid(const World& w, int e, double t, const Vector& y) {
  return radius(w) * geom::centroid_unit(w.attitude(e, t, y));
}

Vec2 velocity_en(const World& w, int e, double t, const Vector& y) {
  return model::velocity_en_from_omega(w.attitude(e, t, y), w.omega(e, t, y), radius(w));
}

std::vector<double> vertex_positions(const World& w, int e, const Quat& q) {
  std::vector<double> out;
  for (int k = 0; k < static_cast<int>(w.element(e).vertices_m.size()); ++k) {
    const Vec3 x = radius(w) * model::vertex_unit(w.element(e), q, k, radius(w));
    out.insert(out.end(), {x.x(), x.y(), x.z()});
  }
  return out;
}

Check make_check(std::string name, double value, double limit, std::string reason) {
  return {std::move(name), value, limit, std::abs(value) <= limit, std::move(reason)};
}

// Rotation of element e about its own radial axis since t = 0 (rad), for elements whose
// centroid stays put: the z angle of q0⁻¹ q.
double spin_angle(const World& w, int e, double t, const Vector& y) {
  const Quat rel = w.element(e).attitude0.conjugate() * w.attitude(e, t, y);
  return 2.0 * std::atan2(rel.z(), rel.w());
}

// Centroid separation along the great circle, minus its initial value (m).
double separation_change(const World& w, double t, const Vector& y) {
  const Vector y0 = w.initial_state();
  const double d0 =
      geom::great_circle_distance(centroid(w, 0, 0.0, y0), centroid(w, 1, 0.0, y0), 1.0);
  return geom::great_circle_distance(centroid(w, 0, t, y), centroid(w, 1, t, y), 1.0) - d0;
}

// Times at which a series crosses zero upwards (linear interpolation).
std::vector<double> upward_crossings(const Trace& tr, std::size_t column) {
  std::vector<double> out;
  for (std::size_t k = 1; k < tr.t.size(); ++k) {
    const double a = tr.values[k - 1][column], b = tr.values[k][column];
    if (a < 0.0 && b >= 0.0) out.push_back(tr.t[k - 1] + (tr.t[k] - tr.t[k - 1]) * (-a) / (b - a));
  }
  return out;
}

double mean_period(const std::vector<double>& crossings) {
  if (crossings.size() < 2) return 0.0;
  return (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
}

// ---- free drift (great circle, spin) -----------------------------------------------------------

std::vector<double> drift_measure(const World& w, double t, const Vector& y) {
  return vertex_positions(w, 0, w.attitude(0, t, y));
}

// Exact torque-free motion. paper (eq 37, no gyroscopic term): Ω constant, q = q0 ∘ exp(t Ω0).
// rigid, for the regular hexagon's symmetric J = diag(A, A, C) with A = m R² + ρ h I_p / 2 and
// C = ρ h I_p: the symmetric top, q(t) = exp(t L/A) ∘ q0 ∘ exp(t ω_b ẑ), with the global angular
// momentum L = q0 (J Ω0) and body precession ω_b = Ω0_z (1 − C/A).
std::vector<double> drift_reference(const cases::CaseConfig& c, const World& w, const Vector& y0,
                                    double t) {
  const Quat q0 = w.attitude(0, 0.0, y0);
  const Vec3 om = w.omega(0, 0.0, y0);
  if (c.params.equations == model::Equations::paper) {
    return vertex_positions(w, 0, q0 * geom::exp_map(t * om));
  }
  const Hexagon h = hexagon(c);
  const double r = radius(w);
  const double cc = h.spin_inertia_kg_m2();
  const double a = h.mass_kg() * r * r + 0.5 * cc;
  const Vec3 ell(a * om.x(), a * om.y(), cc * om.z());
  const Vec3 big_l = q0 * ell;
  const double wb = om.z() * (1.0 - cc / a);
  return vertex_positions(
      w, 0, geom::exp_map(t * big_l / a) * q0 * geom::exp_map(t * wb * Vec3::UnitZ()));
}

std::vector<double> drift_probe(const World& w, double t, const Vector& y) {
  const Vector y0 = w.initial_state();
  const Vec3 c0 = geom::centroid_unit(w.attitude(0, 0.0, y0));
  const Vec2 v0 = velocity_en(w, 0, 0.0, y0);
  const Mat3 enu = geom::east_north_up(c0);
  const Vec3 pole = c0.cross(v0.x() * enu.col(0) + v0.y() * enu.col(1)).normalized();
  // Distance off the initial great circle (m).
  return {radius(w) * geom::centroid_unit(w.attitude(0, t, y)).dot(pole)};
}

std::vector<Check> drift_checks(const cases::CaseConfig& c, const World& w, const Trace& tr) {
  double off = 0.0;
  for (const auto& v : tr.values) off = std::max(off, std::abs(v[0]));
  const bool spin = std::abs(w.element(0).omega0_rad_s.z()) > 0.0;
  if (c.params.equations == model::Equations::paper && spin) {
    // Small circle of radius ~ v/Ω_z = 100 m: after 4 rad of turning, ~ 2 × 100 m off.
    return {{"off great circle (m)", off, 10.0, off >= 10.0,
             "eq 37 walks a small circle of radius v/Ω_z = 100 m; it must leave the great circle"}};
  }
  return {make_check("off great circle (m)", off, 1e-3,
                     "rigid-body motion stays on the great circle to ~1e-9 m (the symmetric top's "
                     "small-circle offset is I Ω_z / (m R v) rad over 400 m of track)")};
}

// A day of spinning drift with the text's scheme (issue 11): distance off the initial great circle
// (m) and speed relative to the initial one, minus 1.
std::vector<double> spin_day_probe(const World& w, double t, const Vector& y) {
  const Vector y0 = w.initial_state();
  const double v0 = velocity_en(w, 0, 0.0, y0).norm();
  return {drift_probe(w, t, y)[0], velocity_en(w, 0, t, y).norm() / v0 - 1.0};
}

std::vector<Check> spin_day_checks(const cases::CaseConfig&, const World&, const Trace& tr) {
  double off = 0.0, dv = 0.0;
  for (const auto& v : tr.values) {
    off = std::max(off, std::abs(v[0]));
    dv = std::max(dv, std::abs(v[1]));
  }
  return {make_check("off great circle (m)", off, 1.0,
                     "the torque-free top walks a small circle (I Ω_z / (m v) = 208 m from the "
                     "great circle's plane): 7.7e-4 m off after the day's 17 km; the explicit "
                     "gyroscopic Euler kick leaves it by ~50 m"),
          make_check("max |speed / speed0 - 1|", dv, 1e-12,
                     "|L| is kept to rounding by the exact drift (measured 8e-15 in 1440 steps); "
                     "the explicit kick grows the speed by (1 + (Ω_z dt)²)^½ per step, 2.6 % a "
                     "day")};
}

// ---- point-mass references (inertial oscillation, drag) ----------------------------------------

PointMassForcing point_mass_forcing(const cases::CaseConfig& c, const World& w) {
  PointMassForcing f;
  f.wind = w.forcing().wind;
  f.ocean = w.forcing().ocean;
  f.slope = w.forcing().slope;
  f.drag = w.params().drag;
  const Hexagon h = hexagon(c);
  f.area_m2 = h.area_m2();
  f.mass_kg = h.mass_kg();
  f.omega_e_rad_s = w.params().coriolis ? w.params().planet.rotation_rate_rad_s : 0.0;
  f.gravity_m_s2 = w.params().planet.gravity_m_s2;
  f.radius_m = radius(w);
  return f;
}

PointMassState point_mass_at(const cases::CaseConfig& c, const World& w, const Vector& y0,
                             double t) {
  const Vec3 u0 = geom::centroid_unit(w.attitude(0, 0.0, y0));
  const Vec2 v0 = velocity_en(w, 0, 0.0, y0);
  const Mat3 enu = geom::east_north_up(u0);
  PointMassState s{radius(w) * u0, v0.x() * enu.col(0) + v0.y() * enu.col(1)};
  // 50 000 RK4 steps: error ~ (f h)^4 ~ 1e-15 of the excursion for the longest case.
  return integrate_point_mass(point_mass_forcing(c, w), s, 0.0, t, 50000);
}

std::vector<double> centroid_measure(const World& w, double t, const Vector& y) {
  const Vec3 c = centroid(w, 0, t, y);
  return {c.x(), c.y(), c.z()};
}

std::vector<double> point_mass_reference(const cases::CaseConfig& c, const World& w,
                                         const Vector& y0, double t) {
  const PointMassState s = point_mass_at(c, w, y0, t);
  return {s.r_m.x(), s.r_m.y(), s.r_m.z()};
}

std::vector<double> velocity_probe(const World& w, double t, const Vector& y) {
  const Vec2 v = velocity_en(w, 0, t, y);
  return {v.x(), v.y()};
}

std::vector<Check> inertial_checks(const cases::CaseConfig&, const World& w, const Trace& tr) {
  // Turning rate of the velocity vector: −f for clockwise circles in the north.
  double turned = 0.0;
  for (std::size_t k = 1; k < tr.t.size(); ++k) {
    const Vec2 a(tr.values[k - 1][0], tr.values[k - 1][1]);
    const Vec2 b(tr.values[k][0], tr.values[k][1]);
    turned += std::atan2(geom::cross(a, b), a.dot(b));
  }
  const double rate = turned / (tr.t.back() - tr.t.front());
  const Vector y0 = w.initial_state();
  const double f =
      2.0 * w.params().planet.rotation_rate_rad_s * geom::centroid_unit(w.attitude(0, 0.0, y0)).z();
  return {make_check("clockwise (turning rate / −f − 1)", rate / (-f) - 1.0, 1e-2,
                     "period 2π/f and clockwise sense on the f-plane of the start latitude; f "
                     "varies by (u/f) cot φ / R ≤ 4e-4 over the circle, far inside 1 %")};
}

// Terminal velocity without Coriolis: √(ρ_a C_a) (W − V) = √(ρ_w C_w) V along the wind.
std::vector<Check> drag_checks(const cases::CaseConfig&, const World& w, const Trace& tr) {
  const auto& d = w.params().drag;
  const Vector y0 = w.initial_state();
  const Vec3 u0 = geom::centroid_unit(w.attitude(0, 0.0, y0));
  const Vec2 wind = w.forcing().wind.sample_en(u0, 0.0);
  const double a = std::sqrt(d.air_density_kg_m3 * d.air_drag_coefficient);
  const double b = std::sqrt(d.water_density_kg_m3 * d.water_drag_coefficient);
  const Vec2 v_end(tr.values.back()[0], tr.values.back()[1]);
  if (!w.params().coriolis) {
    const Vec2 vt = a / (a + b) * wind;
    return {
        make_check("final / terminal velocity − 1", (v_end - vt).norm() / vt.norm(), 2e-3,
                   "closed-form terminal velocity; after 20 relaxation times m/(ρ_w C_w A V) "
                   "the transient is below 1e-6, so 2e-3 leaves room only for a wrong drag law")};
  }
  // With Coriolis: Newton on the steady f-plane balance a²|W−V|(W−V) − b²|V|V − ρ h f k̂×V = 0.
  const double f = 2.0 * w.params().planet.rotation_rate_rad_s * u0.z();
  const double rho_h = model::Material{}.density_kg_m3 * w.element(0).material.thickness_m;
  Vec2 v = a / (a + b) * wind;
  const auto g = [&](const Vec2& x) {
    const Vec2 r = wind - x;
    return Vec2(a * a * r.norm() * r - b * b * x.norm() * x - rho_h * f * Vec2(-x.y(), x.x()));
  };
  for (int it = 0; it < 50; ++it) {
    Eigen::Matrix2d jac;
    const double h = 1e-7;
    for (int c = 0; c < 2; ++c) {
      Vec2 e = Vec2::Zero();
      e[c] = h;
      jac.col(c) = (g(v + e) - g(v - e)) / (2 * h);
    }
    v -= jac.inverse() * g(v);
  }
  return {make_check("final / terminal velocity − 1 (with Coriolis)", (v_end - v).norm() / v.norm(),
                     2e-3,
                     "steady drag-Coriolis balance on the f-plane of the start latitude; "
                     "the cross-wind transient decays as b²V t/(ρ h) ≈ 12 e-folds, and f changes "
                     "by 2e-4 over the 2 km drift")};
}

// ---- bonded pair ----------------------------------------------------------------------------

// The relative coordinate and its rate in phase-space units (Δ, Δ̇/ω): an error measure that does
// not vanish at a zero crossing, where phase and amplitude errors could cancel in Δ alone.
double bond_omega(const cases::CaseConfig& c) {
  const Hexagon h = hexagon(c);
  return std::sqrt(h.bond_stiffness_N_m() / (0.5 * h.mass_kg()));
}

double relative_speed(const World& w, double t, const Vector& y) {
  // The row runs east: the east components of the two centroid velocities.
  return velocity_en(w, 1, t, y).x() - velocity_en(w, 0, t, y).x();
}

// ω of the pair from the model's own bond, used only as the unit that turns Δ̇ into metres.
double model_bond_omega(const World& w) {
  const model::BondContact& b = w.bonds().front();
  return std::sqrt(b.k_normal_N_m2 * b.width_m *
                   (1.0 / w.body(b.i).mass_kg + 1.0 / w.body(b.j).mass_kg));
}

std::vector<double> separation_measure(const World& w, double t, const Vector& y) {
  const double om = w.bonds().empty() ? 1.0 : model_bond_omega(w);
  return {radius(w) * separation_change(w, t, y), relative_speed(w, t, y) / om};
}

// Linear oscillator of the relative coordinate: μ Δ̈ = −k Δ − c Δ̇, μ = m/2, k = k*_n w_b,
// c = η w_b² (eq 14 on the corner velocities), Δ(0) = 0, Δ̇(0) = v0. Returns (Δ, Δ̇).
std::array<double, 2> bond_delta(const cases::CaseConfig& c, double t, double v0) {
  const Hexagon h = hexagon(c);
  const double mu = 0.5 * h.mass_kg();
  const double k = h.bond_stiffness_N_m();
  const double damping = c.params.bond.viscosity_N_s_m3 * h.side_m * h.side_m;
  const double w0 = std::sqrt(k / mu);
  const double zeta = damping / (2.0 * std::sqrt(k * mu));
  const double wd = w0 * std::sqrt(1.0 - zeta * zeta);
  const double decay = std::exp(-zeta * w0 * t);
  return {v0 / wd * decay * std::sin(wd * t),
          v0 / wd * decay * (wd * std::cos(wd * t) - zeta * w0 * std::sin(wd * t))};
}

double initial_closing_speed(const World& w, const Vector& y0) {
  return relative_speed(w, 0.0, y0);
}

std::vector<double> bond_reference(const cases::CaseConfig& c, const World& w, const Vector& y0,
                                   double t) {
  const auto d = bond_delta(c, t, initial_closing_speed(w, y0));
  return {d[0], d[1] / bond_omega(c)};
}

std::vector<double> separation_probe(const World& w, double t, const Vector& y) {
  return {radius(w) * separation_change(w, t, y)};
}

std::vector<Check> bond_checks(const cases::CaseConfig& c, const World& w, const Trace& tr) {
  const Hexagon h = hexagon(c);
  const double w0 = std::sqrt(h.bond_stiffness_N_m() / (0.5 * h.mass_kg()));
  const double damping = c.params.bond.viscosity_N_s_m3 * h.side_m * h.side_m;
  const double zeta = damping / (2.0 * std::sqrt(h.bond_stiffness_N_m() * 0.5 * h.mass_kg()));
  const double wd = w0 * std::sqrt(1.0 - zeta * zeta);
  std::vector<Check> out;
  const double period = mean_period(upward_crossings(tr, 0));
  out.push_back(make_check("period / (2π/ω_d) − 1", period * wd / (2.0 * geom::kPi) - 1.0, 2e-3,
                           "ω² = 2 k*_n w_b / m from eq 9; zero crossings interpolated linearly "
                           "over a step of 0.02 periods: 2e-3"));
  if (zeta > 0.0) {
    // Logarithmic decrement from successive maxima.
    std::vector<double> peaks;
    for (std::size_t k = 1; k + 1 < tr.t.size(); ++k) {
      const double a = tr.values[k - 1][0], b = tr.values[k][0], cc = tr.values[k + 1][0];
      if (b > a && b >= cc && b > 0.0) peaks.push_back(b);
    }
    double dec = 0.0;
    if (peaks.size() >= 2)
      dec = std::log(peaks.front() / peaks.back()) / static_cast<double>(peaks.size() - 1);
    const double expected = 2.0 * geom::kPi * zeta / std::sqrt(1.0 - zeta * zeta);
    out.push_back(make_check("log decrement / 2πζ/√(1−ζ²) − 1", dec / expected - 1.0, 2e-2,
                             "eq 14 viscosity η w_b² on the relative velocity; peaks sampled at "
                             "steps of 0.02 periods: 2 %"));
  }
  (void)w;
  return out;
}

// ---- scissor mode -----------------------------------------------------------------------------
//
// Two identical squares (side a, thickness h, mass m = ρ h a², I = m a²/6) share the side x = 0
// of element 0's plane; they counter-rotate by +θ and −θ about their own centroids (−a/2, 0) and
// (a/2, 0), which stay put (the net force is zero, below). A point (0, s) of the joint,
// s ∈ [−a/2, a/2], moves with element 0 by θ ẑ × (a/2, s) = θ (−s, a/2) and with element 1 by
// −θ ẑ × (−a/2, s) = θ (s, a/2): the joint opens by Δ(s) = (2θ s, 0), linear, with zero mean, so
// eq 13 gives no force and only the couple acts. Stored energy, with eq 9's k = E h/(a/2 + a/2)
// = E h / a per unit length:
//   distributed (eq 12-13):  W_b = ½ ∫ k (2θ s)² ds = k a³ θ²/6,
//   corner springs:          W_b = 2 · ½ (k a/2)(θ a)² = k a³ θ²/2.
// Kinetic energy 2 · ½ I θ̇². Lagrange: 2 I θ̈ = −2 (k a³/6) θ, so
//   ω² = k a³ / (6 I) = (E h / a) a³ / (m a²) = E h / m         (distributed),
//   ω² = k a³ / (2 I) = 3 E h / m                              (corner springs),
// independent of a; θ(t) = (s₀/ω) sin ωt for an initial spin s₀. A zero-energy hinge would give
// ω = 0. The geometric nonlinearity is O(θ²) = 1e-10 and the sphere's O((a/R)²) = 2.5e-8.
double scissor_omega(const cases::CaseConfig& c) {
  const Square q = square(c);
  const double factor = c.params.bond.couple == contact::BondCouple::distributed ? 1.0 : 3.0;
  return std::sqrt(factor * q.youngs_Pa * q.thickness_m / q.mass_kg());
}

// (δ, δ̇/ω) of both elements as corner displacements (m); ω from the model's own numbers (the
// same formula, k a³/(c I) with the bond's k and the body's I) is only the unit of the rate terms.
std::vector<double> scissor_measure(const World& w, double t, const Vector& y) {
  const double lever = w.body(0).bounding_radius_m;
  const contact::BondSpec spec = w.bond_spec(w.bonds().front());
  const double c = spec.couple == contact::BondCouple::distributed ? 6.0 : 2.0;
  const double om = std::sqrt(spec.k_normal_N_m2 * std::pow(spec.width_m, 3) /
                              (c * w.body(0).spin_inertia_kg_m2));
  return {lever * spin_angle(w, 0, t, y), lever * spin_angle(w, 1, t, y),
          lever * w.omega(0, t, y).z() / om, lever * w.omega(1, t, y).z() / om};
}

std::vector<double> scissor_reference(const cases::CaseConfig& c, const World& w, const Vector& y0,
                                      double t) {
  const double om = scissor_omega(c);
  const double s0 = w.omega(0, 0.0, y0).z(), s1 = w.omega(1, 0.0, y0).z();
  const double lever = w.body(0).bounding_radius_m;
  return {lever * s0 / om * std::sin(om * t), lever * s1 / om * std::sin(om * t),
          lever * s0 / om * std::cos(om * t), lever * s1 / om * std::cos(om * t)};
}

// θ, centroid drift, θ̇ (for the Hermite crossings).
std::vector<double> scissor_probe(const World& w, double t, const Vector& y) {
  const Vector y0 = w.initial_state();
  const double drift = (centroid(w, 0, t, y) - centroid(w, 0, 0.0, y0)).norm();
  return {spin_angle(w, 0, t, y), drift, w.omega(0, t, y).z()};
}

// Upward zero crossings of column x located on the cubic Hermite interpolant of (x, ẋ) over each
// step, O(dt⁴) accurate where linear interpolation is O(dt²) (too coarse for a 1e-5 period).
std::vector<double> hermite_upward_crossings(const Trace& tr, std::size_t x, std::size_t v) {
  std::vector<double> out;
  for (std::size_t k = 1; k < tr.t.size(); ++k) {
    const double x0 = tr.values[k - 1][x], x1 = tr.values[k][x];
    if (!(x0 < 0.0 && x1 >= 0.0)) continue;
    const double h = tr.t[k] - tr.t[k - 1];
    const double m0 = h * tr.values[k - 1][v], m1 = h * tr.values[k][v];
    const auto p = [&](double u) {
      const double u2 = u * u, u3 = u2 * u;
      return (2 * u3 - 3 * u2 + 1) * x0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * x1 +
             (u3 - u2) * m1;
    };
    const auto dp = [&](double u) {
      const double u2 = u * u;
      return (6 * u2 - 6 * u) * x0 + (3 * u2 - 4 * u + 1) * m0 + (-6 * u2 + 6 * u) * x1 +
             (3 * u2 - 2 * u) * m1;
    };
    double u = -x0 / (x1 - x0);                        // linear estimate
    for (int it = 0; it < 8; ++it) u -= p(u) / dp(u);  // Newton on the monotone cubic
    out.push_back(tr.t[k - 1] + h * u);
  }
  return out;
}

std::vector<Check> scissor_checks(const cases::CaseConfig& c, const World& w, const Trace& tr) {
  const Square q = square(c);
  const double om = scissor_omega(c);
  const bool distributed = c.params.bond.couple == contact::BondCouple::distributed;
  double amp = 0.0, drift = 0.0;
  for (const auto& v : tr.values) {
    amp = std::max(amp, std::abs(v[0]));
    drift = std::max(drift, v[1]);
  }
  const double corner = amp * q.side_m;
  return {
      make_check("period / (2π/ω) − 1",
                 mean_period(hermite_upward_crossings(tr, 0, 2)) * om / (2 * geom::kPi) - 1.0, 1e-5,
                 std::string(distributed ? "ω² = E h / m (distributed law, eq 12-13)"
                                         : "ω² = 3 E h / m (corner springs)") +
                     ", derived in analytic_cases.cpp; lie-rk4's phase error (ω dt)⁴/120 < "
                     "1e-6, Hermite crossings O((ω dt)⁴/384) per crossing over ten periods, "
                     "the sphere 2.5e-8: 1e-5 leaves a factor 10, and the other couple law "
                     "is off by √3 − 1 = 0.73"),
      make_check("centroid drift / corner amplitude", drift / corner, 1e-2,
                 "the mode is a pure couple: the centroids stay put to second order")};
  (void)w;
}

// ---- collisions -------------------------------------------------------------------------------

std::vector<double> velocities_measure(const World& w, double t, const Vector& y) {
  return {velocity_en(w, 0, t, y).x(), velocity_en(w, 1, t, y).x()};
}

std::vector<double> swapped_reference(const cases::CaseConfig&, const World& w, const Vector& y0,
                                      double) {
  return {velocity_en(w, 1, 0.0, y0).x(), velocity_en(w, 0, 0.0, y0).x()};
}

// Kinetic energy and total angular momentum about the sphere's centre.
struct Invariants {
  double kinetic_J;
  Vec3 momentum;          ///< total angular momentum about the sphere's centre
  double momentum_scale;  ///< Σ |J_i Ω_i|: the two bodies' momenta nearly cancel head on
};
Invariants invariants(const World& w, double t, const Vector& y) {
  Invariants inv{0.0, Vec3::Zero(), 0.0};
  for (int e : w.free_elements()) {
    const Vec3 om = w.omega(e, t, y);
    const Vec3 jw = w.body(e).inertia * om;
    inv.kinetic_J += 0.5 * om.dot(jw);
    inv.momentum += w.attitude(e, t, y) * jw;
    inv.momentum_scale += jw.norm();
  }
  return inv;
}

std::vector<double> invariants_measure(const World& w, double t, const Vector& y) {
  const Invariants a = invariants(w, 0.0, w.initial_state());
  const Invariants b = invariants(w, t, y);
  return {b.kinetic_J / a.kinetic_J - 1.0, (b.momentum - a.momentum).norm() / a.momentum_scale};
}

std::vector<double> zero_reference(const cases::CaseConfig&, const World&, const Vector&, double) {
  return {0.0, 0.0};
}

std::vector<double> collision_probe(const World& w, double t, const Vector& y) {
  return {velocity_en(w, 0, t, y).x(), velocity_en(w, 1, t, y).x(), w.omega(0, t, y).z(),
          w.omega(1, t, y).z()};
}

std::vector<Check> head_on_checks(const cases::CaseConfig&, const World& w, const Trace& tr) {
  const auto& a = tr.values.front();
  const auto& b = tr.values.back();
  const double restitution = (b[1] - b[0]) / (a[0] - a[1]);
  const double momentum = (b[0] + b[1]) - (a[0] + a[1]);
  (void)w;
  return {make_check("restitution − 1", restitution - 1.0, 1e-3,
                     "the area potential returns all elastic energy; RK4 at 0.02 contact "
                     "periods per step loses far less than 1e-3"),
          make_check("momentum change / speed", momentum / std::abs(a[0] - a[1]), 1e-9,
                     "equal and opposite contact forces"),
          make_check("velocities exchanged", std::abs(b[0] - a[1]) / std::abs(a[0] - a[1]), 1e-3,
                     "identical bodies, head on: the velocities swap")};
}

std::vector<Check> oblique_checks(const cases::CaseConfig&, const World& w, const Trace& tr) {
  const Vector y0 = w.initial_state();
  (void)y0;
  const auto& b = tr.values.back();
  const std::vector<double> inv =
      tr.values.back().size() > 4 ? std::vector<double>{b[4], b[5]} : std::vector<double>{0.0, 0.0};
  return {make_check("kinetic energy returned (relative)", inv[0], 1e-4,
                     "frictionless, undamped: elastic; RK4 error at 0.02 contact periods"),
          make_check("angular momentum change / Σ|L_i|", inv[1], 1e-6,
                     "contact forces evaluated in one element's tangent plane (Sect. 4.3) conserve "
                     "the total angular momentum about the sphere's centre to O(d/R) = 3e-4 of "
                     "the exchanged momentum, itself a few % of Σ|L_i| here"),
          {"spin acquired (rad/s)", std::abs(b[2]) + std::abs(b[3]), 1e-9,
           std::abs(b[2]) + std::abs(b[3]) > 1e-9, "an off-centre contact must make a torque"}};
}

std::vector<double> oblique_probe(const World& w, double t, const Vector& y) {
  std::vector<double> p = collision_probe(w, t, y);
  const std::vector<double> inv = invariants_measure(w, t, y);
  p.insert(p.end(), inv.begin(), inv.end());
  return p;
}

// ---- friction ---------------------------------------------------------------------------------

std::vector<double> friction_measure(const World& w, double t, const Vector& y) {
  const Vector y0 = w.initial_state();
  return {(centroid(w, 1, t, y) - centroid(w, 1, 0.0, y0)).norm()};
}

// Sliding distance to rest under a constant deceleration λ g S: v0² / (2 λ g S).
std::vector<double> friction_reference(const cases::CaseConfig& c, const World& w, const Vector& y0,
                                       double) {
  const double v0 = velocity_en(w, 1, 0.0, y0).norm();
  const Vec3 u = geom::centroid_unit(w.attitude(1, 0.0, y0));
  const double s = w.forcing().slope.sample_en(u, 0.0).norm();
  const double decel = c.params.coast.friction_coefficient * w.params().planet.gravity_m_s2 * s;
  return {v0 * v0 / (2.0 * decel)};
}

std::vector<double> friction_probe(const World& w, double t, const Vector& y) {
  return {velocity_en(w, 1, t, y).y()};
}

std::vector<Check> friction_checks(const cases::CaseConfig& c, const World& w, const Trace& tr) {
  const double v0 = tr.values.front()[0];
  double t_stop = tr.t.back();
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    if (std::abs(tr.values[k][0]) < 1e-3 * v0) {
      t_stop = tr.t[k];
      break;
    }
  }
  const Vector y0 = w.initial_state();
  const Vec3 u = geom::centroid_unit(w.attitude(1, 0.0, y0));
  const double s = w.forcing().slope.sample_en(u, 0.0).norm();
  const double expected =
      v0 / (c.params.coast.friction_coefficient * w.params().planet.gravity_m_s2 * s);
  return {make_check("stopping time / v0/(λ g S) − 1", t_stop / expected - 1.0, 5e-2,
                     "the normal contact settles within a few contact periods (~10 s of 100 s), "
                     "during which the friction force oscillates about λ m g S")};
}

double no_period(const cases::CaseConfig&) {
  return 0.0;
}

double bond_period(const cases::CaseConfig& c) {
  const Hexagon h = hexagon(c);
  return 2.0 * geom::kPi / std::sqrt(h.bond_stiffness_N_m() / (0.5 * h.mass_kg()));
}

double scissor_period(const cases::CaseConfig& c) {
  return 2.0 * geom::kPi / scissor_omega(c);
}

double inertial_period(const cases::CaseConfig& c) {
  const double lat = geom::deg_to_rad(param(c, "lat_deg", 80.0));
  return 2.0 * geom::kPi / (2.0 * c.params.planet.rotation_rate_rad_s * std::sin(lat));
}

// Why cases leave an audit, or declare a non-smooth order (docs/verification.md "Audits").
constexpr std::string_view kGreatCircleExclusion =
    "every stepper moves an element by the exponential map of its body rates, which integrates "
    "a spin-free drift exactly: the case cannot tell steppers apart (its checks hold each stepper "
    "to the round-off floor in ctest)";
constexpr std::string_view kConstantRatesEnergyExclusion =
    "Ω is constant by the equations (no torque, no gyroscopic term): the kinetic energy is "
    "invariant for every stepper by construction";
constexpr std::string_view kFrictionStopExclusion =
    "its stepping error lies below the rounding of absolute positions at every stable step: all "
    "13 fixed-step steppers end within 1.6e-5 m (of a 6.4 m slide) of a lie-rk4 run at dt/128 "
    "from dt 0.05 s to dt/16, which is that run's own accumulated rounding (1.5e-10 m per step); "
    "the energy audit tests its budget";
constexpr std::string_view kDragTableExclusion =
    "the drag cases' errors change sign between dt 200 s and 50 s for several ERK tables "
    "(FEHLBERG_6_4_5: 14, 4.8, 1.5, 2.8 per level where order 5 gives 4), so a three-level slope "
    "there measures the cancellation, not the order; the tables are order-tested on the nine "
    "other smooth cases, the product's steppers on these too";
constexpr std::string_view kContactOnsetReason =
    "the contact force grows from zero with the overlap, so the acceleration is continuous at "
    "touch and its rate jumps: a step across the touch has a local error O(dt^2) in the velocity "
    "whatever the stepper's order, and the outgoing velocities converge at order min(p, 2) "
    "(without locating the event); each level is the largest error over four step lengths within "
    "4 % of dt, which samples where in the step the touch falls";
constexpr std::string_view kFrictionStopReason =
    "the undamped normal bounce against the coast opens and closes the contact, each touch a "
    "kink as in a collision: order min(p, 2); the friction law is the smooth regularised one "
    "with tau fixed at 0.2 s (the case's cap_time_s), so it adds no kink of its own";

// Error floors (measured as the plateaus of the convergence sweeps): the bonded-pair floors are
// those of their linear references (3e-8 m normal, 2e-8 m damped, 1e-8 m for the scissor
// mode's corner displacement). drag-terminal is measured against the model's own solution (the
// point-mass reference differs from the rigid polygon by 1e-6 m): its floor is rounding, 1e-8 m
// plus 2.5e-11 m per step (measured plateaus 1.6e-8 m at 750 steps, 3e-8 m at 1900), and 2e-9 m
// at a few hundred steps (the ARK548 table's plateau). Vertex or centroid positions are absolute
// positions on a sphere of radius R, resolved to R ε = 1.4e-9 m per quaternion operation: their
// rounding accumulates per step (1.5e-10 m per step of free drift and of drag with Coriolis, 2e-10
// m per inertial step, measured as the plateaus of the convergence sweeps), on top of 1e-8 m; the
// straight drag case's point-mass reference itself plateaus at 1e-6 m; the bonded-pair references
// are linear, the model's bond law is not: its geometric nonlinearity is (amplitude/size) ~ 1e-6 of
// the 1-2 cm amplitudes (1e-8 m for the normal mode, 3e-8 m for the scissor mode's corner
// displacement).
constexpr std::array kCases = {
    AnalyticCase{"verify-drift-great-circle",
                 "free drift without spin on a great circle",
                 true,
                 true,
                 true,
                 true,
                 "m",
                 1e-8,
                 1.5e-10,
                 1e-12,
                 &no_period,
                 &drift_measure,
                 &drift_reference,
                 &drift_probe,
                 &drift_checks,
                 Oscillation::none,
                 integrators::kConstantBodyRates | integrators::kFreeRigidBody,
                 0,
                 {},
                 false,
                 1.0 / 128.0,
                 0.0,
                 {},
                 {},
                 1.0,
                 {},
                 kGreatCircleExclusion,
                 kConstantRatesEnergyExclusion},
    AnalyticCase{"verify-drift-spin-rigid", "spinning free drift, rigid equations (symmetric top)",
                 true, false, true, true, "m", 1e-8, 1.5e-10, 1e-12, &no_period, &drift_measure,
                 &drift_reference, &drift_probe, &drift_checks, Oscillation::none,
                 integrators::kFreeRigidBody},
    AnalyticCase{"verify-drift-spin-paper",
                 "spinning free drift, eq 37 (constant body rates)",
                 true,
                 false,
                 true,
                 true,
                 "m",
                 1e-8,
                 1.5e-10,
                 1e-12,
                 &no_period,
                 &drift_measure,
                 &drift_reference,
                 &drift_probe,
                 &drift_checks,
                 Oscillation::none,
                 integrators::kConstantBodyRates,
                 0,
                 {},
                 false,
                 1.0 / 128.0,
                 0.0,
                 {},
                 {},
                 1.0,
                 {},
                 {},
                 kConstantRatesEnergyExclusion},
    AnalyticCase{"verify-drift-spin-day",
                 "a day of spinning free drift at 70 N, text-euler (exact gyroscopic drift)", true,
                 false, true, true, "m", 1e-8, 1.5e-10, 1e-12, &no_period, &drift_measure,
                 &drift_reference, &spin_day_probe, &spin_day_checks, Oscillation::none,
                 integrators::kFreeRigidBody},
    AnalyticCase{"verify-inertial-75n", "inertial oscillation at 75 N", true, false, true, false,
                 "m", 1e-8, 2e-10, 1e-12, &inertial_period, &centroid_measure,
                 &point_mass_reference, &velocity_probe, &inertial_checks, Oscillation::inertial},
    AnalyticCase{"verify-inertial-30n", "inertial oscillation at 30 N, full metric", true, false,
                 true, false, "m", 1e-8, 2e-10, 1e-12, &inertial_period, &centroid_measure,
                 &point_mass_reference, &velocity_probe, &inertial_checks, Oscillation::inertial},
    AnalyticCase{"verify-drag-terminal",
                 "drift to terminal velocity under wind and ocean drag",
                 true,
                 false,
                 false,
                 false,
                 "m",
                 1e-8,
                 2.5e-11,
                 1e-12,
                 &no_period,
                 &centroid_measure,
                 &point_mass_reference,
                 &velocity_probe,
                 &drag_checks,
                 Oscillation::none,
                 0,
                 0,
                 {},
                 true,
                 0.5,
                 2e-9,
                 "arkode-erk",
                 "ARKODE_FEHLBERG_13_7_8",
                 1.0,
                 kDragTableExclusion},
    AnalyticCase{"verify-drag-terminal-coriolis",
                 "drift to terminal velocity with Coriolis",
                 true,
                 false,
                 false,
                 false,
                 "m",
                 1e-8,
                 1.5e-10,
                 1e-12,
                 &no_period,
                 &centroid_measure,
                 &point_mass_reference,
                 &velocity_probe,
                 &drag_checks,
                 Oscillation::none,
                 0,
                 0,
                 {},
                 false,
                 1.0 / 128.0,
                 0.0,
                 {},
                 {},
                 1.0,
                 kDragTableExclusion},
    AnalyticCase{"verify-bond-oscillation", "normal oscillation of a bonded pair", true, true, true,
                 true, "m", 3e-8, 0.0, 3e-8, &bond_period, &separation_measure, &bond_reference,
                 &separation_probe, &bond_checks, Oscillation::elastic},
    AnalyticCase{"verify-bond-damped", "damped normal oscillation of a bonded pair", true, false,
                 false, true, "m", 2e-8, 0.0, 3e-8, &bond_period, &separation_measure,
                 &bond_reference, &separation_probe, &bond_checks, Oscillation::elastic},
    AnalyticCase{"verify-bond-scissor",
                 "rotational (scissor) mode of a bonded pair",
                 true,
                 true,
                 true,
                 true,
                 "m",
                 1e-8,
                 0.0,
                 3e-8,
                 &scissor_period,
                 &scissor_measure,
                 &scissor_reference,
                 &scissor_probe,
                 &scissor_checks,
                 Oscillation::elastic,
                 0,
                 0,
                 {},
                 false,
                 1.0 / 128.0,
                 0.0,
                 {},
                 {},
                 4.0},
    AnalyticCase{"verify-bond-scissor-corner-springs",
                 "scissor mode with the corner-spring bond law",
                 true,
                 true,
                 true,
                 true,
                 "m",
                 1e-8,
                 0.0,
                 3e-8,
                 &scissor_period,
                 &scissor_measure,
                 &scissor_reference,
                 &scissor_probe,
                 &scissor_checks,
                 Oscillation::elastic,
                 0,
                 0,
                 {},
                 false,
                 1.0 / 128.0,
                 0.0,
                 {},
                 {},
                 4.0},
    AnalyticCase{"verify-collision-head-on",
                 "head-on elastic collision",
                 false,
                 true,
                 true,
                 false,
                 "m/s",
                 1e-9,
                 0.0,
                 3e-8,
                 &no_period,
                 &velocities_measure,
                 &swapped_reference,
                 &collision_probe,
                 &head_on_checks,
                 Oscillation::none,
                 0,
                 2,
                 kContactOnsetReason,
                 true},
    AnalyticCase{"verify-collision-oblique",
                 "oblique frictionless collision",
                 false,
                 true,
                 true,
                 false,
                 "relative",
                 1e-10,
                 0.0,
                 3e-8,
                 &no_period,
                 &invariants_measure,
                 &zero_reference,
                 &oblique_probe,
                 &oblique_checks,
                 Oscillation::none,
                 0,
                 2,
                 kContactOnsetReason,
                 true},
    AnalyticCase{"verify-friction-stop",
                 "Coulomb sliding to rest against a coast element",
                 false,
                 false,
                 false,
                 false,
                 "m",
                 1e-6,
                 0.0,
                 3e-8,
                 &no_period,
                 &friction_measure,
                 &friction_reference,
                 &friction_probe,
                 &friction_checks,
                 Oscillation::none,
                 0,
                 2,
                 kFrictionStopReason,
                 true,
                 1.0 / 128.0,
                 0.0,
                 {},
                 {},
                 1.0,
                 {},
                 kFrictionStopExclusion},
};

class TraceRecorder final : public integrators::StepObserver {
 public:
  // dt: the run's step, whose half is the lag Stepper::synchronise removes.
  TraceRecorder(const AnalyticCase& c, model::WorldDynamics& dyn,
                const integrators::Stepper& stepper, CaseRun& run, bool record_trace,
                bool record_energy, double dt)
      : case_(c),
        dyn_(dyn),
        stepper_(stepper),
        run_(run),
        trace_on_(record_trace),
        energy_on_(record_energy),
        dt_(dt) {}
  bool on_step(std::int64_t step, double t, const Vector& y, const model::StepReport& r) override {
    if (r.topology_changed) ++run_.topology_changes;
    if (error_hook) error_hook(t, y);
    if (trace_on_) {
      trace.t.push_back(t);
      trace.values.push_back(case_.probe(dyn_.world(), t, y));
    }
    if (energy_on_) {
      sample_energy(step, t, y);
      const std::vector<double>& cps = checkpoints;
      while (run_.drift_at_checkpoints.size() < cps.size() &&
             t >= cps[run_.drift_at_checkpoints.size()] * (1.0 - 1e-12)) {
        run_.drift_at_checkpoints.push_back(run_.max_rel_energy_drift);
      }
    }
    return true;
  }
  // The energy at the synchronised state (a copy of y, half-kicked for the leapfrog-type
  // steppers) and, for max_rel_energy_drift_raw, at y itself.
  void sample_energy(std::int64_t step, double t, const Vector& y) {
    const model::EnergySnapshot raw = dyn_.energies(t, y);
    model::EnergySnapshot e = raw;
    if (stepper_.traits().staggered_velocity) {
      sync_ = y;
      stepper_.synchronise(dyn_, sync_, t, dt_);
      e = dyn_.energies(t, sync_);
    }
    if (step == 0) {
      run_.energy0 = e;
      raw_e0_ = raw.total_J();
    }
    const double e0 = run_.energy0.total_J();
    run_.max_rel_energy_drift =
        std::max(run_.max_rel_energy_drift, std::abs(e.total_J() - e0) / std::abs(e0));
    run_.max_rel_energy_drift_raw = std::max(run_.max_rel_energy_drift_raw,
                                             std::abs(raw.total_J() - raw_e0_) / std::abs(raw_e0_));
    const double residual = (e.total_J() - e0) - e.inputs_J() + e.losses_J();
    run_.max_abs_residual_J = std::max(run_.max_abs_residual_J, std::abs(residual));
    run_.budget_scale_J = std::max({run_.budget_scale_J, std::abs(e.total_J()), std::abs(e0),
                                    std::abs(e.inputs_J()), e.losses_J()});
    run_.energy1 = e;
  }
  Trace trace;
  std::function<void(double, const Vector&)> error_hook;
  std::vector<double> checkpoints;  ///< RunSettings::drift_checkpoints_s

 private:
  const AnalyticCase& case_;
  model::WorldDynamics& dyn_;
  const integrators::Stepper& stepper_;
  CaseRun& run_;
  bool trace_on_, energy_on_;
  double dt_;            ///< the run's step
  double raw_e0_ = 0.0;  ///< raw total at t = 0
  Vector sync_;          ///< scratch: the synchronised copy of the state
};

}  // namespace

bool CaseRun::checks_pass() const {
  if (failed) return false;
  return std::all_of(checks.begin(), checks.end(), [](const Check& c) { return c.pass; });
}

std::span<const AnalyticCase> analytic_cases() noexcept {
  return kCases;
}

const AnalyticCase* find_analytic_case(std::string_view name) noexcept {
  for (const AnalyticCase& c : kCases) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

cases::CaseConfig analytic_config(const AnalyticCase& c) {
  std::optional<cases::CaseConfig> config = cases::find_case(c.name);
  if (!config) throw InputError("analytic case '" + std::string(c.name) + "' has no case file");
  return *config;
}

std::vector<double> expected_values(const AnalyticCase& c, double t_end_s) {
  cases::CaseConfig config = analytic_config(c);
  if (t_end_s > 0.0) config.time.t_end_s = t_end_s;
  const World world(cases::make_world_spec(config));
  return c.reference(config, world, world.initial_state(), config.time.t_end_s);
}

CaseRun run_analytic(const AnalyticCase& c, const RunSettings& settings) {
  std::optional<cases::CaseConfig> config = analytic_config(c);
  if (settings.dt_s > 0.0) config->time.dt_s = settings.dt_s;
  if (settings.t_end_s > 0.0) config->time.t_end_s = settings.t_end_s;
  CaseRun run;
  run.case_name = c.name;
  run.integrator = settings.integrator.empty() ? config->time.integrator : settings.integrator;
  run.dt_s = config->time.dt_s;
  run.t_end_s = config->time.t_end_s;
  model::WorldSpec spec = cases::make_world_spec(*config);
  spec.nominal_dt_s = run.dt_s;
  World world(std::move(spec));
  model::WorldDynamics dyn(world);
  auto stepper = integrators::make_stepper(run.integrator, settings.integrator.empty()
                                                               ? config->time.integrator_options
                                                               : settings.options);
  Vector y = world.initial_state();
  const Vector y0 = y;
  run.energy0 = dyn.energies(0.0, y);  // replaced by the synchronised one when energy is sampled
  TraceRecorder rec(c, dyn, *stepper, run, settings.record_trace, settings.record_energy, run.dt_s);
  rec.checkpoints = settings.drift_checkpoints_s;
  double sup_error = 0.0;
  if (settings.compute_error && c.sup_norm) {
    rec.error_hook = [&](double t, const Vector& yt) {
      const std::vector<double> m = c.measure(world, t, yt);
      const std::vector<double> r = c.reference(*config, world, y0, t);
      for (std::size_t k = 0; k < m.size(); ++k)
        sup_error = std::max(sup_error, std::abs(m[k] - r[k]));
    };
  }
  rec.on_step(0, 0.0, y, {});
  const auto wall0 = std::chrono::steady_clock::now();
  try {
    const integrators::RunResult r =
        integrators::integrate(*stepper, dyn, y, 0.0, run.t_end_s, run.dt_s, &rec);
    run.steps = r.steps;
    run.rhs_evaluations = r.rhs_evaluations;
  } catch (const RunFault& e) {
    run.failed = true;
    run.failure = e.what();
  }
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  // A run that stopped early never reached its later checkpoints: their drift is unbounded.
  run.drift_at_checkpoints.resize(settings.drift_checkpoints_s.size(),
                                  std::numeric_limits<double>::infinity());
  if (settings.compute_error) {
    run.observed = c.measure(world, run.t_end_s, y);
    run.expected = settings.expected.empty() ? c.reference(*config, world, y0, run.t_end_s)
                                             : settings.expected;
    if (run.expected.size() != run.observed.size()) {
      throw std::invalid_argument("run_analytic: " + std::string(c.name) +
                                  ": expected values of the wrong size");
    }
    for (std::size_t k = 0; k < run.observed.size(); ++k) {
      run.error = std::max(run.error, std::abs(run.observed[k] - run.expected[k]));
    }
    if (c.sup_norm) run.error = std::max(run.error, sup_error);
    if (!std::isfinite(run.error)) run.error = std::numeric_limits<double>::infinity();
  }
  if (settings.record_trace && !run.failed) run.checks = c.checks(*config, world, rec.trace);
  return run;
}

}  // namespace qusi::verification
