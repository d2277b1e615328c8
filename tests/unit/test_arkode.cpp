// SUNDIALS ARKODE steppers (integrators/arkode.hpp): the table lists, observed against declared
// order for fixed-step ERK and ImEx, the adaptive mode against its tolerance and its step
// sequence on verification cases (starting step, capped and uncapped), ImEx stability for
// stiff damping where ERK blows up, the ImEx split, the error contract (exceptions, non-finite
// right-hand sides, bad options) and restart state.
//
// The test problem is independent of the model: two damped, torque-free axisymmetric tops,
//   J Ω' = −Ω × JΩ − λ J Ω,  q' = ½ q ∘ Ω,  J = diag(I1, I1, I3),
// with two energy channels, a0' = λ Ωᵀ J Ω (work removed by the damping, in kDrag) and
// a1' = cos(ν t) (a time-dependent "forcing" channel, in kSlope, so that t reaches the callback).
// Closed form: Ω_z = Ω_z0 e^{−λt}; with s(t) = (1 − e^{−λt})/λ and k0 = (I3 − I1)/I1 Ω_z0,
//   Ω(t) = e^{−λt} R_z(k0 s) Ω0,  q(t) = q0 ∘ exp(½ s (Ω0 + k0 e_z)) ∘ exp(−½ k0 s e_z),
//   a0(t) = KE0 (1 − e^{−2λt}),  a1(t) = sin(ν t)/ν.
// The gyroscopic term makes the problem nonlinear, so the tests see the full order conditions,
// not only those of linear problems. A finite-difference test checks the closed form itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cases/case_config.hpp"
#include "core/geom/types.hpp"
#include "core/model/dynamics.hpp"
#include "core/model/errors.hpp"
#include "core/model/world.hpp"
#include "core/model/world_dynamics.hpp"
#include "integrators/arkode.hpp"
#include "integrators/driver.hpp"
#include "integrators/registry.hpp"
#include "tests/support/errors.hpp"
#include "verification/analytic_cases.hpp"

namespace qusi::integrators {
namespace {

using geom::Quat;
using geom::Vec3;

struct TopsProblem {
  double I1 = 2.0;      ///< kg m², transverse moment of inertia
  double I3 = 3.0;      ///< kg m², axial moment of inertia
  double lambda = 0.3;  ///< 1/s, damping rate
  double nu = 1.3;      ///< rad/s, frequency of the forcing channel
  Vec3 omega0[2] = {Vec3(0.6, -0.4, 1.2), Vec3(-0.3, 0.5, 0.8)};  ///< rad/s
  Quat q0[2] = {Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, -1).normalized())),
                Quat(Eigen::AngleAxisd(-1.1, Vec3(0.3, -0.5, 0.8).normalized()))};
};

class RhsFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Tops final : public model::Dynamics {
 public:
  explicit Tops(TopsProblem p = {}) : p_(p) {}

  model::StateLayout layout() const override { return {2, 2}; }

  void rhs(double t, const Vector& y, Vector& dydt, std::uint32_t groups) override {
    ++calls;
    ++calls_by_groups[groups];
    if (throw_on_groups != 0 && (groups & throw_on_groups) != 0) {
      throw RhsFailure("test rhs failure at t = " + std::to_string(t));
    }
    const model::StateLayout l = layout();
    dydt.setZero(l.size());
    for (int k = 0; k < l.bodies; ++k) {
      Quat q;
      q.coeffs() = y.segment<4>(4 * k);
      const Vec3 w = y.segment<3>(l.omega_offset() + 3 * k);
      if (groups & model::kKinematics) {
        dydt.segment<4>(4 * k) = 0.5 * (q * Quat(0.0, w.x(), w.y(), w.z())).coeffs();
      }
      const Vec3 Jw(p_.I1 * w.x(), p_.I1 * w.y(), p_.I3 * w.z());
      Vec3 dw = Vec3::Zero();
      if (groups & model::kGyroscopic) {
        const Vec3 c = w.cross(Jw);
        dw -= Vec3(c.x() / p_.I1, c.y() / p_.I1, c.z() / p_.I3);
      }
      if (groups & model::kDrag) {
        dw -= p_.lambda * w + coulomb_rad_s2 * w.cwiseSign();
        dydt[l.aux_offset()] += p_.lambda * w.dot(Jw);
      }
      dydt.segment<3>(l.omega_offset() + 3 * k) = dw;
    }
    if (groups & model::kSlope) dydt[l.aux_offset() + 1] = std::cos(p_.nu * t);
    if (nan_rhs) dydt[l.omega_offset()] = std::numeric_limits<double>::quiet_NaN();
  }

  model::StepReport after_step(double, Vector& y, double, bool normalise) override {
    ++after_steps;
    if (normalise) {
      for (int k = 0; k < 2; ++k) y.segment<4>(4 * k).normalize();
    }
    return {};
  }

  std::optional<std::string> state_fault(const Vector& y) const override {
    if (!y.allFinite()) return "non-finite state";
    return std::nullopt;
  }

  // The tops are free rigid bodies with J = diag(I1, I1, I3): kGyroscopic is −Ω × JΩ.
  bool gyroscopic() const override { return true; }
  Eigen::Matrix3d body_inertia(int) const override {
    return Vec3(p_.I1, p_.I1, p_.I3).asDiagonal();
  }

  int calls = 0;
  int after_steps = 0;
  std::map<std::uint32_t, int> calls_by_groups;
  std::uint32_t throw_on_groups = 0;
  bool nan_rhs = false;
  double coulomb_rad_s2 = 0.0;  ///< a discontinuous (sign) damping that Newton cannot solve

 private:
  TopsProblem p_;
};

Vector exact(const TopsProblem& p, double t) {
  const double s = p.lambda > 0.0 ? -std::expm1(-p.lambda * t) / p.lambda : t;
  const double decay = std::exp(-p.lambda * t);
  Vector y(16);
  double ke0 = 0.0;
  for (int k = 0; k < 2; ++k) {
    const Vec3& w0 = p.omega0[k];
    const double k0 = (p.I3 - p.I1) / p.I1 * w0.z();
    const double phi = k0 * s;
    const Vec3 w = decay * (Eigen::AngleAxisd(phi, Vec3::UnitZ()) * w0);
    const Vec3 axis = s * (w0 + k0 * Vec3::UnitZ());
    const Quat q = p.q0[k] * Quat(Eigen::AngleAxisd(axis.norm(), axis.normalized())) *
                   Quat(Eigen::AngleAxisd(-phi, Vec3::UnitZ()));
    y.segment<4>(4 * k) = q.coeffs();
    y.segment<3>(8 + 3 * k) = w;
    ke0 += 0.5 * (p.I1 * (w0.x() * w0.x() + w0.y() * w0.y()) + p.I3 * w0.z() * w0.z());
  }
  y[14] = -std::expm1(-2.0 * p.lambda * t) * ke0;
  y[15] = std::sin(p.nu * t) / p.nu;
  return y;
}

double max_error(const Vector& y, const Vector& ref) {
  return (y - ref).cwiseAbs().maxCoeff();
}

// n fixed steps from the exact initial state to T; the error at T.
double fixed_step_error(Stepper& stepper, const TopsProblem& p, double T, int n) {
  Tops dyn(p);
  Vector y = exact(p, 0.0);
  const double dt = T / n;
  for (int i = 0; i < n; ++i) stepper.step(dyn, y, i * dt, dt);
  return max_error(y, exact(p, T));
}

struct OrderResult {
  double e[3];
  double p_coarse, p_fine;
};

OrderResult observed_order(const std::string& name, const StepperOptions& options,
                           const TopsProblem& p, double T, int n) {
  OrderResult r{};
  for (int i = 0; i < 3; ++i) {
    auto s = make_stepper(name, options);
    r.e[i] = fixed_step_error(*s, p, T, n << i);
  }
  r.p_coarse = std::log2(r.e[0] / r.e[1]);
  r.p_fine = std::log2(r.e[1] / r.e[2]);
  return r;
}

std::string describe(const OrderResult& r) {
  std::ostringstream s;
  s.precision(3);
  s << "errors " << r.e[0] << ", " << r.e[1] << ", " << r.e[2] << "; observed orders " << r.p_coarse
    << ", " << r.p_fine;
  return s.str();
}

std::string number(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

using qusi::testing::input_error_of;

// ---- the reference itself --------------------------------------------------------------------

TEST(ArkodeTestProblem, ClosedFormSolvesTheOde) {
  TopsProblem p;
  Tops dyn(p);
  for (double t : {0.0, 0.4, 1.7}) {
    const double h = 1e-5;
    const Vector fd = (exact(p, t + h) - exact(p, t - h)) / (2.0 * h);
    Vector f;
    dyn.rhs(t, exact(p, t), f, model::kAllGroups);
    // Central differences of a solution with derivatives O(1): truncation ~h² = 1e-10,
    // rounding ~1e-16/h = 1e-11; 1e-8 leaves margin and still fails for any wrong sign or factor.
    EXPECT_LT(max_error(fd, f), 1e-8) << "t = " << t;
  }
}

// ---- tables ----------------------------------------------------------------------------------

// ARKODE's names end in _S_P_Q (stages, embedding order, order) or _S_Q without an embedding.
// Parsing them checks the ID -> name rows against the tables actually loaded.
TEST(ArkodeTables, ErkListMatchesNamesAndLoads) {
  const auto& tables = arkode_erk_tables();
  ASSERT_FALSE(tables.empty());
  std::set<std::string> names;
  for (const ErkTableInfo& t : tables) {
    SCOPED_TRACE(t.name);
    EXPECT_TRUE(names.insert(t.name).second) << "duplicate name";
    EXPECT_EQ(t.name.rfind("ARKODE_", 0), 0u);
    std::vector<int> digits;
    std::size_t end = t.name.size();
    while (true) {
      const std::size_t us = t.name.rfind('_', end - 1);
      const std::string part = t.name.substr(us + 1, end - us - 1);
      if (part.empty() || part.find_first_not_of("0123456789") != std::string::npos) break;
      digits.insert(digits.begin(), std::stoi(part));
      end = us;
    }
    ASSERT_TRUE(digits.size() == 2 || digits.size() == 3);
    EXPECT_EQ(t.stages, digits.front());
    EXPECT_EQ(t.order, digits.back());
    EXPECT_EQ(t.embedding_order, digits.size() == 3 ? digits[1] : 0);
    EXPECT_GE(t.order, 1);
    EXPECT_GE(t.stages, t.order);  // an explicit s-stage method has order at most s

    auto s = make_stepper("arkode-erk", {{"table", t.name}});
    EXPECT_EQ(s->traits().order, t.order);
    Tops dyn;
    Vector y = exact(TopsProblem{}, 0.0);
    const StepResult r = s->step(dyn, y, 0.0, 0.01);
    EXPECT_EQ(r.dt_taken_s, 0.01);
    // One step of any order >= 1 from an O(1) state: error O(dt²) = 1e-4 at most.
    EXPECT_LT(max_error(y, exact(TopsProblem{}, 0.01)), 1e-4);
  }
  for (const char* required :
       {"ARKODE_HEUN_EULER_2_1_2", "ARKODE_BOGACKI_SHAMPINE_4_2_3", "ARKODE_ZONNEVELD_5_3_4",
        "ARKODE_DORMAND_PRINCE_7_4_5", "ARKODE_VERNER_8_5_6", "ARKODE_KNOTH_WOLKE_3_3"}) {
    EXPECT_TRUE(names.count(required)) << required;
  }
}

TEST(ArkodeTables, ImexPairsLoad) {
  const auto& pairs = arkode_imex_tables();
  ASSERT_FALSE(pairs.empty());
  bool has_default = false;
  for (const ImexTableInfo& t : pairs) {
    SCOPED_TRACE(t.name);
    has_default |= t.name == kArkodeImexDefaultTable;
    EXPECT_NE(t.explicit_table.find(t.name + "_ERK_"), std::string::npos);
    EXPECT_NE(t.implicit_table.find(t.name + "_DIRK_"), std::string::npos);
    EXPECT_GE(t.order, 2);
    auto s = make_stepper("arkode-imex", {{"table", t.name}});
    EXPECT_EQ(s->traits().order, t.order);
  }
  EXPECT_TRUE(has_default);
}

TEST(ArkodeSteppers, RegisteredWithTraits) {
  const auto names = stepper_names();
  for (const char* n : {"arkode-erk", "arkode-erk-adaptive", "arkode-imex"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
    auto s = make_stepper(n);
    EXPECT_EQ(s->name(), n);
    EXPECT_FALSE(s->traits().keeps_unit_quaternion);
    EXPECT_FALSE(s->traits().multistep);
    EXPECT_FALSE(s->traits().symplectic);
    EXPECT_EQ(s->traits().adaptive, std::string(n) == "arkode-erk-adaptive");
  }
  // Defaults: ZONNEVELD (classical RK4 weights), Dormand-Prince 5(4), ARK3(2)4L[2]SA.
  EXPECT_EQ(make_stepper("arkode-erk")->traits().order, 4);
  EXPECT_EQ(make_stepper("arkode-erk-adaptive")->traits().order, 5);
  EXPECT_EQ(make_stepper("arkode-imex")->traits().order, 3);
}

// The options in force, defaults filled in (what a run writes to /params and the convergence
// audit reads to scale atol_energy_J with rtol); fed back, they make the same stepper.
TEST(ArkodeSteppers, ReportTheOptionsInForce) {
  EXPECT_EQ(make_stepper("arkode-erk")->options(),
            (StepperOptions{{"table", "ARKODE_ZONNEVELD_5_3_4"}}));
  EXPECT_EQ(make_stepper("arkode-erk-adaptive")->options(),
            (StepperOptions{{"table", "ARKODE_DORMAND_PRINCE_7_4_5"},
                            {"rtol", "1e-08"},
                            {"atol", "1e-14"},
                            {"atol_energy_J", "1"}}));
  EXPECT_EQ(
      make_stepper("arkode-imex")->options(),
      (StepperOptions{
          {"table", "ARK324L2SA"}, {"rtol", "1e-10"}, {"atol", "1e-14"}, {"atol_energy_J", "1"}}));
  const StepperOptions given{{"table", "ARKODE_CASH_KARP_6_4_5"},
                             {"rtol", "3.0e-7"},
                             {"atol", "1e-13"},
                             {"atol_energy_J", "0.25"}};
  const StepperOptions in_force = make_stepper("arkode-erk-adaptive", given)->options();
  EXPECT_EQ(in_force.at("rtol"), "3e-07");  // shortest round trip: the same double
  EXPECT_EQ(in_force.at("atol_energy_J"), "0.25");
  EXPECT_EQ(make_stepper("arkode-erk-adaptive", in_force)->options(), in_force);
}

// ---- one step is one step of the table --------------------------------------------------------

TEST(ArkodeErk, OneHeunStepByHand) {
  TopsProblem p;
  Tops dyn(p);
  const Vector y0 = exact(p, 0.0);
  const double t = 0.3, dt = 0.05;
  Vector k1, k2;
  dyn.rhs(t, y0, k1, model::kAllGroups);
  dyn.rhs(t + dt, y0 + dt * k1, k2, model::kAllGroups);
  const Vector expected = y0 + 0.5 * dt * (k1 + k2);

  auto s = make_stepper("arkode-erk", {{"table", "ARKODE_HEUN_EULER_2_1_2"}});
  Vector y = y0;
  Tops counted(p);
  const StepResult r = s->step(counted, y, t, dt);
  EXPECT_EQ(r.dt_taken_s, dt);
  // The same arithmetic in a different order: a few ulps of O(1) values.
  EXPECT_LT(max_error(y, expected), 1e-15);
  // The reported count is the true count: the two stages, nothing else (dense output is off).
  EXPECT_EQ(r.rhs_evaluations, counted.calls);
  EXPECT_EQ(counted.calls, 2);
}

// ---- observed order -----------------------------------------------------------------------------

// Fixed-step ERK over 16, 32, 64 steps to T = 2 s (dt = 0.125 s .. 0.031 s against rotation
// rates of ~1.5 rad/s). The finest error stays above 1e-13, far from round-off (~1e-15).
// Tables of order 8 are left to the convergence audit: their errors span 2^16 over three
// resolutions, which this problem cannot fit between the asymptotic range and round-off.
TEST(ArkodeErk, ObservedOrderMatchesDeclared) {
  const TopsProblem p;
  const std::set<std::string> two_sided = {
      "ARKODE_HEUN_EULER_2_1_2", "ARKODE_BOGACKI_SHAMPINE_4_2_3", "ARKODE_ZONNEVELD_5_3_4",
      "ARKODE_CASH_KARP_6_4_5", "ARKODE_VERNER_8_5_6"};
  int checked = 0;
  for (const ErkTableInfo& t : arkode_erk_tables()) {
    if (t.order > 6) continue;
    SCOPED_TRACE(t.name);
    const OrderResult r = observed_order("arkode-erk", {{"table", t.name}}, p, 2.0, 16);
    // Every table: not below the declared order minus 0.2 (issue 5's pass criterion), on both
    // halvings. Dormand-Prince is still superconvergent here (5.6, 5.2), hence one-sided.
    EXPECT_GE(r.p_coarse, t.order - 0.2) << describe(r);
    EXPECT_GE(r.p_fine, t.order - 0.2) << describe(r);
    // Tables of orders 2 to 6: the declared order within 0.2 on both halvings.
    if (two_sided.count(t.name)) {
      EXPECT_NEAR(r.p_coarse, t.order, 0.2) << describe(r);
      EXPECT_NEAR(r.p_fine, t.order, 0.2) << describe(r);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 5);
}

TEST(ArkodeImex, ObservedOrderMatchesDeclared) {
  const TopsProblem p;
  for (const ImexTableInfo& t : arkode_imex_tables()) {
    SCOPED_TRACE(t.name);
    // 16, 32, 64 steps as for ERK; the Newton tolerance (rtol 1e-10) sits below every error.
    const OrderResult r = observed_order("arkode-imex", {{"table", t.name}}, p, 2.0, 16);
    EXPECT_NEAR(r.p_fine, t.order, 0.2) << describe(r);
    EXPECT_NEAR(r.p_coarse, t.order, 0.2) << describe(r);
  }
}

// ---- the ImEx split -------------------------------------------------------------------------

TEST(ArkodeImex, SplitIsDissipativeGroupsImplicit) {
  Tops dyn;
  Vector y = exact(TopsProblem{}, 0.0);
  make_stepper("arkode-imex")->step(dyn, y, 0.0, 0.1);
  const std::uint32_t implicit = model::kDrag | model::kContactDissipation | model::kControl;
  EXPECT_EQ(kArkodeImplicitGroups, implicit);
  const std::uint32_t explicit_groups = model::kAllGroups & ~implicit;
  ASSERT_EQ(dyn.calls_by_groups.size(), 2u);
  ASSERT_TRUE(dyn.calls_by_groups.count(implicit) && dyn.calls_by_groups.count(explicit_groups));
  // The explicit part is evaluated once per stage (4 for ARK324L2SA, at most one more); the
  // implicit part also inside Newton and GMRES, hence more often. This tells the two roles apart.
  EXPECT_LE(dyn.calls_by_groups[explicit_groups], 5);
  EXPECT_GT(dyn.calls_by_groups[implicit], dyn.calls_by_groups[explicit_groups]);
}

// λ dt = 100: far outside any explicit stability region, resolved by the L-stable implicit half.
TEST(ArkodeImex, StableForStiffDampingWhereErkBlowsUp) {
  TopsProblem p;
  p.lambda = 1000.0;
  const double T = 1.0, dt = 0.1;
  const int n = 10;
  const Vector ref = exact(p, T);
  const double omega0 = p.omega0[0].norm();
  for (const ImexTableInfo& t : arkode_imex_tables()) {
    SCOPED_TRACE(t.name);
    auto s = make_stepper("arkode-imex", {{"table", t.name}});
    Tops dyn(p);
    Vector y = exact(p, 0.0);
    for (int i = 0; i < n; ++i) s->step(dyn, y, i * dt, dt);
    ASSERT_TRUE(y.allFinite());
    // Exact Ω(T) is e^{-1000} Ω0 = 0. The implicit half damps the mode by a factor <= 0.15 per
    // step here (observed); 1e-6 |Ω0| after 10 steps allows up to 0.25 per step and still fails
    // for a method that merely stays bounded.
    EXPECT_LT(y.segment(8, 6).cwiseAbs().maxCoeff(), 1e-6 * omega0);
    // The transient (1 ms) turns each top by |Ω0|/λ = 1.4e-3 rad inside the first step, which
    // sees it only through its stage values: q may be off by up to that turn (observed 1e-5 to
    // 7e-4), not more, and must not drift once Ω has decayed.
    EXPECT_LT((y.head(8) - ref.head(8)).cwiseAbs().maxCoeff(), omega0 / p.lambda);
    // The smooth explicit forcing channel keeps its accuracy: third order at dt = 0.1 gives
    // ~4e-7 (observed, worst pair).
    EXPECT_NEAR(y[15], ref[15], 2e-6);
    // Not asserted: the damping work a0. Summed over stage values by the RK weights, it is far
    // from KE0 when λ dt >> 1 (the explicit first stage of the ESDIRK weights the initial power
    // by b1 dt); see docs/integrators.md.
  }
  // Explicit RK with the same dt, every table: the stability polynomial R of an s-stage ERK
  // method has degree s >= 2 here, so |R(−100)| is of order 100^s / s! >= 4900 per step and 10
  // steps grow the damping mode beyond 1e3 |Ω0| by many orders (or ARKODE fails on an
  // overflowing stage, which counts as blowing up too).
  for (const ErkTableInfo& t : arkode_erk_tables()) {
    SCOPED_TRACE(t.name);
    auto s = make_stepper("arkode-erk", {{"table", t.name}});
    Tops dyn(p);
    Vector y = exact(p, 0.0);
    bool blew_up = false;
    try {
      for (int i = 0; i < n; ++i) s->step(dyn, y, i * dt, dt);
      blew_up = !y.allFinite() || y.segment(8, 6).cwiseAbs().maxCoeff() > 1e3 * omega0;
    } catch (const RunFault&) {
      blew_up = true;
    }
    EXPECT_TRUE(blew_up) << "max |Ω| = " << y.segment(8, 6).cwiseAbs().maxCoeff();
  }
}

// ---- adaptive -----------------------------------------------------------------------------------

class StepRecorder final : public StepObserver {
 public:
  bool on_step(std::int64_t, double t, const Vector&, const model::StepReport&) override {
    times.push_back(t);
    return true;
  }
  std::vector<double> times;
};

TEST(ArkodeErkAdaptive, MeetsToleranceThroughTheDriver) {
  const TopsProblem p;
  const double T = 4.0, dt_max = 0.5;
  double previous_error = 1.0;
  std::size_t previous_steps = 0;
  for (double rtol : {1e-5, 1e-7, 1e-9}) {
    SCOPED_TRACE(rtol);
    auto s = make_stepper("arkode-erk-adaptive",
                          {{"rtol", number(rtol)}, {"atol", "1e-14"}, {"atol_energy_J", "1e-14"}});
    Tops dyn(p);
    Vector y = exact(p, 0.0);
    StepRecorder rec;
    const RunResult run = integrate(*s, dyn, y, 0.0, T, dt_max, &rec);
    EXPECT_DOUBLE_EQ(run.t_s, T);
    const double err = max_error(y, exact(p, T));
    // ARKODE's controller keeps the local error per step below rtol |y| + atol; over the few
    // tens of steps here the global error stays below rtol itself (observed 0.02-0.07 rtol).
    // An ignored or misrouted tolerance leaves the error orders of magnitude away from rtol.
    EXPECT_LT(err, rtol);
    EXPECT_LT(err, 0.1 * previous_error);  // 100x tighter rtol, at least 10x smaller error
    previous_error = err;
    // Steps never exceed the driver's dt, vary in length, and get more numerous as rtol drops.
    std::set<double> lengths;
    double t_prev = 0.0;
    for (double t : rec.times) {
      EXPECT_LE(t - t_prev, dt_max * (1.0 + 1e-12));
      lengths.insert(t - t_prev);
      t_prev = t;
    }
    EXPECT_GT(lengths.size(), 2u);
    EXPECT_GT(rec.times.size(), previous_steps);
    previous_steps = rec.times.size();
    EXPECT_EQ(dyn.after_steps, static_cast<int>(rec.times.size()));
  }
}

// Every adaptive stepper of the registry runs with no cap (dt = t_end, as the audits run them)
// or a cap that does not divide t_end, and ends on t_end with the solution there. (Where the
// driver's last time rounds is tested with a scripted stepper in test_driver.cpp.)
TEST(AdaptiveSteppers, RunUncappedOrCappedToTEnd) {
  const TopsProblem p;
  int adaptive = 0;
  for (const std::string& name : stepper_names()) {
    if (!make_stepper(name)->traits().adaptive) continue;
    ++adaptive;
    for (double T : {0.3, 4.1, 45.0}) {
      for (double dt : {T, T / 3.0}) {
        SCOPED_TRACE(name + ": t_end " + number(T) + " s, dt " + number(dt) + " s");
        auto s = make_stepper(name, {{"rtol", "1e-6"}});
        Tops dyn(p);
        Vector y = exact(p, 0.0);
        StepRecorder rec;
        const RunResult run = integrate(*s, dyn, y, 0.0, T, dt, &rec);
        ASSERT_FALSE(rec.times.empty());
        EXPECT_EQ(run.t_s, T);
        EXPECT_EQ(rec.times.back(), T);
        EXPECT_EQ(run.steps, static_cast<std::int64_t>(rec.times.size()));
        EXPECT_TRUE(std::is_sorted(rec.times.begin(), rec.times.end()));
        // The state is the solution at t_end: rtol 1e-6 per step over at most a few hundred
        // steps of an O(1) state (observed below 1e-5); a run that stopped short or stepped
        // past t_end is off by O(1).
        EXPECT_LT(max_error(y, exact(p, T)), 1e-4);
      }
    }
  }
  EXPECT_GE(adaptive, 2);  // arkode-erk-adaptive and odeint-dopri5
}

TEST(ArkodeErkAdaptive, RestartContinuesWithTheSavedStep) {
  const TopsProblem p;
  const StepperOptions opt{{"rtol", "1e-7"}};
  auto a = make_stepper("arkode-erk-adaptive", opt);
  Tops dyn(p);
  Vector y = exact(p, 0.0);
  double t = 0.0;
  for (int i = 0; i < 5; ++i) t += a->step(dyn, y, t, 1.0).dt_taken_s;
  const std::vector<double> saved = a->save_state();
  ASSERT_EQ(saved.size(), 1u);
  EXPECT_GT(saved[0], 0.0);

  auto b = make_stepper("arkode-erk-adaptive", opt);
  b->restore_state(saved);
  Vector ya = y, yb = y;
  const StepResult ra = a->step(dyn, ya, t, 1.0);
  const StepResult rb = b->step(dyn, yb, t, 1.0);
  // Both attempt the saved proposal first; it was accepted by the original, so the restarted
  // stepper takes the same step from the same state: bitwise the same result.
  // dt_taken is t_reached − t, which rounds the step at the scale of t's last bit.
  EXPECT_NEAR(ra.dt_taken_s, saved[0], 4.0 * std::numeric_limits<double>::epsilon() * (t + 1.0));
  EXPECT_EQ(rb.dt_taken_s, ra.dt_taken_s);
  EXPECT_EQ(ya, yb);

  EXPECT_THROW(b->restore_state(std::vector<double>{}), std::invalid_argument);
  EXPECT_THROW(b->restore_state(std::vector<double>{-1.0}), std::invalid_argument);
  auto fixed = make_stepper("arkode-erk");
  EXPECT_TRUE(fixed->save_state().empty());
  EXPECT_TRUE(make_stepper("arkode-imex")->save_state().empty());
  EXPECT_THROW(fixed->restore_state(std::vector<double>{0.1}), std::invalid_argument);
}

// ---- adaptive stepping on model cases
// ------------------------------------------------------------

// The accepted steps of one run of an analytic verification case (its world, its end time) with
// dt as the driver's maximum step (dt = t_end: no cap, the tolerance alone sets the step).
struct CaseSteps {
  std::vector<double> h;  ///< accepted step lengths (s), in order
  std::int64_t rhs_evaluations = 0;
  double t_end_s = 0.0;      ///< the case's end time
  double t_reached_s = 0.0;  ///< where the driver stopped
};

CaseSteps case_steps(std::string_view case_name, const std::string& integrator,
                     const StepperOptions& options, double dt_s) {
  const verification::AnalyticCase* c = verification::find_analytic_case(case_name);
  if (c == nullptr) throw std::invalid_argument("no analytic case " + std::string(case_name));
  const cases::CaseConfig config = verification::analytic_config(*c);
  model::World world(cases::make_world_spec(config));
  model::WorldDynamics dyn(world);
  auto stepper = make_stepper(integrator, options);
  Vector y = world.initial_state();
  StepRecorder rec;
  CaseSteps out;
  out.t_end_s = config.time.t_end_s;
  const RunResult run =
      integrate(*stepper, dyn, y, 0.0, out.t_end_s, dt_s > 0.0 ? dt_s : out.t_end_s, &rec);
  double t_prev = 0.0;
  for (double t : rec.times) {
    out.h.push_back(t - t_prev);
    t_prev = t;
  }
  out.rhs_evaluations = run.rhs_evaluations;
  out.t_reached_s = run.t_s;
  return out;
}

std::string describe(const CaseSteps& s) {
  std::ostringstream o;
  o.precision(4);
  o << s.h.size() << " steps, " << s.rhs_evaluations << " RHS evaluations; h =";
  for (std::size_t i = 0; i < s.h.size(); ++i) {
    if (i == 12 && s.h.size() > 16) {
      o << " ...";
      i = s.h.size() - 4;
    }
    o << " " << s.h[i];
  }
  return o.str();
}

// Largest and smallest ratio of consecutive accepted steps, leaving out the last step (cut to
// land on t_end, so of any length).
std::pair<double, double> step_ratio_range(const std::vector<double>& h) {
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (std::size_t i = 1; i + 1 < h.size(); ++i) {
    lo = std::min(lo, h[i] / h[i - 1]);
    hi = std::max(hi, h[i] / h[i - 1]);
  }
  return {lo, hi};
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Two smooth cases with no dt cap (the tolerance alone sets the step), rtol 1e-8, atol 1e-14:
// (a) consecutive steps differ by at most 3x, and the run takes at most 1.5x the steps of
//     odeint-dopri5, the same Dormand-Prince 5(4) pair, at the same rtol and atol. (Their error
//     norms differ: ARKODE's is a weighted RMS with the energy channels at atol_energy_J = 1 J,
//     odeint's a max norm over all components with atol, relative to |y| + h |y'|; and odeint
//     keeps no controller state either. Observed 82 against 102 steps on bond-oscillation, 719
//     against 750 on bond-scissor.) Before the starting step, ARKODE's own estimate began at
//     6.6e-7 s and 1.6e-10 s and the steps grew 20-fold for seven and eight steps: ratio 20.
// (b) the first accepted step is at least 1/20 of the median step (observed 1.07 and 1.02
//     times it; 1.2e-6 and 2e-9 times it with ARKODE's estimate).
// (A cap that alternated steps is caught by the next test: with no cap it never binds.)
TEST(ArkodeErkAdaptive, UncappedStepsAreSmoothFromTheFirst) {
  const StepperOptions tol{{"rtol", "1e-8"}, {"atol", "1e-14"}};
  for (const char* name : {"verify-bond-oscillation", "verify-bond-scissor"}) {
    SCOPED_TRACE(name);
    const CaseSteps s = case_steps(name, "arkode-erk-adaptive", tol, 0.0);
    const CaseSteps ref = case_steps(name, "odeint-dopri5", tol, 0.0);
    ASSERT_GE(s.h.size(), 10u) << describe(s);
    EXPECT_EQ(s.t_reached_s, s.t_end_s);
    const auto [lo, hi] = step_ratio_range(s.h);
    EXPECT_GE(lo, 1.0 / 3.0) << describe(s);
    EXPECT_LE(hi, 3.0) << describe(s);
    EXPECT_LE(static_cast<double>(s.h.size()), 1.5 * static_cast<double>(ref.h.size()))
        << describe(s) << "\nodeint-dopri5: " << describe(ref);
    EXPECT_GE(s.h.front(), median(s.h) / 20.0) << describe(s);
  }
}

// Under a cap that binds (the controller would take longer steps), every step from the first
// that reaches the cap on is the cap, but the last (cut to land on t_end). Catches a cut step
// shrinking the next proposal: with ARKODE's stop time at t + dt, the proposal after a step
// was the time left to the stop time, and the steps alternated (0.2533 s, 0.1467 s under a cap
// of 0.4 s on bond-oscillation, 231 steps for 113 caps; 28.78 s, 11.22 s under 40 s on
// drift-great-circle, 207 steps for 100).
TEST(ArkodeErkAdaptive, BindingCapGivesSteadyStepsAtTheCap) {
  struct Case {
    const char* name;
    double dt_s;  ///< below the 0.55 s and > 1 ks the controller takes uncapped at rtol 1e-8
  };
  for (const Case& c :
       {Case{"verify-bond-oscillation", 0.4}, Case{"verify-drift-great-circle", 40.0}}) {
    SCOPED_TRACE(c.name);
    const CaseSteps s =
        case_steps(c.name, "arkode-erk-adaptive", {{"rtol", "1e-8"}, {"atol", "1e-14"}}, c.dt_s);
    ASSERT_GE(s.h.size(), 2u);
    EXPECT_EQ(s.t_reached_s, s.t_end_s);
    // Step lengths are differences of times t_n, which round at t's last bit (< 1e-12 s here).
    const double slack = 1e-9 * c.dt_s;
    std::size_t first_capped = s.h.size();
    for (std::size_t i = 0; i < s.h.size(); ++i) {
      EXPECT_LE(s.h[i], c.dt_s + slack) << "step " << i;
      if (first_capped == s.h.size() && s.h[i] >= c.dt_s - slack) first_capped = i;
    }
    // At most a few start-up steps beyond the ceil(t_end/dt) steps of the cap.
    EXPECT_LE(static_cast<double>(s.h.size()), std::ceil(s.t_end_s / c.dt_s) + 8.0) << describe(s);
    EXPECT_LT(first_capped, s.h.size()) << "no step reaches the cap: " << describe(s);
    for (std::size_t i = first_capped; i + 1 < s.h.size(); ++i) {
      ASSERT_NEAR(s.h[i], c.dt_s, slack) << "step " << i << " of " << describe(s);
    }
  }
}

// ---- error contract ---------------------------------------------------------------------------

TEST(ArkodeSteppers, RhsExceptionSurfacesUnchanged) {
  struct Case {
    const char* stepper;
    std::uint32_t throw_on;
  };
  // For arkode-imex both callbacks: the explicit (kGyroscopic) and the implicit (kDrag) one.
  for (const Case& c :
       {Case{"arkode-erk", model::kKinematics}, Case{"arkode-erk-adaptive", model::kKinematics},
        Case{"arkode-imex", model::kGyroscopic}, Case{"arkode-imex", model::kDrag}}) {
    SCOPED_TRACE(std::string(c.stepper) + " throwing on groups " + std::to_string(c.throw_on));
    auto s = make_stepper(c.stepper);
    Tops dyn;
    const Vector y0 = exact(TopsProblem{}, 0.0);
    Vector y = y0;
    // A good step first, so that the failure is not at set-up.
    const double t1 = s->step(dyn, y, 0.0, 0.05).dt_taken_s;
    const Vector y1 = y;
    dyn.throw_on_groups = c.throw_on;
    try {
      s->step(dyn, y, t1, 0.05);
      ADD_FAILURE() << "no exception";
    } catch (const RhsFailure& e) {
      EXPECT_NE(std::string(e.what()).find("test rhs failure"), std::string::npos);
    }
    EXPECT_EQ(y, y1);  // the state is left as it was
    // The stepper stays usable: the retried step equals a fresh stepper's step from y1.
    dyn.throw_on_groups = 0;
    const StepResult r = s->step(dyn, y, t1, 0.05);
    if (!s->traits().adaptive) {
      Vector y_fresh = y1;
      make_stepper(c.stepper)->step(dyn, y_fresh, t1, 0.05);
      EXPECT_EQ(y, y_fresh);
    } else {
      // Two steps at the default tolerances (rtol 1e-8, O(1) state): error ~1e-8.
      EXPECT_GT(r.dt_taken_s, 0.0);
      EXPECT_LT(max_error(y, exact(TopsProblem{}, t1 + r.dt_taken_s)), 1e-7);
    }
  }
}

TEST(ArkodeSteppers, NonFiniteRhsIsRunFaultNamingFlagAndTime) {
  for (const char* name : {"arkode-erk", "arkode-erk-adaptive", "arkode-imex"}) {
    SCOPED_TRACE(name);
    auto s = make_stepper(name);
    Tops dyn;
    dyn.nan_rhs = true;
    Vector y = exact(TopsProblem{}, 0.0);
    try {
      s->step(dyn, y, 0.25, 0.125);
      ADD_FAILURE() << "no RunFault";
    } catch (const RunFault& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(name), std::string::npos) << msg;
      EXPECT_NE(msg.find("ARK_"), std::string::npos) << msg;
      EXPECT_NE(msg.find("t = 0.25"), std::string::npos) << msg;
      EXPECT_NE(msg.find("dt = 0.125 s"), std::string::npos) << msg;
      EXPECT_NE(msg.find("non-finite derivative at t = 0.25 s"), std::string::npos) << msg;
    }
  }
}

// A set-valued implicit equation (Coulomb-like sign damping far stronger than the motion):
// Newton cannot converge, and the fixed step cannot shrink, so the step fails as a RunFault
// naming ARKODE's flag.
TEST(ArkodeImex, NewtonFailureIsRunFault) {
  Tops dyn;
  dyn.coulomb_rad_s2 = 1e3;
  Vector y = exact(TopsProblem{}, 0.0);
  try {
    make_stepper("arkode-imex")->step(dyn, y, 0.0, 0.1);
    ADD_FAILURE() << "no RunFault";
  } catch (const RunFault& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("ARK_CONV_FAILURE"), std::string::npos) << msg;
    EXPECT_NE(msg.find("at t = 0 s, dt = 0.1 s"), std::string::npos) << msg;
  }
}

TEST(ArkodeSteppers, BadOptionsAreInputErrors) {
  // A bad table name lists every valid one.
  std::string msg = input_error_of([] { make_stepper("arkode-erk", {{"table", "RK4"}}); });
  EXPECT_NE(msg.find("'RK4'"), std::string::npos) << msg;
  for (const ErkTableInfo& t : arkode_erk_tables()) {
    EXPECT_NE(msg.find(t.name), std::string::npos) << t.name << " not listed in: " << msg;
  }
  // The adaptive mode needs an embedding and lists only tables that have one.
  msg = input_error_of([] {
    make_stepper("arkode-erk-adaptive", {{"table", "ARKODE_KNOTH_WOLKE_3_3"}});
  });
  EXPECT_NE(msg.find("no embedded method"), std::string::npos) << msg;
  EXPECT_NE(msg.find("ARKODE_DORMAND_PRINCE_7_4_5"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("ARKODE_KNOTH_WOLKE_3_3,"), std::string::npos) << msg;
  msg = input_error_of([] { make_stepper("arkode-imex", {{"table", "ARKODE_ZONNEVELD_5_3_4"}}); });
  for (const ImexTableInfo& t : arkode_imex_tables()) {
    EXPECT_NE(msg.find(t.name), std::string::npos) << msg;
  }
  // Unknown keys name the key and the allowed ones; fixed-step ERK takes no tolerances.
  msg = input_error_of([] { make_stepper("arkode-erk", {{"rtol", "1e-6"}}); });
  EXPECT_NE(msg.find("'rtol'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("allowed: table"), std::string::npos) << msg;
  msg = input_error_of([] { make_stepper("arkode-imex", {{"tabel", "ARK324L2SA"}}); });
  EXPECT_NE(msg.find("'tabel'"), std::string::npos) << msg;
  // Bad numbers.
  for (const char* bad : {"abc", "1e-6x", "", "-1e-6", "0", "nan", "inf", "1.5"}) {
    SCOPED_TRACE(bad);
    msg = input_error_of([&] { make_stepper("arkode-erk-adaptive", {{"rtol", bad}}); });
    EXPECT_NE(msg.find("rtol"), std::string::npos) << msg;
  }
  msg = input_error_of([] { make_stepper("arkode-imex", {{"atol", "-1"}}); });
  EXPECT_NE(msg.find("atol"), std::string::npos) << msg;
  msg = input_error_of([] { make_stepper("arkode-imex", {{"atol_energy_J", "x"}}); });
  EXPECT_NE(msg.find("atol_energy_J"), std::string::npos) << msg;
}

TEST(ArkodeSteppers, BadStepArgumentsAreRefused) {
  auto s = make_stepper("arkode-erk");
  Tops dyn;
  Vector y = exact(TopsProblem{}, 0.0);
  EXPECT_THROW(s->step(dyn, y, 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(s->step(dyn, y, 0.0, std::nan("")), std::invalid_argument);
  Vector short_y = y.head(10);
  EXPECT_THROW(s->step(dyn, short_y, 0.0, 0.1), std::invalid_argument);
}

}  // namespace
}  // namespace qusi::integrators
