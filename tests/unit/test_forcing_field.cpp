// Forcing fields (core/model/forcing_field.hpp): gridded interpolation (exact for fields linear
// in lon, lat and t; node values; periodic seam; antimeridian; out-of-box and bad-file errors),
// the analytic eddy and shear fields, the turning angle and the factory.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "core/geom/sphere.hpp"
#include "core/model/errors.hpp"
#include "core/model/forcing_field.hpp"
#include "core/model/h5.hpp"
#include "core/model/h5_fixed_string.hpp"
#include "tests/support/errors.hpp"

namespace qusi::model {
namespace {

namespace fs = std::filesystem;
using geom::deg_to_rad;
using geom::kEarthRadius_m;

Vec3 at(double lon_deg, double lat_deg) {
  return geom::unit_from_lonlat({deg_to_rad(lon_deg), deg_to_rad(lat_deg)});
}

using qusi::testing::input_error_of;

std::vector<double> linspace(double a, double b, std::size_t n) {
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = a + (b - a) * static_cast<double>(i) / static_cast<double>(n - 1);
  }
  return x;
}

// Ascending nodes from a to b with random spacing (each cell 0.5..1.5 of the mean).
std::vector<double> jittered(double a, double b, std::size_t n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> step(0.5, 1.5);
  std::vector<double> x{0.0};
  for (std::size_t i = 1; i < n; ++i) x.push_back(x.back() + step(rng));
  for (double& v : x) v = a + (b - a) * v / x.back();
  x.back() = b;
  return x;
}

using Fn = std::function<double(double lon_deg, double lat_deg, double t_s)>;

GridData sampled_grid(std::vector<double> lon, std::vector<double> lat, std::vector<double> t,
                      const Fn& fu, const Fn& fv) {
  GridData d;
  d.lon_deg = std::move(lon);
  d.lat_deg = std::move(lat);
  d.time_s = std::move(t);
  for (const double tk : d.time_s) {
    for (const double la : d.lat_deg) {
      for (const double lo : d.lon_deg) {
        d.u.push_back(fu(lo, la, tk));
        d.v.push_back(fv(lo, la, tk));
      }
    }
  }
  return d;
}

// Bilinear interpolation reproduces a + b·lon + c·lat + d·lon·lat exactly; linear time
// interpolation reproduces a linear function of t.
const Fn kU = [](double lo, double la, double t) {
  return 3.0 + 0.7 * lo - 1.3 * la + 0.01 * lo * la + 2e-3 * t;
};
const Fn kV = [](double lo, double la, double t) { return -2.0 + 0.2 * lo + 0.5 * la - 1e-3 * t; };

class ForcingFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("qusi_forcing_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Writes a file in the documented layout through the adapter; edit(f) may then spoil it.
  fs::path write(const std::string& name, const GridData& d,
                 const std::function<void(h5::File&)>& edit = {}) const {
    const fs::path p = dir_ / name;
    h5::File f = h5::File::create(p);
    f.write_dataset("lon_deg", d.lon_deg, {d.lon_deg.size()});
    f.write_dataset("lat_deg", d.lat_deg, {d.lat_deg.size()});
    f.write_dataset("time_s", d.time_s, {d.time_s.size()});
    const h5::Shape shape{d.time_s.size(), d.lat_deg.size(), d.lon_deg.size()};
    h5::write_fixed_string_attribute(f.write_dataset("u", d.u, shape), "units", "m s-1");
    h5::write_fixed_string_attribute(f.write_dataset("v", d.v, shape), "units", "m/s");
    if (edit) edit(f);
    return p;
  }

  fs::path dir_;
};

struct LinearCase {
  const char* name;
  std::function<std::vector<double>(std::mt19937_64&)> lon;
  std::function<std::vector<double>(std::mt19937_64&)> lat;
  bool uniform;
};

// Values are O(100); a point's lon/lat round trip through a unit vector moves it by ~1e-13°,
// and the bilinear sum rounds at ~1e-14 relative, so 1e-10 leaves a margin of ~1000 while a
// wrong cell or weight errs by ≥ 1e-3.
constexpr double kLinearTol = 1e-10;

TEST_F(ForcingFileTest, BilinearReproducesLinearFieldsExactly) {
  const std::vector<LinearCase> cases{
      {"uniform regional", [](auto&) { return linspace(10.0, 40.0, 13); },
       [](auto&) { return linspace(50.0, 75.0, 11); }, true},
      {"non-uniform regional", [](auto& r) { return jittered(-30.0, 5.0, 9, r); },
       [](auto& r) { return jittered(-80.0, -40.0, 7, r); }, false},
      {"across the antimeridian, 0..360 convention",
       [](auto&) { return linspace(170.0, 200.0, 31); },
       [](auto&) { return linspace(60.0, 70.0, 21); }, true},
      {"across the antimeridian, below -180",
       [](auto& r) { return jittered(-200.0, -160.0, 8, r); },
       [](auto& r) { return jittered(0.0, 89.0, 6, r); }, false},
      {"pole to pole", [](auto&) { return linspace(-10.0, 10.0, 3); },
       [](auto&) { return linspace(-90.0, 90.0, 7); }, true},
  };
  std::mt19937_64 rng(20261214);
  for (const LinearCase& c : cases) {
    SCOPED_TRACE(c.name);
    const GridData d = sampled_grid(c.lon(rng), c.lat(rng), {0.0}, kU, kV);
    const auto [lo0, lo1] = std::pair(d.lon_deg.front(), d.lon_deg.back());
    const auto [la0, la1] = std::pair(d.lat_deg.front(), d.lat_deg.back());
    const GriddedField field =
        load_gridded_field(write("linear.h5", d), FieldQuantity::velocity, "wind");
    fs::remove(dir_ / "linear.h5");
    EXPECT_EQ(field.lon_axis().uniform, c.uniform);
    EXPECT_EQ(field.lat_axis().uniform, c.uniform);
    EXPECT_FALSE(field.periodic_in_lon());
    std::uniform_real_distribution<double> ulon(lo0, lo1);
    std::uniform_real_distribution<double> ulat(la0, la1);
    for (int n = 0; n < 2000; ++n) {
      const double lo = ulon(rng);
      const double la = ulat(rng);
      const Vec2 w = field.sample_en(at(lo, la), 0.0);
      ASSERT_NEAR(w.x(), kU(lo, la, 0.0), kLinearTol) << "lon " << lo << " lat " << la;
      ASSERT_NEAR(w.y(), kV(lo, la, 0.0), kLinearTol) << "lon " << lo << " lat " << la;
    }
  }
}

TEST_F(ForcingFileTest, LinearInTimeBetweenRecordsAndHeldOutside) {
  const std::vector<double> times{-600.0, 0.0, 3000.0, 3600.0, 7200.0};  // non-uniform
  const GridData d = sampled_grid(linspace(0.0, 20.0, 5), linspace(40.0, 50.0, 3), times, kU, kV);
  const GriddedField field =
      load_gridded_field(write("time.h5", d), FieldQuantity::velocity, "ocean");
  EXPECT_FALSE(field.time_axis().uniform);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ut(times.front(), times.back());
  for (int n = 0; n < 500; ++n) {
    const double t = ut(rng);
    const Vec2 w = field.sample_en(at(7.3, 44.1), t);
    ASSERT_NEAR(w.x(), kU(7.3, 44.1, t), kLinearTol) << t;
    ASSERT_NEAR(w.y(), kV(7.3, 44.1, t), kLinearTol) << t;
  }
  // Outside the records the end record holds.
  for (const double t : {-1e9, -601.0}) {
    EXPECT_NEAR(field.sample_en(at(7.3, 44.1), t).x(), kU(7.3, 44.1, -600.0), kLinearTol);
  }
  for (const double t : {7200.5, 1e12}) {
    EXPECT_NEAR(field.sample_en(at(7.3, 44.1), t).y(), kV(7.3, 44.1, 7200.0), kLinearTol);
  }
  // A single record is constant in time.
  const GridData one =
      sampled_grid(linspace(0.0, 20.0, 5), linspace(40.0, 50.0, 3), {100.0}, kU, kV);
  const GriddedField still = GriddedField(one, "memory", "wind");
  for (const double t : {-1e6, 100.0, 1e6}) {
    EXPECT_NEAR(still.sample_en(at(3.0, 41.0), t).x(), kU(3.0, 41.0, 100.0), kLinearTol);
  }
}

// Arbitrary (non-smooth) data: at a node and a record time the stored value comes back. Values
// are within ±20 and cells ≥ 0.5°: the ~1e-13° conversion offset changes them by < 1e-11.
TEST(GriddedField, NodeValuesEqualStoredValues) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> value(-20.0, 20.0);
  GridData d;
  d.lon_deg = jittered(-179.0, 179.0, 17, rng);  // periodic: the 2° gap is below the spacing
  d.lat_deg = jittered(-60.0, 85.0, 9, rng);
  d.time_s = {0.0, 10.0, 25.0};
  for (std::size_t n = 0; n < 3 * 9 * 17; ++n) {
    d.u.push_back(value(rng));
    d.v.push_back(value(rng));
  }
  const GriddedField field(d, "memory", "wind");
  EXPECT_TRUE(field.periodic_in_lon());
  for (std::size_t k = 0; k < 3; ++k) {
    for (std::size_t j = 0; j < 9; ++j) {
      for (std::size_t i = 0; i < 17; ++i) {
        const std::size_t n = (k * 9 + j) * 17 + i;
        const Vec2 w = field.sample_en(at(d.lon_deg[i], d.lat_deg[j]), d.time_s[k]);
        ASSERT_NEAR(w.x(), d.u[n], 1e-11) << k << " " << j << " " << i;
        ASSERT_NEAR(w.y(), d.v[n], 1e-11) << k << " " << j << " " << i;
      }
    }
  }
}

TEST(GriddedField, GlobalGridIsPeriodicAcrossTheSeam) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> value(-10.0, 10.0);
  const std::size_t nlon = 144;
  const std::size_t nlat = 17;
  const std::vector<double> lon = linspace(0.0, 357.5, nlon);
  const std::vector<double> lat = linspace(-80.0, 80.0, nlat);
  GridData d{lon, lat, {0.0}, {}, {}, {}};
  for (std::size_t n = 0; n < nlon * nlat; ++n) {
    d.u.push_back(value(rng));
    d.v.push_back(value(rng));
  }
  const GriddedField field(d, "global", "wind");
  ASSERT_TRUE(field.periodic_in_lon());
  const std::size_t j = 11;  // latitude 30
  const auto u = [&](std::size_t i) { return d.u[j * nlon + i]; };
  // Inside the wrap cell (357.5° .. 360°), from either side of the antimeridian convention.
  // Tolerance: values ±10, the lon round trip error ~1e-13° over a 2.5° cell.
  for (const double lo : {358.75, -1.25}) {
    EXPECT_NEAR(field.sample_en(at(lo, 30.0), 0.0).x(), 0.5 * u(143) + 0.5 * u(0), 1e-12) << lo;
  }
  EXPECT_NEAR(field.sample_en(at(359.5, 30.0), 0.0).x(), 0.2 * u(143) + 0.8 * u(0), 1e-12);
  EXPECT_NEAR(field.sample_en(at(0.0, 30.0), 0.0).x(), u(0), 1e-12);
  EXPECT_NEAR(field.sample_en(at(-2.5, 30.0), 0.0).x(), u(143), 1e-12);

  // The same field stored with -180..177.5 longitudes (columns rolled by 72) and with the first
  // column repeated at 360° sample identically everywhere.
  GridData rolled{linspace(-180.0, 177.5, nlon), lat, {0.0}, {}, {}, {}};
  GridData repeated{linspace(0.0, 360.0, nlon + 1), lat, {0.0}, {}, {}, {}};
  for (std::size_t jj = 0; jj < nlat; ++jj) {
    for (std::size_t i = 0; i < nlon; ++i) {
      const std::size_t src = jj * nlon + (i + 72) % nlon;
      rolled.u.push_back(d.u[src]);
      rolled.v.push_back(d.v[src]);
    }
    for (std::size_t i = 0; i <= nlon; ++i) {
      repeated.u.push_back(d.u[jj * nlon + i % nlon]);
      repeated.v.push_back(d.v[jj * nlon + i % nlon]);
    }
  }
  const GriddedField field_rolled(rolled, "rolled", "wind");
  const GriddedField field_repeated(repeated, "repeated", "wind");
  EXPECT_TRUE(field_rolled.periodic_in_lon());
  EXPECT_TRUE(field_repeated.periodic_in_lon());
  std::uniform_real_distribution<double> ulon(-540.0, 540.0);
  std::uniform_real_distribution<double> ulat(-80.0, 80.0);
  for (int n = 0; n < 2000; ++n) {
    const Vec3 p = at(ulon(rng), ulat(rng));
    const Vec2 w = field.sample_en(p, 0.0);
    // 1e-12: the same bilinear sum, with the point's offset rounded in another window.
    ASSERT_LT((field_rolled.sample_en(p, 0.0) - w).norm(), 1e-12);
    ASSERT_LT((field_repeated.sample_en(p, 0.0) - w).norm(), 1e-12);
  }

  // A gap wider than the grid spacing is a regional grid, not a periodic one.
  GridData gap{linspace(0.0, 350.0, 141), lat, {0.0}, {}, {}, {}};
  gap.u.assign(141 * nlat, 1.0);
  gap.v.assign(141 * nlat, 1.0);
  const GriddedField regional(gap, "gap.h5", "wind");
  EXPECT_FALSE(regional.periodic_in_lon());
  EXPECT_THROW((void)regional.sample_en(at(355.0, 0.0), 0.0), InputError);
}

TEST(GriddedField, AntimeridianPointsMapIntoTheGridWindow) {
  const GridData d =
      sampled_grid(linspace(170.0, 200.0, 7), linspace(60.0, 70.0, 3), {0.0}, kU, kV);
  const GriddedField field(d, "bering.h5", "wind");
  // -175° is 185° in the grid's window.
  EXPECT_NEAR(field.sample_en(at(-175.0, 65.0), 0.0).x(), kU(185.0, 65.0, 0.0), kLinearTol);
  EXPECT_NEAR(field.sample_en(at(185.0, 65.0), 0.0).y(), kV(185.0, 65.0, 0.0), kLinearTol);
  EXPECT_NEAR(field.sample_en(at(-190.0, 61.0), 0.0).x(), kU(170.0, 61.0, 0.0), kLinearTol);
}

TEST(GriddedField, PointsOutsideTheBoxAreErrorsNamingThePoint) {
  const GridData d = sampled_grid(linspace(10.0, 40.0, 7), linspace(50.0, 60.0, 3), {0.0}, kU, kV);
  const GriddedField field(d, "box.h5", "ocean");
  const std::string north = input_error_of([&] { (void)field.sample_en(at(20.0, 61.0), 0.0); });
  for (const char* part : {"ocean", "box.h5", "lon 20", "lat 61"}) {
    EXPECT_NE(north.find(part), std::string::npos) << north;
  }
  const std::string east = input_error_of([&] { (void)field.sample_en(at(45.0, 55.0), 0.0); });
  EXPECT_NE(east.find("lon 45"), std::string::npos) << east;
  EXPECT_NE(east.find("not periodic"), std::string::npos) << east;
  EXPECT_THROW((void)field.sample_en(at(9.99, 55.0), 0.0), InputError);
  EXPECT_THROW((void)field.sample_en(at(20.0, 49.99), 0.0), InputError);
  // The corners themselves are inside.
  EXPECT_NEAR(field.sample_en(at(10.0, 50.0), 0.0).x(), kU(10.0, 50.0, 0.0), kLinearTol);
  EXPECT_NEAR(field.sample_en(at(40.0, 60.0), 0.0).x(), kU(40.0, 60.0, 0.0), kLinearTol);
}

// A mask (GridData::valid) drops nodes out of the bilinear weights: the weights of the valid
// nodes are renormalised, a masked node's value (even a NaN fill) is never used, a cell of
// masked nodes is an error naming the point and the record (or zero with MaskedPoints::zero),
// and a mask of the wrong size is refused.
TEST(GriddedField, MaskedNodesDropOutOfTheWeights) {
  // 2 x 2 nodes, two records 100 s apart. Record 0: u = 1, 2 (south row), 3, NaN (north row,
  // the NaN masked). Record 1: every node masked.
  GridData d{{0.0, 1.0},
             {0.0, 1.0},
             {0.0, 100.0},
             {1.0, 2.0, 3.0, std::nan(""), 9.0, 9.0, 9.0, 9.0},
             std::vector<double>(8, 0.0),
             {1, 1, 1, 0, 0, 0, 0, 0}};
  const GriddedField f(d, "m.h5", "ocean");
  const auto at = [](double lon, double lat) {
    return geom::unit_from_lonlat({geom::deg_to_rad(lon), geom::deg_to_rad(lat)});
  };
  // Centre: weights 1/4 each; the masked one drops, the others become 1/3.
  EXPECT_NEAR(f.sample_en(at(0.5, 0.5), 0.0).x(), (1.0 + 2.0 + 3.0) / 3.0, 1e-12);
  EXPECT_NEAR(f.sample_en(at(0.0, 0.0), 0.0).x(), 1.0, 1e-12);
  // (0.75, 0.25): weights 0.1875 (SW, 1), 0.5625 (SE, 2), 0.0625 (NW, 3), 0.1875 (NE, masked).
  EXPECT_NEAR(f.sample_en(at(0.75, 0.25), 0.0).x(),
              (0.1875 * 1.0 + 0.5625 * 2.0 + 0.0625 * 3.0) / (0.1875 + 0.5625 + 0.0625), 1e-12);
  // Record 1 has no valid node: an error at its time and between the records.
  for (const double t : {100.0, 50.0}) {
    const std::string m = input_error_of([&] { (void)f.sample_en(at(0.5, 0.5), t); });
    EXPECT_NE(m.find("ocean: point (lon 0.5 deg, lat 0.5 deg) has no valid grid node around it "
                     "in record 1 of 'm.h5'"),
              std::string::npos)
        << m;
  }
  const GriddedField z(d, "m.h5", "ocean", MaskedPoints::zero);
  EXPECT_EQ(z.sample_en(at(0.5, 0.5), 100.0), Vec2(0.0, 0.0));
  EXPECT_NEAR(z.sample_en(at(0.5, 0.5), 50.0).x(), 0.5 * 2.0, 1e-12);  // half of record 0
  d.valid.pop_back();
  const std::string size = input_error_of([&] { (void)GriddedField(d, "m.h5", "ocean"); });
  EXPECT_NE(size.find("has a mask of 7 flags"), std::string::npos) << size;
}

TEST(GriddedField, AxesLocateTheCellHoldingEachPoint) {
  std::mt19937_64 rng(5);
  // Longitudes within 1e-7 of a step of uniform (as rounding to stored decimals leaves them):
  // still located in O(1), and the guess is corrected against the actual nodes.
  std::uniform_real_distribution<double> wiggle(-1e-7, 1e-7);
  std::vector<double> lon = linspace(-30.0, 30.0, 241);
  for (std::size_t i = 1; i + 1 < lon.size(); ++i) lon[i] += 0.25 * wiggle(rng);
  const std::vector<double> lat = jittered(0.0, 60.0, 40, rng);
  GridData d{lon, lat, {0.0}, {}, {}, {}};
  d.u.assign(lon.size() * lat.size(), 0.0);
  d.v = d.u;
  const GriddedField field(d, "memory", "wind");
  ASSERT_TRUE(field.lon_axis().uniform);
  ASSERT_FALSE(field.lat_axis().uniform);
  for (const GriddedField::Axis* axis : {&field.lon_axis(), &field.lat_axis()}) {
    const std::vector<double>& nodes = axis->nodes;
    // The delicate points: each node and points 1e-9 of a cell to either side of it.
    std::vector<double> xs;
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const double h = 1e-9 * (nodes.back() - nodes.front()) / static_cast<double>(nodes.size());
      xs.push_back(nodes[i]);
      if (i > 0) xs.push_back(nodes[i] - h);
      if (i + 1 < nodes.size()) xs.push_back(nodes[i] + h);
    }
    std::uniform_real_distribution<double> ux(nodes.front(), nodes.back());
    for (int n = 0; n < 5000; ++n) xs.push_back(ux(rng));
    for (const double x : xs) {
      const std::size_t i = axis->cell(x);
      ASSERT_LT(i + 1, nodes.size());
      ASSERT_LE(nodes[i], x) << x;
      ASSERT_LE(x, nodes[i + 1]) << x;
    }
  }
}

TEST_F(ForcingFileTest, BadFilesNameTheFileAndTheDataset) {
  const GridData good =
      sampled_grid(linspace(0.0, 10.0, 3), linspace(0.0, 5.0, 2), {0.0, 60.0}, kU, kV);
  struct Case {
    const char* name;
    std::function<GridData()> data;
    FieldQuantity quantity;
    std::vector<std::string> expect;  // parts of the message besides the file name
  };
  const auto with = [&](auto change) {
    return [=] {
      GridData d = good;
      change(d);
      return d;
    };
  };
  const std::vector<Case> cases{
      {"lat_descending.h5",
       with([](GridData& d) {
         d.lat_deg = {5.0, 0.0};
       }),
       FieldQuantity::velocity,
       {"/lat_deg", "ascending"}},
      {"lon_repeated.h5",
       with([](GridData& d) {
         d.lon_deg = {0.0, 5.0, 5.0};
       }),
       FieldQuantity::velocity,
       {"/lon_deg", "ascending"}},
      {"lon_one.h5",
       with([](GridData& d) {
         d.lon_deg = {0.0};
         d.u.resize(4);
         d.v.resize(4);
       }),
       FieldQuantity::velocity,
       {"/lon_deg", "at least 2"}},
      {"lon_too_wide.h5",
       with([](GridData& d) {
         d.lon_deg = {-180.0, 0.0, 180.5};
       }),
       FieldQuantity::velocity,
       {"/lon_deg", "360"}},
      {"lat_beyond_pole.h5",
       with([](GridData& d) {
         d.lat_deg = {80.0, 91.0};
       }),
       FieldQuantity::velocity,
       {"/lat_deg", "[-90, 90]"}},
      {"time_empty.h5",
       with([](GridData& d) {
         d.time_s = {};
         d.u.clear();
         d.v.clear();
       }),
       FieldQuantity::velocity,
       {"/time_s", "at least 1"}},
      {"time_descending.h5",
       with([](GridData& d) {
         d.time_s = {60.0, 0.0};
       }),
       FieldQuantity::velocity,
       {"/time_s", "ascending"}},
      {"v_nan.h5",
       with([](GridData& d) { d.v[7] = std::nan(""); }),
       FieldQuantity::velocity,
       {"/v", "[1, 0, 1]", "not finite"}},
      {"slope_units.h5", [&] { return good; }, FieldQuantity::slope, {"/u", "units", "'1'"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path p = write(c.name, c.data());
    const std::string msg = input_error_of([&] { (void)load_gridded_field(p, c.quantity, "w"); });
    EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
    for (const std::string& part : c.expect) EXPECT_NE(msg.find(part), std::string::npos) << msg;
  }

  // Shape, rank and attribute errors written directly.
  const auto spoil = [&](const std::string& name, const std::function<void(h5::File&)>& make) {
    const fs::path p = dir_ / name;
    h5::File f = h5::File::create(p);
    f.write_dataset("lon_deg", good.lon_deg, {3});
    f.write_dataset("lat_deg", good.lat_deg, {2});
    f.write_dataset("time_s", good.time_s, {2});
    make(f);
    f.close();
    return input_error_of([&] { (void)load_gridded_field(p, FieldQuantity::velocity, "w"); });
  };
  const std::string transposed = spoil("transposed.h5", [&](h5::File& f) {
    h5::write_fixed_string_attribute(f.write_dataset("u", good.u, {2, 3, 2}), "units", "m s-1");
    h5::write_fixed_string_attribute(f.write_dataset("v", good.v, {2, 2, 3}), "units", "m s-1");
  });
  EXPECT_NE(transposed.find("transposed.h5"), std::string::npos) << transposed;
  EXPECT_NE(transposed.find("/u"), std::string::npos) << transposed;
  EXPECT_NE(transposed.find("[2, 3, 2]"), std::string::npos) << transposed;
  EXPECT_NE(transposed.find("[2, 2, 3]"), std::string::npos) << transposed;
  const std::string flat = spoil("flat.h5", [&](h5::File& f) {
    h5::write_fixed_string_attribute(f.write_dataset("u", good.u, {2, 6}), "units", "m s-1");
  });
  EXPECT_NE(flat.find("/u"), std::string::npos) << flat;
  EXPECT_NE(flat.find("rank"), std::string::npos) << flat;
  const std::string no_units = spoil("no_units.h5", [&](h5::File& f) {
    f.write_dataset("u", good.u, {2, 2, 3});
    f.write_dataset("v", good.v, {2, 2, 3});
  });
  EXPECT_NE(no_units.find("/u"), std::string::npos) << no_units;
  EXPECT_NE(no_units.find("'units'"), std::string::npos) << no_units;
  const std::string km_h = spoil("km_h.h5", [&](h5::File& f) {
    h5::write_fixed_string_attribute(f.write_dataset("u", good.u, {2, 2, 3}), "units", "m s-1");
    h5::write_fixed_string_attribute(f.write_dataset("v", good.v, {2, 2, 3}), "units", "km/h");
  });
  EXPECT_NE(km_h.find("/v"), std::string::npos) << km_h;
  EXPECT_NE(km_h.find("km/h"), std::string::npos) << km_h;
  const std::string no_u = spoil("no_u.h5", [&](h5::File& f) { (void)f; });
  EXPECT_NE(no_u.find("no_u.h5"), std::string::npos) << no_u;
  EXPECT_NE(no_u.find("/u"), std::string::npos) << no_u;
  const std::string no_v = spoil("no_v.h5", [&](h5::File& f) {
    h5::write_fixed_string_attribute(f.write_dataset("u", good.u, {2, 2, 3}), "units", "m s-1");
  });
  EXPECT_NE(no_v.find("no_v.h5"), std::string::npos) << no_v;
  EXPECT_NE(no_v.find("/v"), std::string::npos) << no_v;
  EXPECT_NE(no_v.find("no such dataset"), std::string::npos) << no_v;

  // A slope file declares units "1" and loads as a slope.
  const fs::path slope = write("slope.h5", good, [](h5::File& f) {
    h5::write_fixed_string_attribute(f.open_dataset("u"), "units", "1");
    h5::write_fixed_string_attribute(f.open_dataset("v"), "units", "1");
  });
  EXPECT_EQ(load_gridded_field(slope, FieldQuantity::slope, "slope").time_count(), 2u);
}

// ---- analytic fields ---------------------------------------------------------------------------

// The point at great-circle distance r_m from c along the initial bearing (clockwise from north).
Vec3 offset(const Vec3& c, double r_m, double bearing_rad) {
  const geom::Mat3 enu = geom::east_north_up(c);
  const Vec3 dir = std::cos(bearing_rad) * enu.col(1) + std::sin(bearing_rad) * enu.col(0);
  const double theta = r_m / kEarthRadius_m;
  return std::cos(theta) * c + std::sin(theta) * dir;
}

// Global vector of east/north components at p.
Vec3 global(const Vec3& p, const Vec2& en) {
  const geom::Mat3 enu = geom::east_north_up(p);
  return en.x() * enu.col(0) + en.y() * enu.col(1);
}

FieldConfig eddy_config(double lon_deg, double lat_deg, EddySense sense, EddyProfile profile) {
  FieldConfig c;
  c.label = "ocean";
  c.kind = FieldKind::eddy;
  c.eddy = {lon_deg, lat_deg, 50e3, 0.4, sense, profile};
  return c;
}

TEST(EddyField, SpeedPeaksAtTheCoreRadius) {
  for (const EddyProfile profile : {EddyProfile::gaussian, EddyProfile::rankine}) {
    SCOPED_TRACE(to_string(profile));
    const ForcingField eddy =
        make_forcing_field(eddy_config(30.0, 70.0, EddySense::cyclonic, profile));
    const Vec3 c = at(30.0, 70.0);
    double best_r = 0.0;
    double best_speed = 0.0;
    for (int k = 1; k <= 5000; ++k) {  // 100 m steps out to 500 km
      const double r = 100.0 * k;
      const double speed = eddy.sample_en(offset(c, r, deg_to_rad(60.0)), 0.0).norm();
      if (speed > best_speed) {
        best_speed = speed;
        best_r = r;
      }
    }
    EXPECT_NEAR(best_r, 50e3, 100.0);  // within one step of the core radius
    // Closed forms (relative 1e-12: r comes from an atan2 of unit vectors, ~1e-16 relative).
    EXPECT_NEAR(eddy.sample_en(offset(c, 50e3, 1.0), 0.0).norm(), 0.4, 0.4 * 1e-12);
    const double at_half = profile == EddyProfile::gaussian ? 0.4 * 0.5 * std::exp(0.375) : 0.2;
    const double at_double = profile == EddyProfile::gaussian ? 0.4 * 2.0 * std::exp(-1.5) : 0.2;
    EXPECT_NEAR(eddy.sample_en(offset(c, 25e3, 2.0), 0.0).norm(), at_half, 1e-12);
    EXPECT_NEAR(eddy.sample_en(offset(c, 100e3, 3.0), 0.0).norm(), at_double, 1e-12);
    // Zero at the centre: the factory's centre and c differ by ~1 ulp (~1e-9 m on Earth), where
    // the speed is ~peak·1e-9 m/rc ≈ 1e-14 m/s.
    EXPECT_LT(eddy.sample_en(c, 0.0).norm(), 1e-13);
  }
  // Exactly zero when the point is the centre itself.
  const EddyField pole(Vec3::UnitZ(), 50e3, 0.4, true, EddyProfile::gaussian, kEarthRadius_m);
  EXPECT_EQ(pole.sample_en(Vec3::UnitZ(), 0.0), Vec2::Zero());
  EXPECT_EQ(pole.sample_en(-Vec3::UnitZ(), 0.0), Vec2::Zero());  // antipode: no direction
}

// Tangent to the circles about the centre, with the documented sense, anywhere on the sphere
// (including a centre next to the pole and one on the antimeridian).
TEST(EddyField, VelocityIsTangentWithTheDocumentedSense) {
  struct Case {
    double lon, lat;
    EddySense sense;
    double expected_sign;  // +1 counter-clockwise seen from above
  };
  const std::vector<Case> cases{
      {30.0, 70.0, EddySense::cyclonic, 1.0},        {30.0, 70.0, EddySense::anticyclonic, -1.0},
      {-60.0, -55.0, EddySense::cyclonic, -1.0},     {-60.0, -55.0, EddySense::anticyclonic, 1.0},
      {179.9, 65.0, EddySense::cyclonic, 1.0},       {0.0, 89.9, EddySense::cyclonic, 1.0},
      {10.0, 0.0, EddySense::counterclockwise, 1.0}, {10.0, -20.0, EddySense::clockwise, -1.0},
  };
  std::mt19937_64 rng(11);
  // From 5 km out: the test's own outward direction (p (p·c) − c) loses ~eps/θ of relative
  // accuracy at a central angle θ, ≤ 2e-13 here.
  std::uniform_real_distribution<double> ur(5e3, 250e3);
  std::uniform_real_distribution<double> ub(-geom::kPi, geom::kPi);
  for (const Case& k : cases) {
    SCOPED_TRACE(std::to_string(k.lon) + " " + std::to_string(k.lat) + " " +
                 std::string(to_string(k.sense)));
    const ForcingField eddy =
        make_forcing_field(eddy_config(k.lon, k.lat, k.sense, EddyProfile::gaussian));
    const Vec3 c = at(k.lon, k.lat);
    for (int n = 0; n < 500; ++n) {
      const Vec3 p = offset(c, ur(rng), ub(rng));
      const Vec3 v = global(p, eddy.sample_en(p, 0.0));
      // Unit vector at p pointing away from the centre along the great circle.
      const Vec3 out = (p * p.dot(c) - c).normalized();
      const double speed = v.norm();
      ASSERT_GT(speed, 0.0);
      // Relative 1e-11: 50 times the accuracy of `out` (above); a radial or wrongly signed
      // velocity errs by a relative 1 or 2.
      ASSERT_NEAR(v.dot(out), 0.0, 1e-11 * speed);
      ASSERT_NEAR(out.cross(v).dot(p), k.expected_sign * speed, 1e-11 * speed);
    }
  }
}

TEST(ShearField, EastComponentIsLinearInNorthwardDistance) {
  FieldConfig c;
  c.kind = FieldKind::shear;
  c.shear = {0.1, 1e-6, -0.05, 60.0};
  const ForcingField shear = make_forcing_field(c);
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> ulon(-180.0, 180.0);
  for (int k = -40; k <= 40; ++k) {
    const double lat = 60.0 + 0.5 * k;
    const double y_m = kEarthRadius_m * deg_to_rad(lat - 60.0);
    const Vec2 w = shear.sample_en(at(ulon(rng), lat), 123.0);
    // Values O(0.5); a latitude round trip error of 1e-16 rad moves u by ~1e-15.
    EXPECT_NEAR(w.x(), 0.1 + 1e-6 * y_m, 1e-12) << lat;
    EXPECT_EQ(w.y(), -0.05);
  }
}

TEST(ForcingField, TurningAngleRotatesCounterClockwise) {
  FieldConfig c;
  c.kind = FieldKind::uniform;
  c.uniform = {1.0, 0.0};
  c.turning_angle_deg = 30.0;
  const Vec2 w = make_forcing_field(c).sample_en(at(0.0, 45.0), 0.0);
  // 1e-15: cos/sin of 30° to rounding.
  EXPECT_NEAR(w.x(), std::sqrt(3.0) / 2.0, 1e-15);
  EXPECT_NEAR(w.y(), 0.5, 1e-15);  // east turned towards north
  c.turning_angle_deg = -90.0;
  const Vec2 s = make_forcing_field(c).sample_en(at(0.0, 45.0), 0.0);
  EXPECT_NEAR(s.x(), 0.0, 1e-15);
  EXPECT_NEAR(s.y(), -1.0, 1e-15);

  // Any field: the turned vector is the untuned one rotated by the angle.
  FieldConfig e = eddy_config(-20.0, 50.0, EddySense::anticyclonic, EddyProfile::rankine);
  const ForcingField plain = make_forcing_field(e);
  e.turning_angle_deg = 20.0;
  const ForcingField turned = make_forcing_field(e);
  EXPECT_NEAR(turned.turning_angle_rad(), deg_to_rad(20.0), 1e-16);
  for (const double lo : {-21.0, -19.5, -20.2}) {
    const Vec3 p = at(lo, 50.3);
    const Vec2 a = plain.sample_en(p, 0.0);
    const Vec2 b = turned.sample_en(p, 0.0);
    // Relative 1e-12: one rotation of an O(0.4) vector.
    EXPECT_NEAR(b.norm(), a.norm(), 1e-12);
    EXPECT_NEAR(std::atan2(geom::cross(a, b), a.dot(b)), deg_to_rad(20.0), 1e-12);
  }
  EXPECT_EQ(ForcingField().sample_en(at(1.0, 2.0), 3.0), Vec2::Zero());
}

TEST(ForcingField, FactoryRejectsBadParametersNamingTheKey) {
  const auto message = [](FieldConfig c) {
    return input_error_of([&] { (void)make_forcing_field(c); });
  };
  FieldConfig e = eddy_config(0.0, 45.0, EddySense::cyclonic, EddyProfile::gaussian);
  FieldConfig bad = e;
  bad.eddy.core_radius_m = 0.0;
  EXPECT_NE(message(bad).find("ocean.eddy.core_radius_m = 0"), std::string::npos) << message(bad);
  bad = e;
  bad.eddy.peak = -1.0;
  EXPECT_NE(message(bad).find("ocean.eddy.peak"), std::string::npos);
  bad = e;
  bad.eddy.centre_lat_deg = 91.0;
  EXPECT_NE(message(bad).find("ocean.eddy.centre_lat_deg = 91: must lie in [-90, 90]"),
            std::string::npos)
      << message(bad);
  bad = e;
  bad.eddy.centre_lat_deg = 0.0;
  EXPECT_NE(message(bad).find("ocean.eddy.sense"), std::string::npos);
  EXPECT_NE(message(bad).find("counterclockwise"), std::string::npos);
  bad.eddy.sense = EddySense::clockwise;
  EXPECT_NO_THROW((void)make_forcing_field(bad));
  bad = e;
  bad.turning_angle_deg = 200.0;
  EXPECT_NE(message(bad).find("ocean.turning_angle_deg"), std::string::npos);
  bad = e;
  bad.radius_m = -1.0;
  EXPECT_NE(message(bad).find("ocean.radius_m"), std::string::npos);
  FieldConfig u;
  u.label = "wind";
  u.uniform.north = std::nan("");
  EXPECT_NE(message(u).find("wind.uniform.north"), std::string::npos);
  FieldConfig s;
  s.kind = FieldKind::shear;
  s.shear.ref_lat_deg = -95.0;
  EXPECT_NE(message(s).find("forcing.shear.ref_lat_deg"), std::string::npos);
  FieldConfig g;
  g.kind = FieldKind::gridded;
  EXPECT_NE(message(g).find("forcing.gridded.file"), std::string::npos);
  g.gridded.file = "/nonexistent/wind.h5";
  EXPECT_NE(message(g).find("/nonexistent/wind.h5"), std::string::npos);
}

TEST(ForcingField, NamesRoundTrip) {
  for (const std::string_view n : kFieldKindNames) {
    ASSERT_TRUE(field_kind_from_string(n).has_value()) << n;
    EXPECT_EQ(to_string(*field_kind_from_string(n)), n);
  }
  for (const std::string_view n : kEddySenseNames)
    EXPECT_EQ(to_string(*eddy_sense_from_string(n)), n);
  for (const std::string_view n : kEddyProfileNames) {
    EXPECT_EQ(to_string(*eddy_profile_from_string(n)), n);
  }
  for (const std::string_view n : kFieldQuantityNames) {
    EXPECT_EQ(to_string(*field_quantity_from_string(n)), n);
  }
  EXPECT_FALSE(field_kind_from_string("Uniform").has_value());
  EXPECT_FALSE(eddy_sense_from_string("ccw").has_value());
}

// A 3 × 2 × 2 velocity grid (lon, lat, time) with constant components, and the message of
// the InputError its loading throws: the fixtures of the bad-file tests below.
GridData small_grid() {
  return {{0.0, 1.0, 2.0},
          {10.0, 11.0},
          {0.0, 60.0},
          std::vector<double>(12, 1.0),
          std::vector<double>(12, 2.0),
          {}};
}
std::string velocity_load_error(const fs::path& p) {
  return input_error_of([&] { (void)load_gridded_field(p, FieldQuantity::velocity, "w"); });
}

// Issue 10: declared shapes are checked against each other and the limits before any value is
// read or allocated. Extensible datasets resized far beyond their data cost no disk space, so
// each file below is small although it declares gigabytes; an unchecked reader would allocate
// (std::bad_alloc) or read them in full before refusing them.
TEST_F(ForcingFileTest, HugeDeclaredShapesAreRefusedBeforeReading) {
  const GridData good = small_grid();
  const auto load = velocity_load_error;
  // An axis of 2^40 values (8 TiB as doubles).
  {
    const fs::path p = dir_ / "huge_time.h5";
    h5::File f = h5::File::create(p);
    f.write_dataset("lon_deg", good.lon_deg, {3});
    f.write_dataset("lat_deg", good.lat_deg, {2});
    f.create_extensible("time_s", h5::DType::f64, {}).resize_rows(std::size_t{1} << 40);
    f.close();
    const std::string m = load(p);
    EXPECT_NE(m.find("huge_time.h5"), std::string::npos) << m;
    EXPECT_NE(m.find("/time_s"), std::string::npos) << m;
    EXPECT_NE(m.find("has 1099511627776 values; allowed: a 1-D dataset of 1 to 1000000"),
              std::string::npos)
        << m;
  }

  // The testers' file: 1048576 x 21 x 31 (5.4 GB per component); its time axis is already
  // beyond the axis limit. With 1e6 records every axis is within its limit but the product is
  // not (5.2 GB per component).
  for (const std::size_t records : {std::size_t{1048576}, std::size_t{1000000}}) {
    const fs::path p = dir_ / ("huge_grid_" + std::to_string(records) + ".h5");
    h5::File f = h5::File::create(p);
    f.write_dataset("lon_deg", std::vector<double>(31, 0.0), {31});
    f.write_dataset("lat_deg", std::vector<double>(21, 0.0), {21});
    f.create_extensible("time_s", h5::DType::f64, {}).resize_rows(records);
    f.create_extensible("u", h5::DType::f64, {21, 31}).resize_rows(records);
    f.create_extensible("v", h5::DType::f64, {21, 31}).resize_rows(records);
    f.close();
    const std::string m = load(p);
    const std::string want =
        records > 1000000
            ? "dataset '/time_s': has 1048576 values; allowed: a 1-D dataset of 1 to 1000000"
            : "[1000000, 21, 31] needs 651000000 values per component; allowed: at most "
              "268435456";
    EXPECT_NE(m.find(want), std::string::npos) << m;
  }
  // A /u of 1048576 x 2 x 3 with small axes: refused by its shape, unread.
  {
    const fs::path p = dir_ / "long_u2.h5";
    h5::File f = h5::File::create(p);
    f.write_dataset("lon_deg", good.lon_deg, {3});
    f.write_dataset("lat_deg", good.lat_deg, {2});
    f.write_dataset("time_s", good.time_s, {2});
    h5::Dataset u = f.create_extensible("u", h5::DType::f64, {2, 3});
    u.resize_rows(1048576);
    h5::write_fixed_string_attribute(u, "units", "m s-1");
    h5::write_fixed_string_attribute(f.write_dataset("v", good.v, {2, 2, 3}), "units", "m s-1");
    f.close();
    const std::string m = load(p);
    EXPECT_NE(m.find("/u"), std::string::npos) << m;
    EXPECT_NE(m.find("shape [1048576, 2, 3]"), std::string::npos) << m;
    EXPECT_NE(m.find("needs rank 3 and shape [2, 2, 3]"), std::string::npos) << m;
  }
}

// The units attribute must be a short fixed-length string; a variable-length one (which libhdf5
// reads through the global heap, crashing on a corrupt reference) is refused without reading.
TEST_F(ForcingFileTest, UnitsMustBeAShortFixedLengthString) {
  const GridData good = small_grid();
  const auto load = velocity_load_error;
  // h5py's default for a str attribute is a variable-length string (the adapter writes fixed).
  const fs::path vlen_file = write("vlen.h5", good);
  ASSERT_EQ(std::system(("/usr/bin/python3 -c \"import h5py, sys; f = h5py.File(sys.argv[1], 'a'); "
                         "f['v'].attrs['units'] = 'm s-1'\" '" +
                         vlen_file.string() + "'")
                            .c_str()),
            0);
  const std::string vlen = load(vlen_file);
  EXPECT_NE(vlen.find("vlen.h5"), std::string::npos) << vlen;
  EXPECT_NE(vlen.find("/v, attribute 'units': is a variable-length string; allowed: a scalar "
                      "fixed-length string of at most 64 bytes"),
            std::string::npos)
      << vlen;
  const std::string number = load(write(
      "number.h5", good, [](h5::File& f) { f.open_dataset("u").write_attribute("units", 1.0); }));
  EXPECT_NE(number.find("/u, attribute 'units': is not a string"), std::string::npos) << number;
  const std::string long_units = load(write("long.h5", good, [](h5::File& f) {
    h5::write_fixed_string_attribute(f.open_dataset("u"), "units", std::string(65, 'm'));
  }));
  EXPECT_NE(long_units.find("is a string of 65 bytes"), std::string::npos) << long_units;
  // The fixture's own layout (fixed-length, both spellings of m/s) reads back.
  EXPECT_EQ(load_gridded_field(write("ok.h5", good), FieldQuantity::velocity, "w").lat_count(), 2u);
}

// scripts/make_forcing_file.py (run with Debian's python3, a declared dependency) writes a file
// the loader accepts; linear expressions come back exactly, across the antimeridian.
TEST_F(ForcingFileTest, ScriptWritesALoadableFile) {
  const fs::path script = fs::path(__FILE__).parent_path().parent_path().parent_path() / "scripts" /
                          "make_forcing_file.py";
  ASSERT_TRUE(fs::exists(script)) << script;
  ASSERT_TRUE(fs::exists("/usr/bin/python3")) << "python3 (Debian) is a declared dependency";
  const fs::path out = dir_ / "script.h5";
  const std::string cmd = "/usr/bin/python3 " + script.string() + " " + out.string() +
                          " --lon 170 200 31 --lat 60 70 11 --time 0 7200 3"
                          " --u '3 + 0.7*lon - 1.3*lat + 0.01*lon*lat + 2e-3*t'"
                          " --v '-2 + 0.2*lon + 0.5*lat - 1e-3*t'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  ASSERT_NE(std::system((cmd + " 2>/dev/null").c_str()), 0) << "must refuse to overwrite";
  FieldConfig c;
  c.label = "wind";
  c.kind = FieldKind::gridded;
  c.gridded.file = out;
  const ForcingField wind = make_forcing_field(c);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> ulon(170.0, 200.0);
  std::uniform_real_distribution<double> ulat(60.0, 70.0);
  std::uniform_real_distribution<double> ut(0.0, 7200.0);
  for (int n = 0; n < 1000; ++n) {
    const double lo = ulon(rng);
    const double la = ulat(rng);
    const double t = ut(rng);
    const Vec2 w = wind.sample_en(at(lo > 180.0 ? lo - 360.0 : lo, la), t);
    ASSERT_NEAR(w.x(), kU(lo, la, t), kLinearTol);
    ASSERT_NEAR(w.y(), kV(lo, la, t), kLinearTol);
  }
}

}  // namespace
}  // namespace qusi::model
