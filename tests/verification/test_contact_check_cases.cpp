// `--check-contacts` (issue 10) on the case library: every shipped case runs, shortened to at most
// 300 steps, with the brute-force contact check after every step, and none reports an overlapping
// pair without a bond or a collision candidate. Cases whose data must be generated first (the
// Bering Strait mesh of `qusi mesh`) are skipped only when that data is missing, the 10^6-element
// scale case always, and the test names them. The check's own wiring is pinned too: a run whose
// candidates are dropped stops with a RunFault naming the pair, the time and the area.
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <set>
#include <string>

#include <unistd.h>

#include <filesystem>
#include <vector>

#include "app/runner.hpp"
#include "cases/case_config.hpp"
#include "cases/case_library.hpp"
#include "core/model/element_file.hpp"
#include "core/model/errors.hpp"
#include "meshgen/mesh.hpp"
#include "meshgen/spec.hpp"

namespace qusi {
namespace {

// The shipped cases that need generated data, and the data.
// (bering-arch runs on its generated mesh in the test below; its storm variant also needs the
// storm files of scripts/make-storm-forcing.py.)
const std::set<std::string> kNeedsGeneratedData = {"bering-wind", "bering-arch",
                                                   "bering-arch-storm"};
// The scale case (10^6 elements, issue 14): one brute-force check is 5e11 pair tests, and the
// world alone takes a gigabyte; sheet-wind checks the same lattice at 1,024 elements.
const std::set<std::string> kTooLarge = {"sheet-1m"};

TEST(CheckContacts, EveryShippedCasePassesShortened) {
  int run = 0;
  std::vector<std::string> skipped;
  for (const std::string& name : cases::case_names()) {
    if (kTooLarge.count(name)) {
      skipped.push_back(name + " (too large for the O(N^2) check)");
      continue;
    }
    cases::CaseConfig config;
    try {
      config = *cases::find_case(name);
    } catch (const InputError& e) {
      // Only a case known to need generated data may be skipped, and only for that reason.
      EXPECT_TRUE(kNeedsGeneratedData.count(name)) << name << ": " << e.what();
      skipped.push_back(name + " (" + e.what() + ")");
      continue;
    }
    app::RunOptions opt;
    opt.write_output = false;
    opt.check_contacts = true;
    // 300 steps reach the first contacts and failures of most cases (collisions within 2-6 s,
    // tensile failure at ~17 s of the 0.03 s cases) and keep the O(N²) check affordable.
    opt.t_end_s = std::min(config.time.t_end_s, 300.0 * config.time.dt_s);
    try {
      const app::RunSummary s = app::run_case(config, opt);
      EXPECT_GT(s.steps, 0) << name;
      ++run;
    } catch (const InputError& e) {
      if (kNeedsGeneratedData.count(name)) {
        skipped.push_back(name + " (" + e.what() + ")");
        continue;
      }
      ADD_FAILURE() << name << ": bad input: " << e.what();
    } catch (const RunFault& e) {
      ADD_FAILURE() << name << ": " << e.what();
    }
  }
  std::cout << "ran " << run << " shipped cases with --check-contacts\n";
  for (const std::string& s : skipped) std::cout << "skipped: " << s << "\n";
  // Every case ran but those that need generated data and do not have it.
  EXPECT_EQ(run + static_cast<int>(skipped.size()), static_cast<int>(cases::case_names().size()));
  EXPECT_GE(run, static_cast<int>(cases::case_names().size() - kNeedsGeneratedData.size() -
                                  kTooLarge.size()));
}

TEST(CheckContacts, ADroppedCandidateStopsTheRunNamingPairTimeAndArea) {
  cases::CaseConfig config = *cases::find_case("sect3.3-tension-then-collision");
  app::RunOptions opt;
  opt.write_output = false;
  opt.check_contacts = true;
  // Drop the pair's candidate once the two have met (onset at 183.95 s): the check must see it.
  opt.on_step = [](model::WorldDynamics& d, double t, const model::Vector&) {
    if (t > 185.0) d.world().collisions().clear();
  };
  try {
    app::run_case(config, opt);
    ADD_FAILURE() << "no RunFault";
  } catch (const RunFault& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("missed contact at t = 185.1 s: element 0 and element 1 overlap by"),
              std::string::npos)
        << m;
  }
  // Without the check the same run goes on to its end.
  opt.check_contacts = false;
  EXPECT_NO_THROW(app::run_case(config, opt));
}

TEST(CheckContacts, TheBeringArchCasePassesOnItsGeneratedMesh) {
  // The arch case's mesh (cases/mesh/bering-arch.toml, seed 1) made here, then the case's first
  // 300 steps with the brute-force check: the strait's pack starts to break in them (the coast
  // bonds and the corners fail within the first minutes), where a missed contact would show.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("qusi-arch-check-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path mesh = dir / "elements.toml";
  model::write_element_file(
      mesh, meshgen::generate_mesh(meshgen::read_mesh_spec(std::filesystem::path(QUSI_SOURCE_DIR) /
                                                           "cases/mesh/bering-arch.toml"))
                .file);
  const std::vector<cases::CaseOverride> ov{
      {"elements.file", "\"" + mesh.generic_string() + "\"", {}, "the test"}};
  const cases::CaseConfig config =
      cases::read_case_file(std::filesystem::path(QUSI_SOURCE_DIR) / "cases/bering-arch.toml", ov);
  app::RunOptions opt;
  opt.write_output = false;
  opt.check_contacts = true;
  opt.t_end_s = 300.0 * config.time.dt_s;
  const app::RunSummary s = app::run_case(config, opt);
  EXPECT_EQ(s.steps, 300);
  EXPECT_LT(s.bonds_final, s.bonds_initial);  // failures happened inside the checked steps
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace qusi
