// The element generator (Sect. 5, Fig. 5a-e): spec -> domain in lon/lat -> projection ->
// planar region (simplified to the local spacing) -> elements (meshgen/tessellate.hpp) ->
// coastal boundary elements (meshgen/coast.hpp) -> inverse projection of every vertex, once ->
// element file (docs/element-format.md).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/model/element_file.hpp"
#include "meshgen/coast.hpp"
#include "meshgen/estimate.hpp"
#include "meshgen/projection.hpp"
#include "meshgen/region.hpp"
#include "meshgen/spec.hpp"
#include "meshgen/tessellate.hpp"

namespace qusi::meshgen {

/// Islands (rings of land inside the water, clockwise in the plane): those below the spec's
/// min_island_area_km2 are left out before any element is made; the others are kept as coast.
struct IslandStats {
  int kept = 0;
  double smallest_kept_area_m2 = 0.0;  ///< 0 when none is kept
  double smallest_spacing_m = 0.0;     ///< the finest island refinement term (0: none needed)
  int dropped = 0;                     ///< below the threshold
  double dropped_area_m2 = 0.0;
  int lost = 0;  ///< kept islands the tessellation still covered with ice (a bug: must be 0)
};

struct LandfastStats {
  int polygons = 0;
  double removed_area_m2 = 0.0;  ///< water taken by the landfast ice
  int sides = 0;                 ///< outline sides along landfast edges
};

/// A self-crossing of a GSHHG shoreline cut out before meshing (docs/meshgen.md "Repaired
/// shorelines"): the loop between the two crossing sides that does not run the shoreline's way.
struct ShorelineRepair {
  model::LonLatDeg at;            ///< where the two sides cross
  int group = 0;                  ///< the shoreline's group, 100 + GSHHS polygon id
  double removed_area_km2 = 0.0;  ///< area of the loop removed (plane, equal-area by default)
  int removed_points = 0;         ///< shoreline points in it
  bool twisted = false;    ///< the loop wound the other way (its inside neither water nor land)
  bool now_water = false;  ///< its area is water in the mesh (else land)
};

struct MeshResult {
  model::ElementFile file;  ///< ice elements first, then coast elements
  PlanarMesh planar;        ///< planar vertices (including landward coast vertices) and ice
  std::vector<CoastElement> coast;
  PlanarRegion input_region;  ///< the projected domain before simplification
  std::string projection;     ///< PROJ definition
  TessellationStats tess;
  CoastStats coast_stats;
  IslandStats islands;
  LandfastStats landfast;
  int coast_refinement_sides = 0;  ///< outline sides in the [size.coast] term (0: no term)
  double min_spacing_m = 0.0, max_spacing_m = 0.0;
  /// Target spacing h at each element's plane centroid, in element-file order (m).
  std::vector<double> spacing_m;
  std::string domain_note;               ///< e.g. the GSHHG file used
  std::vector<ShorelineRepair> repairs;  ///< GSHHG self-crossings cut out
  MeshEstimate estimate;                 ///< made before the elements (meshgen/estimate.hpp)
};

/// What generate_mesh may spend, and whom it tells how far it got.
struct GenerateOptions {
  /// Refuse (InputError) when the estimated ice element count exceeds this.
  double max_elements = kDefaultMaxElements;
  /// Refuse when the estimated memory exceeds this many bytes (0: no memory limit).
  double max_memory_bytes = 0.0;
  /// Called at the start of each stage with a line such as "tessellating about 12000
  /// elements" (empty: silent). The library never prints; qusi mesh prints these on stderr.
  std::function<void(const std::string&)> progress;
};

/// Build the elements of a spec. Throws InputError for a bad domain or spec (naming the spec
/// file and the problem) and std::runtime_error for an internal failure.
MeshResult generate_mesh(const MeshSpec& spec, const GenerateOptions& options);
/// The same with the default options (element limit, no memory limit, silent).
MeshResult generate_mesh(const MeshSpec& spec);

/// Plane polygon of element `index` of a result (ice or coast), counter-clockwise.
std::vector<Vec2> element_polygon(const MeshResult& m, std::size_t index);

}  // namespace qusi::meshgen
