#pragma once
/// \file
/// For tests that look into result files, or make corrupt ones, with the HDF5 C
/// API directly (the library's own RAII layer, output/h5.hpp, is internal to it).

#include <hdf5.h>

namespace pztsim::h5_test {

/// Owns one HDF5 identifier (negative: none) and closes it with `close`.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle(hid_t id, Closer close) noexcept : id_(id), close_(close) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&&) = delete;
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_;
  Closer close_;
};

}  // namespace pztsim::h5_test
