// The exact backend's map of the signals and guards over a mode (core/mode_map.hpp),
// against a second method: the diagram's own evaluation, and closed forms.
// - The paper's four loops (paper_table1.yaml: NSC with its switching and saturation,
//   LQ, PID and anti-windup PID, on the largest and a small step): at every grid
//   sample the recorded signals, which come from the map, agree with an evaluation of
//   the diagram at the sample's (t, x, d) to 1e-12 of each signal's largest magnitude
//   over the run, and the plant's states pass through bitwise.
// - A block that says it is affine and is not (y = u²) has its map refused by the
//   check at the test point: the samples are those of the evaluation bit for bit, and
//   the crossing of y through 0.25 is where the closed form puts it. Accepted, the map
//   (y ≈ u, from the probe at u = 1) would record a wrong y at every sample; the
//   crossing would still be found, since every crossing the map shows is confirmed on
//   an evaluation, which then gives the step's end value.
// - Guards: x = −t (a constant velocity) and g = x² − 1/4, rising at t = 1/2. Declared
//   quadratic, the guard is fitted once the mode has lasted its 24 steps, and the
//   crossing is located at 1/2. Declared affine, the map from the probe x = +1 would be
//   g ≈ x − 1/4, falling all the way: accepted, the crossing would be missed; the check
//   at the test point refuses it, and the blocks' own guard finds the crossing.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/diagram.hpp"
#include "core/simulator.hpp"
#include "scenarios/block_factories.hpp"
#include "scenarios/loader.hpp"
#include "tests/core/test_blocks.hpp"

namespace test_mode_map {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

/// At each grid sample: the signals as the simulator holds them, and an evaluation of
/// the diagram at the same (t, x, d).
class EvaluatingObserver : public Observer {
 public:
  void sample(const Diagram& dg, const Context& c, SampleKind kind) override {
    if (kind != SampleKind::Grid) return;
    std::vector<double> fresh(c.signals.size());
    dg.evaluate(c.t, c.x.data(), c.d.data(), fresh.data());
    held.push_back(c.signals);
    evaluated.push_back(std::move(fresh));
    t.push_back(c.t);
  }
  std::vector<std::vector<double>> held, evaluated;
  std::vector<double> t;
};

SolverOptions exact() {
  SolverOptions o;
  o.method = SolverMethod::exact;
  return o;
}

TEST(ModeMap, ThePaperLoopsSamplesAgreeWithAnEvaluationOfTheDiagram) {
  const auto s = scenario::load_scenario(std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples/paper_table1.yaml");
  ASSERT_EQ(s.solver.type, SolverMethod::exact);
  for (const auto& c : s.controllers)
    for (const auto* k : {&s.cases.front(), &s.cases.back()}) {
      SCOPED_TRACE(c.name + " " + k->name);
      Diagram dg;
      output::RunRecord rec;
      const auto lay = scenario::build_loop(s, c, *k, dg, rec);
      EvaluatingObserver obs;
      const auto stats = simulate(dg, dg.make_context(), s.duration, s.output.grid, exact(), &obs).stats;
      // The samples came from the maps (else this would check the evaluation against itself).
      EXPECT_GT(stats.mapped_signals, stats.steps * 9 / 10);
      EXPECT_GT(stats.mapped_guards, stats.steps * 9 / 10);
      ASSERT_EQ(obs.t.size(), static_cast<std::size_t>(std::llround(s.duration / s.output.grid)) + 1);
      const std::size_t ns = obs.held.front().size();
      for (std::size_t i = 0; i < ns; ++i) {
        double mag = 0.0;
        for (const auto& e : obs.evaluated) mag = std::max(mag, std::abs(e[i]));
        for (std::size_t j = 0; j < obs.t.size(); ++j) {
          const double a = obs.held[j][i], b = obs.evaluated[j][i];
          ASSERT_LE(std::abs(a - b), 1e-12 * mag) << "signal " << i << " at t = " << obs.t[j];
        }
      }
      // The plant's states, passed through by its outputs, bitwise.
      for (int i = 0; i < lay.plant_x.width; ++i)
        for (std::size_t j = 0; j < obs.t.size(); ++j)
          ASSERT_TRUE(same_bits(obs.held[j][lay.plant_x.offset + i], obs.evaluated[j][lay.plant_x.offset + i]))
              << "state " << i << " at t = " << obs.t[j];
    }
}

/// y = u², claiming to be affine: a block that breaks its declaration.
class FalselyAffineSquare : public Block {
 public:
  explicit FalselyAffineSquare(std::string n) : Block(std::move(n)) {
    declare_input({"u", 1, ""});
    declare_output({"y", 1, ""});
  }
  std::string kind() const override { return "test_false_affine"; }
  bool affine_between_events() const override { return true; }
  void outputs(double, ConstVec, ConstVec, const Inputs& u, MutVec y) const override {
    y[0] = u.scalar(0) * u.scalar(0);
  }
};

// x = 1 − e^{−t} (a lag driven by 1), y = x² crosses 0.25 at x = 0.5, t = ln 2.
TEST(ModeMap, AMapThatIsNotAffineIsRefusedAndTheCrossingIsWhereTheClosedFormPutsIt) {
  using namespace testing_blocks;
  Diagram dg;
  dg.add(std::make_shared<Constant>("one", 1.0));
  dg.add(std::make_shared<Lag>("lag", 1.0));
  dg.add(std::make_shared<FalselyAffineSquare>("sq"));
  dg.add(std::make_shared<Threshold>("th", 0.25));
  dg.connect("one", "y", "lag", "u");
  dg.connect("lag", "y", "sq", "u");
  dg.connect("sq", "y", "th", "u");
  dg.finalize();
  EvaluatingObserver obs;
  Recorder rec(dg.signal("th", "y"));
  struct Both : Observer {
    Observer* a;
    Observer* b;
    void sample(const Diagram& d, const Context& c, SampleKind k) override {
      a->sample(d, c, k);
      b->sample(d, c, k);
    }
    void guard_event(const Diagram& d, const Context& c, int bl, int g, int dir) override {
      a->guard_event(d, c, bl, g, dir);
      b->guard_event(d, c, bl, g, dir);
    }
  } both;
  both.a = &obs;
  both.b = &rec;
  const auto stats = simulate(dg, dg.make_context(), 1.0, 0.01, exact(), &both).stats;
  EXPECT_EQ(stats.mapped_signals, 0);
  ASSERT_EQ(rec.event_t.size(), 1u);
  EXPECT_NEAR(rec.event_t[0], std::log(2.0), 1e-12);
  const auto y = dg.signal("sq", "y");
  for (std::size_t j = 0; j < obs.t.size(); ++j)
    ASSERT_TRUE(same_bits(obs.held[j][y.offset], obs.evaluated[j][y.offset])) << "at t = " << obs.t[j];
}

/// ẋ = −1 from x = 0 (x = −t), with the guard g = x² − 1/4 declared of `degree`;
/// latched after its first crossing (g = −1).
class Drift : public Block {
 public:
  Drift(std::string n, int degree) : Block(std::move(n)) {
    declare_state({"x", "m", 1.0, 0.0});
    declare_discrete({"crossed", "", 0.0});
    declare_output({"x", 1, "m"});
    declare_guard({"outside", Direction::Rising, degree});
  }
  std::string kind() const override { return "test_drift"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int) const override { return false; }
  void outputs(double, ConstVec x, ConstVec, const Inputs&, MutVec y) const override { y[0] = x[0]; }
  void derivatives(double, ConstVec, ConstVec, const Inputs&, MutVec dx) const override { dx[0] = -1.0; }
  void guard_values(double, ConstVec x, ConstVec d, const Inputs&, MutVec g) const override {
    g[0] = d[0] > 0.5 ? -1.0 : x[0] * x[0] - 0.25;
  }
  EventEffect on_guard(int, int, double, MutVec, MutVec d, const Inputs&) const override {
    d[0] = 1.0;
    return {true, false};
  }
};

void expect_the_crossing_at_one_half(int degree) {
  Diagram dg;
  dg.add(std::make_shared<Drift>("drift", degree));
  dg.finalize();
  testing_blocks::Recorder rec(dg.signal("drift", "x"));
  // To just past the crossing: after it the guard is latched at −1, a constant that
  // any degree maps.
  const auto stats = simulate(dg, dg.make_context(), 0.505, 0.01, exact(), &rec).stats;
  ASSERT_EQ(rec.event_t.size(), 1u);
  EXPECT_NEAR(rec.event_t[0], 0.5, 1e-12);
  EXPECT_GE(stats.mapped_signals, 50);
  if (degree == 2)
    EXPECT_GE(stats.mapped_guards, 25);  // from the 25th step to the crossing at the 50th
  else
    EXPECT_LE(stats.mapped_guards, 1);  // the step after the crossing alone
}

TEST(ModeMap, AQuadraticGuardIsFittedAndItsCrossingLocated) { expect_the_crossing_at_one_half(2); }

TEST(ModeMap, AGuardThatIsNotOfItsDeclaredDegreeIsRefusedAndItsCrossingFound) { expect_the_crossing_at_one_half(1); }

}  // namespace

}  // namespace test_mode_map
