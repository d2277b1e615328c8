#include "integrators/drift.hpp"

#include "core/model/parallel.hpp"

namespace qusi::integrators {

std::string_view gyroscopic_step_name(GyroscopicStep g) noexcept {
  return g == GyroscopicStep::exact ? "exact" : "explicit";
}

int half_kick(Dynamics& dynamics, GyroscopicStep g, Vector& y, double t, double dt) {
  Vector f;
  return half_kick(dynamics, g, y, t, dt, f);
}

int half_kick(Dynamics& dynamics, GyroscopicStep g, Vector& y, double t, double dt, Vector& f) {
  const model::StateLayout l = dynamics.layout();
  dynamics.rhs(t, y, f, kick_groups(dynamics, g, model::kAllGroups & ~model::kKinematics));
  const int v0 = l.omega_offset();
  const int nv = l.size() - v0;
  y.segment(v0, nv) += 0.5 * dt * f.segment(v0, nv);
  return 1;
}

void drift(const Dynamics& dynamics, GyroscopicStep g, Vector& y, double dt,
           geom::Retraction retraction) {
  const model::StateLayout l = dynamics.layout();
  const bool exact = exact_drift(dynamics, g);
  // Each body drifts on its own: threads over chunks of bodies (core/model/parallel.hpp).
  model::for_each_chunk(
      static_cast<std::size_t>(l.bodies), [&](std::size_t, std::size_t begin, std::size_t end) {
        for (std::size_t kk = begin; kk < end; ++kk) {
          const int k = static_cast<int>(kk);
          geom::Quat q;
          q.coeffs() = y.segment<4>(l.q_offset() + 4 * k);
          const geom::Vec3 w = y.segment<3>(l.omega_offset() + 3 * k);
          if (exact) {
            const geom::RigidMotion m =
                geom::free_rigid_flow(q, w, dynamics.body_inertia(k), dynamics.body_axes(k), dt);
            y.segment<4>(l.q_offset() + 4 * k) = m.attitude.coeffs();
            y.segment<3>(l.omega_offset() + 3 * k) = m.omega_rad_s;
          } else {
            y.segment<4>(l.q_offset() + 4 * k) = geom::move_element(q, w, dt, retraction).coeffs();
          }
        }
      });
}

}  // namespace qusi::integrators
