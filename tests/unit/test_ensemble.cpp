// Ensembles (docs/ensembles.md) and the case overrides they are made of: the spec reader's error
// paths, the member order, the overrides (applied, errors naming them, the normal range checks),
// and the whole command: one member alone, then the ensemble under `mpirun -n 1` and `-n 2`,
// every member's run file bitwise the same in all three.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "app/ensemble.hpp"
#include "cases/case_config.hpp"
#include "tests/support/cli.hpp"
#include "tests/support/errors.hpp"
#include "tests/support/h5_contents.hpp"

#ifndef QUSI_SOURCE_DIR
#error "QUSI_SOURCE_DIR must be defined by tests/CMakeLists.txt"
#endif
#ifndef QUSI_MPIEXEC
#error "QUSI_MPIEXEC must be defined by tests/CMakeLists.txt (empty when MPI was not found)"
#endif

namespace qusi {
namespace {

namespace fs = std::filesystem;
namespace ens = app::ensemble;
using testing::input_error_of;

const fs::path kData = fs::path(QUSI_SOURCE_DIR) / "tests" / "data" / "ensemble";

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

#define EXPECT_HAS(text, part) \
  EXPECT_TRUE(contains(text, part)) << "missing '" << (part) << "' in: " << (text)

class EnsembleSpecTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("qusi-ensemble-spec-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    fs::copy_file(kData / "channel-case.toml", dir_ / "case.toml",
                  fs::copy_options::overwrite_existing);
    fs::copy_file(kData / "channel-mesh.toml", dir_ / "mesh.toml",
                  fs::copy_options::overwrite_existing);
    // The case names the shipped hex7 element file relative to its own folder.
    std::string text = testing::slurp(dir_ / "case.toml");
    const std::string rel = "../../../cases/elements/hex7.toml";
    text.replace(text.find(rel), rel.size(),
                 (fs::path(QUSI_SOURCE_DIR) / "cases/elements/hex7.toml").string());
    std::ofstream(dir_ / "case.toml") << text;
  }
  void TearDown() override { fs::remove_all(dir_); }

  ens::EnsembleSpec parse(const std::string& text) {
    return ens::parse_ensemble_spec(text, "ens.toml", dir_);
  }
  std::string error(const std::string& text) {
    return input_error_of([&] { parse(text); });
  }
  fs::path dir_;
};

constexpr const char* kHead = R"(format = "qusi-ensemble"
version = 1
[ensemble]
name = "t"
case = "case.toml"
)";

TEST_F(EnsembleSpecTest, AGoodSpecReadsEveryPart) {
  const ens::EnsembleSpec s = parse(std::string(kHead) + R"(combine = "zip"
set = { "time.t_end_s" = 30.0, forcing.wind.east = 2 }
[[vary]]
key = "bond.tensile_strength_Pa"
values = [-1.0e5, -3.0e5]
[[vary]]
key = "forcing.wind.north"
values = [-10.0, -20.0]
[mesh]
spec = "mesh.toml"
seeds = [4, 2]
)");
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.case_file, dir_ / "case.toml");
  EXPECT_EQ(s.combine, ens::Combine::zip);
  ASSERT_EQ(s.set.size(), 2u);
  EXPECT_EQ(s.set[0].first, "forcing.wind.east");  // toml++ orders a table's keys
  EXPECT_EQ(s.set[1], (std::pair<std::string, std::string>{"time.t_end_s", "30"}));
  ASSERT_EQ(s.vary.size(), 2u);
  EXPECT_EQ(s.vary[0].values, (std::vector<std::string>{"-1e+05", "-3e+05"}));
  ASSERT_TRUE(s.mesh);
  EXPECT_EQ(s.mesh->seeds, (std::vector<std::uint64_t>{4, 2}));
}

TEST_F(EnsembleSpecTest, EveryErrorNamesTheFileLineTableAndKey) {
  // Top level.
  EXPECT_HAS(error("version = 1\n[ensemble]\nname = \"t\"\ncase = \"case.toml\"\n"),
             "ens.toml: top level: key 'format': missing (required)");
  EXPECT_HAS(error("format = \"qusi-mesh-spec\"\nversion = 1\n"),
             "ens.toml:1: top level: key 'format': \"qusi-mesh-spec\" is not an ensemble spec");
  EXPECT_HAS(error("format = \"qusi-ensemble\"\nversion = 2\n"),
             "ens.toml:2: top level: key 'version': 2 is not a version");
  EXPECT_HAS(error(std::string(kHead) + "[[vari]]\nkey = \"a\"\n"),
             "ens.toml:6: top level: key 'vari': unknown key; did you mean 'vary'?");
  EXPECT_HAS(error("format = \"qusi-ensemble\"\nversion = 1\n"), "[ensemble]: missing (required)");
  EXPECT_HAS(error("format = \"qusi-ensemble\"\nversion = 1\n[ensemble]\ncase = \"case.toml\"\n"),
             "ens.toml:3: [ensemble]: key 'name': missing (required)");
  EXPECT_HAS(error("format = \"qusi-ensemble\"\nversion = 1\n[ensemble]\nname = \"Big Name\"\n"
                   "case = \"case.toml\"\n"),
             "ens.toml:4: [ensemble]: key 'name': \"Big Name\" has a character other than");
  EXPECT_HAS(error("format = \"qusi-ensemble\"\nversion = 1\n[ensemble]\nname = \"t\"\n"
                   "case = \"nope.toml\"\n"),
             "ens.toml:5: [ensemble]: key 'case': \"nope.toml\" is not a file");
  EXPECT_HAS(error(std::string(kHead) + "cases = 1\n"),
             "ens.toml:6: [ensemble]: key 'cases': unknown key; did you mean 'case'?");
  EXPECT_HAS(error(std::string(kHead) + "combine = \"prodct\"\n"),
             "ens.toml:6: [ensemble]: key 'combine': \"prodct\" is not a valid name; did you mean "
             "\"product\"?; allowed: one of product, zip");
  // set: a key the case format does not have, with the nearest case key.
  const std::string set_error =
      error(std::string(kHead) + "set = { \"bond.tensile_strenght_Pa\" = 1.0 }\n");
  EXPECT_HAS(set_error, "ens.toml:6: [ensemble]: key 'set':");
  EXPECT_HAS(set_error,
             "'bond.tensile_strenght_Pa': unknown key; did you mean 'bond.tensile_strength_Pa'?");
  // [[vary]].
  const std::string vary_error =
      error(std::string(kHead) + "[[vary]]\nkey = \"bond.tensile_strenght_Pa\"\nvalues = [1.0]\n");
  EXPECT_HAS(vary_error, "ens.toml:7: [[vary]] 0: key 'key':");
  EXPECT_HAS(vary_error, "did you mean 'bond.tensile_strength_Pa'?");
  EXPECT_HAS(error(std::string(kHead) + "[[vary]]\nkey = \"bond.alpha\"\nvalues = []\n"),
             "ens.toml:8: [[vary]] 0: key 'values': is empty");
  EXPECT_HAS(error(std::string(kHead) + "[[vary]]\nkey = \"bond.alpha\"\nvalues = 0.5\n"),
             "ens.toml:8: [[vary]] 0: key 'values': is a float, expected an array");
  EXPECT_HAS(error(std::string(kHead) + "[[vary]]\nkey = \"bond.alpha\"\n"),
             "ens.toml:6: [[vary]] 0: key 'values': missing (required)");
  EXPECT_HAS(error(std::string(kHead) + "[[vary]]\nkey = \"bond.alpha\"\nvalue = [1]\n"),
             "ens.toml:8: [[vary]] 0: key 'value': unknown key; did you mean 'values'?");
  EXPECT_HAS(error(std::string(kHead) + "[[vary]]\nkey = \"bond.alpha\"\nvalues = [1]\n"
                                        "[[vary]]\nkey = \"bond.alpha\"\nvalues = [2]\n"),
             "ens.toml:10: [[vary]] 1: key 'key': \"bond.alpha\" is varied twice");
  EXPECT_HAS(
      error(std::string(kHead) + "combine = \"zip\"\n[[vary]]\nkey = \"bond.alpha\"\n"
                                 "values = [1, 2]\n[[vary]]\nkey = \"bond.beta\"\nvalues = [2]\n"),
      "ens.toml:10: [[vary]] 1: key 'values': has 1 values, [[vary]] 0 has 2");
  EXPECT_HAS(
      error(std::string(kHead) + "set = { \"bond.alpha\" = 1 }\n[[vary]]\nkey = \"bond.alpha\"\n"
                                 "values = [1]\n"),
      "key 'key': \"bond.alpha\" is also in [ensemble] set");
  // [mesh].
  EXPECT_HAS(error(std::string(kHead) + "[mesh]\nspec = \"mesh.toml\"\nseeds = [1, -2]\n"),
             "ens.toml:8: [mesh]: key 'seeds': -2 is out of range; allowed: a non-empty array of "
             "distinct integers >= 0");
  EXPECT_HAS(error(std::string(kHead) + "[mesh]\nspec = \"mesh.toml\"\nseeds = [1, 1]\n"),
             "ens.toml:8: [mesh]: key 'seeds': seed 1 is listed twice");
  EXPECT_HAS(error(std::string(kHead) + "[mesh]\nspec = \"mesh.toml\"\nseeds = [1.5]\n"),
             "[mesh]: key 'seeds': is a float, expected an integer");
  EXPECT_HAS(error(std::string(kHead) + "[mesh]\nspec = \"nomesh.toml\"\nseeds = [1]\n"),
             "ens.toml:7: [mesh]: key 'spec': \"nomesh.toml\" is not a file");
  EXPECT_HAS(error(std::string(kHead) + "[mesh]\nspecs = \"mesh.toml\"\nseeds = [1]\n"),
             "ens.toml:7: [mesh]: key 'specs': unknown key; did you mean 'spec'?");
  EXPECT_HAS(error(std::string(kHead) + "[[vary]]\nkey = \"elements.file\"\nvalues = [\"a\"]\n"
                                        "[mesh]\nspec = \"mesh.toml\"\nseeds = [1]\n"),
             "ens.toml:6: [[vary]]: key 'key': \"elements.file\" cannot be varied with [mesh]");
  EXPECT_HAS(error(std::string(kHead) + "[[vary]]\nkey = \"bond.alpha\"\nvalues = [1,\n"),
             "ens.toml:8:14: TOML syntax error");
}

TEST_F(EnsembleSpecTest, ProductMembersRunTheLastListFastestAndSeedsInnermost) {
  const ens::EnsembleSpec s = parse(std::string(kHead) + R"([[vary]]
key = "bond.tensile_strength_Pa"
values = [-1.0, -2.0]
[[vary]]
key = "forcing.wind.north"
values = [10, 20, 30]
[mesh]
spec = "mesh.toml"
seeds = [7, 3]
)");
  const std::vector<ens::Member> m = ens::enumerate_members(s);
  ASSERT_EQ(m.size(), 12u);
  for (std::size_t i = 0; i < m.size(); ++i) {
    EXPECT_EQ(m[i].index, static_cast<int>(i));
    const std::size_t combo = i / 2;
    EXPECT_EQ(m[i].parameters[0].second, combo / 3 == 0 ? "-1" : "-2") << i;
    EXPECT_EQ(m[i].parameters[1].second, std::to_string(10 * (combo % 3 + 1))) << i;
    EXPECT_EQ(*m[i].seed, i % 2 == 0 ? 7u : 3u) << i;
  }
}

TEST_F(EnsembleSpecTest, ZipPairsTheListsAndNoMeshMeansNoSeed) {
  const ens::EnsembleSpec s = parse(std::string(kHead) + R"(combine = "zip"
[[vary]]
key = "bond.tensile_strength_Pa"
values = [-1.0, -2.0, -3.0]
[[vary]]
key = "time.integrator"
values = ["text-euler", "lie-rk4", "ab2"]
)");
  const std::vector<ens::Member> m = ens::enumerate_members(s);
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[1].parameters[0].second, "-2");
  EXPECT_EQ(m[1].parameters[1].second, "\"lie-rk4\"");
  EXPECT_FALSE(m[2].seed);
  // No [[vary]]: one member per seed; neither: one member.
  EXPECT_EQ(ens::enumerate_members(parse(kHead)).size(), 1u);
  EXPECT_EQ(ens::enumerate_members(
                parse(std::string(kHead) + "[mesh]\nspec = \"mesh.toml\"\nseeds = [1, 2, 3]\n"))
                .size(),
            3u);
  EXPECT_EQ(ens::member_dir("D", 7, 12), fs::path("D/members/007"));
  EXPECT_EQ(ens::member_dir("D", 7, 1001), fs::path("D/members/0007"));
}

TEST_F(EnsembleSpecTest, MemberOverridesSetTheVariedValuesAndTheSeedsMesh) {
  const ens::EnsembleSpec s = parse(std::string(kHead) + R"(set = { "time.t_end_s" = 2.5 }
[[vary]]
key = "bond.tensile_strength_Pa"
values = [-1.25e4]
[mesh]
spec = "mesh.toml"
seeds = [5]
)");
  const std::vector<ens::Member> m = ens::enumerate_members(s);
  const std::vector<cases::CaseOverride> o = ens::member_overrides(s, m[0], dir_ / "out");
  ASSERT_EQ(o.size(), 4u);
  ASSERT_FALSE(ens::make_seed_mesh(s, 5, dir_ / "out"));
  const cases::CaseConfig c = cases::read_case_file(dir_ / "case.toml", o);
  EXPECT_EQ(c.time.t_end_s, 2.5);
  EXPECT_EQ(c.params.bond.strength.tensile_Pa, -1.25e4);
  EXPECT_EQ(c.elements.file, fs::absolute(dir_ / "out/meshes/seed-5/elements.toml"));
  // The mesh is what qusi mesh --seed 5 writes, byte for byte.
  const testing::CliRun r =
      testing::run_qusi("mesh '" + (dir_ / "mesh.toml").string() + "' --seed 5 --quiet --out '" +
                        (dir_ / "qm.toml").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(testing::slurp(dir_ / "qm.toml"),
            testing::slurp(dir_ / "out/meshes/seed-5/elements.toml"));
  EXPECT_FALSE(fs::exists(dir_ / "out/meshes/seed-5/error.txt"));
}

TEST_F(EnsembleSpecTest, ResultRowsKeepTheDiagnosticsInOrderAndTheSummaryShowsThem) {
  const ens::EnsembleSpec s = parse(std::string(kHead) + R"([[vary]]
key = "forcing.wind.north"
values = [-10.0, -20.0]
)");
  ens::MemberResult r;
  r.index = 1;
  r.parameters = {{"forcing.wind.north", "-20"}};
  r.output = "members/001/run.h5";
  r.log = "members/001/log.txt";
  r.diagnostics = {{"arch_formed", 0.0},
                   {"arch_formation_time_s", std::nan("")},
                   {"arch_position_m", 1.5e4},
                   {"mean_area_flux_m2_s", 12.5}};
  r.wall_s = 2.5;
  r.steps = 40;
  r.rank = 1;
  const std::string text = ens::result_json(r);
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(text);
  // In RunSummary's order, not sorted; NaN (no arch) is null.
  std::vector<std::string> names;
  for (const auto& [k, v] : j.at("diagnostics").items()) names.push_back(k);
  EXPECT_EQ(names, (std::vector<std::string>{"arch_formed", "arch_formation_time_s",
                                             "arch_position_m", "mean_area_flux_m2_s"}));
  EXPECT_TRUE(j.at("diagnostics").at("arch_formation_time_s").is_null());
  EXPECT_EQ(j.at("parameters").at("forcing.wind.north").get<double>(), -20.0);
  const ens::MemberResult back = ens::result_from_json(text);
  ASSERT_EQ(back.diagnostics.size(), 4u);
  EXPECT_TRUE(std::isnan(back.diagnostics[1].second));
  EXPECT_EQ(back.diagnostics[2], r.diagnostics[2]);
  EXPECT_EQ(back.rank, 1);
  EXPECT_FALSE(back.error);
  ens::MemberResult failed = r;
  failed.index = 0;
  failed.diagnostics.clear();
  failed.output.clear();
  failed.exit_status = 3;
  failed.error = "NaN | in element 4";
  ens::write_summary(s, {failed, back}, dir_ / "sum", 2, 9.0);
  const auto summary = nlohmann::json::parse(testing::slurp(dir_ / "sum/ensemble.json"));
  EXPECT_EQ(summary.at("ranks").get<int>(), 2);
  EXPECT_EQ(summary.at("failed").get<int>(), 1);
  EXPECT_EQ(summary.at("rows").size(), 2u);
  EXPECT_TRUE(summary.at("rows").at(0).at("output").is_null());
  EXPECT_EQ(summary.at("spec").at("vary").at(0).at("values").at(1).get<double>(), -20.0);
  const std::string md = testing::slurp(dir_ / "sum/ensemble.md");
  EXPECT_HAS(md,
             "| member | seed | forcing.wind.north | exit | steps | wall (s) | arch_formed | "
             "arch_formation_time_s | arch_position_m | mean_area_flux_m2_s | rank | output | "
             "error |");
  EXPECT_HAS(md,
             "| 1 | — | -20 | 0 | 40 | 2.5 | 0 | — | 15000 | 12.5 | 1 | `members/001/run.h5` |");
  EXPECT_HAS(md, "NaN \\| in element 4");  // a bar inside a cell is escaped
}

// ---- overrides ---------------------------------------------------------------------------------

constexpr const char* kCase = R"([case]
name = "ov"
[time]
dt_s = 0.1
t_end_s = 1.0
[elements]
source = "lattice"
[elements.lattice]
rows = 2
cols = 2
[bond]
tensile_strength_Pa = -3.0e5
[forcing.wind]
kind = "uniform"
north = 5.0
)";

cases::CaseConfig with(std::vector<cases::CaseOverride> o) {
  return cases::parse_case_file(kCase, "case.toml", fs::temp_directory_path(), o);
}

cases::CaseOverride ov(const std::string& text) {
  return cases::parse_case_override(text);
}

TEST(CaseOverrides, AreAppliedBeforeValidationAndTheLastOneWins) {
  const cases::CaseConfig c = with(
      {ov("bond.tensile_strength_Pa=-2e5"), ov("forcing.wind.north=-20"), ov("time.t_end_s=3600"),
       ov("time.integrator=lie-rk4"), ov("time.integrator_options.rtol=1e-6"),
       ov("collision.friction_coefficient=0.25"), ov("time.t_end_s=7200")});
  EXPECT_EQ(c.params.bond.strength.tensile_Pa, -2e5);
  EXPECT_EQ(c.time.t_end_s, 7200.0);
  EXPECT_EQ(c.time.integrator, "lie-rk4");  // unquoted: a name key takes the text as a string
  EXPECT_EQ(c.time.integrator_options.at("rtol"), "1e-06");
  EXPECT_EQ(c.params.collision.friction_coefficient, 0.25);  // a table the file does not have
  EXPECT_EQ(with({}).params.bond.strength.tensile_Pa, -3e5);
}

TEST(CaseOverrides, ErrorsNameTheOverrideAndEveryNormalCheckApplies) {
  const auto err = [](const std::string& text) {
    return input_error_of([&] { with({ov(text)}); });
  };
  const std::string unknown = input_error_of([] { ov("bond.tensile_strenght_Pa=1"); });
  EXPECT_HAS(unknown,
             "override 'bond.tensile_strenght_Pa': unknown key; did you mean "
             "'bond.tensile_strength_Pa'?; allowed: a key of [bond]:");
  EXPECT_HAS(input_error_of([] { ov("nosuch.key=1"); }), "allowed: TABLE.KEY with TABLE one of");
  EXPECT_HAS(input_error_of([] { ov("bond"); }), "override 'bond': not KEY=VALUE");
  // The normal range check, naming the override and not a line of the file.
  EXPECT_HAS(err("bond.tensile_strength_Pa=2e5"),
             "case.toml: override 'bond.tensile_strength_Pa': [bond]: key 'tensile_strength_Pa': "
             "2e+05 is out of range; allowed: a number < 0");
  EXPECT_HAS(
      err("time.dt_s=true"),
      "case.toml: override 'time.dt_s': [time]: key 'dt_s': is a boolean, expected a number");
  EXPECT_HAS(err("forcing.wind.north=abc"),
             "case.toml: override 'forcing.wind.north': \"abc\" is not a TOML value");
  EXPECT_HAS(err("time.dt_s=[1"), "case.toml: override 'time.dt_s': \"[1\" is not a TOML value");
  // An integrator option takes any text (the stepper checks it): unquoted, it is a string.
  EXPECT_EQ(with({ov("time.integrator_options.table=[1")}).time.integrator_options.at("table"),
            "[1");
  EXPECT_HAS(
      err("forcing.wind.peak=3"),
      "case.toml: override 'forcing.wind.peak': [forcing.wind]: key 'peak': does not apply here");
  EXPECT_HAS(err("elements.source=lattic"),
             "case.toml: override 'elements.source': [elements]: key 'source': \"lattic\" is not a "
             "valid name; did you mean \"lattice\"?");
  EXPECT_HAS(
      err("elements.params.count=3"),
      "case.toml: override 'elements.params.count': [elements.params]: this table applies only");
  // A relative path is relative to the override's folder: the working folder by default.
  cases::CaseOverride p = ov("elements.file=no-such-elements.toml");
  EXPECT_HAS(input_error_of([&] {
               with({ov("elements.source=\"file\""), p});
             }),
             (fs::current_path() / "no-such-elements.toml").string());
  p.base_dir = "/some/where";
  EXPECT_HAS(input_error_of([&] {
               with({ov("elements.source=\"file\""), p});
             }),
             "/some/where/no-such-elements.toml\" is not a file");
}

TEST(CaseOverrides, QusiRunSetChangesTheRunAndRefusesABadValueBeforeWriting) {
  const fs::path dir = fs::temp_directory_path() / ("qusi-run-set-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "case.toml") << kCase;
  const testing::CliRun bad =
      testing::run_qusi("run '" + (dir / "case.toml").string() + "' --quiet --out '" +
                        (dir / "bad.h5").string() + "' --set bond.tensile_strength_Pa=2e5");
  EXPECT_EQ(bad.code, 2);
  EXPECT_HAS(bad.err, "override 'bond.tensile_strength_Pa'");
  EXPECT_FALSE(fs::exists(dir / "bad.h5"));
  const testing::CliRun good = testing::run_qusi(
      "run '" + (dir / "case.toml").string() + "' --quiet --out '" + (dir / "good.h5").string() +
      "' --set time.t_end_s=0.5 --set bond.tensile_strength_Pa=-1.5e5");
  ASSERT_EQ(good.code, 0) << good.err;
  const auto attributes = testing::read_attributes(dir / "good.h5");
  const auto text = [&](const std::string& key) {
    const auto& bytes = attributes.at(key).bytes;
    return std::string(bytes.begin(), std::find(bytes.begin(), bytes.end(), '\0'));
  };
  EXPECT_EQ(text("params@bond.tensile_strength_Pa"), "-150000");
  EXPECT_EQ(text("params@time.t_end_s"), "0.5");
  fs::remove_all(dir);
}

// ---- the command -------------------------------------------------------------------------------

// What legitimately differs between the same member run alone and under mpirun -n 1 or -n 2:
// the thread count of the run (root attribute `threads`: --threads 3 alone, every core on one
// rank, one thread each on two ranks of a 2-core machine; the results do not depend on it) and
// the paths of the member's element file and run file (/params elements.file, output.file),
// which live in each ensemble's own --out folder. Every dataset and every other attribute must
// be bitwise the same.
const std::set<std::string> kMayDiffer = {".@threads", "params@elements.file",
                                          "params@output.file"};

std::string mpirun(int ranks) {
  // As root in a container on 2 cores (CI): --allow-run-as-root, --oversubscribe, shared memory
  // only (vader without the single-copy mechanism a container may forbid); no binding, so two
  // ranks may share a core.
  return std::string(
             "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
             "OMPI_MCA_btl_vader_single_copy_mechanism=none '") +
         QUSI_MPIEXEC +
         "' --allow-run-as-root --oversubscribe --bind-to none --mca btl self,vader -n " +
         std::to_string(ranks) + " '" + QUSI_BINARY + "' ";
}

struct Shell {
  int code = -1;
  std::string output;
  double wall_s = 0.0;
};

Shell shell(const std::string& cmd, const fs::path& log) {
  const auto t0 = std::chrono::steady_clock::now();
  const int status = std::system((cmd + " >'" + log.string() + "' 2>&1").c_str());
  Shell s;
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  s.output = testing::slurp(log);
  return s;
}

class EnsembleRun : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("qusi-ensemble-run-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(EnsembleRun, EveryMemberIsBitwiseTheSameAloneAndOnOneAndTwoRanks) {
  const std::string spec = "'" + (kData / "channel-ensemble.toml").string() + "'";
  const std::string mpiexec = QUSI_MPIEXEC;
  ASSERT_FALSE(mpiexec.empty())
      << "mpirun was not found at configure time: install openmpi-bin and libopenmpi-dev "
         "(scripts/install-deps.sh) and configure again; this test needs it";
  ASSERT_TRUE(fs::exists(mpiexec)) << mpiexec << " is missing (openmpi-bin)";
  ASSERT_EQ(QUSI_TEST_MPI_BUILD, 1)
      << "qusi was built with QUSI_MPI=OFF: its ensemble cannot spread over ranks";

  // The table: 3 strengths x 2 seeds; the third strength (positive) is bad input.
  const testing::CliRun dry = testing::run_qusi("ensemble " + spec + " --dry-run");
  ASSERT_EQ(dry.code, 0) << dry.err;
  EXPECT_HAS(dry.out, "6 members");
  EXPECT_FALSE(fs::exists(dir_ / "alone"));

  // One member alone (no MPI), with another thread count.
  const int alone_member = 3;
  const testing::CliRun one =
      testing::run_qusi("ensemble " + spec + " --member " + std::to_string(alone_member) +
                        " --threads 3 --quiet --out '" + (dir_ / "alone").string() + "'");
  ASSERT_EQ(one.code, 0) << one.err;
  EXPECT_FALSE(fs::exists(dir_ / "alone/ensemble.json")) << "one member writes no summary";

  const Shell n1 = shell(
      mpirun(1) + "ensemble " + spec + " --no-plots --quiet --out '" + (dir_ / "n1").string() + "'",
      dir_ / "n1.log");
  const Shell n2 = shell(
      mpirun(2) + "ensemble " + spec + " --no-plots --quiet --out '" + (dir_ / "n2").string() + "'",
      dir_ / "n2.log");
  std::cout << "[ wall time ] mpirun -n 1: " << n1.wall_s << " s, mpirun -n 2: " << n2.wall_s
            << " s (6 members, 2 failing at once)\n";
  // Two members fail (bad input): the ensemble's exit code is 4, mpirun passes it on.
  ASSERT_EQ(n1.code, 4) << n1.output;
  ASSERT_EQ(n2.code, 4) << n2.output;

  for (const char* run : {"n1", "n2"}) {
    const nlohmann::json j = nlohmann::json::parse(testing::slurp(dir_ / run / "ensemble.json"));
    EXPECT_EQ(j.at("ranks").get<int>(), std::string(run) == "n1" ? 1 : 2);
    EXPECT_EQ(j.at("name"), "channel-test");
    EXPECT_EQ(j.at("failed").get<int>(), 2);
    const auto& rows = j.at("rows");
    ASSERT_EQ(rows.size(), 6u) << run;
    std::set<int> ranks;
    for (int i = 0; i < 6; ++i) {
      const auto& r = rows.at(static_cast<std::size_t>(i));
      EXPECT_EQ(r.at("index").get<int>(), i);
      EXPECT_EQ(r.at("seed").get<int>(), i % 2 == 0 ? 1 : 2);
      EXPECT_TRUE(r.at("diagnostics").is_object());
      ranks.insert(r.at("rank").get<int>());
      if (i >= 4) {
        EXPECT_EQ(r.at("exit_status").get<int>(), 2) << run << " member " << i;
        EXPECT_HAS(r.at("error").get<std::string>(),
                   "[[vary]] 0 'bond.tensile_strength_Pa': [bond]: key 'tensile_strength_Pa': "
                   "50000 is out of range");
        EXPECT_TRUE(r.at("output").is_null());
      } else {
        EXPECT_EQ(r.at("exit_status").get<int>(), 0)
            << run << " member " << i << ": " << r.at("error");
        EXPECT_TRUE(r.at("error").is_null());
        EXPECT_EQ(r.at("steps").get<int>(), 400);
        EXPECT_EQ(r.at("rank").get<int>(), std::string(run) == "n1" ? 0 : i % 2) << "round-robin";
      }
    }
    EXPECT_EQ(ranks.size(), std::string(run) == "n1" ? 1u : 2u);
    EXPECT_TRUE(fs::exists(dir_ / run / "ensemble.md"));
  }

  // Bit for bit: every dataset and attribute of every member that ran, in all three.
  for (int i = 0; i < 4; ++i) {
    const std::string m = ens::member_dir("", i, 6).string();
    const auto ref_data = testing::read_datasets(dir_ / "n1" / m / "run.h5");
    const auto ref_attr = testing::read_attributes(dir_ / "n1" / m / "run.h5");
    ASSERT_GT(ref_data.size(), 20u) << "frames, energy rows, contacts, events";
    ASSERT_TRUE(ref_data.count("events/t_s"));
    if (i < 2) {
      EXPECT_GT(ref_data.at("events/t_s").bytes.size(), 0u) << "bonds fail";
    }
    std::vector<std::string> others = {"n2"};
    if (i == alone_member) others.push_back("alone");
    for (const std::string& other : others) {
      const auto data = testing::read_datasets(dir_ / other / m / "run.h5");
      const auto attr = testing::read_attributes(dir_ / other / m / "run.h5");
      ASSERT_EQ(data.size(), ref_data.size()) << other << " member " << i;
      for (const auto& [name, ds] : ref_data) {
        ASSERT_TRUE(data.count(name)) << name << " missing in " << other;
        const auto& o = data.at(name);
        ASSERT_EQ(o.bytes.size(), ds.bytes.size()) << name << " in " << other;
        EXPECT_EQ(o.type, ds.type) << name;
        EXPECT_EQ(std::memcmp(o.bytes.data(), ds.bytes.data(), ds.bytes.size()), 0)
            << name << " of member " << i << " differs in " << other;
      }
      ASSERT_EQ(attr.size(), ref_attr.size()) << other << " member " << i;
      int compared = 0;
      for (const auto& [name, a] : ref_attr) {
        ASSERT_TRUE(attr.count(name)) << name << " missing in " << other;
        if (kMayDiffer.count(name)) continue;
        ++compared;
        EXPECT_TRUE(attr.at(name).bytes == a.bytes)
            << "attribute " << name << " of member " << i << " differs in " << other;
      }
      EXPECT_GT(compared, 50);
    }
  }
  // The threads really differed, so the comparison above says something about them.
  const auto threads = [&](const std::string& run) {
    long long t = 0;
    const auto attributes =
        testing::read_attributes(dir_ / run / ens::member_dir("", alone_member, 6) / "run.h5");
    const auto& b = attributes.at(".@threads").bytes;
    std::memcpy(&t, b.data(), std::min(b.size(), sizeof t));
    return t;
  };
  EXPECT_EQ(threads("alone"), 3);

  // Without --overwrite an earlier run is refused before anything is written; with it the
  // ensemble runs again.
  const testing::CliRun again = testing::run_qusi(
      "ensemble " + spec + " --quiet --no-plots --out '" + (dir_ / "n1").string() + "'");
  EXPECT_EQ(again.code, 2);
  EXPECT_HAS(again.err, "exists (an earlier run of this ensemble); allowed: --overwrite");
  const testing::CliRun over =
      testing::run_qusi("ensemble " + spec + " --quiet --no-plots --overwrite --out '" +
                        (dir_ / "n1").string() + "'");
  EXPECT_EQ(over.code, 4) << over.err;
  // A member index out of range, and --member under an MPI launcher, are bad input.
  const testing::CliRun range =
      testing::run_qusi("ensemble " + spec + " --member 6 --out '" + (dir_ / "x").string() + "'");
  EXPECT_EQ(range.code, 2);
  EXPECT_HAS(range.err, "--member 6: the ensemble has 6 members; allowed: 0 to 5");
  EXPECT_FALSE(fs::exists(dir_ / "x"));
}

TEST_F(EnsembleRun, TheCommandDrawsThePlotsOrWarns) {
  const std::string spec = "'" + (kData / "channel-ensemble.toml").string() + "'";
  // The channel case has no arch diagnostics: the plots are drawn and say so.
  const testing::CliRun r =
      testing::run_qusi("ensemble " + spec + " --quiet --out '" + (dir_ / "p").string() + "'");
  EXPECT_EQ(r.code, 4) << r.err;
  for (const char* png : {"area-flux.png", "arch-vs-parameters.png", "seed-spread.png"}) {
    EXPECT_TRUE(fs::exists(dir_ / "p/plots" / png)) << png << ": " << r.err;
  }
  // A failing plot script is a warning, not the exit code.
  const std::string env = "QUSI_PYTHON_DIR=/nonexistent ";
  const int status =
      std::system((env + "'" + QUSI_BINARY + "' ensemble " + spec + " --quiet --overwrite --out '" +
                   (dir_ / "p").string() + "' 2>'" + (dir_ / "warn.txt").string() + "'")
                      .c_str());
  EXPECT_EQ(WEXITSTATUS(status), 4);
  EXPECT_HAS(testing::slurp(dir_ / "warn.txt"), "qusi: warning: the ensemble plots failed");
}

}  // namespace
}  // namespace qusi
