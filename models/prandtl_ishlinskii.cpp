#include "models/prandtl_ishlinskii.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/checks.hpp"
#include "core/error.hpp"

namespace pztsim {

namespace {

PrandtlIshlinskiiParams checked(PrandtlIshlinskiiParams p, const std::string& who) {
  validate_prandtl_ishlinskii(p, who);
  return p;
}

std::string indexed(const std::string& prefix, const char* name, std::size_t i) {
  std::string s = prefix;  // built by append: GCC 12 -Wrestrict false positive
  s.append(name).append(std::to_string(i + 1));
  return s;
}

}  // namespace

void validate_prandtl_ishlinskii_operator(const PrandtlIshlinskiiOperator& op, const std::string& who,
                                          const std::string& key_prefix, bool nonnegative_weights) {
  require_finite(op.w0 > 0.0, who, key_prefix + "w0", op.w0, "", "w0 > 0 (finite)");
  if (op.w.size() != op.r.size())
    throw_violation(who, key_prefix + "w", std::to_string(op.w.size()) + " weights",
                    "one weight per threshold (" + std::to_string(op.r.size()) + " thresholds)");
  double partial = op.w0;
  for (std::size_t i = 0; i < op.r.size(); ++i) {
    const std::string rk = indexed(key_prefix, "r", i), wk = indexed(key_prefix, "w", i);
    if (i == 0) {
      require_finite(op.r[0] > 0.0, who, rk, op.r[0], "V", "r1 > 0 (finite; the linear term w0 is the threshold 0)");
    } else {
      require_finite(op.r[i] > op.r[i - 1], who, rk, op.r[i], "V",
                     "r" + std::to_string(i + 1) + " > r" + std::to_string(i) + " = " + value_text(op.r[i - 1], "V") +
                         " (thresholds strictly increasing, finite)");
    }
    if (nonnegative_weights) {
      require_finite(op.w[i] >= 0.0, who, wk, op.w[i], "", "w" + std::to_string(i + 1) + " >= 0 (finite)");
    } else {
      partial += op.w[i];
      require_finite(
          partial > 0.0 && std::isfinite(partial), who, wk, op.w[i], "",
          "w0 + w1 + ... + w" + std::to_string(i + 1) + " > 0 (finite; the sum is " + value_text(partial) + ")");
    }
  }
}

void validate_prandtl_ishlinskii(const PrandtlIshlinskiiParams& p, const std::string& who,
                                 const std::string& key_prefix) {
  const auto key = [&](const char* name) { return key_prefix + name; };
  require_finite(p.d > 0.0, who, key("d"), p.d, "m/V", "d > 0 (finite)");
  validate_prandtl_ishlinskii_operator(p.op, who, key_prefix, true);
  if (p.op.r.empty())
    throw_violation(who, key("r"), "0 thresholds", "at least one play operator (r1; the linear case is w0 alone)");
  if (!p.z0.empty() && p.z0.size() != p.op.r.size())
    throw_violation(who, key("z0"), std::to_string(p.z0.size()) + " values",
                    "z0 empty or one value per threshold (" + std::to_string(p.op.r.size()) + " thresholds)");
  for (std::size_t i = 0; i < p.z0.size(); ++i) {
    std::string k = key("z0_");
    k.append(std::to_string(i + 1));
    require_finite(true, who, k, p.z0[i], "V", k + " finite");
  }
  require_finite(true, who, key("v0"), p.v0, "V", "v0 finite");
  require_finite(p.rate_gain >= 0.0, who, key("rate_gain"), p.rate_gain, "s",
                 "rate_gain >= 0 (finite; 0: rate independent)");
  require_finite(p.rate_tau > 0.0, who, key("rate_tau"), p.rate_tau, "s", "rate_tau > 0 (finite)");
  require_finite(p.z_typical > 0.0, who, key("z_typical"), p.z_typical, "V", "z_typical > 0 (finite)");
}

double play_update(double v, double r, double z) { return std::max(v - r, std::min(v + r, z)); }

std::vector<double> initial_play_state(const PrandtlIshlinskiiParams& p) {
  std::vector<double> z(p.op.r.size(), 0.0);
  for (std::size_t i = 0; i < z.size(); ++i) z[i] = play_update(p.v0, p.op.r[i], p.z0.empty() ? 0.0 : p.z0[i]);
  return z;
}

std::vector<double> apply_prandtl_ishlinskii(const PrandtlIshlinskiiOperator& op, std::span<const double> v,
                                             std::vector<double>& z, std::span<const double> shift) {
  const std::size_t m = op.r.size();
  if (op.w.size() != m) throw std::invalid_argument("apply_prandtl_ishlinskii: one weight per threshold");
  if (z.empty()) z.assign(m, 0.0);
  if (z.size() != m) throw std::invalid_argument("apply_prandtl_ishlinskii: z must have one value per threshold");
  if (!shift.empty() && shift.size() != v.size())
    throw std::invalid_argument("apply_prandtl_ishlinskii: shift must be empty or have one value per sample");
  std::vector<double> y(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) {
    const double s = shift.empty() ? 0.0 : shift[k];
    double acc = op.w0 * v[k];
    for (std::size_t i = 0; i < m; ++i) {
      z[i] = play_update(v[k], op.r[i] + s, z[i]);
      acc += op.w[i] * z[i];
    }
    y[k] = acc;
  }
  return y;
}

std::vector<double> apply_prandtl_ishlinskii(const PrandtlIshlinskiiOperator& op, std::span<const double> v) {
  std::vector<double> z(op.r.size(), 0.0);
  return apply_prandtl_ishlinskii(op, v, z);
}

PrandtlIshlinskiiOperator invert_prandtl_ishlinskii(const PrandtlIshlinskiiOperator& op) {
  validate_prandtl_ishlinskii_operator(op, "invert_prandtl_ishlinskii", "", false);
  const std::size_t m = op.r.size();
  PrandtlIshlinskiiOperator inv;
  inv.w0 = 1.0 / op.w0;
  inv.r.resize(m);
  inv.w.resize(m);
  // r_i' = w0 r_i + Σ_{j<i} w_j (r_i − r_j) = W_{i−1} r_i − Σ_{j<i} w_j r_j (r_0 = 0).
  double w_prev = op.w0, moment = 0.0;  // W_{i−1}, Σ_{j<i} w_j r_j
  for (std::size_t i = 0; i < m; ++i) {
    inv.r[i] = w_prev * op.r[i] - moment;
    const double w_now = w_prev + op.w[i];
    inv.w[i] = -op.w[i] / (w_now * w_prev);
    moment += op.w[i] * op.r[i];
    w_prev = w_now;
  }
  return inv;
}

std::vector<double> inverse_play_state(const PrandtlIshlinskiiOperator& op, std::span<const double> z) {
  const std::size_t m = op.r.size();
  if (z.size() != m || op.w.size() != m)
    throw std::invalid_argument("inverse_play_state: z and the weights must have one value per threshold");
  std::vector<double> zi(m);
  double w_sum = op.w0, tail = 0.0;  // W_i, Σ_{j>i} w_j z_j
  for (std::size_t i = 0; i < m; ++i) w_sum += op.w[i];
  for (std::size_t k = m; k-- > 0;) {
    zi[k] = w_sum * z[k] + tail;
    tail += op.w[k] * z[k];
    w_sum -= op.w[k];
  }
  return zi;
}

// ------------------------------------------------ PlayOperatorBank

PlayOperatorBank::PlayOperatorBank(std::vector<double> thresholds, double rate_gain, double rate_tau)
    : r_(std::move(thresholds)), lambda_(rate_gain), tau_(rate_tau) {}

double PlayOperatorBank::threshold(std::size_t i, ConstVec x) const {
  return rate_dependent() ? r_[i] + lambda_ * x[r_.size()] : r_[i];
}

double PlayOperatorBank::rate_filter_derivative(ConstVec x, double vdot) const {
  return rate_dependent() ? (std::abs(vdot) - x[r_.size()]) / tau_ : 0.0;
}

int PlayOperatorBank::select_mode(double gap, double r, double up_rate, double down_rate, int current, bool initial) {
  if (current == 1 && up_rate >= 0.0) return 1;
  if (current == -1 && down_rate <= 0.0) return -1;
  if (gap >= r && (up_rate > 0.0 || (initial && up_rate == 0.0))) return 1;
  if (gap <= -r && (down_rate < 0.0 || (initial && down_rate == 0.0))) return -1;
  return 0;
}

void PlayOperatorBank::derivatives(ConstVec x, ConstVec d, double vdot, MutVec xdot) const {
  const double up = up_edge_rate(x, vdot), down = down_edge_rate(x, vdot);
  for (std::size_t i = 0; i < r_.size(); ++i) xdot[i] = d[i] == 1.0 ? up : (d[i] == -1.0 ? down : 0.0);
  if (rate_dependent()) xdot[r_.size()] = rate_filter_derivative(x, vdot);
}

void PlayOperatorBank::guard_values(ConstVec x, ConstVec d, double v, double vdot, MutVec g) const {
  bool any_up = false, any_down = false;
  for (std::size_t i = 0; i < r_.size(); ++i) {
    any_up |= d[i] == 1.0;
    any_down |= d[i] == -1.0;
    const bool riding = d[i] == 1.0 || d[i] == -1.0;
    g[GuardFirstEdge + i] = riding ? -r_[i] : std::abs(v - x[i]) - threshold(i, x);
  }
  g[GuardUpTurn] = any_up ? -up_edge_rate(x, vdot) : -1.0;
  g[GuardDownTurn] = any_down ? down_edge_rate(x, vdot) : -1.0;
}

EventEffect PlayOperatorBank::on_guard(int guard, MutVec x, MutVec d, double v, double vdot) const {
  if (guard == GuardUpTurn || guard == GuardDownTurn) {
    const double side = guard == GuardUpTurn ? 1.0 : -1.0;  // the riders' mode
    for (std::size_t i = 0; i < r_.size(); ++i) {
      if (d[i] != side) continue;
      x[i] = v - side * threshold(i, x);
      d[i] = 0.0;
    }
    return {true, true};
  }
  const auto i = static_cast<std::size_t>(guard - GuardFirstEdge);
  const double r = threshold(i, x), side = v - x[i] >= 0.0 ? 1.0 : -1.0;
  x[i] = v - side * r;  // onto the edge reached
  d[i] = select_mode(side * r, r, up_edge_rate(x, vdot), down_edge_rate(x, vdot), 0);
  return {true, true};
}

EventEffect PlayOperatorBank::refresh_modes(ConstVec x, MutVec d, double v, double vdot) const {
  const double up = up_edge_rate(x, vdot), down = down_edge_rate(x, vdot);
  bool changed = false;
  for (std::size_t i = 0; i < r_.size(); ++i) {
    const bool initial = d[i] == kUnselected;
    const int current = d[i] == 1.0 ? 1 : (d[i] == -1.0 ? -1 : 0);
    const int next = select_mode(v - x[i], threshold(i, x), up, down, current, initial);
    if (next == current && d[i] == static_cast<double>(current)) continue;
    d[i] = next;
    changed = true;
  }
  if (!changed) return {};
  return {true, false};
}

int PlayOperatorBank::first_outside_band(ConstVec x, double v) const {
  constexpr double eps = 64 * std::numeric_limits<double>::epsilon();
  for (std::size_t i = 0; i < r_.size(); ++i) {
    const double r = threshold(i, x);
    if (std::abs(v - x[i]) > r + eps * (std::abs(v) + std::abs(x[i]) + r)) return static_cast<int>(i);
  }
  return -1;
}

// ------------------------------------------------ PrandtlIshlinskiiPzt

PrandtlIshlinskiiPzt::PrandtlIshlinskiiPzt(std::string name, PrandtlIshlinskiiParams p)
    : Block(std::move(name)),
      who_("prandtl_ishlinskii_pzt block '" + this->name() + "'"),
      p_(checked(std::move(p), who_)),
      bank_(p_.op.r, p_.rate_gain, p_.rate_tau) {
  const std::size_t m = p_.op.r.size();
  const std::vector<double> z_init = initial_play_state(p_);
  for (std::size_t i = 0; i < m; ++i) declare_state({indexed("", "z", i), "V", p_.z_typical, z_init[i]});
  if (bank_.rate_dependent()) declare_state({"q", "V/s", 1.0 / p_.rate_gain, 0.0});
  for (std::size_t i = 0; i < m; ++i) declare_discrete({indexed("", "mode", i), "", PlayOperatorBank::kUnselected});
  declare_input({"v", 1, "V"});
  declare_input({"vdot", 1, "V/s"});
  declare_output({"x", 1, "m"});
  declare_output({"h", 1, "m"});
  declare_output({"z", static_cast<int>(m), "V"});
  declare_guard({"up_turn", Direction::Rising});
  declare_guard({"down_turn", Direction::Rising});
  for (std::size_t i = 0; i < m; ++i) declare_guard({indexed("", "edge", i), Direction::Rising});
  declare_parameter({"d", p_.d, "m/V", "piezoelectric gain of x_p = d (w0 V + sum w_i z_i)"});
  declare_parameter({"w0", p_.op.w0, "1", "weight of the linear term (> 0)"});
  for (std::size_t i = 0; i < m; ++i) {
    const std::string id = std::to_string(i + 1);
    declare_parameter({indexed("", "r", i), p_.op.r[i], "V", "threshold of play operator " + id});
    declare_parameter({indexed("", "w", i), p_.op.w[i], "1", "weight of play operator " + id + " (>= 0)"});
  }
  declare_parameter({"v0", p_.v0, "V", "drive voltage at t = 0 (the initial play state is taken to it)"});
  declare_parameter({"rate_gain", p_.rate_gain, "s", "threshold growth per V/s of filtered |vdot| (0: off)"});
  declare_parameter({"rate_tau", p_.rate_tau, "s", "time constant of the |vdot| filter of the thresholds"});
}

double PrandtlIshlinskiiPzt::stroke(double v, ConstVec z) const {
  double acc = p_.op.w0 * v;
  for (std::size_t i = 0; i < p_.op.r.size(); ++i) acc += p_.op.w[i] * z[i];
  return p_.d * acc;
}

void PrandtlIshlinskiiPzt::outputs(double, ConstVec x, ConstVec, const Inputs& u, MutVec y) const {
  const double v = u.scalar(InputV);
  y[0] = stroke(v, x);
  y[1] = p_.d * v - y[0];
  for (std::size_t i = 0; i < p_.op.r.size(); ++i) y[2 + i] = x[i];
}

void PrandtlIshlinskiiPzt::derivatives(double, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const {
  bank_.derivatives(x, d, u.scalar(InputVdot), xdot);
}

void PrandtlIshlinskiiPzt::guard_values(double, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const {
  bank_.guard_values(x, d, u.scalar(InputV), u.scalar(InputVdot), g);
}

EventEffect PrandtlIshlinskiiPzt::on_guard(int guard, int, double, MutVec x, MutVec d, const Inputs& u) const {
  return bank_.on_guard(guard, x, d, u.scalar(InputV), u.scalar(InputVdot));
}

EventEffect PrandtlIshlinskiiPzt::refresh_modes(double t, ConstVec x, MutVec d, const Inputs& u) const {
  const double v = u.scalar(InputV);
  if (t == 0.0) {
    if (const int i = bank_.first_outside_band(x, v); i >= 0) {
      const auto k = static_cast<std::size_t>(i);
      throw_violation(who_, "v0", p_.v0, "V",
                      "v0 = V(0) = " + value_text(v, "V") + " (play operator " + std::to_string(i + 1) +
                          ": |V(0) - z(0)| = " + value_text(std::abs(v - x[k]), "V") +
                          " exceeds r = " + value_text(bank_.threshold(k, x), "V") + ")");
    }
  }
  return bank_.refresh_modes(x, d, v, u.scalar(InputVdot));
}

}  // namespace pztsim
