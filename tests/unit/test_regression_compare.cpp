// The regression compare of suite summaries (reports/regression.hpp, `qusi compare`): a metric
// within its blessed tolerance passes, one beyond it fails, a missing one fails, a new one is
// reported without failing; the baseline's tolerance is the contract; bad files are InputErrors
// naming the metric and field.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/model/errors.hpp"
#include "reports/regression.hpp"

namespace qusi::reports {
namespace {

std::string summary(const std::string& metrics) {
  return R"({"format": "qusi-suite-summary", "tier": "fast", "metrics": {)" + metrics + "}}";
}

MetricTable table(const std::string& metrics) {
  return parse_metrics(summary(metrics), "test.json");
}

const std::string kBase =
    R"("a/failure_time_s": {"value": 17.34, "tolerance": 0.0301, "reason": "one step"},
       "b/ratio": {"value": 1.0, "tolerance": 1e-6, "reason": "rounding"})";

TEST(RegressionCompare, WithinToleranceIsNotARegression) {
  const auto r = compare_metrics(table(kBase), table(R"(
      "a/failure_time_s": {"value": 17.37, "tolerance": 0.0301, "reason": "one step"},
      "b/ratio": {"value": 1.0000009, "tolerance": 1e-6, "reason": "rounding"})"));
  EXPECT_TRUE(r.pass());
  EXPECT_EQ(r.moved, 0);
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.rows[0].status, CompareStatus::ok);
  EXPECT_EQ(r.rows[1].status, CompareStatus::ok);
}

TEST(RegressionCompare, BeyondToleranceFails) {
  // One step and a bit later: beyond the 0.0301 s tolerance.
  const auto r = compare_metrics(table(kBase), table(R"(
      "a/failure_time_s": {"value": 17.40, "tolerance": 0.0301, "reason": "one step"},
      "b/ratio": {"value": 1.0, "tolerance": 1e-6, "reason": "rounding"})"));
  EXPECT_FALSE(r.pass());
  EXPECT_EQ(r.moved, 1);
  EXPECT_EQ(r.rows[0].name, "a/failure_time_s");
  EXPECT_EQ(r.rows[0].status, CompareStatus::moved);
  const std::string text = format_compare(r);
  EXPECT_NE(text.find("MOVED"), std::string::npos);
  EXPECT_NE(text.find("REGRESSION"), std::string::npos);
  EXPECT_NE(text.find("reason: one step"), std::string::npos);
}

TEST(RegressionCompare, TheBaselinesToleranceIsTheContract) {
  // The new run widened its own tolerance; the blessed one still applies.
  const auto r = compare_metrics(table(kBase), table(R"(
      "a/failure_time_s": {"value": 17.34, "tolerance": 0.0301, "reason": "one step"},
      "b/ratio": {"value": 1.1, "tolerance": 1.0, "reason": "widened"})"));
  EXPECT_FALSE(r.pass());
  EXPECT_EQ(r.rows[1].status, CompareStatus::moved);
  EXPECT_DOUBLE_EQ(r.rows[1].tolerance, 1e-6);
}

TEST(RegressionCompare, MissingMetricFails) {
  const auto r = compare_metrics(table(kBase), table(R"(
      "a/failure_time_s": {"value": 17.34, "tolerance": 0.0301, "reason": "one step"})"));
  EXPECT_FALSE(r.pass());
  EXPECT_EQ(r.missing, 1);
  EXPECT_EQ(r.rows[1].status, CompareStatus::missing);
  EXPECT_NE(format_compare(r).find("MISSING"), std::string::npos);
}

TEST(RegressionCompare, NewMetricIsReportedNotFailed) {
  const auto r = compare_metrics(table(kBase), table(kBase + R"(,
      "c/new": {"value": 3.0, "tolerance": 0.1, "reason": "added"})"));
  EXPECT_TRUE(r.pass());
  EXPECT_EQ(r.added, 1);
  EXPECT_EQ(r.rows[2].status, CompareStatus::added);
}

TEST(RegressionCompare, NonFiniteValueIsAMove) {
  const auto r = compare_metrics(table(kBase), table(R"(
      "a/failure_time_s": {"value": null, "tolerance": 0.0301, "reason": "one step"},
      "b/ratio": {"value": 1.0, "tolerance": 1e-6, "reason": "rounding"})"));
  EXPECT_FALSE(r.pass());
  EXPECT_EQ(r.rows[0].status, CompareStatus::moved);
}

TEST(RegressionCompare, BadSummariesNameTheProblem) {
  const auto message = [](const std::string& text) {
    try {
      parse_metrics(text, "bad.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message("{").find("bad.json: not valid JSON"), std::string::npos);
  EXPECT_NE(message("{}").find("no \"metrics\" object"), std::string::npos);
  EXPECT_NE(message(summary(R"("x": {"value": 1, "reason": "r"})")).find("metric 'x': 'tolerance'"),
            std::string::npos);
  EXPECT_NE(message(summary(R"("x": {"value": "1", "tolerance": 1, "reason": "r"})"))
                .find("metric 'x': 'value'"),
            std::string::npos);
  EXPECT_NE(message(summary(R"("x": {"value": 1, "tolerance": -1, "reason": "r"})"))
                .find("'tolerance' must be a number >= 0"),
            std::string::npos);
}

TEST(RegressionCompare, BaselineKeepsTheMetricsAndProvenance) {
  const std::string text = R"({"format": "qusi-suite-summary", "tier": "fast",
      "provenance": {"code_version": "v1"}, "cases": [1, 2, 3], "metrics": {)" +
                           kBase + "}}";
  const std::string base = baseline_text(text, "s.json");
  EXPECT_EQ(parse_metrics(base, "b.json").size(), 2u);
  EXPECT_NE(base.find("qusi-suite-baseline"), std::string::npos);
  EXPECT_NE(base.find("\"code_version\": \"v1\""), std::string::npos);
  EXPECT_EQ(base.find("cases"), std::string::npos);
}

}  // namespace
}  // namespace qusi::reports
