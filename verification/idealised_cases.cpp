#include "verification/idealised_cases.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "cases/builders.hpp"
#include "cases/case_library.hpp"
#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/contact_check.hpp"
#include "core/model/errors.hpp"
#include "integrators/driver.hpp"
#include "integrators/registry.hpp"

namespace qusi::verification {

namespace {

using geom::Mat3;
using geom::Quat;
using geom::Vec2;
using geom::Vec3;
using model::Vector;
using model::World;

const double kSqrt3 = std::sqrt(3.0);

// ---- the probe ---------------------------------------------------------------------------------

// Per watched pair, in this order after the pair's label "I-J.".
constexpr std::array<std::string_view, 13> kPairFields = {
    "state",           // 1 bond, 2 collision contact, 0 none
    "D",               // D_b or D_c
    "sigma_n_Pa",      // eq 15 (bond) or |F|/(b_w h) (collision); compressive positive
    "sigma_s_Pa",      // eq 16 (bonds)
    "normal_force_N",  // F⊥ (bond, compressive positive) or |F_elas| (collision)
    "energy_J",        // W_b or W^c
    "A_i_m2",          // overlap area (collisions)
    "A_o_m2",          // overlap adjustment (collisions)
    "delta_n_m",       // relative centroid displacement along the initial centroid line
    "delta_s_m",       // and across it (in element i's tangent plane), opening positive
    "strain_n",        // delta / initial centroid distance (d_i + d_j for a bond)
    "strain_s",
    "rotation_rad",  // spin of J minus spin of I about their own radial axes since t = 0
};
constexpr std::array<std::string_view, 13> kGlobalColumns = {
    "t_s",
    "kinetic_J",
    "bond_J",
    "collision_J",
    "total_J",
    "prescribed_work_J",
    "friction_loss_J",
    "viscous_loss_J",
    "damage_loss_J",
    "residual_J",
    "ang_momentum_change_kg_m2_s",
    "max_free_speed_m_s",
    "missed_contacts",  // overlapping pairs with neither a bond nor a candidate (issue 10)
};

std::string pair_label(const PairId& p) {
  return std::to_string(p.i) + "-" + std::to_string(p.j);
}

std::string col(const PairId& p, std::string_view field) {
  return pair_label(p) + "." + std::string(field);
}

// e_j's centroid in e_i's tangent plane (gnomonic, as the contact frame of Sect. 4.3 sees it).
Vec2 centroid_in_plane(const World& w, int i, int j, double t, const Vector& y) {
  const double r = w.params().planet.radius_m;
  const Mat3 mi = w.attitude(i, t, y).toRotationMatrix();
  const Mat3 mj = w.attitude(j, t, y).toRotationMatrix();
  const Vec3 x = r * (mi.transpose() * mj.col(2));
  return (r / x.z()) * x.head<2>();
}

// Rotation of element e about its own radial axis since t = 0 (rad): the z angle of q0⁻¹ q, which
// a translation along a great circle (body rates with Ω_z = 0) leaves at zero.
double spin_angle(const World& w, int e, double t, const Vector& y) {
  const Quat rel = w.element(e).attitude0.conjugate() * w.attitude(e, t, y);
  return 2.0 * std::atan2(rel.z(), rel.w());
}

Vec3 angular_momentum(const World& w, double t, const Vector& y) {
  Vec3 l = Vec3::Zero();
  for (int e : w.free_elements()) {
    l += w.attitude(e, t, y) * (w.body(e).inertia * w.omega(e, t, y));
  }
  return l;
}

class Recorder {
 public:
  Recorder(std::span<const PairId> pairs, Series& out, std::vector<model::FailureEvent>& events)
      : pairs_(pairs), out_(out), events_(events) {
    out_.columns.assign(kGlobalColumns.begin(), kGlobalColumns.end());
    for (const PairId& p : pairs_) {
      for (std::string_view f : kPairFields) out_.columns.push_back(col(p, f));
    }
  }

  void record(model::WorldDynamics& dyn, double t, const Vector& y) {
    const World& w = dyn.world();
    const model::EnergySnapshot e = dyn.energies(t, y);
    if (out_.rows.empty()) {
      e0_ = e.total_J();
      l0_ = angular_momentum(w, t, y);
      for (const PairId& p : pairs_) p0_.push_back(centroid_in_plane(w, p.i, p.j, t, y));
    }
    std::vector<double> row;
    row.reserve(out_.columns.size());
    const auto ch = [&](model::Channel c) { return e.channels_J[static_cast<int>(c)]; };
    double speed = 0.0;
    for (int el : w.free_elements()) {
      speed = std::max(speed, model::velocity_en_from_omega(w.attitude(el, t, y), w.omega(el, t, y),
                                                            w.params().planet.radius_m)
                                  .norm());
    }
    row.insert(row.end(),
               {t, e.kinetic_J, e.bond_J, e.collision_J, e.total_J(),
                ch(model::Channel::prescribed_work), ch(model::Channel::friction_loss),
                ch(model::Channel::bond_viscous_loss) + ch(model::Channel::collision_viscous_loss),
                e.damage_loss_J, (e.total_J() - e0_) - e.inputs_J() + e.losses_J(),
                (angular_momentum(w, t, y) - l0_).norm(), speed,
                static_cast<double>(model::check_contacts(w, t, y).size())});
    const std::vector<model::ContactRow> contacts = dyn.contact_rows(t, y);
    for (std::size_t k = 0; k < pairs_.size(); ++k) {
      const PairId& p = pairs_[k];
      const auto it = std::find_if(contacts.begin(), contacts.end(),
                                   [&](const auto& c) { return c.i == p.i && c.j == p.j; });
      const Vec2 now = centroid_in_plane(w, p.i, p.j, t, y);
      const double len = p0_[k].norm();
      const Vec2 n0 = p0_[k] / len;
      const Vec2 d = now - p0_[k];
      const double dn = d.dot(n0), ds = d.dot(geom::perp(n0));
      const double rot = spin_angle(w, p.j, t, y) - spin_angle(w, p.i, t, y);
      if (it == contacts.end()) {
        row.insert(row.end(),
                   {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, dn, ds, dn / len, ds / len, rot});
      } else {
        row.insert(row.end(), {it->bond ? 1.0 : 2.0, it->durability, it->sigma_n_Pa, it->sigma_s_Pa,
                               it->normal_force_N, it->energy_J, it->overlap_area_m2,
                               it->overlap_offset_m2, dn, ds, dn / len, ds / len, rot});
      }
    }
    out_.rows.push_back(std::move(row));
    if (w.events().size() != events_.size()) events_ = w.events();
  }

 private:
  std::span<const PairId> pairs_;
  Series& out_;
  std::vector<model::FailureEvent>& events_;
  double e0_ = 0.0;
  Vec3 l0_ = Vec3::Zero();
  std::vector<Vec2> p0_;
};

// ---- what the closed forms know of a case ------------------------------------------------------

// A builder parameter as the case gives it, or the builder's declared default.
double builder_param(const cases::CaseConfig& c, std::string_view key) {
  if (auto it = c.elements.builder_params.find(std::string(key));
      it != c.elements.builder_params.end()) {
    return it->second;
  }
  for (const cases::BuilderInfo& b : cases::builders()) {
    if (b.name != c.elements.builder) continue;
    for (const auto& p : b.params) {
      if (p.name == key) return p.default_value;
    }
  }
  throw InputError(c.name + ": builder '" + c.elements.builder + "' has no parameter '" +
                   std::string(key) + "'");
}

// Two identical regular hexagons of the hexagon-row builder sharing (or facing) a side, from the
// case's parameters alone: the apothem d = (√3/2)s is the lever of eq 6 and, as the mean apothem
// 2A/P, the collision's lever too, so the bond and collision stiffnesses are both eq 9's
// k* = E h/(2d) per unit length of side.
struct HexPair {
  double s, h, youngs, shear;
  double d() const { return 0.5 * kSqrt3 * s; }
  double centre_distance() const { return 2.0 * d(); }
  double kn() const { return youngs * h / (2.0 * d()); }  // eq 9
  double ks() const { return shear * h / (2.0 * d()); }   // eq 10
  double w() const { return s; }
  double mass_kg() const { return model::Material{}.density_kg_m3 * h * 1.5 * kSqrt3 * s * s; }
  // Face-on overlap of two aligned regular hexagons pressed together by δ (their slanted sides
  // add two triangles): A_i = sδ + δ²/(2√3), and the chord of the boundary inside the other,
  // b_w = −∂A_i/∂x₂·n = s + δ/√3.
  double overlap_m2(double delta) const { return s * delta + delta * delta / (2.0 * kSqrt3); }
  double chord_m(double delta) const { return s + delta / kSqrt3; }
};

HexPair hex_pair(const cases::CaseConfig& c) {
  const double e = builder_param(c, "youngs_modulus_Pa");
  // The builder's rule G = E/2.6 (ν = 0.3, docs/case-format.md).
  return {builder_param(c, "side_m"), builder_param(c, "thickness_m"), e, e / 2.6};
}

// The prescribed (or initial) velocity and spin that the case's element sets give element e.
struct Rates {
  Vec2 velocity_en = Vec2::Zero();
  double spin = 0.0;
};

Rates rates(const cases::CaseConfig& c, int e) {
  Rates r;
  for (const cases::ElementSet& s : c.elements.sets) {
    if (s.group) throw InputError(c.name + ": idealised cases select elements by index");
    if (std::find(s.elements.begin(), s.elements.end(), e) == s.elements.end()) continue;
    if (s.velocity_en_m_s) r.velocity_en = *s.velocity_en_m_s;
    if (s.spin_rad_s) r.spin = *s.spin_rad_s;
  }
  return r;
}

// ---- check and metric helpers ------------------------------------------------------------------

Check within(std::string name, double value, double limit, std::string reason) {
  return {std::move(name), value, limit, std::abs(value) <= limit, std::move(reason)};
}
Check at_most(std::string name, double value, double limit, std::string reason) {
  return {std::move(name), value, limit, value <= limit, std::move(reason)};
}
Check above(std::string name, double value, double limit, std::string reason) {
  return {std::move(name), value, limit, value > limit, std::move(reason)};
}

void add_metric(std::vector<Metric>& m, const cases::CaseConfig& c, std::string name, double value,
                double tolerance, std::string reason) {
  m.push_back({c.name + "/" + std::move(name), value, tolerance, std::move(reason)});
}

double max_abs(const std::vector<double>& a) {
  double m = 0.0;
  for (double x : a) m = std::max(m, std::abs(x));
  return m;
}

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0.0;
  for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k) {
    m = std::max(m, std::abs(a[k] - b[k]));
  }
  return m;
}

double max_of(const std::vector<double>& a) {
  return a.empty() ? 0.0 : *std::max_element(a.begin(), a.end());
}

// The budget closes: (E − E0) − inputs + losses relative to the largest budget term.
Check budget_check(const Series& s, double limit, std::string reason) {
  const auto residual = s.column("residual_J");
  double scale = 0.0;
  for (const char* c : {"kinetic_J", "bond_J", "collision_J", "prescribed_work_J",
                        "friction_loss_J", "damage_loss_J"}) {
    scale = std::max(scale, max_abs(s.column(c)));
  }
  return at_most("energy budget residual / largest budget term", max_abs(residual) / scale, limit,
                 std::move(reason));
}

const std::string kKinematic =
    "no free element: the series are kinematics through the contact law, so only the law and "
    "the parameters move it (rounding ~1e-14)";

// The sphere: element 1's motion and outline seen in element 0's gnomonic plane are the planar
// ones to O((L/R)²) ≈ 7e-8 for L = 1.7 km; 1e-6 leaves a factor 10.
const std::string kSphere =
    "planar closed form; on the sphere the gnomonic contact plane distorts displacements by "
    "O((L/R)²) ≈ 7e-8 (L = 1.7 km), so 1e-6 leaves a factor 10 and a wrong stiffness, lever, sign "
    "or orientation term is off by far more";

// The prescribed work is the force on the prescribed element, mapped to its own plane, times its
// true velocity; the stored energy is evaluated in the gnomonic contact plane. The two agree to
// O((L/R)²) ≈ 7e-8 of the energy (measured 2e-8; 3.6e-10 with 100 m elements, the (L/R)² scaling),
// while RK4's quadrature of the low-degree polynomial work rate within a step is exact.
const std::string kBudgetSphere =
    "the work rate (true velocity × force mapped to the element's plane) and the energy (in the "
    "gnomonic contact plane) agree to O((L/R)²) ≈ 7e-8 of the energy; RK4 integrates the "
    "polynomial work rate within a step exactly";

// Index of the first row at or after time t.
std::size_t row_at(const Series& s, double t) {
  const std::size_t it = s.index("t_s");
  for (std::size_t k = 0; k < s.rows.size(); ++k) {
    if (s.rows[k][it] >= t - 1e-9) return k;
  }
  return s.rows.size() - 1;
}

// ---- II-2.1.1: a single bond under prescribed relative motion ----------------------------------

struct BondReference {
  double sigma_n, sigma_s, energy, normal_force;
};

// Element 0 fixed at the origin of its plane, element 1's centroid at (L, 0); element 1 translated
// by (a, b) (along and across the row) and turned by θ about its own centroid. Its corners start at
// r± = (−d, ±w/2) from its centroid, on element 0's corners, and move by Δ± with δ_n, δ_s their
// components along the normal and ŝ = n̂ turned +90°. The force on the contact is eq 13 from the
// mean displacement; the energy (DESIGN.md item 3) is, per component with stiffness k,
// (w k/6)(δ₊² + δ₊δ₋ + δ₋²) for the distributed law and (w k/4)(δ₊² + δ₋²) for corner springs.
BondReference single_bond(const HexPair& p, bool element_centric, bool distributed, double a,
                          double b, double theta) {
  const double w = p.w(), d = p.d(), big_l = p.centre_distance();
  const Vec2 n = element_centric ? Vec2(big_l + a, b).normalized() : Vec2(1.0, 0.0);
  const Vec2 s = geom::perp(n);
  const double c = std::cos(theta), sn = std::sin(theta);
  BondReference r{0.0, 0.0, 0.0, 0.0};
  double dn[2], ds[2];
  for (int k = 0; k < 2; ++k) {
    const Vec2 r0(-d, (k == 0 ? 0.5 : -0.5) * w);
    const Vec2 delta = Vec2(a, b) + Vec2(c * r0.x() - sn * r0.y(), sn * r0.x() + c * r0.y()) - r0;
    dn[k] = delta.dot(n);
    ds[k] = delta.dot(s);
    r.normal_force -= 0.5 * w * p.kn() * dn[k];  // F⊥ = −f·n̂, compressive positive
    r.sigma_s -= 0.5 * w * p.ks() * ds[k] / (w * p.h);
  }
  const auto quad = [&](const double* x) {
    return distributed ? w / 6.0 * (x[0] * x[0] + x[0] * x[1] + x[1] * x[1])
                       : 0.25 * w * (x[0] * x[0] + x[1] * x[1]);
  };
  r.energy = p.kn() * quad(dn) + p.ks() * quad(ds);
  r.sigma_n = r.normal_force / (w * p.h);  // eq 15
  return r;
}

void evaluate_single_bond(const IdealisedRecord& rec, std::vector<Check>& checks,
                          std::vector<Metric>& metrics) {
  const cases::CaseConfig& c = rec.config;
  const HexPair p = hex_pair(c);
  const Rates r1 = rates(c, 1);
  const bool ec = c.params.bond.normal == contact::BondNormal::element_centric;
  const bool distributed = c.params.bond.couple == contact::BondCouple::distributed;
  const Series& s = rec.series;
  const PairId pr{0, 1};
  const auto t = s.column("t_s");
  std::vector<double> sn_ref, ss_ref, w_ref;
  for (double tk : t) {
    const BondReference b = single_bond(p, ec, distributed, r1.velocity_en.x() * tk,
                                        r1.velocity_en.y() * tk, r1.spin * tk);
    sn_ref.push_back(b.sigma_n);
    ss_ref.push_back(b.sigma_s);
    w_ref.push_back(b.energy);
  }
  const double stress_scale = std::max(max_abs(sn_ref), max_abs(ss_ref));
  const double w_scale = max_abs(w_ref);
  checks.push_back(at_most("σ_n − closed form, max / stress scale",
                           max_abs_diff(s.column(col(pr, "sigma_n_Pa")), sn_ref) / stress_scale,
                           1e-6, "σ_n = −k*_n mean(δ_n)/h (eq 9, 15); " + kSphere));
  checks.push_back(at_most("σ_s − closed form, max / stress scale",
                           max_abs_diff(s.column(col(pr, "sigma_s_Pa")), ss_ref) / stress_scale,
                           1e-6, "σ_s = −k*_s mean(δ_s)/h (eq 10, 16); " + kSphere));
  checks.push_back(
      at_most("W_b − closed form, max / max W_b",
              max_abs_diff(s.column(col(pr, "energy_J")), w_ref) / w_scale, 1e-6,
              std::string(distributed ? "W_b = (w/6) Σ k (δ₊² + δ₊δ₋ + δ₋²), distributed law"
                                      : "W_b = Σ_c ¼ w (k_n δ_n² + k_s δ_s²), corner springs") +
                  " (DESIGN.md item 3); " + kSphere));
  checks.push_back(at_most("bond failures", static_cast<double>(rec.events.size()), 0.0,
                           "strengths of 1e12 Pa: the bond must stay intact"));
  checks.push_back(budget_check(
      s, 1e-7, "no free element, no dissipation: prescribed work = W_b; " + kBudgetSphere));
  const double te = t.back();
  const std::size_t last = s.rows.size() - 1;
  const double w_end = s.rows[last][s.index(col(pr, "energy_J"))];
  if (r1.velocity_en.y() != 0.0) {
    const double delta = r1.velocity_en.y() * te;
    const double ell2 = p.centre_distance() * p.centre_distance() + delta * delta;
    const double sn_ec = -p.kn() * delta * delta / (std::sqrt(ell2) * p.h);
    const double sn_end = s.rows[last][s.index(col(pr, "sigma_n_Pa"))];
    if (ec) {
      // The centroid line turns by atan(δ/L): the slide opens the bond by δ²/ℓ.
      const double dw = 0.5 * p.w() * (p.kn() - p.ks()) * std::pow(delta, 4) / ell2;
      const double w_jc = 0.5 * p.ks() * p.w() * delta * delta;
      checks.push_back(within("(W_b − ½ k_s w δ²) / [½ w (k_n − k_s) δ⁴/ℓ²] − 1 at the end",
                              (w_end - w_jc) / dw - 1.0, 3e-4,
                              "the element-centric excess over the joint-centric energy is "
                              "second order, ½ w (k_n − k_s) δ⁴/ℓ² ≈ 1.3e-3 W_b here; the model's "
                              "W_b is good to the sphere's 7e-8 W_b, 5e-5 of the excess"));
      checks.push_back(within("σ_n / (−k_n δ²/(ℓ h)) − 1 at the end", sn_end / sn_ec - 1.0, 1e-5,
                              "the turned normal opens the bond by δ²/ℓ (σ_n ≈ −0.83 MPa); the "
                              "sphere's 7e-8 of σ_s (11 MPa) is 1e-6 of it"));
    } else {
      checks.push_back(at_most("|σ_n| / (k_n δ²/(ℓ h)) at the end", std::abs(sn_end / sn_ec), 1e-5,
                               "the joint-centric normal (element 0's side) does not turn: no "
                               "second-order opening, unlike the element-centric normal (the "
                               "sphere's 7e-8 of σ_s is 1e-6 of that opening's stress)"));
    }
    add_metric(metrics, c, "shear_stress_end_Pa", s.rows[last][s.index(col(pr, "sigma_s_Pa"))],
               1e-9 * stress_scale, kKinematic);
    // The joint-centric σ_n is rounding and sphere noise (~1e-9 of the stress scale): no metric.
    if (ec) add_metric(metrics, c, "normal_stress_end_Pa", sn_end, 1e-9 * stress_scale, kKinematic);
  } else if (r1.spin != 0.0) {
    // Corners at (∓θ w/2, −θ d): the couple k_n w³θ²/(2c), c = 12 distributed (∫ over the
    // side) or 4 (corner springs), plus the shear of the uniform −θ d.
    const double th = r1.spin * te;
    const double couple_c = distributed ? 12.0 : 4.0;
    const double small = p.kn() * std::pow(p.w(), 3) * th * th / (2.0 * couple_c) +
                         p.ks() * p.w() * p.d() * p.d() * th * th / 2.0;
    checks.push_back(within(std::string("W_b / (k_n w³θ²/") + (distributed ? "24" : "8") +
                                " + k_s w d²θ²/2) − 1 at the end",
                            w_end / small - 1.0, th * th,
                            "the small-angle corner displacements (∓θ w/2, −θ d) drop terms of "
                            "relative order θ² (sin θ = θ − θ³/6, 1 − cos θ = θ²/2)"));
    add_metric(metrics, c, "shear_stress_end_Pa", s.rows[last][s.index(col(pr, "sigma_s_Pa"))],
               1e-9 * stress_scale, kKinematic);
  } else {
    add_metric(metrics, c, "normal_stress_end_Pa", s.rows[last][s.index(col(pr, "sigma_n_Pa"))],
               1e-9 * stress_scale, kKinematic);
  }
  add_metric(metrics, c, "bond_energy_end_J", w_end, 1e-9 * w_scale, kKinematic);
}

// ---- II-2.1.2: collisions among a few elements -------------------------------------------------

void evaluate_collisions(const IdealisedRecord& rec, std::vector<Check>& checks,
                         std::vector<Metric>& metrics) {
  const cases::CaseConfig& c = rec.config;
  const Series& s = rec.series;
  const HexPair p = hex_pair(c);
  const auto ke = s.column("kinetic_J");
  const double ke0 = ke.front(), ke1 = ke.back();
  const double v0 = rates(c, 0).velocity_en.norm();
  int met = 0;
  double overlap_end = 0.0;
  for (const PairId pr : {PairId{0, 1}, PairId{1, 2}, PairId{0, 2}}) {
    const auto a = s.column(col(pr, "A_i_m2"));
    met += max_of(a) > 0.0;
    overlap_end += a.back();
  }
  checks.push_back(above("pairs that collided (must exceed the limit)", met, 1.0,
                         "element 0 hits 1, which hits 2: a chain of at least two collisions"));
  checks.push_back(at_most("overlap left at the end (m²)", overlap_end, 0.0,
                           "every contact has ended, so the kinetic energy is compared with no "
                           "elastic energy stored"));
  // The total angular momentum about the sphere's centre; element 0's m R v0 is its scale.
  const double l_scale = p.mass_kg() * c.params.planet.radius_m * v0;
  checks.push_back(at_most("angular momentum change / (m R v0)",
                           max_abs(s.column("ang_momentum_change_kg_m2_s")) / l_scale, 1e-6,
                           "pair forces equal and opposite, mapped between tangent planes with "
                           "the ξ normalisation (Sect. 4.3): conserved to the O(L/R) = 3e-4 "
                           "frame mismatch of the exchanged momentum, itself ≤ 1e-3 of m R v0"));
  const bool elastic = c.params.collision.friction_coefficient == 0.0 &&
                       c.params.collision.viscous_coefficient == 0.0;
  if (elastic) {
    checks.push_back(within("kinetic energy after / before − 1", ke1 / ke0 - 1.0, 1e-6,
                            "frictionless, undamped: the area potential returns all elastic "
                            "energy (Feng et al. 2012); lie-rk4 loses 2e-5 at dt = 0.05 s and "
                            "3.4e-7 at 0.02 s (fourth order), so 1e-6 leaves a factor 3"));
    add_metric(metrics, c, "kinetic_energy_returned", ke1 / ke0, 1e-7,
               "fixed-step integration error of this case (~1e-8), reproducible to rounding; a "
               "changed contact law or stepper moves it by more");
  } else {
    const double lost = ke0 - ke1;
    const double friction = s.column("friction_loss_J").back();
    checks.push_back(above("kinetic energy lost / initial (must exceed the limit)", lost / ke0,
                           1e-3,
                           "oblique contacts slide, and Coulomb friction (eq 20-22) dissipates"));
    checks.push_back(within("(kinetic energy lost − friction loss) / kinetic energy lost",
                            (lost - friction) / lost, 5e-4,
                            "with no elastic energy left and no other channel, the energy lost is "
                            "the friction channel's; the integration error at the kinks of contact "
                            "onset and stick-slip (~1e-6 of the kinetic energy) is 4e-5 of the 2 % "
                            "lost"));
    add_metric(metrics, c, "kinetic_energy_lost_fraction", lost / ke0, 1e-6,
               "fixed-step run, reproducible to rounding; a changed friction coefficient or cap "
               "moves it far more (λ 0.5 → 0.6 moves it by 4 %)");
  }
  checks.push_back(budget_check(
      s, elastic ? 1e-6 : 5e-6,
      elastic ? "free elements integrated by lie-rk4: the budget closes to its O(dt⁴) error, "
                "~1e-8 of the kinetic energy"
              : "lie-rk4 with friction: the slip relaxes at 1/τ in the stick-slip transitions, "
                "τ = 4 dt (collision.cap_time_s = 0), so RK4 resolves it with dt/τ = 0.25; "
                "measured 2.2e-6 (τ = dt gave 3e-7: the relaxation then finished within a step)"));
}

// ---- II-2.1.3: bonded versus collision response under the same compression ---------------------

void evaluate_bond_vs_collision(const IdealisedRecord& rec, std::vector<Check>& checks,
                                std::vector<Metric>& metrics) {
  const cases::CaseConfig& c = rec.config;
  const Series& s = rec.series;
  const HexPair p = hex_pair(c);
  const double v = -rates(c, 1).velocity_en.x();
  const PairId bond{0, 1}, coll{2, 3};
  const auto t = s.column("t_s");
  std::vector<double> fb, fc, wb, wc;
  for (double tk : t) {
    const double d = v * tk;
    fb.push_back(p.kn() * p.w() * d);                             // eq 13
    fc.push_back(p.kn() / p.s * p.overlap_m2(d) * p.chord_m(d));  // eq 19, γ = 1/s̄
    wb.push_back(0.5 * p.kn() * p.w() * d * d);                   // uniform Δ: either couple law
    wc.push_back(p.kn() * std::pow(p.overlap_m2(d), 2) / (2.0 * p.s));  // eq 31
  }
  const auto fb_m = s.column(col(bond, "normal_force_N"));
  const auto fc_m = s.column(col(coll, "normal_force_N"));
  checks.push_back(at_most("bond force − k* w δ, max / max", max_abs_diff(fb_m, fb) / max_abs(fb),
                           1e-6, "eq 13 for pure normal compression; " + kSphere));
  checks.push_back(at_most("collision force − (k*/s̄) A_i b_w, max / max",
                           max_abs_diff(fc_m, fc) / max_abs(fc), 1e-6,
                           "eq 19 with γ = 1/s̄ (eq 25) and the exact overlap of aligned "
                           "hexagons; " +
                               kSphere));
  checks.push_back(at_most("bond energy − ½ k* w δ², max / max",
                           max_abs_diff(s.column(col(bond, "energy_J")), wb) / max_abs(wb), 1e-6,
                           kSphere));
  checks.push_back(at_most("collision energy − k* A_i²/(2 s̄), max / max",
                           max_abs_diff(s.column(col(coll, "energy_J")), wc) / max_abs(wc), 1e-6,
                           "eq 31; " + kSphere));
  double worst = 0.0;
  for (std::size_t k = 1; k < t.size(); ++k) {
    worst = std::max(worst, std::abs(fc_m[k] / fb_m[k] - 1.0) / (v * t[k] / p.w()));
  }
  checks.push_back(at_most("max |F_c/F_b − 1| / (δ/w)", worst, 1.0,
                           "Sect. 3.1: with γ = 1/s̄ the two agree to O(δ/w); exactly, F_c/F_b = "
                           "1 + (√3/2) δ/s + δ²/(6 s²), a coefficient below 1"));
  const double de = v * t.back();
  const double ratio_end = fc_m.back() / fb_m.back();
  checks.push_back(within("(F_c/F_b − 1)/(δ/w) − (√3/2 + δ/(6w)) at the end",
                          (ratio_end - 1.0) / (de / p.w()) - (0.5 * kSqrt3 + de / (6.0 * p.w())),
                          1e-3,
                          "the O(δ/w) coefficient of the aligned-hexagon overlap; a γ other than "
                          "1/s̄ or a wrong chord changes it at O(1)"));
  double dmin = 1.0;
  for (const PairId pr : {bond, coll}) dmin = std::min(dmin, s.column(col(pr, "D")).back());
  checks.push_back(within("1 − min durability", 1.0 - dmin, 0.0,
                          "strengths of 1e12 Pa: neither the bond nor the collision weakens"));
  checks.push_back(
      budget_check(s, 1e-7, "no free element: prescribed work = W_b + W_c; " + kBudgetSphere));
  add_metric(metrics, c, "force_ratio_end", ratio_end, 1e-9, kKinematic);
  add_metric(metrics, c, "collision_force_end_N", fc_m.back(), 1e-9 * fc_m.back(), kKinematic);
}

// ---- II-2.2.1: three elements in tension with weakening ----------------------------------------

struct Timeline {
  std::vector<double> t, d, state, sigma_n;
};

Timeline pair_timeline(const Series& s, const PairId& p) {
  return {s.column("t_s"), s.column(col(p, "D")), s.column(col(p, "state")),
          s.column(col(p, "sigma_n_Pa"))};
}

const model::FailureEvent* event_of(const std::vector<model::FailureEvent>& ev, const PairId& p) {
  for (const auto& e : ev) {
    if (e.i == p.i && e.j == p.j) return &e;
  }
  return nullptr;
}

void evaluate_tension(const IdealisedRecord& rec, std::vector<Check>& checks,
                      std::vector<Metric>& metrics) {
  const cases::CaseConfig& c = rec.config;
  const Series& s = rec.series;
  const HexPair p = hex_pair(c);
  const contact::Strength& st = c.params.bond.strength;
  const double v = rates(c, 2).velocity_en.x();  // each bond opens at v: the middle stays
  const double dt = c.time.dt_s;
  const double fr = st.failure_rate_per_s;
  const bool abrupt = st.mode == contact::DurabilityMode::abrupt;
  // Onset: the first step with k* v t/h > |σ_t| (eq 17 with eq 29: independent of D_b).
  const double t_on = std::abs(st.tensile_Pa) * p.h / (p.kn() * v);
  const double t_k0 = (std::floor(t_on / dt) + 1.0) * dt;
  const int n_fail = abrupt ? 1 : static_cast<int>(std::ceil((1.0 - st.threshold) / (fr * dt)));
  const double t_fail = t_k0 + (n_fail - 1) * dt;
  double damage_ref = 0.0;
  for (const PairId pr : {PairId{0, 1}, PairId{1, 2}}) {
    const std::string lab = " [" + pair_label(pr) + "]";
    const Timeline tl = pair_timeline(s, pr);
    double rise = 0.0, rate_err = 0.0, elastic_err = 0.0, t_onset = -1.0, d_last = 1.0;
    for (std::size_t k = 0; k < tl.t.size(); ++k) {
      if (tl.state[k] != 1.0) break;
      d_last = tl.d[k];
      // eq 28: the stiffness is k* D_b, so σ_n = −D_b k* v t/h on the elastic and softening branch.
      elastic_err =
          std::max(elastic_err, std::abs(tl.sigma_n[k] + tl.d[k] * p.kn() * v * tl.t[k] / p.h));
      if (k == 0) continue;
      rise = std::max(rise, tl.d[k] - tl.d[k - 1]);
      if (t_onset < 0.0 && tl.d[k] < 1.0) t_onset = tl.t[k];
      // In tensile failure dD_b/dt = −f_r (eq 27). The step's criterion used D_b before the
      // step; σ_n ∝ D_b at fixed geometry, so σ_n < σ_t D_b with both after it is the same test.
      const bool failing = tl.sigma_n[k] < st.tensile_Pa * tl.d[k];
      const double expected = failing ? -fr : 0.0;
      if (!abrupt) rate_err = std::max(rate_err, std::abs((tl.d[k] - tl.d[k - 1]) / dt - expected));
    }
    checks.push_back(at_most("largest rise of D_b" + lab, rise, 0.0,
                             "durability never increases (eq 27 with |σ_t|, DESIGN.md item 2)"));
    checks.push_back(at_most("σ_n + D_b k* v t/h, max / |σ_t|" + lab,
                             elastic_err / std::abs(st.tensile_Pa), 1e-6,
                             "eq 15 with eq 28's damaged stiffness; " + kSphere));
    if (!abrupt) {
      checks.push_back(at_most("measured dD_b/dt − eq 27 rate, max / f_r" + lab, rate_err / fr,
                               1e-9,
                               "−f_r while σ_n < σ̃_t, 0 otherwise: one subtraction of f_r dt per "
                               "step, rounding ~1e-16 / (f_r dt)"));
      checks.push_back(within("first weakened step − first step past t_on (s)" + lab,
                              t_onset - t_k0, 0.5 * dt,
                              "t_on = |σ_t| h/(k* v) in closed form; the onset is the first step "
                              "after it"));
      const double x = (d_last - st.threshold) / (fr * dt);
      checks.push_back(above("(last D_b − D_c°)/(f_r dt) (must exceed the limit)" + lab, x, 0.0,
                             "the bond is still a bond while D_b > D_c°"));
      checks.push_back(at_most("(last D_b − D_c°)/(f_r dt)" + lab, x, 1.0 + 1e-9,
                               "it fails on the step at which D_b reaches D_c°"));
    }
    const model::FailureEvent* ev = event_of(rec.events, pr);
    checks.push_back(within("failure time − closed form (s)" + lab,
                            ev ? ev->t_s - t_fail : std::numeric_limits<double>::infinity(),
                            1.001 * dt,
                            "onset step + ⌈(1 − D_c°)/(f_r dt)⌉ − 1 steps (abrupt: the onset "
                            "step); rounding of the accumulated D_b may move it by one step"));
    checks.push_back(
        within("failure mode is tension and leaves no contact" + lab,
               ev && ev->mode == contact::FailureMode::tension && !ev->became_collision ? 0.0 : 1.0,
               0.0, "tensile failure with no overlap has nothing to transition"));
    // Energy released (eq 28): each weakening step releases ½ k* w δ² f_r dt at fixed geometry,
    // the failure the ½ D_b k* w δ² the bond still holds.
    if (ev) {
      const int k_fail = static_cast<int>(std::lround(ev->t_s / dt));
      const int k0 = static_cast<int>(std::lround(t_k0 / dt));
      for (int k = k0; k < k_fail && !abrupt; ++k) {
        damage_ref += 0.5 * p.kn() * p.w() * std::pow(v * k * dt, 2) * fr * dt;
      }
      damage_ref += 0.5 * d_last * p.kn() * p.w() * std::pow(v * ev->t_s, 2);
    }
  }
  const double damage = s.column("damage_loss_J").back();
  checks.push_back(within("damage loss / closed form − 1", damage / damage_ref - 1.0, 1e-6,
                          "Σ ½ k* w δ² f_r dt over the weakening steps + the energy left at "
                          "failure; " +
                              kSphere));
  checks.push_back(at_most("largest speed of the middle element / v",
                           max_abs(s.column("max_free_speed_m_s")) / v, 1e-6,
                           "symmetric loading: the two bonds pull equally on the middle element; "
                           "their evaluation in different tangent planes differs by O((L/R)²)"));
  checks.push_back(
      budget_check(s, 1e-7, "prescribed work = W_b + kinetic + damage loss; " + kBudgetSphere));
  const auto ev0 = event_of(rec.events, PairId{0, 1});
  add_metric(metrics, c, "failure_time_s", ev0 ? ev0->t_s : 0.0, 1.001 * dt,
             "failure is quantised to steps; a change of 1 % in σ_t moves the onset by ~6 steps");
  add_metric(metrics, c, "damage_loss_J", damage, 1e-6 * damage,
             "kinematics through the laws (the middle element stays put): rounding only");
  add_metric(metrics, c, "peak_tensile_stress_Pa",
             max_abs(s.column(col(PairId{0, 1}, "sigma_n_Pa"))), 1e-9 * std::abs(st.tensile_Pa),
             kKinematic);
}

// ---- II-2.2.2: element-centric versus joint-centric normal -------------------------------------

cases::CaseConfig joint_centric_twin(const cases::CaseConfig& c) {
  cases::CaseConfig t = c;
  t.params.bond.normal = contact::BondNormal::joint_centric;
  return t;
}

std::vector<double> relative_difference(const Series& a, const Series& b, double from_t) {
  const auto wa = a.column("bond_J"), wb = b.column("bond_J"), t = a.column("t_s");
  std::vector<double> out;
  for (std::size_t k = 0; k < std::min(wa.size(), wb.size()); ++k) {
    if (t[k] >= from_t) out.push_back((wa[k] - wb[k]) / wb[k]);
  }
  return out;
}

void orientation_common(const IdealisedRecord& rec, std::vector<Check>& checks) {
  for (const Series* s : {&rec.series, &rec.twin_series}) {
    const std::string lab = s == &rec.series ? " [element-centric]" : " [joint-centric]";
    const double ke = s->column("kinetic_J").back(), wb = s->column("bond_J").back();
    checks.push_back(at_most("kinetic / bond energy at the end" + lab, ke / wb, 1e-2,
                             "quasi-static loading: the comparison is of two equilibria"));
    Check b = budget_check(*s, 1e-6,
                           "free elements integrated by lie-rk4: the budget closes to its O(dt⁴) "
                           "error");
    b.name += lab;
    checks.push_back(b);
  }
}

void evaluate_orientation_aligned(const IdealisedRecord& rec, std::vector<Check>& checks,
                                  std::vector<Metric>& metrics) {
  const auto& s = rec.series;
  const auto wa = s.column("bond_J"), wb = rec.twin_series.column("bond_J");
  checks.push_back(at_most("|W_ec − W_jc|, max / max W", max_abs_diff(wa, wb) / max_abs(wb), 1e-9,
                           "aligned regular hexagons in pure tension: the centroid line is the "
                           "side normal at every instant, so the two normals are one vector up to "
                           "rounding (~1e-13 rad from the builder's lon/lat vertices)"));
  orientation_common(rec, checks);
  add_metric(metrics, rec.config, "bond_energy_end_J", wa.back(), 1e-6 * wa.back(),
             "fixed-step run, reproducible to rounding; a changed stiffness moves it at O(1)");
}

// The largest |sin φ|, φ the angle between a bond's side normal and its centroid line in the
// initial lattice (the case's geometry, not its dynamics).
double largest_normal_tilt(const cases::CaseConfig& c) {
  const World w(cases::make_world_spec(c));
  const Vector y0 = w.initial_state();
  double worst = 0.0;
  for (const model::BondContact& b : w.bonds()) {
    const auto& v = w.element(b.i).vertices_m;
    const Vec2 side = v[(b.side_i + 1) % v.size()] - v[b.side_i];
    const Vec2 n_jc = Vec2(side.y(), -side.x()).normalized();
    const Vec2 n_ec = centroid_in_plane(w, b.i, b.j, 0.0, y0).normalized();
    worst = std::max(worst, std::abs(geom::cross(n_jc, n_ec)));
  }
  return worst;
}

void evaluate_orientation_perturbed(const IdealisedRecord& rec, std::vector<Check>& checks,
                                    std::vector<Metric>& metrics) {
  const double tilt = largest_normal_tilt(rec.config);
  const auto& mat = rec.config.elements.lattice.material;
  // ε = (E/G − 1) max |sin φ|.
  const double eps = (mat.youngs_modulus_Pa / mat.shear_modulus_Pa - 1.0) * tilt;
  const double te = rec.series.column("t_s").back();
  const auto rel = relative_difference(rec.series, rec.twin_series, 0.25 * te);
  const double worst = max_abs(rel);
  checks.push_back(at_most("|W_ec − W_jc| / W_jc, max over the last 3/4 of the run", worst,
                           eps / (1.0 - eps),
                           "per corner the two frames differ by at most (E/G − 1)|sin φ| W_jc for "
                           "the same displacement (φ: angle between the normals, ≤ " +
                               std::to_string(std::asin(tilt)) +
                               " rad here); at equilibrium each run minimises its own energy "
                               "for the same boundary, so the totals differ by ≤ ε/(1 − ε)"));
  checks.push_back(above("|W_ec − W_jc| / W_jc, max (must exceed the limit)", worst, 1e-6,
                         "the perturbation tilts the normals by O(0.1) rad: the orientations "
                         "must differ far above rounding"));
  orientation_common(rec, checks);
  const double w_end = rec.series.column("bond_J").back();
  add_metric(metrics, rec.config, "bond_energy_end_J", w_end, 1e-6 * w_end,
             "fixed-step run, reproducible to rounding; a changed stiffness or normal moves it "
             "more");
  add_metric(metrics, rec.config, "orientation_difference_end", rel.back(), 1e-6,
             "relative difference of two reproducible runs; the orientation terms move it at "
             "O(ε)");
}

// ---- II-2.2.3: three elements in compression through failure -----------------------------------

// Largest |σ_n − D_b k* v t/h| while the pair is a bond closing (v > 0) or opening (v < 0) at v.
double bond_stress_error(const Series& s, const PairId& pr, const HexPair& p, double v) {
  const auto t = s.column("t_s");
  const auto sn = s.column(col(pr, "sigma_n_Pa"));
  const auto state = s.column(col(pr, "state"));
  const auto d = s.column(col(pr, "D"));
  double e = 0.0;
  for (std::size_t k = 0; k < t.size() && state[k] == 1.0; ++k) {
    e = std::max(e, std::abs(sn[k] - d[k] * p.kn() * v * t[k] / p.h));
  }
  return e;
}

void evaluate_compression(const IdealisedRecord& rec, std::vector<Check>& checks,
                          std::vector<Metric>& metrics) {
  const cases::CaseConfig& c = rec.config;
  const Series& s = rec.series;
  const HexPair p = hex_pair(c);
  const contact::Strength& st = c.params.bond.strength;
  const contact::TransitionParams& tp = c.params.bond.transition;
  const double v = rates(c, 0).velocity_en.x();
  const double dt = c.time.dt_s;
  // Onset: the first step with k* v t/h > σ_c (eq 17, 29: independent of D_b); abrupt failure
  // there, gradual after ⌈(1 − D_c°)/(f_r |σ_t|/σ_c dt)⌉ weakening steps (eq 27, DESIGN.md item 2).
  const bool abrupt = st.mode == contact::DurabilityMode::abrupt;
  const double rate = st.failure_rate_per_s * std::abs(st.tensile_Pa) / st.compressive_Pa;
  const double t_k0 = (std::floor(st.compressive_Pa * p.h / (p.kn() * v) / dt) + 1.0) * dt;
  const double t_fail =
      abrupt ? t_k0 : t_k0 + (std::ceil((1.0 - st.threshold) / (rate * dt)) - 1.0) * dt;
  double f_ratio = 0.0, w_ratio = 0.0;
  for (const PairId pr : {PairId{0, 1}, PairId{1, 2}}) {
    const std::string lab = " [" + pair_label(pr) + "]";
    const model::FailureEvent* ev = event_of(rec.events, pr);
    checks.push_back(within(
        "failed in compression and became a collision contact" + lab,
        ev && ev->mode == contact::FailureMode::compression && ev->became_collision ? 0.0 : 1.0,
        0.0, "σ_n > σ_c with no shear: compressive failure, matched (eq 32)"));
    const auto state = s.column(col(pr, "state"));
    if (!abrupt) {
      // dD_b/dt = −f_r |σ_t|/σ_c while σ_n > σ_c D_b (recorded after the step), 0 before; over
      // every bond sample, so that a healing joint (the printed σ_t) that never fails is caught.
      const auto dd = s.column(col(pr, "D"));
      const auto sn = s.column(col(pr, "sigma_n_Pa"));
      double err = 0.0, rise = 0.0;
      for (std::size_t m = 1; m < state.size() && state[m] == 1.0; ++m) {
        const double expected = sn[m] > st.compressive_Pa * dd[m] ? -rate : 0.0;
        err = std::max(err, std::abs((dd[m] - dd[m - 1]) / dt - expected) / rate);
        rise = std::max(rise, dd[m] - dd[m - 1]);
      }
      checks.push_back(at_most("measured dD_b/dt − eq 27 rate, max / (f_r |σ_t|/σ_c)" + lab, err,
                               1e-9,
                               "compressive failure weakens at f_r |σ_t|/σ_c (the printed σ_t "
                               "would heal the joint); one subtraction per step"));
      checks.push_back(at_most("largest rise of D_b" + lab, rise, 0.0,
                               "durability never increases (DESIGN.md item 2)"));
    }
    if (!ev) continue;
    checks.push_back(within("failure time − closed form (s)" + lab, ev->t_s - t_fail, 1.001 * dt,
                            abrupt ? "abrupt failure on the onset step"
                                   : "onset step + ⌈(1 − D_c°)/(f_r |σ_t|/σ_c dt)⌉ − 1 steps; "
                                     "rounding of the accumulated D_b may move it by one"));
    const std::size_t k = row_at(s, ev->t_s);
    const double d_prev = s.column(col(pr, "D"))[k - 1];
    const double delta = v * ev->t_s;
    // The bond at failure (durability of the step before, geometry of the failure step).
    const double f_bond = d_prev * p.kn() * p.w() * delta;
    const double w_bond = 0.5 * d_prev * p.kn() * p.w() * delta * delta;
    const double a_i = p.overlap_m2(delta), g = p.chord_m(delta);
    const double factor = tp.rule == contact::TransitionRule::solve_32_33 ? 2.0 : 1.0;
    // Collision k*_e = the bond's k* and s̄ = s for regular hexagons (Sect. 3.1). In terms of the
    // excess e = A_i − A_o: e_s from eq 33 (or eq 34 as printed), e_f the excess that gives
    // α F⊥_b at D_c = 1; eq 35 gives D_c = e_f / min(e_s, A_i). With the default D_c ≤ 1 cap and
    // that D_c > 1: D_c = 1, e = min(√(e_f e_s), A_i) (contact/transition.hpp).
    const double sbar = p.s;
    const double e_s = factor * g * tp.beta * w_bond / (tp.alpha * f_bond);
    const double e_f = tp.alpha * f_bond * sbar / (p.kn() * g);
    const bool clamped = e_s > a_i;
    const double e_match = std::min(e_s, a_i);
    const bool capped = tp.durability == contact::TransitionDurability::capped && e_f > e_match;
    const double excess = capped ? std::min(std::sqrt(e_f * e_s), a_i) : e_match;
    const double dc = capped ? 1.0 : e_f / e_match;
    const double f_expect = dc * p.kn() * g * excess / sbar;
    const double w_expect = dc * p.kn() * excess * excess / (2.0 * sbar);
    const double f_post = s.column(col(pr, "normal_force_N"))[k];
    const double w_post = s.column(col(pr, "energy_J"))[k];
    checks.push_back(within("a collision contact right after failure" + lab, state[k] - 2.0, 0.0,
                            "the failed bond is replaced at the failure step"));
    checks.push_back(within(std::string(capped ? "F_c / (D_c = 1: k* g e/s̄)" : "F_c / (α F⊥_b)") +
                                " − 1 right after failure" + lab,
                            f_post / f_expect - 1.0, 1e-6,
                            (capped ? std::string("D_c capped at 1: the force gives way to keep "
                                                  "the energy bound; ")
                                    : std::string("eq 32 imposed at the failure geometry; ")) +
                                "F⊥_b = D_b k* w δ closed form; " + kSphere));
    checks.push_back(
        within(std::string("W_c / ") +
                   (capped    ? "(D_c = 1: k* e²/(2 s̄)) [D_c capped]"
                    : clamped ? "(α F⊥_b A_i/(2 b_w)) [A_o clamped]"
                              : (factor == 2.0 ? "(β W⊥_b)" : "(β W⊥_b / 2) [eq 34 as printed]")) +
                   " − 1 right after failure" + lab,
               w_post / w_expect - 1.0, 1e-6,
               "eq 33 (or the A_o ≥ 0 clamp: force still α F⊥_b, energy "
               "α F⊥_b A_i/(2 b_w); or the D_c ≤ 1 cap: e = min(√(e_f e_s), A_i)); "
               "A_i = sδ + δ²/(2√3), b_w = s + δ/√3; " +
                   kSphere));
    checks.push_back(at_most("W_c / (β W⊥_b) right after failure" + lab,
                             w_post / (tp.beta * w_bond), 1.0 + 1e-6,
                             "the transition never keeps more than β W⊥_b (Sect. 3.3); W⊥_b in "
                             "closed form, so " +
                                 kSphere));
    checks.push_back(at_most("−A_o right after failure (m²)" + lab, -s.column(col(pr, "A_o_m2"))[k],
                             0.0, "A_o ≥ 0: the overlap is never inflated (Sect. 3.3)"));
    f_ratio = f_post / f_bond;
    w_ratio = w_post / w_bond;
  }
  checks.push_back(
      at_most("σ_n before failure − D_b k* v t/h, max / σ_c",
              bond_stress_error(s, PairId{0, 1}, p, v) / st.compressive_Pa, 1e-6,
              "eq 15 with eq 28's damaged stiffness, compressive positive; " + kSphere));
  checks.push_back(at_most("largest speed of the middle element / v",
                           max_abs(s.column("max_free_speed_m_s")) / v, 1e-6,
                           "symmetric loading and a symmetric transition: the middle element "
                           "feels no net force"));
  checks.push_back(budget_check(s, 1e-7,
                                "prescribed work = W_b + W_c + kinetic + damage loss (the "
                                "transition's release); " +
                                    kBudgetSphere));
  const auto ev0 = event_of(rec.events, PairId{0, 1});
  add_metric(metrics, c, "failure_time_s", ev0 ? ev0->t_s : 0.0, 1.001 * dt,
             "failure is quantised to steps; a 1 % change of σ_c moves it by ~3 steps (and of "
             "f_r or σ_t, in gradual failure, by ~0.7 steps per step of weakening)");
  add_metric(metrics, c, "post_failure_force_ratio", f_ratio, 1e-6,
             "α by construction; moves only with α or the transition rule");
  add_metric(metrics, c, "post_failure_energy_ratio", w_ratio, 1e-6,
             "β or the clamp's value, set by α, β, the rule and the overlap geometry");
}

// ---- Sect. 3.4: post-failure weakening ---------------------------------------------------------

void evaluate_post_failure(const IdealisedRecord& rec, std::vector<Check>& checks,
                           std::vector<Metric>& metrics) {
  const cases::CaseConfig& c = rec.config;
  const Series& s = rec.series;
  const HexPair p = hex_pair(c);
  const contact::Strength& st = c.params.bond.strength;
  const contact::WeakeningParams& wk = c.params.collision.weakening;
  const double v = -rates(c, 1).velocity_en.x();
  const double dt = c.time.dt_s;
  const double sbar = p.s;
  const double rate = wk.gamma * st.failure_rate_per_s * std::abs(st.tensile_Pa) /
                      st.compressive_Pa;  // eq 36, sign fixed (DESIGN.md item 2)
  // σ_n = D_c k* (A_i − A_o)/(s̄ h) exceeds σ_c D_c exactly when A_i − A_o > ΔA = σ_c s̄ h/k*.
  const double da_star = st.compressive_Pa * sbar * p.h / p.kn();
  const PairId pr{0, 1};
  const model::FailureEvent* ev = event_of(rec.events, pr);
  checks.push_back(within(
      "failed in compression and became a collision contact",
      ev && ev->mode == contact::FailureMode::compression && ev->became_collision ? 0.0 : 1.0, 0.0,
      "abrupt compressive failure, matched transition (eq 32)"));
  if (!ev) return;
  const double t_fail = (std::floor(st.compressive_Pa * p.h / (p.kn() * v) / dt) + 1.0) * dt;
  checks.push_back(within("failure time − first step with k* δ/h > σ_c (s)", ev->t_s - t_fail,
                          0.5 * dt, "abrupt failure on the onset step"));
  const auto t = s.column("t_s");
  const auto state = s.column(col(pr, "state"));
  const auto d = s.column(col(pr, "D"));
  const auto ai = s.column(col(pr, "A_i_m2"));
  const auto ao = s.column(col(pr, "A_o_m2"));
  const auto sn = s.column(col(pr, "sigma_n_Pa"));
  const auto fn = s.column(col(pr, "normal_force_N"));
  const std::size_t k_fail = row_at(s, ev->t_s);
  double rate_err = 0.0, below = 0.0, early_resets = 0.0, residual_changes = 0.0;
  double t_residual = -1.0;
  std::vector<std::size_t> resets;
  for (std::size_t k = k_fail + 1; k < t.size(); ++k) {
    if (state[k] != 2.0 || state[k - 1] != 2.0) continue;
    below = std::max(below, wk.residual_threshold - d[k]);
    const bool over = ai[k] - ao[k - 1] > da_star;
    const bool reset = ao[k] != ao[k - 1];
    if (d[k - 1] > wk.residual_threshold) {
      early_resets += reset;
      if (over && d[k] > wk.residual_threshold) {
        rate_err = std::max(rate_err, std::abs((d[k] - d[k - 1]) / dt + rate) / rate);
      }
      if (d[k] <= wk.residual_threshold && t_residual < 0.0) t_residual = t[k];
    } else {
      residual_changes = std::max(residual_changes, std::abs(d[k] - d[k - 1]));
      if (reset) resets.push_back(k);
    }
  }
  checks.push_back(at_most("measured dD_c/dt / (−Γ f_r |σ_t|/σ_c) − 1, max while weakening",
                           rate_err, 1e-9,
                           "eq 36 while σ_n > σ_c D_c and D_c > D_t: one subtraction per step"));
  checks.push_back(at_most("D_t − smallest D_c", below, 0.0, "D_c stops at D_t (Sect. 3.4)"));
  checks.push_back(at_most("A_o resets before D_c reached D_t", early_resets, 0.0,
                           "resets belong to the residual regime only"));
  checks.push_back(at_most("change of D_c after it reached D_t", residual_changes, 0.0,
                           "residual strength: no further reduction of the elastic properties"));
  // Time to reach D_t: D_c starts from the transition's value (α = β = 1 clamped: D_c0 =
  // α F⊥_b s̄/(k* b_w A_i)) and falls by Γ f_r |σ_t|/σ_c dt per step from the step after failure.
  const double delta_f = v * ev->t_s;
  const double dc0_solved = c.params.bond.transition.alpha * p.kn() * p.w() * delta_f * sbar /
                            (p.kn() * p.chord_m(delta_f) * p.overlap_m2(delta_f));
  const double dc0 = c.params.bond.transition.durability == contact::TransitionDurability::capped
                         ? std::min(dc0_solved, 1.0)  // D_c ≤ 1 (contact/transition.hpp)
                         : dc0_solved;
  const double t_res_ref =
      ev->t_s + std::ceil((std::min(dc0, d[k_fail]) - wk.residual_threshold) / (rate * dt)) * dt;
  checks.push_back(within("time D_c reached D_t − closed form (s)", t_residual - t_res_ref,
                          1.001 * dt,
                          "D_c0 from eq 35 (clamped), then Γ f_r |σ_t|/σ_c per second; one step "
                          "of rounding"));
  checks.push_back(above("A_o resets (must exceed the limit)", static_cast<double>(resets.size()),
                         2.0, "a sawtooth: the strength is exceeded again and again"));
  double after_reset = 0.0;
  for (std::size_t k : resets) after_reset = std::max(after_reset, fn[k]);
  checks.push_back(at_most("force right after a reset / largest force", after_reset / max_abs(fn),
                           1e-12, "A_o = A_i: the elastic force is exactly zero"));
  // Each reset comes on the first step at which A_i − A_o exceeds ΔA (closed-form A_i(v t)), and
  // each tooth peaks within one step's increment below σ_c D_t.
  double misplaced = 0.0, peak_off = 0.0;
  for (std::size_t r = 1; r < resets.size(); ++r) {
    const std::size_t a = resets[r - 1], b = resets[r];
    const double base = p.overlap_m2(v * t[a]);
    const bool ok =
        p.overlap_m2(v * t[b]) - base > da_star && p.overlap_m2(v * t[b - 1]) - base <= da_star;
    misplaced += !ok;
    const double peak = sn[b - 1];
    const double step =
        wk.residual_threshold * p.kn() * p.chord_m(v * t[b]) * v * dt / (sbar * p.h);
    const double x = (st.compressive_Pa * wk.residual_threshold - peak) / step;
    peak_off = std::max({peak_off, -x, x - 1.0});
  }
  checks.push_back(at_most("resets not on the first step past A_i − A_o = σ_c s̄ h/k*", misplaced,
                           0.0, "Sect. 3.4: reset each time the strength σ_c D_t is exceeded"));
  checks.push_back(at_most("tooth peak: (σ_c D_t − σ_n)/(one step's increment) outside [0, 1]",
                           peak_off, 1e-6,
                           "the peak is the last step below the strength; " + kSphere));
  double period = 0.0, period_ref = 0.0;
  if (resets.size() >= 2) {
    period = (t[resets.back()] - t[resets.front()]) / static_cast<double>(resets.size() - 1);
    const double mid = 0.5 * v * (t[resets.back()] + t[resets.front()]);
    period_ref = da_star / (p.chord_m(mid) * v);
  }
  checks.push_back(within("mean sawtooth period − σ_c s̄ h/(k* b_w v) (s)", period - period_ref, dt,
                          "each tooth is quantised to whole steps"));
  checks.push_back(budget_check(s, 1e-7,
                                "prescribed work = W + damage loss (weakening and resets release "
                                "energy at fixed geometry); " +
                                    kBudgetSphere));
  add_metric(metrics, c, "resets", static_cast<double>(resets.size()), 0.5,
             "an integer: any change is a change of the weakening law or its parameters");
  add_metric(metrics, c, "residual_time_s", t_residual, 1.001 * dt,
             "quantised to steps; Γ, f_r, σ_t/σ_c or D_t changed by 1 % move it by a step or more");
  add_metric(metrics, c, "damage_loss_J", s.column("damage_loss_J").back(),
             1e-6 * s.column("damage_loss_J").back(), kKinematic);
}

// ---- Sect. 3.3 / issue 10: tensile failure with a gap, then a collision of the same pair -------

void evaluate_tension_then_collision(const IdealisedRecord& rec, std::vector<Check>& checks,
                                     std::vector<Metric>& metrics) {
  const cases::CaseConfig& c = rec.config;
  const Series& s = rec.series;
  const HexPair p = hex_pair(c);
  const contact::Strength& st = c.params.bond.strength;
  const double dt = c.time.dt_s;
  const double v0 = rates(c, 1).velocity_en.x();
  // eq 5 on the equator: a uniform eastward slope decelerates element 1 by a = g ∂H/∂x.
  const double a = c.params.planet.gravity_m_s2 * c.slope.uniform.east;
  const double omega = std::sqrt(p.kn() * p.w() / p.mass_kg());
  // Bonded phase, m δ'' = −k* w δ − m a from δ = 0, δ' = v0 (eq 9, 15 for a pure opening).
  const auto delta = [&](double t) {
    return v0 / omega * std::sin(omega * t) - a / (omega * omega) * (1.0 - std::cos(omega * t));
  };
  const auto rate = [&](double t) {
    return v0 * std::cos(omega * t) - a / omega * std::sin(omega * t);
  };
  // Abrupt tensile failure on the first step with k* δ/h > |σ_t| (eq 15, 17).
  const double delta_t = std::abs(st.tensile_Pa) * p.h / p.kn();
  int k_fail_ref = 1;
  while (delta(k_fail_ref * dt) <= delta_t && k_fail_ref * dt < c.time.t_end_s) ++k_fail_ref;
  const double t_fail_ref = k_fail_ref * dt;
  const double delta_f = delta(t_fail_ref), v_f = rate(t_fail_ref);
  // Free phase: δ = δ_f + v_f τ − a τ²/2 closes at τ*; the outlines overlap from the first step
  // after it.
  const double t_close = t_fail_ref + (v_f + std::sqrt(v_f * v_f + 2.0 * a * delta_f)) / a;
  const double t_on_ref = (std::floor(t_close / dt) + 1.0) * dt;

  const PairId pr{0, 1};
  const model::FailureEvent* ev = event_of(rec.events, pr);
  checks.push_back(
      within("failed in tension with nothing to transition",
             ev && ev->mode == contact::FailureMode::tension && !ev->became_collision ? 0.0 : 1.0,
             0.0, "k* δ/h passes |σ_t| while the two are apart (eq 17; DESIGN.md item 4)"));
  checks.push_back(within("failure time − first step with k* δ/h > |σ_t| (s)",
                          ev ? ev->t_s - t_fail_ref : std::numeric_limits<double>::infinity(),
                          0.5 * dt,
                          "abrupt failure on the step past δ_t of the closed-form bonded "
                          "motion; that step passes δ_t by 4e-4 δ_t, far beyond RK4's error "
                          "(ω dt)⁵ ~ 1e-8"));
  const auto t = s.column("t_s");
  const auto dn = s.column(col(pr, "delta_n_m"));
  const auto ds = s.column(col(pr, "delta_s_m"));
  const auto rot = s.column(col(pr, "rotation_rad"));
  const auto state = s.column(col(pr, "state"));
  const auto fn = s.column(col(pr, "normal_force_N"));
  const auto ai = s.column(col(pr, "A_i_m2"));
  const std::size_t k_fail = ev ? row_at(s, ev->t_s) : t.size() - 1;
  checks.push_back(above("opening at failure (m, must exceed the limit)", dn[k_fail], 0.0,
                         "a gap: the outlines do not overlap when the bond fails"));
  // The geometry alone: two aligned hexagons that shared a side overlap exactly when the
  // centroid gap has closed (δ_n < 0), as long as they neither shear nor turn.
  checks.push_back(at_most("largest |δ_s| / s + |rotation|", max_abs(ds) / p.s + max_abs(rot), 1e-9,
                           "symmetric loading along the centre line: no shear, no torque, "
                           "rounding of 1e-9 m positions on a 6.4e6 m sphere"));
  std::size_t k_geo = t.size(), k_force = t.size();
  for (std::size_t k = k_fail + 1; k < t.size(); ++k) {
    if (k_geo == t.size() && dn[k] < 0.0) k_geo = k;
    if (k_force == t.size() && state[k] == 2.0 && fn[k] > 0.0) k_force = k;
  }
  const double never = std::numeric_limits<double>::infinity();
  checks.push_back(within("first step with a collision force − first step the outlines overlap",
                          k_geo < t.size() && k_force < t.size()
                              ? static_cast<double>(k_force) - static_cast<double>(k_geo)
                              : never,
                          0.0,
                          "the pair has been a candidate since its bond failed, so the force "
                          "starts with the overlap, not at a later candidate refresh (issue 10)"));
  checks.push_back(within("first overlapping step − closed-form onset (s)",
                          k_geo < t.size() ? t[k_geo] - t_on_ref : never, 0.5 * dt,
                          "δ_f + v_f τ − a τ²/2 = 0 from the closed-form failure state; the "
                          "crossing lies 0.96 of a step past a step boundary, and the sphere "
                          "(O((L/R)²) ≈ 7e-8) and RK4 move it by < 1e-4 s"));
  if (k_geo < t.size()) {
    const double d = -dn[k_geo];
    checks.push_back(
        within("overlap area at onset / closed form − 1", ai[k_geo] / p.overlap_m2(d) - 1.0, 1e-4,
               "A_i = s δ + δ²/(2√3) (aligned hexagons) with δ ≈ 1.7e-4 m at onset from the "
               "centroids, whose rounding (1e-9 m) is 6e-6 of it (measured 5e-8, the "
               "gnomonic O((L/R)²)); a wrong projection or clip is off by far more"));
  }
  // Elastic, frictionless and undamped from the failure on: the bond's energy at failure is the
  // damage loss and the slope's work an input, so the budget closes to the integrator's error.
  // RK4 is fourth order in the smooth phases (measured 3e-9 of the energy before the contact),
  // but the contact force's slope jumps within the step of onset and of release: each such
  // step costs up to k* s (v dt)² ω dt (third order), here 290 J = 2.5e-5 of the kinetic energy.
  const double v_on = std::sqrt(v_f * v_f + 2.0 * a * delta_f);
  const double kink = p.kn() * p.s * std::pow(v_on * dt, 2) * omega * dt;
  const double e0 = 0.5 * p.mass_kg() * v0 * v0;
  checks.push_back(budget_check(s, 2.0 * kink / e0,
                                "slope work = kinetic + W_b + W_c + damage loss; two contact "
                                "kinks of k* s (v dt)² ω dt each (RK4 is third order across a "
                                "jump of the force's slope), measured 8.4e-6"));
  add_metric(metrics, c, "failure_time_s", ev ? ev->t_s : 0.0, 0.5 * dt,
             "quantised to steps; the closed form fixes the step");
  add_metric(metrics, c, "collision_onset_s", k_force < t.size() ? t[k_force] : 0.0, 0.5 * dt,
             "quantised to steps; a 1e-5 change of a or v0 moves the onset by ~0.002 s");
  add_metric(metrics, c, "peak_collision_force_N", max_of(fn), 1e-6 * max_of(fn),
             "elastic bounce at 0.09 m/s: RK4 error ~1e-8 of the peak");
}

// ---- the table ---------------------------------------------------------------------------------

constexpr PairId kPair01[] = {{0, 1}};
constexpr PairId kRow3[] = {{0, 1}, {1, 2}};
constexpr PairId kThree[] = {{0, 1}, {1, 2}, {0, 2}};
constexpr PairId kTwoPairs[] = {{0, 1}, {2, 3}};
// Perturbed 3 x 4 lattice: a bond along the loading in the middle row and an inclined one.
constexpr PairId kLattice[] = {{5, 6}, {1, 5}};

constexpr std::array kCases = {
    IdealisedCase{"ii-2.1.1-bond-normal-joint", "II-2.1.1", "bond opened along its normal", kPair01,
                  nullptr, "", &evaluate_single_bond},
    IdealisedCase{"ii-2.1.1-bond-normal-element", "II-2.1.1",
                  "bond opened along its normal, element-centric", kPair01, nullptr, "",
                  &evaluate_single_bond},
    IdealisedCase{"ii-2.1.1-bond-shear-joint", "II-2.1.1", "bond sheared along its side", kPair01,
                  nullptr, "", &evaluate_single_bond},
    IdealisedCase{"ii-2.1.1-bond-shear-element", "II-2.1.1",
                  "bond sheared along its side, element-centric", kPair01, nullptr, "",
                  &evaluate_single_bond},
    IdealisedCase{"ii-2.1.1-bond-rotation-joint", "II-2.1.1",
                  "one element turned about its centroid", kPair01, nullptr, "",
                  &evaluate_single_bond},
    IdealisedCase{"ii-2.1.1-bond-rotation-element", "II-2.1.1",
                  "one element turned about its centroid, element-centric", kPair01, nullptr, "",
                  &evaluate_single_bond},
    IdealisedCase{"ii-2.1.2-collisions-elastic", "II-2.1.2", "elastic oblique collisions of three",
                  kThree, nullptr, "", &evaluate_collisions},
    IdealisedCase{"ii-2.1.2-collisions-friction", "II-2.1.2",
                  "frictional oblique collisions of three", kThree, nullptr, "",
                  &evaluate_collisions},
    IdealisedCase{"ii-2.1.3-bond-vs-collision", "II-2.1.3",
                  "bonded vs unbonded pair under the same compression", kTwoPairs, nullptr, "",
                  &evaluate_bond_vs_collision},
    IdealisedCase{"ii-2.2.1-tension-abrupt", "II-2.2.1", "three in tension, abrupt failure", kRow3,
                  nullptr, "", &evaluate_tension},
    IdealisedCase{"ii-2.2.1-tension-fr1", "II-2.2.1", "three in tension, f_r = 1/s", kRow3, nullptr,
                  "", &evaluate_tension},
    IdealisedCase{"ii-2.2.1-tension-fr0.1", "II-2.2.1", "three in tension, f_r = 0.1/s", kRow3,
                  nullptr, "", &evaluate_tension},
    IdealisedCase{"ii-2.2.1-tension-dc0.5", "II-2.2.1", "three in tension, f_r = 0.1/s, D_c° = 0.5",
                  kRow3, nullptr, "", &evaluate_tension},
    IdealisedCase{"ii-2.2.2-aligned-row", "II-2.2.2", "element- vs joint-centric, aligned row",
                  kRow3, &joint_centric_twin, "joint-centric", &evaluate_orientation_aligned},
    IdealisedCase{"ii-2.2.2-perturbed-row", "II-2.2.2",
                  "element- vs joint-centric, perturbed row (same loading)", kRow3,
                  &joint_centric_twin, "joint-centric", &evaluate_orientation_perturbed},
    IdealisedCase{"ii-2.2.2-perturbed-lattice", "II-2.2.2",
                  "element- vs joint-centric, perturbed lattice", kLattice, &joint_centric_twin,
                  "joint-centric", &evaluate_orientation_perturbed},
    IdealisedCase{"ii-2.2.3-compression-a1-b1", "II-2.2.3", "three in compression, α = β = 1",
                  kRow3, nullptr, "", &evaluate_compression},
    IdealisedCase{"ii-2.2.3-compression-a1-b0.5", "II-2.2.3",
                  "three in compression, α = 1, β = 0.5", kRow3, nullptr, "",
                  &evaluate_compression},
    IdealisedCase{"ii-2.2.3-compression-a0.5-b0.5", "II-2.2.3", "three in compression, α = β = 0.5",
                  kRow3, nullptr, "", &evaluate_compression},
    IdealisedCase{"ii-2.2.3-compression-eq34", "II-2.2.3", "three in compression, eq 34 as printed",
                  kRow3, nullptr, "", &evaluate_compression},
    IdealisedCase{"ii-2.2.3-compression-gradual", "II-2.2.3",
                  "three in compression, gradual failure to D_c° = 0.5", kRow3, nullptr, "",
                  &evaluate_compression},
    IdealisedCase{"sect3.4-post-failure-weakening", "3.4",
                  "post-failure weakening to D_t, then A_o resets", kPair01, nullptr, "",
                  &evaluate_post_failure},
    IdealisedCase{"sect3.3-tension-then-collision", "3.3",
                  "bond broken in tension with a gap, then the same pair collides", kPair01,
                  nullptr, "", &evaluate_tension_then_collision},
};

class HookObserver final : public integrators::StepObserver {
 public:
  HookObserver(model::WorldDynamics& dyn, const StepHook& hook) : dyn_(dyn), hook_(hook) {}
  bool on_step(std::int64_t, double t, const Vector& y, const model::StepReport&) override {
    hook_(dyn_, t, y);
    return true;
  }

 private:
  model::WorldDynamics& dyn_;
  const StepHook& hook_;
};

}  // namespace

std::size_t Series::index(std::string_view name) const {
  for (std::size_t k = 0; k < columns.size(); ++k) {
    if (columns[k] == name) return k;
  }
  throw std::out_of_range("series has no column '" + std::string(name) + "'");
}

std::vector<double> Series::column(std::string_view name) const {
  const std::size_t k = index(name);
  std::vector<double> out;
  out.reserve(rows.size());
  for (const auto& r : rows) out.push_back(r[k]);
  return out;
}

std::span<const IdealisedCase> idealised_cases() noexcept {
  return kCases;
}

const IdealisedCase* find_idealised_case(std::string_view name) noexcept {
  for (const IdealisedCase& c : kCases) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

cases::CaseConfig idealised_config(const IdealisedCase& c) {
  std::optional<cases::CaseConfig> config = cases::find_case(c.name);
  if (!config) throw InputError("idealised case '" + std::string(c.name) + "' has no case file");
  return *config;
}

void run_without_output(const cases::CaseConfig& config, const StepHook& hook) {
  World world(cases::make_world_spec(config));
  const double w2 = world.max_stiffness_rate2();
  if (w2 > 0.0 && config.time.dt_s * std::sqrt(w2) > 1.0 && !config.time.force_dt) {
    std::ostringstream msg;
    msg << config.name << ": time.dt_s = " << config.time.dt_s
        << " s exceeds the stiffness limit 1/omega_max = " << 1.0 / std::sqrt(w2) << " s";
    throw InputError(msg.str());
  }
  model::WorldDynamics dyn(world);
  const auto stepper =
      integrators::make_stepper(config.time.integrator, config.time.integrator_options);
  Vector y = world.initial_state();
  hook(dyn, 0.0, y);
  HookObserver obs(dyn, hook);
  integrators::integrate(*stepper, dyn, y, 0.0, config.time.t_end_s, config.time.dt_s, &obs);
}

bool IdealisedRun::checks_pass() const {
  if (failed || checks.empty()) return false;
  return std::all_of(checks.begin(), checks.end(), [](const Check& c) { return c.pass; });
}

IdealisedRun run_idealised(const IdealisedCase& c, const CaseRunner& runner) {
  IdealisedRun run;
  run.case_name = c.name;
  const auto wall0 = std::chrono::steady_clock::now();
  try {
    run.record.config = idealised_config(c);
    Recorder rec(c.pairs, run.record.series, run.record.events);
    runner(run.record.config,
           [&rec](model::WorldDynamics& d, double t, const Vector& y) { rec.record(d, t, y); });
    if (c.twin) {
      Recorder twin(c.pairs, run.record.twin_series, run.record.twin_events);
      run_without_output(
          c.twin(run.record.config),
          [&twin](model::WorldDynamics& d, double t, const Vector& y) { twin.record(d, t, y); });
    }
    run.steps = static_cast<std::int64_t>(run.record.series.rows.size()) - 1;
    c.evaluate(run.record, run.checks, run.metrics);
    // Every case: the brute-force contact check (issue 10) found no overlapping pair without a
    // bond or a candidate at any step.
    double missed_steps = 0.0;
    for (double m : run.record.series.column("missed_contacts")) missed_steps += m > 0.0;
    run.checks.push_back(at_most("steps with an overlapping pair that has no contact", missed_steps,
                                 0.0,
                                 "every overlap needs a bond or a collision candidate, or it "
                                 "interpenetrates with no force (core/model/contact_check.hpp)"));
  } catch (const RunFault& e) {
    run.failed = true;
    run.failure = std::string("run stopped: ") + e.what();
  } catch (const InputError& e) {
    run.failed = true;
    run.failure = std::string("bad input: ") + e.what();
  } catch (const std::out_of_range& e) {
    run.failed = true;
    run.failure = std::string("evaluation: ") + e.what();
  }
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return run;
}

namespace {

const IdealisedRun* find_run(std::span<const IdealisedRun> runs, std::string_view name) {
  for (const IdealisedRun& r : runs) {
    if (r.case_name == name && !r.failed) return &r;
  }
  return nullptr;
}

double first_failure(const IdealisedRun& r) {
  return r.record.events.empty() ? std::numeric_limits<double>::infinity()
                                 : r.record.events.front().t_s;
}

}  // namespace

std::vector<Check> cross_case_checks(std::span<const IdealisedRun> runs) {
  std::vector<Check> out;
  // II-2.2.1: the weaker the weakening, the later the failure.
  const auto order = [&](std::string_view early, std::string_view late, std::string reason) {
    const IdealisedRun* a = find_run(runs, early);
    const IdealisedRun* b = find_run(runs, late);
    if (!a || !b) return;
    out.push_back(above("failure time " + std::string(late) + " − " + std::string(early) +
                            " (s, must exceed the limit)",
                        first_failure(*b) - first_failure(*a), 0.0, std::move(reason)));
  };
  order("ii-2.2.1-tension-abrupt", "ii-2.2.1-tension-fr1",
        "gradual weakening holds the bond (1 − D_c°)/f_r longer than abrupt failure");
  order("ii-2.2.1-tension-fr1", "ii-2.2.1-tension-fr0.1", "a slower failure rate fails later");
  order("ii-2.2.1-tension-dc0.5", "ii-2.2.1-tension-fr0.1",
        "a higher threshold D_c° fails earlier at the same rate");
  // II-2.1.1: the two orientations against each other.
  const auto energy_diff = [&](std::string_view jc, std::string_view ec) -> std::optional<double> {
    const IdealisedRun* a = find_run(runs, jc);
    const IdealisedRun* b = find_run(runs, ec);
    if (!a || !b) return std::nullopt;
    const auto wa = a->record.series.column("0-1.energy_J");
    const auto wb = b->record.series.column("0-1.energy_J");
    return max_abs_diff(wa, wb) / max_abs(wa);
  };
  for (const char* motion : {"normal", "rotation"}) {
    const std::string jc = std::string("ii-2.1.1-bond-") + motion + "-joint";
    const std::string ec = std::string("ii-2.1.1-bond-") + motion + "-element";
    if (auto d = energy_diff(jc, ec)) {
      out.push_back(at_most(std::string(motion) + ": |W_b element − joint-centric|, max / max", *d,
                            1e-12,
                            "the centroid line stays along the side normal: the two normals are "
                            "the same vector"));
    }
  }
  if (auto d = energy_diff("ii-2.1.1-bond-shear-joint", "ii-2.1.1-bond-shear-element")) {
    out.push_back(above("shear: |W_b element − joint-centric|, max / max (must exceed the limit)",
                        *d, 1e-4,
                        "the element-centric normal turns with the centroid line: a second-order "
                        "difference of (k_n/k_s − 1)(δ/ℓ)² ≈ 1.3e-3 at the end"));
  }
  return out;
}

}  // namespace qusi::verification
