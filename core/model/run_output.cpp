#include "core/model/run_output.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <map>
#include <stdexcept>

#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/errors.hpp"
#include "core/model/h5.hpp"
#include "core/model/version.hpp"

namespace qusi::model {

namespace {

constexpr const char* kFormat = "qusi-run";
// 1: the first layout. 2: SWMR-written (HDF5 1.10 format) with frames/complete, the commit
// record of each frame, and fixed-length string attributes.
// 3: a ninth energy channel, control_damping_loss, and control_work renamed
// control_traction_work (it now holds the traction's work; before, the damping's).
// 4: the energy rows are evaluated at the stepper's synchronised state (Ω at the time of q;
// Stepper::synchronise), and energy/total_raw_J keeps the total of the state as stepped, which
// is what total_J held before for every stepper.
// 5: a netCDF-4 file (DESIGN.md "Output"): every dataset has dimension scales, units and a
// long_name; time coordinates frames/time, contacts/time and energy/time; the CF ragged-array
// counts contacts/contact_count and elements/vertex_count; Conventions = "CF-1.8".
constexpr std::int64_t kFormatVersion = 5;
// Energy channels of formats 1 and 2.
constexpr int kChannelCountV2 = 8;

const char* equations_name(Equations e) {
  return e == Equations::paper ? "paper" : "rigid";
}

// Every per-frame series (one row per frame), and the ragged per-frame blocks: a start array
// (row of the first entry of each frame) and the datasets it indexes.
constexpr const char* kFrameSeries[] = {"frames/t_s",
                                        "frames/step",
                                        "frames/q_xyzw",
                                        "frames/omega_rad_s",
                                        "frames/lonlat_deg",
                                        "frames/velocity_en_m_s",
                                        "frames/y",
                                        "frames/damage_loss_J",
                                        "restart/events",
                                        "contacts/frame_start",
                                        "restart/bond_start",
                                        "restart/memory_start",
                                        "restart/stepper_start",
                                        "frames/kind",
                                        "frames/time",
                                        "contacts/time",
                                        "contacts/contact_count",
                                        "restart/bond_count",
                                        "restart/memory_count",
                                        "restart/stepper_count"};
// Per-frame series that format 5 added (the netCDF time coordinates and the row counts).
bool new_in_format5(std::string_view d) {
  return d == "frames/time" || d == "contacts/time" || d == "contacts/contact_count" ||
         d == "restart/bond_count" || d == "restart/memory_count" || d == "restart/stepper_count";
}
// A block's rows of frame k are count[k] rows from start[k] (format 5). The count is appended
// with the frame's data, before the flush that precedes the commit record, so a complete frame's
// count is on disk whatever a writer killed during the next frame left: rows after the block,
// or the next frame's start, may already be visible then (HDF5 orders the flushes of one
// dataset's metadata, not those of different datasets). Files of format 4 and older have no
// counts: a block ends at the next frame's start, or at the end of the data.
struct Block {
  const char* start;
  const char* count;
  std::vector<const char*> data;
};
const std::vector<Block>& blocks() {
  static const std::vector<Block> b = {
      {"contacts/frame_start",
       "contacts/contact_count",
       {"contacts/pair", "contacts/bond", "contacts/durability", "contacts/overlap_offset_m2",
        "contacts/overlap_area_m2", "contacts/sigma_n_Pa", "contacts/sigma_s_Pa",
        "contacts/normal_force_N", "contacts/energy_J"}},
      {"restart/bond_start", "restart/bond_count", {"restart/bonds", "restart/bond_durability"}},
      {"restart/memory_start",
       "restart/memory_count",
       {"restart/memory_pair", "restart/memory_state", "restart/memory_from_bond"}},
      {"restart/stepper_start", "restart/stepper_count", {"restart/stepper"}},
  };
  return b;
}
constexpr const char* kEnergySeries[] = {
    "energy/step",          "energy/t_s",        "energy/kinetic_J",   "energy/bond_J",
    "energy/collision_J",   "energy/total_J",    "energy/inputs_J",    "energy/losses_J",
    "energy/damage_loss_J", "energy/residual_J", "energy/total_raw_J", "energy/channels_J",
    "energy/time"};
constexpr const char* kEventSeries[] = {"events/t_s", "events/pair", "events/mode",
                                        "events/became_collision"};

// ---- netCDF-4 and CF (docs/output-format.md "netCDF-4 and CF") ---------------------------------
//
// Every dataset is a netCDF variable: its axes are attached to dimension scales of its own group
// (netCDF-C resolves a variable's dimensions in its group and the group's ancestors only, and
// xarray opens one group at a time, so each group is self-contained), and it has `units` (UDUNITS
// spellings; none for counts, indices and flags) and a `long_name`. The tables below are the one
// place that says which dimensions each dataset has.

// A dimension of a group: `coordinate` names the group's dataset that is its coordinate variable
// (a dimension scale holding the values), or is null for a dimension without one.
struct DimensionSpec {
  const char* group;
  const char* name;
  bool unlimited;
  const char* coordinate;
};
struct VariableSpec {
  const char* path;
  std::vector<const char*> dims;
  const char* units;  // null: none (counts, indices, flags, the mixed ODE state)
  const char* long_name;
  const char* standard_name = nullptr;  // CF standard name, where one means exactly this
};

const std::vector<DimensionSpec>& dimension_specs() {
  static const std::vector<DimensionSpec> d = {
      {"elements", "element", false, nullptr},      {"elements", "element_offset", false, nullptr},
      {"elements", "vertex", false, nullptr},       {"elements", "xy", false, nullptr},
      {"elements", "xyzw", false, nullptr},         {"frames", "time", true, "frames/time"},
      {"frames", "element", false, nullptr},        {"frames", "xyzw", false, nullptr},
      {"frames", "body_axis", false, nullptr},      {"frames", "lonlat", false, nullptr},
      {"frames", "east_north", false, nullptr},     {"frames", "state", false, nullptr},
      {"contacts", "time", true, "contacts/time"},  {"contacts", "contact", true, nullptr},
      {"contacts", "pair_member", false, nullptr},  {"restart", "frame", true, nullptr},
      {"restart", "bond", true, nullptr},           {"restart", "bond_column", false, nullptr},
      {"restart", "memory", true, nullptr},         {"restart", "pair_member", false, nullptr},
      {"restart", "memory_column", false, nullptr}, {"restart", "stepper_value", true, nullptr},
      {"energy", "time", true, "energy/time"},      {"energy", "channel", false, nullptr},
      {"events", "event", true, nullptr},           {"events", "pair_member", false, nullptr},
  };
  return d;
}

const std::vector<VariableSpec>& variable_specs() {
  static const std::vector<VariableSpec> v = {
      {"elements/vertex_offset",
       {"element_offset"},
       nullptr,
       "first row in vertices_local_m of each element, then the number of rows"},
      {"elements/vertex_count", {"element"}, nullptr, "number of vertices of each element"},
      {"elements/vertices_local_m",
       {"vertex", "xy"},
       "m",
       "vertex position in the element's own tangent plane (gnomonic, centroid at the origin)"},
      {"elements/kind", {"element"}, nullptr, "element kind"},
      {"elements/motion", {"element"}, nullptr, "element motion"},
      {"elements/group", {"element"}, nullptr, "group label of the element"},
      {"elements/free_index",
       {"element"},
       nullptr,
       "position of the element among the free elements of the ODE state, -1 if not free"},
      {"elements/thickness_m", {"element"}, "m", "ice thickness", "sea_ice_thickness"},
      {"elements/density_kg_m3", {"element"}, "kg m-3", "ice density"},
      {"elements/youngs_modulus_Pa", {"element"}, "Pa", "Young's modulus"},
      {"elements/shear_modulus_Pa", {"element"}, "Pa", "shear modulus"},
      {"elements/mass_kg", {"element"}, "kg", "element mass rho h A"},
      {"elements/spin_inertia_kg_m2",
       {"element"},
       "kg m2",
       "polar moment of inertia about the centroid and the radial axis, rho h (I_xx + I_yy)"},
      {"elements/area_m2", {"element"}, "m2", "element area"},
      {"elements/attitude0_xyzw",
       {"element", "xyzw"},
       "1",
       "initial attitude quaternion, local to global (x, y, z, w)"},
      {"frames/time", {"time"}, "s", "time", "time"},
      {"frames/t_s", {"time"}, "s", "model time of the frame"},
      {"frames/step", {"time"}, nullptr, "step number of the frame"},
      {"frames/q_xyzw",
       {"time", "element", "xyzw"},
       "1",
       "attitude quaternion, local to global (x, y, z, w)"},
      {"frames/omega_rad_s",
       {"time", "element", "body_axis"},
       "rad s-1",
       "body-frame angular velocity (centroid velocity R (omega_y, -omega_x), spin omega_z)"},
      {"frames/lonlat_deg",
       {"time", "element", "lonlat"},
       "degree",
       "centroid longitude (degrees east) and latitude (degrees north)"},
      {"frames/velocity_en_m_s",
       {"time", "element", "east_north"},
       "m s-1",
       "centroid velocity, east and north components"},
      {"frames/y",
       {"time", "state"},
       nullptr,
       "ODE state for restart (q, omega, energy channels: root attribute state_layout)"},
      {"frames/damage_loss_J", {"time"}, "J", "energy released by damage so far"},
      {"frames/complete",
       {"time"},
       nullptr,
       "commit record: step of each complete frame; readers use this many frames"},
      {"frames/kind", {"time"}, nullptr, "why the frame was written"},
      {"contacts/time", {"time"}, "s", "time", "time"},
      {"contacts/frame_start", {"time"}, nullptr, "first contact row of each frame"},
      {"contacts/contact_count", {"time"}, nullptr, "number of contact rows of each frame"},
      {"contacts/pair",
       {"contact", "pair_member"},
       nullptr,
       "element indices i < j of the contact (i's tangent plane is the contact plane)"},
      {"contacts/bond", {"contact"}, nullptr, "contact type"},
      {"contacts/durability", {"contact"}, "1", "durability D_b (bond) or D_c (collision)"},
      {"contacts/overlap_offset_m2", {"contact"}, "m2", "collision overlap offset A_o"},
      {"contacts/overlap_area_m2", {"contact"}, "m2", "collision overlap area A_i"},
      {"contacts/sigma_n_Pa", {"contact"}, "Pa", "normal stress, compressive positive"},
      {"contacts/sigma_s_Pa", {"contact"}, "Pa", "shear stress"},
      {"contacts/normal_force_N", {"contact"}, "N", "normal force"},
      {"contacts/energy_J", {"contact"}, "J", "stored elastic energy of the contact"},
      {"restart/bond_start", {"frame"}, nullptr, "first row of each frame's bonds"},
      {"restart/bond_count", {"frame"}, nullptr, "number of bond rows of each frame"},
      {"restart/bonds",
       {"bond", "bond_column"},
       nullptr,
       "bond: element i, element j, side of i, side of j"},
      {"restart/bond_durability", {"bond"}, "1", "bond durability D_b"},
      {"restart/memory_start", {"frame"}, nullptr, "first row of each frame's collision memory"},
      {"restart/memory_count", {"frame"}, nullptr, "number of collision memory rows of each frame"},
      {"restart/memory_pair",
       {"memory", "pair_member"},
       nullptr,
       "element indices of a collision contact with memory"},
      {"restart/memory_state",
       {"memory", "memory_column"},
       nullptr,
       "collision memory: durability D_c (1), overlap offset A_o (m2)"},
      {"restart/memory_from_bond",
       {"memory"},
       nullptr,
       "whether the collision contact replaced a failed bond"},
      {"restart/stepper_start", {"frame"}, nullptr, "first row of each frame's stepper state"},
      {"restart/stepper_count", {"frame"}, nullptr, "number of stepper values of each frame"},
      {"restart/stepper", {"stepper_value"}, nullptr, "stepper state (history, proposals)"},
      {"restart/events", {"frame"}, nullptr, "failure events logged up to each frame"},
      {"energy/time", {"time"}, "s", "time", "time"},
      {"energy/step", {"time"}, nullptr, "step number of the energy row"},
      {"energy/t_s", {"time"}, "s", "model time of the energy row"},
      {"energy/kinetic_J", {"time"}, "J", "kinetic energy"},
      {"energy/bond_J", {"time"}, "J", "bond elastic energy"},
      {"energy/collision_J", {"time"}, "J", "collision potential energy"},
      {"energy/total_J", {"time"}, "J", "kinetic + bond + collision energy"},
      {"energy/inputs_J", {"time"}, "J", "work put in by the input channels so far"},
      {"energy/losses_J", {"time"}, "J", "energy removed by the loss channels and damage so far"},
      {"energy/damage_loss_J", {"time"}, "J", "energy released by damage so far"},
      {"energy/residual_J", {"time"}, "J", "energy budget residual (E - E(0)) - inputs + losses"},
      {"energy/total_raw_J",
       {"time"},
       "J",
       "kinetic + bond + collision energy of the state as stepped (unsynchronised)"},
      {"energy/channels_J",
       {"time", "channel"},
       "J",
       "accumulated work per channel (attribute columns)"},
      {"events/t_s", {"event"}, "s", "time of the bond failure"},
      {"events/pair", {"event", "pair_member"}, nullptr, "element indices of the failed bond"},
      {"events/mode", {"event"}, nullptr, "failure mode"},
      {"events/became_collision",
       {"event"},
       nullptr,
       "whether a collision contact replaced the bond"},
  };
  return v;
}

// CF flag variables: the values and their meanings (blank-separated words).
struct FlagSpec {
  const char* path;
  std::vector<std::uint8_t> values;
  const char* meanings;
};
const std::vector<FlagSpec>& flag_specs() {
  static const std::vector<FlagSpec> f = {
      {"elements/kind", {0, 1, 2}, "ice coast control"},
      {"elements/motion", {0, 1, 2}, "free fixed prescribed"},
      {"frames/kind", {0, 1}, "scheduled stop"},
      {"contacts/bond", {0, 1}, "collision bond"},
      {"restart/memory_from_bond", {0, 1}, "false true"},
      {"events/mode", {0, 1, 2, 3, 4}, "none tension compression shear compressive_shear"},
      {"events/became_collision", {0, 1}, "false true"},
  };
  return f;
}

// Attach every dataset's dimensions and write the CF attributes. Runs once, on the new file
// before SWMR writing starts (attaching writes attributes, which SWMR mode forbids).
void describe_for_netcdf(h5::File& f, const std::string& time_units,
                         const std::map<std::string, std::size_t>& fixed_lengths) {
  std::map<std::string, h5::Dataset> scales;  // "group/name" -> scale
  for (const DimensionSpec& d : dimension_specs()) {
    const std::string key = std::string(d.group) + "/" + d.name;
    if (d.coordinate != nullptr) {
      h5::Dataset c = f.open_dataset(d.coordinate);
      c.make_coordinate();
      scales.emplace(key, c);
      continue;
    }
    std::size_t length = 0;
    if (!d.unlimited) {
      const auto it = fixed_lengths.find(d.name);
      if (it == fixed_lengths.end()) {
        throw std::logic_error(std::string("run output: no length for the dimension ") + key);
      }
      length = it->second;
    }
    scales.emplace(key, f.open_group(d.group).create_dimension(d.name, length, d.unlimited));
  }
  for (const VariableSpec& v : variable_specs()) {
    h5::Dataset ds = f.open_dataset(v.path);
    if (ds.shape().size() != v.dims.size()) {
      throw std::logic_error(std::string("run output: ") + v.path + " has rank " +
                             std::to_string(ds.shape().size()) + ", its table entry " +
                             std::to_string(v.dims.size()));
    }
    const std::string path(v.path);
    const std::string group = path.substr(0, path.find('/'));
    for (std::size_t axis = 0; axis < v.dims.size(); ++axis) {
      const auto it = scales.find(group + "/" + v.dims[axis]);
      if (it == scales.end()) {
        throw std::logic_error("run output: " + path + ": no dimension " + v.dims[axis] + " in /" +
                               group);
      }
      if (it->second.path() == ds.path()) continue;  // a coordinate variable is its own scale
      ds.attach_dimension(axis, it->second);
    }
    const bool is_time = v.standard_name != nullptr && std::string_view(v.standard_name) == "time";
    if (v.units != nullptr) ds.write_attribute("units", is_time ? time_units : v.units);
    ds.write_attribute("long_name", v.long_name);
    if (v.standard_name != nullptr) ds.write_attribute("standard_name", v.standard_name);
    if (is_time) {
      ds.write_attribute("axis", "T");
      if (time_units.find(" since ") != std::string::npos) {
        ds.write_attribute("calendar", "proleptic_gregorian");
      }
    }
  }
  for (const FlagSpec& fl : flag_specs()) {
    h5::Dataset ds = f.open_dataset(fl.path);
    ds.write_attribute("flag_values", std::span<const std::uint8_t>(fl.values));
    ds.write_attribute("flag_meanings", fl.meanings);
  }
  // CF contiguous ragged arrays: each count variable names the dimension it counts rows of.
  f.open_dataset("contacts/contact_count").write_attribute("sample_dimension", "contact");
  f.open_dataset("elements/vertex_count").write_attribute("sample_dimension", "vertex");
  f.open_dataset("restart/bond_count").write_attribute("sample_dimension", "bond");
  f.open_dataset("restart/memory_count").write_attribute("sample_dimension", "memory");
  f.open_dataset("restart/stepper_count").write_attribute("sample_dimension", "stepper_value");
}

std::string where(const h5::File& f, const std::string& dataset) {
  return f.file_name() + ": dataset /" + dataset;
}

// Rows [begin, end) of frame k's block in a ragged series, checked: starts never decrease and
// never pass the end of the data (a corrupt start must not make a reader index or allocate
// beyond what the file holds).
std::pair<std::size_t, std::size_t> block_rows(const h5::File& f, const Block& b, std::size_t k,
                                               std::size_t frames) {
  const h5::Dataset start = f.open_dataset(b.start);
  std::size_t total = 0;
  for (std::size_t d = 0; d < b.data.size(); ++d) {
    const std::size_t rows = f.open_dataset(b.data[d]).rows();
    if (d == 0) total = rows;
    total = std::min(total, rows);
  }
  const auto read_start = [&](std::size_t row) -> std::size_t {
    const std::int64_t v = start.read_rows<std::int64_t>(row, row + 1).values[0];
    if (v < 0 || static_cast<std::uint64_t>(v) > total) {
      throw InputError(where(f, b.start) + ": row " + std::to_string(row) + " is " +
                       std::to_string(v) + "; allowed: 0 to " + std::to_string(total) +
                       " (the rows of /" + b.data[0] + ")");
    }
    return static_cast<std::size_t>(v);
  };
  const std::size_t begin = read_start(k);
  if (f.exists(b.count)) {
    const h5::Dataset count = f.open_dataset(b.count);
    if (count.rows() <= k) {
      throw InputError(where(f, b.count) + ": " + std::to_string(count.rows()) +
                       " rows for frame " + std::to_string(k) + "; allowed: one row per frame");
    }
    const std::int64_t n = count.read_rows<std::int64_t>(k, k + 1).values[0];
    if (n < 0 || static_cast<std::uint64_t>(n) > total - begin) {
      throw InputError(where(f, b.count) + ": row " + std::to_string(k) + " is " +
                       std::to_string(n) + "; allowed: 0 to " + std::to_string(total - begin) +
                       " (the rows of /" + b.data[0] + " from the frame's start " +
                       std::to_string(begin) + ")");
    }
    return {begin, begin + static_cast<std::size_t>(n)};
  }
  // No counts (format 4 and older): the next frame's start where one was written (also for the
  // last complete frame, when a writer killed during the next frame had appended its start).
  const std::size_t end = k + 1 < std::max(frames, start.rows()) ? read_start(k + 1) : total;
  if (end < begin) {
    throw InputError(where(f, b.start) + ": rows " + std::to_string(k) + " and " +
                     std::to_string(k + 1) + " decrease (" + std::to_string(begin) + ", " +
                     std::to_string(end) + "); allowed: non-decreasing row starts");
  }
  return {begin, end};
}

// Frames a reader may use: those whose commit record (frames/complete) was written, which a
// writer appends only after everything else of the frame is on disk; every per-frame series
// must hold at least that many rows. Format 1 files have no commit record: their frame count is
// that of frames/t_s.
std::size_t complete_frames(const h5::File& f, std::int64_t format_version) {
  const std::size_t n = format_version >= 2 ? f.open_dataset("frames/complete").rows()
                                            : f.open_dataset("frames/t_s").rows();
  for (const char* d : kFrameSeries) {
    if (format_version < 2 && std::string_view(d) == "frames/kind") continue;  // new in 2
    if (format_version < 5 && new_in_format5(d)) continue;
    const std::size_t rows = f.open_dataset(d).rows();
    if (rows < n) {
      throw InputError(where(f, d) + ": " + std::to_string(rows) + " rows for " +
                       std::to_string(n) + " complete frames; allowed: one row per frame");
    }
  }
  return n;
}

std::int64_t format_version_of(const h5::File& f) {
  if (!f.has_attribute("format") || f.read_attribute<std::string>("format") != kFormat) {
    throw InputError(f.file_name() + ": not a qusi run output (attribute 'format' is not '" +
                     kFormat + "')");
  }
  const std::int64_t v = f.read_attribute<std::int64_t>("format_version");
  if (v < 1 || v > kFormatVersion) {
    throw InputError(f.file_name() + ": format_version " + std::to_string(v) +
                     " is not one this program reads; allowed: 1 to " +
                     std::to_string(kFormatVersion));
  }
  return v;
}

// The shape a dataset must have: rank and inner dimensions (the first is the row count).
void require_inner_shape(const h5::File& f, const char* d, const h5::Shape& inner) {
  const h5::Shape s = f.open_dataset(d).shape();
  h5::Shape got_inner(s.empty() ? s.begin() : s.begin() + 1, s.end());
  if (s.empty() || got_inner != inner) {
    std::string want = "[rows";
    for (const std::size_t x : inner) want += ", " + std::to_string(x);
    throw InputError(where(f, d) + ": has rank " + std::to_string(s.size()) +
                     " or inner dimensions that differ; allowed: shape " + want + "]");
  }
}

// Write failures during a run (a full disk, a quota, an I/O error) stop the run: RunFault, not
// InputError, since nothing the user gave was wrong.
template <class F>
void writing(const std::filesystem::path& path, bool& broken, F&& body) {
  if (broken) {
    throw RunFault("the output " + path.string() + " could not be written earlier in this run");
  }
  try {
    body();
  } catch (const std::runtime_error& e) {
    // InputError from the h5 layer (an I/O error) or StorageError (no space): either way the
    // file keeps its complete frames, and nothing more is written to it.
    broken = true;
    throw StorageError("cannot write the output " + path.string() + " (" + e.what() +
                       "); the frames completed before remain readable and can be restarted "
                       "from");
  }
}

}  // namespace

// Bytes the file system can still take for this file: free space for unprivileged users, and
// the process's file-size limit (RLIMIT_FSIZE) less the file's size.
std::uintmax_t writable_bytes(const std::filesystem::path& file) {
  std::error_code ec;
  std::uintmax_t room = std::numeric_limits<std::uintmax_t>::max();
  const std::filesystem::space_info sp =
      std::filesystem::space(file.has_parent_path() ? file.parent_path() : ".", ec);
  if (!ec) room = sp.available;
  rlimit limit{};
  if (getrlimit(RLIMIT_FSIZE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) {
    const std::uintmax_t size = std::filesystem::file_size(file, ec);
    const auto cap = static_cast<std::uintmax_t>(limit.rlim_cur);
    room = std::min(room, ec || size >= cap ? 0 : cap - size);
  }
  return room;
}

struct RunWriter::Impl {
  std::filesystem::path path;
  std::uintmax_t largest_frame_bytes = 0;  // the most the file grew by in one frame
  bool broken = false;  // a write failed: nothing more is written, not even by closing
  ~Impl() {
    if (!broken) return;
    for (auto& [name, d] : cache) d.abandon();
    file.abandon();
    // The last successful writes may have moved the recorded end of the file past the bytes
    // that made it to disk; extend it (sparsely) so the complete frames open. Best effort: with
    // a file-size limit this fails, and a restart pads the file instead.
    try {
      h5::pad_truncated_file(path);
    } catch (const std::exception&) {
      return;
    }
  }
  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  h5::File file;
  int n = 0;     // elements
  int size = 0;  // ODE state size
  h5::ExtensibleOptions frame_opts, row_opts;
  h5::Dataset& ds(const std::string& name) {
    auto it = cache.find(name);
    if (it == cache.end()) it = cache.emplace(name, file.open_dataset(name)).first;
    return it->second;
  }
  std::map<std::string, h5::Dataset> cache;
};

RunWriter::RunWriter(const std::filesystem::path& path, bool overwrite, const RunMetadata& meta,
                     const World& world, int deflate_level)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  const h5::Overwrite mode = overwrite ? h5::Overwrite::yes : h5::Overwrite::no;
  std::error_code ec;
  if (mode == h5::Overwrite::no && std::filesystem::exists(path, ec)) {
    throw InputError("HDF5 file '" + path.string() +
                     "', /: refusing to overwrite an existing file (ask for overwrite explicitly)");
  }
  // The layout is made under a private name and the file published once it is in SWMR mode
  // (File::publish_as says why): a reader polling the output never sees it before that.
  const std::filesystem::path tmp =
      path.string() + ".partial-" + std::to_string(static_cast<long>(::getpid()));
  m.file = h5::File::create(tmp, h5::Overwrite::no, h5::Format::swmr);
  try {
    writing(path, m.broken, [&] { create_layout(meta, world, deflate_level); });
    m.file.publish_as(path, mode);
  } catch (...) {
    // Nothing usable was written (a full disk, say): leave no half-made file behind. The
    // private file is ours (File::create made it exclusively); the published name is untouched.
    // Abandon rather than close: nothing more may reach the disk (see Impl), and the file goes.
    for (auto& [name, d] : m.cache) d.abandon();
    m.file.abandon();
    m.broken = false;
    std::filesystem::remove(tmp, ec);
    throw;
  }
  // Datasets opened during the layout carry the private name in their messages.
  m.cache.clear();
}

void RunWriter::create_layout(const RunMetadata& meta, const World& world, int deflate_level) {
  Impl& m = *impl_;
  m.n = world.size();
  m.size = world.layout().size();
  m.frame_opts = {1, deflate_level};
  // Row series grow a little every frame; a flush rewrites their last, partial chunk (in SWMR mode
  // to new file space, compressed), so chunks stay small: 512 rows are 4 KiB of doubles.
  m.row_opts = {512, deflate_level};
  h5::File& f = m.file;
  f.write_attribute("format", kFormat);
  f.write_attribute("format_version", kFormatVersion);
  f.write_attribute("code_version", code_version());
  f.write_attribute("compiler", compiler_id());
  f.write_attribute("build_flags", build_flags());
  f.write_attribute("threads", static_cast<std::int64_t>(meta.threads));
  f.write_attribute("case", meta.case_name);
  f.write_attribute("integrator", meta.integrator);
  f.write_attribute("equations", equations_name(world.params().equations));
  f.write_attribute("radius_m", world.params().planet.radius_m);
  f.write_attribute("state_layout",
                    "q[4 n_free] omega[3 n_free] channels[" + std::to_string(kChannelCount) + "]");
  // netCDF-4 / CF global attributes (the per-variable ones: describe_for_netcdf).
  f.write_attribute("Conventions", "CF-1.8");
  f.write_attribute("title", "QuSI-DEM run of the case " + meta.case_name);
  f.write_attribute("source", std::string("QuSI-DEM ") + code_version() +
                                  " (qusi run), integrator " + meta.integrator);
  f.write_attribute("references",
                    "Durski et al., QuSI-DEM version 1.0: a polygon-based discrete element sea ice "
                    "model in spherical coordinates. Part I: Model description");
  f.write_attribute("comment",
                    "groups elements, frames, contacts, energy, events and restart are netCDF "
                    "groups; layout: docs/output-format.md");
  h5::Group params = f.create_group("params");
  for (const auto& [key, value] : meta.parameters) params.write_attribute(key, value);

  // Static element data.
  const int n = m.n;
  std::vector<std::int64_t> offset{0};
  std::vector<double> verts, thickness, density, youngs, shear, mass, spin_inertia, area, q0;
  std::vector<std::uint8_t> kind, motion;
  std::vector<std::int64_t> group, free_index;
  for (int e = 0; e < n; ++e) {
    const Element& el = world.element(e);
    for (const Vec2& v : el.vertices_m) {
      verts.push_back(v.x());
      verts.push_back(v.y());
    }
    offset.push_back(offset.back() + static_cast<std::int64_t>(el.vertices_m.size()));
    kind.push_back(static_cast<std::uint8_t>(el.kind));
    motion.push_back(static_cast<std::uint8_t>(world.motion(e)));
    group.push_back(el.group);
    free_index.push_back(world.free_index(e));
    thickness.push_back(el.material.thickness_m);
    density.push_back(el.material.density_kg_m3);
    youngs.push_back(el.material.youngs_modulus_Pa);
    shear.push_back(el.material.shear_modulus_Pa);
    mass.push_back(world.body(e).mass_kg);
    spin_inertia.push_back(world.body(e).spin_inertia_kg_m2);
    area.push_back(world.body(e).area_m2);
    for (int c = 0; c < 4; ++c) q0.push_back(el.attitude0.coeffs()[c]);
  }
  const auto un = static_cast<std::size_t>(n);
  f.write_dataset("elements/vertex_offset", std::span<const std::int64_t>(offset), {un + 1});
  std::vector<std::int64_t> vertex_count(un);
  for (std::size_t e = 0; e < un; ++e) vertex_count[e] = offset[e + 1] - offset[e];
  f.write_dataset("elements/vertex_count", std::span<const std::int64_t>(vertex_count), {un});
  f.write_dataset("elements/vertices_local_m", std::span<const double>(verts),
                  {verts.size() / 2, 2});
  f.write_dataset("elements/kind", std::span<const std::uint8_t>(kind), {un});
  f.write_dataset("elements/motion", std::span<const std::uint8_t>(motion), {un});
  f.write_dataset("elements/group", std::span<const std::int64_t>(group), {un});
  f.write_dataset("elements/free_index", std::span<const std::int64_t>(free_index), {un});
  f.write_dataset("elements/thickness_m", std::span<const double>(thickness), {un});
  f.write_dataset("elements/density_kg_m3", std::span<const double>(density), {un});
  f.write_dataset("elements/youngs_modulus_Pa", std::span<const double>(youngs), {un});
  f.write_dataset("elements/shear_modulus_Pa", std::span<const double>(shear), {un});
  // Mass and polar moment for analysis (issue 11): the values the dynamics uses, self-described.
  h5::Dataset mass_ds = f.write_dataset("elements/mass_kg", std::span<const double>(mass), {un});
  mass_ds.write_attribute("units", "kg");
  mass_ds.write_attribute("long_name", "element mass rho h A");
  h5::Dataset spin_ds =
      f.write_dataset("elements/spin_inertia_kg_m2", std::span<const double>(spin_inertia), {un});
  spin_ds.write_attribute("units", "kg m2");
  spin_ds.write_attribute("long_name",
                          "polar moment of inertia about the centroid and the radial axis, "
                          "rho h (I_xx + I_yy)");
  f.write_dataset("elements/area_m2", std::span<const double>(area), {un});
  f.write_dataset("elements/attitude0_xyzw", std::span<const double>(q0), {un, 4});
  f.open_group("elements").write_attribute("kind_names", "0 ice, 1 coast, 2 control");
  f.open_group("elements").write_attribute("motion_names", "0 free, 1 fixed, 2 prescribed");

  const auto fo = m.frame_opts;
  const auto ro = m.row_opts;
  using h5::DType;
  f.create_extensible("frames/time", DType::f64, {}, fo);
  f.create_extensible("frames/t_s", DType::f64, {}, fo);
  f.create_extensible("frames/step", DType::i64, {}, fo);
  f.create_extensible("frames/q_xyzw", DType::f64, {un, 4}, fo);
  f.create_extensible("frames/omega_rad_s", DType::f64, {un, 3}, fo);
  f.create_extensible("frames/lonlat_deg", DType::f64, {un, 2}, fo);
  f.create_extensible("frames/velocity_en_m_s", DType::f64, {un, 2}, fo);
  f.create_extensible("frames/y", DType::f64, {static_cast<std::size_t>(m.size)}, fo);
  f.create_extensible("frames/damage_loss_J", DType::f64, {}, fo);
  f.create_extensible("frames/complete", DType::i64, {}, fo);
  f.create_extensible("frames/kind", DType::u8, {}, fo);
  f.open_dataset("frames/kind")
      .write_attribute("names",
                       "0 scheduled, 1 stop (the state where a run was interrupted or faulted, "
                       "replaced by a restart from it)");
  f.open_dataset("frames/complete")
      .write_attribute("meaning",
                       "step of each complete frame, written after the frame's other data is on "
                       "disk; readers use this many frames");
  f.create_extensible("contacts/time", DType::f64, {}, fo);
  f.create_extensible("contacts/frame_start", DType::i64, {}, fo);
  f.create_extensible("contacts/contact_count", DType::i64, {}, fo);
  f.create_extensible("contacts/pair", DType::i64, {2}, ro);
  f.create_extensible("contacts/bond", DType::u8, {}, ro);
  for (const char* name : {"durability", "overlap_offset_m2", "overlap_area_m2", "sigma_n_Pa",
                           "sigma_s_Pa", "normal_force_N", "energy_J"}) {
    f.create_extensible(std::string("contacts/") + name, DType::f64, {}, ro);
  }
  f.create_extensible("restart/bond_start", DType::i64, {}, fo);
  f.create_extensible("restart/bond_count", DType::i64, {}, fo);
  f.create_extensible("restart/bonds", DType::i64, {4}, ro);
  f.create_extensible("restart/bond_durability", DType::f64, {}, ro);
  f.create_extensible("restart/memory_start", DType::i64, {}, fo);
  f.create_extensible("restart/memory_count", DType::i64, {}, fo);
  f.create_extensible("restart/memory_pair", DType::i64, {2}, ro);
  f.create_extensible("restart/memory_state", DType::f64, {2}, ro);
  f.create_extensible("restart/memory_from_bond", DType::u8, {}, ro);
  f.create_extensible("restart/stepper_start", DType::i64, {}, fo);
  f.create_extensible("restart/stepper_count", DType::i64, {}, fo);
  f.create_extensible("restart/stepper", DType::f64, {}, ro);
  f.create_extensible("restart/events", DType::i64, {}, fo);
  f.create_extensible("energy/time", DType::f64, {}, ro);
  f.create_extensible("energy/step", DType::i64, {}, ro);
  for (const char* name : {"t_s", "kinetic_J", "bond_J", "collision_J", "total_J", "inputs_J",
                           "losses_J", "damage_loss_J", "residual_J", "total_raw_J"}) {
    f.create_extensible(std::string("energy/") + name, DType::f64, {}, ro);
  }
  f.create_extensible("energy/channels_J", DType::f64, {static_cast<std::size_t>(kChannelCount)},
                      ro);
  std::string names;
  for (int c = 0; c < kChannelCount; ++c) {
    names += (c ? "," : "");
    names += to_string(static_cast<Channel>(c));
  }
  f.open_dataset("energy/channels_J").write_attribute("columns", names);
  f.create_extensible("events/t_s", DType::f64, {}, ro);
  f.create_extensible("events/pair", DType::i64, {2}, ro);
  f.create_extensible("events/mode", DType::u8, {}, ro);
  f.create_extensible("events/became_collision", DType::u8, {}, ro);
  f.open_dataset("events/mode")
      .write_attribute("names", "0 none, 1 tension, 2 compression, 3 shear, 4 compressive-shear");
  const std::string time_units =
      meta.reference_date.empty() ? std::string("s") : "seconds since " + meta.reference_date;
  describe_for_netcdf(f, time_units,
                      {{"element", un},
                       {"element_offset", un + 1},
                       {"vertex", verts.size() / 2},
                       {"xy", 2},
                       {"xyzw", 4},
                       {"body_axis", 3},
                       {"lonlat", 2},
                       {"east_north", 2},
                       {"state", static_cast<std::size_t>(m.size)},
                       {"pair_member", 2},
                       {"bond_column", 4},
                       {"memory_column", 2},
                       {"channel", static_cast<std::size_t>(kChannelCount)}});
  // From here on the file only grows, and the bytes on disk are a consistent HDF5 file at every
  // instant (SWMR): a run killed in the middle of a write leaves a file that opens.
  f.flush();
  f.start_swmr_write();
}

RunWriter::RunWriter(const std::filesystem::path& path, const RestartPoint& r)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  // Cut every series back to frame r.frame in a private copy, then put the copy in place with
  // one rename: a crash at any moment leaves either the old file or the cut one, never a file
  // half cut. The copy's "open for write" flags (left by a run that was killed) are cleared.
  const std::filesystem::path tmp = path.string() + ".restart-tmp";
  std::error_code ec;
  std::filesystem::remove(tmp, ec);
  try {
    std::filesystem::copy_file(path, tmp);
  } catch (const std::filesystem::filesystem_error& e) {
    std::filesystem::remove(tmp, ec);
    throw RunFault("cannot copy " + path.string() + " to cut it back to frame " +
                   std::to_string(r.frame) + " (is the disk full?): " + e.what());
  }
  try {
    h5::File f = h5::File::open_read_write(tmp, true);
    const std::int64_t version = format_version_of(f);
    if (version < 5) {
      // Format 1 has no commit record to cut back to; format 2 has one energy channel less;
      // format 3's energy rows are unsynchronised and have no total_raw_J to append to; format
      // 4 has no netCDF time coordinates and contact counts to append to.
      throw InputError(path.string() + ": written in format_version " + std::to_string(version) +
                       ", which cannot be appended to; run the case again to restart from it");
    }
    // A stop frame is replaced by the run that continues from it; a scheduled one is kept.
    const bool replace = r.kind == FrameKind::stop;
    const auto keep = static_cast<std::size_t>(replace ? r.frame : r.frame + 1);
    const std::size_t frames = complete_frames(f, 2);
    for (const Block& bl : blocks()) {
      const auto rows = block_rows(f, bl, static_cast<std::size_t>(r.frame), frames);
      const std::size_t end = replace ? rows.first : rows.second;
      for (const char* d : bl.data) f.open_dataset(d).resize_rows(end);
    }
    for (const char* d : kFrameSeries) f.open_dataset(d).resize_rows(keep);
    f.open_dataset("frames/complete").resize_rows(keep);
    // Energy rows up to the restart step; events up to the frame's count.
    const auto steps = f.read<std::int64_t>("energy/step").values;
    const auto e_keep = static_cast<std::size_t>(
        std::upper_bound(steps.begin(), steps.end(), r.step) - steps.begin());
    for (const char* d : kEnergySeries) f.open_dataset(d).resize_rows(e_keep);
    for (const char* d : kEventSeries) f.open_dataset(d).resize_rows(r.events);
    f.close();
    std::filesystem::rename(tmp, path);
  } catch (const InputError&) {
    std::filesystem::remove(tmp, ec);
    throw;
  } catch (const std::exception& e) {
    std::filesystem::remove(tmp, ec);
    throw RunFault("cannot cut " + path.string() + " back to frame " + std::to_string(r.frame) +
                   ": " + e.what());
  }
  m.file = h5::File::open_swmr_append(path);
  h5::File& f = m.file;
  m.n = static_cast<int>(f.open_dataset("elements/kind").rows());
  m.size = static_cast<int>(f.open_dataset("frames/y").shape().at(1));
  m.frame_opts = {1, 0};
  m.row_opts = {512, 0};
  frames_ = r.kind == FrameKind::stop ? r.frame : r.frame + 1;
  events_base_ = r.events;
}

RunWriter::~RunWriter() = default;

void RunWriter::write_frame(std::int64_t step, double t, const Vector& y, WorldDynamics& dynamics,
                            std::span<const double> stepper_state, FrameKind kind) {
  Impl& m = *impl_;
  // A write that fails half-way can leave HDF5 metadata pointing at data that never reached the
  // disk (libhdf5 goes on flushing after a failed write), which SWMR's ordering cannot cover.
  // So a frame is written only when the storage can surely take it: twice the largest growth of
  // any frame so far, and at least a frame's state in doubles plus 1 MiB for the first ones.
  const auto floor_bytes =
      static_cast<std::uintmax_t>(16 * y.size() + 64 * m.n * 8 + (std::uintmax_t{1} << 20));
  const std::uintmax_t need = std::max(2 * m.largest_frame_bytes, floor_bytes);
  const std::uintmax_t room = writable_bytes(m.path);
  if (!m.broken && room < need) {
    m.broken = true;
    throw StorageError("the storage of the output " + m.path.string() + " has room for " +
                       std::to_string(room) + " more bytes, fewer than the " +
                       std::to_string(need) +
                       " a frame may need (no space left on the device, a quota, or a file-size "
                       "limit); the run stopped before writing frame " +
                       std::to_string(frames_) + ", and every frame before it is complete");
  }
  std::error_code ec;
  const std::uintmax_t before = std::filesystem::file_size(m.path, ec);
  writing(m.path, m.broken, [&] { write_frame_data(step, t, y, dynamics, stepper_state, kind); });
  const std::uintmax_t after = std::filesystem::file_size(m.path, ec);
  if (!ec && after > before)
    m.largest_frame_bytes = std::max(m.largest_frame_bytes, after - before);
}

void RunWriter::write_frame_data(std::int64_t step, double t, const Vector& y,
                                 WorldDynamics& dynamics, std::span<const double> stepper_state,
                                 FrameKind kind) {
  Impl& m = *impl_;
  const World& world = dynamics.world();
  const double radius = world.params().planet.radius_m;
  const std::int64_t step_v = step;
  m.ds("frames/time").append(std::span<const double>(&t, 1));
  m.ds("frames/t_s").append(std::span<const double>(&t, 1));
  m.ds("frames/step").append(std::span<const std::int64_t>(&step_v, 1));
  {
    // The per-element series one at a time, each in one buffer of its size (a frame's row),
    // and each value computed as before: at 10^6 elements the four together were 88 MB.
    std::vector<double> col;
    const auto series = [&](const char* name, int width, const auto& fill) {
      col.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(m.n));
      for (int e = 0; e < m.n; ++e) {
        fill(e, world.attitude(e, t, y), &col[static_cast<std::size_t>(width) * e]);
      }
      m.ds(name).append(std::span<const double>(col));
    };
    series("frames/q_xyzw", 4, [&](int, const Quat& a, double* out) {
      for (int c = 0; c < 4; ++c) out[c] = a.coeffs()[c];
    });
    series("frames/omega_rad_s", 3, [&](int e, const Quat&, double* out) {
      const Vec3 om = world.omega(e, t, y);
      for (int c = 0; c < 3; ++c) out[c] = om[c];
    });
    series("frames/lonlat_deg", 2, [&](int, const Quat& a, double* out) {
      const geom::LonLat p = geom::lonlat_from_unit(geom::centroid_unit(a));
      out[0] = geom::rad_to_deg(p.lon_rad);
      out[1] = geom::rad_to_deg(p.lat_rad);
    });
    series("frames/velocity_en_m_s", 2, [&](int e, const Quat& a, double* out) {
      const Vec2 ven = velocity_en_from_omega(a, world.omega(e, t, y), radius);
      out[0] = ven.x();
      out[1] = ven.y();
    });
  }
  m.ds("frames/y").append(std::span<const double>(y.data(), static_cast<std::size_t>(y.size())));
  const double dmg = world.damage_loss_J();
  m.ds("frames/damage_loss_J").append(std::span<const double>(&dmg, 1));

  // The contact and bond series are appended in blocks of kBlockRows rows (a multiple of the
  // 512-row chunks): a frame of 10^6 elements has 3e6 contact rows, and holding them whole
  // (72 B each, and each column beside them) was most of a frame's memory (docs/scaling.md).
  // The datasets hold the same values as when each was appended at once.
  constexpr std::size_t kBlockRows = std::size_t{1} << 16;
  const auto start = static_cast<std::int64_t>(m.ds("contacts/bond").rows());
  m.ds("contacts/time").append(std::span<const double>(&t, 1));
  m.ds("contacts/frame_start").append(std::span<const std::int64_t>(&start, 1));
  {
    std::vector<std::int64_t> pair;
    std::vector<std::uint8_t> bond;
    std::vector<double> col;
    const std::pair<const char*, double ContactRow::*> cols[7] = {
        {"contacts/durability", &ContactRow::durability},
        {"contacts/overlap_offset_m2", &ContactRow::overlap_offset_m2},
        {"contacts/overlap_area_m2", &ContactRow::overlap_area_m2},
        {"contacts/sigma_n_Pa", &ContactRow::sigma_n_Pa},
        {"contacts/sigma_s_Pa", &ContactRow::sigma_s_Pa},
        {"contacts/normal_force_N", &ContactRow::normal_force_N},
        {"contacts/energy_J", &ContactRow::energy_J}};
    dynamics.visit_contact_rows(t, y, kBlockRows, [&](std::span<const ContactRow> rows) {
      pair.clear();
      bond.clear();
      for (const ContactRow& r : rows) {
        pair.insert(pair.end(), {r.i, r.j});
        bond.push_back(r.bond ? 1 : 0);
      }
      m.ds("contacts/pair").append(std::span<const std::int64_t>(pair));
      m.ds("contacts/bond").append(std::span<const std::uint8_t>(bond));
      col.resize(rows.size());
      for (const auto& [name, member] : cols) {
        for (std::size_t k = 0; k < rows.size(); ++k) col[k] = rows[k].*member;
        m.ds(name).append(std::span<const double>(col));
      }
    });
  }

  const std::int64_t count = static_cast<std::int64_t>(m.ds("contacts/bond").rows()) - start;
  m.ds("contacts/contact_count").append(std::span<const std::int64_t>(&count, 1));

  // Restart data: bonds, collision memory, stepper state, event count.
  const auto bstart = static_cast<std::int64_t>(m.ds("restart/bond_durability").rows());
  m.ds("restart/bond_start").append(std::span<const std::int64_t>(&bstart, 1));
  {
    const std::vector<BondContact>& bonds = world.bonds();
    std::vector<std::int64_t> ids;
    std::vector<double> dur;
    for (std::size_t begin = 0; begin < bonds.size(); begin += kBlockRows) {
      const std::size_t end = std::min(bonds.size(), begin + kBlockRows);
      ids.clear();
      dur.clear();
      for (std::size_t k = begin; k < end; ++k) {
        const BondContact& b = bonds[k];
        ids.insert(ids.end(), {b.i, b.j, b.side_i, b.side_j});
        dur.push_back(b.durability);
      }
      m.ds("restart/bonds").append(std::span<const std::int64_t>(ids));
      m.ds("restart/bond_durability").append(std::span<const double>(dur));
    }
    const auto nb = static_cast<std::int64_t>(bonds.size());
    m.ds("restart/bond_count").append(std::span<const std::int64_t>(&nb, 1));
  }
  const auto mstart = static_cast<std::int64_t>(m.ds("restart/memory_from_bond").rows());
  m.ds("restart/memory_start").append(std::span<const std::int64_t>(&mstart, 1));
  std::vector<std::int64_t> mp;
  std::vector<double> ms;
  std::vector<std::uint8_t> mb;
  for (const CollisionContact& c : world.collisions()) {
    if (!c.has_memory) continue;
    mp.insert(mp.end(), {c.i, c.j});
    ms.insert(ms.end(), {c.state.durability, c.state.overlap_offset_m2});
    mb.push_back(c.from_bond ? 1 : 0);
  }
  if (!mb.empty()) {
    m.ds("restart/memory_pair").append(std::span<const std::int64_t>(mp));
    m.ds("restart/memory_state").append(std::span<const double>(ms));
    m.ds("restart/memory_from_bond").append(std::span<const std::uint8_t>(mb));
  }
  const auto nm = static_cast<std::int64_t>(mb.size());
  m.ds("restart/memory_count").append(std::span<const std::int64_t>(&nm, 1));
  const auto sstart = static_cast<std::int64_t>(m.ds("restart/stepper").rows());
  m.ds("restart/stepper_start").append(std::span<const std::int64_t>(&sstart, 1));
  if (!stepper_state.empty()) m.ds("restart/stepper").append(stepper_state);
  const auto ns = static_cast<std::int64_t>(stepper_state.size());
  m.ds("restart/stepper_count").append(std::span<const std::int64_t>(&ns, 1));
  write_events_data(world);
  const auto ev = static_cast<std::int64_t>(events_base_ + events_written_);
  m.ds("restart/events").append(std::span<const std::int64_t>(&ev, 1));
  const auto kind_v = static_cast<std::uint8_t>(kind);
  m.ds("frames/kind").append(std::span<const std::uint8_t>(&kind_v, 1));
  // The commit record goes last, after everything above is on disk: a frame without it (a run
  // killed or out of disk space half-way through the frame) is not used by any reader.
  m.file.flush();
  m.ds("frames/complete").append(std::span<const std::int64_t>(&step_v, 1));
  m.file.flush();
  ++frames_;
}

void RunWriter::write_energy(std::int64_t step, double t, const EnergySnapshot& e,
                             double residual_J, double total_raw_J) {
  writing(impl_->path, impl_->broken,
          [&] { write_energy_data(step, t, e, residual_J, total_raw_J); });
}

void RunWriter::write_energy_data(std::int64_t step, double t, const EnergySnapshot& e,
                                  double residual_J, double total_raw_J) {
  Impl& m = *impl_;
  const auto one = [&](const char* name, double v) {
    m.ds(std::string("energy/") + name).append(std::span<const double>(&v, 1));
  };
  one("time", t);
  m.ds("energy/step").append(std::span<const std::int64_t>(&step, 1));
  one("t_s", t);
  one("kinetic_J", e.kinetic_J);
  one("bond_J", e.bond_J);
  one("collision_J", e.collision_J);
  one("total_J", e.total_J());
  one("inputs_J", e.inputs_J());
  one("losses_J", e.losses_J());
  one("damage_loss_J", e.damage_loss_J);
  one("residual_J", residual_J);
  one("total_raw_J", total_raw_J);
  m.ds("energy/channels_J").append(std::span<const double>(e.channels_J));
}

void RunWriter::write_events(const World& world) {
  writing(impl_->path, impl_->broken, [&] { write_events_data(world); });
}

void RunWriter::write_events_data(const World& world) {
  Impl& m = *impl_;
  const auto& ev = world.events();
  if (events_written_ >= ev.size()) return;
  std::vector<double> t;
  std::vector<std::int64_t> pair;
  std::vector<std::uint8_t> mode, became;
  for (std::size_t k = events_written_; k < ev.size(); ++k) {
    t.push_back(ev[k].t_s);
    pair.insert(pair.end(), {ev[k].i, ev[k].j});
    mode.push_back(static_cast<std::uint8_t>(ev[k].mode));
    became.push_back(ev[k].became_collision ? 1 : 0);
  }
  m.ds("events/t_s").append(std::span<const double>(t));
  m.ds("events/pair").append(std::span<const std::int64_t>(pair));
  m.ds("events/mode").append(std::span<const std::uint8_t>(mode));
  m.ds("events/became_collision").append(std::span<const std::uint8_t>(became));
  events_written_ = ev.size();
}

void RunWriter::flush() {
  writing(impl_->path, impl_->broken, [&] { impl_->file.flush(); });
}

bool RunWriter::broken() const noexcept {
  return impl_->broken;
}

RestartPoint read_restart(const std::filesystem::path& path, std::int64_t frame) {
  // A run that ran out of disk space may have left the file shorter than HDF5 expects.
  h5::pad_truncated_file(path);
  const h5::File f = h5::File::open_read_only(path);
  const std::int64_t version = format_version_of(f);
  if (version < 3) {
    throw InputError(path.string() + ": written in format_version " + std::to_string(version) +
                     ", whose state holds " + std::to_string(kChannelCountV2) +
                     " energy channels (this program's holds " + std::to_string(kChannelCount) +
                     ": control_damping_loss is new in format 3); run the case again to restart "
                     "from it");
  }
  const std::size_t frames = complete_frames(f, version);
  if (frames == 0) {
    throw InputError(path.string() + ": the output holds no complete frame to restart from");
  }
  if (frame < -1 || frame >= static_cast<std::int64_t>(frames)) {
    throw InputError(path.string() + ": frame " + std::to_string(frame) +
                     " does not exist; allowed: 0 to " + std::to_string(frames - 1) +
                     ", or -1 for the last complete frame");
  }
  if (frame == -1) frame = static_cast<std::int64_t>(frames) - 1;
  const auto k = static_cast<std::size_t>(frame);

  // Element count and vertex counts, to check every index the restart data holds.
  const auto offsets = f.read<std::int64_t>("elements/vertex_offset", 1).values;
  if (offsets.size() < 2) {
    throw InputError(where(f, "elements/vertex_offset") + ": fewer than 2 rows (no element)");
  }
  const std::size_t n = offsets.size() - 1;
  std::vector<std::int64_t> vertices(n);
  for (std::size_t e = 0; e < n; ++e) {
    // Compared before subtracting: offsets from a corrupt file may be anywhere in int64.
    if (offsets[e] < 0 || offsets[e + 1] < offsets[e] || offsets[e + 1] - offsets[e] < 3) {
      throw InputError(where(f, "elements/vertex_offset") + ": element " + std::to_string(e) +
                       " runs from " + std::to_string(offsets[e]) + " to " +
                       std::to_string(offsets[e + 1]) +
                       "; allowed: offsets from 0, 3 or more vertices per element");
    }
    vertices[e] = offsets[e + 1] - offsets[e];
  }
  require_inner_shape(f, "restart/bonds", {4});
  require_inner_shape(f, "restart/memory_pair", {2});
  require_inner_shape(f, "restart/memory_state", {2});
  require_inner_shape(f, "frames/y", {f.open_dataset("frames/y").shape().back()});

  RestartPoint r;
  r.frame = frame;
  r.t_s = f.open_dataset("frames/t_s").read_rows<double>(k, k + 1).values[0];
  r.step = f.open_dataset("frames/step").read_rows<std::int64_t>(k, k + 1).values[0];
  if (!std::isfinite(r.t_s) || r.t_s < 0.0 || r.step < 0) {
    throw InputError(where(f, "frames/t_s") + ": frame " + std::to_string(k) +
                     " has t = " + std::to_string(r.t_s) + " s, step " + std::to_string(r.step) +
                     "; allowed: a finite time >= 0 and a step >= 0");
  }
  const auto y = f.open_dataset("frames/y").read_rows<double>(k, k + 1).values;
  r.y = Eigen::Map<const Vector>(y.data(), static_cast<Eigen::Index>(y.size()));
  r.damage_loss_J = f.open_dataset("frames/damage_loss_J").read_rows<double>(k, k + 1).values[0];
  if (version >= 2) {
    const std::uint8_t kind =
        f.open_dataset("frames/kind").read_rows<std::uint8_t>(k, k + 1).values[0];
    if (kind > 1) {
      throw InputError(where(f, "frames/kind") + ": frame " + std::to_string(k) + " is " +
                       std::to_string(kind) + "; allowed: 0 (scheduled) or 1 (stop)");
    }
    r.kind = static_cast<FrameKind>(kind);
  }
  const std::int64_t events =
      f.open_dataset("restart/events").read_rows<std::int64_t>(k, k + 1).values[0];
  std::size_t event_rows = f.open_dataset(kEventSeries[0]).rows();
  for (const char* d : kEventSeries) event_rows = std::min(event_rows, f.open_dataset(d).rows());
  if (events < 0 || static_cast<std::uint64_t>(events) > event_rows) {
    throw InputError(where(f, "restart/events") + ": frame " + std::to_string(k) + " counts " +
                     std::to_string(events) + " events; allowed: 0 to " +
                     std::to_string(event_rows) + " (the rows of /events)");
  }
  r.events = static_cast<std::size_t>(events);
  const std::vector<Block>& bl = blocks();
  {
    const auto rows_b0 = block_rows(f, bl[1], k, frames);
    const std::size_t b0 = rows_b0.first, b1 = rows_b0.second;
    const auto ids = f.open_dataset("restart/bonds").read_rows<std::int64_t>(b0, b1).values;
    const auto dur = f.open_dataset("restart/bond_durability").read_rows<double>(b0, b1).values;
    for (std::size_t q = 0; q < dur.size(); ++q) {
      const std::int64_t* id = &ids[4 * q];
      const auto bad = [&](const std::string& what) {
        throw InputError(where(f, "restart/bonds") + ": row " + std::to_string(b0 + q) + " (" +
                         std::to_string(id[0]) + ", " + std::to_string(id[1]) + ", " +
                         std::to_string(id[2]) + ", " + std::to_string(id[3]) + "): " + what);
      };
      if (id[0] < 0 || id[1] <= id[0] || static_cast<std::uint64_t>(id[1]) >= n) {
        bad("allowed: elements 0 <= i < j < " + std::to_string(n));
      }
      if (id[2] < 0 || id[2] >= vertices[id[0]] || id[3] < 0 || id[3] >= vertices[id[1]]) {
        bad("allowed: sides 0 to vertices - 1 of each element (" + std::to_string(vertices[id[0]]) +
            " and " + std::to_string(vertices[id[1]]) + ")");
      }
      if (!(dur[q] > 0.0 && dur[q] <= 1.0)) {
        throw InputError(where(f, "restart/bond_durability") + ": row " + std::to_string(b0 + q) +
                         " is " + std::to_string(dur[q]) + "; allowed: a durability in (0, 1]");
      }
      BondContact b;
      b.i = static_cast<int>(id[0]);
      b.j = static_cast<int>(id[1]);
      b.side_i = static_cast<int>(id[2]);
      b.side_j = static_cast<int>(id[3]);
      b.durability = dur[q];
      r.bonds.push_back(b);
    }
  }
  {
    const auto rows_m0 = block_rows(f, bl[2], k, frames);
    const std::size_t m0 = rows_m0.first, m1 = rows_m0.second;
    const auto pair = f.open_dataset("restart/memory_pair").read_rows<std::int64_t>(m0, m1).values;
    const auto st = f.open_dataset("restart/memory_state").read_rows<double>(m0, m1).values;
    const auto fb =
        f.open_dataset("restart/memory_from_bond").read_rows<std::uint8_t>(m0, m1).values;
    for (std::size_t q = 0; q < fb.size(); ++q) {
      const std::int64_t i = pair[2 * q], j = pair[2 * q + 1];
      if (i < 0 || j <= i || static_cast<std::uint64_t>(j) >= n) {
        throw InputError(where(f, "restart/memory_pair") + ": row " + std::to_string(m0 + q) +
                         " (" + std::to_string(i) + ", " + std::to_string(j) +
                         "); allowed: elements 0 <= i < j < " + std::to_string(n));
      }
      // D_c may exceed 1 after a β transition (eq 33); A_o is an area.
      if (!(st[2 * q] > 0.0) || !std::isfinite(st[2 * q]) || !(st[2 * q + 1] >= 0.0) ||
          !std::isfinite(st[2 * q + 1])) {
        throw InputError(where(f, "restart/memory_state") + ": row " + std::to_string(m0 + q) +
                         " (" + std::to_string(st[2 * q]) + ", " + std::to_string(st[2 * q + 1]) +
                         "); allowed: a finite durability > 0 and a finite offset area >= 0 m2");
      }
      CollisionContact c;
      c.i = static_cast<int>(i);
      c.j = static_cast<int>(j);
      c.state = {st[2 * q], st[2 * q + 1]};
      c.has_memory = true;
      c.from_bond = fb[q] != 0;
      r.memory.push_back(c);
    }
  }
  {
    const auto rows_s0 = block_rows(f, bl[3], k, frames);
    const std::size_t s0 = rows_s0.first, s1 = rows_s0.second;
    r.stepper_state = f.open_dataset("restart/stepper").read_rows<double>(s0, s1).values;
  }
  return r;
}

EnergySeries read_energy(const std::filesystem::path& path) {
  const h5::File f = h5::File::open_read_only(path);
  const std::int64_t version = format_version_of(f);
  EnergySeries s;
  s.format_version = version;
  const char* names[] = {"t_s",      "kinetic_J", "bond_J",        "collision_J", "total_J",
                         "inputs_J", "losses_J",  "damage_loss_J", "residual_J",  "total_raw_J"};
  // Formats 1-3 have no total_raw_J: their total_J was the total of the state as stepped, which
  // is what total_raw_J holds, so it is read for both.
  const std::size_t stored_names = version >= 4 ? std::size(names) : std::size(names) - 1;
  // Rows are appended column by column, so a run that was killed may hold one row more in some
  // columns than in others: the table has the rows every column holds.
  const int stored = version >= 3 ? kChannelCount : kChannelCountV2;
  require_inner_shape(f, "energy/channels_J", {static_cast<std::size_t>(stored)});
  std::size_t rows = f.open_dataset("energy/channels_J").rows();
  for (std::size_t k = 0; k < stored_names; ++k) {
    rows = std::min(rows, f.open_dataset(std::string("energy/") + names[k]).rows());
  }
  std::vector<std::vector<double>> cols;
  for (std::size_t k = 0; k < std::size(names); ++k) {
    s.columns.push_back(names[k]);
    const char* n = k < stored_names ? names[k] : "total_J";
    cols.push_back(f.open_dataset(std::string("energy/") + n).read_rows<double>(0, rows).values);
  }
  const auto ch = f.open_dataset("energy/channels_J").read_rows<double>(0, rows).values;
  for (int c = 0; c < kChannelCount; ++c) s.columns.push_back(to_string(static_cast<Channel>(c)));
  for (std::size_t r = 0; r < rows; ++r) {
    std::vector<double> row;
    for (const auto& c : cols) row.push_back(c[r]);
    const std::size_t base = row.size();
    for (int c = 0; c < stored; ++c) row.push_back(ch[r * stored + c]);
    if (stored < kChannelCount) {
      // Formats 1-2: their control_work column held the damping's (negative) work and the
      // traction's work was not booked; read it as a damping loss and no traction work, which
      // keeps the file's inputs − losses.
      const std::size_t control = base + static_cast<std::size_t>(Channel::control_traction_work);
      row.push_back(-row[control]);
      row[control] = 0.0;
    }
    s.rows.push_back(std::move(row));
  }
  return s;
}

}  // namespace qusi::model
