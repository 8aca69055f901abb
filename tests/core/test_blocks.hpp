#pragma once
// Small blocks with known exact behaviour, for testing the simulator itself.
#include <cmath>
#include <vector>

#include "core/block.hpp"
#include "core/diagram.hpp"
#include "core/simulator.hpp"

namespace pztsim::testing_blocks {

class Constant : public Block {
 public:
  Constant(std::string n, double v) : Block(std::move(n)), v_(v) { declare_output({"y", 1, ""}); }
  std::string kind() const override { return "test_constant"; }
  bool affine_between_events() const override { return true; }
  void outputs(double, ConstVec, ConstVec, const Inputs&, MutVec y) const override { y[0] = v_; }

 private:
  double v_;
};

class Ramp : public Block {
 public:
  Ramp(std::string n, double slope) : Block(std::move(n)), a_(slope) { declare_output({"y", 1, ""}); }
  std::string kind() const override { return "test_ramp"; }
  bool affine_between_events() const override { return true; }
  void outputs(double t, ConstVec, ConstVec, const Inputs&, MutVec y) const override { y[0] = a_ * t; }

 private:
  double a_;
};

/// τ ẋ = u − x, y = x.
class Lag : public Block {
 public:
  Lag(std::string n, double tau) : Block(std::move(n)), tau_(tau) {
    declare_state({"x", "", 1.0});
    declare_input({"u", 1, ""});
    declare_output({"y", 1, ""});
  }
  std::string kind() const override { return "test_lag"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int) const override { return false; }
  void outputs(double, ConstVec x, ConstVec, const Inputs&, MutVec y) const override { y[0] = x[0]; }
  void derivatives(double, ConstVec x, ConstVec, const Inputs& u, MutVec dx) const override {
    dx[0] = (u.scalar(0) - x[0]) / tau_;
  }

 private:
  double tau_;
};

/// Output 0 until the input rises through c, then 1 (latched).
class Threshold : public Block {
 public:
  Threshold(std::string n, double c) : Block(std::move(n)), c_(c) {
    declare_discrete({"on", "", 0.0});
    declare_input({"u", 1, ""});
    declare_output({"y", 1, ""});
    declare_guard({"cross", Direction::Rising});
  }
  std::string kind() const override { return "test_threshold"; }
  bool affine_between_events() const override { return true; }
  void outputs(double, ConstVec, ConstVec d, const Inputs&, MutVec y) const override { y[0] = d[0]; }
  void guard_values(double, ConstVec, ConstVec d, const Inputs& u, MutVec g) const override {
    g[0] = d[0] > 0.5 ? -1.0 : u.scalar(0) - c_;
  }
  EventEffect on_guard(int, int, double, MutVec, MutVec d, const Inputs&) const override {
    d[0] = 1.0;
    return {true, false};
  }

 private:
  double c_;
};

/// y = k u (direct feedthrough).
class Gain : public Block {
 public:
  Gain(std::string n, double k) : Block(std::move(n)), k_(k) {
    declare_input({"u", 1, ""});
    declare_output({"y", 1, ""});
  }
  std::string kind() const override { return "test_gain"; }
  bool affine_between_events() const override { return true; }
  void outputs(double, ConstVec, ConstVec, const Inputs& u, MutVec y) const override { y[0] = k_ * u.scalar(0); }

 private:
  double k_;
};

/// A bouncing ball: ḣ = v, v̇ = −g; when h falls through 0, v ← −e·v (a state reset).
/// Impact times are analytic: t₁ = √(2h₀/g), t_{k+1} = t_k + 2 eᵏ v₁/g with v₁ = g t₁,
/// and they accumulate at t∞ = t₁ + 2 v₁ e/(g(1 − e)): a Zeno system.
class BouncingBall : public Block {
 public:
  BouncingBall(std::string n, double h0, double e, double g = 9.81) : Block(std::move(n)), e_(e), g_(g) {
    declare_state({"h", "m", 1.0, h0});
    declare_state({"v", "m/s", 1.0, 0.0});
    declare_output({"h", 1, "m"});
    declare_guard({"impact", Direction::Falling});
  }
  std::string kind() const override { return "test_ball"; }
  bool affine_between_events() const override { return true; }
  void outputs(double, ConstVec x, ConstVec, const Inputs&, MutVec y) const override { y[0] = x[0]; }
  void derivatives(double, ConstVec x, ConstVec, const Inputs&, MutVec dx) const override {
    dx[0] = x[1];
    dx[1] = -g_;
  }
  void guard_values(double, ConstVec x, ConstVec, const Inputs&, MutVec g) const override { g[0] = x[0]; }
  EventEffect on_guard(int, int, double, MutVec x, MutVec, const Inputs&) const override {
    x[0] = 0.0;
    x[1] = -e_ * x[1];
    return {false, true};
  }

 private:
  double e_, g_;
};

/// A sampled block that stores the index and time of its last tick.
class TickCounter : public Block {
 public:
  TickCounter(std::string n, double ts) : Block(std::move(n)) {
    declare_discrete({"k", "", -1.0});
    declare_discrete({"t", "s", -1.0});
    declare_output({"k", 1, ""});
    declare_output({"t", 1, "s"});
    declare_sample_period(ts);
  }
  std::string kind() const override { return "test_tick_counter"; }
  void outputs(double, ConstVec, ConstVec d, const Inputs&, MutVec y) const override {
    y[0] = d[0];
    y[1] = d[1];
  }
  EventEffect on_tick(std::int64_t k, double t, MutVec, MutVec d, const Inputs&) const override {
    d[0] = static_cast<double>(k);
    d[1] = t;
    return {};
  }
};

/// Records one scalar signal at every sample, and event times.
class Recorder : public Observer {
 public:
  explicit Recorder(SignalRef s) : s_(s) {}
  void sample(const Diagram&, const Context& c, SampleKind k) override {
    t.push_back(c.t);
    v.push_back(c.signals[s_.offset]);
    kinds.push_back(k);
    if (k != SampleKind::Grid) event_samples.push_back(c.signals[s_.offset]);
  }
  void guard_event(const Diagram&, const Context& c, int block, int guard, int) override {
    event_t.push_back(c.t);
    event_block.push_back(block);
    event_guard.push_back(guard);
  }
  std::vector<double> t, v, event_t, event_samples;
  std::vector<int> event_block, event_guard;
  std::vector<SampleKind> kinds;

 private:
  SignalRef s_;
};

}  // namespace pztsim::testing_blocks
