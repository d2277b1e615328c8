#include "core/model/netcdf_forcing.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <utility>
#include <vector>

#include "core/model/errors.hpp"
#include "core/model/h5.hpp"
#include "core/model/h5_fixed_string.hpp"

namespace qusi::model {

namespace {

std::string number(double x) {
  std::ostringstream s;
  s.precision(12);
  s << x;
  return s.str();
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return std::string(s.substr(b, e - b + 1));
}

// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's days_from_civil).
std::int64_t days_from_civil(std::int64_t y, unsigned m, unsigned d) {
  y -= m <= 2 ? 1 : 0;
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const auto yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<std::int64_t>(doe) - 719468;
}

// A cursor over a date text: reads digit runs and single characters.
struct Scanner {
  std::string_view s;
  std::size_t at = 0;
  bool done() const { return at >= s.size(); }
  char peek() const { return done() ? '\0' : s[at]; }
  // 1..max_digits digits as a number, or nothing (the cursor is then unchanged).
  std::optional<int> digits(std::size_t max_digits) {
    std::size_t n = 0;
    int value = 0;
    while (n < max_digits && at + n < s.size() &&
           std::isdigit(static_cast<unsigned char>(s[at + n]))) {
      value = 10 * value + (s[at + n] - '0');
      ++n;
    }
    if (n == 0) return std::nullopt;
    at += n;
    return value;
  }
  bool eat(char c) {
    if (peek() != c) return false;
    ++at;
    return true;
  }
};

[[noreturn]] void bad_date(std::string_view text, const std::string& why) {
  throw InputError("'" + std::string(text) + "' is not a CF date (" + why +
                   "); allowed: Y-M-D, optionally followed by h:mm[:ss[.fff]] and a zone "
                   "(Z, UTC or +hh:mm), e.g. 1900-01-01 00:00:00.0 or 1950-01-01T00:00:00Z");
}

}  // namespace

UtcInstant parse_cf_date(std::string_view text_in) {
  const std::string trimmed = trim(text_in);
  const std::string_view text = trimmed;
  Scanner sc{text};
  const auto year = sc.digits(4);
  if (!year || !sc.eat('-')) bad_date(text, "no year-");
  const auto month = sc.digits(2);
  if (!month || !sc.eat('-')) bad_date(text, "no month-");
  const auto day = sc.digits(2);
  if (!day) bad_date(text, "no day");
  if (*month < 1 || *month > 12) bad_date(text, "month " + std::to_string(*month));
  const bool leap = (*year % 4 == 0 && *year % 100 != 0) || *year % 400 == 0;
  constexpr std::array<int, 12> kDays{31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  const int days_in_month = kDays[static_cast<std::size_t>(*month - 1)] + (*month == 2 && leap);
  if (*day < 1 || *day > days_in_month) {
    bad_date(text, "day " + std::to_string(*day) + " of a month of " +
                       std::to_string(days_in_month) + " days");
  }
  std::int64_t seconds = 0;
  double fraction = 0.0;
  if (sc.peek() == ' ' || sc.peek() == 'T') {
    const std::size_t before = sc.at;
    ++sc.at;
    if (const auto hour = sc.digits(2)) {
      if (!sc.eat(':')) bad_date(text, "no minutes after the hour");
      const auto minute = sc.digits(2);
      if (!minute) bad_date(text, "no minutes after the hour");
      int second = 0;
      if (sc.eat(':')) {
        const auto sec = sc.digits(2);
        if (!sec) bad_date(text, "no seconds after ':'");
        second = *sec;
        if (sc.eat('.')) {
          double scale = 0.1;
          bool any = false;
          while (std::isdigit(static_cast<unsigned char>(sc.peek()))) {
            fraction += scale * (sc.peek() - '0');
            scale *= 0.1;
            ++sc.at;
            any = true;
          }
          if (!any) bad_date(text, "no digits after the decimal point");
        }
      }
      if (*hour > 23 || *minute > 59 || second > 59) {
        bad_date(text, "not a time of day from 00:00:00 to 23:59:59");
      }
      seconds = 3600 * std::int64_t{*hour} + 60 * std::int64_t{*minute} + second;
    } else {
      sc.at = before;  // a space before a zone, not a time
    }
  }
  // Zone: an optional space, then Z / UTC / GMT or a signed offset; nothing else may follow.
  std::int64_t offset_s = 0;
  std::string_view rest = text.substr(sc.at);
  if (!rest.empty() && rest.front() == ' ') rest.remove_prefix(1);
  const std::string zone = lower(rest);
  if (!zone.empty() && zone != "z" && zone != "utc" && zone != "gmt") {
    if (zone.front() != '+' && zone.front() != '-') {
      bad_date(text, "unexpected text '" + std::string(rest) + "'");
    }
    Scanner z{rest, 1};
    const auto hh = z.digits(2);
    if (!hh) bad_date(text, "no hours in the zone offset");
    int mm = 0;
    if (z.eat(':') || std::isdigit(static_cast<unsigned char>(z.peek()))) {
      const auto m = z.digits(2);
      if (!m) bad_date(text, "no minutes in the zone offset");
      mm = *m;
    }
    if (!z.done()) bad_date(text, "unexpected text '" + std::string(rest.substr(z.at)) + "'");
    if (*hh > 23 || mm > 59) bad_date(text, "zone offset out of range");
    offset_s = (zone.front() == '-' ? -1 : 1) * (3600 * std::int64_t{*hh} + 60 * std::int64_t{mm});
  }
  UtcInstant out;
  // A local time at offset +hh is hh hours ahead of UTC: subtract the offset.
  out.unix_s =
      86400 * days_from_civil(*year, static_cast<unsigned>(*month), static_cast<unsigned>(*day)) +
      seconds - offset_s;
  out.fraction_s = fraction;
  return out;
}

CfTimeUnits parse_cf_time_units(std::string_view text) {
  const std::string t = trim(text);
  const std::string l = lower(t);
  const std::size_t since = l.find(" since ");
  const char* allowed =
      "'<unit> since <date>' with unit seconds, minutes, hours or days, e.g. 'hours since "
      "1900-01-01 00:00:00.0'";
  if (since == std::string::npos) {
    throw InputError("'" + t + "' is not a CF time unit; allowed: " + allowed);
  }
  const std::string unit = trim(l.substr(0, since));
  CfTimeUnits out;
  static const std::array<std::pair<const char*, double>, 14> kUnits{{{"seconds", 1.0},
                                                                      {"second", 1.0},
                                                                      {"secs", 1.0},
                                                                      {"sec", 1.0},
                                                                      {"s", 1.0},
                                                                      {"minutes", 60.0},
                                                                      {"minute", 60.0},
                                                                      {"mins", 60.0},
                                                                      {"min", 60.0},
                                                                      {"hours", 3600.0},
                                                                      {"hour", 3600.0},
                                                                      {"hrs", 3600.0},
                                                                      {"hr", 3600.0},
                                                                      {"h", 3600.0}}};
  bool found = false;
  for (const auto& [name, seconds] : kUnits) {
    if (unit == name) {
      out.seconds_per_unit = seconds;
      found = true;
    }
  }
  if (unit == "days" || unit == "day" || unit == "d") {
    out.seconds_per_unit = 86400.0;
    found = true;
  }
  if (!found) {
    throw InputError("'" + t + "': unit '" + unit + "' is not a time unit; allowed: " + allowed);
  }
  out.epoch = parse_cf_date(trim(std::string_view(t).substr(since + 7)));
  return out;
}

double cf_time_to_model_s(double value, const CfTimeUnits& units, const UtcInstant& reference) {
  // The whole-second offset between the epochs is exact in int64; the fractions are small.
  const auto offset_s = static_cast<double>(units.epoch.unix_s - reference.unix_s) +
                        (units.epoch.fraction_s - reference.fraction_s);
  return value * units.seconds_per_unit + offset_s;
}

bool accepted_units(std::string_view units, FieldQuantity quantity) {
  const std::string u = trim(units);
  if (quantity == FieldQuantity::velocity) {
    return u == "m s-1" || u == "m s**-1" || u == "m/s" || u == "m.s-1";
  }
  return u == "1" || u == "m m-1" || u == "m/m";
}

namespace {

const char* units_allowed(FieldQuantity quantity) {
  return quantity == FieldQuantity::velocity ? "'m s-1', 'm s**-1', 'm/s' or 'm.s-1'"
                                             : "'1', 'm m-1' or 'm/m'";
}

enum class Role : std::uint8_t { time, depth, lat, lon };

const char* role_name(Role r) {
  switch (r) {
    case Role::time:
      return "time";
    case Role::depth:
      return "depth";
    case Role::lat:
      return "latitude";
    case Role::lon:
      return "longitude";
  }
  return "?";
}

std::string shape_text(const h5::Shape& s) {
  std::string out = "[";
  for (std::size_t i = 0; i < s.size(); ++i) out += (i > 0 ? ", " : "") + std::to_string(s[i]);
  return out + "]";
}

// The reader's state for one file: its name for messages and the checks that name it.
struct Reader {
  const h5::File& f;
  std::string name;

  [[noreturn]] void fail(std::string_view variable, const std::string& what) const {
    throw InputError("netCDF forcing file '" + name + "', variable '" + std::string(variable) +
                     "': " + what);
  }

  // A text attribute, or nothing if the object has none of that name.
  std::optional<std::string> text(const h5::Object& o, std::string_view attr) const {
    if (!o.has_attribute(attr)) return std::nullopt;
    return h5::read_short_string_attribute(o, attr, NetcdfLimits::kMaxAttributeBytes);
  }

  // A single number attribute (finite unless any_value: a _FillValue may be NaN), or nothing.
  std::optional<double> single(const h5::Object& o, std::string_view variable,
                               std::string_view attr, bool any_value = false) const {
    if (!o.has_attribute(attr)) return std::nullopt;
    if (h5::element_count(o.attribute_shape(attr)) != 1) {
      fail(variable, "attribute '" + std::string(attr) + "' is not a single value; allowed: one " +
                         (any_value ? "number" : "finite number"));
    }
    const std::vector<double> v = o.read_attribute<std::vector<double>>(attr);
    if (v.size() != 1 || (!any_value && !std::isfinite(v[0]))) {
      fail(variable, "attribute '" + std::string(attr) + "' holds " + std::to_string(v.size()) +
                         " value(s)" + (v.size() == 1 ? " (not finite)" : "") + "; allowed: one " +
                         (any_value ? "number" : "finite number"));
    }
    return v[0];
  }

  // Whether a coordinate variable's CF attributes make it the given axis.
  bool is_role(const h5::Dataset& c, Role role) const {
    const std::string units = lower(text(c, "units").value_or(""));
    const std::string standard = lower(text(c, "standard_name").value_or(""));
    const std::string axis = lower(text(c, "axis").value_or(""));
    switch (role) {
      case Role::lon:
        return units == "degrees_east" || units == "degree_east" || units == "degrees_e" ||
               units == "degree_e" || units == "degreese" || units == "degreee" ||
               standard == "longitude" || axis == "x";
      case Role::lat:
        return units == "degrees_north" || units == "degree_north" || units == "degrees_n" ||
               units == "degree_n" || units == "degreesn" || units == "degreen" ||
               standard == "latitude" || axis == "y";
      case Role::time:
        return standard == "time" || axis == "t" || units.find(" since ") != std::string::npos;
      case Role::depth:
        return true;  // only its size is used
    }
    return false;
  }

  static const char* role_rule(Role role) {
    switch (role) {
      case Role::lon:
        return "units 'degrees_east' (or degree_east, degrees_E, ...), standard_name "
               "'longitude' or axis 'X'";
      case Role::lat:
        return "units 'degrees_north' (or degree_north, degrees_N, ...), standard_name "
               "'latitude' or axis 'Y'";
      case Role::time:
        return "standard_name 'time', axis 'T' or units '<unit> since <date>'";
      case Role::depth:
        return "any";
    }
    return "";
  }
};

std::string dims_text(const std::vector<std::string>& names, const h5::Shape& shape) {
  std::string out = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    out += (i > 0 ? ", " : "") + (names[i].empty() ? "dim" + std::to_string(i) : names[i]) + "=" +
           std::to_string(shape[i]);
  }
  return out + ")";
}

std::string base_name(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// The coordinates of one variable: for each axis, the coordinate variable's path (empty for a
// depth dimension without one).
struct Layout {
  std::vector<Role> roles;
  std::vector<std::string> coordinate;  ///< paths
  std::vector<std::string> names;       ///< dimension names for messages
  h5::Shape shape;
};

constexpr const char* kAllowedDims =
    "(time, latitude, longitude), (time, depth, latitude, longitude) or (latitude, longitude)";

Layout layout_of(const Reader& r, const h5::Dataset& var, std::string_view vname) {
  Layout out;
  out.shape = var.shape();
  const std::size_t rank = out.shape.size();
  const std::vector<std::string> scales = var.dimension_scale_paths();
  out.names.resize(rank);
  for (std::size_t d = 0; d < rank; ++d) out.names[d] = base_name(scales[d]);
  if (rank == 2) {
    out.roles = {Role::lat, Role::lon};
  } else if (rank == 3) {
    out.roles = {Role::time, Role::lat, Role::lon};
  } else if (rank == 4) {
    out.roles = {Role::time, Role::depth, Role::lat, Role::lon};
  } else {
    r.fail(vname, "has dimensions " + dims_text(out.names, out.shape) + " (rank " +
                      std::to_string(rank) + "); allowed: " + kAllowedDims);
  }
  const bool any_scale =
      std::any_of(scales.begin(), scales.end(), [](const std::string& s) { return !s.empty(); });
  out.coordinate.resize(rank);
  for (std::size_t d = 0; d < rank; ++d) {
    const Role role = out.roles[d];
    if (any_scale) {
      if (scales[d].empty() && role != Role::depth) {
        r.fail(vname, "dimension " + std::to_string(d) + " of " + dims_text(out.names, out.shape) +
                          " has no dimension scale (coordinate variable); allowed: every " +
                          "latitude, longitude and time dimension with one");
      }
      out.coordinate[d] = scales[d];
    } else {
      // No dimension scales (an HDF5 file written without them): the usual CF names.
      std::vector<const char*> candidates;
      if (role == Role::lon) candidates = {"longitude", "lon"};
      if (role == Role::lat) candidates = {"latitude", "lat"};
      if (role == Role::time) candidates = {"time", "valid_time"};
      if (role == Role::depth) candidates = {"depth"};
      for (const char* c : candidates) {
        if (r.f.exists(c)) {
          out.coordinate[d] = std::string("/") + c;
          break;
        }
      }
      if (out.coordinate[d].empty() && role != Role::depth) {
        std::string list;
        for (const char* c : candidates)
          list += (list.empty() ? "'" : " or '") + std::string(c) + "'";
        r.fail(vname, "has no dimension scales, and no " + std::string(role_name(role)) +
                          " coordinate variable " + list + " was found for dimension " +
                          std::to_string(d) + "; allowed dimensions: " + kAllowedDims);
      }
      out.names[d] = base_name(out.coordinate[d]);
    }
  }
  // Each coordinate: 1-D, of the dimension's length, and what its attributes say it is.
  for (std::size_t d = 0; d < rank; ++d) {
    if (out.coordinate[d].empty()) continue;
    const h5::Dataset c = r.f.open_dataset(out.coordinate[d]);
    const Role role = out.roles[d];
    if (role == Role::depth) continue;
    const h5::Shape cs = c.shape();
    if (cs.size() != 1 || cs[0] != out.shape[d]) {
      r.fail(out.coordinate[d], "has shape " + shape_text(cs) + "; as the " + role_name(role) +
                                    " of variable '" + std::string(vname) +
                                    "' it must be 1-D of length " + std::to_string(out.shape[d]));
    }
    if (!r.is_role(c, role)) {
      r.fail(vname, "dimension " + std::to_string(d) + " '" + out.names[d] + "' of " +
                        dims_text(out.names, out.shape) + " is not a " + role_name(role) +
                        " coordinate (it needs " + Reader::role_rule(role) +
                        "); allowed dimensions: " + kAllowedDims);
    }
  }
  return out;
}

// Strictly monotone, finite; returns whether it descends.
bool check_monotone(const Reader& r, std::string_view cname, const std::vector<double>& a) {
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(a[i])) r.fail(cname, "value " + std::to_string(i) + " is not finite");
  }
  if (a.size() < 2) return false;
  const bool descending = a[1] < a[0];
  for (std::size_t i = 1; i < a.size(); ++i) {
    if (descending ? !(a[i] < a[i - 1]) : !(a[i] > a[i - 1])) {
      r.fail(cname, "is not strictly monotone: value " + std::to_string(i) + " (" + number(a[i]) +
                        ") follows " + number(a[i - 1]) +
                        "; allowed: strictly ascending or descending values");
    }
  }
  return descending;
}

// The component's fill values (_FillValue and missing_value, in the stored type).
std::vector<double> fill_values(const Reader& r, const h5::Dataset& var, std::string_view vname) {
  std::vector<double> out;
  if (const auto f = r.single(var, vname, "_FillValue", true)) out.push_back(*f);
  if (var.has_attribute("missing_value")) {
    // Counted before it is read: an attribute may declare any number of values.
    const std::size_t count = h5::element_count(var.attribute_shape("missing_value"));
    if (count == 0 || count > NetcdfLimits::kMaxMissingValues) {
      r.fail(vname, "attribute 'missing_value' holds " + std::to_string(count) +
                        " values; allowed: 1 to " +
                        std::to_string(NetcdfLimits::kMaxMissingValues));
    }
    const std::vector<double> m = var.read_attribute<std::vector<double>>("missing_value");
    out.insert(out.end(), m.begin(), m.end());
  }
  return out;
}

struct Component {
  std::vector<double> values;       ///< unpacked, [time][lat][lon] of the file
  std::vector<std::uint8_t> valid;  ///< 1 where not a fill value (or NaN)
  bool any_masked = false;
};

Component read_component(const Reader& r, const h5::Dataset& var, std::string_view vname,
                         const Layout& layout, std::size_t depth_index) {
  const std::string type = var.element_type();
  const bool is_float = type.rfind("float", 0) == 0;
  const bool is_int = type.rfind("int", 0) == 0 || type.rfind("uint", 0) == 0;
  if (!is_float && !is_int) {
    r.fail(vname, "has type " + type +
                      "; allowed: a floating-point or integer type (float32, float64, int16, "
                      "int32, ...)");
  }
  const double scale = r.single(var, vname, "scale_factor").value_or(1.0);
  const double offset = r.single(var, vname, "add_offset").value_or(0.0);
  const std::vector<double> fills = fill_values(r, var, vname);
  const bool f32 = type == "float32";
  const auto is_fill = [&](double raw) {
    for (const double f : fills) {
      if (raw == f) return true;
      // A float32 variable whose fill value is stored as a double: compare in float32.
      if (f32 && std::abs(f) <= static_cast<double>(std::numeric_limits<float>::max()) &&
          static_cast<float>(f) == static_cast<float>(raw)) {
        return true;
      }
    }
    return false;
  };
  h5::Array<double> raw;
  if (layout.shape.size() == 4) {
    raw = var.read_block({0, depth_index, 0, 0},
                         {layout.shape[0], 1, layout.shape[2], layout.shape[3]});
  } else {
    raw = var.read<double>();
  }
  Component out;
  out.values.resize(raw.values.size());
  out.valid.assign(raw.values.size(), 1);
  for (std::size_t n = 0; n < raw.values.size(); ++n) {
    const double x = raw.values[n];
    // NaN marks missing data in float files written without a fill value (xarray's default).
    if (std::isnan(x) || is_fill(x)) {
      out.valid[n] = 0;
      out.any_masked = true;
      out.values[n] = 0.0;
      continue;
    }
    // CF packing: unpacked = packed * scale_factor + add_offset, in double.
    const double v = x * scale + offset;
    if (!std::isfinite(v)) {
      r.fail(vname, "value " + std::to_string(n) + " (row-major in the file's order) unpacks to " +
                        number(v) + "; allowed: finite values or the fill value");
    }
    out.values[n] = v;
  }
  return out;
}

}  // namespace

GriddedField load_netcdf_field(const NetcdfFieldConfig& config, FieldQuantity quantity,
                               std::string label) {
  const std::string key = label + ".netcdf.";
  if (config.reference_date.empty()) {
    throw InputError(label + ".netcdf: time.reference_date is missing; a netCDF forcing needs it " +
                     "(the UTC date of model time t = 0, YYYY-MM-DD or YYYY-MM-DDTHH:MM:SSZ), " +
                     "to convert the file's times to model seconds");
  }
  UtcInstant reference;
  try {
    reference = parse_cf_date(config.reference_date);
  } catch (const InputError& e) {
    throw InputError("time.reference_date: " + std::string(e.what()));
  }
  {
    // Classic netCDF (CDF-1/2/5, older ERA5 downloads) is not HDF5: say so, not "not HDF5".
    std::ifstream in(config.file, std::ios::binary);
    std::array<char, 4> magic{};
    if (in.read(magic.data(), 4) && magic[0] == 'C' && magic[1] == 'D' && magic[2] == 'F') {
      throw InputError("netCDF forcing file '" + config.file.string() +
                       "': is a classic (netCDF-3) file; allowed: netCDF-4 (HDF5) files, e.g. "
                       "from `nccopy -k nc4 " +
                       config.file.string() + " out.nc`");
    }
  }
  const h5::File f = h5::File::open_read_only(config.file);
  const Reader r{f, config.file.string()};

  std::array<h5::Dataset, 2> vars;
  std::array<Layout, 2> layouts;
  for (std::size_t c = 0; c < 2; ++c) {
    const std::string& vname = c == 0 ? config.u_variable : config.v_variable;
    if (!f.exists(vname)) {
      std::string present;
      std::size_t shown = 0;
      for (const std::string& child : f.child_names()) {
        if (shown++ == 20) {
          present += ", ...";
          break;
        }
        present += (present.empty() ? "" : ", ") + child;
      }
      r.fail(vname, std::string("not found (") + key + (c == 0 ? "u_variable" : "v_variable") +
                        "); the file holds: " + (present.empty() ? "nothing" : present));
    }
    vars[c] = f.open_dataset(vname);
    layouts[c] = layout_of(r, vars[c], vname);
    const std::optional<std::string> units = r.text(vars[c], "units");
    if (!units) {
      r.fail(vname, std::string("has no 'units' attribute; a ") + std::string(to_string(quantity)) +
                        " field needs " + units_allowed(quantity));
    }
    if (!accepted_units(*units, quantity)) {
      r.fail(vname, "attribute 'units' is '" + *units + "'; a " + std::string(to_string(quantity)) +
                        " field needs " + units_allowed(quantity));
    }
  }
  if (layouts[0].shape != layouts[1].shape || layouts[0].coordinate != layouts[1].coordinate) {
    r.fail(config.v_variable, "has dimensions " + dims_text(layouts[1].names, layouts[1].shape) +
                                  "; it must have those of '" + config.u_variable + "' " +
                                  dims_text(layouts[0].names, layouts[0].shape));
  }
  const Layout& L = layouts[0];
  const std::string& uname = config.u_variable;
  const std::size_t rank = L.shape.size();
  const std::size_t nt = rank >= 3 ? L.shape[0] : 1;
  const std::size_t nlat = L.shape[rank - 2];
  const std::size_t nlon = L.shape[rank - 1];

  // Shapes against the limits, before any value is read.
  for (std::size_t d = 0; d < rank; ++d) {
    const std::size_t min = L.roles[d] == Role::lat || L.roles[d] == Role::lon ? 2 : 1;
    if (L.shape[d] < min || L.shape[d] > GridLimits::kMaxAxisNodes) {
      r.fail(uname, "dimension '" + L.names[d] + "' has " + std::to_string(L.shape[d]) +
                        " values; allowed: " + std::to_string(min) + " to " +
                        std::to_string(GridLimits::kMaxAxisNodes));
    }
  }
  const std::size_t grid_values = nt * nlat * nlon;  // each factor <= 1e6: no overflow
  if (grid_values > GridLimits::kMaxGridValues) {
    r.fail(uname, dims_text(L.names, L.shape) + " needs " + std::to_string(grid_values) +
                      " values per component (time x latitude x longitude); allowed: at most " +
                      std::to_string(GridLimits::kMaxGridValues));
  }
  std::size_t depth_index = 0;
  if (rank == 4) {
    const std::size_t ndepth = L.shape[1];
    if (config.depth_index < 0 || static_cast<std::uint64_t>(config.depth_index) >= ndepth) {
      throw InputError(key + "depth_index = " + std::to_string(config.depth_index) +
                       ": the depth dimension '" + L.names[1] + "' of variable '" + uname +
                       "' in '" + r.name + "' has " + std::to_string(ndepth) +
                       " levels; allowed: an integer in [0, " + std::to_string(ndepth - 1) + "]");
    }
    depth_index = static_cast<std::size_t>(config.depth_index);
  } else if (config.depth_index != 0) {
    throw InputError(key + "depth_index = " + std::to_string(config.depth_index) + ": variable '" +
                     uname + "' in '" + r.name + "' has dimensions " + dims_text(L.names, L.shape) +
                     ", no depth; allowed: 0 (depth_index applies to 4-D variables only)");
  }

  // Coordinates.
  const std::size_t lat_d = rank - 2;
  const std::size_t lon_d = rank - 1;
  const h5::Dataset lat_c = f.open_dataset(L.coordinate[lat_d]);
  const h5::Dataset lon_c = f.open_dataset(L.coordinate[lon_d]);
  for (const h5::Dataset* c : {&lat_c, &lon_c}) {
    if (c->has_attribute("scale_factor") || c->has_attribute("add_offset")) {
      r.fail(c->path(), "is packed (scale_factor/add_offset); allowed: unpacked coordinates");
    }
  }
  std::vector<double> lat = lat_c.read<double>(1).values;
  std::vector<double> lon = lon_c.read<double>(1).values;
  const bool flip_lat = check_monotone(r, lat_c.path(), lat);
  if (flip_lat) std::reverse(lat.begin(), lat.end());
  if (lat.front() < -90.0 || lat.back() > 90.0) {
    r.fail(lat_c.path(), "runs from " + number(lat.front()) + " to " + number(lat.back()) +
                             "; allowed: latitudes in [-90, 90]");
  }
  // Longitudes: ascending after a possible reversal, with at most one wrap (a 0..360 box across
  // Greenwich, 350 ... 359.75, 0 ... 10, becomes 350 ... 370).
  for (std::size_t i = 0; i < lon.size(); ++i) {
    if (!std::isfinite(lon[i]))
      r.fail(lon_c.path(), "value " + std::to_string(i) + " is not finite");
  }
  const bool flip_lon = lon[1] < lon[0] && !(lon[0] - lon[1] > 180.0);
  if (flip_lon) std::reverse(lon.begin(), lon.end());
  bool wrapped = false;
  for (std::size_t i = 1; i < lon.size(); ++i) {
    double x = lon[i] + (wrapped ? 360.0 : 0.0);
    if (!wrapped && lon[i - 1] - x > 180.0) {
      wrapped = true;
      x += 360.0;
    }
    lon[i] = x;
    if (!(lon[i] > lon[i - 1])) {
      r.fail(lon_c.path(), "is not strictly monotone at value " + std::to_string(i) +
                               "; allowed: strictly ascending or descending longitudes, with at " +
                               "most one wrap through 360 (e.g. 350 ... 359.75, 0 ... 10)");
    }
  }
  if (lon.back() - lon.front() > 360.0) {
    r.fail(lon_c.path(),
           "spans " + number(lon.back() - lon.front()) + " degrees; allowed: at most 360");
  }

  // Time: "<unit> since <date>" in a Gregorian calendar, converted to seconds since the
  // case's reference date. One record is a steady field and its time is not used.
  std::vector<double> time_s{0.0};
  if (nt > 1) {
    const h5::Dataset tc = f.open_dataset(L.coordinate[0]);
    const std::string tname = tc.path();
    if (tc.has_attribute("scale_factor") || tc.has_attribute("add_offset")) {
      r.fail(tname, "is packed (scale_factor/add_offset); allowed: an unpacked time coordinate");
    }
    const std::optional<std::string> units = r.text(tc, "units");
    if (!units) {
      r.fail(tname, "has no 'units' attribute; allowed: '<unit> since <date>'");
    }
    CfTimeUnits tu;
    try {
      tu = parse_cf_time_units(*units);
    } catch (const InputError& e) {
      r.fail(tname, "attribute 'units': " + std::string(e.what()));
    }
    const std::string calendar = lower(r.text(tc, "calendar").value_or("standard"));
    const bool proleptic = calendar == "proleptic_gregorian";
    if (!proleptic && calendar != "standard" && calendar != "gregorian") {
      r.fail(tname, "attribute 'calendar' is '" + calendar +
                        "'; allowed: standard, gregorian or proleptic_gregorian");
    }
    const std::vector<double> values = tc.read<double>(1).values;
    check_monotone(r, tname, values);
    if (values[1] < values[0]) {
      r.fail(tname, "descends; allowed: strictly ascending times");
    }
    // The standard (mixed Julian/Gregorian) calendar differs from the proleptic Gregorian one
    // before 1582-10-15; such dates are refused rather than shifted by days.
    const std::int64_t gregorian_start_s = -12219292800;  // 1582-10-15T00:00:00Z
    if (!proleptic && cf_time_to_model_s(values.front(), tu, UtcInstant{}) <
                          static_cast<double>(gregorian_start_s)) {
      r.fail(tname, "starts before 1582-10-15 in the '" + calendar +
                        "' calendar (Julian before that date); allowed: later dates, or "
                        "calendar 'proleptic_gregorian'");
    }
    if (tu.epoch.unix_s < gregorian_start_s && !proleptic) {
      r.fail(tname, "attribute 'units' has an epoch before 1582-10-15 in the '" + calendar +
                        "' calendar; allowed: later epochs, or calendar 'proleptic_gregorian'");
    }
    time_s.resize(nt);
    for (std::size_t k = 0; k < nt; ++k) time_s[k] = cf_time_to_model_s(values[k], tu, reference);
  }

  // Components, reordered to ascending latitude and longitude.
  GridData data;
  data.lon_deg = std::move(lon);
  data.lat_deg = std::move(lat);
  data.time_s = std::move(time_s);
  const Component u = read_component(r, vars[0], config.u_variable, L, depth_index);
  const Component v = read_component(r, vars[1], config.v_variable, L, depth_index);
  const bool masked = u.any_masked || v.any_masked;
  data.u.resize(grid_values);
  data.v.resize(grid_values);
  if (masked) data.valid.resize(grid_values);
  for (std::size_t k = 0; k < nt; ++k) {
    for (std::size_t j = 0; j < nlat; ++j) {
      const std::size_t jf = flip_lat ? nlat - 1 - j : j;
      for (std::size_t i = 0; i < nlon; ++i) {
        const std::size_t iff = flip_lon ? nlon - 1 - i : i;
        const std::size_t from = (k * nlat + jf) * nlon + iff;
        const std::size_t to = (k * nlat + j) * nlon + i;
        data.u[to] = u.values[from];
        data.v[to] = v.values[from];
        if (masked) data.valid[to] = u.valid[from] != 0 && v.valid[from] != 0 ? 1 : 0;
      }
    }
  }
  return GriddedField(std::move(data), r.name, std::move(label), config.masked);
}

}  // namespace qusi::model
