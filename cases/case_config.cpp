#include "cases/case_config.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "cases/builders.hpp"
#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/contact_check.hpp"
#include "core/model/element_file.hpp"
#include "core/model/errors.hpp"
#include "core/model/limits.hpp"
#include "core/model/toml_util.hpp"

// The reader is table-driven: every key of a fixed table is one KeyDef (table, key, type,
// allowed values, when it applies, how to read it into a CaseConfig and how to show its value).
// Parsing, effective_parameters() and case_keys() all walk the same list, so a key is named
// once; the free-form tables (time.integrator_options, elements.params, [[elements.set]]) have
// their own small readers.

namespace qusi::cases {

namespace {

namespace tu = model::toml_util;
using contact::VariantName;
using model::Vec2;
using model::Vec3;
using tu::Site;

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- name tables -------------------------------------------------------------------------------

constexpr std::array<VariantName<ElementSource>, 3> kSourceNames{{
    {ElementSource::lattice, "lattice", "the hexagonal lattice generator, [elements.lattice]"},
    {ElementSource::file, "file", "an element file (docs/element-format.md)"},
    {ElementSource::builder, "builder", "a named builder with [elements.params]"},
}};

constexpr std::array<VariantName<model::Motion>, 3> kMotionNames{{
    {model::Motion::free, "free", "integrated"},
    {model::Motion::fixed, "fixed", "immovable"},
    {model::Motion::prescribed, "prescribed",
     "constant body rates from the initial velocity and spin"},
}};

constexpr std::array<VariantName<model::Equations>, 2> kEquationsNames{{
    {model::Equations::rigid, "rigid", "Euler's equations with the gyroscopic term"},
    {model::Equations::paper, "paper", "eq 37 exactly"},
}};

constexpr std::array<VariantName<model::ContainmentPolicy>, 2> kContainmentNames{{
    {model::ContainmentPolicy::stop, "stop", "a fully contained element stops the run"},
    {model::ContainmentPolicy::warn, "warn", "it is reported and the run goes on"},
}};

template <class E>
std::vector<std::string_view> names_of(std::span<const VariantName<E>> table) {
  std::vector<std::string_view> out;
  out.reserve(table.size());
  for (const auto& row : table) out.push_back(row.name);
  return out;
}

std::vector<std::string_view> names_of(std::span<const std::string_view> names) {
  return {names.begin(), names.end()};
}

std::string in_quotes(std::string_view s) {
  return "\"" + std::string(s) + "\"";
}

// ---- value ranges ------------------------------------------------------------------------------

struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;
  bool hi_open = false;

  bool contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string text() const {
    const auto num = [](double v) { return tu::format_number(v); };
    if (lo == -kInf && hi == kInf) return "a finite number";
    if (hi == kInf) return std::string("a number ") + (lo_open ? "> " : ">= ") + num(lo);
    if (lo == -kInf) return std::string("a number ") + (hi_open ? "< " : "<= ") + num(hi);
    return std::string("a number in ") + (lo_open ? "(" : "[") + num(lo) + ", " + num(hi) +
           (hi_open ? ")" : "]");
  }
};

constexpr Range kFinite{};
constexpr Range kPositive{0.0, kInf, true, false};
constexpr Range kNonNegative{0.0, kInf, false, false};
constexpr Range kNegative{-kInf, 0.0, false, true};
constexpr Range kFraction{0.0, 1.0, false, true};         // [0, 1)
constexpr Range kOpenFraction{0.0, 1.0, true, false};     // (0, 1]
constexpr Range kClosedFraction{0.0, 1.0, false, false};  // [0, 1]

// ---- key definitions ---------------------------------------------------------------------------

using Reader = std::function<void(CaseConfig&, const toml::node&, const Site&)>;
using Shower = std::function<std::string(CaseConfig&)>;
using Predicate = std::function<bool(const CaseConfig&)>;

struct KeyDef {
  CaseKey info;
  Predicate applies;  ///< empty: always
  Reader read;
  Shower show;
};

std::string display_path(const std::filesystem::path& p, const std::filesystem::path& base) {
  if (base.empty()) return p.generic_string();
  const std::filesystem::path rel = p.lexically_relative(base);
  return rel.empty() ? p.generic_string() : rel.generic_string();
}

std::string format_array2(const std::array<double, 2>& v) {
  return "[" + tu::format_number(v[0]) + ", " + tu::format_number(v[1]) + "]";
}

std::string lonlat_allowed(std::size_t count) {
  const std::string range = "in degrees, lon in [-180, 360], lat in [-90, 90]";
  return count == 1 ? "[lon, lat] " + range
                    : "an array of " + std::to_string(count) + " [lon, lat] pairs " + range;
}

// out.size() lon/lat points: one [lon, lat] pair for a span of one, else an array of pairs.
void read_lonlat_points(const toml::node& n, const Site& s, std::span<std::array<double, 2>> out) {
  const std::string allowed = lonlat_allowed(out.size());
  const auto pair = [&](const toml::node& p) {
    const toml::array* a = p.as_array();
    if (a == nullptr || a->size() != 2) tu::fail(tu::at(s, p), "is not a [lon, lat] pair", allowed);
    const double lon = tu::read_number(*a->get(0), s, allowed);
    const double lat = tu::read_number(*a->get(1), s, allowed);
    if (lon < -180.0 || lon > 360.0 || lat < -90.0 || lat > 90.0) {
      tu::fail(tu::at(s, p),
               "[" + tu::format_number(lon) + ", " + tu::format_number(lat) + "] is out of range",
               allowed);
    }
    return std::array<double, 2>{lon, lat};
  };
  if (out.size() == 1) {
    out[0] = pair(n);
    return;
  }
  const toml::array* a = n.as_array();
  if (a == nullptr || a->size() != out.size()) {
    tu::fail(tu::at(s, n),
             a == nullptr ? "is not an array" : "has " + std::to_string(a->size()) + " entries",
             allowed);
  }
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = pair(*a->get(k));
}

// Appends definitions for one table at a time; `table`, `condition` and `applies` hold for every
// key added until they are changed.
struct Defs {
  std::vector<KeyDef> list;
  std::string table;
  std::string condition;
  Predicate applies;

  void begin(std::string_view t) {
    table = std::string(t);
    condition.clear();
    applies = nullptr;
  }

  KeyDef& add(std::string_view key, std::string type, std::string allowed, Reader read,
              Shower show) {
    KeyDef d;
    d.info = {table, std::string(key), std::move(type), std::move(allowed), false, condition};
    d.applies = applies;
    d.read = std::move(read);
    d.show = std::move(show);
    list.push_back(std::move(d));
    return list.back();
  }

  /// A number in range; `allowed` overrides the range's text where another module checks the
  /// range (forcing fields: make_forcing_field).
  KeyDef& number(std::string_view key, Range range, std::function<double&(CaseConfig&)> ref,
                 std::string allowed = {}) {
    if (allowed.empty()) allowed = range.text();
    return add(
        key, "number", allowed,
        [range, ref, allowed](CaseConfig& c, const toml::node& n, const Site& s) {
          const double v = tu::read_number(n, s, allowed);
          if (!range.contains(v)) {
            tu::fail(tu::at(s, n), tu::format_number(v) + " is out of range", allowed);
          }
          ref(c) = v;
        },
        [ref](CaseConfig& c) { return tu::format_number(ref(c)); });
  }

  template <class T>
  KeyDef& integer(std::string_view key, std::int64_t lo, std::int64_t hi,
                  std::function<T&(CaseConfig&)> ref) {
    // hi at the type's own limit means "no upper bound" for the message.
    constexpr auto type_max = static_cast<std::int64_t>(std::min<std::uint64_t>(
        static_cast<std::uint64_t>(std::numeric_limits<T>::max()),
        static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())));
    const std::string allowed =
        hi >= type_max ? "an integer >= " + std::to_string(lo)
                       : "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    return add(
        key, "integer", allowed,
        [lo, hi, ref, allowed](CaseConfig& c, const toml::node& n, const Site& s) {
          const std::int64_t v = tu::read_integer(n, s, allowed);
          if (v < lo || v > hi)
            tu::fail(tu::at(s, n), std::to_string(v) + " is out of range", allowed);
          ref(c) = static_cast<T>(v);
        },
        [ref](CaseConfig& c) { return std::to_string(ref(c)); });
  }

  KeyDef& boolean(std::string_view key, std::function<bool&(CaseConfig&)> ref) {
    return add(
        key, "boolean", "true or false",
        [ref](CaseConfig& c, const toml::node& n, const Site& s) { ref(c) = tu::read_bool(n, s); },
        [ref](CaseConfig& c) { return std::string(ref(c) ? "true" : "false"); });
  }

  /// One of a list of names; set receives the index into names.
  KeyDef& name(std::string_view key, std::vector<std::string_view> names,
               std::function<void(CaseConfig&, std::size_t)> set,
               std::function<std::string_view(CaseConfig&)> get) {
    std::string allowed = "one of " + tu::join(names);
    return add(
        key, "name", std::move(allowed),
        [names, set](CaseConfig& c, const toml::node& n, const Site& s) {
          set(c, tu::read_name(n, names, s));
        },
        [get](CaseConfig& c) { return std::string(get(c)); });
  }

  template <class E>
  KeyDef& variant(std::string_view key, std::span<const VariantName<E>> table_,
                  std::function<E&(CaseConfig&)> ref) {
    return name(
        key, names_of(table_),
        [table_, ref](CaseConfig& c, std::size_t k) { ref(c) = table_[k].value; },
        [table_, ref](CaseConfig& c) { return contact::variant_name(table_, ref(c)); });
  }

  /// A string; `problem` returns what is wrong with a value, or nothing.
  KeyDef& text(std::string_view key, std::string allowed,
               std::function<std::string&(CaseConfig&)> ref,
               std::function<std::optional<std::string>(const std::string&)> problem) {
    return add(
        key, "string", allowed,
        [allowed, ref, problem](CaseConfig& c, const toml::node& n, const Site& s) {
          const std::string& v = tu::read_string(n, s, allowed);
          if (problem) {
            if (auto p = problem(v)) tu::fail(tu::at(s, n), *p, allowed);
          }
          ref(c) = v;
        },
        [ref](CaseConfig& c) { return ref(c); });
  }

  /// `count` lon/lat points in degrees: one [lon, lat] pair (count 1) or an array of `count`
  /// pairs; lon in [-180, 360], lat in [-90, 90].
  KeyDef& lonlat(std::string_view key, std::size_t count,
                 std::function<std::span<std::array<double, 2>>(CaseConfig&)> ref) {
    return add(
        key, "array", lonlat_allowed(count),
        [ref](CaseConfig& c, const toml::node& n, const Site& s) {
          read_lonlat_points(n, s, ref(c));
        },
        [ref, count](CaseConfig& c) {
          const std::span<std::array<double, 2>> v = ref(c);
          if (count == 1) return format_array2(v[0]);
          std::string text = "[";
          for (std::size_t k = 0; k < count; ++k) text += (k > 0 ? ", " : "") + format_array2(v[k]);
          return text + "]";
        });
  }

  /// A path to an existing file, relative to the case file's folder.
  KeyDef& input_path(std::string_view key, std::string allowed,
                     std::function<std::filesystem::path&(CaseConfig&)> ref) {
    return add(
        key, "path", allowed,
        [allowed, ref](CaseConfig& c, const toml::node& n, const Site& s) {
          const std::string& v = tu::read_string(n, s, allowed);
          if (v.empty()) tu::fail(tu::at(s, n), "is empty", allowed);
          const std::filesystem::path p = c.base_dir / std::filesystem::path(v);
          std::error_code ec;
          if (!std::filesystem::is_regular_file(p, ec)) {
            tu::fail(tu::at(s, n),
                     in_quotes(v) + " is not a file (looked for " + in_quotes(p.string()) + ")",
                     allowed);
          }
          ref(c) = p;
        },
        [ref](CaseConfig& c) { return display_path(ref(c), c.base_dir); });
  }
};

// eq 17-18, 27-29 strength keys, shared by [bond] and [coast.strength].
void strength_keys(Defs& d, const std::function<contact::Strength&(CaseConfig&)>& s) {
  d.number("compressive_strength_Pa", kPositive,
           [s](CaseConfig& c) -> double& { return s(c).compressive_Pa; });
  d.number("tensile_strength_Pa", kNegative,
           [s](CaseConfig& c) -> double& { return s(c).tensile_Pa; });
  d.number("friction_coefficient", kNonNegative,
           [s](CaseConfig& c) -> double& { return s(c).friction_coefficient; });
  d.number("failure_rate_per_s", kNonNegative,
           [s](CaseConfig& c) -> double& { return s(c).failure_rate_per_s; });
  d.variant<contact::DurabilityMode>(
      "durability_mode", contact::durability_mode_names(),
      [s](CaseConfig& c) -> contact::DurabilityMode& { return s(c).mode; });
  d.number("durability_threshold", kFraction,
           [s](CaseConfig& c) -> double& { return s(c).threshold; });
}

// [forcing.<field>]: kind, turning angle and the keys of each kind (core/model/forcing_field.hpp;
// ranges are checked by make_forcing_field, the allowed texts are docs/forcing-format.md's).
void forcing_keys(Defs& d, std::string_view field_name, model::FieldConfig CaseConfig::*field) {
  using model::FieldKind;
  d.begin("forcing." + std::string(field_name));
  d.name(
      "kind", names_of(model::kFieldKindNames),
      [field](CaseConfig& c, std::size_t k) {
        (c.*field).kind = *model::field_kind_from_string(model::kFieldKindNames[k]);
      },
      [field](CaseConfig& c) { return model::to_string((c.*field).kind); });
  d.number(
      "turning_angle_deg", kFinite,
      [field](CaseConfig& c) -> double& { return (c.*field).turning_angle_deg; },
      "a number in [-180, 180]");
  const auto when = [&](FieldKind kind) {
    d.condition = "kind = " + in_quotes(model::to_string(kind));
    d.applies = [field, kind](const CaseConfig& c) { return (c.*field).kind == kind; };
  };
  when(FieldKind::uniform);
  d.number("east", kFinite, [field](CaseConfig& c) -> double& { return (c.*field).uniform.east; });
  d.number("north", kFinite,
           [field](CaseConfig& c) -> double& { return (c.*field).uniform.north; });
  when(FieldKind::eddy);
  d.number("centre_lon_deg", kFinite,
           [field](CaseConfig& c) -> double& { return (c.*field).eddy.centre_lon_deg; });
  d.number(
      "centre_lat_deg", kFinite,
      [field](CaseConfig& c) -> double& { return (c.*field).eddy.centre_lat_deg; },
      "a number in [-90, 90]");
  d.number(
       "core_radius_m", kFinite,
       [field](CaseConfig& c) -> double& { return (c.*field).eddy.core_radius_m; }, "a number > 0")
      .info.required = true;
  d.number(
      "peak", kFinite, [field](CaseConfig& c) -> double& { return (c.*field).eddy.peak; },
      "a number >= 0");
  d.name(
      "sense", names_of(model::kEddySenseNames),
      [field](CaseConfig& c, std::size_t k) {
        (c.*field).eddy.sense = *model::eddy_sense_from_string(model::kEddySenseNames[k]);
      },
      [field](CaseConfig& c) { return model::to_string((c.*field).eddy.sense); });
  d.name(
      "profile", names_of(model::kEddyProfileNames),
      [field](CaseConfig& c, std::size_t k) {
        (c.*field).eddy.profile = *model::eddy_profile_from_string(model::kEddyProfileNames[k]);
      },
      [field](CaseConfig& c) { return model::to_string((c.*field).eddy.profile); });
  when(FieldKind::shear);
  d.number("east_at_ref", kFinite,
           [field](CaseConfig& c) -> double& { return (c.*field).shear.east_at_ref; });
  d.number("east_rate_per_m", kFinite,
           [field](CaseConfig& c) -> double& { return (c.*field).shear.east_rate_per_m; });
  d.number("north", kFinite, [field](CaseConfig& c) -> double& { return (c.*field).shear.north; });
  d.number(
      "ref_lat_deg", kFinite,
      [field](CaseConfig& c) -> double& { return (c.*field).shear.ref_lat_deg; },
      "a number in [-90, 90]");
  when(FieldKind::gridded);
  d.input_path("file", "an HDF5 forcing file (docs/forcing-format.md), relative to the case file",
               [field](CaseConfig& c) -> std::filesystem::path& { return (c.*field).gridded.file; })
      .info.required = true;
  when(FieldKind::netcdf);
  d.input_path("file",
               "a netCDF-4 file (docs/forcing-format.md, CF-netCDF files), relative to the case "
               "file",
               [field](CaseConfig& c) -> std::filesystem::path& { return (c.*field).netcdf.file; })
      .info.required = true;
  const auto variable_name = [](const std::string& v) -> std::optional<std::string> {
    if (v.empty()) return std::string("is empty");
    return std::nullopt;
  };
  d.text(
      "u_variable", "a netCDF variable name, not empty",
      [field](CaseConfig& c) -> std::string& { return (c.*field).netcdf.u_variable; },
      variable_name);
  d.text(
      "v_variable", "a netCDF variable name, not empty",
      [field](CaseConfig& c) -> std::string& { return (c.*field).netcdf.v_variable; },
      variable_name);
  d.integer<std::int64_t>(
      "depth_index", 0, std::numeric_limits<std::int64_t>::max(),
      [field](CaseConfig& c) -> std::int64_t& { return (c.*field).netcdf.depth_index; });
  d.name(
      "masked", names_of(model::kMaskedPointsNames),
      [field](CaseConfig& c, std::size_t k) {
        (c.*field).netcdf.masked = *model::masked_points_from_string(model::kMaskedPointsNames[k]);
      },
      [field](CaseConfig& c) { return model::to_string((c.*field).netcdf.masked); });
}

std::optional<std::string> case_name_problem(const std::string& name) {
  if (name.empty()) return std::string("is empty");
  for (char ch : name) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '.' || ch == '-';
    if (!ok) return in_quotes(name) + " contains '" + std::string(1, ch) + "'";
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> reference_date_problem(const std::string& v) {
  if (v.empty()) return std::nullopt;  // none: time in seconds from the start
  const auto digits = [&](std::size_t at, std::size_t n) {
    int x = 0;
    for (std::size_t k = at; k < at + n; ++k) {
      if (v[k] < '0' || v[k] > '9') return -1;
      x = 10 * x + (v[k] - '0');
    }
    return x;
  };
  const bool date_only = v.size() == 10;
  const bool date_time =
      v.size() == 20 && v[10] == 'T' && v[13] == ':' && v[16] == ':' && v[19] == 'Z';
  if ((!date_only && !date_time) || v[4] != '-' || v[7] != '-') {
    return in_quotes(v) + " is not of the form YYYY-MM-DD or YYYY-MM-DDTHH:MM:SSZ";
  }
  const int year = digits(0, 4), month = digits(5, 2), day = digits(8, 2);
  if (year < 0 || month < 1 || month > 12 || day < 1) {
    return in_quotes(v) + " is not a date (month 01-12, day from 01)";
  }
  const bool leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
  constexpr int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  const int days = kDays[month - 1] + (month == 2 && leap ? 1 : 0);
  if (day > days) {
    return in_quotes(v) + ": month " + std::to_string(month) + " of " + std::to_string(year) +
           " has " + std::to_string(days) + " days";
  }
  if (date_time) {
    const int h = digits(11, 2), mi = digits(14, 2), se = digits(17, 2);
    if (h < 0 || h > 23 || mi < 0 || mi > 59 || se < 0 || se > 59) {
      return in_quotes(v) + " is not a time of day (00:00:00 to 23:59:59)";
    }
  }
  return std::nullopt;
}

std::string cf_reference_date(const std::string& v) {
  if (v.size() == 10) return v + " 00:00:00";
  return v.substr(0, 10) + " " + v.substr(11, 8);
}

namespace {

std::vector<KeyDef> make_defs() {
  Defs d;
  using C = CaseConfig;

  d.begin("case");
  d.text(
       "name", "lowercase letters, digits, '.' and '-', not empty",
       [](C& c) -> std::string& { return c.name; }, case_name_problem)
      .info.required = true;
  d.text(
      "description", "any string", [](C& c) -> std::string& { return c.description; }, nullptr);

  d.begin("time");
  d.number("dt_s", kPositive, [](C& c) -> double& { return c.time.dt_s; }).info.required = true;
  d.number("t_end_s", kPositive, [](C& c) -> double& { return c.time.t_end_s; }).info.required =
      true;
  d.text(
      "integrator", "a stepper name (qusi list integrators), not empty",
      [](C& c) -> std::string& { return c.time.integrator; },
      [](const std::string& v) -> std::optional<std::string> {
        if (v.empty()) return std::string("is empty");
        return std::nullopt;
      });
  d.boolean("force_dt", [](C& c) -> bool& { return c.time.force_dt; });
  d.text(
      "reference_date", "empty (none), YYYY-MM-DD or YYYY-MM-DDTHH:MM:SSZ (UTC)",
      [](C& c) -> std::string& { return c.time.reference_date; }, reference_date_problem);

  d.begin("output");
  d.add(
      "file", "path", "a path for the HDF5 output, relative to the working folder",
      [](C& c, const toml::node& n, const Site& s) {
        constexpr std::string_view allowed =
            "a path for the HDF5 output, relative to the working folder";
        const std::string& v = tu::read_string(n, s, allowed);
        if (v.empty()) tu::fail(tu::at(s, n), "is empty", allowed);
        c.output.file = v;
      },
      [](C& c) { return c.output.file.generic_string(); });
  d.number("interval_s", kNonNegative, [](C& c) -> double& { return c.output.interval_s; });
  d.number("energy_interval_s", kNonNegative,
           [](C& c) -> double& { return c.output.energy_interval_s; });
  d.integer<int>("deflate_level", 0, 9, [](C& c) -> int& { return c.output.deflate_level; });

  d.begin("checks");
  d.number("budget_tolerance", kPositive,
           [](C& c) -> double& { return c.checks.budget_tolerance; });
  d.number("overlap_tolerance", kPositive,
           [](C& c) -> double& { return c.checks.overlap_tolerance; });
  d.boolean("strict", [](C& c) -> bool& { return c.checks.strict; });

  d.begin("elements");
  d.variant<ElementSource>("source", kSourceNames, [](C& c) -> ElementSource& {
     return c.elements.source;
   }).info.required = true;
  d.condition = "source = \"file\"";
  d.applies = [](const C& c) { return c.elements.source == ElementSource::file; };
  d.input_path("file", "an element file (docs/element-format.md), relative to the case file",
               [](C& c) -> std::filesystem::path& { return c.elements.file; })
      .info.required = true;
  d.condition = "source = \"builder\"";
  d.applies = [](const C& c) { return c.elements.source == ElementSource::builder; };
  {
    std::vector<std::string_view> names;
    for (const BuilderInfo& b : builders()) names.push_back(b.name);
    d.name(
         "builder", names,
         [names](C& c, std::size_t k) { c.elements.builder = std::string(names[k]); },
         [](C& c) { return std::string_view(c.elements.builder); })
        .info.required = true;
  }

  d.begin("elements.lattice");
  d.condition = "elements.source = \"lattice\"";
  d.applies = [](const C& c) { return c.elements.source == ElementSource::lattice; };
  // Each at most the element limit; their product is checked once the table is read.
  d.integer<int>("rows", 1, model::kMaxElements,
                 [](C& c) -> int& { return c.elements.lattice.rows; });
  d.integer<int>("cols", 1, model::kMaxElements,
                 [](C& c) -> int& { return c.elements.lattice.cols; });
  d.number("side_m", kPositive, [](C& c) -> double& { return c.elements.lattice.side_m; });
  d.number("centre_lon_deg", Range{-180.0, 360.0},
           [](C& c) -> double& { return c.elements.lattice.centre_lon_deg; });
  d.number("centre_lat_deg", Range{-90.0, 90.0},
           [](C& c) -> double& { return c.elements.lattice.centre_lat_deg; });
  d.number("perturbation", Range{0.0, 0.2, false, true},
           [](C& c) -> double& { return c.elements.lattice.perturbation; });
  d.integer<std::uint64_t>("seed", 0, std::numeric_limits<std::int64_t>::max(),
                           [](C& c) -> std::uint64_t& { return c.elements.lattice.seed; });
  d.number("thickness_m", kPositive,
           [](C& c) -> double& { return c.elements.lattice.material.thickness_m; });
  d.number("density_kg_m3", kPositive,
           [](C& c) -> double& { return c.elements.lattice.material.density_kg_m3; });
  d.number("youngs_modulus_Pa", kPositive,
           [](C& c) -> double& { return c.elements.lattice.material.youngs_modulus_Pa; });
  d.number("shear_modulus_Pa", kPositive,
           [](C& c) -> double& { return c.elements.lattice.material.shear_modulus_Pa; });

  d.begin("planet");
  d.number("radius_m", kPositive, [](C& c) -> double& { return c.params.planet.radius_m; });
  d.number("rotation_rate_rad_s", kFinite,
           [](C& c) -> double& { return c.params.planet.rotation_rate_rad_s; });
  d.number("gravity_m_s2", kNonNegative,
           [](C& c) -> double& { return c.params.planet.gravity_m_s2; });

  d.begin("model");
  d.variant<model::Equations>("equations", kEquationsNames,
                              [](C& c) -> model::Equations& { return c.params.equations; });
  d.boolean("coriolis", [](C& c) -> bool& { return c.params.coriolis; });

  d.begin("drag");
  d.number("air_density_kg_m3", kNonNegative,
           [](C& c) -> double& { return c.params.drag.air_density_kg_m3; });
  d.number("air_drag_coefficient", kNonNegative,
           [](C& c) -> double& { return c.params.drag.air_drag_coefficient; });
  d.number("water_density_kg_m3", kNonNegative,
           [](C& c) -> double& { return c.params.drag.water_density_kg_m3; });
  d.number("water_drag_coefficient", kNonNegative,
           [](C& c) -> double& { return c.params.drag.water_drag_coefficient; });

  d.begin("bond");
  d.variant<contact::BondNormal>("normal", contact::bond_normal_names(),
                                 [](C& c) -> contact::BondNormal& { return c.params.bond.normal; });
  d.variant<contact::BondCouple>("couple", contact::bond_couple_names(),
                                 [](C& c) -> contact::BondCouple& { return c.params.bond.couple; });
  d.number("viscosity_N_s_m3", kNonNegative,
           [](C& c) -> double& { return c.params.bond.viscosity_N_s_m3; });
  strength_keys(d, [](C& c) -> contact::Strength& { return c.params.bond.strength; });
  d.number("alpha", kOpenFraction, [](C& c) -> double& { return c.params.bond.transition.alpha; });
  d.number("beta", kClosedFraction, [](C& c) -> double& { return c.params.bond.transition.beta; });
  d.variant<contact::TransitionRule>(
      "transition", contact::transition_rule_names(),
      [](C& c) -> contact::TransitionRule& { return c.params.bond.transition.rule; });
  d.variant<contact::TransitionDurability>(
      "transition_durability", contact::transition_durability_names(),
      [](C& c) -> contact::TransitionDurability& { return c.params.bond.transition.durability; });
  d.number("detection_rel_tol", Range{0.0, 1.0, true, true},
           [](C& c) -> double& { return c.params.bond.detection_rel_tol; });

  d.begin("collision");
  d.number("friction_coefficient", kNonNegative,
           [](C& c) -> double& { return c.params.collision.friction_coefficient; });
  d.number("viscous_coefficient", kNonNegative,
           [](C& c) -> double& { return c.params.collision.viscous_coefficient; });
  d.variant<contact::FrictionCap>(
      "friction_cap", contact::friction_cap_names(),
      [](C& c) -> contact::FrictionCap& { return c.params.collision.cap; });
  d.variant<contact::FrictionLaw>(
      "friction_law", contact::friction_law_names(),
      [](C& c) -> contact::FrictionLaw& { return c.params.collision.law; });
  d.number("cap_time_s", kNonNegative,
           [](C& c) -> double& { return c.params.collision.cap_time_s; });
  d.number("weakening_gamma", kNonNegative,
           [](C& c) -> double& { return c.params.collision.weakening.gamma; });
  d.number("residual_threshold", kFraction,
           [](C& c) -> double& { return c.params.collision.weakening.residual_threshold; });
  d.variant<model::ContainmentPolicy>(
      "containment", kContainmentNames,
      [](C& c) -> model::ContainmentPolicy& { return c.params.collision.containment; });
  d.number("skin_fraction", kPositive,
           [](C& c) -> double& { return c.params.collision.skin_fraction; });

  d.begin("coast");
  d.boolean("bonded", [](C& c) -> bool& { return c.params.coast.bonded; });
  d.number("friction_coefficient", kNonNegative,
           [](C& c) -> double& { return c.params.coast.friction_coefficient; });
  d.begin("coast.strength");
  strength_keys(d, [](C& c) -> contact::Strength& { return c.params.coast.strength; });

  d.begin("control");
  d.number("target_stress_Pa", kFinite,
           [](C& c) -> double& { return c.params.control.target_stress_Pa; });
  d.number("gain", kNonNegative, [](C& c) -> double& { return c.params.control.gain; });
  d.number("damping_rate_per_s", kNonNegative,
           [](C& c) -> double& { return c.params.control.damping_rate_per_s; });

  // cases/arch_diagnostics.hpp; the keys apply (and the required ones are required) only when
  // the table is given.
  d.begin("diagnostics.arch");
  d.condition = "a [diagnostics.arch] table";
  d.applies = [](const C& c) { return c.arch.enabled; };
  d.lonlat("section_lonlat_deg", 2, [](C& c) {
     return std::span<std::array<double, 2>>(c.arch.section_lonlat_deg);
   }).info.required = true;
  d.lonlat("downstream_lonlat_deg", 1, [](C& c) {
     return std::span<std::array<double, 2>>(&c.arch.downstream_lonlat_deg, 1);
   }).info.required = true;
  d.add(
      "axis_origin_lonlat_deg", "array",
      "[lon, lat] in degrees, lon in [-180, 360], lat in [-90, 90]",
      [](C& c, const toml::node& n, const Site& s) {
        std::array<double, 2> v{};
        read_lonlat_points(n, s, std::span<std::array<double, 2>>(&v, 1));
        c.arch.axis_origin_lonlat_deg = v;
        c.arch.axis_origin_given = true;
      },
      [](C& c) {
        if (c.arch.axis_origin_given) return format_array2(c.arch.axis_origin_lonlat_deg);
        return std::string("(the section's midpoint)");
      });
  d.number("flux_threshold_m2_s", kPositive,
           [](C& c) -> double& { return c.arch.flux_threshold_m2_s; });
  d.number("window_s", kPositive, [](C& c) -> double& { return c.arch.window_s; });
  d.number("min_duration_s", kNonNegative, [](C& c) -> double& { return c.arch.min_duration_s; });
  d.number("stationary_speed_m_s", kPositive,
           [](C& c) -> double& { return c.arch.stationary_speed_m_s; });
  d.number("corridor_half_width_m", kNonNegative,
           [](C& c) -> double& { return c.arch.corridor_half_width_m; });
  d.number("upstream_extent_m", kPositive,
           [](C& c) -> double& { return c.arch.upstream_extent_m; });
  d.integer<int>("bins", 1, 1000, [](C& c) -> int& { return c.arch.bins; });

  forcing_keys(d, "wind", &CaseConfig::wind);
  forcing_keys(d, "ocean", &CaseConfig::ocean);
  forcing_keys(d, "slope", &CaseConfig::slope);

  return std::move(d.list);
}

const std::vector<KeyDef>& key_defs() {
  static const std::vector<KeyDef> defs = make_defs();
  return defs;
}

// The spatial selectors of [[elements.set]]: what an error message allows.
constexpr std::string_view kLonRangeAllowed =
    "[west, east] in degrees, each in [-180, 360]: the longitudes from west eastwards to east";
constexpr std::string_view kLatRangeAllowed =
    "[south, north] in degrees, -90 <= south <= north <= 90";
constexpr std::string_view kPolygonAllowed =
    "a closed ring [[lon, lat], ...] of at least 4 points in degrees (the first repeated at the "
    "end; lon in [-180, 360], lat in [-90, 90]) within one hemisphere";

// [[elements.set]] keys (their own reader: they fill an ElementSet, not the CaseConfig).
const std::vector<CaseKey>& set_keys() {
  static const std::vector<CaseKey> keys = [] {
    const std::string cond = "elements, or any of the other selectors (all must hold)";
    const auto names = [](auto table) { return "one of " + tu::join(names_of(table)); };
    return std::vector<CaseKey>{
        {"elements.set", "elements", "array", "a non-empty array of element indices >= 0", false,
         cond},
        {"elements.set", "group", "integer", "an integer >= 0", false, cond},
        {"elements.set", "of_kind", "name", names(element_kind_names()), false, cond},
        {"elements.set", "lon_range_deg", "array", std::string(kLonRangeAllowed), false, cond},
        {"elements.set", "lat_range_deg", "array", std::string(kLatRangeAllowed), false, cond},
        {"elements.set", "lonlat_polygon_deg", "array", std::string(kPolygonAllowed), false, cond},
        {"elements.set", "kind", "name", names(element_kind_names()), false, ""},
        {"elements.set", "new_group", "integer", "an integer >= 0", false, ""},
        {"elements.set", "motion", "name", names(motion_names()), false, ""},
        {"elements.set", "velocity_en_m_s", "array", "[east, north], finite numbers", false, ""},
        {"elements.set", "spin_rad_s", "number", "a finite number", false, ""},
        {"elements.set", "bond", "boolean", "true or false", false, ""},
    };
  }();
  return keys;
}

// ---- tables ------------------------------------------------------------------------------------

enum class Special : std::uint8_t {
  none,
  integrator_options,
  builder_params,
  element_sets,
  forcing
};

struct TableDef {
  std::string_view path;
  std::vector<std::string_view> subtables;
  Special special = Special::none;
};

// In the documented order (docs/case-format.md); parents before their subtables.
const std::vector<TableDef>& table_defs() {
  static const std::vector<TableDef> tables = {
      {"case", {}},
      {"time", {"integrator_options"}},
      {"time.integrator_options", {}, Special::integrator_options},
      {"output", {}},
      {"checks", {}},
      {"elements", {"params", "lattice", "set"}},
      {"elements.params", {}, Special::builder_params},
      {"elements.lattice", {}},
      {"elements.set", {}, Special::element_sets},
      {"planet", {}},
      {"model", {}},
      {"drag", {}},
      {"bond", {}},
      {"collision", {}},
      {"coast", {"strength"}},
      {"coast.strength", {}},
      {"control", {}},
      {"diagnostics", {"arch"}},
      {"diagnostics.arch", {}},
      {"forcing", {"wind", "ocean", "slope"}},
      {"forcing.wind", {}, Special::forcing},
      {"forcing.ocean", {}, Special::forcing},
      {"forcing.slope", {}, Special::forcing},
  };
  return tables;
}

std::vector<std::string_view> top_level_tables() {
  std::vector<std::string_view> out;
  for (const TableDef& t : table_defs()) {
    if (t.path.find('.') == std::string_view::npos) out.push_back(t.path);
  }
  return out;
}

// The node at a dotted path, or nullptr if a part is missing or not a table (parents are read
// first and report a wrong type themselves).
const toml::node* lookup(const toml::table& root, std::string_view path) {
  const toml::table* t = &root;
  while (true) {
    const std::size_t dot = path.find('.');
    const toml::node* n = t->get(path.substr(0, dot));
    if (n == nullptr || dot == std::string_view::npos) return n;
    t = n->as_table();
    if (t == nullptr) return nullptr;
    path.remove_prefix(dot + 1);
  }
}

std::string table_label(std::string_view path) {
  return "[" + std::string(path) + "]";
}

const BuilderInfo* find_builder(std::string_view name) {
  for (const BuilderInfo& b : builders()) {
    if (b.name == name) return &b;
  }
  return nullptr;
}

std::string format_pair(const Vec2& v) {
  return "[" + tu::format_number(v.x()) + ", " + tu::format_number(v.y()) + "]";
}

// ---- the reader --------------------------------------------------------------------------------

class Parser {
 public:
  Parser(CaseConfig& c, const toml::table& root, std::string file, bool program_elements)
      : c_(c), root_(root), file_(std::move(file)), program_elements_(program_elements) {}

  void run() {
    const std::vector<std::string_view> top = top_level_tables();
    tu::check_keys(root_, top, Site{file_, "top level", {}, 0});
    for (const TableDef& t : table_defs()) read_table(t);
  }

 private:
  void read_table(const TableDef& def) {
    const std::string label = table_label(def.path);
    const toml::node* node = lookup(root_, def.path);
    Site site{file_, label, {}, 0};
    if (program_elements_ && (def.path == "elements" || def.path.rfind("elements.", 0) == 0)) {
      if (node != nullptr) {
        tu::fail(tu::at(site, *node), "the elements of this case come from the program",
                 "no [elements] table (give the elements' properties with the elements)");
      }
      return;
    }
    if (def.special == Special::element_sets) {
      if (node != nullptr) read_sets(*node);
      return;
    }
    const toml::table* t = nullptr;
    if (node != nullptr) {
      t = &tu::read_table(*node, site, "a " + label + " table");
      site = tu::at(site, *t);  // its line, or the override that made it
    }
    if (def.path == "coast.strength") {
      // Coast bonds have their own strength (Sect. 2.5); a key not given takes [bond]'s value.
      c_.params.coast.strength = c_.params.bond.strength;
    }
    if (def.path == "elements.params" || def.path == "elements.lattice") {
      const ElementSource wanted =
          def.path == "elements.params" ? ElementSource::builder : ElementSource::lattice;
      if (t != nullptr && c_.elements.source != wanted) {
        tu::fail(
            site,
            "this table applies only with elements.source = " +
                in_quotes(contact::variant_name<ElementSource>(kSourceNames, wanted)) +
                " (elements.source is " +
                in_quotes(contact::variant_name<ElementSource>(kSourceNames, c_.elements.source)) +
                ")",
            "");
      }
    }
    switch (def.special) {
      case Special::integrator_options:
        if (t != nullptr) read_integrator_options(*t, site);
        return;
      case Special::builder_params:
        if (t != nullptr) read_builder_params(*t, site);
        return;
      default:
        break;
    }
    if (def.path == "diagnostics.arch") c_.arch.enabled = t != nullptr;
    read_keys(def, t, site);
    if (def.path == "elements.lattice" && c_.elements.source == ElementSource::lattice) {
      check_lattice_size(site);
    }
    if (def.special == Special::forcing) check_forcing(def.path, t, site);
    if (def.path == "output" && c_.output.file.empty()) c_.output.file = c_.name + ".h5";
  }

  void read_keys(const TableDef& def, const toml::table* t, const Site& site) {
    std::vector<const KeyDef*> defs;
    std::vector<std::string_view> keys;
    for (const KeyDef& k : key_defs()) {
      if (k.info.table != def.path) continue;
      defs.push_back(&k);
      if (std::find(keys.begin(), keys.end(), k.info.key) == keys.end()) keys.push_back(k.info.key);
    }
    keys.insert(keys.end(), def.subtables.begin(), def.subtables.end());
    if (t != nullptr) tu::check_keys(*t, keys, site);
    for (const KeyDef* k : defs) {
      const toml::node* n = t != nullptr ? t->get(k->info.key) : nullptr;
      const Site ks = tu::with_key(site, k->info.key);
      if (k->applies && !k->applies(c_)) {
        const bool other_applies = std::any_of(defs.begin(), defs.end(), [&](const KeyDef* o) {
          return o->info.key == k->info.key && (!o->applies || o->applies(c_));
        });
        if (n != nullptr && !other_applies) {
          tu::fail(tu::at(ks, *n), "does not apply here: only with " + k->info.condition,
                   "leave it out, or change what it depends on");
        }
        continue;
      }
      if (n != nullptr) {
        k->read(c_, *n, ks);
      } else if (k->info.required) {
        tu::fail(ks, "missing (required)", k->info.allowed);
      }
    }
  }

  // The element count is bounded before anything is built (core/model/limits.hpp); rows and
  // cols are each at most kMaxElements, so the 64-bit product cannot overflow.
  void check_lattice_size(const Site& site) const {
    const HexLatticeSpec& l = c_.elements.lattice;
    const std::int64_t count = std::int64_t{l.rows} * std::int64_t{l.cols};
    if (count > model::kMaxElements) {
      tu::fail(site,
               "rows x cols = " + std::to_string(l.rows) + " x " + std::to_string(l.cols) + " = " +
                   std::to_string(count) + " elements is too many",
               "at most " + std::to_string(model::kMaxElements) + " elements (rows x cols)");
    }
  }

  void read_integrator_options(const toml::table& t, const Site& site) {
    for (auto&& [k, v] : t) {
      const Site ks = tu::at(tu::with_key(site, k.str()), v);
      std::string value;
      if (const auto* s = v.as_string()) {
        value = s->get();
      } else if (const auto* i = v.as_integer()) {
        value = std::to_string(i->get());
      } else if (v.is_floating_point()) {
        value = tu::format_number(tu::read_number(v, ks, "a finite number"));
      } else if (const auto* b = v.as_boolean()) {
        value = b->get() ? "true" : "false";
      } else {
        tu::fail(ks, "is " + std::string(tu::type_name(v)) + ", expected a string or a number",
                 "a string, number or boolean (the stepper checks the value)");
      }
      c_.time.integrator_options[std::string(k.str())] = value;
    }
  }

  void read_builder_params(const toml::table& t, const Site& site) {
    const BuilderInfo* b = find_builder(c_.elements.builder);
    std::vector<std::string_view> names;
    for (const BuilderParamInfo& p : b->params) names.push_back(p.name);
    tu::check_keys(t, names, site);
    for (auto&& [k, v] : t) {
      const Site ks = tu::with_key(site, k.str());
      const BuilderParamInfo* info = nullptr;
      for (const BuilderParamInfo& p : b->params) {
        if (p.name == k.str()) info = &p;
      }
      if (info->max_count > 0) {
        // A count: a TOML integer in range (a float such as 1.5 or 2.0 is refused, never rounded).
        const std::string allowed = "an integer in [1, " + std::to_string(info->max_count) + "]";
        const std::int64_t n = tu::read_integer(v, ks, allowed);
        if (n < 1 || n > info->max_count) {
          tu::fail(tu::at(ks, v), std::to_string(n) + " is out of range", allowed);
        }
        c_.elements.builder_params[std::string(k.str())] = static_cast<double>(n);
        continue;
      }
      c_.elements.builder_params[std::string(k.str())] =
          tu::read_number(v, ks, "a finite number (see the builder's parameter list)");
    }
  }

  void read_sets(const toml::node& node) {
    const Site site{file_, "[[elements.set]]", {}, tu::line_of(node)};
    const toml::array* a = node.as_array();
    if (a == nullptr || (!a->empty() && !a->is_array_of_tables())) {
      tu::fail(site,
               "is " + std::string(tu::type_name(node)) + ", expected [[elements.set]] tables",
               "one or more [[elements.set]] tables");
    }
    std::vector<std::string_view> keys;
    for (const CaseKey& k : set_keys()) keys.push_back(k.key);
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::table& t = *a->get(i)->as_table();
      const std::string label = "[[elements.set]] " + std::to_string(i);
      Site s{file_, label, {}, tu::line_of(t)};
      tu::check_keys(t, keys, s);
      c_.elements.sets.push_back(read_set(t, s));
    }
  }

  static ElementSet read_set(const toml::table& t, const Site& s) {
    ElementSet set;
    set.line = s.line;
    const toml::node* elements = t.get("elements");
    const toml::node* group = t.get("group");
    constexpr std::string_view select_allowed =
        "elements = [indices], or any of group, of_kind, lon_range_deg, lat_range_deg, "
        "lonlat_polygon_deg (an element is selected when it meets all of them)";
    constexpr std::array<std::string_view, 5> selectors{"group", "of_kind", "lon_range_deg",
                                                        "lat_range_deg", "lonlat_polygon_deg"};
    const toml::node* first_selector = nullptr;
    std::string_view first_selector_key;
    for (std::string_view k : selectors) {
      if (const toml::node* n = t.get(k); n != nullptr && first_selector == nullptr) {
        first_selector = n;
        first_selector_key = k;
      }
    }
    if (elements == nullptr && first_selector == nullptr) {
      tu::fail(tu::with_key(s, "elements"), "missing (required: which elements the set changes)",
               select_allowed);
    }
    if (elements != nullptr && first_selector != nullptr) {
      tu::fail(tu::at(tu::with_key(s, first_selector_key), *first_selector),
               "given together with 'elements'", select_allowed);
    }
    const auto index = [](const toml::node& n, const Site& ks, std::string_view allowed) {
      const std::int64_t v = tu::read_integer(n, ks, allowed);
      if (v < 0 || v > std::numeric_limits<int>::max()) {
        tu::fail(tu::at(ks, n), std::to_string(v) + " is out of range", allowed);
      }
      return static_cast<int>(v);
    };
    if (elements != nullptr) {
      constexpr std::string_view allowed = "a non-empty array of element indices >= 0";
      const Site ks = tu::at(tu::with_key(s, "elements"), *elements);
      const toml::array* ea = elements->as_array();
      if (ea == nullptr) {
        tu::fail(ks, "is " + std::string(tu::type_name(*elements)) + ", expected an array",
                 allowed);
      }
      if (ea->empty()) tu::fail(ks, "is empty", allowed);
      for (const toml::node& e : *ea) set.elements.push_back(index(e, ks, allowed));
    }
    if (group != nullptr) {
      set.group = index(*group, tu::at(tu::with_key(s, "group"), *group), "an integer >= 0");
    }
    if (const toml::node* n = t.get("of_kind")) {
      const auto names = names_of(element_kind_names());
      set.of_kind =
          element_kind_names()[tu::read_name(*n, names, tu::with_key(s, "of_kind"))].value;
    }
    // A [lon, lat]-like pair of numbers, each checked against [lo0, hi0] and [lo1, hi1].
    const auto read_pair = [](const toml::node& n, const Site& ks, std::string_view allowed,
                              std::array<double, 4> bounds) {
      const toml::array* a = n.as_array();
      if (a == nullptr || a->size() != 2) {
        tu::fail(tu::at(ks, n),
                 a == nullptr ? "is " + std::string(tu::type_name(n)) + ", expected an array"
                              : "has " + std::to_string(a->size()) + " entries, expected 2",
                 allowed);
      }
      std::array<double, 2> v{tu::read_number(*a->get(0), ks, allowed),
                              tu::read_number(*a->get(1), ks, allowed)};
      for (int k = 0; k < 2; ++k) {
        if (v[k] < bounds[2 * k] || v[k] > bounds[2 * k + 1]) {
          tu::fail(tu::at(ks, n), tu::format_number(v[k]) + " is out of range", allowed);
        }
      }
      return v;
    };
    if (const toml::node* n = t.get("lon_range_deg")) {
      set.lon_range_deg = read_pair(*n, tu::with_key(s, "lon_range_deg"), kLonRangeAllowed,
                                    {-180.0, 360.0, -180.0, 360.0});
    }
    if (const toml::node* n = t.get("lat_range_deg")) {
      const Site ks = tu::with_key(s, "lat_range_deg");
      set.lat_range_deg = read_pair(*n, ks, kLatRangeAllowed, {-90.0, 90.0, -90.0, 90.0});
      if ((*set.lat_range_deg)[0] > (*set.lat_range_deg)[1]) {
        tu::fail(tu::at(ks, *n), "south is north of north", kLatRangeAllowed);
      }
    }
    if (const toml::node* n = t.get("lonlat_polygon_deg")) {
      const Site ks = tu::at(tu::with_key(s, "lonlat_polygon_deg"), *n);
      const toml::array* a = n->as_array();
      if (a == nullptr) {
        tu::fail(ks, "is " + std::string(tu::type_name(*n)) + ", expected an array",
                 kPolygonAllowed);
      }
      for (const toml::node& p : *a) {
        set.lonlat_polygon_deg.push_back(
            read_pair(p, ks, kPolygonAllowed, {-180.0, 360.0, -90.0, 90.0}));
      }
      if (set.lonlat_polygon_deg.size() < 4) {
        tu::fail(ks, "has " + std::to_string(set.lonlat_polygon_deg.size()) + " points",
                 kPolygonAllowed);
      }
      if (set.lonlat_polygon_deg.front() != set.lonlat_polygon_deg.back()) {
        tu::fail(ks, "is not closed (the last point is not the first)", kPolygonAllowed);
      }
    }
    if (const toml::node* n = t.get("kind")) {
      const auto names = names_of(element_kind_names());
      set.kind = element_kind_names()[tu::read_name(*n, names, tu::with_key(s, "kind"))].value;
    }
    if (const toml::node* n = t.get("new_group")) {
      set.new_group = index(*n, tu::at(tu::with_key(s, "new_group"), *n), "an integer >= 0");
    }
    if (const toml::node* n = t.get("motion")) {
      const auto names = names_of(motion_names());
      set.motion = motion_names()[tu::read_name(*n, names, tu::with_key(s, "motion"))].value;
    }
    if (const toml::node* n = t.get("velocity_en_m_s")) {
      constexpr std::string_view allowed = "[east, north], finite numbers";
      const Site ks = tu::at(tu::with_key(s, "velocity_en_m_s"), *n);
      const toml::array* va = n->as_array();
      if (va == nullptr || va->size() != 2) {
        tu::fail(ks,
                 va == nullptr ? "is " + std::string(tu::type_name(*n)) + ", expected an array"
                               : "has " + std::to_string(va->size()) + " entries, expected 2",
                 allowed);
      }
      set.velocity_en_m_s = Vec2(tu::read_number(*va->get(0), ks, allowed),
                                 tu::read_number(*va->get(1), ks, allowed));
    }
    if (const toml::node* n = t.get("spin_rad_s")) {
      set.spin_rad_s = tu::read_number(*n, tu::with_key(s, "spin_rad_s"), "a finite number");
    }
    if (const toml::node* n = t.get("bond")) set.bond = tu::read_bool(*n, tu::with_key(s, "bond"));
    return set;
  }

  // Build an analytic field once so that its ranges are checked with the case file's name and a
  // line; gridded files are only checked for existence here and loaded by make_world_spec.
  void check_forcing(std::string_view path, const toml::table* t, const Site& site) {
    model::FieldConfig& f = path == "forcing.wind"    ? c_.wind
                            : path == "forcing.ocean" ? c_.ocean
                                                      : c_.slope;
    f.radius_m = c_.params.planet.radius_m;
    if (f.kind == model::FieldKind::gridded) return;
    if (f.kind == model::FieldKind::netcdf) {
      // Checked here, with the case file's name, before the file is opened by make_world_spec.
      f.netcdf.reference_date = c_.time.reference_date;
      if (c_.time.reference_date.empty()) {
        tu::fail(site,
                 "kind = \"netcdf\" needs time.reference_date (the UTC date of model time t = 0; "
                 "the file's times are converted to seconds since it)",
                 "set time.reference_date = \"YYYY-MM-DD\" or \"YYYY-MM-DDTHH:MM:SSZ\"");
      }
      for (const char* key : {"u_variable", "v_variable"}) {
        const std::string& v =
            std::string_view(key) == "u_variable" ? f.netcdf.u_variable : f.netcdf.v_variable;
        if (v.empty()) {
          tu::fail(tu::with_key(site, key),
                   "missing (required: the " + f.label + " field has no default netCDF variable)",
                   "a netCDF variable name, not empty");
        }
      }
      return;
    }
    try {
      (void)model::make_forcing_field(f);
    } catch (const InputError& e) {
      // make_forcing_field names "<label>.<kind>.<key>" or "<label>.<key>": find that key's line.
      Site s = site;
      const std::string what = e.what();
      if (t != nullptr) {
        for (auto&& [k, v] : *t) {
          const std::string a = f.label + "." + std::string(model::to_string(f.kind)) + "." +
                                std::string(k.str()) + " ";
          const std::string b = f.label + "." + std::string(k.str()) + " ";
          if (what.rfind(a, 0) == 0 || what.rfind(b, 0) == 0) s = tu::at(s, v);
        }
      }
      tu::fail(s, what, "");
    }
  }

  CaseConfig& c_;
  const toml::table& root_;
  std::string file_;
  bool program_elements_ = false;  ///< [elements] must be absent (parse_case_settings)
};

}  // namespace

// ---- public API --------------------------------------------------------------------------------

std::span<const contact::VariantName<ElementSource>> element_source_names() noexcept {
  return kSourceNames;
}

std::span<const contact::VariantName<model::ElementKind>> element_kind_names() noexcept {
  using model::ElementKind;
  static const std::array<VariantName<ElementKind>, 3> names{{
      {ElementKind::ice, model::to_string(ElementKind::ice), "free floe element"},
      {ElementKind::coast, model::to_string(ElementKind::coast), "immovable boundary element"},
      {ElementKind::control, model::to_string(ElementKind::control),
       "stress-controlled boundary element"},
  }};
  return names;
}

std::span<const contact::VariantName<model::Motion>> motion_names() noexcept {
  return kMotionNames;
}

std::span<const contact::VariantName<model::Equations>> equations_names() noexcept {
  return kEquationsNames;
}

std::span<const contact::VariantName<model::ContainmentPolicy>> containment_names() noexcept {
  return kContainmentNames;
}

std::span<const CaseKey> case_keys() {
  static const std::vector<CaseKey> keys = [] {
    std::vector<CaseKey> out;
    for (const TableDef& t : table_defs()) {
      if (t.special == Special::element_sets) {
        out.insert(out.end(), set_keys().begin(), set_keys().end());
      }
      for (const KeyDef& k : key_defs()) {
        if (k.info.table == t.path) out.push_back(k.info);
      }
    }
    return out;
  }();
  return keys;
}

std::vector<std::pair<std::string, std::string>> CaseConfig::effective_parameters() const {
  CaseConfig c = *this;  // the shared accessors take a mutable config; nothing is changed
  std::vector<std::pair<std::string, std::string>> out;
  for (const TableDef& t : table_defs()) {
    const std::string prefix = std::string(t.path) + ".";
    switch (t.special) {
      case Special::integrator_options:
        for (const auto& [k, v] : c.time.integrator_options) out.emplace_back(prefix + k, v);
        continue;
      case Special::builder_params:
        if (c.elements.source != ElementSource::builder) continue;
        if (const BuilderInfo* b = find_builder(c.elements.builder)) {
          for (const BuilderParamInfo& p : b->params) {
            const auto it = c.elements.builder_params.find(std::string(p.name));
            const double v = it != c.elements.builder_params.end() ? it->second : p.default_value;
            out.emplace_back(prefix + std::string(p.name), tu::format_number(v));
          }
        } else {
          for (const auto& [k, v] : c.elements.builder_params) {
            out.emplace_back(prefix + k, tu::format_number(v));
          }
        }
        continue;
      case Special::element_sets:
        for (std::size_t i = 0; i < c.elements.sets.size(); ++i) {
          const ElementSet& s = c.elements.sets[i];
          const std::string p = prefix + std::to_string(i) + ".";
          if (!s.elements.empty()) {
            std::string list = "[";
            for (std::size_t k = 0; k < s.elements.size(); ++k) {
              list += (k > 0 ? ", " : "") + std::to_string(s.elements[k]);
            }
            out.emplace_back(p + "elements", list + "]");
          }
          if (s.group) out.emplace_back(p + "group", std::to_string(*s.group));
          if (s.of_kind) {
            out.emplace_back(p + "of_kind",
                             std::string(contact::variant_name(element_kind_names(), *s.of_kind)));
          }
          if (s.lon_range_deg) {
            out.emplace_back(p + "lon_range_deg", format_array2(*s.lon_range_deg));
          }
          if (s.lat_range_deg) {
            out.emplace_back(p + "lat_range_deg", format_array2(*s.lat_range_deg));
          }
          if (!s.lonlat_polygon_deg.empty()) {
            std::string ring = "[";
            for (std::size_t k = 0; k < s.lonlat_polygon_deg.size(); ++k) {
              ring += (k > 0 ? ", " : "") + format_array2(s.lonlat_polygon_deg[k]);
            }
            out.emplace_back(p + "lonlat_polygon_deg", ring + "]");
          }
          if (s.kind) {
            out.emplace_back(p + "kind",
                             std::string(contact::variant_name(element_kind_names(), *s.kind)));
          }
          if (s.new_group) out.emplace_back(p + "new_group", std::to_string(*s.new_group));
          if (s.motion) {
            out.emplace_back(p + "motion",
                             std::string(contact::variant_name(motion_names(), *s.motion)));
          }
          if (s.velocity_en_m_s)
            out.emplace_back(p + "velocity_en_m_s", format_pair(*s.velocity_en_m_s));
          if (s.spin_rad_s) out.emplace_back(p + "spin_rad_s", tu::format_number(*s.spin_rad_s));
          if (s.bond) out.emplace_back(p + "bond", *s.bond ? "true" : "false");
        }
        continue;
      default:
        break;
    }
    for (const KeyDef& k : key_defs()) {
      if (k.info.table != t.path) continue;
      if (k.applies && !k.applies(c)) continue;
      out.emplace_back(prefix + k.info.key, k.show(c));
    }
  }
  return out;
}

namespace {

// ---- overrides ---------------------------------------------------------------------------------

// The free-form tables whose keys an override may add (their readers check the keys).
constexpr std::array<std::string_view, 2> kFreeFormTables{"time.integrator_options",
                                                          "elements.params"};

std::vector<std::string> override_keys() {
  std::vector<std::string> out;
  for (const CaseKey& k : case_keys()) {
    if (k.table == "elements.set") continue;
    std::string full = k.table + "." + k.key;
    if (std::find(out.begin(), out.end(), full) == out.end()) out.push_back(std::move(full));
  }
  return out;
}

// The documented key of a dotted override key (its first definition), or nullptr for a key of
// a free-form table.
const CaseKey* override_key_info(std::string_view key) {
  for (const CaseKey& k : case_keys()) {
    if (k.table == "elements.set") continue;
    if (key.size() == k.table.size() + 1 + k.key.size() &&
        key.substr(0, k.table.size()) == k.table && key[k.table.size()] == '.' &&
        key.substr(k.table.size() + 1) == k.key) {
      return &k;
    }
  }
  return nullptr;
}

bool in_free_form_table(std::string_view key) {
  for (std::string_view t : kFreeFormTables) {
    if (key.size() > t.size() + 1 && key.substr(0, t.size()) == t && key[t.size()] == '.' &&
        key.substr(t.size() + 1).find('.') == std::string_view::npos) {
      return true;
    }
  }
  return false;
}

// Parses "v = TEXT" with the override's name as the TOML source, so that every node it makes
// names the override in messages (toml_util::at); nullopt when TEXT is not a TOML value.
std::optional<toml::table> parse_value(const std::string& text, const std::string& source,
                                       std::string* why) {
  try {
    toml::table doc = toml::parse("v = " + text + "\n", source);
    if (doc.size() == 1 && doc.contains("v")) return doc;
    if (why != nullptr) *why = "more than one value";
  } catch (const toml::parse_error& e) {
    if (why != nullptr) *why = std::string(e.description());
  }
  return std::nullopt;
}

// Applies one override to the parsed case table (see CaseOverride).
void apply_override(toml::table& root, const CaseOverride& o, const std::string& file) {
  check_override_key(o.key, file + ": " + o.origin);
  const CaseKey* info = override_key_info(o.key);
  const std::string source = file + ": " + o.origin + " '" + o.key + "'";
  const bool stringy =
      info == nullptr ? o.key.rfind("time.integrator_options.", 0) == 0
                      : (info->type == "name" || info->type == "string" || info->type == "path");
  std::string why;
  std::optional<toml::table> doc = parse_value(o.value, source, &why);
  if (!doc && stringy) doc = parse_value(tu::basic_string(o.value), source, nullptr);
  if (!doc) {
    throw InputError(source + ": " + in_quotes(o.value) + " is not a TOML value (" + why +
                     "); allowed: " + (info != nullptr ? info->allowed : "a TOML value"));
  }
  if (info != nullptr && info->type == "path") {
    // A relative path in an override is relative to the override's folder (the working folder
    // for qusi run --set, the spec's folder in an ensemble), not to the case file's.
    if (const auto* str = doc->get("v")->as_string(); str != nullptr && !str->get().empty()) {
      const std::filesystem::path p(str->get());
      if (p.is_relative()) {
        const std::filesystem::path base =
            o.base_dir.empty() ? std::filesystem::current_path() : o.base_dir;
        doc = parse_value(
            tu::basic_string(std::filesystem::absolute(base / p).lexically_normal().string()),
            source, nullptr);
      }
    }
  }
  // Walk (and make) the tables of the key path.
  toml::table* t = &root;
  std::string_view rest = o.key;
  std::string walked;
  while (true) {
    const std::size_t dot = rest.find('.');
    if (dot == std::string_view::npos) break;
    const std::string part(rest.substr(0, dot));
    walked += (walked.empty() ? "" : ".") + part;
    toml::node* n = t->get(part);
    if (n == nullptr) {
      // A table the file does not have, made with the override's source (parsed from it), so
      // that a problem of the table itself names the override too.
      std::optional<toml::table> empty = parse_value("{}", source, nullptr);
      toml::table& fresh = *empty->get("v")->as_table();
      toml::key key(part, fresh.source());
      t = t->insert_or_assign(std::move(key), std::move(fresh)).first->second.as_table();
    } else if (toml::table* sub = n->as_table()) {
      t = sub;
    } else {
      throw InputError(source + ": " + file + " has " + std::string(tu::type_name(*n)) + " at '" +
                       walked + "', not a [" + walked + "] table; allowed: a key of a table");
    }
    rest.remove_prefix(dot + 1);
  }
  toml::node& value = *doc->get("v");
  // The key carries the override's source too, so that a reader's unknown-key message names it.
  toml::key k(rest, value.source());
  value.visit([&](auto& v) { t->insert_or_assign(std::move(k), std::move(v)); });
}

CaseConfig parse_case(std::string_view text, std::string_view source_name,
                      const std::filesystem::path& base_dir, bool program_elements,
                      std::span<const CaseOverride> overrides = {}) {
  CaseConfig c;
  c.source = std::filesystem::path(source_name);
  c.base_dir = base_dir;
  const std::string file(source_name);
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream m;
    m << file << ':' << e.source().begin.line << ':' << e.source().begin.column
      << ": TOML syntax error: " << e.description()
      << "; allowed: a complete TOML document (docs/case-format.md)";
    throw InputError(m.str());
  }
  for (const CaseOverride& o : overrides) apply_override(root, o, file);
  Parser(c, root, file, program_elements).run();
  return c;
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path.string() + ": cannot open case file; allowed: a readable TOML file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

void check_override_key(std::string_view key, std::string_view origin) {
  if (override_key_info(key) != nullptr || in_free_form_table(key)) return;
  const std::vector<std::string> all = override_keys();
  std::vector<std::string_view> names(all.begin(), all.end());
  std::string allowed;
  // The keys of the named table, when there is one; otherwise every table.
  const std::size_t dot = key.rfind('.');
  const std::string_view table = dot == std::string_view::npos ? "" : key.substr(0, dot);
  std::vector<std::string_view> in_table;
  for (const CaseKey& k : case_keys()) {
    if (k.table == table && std::find(in_table.begin(), in_table.end(), k.key) == in_table.end())
      in_table.push_back(k.key);
  }
  if (!in_table.empty()) {
    allowed = "a key of [" + std::string(table) + "]: " + tu::join(in_table);
  } else {
    std::vector<std::string_view> tables;
    for (const TableDef& t : table_defs()) {
      if (t.special != Special::element_sets) tables.push_back(t.path);
    }
    allowed = "TABLE.KEY with TABLE one of " + tu::join(tables) +
              " (docs/case-format.md; [[elements.set]] keys cannot be overridden)";
  }
  std::string m = std::string(origin) + " '" + std::string(key) + "': unknown key";
  if (key.empty()) m = std::string(origin) + ": empty key";
  const std::string_view near = tu::nearest(key, names);
  if (!near.empty() && !key.empty()) m += "; did you mean '" + std::string(near) + "'?";
  throw InputError(m + "; allowed: " + allowed);
}

CaseOverride parse_case_override(std::string_view text, std::string origin) {
  const std::size_t eq = text.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw InputError(origin + " '" + std::string(text) +
                     "': not KEY=VALUE; allowed: a dotted case key, '=', a TOML value (e.g. "
                     "bond.tensile_strength_Pa=-2e5)");
  }
  CaseOverride o;
  o.key = std::string(text.substr(0, eq));
  o.value = std::string(text.substr(eq + 1));
  o.origin = std::move(origin);
  check_override_key(o.key, o.origin);
  return o;
}

CaseConfig read_case_file(const std::filesystem::path& path,
                          std::span<const CaseOverride> overrides) {
  return parse_case(read_text(path), path.string(), path.parent_path(), false, overrides);
}

CaseConfig parse_case_file(std::string_view text, std::string_view source_name,
                           const std::filesystem::path& base_dir,
                           std::span<const CaseOverride> overrides) {
  return parse_case(text, source_name, base_dir, false, overrides);
}

CaseConfig parse_case_file(std::string_view text, std::string_view source_name,
                           const std::filesystem::path& base_dir) {
  return parse_case(text, source_name, base_dir, false);
}

CaseConfig parse_case_settings(std::string_view text, std::string_view source_name,
                               const std::filesystem::path& base_dir) {
  return parse_case(text, source_name, base_dir, true);
}

CaseConfig read_case_file(const std::filesystem::path& path) {
  return parse_case_file(read_text(path), path.string(), path.parent_path());
}

namespace {

std::string case_label(const CaseConfig& config) {
  return config.source.empty() ? "case '" + config.name + "'" : config.source.string();
}

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// The spatial selectors of one [[elements.set]] (lon_range_deg, lat_range_deg,
// lonlat_polygon_deg), tested on an element's centroid. The polygon's sides are great-circle
// arcs: the ring and the point are mapped by the gnomonic projection about the ring's mean
// direction, which takes great circles to straight lines, and tested by the crossing rule there.
class SpatialSelector {
 public:
  SpatialSelector(const ElementSet& set, const Site& site) : set_(set) {
    if (set.lonlat_polygon_deg.empty()) return;
    Vec3 mean = Vec3::Zero();
    std::vector<Vec3> ring;
    for (const auto& p : set.lonlat_polygon_deg) {
      ring.push_back(geom::unit_from_lonlat({p[0] * kDeg, p[1] * kDeg}));
      mean += ring.back();
    }
    ring.pop_back();  // the repeated first point
    centre_ = mean.normalized();
    const geom::Mat3 enu = geom::east_north_up(centre_);
    e1_ = enu.col(0);
    e2_ = enu.col(1);
    for (const Vec3& v : ring) {
      // A vertex 90° or more from the centre has no gnomonic image: the ring is not within one
      // hemisphere (or its mean is ill-defined), and no sensible "inside" exists.
      if (!(v.dot(centre_) >= 1e-6)) {
        tu::fail(tu::with_key(site, "lonlat_polygon_deg"), "is not within one hemisphere",
                 kPolygonAllowed);
      }
      ring_.push_back(project(v));
    }
  }

  bool active() const noexcept {
    return set_.lon_range_deg || set_.lat_range_deg || !ring_.empty();
  }

  bool contains(const Vec3& u) const {
    const geom::LonLat ll = geom::lonlat_from_unit(u);
    const double lon = ll.lon_rad / kDeg;
    const double lat = ll.lat_rad / kDeg;
    if (set_.lat_range_deg && (lat < (*set_.lat_range_deg)[0] || lat > (*set_.lat_range_deg)[1])) {
      return false;
    }
    if (set_.lon_range_deg) {
      const double west = (*set_.lon_range_deg)[0];
      const double east = (*set_.lon_range_deg)[1];
      const double width = east - west >= 360.0 ? 360.0 : std::fmod(east - west + 720.0, 360.0);
      if (std::fmod(lon - west + 720.0, 360.0) > width) return false;
    }
    if (!ring_.empty()) {
      if (u.dot(centre_) <= 0.0) return false;
      const Vec2 q = project(u);
      bool inside = false;
      for (std::size_t a = 0, b = ring_.size() - 1; a < ring_.size(); b = a++) {
        const Vec2& pa = ring_[a];
        const Vec2& pb = ring_[b];
        if ((pa.y() > q.y()) != (pb.y() > q.y()) &&
            q.x() < pb.x() + (q.y() - pb.y()) * (pa.x() - pb.x()) / (pa.y() - pb.y())) {
          inside = !inside;
        }
      }
      if (!inside) return false;
    }
    return true;
  }

 private:
  Vec2 project(const Vec3& v) const {
    const Vec3 t = v / v.dot(centre_);
    return {t.dot(e1_), t.dot(e2_)};
  }

  const ElementSet& set_;
  Vec3 centre_ = Vec3::UnitZ();
  Vec3 e1_ = Vec3::UnitX();
  Vec3 e2_ = Vec3::UnitY();
  std::vector<Vec2> ring_;
};

}  // namespace

model::ElementFile build_case_elements(const CaseConfig& config) {
  const std::string file = case_label(config);
  const double radius = config.params.planet.radius_m;
  model::ElementFile records;
  try {
    switch (config.elements.source) {
      case ElementSource::file:
        records = model::read_element_file(config.elements.file);
        break;
      case ElementSource::lattice: {
        HexLatticeSpec spec = config.elements.lattice;
        spec.radius_m = radius;
        records = hex_lattice(spec);
        break;
      }
      case ElementSource::builder:
        records = build_elements(config.elements.builder, config.elements.builder_params, radius);
        break;
    }
  } catch (const InputError& e) {
    throw InputError(file + ": [elements]: " + e.what());
  }
  return records;
}

model::WorldSpec make_world_spec(const CaseConfig& config) {
  return make_world_spec(config, build_case_elements(config));
}

model::WorldSpec make_world_spec(const CaseConfig& config, const model::ElementFile& records) {
  const std::string file = case_label(config);
  const double radius = config.params.planet.radius_m;
  model::WorldSpec spec;
  spec.elements = model::make_elements(records, radius);
  const int n = static_cast<int>(spec.elements.size());
  // Refused here, where the file is known (World refuses them too, without it).
  if (const auto o = model::find_initial_overlap(spec.elements, radius)) {
    std::string where = file + ": [elements]";
    if (config.elements.source == ElementSource::file) {
      where = records.source + " (lines " + std::to_string(records.records[o->i].line) + " and " +
              std::to_string(records.records[o->j].line) + ")";
    }
    throw InputError(where + ": " + model::describe(*o));
  }
  spec.bondable = model::bond_flags(records);
  std::vector<Vec2> velocity(n);
  std::vector<double> spin(n);
  for (int e = 0; e < n; ++e) {
    velocity[e] = records.records[e].velocity_en_m_s;
    spin[e] = records.records[e].spin_rad_s;
  }
  std::vector<std::optional<model::Motion>> motion(n);
  std::vector<int> rate_set(n, -1);  // the last set that gave element e a velocity or spin

  for (std::size_t si = 0; si < config.elements.sets.size(); ++si) {
    const ElementSet& set = config.elements.sets[si];
    const std::string label = "[[elements.set]] " + std::to_string(si);
    const Site site{file, label, {}, set.line};
    std::vector<int> selected;
    if (!set.elements.empty()) {
      for (int idx : set.elements) {
        if (idx < 0 || idx >= n) {
          tu::fail(tu::with_key(site, "elements"),
                   "index " + std::to_string(idx) + " is out of range (the case has " +
                       std::to_string(n) + " elements)",
                   "indices 0 to " + std::to_string(n - 1));
        }
        selected.push_back(idx);
      }
    } else {
      const SpatialSelector region(set, site);
      for (int e = 0; e < n; ++e) {
        const model::Element& el = spec.elements[e];
        if (set.group && el.group != *set.group) continue;
        if (set.of_kind && el.kind != *set.of_kind) continue;
        if (!region.contains(geom::centroid_unit(el.attitude0))) continue;
        selected.push_back(e);
      }
      if (selected.empty()) {
        if (set.group && !set.of_kind && !region.active()) {
          tu::fail(tu::with_key(site, "group"),
                   "group " + std::to_string(*set.group) + " has no elements",
                   "a group some element belongs to");
        }
        tu::fail(site, "selects no element (no element meets all of its selectors)",
                 "selectors that some element meets; the centroids are what is tested");
      }
    }
    for (int e : selected) {
      model::Element& el = spec.elements[e];
      if (set.kind) el.kind = *set.kind;
      if (set.new_group) el.group = *set.new_group;
      if (set.motion) motion[e] = *set.motion;
      if (set.velocity_en_m_s) velocity[e] = *set.velocity_en_m_s;
      if (set.spin_rad_s) spin[e] = *set.spin_rad_s;
      if (set.velocity_en_m_s || set.spin_rad_s) rate_set[e] = static_cast<int>(si);
      if (set.bond) spec.bondable[e] = *set.bond ? 1 : 0;
    }
  }

  spec.motion.resize(n);
  spec.prescribed_omega.assign(n, Vec3::Zero());
  for (int e = 0; e < n; ++e) {
    model::Element& el = spec.elements[e];
    const model::Motion m = motion[e].value_or(
        el.kind == model::ElementKind::coast ? model::Motion::fixed : model::Motion::free);
    spec.motion[e] = m;
    if (rate_set[e] >= 0) {
      const ElementSet& set = config.elements.sets[rate_set[e]];
      if (m == model::Motion::fixed) {
        tu::fail(Site{file, "[[elements.set]] " + std::to_string(rate_set[e]), "velocity_en_m_s",
                      set.line},
                 "element " + std::to_string(e) + " is fixed, so it cannot move",
                 "a velocity or spin only for elements with motion = \"free\" or \"prescribed\"");
      }
      el.omega0_rad_s = model::omega_from_velocity(el.attitude0, velocity[e], spin[e], radius);
    }
    // Prescribed: the constant body rates that give the element's initial velocity and spin at
    // its initial attitude (World: q(t) = q0 exp(t Ω)).
    if (m == model::Motion::prescribed) spec.prescribed_omega[e] = el.omega0_rad_s;
  }

  spec.params = config.params;
  const auto field = [&](model::FieldConfig f, std::string_view table) {
    f.radius_m = radius;
    f.netcdf.reference_date = config.time.reference_date;
    try {
      return model::make_forcing_field(f);
    } catch (const InputError& e) {
      throw InputError(file + ": " + std::string(table) + ": " + e.what());
    }
  };
  spec.forcing.wind = field(config.wind, "[forcing.wind]");
  spec.forcing.ocean = field(config.ocean, "[forcing.ocean]");
  spec.forcing.slope = field(config.slope, "[forcing.slope]");
  spec.nominal_dt_s = config.time.dt_s;
  // Refused here, before the runner creates any output, rather than at the first step.
  try {
    model::check_forcing_coverage(spec);
  } catch (const InputError& e) {
    throw InputError(file + ": [forcing]: " + e.what());
  }
  // A netCDF file's records are dated: a run outside them would silently hold an end record
  // (a reference_date in the wrong year, say), so the records must span [0, t_end_s].
  for (const auto& [cfg, forcing, table] :
       {std::tuple{&config.wind, &spec.forcing.wind, "[forcing.wind]"},
        std::tuple{&config.ocean, &spec.forcing.ocean, "[forcing.ocean]"},
        std::tuple{&config.slope, &spec.forcing.slope, "[forcing.slope]"}}) {
    if (cfg->kind != model::FieldKind::netcdf) continue;
    const auto* g = dynamic_cast<const model::GriddedField*>(&forcing->source());
    if (g == nullptr || g->time_count() < 2) continue;  // one record: a steady field
    const std::vector<double>& t = g->time_axis().nodes;
    if (t.front() > 0.0 || t.back() < config.time.t_end_s) {
      throw InputError(file + ": " + table + ": the records of '" + cfg->netcdf.file.string() +
                       "' run from " + tu::format_number(t.front()) + " s to " +
                       tu::format_number(t.back()) + " s after time.reference_date = \"" +
                       config.time.reference_date +
                       "\"; allowed: records that cover the run, 0 s to time.t_end_s = " +
                       tu::format_number(config.time.t_end_s) + " s (check time.reference_date)");
    }
  }
  return spec;
}

}  // namespace qusi::cases
