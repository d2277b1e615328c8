// A case: elements, parameters, forcing, time stepping and output, as read from a case file
// (TOML, documented in docs/case-format.md). Parsing validates everything and never edits a
// value: unknown keys are errors naming the key and the nearest valid one, wrong types and
// out-of-range values name the key and the allowed values (qusi::InputError). Defaults come from
// the member initialisers of the parameter structs (core/model/params.hpp), so a case file lists
// only what it changes.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cases/arch_diagnostics.hpp"
#include "cases/lattice.hpp"
#include "contact/registry.hpp"
#include "core/model/element.hpp"
#include "core/model/element_file.hpp"
#include "core/model/forcing_field.hpp"
#include "core/model/params.hpp"
#include "core/model/world.hpp"

namespace qusi::cases {

enum class ElementSource : std::uint8_t {
  file,     ///< an element file (docs/element-format.md)
  lattice,  ///< the hexagonal lattice generator (cases/lattice.hpp)
  builder,  ///< a named builder of the idealised cases (cases/builders.hpp)
};

/// Changes applied to selected elements after they are built: by index list, or by every one of
/// the other selectors given (group, kind, a lon/lat box, a lon/lat polygon; docs/case-format.md
/// "[[elements.set]]").
struct ElementSet {
  std::vector<int> elements;  ///< 0-based indices (empty: select by the other selectors)
  std::optional<int> group;   ///< select the elements of this group
  std::optional<model::ElementKind> of_kind;  ///< select the elements of this kind
  /// Select the elements whose centroid longitude lies east of [0] and west of [1], degrees
  /// (an interval that runs east from [0], so [170, -170] crosses the antimeridian).
  std::optional<std::array<double, 2>> lon_range_deg;
  /// Select the elements whose centroid latitude lies in [[0], [1]], degrees.
  std::optional<std::array<double, 2>> lat_range_deg;
  /// Select the elements whose centroid lies inside this closed ring of lon/lat points (degrees;
  /// the first point repeated at the end; sides are great-circle arcs).
  std::vector<std::array<double, 2>> lonlat_polygon_deg;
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
  /// The UTC date and time of t = 0, as written ("YYYY-MM-DD" or "YYYY-MM-DDTHH:MM:SSZ"), or
  /// empty: the output's time coordinates are then in seconds since it (CF).
  std::string reference_date;
};

struct OutputConfig {
  std::filesystem::path file;      ///< default <case name>.h5 in the working folder
  double interval_s = 0.0;         ///< frame interval; 0: only the first and last frame
  double energy_interval_s = 0.0;  ///< energy-budget interval; 0: every step
  int deflate_level = 1;
};

/// The run's own checks (app/runner.cpp, docs/cli.md "Run checks"): a run that fails one warns,
/// and with `strict` exits with code 4 (a dt the live contacts make unstable stops the run).
struct ChecksConfig {
  /// Largest |budget residual| allowed, as a fraction of the largest budget term.
  double budget_tolerance = 0.01;
  /// Largest collision overlap allowed, as a fraction of the smaller element's area; deeper
  /// overlaps mean the contact is too soft for the forcing (or the step too long).
  double overlap_tolerance = 0.05;
  bool strict = false;
};

/// A zero field of the given label and quantity (the default of every forcing field). The
/// netCDF variable names default to ERA5's for the wind (u10, v10) and Copernicus Marine's for
/// the ocean (uo, vo); other fields have none.
inline model::FieldConfig zero_field(std::string label, model::FieldQuantity quantity) {
  model::FieldConfig f;
  f.label = std::move(label);
  f.quantity = quantity;
  if (f.label == "wind") {
    f.netcdf.u_variable = "u10";
    f.netcdf.v_variable = "v10";
  } else if (f.label == "ocean") {
    f.netcdf.u_variable = "uo";
    f.netcdf.v_variable = "vo";
  }
  return f;
}

struct CaseConfig {
  std::string name;  ///< stable case name: lowercase letters, digits, '.', '-' (reports and
                     ///< baselines are keyed on it)
  std::string description;
  std::filesystem::path source;  ///< the case file (empty for cases built in code)
  /// The folder relative paths of the case file were resolved against (effective_parameters
  /// writes paths relative to it, so that they do not depend on where the case was run).
  std::filesystem::path base_dir;
  TimeConfig time;
  OutputConfig output;
  ChecksConfig checks;
  ElementsConfig elements;
  model::ModelParams params;
  model::FieldConfig wind = zero_field("wind", model::FieldQuantity::velocity);
  model::FieldConfig ocean = zero_field("ocean", model::FieldQuantity::velocity);
  model::FieldConfig slope = zero_field("slope", model::FieldQuantity::slope);
  /// [diagnostics.arch]: the strait's ice-arch diagnostics, computed after the run
  /// (cases/arch_diagnostics.hpp); enabled when the table is given.
  ArchDiagnosticsConfig arch;

  /// Every parameter in force, flattened to "section.key" = value strings (written to /params),
  /// in a fixed order: the case file's tables in the order of docs/case-format.md, each table's
  /// keys in the documented order; keys that do not apply (another element source, another
  /// forcing kind) are left out; the integrator options, builder parameters (defaults filled in)
  /// and element sets follow their tables. Each name is the key's table path and key, so it can
  /// be written back into a case file. Numbers are in shortest round-trip form (std::to_chars).
  std::vector<std::pair<std::string, std::string>> effective_parameters() const;
};

/// One documented case-file key (docs/case-format.md lists the same keys, in the same order).
/// The keys of [[elements.set]] have table "elements.set" (effective_parameters() writes them as
/// elements.set.N.KEY); the free-form tables time.integrator_options and elements.params have no
/// fixed keys and are not here.
struct CaseKey {
  std::string table;      ///< dotted table path, e.g. "coast.strength"
  std::string key;        ///< key within the table
  std::string type;       ///< "number", "integer", "boolean", "name", "string", "path", "array"
  std::string allowed;    ///< allowed values, as error messages and the documentation give them
  bool required = false;  ///< must be present (when it applies)
  std::string condition;  ///< when the key applies, e.g. `source = "lattice"`; empty: always
};

/// Every fixed key, in effective_parameters() order. A key may appear twice in one table with
/// different conditions (e.g. `north` for forcing kinds uniform and shear).
std::span<const CaseKey> case_keys();

// Stable names of the settings that have no table elsewhere (contact/registry.hpp names the
// contact-law variants, core/model/forcing_field.hpp the forcing ones).
std::span<const contact::VariantName<ElementSource>> element_source_names() noexcept;
std::span<const contact::VariantName<model::ElementKind>> element_kind_names() noexcept;
std::span<const contact::VariantName<model::Motion>> motion_names() noexcept;
std::span<const contact::VariantName<model::Equations>> equations_names() noexcept;
std::span<const contact::VariantName<model::ContainmentPolicy>> containment_names() noexcept;

/// Parse case-file text; relative paths (element file, gridded forcing files) are resolved
/// against base_dir and must exist. Analytic forcing fields are built once to validate them.
/// Errors are qusi::InputError starting with source_name.
CaseConfig parse_case_file(std::string_view text, std::string_view source_name,
                           const std::filesystem::path& base_dir);
/// Whether text is a time.reference_date: empty (none), "YYYY-MM-DD" or "YYYY-MM-DDTHH:MM:SSZ", a
/// real Gregorian date (leap years counted) and a time of day from 00:00:00 to 23:59:59; the
/// problem if not.
std::optional<std::string> reference_date_problem(const std::string& text);
/// A valid reference date in the form CF units take after "seconds since": "YYYY-MM-DD HH:MM:SS".
std::string cf_reference_date(const std::string& text);

/// Parse the settings of a case whose elements come from the program (the Python bindings'
/// Simulation.from_elements): case-file text as parse_case_file takes, every table but
/// [elements], which must be absent (an InputError otherwise). The result's `elements` keep their
/// defaults and mean nothing: build its world with make_world_spec(config, records).
CaseConfig parse_case_settings(std::string_view text, std::string_view source_name,
                               const std::filesystem::path& base_dir);
/// Read and parse a case file; relative paths are resolved against its folder.
CaseConfig read_case_file(const std::filesystem::path& path);

/// One change to a case file's TOML before it is validated (`qusi run --set KEY=VALUE`, the
/// ensembles' `set` and `[[vary]]`, docs/cli.md): `key` is a dotted path of tables and a key
/// ("bond.tensile_strength_Pa", "forcing.wind.north", "time.integrator_options.rtol"), `value`
/// a TOML value as text ("2e5", "true", "\"rk4\"", "[1, 2]"). Applied to the parsed table before
/// the reader sees it, so every check of the format applies to overridden values too, and an
/// error in one names the override instead of a line of the file.
struct CaseOverride {
  std::string key;
  std::string value;  ///< TOML value text; see parse_case_override for unquoted strings
  /// A relative path given to a path key (elements.file, a gridded forcing file) is resolved
  /// against this folder, not the case file's (empty: the working folder).
  std::filesystem::path base_dir;
  /// How errors name the override's origin, e.g. "override" (qusi run --set) or
  /// "ens.toml:12: [[vary]] 1" (an ensemble spec); the message then reads
  /// "<case>: <origin> 'KEY': ...".
  std::string origin = "override";
};

/// "KEY=VALUE" as given on the command line (the first '=' splits). VALUE is a TOML value; where
/// the key takes a string (a name, string or path: case_keys() type) and VALUE is not valid TOML,
/// it is taken as that string, so `--set elements.file=mesh.toml` needs no quotes. InputError
/// (naming the text, the unknown key and the nearest valid one) for a malformed or unknown key.
CaseOverride parse_case_override(std::string_view text, std::string origin = "override");

/// Throws InputError when key is not a key a case file can hold: a fixed key of case_keys()
/// ("table.key"), or a key of the free-form tables time.integrator_options and elements.params.
/// [[elements.set]] keys cannot be overridden (they live in an array of tables). The message is
/// "<origin> 'KEY': unknown key; did you mean 'NEAREST'?; allowed: ...".
void check_override_key(std::string_view key, std::string_view origin = "override");

/// read_case_file with overrides applied, in order (a later one replaces an earlier one of the
/// same key). Error messages of an overridden value start with the case file's name and name the
/// override: "CASE.toml: override 'bond.tensile_strength_Pa': [bond]: key ...: 2e+05 is out of
/// range; allowed: a number < 0".
CaseConfig read_case_file(const std::filesystem::path& path,
                          std::span<const CaseOverride> overrides);
/// parse_case_file with overrides (see read_case_file).
CaseConfig parse_case_file(std::string_view text, std::string_view source_name,
                           const std::filesystem::path& base_dir,
                           std::span<const CaseOverride> overrides);

/// The world described by a case: elements built (file, lattice or builder) on the case's
/// sphere, [[elements.set]] applied in order (indices checked here, where the element count is
/// known), motions (coast elements fixed unless a set says otherwise), initial and prescribed
/// body rates, bond flags, parameters, forcing fields (gridded files loaded here) and the nominal
/// step. Errors are qusi::InputError starting with the case file's name.
model::WorldSpec make_world_spec(const CaseConfig& config);

/// The element records of a case (its file, lattice or builder), before [[elements.set]].
/// Errors are qusi::InputError starting with the case file's name.
model::ElementFile build_case_elements(const CaseConfig& config);
/// make_world_spec with the element records given: make_world_spec(config) is
/// make_world_spec(config, build_case_elements(config)). The records' velocities, spins and bond
/// flags are the elements' initial ones; config.elements.sets still apply to them.
model::WorldSpec make_world_spec(const CaseConfig& config, const model::ElementFile& records);

}  // namespace qusi::cases
