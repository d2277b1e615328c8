#include "meshgen/spec.hpp"

#include <algorithm>
#include <charconv>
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
    "lat_min_deg", "lat_max_deg",      "min_island_area_km2", "resolution",  "gshhg_dir",
    "landfast"};
constexpr std::string_view kLandfastKeys[] = {"lonlat_deg", "file", "group"};
constexpr std::string_view kDomainKinds[] = {"polygon", "gshhg"};
constexpr std::string_view kProjectionKeys[] = {"kind", "centre_lonlat_deg"};
constexpr std::string_view kProjectionKinds[] = {"laea", "stere", "gnom"};
constexpr std::string_view kSizeKeys[] = {"spacing_km", "refine", "coast", "islands"};
constexpr std::string_view kSizeCoastKeys[] = {"spacing_km", "growth"};
constexpr std::string_view kSizeIslandKeys[] = {"diameter_fraction", "growth"};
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
constexpr std::string_view kBoxEdgeNames[] = {"south", "east", "north", "west", "landfast"};
constexpr std::string_view kPolygonGroupNames[] = {"landfast"};
// Spacings (km), both bounds included (docs/meshgen.md "Ranges"): 1 m to 10,000 km.
constexpr double kMinSpacing_km = 1e-3, kMaxSpacing_km = 1e4;

struct Reader {
  const MeshSpec& spec;

  tu::Site site(std::string_view table, std::string_view key, const toml::node* n) const {
    tu::Site s{spec.source, table, key, 0};
    return n ? tu::at(s, *n) : s;
  }

  /// Table `name` of `root`; `path` is its dotted name in messages (default: name).
  const toml::table* table(const toml::table& root, std::string_view name,
                           std::span<const std::string_view> keys, bool required,
                           std::string_view path = {}) const {
    const toml::node* n = root.get(name);
    const std::string tname = "[" + std::string(path.empty() ? name : path) + "]";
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

/// A ring from a text file: one point per line, longitude then latitude in degrees separated by
/// blanks or a comma; '#' starts a comment; blank lines are skipped; closed (the last point
/// repeats the first). Returned without the repeat.
std::vector<LonLatDeg> ring_file(const std::filesystem::path& path, const tu::Site& s) {
  constexpr std::string_view allowed =
      "a text file with one 'lon_deg lat_deg' pair per line (lon in [-180, 360], lat in [-90, "
      "90]; '#' comments), at least 4 points, the last repeating the first (docs/meshgen.md)";
  std::ifstream in(path, std::ios::binary);
  if (!in) tu::fail(s, "cannot open " + path.string(), allowed);
  std::vector<LonLatDeg> out;
  std::string text;
  int line = 0;
  while (std::getline(in, text)) {
    ++line;
    const std::string where = path.string() + " line " + std::to_string(line);
    if (const auto hash = text.find('#'); hash != std::string::npos) text.resize(hash);
    std::replace(text.begin(), text.end(), ',', ' ');
    std::replace(text.begin(), text.end(), '\t', ' ');
    std::replace(text.begin(), text.end(), '\r', ' ');
    double v[2] = {0.0, 0.0};
    int count = 0;
    const char* p = text.data();
    const char* end = text.data() + text.size();
    while (true) {
      while (p < end && *p == ' ') ++p;
      if (p == end) break;
      double x = 0.0;
      const auto r = std::from_chars(p, end, x);
      if (r.ec != std::errc() || (r.ptr < end && *r.ptr != ' ') || !std::isfinite(x)) {
        tu::fail(s, where + ": '" + text + "' is not two numbers", allowed);
      }
      if (count < 2) v[count] = x;
      ++count;
      p = r.ptr;
    }
    if (count == 0) continue;
    if (count != 2) {
      tu::fail(s, where + ": " + std::to_string(count) + " numbers instead of 2", allowed);
    }
    if (v[0] < -180.0 || v[0] > 360.0 || v[1] < -90.0 || v[1] > 90.0) {
      tu::fail(s,
               where + ": [" + tu::format_number(v[0]) + ", " + tu::format_number(v[1]) +
                   "] is out of range",
               allowed);
    }
    out.push_back({v[0], v[1]});
  }
  if (out.size() < 4) {
    tu::fail(s, path.string() + " has " + std::to_string(out.size()) + " point(s)", allowed);
  }
  if (!(out.front() == out.back())) {
    tu::fail(s, path.string() + ": the ring is open (the last point does not repeat the first)",
             allowed);
  }
  out.pop_back();
  return out;
}

/// [[domain.landfast]]: polygons of landfast ice, each inline (lonlat_deg) or from a file.
void read_landfast(const Reader& rd, const toml::table& dom, MeshSpec& spec) {
  const toml::node* lf = dom.get("landfast");
  if (lf == nullptr) return;
  const toml::array* a = lf->as_array();
  if (a == nullptr || !a->is_array_of_tables()) {
    tu::fail(rd.site("[domain]", "landfast", lf), "is not an array of tables",
             "[[domain.landfast]] tables");
  }
  int domain_sides = 0;
  for (const auto& r : spec.rings) domain_sides += static_cast<int>(r.size());
  const bool gshhg = spec.domain == DomainKind::gshhg;
  const int lo = gshhg ? kGshhgLandfastGroupBase : 1 + domain_sides;
  const int hi = gshhg ? kShorelineGroupBase - 1 : 100000000;
  const std::string range =
      "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (" +
      (gshhg ? std::string("box edges are 1-4, shorelines 100 and above")
             : "the domain polygon's sides are 1-" + std::to_string(domain_sides)) +
      "), not another landfast polygon's group";
  int k = 0;
  for (const toml::node& n : *a) {
    const std::string tname = "[[domain.landfast]] " + std::to_string(k);
    const toml::table& t = *n.as_table();
    tu::check_keys(t, kLandfastKeys, rd.site(tname, "", &n));
    Landfast l;
    l.name = tname;
    const toml::node* w = t.get("lonlat_deg");
    const toml::node* f = t.get("file");
    constexpr std::string_view one_of =
        "either lonlat_deg (a closed ring of [lon_deg, lat_deg] pairs) or file (a file of "
        "'lon_deg lat_deg' lines), not both";
    if (w != nullptr && f != nullptr)
      tu::fail(rd.site(tname, "file", f), "given with lonlat_deg", one_of);
    if (w == nullptr && f == nullptr) tu::fail(rd.site(tname, "lonlat_deg", &n), "missing", one_of);
    if (w != nullptr) {
      l.ring = rd.ring(*w, rd.site(tname, "lonlat_deg", w));
    } else {
      const tu::Site fs = rd.site(tname, "file", f);
      std::filesystem::path path(tu::read_string(*f, fs, "a file name"));
      if (path.is_relative()) path = std::filesystem::path(spec.source).parent_path() / path;
      l.ring = ring_file(path, fs);
      l.name += " (" + path.string() + ")";
    }
    l.group = (gshhg ? kGshhgLandfastGroupBase : 1 + domain_sides) + k;
    const toml::node* g = t.get("group");
    const tu::Site gs = rd.site(tname, "group", g ? g : &n);
    if (g != nullptr) {
      const std::int64_t v = tu::read_integer(*g, gs, range);
      if (v < lo || v > hi) tu::fail(gs, "is " + std::to_string(v), range);
      l.group = static_cast<int>(v);
    }
    for (const Landfast& other : spec.landfast) {
      if (other.group == l.group) {
        tu::fail(gs, "group " + std::to_string(l.group) + " is also " + other.name + "'s", range);
      }
    }
    if (l.group > hi)
      tu::fail(gs, "default group " + std::to_string(l.group) + " is too large", range);
    spec.landfast.push_back(std::move(l));
    ++k;
  }
}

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
    for (std::string_view key :
         {"lon_min_deg", "lon_max_deg", "lat_min_deg", "lat_max_deg", "resolution", "gshhg_dir"}) {
      forbid(key,
             "with kind = \"polygon\": outer_lonlat_deg, islands_lonlat_deg, "
             "min_island_area_km2, landfast");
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
             "resolution, gshhg_dir, min_island_area_km2, landfast");
    }
    spec.lon_min_deg = rd.number(dom, "[domain]", "lon_min_deg", -180.0, 360.0, true, 0.0);
    spec.lon_max_deg = rd.number(dom, "[domain]", "lon_max_deg", -180.0, 360.0, true, 0.0);
    spec.lat_min_deg = rd.number(dom, "[domain]", "lat_min_deg", -90.0, 90.0, true, 0.0);
    spec.lat_max_deg = rd.number(dom, "[domain]", "lat_max_deg", -90.0, 90.0, true, 0.0);
    check_box(spec, dom, rd);
    if (const toml::node* r = dom.get("resolution")) {
      constexpr std::string_view kRes[] = {"c", "l", "i", "h", "f"};
      spec.resolution = kRes[tu::read_name(*r, kRes, rd.site("[domain]", "resolution", r))][0];
    }
    if (const toml::node* g = dom.get("gshhg_dir")) {
      spec.gshhg_dir = tu::read_string(*g, rd.site("[domain]", "gshhg_dir", g), "a directory");
    }
  }

  spec.min_island_area_km2 =
      rd.number(dom, "[domain]", "min_island_area_km2", 0.0, 1e9, false, spec.min_island_area_km2);
  read_landfast(rd, dom, spec);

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

  if (const toml::table* ct = rd.table(size, "coast", kSizeCoastKeys, false, "size.coast")) {
    spec.coast_refine.enabled = true;
    spec.coast_refine.spacing_m = 1e3 * rd.number(*ct, "[size.coast]", "spacing_km", kMinSpacing_km,
                                                  kMaxSpacing_km, true, 0.0);
    spec.coast_refine.growth = rd.number(*ct, "[size.coast]", "growth", 0.01, 2.0, false, 0.2);
  }
  if (const toml::table* it = rd.table(size, "islands", kSizeIslandKeys, false, "size.islands")) {
    spec.islands.diameter_fraction =
        rd.number(*it, "[size.islands]", "diameter_fraction", kMinIslandFraction,
                  kMaxIslandFraction, false, spec.islands.diameter_fraction);
    spec.islands.growth =
        rd.number(*it, "[size.islands]", "growth", 0.01, 2.0, false, spec.islands.growth);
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
                "box edges; 100 + GSHHS id for shorelines; landfast groups) or the names south, "
                "east, north, west, landfast"
              : "an array of group numbers in [1, 100000000] (1 + side number of the domain "
                "polygon; landfast groups) or the name landfast";
      const toml::array* a = n->as_array();
      if (a == nullptr) tu::fail(s, "is " + std::string(tu::type_name(*n)), allowed);
      for (const toml::node& g : *a) {
        if (g.is_string()) {
          const std::size_t k = spec.domain == DomainKind::gshhg
                                    ? tu::read_name(g, kBoxEdgeNames, tu::at(s, g))
                                    : 4 + tu::read_name(g, kPolygonGroupNames, tu::at(s, g));
          if (k < 4) {
            out.push_back(1 + static_cast<int>(k));
          } else {  // "landfast": every landfast polygon's group
            for (const Landfast& l : spec.landfast) out.push_back(l.group);
          }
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
  for (const Landfast& l : spec.landfast) {
    if (l.group == spec.ice_group) {
      tu::fail(rd.site("[elements]", "group", nullptr),
               "is " + std::to_string(l.group) + ", the group of " + l.name,
               "an ice group that is no boundary's group");
    }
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
