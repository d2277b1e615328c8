// Every dataset and every attribute of an HDF5 file with its raw bytes, for bit-for-bit
// comparisons of run files (threads: tests/unit/test_threads.cpp; ensemble members across rank
// counts: tests/unit/test_ensemble.cpp). Uses the HDF5 C API: link hdf5::hdf5.
#pragma once

#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace qusi::testing {

struct RawValue {
  std::string type;  ///< the file type's class and size, for the message
  std::vector<unsigned char> bytes;
};

/// Every dataset of a file by path ("frames/q"), with its raw bytes in the file's own type.
inline std::map<std::string, RawValue> read_datasets(const std::filesystem::path& file) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << file;
  std::map<std::string, RawValue> out;
  if (f < 0) return out;
  const auto visit = [](hid_t root, const char* name, const H5O_info_t* info,
                        void* data) -> herr_t {
    if (info->type != H5O_TYPE_DATASET) return 0;
    const hid_t d = H5Dopen2(root, name, H5P_DEFAULT);
    const hid_t type = H5Dget_type(d);
    const hid_t space = H5Dget_space(d);
    const auto points = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
    RawValue ds;
    ds.type = std::to_string(H5Tget_class(type)) + "/" + std::to_string(H5Tget_size(type));
    ds.bytes.resize(points * H5Tget_size(type));
    if (points > 0) H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, ds.bytes.data());
    (*static_cast<std::map<std::string, RawValue>*>(data))[name] = std::move(ds);
    H5Sclose(space);
    H5Tclose(type);
    H5Dclose(d);
    return 0;
  };
  H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_INC, visit, &out, H5O_INFO_BASIC);
  H5Fclose(f);
  return out;
}

namespace detail {

struct AttributeVisit {
  std::map<std::string, RawValue>* out;
  std::string object;
};

inline herr_t read_attribute(hid_t obj, const char* name, const H5A_info_t* /*info*/, void* data) {
  auto* v = static_cast<AttributeVisit*>(data);
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  const hid_t type = H5Aget_type(a);
  const hid_t space = H5Aget_space(a);
  const auto points = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
  RawValue r;
  r.type = std::to_string(H5Tget_class(type)) + "/" + std::to_string(H5Tget_size(type));
  if (H5Tget_class(type) == H5T_VLEN) {
    // The netCDF dimension lists (DIMENSION_LIST): variable-length arrays of object references.
    // Their memory form holds pointers, so the elements are compared instead (a reference is the
    // object's address in the file, the same for files laid out the same).
    std::vector<hvl_t> lists(points);
    const hid_t base = H5Tget_super(type);
    const std::size_t base_size = H5Tget_size(base);
    if (points > 0) H5Aread(a, type, lists.data());
    for (const hvl_t& l : lists) {
      const auto* p = static_cast<const unsigned char*>(l.p);
      r.bytes.push_back(static_cast<unsigned char>(l.len));
      r.bytes.insert(r.bytes.end(), p, p + l.len * base_size);
    }
    if (points > 0) H5Dvlen_reclaim(type, space, H5P_DEFAULT, lists.data());
    H5Tclose(base);
  } else {
    r.bytes.resize(points * H5Tget_size(type));
    if (points > 0) H5Aread(a, type, r.bytes.data());
  }
  (*v->out)[v->object + "@" + name] = std::move(r);
  H5Sclose(space);
  H5Tclose(type);
  H5Aclose(a);
  return 0;
}

inline herr_t read_object_attributes(hid_t root, const char* name, const H5O_info_t* /*info*/,
                                     void* data) {
  AttributeVisit v{static_cast<std::map<std::string, RawValue>*>(data), name};
  const hid_t obj = H5Oopen(root, name, H5P_DEFAULT);
  hsize_t at = 0;
  H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &at, read_attribute, &v);
  H5Oclose(obj);
  return 0;
}

}  // namespace detail

/// Every attribute of every object (the root group is "."), keyed "OBJECT@ATTRIBUTE", with its
/// raw bytes in the file's own type (the run files' string attributes are fixed-length; the
/// variable-length dimension lists by their elements).
inline std::map<std::string, RawValue> read_attributes(const std::filesystem::path& file) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << file;
  std::map<std::string, RawValue> out;
  if (f < 0) return out;
  H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_INC, detail::read_object_attributes, &out, H5O_INFO_BASIC);
  H5Fclose(f);
  return out;
}

}  // namespace qusi::testing
