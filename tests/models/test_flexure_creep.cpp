// The flexure modal sum and the Kelvin–Voigt creep operator, against references built
// here: matrices written out from the formulas, matrix exponentials, closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <memory>
#include <numbers>

#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "models/creep.hpp"
#include "models/flexure.hpp"
#include "tests/core/test_blocks.hpp"
#include "tests/models/affine_flow.hpp"
#include "tests/models/model_test_util.hpp"

namespace test_flexure_creep {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;
using namespace pztsim::testing_blocks;
using cd = std::complex<double>;

namespace {

using pztsim::testing_util::expect_message;
using pztsim::testing_util::near_rel;

using pztsim::testing_exact::affine_flow;
constexpr double kPi = std::numbers::pi;

SolverOptions tight(SolverMethod method) {
  SolverOptions o;
  o.method = method;
  o.rtol = 1e-11;
  o.atol_scale = 1e-10;
  return o;
}

class GridTrace : public Observer {
 public:
  void sample(const Diagram&, const Context& c, SampleKind k) override {
    if (k != SampleKind::Grid) return;
    t.push_back(c.t);
    sig.push_back(c.signals);
  }
  std::vector<double> t;
  std::vector<std::vector<double>> sig;
};

/// Maximiser of a unimodal-near-the-peak f on [lo, hi]: a grid of n points, then golden
/// section on the bracket around the best grid point.
double argmax(const std::function<double(double)>& f, double lo, double hi, int n = 4000) {
  int best = 0;
  double fbest = -INFINITY;
  const double step = (hi - lo) / n;
  for (int i = 0; i <= n; ++i) {
    const double v = f(lo + i * step);
    if (v > fbest) fbest = v, best = i;
  }
  double a = lo + std::max(best - 1, 0) * step, b = lo + std::min(best + 1, n) * step;
  const double r = (std::sqrt(5.0) - 1.0) / 2.0;
  double c = b - r * (b - a), d = a + r * (b - a), fc = f(c), fd = f(d);
  for (int it = 0; it < 200 && b - a > 1e-13 * std::abs(b); ++it) {
    if (fc > fd) {
      b = d, d = c, fd = fc, c = b - r * (b - a), fc = f(c);
    } else {
      a = c, c = d, fc = fd, d = a + r * (b - a), fd = f(d);
    }
  }
  return 0.5 * (a + b);
}

// ---------------------------------------------------------------- flexure

/// The modal sum evaluated directly from its formula, f in Hz.
double modal_sum_mag(const std::vector<FlexureMode>& modes, double f) {
  const cd s(0.0, 2 * kPi * f);
  cd g = 0;
  for (const auto& m : modes) {
    const double w = 2 * kPi * m.frequency_hz;
    g += m.gain * w * w / (s * s + 2 * m.damping * w * s + w * w);
  }
  return std::abs(g);
}

/// A and B of the modal realisation, written out here, state order [q1, v1, q2, v2, ...].
void reference_matrices(const std::vector<FlexureMode>& modes, Eigen::MatrixXd& A, Eigen::VectorXd& B,
                        Eigen::VectorXd& scale) {
  const auto n = static_cast<Eigen::Index>(2 * modes.size());
  A = Eigen::MatrixXd::Zero(n, n);
  B = Eigen::VectorXd::Zero(n);
  scale = Eigen::VectorXd::Zero(n);
  for (std::size_t i = 0; i < modes.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(2 * i);
    const double w = 2 * kPi * modes[i].frequency_hz, z = modes[i].damping;
    A(k, k + 1) = 1;
    A(k + 1, k) = -w * w;
    A(k + 1, k + 1) = -2 * z * w;
    B(k + 1) = modes[i].gain * w * w;
    scale(k) = 1e-6;
    scale(k + 1) = 1e-6 * w;
  }
}

class FlexureStep : public ::testing::TestWithParam<SolverMethod> {};

TEST_P(FlexureStep, MatchesMatrixExponential) {
  const FlexureParams p;  // the two default modes
  const double u0 = 1e-6;
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", u0));
  dg.add(std::make_shared<Flexure>("flex", p));
  dg.connect("src", "y", "flex", "x");
  dg.finalize();
  GridTrace tr;
  simulate(dg, dg.make_context(), 4e-3, 2e-5, tight(GetParam()), &tr);
  ASSERT_EQ(tr.t.size(), 201u);
  const auto y = dg.signal("flex", "y"), yd = dg.signal("flex", "ydot");
  Eigen::MatrixXd A;
  Eigen::VectorXd B, scale;
  reference_matrices(p.modes, A, B, scale);
  const double ypeak = 2 * u0, vpeak = u0 * 2 * kPi * 2500;  // overshoot < 100 %; ω1 u0 bounds ẏ
  double ymax = 0;
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    const Eigen::VectorXd xe = affine_flow(A, B * u0, Eigen::VectorXd::Zero(A.rows()), tr.t[i], scale);
    const double ye = xe(0) + xe(2), yde = xe(1) + xe(3);
    EXPECT_TRUE(near_rel(tr.sig[i][y.offset], ye, 1e-7, ypeak)) << "t = " << tr.t[i];
    EXPECT_TRUE(near_rel(tr.sig[i][yd.offset], yde, 1e-7, vpeak)) << "t = " << tr.t[i];
    ymax = std::max(ymax, ye);
  }
  EXPECT_GT(ymax, 1.8 * u0);  // the step really rings (ζ = 0.02: 94 % overshoot)
}

INSTANTIATE_TEST_SUITE_P(FlexureBackends, FlexureStep,
                         ::testing::Values(SolverMethod::cvode, SolverMethod::odeint, SolverMethod::exact));

TEST(Flexure, ModelMatchesModalSumAndDcGain) {
  const FlexureParams p;
  const auto m = flexure_model(p);
  ASSERT_EQ(m.num_states(), 4);
  for (double f : {0.0, 10.0, 1000.0, 2450.0, 2500.0, 5000.0, 7990.0, 8000.0, 1e5}) {
    const cd s(0, 2 * kPi * f);
    cd want = 0;
    for (const auto& md : p.modes) {
      const double w = 2 * kPi * md.frequency_hz;
      want += md.gain * w * w / (s * s + 2 * md.damping * w * s + w * w);
    }
    EXPECT_LE(std::abs(m.frequency_response(s)(0, 0) - want), 1e-10 * std::abs(want)) << "f = " << f;
  }
  // DC gain Σ g_i = 0.97 + 0.03.
  EXPECT_NEAR(std::abs(m.frequency_response(0.0)(0, 0)), 1.0, 1e-13);
  EXPECT_NEAR((-m.C * m.A.inverse() * m.B)(0, 0), 1.0, 1e-12);
  Flexure blk("flex", p);
  EXPECT_DOUBLE_EQ(blk.dc_gain(), 1.0);
  FlexureParams q;
  q.modes = {{1000.0, 0.1, 0.5}, {3000.0, 0.05, 0.25}, {9000.0, 0.03, -0.05}};
  EXPECT_NEAR(flexure_model(q).frequency_response(0.0)(0, 0).real(), 0.7, 1e-13);
}

TEST(Flexure, SingleModePeakMatchesClosedForm) {
  for (const FlexureMode md :
       {FlexureMode{2500.0, 0.02, 0.97}, FlexureMode{8000.0, 0.02, 0.03}, FlexureMode{1200.0, 0.15, 1.3}}) {
    FlexureParams p;
    p.modes = {md};
    const auto m = flexure_model(p);
    const auto mag = [&](double f) { return std::abs(m.frequency_response(cd(0, 2 * kPi * f))(0, 0)); };
    const double fpk = argmax(mag, 0.5 * md.frequency_hz, 1.5 * md.frequency_hz);
    const double z = md.damping;
    EXPECT_NEAR(fpk, md.frequency_hz * std::sqrt(1 - 2 * z * z), 1e-6 * md.frequency_hz) << md.frequency_hz;
    EXPECT_NEAR(mag(fpk), md.gain / (2 * z * std::sqrt(1 - z * z)), 1e-10 * mag(fpk)) << md.frequency_hz;
  }
}

TEST(Flexure, TwoModePeaksMatchAnalyticModalSum) {
  const FlexureParams p;
  const auto m = flexure_model(p);
  const auto mag = [&](double f) { return std::abs(m.frequency_response(cd(0, 2 * kPi * f))(0, 0)); };
  const auto ref = [&](double f) { return modal_sum_mag(p.modes, f); };
  for (const auto& md : p.modes) {
    const double lo = 0.8 * md.frequency_hz, hi = 1.2 * md.frequency_hz;
    const double fpk = argmax(mag, lo, hi), fref = argmax(ref, lo, hi);
    EXPECT_NEAR(fpk, fref, 1e-6 * fref) << md.frequency_hz;
    EXPECT_NEAR(mag(fpk), ref(fref), 1e-9 * ref(fref)) << md.frequency_hz;
    // The other mode shifts the peak, but only a little off the single-mode resonance.
    const double fr = md.frequency_hz * std::sqrt(1 - 2 * md.damping * md.damping);
    EXPECT_NEAR(fpk, fr, 0.01 * fr) << md.frequency_hz;
  }
  // Mode 1 dominates: its peak is about 0.97 / (2·0.02) = 24.25 (27.7 dB).
  EXPECT_NEAR(mag(argmax(mag, 2000.0, 3000.0)), 24.25, 0.5);
}

TEST(Flexure, DeclarationsAndValidation) {
  Flexure blk("flex");
  EXPECT_EQ(blk.kind(), "flexure");
  EXPECT_FALSE(blk.direct_feedthrough(0));
  ASSERT_EQ(blk.states().size(), 4u);
  EXPECT_EQ(blk.states()[0].name, "q1");
  EXPECT_EQ(blk.states()[1].name, "v1");
  EXPECT_EQ(blk.states()[3].name, "v2");
  EXPECT_EQ(blk.states()[0].unit, "m");
  EXPECT_EQ(blk.states()[1].unit, "m/s");
  EXPECT_DOUBLE_EQ(blk.states()[0].typical, 1e-6);
  EXPECT_DOUBLE_EQ(blk.states()[3].typical, 1e-6 * 2 * kPi * 8000);
  EXPECT_EQ(blk.inputs()[0].name, "x");
  EXPECT_EQ(blk.outputs()[0].name, "y");
  EXPECT_EQ(blk.outputs()[1].name, "ydot");
  EXPECT_EQ(blk.outputs()[1].unit, "m/s");
  ASSERT_EQ(blk.parameters().size(), 6u);
  EXPECT_EQ(blk.parameters()[3].name, "mode2.f");
  EXPECT_EQ(blk.parameters()[3].value, 8000.0);

  const auto with = [](std::vector<FlexureMode> modes) {
    FlexureParams p;
    p.modes = std::move(modes);
    return p;
  };
  expect_message(
      [&] {
        Flexure("fa", with({{2500, 0.02, 0.97}, {-8000, 0.02, 0.03}}));
      },
      {"'fa'", "mode 2", "f = -8000", "f > 0"});
  expect_message([&] { Flexure("fb", with({{2500, 0.0, 0.97}})); }, {"'fb'", "mode 1", "zeta = 0", "zeta > 0"});
  expect_message([&] { Flexure("fc", with({{2500, 0.02, std::nan("")}})); }, {"'fc'", "mode 1", "g = nan", "finite"});
  expect_message([&] { Flexure("fd", with({{INFINITY, 0.02, 1.0}})); }, {"'fd'", "mode 1", "f = inf"});
  expect_message([&] { Flexure("fe", with({})); }, {"'fe'", "at least one mode"});
  expect_message([&] { flexure_model(with({{1.0, -0.1, 1.0}})); }, {"flexure", "mode 1", "zeta = -0.1"});
}

// ---------------------------------------------------------------- creep

/// The unit step response Σ w_k (1 − e^{−t/τ_k}) + 1, from the closed form.
double creep_closed_form(const std::vector<CreepElement>& el, double t) {
  double v = 1.0;
  for (const auto& e : el) v += e.weight * (1.0 - std::exp(-t / e.tau));
  return v;
}

/// The same from the block's own state space with the matrix exponential: y = C x + D.
double creep_state_space_step(const StateSpaceModel& m, const std::vector<CreepElement>& el, double t) {
  Eigen::VectorXd scale(m.num_states());
  for (int k = 0; k < m.num_states(); ++k) scale(k) = std::max(el[static_cast<std::size_t>(k)].weight, 1e-6);
  const Eigen::VectorXd x = affine_flow(m.A, m.B.col(0), Eigen::VectorXd::Zero(m.num_states()), t, scale);
  return (m.C * x)(0) + m.D(0, 0);
}

class CreepStep : public ::testing::TestWithParam<SolverMethod> {};

TEST_P(CreepStep, SimulatedStepMatchesClosedForm) {
  CreepParams p;
  p.elements = {{1e-3, 0.01}, {5e-3, 0.02}, {2e-2, 0.005}};
  const double u0 = 1e-6;
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", u0));
  dg.add(std::make_shared<Creep>("creep", p));
  dg.connect("src", "y", "creep", "x");
  dg.finalize();
  GridTrace tr;
  simulate(dg, dg.make_context(), 0.1, 1e-3, tight(GetParam()), &tr);
  ASSERT_EQ(tr.t.size(), 101u);
  const auto y = dg.signal("creep", "y");
  for (std::size_t i = 0; i < tr.t.size(); ++i)
    EXPECT_TRUE(near_rel(tr.sig[i][y.offset], u0 * creep_closed_form(p.elements, tr.t[i]), 1e-9, u0))
        << "t = " << tr.t[i];
  // Nearly settled at 5 τ_max: 1 + Σ w_k less 0.005·e⁻⁵ ≈ 3.4e-5 from the slowest element.
  EXPECT_TRUE(near_rel(tr.sig.back()[y.offset], u0 * 1.035, 4e-5, u0));
  EXPECT_LT(tr.sig.back()[y.offset], u0 * 1.035);
}

TEST_P(CreepStep, LogLawBlockShortRunMatchesClosedForm) {
  // The default log-law block through the simulator for 2 s (τ from 0.18 s to 300 s).
  const CreepParams p;
  const double u0 = 1e-6;
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", u0));
  dg.add(std::make_shared<Creep>("creep", p));
  dg.connect("src", "y", "creep", "x");
  dg.finalize();
  GridTrace tr;
  simulate(dg, dg.make_context(), 2.0, 0.05, tight(GetParam()), &tr);
  const auto y = dg.signal("creep", "y");
  for (std::size_t i = 0; i < tr.t.size(); ++i)
    EXPECT_TRUE(near_rel(tr.sig[i][y.offset], u0 * creep_closed_form(p.elements, tr.t[i]), 1e-9, u0))
        << "t = " << tr.t[i];
}

INSTANTIATE_TEST_SUITE_P(CreepBackends, CreepStep,
                         ::testing::Values(SolverMethod::cvode, SolverMethod::odeint, SolverMethod::exact));

TEST(Creep, StateSpaceMatchesClosedFormAndTransferFunction) {
  const CreepParams p;
  const auto m = creep_model(p);
  ASSERT_EQ(m.num_states(), static_cast<int>(p.elements.size()));
  for (double t : {0.0, 0.01, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0})
    EXPECT_NEAR(creep_state_space_step(m, p.elements, t), creep_closed_form(p.elements, t), 1e-9) << "t = " << t;
  Creep blk("creep", p);
  for (double w : {0.0, 1e-3, 0.1, 1.0, 10.0}) {
    const cd s(0, w);
    cd want = 1.0;
    for (const auto& e : p.elements) want += e.weight / (e.tau * s + 1.0);
    EXPECT_LE(std::abs(m.frequency_response(s)(0, 0) - want), 1e-12) << "w = " << w;
  }
  EXPECT_NEAR(blk.dc_gain(), m.frequency_response(0.0)(0, 0).real(), 1e-13);
}

TEST(Creep, LogLawElementsFollowOnePointFivePercentPerDecade) {
  const double gamma = 0.015, t_min = 0.1, t_max = 100.0;
  const auto el = log_law_elements(gamma, t_min, t_max, 2);
  CreepParams p;
  p.elements = el;
  const auto m = creep_model(p);
  const auto step = [&](double t) { return creep_state_space_step(m, el, t); };
  // Slope per decade, by a central difference in log10 t.
  const double h = 0.01;
  for (double t : {0.3, 1.0, 3.0, 10.0, 30.0}) {
    const double slope = (step(t * std::pow(10.0, h)) - step(t * std::pow(10.0, -h))) / (2 * h);
    EXPECT_GE(slope, 0.010) << "t = " << t;
    EXPECT_LE(slope, 0.020) << "t = " << t;
    if (t >= 1.0) {
      EXPECT_NEAR(slope, gamma, 0.1 * gamma) << "t = " << t;
    }
  }
  // The law 1 + γ log10(t/t_min) within 0.2 % of the step on [3 t_min, t_max].
  for (int i = 0; i <= 60; ++i) {
    const double t = 3 * t_min * std::pow(t_max / (3 * t_min), i / 60.0);
    EXPECT_NEAR(step(t), 1.0 + gamma * std::log10(t / t_min), 0.002) << "t = " << t;
  }
  // At t_min itself the fit sits above the law, by the unavoidable end error (see creep.hpp).
  const double e0 = step(t_min) - 1.0;
  EXPECT_GT(e0, 0.0);
  EXPECT_LT(e0, 0.004);
  // Time constants ascend from t_min·e^γ to 3 t_max; interior weights γ h.
  ASSERT_GE(el.size(), 3u);
  EXPECT_NEAR(el.front().tau, t_min * std::exp(std::numbers::egamma), 1e-12);
  EXPECT_NEAR(el.back().tau, 3 * t_max, 1e-9);
  const double hdec = std::log10(el[1].tau / el[0].tau);
  EXPECT_LE(hdec, 0.5 + 1e-12);
  EXPECT_NEAR(el[1].weight, gamma * hdec, 1e-15);
  EXPECT_NEAR(el[0].weight, gamma * hdec / 2, 1e-15);
  EXPECT_NEAR(el.back().weight, gamma * hdec / 2 + gamma / std::numbers::ln10, 1e-15);
  // The default parameters are this fit.
  const CreepParams def;
  ASSERT_EQ(def.elements.size(), el.size());
  for (std::size_t k = 0; k < el.size(); ++k) EXPECT_EQ(def.elements[k].tau, el[k].tau);
  // More elements per decade: a finer, still accurate fit.
  const auto fine = log_law_elements(gamma, t_min, t_max, 4);
  EXPECT_GT(fine.size(), el.size());
  EXPECT_NEAR(creep_closed_form(fine, 10.0), 1.0 + gamma * 2.0, 0.002);
}

TEST(Creep, DeclarationsAndValidation) {
  CreepParams p;
  p.elements = {{0.5, 0.01}, {5.0, 0.0}};
  Creep blk("creep", p);
  EXPECT_EQ(blk.kind(), "creep");
  EXPECT_TRUE(blk.direct_feedthrough(0));
  ASSERT_EQ(blk.states().size(), 2u);
  EXPECT_EQ(blk.states()[1].name, "z2");
  EXPECT_DOUBLE_EQ(blk.states()[0].typical, 1e-8);
  EXPECT_GT(blk.states()[1].typical, 0.0);
  EXPECT_EQ(blk.parameters()[2].name, "element2.tau");
  EXPECT_EQ(blk.inputs()[0].name, "x");
  EXPECT_EQ(blk.outputs()[0].name, "y");
  // No element: y = x.
  CreepParams none;
  none.elements.clear();
  EXPECT_NO_THROW(Creep("plain", none));
  EXPECT_DOUBLE_EQ(Creep("plain", none).dc_gain(), 1.0);

  const auto with = [](std::vector<CreepElement> el) {
    CreepParams q;
    q.elements = std::move(el);
    return q;
  };
  expect_message([&] { Creep("ca", with({{0.1, 0.01}, {0.0, 0.01}})); }, {"'ca'", "element 2", "tau = 0", "tau > 0"});
  expect_message([&] { Creep("cb", with({{0.1, -0.01}})); }, {"'cb'", "element 1", "w = -0.01", "w >= 0"});
  expect_message([&] { Creep("cc", with({{0.1, std::nan("")}})); }, {"'cc'", "element 1", "w = nan"});
  expect_message([] { log_law_elements(-0.01, 0.1, 100, 2); }, {"gamma_per_decade = -0.01"});
  expect_message([] { log_law_elements(0.015, 0.0, 100, 2); }, {"t_min = 0"});
  expect_message([] { log_law_elements(0.015, 1.0, 0.5, 2); }, {"t_max = 0.5", "t_max > t_min"});
  expect_message([] { log_law_elements(0.015, 0.1, 100, 0); }, {"per_decade = 0"});
}

}  // namespace

}  // namespace test_flexure_creep
