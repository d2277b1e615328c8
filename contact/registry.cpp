#include "contact/registry.hpp"

#include <array>

namespace qusi::contact {

namespace {

constexpr std::array kLaws = {
    LawInfo{"bond-stiffness", "6-10", "make_bond_spec / series_stiffness",
            "series normal and shear spring constants of a joint"},
    LawInfo{"bond-elastic", "11-13, 15-16", "bond_force",
            "distributed joint spring (or corner springs): force, couple, stresses, energy"},
    LawInfo{"bond-viscosity", "14", "bond_force (viscous)",
            "viscous damping of relative corner velocities"},
    LawInfo{"failure-criteria", "17-18, 29", "failure_mode",
            "tensile, compressive and Coulomb shear criteria with durability-scaled strengths"},
    LawInfo{"durability", "27-29", "advance_durability",
            "gradual or abrupt joint weakening; threshold D_c° ends the bond"},
    LawInfo{"collision-elastic", "19, 24-26, 30-31", "collision_force / collision_energy",
            "area-based potential force summed over every chord, γ = 1/s̄"},
    LawInfo{"collision-friction", "20-22", "collision_force (friction)",
            "Coulomb friction capped so it cannot reverse the sliding"},
    LawInfo{"collision-viscosity", "23", "collision_force (viscous)",
            "normal viscous damping capped like friction"},
    LawInfo{"bond-to-collision", "32-35", "bond_to_collision",
            "A_o and D_c matching α F⊥_b and β W⊥_b, A_o ≥ 0"},
    LawInfo{"post-failure-weakening", "36", "advance_collision_durability",
            "collision durability loss under compression, residual threshold D_t"},
};

constexpr std::array kBondNormals = {
    VariantName<BondNormal>{BondNormal::joint_centric, "joint-centric",
                            "normal perpendicular to the shared side"},
    VariantName<BondNormal>{BondNormal::element_centric, "element-centric",
                            "normal along the line joining the centroids"},
};

constexpr std::array kBondCouples = {
    VariantName<BondCouple>{BondCouple::distributed, "distributed",
                            "eq 12-13 spring along the side, couple k w_b³/12"},
    VariantName<BondCouple>{BondCouple::corner_springs, "corner-springs",
                            "two springs of k w_b/2 at the corners, couple k w_b³/4"},
};

constexpr std::array kDurabilityModes = {
    VariantName<DurabilityMode>{DurabilityMode::gradual, "gradual", "eq 27 rates over many steps"},
    VariantName<DurabilityMode>{DurabilityMode::abrupt, "abrupt",
                                "fail on the first step a criterion is exceeded"},
};

constexpr std::array kTransitionRules = {
    VariantName<TransitionRule>{TransitionRule::solve_32_33, "solve-32-33",
                                "force α F⊥_b and energy β W⊥_b, A_o clamped at 0"},
    VariantName<TransitionRule>{TransitionRule::eq34_literal, "eq34-literal",
                                "eq 34-35 as printed: energy β W⊥_b / 2"},
};

constexpr std::array kTransitionDurabilities = {
    VariantName<TransitionDurability>{TransitionDurability::capped, "capped",
                                      "D_c <= 1: energy <= beta W, force as close to alpha F as "
                                      "that allows"},
    VariantName<TransitionDurability>{TransitionDurability::uncapped, "uncapped",
                                      "D_c as eq 35 gives it, possibly > 1"},
};

constexpr std::array kFrictionCaps = {
    VariantName<FrictionCap>{FrictionCap::effective_mass, "effective-mass",
                             "pair effective mass at the contact point"},
    VariantName<FrictionCap>{FrictionCap::eq21_min_mass, "eq21-min-mass",
                             "min(m1, m2) as printed in eq 21"},
};

constexpr std::array kFrictionLaws = {
    VariantName<FrictionLaw>{FrictionLaw::regularised, "regularised",
                             "f_max tanh(m_eff v / (f_max tau)): smooth, slope m_eff/tau at rest"},
    VariantName<FrictionLaw>{FrictionLaw::eq21_cap, "eq21-cap",
                             "min(f_max, m_eff |v| / tau) as printed in eq 21-22 (kink at v_r)"},
};

}  // namespace

std::span<const LawInfo> laws() noexcept {
  return kLaws;
}
std::span<const VariantName<BondNormal>> bond_normal_names() noexcept {
  return kBondNormals;
}
std::span<const VariantName<BondCouple>> bond_couple_names() noexcept {
  return kBondCouples;
}
std::span<const VariantName<DurabilityMode>> durability_mode_names() noexcept {
  return kDurabilityModes;
}
std::span<const VariantName<TransitionRule>> transition_rule_names() noexcept {
  return kTransitionRules;
}
std::span<const VariantName<TransitionDurability>> transition_durability_names() noexcept {
  return kTransitionDurabilities;
}
std::span<const VariantName<FrictionCap>> friction_cap_names() noexcept {
  return kFrictionCaps;
}
std::span<const VariantName<FrictionLaw>> friction_law_names() noexcept {
  return kFrictionLaws;
}

}  // namespace qusi::contact
