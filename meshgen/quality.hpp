// The quality report of a generated mesh (issue: element count, area and aspect-ratio
// distributions, smallest angle, coverage error, overlaps, bonds found), as numbers and as JSON,
// and the plot data that scripts/plot_mesh.py turns into a PNG.
#pragma once

#include <filesystem>
#include <string>

#include "meshgen/mesh.hpp"

namespace qusi::meshgen {

struct Distribution {
  double min = 0, p05 = 0, median = 0, p95 = 0, max = 0, mean = 0;
};

struct QualityReport {
  int ice = 0, coast = 0;
  Distribution ice_area_km2, ice_aspect, ice_vertices;
  double smallest_angle_deg = 0.0;        ///< smallest interior angle of any ice element (plane)
  double smallest_coast_angle_deg = 0.0;  ///< of any coast element
  double region_area_m2 = 0.0;            ///< the simplified ice region (plane)
  double ice_area_m2 = 0.0;               ///< sum of the ice elements' plane areas
  double coverage_error = 0.0;            ///< |ice - region| / region
  double sphere_ice_area_m2 = 0.0;        ///< sum of the elements' gnomonic areas on the sphere
  int overlaps = 0;                       ///< element pairs whose interiors overlap (plane)
  double max_overlap_fraction = 0.0;      ///< largest overlap / smaller element area
  int shared_sides = 0;  ///< sides shared vertex for vertex by two bondable elements
  int bonds = 0;         ///< found by model::detect_bonds on the sphere
  int bond_violations = 0;
  int ice_coast_bonds = 0;
  double max_bond_mismatch_m = 0.0;

  /// Coast elements' mean depth over the local spacing (meshgen/coast.hpp), and how many are
  /// shallower than kMinCoastDepthFraction.
  Distribution coast_depth;
  int shallow_coast = 0;
  int shallow_land_limited = 0;   ///< of those, reaching ice beyond the land (CoastElement)
  int shallow_shape_limited = 0;  ///< of those, meeting walls from other sides of the land
  int landfast = 0;               ///< ice pieces the clean-up made immovable coast
  double landfast_area_m2 = 0.0;
  double dropped_open_area_m2 = 0.0;  ///< pieces on open sides left out (open water)

  /// The time step (meshgen/timestep.hpp), from model::World on the sphere exactly as `qusi run`
  /// computes its limit: 1/ω_max over every bond and contact.
  double dt_limit_s = 0.0;
  /// Per ice element: the smallest, over the contacts it is the finer ice element of, of the
  /// contact's 1/ω over the regular-hexagon limit at its spacing.
  Distribution dt_ratio;
  int worst_dt_element = -1;  ///< index in the element file of the smallest ratio
  LonLatDeg worst_dt_at;      ///< its first vertex
  double worst_dt_spacing_m = 0.0;
  double limit_element_dt_s =
      0.0;  ///< hexagon_dt_s at the spacing of the element setting dt_limit_s
};

/// The coast depth `qusi mesh` aims for everywhere the land is wide enough: half the local
/// spacing (the text: "comparable or larger than that of the local interior elements").
inline constexpr double kMinCoastDepthFraction = 0.5;

QualityReport assess(const MeshResult& mesh, double radius_m);

/// mesh-report.json: the report, the spec's name, the statistics of every stage.
std::string report_json(const MeshResult& mesh, const QualityReport& q, const std::string& spec);

/// mesh-plot.json: plane polygons (km) of every element with kind and group, and the projected
/// input domain rings, for scripts/plot_mesh.py.
std::string plot_json(const MeshResult& mesh);

/// scripts/plot_mesh.py in the source tree this library was built from.
std::string plot_script_path();

}  // namespace qusi::meshgen
