// The HDF5 adapter (core/model/h5.hpp): round trips of every element type, shape and attribute
// kind, extensible datasets, the overwrite guard, error messages that name the file and the
// object, silence on stderr, and interchange with h5py in both directions.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "core/model/errors.hpp"
#include "core/model/h5.hpp"
#include "core/model/h5_fixed_string.hpp"
#include "tests/support/errors.hpp"

namespace qusi::model::h5 {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test, removed afterwards.
class H5Test : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ =
        fs::temp_directory_path() / ("qusi_h5_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const std::string& name) const { return dir_ / name; }

  fs::path dir_;
};

// Runs f, which must throw InputError, and returns the message.
using qusi::testing::input_error_of;

#define EXPECT_HAS(text, part) \
  EXPECT_NE(std::string(text).find(part), std::string::npos) << "in: " << (text)

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof(double)) == 0;
}

TEST_F(H5Test, DatasetsRoundTripEveryTypeAndShape) {
  const std::vector<double> d1{1.5,
                               -0.0,
                               std::numeric_limits<double>::denorm_min(),
                               1e308,
                               std::numeric_limits<double>::quiet_NaN(),
                               -std::numeric_limits<double>::infinity()};
  std::vector<double> d3(2 * 3 * 4);
  for (std::size_t i = 0; i < d3.size(); ++i) d3[i] = 0.1 * static_cast<double>(i) - 1.0;
  const std::vector<std::int64_t> i2{std::numeric_limits<std::int64_t>::min(), -1, 0,
                                     std::numeric_limits<std::int64_t>::max(), 42, 7};
  const std::vector<std::uint8_t> u1{0, 1, 127, 255};
  const std::vector<double> scalar{3.25};
  const std::vector<double> empty;
  {
    File f = File::create(file("a.h5"));
    f.write_dataset("d1", d1, {6});
    f.write_dataset("/g/h/d3", d3, {2, 3, 4});  // intermediate groups are created
    Group g = f.open_group("g");
    g.write_dataset("i2", i2, {3, 2});
    g.write_dataset("h/u1", u1, {4});
    f.write_dataset("scalar", scalar, {});
    f.write_dataset("empty", empty, {0, 5});
    f.close();
  }
  const File f = File::open_read_only(file("a.h5"));
  EXPECT_TRUE(f.read_only());
  const Array<double> r1 = f.read<double>("d1");
  ASSERT_EQ(r1.shape, (Shape{6}));
  ASSERT_EQ(r1.values.size(), d1.size());
  for (std::size_t i = 0; i < d1.size(); ++i) {
    EXPECT_TRUE(same_bits(r1.values[i], d1[i])) << i;  // bitwise, including -0 and NaN
  }
  const Array<double> r3 = f.read<double>("/g/h/d3", 3);
  EXPECT_EQ(r3.shape, (Shape{2, 3, 4}));
  EXPECT_EQ(r3.values, d3);
  const Array<std::int64_t> ri = f.open_group("g").read<std::int64_t>("i2");
  EXPECT_EQ(ri.shape, (Shape{3, 2}));
  EXPECT_EQ(ri.values, i2);
  const Array<std::uint8_t> ru = f.read<std::uint8_t>("g/h/u1");
  EXPECT_EQ(ru.shape, (Shape{4}));
  EXPECT_EQ(ru.values, u1);
  const Array<double> rs = f.read<double>("scalar", 0);
  EXPECT_TRUE(rs.shape.empty());
  EXPECT_EQ(rs.values, scalar);
  const Array<double> re = f.read<double>("empty");
  EXPECT_EQ(re.shape, (Shape{0, 5}));
  EXPECT_TRUE(re.values.empty());
  // Integers read as double are converted exactly (small values).
  EXPECT_EQ(f.read<double>("g/h/u1").values, (std::vector<double>{0, 1, 127, 255}));
  EXPECT_EQ(f.child_names(), (std::vector<std::string>{"d1", "empty", "g", "scalar"}));
  EXPECT_EQ(f.open_group("g").child_names(), (std::vector<std::string>{"h", "i2"}));
}

TEST_F(H5Test, AttributesRoundTripOnFileGroupAndDataset) {
  const std::vector<double> arr{1.0, -2.5, 1e-300};
  {
    File f = File::create(file("attr.h5"));
    f.write_attribute("pi", 3.141592653589793);
    f.write_attribute("count", std::int64_t{-9007199254740993});  // not representable in double
    f.write_attribute("small", 7);
    f.write_attribute("name", "sea ice – Meereis ❄");  // non-ASCII UTF-8
    f.write_attribute("blank", "");
    Group g = f.create_group("run/params");
    g.write_attribute("dt_s", 0.5);
    g.write_attribute("vec", std::span<const double>(arr));
    g.write_attribute("none", std::span<const double>());
    Dataset d = g.write_dataset("x", std::vector<double>{1.0, 2.0}, {2});
    d.write_attribute("units", "m");
    // Replacing an attribute with one of another type.
    d.write_attribute("units", 2.0);
    d.write_attribute("units", "m s-1");
  }
  const File f = File::open_read_only(file("attr.h5"));
  EXPECT_EQ(f.read_attribute<double>("pi"), 3.141592653589793);
  EXPECT_EQ(f.read_attribute<std::int64_t>("count"), -9007199254740993);
  EXPECT_EQ(f.read_attribute<std::int64_t>("small"), 7);
  EXPECT_EQ(f.read_attribute<std::string>("name"), "sea ice – Meereis ❄");
  EXPECT_EQ(f.read_attribute<std::string>("blank"), "");
  EXPECT_TRUE(f.has_attribute("pi"));
  EXPECT_FALSE(f.has_attribute("missing"));
  const Group g = f.open_group("/run/params");
  EXPECT_EQ(g.path(), "/run/params");
  EXPECT_EQ(g.read_attribute<double>("dt_s"), 0.5);
  EXPECT_EQ(g.read_attribute<std::vector<double>>("vec"), arr);
  EXPECT_TRUE(g.read_attribute<std::vector<double>>("none").empty());
  const Dataset d = g.open_dataset("x");
  EXPECT_EQ(d.path(), "/run/params/x");
  EXPECT_EQ(d.read_attribute<std::string>("units"), "m s-1");
}

TEST_F(H5Test, ExtensibleDatasetsAppendAndReadRows) {
  const std::size_t per_row = 2 * 3;
  std::vector<double> all;
  {
    File f = File::create(file("ext.h5"));
    Dataset q =
        f.create_extensible("frames/q", DType::f64, {2, 3}, {.chunk_rows = 4, .deflate_level = 1});
    EXPECT_TRUE(q.extensible());
    EXPECT_EQ(q.rows(), 0u);
    // Appends of 3, 0 and 5 rows cross chunk boundaries (4 rows per chunk).
    for (const std::size_t n : {3u, 0u, 5u}) {
      std::vector<double> rows(n * per_row);
      for (double& x : rows) {
        x = std::sqrt(static_cast<double>(all.size()) + 0.5);
        all.push_back(x);
      }
      q.append(rows);
    }
    EXPECT_EQ(q.rows(), 8u);
    Dataset steps = f.create_extensible("frames/step", DType::i64, {});
    steps.append(std::vector<std::int64_t>{10, 20});
    steps.append(std::vector<std::int64_t>{30});
    Dataset flags = f.create_extensible("frames/flag", DType::u8, {3}, {.chunk_rows = 1});
    flags.append(std::vector<std::uint8_t>{1, 0, 1, 0, 0, 1});
    f.flush();
  }
  {
    File f = File::open_read_write(file("ext.h5"));
    Dataset q = f.open_dataset("frames/q");
    EXPECT_EQ(q.shape(), (Shape{8, 2, 3}));
    const Array<double> mid = q.read_rows<double>(2, 7);
    EXPECT_EQ(mid.shape, (Shape{5, 2, 3}));
    EXPECT_EQ(mid.values,
              std::vector<double>(all.begin() + 2 * per_row, all.begin() + 7 * per_row));
    EXPECT_EQ(q.read_rows<double>(3, 3).shape, (Shape{0, 2, 3}));
    // Restart: drop the last rows, append others.
    q.resize_rows(6);
    const std::vector<double> extra(per_row, -1.0);
    q.append(extra);
    const Array<double> whole = q.read<double>();
    EXPECT_EQ(whole.shape, (Shape{7, 2, 3}));
    EXPECT_EQ(std::vector<double>(whole.values.begin(), whole.values.begin() + 6 * per_row),
              std::vector<double>(all.begin(), all.begin() + 6 * per_row));
    EXPECT_EQ(std::vector<double>(whole.values.begin() + 6 * per_row, whole.values.end()), extra);
    EXPECT_EQ(f.read<std::int64_t>("frames/step").values, (std::vector<std::int64_t>{10, 20, 30}));
    const Array<std::uint8_t> fl = f.open_dataset("frames/flag").read_rows<std::uint8_t>(1, 2);
    EXPECT_EQ(fl.values, (std::vector<std::uint8_t>{0, 0, 1}));
    // Misuse: a partial row, a wrong element type, rows past the end, a fixed dataset.
    EXPECT_THROW(q.append(std::vector<double>(per_row + 1, 0.0)), std::invalid_argument);
    const std::string type_msg =
        input_error_of([&] { q.append(std::vector<std::int64_t>(per_row, 0)); });
    EXPECT_NE(type_msg.find("/frames/q"), std::string::npos) << type_msg;
    EXPECT_NE(type_msg.find("float64"), std::string::npos) << type_msg;
    const std::string rows_msg = input_error_of([&] { (void)q.read_rows<double>(5, 8); });
    EXPECT_NE(rows_msg.find("7 rows"), std::string::npos) << rows_msg;
    Dataset fixed = f.write_dataset("fixed", std::vector<double>{1.0}, {1});
    EXPECT_FALSE(fixed.extensible());
    const std::string fixed_msg = input_error_of([&] { fixed.append(std::vector<double>{2.0}); });
    EXPECT_NE(fixed_msg.find("not extensible"), std::string::npos) << fixed_msg;
  }
}

TEST_F(H5Test, CreateRefusesToOverwriteUnlessAsked) {
  const fs::path p = file("run.h5");
  {
    File f = File::create(p);
    f.write_attribute("generation", 1);
  }
  const std::string msg = input_error_of([&] { (void)File::create(p); });
  EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("overwrite"), std::string::npos) << msg;
  EXPECT_EQ(File::open_read_only(p).read_attribute<std::int64_t>("generation"), 1);  // untouched
  {
    File f = File::create(p, Overwrite::yes);
    f.write_attribute("generation", 2);
  }
  const File f = File::open_read_only(p);
  EXPECT_EQ(f.read_attribute<std::int64_t>("generation"), 2);
  EXPECT_EQ(f.child_names().size(), 0u);
}

TEST_F(H5Test, ErrorsNameFileAndPathAndPrintNothing) {
  const fs::path p = file("err.h5");
  {
    File f = File::create(p);
    f.write_dataset("grid/lon_deg", std::vector<double>{0.0, 1.0}, {2});
    f.write_dataset("grid/n", std::vector<std::int64_t>{3}, {1});
    f.write_attribute("label", "x");
  }
  ::testing::internal::CaptureStderr();
  File f = File::open_read_only(p);
  const auto expect_names = [&](const std::string& msg, const std::string& path) {
    EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
  };
  const std::string missing = input_error_of([&] { (void)f.read<double>("grid/lat_deg"); });
  expect_names(missing, "/grid/lat_deg");
  EXPECT_NE(missing.find("no such dataset"), std::string::npos) << missing;
  expect_names(input_error_of([&] { (void)f.read<double>("/nothere/x"); }), "/nothere/x");
  expect_names(input_error_of([&] { (void)f.open_group("grid/lon_deg"); }), "/grid/lon_deg");
  const std::string rank = input_error_of([&] { (void)f.read<double>("grid/lon_deg", 3); });
  expect_names(rank, "/grid/lon_deg");
  EXPECT_NE(rank.find("rank 1"), std::string::npos) << rank;
  const std::string type = input_error_of([&] { (void)f.read<std::int64_t>("grid/lon_deg"); });
  expect_names(type, "/grid/lon_deg");
  EXPECT_NE(type.find("float64"), std::string::npos) << type;
  expect_names(input_error_of([&] { (void)f.read<std::uint8_t>("grid/n"); }), "/grid/n");
  const std::string attr =
      input_error_of([&] { (void)f.open_dataset("grid/lon_deg").read_attribute<double>("units"); });
  expect_names(attr, "/grid/lon_deg");
  EXPECT_NE(attr.find("'units'"), std::string::npos) << attr;
  const std::string attr_type = input_error_of([&] { (void)f.read_attribute<double>("label"); });
  EXPECT_NE(attr_type.find("'label'"), std::string::npos) << attr_type;
  EXPECT_NE(attr_type.find("string"), std::string::npos) << attr_type;
  // Writing into a read-only file fails inside HDF5: its error stack goes into the message.
  const std::string ro = input_error_of([&] {
    File g = File::open_read_only(p);
    g.write_attribute("x", 1.0);
  });
  expect_names(ro, "/");
  EXPECT_NE(ro.find("HDF5:"), std::string::npos) << ro;
  const std::string absent = input_error_of([&] { (void)File::open_read_only(file("absent.h5")); });
  EXPECT_NE(absent.find(file("absent.h5").string()), std::string::npos) << absent;
  EXPECT_NE(absent.find("no such file"), std::string::npos) << absent;
  { std::ofstream(file("text.h5")) << "not hdf5\n"; }
  const std::string not_h5 = input_error_of([&] { (void)File::open_read_only(file("text.h5")); });
  EXPECT_NE(not_h5.find("text.h5"), std::string::npos) << not_h5;
  EXPECT_NE(not_h5.find("not an HDF5 file"), std::string::npos) << not_h5;
  // Creating over an existing group or dataset is refused (HDF5 refuses to reopen a file for
  // writing while it is open read-only, so close it first).
  f.close();
  {
    File g = File::open_read_write(p);
    expect_names(input_error_of([&] { (void)g.create_group("grid"); }), "/grid");
    expect_names(
        input_error_of([&] { (void)g.write_dataset("grid/n", std::vector<double>{1.0}, {1}); }),
        "/grid/n");
    EXPECT_EQ(g.require_group("grid").path(), "/grid");
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");  // HDF5 printed nothing
}

TEST_F(H5Test, ExistsNeverThrows) {
  File f = File::create(file("exists.h5"));
  f.write_dataset("a/b/c", std::vector<double>{1.0}, {1});
  EXPECT_TRUE(f.exists("a"));
  EXPECT_TRUE(f.exists("/a/b"));
  EXPECT_TRUE(f.exists("a/b/c"));
  EXPECT_TRUE(f.exists("/"));
  EXPECT_FALSE(f.exists("a/x"));
  EXPECT_FALSE(f.exists("x/y/z"));    // missing intermediate group
  EXPECT_FALSE(f.exists("a/b/c/d"));  // intermediate component is a dataset
  EXPECT_TRUE(f.open_group("a").exists("b/c"));
  EXPECT_FALSE(f.open_group("a").exists("c"));
}

TEST_F(H5Test, MisuseIsInvalidArgument) {
  File f = File::create(file("misuse.h5"));
  EXPECT_THROW(f.write_dataset("x", std::vector<double>{1.0, 2.0}, {3}), std::invalid_argument);
  EXPECT_THROW(f.create_extensible("e", DType::f64, {2}, {.chunk_rows = 0}), std::invalid_argument);
  EXPECT_THROW(f.create_extensible("e", DType::f64, {0}), std::invalid_argument);
  EXPECT_THROW(f.create_extensible("e", DType::f64, {2}, {.chunk_rows = 8, .deflate_level = 10}),
               std::invalid_argument);
  EXPECT_FALSE(f.exists("x"));
  EXPECT_FALSE(f.exists("e"));
}

// h5py (Debian python3-h5py, a declared dependency) must read what the adapter writes, and the
// adapter must read what h5py writes (h5py stores fixed-length byte strings and int32 too).
// The pieces the netCDF forcing reader uses: a block of a 4-D dataset (one depth level), the
// stored element type, the paths of attached dimension scales, and text attributes of either
// string kind within a byte limit.
TEST_F(H5Test, BlocksTypesScalePathsAndShortStrings) {
  const fs::path p = file("nc.h5");
  {
    File f = File::create(p);
    std::vector<double> v(2 * 3 * 2 * 2);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<double>(i);
    Dataset d = f.write_dataset("v", v, {2, 3, 2, 2});
    Dataset depth = f.write_dataset("depth", std::vector<double>{1.0, 2.0, 3.0}, {3});
    depth.make_coordinate();
    d.attach_dimension(1, depth);
    d.write_attribute("units", "m s-1");
    f.write_dataset("i", std::vector<std::int64_t>{1, 2}, {2});
  }
  const File f = File::open_read_only(p);
  const Dataset d = f.open_dataset("v");
  // Level 1 of both records: [k][1][j][i] = 12 k + 4 + 2 j + i.
  const Array<double> b = d.read_block({0, 1, 0, 0}, {2, 1, 2, 2});
  EXPECT_EQ(b.shape, (Shape{2, 1, 2, 2}));
  EXPECT_EQ(b.values, (std::vector<double>{4, 5, 6, 7, 16, 17, 18, 19}));
  EXPECT_HAS(input_error_of([&] {
               (void)d.read_block({0, 3, 0, 0}, {1, 1, 1, 1});
             }),
             "block [0, 3, 0, 0] + [1, 1, 1, 1] requested; the dataset has shape [2, 3, 2, 2]");
  EXPECT_THROW((void)d.read_block({0, 0}, {1, 1}), std::invalid_argument);
  EXPECT_EQ(d.element_type(), "float64");
  EXPECT_EQ(f.open_dataset("i").element_type(), "int64");
  EXPECT_EQ(d.dimension_scale_paths(), (std::vector<std::string>{"", "/depth", "", ""}));
  EXPECT_EQ(d.dimension_names(), (std::vector<std::string>{"", "depth", "", ""}));
  EXPECT_EQ(read_short_string_attribute(d, "units", 16), "m s-1");
  EXPECT_HAS(input_error_of([&] { (void)read_short_string_attribute(d, "units", 3); }),
             "is a string of 6 bytes");
}

TEST_F(H5Test, InterchangesWithH5py) {
  const fs::path python = "/usr/bin/python3";
  ASSERT_TRUE(fs::exists(python)) << "python3 (Debian) is a declared dependency";
  ASSERT_EQ(std::system("/usr/bin/python3 -c 'import h5py, numpy' >/dev/null 2>&1"), 0)
      << "python3-h5py and python3-numpy are declared dependencies";
  const fs::path ours = file("ours.h5");
  const fs::path theirs = file("theirs.h5");
  {
    File f = File::create(ours);
    f.write_attribute("title", "QuSI ❄");
    f.write_attribute("dt_s", 0.25);
    f.write_attribute("steps", std::int64_t{1} << 40);
    const std::vector<double> box{-170.0, 63.0, 165.0, 68.0};
    f.write_attribute("box_deg", std::span<const double>(box));
    f.write_dataset("grid/u", std::vector<double>{1, 2, 3, 4, 5, 6}, {2, 3});
    f.write_dataset("ids", std::vector<std::int64_t>{-5, 6}, {2});
    f.write_dataset("mask", std::vector<std::uint8_t>{1, 0, 1}, {3});
    Dataset e = f.create_extensible("energy/kinetic_J", DType::f64, {},
                                    {.chunk_rows = 2, .deflate_level = 4});
    e.append(std::vector<double>{0.5, 1.5, 2.5});
  }
  const fs::path script = file("check.py");
  std::ofstream(script) << R"(import sys, h5py, numpy as np
ours, theirs = sys.argv[1], sys.argv[2]
with h5py.File(ours, "r") as f:
    # Fixed-length UTF-8 strings (h5.hpp): h5py gives bytes, the type says UTF-8.
    assert f.attrs["title"].decode("utf-8") == "QuSI \u2744", f.attrs["title"]
    assert h5py.check_string_dtype(f.attrs.get_id("title").dtype).encoding == "utf-8"
    assert h5py.check_string_dtype(f.attrs.get_id("title").dtype).length is not None
    assert f.attrs["dt_s"] == 0.25
    assert f.attrs["steps"] == 2**40
    assert list(f.attrs["box_deg"]) == [-170.0, 63.0, 165.0, 68.0]
    u = f["grid/u"][...]
    assert u.dtype == np.float64 and u.shape == (2, 3) and u[1, 2] == 6.0
    assert f["ids"].dtype == np.int64 and list(f["ids"][...]) == [-5, 6]
    assert f["mask"].dtype == np.uint8 and list(f["mask"][...]) == [1, 0, 1]
    e = f["energy/kinetic_J"]
    assert e.maxshape == (None,) and e.compression == "gzip" and list(e[...]) == [0.5, 1.5, 2.5]
with h5py.File(theirs, "w") as f:
    f.attrs["fixed"] = np.bytes_(b"fixed-length")
    f.attrs["text"] = "variable"
    f.attrs["n32"] = np.int32(-12)
    f.create_dataset("f32", data=np.array([0.5, -1.25], dtype=np.float32))
    f.create_dataset("i16", data=np.array([[1, -2], [3, 4]], dtype=np.int16))
)";
  const std::string cmd =
      "/usr/bin/python3 " + script.string() + " " + ours.string() + " " + theirs.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const File f = File::open_read_only(theirs);
  EXPECT_EQ(f.read_attribute<std::string>("fixed"), "fixed-length");
  EXPECT_EQ(f.read_attribute<std::string>("text"), "variable");
  EXPECT_EQ(f.read_attribute<std::int64_t>("n32"), -12);
  EXPECT_EQ(f.read<double>("f32").values, (std::vector<double>{0.5, -1.25}));
  const Array<std::int64_t> i16 = f.read<std::int64_t>("i16");
  EXPECT_EQ(i16.shape, (Shape{2, 2}));
  EXPECT_EQ(i16.values, (std::vector<std::int64_t>{1, -2, 3, 4}));
}

}  // namespace
}  // namespace qusi::model::h5
