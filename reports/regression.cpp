#include "reports/regression.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/model/errors.hpp"

namespace qusi::reports {

namespace {

using nlohmann::json;

json parse(std::string_view text, std::string_view source) {
  try {
    return json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    throw InputError(std::string(source) + ": not valid JSON (" + e.what() + ")");
  }
}

std::string number(double v) {
  if (std::isnan(v)) return "nan";
  std::ostringstream o;
  o << std::setprecision(10) << v;
  return o.str();
}

}  // namespace

MetricTable parse_metrics(std::string_view json_text, std::string_view source) {
  const json j = parse(json_text, source);
  if (!j.is_object() || !j.contains("metrics") || !j["metrics"].is_object()) {
    throw InputError(std::string(source) +
                     ": no \"metrics\" object (a qusi suite summary has one)");
  }
  MetricTable out;
  for (const auto& [name, m] : j["metrics"].items()) {
    const auto bad = [&](const std::string& what) {
      throw InputError(std::string(source) + ": metric '" + name + "': " + what);
    };
    if (!m.is_object()) bad("not an object with value, tolerance and reason");
    if (!m.contains("value") || !(m["value"].is_number() || m["value"].is_null())) {
      bad("'value' must be a number (or null for a value that was not finite)");
    }
    if (!m.contains("tolerance") || !m["tolerance"].is_number() ||
        !(m["tolerance"].get<double>() >= 0.0)) {
      bad("'tolerance' must be a number >= 0");
    }
    if (!m.contains("reason") || !m["reason"].is_string()) bad("'reason' must be a string");
    out[name] = {
        m["value"].is_null() ? std::numeric_limits<double>::quiet_NaN() : m["value"].get<double>(),
        m["tolerance"].get<double>(), m["reason"].get<std::string>()};
  }
  return out;
}

MetricTable read_metrics(const std::filesystem::path& summary) {
  std::ifstream in(summary);
  if (!in) throw InputError(summary.string() + ": cannot open the summary file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_metrics(text.str(), summary.string());
}

CompareResult compare_metrics(const MetricTable& baseline, const MetricTable& current) {
  CompareResult r;
  for (const auto& [name, old] : baseline) {
    CompareRow row{name, old.value, std::nullopt, old.tolerance, old.reason, CompareStatus::ok};
    const auto it = current.find(name);
    if (it == current.end()) {
      row.status = CompareStatus::missing;
      ++r.missing;
    } else {
      row.current = it->second.value;
      // NaN compares false: a value that stopped (or started) being finite is a move.
      const bool within = std::abs(it->second.value - old.value) <= old.tolerance;
      if (!within) {
        row.status = CompareStatus::moved;
        ++r.moved;
      }
    }
    r.rows.push_back(std::move(row));
  }
  for (const auto& [name, now] : current) {
    if (baseline.count(name)) continue;
    r.rows.push_back(
        {name, std::nullopt, now.value, now.tolerance, now.reason, CompareStatus::added});
    ++r.added;
  }
  std::sort(r.rows.begin(), r.rows.end(),
            [](const CompareRow& a, const CompareRow& b) { return a.name < b.name; });
  return r;
}

std::string format_compare(const CompareResult& result) {
  std::ostringstream o;
  for (const CompareRow& row : result.rows) {
    const char* status = "ok";
    switch (row.status) {
      case CompareStatus::ok:
        status = "ok";
        break;
      case CompareStatus::moved:
        status = "MOVED";
        break;
      case CompareStatus::missing:
        status = "MISSING";
        break;
      case CompareStatus::added:
        status = "new (not in the baseline)";
        break;
    }
    o << row.name << "\n    baseline " << (row.baseline ? number(*row.baseline) : "-") << "  new "
      << (row.current ? number(*row.current) : "-");
    if (row.baseline && row.current)
      o << "  |change| " << number(std::abs(*row.current - *row.baseline));
    o << "  tolerance " << number(row.tolerance) << "  " << status << "\n    reason: " << row.reason
      << "\n";
  }
  o << result.rows.size() << " metrics: " << result.moved << " moved beyond tolerance, "
    << result.missing << " missing, " << result.added << " new; "
    << (result.pass() ? "no regression" : "REGRESSION") << "\n";
  return o.str();
}

std::string baseline_text(std::string_view summary_text, std::string_view source) {
  const json j = parse(summary_text, source);
  parse_metrics(summary_text, source);  // validates every metric
  json out = {{"format", "qusi-suite-baseline"},
              {"format_version", 1},
              {"tier", j.value("tier", "")},
              {"blessed_from", j.contains("provenance") ? j["provenance"] : json::object()},
              {"metrics", j["metrics"]}};
  return out.dump(2) + "\n";
}

}  // namespace qusi::reports
