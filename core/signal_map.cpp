#include "core/signal_map.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

namespace pztsim {

SignalMap::SignalMap(HybridSystem& system, const std::vector<double>& scale, double time_scale)
    : sys_(system),
      scale_(scale),
      time_scale_(time_scale),
      nx_(system.diagram().num_states()),
      nw_(nx_ + 1),
      ns_(system.diagram().num_signals()),
      x0_(static_cast<std::size_t>(std::max(1, nx_)), 0.0),
      w_test_(static_cast<std::size_t>(nw_)),
      sx_(static_cast<std::size_t>(ns_) * nw_) {}

void SignalMap::begin(double t0, const double* x0) {
  t0_ = t0;
  std::copy_n(x0, nx_, x0_.data());
  s0_ = sys_.signals();
  ok_ = false;
}

void SignalMap::probe(int j, double h) {
  const std::vector<double>& s = sys_.signals();
  double* col = sx_.data() + static_cast<std::ptrdiff_t>(j) * ns_;
  for (int i = 0; i < ns_; ++i) col[i] = (s[i] - s0_[i]) / h;
}

void SignalMap::finish() {
  rows_.clear();
  for (int i = 0; i < ns_; ++i)
    for (int j = 0; j < nw_; ++j)
      if (sx_[static_cast<std::size_t>(j) * ns_ + i] != 0.0) {
        rows_.push_back(i);
        break;
      }
  const std::size_t nr = rows_.size();
  row_c_.resize(nr);
  row_s_.resize(nr * nw_);
  for (std::size_t k = 0; k < nr; ++k) {
    row_c_[k] = s0_[rows_[k]];
    for (int j = 0; j < nw_; ++j) row_s_[k * nw_ + j] = sx_[static_cast<std::size_t>(j) * ns_ + rows_[k]];
  }
  // The test point, and the offsets it actually has after the rounding of x₀ + w.
  xq_.assign(x0_.begin(), x0_.end());
  for (int j = 0; j < nx_; ++j) {
    xq_[j] = x0_[j] + (0.29 + 0.13 * j) * scale_[j];
    w_test_[j] = xq_[j] - x0_[j];
  }
  const double t = t0_ + 0.37 * time_scale_;
  w_test_[nx_] = t - t0_;
  std::vector<double> dummy(static_cast<std::size_t>(sys_.size()));
  sys_.rhs(t, xq_.data(), dummy.data());
  const std::vector<double>& s = sys_.signals();
  ok_ = true;
  std::size_t next = 0;  // rows_ is increasing
  for (int i = 0; i < ns_ && ok_; ++i) {
    if (next < nr && rows_[next] == i) {
      double v = row_c_[next], mag = std::abs(row_c_[next]);
      for (int j = 0; j < nw_; ++j) {
        const double term = row_s_[next * nw_ + j] * w_test_[j];
        v += term;
        mag += std::abs(term);
      }
      ok_ = std::abs(v - s[i]) <= 1e-9 * (mag + std::abs(s[i]));
      ++next;
    } else {
      ok_ = std::bit_cast<std::uint64_t>(s[i]) == std::bit_cast<std::uint64_t>(s0_[i]);
    }
  }
}

namespace {
/// sig[r[k]] = c[k] + row k of a · w, for the n_w of the loop at compile time.
template <int NW>
void map_rows(const double* __restrict c, const double* __restrict a, const int* __restrict r, std::size_t nr,
              const double* __restrict w, double* __restrict sig) {
  double v[NW];
  for (int j = 0; j < NW; ++j) v[j] = w[j];
  for (std::size_t k = 0; k < nr; ++k, a += NW) {
    double acc = c[k];
    for (int j = 0; j < NW; ++j) acc += a[j] * v[j];
    sig[r[k]] = acc;
  }
}
}  // namespace

void SignalMap::guards(const double* w, double t, const double* x, double* g) {
  const double* c = row_c_.data();
  const double* a = row_s_.data();
  const int* r = rows_.data();
  const std::size_t nr = rows_.size();
  double* sig = sys_.signal_data();
  switch (nw_) {
    case 1:
      map_rows<1>(c, a, r, nr, w, sig);
      break;
    case 2:
      map_rows<2>(c, a, r, nr, w, sig);
      break;
    case 3:
      map_rows<3>(c, a, r, nr, w, sig);
      break;
    case 4:
      map_rows<4>(c, a, r, nr, w, sig);
      break;
    case 5:
      map_rows<5>(c, a, r, nr, w, sig);
      break;
    case 6:
      map_rows<6>(c, a, r, nr, w, sig);
      break;
    default:
      for (std::size_t k = 0; k < nr; ++k, a += nw_) {
        double acc = c[k];
        for (int j = 0; j < nw_; ++j) acc += a[j] * w[j];
        sig[r[k]] = acc;
      }
  }
  sys_.adopt_approximate(t, x);
  sys_.guards_of_signals(t, x, g);
}

}  // namespace pztsim
