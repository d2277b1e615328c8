// The time-step estimate of generated meshes (meshgen/timestep.hpp, issue 13): the regular-
// hexagon reference against a lattice built by an independent builder (cases/lattice.cpp), and
// the shipped Bering spec meeting its target for seeds 1-4 with `qusi run`'s own estimate.
//
// What it catches: a reference that is not what `qusi run` computes for regular hexagons (a
// bond-only pair, a wrong scaling with the spacing), a clean-up that leaves elements below the
// target, and a report that does not use World's estimate.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "cases/lattice.hpp"
#include "core/model/world.hpp"
#include "meshgen/mesh.hpp"
#include "meshgen/quality.hpp"
#include "meshgen/spec.hpp"
#include "meshgen/timestep.hpp"

namespace qusi::meshgen {
namespace {

// A 7 x 7 regular lattice (side s, spacing √3 s) of cases/lattice.cpp; its centre element has
// six neighbours and every candidate a hexagon in a lattice has, as in HexagonReference.
double lattice_centre_dt_s(double side_m, const model::Material& mat) {
  cases::HexLatticeSpec ls;
  ls.rows = 7;
  ls.cols = 7;
  ls.side_m = side_m;
  ls.centre_lat_deg = 40.0;
  ls.material = mat;
  model::WorldSpec ws;
  ws.elements = model::make_elements(cases::hex_lattice(ls), ls.radius_m);
  const model::World w(std::move(ws));
  return 1.0 / std::sqrt(w.element_stiffness_rate2()[3 * 7 + 3]);
}

TEST(MeshgenTimestep, HexagonReferenceIsWhatQusiRunGivesARegularLattice) {
  model::Material mat;
  const HexagonReference ref(mat, geom::kEarthRadius_m);
  for (const double side : {300.0, 1000.0, 4000.0}) {
    // 1e-5: the two differ only in where on the sphere they lie (curvature terms of order
    // (h / R)^2, 1.2e-6 for the 6.9 km spacing of the 4 km side) and in rounding.
    EXPECT_NEAR(ref.dt_s(std::sqrt(3.0) * side) / lattice_centre_dt_s(side, mat), 1.0, 1e-5)
        << side;
  }
  // Another material: the reference follows it (thicker ice: stiffer and heavier).
  mat.thickness_m = 2.5;
  mat.youngs_modulus_Pa = 3e9;
  const HexagonReference ref2(mat, geom::kEarthRadius_m);
  EXPECT_NEAR(ref2.dt_s(1732.0) / lattice_centre_dt_s(1000.0, mat), 1.0, 1e-3);
  EXPECT_GT(std::abs(ref2.dt_s(1732.0) / ref.dt_s(1732.0) - 1.0), 0.1);
}

// The shipped Bering spec, seeds 1-4: qusi run's limit at least 0.3 s (25 x the 0.0123 s of
// the mesh before issue 13) and every ice element at the [quality] target or above, no coast
// side without a wall, elements tiling the region.
TEST(MeshgenTimestep, ShippedBeringSpecMeetsItsTargetForSeedsOneToFour) {
  MeshSpec spec = read_mesh_spec(std::string(QUSI_SOURCE_DIR) + "/cases/mesh/bering-strait.toml");
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    spec.seed = seed;
    const MeshResult m = generate_mesh(spec);
    const QualityReport q = assess(m, spec.radius_m);
    EXPECT_GE(q.dt_limit_s, 0.3) << "seed " << seed;
    EXPECT_GE(q.dt_ratio.min, spec.min_dt_ratio) << "seed " << seed;
    EXPECT_EQ(m.coast_stats.dropped, 0) << "seed " << seed;
    EXPECT_EQ(q.overlaps, 0) << "seed " << seed;
    EXPECT_LT(q.coverage_error, 1e-9) << "seed " << seed;
    EXPECT_EQ(q.bonds, q.shared_sides) << "seed " << seed;
    // The report's limit is World's for the element file, as qusi run computes it.
    model::WorldSpec ws;
    ws.elements = model::make_elements(m.file, spec.radius_m);
    ws.bondable = model::bond_flags(m.file);
    const model::World w(std::move(ws));
    EXPECT_DOUBLE_EQ(q.dt_limit_s, 1.0 / std::sqrt(w.max_stiffness_rate2())) << "seed " << seed;
  }
}

// The other shipped specs, one seed each: a narrow high-Arctic strait, a box across the
// antimeridian, a southern-hemisphere ice-shelf coast.
TEST(MeshgenTimestep, ShippedSpecsInOtherSettingsMeetTheirTarget) {
  for (const char* name : {"nares-strait", "chukchi-antimeridian", "mcmurdo-sound"}) {
    const MeshSpec spec =
        read_mesh_spec(std::string(QUSI_SOURCE_DIR) + "/cases/mesh/" + name + ".toml");
    const MeshResult m = generate_mesh(spec);
    const QualityReport q = assess(m, spec.radius_m);
    EXPECT_GE(q.dt_ratio.min, spec.min_dt_ratio) << name;
    EXPECT_EQ(m.coast_stats.dropped, 0) << name;
    EXPECT_EQ(q.overlaps, 0) << name;
    EXPECT_LT(q.coverage_error, 1e-9) << name;
    EXPECT_EQ(q.bonds, q.shared_sides) << name;
    // Landfast and coast elements carry the group of a side of the region (they once read the
    // ring table before dropped rings were taken out of it: garbage groups, a different file
    // each run).
    std::set<int> groups;
    for (const auto& r : m.planar.region.rings) groups.insert(r.group.begin(), r.group.end());
    for (const auto& r : m.file.records) {
      if (r.kind == model::ElementKind::coast) {
        EXPECT_TRUE(groups.count(r.group)) << r.group;
      }
    }
    EXPECT_EQ(model::format_element_file(generate_mesh(spec).file),
              model::format_element_file(m.file))
        << name << ": the same spec gave another file";
  }
}

}  // namespace
}  // namespace qusi::meshgen
