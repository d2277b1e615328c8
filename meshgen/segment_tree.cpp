#include "meshgen/segment_tree.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace qusi::meshgen {

namespace {

using geom::Vec2;

constexpr int kLeafSize = 4;

double segment_distance(const Vec2& x, const Vec2& a, const Vec2& b) noexcept {
  const Vec2 d = b - a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp((x - a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (a + t * d - x).norm();
}

double box_distance(const Vec2& x, const Vec2& lo, const Vec2& hi) noexcept {
  const double dx = std::max({lo.x() - x.x(), 0.0, x.x() - hi.x()});
  const double dy = std::max({lo.y() - x.y(), 0.0, x.y() - hi.y()});
  return std::sqrt(dx * dx + dy * dy);
}

}  // namespace

SegmentTree::SegmentTree(std::vector<GradedSegment> segments) : seg_(std::move(segments)) {
  order_.resize(seg_.size());
  std::iota(order_.begin(), order_.end(), 0);
  if (!seg_.empty()) {
    node_.reserve(2 * seg_.size() / kLeafSize + 2);
    build(0, static_cast<int>(seg_.size()));
  }
}

int SegmentTree::build(int begin, int end) {
  Node n;
  n.lo = seg_[begin].a.cwiseMin(seg_[begin].b);
  n.hi = seg_[begin].a.cwiseMax(seg_[begin].b);
  n.min_s = std::numeric_limits<double>::infinity();
  n.min_g = std::numeric_limits<double>::infinity();
  Vec2 clo = 0.5 * (seg_[begin].a + seg_[begin].b), chi = clo;
  for (int i = begin; i < end; ++i) {
    const GradedSegment& s = seg_[i];
    n.lo = n.lo.cwiseMin(s.a.cwiseMin(s.b));
    n.hi = n.hi.cwiseMax(s.a.cwiseMax(s.b));
    n.min_s = std::min(n.min_s, s.spacing_m);
    n.min_g = std::min(n.min_g, s.growth);
    const Vec2 c = 0.5 * (s.a + s.b);
    clo = clo.cwiseMin(c);
    chi = chi.cwiseMax(c);
  }
  const int id = static_cast<int>(node_.size());
  node_.push_back(n);
  if (end - begin <= kLeafSize) {
    node_[id].begin = begin;
    node_[id].end = end;
    return id;
  }
  // Median split of the midpoints along the longer side of their box; ties by the original
  // index, so that the tree (and the tie rule of nearest()) does not depend on the sort.
  const int axis = (chi.x() - clo.x()) >= (chi.y() - clo.y()) ? 0 : 1;
  std::vector<int> idx(static_cast<std::size_t>(end - begin));
  std::iota(idx.begin(), idx.end(), begin);
  const auto mid_of = [&](int i) { return seg_[i].a[axis] + seg_[i].b[axis]; };
  std::sort(idx.begin(), idx.end(), [&](int p, int q) {
    const double mp = mid_of(p), mq = mid_of(q);
    return mp < mq || (mp == mq && order_[p] < order_[q]);
  });
  std::vector<GradedSegment> s2;
  std::vector<int> o2;
  s2.reserve(idx.size());
  o2.reserve(idx.size());
  for (int i : idx) {
    s2.push_back(seg_[i]);
    o2.push_back(order_[i]);
  }
  std::copy(s2.begin(), s2.end(), seg_.begin() + begin);
  std::copy(o2.begin(), o2.end(), order_.begin() + begin);
  const int mid = begin + (end - begin) / 2;
  const int l = build(begin, mid);
  const int r = build(mid, end);
  node_[id].left = l;
  node_[id].right = r;
  return id;
}

double SegmentTree::min_graded(const Vec2& x, double cap) const noexcept {
  double best = cap;
  if (node_.empty()) return best;
  // Median splits keep the tree balanced: the stack holds at most one sibling per level,
  // log2(size) + 1 entries, far below 128.
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  const auto bound = [&](const Node& n) { return n.min_s + n.min_g * box_distance(x, n.lo, n.hi); };
  while (top > 0) {
    const Node& n = node_[stack[--top]];
    if (bound(n) >= best) continue;
    if (n.left < 0) {
      for (int i = n.begin; i < n.end; ++i) {
        const GradedSegment& s = seg_[i];
        // The distance only matters while s + g d can still beat the best.
        if (s.spacing_m >= best) continue;
        best = std::min(best, s.spacing_m + s.growth * segment_distance(x, s.a, s.b));
      }
      continue;
    }
    // Nearer child last, so that it is searched first and tightens the bound.
    const double bl = bound(node_[n.left]), br = bound(node_[n.right]);
    const int first = bl <= br ? n.left : n.right, second = bl <= br ? n.right : n.left;
    stack[top++] = second;
    stack[top++] = first;
  }
  return best;
}

int SegmentTree::nearest(const Vec2& x) const noexcept {
  if (node_.empty()) return -1;
  double best = std::numeric_limits<double>::infinity();
  int best_i = -1;
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = node_[stack[--top]];
    if (box_distance(x, n.lo, n.hi) > best) continue;
    if (n.left < 0) {
      for (int i = n.begin; i < n.end; ++i) {
        const double d = segment_distance(x, seg_[i].a, seg_[i].b);
        if (d < best || (d == best && order_[i] < best_i)) {
          best = d;
          best_i = order_[i];
        }
      }
      continue;
    }
    const double dl = box_distance(x, node_[n.left].lo, node_[n.left].hi);
    const double dr = box_distance(x, node_[n.right].lo, node_[n.right].hi);
    stack[top++] = dl <= dr ? n.right : n.left;
    stack[top++] = dl <= dr ? n.left : n.right;
  }
  return best_i;
}

}  // namespace qusi::meshgen
