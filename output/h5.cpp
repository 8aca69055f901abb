#include "output/h5.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "output/hdf5_writer.hpp"
#include "pztsim/version.hpp"

namespace pztsim::output::h5 {

namespace {
herr_t innermost_message(unsigned n, const H5E_error2_t* err, void* client) {
  auto* out = static_cast<std::string*>(client);
  if (n == 0 && err != nullptr) {
    // Walked upward: entry 0 is where the error was first detected.
    std::string s = err->desc != nullptr ? err->desc : "";
    if (err->func_name != nullptr && *err->func_name != '\0') s += " (in " + std::string(err->func_name) + ")";
    // HDF5's own text can hold line breaks (a ctime() in the middle of a write
    // error): an error message stays on one line.
    for (char& c : s)
      if (c == '\n' || c == '\r') c = ' ';
    *out = s;
  }
  return 0;
}
/// The first close in a destructor (Id::reset) that failed since the last fail():
/// its innermost HDF5 message.
thread_local std::string failed_close;
}  // namespace

void fail(const char* call, const std::string& what) {
  std::string detail;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_message, &detail);
  H5Eclear2(H5E_DEFAULT);
  std::string msg = std::string(call) + " failed for " + what;
  if (!failed_close.empty()) {
    msg += ": " + failed_close + " (at the close of an object before it)";
    failed_close.clear();
    if (!detail.empty()) msg += "; then: " + detail;
  } else if (!detail.empty()) {
    msg += ": " + detail;
  }
  throw OutputError(msg);
}

void Id::reset() noexcept {
  if (id_ >= 0 && closer_ && closer_(id_) < 0) {
    try {
      if (failed_close.empty()) {
        std::string detail;
        H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_message, &detail);
        failed_close = detail.empty() ? std::string("a close failed") : detail;
      }
    } catch (...) {  // out of memory: the failure is reported without its cause
    }
    H5Eclear2(H5E_DEFAULT);
  }
  id_ = H5I_INVALID_HID;
}

void Id::close_checked(const char* call, const std::string& what) {
  if (id_ < 0) return;
  const hid_t id = id_;
  id_ = H5I_INVALID_HID;
  if (closer_ == nullptr || closer_(id) < 0) fail(call, what);
}

ErrorSilencer::ErrorSilencer() {
  if (H5Eget_auto2(H5E_DEFAULT, &func_, &data_) >= 0) saved_ = true;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

ErrorSilencer::~ErrorSilencer() {
  if (saved_) H5Eset_auto2(H5E_DEFAULT, func_, data_);
}

Id string_type(std::size_t size, const std::string& what) {
  Id t = make(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy", what);
  check(H5Tset_size(t.get(), std::max<std::size_t>(size, 1)), "H5Tset_size", what);
  check(H5Tset_strpad(t.get(), H5T_STR_NULLTERM), "H5Tset_strpad", what);
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), "H5Tset_cset", what);
  return t;
}

Id vlen_string_type(const std::string& what) {
  Id t = make(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy", what);
  check(H5Tset_size(t.get(), H5T_VARIABLE), "H5Tset_size", what);
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), "H5Tset_cset", what);
  return t;
}

std::string describe_type(hid_t type) {
  const std::size_t bits = 8 * H5Tget_size(type);
  switch (H5Tget_class(type)) {
    case H5T_INTEGER:
      return std::string(H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int") + std::to_string(bits);
    case H5T_FLOAT:
      return "float" + std::to_string(bits);
    case H5T_STRING:
      return "a string";
    case H5T_COMPOUND:
      return "a compound";
    case H5T_ENUM:
      return "an enum";
    case H5T_ARRAY:
      return "an array type";
    case H5T_VLEN:
      return "a variable-length sequence";
    default:
      return "a type that is not a number";
  }
}

namespace {

/// Whether data of the stored `type` convert to `want` without loss: a float64
/// for kDouble, a signed integer of at most 32 (kInt) or 64 (kLong) bits.
bool type_fits(hid_t type, NumberKind want) {
  const H5T_class_t c = H5Tget_class(type);
  const std::size_t size = H5Tget_size(type);
  if (want == NumberKind::kDouble) return c == H5T_FLOAT && size == 8;
  if (want == NumberKind::kUint64) return c == H5T_INTEGER && H5Tget_sign(type) == H5T_SGN_NONE && size <= 8;
  const std::size_t max = want == NumberKind::kInt ? 4 : 8;
  return c == H5T_INTEGER && H5Tget_sign(type) == H5T_SGN_2 && size <= max;
}

const char* kind_name(NumberKind k) {
  switch (k) {
    case NumberKind::kDouble:
      return "float64";
    case NumberKind::kInt:
      return "int32";
    case NumberKind::kLong:
      return "int64";
    case NumberKind::kUint64:
      return "uint64";
  }
  return "";
}

void check_type(hid_t type, NumberKind want, const std::string& what) {
  if (!type_fits(type, want)) throw OutputError(what + " is " + describe_type(type) + ", expected " + kind_name(want));
}

}  // namespace

// ===========================================================================
// Loc: reading
// ===========================================================================

bool Loc::has_attr(const std::string& name) const {
  const htri_t e = H5Aexists(id_, name.c_str());
  check(e, "H5Aexists", what_attr(name));
  return e > 0;
}

bool Loc::has_link(const std::string& name) const {
  const htri_t e = H5Lexists(id_, name.c_str(), H5P_DEFAULT);
  check(e, "H5Lexists", what(name));
  return e > 0;
}

Id Loc::open_attr(const std::string& name) const {
  return make(H5Aopen(id_, name.c_str(), H5P_DEFAULT), H5Aclose, "H5Aopen", what_attr(name));
}

Id Loc::open_group(const std::string& name) const {
  return make(H5Gopen2(id_, name.c_str(), H5P_DEFAULT), H5Gclose, "H5Gopen2", what(name));
}

Id Loc::open_dataset(const std::string& name) const {
  return make(H5Dopen2(id_, name.c_str(), H5P_DEFAULT), H5Dclose, "H5Dopen2", what(name));
}

std::vector<std::string> Loc::read_strings(const std::string& name) const {
  const std::string w = what_attr(name);
  Id a = open_attr(name);
  Id type = make(H5Aget_type(a.get()), H5Tclose, "H5Aget_type", w);
  Id space = make(H5Aget_space(a.get()), H5Sclose, "H5Aget_space", w);
  const hssize_t npoints = H5Sget_simple_extent_npoints(space.get());
  if (npoints < 0) fail("H5Sget_simple_extent_npoints", w);
  const auto n = static_cast<std::size_t>(npoints);
  if (H5Tget_class(type.get()) != H5T_STRING) throw OutputError(w + " is not a string");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) fail("H5Sget_simple_extent_ndims", w);
  if (rank > 1)
    throw OutputError(w + " has rank " + std::to_string(rank) + ", expected a string or a 1-D array of them");
  std::vector<std::string> out;
  out.reserve(n);
  const htri_t vlen = H5Tis_variable_str(type.get());
  check(vlen, "H5Tis_variable_str", w);
  if (vlen > 0) {
    Id mem = make(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy", w);
    check(H5Tset_size(mem.get(), H5T_VARIABLE), "H5Tset_size", w);
    check(H5Tset_cset(mem.get(), H5Tget_cset(type.get())), "H5Tset_cset", w);
    std::vector<char*> buf(std::max<std::size_t>(n, 1), nullptr);
    check(H5Aread(a.get(), mem.get(), buf.data()), "H5Aread", w);
    for (std::size_t i = 0; i < n; ++i) out.emplace_back(buf[i] != nullptr ? buf[i] : "");
    check(H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, buf.data()), "H5Dvlen_reclaim", w);
  } else {
    const std::size_t size = H5Tget_size(type.get());
    if (size == 0) fail("H5Tget_size", w);
    const H5T_str_t pad = H5Tget_strpad(type.get());
    std::vector<char> buf(std::max<std::size_t>(n, 1) * size, '\0');
    check(H5Aread(a.get(), type.get(), buf.data()), "H5Aread", w);
    for (std::size_t i = 0; i < n; ++i) {
      const char* p = buf.data() + i * size;
      std::size_t len = 0;
      while (len < size && p[len] != '\0') ++len;
      if (pad == H5T_STR_SPACEPAD)
        while (len > 0 && p[len - 1] == ' ') --len;
      out.emplace_back(p, len);
    }
  }
  return out;
}

std::string Loc::read_string(const std::string& name) const {
  auto v = read_strings(name);
  if (v.size() != 1) throw OutputError(what_attr(name) + " holds " + std::to_string(v.size()) + " strings, expected 1");
  return v.front();
}

void Loc::read_scalar(const std::string& name, NumberKind kind, hid_t mem_type, void* value) const {
  const std::string w = what_attr(name);
  Id a = open_attr(name);
  Id type = make(H5Aget_type(a.get()), H5Tclose, "H5Aget_type", w);
  check_type(type.get(), kind, w);
  Id space = make(H5Aget_space(a.get()), H5Sclose, "H5Aget_space", w);
  if (H5Sget_simple_extent_npoints(space.get()) != 1) throw OutputError(w + " is not a scalar");
  check(H5Aread(a.get(), mem_type, value), "H5Aread", w);
}

double Loc::read_double(const std::string& name) const {
  double v{};
  read_scalar(name, NumberKind::kDouble, H5T_NATIVE_DOUBLE, &v);
  return v;
}
long Loc::read_long(const std::string& name) const {
  long v{};
  read_scalar(name, NumberKind::kLong, H5T_NATIVE_LONG, &v);
  return v;
}
int Loc::read_int(const std::string& name) const {
  int v{};
  read_scalar(name, NumberKind::kInt, H5T_NATIVE_INT, &v);
  return v;
}
std::uint64_t Loc::read_uint64(const std::string& name) const {
  std::uint64_t v{};
  read_scalar(name, NumberKind::kUint64, H5T_NATIVE_UINT64, &v);
  return v;
}

namespace {

/// A 1-D (or scalar) numeric attribute read as `mem_type`, its stored type checked.
template <class T>
std::vector<T> read_attr_array(hid_t loc, const std::string& name, NumberKind kind, hid_t mem_type,
                               const std::string& w) {
  Id a = make(H5Aopen(loc, name.c_str(), H5P_DEFAULT), H5Aclose, "H5Aopen", w);
  {
    Id type = make(H5Aget_type(a.get()), H5Tclose, "H5Aget_type", w);
    check_type(type.get(), kind, w);
  }
  Id space = make(H5Aget_space(a.get()), H5Sclose, "H5Aget_space", w);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) fail("H5Sget_simple_extent_ndims", w);
  if (rank > 1) throw OutputError(w + " has rank " + std::to_string(rank) + ", expected a 1-D array");
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) fail("H5Sget_simple_extent_npoints", w);
  std::vector<T> out(static_cast<std::size_t>(n));
  if (n > 0) check(H5Aread(a.get(), mem_type, out.data()), "H5Aread", w);
  return out;
}

/// A 1-D attribute of `n` values of `mem_type`, stored as `file_type`.
void write_attr_array(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type, std::size_t n,
                      const void* data, const std::string& w) {
  const hsize_t dims[1] = {n};
  Id space = make(H5Screate_simple(1, dims, nullptr), H5Sclose, "H5Screate_simple", w);
  Id a =
      make(H5Acreate2(loc, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, "H5Acreate2", w);
  if (n > 0) check(H5Awrite(a.get(), mem_type, data), "H5Awrite", w);
}

}  // namespace

std::vector<std::uint64_t> Loc::read_uint64s(const std::string& name) const {
  return read_attr_array<std::uint64_t>(id_, name, NumberKind::kUint64, H5T_NATIVE_UINT64, what_attr(name));
}

std::vector<double> Loc::read_double_attrs(const std::string& name) const {
  return read_attr_array<double>(id_, name, NumberKind::kDouble, H5T_NATIVE_DOUBLE, what_attr(name));
}

template <class T>
std::vector<T> Loc::read_dataset(const std::string& name, NumberKind kind, hid_t mem_type, int rank,
                                 std::vector<hsize_t>& dims, Id* keep_open) const {
  const std::string w = what(name);
  Id d = open_dataset(name);
  {
    Id type = make(H5Dget_type(d.get()), H5Tclose, "H5Dget_type", w);
    check_type(type.get(), kind, w);
  }
  Id space = make(H5Dget_space(d.get()), H5Sclose, "H5Dget_space", w);
  const int r = H5Sget_simple_extent_ndims(space.get());
  if (r < 0) fail("H5Sget_simple_extent_ndims", w);
  if (r != rank) throw OutputError(w + " has rank " + std::to_string(r) + ", expected " + std::to_string(rank));
  dims.assign(static_cast<std::size_t>(rank), 0);
  check(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), "H5Sget_simple_extent_dims", w);
  std::size_t total = 1;
  for (const hsize_t n : dims) total *= static_cast<std::size_t>(n);
  std::vector<T> v(total);
  if (total > 0) check(H5Dread(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "H5Dread", w);
  if (keep_open != nullptr) *keep_open = std::move(d);
  return v;
}

std::vector<double> Loc::read_doubles(const std::string& name, int rank, std::vector<hsize_t>& dims,
                                      Id* keep_open) const {
  return read_dataset<double>(name, NumberKind::kDouble, H5T_NATIVE_DOUBLE, rank, dims, keep_open);
}

std::vector<double> Loc::read_doubles1(const std::string& name) const {
  std::vector<hsize_t> dims;
  return read_dataset<double>(name, NumberKind::kDouble, H5T_NATIVE_DOUBLE, 1, dims, nullptr);
}

std::vector<int> Loc::read_ints1(const std::string& name) const {
  std::vector<hsize_t> dims;
  return read_dataset<int>(name, NumberKind::kInt, H5T_NATIVE_INT, 1, dims, nullptr);
}

// ===========================================================================
// Loc: writing
// ===========================================================================

void Loc::write_string(const std::string& name, const std::string& value) const {
  const std::string w = what_here() + " attribute " + name;
  Id type = string_type(value.size() + 1, w);
  Id space = make(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate", w);
  Id a =
      make(H5Acreate2(id_, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, "H5Acreate2", w);
  std::vector<char> buf(value.size() + 1, '\0');
  std::copy(value.begin(), value.end(), buf.begin());
  check(H5Awrite(a.get(), type.get(), buf.data()), "H5Awrite", w);
}

void Loc::write_strings(const std::string& name, const std::vector<std::string>& values) const {
  const std::string w = what_here() + " attribute " + name;
  std::size_t len = 1;
  for (const auto& v : values) len = std::max(len, v.size() + 1);
  Id type = string_type(len, w);
  const hsize_t dims[1] = {values.size()};
  Id space = make(H5Screate_simple(1, dims, nullptr), H5Sclose, "H5Screate_simple", w);
  Id a =
      make(H5Acreate2(id_, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, "H5Acreate2", w);
  std::vector<char> buf(std::max<std::size_t>(values.size(), 1) * len, '\0');
  for (std::size_t i = 0; i < values.size(); ++i)
    std::copy(values[i].begin(), values[i].end(), buf.begin() + static_cast<std::ptrdiff_t>(i * len));
  check(H5Awrite(a.get(), type.get(), buf.data()), "H5Awrite", w);
}

void Loc::write_scalar(const std::string& name, hid_t file_type, hid_t mem_type, const void* value) const {
  const std::string w = what_here() + " attribute " + name;
  Id space = make(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate", w);
  Id a =
      make(H5Acreate2(id_, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, "H5Acreate2", w);
  check(H5Awrite(a.get(), mem_type, value), "H5Awrite", w);
}

void Loc::write_double(const std::string& name, double v) const {
  write_scalar(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v);
}
void Loc::write_int(const std::string& name, int v) const { write_scalar(name, H5T_STD_I32LE, H5T_NATIVE_INT, &v); }
void Loc::write_long(const std::string& name, long v) const { write_scalar(name, H5T_STD_I64LE, H5T_NATIVE_LONG, &v); }
void Loc::write_uint64(const std::string& name, std::uint64_t v) const {
  write_scalar(name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &v);
}

void Loc::write_uint64s(const std::string& name, const std::vector<std::uint64_t>& v) const {
  write_attr_array(id_, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, v.size(), v.data(), what_here() + " attribute " + name);
}

void Loc::write_double_attrs(const std::string& name, const std::vector<double>& v) const {
  write_attr_array(id_, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.size(), v.data(),
                   what_here() + " attribute " + name);
}

Id Loc::create_group(const std::string& name, hid_t gcpl) const {
  // Attributes stay in the group's object header (compact storage) up to
  // kCompactAttributes: HDF5 1.8's default moves them to dense storage (a fractal heap
  // and a B-tree of names) beyond 8, and a run's group has about 50. Compact storage
  // is the same file format, read by every HDF5 >= 1.8, at a third of the cost to
  // write (docs/performance.md).
  constexpr unsigned kCompactAttributes = 1024;
  Id own;
  if (gcpl == H5P_DEFAULT) {
    own = make(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, "H5Pcreate", what(name));
    gcpl = own.get();
  }
  check(H5Pset_attr_phase_change(gcpl, kCompactAttributes, kCompactAttributes - 1), "H5Pset_attr_phase_change",
        what(name));
  return make(H5Gcreate2(id_, name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT), H5Gclose, "H5Gcreate2", what(name));
}

Id Loc::write_dataset(const std::string& name, hid_t file_type, hid_t mem_type, std::vector<hsize_t> dims,
                      const void* data) const {
  const std::string w = what(name);
  Id space =
      make(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose, "H5Screate_simple", w);
  Id d = make(H5Dcreate2(id_, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
              "H5Dcreate2", w);
  hsize_t total = 1;
  for (const hsize_t n : dims) total *= n;
  if (total > 0) check(H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "H5Dwrite", w);
  return d;
}

Id Loc::write_doubles(const std::string& name, const std::vector<double>& v, std::vector<hsize_t> dims,
                      const std::string& units) const {
  Id d = write_dataset(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, std::move(dims), v.data());
  at(d, name).write_string("units", units);
  return d;
}

Id Loc::write_doubles(const std::string& name, const std::vector<double>& v, std::vector<hsize_t> dims,
                      const std::vector<std::string>& units) const {
  Id d = write_dataset(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, std::move(dims), v.data());
  at(d, name).write_strings("units", units);
  return d;
}

void Loc::write_ints(const std::string& name, const std::vector<int>& v, const std::string& units) const {
  Id d = write_dataset(name, H5T_STD_I32LE, H5T_NATIVE_INT, {v.size()}, v.data());
  at(d, name).write_string("units", units);
}

// ===========================================================================
// files
// ===========================================================================

Id create_file(const std::string& path) {
  const std::string w = "'" + path + "'";
  Id fapl = make(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "H5Pcreate", w);
  // The 1.8 file format: readable by HDF5 >= 1.8 (MATLAB, h5py), and it stores
  // attributes larger than 64 KiB (a long scenario) densely.
  check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18), "H5Pset_libver_bounds", w);
  // Closing the file fails if an object is still open.
  check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_SEMI), "H5Pset_fclose_degree", w);
  // Metadata in 64 KiB blocks (fewer, larger allocations in the file).
  check(H5Pset_meta_block_size(fapl.get(), 65536), "H5Pset_meta_block_size", w);
  // An object's metadata leaves the cache when the object is closed: a file is written
  // once, group by group, so nothing is read back, and the cache stays small. Without
  // it the cache held every run's object headers to the end: 1,300 more page faults
  // and a quarter of `pztsim run paper_table1.yaml`'s CPU time (docs/performance.md).
  check(H5Pset_evict_on_close(fapl.get(), 1), "H5Pset_evict_on_close", w);
  failed_close.clear();
  return make(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose, "H5Fcreate", w);
}

Id open_file(const std::string& path) {
  return make(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "H5Fopen", "'" + path + "'");
}

void write_file_info(const Loc& root, const FileInfo& info) {
  root.write_string("software_version",
                    info.software_version.empty() ? std::string(pztsim::kVersion) : info.software_version);
  root.write_string("scenario", info.scenario_yaml);
  root.write_string("scenario_file", info.scenario_file);
  root.write_string("created_utc", info.created_utc.empty() ? utc_now_iso8601() : info.created_utc);
  root.write_int("format_version", kHdf5FormatVersion);
}

void check_format_version(const Loc& root) {
  const int v = root.read_int("format_version");
  if (v != kHdf5FormatVersion)
    throw OutputError(root.what_attr("format_version") + " is " + std::to_string(v) + ", this reader reads " +
                      std::to_string(kHdf5FormatVersion));
}

void fsync_file(const std::filesystem::path& p) {
  const int fd = ::open(p.c_str(), O_RDONLY);
  if (fd < 0) throw OutputError("open failed for '" + p.string() + "': " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw OutputError("fsync failed for '" + p.string() + "': " + std::strerror(err));
}

}  // namespace pztsim::output::h5
