// CF-netCDF forcing files (core/model/netcdf_forcing.hpp, docs/forcing-format.md "CF-netCDF
// files"): small netCDF-4-style files are written here with the HDF5 C API and its dimension
// scales (as netCDF-C lays them out), so that every convention the reader undoes is set by hand:
// descending latitudes, 0..360 vs ±180 longitudes, int16 packing, fill values, CF time units,
// 4-D ocean variables, and every refusal.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <hdf5_hl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "core/geom/sphere.hpp"
#include "core/model/errors.hpp"
#include "core/model/forcing_field.hpp"
#include "core/model/netcdf_forcing.hpp"
#include "tests/support/errors.hpp"

namespace {

namespace fs = std::filesystem;
using qusi::InputError;
using qusi::testing::input_error_of;
using namespace qusi::model;

#define EXPECT_HAS(text, part) \
  EXPECT_NE(std::string(text).find(part), std::string::npos) << "in: " << (text)

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() /
           ("qusi_netcdf_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

// A netCDF-4-style file written with the HDF5 C API: coordinate variables are dimension scales,
// variables get them attached, text attributes are fixed-length (netCDF-C) or variable-length
// (h5netcdf) strings.
class NcFile {
 public:
  explicit NcFile(const fs::path& p)
      : file_(H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)) {
    EXPECT_GE(file_, 0);
  }
  ~NcFile() {
    for (hid_t d : open_) H5Dclose(d);
    H5Fclose(file_);
  }
  NcFile(const NcFile&) = delete;
  NcFile& operator=(const NcFile&) = delete;

  // A dataset of the given file type and shape holding values (converted from double by HDF5).
  hid_t dataset(const std::string& name, hid_t type, const std::vector<hsize_t>& shape,
                const std::vector<double>& values) {
    const hid_t space = H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr);
    const hid_t d =
        H5Dcreate2(file_, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    EXPECT_GE(d, 0) << name;
    if (!values.empty()) {
      EXPECT_GE(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
    }
    H5Sclose(space);
    open_.push_back(d);
    return d;
  }
  // A coordinate variable (a dimension scale named after itself).
  hid_t coordinate(const std::string& name, const std::vector<double>& values,
                   hid_t type = H5T_IEEE_F64LE) {
    const hid_t d = dataset(name, type, {values.size()}, values);
    EXPECT_GE(H5DSset_scale(d, name.c_str()), 0);
    return d;
  }
  // A variable with the scales attached to its axes (none if scales is empty).
  hid_t variable(const std::string& name, hid_t type, const std::vector<hid_t>& scales,
                 const std::vector<hsize_t>& shape, const std::vector<double>& values) {
    const hid_t d = dataset(name, type, shape, values);
    for (std::size_t k = 0; k < scales.size(); ++k) {
      EXPECT_GE(H5DSattach_scale(d, scales[k], static_cast<unsigned>(k)), 0);
    }
    return d;
  }
  static void text(hid_t obj, const char* name, const std::string& value, bool variable = false) {
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, variable ? H5T_VARIABLE : value.size());
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (variable) {
      const char* p = value.c_str();
      H5Awrite(a, type, &p);
    } else {
      H5Awrite(a, type, value.data());
    }
    H5Aclose(a);
    H5Sclose(space);
    H5Tclose(type);
  }
  static void number(hid_t obj, const char* name, double value, hid_t type = H5T_IEEE_F64LE) {
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_DOUBLE, &value);
    H5Aclose(a);
    H5Sclose(space);
  }

 private:
  hid_t file_;
  std::vector<hid_t> open_;
};

std::vector<double> range(double first, double step, std::size_t n) {
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = first + step * static_cast<double>(i);
  return out;
}

// Everything a test file varies; write() lays it out as ERA5/CMEMS would.
struct Spec {
  std::vector<double> lon = range(186.0, 1.0, 6);
  std::vector<double> lat = range(63.0, 1.0, 4);
  std::vector<double> time = {1104624.0, 1104630.0};  // hours since 1900: 2026-01-06 00 and 06
  std::string time_units = "hours since 1900-01-01 00:00:00.0";
  std::string calendar = "gregorian";
  hid_t time_type = H5T_STD_I32LE;
  hid_t value_type = H5T_IEEE_F64LE;
  std::string units = "m s**-1";
  bool variable_length_text = false;
  bool scales = true;
  std::size_t depth = 0;  ///< 0: (time, lat, lon); else (time, depth, lat, lon)
  // Stored (packed) value of u at [k][d][j][i] (file order); v is u + 100 unless set.
  std::function<double(std::size_t k, std::size_t d, std::size_t j, std::size_t i)> u =
      [](std::size_t k, std::size_t, std::size_t j, std::size_t i) {
        return static_cast<double>(10 * k + j) + 0.5 * static_cast<double>(i);
      };
  std::function<void(NcFile&, hid_t u, hid_t v)> extra;
};

fs::path write(const fs::path& p, const Spec& s) {
  NcFile nc(p);
  const hid_t t = nc.coordinate("time", s.time, s.time_type);
  NcFile::text(t, "units", s.time_units, s.variable_length_text);
  if (!s.calendar.empty()) NcFile::text(t, "calendar", s.calendar, s.variable_length_text);
  NcFile::text(t, "standard_name", "time", s.variable_length_text);
  hid_t depth = -1;
  if (s.depth > 0) {
    depth = nc.coordinate("depth", range(0.5, 1.0, s.depth));
    NcFile::text(depth, "units", "m");
  }
  const hid_t la = nc.coordinate("latitude", s.lat);
  NcFile::text(la, "units", "degrees_north", s.variable_length_text);
  const hid_t lo = nc.coordinate("longitude", s.lon, H5T_IEEE_F32LE);
  NcFile::text(lo, "units", "degrees_east", s.variable_length_text);
  std::vector<hid_t> scales = {t};
  std::vector<hsize_t> shape = {s.time.size()};
  if (s.depth > 0) {
    scales.push_back(depth);
    shape.push_back(s.depth);
  }
  scales.push_back(la);
  scales.push_back(lo);
  shape.push_back(s.lat.size());
  shape.push_back(s.lon.size());
  const std::size_t nd = std::max<std::size_t>(s.depth, 1);
  std::vector<double> u, v;
  for (std::size_t k = 0; k < s.time.size(); ++k)
    for (std::size_t d = 0; d < nd; ++d)
      for (std::size_t j = 0; j < s.lat.size(); ++j)
        for (std::size_t i = 0; i < s.lon.size(); ++i) {
          u.push_back(s.u(k, d, j, i));
          v.push_back(s.u(k, d, j, i) + 100.0);
        }
  if (!s.scales) scales.clear();
  const hid_t hu = nc.variable("u10", s.value_type, scales, shape, u);
  const hid_t hv = nc.variable("v10", s.value_type, scales, shape, v);
  NcFile::text(hu, "units", s.units, s.variable_length_text);
  NcFile::text(hv, "units", s.units, s.variable_length_text);
  if (s.extra) s.extra(nc, hu, hv);
  return p;
}

NetcdfFieldConfig config(const fs::path& file, std::string reference = "2026-01-06") {
  NetcdfFieldConfig c;
  c.file = file;
  c.u_variable = "u10";
  c.v_variable = "v10";
  c.reference_date = std::move(reference);
  return c;
}

Vec3 at(double lon_deg, double lat_deg) {
  return qusi::geom::unit_from_lonlat(
      {qusi::geom::deg_to_rad(lon_deg), qusi::geom::deg_to_rad(lat_deg)});
}

GriddedField load(const fs::path& p, NetcdfFieldConfig c) {
  c.file = p;
  return load_netcdf_field(c, FieldQuantity::velocity, "wind");
}

// ---- dates and units ---------------------------------------------------------------------------

TEST(NetcdfForcing, CfDatesAndTimeUnits) {
  EXPECT_EQ(parse_cf_date("1970-01-01").unix_s, 0);
  EXPECT_EQ(parse_cf_date("1900-01-01 00:00:00.0").unix_s, -2208988800);
  EXPECT_EQ(parse_cf_date("1950-01-01T00:00:00Z").unix_s, -631152000);
  EXPECT_EQ(parse_cf_date("2026-03-01").unix_s, 1772323200);
  EXPECT_EQ(parse_cf_date("2026-3-1 6:30").unix_s, 1772323200 + 6 * 3600 + 1800);
  EXPECT_EQ(parse_cf_date("2026-03-01 06:00:00 +06:00").unix_s, 1772323200);
  EXPECT_EQ(parse_cf_date("2024-02-29 UTC").unix_s, 1709164800);
  EXPECT_DOUBLE_EQ(parse_cf_date("1970-01-01 00:00:01.25").fraction_s, 0.25);
  for (const char* bad : {"2025-02-29", "1970-13-01", "1970-01-01 24:00:00", "yesterday",
                          "1970-01-01 00:00:00 CET", "1970-01-01x"}) {
    EXPECT_HAS(input_error_of([&] { (void)parse_cf_date(bad); }), "is not a CF date");
  }
  const CfTimeUnits h = parse_cf_time_units("hours since 1900-01-01 00:00:00.0");
  EXPECT_EQ(h.seconds_per_unit, 3600.0);
  EXPECT_EQ(h.epoch.unix_s, -2208988800);
  EXPECT_EQ(parse_cf_time_units("Days since 1970-01-01").seconds_per_unit, 86400.0);
  EXPECT_EQ(parse_cf_time_units("minutes since 1970-01-01").seconds_per_unit, 60.0);
  EXPECT_EQ(parse_cf_time_units("seconds since 1970-01-01").seconds_per_unit, 1.0);
  EXPECT_HAS(input_error_of([] { (void)parse_cf_time_units("fortnights since 1970-01-01"); }),
             "unit 'fortnights' is not a time unit");
  EXPECT_HAS(input_error_of([] { (void)parse_cf_time_units("hours"); }), "not a CF time unit");
  // 1104624 h since 1900 is 2026-01-06T00Z: 0 s after that reference.
  EXPECT_EQ(cf_time_to_model_s(1104624.0, h, parse_cf_date("2026-01-06")), 0.0);
  for (const char* u : {"m s-1", "m s**-1", "m/s", "m.s-1"}) {
    EXPECT_TRUE(accepted_units(u, FieldQuantity::velocity)) << u;
  }
  EXPECT_FALSE(accepted_units("km/h", FieldQuantity::velocity));
  EXPECT_FALSE(accepted_units("1", FieldQuantity::velocity));
  EXPECT_TRUE(accepted_units("1", FieldQuantity::slope));
}

// ---- axes --------------------------------------------------------------------------------------

// A field bilinear in lon and lat is reproduced exactly by the bilinear interpolation, so both
// files must give it everywhere: a reader that forgets to reverse descending latitudes gives
// the field mirrored north-south instead.
TEST(NetcdfForcing, DescendingLatitudesGiveTheAscendingFilesSamples) {
  const TempDir dir;
  Spec up;
  up.u = [&](std::size_t k, std::size_t, std::size_t j, std::size_t i) {
    return 2.0 * up.lat[j] - 0.5 * up.lon[i] + 0.01 * up.lat[j] * up.lon[i] +
           static_cast<double>(k);
  };
  Spec down = up;
  std::reverse(down.lat.begin(), down.lat.end());
  down.u = [&](std::size_t k, std::size_t, std::size_t j, std::size_t i) {
    return 2.0 * down.lat[j] - 0.5 * down.lon[i] + 0.01 * down.lat[j] * down.lon[i] +
           static_cast<double>(k);
  };
  const GriddedField a = load(write(dir.path / "up.nc", up), config(""));
  const GriddedField b = load(write(dir.path / "down.nc", down), config(""));
  for (const auto& [lon, lat] :
       {std::pair{186.3, 63.2}, {189.75, 65.5}, {191.0, 66.0}, {-173.0, 64.9}}) {
    const double lon360 = lon < 0 ? lon + 360.0 : lon;
    const double want = 2.0 * lat - 0.5 * lon360 + 0.01 * lat * lon360;
    const Vec2 sa = a.sample_en(at(lon, lat), 0.0);
    const Vec2 sb = b.sample_en(at(lon, lat), 0.0);
    EXPECT_NEAR(sa.x(), want, 1e-9) << lon << " " << lat;
    EXPECT_NEAR(sb.x(), sa.x(), 1e-12) << lon << " " << lat;
    EXPECT_NEAR(sb.y(), sa.y(), 1e-12);
    EXPECT_NEAR(sa.y(), want + 100.0, 1e-9);
  }
}

// The same field on 0..360 and ±180 longitudes, across the antimeridian and across Greenwich:
// a ±180 box across 180 and a 0..360 box across 0 are not monotone in the file and must be
// unwrapped; points given on either side (±170, ±5) must land on the same nodes.
TEST(NetcdfForcing, LongitudeConventionsAgreeAcrossTheAntimeridianAndGreenwich) {
  const TempDir dir;
  const auto field = [](double lon_deg, double lat) {
    const double x = std::remainder(lon_deg - 180.0, 360.0);  // continuous across 180
    return 3.0 * x + lat;
  };
  const auto make = [&](std::vector<double> lon, const auto& f) {
    Spec s;
    s.lon = std::move(lon);
    s.lat = {-1.0, 1.0};
    s.u = [lon = s.lon, f](std::size_t, std::size_t, std::size_t j, std::size_t i) {
      return f(lon[i], j == 0 ? -1.0 : 1.0);
    };
    return s;
  };
  const std::vector<double> l360 = range(160.0, 5.0, 9);  // 160 ... 200
  std::vector<double> l180 = l360;
  for (double& x : l180) x = x > 180.0 ? x - 360.0 : x;  // 160 ... 180, -175 ... -160
  const GriddedField a = load(write(dir.path / "a.nc", make(l360, field)), config(""));
  const GriddedField b = load(write(dir.path / "b.nc", make(l180, field)), config(""));
  for (const double lon : {-170.0, 190.0, 175.0, -177.5, 161.0}) {
    const double want = field(lon, 0.5);
    EXPECT_NEAR(a.sample_en(at(lon, 0.5), 0.0).x(), want, 1e-9) << lon;
    EXPECT_NEAR(b.sample_en(at(lon, 0.5), 0.0).x(), want, 1e-9) << lon;
  }
  const auto g = [](double lon_deg, double lat) { return std::remainder(lon_deg, 360.0) + lat; };
  const std::vector<double> m180 = range(-10.0, 2.5, 9);  // -10 ... 10
  std::vector<double> m360 = m180;
  for (double& x : m360) x = x < 0.0 ? x + 360.0 : x;  // 350 ... 357.5, 0 ... 10
  const GriddedField c = load(write(dir.path / "c.nc", make(m180, g)), config(""));
  const GriddedField d = load(write(dir.path / "d.nc", make(m360, g)), config(""));
  for (const double lon : {-5.0, 355.0, 5.0, 0.0, -1.25}) {
    const double want = g(lon, 0.5);
    EXPECT_NEAR(c.sample_en(at(lon, 0.5), 0.0).x(), want, 1e-9) << lon;
    EXPECT_NEAR(d.sample_en(at(lon, 0.5), 0.0).x(), want, 1e-9) << lon;
  }
  // A point west of the 0..360 box, given as -170 or 190 alike, is outside it.
  EXPECT_HAS(input_error_of([&] { (void)c.sample_en(at(-170.0, 0.5), 0.0); }), "outside");
}

// ---- packing, masks, types ---------------------------------------------------------------------

// ERA5's int16 packing: unpacked = packed * scale_factor + add_offset, in double. At a node the
// sample is that value exactly; a reader that ignores the packing, or applies
// (packed + offset) * scale, gives another number.
TEST(NetcdfForcing, Int16PackingIsAppliedExactly) {
  const TempDir dir;
  Spec s;
  s.value_type = H5T_STD_I16LE;
  s.u = [](std::size_t k, std::size_t, std::size_t j, std::size_t i) {
    return static_cast<double>(1000 * static_cast<int>(k) + 100 * static_cast<int>(j) +
                               7 * static_cast<int>(i) - 1234);
  };
  const double scale = 0.000381481945669032;
  const double offset = -12.4996374317915;
  s.extra = [&](NcFile&, hid_t u, hid_t v) {
    for (hid_t h : {u, v}) {
      NcFile::number(h, "scale_factor", scale);
      NcFile::number(h, "add_offset", offset);
      NcFile::number(h, "_FillValue", -32767.0, H5T_STD_I16LE);
    }
  };
  const GriddedField f = load(write(dir.path / "packed.nc", s), config(""));
  // Node (lon 188, lat 65) = i 2, j 2 of record 0 (t = 0): packed 100*2 + 7*2 - 1234 = -1020.
  // The lon/lat -> unit vector -> lon/lat round trip leaves the point ~1e-15 of a cell off the
  // node, so the neighbours (7 and 100 packed units away, <0.04 m/s) weigh in at ~1e-16 m/s:
  // 1e-12 is far above that and far below any wrong unpacking (e.g. (packed + offset) * scale,
  // 12 m/s off here).
  constexpr double kTol = 1e-12;
  const Vec2 w = f.sample_en(at(188.0, 65.0), 0.0);
  EXPECT_NEAR(w.x(), -1020.0 * scale + offset, kTol);
  EXPECT_NEAR(w.y(), (-1020.0 + 100.0) * scale + offset, kTol);
  // Record 1 at its own time (6 h): packed -20.
  EXPECT_NEAR(f.sample_en(at(188.0, 65.0), 6 * 3600.0).x(), -20.0 * scale + offset, kTol);
  // Between the records, at t = 1.5 h: a quarter of the way from -1020 to -20.
  EXPECT_NEAR(f.sample_en(at(188.0, 65.0), 1.5 * 3600.0).x(), -770.0 * scale + offset, kTol);
}

// Masked nodes (_FillValue, missing_value) drop out and the other weights are renormalised; a
// point with no valid node around it is an error unless masked = "zero". A reader that
// unpacked the fill value would return about -32767 * scale near land.
TEST(NetcdfForcing, MaskedNodesRenormaliseOrRefuse) {
  const TempDir dir;
  Spec s;
  s.value_type = H5T_IEEE_F32LE;
  s.time = {1104624.0};
  s.lon = {0.0, 1.0, 2.0};
  s.lat = {0.0, 1.0, 2.0};
  // Node values u = 10 j + i, except: (j 0, i 0) is the fill value; the cell j 1..2, i 1..2 is
  // missing_value at all four corners.
  s.u = [](std::size_t, std::size_t, std::size_t j, std::size_t i) {
    if (j == 0 && i == 0) return 1.0e20;
    if (j >= 1 && i >= 1) return -999.0;
    return 10.0 * static_cast<double>(j) + static_cast<double>(i);
  };
  s.extra = [](NcFile&, hid_t u, hid_t v) {
    NcFile::number(u, "_FillValue", 1.0e20, H5T_IEEE_F32LE);
    NcFile::number(u, "missing_value", -999.0, H5T_IEEE_F32LE);
    NcFile::number(v, "_FillValue", 1.0e20 + 100.0, H5T_IEEE_F32LE);  // the same float32
    NcFile::number(v, "missing_value", -899.0, H5T_IEEE_F32LE);
  };
  const fs::path p = write(dir.path / "mask.nc", s);
  const GriddedField f = load(p, config(""));
  // Cell (0..1, 0..1) at (a, b) = (0.25, 0.5): corners (0,0) masked; (1,0) = 1, (0,1) = 10,
  // (1,1) masked (-999): weights 0.25*0.5 = 0.125 and 0.75*0.5 = 0.375, renormalised.
  const double w10 = 0.25 * 0.5, w01 = 0.75 * 0.5;
  const double want = (w10 * 1.0 + w01 * 10.0) / (w10 + w01);
  EXPECT_NEAR(f.sample_en(at(0.25, 0.5), 0.0).x(), want, 1e-9);
  EXPECT_NEAR(f.sample_en(at(1.0, 0.0), 0.0).x(), 1.0, 1e-12);  // a valid node: its own value
  const std::string m = input_error_of([&] { (void)f.sample_en(at(1.5, 1.5), 0.0); });
  EXPECT_HAS(m, "wind: point (lon 1.5 deg, lat 1.5 deg) has no valid grid node");
  EXPECT_HAS(m, p.string());
  EXPECT_HAS(m, "masked = \"zero\"");
  NetcdfFieldConfig zero = config("");
  zero.masked = MaskedPoints::zero;
  const GriddedField z = load(p, zero);
  EXPECT_EQ(z.sample_en(at(1.5, 1.5), 0.0), Vec2(0.0, 0.0));
  EXPECT_NEAR(z.sample_en(at(0.25, 0.5), 0.0).x(), want, 1e-9);

  // A NaN _FillValue (xarray's and the new CDS's float files) and NaN nodes: masked too.
  Spec n;
  n.time = {1104624.0};
  n.u = [](std::size_t, std::size_t, std::size_t j, std::size_t i) {
    return j == 0 && i == 0 ? std::nan("") : 1.0;
  };
  n.extra = [](NcFile&, hid_t u, hid_t v) {
    NcFile::number(u, "_FillValue", std::nan(""));
    NcFile::number(v, "_FillValue", std::nan(""));
  };
  const GriddedField g = load(write(dir.path / "nan.nc", n), config(""));
  EXPECT_NEAR(g.sample_en(at(186.5, 63.5), 0.0).x(), 1.0, 1e-12);
}

// ---- time --------------------------------------------------------------------------------------

// File times become seconds since time.reference_date: with records at 00 and 06 UTC and a
// reference at 03 UTC, model t = 0 lies half-way and t = 1800 s at 7/12 of the interval. A
// reader that ignored the reference (or the unit) would hold an end record.
TEST(NetcdfForcing, TimesAreConvertedToSecondsSinceTheReferenceDate) {
  const TempDir dir;
  for (const auto& [units, t0, t1, type] :
       {std::tuple{"hours since 1900-01-01 00:00:00.0", 1104624.0, 1104630.0, H5T_STD_I32LE},
        std::tuple{"days since 1970-01-01", 20459.0, 20459.25, H5T_IEEE_F64LE},
        std::tuple{"seconds since 1950-01-01T00:00:00Z", 2398809600.0, 2398831200.0, H5T_STD_I64LE},
        std::tuple{"minutes since 2026-01-05 12:00", 720.0, 1080.0, H5T_IEEE_F32LE}}) {
    Spec s;
    s.time = {t0, t1};
    s.time_units = units;
    s.time_type = type;
    const GriddedField f = load(write(dir.path / "t.nc", s), config("", "2026-01-06T03:00:00Z"));
    ASSERT_EQ(f.time_count(), 2u);
    EXPECT_DOUBLE_EQ(f.time_axis().nodes[0], -3 * 3600.0) << units;
    EXPECT_DOUBLE_EQ(f.time_axis().nodes[1], 3 * 3600.0) << units;
    // Node (186, 63): u = 10 k; at t = 1800 s, c = (1800 + 10800) / 21600 = 7/12.
    EXPECT_NEAR(f.sample_en(at(186.0, 63.0), 1800.0).x(), 10.0 * 7.0 / 12.0, 1e-9) << units;
    EXPECT_NEAR(f.sample_en(at(186.0, 63.0), 0.0).x(), 5.0, 1e-9) << units;
  }
}

TEST(NetcdfForcing, OneRecordOrNoTimeIsASteadyField) {
  const TempDir dir;
  Spec s;
  s.time = {1104624.0};
  s.calendar = "noleap";  // unused with one record
  const GriddedField f = load(write(dir.path / "one.nc", s), config(""));
  EXPECT_EQ(f.time_count(), 1u);
  EXPECT_NEAR(f.sample_en(at(186.0, 64.0), 1e6).x(), 1.0, 1e-12);
  // (latitude, longitude) only.
  const fs::path p = dir.path / "2d.nc";
  {
    NcFile nc(p);
    const hid_t la = nc.coordinate("lat", {60.0, 61.0});
    NcFile::text(la, "standard_name", "latitude");
    const hid_t lo = nc.coordinate("lon", {-170.0, -169.0});
    NcFile::text(lo, "axis", "X");
    for (const char* v : {"u10", "v10"}) {
      NcFile::text(nc.variable(v, H5T_IEEE_F64LE, {la, lo}, {2, 2}, {1.0, 2.0, 3.0, 4.0}), "units",
                   "m/s");
    }
  }
  const GriddedField g = load(p, config(""));
  EXPECT_NEAR(g.sample_en(at(-169.5, 60.5), 0.0).x(), 2.5, 1e-12);
}

// ---- 4-D ocean variables -----------------------------------------------------------------------

TEST(NetcdfForcing, DepthIndexSelectsTheLevel) {
  const TempDir dir;
  Spec s;
  s.depth = 3;
  s.units = "m s-1";
  s.u = [](std::size_t k, std::size_t d, std::size_t, std::size_t) {
    return 100.0 * static_cast<double>(d) + static_cast<double>(k);
  };
  const fs::path p = write(dir.path / "ocean.nc", s);
  for (std::int64_t d = 0; d < 3; ++d) {
    NetcdfFieldConfig c = config("");
    c.depth_index = d;
    EXPECT_NEAR(load(p, c).sample_en(at(187.5, 64.5), 0.0).x(), 100.0 * static_cast<double>(d),
                1e-12);
  }
  NetcdfFieldConfig bad = config("");
  bad.depth_index = 3;
  const std::string m = input_error_of([&] { (void)load(p, bad); });
  EXPECT_HAS(m, "wind.netcdf.depth_index = 3");
  EXPECT_HAS(m, "allowed: an integer in [0, 2]");
  EXPECT_HAS(m, "'depth'");
  EXPECT_HAS(m, p.string());
}

// ---- the files users have ----------------------------------------------------------------------

// h5netcdf writes variable-length strings; a file without dimension scales (plain h5py) falls
// back to the usual coordinate names.
TEST(NetcdfForcing, VariableLengthTextAndFilesWithoutScales) {
  const TempDir dir;
  Spec s;
  s.variable_length_text = true;
  EXPECT_NEAR(load(write(dir.path / "vlen.nc", s), config("")).sample_en(at(187.0, 64.0), 0.0).x(),
              1.5, 1e-12);
  Spec n;
  n.scales = false;
  EXPECT_NEAR(
      load(write(dir.path / "noscale.nc", n), config("")).sample_en(at(187.0, 64.0), 0.0).x(), 1.5,
      1e-12);
}

// ---- refusals: each names the file, the variable or the key, and what is allowed ----------------

TEST(NetcdfForcing, ErrorsNameTheFileTheVariableAndTheKey) {
  const TempDir dir;
  const fs::path good = write(dir.path / "good.nc", Spec{});
  const auto error = [&](const fs::path& p, NetcdfFieldConfig c) {
    return input_error_of([&] { (void)load(p, std::move(c)); });
  };

  NetcdfFieldConfig c = config("");
  c.u_variable = "u100";
  std::string m = error(good, c);
  EXPECT_HAS(m, "netCDF forcing file '" + good.string() + "', variable 'u100': not found");
  EXPECT_HAS(m, "wind.netcdf.u_variable");
  EXPECT_HAS(m, "u10, v10");

  Spec units;
  units.units = "km h-1";
  const fs::path pu = write(dir.path / "units.nc", units);
  m = error(pu, config(""));
  EXPECT_HAS(m, pu.string());
  EXPECT_HAS(m, "variable 'u10': attribute 'units' is 'km h-1'");
  EXPECT_HAS(m, "'m s-1', 'm s**-1', 'm/s' or 'm.s-1'");

  Spec cal;
  cal.calendar = "360_day";
  m = error(write(dir.path / "cal.nc", cal), config(""));
  EXPECT_HAS(m, "variable '/time': attribute 'calendar' is '360_day'");
  EXPECT_HAS(m, "allowed: standard, gregorian or proleptic_gregorian");

  Spec tu;
  tu.time_units = "hours after 1900-01-01";
  m = error(write(dir.path / "tu.nc", tu), config(""));
  EXPECT_HAS(m, "variable '/time': attribute 'units'");
  EXPECT_HAS(m, "'<unit> since <date>'");

  m = error(good, config("", ""));
  EXPECT_HAS(m, "wind.netcdf: time.reference_date is missing");
  m = error(good, config("", "2026-02-30"));
  EXPECT_HAS(m, "time.reference_date: '2026-02-30' is not a CF date");

  // A 5-D variable.
  const fs::path p5 = dir.path / "five.nc";
  {
    NcFile nc(p5);
    for (const char* v : {"u10", "v10"}) {
      NcFile::text(nc.dataset(v, H5T_IEEE_F32LE, {1, 1, 1, 2, 2}, {}), "units", "m s-1");
    }
  }
  m = error(p5, config(""));
  EXPECT_HAS(m, p5.string());
  EXPECT_HAS(m, "variable 'u10': has dimensions (dim0=1, dim1=1, dim2=1, dim3=2, dim4=2)");
  EXPECT_HAS(m, "allowed: (time, latitude, longitude), (time, depth, latitude, longitude)");

  // depth_index on a 3-D variable.
  c = config("");
  c.depth_index = 1;
  m = error(good, c);
  EXPECT_HAS(m, "wind.netcdf.depth_index = 1");
  EXPECT_HAS(m, "allowed: 0 (depth_index applies to 4-D variables only)");

  // A coordinate that is not what its position says: latitude without CF attributes.
  const fs::path px = dir.path / "anon.nc";
  {
    NcFile nc(px);
    const hid_t t = nc.coordinate("time", {0.0});
    NcFile::text(t, "standard_name", "time");
    const hid_t y = nc.coordinate("y", {0.0, 1.0});
    const hid_t x = nc.coordinate("x", {0.0, 1.0});
    NcFile::text(x, "units", "degrees_east");
    for (const char* v : {"u10", "v10"}) {
      NcFile::text(nc.variable(v, H5T_IEEE_F64LE, {t, y, x}, {1, 2, 2}, {0, 0, 0, 0}), "units",
                   "m s-1");
    }
  }
  m = error(px, config(""));
  EXPECT_HAS(m, "dimension 1 'y' of (time=1, y=2, x=2) is not a latitude coordinate");
  EXPECT_HAS(m, "units 'degrees_north'");

  // No scales and no coordinate of a usual name.
  const fs::path pn = dir.path / "bare.nc";
  {
    NcFile nc(pn);
    for (const char* v : {"u10", "v10"}) {
      NcFile::text(nc.dataset(v, H5T_IEEE_F64LE, {1, 2, 2}, {0, 0, 0, 0}), "units", "m s-1");
    }
  }
  m = error(pn, config(""));
  EXPECT_HAS(m,
             "variable 'u10': has no dimension scales, and no time coordinate variable 'time' "
             "or 'valid_time'");

  // v on other dimensions than u.
  const fs::path pv = dir.path / "v.nc";
  {
    NcFile nc(pv);
    const hid_t t = nc.coordinate("time", {0.0});
    NcFile::text(t, "units", "hours since 1970-01-01");
    const hid_t la = nc.coordinate("lat", {0.0, 1.0});
    NcFile::text(la, "units", "degrees_north");
    const hid_t lo = nc.coordinate("lon", {0.0, 1.0});
    NcFile::text(lo, "units", "degrees_east");
    const hid_t lo2 = nc.coordinate("lon2", {0.0, 1.0, 2.0});
    NcFile::text(lo2, "units", "degrees_east");
    NcFile::text(nc.variable("u10", H5T_IEEE_F64LE, {t, la, lo}, {1, 2, 2}, {0, 0, 0, 0}), "units",
                 "m s-1");
    NcFile::text(nc.variable("v10", H5T_IEEE_F64LE, {t, la, lo2}, {1, 2, 3}, {0, 0, 0, 0, 0, 0}),
                 "units", "m s-1");
  }
  m = error(pv, config(""));
  EXPECT_HAS(m,
             "variable 'v10': has dimensions (time=1, lat=2, lon2=3); it must have those of "
             "'u10' (time=1, lat=2, lon=2)");

  // Too many missing values, and a scale_factor that is not one number: counted, never read.
  Spec many;
  many.extra = [](NcFile&, hid_t u, hid_t) {
    const hsize_t n = 17;
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t a = H5Acreate2(u, "missing_value", H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
    const std::vector<double> values(17, -1.0);
    H5Awrite(a, H5T_NATIVE_DOUBLE, values.data());
    H5Aclose(a);
    H5Sclose(space);
  };
  m = error(write(dir.path / "many.nc", many), config(""));
  EXPECT_HAS(m, "variable 'u10': attribute 'missing_value' holds 17 values; allowed: 1 to 16");
  Spec nan_scale;
  nan_scale.extra = [](NcFile&, hid_t u, hid_t) {
    NcFile::number(u, "scale_factor", std::nan(""));
  };
  m = error(write(dir.path / "nanscale.nc", nan_scale), config(""));
  EXPECT_HAS(m, "variable 'u10': attribute 'scale_factor' holds 1 value(s) (not finite)");

  // A classic netCDF-3 file.
  const fs::path p3 = dir.path / "classic.nc";
  {
    std::ofstream out(p3, std::ios::binary);
    out << "CDF\x01" << std::string(60, '\0');
  }
  m = error(p3, config(""));
  EXPECT_HAS(m, "is a classic (netCDF-3) file");
  EXPECT_HAS(m, "nccopy -k nc4");

  // Through make_forcing_field: missing keys name "<label>.netcdf.<key>".
  FieldConfig f;
  f.label = "slope";
  f.kind = FieldKind::netcdf;
  f.quantity = FieldQuantity::slope;
  f.netcdf = config(good);
  f.netcdf.u_variable.clear();
  EXPECT_HAS(input_error_of([&] { (void)make_forcing_field(f); }),
             "slope.netcdf.u_variable: missing");
  f.netcdf.file.clear();
  EXPECT_HAS(input_error_of([&] { (void)make_forcing_field(f); }), "slope.netcdf.file: missing");
  f.label = "wind";
  f.quantity = FieldQuantity::velocity;
  f.netcdf = config(good);
  EXPECT_EQ(make_forcing_field(f).source().sample_en(at(186.0, 63.0), 0.0).x(), 0.0);
  f.netcdf.depth_index = -1;
  EXPECT_HAS(input_error_of([&] { (void)make_forcing_field(f); }),
             "wind.netcdf.depth_index = -1: must be an integer >= 0");
}

TEST(NetcdfForcing, MaskedPointsNamesRoundTrip) {
  for (const std::string_view n : kMaskedPointsNames) {
    ASSERT_TRUE(masked_points_from_string(n).has_value()) << n;
    EXPECT_EQ(to_string(*masked_points_from_string(n)), n);
  }
  EXPECT_EQ(to_string(*field_kind_from_string("netcdf")), "netcdf");
}

}  // namespace
