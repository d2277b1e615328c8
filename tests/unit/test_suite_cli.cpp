// The CLI of the suite's pieces: `qusi list cases` names every idealised case, and `qusi compare`
// exits 0 on an unchanged summary, 4 on a metric moved beyond its tolerance or missing, 2 on a
// missing baseline, and --bless makes the new summary the baseline (docs/suite.md).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "tests/support/cli.hpp"
#include "verification/idealised_cases.hpp"

namespace qusi {
namespace {

namespace fs = std::filesystem;
using testing::run_qusi;

TEST(ListCases, NamesEveryIdealisedCaseOnePerLine) {
  const auto r = run_qusi("list cases");
  ASSERT_EQ(r.code, 0) << r.err;
  std::set<std::string> lines;
  std::istringstream in(r.out);
  for (std::string l; std::getline(in, l);) lines.insert(l);
  for (const auto& c : verification::idealised_cases()) {
    EXPECT_EQ(lines.count(std::string(c.name)), 1u) << c.name;
  }
  EXPECT_EQ(lines.count("verify-bond-oscillation"), 1u);
}

class CompareCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("qusi_compare_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, double value) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << R"({"format": "qusi-suite-summary", "tier": "fast", "metrics": {
        "x/failure_time_s": {"value": )"
                     << value << R"(, "tolerance": 0.03, "reason": "one step"}}})";
    return "'" + p.string() + "'";
  }
  fs::path dir_;
};

TEST_F(CompareCli, ExitCodesFollowTheMetrics) {
  const std::string base = write("base.json", 17.34);
  auto r = run_qusi("compare " + base + " " + write("same.json", 17.35));
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("no regression"), std::string::npos) << r.out;
  r = run_qusi("compare " + base + " " + write("moved.json", 17.40));
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("MOVED"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("reason: one step"), std::string::npos) << r.out;
  std::ofstream(dir_ / "empty.json") << R"({"metrics": {}})";
  r = run_qusi("compare " + base + " '" + (dir_ / "empty.json").string() + "'");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("MISSING"), std::string::npos) << r.out;
  r = run_qusi("compare '" + (dir_ / "none.json").string() + "' " + base);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no such baseline"), std::string::npos) << r.err;
}

TEST_F(CompareCli, BlessMakesTheNewSummaryTheBaseline) {
  const std::string base = write("base.json", 17.34);
  const std::string moved = write("moved.json", 17.40);
  auto r = run_qusi("compare " + base + " " + moved + " --bless");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  r = run_qusi("compare " + base + " " + moved);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(testing::slurp(dir_ / "base.json").find("qusi-suite-baseline"), std::string::npos);
}

}  // namespace
}  // namespace qusi
