// Mesh-spec files (docs/meshgen.md): what `qusi mesh` builds. A spec names a domain (a lon/lat
// polygon with islands, or the water of a lon/lat box from GSHHG coastlines), the projection of
// the planar work, the target element spacing with refinement features, the randomisation, the
// clean-up thresholds, the coastal boundary options and the material written to the element
// file. Reading validates everything and throws qusi::InputError naming the file, line, table,
// key and the allowed values.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/model/element.hpp"
#include "core/model/element_file.hpp"
#include "meshgen/projection.hpp"

namespace qusi::meshgen {

using model::LonLatDeg;

enum class DomainKind { polygon, gshhg };

/// Where the target spacing is finer: near a point, a polyline or inside/near a polygon.
struct Refinement {
  enum class Kind { point, line, polygon };
  Kind kind = Kind::point;
  std::vector<LonLatDeg> where;  ///< polygon: closed ring, closing vertex not repeated
  double spacing_m = 0.0;        ///< spacing on the feature
  double growth = 0.2;           ///< spacing increase per metre of distance from the feature
  int line = 0;
};

/// Group numbers of boundary sides (docs/meshgen.md "Labels").
inline constexpr int kBoxSouth = 1, kBoxEast = 2, kBoxNorth = 3, kBoxWest = 4;
/// GSHHG shorelines: group = kShorelineGroupBase + GSHHS polygon id.
inline constexpr int kShorelineGroupBase = 100;

struct MeshSpec {
  std::string source;  ///< file name for messages

  DomainKind domain = DomainKind::polygon;
  // polygon domain: ring 0 is the outer boundary, the others are islands; closing vertex removed
  std::vector<std::vector<LonLatDeg>> rings;
  // gshhg domain
  double lon_min_deg = 0.0, lon_max_deg = 0.0, lat_min_deg = 0.0, lat_max_deg = 0.0;
  char resolution = 'l';  ///< c, l, i, h, f
  double min_island_area_km2 = 0.0;
  std::string gshhg_dir = "/usr/share/gmt-gshhg";

  ProjectionKind projection = ProjectionKind::laea;
  bool has_centre = false;
  LonLatDeg centre;  ///< projection centre; default: centre of the domain's bounding box

  double spacing_m = 10e3;  ///< far-field spacing between neighbouring element centres
  std::vector<Refinement> refine;

  double perturbation = 0.2;  ///< random generator displacement / local spacing, [0, 0.35]
  std::uint64_t seed = 1;
  int smoothing_iterations = 40;
  double min_area_fraction = 0.3;   ///< merge elements smaller than this x local hexagon area
  double max_aspect_ratio = 4.0;    ///< merge elements whose diameter / width exceeds this
  double simplify_fraction = 0.05;  ///< coastline simplification tolerance / local spacing
  int ice_group = 0;

  bool bonded = true;                 ///< coast elements may bond to the ice (Sect. 2.6)
  std::vector<int> open_groups;       ///< boundary sides without coast elements (open water)
  std::vector<int> free_slip_groups;  ///< coast groups whose elements take no bonds
  double coast_depth_factor = 1.0;    ///< coast element depth / local spacing

  model::Material material;
  double radius_m = geom::kEarthRadius_m;

  /// [quality]: no ice element may set a time step below this fraction of the limit of regular
  /// hexagons at its spacing (meshgen/timestep.hpp); the clean-up works to it and `qusi mesh`
  /// refuses a mesh that misses it. 0.4: a random Voronoi mesh's interior cells reach 0.42 at
  /// their 1 % point (Bering at perturbation 0.2, before any clean-up), so the clean-up only has
  /// to touch the clipped and the unlucky cells; 0.4 of the 2 km hexagons' 0.89 s is 0.36 s.
  double min_dt_ratio = 0.4;
};

MeshSpec parse_mesh_spec(std::string_view text, std::string_view source_name);
MeshSpec read_mesh_spec(const std::filesystem::path& path);

}  // namespace qusi::meshgen
