#include "contact/collision.hpp"

#include <algorithm>
#include <cmath>

#include "contact/stiffness.hpp"

namespace qusi::contact {

CollisionSpec make_collision_spec(const CollisionSide& s1, const CollisionSide& s2) noexcept {
  CollisionSpec spec;
  spec.k_N_m2 = series_stiffness(s1.youngs_modulus_Pa, s1.thickness_m, s1.mean_apothem_m,
                                 s2.youngs_modulus_Pa, s2.thickness_m, s2.mean_apothem_m);
  spec.mean_side_m = 0.5 * (s1.mean_side_m + s2.mean_side_m);  // eq 26
  spec.thickness_m = std::min(s1.thickness_m, s2.thickness_m);
  return spec;
}

double collision_energy(const CollisionSpec& spec, const CollisionState& state,
                        double area_m2) noexcept {
  const double excess = area_m2 - state.overlap_offset_m2;
  if (excess <= 0.0) return 0.0;
  return state.durability * spec.k_N_m2 * excess * excess / (2.0 * spec.mean_side_m);  // eq 31
}

namespace {

// tanh(x), with the call skipped where its value is 1 in double precision: 1 − tanh(x) ≈ 2e^{−2x}
// is below half an ulp of 1 (2^−54) from x ≈ 19.1, and glibc's tanh itself returns 1 from
// x = 22 on, so the result is bitwise the same. A sliding contact (f_stop ≫ f_max, eq 21) is
// always there, and the call costs ~30 ns of a ~180 ns collision.
inline double saturating_tanh(double x) noexcept {
  return x >= 22.0 ? 1.0 : std::tanh(x);
}

// Force opposing a relative velocity component vc along unit u at point x, capped at f_max and at
// the force that would stop that component within one cap time (eq 21-23). Added to element 1
// (element 2 gets the opposite); returns the dissipated power.
[[gnu::always_inline]] inline double capped_resistance(const CollisionSpec& spec, const Body& b1,
                                                       const Body& b2, const Vec2& x, const Vec2& u,
                                                       double vc, double f_max,
                                                       PairWrench& out) noexcept {
  if (vc == 0.0 || f_max <= 0.0 || spec.cap_time_s <= 0.0) return 0.0;
  const double m = spec.cap == FrictionCap::effective_mass ? effective_mass_kg(b1, b2, x, u)
                                                           : std::min(spec.mass1_kg, spec.mass2_kg);
  const double f_stop = m * std::abs(vc) / spec.cap_time_s;
  const double f = spec.law == FrictionLaw::regularised ? f_max * saturating_tanh(f_stop / f_max)
                                                        : std::min(f_max, f_stop);
  // Element 2 moves at +vc relative to element 1 along u: element 2 is pushed back along −u,
  // element 1 dragged along +u.
  const Vec2 f1 = (vc > 0.0 ? f : -f) * u;
  out.add_pair(f1, x, x, b1, b2);
  return f * std::abs(vc);
}

}  // namespace

CollisionResult collision_force(const CollisionSpec& spec, const CollisionState& state,
                                const CollisionInput& in, geom::Intersection& x) noexcept {
  CollisionResult r;
  const Body& b1 = in.body1;
  const Body& b2 = in.body2;
  if (geom::separated(in.poly1, in.poly2)) {
    x.n = 0;
    return r;
  }
  geom::intersect_convex(in.poly1, in.poly2, x);
  if (!x.overlaps()) return r;
  r.overlap = true;
  r.area_m2 = x.area_m2;
  r.contained = x.contained();
  r.n_chords = x.n_chords;
  if (r.contained) return r;  // the caller reports it (DESIGN.md item 5)

  const Vec2 grad = geom::area_gradient_translation_q(x);
  r.area_gradient = grad;
  r.chord_length_m = grad.norm();
  if (r.chord_length_m > 0.0) r.normal = -grad / r.chord_length_m;
  r.energy_J = collision_energy(spec, state, x.area_m2);

  const double excess = x.area_m2 - state.overlap_offset_m2;
  const double c = excess > 0.0 ? state.durability * spec.k_N_m2 * excess / spec.mean_side_m : 0.0;

  // Elastic chords; also the contact point as the force-weighted mean of chord midpoints.
  Vec2 point = Vec2::Zero();
  double weight = 0.0;
  for (int k = 0; k < x.n_chords; ++k) {
    const geom::Chord& ch = x.chord[k];
    const Vec2 t = ch.exit - ch.entry;
    const Vec2 mid = 0.5 * (ch.entry + ch.exit);
    const Vec2 outward_q = ch.weight * Vec2(t.y(), -t.x());  // ∂A/∂x₂ contribution
    // Force on element 1 is +c ∂A/∂x₂ (away from element 2); element 2 gets −c ∂A/∂x₂.
    if (c > 0.0) r.elastic.add_pair(c * outward_q, mid, mid, b1, b2);
    // A single chord's |outward_q| is |∂A/∂x₂| (0 + v is v, up to the sign of a zero that the
    // norm squares away): no second square root.
    const double wk = x.n_chords == 1 ? r.chord_length_m : outward_q.norm();
    point += wk * mid;
    weight += wk;
  }
  r.contact_point_m = weight > 0.0 ? Vec2(point / weight) : Vec2(x.vertex[0]);
  r.normal_force_N = c * r.chord_length_m;
  if (r.chord_length_m > 0.0 && spec.thickness_m > 0.0) {
    r.sigma_n_Pa = r.normal_force_N / (r.chord_length_m * spec.thickness_m);
  }
  if (r.normal_force_N <= 0.0 || r.chord_length_m <= 0.0) return r;

  const Vec2 n = r.normal;
  const Vec2 tangent = perp(n);
  const Vec2 v_rel = b2.point_velocity(r.contact_point_m) - b1.point_velocity(r.contact_point_m);
  r.friction_power_W =
      capped_resistance(spec, b1, b2, r.contact_point_m, tangent, v_rel.dot(tangent),
                        spec.friction_coefficient * r.normal_force_N, r.friction);  // eq 20-22
  r.viscous_power_W = capped_resistance(spec, b1, b2, r.contact_point_m, n, v_rel.dot(n),
                                        spec.viscous_coefficient * r.normal_force_N,
                                        r.viscous);  // eq 23
  return r;
}

}  // namespace qusi::contact
