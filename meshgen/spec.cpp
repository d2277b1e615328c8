#include "meshgen/spec.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/model/errors.hpp"
#include "core/model/toml_util.hpp"

namespace qusi::meshgen {

namespace tu = model::toml_util;

namespace {

constexpr std::string_view kFormat = "qusi-mesh-spec";
constexpr std::string_view kTopKeys[] = {"format", "version",  "domain",   "projection",
                                         "size",   "elements", "boundary", "material",
                                         "sphere", "quality"};
constexpr std::string_view kDomainKeys[] = {
    "kind",        "outer_lonlat_deg", "islands_lonlat_deg",  "lon_min_deg", "lon_max_deg",
    "lat_min_deg", "lat_max_deg",      "min_island_area_km2", "resolution",  "gshhg_dir"};
constexpr std::string_view kDomainKinds[] = {"polygon", "gshhg"};
constexpr std::string_view kProjectionKeys[] = {"kind", "centre_lonlat_deg"};
constexpr std::string_view kProjectionKinds[] = {"laea", "stere", "gnom"};
constexpr std::string_view kSizeKeys[] = {"spacing_km", "refine"};
constexpr std::string_view kRefineKeys[] = {"kind", "lonlat_deg", "spacing_km", "growth"};
constexpr std::string_view kRefineKinds[] = {"point", "line", "polygon"};
constexpr std::string_view kElementKeys[] = {
    "perturbation",      "seed", "smoothing_iterations", "min_area_fraction", "max_aspect_ratio",
    "simplify_fraction", "group"};
constexpr std::string_view kBoundaryKeys[] = {"bonded", "open", "free_slip", "depth_factor"};
constexpr std::string_view kMaterialKeys[] = {"thickness_m", "density_kg_m3", "youngs_modulus_Pa",
                                              "shear_modulus_Pa"};
constexpr std::string_view kSphereKeys[] = {"radius_m"};
constexpr std::string_view kQualityKeys[] = {"min_dt_ratio"};
constexpr std::string_view kBoxEdgeNames[] = {"south", "east", "north", "west"};
// Spacings (km), both bounds included (docs/meshgen.md "Ranges"): 1 m to 10,000 km.
constexpr double kMinSpacing_km = 1e-3, kMaxSpacing_km = 1e4;

struct Reader {
  const MeshSpec& spec;

  tu::Site site(std::string_view table, std::string_view key, const toml::node* n) const {
    tu::Site s{spec.source, table, key, 0};
    return n ? tu::at(s, *n) : s;
  }

  const toml::table* table(const toml::table& root, std::string_view name,
                           std::span<const std::string_view> keys, bool required) const {
    const toml::node* n = root.get(name);
    const std::string tname = "[" + std::string(name) + "]";
    if (n == nullptr) {
      if (required) tu::fail(site("", name, nullptr), "missing", "a " + tname + " table");
      return nullptr;
    }
    const toml::table& t = tu::read_table(*n, site("", name, n), "a " + tname + " table");
    tu::check_keys(t, keys, site(tname, "", n));
    return &t;
  }

  double number(const toml::table& t, std::string_view table, std::string_view key, double lo,
                double hi, bool required, double fallback, bool open_lo = false) const {
    const toml::node* n = t.get(key);
    std::ostringstream allowed;
    allowed << "a number in " << (open_lo ? "(" : "[") << tu::format_number(lo) << ", "
            << tu::format_number(hi) << "]";
    if (n == nullptr) {
      if (required) tu::fail(site(table, key, nullptr), "missing", allowed.str());
      return fallback;
    }
    const tu::Site s = site(table, key, n);
    const double v = tu::read_number(*n, s, allowed.str());
    if (v < lo || v > hi || (open_lo && v == lo)) {
      tu::fail(s, "is " + tu::format_number(v), allowed.str());
    }
    return v;
  }

  LonLatDeg point(const toml::node& n, const tu::Site& s) const {
    constexpr std::string_view allowed =
        "a [lon_deg, lat_deg] pair with lon in [-180, 360] and lat in [-90, 90]";
    const toml::array* a = n.as_array();
    if (a == nullptr || a->size() != 2) tu::fail(tu::at(s, n), "not a [lon, lat] pair", allowed);
    const double lon = tu::read_number(*a->get(0), tu::at(s, n), allowed);
    const double lat = tu::read_number(*a->get(1), tu::at(s, n), allowed);
    if (lon < -180.0 || lon > 360.0 || lat < -90.0 || lat > 90.0) {
      tu::fail(tu::at(s, n), "is [" + tu::format_number(lon) + ", " + tu::format_number(lat) + "]",
               allowed);
    }
    return {lon, lat};
  }

  std::vector<LonLatDeg> points(const toml::node& n, const tu::Site& s, std::size_t min_count,
                                std::string_view allowed) const {
    const toml::array* a = n.as_array();
    if (a == nullptr) tu::fail(tu::at(s, n), "is " + std::string(tu::type_name(n)), allowed);
    std::vector<LonLatDeg> out;
    for (const toml::node& p : *a) out.push_back(point(p, s));
    if (out.size() < min_count) {
      tu::fail(tu::at(s, n), "has " + std::to_string(out.size()) + " point(s)", allowed);
    }
    return out;
  }

  /// A closed ring: at least 4 points, the last equal to the first; returned without the repeat.
  std::vector<LonLatDeg> ring(const toml::node& n, const tu::Site& s) const {
    constexpr std::string_view allowed =
        "a closed ring: at least 4 [lon_deg, lat_deg] pairs, the last repeating the first";
    std::vector<LonLatDeg> r = points(n, s, 4, allowed);
    if (!(r.front() == r.back())) {
      tu::fail(tu::at(s, n),
               "ring is open: the last vertex [" + tu::format_number(r.back().lon_deg) + ", " +
                   tu::format_number(r.back().lat_deg) + "] does not repeat the first [" +
                   tu::format_number(r.front().lon_deg) + ", " +
                   tu::format_number(r.front().lat_deg) + "]",
               allowed);
    }
    r.pop_back();
    return r;
  }
};

/// The smallest box side accepted (deg; about 1.1 m, the smallest spacing): GSHHG edges are
/// moved inwards by 1e-7 deg, which needs a box much wider than 2e-7 deg.
constexpr double kMinBoxSide_deg = 1e-5;

/// A gshhg box: lat_min < lat_max, and lon_min eastwards to lon_max (across the antimeridian
/// when lon_max < lon_min) more than 0 and at most 180 deg; lon_max_deg is made lon_min + width.
void check_box(MeshSpec& spec, const toml::table& dom, const Reader& rd) {
  const std::string lat_allowed = "lat_max_deg above lat_min_deg by at least " +
                                  tu::format_number(kMinBoxSide_deg) + " deg, both in [-90, 90]";
  const tu::Site lat_site = rd.site("[domain]", "lat_max_deg", dom.get("lat_max_deg"));
  const std::string lat_min = tu::format_number(spec.lat_min_deg);
  if (spec.lat_max_deg == spec.lat_min_deg) {
    tu::fail(lat_site, "equals lat_min_deg (" + lat_min + "): the box has no height (it is empty)",
             lat_allowed);
  }
  if (spec.lat_max_deg < spec.lat_min_deg) {
    tu::fail(lat_site,
             "is " + tu::format_number(spec.lat_max_deg) + ", south of lat_min_deg (" + lat_min +
                 "): the box is empty",
             lat_allowed);
  }
  if (spec.lat_max_deg - spec.lat_min_deg < kMinBoxSide_deg) {
    tu::fail(lat_site,
             "gives a box " + tu::format_number(spec.lat_max_deg - spec.lat_min_deg) + " deg high",
             lat_allowed);
  }
  // A box whose lon_max is below lon_min crosses the antimeridian eastwards.
  const std::string lon_allowed =
      "a box from lon_min_deg eastwards to lon_max_deg, at least " +
      tu::format_number(kMinBoxSide_deg) +
      " and at most 180 deg wide (lon_max_deg < lon_min_deg crosses the antimeridian); a full "
      "circle of longitude is not a box";
  const tu::Site lon_site = rd.site("[domain]", "lon_max_deg", dom.get("lon_max_deg"));
  const double diff = spec.lon_max_deg - spec.lon_min_deg;
  const std::string lon_max = tu::format_number(spec.lon_max_deg);
  if (diff == 0.0) {
    tu::fail(lon_site, "is " + lon_max + ", equal to lon_min_deg: the box has no width",
             lon_allowed);
  }
  if (std::fmod(diff, 360.0) == 0.0) {
    tu::fail(lon_site,
             "is " + lon_max + ", the same meridian as lon_min_deg (" +
                 tu::format_number(spec.lon_min_deg) +
                 "): that is a full circle of longitude (a band round the pole), not a box",
             lon_allowed);
  }
  double width = diff;
  while (width <= 0.0) width += 360.0;
  while (width > 360.0) width -= 360.0;
  if (width > 180.0 || width < kMinBoxSide_deg) {
    tu::fail(lon_site,
             "gives a box " + tu::format_number(width) + " deg wide (from " +
                 tu::format_number(spec.lon_min_deg) + " eastwards to " +
                 tu::format_number(spec.lon_max_deg) + ")",
             lon_allowed);
  }
  spec.lon_max_deg = spec.lon_min_deg + width;
}

}  // namespace

MeshSpec parse_mesh_spec(std::string_view text, std::string_view source_name) {
  MeshSpec spec;
  spec.source = std::string(source_name);
  const Reader rd{spec};
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream m;
    m << spec.source << ':' << e.source().begin.line << ':' << e.source().begin.column
      << ": TOML syntax error: " << e.description()
      << "; allowed: a complete TOML document (docs/meshgen.md)";
    throw InputError(m.str());
  }
  tu::check_keys(root, kTopKeys, rd.site("", "", nullptr));
  const toml::node* fmt = root.get("format");
  if (fmt == nullptr || fmt->as_string() == nullptr || fmt->as_string()->get() != kFormat) {
    tu::fail(rd.site("", "format", fmt), fmt ? "is not \"qusi-mesh-spec\"" : "missing",
             "\"qusi-mesh-spec\"");
  }
  const toml::node* ver = root.get("version");
  if (ver == nullptr || ver->as_integer() == nullptr || ver->as_integer()->get() != 1) {
    tu::fail(rd.site("", "version", ver), ver ? "is not 1" : "missing", "1");
  }

  // [domain]
  const toml::table& dom = *rd.table(root, "domain", kDomainKeys, true);
  {
    const toml::node* k = dom.get("kind");
    if (k == nullptr) tu::fail(rd.site("[domain]", "kind", nullptr), "missing", "polygon, gshhg");
    spec.domain =
        static_cast<DomainKind>(tu::read_name(*k, kDomainKinds, rd.site("[domain]", "kind", k)));
  }
  const auto forbid = [&](std::string_view key, std::string_view why) {
    if (const toml::node* n = dom.get(key)) {
      tu::fail(rd.site("[domain]", key, n), "does not apply", why);
    }
  };
  if (spec.domain == DomainKind::polygon) {
    for (std::string_view key : {"lon_min_deg", "lon_max_deg", "lat_min_deg", "lat_max_deg",
                                 "resolution", "gshhg_dir", "min_island_area_km2"}) {
      forbid(key, "with kind = \"polygon\": outer_lonlat_deg, islands_lonlat_deg");
    }
    const toml::node* o = dom.get("outer_lonlat_deg");
    if (o == nullptr) {
      tu::fail(rd.site("[domain]", "outer_lonlat_deg", nullptr), "missing",
               "a closed ring of [lon_deg, lat_deg] pairs");
    }
    spec.rings.push_back(rd.ring(*o, rd.site("[domain]", "outer_lonlat_deg", o)));
    if (const toml::node* isl = dom.get("islands_lonlat_deg")) {
      const tu::Site s = rd.site("[domain]", "islands_lonlat_deg", isl);
      const toml::array* a = isl->as_array();
      if (a == nullptr) tu::fail(s, "is " + std::string(tu::type_name(*isl)), "an array of rings");
      for (const toml::node& r : *a) spec.rings.push_back(rd.ring(r, s));
    }
  } else {
    for (std::string_view key : {"outer_lonlat_deg", "islands_lonlat_deg"}) {
      forbid(key,
             "with kind = \"gshhg\": lon_min_deg, lon_max_deg, lat_min_deg, lat_max_deg, "
             "resolution, min_island_area_km2, gshhg_dir");
    }
    spec.lon_min_deg = rd.number(dom, "[domain]", "lon_min_deg", -180.0, 360.0, true, 0.0);
    spec.lon_max_deg = rd.number(dom, "[domain]", "lon_max_deg", -180.0, 360.0, true, 0.0);
    spec.lat_min_deg = rd.number(dom, "[domain]", "lat_min_deg", -90.0, 90.0, true, 0.0);
    spec.lat_max_deg = rd.number(dom, "[domain]", "lat_max_deg", -90.0, 90.0, true, 0.0);
    check_box(spec, dom, rd);
    spec.min_island_area_km2 =
        rd.number(dom, "[domain]", "min_island_area_km2", 0.0, 1e9, false, 0.0);
    if (const toml::node* r = dom.get("resolution")) {
      constexpr std::string_view kRes[] = {"c", "l", "i", "h", "f"};
      spec.resolution = kRes[tu::read_name(*r, kRes, rd.site("[domain]", "resolution", r))][0];
    }
    if (const toml::node* g = dom.get("gshhg_dir")) {
      spec.gshhg_dir = tu::read_string(*g, rd.site("[domain]", "gshhg_dir", g), "a directory");
    }
  }

  // [projection]
  if (const toml::table* pt = rd.table(root, "projection", kProjectionKeys, false)) {
    if (const toml::node* k = pt->get("kind")) {
      spec.projection = static_cast<ProjectionKind>(
          tu::read_name(*k, kProjectionKinds, rd.site("[projection]", "kind", k)));
    }
    if (const toml::node* c = pt->get("centre_lonlat_deg")) {
      spec.centre = rd.point(*c, rd.site("[projection]", "centre_lonlat_deg", c));
      spec.has_centre = true;
    }
  }

  // [size]
  const toml::table& size = *rd.table(root, "size", kSizeKeys, true);
  spec.spacing_m =
      1e3 * rd.number(size, "[size]", "spacing_km", kMinSpacing_km, kMaxSpacing_km, true, 0.0);
  if (const toml::node* rf = size.get("refine")) {
    const toml::array* a = rf->as_array();
    if (a == nullptr || !a->is_array_of_tables()) {
      tu::fail(rd.site("[size]", "refine", rf), "is not an array of tables",
               "[[size.refine]] tables");
    }
    int k = 0;
    for (const toml::node& n : *a) {
      const std::string tname = "[[size.refine]] " + std::to_string(k++);
      const toml::table& t = *n.as_table();
      tu::check_keys(t, kRefineKeys, rd.site(tname, "", &n));
      Refinement r;
      r.line = tu::line_of(n);
      const toml::node* kind = t.get("kind");
      if (kind == nullptr) tu::fail(rd.site(tname, "kind", &n), "missing", "point, line, polygon");
      r.kind = static_cast<Refinement::Kind>(
          tu::read_name(*kind, kRefineKinds, rd.site(tname, "kind", kind)));
      const toml::node* w = t.get("lonlat_deg");
      if (w == nullptr) {
        tu::fail(rd.site(tname, "lonlat_deg", &n), "missing", "[lon_deg, lat_deg] pairs");
      }
      const tu::Site ws = rd.site(tname, "lonlat_deg", w);
      if (r.kind == Refinement::Kind::point) {
        r.where.push_back(rd.point(*w, ws));
      } else if (r.kind == Refinement::Kind::line) {
        r.where = rd.points(*w, ws, 2, "at least 2 [lon_deg, lat_deg] pairs");
      } else {
        r.where = rd.ring(*w, ws);
      }
      r.spacing_m =
          1e3 * rd.number(t, tname, "spacing_km", kMinSpacing_km, kMaxSpacing_km, true, 0.0);
      r.growth = rd.number(t, tname, "growth", 0.01, 2.0, false, 0.2);
      spec.refine.push_back(std::move(r));
    }
  }

  // [elements]
  if (const toml::table* et = rd.table(root, "elements", kElementKeys, false)) {
    spec.perturbation = rd.number(*et, "[elements]", "perturbation", 0.0, 0.35, false, 0.2);
    if (const toml::node* s = et->get("seed")) {
      const std::int64_t v =
          tu::read_integer(*s, rd.site("[elements]", "seed", s), "an integer >= 0");
      if (v < 0) tu::fail(rd.site("[elements]", "seed", s), "is negative", "an integer >= 0");
      spec.seed = static_cast<std::uint64_t>(v);
    }
    if (const toml::node* s = et->get("smoothing_iterations")) {
      const std::int64_t v = tu::read_integer(*s, rd.site("[elements]", "smoothing_iterations", s),
                                              "an integer in [0, 500]");
      if (v < 0 || v > 500) {
        tu::fail(rd.site("[elements]", "smoothing_iterations", s), "is " + std::to_string(v),
                 "an integer in [0, 500]");
      }
      spec.smoothing_iterations = static_cast<int>(v);
    }
    spec.min_area_fraction =
        rd.number(*et, "[elements]", "min_area_fraction", 0.0, 0.9, false, 0.3);
    spec.max_aspect_ratio =
        rd.number(*et, "[elements]", "max_aspect_ratio", 1.5, 100.0, false, 4.0);
    spec.simplify_fraction =
        rd.number(*et, "[elements]", "simplify_fraction", 0.0, 0.5, false, 0.05);
    if (const toml::node* g = et->get("group")) {
      const std::int64_t v =
          tu::read_integer(*g, rd.site("[elements]", "group", g), "an integer in [0, 99]");
      if (v < 0 || v > 99) {
        tu::fail(rd.site("[elements]", "group", g), "is " + std::to_string(v),
                 "an integer in [0, 99] (boundary groups start at 1)");
      }
      spec.ice_group = static_cast<int>(v);
    }
  }

  // [boundary]
  if (const toml::table* bt = rd.table(root, "boundary", kBoundaryKeys, false)) {
    if (const toml::node* b = bt->get("bonded")) {
      spec.bonded = tu::read_bool(*b, rd.site("[boundary]", "bonded", b));
    }
    spec.coast_depth_factor = rd.number(*bt, "[boundary]", "depth_factor", 0.1, 10.0, false, 1.0);
    const auto groups = [&](std::string_view key, std::vector<int>& out) {
      const toml::node* n = bt->get(key);
      if (n == nullptr) return;
      const tu::Site s = rd.site("[boundary]", key, n);
      const std::string allowed =
          spec.domain == DomainKind::gshhg
              ? "an array of group numbers in [1, 100000000] (1 south, 2 east, 3 north, 4 west "
                "box edges; 100 + GSHHS id for shorelines) or the names south, east, north, west"
              : "an array of group numbers in [1, 100000000] (1 + side number of the domain "
                "polygon)";
      const toml::array* a = n->as_array();
      if (a == nullptr) tu::fail(s, "is " + std::string(tu::type_name(*n)), allowed);
      for (const toml::node& g : *a) {
        if (g.is_string() && spec.domain == DomainKind::gshhg) {
          out.push_back(1 + static_cast<int>(tu::read_name(g, kBoxEdgeNames, tu::at(s, g))));
        } else {
          const std::int64_t v = tu::read_integer(g, tu::at(s, g), allowed);
          if (v < 1 || v > 100000000) tu::fail(tu::at(s, g), "is " + std::to_string(v), allowed);
          out.push_back(static_cast<int>(v));
        }
      }
    };
    groups("open", spec.open_groups);
    groups("free_slip", spec.free_slip_groups);
  }

  // [material], [sphere]
  if (const toml::table* mt = rd.table(root, "material", kMaterialKeys, false)) {
    model::Material& m = spec.material;
    m.thickness_m =
        rd.number(*mt, "[material]", "thickness_m", 0.0, 1e3, false, m.thickness_m, true);
    m.density_kg_m3 =
        rd.number(*mt, "[material]", "density_kg_m3", 0.0, 1e5, false, m.density_kg_m3, true);
    m.youngs_modulus_Pa = rd.number(*mt, "[material]", "youngs_modulus_Pa", 0.0, 1e13, false,
                                    m.youngs_modulus_Pa, true);
    m.shear_modulus_Pa = rd.number(*mt, "[material]", "shear_modulus_Pa", 0.0, 1e13, false,
                                   m.shear_modulus_Pa, true);
  }
  if (const toml::table* st = rd.table(root, "sphere", kSphereKeys, false)) {
    spec.radius_m = rd.number(*st, "[sphere]", "radius_m", 1.0, 1e9, false, spec.radius_m);
  }
  // [quality]
  if (const toml::table* qt = rd.table(root, "quality", kQualityKeys, false)) {
    spec.min_dt_ratio =
        rd.number(*qt, "[quality]", "min_dt_ratio", 0.0, 0.9, false, spec.min_dt_ratio);
  }
  return spec;
}

MeshSpec read_mesh_spec(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError(path.string() +
                     ": cannot open the mesh spec; allowed: a readable TOML file "
                     "(docs/meshgen.md)");
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse_mesh_spec(text.str(), path.string());
}

}  // namespace qusi::meshgen
