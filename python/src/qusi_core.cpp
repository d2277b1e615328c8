// qusi._core: the C++ model for Python (DESIGN.md "Python": Python imports the model). A
// Simulation is what `qusi run` builds from a case (app/runner.cpp): the world from the case
// file or from Python data through the same case machinery (cases/case_config.hpp), the stepper
// from the registry, the dt check, and the time loop of integrators/driver.hpp, so that a step
// here is bitwise a step of `qusi run`. Energies are app::row_energies, what the runner writes in
// every energy row. Between steps Python reads the state as numpy arrays and may change it
// through setters that validate. No HDF5 output is written here (docs/python-bindings.md).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "app/runner.hpp"
#include "cases/builders.hpp"
#include "cases/case_config.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/element.hpp"
#include "core/model/element_file.hpp"
#include "core/model/errors.hpp"
#include "core/model/world.hpp"
#include "core/model/world_dynamics.hpp"
#include "integrators/driver.hpp"
#include "integrators/registry.hpp"
#include "meshgen/gshhg.hpp"

namespace py = pybind11;

namespace qusi::python {

namespace {

using model::Vector;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

[[noreturn]] void value_error(const std::string& what) {
  throw py::value_error(what);
}

// ---- params dict -> case-file text (the case reader checks every key and value) ---------------

std::string toml_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  std::string s(buf.data(), res.ptr);
  // A TOML float needs a fraction or an exponent ("1" would be an integer).
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

std::string toml_string(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (u < 0x20 || u == 0x7f) {
      std::array<char, 8> esc{};
      std::snprintf(esc.data(), esc.size(), "\\u%04x", static_cast<unsigned>(u));
      out += esc.data();
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string toml_value(const py::handle& v, const std::string& key) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(v)) return py::str(v).cast<std::string>();
  if (py::isinstance<py::float_>(v)) return toml_number(v.cast<double>());
  if (py::isinstance<py::str>(v)) return toml_string(v.cast<std::string>());
  if (py::isinstance<py::sequence>(v)) {
    std::string out = "[";
    bool first = true;
    for (const py::handle item : v.cast<py::sequence>()) {
      out += (first ? "" : ", ") + toml_value(item, key);
      first = false;
    }
    return out + "]";
  }
  // numpy scalars and other numbers
  if (py::hasattr(v, "__float__") && !py::hasattr(v, "__index__")) {
    return toml_number(v.cast<double>());
  }
  if (py::hasattr(v, "__index__")) {
    return py::str(py::int_(py::reinterpret_borrow<py::object>(v))).cast<std::string>();
  }
  value_error("params['" + key + "']: " + py::str(py::type::of(v)).cast<std::string>() +
              " is not a case-file value; allowed: bool, int, float, str or a list of them");
}

// `"a"."b"."c" = value` lines, one per "a.b.c" key of params (docs/case-format.md names).
std::string params_text(const py::dict& params) {
  std::string text;
  for (const auto& [k, v] : params) {
    if (!py::isinstance<py::str>(k)) value_error("params: keys must be 'section.key' strings");
    const std::string key = k.cast<std::string>();
    std::string line;
    std::size_t start = 0;
    while (true) {
      const std::size_t dot = key.find('.', start);
      const std::string part = key.substr(start, dot == std::string::npos ? dot : dot - start);
      if (part.empty() || dot == std::string::npos) {
        if (part.empty() || line.empty()) {
          value_error("params['" + key +
                      "']: not a case-file key; allowed: 'section.key' as in docs/case-format.md "
                      "(e.g. 'time.dt_s', 'model.coriolis')");
        }
        line += toml_string(part);
        break;
      }
      line += toml_string(part) + ".";
      start = dot + 1;
    }
    text += line + " = " + toml_value(v, key) + "\n";
  }
  return text;
}

// ---- numpy helpers ----------------------------------------------------------------------------

// An (rows, cols) C-ordered array of finite doubles, or a ValueError naming `name`.
Array checked_matrix(const py::handle& obj, const std::string& name, py::ssize_t rows,
                     py::ssize_t cols) {
  Array a;
  try {
    a = Array::ensure(obj);
  } catch (const py::error_already_set&) {
    a = Array();
  }
  if (!a) value_error(name + ": expected an array of numbers");
  const bool shape_ok = cols == 0 ? (a.ndim() == 1 && a.shape(0) == rows)
                                  : (a.ndim() == 2 && a.shape(0) == rows && a.shape(1) == cols);
  if (!shape_ok) {
    std::ostringstream m;
    m << name << ": shape (";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) m << (d ? ", " : "") << a.shape(d);
    m << (a.ndim() == 1 ? ",)" : ")") << ", expected (" << rows;
    if (cols > 0) m << ", " << cols;
    m << (cols > 0 ? ")" : ",)");
    value_error(m.str());
  }
  const double* d = a.data();
  for (py::ssize_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(d[i])) {
      std::ostringstream m;
      m << name << ": entry " << i << " (row " << (cols > 0 ? i / cols : i) << ") is " << d[i]
        << ", expected finite numbers";
      value_error(m.str());
    }
  }
  return a;
}

Array matrix(py::ssize_t rows, py::ssize_t cols) {
  return cols == 0 ? Array({rows}) : Array({rows, cols});
}

// A per-element number: None (default), a scalar, or a sequence of n.
std::vector<double> per_element(const py::object& obj, const std::string& name, py::ssize_t n,
                                double fallback) {
  std::vector<double> out(static_cast<std::size_t>(n), fallback);
  if (obj.is_none()) return out;
  if (py::isinstance<py::float_>(obj) || py::isinstance<py::int_>(obj)) {
    const double v = obj.cast<double>();
    if (!std::isfinite(v)) value_error(name + ": is " + std::to_string(v) + ", expected finite");
    out.assign(out.size(), v);
    return out;
  }
  const Array a = checked_matrix(obj, name, n, 0);
  for (py::ssize_t i = 0; i < n; ++i) out[static_cast<std::size_t>(i)] = a.at(i);
  return out;
}

// A per-element name: None, one string for all, or a sequence of n strings (None entries: the
// default).
std::vector<std::optional<std::string>> per_element_names(const py::object& obj,
                                                          const std::string& name, py::ssize_t n) {
  std::vector<std::optional<std::string>> out(static_cast<std::size_t>(n));
  if (obj.is_none()) return out;
  if (py::isinstance<py::str>(obj)) {
    out.assign(out.size(), obj.cast<std::string>());
    return out;
  }
  if (!py::isinstance<py::sequence>(obj) || py::len(obj) != static_cast<std::size_t>(n)) {
    value_error(name + ": expected a string or a sequence of " + std::to_string(n) + " strings");
  }
  const py::sequence s = obj.cast<py::sequence>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const py::object item = s[static_cast<std::size_t>(i)];
    if (item.is_none()) continue;
    if (!py::isinstance<py::str>(item)) {
      value_error(name + "[" + std::to_string(i) + "]: expected a string");
    }
    out[static_cast<std::size_t>(i)] = item.cast<std::string>();
  }
  return out;
}

template <class Enum>
Enum enum_named(std::span<const contact::VariantName<Enum>> table, const std::string& value,
                const std::string& name) {
  if (const auto v = contact::find_variant(table, value)) return *v;
  std::string allowed;
  for (const auto& row : table) allowed += (allowed.empty() ? "" : ", ") + std::string(row.name);
  value_error(name + ": '" + value + "' is not allowed; allowed: " + allowed);
}

// ---- the simulation ---------------------------------------------------------------------------

// Runs a Python callback after accepted steps; an exception in it (or a signal, Ctrl-C) stops
// the run and is rethrown once the driver has returned (never through the C++ loop).
class PyObserver final : public integrators::StepObserver {
 public:
  PyObserver(std::int64_t& steps, double& t, py::object self, py::object callback,
             std::int64_t every, std::int64_t max_steps)
      : steps_(steps),
        t_(t),
        self_(std::move(self)),
        callback_(std::move(callback)),
        every_(every),
        max_steps_(max_steps) {}

  bool on_step(std::int64_t step, double t, const Vector& /*y*/,
               const model::StepReport& /*report*/) override {
    steps_ = step;
    t_ = t;
    ++taken_;
    bool go_on = max_steps_ <= 0 || taken_ < max_steps_;
    try {
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (!callback_.is_none() && step % every_ == 0) callback_(self_);
    } catch (py::error_already_set& e) {
      error_ = std::move(e);
      go_on = false;
    }
    return go_on;
  }
  // A fault found at the end of a step (containment): the step was taken, y is its state.
  void on_fault_step(std::int64_t step, double t, const Vector& /*y*/) override {
    steps_ = step;
    t_ = t;
  }
  void rethrow() {
    if (error_) throw *error_;
  }

 private:
  std::int64_t& steps_;
  double& t_;
  py::object self_, callback_;
  std::int64_t every_, max_steps_, taken_ = 0;
  std::optional<py::error_already_set> error_;
};

class Simulation {
 public:
  Simulation(cases::CaseConfig config, std::optional<model::ElementFile> records,
             const std::optional<std::string>& integrator, std::optional<double> dt_s,
             bool force_dt)
      : config_(std::move(config)), program_elements_(records.has_value()) {
    // As app::run_case: overrides, then everything that can be refused before the first step.
    if (integrator) config_.time.integrator = *integrator;
    if (dt_s) config_.time.dt_s = *dt_s;
    dt_ = config_.time.dt_s;
    if (!(dt_ > 0.0) || !std::isfinite(dt_)) throw InputError("dt must be a finite number > 0 s");
    world_ = std::make_unique<model::World>(records ? cases::make_world_spec(config_, *records)
                                                    : cases::make_world_spec(config_));
    stepper_ = integrators::make_stepper(config_.time.integrator, config_.time.integrator_options);
    for (const auto& [key, value] : stepper_->options())
      config_.time.integrator_options.emplace(key, value);
    const std::string source =
        config_.source.empty() ? "case '" + config_.name + "'" : config_.source.string();
    app::check_step_length(source, dt_, *world_, *stepper_, force_dt || config_.time.force_dt);
    dyn_ = std::make_unique<model::WorldDynamics>(*world_);
    y_ = world_->initial_state();
    e0_ = app::row_energies(*dyn_, *stepper_, 0.0, y_, dt_).sync.total_J();
  }

  const cases::CaseConfig& config() const { return config_; }
  model::World& world() { return *world_; }
  model::WorldDynamics& dynamics() { return *dyn_; }
  integrators::Stepper& stepper() { return *stepper_; }
  double t() const { return t_; }
  std::int64_t steps() const { return steps_; }
  double dt() const { return dt_; }
  bool program_elements() const { return program_elements_; }
  int bodies() const { return world_->layout().bodies; }
  const Vector& y() const { return y_; }

  // Steps until t_end (the case's when None) or, with max_steps > 0, that many steps; the
  // callback runs after every `every`-th step (by step number).
  void advance(py::object self, double t_end, py::object callback, std::int64_t every,
               std::int64_t max_steps) {
    if (running_) throw std::runtime_error("Simulation.run/step called from inside its callback");
    running_ = true;
    struct Unset {
      bool& flag;
      ~Unset() { flag = false; }
    } unset{running_};
    PyObserver obs(steps_, t_, std::move(self), std::move(callback), every, max_steps);
    // The runner's loop (origin 0, step numbers from steps_), so the times are its times.
    integrators::RunResult r;
    try {
      r = integrators::integrate(*stepper_, *dyn_, y_, t_, t_end, dt_, &obs, steps_, 0.0);
    } catch (const RunFault&) {
      // y_ is the last good state (a NaN or an element off the sphere: integrate restored it)
      // or, for a fault found at the end of a step (containment), that step's whole state,
      // whose step and time on_fault_step recorded; either way consistent with the contacts.
      throw;
    }
    steps_ = r.steps;
    t_ = r.t_s;
    obs.rethrow();
  }

  py::dict energy() {
    const app::RowEnergies r = app::row_energies(*dyn_, *stepper_, t_, y_, dt_);
    const model::EnergySnapshot& e = r.sync;
    py::dict d;
    d["t_s"] = t_;
    d["step"] = steps_;
    d["kinetic_J"] = e.kinetic_J;
    d["bond_J"] = e.bond_J;
    d["collision_J"] = e.collision_J;
    d["total_J"] = e.total_J();
    py::dict channels;
    Array ch({static_cast<py::ssize_t>(model::kChannelCount)});
    for (int c = 0; c < model::kChannelCount; ++c) {
      channels[model::to_string(static_cast<model::Channel>(c))] = e.channels_J[c];
      ch.mutable_at(c) = e.channels_J[c];
    }
    d["channels"] = channels;
    d["channels_J"] = ch;
    d["inputs_J"] = e.inputs_J();
    d["losses_J"] = e.losses_J();
    d["damage_loss_J"] = e.damage_loss_J;
    // As the runner's energy rows: (E − E(0)) − inputs + losses, E(0) of the initial state,
    // plus what Python's changes of the state added (external_J; E(0) + 0 is E(0) exactly).
    d["residual_J"] = (e.total_J() - (e0_ + external_J_)) - e.inputs_J() + e.losses_J();
    d["external_J"] = external_J_;
    d["total_raw_J"] = r.total_raw_J;
    return d;
  }

  // A changed state invalidates multistep history and maybe the collision candidates; an
  // unchanged one (bitwise) changes nothing, so setting a value to itself leaves the run as it
  // would have been. The change of the (synchronised) energy is work done from outside the
  // model, booked in external_J so that the budget still closes; before the first step the
  // state set is the initial state, and E(0) is its energy.
  void set_block(int offset, int width, const Array& a, bool positions) {
    Vector y = y_;
    const double* d = a.data();
    for (int k = 0; k < bodies() * width; ++k) y[offset + k] = d[k];
    if (y == y_) return;
    const model::EnergySnapshot before = app::row_energies(*dyn_, *stepper_, t_, y_, dt_).sync;
    y_ = std::move(y);
    stepper_->reset();
    if (positions) world_->refresh_candidates(t_, y_);
    const model::EnergySnapshot after = app::row_energies(*dyn_, *stepper_, t_, y_, dt_).sync;
    if (steps_ == 0) {
      e0_ = after.total_J();
    } else {
      // The change of E − inputs + losses: the synchronised channels hold half a step of the
      // powers of the state, so they change with it too.
      const auto budget = [](const model::EnergySnapshot& e) {
        return e.total_J() - e.inputs_J() + e.losses_J();
      };
      external_J_ += budget(after) - budget(before);
    }
  }

 private:
  cases::CaseConfig config_;
  bool program_elements_ = false;
  std::unique_ptr<model::World> world_;
  std::unique_ptr<model::WorldDynamics> dyn_;
  std::unique_ptr<integrators::Stepper> stepper_;
  Vector y_;
  double t_ = 0.0, dt_ = 0.0, e0_ = 0.0;
  double external_J_ = 0.0;  ///< energy the setters added (J)
  std::int64_t steps_ = 0;
  bool running_ = false;
};

// ---- construction -----------------------------------------------------------------------------

std::unique_ptr<Simulation> from_case_file(const std::string& path,
                                           const std::optional<std::string>& integrator,
                                           std::optional<double> dt_s, bool force_dt) {
  return std::make_unique<Simulation>(cases::read_case_file(path), std::nullopt, integrator, dt_s,
                                      force_dt);
}

std::unique_ptr<Simulation> from_case_text(const std::string& text, const std::string& name,
                                           const std::string& base_dir,
                                           const std::optional<std::string>& integrator,
                                           std::optional<double> dt_s, bool force_dt) {
  return std::make_unique<Simulation>(cases::parse_case_file(text, name, base_dir), std::nullopt,
                                      integrator, dt_s, force_dt);
}

std::unique_ptr<Simulation> from_elements(
    const py::sequence& vertices, const std::string& coords, const py::object& origin_deg,
    const py::object& kind, const py::object& group, const py::object& thickness_m,
    const py::object& density_kg_m3, const py::object& youngs_modulus_Pa,
    const py::object& shear_modulus_Pa, const py::object& velocity_en_m_s,
    const py::object& spin_rad_s, const py::object& bond, const py::object& motion,
    const py::dict& params, const std::string& name, const std::optional<std::string>& integrator,
    std::optional<double> dt_s, bool force_dt) {
  const auto n = static_cast<py::ssize_t>(py::len(vertices));
  if (n == 0) value_error("vertices: no elements; expected a sequence of (n_k, 2) arrays");
  if (coords != "lonlat" && coords != "local") {
    value_error("coords: '" + coords + "' is not allowed; allowed: lonlat, local");
  }
  // The settings first: the sphere's radius places local vertices.
  py::dict p = params.attr("copy")();  // the caller's dict (or the default) stays as it was
  if (!p.contains("case.name")) p["case.name"] = name;
  if (dt_s && !p.contains("time.dt_s")) p["time.dt_s"] = *dt_s;
  cases::CaseConfig config =
      cases::parse_case_settings(params_text(p), "from_elements params", std::filesystem::path());
  const double radius = config.params.planet.radius_m;

  std::optional<geom::Mat3> frame;
  if (coords == "local") {
    if (origin_deg.is_none()) value_error("origin_deg: required with coords = 'local'");
    const Array o = checked_matrix(origin_deg, "origin_deg", 2, 0);
    frame = cases::plane_frame(o.at(0), o.at(1));
  } else if (!origin_deg.is_none()) {
    value_error("origin_deg: only with coords = 'local'");
  }

  model::ElementFile file;
  file.source = "from_elements";
  const model::Material defaults;
  const auto h = per_element(thickness_m, "thickness_m", n, defaults.thickness_m);
  const auto rho = per_element(density_kg_m3, "density_kg_m3", n, defaults.density_kg_m3);
  const auto e_mod =
      per_element(youngs_modulus_Pa, "youngs_modulus_Pa", n, defaults.youngs_modulus_Pa);
  const auto g_mod =
      per_element(shear_modulus_Pa, "shear_modulus_Pa", n, defaults.shear_modulus_Pa);
  const auto spin = per_element(spin_rad_s, "spin_rad_s", n, 0.0);
  const auto groups = per_element(group, "group", n, 0.0);
  const auto bonds = per_element(bond, "bond", n, 1.0);
  const auto kinds = per_element_names(kind, "kind", n);
  const auto motions = per_element_names(motion, "motion", n);
  std::optional<Array> vel;
  if (!velocity_en_m_s.is_none()) vel = checked_matrix(velocity_en_m_s, "velocity_en_m_s", n, 2);

  for (py::ssize_t i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    const std::string label = "vertices[" + std::to_string(i) + "]";
    const py::object vi = vertices[u];
    const Array a = Array::ensure(vi);
    if (!a || a.ndim() != 2 || a.shape(1) != 2 || a.shape(0) < 3) {
      value_error(label + ": expected an (n, 2) array of numbers with n >= 3 (" +
                  (coords == "local" ? "x east, y north in m" : "lon, lat in degrees") + ")");
    }
    (void)checked_matrix(vi, label, a.shape(0), 2);
    model::ElementRecord rec;
    if (kinds[u])
      rec.kind =
          enum_named(cases::element_kind_names(), *kinds[u], "kind[" + std::to_string(i) + "]");
    const double g = groups[u];
    if (g != std::floor(g) || g < 0 || g > std::numeric_limits<int>::max()) {
      value_error("group[" + std::to_string(i) + "]: expected an integer >= 0");
    }
    rec.group = static_cast<int>(g);
    rec.material = {h[u], rho[u], e_mod[u], g_mod[u]};
    for (py::ssize_t k = 0; k < a.shape(0); ++k) {
      if (frame) {
        rec.vertices.push_back(
            cases::lonlat_of_plane_point(*frame, radius, geom::Vec2(a.at(k, 0), a.at(k, 1))));
      } else {
        rec.vertices.push_back({a.at(k, 0), a.at(k, 1)});
      }
    }
    if (vel) rec.velocity_en_m_s = geom::Vec2(vel->at(i, 0), vel->at(i, 1));
    rec.spin_rad_s = spin[u];
    rec.bond = bonds[u] != 0.0;
    file.records.push_back(std::move(rec));
  }
  model::validate_element_file(file);
  // Motions as [[elements.set]] entries, so that make_world_spec applies them as it does a case
  // file's.
  for (py::ssize_t i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (!motions[u]) continue;
    cases::ElementSet set;
    set.elements = {static_cast<int>(i)};
    set.motion =
        enum_named(cases::motion_names(), *motions[u], "motion[" + std::to_string(i) + "]");
    config.elements.sets.push_back(std::move(set));
  }
  return std::make_unique<Simulation>(std::move(config), std::move(file), integrator, dt_s,
                                      force_dt);
}

// ---- state as arrays --------------------------------------------------------------------------

Array state_block(const Simulation& s, int offset, int width) {
  Array a = matrix(s.bodies(), width);
  double* d = a.mutable_data();
  for (int k = 0; k < s.bodies() * width; ++k) d[k] = s.y()[offset + k];
  return a;
}

void set_q(Simulation& s, const py::object& value) {
  const Array a = checked_matrix(value, "q", s.bodies(), 4);
  // A normalised quaternion is unit to a few 1e-16; anything further was not normalised.
  constexpr double kUnitTolerance = 1e-12;
  for (py::ssize_t k = 0; k < s.bodies(); ++k) {
    const double norm = std::sqrt(a.at(k, 0) * a.at(k, 0) + a.at(k, 1) * a.at(k, 1) +
                                  a.at(k, 2) * a.at(k, 2) + a.at(k, 3) * a.at(k, 3));
    if (!(std::abs(norm - 1.0) <= kUnitTolerance)) {
      std::ostringstream m;
      m << "q: row " << k << " has |q| = " << norm
        << ", expected unit quaternions (x, y, z, w) with ||q| - 1| <= " << kUnitTolerance;
      value_error(m.str());
    }
  }
  s.set_block(s.world().layout().q_offset(), 4, a, true);
}

void set_omega(Simulation& s, const py::object& value) {
  const Array a = checked_matrix(value, "omega", s.bodies(), 3);
  s.set_block(s.world().layout().omega_offset(), 3, a, false);
}

// Per element (all of them, as /frames/lonlat_deg and velocity_en_m_s).
Array lonlat_deg(Simulation& s) {
  const model::World& w = s.world();
  Array a = matrix(w.size(), 2);
  for (int e = 0; e < w.size(); ++e) {
    const geom::LonLat p = geom::lonlat_from_unit(geom::centroid_unit(w.attitude(e, s.t(), s.y())));
    a.mutable_at(e, 0) = geom::rad_to_deg(p.lon_rad);
    a.mutable_at(e, 1) = geom::rad_to_deg(p.lat_rad);
  }
  return a;
}

Array velocity_en(Simulation& s) {
  const model::World& w = s.world();
  const double radius = w.params().planet.radius_m;
  Array a = matrix(w.size(), 2);
  for (int e = 0; e < w.size(); ++e) {
    const geom::Vec2 v = model::velocity_en_from_omega(w.attitude(e, s.t(), s.y()),
                                                       w.omega(e, s.t(), s.y()), radius);
    a.mutable_at(e, 0) = v.x();
    a.mutable_at(e, 1) = v.y();
  }
  return a;
}

// Free elements' centroid velocities (east, north, m/s); spin kept unless given.
void set_velocity(Simulation& s, const py::object& value, const py::object& spin) {
  const model::World& w = s.world();
  const int nb = s.bodies();
  const Array v = checked_matrix(value, "velocity_en_m_s", nb, 2);
  std::optional<Array> sp;
  if (!spin.is_none()) sp = checked_matrix(spin, "spin_rad_s", nb, 0);
  const double radius = w.params().planet.radius_m;
  const model::StateLayout l = w.layout();
  Array om = matrix(nb, 3);
  for (int k = 0; k < nb; ++k) {
    const Eigen::Map<const Eigen::Vector4d> c(s.y().data() + l.q_offset() + 4 * k);
    const geom::Quat q(c[3], c[0], c[1], c[2]);
    const double spin_k = sp ? sp->at(k) : s.y()[l.omega_offset() + 3 * k + 2];
    const geom::Vec3 o =
        model::omega_from_velocity(q, geom::Vec2(v.at(k, 0), v.at(k, 1)), spin_k, radius);
    for (int c3 = 0; c3 < 3; ++c3) om.mutable_at(k, c3) = o[c3];
  }
  s.set_block(l.omega_offset(), 3, om, false);
}

py::array_t<std::int64_t> int_matrix(std::size_t rows, std::size_t cols) {
  return py::array_t<std::int64_t>(
      {static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols)});
}

py::dict bonds(Simulation& s) {
  const auto& b = std::as_const(s.world()).bonds();
  auto pairs = int_matrix(b.size(), 2), sides = int_matrix(b.size(), 2);
  Array dur({static_cast<py::ssize_t>(b.size())}), width({static_cast<py::ssize_t>(b.size())});
  py::array_t<bool> coast(static_cast<py::ssize_t>(b.size())),
      permanent(static_cast<py::ssize_t>(b.size()));
  for (std::size_t k = 0; k < b.size(); ++k) {
    const auto r = static_cast<py::ssize_t>(k);
    pairs.mutable_at(r, 0) = b[k].i;
    pairs.mutable_at(r, 1) = b[k].j;
    sides.mutable_at(r, 0) = b[k].side_i;
    sides.mutable_at(r, 1) = b[k].side_j;
    dur.mutable_at(r) = b[k].durability;
    width.mutable_at(r) = b[k].width_m;
    coast.mutable_at(r) = b[k].coast;
    permanent.mutable_at(r) = b[k].permanent;
  }
  py::dict d;
  d["pairs"] = pairs;
  d["sides"] = sides;
  d["durability"] = dur;
  d["width_m"] = width;
  d["coast"] = coast;
  d["permanent"] = permanent;
  return d;
}

py::dict collisions(Simulation& s) {
  const auto& c = std::as_const(s.world()).collisions();
  const auto n = static_cast<py::ssize_t>(c.size());
  auto pairs = int_matrix(c.size(), 2);
  Array dur({n}), offset({n});
  py::array_t<bool> touching(n), from_bond(n);
  for (py::ssize_t k = 0; k < n; ++k) {
    const auto& r = c[static_cast<std::size_t>(k)];
    pairs.mutable_at(k, 0) = r.i;
    pairs.mutable_at(k, 1) = r.j;
    dur.mutable_at(k) = r.state.durability;
    offset.mutable_at(k) = r.state.overlap_offset_m2;
    touching.mutable_at(k) = r.touching;
    from_bond.mutable_at(k) = r.from_bond;
  }
  py::dict d;
  d["pairs"] = pairs;
  d["durability"] = dur;
  d["overlap_offset_m2"] = offset;
  d["touching"] = touching;
  d["from_bond"] = from_bond;
  return d;
}

// The contacts as /contacts holds them for a frame (bonds, then collision contacts that touch or
// remember), at the current state.
py::dict contacts(Simulation& s) {
  const std::vector<model::ContactRow> rows = s.dynamics().contact_rows(s.t(), s.y());
  const auto n = static_cast<py::ssize_t>(rows.size());
  auto pairs = int_matrix(rows.size(), 2);
  py::array_t<bool> bond(n);
  const std::array<std::pair<const char*, double model::ContactRow::*>, 7> cols = {{
      {"durability", &model::ContactRow::durability},
      {"overlap_offset_m2", &model::ContactRow::overlap_offset_m2},
      {"overlap_area_m2", &model::ContactRow::overlap_area_m2},
      {"sigma_n_Pa", &model::ContactRow::sigma_n_Pa},
      {"sigma_s_Pa", &model::ContactRow::sigma_s_Pa},
      {"normal_force_N", &model::ContactRow::normal_force_N},
      {"energy_J", &model::ContactRow::energy_J},
  }};
  py::dict d;
  for (py::ssize_t k = 0; k < n; ++k) {
    const auto& r = rows[static_cast<std::size_t>(k)];
    pairs.mutable_at(k, 0) = r.i;
    pairs.mutable_at(k, 1) = r.j;
    bond.mutable_at(k) = r.bond;
  }
  d["pairs"] = pairs;
  d["bond"] = bond;
  for (const auto& [col_name, member] : cols) {
    Array a({n});
    for (py::ssize_t k = 0; k < n; ++k) a.mutable_at(k) = rows[static_cast<std::size_t>(k)].*member;
    d[col_name] = a;
  }
  return d;
}

py::dict elements(Simulation& s) {
  const model::World& w = s.world();
  const auto n = static_cast<py::ssize_t>(w.size());
  py::list kind, motion, vertices;
  py::array_t<std::int64_t> group(n), free_index(n);
  Array h({n}), rho({n}), e_mod({n}), g_mod({n}), mass({n}), area({n}), spin_i({n}), radius({n});
  for (int e = 0; e < w.size(); ++e) {
    const model::Element& el = w.element(e);
    const model::BodyData& b = w.body(e);
    kind.append(std::string(model::to_string(el.kind)));
    motion.append(std::string(contact::variant_name(cases::motion_names(), w.motion(e))));
    group.mutable_at(e) = el.group;
    free_index.mutable_at(e) = w.free_index(e);
    h.mutable_at(e) = el.material.thickness_m;
    rho.mutable_at(e) = el.material.density_kg_m3;
    e_mod.mutable_at(e) = el.material.youngs_modulus_Pa;
    g_mod.mutable_at(e) = el.material.shear_modulus_Pa;
    mass.mutable_at(e) = b.mass_kg;
    area.mutable_at(e) = b.area_m2;
    spin_i.mutable_at(e) = b.spin_inertia_kg_m2;
    radius.mutable_at(e) = b.bounding_radius_m;
    Array v = matrix(static_cast<py::ssize_t>(el.vertices_m.size()), 2);
    for (std::size_t k = 0; k < el.vertices_m.size(); ++k) {
      v.mutable_at(static_cast<py::ssize_t>(k), 0) = el.vertices_m[k].x();
      v.mutable_at(static_cast<py::ssize_t>(k), 1) = el.vertices_m[k].y();
    }
    vertices.append(v);
  }
  py::dict d;
  d["kind"] = kind;
  d["motion"] = motion;
  d["group"] = group;
  d["free_index"] = free_index;
  d["thickness_m"] = h;
  d["density_kg_m3"] = rho;
  d["youngs_modulus_Pa"] = e_mod;
  d["shear_modulus_Pa"] = g_mod;
  d["mass_kg"] = mass;
  d["area_m2"] = area;
  d["spin_inertia_kg_m2"] = spin_i;
  d["bounding_radius_m"] = radius;
  d["vertices_m"] = vertices;
  return d;
}

py::dict effective_params(const Simulation& s) {
  py::dict d;
  for (const auto& [k, v] : s.config().effective_parameters()) {
    // The elements of from_elements are not the config's (its [elements] keeps defaults).
    if (s.program_elements() && k.rfind("elements.", 0) == 0) continue;
    d[py::str(k)] = v;
  }
  return d;
}

}  // namespace

}  // namespace qusi::python

PYBIND11_MODULE(_core, m) {
  using qusi::python::Simulation;
  namespace qp = qusi::python;
  m.doc() = "QuSI-DEM's C++ model: Simulation (docs/python-bindings.md)";

  // qusi::InputError is a ValueError, qusi::RunFault a RuntimeError (StorageError a RunFault),
  // each with the C++ message.
  auto& run_fault = py::register_exception<qusi::RunFault>(m, "RunFault", PyExc_RuntimeError);
  py::register_exception<qusi::StorageError>(m, "StorageError", run_fault.ptr());
  py::register_exception<qusi::InputError>(m, "InputError", PyExc_ValueError);

  m.def("integrators", &qusi::integrators::stepper_names,
        "The stepper names (qusi list integrators)");

  // The GSHHG shorelines of a box, for drawing under the floes (qusi.plot): the meshgen reader's
  // water rings of the box, each cut into its runs of shoreline sides (group >= 100; the others
  // are box edges). Degrees, longitudes continuous within the box.
  m.def(
      "gshhg_shorelines",
      [](double lon_min, double lon_max, double lat_min, double lat_max, char resolution,
         const std::string& dir) {
        const std::string file = qusi::meshgen::gshhg_file(dir, resolution);
        const auto water =
            qusi::meshgen::read_gshhg_water(file, {lon_min, lon_max, lat_min, lat_max}, 0.0);
        std::vector<py::array_t<double>> lines;
        const auto flush = [&](std::vector<double>& xy) {
          if (xy.size() >= 4) {
            py::array_t<double> a({static_cast<py::ssize_t>(xy.size() / 2), py::ssize_t{2}});
            std::copy(xy.begin(), xy.end(), a.mutable_data());
            lines.push_back(std::move(a));
          }
          xy.clear();
        };
        for (const auto& ring : water.rings) {
          const std::size_t n = ring.points.size();
          if (n < 2) continue;
          // Start after a box edge, so that no shoreline run is split by the ring's closure.
          std::size_t first = 0;
          while (first < n && ring.group[first] >= 100) ++first;
          const bool closed = first == n;  // an island inside the box: all shoreline
          if (closed) first = 0;
          std::vector<double> xy;
          for (std::size_t s = 0; s < n; ++s) {
            const std::size_t k = (first + s) % n;
            if (ring.group[k] < 100) {
              flush(xy);
              continue;
            }
            const auto& a = ring.points[k];
            const auto& b = ring.points[(k + 1) % n];
            if (xy.empty()) xy.insert(xy.end(), {a.lon_deg, a.lat_deg});
            xy.insert(xy.end(), {b.lon_deg, b.lat_deg});
          }
          flush(xy);
        }
        return lines;
      },
      py::arg("lon_min_deg"), py::arg("lon_max_deg"), py::arg("lat_min_deg"),
      py::arg("lat_max_deg"), py::arg("resolution") = 'l',
      py::arg("gshhg_dir") = std::string("/usr/share/gmt-gshhg"),
      "GSHHG level-1 shorelines inside a box, as a list of (n, 2) arrays of lon, lat in degrees. "
      "resolution: c, l, i, h or f; an unknown one, a missing file or a box without water is a "
      "ValueError naming the file and the box.");

  py::class_<Simulation>(m, "Simulation", R"doc(
A case built as `qusi run` builds it, stepped by the same stepper and time loop.

Build with Simulation.from_case_file, from_case_text or from_elements. State arrays are copies;
assign to q, omega or velocity_en_m_s to change the state between steps.
)doc")
      .def_static("from_case_file", &qp::from_case_file, py::arg("path"),
                  py::arg("integrator") = py::none(), py::arg("dt_s") = py::none(),
                  py::arg("force_dt") = false,
                  "A case file (docs/case-format.md); integrator and dt_s override its [time].")
      .def_static("from_case_text", &qp::from_case_text, py::arg("text"),
                  py::arg("name") = "case.toml", py::arg("base_dir") = ".",
                  py::arg("integrator") = py::none(), py::arg("dt_s") = py::none(),
                  py::arg("force_dt") = false,
                  "Case-file text; name is used in messages, relative paths resolve in base_dir.")
      .def_static("from_elements", &qp::from_elements, py::arg("vertices"), py::kw_only(),
                  py::arg("coords") = "lonlat", py::arg("origin_deg") = py::none(),
                  py::arg("kind") = py::none(), py::arg("group") = py::none(),
                  py::arg("thickness_m") = py::none(), py::arg("density_kg_m3") = py::none(),
                  py::arg("youngs_modulus_Pa") = py::none(),
                  py::arg("shear_modulus_Pa") = py::none(), py::arg("velocity_en_m_s") = py::none(),
                  py::arg("spin_rad_s") = py::none(), py::arg("bond") = py::none(),
                  py::arg("motion") = py::none(), py::arg("params") = py::dict(),
                  py::arg("name") = "python", py::arg("integrator") = py::none(),
                  py::arg("dt_s") = py::none(), py::arg("force_dt") = false,
                  "Elements from arrays (docs/python-bindings.md), settings from params, a dict "
                  "of case-file keys 'section.key' (docs/case-format.md) without [elements].")
      .def(
          "step",
          [](py::object self) {
            Simulation& s = self.cast<Simulation&>();
            s.advance(self, std::numeric_limits<double>::infinity(), py::none(), 1, 1);
          },
          "One accepted step (of dt, or what an adaptive stepper accepts).")
      .def(
          "run",
          [](py::object self, std::optional<double> t_end, py::object callback,
             std::int64_t every) {
            Simulation& s = self.cast<Simulation&>();
            if (every < 1) throw py::value_error("every: must be >= 1");
            if (!callback.is_none() && !PyCallable_Check(callback.ptr())) {
              throw py::value_error("callback: must be callable (callback(sim)) or None");
            }
            const double end = t_end.value_or(s.config().time.t_end_s);
            if (!std::isfinite(end)) throw py::value_error("t_end: must be finite");
            s.advance(self, end, std::move(callback), every, 0);
          },
          py::arg("t_end") = py::none(), py::arg("callback") = py::none(), py::arg("every") = 1,
          "Step to t_end (the case's time.t_end_s when None) as `qusi run` does, the last step "
          "cut to land on it; callback(sim) after every step whose number is a multiple of "
          "`every`. An exception in the callback stops the run and propagates.")
      .def_property_readonly("t", &Simulation::t, "time, s")
      .def_property_readonly("steps", &Simulation::steps, "accepted steps so far")
      .def_property_readonly("dt", &Simulation::dt, "the run's step, s")
      .def_property_readonly(
          "t_end", [](const Simulation& s) { return s.config().time.t_end_s; },
          "the case's time.t_end_s, s")
      .def_property_readonly("integrator",
                             [](Simulation& s) { return std::string(s.stepper().name()); })
      .def_property_readonly("name", [](const Simulation& s) { return s.config().name; })
      .def_property_readonly("params", &qp::effective_params,
                             "every parameter in force, as /params records them")
      .def_property_readonly("n_elements", [](Simulation& s) { return s.world().size(); })
      .def_property_readonly(
          "free_elements",
          [](Simulation& s) {
            const auto& f = s.world().free_elements();
            py::array_t<std::int64_t> a(static_cast<py::ssize_t>(f.size()));
            for (std::size_t k = 0; k < f.size(); ++k)
              a.mutable_at(static_cast<py::ssize_t>(k)) = f[k];
            return a;
          },
          "element index of each row of q and omega")
      .def_property(
          "q", [](const Simulation& s) { return qp::state_block(s, 0, 4); }, &qp::set_q,
          "(N_free, 4) attitudes x y z w (local -> global); set: unit quaternions")
      .def_property(
          "omega", [](const Simulation& s) { return qp::state_block(s, 4 * s.bodies(), 3); },
          &qp::set_omega, "(N_free, 3) body-frame angular velocities, rad/s")
      .def_property_readonly("lonlat_deg", &qp::lonlat_deg,
                             "(N, 2) centroid lon, lat of every element, degrees")
      .def_property(
          "velocity_en_m_s", &qp::velocity_en,
          [](Simulation& s, const py::object& v) { qp::set_velocity(s, v, py::none()); },
          "(N, 2) centroid velocity east, north of every element, m/s; set: (N_free, 2), spin "
          "kept")
      .def("set_velocity", &qp::set_velocity, py::arg("velocity_en_m_s"),
           py::arg("spin_rad_s") = py::none(),
           "Free elements' centroid velocities (N_free, 2), m/s, and spins (N_free,), rad/s "
           "(None: kept).")
      .def_property_readonly(
          "channels_J",
          [](const Simulation& s) {
            const int off = 7 * s.bodies();
            qp::Array a({static_cast<py::ssize_t>(qusi::model::kChannelCount)});
            for (int c = 0; c < qusi::model::kChannelCount; ++c) a.mutable_at(c) = s.y()[off + c];
            return a;
          },
          "the energy channels of the state as stepped, J")
      .def("energy", &Simulation::energy,
           "Energies of the stepper's synchronised state, as `qusi run` writes each energy row.")
      .def("bonds", &qp::bonds, "The bonds: pairs, sides, durability, width_m, coast, permanent.")
      .def("collisions", &qp::collisions,
           "The candidate collision pairs and their memory (D_c, A_o, touching, from_bond).")
      .def("contacts", &qp::contacts,
           "The contacts at the current state as /contacts holds them (bond flag, durability, "
           "overlap, stresses, normal force, energy).")
      .def("elements", &qp::elements,
           "Static element data (kind, material, mass, vertices_m, ...).");
}
