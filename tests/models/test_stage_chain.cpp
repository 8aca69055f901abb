// The assembled stage chain in open loop: a 1 Hz full-range sine at the amplifier
// input gives the hysteresis loop of the Bouc-Wen model, carried through the
// (quasi-static at 1 Hz) flexure; measured over the last period.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "core/error.hpp"
#include "core/simulator.hpp"
#include "models/stage_chain.hpp"
#include "models/waveform.hpp"
#include "output/hysteresis.hpp"

namespace test_stage_chain {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

struct LoopRecorder : Observer {
  SignalRef v, y;
  std::vector<double> t, vs, ys;
  LoopRecorder(SignalRef a, SignalRef b) : v(a), y(b) {}
  void sample(const Diagram&, const Context& c, SampleKind) override {
    t.push_back(c.t);
    vs.push_back(c.signals[v.offset]);
    ys.push_back(c.signals[y.offset]);
  }
};

/// The loop width over [t0, t1] (output/hysteresis.hpp), relative to the span of y.
double loop_width_ratio(const LoopRecorder& r, double t0, double t1) {
  std::vector<double> v, y;
  for (std::size_t i = 0; i < r.t.size(); ++i)
    if (r.t[i] >= t0 && r.t[i] <= t1) v.push_back(r.vs[i]), y.push_back(r.ys[i]);
  return output::loop_width(v, y).ratio;
}

TEST(StageChain, OpenLoopHysteresisOfAFullRangeSine) {
  Diagram dg;
  // 1 Hz, amplifier output −19 … 119 V (inside the −20 … 120 V range).
  dg.add(std::make_shared<Sine>("cmd", SineParams{5.0, 6.9, 1.0, -M_PI / 2, "V"}));
  StageChainParams p;
  p.sensor.sigma = 0;
  const auto ports = add_stage_chain(dg, p);
  dg.connect("cmd", "y", ports.input_block, "u");
  dg.finalize();
  LoopRecorder rec(dg.signal(ports.amplifier, "v"), dg.signal(ports.position_block, "y"));
  SolverOptions opt;
  opt.rtol = 1e-8;
  opt.atol_scale = 1e-8;
  const auto res = simulate(dg, dg.make_context(), 2.0, 1e-3, opt, &rec);
  const double ratio = loop_width_ratio(rec, 1.0, 2.0);
  std::cout << "  open-loop loop width: " << 100 * ratio << " % of the span\n";
  EXPECT_GT(ratio, 0.08);
  EXPECT_LT(ratio, 0.18);
  // The V̇ reversals of the sine (4 in 2 s) are located; the amplifier never limits.
  EXPECT_GE(res.stats.guard_events, 4);
  EXPECT_LE(res.stats.guard_events, 6);
}

// The operating point: a stage resting at 50 V with h = h0 stays there with no
// command (the position, relative to rest, is 0 exactly), and a small command step
// moves it by the stroke of the Bouc-Wen path from rest, d G du − (h(50 V + G du) − h0).
TEST(StageChain, RestsAtTheOperatingPointAndMovesRelativeToIt) {
  for (const double du : {0.0, 0.4, -0.4}) {
    Diagram dg;
    dg.add(std::make_shared<Sine>("cmd", SineParams{du, 0.0, 1.0, 0.0, "V"}));
    StageChainParams p;
    p.sensor.sigma = 0;
    p.amplifier.offset = 50.0;
    p.amplifier.v0 = 50.0;
    p.h0 = 0.3 * BoucWenPzt::h_bound(p.pzt);
    const auto ports = add_stage_chain(dg, p);
    dg.connect("cmd", "y", ports.input_block, "u");
    dg.finalize();
    LoopRecorder rec(dg.signal(ports.amplifier, "v"), dg.signal(ports.position_block, "y"));
    SolverOptions opt;
    opt.rtol = 1e-10;
    opt.atol_scale = 1e-9;
    simulate(dg, dg.make_context(), 0.05, 1e-3, opt, &rec);
    const double expected =
        p.pzt.d * p.amplifier.gain * du - (bouc_wen_h_after(p.pzt, p.h0, 50.0, 50.0 + p.amplifier.gain * du) - p.h0);
    if (du == 0.0) {
      for (std::size_t i = 0; i < rec.t.size(); ++i) {
        EXPECT_EQ(rec.ys[i], 0.0) << "t = " << rec.t[i];
        EXPECT_EQ(rec.vs[i], 50.0);
      }
    } else {
      // 50 ms: the amplifier (32 us) and the flexure (2.5 kHz, zeta 0.02) have settled.
      EXPECT_NEAR(rec.ys.back(), expected, 1e-6 * std::abs(expected)) << "du = " << du;
    }
  }
}

TEST(StageChain, CreepIsInsertedBetweenThePztAndTheFlexure) {
  Diagram dg;
  dg.add(std::make_shared<Sine>("cmd", SineParams{1.0, 0.0, 1.0, 0.0, "V"}));
  StageChainParams p;
  p.creep = CreepParams{};
  const auto ports = add_stage_chain(dg, p, "s_");
  dg.connect("cmd", "y", ports.input_block, "u");
  dg.finalize();
  EXPECT_EQ(ports.position_block, "s_flexure");
  EXPECT_NO_THROW(dg.block_index("s_creep"));
}

TEST(Sine, OutputAndExactDerivative) {
  Sine s("s", SineParams{1.0, 2.0, 50.0, 0.3, "V"});
  EXPECT_EQ(s.outputs()[1].unit, "V/s");
  double y[2];
  const Inputs none(nullptr, nullptr, nullptr, 0);
  for (double t : {0.0, 0.0031, 0.0125}) {
    s.outputs(t, {}, {}, none, MutVec(y, 2));
    const double ph = 2 * M_PI * 50 * t + 0.3;
    EXPECT_NEAR(y[0], 1.0 + 2.0 * std::sin(ph), 1e-15);
    // Against a central difference of the output itself.
    double a[2], b[2];
    const double h = 1e-7;
    s.outputs(t + h, {}, {}, none, MutVec(a, 2));
    s.outputs(t - h, {}, {}, none, MutVec(b, 2));
    EXPECT_NEAR(y[1], (a[0] - b[0]) / (2 * h), 1e-5 * std::abs(2 * M_PI * 50 * 2));
  }
  EXPECT_THROW(Sine("bad", SineParams{0, 1, 0, 0, "V"}), SimulationError);
}

}  // namespace

}  // namespace test_stage_chain
