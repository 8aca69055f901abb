// Tests of the CNF design and block (controllers/cnf.hpp) against hand-derived
// properties: the placed gain and the Lyapunov equation (residual recomputed here),
// the limits of ρ, the decrease of V = x̃ᵀPx̃ along simulated trajectories inside the
// invariant set (V̇ = −x̃ᵀWx̃ + 2ρ(BᵀPx̃)² unsaturated, V̇ ≤ −x̃ᵀWx̃ saturated by the
// sector argument), and the steps of Table 1 on (35) against the linear gain alone.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "controllers/cnf.hpp"
#include "controllers/step_loop.hpp"
#include "core/error.hpp"

namespace test_cnf {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

constexpr double kA1 = -1.1109e6;  // model (35), positive-gain form
constexpr double kA2 = -1.9227e3;
constexpr double kB35 = 1.1409e6;
constexpr double kUBar = 12.5e-6;
constexpr double kBand = 30e-9;
constexpr double kPi = std::numbers::pi;

CnfDesign design35(double y_r, const CnfSpec& spec = {}) {
  return design_cnf(nsc::companion_model(kA1, kA2, kB35), kUBar, y_r, spec);
}

Eigen::Matrix2d plant_A(double a1, double a2) { return (Eigen::Matrix2d() << 0, 1, a1, a2).finished(); }

const nsc::Check& find_check(const CnfDesign& d, const std::string& name) {
  for (const auto& c : d.checks)
    if (c.name == name) return c;
  ADD_FAILURE() << "no check " << name;
  static const nsc::Check none{"", false, ""};
  return none;
}

// ---------------------------------------------------------------------------
// Design

// F places A + BF at ω, ζ; P solves (A + BF)ᵀP + P(A + BF) = −W (residual from the
// plant matrices, recomputed here) and is positive definite; with the default W,
// b̃BᵀP = [ω²/2, ω/(2ζ)] (from the closed-form solution by hand).
TEST(CnfDesign, GainAndLyapunovEquation) {
  struct Case {
    double a1, a2, b, omega, zeta;
    bool explicit_W;
  };
  const std::vector<Case> cases = {{kA1, kA2, kB35, 2 * kPi * 1000, 0.3, false},
                                   {kA1, kA2, kB35, 2 * kPi * 300, 0.5, false},
                                   {0, 0, 1e6, 2 * kPi * 1000, 0.3, false},
                                   {kA1, kA2, kB35, 2 * kPi * 800, 0.7, true}};
  for (const Case& c : cases) {
    CnfSpec s;
    s.omega = c.omega;
    s.zeta = c.zeta;
    if (c.explicit_W) s.W = (Eigen::Matrix2d() << 3e2, 0.01, 0.01, 2e-5).finished();
    const CnfDesign d = design_cnf(nsc::companion_model(c.a1, c.a2, c.b), kUBar, 1e-6, s);
    const Eigen::Vector2d B(0, c.b);
    const Eigen::RowVector2d F(-(c.omega * c.omega + c.a1) / c.b, -(2 * c.zeta * c.omega + c.a2) / c.b);
    EXPECT_NEAR(d.F(0), F(0), 1e-12 * std::abs(F(0)));
    EXPECT_NEAR(d.F(1), F(1), 1e-12 * std::abs(F(1)));
    const Eigen::Matrix2d Af = plant_A(c.a1, c.a2) + B * d.F;
    const Eigen::Vector2cd ev = Af.eigenvalues();
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(ev(i).real(), -c.zeta * c.omega, 1e-9 * c.omega);
      EXPECT_NEAR(std::abs(ev(i).imag()), c.omega * std::sqrt(1 - c.zeta * c.zeta), 1e-9 * c.omega);
    }
    const Eigen::Matrix2d R = Af.transpose() * d.P + d.P * Af + d.W;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) EXPECT_LE(std::abs(R(i, j)), 1e-12 * std::sqrt(d.W(i, i) * d.W(j, j))) << i << j;
    EXPECT_GT(d.P(0, 0), 0.0);
    EXPECT_GT(d.P.determinant(), 0.0);
    EXPECT_NEAR(d.P(0, 1), d.P(1, 0), 0.0);
    if (!c.explicit_W) {
      EXPECT_NEAR(c.b * d.BtP(0), c.omega * c.omega / 2, 1e-12 * c.omega * c.omega);
      EXPECT_NEAR(c.b * d.BtP(1), c.omega / (2 * c.zeta), 1e-12 * c.omega);
    }
    for (const auto& ch : d.checks) {
      if (ch.severity == nsc::Check::Severity::required) {
        EXPECT_TRUE(ch.passed) << ch.name << ": " << ch.detail;
      }
    }
  }
}

// ρ(e0) = 0 (the loop starts as the linear one), ρ(0) = −β(1 − e^{−α|e0|}) → −β as
// α|e0| grows, ρ ≤ 0 and even in e, and non-increasing as |e| falls from |e0| to 0.
TEST(CnfDesign, RhoLimits) {
  for (double y_r : {0.5e-6, 5e-6, -3e-6}) {
    const CnfDesign d = design35(y_r);
    EXPECT_NEAR(d.alpha, 3.0 / std::abs(y_r), 1e-12 / std::abs(y_r));
    EXPECT_EQ(cnf::rho(d, y_r), 0.0);
    EXPECT_NEAR(cnf::rho(d, 0.0), -2.0 * (1 - std::exp(-3.0)), 1e-15);
    EXPECT_DOUBLE_EQ(d.rho_target, cnf::rho(d, 0.0));
    double prev = 0.0;
    for (int i = 1; i <= 100; ++i) {
      const double e = y_r * (1.0 - i / 100.0);
      const double r = cnf::rho(d, e);
      EXPECT_LE(r, prev + 1e-16) << e;
      EXPECT_EQ(r, cnf::rho(d, -e));
      prev = r;
    }
    EXPECT_LE(cnf::rho(d, 3 * y_r), 0.0);  // beyond |e0| too
  }
  CnfSpec s;
  s.alpha_scale = 40.0;
  s.beta = 5.0;
  const CnfDesign d = design35(1e-6, s);
  EXPECT_NEAR(cnf::rho(d, 0.0), -5.0, 5.0 * 1e-15);
  EXPECT_NEAR(cnf::rho(d, 1e-6), 0.0, 0.0);
}

// With the defaults, small steps lie inside the invariant set X; the steps of Table 1
// do not (the saturated variant, reported as info) and are a DesignError when the spec
// requires the set.
TEST(CnfDesign, InvariantSetCheck) {
  const CnfDesign small = design35(200e-9);
  EXPECT_TRUE(small.in_invariant_set);
  // c_δ = (ū − |u_r|)²/(F P⁻¹ Fᵀ), by hand.
  const double u_s = kUBar - std::abs(-kA1 * 200e-9 / kB35);
  EXPECT_NEAR(small.c_delta, u_s * u_s / (small.F * small.P.inverse() * small.F.transpose())(0, 0),
              1e-12 * small.c_delta);
  EXPECT_TRUE(find_check(small, "x0_in_invariant_set").passed);
  const CnfDesign big = design35(10e-6);
  EXPECT_FALSE(big.in_invariant_set);
  EXPECT_FALSE(find_check(big, "x0_in_invariant_set").passed);
  EXPECT_EQ(find_check(big, "x0_in_invariant_set").severity, nsc::Check::Severity::info);
  EXPECT_GT(std::abs(big.linear_at_start), kUBar);
  CnfSpec s;
  s.require_invariant_set = true;
  try {
    design35(10e-6, s);
    ADD_FAILURE() << "no DesignError";
  } catch (const DesignError& e) {
    EXPECT_EQ(e.parameter(), "step");
    EXPECT_NE(std::string(e.what()).find("step = 1e-05 m violates x0'P x0 <= c_delta"), std::string::npos) << e.what();
  }
}

TEST(CnfDesign, RejectsBadParametersNamingThem) {
  const auto expect_error = [](double y_r, const CnfSpec& s, const std::string& param, const std::string& part,
                               double u_bar = kUBar) {
    try {
      design_cnf(nsc::companion_model(kA1, kA2, kB35), u_bar, y_r, s);
      ADD_FAILURE() << "no DesignError for " << param;
    } catch (const DesignError& e) {
      EXPECT_EQ(e.parameter(), param);
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  CnfSpec s;
  s.omega = 0.0;
  expect_error(1e-6, s, "omega", "parameter omega = 0 rad/s violates omega > 0");
  s = {};
  s.zeta = -1.0;
  expect_error(1e-6, s, "zeta", "parameter zeta = -1 violates zeta > 0");
  s = {};
  s.beta = -0.5;
  expect_error(1e-6, s, "beta", "parameter beta = -0.5 violates beta >= 0");
  s = {};
  s.alpha = -2.0;
  expect_error(1e-6, s, "alpha", "parameter alpha = -2 1/m violates alpha > 0");
  s = {};
  s.alpha_scale = 0.0;
  expect_error(1e-6, s, "alpha_scale", "alpha_scale = 0 violates");
  s = {};
  s.w2 = -1.0;
  expect_error(1e-6, s, "w2", "w2 = -1 violates w2 > 0");
  s = {};
  s.W = (Eigen::Matrix2d() << 1, 2, 2, 1).finished();
  expect_error(1e-6, s, "W", "violates W positive definite");
  s = {};
  expect_error(0.0, s, "step", "y_r != 0");
  expect_error(13e-6, s, "step", "|u_r| < u_bar");
  expect_error(1e-6, s, "u_bar", "u_bar = -1 m violates u_bar > 0", -1.0);
}

// ---------------------------------------------------------------------------
// The loop

struct Lyapunov {
  int samples = 0, clipped = 0, unclipped = 0;
};

// Along the recorded trajectory: V̇ = 2x̃ᵀP(A x̃ + B(u − u_r)) (A x_e + B u_r = 0) with
// the plant's input u, which is the block's (|u| ≤ ū passes the plant's clip). Unclipped samples must
// give V̇ = −x̃ᵀWx̃ + 2ρ(BᵀPx̃)²; all must give V̇ ≤ −x̃ᵀWx̃; clipped ones (the sector
// argument) have |F x̃ + u_r| ≤ ū and (BᵀPx̃) w ≤ 0, w = u − F x̃ − u_r. V never rises.
Lyapunov check_lyapunov(const CnfDesign& d, const test::StepTrace& tr) {
  Lyapunov out;
  const Eigen::Matrix2d A = plant_A(kA1, kA2);
  const Eigen::Vector2d B(0, kB35);
  double V_prev = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    const Eigen::Vector2d xt(tr.y[i] - d.step, tr.v[i]);
    const double V = xt.dot(d.P * xt);
    const double xWx = xt.dot(d.W * xt);
    // The block's u stays within ±ū, so the plant's own clip passes it unchanged.
    EXPECT_EQ(tr.applied[i], tr.u[i]) << "t = " << tr.t[i];
    const double Vdot = 2.0 * xt.dot(d.P * (A * xt + B * (tr.applied[i] - d.u_r)));
    const double bpx = B.dot(d.P * xt);  // BᵀPx̃
    const double rho = tr.extra[i];
    // The scale of the terms that cancel in V̇, for the rounding allowance.
    const double scale = 2.0 * std::abs(xt.dot(d.P * A * xt)) + 2.0 * std::abs(bpx * (tr.u[i] - d.u_r)) + xWx;
    EXPECT_LE(Vdot, -xWx + 1e-9 * scale) << "t = " << tr.t[i];
    EXPECT_LE(V, V_prev * (1 + 1e-12)) << "t = " << tr.t[i];
    V_prev = V;
    if (tr.clipped[i] == 0.0) {
      // Exact on the side of the start; within the hysteresis band's 2e-4 β beyond it.
      const bool wrong_side = (d.step - tr.y[i]) * d.e0 < 0;
      EXPECT_NEAR(rho, cnf::rho(d, d.step - tr.y[i]), wrong_side ? 2.1e-4 * d.beta : 1e-12);
      EXPECT_NEAR(Vdot, -xWx + 2.0 * rho * bpx * bpx, 1e-9 * scale) << "t = " << tr.t[i];
      ++out.unclipped;
    } else {
      const double linear = d.F.dot(xt) + d.u_r;
      EXPECT_LE(std::abs(linear), kUBar) << "t = " << tr.t[i];
      EXPECT_LE(bpx * (tr.u[i] - linear), 0.0) << "t = " << tr.t[i];
      ++out.clipped;
    }
    ++out.samples;
  }
  return out;
}

TEST(CnfLoop, LyapunovDecreasesInsideTheInvariantSet) {
  const double y_r = 200e-9;
  const CnfDesign d = design35(y_r);
  ASSERT_TRUE(d.in_invariant_set);
  auto dg = test::step_loop(std::make_shared<CnfController>("controller", d), kA1, kA2, kB35, kUBar);
  const test::StepTrace tr = test::run_step(*dg, 2e-3, 1e-6, "rho");
  const Lyapunov l = check_lyapunov(d, tr);
  EXPECT_EQ(l.clipped, 0);
  EXPECT_EQ(l.unclipped, l.samples);
  // V falls by at least ∫ x̃ᵀWx̃ dt (trapezoid, within its own error), to almost nothing.
  const auto V = [&](std::size_t i) {
    const Eigen::Vector2d xt(tr.y[i] - y_r, tr.v[i]);
    return xt.dot(d.P * xt);
  };
  const auto xWx = [&](std::size_t i) {
    const Eigen::Vector2d xt(tr.y[i] - y_r, tr.v[i]);
    return xt.dot(d.W * xt);
  };
  double integral = 0.0;
  for (std::size_t i = 1; i < tr.t.size(); ++i) integral += 0.5 * (xWx(i - 1) + xWx(i)) * (tr.t[i] - tr.t[i - 1]);
  EXPECT_LE(V(tr.t.size() - 1) - V(0), -0.999 * integral);
  EXPECT_LT(V(tr.t.size() - 1), 1e-6 * V(0));
}

TEST(CnfLoop, SectorArgumentHoldsWhileTheNonlinearPartSaturates) {
  // A large β and a fast α make ρ Bᵀ P x̃ drive u into the limit near the target
  // while x̃ is still inside X, where the linear part F x̃ + u_r is not saturated.
  CnfSpec s;
  s.beta = 100.0;
  s.alpha_scale = 50.0;
  const double y_r = 200e-9;
  const CnfDesign d = design35(y_r, s);
  ASSERT_TRUE(d.in_invariant_set);
  auto dg = test::step_loop(std::make_shared<CnfController>("controller", d), kA1, kA2, kB35, kUBar);
  const test::StepTrace tr = test::run_step(*dg, 2e-3, 1e-6, "rho");
  const Lyapunov l = check_lyapunov(d, tr);
  EXPECT_GT(l.clipped, 10);
  EXPECT_GT(l.unclipped, 100);
}

struct Settle {
  double t, overshoot;
};

Settle settle35(double y_r, const CnfSpec& s, double ts = 0.0) {
  const CnfDesign d = design35(y_r, s);
  CnfControllerOptions opt;
  opt.sample_period = ts;
  auto dg = test::step_loop(std::make_shared<CnfController>("controller", d, opt), kA1, kA2, kB35, kUBar);
  const test::StepTrace tr = test::run_step(*dg, 6e-3, 1e-6, "rho");
  return {test::settling_time(tr, y_r, kBand), test::overshoot(tr, y_r)};
}

// The steps of Table 1 (0.5, 5, 10 µm) on (35): CNF settles into ±30 nm with less
// overshoot than the linear gain F alone (β = 0) at the same ω, ζ, and faster.
TEST(CnfLoop, LessOvershootThanTheLinearGainOnModel35) {
  const CnfSpec cnf_spec;
  CnfSpec linear = cnf_spec;
  linear.beta = 0.0;
  for (double y_r : {0.5e-6, 5e-6, 10e-6}) {
    const Settle c = settle35(y_r, cnf_spec);
    const Settle l = settle35(y_r, linear);
    std::printf(
        "[ cnf model35 %4.1f um ] settles in %.3f ms (band 30 nm), overshoot %.2f %%; F alone %.3f ms, %.2f %%\n",
        y_r * 1e6, c.t * 1e3, c.overshoot * 100, l.t * 1e3, l.overshoot * 100);
    ASSERT_TRUE(std::isfinite(c.t)) << y_r;
    EXPECT_LT(c.t, 4e-3) << y_r;
    EXPECT_LT(c.overshoot, l.overshoot) << y_r;
    EXPECT_LT(c.overshoot, 0.01) << y_r;
    if (std::isfinite(l.t)) {
      EXPECT_LT(c.t, l.t) << y_r;
    }
  }
}

// A negative step is the mirror image of the positive one (linear model, odd law).
TEST(CnfLoop, NegativeStepMirrorsThePositiveOne) {
  for (double y_r : {0.5e-6, 10e-6}) {
    test::StepTrace tr[2];
    for (int k = 0; k < 2; ++k) {
      const CnfDesign d = design35(k == 0 ? y_r : -y_r);
      auto dg = test::step_loop(std::make_shared<CnfController>("controller", d), kA1, kA2, kB35, kUBar);
      tr[k] = test::run_step(*dg, 3e-3, 1e-5, "rho");
    }
    ASSERT_EQ(tr[0].t.size(), tr[1].t.size());
    for (std::size_t i = 0; i < tr[0].t.size(); ++i) {
      EXPECT_NEAR(tr[1].y[i], -tr[0].y[i], 1e-9 * y_r) << "t = " << tr[0].t[i];
      EXPECT_NEAR(tr[1].extra[i], tr[0].extra[i], 1e-9) << "t = " << tr[0].t[i];  // ρ is even
    }
  }
}

// Sampled at Ts: u is held between the ticks and equals the law at the tick's state.
TEST(CnfLoop, SampledTimingHoldsTheLawBetweenTicks) {
  const double ts = 50e-6, y_r = 5e-6;
  const CnfDesign d = design35(y_r);
  CnfControllerOptions opt;
  opt.sample_period = ts;
  auto dg = test::step_loop(std::make_shared<CnfController>("controller", d, opt), kA1, kA2, kB35, kUBar);
  const test::StepTrace tr = test::run_step(*dg, 4e-3, ts / 10, "rho");
  int ticks = 0;
  for (std::size_t i = 0; i + 1 < tr.t.size(); ++i) {
    if (i % 10 == 0) {
      const Eigen::Vector2d x(tr.y[i], tr.v[i]);
      EXPECT_NEAR(tr.u[i], std::clamp(cnf::raw_command(d, x), -kUBar, kUBar), 1e-12 * kUBar) << tr.t[i];
      EXPECT_NEAR(tr.extra[i], cnf::rho(d, y_r - tr.y[i]), 1e-14);
      ++ticks;
    } else {
      EXPECT_EQ(tr.u[i], tr.u[i - 1]) << "t = " << tr.t[i];
    }
  }
  EXPECT_GE(ticks, 79);
  EXPECT_TRUE(std::isfinite(test::settling_time(tr, y_r, kBand)));
}

}  // namespace

}  // namespace test_cnf
