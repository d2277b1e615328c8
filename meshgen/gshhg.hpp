// GSHHG coastlines (Wessel and Smith; Debian gmt-gshhg-*) in GMT's binned netCDF-4 layout, read
// through the project's HDF5 adapter (shared/PACKAGES.md describes the layout).
//
// Bins are numbered row by row from the north pole with longitudes 0-360 E; a segment is a piece
// of one GSHHS polygon inside one bin, cut where the polygon crosses a bin edge, with its points
// stored as unsigned 16-bit offsets from the bin's south-west corner. Level-1 polygons (land
// against the ocean) are stored counter-clockwise: land on the left. Pieces are joined into whole
// shorelines on exact integer coordinates (a point on a bin edge has the same global integer
// position in both bins), then clipped to the requested box, and the box is cut along them into
// its water polygons (meshgen/cut.hpp). Lakes (levels 2-4) lie inside land and are not needed.
#pragma once

#include <string>
#include <vector>

#include "core/model/element_file.hpp"

namespace qusi::meshgen {

struct GshhgBox {
  double lon_min_deg = 0.0;  ///< west edge; lon_max_deg > lon_min_deg (may exceed 180 or 360)
  double lon_max_deg = 0.0;
  double lat_min_deg = 0.0;
  double lat_max_deg = 0.0;
};

/// A closed ring in degrees, water on its left, with the group of each side (side k runs from
/// point k to k+1): 1 south, 2 east, 3 north, 4 west box edges, 100 + GSHHS id for shorelines.
struct LonLatRing {
  std::vector<model::LonLatDeg> points;
  std::vector<int> group;
};

struct GshhgWater {
  std::string file;
  std::vector<LonLatRing> rings;  ///< longitudes continuous within the box's range
  int shoreline_points = 0;       ///< GSHHG points inside the box
  int skipped_islands = 0;        ///< islands below the area limit
};

/// File name of resolution res (c, l, i, h, f) in dir.
std::string gshhg_file(const std::string& dir, char res);

/// The water of the box (ocean side of level-1 shorelines), minus islands whose GSHHS area is
/// below min_island_area_km2. Box edges are moved inwards by 1e-7 deg (1 cm) so that no GSHHG
/// point, quantised to bin/65535, lies on them. Throws InputError naming the file and the box
/// for a missing or unreadable file or a box without water.
GshhgWater read_gshhg_water(const std::string& file, const GshhgBox& box,
                            double min_island_area_km2, double densify_deg = 0.02);

/// Level-1 shoreline pieces of one GSHHS polygon (id) inside the box, as polylines in degrees.
std::vector<std::vector<model::LonLatDeg>> read_gshhg_shoreline(const std::string& file,
                                                                const GshhgBox& box, int gshhs_id);

}  // namespace qusi::meshgen
