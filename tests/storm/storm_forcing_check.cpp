// The storm file of scripts/make-storm-forcing.py through the whole C++ path: a case file with
// kind = "netcdf" (default variable names u10/v10 and uo/vo), make_forcing_field, the run-start
// coverage checks of make_world_spec. Run by ctest after the script has written the files and
// tests/storm/check_storm_file.py has written the samples an independent reader (netCDF4-python,
// which unpacks and masks itself) gives: QUSI_STORM_WIND, QUSI_STORM_OCEAN, QUSI_STORM_EXPECTED.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cases/case_config.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/errors.hpp"
#include "core/model/forcing_field.hpp"
#include "tests/support/errors.hpp"

namespace {

namespace fs = std::filesystem;
using qusi::testing::input_error_of;

std::string env(const char* name) {
  const char* v = std::getenv(name);
  EXPECT_NE(v, nullptr) << name << " is not set (run this test through ctest)";
  return v != nullptr ? v : "";
}

std::string storm_case(const std::string& lattice, double t_end_s) {
  return "[case]\nname = \"storm\"\n[time]\ndt_s = 60.0\nt_end_s = " + std::to_string(t_end_s) +
         "\nreference_date = \"2026-03-01\"\n[elements]\nsource = \"lattice\"\n" + lattice +
         "[forcing.wind]\nkind = \"netcdf\"\nfile = \"" + env("QUSI_STORM_WIND") +
         "\"\n[forcing.ocean]\nkind = \"netcdf\"\nfile = \"" + env("QUSI_STORM_OCEAN") + "\"\n";
}

// A 2 x 2 lattice of 2 km hexagons at the given centre.
std::string lattice_at(double lon, double lat) {
  std::ostringstream s;
  s << "[elements.lattice]\nrows = 2\ncols = 2\nside_m = 2000.0\ncentre_lon_deg = " << lon
    << "\ncentre_lat_deg = " << lat << "\n";
  return s.str();
}

qusi::model::Vec3 at(double lon_deg, double lat_deg) {
  return qusi::geom::unit_from_lonlat(
      {qusi::geom::deg_to_rad(lon_deg), qusi::geom::deg_to_rad(lat_deg)});
}

TEST(StormForcing, CaseFileSamplesMatchTheIndependentReader) {
  const qusi::cases::CaseConfig c =
      qusi::cases::parse_case_file(storm_case(lattice_at(-169.0, 66.0), 3600.0), "storm.toml", ".");
  EXPECT_EQ(c.wind.netcdf.u_variable, "u10");
  EXPECT_EQ(c.ocean.netcdf.v_variable, "vo");
  const qusi::model::ForcingField wind = qusi::model::make_forcing_field(c.wind);
  qusi::model::FieldConfig ocean_cfg = c.ocean;
  const qusi::model::ForcingField ocean = qusi::model::make_forcing_field(ocean_cfg);
  std::ifstream in(env("QUSI_STORM_EXPECTED"));
  ASSERT_TRUE(in.good());
  std::string line;
  int samples = 0;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string kind, u, v;
    double lon = 0, lat = 0, t = 0;
    s >> kind >> lon >> lat >> t >> u >> v;
    ASSERT_TRUE(kind == "wind" || kind == "ocean") << line;
    const qusi::model::ForcingField& f = kind == "wind" ? wind : ocean;
    if (u == "masked") {
      const std::string m = input_error_of([&] { (void)f.sample_en(at(lon, lat), t); });
      EXPECT_NE(m.find("has no valid grid node"), std::string::npos) << m;
    } else {
      const qusi::model::Vec2 w = f.sample_en(at(lon, lat), t);
      // The same double arithmetic on the same packed integers (packed * scale + offset): only
      // the lon/lat -> unit vector -> lon/lat round trip (~1e-15 relative) separates them.
      EXPECT_NEAR(w.x(), std::stod(u), 1e-9) << line;
      EXPECT_NEAR(w.y(), std::stod(v), 1e-9) << line;
    }
    ++samples;
  }
  EXPECT_EQ(samples, 8);
}

TEST(StormForcing, RunStartChecksCoverageInSpaceAndTime) {
  using qusi::cases::make_world_spec;
  using qusi::cases::parse_case_file;
  // In the strait (66 N, 169 W = 191 E: the 0..360 wind grid and the ±180 ocean grid): fine.
  EXPECT_NO_THROW((void)make_world_spec(
      parse_case_file(storm_case(lattice_at(-169.0, 66.0), 96 * 3600.0), "storm.toml", ".")));
  // Longer than the file's 96 hours: refused, naming the records and the key to check.
  std::string m = input_error_of([&] {
    (void)make_world_spec(
        parse_case_file(storm_case(lattice_at(-169.0, 66.0), 100 * 3600.0), "storm.toml", "."));
  });
  EXPECT_NE(m.find("[forcing.wind]: the records of"), std::string::npos) << m;
  EXPECT_NE(m.find("345600 s"), std::string::npos) << m;
  EXPECT_NE(m.find("check time.reference_date"), std::string::npos) << m;
  // On the ocean file's land corner (63.6 N, 163.2 W): refused by the coverage check.
  m = input_error_of([&] {
    (void)make_world_spec(
        parse_case_file(storm_case(lattice_at(-163.2, 63.6), 3600.0), "storm.toml", "."));
  });
  EXPECT_NE(m.find("ocean: point"), std::string::npos) << m;
  EXPECT_NE(m.find("has no valid grid node"), std::string::npos) << m;
  // West of the box (175 E): outside the wind grid.
  m = input_error_of([&] {
    (void)make_world_spec(
        parse_case_file(storm_case(lattice_at(175.0, 66.0), 3600.0), "storm.toml", "."));
  });
  EXPECT_NE(m.find("outside the forcing grid"), std::string::npos) << m;
}

}  // namespace
