// libFuzzer harness: the element-file reader (core/model/element_file.hpp) on arbitrary text.
// Accepted files must also build model elements and survive the writer's round trip
// (parse(format(f)) reproduces f's records exactly, as element_file.hpp promises).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/geom/sphere.hpp"
#include "core/model/element_file.hpp"
#include "tests/fuzz/fuzz_support.hpp"

namespace {

bool same_records(const qusi::model::ElementFile& a, const qusi::model::ElementFile& b) {
  if (a.records.size() != b.records.size()) return false;
  for (std::size_t i = 0; i < a.records.size(); ++i) {
    const auto& x = a.records[i];
    const auto& y = b.records[i];
    const bool same = x.kind == y.kind && x.group == y.group && x.vertices == y.vertices &&
                      x.velocity_en_m_s == y.velocity_en_m_s && x.spin_rad_s == y.spin_rad_s &&
                      x.bond == y.bond && x.material.thickness_m == y.material.thickness_m &&
                      x.material.density_kg_m3 == y.material.density_kg_m3 &&
                      x.material.youngs_modulus_Pa == y.material.youngs_modulus_Pa &&
                      x.material.shear_modulus_Pa == y.material.shear_modulus_Pa;
    if (!same) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace qusi;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  model::ElementFile file;
  if (!fuzz::accepts([&] { file = model::parse_element_file(text, "fuzz.toml"); })) return 0;
  fuzz::accepts([&] { (void)model::make_elements(file, geom::kEarthRadius_m); });
  model::ElementFile again;
  const bool reread = fuzz::accepts(
      [&] { again = model::parse_element_file(model::format_element_file(file), "again.toml"); });
  fuzz::require(reread, "an accepted element file must read back after format_element_file");
  fuzz::require(same_records(file, again), "format_element_file must round-trip the records");
  return 0;
}
