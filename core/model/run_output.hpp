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
//   /energy         the energy budget series (kinetic, bond, collision, channels, residual)
//   /events         bond failures
//
// Every frame is flushed, so a run that is killed leaves a file that opens with every frame
// written before. A restart truncates all series to the chosen frame and continues appending.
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

struct RunMetadata {
  std::string case_name;
  std::string integrator;
  std::vector<std::pair<std::string, std::string>> parameters;  ///< effective, "section.key"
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
};

class RunWriter {
 public:
  /// A new output file (refused if it exists, unless overwrite) with metadata and elements.
  RunWriter(const std::filesystem::path& file, bool overwrite, const RunMetadata& meta,
            const World& world, int deflate_level);
  /// Reopen an existing output to continue from `restart` (written by this layout): every
  /// series is cut back to that frame.
  RunWriter(const std::filesystem::path& file, const RestartPoint& restart);
  ~RunWriter();
  RunWriter(const RunWriter&) = delete;
  RunWriter& operator=(const RunWriter&) = delete;

  void write_frame(std::int64_t step, double t, const Vector& y, WorldDynamics& dynamics,
                   std::span<const double> stepper_state);
  /// Energy-budget row: residual = (E − E0) − inputs + losses.
  void write_energy(std::int64_t step, double t, const EnergySnapshot& e, double residual_J);
  /// Append failure events logged since the last call.
  void write_events(const World& world);
  void flush();
  std::int64_t frames() const noexcept { return frames_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::int64_t frames_ = 0;
  std::size_t events_written_ = 0;
};

/// Read the restart point of frame `frame` (−1: the last frame) of an output file.
RestartPoint read_restart(const std::filesystem::path& file, std::int64_t frame = -1);

/// The energy series of an output file as written: column names and rows.
struct EnergySeries {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
};
EnergySeries read_energy(const std::filesystem::path& file);

}  // namespace qusi::model
