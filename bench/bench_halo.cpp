// Halo of a domain decomposition along a space-filling curve (docs/scaling.md), measured on the
// bonded hexagon sheet of the scale case cases/sheet-1m.toml (10^6 elements) and the same sheet at
// 316 x 316 ≈ 1e5. The elements are ordered along a curve (Hilbert, Morton, or the builder's
// row-major order), the order is cut into P contiguous ranges of equal size, and for each P it
// prints, per rank (mean and max over ranks):
//   halo      elements of other ranks within candidate distance of one of the rank's elements:
//             |c_a − c_b| ≤ r_a + r_b + skin (bounding radii and World::skin_m(), the test of
//             World::refresh_candidates), i.e. every element whose state a rank needs to evaluate
//             its own contacts
//   halo/own  halo fraction
//   nbrs      ranks a rank exchanges with (messages per exchange)
//   x-bonds, x-cand   bonds and collision candidates whose two elements are on different ranks
//   B/step    bytes a rank receives per step: 7 doubles (q, Ω) per halo element, plus, when each
//             cross-rank contact is evaluated once by the rank of its element i and the wrench on
//             j is sent back, 3 doubles (F_x, F_y, τ in j's frame) per cross-rank contact of which
//             the rank owns j (columns "state" and "+wrench"; evaluating cross-rank contacts on
//             both sides instead needs no wrench message)
// and the time to build the world and to refresh its candidates once. It measures; it never
// asserts. Run:
//   build/release/bench/bench_halo            # 1e5 and 1e6
//   build/release/bench/bench_halo 316        # one size: rows = cols = 316
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "cases/case_config.hpp"
#include "core/geom/quaternion.hpp"
#include "core/geom/sfc.hpp"
#include "core/model/broad_phase.hpp"
#include "core/model/world.hpp"

namespace {

using namespace qusi;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double peak_rss_MB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

struct Stats {
  double mean = 0.0;
  double max = 0.0;
};

Stats stats(const std::vector<double>& v) {
  Stats s;
  for (double x : v) {
    s.mean += x;
    s.max = std::max(s.max, x);
  }
  s.mean /= static_cast<double>(v.size());
  return s;
}

void measure(int n_side) {
  cases::CaseConfig config =
      cases::read_case_file(std::filesystem::path(QUSI_SOURCE_DIR) / "cases/sheet-1m.toml");
  config.elements.lattice.rows = n_side;
  config.elements.lattice.cols = n_side;
  const Clock::time_point t0 = Clock::now();
  model::World world(cases::make_world_spec(config));
  const double build_s = seconds_since(t0);
  const model::Vector y0 = world.initial_state();
  const Clock::time_point t1 = Clock::now();
  world.refresh_candidates(0.0, y0);
  const double refresh_s = seconds_since(t1);
  const int n = world.size();
  std::printf("\n## %d x %d = %d elements\n\n", n_side, n_side, n);
  std::printf(
      "world built in %.2f s (case file to bonds and candidates), one candidate refresh "
      "%.3f s, %zu bonds, %zu collision candidates, skin %.1f m, stiffest contact omega "
      "%.4f rad/s, peak RSS so far %.0f MB\n\n",
      build_s, refresh_s, world.bonds().size(), world.collisions().size(), world.skin_m(),
      std::sqrt(world.max_stiffness_rate2()), peak_rss_MB());

  // Every pair within candidate distance (bonded or not), once.
  const double radius = world.params().planet.radius_m;
  std::vector<geom::Vec3> units(n), centres(n);
  std::vector<double> reach(n);
  for (int e = 0; e < n; ++e) {
    units[e] = geom::centroid_unit(world.element(e).attitude0);
    centres[e] = radius * units[e];
    reach[e] = world.body(e).bounding_radius_m + 0.5 * world.skin_m();
  }
  std::vector<std::pair<int, int>> near;
  model::visit_touching_balls(centres, reach, [&](int a, int b) {
    near.emplace_back(a, b);
    return true;
  });

  struct Ordering {
    const char* name;
    std::vector<int> order;
  };
  std::vector<Ordering> orderings;
  orderings.push_back({"hilbert", geom::sfc_order(units, geom::SfcCurve::hilbert)});
  orderings.push_back({"morton", geom::sfc_order(units, geom::SfcCurve::morton)});
  std::vector<int> rows(n);
  for (int e = 0; e < n; ++e) rows[e] = e;
  orderings.push_back({"row-major", std::move(rows)});

  std::printf(
      "| order | P | own | halo mean | halo max | halo/own mean | halo/own max | nbrs max "
      "| x-bonds/rank max | x-cand/rank max | x-bonds total | x-cand total | state B/step "
      "max | +wrench B/step max |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Ordering& o : orderings) {
    std::vector<int> position(n);
    for (int k = 0; k < n; ++k) position[o.order[k]] = k;
    for (int p : {2, 4, 8, 16, 64}) {
      // Rank r owns curve positions [r n / P, (r + 1) n / P).
      std::vector<int> rank(n);
      for (int e = 0; e < n; ++e) {
        rank[e] = static_cast<int>(std::int64_t{position[e]} * p / n);
      }
      std::vector<std::pair<int, int>> halo;  // (rank, element of another rank)
      for (const auto& [a, b] : near) {
        if (rank[a] == rank[b]) continue;
        halo.emplace_back(rank[a], b);
        halo.emplace_back(rank[b], a);
      }
      std::sort(halo.begin(), halo.end());
      halo.erase(std::unique(halo.begin(), halo.end()), halo.end());
      std::vector<double> own(p, 0.0), halo_n(p, 0.0), frac(p), xb(p, 0.0), xc(p, 0.0),
          wrench_in(p, 0.0), bytes(p), bytes_w(p);
      std::vector<std::vector<std::uint8_t>> nbr(p, std::vector<std::uint8_t>(p, 0));
      for (int e = 0; e < n; ++e) own[rank[e]] += 1.0;
      for (const auto& [r, e] : halo) {
        halo_n[r] += 1.0;
        nbr[r][rank[e]] = 1;
      }
      double xb_total = 0.0, xc_total = 0.0;
      const auto cross = [&](int i, int j, std::vector<double>& per_rank, double& total) {
        if (rank[i] == rank[j]) return;
        per_rank[rank[i]] += 1.0;
        per_rank[rank[j]] += 1.0;
        wrench_in[rank[j]] += 1.0;  // evaluated by rank(i), e_j's wrench sent to rank(j)
        total += 1.0;
      };
      for (const model::BondContact& b : world.bonds()) cross(b.i, b.j, xb, xb_total);
      for (const model::CollisionContact& c : world.collisions()) cross(c.i, c.j, xc, xc_total);
      std::vector<double> nbrs(p, 0.0);
      for (int r = 0; r < p; ++r) {
        frac[r] = halo_n[r] / own[r];
        for (int q = 0; q < p; ++q) nbrs[r] += nbr[r][q];
        bytes[r] = 7.0 * 8.0 * halo_n[r];
        bytes_w[r] = bytes[r] + 3.0 * 8.0 * wrench_in[r];
      }
      std::printf(
          "| %s | %d | %.0f | %.0f | %.0f | %.4f | %.4f | %.0f | %.0f | %.0f | %.0f | %.0f "
          "| %.0f | %.0f |\n",
          o.name, p, stats(own).mean, stats(halo_n).mean, stats(halo_n).max, stats(frac).mean,
          stats(frac).max, stats(nbrs).max, stats(xb).max, stats(xc).max, xb_total, xc_total,
          stats(bytes).max, stats(bytes_w).max);
    }
  }
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1) {
    measure(std::atoi(argv[1]));
  } else {
    measure(316);
    measure(1000);
  }
  std::printf("\npeak RSS %.0f MB\n", peak_rss_MB());
  return 0;
}
