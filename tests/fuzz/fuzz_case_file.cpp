// libFuzzer harness: the case-file reader (cases/case_config.hpp) on arbitrary text, then the
// world builder (make_world_spec, which builds the elements and loads gridded forcing). The
// scratch folder holds the side files a case may name, relative to the case file: an element
// file "elements.toml" (four hexagons near 70 N, 0 E) and a gridded wind "wind.h5" covering
// 10 W-10 E, 60-80 N (the dictionary knows both names).
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string_view>
#include <vector>

#include "cases/case_config.hpp"
#include "cases/lattice.hpp"
#include "core/model/element_file.hpp"
#include "core/model/h5.hpp"
#include "core/model/h5_fixed_string.hpp"
#include "tests/fuzz/fuzz_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace qusi;
namespace h5 = qusi::model::h5;

// Cases that build more elements than this are read but not built: building is linear in the
// element count (up to the reader's limit of 2e7), which is slow, not wrong, and would only
// spend the fuzzer's time.
constexpr std::int64_t kMaxBuiltElements = 2000;

void write_side_files(const fs::path& dir) {
  cases::HexLatticeSpec spec;
  spec.rows = 2;
  spec.cols = 2;
  spec.centre_lat_deg = 70.0;
  std::ofstream(dir / "elements.toml") << model::format_element_file(cases::hex_lattice(spec));

  h5::File f = h5::File::create(dir / "wind.h5", h5::Overwrite::yes);
  const std::vector<double> lon{-10.0, 0.0, 10.0};
  const std::vector<double> lat{60.0, 70.0, 80.0};
  const std::vector<double> time{0.0, 3600.0};
  f.write_dataset("lon_deg", lon, {3});
  f.write_dataset("lat_deg", lat, {3});
  f.write_dataset("time_s", time, {2});
  const std::vector<double> u(18, 5.0);
  const std::vector<double> v(18, -1.0);
  h5::write_fixed_string_attribute(f.write_dataset("u", u, {2, 3, 3}), "units", "m s-1");
  h5::write_fixed_string_attribute(f.write_dataset("v", v, {2, 3, 3}), "units", "m s-1");
  f.close();
}

const fs::path& side_dir() {
  static const fs::path dir = [] {
    const fs::path d = fuzz::scratch_dir() / "case";
    fs::create_directories(d);
    write_side_files(d);
    return d;
  }();
  return dir;
}

// Whether building the world reads only the scratch side files and stays small.
bool worth_building(const cases::CaseConfig& c) {
  const fs::path elements = side_dir() / "elements.toml";
  const fs::path wind = side_dir() / "wind.h5";
  for (const model::FieldConfig* f : {&c.wind, &c.ocean, &c.slope}) {
    if (f->kind == model::FieldKind::gridded && f->gridded.file != wind) return false;
    // A netCDF field would open the file it names (any file the fuzzer can spell): not built.
    if (f->kind == model::FieldKind::netcdf) return false;
  }
  switch (c.elements.source) {
    case cases::ElementSource::file:
      return c.elements.file == elements;
    case cases::ElementSource::lattice:
      return std::int64_t{c.elements.lattice.rows} * c.elements.lattice.cols <= kMaxBuiltElements;
    case cases::ElementSource::builder: {
      const auto it = c.elements.builder_params.find("count");
      return it == c.elements.builder_params.end() ||
             it->second <= static_cast<double>(kMaxBuiltElements);
    }
  }
  return false;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const fs::path& dir = side_dir();
  cases::CaseConfig config;
  if (!fuzz::accepts([&] { config = cases::parse_case_file(text, "fuzz.toml", dir); })) return 0;
  fuzz::accepts([&] { (void)config.effective_parameters(); });
  if (worth_building(config)) fuzz::accepts([&] { (void)cases::make_world_spec(config); });
  return 0;
}
