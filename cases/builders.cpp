#include "cases/builders.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cases/lattice.hpp"
#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/errors.hpp"
#include "core/model/limits.hpp"

namespace qusi::cases {

namespace {

// Shortest round-trip decimal form of a number, for messages.
std::string shortest(double value) {
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  return std::string(buf.data(), res.ptr);
}

double get(const BuilderParams& p, std::span<const BuilderParamInfo> info, std::string_view key) {
  if (auto it = p.find(std::string(key)); it != p.end()) return it->second;
  for (const auto& row : info) {
    if (row.name == key) return row.default_value;
  }
  return 0.0;
}

// A row of `count` regular hexagons (or squares) running east, flat sides facing along the row,
// in the gnomonic plane of (lon, lat) with x east and y north, centred there; with gap_m = 0
// neighbours share a side and bond, with gap_m > 0 they are apart by that distance face to face;
// stagger_m shifts element k north by k·stagger_m (oblique contacts).
constexpr std::array kRowParams = {
    BuilderParamInfo{"count", 2, "number of elements (an integer in [1, 20000000])",
                     model::kMaxElements},
    BuilderParamInfo{"side_m", 1000.0, "side length, m"},
    BuilderParamInfo{"gap_m", 0.0, "face-to-face gap between neighbours, m (0: bonded)"},
    BuilderParamInfo{"stagger_m", 0.0, "northward shift of element k by k times this, m"},
    BuilderParamInfo{"lon_deg", 0.0, "centre longitude, degrees east"},
    BuilderParamInfo{"lat_deg", 80.0, "centre latitude, degrees north"},
    BuilderParamInfo{"thickness_m", 1.0, "ice thickness, m"},
    BuilderParamInfo{"youngs_modulus_Pa", 1.0e9, "Young's modulus E, Pa"},
};

enum class RowShape { hexagon, square };

model::ElementFile polygon_row(const BuilderParams& p, double radius_m, RowShape shape) {
  const std::string name = shape == RowShape::hexagon ? "hexagon-row" : "square-row";
  // A checked conversion: a fraction, an infinity or a count beyond the limit is refused, never
  // rounded or wrapped (an unchecked lround cast once turned -2147483649 into 2147483647).
  const double count_value = get(p, kRowParams, "count");
  const std::optional<std::int64_t> checked =
      model::integral_in_range(count_value, 1, model::kMaxElements);
  if (!checked) {
    throw InputError("builder " + name + ": count = " + shortest(count_value) +
                     " is not allowed; allowed: an integer in [1, " +
                     std::to_string(model::kMaxElements) + "]");
  }
  const int count = static_cast<int>(*checked);
  const double s = get(p, kRowParams, "side_m");
  const double gap = get(p, kRowParams, "gap_m");
  if (!(s > 0.0)) throw InputError("builder " + name + ": side_m must be > 0");
  if (!(gap >= 0.0)) throw InputError("builder " + name + ": gap_m must be >= 0");
  const double stagger = get(p, kRowParams, "stagger_m");
  // Gnomonic plane of the centre with x east, y north.
  const geom::Mat3 enu = plane_frame(get(p, kRowParams, "lon_deg"), get(p, kRowParams, "lat_deg"));
  const double apothem = shape == RowShape::hexagon ? 0.5 * std::sqrt(3.0) * s : 0.5 * s;
  const double pitch = 2.0 * apothem + gap;
  model::ElementFile file;
  file.source = "builder " + name;
  file.defaults.thickness_m = get(p, kRowParams, "thickness_m");
  file.defaults.youngs_modulus_Pa = get(p, kRowParams, "youngs_modulus_Pa");
  file.defaults.shear_modulus_Pa = file.defaults.youngs_modulus_Pa / 2.6;  // ν = 0.3
  // Face lines: element k spans [left(k), right(k)]; with no gap, right(k) is computed as
  // left(k + 1) so that neighbours share their vertices bit for bit and bond.
  const double x0 = 0.5 * ((count - 1) * pitch + 2.0 * apothem);
  const auto left = [&](int k) { return k * pitch - x0; };
  const auto right = [&](int k) { return gap == 0.0 ? left(k + 1) : left(k) + 2.0 * apothem; };
  for (int k = 0; k < count; ++k) {
    const double l = left(k), r = right(k), c = 0.5 * (l + r), y0 = k * stagger;
    // Pointy-top hexagon, counter-clockwise from 30°, or a square, counter-clockwise from the
    // north-east corner: their flat faces (x = l, x = r) face the row.
    std::vector<geom::Vec2> verts;
    if (shape == RowShape::hexagon) {
      verts = {geom::Vec2(r, y0 + 0.5 * s), geom::Vec2(c, y0 + s), geom::Vec2(l, y0 + 0.5 * s),
               geom::Vec2(l, y0 - 0.5 * s), geom::Vec2(c, y0 - s), geom::Vec2(r, y0 - 0.5 * s)};
    } else {
      verts = {geom::Vec2(r, y0 + 0.5 * s), geom::Vec2(l, y0 + 0.5 * s),
               geom::Vec2(l, y0 - 0.5 * s), geom::Vec2(r, y0 - 0.5 * s)};
    }
    model::ElementRecord rec;
    rec.material = file.defaults;
    for (const geom::Vec2& v : verts)
      rec.vertices.push_back(lonlat_of_plane_point(enu, radius_m, v));
    file.records.push_back(std::move(rec));
  }
  model::validate_element_file(file);
  return file;
}

model::ElementFile hexagon_row(const BuilderParams& p, double radius_m) {
  return polygon_row(p, radius_m, RowShape::hexagon);
}

model::ElementFile square_row(const BuilderParams& p, double radius_m) {
  return polygon_row(p, radius_m, RowShape::square);
}

constexpr std::array kBuilders = {
    BuilderInfo{"hexagon-row", "a row of regular hexagons, bonded (gap 0) or apart", kRowParams,
                &hexagon_row},
    BuilderInfo{"square-row", "a row of squares, bonded (gap 0) or apart", kRowParams, &square_row},
};

}  // namespace

std::span<const BuilderInfo> builders() noexcept {
  return kBuilders;
}

geom::Mat3 plane_frame(double lon_deg, double lat_deg) noexcept {
  return geom::east_north_up(
      geom::unit_from_lonlat({geom::deg_to_rad(lon_deg), geom::deg_to_rad(lat_deg)}));
}

model::LonLatDeg lonlat_of_plane_point(const geom::Mat3& frame, double radius_m,
                                       const geom::Vec2& v) noexcept {
  const geom::Vec3 u =
      geom::Vec3(radius_m * frame.col(2) + v.x() * frame.col(0) + v.y() * frame.col(1))
          .normalized();
  const geom::LonLat ll = geom::lonlat_from_unit(u);
  return {geom::rad_to_deg(ll.lon_rad), geom::rad_to_deg(ll.lat_rad)};
}

model::ElementFile build_elements(std::string_view name, const BuilderParams& params,
                                  double radius_m) {
  for (const BuilderInfo& b : kBuilders) {
    if (b.name != name) continue;
    for (const auto& [key, value] : params) {
      bool known = false;
      for (const auto& row : b.params) known = known || row.name == key;
      if (!known) {
        std::string allowed;
        for (const auto& row : b.params)
          allowed += (allowed.empty() ? "" : ", ") + std::string(row.name);
        throw InputError("builder " + std::string(name) + ": unknown parameter '" + key +
                         "' (allowed: " + allowed + ")");
      }
    }
    return b.build(params, radius_m);
  }
  std::string allowed;
  for (const BuilderInfo& b : kBuilders)
    allowed += (allowed.empty() ? "" : ", ") + std::string(b.name);
  throw InputError("unknown element builder '" + std::string(name) + "' (allowed: " + allowed +
                   ")");
}

}  // namespace qusi::cases
