// Linear models against references that do not come from the code under test:
// matrix exponentials computed here, closed forms, direct polynomial evaluation.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <memory>
#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>

#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "models/paper_plants.hpp"
#include "models/state_space.hpp"
#include "models/transfer_function.hpp"
#include "tests/core/test_blocks.hpp"
#include "tests/models/affine_flow.hpp"
#include "tests/models/model_test_util.hpp"

namespace test_linear_models {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;
using namespace pztsim::testing_blocks;
using cd = std::complex<double>;

namespace {

using pztsim::testing_util::expect_message;
using pztsim::testing_util::near_rel;

using pztsim::testing_exact::affine_flow;

SolverOptions tight(SolverMethod method) {
  SolverOptions o;
  o.method = method;
  o.rtol = 1e-11;
  o.atol_scale = 1e-10;  // atol_i = 1e-10 × typical_i: an error floor well below 1e-7 of the signal
  return o;
}

/// Records the whole signal vector at every grid sample.
class Trace : public Observer {
 public:
  void sample(const Diagram&, const Context& c, SampleKind k) override {
    if (k != SampleKind::Grid) return;
    t.push_back(c.t);
    sig.push_back(c.signals);
  }
  std::vector<double> t;
  std::vector<std::vector<double>> sig;
};

/// Step u0 applied to (A, B) from rest: x(t) = ∫₀ᵗ e^{Aτ} dτ B u0.
Eigen::VectorXd step_state(const StateSpaceModel& m, const Eigen::VectorXd& u0, double t,
                           const Eigen::VectorXd& scale) {
  return affine_flow(m.A, m.B * u0, Eigen::VectorXd::Zero(m.A.rows()), t, scale);
}

class LinearModels : public ::testing::TestWithParam<SolverMethod> {};

// A lightly damped 2nd-order system, y = position, driven by a step and by a ramp.
StateSpaceModel second_order() {
  const double w = 2 * std::numbers::pi * 500, z = 0.3;
  StateSpaceModel m;
  m.A = (Eigen::MatrixXd(2, 2) << 0, 1, -w * w, -2 * z * w).finished();
  m.B = (Eigen::MatrixXd(2, 1) << 0, w * w).finished();
  m.C = (Eigen::MatrixXd(1, 2) << 1, 0).finished();
  m.D = Eigen::MatrixXd::Zero(1, 1);
  return m;
}

StateSpaceOptions second_order_states() {
  StateSpaceOptions o;
  o.states = {{"pos", "m", 1e-6, 0.0}, {"vel", "m/s", 1e-6 * 2 * std::numbers::pi * 500, 0.0}};
  return o;
}

TEST_P(LinearModels, StateSpaceStepMatchesMatrixExponential) {
  const auto m = second_order();
  const double u0 = 1e-6;
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", u0));
  dg.add(std::make_shared<StateSpace>("ss", m, second_order_states()));
  dg.connect("src", "y", "ss", "u");
  dg.finalize();
  Trace tr;
  simulate(dg, dg.make_context(), 8e-3, 1e-4, tight(GetParam()), &tr);
  const auto y = dg.signal("ss", "y"), x = dg.signal("ss", "x");
  ASSERT_EQ(tr.t.size(), 81u);
  const double ypeak = 1.4 * u0, vpeak = u0 * 2 * std::numbers::pi * 500;
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    const Eigen::VectorXd xe = step_state(m, Eigen::VectorXd::Constant(1, u0), tr.t[i], Eigen::Vector2d(1e-6, vpeak));
    EXPECT_TRUE(near_rel(tr.sig[i][y.offset], xe(0), 1e-7, ypeak)) << "t = " << tr.t[i];
    EXPECT_TRUE(near_rel(tr.sig[i][x.offset + 1], xe(1), 1e-7, vpeak)) << "t = " << tr.t[i];
  }
}

TEST_P(LinearModels, StateSpaceRampMatchesMatrixExponential) {
  const auto m = second_order();
  const double a = 1e-3;  // m/s
  Diagram dg;
  dg.add(std::make_shared<Ramp>("src", a));
  dg.add(std::make_shared<StateSpace>("ss", m, second_order_states()));
  dg.connect("src", "y", "ss", "u");
  dg.finalize();
  Trace tr;
  simulate(dg, dg.make_context(), 1e-2, 1e-4, tight(GetParam()), &tr);
  const auto y = dg.signal("ss", "y");
  // Augmented state [x; τ; 1]: ẋ = A x + B a τ, τ̇ = 1.
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(4, 4);
  M.topLeftCorner(2, 2) = m.A;
  M.block(0, 2, 2, 1) = m.B * a;
  M(2, 3) = 1.0;
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(4);
  z0(3) = 1.0;
  for (std::size_t i = 1; i < tr.t.size(); ++i) {
    const Eigen::VectorXd z =
        affine_flow(M, Eigen::VectorXd::Zero(4), z0, tr.t[i], Eigen::Vector4d(1e-6, 3e-3, 1e-2, 1.0));
    // Relative to |y|, with a floor of 1e-8 m (y grows like t³ at first).
    EXPECT_TRUE(near_rel(tr.sig[i][y.offset], z(0), 1e-7, std::max(std::abs(z(0)), 1e-8))) << "t = " << tr.t[i];
  }
}

TEST(StateSpace, MimoFeedthroughAndShapes) {
  StateSpaceModel m;
  m.A = (Eigen::MatrixXd(2, 2) << -100, 0, 0, -200).finished();
  m.B = (Eigen::MatrixXd(2, 2) << 100, 0, 0, 200).finished();
  m.C = (Eigen::MatrixXd(3, 2) << 1, 0, 0, 1, 1, 1).finished();
  m.D = Eigen::MatrixXd::Zero(3, 2);
  auto strict = std::make_shared<StateSpace>("strict", m);
  EXPECT_FALSE(strict->direct_feedthrough(0));
  EXPECT_EQ(strict->inputs()[0].width, 2);
  EXPECT_EQ(strict->outputs()[0].width, 3);
  EXPECT_EQ(strict->outputs()[1].width, 2);
  EXPECT_EQ(strict->states()[1].name, "x2");
  EXPECT_EQ(strict->states()[1].typical, 1e-6);
  m.D(2, 1) = 0.5;
  auto proper = std::make_shared<StateSpace>("proper", m);
  EXPECT_TRUE(proper->direct_feedthrough(0));
  // y(0) = D u at rest.
  const std::vector<double> sig{1e-6, 2e-6};
  const int off[] = {0}, w[] = {2};
  Inputs in(sig.data(), off, w, 1);
  std::vector<double> x{0, 0}, y(5);
  proper->outputs(0, x, {}, in, y);
  EXPECT_EQ(y[2], 1e-6);
  EXPECT_EQ(y[0], 0.0);

  StateSpaceModel bad = m;
  bad.B = Eigen::MatrixXd::Zero(3, 2);
  expect_message([&] { StateSpace("plantX", bad); }, {"plantX", "B must have n = 2 rows", "B 3x2"});
  bad = m;
  bad.D = Eigen::MatrixXd::Zero(2, 2);
  expect_message([&] { StateSpace("plantY", bad); }, {"plantY", "D must be p x m = 3x2", "D 2x2"});
  bad = m;
  bad.A(0, 1) = std::nan("");
  expect_message([&] { StateSpace("plantZ", bad); }, {"plantZ", "finite"});
}

// ---------------------------------------------------------------- transfer functions

cd poly(const std::vector<double>& c, cd s) {
  cd v = 0;
  for (double a : c) v = v * s + a;
  return v;
}

TEST(TransferFunction, CoefficientRealisationsMatchPolynomialEvaluation) {
  const std::vector<double> num{2.0, 3.0e3, 5.0e6}, den{4.0, 2.0e3, 7.0e6, 1.0e9};
  const auto tf = TransferFunction::from_coefficients(num, den);
  EXPECT_EQ(tf.order(), 3);
  EXPECT_TRUE(tf.strictly_proper());
  for (auto form : {CanonicalForm::Controllable, CanonicalForm::Observable}) {
    const auto m = tf.realise(form);
    for (double w : {0.0, 10.0, 300.0, 1.3e3, 4e3, 2e4, 1e6}) {
      const cd s(0.0, w);
      const cd want = poly(num, s) / poly(den, s);
      const cd got = m.frequency_response(s)(0, 0);
      EXPECT_LE(std::abs(got - want), 1e-10 * std::abs(want)) << "w = " << w;
    }
  }
  // Proper: D = b0/a0.
  const auto p = TransferFunction::from_coefficients({3.0, 1.0, 2.0}, {2.0, 5.0, 8.0});
  EXPECT_FALSE(p.strictly_proper());
  const auto mp = p.realise(CanonicalForm::Observable);
  EXPECT_EQ(mp.D(0, 0), 1.5);
  const cd s(0.3, 2.0);
  EXPECT_LE(std::abs(mp.frequency_response(s)(0, 0) - poly({3, 1, 2}, s) / poly({2, 5, 8}, s)), 1e-12);
  // A static gain realises with no state and D only.
  const auto gain = make_transfer_function_block("g", TransferFunction::from_coefficients({3.0}, {2.0}));
  EXPECT_TRUE(gain->states().empty());
  EXPECT_TRUE(gain->direct_feedthrough(0));
  EXPECT_EQ(gain->model().D(0, 0), 1.5);
}

TEST(TransferFunction, ZpkWithComplexPairMatchesProductForm) {
  const std::vector<cd> zeros{{-3e3, 0}}, poles{{-1e3, 0}, {-2e3, 5e3}, {-2e3, -5e3}};
  const double k = 4e6;
  const auto tf = TransferFunction::from_zpk(zeros, poles, k);
  // (s + 1e3)(s² + 4e3 s + 29e6) = s³ + 5e3 s² + 33e6 s + 29e9.
  const auto& den = tf.denominator();
  ASSERT_EQ(den.size(), 4u);
  EXPECT_DOUBLE_EQ(den[1], 5e3);
  EXPECT_DOUBLE_EQ(den[2], 33e6);
  EXPECT_DOUBLE_EQ(den[3], 29e9);
  for (auto form : {CanonicalForm::Controllable, CanonicalForm::Observable}) {
    const auto m = tf.realise(form);
    for (cd s : {cd(0, 0), cd(0, 100), cd(0, 5.1e3), cd(-500, 2e3), cd(0, 1e5)}) {
      cd want = k * (s - zeros[0]);
      for (cd p : poles) want /= (s - p);
      EXPECT_LE(std::abs(m.frequency_response(s)(0, 0) - want), 1e-10 * std::abs(want)) << s;
    }
  }
}

TEST_P(LinearModels, TransferFunctionDoubleLagStepMatchesClosedForm) {
  const double tau = 1e-3, u0 = 1e-6;
  const auto tf = TransferFunction::from_coefficients({1.0}, {tau * tau, 2 * tau, 1.0});
  for (auto form : {CanonicalForm::Controllable, CanonicalForm::Observable}) {
    Diagram dg;
    dg.add(std::make_shared<Constant>("src", u0));
    TransferFunctionOptions opt;
    opt.form = form;
    dg.add(make_transfer_function_block("tf", tf, opt));
    dg.connect("src", "y", "tf", "u");
    dg.finalize();
    Trace tr;
    simulate(dg, dg.make_context(), 1e-2, 1e-4, tight(GetParam()), &tr);
    const auto y = dg.signal("tf", "y");
    for (std::size_t i = 0; i < tr.t.size(); ++i) {
      const double t = tr.t[i];
      const double exact = u0 * (1.0 - (1.0 + t / tau) * std::exp(-t / tau));
      EXPECT_TRUE(near_rel(tr.sig[i][y.offset], exact, 1e-7, u0)) << "t = " << t;
    }
  }
}

TEST(TransferFunction, RejectsInvalidInput) {
  expect_message(
      [] {
        TransferFunction::from_coefficients({1, 0, 0}, {1, 1});
      },
      {"improper", "degree 2 > denominator degree 1"});
  expect_message([] { TransferFunction::from_coefficients({1}, {0, 1, 1}); }, {"leading denominator coefficient is 0"});
  expect_message([] { TransferFunction::from_coefficients({1, std::nan("")}, {1, 1}); }, {"not finite"});
  expect_message([] { TransferFunction::from_coefficients({}, {1, 1}); }, {"at least one coefficient"});
  expect_message([] { TransferFunction::from_zpk({}, {{-1, 2}}, 1.0); }, {"no complex-conjugate partner"});
  expect_message([] { TransferFunction::from_zpk({}, {{-1, 2}, {-1, -2.1}}, 1.0); }, {"no complex-conjugate partner"});
  expect_message(
      [] {
        TransferFunction::from_zpk({{-1, 0}, {-2, 0}}, {{-1, 0}}, 1.0);
      },
      {"improper", "2 zeros > 1 poles"});
  expect_message([] { TransferFunction::from_zpk({}, {{-1, 0}}, INFINITY); }, {"not finite"});
  // Leading numerator zeros are dropped, so this is proper.
  EXPECT_NO_THROW(TransferFunction::from_coefficients({0, 0, 1}, {1, 1}));
}

// ---------------------------------------------------------------- paper plants

TEST_P(LinearModels, Plant1StepMatchesMatrixExponentialAndYdotIsExact) {
  const auto m = plant1_matrices();
  const double u0 = 1e-6;
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", u0));
  dg.add(make_plant1("p1"));
  dg.connect("src", "y", "p1", "u");
  dg.finalize();
  Trace tr;
  simulate(dg, dg.make_context(), 3e-2, 2e-4, tight(GetParam()), &tr);
  const auto y = dg.signal("p1", "y"), yd = dg.signal("p1", "ydot"), x = dg.signal("p1", "x");
  const double ydot_peak = u0 / kPaperTau0;  // a generous scale of |ẏ|
  const Eigen::VectorXd lag_scale = Eigen::VectorXd::Constant(5, u0);
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    const double t = tr.t[i];
    const Eigen::VectorXd xe = step_state(m, Eigen::VectorXd::Constant(1, u0), t, lag_scale);
    EXPECT_TRUE(near_rel(tr.sig[i][y.offset], xe(4), 1e-7, u0)) << "t = " << t;
    for (int k = 0; k < 5; ++k) EXPECT_TRUE(near_rel(tr.sig[i][x.offset + k], xe(k), 1e-7, u0)) << "t = " << t;
    // ydot is C A x of the recorded state (CB = 0) ...
    Eigen::VectorXd xr(5);
    for (int k = 0; k < 5; ++k) xr(k) = tr.sig[i][x.offset + k];
    EXPECT_TRUE(near_rel(tr.sig[i][yd.offset], (m.C * m.A * xr)(0), 1e-12, ydot_peak)) << "t = " << t;
    // ... and the derivative of the exact solution, by a central difference.
    if (t > 0) {
      const double h = 1e-7;
      const double fd = (step_state(m, Eigen::VectorXd::Constant(1, u0), t + h, lag_scale)(4) -
                         step_state(m, Eigen::VectorXd::Constant(1, u0), t - h, lag_scale)(4)) /
                        (2 * h);
      EXPECT_TRUE(near_rel(tr.sig[i][yd.offset], fd, 1e-6, ydot_peak)) << "t = " << t;
    }
  }
  // DC gain 1: after 30 ms = 37.5 τ0 the output has settled.
  EXPECT_TRUE(near_rel(tr.sig.back()[y.offset], u0, 1e-9, u0));
}

TEST(PaperPlants, Plant1MatricesRealiseEquation1) {
  const auto m = plant1_matrices();
  EXPECT_NEAR((-m.C * m.A.inverse() * m.B)(0, 0), 1.0, 1e-13);
  for (double w : {0.0, 100.0, 1250.0, 3e4, 1e6}) {
    const cd s(0, w);
    const cd want = 1.0 / (std::pow(kPaperTau0 * s + 1.0, 2) * std::pow(kPaperTau1 * s + 1.0, 3));
    EXPECT_LE(std::abs(m.frequency_response(s)(0, 0) - want), 1e-12 * std::abs(want)) << w;
  }
  const auto p = make_plant1("p");
  EXPECT_EQ(p->kind(), "plant1");
  ASSERT_EQ(p->states().size(), 5u);
  EXPECT_EQ(p->states()[0].name, "lag0a");
  EXPECT_EQ(p->states()[4].name, "lag1c");
  EXPECT_FALSE(p->direct_feedthrough(0));
  expect_message([] { Plant1("bad", -1.0, 1e-5); }, {"'bad'", "tau0 = -1"});
}

TEST_P(LinearModels, Model35DcGainAndStepMatchMatrixExponential) {
  Model35 probe("probe");
  EXPECT_NEAR(probe.dc_gain(), 1.027, 1e-4);
  EXPECT_DOUBLE_EQ(probe.dc_gain(), kPaperBTilde / -kPaperA1);
  const auto m = model35_matrices();
  EXPECT_NEAR((-m.C * m.A.inverse() * m.B)(0, 0), probe.dc_gain(), 1e-13);

  const double u0 = 1e-6;
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", u0));
  dg.add(std::make_shared<Model35>("m35"));
  dg.connect("src", "y", "m35", "u");
  dg.finalize();
  Trace tr;
  simulate(dg, dg.make_context(), 2e-2, 1e-4, tight(GetParam()), &tr);
  const auto y = dg.signal("m35", "y"), yd = dg.signal("m35", "ydot");
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    const Eigen::VectorXd xe = step_state(m, Eigen::VectorXd::Constant(1, u0), tr.t[i], Eigen::Vector2d(u0, u0 * 1e3));
    EXPECT_TRUE(near_rel(tr.sig[i][y.offset], xe(0), 1e-7, u0)) << "t = " << tr.t[i];
    EXPECT_TRUE(near_rel(tr.sig[i][yd.offset], xe(1), 1e-7, u0 * 1e3)) << "t = " << tr.t[i];
  }
  EXPECT_TRUE(near_rel(tr.sig.back()[y.offset], 1.027 * u0, 1e-3, u0));
  expect_message([] { Model35("neg", kPaperA1, kPaperA2, -kPaperBTilde); },
                 {"'neg'", "b_tilde = -1140900", "positive-gain"});
}

INSTANTIATE_TEST_SUITE_P(Backends, LinearModels,
                         ::testing::Values(SolverMethod::cvode, SolverMethod::odeint, SolverMethod::exact));

}  // namespace

}  // namespace test_linear_models
