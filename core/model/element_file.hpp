// Element files (Sect. 2.1 step 1): element outlines as vertex longitude/latitude on the sphere,
// with kind, group, material, initial velocity and spin, and whether an element may take part in
// initial bonds. The format is TOML and is documented in docs/element-format.md.
//
// Reading validates everything and throws qusi::InputError naming the file, the element (0-based
// index and its line), the field and the allowed values. Records keep degrees exactly as read so
// that write -> read reproduces them bit for bit; make_elements converts to radians and builds the
// model's elements.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/geom/types.hpp"
#include "core/model/element.hpp"

namespace qusi::model {

/// A vertex as written in an element file (degrees only at the file boundary).
struct LonLatDeg {
  double lon_deg = 0.0;  ///< east, in [-180, 360]
  double lat_deg = 0.0;  ///< north, in [-90, 90]
  friend bool operator==(const LonLatDeg&, const LonLatDeg&) = default;
};

/// One [[element]] table.
struct ElementRecord {
  ElementKind kind = ElementKind::ice;
  int group = 0;
  Material material;  ///< the file's [defaults] with this element's own keys applied
  /// Counter-clockwise seen from above (from outside the sphere), no repeated closing vertex.
  std::vector<LonLatDeg> vertices;
  Vec2 velocity_en_m_s = Vec2::Zero();  ///< initial centroid velocity, east/north
  double spin_rad_s = 0.0;              ///< initial spin, counter-clockwise seen from above
  bool bond = true;                     ///< false: takes part in no initial bond
  int line = 0;  ///< line of the [[element]] header; 0 if not read from a file
};

struct ElementFile {
  static constexpr int kVersion = 1;
  std::string source;  ///< file name used in messages
  Material defaults;   ///< the [defaults] table (built-in Material defaults where absent)
  std::vector<ElementRecord> records;
};

/// Limits the reader enforces (docs/element-format.md).
struct ElementFileLimits {
  /// Every vertex within this angle of the element's centre: the gnomonic projection (eq 47-48)
  /// is singular at 90° and strongly distorting well before.
  static constexpr double kMaxVertexAngle_deg = 60.0;
};

/// Parse and validate element-file text. source_name is used in messages.
ElementFile parse_element_file(std::string_view text, std::string_view source_name);

/// Read and validate an element file.
ElementFile read_element_file(const std::filesystem::path& path);

/// Value checks shared by the reader and the writer: finite numbers, ranges, positive material,
/// a valid convex counter-clockwise outline on the element's gnomonic plane. Throws InputError.
void validate_element_file(const ElementFile& file);

/// Element-file text for a validated ElementFile. Deterministic byte for byte; numbers are written
/// in their shortest round-trip form, so parse(format(f)) reproduces f's records exactly.
/// Throws InputError (from validate_element_file) if f would not read back.
std::string format_element_file(const ElementFile& file);

/// Write format_element_file(file) to path. Throws InputError if the file cannot be written.
void write_element_file(const std::filesystem::path& path, const ElementFile& file);

/// Vertex unit vectors (global frame) of a record.
std::vector<Vec3> vertex_units(const ElementRecord& record);

/// Model elements on a sphere of radius_m: make_element for each record, with omega0 from the
/// record's velocity and spin.
std::vector<Element> make_elements(const ElementFile& file, double radius_m);

/// Per-element bond flags (1: may bond), in record order, for detect_bonds.
std::vector<std::uint8_t> bond_flags(const ElementFile& file);

}  // namespace qusi::model
