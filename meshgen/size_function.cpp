#include "meshgen/size_function.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace qusi::meshgen {

namespace {
double segment_distance(const geom::Vec2& x, const geom::Vec2& a, const geom::Vec2& b) {
  const geom::Vec2 d = b - a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp((x - a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (a + t * d - x).norm();
}
}  // namespace

SizeFunction::SizeFunction(double far_spacing_m, std::vector<SizeFeature> features,
                           std::vector<GradedSegment> graded)
    : far_(far_spacing_m), min_(far_spacing_m), f_(std::move(features)) {
  for (const SizeFeature& f : f_) {
    min_ = std::min(min_, f.spacing_m);
    lip_ = std::max(lip_, f.growth);
  }
  for (const GradedSegment& s : graded) {
    min_ = std::min(min_, s.spacing_m);
    lip_ = std::max(lip_, s.growth);
  }
  graded_ = SegmentTree(std::move(graded));
}

double SizeFunction::operator()(const geom::Vec2& x) const noexcept {
  double h = far_;
  for (const SizeFeature& f : f_) {
    double d = 0.0;
    const std::size_t n = f.p.size();
    if (f.kind == SizeFeature::Kind::point) {
      d = (x - f.p[0]).norm();
    } else {
      d = std::numeric_limits<double>::infinity();
      const std::size_t m = f.kind == SizeFeature::Kind::polygon ? n : n - 1;
      bool inside = false;
      for (std::size_t k = 0; k < m; ++k) {
        const geom::Vec2& a = f.p[k];
        const geom::Vec2& b = f.p[(k + 1) % n];
        d = std::min(d, segment_distance(x, a, b));
        if (f.kind == SizeFeature::Kind::polygon && (a.y() > x.y()) != (b.y() > x.y()) &&
            x.x() < a.x() + (x.y() - a.y()) / (b.y() - a.y()) * (b.x() - a.x())) {
          inside = !inside;
        }
      }
      if (inside) d = 0.0;
    }
    h = std::min(h, f.spacing_m + f.growth * d);
  }
  return graded_.min_graded(x, h);
}

}  // namespace qusi::meshgen
