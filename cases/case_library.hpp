// The case files shipped in cases/ (every *.toml below it except element files), compiled into
// the program so that `qusi run NAME`, the suite and the audits work from any folder. The files
// in the repository are the source; the build embeds them (cmake/embed_cases.cmake).
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "cases/case_config.hpp"

namespace qusi::cases {

struct EmbeddedCase {
  std::string_view path;  ///< relative to cases/, e.g. "verification/bond-oscillation.toml"
  std::string_view text;
};

/// Every embedded case file, sorted by path.
std::span<const EmbeddedCase> embedded_cases() noexcept;

/// Parse an embedded case by its case name ([case] name). Relative paths in it (element files,
/// forcing files) resolve against the repository's cases/ folder as recorded at build time;
/// overrides apply as in read_case_file.
std::optional<CaseConfig> find_case(std::string_view name,
                                    std::span<const CaseOverride> overrides = {});

/// A case file (a path that exists) or else a shipped case of that name, with overrides; an
/// InputError naming the argument when it is neither. What `qusi run` and `qusi diagnose` take.
CaseConfig load_case(const std::string& file_or_name, std::span<const CaseOverride> overrides = {});

/// Names of every embedded case, sorted.
std::vector<std::string> case_names();

}  // namespace qusi::cases
