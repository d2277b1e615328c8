#include "verification/dense_packs.hpp"

#include <array>

namespace qusi::verification {

namespace {

constexpr const char* kDefaultWhy =
    "text-euler at the admitted dt 0.25 s: its first-order energy error (largest while the "
    "forcing accelerates the pack from rest) stays below 1 % once friction relaxes in 4 dt; "
    "with tau = dt the floe field gave 0.94";
constexpr const char* kRk4Why =
    "lie-rk4 at the same dt: friction is smooth in the slip, so the budget closes to the "
    "method's error (measured 1e-8 to 2e-5); 1e-4 is the issue's bound";

constexpr std::array kRows = {
    DensePackRow{"dense-floes-wall", "text-euler", 600.0, 1e-2, kDefaultWhy,
                 DensePhysics::friction_dominates},
    DensePackRow{"dense-floes-wall", "lie-rk4", 600.0, 1e-4, kRk4Why,
                 DensePhysics::friction_dominates},
    DensePackRow{"dense-sheet-wall", "text-euler", 600.0, 1e-2, kDefaultWhy,
                 DensePhysics::bonds_fail},
    DensePackRow{"dense-sheet-wall", "lie-rk4", 600.0, 1e-4, kRk4Why, DensePhysics::bonds_fail},
    DensePackRow{"dense-sheet-control", "text-euler", 300.0, 1e-2, kDefaultWhy,
                 DensePhysics::bonds_fail},
    DensePackRow{"dense-sheet-control", "lie-rk4", 300.0, 1e-4, kRk4Why, DensePhysics::bonds_fail},
    DensePackRow{"dense-shear-pack", "text-euler", 600.0, 1e-2, kDefaultWhy,
                 DensePhysics::wall_does_work},
    DensePackRow{"dense-shear-pack", "lie-rk4", 600.0, 1e-4, kRk4Why, DensePhysics::wall_does_work},
};

Check at_most(std::string name, double value, double limit, std::string reason) {
  return {std::move(name), value, limit, value <= limit, std::move(reason)};
}

Check above(std::string name, double value, double limit, std::string reason) {
  return {std::move(name), value, limit, value > limit, std::move(reason)};
}

}  // namespace

std::span<const DensePackRow> dense_pack_rows() noexcept {
  return kRows;
}

std::string dense_pack_label(const DensePackRow& row) {
  return std::string(row.case_name) + "/" + std::string(row.integrator);
}

std::vector<Check> dense_pack_checks(const DensePackRow& row, const DensePackFigures& f) {
  std::vector<Check> c;
  c.push_back(at_most("energy budget residual / largest budget term", f.residual_fraction,
                      row.residual_limit, std::string(row.residual_why)));
  c.push_back(at_most("run-check warnings (budget, live stiffness, friction relaxation, overlap)",
                      static_cast<double>(f.warnings.size()), 0.0,
                      f.warnings.empty() ? "none" : f.warnings.front()));
  c.push_back(at_most("losses − (inputs + initial energy)",
                      f.losses_J - f.inputs_J - f.initial_total_J, 0.0,
                      "dissipation cannot exceed the energy put in plus the energy held at the "
                      "start (the bug of issue 11 booked 27 times the wind's work as friction)"));
  switch (row.physics) {
    case DensePhysics::friction_dominates:
      c.push_back(above("friction loss / all losses", f.friction_loss_J / f.losses_J, 0.5,
                        "separate floes with no bond or normal viscosity: the collisions' "
                        "friction does most of the dissipating"));
      break;
    case DensePhysics::bonds_fail:
      c.push_back(above("fraction of bonds failed", f.bonds_failed_fraction, 0.05,
                        "the strengths are chosen so that the sheet fails against the wall"));
      c.push_back(above("damage loss (J)", f.damage_loss_J, 0.0,
                        "failures and weakening release elastic energy (eq 27-36)"));
      break;
    case DensePhysics::wall_does_work:
      c.push_back(above("work of the moving wall (J)", f.prescribed_work_J, 0.0,
                        "the only input: the prescribed row drags the pack by friction"));
      break;
  }
  return c;
}

}  // namespace qusi::verification
