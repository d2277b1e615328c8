// libFuzzer harness: the run-output readers used for restart and audits, read_restart(path,
// frame) and read_energy(path) (core/model/run_output.hpp), on well-formed HDF5 files of fuzzed
// content. As for the forcing harness, raw HDF5 bytes are never mutated (that would fuzz
// libhdf5's parser); the bytes are decoded into the datasets of the layout of
// docs/output-format.md: counts of frames, bonds, collision memories, stepper values and energy
// rows, then per dataset whether it exists, its element type, its shape (consistent with the
// counts, or one off, or arbitrary) and its values (the ragged-series start indices consistent,
// or arbitrary: negative, beyond the data, decreasing). The frame asked for is fuzzed too.
#include <fuzzer/FuzzedDataProvider.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "core/model/h5.hpp"
#include "core/model/run_output.hpp"
#include "tests/fuzz/fuzz_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace qusi;
using model::h5::DType;
using model::h5::Shape;

// Symbolic extents of the layout: counts of frames, bond rows, memory rows, ODE state values
// per frame, stepper values, energy rows; a number is a fixed extent.
enum Count : int { F = -1, B = -2, M = -3, Y = -4, S = -5, R = -6, E = -7 };

struct Entry {
  const char* path;
  DType type;
  std::array<int, 2> dims;  ///< 0 in the second place: rank 1
  bool start_index;         ///< the first row of frame k's block in a ragged series
  Count block = F;          ///< for start_index: the series it points into
};

// docs/output-format.md, the parts read_restart and read_energy read.
const std::array kLayout = {
    Entry{"elements/vertex_offset", DType::i64, {E, 0}, false},
    Entry{"frames/t_s", DType::f64, {F, 0}, false},
    Entry{"frames/q_xyzw", DType::f64, {F, 4}, false},
    Entry{"frames/omega_rad_s", DType::f64, {F, 3}, false},
    Entry{"frames/lonlat_deg", DType::f64, {F, 2}, false},
    Entry{"frames/velocity_en_m_s", DType::f64, {F, 2}, false},
    Entry{"frames/complete", DType::i64, {F, 0}, false},
    Entry{"frames/kind", DType::u8, {F, 0}, false},
    Entry{"frames/time", DType::f64, {F, 0}, false},
    Entry{"contacts/time", DType::f64, {F, 0}, false},
    Entry{"contacts/contact_count", DType::i64, {F, 0}, false},
    Entry{"restart/bond_count", DType::i64, {F, 0}, false},
    Entry{"restart/memory_count", DType::i64, {F, 0}, false},
    Entry{"restart/stepper_count", DType::i64, {F, 0}, false},
    Entry{"contacts/frame_start", DType::i64, {F, 0}, true, B},
    Entry{"frames/step", DType::i64, {F, 0}, false},
    Entry{"frames/y", DType::f64, {F, Y}, false},
    Entry{"frames/damage_loss_J", DType::f64, {F, 0}, false},
    Entry{"restart/events", DType::i64, {F, 0}, false},
    Entry{"restart/bond_start", DType::i64, {F, 0}, true, B},
    Entry{"restart/bonds", DType::i64, {B, 4}, false},
    Entry{"restart/bond_durability", DType::f64, {B, 0}, false},
    Entry{"restart/memory_start", DType::i64, {F, 0}, true, M},
    Entry{"restart/memory_pair", DType::i64, {M, 2}, false},
    Entry{"restart/memory_state", DType::f64, {M, 2}, false},
    Entry{"restart/memory_from_bond", DType::u8, {M, 0}, false},
    Entry{"restart/stepper_start", DType::i64, {F, 0}, true, S},
    Entry{"restart/stepper", DType::f64, {S, 0}, false},
    Entry{"energy/t_s", DType::f64, {R, 0}, false},
    Entry{"energy/step", DType::i64, {R, 0}, false},
    Entry{"energy/kinetic_J", DType::f64, {R, 0}, false},
    Entry{"energy/bond_J", DType::f64, {R, 0}, false},
    Entry{"energy/collision_J", DType::f64, {R, 0}, false},
    Entry{"energy/total_J", DType::f64, {R, 0}, false},
    Entry{"energy/inputs_J", DType::f64, {R, 0}, false},
    Entry{"energy/losses_J", DType::f64, {R, 0}, false},
    Entry{"energy/damage_loss_J", DType::f64, {R, 0}, false},
    Entry{"energy/residual_J", DType::f64, {R, 0}, false},
    Entry{"energy/total_raw_J", DType::f64, {R, 0}, false},
    Entry{"energy/channels_J", DType::f64, {R, model::kChannelCount}, false},
};

struct Counts {
  std::array<std::size_t, 7> n{};  // indexed by -Count - 1
  std::size_t of(int d) const {
    return d < 0 ? n[static_cast<std::size_t>(-d - 1)] : std::size_t(d);
  }
};

std::size_t perturb(FuzzedDataProvider& in, std::size_t n) {
  switch (in.ConsumeIntegralInRange<int>(0, 11)) {
    case 0:
      return n + 1;
    case 1:
      return n > 0 ? n - 1 : 0;
    case 2:
      return in.ConsumeIntegralInRange<std::size_t>(0, 9);
    default:
      return n;
  }
}

void write_entry(model::h5::File& f, FuzzedDataProvider& in, const Entry& e, const Counts& c) {
  if (in.ConsumeIntegralInRange<int>(0, 24) == 0) return;  // missing
  Shape shape{perturb(in, c.of(e.dims[0]))};
  if (e.dims[1] != 0) shape.push_back(perturb(in, c.of(e.dims[1])));
  if (in.ConsumeIntegralInRange<int>(0, 29) == 0) shape.pop_back();  // rank one less (or scalar)
  const DType type = in.ConsumeIntegralInRange<int>(0, 19) == 0
                         ? static_cast<DType>(in.ConsumeIntegralInRange<int>(0, 2))
                         : e.type;
  const std::size_t count = model::h5::element_count(shape);
  if (type == DType::f64) {
    std::vector<double> v(count);
    for (double& x : v) {
      x = in.ConsumeBool() ? in.ConsumeFloatingPoint<double>()
                           : static_cast<double>(in.ConsumeIntegralInRange<int>(-2, 10));
    }
    f.write_dataset(e.path, v, shape);
  } else if (type == DType::i64) {
    std::vector<std::int64_t> v(count);
    const std::size_t block = e.start_index ? c.of(e.block) : 0;
    std::int64_t next = 0;
    const bool offsets = std::string_view(e.path) == "elements/vertex_offset" &&
                         in.ConsumeIntegralInRange<int>(0, 7) != 0;
    for (std::int64_t& x : v) {
      if (offsets) {
        // Mostly hexagons, so that the reader gets past the element table to the restart data.
        x = 6 * static_cast<std::int64_t>(&x - v.data());
      } else if (e.start_index && in.ConsumeIntegralInRange<int>(0, 7) != 0) {
        // A consistent start index: ascending, within the series.
        next += in.ConsumeIntegralInRange<std::int64_t>(0, 2);
        x = std::min<std::int64_t>(next, static_cast<std::int64_t>(block));
      } else if (in.ConsumeBool()) {
        x = in.ConsumeIntegralInRange<std::int64_t>(-3, 12);
      } else {
        x = in.ConsumeIntegral<std::int64_t>();
      }
    }
    f.write_dataset(e.path, v, shape);
  } else {
    std::vector<std::uint8_t> v(count);
    for (auto& x : v) x = in.ConsumeIntegral<std::uint8_t>();
    f.write_dataset(e.path, v, shape);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const fs::path path = fuzz::scratch_dir() / "run.h5";
  Counts c;
  for (std::size_t& n : c.n) n = in.ConsumeIntegralInRange<std::size_t>(0, 5);
  c.n[6] = in.ConsumeIntegralInRange<std::size_t>(0, 8);  // elements + 1
  std::int64_t frame = -1;
  switch (in.ConsumeIntegralInRange<int>(0, 3)) {
    case 0:
      frame = in.ConsumeIntegral<std::int64_t>();
      break;
    case 1:
      frame = in.ConsumeIntegralInRange<std::int64_t>(-2, 6);
      break;
    default:
      break;
  }
  // The format marker as the run writer writes it (a fixed-length string).
  static constexpr std::array<const char*, 3> kFormats{"qusi-run", "qusi-run", "qusi-elements"};
  const bool written = fuzz::accepts([&] {
    model::h5::File f = model::h5::File::create(path, model::h5::Overwrite::yes);
    if (in.ConsumeIntegralInRange<int>(0, 19) != 0) {
      f.write_attribute("format", in.PickValueInArray(kFormats));
    }
    f.write_attribute("format_version", std::int64_t{in.ConsumeIntegralInRange<int>(0, 5)});
    for (const Entry& e : kLayout) write_entry(f, in, e, c);
    f.close();
  });
  if (!written) return 0;
  fuzz::accepts([&] { (void)model::read_restart(path, frame); });
  fuzz::accepts([&] { (void)model::read_energy(path); });
  return 0;
}
