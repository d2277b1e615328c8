#include "core/model/element_file.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

#include "core/geom/gnomonic.hpp"
#include "core/geom/polygon.hpp"
#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/errors.hpp"
#include "core/model/limits.hpp"
#include "core/model/toml_util.hpp"

namespace qusi::model {
namespace {

constexpr std::string_view kFormatName = "qusi-elements";

constexpr std::array<std::string_view, 4> kTopKeys = {"format", "version", "defaults", "element"};
constexpr std::array<std::string_view, 4> kMaterialKeys = {"thickness_m", "density_kg_m3",
                                                           "youngs_modulus_Pa", "shear_modulus_Pa"};
constexpr std::array<std::string_view, 10> kElementKeys = {
    "kind", "group",       "vertices_lonlat_deg", "velocity_en_m_s",   "spin_rad_s",
    "bond", "thickness_m", "density_kg_m3",       "youngs_modulus_Pa", "shear_modulus_Pa"};
constexpr std::array<std::string_view, 3> kKindNames = {"ice", "coast", "control"};

constexpr std::string_view kAllowedPositive = "a finite number > 0";
constexpr std::string_view kAllowedVertices =
    "an array of 3 to 16 [lon_deg, lat_deg] pairs, lon in [-180, 360], lat in [-90, 90], "
    "distinct, counter-clockwise seen from above, strictly convex, within 60 degrees of the "
    "element's centre";

// Suggestions and lists for messages come from the shared TOML helpers.
template <std::size_t N>
std::string_view nearest_key(std::string_view key, const std::array<std::string_view, N>& keys) {
  return toml_util::nearest(key, keys);
}

template <std::size_t N>
std::string join(const std::array<std::string_view, N>& keys) {
  return toml_util::join(keys);
}

template <std::size_t N>
bool contains(const std::array<std::string_view, N>& keys, std::string_view key) {
  return std::find(keys.begin(), keys.end(), key) != keys.end();
}

// Shortest round-trip decimal form of a double (std::to_chars), made a TOML float where it would
// otherwise read as an integer ("1" -> "1.0"). Non-finite values never reach here (validated).
std::string format_number(double v) {
  std::array<char, 64> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  std::string s(buf.data(), res.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

// Where a problem is, for messages: "FILE:LINE: element I (line L): 'FIELD': ...".
struct Where {
  std::string_view file;
  int line = 0;            ///< line of the offending value (0: unknown)
  int element = -1;        ///< element index, -1 outside [[element]]
  int element_line = 0;    ///< line of the element's [[element]] header
  std::string_view table;  ///< "[defaults]" or empty
};

[[noreturn]] void fail(const Where& w, std::string_view field, std::string_view problem,
                       std::string_view allowed) {
  std::ostringstream m;
  m << w.file;
  if (w.line > 0) m << ':' << w.line;
  m << ": ";
  if (w.element >= 0) {
    m << "element " << w.element;
    if (w.element_line > 0) m << " (line " << w.element_line << ')';
    m << ": ";
  } else if (!w.table.empty()) {
    m << w.table << ": ";
  }
  if (!field.empty()) m << "field '" << field << "': ";
  m << problem;
  if (!allowed.empty()) m << "; allowed: " << allowed;
  throw InputError(m.str());
}

Where at(Where w, const toml::node& n) {
  w.line = static_cast<int>(n.source().begin.line);
  return w;
}

using toml_util::type_name;

// ---- value checks shared by reader (with field lines) and validate_element_file ----------------

std::optional<std::string> positive_problem(double v) {
  if (!std::isfinite(v)) return std::string("is ") + format_number(v) + " (not finite)";
  if (v <= 0.0) return "is " + format_number(v) + " (not > 0)";
  return std::nullopt;
}

std::optional<std::string> finite_problem(double v) {
  if (!std::isfinite(v)) return std::string("is ") + format_number(v) + " (not finite)";
  return std::nullopt;
}

// The element's outline on its own gnomonic plane, checked with geom::check_convex_polygon. The
// centre is the normalised mean of the vertex unit vectors (make_element's starting point): close
// enough to the final centroid for convexity and orientation, which the projection preserves for
// every tangent point in the element's hemisphere.
struct OutlineProblem {
  std::string text;
  int vertex = -1;  ///< the vertex the problem is at, if one
};

std::optional<OutlineProblem> outline_problem(const std::vector<LonLatDeg>& vertices) {
  const int n = static_cast<int>(vertices.size());
  for (int k = 0; k < n; ++k) {
    const LonLatDeg& v = vertices[k];
    if (!std::isfinite(v.lon_deg) || !std::isfinite(v.lat_deg)) {
      return OutlineProblem{"vertex " + std::to_string(k) + " is [" + format_number(v.lon_deg) +
                                ", " + format_number(v.lat_deg) + "] (not finite)",
                            k};
    }
    if (v.lon_deg < -180.0 || v.lon_deg > 360.0) {
      return OutlineProblem{"vertex " + std::to_string(k) + " has lon " + format_number(v.lon_deg) +
                                " (outside [-180, 360])",
                            k};
    }
    if (v.lat_deg < -90.0 || v.lat_deg > 90.0) {
      return OutlineProblem{"vertex " + std::to_string(k) + " has lat " + format_number(v.lat_deg) +
                                " (outside [-90, 90])",
                            k};
    }
  }
  if (n < 3) return OutlineProblem{"has " + std::to_string(n) + " vertices (fewer than 3)"};
  if (n > geom::kMaxElementVertices) {
    return OutlineProblem{"has " + std::to_string(n) + " vertices (more than " +
                          std::to_string(geom::kMaxElementVertices) + ")"};
  }
  std::vector<Vec3> units(vertices.size());
  Vec3 sum = Vec3::Zero();
  for (int k = 0; k < n; ++k) {
    units[k] = geom::unit_from_lonlat(
        {geom::deg_to_rad(vertices[k].lon_deg), geom::deg_to_rad(vertices[k].lat_deg)});
    sum += units[k];
  }
  // A sum this short means the vertices surround the sphere's centre: no hemisphere holds them.
  if (sum.norm() < 1e-9 * n) return OutlineProblem{"vertices do not lie in one hemisphere"};
  const Quat inv = geom::initial_attitude(sum).conjugate();
  const double min_z = std::cos(geom::deg_to_rad(ElementFileLimits::kMaxVertexAngle_deg));
  std::vector<Vec2> plane(vertices.size());
  for (int k = 0; k < n; ++k) {
    const Vec3 local = inv * units[k];
    if (local.z() < min_z) {
      const double angle_deg = geom::rad_to_deg(geom::central_angle(local, Vec3::UnitZ()));
      return OutlineProblem{"vertex " + std::to_string(k) + " is " + format_number(angle_deg) +
                                " degrees from the element's centre (more than " +
                                format_number(ElementFileLimits::kMaxVertexAngle_deg) + ")",
                            k};
    }
    // Unit radius: check_convex_polygon's tolerances are relative to the polygon's size.
    plane[k] = geom::gnomonic_forward(local, 1.0);
  }
  const geom::PolygonCheck check = geom::check_convex_polygon(plane);
  if (check.ok()) return std::nullopt;
  OutlineProblem problem{"polygon fault: " + std::string(geom::to_string(check.fault)),
                         check.vertex};
  if (check.fault == geom::PolygonFault::duplicate_vertex) {
    problem.text += " (vertices " + std::to_string(check.vertex) + " and " +
                    std::to_string(check.other) + " coincide)";
    problem.vertex = check.other;
  } else if (check.fault == geom::PolygonFault::self_intersecting) {
    problem.text += " (sides " + std::to_string(check.vertex) + " and " +
                    std::to_string(check.other) + " cross)";
  } else if (check.vertex >= 0) {
    problem.text += " at vertex " + std::to_string(check.vertex);
  }
  return problem;
}

// ---- typed accessors with messages -------------------------------------------------------------

double get_number(const toml::node& n, const Where& w, std::string_view field,
                  std::string_view allowed) {
  if (const auto* f = n.as_floating_point()) return f->get();
  if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
  fail(at(w, n), field, std::string("is ") + std::string(type_name(n)) + ", expected a number",
       allowed);
}

double get_positive(const toml::node& n, const Where& w, std::string_view field) {
  const double v = get_number(n, w, field, kAllowedPositive);
  if (auto p = positive_problem(v)) fail(at(w, n), field, *p, kAllowedPositive);
  return v;
}

void read_material_key(Material& m, std::string_view key, const toml::node& n, const Where& w) {
  const double v = get_positive(n, w, key);
  if (key == "thickness_m") {
    m.thickness_m = v;
  } else if (key == "density_kg_m3") {
    m.density_kg_m3 = v;
  } else if (key == "youngs_modulus_Pa") {
    m.youngs_modulus_Pa = v;
  } else {
    m.shear_modulus_Pa = v;
  }
}

template <std::size_t N>
void check_keys(const toml::table& t, const std::array<std::string_view, N>& keys, const Where& w) {
  for (auto&& [k, v] : t) {
    if (!contains(keys, k.str())) {
      Where wk = w;
      wk.line = static_cast<int>(k.source().begin.line);
      fail(wk, k.str(),
           "unknown key; did you mean '" + std::string(nearest_key(k.str(), keys)) + "'?",
           "one of " + join(keys));
    }
  }
}

Vec2 get_pair(const toml::node& n, const Where& w, std::string_view field, std::string_view what,
              std::string_view allowed) {
  const toml::array* a = n.as_array();
  if (a == nullptr) {
    fail(at(w, n), field, std::string(what) + " is " + std::string(type_name(n)), allowed);
  }
  if (a->size() != 2) {
    fail(at(w, n), field,
         std::string(what) + " has " + std::to_string(a->size()) + " entries, expected 2", allowed);
  }
  Vec2 out;
  for (std::size_t c = 0; c < 2; ++c) {
    const toml::node& e = *a->get(c);
    if (e.as_floating_point() == nullptr && e.as_integer() == nullptr) {
      fail(at(w, e), field,
           std::string(what) + " entry " + std::to_string(c) + " is " + std::string(type_name(e)),
           allowed);
    }
    out[static_cast<Eigen::Index>(c)] = get_number(e, w, field, allowed);
  }
  return out;
}

ElementRecord read_element(const toml::table& t, const Material& defaults, const Where& w) {
  check_keys(t, kElementKeys, w);
  ElementRecord r;
  r.line = w.element_line;
  r.material = defaults;

  const toml::node* kind = t.get("kind");
  if (kind == nullptr) fail(w, "kind", "missing", "one of " + join(kKindNames));
  const auto* kind_s = kind->as_string();
  if (kind_s == nullptr) {
    fail(at(w, *kind), "kind", "is " + std::string(type_name(*kind)) + ", expected a string",
         "one of " + join(kKindNames));
  }
  const std::string& ks = kind_s->get();
  if (ks == "ice") {
    r.kind = ElementKind::ice;
  } else if (ks == "coast") {
    r.kind = ElementKind::coast;
  } else if (ks == "control") {
    r.kind = ElementKind::control;
  } else {
    fail(at(w, *kind), "kind",
         "'" + ks + "' is not a kind; did you mean '" + std::string(nearest_key(ks, kKindNames)) +
             "'?",
         "one of " + join(kKindNames));
  }

  if (const toml::node* g = t.get("group")) {
    constexpr std::string_view allowed = "an integer >= 0";
    const auto* gi = g->as_integer();
    if (gi == nullptr) {
      fail(at(w, *g), "group", "is " + std::string(type_name(*g)) + ", expected an integer",
           allowed);
    }
    const std::int64_t v = gi->get();
    if (v < 0 || v > std::numeric_limits<int>::max()) {
      fail(at(w, *g), "group", "is " + std::to_string(v), allowed);
    }
    r.group = static_cast<int>(v);
  }

  const toml::node* verts = t.get("vertices_lonlat_deg");
  if (verts == nullptr) fail(w, "vertices_lonlat_deg", "missing", kAllowedVertices);
  const toml::array* va = verts->as_array();
  if (va == nullptr) {
    fail(at(w, *verts), "vertices_lonlat_deg",
         "is " + std::string(type_name(*verts)) + ", expected an array", kAllowedVertices);
  }
  r.vertices.reserve(va->size());
  for (std::size_t k = 0; k < va->size(); ++k) {
    const Vec2 ll = get_pair(*va->get(k), w, "vertices_lonlat_deg", "vertex " + std::to_string(k),
                             kAllowedVertices);
    r.vertices.push_back({ll.x(), ll.y()});
  }
  if (auto p = outline_problem(r.vertices)) {
    const toml::node& where =
        p->vertex >= 0 ? *va->get(static_cast<std::size_t>(p->vertex)) : *verts;
    fail(at(w, where), "vertices_lonlat_deg", p->text, kAllowedVertices);
  }

  if (const toml::node* v = t.get("velocity_en_m_s")) {
    constexpr std::string_view allowed = "[east, north] in m/s, finite numbers";
    r.velocity_en_m_s = get_pair(*v, w, "velocity_en_m_s", "velocity", allowed);
    for (int c = 0; c < 2; ++c) {
      if (auto p = finite_problem(r.velocity_en_m_s[c])) {
        fail(at(w, *v), "velocity_en_m_s", "component " + std::to_string(c) + " " + *p, allowed);
      }
    }
  }

  if (const toml::node* s = t.get("spin_rad_s")) {
    constexpr std::string_view allowed = "a finite number (rad/s, counter-clockwise from above)";
    r.spin_rad_s = get_number(*s, w, "spin_rad_s", allowed);
    if (auto p = finite_problem(r.spin_rad_s)) fail(at(w, *s), "spin_rad_s", *p, allowed);
  }

  if (const toml::node* b = t.get("bond")) {
    const auto* bb = b->as_boolean();
    if (bb == nullptr) {
      fail(at(w, *b), "bond", "is " + std::string(type_name(*b)) + ", expected a boolean",
           "true or false");
    }
    r.bond = bb->get();
  }

  for (std::string_view key : kMaterialKeys) {
    if (const toml::node* m = t.get(key)) read_material_key(r.material, key, *m, w);
  }
  return r;
}

// For a syntax error: which [[element]] the error line falls in, and the last key assigned at or
// before it, so that a truncated or mistyped file still names its element and field. Only lines
// that are exactly a table header count as headers (a multi-line array's rows also start with '[').
std::string syntax_error_context(std::string_view text, int error_line) {
  enum class Table { top, defaults, element };
  Table table = Table::top;
  int element = -1;
  int element_line = 0;
  std::string key;
  std::size_t pos = 0;
  for (int line = 1; line <= error_line && pos <= text.size(); ++line) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    std::string_view l = text.substr(pos, end - pos);
    pos = end + 1;
    const std::size_t first = l.find_first_not_of(" \t");
    if (first == std::string_view::npos) continue;
    l.remove_prefix(first);
    const std::size_t last = l.find_last_not_of(" \t\r");
    l = l.substr(0, last + 1);
    if (l == "[[element]]") {
      table = Table::element;
      ++element;
      element_line = line;
      key.clear();
    } else if (l == "[defaults]") {
      table = Table::defaults;
      key.clear();
    } else {
      const std::size_t eq = l.find('=');
      if (eq == std::string_view::npos) continue;
      std::string_view k = l.substr(0, eq);
      k = k.substr(0, k.find_last_not_of(" \t") + 1);
      const bool bare = !k.empty() && std::all_of(k.begin(), k.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-';
      });
      if (bare) key = std::string(k);
    }
  }
  std::string out;
  if (table == Table::element) {
    out = "element " + std::to_string(element) + " (line " + std::to_string(element_line) + ")";
  } else if (table == Table::defaults) {
    out = "[defaults]";
  }
  if (!key.empty()) out += (out.empty() ? "" : ", ") + std::string("field '") + key + "'";
  return out.empty() ? out : " in " + out;
}

}  // namespace

ElementFile parse_element_file(std::string_view text, std::string_view source_name) {
  ElementFile file;
  file.source = std::string(source_name);
  const Where top{file.source, 0, -1, 0, {}};

  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    const int line = static_cast<int>(e.source().begin.line);
    std::ostringstream m;
    m << file.source << ':' << line << ':' << e.source().begin.column
      << ": TOML syntax error: " << e.description() << syntax_error_context(text, line)
      << "; allowed: a complete TOML document (docs/element-format.md)";
    throw InputError(m.str());
  }
  if (root.empty()) {
    fail(top, "", "empty element file",
         "format = \"qusi-elements\", version = 1 and at least one [[element]] table");
  }
  check_keys(root, kTopKeys, top);

  const std::string format_allowed = "\"" + std::string(kFormatName) + "\"";
  const toml::node* fmt = root.get("format");
  if (fmt == nullptr) fail(top, "format", "missing", format_allowed);
  if (fmt->as_string() == nullptr || fmt->as_string()->get() != kFormatName) {
    fail(at(top, *fmt), "format",
         fmt->as_string() ? "is \"" + fmt->as_string()->get() + "\""
                          : "is " + std::string(type_name(*fmt)),
         format_allowed);
  }
  const toml::node* ver = root.get("version");
  if (ver == nullptr) fail(top, "version", "missing", std::to_string(ElementFile::kVersion));
  if (ver->as_integer() == nullptr || ver->as_integer()->get() != ElementFile::kVersion) {
    fail(at(top, *ver), "version",
         ver->as_integer() ? "is " + std::to_string(ver->as_integer()->get())
                           : "is " + std::string(type_name(*ver)),
         std::to_string(ElementFile::kVersion));
  }

  if (const toml::node* d = root.get("defaults")) {
    const toml::table* dt = d->as_table();
    if (dt == nullptr) {
      fail(at(top, *d), "defaults", "is " + std::string(type_name(*d)) + ", expected a table",
           "a [defaults] table with " + join(kMaterialKeys));
    }
    Where wd = top;
    wd.table = "[defaults]";
    wd.line = static_cast<int>(dt->source().begin.line);
    check_keys(*dt, kMaterialKeys, wd);
    for (std::string_view key : kMaterialKeys) {
      if (const toml::node* m = dt->get(key)) read_material_key(file.defaults, key, *m, wd);
    }
  }

  const toml::node* el = root.get("element");
  constexpr std::string_view element_allowed = "one or more [[element]] tables";
  if (el == nullptr) fail(top, "element", "no [[element]] tables", element_allowed);
  const toml::array* ea = el->as_array();
  if (ea == nullptr || !ea->is_array_of_tables()) {
    fail(at(top, *el), "element", "is " + std::string(type_name(*el)) + ", not [[element]] tables",
         element_allowed);
  }
  if (ea->size() > static_cast<std::size_t>(kMaxElements)) {
    fail(at(top, *el), "element", std::to_string(ea->size()) + " [[element]] tables",
         "at most " + std::to_string(kMaxElements) + " elements (core/model/limits.hpp)");
  }
  file.records.reserve(ea->size());
  for (std::size_t i = 0; i < ea->size(); ++i) {
    const toml::table& t = *ea->get(i)->as_table();
    Where w = top;
    w.element = static_cast<int>(i);
    w.element_line = static_cast<int>(t.source().begin.line);
    w.line = w.element_line;
    file.records.push_back(read_element(t, file.defaults, w));
  }
  return file;
}

ElementFile read_element_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError(path.string() + ": cannot open element file; allowed: a readable TOML file");
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_element_file(ss.str(), path.string());
}

void validate_element_file(const ElementFile& file) {
  Where wd{file.source, 0, -1, 0, "[defaults]"};
  const std::array<double, 4> defaults = {file.defaults.thickness_m, file.defaults.density_kg_m3,
                                          file.defaults.youngs_modulus_Pa,
                                          file.defaults.shear_modulus_Pa};
  for (std::size_t k = 0; k < kMaterialKeys.size(); ++k) {
    if (auto p = positive_problem(defaults[k])) fail(wd, kMaterialKeys[k], *p, kAllowedPositive);
  }
  if (file.records.empty()) {
    fail({file.source, 0, -1, 0, {}}, "element", "no elements", "one or more elements");
  }
  for (std::size_t i = 0; i < file.records.size(); ++i) {
    const ElementRecord& r = file.records[i];
    const Where w{file.source, r.line, static_cast<int>(i), r.line, {}};
    if (r.group < 0) fail(w, "group", "is " + std::to_string(r.group), "an integer >= 0");
    if (auto p = outline_problem(r.vertices)) {
      fail(w, "vertices_lonlat_deg", p->text, kAllowedVertices);
    }
    for (int c = 0; c < 2; ++c) {
      if (auto p = finite_problem(r.velocity_en_m_s[c])) {
        fail(w, "velocity_en_m_s", "component " + std::to_string(c) + " " + *p, "finite numbers");
      }
    }
    if (auto p = finite_problem(r.spin_rad_s)) fail(w, "spin_rad_s", *p, "a finite number");
    const std::array<double, 4> m = {r.material.thickness_m, r.material.density_kg_m3,
                                     r.material.youngs_modulus_Pa, r.material.shear_modulus_Pa};
    for (std::size_t k = 0; k < kMaterialKeys.size(); ++k) {
      if (auto p = positive_problem(m[k])) fail(w, kMaterialKeys[k], *p, kAllowedPositive);
    }
  }
}

std::string format_element_file(const ElementFile& file) {
  validate_element_file(file);
  std::string out;
  out += "# QuSI-DEM element file (docs/element-format.md)\n";
  out += "format = \"";
  out += kFormatName;
  out += "\"\nversion = " + std::to_string(ElementFile::kVersion) + "\n\n[defaults]\n";
  const Material& d = file.defaults;
  const std::array<double, 4> dv = {d.thickness_m, d.density_kg_m3, d.youngs_modulus_Pa,
                                    d.shear_modulus_Pa};
  for (std::size_t k = 0; k < kMaterialKeys.size(); ++k) {
    out += std::string(kMaterialKeys[k]) + " = " + format_number(dv[k]) + "\n";
  }
  for (const ElementRecord& r : file.records) {
    out += "\n[[element]]\nkind = \"";
    out += to_string(r.kind);
    out += "\"\n";
    if (r.group != 0) out += "group = " + std::to_string(r.group) + "\n";
    out += "vertices_lonlat_deg = [";
    for (std::size_t k = 0; k < r.vertices.size(); ++k) {
      if (k > 0) out += ", ";
      out += "[" + format_number(r.vertices[k].lon_deg) + ", " +
             format_number(r.vertices[k].lat_deg) + "]";
    }
    out += "]\n";
    if (r.velocity_en_m_s.x() != 0.0 || r.velocity_en_m_s.y() != 0.0) {
      out += "velocity_en_m_s = [" + format_number(r.velocity_en_m_s.x()) + ", " +
             format_number(r.velocity_en_m_s.y()) + "]\n";
    }
    if (r.spin_rad_s != 0.0) out += "spin_rad_s = " + format_number(r.spin_rad_s) + "\n";
    if (!r.bond) out += "bond = false\n";
    const std::array<double, 4> mv = {r.material.thickness_m, r.material.density_kg_m3,
                                      r.material.youngs_modulus_Pa, r.material.shear_modulus_Pa};
    for (std::size_t k = 0; k < kMaterialKeys.size(); ++k) {
      if (mv[k] != dv[k])
        out += std::string(kMaterialKeys[k]) + " = " + format_number(mv[k]) + "\n";
    }
  }
  return out;
}

void write_element_file(const std::filesystem::path& path, const ElementFile& file) {
  const std::string text = format_element_file(file);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    throw InputError(path.string() + ": cannot open for writing; allowed: a writable path");
  }
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) throw InputError(path.string() + ": write failed; allowed: a writable path");
}

std::vector<Vec3> vertex_units(const ElementRecord& record) {
  std::vector<Vec3> units;
  units.reserve(record.vertices.size());
  for (const LonLatDeg& v : record.vertices) {
    units.push_back(
        geom::unit_from_lonlat({geom::deg_to_rad(v.lon_deg), geom::deg_to_rad(v.lat_deg)}));
  }
  return units;
}

std::vector<Element> make_elements(const ElementFile& file, double radius_m) {
  std::vector<Element> elements;
  elements.reserve(file.records.size());
  for (const ElementRecord& r : file.records) {
    const std::vector<Vec3> units = vertex_units(r);
    Element e = make_element(units, radius_m, r.kind, r.group, r.material);
    e.omega0_rad_s = omega_from_velocity(e.attitude0, r.velocity_en_m_s, r.spin_rad_s, radius_m);
    elements.push_back(std::move(e));
  }
  return elements;
}

std::vector<std::uint8_t> bond_flags(const ElementFile& file) {
  std::vector<std::uint8_t> flags(file.records.size());
  for (std::size_t i = 0; i < file.records.size(); ++i) flags[i] = file.records[i].bond ? 1 : 0;
  return flags;
}

}  // namespace qusi::model
