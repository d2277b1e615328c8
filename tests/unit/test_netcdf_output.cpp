// Run output as netCDF-4 (DESIGN.md "Output", docs/output-format.md "netCDF-4 and CF"): the h5
// adapter's dimension scales, and a real run's file in which every dataset has its dimensions
// attached, in its own group, with extents that match, a long_name, and units exactly where its
// name carries a unit suffix; time coordinates in seconds or in "seconds since" the case's
// reference date; and the reference date's validation. xarray and ncdump opening the same files
// are python/tests/test_netcdf.py.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "cases/case_config.hpp"
#include "core/model/errors.hpp"
#include "core/model/h5.hpp"
#include "tests/support/cli.hpp"

namespace qusi {
namespace {

namespace fs = std::filesystem;
using model::h5::Dataset;
using model::h5::DType;
using model::h5::File;
using model::h5::Group;

class NetcdfOutput : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("qusi_netcdf_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs the two-hexagon case (with `extra` lines added to its [time] table) for 4 s.
  fs::path run_two_hexagons(const std::string& extra) {
    std::ifstream in(fs::path(QUSI_SOURCE_DIR) / "cases/two-hexagons-oscillation.toml");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t at = text.find("[time]\n");
    EXPECT_NE(at, std::string::npos);
    text.insert(at + 7, extra);
    const fs::path c = dir_ / "two.toml";
    std::ofstream(c) << text;
    const fs::path out = dir_ / "two.h5";
    const testing::CliRun r = testing::run_qusi("run '" + c.string() +
                                                "' --quiet --t-end 4 --out '" + out.string() + "'");
    EXPECT_EQ(r.code, 0) << r.err;
    return out;
  }

  fs::path dir_;
};

TEST_F(NetcdfOutput, AdapterAttachesDimensionsAndNamesThem) {
  const fs::path p = dir_ / "d.h5";
  {
    File f = File::create(p);
    Group g = f.create_group("g");
    Dataset time = g.create_extensible("time", DType::f64, {});
    time.append(std::vector<double>{0.0, 0.5, 1.0});
    time.make_coordinate();
    const Dataset element = g.create_dimension("element", 4, false);
    Dataset q = g.create_extensible("q", DType::f64, {4});
    q.append(std::vector<double>(12, 1.0));
    q.attach_dimension(0, time);
    q.attach_dimension(1, element);
    // Rank checks: a coordinate is 1-D, and an axis must exist.
    EXPECT_THROW(q.make_coordinate(), InputError);
    EXPECT_THROW(q.attach_dimension(2, element), std::invalid_argument);
  }
  const File f = File::open_read_only(p);
  const Dataset q = f.open_dataset("g/q");
  EXPECT_FALSE(q.is_dimension_scale());
  EXPECT_EQ(q.dimension_names(), (std::vector<std::string>{"time", "element"}));
  EXPECT_TRUE(f.open_dataset("g/time").is_dimension_scale());
  const Dataset element = f.open_dataset("g/element");
  EXPECT_TRUE(element.is_dimension_scale());
  EXPECT_EQ(element.shape(), (model::h5::Shape{4}));
  // netCDF-C's mark of a dimension without a coordinate variable, which netCDF-C and h5netcdf
  // read to hide the dataset (they compare the prefix).
  const std::string name = element.read_attribute<std::string>("NAME");
  EXPECT_EQ(name.rfind("This is a netCDF dimension but not a netCDF variable.", 0), 0u) << name;
  EXPECT_EQ(f.open_dataset("g/time").read_attribute<std::string>("NAME"), "time");
}

// Units a dataset's name says it has (docs/output-format.md: units in names). The check of
// the written `units` attribute against this catches a table entry that gives a dataset the
// wrong unit or none.
std::string unit_of_name(const std::string& name) {
  static const std::vector<std::pair<std::string, std::string>> suffixes = {
      {"_kg_m3", "kg m-3"}, {"_kg_m2", "kg m2"}, {"_rad_s", "rad s-1"}, {"_m_s", "m s-1"},
      {"_m2", "m2"},        {"_Pa", "Pa"},       {"_kg", "kg"},         {"_deg", "degree"},
      {"_N", "N"},          {"_J", "J"},         {"_m", "m"},           {"_s", "s"}};
  for (const auto& [suffix, unit] : suffixes) {
    if (name.size() > suffix.size() &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
      return unit;
    }
  }
  return "";
}

TEST_F(NetcdfOutput, EveryDatasetOfARunHasItsDimensionsInItsGroupAndCfAttributes) {
  const fs::path out = run_two_hexagons("");
  const File f = File::open_read_only(out);
  EXPECT_EQ(f.read_attribute<std::string>("Conventions"), "CF-1.8");
  EXPECT_EQ(f.read_attribute<std::int64_t>("format_version"), 5);
  int variables = 0;
  for (const std::string& group_name : f.child_names()) {
    if (group_name == "params") continue;  // attributes only
    const Group g = f.open_group(group_name);
    std::map<std::string, std::size_t> scale_length;
    std::set<std::string> unlimited_dims;
    for (const std::string& name : g.child_names()) {
      const Dataset d = g.open_dataset(name);
      if (d.is_dimension_scale()) {
        scale_length[name] = d.rows();
        if (d.extensible()) unlimited_dims.insert(name);
      }
    }
    for (const std::string& name : g.child_names()) {
      const Dataset d = g.open_dataset(name);
      const bool dimension_only =
          d.is_dimension_scale() &&
          d.read_attribute<std::string>("NAME").rfind("This is a netCDF dimension", 0) == 0;
      if (dimension_only) continue;
      ++variables;
      SCOPED_TRACE(d.path());
      const std::vector<std::string> dims = d.dimension_names();
      const model::h5::Shape shape = d.shape();
      ASSERT_EQ(dims.size(), shape.size());
      for (std::size_t axis = 0; axis < dims.size(); ++axis) {
        // A coordinate variable is its own dimension; every other axis has a scale attached.
        const std::string dim = d.is_dimension_scale() ? name : dims[axis];
        ASSERT_TRUE(scale_length.count(dim)) << "axis " << axis << ": no dimension in /"
                                             << group_name << " (got '" << dims[axis] << "')";
        // An unlimited dimension without a coordinate takes the longest attached dataset's
        // length (netCDF-C, h5netcdf); every other dimension's extent is the dataset's.
        if (!(unlimited_dims.count(dim) && !d.is_dimension_scale() && scale_length[dim] == 0)) {
          EXPECT_EQ(scale_length[dim], shape[axis]) << "axis " << axis << " (" << dim << ")";
        }
      }
      EXPECT_TRUE(d.has_attribute("long_name"));
      const std::string expected = unit_of_name(name);
      if (name == "time") {
        EXPECT_EQ(d.read_attribute<std::string>("units"), "s");
        EXPECT_EQ(d.read_attribute<std::string>("standard_name"), "time");
      } else if (!expected.empty()) {
        ASSERT_TRUE(d.has_attribute("units"));
        EXPECT_EQ(d.read_attribute<std::string>("units"), expected);
      }
    }
  }
  // Every group's datasets were seen: a walk that found nothing must not pass.
  EXPECT_GT(variables, 60);
  // The CF ragged-array counts agree with the row starts they sit beside.
  const auto start = f.read<std::int64_t>("contacts/frame_start").values;
  const auto count = f.read<std::int64_t>("contacts/contact_count").values;
  ASSERT_EQ(start.size(), count.size());
  ASSERT_GE(start.size(), 2u);
  for (std::size_t k = 0; k + 1 < start.size(); ++k) EXPECT_EQ(start[k] + count[k], start[k + 1]);
  EXPECT_EQ(start.back() + count.back(),
            static_cast<std::int64_t>(f.open_dataset("contacts/bond").rows()));
  EXPECT_EQ(
      f.open_dataset("contacts/contact_count").read_attribute<std::string>("sample_dimension"),
      "contact");
  EXPECT_EQ(f.read<double>("frames/time").values, f.read<double>("frames/t_s").values);
  EXPECT_EQ(f.read<double>("energy/time").values, f.read<double>("energy/t_s").values);
}

TEST_F(NetcdfOutput, ReferenceDateMakesTheTimeUnitsSecondsSinceIt) {
  const fs::path out = run_two_hexagons("reference_date = \"2021-02-15T12:00:00Z\"\n");
  const File f = File::open_read_only(out);
  for (const char* t : {"frames/time", "contacts/time", "energy/time"}) {
    const Dataset d = f.open_dataset(t);
    EXPECT_EQ(d.read_attribute<std::string>("units"), "seconds since 2021-02-15 12:00:00") << t;
    EXPECT_EQ(d.read_attribute<std::string>("calendar"), "proleptic_gregorian") << t;
  }
  // The plain series keep seconds from the start.
  EXPECT_EQ(f.open_dataset("frames/t_s").read_attribute<std::string>("units"), "s");
}

TEST(ReferenceDate, AcceptsRealDatesAndTimesOnly) {
  for (const char* ok : {"", "2021-02-15", "2024-02-29", "2000-02-29", "1979-12-31T23:59:59Z",
                         "2021-02-15T00:00:00Z"}) {
    EXPECT_FALSE(cases::reference_date_problem(ok).has_value()) << ok;
  }
  for (const char* bad : {"2023-02-29", "1900-02-29", "2021-04-31", "2021-13-01", "2021-00-10",
                          "2021-1-15", "2021-02-15T24:00:00Z", "2021-02-15T12:60:00Z",
                          "2021-02-15T12:00:00", "2021-02-15 12:00:00", "21-02-15", "today"}) {
    EXPECT_TRUE(cases::reference_date_problem(bad).has_value()) << bad;
  }
  EXPECT_EQ(cases::cf_reference_date("2021-02-15"), "2021-02-15 00:00:00");
  EXPECT_EQ(cases::cf_reference_date("1979-12-31T23:59:58Z"), "1979-12-31 23:59:58");
}

TEST(ReferenceDate, ABadDateInACaseFileExitsTwoNamingTheKey) {
  const fs::path dir = fs::temp_directory_path() / ("qusi_refdate_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ifstream in(fs::path(QUSI_SOURCE_DIR) / "cases/two-hexagons-oscillation.toml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text.insert(text.find("[time]\n") + 7, "reference_date = \"2023-02-29\"\n");
  std::ofstream(dir / "bad.toml") << text;
  const fs::path out = dir / "bad.h5";
  const testing::CliRun r =
      testing::run_qusi("run '" + (dir / "bad.toml").string() + "' --out '" + out.string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("reference_date"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bad.toml"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("28 days"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace qusi
