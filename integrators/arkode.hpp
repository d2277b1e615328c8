// SUNDIALS ARKODE steppers (DESIGN.md "The dynamics seam"): explicit Runge-Kutta through ERKStep
// with any ERK Butcher table of the installed SUNDIALS, fixed-step or adaptive, and an additive
// (ImEx) Runge-Kutta through ARKStep. This header shows no SUNDIALS type: only the arkode*.cpp
// files include SUNDIALS (STYLE.md), and the qusi_arkode library links it privately.
//
// One ARKODE step per Stepper::step. after_step may renormalise y and change the right-hand side
// (damage, contacts), so every step starts ARKODE afresh at the (t, y) the driver passes in:
// ERKStepReset / ARKStepReset, not ReInit, because Reset keeps ARKODE's options and memory
// while restarting the solution. The price is one right-hand-side evaluation per step against
// ARKODE's continuous stepping, whose stored f(t_n, y_n) would be stale. (In SUNDIALS 6.4.1 the
// restart is also what keeps tables with c_s = 1 that are not FSAL at their order: see
// arkode_steppers.cpp.) Each call is one ARK_ONE_STEP evolve: fixed-step modes take exactly dt
// (checked); the adaptive mode one accepted step, attempted first at its saved proposal capped
// at dt (no stop time: arkode_steppers.cpp says why).
//
// The ImEx split of arkode-imex (kArkodeImplicitGroups):
//   implicit: kDrag | kContactDissipation | kControl: ocean and air drag (eq 3), bond viscosity,
//     collision friction and damping, control-element traction and damping (Sect. 2.5).
//     These forces are dissipative, i.e. monotone in Ω (their Jacobian has no eigenvalue with
//     positive real part on the velocities), and they are the terms that get stiff in practice:
//     the damping rate of a thin floe in a strong current, or of heavily damped control elements
//     and bonds, can exceed 1/dt by orders of magnitude. An L-stable implicit stage removes that
//     limit, and its numerical damping of fast modes acts only where the physics damps anyway.
//     The control traction is prescribed and not stiff; it rides in the implicit part because
//     the group carries both and splitting it further buys nothing.
//   explicit: everything else: kinematics q' = ½ q ∘ Ω, elastic bond and collision forces,
//     Coriolis, slope, gyroscopic. These are conservative and oscillatory. Treated implicitly by
//     the L-stable ARK tables they would be damped artificially, which shows up as spurious
//     dissipation in the energy budget, and they must be resolved in time anyway for contact
//     dynamics to be right; the explicit tables keep them undamped at resolved step sizes.
// The nonlinear stage equations are solved by Newton's method with a matrix-free GMRES (SPGMR)
// linear solver and ARKODE's difference-quotient Jacobian-vector products: no matrix is ever
// formed, so the cost per Krylov iteration is one implicit-group evaluation whatever the number
// of elements.
//
// Error contract (STYLE.md): a C++ exception thrown by Dynamics::rhs inside an ARKODE callback is
// caught there, stored, reported to ARKODE as an unrecoverable failure and rethrown unchanged from
// step(). A right-hand side with a non-finite entry is reported as recoverable (the adaptive mode
// then retries with a smaller step). Every ARKODE return code is checked: a failed step throws
// qusi::RunFault naming the flag, t and dt; a failed set-up call throws std::runtime_error; bad
// options throw qusi::InputError listing what is allowed.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "integrators/registry.hpp"

namespace qusi::integrators {

/// The right-hand-side groups arkode-imex treats implicitly (see the header comment for why);
/// all other groups are explicit.
inline constexpr std::uint32_t kArkodeImplicitGroups =
    model::kDrag | model::kContactDissipation | model::kControl;

/// One built-in ERK Butcher table of the installed SUNDIALS.
struct ErkTableInfo {
  std::string name;         ///< ARKODE's name, e.g. "ARKODE_ZONNEVELD_5_3_4" (option `table`)
  int stages = 0;           ///< s
  int order = 0;            ///< q, the order the library declares for the method
  int embedding_order = 0;  ///< p of the embedded method, 0 when the table has none
};

/// Every ERK table of the installed SUNDIALS, in ARKODE's table-ID order (ARKODE_MIN_ERK_NUM to
/// ARKODE_MAX_ERK_NUM), with the orders the library declares. Built once; each entry has been
/// loaded both by ID and by name and the two loads checked to be the same table.
const std::vector<ErkTableInfo>& arkode_erk_tables();

/// One built-in additive Runge-Kutta pair (an ERK and a DIRK table of the same order).
struct ImexTableInfo {
  std::string name;            ///< the option value, e.g. "ARK324L2SA"
  std::string explicit_table;  ///< e.g. "ARKODE_ARK324L2SA_ERK_4_2_3"
  std::string implicit_table;  ///< e.g. "ARKODE_ARK324L2SA_DIRK_4_2_3"
  int stages = 0;
  int order = 0;            ///< q, declared by the library (both halves agree)
  int embedding_order = 0;  ///< p
};

/// Every ARK pair of the installed SUNDIALS usable by arkode-imex.
const std::vector<ImexTableInfo>& arkode_imex_tables();

/// Defaults (documented in docs/integrators.md).
inline constexpr const char* kArkodeErkDefaultTable = "ARKODE_ZONNEVELD_5_3_4";
inline constexpr const char* kArkodeAdaptiveDefaultTable = "ARKODE_DORMAND_PRINCE_7_4_5";
inline constexpr const char* kArkodeImexDefaultTable = "ARK324L2SA";

/// Registry rows of arkode-erk, arkode-erk-adaptive and arkode-imex (appended to the table in
/// registry.cpp).
std::span<const StepperInfo> arkode_steppers() noexcept;

}  // namespace qusi::integrators
