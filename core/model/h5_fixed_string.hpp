// Fixed-length string attributes, part of the HDF5 adapter (h5.hpp). Readers of untrusted files
// use these instead of Object::read_attribute<std::string>: a variable-length string lives in the
// file's global heap, and libhdf5 1.10.8 crashes inside H5Aread on a corrupt heap reference,
// whereas a fixed-length string is a few bytes stored with the attribute itself. The datatype's
// class, length kind and size are checked before a byte is read.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "core/model/h5.hpp"

namespace qusi::model::h5 {

/// Read a scalar (or one-element) fixed-length string attribute of at most max_bytes bytes,
/// with its NUL or space padding removed. Anything else (no such attribute, another type, a
/// variable-length string, a longer string, more than one element) throws qusi::InputError
/// naming the file, the object path, the attribute and what is allowed; nothing is read then.
std::string read_fixed_string_attribute(const Object& object, std::string_view name,
                                        std::size_t max_bytes);

/// As read_fixed_string_attribute, but a variable-length string is accepted too (netCDF files
/// written through h5py or h5netcdf carry them; netCDF-C writes fixed-length ones). Its length is
/// known only once libhdf5 has fetched it from the file's global heap: the fetch is bounded by
/// the heap object's size as stored in the file, and a text longer than max_bytes is refused
/// after it. Use it only where such files must be read (CF attributes of netCDF forcing).
std::string read_short_string_attribute(const Object& object, std::string_view name,
                                        std::size_t max_bytes);

/// Write value as a scalar fixed-length ASCII string attribute (NUL padded, the layout numpy's
/// "S" dtype gives through h5py), replacing any attribute of that name. The object's file must
/// be open for writing. Throws qusi::InputError on failure.
void write_fixed_string_attribute(const Object& object, std::string_view name,
                                  std::string_view value);

}  // namespace qusi::model::h5
