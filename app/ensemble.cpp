#include "app/ensemble.hpp"

#include <unistd.h>

#include <toml++/toml.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "app/exit_codes.hpp"
#include "app/runner.hpp"
#include "core/model/element_file.hpp"
#include "core/model/errors.hpp"
#include "core/model/toml_util.hpp"
#include "core/model/version.hpp"
#include "meshgen/estimate.hpp"
#include "meshgen/mesh.hpp"
#include "meshgen/quality.hpp"
#include "meshgen/spec.hpp"

namespace qusi::app::ensemble {

namespace {

namespace fs = std::filesystem;
namespace tu = model::toml_util;
using tu::Site;
// Ordered: the rows keep the spec's order of parameters and the diagnostics' fixed order.
using json = nlohmann::ordered_json;

constexpr std::string_view kFormat = "qusi-ensemble";
constexpr std::int64_t kVersion = 1;

std::string in_quotes(std::string_view s) {
  return "\"" + std::string(s) + "\"";
}

// A TOML value as the text an override takes (cases::CaseOverride::value). Floats in shortest
// round-trip form, so the member gets exactly the double the spec wrote.
std::string value_text(const toml::node& n) {
  if (const auto* f = n.as_floating_point()) return tu::format_number(f->get());
  if (const auto* i = n.as_integer()) return std::to_string(i->get());
  if (const auto* b = n.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* s = n.as_string()) return tu::basic_string(s->get());
  std::ostringstream os;
  if (const auto* a = n.as_array()) {
    os << *a;
  } else if (const auto* t = n.as_table()) {
    os << toml::toml_formatter(*t, toml::format_flags::none);
  } else {
    n.visit([&](const auto& v) { os << v; });
  }
  return os.str();
}

std::optional<std::string> ensemble_name_problem(const std::string& name) {
  if (name.empty()) return "is empty";
  for (const char ch : name) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '.' || ch == '-';
    if (!ok) return in_quotes(name) + " has a character other than a-z, 0-9, '.', '-'";
  }
  return std::nullopt;
}

fs::path existing_file(const toml::node& n, const Site& s, const fs::path& base,
                       std::string_view allowed) {
  const std::string& v = tu::read_string(n, s, allowed);
  if (v.empty()) tu::fail(tu::at(s, n), "is empty", allowed);
  const fs::path p = base / fs::path(v);
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) {
    tu::fail(tu::at(s, n),
             in_quotes(v) + " is not a file (looked for " + in_quotes(p.string()) + ")", allowed);
  }
  return p;
}

// An override key of the spec, checked against the case format; the message names the spec's
// file, line, table and key (and the nearest case key).
void check_case_key(const std::string& key, const Site& s) {
  try {
    cases::check_override_key(key, "case key");
  } catch (const InputError& e) {
    tu::fail(s, e.what(), "");
  }
}

// `set = { "time.t_end_s" = 1.0 }` and `set = { time.t_end_s = 1.0 }` (nested tables) both give
// the dotted key; nested tables are walked down to their values.
void flatten(const toml::table& t, const std::string& prefix, const Site& site,
             std::vector<std::pair<std::string, std::string>>& out) {
  for (auto&& [k, v] : t) {
    const std::string key =
        prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    Site s = tu::with_key(site, "set");
    if (tu::line_of(k) > 0) s.line = tu::line_of(k);
    if (const auto* sub = v.as_table()) {
      flatten(*sub, key, site, out);
      continue;
    }
    check_case_key(key, s);
    out.emplace_back(key, value_text(v));
  }
}

class SpecParser {
 public:
  SpecParser(EnsembleSpec& spec, const toml::table& root, std::string file)
      : spec_(spec), root_(root), file_(std::move(file)) {}

  void run() {
    const Site top{file_, "top level", {}, 0};
    constexpr std::array<std::string_view, 5> keys{"format", "version", "ensemble", "vary", "mesh"};
    tu::check_keys(root_, keys, top);
    const toml::node* format = root_.get("format");
    if (format == nullptr)
      tu::fail(tu::with_key(top, "format"), "missing (required)", in_quotes(kFormat));
    const std::string& f =
        tu::read_string(*format, tu::with_key(top, "format"), in_quotes(kFormat));
    if (f != kFormat) {
      tu::fail(tu::at(tu::with_key(top, "format"), *format),
               in_quotes(f) + " is not an ensemble spec", in_quotes(kFormat));
    }
    const toml::node* version = root_.get("version");
    if (version == nullptr) tu::fail(tu::with_key(top, "version"), "missing (required)", "1");
    const std::int64_t v = tu::read_integer(*version, tu::with_key(top, "version"), "1");
    if (v != kVersion) {
      tu::fail(tu::at(tu::with_key(top, "version"), *version),
               std::to_string(v) + " is not a version this program reads", "1");
    }
    read_ensemble();
    read_vary();
    read_mesh();
    check_members();
  }

 private:
  void read_ensemble() {
    Site site{file_, "[ensemble]", {}, 0};
    const toml::node* node = root_.get("ensemble");
    if (node == nullptr)
      tu::fail(site, "missing (required)", "an [ensemble] table with name and case");
    const toml::table& t = tu::read_table(*node, site, "an [ensemble] table");
    site.line = tu::line_of(t);
    constexpr std::array<std::string_view, 5> keys{"name", "description", "case", "combine", "set"};
    tu::check_keys(t, keys, site);
    const auto required = [&](std::string_view key, std::string_view allowed) -> const toml::node& {
      const toml::node* n = t.get(key);
      if (n == nullptr) tu::fail(tu::with_key(site, key), "missing (required)", allowed);
      return *n;
    };
    constexpr std::string_view name_allowed = "lowercase letters, digits, '.', '-' (non-empty)";
    const toml::node& name = required("name", name_allowed);
    const Site ns = tu::at(tu::with_key(site, "name"), name);
    spec_.name = tu::read_string(name, ns, name_allowed);
    if (auto p = ensemble_name_problem(spec_.name)) tu::fail(ns, *p, name_allowed);
    if (const toml::node* d = t.get("description")) {
      spec_.description = tu::read_string(*d, tu::with_key(site, "description"), "a string");
    }
    constexpr std::string_view case_allowed =
        "a case file (docs/case-format.md), relative to the spec's folder";
    spec_.case_file = existing_file(required("case", case_allowed), tu::with_key(site, "case"),
                                    spec_.base_dir, case_allowed);
    if (const toml::node* c = t.get("combine")) {
      constexpr std::array<std::string_view, 2> names{"product", "zip"};
      spec_.combine = tu::read_name(*c, names, tu::with_key(site, "combine")) == 0
                          ? Combine::product
                          : Combine::zip;
    }
    if (const toml::node* s = t.get("set")) {
      const Site ss = tu::at(tu::with_key(site, "set"), *s);
      const toml::table& st = tu::read_table(
          *s, ss, "a table of case keys and values, e.g. { \"time.t_end_s\" = 3600.0 }");
      flatten(st, "", ss, spec_.set);
    }
  }

  void read_vary() {
    const toml::node* node = root_.get("vary");
    if (node == nullptr) return;
    const Site site{file_, "[[vary]]", {}, tu::line_of(*node)};
    const toml::array* a = node->as_array();
    if (a == nullptr || (!a->empty() && !a->is_array_of_tables())) {
      tu::fail(site, "is " + std::string(tu::type_name(*node)) + ", expected [[vary]] tables",
               "one or more [[vary]] tables with key and values");
    }
    constexpr std::array<std::string_view, 2> keys{"key", "values"};
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::table& t = *a->get(i)->as_table();
      const std::string label = "[[vary]] " + std::to_string(i);
      const Site s{file_, label, {}, tu::line_of(t)};
      tu::check_keys(t, keys, s);
      Vary v;
      v.line = s.line;
      constexpr std::string_view key_allowed = "a case key, e.g. \"bond.tensile_strength_Pa\"";
      const toml::node* k = t.get("key");
      if (k == nullptr) tu::fail(tu::with_key(s, "key"), "missing (required)", key_allowed);
      const Site ks = tu::at(tu::with_key(s, "key"), *k);
      v.key = tu::read_string(*k, ks, key_allowed);
      check_case_key(v.key, ks);
      for (const Vary& other : spec_.vary) {
        if (other.key == v.key) {
          tu::fail(ks,
                   in_quotes(v.key) + " is varied twice (also [[vary]] at line " +
                       std::to_string(other.line) + ")",
                   "each key in one [[vary]] table");
        }
      }
      for (const auto& [sk, sv] : spec_.set) {
        if (sk == v.key) {
          tu::fail(
              ks,
              in_quotes(v.key) + " is also in [ensemble] set, which would hide the varied values",
              "a key either in set or in one [[vary]]");
        }
      }
      constexpr std::string_view values_allowed = "a non-empty array of TOML values";
      const toml::node* vals = t.get("values");
      if (vals == nullptr)
        tu::fail(tu::with_key(s, "values"), "missing (required)", values_allowed);
      const Site vs = tu::at(tu::with_key(s, "values"), *vals);
      const toml::array* va = vals->as_array();
      if (va == nullptr) {
        tu::fail(vs, "is " + std::string(tu::type_name(*vals)) + ", expected an array",
                 values_allowed);
      }
      if (va->empty()) tu::fail(vs, "is empty", values_allowed);
      for (const toml::node& e : *va) v.values.push_back(value_text(e));
      spec_.vary.push_back(std::move(v));
    }
  }

  void read_mesh() {
    const toml::node* node = root_.get("mesh");
    if (node == nullptr) return;
    Site site{file_, "[mesh]", {}, 0};
    const toml::table& t = tu::read_table(*node, site, "a [mesh] table with spec and seeds");
    site.line = tu::line_of(t);
    constexpr std::array<std::string_view, 2> keys{"spec", "seeds"};
    tu::check_keys(t, keys, site);
    MeshSeeds m;
    constexpr std::string_view spec_allowed =
        "a mesh spec (docs/meshgen.md), relative to the ensemble spec's folder";
    const toml::node* sp = t.get("spec");
    if (sp == nullptr) tu::fail(tu::with_key(site, "spec"), "missing (required)", spec_allowed);
    m.spec = existing_file(*sp, tu::with_key(site, "spec"), spec_.base_dir, spec_allowed);
    constexpr std::string_view seeds_allowed = "a non-empty array of distinct integers >= 0";
    const toml::node* sd = t.get("seeds");
    if (sd == nullptr) tu::fail(tu::with_key(site, "seeds"), "missing (required)", seeds_allowed);
    const Site ss = tu::at(tu::with_key(site, "seeds"), *sd);
    const toml::array* a = sd->as_array();
    if (a == nullptr) {
      tu::fail(ss, "is " + std::string(tu::type_name(*sd)) + ", expected an array", seeds_allowed);
    }
    if (a->empty()) tu::fail(ss, "is empty", seeds_allowed);
    for (const toml::node& e : *a) {
      const std::int64_t v = tu::read_integer(e, ss, seeds_allowed);
      if (v < 0) tu::fail(tu::at(ss, e), std::to_string(v) + " is out of range", seeds_allowed);
      const auto seed = static_cast<std::uint64_t>(v);
      if (std::find(m.seeds.begin(), m.seeds.end(), seed) != m.seeds.end()) {
        tu::fail(tu::at(ss, e), "seed " + std::to_string(v) + " is listed twice", seeds_allowed);
      }
      m.seeds.push_back(seed);
    }
    for (const Vary& v : spec_.vary) {
      if (v.key == "elements.file" || v.key == "elements.source") {
        tu::fail(Site{file_, "[[vary]]", "key", v.line},
                 in_quotes(v.key) + " cannot be varied with [mesh], which sets the element file",
                 "another case key, or no [mesh]");
      }
    }
    for (const auto& [k, v] : spec_.set) {
      if (k == "elements.file" || k == "elements.source") {
        tu::fail(Site{file_, "[ensemble]", "set", site.line},
                 in_quotes(k) + " cannot be set with [mesh], which sets the element file",
                 "another case key, or no [mesh]");
      }
    }
    spec_.mesh = std::move(m);
  }

  void check_members() const {
    if (spec_.combine == Combine::zip && !spec_.vary.empty()) {
      const std::size_t n = spec_.vary.front().values.size();
      for (std::size_t i = 1; i < spec_.vary.size(); ++i) {
        if (spec_.vary[i].values.size() != n) {
          tu::fail(Site{file_, "[[vary]] " + std::to_string(i), "values", spec_.vary[i].line},
                   "has " + std::to_string(spec_.vary[i].values.size()) +
                       " values, [[vary]] 0 has " + std::to_string(n) + " (combine = \"zip\")",
                   "lists of one length with zip, or combine = \"product\"");
        }
      }
    }
    // Counted in double: a product of long lists could overflow an integer before the check.
    double combos =
        spec_.vary.empty()
            ? 1.0
            : (spec_.combine == Combine::zip ? static_cast<double>(spec_.vary.front().values.size())
                                             : 1.0);
    if (spec_.combine == Combine::product) {
      for (const Vary& v : spec_.vary) combos *= static_cast<double>(v.values.size());
    }
    const double members =
        combos * (spec_.mesh ? static_cast<double>(spec_.mesh->seeds.size()) : 1.0);
    if (members > static_cast<double>(kMaxMembers)) {
      tu::fail(Site{file_, "[[vary]]", {}, 0},
               "the lists make " + tu::format_number(members) + " members",
               "at most " + std::to_string(kMaxMembers) + " members (combinations x seeds)");
    }
  }

  EnsembleSpec& spec_;
  const toml::table& root_;
  std::string file_;
};

// Writes text to path through a temporary file in the same folder and a rename, so that a
// reader (another rank, a plot script, a user) sees the old file or the whole new one.
void write_atomic(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  const fs::path tmp = path.string() + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f.write(text.data(), static_cast<std::streamsize>(text.size()));
    f.close();
    if (!f) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw InputError(path.string() + ": cannot write (" + tmp.string() +
                       "); allowed: a writable folder");
    }
  }
  fs::rename(tmp, path);
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A parameter's TOML text as JSON: numbers, booleans, strings and arrays are the same text in
// both (a TOML basic string is a JSON string); anything else is kept as its text.
json value_json(const std::string& text) {
  try {
    return json::parse(text);
  } catch (const json::exception&) {
    return text;
  }
}

json diag_value(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

}  // namespace

EnsembleSpec parse_ensemble_spec(std::string_view text, std::string_view source_name,
                                 const fs::path& base_dir) {
  EnsembleSpec spec;
  spec.source = fs::path(source_name);
  spec.base_dir = base_dir;
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream m;
    m << source_name << ':' << e.source().begin.line << ':' << e.source().begin.column
      << ": TOML syntax error: " << e.description()
      << "; allowed: a complete TOML document (docs/ensembles.md)";
    throw InputError(m.str());
  }
  SpecParser(spec, root, std::string(source_name)).run();
  return spec;
}

EnsembleSpec read_ensemble_spec(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError(
        path.string() +
        ": cannot open ensemble spec; allowed: a readable TOML file (docs/ensembles.md)");
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_ensemble_spec(ss.str(), path.string(), path.parent_path());
}

std::vector<Member> enumerate_members(const EnsembleSpec& spec) {
  // The parameter combinations, each a list of (key, value).
  std::vector<std::vector<std::pair<std::string, std::string>>> combos;
  if (spec.vary.empty()) {
    combos.emplace_back();
  } else if (spec.combine == Combine::zip) {
    for (std::size_t k = 0; k < spec.vary.front().values.size(); ++k) {
      std::vector<std::pair<std::string, std::string>> c;
      for (const Vary& v : spec.vary) c.emplace_back(v.key, v.values[k]);
      combos.push_back(std::move(c));
    }
  } else {
    // Row-major: an odometer whose last wheel (the last [[vary]]) turns fastest.
    const std::size_t n = spec.vary.size();
    std::vector<std::size_t> at(n, 0);
    while (true) {
      std::vector<std::pair<std::string, std::string>> c;
      for (std::size_t i = 0; i < n; ++i)
        c.emplace_back(spec.vary[i].key, spec.vary[i].values[at[i]]);
      combos.push_back(std::move(c));
      std::size_t i = n;
      while (i > 0 && ++at[i - 1] == spec.vary[i - 1].values.size()) {
        at[i - 1] = 0;
        --i;
      }
      if (i == 0) break;
    }
  }
  std::vector<Member> out;
  const std::size_t seeds = spec.mesh ? spec.mesh->seeds.size() : 1;
  for (std::size_t c = 0; c < combos.size(); ++c) {
    for (std::size_t s = 0; s < seeds; ++s) {
      Member m;
      m.index = static_cast<int>(out.size());
      m.parameters = combos[c];
      if (spec.mesh) m.seed = spec.mesh->seeds[s];
      out.push_back(std::move(m));
    }
  }
  return out;
}

fs::path member_dir(const fs::path& out, int index, int count) {
  int width = 3;
  for (int n = 1000; n < count && width < 9; n *= 10) ++width;
  std::ostringstream name;
  name << std::setw(width) << std::setfill('0') << index;
  return out / "members" / name.str();
}

fs::path mesh_file(const fs::path& out, std::uint64_t seed) {
  return out / "meshes" / ("seed-" + std::to_string(seed)) / "elements.toml";
}

std::vector<cases::CaseOverride> member_overrides(const EnsembleSpec& spec, const Member& member,
                                                  const fs::path& out) {
  std::vector<cases::CaseOverride> o;
  const std::string file = spec.source.string();
  for (const auto& [k, v] : spec.set) {
    o.push_back({k, v, spec.base_dir, "ensemble " + file + " [ensemble] set"});
  }
  for (std::size_t i = 0; i < member.parameters.size(); ++i) {
    const auto& [k, v] = member.parameters[i];
    o.push_back({k, v, spec.base_dir, "ensemble " + file + " [[vary]] " + std::to_string(i)});
  }
  if (member.seed) {
    const std::string origin = "ensemble " + file + " [mesh] seed " + std::to_string(*member.seed);
    o.push_back({"elements.source", "\"file\"", spec.base_dir, origin});
    // Absolute: the path must not depend on the folder the member is read from.
    o.push_back({"elements.file",
                 fs::absolute(mesh_file(out, *member.seed)).lexically_normal().string(),
                 spec.base_dir, origin});
  }
  return o;
}

std::optional<std::string> make_seed_mesh(const EnsembleSpec& spec, std::uint64_t seed,
                                          const fs::path& out) {
  const fs::path file = mesh_file(out, seed);
  const fs::path error_file = file.parent_path() / "error.txt";
  std::error_code ec;
  fs::remove(error_file, ec);
  std::string error;
  try {
    meshgen::MeshSpec ms = meshgen::read_mesh_spec(spec.mesh->spec);
    ms.seed = seed;
    // The limits qusi mesh applies by default (docs/meshgen.md "Size limits").
    meshgen::GenerateOptions gen;
    gen.max_memory_bytes = meshgen::available_memory_bytes();
    const meshgen::MeshResult m = meshgen::generate_mesh(ms, gen);
    const meshgen::QualityReport q = meshgen::assess(m, ms.radius_m);
    if (q.dt_ratio.min < ms.min_dt_ratio) {
      error = spec.mesh->spec.string() + " with seed " + std::to_string(seed) +
              ": [quality] min_dt_ratio = " + tu::format_number(ms.min_dt_ratio) +
              " cannot be met (element " + std::to_string(q.worst_dt_element) + " reaches " +
              tu::format_number(q.dt_ratio.min) + "; qusi mesh would refuse it too)";
    } else if (q.overlaps != 0 || !(q.coverage_error < 1e-9) || m.islands.lost != 0) {
      error = spec.mesh->spec.string() + " with seed " + std::to_string(seed) +
              ": the mesh fails " + "qusi mesh's checks (" + std::to_string(q.overlaps) +
              " overlaps, coverage error " + tu::format_number(q.coverage_error) + ", " +
              std::to_string(m.islands.lost) + " islands lost)";
    } else {
      write_atomic(file, model::format_element_file(m.file));
      return std::nullopt;
    }
  } catch (const std::exception& e) {
    error = e.what();
  }
  write_atomic(error_file, error + "\n");
  return error;
}

MemberResult run_member(const EnsembleSpec& spec, const Member& member, const fs::path& out,
                        int member_count, const MemberOptions& options) {
  const fs::path dir = member_dir(out, member.index, member_count);
  MemberResult r;
  r.index = member.index;
  r.parameters = member.parameters;
  r.seed = member.seed;
  r.rank = options.rank;
  r.output = (dir / "run.h5").lexically_relative(out).generic_string();
  r.log = (dir / "log.txt").lexically_relative(out).generic_string();
  fs::create_directories(dir);
  // A member run again starts clean: a stale run file must not pass for this run's output.
  std::error_code ec;
  if (options.overwrite) {
    fs::remove(dir / "run.h5", ec);
    fs::remove(dir / "result.json", ec);
  }
  std::ostringstream log;
  log << "member " << member.index << " of ensemble " << spec.name << " (rank " << options.rank
      << ")\n";
  for (const auto& [k, v] : member.parameters) log << "  " << k << " = " << v << "\n";
  if (member.seed) log << "  seed = " << *member.seed << "\n";
  const auto fail = [&](int status, const std::string& kind, const std::string& what) {
    r.exit_status = status;
    r.error = what;
    log << "qusi: " << kind << ": " << what << "\n";
  };
  try {
    if (member.seed && !fs::exists(mesh_file(out, *member.seed))) {
      const fs::path err = mesh_file(out, *member.seed).parent_path() / "error.txt";
      throw InputError("no element file for seed " + std::to_string(*member.seed) + ": " +
                       (fs::exists(err)
                            ? slurp(err).substr(0, slurp(err).find_last_not_of('\n') + 1)
                            : std::string("the mesh was not made")));
    }
    const std::vector<cases::CaseOverride> overrides = member_overrides(spec, member, out);
    const cases::CaseConfig config = cases::read_case_file(spec.case_file, overrides);
    RunOptions opt;
    opt.output = dir / "run.h5";
    opt.overwrite = options.overwrite;
    opt.progress = false;
    const RunSummary s = run_case(config, opt);
    log << run_summary_text(config.name, s);
    for (const std::string& w : s.warnings) log << "qusi: warning: " << w << "\n";
    r.wall_s = s.wall_s;
    r.steps = s.steps;
    r.diagnostics = s.diagnostics;
    if (s.interrupted) {
      r.interrupted = true;
      fail(kRunFault, "run stopped", "interrupted by a signal; the state at the stop is saved");
    } else if (s.checks_failed) {
      fail(kChecksFailed, "error",
           "the run's checks failed (strict): " +
               (s.stop_reason.empty() ? (s.warnings.empty() ? std::string() : s.warnings.front())
                                      : s.stop_reason));
    }
  } catch (const InputError& e) {
    fail(kBadInput, "error", e.what());
  } catch (const RunFault& e) {
    fail(kRunFault, "run stopped", e.what());
  } catch (const std::exception& e) {
    fail(kInternalError, "internal error", e.what());
  }
  // A member that never opened its run file (bad input) has no output to point at.
  if (!fs::exists(dir / "run.h5")) r.output.clear();
  log << "exit status " << r.exit_status << "\n";
  write_atomic(dir / "log.txt", log.str());
  write_atomic(dir / "result.json", result_json(r) + "\n");
  return r;
}

MemberResult not_run(const Member& member, const fs::path& out, int member_count, int rank,
                     const std::string& reason) {
  MemberResult r;
  r.index = member.index;
  r.parameters = member.parameters;
  r.seed = member.seed;
  r.rank = rank;
  r.log = (member_dir(out, member.index, member_count) / "log.txt")
              .lexically_relative(out)
              .generic_string();
  r.exit_status = kRunFault;
  r.error = reason;
  return r;
}

std::string result_json(const MemberResult& r) {
  json j;
  j["index"] = r.index;
  json p = json::object();
  for (const auto& [k, v] : r.parameters) p[k] = value_json(v);
  j["parameters"] = p;
  j["seed"] = r.seed ? json(*r.seed) : json(nullptr);
  j["output"] = r.output.empty() ? json(nullptr) : json(r.output);
  j["log"] = r.log;
  // Non-finite values (arch_formation_time_s is NaN when no arch formed) are null: JSON has no NaN.
  json d = json::object();
  for (const auto& [k, v] : r.diagnostics) d[k] = diag_value(v);
  j["diagnostics"] = d;
  j["wall_s"] = r.wall_s;
  j["steps"] = r.steps;
  j["exit_status"] = r.exit_status;
  j["error"] = r.error ? json(*r.error) : json(nullptr);
  j["rank"] = r.rank;
  return j.dump();
}

MemberResult result_from_json(std::string_view text) {
  const json j = json::parse(text);
  MemberResult r;
  r.index = j.at("index").get<int>();
  for (const auto& [k, v] : j.at("parameters").items()) {
    r.parameters.emplace_back(k, v.dump());  // a JSON value's text is its TOML text here
  }
  if (!j.at("seed").is_null()) r.seed = j.at("seed").get<std::uint64_t>();
  if (!j.at("output").is_null()) r.output = j.at("output").get<std::string>();
  r.log = j.at("log").get<std::string>();
  for (const auto& [k, v] : j.at("diagnostics").items()) {
    r.diagnostics.emplace_back(k, v.is_null() ? std::nan("") : v.get<double>());
  }
  r.wall_s = j.at("wall_s").get<double>();
  r.steps = j.at("steps").get<std::int64_t>();
  r.exit_status = j.at("exit_status").get<int>();
  if (!j.at("error").is_null()) r.error = j.at("error").get<std::string>();
  r.rank = j.at("rank").get<int>();
  return r;
}

namespace {

std::string md_cell(std::string text) {
  // A table cell is one line without column bars.
  for (char& ch : text) {
    if (ch == '\n' || ch == '\r') ch = ' ';
  }
  std::string out;
  for (const char ch : text) {
    if (ch == '|') out += '\\';
    out += ch;
  }
  return out;
}

std::string md_number(double v) {
  if (!std::isfinite(v)) return "—";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

void write_summary(const EnsembleSpec& spec, const std::vector<MemberResult>& results,
                   const fs::path& out, int ranks, double wall_s) {
  json j;
  j["format"] = "qusi-ensemble-summary";
  j["format_version"] = 1;
  j["name"] = spec.name;
  j["description"] = spec.description;
  json sj;
  sj["file"] = spec.source.generic_string();
  sj["case"] = spec.case_file.generic_string();
  sj["combine"] = spec.combine == Combine::product ? "product" : "zip";
  json set = json::object();
  for (const auto& [k, v] : spec.set) set[k] = value_json(v);
  sj["set"] = set;
  json vary = json::array();
  for (const Vary& v : spec.vary) {
    json values = json::array();
    for (const std::string& t : v.values) values.push_back(value_json(t));
    vary.push_back(json{{"key", v.key}, {"values", values}});
  }
  sj["vary"] = vary;
  sj["mesh"] = spec.mesh
                   ? json{{"spec", spec.mesh->spec.generic_string()}, {"seeds", spec.mesh->seeds}}
                   : json(nullptr);
  j["spec"] = sj;
  j["code_version"] = code_version();
  j["ranks"] = ranks;
  j["members"] = results.size();
  int failed = 0;
  for (const MemberResult& r : results) failed += r.exit_status != 0 ? 1 : 0;
  j["failed"] = failed;
  j["wall_s"] = wall_s;
  json rows = json::array();
  for (const MemberResult& r : results) rows.push_back(json::parse(result_json(r)));
  j["rows"] = rows;
  write_atomic(out / "ensemble.json", j.dump(2) + "\n");

  // The Markdown table: one column per varied key and per diagnostic (in first-seen order).
  std::vector<std::string> diag_names;
  for (const MemberResult& r : results) {
    for (const auto& [k, v] : r.diagnostics) {
      if (std::find(diag_names.begin(), diag_names.end(), k) == diag_names.end())
        diag_names.push_back(k);
    }
  }
  std::ostringstream md;
  md << "# Ensemble " << spec.name << "\n\n";
  if (!spec.description.empty()) md << spec.description << "\n\n";
  md << "- spec: `" << spec.source.generic_string() << "`; case: `"
     << spec.case_file.generic_string()
     << "`; combine: " << (spec.combine == Combine::product ? "product" : "zip") << "\n"
     << "- members: " << results.size() << ", failed: " << failed << ", ranks: " << ranks
     << ", wall time: " << md_number(wall_s) << " s\n"
     << "- code version: " << code_version() << "\n\n";
  md << "| member | seed |";
  for (const Vary& v : spec.vary) md << " " << md_cell(v.key) << " |";
  md << " exit | steps | wall (s) |";
  for (const std::string& d : diag_names) md << " " << md_cell(d) << " |";
  md << " rank | output | error |\n|---:|---:|";
  for (std::size_t i = 0; i < spec.vary.size(); ++i) md << "---:|";
  md << "---:|---:|---:|";
  for (std::size_t i = 0; i < diag_names.size(); ++i) md << "---:|";
  md << "---:|---|---|\n";
  for (const MemberResult& r : results) {
    md << "| " << r.index << " | " << (r.seed ? std::to_string(*r.seed) : "—") << " |";
    for (const Vary& v : spec.vary) {
      std::string value = "—";
      for (const auto& [k, t] : r.parameters) {
        if (k == v.key) value = t;
      }
      md << " " << md_cell(value) << " |";
    }
    md << " " << r.exit_status << " | " << r.steps << " | " << md_number(r.wall_s) << " |";
    for (const std::string& d : diag_names) {
      std::string value = "—";
      for (const auto& [k, v] : r.diagnostics) {
        if (k == d) value = md_number(v);
      }
      md << " " << value << " |";
    }
    md << " " << r.rank << " | " << (r.output.empty() ? "—" : "`" + md_cell(r.output) + "`")
       << " | " << (r.error ? md_cell(*r.error) : std::string()) << " |\n";
  }
  if (diag_names.empty()) md << "\nNo member has diagnostics (the case defines none).\n";
  write_atomic(out / "ensemble.md", md.str());
}

std::string member_table(const EnsembleSpec& spec, const std::vector<Member>& members) {
  std::ostringstream t;
  t << "ensemble " << spec.name << ": " << members.size() << " members ("
    << (spec.combine == Combine::product ? "product" : "zip") << " of " << spec.vary.size()
    << " [[vary]] list(s)";
  if (spec.mesh) t << " x " << spec.mesh->seeds.size() << " seed(s)";
  t << "), case " << spec.case_file.string() << "\n";
  t << "member  seed";
  for (const Vary& v : spec.vary) t << "  " << v.key;
  t << "  output\n";
  for (const Member& m : members) {
    t << std::setw(6) << m.index << "  " << std::setw(4)
      << (m.seed ? std::to_string(*m.seed) : "-");
    for (const auto& [k, v] : m.parameters) t << "  " << v;
    t << "  "
      << member_dir(fs::path("DIR"), m.index, static_cast<int>(members.size())).generic_string()
      << "/run.h5\n";
  }
  return t.str();
}

}  // namespace qusi::app::ensemble
