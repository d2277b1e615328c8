// Named element-set builders for idealised cases (Part II). A builder turns a few numeric
// parameters into an element file; the case file names it (elements.builder) and passes the
// parameters (elements.params). Adding a builder is one function and one row in builders.cpp.
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>

#include "core/model/element_file.hpp"

namespace qusi::cases {

using BuilderParams = std::map<std::string, double>;

struct BuilderParamInfo {
  std::string_view name;
  double default_value;
  std::string_view meaning;  ///< with unit
  /// > 0: the parameter is an element count, an integer in [1, max_count] (the case reader
  /// refuses a fraction or a float before anything is built; the builder checks again).
  std::int64_t max_count = 0;
};

struct BuilderInfo {
  std::string_view name;
  std::string_view description;
  std::span<const BuilderParamInfo> params;
  model::ElementFile (*build)(const BuilderParams& params, double radius_m);
};

std::span<const BuilderInfo> builders() noexcept;

/// The gnomonic plane of the point (lon_deg, lat_deg): its east, north and up unit vectors as
/// columns (geom::east_north_up), x east and y north in the plane.
geom::Mat3 plane_frame(double lon_deg, double lat_deg) noexcept;

/// A point v (m, x east, y north) of the plane of `frame` (plane_frame) on a sphere of radius_m,
/// as the lon/lat an element file holds: the builders' geometry, and the Python bindings' local
/// vertices, so that the same plane points give bitwise the same elements.
model::LonLatDeg lonlat_of_plane_point(const geom::Mat3& frame, double radius_m,
                                       const geom::Vec2& v) noexcept;

/// Build by name with parameters checked against the builder's list (unknown names and
/// parameters are InputErrors naming the nearest valid one); missing parameters take defaults.
model::ElementFile build_elements(std::string_view name, const BuilderParams& params,
                                  double radius_m);

}  // namespace qusi::cases
