// The split of design from build (block_factories.hpp: design_controller, and
// build_loop / run_one with a DesignedController): a controller designed on the
// nominal scenario faces a perturbed plant with its nominal design, as a fielded
// controller does. Each test checks a run of the split against a loop built a second
// way, and that the perturbation does reach the plant while it does not reach the
// controller.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <memory>
#include <numbers>
#include <string>

#include "controllers/compensated_stage.hpp"
#include "controllers/irc.hpp"
#include "core/simulator.hpp"
#include "models/waveform.hpp"
#include "scenario_test_util.hpp"
#include "scenarios/block_factories.hpp"
#include "scenarios/builtin_types.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/params.hpp"
#include "scenarios/runner.hpp"
#include "tests/reproduction/nsc_piecewise.hpp"

namespace pztsim::scenario::testing {
namespace test_designed_controller {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

const Scenario& paper() {
  static const Scenario s = load_scenario(std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples/paper_table1.yaml");
  return s;
}

const ControllerSpec& by_type(const Scenario& s, const std::string& type) {
  for (const auto& c : s.controllers)
    if (c.type == type) return c;
  throw std::runtime_error("no controller of type " + type);
}

const CaseSpec& by_step(const Scenario& s, double step) {
  for (const auto& k : s.cases)
    if (std::abs(k.step - step) < 1e-15) return k;
  throw std::runtime_error("no case of that step");
}

/// Grid rows of a trace (the second of two equal times is an event's "after").
std::vector<std::size_t> grid_rows(const output::Trace& tr, double dt) {
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < tr.size(); ++i) {
    const double k = std::round(tr.t[i] / dt);
    if (std::abs(tr.t[i] - k * dt) < 1e-12 && (rows.empty() || tr.t[rows.back()] != tr.t[i])) rows.push_back(i);
  }
  return rows;
}

/// Every number of two designs, compared bitwise.
void expect_same_design(const nsc::Design& a, const nsc::Design& b) {
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.H), std::bit_cast<std::uint64_t>(b.H));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.omega), std::bit_cast<std::uint64_t>(b.omega));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.u_s_bar), std::bit_cast<std::uint64_t>(b.u_s_bar));
  EXPECT_EQ(a.initial_level, b.initial_level);
  ASSERT_EQ(a.levels.size(), b.levels.size());
  for (std::size_t i = 0; i < a.levels.size(); ++i) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.levels[i].rho), std::bit_cast<std::uint64_t>(b.levels[i].rho));
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.levels[i].mu), std::bit_cast<std::uint64_t>(b.levels[i].mu));
    EXPECT_TRUE(a.levels[i].P == b.levels[i].P) << "level " << i;
    EXPECT_TRUE(a.levels[i].K == b.levels[i].K) << "level " << i;
  }
  ASSERT_EQ(a.checks.size(), b.checks.size());
  for (std::size_t i = 0; i < a.checks.size(); ++i) EXPECT_EQ(a.checks[i].detail, b.checks[i].detail);
}

// design_for() memoises nsc::design per exact inputs (scenarios/runner.hpp): a design
// asked for again is the one nsc::design makes when called directly, to the bit, and
// a change of any input (ω, the case's step, the input bound) gets a design of its own.
TEST(DesignedController, AMemoisedDesignIsTheDirectOneAndAnyChangedInputIsDesignedAfresh) {
  clear_design_memo();
  const Scenario& s = paper();
  const ControllerSpec& c = by_type(s, "nsc");
  const CaseSpec& k = by_step(s, 5e-6);
  nsc::DesignSpec spec;
  spec.omega = c.nsc.omega;
  spec.zeta = c.nsc.zeta;
  spec.r = c.nsc.r;
  spec.interim_rho = c.nsc.interim_rho;
  spec.interim_count = c.nsc.interim_count;
  spec.increase_omega = c.nsc.increase_omega;
  spec.rho_margin = c.nsc.rho_margin;
  spec.rho_n = c.nsc.rho_n;
  spec.warn_only = c.nsc.checks == "warn";
  const nsc::Design direct = nsc::design(design_model_of(c.nsc), s.plant.u_bar, k.step, spec);
  const nsc::Design first = design_for(s, c, k), again = design_for(s, c, k);
  expect_same_design(first, direct);
  expect_same_design(again, direct);

  ControllerSpec faster = c;
  faster.nsc.omega = 1.1 * c.nsc.omega;
  spec.omega = faster.nsc.omega;
  expect_same_design(design_for(s, faster, k), nsc::design(design_model_of(c.nsc), s.plant.u_bar, k.step, spec));
  EXPECT_NE(design_for(s, faster, k).levels[0].K, direct.levels[0].K);

  const CaseSpec& small = by_step(s, 1e-6);
  EXPECT_NE(design_for(s, c, small).step, direct.step);
  Scenario tighter = s;
  tighter.plant.u_bar = 0.9 * s.plant.u_bar;
  EXPECT_NE(design_for(tighter, c, k).u_bar, direct.u_bar);
}

// The NSC of paper_table1 against a plant whose a1 is 3 % stiffer and b~ 2 % weaker,
// on the 5 um step (where the NSC switches), designed on the nominal scenario: with
// its design model as printed (a controller key, which no plant perturbation
// reaches) and with the design model fitted to the plant (design_model.fit: plant,
// which a design on the perturbed plant would refit). Reference: the piecewise-affine
// loop of the nominal design on the perturbed plant, solved exactly
// (tests/reproduction/nsc_piecewise.hpp).
TEST(DesignedController, NominalNscOnAPerturbedModel35MatchesTheExactPiecewiseLoop) {
  for (const bool fit : {false, true}) {
    const Scenario s = fit ? load_scenario(std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples/paper_table1.yaml",
                                           {"controllers[0].design_model={fit: plant}"})
                           : paper();
    const ControllerSpec& c = by_type(s, "nsc");
    ASSERT_EQ(c.nsc.design_model.fit == "plant", fit);
    const CaseSpec& k = by_step(s, 5e-6);
    Scenario p = s;
    set_parameter(p, "plant.a1", 1.03 * s.plant.model35.a1);
    set_parameter(p, "plant.b_tilde", 0.98 * s.plant.model35.b_tilde);

    const DesignedController d = design_controller(s, c, k);
    const output::RunRecord rec = run_one(p, d, k);
    ASSERT_EQ(rec.status, "ok") << rec.message;

    // The design is the nominal one.
    const nsc::Design nominal = design_for(s, c, k);
    ASSERT_EQ(rec.design.size(), nominal.levels.size());
    for (std::size_t i = 0; i < nominal.levels.size(); ++i)
      EXPECT_EQ(rec.design[i].K, nominal.levels[i].K) << "level " << i;
    const double moved = (design_for(p, c, k).levels[0].K - nominal.levels[0].K).norm();
    if (fit)
      EXPECT_GT(moved, 1e-3 * nominal.levels[0].K.norm()) << "a refit on the perturbed plant moves K_0";
    else
      EXPECT_EQ(moved, 0.0) << "the printed design model is the controller's";

    const nsc::DesignModel plant =
        nsc::companion_model(p.plant.model35.a1, p.plant.model35.a2, p.plant.model35.b_tilde);
    reference::ExactSolver ref(reference::nsc_loop(nominal, plant.A, plant.B), 0.25e-6);
    const auto exact = ref.run(nominal.x0, reference::nsc_initial_mode(nominal), s.duration, s.output.grid);
    const auto rows = grid_rows(rec.trace, s.output.grid);
    ASSERT_EQ(rows.size(), exact.size());
    double worst = 0;
    for (std::size_t i = 0; i < rows.size(); ++i)
      worst = std::max(worst, std::abs(rec.trace.y[rows[i]] - (exact[i].x[0] + nominal.x_r[0])));
    EXPECT_LT(worst, 1e-9) << "worst |y - y_exact| = " << worst << " m";

    int level_switches = 0;
    for (const auto& sw : ref.switches) level_switches += (sw.from / 3 != sw.to / 3);
    EXPECT_GT(level_switches, 0);
    EXPECT_EQ(static_cast<int>(rec.events.size()), level_switches);

    // The mismatch shows: the nominal H leaves a steady-state error, the constant term
    // of the reference's error dynamics, that the nominal plant does not have.
    const double offset = std::abs(rec.trace.y.back() - k.step);
    const double offset_nominal = std::abs(run_one(s, d, k).trace.y.back() - k.step);
    EXPECT_GT(offset, 100 * offset_nominal + 1e-9);
    std::cout << "[ Designed ] NSC (design model " << (fit ? "fitted" : "as printed")
              << ") on a1 +3 %, b~ -2 %: worst |y - exact| = " << worst << " m; final error " << offset
              << " m (on the nominal plant: " << offset_nominal << " m); a redesign would move K_0 by " << moved
              << "\n";
  }
}

// The stage chain's analog inner loop is designed with the controller: on a stage
// whose Bouc-Wen alpha, d, amplifier gain and first flexure mode differ from the
// nominal ones, the IRC, the k_p_hat of the precompensator and the inverse-Bouc-Wen
// feedforward keep their nominal values. Reference: the same stage built here from
// controllers/compensated_stage.hpp, with the inner loop written out from the
// formulas of docs/models.md for the nominal stage.
const std::string kChain =
    "name: designed_chain\n"
    "plant:\n"
    "  type: stage_chain\n"
    "  rest: 0 V\n"  // the chain built by hand below rests at 0 V
    "  sensor: {noise: 0 m}\n"
    "  inner_loop: {type: integral_irc, feedforward: inverse_bouc_wen}\n"
    "controllers:\n"
    "  - name: drive\n"
    "    type: open_loop\n"
    "    input: position\n"
    "    sine: {offset: 4 um, amplitude: 3 um, frequency: 400 Hz}\n"
    "cases:\n"
    "  - name: sine\n"
    "duration: 5 ms\n"
    "output:\n"
    "  grid: 10 us\n"
    "solver:\n"
    "  rtol: 1e-8\n"
    "  atol_scale: 1e-8\n";

/// y on the output grid of the open-loop drive of s, through a stage built here.
std::vector<double> hand_built_drive(const Scenario& plant, const Scenario& nominal) {
  const StageChainSpec& pc = plant.plant.chain;
  const StageChainSpec& nc = nominal.plant.chain;
  CompensatedStageParams cp;
  cp.chain.amplifier = pc.amplifier;
  cp.chain.pzt = pc.pzt;
  cp.chain.flexure = pc.flexure;
  cp.chain.sensor = pc.sensor;
  cp.chain.sensor.f_adc = plant.sample_rate;
  cp.chain.sensor.seed = plant.seed;
  // The inner loop of the nominal stage: with the feedforward the PZT is linear with
  // gain d per volt, k = g d; the IRC is tuned on k and the nominal first mode, and
  // k_p_hat = k D_f / (D_f - 1) with the notch off.
  const double k_lin = nc.amplifier.gain * nc.pzt.d;
  const double d_f = nc.inner_loop.irc_d_f;
  cp.irc = true;
  cp.irc_params = irc_params(k_lin, 2 * std::numbers::pi * nc.flexure.modes.front().frequency_hz, d_f);
  cp.precompensator = nc.inner_loop.pre;
  cp.precompensator.notch = false;
  cp.precompensator.k_p_hat = k_lin * d_f / (d_f - 1.0);
  cp.inverse_bouc_wen = true;
  cp.hysteresis.model = nc.pzt;
  cp.hysteresis.amp_gain = nc.amplifier.gain;
  Diagram dg;
  const CompensatedStagePorts ports = add_compensated_stage(dg, cp);
  const OpenLoopSpec& o = plant.controllers[0].open_loop;
  dg.add(std::make_shared<Sine>("ref", SineParams{o.offset, o.amplitude, o.frequency, -std::numbers::pi / 2, "m"}));
  dg.connect("ref", "y", ports.input_block, ports.input_port);
  dg.finalize();
  SolverOptions so;
  so.rtol = plant.solver.rtol;
  so.atol_scale = plant.solver.atol_scale;
  const SignalRef y = dg.signal(ports.chain.position_block, "y");
  struct Grab : Observer {
    SignalRef y;
    std::vector<double> t, v;
    void sample(const Diagram&, const Context& c, SampleKind k) override {
      if (k != SampleKind::Grid) return;
      t.push_back(c.t);
      v.push_back(c.signals[y.offset]);
    }
  } grab;
  grab.y = y;
  simulate(dg, dg.make_context(), plant.duration, plant.output.grid, so, &grab);
  return grab.v;
}

TEST(DesignedController, TheInnerLoopOfAStageChainKeepsItsNominalDesign) {
  const Scenario s = load_scenario_text(kChain, "chain.yaml");
  Scenario p = s;
  set_parameter(p, "plant.pzt.alpha", 1.25 * s.plant.chain.pzt.alpha);
  set_parameter(p, "plant.pzt.d", 1.1 * s.plant.chain.pzt.d);
  set_parameter(p, "plant.amplifier.gain", 0.95 * s.plant.chain.amplifier.gain);
  set_parameter(p, "plant.flexure.modes[0].frequency", 0.9 * s.plant.chain.flexure.modes[0].frequency_hz);
  const ControllerSpec& c = s.controllers[0];
  const CaseSpec& k = s.cases[0];

  const DesignedController d = design_controller(s, c, k);
  ASSERT_TRUE(d.inner_loop.has_value());
  const output::RunRecord rec = run_one(p, d, k);
  ASSERT_EQ(rec.status, "ok") << rec.message;
  const std::vector<double> ref = hand_built_drive(p, s);
  const auto rows = grid_rows(rec.trace, s.output.grid);
  ASSERT_EQ(rows.size(), ref.size());
  double worst = 0, scale = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    worst = std::max(worst, std::abs(rec.trace.y[rows[i]] - ref[i]));
    scale = std::max(scale, std::abs(ref[i]));
  }
  EXPECT_LE(worst, 1e-12 * scale) << "worst |y - y_hand| = " << worst << " m";

  // The loop designed on the perturbed stage itself differs: the perturbation reaches
  // the inner loop only when the design is asked to see it.
  const output::RunRecord own = run_one(p, c, k);
  ASSERT_EQ(own.status, "ok") << own.message;
  double apart = 0;
  for (std::size_t i = 0; i < rows.size(); ++i)
    apart = std::max(apart, std::abs(own.trace.y[rows[i]] - rec.trace.y[rows[i]]));
  EXPECT_GT(apart, 1e-3 * scale);
  std::cout << "[ Designed ] nominal inner loop on a perturbed stage: worst |y - hand-built| = " << worst
            << " m; a loop designed on the perturbed stage moves y by up to " << apart << " m\n";
}

// The observer's measurement noise and the NSC design come from the design basis:
// a noisier sensor on the true plant changes neither.
TEST(DesignedController, TheObserverNoiseIsTheNominalSensors) {
  const Scenario s = load_scenario_text(
      "name: observed\n"
      "plant: {type: stage_chain}\n"
      "controllers:\n"
      "  - {name: nsc, type: nsc, timing: sampled, state_source: observer, design_model: {fit: plant}}\n"
      "cases: [1 um]\n",
      "observed.yaml");
  const ControllerSpec* obs = &s.controllers[0];
  ASSERT_EQ(obs->nsc.state_source, "observer");
  ASSERT_FALSE(obs->nsc.observer_noise_rms.has_value());
  Scenario p = s;
  set_parameter(p, "plant.sensor.noise", 2.0 * s.plant.chain.sensor.sigma);
  const CaseSpec& k = s.cases.front();
  const DesignedController on_nominal = design_controller(s, *obs, k), on_noisy = design_controller(p, *obs, k);
  const auto& nominal = on_nominal.as<StateFeedbackDesign>();
  const auto& noisy = on_noisy.as<StateFeedbackDesign>();
  ASSERT_TRUE(nominal.observer && noisy.observer);
  const double sigma = s.plant.chain.sensor.sigma;
  ASSERT_GT(sigma, 0.0);
  EXPECT_EQ(nominal.observer->options.r, sigma * sigma);
  EXPECT_EQ(noisy.observer->options.r, 4.0 * sigma * sigma);
  // A design of the wrong type is refused, not reinterpreted.
  const DesignedController d = design_controller(s, *obs, k);
  EXPECT_THROW((void)d.as<PidDesign>(), std::logic_error);
}

}  // namespace
}  // namespace test_designed_controller
}  // namespace pztsim::scenario::testing
