// End-to-end runs through the runner that `qusi run` uses: HDF5 output, bitwise restart with
// failing bonds and collision memory, refusal of bad input before anything is written, and a
// fault that stops the run with the last good frame saved.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string_view>

#include "app/runner.hpp"
#include "cases/case_config.hpp"
#include "cases/case_library.hpp"
#include "core/model/errors.hpp"
#include "core/model/h5.hpp"
#include "core/model/run_output.hpp"
#include "tests/support/cli.hpp"
#include "tests/support/errors.hpp"

namespace qusi::app {
namespace {

namespace fs = std::filesystem;

// A 6 x 6 bonded sheet in a strong wind with weak bonds: bonds fail in tension and in shear
// during the run, failed pairs collide, so the restart must carry bonds, durability and memory.
constexpr const char* kCase = R"(
[case]
name = "restart-check"
[time]
dt_s = 0.2
t_end_s = 40.0
[output]
interval_s = 4.0
energy_interval_s = 1.0
[elements]
source = "lattice"
[elements.lattice]
rows = 6
cols = 6
side_m = 1000.0
centre_lon_deg = -170.0
centre_lat_deg = 72.0
perturbation = 0.1
seed = 3
[[elements.set]]
elements = [0, 1, 2, 3, 4, 5]
motion = "fixed"
[bond]
tensile_strength_Pa = -3.0e3
compressive_strength_Pa = 2.0e4
failure_rate_per_s = 0.5
[forcing.wind]
kind = "uniform"
east = 5.0
north = -40.0
)";

class RunTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("qusi-run-test-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  cases::CaseConfig config() const {
    return cases::parse_case_file(kCase, "restart-check.toml", dir_);
  }
  fs::path dir_;
};

std::vector<double> read_all(const fs::path& f, const char* path) {
  return model::h5::File::open_read_only(f).read<double>(path).values;
}

TEST_F(RunTest, RestartFromAFrameIsBitwiseIdentical) {
  RunOptions full;
  full.output = dir_ / "full.h5";
  const RunSummary s = run_case(config(), full);
  ASSERT_GT(s.bonds_initial, s.bonds_final) << "the case must break bonds to test their restart";
  // Frames every 4 s: restart from t = 12 s, before some of the failures.
  fs::copy_file(dir_ / "full.h5", dir_ / "part.h5");
  RunOptions cont;
  cont.restart = dir_ / "part.h5";
  cont.restart_frame = 3;
  run_case(config(), cont);
  for (const char* ds :
       {"frames/t_s", "frames/y", "frames/damage_loss_J", "energy/total_J", "energy/total_raw_J",
        "energy/residual_J", "contacts/energy_J", "contacts/durability", "events/t_s"}) {
    const auto a = read_all(dir_ / "full.h5", ds);
    const auto b = read_all(dir_ / "part.h5", ds);
    ASSERT_EQ(a.size(), b.size()) << ds;
    for (std::size_t k = 0; k < a.size(); ++k) {
      ASSERT_EQ(a[k], b[k]) << ds << " differs at " << k;  // bit for bit, not approximately
    }
  }
  const auto events = read_all(dir_ / "full.h5", "events/t_s");
  ASSERT_FALSE(events.empty());
  EXPECT_GT(events.back(), 12.0) << "some failures must happen after the restart frame";
}

// The energy rows hold the stepper's synchronised state (docs/output-format.md, format 4) and the
// raw total beside it: on the bonded pair with text-euler the raw total swings by 8.2 % of itself,
// the synchronised one by 1.0 % (verification/test_synchronised_energy.cpp derives it); for a
// stepper without staggered velocities the two columns are the same numbers. A format 3 file
// still reads, its total_J as the raw total, and is refused as a restart point.
TEST_F(RunTest, EnergyRowsAreSynchronisedAndKeepTheRawTotal) {
  const std::optional<cases::CaseConfig> bond = cases::find_case("verify-bond-oscillation");
  ASSERT_TRUE(bond);
  const auto max_rel_drift = [](const std::vector<double>& e) {
    double m = 0.0;
    for (double v : e) m = std::max(m, std::abs(v - e.front()) / std::abs(e.front()));
    return m;
  };
  for (const char* integrator : {"text-euler", "lie-rk4"}) {
    SCOPED_TRACE(integrator);
    RunOptions o;
    o.integrator = integrator;
    o.output = dir_ / (std::string(integrator) + ".h5");
    run_case(*bond, o);
    const auto sync = read_all(*o.output, "energy/total_J");
    const auto raw = read_all(*o.output, "energy/total_raw_J");
    ASSERT_EQ(sync.size(), raw.size());
    ASSERT_GT(sync.size(), 100u);
    if (std::string_view(integrator) == "lie-rk4") {
      EXPECT_EQ(sync, raw);
      continue;
    }
    // Measured 1.008e-2 and 8.18e-2 (every step is a row).
    EXPECT_LT(max_rel_drift(sync), 1.1e-2);
    EXPECT_GT(max_rel_drift(raw), 5e-2);
    const model::EnergySeries es = model::read_energy(*o.output);
    EXPECT_EQ(es.format_version, 5);
    ASSERT_EQ(es.columns.at(4), "total_J");
    ASSERT_EQ(es.columns.at(9), "total_raw_J");
    EXPECT_EQ(es.rows.back()[9], raw.back());
  }
  // The same file as format 3 wrote it: no total_raw_J, version 3.
  const fs::path v3 = dir_ / "v3.h5";
  fs::copy_file(dir_ / "text-euler.h5", v3);
  const std::string cmd =
      "/usr/bin/python3 -c \"import h5py, sys; f = h5py.File(sys.argv[1], 'r+'); "
      "del f['energy/total_raw_J']; f.attrs['format_version'] = 3\" '" +
      v3.string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const model::EnergySeries es = model::read_energy(v3);
  EXPECT_EQ(es.format_version, 3);
  ASSERT_EQ(es.columns.at(9), "total_raw_J");
  for (const auto& row : es.rows) ASSERT_EQ(row[9], row[4]);
  RunOptions cont;
  cont.integrator = "text-euler";
  cont.restart = v3;
  cont.restart_frame = 1;
  const std::string msg = qusi::testing::input_error_of([&] { run_case(*bond, cont); });
  EXPECT_NE(msg.find("format_version 3"), std::string::npos) << msg;
}

// Corrupt restart data is bad input naming the dataset, never a crash or an exit 1. Each edit
// is one the restart fuzzer (tests/fuzz/fuzz_restart_file.cpp) or the testers' mutants made:
// int64 offsets that overflow a subtraction, a side index of 1e8, a negative side, a bond
// between an element and itself, and a row start past the end of its series.
TEST_F(RunTest, CorruptRestartDataIsRefusedNamingTheDataset) {
  RunOptions full;
  full.output = dir_ / "full.h5";
  run_case(config(), full);
  const struct {
    const char* edit;
    const char* dataset;
  } cases[] = {
      {"f['elements/vertex_offset'][1] = -2**62; f['elements/vertex_offset'][2] = 2**62",
       "elements/vertex_offset"},
      {"f['restart/bonds'][-1, 2] = 10**8", "restart/bonds"},
      {"f['restart/bonds'][-1, 3] = -7", "restart/bonds"},
      {"f['restart/bonds'][-1, 1] = f['restart/bonds'][-1, 0]", "restart/bonds"},
      {"f['restart/bond_start'][-1] = 4300000000", "restart/bond_start"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.edit);
    const fs::path bad = dir_ / "bad.h5";
    fs::remove(bad);
    fs::copy_file(dir_ / "full.h5", bad);
    const std::string cmd =
        std::string("/usr/bin/python3 -c \"import h5py, sys; f = h5py.File(sys.argv[1], 'r+'); ") +
        c.edit + "\" '" + bad.string() + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    RunOptions cont;
    cont.restart = bad;
    const std::string msg = qusi::testing::input_error_of([&] { run_case(config(), cont); });
    EXPECT_NE(msg.find(c.dataset), std::string::npos) << msg;
    EXPECT_NE(msg.find("allowed"), std::string::npos) << msg;
  }
}

// A writer killed during frame k+1 can leave some of that frame's rows visible, and its start
// rows too, beside the complete frame k: HDF5 orders the flushes of one dataset's metadata, not
// those of different datasets. The restart point of frame k must be its own rows all the same:
// the per-frame counts (format 5) bound each block. Caught: ending frame k's block at the end of
// the data (the rows of frame k+1 taken in) or at a start row the reader did not count.
TEST_F(RunTest, RowsOfAnIncompleteNextFrameAreNotTakenIntoTheLastCompleteOne) {
  RunOptions full;
  full.output = dir_ / "full.h5";
  full.integrator = "ab3";  // a stepper with history: a stepper-state block to bound
  run_case(config(), full);
  const model::RestartPoint want = model::read_restart(*full.output);
  ASSERT_FALSE(want.bonds.empty());
  ASSERT_FALSE(want.memory.empty());
  ASSERT_FALSE(want.stepper_state.empty());
  for (const bool next_starts : {false, true}) {
    SCOPED_TRACE(next_starts ? "the next frame's starts visible" : "its rows only");
    const fs::path leaky = dir_ / "leaky.h5";
    fs::remove(leaky);
    fs::copy_file(*full.output, leaky);
    {
      model::h5::File f = model::h5::File::open_read_write(leaky);
      // The last frame's rows once more, as the next frame would append them (no count, no
      // commit record: the frame is incomplete), and with next_starts its start row as well.
      const auto again = [&](const char* start, std::vector<const char*> data) {
        model::h5::Dataset s = f.open_dataset(start);
        const auto from =
            static_cast<std::size_t>(s.read_rows<std::int64_t>(s.rows() - 1, s.rows()).values[0]);
        const auto end = static_cast<std::int64_t>(f.open_dataset(data[0]).rows());
        for (const char* name : data) {
          model::h5::Dataset d = f.open_dataset(name);
          const std::size_t rows = d.rows();
          const std::string_view n(name);
          if (n == "restart/memory_from_bond") {
            d.append(std::span<const std::uint8_t>(d.read_rows<std::uint8_t>(from, rows).values));
          } else if (n == "restart/bonds" || n == "restart/memory_pair") {
            d.append(std::span<const std::int64_t>(d.read_rows<std::int64_t>(from, rows).values));
          } else {
            d.append(std::span<const double>(d.read_rows<double>(from, rows).values));
          }
        }
        if (next_starts) s.append(std::span<const std::int64_t>(&end, 1));
      };
      again("restart/bond_start", {"restart/bonds", "restart/bond_durability"});
      again("restart/memory_start",
            {"restart/memory_pair", "restart/memory_state", "restart/memory_from_bond"});
      again("restart/stepper_start", {"restart/stepper"});
      f.close();
    }
    const model::RestartPoint got = model::read_restart(leaky);
    EXPECT_EQ(got.frame, want.frame);
    ASSERT_EQ(got.bonds.size(), want.bonds.size());
    ASSERT_EQ(got.memory.size(), want.memory.size());
    EXPECT_EQ(got.stepper_state, want.stepper_state);
    for (std::size_t b = 0; b < want.bonds.size(); ++b) {
      EXPECT_EQ(got.bonds[b].i, want.bonds[b].i);
      EXPECT_EQ(got.bonds[b].j, want.bonds[b].j);
      EXPECT_EQ(got.bonds[b].durability, want.bonds[b].durability);
    }
  }
}

TEST_F(RunTest, ExistingOutputIsNeverOverwritten) {
  RunOptions o;
  o.output = dir_ / "out.h5";
  { std::ofstream(dir_ / "out.h5") << "precious"; }
  EXPECT_THROW(run_case(config(), o), InputError);
  std::ifstream in(dir_ / "out.h5");
  std::string text;
  in >> text;
  EXPECT_EQ(text, "precious");
  o.overwrite = true;
  EXPECT_NO_THROW(run_case(config(), o));
}

// /elements carries each element's mass and polar moment (the dynamics' spin_inertia), with units
// and long names, and /params records the stepper's defaulted options. The square of side a =
// 1 km, thickness h = 2 m and density ρ = 900 kg/m³ at (0°, 0°) is laid out as the inverse
// gnomonic image of the square in the tangent plane, so its outline is that square again:
// m = ρ h a², I = m a²/6.
TEST_F(RunTest, ElementsHoldMassAndPolarMomentOfASquare) {
  const double a = 1000.0, h = 2.0, rho = 900.0, radius = 6.371e6;
  const double rad_to_deg = 180.0 / 3.14159265358979323846;
  std::ostringstream vertices;
  vertices.precision(17);
  const double corners[4][2] = {{0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}, {-0.5, -0.5}};
  for (const auto& c : corners) {
    // Inverse gnomonic projection at (0, 0): x = R tan λ, y = R tan φ / cos λ.
    const double lon = std::atan(c[0] * a / radius);
    const double lat = std::atan(c[1] * a * std::cos(lon) / radius);
    vertices << (vertices.tellp() > 0 ? ", " : "") << "[" << lon * rad_to_deg << ", "
             << lat * rad_to_deg << "]";
  }
  std::ofstream(dir_ / "square.toml")
      << "format = \"qusi-elements\"\nversion = 1\n[[element]]\nkind = \"ice\"\nthickness_m = " << h
      << "\ndensity_kg_m3 = " << rho << "\nvertices_lonlat_deg = [" << vertices.str() << "]\n";
  const cases::CaseConfig c = cases::parse_case_file(
      "[case]\nname = \"square\"\n[time]\ndt_s = 60.0\nt_end_s = 60.0\n[elements]\n"
      "source = \"file\"\nfile = \"square.toml\"\n",
      "square-case.toml", dir_);
  RunOptions o;
  o.output = dir_ / "square.h5";
  run_case(c, o);
  const auto f = model::h5::File::open_read_only(dir_ / "square.h5");
  const double m = rho * h * a * a, inertia = m * a * a / 6.0;
  // Rounding of lon/lat positions on the sphere: R ε / a ~ 1e-12 relative per coordinate.
  const double tol = 1e-9;
  const std::vector<double> mass = f.read<double>("elements/mass_kg").values;
  const std::vector<double> spin = f.read<double>("elements/spin_inertia_kg_m2").values;
  ASSERT_EQ(mass.size(), 1u);
  ASSERT_EQ(spin.size(), 1u);
  EXPECT_NEAR(mass[0] / m, 1.0, tol);
  EXPECT_NEAR(spin[0] / inertia, 1.0, tol);
  EXPECT_EQ(f.open_dataset("elements/mass_kg").read_attribute<std::string>("units"), "kg");
  EXPECT_EQ(f.open_dataset("elements/spin_inertia_kg_m2").read_attribute<std::string>("units"),
            "kg m2");
  EXPECT_FALSE(f.open_dataset("elements/spin_inertia_kg_m2")
                   .read_attribute<std::string>("long_name")
                   .empty());
  // The default text-euler records its gyroscopic treatment.
  EXPECT_EQ(
      f.open_group("params").read_attribute<std::string>("time.integrator_options.gyroscopic"),
      "exact");
}

TEST_F(RunTest, TooLargeTimeStepIsRefusedWithTheEstimateAndNothingIsWritten) {
  RunOptions o;
  o.output = dir_ / "big-dt.h5";
  o.dt_s = 5.0;
  try {
    run_case(config(), o);
    FAIL() << "dt above the stiffness limit was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("stiffness limit"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--force-dt"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ / "big-dt.h5"));
}

// For an adaptive stepper dt only caps the steps it chooses: no cap at all (dt = t_end) is
// admitted without --force-dt, and the run ends on t_end.
TEST_F(RunTest, AdaptiveStepperRunsWithNoCapAboveTheStiffnessLimit) {
  RunOptions o;
  o.output = dir_ / "adaptive.h5";
  o.integrator = "arkode-erk-adaptive";
  o.t_end_s = 8.0;
  o.dt_s = 8.0;  // 40x the case's dt, above the stiffness limit (the test above refuses 5 s)
  const RunSummary s = run_case(config(), o);
  EXPECT_GT(s.dt_limit_s, 0.0);
  EXPECT_LT(s.dt_limit_s, *o.dt_s);
  EXPECT_EQ(s.t_end_s, 8.0);
  EXPECT_GT(s.steps, 1);
  const auto t = read_all(dir_ / "adaptive.h5", "frames/t_s");
  ASSERT_FALSE(t.empty());
  EXPECT_EQ(t.back(), 8.0);
}

TEST_F(RunTest, UnstableRunStopsWithTheLastGoodFrameSaved) {
  RunOptions o;
  o.output = dir_ / "unstable.h5";
  o.dt_s = 20.0;  // ~30x the stiffness limit: the text's scheme blows up within a few steps
  o.t_end_s = 4000.0;
  o.force_dt = true;
  EXPECT_THROW(run_case(config(), o), RunFault);
  // The file opens and its last frame is finite.
  const auto y = read_all(dir_ / "unstable.h5", "frames/y");
  ASSERT_FALSE(y.empty());
  for (double v : y) ASSERT_TRUE(std::isfinite(v));
  const auto t = read_all(dir_ / "unstable.h5", "frames/t_s");
  EXPECT_GT(t.back(), 0.0);
}

// A small ice square thrown at 1980 m/s (no drag) into a coast square 11 km tall: after step 1 it
// is 0.9 km short of the coast square, after step 2 entirely inside it, which after_step finds
// (collision.containment = "stop"). The stop frame must be the state of step 2 under step 2's
// number and time; it used to carry step 2's state under step 1's, with the collisions updated
// and the bonds not.
TEST_F(RunTest, ContainmentStopsWithTheWholeStateOfTheStepThatFoundIt) {
  std::ofstream(dir_ / "pair.toml") << R"(format = "qusi-elements"
version = 1
[[element]]
kind = "ice"
vertices_lonlat_deg = [[0.2, 79.99], [0.21, 79.99], [0.21, 80.01], [0.2, 80.01]]
velocity_en_m_s = [-1980.0, 0.0]
bond = false
[[element]]
kind = "coast"
vertices_lonlat_deg = [[-0.05, 79.95], [0.05, 79.95], [0.05, 80.05], [-0.05, 80.05]]
bond = false
)";
  const std::string text = R"(
[case]
name = "containment"
[time]
dt_s = 1.0
t_end_s = 10.0
force_dt = true
[output]
interval_s = 100.0
[elements]
source = "file"
file = "pair.toml"
[model]
coriolis = false
[drag]
air_drag_coefficient = 0.0
water_drag_coefficient = 0.0
)";
  RunOptions o;
  o.output = dir_ / "contained.h5";
  try {
    run_case(cases::parse_case_file(text, "containment.toml", dir_), o);
    FAIL() << "the run did not stop";
  } catch (const RunFault& e) {
    EXPECT_NE(std::string(e.what()).find("entirely inside the other"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("t = 2 s"), std::string::npos) << e.what();
  }
  const model::h5::File f = model::h5::File::open_read_only(*o.output);
  EXPECT_EQ(f.read<std::int64_t>("frames/step").values, (std::vector<std::int64_t>{0, 2}));
  EXPECT_EQ(f.read<double>("frames/t_s").values, (std::vector<double>{0.0, 2.0}));
  EXPECT_EQ(f.read<std::uint8_t>("frames/kind").values, (std::vector<std::uint8_t>{0, 1}));
  // The saved state is step 2's: the square's centroid is inside the coast square (|lon| of a
  // few hundredths of a degree), not 0.1 degree east of it where step 1 left it.
  const auto lonlat = f.read<double>("frames/lonlat_deg").values;  // [2 frames, 2, 2]
  ASSERT_EQ(lonlat.size(), 8u);
  EXPECT_LT(std::abs(lonlat[4]), 0.02);
  EXPECT_NEAR(lonlat[5], 80.0, 0.01);
}

}  // namespace
}  // namespace qusi::app

namespace qusi::app {
namespace {

// The program end to end: exit codes of docs/cli.md, messages naming the file and key.
TEST(RunCli, BadCaseKeyExitsTwoNamingFileKeyAndSuggestion) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("qusi-run-cli-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto file = dir / "typo.toml";
  std::ofstream(file) << "[case]\nname = \"typo\"\n[time]\ndt_s = 0.1\nt_end_s = 1.0\n"
                         "integratr = \"text-euler\"\n[elements]\nsource = \"lattice\"\n";
  const auto r =
      testing::run_qusi("run '" + file.string() + "' --out '" + (dir / "o.h5").string() + "'");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("typo.toml"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("integratr"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("integrator"), std::string::npos) << r.err;  // the suggestion
  EXPECT_FALSE(std::filesystem::exists(dir / "o.h5"));
  std::filesystem::remove_all(dir);
}

TEST(RunCli, ShippedCaseRunsByNameAndUnknownIntegratorIsRefused) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("qusi-run-cli2-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto ok = testing::run_qusi("run verify-bond-oscillation --quiet --t-end 2 --out '" +
                                    (dir / "a.h5").string() + "'");
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "a.h5"));
  const auto bad = testing::run_qusi("run verify-bond-oscillation --integrator rk5 --out '" +
                                     (dir / "b.h5").string() + "'");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("lie-rk4"), std::string::npos) << bad.err;  // lists the allowed names
  EXPECT_FALSE(std::filesystem::exists(dir / "b.h5"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace qusi::app

namespace qusi::app {
namespace {

// The run checks of docs/cli.md "Run checks" (issue 11), end to end. A 6 x 7 field of separate
// hexagon floes (the last column coast) blown into the wall from rest for 120 s: with the default
// friction relaxation (tau = 4 dt) the run is sound but the text scheme's first-order energy
// error while the floes accelerate leaves a budget residual of a few percent of the largest term
// (measured 2.6 %), above the default 1 % tolerance; with tau = dt (the text's eq 21 literally)
// the five sticking contacts of one floe relax faster than the explicit step allows.
std::string small_wall_case(double cap_time_s) {
  std::string set = "[";
  for (int e = 0; e < 42; ++e) set += (e > 0 ? ", " : "") + std::to_string(e);
  return R"(
[case]
name = "small-wall"
[time]
dt_s = 0.25
t_end_s = 120.0
[output]
interval_s = 60.0
[elements]
source = "lattice"
[elements.lattice]
rows = 6
cols = 7
side_m = 1000.0
centre_lon_deg = -170.0
centre_lat_deg = 72.0
[[elements.set]]
elements = )" +
         set + R"(]
bond = false
[[elements.set]]
elements = [6, 13, 20, 27, 34, 41]
kind = "coast"
[forcing.wind]
kind = "uniform"
east = 10.0
[collision]
cap_time_s = )" +
         std::to_string(cap_time_s) + "\n";
}

class RunChecksCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("qusi-run-checks-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write_case(double cap_time_s) const {
    const fs::path p = dir_ / "small-wall.toml";
    std::ofstream(p) << small_wall_case(cap_time_s);
    return p.string();
  }
  fs::path dir_;
};

TEST_F(RunChecksCli, BudgetThatDoesNotCloseWarnsAndFailsOnlyWhenStrict) {
  const std::string c = write_case(0.0);
  const std::string out = (dir_ / "o.h5").string();
  const auto warn = testing::run_qusi("run '" + c + "' --out '" + out + "'");
  EXPECT_EQ(warn.code, 0) << warn.err;
  EXPECT_NE(warn.err.find("energy budget does not close"), std::string::npos) << warn.err;
  EXPECT_NE(warn.err.find("checks.budget_tolerance = 0.01"), std::string::npos) << warn.err;
  EXPECT_NE(warn.out.find("contacts: largest overlap"), std::string::npos) << warn.out;
  const auto strict = testing::run_qusi("run '" + c + "' --out '" + out + "' --overwrite --strict");
  EXPECT_EQ(strict.code, 4) << strict.err;
  EXPECT_NE(strict.err.find("energy budget does not close"), std::string::npos) << strict.err;
  // The output is complete all the same: the last frame is at t_end.
  const auto t = read_all(out, "frames/t_s");
  ASSERT_FALSE(t.empty());
  EXPECT_EQ(t.back(), 120.0);
  // A tolerance above the residual passes, strict or not.
  const auto loose = testing::run_qusi("run '" + c + "' --out '" + out +
                                       "' --overwrite --strict --budget-tolerance 0.2");
  EXPECT_EQ(loose.code, 0) << loose.err;
  EXPECT_EQ(loose.err.find("warning"), std::string::npos) << loose.err;
}

TEST_F(RunChecksCli, FrictionRelaxingFasterThanTheStepStopsAStrictRun) {
  const std::string c = write_case(0.25);
  const std::string out = (dir_ / "o.h5").string();
  const auto warn = testing::run_qusi("run '" + c + "' --out '" + out + "'");
  EXPECT_EQ(warn.code, 0) << warn.err;
  EXPECT_NE(warn.err.find("relaxing at 1/tau"), std::string::npos) << warn.err;
  const auto strict = testing::run_qusi("run '" + c + "' --out '" + out + "' --overwrite --strict");
  EXPECT_EQ(strict.code, 4) << strict.err;
  EXPECT_NE(strict.err.find("run stopped by a check"), std::string::npos) << strict.err;
  // Stopped at once (within the first seconds, where the floes first touch with friction), with
  // that state saved as a stop frame (kind 1) that a restart could continue from.
  const auto t = read_all(out, "frames/t_s");
  ASSERT_GE(t.size(), 2u);
  EXPECT_LT(t.back(), 10.0);
  const auto kind = model::h5::File::open_read_only(out).read<std::uint8_t>("frames/kind").values;
  EXPECT_EQ(kind.back(), 1);
}

}  // namespace
}  // namespace qusi::app
