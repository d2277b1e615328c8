#include "core/model/run_output.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/errors.hpp"
#include "core/model/h5.hpp"
#include "core/model/version.hpp"

namespace qusi::model {

namespace {

constexpr const char* kFormat = "qusi-run";
constexpr std::int64_t kFormatVersion = 1;

const char* equations_name(Equations e) {
  return e == Equations::paper ? "paper" : "rigid";
}

// Rows in ragged per-frame series: the end of frame k's block.
std::size_t block_end(const h5::Dataset& start, std::size_t frame, std::size_t total_rows) {
  if (frame + 1 < start.rows()) {
    return static_cast<std::size_t>(start.read_rows<std::int64_t>(frame + 1, frame + 2).values[0]);
  }
  return total_rows;
}

std::size_t block_begin(const h5::Dataset& start, std::size_t frame) {
  return static_cast<std::size_t>(start.read_rows<std::int64_t>(frame, frame + 1).values[0]);
}

}  // namespace

struct RunWriter::Impl {
  h5::File file;
  int n = 0;     // elements
  int size = 0;  // ODE state size
  h5::ExtensibleOptions frame_opts, row_opts;
  h5::Dataset& ds(const std::string& path) {
    auto it = cache.find(path);
    if (it == cache.end()) it = cache.emplace(path, file.open_dataset(path)).first;
    return it->second;
  }
  std::map<std::string, h5::Dataset> cache;
};

RunWriter::RunWriter(const std::filesystem::path& path, bool overwrite, const RunMetadata& meta,
                     const World& world, int deflate_level)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.file = h5::File::create(path, overwrite ? h5::Overwrite::yes : h5::Overwrite::no);
  m.n = world.size();
  m.size = world.layout().size();
  m.frame_opts = {1, deflate_level};
  m.row_opts = {4096, deflate_level};
  h5::File& f = m.file;
  f.write_attribute("format", kFormat);
  f.write_attribute("format_version", kFormatVersion);
  f.write_attribute("code_version", code_version());
  f.write_attribute("compiler", compiler_id());
  f.write_attribute("build_flags", build_flags());
  f.write_attribute("case", meta.case_name);
  f.write_attribute("integrator", meta.integrator);
  f.write_attribute("equations", equations_name(world.params().equations));
  f.write_attribute("radius_m", world.params().planet.radius_m);
  f.write_attribute("state_layout", "q[4 n_free] omega[3 n_free] channels[8]");
  h5::Group params = f.create_group("params");
  for (const auto& [key, value] : meta.parameters) params.write_attribute(key, value);

  // Static element data.
  const int n = m.n;
  std::vector<std::int64_t> offset{0};
  std::vector<double> verts, thickness, density, youngs, shear, mass, area, q0;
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
    area.push_back(world.body(e).area_m2);
    for (int c = 0; c < 4; ++c) q0.push_back(el.attitude0.coeffs()[c]);
  }
  const auto un = static_cast<std::size_t>(n);
  f.write_dataset("elements/vertex_offset", std::span<const std::int64_t>(offset), {un + 1});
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
  f.write_dataset("elements/mass_kg", std::span<const double>(mass), {un});
  f.write_dataset("elements/area_m2", std::span<const double>(area), {un});
  f.write_dataset("elements/attitude0_xyzw", std::span<const double>(q0), {un, 4});
  f.open_group("elements").write_attribute("kind_names", "0 ice, 1 coast, 2 control");
  f.open_group("elements").write_attribute("motion_names", "0 free, 1 fixed, 2 prescribed");

  const auto fo = m.frame_opts;
  const auto ro = m.row_opts;
  using h5::DType;
  f.create_extensible("frames/t_s", DType::f64, {}, fo);
  f.create_extensible("frames/step", DType::i64, {}, fo);
  f.create_extensible("frames/q_xyzw", DType::f64, {un, 4}, fo);
  f.create_extensible("frames/omega_rad_s", DType::f64, {un, 3}, fo);
  f.create_extensible("frames/lonlat_deg", DType::f64, {un, 2}, fo);
  f.create_extensible("frames/velocity_en_m_s", DType::f64, {un, 2}, fo);
  f.create_extensible("frames/y", DType::f64, {static_cast<std::size_t>(m.size)}, fo);
  f.create_extensible("frames/damage_loss_J", DType::f64, {}, fo);
  f.create_extensible("contacts/frame_start", DType::i64, {}, fo);
  f.create_extensible("contacts/pair", DType::i64, {2}, ro);
  f.create_extensible("contacts/bond", DType::u8, {}, ro);
  for (const char* name : {"durability", "overlap_offset_m2", "overlap_area_m2", "sigma_n_Pa",
                           "sigma_s_Pa", "normal_force_N", "energy_J"}) {
    f.create_extensible(std::string("contacts/") + name, DType::f64, {}, ro);
  }
  f.create_extensible("restart/bond_start", DType::i64, {}, fo);
  f.create_extensible("restart/bonds", DType::i64, {4}, ro);
  f.create_extensible("restart/bond_durability", DType::f64, {}, ro);
  f.create_extensible("restart/memory_start", DType::i64, {}, fo);
  f.create_extensible("restart/memory_pair", DType::i64, {2}, ro);
  f.create_extensible("restart/memory_state", DType::f64, {2}, ro);
  f.create_extensible("restart/memory_from_bond", DType::u8, {}, ro);
  f.create_extensible("restart/stepper_start", DType::i64, {}, fo);
  f.create_extensible("restart/stepper", DType::f64, {}, ro);
  f.create_extensible("restart/events", DType::i64, {}, fo);
  f.create_extensible("energy/step", DType::i64, {}, ro);
  for (const char* name : {"t_s", "kinetic_J", "bond_J", "collision_J", "total_J", "inputs_J",
                           "losses_J", "damage_loss_J", "residual_J"}) {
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
  f.flush();
}

RunWriter::RunWriter(const std::filesystem::path& path, const RestartPoint& r)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.file = h5::File::open_read_write(path);
  h5::File& f = m.file;
  m.n = static_cast<int>(f.open_dataset("elements/kind").rows());
  m.size = static_cast<int>(f.open_dataset("frames/y").shape().at(1));
  const auto keep = static_cast<std::size_t>(r.frame + 1);
  // Ragged series first (their ends are read from the start arrays before those are cut).
  const auto cut_block = [&](const char* start_path, std::initializer_list<const char*> data) {
    h5::Dataset start = f.open_dataset(start_path);
    const std::size_t total = f.open_dataset(*data.begin()).rows();
    const std::size_t end = block_end(start, static_cast<std::size_t>(r.frame), total);
    for (const char* d : data) f.open_dataset(d).resize_rows(end);
    start.resize_rows(keep);
  };
  cut_block("contacts/frame_start",
            {"contacts/pair", "contacts/bond", "contacts/durability", "contacts/overlap_offset_m2",
             "contacts/overlap_area_m2", "contacts/sigma_n_Pa", "contacts/sigma_s_Pa",
             "contacts/normal_force_N", "contacts/energy_J"});
  cut_block("restart/bond_start", {"restart/bonds", "restart/bond_durability"});
  cut_block("restart/memory_start",
            {"restart/memory_pair", "restart/memory_state", "restart/memory_from_bond"});
  cut_block("restart/stepper_start", {"restart/stepper"});
  for (const char* d :
       {"frames/t_s", "frames/step", "frames/q_xyzw", "frames/omega_rad_s", "frames/lonlat_deg",
        "frames/velocity_en_m_s", "frames/y", "frames/damage_loss_J", "restart/events"}) {
    f.open_dataset(d).resize_rows(keep);
  }
  // Energy rows up to the restart step; events up to the frame's count.
  const auto steps = f.read<std::int64_t>("energy/step").values;
  const auto e_keep = static_cast<std::size_t>(
      std::upper_bound(steps.begin(), steps.end(), r.step) - steps.begin());
  for (const char* d :
       {"energy/step", "energy/t_s", "energy/kinetic_J", "energy/bond_J", "energy/collision_J",
        "energy/total_J", "energy/inputs_J", "energy/losses_J", "energy/damage_loss_J",
        "energy/residual_J", "energy/channels_J"}) {
    f.open_dataset(d).resize_rows(e_keep);
  }
  for (const char* d : {"events/t_s", "events/pair", "events/mode", "events/became_collision"}) {
    f.open_dataset(d).resize_rows(r.events);
  }
  m.frame_opts = {1, 0};
  m.row_opts = {4096, 0};
  frames_ = r.frame + 1;
  f.flush();
}

RunWriter::~RunWriter() = default;

void RunWriter::write_frame(std::int64_t step, double t, const Vector& y, WorldDynamics& dynamics,
                            std::span<const double> stepper_state) {
  Impl& m = *impl_;
  const World& world = dynamics.world();
  const double radius = world.params().planet.radius_m;
  std::vector<double> q, w, ll, v;
  q.reserve(4 * m.n);
  for (int e = 0; e < m.n; ++e) {
    const Quat a = world.attitude(e, t, y);
    const Vec3 om = world.omega(e, t, y);
    for (int c = 0; c < 4; ++c) q.push_back(a.coeffs()[c]);
    for (int c = 0; c < 3; ++c) w.push_back(om[c]);
    const geom::LonLat p = geom::lonlat_from_unit(geom::centroid_unit(a));
    ll.push_back(geom::rad_to_deg(p.lon_rad));
    ll.push_back(geom::rad_to_deg(p.lat_rad));
    const Vec2 ven = velocity_en_from_omega(a, om, radius);
    v.push_back(ven.x());
    v.push_back(ven.y());
  }
  const std::int64_t step_v = step;
  m.ds("frames/t_s").append(std::span<const double>(&t, 1));
  m.ds("frames/step").append(std::span<const std::int64_t>(&step_v, 1));
  m.ds("frames/q_xyzw").append(std::span<const double>(q));
  m.ds("frames/omega_rad_s").append(std::span<const double>(w));
  m.ds("frames/lonlat_deg").append(std::span<const double>(ll));
  m.ds("frames/velocity_en_m_s").append(std::span<const double>(v));
  m.ds("frames/y").append(std::span<const double>(y.data(), static_cast<std::size_t>(y.size())));
  const double dmg = world.damage_loss_J();
  m.ds("frames/damage_loss_J").append(std::span<const double>(&dmg, 1));

  const std::vector<ContactRow> rows = dynamics.contact_rows(t, y);
  const auto start = static_cast<std::int64_t>(m.ds("contacts/bond").rows());
  m.ds("contacts/frame_start").append(std::span<const std::int64_t>(&start, 1));
  if (!rows.empty()) {
    std::vector<std::int64_t> pair;
    std::vector<std::uint8_t> bond;
    std::vector<double> cols[7];
    for (const ContactRow& r : rows) {
      pair.push_back(r.i);
      pair.push_back(r.j);
      bond.push_back(r.bond ? 1 : 0);
      const double vals[7] = {r.durability, r.overlap_offset_m2, r.overlap_area_m2, r.sigma_n_Pa,
                              r.sigma_s_Pa, r.normal_force_N,    r.energy_J};
      for (int c = 0; c < 7; ++c) cols[c].push_back(vals[c]);
    }
    m.ds("contacts/pair").append(std::span<const std::int64_t>(pair));
    m.ds("contacts/bond").append(std::span<const std::uint8_t>(bond));
    const char* names[7] = {"durability", "overlap_offset_m2", "overlap_area_m2", "sigma_n_Pa",
                            "sigma_s_Pa", "normal_force_N",    "energy_J"};
    for (int c = 0; c < 7; ++c) {
      m.ds(std::string("contacts/") + names[c]).append(std::span<const double>(cols[c]));
    }
  }

  // Restart data: bonds, collision memory, stepper state, event count.
  const auto bstart = static_cast<std::int64_t>(m.ds("restart/bond_durability").rows());
  m.ds("restart/bond_start").append(std::span<const std::int64_t>(&bstart, 1));
  if (!world.bonds().empty()) {
    std::vector<std::int64_t> ids;
    std::vector<double> dur;
    for (const BondContact& b : world.bonds()) {
      ids.insert(ids.end(), {b.i, b.j, b.side_i, b.side_j});
      dur.push_back(b.durability);
    }
    m.ds("restart/bonds").append(std::span<const std::int64_t>(ids));
    m.ds("restart/bond_durability").append(std::span<const double>(dur));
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
  const auto sstart = static_cast<std::int64_t>(m.ds("restart/stepper").rows());
  m.ds("restart/stepper_start").append(std::span<const std::int64_t>(&sstart, 1));
  if (!stepper_state.empty()) m.ds("restart/stepper").append(stepper_state);
  write_events(world);
  const auto ev = static_cast<std::int64_t>(events_written_);
  m.ds("restart/events").append(std::span<const std::int64_t>(&ev, 1));
  ++frames_;
  m.file.flush();
}

void RunWriter::write_energy(std::int64_t step, double t, const EnergySnapshot& e,
                             double residual_J) {
  Impl& m = *impl_;
  const auto one = [&](const char* name, double v) {
    m.ds(std::string("energy/") + name).append(std::span<const double>(&v, 1));
  };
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
  m.ds("energy/channels_J").append(std::span<const double>(e.channels_J));
}

void RunWriter::write_events(const World& world) {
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
  impl_->file.flush();
}

RestartPoint read_restart(const std::filesystem::path& path, std::int64_t frame) {
  const h5::File f = h5::File::open_read_only(path);
  if (!f.has_attribute("format") || f.read_attribute<std::string>("format") != kFormat) {
    throw InputError(path.string() + ": not a qusi run output (attribute 'format' is not '" +
                     kFormat + "')");
  }
  const std::size_t frames = f.open_dataset("frames/t_s").rows();
  if (frames == 0) throw InputError(path.string() + ": the output holds no frame to restart from");
  if (frame < 0) frame = static_cast<std::int64_t>(frames) - 1;
  if (frame >= static_cast<std::int64_t>(frames)) {
    throw InputError(path.string() + ": frame " + std::to_string(frame) + " does not exist (0 to " +
                     std::to_string(frames - 1) + ")");
  }
  const auto k = static_cast<std::size_t>(frame);
  RestartPoint r;
  r.frame = frame;
  r.t_s = f.open_dataset("frames/t_s").read_rows<double>(k, k + 1).values[0];
  r.step = f.open_dataset("frames/step").read_rows<std::int64_t>(k, k + 1).values[0];
  const auto y = f.open_dataset("frames/y").read_rows<double>(k, k + 1).values;
  r.y = Eigen::Map<const Vector>(y.data(), static_cast<Eigen::Index>(y.size()));
  r.damage_loss_J = f.open_dataset("frames/damage_loss_J").read_rows<double>(k, k + 1).values[0];
  r.events = static_cast<std::size_t>(
      f.open_dataset("restart/events").read_rows<std::int64_t>(k, k + 1).values[0]);
  {
    const h5::Dataset start = f.open_dataset("restart/bond_start");
    const std::size_t b0 = block_begin(start, k);
    const std::size_t b1 = block_end(start, k, f.open_dataset("restart/bond_durability").rows());
    const auto ids = f.open_dataset("restart/bonds").read_rows<std::int64_t>(b0, b1).values;
    const auto dur = f.open_dataset("restart/bond_durability").read_rows<double>(b0, b1).values;
    for (std::size_t n = 0; n < dur.size(); ++n) {
      BondContact b;
      b.i = static_cast<int>(ids[4 * n]);
      b.j = static_cast<int>(ids[4 * n + 1]);
      b.side_i = static_cast<int>(ids[4 * n + 2]);
      b.side_j = static_cast<int>(ids[4 * n + 3]);
      b.durability = dur[n];
      r.bonds.push_back(b);
    }
  }
  {
    const h5::Dataset start = f.open_dataset("restart/memory_start");
    const std::size_t m0 = block_begin(start, k);
    const std::size_t m1 = block_end(start, k, f.open_dataset("restart/memory_from_bond").rows());
    const auto pair = f.open_dataset("restart/memory_pair").read_rows<std::int64_t>(m0, m1).values;
    const auto st = f.open_dataset("restart/memory_state").read_rows<double>(m0, m1).values;
    const auto fb =
        f.open_dataset("restart/memory_from_bond").read_rows<std::uint8_t>(m0, m1).values;
    for (std::size_t n = 0; n < fb.size(); ++n) {
      CollisionContact c;
      c.i = static_cast<int>(pair[2 * n]);
      c.j = static_cast<int>(pair[2 * n + 1]);
      c.state = {st[2 * n], st[2 * n + 1]};
      c.has_memory = true;
      c.from_bond = fb[n] != 0;
      r.memory.push_back(c);
    }
  }
  {
    const h5::Dataset start = f.open_dataset("restart/stepper_start");
    const std::size_t s0 = block_begin(start, k);
    const std::size_t s1 = block_end(start, k, f.open_dataset("restart/stepper").rows());
    r.stepper_state = f.open_dataset("restart/stepper").read_rows<double>(s0, s1).values;
  }
  return r;
}

EnergySeries read_energy(const std::filesystem::path& path) {
  const h5::File f = h5::File::open_read_only(path);
  EnergySeries s;
  const char* names[] = {"t_s",      "kinetic_J", "bond_J",        "collision_J", "total_J",
                         "inputs_J", "losses_J",  "damage_loss_J", "residual_J"};
  std::vector<std::vector<double>> cols;
  for (const char* n : names) {
    s.columns.push_back(n);
    cols.push_back(f.read<double>(std::string("energy/") + n).values);
  }
  const auto ch = f.read<double>("energy/channels_J").values;
  for (int c = 0; c < kChannelCount; ++c) s.columns.push_back(to_string(static_cast<Channel>(c)));
  const std::size_t rows = cols[0].size();
  for (std::size_t r = 0; r < rows; ++r) {
    std::vector<double> row;
    for (const auto& c : cols) row.push_back(c[r]);
    for (int c = 0; c < kChannelCount; ++c) row.push_back(ch[r * kChannelCount + c]);
    s.rows.push_back(std::move(row));
  }
  return s;
}

}  // namespace qusi::model
