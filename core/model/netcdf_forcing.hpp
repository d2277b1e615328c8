// CF-netCDF forcing files (ERA5, Copernicus Marine): a netCDF-4 file is an HDF5 file, so it is
// read through the project's HDF5 adapter (h5.hpp), without libnetcdf. The reader finds the
// variable's coordinates through its dimension scales (netCDF-4 dimensions), identifies them by
// their CF attributes, undoes the file's conventions (descending latitudes, 0..360 longitudes,
// int16 packing, fill values, "<unit> since <date>" times) and builds the GriddedField that the
// dynamics samples, so nothing downstream knows the file was netCDF. The rules are in
// docs/forcing-format.md, "CF-netCDF files (ERA5, Copernicus Marine)".
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "core/model/forcing_field.hpp"

namespace qusi::model {

/// Limits of a netCDF forcing file beyond GridLimits (checked before anything is read).
struct NetcdfLimits {
  /// A text attribute (units, calendar, standard_name, axis): ERA5's time units are 33 bytes.
  static constexpr std::size_t kMaxAttributeBytes = 256;
  /// Values of a missing_value attribute (CF allows a vector).
  static constexpr std::size_t kMaxMissingValues = 16;
};

/// A point in UTC as whole seconds since 1970-01-01T00:00:00Z (proleptic Gregorian calendar)
/// plus a fraction of a second in [0, 1).
struct UtcInstant {
  std::int64_t unix_s = 0;
  double fraction_s = 0.0;
};

/// Parse a CF date: "Y-M-D" (year 1-4 digits, month and day 1-2 digits), optionally followed
/// by a time "h:mm", "h:mm:ss" or "h:mm:ss.fff" after a space or 'T', optionally followed by a
/// zone: "Z", "UTC", "GMT" or an offset "+hh", "+hh:mm", "+hhmm" (with a space before it or
/// not). The date must exist (month lengths and leap years of the proleptic Gregorian calendar).
/// Throws qusi::InputError saying what is wrong with text (the caller adds where it came from).
UtcInstant parse_cf_date(std::string_view text);

/// CF time units "<unit> since <date>".
struct CfTimeUnits {
  double seconds_per_unit = 1.0;  ///< 1, 60, 3600 or 86400
  UtcInstant epoch;
};

/// Parse "<unit> since <date>" with unit seconds (second, secs, sec, s), minutes (minute, mins,
/// min), hours (hour, hrs, hr, h) or days (day, d), case-insensitive, and the date as
/// parse_cf_date. Throws qusi::InputError saying what is wrong with text.
CfTimeUnits parse_cf_time_units(std::string_view text);

/// Model time (seconds since reference) of a file time value in the given units.
double cf_time_to_model_s(double value, const CfTimeUnits& units, const UtcInstant& reference);

/// Whether units is a spelling of a velocity in m/s that the reader accepts ("m s-1",
/// "m s**-1" (ERA5), "m/s", "m.s-1"), or of a slope ("1", "m m-1", "m/m").
bool accepted_units(std::string_view units, FieldQuantity quantity);

/// Read a netCDF-4 field as described at the top of this file. Every shape is checked against
/// GridLimits and NetcdfLimits before a value is read. Errors are qusi::InputError naming the
/// file, the variable (or coordinate variable) and, where a case key is at fault, the key as
/// "<label>.netcdf.<key>" or "time.reference_date".
GriddedField load_netcdf_field(const NetcdfFieldConfig& config, FieldQuantity quantity,
                               std::string label);

}  // namespace qusi::model
