// `pztsim plot` on damaged result files: structure-aware mutations of valid files.
//
// Debian's HDF5 is not instrumented and crashes on some corrupt bytes, so the bytes
// are not fuzzed; the objects are. Valid files are made by pztsim (a run file and
// a bode file by the CLI, an open-loop amplifier run by the writer); then every
// object the reader uses (the tables below, checked against a walk of the file) is
// mutated in turn with the HDF5 C API, by every mutation that applies to its kind:
//
//   groups      deleted, renamed, replaced by a dataset
//   datasets    deleted; stored as another type (int32 for float64, float64 for
//               int32, strings for either); rank + 1, rank − 1; one row fewer;
//               empty; filled with NaN, +Inf, −Inf, +1e308, −1e308 (float64) or
//               with the smallest and largest int32
//   attributes  deleted; stored as another type (numbers for strings, strings and
//               the other number type for numbers); two values for one; a 2-D
//               string array and one string fewer (string arrays); the fills of
//               datasets (numbers)
//
// Each mutated file goes to `pztsim plot FILE -o PNG`, which must exit 2 with a
// message that names the file and the object (its HDF5 path, or its owner's path
// and "attribute NAME"), write no PNG, and print no HDF5 error stack and no Python
// traceback; or, for the few mutations after which the file is still valid by
// docs/hdf5-format.md (an optional object deleted, a count at its largest, a NaN
// where the format has NaN; listed per object as `valid`), exit 0 with a PNG. A
// hang would be cut by `timeout` and fail the exit status.
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "cli/cli_test_util.hpp"
#include "output/h5_test_util.hpp"
#include "output/hdf5_writer.hpp"

namespace test_cli_damaged_files {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

namespace {

using namespace pztsim::cli_test;
using H = pztsim::h5_test::Handle;

// --- objects and mutations ---------------------------------------------------------

enum class Kind { kGroup, kFloats, kInts, kString, kStrings, kFloat, kInt, kLong };

enum class Mut {
  kDelete, kRename, kAsDataset, kAsInt, kAsFloat, kAsString, kRankUp, kRankDown, kShorter, kEmpty, kTwoValues,
  kNaN, kInf, kNegInf, kHuge, kNegHuge, kMin, kMax
};

const char* name_of(Mut m) {
  switch (m) {
    case Mut::kDelete: return "deleted";
    case Mut::kRename: return "renamed";
    case Mut::kAsDataset: return "replaced by a dataset";
    case Mut::kAsInt: return "stored as int32";
    case Mut::kAsFloat: return "stored as float64";
    case Mut::kAsString: return "stored as strings";
    case Mut::kRankUp: return "rank + 1";
    case Mut::kRankDown: return "rank - 1";
    case Mut::kShorter: return "one row fewer";
    case Mut::kEmpty: return "empty";
    case Mut::kTwoValues: return "two values for one";
    case Mut::kNaN: return "filled with NaN";
    case Mut::kInf: return "filled with +Inf";
    case Mut::kNegInf: return "filled with -Inf";
    case Mut::kHuge: return "filled with 1e308";
    case Mut::kNegHuge: return "filled with -1e308";
    case Mut::kMin: return "filled with the smallest integer";
    case Mut::kMax: return "filled with the largest integer";
  }
  return "";
}

std::vector<Mut> mutations_of(Kind k) {
  using M = Mut;
  switch (k) {
    case Kind::kGroup: return {M::kDelete, M::kRename, M::kAsDataset};
    case Kind::kFloats:
      return {M::kDelete, M::kAsInt, M::kAsString, M::kRankUp, M::kRankDown, M::kShorter,
              M::kEmpty,  M::kNaN,   M::kInf,      M::kNegInf, M::kHuge,     M::kNegHuge};
    case Kind::kInts:
      return {M::kDelete,  M::kAsFloat, M::kAsString, M::kRankUp, M::kRankDown,
              M::kShorter, M::kEmpty,   M::kMin,      M::kMax};
    case Kind::kString: return {M::kDelete, M::kAsInt, M::kAsFloat, M::kTwoValues};
    case Kind::kStrings: return {M::kDelete, M::kAsInt, M::kAsFloat, M::kRankUp, M::kShorter};
    case Kind::kFloat:
      return {M::kDelete, M::kAsInt, M::kAsString, M::kTwoValues, M::kNaN, M::kInf, M::kNegInf, M::kHuge, M::kNegHuge};
    case Kind::kInt:
    case Kind::kLong: return {M::kDelete, M::kAsFloat, M::kAsString, M::kTwoValues, M::kMin, M::kMax};
  }
  return {};
}

/// One object the reader uses: a group or dataset (`attr` empty), or the attribute
/// `attr` of the object `path`.
struct Object {
  std::string path;
  std::string attr;
  Kind kind;
  /// The mutations after which the file is still valid (docs/hdf5-format.md).
  std::set<Mut> valid = {};

  std::string key() const { return attr.empty() ? path : path + "@" + attr; }
  /// How the reader names it in a message.
  std::string named() const { return attr.empty() ? path : path + " attribute " + attr; }
};

// --- the HDF5 surgery --------------------------------------------------------------

std::vector<hsize_t> dims_of(hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> d(static_cast<std::size_t>(std::max(rank, 0)));
  if (rank > 0) H5Sget_simple_extent_dims(space, d.data(), nullptr);
  return d;
}

std::size_t count(const std::vector<hsize_t>& dims) {
  std::size_t n = 1;
  for (const hsize_t d : dims) n *= static_cast<std::size_t>(d);
  return n;
}

H make_space(const std::vector<hsize_t>& dims) {
  if (dims.empty()) return H(H5Screate(H5S_SCALAR), H5Sclose);
  return H(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
}

H fixed_string(std::size_t size) {
  H t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), size);
  H5Tset_strpad(t.get(), H5T_STR_NULLTERM);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

/// Values in the memory layout of one of the stored types the mutations write.
struct Values {
  enum { kDouble, kInt32, kInt64, kText, kRawText } as = kDouble;
  std::vector<double> d;
  std::vector<int> i;
  std::vector<long long> l;
  std::vector<std::string> s;  // kText: written as fixed-length strings of 32 bytes
  std::vector<char> raw;       // kRawText: in `raw_type`
  hid_t raw_type = -1;

  void write(hid_t file_or_loc, bool attribute, hid_t obj, const std::string& name,
             const std::vector<hsize_t>& dims) const {
    H space = make_space(dims);
    H text = fixed_string(32);
    hid_t ft = H5T_IEEE_F64LE, mt = H5T_NATIVE_DOUBLE;
    std::vector<char> buf;
    const void* data = d.data();
    if (as == kInt32) {
      ft = H5T_STD_I32LE;
      mt = H5T_NATIVE_INT;
      data = i.data();
    } else if (as == kInt64) {
      ft = H5T_STD_I64LE;
      mt = H5T_NATIVE_LLONG;
      data = l.data();
    } else if (as == kText) {
      ft = mt = text.get();
      buf.assign(std::max<std::size_t>(s.size(), 1) * 32, '\0');
      for (std::size_t k = 0; k < s.size(); ++k) s[k].copy(buf.data() + k * 32, 31);
      data = buf.data();
    } else if (as == kRawText) {
      ft = mt = raw_type;
      data = raw.data();
    }
    const bool any = count(dims) > 0;
    if (attribute) {
      H a(H5Acreate2(obj, name.c_str(), ft, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
      ASSERT_TRUE(a.valid()) << name;
      if (any) {
        ASSERT_GE(H5Awrite(a.get(), mt, data), 0) << name;
      }
    } else {
      H ds(H5Dcreate2(file_or_loc, name.c_str(), ft, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
      ASSERT_TRUE(ds.valid()) << name;
      if (any) {
        ASSERT_GE(H5Dwrite(ds.get(), mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), 0) << name;
      }
    }
  }
};

herr_t copy_attribute(hid_t from, const char* name, const H5A_info_t*, void* to_ptr) {
  const hid_t to = *static_cast<hid_t*>(to_ptr);
  H a(H5Aopen(from, name, H5P_DEFAULT), H5Aclose);
  H type(H5Aget_type(a.get()), H5Tclose);
  H space(H5Aget_space(a.get()), H5Sclose);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.get()));
  std::vector<char> buf(std::max<std::size_t>(n, 1) * H5Tget_size(type.get()));
  if (n > 0 && H5Aread(a.get(), type.get(), buf.data()) < 0) return -1;
  H b(H5Acreate2(to, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!b.valid() || (n > 0 && H5Awrite(b.get(), type.get(), buf.data()) < 0)) return -1;
  return 0;
}

/// The dataset `path` as doubles, with its shape.
std::vector<double> read_dataset(hid_t f, const std::string& path, std::vector<hsize_t>& dims) {
  H d(H5Dopen2(f, path.c_str(), H5P_DEFAULT), H5Dclose);
  H space(H5Dget_space(d.get()), H5Sclose);
  dims = dims_of(space.get());
  std::vector<double> v(count(dims));
  if (!v.empty()) H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  return v;
}

/// Replaces the dataset `path` by one of shape `dims` holding `v`, with the same attributes.
void replace_dataset(hid_t f, const std::string& path, const Values& v, const std::vector<hsize_t>& dims) {
  const std::string tmp = path + "__mutated";
  {
    H old(H5Dopen2(f, path.c_str(), H5P_DEFAULT), H5Dclose);
    v.write(f, false, -1, tmp, dims);
    H fresh(H5Dopen2(f, tmp.c_str(), H5P_DEFAULT), H5Dclose);
    hid_t to = fresh.get();
    ASSERT_GE(H5Aiterate2(old.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, copy_attribute, &to), 0) << path;
  }
  ASSERT_GE(H5Ldelete(f, path.c_str(), H5P_DEFAULT), 0) << path;
  ASSERT_GE(H5Lmove(f, tmp.c_str(), f, path.c_str(), H5P_DEFAULT, H5P_DEFAULT), 0) << path;
}

Values doubles(std::vector<double> d) {
  Values v;
  v.d = std::move(d);
  return v;
}
Values ints(const std::vector<double>& d) {
  Values v;
  v.as = Values::kInt32;
  for (const double x : d) v.i.push_back(std::isfinite(x) ? static_cast<int>(std::llround(x)) : 0);
  return v;
}
Values longs(const std::vector<double>& d) {
  Values v;
  v.as = Values::kInt64;
  for (const double x : d) v.l.push_back(std::isfinite(x) ? std::llround(x) : 0);
  return v;
}
Values texts(const std::vector<double>& d) {
  Values v;
  v.as = Values::kText;
  for (const double x : d) {
    char b[32];
    std::snprintf(b, sizeof b, "%.17g", x);
    v.s.emplace_back(b);
  }
  return v;
}

/// The values as stored (type of the dataset or attribute kind `k`).
Values same_type(Kind k, const std::vector<double>& d) {
  if (k == Kind::kInts || k == Kind::kInt) return ints(d);
  if (k == Kind::kLong) return longs(d);
  return doubles(d);
}

/// Applies `m` to the dataset `path`; false when it does not apply (no row to drop).
bool mutate_dataset(hid_t f, const Object& o, Mut m) {
  std::vector<hsize_t> dims;
  std::vector<double> v = read_dataset(f, o.path, dims);
  const bool floats = o.kind == Kind::kFloats;
  const auto fill = [&](double x) { return doubles(std::vector<double>(v.size(), x)); };
  const auto fill_int = [&](int x) {
    Values w;
    w.as = Values::kInt32;
    w.i.assign(v.size(), x);
    return w;
  };
  switch (m) {
    case Mut::kDelete: EXPECT_GE(H5Ldelete(f, o.path.c_str(), H5P_DEFAULT), 0); return true;
    case Mut::kAsInt: replace_dataset(f, o.path, ints(v), dims); return true;
    case Mut::kAsFloat: replace_dataset(f, o.path, doubles(v), dims); return true;
    case Mut::kAsString: replace_dataset(f, o.path, texts(v), dims); return true;
    case Mut::kRankUp: {
      auto d = dims;
      d.push_back(1);
      replace_dataset(f, o.path, floats ? doubles(v) : ints(v), d);
      return true;
    }
    case Mut::kRankDown: {
      auto d = dims;
      if (d.size() == 1) {
        d.clear();  // a scalar: the first value
        v.resize(1, 0.0);
      } else {
        d[d.size() - 2] *= d.back();
        d.pop_back();
      }
      replace_dataset(f, o.path, floats ? doubles(v) : ints(v), d);
      return true;
    }
    case Mut::kShorter:
    case Mut::kEmpty: {
      if (dims.empty() || dims[0] == 0) return false;
      auto d = dims;
      d[0] = m == Mut::kEmpty ? 0 : d[0] - 1;
      v.resize(count(d));
      replace_dataset(f, o.path, floats ? doubles(v) : ints(v), d);
      return true;
    }
    case Mut::kNaN: replace_dataset(f, o.path, fill(std::numeric_limits<double>::quiet_NaN()), dims); return true;
    case Mut::kInf: replace_dataset(f, o.path, fill(HUGE_VAL), dims); return true;
    case Mut::kNegInf: replace_dataset(f, o.path, fill(-HUGE_VAL), dims); return true;
    case Mut::kHuge: replace_dataset(f, o.path, fill(1e308), dims); return true;
    case Mut::kNegHuge: replace_dataset(f, o.path, fill(-1e308), dims); return true;
    case Mut::kMin: replace_dataset(f, o.path, fill_int(std::numeric_limits<int>::min()), dims); return true;
    case Mut::kMax: replace_dataset(f, o.path, fill_int(std::numeric_limits<int>::max()), dims); return true;
    default: ADD_FAILURE() << name_of(m) << " is not a mutation of a dataset"; return false;
  }
}

bool mutate_attribute(hid_t f, const Object& o, Mut m) {
  H obj(H5Oopen(f, o.path.c_str(), H5P_DEFAULT), H5Oclose);
  EXPECT_TRUE(obj.valid()) << o.path;
  const char* name = o.attr.c_str();
  std::vector<hsize_t> dims;
  std::vector<double> nums;  // a number attribute
  std::vector<char> raw;     // a string attribute, as stored
  const H type = [&] {
    H a(H5Aopen(obj.get(), name, H5P_DEFAULT), H5Aclose);
    EXPECT_TRUE(a.valid()) << o.key();
    H t(H5Aget_type(a.get()), H5Tclose);
    H space(H5Aget_space(a.get()), H5Sclose);
    dims = dims_of(space.get());
    const std::size_t n = count(dims);
    if (H5Tget_class(t.get()) == H5T_STRING) {
      raw.assign(std::max<std::size_t>(n, 1) * H5Tget_size(t.get()), '\0');
      if (n > 0) H5Aread(a.get(), t.get(), raw.data());
    } else {
      nums.resize(n);
      if (n > 0) H5Aread(a.get(), H5T_NATIVE_DOUBLE, nums.data());
    }
    return H(H5Tcopy(t.get()), H5Tclose);
  }();
  const bool text = o.kind == Kind::kString || o.kind == Kind::kStrings;
  const std::size_t n = count(dims);
  const auto as_stored = [&](std::size_t copies) {
    Values v;
    if (text) {
      v.as = Values::kRawText;
      v.raw_type = type.get();
      const auto size = static_cast<std::ptrdiff_t>(H5Tget_size(type.get()));
      for (std::size_t c = 0; c < copies; ++c) v.raw.insert(v.raw.end(), raw.begin(), raw.begin() + size);
    } else {
      v = same_type(o.kind, std::vector<double>(copies, nums.empty() ? 0.0 : nums.front()));
    }
    return v;
  };
  const auto replace = [&](const Values& v, const std::vector<hsize_t>& d) {
    EXPECT_GE(H5Adelete(obj.get(), name), 0) << o.key();
    v.write(f, true, obj.get(), o.attr, d);
  };
  const auto fill = [&](double x) { replace(doubles(std::vector<double>(std::max<std::size_t>(n, 1), x)), dims); };
  switch (m) {
    case Mut::kDelete: EXPECT_GE(H5Adelete(obj.get(), name), 0) << o.key(); return true;
    case Mut::kAsInt: replace(ints(text ? std::vector<double>(n, 1.0) : nums), dims); return true;
    case Mut::kAsFloat: replace(doubles(text ? std::vector<double>(n, 1.5) : nums), dims); return true;
    case Mut::kAsString: replace(texts(nums), dims); return true;
    case Mut::kTwoValues: replace(as_stored(2), {2}); return true;
    case Mut::kRankUp: {
      Values v;
      v.as = Values::kRawText;
      v.raw_type = type.get();
      v.raw = raw;
      replace(v, {1, n});
      return true;
    }
    case Mut::kShorter: {
      if (n == 0) return false;
      Values v;
      v.as = Values::kRawText;
      v.raw_type = type.get();
      v.raw.assign(raw.begin(), raw.begin() + static_cast<std::ptrdiff_t>((n - 1) * H5Tget_size(type.get())));
      if (v.raw.empty()) v.raw.assign(1, '\0');
      replace(v, {n - 1});
      return true;
    }
    case Mut::kNaN: fill(std::numeric_limits<double>::quiet_NaN()); return true;
    case Mut::kInf: fill(HUGE_VAL); return true;
    case Mut::kNegInf: fill(-HUGE_VAL); return true;
    case Mut::kHuge: fill(1e308); return true;
    case Mut::kNegHuge: fill(-1e308); return true;
    case Mut::kMin:
    case Mut::kMax: {
      Values v;
      if (o.kind == Kind::kLong) {
        v.as = Values::kInt64;
        v.l.assign(1, m == Mut::kMin ? std::numeric_limits<long long>::min() : std::numeric_limits<long long>::max());
      } else {
        v.as = Values::kInt32;
        v.i.assign(1, m == Mut::kMin ? std::numeric_limits<int>::min() : std::numeric_limits<int>::max());
      }
      replace(v, dims);
      return true;
    }
    default: ADD_FAILURE() << name_of(m) << " is not a mutation of an attribute"; return false;
  }
}

bool mutate_group(hid_t f, const Object& o, Mut m) {
  switch (m) {
    case Mut::kDelete: EXPECT_GE(H5Ldelete(f, o.path.c_str(), H5P_DEFAULT), 0) << o.path; return true;
    case Mut::kRename:
      EXPECT_GE(H5Lmove(f, o.path.c_str(), f, (o.path + "_renamed").c_str(), H5P_DEFAULT, H5P_DEFAULT), 0) << o.path;
      return true;
    case Mut::kAsDataset:
      EXPECT_GE(H5Ldelete(f, o.path.c_str(), H5P_DEFAULT), 0) << o.path;
      doubles({1.0}).write(f, false, -1, o.path, {});
      return true;
    default: ADD_FAILURE() << name_of(m) << " is not a mutation of a group"; return false;
  }
}

bool mutate(const fs::path& file, const Object& o, Mut m) {
  H f(H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
  EXPECT_TRUE(f.valid()) << file;
  if (!o.attr.empty()) return mutate_attribute(f.get(), o, m);
  if (o.kind == Kind::kGroup) return mutate_group(f.get(), o, m);
  return mutate_dataset(f.get(), o, m);
}

// --- the walk: every object and attribute of a valid file ------------------------

herr_t collect_attr(hid_t, const char* name, const H5A_info_t*, void* data) {
  auto* w = static_cast<std::pair<std::string, std::set<std::string>*>*>(data);
  w->second->insert(w->first + "@" + name);
  return 0;
}

herr_t collect(hid_t obj, const char* name, const H5O_info_t* info, void* data) {
  auto* keys = static_cast<std::set<std::string>*>(data);
  const std::string path = std::string(name) == "." ? "/" : "/" + std::string(name);
  if (info->type == H5O_TYPE_GROUP || info->type == H5O_TYPE_DATASET) keys->insert(path);
  H o(H5Oopen(obj, name, H5P_DEFAULT), H5Oclose);
  std::pair<std::string, std::set<std::string>*> w{path, keys};
  H5Aiterate2(o.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_attr, &w);
  return 0;
}

std::set<std::string> walk(const fs::path& file) {
  H f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  std::set<std::string> keys;
  EXPECT_GE(H5Ovisit(f.get(), H5_INDEX_NAME, H5_ITER_INC, collect, &keys), 0);
  return keys;
}

// --- the files ---------------------------------------------------------------------

const char* kScenario = R"(name: damaged_files
description: an NSC run that switches levels and settles, an LQ and a PID run
plant:
  type: model35
controllers:
  - name: nsc
    type: nsc
  - name: lq
    type: lq
  - name: pid
    type: pid
cases: [5 um]
duration: 8 ms
output:
  grid: 50 us
)";

const std::string kRun = "/runs/nsc__step_5000nm";  // the run whose objects are mutated

/// The objects of a run file that the reader (and `pztsim plot`) uses, with the
/// mutations after which the file stays valid.
std::vector<Object> run_file_objects() {
  using M = Mut;
  const std::string R = kRun;
  std::vector<Object> v = {
      {"/", "format_version", Kind::kInt},
      {"/", "software_version", Kind::kString},
      {"/", "scenario", Kind::kString},
      {"/", "scenario_file", Kind::kString},
      {"/", "created_utc", Kind::kString},
      {"/runs", "", Kind::kGroup},
      // A run's group name has no meaning, and a file may hold any number of runs.
      {R, "", Kind::kGroup, {M::kDelete, M::kRename}},
      {R, "controller", Kind::kString},
      {R, "controller_type", Kind::kString},
      {R, "case", Kind::kString},
      {R, "step_m", Kind::kFloat},
      {R, "status", Kind::kString},
      {R, "message", Kind::kString},
      {R, "failure", Kind::kString, {M::kDelete}},    // files before it: as empty
      {R, "end_limit", Kind::kString, {M::kDelete}},  // files before it: as empty
      {R, "warnings", Kind::kStrings, {M::kDelete}},  // files before it: none
      {R, "solver", Kind::kString},
      {R, "wall_time_s", Kind::kFloat},
      {R + "/t", "", Kind::kFloats},
      {R + "/y", "", Kind::kFloats},
      {R + "/y_meas", "", Kind::kFloats},
      {R + "/r", "", Kind::kFloats},
      {R + "/r", "units", Kind::kString},
      {R + "/u", "", Kind::kFloats},
      {R + "/mode", "", Kind::kInts},
      {R + "/x", "", Kind::kFloats},
      {R + "/x", "names", Kind::kStrings},
      {R + "/x", "units", Kind::kStrings},
      {R + "/xe", "", Kind::kFloats},
      {R + "/xe", "names", Kind::kStrings},
      {R + "/xe", "units", Kind::kStrings},
      {R + "/events", "", Kind::kGroup},
      {R + "/events/t", "", Kind::kFloats},
      {R + "/events/from", "", Kind::kInts},
      {R + "/events/to", "", Kind::kInts},
      {R + "/design", "", Kind::kGroup},
      {R + "/design/rho", "", Kind::kFloats},
      {R + "/design/mu", "", Kind::kFloats},
      {R + "/design/P", "", Kind::kFloats},
      {R + "/design/K", "", Kind::kFloats},
      {R + "/design/K_physical", "", Kind::kFloats},
      {R + "/metrics", "", Kind::kGroup},
      {R + "/metrics", "settling_time_s", Kind::kFloat},
      {R + "/metrics", "settled", Kind::kInt},
      {R + "/metrics", "overshoot", Kind::kFloat},
      {R + "/metrics", "iae", Kind::kFloat},
      {R + "/metrics", "peak_abs_u", Kind::kFloat},
      // The controller's output before the clip: absent in files before them, NaN
      // where the command is in V.
      {R + "/metrics", "peak_abs_command", Kind::kFloat, {M::kDelete, M::kNaN}},
      {R + "/metrics", "peak_command_rate", Kind::kFloat, {M::kDelete, M::kNaN}},
      {R + "/metrics", "saturated_time_s", Kind::kFloat},
      // The time on each limit: NaN for a limit the loop does not have; absent in
      // files before them.
      {R + "/metrics", "saturated_command_s", Kind::kFloat, {M::kDelete, M::kNaN}},
      {R + "/metrics", "saturated_dac_s", Kind::kFloat, {M::kDelete, M::kNaN}},
      {R + "/metrics", "saturated_amp_range_s", Kind::kFloat, {M::kDelete, M::kNaN}},
      {R + "/metrics", "saturated_amp_slew_s", Kind::kFloat, {M::kDelete, M::kNaN}},
      {R + "/metrics", "switches", Kind::kInt},
      {R + "/metrics", "band_m", Kind::kFloat, {M::kDelete, M::kNaN}},
      {R + "/solver_stats", "", Kind::kGroup, {M::kDelete, M::kRename}},  // optional: counts at 0
  };
  for (const char* c : {"steps", "rhs_evals", "jac_evals", "nonlinear_iters", "error_test_fails", "root_evals",
                        "restarts", "guard_events", "clock_ticks"})
    v.push_back({R + "/solver_stats", c, Kind::kLong, {M::kDelete, M::kMax}});  // any count >= 0
  return v;
}

/// What a run file holds that no reader of pztsim uses (the units of the trace, the
/// index, the /summary table, the other runs).
bool run_file_not_read(const std::string& key) {
  if (key.rfind("/summary", 0) == 0) return true;
  if (key.rfind("/runs/", 0) == 0 && key.rfind(kRun, 0) != 0) return true;  // the other runs
  if (key == kRun + "@index") return true;
  if (key.find("@units_") != std::string::npos) return true;  // metrics: units_<name>
  if (key == kRun + "/design@state_units" || key == kRun + "/design@input_units") return true;
  if (key.size() > 6 && key.compare(key.size() - 6, 6, "@units") == 0)
    return key != kRun + "/r@units" && key != kRun + "/x@units" && key != kRun + "/xe@units";
  return false;
}

std::vector<Object> bode_file_objects() {
  using M = Mut;
  std::vector<Object> v = {
      {"/", "format_version", Kind::kInt},
      {"/", "software_version", Kind::kString},
      {"/", "scenario", Kind::kString},
      {"/", "scenario_file", Kind::kString},
      {"/", "created_utc", Kind::kString},
      {"/bode", "", Kind::kGroup},
      {"/bode", "input", Kind::kString},
      {"/bode", "output", Kind::kString},
      {"/bode", "operating_point", Kind::kString},
      {"/bode", "reference", Kind::kString},
      {"/bode", "dc_gain_db", Kind::kFloat, {M::kDelete}},        // absent without a finite DC gain
      {"/bode", "bandwidth_3db_hz", Kind::kFloat, {M::kDelete}},  // absent without a -3 dB point in range
      {"/bode", "peak_db", Kind::kFloat},
      {"/bode", "peak_hz", Kind::kFloat},
      {"/bode", "max_db_linearized_vs_model1_to_2kHz", Kind::kFloat},
      {"/bode", "max_deg_linearized_vs_model1_to_1kHz", Kind::kFloat},
      {"/bode", "sweep_amplitude_m", Kind::kFloat},
      {"/bode", "max_db_sweep_vs_linearized", Kind::kFloat},
      {"/bode", "max_deg_sweep_vs_linearized", Kind::kFloat},
      {"/bode", "max_sweep_residual", Kind::kFloat},
  };
  for (const std::string c : {"linearized", "sweep", "model1"}) {
    const std::string g = "/bode/" + c;
    v.push_back({g, "", Kind::kGroup});
    v.push_back({g, "description", Kind::kString});
    for (const char* d : {"/f", "/mag_db", "/phase_deg"}) v.push_back({g + d, "", Kind::kFloats});
    if (c == "sweep") v.push_back({g + "/residual", "", Kind::kFloats});
  }
  return v;
}

bool bode_file_not_read(const std::string& key) {
  return key.size() > 6 && key.compare(key.size() - 6, 6, "@units") == 0;  // the units of the curves
}

/// Runs one file of `pztsim run` (the NSC run switches once and settles).
void make_run_file(const TempDir& dir, const fs::path& out) {
  write_file(dir / "s.yaml", kScenario);
  const auto r = run_pztsim("run " + (dir / "s.yaml").string() + " -q -o " + out.string(), dir);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
}

void make_bode_file(const TempDir& dir, const fs::path& out) {
  const auto r = run_pztsim("bode " + example("paper_table1.yaml") +
                                " -q --no-png --set bode.points=30 --set bode.sweep_points=4"
                                " --set bode.reference=plant1 -o " + out.string(),
                            dir);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
}

/// An open_loop run of a stage_chain's amplifier input (r and u in V, v_amp, the loop
/// width), written by the writer; a hysteresis scenario takes too long to simulate here.
void make_open_loop_file(const fs::path& out) {
  using namespace pztsim::output;
  RunRecord r;
  r.id = "open_loop__sine_1hz";
  r.controller = r.controller_type = "open_loop";
  r.case_name = "sine_1hz";
  r.solver = "cvode";
  r.wall_time_s = 0.5;
  Trace& tr = r.trace;
  tr.command_unit = "V";
  tr.nx = 4;
  tr.x_names = {"v_amp", "h", "y", "y_analog"};
  tr.x_units = {"V", "m", "m", "m"};
  const double pi = std::acos(-1.0);
  for (int k = 0; k <= 200; ++k) {
    const double t = 0.01 * k, v = 50 + 50 * std::sin(2 * pi * t), y = 1e-7 * v;
    tr.t.push_back(t);
    tr.r.push_back(v);
    tr.u.push_back(v);
    tr.v_amp.push_back(v);
    tr.y.push_back(y);
    tr.y_meas.push_back(y);
    tr.mode.push_back(-1);
    tr.x.insert(tr.x.end(), {v, 0.0, y, y});
  }
  r.loop_width_ratio = 0.12;
  r.metrics.switches = 0;
  FileInfo info;
  info.scenario_yaml = "name: open_loop\n";
  info.scenario_file = "open_loop.yaml";
  write_hdf5(out, info, {r});
}

std::vector<Object> open_loop_objects() {
  const std::string R = "/runs/open_loop__sine_1hz";
  return {
      {R, "loop_width_ratio", Kind::kFloat, {Mut::kDelete}},  // a width not measured: NaN
      {R, "controller_type", Kind::kString},
      {R + "/v_amp", "", Kind::kFloats},
      {R + "/r", "units", Kind::kString},
  };
}

/// Whether `msg` names `what` as a whole (not as the start of a longer name).
bool names(const std::string& msg, const std::string& what) {
  for (std::size_t p = msg.find(what); p != std::string::npos; p = msg.find(what, p + 1)) {
    const std::size_t e = p + what.size();
    if (e == msg.size()) return true;
    const auto c = static_cast<unsigned char>(msg[e]);
    if (!(std::isalnum(c) || c == '_' || c == '/')) return true;
  }
  return false;
}

bool is_png(const fs::path& p) { return slurp(p).rfind(std::string("\x89PNG\r\n\x1a\n", 8), 0) == 0; }

struct Tally {
  int mutations = 0, refused = 0, still_valid = 0;
};

/// Every mutation of every object of `objects` on copies of `valid`, through `pztsim plot`.
Tally exercise(const TempDir& dir, const fs::path& valid, const std::vector<Object>& objects) {
  Tally n;
  int serial = 0;
  for (const Object& o : objects) {
    for (const Mut m : mutations_of(o.kind)) {
      const fs::path file = dir / ("m" + std::to_string(serial++) + ".h5");
      const fs::path png = fs::path(file).replace_extension(".png");
      fs::copy_file(valid, file, fs::copy_options::overwrite_existing);
      if (!mutate(file, o, m)) {
        fs::remove(file);
        continue;
      }
      ++n.mutations;
      const std::string what = o.key() + " " + name_of(m);
      // A hang is cut after 60 s (exit status 124) and fails the case.
      const auto r = shell(
          "timeout 60 " + std::string(PZTSIM_BINARY) + " plot " + file.string() + " -o " + png.string(),
          dir / "stderr.txt");
      EXPECT_EQ(r.err.find("HDF5-DIAG"), std::string::npos) << what << ": HDF5 printed its error stack\n" << r.err;
      EXPECT_EQ(r.err.find("Traceback"), std::string::npos) << what << ": the script failed\n" << r.err;
      if (o.valid.count(m) != 0) {
        ++n.still_valid;
        EXPECT_EQ(r.code, 0) << what << " is still a valid file\n" << r.out << r.err;
        EXPECT_TRUE(is_png(png)) << what;
      } else {
        ++n.refused;
        EXPECT_EQ(r.code, 2) << what << "\n" << r.out << r.err;
        EXPECT_TRUE(names(r.err, file.string())) << what << ": the message does not name the file\n" << r.err;
        EXPECT_TRUE(names(r.err, o.named())) << what << ": the message does not name " << o.named() << "\n"
                                             << r.err;
        EXPECT_FALSE(fs::exists(png)) << what;
      }
      fs::remove(file);
      fs::remove(png);
    }
  }
  std::cout << "[ mutations ] " << n.mutations << " mutated files of " << valid.filename() << ": " << n.refused
            << " refused with exit 2, " << n.still_valid << " still valid and drawn\n";
  ::testing::Test::RecordProperty("mutations", n.mutations);
  return n;
}

/// The objects of `objects` that are one of `keys` or an attribute of one.
std::vector<Object> part(const std::vector<Object>& objects, const std::vector<std::string>& keys) {
  std::vector<Object> out;
  for (const auto& o : objects)
    for (const auto& k : keys)
      if (o.key() == k || o.key().rfind(k + "@", 0) == 0) out.push_back(o);
  return out;
}

// --- the tests ---------------------------------------------------------------------

TEST(CliDamagedFiles, TheTablesHoldEveryObjectTheReaderUses) {
  TempDir d("cli_damaged");
  make_run_file(d, d / "runs.h5");
  make_bode_file(d, d / "bode.h5");
  make_open_loop_file(d / "open.h5");
  const auto check = [](const fs::path& file, const std::vector<Object>& objects,
                        bool (*not_read)(const std::string&)) {
    const auto keys = walk(file);
    std::set<std::string> listed;
    for (const auto& o : objects) {
      listed.insert(o.key());
      EXPECT_TRUE(keys.count(o.key())) << o.key() << " is not in the valid file " << file;
    }
    for (const auto& k : keys)
      if (k != "/") {  // the root group itself: its attributes are listed
        EXPECT_TRUE(listed.count(k) || not_read(k)) << k << ": neither mutated nor listed as not read";
      }
  };
  check(d / "runs.h5", run_file_objects(), run_file_not_read);
  check(d / "bode.h5", bode_file_objects(), bode_file_not_read);
  // The valid files are drawn.
  for (const char* f : {"runs.h5", "bode.h5", "open.h5"}) {
    const auto r = run_pztsim("plot " + (d / f).string() + " -o " + (d / "v.png").string(), d);
    EXPECT_EQ(r.code, 0) << f << r.out << r.err;
    EXPECT_TRUE(is_png(d / "v.png")) << f;
    fs::remove(d / "v.png");
  }
}

// The run file in four parts (each its own test, so that they run side by side).
TEST(CliDamagedFiles, RunFileRootAndRunAttributes) {
  TempDir d("cli_damaged");
  make_run_file(d, d / "runs.h5");
  const Tally n = exercise(d, d / "runs.h5", part(run_file_objects(), {"/", "/runs", kRun}));
  EXPECT_GE(n.refused, 70);
}

TEST(CliDamagedFiles, RunFileTrace) {
  TempDir d("cli_damaged");
  make_run_file(d, d / "runs.h5");
  std::vector<std::string> keys;
  for (const char* c : {"/t", "/y", "/y_meas", "/r", "/u", "/mode", "/x", "/xe", "/events", "/events/t",
                        "/events/from", "/events/to"})
    keys.push_back(kRun + c);
  const Tally n = exercise(d, d / "runs.h5", part(run_file_objects(), keys));
  EXPECT_GE(n.refused, 140);
}

TEST(CliDamagedFiles, RunFileDesignAndMetrics) {
  TempDir d("cli_damaged");
  make_run_file(d, d / "runs.h5");
  std::vector<std::string> keys;
  for (const char* c : {"/design", "/design/rho", "/design/mu", "/design/P", "/design/K", "/design/K_physical",
                        "/metrics"})
    keys.push_back(kRun + c);
  const Tally n = exercise(d, d / "runs.h5", part(run_file_objects(), keys));
  EXPECT_GE(n.refused, 150);
}

TEST(CliDamagedFiles, RunFileSolverStats) {
  TempDir d("cli_damaged");
  make_run_file(d, d / "runs.h5");
  const Tally n = exercise(d, d / "runs.h5", part(run_file_objects(), {kRun + "/solver_stats"}));
  EXPECT_GE(n.refused, 30);
}

TEST(CliDamagedFiles, OpenLoopRunFile) {
  TempDir d("cli_damaged");
  make_open_loop_file(d / "open.h5");
  const Tally n = exercise(d, d / "open.h5", open_loop_objects());
  EXPECT_GE(n.refused, 25);
}

TEST(CliDamagedFiles, BodeFile) {
  TempDir d("cli_damaged");
  make_bode_file(d, d / "bode.h5");
  const Tally n = exercise(d, d / "bode.h5", bode_file_objects());
  EXPECT_GE(n.refused, 250);
}

}  // namespace

}  // namespace test_cli_damaged_files
