#pragma once
/// \file
/// Writes the runs of one scenario to an HDF5 file. The layout is documented
/// in docs/hdf5-format.md (format_version 1).
///
/// The second half of this header holds the small RAII layer over the HDF5 C
/// API that the writer, the reader (hdf5_reader.cpp) and the tests share.

#include <filesystem>
#include <string>
#include <vector>

#include <hdf5.h>

#include "output/run_record.hpp"

namespace pztsim::output {

/// The format_version attribute of the files this writer produces.
inline constexpr int kHdf5FormatVersion = 1;

/// Writes `runs` (in this order) and `info` to `file`.
///
/// The file is written as `file` + ".partial" and renamed to `file` only once
/// it is complete and closed, so `file` never holds a half-written result. If
/// anything fails, the .partial file is removed, an existing `file` is left
/// untouched, and OutputError is thrown naming the failing call (the HDF5
/// function, or the check on a run's data) and the path. The parent
/// directory must exist. Once SIGINT or SIGTERM has arrived (core/interrupt.hpp),
/// the complete FILE.partial is removed instead of renamed and Interrupted is thrown.
///
/// Each run is checked just before it is written: the trace columns must all
/// have the same length N, t must be nondecreasing, x/xe must hold N·nx /
/// N·nxe values with nx/nxe names and units, the design levels must share one
/// state dimension, and ids must be unique, non-empty and free of '/'.
///
/// An empty info.created_utc is replaced by the current UTC time and an empty
/// info.software_version by pztsim's version.
void write_hdf5(const std::filesystem::path& file, const FileInfo& info,
                const std::vector<RunRecord>& runs);

/// Writes a frequency response (pztsim bode) to `file`, atomically as write_hdf5:
/// root attributes as there, and group /bode with attributes input, output,
/// operating_point and the numbers of `b`, and subgroups linearized, [sweep], [model1]
/// (each bracketed one only when its curve is not empty),
/// each with datasets f (Hz), mag_db (dB), phase_deg (deg) [, residual (1)].
void write_bode_hdf5(const std::filesystem::path& file, const FileInfo& info, const BodeRecord& b);

/// The current UTC time as ISO 8601, e.g. "2024-05-01T12:34:56Z".
std::string utc_now_iso8601();

/// Unit of the product/quotient of unit strings written as factors joined by
/// '*' and '/', each with an optional integer exponent: "m", "m/s", "s^2/m^2",
/// "1". unit_quotient("m", "m/s") == "s"; unit_inverse_product("m", "m/s") ==
/// "s/m^2". A unit it cannot parse is kept literally, in parentheses.
std::string unit_quotient(const std::string& num, const std::string& den);
std::string unit_inverse_product(const std::string& a, const std::string& b);


// ---------------------------------------------------------------------------
// RAII over the HDF5 C API (shared by writer, reader and tests)
// ---------------------------------------------------------------------------
namespace h5 {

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
  void reset() noexcept {
    if (id_ >= 0 && closer_) closer_(id_);
    id_ = H5I_INVALID_HID;
  }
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

}  // namespace h5
}  // namespace pztsim::output
