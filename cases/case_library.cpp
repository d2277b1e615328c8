#include "cases/case_library.hpp"

#include "core/model/errors.hpp"

#include <toml++/toml.h>

#include <algorithm>

namespace qusi::cases {

namespace detail {
extern const std::span<const EmbeddedCase> kEmbeddedCases;
}

namespace {

// The [case] name of a case file without validating the rest: a shipped case may refer to data
// the user generates first (e.g. a mesh), and listing names must not need it.
std::string name_of(const EmbeddedCase& c) {
  try {
    const toml::table t = toml::parse(c.text, c.path);
    return t["case"]["name"].value_or(std::string());
  } catch (const toml::parse_error&) {
    return {};
  }
}

std::filesystem::path file_of(const EmbeddedCase& c) {
  return std::filesystem::path(QUSI_CASES_DIR) / c.path;
}

}  // namespace

std::span<const EmbeddedCase> embedded_cases() noexcept {
  return detail::kEmbeddedCases;
}

std::optional<CaseConfig> find_case(std::string_view name,
                                    std::span<const CaseOverride> overrides) {
  for (const EmbeddedCase& c : embedded_cases()) {
    if (name_of(c) != name) continue;
    const std::filesystem::path file = file_of(c);
    CaseConfig config = parse_case_file(c.text, file.string(), file.parent_path(), overrides);
    config.source = file;
    return config;
  }
  return std::nullopt;
}

CaseConfig load_case(const std::string& file_or_name, std::span<const CaseOverride> overrides) {
  if (std::filesystem::exists(file_or_name)) return read_case_file(file_or_name, overrides);
  std::optional<CaseConfig> shipped = find_case(file_or_name, overrides);
  if (!shipped) {
    throw InputError(file_or_name +
                     ": no such case file, and no shipped case of that name (qusi list cases)");
  }
  return *std::move(shipped);
}

std::vector<std::string> case_names() {
  std::vector<std::string> out;
  for (const EmbeddedCase& c : embedded_cases()) {
    std::string n = name_of(c);
    if (!n.empty()) out.push_back(std::move(n));
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace qusi::cases
