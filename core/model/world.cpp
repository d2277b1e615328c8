#include "core/model/world.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <string>

#include "contact/stiffness.hpp"
#include "core/geom/quaternion.hpp"
#include "core/model/broad_phase.hpp"
#include "core/model/contact_check.hpp"
#include "core/model/errors.hpp"
#include "core/model/parallel.hpp"

namespace qusi::model {

void check_forcing_coverage(const WorldSpec& spec) {
  const std::size_t n = spec.elements.size();
  for (std::size_t e = 0; e < n; ++e) {
    const Element& el = spec.elements[e];
    const Motion m = e < spec.motion.size()          ? spec.motion[e]
                     : el.kind == ElementKind::coast ? Motion::fixed
                                                     : Motion::free;
    if (m != Motion::free) continue;
    const Vec3 centroid = el.attitude0 * Vec3::UnitZ();
    for (const ForcingField* f : {&spec.forcing.wind, &spec.forcing.ocean, &spec.forcing.slope}) {
      try {
        (void)f->sample_en(centroid, 0.0);
      } catch (const InputError& err) {
        throw InputError("element " + std::to_string(e) + " (initial centroid): " + err.what() +
                         "; allowed: every free element inside each gridded forcing field's box");
      }
    }
  }
}

const char* to_string(Channel c) noexcept {
  switch (c) {
    case Channel::wind_work:
      return "wind_work";
    case Channel::ocean_work:
      return "ocean_work";
    case Channel::slope_work:
      return "slope_work";
    case Channel::control_traction_work:
      return "control_traction_work";
    case Channel::prescribed_work:
      return "prescribed_work";
    case Channel::bond_viscous_loss:
      return "bond_viscous_loss";
    case Channel::friction_loss:
      return "friction_loss";
    case Channel::collision_viscous_loss:
      return "collision_viscous_loss";
    case Channel::control_damping_loss:
      return "control_damping_loss";
    case Channel::count:
      break;
  }
  return "unknown";
}

BodyData derive_body(const Element& e, Equations equations, double radius_m) {
  BodyData b;
  b.mass_kg = e.mass_kg();
  b.spin_inertia_kg_m2 = e.spin_inertia_kg_m2();
  b.area_m2 = e.area_m2();
  b.bounding_radius_m = e.bounding_radius_m();
  if (equations == Equations::paper) {
    // eq 37: Ω̇ = (−F_y/(mR), F_x/(mR), N/I) is J_p Ω̇ = τ with J_p = diag(mR², mR², I).
    const double mr2 = b.mass_kg * radius_m * radius_m;
    b.inertia = Vec3(mr2, mr2, b.spin_inertia_kg_m2).asDiagonal();
  } else {
    b.inertia = e.inertia_about_centre(radius_m);
  }
  b.inertia_inv = b.inertia.inverse();
  b.collision_side = {e.material.youngs_modulus_Pa, e.material.thickness_m, e.mean_apothem_m(),
                      e.mean_side_m()};
  return b;
}

contact::BondSpec bond_spec_between(const Element& ei, int side_i, const Element& ej, int side_j,
                                    const BondParams& params) {
  const auto lever = [](const Element& e, int side) {
    const int n = static_cast<int>(e.vertices_m.size());
    return (0.5 * (e.vertices_m[side] + e.vertices_m[(side + 1) % n])).norm();
  };
  const int ni = static_cast<int>(ei.vertices_m.size());
  const double width = (ei.vertices_m[(side_i + 1) % ni] - ei.vertices_m[side_i]).norm();
  const contact::BondSide si{ei.material.youngs_modulus_Pa, ei.material.shear_modulus_Pa,
                             ei.material.thickness_m, lever(ei, side_i)};
  const contact::BondSide sj{ej.material.youngs_modulus_Pa, ej.material.shear_modulus_Pa,
                             ej.material.thickness_m, lever(ej, side_j)};
  return contact::make_bond_spec(si, sj, width, params.viscosity_N_s_m3, params.normal,
                                 params.couple);
}

double contact_rate2(double k_N_m, const BodyData& i, bool free_i, const BodyData& j,
                     bool free_j) noexcept {
  double c = 0.0;  // compliance, 1/kg
  if (free_i) {
    c += 1.0 / i.mass_kg + i.bounding_radius_m * i.bounding_radius_m / i.spin_inertia_kg_m2;
  }
  if (free_j) {
    c += 1.0 / j.mass_kg + j.bounding_radius_m * j.bounding_radius_m / j.spin_inertia_kg_m2;
  }
  return k_N_m * c;
}

World::World(WorldSpec spec)
    : params_(spec.params),
      forcing_(std::move(spec.forcing)),
      elements_(std::move(spec.elements)),
      motion_(std::move(spec.motion)),
      prescribed_omega_(std::move(spec.prescribed_omega)) {
  const int n = size();
  const double radius = params_.planet.radius_m;
  if (motion_.empty()) {
    motion_.resize(n);
    for (int e = 0; e < n; ++e) {
      motion_[e] = elements_[e].kind == ElementKind::coast ? Motion::fixed : Motion::free;
    }
  }
  if (prescribed_omega_.empty()) prescribed_omega_.assign(n, Vec3::Zero());
  if (static_cast<int>(motion_.size()) != n || static_cast<int>(prescribed_omega_.size()) != n) {
    throw std::invalid_argument("World: motion and prescribed_omega need one entry per element");
  }
  bodies_.reserve(n);
  free_index_.assign(n, -1);
  for (int e = 0; e < n; ++e) {
    bodies_.push_back(derive_body(elements_[e], params_.equations, radius));
    if (motion_[e] == Motion::free) {
      free_index_[e] = static_cast<int>(free_elements_.size());
      free_elements_.push_back(e);
    }
  }
  cap_time_s_ = params_.collision.cap_time_s > 0.0 ? params_.collision.cap_time_s
                                                   : kDefaultCapTimeSteps * spec.nominal_dt_s;

  // Overlapping elements are refused before bonds and candidates are sought: N identical
  // elements would give N(N−1)/2 candidate pairs and as many ambiguous bond seeds (memory ∝ N²).
  if (const auto o = find_initial_overlap(elements_, radius)) throw InputError(describe(*o));

  // Initial bonds (Sect. 2.1 step 2). Coast elements bond only when asked; two immovable
  // elements never need a bond (a prescribed element's bonds are measured, so they stay).
  std::vector<std::uint8_t> bondable = spec.bondable;
  if (bondable.empty()) bondable.assign(n, 1);
  if (!params_.coast.bonded) {
    for (int e = 0; e < n; ++e) {
      if (elements_[e].kind == ElementKind::coast) bondable[e] = 0;
    }
  }
  // The seeds are freed before the candidates are built, and bonds_ is allocated once at its
  // size: grown by doubling it would hold up to twice the bonds, and both copies while it moves.
  {
    BondDetectionParams bp;
    bp.rel_tol = params_.bond.detection_rel_tol;
    const BondDetectionResult found = detect_bonds(elements_, bondable, radius, bp);
    bonds_.reserve(found.bonds.size());
    for (const Bond& seed : found.bonds) {
      if (motion_[seed.i] == Motion::fixed && motion_[seed.j] == Motion::fixed) continue;
      bonds_.push_back(make_bond(seed));
    }
  }

  double r_max = 0.0;
  for (const BodyData& b : bodies_) r_max = std::max(r_max, b.bounding_radius_m);
  skin_m_ = params_.collision.skin_fraction * r_max;
  refresh_candidates(0.0, initial_state());
}

BondContact World::make_bond(const Bond& seed) const {
  BondContact b;
  b.i = seed.i;
  b.j = seed.j;
  b.side_i = seed.side_i;
  b.side_j = seed.side_j;
  const Element& ei = elements_[seed.i];
  const Element& ej = elements_[seed.j];
  const contact::BondSpec spec = bond_spec_between(ei, seed.side_i, ej, seed.side_j, params_.bond);
  b.width_m = spec.width_m;
  b.k_normal_N_m2 = spec.k_normal_N_m2;
  b.k_shear_N_m2 = spec.k_shear_N_m2;
  b.thickness_m = spec.thickness_m;
  b.coast = ei.kind == ElementKind::coast || ej.kind == ElementKind::coast;
  b.permanent = ei.kind == ElementKind::control || ej.kind == ElementKind::control;
  return b;
}

contact::CollisionSpec World::collision_spec(int i, int j) const {
  contact::CollisionSpec s =
      contact::make_collision_spec(bodies_[i].collision_side, bodies_[j].collision_side);
  const bool coast =
      elements_[i].kind == ElementKind::coast || elements_[j].kind == ElementKind::coast;
  s.friction_coefficient =
      coast ? params_.coast.friction_coefficient : params_.collision.friction_coefficient;
  s.viscous_coefficient = params_.collision.viscous_coefficient;
  s.cap_time_s = cap_time_s_;
  s.cap = params_.collision.cap;
  s.law = params_.collision.law;
  // eq21-min-mass: an immovable element has infinite mass, so the other's mass is the minimum.
  constexpr double kImmovable = 1e300;
  s.mass1_kg = motion_[i] == Motion::free ? bodies_[i].mass_kg : kImmovable;
  s.mass2_kg = motion_[j] == Motion::free ? bodies_[j].mass_kg : kImmovable;
  return s;
}

Vector World::initial_state() const {
  const StateLayout l = layout();
  Vector y = Vector::Zero(l.size());
  for (int k = 0; k < l.bodies; ++k) {
    const Element& e = elements_[free_elements_[k]];
    y.segment<4>(l.q_offset() + 4 * k) = e.attitude0.coeffs();
    y.segment<3>(l.omega_offset() + 3 * k) = e.omega0_rad_s;
  }
  return y;
}

Quat World::attitude(int e, double t, const Vector& y) const {
  switch (motion_[e]) {
    case Motion::free: {
      Quat q;
      q.coeffs() = y.segment<4>(4 * free_index_[e]);
      return q;
    }
    case Motion::fixed:
      return elements_[e].attitude0;
    case Motion::prescribed:
      // Constant body rates: q(t) = q0 ∘ exp(t Ω), the exact solution of q̇ = ½ q Ω.
      return (elements_[e].attitude0 * geom::exp_map(t * prescribed_omega_[e])).normalized();
  }
  return elements_[e].attitude0;
}

Vec3 World::omega(int e, double /*t*/, const Vector& y) const {
  switch (motion_[e]) {
    case Motion::free:
      return y.segment<3>(layout().omega_offset() + 3 * free_index_[e]);
    case Motion::fixed:
      return Vec3::Zero();
    case Motion::prescribed:
      return prescribed_omega_[e];
  }
  return Vec3::Zero();
}

void World::refresh_candidates(double t, const Vector& y) {
  ++contacts_version_;
  const int n = size();
  const double radius = params_.planet.radius_m;
  std::vector<Vec3> centres(n);
  std::vector<double> reach(n);
  candidate_attitudes_.resize(n);
  for (int e = 0; e < n; ++e) {
    candidate_attitudes_[e] = attitude(e, t, y);
    centres[e] = radius * geom::centroid_unit(candidate_attitudes_[e]);
    reach[e] = bodies_[e].bounding_radius_m + 0.5 * skin_m_;
  }
  // Bonded pairs interact through the bond; two immovable elements need no contact. They are
  // dropped as the broad phase finds them, so that only candidates are stored: in a bonded sheet
  // nearly every touching pair is bonded (3 pairs per element), and storing them all, then a
  // CollisionContact for each, held ~400 B per element at 10^6 elements (docs/scaling.md). The
  // pairs are then sorted, as touching_balls sorts them: the same candidates in the same order.
  // Bond partners j > i of each element i (offsets into one array): a pair's lookup scans the
  // few bonds of one element, where a binary search of all bonded pairs missed the cache at every
  // level (most of the refresh's time at 10^6 elements).
  std::vector<int> first(static_cast<std::size_t>(n) + 1, 0);
  for (const BondContact& b : bonds_) ++first[static_cast<std::size_t>(b.i) + 1];
  for (int e = 0; e < n; ++e) first[e + 1] += first[e];
  std::vector<int> partner(bonds_.size());
  {
    std::vector<int> fill(first.begin(), first.end() - 1);
    for (const BondContact& b : bonds_) partner[fill[b.i]++] = b.j;
  }
  const auto bonded = [&](int i, int j) {
    return std::find(partner.begin() + first[i], partner.begin() + first[i + 1], j) !=
           partner.begin() + first[i + 1];
  };
  std::vector<std::pair<int, int>> pairs;
  visit_touching_balls(centres, reach, [&](int i, int j) {
    if (motion_[i] == Motion::fixed && motion_[j] == Motion::fixed) return true;
    if (bonded(i, j)) return true;
    pairs.emplace_back(i, j);
    return true;
  });
  first = {};
  partner = {};
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  std::vector<CollisionContact> next;
  next.reserve(pairs.size());
  auto old = collisions_.begin();
  for (const auto& [i, j] : pairs) {
    CollisionContact c;
    c.i = i;
    c.j = j;
    c.spec = collision_spec(i, j);
    while (old != collisions_.end() && std::make_pair(old->i, old->j) < std::make_pair(i, j)) ++old;
    if (old != collisions_.end() && old->i == i && old->j == j) {
      c.state = old->state;
      c.has_memory = old->has_memory;
      c.from_bond = old->from_bond;
      c.touching = old->touching;
    }
    next.push_back(c);
  }
  collisions_ = std::move(next);
}

void World::restore_contacts(const std::vector<BondContact>& bonds,
                             const std::vector<CollisionContact>& memory, double damage_loss_J,
                             double t, const Vector& y) {
  ++contacts_version_;
  bonds_.clear();
  for (const BondContact& saved : bonds) {
    if (saved.i < 0 || saved.j >= size() || saved.i >= saved.j) {
      throw std::invalid_argument("a bond between elements " + std::to_string(saved.i) + " and " +
                                  std::to_string(saved.j) + "; allowed: 0 <= i < j < " +
                                  std::to_string(size()));
    }
    const auto sides = [&](int e) { return static_cast<int>(elements_[e].vertices_m.size()); };
    if (saved.side_i < 0 || saved.side_i >= sides(saved.i) || saved.side_j < 0 ||
        saved.side_j >= sides(saved.j)) {
      throw std::invalid_argument("a bond on sides " + std::to_string(saved.side_i) + " and " +
                                  std::to_string(saved.side_j) + " of elements " +
                                  std::to_string(saved.i) + " and " + std::to_string(saved.j) +
                                  " that have " + std::to_string(sides(saved.i)) + " and " +
                                  std::to_string(sides(saved.j)) + " sides");
    }
    BondContact b = make_bond({saved.i, saved.j, saved.side_i, saved.side_j, 0.0});
    b.durability = saved.durability;
    bonds_.push_back(b);
  }
  damage_loss_J_ = damage_loss_J;
  collisions_.clear();
  refresh_candidates(t, y);
  for (const CollisionContact& m : memory) {
    auto it = std::lower_bound(collisions_.begin(), collisions_.end(), std::make_pair(m.i, m.j),
                               [](const CollisionContact& c, const std::pair<int, int>& key) {
                                 return std::make_pair(c.i, c.j) < key;
                               });
    if (it == collisions_.end() || it->i != m.i || it->j != m.j) {
      throw std::invalid_argument("collision memory for elements " + std::to_string(m.i) + " and " +
                                  std::to_string(m.j) +
                                  ", which are not a candidate pair (too far apart, bonded, or "
                                  "both immovable)");
    }
    it->state = m.state;
    it->has_memory = true;
    it->from_bond = m.from_bond;
    it->touching = true;
  }
}

CollisionContact& World::ensure_candidate(int i, int j) {
  if (i < 0 || j >= size() || i >= j) {
    throw std::invalid_argument("ensure_candidate: pair (" + std::to_string(i) + ", " +
                                std::to_string(j) + ") is not a pair of elements i < j");
  }
  const auto key = std::make_pair(i, j);
  auto it = std::lower_bound(collisions_.begin(), collisions_.end(), key,
                             [](const CollisionContact& c, const std::pair<int, int>& k) {
                               return std::make_pair(c.i, c.j) < k;
                             });
  // The caller may change the state it gets back.
  ++contacts_version_;
  if (it != collisions_.end() && it->i == i && it->j == j) return *it;
  CollisionContact c;
  c.i = i;
  c.j = j;
  c.spec = collision_spec(i, j);
  return *collisions_.insert(it, c);
}

bool World::candidates_stale(double t, const Vector& y) const {
  const double radius = params_.planet.radius_m;
  const double limit = 0.5 * skin_m_;
  // Threads over chunks of elements; the answer (some element moved too far) does not depend on
  // which finds it first, so one shared flag is enough and stops the others early.
  std::atomic<bool> stale{false};
  for_each_chunk(
      static_cast<std::size_t>(size()), [&](std::size_t, std::size_t begin, std::size_t end) {
        for (std::size_t k = begin; k < end && !stale.load(std::memory_order_relaxed); ++k) {
          const int e = static_cast<int>(k);
          if (motion_[e] == Motion::fixed) continue;
          const Quat q = attitude(e, t, y);
          const Quat& q0 = candidate_attitudes_[e];
          // Any point of the element moves by at most |Δc| + r_b · (rotation angle between the two
          // attitudes): the centroid term and the term of the element's own extent.
          const double dc = radius * (geom::centroid_unit(q) - geom::centroid_unit(q0)).norm();
          const double rot = q0.angularDistance(q);
          if (dc + bodies_[e].bounding_radius_m * rot > limit) stale.store(true);
        }
      });
  return stale.load();
}

std::vector<double> World::element_stiffness_rate2() const {
  std::vector<double> w2(elements_.size(), 0.0);
  const auto add = [&](int i, int j, double k) {
    const double r = contact_rate2(k, bodies_[i], motion_[i] == Motion::free, bodies_[j],
                                   motion_[j] == Motion::free);
    w2[i] = std::max(w2[i], r);
    w2[j] = std::max(w2[j], r);
  };
  for (const BondContact& b : bonds_) add(b.i, b.j, bond_rate_stiffness_N_m(bond_spec(b)));
  for (const CollisionContact& c : collisions_) add(c.i, c.j, collision_rate_stiffness_N_m(c.spec));
  return w2;
}

double World::max_stiffness_rate2() const {
  const std::vector<double> w2 = element_stiffness_rate2();
  return w2.empty() ? 0.0 : *std::max_element(w2.begin(), w2.end());
}

}  // namespace qusi::model
