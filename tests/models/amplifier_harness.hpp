#pragma once
// The harness of the amplifier's tests (test_amplifier.cpp, test_amplifier_peak.cpp):
// tight solver settings, a sampled command, an observer that keeps the grid samples and
// the guard events, and a run of `source → amp` with the amplifier's signal and state
// indices looked up.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/diagram.hpp"
#include "core/simulator.hpp"
#include "models/amplifier.hpp"
#include "tests/core/test_blocks.hpp"

namespace pztsim::testing_amplifier {

inline SolverOptions tight(SolverMethod method) {
  SolverOptions o;
  o.method = method;
  o.rtol = 1e-11;
  o.atol_scale = 1e-10;
  return o;
}

/// Sampled (a DSP with a ZOH): outputs values[k] from tick k on (the last one after the list).
class HeldCommand : public Block {
 public:
  HeldCommand(std::string n, double ts, std::vector<double> v) : Block(std::move(n)), v_(std::move(v)) {
    declare_sample_period(ts);
    declare_discrete({"value", "V", 0.0});
    declare_output({"y", 1, "V"});
  }
  std::string kind() const override { return "test_held_command"; }
  void outputs(double, ConstVec, ConstVec d, const Inputs&, MutVec y) const override { y[0] = d[0]; }
  EventEffect on_tick(std::int64_t k, double, MutVec, MutVec d, const Inputs&) const override {
    const double next = v_[std::min<std::size_t>(static_cast<std::size_t>(k), v_.size() - 1)];
    const bool changed = next != d[0];
    d[0] = next;
    return {changed, false};
  }

 private:
  std::vector<double> v_;
};

struct Event {
  double t;
  int block, guard, direction;
};

/// The grid samples (time, signals, continuous and discrete state) and every guard event.
class Trace : public Observer {
 public:
  void sample(const Diagram&, const Context& c, SampleKind k) override {
    if (k != SampleKind::Grid) return;
    t.push_back(c.t);
    sig.push_back(c.signals);
    x.push_back(c.x);
    d.push_back(c.d);
  }
  void guard_event(const Diagram&, const Context& c, int b, int g, int dir) override {
    events.push_back({c.t, b, g, dir});
  }
  std::vector<Event> of_block(int b) const {
    std::vector<Event> out;
    for (const auto& e : events)
      if (e.block == b) out.push_back(e);
    return out;
  }
  std::vector<double> t;
  std::vector<std::vector<double>> sig, x, d;
  std::vector<Event> events;
};

/// A run of `source → amp`: the diagram, its trace, and where the amplifier's signals and
/// states are (xb and level, the peak-current budget, only when the amplifier has one).
struct AmpRun {
  Diagram dg;
  Trace tr;
  SimulationResult res;
  int amp = -1;
  SignalRef v, vdot, limited;
  std::size_t xv = 0, xb = 0, mode = 0, level = 0;
};

/// Wires `source.<port> → amp.u` and runs it.
inline std::unique_ptr<AmpRun> run(std::shared_ptr<const Block> source, const std::string& port,
                                   const AmplifierParams& p, double t_end, double grid_dt, SolverMethod method) {
  auto r = std::make_unique<AmpRun>();
  const std::string src = source->name();
  r->dg.add(std::move(source));
  r->amp = r->dg.add(std::make_shared<Amplifier>("amp", p));
  r->dg.connect(src, port, "amp", "u");
  r->dg.finalize();
  r->res = simulate(r->dg, r->dg.make_context(), t_end, grid_dt, tight(method), &r->tr);
  r->v = r->dg.signal("amp", "v");
  r->vdot = r->dg.signal("amp", "vdot");
  r->limited = r->dg.signal("amp", "limited");
  r->xv = static_cast<std::size_t>(r->dg.state_index("amp", "v"));
  r->mode = static_cast<std::size_t>(r->dg.discrete_index("amp", "mode"));
  if (p.i_peak) {
    r->xb = static_cast<std::size_t>(r->dg.state_index("amp", "budget"));
    r->level = static_cast<std::size_t>(r->dg.discrete_index("amp", "budget_level"));
  }
  return r;
}

/// A source named "src" with the constant output `y`.
inline std::shared_ptr<const Block> constant(double y) { return std::make_shared<testing_blocks::Constant>("src", y); }

}  // namespace pztsim::testing_amplifier
