#include "core/model/world_dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

#include "contact/transition.hpp"
#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/contact_check.hpp"
#include "core/model/errors.hpp"
#include "core/model/parallel.hpp"

namespace qusi::model {

double EnergySnapshot::inputs_J() const noexcept {
  double s = 0.0;
  for (int c = 0; c < kChannelCount; ++c) {
    if (!is_loss(static_cast<Channel>(c))) s += channels_J[c];
  }
  return s;
}

double EnergySnapshot::losses_J() const noexcept {
  double s = damage_loss_J;
  for (int c = 0; c < kChannelCount; ++c) {
    if (is_loss(static_cast<Channel>(c))) s += channels_J[c];
  }
  return s;
}

namespace {

constexpr int ch(Channel c) {
  return static_cast<int>(c);
}

// Rows: local x and y axes; columns: east and north. Maps an east/north vector at the element's
// centroid into its local tangent components.
Eigen::Matrix2d en_to_local(const Mat3& m) {
  const Mat3 enu = geom::east_north_up(m.col(2));
  Eigen::Matrix2d a;
  a << m.col(0).dot(enu.col(0)), m.col(0).dot(enu.col(1)), m.col(1).dot(enu.col(0)),
      m.col(1).dot(enu.col(1));
  return a;
}

// Quadratic drag, eq 3 (density explicit): ρ C_d A |W − V| (W − V).
Vec2 drag_force(double density, double coefficient, double area, const Vec2& fluid, const Vec2& v) {
  const Vec2 rel = fluid - v;
  return density * coefficient * area * rel.norm() * rel;
}

// The contact groups: what a contact slot holds.
constexpr std::uint32_t kContactGroups = kElastic | kContactDissipation | kControl;

// Add a pair wrench to a slot: e_i's part directly, e_j's mapped by Rᵀ with the ξ normalisation
// (Sect. 4.3), each wrench mapped on its own, as the normalisation is not linear.
void add_wrench(const Mat3& r, const contact::PairWrench& w, Vec2& force_i, double& torque_i,
                Vec2& force_j, double& torque_j) {
  force_i += w.force1_N;
  torque_i += w.torque1_N_m;
  force_j += geom::xi_normalised(r.transpose() * Vec3(w.force2_N.x(), w.force2_N.y(), 0.0));
  torque_j += w.torque2_N_m;
}

}  // namespace

WorldDynamics::WorldDynamics(World& world) : world_(world) {
  const int n = world_.size();
  frames_.resize(n);
  inv_mass_.assign(n, 0.0);
  inv_spin_.assign(n, 0.0);
  for (int e = 0; e < n; ++e) {
    if (world_.motion(e) == Motion::free) {
      inv_mass_[e] = 1.0 / world_.body(e).mass_kg;
      inv_spin_[e] = 1.0 / world_.body(e).spin_inertia_kg_m2;
    }
    if (world_.motion(e) == Motion::prescribed) prescribed_.push_back(e);
    // 1/m + r²/I of an element for the stiffness estimate (0 for immovable ones), as in
    // World::max_stiffness_rate2: rotation adds compliance through the lever r ≈ bounding radius.
    const BodyData& bd = world_.body(e);
    compliance_.push_back(world_.motion(e) != Motion::free
                              ? 0.0
                              : 1.0 / bd.mass_kg + bd.bounding_radius_m * bd.bounding_radius_m /
                                                       bd.spin_inertia_kg_m2);
  }
  scratch_.resize(static_cast<std::size_t>(thread_count()));
  if (gyroscopic()) {
    axes_.reserve(world_.free_elements().size());
    for (const int e : world_.free_elements())
      axes_.push_back(geom::rigid_axes(world_.body(e).inertia));
  }
}

bool WorldDynamics::same_state(double t, const Vector& y, bool positions_only) const {
  const StateLayout l = layout();
  const Eigen::Index n = positions_only ? l.omega_offset() : l.aux_offset();
  if (!frames_valid_ || t != state_t_ || y.size() < n || state_.size() != l.aux_offset()) {
    return false;
  }
  // A world without free bodies has an empty state (no data pointer for memcmp).
  if (n == 0) return true;
  return std::memcmp(y.data(), state_.data(), static_cast<std::size_t>(n) * sizeof(double)) == 0;
}

void WorldDynamics::remember_state(double t, const Vector& y) {
  state_t_ = t;
  state_ = y.head(layout().aux_offset());
}

void WorldDynamics::ensure_frames(double t, const Vector& y) {
  if (same_state(t, y, false)) return;
  const double radius = world_.params().planet.radius_m;
  for_each_chunk(static_cast<std::size_t>(world_.size()),
                 [&](std::size_t, std::size_t b, std::size_t end) {
                   for (std::size_t k = b; k < end; ++k) {
                     const int e = static_cast<int>(k);
                     const Quat q = world_.attitude(e, t, y);
                     Frame& f = frames_[k];
                     f.m = q.toRotationMatrix();
                     f.omega = world_.omega(e, t, y);
                     f.centre = radius * f.m.col(2);
                   }
                 });
  remember_state(t, y);
  frames_valid_ = true;
  bond_slots_valid_ = collision_slots_valid_ = false;
}

void WorldDynamics::ensure_incidence() {
  const World& w = cworld();
  if (incidence_version_ == w.contacts_version()) return;
  const std::size_t nb = w.bonds().size();
  const std::size_t nc = w.collisions().size();
  const auto n = static_cast<std::size_t>(w.size());
  incident_begin_.assign(n + 1, 0);
  const auto ends = [&](std::size_t s) -> std::pair<int, int> {
    if (s < nb) return {w.bonds()[s].i, w.bonds()[s].j};
    const CollisionContact& c = w.collisions()[s - nb];
    return {c.i, c.j};
  };
  for (std::size_t s = 0; s < nb + nc; ++s) {
    const auto [i, j] = ends(s);
    ++incident_begin_[static_cast<std::size_t>(i) + 1];
    ++incident_begin_[static_cast<std::size_t>(j) + 1];
  }
  for (std::size_t e = 0; e < n; ++e) incident_begin_[e + 1] += incident_begin_[e];
  incident_.resize(incident_begin_[n]);
  std::vector<std::uint32_t> next(incident_begin_.begin(), incident_begin_.end() - 1);
  // Slots in increasing order, so each element's list is in slot order: bonds, then collisions.
  for (std::size_t s = 0; s < nb + nc; ++s) {
    const auto [i, j] = ends(s);
    incident_[next[static_cast<std::size_t>(i)]++] = static_cast<std::uint32_t>(2 * s);
    incident_[next[static_cast<std::size_t>(j)]++] = static_cast<std::uint32_t>(2 * s + 1);
  }
  slots_.resize(nb + nc);
  bond_chunks_.resize(chunk_count(nb));
  collision_chunks_.resize(chunk_count(nc));
  incidence_version_ = w.contacts_version();
}

WorldDynamics::PairFrame WorldDynamics::pair_frame(int i, int j) const {
  const double radius = world_.params().planet.radius_m;
  const Frame& fi = frames_[i];
  const Frame& fj = frames_[j];
  PairFrame pf;
  pf.r = fi.m.transpose() * fj.m;
  pf.b1.centroid_m = Vec2::Zero();
  pf.b1.velocity_m_s = radius * Vec2(fi.omega.y(), -fi.omega.x());
  pf.b1.spin_rad_s = fi.omega.z();
  pf.b1.inv_mass_per_kg = inv_mass_[i];
  pf.b1.inv_inertia_per_kg_m2 = inv_spin_[i];
  // e_j's centroid X and its velocity ω' × X in e_i's frame, then through the projection's
  // derivative d/dt (R X_xy / X_z).
  const Vec3 x = radius * pf.r.col(2);
  const Vec3 w = pf.r * fj.omega;
  const Vec3 xdot = w.cross(x);
  const double inv_z = 1.0 / x.z();
  pf.b2.centroid_m = radius * inv_z * x.head<2>();
  pf.b2.velocity_m_s = radius * inv_z * (xdot.head<2>() - inv_z * xdot.z() * x.head<2>());
  pf.b2.spin_rad_s = w.z();
  pf.b2.inv_mass_per_kg = inv_mass_[j];
  pf.b2.inv_inertia_per_kg_m2 = inv_spin_[j];
  return pf;
}

geom::PolygonView WorldDynamics::project_outline(const PairFrame& pf, int j, Scratch& s) const {
  const double radius = world_.params().planet.radius_m;
  const auto& v = world_.element(j).vertices_m;
  for (std::size_t k = 0; k < v.size(); ++k) s.outline[k] = project_into_plane(pf.r, radius, v[k]);
  return {s.outline.data(), v.size()};
}

contact::BondGeometry WorldDynamics::bond_geometry(const BondContact& b,
                                                   const PairFrame& pf) const {
  const double radius = world_.params().planet.radius_m;
  const auto& vi = world_.element(b.i).vertices_m;
  const auto& vj = world_.element(b.j).vertices_m;
  const int ni = static_cast<int>(vi.size());
  const int nj = static_cast<int>(vj.size());
  contact::BondGeometry g;
  g.a1 = vi[b.side_i];
  g.b1 = vi[(b.side_i + 1) % ni];
  g.a2 = project_into_plane(pf.r, radius, vj[b.side_j]);
  g.b2 = project_into_plane(pf.r, radius, vj[(b.side_j + 1) % nj]);
  g.body1 = pf.b1;
  g.body2 = pf.b2;
  return g;
}

bool WorldDynamics::in_reach(const CollisionContact& c) const {
  const double reach = world_.body(c.i).bounding_radius_m + world_.body(c.j).bounding_radius_m;
  return (frames_[c.i].centre - frames_[c.j].centre).squaredNorm() <= reach * reach;
}

contact::CollisionResult WorldDynamics::evaluate_collision(const CollisionContact& c,
                                                           const PairFrame& pf,
                                                           const contact::CollisionState& state,
                                                           Scratch& s) const {
  const geom::PolygonView outline = project_outline(pf, c.j, s);
  return contact::collision_force(
      c.spec, state, {world_.element(c.i).outline(), outline, pf.b1, pf.b2}, s.intersection);
}

void WorldDynamics::bond_slot(const BondContact& b, const PairFrame& pf,
                              const contact::BondResult& r, std::uint32_t groups, Slot& slot,
                              ContactChunk& chunk) const {
  slot = {};
  if (groups & kElastic) {
    add_wrench(pf.r, r.elastic, slot.force_i, slot.torque_i, slot.force_j, slot.torque_j);
  }
  if (groups & kContactDissipation) {
    add_wrench(pf.r, r.viscous, slot.force_i, slot.torque_i, slot.force_j, slot.torque_j);
    chunk.bond_viscous_W += r.viscous_power_W;
  }
  if (groups & kControl) {
    // Sect. 2.5: the control element is pushed towards its neighbour with the traction
    // σ_target + κ (σ_target − σ_n) over the bonded face; σ_n = σ_target is the equilibrium.
    // The traction is external: it acts on the control element alone (its reaction is on
    // whatever holds the boundary stress, outside the system), so its power F·V at the control
    // element (applied at the centroid: no torque) is work put into the system. Only a free
    // control element is pushed: a fixed or prescribed one does not respond.
    const auto pushed = [&](int e) {
      return world_.element(e).kind == ElementKind::control && world_.motion(e) == Motion::free;
    };
    const bool pi = pushed(b.i), pj = pushed(b.j);
    if (pi || pj) {
      const double radius = world_.params().planet.radius_m;
      // An element's centroid velocity in its own plane, V = R (Ω_y, −Ω_x) (DESIGN.md).
      const auto centroid_velocity = [&](int e) {
        const Vec3& w = frames_[e].omega;
        return Vec2(radius * w.y(), -radius * w.x());
      };
      const ControlParams& cp = world_.params().control;
      const double traction = cp.target_stress_Pa + cp.gain * (cp.target_stress_Pa - r.sigma_n_Pa);
      const Vec2 f = traction * b.width_m * b.thickness_m * r.normal;
      if (pi) {
        slot.force_i += f;
        chunk.control_traction_W += f.dot(centroid_velocity(b.i));
      }
      if (pj) {
        const Vec2 fj = geom::xi_normalised(pf.r.transpose() * Vec3(-f.x(), -f.y(), 0.0));
        slot.force_j += fj;
        chunk.control_traction_W += fj.dot(centroid_velocity(b.j));
      }
    }
  }
}

void WorldDynamics::collision_slot(const PairFrame& pf, const contact::CollisionResult& r,
                                   std::uint32_t groups, Slot& slot, ContactChunk& chunk) {
  slot = {};
  if (!r.overlap || r.contained) return;  // containment is reported by after_step
  if (groups & kElastic) {
    add_wrench(pf.r, r.elastic, slot.force_i, slot.torque_i, slot.force_j, slot.torque_j);
  }
  if (groups & kContactDissipation) {
    add_wrench(pf.r, r.friction, slot.force_i, slot.torque_i, slot.force_j, slot.torque_j);
    add_wrench(pf.r, r.viscous, slot.force_i, slot.torque_i, slot.force_j, slot.torque_j);
    chunk.friction_W += r.friction_power_W;
    chunk.collision_viscous_W += r.viscous_power_W;
  }
}

void WorldDynamics::evaluate_bonds(std::uint32_t groups) {
  const std::vector<BondContact>& bonds = cworld().bonds();
  for_each_chunk(bonds.size(), [&](std::size_t c, std::size_t begin, std::size_t end) {
    ContactChunk acc;
    for (std::size_t n = begin; n < end; ++n) {
      const BondContact& b = bonds[n];
      const PairFrame pf = pair_frame(b.i, b.j);
      const contact::BondResult r =
          contact::bond_force(cworld().bond_spec(b), bond_geometry(b, pf), b.durability);
      bond_slot(b, pf, r, groups, slots_[n], acc);
      acc.potential_J += r.energy_J;
    }
    bond_chunks_[c] = acc;
  });
  contact_evaluations_ += static_cast<std::int64_t>(bonds.size());
}

void WorldDynamics::evaluate_collisions(std::uint32_t groups) {
  const std::vector<CollisionContact>& cols = cworld().collisions();
  const std::size_t nb = cworld().bonds().size();
  if (scratch_.size() < static_cast<std::size_t>(thread_count())) {
    scratch_.resize(static_cast<std::size_t>(thread_count()));
  }
  for_each_chunk(cols.size(), [&](std::size_t c, std::size_t begin, std::size_t end) {
    Scratch& s = scratch_[static_cast<std::size_t>(thread_index())];
    ContactChunk acc;
    for (std::size_t n = begin; n < end; ++n) {
      const CollisionContact& cc = cols[n];
      Slot& slot = slots_[nb + n];
      if (!in_reach(cc)) {
        slot = {};
        continue;
      }
      const PairFrame pf = pair_frame(cc.i, cc.j);
      const contact::CollisionResult r = evaluate_collision(cc, pf, cc.state, s);
      collision_slot(pf, r, groups, slot, acc);
      acc.potential_J += r.energy_J;
    }
    collision_chunks_[c] = acc;
  });
  contact_evaluations_ += static_cast<std::int64_t>(cols.size());
}

void WorldDynamics::rhs(double t, const Vector& y, Vector& dydt, std::uint32_t groups) {
  const StateLayout l = layout();
  const ModelParams& p = world_.params();
  const double radius = p.planet.radius_m;
  dydt.setZero(l.size());
  ensure_frames(t, y);
  ensure_incidence();
  double* power = dydt.data() + l.aux_offset();

  const std::uint32_t contact_groups = groups & kContactGroups;
  if (contact_groups != 0) {
    const bool same =
        slot_groups_ == contact_groups && slots_version_ == cworld().contacts_version();
    if (!(same && bond_slots_valid_)) evaluate_bonds(contact_groups);
    if (!(same && collision_slots_valid_)) evaluate_collisions(contact_groups);
    bond_slots_valid_ = collision_slots_valid_ = true;
    slot_groups_ = contact_groups;
    slots_version_ = cworld().contacts_version();
    for (const ContactChunk& c : bond_chunks_) {
      power[ch(Channel::bond_viscous_loss)] += c.bond_viscous_W;
      power[ch(Channel::control_traction_work)] += c.control_traction_W;
    }
    for (const ContactChunk& c : collision_chunks_) {
      power[ch(Channel::friction_loss)] += c.friction_W;
      power[ch(Channel::collision_viscous_loss)] += c.collision_viscous_W;
    }
  }
  // The contact force and torque on element e: its slots, in slot order.
  const auto gather = [&](int e, Vec2& force, double& torque) {
    force = Vec2::Zero();
    torque = 0.0;
    if (contact_groups == 0) return;
    const auto first = incident_begin_[static_cast<std::size_t>(e)];
    const auto last = incident_begin_[static_cast<std::size_t>(e) + 1];
    for (auto k = first; k < last; ++k) {
      const std::uint32_t v = incident_[k];
      const Slot& s = slots_[v >> 1];
      if (v & 1u) {
        force += s.force_j;
        torque += s.torque_j;
      } else {
        force += s.force_i;
        torque += s.torque_i;
      }
    }
  };

  // Work done on the system by prescribed-motion elements: minus the power of the contact
  // forces acting on them (their kinetic energy is not part of the system).
  for (const int e : prescribed_) {
    Vec2 f;
    double n;
    gather(e, f, n);
    const Vec3& w = frames_[e].omega;
    const Vec2 v = radius * Vec2(w.y(), -w.x());
    power[ch(Channel::prescribed_work)] -= f.dot(v) + n * w.z();
  }

  const double omega_e = p.planet.rotation_rate_rad_s;
  const Forcing& forcing = world_.forcing();
  const std::vector<int>& free = world_.free_elements();
  // Per chunk of bodies: wind, ocean, slope and control-damping power.
  body_chunks_.resize(chunk_count(static_cast<std::size_t>(l.bodies)));
  for_each_chunk(static_cast<std::size_t>(l.bodies), [&](std::size_t chunk, std::size_t begin,
                                                         std::size_t end) {
    std::array<double, 4> acc{};
    for (std::size_t kk = begin; kk < end; ++kk) {
      const int k = static_cast<int>(kk);
      const int e = free[kk];
      const Frame& f = frames_[e];
      const BodyData& body = world_.body(e);
      const Vec3& w = f.omega;
      const Vec2 v = radius * Vec2(w.y(), -w.x());  // centroid velocity, local x/y
      Vec2 force;
      double torque;
      gather(e, force, torque);
      const Vec3 unit = f.m.col(2);
      if (groups & (kDrag | kSlope)) {
        const Eigen::Matrix2d a = en_to_local(f.m);
        if (groups & kDrag) {
          const Vec2 fw = drag_force(p.drag.air_density_kg_m3, p.drag.air_drag_coefficient,
                                     body.area_m2, a * forcing.wind.sample_en(unit, t), v);
          const Vec2 fo = drag_force(p.drag.water_density_kg_m3, p.drag.water_drag_coefficient,
                                     body.area_m2, a * forcing.ocean.sample_en(unit, t), v);
          force += fw + fo;
          acc[0] += fw.dot(v);
          acc[1] += fo.dot(v);
        }
        if (groups & kSlope) {
          const Vec2 fs =
              -body.mass_kg * p.planet.gravity_m_s2 * (a * forcing.slope.sample_en(unit, t));
          force += fs;  // eq 5
          acc[2] += fs.dot(v);
        }
      }
      if ((groups & kCoriolis) && p.coriolis) {
        // eq 4 with the physical sign (DESIGN.md item 1): F = −m f k̂ × V, f = 2 Ω_e sin φ.
        const double fcor = 2.0 * omega_e * unit.z();
        force += body.mass_kg * fcor * Vec2(v.y(), -v.x());
      }
      if ((groups & kControl) && world_.element(e).kind == ElementKind::control) {
        const double c = p.control.damping_rate_per_s;
        const Vec2 fd = -c * body.mass_kg * v;
        const double nd = -c * body.spin_inertia_kg_m2 * w.z();
        force += fd;
        torque += nd;
        acc[3] -= fd.dot(v) + nd * w.z();  // ≥ 0
      }
      Vec3 tau(-radius * force.y(), radius * force.x(), torque);
      if ((groups & kGyroscopic) && p.equations == Equations::rigid) {
        tau -= w.cross(body.inertia * w);
      }
      dydt.segment<3>(l.omega_offset() + 3 * k) = body.inertia_inv * tau;
      if (groups & kKinematics) {
        Quat q;
        q.coeffs() = y.segment<4>(l.q_offset() + 4 * k);
        dydt.segment<4>(l.q_offset() + 4 * k) = geom::attitude_rate(q, w).coeffs();  // eq 43
      }
    }
    body_chunks_[chunk] = acc;
  });
  for (const std::array<double, 4>& a : body_chunks_) {
    power[ch(Channel::wind_work)] += a[0];
    power[ch(Channel::ocean_work)] += a[1];
    power[ch(Channel::slope_work)] += a[2];
    power[ch(Channel::control_damping_loss)] += a[3];
  }
}

StepReport WorldDynamics::after_step(double t, Vector& y, double dt, bool normalise_quaternions) {
  const StateLayout l = layout();
  const ModelParams& p = world_.params();
  StepReport report;
  if (normalise_quaternions) {
    for_each_chunk(static_cast<std::size_t>(l.bodies),
                   [&](std::size_t, std::size_t b, std::size_t e) {
                     for (std::size_t k = b; k < e; ++k) {
                       y.segment<4>(4 * static_cast<Eigen::Index>(k)).normalize();  // eq 46
                     }
                   });
  }
  ensure_frames(t, y);
  ensure_incidence();
  // What the slots hold is settled at the end; until then they are neither old nor new.
  bond_slots_valid_ = collision_slots_valid_ = false;
  containment_ = {};
  health_ = {};
  if (scratch_.size() < static_cast<std::size_t>(thread_count())) {
    scratch_.resize(static_cast<std::size_t>(thread_count()));
  }
  // The stiffness estimate's 1/m + r²/I per element, kept since construction (compliance_).
  const auto compliance = [&](int e) { return compliance_[static_cast<std::size_t>(e)]; };
  const auto stiffness = [&](StepChunk& acc, double k, int i, int j) {
    const double w2 = k * (compliance(i) + compliance(j));
    if (w2 > acc.stiffness_rate2) {
      acc.stiffness_rate2 = w2;
      acc.stiffest_i = i;
      acc.stiffest_j = j;
    }
  };
  StepChunk total;
  const auto combine = [&](const StepChunk& c) {
    report.contacts_started += c.contacts_started;
    report.contacts_ended += c.contacts_ended;
    report.topology_changed = report.topology_changed || c.topology_changed;
    health_.touching += c.touching;
    if (c.contained > 0 && containment_.count == 0) {
      containment_.i = c.contained_i;
      containment_.j = c.contained_j;
    }
    containment_.count += c.contained;
    total.overlap_sum += c.overlap_sum;
    if (c.max_overlap_fraction > health_.max_overlap_fraction) {
      health_.max_overlap_fraction = c.max_overlap_fraction;
      health_.deepest_i = c.deepest_i;
      health_.deepest_j = c.deepest_j;
    }
    if (c.stiffness_rate2 > health_.stiffness_rate2) {
      health_.stiffness_rate2 = c.stiffness_rate2;
      health_.stiffest_i = c.stiffest_i;
      health_.stiffest_j = c.stiffest_j;
    }
    world_.add_damage_loss(c.damage_loss_J);
    total.bond_failed = total.bond_failed || c.bond_failed;
    contact_evaluations_ += c.evaluations;
  };

  // Collision contacts: containment, begin/end, post-failure weakening (eq 36). Each contact is
  // evaluated once here; its slot is what it exerts after the update (evaluated again only when
  // the update changed its state).
  std::vector<CollisionContact>& cols = world_.collisions();
  std::vector<BondContact>& bonds = world_.bonds();
  const std::size_t nb = bonds.size();
  const std::size_t nc = cols.size();
  step_chunks_.resize(std::max(
      {chunk_count(nb), chunk_count(nc), chunk_count(static_cast<std::size_t>(world_.size()))}));
  for_each_chunk(nc, [&](std::size_t chunk, std::size_t begin, std::size_t end) {
    Scratch& s = scratch_[static_cast<std::size_t>(thread_index())];
    StepChunk acc;
    ContactChunk power;
    acc.evaluations = static_cast<std::int64_t>(end - begin);
    for (std::size_t n = begin; n < end; ++n) {
      CollisionContact& c = cols[n];
      Slot& slot = slots_[nb + n];
      const bool reach = in_reach(c);
      PairFrame pf;
      contact::CollisionResult r;
      if (reach) {
        pf = pair_frame(c.i, c.j);
        r = evaluate_collision(c, pf, c.state, s);
      }
      bool changed = false;
      if (!r.overlap) {
        if (c.touching) ++acc.contacts_ended;
        c.touching = false;
        if (c.has_memory) {
          // "Damage is not retained ... once the two elements are no longer in contact"
          // (Sect. 3.2).
          c.state = {};
          c.has_memory = c.from_bond = false;
          acc.topology_changed = true;
          changed = true;
        }
      } else {
        if (!c.touching) ++acc.contacts_started;
        c.touching = true;
        ++acc.touching;
        const double fraction =
            r.area_m2 / std::min(world_.body(c.i).area_m2, world_.body(c.j).area_m2);
        acc.overlap_sum += fraction;
        if (fraction > acc.max_overlap_fraction) {
          acc.max_overlap_fraction = fraction;
          acc.deepest_i = c.i;
          acc.deepest_j = c.j;
        }
        const double excess = r.area_m2 - c.state.overlap_offset_m2;
        if (excess > 0.0) {
          stiffness(acc,
                    c.state.durability * c.spec.k_N_m2 * r.chord_length_m * r.chord_length_m /
                        c.spec.mean_side_m,
                    c.i, c.j);
        }
        if (r.contained) {
          if (acc.contained++ == 0) {
            acc.contained_i = c.i;
            acc.contained_j = c.j;
          }
        } else {
          const bool coast = world_.element(c.i).kind == ElementKind::coast ||
                             world_.element(c.j).kind == ElementKind::coast;
          const contact::Strength& st = coast ? p.coast.strength : p.bond.strength;
          const contact::WeakeningStep w = contact::advance_collision_durability(
              c.state.durability, r.sigma_n_Pa, st.compressive_Pa, st.tensile_Pa,
              st.failure_rate_per_s, p.collision.weakening, dt);
          if (w.durability != c.state.durability || w.reset_offset) {
            c.state.durability = w.durability;
            if (w.reset_offset) c.state.overlap_offset_m2 = r.area_m2;  // Sect. 3.4 residual
            acc.damage_loss_J += r.energy_J - contact::collision_energy(c.spec, c.state, r.area_m2);
            c.has_memory = true;
            acc.topology_changed = true;
            changed = true;
          }
        }
      }
      if (!reach) {
        slot = {};
        continue;
      }
      if (changed) {
        r = evaluate_collision(c, pf, c.state, s);
        ++acc.evaluations;
      }
      collision_slot(pf, r, kContactGroups, slot, power);
      power.potential_J += r.energy_J;
    }
    collision_chunks_[chunk] = power;
    step_chunks_[chunk] = acc;
  });
  for (std::size_t c = 0; c < chunk_count(nc); ++c) combine(step_chunks_[c]);
  // Most touching dissipative collision contacts on one free element (ContactHealth).
  {
    const auto chunks = chunk_count(static_cast<std::size_t>(world_.size()));
    for_each_chunk(static_cast<std::size_t>(world_.size()),
                   [&](std::size_t chunk, std::size_t begin, std::size_t end) {
                     int most = 0;
                     for (std::size_t e = begin; e < end; ++e) {
                       if (world_.motion(static_cast<int>(e)) != Motion::free) continue;
                       int count = 0;
                       for (auto k = incident_begin_[e]; k < incident_begin_[e + 1]; ++k) {
                         const std::size_t slot = incident_[k] >> 1;
                         if (slot < nb) continue;
                         const CollisionContact& c = cols[slot - nb];
                         if (c.touching && (c.spec.friction_coefficient > 0.0 ||
                                            c.spec.viscous_coefficient > 0.0)) {
                           ++count;
                         }
                       }
                       most = std::max(most, count);
                     }
                     step_chunks_[chunk].max_dissipative = most;
                   });
    for (std::size_t c = 0; c < chunks; ++c) {
      health_.max_dissipative_contacts =
          std::max(health_.max_dissipative_contacts, step_chunks_[c].max_dissipative);
    }
  }

  // Bonds: durability (eq 27) and failure, with the bond -> collision transition (eq 32-35).
  // Each bond is evaluated once here; a failure is settled afterwards, in bond order.
  bond_failed_.resize(nb);
  for_each_chunk(nb, [&](std::size_t chunk, std::size_t begin, std::size_t end) {
    StepChunk acc;
    ContactChunk power;
    acc.evaluations = static_cast<std::int64_t>(end - begin);
    for (std::size_t n = begin; n < end; ++n) {
      BondContact& b = bonds[n];
      bond_failed_[n] = 0;
      stiffness(acc, bond_rate_stiffness_N_m(cworld().bond_spec(b)) * b.durability, b.i, b.j);
      const PairFrame pf = pair_frame(b.i, b.j);
      const contact::BondGeometry g = bond_geometry(b, pf);
      contact::BondResult r = contact::bond_force(cworld().bond_spec(b), g, b.durability);
      if (!b.permanent) {
        const contact::DurabilityStep d = contact::advance_durability(
            b.durability, r.sigma_n_Pa, r.sigma_s_Pa, world_.strength(b), dt);
        if (d.failed) {
          bond_failed_[n] = 1;
          acc.bond_failed = true;
          slots_[n] = {};
          continue;
        }
        if (d.durability != b.durability) {
          // eq 28: W_b scales with D_b at fixed geometry; the difference is released.
          acc.damage_loss_J += r.energy_J * (1.0 - d.durability / b.durability);
          b.durability = d.durability;
          r = contact::bond_force(cworld().bond_spec(b), g, b.durability);
          ++acc.evaluations;
        }
      }
      bond_slot(b, pf, r, kContactGroups, slots_[n], power);
      power.potential_J += r.energy_J;
    }
    bond_chunks_[chunk] = power;
    step_chunks_[chunk] = acc;
  });
  for (std::size_t c = 0; c < chunk_count(nb); ++c) combine(step_chunks_[c]);
  if (health_.touching > 0) health_.mean_overlap_fraction = total.overlap_sum / health_.touching;

  // Failed bonds, in bond order: the collision geometry at this instant decides what replaces
  // the bond. A failed bond's pair becomes a collision candidate at once, whatever the failure
  // mode and whether or not the two overlap now: a pair that separates in tension and meets
  // again later must collide (the candidate refresh alone would miss it until the skin is used
  // up).
  struct Pending {
    int i, j;
    contact::CollisionState state;
    bool overlapping;
  };
  std::vector<Pending> pending;
  if (total.bond_failed) {
    Scratch& s = scratch_[0];
    std::size_t kept = 0;
    for (std::size_t n = 0; n < nb; ++n) {
      const BondContact& b = bonds[n];
      if (!bond_failed_[n]) {
        bonds[kept++] = b;
        continue;
      }
      const PairFrame pf = pair_frame(b.i, b.j);
      const contact::BondResult r =
          contact::bond_force(cworld().bond_spec(b), bond_geometry(b, pf), b.durability);
      const contact::DurabilityStep d = contact::advance_durability(
          b.durability, r.sigma_n_Pa, r.sigma_s_Pa, world_.strength(b), dt);
      const geom::PolygonView outline = project_outline(pf, b.j, s);
      const contact::CollisionSpec cspec = world_.collision_spec(b.i, b.j);
      const contact::CollisionResult cr = contact::collision_force(
          cspec, {}, {world_.element(b.i).outline(), outline, pf.b1, pf.b2}, s.intersection);
      double w_after = 0.0;
      bool became_collision = false;
      if (cr.overlap && !cr.contained) {
        contact::CollisionState state{1.0, cr.area_m2};  // force-free start unless matched
        if (contact::becomes_collision(d.mode)) {
          contact::TransitionInput in;
          in.bond_normal_force_N = r.normal_force_N;
          in.bond_normal_energy_J = r.normal_energy_J;
          in.overlap_area_m2 = cr.area_m2;
          in.normal_chord_m = -cr.area_gradient.dot(r.normal);
          in.k_N_m2 = cspec.k_N_m2;
          in.mean_side_m = cspec.mean_side_m;
          const contact::TransitionResult tr = contact::bond_to_collision(in, p.bond.transition);
          state = tr.state;
          became_collision = tr.matched;
        }
        w_after = contact::collision_energy(cspec, state, cr.area_m2);
        pending.push_back({b.i, b.j, state, true});
      } else {
        pending.push_back({b.i, b.j, {}, false});
      }
      world_.add_damage_loss(r.energy_J - w_after);
      world_.events().push_back({t, b.i, b.j, d.mode, became_collision});
      ++report.bonds_failed;
      report.topology_changed = true;
    }
    bonds.resize(kept);
  }

  bool collisions_changed = false;
  if (world_.candidates_stale(t, y)) {
    world_.refresh_candidates(t, y);
    collisions_changed = true;
  }
  for (const Pending& pd : pending) {
    CollisionContact& c = world_.ensure_candidate(pd.i, pd.j);
    // An overlapping pair starts with the transition's memory (eq 32-35); a separated one starts
    // fresh, D_c = 1 and A_o = 0, as any pair that meets for the first time.
    c.state = pd.state;
    c.has_memory = pd.overlapping;
    c.from_bond = pd.overlapping;
    c.touching = pd.overlapping;
    collisions_changed = true;
  }
  // The slots now hold what the updated contacts exert at (t, y), unless a list changed shape
  // (a bond failed, candidates were refreshed or inserted): then its slots are stale and the
  // next evaluation rebuilds them, and the per-element lists with them.
  const bool shape_changed = total.bond_failed || collisions_changed;
  bond_slots_valid_ = !shape_changed;
  collision_slots_valid_ = !shape_changed;
  slot_groups_ = kContactGroups;
  slots_version_ = cworld().contacts_version();
  if (!shape_changed) incidence_version_ = slots_version_;
  // Containment stops the run only now, with the whole discrete part done: the world and y are
  // then the consistent state of this step, which the stop frame saves (integrators::integrate
  // counts the step). Stopping in the middle left the collisions updated and the bonds not.
  if (containment_.count > 0 && p.collision.containment == ContainmentPolicy::stop) {
    std::ostringstream msg;
    msg << "at t = " << t << " s element " << containment_.j << " and element " << containment_.i
        << " overlap with one outline entirely inside the other (" << containment_.count
        << " such pair(s)): the collision potential is flat there, so no force can separate "
           "them. Reduce dt or raise the contact stiffness, or set collision.containment = "
           "\"warn\".";
    throw RunFault(msg.str());
  }
  return report;
}

std::optional<std::string> WorldDynamics::state_fault(const Vector& y) const {
  const StateLayout l = layout();
  const auto& free = world_.free_elements();
  for (int k = 0; k < l.bodies; ++k) {
    const auto q = y.segment<4>(l.q_offset() + 4 * k);
    const auto w = y.segment<3>(l.omega_offset() + 3 * k);
    // The message stream only on a fault: constructing one per body and step cost 9 % of a run.
    if (!q.allFinite() || !w.allFinite()) {
      std::ostringstream msg;
      msg << "element " << free[k] << " has a non-finite attitude or angular velocity";
      return msg.str();
    }
    // A unit quaternion places the element on the sphere; steppers keep |q| = 1 to rounding or
    // to their truncation error (far below 1e-6 at any usable step).
    if (std::abs(q.norm() - 1.0) > 1e-6) {
      std::ostringstream msg;
      msg << "element " << free[k] << " left the sphere (|q| = " << q.norm() << ")";
      return msg.str();
    }
  }
  for (int c = 0; c < kChannelCount; ++c) {
    if (!std::isfinite(y[l.aux_offset() + c])) {
      return std::string("energy channel ") + to_string(static_cast<Channel>(c)) + " is not finite";
    }
  }
  return std::nullopt;
}

EnergySnapshot WorldDynamics::energies(double t, const Vector& y) {
  const StateLayout l = layout();
  EnergySnapshot s;
  for (int k = 0; k < l.bodies; ++k) {
    const int e = world_.free_elements()[k];
    const Vec3 w = y.segment<3>(l.omega_offset() + 3 * k);
    s.kinetic_J += 0.5 * w.dot(world_.body(e).inertia * w);
  }
  // The potential energy depends on the positions alone: the slots' chunks have it when they
  // belong to these positions (after_step's, for the energy rows of a run: both the state as
  // stepped and the synchronised one, whose Ω alone differs).
  const bool held = same_state(t, y, true) && bond_slots_valid_ && collision_slots_valid_ &&
                    slots_version_ == cworld().contacts_version();
  if (!held) {
    ensure_frames(t, y);
    ensure_incidence();
    evaluate_bonds(kElastic);
    evaluate_collisions(kElastic);
    bond_slots_valid_ = collision_slots_valid_ = true;
    slot_groups_ = kElastic;
    slots_version_ = cworld().contacts_version();
  }
  for (const ContactChunk& c : bond_chunks_) s.bond_J += c.potential_J;
  for (const ContactChunk& c : collision_chunks_) s.collision_J += c.potential_J;
  for (int c = 0; c < kChannelCount; ++c) s.channels_J[c] = y[l.aux_offset() + c];
  s.damage_loss_J = world_.damage_loss_J();
  return s;
}

void WorldDynamics::visit_contact_rows(
    double t, const Vector& y, std::size_t block_rows,
    const std::function<void(std::span<const ContactRow>)>& visit) {
  std::vector<ContactRow> block;
  block.reserve(std::max<std::size_t>(block_rows, 1));
  const auto add = [&](const ContactRow& row) {
    block.push_back(row);
    if (block.size() >= block_rows) {
      visit(std::span<const ContactRow>(block));
      block.clear();
    }
  };
  ensure_frames(t, y);
  Scratch& scratch = scratch_[0];
  for (const BondContact& b : cworld().bonds()) {
    const PairFrame pf = pair_frame(b.i, b.j);
    const auto r = contact::bond_force(cworld().bond_spec(b), bond_geometry(b, pf), b.durability);
    add({b.i, b.j, true, b.durability, 0.0, 0.0, r.sigma_n_Pa, r.sigma_s_Pa, r.normal_force_N,
         r.energy_J});
  }
  for (const CollisionContact& c : cworld().collisions()) {
    if (!in_reach(c) && !c.has_memory) continue;
    const PairFrame pf = pair_frame(c.i, c.j);
    const auto r = evaluate_collision(c, pf, c.state, scratch);
    if (!r.overlap && !c.has_memory) continue;
    add({c.i, c.j, false, c.state.durability, c.state.overlap_offset_m2, r.area_m2, r.sigma_n_Pa,
         0.0, r.normal_force_N, r.energy_J});
  }
  if (!block.empty()) visit(std::span<const ContactRow>(block));
}

std::vector<ContactRow> WorldDynamics::contact_rows(double t, const Vector& y) {
  std::vector<ContactRow> rows;
  visit_contact_rows(t, y, std::size_t{1} << 12, [&](std::span<const ContactRow> block) {
    rows.insert(rows.end(), block.begin(), block.end());
  });
  return rows;
}

}  // namespace qusi::model
