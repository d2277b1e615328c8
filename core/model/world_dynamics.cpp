#include "core/model/world_dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "contact/transition.hpp"
#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/contact_check.hpp"
#include "core/model/errors.hpp"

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

}  // namespace

WorldDynamics::WorldDynamics(World& world) : world_(world) {
  const int n = world_.size();
  frames_.resize(n);
  force_.resize(n);
  torque_.resize(n);
  outline_.reserve(geom::kMaxElementVertices);
}

void WorldDynamics::compute_frames(double t, const Vector& y) {
  const double radius = world_.params().planet.radius_m;
  for (int e = 0; e < world_.size(); ++e) {
    const Quat q = world_.attitude(e, t, y);
    Frame& f = frames_[e];
    f.m = q.toRotationMatrix();
    f.omega = world_.omega(e, t, y);
    f.centre = radius * f.m.col(2);
  }
}

WorldDynamics::PairFrame WorldDynamics::pair_frame(int i, int j) const {
  const double radius = world_.params().planet.radius_m;
  const Frame& fi = frames_[i];
  const Frame& fj = frames_[j];
  PairFrame pf;
  pf.r = fi.m.transpose() * fj.m;
  const auto inv_m = [&](int e) {
    return world_.motion(e) == Motion::free ? 1.0 / world_.body(e).mass_kg : 0.0;
  };
  const auto inv_i = [&](int e) {
    return world_.motion(e) == Motion::free ? 1.0 / world_.body(e).spin_inertia_kg_m2 : 0.0;
  };
  pf.b1.centroid_m = Vec2::Zero();
  pf.b1.velocity_m_s = radius * Vec2(fi.omega.y(), -fi.omega.x());
  pf.b1.spin_rad_s = fi.omega.z();
  pf.b1.inv_mass_per_kg = inv_m(i);
  pf.b1.inv_inertia_per_kg_m2 = inv_i(i);
  // e_j's centroid X and its velocity ω' × X in e_i's frame, then through the projection's
  // derivative d/dt (R X_xy / X_z).
  const Vec3 x = radius * pf.r.col(2);
  const Vec3 w = pf.r * fj.omega;
  const Vec3 xdot = w.cross(x);
  const double inv_z = 1.0 / x.z();
  pf.b2.centroid_m = radius * inv_z * x.head<2>();
  pf.b2.velocity_m_s = radius * inv_z * (xdot.head<2>() - inv_z * xdot.z() * x.head<2>());
  pf.b2.spin_rad_s = w.z();
  pf.b2.inv_mass_per_kg = inv_m(j);
  pf.b2.inv_inertia_per_kg_m2 = inv_i(j);
  return pf;
}

Vec2 WorldDynamics::project(const PairFrame& pf, const Vec2& local_j) const {
  return project_into_plane(pf.r, world_.params().planet.radius_m, local_j);
}

void WorldDynamics::project_outline(const PairFrame& pf, int j, std::vector<Vec2>& out) const {
  const auto& v = world_.element(j).vertices_m;
  out.resize(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) out[k] = project(pf, v[k]);
}

contact::BondGeometry WorldDynamics::bond_geometry(const BondContact& b,
                                                   const PairFrame& pf) const {
  const auto& vi = world_.element(b.i).vertices_m;
  const auto& vj = world_.element(b.j).vertices_m;
  const int ni = static_cast<int>(vi.size());
  const int nj = static_cast<int>(vj.size());
  contact::BondGeometry g;
  g.a1 = vi[b.side_i];
  g.b1 = vi[(b.side_i + 1) % ni];
  g.a2 = project(pf, vj[b.side_j]);
  g.b2 = project(pf, vj[(b.side_j + 1) % nj]);
  g.body1 = pf.b1;
  g.body2 = pf.b2;
  return g;
}

void WorldDynamics::scatter(int i, int j, const PairFrame& pf, const contact::PairWrench& w) {
  force_[i] += w.force1_N;
  torque_[i] += w.torque1_N_m;
  const Vec3 f3 = pf.r.transpose() * Vec3(w.force2_N.x(), w.force2_N.y(), 0.0);
  force_[j] += geom::xi_normalised(f3);  // Sect. 4.3
  torque_[j] += w.torque2_N_m;
}

void WorldDynamics::rhs(double t, const Vector& y, Vector& dydt, std::uint32_t groups) {
  const StateLayout l = layout();
  const ModelParams& p = world_.params();
  const double radius = p.planet.radius_m;
  dydt.setZero(l.size());
  compute_frames(t, y);
  std::fill(force_.begin(), force_.end(), Vec2::Zero());
  std::fill(torque_.begin(), torque_.end(), 0.0);
  double* power = dydt.data() + l.aux_offset();

  const bool elastic = groups & kElastic;
  const bool dissipation = groups & kContactDissipation;
  const bool control = groups & kControl;
  // An element's centroid velocity in its own plane, V = R (Ω_y, −Ω_x) (DESIGN.md conventions).
  const auto centroid_velocity = [&](int e) {
    const Vec3& w = frames_[e].omega;
    return Vec2(radius * w.y(), -radius * w.x());
  };

  if (elastic || dissipation || control) {
    for (const BondContact& b : world_.bonds()) {
      const PairFrame pf = pair_frame(b.i, b.j);
      const contact::BondResult r = contact::bond_force(b.spec, bond_geometry(b, pf), b.durability);
      if (elastic) scatter(b.i, b.j, pf, r.elastic);
      if (dissipation) {
        scatter(b.i, b.j, pf, r.viscous);
        power[ch(Channel::bond_viscous_loss)] += r.viscous_power_W;
      }
      if (control) {
        // Sect. 2.5: the control element is pushed towards its neighbour with the traction
        // σ_target + κ (σ_target − σ_n) over the bonded face; σ_n = σ_target is the equilibrium.
        // The traction is external: it acts on the control element alone (its reaction is on
        // whatever holds the boundary stress, outside the system), so its power F·V at the
        // control element (applied at the centroid: no torque) is work put into the system.
        // Only a free control element is pushed: a fixed or prescribed one does not respond.
        const ControlParams& cp = p.control;
        const double traction =
            cp.target_stress_Pa + cp.gain * (cp.target_stress_Pa - r.sigma_n_Pa);
        const Vec2 f = traction * b.spec.width_m * b.spec.thickness_m * r.normal;
        const auto pushed = [&](int e) {
          return world_.element(e).kind == ElementKind::control && world_.motion(e) == Motion::free;
        };
        if (pushed(b.i)) {
          force_[b.i] += f;
          power[ch(Channel::control_traction_work)] += f.dot(centroid_velocity(b.i));
        }
        if (pushed(b.j)) {
          const Vec2 fj = geom::xi_normalised(pf.r.transpose() * Vec3(-f.x(), -f.y(), 0.0));
          force_[b.j] += fj;
          power[ch(Channel::control_traction_work)] += fj.dot(centroid_velocity(b.j));
        }
      }
    }
  }
  if (elastic || dissipation) {
    for (CollisionContact& c : world_.collisions()) {
      const Frame& fi = frames_[c.i];
      const Frame& fj = frames_[c.j];
      const double reach = world_.body(c.i).bounding_radius_m + world_.body(c.j).bounding_radius_m;
      if ((fi.centre - fj.centre).squaredNorm() > reach * reach) continue;
      const PairFrame pf = pair_frame(c.i, c.j);
      project_outline(pf, c.j, outline_);
      const contact::CollisionInput in{world_.element(c.i).outline(), outline_, pf.b1, pf.b2};
      const contact::CollisionResult r = contact::collision_force(c.spec, c.state, in, scratch_);
      if (!r.overlap || r.contained) continue;  // containment is reported by after_step
      if (elastic) scatter(c.i, c.j, pf, r.elastic);
      if (dissipation) {
        scatter(c.i, c.j, pf, r.friction);
        scatter(c.i, c.j, pf, r.viscous);
        power[ch(Channel::friction_loss)] += r.friction_power_W;
        power[ch(Channel::collision_viscous_loss)] += r.viscous_power_W;
      }
    }
  }

  // Work done on the system by prescribed-motion elements: minus the power of the contact
  // forces acting on them (their kinetic energy is not part of the system).
  for (int e = 0; e < world_.size(); ++e) {
    if (world_.motion(e) != Motion::prescribed) continue;
    const Vec3& w = frames_[e].omega;
    const Vec2 v = radius * Vec2(w.y(), -w.x());
    power[ch(Channel::prescribed_work)] -= force_[e].dot(v) + torque_[e] * w.z();
  }

  const double omega_e = p.planet.rotation_rate_rad_s;
  const Forcing& forcing = world_.forcing();
  const std::vector<int>& free = world_.free_elements();
  for (int k = 0; k < l.bodies; ++k) {
    const int e = free[k];
    const Frame& f = frames_[e];
    const BodyData& body = world_.body(e);
    const Vec3& w = f.omega;
    const Vec2 v = radius * Vec2(w.y(), -w.x());  // centroid velocity, local x/y
    Vec2 force = force_[e];
    double torque = torque_[e];
    const Vec3 unit = f.m.col(2);
    if (groups & (kDrag | kSlope)) {
      const Eigen::Matrix2d a = en_to_local(f.m);
      if (groups & kDrag) {
        const Vec2 fw = drag_force(p.drag.air_density_kg_m3, p.drag.air_drag_coefficient,
                                   body.area_m2, a * forcing.wind.sample_en(unit, t), v);
        const Vec2 fo = drag_force(p.drag.water_density_kg_m3, p.drag.water_drag_coefficient,
                                   body.area_m2, a * forcing.ocean.sample_en(unit, t), v);
        force += fw + fo;
        power[ch(Channel::wind_work)] += fw.dot(v);
        power[ch(Channel::ocean_work)] += fo.dot(v);
      }
      if (groups & kSlope) {
        const Vec2 fs =
            -body.mass_kg * p.planet.gravity_m_s2 * (a * forcing.slope.sample_en(unit, t));
        force += fs;  // eq 5
        power[ch(Channel::slope_work)] += fs.dot(v);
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
      power[ch(Channel::control_damping_loss)] -= fd.dot(v) + nd * w.z();  // ≥ 0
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
}

StepReport WorldDynamics::after_step(double t, Vector& y, double dt, bool normalise_quaternions) {
  const StateLayout l = layout();
  const ModelParams& p = world_.params();
  StepReport report;
  if (normalise_quaternions) {
    for (int k = 0; k < l.bodies; ++k) y.segment<4>(4 * k).normalize();  // eq 46
  }
  compute_frames(t, y);
  containment_ = {};
  health_ = {};
  dissipative_count_.assign(world_.size(), 0);
  double overlap_sum = 0.0;
  // 1/m + r²/I of an element for the stiffness estimate (0 for immovable ones), as in
  // World::max_stiffness_rate2: rotation adds compliance through the lever r ≈ bounding radius.
  const auto compliance = [&](int e) {
    if (world_.motion(e) != Motion::free) return 0.0;
    const BodyData& b = world_.body(e);
    return 1.0 / b.mass_kg + b.bounding_radius_m * b.bounding_radius_m / b.spin_inertia_kg_m2;
  };
  const auto stiffness = [&](double k, int i, int j) {
    const double w2 = k * (compliance(i) + compliance(j));
    if (w2 > health_.stiffness_rate2) {
      health_.stiffness_rate2 = w2;
      health_.stiffest_i = i;
      health_.stiffest_j = j;
    }
  };

  // Collision contacts: containment, begin/end, post-failure weakening (eq 36).
  for (CollisionContact& c : world_.collisions()) {
    const double reach = world_.body(c.i).bounding_radius_m + world_.body(c.j).bounding_radius_m;
    contact::CollisionResult r;
    if ((frames_[c.i].centre - frames_[c.j].centre).squaredNorm() <= reach * reach) {
      const PairFrame pf = pair_frame(c.i, c.j);
      project_outline(pf, c.j, outline_);
      r = contact::collision_force(
          c.spec, c.state, {world_.element(c.i).outline(), outline_, pf.b1, pf.b2}, scratch_);
    }
    if (!r.overlap) {
      if (c.touching) ++report.contacts_ended;
      c.touching = false;
      if (c.has_memory) {
        // "Damage is not retained ... once the two elements are no longer in contact" (Sect. 3.2).
        c.state = {};
        c.has_memory = c.from_bond = false;
        report.topology_changed = true;
      }
      continue;
    }
    if (!c.touching) ++report.contacts_started;
    c.touching = true;
    ++health_.touching;
    {
      const double fraction =
          r.area_m2 / std::min(world_.body(c.i).area_m2, world_.body(c.j).area_m2);
      overlap_sum += fraction;
      if (fraction > health_.max_overlap_fraction) {
        health_.max_overlap_fraction = fraction;
        health_.deepest_i = c.i;
        health_.deepest_j = c.j;
      }
      if (c.spec.friction_coefficient > 0.0 || c.spec.viscous_coefficient > 0.0) {
        ++dissipative_count_[c.i];
        ++dissipative_count_[c.j];
      }
      const double excess = r.area_m2 - c.state.overlap_offset_m2;
      if (excess > 0.0) {
        stiffness(c.state.durability * c.spec.k_N_m2 * r.chord_length_m * r.chord_length_m /
                      c.spec.mean_side_m,
                  c.i, c.j);
      }
    }
    if (r.contained) {
      if (containment_.count++ == 0) {
        containment_.i = c.i;
        containment_.j = c.j;
      }
      continue;
    }
    const bool coast = world_.element(c.i).kind == ElementKind::coast ||
                       world_.element(c.j).kind == ElementKind::coast;
    const contact::Strength& s = coast ? p.coast.strength : p.bond.strength;
    const contact::WeakeningStep w = contact::advance_collision_durability(
        c.state.durability, r.sigma_n_Pa, s.compressive_Pa, s.tensile_Pa, s.failure_rate_per_s,
        p.collision.weakening, dt);
    if (w.durability != c.state.durability || w.reset_offset) {
      c.state.durability = w.durability;
      if (w.reset_offset) c.state.overlap_offset_m2 = r.area_m2;  // Sect. 3.4 residual regime
      world_.add_damage_loss(r.energy_J - contact::collision_energy(c.spec, c.state, r.area_m2));
      c.has_memory = true;
      report.topology_changed = true;
    }
  }
  if (containment_.count > 0 && p.collision.containment == ContainmentPolicy::stop) {
    std::ostringstream msg;
    msg << "at t = " << t << " s element " << containment_.j << " and element " << containment_.i
        << " overlap with one outline entirely inside the other (" << containment_.count
        << " such pair(s)): the collision potential is flat there, so no force can separate "
           "them. Reduce dt or raise the contact stiffness, or set collision.containment = "
           "\"warn\".";
    throw RunFault(msg.str());
  }

  // Bonds: durability (eq 27) and failure, with the bond -> collision transition (eq 32-35).
  // A failed bond's pair becomes a collision candidate at once, whatever the failure mode and
  // whether or not the two overlap now: a pair that separates in tension and meets again later
  // must collide (the candidate refresh alone would miss it until the skin is used up).
  struct Pending {
    int i, j;
    contact::CollisionState state;
    bool overlapping;
  };
  std::vector<Pending> pending;
  std::vector<BondContact>& bonds = world_.bonds();
  std::size_t kept = 0;
  for (std::size_t n = 0; n < bonds.size(); ++n) {
    BondContact& b = bonds[n];
    stiffness(std::max(b.spec.k_normal_N_m2, b.spec.k_shear_N_m2) * b.durability * b.spec.width_m,
              b.i, b.j);
    if (b.permanent) {
      bonds[kept++] = b;
      continue;
    }
    const PairFrame pf = pair_frame(b.i, b.j);
    const contact::BondResult r = contact::bond_force(b.spec, bond_geometry(b, pf), b.durability);
    const contact::DurabilityStep d =
        contact::advance_durability(b.durability, r.sigma_n_Pa, r.sigma_s_Pa, b.strength, dt);
    if (!d.failed) {
      if (d.durability != b.durability) {
        // eq 28: W_b scales with D_b at fixed geometry; the difference is released.
        world_.add_damage_loss(r.energy_J * (1.0 - d.durability / b.durability));
        b.durability = d.durability;
      }
      bonds[kept++] = b;
      continue;
    }
    // Failed: the collision geometry at this instant decides what replaces the bond.
    project_outline(pf, b.j, outline_);
    const contact::CollisionSpec cspec = world_.collision_spec(b.i, b.j);
    const contact::CollisionResult cr = contact::collision_force(
        cspec, {}, {world_.element(b.i).outline(), outline_, pf.b1, pf.b2}, scratch_);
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
  for (int e = 0; e < world_.size(); ++e) {
    if (world_.motion(e) == Motion::free) {
      health_.max_dissipative_contacts =
          std::max(health_.max_dissipative_contacts, dissipative_count_[e]);
    }
  }
  if (health_.touching > 0) health_.mean_overlap_fraction = overlap_sum / health_.touching;

  if (world_.candidates_stale(t, y)) world_.refresh_candidates(t, y);
  for (const Pending& pd : pending) {
    CollisionContact& c = world_.ensure_candidate(pd.i, pd.j);
    // An overlapping pair starts with the transition's memory (eq 32-35); a separated one starts
    // fresh, D_c = 1 and A_o = 0, as any pair that meets for the first time.
    c.state = pd.state;
    c.has_memory = pd.overlapping;
    c.from_bond = pd.overlapping;
    c.touching = pd.overlapping;
  }
  return report;
}

std::optional<std::string> WorldDynamics::state_fault(const Vector& y) const {
  const StateLayout l = layout();
  const auto& free = world_.free_elements();
  for (int k = 0; k < l.bodies; ++k) {
    const auto q = y.segment<4>(l.q_offset() + 4 * k);
    const auto w = y.segment<3>(l.omega_offset() + 3 * k);
    std::ostringstream msg;
    if (!q.allFinite() || !w.allFinite()) {
      msg << "element " << free[k] << " has a non-finite attitude or angular velocity";
      return msg.str();
    }
    // A unit quaternion places the element on the sphere; steppers keep |q| = 1 to rounding or
    // to their truncation error (far below 1e-6 at any usable step).
    if (std::abs(q.norm() - 1.0) > 1e-6) {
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
  compute_frames(t, y);
  for (int k = 0; k < l.bodies; ++k) {
    const int e = world_.free_elements()[k];
    const Vec3& w = frames_[e].omega;
    s.kinetic_J += 0.5 * w.dot(world_.body(e).inertia * w);
  }
  for (const BondContact& b : world_.bonds()) {
    const PairFrame pf = pair_frame(b.i, b.j);
    s.bond_J += contact::bond_force(b.spec, bond_geometry(b, pf), b.durability).energy_J;
  }
  for (const CollisionContact& c : world_.collisions()) {
    const double reach = world_.body(c.i).bounding_radius_m + world_.body(c.j).bounding_radius_m;
    if ((frames_[c.i].centre - frames_[c.j].centre).squaredNorm() > reach * reach) continue;
    const PairFrame pf = pair_frame(c.i, c.j);
    project_outline(pf, c.j, outline_);
    const auto r = contact::collision_force(
        c.spec, c.state, {world_.element(c.i).outline(), outline_, pf.b1, pf.b2}, scratch_);
    s.collision_J += r.energy_J;
  }
  for (int c = 0; c < kChannelCount; ++c) s.channels_J[c] = y[l.aux_offset() + c];
  s.damage_loss_J = world_.damage_loss_J();
  return s;
}

std::vector<ContactRow> WorldDynamics::contact_rows(double t, const Vector& y) {
  std::vector<ContactRow> rows;
  compute_frames(t, y);
  for (const BondContact& b : world_.bonds()) {
    const PairFrame pf = pair_frame(b.i, b.j);
    const auto r = contact::bond_force(b.spec, bond_geometry(b, pf), b.durability);
    rows.push_back({b.i, b.j, true, b.durability, 0.0, 0.0, r.sigma_n_Pa, r.sigma_s_Pa,
                    r.normal_force_N, r.energy_J});
  }
  for (const CollisionContact& c : world_.collisions()) {
    const double reach = world_.body(c.i).bounding_radius_m + world_.body(c.j).bounding_radius_m;
    if ((frames_[c.i].centre - frames_[c.j].centre).squaredNorm() > reach * reach &&
        !c.has_memory) {
      continue;
    }
    const PairFrame pf = pair_frame(c.i, c.j);
    project_outline(pf, c.j, outline_);
    const auto r = contact::collision_force(
        c.spec, c.state, {world_.element(c.i).outline(), outline_, pf.b1, pf.b2}, scratch_);
    if (!r.overlap && !c.has_memory) continue;
    rows.push_back({c.i, c.j, false, c.state.durability, c.state.overlap_offset_m2, r.area_m2,
                    r.sigma_n_Pa, 0.0, r.normal_force_N, r.energy_J});
  }
  return rows;
}

}  // namespace qusi::model
