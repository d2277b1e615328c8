// Model parameters: one documented struct per concern, defaults from one place (the member
// initialisers below), SI units in names or comments. Validation lives with the case-file reader
// (core/model/case_file.hpp) and never edits a value.
#pragma once

#include <cstdint>

#include "contact/bond.hpp"
#include "contact/collision.hpp"
#include "contact/failure.hpp"
#include "contact/transition.hpp"
#include "core/geom/types.hpp"

namespace qusi::model {

/// Which equations of motion (DESIGN.md "Two formulations").
enum class Equations : std::uint8_t {
  paper,  ///< eq 37 exactly: Ω̇ = (−F_y/(mR), F_x/(mR), N/I), no gyroscopic term
  rigid,  ///< Euler's equations about the sphere's centre, J Ω̇ + Ω × JΩ = τ (default)
};

struct PlanetParams {
  double radius_m = geom::kEarthRadius_m;     ///< R
  double rotation_rate_rad_s = 7.2921159e-5;  ///< Ω_e in f = 2 Ω_e sin φ (eq 4)
  double gravity_m_s2 = 9.81;                 ///< g in eq 5
};

/// Quadratic drag, eq 3: F = ρ C_d A |W − V| (W − V). The text folds the fluid density into C_d;
/// here it is explicit so that C_d is the usual dimensionless coefficient.
struct DragParams {
  double air_density_kg_m3 = 1.3;
  double air_drag_coefficient = 1.2e-3;  ///< C_a, 10 m wind
  double water_density_kg_m3 = 1026.0;
  double water_drag_coefficient = 5.5e-3;  ///< C_w, near-surface current
};

/// What to do when one element's outline lies entirely inside another's (the collision potential
/// is flat there, so no force can separate them: the physics has broken down).
enum class ContainmentPolicy : std::uint8_t { stop, warn };

struct BondParams {
  contact::BondNormal normal = contact::BondNormal::joint_centric;
  /// Distributed joint spring (eq 12-13) or two corner springs (DESIGN.md item 3).
  contact::BondCouple couple = contact::BondCouple::distributed;
  double viscosity_N_s_m3 = 0.0;         ///< η, eq 14
  contact::Strength strength;            ///< σ_c, σ_t, μ, f_r, mode, D_c° (eq 17-18, 27-29)
  contact::TransitionParams transition;  ///< α, β, rule (eq 32-35)
  /// Vertex coincidence tolerance for initial bond detection, relative to the smaller element's
  /// mean side length (Sect. 2.1 step 2).
  double detection_rel_tol = 1e-6;
};

/// The default τ of eq 21-23 in time steps. Eq 21 halts sliding "within the time step" (τ = dt),
/// which is the explicit stability limit of one sticking contact on its own: forward Euler
/// multiplies the relative velocity by 1 − dt/τ = 0. An element held by n sticking contacts
/// relaxes at up to n/τ (3.9/τ measured for a hexagon locked in a lattice), and forward Euler
/// needs dt · rate < 2, so τ = dt makes dense packs chatter: a 20 x 21 floe field pushed into a
/// wall books 27 times the wind's work as friction loss (budget residual 0.94 of the largest
/// term over 10 min at dt 0.25 s). τ = 2 dt is at the edge for the locked hexagon; 4 dt keeps
/// a factor two (up to 8 sticking contacts per element) and the same field closes to 0.7 %
/// (text-euler) and 2e-5 (lie-rk4). docs/equations.md "Friction" states the physical effect.
inline constexpr double kDefaultCapTimeSteps = 4.0;

struct CollisionParams {
  double friction_coefficient = 0.5;  ///< λ, eq 20
  double viscous_coefficient = 0.0;   ///< ν, eq 23
  contact::FrictionCap cap = contact::FrictionCap::effective_mass;
  contact::FrictionLaw law = contact::FrictionLaw::regularised;  ///< shape of eq 21-23
  /// τ of the eq 21-23 cap (the relaxation time of a sticking contact); 0 means
  /// kDefaultCapTimeSteps times the case's time step.
  double cap_time_s = 0.0;
  contact::WeakeningParams weakening;  ///< Γ, D_t (eq 36)
  ContainmentPolicy containment = ContainmentPolicy::stop;
  /// Broad-phase skin: candidate pairs are found with bounding radii grown by this fraction of
  /// the largest bounding radius, and refreshed once any element has moved half of it.
  double skin_fraction = 0.2;
};

/// Coast elements (Sect. 2.5): immovable; bonded to ice with their own strength, or free slip.
struct CoastParams {
  bool bonded = true;
  contact::Strength strength;         ///< used for ice-coast bonds
  double friction_coefficient = 0.0;  ///< λ for ice-coast collisions (free slip: 0)
};

/// Control elements (Sect. 2.5): hold a target normal stress on their bonded faces.
struct ControlParams {
  double target_stress_Pa = 0.0;  ///< compressive positive
  /// Nudging gain κ: the applied traction is σ_target + κ (σ_target − σ_n); κ = 0 applies the
  /// target traction alone, which already makes σ_n = σ_target the equilibrium.
  double gain = 1.0;
  /// Heavy linear damping of the control element's velocity, 1/s (force −c m V).
  double damping_rate_per_s = 1.0;
};

struct ModelParams {
  PlanetParams planet;
  DragParams drag;
  Equations equations = Equations::rigid;
  bool coriolis = true;
  BondParams bond;
  CollisionParams collision;
  CoastParams coast;
  ControlParams control;
};

}  // namespace qusi::model
