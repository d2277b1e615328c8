// The idealised cases of Part II (issue 6) in CI (label verification): every case in the table
// runs and passes its physical checks, which compare the model's series with closed forms of the
// case's own parameters; the cross-case checks (failure-rate ordering, the two bond normals) pass
// on the whole set. The breakages tried when the checks were written are listed in docs/suite.md.
#include <gtest/gtest.h>

#include <set>

#include "cases/case_library.hpp"
#include "verification/idealised_cases.hpp"

namespace qusi::verification {
namespace {

class IdealisedCaseTest : public ::testing::TestWithParam<const IdealisedCase*> {};

TEST_P(IdealisedCaseTest, PassesItsPhysicalChecks) {
  const IdealisedCase& c = *GetParam();
  const IdealisedRun r = run_idealised(c);
  ASSERT_FALSE(r.failed) << r.failure;
  ASSERT_FALSE(r.checks.empty());
  ASSERT_FALSE(r.metrics.empty()) << c.name << ": a case without metrics has no baseline";
  for (const Check& k : r.checks) {
    EXPECT_TRUE(k.pass) << c.name << ": " << k.name << " = " << k.value << " (limit " << k.limit
                        << "; " << k.reason << ")";
  }
  for (const Metric& m : r.metrics) {
    EXPECT_EQ(m.name.rfind(std::string(c.name) + "/", 0), 0u) << m.name;
    EXPECT_TRUE(std::isfinite(m.value)) << m.name;
    EXPECT_GT(m.tolerance, 0.0) << m.name;
    EXPECT_FALSE(m.reason.empty()) << m.name;
  }
}

std::vector<const IdealisedCase*> all_cases() {
  std::vector<const IdealisedCase*> out;
  for (const IdealisedCase& c : idealised_cases()) out.push_back(&c);
  return out;
}

INSTANTIATE_TEST_SUITE_P(Cases, IdealisedCaseTest, ::testing::ValuesIn(all_cases()),
                         [](const auto& param_info) {
                           std::string n(param_info.param->name);
                           for (char& ch : n) {
                             if (ch == '-' || ch == '.') ch = '_';
                           }
                           return n;
                         });

// Every case file in cases/idealised/ has a row, and every row a case file: a case file without
// code would be a case without a check.
TEST(IdealisedTable, MatchesTheCaseFiles) {
  std::set<std::string> files;
  for (const auto& e : cases::embedded_cases()) {
    if (e.path.rfind("idealised/", 0) != 0) continue;
    const auto path = std::string(e.path);
    files.insert(path.substr(10, path.size() - 10 - 5));  // strip "idealised/" and ".toml"
  }
  std::set<std::string> rows;
  for (const IdealisedCase& c : idealised_cases()) {
    rows.insert(std::string(c.name));
    EXPECT_NO_THROW(idealised_config(c)) << c.name;
  }
  EXPECT_EQ(files, rows);
}

TEST(IdealisedTable, CrossCaseChecksPass) {
  std::vector<IdealisedRun> runs;
  for (const char* name :
       {"ii-2.2.1-tension-abrupt", "ii-2.2.1-tension-fr1", "ii-2.2.1-tension-fr0.1",
        "ii-2.2.1-tension-dc0.5", "ii-2.1.1-bond-normal-joint", "ii-2.1.1-bond-normal-element",
        "ii-2.1.1-bond-shear-joint", "ii-2.1.1-bond-shear-element", "ii-2.1.1-bond-rotation-joint",
        "ii-2.1.1-bond-rotation-element"}) {
    const IdealisedCase* c = find_idealised_case(name);
    ASSERT_NE(c, nullptr) << name;
    runs.push_back(run_idealised(*c));
    ASSERT_FALSE(runs.back().failed) << runs.back().failure;
  }
  const std::vector<Check> checks = cross_case_checks(runs);
  // Three failure-time orderings, and the two normals compared for normal, rotation and shear.
  ASSERT_EQ(checks.size(), 6u);
  for (const Check& k : checks) {
    EXPECT_TRUE(k.pass) << k.name << " = " << k.value << " (limit " << k.limit << "; " << k.reason
                        << ")";
  }
}

}  // namespace
}  // namespace qusi::verification
