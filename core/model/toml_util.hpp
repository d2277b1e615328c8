// Shared helpers for the project's TOML readers (case files, element files): the nearest valid
// word for a misspelt one (edit distance), type names for messages, numbers in their shortest
// round-trip form, and typed reads that throw qusi::InputError with one message layout:
//
//     FILE:LINE: TABLE: key 'KEY': PROBLEM; allowed: ALLOWED
//
// (parts that are unknown or empty are left out). Only .cpp files include this header: it brings
// in toml++, which is a private dependency of the libraries that read TOML.
#pragma once

#include <toml++/toml.h>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace qusi::model::toml_util {

/// Levenshtein distance (insertions, deletions and substitutions of single characters).
std::size_t edit_distance(std::string_view a, std::string_view b);

/// The candidate closest to word by edit distance (the first of equals); empty if there is none.
/// A candidate longer than word also counts as one more than word's distance to its prefix of the
/// same length, so that a key written without its unit suffix finds its full name.
std::string_view nearest(std::string_view word, std::span<const std::string_view> candidates);

/// "a, b, c".
std::string join(std::span<const std::string_view> words);

/// "a table", "an integer", "a float", ... for messages.
std::string_view type_name(const toml::node& node) noexcept;

/// 1-based line where a node (or key) starts; 0 if toml++ does not know it.
int line_of(const toml::node& node) noexcept;
int line_of(const toml::key& key) noexcept;

/// Shortest decimal form that reads back to the same double (std::to_chars), e.g. "1", "0.1",
/// "2e+06", "inf", "nan".
std::string format_number(double value);

/// s as a TOML basic string ("..." with \\, \" and control characters escaped), which is also
/// a JSON string.
std::string basic_string(std::string_view s);

/// Where a value sits, for messages.
struct Site {
  std::string_view file;   ///< file name as given to the parser
  std::string_view table;  ///< "[bond]", "[[elements.set]] 2", ...; empty at the top level
  std::string_view key;    ///< empty for a problem with the table itself
  int line = 0;            ///< 0: unknown
};

/// The site with the line of a node (or key). A node whose source is another file than
/// site.file (a command-line override: its source is named after it) gets that source as the
/// file and no line.
Site at(Site site, const toml::node& node) noexcept;
/// The site with another key (the line is kept).
Site with_key(Site site, std::string_view key) noexcept;

/// The message layout above.
std::string message(const Site& site, std::string_view problem, std::string_view allowed);
[[noreturn]] void fail(const Site& site, std::string_view problem, std::string_view allowed);

/// A finite number: a TOML float, or an integer (TOML `1` where `1.0` is meant). Errors name the
/// type found or the non-finite value, and the allowed values.
double read_number(const toml::node& node, const Site& site, std::string_view allowed);
/// A TOML integer (a float is refused, even an integral one).
std::int64_t read_integer(const toml::node& node, const Site& site, std::string_view allowed);
bool read_bool(const toml::node& node, const Site& site);
const std::string& read_string(const toml::node& node, const Site& site, std::string_view allowed);
const toml::table& read_table(const toml::node& node, const Site& site, std::string_view allowed);

/// Index of a string node's value in names; otherwise an error listing every allowed name and
/// suggesting the nearest.
std::size_t read_name(const toml::node& node, std::span<const std::string_view> names,
                      const Site& site);

/// Throws for the key of t that is not in keys and comes first in the file, naming it, the
/// table (site.table), its line and the nearest valid key.
void check_keys(const toml::table& t, std::span<const std::string_view> keys, const Site& site);

}  // namespace qusi::model::toml_util
