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
#pragma once

#include <array>
#include <cstdint>
#include <vector>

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

  World& world() noexcept { return world_; }
  const World& world() const noexcept { return world_; }

  EnergySnapshot energies(double t, const Vector& y);
  std::vector<ContactRow> contact_rows(double t, const Vector& y);
  const ContainmentReport& containment() const noexcept { return containment_; }
  /// The contacts as after_step last left them (zeros before the first step).
  const ContactHealth& health() const noexcept { return health_; }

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
  void compute_frames(double t, const Vector& y);
  PairFrame pair_frame(int i, int j) const;
  Vec2 project(const PairFrame& pf, const Vec2& local_j) const;
  /// e_j's outline in e_i's plane.
  void project_outline(const PairFrame& pf, int j, std::vector<Vec2>& out) const;
  contact::BondGeometry bond_geometry(const BondContact& b, const PairFrame& pf) const;
  /// Accumulate a pair wrench: e_i's part directly, e_j's mapped by Rᵀ with ξ.
  void scatter(int i, int j, const PairFrame& pf, const contact::PairWrench& w);

  World& world_;
  std::vector<Frame> frames_;
  std::vector<Vec2> force_;     ///< per element, in its own plane (N)
  std::vector<double> torque_;  ///< per element, about its radial axis (N m)
  std::vector<Vec2> outline_;   ///< scratch: projected outline
  geom::Intersection scratch_;
  ContainmentReport containment_;
  ContactHealth health_;
  std::vector<int> dissipative_count_;  ///< scratch: per element, for ContactHealth
};

}  // namespace qusi::model
