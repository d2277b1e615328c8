// Run output in HDF5 (DESIGN.md "Output"; the layout is documented in docs/output-format.md).
//
//   /               attributes: format, format_version, code_version, compiler, build_flags,
//                   case, integrator, equations, radius_m
//   /params         one string attribute per effective parameter ("section.key")
//   /elements       static: vertex offsets, local vertices, kind, group, motion, material, mass
//   /frames         one row per saved frame: t_s, step, q, omega, lonlat_deg, velocity_en_m_s,
//                   and the full ODE state y (for restart)
//   /contacts       one row per contact per frame, frame_start[f] the first row of frame f
//   /restart        per frame: bonds, collision memory, stepper state, damage loss
//   /energy         the energy budget series (kinetic, bond, collision, channels, residual) at
//                   the stepper's synchronised state, and the total of the raw state
//   /events         bond failures
//
// Crash consistency: the file is written in HDF5's SWMR mode, whose ordered metadata flushes keep
// the bytes on disk a consistent file at every instant, and each frame ends with a commit record
// (frames/complete) appended after the rest of the frame is on disk. A run killed at any moment,
// SIGKILL included, or stopped by a full disk leaves a file that opens (as a SWMR reader while
// its "open for write" flags are set) and whose complete frames restart bit for bit. A restart
// cuts every series back to the chosen frame in a copy and renames the copy over the file, so a
// crash during the restart leaves one of the two consistent files. docs/output-format.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/model/world.hpp"
#include "core/model/world_dynamics.hpp"

namespace qusi::model {

/// Why a frame was written: on the output schedule (every interval_s, the first and the last
/// step), or to save the state where a run stopped early (interrupted, or a fault). A restart
/// from a stop frame replaces it; one from a scheduled frame continues after it.
enum class FrameKind : std::uint8_t { scheduled = 0, stop = 1 };

struct RunMetadata {
  std::string case_name;
  std::string integrator;
  std::vector<std::pair<std::string, std::string>> parameters;  ///< effective, "section.key"
  /// Threads of the run that created the file (provenance only: results do not depend on it).
  int threads = 1;
  /// The date and time (UTC) of t = 0, "YYYY-MM-DD HH:MM:SS", or empty for none: the time
  /// coordinates' units are then "seconds since" it (CF), and plain "s" otherwise.
  std::string reference_date;
};

/// Everything needed to continue a run bit for bit from a saved frame.
struct RestartPoint {
  std::int64_t frame = 0;
  std::int64_t step = 0;
  double t_s = 0.0;
  Vector y;
  std::vector<BondContact> bonds;        ///< geometry and spec rebuilt by the caller
  std::vector<CollisionContact> memory;  ///< pairs with memory (i, j, state, from_bond)
  std::vector<double> stepper_state;
  double damage_loss_J = 0.0;
  std::size_t events = 0;  ///< failure events logged up to this frame
  FrameKind kind = FrameKind::scheduled;
};

class RunWriter {
 public:
  /// A new output file (refused if it exists, unless overwrite) with metadata and elements. A
  /// failure while it is being set up removes it again.
  RunWriter(const std::filesystem::path& file, bool overwrite, const RunMetadata& meta,
            const World& world, int deflate_level);
  /// Reopen an existing output to continue from `restart` (written by this layout): every
  /// series is cut back to that frame (in a copy renamed over the file), then appended to.
  RunWriter(const std::filesystem::path& file, const RestartPoint& restart);
  ~RunWriter();
  RunWriter(const RunWriter&) = delete;
  RunWriter& operator=(const RunWriter&) = delete;

  void write_frame(std::int64_t step, double t, const Vector& y, WorldDynamics& dynamics,
                   std::span<const double> stepper_state, FrameKind kind = FrameKind::scheduled);
  /// Energy-budget row: e at the synchronised state (Stepper::synchronise), residual = (E − E0)
  /// − inputs + losses of it, and total_raw_J the total of the state as stepped.
  void write_energy(std::int64_t step, double t, const EnergySnapshot& e, double residual_J,
                    double total_raw_J);
  /// Append failure events logged since the last call.
  void write_events(const World& world);
  void flush();
  std::int64_t frames() const noexcept { return frames_; }
  /// A write failed (disk full, I/O error): the writer writes nothing more.
  bool broken() const noexcept;

 private:
  void create_layout(const RunMetadata& meta, const World& world, int deflate_level);
  void write_frame_data(std::int64_t step, double t, const Vector& y, WorldDynamics& dynamics,
                        std::span<const double> stepper_state, FrameKind kind);
  void write_energy_data(std::int64_t step, double t, const EnergySnapshot& e, double residual_J,
                         double total_raw_J);
  void write_events_data(const World& world);

  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::int64_t frames_ = 0;
  std::size_t events_base_ = 0;     ///< events in the file before this writer's world began
  std::size_t events_written_ = 0;  ///< of the world's events, those written
};

/// Read the restart point of frame `frame` (−1: the last complete frame) of an output file.
/// Everything is checked before it is used: shapes, row starts, element and side indices,
/// durabilities; a file that fails a check is an InputError naming the dataset.
RestartPoint read_restart(const std::filesystem::path& file, std::int64_t frame = -1);

/// The energy series of an output file as written: column names and rows. The columns are
/// t_s, kinetic_J, bond_J, collision_J, total_J, inputs_J, losses_J, damage_loss_J, residual_J,
/// total_raw_J and the channels, whatever the file's format (older formats: total_raw_J is
/// their total_J, the only total they hold).
struct EnergySeries {
  std::int64_t format_version = 0;  ///< of the file read
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
};
EnergySeries read_energy(const std::filesystem::path& file);

}  // namespace qusi::model
