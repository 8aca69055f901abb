// Blocks whose outputs are held between events (Block::outputs_held_between_events):
// the diagram's live set and Diagram::evaluate_live against the independent
// reference, the full Diagram::evaluate at the same (t, x, d), bit for bit; and whole
// runs of a diagram with held blocks against the same diagram whose blocks declare
// nothing (every evaluation full).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "controllers/velocity_estimator.hpp"
#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "models/dsp.hpp"
#include "models/saturation.hpp"
#include "tests/core/test_blocks.hpp"

namespace test_held_outputs {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;
using namespace pztsim::testing_blocks;

namespace {

/// Zero-order hold sampled every ts: y = d[0], the input at the last tick. Held
/// (when `Held`), reads no input in outputs().
template <bool Held>
class SampleHold : public Block {
 public:
  SampleHold(std::string n, double ts) : Block(std::move(n)) {
    declare_input({"u", 1, ""});
    declare_output({"y", 1, ""});
    declare_discrete({"held", "", 0.0});
    declare_sample_period(ts);
  }
  std::string kind() const override { return "test_sample_hold"; }
  bool direct_feedthrough(int) const override { return false; }
  bool outputs_held_between_events() const override { return Held; }
  bool outputs_read_input(int) const override { return !Held; }
  void outputs(double, ConstVec, ConstVec d, const Inputs&, MutVec y) const override { y[0] = d[0]; }
  EventEffect on_tick(std::int64_t, double, MutVec, MutVec d, const Inputs& u) const override {
    const bool changed = d[0] != u.scalar(0);
    d[0] = u.scalar(0);
    return {changed, false};
  }
};

/// y = (k u + d[0])³ with d[0] = 0.25: a function of d and the input. Held when `Held`.
template <bool Held>
class Affine : public Block {
 public:
  Affine(std::string n, double k) : Block(std::move(n)), k_(k) {
    declare_input({"u", 1, ""});
    declare_output({"y", 1, ""});
    declare_discrete({"offset", "", 0.25});
  }
  std::string kind() const override { return "test_affine"; }
  bool outputs_held_between_events() const override { return Held; }
  void outputs(double, ConstVec, ConstVec d, const Inputs& u, MutVec y) const override {
    const double v = k_ * u.scalar(0) + d[0];
    y[0] = v * v * v;
  }

 private:
  double k_;
};

/// A block that wrongly declares held outputs although it has a continuous state.
class HeldLag : public Lag {
 public:
  using Lag::Lag;
  bool outputs_held_between_events() const override { return true; }
};

/// ramp → lag → hold (held) → held_gain (held, fed by the hold: not live) → lag2;
/// lag → live_gain (held, fed by the lag: live) → lag3.
template <bool Held>
Diagram make_diagram() {
  Diagram dg;
  dg.add(std::make_shared<Ramp>("ramp", 3.0));
  dg.add(std::make_shared<Lag>("lag", 0.01));
  dg.add(std::make_shared<SampleHold<Held>>("hold", 1e-3));
  dg.add(std::make_shared<Affine<Held>>("held_gain", 2.0));
  dg.add(std::make_shared<Affine<Held>>("live_gain", -0.5));
  dg.add(std::make_shared<Lag>("lag2", 0.002));
  dg.add(std::make_shared<Lag>("lag3", 0.004));
  dg.connect("ramp", "y", "lag", "u");
  dg.connect("lag", "y", "hold", "u");
  dg.connect("hold", "y", "held_gain", "u");
  dg.connect("held_gain", "y", "lag2", "u");
  dg.connect("lag", "y", "live_gain", "u");
  dg.connect("live_gain", "y", "lag3", "u");
  dg.finalize();
  return dg;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::bit_cast<std::uint64_t>(a[i]) != std::bit_cast<std::uint64_t>(b[i])) return false;
  return true;
}

}  // namespace

TEST(HeldOutputs, TheLiveSetIsTheBlocksNotHeldAndThoseReadingALiveInput) {
  const Diagram dg = make_diagram<true>();
  EXPECT_TRUE(dg.live(dg.block_index("ramp")));
  EXPECT_TRUE(dg.live(dg.block_index("lag")));
  EXPECT_FALSE(dg.live(dg.block_index("hold")));       // reads no input
  EXPECT_FALSE(dg.live(dg.block_index("held_gain")));  // reads the hold only
  EXPECT_TRUE(dg.live(dg.block_index("live_gain")));   // reads the lag
  EXPECT_TRUE(dg.live(dg.block_index("lag2")));
  EXPECT_EQ(dg.live_slots().size(), 5u);
  const Diagram full = make_diagram<false>();
  for (int b = 0; b < full.num_blocks(); ++b) EXPECT_TRUE(full.live(b));
}

TEST(HeldOutputs, ABlockWithContinuousStatesCannotDeclareHeldOutputs) {
  Diagram dg;
  dg.add(std::make_shared<Constant>("c", 1.0));
  dg.add(std::make_shared<HeldLag>("lag", 0.1));
  dg.connect("c", "y", "lag", "u");
  EXPECT_THROW(dg.finalize(), SimulationError);
}

TEST(HeldOutputs, EvaluateLiveGivesTheFullEvaluationBitForBit) {
  const Diagram dg = make_diagram<true>();
  Context c = dg.make_context();
  c.d[static_cast<std::size_t>(dg.discrete_index("hold", "held"))] = 0.7;
  std::vector<double> x0 = {0.1, -0.3, 0.2}, x1 = {0.4, 1.3, -0.2};
  ASSERT_EQ(x0.size(), c.x.size());
  std::vector<double> live(c.signals.size()), full(c.signals.size());
  dg.evaluate(0.01, x0.data(), c.d.data(), live.data());
  for (int k = 0; k < 20; ++k) {
    const double t = 0.013 + 1.7e-4 * k;
    for (std::size_t i = 0; i < x1.size(); ++i) x1[i] = std::sin(0.37 * k + static_cast<double>(i));
    dg.evaluate_live(t, x1.data(), c.d.data(), live.data());
    std::fill(full.begin(), full.end(), std::numeric_limits<double>::quiet_NaN());
    dg.evaluate(t, x1.data(), c.d.data(), full.data());
    ASSERT_TRUE(same_bits(live, full)) << "k = " << k;
  }
}

TEST(HeldOutputs, EvaluateLiveOnTheConvertersGivesTheFullEvaluationBitForBit) {
  // ramp → lag → sampled velocity estimator → saturation → DAC → lag2: the estimator,
  // the saturation and the DAC are held and none of them is live.
  Diagram dg;
  dg.add(std::make_shared<Ramp>("ramp", 3.0));
  dg.add(std::make_shared<Lag>("lag", 0.01));
  dg.add(std::make_shared<VelocityEstimator>("est", 2e3, 5e-5));
  dg.add(std::make_shared<Mux>("pick", 1));
  dg.add(std::make_shared<Saturation>("sat", 0.5, ""));
  DspParams dac;
  dac.unit = "";
  dg.add(std::make_shared<DspDac>("dac", dac));
  dg.add(std::make_shared<Lag>("lag2", 0.002));
  dg.connect("ramp", "y", "lag", "u");
  dg.connect("lag", "y", "est", "y");
  dg.connect("lag", "y", "pick", "in0");
  dg.connect("pick", "y", "sat", "u");
  dg.connect("sat", "y", "dac", "u");
  dg.connect("dac", "u_held", "lag2", "u");
  dg.finalize();
  EXPECT_FALSE(dg.live(dg.block_index("est")));
  EXPECT_FALSE(dg.live(dg.block_index("dac")));
  EXPECT_TRUE(dg.live(dg.block_index("pick")));  // a mux of the lag
  EXPECT_TRUE(dg.live(dg.block_index("sat")));   // reads the mux
  Context c = dg.make_context();
  c.d[static_cast<std::size_t>(dg.discrete_index("dac", "u_held"))] = 0.3;
  c.d[static_cast<std::size_t>(dg.discrete_index("est", "y_held"))] = 0.2;
  c.d[static_cast<std::size_t>(dg.discrete_index("est", "v_hat"))] = -4.0;
  std::vector<double> x(c.x.size(), 0.1), live(c.signals.size()), full(c.signals.size());
  dg.evaluate(0.0, x.data(), c.d.data(), live.data());
  for (int k = 0; k < 10; ++k) {
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = 0.9 * std::cos(0.5 * k + static_cast<double>(i));
    dg.evaluate_live(1e-5 * k, x.data(), c.d.data(), live.data());
    dg.evaluate(1e-5 * k, x.data(), c.d.data(), full.data());
    ASSERT_TRUE(same_bits(live, full)) << "k = " << k;
  }
}

TEST(HeldOutputs, RunsAreBitwiseThoseOfTheSameDiagramWithoutHeldBlocks) {
  // The reference: the same blocks declaring nothing, so that every evaluation of the
  // integrators is a full one. Every backend, 25 ticks of the hold.
  const Diagram held = make_diagram<true>(), full = make_diagram<false>();
  for (const SolverMethod m : {SolverMethod::odeint, SolverMethod::cvode}) {
    SolverOptions o;
    o.method = m;
    o.rtol = 1e-9;
    o.atol_scale = 1e-10;
    const SimulationResult a = simulate(held, held.make_context(), 0.025, 1e-4, o);
    const SimulationResult b = simulate(full, full.make_context(), 0.025, 1e-4, o);
    EXPECT_TRUE(same_bits(a.final_context.x, b.final_context.x)) << static_cast<int>(m);
    EXPECT_TRUE(same_bits(a.final_context.d, b.final_context.d)) << static_cast<int>(m);
    EXPECT_TRUE(same_bits(a.final_context.signals, b.final_context.signals)) << static_cast<int>(m);
    EXPECT_EQ(a.stats.steps, b.stats.steps);
    EXPECT_EQ(a.stats.rhs_evals, b.stats.rhs_evals);
    EXPECT_GT(a.stats.clock_ticks, 20);
  }
}

TEST(HeldOutputs, EvaluateFromABlockGivesTheFullEvaluationBitForBit) {
  // After a change of one block's d or x (what a tick or a mode handler does), the
  // blocks from it on in evaluation order against a full evaluation, for every block.
  const Diagram dg = make_diagram<true>();
  Context c = dg.make_context();
  c.t = 0.0123;
  c.x = {0.3, -0.1, 0.7};
  std::vector<double> full(c.signals.size());
  for (int b = 0; b < dg.num_blocks(); ++b) {
    dg.evaluate(c);
    const auto& blk = dg.block(b);
    for (std::size_t i = 0; i < blk.discrete_states().size(); ++i)
      c.d[static_cast<std::size_t>(dg.discrete_offset(b)) + i] += 0.125 * static_cast<double>(b + 1);
    for (std::size_t i = 0; i < blk.states().size(); ++i)
      c.x[static_cast<std::size_t>(dg.state_offset(b)) + i] -= 0.0625 * static_cast<double>(b + 1);
    dg.evaluate_from(b, c);
    dg.evaluate(c.t, c.x.data(), c.d.data(), full.data());
    ASSERT_TRUE(same_bits(c.signals, full)) << dg.block(b).name();
  }
}

}  // namespace test_held_outputs
