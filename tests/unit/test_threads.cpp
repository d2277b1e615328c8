// Threads and the one-evaluation step (DESIGN.md "Parallelism and determinism"): a run gives
// bitwise the same output at any thread count; the contact wrenches after_step keeps are bitwise
// those a fresh evaluation gives; the text's scheme evaluates each contact once per step.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "cases/lattice.hpp"
#include "core/model/parallel.hpp"
#include "core/model/world.hpp"
#include "core/model/world_dynamics.hpp"
#include "integrators/driver.hpp"
#include "integrators/registry.hpp"
#include "tests/support/cli.hpp"
#include "tests/support/h5_contents.hpp"

namespace qusi {
namespace {

namespace fs = std::filesystem;

// A 28 x 28 weakly bonded sheet against a coast column in a wind from the west-south-west:
// bonds fail in compression, shear and tension within the first minute, failed pairs collide
// and weaken (eq 36), the wall adds fixed-element contacts. 784 bodies and about 2,300 bonds:
// several chunks of bodies, bonds and collision candidates (core/model/parallel.hpp), so the
// threads really share the loops.
constexpr const char* kWallCase = R"(
[case]
name = "threads-wall"
[time]
dt_s = 0.25
t_end_s = 40.0
integrator = "text-euler"
[output]
interval_s = 10.0
energy_interval_s = 2.0
[elements]
source = "lattice"
[elements.lattice]
rows = 28
cols = 28
side_m = 1000.0
centre_lon_deg = -170.0
centre_lat_deg = 72.0
perturbation = 0.1
seed = 11
[[elements.set]]
elements = [27, 55, 83, 111, 139, 167, 195, 223, 251, 279, 307, 335, 363, 391]
kind = "coast"
[bond]
tensile_strength_Pa = -2.0e3
compressive_strength_Pa = 1.0e4
failure_rate_per_s = 0.5
[collision]
friction_coefficient = 0.5
[forcing.wind]
kind = "uniform"
east = 30.0
north = 10.0
)";

using testing::read_datasets;
using Dataset = testing::RawValue;

class ThreadsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("qusi-threads-test-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    std::ofstream(dir_ / "wall.toml") << kWallCase;
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// The acceptance test of issue 14: every dataset of the output, bit for bit, at 1, 2 and 3
// threads. It catches any sum whose order follows the schedule (an OpenMP reduction, an atomic
// add, a chunk size taken from the thread count) and any race on a shared scratch buffer.
TEST_F(ThreadsTest, EveryOutputDatasetIsBitwiseTheSameAtOneTwoAndThreeThreads) {
  std::map<int, std::map<std::string, Dataset>> runs;
  for (const int threads : {1, 2, 3}) {
    const fs::path out = dir_ / ("t" + std::to_string(threads) + ".h5");
    const testing::CliRun r =
        testing::run_qusi("run '" + (dir_ / "wall.toml").string() + "' --quiet --out '" +
                          out.string() + "' --threads " + std::to_string(threads));
    ASSERT_EQ(r.code, 0) << r.err;
    runs[threads] = read_datasets(out);
  }
  const auto& ref = runs[1];
  ASSERT_GT(ref.size(), 20u) << "the output has frames, energy rows, contacts and events";
  // The run must exercise what threads could break: failures, collisions, several chunks.
  ASSERT_TRUE(ref.count("events/t_s"));
  EXPECT_GT(ref.at("events/t_s").bytes.size() / sizeof(double), 50u) << "bonds must fail";
  for (const int threads : {2, 3}) {
    const auto& other = runs[threads];
    ASSERT_EQ(other.size(), ref.size()) << threads << " threads";
    for (const auto& [name, ds] : ref) {
      ASSERT_TRUE(other.count(name)) << name << " missing at " << threads << " threads";
      const Dataset& o = other.at(name);
      EXPECT_EQ(o.type, ds.type) << name;
      ASSERT_EQ(o.bytes.size(), ds.bytes.size()) << name << " at " << threads << " threads";
      EXPECT_EQ(std::memcmp(o.bytes.data(), ds.bytes.data(), ds.bytes.size()), 0)
          << name << " differs at " << threads << " threads";
    }
  }
}

TEST_F(ThreadsTest, TheThreadCountIsRecordedAndABadOneIsRefused) {
  const fs::path out = dir_ / "two.h5";
  const testing::CliRun r =
      testing::run_qusi("run '" + (dir_ / "wall.toml").string() + "' --quiet --t-end 1 --out '" +
                        out.string() + "' --threads 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const hid_t f = H5Fopen(out.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t a = H5Aopen(f, "threads", H5P_DEFAULT);
  ASSERT_GE(a, 0) << "the root attribute threads";
  long long threads = 0;
  H5Aread(a, H5T_NATIVE_LLONG, &threads);
  H5Aclose(a);
  H5Fclose(f);
  EXPECT_EQ(threads, 2);
  const testing::CliRun bad =
      testing::run_qusi("run '" + (dir_ / "wall.toml").string() + "' --quiet --out '" +
                        (dir_ / "bad.h5").string() + "' --threads 0");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.err.find("--threads"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir_ / "bad.h5"));
}

// A hexagon sheet, some bonds weakened so they fail, under wind: the pieces the memo must
// handle (bonds whose durability changes, failures, collisions that start).
model::WorldSpec breaking_sheet(int n_side) {
  cases::HexLatticeSpec ls;
  ls.rows = ls.cols = n_side;
  ls.side_m = 1000.0;
  ls.centre_lon_deg = -170.0;
  ls.centre_lat_deg = 72.0;
  ls.perturbation = 0.1;
  ls.seed = 5;
  model::WorldSpec ws;
  ws.elements = model::make_elements(cases::hex_lattice(ls), ws.params.planet.radius_m);
  for (int e = 0; e < n_side; ++e) ws.elements[e * n_side].kind = model::ElementKind::coast;
  ws.params.bond.strength.tensile_Pa = -2.0e3;
  ws.params.bond.strength.compressive_Pa = 1.0e4;
  ws.params.bond.strength.failure_rate_per_s = 0.5;
  ws.params.collision.friction_coefficient = 0.5;
  model::FieldConfig wind;
  wind.label = "wind";
  wind.uniform = {-30.0, 10.0};
  ws.forcing.wind = model::make_forcing_field(wind);
  ws.nominal_dt_s = 0.25;
  return ws;
}

// The wrenches after_step keeps are bitwise what a fresh evaluation of the updated contacts
// gives at that state: a second dynamics on the same world, which has kept nothing, computes
// the same right-hand side, step after step, through durability changes and failures. Catches
// a slot kept from before the update (a stale durability or collision state), a list whose
// shape changed without its slots being rebuilt, and any difference between the two paths.
TEST(OneEvaluationStep, KeptContactWrenchesAreBitwiseAFreshEvaluation) {
  model::World world(breaking_sheet(20));
  model::WorldDynamics dyn(world);
  model::Vector y = world.initial_state();
  auto stepper = integrators::make_stepper("text-euler");
  const double dt = 0.25;
  double t = 0.0;
  int failures = 0, checked = 0;
  model::Vector f1, f2;
  for (int n = 0; n < 200; ++n) {
    stepper->step(dyn, y, t, dt);
    t += dt;
    const model::StepReport rep = dyn.after_step(t, y, dt, false);
    failures += rep.bonds_failed;
    if (rep.topology_changed) stepper->reset();
    if (n % 8 != 0) continue;
    const std::uint32_t groups = model::kAllGroups & ~model::kCoriolis & ~model::kKinematics;
    dyn.rhs(t, y, f1, groups);
    model::WorldDynamics fresh(world);
    fresh.rhs(t, y, f2, groups);
    ASSERT_EQ(f1.size(), f2.size());
    ASSERT_EQ(std::memcmp(f1.data(), f2.data(), sizeof(double) * f1.size()), 0)
        << "step " << n << ": the kept wrenches differ from a fresh evaluation";
    const model::EnergySnapshot e1 = dyn.energies(t, y);
    const model::EnergySnapshot e2 = fresh.energies(t, y);
    EXPECT_EQ(e1.bond_J, e2.bond_J) << "step " << n;
    EXPECT_EQ(e1.collision_J, e2.collision_J) << "step " << n;
    ++checked;
  }
  EXPECT_GT(failures, 20) << "the sheet must break for the test to mean anything";
  EXPECT_EQ(checked, 25);
}

// Sect. 2.1's algorithm evaluates each contact once per step (steps 6-9), and so does the text's
// scheme here: the right-hand side at the state after_step left reuses its evaluation. Counted on
// a sheet where nothing fails or changes (a light wind, strong bonds), so every step costs
// exactly one evaluation of every bond and candidate, the candidate refresh apart.
TEST(OneEvaluationStep, TheTextSchemeEvaluatesEachContactOncePerStep) {
  model::WorldSpec spec = breaking_sheet(12);
  spec.params.bond.strength = {};
  // The second column bonds to nothing, so its pairs are collision candidates.
  spec.bondable.assign(spec.elements.size(), 1);
  for (int e = 0; e < 12; ++e) spec.bondable[static_cast<std::size_t>(e * 12 + 1)] = 0;
  model::FieldConfig wind;
  wind.label = "wind";
  wind.uniform = {2.0, 0.0};
  spec.forcing.wind = model::make_forcing_field(wind);
  model::World world(spec);
  model::WorldDynamics dyn(world);
  model::Vector y = world.initial_state();
  auto stepper = integrators::make_stepper("text-euler");
  const double dt = 0.25;
  const auto contacts = static_cast<std::int64_t>(world.bonds().size() + world.collisions().size());
  ASSERT_GT(world.collisions().size(), 0u) << "the unbonded column gives collision candidates";
  dyn.after_step(0.0, y, dt, false);  // as the run starts: the contacts at the initial state
  const std::int64_t before = dyn.contact_evaluations();
  double t = 0.0;
  for (int n = 0; n < 20; ++n) {
    stepper->step(dyn, y, t, dt);
    t += dt;
    const model::StepReport rep = dyn.after_step(t, y, dt, false);
    ASSERT_FALSE(rep.topology_changed) << "step " << n;
  }
  EXPECT_EQ(dyn.contact_evaluations() - before, 20 * contacts);
}

}  // namespace
}  // namespace qusi
