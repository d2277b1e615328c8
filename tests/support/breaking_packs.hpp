// Random small bonded packs that break (for properties run inside RC_GTEST_PROP): a hexagon row
// or a perturbed lattice patch of 1 km hexagons at a random latitude, bond strengths up to 50
// times below the defaults (σ_c = 2 MPa, σ_t = −0.5 MPa) so that, against speeds of 0.5 m/s (a
// bond strain of ~1e-3, a stress of ~1 MPa), bonds break within a few hundred steps in tension
// (the weaker), compression and shear; random velocities and spins, Coriolis on or off, and an
// optional fixed element. Tests add their own parameters before building the World.
#pragma once

#include <rapidcheck.h>

#include "cases/builders.hpp"
#include "cases/lattice.hpp"
#include "core/model/element.hpp"
#include "core/model/element_file.hpp"
#include "core/model/world.hpp"

namespace qusi::testing {

/// A number in [lo, hi] on a grid of 1e4 steps (RapidCheck shrinks it towards lo).
inline double uniform(double lo, double hi) {
  return lo + (hi - lo) * *rc::gen::inRange(0, 10001) / 10000.0;
}

inline model::WorldSpec breaking_pack() {
  using model::Motion;
  model::WorldSpec ws;
  const double radius = ws.params.planet.radius_m;
  const double side_m = 1000.0;
  const double lat_deg = uniform(-70.0, 70.0);
  if (*rc::gen::arbitrary<bool>()) {
    const cases::BuilderParams p{
        {"count", *rc::gen::inRange(2, 7)}, {"side_m", side_m}, {"lat_deg", lat_deg}};
    ws.elements = model::make_elements(cases::build_elements("hexagon-row", p, radius), radius);
  } else {
    cases::HexLatticeSpec l;
    l.rows = *rc::gen::inRange(2, 5);
    l.cols = *rc::gen::inRange(2, 5);
    l.side_m = side_m;
    l.centre_lat_deg = lat_deg;
    l.perturbation = uniform(0.0, 0.15);
    l.seed = *rc::gen::inRange(1, 1000);
    ws.elements = model::make_elements(cases::hex_lattice(l), radius);
  }
  const int n = static_cast<int>(ws.elements.size());
  contact::Strength& st = ws.params.bond.strength;
  st.compressive_Pa = uniform(1e5, 2e6);
  st.tensile_Pa = -uniform(1e4, 1e5);
  st.friction_coefficient = uniform(0.1, 1.0);
  st.failure_rate_per_s = uniform(0.5, 20.0);
  st.mode = *rc::gen::arbitrary<bool>() ? contact::DurabilityMode::abrupt
                                        : contact::DurabilityMode::gradual;
  ws.params.coriolis = *rc::gen::arbitrary<bool>();
  ws.motion.assign(n, Motion::free);
  if (*rc::gen::inRange(0, 3) == 0) ws.motion[0] = Motion::fixed;
  for (int e = 0; e < n; ++e) {
    if (ws.motion[e] == Motion::fixed) continue;
    const model::Vec2 v(uniform(-0.5, 0.5), uniform(-0.5, 0.5));
    // Spins up to 5e-4 rad/s move a 1 km element's corners at up to 0.5 m/s too.
    ws.elements[e].omega0_rad_s =
        model::omega_from_velocity(ws.elements[e].attitude0, v, uniform(-5e-4, 5e-4), radius);
  }
  return ws;
}

}  // namespace qusi::testing
