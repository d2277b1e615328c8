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

/// On-disk format of a new file. `compatible` is the oldest format that holds the data (readable
/// by every HDF5 1.8+ tool). `swmr` is the 1.10 format (superblock 3, extensible-array chunk
/// indices, checksummed metadata) that single-writer/multiple-reader mode needs: with it a
/// writer orders its metadata flushes so that the bytes on disk are a consistent file at every
/// instant, which is what lets a run's output survive SIGKILL and be read while it grows.
enum class Format : std::uint8_t { compatible, swmr };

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
  /// The shape of an attribute (empty for a scalar), read without its values: a reader of an
  /// untrusted file bounds the element count before it reads them.
  Shape attribute_shape(std::string_view name) const;

  /// Forget this handle without closing it, so that HDF5 writes nothing more to the file: after
  /// a failed write (a full disk), closing would flush metadata that may point at the data whose
  /// write failed. The file on disk stays as the last successful write left it (with SWMR
  /// ordering, a consistent file); the process must not reopen it.
  void abandon() noexcept { id_.release(); }

  /// Write an attribute, replacing any attribute of the same name (whatever its type).
  /// Strings are stored as fixed-length, NUL-terminated UTF-8 (netCDF reads them as text
  /// attributes, h5py as bytes): a corrupt variable-length string sends libhdf5 1.10 into its
  /// global heap, where it can crash, while a fixed-length one is plain bytes.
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
  /// A 1-D array of unsigned bytes (CF's flag_values of a uint8 variable, which must share its
  /// type).
  void write_attribute(std::string_view name, std::span<const std::uint8_t> values);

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
  /// The block of `count` elements per dimension starting at `start` (both of the dataset's
  /// rank; start + count within the shape), as doubles (any floating-point or integer type).
  /// The result's shape is count.
  Array<double> read_block(const Shape& start, const Shape& count) const;
  /// A short numpy-like name of the stored element type: "float32", "int16", "uint8", "string",
  /// "compound", ...
  std::string element_type() const;

  /// Append whole rows to an extensible dataset: values.size() must be a multiple of the number
  /// of elements per row, and the dataset's element type must be the type appended.
  void append(std::span<const double> values);
  void append(std::span<const std::int64_t> values);
  void append(std::span<const std::uint8_t> values);
  /// Shrink (or grow, filling with zeros) an extensible dataset to the given number of rows,
  /// e.g. to drop frames written after the one a run restarts from.
  void resize_rows(std::size_t rows);

  // netCDF-4 dimensions are HDF5 dimension scales (the H5DS API of libhdf5's high-level
  // library): a variable's k-th dimension is the scale attached to its axis k, and the
  // dimension's name is the scale's dataset name. netCDF-C looks for a variable's scales in the
  // variable's group and its ancestors only, so a scale and the datasets it is attached to
  // belong in one group (or the scale in an ancestor).

  /// Make this 1-D dataset a netCDF coordinate variable: a dimension scale named after the
  /// dataset (its last path component).
  void make_coordinate();
  /// Attach `scale` (a dimension scale: make_coordinate or Group::create_dimension) as the
  /// dimension of axis `axis` of this dataset; axis < rank.
  void attach_dimension(std::size_t axis, const Dataset& scale);
  /// Whether this dataset is a dimension scale.
  bool is_dimension_scale() const;
  /// The names of the dimensions attached to each axis (the scale's dataset name; empty where
  /// none is attached). Several scales on one axis: the first.
  std::vector<std::string> dimension_names() const;
  /// The absolute paths of the dimension scales attached to each axis (empty where none is
  /// attached; several scales on one axis: the first), to open with File::open_dataset.
  std::vector<std::string> dimension_scale_paths() const;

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
  /// Unlink the object at that path (a group with everything in it); the space it took is not
  /// reclaimed (HDF5 does not shrink files). A missing path is an error.
  void remove(std::string_view path);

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

  /// A netCDF dimension without a coordinate variable, as netCDF-C writes one: a 1-D dimension
  /// scale dataset `name` in this group whose scale name marks it as "a netCDF dimension but not
  /// a netCDF variable" (netCDF and h5netcdf then hide the dataset and keep the dimension). It
  /// holds no data (storage is never allocated). length: its extent; unlimited: an extensible
  /// dimension whose length readers take as the longest of the datasets attached to it (it stays
  /// at `length` itself).
  Dataset create_dimension(std::string_view name, std::size_t length, bool unlimited);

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

/// Make a file whose last writes failed for lack of space openable again: HDF5 refuses a file
/// shorter than the end-of-allocation address its superblock records ("truncated file"), and a
/// writer that ran out of space leaves exactly that. The file is extended to that address with
/// zeros (a sparse extension, which needs no free blocks), space that no complete object refers
/// to. Only for superblock versions 2 and 3 (the SWMR format); other files are left alone.
/// Returns whether the file was extended.
bool pad_truncated_file(const std::filesystem::path& file);

/// An open HDF5 file; as a Group it is the root group "/".
class File : public Group {
 public:
  File() = default;

  /// Create a new file for reading and writing. An existing file is refused (the message names
  /// it) unless overwrite is Overwrite::yes, which truncates it.
  static File create(const std::filesystem::path& file, Overwrite overwrite = Overwrite::no,
                     Format format = Format::compatible);
  /// Open for reading. A file whose writer is still running in SWMR mode, or died in it, carries
  /// "open for write" flags in its superblock that refuse a plain open; it is then opened as a
  /// SWMR reader, which sees every object as of the writer's last flush.
  static File open_read_only(const std::filesystem::path& file);
  /// Open for writing. clear_status_flags: accept (and clear) the "open for write" flags left by
  /// a writer that died, as h5clear does; only for a private copy no other process writes.
  static File open_read_write(const std::filesystem::path& file, bool clear_status_flags = false);
  /// Open a Format::swmr file for appending in SWMR mode (no object can be created or deleted).
  static File open_swmr_append(const std::filesystem::path& file);

  bool read_only() const noexcept { return read_only_; }
  /// Switch a file created with Format::swmr to SWMR writing: from here on objects can only be
  /// appended to, and every flush leaves a file that readers (and a crash) see consistent.
  void start_swmr_write();
  /// Give this open file (made under a private name) its public name, atomically: readers find
  /// no file under dest until the call returns, then the whole file. Overwrite::no refuses a dest
  /// that exists (even one that appeared since the writer checked); Overwrite::yes replaces it.
  /// Messages name dest from here on. Why: HDF5 1.10's H5Fstart_swmr_write drops and retakes
  /// the file's lock, and a reader that opens the file in that instant makes it fail; a file
  /// published only once it is in SWMR mode leaves no such instant.
  void publish_as(const std::filesystem::path& dest, Overwrite overwrite);
  /// Write everything buffered to disk. In SWMR mode the file on disk is consistent at every
  /// instant; otherwise only after a flush returns (a crash during one can corrupt the file).
  void flush();
  /// Close this handle, reporting any error (the destructor closes silently). Idempotent.
  void close();
  /// Close this handle and ignore errors (cleaning up after a failure that is being reported).
  void close_quietly() noexcept;

 private:
  File(Handle id, std::string file, bool read_only)
      : Group(std::move(id), std::move(file), "/"), read_only_(read_only) {}
  bool read_only_ = false;
};

}  // namespace qusi::model::h5
