// Case files (cases/case_config.hpp, docs/case-format.md): every key reaches its struct field,
// absent keys leave the member initialisers, every class of bad input is refused with a message
// naming file, line, table, key and the allowed values, relative paths resolve against the case
// file's folder, make_world_spec builds the example cases (counts, bonds, initial and prescribed
// rates), effective_parameters lists each key once and reads back as a case file, and the
// documentation lists exactly the keys, types, allowed values and defaults of the code.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cases/builders.hpp"
#include "cases/case_config.hpp"
#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/errors.hpp"
#include "core/model/h5.hpp"
#include "core/model/h5_fixed_string.hpp"
#include "core/model/world.hpp"
#include "tests/support/errors.hpp"

namespace qusi::cases {
namespace {

namespace fs = std::filesystem;
using model::ModelParams;
using model::Vec2;
using model::Vec3;
namespace h5 = model::h5;

const fs::path kSourceDir = QUSI_SOURCE_DIR;

CaseConfig parse(std::string_view text, const fs::path& base = {}) {
  return parse_case_file(text, "test.toml", base);
}

using qusi::testing::input_error_of;

std::string parse_error(std::string_view text, const fs::path& base = {}) {
  return input_error_of([&] { parse(text, base); });
}

bool contains(const std::string& s, std::string_view part) {
  return s.find(part) != std::string::npos;
}

#define EXPECT_HAS(msg, part) \
  EXPECT_TRUE(contains(msg, part)) << "'" << (part) << "' not in: " << (msg)

// A scratch folder, removed at the end of the test.
struct TempDir {
  fs::path path;
  explicit TempDir(std::string_view tag)
      : path(fs::temp_directory_path() /
             ("qusi_case_" + std::string(tag) + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  void write(const fs::path& rel, std::string_view text) const {
    fs::create_directories((path / rel).parent_path());
    std::ofstream out(path / rel, std::ios::binary);
    out << text;
  }
};

// The smallest valid case: the required keys and nothing else.
constexpr std::string_view kMinimal = R"(
[case]
name = "minimal"
[time]
dt_s = 0.5
t_end_s = 10.0
[elements]
source = "lattice"
)";

std::string minimal_with(std::string_view extra) {
  return std::string(kMinimal) + std::string(extra);
}

// ---- every field of ModelParams, as a number (enums by value) ----------------------------------

struct Field {
  std::string name;
  std::function<double(const ModelParams&)> get;
};

template <class E>
double as_number(E e) {
  return static_cast<double>(static_cast<int>(e));
}

std::vector<Field> model_fields() {
  using P = const ModelParams&;
  return {
      {"planet.radius_m", [](P p) { return p.planet.radius_m; }},
      {"planet.rotation_rate_rad_s", [](P p) { return p.planet.rotation_rate_rad_s; }},
      {"planet.gravity_m_s2", [](P p) { return p.planet.gravity_m_s2; }},
      {"model.equations", [](P p) { return as_number(p.equations); }},
      {"model.coriolis", [](P p) { return p.coriolis ? 1.0 : 0.0; }},
      {"drag.air_density_kg_m3", [](P p) { return p.drag.air_density_kg_m3; }},
      {"drag.air_drag_coefficient", [](P p) { return p.drag.air_drag_coefficient; }},
      {"drag.water_density_kg_m3", [](P p) { return p.drag.water_density_kg_m3; }},
      {"drag.water_drag_coefficient", [](P p) { return p.drag.water_drag_coefficient; }},
      {"bond.normal", [](P p) { return as_number(p.bond.normal); }},
      {"bond.couple", [](P p) { return as_number(p.bond.couple); }},
      {"bond.viscosity_N_s_m3", [](P p) { return p.bond.viscosity_N_s_m3; }},
      {"bond.compressive_strength_Pa", [](P p) { return p.bond.strength.compressive_Pa; }},
      {"bond.tensile_strength_Pa", [](P p) { return p.bond.strength.tensile_Pa; }},
      {"bond.friction_coefficient", [](P p) { return p.bond.strength.friction_coefficient; }},
      {"bond.failure_rate_per_s", [](P p) { return p.bond.strength.failure_rate_per_s; }},
      {"bond.durability_mode", [](P p) { return as_number(p.bond.strength.mode); }},
      {"bond.durability_threshold", [](P p) { return p.bond.strength.threshold; }},
      {"bond.alpha", [](P p) { return p.bond.transition.alpha; }},
      {"bond.beta", [](P p) { return p.bond.transition.beta; }},
      {"bond.transition", [](P p) { return as_number(p.bond.transition.rule); }},
      {"bond.transition_durability", [](P p) { return as_number(p.bond.transition.durability); }},
      {"bond.detection_rel_tol", [](P p) { return p.bond.detection_rel_tol; }},
      {"collision.friction_coefficient", [](P p) { return p.collision.friction_coefficient; }},
      {"collision.viscous_coefficient", [](P p) { return p.collision.viscous_coefficient; }},
      {"collision.friction_cap", [](P p) { return as_number(p.collision.cap); }},
      {"collision.friction_law", [](P p) { return as_number(p.collision.law); }},
      {"collision.cap_time_s", [](P p) { return p.collision.cap_time_s; }},
      {"collision.weakening_gamma", [](P p) { return p.collision.weakening.gamma; }},
      {"collision.residual_threshold",
       [](P p) { return p.collision.weakening.residual_threshold; }},
      {"collision.containment", [](P p) { return as_number(p.collision.containment); }},
      {"collision.skin_fraction", [](P p) { return p.collision.skin_fraction; }},
      {"coast.bonded", [](P p) { return p.coast.bonded ? 1.0 : 0.0; }},
      {"coast.friction_coefficient", [](P p) { return p.coast.friction_coefficient; }},
      {"coast.strength.compressive_strength_Pa",
       [](P p) { return p.coast.strength.compressive_Pa; }},
      {"coast.strength.tensile_strength_Pa", [](P p) { return p.coast.strength.tensile_Pa; }},
      {"coast.strength.friction_coefficient",
       [](P p) { return p.coast.strength.friction_coefficient; }},
      {"coast.strength.failure_rate_per_s",
       [](P p) { return p.coast.strength.failure_rate_per_s; }},
      {"coast.strength.durability_mode", [](P p) { return as_number(p.coast.strength.mode); }},
      {"coast.strength.durability_threshold", [](P p) { return p.coast.strength.threshold; }},
      {"control.target_stress_Pa", [](P p) { return p.control.target_stress_Pa; }},
      {"control.gain", [](P p) { return p.control.gain; }},
      {"control.damping_rate_per_s", [](P p) { return p.control.damping_rate_per_s; }},
  };
}

// Every ModelParams field counted by hand from core/model/params.hpp (planet 3, equations and
// coriolis 2, drag 4, bond 14, collision 9, coast 8, control 3).
constexpr std::size_t kModelFieldCount = 43;

// Sets every documented key of the fixed tables to a value that differs from its default.
constexpr std::string_view kEveryKey = R"(
[case]
name = "every-key.v2"
description = "all keys set"

[time]
dt_s = 0.25
t_end_s = 42.5
integrator = "rk4"
force_dt = true

[time.integrator_options]
rtol = "1e-8"
max_steps = 100
safety = 0.9
adaptive = true

[output]
file = "out/every.h5"
interval_s = 5.5
energy_interval_s = 0.75
deflate_level = 4

[checks]
budget_tolerance = 0.02
overlap_tolerance = 0.1
strict = true

[elements]
source = "lattice"

[elements.lattice]
rows = 3
cols = 4
side_m = 500.0
centre_lon_deg = 170.5
centre_lat_deg = -60.25
perturbation = 0.05
seed = 99
thickness_m = 2.5
density_kg_m3 = 917.0
youngs_modulus_Pa = 2.0e9
shear_modulus_Pa = 7.0e8

[[elements.set]]
elements = [0, 2]
kind = "coast"
new_group = 3
motion = "prescribed"
velocity_en_m_s = [0.5, -0.25]
spin_rad_s = 1.0e-4
bond = false

[[elements.set]]
group = 3
kind = "control"

[planet]
radius_m = 6.4e6
rotation_rate_rad_s = 7.0e-5
gravity_m_s2 = 9.8

[model]
equations = "paper"
coriolis = false

[drag]
air_density_kg_m3 = 1.2
air_drag_coefficient = 1.5e-3
water_density_kg_m3 = 1025.0
water_drag_coefficient = 4.0e-3

[bond]
normal = "element-centric"
couple = "corner-springs"
viscosity_N_s_m3 = 1.0e5
compressive_strength_Pa = 3.0e6
tensile_strength_Pa = -1.0e6
friction_coefficient = 0.6
failure_rate_per_s = 0.5
durability_mode = "abrupt"
durability_threshold = 0.2
alpha = 0.5
beta = 0.25
transition = "eq34-literal"
transition_durability = "uncapped"
detection_rel_tol = 1.0e-5

[collision]
friction_coefficient = 0.3
viscous_coefficient = 0.1
friction_cap = "eq21-min-mass"
friction_law = "eq21-cap"
cap_time_s = 0.05
weakening_gamma = 2.0
residual_threshold = 0.05
containment = "warn"
skin_fraction = 0.3

[coast]
bonded = false
friction_coefficient = 0.2

[coast.strength]
compressive_strength_Pa = 4.0e6
tensile_strength_Pa = -2.0e6
friction_coefficient = 0.8
failure_rate_per_s = 2.0
durability_mode = "abrupt"
durability_threshold = 0.3

[control]
target_stress_Pa = 1.0e5
gain = 0.5
damping_rate_per_s = 2.0

[forcing.wind]
kind = "eddy"
turning_angle_deg = 20.0
centre_lon_deg = -150.0
centre_lat_deg = 70.0
core_radius_m = 5.0e4
peak = 12.0
sense = "anticyclonic"
profile = "rankine"

[forcing.ocean]
kind = "shear"
turning_angle_deg = -10.0
east_at_ref = 0.1
east_rate_per_m = 1.0e-6
north = 0.05
ref_lat_deg = 71.0

[forcing.slope]
kind = "uniform"
east = 1.0e-6
north = -2.0e-6
)";

ModelParams every_key_params() {
  ModelParams p;
  p.planet = {6.4e6, 7.0e-5, 9.8};
  p.equations = model::Equations::paper;
  p.coriolis = false;
  p.drag = {1.2, 1.5e-3, 1025.0, 4.0e-3};
  p.bond.normal = contact::BondNormal::element_centric;
  p.bond.couple = contact::BondCouple::corner_springs;
  p.bond.viscosity_N_s_m3 = 1.0e5;
  p.bond.strength = {3.0e6, -1.0e6, 0.6, 0.5, contact::DurabilityMode::abrupt, 0.2};
  p.bond.transition = {0.5, 0.25, contact::TransitionRule::eq34_literal,
                       contact::TransitionDurability::uncapped};
  p.bond.detection_rel_tol = 1.0e-5;
  p.collision.friction_coefficient = 0.3;
  p.collision.viscous_coefficient = 0.1;
  p.collision.cap = contact::FrictionCap::eq21_min_mass;
  p.collision.law = contact::FrictionLaw::eq21_cap;
  p.collision.cap_time_s = 0.05;
  p.collision.weakening = {2.0, 0.05};
  p.collision.containment = model::ContainmentPolicy::warn;
  p.collision.skin_fraction = 0.3;
  p.coast.bonded = false;
  p.coast.strength = {4.0e6, -2.0e6, 0.8, 2.0, contact::DurabilityMode::abrupt, 0.3};
  p.coast.friction_coefficient = 0.2;
  p.control = {1.0e5, 0.5, 2.0};
  return p;
}

TEST(CaseConfig, EveryKeyReachesItsField) {
  const std::vector<Field> fields = model_fields();
  ASSERT_EQ(fields.size(), kModelFieldCount);
  const CaseConfig c = parse(kEveryKey);
  const ModelParams want = every_key_params();
  const ModelParams defaults;
  for (const Field& f : fields) {
    EXPECT_EQ(f.get(c.params), f.get(want)) << f.name;
    // The text must really change every field, or the check above proves nothing.
    EXPECT_NE(f.get(c.params), f.get(defaults)) << f.name << " is not changed by the test text";
  }

  EXPECT_EQ(c.name, "every-key.v2");
  EXPECT_EQ(c.description, "all keys set");
  EXPECT_EQ(c.time.dt_s, 0.25);
  EXPECT_EQ(c.time.t_end_s, 42.5);
  EXPECT_EQ(c.time.integrator, "rk4");
  EXPECT_TRUE(c.time.force_dt);
  const std::map<std::string, std::string> options = {
      {"adaptive", "true"}, {"max_steps", "100"}, {"rtol", "1e-8"}, {"safety", "0.9"}};
  EXPECT_EQ(c.time.integrator_options, options);
  EXPECT_EQ(c.output.file, fs::path("out/every.h5"));
  EXPECT_EQ(c.output.interval_s, 5.5);
  EXPECT_EQ(c.output.energy_interval_s, 0.75);
  EXPECT_EQ(c.output.deflate_level, 4);
  EXPECT_EQ(c.checks.budget_tolerance, 0.02);
  EXPECT_EQ(c.checks.overlap_tolerance, 0.1);
  EXPECT_TRUE(c.checks.strict);

  EXPECT_EQ(c.elements.source, ElementSource::lattice);
  const HexLatticeSpec& l = c.elements.lattice;
  EXPECT_EQ(l.rows, 3);
  EXPECT_EQ(l.cols, 4);
  EXPECT_EQ(l.side_m, 500.0);
  EXPECT_EQ(l.centre_lon_deg, 170.5);
  EXPECT_EQ(l.centre_lat_deg, -60.25);
  EXPECT_EQ(l.perturbation, 0.05);
  EXPECT_EQ(l.seed, 99u);
  EXPECT_EQ(l.material.thickness_m, 2.5);
  EXPECT_EQ(l.material.density_kg_m3, 917.0);
  EXPECT_EQ(l.material.youngs_modulus_Pa, 2.0e9);
  EXPECT_EQ(l.material.shear_modulus_Pa, 7.0e8);

  ASSERT_EQ(c.elements.sets.size(), 2u);
  const ElementSet& s0 = c.elements.sets[0];
  EXPECT_EQ(s0.elements, (std::vector<int>{0, 2}));
  EXPECT_FALSE(s0.group.has_value());
  EXPECT_EQ(s0.kind, model::ElementKind::coast);
  EXPECT_EQ(s0.new_group, 3);
  EXPECT_EQ(s0.motion, model::Motion::prescribed);
  ASSERT_TRUE(s0.velocity_en_m_s.has_value());
  EXPECT_EQ(*s0.velocity_en_m_s, Vec2(0.5, -0.25));
  EXPECT_EQ(s0.spin_rad_s, 1.0e-4);
  EXPECT_EQ(s0.bond, false);
  EXPECT_EQ(s0.line, 45);
  const ElementSet& s1 = c.elements.sets[1];
  EXPECT_TRUE(s1.elements.empty());
  EXPECT_EQ(s1.group, 3);
  EXPECT_EQ(s1.kind, model::ElementKind::control);
  EXPECT_FALSE(s1.motion || s1.velocity_en_m_s || s1.spin_rad_s || s1.bond || s1.new_group);

  EXPECT_EQ(c.wind.label, "wind");
  EXPECT_EQ(c.wind.kind, model::FieldKind::eddy);
  EXPECT_EQ(c.wind.turning_angle_deg, 20.0);
  EXPECT_EQ(c.wind.eddy.centre_lon_deg, -150.0);
  EXPECT_EQ(c.wind.eddy.centre_lat_deg, 70.0);
  EXPECT_EQ(c.wind.eddy.core_radius_m, 5.0e4);
  EXPECT_EQ(c.wind.eddy.peak, 12.0);
  EXPECT_EQ(c.wind.eddy.sense, model::EddySense::anticyclonic);
  EXPECT_EQ(c.wind.eddy.profile, model::EddyProfile::rankine);
  EXPECT_EQ(c.wind.radius_m, 6.4e6);  // the case's planet, not the default sphere
  EXPECT_EQ(c.ocean.kind, model::FieldKind::shear);
  EXPECT_EQ(c.ocean.turning_angle_deg, -10.0);
  EXPECT_EQ(c.ocean.shear.east_at_ref, 0.1);
  EXPECT_EQ(c.ocean.shear.east_rate_per_m, 1.0e-6);
  EXPECT_EQ(c.ocean.shear.north, 0.05);
  EXPECT_EQ(c.ocean.shear.ref_lat_deg, 71.0);
  EXPECT_EQ(c.slope.kind, model::FieldKind::uniform);
  EXPECT_EQ(c.slope.quantity, model::FieldQuantity::slope);
  EXPECT_EQ(c.slope.uniform.east, 1.0e-6);
  EXPECT_EQ(c.slope.uniform.north, -2.0e-6);
}

TEST(CaseConfig, AbsentKeysKeepTheMemberInitialisers) {
  const CaseConfig c = parse(kMinimal);
  const ModelParams defaults;
  for (const Field& f : model_fields()) EXPECT_EQ(f.get(c.params), f.get(defaults)) << f.name;

  const TimeConfig t;
  EXPECT_EQ(c.time.integrator, t.integrator);
  EXPECT_EQ(c.time.force_dt, t.force_dt);
  EXPECT_TRUE(c.time.integrator_options.empty());
  const OutputConfig o;
  EXPECT_EQ(c.output.interval_s, o.interval_s);
  EXPECT_EQ(c.output.energy_interval_s, o.energy_interval_s);
  EXPECT_EQ(c.output.deflate_level, o.deflate_level);
  EXPECT_EQ(c.output.file, fs::path("minimal.h5"));  // documented default: <name>.h5
  EXPECT_EQ(c.description, "");

  const HexLatticeSpec l;
  EXPECT_EQ(c.elements.lattice.rows, l.rows);
  EXPECT_EQ(c.elements.lattice.cols, l.cols);
  EXPECT_EQ(c.elements.lattice.side_m, l.side_m);
  EXPECT_EQ(c.elements.lattice.centre_lon_deg, l.centre_lon_deg);
  EXPECT_EQ(c.elements.lattice.centre_lat_deg, l.centre_lat_deg);
  EXPECT_EQ(c.elements.lattice.perturbation, l.perturbation);
  EXPECT_EQ(c.elements.lattice.seed, l.seed);
  EXPECT_EQ(c.elements.lattice.material.thickness_m, l.material.thickness_m);
  EXPECT_EQ(c.elements.lattice.material.density_kg_m3, l.material.density_kg_m3);
  EXPECT_EQ(c.elements.lattice.material.youngs_modulus_Pa, l.material.youngs_modulus_Pa);
  EXPECT_EQ(c.elements.lattice.material.shear_modulus_Pa, l.material.shear_modulus_Pa);
  EXPECT_TRUE(c.elements.sets.empty());

  const model::FieldConfig f;
  for (const model::FieldConfig* g : {&c.wind, &c.ocean, &c.slope}) {
    EXPECT_EQ(g->kind, f.kind) << g->label;
    EXPECT_EQ(g->turning_angle_deg, f.turning_angle_deg) << g->label;
    EXPECT_EQ(g->uniform.east, 0.0) << g->label;
    EXPECT_EQ(g->uniform.north, 0.0) << g->label;
  }
  EXPECT_EQ(c.wind.quantity, model::FieldQuantity::velocity);
  EXPECT_EQ(c.ocean.quantity, model::FieldQuantity::velocity);
  EXPECT_EQ(c.slope.quantity, model::FieldQuantity::slope);
}

TEST(CaseConfig, IntegersAreAcceptedForFloats) {
  const CaseConfig c = parse(minimal_with(R"(
[bond]
compressive_strength_Pa = 3000000
tensile_strength_Pa = -400000
alpha = 1
[forcing.wind]
east = 15
)"));
  EXPECT_EQ(c.time.t_end_s, 10.0);
  EXPECT_EQ(c.params.bond.strength.compressive_Pa, 3.0e6);
  EXPECT_EQ(c.params.bond.strength.tensile_Pa, -4.0e5);
  EXPECT_EQ(c.params.bond.transition.alpha, 1.0);
  EXPECT_EQ(c.wind.uniform.east, 15.0);
  const CaseConfig d = parse(R"(
[case]
name = "ints"
[time]
dt_s = 1
t_end_s = 600
[elements]
source = "lattice"
)");
  EXPECT_EQ(d.time.dt_s, 1.0);
  EXPECT_EQ(d.time.t_end_s, 600.0);
}

TEST(CaseConfig, CoastStrengthTakesBondValuesNotGiven) {
  const CaseConfig c = parse(minimal_with(R"(
[bond]
compressive_strength_Pa = 3.0e6
tensile_strength_Pa = -1.0e6
durability_mode = "abrupt"
[coast.strength]
tensile_strength_Pa = -2.0e5
durability_mode = "gradual"
)"));
  EXPECT_EQ(c.params.coast.strength.compressive_Pa, 3.0e6);  // from [bond]
  EXPECT_EQ(c.params.coast.strength.tensile_Pa, -2.0e5);     // its own
  EXPECT_EQ(c.params.coast.strength.mode, contact::DurabilityMode::gradual);
  EXPECT_EQ(c.params.coast.strength.friction_coefficient,
            ModelParams{}.bond.strength.friction_coefficient);
  const CaseConfig d = parse(minimal_with("[bond]\nfailure_rate_per_s = 0.25\n"));
  EXPECT_EQ(d.params.coast.strength.failure_rate_per_s, 0.25);
}

// ---- bad input: one test per class -------------------------------------------------------------

TEST(CaseConfigErrors, UnknownKeyNamesTableLineAndNearestKey) {
  // Line numbers: the text starts with a newline, so "[case]" is line 2.
  std::string m = parse_error(minimal_with("[bond]\nviscosity_N_s_m4 = 1.0\n"));
  EXPECT_HAS(m, "test.toml:10:");
  EXPECT_HAS(m, "[bond]");
  EXPECT_HAS(m, "'viscosity_N_s_m4'");
  EXPECT_HAS(m, "did you mean 'viscosity_N_s_m3'");
  EXPECT_EQ(m.rfind("test.toml", 0), 0u) << m;

  m = parse_error(minimal_with("[bnod]\nalpha = 1.0\n"));
  EXPECT_HAS(m, "test.toml:9:");
  EXPECT_HAS(m, "did you mean 'bond'");

  m = parse_error(minimal_with("[[elements.set]]\nelements = [0]\nspin = 1.0\n"));
  EXPECT_HAS(m, "test.toml:11:");
  EXPECT_HAS(m, "[[elements.set]] 0");
  EXPECT_HAS(m, "did you mean 'spin_rad_s'");

  m = parse_error(minimal_with("[forcing.wind]\neast = 1.0\nnorht = 2.0\n"));
  EXPECT_HAS(m, "test.toml:11:");
  EXPECT_HAS(m, "[forcing.wind]");
  EXPECT_HAS(m, "did you mean 'north'");

  m = parse_error(minimal_with("[time.integrator_options]\nrtol = 1e-6\n[coast.strenght]\n"));
  EXPECT_HAS(m, "[coast]");
  EXPECT_HAS(m, "did you mean 'strength'");

  // Builder parameters are checked against the builder's own list.
  m = parse_error(R"(
[case]
name = "b"
[time]
dt_s = 1.0
t_end_s = 2.0
[elements]
source = "builder"
builder = "hexagon-row"
[elements.params]
count = 2
sidem = 10.0
)");
  EXPECT_HAS(m, "test.toml:12:");
  EXPECT_HAS(m, "[elements.params]");
  EXPECT_HAS(m, "did you mean 'side_m'");
}

TEST(CaseConfigErrors, WrongTypeNamesKeyAndExpectedType) {
  std::string m = parse_error(R"(
[case]
name = "t"
[time]
dt_s = "0.1"
t_end_s = 1.0
[elements]
source = "lattice"
)");
  EXPECT_HAS(m, "test.toml:5:");
  EXPECT_HAS(m, "key 'dt_s'");
  EXPECT_HAS(m, "is a string, expected a number");

  m = parse_error(minimal_with("[model]\ncoriolis = 1\n"));
  EXPECT_HAS(m, "key 'coriolis'");
  EXPECT_HAS(m, "is an integer, expected a boolean");

  m = parse_error(minimal_with("[elements.lattice]\nrows = 3.0\n"));
  EXPECT_HAS(m, "key 'rows'");
  EXPECT_HAS(m, "is a float, expected an integer");

  m = parse_error(minimal_with("[bond]\nnormal = 1\n"));
  EXPECT_HAS(m, "key 'normal'");
  EXPECT_HAS(m, "is an integer, expected a string");

  m = parse_error("bond = 3\n" + std::string(kMinimal));
  EXPECT_HAS(m, "is an integer, expected a table");

  m = parse_error(minimal_with("[[elements.set]]\nelements = [0]\nvelocity_en_m_s = [1.0]\n"));
  EXPECT_HAS(m, "key 'velocity_en_m_s'");
  EXPECT_HAS(m, "has 1 entries, expected 2");
}

TEST(CaseConfigErrors, OutOfRangeNamesValueAndRange) {
  struct Case {
    std::string text;  // appended to the minimal case
    std::string key;
    std::string value;
    std::string allowed;
  };
  const std::vector<Case> cases = {
      {"[planet]\nradius_m = 0.0\n", "radius_m", "0 is out of range", "a number > 0"},
      {"[bond]\nviscosity_N_s_m3 = -1.0\n", "viscosity_N_s_m3", "-1 is out of range",
       "a number >= 0"},
      {"[bond]\ntensile_strength_Pa = 1.0e5\n", "tensile_strength_Pa", "1e+05 is out of range",
       "a number < 0"},
      {"[bond]\ndurability_threshold = 1.0\n", "durability_threshold", "1 is out of range",
       "a number in [0, 1)"},
      {"[bond]\nalpha = 0.0\n", "alpha", "0 is out of range", "a number in (0, 1]"},
      {"[bond]\nbeta = 1.5\n", "beta", "1.5 is out of range", "a number in [0, 1]"},
      {"[bond]\ndetection_rel_tol = 1.0\n", "detection_rel_tol", "1 is out of range",
       "a number in (0, 1)"},
      {"[elements.lattice]\ncentre_lat_deg = 91.0\n", "centre_lat_deg", "91 is out of range",
       "a number in [-90, 90]"},
      {"[output]\ndeflate_level = 10\n", "deflate_level", "10 is out of range",
       "an integer in [0, 9]"},
      {"[elements.lattice]\nrows = 0\n", "rows", "0 is out of range",
       "an integer in [1, 20000000]"},
      {"[control]\ngain = inf\n", "gain", "inf (not finite)", "a number >= 0"},
  };
  for (const Case& c : cases) {
    const std::string m = parse_error(minimal_with(c.text));
    EXPECT_HAS(m, "test.toml:10:");
    EXPECT_HAS(m, "key '" + c.key + "'");
    EXPECT_HAS(m, c.value);
    EXPECT_HAS(m, "allowed: " + c.allowed);
  }
  // Forcing ranges are make_forcing_field's; the message still has the file and the key's line.
  const std::string m =
      parse_error(minimal_with("[forcing.wind]\neast = 1.0\nturning_angle_deg = 200\n"));
  EXPECT_HAS(m, "test.toml:11: [forcing.wind]");
  EXPECT_HAS(m, "turning_angle_deg = 200");
  EXPECT_HAS(m, "[-180, 180]");
}

TEST(CaseConfigErrors, MissingRequiredKeys) {
  std::string m = parse_error("[case]\nname = \"x\"\n[time]\nt_end_s = 1.0\n");
  EXPECT_HAS(m, "[time]: key 'dt_s': missing");
  EXPECT_HAS(m, "a number > 0");
  m = parse_error("[case]\nname = \"x\"\n[time]\ndt_s = 1.0\n");
  EXPECT_HAS(m, "key 't_end_s': missing");
  m = parse_error("[time]\ndt_s = 1.0\nt_end_s = 1.0\n");
  EXPECT_HAS(m, "[case]: key 'name': missing");
  m = parse_error("[case]\nname = \"x\"\n[time]\ndt_s = 1.0\nt_end_s = 1.0\n");
  EXPECT_HAS(m, "[elements]: key 'source': missing");
  EXPECT_HAS(m, "one of lattice, file, builder");
  m = parse_error(
      "[case]\nname = \"x\"\n[time]\ndt_s = 1.0\nt_end_s = 1.0\n[elements]\n"
      "source = \"file\"\n");
  EXPECT_HAS(m, "test.toml:6: [elements]: key 'file': missing");
  m = parse_error(
      "[case]\nname = \"x\"\n[time]\ndt_s = 1.0\nt_end_s = 1.0\n[elements]\n"
      "source = \"builder\"\n");
  EXPECT_HAS(m, "key 'builder': missing");
  m = parse_error(minimal_with("[forcing.ocean]\nkind = \"eddy\"\npeak = 0.1\n"));
  EXPECT_HAS(m, "[forcing.ocean]: key 'core_radius_m': missing");
  m = parse_error(minimal_with("[[elements.set]]\nkind = \"coast\"\n"));
  EXPECT_HAS(m, "[[elements.set]] 0: key 'elements': missing");
}

TEST(CaseConfigErrors, BadNameListsAllowedNames) {
  std::string m = parse_error(minimal_with("[bond]\nnormal = \"joint-centred\"\n"));
  EXPECT_HAS(m, "test.toml:10:");
  EXPECT_HAS(m, "\"joint-centred\" is not a valid name; did you mean \"joint-centric\"?");
  EXPECT_HAS(m, "allowed: one of joint-centric, element-centric");
  m = parse_error(minimal_with("[bond]\ncouple = \"corner-spring\"\n"));
  EXPECT_HAS(m, "[bond]: key 'couple'");
  EXPECT_HAS(m, "did you mean \"corner-springs\"?");
  EXPECT_HAS(m, "allowed: one of distributed, corner-springs");
  m = parse_error(minimal_with("[collision]\nfriction_cap = \"min-mass\"\n"));
  EXPECT_HAS(m, "one of effective-mass, eq21-min-mass");
  m = parse_error(minimal_with("[forcing.wind]\nkind = \"gridd\"\n"));
  EXPECT_HAS(m, "did you mean \"gridded\"");
  EXPECT_HAS(m, "one of uniform, eddy, shear, gridded, netcdf");
  m = parse_error(minimal_with("[[elements.set]]\nelements = [0]\nmotion = \"frozen\"\n"));
  EXPECT_HAS(m, "one of free, fixed, prescribed");
  m = parse_error(
      "[case]\nname = \"x\"\n[time]\ndt_s = 1.0\nt_end_s = 1.0\n[elements]\n"
      "source = \"builder\"\nbuilder = \"hexagon-rows\"\n");
  EXPECT_HAS(m, "did you mean \"hexagon-row\"");
}

TEST(CaseConfigErrors, BadCaseName) {
  for (const char* bad : {"Sheet", "sheet_wind", "sheet wind", ""}) {
    const std::string m = parse_error(std::string("[case]\nname = \"") + bad +
                                      "\"\n[time]\ndt_s = 1.0\nt_end_s = 1.0\n[elements]\n"
                                      "source = \"lattice\"\n");
    EXPECT_HAS(m, "test.toml:2: [case]: key 'name'");
    EXPECT_HAS(m, "lowercase letters, digits, '.' and '-'");
  }
  EXPECT_EQ(parse("[case]\nname = \"a-1.b\"\n[time]\ndt_s = 1.0\nt_end_s = 1.0\n[elements]\n"
                  "source = \"lattice\"\n")
                .name,
            "a-1.b");
}

TEST(CaseConfigErrors, KeysThatDoNotApply) {
  std::string m = parse_error(minimal_with("[forcing.wind]\nkind = \"uniform\"\npeak = 3.0\n"));
  EXPECT_HAS(m,
             "test.toml:11: [forcing.wind]: key 'peak': does not apply here: only with kind "
             "= \"eddy\"");
  m = parse_error(minimal_with("[elements.params]\ncount = 2\n"));
  EXPECT_HAS(m, "[elements.params]: this table applies only with elements.source = \"builder\"");
  m = parse_error(R"(
[case]
name = "b"
[time]
dt_s = 1.0
t_end_s = 2.0
[elements]
source = "builder"
builder = "hexagon-row"
file = "x.toml"
)");
  EXPECT_HAS(m,
             "test.toml:10: [elements]: key 'file': does not apply here: only with source = "
             "\"file\"");
}

TEST(CaseConfigErrors, ElementSetSelectors) {
  std::string m =
      parse_error(minimal_with("[[elements.set]]\nelements = [0]\ngroup = 1\nkind = \"ice\"\n"));
  EXPECT_HAS(m, "key 'group': given together with 'elements'");
  m = parse_error(minimal_with("[[elements.set]]\nelements = []\n"));
  EXPECT_HAS(m, "key 'elements': is empty");
  m = parse_error(minimal_with("[[elements.set]]\nelements = [-1]\n"));
  EXPECT_HAS(m, "-1 is out of range");
}

TEST(CaseConfigErrors, SetIndexOutOfRangeIsFoundWhenTheElementsAreBuilt) {
  // Parsing cannot know the element count; make_world_spec can: 2 x 2 lattice, index 4.
  const CaseConfig c = parse(minimal_with(R"([elements.lattice]
rows = 2
cols = 2
[[elements.set]]
elements = [1]
kind = "coast"
[[elements.set]]
elements = [0, 4]
kind = "coast"
)"));
  const std::string m = input_error_of([&] { make_world_spec(c); });
  EXPECT_HAS(m, "test.toml:15: [[elements.set]] 1: key 'elements'");
  EXPECT_HAS(m, "index 4 is out of range (the case has 4 elements)");
  EXPECT_HAS(m, "indices 0 to 3");

  const CaseConfig g = parse(minimal_with("[[elements.set]]\ngroup = 5\nkind = \"coast\"\n"));
  EXPECT_HAS(input_error_of([&] { make_world_spec(g); }), "group 5 has no elements");
}

TEST(CaseConfigErrors, FixedElementCannotBeGivenAVelocity) {
  const CaseConfig c = parse(minimal_with(
      "[[elements.set]]\nelements = [0]\nkind = \"coast\"\nvelocity_en_m_s = [1.0, 0.0]\n"));
  const std::string m = input_error_of([&] { make_world_spec(c); });
  EXPECT_HAS(m, "test.toml:9: [[elements.set]] 0");
  EXPECT_HAS(m, "element 0 is fixed");
}

TEST(CaseConfigErrors, SyntaxErrorHasLineAndColumn) {
  const std::string m = parse_error(minimal_with("[bond\nalpha = 1.0\n"));
  EXPECT_HAS(m, "test.toml:9:");
  EXPECT_HAS(m, "TOML syntax error");
}

// ---- paths -------------------------------------------------------------------------------------

TEST(CaseConfig, RelativePathsResolveAgainstTheCaseFolder) {
  const TempDir dir("paths");
  std::ifstream hex(kSourceDir / "cases/elements/hex7.toml", std::ios::binary);
  std::stringstream ss;
  ss << hex.rdbuf();
  dir.write("sub/elements/hex7.toml", ss.str());
  dir.write("sub/forcing/wind.h5", "");  // existence is checked when parsing; loading is later
  dir.write("sub/case.toml", R"(
[case]
name = "paths"
[time]
dt_s = 1.0
t_end_s = 2.0
[elements]
source = "file"
file = "elements/hex7.toml"
[forcing.wind]
kind = "gridded"
file = "forcing/wind.h5"
)");
  const CaseConfig c = read_case_file(dir.path / "sub/case.toml");
  EXPECT_EQ(c.elements.file, dir.path / "sub/elements/hex7.toml");
  EXPECT_EQ(c.wind.gridded.file, dir.path / "sub/forcing/wind.h5");
  EXPECT_EQ(c.source, dir.path / "sub/case.toml");
  EXPECT_EQ(c.base_dir, dir.path / "sub");
  // Effective parameters write paths as given, relative to the case file.
  std::map<std::string, std::string> eff;
  for (const auto& [k, v] : c.effective_parameters()) eff[k] = v;
  EXPECT_EQ(eff["elements.file"], "elements/hex7.toml");
  EXPECT_EQ(eff["forcing.wind.file"], "forcing/wind.h5");
  // The empty file is not HDF5: make_world_spec loads it and names both files.
  const std::string m = input_error_of([&] { make_world_spec(c); });
  EXPECT_HAS(m, (dir.path / "sub/case.toml").string() + ": [forcing.wind]");

  // A missing file is refused when parsing, naming where it was looked for.
  dir.write("sub/bad.toml", R"(
[case]
name = "paths"
[time]
dt_s = 1.0
t_end_s = 2.0
[elements]
source = "file"
file = "elements/none.toml"
)");
  const std::string m2 = input_error_of([&] { read_case_file(dir.path / "sub/bad.toml"); });
  EXPECT_HAS(m2, "bad.toml:9: [elements]: key 'file'");
  EXPECT_HAS(m2, (dir.path / "sub/elements/none.toml").string());

  // The element file's elements are built on the case's sphere.
  dir.write("sub/ok.toml", R"(
[case]
name = "paths"
[time]
dt_s = 1.0
t_end_s = 2.0
[elements]
source = "file"
file = "elements/hex7.toml"
)");
  const model::WorldSpec spec = make_world_spec(read_case_file(dir.path / "sub/ok.toml"));
  EXPECT_EQ(spec.elements.size(), 7u);
  EXPECT_EQ(model::World(spec).bonds().size(), 12u);  // hex7.toml's header: 12 shared sides
}

// ---- make_world_spec ---------------------------------------------------------------------------

Vec2 initial_velocity(const model::World& w, int e) {
  const Vec3 omega = w.omega(e, 0.0, w.initial_state());
  return model::velocity_en_from_omega(w.element(e).attitude0, omega, w.params().planet.radius_m);
}

// |a − b| ≤ 1e-12 |b|: omega_from_velocity and velocity_en_from_omega are exact inverses up to
// a few roundings of O(1) rotations (≈ 1e-16 relative each).
void expect_velocity(const Vec2& got, const Vec2& want) {
  EXPECT_LE((got - want).norm(), 1e-12 * want.norm())
      << got.transpose() << " vs " << want.transpose();
}

TEST(CaseExamples, SheetWind) {
  const CaseConfig c = read_case_file(kSourceDir / "cases/sheet-wind.toml");
  EXPECT_EQ(c.name, "sheet-wind");
  const model::World w(make_world_spec(c));
  ASSERT_EQ(w.size(), 32 * 32);
  // Offset rows of hexagons: r (c − 1) sides within rows and 2c − 1 between adjacent rows.
  EXPECT_EQ(w.bonds().size(), static_cast<std::size_t>(32 * 31 + 31 * (2 * 32 - 1)));
  const double omega = std::sqrt(w.max_stiffness_rate2());
  EXPECT_LE(c.time.dt_s, 0.5 / omega);
  EXPECT_EQ(c.time.t_end_s, 600.0);
  EXPECT_EQ(c.output.interval_s, 60.0);
  const Vec3 centre = geom::centroid_unit(w.element(0).attitude0);
  EXPECT_EQ(w.forcing().wind.sample_en(centre, 0.0), Vec2(15.0, 0.0));
  EXPECT_EQ(w.forcing().ocean.sample_en(centre, 0.0), Vec2(0.0, 0.0));
  for (int e = 0; e < w.size(); ++e) {
    ASSERT_EQ(w.motion(e), model::Motion::free);
    ASSERT_EQ(w.element(e).omega0_rad_s, Vec3::Zero());
  }
}

// The scale case (issue 14): sheet-wind's lattice at 1000 x 1000, short, with a frame at the
// end. CI never builds its 10^6 elements (a gigabyte, minutes); the dt check runs on the same
// lattice at 100 x 100. A larger sample of the same perturbation has a stiffer extreme: the
// stiffest contact has omega = 1.512 rad/s at 10^4 elements, 1.553 at 1e5 and 1.58 at 10^6
// (bench/bench_halo), so the check asks for dt <= 0.5/omega with omega 1.1 times the 10^4 value.
TEST(CaseExamples, Sheet1m) {
  CaseConfig c = read_case_file(kSourceDir / "cases/sheet-1m.toml");
  EXPECT_EQ(c.name, "sheet-1m");
  EXPECT_EQ(c.elements.source, ElementSource::lattice);
  EXPECT_EQ(c.elements.lattice.rows, 1000);
  EXPECT_EQ(c.elements.lattice.cols, 1000);
  const CaseConfig wind = read_case_file(kSourceDir / "cases/sheet-wind.toml");
  EXPECT_EQ(c.elements.lattice.side_m, wind.elements.lattice.side_m);
  EXPECT_EQ(c.elements.lattice.perturbation, wind.elements.lattice.perturbation);
  EXPECT_EQ(c.time.dt_s, wind.time.dt_s);
  // Short, and a full frame at the end: the last step falls on the output interval.
  const double steps = c.time.t_end_s / c.time.dt_s;
  EXPECT_LE(steps, 20.0);
  EXPECT_EQ(std::fmod(c.time.t_end_s, c.output.interval_s), 0.0);
  c.elements.lattice.rows = 100;
  c.elements.lattice.cols = 100;
  const model::World w(make_world_spec(c));
  EXPECT_EQ(w.bonds().size(), static_cast<std::size_t>(100 * 99 + 99 * (2 * 100 - 1)));
  const double omega = std::sqrt(w.max_stiffness_rate2());
  EXPECT_LE(c.time.dt_s, 0.5 / (1.1 * omega));
  const Vec3 centre = geom::centroid_unit(w.element(0).attitude0);
  EXPECT_EQ(w.forcing().wind.sample_en(centre, 0.0), Vec2(15.0, 0.0));
}

// The control-driven sheet (issue 11): the first element of each row is a control element, the
// last a coast element; wind and ocean drag off.
TEST(CaseExamples, SheetControl) {
  const CaseConfig c = read_case_file(kSourceDir / "cases/dense/sheet-control.toml");
  EXPECT_EQ(c.name, "dense-sheet-control");
  const model::World w(make_world_spec(c));
  ASSERT_EQ(w.size(), 20 * 21);
  int control = 0, coast = 0;
  for (int e = 0; e < w.size(); ++e) {
    const int col = e % 21;
    const model::ElementKind want = col == 0    ? model::ElementKind::control
                                    : col == 20 ? model::ElementKind::coast
                                                : model::ElementKind::ice;
    ASSERT_EQ(w.element(e).kind, want) << e;
    control += want == model::ElementKind::control;
    coast += want == model::ElementKind::coast;
    ASSERT_EQ(w.motion(e),
              want == model::ElementKind::coast ? model::Motion::fixed : model::Motion::free);
  }
  EXPECT_EQ(control, 20);
  EXPECT_EQ(coast, 20);
  EXPECT_EQ(c.params.control.target_stress_Pa, 2e4);
  EXPECT_EQ(c.params.drag.air_drag_coefficient, 0.0);
  EXPECT_EQ(c.params.drag.water_drag_coefficient, 0.0);
  const double omega = std::sqrt(w.max_stiffness_rate2());
  EXPECT_LE(c.time.dt_s, 0.5 / omega);
}

TEST(CaseExamples, TwoHexagonsOscillation) {
  const CaseConfig c = read_case_file(kSourceDir / "cases/two-hexagons-oscillation.toml");
  EXPECT_FALSE(c.params.coriolis);
  const model::World w(make_world_spec(c));
  ASSERT_EQ(w.size(), 2);
  EXPECT_EQ(w.bonds().size(), 1u);
  const double omega = std::sqrt(w.max_stiffness_rate2());
  EXPECT_LE(c.time.dt_s, 0.5 / omega);
  const Vec2 want(0.01, 0.0);
  expect_velocity(initial_velocity(w, 1), want);
  EXPECT_EQ(initial_velocity(w, 0), Vec2::Zero());
  // "Away from the other": the velocity points from element 0's centroid towards element 1's.
  const Vec3 c0 = geom::centroid_unit(w.element(0).attitude0);
  const Vec3 c1 = geom::centroid_unit(w.element(1).attitude0);
  const model::Mat3 enu = geom::east_north_up(c1);
  const Vec2 away((c1 - c0).dot(enu.col(0)), (c1 - c0).dot(enu.col(1)));
  EXPECT_GT(away.normalized().dot(want.normalized()), 0.999);  // along the row, not across it
  const Vec3 p = c1;
  EXPECT_EQ(w.forcing().wind.sample_en(p, 0.0), Vec2::Zero());
  EXPECT_EQ(w.forcing().ocean.sample_en(p, 0.0), Vec2::Zero());
  EXPECT_EQ(w.forcing().slope.sample_en(p, 0.0), Vec2::Zero());
}

TEST(CaseExamples, SetsMapKindsMotionsRatesAndBonds) {
  const CaseConfig c = parse(R"(
[case]
name = "sets"
[time]
dt_s = 0.5
t_end_s = 10.0
[elements]
source = "builder"
builder = "hexagon-row"
[elements.params]
count = 5
[[elements.set]]
elements = [0]
kind = "coast"
[[elements.set]]
elements = [1]
kind = "coast"
motion = "free"
[[elements.set]]
elements = [2, 3]
new_group = 7
velocity_en_m_s = [0.3, -0.2]
spin_rad_s = 1.0e-4
[[elements.set]]
group = 7
motion = "prescribed"
[[elements.set]]
elements = [3]
velocity_en_m_s = [-0.05, 0.4]
bond = false
[[elements.set]]
elements = [4]
kind = "control"
)");
  const model::WorldSpec spec = make_world_spec(c);
  ASSERT_EQ(spec.elements.size(), 5u);
  EXPECT_EQ(spec.elements[0].kind, model::ElementKind::coast);
  EXPECT_EQ(spec.motion[0], model::Motion::fixed);  // coast: fixed unless a set says otherwise
  EXPECT_EQ(spec.motion[1], model::Motion::free);
  EXPECT_EQ(spec.elements[2].group, 7);
  EXPECT_EQ(spec.elements[3].group, 7);
  EXPECT_EQ(spec.motion[2], model::Motion::prescribed);
  EXPECT_EQ(spec.motion[3], model::Motion::prescribed);
  EXPECT_EQ(spec.elements[4].kind, model::ElementKind::control);
  EXPECT_EQ(spec.motion[4], model::Motion::free);
  EXPECT_EQ(spec.bondable, (std::vector<std::uint8_t>{1, 1, 1, 0, 1}));
  EXPECT_EQ(spec.nominal_dt_s, 0.5);

  const model::World w(spec);
  const double r = w.params().planet.radius_m;
  for (int e : {2, 3}) {
    const Vec2 want = e == 2 ? Vec2(0.3, -0.2) : Vec2(-0.05, 0.4);
    expect_velocity(model::velocity_en_from_omega(w.element(e).attitude0, w.prescribed_omega(e), r),
                    want);
    // The spin set by the earlier set stays (Ω_z is the spin about the radial axis).
    EXPECT_EQ(w.prescribed_omega(e).z(), 1.0e-4);
  }
  EXPECT_EQ(w.prescribed_omega(1), Vec3::Zero());
  // Bonds of the row 0-1-2-3-4: 0-1 (fixed coast with a free element) and 1-2 (free with
  // prescribed); element 3 may not bond, so 2-3 and 3-4 are not bonds.
  EXPECT_EQ(w.bonds().size(), 2u);
}

// ---- effective parameters ----------------------------------------------------------------------

std::map<std::string, std::string> as_map(const CaseConfig& c) {
  std::map<std::string, std::string> m;
  for (const auto& [k, v] : c.effective_parameters()) {
    EXPECT_TRUE(m.emplace(k, v).second) << k << " listed twice";
  }
  return m;
}

TEST(CaseConfig, EffectiveParametersListEveryKeyOnce) {
  const CaseConfig c = parse(kMinimal);
  const auto list = c.effective_parameters();
  const auto map = as_map(c);
  // case 2 + time 5 + output 4 + checks 3 + elements.source 1 + lattice 11 + model parameters
  // 43 + three uniform forcing fields (kind, turning angle, east, north) 12.
  EXPECT_EQ(list.size(), 2u + 5u + 4u + 3u + 1u + 11u + kModelFieldCount + 12u);
  std::size_t model_keys = 0;
  for (const auto& [k, v] : list) {
    for (const char* s :
         {"planet.", "model.", "drag.", "bond.", "collision.", "coast.", "control."}) {
      if (k.rfind(s, 0) == 0) ++model_keys;
    }
  }
  EXPECT_EQ(model_keys, kModelFieldCount);
  for (const Field& f : model_fields()) {
    ASSERT_EQ(map.count(f.name), 1u) << f.name;
  }
  // Values read back to the defaults (numbers in round-trip form, names by their table).
  const ModelParams defaults;
  EXPECT_EQ(std::stod(map.at("bond.compressive_strength_Pa")),
            defaults.bond.strength.compressive_Pa);
  EXPECT_EQ(std::stod(map.at("planet.rotation_rate_rad_s")), defaults.planet.rotation_rate_rad_s);
  EXPECT_EQ(map.at("model.equations"), "rigid");
  EXPECT_EQ(map.at("bond.normal"),
            contact::variant_name(contact::bond_normal_names(), defaults.bond.normal));
  EXPECT_EQ(map.at("bond.couple"), "distributed");
  EXPECT_EQ(map.at("model.coriolis"), "true");
  EXPECT_EQ(map.at("output.file"), "minimal.h5");
  EXPECT_EQ(map.at("forcing.slope.kind"), "uniform");
  EXPECT_EQ(list.front().first, "case.name");
  EXPECT_EQ(list.back().first, "forcing.slope.north");
  EXPECT_EQ(map.count("elements.file"), 0u);  // another source's key does not apply

  // Builder parameters appear with their defaults filled in.
  const auto b =
      as_map(parse("[case]\nname = \"b\"\n[time]\ndt_s = 1.0\nt_end_s = 2.0\n"
                   "[elements]\nsource = \"builder\"\nbuilder = \"hexagon-row\"\n"
                   "[elements.params]\ncount = 4\n"));
  EXPECT_EQ(b.at("elements.builder"), "hexagon-row");
  EXPECT_EQ(b.at("elements.params.count"), "4");
  EXPECT_EQ(b.at("elements.params.side_m"), "1000");
  EXPECT_EQ(b.count("elements.lattice.rows"), 0u);
}

// Writing effective_parameters back as TOML gives a case with the same effective parameters:
// every name is a real table path and key, and every value reads back exactly.
TEST(CaseConfig, EffectiveParametersReadBackAsACaseFile) {
  const CaseConfig c = parse(kEveryKey);
  const auto list = c.effective_parameters();
  std::map<std::string, std::string> types;
  for (const CaseKey& k : case_keys()) types[k.table + "." + k.key] = k.type;
  std::map<std::string, std::vector<std::string>> tables;  // table path -> "key = value" lines
  std::vector<std::string> order;
  std::map<std::string, std::vector<std::vector<std::string>>> sets;
  for (const auto& [name, value] : list) {
    std::string table = name.substr(0, name.rfind('.'));
    std::string key = name.substr(name.rfind('.') + 1);
    std::string type;
    if (name.rfind("elements.set.", 0) == 0) {
      type = "raw";  // indices, numbers, booleans and arrays; names are quoted below
      if (key == "kind" || key == "motion") type = "name";
    } else if (name.rfind("time.integrator_options.", 0) == 0) {
      type = "string";
    } else if (name.rfind("elements.params.", 0) == 0) {
      type = "number";
    } else {
      ASSERT_EQ(types.count(name), 1u) << name << " is not a documented key";
      type = types[name];
    }
    const bool quote = type == "name" || type == "string" || type == "path";
    const std::string line = key + " = " + (quote ? "\"" + value + "\"" : value);
    if (tables.find(table) == tables.end()) order.push_back(table);
    tables[table].push_back(line);
  }
  std::string text;
  for (const std::string& t : order) {
    if (t.rfind("elements.set.", 0) == 0) {
      text += "[[elements.set]]\n";
    } else {
      text += "[" + t + "]\n";
    }
    for (const std::string& l : tables[t]) text += l + "\n";
  }
  const CaseConfig d = parse(text);
  EXPECT_EQ(d.effective_parameters(), list) << text;
}

// ---- the documentation -------------------------------------------------------------------------

struct DocRow {
  std::string table, key, type, def, allowed;
};

std::string trim(std::string s) {
  const auto b = s.find_first_not_of(" \t");
  const auto e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

std::string strip_backticks(std::string s) {
  std::erase(s, '`');
  return trim(s);
}

// Rows "| `key` | type | unit | default | allowed | meaning |" under headings "### `[table]`"
// (or "### `[[table]]`"); "#### ..." headings keep the table, any other heading ends it.
std::vector<DocRow> doc_rows() {
  std::ifstream in(kSourceDir / "docs/case-format.md");
  EXPECT_TRUE(in.good()) << "docs/case-format.md not found";
  std::vector<DocRow> rows;
  std::string line, table;
  while (std::getline(in, line)) {
    if (line.rfind("#", 0) == 0) {
      if (line.rfind("####", 0) == 0) continue;
      table.clear();
      const auto open = line.find("`[");
      if (line.rfind("### ", 0) == 0 && open != std::string::npos) {
        const auto close = line.find("]`", open);
        table = line.substr(open + 1, close - open);
        std::erase(table, '[');
        std::erase(table, ']');
      }
      continue;
    }
    if (table.empty() || line.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(1));
    std::string cell;
    while (std::getline(ss, cell, '|')) cells.push_back(strip_backticks(cell));
    EXPECT_GE(cells.size(), 6u) << line;
    if (cells.size() < 6) continue;
    rows.push_back({table, cells[0], cells[1], cells[3], cells[4]});
  }
  return rows;
}

bool same_value(const std::string& doc, const std::string& code) {
  double a = 0.0, b = 0.0;
  const auto ra = std::from_chars(doc.data(), doc.data() + doc.size(), a);
  const auto rb = std::from_chars(code.data(), code.data() + code.size(), b);
  if (ra.ec == std::errc() && ra.ptr == doc.data() + doc.size() && rb.ec == std::errc() &&
      rb.ptr == code.data() + code.size()) {
    return a == b;
  }
  return doc == code;
}

TEST(CaseFormatDoc, ListsExactlyTheKeysOfTheCode) {
  const std::vector<DocRow> rows = doc_rows();
  ASSERT_FALSE(rows.empty());
  // Expand the forcing.FIELD rows into wind, ocean and slope, in that order (as case_keys()).
  std::vector<DocRow> fixed, params;
  std::vector<DocRow> field_rows;
  for (const DocRow& r : rows) {
    if (r.table == "elements.params") {
      params.push_back(r);
    } else if (r.table == "forcing.FIELD") {
      field_rows.push_back(r);
    } else {
      fixed.push_back(r);
    }
  }
  for (const char* f : {"wind", "ocean", "slope"}) {
    for (DocRow r : field_rows) {
      r.table = std::string("forcing.") + f;
      fixed.push_back(r);
    }
  }
  const std::span<const CaseKey> keys = case_keys();
  ASSERT_EQ(fixed.size(), keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const std::string name = keys[i].table + "." + keys[i].key;
    EXPECT_EQ(fixed[i].table + "." + fixed[i].key, name) << "row " << i;
    EXPECT_EQ(fixed[i].type, keys[i].type) << name;
    EXPECT_EQ(fixed[i].allowed, keys[i].allowed) << name;
    if (keys[i].required) {
      EXPECT_EQ(fixed[i].def, "—") << name << " is required";
    }
  }

  // Builder parameters: every builder's list, in order, with its defaults.
  std::vector<std::pair<std::string, double>> want_params;
  for (const BuilderInfo& b : builders()) {
    for (const BuilderParamInfo& p : b.params) {
      want_params.emplace_back(std::string(b.name) + " " + std::string(p.name), p.default_value);
    }
  }
  std::vector<std::string> doc_names, code_names;
  for (const DocRow& r : params) doc_names.push_back(r.key);
  for (const auto& [name, value] : want_params)
    code_names.push_back(name.substr(name.find(' ') + 1));
  ASSERT_EQ(doc_names, code_names) << "docs/case-format.md [elements.params] must list every "
                                      "builder's parameters (cases/builders.cpp)";
  for (std::size_t i = 0; i < params.size(); ++i) {
    double doc = 0.0;
    const std::string& d = params[i].def;
    const auto res = std::from_chars(d.data(), d.data() + d.size(), doc);
    EXPECT_TRUE(res.ec == std::errc() && res.ptr == d.data() + d.size()) << d;
    EXPECT_EQ(doc, want_params[i].second) << want_params[i].first;
  }
}

TEST(CaseFormatDoc, DefaultsAreTheCodesDefaults) {
  // Configurations that between them make every documented key apply.
  const TempDir dir("doc");
  dir.write("e.toml", "");
  dir.write("w.h5", "");
  std::vector<CaseConfig> configs;
  configs.push_back(parse(kMinimal));
  for (const char* kind : {"eddy", "shear", "gridded"}) {
    std::string extra;
    for (const char* f : {"wind", "ocean", "slope"}) {
      extra += std::string("[forcing.") + f + "]\nkind = \"" + kind + "\"\n";
      // A cyclonic eddy needs a centre off the equator: move the wind's, turn the ocean's
      // sense, so that each default is in force in one of the fields.
      if (std::string(kind) == "eddy") {
        extra += "core_radius_m = 1000.0\n";
        extra += std::string(f) == "wind" ? "centre_lat_deg = 70.0\n" : "sense = \"clockwise\"\n";
      }
      if (std::string(kind) == "gridded") extra += "file = \"w.h5\"\n";
    }
    configs.push_back(parse(minimal_with(extra), dir.path));
  }
  {
    // kind = "netcdf" needs time.reference_date, in the [time] table of the minimal case.
    std::string text = minimal_with("");
    text.replace(text.find("t_end_s = 10.0\n"), 15,
                 "t_end_s = 10.0\nreference_date = \"2026-03-01\"\n");
    for (const char* f : {"wind", "ocean", "slope"}) {
      text += std::string("[forcing.") + f + "]\nkind = \"netcdf\"\nfile = \"w.h5\"\n";
      if (std::string(f) == "slope") text += "u_variable = \"sx\"\nv_variable = \"sy\"\n";
    }
    configs.push_back(parse(text, dir.path));
  }
  configs.push_back(
      parse("[case]\nname = \"x\"\n[time]\ndt_s = 1.0\nt_end_s = 2.0\n[elements]\n"
            "source = \"file\"\nfile = \"e.toml\"\n",
            dir.path));
  configs.push_back(
      parse("[case]\nname = \"x\"\n[time]\ndt_s = 1.0\nt_end_s = 2.0\n[elements]\n"
            "source = \"builder\"\nbuilder = \"hexagon-row\"\n"));
  configs.push_back(
      parse(minimal_with("[diagnostics.arch]\nsection_lonlat_deg = [[0.0, 1.0], "
                         "[1.0, 1.0]]\ndownstream_lonlat_deg = [0.5, 0.0]\n")));
  std::map<std::string, std::string> merged;  // the first config that lists a key wins
  for (const CaseConfig& c : configs) {
    for (const auto& [k, v] : as_map(c)) merged.emplace(k, v);
  }
  for (const DocRow& r : doc_rows()) {
    if (r.table == "elements.set" || r.table == "elements.params") continue;
    std::vector<std::string> names;  // a forcing.FIELD row: its default in any of the fields
    if (r.table == "forcing.FIELD") {
      for (const char* f : {"wind", "ocean", "slope"}) {
        names.push_back(std::string("forcing.") + f + "." + r.key);
      }
    } else {
      names.push_back(r.table + "." + r.key);
    }
    bool in_force = false, same = false;
    std::string code;
    for (const std::string& n : names) {
      if (merged.count(n) == 0) continue;
      in_force = true;
      code += merged[n] + " ";
      same = same || same_value(r.def, merged[n]);
    }
    ASSERT_TRUE(in_force) << names[0] << " is documented but never in force";
    if (r.def == "—" || r.def.rfind("(", 0) == 0) continue;  // required, or derived (explained)
    EXPECT_TRUE(same) << names[0] << ": documented default " << r.def << ", code " << code;
  }
}

// ---- [forcing.FIELD] kind = "netcdf" -----------------------------------------------------------

// The netCDF keys: defaults by field (ERA5's u10/v10 for the wind, CMEMS's uo/vo for the
// ocean, none for the slope), the reference date carried into the field's config, and every
// refusal naming its key. A reader that shared one default across fields, or forgot the
// reference date, fails here.
TEST(CaseConfig, NetcdfForcingKeys) {
  const TempDir dir("netcdf");
  dir.write("storm.nc", "");
  const std::string dated = [] {
    std::string t = minimal_with("");
    t.replace(t.find("t_end_s = 10.0\n"), 15, "t_end_s = 10.0\nreference_date = \"2026-03-01\"\n");
    return t;
  }();
  const std::string both =
      "[forcing.wind]\nkind = \"netcdf\"\nfile = \"storm.nc\"\n"
      "[forcing.ocean]\nkind = \"netcdf\"\nfile = \"storm.nc\"\n";
  const CaseConfig c = parse(dated + both, dir.path);
  EXPECT_EQ(c.wind.kind, model::FieldKind::netcdf);
  EXPECT_EQ(c.wind.netcdf.file, dir.path / "storm.nc");
  EXPECT_EQ(c.wind.netcdf.u_variable, "u10");
  EXPECT_EQ(c.wind.netcdf.v_variable, "v10");
  EXPECT_EQ(c.ocean.netcdf.u_variable, "uo");
  EXPECT_EQ(c.ocean.netcdf.v_variable, "vo");
  EXPECT_EQ(c.ocean.netcdf.depth_index, 0);
  EXPECT_EQ(c.ocean.netcdf.masked, qusi::model::MaskedPoints::error);
  EXPECT_EQ(c.wind.netcdf.reference_date, "2026-03-01");
  EXPECT_TRUE(c.slope.netcdf.u_variable.empty());
  std::map<std::string, std::string> eff = as_map(c);
  EXPECT_EQ(eff["forcing.wind.file"], "storm.nc");
  EXPECT_EQ(eff["forcing.ocean.u_variable"], "uo");
  EXPECT_EQ(eff["forcing.ocean.masked"], "error");
  EXPECT_EQ(eff.count("forcing.slope.u_variable"), 0u);  // the slope is uniform: not in force

  const CaseConfig set = parse(dated +
                                   "[forcing.ocean]\nkind = \"netcdf\"\nfile = \"storm.nc\"\n"
                                   "u_variable = \"utotal\"\nv_variable = \"vtotal\"\n"
                                   "depth_index = 3\nmasked = \"zero\"\n"
                                   "[forcing.slope]\nkind = \"netcdf\"\nfile = \"storm.nc\"\n"
                                   "u_variable = \"dhdx\"\nv_variable = \"dhdy\"\n",
                               dir.path);
  EXPECT_EQ(set.ocean.netcdf.u_variable, "utotal");
  EXPECT_EQ(set.ocean.netcdf.v_variable, "vtotal");
  EXPECT_EQ(set.ocean.netcdf.depth_index, 3);
  EXPECT_EQ(set.ocean.netcdf.masked, qusi::model::MaskedPoints::zero);
  EXPECT_EQ(set.slope.netcdf.u_variable, "dhdx");
  eff = as_map(set);
  EXPECT_EQ(eff["forcing.ocean.depth_index"], "3");
  EXPECT_EQ(eff["forcing.ocean.masked"], "zero");

  std::string m = parse_error(minimal_with(both), dir.path);
  EXPECT_HAS(m, "[forcing.wind]");
  EXPECT_HAS(m, "kind = \"netcdf\" needs time.reference_date");
  m = parse_error(dated + "[forcing.slope]\nkind = \"netcdf\"\nfile = \"storm.nc\"\n", dir.path);
  EXPECT_HAS(m, "u_variable");
  EXPECT_HAS(m, "the slope field has no default netCDF variable");
  m = parse_error(dated + both + "depth_index = -1\n", dir.path);
  EXPECT_HAS(m, "depth_index");
  EXPECT_HAS(m, "an integer >= 0");
  m = parse_error(dated + both + "depth_index = 1.5\n", dir.path);
  EXPECT_HAS(m, "depth_index");
  m = parse_error(dated + both + "masked = \"nearest\"\n", dir.path);
  EXPECT_HAS(m, "one of error, zero");
  m = parse_error(dated + both + "u_variable = \"\"\n", dir.path);
  EXPECT_HAS(m, "u_variable");
  EXPECT_HAS(m, "is empty");
  m = parse_error(dated + "[forcing.wind]\nkind = \"netcdf\"\nfile = \"missing.nc\"\n", dir.path);
  EXPECT_HAS(m, "missing.nc");
  EXPECT_HAS(m, "is not a file");
  m = parse_error(dated +
                      "[forcing.wind]\nkind = \"gridded\"\nfile = \"storm.nc\"\n"
                      "u_variable = \"u10\"\n",
                  dir.path);
  EXPECT_HAS(m, "does not apply here: only with kind = \"netcdf\"");
  m = parse_error(dated + "[forcing.wind]\nkind = \"netcdf\"\n", dir.path);
  EXPECT_HAS(m, "file");
  EXPECT_HAS(m, "missing (required)");
}

// ---- counts and indices are checked integers, element counts are bounded (issue 10) ------------

std::string builder_case(std::string_view count) {
  return "[case]\nname = \"b\"\n[time]\ndt_s = 1.0\nt_end_s = 2.0\n[elements]\nsource = "
         "\"builder\"\nbuilder = \"hexagon-row\"\n[elements.params]\ncount = " +
         std::string(count) + "\n";
}

TEST(CaseConfigLimits, BuilderCountIsACheckedInteger) {
  // A testers' report: an unchecked lround cast built 2147483647 hexagons from -2147483649,
  // one from 4294967297, and accepted 1.5.
  const std::string allowed = "allowed: an integer in [1, 20000000]";
  for (const char* bad : {"-2147483649", "4294967297", "0", "-1", "20000001"}) {
    const std::string m = parse_error(builder_case(bad));
    EXPECT_HAS(m, "test.toml:10:");
    EXPECT_HAS(m, "key 'count'");
    EXPECT_HAS(m, std::string(bad) + " is out of range");
    EXPECT_HAS(m, allowed);
  }
  for (const char* bad : {"1.5", "2.0", "1e3", "nan", "inf"}) {
    const std::string m = parse_error(builder_case(bad));
    EXPECT_HAS(m, "key 'count'");
    EXPECT_HAS(m, "expected an integer");
    EXPECT_HAS(m, allowed);
  }
  EXPECT_EQ(parse(builder_case("20000000")).elements.builder_params.at("count"), 2e7);
  EXPECT_EQ(parse(builder_case("3")).elements.builder_params.at("count"), 3.0);
}

TEST(CaseConfigLimits, BuilderCalledFromCodeChecksTheCountToo) {
  for (const double bad : {1.5, -2147483649.0, 4294967297.0, 0.0, 2e7 + 1.0, std::nan(""),
                           std::numeric_limits<double>::infinity()}) {
    const std::string m = input_error_of([&] {
      (void)build_elements("hexagon-row", {{"count", bad}}, 6.371e6);
    });
    EXPECT_HAS(m, "builder hexagon-row: count = ");
    EXPECT_HAS(m, "allowed: an integer in [1, 20000000]");
  }
  EXPECT_EQ(build_elements("hexagon-row", {{"count", 3.0}}, 6.371e6).records.size(), 3u);
}

TEST(CaseConfigLimits, LatticeSizeIsBoundedBeforeBuilding) {
  std::string m = parse_error(minimal_with("[elements.lattice]\nrows = 20000001\n"));
  EXPECT_HAS(m, "key 'rows'");
  EXPECT_HAS(m, "20000001 is out of range");
  EXPECT_HAS(m, "allowed: an integer in [1, 20000000]");
  m = parse_error(minimal_with("[elements.lattice]\ncols = 2147483648\n"));
  EXPECT_HAS(m, "key 'cols'");
  EXPECT_HAS(m, "2147483648 is out of range");
  // Each factor allowed, the product not: refused when read, before anything is built.
  m = parse_error(minimal_with("[elements.lattice]\nrows = 5000\ncols = 5000\n"));
  EXPECT_HAS(m, "test.toml:");
  EXPECT_HAS(m, "[elements.lattice]");
  EXPECT_HAS(m, "rows x cols = 5000 x 5000 = 25000000 elements is too many");
  EXPECT_HAS(m, "allowed: at most 20000000 elements (rows x cols)");
  // At the limit the case reads (building it is the user's choice of a big case).
  const CaseConfig c = parse(minimal_with("[elements.lattice]\nrows = 4000\ncols = 5000\n"));
  EXPECT_EQ(c.elements.lattice.rows * c.elements.lattice.cols, 20000000);
  // The generator refuses an oversized spec given in code.
  HexLatticeSpec spec;
  spec.rows = 20000;
  spec.cols = 20000;
  m = input_error_of([&] { (void)hex_lattice(spec); });
  EXPECT_HAS(m, "hex lattice: rows x cols = 20000 x 20000 = 400000000 elements");
  EXPECT_HAS(m, "allowed: at most 20000000");
}

TEST(CaseConfigLimits, ElementsOutsideAGriddedForcingBoxAreRefusedBeforeTheRun) {
  const TempDir dir("coverage");
  {
    h5::File f = h5::File::create(dir.path / "wind.h5");
    f.write_dataset("lon_deg", std::vector<double>{-10.0, 10.0}, {2});
    f.write_dataset("lat_deg", std::vector<double>{60.0, 75.0}, {2});
    f.write_dataset("time_s", std::vector<double>{0.0}, {1});
    h5::write_fixed_string_attribute(f.write_dataset("u", std::vector<double>(4, 1.0), {1, 2, 2}),
                                     "units", "m s-1");
    h5::write_fixed_string_attribute(f.write_dataset("v", std::vector<double>(4, 0.0), {1, 2, 2}),
                                     "units", "m s-1");
  }
  const auto with_lattice_at = [&](double lat_deg) {
    return minimal_with(
        "[elements.lattice]\nrows = 2\ncols = 2\ncentre_lat_deg = " + std::to_string(lat_deg) +
        "\n[forcing.wind]\nkind = \"gridded\"\nfile = " + "\"wind.h5\"\n");
  };
  EXPECT_EQ(make_world_spec(parse(with_lattice_at(70.0), dir.path)).elements.size(), 4u);
  const std::string m =
      input_error_of([&] { (void)make_world_spec(parse(with_lattice_at(80.0), dir.path)); });
  EXPECT_HAS(m, "test.toml: [forcing]: element 0 (initial centroid): wind: point");
  EXPECT_HAS(m, "lies outside the forcing grid of '" + (dir.path / "wind.h5").string() + "'");
  EXPECT_HAS(m, "allowed: every free element inside each gridded forcing field's box");
  // Fixed elements sample no forcing, so a coast outside the box is fine.
  const std::string coast =
      with_lattice_at(80.0) + "[[elements.set]]\ngroup = 0\nkind = \"coast\"\n";
  EXPECT_EQ(make_world_spec(parse(coast, dir.path)).elements.size(), 4u);
}

// ---- spatial selectors of [[elements.set]] -----------------------------------------------------

namespace {

// Centroid longitude and latitude (degrees) of every element of a world spec, recomputed here
// from the attitude (local +z is the centroid, eq 38-40) with the plain atan2 formulas rather
// than the selector's own code.
std::vector<std::array<double, 2>> centroids_deg(const model::WorldSpec& spec) {
  std::vector<std::array<double, 2>> out;
  for (const model::Element& e : spec.elements) {
    const Vec3 c = e.attitude0 * Vec3::UnitZ();
    out.push_back({std::atan2(c.y(), c.x()) * 180.0 / std::numbers::pi,
                   std::atan2(c.z(), std::hypot(c.x(), c.y())) * 180.0 / std::numbers::pi});
  }
  return out;
}

// The indices of the elements a case's sets made coast elements.
std::vector<int> coast_indices(const model::WorldSpec& spec) {
  std::vector<int> out;
  for (std::size_t e = 0; e < spec.elements.size(); ++e) {
    if (spec.elements[e].kind == model::ElementKind::coast) out.push_back(static_cast<int>(e));
  }
  return out;
}

std::string lattice_at(double lon_deg, std::string_view sets) {
  return minimal_with("[elements.lattice]\nrows = 6\ncols = 8\nside_m = 5000.0\ncentre_lon_deg = " +
                      std::to_string(lon_deg) + "\ncentre_lat_deg = 72.0\n" + std::string(sets));
}

}  // namespace

TEST(ElementSetSelectors, LatitudeRangeAndKindSelectByCentroid) {
  // The lattice spans about 72 +/- 0.2 N; the northern half becomes coast, then of_kind picks
  // only the remaining ice for a second change.
  const CaseConfig c = parse(lattice_at(-170.0, R"([[elements.set]]
lat_range_deg = [72.0, 90.0]
kind = "coast"
[[elements.set]]
of_kind = "ice"
new_group = 3
)"));
  const model::WorldSpec spec = make_world_spec(c);
  const auto ll = centroids_deg(spec);
  std::vector<int> expected;
  for (std::size_t e = 0; e < ll.size(); ++e) {
    if (ll[e][1] >= 72.0) expected.push_back(static_cast<int>(e));
  }
  ASSERT_GT(expected.size(), 0u);
  ASSERT_LT(expected.size(), ll.size());
  EXPECT_EQ(coast_indices(spec), expected);
  for (std::size_t e = 0; e < ll.size(); ++e) {
    EXPECT_EQ(spec.elements[e].group, ll[e][1] >= 72.0 ? 0 : 3) << "element " << e;
  }
}

TEST(ElementSetSelectors, LongitudeRangeRunsEastAndCrossesTheAntimeridian) {
  // A lattice centred on 180: [180, 190] is its eastern half (longitudes -180 to -170), and
  // [170, -170] (east from 170 across 180) is all of it.
  const CaseConfig east = parse(
      lattice_at(180.0, "[[elements.set]]\nlon_range_deg = [180.0, 190.0]\nkind = \"coast\"\n"));
  const model::WorldSpec spec = make_world_spec(east);
  const auto ll = centroids_deg(spec);
  std::vector<int> expected;
  for (std::size_t e = 0; e < ll.size(); ++e) {
    if (ll[e][0] < 0.0) expected.push_back(static_cast<int>(e));
  }
  ASSERT_GT(expected.size(), 0u);
  ASSERT_LT(expected.size(), ll.size());
  EXPECT_EQ(coast_indices(spec), expected);

  const CaseConfig all = parse(
      lattice_at(180.0, "[[elements.set]]\nlon_range_deg = [170.0, -170.0]\nkind = \"coast\"\n"));
  EXPECT_EQ(coast_indices(make_world_spec(all)).size(), ll.size());
}

TEST(ElementSetSelectors, PolygonWithMeridianSidesSelectsTheElementsBetweenThem) {
  // Meridians are great circles, so a ring with sides along -170 and -160 E (and its other
  // sides far from the lattice) selects exactly the elements east of -170.
  const CaseConfig c = parse(lattice_at(-170.0, R"([[elements.set]]
lonlat_polygon_deg = [[-170.0, 60.0], [-160.0, 60.0], [-160.0, 80.0], [-170.0, 80.0], [-170.0, 60.0]]
kind = "coast"
)"));
  const model::WorldSpec spec = make_world_spec(c);
  const auto ll = centroids_deg(spec);
  std::vector<int> expected;
  for (std::size_t e = 0; e < ll.size(); ++e) {
    if (ll[e][0] > -170.0) expected.push_back(static_cast<int>(e));
  }
  ASSERT_GT(expected.size(), 0u);
  ASSERT_LT(expected.size(), ll.size());
  EXPECT_EQ(coast_indices(spec), expected);
}

TEST(ElementSetSelectors, BadSelectorsAreRefusedWithTheirKey) {
  std::string m = parse_error(
      minimal_with("[[elements.set]]\nelements = [0]\nof_kind = \"ice\"\nkind = \"coast\"\n"));
  EXPECT_HAS(m, "key 'of_kind': given together with 'elements'");
  m = parse_error(minimal_with("[[elements.set]]\nlat_range_deg = [80.0, 70.0]\nbond = false\n"));
  EXPECT_HAS(m, "key 'lat_range_deg': south is north of north");
  m = parse_error(minimal_with("[[elements.set]]\nlon_range_deg = [-200.0, 0.0]\nbond = false\n"));
  EXPECT_HAS(m, "key 'lon_range_deg': -200 is out of range");
  m =
      parse_error(minimal_with("[[elements.set]]\nlonlat_polygon_deg = [[0.0, 0.0], [1.0, 0.0], "
                               "[1.0, 1.0]]\nbond = false\n"));
  EXPECT_HAS(m, "key 'lonlat_polygon_deg': has 3 points");
  m =
      parse_error(minimal_with("[[elements.set]]\nlonlat_polygon_deg = [[0.0, 0.0], [1.0, 0.0], "
                               "[1.0, 1.0], [0.0, 1.0]]\nbond = false\n"));
  EXPECT_HAS(m, "is not closed");
  // Three points 120 degrees apart on the equator: no hemisphere holds the ring.
  const CaseConfig wide = parse(lattice_at(-170.0, R"([[elements.set]]
lonlat_polygon_deg = [[0.0, 0.0], [120.0, 0.0], [240.0, 0.0], [0.0, 0.0]]
bond = false
)"));
  EXPECT_HAS(input_error_of([&] { make_world_spec(wide); }), "is not within one hemisphere");
  const CaseConfig none =
      parse(lattice_at(-170.0, "[[elements.set]]\nlat_range_deg = [80.0, 90.0]\nbond = false\n"));
  EXPECT_HAS(input_error_of([&] { make_world_spec(none); }),
             "[[elements.set]] 0: selects no element");
}

}  // namespace
}  // namespace qusi::cases
