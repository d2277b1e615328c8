// The model's right-hand side and discrete step (DESIGN.md "The dynamics seam") on a World:
// forcing (eq 3-5), contact forces mapped between element frames (Sect. 4.3), both equations of
// motion (eq 37 and the rigid-body form), control elements (Sect. 2.5), and after each accepted
// step durability (eq 27), bond -> collision transitions (eq 32-35), post-failure weakening
// (eq 36) and candidate refresh (Sect. 2.1 step 4).
//
// Contact frame (Sect. 4.3): each contact is evaluated in the tangent plane of its first element
// e_i. e_j's vertices are rotated into e_i's frame by R = M_iᵀ M_j and projected gnomonically;
// e_j's centroid velocity is the projection of ω_j × X. The force on e_j is mapped back with Rᵀ
// and the ξ normalisation; its torque is taken about e_j's projected centroid. A planar force F
// at the centroid of an element gives the torque τ = (−R F_y, R F_x, N) about the sphere's centre.
//
// Threads and one evaluation per step (DESIGN.md "Parallelism and determinism"): every contact is
// evaluated on its own into its own slot (its wrench on each element, in that element's frame),
// then each element sums the slots of its contacts in a fixed order (its bonds, then its
// collision contacts, each by index); powers and energies are summed per fixed chunk and the
// chunks in order (core/model/parallel.hpp). Nothing depends on the thread count, so results are
// bitwise the same for any. after_step evaluates every contact once at the state it is given,
// for the discrete updates, and keeps the contact wrenches that the updated contacts exert there;
// a right-hand side asked at that same state (bitwise the same t and y, the contacts untouched
// since) uses them instead of evaluating the contacts again. The text's scheme (eq 44-46) asks at
// exactly that state, so it evaluates every contact once per step, as Sect. 2.1's algorithm does.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "core/geom/polygon.hpp"

#include "contact/bond.hpp"
#include "contact/collision.hpp"
#include "core/geom/intersection.hpp"
#include "core/model/dynamics.hpp"
#include "core/model/world.hpp"

namespace qusi::model {

/// Energy at one instant (J). E_total = kinetic + bond + collision, and the budget residual
/// (E_total − E_total(0)) − inputs + losses + damage should stay at integration-error level.
struct EnergySnapshot {
  double kinetic_J = 0.0;
  double bond_J = 0.0;
  double collision_J = 0.0;
  std::array<double, kChannelCount> channels_J{};  ///< accumulated work of each channel
  double damage_loss_J = 0.0;
  double total_J() const noexcept { return kinetic_J + bond_J + collision_J; }
  double inputs_J() const noexcept;
  double losses_J() const noexcept;  ///< every loss channel plus damage
};

/// One contact at one instant, for output and reports.
struct ContactRow {
  int i = 0, j = 0;
  bool bond = true;                ///< bond (true) or collision contact (false)
  double durability = 1.0;         ///< D_b or D_c
  double overlap_offset_m2 = 0.0;  ///< A_o (collisions)
  double overlap_area_m2 = 0.0;    ///< A_i (collisions)
  double sigma_n_Pa = 0.0;
  double sigma_s_Pa = 0.0;
  double normal_force_N = 0.0;
  double energy_J = 0.0;
};

/// Diagnostics of the last after_step.
struct ContainmentReport {
  int count = 0;
  int i = -1, j = -1;  ///< first contained pair
};

/// What the contacts looked like at the last after_step, for the run watchdog (app/runner.cpp):
/// how stiff they are now, how crowded, how deep.
struct ContactHealth {
  /// ω² = K (1/m_i + 1/m_j + r_i²/I_i + r_j²/I_j) of the stiffest live contact (rad²/s²): bonds
  /// with K = max(k_n, k_s) D_b w_b, touching collisions with K = D_c k* b_w² / s̄, the
  /// derivative of eq 19's force D_c k* (A_i − A_o) b_w / s̄ with respect to a normal
  /// displacement when the chord b_w stays fixed (face-on contact; a corner driven into a face
  /// has K 1.5 times that, since b_w grows with the depth). A collision's K grows with its chord,
  /// so overlaps that grow make the contacts stiffer than the initial check saw.
  double stiffness_rate2 = 0.0;
  int stiffest_i = -1, stiffest_j = -1;  ///< the pair that sets stiffness_rate2
  /// Most touching collision contacts with friction or normal damping on one element: each
  /// relaxes its own relative velocity at the rate 1/τ of eq 21-23 while sticking, and an
  /// element shared by n of them relaxes at up to n/τ (a bound; a hexagon locked in a lattice
  /// measures 3.9/τ).
  int max_dissipative_contacts = 0;
  double max_overlap_fraction = 0.0;   ///< largest A_i / min(area_i, area_j) of a touching pair
  double mean_overlap_fraction = 0.0;  ///< mean of the same over touching pairs
  int deepest_i = -1, deepest_j = -1;  ///< the pair of max_overlap_fraction
  int touching = 0;                    ///< touching collision contacts
};

class WorldDynamics final : public Dynamics {
 public:
  explicit WorldDynamics(World& world);

  StateLayout layout() const override { return world_.layout(); }
  void rhs(double t, const Vector& y, Vector& dydt, std::uint32_t groups = kAllGroups) override;
  StepReport after_step(double t, Vector& y, double dt, bool normalise_quaternions) override;
  std::optional<std::string> state_fault(const Vector& y) const override;
  bool gyroscopic() const override { return world_.params().equations == Equations::rigid; }
  Mat3 body_inertia(int k) const override {
    return world_.body(world_.free_elements()[static_cast<std::size_t>(k)]).inertia;
  }
  geom::RigidAxes body_axes(int k) const override { return axes_[static_cast<std::size_t>(k)]; }

  World& world() noexcept { return world_; }
  const World& world() const noexcept { return world_; }

  EnergySnapshot energies(double t, const Vector& y);
  /// The contacts at (t, y) as rows, in contact order (bonds, then collision contacts that
  /// touch or remember), handed to `visit` in blocks of at most `block_rows` rows, so that a
  /// frame of 3e6 contacts never holds all its rows at once (docs/scaling.md).
  void visit_contact_rows(double t, const Vector& y, std::size_t block_rows,
                          const std::function<void(std::span<const ContactRow>)>& visit);
  /// All of them in one vector (small worlds: tests and verification).
  std::vector<ContactRow> contact_rows(double t, const Vector& y);
  const ContainmentReport& containment() const noexcept { return containment_; }
  /// The contacts as after_step last left them (zeros before the first step).
  const ContactHealth& health() const noexcept { return health_; }
  /// Contact evaluations so far (each bond and each candidate pair evaluated once counts one),
  /// for the benchmarks and the test that the text's scheme evaluates each contact once a step.
  std::int64_t contact_evaluations() const noexcept { return contact_evaluations_; }

 private:
  struct Frame {
    Mat3 m;       ///< local -> global
    Vec3 omega;   ///< body rates
    Vec3 centre;  ///< R · centroid unit vector (m)
  };
  struct PairFrame {
    Mat3 r;  ///< e_j local -> e_i local
    contact::Body b1, b2;
  };
  /// A contact's wrench on each of its elements, each in that element's own plane (N, N m).
  /// The two forces first: a Vec2 is 16-byte aligned, so a torque between them would pad the
  /// slot from 48 to 64 B (3e6 slots at 10^6 elements).
  struct Slot {
    Vec2 force_i = Vec2::Zero();
    Vec2 force_j = Vec2::Zero();
    double torque_i = 0.0;
    double torque_j = 0.0;
  };
  /// What one chunk of contacts adds to the power channels (W) and the potential energy (J).
  struct ContactChunk {
    double bond_viscous_W = 0.0, control_traction_W = 0.0;
    double friction_W = 0.0, collision_viscous_W = 0.0;
    double potential_J = 0.0;
  };
  /// Scratch of one thread.
  struct Scratch {
    std::array<Vec2, geom::kMaxElementVertices> outline;
    geom::Intersection intersection;
  };
  /// What one chunk of after_step's contact pass found; the chunks are combined in chunk order,
  /// so that "first" and "largest" mean what they would in one pass over the contacts in order.
  struct StepChunk {
    int contacts_started = 0, contacts_ended = 0, touching = 0;
    int contained = 0, contained_i = -1, contained_j = -1;
    double overlap_sum = 0.0;
    double max_overlap_fraction = 0.0;
    int deepest_i = -1, deepest_j = -1;
    double stiffness_rate2 = 0.0;
    int stiffest_i = -1, stiffest_j = -1;
    double damage_loss_J = 0.0;
    bool topology_changed = false;
    bool bond_failed = false;
    std::int64_t evaluations = 0;
    int max_dissipative = 0;
  };

  const World& cworld() const noexcept { return world_; }
  /// Frames at (t, y), unless they are already of that state.
  void ensure_frames(double t, const Vector& y);
  /// The per-element lists of contact slots, rebuilt when the contacts changed.
  void ensure_incidence();
  bool same_state(double t, const Vector& y, bool positions_only) const;
  void remember_state(double t, const Vector& y);
  PairFrame pair_frame(int i, int j) const;
  /// e_j's outline in e_i's plane.
  geom::PolygonView project_outline(const PairFrame& pf, int j, Scratch& s) const;
  contact::BondGeometry bond_geometry(const BondContact& b, const PairFrame& pf) const;
  bool in_reach(const CollisionContact& c) const;
  contact::CollisionResult evaluate_collision(const CollisionContact& c, const PairFrame& pf,
                                              const contact::CollisionState& state,
                                              Scratch& s) const;
  /// The slot of a bond from its evaluation r, for the contact groups in `groups`.
  void bond_slot(const BondContact& b, const PairFrame& pf, const contact::BondResult& r,
                 std::uint32_t groups, Slot& slot, ContactChunk& chunk) const;
  /// The slot of a collision contact from its evaluation r (in reach), for `groups`.
  static void collision_slot(const PairFrame& pf, const contact::CollisionResult& r,
                             std::uint32_t groups, Slot& slot, ContactChunk& chunk);
  /// Evaluate the bonds (and/or the collision contacts) into their slots and chunks at the
  /// current frames, for the contact groups in `groups`.
  void evaluate_bonds(std::uint32_t groups);
  void evaluate_collisions(std::uint32_t groups);
  /// Whether the slots hold the contact groups `groups` at (t, y).
  bool slots_hold(double t, const Vector& y, std::uint32_t groups) const;

  World& world_;
  std::vector<Frame> frames_;
  std::vector<double> inv_mass_, inv_spin_;  ///< per element; 0 when not free
  std::vector<double>
      compliance_;               ///< per element, 1/m + r²/I (0 when not free), for ContactHealth
  std::vector<int> prescribed_;  ///< elements of prescribed motion
  std::vector<geom::RigidAxes> axes_;  ///< per free body, of its J (rigid equations)
  std::vector<Scratch> scratch_;       ///< one per thread

  // Contact slots: bonds first (by index), then collision contacts (by index).
  std::vector<Slot> slots_;
  std::vector<ContactChunk> bond_chunks_, collision_chunks_;
  // Per element e, the slots of its contacts: incident_[incident_begin_[e] ..
  // incident_begin_[e+1]), each 2 s + (1 if e is the contact's j), in increasing slot order.
  std::vector<std::uint32_t> incident_begin_, incident_;
  std::uint64_t incidence_version_ = ~std::uint64_t{0};

  // The state the frames and slots belong to.
  bool frames_valid_ = false;
  double state_t_ = 0.0;
  Vector state_;  ///< the (q, Ω) block of y
  // Which slots hold what: valid for state_, contacts version slots_version_, groups slot_groups_.
  bool bond_slots_valid_ = false, collision_slots_valid_ = false;
  std::uint32_t slot_groups_ = 0;
  std::uint64_t slots_version_ = 0;

  std::vector<std::uint8_t> bond_failed_;           ///< scratch of after_step
  std::vector<StepChunk> step_chunks_;              ///< scratch of after_step
  std::vector<std::array<double, 4>> body_chunks_;  ///< scratch of rhs: body power per chunk
  std::vector<int> dissipative_count_;              ///< scratch: per element, for ContactHealth
  ContainmentReport containment_;
  ContactHealth health_;
  std::int64_t contact_evaluations_ = 0;
};

}  // namespace qusi::model
