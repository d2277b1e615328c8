// What a mesh will cost before it is made (docs/meshgen.md "Size limits"): the number of ice
// elements, N = integral over the region of 1 / hexagon_area(h(x)) dA (the target element area
// is that of a regular hexagon of the local spacing, meshgen/size_function.hpp), the points of
// the augmented band outside the outline (Fig. 5b: within 3 spacings of it), and the peak memory
// of `qusi mesh` they imply. qusi mesh refuses requests above its limits with this estimate
// before it allocates anything for the elements.
#pragma once

#include <cstdint>
#include <string>

#include "meshgen/region.hpp"
#include "meshgen/size_function.hpp"

namespace qusi::meshgen {

/// Peak resident memory of `qusi mesh` per generator point (bytes): measured on polygon
/// domains of 11,000 and 45,000 elements (41 MB and 101 MB peak, 1.8-2.2 kB per element for
/// the Delaunay triangulation, Voronoi cells, clipping, the element file and the bond check),
/// rounded up.
inline constexpr double kMeshBytesPerPoint = 2500.0;

/// Default largest estimated element count `qusi mesh` accepts (--max-elements overrides it):
/// 2 million elements, about 5 GB of memory by kMeshBytesPerPoint and of order 15 minutes.
inline constexpr double kDefaultMaxElements = 2e6;

struct MeshEstimate {
  double ice_elements = 0.0;  ///< integral of 1 / hexagon_area(h) over the region
  double band_points = 0.0;   ///< generators within 3 spacings outside the outline
  double memory_bytes = 0.0;  ///< (ice_elements + band_points) x kMeshBytesPerPoint
};

/// The estimate for a planar region (rings with the ice on their left) and a size function.
/// Adaptive midpoint quadrature: a 64 x 64 grid over the region's bounding box, the inside
/// fraction of each cell from 8 scanlines per row (even-odd rule), and each cell split into
/// quarters while h varies by more than 30 % over its corners and centre (at most 24 levels and
/// 400,000 evaluations of h in all). Within 15 % of the generated count for domains many
/// spacings across, a factor of about 2 for steep grading or domains a few spacings across
/// (clipped cells at the outline); never allocates in proportion to the count.
MeshEstimate estimate_mesh(const PlanarRegion& region, const SizeFunction& h);

/// MemAvailable of /proc/meminfo in bytes, or 0 when it cannot be read (no limit then).
double available_memory_bytes();

}  // namespace qusi::meshgen
