#include "cases/lattice.hpp"

#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>
#include <utility>

#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/errors.hpp"
#include "core/model/limits.hpp"

namespace qusi::cases {

namespace {

// SplitMix64: a tiny, well-mixed, portable generator, so the lattice is the same on every
// platform and standard library for a given seed.
std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

double unit_interval(std::uint64_t bits) {  // [0, 1)
  return static_cast<double>(bits >> 11) * (1.0 / 9007199254740992.0);
}

}  // namespace

model::ElementFile hex_lattice(const HexLatticeSpec& spec) {
  const auto bad = [](const std::string& key, const std::string& allowed) {
    throw InputError("hex lattice: " + key + " must be " + allowed);
  };
  const std::string count_allowed =
      "an integer in [1, " + std::to_string(model::kMaxElements) + "]";
  if (spec.rows < 1 || spec.rows > model::kMaxElements) bad("rows", count_allowed);
  if (spec.cols < 1 || spec.cols > model::kMaxElements) bad("cols", count_allowed);
  // Bounded before anything is allocated (core/model/limits.hpp); both factors are at most 2e7,
  // so the 64-bit product cannot overflow.
  const std::int64_t count = std::int64_t{spec.rows} * std::int64_t{spec.cols};
  if (count > model::kMaxElements) {
    throw InputError("hex lattice: rows x cols = " + std::to_string(spec.rows) + " x " +
                     std::to_string(spec.cols) + " = " + std::to_string(count) +
                     " elements; allowed: at most " + std::to_string(model::kMaxElements));
  }
  if (!(spec.side_m > 0.0) || !std::isfinite(spec.side_m)) bad("side_m", "a finite number > 0");
  if (!(spec.perturbation >= 0.0 && spec.perturbation < 0.2)) bad("perturbation", "in [0, 0.2)");
  if (!(std::abs(spec.centre_lat_deg) <= 90.0)) bad("centre_lat_deg", "in [-90, 90]");

  // Vertex (i, j) sits at x = i (√3/2) s, y = j s/2 relative to the patch origin.
  const double s = spec.side_m;
  const double hx = 0.5 * std::sqrt(3.0) * s;
  const double hy = 0.5 * s;
  // Centre the patch on the centre point.
  const double x0 = 0.5 * (2.0 * (spec.cols - 1) + (spec.rows > 1 ? 1.0 : 0.0)) * hx;
  const double y0 = 0.5 * 3.0 * (spec.rows - 1) * hy;
  // Gnomonic plane of the centre with x east and y north.
  const geom::Mat3 enu = geom::east_north_up(geom::unit_from_lonlat(
      {geom::deg_to_rad(spec.centre_lon_deg), geom::deg_to_rad(spec.centre_lat_deg)}));

  std::map<std::pair<int, int>, model::LonLatDeg> cache;
  const auto vertex = [&](int i, int j) {
    const auto key = std::make_pair(i, j);
    if (auto it = cache.find(key); it != cache.end()) return it->second;
    double x = i * hx - x0;
    double y = j * hy - y0;
    if (spec.perturbation > 0.0) {
      const std::uint64_t h = splitmix(spec.seed ^ splitmix((static_cast<std::uint64_t>(i) << 32) ^
                                                            static_cast<std::uint32_t>(j)));
      const double r = spec.perturbation * s * std::sqrt(unit_interval(h));
      const double a = 2.0 * geom::kPi * unit_interval(splitmix(h));
      x += r * std::cos(a);
      y += r * std::sin(a);
    }
    const geom::LonLat ll = geom::lonlat_from_unit(
        (spec.radius_m * enu.col(2) + x * enu.col(0) + y * enu.col(1)).normalized());
    model::LonLatDeg d{geom::rad_to_deg(ll.lon_rad), geom::rad_to_deg(ll.lat_rad)};
    cache.emplace(key, d);
    return d;
  };

  // Offsets of a hexagon's vertices from its centre (i_c, j_c), counter-clockwise from 30°.
  constexpr int kDi[6] = {1, 0, -1, -1, 0, 1};
  constexpr int kDj[6] = {1, 2, 1, -1, -2, -1};
  model::ElementFile file;
  file.source = "hex lattice";
  file.defaults = spec.material;
  file.records.reserve(static_cast<std::size_t>(count));
  for (int row = 0; row < spec.rows; ++row) {
    for (int col = 0; col < spec.cols; ++col) {
      const int ic = 2 * col + (row & 1);  // odd rows shifted by half a hexagon
      const int jc = 3 * row;
      model::ElementRecord rec;
      rec.material = spec.material;
      for (int k = 0; k < 6; ++k) rec.vertices.push_back(vertex(ic + kDi[k], jc + kDj[k]));
      file.records.push_back(std::move(rec));
    }
  }
  model::validate_element_file(file);
  return file;
}

}  // namespace qusi::cases
