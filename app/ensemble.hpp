// Ensembles (docs/ensembles.md): one case run many times with some keys changed, and with the
// element set regenerated per random seed. This is the MPI-free part `qusi ensemble` is built on:
// the spec reader, the member enumeration, meshing one seed, running one member and the summary.
// The command (app/cmd_ensemble.cpp) decides which rank runs what and gathers the rows; nothing
// here knows about ranks except the number it is told to record.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cases/case_config.hpp"

namespace qusi::app::ensemble {

enum class Combine : std::uint8_t {
  product,  ///< every combination of the [[vary]] lists, the first list varying slowest
  zip,      ///< the k-th value of every list together; the lists have one length
};

/// One [[vary]] table: a case key and the values it takes, each as TOML text.
struct Vary {
  std::string key;
  std::vector<std::string> values;
  int line = 0;
};

/// The optional [mesh] table: the element set is generated from this mesh spec per seed.
struct MeshSeeds {
  std::filesystem::path spec;  ///< resolved against the ensemble spec's folder
  std::vector<std::uint64_t> seeds;
};

struct EnsembleSpec {
  std::filesystem::path source;    ///< the spec file as given
  std::filesystem::path base_dir;  ///< its folder: relative paths in the spec resolve here
  std::string name;
  std::string description;
  std::filesystem::path case_file;  ///< resolved against base_dir
  Combine combine = Combine::product;
  std::vector<std::pair<std::string, std::string>> set;  ///< key, TOML text; every member
  std::vector<Vary> vary;
  std::optional<MeshSeeds> mesh;
};

/// Members are numbered parameter combination first, seed second: index = c * S + s, c the
/// combination (product: row-major over the [[vary]] lists in file order, the last list varying
/// fastest; zip: the k-th values), s the position in [mesh] seeds (S = 1 without [mesh]).
struct Member {
  int index = 0;
  std::vector<std::pair<std::string, std::string>> parameters;  ///< the [[vary]] keys, TOML text
  std::optional<std::uint64_t> seed;
};

/// At most this many members: a product of long lists is refused before anything is made.
inline constexpr std::int64_t kMaxMembers = 100000;

/// Parse spec text; every key is checked (FILE:LINE: TABLE: key 'KEY': problem; allowed: ...),
/// override keys against the case format (cases::check_override_key), the case file and the
/// mesh spec must exist. Throws qusi::InputError.
EnsembleSpec parse_ensemble_spec(std::string_view text, std::string_view source_name,
                                 const std::filesystem::path& base_dir);
EnsembleSpec read_ensemble_spec(const std::filesystem::path& path);

/// Every member, in index order (see Member).
std::vector<Member> enumerate_members(const EnsembleSpec& spec);

/// DIR/members/NNN (three digits, more when there are 1000 members or more).
std::filesystem::path member_dir(const std::filesystem::path& out, int index, int count);
/// DIR/meshes/seed-S/elements.toml.
std::filesystem::path mesh_file(const std::filesystem::path& out, std::uint64_t seed);

/// The member's overrides, applied in this order: [ensemble] set, its [[vary]] values, and with
/// [mesh] elements.source = "file" and elements.file = mesh_file(out, seed).
std::vector<cases::CaseOverride> member_overrides(const EnsembleSpec& spec, const Member& member,
                                                  const std::filesystem::path& out);

/// Generates the seed's element file as `qusi mesh SPEC --seed S --out FILE` would (the same
/// bytes), written to a temporary name in its folder and renamed into place, so that a reader
/// never sees half a file and two processes meshing the same seed do not clash. A spec, a mesh
/// that misses its [quality] target or fails its checks (overlaps, coverage) is recorded in
/// DIR/meshes/seed-S/error.txt (also renamed into place) instead. Returns the error, if any.
std::optional<std::string> make_seed_mesh(const EnsembleSpec& spec, std::uint64_t seed,
                                          const std::filesystem::path& out);

struct MemberResult {
  int index = 0;
  std::vector<std::pair<std::string, std::string>> parameters;  ///< key, TOML text
  std::optional<std::uint64_t> seed;
  std::string output;  ///< run file, relative to DIR; empty when none was written
  std::string log;     ///< log file, relative to DIR
  std::vector<std::pair<std::string, double>> diagnostics;
  double wall_s = 0.0;  ///< the run's own wall time (RunSummary::wall_s); 0 if it did not run
  std::int64_t steps = 0;
  int exit_status = 0;  ///< what `qusi run` would have returned (app/exit_codes.hpp)
  std::optional<std::string> error;
  int rank = 0;
  /// Stopped by SIGINT, SIGTERM or SIGHUP (its state saved in a stop frame); not in the JSON
  /// row (exit_status 3 and the error say it there). The command starts no more members then.
  bool interrupted = false;
};

struct MemberOptions {
  bool overwrite = false;
  int rank = 0;
};

/// Runs one member through run_case as `qusi run` would (its case file with the member's
/// overrides, output DIR/members/NNN/run.h5), writing the summary lines, warnings and any error
/// to DIR/members/NNN/log.txt and the result row to DIR/members/NNN/result.json. Never throws
/// for the member's own failures: they are the result's exit status and error.
MemberResult run_member(const EnsembleSpec& spec, const Member& member,
                        const std::filesystem::path& out, int member_count,
                        const MemberOptions& options);

/// The row of a member that was not started (exit status 3, the reason as its error).
MemberResult not_run(const Member& member, const std::filesystem::path& out, int member_count,
                     int rank, const std::string& reason);

/// A result as one line of JSON and back (how ranks send their rows to rank 0).
std::string result_json(const MemberResult& r);
MemberResult result_from_json(std::string_view text);

/// Writes DIR/ensemble.json and DIR/ensemble.md (each renamed into place) from every member's
/// result, in index order. ranks: how many ranks ran the ensemble; wall_s: the whole command.
void write_summary(const EnsembleSpec& spec, const std::vector<MemberResult>& results,
                   const std::filesystem::path& out, int ranks, double wall_s);

/// The member table of --dry-run: index, seed, parameters, output.
std::string member_table(const EnsembleSpec& spec, const std::vector<Member>& members);

}  // namespace qusi::app::ensemble
