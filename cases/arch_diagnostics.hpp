// Ice-arch diagnostics of a strait (Part II's Bering Strait case; docs/arch-diagnostics.md): the
// ice area flux through a cross-strait section, whether and when an arch forms, the position and
// shape of the arch (the downstream edge of the stationary pack along the strait axis), damage
// maps (failed bonds, bond durability D_b) and the pack's contact stresses.
//
// They are computed after a run from its HDF5 frames (analyse_arch_run) and written back into
// the same file as the group /diagnostics/arch, so that they can be recomputed with other
// settings and never touch the run's restart state. The geometry and the tests on a time series
// are pure functions below; the file-level function only reads, calls them and writes.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/geom/types.hpp"

namespace qusi::cases {

using geom::Vec2;
using geom::Vec3;

/// The [diagnostics.arch] table of a case file (docs/case-format.md). Lengths in m, speeds in
/// m/s, times in s, fluxes in m² s⁻¹ (km² per day = m² s⁻¹ · 0.0864).
struct ArchDiagnosticsConfig {
  bool enabled = false;  ///< the case has a [diagnostics.arch] table
  /// The section: a great-circle arc between two points (lon, lat in degrees), e.g. cape to cape.
  std::array<std::array<double, 2>, 2> section_lonlat_deg{};
  /// A point on the downstream side (lon, lat in degrees): flux from the other side towards it
  /// is positive, and the strait axis runs from the section's midpoint towards it.
  std::array<double, 2> downstream_lonlat_deg{};
  /// The origin of the strait axis, s = w = 0 (lon, lat in degrees): where the arch position is
  /// measured from (e.g. the narrows when the section is upstream of them). Not given: the
  /// section's midpoint.
  bool axis_origin_given = false;
  std::array<double, 2> axis_origin_lonlat_deg{};
  /// An arch has formed when the flux averaged over window_s falls below this and stays below
  /// it to the end. 1 km² per day: a 4 km element's area crosses in two weeks, while the free
  /// drift of a pack across an 85 km strait at 0.3 m/s moves 2,200 km² per day.
  double flux_threshold_m2_s = 1.0e6 / 86400.0;
  double window_s = 21600.0;  ///< averaging window of the formation test (6 h)
  /// The low flux must last at least this long before the run ends to count as an arch (12 h:
  /// longer than the two inertial periods, 2 × 13 h at 66 N, would be safer but the quick runs
  /// are hours long; the case states its own).
  double min_duration_s = 43200.0;
  /// An ice element slower than this is stationary (1 cm/s is 0.86 km per day, 3 % of the
  /// free drift of a 20 m/s wind).
  double stationary_speed_m_s = 0.01;
  /// Half-width of the corridor about the axis in which the arch edge is sought (0: half the
  /// section's length).
  double corridor_half_width_m = 0.0;
  /// How far upstream of the section the stationary pack is sought from.
  double upstream_extent_m = 200000.0;
  int bins = 9;  ///< bins across the corridor for the edge profile (the arch's shape)
};

/// The section and the strait frame: gnomonic coordinates about the axis origin O (the
/// section's midpoint unless the case gives another), s
/// along the axis (positive downstream) and w across it (positive to the left of the axis seen
/// from above), in metres on the tangent plane at O (at 100 km from O the gnomonic stretch
/// tan θ / θ − 1 is 8e-5, so these are great-circle distances to that accuracy).
struct StraitFrame {
  Vec3 a, b;            ///< section ends, unit vectors
  Vec3 normal;          ///< unit normal of the section's great-circle plane, a × b normalised
  double upstream = 1;  ///< sign of normal · p on the upstream side
  Vec3 origin;          ///< axis origin O, unit
  Vec3 along;           ///< unit tangent at O towards the downstream point
  Vec3 across;          ///< unit tangent at O, origin × along (left of the axis)
  double radius_m = 0;
  double section_length_m = 0;  ///< great-circle length of the section
};

/// Build the frame; throws qusi::InputError (naming the keys) when the section has no length,
/// or the downstream point lies on the section's great circle.
StraitFrame make_strait_frame(const ArchDiagnosticsConfig& config, double radius_m,
                              const std::string& where);

/// (s, w) of a unit vector in the strait frame, metres. A point 90° or more from O has no
/// gnomonic image: s = w = NaN.
Vec2 strait_coordinates(const StraitFrame& f, const Vec3& p) noexcept;

/// +1 when the short arc p0 → p1 crosses the section from the upstream to the downstream side
/// within the section (between its ends), −1 for the reverse crossing, 0 otherwise. A point on
/// the section's plane counts as downstream, so a crossing is counted once.
int section_crossing(const StraitFrame& f, const Vec3& p0, const Vec3& p1) noexcept;

/// The formation test on a cumulative crossed area C(t_k) (m², at strictly increasing t_k):
/// the window-averaged flux F(t_k) = (C(t_k) − C(t_k − W)) / W, C linear between samples and
/// F defined from t_0 + W on. The arch forms at t_a, the end of the last window whose flux is
/// at or above the threshold, if (1) some window reached the threshold (flow happened), (2)
/// t_end − t_a ≥ min_duration, and (3) pack_at_end (a stationary pack still holds upstream:
/// zero flux because all the ice has gone is not an arch).
struct ArchFormation {
  bool formed = false;
  double time_s = std::numeric_limits<double>::quiet_NaN();
  /// F(t_k), NaN before t_0 + W.
  std::vector<double> window_flux_m2_s;
};
ArchFormation detect_arch(std::span<const double> t_s, std::span<const double> cumulative_m2,
                          double threshold_m2_s, double window_s, double min_duration_s,
                          bool pack_at_end);

/// One element of a frame as the edge search sees it.
struct EdgeSample {
  Vec2 sw_m;             ///< strait coordinates (s, w)
  double speed_m_s = 0;  ///< centroid speed
};

/// The arch's shape: in each of `bins` equal bins of w across [−half_width, half_width], walk
/// the ice elements from upstream (s ≥ −upstream_extent) downstream in order of s; the edge is
/// the s of the last stationary element before the first moving one (NaN when the first is
/// moving or the bin is empty). Ice that is stationary downstream of moving ice (stuck in a
/// bay beyond the arch) is not part of the pack.
std::vector<double> arch_edge_profile(std::span<const EdgeSample> ice, double half_width_m,
                                      double upstream_extent_m, double stationary_speed_m_s,
                                      int bins);

/// The arch's position: the median of the profile's finite bins (NaN if none). The median
/// rather than the mean so that one bin where the walk met a stuck floe does not move it.
double arch_position(std::span<const double> edge_m);

/// What analyse_arch_run found; scalars() is the run summary's `diagnostics`.
struct ArchSummary {
  bool formed = false;
  double formation_time_s = std::numeric_limits<double>::quiet_NaN();
  double position_m = std::numeric_limits<double>::quiet_NaN();  ///< at the last frame
  double total_area_m2 = 0;         ///< net area crossed downstream over the run
  double mean_flux_m2_s = 0;        ///< total_area / (t_end − t_0)
  double max_stress_Pa = 0;         ///< largest contact normal stress over the frames
  double failed_bond_fraction = 0;  ///< of the initial bonds, failed by the last frame
  std::int64_t frames = 0;
  std::vector<std::pair<std::string, double>> scalars() const;
};

/// Read the run file's frames, compute every diagnostic, write /diagnostics/arch (replacing an
/// earlier one) and return the summary. The flux counts crossings between consecutive frames,
/// so the frame interval must be short enough that no element moves a large fraction of its
/// size between frames (docs/arch-diagnostics.md); `where` names the case in errors.
ArchSummary analyse_arch_run(const std::filesystem::path& run_file,
                             const ArchDiagnosticsConfig& config, double radius_m,
                             const std::string& where);

}  // namespace qusi::cases
