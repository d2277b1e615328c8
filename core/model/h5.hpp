// The HDF5 adapter: the only place in the project that includes an HDF5 header (STYLE.md
// "Optional heavy dependencies live in adapter files"). Everything that reads or writes HDF5 —
// forcing fields, run output and restart, coastline files — goes through these types.
//
// Model: a File is the root Group; Groups hold Groups and Datasets; Files, Groups and Datasets
// are Objects, which carry attributes. Paths are HDF5 paths: "a/b" is relative to the group it
// is used on, "/a/b" starts at the file root. Arrays are row-major (C order, like numpy), with a
// Shape listing the extent of each dimension (empty for a scalar).
//
// Handles are RAII (reference-counted HDF5 identifiers; copies share the object). Closing a File
// closes its own identifier: HDF5 keeps the file open until the last Group or Dataset obtained
// from it is destroyed as well (the library's "weak" close degree).
//
// Errors: every failure throws qusi::InputError whose message names the file and the object path
// (and the attribute, where one is involved) and appends HDF5's own error stack. HDF5's automatic
// printing of that stack to stderr is switched off (the library never prints). Misuse of the API
// (a value count that does not match the shape, a zero chunk size) throws std::invalid_argument.
//
// Element types: double (written as IEEE 64-bit little-endian), std::int64_t (64-bit signed) and
// std::uint8_t. Reading as double accepts any floating-point or integer dataset (HDF5 converts;
// integers beyond 2^53 round); reading as int64 accepts integer datasets other than unsigned
// 64-bit; reading as uint8 accepts unsigned 8-bit datasets only, so no integer read clips and no
// floating-point value is truncated to an integer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace qusi::model::h5 {

/// Extent of each dimension, slowest-varying first (numpy's shape). Empty for a scalar.
using Shape = std::vector<std::size_t>;

/// Number of elements in an array of this shape (1 for a scalar).
std::size_t element_count(const Shape& shape) noexcept;

/// Values in row-major order together with their shape.
template <class T>
struct Array {
  std::vector<T> values;
  Shape shape;
};

/// Element types a dataset can be created with.
enum class DType : std::uint8_t { f64, i64, u8 };

/// Whether File::create may replace an existing file.
enum class Overwrite : bool { no = false, yes = true };

/// A reference-counted HDF5 identifier; closes (decrements) on destruction.
class Handle {
 public:
  Handle() noexcept = default;
  /// Takes ownership of one reference to id (a negative id makes an empty handle).
  explicit Handle(std::int64_t id) noexcept : id_(id) {}
  Handle(const Handle& other) noexcept;
  Handle(Handle&& other) noexcept;
  Handle& operator=(Handle other) noexcept;
  ~Handle();

  std::int64_t get() const noexcept { return id_; }
  bool valid() const noexcept { return id_ >= 0; }
  /// Drops this reference; the handle becomes empty.
  void reset() noexcept;
  /// Gives up ownership without releasing: returns the id and leaves the handle empty.
  std::int64_t release() noexcept { return std::exchange(id_, -1); }

 private:
  std::int64_t id_ = -1;
};

/// Anything that carries attributes: the file root, a group, a dataset.
class Object {
 public:
  /// File name as given when the file was created or opened.
  const std::string& file_name() const noexcept { return file_; }
  /// Absolute path of this object inside the file ("/" for the root).
  const std::string& path() const noexcept { return path_; }

  bool has_attribute(std::string_view name) const;

  /// Write an attribute, replacing any attribute of the same name (whatever its type).
  /// Strings are stored as variable-length UTF-8 (h5py reads them as str).
  void write_attribute(std::string_view name, double value);
  void write_attribute(std::string_view name, std::int64_t value);
  void write_attribute(std::string_view name, int value) {
    write_attribute(name, static_cast<std::int64_t>(value));
  }
  void write_attribute(std::string_view name, std::string_view value);
  void write_attribute(std::string_view name, const char* value) {
    write_attribute(name, std::string_view(value));
  }
  /// A 1-D array of doubles (length 0 allowed).
  void write_attribute(std::string_view name, std::span<const double> values);

  /// Read an attribute. T is double, std::int64_t, std::string (fixed or variable length) or
  /// std::vector<double> (a scalar or 1-D attribute). A double or int64 attribute must hold
  /// exactly one value (scalar or shape [1]).
  template <class T>
  T read_attribute(std::string_view name) const;

 protected:
  Object() = default;
  Object(Handle id, std::string file, std::string path)
      : id_(std::move(id)), file_(std::move(file)), path_(std::move(path)) {}

  Handle id_;
  std::string file_;
  std::string path_;
};

/// Options of an extensible dataset (unlimited first dimension).
struct ExtensibleOptions {
  std::size_t chunk_rows = 64;  ///< rows per chunk (> 0)
  int deflate_level = 0;        ///< 0: uncompressed; 1-9: gzip level (1-4 are the sensible ones)
};

class Dataset : public Object {
 public:
  Dataset() = default;

  Shape shape() const;
  /// Extent of the first dimension (0 for a scalar).
  std::size_t rows() const { return shape_first(); }
  /// Whether the first dimension is unlimited (created by Group::create_extensible).
  bool extensible() const;

  /// The whole dataset. T is double, std::int64_t or std::uint8_t (see the file comment for the
  /// conversions accepted).
  template <class T>
  Array<T> read() const;
  /// As read(), but the dataset must have the given rank.
  template <class T>
  Array<T> read(std::size_t expected_rank) const;
  /// Rows [begin, end) of the first dimension; requires begin <= end <= rows() and rank >= 1.
  template <class T>
  Array<T> read_rows(std::size_t begin, std::size_t end) const;

  /// Append whole rows to an extensible dataset: values.size() must be a multiple of the number
  /// of elements per row, and the dataset's element type must be the type appended.
  void append(std::span<const double> values);
  void append(std::span<const std::int64_t> values);
  void append(std::span<const std::uint8_t> values);
  /// Shrink (or grow, filling with zeros) an extensible dataset to the given number of rows,
  /// e.g. to drop frames written after the one a run restarts from.
  void resize_rows(std::size_t rows);

 private:
  friend class Group;
  using Object::Object;
  std::size_t shape_first() const;
  template <class T>
  void append_impl(std::span<const T> values);
};

class Group : public Object {
 public:
  Group() = default;

  /// Whether a link of that path resolves to an object. Never throws for missing intermediate
  /// groups (or for intermediate components that are datasets): the answer is then false.
  bool exists(std::string_view path) const;

  /// Create a group and any missing intermediate groups; an existing group of that path is an
  /// error. require_group opens it if it exists and creates it otherwise.
  Group create_group(std::string_view path);
  Group require_group(std::string_view path);
  Group open_group(std::string_view path) const;
  Dataset open_dataset(std::string_view path) const;
  /// Names of the direct children (groups and datasets), sorted.
  std::vector<std::string> child_names() const;

  /// Write a whole array as a new dataset (missing intermediate groups are created). values
  /// must hold element_count(shape) values; an existing object of that path is an error.
  Dataset write_dataset(std::string_view path, std::span<const double> values, const Shape& shape);
  Dataset write_dataset(std::string_view path, std::span<const std::int64_t> values,
                        const Shape& shape);
  Dataset write_dataset(std::string_view path, std::span<const std::uint8_t> values,
                        const Shape& shape);

  /// Create an empty dataset with an unlimited first dimension and fixed inner dimensions
  /// (inner_shape may be empty: a 1-D series), chunked by options.chunk_rows rows.
  Dataset create_extensible(std::string_view path, DType type, const Shape& inner_shape,
                            const ExtensibleOptions& options = {});

  /// open_dataset(path).read<T>(), and the rank-checked variant.
  template <class T>
  Array<T> read(std::string_view path) const {
    return open_dataset(path).read<T>();
  }
  template <class T>
  Array<T> read(std::string_view path, std::size_t expected_rank) const {
    return open_dataset(path).read<T>(expected_rank);
  }

 protected:
  using Object::Object;
  std::string child_path(std::string_view path) const;

 private:
  template <class T>
  Dataset write_impl(std::string_view path, std::span<const T> values, const Shape& shape);
};

/// An open HDF5 file; as a Group it is the root group "/".
class File : public Group {
 public:
  File() = default;

  /// Create a new file for reading and writing. An existing file is refused (the message names
  /// it) unless overwrite is Overwrite::yes, which truncates it.
  static File create(const std::filesystem::path& file, Overwrite overwrite = Overwrite::no);
  static File open_read_only(const std::filesystem::path& file);
  static File open_read_write(const std::filesystem::path& file);

  bool read_only() const noexcept { return read_only_; }
  /// Write everything buffered to disk, so that the file opens correctly if the process dies.
  void flush();
  /// Close this handle, reporting any error (the destructor closes silently). Idempotent.
  void close();

 private:
  File(Handle id, std::string file, bool read_only)
      : Group(std::move(id), std::move(file), "/"), read_only_(read_only) {}
  bool read_only_ = false;
};

}  // namespace qusi::model::h5
