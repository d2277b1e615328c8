// Per-evaluation cost of the contact laws (issue 3 targets on this machine: bond <= 60 ns,
// hexagon-hexagon collision <= 400 ns, separated-pair rejection <= 40 ns; issue 14: bond <= 40 ns,
// collision <= 1.5 x Box2D's b2CollidePolygons on the same pair in the same run). Run:
//   build/release/bench/bench_contact --benchmark_repetitions=5
//   --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "contact/bond.hpp"
#include "contact/collision.hpp"
#include "contact/failure.hpp"
#include "verification/box2d_crosscheck.hpp"

namespace {

using qusi::geom::Vec2;
namespace contact = qusi::contact;

std::vector<Vec2> hexagon(const Vec2& c, double side, double phase) {
  std::vector<Vec2> out;
  for (int k = 0; k < 6; ++k) {
    const double a = phase + k * qusi::geom::kPi / 3.0;
    out.push_back(c + side * Vec2(std::cos(a), std::sin(a)));
  }
  return out;
}

// Time per call as a counter (s, printed with an SI prefix), for side-by-side reading.
benchmark::Counter per_call(const benchmark::State& state) {
  return benchmark::Counter(static_cast<double>(state.iterations()),
                            benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

contact::Body body(const Vec2& c) {
  contact::Body b;
  b.centroid_m = c;
  b.velocity_m_s = {0.01, -0.02};
  b.spin_rad_s = 1e-4;
  b.inv_mass_per_kg = 1.0 / 9e8;
  b.inv_inertia_per_kg_m2 = 1.0 / 5e14;
  return b;
}

// One bond (the default distributed couple): force, stresses, energy, viscosity, and the failure
// check of eq 17-18/27.
void BM_BondAndFailure(benchmark::State& state) {
  const double s = 1000.0;
  const double ap = s * std::sqrt(3.0) / 2.0;
  const Vec2 n(std::cos(qusi::geom::kPi / 6), std::sin(qusi::geom::kPi / 6));
  const auto h1 = hexagon({0, 0}, s, 0.0);
  const auto h2 = hexagon((2 * ap - 0.01) * n + Vec2(0.003, 0.0), s, qusi::geom::kPi + 1e-6);
  const contact::BondSide side{1e9, 3.8e8, 1.0, ap};
  const auto spec = contact::make_bond_spec(side, side, s, 1e3, contact::BondNormal::joint_centric);
  contact::BondGeometry g{h1[0], h1[1], h2[0], h2[1], body({0, 0}), body(2 * ap * n)};
  const contact::Strength strength;
  for (auto _ : state) {
    benchmark::DoNotOptimize(g);
    const auto r = contact::bond_force(spec, g, 1.0);
    const auto d = contact::advance_durability(1.0, r.sigma_n_Pa, r.sigma_s_Pa, strength, 0.1);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(d);
  }
  state.counters["per_call"] = per_call(state);
}
BENCHMARK(BM_BondAndFailure);

// Collision pairs measured both by collision_force and by Box2D's b2CollidePolygons.
struct HexagonPair {
  std::vector<Vec2> h1, h2;
  Vec2 c2;  ///< element 2's centroid
};

// Two regular hexagons overlapping across a face (5 m deep, shifted along it, element 2 turned).
HexagonPair face_pair() {
  const double s = 1000.0;
  const double ap = s * std::sqrt(3.0) / 2.0;
  const Vec2 n(std::cos(qusi::geom::kPi / 6), std::sin(qusi::geom::kPi / 6));
  const Vec2 c2 = (2 * ap - 5.0) * n + Vec2(40.0, -10.0);
  return {hexagon({0, 0}, s, 0.0), hexagon(c2, s, 0.2), c2};
}

// A pack-like pair: an irregular hexagon (radii within ±4 % of the side, turned off-axis) driven
// corner-first 20 m into a face of a regular one.
HexagonPair corner_pair() {
  const double s = 1000.0;
  const double ap = s * std::sqrt(3.0) / 2.0;
  const double face = qusi::geom::kPi / 6;  // normal of element 1's face that is hit
  const Vec2 n(std::cos(face), std::sin(face));
  const Vec2 c2 = (ap + s - 20.0) * n + Vec2(15.0, -25.0);
  std::vector<Vec2> h2;
  for (int k = 0; k < 6; ++k) {
    // Vertex 3 points back at element 1 (angle face + π), give or take the 0.05 rad turn.
    const double a = face + 0.05 + k * qusi::geom::kPi / 3.0;
    const double r = s * (1.0 + 0.04 * std::sin(2.3 * k + 0.7));
    h2.push_back(c2 + r * Vec2(std::cos(a), std::sin(a)));
  }
  return {hexagon({0, 0}, s, 0.0), h2, c2};
}

// collision_force with friction and damping on.
void BM_CollisionHexagonHexagon(benchmark::State& state, HexagonPair (*make_pair)()) {
  const double s = 1000.0;
  const double ap = s * std::sqrt(3.0) / 2.0;
  const HexagonPair pair = make_pair();
  const contact::CollisionSide side{1e9, 1.0, ap, s};
  auto spec = contact::make_collision_spec(side, side);
  spec.friction_coefficient = 0.5;
  spec.viscous_coefficient = 0.1;
  spec.cap_time_s = 0.1;
  const contact::CollisionInput in{pair.h1, pair.h2, body({0, 0}), body(pair.c2)};
  qusi::geom::Intersection x;
  for (auto _ : state) {
    benchmark::DoNotOptimize(in);
    const auto r = contact::collision_force(spec, {}, in, x);
    benchmark::DoNotOptimize(r);
  }
  const auto r = contact::collision_force(spec, {}, in, x);
  state.counters["area_m2"] = r.area_m2;
  state.counters["chords"] = r.n_chords;
  state.counters["per_call"] = per_call(state);
}
BENCHMARK_CAPTURE(BM_CollisionHexagonHexagon, face, face_pair);
BENCHMARK_CAPTURE(BM_CollisionHexagonHexagon, corner, corner_pair);

// Box2D 2.4's narrow phase on the same pair: shapes built once from the same vertices (in
// single precision), identity transforms, b2CollidePolygons into a b2Manifold.
void BM_Box2dCollidePolygons(benchmark::State& state, HexagonPair (*make_pair)()) {
  const HexagonPair pair = make_pair();
  const auto b2 = qusi::verification::Box2dPolygonPair::make(pair.h1, pair.h2);
  if (!b2) {
    state.SkipWithError("Box2D refuses the pair");
    return;
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(b2->collide());
  }
  state.counters["points"] = b2->collide();
  state.counters["per_call"] = per_call(state);
}
BENCHMARK_CAPTURE(BM_Box2dCollidePolygons, face, face_pair);
BENCHMARK_CAPTURE(BM_Box2dCollidePolygons, corner, corner_pair);

// A pair whose bounding disks overlap but whose outlines do not: rejected by the narrow phase.
void BM_CollisionRejectSeparatedPair(benchmark::State& state) {
  const double s = 1000.0;
  const auto h1 = hexagon({0, 0}, s, 0.0);
  // Vertex-to-vertex along x with a 10 m gap: disks (radius s) overlap by 1990 m.
  const Vec2 c2(2 * s + 10.0, 0.0);
  const auto h2 = hexagon(c2, s, 0.0);
  const contact::CollisionSide side{1e9, 1.0, s * std::sqrt(3.0) / 2.0, s};
  const auto spec = contact::make_collision_spec(side, side);
  const contact::CollisionInput in{h1, h2, body({0, 0}), body(c2)};
  qusi::geom::Intersection x;
  for (auto _ : state) {
    benchmark::DoNotOptimize(in);
    const auto r = contact::collision_force(spec, {}, in, x);
    benchmark::DoNotOptimize(r);
  }
  state.counters["overlap"] = contact::collision_force(spec, {}, in, x).overlap ? 1 : 0;
  state.counters["per_call"] = per_call(state);
}
BENCHMARK(BM_CollisionRejectSeparatedPair);

}  // namespace
