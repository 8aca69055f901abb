#include "core/hybrid_system.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>

namespace pztsim {

HybridSystem::HybridSystem(const Diagram& diagram, const std::vector<double>& discrete, std::vector<double>& signals)
    : diagram_(diagram),
      d_(discrete),
      signals_(signals),
      mask_(diagram.num_guards(), 0),
      n_(std::max(1, diagram.num_states())),
      cached_x_(static_cast<std::size_t>(diagram.num_states())),
      cached_d_(discrete.size()) {}

namespace {
/// Bitwise equality of n doubles (a NaN equals itself, −0 differs from +0), without
/// a branch per element so that it vectorises (n is a few dozen).
bool same_bits(const double* a, const double* b, std::size_t n) {
  std::uint64_t diff = 0;
  for (std::size_t i = 0; i < n; ++i) diff |= std::bit_cast<std::uint64_t>(a[i]) ^ std::bit_cast<std::uint64_t>(b[i]);
  return diff == 0;
}
}  // namespace

bool HybridSystem::cache_matches(double t, const double* x) {
  const std::size_t nx = cached_x_.size();
  return cached_ && t == cached_t_ && same_discrete() && same_bits(cached_x_.data(), x, nx);
}

bool HybridSystem::same_discrete() {
  if (d_verified_) return true;
  d_verified_ = cached_d_.size() == d_.size() && same_bits(cached_d_.data(), d_.data(), d_.size());
  return d_verified_;
}

void HybridSystem::adopt(double t, const double* x) {
  cached_t_ = t;
  std::copy_n(x, cached_x_.size(), cached_x_.data());
  cached_d_.assign(d_.begin(), d_.end());
  cached_ = true;
  approximate_ = false;
  d_verified_ = true;
}

void HybridSystem::adopt_approximate(double t, const double* x) {
  cached_t_ = t;
  std::copy_n(x, cached_x_.size(), cached_x_.data());
  if (!d_verified_) cached_d_.assign(d_.begin(), d_.end());  // verified: cached_d_ is bitwise d_ already
  cached_ = true;
  approximate_ = true;
  d_verified_ = true;
}

void HybridSystem::evaluate_outputs(double t, const double* x) {
  // signals_ hold a complete evaluation at cached_d_ while cached_ is true: at the
  // same d only the live blocks need recomputing (Diagram::evaluate_live, bitwise the
  // same signals); a new d needs them all.
  // d is compared once after each discrete_may_change(), not at every evaluation.
  const bool same_d = cached_ && same_discrete();
  const std::size_t nx = cached_x_.size();
  if (same_d && !approximate_ && t == cached_t_ && same_bits(cached_x_.data(), x, nx)) return;
  cached_ = false;  // stays false if evaluate throws
  approximate_ = false;
  if (same_d) {
    diagram_.evaluate_live(t, x, d_.data(), signals_.data());
  } else {
    diagram_.evaluate(t, x, d_.data(), signals_.data());
    cached_d_.assign(d_.begin(), d_.end());
  }
  cached_t_ = t;
  std::copy_n(x, nx, cached_x_.data());
  cached_ = true;
  d_verified_ = true;
}

void HybridSystem::rhs(double t, const double* x, double* xdot) {
  evaluate_outputs(t, x);
  if (diagram_.num_states() == 0) {
    xdot[0] = 0.0;
    return;
  }
  const double* d = d_.data();
  for (const BlockSlot& sl : diagram_.state_slots())
    sl.block->derivatives(t, ConstVec(x + sl.x_off, static_cast<std::size_t>(sl.nx)),
                          ConstVec(d + sl.d_off, static_cast<std::size_t>(sl.nd)),
                          diagram_.inputs_of(sl, signals_.data()),
                          MutVec(xdot + sl.x_off, static_cast<std::size_t>(sl.nx)));
}

void HybridSystem::guards(double t, const double* x, double* g) {
  evaluate_outputs(t, x);
  guards_of_signals(t, x, g);
}

void HybridSystem::guards_of_signals(double t, const double* x, double* g) {
  const double* d = d_.data();
  for (const BlockSlot& sl : diagram_.guard_slots()) {
    sl.block->guard_values(t, ConstVec(x + sl.x_off, static_cast<std::size_t>(sl.nx)),
                           ConstVec(d + sl.d_off, static_cast<std::size_t>(sl.nd)),
                           diagram_.inputs_of(sl, signals_.data()),
                           MutVec(g + sl.g_off, static_cast<std::size_t>(sl.ng)));
    if (any_masked_)
      for (int k = 0; k < sl.ng; ++k)
        if (mask_[sl.g_off + k]) g[sl.g_off + k] = 1.0;
  }
}

std::vector<int> HybridSystem::directions() const {
  std::vector<int> dir(diagram_.num_guards(), 0);
  for (int b = 0; b < diagram_.num_blocks(); ++b) {
    const auto& gs = diagram_.block(b).guards();
    for (std::size_t k = 0; k < gs.size(); ++k) dir[diagram_.guard_offset(b) + k] = static_cast<int>(gs[k].direction);
  }
  return dir;
}

std::vector<double> HybridSystem::abs_tolerances(double atol_scale) const {
  std::vector<double> atol(n_, atol_scale);
  for (int b = 0; b < diagram_.num_blocks(); ++b) {
    const auto& st = diagram_.block(b).states();
    for (std::size_t i = 0; i < st.size(); ++i) atol[diagram_.state_offset(b) + i] = atol_scale * st[i].typical;
  }
  return atol;
}

}  // namespace pztsim
