#include "cases/case_library.hpp"

#include <algorithm>

namespace qusi::cases {

namespace detail {
extern const std::span<const EmbeddedCase> kEmbeddedCases;
}

std::span<const EmbeddedCase> embedded_cases() noexcept {
  return detail::kEmbeddedCases;
}

std::optional<CaseConfig> find_case(std::string_view name) {
  for (const EmbeddedCase& c : embedded_cases()) {
    // Cheap pre-filter: the name must appear in the text before it is worth parsing.
    if (c.text.find(name) == std::string_view::npos) continue;
    const std::filesystem::path file = std::filesystem::path(QUSI_CASES_DIR) / c.path;
    CaseConfig config = parse_case_file(c.text, file.string(), file.parent_path());
    if (config.name == name) {
      config.source = file;
      return config;
    }
  }
  return std::nullopt;
}

std::vector<std::string> case_names() {
  std::vector<std::string> out;
  for (const EmbeddedCase& c : embedded_cases()) {
    const std::filesystem::path file = std::filesystem::path(QUSI_CASES_DIR) / c.path;
    out.push_back(parse_case_file(c.text, file.string(), file.parent_path()).name);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace qusi::cases
