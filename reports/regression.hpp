// Regression compare of suite summaries (docs/suite.md): the named scalar metrics of a new
// `qusi suite` run against the committed baseline (reports/baseline/summary.json). A metric fails
// when it moves from its blessed value by more than the blessed tolerance, is not finite, or has
// disappeared; a metric the baseline does not know is reported, not failed (bless to track it).
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace qusi::reports {

struct MetricValue {
  double value = 0.0;
  double tolerance = 0.0;  ///< largest |new − baseline| that is not a regression
  std::string reason;      ///< why the tolerance is what it is
};

/// Metrics by name, as the "metrics" object of a summary holds them.
using MetricTable = std::map<std::string, MetricValue>;

/// The "metrics" object of summary text; InputError naming `source` and the metric when a field
/// is missing or of the wrong type (a null value reads as NaN: a metric that was not finite).
MetricTable parse_metrics(std::string_view json_text, std::string_view source);
MetricTable read_metrics(const std::filesystem::path& summary);

enum class CompareStatus { ok, moved, missing, added };

struct CompareRow {
  std::string name;
  std::optional<double> baseline, current;
  double tolerance = 0.0;
  std::string reason;
  CompareStatus status = CompareStatus::ok;
};

struct CompareResult {
  std::vector<CompareRow> rows;  ///< sorted by name
  int moved = 0, missing = 0, added = 0;
  bool pass() const { return moved == 0 && missing == 0; }
};

/// Every metric of both tables; the baseline's tolerance and reason are the contract.
CompareResult compare_metrics(const MetricTable& baseline, const MetricTable& current);

/// The table `qusi compare` prints: name, baseline, current, |change|, tolerance, status, reason.
std::string format_compare(const CompareResult& result);

/// The baseline file: the format header and the metrics of a summary (what --bless writes).
std::string baseline_text(std::string_view summary_text, std::string_view source);

}  // namespace qusi::reports
