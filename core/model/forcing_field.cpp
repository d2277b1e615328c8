#include "core/model/forcing_field.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <utility>

#include "core/geom/sphere.hpp"
#include "core/model/errors.hpp"
#include "core/model/h5.hpp"
#include "core/model/h5_fixed_string.hpp"
#include "core/model/netcdf_forcing.hpp"

namespace qusi::model {

namespace {

constexpr double kTwoPi = 2.0 * geom::kPi;

// A point this close to the edge of a non-periodic grid (radians; ~0.6 mm on Earth) is taken to
// lie on it: converting a node's lon/lat to a unit vector and back moves it by ~1e-16 rad, which
// must not turn a point on the boundary into an error.
constexpr double kEdgeTolerance_rad = 1e-10;

// Relative deviation from equal spacing (of one step) below which an axis counts as uniform; the
// cell search corrects the guess against the actual nodes, so this only decides speed, never the
// answer.
constexpr double kUniformTolerance = 1e-6;

std::string number(double x) {
  std::ostringstream s;
  s.precision(12);
  s << x;
  return s.str();
}

// ---- validation of gridded data ----------------------------------------------------------------

struct DataCheck {
  const std::string& source;
  [[noreturn]] void fail(std::string_view dataset, const std::string& what) const {
    throw InputError("forcing file '" + source + "', dataset '" + std::string(dataset) +
                     "': " + what);
  }
  void axis(std::string_view dataset, const std::vector<double>& a, std::size_t min_size) const {
    if (a.size() < min_size) {
      fail(dataset, "has " + std::to_string(a.size()) + " values; at least " +
                        std::to_string(min_size) + " are needed");
    }
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!std::isfinite(a[i])) {
        fail(dataset, "value " + std::to_string(i) + " is not finite");
      }
      if (i > 0 && !(a[i] > a[i - 1])) {
        fail(dataset, "is not strictly ascending: value " + std::to_string(i) + " (" +
                          number(a[i]) + ") follows " + number(a[i - 1]));
      }
    }
  }
  void component(std::string_view dataset, const std::vector<double>& c, std::size_t nt,
                 std::size_t nlat, std::size_t nlon, const std::vector<std::uint8_t>& valid) const {
    if (c.size() != nt * nlat * nlon) {
      fail(dataset, "has " + std::to_string(c.size()) + " values; [time_s, lat_deg, lon_deg] = [" +
                        std::to_string(nt) + ", " + std::to_string(nlat) + ", " +
                        std::to_string(nlon) + "] needs " + std::to_string(nt * nlat * nlon));
    }
    for (std::size_t n = 0; n < c.size(); ++n) {
      if ((valid.empty() || valid[n] != 0) && !std::isfinite(c[n])) {
        const std::size_t i = n % nlon;
        const std::size_t j = (n / nlon) % nlat;
        const std::size_t k = n / (nlon * nlat);
        fail(dataset, "value [" + std::to_string(k) + ", " + std::to_string(j) + ", " +
                          std::to_string(i) + "] is not finite");
      }
    }
  }
};

GriddedField::Axis make_axis(const std::vector<double>& values, double scale) {
  GriddedField::Axis axis;
  axis.nodes.reserve(values.size());
  for (const double x : values) {
    axis.nodes.push_back(x * scale);
  }
  const std::size_t n = axis.nodes.size();
  if (n < 2) {
    axis.uniform = true;
    return axis;
  }
  const double first = axis.nodes.front();
  const double step = (axis.nodes.back() - first) / static_cast<double>(n - 1);
  axis.inv_step = 1.0 / step;
  axis.uniform = true;
  for (std::size_t i = 0; i < n; ++i) {
    const double ideal = first + static_cast<double>(i) * step;
    if (std::abs(axis.nodes[i] - ideal) > kUniformTolerance * step) {
      axis.uniform = false;
      break;
    }
  }
  return axis;
}

}  // namespace

// ---- EddyField, ShearField --------------------------------------------------------------------

EddyField::EddyField(const Vec3& centre_unit, double core_radius_m, double peak,
                     bool counterclockwise, EddyProfile profile, double radius_m)
    : centre_(centre_unit.normalized()),
      core_radius_m_(core_radius_m),
      peak_(peak),
      sign_(counterclockwise ? 1.0 : -1.0),
      profile_(profile),
      radius_m_(radius_m) {}

Vec2 EddyField::sample_en(const Vec3& point_unit, double /*t_s*/) const {
  // c × p is tangent at p to the small circle about c, pointing counter-clockwise seen from
  // above; |c × p| = sin(θ) with θ the central angle.
  const Vec3 axis = centre_.cross(point_unit);
  const double s = axis.norm();
  if (s == 0.0) {
    return Vec2::Zero();  // the centre or its antipode: no direction
  }
  const double r = radius_m_ * std::atan2(s, centre_.dot(point_unit));
  const double x = r / core_radius_m_;
  const double speed = profile_ == EddyProfile::gaussian ? peak_ * x * std::exp(0.5 * (1.0 - x * x))
                       : x < 1.0                         ? peak_ * x
                                                         : peak_ / x;
  const Vec3 velocity = (sign_ * speed / s) * axis;
  const geom::Mat3 enu = geom::east_north_up(point_unit);
  return {velocity.dot(enu.col(0)), velocity.dot(enu.col(1))};
}

ShearField::ShearField(double east_at_ref, double east_rate_per_m, double north, double ref_lat_rad,
                       double radius_m)
    : east_at_ref_(east_at_ref),
      east_rate_per_m_(east_rate_per_m),
      north_(north),
      ref_lat_rad_(ref_lat_rad),
      radius_m_(radius_m) {}

Vec2 ShearField::sample_en(const Vec3& point_unit, double /*t_s*/) const {
  const double lat_rad = std::atan2(point_unit.z(), std::hypot(point_unit.x(), point_unit.y()));
  const double y_m = radius_m_ * (lat_rad - ref_lat_rad_);
  return {east_at_ref_ + east_rate_per_m_ * y_m, north_};
}

// ---- GriddedField -----------------------------------------------------------------------------

std::size_t GriddedField::Axis::cell(double x) const noexcept {
  const std::size_t last_cell = nodes.size() - 2;
  std::size_t i = 0;
  if (uniform) {
    const double guess = (x - nodes.front()) * inv_step;
    i = guess <= 0.0                              ? 0
        : guess >= static_cast<double>(last_cell) ? last_cell
                                                  : static_cast<std::size_t>(guess);
    // The guess assumes exactly equal spacing; step to the cell that holds x among the actual
    // nodes (at most one step for an axis within kUniformTolerance of uniform).
    while (i > 0 && x < nodes[i]) {
      --i;
    }
    while (i < last_cell && x > nodes[i + 1]) {
      ++i;
    }
  } else {
    const auto above = std::upper_bound(nodes.begin(), nodes.end(), x);
    const auto k = static_cast<std::size_t>(above - nodes.begin());
    i = k == 0 ? 0 : std::min(k - 1, last_cell);
  }
  return i;
}

GriddedField::GriddedField(GridData data, std::string source_name, std::string label,
                           MaskedPoints masked)
    : masked_(masked), source_name_(std::move(source_name)), label_(std::move(label)) {
  const DataCheck check{source_name_};
  check.axis("/lon_deg", data.lon_deg, 2);
  check.axis("/lat_deg", data.lat_deg, 2);
  check.axis("/time_s", data.time_s, 1);
  const double span_deg = data.lon_deg.back() - data.lon_deg.front();
  if (span_deg > 360.0) {
    check.fail("/lon_deg", "spans " + number(span_deg) + " degrees; at most 360 are allowed");
  }
  if (data.lat_deg.front() < -90.0 || data.lat_deg.back() > 90.0) {
    check.fail("/lat_deg", "runs from " + number(data.lat_deg.front()) + " to " +
                               number(data.lat_deg.back()) + "; latitudes lie in [-90, 90]");
  }
  const std::size_t nt = data.time_s.size();
  const std::size_t nlat = data.lat_deg.size();
  const std::size_t nlon = data.lon_deg.size();
  if (!data.valid.empty() && data.valid.size() != nt * nlat * nlon) {
    check.fail("/u", "has a mask of " + std::to_string(data.valid.size()) + " flags; [time_s, " +
                         "lat_deg, lon_deg] needs " + std::to_string(nt * nlat * nlon));
  }
  check.component("/u", data.u, nt, nlat, nlon, data.valid);
  check.component("/v", data.v, nt, nlat, nlon, data.valid);

  // Periodic when the wrap-around gap is no larger than the largest spacing (a global grid with
  // or without a repeated column); the slack absorbs rounding of degree values.
  double max_spacing_deg = 0.0;
  for (std::size_t i = 1; i < nlon; ++i) {
    max_spacing_deg = std::max(max_spacing_deg, data.lon_deg[i] - data.lon_deg[i - 1]);
  }
  periodic_ = 360.0 - span_deg <= max_spacing_deg * (1.0 + 1e-9);

  lon_ = make_axis(data.lon_deg, geom::kPi / 180.0);
  lat_ = make_axis(data.lat_deg, geom::kPi / 180.0);
  time_ = make_axis(data.time_s, 1.0);
  uv_.resize(2 * data.u.size());
  const bool masked_values = !data.valid.empty();
  for (std::size_t n = 0; n < data.u.size(); ++n) {
    // A masked node never carries weight; zero keeps non-finite fill values out of the sums.
    const bool ok = !masked_values || data.valid[n] != 0;
    uv_[2 * n] = ok ? data.u[n] : 0.0;
    uv_[2 * n + 1] = ok ? data.v[n] : 0.0;
  }
  valid_ = std::move(data.valid);
}

void GriddedField::all_masked(double lon_rad, double lat_rad, std::size_t record) const {
  throw InputError(label_ + ": point (lon " + number(geom::rad_to_deg(lon_rad)) + " deg, lat " +
                   number(geom::rad_to_deg(lat_rad)) + " deg) has no valid grid node around it " +
                   "in record " + std::to_string(record) + " of '" + source_name_ +
                   "' (the four nodes are masked by _FillValue or missing_value, or the valid " +
                   "ones carry no bilinear weight); allowed: points with a valid node around " +
                   "them, or masked = \"zero\" to take the field as zero there");
}

void GriddedField::out_of_grid(double lon_rad, double lat_rad) const {
  throw InputError(label_ + ": point (lon " + number(geom::rad_to_deg(lon_rad)) + " deg, lat " +
                   number(geom::rad_to_deg(lat_rad)) + " deg) lies outside the forcing grid of '" +
                   source_name_ + "' (lon " + number(geom::rad_to_deg(lon_.nodes.front())) +
                   " to " + number(geom::rad_to_deg(lon_.nodes.back())) + " deg, lat " +
                   number(geom::rad_to_deg(lat_.nodes.front())) + " to " +
                   number(geom::rad_to_deg(lat_.nodes.back())) + " deg" +
                   (periodic_ ? ")" : "; not periodic in longitude)"));
}

Vec2 GriddedField::sample_en(const Vec3& point_unit, double t_s) const {
  const geom::LonLat ll = geom::lonlat_from_unit(point_unit);
  const std::vector<double>& lats = lat_.nodes;
  const std::vector<double>& lons = lon_.nodes;
  const std::size_t nlon = lons.size();
  const std::size_t nlat = lats.size();

  // Latitude: inside [first, last] (the tolerance only absorbs conversion rounding).
  if (!(ll.lat_rad >= lats.front() - kEdgeTolerance_rad &&
        ll.lat_rad <= lats.back() + kEdgeTolerance_rad)) {
    out_of_grid(ll.lon_rad, ll.lat_rad);
  }
  const double lat = std::clamp(ll.lat_rad, lats.front(), lats.back());
  const std::size_t j = lat_.cell(lat);
  const double b = (lat - lats[j]) / (lats[j + 1] - lats[j]);

  // Longitude: offset from the first node, taken into [0, 2π), so that any convention of the
  // grid (0..360, -180..180, a box across the antimeridian) sees the point in its own window.
  double d = ll.lon_rad - lons.front();
  d -= kTwoPi * std::floor(d / kTwoPi);
  const double span = lons.back() - lons.front();
  std::size_t i0 = 0;
  std::size_t i1 = 1;
  double a = 0.0;
  if (d <= span + kEdgeTolerance_rad) {
    const double lon = std::min(lons.front() + d, lons.back());
    i0 = lon_.cell(lon);
    i1 = i0 + 1;
    a = (lon - lons[i0]) / (lons[i1] - lons[i0]);
  } else if (periodic_) {
    // The wrap cell between the last node and the first one + 2π (its width is positive here:
    // d lies beyond span, below 2π).
    i0 = nlon - 1;
    i1 = 0;
    a = std::min((d - span) / (kTwoPi - span), 1.0);
  } else if (d < kTwoPi - kEdgeTolerance_rad) {
    out_of_grid(ll.lon_rad, ll.lat_rad);
  }
  // (else: a hair west of the first node, taken as on it: i0 = 0, a = 0.)

  // Time: linear between records, the end records held outside the range.
  const std::vector<double>& ts = time_.nodes;
  std::size_t k0 = 0;
  double c = 0.0;
  if (ts.size() > 1 && t_s > ts.front()) {
    if (t_s >= ts.back()) {
      k0 = ts.size() - 1;
    } else {
      k0 = time_.cell(t_s);
      c = (t_s - ts[k0]) / (ts[k0 + 1] - ts[k0]);
    }
  }

  const double w00 = (1.0 - a) * (1.0 - b);
  const double w10 = a * (1.0 - b);
  const double w01 = (1.0 - a) * b;
  const double w11 = a * b;
  const auto bilinear = [&](std::size_t k) -> Vec2 {
    const double* row0 = uv_.data() + 2 * ((k * nlat + j) * nlon);
    const double* row1 = row0 + 2 * nlon;
    if (valid_.empty()) {
      return Vec2(w00 * row0[2 * i0] + w10 * row0[2 * i1] + w01 * row1[2 * i0] + w11 * row1[2 * i1],
                  w00 * row0[2 * i0 + 1] + w10 * row0[2 * i1 + 1] + w01 * row1[2 * i0 + 1] +
                      w11 * row1[2 * i1 + 1]);
    }
    // Masked nodes drop out and the remaining weights are renormalised, so that a valid node
    // still returns its own value and a field next to land is not pulled towards zero.
    const std::uint8_t* m0 = valid_.data() + (k * nlat + j) * nlon;
    const std::uint8_t* m1 = m0 + nlon;
    const double v00 = m0[i0] != 0 ? w00 : 0.0;
    const double v10 = m0[i1] != 0 ? w10 : 0.0;
    const double v01 = m1[i0] != 0 ? w01 : 0.0;
    const double v11 = m1[i1] != 0 ? w11 : 0.0;
    const double sum = v00 + v10 + v01 + v11;
    if (!(sum > 0.0)) {
      if (masked_ == MaskedPoints::zero) return Vec2(0.0, 0.0);
      all_masked(ll.lon_rad, ll.lat_rad, k);
    }
    return Vec2(v00 * row0[2 * i0] + v10 * row0[2 * i1] + v01 * row1[2 * i0] + v11 * row1[2 * i1],
                v00 * row0[2 * i0 + 1] + v10 * row0[2 * i1 + 1] + v01 * row1[2 * i0 + 1] +
                    v11 * row1[2 * i1 + 1]) /
           sum;
  };
  if (c == 0.0) {
    return bilinear(k0);
  }
  return (1.0 - c) * bilinear(k0) + c * bilinear(k0 + 1);
}

GriddedField load_gridded_field(const std::filesystem::path& file, FieldQuantity quantity,
                                std::string label) {
  const h5::File f = h5::File::open_read_only(file);
  const std::string name = file.string();
  const DataCheck check{name};
  const auto text = [](const h5::Shape& s) {
    std::string out = "[";
    for (std::size_t i = 0; i < s.size(); ++i) out += (i > 0 ? ", " : "") + std::to_string(s[i]);
    return out + "]";
  };
  // Every shape is checked against the others and against the limits before a value is read or
  // a byte allocated: a file may declare dimensions far larger than its data (or than memory).
  const auto axis_dataset = [&](const char* path, std::size_t min_size) {
    h5::Dataset ds = f.open_dataset(path);
    const h5::Shape shape = ds.shape();
    const std::string allowed = "a 1-D dataset of " + std::to_string(min_size) + " to " +
                                std::to_string(GridLimits::kMaxAxisNodes) + " values";
    if (shape.size() != 1) check.fail(path, "has shape " + text(shape) + "; allowed: " + allowed);
    if (shape[0] < min_size) {
      check.fail(path, "has " + std::to_string(shape[0]) + " values; at least " +
                           std::to_string(min_size) + " are needed (allowed: " + allowed + ")");
    }
    if (shape[0] > GridLimits::kMaxAxisNodes) {
      check.fail(path, "has " + std::to_string(shape[0]) + " values; allowed: " + allowed);
    }
    return ds;
  };
  const h5::Dataset lon = axis_dataset("/lon_deg", 2);
  const h5::Dataset lat = axis_dataset("/lat_deg", 2);
  const h5::Dataset time = axis_dataset("/time_s", 1);
  const h5::Shape expected{time.rows(), lat.rows(), lon.rows()};
  // Each factor is at most kMaxAxisNodes (1e6), so the products cannot overflow 64 bits.
  const std::size_t grid_values = expected[0] * expected[1] * expected[2];
  if (grid_values > GridLimits::kMaxGridValues) {
    check.fail("/u", "[time_s, lat_deg, lon_deg] = " + text(expected) + " needs " +
                         std::to_string(grid_values) + " values per component; allowed: at most " +
                         std::to_string(GridLimits::kMaxGridValues));
  }
  const std::string units_allowed =
      quantity == FieldQuantity::velocity ? "'m s-1' or 'm/s'" : "'1'";
  std::array<h5::Dataset, 2> components;
  for (std::size_t c = 0; c < 2; ++c) {
    const char* path = c == 0 ? "/u" : "/v";
    components[c] = f.open_dataset(path);
    const h5::Shape shape = components[c].shape();
    if (shape != expected) {
      check.fail(path, "has rank " + std::to_string(shape.size()) + " and shape " + text(shape) +
                           "; [time_s, lat_deg, lon_deg] needs rank 3 and shape " + text(expected));
    }
    const std::string units =
        h5::read_fixed_string_attribute(components[c], "units", GridLimits::kMaxUnitsBytes);
    const bool ok =
        quantity == FieldQuantity::velocity ? (units == "m s-1" || units == "m/s") : units == "1";
    if (!ok) {
      check.fail(path, "attribute 'units' is '" + units + "'; a " +
                           std::string(to_string(quantity)) + " field needs " + units_allowed);
    }
  }
  GridData data;
  data.lon_deg = lon.read<double>(1).values;
  data.lat_deg = lat.read<double>(1).values;
  data.time_s = time.read<double>(1).values;
  data.u = components[0].read<double>(3).values;
  data.v = components[1].read<double>(3).values;
  return GriddedField(std::move(data), name, std::move(label));
}

// ---- ForcingField -----------------------------------------------------------------------------

ForcingField::ForcingField() : source_(std::make_shared<UniformField>(Vec2::Zero())) {}

ForcingField::ForcingField(std::shared_ptr<const FieldSource> source, double turning_angle_rad)
    : source_(std::move(source)),
      turning_angle_rad_(turning_angle_rad),
      cos_(std::cos(turning_angle_rad)),
      sin_(std::sin(turning_angle_rad)) {}

// ---- names and the factory --------------------------------------------------------------------

namespace {

template <class E, std::size_t N>
std::optional<E> from_name(const std::array<std::string_view, N>& names, std::string_view name) {
  for (std::size_t i = 0; i < N; ++i) {
    if (names[i] == name) {
      return static_cast<E>(i);
    }
  }
  return std::nullopt;
}

template <class E, std::size_t N>
std::string_view to_name(const std::array<std::string_view, N>& names, E value) {
  const auto i = static_cast<std::size_t>(value);
  return i < N ? names[i] : std::string_view("unknown");
}

struct ConfigCheck {
  std::string prefix;  // "<label>.<kind>."
  [[noreturn]] void fail(std::string_view key, double value, const std::string& allowed) const {
    throw InputError(prefix + std::string(key) + " = " + number(value) + ": " + allowed);
  }
  void finite(std::string_view key, double value) const {
    if (!std::isfinite(value)) {
      fail(key, value, "must be a finite number");
    }
  }
  void in_range(std::string_view key, double value, double lo, double hi) const {
    if (!(value >= lo && value <= hi)) {
      fail(key, value, "must lie in [" + number(lo) + ", " + number(hi) + "]");
    }
  }
};

}  // namespace

std::string_view to_string(FieldKind kind) noexcept {
  return to_name(kFieldKindNames, kind);
}
std::string_view to_string(EddySense sense) noexcept {
  return to_name(kEddySenseNames, sense);
}
std::string_view to_string(EddyProfile profile) noexcept {
  return to_name(kEddyProfileNames, profile);
}
std::string_view to_string(FieldQuantity quantity) noexcept {
  return to_name(kFieldQuantityNames, quantity);
}
std::optional<FieldKind> field_kind_from_string(std::string_view name) noexcept {
  return from_name<FieldKind>(kFieldKindNames, name);
}
std::optional<EddySense> eddy_sense_from_string(std::string_view name) noexcept {
  return from_name<EddySense>(kEddySenseNames, name);
}
std::optional<EddyProfile> eddy_profile_from_string(std::string_view name) noexcept {
  return from_name<EddyProfile>(kEddyProfileNames, name);
}
std::optional<FieldQuantity> field_quantity_from_string(std::string_view name) noexcept {
  return from_name<FieldQuantity>(kFieldQuantityNames, name);
}
std::string_view to_string(MaskedPoints masked) noexcept {
  return to_name(kMaskedPointsNames, masked);
}
std::optional<MaskedPoints> masked_points_from_string(std::string_view name) noexcept {
  return from_name<MaskedPoints>(kMaskedPointsNames, name);
}

ForcingField make_forcing_field(const FieldConfig& config) {
  const ConfigCheck top{config.label + "."};
  top.in_range("turning_angle_deg", config.turning_angle_deg, -180.0, 180.0);
  top.finite("radius_m", config.radius_m);
  if (!(config.radius_m > 0.0)) {
    top.fail("radius_m", config.radius_m, "must be > 0");
  }
  const double turning_rad = geom::deg_to_rad(config.turning_angle_deg);
  const ConfigCheck check{config.label + "." + std::string(to_string(config.kind)) + "."};

  switch (config.kind) {
    case FieldKind::uniform: {
      const UniformFieldConfig& u = config.uniform;
      check.finite("east", u.east);
      check.finite("north", u.north);
      return ForcingField(std::make_shared<UniformField>(Vec2(u.east, u.north)), turning_rad);
    }
    case FieldKind::eddy: {
      const EddyFieldConfig& e = config.eddy;
      check.finite("centre_lon_deg", e.centre_lon_deg);
      check.in_range("centre_lat_deg", e.centre_lat_deg, -90.0, 90.0);
      check.finite("core_radius_m", e.core_radius_m);
      if (!(e.core_radius_m > 0.0)) {
        check.fail("core_radius_m", e.core_radius_m, "must be > 0");
      }
      check.finite("peak", e.peak);
      if (!(e.peak >= 0.0)) {
        check.fail("peak", e.peak, "must be >= 0 (the sense sets the direction)");
      }
      const bool hemisphere_sense =
          e.sense == EddySense::cyclonic || e.sense == EddySense::anticyclonic;
      if (hemisphere_sense && e.centre_lat_deg == 0.0) {
        throw InputError(check.prefix + "sense = \"" + std::string(to_string(e.sense)) +
                         "\": undefined for a centre on the equator (centre_lat_deg = 0); use "
                         "\"counterclockwise\" or \"clockwise\"");
      }
      const bool north = e.centre_lat_deg > 0.0;
      const bool ccw = e.sense == EddySense::counterclockwise ||
                       (e.sense == EddySense::cyclonic && north) ||
                       (e.sense == EddySense::anticyclonic && !north);
      const Vec3 centre = geom::unit_from_lonlat(
          {geom::deg_to_rad(e.centre_lon_deg), geom::deg_to_rad(e.centre_lat_deg)});
      return ForcingField(std::make_shared<EddyField>(centre, e.core_radius_m, e.peak, ccw,
                                                      e.profile, config.radius_m),
                          turning_rad);
    }
    case FieldKind::shear: {
      const ShearFieldConfig& s = config.shear;
      check.finite("east_at_ref", s.east_at_ref);
      check.finite("east_rate_per_m", s.east_rate_per_m);
      check.finite("north", s.north);
      check.in_range("ref_lat_deg", s.ref_lat_deg, -90.0, 90.0);
      return ForcingField(
          std::make_shared<ShearField>(s.east_at_ref, s.east_rate_per_m, s.north,
                                       geom::deg_to_rad(s.ref_lat_deg), config.radius_m),
          turning_rad);
    }
    case FieldKind::gridded: {
      if (config.gridded.file.empty()) {
        throw InputError(check.prefix + "file: missing; give the path of an HDF5 forcing file");
      }
      return ForcingField(std::make_shared<GriddedField>(load_gridded_field(
                              config.gridded.file, config.quantity, config.label)),
                          turning_rad);
    }
    case FieldKind::netcdf: {
      const NetcdfFieldConfig& n = config.netcdf;
      if (n.file.empty()) {
        throw InputError(check.prefix + "file: missing; give the path of a netCDF-4 file");
      }
      for (const auto& [key, value] :
           {std::pair<const char*, const std::string&>{"u_variable", n.u_variable},
            {"v_variable", n.v_variable}}) {
        if (value.empty()) {
          throw InputError(check.prefix + key +
                           ": missing; give the name of the netCDF variable (a slope field has "
                           "no default)");
        }
      }
      if (n.depth_index < 0) {
        throw InputError(check.prefix + "depth_index = " + std::to_string(n.depth_index) +
                         ": must be an integer >= 0");
      }
      return ForcingField(
          std::make_shared<GriddedField>(load_netcdf_field(n, config.quantity, config.label)),
          turning_rad);
    }
  }
  throw InputError(config.label +
                   ".kind: unknown field kind; allowed: uniform, eddy, shear, "
                   "gridded, netcdf");
}

}  // namespace qusi::model
