#include "core/model/toml_util.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "core/model/errors.hpp"

namespace qusi::model::toml_util {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  // One row of the dynamic-programming table: row[j] = distance(a[0, i), b[0, j)).
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      const std::size_t subst = diag + (a[i - 1] == b[j - 1] ? 0 : 1);
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, subst});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string_view nearest(std::string_view word, std::span<const std::string_view> candidates) {
  std::string_view best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (std::string_view c : candidates) {
    std::size_t d = edit_distance(word, c);
    // A key written without its unit suffix ("spin" for "spin_rad_s") is far from it by plain
    // edit distance; compare with the candidate's prefix of the word's length, plus one.
    if (c.size() > word.size()) d = std::min(d, edit_distance(word, c.substr(0, word.size())) + 1);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

std::string join(std::span<const std::string_view> words) {
  std::string out;
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (i > 0) out += ", ";
    out += words[i];
  }
  return out;
}

std::string_view type_name(const toml::node& node) noexcept {
  switch (node.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
    case toml::node_type::time:
    case toml::node_type::date_time:
      return "a date/time";
    case toml::node_type::none:
      break;
  }
  return "nothing";
}

int line_of(const toml::node& node) noexcept {
  return static_cast<int>(node.source().begin.line);
}

int line_of(const toml::key& key) noexcept {
  return static_cast<int>(key.source().begin.line);
}

std::string format_number(double value) {
  std::array<char, 64> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  return std::string(buf.data(), res.ptr);
}

std::string basic_string(std::string_view s) {
  std::string out = "\"";
  for (const char ch : s) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) {
      std::array<char, 8> buf{};
      std::snprintf(buf.data(), buf.size(), "\\u%04x", static_cast<unsigned>(ch));
      out += buf.data();
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

Site at(Site site, const toml::node& node) noexcept {
  // A node parsed from another source than the file (a command-line override of a case key,
  // cases/case_config.hpp CaseOverride) is named by that source, which has no line of the file.
  if (const auto& path = node.source().path; path && *path != site.file) {
    site.file = *path;
    site.line = 0;
    return site;
  }
  const int line = line_of(node);
  if (line > 0) site.line = line;
  return site;
}

Site with_key(Site site, std::string_view key) noexcept {
  site.key = key;
  return site;
}

std::string message(const Site& site, std::string_view problem, std::string_view allowed) {
  std::string m(site.file);
  if (site.line > 0) m += ":" + std::to_string(site.line);
  m += ": ";
  if (!site.table.empty()) {
    m += site.table;
    m += ": ";
  }
  if (!site.key.empty()) {
    m += "key '";
    m += site.key;
    m += "': ";
  }
  m += problem;
  if (!allowed.empty()) {
    m += "; allowed: ";
    m += allowed;
  }
  return m;
}

void fail(const Site& site, std::string_view problem, std::string_view allowed) {
  throw InputError(message(site, problem, allowed));
}

namespace {

[[noreturn]] void wrong_type(const toml::node& node, const Site& site, std::string_view expected,
                             std::string_view allowed) {
  fail(at(site, node), "is " + std::string(type_name(node)) + ", expected " + std::string(expected),
       allowed);
}

}  // namespace

double read_number(const toml::node& node, const Site& site, std::string_view allowed) {
  double v = 0.0;
  if (const auto* f = node.as_floating_point()) {
    v = f->get();
  } else if (const auto* i = node.as_integer()) {
    v = static_cast<double>(i->get());
  } else {
    wrong_type(node, site, "a number", allowed);
  }
  if (!std::isfinite(v)) fail(at(site, node), "is " + format_number(v) + " (not finite)", allowed);
  return v;
}

std::int64_t read_integer(const toml::node& node, const Site& site, std::string_view allowed) {
  if (const auto* i = node.as_integer()) return i->get();
  wrong_type(node, site, "an integer", allowed);
}

bool read_bool(const toml::node& node, const Site& site) {
  if (const auto* b = node.as_boolean()) return b->get();
  wrong_type(node, site, "a boolean", "true or false");
}

const std::string& read_string(const toml::node& node, const Site& site, std::string_view allowed) {
  if (const auto* s = node.as_string()) return s->get();
  wrong_type(node, site, "a string", allowed);
}

const toml::table& read_table(const toml::node& node, const Site& site, std::string_view allowed) {
  if (const auto* t = node.as_table()) return *t;
  wrong_type(node, site, "a table", allowed);
}

std::size_t read_name(const toml::node& node, std::span<const std::string_view> names,
                      const Site& site) {
  const std::string allowed = "one of " + join(names);
  const std::string& s = read_string(node, site, allowed);
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (names[k] == s) return k;
  }
  fail(
      at(site, node),
      "\"" + s + "\" is not a valid name; did you mean \"" + std::string(nearest(s, names)) + "\"?",
      allowed);
}

void check_keys(const toml::table& t, std::span<const std::string_view> keys, const Site& site) {
  // toml++ iterates keys in sorted order: report the unknown key that comes first in the file.
  const toml::key* first = nullptr;
  for (auto&& [k, v] : t) {
    if (std::find(keys.begin(), keys.end(), k.str()) != keys.end()) continue;
    if (first == nullptr || line_of(k) < line_of(*first)) first = &k;
  }
  if (first == nullptr) return;
  Site s = with_key(site, first->str());
  if (const auto& path = first->source().path; path && *path != site.file) {
    s.file = *path;  // a key added by an override (see at())
    s.line = 0;
  } else if (line_of(*first) > 0) {
    s.line = line_of(*first);
  }
  if (keys.empty()) fail(s, "unknown key; this table takes no keys", "");
  fail(s, "unknown key; did you mean '" + std::string(nearest(first->str(), keys)) + "'?",
       "one of " + join(keys));
}

}  // namespace qusi::model::toml_util
