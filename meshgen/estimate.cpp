#include "meshgen/estimate.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

namespace qusi::meshgen {

namespace {

constexpr int kGrid = 64;           // top-level cells per bounding-box side
constexpr int kScan = 8;            // scanlines per cell row for the inside fractions
constexpr double kVariation = 1.3;  // split a cell while max h / min h exceeds this
constexpr int kMaxDepth = 24;
constexpr long kBudget = 400000;  // evaluations of h for the whole estimate

struct Integrator {
  const SizeFunction& h;
  long budget = kBudget;

  /// Integral of 1 / hexagon_area(h) over the cell of centre c and sides sx, sy.
  double cell(const Vec2& c, double sx, double sy, int depth) {
    const Vec2 d(0.5 * sx, 0.5 * sy);
    const std::array<double, 5> v = {h(c), h(c + d), h(c - d), h(c + Vec2(d.x(), -d.y())),
                                     h(c + Vec2(-d.x(), d.y()))};
    budget -= 5;
    const auto [mn, mx] = std::minmax_element(v.begin(), v.end());
    if (*mx > kVariation * *mn && depth < kMaxDepth && budget > 0) {
      double s = 0.0;
      for (int k = 0; k < 4; ++k) {
        const Vec2 q(c.x() + ((k % 2) ? 0.25 : -0.25) * sx, c.y() + ((k / 2) ? 0.25 : -0.25) * sy);
        s += cell(q, 0.5 * sx, 0.5 * sy, depth + 1);
      }
      return s;
    }
    // Midpoint weighted twice against the corners' mean (Simpson-like on a square).
    double corners = 0.0;
    for (std::size_t k = 1; k < 5; ++k) corners += 0.25 / hexagon_area(v[k]);
    return sx * sy * (2.0 / hexagon_area(v[0]) + corners) / 3.0;
  }
};

}  // namespace

MeshEstimate estimate_mesh(const PlanarRegion& region, const SizeFunction& h) {
  MeshEstimate e;
  if (region.rings.empty()) return e;
  const auto [lo, hi] = bounds(region);
  const double w = hi.x() - lo.x(), ht = hi.y() - lo.y();
  if (!(w > 0.0 && ht > 0.0)) return e;
  const double dx = w / kGrid, dy = ht / kGrid, dys = dy / kScan;

  // Crossings of every side with the scanlines y_i = lo.y + (i + 1/2) dys.
  std::vector<std::vector<double>> xs(static_cast<std::size_t>(kGrid) * kScan);
  for (const PlanarRing& r : region.rings) {
    const std::size_t n = r.p.size();
    for (std::size_t k = 0; k < n; ++k) {
      const Vec2& a = r.p[k];
      const Vec2& b = r.p[(k + 1) % n];
      if (a.y() == b.y()) continue;
      const double y0 = std::min(a.y(), b.y()), y1 = std::max(a.y(), b.y());
      const long i0 = std::max(0L, static_cast<long>(std::ceil((y0 - lo.y()) / dys - 0.5)));
      const long i1 = std::min(static_cast<long>(xs.size()) - 1,
                               static_cast<long>(std::ceil((y1 - lo.y()) / dys - 0.5)) - 1);
      for (long i = i0; i <= i1; ++i) {
        const double y = lo.y() + (static_cast<double>(i) + 0.5) * dys;
        if (y < y0 || y >= y1) continue;
        xs[static_cast<std::size_t>(i)].push_back(a.x() +
                                                  (y - a.y()) / (b.y() - a.y()) * (b.x() - a.x()));
      }
    }
  }
  // Inside fraction of each grid cell.
  std::vector<double> frac(static_cast<std::size_t>(kGrid) * kGrid, 0.0);
  for (std::size_t i = 0; i < xs.size(); ++i) {
    std::vector<double>& x = xs[i];
    std::sort(x.begin(), x.end());
    const std::size_t row = i / kScan;
    for (std::size_t k = 0; k + 1 < x.size(); k += 2) {
      const double a = x[k] - lo.x(), b = x[k + 1] - lo.x();
      const int j0 = std::clamp(static_cast<int>(std::floor(a / dx)), 0, kGrid - 1);
      const int j1 = std::clamp(static_cast<int>(std::floor(b / dx)), 0, kGrid - 1);
      for (int j = j0; j <= j1; ++j) {
        const double len = std::min(b, (j + 1) * dx) - std::max(a, j * dx);
        if (len > 0.0) frac[row * kGrid + j] += len / (dx * kScan);
      }
    }
  }
  Integrator in{h};
  for (int r = 0; r < kGrid; ++r) {
    for (int c = 0; c < kGrid; ++c) {
      const double f = std::min(1.0, frac[static_cast<std::size_t>(r) * kGrid + c]);
      if (f <= 0.0) continue;
      const Vec2 centre(lo.x() + (c + 0.5) * dx, lo.y() + (r + 0.5) * dy);
      e.ice_elements += f * in.cell(centre, dx, dy, 0);
    }
  }
  // The band: a strip 3 h wide outside each side holds 3 h len / hexagon_area(h) points.
  for (const PlanarRing& r : region.rings) {
    const std::size_t n = r.p.size();
    for (std::size_t k = 0; k < n; ++k) {
      const Vec2& a = r.p[k];
      const Vec2& b = r.p[(k + 1) % n];
      const double hm = h(0.5 * (a + b));
      e.band_points += 3.0 * hm * (b - a).norm() / hexagon_area(hm);
    }
  }
  // The frame around the augmented box (3 far-field spacings beyond it), one point per spacing.
  const double far = h.max_spacing();
  e.band_points += 2.0 * (w + ht + 24.0 * far) / far;
  e.memory_bytes = (e.ice_elements + e.band_points) * kMeshBytesPerPoint;
  return e;
}

double available_memory_bytes() {
  std::ifstream f("/proc/meminfo");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("MemAvailable:", 0) == 0) {
      std::istringstream in(line.substr(13));
      double kb = 0.0;
      if (in >> kb) return kb * 1024.0;
    }
  }
  return 0.0;
}

}  // namespace qusi::meshgen
