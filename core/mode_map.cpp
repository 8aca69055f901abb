#include "core/mode_map.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

namespace pztsim {

namespace {
/// A mapped value agrees with the evaluated one to rounding: within 1e-9 of the
/// magnitudes in play (the sum of the map's terms', the evaluated value's).
bool agrees(double mapped, double evaluated, double magnitude) {
  return std::abs(mapped - evaluated) <= 1e-9 * (magnitude + std::abs(evaluated));
}
}  // namespace

ModeMap::ModeMap(HybridSystem& system, const std::vector<double>& scale, double time_scale)
    : sys_(system),
      scale_(scale),
      time_scale_(time_scale),
      nx_(system.diagram().num_states()),
      nw_(nx_ + 1),
      nq_(nw_ * (nw_ + 1) / 2),
      ns_(system.diagram().num_signals()),
      ng_(system.num_guards()),
      degree_(static_cast<std::size_t>(ng_), -1),
      x0_(static_cast<std::size_t>(std::max(1, nx_)), 0.0),
      sx_(static_cast<std::size_t>(ns_) * nw_),
      g0_(static_cast<std::size_t>(ng_)),
      gp_(static_cast<std::size_t>(ng_) * nw_),
      hp_(static_cast<std::size_t>(nw_)),
      gm_(static_cast<std::size_t>(ng_) * nw_),
      hm_(static_cast<std::size_t>(nw_)),
      gmix_(static_cast<std::size_t>(ng_) * nq_),
      w_test_(static_cast<std::size_t>(nw_)),
      g_test_(static_cast<std::size_t>(ng_)),
      wq_(static_cast<std::size_t>(nw_)),
      gq_(static_cast<std::size_t>(ng_)),
      gc_(static_cast<std::size_t>(ng_)),
      gb_(static_cast<std::size_t>(ng_) * nw_),
      gq_coef_(static_cast<std::size_t>(ng_) * nq_) {
  const Diagram& dg = system.diagram();
  for (int b = 0; b < dg.num_blocks(); ++b) {
    const auto& gs = dg.block(b).guards();
    for (std::size_t k = 0; k < gs.size(); ++k) {
      const int deg = gs[k].degree;
      degree_[static_cast<std::size_t>(dg.guard_offset(b)) + k] = deg;
      all_declared_ = all_declared_ && deg >= 0 && deg <= 2;
      any_quadratic_ = any_quadratic_ || deg == 2;
    }
  }
  // The monomials' scratch in map_guards() holds 64: n_w ≤ 10.
  if (any_quadratic_ && nq_ > 64) all_declared_ = false;
}

void ModeMap::begin(double t0, const double* x0) {
  t0_ = t0;
  std::copy_n(x0, nx_, x0_.data());
  s0_ = sys_.signals();
  if (all_declared_) sys_.guards_of_signals(t0, x0_.data(), g0_.data());
  signals_ok_ = guards_ok_ = false;
  steps_ = 0;
  fit_at_ = -1;
}

void ModeMap::probe(int j, double t, const double* x, double h) {
  hp_[j] = h;
  const std::vector<double>& s = sys_.signals();
  double* col = sx_.data() + static_cast<std::ptrdiff_t>(j) * ns_;
  for (int i = 0; i < ns_; ++i) col[i] = (s[i] - s0_[i]) / h;
  if (all_declared_) sys_.guards_of_signals(t, x, gp_.data() + static_cast<std::ptrdiff_t>(j) * ng_);
}

void ModeMap::finish() {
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
  // The test point (evaluate_at leaves its actual offsets in w_test_).
  for (int j = 0; j < nx_; ++j) w_test_[j] = (0.29 + 0.13 * j) * scale_[j];
  w_test_[nx_] = 0.37 * time_scale_;
  evaluate_at(w_test_, g_test_);
  const std::vector<double>& s = sys_.signals();
  signals_ok_ = true;
  std::size_t next = 0;  // rows_ is increasing
  for (int i = 0; i < ns_ && signals_ok_; ++i) {
    if (next < nr && rows_[next] == i) {
      double v = row_c_[next], mag = std::abs(row_c_[next]);
      for (int j = 0; j < nw_; ++j) {
        const double term = row_s_[next * nw_ + j] * w_test_[j];
        v += term;
        mag += std::abs(term);
      }
      signals_ok_ = agrees(v, s[i], mag);
      ++next;
    } else {
      signals_ok_ = std::bit_cast<std::uint64_t>(s[i]) == std::bit_cast<std::uint64_t>(s0_[i]);
    }
  }
  if (!signals_ok_ || !all_declared_ || ng_ == 0) return;
  if (any_quadratic_)
    fit_at_ = 4L * nq_;
  else
    fit();
}

void ModeMap::evaluate_at(std::vector<double>& w, std::vector<double>& g) {
  xq_.assign(x0_.begin(), x0_.end());
  for (int j = 0; j < nx_; ++j) {
    xq_[j] = x0_[j] + w[j];
    w[j] = xq_[j] - x0_[j];
  }
  const double t = t0_ + w[nx_];
  w[nx_] = t - t0_;
  sys_.guards(t, xq_.data(), g.data());
}

void ModeMap::fit_quadratic() {
  // The probes −h_j e_j (t₀ − τ_s for j = n_x), then h_j e_j + h_l e_l (j < l).
  for (int j = 0; j < nw_; ++j) {
    std::fill(wq_.begin(), wq_.end(), 0.0);
    wq_[j] = -(j < nx_ ? scale_[j] : time_scale_);
    evaluate_at(wq_, gq_);
    hm_[j] = -wq_[j];
    std::copy(gq_.begin(), gq_.end(), gm_.begin() + static_cast<std::ptrdiff_t>(j) * ng_);
  }
  int m = 0;
  for (int j = 0; j < nw_; ++j)
    for (int l = j + 1; l < nw_; ++l, ++m) {
      std::fill(wq_.begin(), wq_.end(), 0.0);
      wq_[j] = hp_[j];
      wq_[l] = hp_[l];
      evaluate_at(wq_, gq_);
      std::copy(gq_.begin(), gq_.end(), gmix_.begin() + static_cast<std::ptrdiff_t>(m) * ng_);
    }
  fit();
  // The probes moved the signals: the sample at this step's end evaluates them again.
  sys_.invalidate();
}

void ModeMap::fit() {
  // q over the monomials w_j w_l (j ≤ l) in order; the index of (j, l):
  const auto qi = [this](int j, int l) { return j * nw_ - j * (j - 1) / 2 + (l - j); };
  std::fill(gb_.begin(), gb_.end(), 0.0);
  std::fill(gq_coef_.begin(), gq_coef_.end(), 0.0);
  quadratic_.clear();
  for (int k = 0; k < ng_; ++k) {
    const double c = g0_[k];
    gc_[k] = c;
    double* b = gb_.data() + static_cast<std::ptrdiff_t>(k) * nw_;
    double* q = gq_coef_.data() + static_cast<std::ptrdiff_t>(k) * nq_;
    const auto gp = [&](int j) { return gp_[static_cast<std::size_t>(j) * ng_ + k]; };
    if (degree_[k] == 1) {
      for (int j = 0; j < nw_; ++j) b[j] = (gp(j) - c) / hp_[j];
    } else if (degree_[k] == 2) {
      // g(h⁺ e_j) = c + b_j h⁺ + q_jj h⁺², g(−h⁻ e_j) = c − b_j h⁻ + q_jj h⁻².
      for (int j = 0; j < nw_; ++j) {
        const double up = (gp(j) - c) / hp_[j];
        const double down = (gm_[static_cast<std::size_t>(j) * ng_ + k] - c) / hm_[j];
        const double qjj = (up + down) / (hp_[j] + hm_[j]);
        q[qi(j, j)] = qjj;
        b[j] = up - qjj * hp_[j];
      }
      int m = 0;
      for (int j = 0; j < nw_; ++j)
        for (int l = j + 1; l < nw_; ++l, ++m)
          q[qi(j, l)] = (gmix_[static_cast<std::size_t>(m) * ng_ + k] - gp(j) - gp(l) + c) / (hp_[j] * hp_[l]);
      if (std::any_of(q, q + nq_, [](double v) { return v != 0.0; })) quadratic_.push_back(k);
    }
  }
  // The check at the test point.
  guards_ok_ = true;
  for (int k = 0; k < ng_ && guards_ok_; ++k) {
    const double* b = gb_.data() + static_cast<std::ptrdiff_t>(k) * nw_;
    const double* q = gq_coef_.data() + static_cast<std::ptrdiff_t>(k) * nq_;
    double v = gc_[k], mag = std::abs(gc_[k]);
    for (int j = 0; j < nw_; ++j) {
      v += b[j] * w_test_[j];
      mag += std::abs(b[j] * w_test_[j]);
      for (int l = j; l < nw_; ++l) {
        const double term = q[qi(j, l)] * w_test_[j] * w_test_[l];
        v += term;
        mag += std::abs(term);
      }
    }
    guards_ok_ = agrees(v, g_test_[k], mag);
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

void ModeMap::guards(const double* w, double t, const double* x, double* g) {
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
  if (guards_ok_)
    map_guards(w, g);
  else
    sys_.guards_of_signals(t, x, g);
}

namespace {
/// g[k] = c[k] + row k of b · w, for the n_w of the loop at compile time.
template <int NW>
void affine_guards(const double* __restrict c, const double* __restrict b, int ng, const double* __restrict w,
                   double* __restrict g) {
  double v[NW];
  for (int j = 0; j < NW; ++j) v[j] = w[j];
  for (int k = 0; k < ng; ++k, b += NW) {
    double acc = c[k];
    for (int j = 0; j < NW; ++j) acc += b[j] * v[j];
    g[k] = acc;
  }
}
}  // namespace

void ModeMap::map_guards(const double* w, double* g) const {
  const double* c = gc_.data();
  const double* b = gb_.data();
  switch (nw_) {
    case 1:
      affine_guards<1>(c, b, ng_, w, g);
      break;
    case 2:
      affine_guards<2>(c, b, ng_, w, g);
      break;
    case 3:
      affine_guards<3>(c, b, ng_, w, g);
      break;
    case 4:
      affine_guards<4>(c, b, ng_, w, g);
      break;
    case 5:
      affine_guards<5>(c, b, ng_, w, g);
      break;
    case 6:
      affine_guards<6>(c, b, ng_, w, g);
      break;
    default:
      for (int k = 0; k < ng_; ++k) {
        double acc = c[k];
        for (int j = 0; j < nw_; ++j) acc += b[static_cast<std::size_t>(k) * nw_ + j] * w[j];
        g[k] = acc;
      }
  }
  if (!quadratic_.empty()) {
    double m[64];  // the monomials w_j w_l, j ≤ l (the constructor keeps n_q ≤ 64)
    int i = 0;
    for (int j = 0; j < nw_; ++j)
      for (int l = j; l < nw_; ++l) m[i++] = w[j] * w[l];
    for (int k : quadratic_) {
      const double* q = gq_coef_.data() + static_cast<std::ptrdiff_t>(k) * nq_;
      double acc = 0.0;
      for (int n = 0; n < nq_; ++n) acc += q[n] * m[n];
      g[k] += acc;
    }
  }
  if (sys_.any_masked())
    for (int k = 0; k < ng_; ++k)
      if (sys_.masked(k)) g[k] = 1.0;
}

}  // namespace pztsim
