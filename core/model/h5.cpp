// The only translation unit that includes HDF5 (see h5.hpp). HDF5 1.10 C API, numbered entry
// points throughout (H5Acreate2, H5Ewalk2, ...): Debian builds the library with the 1.8 API as
// the default mapping of the unnumbered macros, so naming the version keeps the calls unambiguous.
#include "core/model/h5.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <hdf5_hl.h>
#include <stdio.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <system_error>
#include <type_traits>
#include <utility>

#include "core/model/errors.hpp"

namespace qusi::model::h5 {

static_assert(std::is_same_v<hid_t, std::int64_t>, "h5.hpp stores HDF5 identifiers as int64_t");
static_assert(sizeof(hsize_t) >= sizeof(std::size_t), "hsize_t must hold a std::size_t");

namespace {

// HDF5 prints its error stack to stderr by default; the library never prints. The setting is
// per thread in a thread-safe HDF5 build (Debian's is), so every entry point makes sure of it.
//
// HDF5 also closes every open file from an atexit handler. After a write has failed (a full
// disk) that handler crashes libhdf5 1.10.8 (H5F__close_cb, on a file whose close could not
// flush), turning a clean "disk full" exit into SIGSEGV. Every file here is closed by its RAII
// handle, so the handler has nothing to do and is switched off, before the first HDF5 call.
void silence_hdf5() noexcept {
  static const bool no_atexit = H5dont_atexit() >= 0;
  (void)no_atexit;
  thread_local bool silenced = false;
  if (!silenced) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    silenced = true;
  }
}

herr_t collect_error(unsigned /*n*/, const H5E_error2_t* err, void* client) {
  auto* out = static_cast<std::string*>(client);
  if (!out->empty()) {
    out->append("; ");
  }
  out->append(err->func_name != nullptr ? err->func_name : "?");
  out->append(": ");
  out->append(err->desc != nullptr ? err->desc : "(no description)");
  return 0;
}

// HDF5's current error stack as one line (innermost call first), then cleared.
std::string take_error_stack() {
  std::string out;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, collect_error, &out);
  H5Eclear2(H5E_DEFAULT);
  return out;
}

// Where an error happened: file, object path and, optionally, attribute name.
struct Where {
  const std::string& file;
  const std::string& path;
  std::string_view attribute = {};
};

std::string describe(const Where& w) {
  std::string s = "HDF5 file '" + w.file + "', " + w.path;
  if (!w.attribute.empty()) {
    s += " attribute '";
    s += w.attribute;
    s += "'";
  }
  return s;
}

// The system error behind a failed write, when it is one of "the storage is full": HDF5's sec2
// driver puts "errno = N" into its error stack.
const char* storage_full_reason(const std::string& stack) {
  for (const int code : {ENOSPC, EDQUOT, EFBIG}) {
    if (stack.find("errno = " + std::to_string(code) + ",") != std::string::npos) {
      return std::strerror(code);
    }
  }
  return nullptr;
}

[[noreturn]] void fail(const Where& w, const std::string& what) {
  std::string msg = describe(w) + ": " + what;
  const std::string stack = take_error_stack();
  if (const char* full = storage_full_reason(stack)) {
    throw StorageError(msg + ": " + full);
  }
  if (!stack.empty()) {
    msg += " (HDF5: " + stack + ")";
  }
  throw InputError(msg);
}

template <class R>
R check(R result, const Where& w, const char* what) {
  if (result < 0) {
    fail(w, what);
  }
  return result;
}

std::string join_path(const std::string& base, std::string_view rel) {
  if (!rel.empty() && rel.front() == '/') {
    return std::string(rel);
  }
  std::string out = base;
  if (out.empty() || out.back() != '/') {
    out += '/';
  }
  out += rel;
  return out;
}

std::string shape_text(const Shape& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) {
      s += ", ";
    }
    s += std::to_string(shape[i]);
  }
  return s + "]";
}

// ---- element types ----------------------------------------------------------------------------

template <class T>
struct TypeInfo;
template <>
struct TypeInfo<double> {
  static hid_t memory() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
  static constexpr const char* name = "float64";
};
template <>
struct TypeInfo<std::int64_t> {
  static hid_t memory() { return H5T_NATIVE_INT64; }
  static hid_t file() { return H5T_STD_I64LE; }
  static constexpr const char* name = "int64";
};
template <>
struct TypeInfo<std::uint8_t> {
  static hid_t memory() { return H5T_NATIVE_UINT8; }
  static hid_t file() { return H5T_STD_U8LE; }
  static constexpr const char* name = "uint8";
};

// A short numpy-like name of a stored type ("float32", "int16", "string", ...).
std::string type_name(hid_t type) {
  const H5T_class_t cls = H5Tget_class(type);
  const std::size_t bits = 8 * H5Tget_size(type);
  switch (cls) {
    case H5T_FLOAT:
      return "float" + std::to_string(bits);
    case H5T_INTEGER:
      return (H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int") + std::to_string(bits);
    case H5T_STRING:
      return "string";
    case H5T_COMPOUND:
      return "compound";
    case H5T_ENUM:
      return "enum";
    case H5T_ARRAY:
      return "array";
    case H5T_VLEN:
      return "vlen";
    default:
      return "non-numeric";
  }
}

// Whether a stored type can be read as T without clipping or truncation (see h5.hpp).
template <class T>
bool readable_as(hid_t type) {
  const H5T_class_t cls = H5Tget_class(type);
  if constexpr (std::is_same_v<T, double>) {
    return cls == H5T_FLOAT || cls == H5T_INTEGER;
  } else if constexpr (std::is_same_v<T, std::int64_t>) {
    return cls == H5T_INTEGER && !(H5Tget_sign(type) == H5T_SGN_NONE && H5Tget_size(type) >= 8);
  } else {
    return cls == H5T_INTEGER && H5Tget_sign(type) == H5T_SGN_NONE && H5Tget_size(type) == 1;
  }
}

template <class T>
const char* readable_types() {
  if constexpr (std::is_same_v<T, double>) {
    return "a floating-point or integer type";
  }
  if constexpr (std::is_same_v<T, std::int64_t>) {
    return "an integer type (not uint64)";
  }
  return "uint8";
}

// Shape of a dataspace; a null dataspace (no data at all) is an error.
Shape space_shape(hid_t space, const Where& w) {
  const H5S_class_t cls = H5Sget_simple_extent_type(space);
  if (cls == H5S_SCALAR) {
    return {};
  }
  if (cls != H5S_SIMPLE) {
    fail(w, "has an empty (null) dataspace");
  }
  const int rank = check(H5Sget_simple_extent_ndims(space), w, "cannot read the rank");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  check(H5Sget_simple_extent_dims(space, dims.data(), nullptr), w, "cannot read the shape");
  return Shape(dims.begin(), dims.end());
}

Handle make_space(const Shape& shape, const Where& w) {
  if (shape.empty()) {
    return Handle(check(H5Screate(H5S_SCALAR), w, "cannot create a dataspace"));
  }
  const std::vector<hsize_t> dims(shape.begin(), shape.end());
  return Handle(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), w,
                      "cannot create a dataspace"));
}

// Link creation property list that creates missing intermediate groups.
Handle intermediate_lcpl(const Where& w) {
  Handle lcpl(check(H5Pcreate(H5P_LINK_CREATE), w, "cannot create a property list"));
  check(H5Pset_create_intermediate_group(lcpl.get(), 1), w, "cannot set a property");
  return lcpl;
}

bool link_resolves(hid_t loc, std::string_view path) {
  if (path.empty() || path == "/" || path == ".") {
    return true;
  }
  // H5Lexists fails on a path whose intermediate component is missing, so walk the prefixes.
  std::string prefix = path.front() == '/' ? "/" : "";
  std::size_t pos = 0;
  while (pos < path.size()) {
    std::size_t next = path.find('/', pos);
    if (next == std::string_view::npos) {
      next = path.size();
    }
    if (next > pos) {
      if (!prefix.empty() && prefix.back() != '/') {
        prefix += '/';
      }
      prefix.append(path.substr(pos, next - pos));
      const htri_t link = H5Lexists(loc, prefix.c_str(), H5P_DEFAULT);
      if (link <= 0) {
        H5Eclear2(H5E_DEFAULT);
        return false;
      }
      const htri_t object = H5Oexists_by_name(loc, prefix.c_str(), H5P_DEFAULT);
      if (object <= 0) {
        H5Eclear2(H5E_DEFAULT);
        return false;
      }
    }
    pos = next + 1;
  }
  return true;
}

// Open an object of a required kind, with messages that say what is there instead.
Handle open_object(hid_t loc, std::string_view rel, const Where& w, H5I_type_t kind) {
  const char* wanted = kind == H5I_GROUP ? "group" : "dataset";
  if (!link_resolves(loc, rel)) {
    fail(w, std::string("no such ") + wanted);
  }
  const std::string name(rel);
  Handle obj(check(H5Oopen(loc, name.c_str(), H5P_DEFAULT), w, "cannot open"));
  const H5I_type_t got = H5Iget_type(obj.get());
  if (got != kind) {
    fail(w, std::string("is a ") + (got == H5I_GROUP ? "group" : "non-group object") + ", not a " +
                wanted);
  }
  return obj;
}

}  // namespace

std::size_t element_count(const Shape& shape) noexcept {
  std::size_t n = 1;
  for (const std::size_t d : shape) {
    n *= d;
  }
  return n;
}

// ---- Handle -----------------------------------------------------------------------------------

Handle::Handle(const Handle& other) noexcept : id_(other.id_) {
  if (valid()) {
    silence_hdf5();
    H5Iinc_ref(id_);
  }
}

Handle::Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, -1)) {}

Handle& Handle::operator=(Handle other) noexcept {
  std::swap(id_, other.id_);
  return *this;
}

Handle::~Handle() {
  reset();
}

void Handle::reset() noexcept {
  if (valid()) {
    silence_hdf5();
    // Failing to release an identifier has no remedy here; clear the stack so the next error
    // message is not polluted by it.
    if (H5Idec_ref(id_) < 0) {
      H5Eclear2(H5E_DEFAULT);
    }
  }
  id_ = -1;
}

// ---- Object: attributes -----------------------------------------------------------------------

namespace {

// Open an existing attribute, or fail with a message naming it.
Handle open_attribute(hid_t obj, std::string_view name, const Where& w) {
  const std::string n(name);
  const htri_t has = check(H5Aexists(obj, n.c_str()), w, "cannot query the attribute");
  if (has == 0) {
    fail(w, "no such attribute");
  }
  return Handle(check(H5Aopen(obj, n.c_str(), H5P_DEFAULT), w, "cannot open the attribute"));
}

// Create an attribute, replacing an existing one of the same name.
Handle create_attribute(hid_t obj, std::string_view name, hid_t file_type, hid_t space,
                        const Where& w) {
  const std::string n(name);
  const htri_t has = check(H5Aexists(obj, n.c_str()), w, "cannot query the attribute");
  if (has > 0) {
    check(H5Adelete(obj, n.c_str()), w, "cannot replace the attribute");
  }
  return Handle(check(H5Acreate2(obj, n.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT), w,
                      "cannot create the attribute"));
}

template <class T>
void write_scalar_attribute(hid_t obj, std::string_view name, T value, const Where& w) {
  const Handle space(check(H5Screate(H5S_SCALAR), w, "cannot create a dataspace"));
  const Handle attr = create_attribute(obj, name, TypeInfo<T>::file(), space.get(), w);
  check(H5Awrite(attr.get(), TypeInfo<T>::memory(), &value), w, "cannot write the attribute");
}

// Numeric attribute values as T (all of them), with type and rank checks.
template <class T>
std::vector<T> read_numeric_attribute(hid_t obj, std::string_view name, const Where& w) {
  const Handle attr = open_attribute(obj, name, w);
  const Handle type(check(H5Aget_type(attr.get()), w, "cannot read the attribute type"));
  if (!readable_as<T>(type.get())) {
    fail(w, "has type " + type_name(type.get()) + "; expected " + readable_types<T>());
  }
  const Handle space(check(H5Aget_space(attr.get()), w, "cannot read the attribute shape"));
  const Shape shape = space_shape(space.get(), w);
  if (shape.size() > 1) {
    fail(w, "has shape " + shape_text(shape) + "; expected a scalar or 1-D");
  }
  std::vector<T> values(element_count(shape));
  if (!values.empty()) {
    check(H5Aread(attr.get(), TypeInfo<T>::memory(), values.data()), w,
          "cannot read the attribute");
  }
  return values;
}

template <class T>
T read_single_attribute(hid_t obj, std::string_view name, const Where& w) {
  const std::vector<T> values = read_numeric_attribute<T>(obj, name, w);
  if (values.size() != 1) {
    fail(w, "holds " + std::to_string(values.size()) + " values; expected exactly one");
  }
  return values.front();
}

std::string read_string_attribute(hid_t obj, std::string_view name, const Where& w) {
  const Handle attr = open_attribute(obj, name, w);
  const Handle type(check(H5Aget_type(attr.get()), w, "cannot read the attribute type"));
  if (H5Tget_class(type.get()) != H5T_STRING) {
    fail(w, "has type " + type_name(type.get()) + "; expected a string");
  }
  const Handle space(check(H5Aget_space(attr.get()), w, "cannot read the attribute shape"));
  if (element_count(space_shape(space.get(), w)) != 1) {
    fail(w, "is not a single string");
  }
  const htri_t variable = check(H5Tis_variable_str(type.get()), w, "cannot inspect the type");
  if (variable > 0) {
    const Handle memory(check(H5Tcopy(H5T_C_S1), w, "cannot create a string type"));
    check(H5Tset_size(memory.get(), H5T_VARIABLE), w, "cannot create a string type");
    check(H5Tset_cset(memory.get(), H5Tget_cset(type.get())), w, "cannot create a string type");
    char* text = nullptr;
    check(H5Aread(attr.get(), memory.get(), &text), w, "cannot read the attribute");
    std::string out = text != nullptr ? std::string(text) : std::string();
    H5free_memory(text);
    return out;
  }
  // Fixed length: read the raw bytes in the stored type, then strip the padding.
  const std::size_t size = H5Tget_size(type.get());
  std::string out(size, '\0');
  check(H5Aread(attr.get(), type.get(), out.data()), w, "cannot read the attribute");
  if (H5Tget_strpad(type.get()) == H5T_STR_SPACEPAD) {
    out.erase(out.find_last_not_of(' ') + 1);
  } else {
    out.resize(std::strlen(out.c_str()));
  }
  return out;
}

}  // namespace

bool Object::has_attribute(std::string_view name) const {
  silence_hdf5();
  const Where w{file_, path_, name};
  const std::string n(name);
  return check(H5Aexists(id_.get(), n.c_str()), w, "cannot query the attribute") > 0;
}

Shape Object::attribute_shape(std::string_view name) const {
  silence_hdf5();
  const Where w{file_, path_, name};
  const Handle attr = open_attribute(id_.get(), name, w);
  const Handle space(check(H5Aget_space(attr.get()), w, "cannot read the attribute shape"));
  return space_shape(space.get(), w);
}

void Object::write_attribute(std::string_view name, double value) {
  silence_hdf5();
  write_scalar_attribute(id_.get(), name, value, Where{file_, path_, name});
}

void Object::write_attribute(std::string_view name, std::int64_t value) {
  silence_hdf5();
  write_scalar_attribute(id_.get(), name, value, Where{file_, path_, name});
}

void Object::write_attribute(std::string_view name, std::string_view value) {
  silence_hdf5();
  const Where w{file_, path_, name};
  const Handle type(check(H5Tcopy(H5T_C_S1), w, "cannot create a string type"));
  // Fixed length, one byte more than the text for the terminating NUL (see h5.hpp).
  check(H5Tset_size(type.get(), value.size() + 1), w, "cannot create a string type");
  check(H5Tset_strpad(type.get(), H5T_STR_NULLTERM), w, "cannot create a string type");
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), w, "cannot create a string type");
  const Handle space(check(H5Screate(H5S_SCALAR), w, "cannot create a dataspace"));
  const Handle attr = create_attribute(id_.get(), name, type.get(), space.get(), w);
  const std::string text(value);
  check(H5Awrite(attr.get(), type.get(), text.c_str()), w, "cannot write the attribute");
}

void Object::write_attribute(std::string_view name, std::span<const double> values) {
  silence_hdf5();
  const Where w{file_, path_, name};
  const Handle space = make_space({values.size()}, w);
  const Handle attr = create_attribute(id_.get(), name, TypeInfo<double>::file(), space.get(), w);
  if (!values.empty()) {
    check(H5Awrite(attr.get(), TypeInfo<double>::memory(), values.data()), w,
          "cannot write the attribute");
  }
}

void Object::write_attribute(std::string_view name, std::span<const std::uint8_t> values) {
  silence_hdf5();
  const Where w{file_, path_, name};
  const Handle space = make_space({values.size()}, w);
  const Handle attr =
      create_attribute(id_.get(), name, TypeInfo<std::uint8_t>::file(), space.get(), w);
  if (!values.empty()) {
    check(H5Awrite(attr.get(), TypeInfo<std::uint8_t>::memory(), values.data()), w,
          "cannot write the attribute");
  }
}

template <>
double Object::read_attribute<double>(std::string_view name) const {
  silence_hdf5();
  return read_single_attribute<double>(id_.get(), name, Where{file_, path_, name});
}

template <>
std::int64_t Object::read_attribute<std::int64_t>(std::string_view name) const {
  silence_hdf5();
  return read_single_attribute<std::int64_t>(id_.get(), name, Where{file_, path_, name});
}

template <>
std::string Object::read_attribute<std::string>(std::string_view name) const {
  silence_hdf5();
  return read_string_attribute(id_.get(), name, Where{file_, path_, name});
}

template <>
std::vector<double> Object::read_attribute<std::vector<double>>(std::string_view name) const {
  silence_hdf5();
  return read_numeric_attribute<double>(id_.get(), name, Where{file_, path_, name});
}

// ---- Dataset ----------------------------------------------------------------------------------

Shape Dataset::shape() const {
  silence_hdf5();
  const Where w{file_, path_};
  const Handle space(check(H5Dget_space(id_.get()), w, "cannot read the dataspace"));
  return space_shape(space.get(), w);
}

std::size_t Dataset::shape_first() const {
  const Shape s = shape();
  return s.empty() ? 0 : s.front();
}

bool Dataset::extensible() const {
  silence_hdf5();
  const Where w{file_, path_};
  const Handle space(check(H5Dget_space(id_.get()), w, "cannot read the dataspace"));
  if (H5Sget_simple_extent_type(space.get()) != H5S_SIMPLE) {
    return false;
  }
  const int rank = check(H5Sget_simple_extent_ndims(space.get()), w, "cannot read the rank");
  if (rank < 1) {
    return false;
  }
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  std::vector<hsize_t> maxdims(dims.size());
  check(H5Sget_simple_extent_dims(space.get(), dims.data(), maxdims.data()), w,
        "cannot read the shape");
  return maxdims.front() == H5S_UNLIMITED;
}

namespace {

template <class T>
void require_readable(hid_t dataset, const Where& w) {
  const Handle type(check(H5Dget_type(dataset), w, "cannot read the type"));
  if (!readable_as<T>(type.get())) {
    fail(w, std::string("has type ") + type_name(type.get()) + "; cannot read it as " +
                TypeInfo<T>::name + " (expected " + readable_types<T>() + ")");
  }
}

}  // namespace

template <class T>
Array<T> Dataset::read() const {
  silence_hdf5();
  const Where w{file_, path_};
  require_readable<T>(id_.get(), w);
  Array<T> out;
  out.shape = shape();
  out.values.resize(element_count(out.shape));
  if (!out.values.empty()) {
    check(
        H5Dread(id_.get(), TypeInfo<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.values.data()),
        w, "cannot read");
  }
  return out;
}

template <class T>
Array<T> Dataset::read(std::size_t expected_rank) const {
  const Shape s = shape();
  if (s.size() != expected_rank) {
    fail(Where{file_, path_}, "has rank " + std::to_string(s.size()) + " (shape " + shape_text(s) +
                                  "); expected rank " + std::to_string(expected_rank));
  }
  return read<T>();
}

template <class T>
Array<T> Dataset::read_rows(std::size_t begin, std::size_t end) const {
  silence_hdf5();
  const Where w{file_, path_};
  require_readable<T>(id_.get(), w);
  const Shape full = shape();
  if (full.empty()) {
    fail(w, "is a scalar; it has no rows");
  }
  if (begin > end || end > full.front()) {
    fail(w, "rows [" + std::to_string(begin) + ", " + std::to_string(end) +
                ") requested; the dataset has " + std::to_string(full.front()) + " rows");
  }
  Array<T> out;
  out.shape = full;
  out.shape.front() = end - begin;
  out.values.resize(element_count(out.shape));
  if (out.values.empty()) {
    return out;
  }
  const Handle file_space(check(H5Dget_space(id_.get()), w, "cannot read the dataspace"));
  std::vector<hsize_t> start(full.size(), 0);
  start.front() = begin;
  const std::vector<hsize_t> count(out.shape.begin(), out.shape.end());
  check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                            nullptr),
        w, "cannot select rows");
  const Handle memory_space = make_space(out.shape, w);
  check(H5Dread(id_.get(), TypeInfo<T>::memory(), memory_space.get(), file_space.get(), H5P_DEFAULT,
                out.values.data()),
        w, "cannot read rows");
  return out;
}

Array<double> Dataset::read_block(const Shape& start, const Shape& count) const {
  silence_hdf5();
  const Where w{file_, path_};
  require_readable<double>(id_.get(), w);
  const Shape full = shape();
  if (start.size() != full.size() || count.size() != full.size()) {
    throw std::invalid_argument(describe(w) + ": a block of rank " + std::to_string(count.size()) +
                                " requested from a dataset of rank " + std::to_string(full.size()));
  }
  for (std::size_t d = 0; d < full.size(); ++d) {
    if (start[d] > full[d] || count[d] > full[d] - start[d]) {
      fail(w, "block " + shape_text(start) + " + " + shape_text(count) +
                  " requested; the dataset has shape " + shape_text(full));
    }
  }
  if (full.empty()) return read<double>();  // a scalar: its one value
  Array<double> out;
  out.shape = count;
  out.values.resize(element_count(count));
  if (out.values.empty()) return out;
  const Handle file_space(check(H5Dget_space(id_.get()), w, "cannot read the dataspace"));
  const std::vector<hsize_t> first(start.begin(), start.end());
  const std::vector<hsize_t> extent(count.begin(), count.end());
  check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, first.data(), nullptr, extent.data(),
                            nullptr),
        w, "cannot select a block");
  const Handle memory_space = make_space(out.shape, w);
  check(H5Dread(id_.get(), H5T_NATIVE_DOUBLE, memory_space.get(), file_space.get(), H5P_DEFAULT,
                out.values.data()),
        w, "cannot read a block");
  return out;
}

std::string Dataset::element_type() const {
  silence_hdf5();
  const Where w{file_, path_};
  const Handle type(check(H5Dget_type(id_.get()), w, "cannot read the type"));
  return type_name(type.get());
}

template <class T>
void Dataset::append_impl(std::span<const T> values) {
  silence_hdf5();
  const Where w{file_, path_};
  const Handle type(check(H5Dget_type(id_.get()), w, "cannot read the type"));
  if (type_name(type.get()) != TypeInfo<T>::name) {
    fail(w, std::string("has type ") + type_name(type.get()) + "; cannot append " +
                TypeInfo<T>::name + " rows");
  }
  if (!extensible()) {
    fail(w, "is not extensible (its first dimension is not unlimited)");
  }
  Shape full = shape();
  const Shape inner(full.begin() + 1, full.end());
  const std::size_t per_row = element_count(inner);
  if (per_row == 0 || values.size() % per_row != 0) {
    throw std::invalid_argument(describe(w) + ": append of " + std::to_string(values.size()) +
                                " values; rows hold " + std::to_string(per_row) + " values each");
  }
  const std::size_t new_rows = values.size() / per_row;
  if (new_rows == 0) {
    return;
  }
  const std::size_t old_rows = full.front();
  full.front() = old_rows + new_rows;
  const std::vector<hsize_t> dims(full.begin(), full.end());
  check(H5Dset_extent(id_.get(), dims.data()), w, "cannot extend");
  const Handle file_space(check(H5Dget_space(id_.get()), w, "cannot read the dataspace"));
  std::vector<hsize_t> start(dims.size(), 0);
  start.front() = old_rows;
  std::vector<hsize_t> count = dims;
  count.front() = new_rows;
  check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                            nullptr),
        w, "cannot select rows");
  Shape memory_shape = full;
  memory_shape.front() = new_rows;
  const Handle memory_space = make_space(memory_shape, w);
  check(H5Dwrite(id_.get(), TypeInfo<T>::memory(), memory_space.get(), file_space.get(),
                 H5P_DEFAULT, values.data()),
        w, "cannot append rows");
}

void Dataset::append(std::span<const double> values) {
  append_impl(values);
}
void Dataset::append(std::span<const std::int64_t> values) {
  append_impl(values);
}
void Dataset::append(std::span<const std::uint8_t> values) {
  append_impl(values);
}

void Dataset::resize_rows(std::size_t rows) {
  silence_hdf5();
  const Where w{file_, path_};
  if (!extensible()) {
    fail(w, "is not extensible (its first dimension is not unlimited)");
  }
  Shape full = shape();
  full.front() = rows;
  const std::vector<hsize_t> dims(full.begin(), full.end());
  check(H5Dset_extent(id_.get(), dims.data()), w, "cannot resize");
}

// ---- netCDF-4 dimensions (dimension scales) ---------------------------------------------------

namespace {

// The last component of an HDF5 path: a dataset's name, which netCDF takes as a dimension's.
std::string base_name(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// The scale name netCDF-C gives a dimension that has no coordinate variable: this text, then the
// length in 10 characters (netCDF-C's "%s%10d"). netCDF-C and h5netcdf recognise the prefix.
constexpr const char* kDimensionWithoutVariable =
    "This is a netCDF dimension but not a netCDF variable.";

}  // namespace

void Dataset::make_coordinate() {
  silence_hdf5();
  const Where w{file_, path_};
  if (shape().size() != 1) {
    fail(w, "is not 1-D, so it cannot be a coordinate variable (a netCDF dimension)");
  }
  const std::string name = base_name(path_);
  check(H5DSset_scale(id_.get(), name.c_str()), w, "cannot make it a dimension scale");
}

void Dataset::attach_dimension(std::size_t axis, const Dataset& scale) {
  silence_hdf5();
  const Where w{file_, path_};
  if (axis >= shape().size()) {
    throw std::invalid_argument(describe(w) + ": axis " + std::to_string(axis) +
                                " is not below its rank " + std::to_string(shape().size()));
  }
  check(H5DSattach_scale(id_.get(), scale.id_.get(), static_cast<unsigned>(axis)), w,
        ("cannot attach the dimension " + scale.path()).c_str());
}

bool Dataset::is_dimension_scale() const {
  silence_hdf5();
  const Where w{file_, path_};
  return check(H5DSis_scale(id_.get()), w, "cannot inspect the dimension scales") > 0;
}

std::vector<std::string> Dataset::dimension_names() const {
  std::vector<std::string> names = dimension_scale_paths();
  for (std::string& n : names) n = base_name(n);
  return names;
}

std::vector<std::string> Dataset::dimension_scale_paths() const {
  silence_hdf5();
  const Where w{file_, path_};
  const std::size_t rank = shape().size();
  std::vector<std::string> paths(rank);
  for (std::size_t axis = 0; axis < rank; ++axis) {
    const int count = check(H5DSget_num_scales(id_.get(), static_cast<unsigned>(axis)), w,
                            "cannot count the dimension scales");
    if (count <= 0) continue;
    int index = 0;
    std::string found;
    const auto visit = [](hid_t /*did*/, unsigned /*dim*/, hid_t dsid, void* out) -> herr_t {
      const ssize_t length = H5Iget_name(dsid, nullptr, 0);
      if (length <= 0) return -1;
      std::string path(static_cast<std::size_t>(length) + 1, '\0');
      if (H5Iget_name(dsid, path.data(), path.size()) < 0) return -1;
      path.resize(static_cast<std::size_t>(length));
      *static_cast<std::string*>(out) = path;
      return 1;  // the first scale only
    };
    check(H5DSiterate_scales(id_.get(), static_cast<unsigned>(axis), &index, visit, &found), w,
          "cannot read the dimension scales");
    paths[axis] = found;
  }
  return paths;
}

Dataset Group::create_dimension(std::string_view name, std::size_t length, bool unlimited) {
  silence_hdf5();
  const std::string full = child_path(name);
  const Where w{file_, full};
  if (name.empty() || name.find('/') != std::string_view::npos) {
    throw std::invalid_argument(describe(w) + ": a dimension name is one path component");
  }
  if (link_resolves(id_.get(), name)) {
    fail(w, "already exists");
  }
  const hsize_t dims[1] = {length};
  const hsize_t maxdims[1] = {unlimited ? H5S_UNLIMITED : length};
  const Handle space(check(H5Screate_simple(1, dims, maxdims), w, "cannot create a dataspace"));
  const Handle dcpl(check(H5Pcreate(H5P_DATASET_CREATE), w, "cannot create a property list"));
  if (unlimited) {
    const hsize_t chunk[1] = {1};
    check(H5Pset_chunk(dcpl.get(), 1, chunk), w, "cannot set the chunk size");
  }
  // Never written, so never allocated: the dataset costs its object header only.
  check(H5Pset_alloc_time(dcpl.get(), H5D_ALLOC_TIME_LATE), w, "cannot set a property");
  const std::string n(name);
  Handle id(check(H5Dcreate2(id_.get(), n.c_str(), H5T_IEEE_F32LE, space.get(), H5P_DEFAULT,
                             dcpl.get(), H5P_DEFAULT),
                  w, "cannot create the dataset"));
  char scale_name[128];
  std::snprintf(scale_name, sizeof scale_name, "%s%10d", kDimensionWithoutVariable,
                static_cast<int>(length));
  check(H5DSset_scale(id.get(), scale_name), w, "cannot make it a dimension scale");
  return Dataset(std::move(id), file_, full);
}

template Array<double> Dataset::read<double>() const;
template Array<std::int64_t> Dataset::read<std::int64_t>() const;
template Array<std::uint8_t> Dataset::read<std::uint8_t>() const;
template Array<double> Dataset::read<double>(std::size_t) const;
template Array<std::int64_t> Dataset::read<std::int64_t>(std::size_t) const;
template Array<std::uint8_t> Dataset::read<std::uint8_t>(std::size_t) const;
template Array<double> Dataset::read_rows<double>(std::size_t, std::size_t) const;
template Array<std::int64_t> Dataset::read_rows<std::int64_t>(std::size_t, std::size_t) const;
template Array<std::uint8_t> Dataset::read_rows<std::uint8_t>(std::size_t, std::size_t) const;

// ---- Group ------------------------------------------------------------------------------------

std::string Group::child_path(std::string_view path) const {
  return join_path(path_, path);
}

bool Group::exists(std::string_view path) const {
  silence_hdf5();
  return link_resolves(id_.get(), path);
}

void Group::remove(std::string_view path) {
  silence_hdf5();
  const std::string full = child_path(path);
  const Where w{file_, full};
  if (!link_resolves(id_.get(), path)) fail(w, "does not exist");
  const std::string p(path);
  check(H5Ldelete(id_.get(), p.c_str(), H5P_DEFAULT), w, "cannot unlink");
}

Group Group::create_group(std::string_view path) {
  silence_hdf5();
  const std::string full = child_path(path);
  const Where w{file_, full};
  if (link_resolves(id_.get(), path)) {
    fail(w, "already exists");
  }
  const Handle lcpl = intermediate_lcpl(w);
  const std::string name(path);
  Handle id(check(H5Gcreate2(id_.get(), name.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), w,
                  "cannot create the group"));
  return Group(std::move(id), file_, full);
}

Group Group::require_group(std::string_view path) {
  return exists(path) ? open_group(path) : create_group(path);
}

Group Group::open_group(std::string_view path) const {
  silence_hdf5();
  const std::string full = child_path(path);
  return Group(open_object(id_.get(), path, Where{file_, full}, H5I_GROUP), file_, full);
}

Dataset Group::open_dataset(std::string_view path) const {
  silence_hdf5();
  const std::string full = child_path(path);
  return Dataset(open_object(id_.get(), path, Where{file_, full}, H5I_DATASET), file_, full);
}

namespace {
herr_t collect_name(hid_t /*group*/, const char* name, const H5L_info_t* /*info*/, void* out) {
  static_cast<std::vector<std::string>*>(out)->emplace_back(name);
  return 0;
}
}  // namespace

std::vector<std::string> Group::child_names() const {
  silence_hdf5();
  std::vector<std::string> names;
  check(H5Literate(id_.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_name, &names),
        Where{file_, path_}, "cannot list the group");
  std::sort(names.begin(), names.end());
  return names;
}

template <class T>
Dataset Group::write_impl(std::string_view path, std::span<const T> values, const Shape& shape) {
  silence_hdf5();
  const std::string full = child_path(path);
  const Where w{file_, full};
  if (values.size() != element_count(shape)) {
    throw std::invalid_argument(describe(w) + ": " + std::to_string(values.size()) +
                                " values for shape " + shape_text(shape));
  }
  if (link_resolves(id_.get(), path)) {
    fail(w, "already exists");
  }
  const Handle space = make_space(shape, w);
  const Handle lcpl = intermediate_lcpl(w);
  const std::string name(path);
  Handle id(check(H5Dcreate2(id_.get(), name.c_str(), TypeInfo<T>::file(), space.get(), lcpl.get(),
                             H5P_DEFAULT, H5P_DEFAULT),
                  w, "cannot create the dataset"));
  if (!values.empty()) {
    check(H5Dwrite(id.get(), TypeInfo<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
          w, "cannot write the dataset");
  }
  return Dataset(std::move(id), file_, full);
}

Dataset Group::write_dataset(std::string_view path, std::span<const double> values,
                             const Shape& shape) {
  return write_impl(path, values, shape);
}
Dataset Group::write_dataset(std::string_view path, std::span<const std::int64_t> values,
                             const Shape& shape) {
  return write_impl(path, values, shape);
}
Dataset Group::write_dataset(std::string_view path, std::span<const std::uint8_t> values,
                             const Shape& shape) {
  return write_impl(path, values, shape);
}

Dataset Group::create_extensible(std::string_view path, DType type, const Shape& inner_shape,
                                 const ExtensibleOptions& options) {
  silence_hdf5();
  const std::string full = child_path(path);
  const Where w{file_, full};
  if (options.chunk_rows == 0) {
    throw std::invalid_argument(describe(w) + ": chunk_rows must be > 0");
  }
  if (options.deflate_level < 0 || options.deflate_level > 9) {
    throw std::invalid_argument(describe(w) + ": deflate_level " +
                                std::to_string(options.deflate_level) + " is not in 0..9");
  }
  for (const std::size_t d : inner_shape) {
    if (d == 0) {
      throw std::invalid_argument(describe(w) + ": inner shape " + shape_text(inner_shape) +
                                  " has a zero dimension");
    }
  }
  if (link_resolves(id_.get(), path)) {
    fail(w, "already exists");
  }
  std::vector<hsize_t> dims{0};
  std::vector<hsize_t> maxdims{H5S_UNLIMITED};
  std::vector<hsize_t> chunk{options.chunk_rows};
  for (const std::size_t d : inner_shape) {
    dims.push_back(d);
    maxdims.push_back(d);
    chunk.push_back(d);
  }
  const int rank = static_cast<int>(dims.size());
  const Handle space(
      check(H5Screate_simple(rank, dims.data(), maxdims.data()), w, "cannot create a dataspace"));
  const Handle dcpl(check(H5Pcreate(H5P_DATASET_CREATE), w, "cannot create a property list"));
  check(H5Pset_chunk(dcpl.get(), rank, chunk.data()), w, "cannot set the chunk size");
  if (options.deflate_level > 0) {
    if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0) {
      fail(w, "deflate is not available");
    }
    check(H5Pset_deflate(dcpl.get(), static_cast<unsigned>(options.deflate_level)), w,
          "cannot set compression");
  }
  const hid_t file_type = type == DType::f64   ? TypeInfo<double>::file()
                          : type == DType::i64 ? TypeInfo<std::int64_t>::file()
                                               : TypeInfo<std::uint8_t>::file();
  const Handle lcpl = intermediate_lcpl(w);
  const std::string name(path);
  Handle id(check(H5Dcreate2(id_.get(), name.c_str(), file_type, space.get(), lcpl.get(),
                             dcpl.get(), H5P_DEFAULT),
                  w, "cannot create the dataset"));
  return Dataset(std::move(id), file_, full);
}

// ---- File -------------------------------------------------------------------------------------

namespace {

// File access properties: the 1.10 format for SWMR files (required to create, open and append to
// them in SWMR mode), the library's defaults otherwise.
Handle access_plist(Format format, const Where& w) {
  Handle fapl(check(H5Pcreate(H5P_FILE_ACCESS), w, "cannot create a property list"));
  if (format == Format::swmr) {
    check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST), w,
          "cannot select the 1.10 file format");
  }
  return fapl;
}

}  // namespace

File File::create(const std::filesystem::path& file, Overwrite overwrite, Format format) {
  silence_hdf5();
  const std::string name = file.string();
  const std::string root = "/";
  const Where w{name, root};
  std::error_code ec;
  if (overwrite == Overwrite::no && std::filesystem::exists(file, ec)) {
    fail(w, "refusing to overwrite an existing file (ask for overwrite explicitly)");
  }
  // EXCL also guards against a file that appeared since the check above.
  const unsigned flags = overwrite == Overwrite::yes ? H5F_ACC_TRUNC : H5F_ACC_EXCL;
  const bool existed = std::filesystem::exists(file, ec);
  const Handle fapl = access_plist(format, w);
  const hid_t id = H5Fcreate(name.c_str(), flags, H5P_DEFAULT, fapl.get());
  if (id < 0) {
    // A create that failed half-way (no space for the superblock) leaves an empty file behind;
    // it is ours only if nothing was there before.
    if (!existed) {
      std::filesystem::remove(file, ec);
    }
    fail(w, "cannot create the file");
  }
  return File(Handle(id), name, false);
}

namespace {

void check_openable(const std::filesystem::path& file, const Where& w) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) {
    fail(w, "no such file");
  }
  if (H5Fis_hdf5(file.string().c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    fail(w, "not an HDF5 file");
  }
}

}  // namespace

File File::open_read_only(const std::filesystem::path& file) {
  silence_hdf5();
  const std::string name = file.string();
  const std::string root = "/";
  const Where w{name, root};
  check_openable(file, w);
  hid_t id = H5Fopen(name.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) {
    // Flags of a SWMR writer (running, or killed): read as a SWMR reader instead. Keep the
    // first error: it is the one that explains a file that is not a SWMR file at all.
    std::string first = take_error_stack();
    const Handle fapl = access_plist(Format::swmr, w);
    id = H5Fopen(name.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, fapl.get());
    if (id < 0) {
      H5Eclear2(H5E_DEFAULT);
      throw InputError(describe(w) + ": cannot open the file (HDF5: " + first + ")");
    }
  }
  return File(Handle(id), name, true);
}

namespace {

// Open for writing with the 1.10-format access properties (what SWMR files need).
hid_t open_for_writing(const std::filesystem::path& file, unsigned flags, bool clear_status_flags,
                       const char* what) {
  silence_hdf5();
  const std::string name = file.string();
  const std::string root = "/";
  const Where w{name, root};
  check_openable(file, w);
  const Handle fapl = access_plist(Format::swmr, w);
  if (clear_status_flags) {
    // The file-access property h5clear sets (HDF5 1.10's H5F_ACS_CLEAR_STATUS_FLAGS_NAME).
    hbool_t clear = 1;
    check(H5Pset(fapl.get(), "clear_status_flags", &clear), w,
          "cannot ask HDF5 to clear the file's status flags");
  }
  const hid_t id = check(H5Fopen(name.c_str(), flags, fapl.get()), w, what);
  if (clear_status_flags) {
    // A SWMR writer that died may have written and indexed data beyond the end of allocation
    // its superblock last recorded: SWMR readers do not check addresses against it, but this
    // open does ("addr overflow" on the first chunk past it). Take the end of allocation up to
    // the file's length, as h5clear --increment does; the data is on disk (SWMR flushes a chunk
    // before the index entry that points at it).
    if (H5Fincrement_filesize(id, 0) < 0) {
      H5Fclose(id);
      fail(w, "cannot extend the end of allocation to the file's length");
    }
  }
  return id;
}

}  // namespace

File File::open_read_write(const std::filesystem::path& file, bool clear_status_flags) {
  return File(
      Handle(open_for_writing(file, H5F_ACC_RDWR, clear_status_flags, "cannot open the file")),
      file.string(), false);
}

File File::open_swmr_append(const std::filesystem::path& file) {
  return File(Handle(open_for_writing(file, H5F_ACC_RDWR | H5F_ACC_SWMR_WRITE, false,
                                      "cannot open the file for SWMR appending")),
              file.string(), false);
}

void File::start_swmr_write() {
  silence_hdf5();
  check(H5Fstart_swmr_write(id_.get()), Where{file_, path_}, "cannot start SWMR writing");
}

void File::publish_as(const std::filesystem::path& dest, Overwrite overwrite) {
  const Where w{dest.string(), "/"};
  if (overwrite == Overwrite::yes) {
    std::error_code ec;
    std::filesystem::rename(file_, dest, ec);
    if (ec) fail(w, "cannot move " + file_ + " into place: " + ec.message());
  } else if (::renameat2(AT_FDCWD, file_.c_str(), AT_FDCWD, dest.c_str(), RENAME_NOREPLACE) != 0) {
    const int err = errno;
    if (err == EEXIST) {
      fail(w, "refusing to overwrite an existing file (it appeared while the run was starting)");
    }
    // Some file systems have no RENAME_NOREPLACE; a hard link refuses an existing name as well.
    if ((err != EINVAL && err != ENOSYS) || ::link(file_.c_str(), dest.c_str()) != 0) {
      fail(w, "cannot move " + file_ + " into place: " + std::strerror(errno));
    }
    ::unlink(file_.c_str());
  }
  file_ = dest.string();
}

void File::flush() {
  silence_hdf5();
  check(H5Fflush(id_.get(), H5F_SCOPE_GLOBAL), Where{file_, path_}, "cannot flush");
}

void File::close() {
  silence_hdf5();
  if (!id_.valid()) {
    return;
  }
  // H5Fclose releases this handle's reference itself, so the handle must forget the id.
  const hid_t id = id_.release();
  check(H5Fclose(id), Where{file_, path_}, "cannot close");
}

bool pad_truncated_file(const std::filesystem::path& file) {
  const std::string name = file.string();
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw InputError("HDF5 file '" + name + "': cannot open it to check its length");
  }
  // Superblock versions 2 and 3 at offset 0 (this project's files have no user block):
  // signature (8 bytes), version, offset size, length size, flags, then base address,
  // extension address, end-of-file address and root object address (offset size each).
  std::array<unsigned char, 48> sb{};
  in.read(reinterpret_cast<char*>(sb.data()), static_cast<std::streamsize>(sb.size()));
  static constexpr unsigned char kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  if (in.gcount() < 48 || std::memcmp(sb.data(), kSignature, 8) != 0 || sb[8] < 2 || sb[8] > 3 ||
      sb[9] != 8) {
    return false;
  }
  const auto u64 = [&](std::size_t at) {
    std::uint64_t v = 0;
    for (int b = 7; b >= 0; --b) v = (v << 8) | sb[at + static_cast<std::size_t>(b)];
    return v;
  };
  const std::uint64_t base = u64(12), stored_eof = u64(28);
  in.close();
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  if (ec || base != 0 || stored_eof <= size) {
    return false;
  }
  std::filesystem::resize_file(file, stored_eof, ec);
  if (ec) {
    throw StorageError("HDF5 file '" + name + "': cannot extend it from " + std::to_string(size) +
                       " to the " + std::to_string(stored_eof) +
                       " bytes its superblock records: " + ec.message());
  }
  return true;
}

void File::close_quietly() noexcept {
  if (!id_.valid()) {
    return;
  }
  const hid_t id = id_.release();
  H5Fclose(id);
  H5Eclear2(H5E_DEFAULT);
}

}  // namespace qusi::model::h5
