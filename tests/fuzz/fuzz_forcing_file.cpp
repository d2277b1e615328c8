// libFuzzer harness: the gridded forcing reader (load_gridded_field, core/model/forcing_field.hpp)
// on well-formed HDF5 files of fuzzed content. Mutating raw HDF5 bytes would only fuzz libhdf5's
// own parser (which crashes on corrupt files and is not ours to fix), so the fuzzer's bytes are
// decoded into datasets instead: for each of the five datasets of the format, whether it exists,
// its element type, rank, shape (small, or declared far beyond its data through an extensible
// dataset that costs no disk space) and values (including NaN, infinities and extremes), and the
// `units` attribute (missing, a fixed-length string, a variable-length string, a number). The
// file is written through the project's HDF5 adapter, then read; an accepted field is sampled.
#include <fuzzer/FuzzedDataProvider.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/geom/sphere.hpp"
#include "core/model/forcing_field.hpp"
#include "core/model/h5.hpp"
#include "core/model/h5_fixed_string.hpp"
#include "tests/fuzz/fuzz_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace qusi;
using model::h5::DType;
using model::h5::Shape;

// Values worth trying besides arbitrary ones: axis-like degrees, the edges of the allowed ranges,
// and everything that is not a finite number.
double value(FuzzedDataProvider& in) {
  static constexpr std::array<double, 14> kSpecial{0.0,
                                                   -0.0,
                                                   1.0,
                                                   90.0,
                                                   -90.0,
                                                   180.0,
                                                   -180.0,
                                                   360.0,
                                                   1e308,
                                                   -1e308,
                                                   5e-324,
                                                   std::numeric_limits<double>::infinity(),
                                                   -std::numeric_limits<double>::infinity(),
                                                   std::numeric_limits<double>::quiet_NaN()};
  switch (in.ConsumeIntegralInRange<int>(0, 3)) {
    case 0:
      return in.PickValueInArray(kSpecial);
    case 1:
      return static_cast<double>(in.ConsumeIntegralInRange<int>(-200, 400));
    case 2:
      return in.ConsumeFloatingPoint<double>();
    default:
      return in.ConsumeFloatingPointInRange<double>(-100.0, 100.0);
  }
}

// A dimension: usually small; sometimes one beyond the reader's limits.
std::size_t extent(FuzzedDataProvider& in) {
  static constexpr std::array<std::size_t, 4> kHuge{1'000'001, std::size_t{1} << 20,
                                                    std::size_t{1} << 32, std::size_t{1} << 40};
  return in.ConsumeIntegralInRange<int>(0, 15) == 0 ? in.PickValueInArray(kHuge)
                                                    : in.ConsumeIntegralInRange<std::size_t>(0, 6);
}

// Ascending axis values most of the time (so that the fuzzer gets past the axis checks), arbitrary
// otherwise.
std::vector<double> values(FuzzedDataProvider& in, std::size_t count, bool axis) {
  std::vector<double> out(count);
  double x = axis ? in.ConsumeFloatingPointInRange<double>(-200.0, 200.0) : 0.0;
  const bool ascending = axis && in.ConsumeBool();
  for (double& v : out) {
    if (ascending) {
      x += in.ConsumeFloatingPointInRange<double>(0.0, 30.0);
      v = x;
    } else {
      v = value(in);
    }
  }
  return out;
}

void write_dataset(model::h5::File& f, FuzzedDataProvider& in, const char* name, std::size_t rank,
                   bool axis) {
  if (in.ConsumeIntegralInRange<int>(0, 19) == 0) return;  // missing
  if (in.ConsumeIntegralInRange<int>(0, 29) == 0) {        // a group of that name
    f.create_group(name);
    return;
  }
  if (in.ConsumeIntegralInRange<int>(0, 9) == 0)
    rank = in.ConsumeIntegralInRange<std::size_t>(0, 4);
  Shape shape(rank);
  for (std::size_t& d : shape) d = extent(in);
  const auto type = static_cast<DType>(
      in.ConsumeIntegralInRange<int>(0, 9) == 0 ? in.ConsumeIntegralInRange<int>(1, 2) : 0);
  const std::size_t count = model::h5::element_count(shape);
  model::h5::Dataset ds;
  if (rank > 0 && count > 4096) {
    // Declared, not written: an extensible dataset resized to its first extent (inner extents
    // above the chunk limit of HDF5 are refused by the adapter, which is fine: no file then).
    const Shape inner(shape.begin() + 1, shape.end());
    ds = f.create_extensible(name, type, inner, {1, 0});
    ds.resize_rows(shape[0]);
  } else if (type == DType::f64) {
    ds = f.write_dataset(name, values(in, count, axis), shape);
  } else if (type == DType::i64) {
    std::vector<std::int64_t> v(count);
    for (auto& x : v) x = in.ConsumeIntegral<std::int64_t>();
    ds = f.write_dataset(name, v, shape);
  } else {
    std::vector<std::uint8_t> v(count);
    for (auto& x : v) x = in.ConsumeIntegral<std::uint8_t>();
    ds = f.write_dataset(name, v, shape);
  }
  if (axis) return;
  static constexpr std::array<const char*, 6> kUnits{"m s-1", "m/s", "1", "km/h", "", "m s-1 "};
  switch (in.ConsumeIntegralInRange<int>(0, 5)) {
    case 0:
      break;  // no units
    case 1:
      ds.write_attribute("units", in.PickValueInArray(kUnits));  // variable-length
      break;
    case 2:
      ds.write_attribute("units", value(in));
      break;
    case 3:
      model::h5::write_fixed_string_attribute(ds, "units", in.ConsumeRandomLengthString(80));
      break;
    default:
      model::h5::write_fixed_string_attribute(ds, "units", in.PickValueInArray(kUnits));
      break;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const fs::path path = fuzz::scratch_dir() / "forcing.h5";
  const auto quantity =
      in.ConsumeBool() ? model::FieldQuantity::velocity : model::FieldQuantity::slope;
  // Writing may refuse a combination (an HDF5 limit on chunk sizes, say): no file, nothing to
  // read. Those are the adapter's writer errors, not the reader's.
  const bool written = fuzz::accepts([&] {
    model::h5::File f = model::h5::File::create(path, model::h5::Overwrite::yes);
    write_dataset(f, in, "lon_deg", 1, true);
    write_dataset(f, in, "lat_deg", 1, true);
    write_dataset(f, in, "time_s", 1, true);
    write_dataset(f, in, "u", 3, false);
    write_dataset(f, in, "v", 3, false);
    f.close();
  });
  if (!written) return 0;
  model::FieldConfig config;
  config.label = "wind";
  config.kind = model::FieldKind::gridded;
  config.quantity = quantity;
  config.gridded.file = path;
  config.turning_angle_deg = in.ConsumeFloatingPointInRange<double>(-180.0, 180.0);
  model::ForcingField field;
  if (!fuzz::accepts([&] { field = model::make_forcing_field(config); })) return 0;
  // Sample anywhere: a point outside a non-periodic box is an InputError, never a crash.
  for (int n = 0; n < 8 && in.remaining_bytes() > 0; ++n) {
    const double lon = in.ConsumeFloatingPointInRange<double>(-400.0, 400.0);
    const double lat = in.ConsumeFloatingPointInRange<double>(-90.0, 90.0);
    const double t = value(in);
    fuzz::accepts([&] {
      (void)field.sample_en(geom::unit_from_lonlat({geom::deg_to_rad(lon), geom::deg_to_rad(lat)}),
                            t);
    });
  }
  return 0;
}
