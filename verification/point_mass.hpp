// An independent reference for the translation cases: a point mass on a sphere of radius R under
// tangential forces (quadratic wind and ocean drag, Coriolis −m f r̂ × v with f = 2 Ω_e sin φ,
// sea-surface slope), integrated in 3-D Cartesian coordinates with the constraint force that
// keeps it on the sphere (r̈ = F_t/m − (|v|²/R²) r), by classical RK4 with a step
// far below the model's. It shares no code with the model's dynamics beyond the forcing-field
// samplers, so it checks the quaternion kinematics, the frame mappings and the force signs.
#pragma once

#include "core/geom/types.hpp"
#include "core/model/forcing_field.hpp"
#include "core/model/params.hpp"

namespace qusi::verification {

using geom::Vec2;
using geom::Vec3;

struct PointMassForcing {
  model::ForcingField wind, ocean, slope;
  model::DragParams drag;
  double area_m2 = 0.0;
  double mass_kg = 0.0;
  double omega_e_rad_s = 0.0;  ///< 0 for no Coriolis
  double gravity_m_s2 = 9.81;
  double radius_m = geom::kEarthRadius_m;
};

struct PointMassState {
  Vec3 r_m;    ///< position, |r| = R
  Vec3 v_m_s;  ///< velocity, tangent
};

/// Integrate from (r0, v0) at t0 to t1 with n RK4 steps.
PointMassState integrate_point_mass(const PointMassForcing& f, PointMassState s, double t0,
                                    double t1, int steps);

}  // namespace qusi::verification
