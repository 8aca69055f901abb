#pragma once
/// \file
/// The small RAII layer over the HDF5 C API that the writer (hdf5_writer.cpp), the
/// reader (hdf5_reader.cpp), the study writer and reader (study_writer.cpp) and the
/// file-kind probe (result_kind.cpp) share.
///
/// Internal to the output library: included by output/*.cpp only, never by a public
/// header, so that <hdf5.h> does not leak into the rest of pztsim.
///
/// Contract:
///   - Id owns one HDF5 identifier and closes it once, with the function it was
///     given; it moves, never copies.
///   - Every HDF5 call's return code is checked: check(), check_id() and make() call
///     fail(), which throws OutputError "CALL failed for WHAT: <innermost HDF5
///     error message>" and clears the HDF5 error stack.
///   - While an ErrorSilencer is alive, HDF5 prints nothing (no error stack on stderr).
///   - Loc is one location (file, group or dataset) of one file and names what it
///     touches in messages:
///       objects below it            "<path> in '<file>'"              (what)
///       the location itself         "<path> in '<file>'"              (what_here)
///       an attribute read           "<path> attribute <name> in '<file>'"  (what_attr)
///       an attribute written        "<path> in '<file>' attribute <name>"
///     The read_* functions open and read, the write_*/create_* functions create
///     and write; neither kind changes the other's objects.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <hdf5.h>

#include "output/run_record.hpp"

namespace pztsim::output::h5 {

using Closer = herr_t (*)(hid_t);

/// Owns one HDF5 identifier and closes it with the function it was given.
class Id {
 public:
  Id() = default;
  Id(hid_t id, Closer closer) noexcept : id_(id), closer_(closer) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id(Id&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = H5I_INVALID_HID; }
  Id& operator=(Id&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      closer_ = o.closer_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  ~Id() { reset(); }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

  /// Closes now and throws OutputError if the close fails (for files, where
  /// the close is when the data reach the disk). `call` names the close
  /// function in the message, `what` the object.
  void close_checked(const char* call, const std::string& what);

 private:
  /// Closes without throwing (a destructor): a failed close is kept, and the next
  /// failure reported (fail()) names it first, since it is the cause. A write error
  /// can surface at a close: the file's metadata leave the cache when their object
  /// is closed (evict on close, create_file()).
  void reset() noexcept;
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

/// Turns off HDF5's automatic printing of its error stack while alive and
/// restores the previous handler afterwards.
class ErrorSilencer {
 public:
  ErrorSilencer();
  ~ErrorSilencer();
  ErrorSilencer(const ErrorSilencer&) = delete;
  ErrorSilencer& operator=(const ErrorSilencer&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
  bool saved_ = false;
};

/// Throws OutputError "CALL failed for WHAT: <innermost HDF5 error message>"
/// and clears the HDF5 error stack.
[[noreturn]] void fail(const char* call, const std::string& what);

/// Returns `id`, or calls fail() when it is negative.
inline hid_t check_id(hid_t id, const char* call, const std::string& what) {
  if (id < 0) fail(call, what);
  return id;
}
/// Calls fail() when `rc` is negative.
inline void check(herr_t rc, const char* call, const std::string& what) {
  if (rc < 0) fail(call, what);
}
/// check_id() and take ownership.
inline Id make(hid_t id, Closer closer, const char* call, const std::string& what) {
  return Id(check_id(id, call, what), closer);
}

/// A fixed-length, null-terminated UTF-8 string type of `size` bytes (≥ 1).
Id string_type(std::size_t size, const std::string& what);

/// A variable-length UTF-8 string type.
Id vlen_string_type(const std::string& what);

/// A stored type in words, for messages: "float64", "int32", "uint8", "a string", ...
std::string describe_type(hid_t type);

/// The numbers the reader converts to: float64 (stored as float64), int32 and
/// int64 (stored as signed integers of at most that many bits), uint64 (stored as
/// unsigned integers of at most 64 bits).
enum class NumberKind { kDouble, kInt, kLong, kUint64 };

/// One location (the file's root, a group or a dataset) of one file; see the
/// contract above for the names it gives in messages. Does not own `id`; `file`
/// must outlive it.
class Loc {
 public:
  Loc(hid_t id, std::string path, const std::string& file) : id_(id), path_(std::move(path)), file_(&file) {}

  hid_t id() const { return id_; }
  const std::string& path() const { return path_; }
  const std::string& file() const { return *file_; }
  std::string child(const std::string& name) const { return (path_ == "/" ? "/" : path_ + "/") + name; }
  std::string what(const std::string& name) const { return child(name) + " in '" + *file_ + "'"; }
  std::string what_here() const { return path_ + " in '" + *file_ + "'"; }
  std::string what_attr(const std::string& name) const { return path_ + " attribute " + name + " in '" + *file_ + "'"; }
  /// The location of the object `id`, the child `name` of this one.
  Loc at(const Id& id, const std::string& name) const { return Loc(id.get(), child(name), *file_); }

  // --- reading ------------------------------------------------------------------
  bool has_attr(const std::string& name) const;
  bool has_link(const std::string& name) const;
  Id open_attr(const std::string& name) const;
  Id open_group(const std::string& name) const;
  Id open_dataset(const std::string& name) const;

  /// A string attribute, scalar or 1-D array of fixed- or variable-length strings
  /// (another type or a higher rank: OutputError).
  std::vector<std::string> read_strings(const std::string& name) const;
  /// A string attribute that holds exactly one string.
  std::string read_string(const std::string& name) const;
  /// Scalar attributes (one value) of a stored type that converts without loss
  /// (NumberKind), else OutputError "WHAT is int32, expected float64".
  double read_double(const std::string& name) const;
  long read_long(const std::string& name) const;
  int read_int(const std::string& name) const;
  std::uint64_t read_uint64(const std::string& name) const;
  /// A 1-D (or scalar) attribute of unsigned integers that convert to uint64 without loss.
  std::vector<std::uint64_t> read_uint64s(const std::string& name) const;
  /// A 1-D (or scalar) float64 attribute.
  std::vector<double> read_double_attrs(const std::string& name) const;

  /// A whole float64 dataset of rank `rank` (other types and ranks: OutputError);
  /// `dims` receives the shape.
  /// With `keep_open`, the dataset stays open there (to read its attributes).
  std::vector<double> read_doubles(const std::string& name, int rank, std::vector<hsize_t>& dims,
                                   Id* keep_open = nullptr) const;
  std::vector<double> read_doubles1(const std::string& name) const;
  std::vector<int> read_ints1(const std::string& name) const;

  // --- writing ------------------------------------------------------------------
  void write_string(const std::string& name, const std::string& value) const;
  void write_strings(const std::string& name, const std::vector<std::string>& values) const;
  void write_scalar(const std::string& name, hid_t file_type, hid_t mem_type, const void* value) const;
  void write_double(const std::string& name, double v) const;
  void write_int(const std::string& name, int v) const;
  void write_long(const std::string& name, long v) const;
  void write_uint64(const std::string& name, std::uint64_t v) const;
  /// A 1-D uint64 attribute.
  void write_uint64s(const std::string& name, const std::vector<std::uint64_t>& v) const;
  /// A 1-D float64 attribute.
  void write_double_attrs(const std::string& name, const std::vector<double>& v) const;

  Id create_group(const std::string& name, hid_t gcpl = H5P_DEFAULT) const;
  /// Creates a contiguous dataset of the given shape and writes `data`.
  Id write_dataset(const std::string& name, hid_t file_type, hid_t mem_type, std::vector<hsize_t> dims,
                   const void* data) const;
  /// A float64 dataset with a scalar string attribute `units`.
  Id write_doubles(const std::string& name, const std::vector<double>& v, std::vector<hsize_t> dims,
                   const std::string& units) const;
  /// The same with one unit per column (or per entry), stored as a string array.
  Id write_doubles(const std::string& name, const std::vector<double>& v, std::vector<hsize_t> dims,
                   const std::vector<std::string>& units) const;
  /// A 1-D int32 dataset with a scalar string attribute `units`.
  void write_ints(const std::string& name, const std::vector<int>& v, const std::string& units) const;

 private:
  void read_scalar(const std::string& name, NumberKind kind, hid_t mem_type, void* value) const;
  template <class T>
  std::vector<T> read_dataset(const std::string& name, NumberKind kind, hid_t mem_type, int rank,
                              std::vector<hsize_t>& dims, Id* keep_open) const;

  hid_t id_;
  std::string path_;
  const std::string* file_;
};

// --- files ----------------------------------------------------------------------

/// Creates (truncates) `path` for writing, as every writer of output/ does: the HDF5
/// 1.8 file format (H5Pset_libver_bounds(V18, V18): readable by HDF5 >= 1.8, and
/// attributes larger than 64 KiB stored densely), H5F_CLOSE_SEMI (closing the file
/// fails while an object of it is open) and metadata in 64 KiB blocks.
Id create_file(const std::string& path);
/// Opens `path` read-only.
Id open_file(const std::string& path);

/// The root attributes of every result file: software_version (pztsim's version
/// when info's is empty), scenario, scenario_file, created_utc (now when info's is
/// empty) and format_version (kHdf5FormatVersion).
void write_file_info(const Loc& root, const FileInfo& info);
/// Throws OutputError unless the root attribute format_version is kHdf5FormatVersion.
void check_format_version(const Loc& root);

/// Opens `p` and fsyncs it; OutputError "fsync failed for 'P': <reason>".
void fsync_file(const std::filesystem::path& p);

}  // namespace pztsim::output::h5
