#include "integrators/odeint_steppers.hpp"
#include "integrators/stability.hpp"

#include <boost/numeric/odeint.hpp>
#include <boost/numeric/odeint/external/eigen/eigen.hpp>
#include <charconv>
#include <cmath>
#include <utility>

#include "core/geom/quaternion.hpp"
#include "core/model/errors.hpp"

namespace qusi::integrators {

namespace odeint = boost::numeric::odeint;

namespace {

double option_number(const StepperOptions& o, std::string_view stepper, const std::string& key,
                     double fallback) {
  auto it = o.find(key);
  if (it == o.end()) return fallback;
  double v = 0.0;
  const auto* end = it->second.data() + it->second.size();
  const auto r = std::from_chars(it->second.data(), end, v);
  if (r.ec != std::errc() || r.ptr != end || !(v > 0.0) || !std::isfinite(v)) {
    throw InputError("integrator " + std::string(stepper) + ": option " + key + " = '" +
                     it->second + "' must be a finite number > 0");
  }
  return v;
}

void check_keys(const StepperOptions& o, std::string_view stepper,
                std::initializer_list<std::string_view> allowed) {
  for (const auto& [key, value] : o) {
    bool ok = false;
    for (auto a : allowed) ok = ok || key == a;
    if (!ok) {
      std::string list;
      for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      throw InputError("integrator " + std::string(stepper) + ": unknown option '" + key +
                       "' (allowed: " + (list.empty() ? "none" : list) + ")");
    }
  }
}

using Rk4 = odeint::runge_kutta4<Vector, double, Vector, double, odeint::vector_space_algebra>;
using Dopri5 =
    odeint::runge_kutta_dopri5<Vector, double, Vector, double, odeint::vector_space_algebra>;

class OdeintRk4 final : public Stepper {
 public:
  std::string_view name() const noexcept override { return "odeint-rk4"; }
  const StepperTraits& traits() const noexcept override {
    static const StepperTraits t{4, false, false, false, false};
    return t;
  }
  StepResult step(Dynamics& dynamics, Vector& y, double t, double dt) override {
    int evals = 0;
    auto sys = [&](const Vector& x, Vector& dxdt, double tt) {
      dynamics.rhs(tt, x, dxdt);
      ++evals;
    };
    stepper_.do_step(sys, y, t, dt);
    return {dt, evals};
  }

 private:
  Rk4 stepper_;
};

class OdeintDopri5 final : public Stepper {
 public:
  OdeintDopri5(double rtol, double atol)
      : controlled_(odeint::make_controlled(atol, rtol, Dopri5())) {}
  std::string_view name() const noexcept override { return "odeint-dopri5"; }
  const StepperTraits& traits() const noexcept override {
    static const StepperTraits t{5, false, true, false, false};
    return t;
  }
  StepResult step(Dynamics& dynamics, Vector& y, double t, double dt) override {
    int evals = 0;
    auto sys = [&](const Vector& x, Vector& dxdt, double tt) {
      dynamics.rhs(tt, x, dxdt);
      ++evals;
    };
    double h = proposal_ > 0.0 ? std::min(proposal_, dt) : dt;
    double tt = t;
    controlled_.reset();  // recompute the FSAL derivative at this (possibly projected) state
    // A rejected step shrinks h; odeint gives up only through its own max-step checks, so bound
    // the attempts to fail loudly instead of looping forever.
    constexpr int kMaxAttempts = 100;
    for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
      const double h_try = h;
      if (controlled_.try_step(sys, y, tt, h) == odeint::success) {
        proposal_ = h;  // odeint's proposal for the next step
        return {tt - t, evals};
      }
      if (!(h < h_try) || h < 1e-14 * std::max(1.0, std::abs(t))) break;
    }
    throw RunFault("odeint-dopri5: no acceptable step at t = " + std::to_string(t) +
                   " s (step size fell to " + std::to_string(h) + " s)");
  }
  std::vector<double> save_state() const override { return {proposal_}; }
  void restore_state(std::span<const double> s) override {
    if (s.size() > 1 || (s.size() == 1 && !(std::isfinite(s[0]) && s[0] >= 0.0))) {
      throw std::invalid_argument(std::string(name()) +
                                  ": restart state must be empty or one finite step size >= 0");
    }
    proposal_ = s.empty() ? 0.0 : s[0];
  }

 private:
  odeint::controlled_runge_kutta<Dopri5> controlled_;
  double proposal_ = 0.0;
};

class OdeintVelocityVerlet final : public Stepper {
 public:
  std::string_view name() const noexcept override { return "odeint-velocity-verlet"; }
  const StepperTraits& traits() const noexcept override {
    // Second order for position-dependent forces, first order in velocity-dependent ones.
    // Stable below ω dt = 2 on an elastic oscillation; it takes Coriolis at the old velocity,
    // growing like forward Euler on an inertial one.
    static const StepperTraits t{.order = 1,
                                 .symplectic = true,
                                 .conservative_order = 2,
                                 .inertial_energy_growth = &stability::forward_euler};
    return t;
  }
  StepResult step(Dynamics& dynamics, Vector& y, double t, double dt) override {
    const model::StateLayout l = dynamics.layout();
    const int n = l.bodies;
    const Eigen::Index ch0 = l.aux_offset(), nch = l.aux;
    int evals = 0;
    Vector power_first, power_last;
    // a(x, v): assemble y from (x, Ω = 2 x⁻¹ v), evaluate Ω̇, and map to ẍ.
    auto accel = [&](const Vector& x, const Vector& v, Vector& a, double tt) {
      work_ = y;
      for (int k = 0; k < n; ++k) {
        geom::Quat q, qd;
        q.coeffs() = x.segment<4>(4 * k);
        qd.coeffs() = v.segment<4>(4 * k);
        const geom::Quat w = q.inverse() * qd;
        work_.segment<4>(4 * k) = q.coeffs();
        work_.segment<3>(l.omega_offset() + 3 * k) = 2.0 * w.vec();
      }
      dynamics.rhs(tt, work_, f_, model::kAllGroups & ~model::kKinematics);
      ++evals;
      a.resize(4 * n);
      for (int k = 0; k < n; ++k) {
        geom::Quat q, qd;
        q.coeffs() = x.segment<4>(4 * k);
        qd.coeffs() = v.segment<4>(4 * k);
        const geom::Vec3 om = work_.segment<3>(l.omega_offset() + 3 * k);
        const geom::Vec3 om_dot = f_.segment<3>(l.omega_offset() + 3 * k);
        const geom::Quat p1 = qd * geom::Quat(0.0, om.x(), om.y(), om.z());
        const geom::Quat p2 = q * geom::Quat(0.0, om_dot.x(), om_dot.y(), om_dot.z());
        a.segment<4>(4 * k) = 0.5 * (p1.coeffs() + p2.coeffs());
      }
      (evals == 1 ? power_first : power_last) = f_.segment(ch0, nch);
    };
    Vector x = y.head(4 * n), v(4 * n), a_in, a_out, x_out, v_out;
    for (int k = 0; k < n; ++k) {
      geom::Quat q;
      q.coeffs() = x.segment<4>(4 * k);
      v.segment<4>(4 * k) = geom::attitude_rate(q, y.segment<3>(l.omega_offset() + 3 * k)).coeffs();
    }
    accel(x, v, a_in, t);
    x_out = x;
    v_out = v;
    a_out = a_in;
    stepper_.do_step(accel, x, v, a_in, x_out, v_out, a_out, t, dt);
    for (int k = 0; k < n; ++k) {
      geom::Quat q, qd;
      q.coeffs() = x_out.segment<4>(4 * k);
      qd.coeffs() = v_out.segment<4>(4 * k);
      y.segment<4>(4 * k) = q.coeffs();
      y.segment<3>(l.omega_offset() + 3 * k) = 2.0 * (q.inverse() * qd).vec();
    }
    y.segment(ch0, nch) += 0.5 * dt * (power_first + power_last);
    return {dt, evals};
  }

 private:
  odeint::velocity_verlet<Vector, Vector, double, Vector, double, double,
                          odeint::vector_space_algebra>
      stepper_;
  Vector work_, f_;
};

}  // namespace

std::unique_ptr<Stepper> make_odeint_rk4(const StepperOptions& options) {
  check_keys(options, "odeint-rk4", {});
  return std::make_unique<OdeintRk4>();
}

std::unique_ptr<Stepper> make_odeint_dopri5(const StepperOptions& options) {
  check_keys(options, "odeint-dopri5", {"rtol", "atol"});
  // Defaults: quaternion components are O(1), so rtol 1e-10 bounds the position error per step
  // to ~R·1e-10 ≈ 0.6 mm on Earth, the scale of bond displacements; atol covers Ω ~ 1e-8 rad/s.
  return std::make_unique<OdeintDopri5>(option_number(options, "odeint-dopri5", "rtol", 1e-10),
                                        option_number(options, "odeint-dopri5", "atol", 1e-16));
}

std::unique_ptr<Stepper> make_odeint_velocity_verlet(const StepperOptions& options) {
  check_keys(options, "odeint-velocity-verlet", {});
  return std::make_unique<OdeintVelocityVerlet>();
}

}  // namespace qusi::integrators
