// The broad phase (core/model/broad_phase.hpp) finds exactly the pairs brute force finds, for
// random element sets anywhere on the sphere: across the antimeridian, around the poles, in
// random index order, with mixed sizes.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <vector>

#include "core/geom/sphere.hpp"
#include "core/model/broad_phase.hpp"

namespace qusi::model {
namespace {

RC_GTEST_PROP(BroadPhase, CellListEqualsBruteForceAnywhereOnTheSphere, ()) {
  const double radius = geom::kEarthRadius_m;
  // A patch centred at a random point, or at one of the awkward places.
  const int where = *rc::gen::inRange(0, 4);
  double lon0 = *rc::gen::inRange(-1800, 1800) / 10.0;
  double lat0 = *rc::gen::inRange(-890, 890) / 10.0;
  if (where == 1) lon0 = 180.0;                            // antimeridian
  if (where == 2) lat0 = 90.0;                             // north pole
  if (where == 3) lat0 = -89.9;                            // south pole
  const double patch_m = 1e3 * *rc::gen::inRange(1, 200);  // patch half-width
  const int n = *rc::gen::inRange(2, 300);
  std::vector<geom::Vec3> centres;
  std::vector<double> radii;
  const geom::Mat3 enu =
      geom::east_north_up(geom::unit_from_lonlat({geom::deg_to_rad(lon0), geom::deg_to_rad(lat0)}));
  for (int k = 0; k < n; ++k) {
    const double x = patch_m * *rc::gen::inRange(-1000, 1000) / 1000.0;
    const double y = patch_m * *rc::gen::inRange(-1000, 1000) / 1000.0;
    const geom::Vec3 u = (radius * enu.col(2) + x * enu.col(0) + y * enu.col(1)).normalized();
    centres.push_back(radius * u);
    // Sizes spread over a factor 10 so cells hold different numbers of elements.
    radii.push_back(patch_m / std::sqrt(n) * *rc::gen::inRange(5, 50) / 20.0);
  }
  std::vector<std::uint8_t> active;
  if (*rc::gen::arbitrary<bool>()) {
    for (int k = 0; k < n; ++k) active.push_back(*rc::gen::inRange(0, 5) != 0);
  }
  const auto fast = touching_balls(centres, radii, active, BroadPhaseMethod::cell_list);
  const auto slow = touching_balls(centres, radii, active, BroadPhaseMethod::brute_force);
  RC_CLASSIFY(slow.size() > static_cast<std::size_t>(n), "more pairs than elements");
  RC_ASSERT(fast == slow);
}

}  // namespace
}  // namespace qusi::model
