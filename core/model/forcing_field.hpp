// Forcing fields: the 10 m wind and near-surface ocean current of the drag law (eq 3) and the
// sea-surface slope ∇H_o of eq 5, as 2-D tangent vector fields on the sphere. A field is sampled
// at a point (global unit vector, core/geom/sphere.hpp) and a model time t (s) and returns its
// east/north components: m/s for velocities, dimensionless for the slope.
//
// Sect. 2.1 step 3 ("linearly interpolating between time records") and step 5 ("bilinear
// interpolations ... at the centroid of each element") are GriddedField: bilinear in lon/lat,
// linear in time. UniformField, EddyField and ShearField are analytic fields for idealised
// cases. ForcingField wraps any of them and applies the fixed turning angle of Sect. 2.2 ("a
// fixed rotation can be applied to the orientation of the wind or current vector"); it costs one
// virtual call per sample, never allocates, and is safe to sample from many threads (every field
// is immutable once built). The formats and every parameter are documented in
// docs/forcing-format.md.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/geom/types.hpp"

namespace qusi::model {

using geom::Vec2;
using geom::Vec3;

/// What a field represents; it fixes the units a gridded file must declare.
enum class FieldQuantity : std::uint8_t {
  velocity,  ///< wind or current, m/s
  slope,     ///< sea-surface slope ∇H_o, dimensionless (m/m)
};

/// A tangent vector field on the sphere (abstract; see the implementations below).
class FieldSource {
 public:
  virtual ~FieldSource() = default;
  /// East/north components at point_unit (a global unit vector) and model time t_s. Near a
  /// pole the east/north frame is core/geom/sphere.hpp's east_north_up.
  virtual Vec2 sample_en(const Vec3& point_unit, double t_s) const = 0;
};

/// The same east/north vector everywhere and always.
class UniformField final : public FieldSource {
 public:
  explicit UniformField(const Vec2& value_en) : value_(value_en) {}
  Vec2 sample_en(const Vec3& /*point_unit*/, double /*t_s*/) const override { return value_; }

 private:
  Vec2 value_;
};

/// Radial profile of an eddy's speed.
enum class EddyProfile : std::uint8_t {
  /// speed(r) = peak (r/rc) exp((1 − r²/rc²)/2): the velocity of a Gaussian streamfunction
  /// ψ ∝ exp(−r²/(2 rc²)); smooth everywhere, maximal at r = rc.
  gaussian,
  /// speed(r) = peak r/rc inside the core, peak rc/r outside: solid-body core, potential-vortex
  /// exterior; continuous but with a kink at r = rc.
  rankine,
};

/// Sense of rotation of an eddy. Cyclonic means the sense of the planet's rotation about the
/// local vertical: counter-clockwise seen from above (from outside the sphere) for a centre in
/// the northern hemisphere, clockwise in the southern one; it is undefined on the equator, where
/// only the explicit senses are accepted.
enum class EddySense : std::uint8_t { cyclonic, anticyclonic, counterclockwise, clockwise };

/// A vortex about a centre: velocity tangent to the small circles about the centre, speed a
/// function of the great-circle distance r from it (EddyProfile). Zero at the centre and at its
/// antipode, where the direction is undefined. Time-independent.
class EddyField final : public FieldSource {
 public:
  /// centre_unit: unit vector of the centre; core_radius_m > 0: rc; peak ≥ 0: the speed at
  /// r = rc (field units); counterclockwise: the sense seen from above; radius_m: the sphere's.
  EddyField(const Vec3& centre_unit, double core_radius_m, double peak, bool counterclockwise,
            EddyProfile profile, double radius_m);
  Vec2 sample_en(const Vec3& point_unit, double t_s) const override;

 private:
  Vec3 centre_;
  double core_radius_m_;
  double peak_;
  double sign_;  ///< +1 counter-clockwise seen from above, −1 clockwise
  EddyProfile profile_;
  double radius_m_;
};

/// A zonal shear flow: east = east_at_ref + east_rate_per_m · y with y = R (φ − φ_ref) the
/// northward great-circle distance from the reference latitude φ_ref; north is constant.
/// Time-independent.
class ShearField final : public FieldSource {
 public:
  ShearField(double east_at_ref, double east_rate_per_m, double north, double ref_lat_rad,
             double radius_m);
  Vec2 sample_en(const Vec3& point_unit, double t_s) const override;

 private:
  double east_at_ref_;
  double east_rate_per_m_;
  double north_;
  double ref_lat_rad_;
  double radius_m_;
};

/// Gridded field data as stored in the file (docs/forcing-format.md): axes in degrees and
/// seconds, components row-major [time][lat][lon].
struct GridData {
  std::vector<double> lon_deg;  ///< [nlon], strictly ascending, nlon ≥ 2, span ≤ 360
  std::vector<double> lat_deg;  ///< [nlat], strictly ascending, nlat ≥ 2, within [−90, 90]
  std::vector<double> time_s;   ///< [nt], strictly ascending, nt ≥ 1, model time
  std::vector<double> u;        ///< east component, nt·nlat·nlon values
  std::vector<double> v;        ///< north component, same layout
  /// Empty: every node holds data. Otherwise nt·nlat·nlon flags in the layout of u: 1 where the
  /// node holds data, 0 where it is masked (a netCDF _FillValue); u and v are ignored there.
  std::vector<std::uint8_t> valid;
};

/// What a sample does where a record's four nodes around the point are all masked (or the
/// valid ones carry no bilinear weight): with some valid nodes the weights are renormalised over
/// them, with none there is no value to interpolate.
enum class MaskedPoints : std::uint8_t {
  error,  ///< throw qusi::InputError naming the field, the point, the record and the file
  zero,   ///< the record contributes a zero vector there (e.g. currents under land-fast ice)
};

/// A field on a lon/lat grid with time records, held entirely in memory: bilinear in longitude
/// and latitude (in degree space), linear in time; before the first record and after the last,
/// the end record holds. The grid is periodic in longitude when it covers the full circle (the
/// gap between the last longitude and the first + 360° is no larger than the largest spacing);
/// otherwise a point outside the lon/lat box throws qusi::InputError naming the point. Longitudes
/// may use any convention (0..360, −180..180, a box across the antimeridian): a point is mapped
/// to the grid's 360° window. Uniformly spaced axes are located in O(1), others by bisection.
class GriddedField final : public FieldSource {
 public:
  /// A monotone axis with O(1) location when the spacing is uniform.
  struct Axis {
    std::vector<double> nodes;
    double inv_step = 0.0;  ///< 1 / mean spacing
    bool uniform = false;
    /// Cell index i (nodes[i] ≤ x ≤ nodes[i + 1]) for x within [nodes.front(), nodes.back()].
    std::size_t cell(double x) const noexcept;
  };

  /// Validates data (strict order, sizes, finiteness of the valid values); errors are
  /// qusi::InputError naming source_name (the file), the dataset ("/lon_deg", "/u", ...) and
  /// what is wrong. label names the field in sampling errors ("wind", "ocean", ...). masked
  /// applies where data.valid masks every node around a point.
  GriddedField(GridData data, std::string source_name, std::string label,
               MaskedPoints masked = MaskedPoints::error);

  Vec2 sample_en(const Vec3& point_unit, double t_s) const override;

  bool periodic_in_lon() const noexcept { return periodic_; }
  std::size_t lon_count() const noexcept { return lon_.nodes.size(); }
  std::size_t lat_count() const noexcept { return lat_.nodes.size(); }
  std::size_t time_count() const noexcept { return time_.nodes.size(); }
  /// The axes as located at run time: lon and lat nodes in radians, time in seconds.
  const Axis& lon_axis() const noexcept { return lon_; }
  const Axis& lat_axis() const noexcept { return lat_; }
  const Axis& time_axis() const noexcept { return time_; }

 private:
  [[noreturn]] void out_of_grid(double lon_rad, double lat_rad) const;
  [[noreturn]] void all_masked(double lon_rad, double lat_rad, std::size_t record) const;

  Axis lon_;                         ///< radians
  Axis lat_;                         ///< radians
  Axis time_;                        ///< seconds
  std::vector<double> uv_;           ///< interleaved (u, v), [time][lat][lon][2]
  std::vector<std::uint8_t> valid_;  ///< GridData::valid (empty: no mask)
  MaskedPoints masked_ = MaskedPoints::error;
  bool periodic_ = false;
  std::string source_name_;
  std::string label_;
};

/// Limits of a gridded forcing file (docs/forcing-format.md), checked on the declared shapes
/// before anything is read.
struct GridLimits {
  /// Nodes per axis: 1e6 longitudes is a 40 m spacing round the equator, 1e6 records an hourly
  /// series of 114 years; no forcing grid needs more, and the bound keeps every product below.
  static constexpr std::size_t kMaxAxisNodes = 1'000'000;
  /// Values per component (nt·nlat·nlon): the whole field is held in memory, interleaved, so a
  /// file at the limit needs 4 GiB for the field and as much again while it is read. 2^28 holds
  /// a global 0.25° grid (1440 × 721) with 258 hourly records.
  static constexpr std::size_t kMaxGridValues = std::size_t{1} << 28;
  /// The `units` attribute: a fixed-length string of at most this many bytes.
  static constexpr std::size_t kMaxUnitsBytes = 64;
};

/// Read a gridded field from an HDF5 file (layout in docs/forcing-format.md). Shapes are checked
/// against each other and GridLimits before any value is read. The `units` attribute of /u and
/// /v must be a fixed-length string (variable-length strings are refused unread) matching the
/// quantity ("m s-1" or "m/s" for a velocity, "1" for a slope). Errors name the file and the
/// dataset.
GriddedField load_gridded_field(const std::filesystem::path& file, FieldQuantity quantity,
                                std::string label);

/// What the dynamics samples: a field and a fixed turning angle (Sect. 2.2), counter-clockwise
/// positive seen from above, applied to the field's vector. Cheap to copy (the field is shared
/// and immutable). Default-constructed: zero everywhere.
class ForcingField {
 public:
  ForcingField();
  ForcingField(std::shared_ptr<const FieldSource> source, double turning_angle_rad);

  /// East/north components at point_unit and t_s, turned by the turning angle.
  Vec2 sample_en(const Vec3& point_unit, double t_s) const {
    const Vec2 w = source_->sample_en(point_unit, t_s);
    return {cos_ * w.x() - sin_ * w.y(), sin_ * w.x() + cos_ * w.y()};
  }

  double turning_angle_rad() const noexcept { return turning_angle_rad_; }
  const FieldSource& source() const noexcept { return *source_; }

 private:
  std::shared_ptr<const FieldSource> source_;
  double turning_angle_rad_ = 0.0;
  double cos_ = 1.0;
  double sin_ = 0.0;
};

// ---- configuration (what a case file's forcing table maps onto) --------------------------------

enum class FieldKind : std::uint8_t { uniform, eddy, shear, gridded, netcdf };

/// Parameters in the field's units (m/s for a velocity, dimensionless for a slope).
struct UniformFieldConfig {
  double east = 0.0;   ///< east component
  double north = 0.0;  ///< north component
};

struct EddyFieldConfig {
  double centre_lon_deg = 0.0;  ///< centre longitude, degrees east
  double centre_lat_deg = 0.0;  ///< centre latitude, degrees north, [−90, 90]
  double core_radius_m = 0.0;   ///< rc, great-circle distance of the peak speed; required, > 0
  double peak = 0.0;            ///< speed at r = rc (field units), ≥ 0
  EddySense sense = EddySense::cyclonic;
  EddyProfile profile = EddyProfile::gaussian;
};

struct ShearFieldConfig {
  double east_at_ref = 0.0;      ///< east component on the reference latitude
  double east_rate_per_m = 0.0;  ///< d(east)/dy, field units per metre northward (1/s for m/s)
  double north = 0.0;            ///< north component, constant
  double ref_lat_deg = 0.0;      ///< reference latitude, degrees north, [−90, 90]
};

struct GriddedFieldConfig {
  std::filesystem::path file;  ///< HDF5 file; a relative path is used as given (the caller
                               ///< resolves it against the case file's folder)
};

/// A CF-netCDF file (ERA5, Copernicus Marine; docs/forcing-format.md "CF-netCDF files").
struct NetcdfFieldConfig {
  std::filesystem::path file;    ///< netCDF-4 file; relative paths as for GriddedFieldConfig
  std::string u_variable;        ///< east component's variable (no default here: the case file's
                                 ///< defaults are u10 for wind, uo for ocean)
  std::string v_variable;        ///< north component's variable (v10, vo)
  std::int64_t depth_index = 0;  ///< level of a 4-D (time, depth, lat, lon) variable
  MaskedPoints masked = MaskedPoints::error;
  /// The UTC date of model time t = 0 (the case's time.reference_date, "YYYY-MM-DD" or
  /// "YYYY-MM-DDTHH:MM:SSZ"); required: the file's times are converted to seconds since it.
  std::string reference_date;
};

struct FieldConfig {
  std::string label = "forcing";  ///< names the field in error messages ("wind", "ocean", ...)
  FieldKind kind = FieldKind::uniform;
  FieldQuantity quantity = FieldQuantity::velocity;
  double turning_angle_deg = 0.0;  ///< Sect. 2.2, counter-clockwise positive, |angle| ≤ 180
  double radius_m = geom::kEarthRadius_m;  ///< sphere radius for distances (eddy, shear)
  UniformFieldConfig uniform;              ///< used when kind == uniform
  EddyFieldConfig eddy;                    ///< used when kind == eddy
  ShearFieldConfig shear;                  ///< used when kind == shear
  GriddedFieldConfig gridded;              ///< used when kind == gridded
  NetcdfFieldConfig netcdf;                ///< used when kind == netcdf
};

/// Build a field from its configuration, validating every parameter of the chosen kind (the
/// others are ignored). Bad values throw qusi::InputError naming "<label>.<kind>.<key>", the
/// value and the allowed range; the config is never modified.
ForcingField make_forcing_field(const FieldConfig& config);

/// Stable names, as used in case files and outputs.
inline constexpr std::array<std::string_view, 5> kFieldKindNames{"uniform", "eddy", "shear",
                                                                 "gridded", "netcdf"};
inline constexpr std::array<std::string_view, 2> kMaskedPointsNames{"error", "zero"};
inline constexpr std::array<std::string_view, 4> kEddySenseNames{"cyclonic", "anticyclonic",
                                                                 "counterclockwise", "clockwise"};
inline constexpr std::array<std::string_view, 2> kEddyProfileNames{"gaussian", "rankine"};
inline constexpr std::array<std::string_view, 2> kFieldQuantityNames{"velocity", "slope"};

std::string_view to_string(FieldKind kind) noexcept;
std::string_view to_string(EddySense sense) noexcept;
std::string_view to_string(EddyProfile profile) noexcept;
std::string_view to_string(FieldQuantity quantity) noexcept;
std::string_view to_string(MaskedPoints masked) noexcept;
std::optional<FieldKind> field_kind_from_string(std::string_view name) noexcept;
std::optional<EddySense> eddy_sense_from_string(std::string_view name) noexcept;
std::optional<EddyProfile> eddy_profile_from_string(std::string_view name) noexcept;
std::optional<FieldQuantity> field_quantity_from_string(std::string_view name) noexcept;
std::optional<MaskedPoints> masked_points_from_string(std::string_view name) noexcept;

}  // namespace qusi::model
