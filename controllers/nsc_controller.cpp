#include "controllers/nsc_controller.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"

namespace pztsim {

NscController::NscController(std::string name, nsc::Design design, NscControllerOptions options)
    : Block(std::move(name)), design_(std::move(design)), opt_(std::move(options)) {
  n_ = static_cast<int>(design_.x0.size());
  top_ = static_cast<int>(design_.levels.size()) - 1;
  if (top_ < 0) throw SimulationError("nsc block '" + this->name() + "': the design has no levels");
  if (n_ > kMaxOrder)
    throw SimulationError("nsc block '" + this->name() + "': the design's order " + std::to_string(n_) +
                          " exceeds the largest supported, " + std::to_string(kMaxOrder));
  if (opt_.switching == NscSwitching::Hysteresis && !(opt_.hysteresis > 0 && opt_.hysteresis < 1))
    throw SimulationError("nsc block '" + this->name() + "': hysteresis band must lie in (0, 1)");
  const double level0 = design_.initial_level;
  declare_discrete({"level", "1", level0});
  declare_discrete({"sat", "1", 0.0});
  declare_discrete({"held_u", "m", 0.0});
  declare_discrete({"held_clipped", "1", 0.0});
  declare_discrete({"last_switch_t", "s", -1.0});
  declare_discrete({"last_switch_from", "1", -1.0});
  declare_discrete({"switch_count", "1", 0.0});
  if (opt_.tracking) {
    if (!(design_.step != 0 && std::isfinite(design_.step)))
      throw SimulationError("nsc block '" + this->name() + "': tracking needs a design for a set point != 0");
    // 0: no segment seen yet, so that the first refresh (t = 0) or tick selects the
    // level from x_e(0), which for a reference beyond a step need not be the design's x0.
    declare_discrete({"segment_seen", "1", 0.0});
  }
  declare_input({"x", n_, "state"});
  if (opt_.tracking) {
    declare_input({"r", 1, "m"});
    declare_input({"segment", 1, "1"});
  }
  declare_output({"u", 1, "m"});
  declare_output({"level", 1, "1"});
  declare_output({"xe", n_, "state"});
  declare_output({"clipped", 1, "1"});
  declare_parameter({"H", design_.H, "1", "reference feedforward gain (4)"});
  declare_parameter({"u_s_bar", design_.u_s_bar, "m", "saturation level of u_s (5)"});
  declare_parameter({"levels", static_cast<double>(top_ + 1), "1", "number of levels N+1"});
  if (opt_.sample_period > 0) {
    declare_sample_period(opt_.sample_period);
  } else {
    declare_guard({"enter_inner", Direction::Falling, 2});  // x_eᵀ P x_e − μ²
    declare_guard({"leave", Direction::Rising, 2});
    declare_guard({"sat_high", Direction::Either, 1});  // K x_e ∓ 1
    declare_guard({"sat_low", Direction::Either, 1});
  }
}

NscController::ErrorVec NscController::error_state(const Inputs& u) const {
  const ConstVec x = u[0];
  ErrorVec xe(n_);
  const double scale = opt_.tracking ? u[1][0] / design_.step : 1.0;
  for (int i = 0; i < n_; ++i) xe[i] = x[i] - design_.x_r[i] * scale;
  return xe;
}

double NscController::set_point(const Inputs& u) const { return opt_.tracking ? u[1][0] : design_.step; }

bool NscController::retarget(double t, MutVec d, const Inputs& u) const {
  if (!opt_.tracking || u[2][0] == d[kSegment]) return false;
  d[kSegment] = u[2][0];
  const ErrorVec xe = error_state(u);
  int level = top_;
  for (int j = 0; j <= top_; ++j) {
    const double mu = design_.levels[j].mu;
    if (quad(j, xe) <= mu * mu) {
      level = j;
      break;
    }
  }
  const int from = static_cast<int>(d[kLevel]);
  switch_to(level, t, d);
  return level != from;
}

double NscController::quad(int level, const ErrorVec& xe) const {
  const ErrorVec p_xe = design_.levels[level].P * xe;
  return xe.dot(p_xe);
}

int NscController::inward_level(int level, const ErrorVec& xe) const {
  while (level > 0) {
    const auto& inner = design_.levels[level - 1];
    if (quad(level - 1, xe) <= inner.mu * inner.mu)
      --level;
    else
      break;
  }
  return level;
}

int NscController::reselect_outward(int level, const ErrorVec& xe) const {
  const double band = (1.0 + opt_.hysteresis) * design_.levels[level].mu;
  if (level >= top_ || quad(level, xe) <= band * band) return level;
  for (int j = level + 1; j <= top_; ++j) {
    const double mu = design_.levels[j].mu;
    if (quad(j, xe) <= mu * mu) return j;
  }
  return top_;
}

void NscController::switch_to(int level, double t, MutVec d) const {
  const int from = static_cast<int>(d[kLevel]);
  if (level == from) return;
  d[kLastSwitchFrom] = from;
  d[kLastSwitchT] = t;
  d[kSwitchCount] += 1.0;
  d[kLevel] = level;
}

int NscController::sat_mode(double v, int current) {
  // At exactly ±1 the current mode stands: both sides give the same output there.
  if (v > 1.0) return 1;
  if (v < -1.0) return -1;
  if (v == 1.0 || v == -1.0) return current;
  return 0;
}

void NscController::outputs(double, ConstVec, ConstVec d, const Inputs& u, MutVec y) const {
  const ErrorVec xe = error_state(u);
  const int level = static_cast<int>(d[kLevel]);
  if (opt_.sample_period > 0) {
    y[0] = d[kHeldU];
    y[2 + n_] = d[kHeldClipped];
  } else {
    const int sat = static_cast<int>(d[kSat]);
    const double v = sat == 0 ? v_of(level, xe) : static_cast<double>(sat);
    y[0] = design_.u_s_bar * v + design_.H * set_point(u);
    y[2 + n_] = sat != 0 ? 1.0 : 0.0;
  }
  y[1] = level;
  for (int i = 0; i < n_; ++i) y[2 + i] = xe[i];
}

void NscController::guard_values(double, ConstVec, ConstVec d, const Inputs& u, MutVec g) const {
  const ErrorVec xe = error_state(u);
  const int level = static_cast<int>(d[kLevel]);
  if (level > 0) {
    const double mu = design_.levels[level - 1].mu;
    g[kEnterInner] = quad(level - 1, xe) - mu * mu;
  } else {
    g[kEnterInner] = 1.0;
  }
  if (opt_.switching == NscSwitching::Hysteresis && level < top_) {
    const double band = (1.0 + opt_.hysteresis) * design_.levels[level].mu;
    g[kLeave] = quad(level, xe) - band * band;
  } else {
    g[kLeave] = -1.0;
  }
  const double v = v_of(level, xe);
  g[kSatHigh] = v - 1.0;
  g[kSatLow] = v + 1.0;
}

EventEffect NscController::on_guard(int guard, int direction, double t, MutVec, MutVec d, const Inputs& u) const {
  const ErrorVec xe = error_state(u);
  const int level = static_cast<int>(d[kLevel]);
  EventEffect effect;
  if (guard == kEnterInner && level > 0) {
    switch_to(inward_level(level - 1, xe), t, d);
    effect.vector_field_changed = true;
  } else if (guard == kLeave) {
    switch_to(reselect_outward(level, xe), t, d);
    effect.vector_field_changed = true;
  } else if (guard == kSatHigh || guard == kSatLow) {
    const int sat = static_cast<int>(d[kSat]);
    int next = sat;
    if (guard == kSatHigh) next = direction > 0 ? 1 : (sat == 1 ? 0 : sat);
    if (guard == kSatLow) next = direction < 0 ? -1 : (sat == -1 ? 0 : sat);
    if (next != sat) {
      d[kSat] = next;
      effect.vector_field_changed = true;
    }
  }
  return effect;
}

EventEffect NscController::refresh_modes(double t, ConstVec, MutVec d, const Inputs& u) const {
  if (opt_.sample_period > 0) return {};
  const bool moved = retarget(t, d, u);
  const ErrorVec xe = error_state(u);
  const int sat = static_cast<int>(d[kSat]);
  const int next = sat_mode(v_of(static_cast<int>(d[kLevel]), xe), sat);
  if (next == sat) return moved ? EventEffect{true, false} : EventEffect{};
  d[kSat] = next;
  return {true, false};
}

EventEffect NscController::on_tick(std::int64_t, double t, MutVec, MutVec d, const Inputs& u) const {
  retarget(t, d, u);
  const ErrorVec xe = error_state(u);
  int level = inward_level(static_cast<int>(d[kLevel]), xe);
  if (opt_.switching == NscSwitching::Hysteresis) level = reselect_outward(level, xe);
  switch_to(level, t, d);
  const double v = v_of(level, xe);
  const double s = std::clamp(v, -1.0, 1.0);
  const double u_new = design_.u_s_bar * s + design_.H * set_point(u);
  const bool changed = u_new != d[kHeldU];
  d[kHeldU] = u_new;
  d[kHeldClipped] = std::abs(v) > 1.0 ? 1.0 : 0.0;
  return {changed, false};
}

}  // namespace pztsim
