// A small lattice generator for idealised and benchmark cases: a rectangular patch of pointy-top
// hexagons (side s) in the gnomonic plane of a centre point, mapped onto the sphere. Shared
// vertices are computed once from integer lattice coordinates, so neighbours share them bit for
// bit and bond. An optional random displacement of every vertex (a fraction of s, explicit seed)
// breaks the lattice's regularity (Sect. 5); it is kept small enough that every hexagon stays
// strictly convex.
#pragma once

#include <cstdint>

#include "core/model/element_file.hpp"

namespace qusi::cases {

struct HexLatticeSpec {
  int rows = 1;
  int cols = 1;
  double side_m = 1000.0;
  double centre_lon_deg = 0.0;
  double centre_lat_deg = 0.0;
  double radius_m = geom::kEarthRadius_m;
  /// Largest vertex displacement as a fraction of s, in [0, 0.2).
  double perturbation = 0.0;
  std::uint64_t seed = 1;
  model::Material material;
};

/// Element file records for the lattice, ordered row by row. Throws InputError for a bad spec.
model::ElementFile hex_lattice(const HexLatticeSpec& spec);

}  // namespace qusi::cases
