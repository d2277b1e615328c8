// A case: elements, parameters, forcing, time stepping and output, as read from a case file
// (TOML, documented in docs/case-format.md). Parsing validates everything and never edits a
// value: unknown keys are errors naming the key and the nearest valid one, wrong types and
// out-of-range values name the key and the allowed values (qusi::InputError). Defaults come from
// the member initialisers of the parameter structs (core/model/params.hpp), so a case file lists
// only what it changes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cases/lattice.hpp"
#include "core/model/element.hpp"
#include "core/model/forcing_field.hpp"
#include "core/model/params.hpp"
#include "core/model/world.hpp"

namespace qusi::cases {

enum class ElementSource : std::uint8_t {
  file,     ///< an element file (docs/element-format.md)
  lattice,  ///< the hexagonal lattice generator (cases/lattice.hpp)
  builder,  ///< a named builder of the idealised cases (cases/builders.hpp)
};

/// Changes applied to selected elements after they are built: by index list or by group.
struct ElementSet {
  std::vector<int> elements;  ///< 0-based indices (empty: select by group)
  std::optional<int> group;   ///< select all elements of this group
  std::optional<model::ElementKind> kind;
  std::optional<int> new_group;
  std::optional<model::Motion> motion;
  std::optional<model::Vec2> velocity_en_m_s;  ///< initial (free) or prescribed velocity
  std::optional<double> spin_rad_s;            ///< initial (free) or prescribed spin
  std::optional<bool> bond;                    ///< may take part in initial bonds
  int line = 0;
};

struct ElementsConfig {
  ElementSource source = ElementSource::lattice;
  std::filesystem::path file;  ///< resolved against the case file's folder
  HexLatticeSpec lattice;
  std::string builder;                           ///< builder name (source == builder)
  std::map<std::string, double> builder_params;  ///< the builder's own numeric parameters
  std::vector<ElementSet> sets;
};

struct TimeConfig {
  double dt_s = 0.0;     ///< required, > 0
  double t_end_s = 0.0;  ///< required, > 0
  std::string integrator = "text-euler";
  /// Stepper options (e.g. rtol, atol, table), checked by the integrator registry.
  std::map<std::string, std::string> integrator_options;
  bool force_dt = false;  ///< accept a dt above the stiffness estimate
};

struct OutputConfig {
  std::filesystem::path file;      ///< default <case name>.h5 in the working folder
  double interval_s = 0.0;         ///< frame interval; 0: only the first and last frame
  double energy_interval_s = 0.0;  ///< energy-budget interval; 0: every step
  int deflate_level = 1;
};

struct CaseConfig {
  std::string name;  ///< stable case name (reports and baselines are keyed on it)
  std::string description;
  std::filesystem::path source;  ///< the case file (empty for cases built in code)
  TimeConfig time;
  OutputConfig output;
  ElementsConfig elements;
  model::ModelParams params;
  model::FieldConfig wind, ocean, slope;  ///< default: zero fields

  /// Every parameter in force, flattened to "section.key" = value strings (written to /params).
  std::vector<std::pair<std::string, std::string>> effective_parameters() const;
};

/// Parse case-file text; relative paths are resolved against base_dir.
CaseConfig parse_case_file(std::string_view text, std::string_view source_name,
                           const std::filesystem::path& base_dir);
CaseConfig read_case_file(const std::filesystem::path& path);

/// The world described by a case: elements built (file, lattice or builder), sets applied,
/// motions and prescribed rates set, forcing fields made.
model::WorldSpec make_world_spec(const CaseConfig& config);

}  // namespace qusi::cases
