// Part of the HDF5 adapter (h5.hpp): the second translation unit that includes HDF5, kept apart
// so that the checks of untrusted string attributes sit next to each other. The object is reached
// by reopening its file by name: HDF5 shares the already-open file, so no data is copied and the
// handle of the caller is untouched.
#include "core/model/h5_fixed_string.hpp"

#include <hdf5.h>

#include <cstring>

#include "core/model/errors.hpp"

namespace qusi::model::h5 {

namespace {

// Owns one HDF5 identifier of any kind.
struct Id {
  hid_t id = -1;
  explicit Id(hid_t i) : id(i) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  ~Id() {
    if (id >= 0) H5Idec_ref(id);
  }
};

struct Site {
  const Object& object;
  std::string_view name;
  [[noreturn]] void fail(const std::string& what, std::string_view allowed) const {
    throw InputError("HDF5 file '" + object.file_name() + "', " + object.path() + ", attribute '" +
                     std::string(name) + "': " + what + "; allowed: " + std::string(allowed));
  }
};

hid_t open_file(const Object& object, unsigned flags, const Site& site) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(object.file_name().c_str(), flags, H5P_DEFAULT);
  if (f < 0) site.fail("cannot open the file", "a readable HDF5 file");
  return f;
}

}  // namespace

namespace {

std::string read_string_attribute(const Object& object, std::string_view name,
                                  std::size_t max_bytes, bool accept_variable) {
  const Site site{object, name};
  const std::string allowed = std::string("a scalar ") +
                              (accept_variable ? "fixed- or variable-length" : "fixed-length") +
                              " string of at most " + std::to_string(max_bytes) + " bytes";
  const Id file(open_file(object, H5F_ACC_RDONLY, site));
  const std::string n(name);
  if (H5Aexists_by_name(file.id, object.path().c_str(), n.c_str(), H5P_DEFAULT) <= 0) {
    site.fail("missing", allowed);
  }
  const Id attr(
      H5Aopen_by_name(file.id, object.path().c_str(), n.c_str(), H5P_DEFAULT, H5P_DEFAULT));
  if (attr.id < 0) site.fail("cannot be opened", allowed);
  const Id type(H5Aget_type(attr.id));
  if (type.id < 0) site.fail("has an unreadable type", allowed);
  if (H5Tget_class(type.id) != H5T_STRING) site.fail("is not a string", allowed);
  const htri_t variable = H5Tis_variable_str(type.id);
  if (variable < 0) site.fail("has an unreadable type", allowed);
  if (variable > 0 && !accept_variable) {
    site.fail("is a variable-length string", allowed);
  }
  const Id space(H5Aget_space(attr.id));
  if (space.id < 0) site.fail("has an unreadable shape", allowed);
  const hssize_t count = H5Sget_simple_extent_npoints(space.id);
  if (count != 1) site.fail("holds " + std::to_string(count) + " values", allowed);
  if (variable > 0) {
    const Id memory(H5Tcopy(H5T_C_S1));
    if (memory.id < 0 || H5Tset_size(memory.id, H5T_VARIABLE) < 0 ||
        H5Tset_cset(memory.id, H5Tget_cset(type.id)) < 0) {
      site.fail("cannot create a string type", allowed);
    }
    char* text = nullptr;
    if (H5Aread(attr.id, memory.id, &text) < 0) site.fail("cannot be read", allowed);
    // Copied and freed before any check can throw, so that the library's buffer never leaks.
    const std::size_t length = text != nullptr ? std::strlen(text) : 0;
    std::string out = length <= max_bytes ? std::string(text, length) : std::string();
    H5free_memory(text);
    if (length > max_bytes) {
      site.fail("is a string of " + std::to_string(length) + " bytes", allowed);
    }
    return out;
  }
  const std::size_t size = H5Tget_size(type.id);
  if (size == 0 || size > max_bytes) {
    site.fail("is a string of " + std::to_string(size) + " bytes", allowed);
  }
  std::string out(size, '\0');
  if (H5Aread(attr.id, type.id, out.data()) < 0) site.fail("cannot be read", allowed);
  if (H5Tget_strpad(type.id) == H5T_STR_SPACEPAD) {
    out.erase(out.find_last_not_of(' ') + 1);
  } else {
    out.resize(std::strlen(out.c_str()));
  }
  return out;
}

}  // namespace

std::string read_fixed_string_attribute(const Object& object, std::string_view name,
                                        std::size_t max_bytes) {
  return read_string_attribute(object, name, max_bytes, false);
}

std::string read_short_string_attribute(const Object& object, std::string_view name,
                                        std::size_t max_bytes) {
  return read_string_attribute(object, name, max_bytes, true);
}

void write_fixed_string_attribute(const Object& object, std::string_view name,
                                  std::string_view value) {
  const Site site{object, name};
  constexpr std::string_view allowed = "an HDF5 file open for writing";
  const Id file(open_file(object, H5F_ACC_RDWR, site));
  const Id obj(H5Oopen(file.id, object.path().c_str(), H5P_DEFAULT));
  if (obj.id < 0) site.fail("cannot open the object", allowed);
  const std::string n(name);
  if (H5Aexists(obj.id, n.c_str()) > 0 && H5Adelete(obj.id, n.c_str()) < 0) {
    site.fail("cannot replace the attribute", allowed);
  }
  const Id type(H5Tcopy(H5T_C_S1));
  // HDF5 refuses a zero-size string type: an empty value is stored as one NUL byte.
  if (type.id < 0 || H5Tset_size(type.id, value.empty() ? 1 : value.size()) < 0 ||
      H5Tset_strpad(type.id, H5T_STR_NULLPAD) < 0) {
    site.fail("cannot create the string type", allowed);
  }
  const Id space(H5Screate(H5S_SCALAR));
  const Id attr(H5Acreate2(obj.id, n.c_str(), type.id, space.id, H5P_DEFAULT, H5P_DEFAULT));
  if (attr.id < 0) site.fail("cannot create the attribute", allowed);
  const std::string buffer = value.empty() ? std::string(1, '\0') : std::string(value);
  if (H5Awrite(attr.id, type.id, buffer.data()) < 0) site.fail("cannot be written", allowed);
}

}  // namespace qusi::model::h5
