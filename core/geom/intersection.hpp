// Convex-convex intersection with the provenance of every boundary piece.
//
// The overlap of two convex polygons P and Q is a convex polygon whose sides are pieces of P's
// sides (lying inside Q) or of Q's sides (lying inside P). Each side of the result is labelled
// with where it came from. A maximal run of Q-labelled sides is a *chord*: a piece of Q's boundary
// crossing P, from the point where it enters P to the point where it leaves. Collision forces are
// built from chords (DESIGN.md item 5): the area gradient with respect to a rigid motion of Q
// depends only on the chords' end points. Two convex polygons may cross at more than two points
// (a square and the same square turned 45° cross at eight), giving several chords.
//
// Degenerate cases, each with a rule that tests pin (tests/unit/test_intersection.cpp):
//  - a vertex exactly on the other polygon's side counts as inside;
//  - a side lying on a side of the other polygon with both polygons on the same side of it is
//    labelled `both`: the area is not differentiable there, and the force uses the average of the
//    one-sided derivatives (weight ½ towards each polygon);
//  - sides that only touch (zero area) give no overlap;
//  - one polygon entirely inside the other gives no chord and sets the containment flags.
// Tolerances are relative to the pair's size (kRelTol below).
#pragma once

#include <array>
#include <cstdint>

#include "core/geom/polygon.hpp"

namespace qusi::geom {

inline constexpr int kMaxClipVertices = 2 * kMaxElementVertices + 2;

enum class SideSource : std::uint8_t { p, q, both };

struct Chord {
  Vec2 entry;     ///< where Q's boundary enters P (counter-clockwise along Q)
  Vec2 exit;      ///< where it leaves
  double weight;  ///< 1 for a chord, ½ for a `both` side
};

struct Intersection {
  int n = 0;  ///< vertices of the overlap polygon; 0 when the interiors do not overlap
  std::array<Vec2, kMaxClipVertices> vertex;
  std::array<SideSource, kMaxClipVertices> side_source;  ///< source of side vertex[k] -> [k+1]
  std::array<std::int8_t, kMaxClipVertices> side_index;  ///< index of that side in P or Q
  double area_m2 = 0.0;
  bool q_inside_p = false;  ///< Q lies entirely in P (overlap = Q, no chord)
  bool p_inside_q = false;  ///< P lies entirely in Q (overlap = P, no chord)

  int n_chords = 0;
  std::array<Chord, kMaxClipVertices> chord;

  int n_crossings = 0;  ///< boundary crossing points: vertices where the side source changes
  std::array<Vec2, kMaxClipVertices> crossing;

  bool overlaps() const noexcept { return n >= 3; }
  bool contained() const noexcept { return q_inside_p || p_inside_q; }
  PolygonView polygon() const noexcept { return {vertex.data(), static_cast<std::size_t>(n)}; }
};

/// True when a separating axis among the sides of P or Q proves that the interiors are disjoint.
/// Cheap early rejection for the narrow phase.
bool separated(PolygonView p, PolygonView q) noexcept;

/// Overlap of convex counter-clockwise polygons P and Q (Sutherland-Hodgman clipping of Q by P's
/// sides with side provenance), its area, chords, crossings and containment flags.
void intersect_convex(PolygonView p, PolygonView q, Intersection& out) noexcept;

/// Gradient of the overlap area with respect to a translation of Q: Σ_chords w (outward normal of
/// Q times chord length) = Σ w (t_y, −t_x), t = exit − entry.
/// (Inline: it runs once per collision evaluation, on the path to the contact normal.)
inline Vec2 area_gradient_translation_q(const Intersection& x) noexcept {
  Vec2 g = Vec2::Zero();
  for (int c = 0; c < x.n_chords; ++c) {
    const Vec2 t = x.chord[c].exit - x.chord[c].entry;
    g += x.chord[c].weight * Vec2(t.y(), -t.x());
  }
  return g;
}

}  // namespace qusi::geom
