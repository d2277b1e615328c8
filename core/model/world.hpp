// The world: elements with their derived body properties, boundary roles, forcing, and the contact
// state that changes only between steps (bonds with their durability, collision contacts with
// memory). The moving state (q, Ω, energy channels) is the ODE vector of core/model/dynamics.hpp.
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "contact/bond.hpp"
#include "contact/collision.hpp"
#include "contact/failure.hpp"
#include "core/model/bond_detection.hpp"
#include "core/model/dynamics.hpp"
#include "core/model/element.hpp"
#include "core/model/forcing_field.hpp"
#include "core/model/params.hpp"

namespace qusi::model {

/// How an element moves.
enum class Motion : std::uint8_t {
  free,        ///< integrated (ice and control elements)
  fixed,       ///< immovable (coast elements)
  prescribed,  ///< kinematic: constant body angular velocity from its initial attitude
};

/// Energy channels integrated as auxiliary ODE components (J). Inputs are work done on the
/// system (signed); losses are energy removed (≥ 0). DESIGN.md "Energy bookkeeping".
/// New channels go at the end, so that the columns of older outputs keep their index.
enum class Channel : int {
  wind_work,
  ocean_work,
  slope_work,
  control_traction_work,  ///< work of the control traction on the control elements (Sect. 2.5)
  prescribed_work,        ///< work done by prescribed-motion elements on the rest
  bond_viscous_loss,
  friction_loss,
  collision_viscous_loss,
  control_damping_loss,  ///< energy removed by the control elements' damping −c m V, −c I ω_z
  count,
};
inline constexpr int kChannelCount = static_cast<int>(Channel::count);
const char* to_string(Channel c) noexcept;
inline constexpr bool is_loss(Channel c) noexcept {
  switch (c) {
    case Channel::bond_viscous_loss:
    case Channel::friction_loss:
    case Channel::collision_viscous_loss:
    case Channel::control_damping_loss:
      return true;
    case Channel::wind_work:
    case Channel::ocean_work:
    case Channel::slope_work:
    case Channel::control_traction_work:
    case Channel::prescribed_work:
    case Channel::count:
      return false;
  }
  return false;
}

/// Body properties derived once from an element (never stored in the element itself).
struct BodyData {
  double mass_kg = 0.0;
  double spin_inertia_kg_m2 = 0.0;
  Mat3 inertia = Mat3::Zero();  ///< J about the sphere's centre for the chosen equations
  Mat3 inertia_inv = Mat3::Zero();
  double area_m2 = 0.0;
  double bounding_radius_m = 0.0;
  contact::CollisionSide collision_side{};
};

/// The body properties World derives from an element for the given equations (pure).
BodyData derive_body(const Element& e, Equations equations, double radius_m);

/// Spec of a bond across side_i of ei and side_j of ej (eq 9-10: the series stiffness of the
/// two sides, levers from each centroid to the side's midpoint, width the side's length). Pure.
contact::BondSpec bond_spec_between(const Element& ei, int side_i, const Element& ej, int side_j,
                                    const BondParams& params);

/// ω² of a contact of stiffness k_N_m (N/m) between two bodies, 1/s²: the whole spring acts on
/// the relative motion, k (1/m_i + 1/m_j + r_i²/I_i + r_j²/I_j), rotation adding compliance
/// through the lever r ≈ each element's bounding radius; an immovable body (free = false) adds
/// nothing. An upper bound for either couple law. The estimate behind `qusi run`'s dt limit
/// 1/ω_max (World::max_stiffness_rate2) and `qusi mesh`'s time-step report (meshgen/timestep).
double contact_rate2(double k_N_m, const BodyData& i, bool free_i, const BodyData& j,
                     bool free_j) noexcept;
/// The k of contact_rate2 for a bond: the whole side's spring, max(k_n, k_s) w_b (eq 9-10).
inline double bond_rate_stiffness_N_m(const contact::BondSpec& s) noexcept {
  return std::max(s.k_normal_N_m2, s.k_shear_N_m2) * s.width_m;
}
/// The k of contact_rate2 for a collision: a face-on contact of width s̄ has stiffness
/// γ k* b_w² ≈ k* s̄ (eq 19 with A = δ b_w).
inline double collision_rate_stiffness_N_m(const contact::CollisionSpec& s) noexcept {
  return s.k_N_m2 * s.mean_side_m;
}

/// A bond (joint) between two elements' sides.
struct BondContact {
  int i = 0, j = 0;  ///< i < j; element i's plane is the contact plane (Sect. 4.3)
  int side_i = 0, side_j = 0;
  /// The bond's own part of its contact::BondSpec (eq 8-10); the viscosity and the normal and
  /// couple laws are [bond]'s for every bond, and World::bond_spec puts the two together.
  double width_m = 0.0;        ///< w_b
  double k_normal_N_m2 = 0.0;  ///< k*_n
  double k_shear_N_m2 = 0.0;   ///< k*_s
  double thickness_m = 0.0;    ///< h
  double durability = 1.0;     ///< D_b
  /// Joins a coast element: its strength is [coast.strength], not [bond]'s (World::strength).
  /// A flag rather than a copy of the strength: 3e6 bonds at 10^6 elements (docs/scaling.md).
  bool coast = false;
  bool permanent = false;  ///< never fails (control-element bonds)
};

/// A candidate collision pair and its memory (Sect. 3.3-3.4).
struct CollisionContact {
  int i = 0, j = 0;  ///< i < j
  contact::CollisionSpec spec;
  contact::CollisionState state;  ///< D_c, A_o
  bool has_memory = false;        ///< state differs from the fresh (1, 0), or it came from a bond
  bool from_bond = false;
  bool touching = false;  ///< overlapped at the last after_step
};

/// A bond failure, for the output's event log.
struct FailureEvent {
  double t_s;
  int i, j;
  contact::FailureMode mode;
  bool became_collision;
};

struct Forcing {
  ForcingField wind;   ///< 10 m wind, m/s
  ForcingField ocean;  ///< near-surface current, m/s
  ForcingField slope;  ///< sea-surface slope ∇H_o, dimensionless
};

/// Everything needed to build a world.
struct WorldSpec {
  std::vector<Element> elements;
  std::vector<Motion> motion;          ///< empty: from element kind (coast fixed, else free)
  std::vector<Vec3> prescribed_omega;  ///< body rates of prescribed elements (rad/s)
  std::vector<std::uint8_t> bondable;  ///< empty: all may bond
  ModelParams params;
  Forcing forcing;
  double nominal_dt_s = 0.0;  ///< step length, used as the friction cap time when unset
};

/// Checks, before a run starts (and so before any output exists), that every forcing field can
/// be sampled at the initial centroid of every free element (the only ones the dynamics samples
/// forcing for): a gridded field that is not periodic refuses points outside its lon/lat box.
/// Throws qusi::InputError naming the element, its index, the field and the grid's extent.
/// Elements that drift out of the box later are refused when they get there.
void check_forcing_coverage(const WorldSpec& spec);

class World {
 public:
  explicit World(WorldSpec spec);

  const ModelParams& params() const noexcept { return params_; }
  /// The strength of a bond (eq 17-18, 27-29): the coast's or the ice's.
  const contact::Strength& strength(const BondContact& b) const noexcept {
    return b.coast ? params_.coast.strength : params_.bond.strength;
  }
  /// The spec of a bond (eq 8-10, 14): its own stiffness and size with [bond]'s viscosity and laws.
  contact::BondSpec bond_spec(const BondContact& b) const noexcept {
    contact::BondSpec s;
    s.width_m = b.width_m;
    s.k_normal_N_m2 = b.k_normal_N_m2;
    s.k_shear_N_m2 = b.k_shear_N_m2;
    s.thickness_m = b.thickness_m;
    s.viscosity_N_s_m3 = params_.bond.viscosity_N_s_m3;
    s.normal = params_.bond.normal;
    s.couple = params_.bond.couple;
    return s;
  }
  const Forcing& forcing() const noexcept { return forcing_; }
  int size() const noexcept { return static_cast<int>(elements_.size()); }
  const std::vector<Element>& elements() const noexcept { return elements_; }
  const Element& element(int e) const { return elements_[e]; }
  const BodyData& body(int e) const { return bodies_[e]; }
  Motion motion(int e) const { return motion_[e]; }
  const Vec3& prescribed_omega(int e) const { return prescribed_omega_[e]; }
  /// Position of element e in the ODE state, or −1 if it is not free.
  int free_index(int e) const { return free_index_[e]; }
  const std::vector<int>& free_elements() const noexcept { return free_elements_; }
  StateLayout layout() const noexcept {
    return {static_cast<int>(free_elements_.size()), kChannelCount};
  }

  /// Initial ODE state from the elements' initial attitudes and rates; channels at zero.
  Vector initial_state() const;
  /// Attitude and body rates of element e at (t, y), whatever its motion.
  Quat attitude(int e, double t, const Vector& y) const;
  Vec3 omega(int e, double t, const Vector& y) const;

  // Contact state (changes only in after_step, or when restored from a restart). Every mutable
  // access, and every method below that changes the contacts, advances contacts_version(), by
  // which the dynamics knows that what it cached of the contacts may be stale.
  std::vector<BondContact>& bonds() noexcept {
    ++contacts_version_;
    return bonds_;
  }
  const std::vector<BondContact>& bonds() const noexcept { return bonds_; }
  std::vector<CollisionContact>& collisions() noexcept {
    ++contacts_version_;
    return collisions_;
  }
  const std::vector<CollisionContact>& collisions() const noexcept { return collisions_; }
  /// Advances whenever the bonds or collision contacts may have changed (a mutable accessor
  /// was called, candidates were refreshed or restored, a candidate was inserted).
  std::uint64_t contacts_version() const noexcept { return contacts_version_; }
  std::vector<FailureEvent>& events() noexcept { return events_; }
  const std::vector<FailureEvent>& events() const noexcept { return events_; }
  /// Energy released by damage: durability loss, bond -> collision transitions, A_o resets (J).
  double damage_loss_J() const noexcept { return damage_loss_J_; }
  void add_damage_loss(double joules) noexcept { damage_loss_J_ += joules; }
  void set_damage_loss(double joules) noexcept { damage_loss_J_ = joules; }

  /// Rebuild the candidate collision pairs at (t, y), keeping the memory of every pair that
  /// still is a candidate (a pair with memory overlaps, so it always is).
  void refresh_candidates(double t, const Vector& y);
  /// Replace the contact state with a saved one (restart): bonds by their sides and durability
  /// (spec and strength rebuilt from the elements and parameters), collision memory by pair,
  /// the damage loss; candidates are rebuilt at (t, y).
  void restore_contacts(const std::vector<BondContact>& bonds,
                        const std::vector<CollisionContact>& memory, double damage_loss_J, double t,
                        const Vector& y);
  /// The candidate of pair (i, j), i < j, inserted in order (fresh state) if it is not one yet.
  /// Every topology change that makes a pair collide-able (a bond failing in any mode) goes
  /// through here, so a pair is a candidate from the step its bond fails, overlapping or not.
  CollisionContact& ensure_candidate(int i, int j);
  /// True once some element may have moved far enough to meet a pair that is not a candidate.
  bool candidates_stale(double t, const Vector& y) const;
  /// The broad-phase skin, m.
  double skin_m() const noexcept { return skin_m_; }

  /// Collision spec of a pair (stiffness from the elements, dissipation from the parameters).
  contact::CollisionSpec collision_spec(int i, int j) const;
  /// Bond spec and strength for a detected bond seed.
  BondContact make_bond(const Bond& seed) const;
  /// Largest k/m of the bonds and candidate contacts: ω²_max for the dt check (1/s²).
  double max_stiffness_rate2() const;
  /// Per element, the largest contact_rate2 of the bonds and candidate contacts it is part of
  /// (1/s²; 0 for an element without any): which elements set ω²_max.
  std::vector<double> element_stiffness_rate2() const;
  /// τ of eq 21-23 in force (collision.cap_time_s, or its default from the case's dt).
  double cap_time_s() const noexcept { return cap_time_s_; }

 private:
  ModelParams params_;
  Forcing forcing_;
  std::vector<Element> elements_;
  std::vector<BodyData> bodies_;
  std::vector<Motion> motion_;
  std::vector<Vec3> prescribed_omega_;
  std::vector<int> free_index_;
  std::vector<int> free_elements_;
  double cap_time_s_ = 0.0;
  std::vector<BondContact> bonds_;
  std::vector<CollisionContact> collisions_;
  std::vector<FailureEvent> events_;
  double damage_loss_J_ = 0.0;
  double skin_m_ = 0.0;
  std::uint64_t contacts_version_ = 0;
  // Where each element was when the candidates were built (for the staleness test).
  std::vector<Quat> candidate_attitudes_;
};

}  // namespace qusi::model
