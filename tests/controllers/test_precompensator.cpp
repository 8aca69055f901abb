// Inner-loop precompensator: its realisation against the transfer-function formula,
// its step response and a closed inner loop against matrix exponentials assembled
// here, and the integrator clamp against exact piecewise integrals.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "controllers/precompensator.hpp"
#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "models/amplifier.hpp"
#include "models/reference.hpp"
#include "models/state_space.hpp"
#include "tests/core/test_blocks.hpp"
#include "tests/models/affine_flow.hpp"

namespace test_precompensator {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

using pztsim::testing_blocks::Constant;
using pztsim::testing_blocks::Ramp;
using pztsim::testing_exact::affine_flow;

SolverOptions tight(SolverMethod method) {
  SolverOptions o;
  o.method = method;
  o.rtol = 1e-11;
  o.atol_scale = 1e-10;
  return o;
}

/// C_in(jω) written out here from the defining formula (independent of the library).
std::complex<double> formula(const PrecompensatorParams& p, double w) {
  const std::complex<double> s(0.0, w);
  const double wz = p.omega_n, wp = p.omega_p;
  std::complex<double> n(1.0, 0.0);
  // N(s) with unit DC gain: zeros (ω_z, ζ_z), poles (ω_p, ζ_p).
  if (p.notch)
    n = (wp * wp / (wz * wz)) * (s * s + 2.0 * p.zeta_z * wz * s + wz * wz) /
        (s * s + 2.0 * p.zeta_p * wp * s + wp * wp);
  return (p.k_i / p.k_p_hat) / (s * (p.tau_a * s + 1.0)) * n;
}

/// A first-order stage "plant": τ ẋ = g u − x, y = x (u in V, y in m), from rest.
void add_first_order_plant(Diagram& dg, double gain, double tau) {
  StateSpaceOptions so;
  so.states = {{"x", "m", 1e-6, 0.0}};
  so.input_unit = "V";
  Eigen::MatrixXd Ap(1, 1), Bp(1, 1), Cp(1, 1), Dp(1, 1);
  Ap << -1.0 / tau;
  Bp << gain / tau;
  Cp << 1.0;
  Dp << 0.0;
  dg.add(std::make_shared<StateSpace>("plant", Ap, Bp, Cp, Dp, so));
}

class Trace : public Observer {
 public:
  void sample(const Diagram& dg, const Context& c, SampleKind k) override {
    if (k == SampleKind::EventBefore) return;
    const int b = dg.block_index("pre");
    t.push_back(c.t);
    u.push_back(c.signals[static_cast<std::size_t>(dg.signal("pre", "u").offset)]);
    const auto xb = dg.x_of(b, c.x.data());
    x.emplace_back(xb.begin(), xb.end());
    hold.push_back(c.d[static_cast<std::size_t>(dg.discrete_index("pre", "hold"))]);
    if (dg.num_blocks() > 0 && has_plant) y.push_back(c.signals[static_cast<std::size_t>(dg.signal("plant", "y").offset)]);
  }
  void guard_event(const Diagram& dg, const Context& c, int b, int g, int dir) override {
    if (dg.block(b).name() != "pre") return;
    event_t.push_back(c.t);
    event_guard.push_back(g);
    event_dir.push_back(dir);
  }
  bool has_plant = false;
  std::vector<double> t, u, hold, y, event_t;
  std::vector<int> event_guard, event_dir;
  std::vector<std::vector<double>> x;
};

}  // namespace

TEST(Precompensator, BlockDeclarations) {
  const Precompensator pre("pre");
  EXPECT_EQ(pre.kind(), "precompensator");
  ASSERT_EQ(pre.states().size(), 4u);
  EXPECT_EQ(pre.states()[0].name, "integral");
  EXPECT_EQ(pre.inputs().size(), 3u);
  EXPECT_FALSE(pre.direct_feedthrough(0));
  EXPECT_NEAR(pre.params().k_p_hat, 1.904e-6, 1e-18);
  EXPECT_DOUBLE_EQ(pre.gain(), 625.0 / 1.904e-6);
  PrecompensatorParams p;
  p.notch = false;
  p.limit_dir_input = true;
  const Precompensator pre2("pre2", p);
  EXPECT_EQ(pre2.states().size(), 2u);
  EXPECT_EQ(pre2.inputs().size(), 4u);
  EXPECT_EQ(pre2.input_index("limit_dir"), 3);
}

TEST(Precompensator, RealisationFrequencyResponseMatchesFormula) {
  for (int variant : {0, 1, 2}) {  // default biquad, classic notch (ω_p = ω_z), no notch
    PrecompensatorParams p;
    const bool notch = variant != 2;
    p.notch = notch;
    if (variant == 1) {
      p.omega_p = p.omega_n;
      p.zeta_p = 0.7;
    }
    const StateSpaceModel m = precompensator_model(p);
    ASSERT_EQ(m.num_states(), notch ? 4 : 2);
    for (int i = 0; i < 20; ++i) {
      const double f = std::pow(10.0, std::log10(20e3) * i / 19.0);  // 1 Hz … 20 kHz
      const double w = 2.0 * std::numbers::pi * f;
      const std::complex<double> ref = formula(p, w);
      const std::complex<double> got = m.frequency_response({0.0, w})(0, 0);
      EXPECT_LE(std::abs(got - ref), 1e-9 * std::abs(ref)) << "notch " << notch << " f = " << f;
      EXPECT_LE(std::abs(precompensator_response(p, w) - ref), 1e-12 * std::abs(ref)) << "f = " << f;
    }
  }
  // The classic notch (ω_p = ω_z): |N| = ζ_z/ζ_p at its centre.
  PrecompensatorParams p;
  p.omega_p = p.omega_n;
  p.zeta_p = 0.7;
  PrecompensatorParams q = p;
  q.notch = false;
  EXPECT_NEAR(std::abs(precompensator_response(p, p.omega_n) / precompensator_response(q, p.omega_n)),
              p.zeta_z / p.zeta_p, 1e-12);
}

TEST(Precompensator, StepResponseMatchesMatrixExponential) {
  const double e = 1e-6, t_end = 5e-3, dt = 1e-4;
  for (const SolverMethod method : {SolverMethod::cvode, SolverMethod::odeint}) {
    PrecompensatorParams p;
    Diagram dg;
    dg.add(std::make_shared<Constant>("r", e));
    dg.add(std::make_shared<Constant>("y", 0.0));
    dg.add(std::make_shared<Constant>("lim", 0.0));
    dg.add(std::make_shared<Precompensator>("pre", p));
    dg.connect("r", "y", "pre", "r");
    dg.connect("y", "y", "pre", "y");
    dg.connect("lim", "y", "pre", "limited");
    dg.finalize();
    Trace tr;
    simulate(dg, dg.make_context(), t_end, dt, tight(method), &tr);

    const StateSpaceModel m = precompensator_model(p);
    const Eigen::VectorXd c = m.B.col(0) * e;
    const Eigen::VectorXd z0 = Eigen::VectorXd::Zero(4);
    const Eigen::VectorXd scale = Eigen::VectorXd::Constant(4, e * t_end);
    const double u_scale = p.k_i / p.k_p_hat * e * t_end;
    ASSERT_GE(tr.t.size(), 50u);
    for (std::size_t j = 0; j < tr.t.size(); ++j) {
      const Eigen::VectorXd z = affine_flow(m.A, c, z0, tr.t[j], scale);
      const double u_ref = (m.C * z)(0);
      EXPECT_LE(std::abs(tr.u[j] - u_ref), 1e-7 * std::max(std::abs(u_ref), u_scale))
          << method << " t = " << tr.t[j];
      for (int i = 0; i < 4; ++i)
        EXPECT_LE(std::abs(tr.x[j][static_cast<std::size_t>(i)] - z(i)), 1e-7 * e * t_end) << method << " state " << i;
      EXPECT_EQ(tr.hold[j], 0.0);
    }
    EXPECT_TRUE(tr.event_t.empty());
  }
}

TEST(Precompensator, ClosedInnerLoopOnFirstOrderStage) {
  const double r = 1e-6, tau = 50e-6, t_end = 20e-3, dt = 2e-4;
  PrecompensatorParams p;
  p.notch = false;
  // Independent reference: T(s) = k_i / (τ_a τ s³ + (τ_a + τ) s² + s + k_i), the closed loop
  // of L = k_i / (s (τ_a s + 1)(τ s + 1)), in controllable canonical form, y = k_i z0.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3, 3);
  A(0, 1) = 1.0;
  A(1, 2) = 1.0;
  const double a3 = p.tau_a * tau;
  A(2, 0) = -p.k_i / a3;
  A(2, 1) = -1.0 / a3;
  A(2, 2) = -(p.tau_a + tau) / a3;
  Eigen::VectorXd B = Eigen::VectorXd::Zero(3);
  B(2) = 1.0 / a3;
  const double w0 = 1.0 / (2.0 * p.tau_a);
  Eigen::VectorXd scale(3);
  scale << r / p.k_i, r / p.k_i * w0, r / p.k_i * w0 * w0;
  // Its DC gain: −C A⁻¹ B = 1 (integral action).
  const double dc = -(p.k_i * A.inverse().row(0) * B)(0);
  EXPECT_NEAR(dc, 1.0, 1e-12);

  // The same loop assembled from the library's realisation and the stage: DC gain 1.
  {
    const StateSpaceModel c = precompensator_model(p);
    Eigen::MatrixXd Acl = Eigen::MatrixXd::Zero(3, 3);
    Acl.topLeftCorner(2, 2) = c.A;
    Acl.block(0, 2, 2, 1) = -c.B;          // e = r − y
    Acl.block(2, 0, 1, 2) = p.k_p_hat / tau * c.C;
    Acl(2, 2) = -1.0 / tau;
    Eigen::VectorXd Bcl = Eigen::VectorXd::Zero(3);
    Bcl.head(2) = c.B.col(0);
    Eigen::RowVectorXd Ccl = Eigen::RowVectorXd::Zero(3);
    Ccl(2) = 1.0;
    EXPECT_NEAR(-(Ccl * Acl.partialPivLu().solve(Bcl))(0), 1.0, 1e-9);
  }

  for (const SolverMethod method : {SolverMethod::cvode, SolverMethod::odeint}) {
    Diagram dg;
    dg.add(std::make_shared<Constant>("r", r));
    dg.add(std::make_shared<Constant>("lim", 0.0));
    dg.add(std::make_shared<Precompensator>("pre", p));
    add_first_order_plant(dg, p.k_p_hat, tau);
    dg.connect("r", "y", "pre", "r");
    dg.connect("plant", "y", "pre", "y");
    dg.connect("lim", "y", "pre", "limited");
    dg.connect("pre", "u", "plant", "u");
    dg.finalize();
    Trace tr;
    tr.has_plant = true;
    simulate(dg, dg.make_context(), t_end, dt, tight(method), &tr);
    ASSERT_GE(tr.t.size(), 100u);
    for (std::size_t j = 0; j < tr.t.size(); ++j) {
      const Eigen::VectorXd z = affine_flow(A, B * r, Eigen::VectorXd::Zero(3), tr.t[j], scale);
      EXPECT_LE(std::abs(tr.y[j] - p.k_i * z(0)), 1e-7 * r) << method << " t = " << tr.t[j];
    }
    EXPECT_NEAR(tr.y.back() / r, 1.0, 1e-6) << method;  // settled: closed-loop DC gain 1
  }
}

// "limited" = 1 on [1 ms, 3 ms), e = 1 µm > 0 and u > 0 (direction from u): the
// integrator holds exactly, then resumes; the mode changes only in refresh_modes.
TEST(Precompensator, ClampHoldsIntegratorExactlyWhileLimited) {
  const double e = 1e-6, t0 = 1e-3, t1 = 3e-3;
  for (const SolverMethod method : {SolverMethod::cvode, SolverMethod::odeint}) {
    Diagram dg;
    dg.add(std::make_shared<Constant>("r", e));
    dg.add(std::make_shared<Constant>("y", 0.0));
    dg.add(std::make_shared<Reference>("lim", std::vector<ReferenceStep>{{t0, 1.0}, {t1, 0.0}}, ""));
    dg.add(std::make_shared<Precompensator>("pre"));
    dg.connect("r", "y", "pre", "r");
    dg.connect("y", "y", "pre", "y");
    dg.connect("lim", "r", "pre", "limited");
    dg.finalize();
    Trace tr;
    simulate(dg, dg.make_context(), 5e-3, 1e-4, tight(method), &tr);
    double held = std::nan("");
    int n_held = 0, n_after = 0;
    for (std::size_t j = 0; j < tr.t.size(); ++j) {
      const double t = tr.t[j], I = tr.x[j][0];
      const bool inside = t >= t0 - 1e-12 && t < t1 - 1e-12;
      EXPECT_EQ(tr.hold[j], inside ? 1.0 : 0.0) << method << " t = " << t;
      if (t < t0 - 1e-12) {
        EXPECT_NEAR(I, e * t, 1e-9 * e * t0) << method << " t = " << t;
      } else if (inside) {
        if (std::isnan(held)) {
          held = I;
          EXPECT_NEAR(held, e * t0, 1e-9 * e * t0) << method;
        }
        EXPECT_EQ(I, held) << method << " t = " << t;  // exactly constant
        ++n_held;
      } else {
        EXPECT_NEAR(I, e * t0 + e * (t - t1), 1e-9 * e * t1) << method << " t = " << t;
        ++n_after;
      }
    }
    EXPECT_GE(n_held, 20);
    EXPECT_GE(n_after, 20);
    EXPECT_TRUE(tr.event_t.empty()) << method;  // switched by refresh_modes, not by its guard
  }
}

// limit_dir = +1, "limited" from 1 ms, e = r − a t crossing zero at t_c = 2 ms:
// clamped from 1 ms (refresh_modes), released at the located crossing of e (one event).
TEST(Precompensator, ClampReleasedAtLocatedErrorCrossing) {
  const double r = 1e-6, t0 = 1e-3, tc = 2e-3, a = r / tc, t_end = 4e-3;
  for (const SolverMethod method : {SolverMethod::cvode, SolverMethod::odeint}) {
    PrecompensatorParams p;
    p.limit_dir_input = true;
    Diagram dg;
    dg.add(std::make_shared<Constant>("r", r));
    dg.add(std::make_shared<Ramp>("y", a));
    dg.add(std::make_shared<Reference>("lim", std::vector<ReferenceStep>{{t0, 1.0}}, ""));
    dg.add(std::make_shared<Constant>("dir", 1.0));
    dg.add(std::make_shared<Precompensator>("pre", p));
    dg.connect("r", "y", "pre", "r");
    dg.connect("y", "y", "pre", "y");
    dg.connect("lim", "r", "pre", "limited");
    dg.connect("dir", "y", "pre", "limit_dir");
    dg.finalize();
    Trace tr;
    simulate(dg, dg.make_context(), t_end, 1e-4, tight(method), &tr);
    ASSERT_EQ(tr.event_t.size(), 1u) << method;
    EXPECT_EQ(tr.event_guard[0], 0);
    EXPECT_NEAR(tr.event_t[0], tc, 1e-10) << method;
    const double I0 = r * t0 - 0.5 * a * t0 * t0;
    double held = std::nan("");
    for (std::size_t j = 0; j < tr.t.size(); ++j) {
      const double t = tr.t[j], I = tr.x[j][0];
      if (t < t0 - 1e-12) {
        EXPECT_NEAR(I, r * t - 0.5 * a * t * t, 1e-9 * I0) << method << " t = " << t;
        EXPECT_EQ(tr.hold[j], 0.0);
      } else if (t < tr.event_t[0]) {
        EXPECT_EQ(tr.hold[j], 1.0) << method << " t = " << t;
        if (std::isnan(held)) held = I;
        EXPECT_EQ(I, held) << method << " t = " << t;
        EXPECT_NEAR(I, I0, 1e-9 * I0);
      } else {
        EXPECT_EQ(tr.hold[j], 0.0) << method << " t = " << t;
        const double ref = I0 + r * (t - tc) - 0.5 * a * (t * t - tc * tc);
        EXPECT_NEAR(I, ref, 1e-9 * I0) << method << " t = " << t;
      }
    }
  }
}

// limit_dir = −1, "limited" from 1 ms: free while e > 0, clamped at the located
// crossing of e at t_c (one event), then held exactly to the end.
TEST(Precompensator, ClampEnteredAtLocatedErrorCrossing) {
  const double r = 1e-6, t0 = 1e-3, tc = 2e-3, a = r / tc, t_end = 4e-3;
  for (const SolverMethod method : {SolverMethod::cvode, SolverMethod::odeint}) {
    PrecompensatorParams p;
    p.limit_dir_input = true;
    Diagram dg;
    dg.add(std::make_shared<Constant>("r", r));
    dg.add(std::make_shared<Ramp>("y", a));
    dg.add(std::make_shared<Reference>("lim", std::vector<ReferenceStep>{{t0, 1.0}}, ""));
    dg.add(std::make_shared<Constant>("dir", -1.0));
    dg.add(std::make_shared<Precompensator>("pre", p));
    dg.connect("r", "y", "pre", "r");
    dg.connect("y", "y", "pre", "y");
    dg.connect("lim", "r", "pre", "limited");
    dg.connect("dir", "y", "pre", "limit_dir");
    dg.finalize();
    Trace tr;
    simulate(dg, dg.make_context(), t_end, 1e-4, tight(method), &tr);
    ASSERT_EQ(tr.event_t.size(), 1u) << method;
    EXPECT_NEAR(tr.event_t[0], tc, 1e-10) << method;
    const double Ic = r * tc - 0.5 * a * tc * tc;
    double held = std::nan("");
    int n_held = 0;
    for (std::size_t j = 0; j < tr.t.size(); ++j) {
      const double t = tr.t[j], I = tr.x[j][0];
      if (t < tr.event_t[0]) {
        EXPECT_EQ(tr.hold[j], 0.0) << method << " t = " << t;
        EXPECT_NEAR(I, r * t - 0.5 * a * t * t, 1e-9 * Ic) << method << " t = " << t;
      } else {
        EXPECT_EQ(tr.hold[j], 1.0) << method << " t = " << t;
        if (std::isnan(held)) {
          held = I;
          EXPECT_NEAR(held, Ic, 1e-9 * Ic) << method;
        }
        EXPECT_EQ(I, held) << method << " t = " << t;
        ++n_held;
      }
    }
    EXPECT_GE(n_held, 19);
  }
}

// Direction from the command (no limit_dir input): "limited" from 1 ms, u > 0 and
// e = r − a t > 0: clamped from 1 ms; released at the located crossing of e at t_c
// (u·e turns negative). By 3 ms u is still positive, so no second event.
TEST(Precompensator, ClampDirectionFromCommandSign) {
  const double r = 1e-6, t0 = 1e-3, tc = 2e-3, a = r / tc, t_end = 3e-3;
  for (const SolverMethod method : {SolverMethod::cvode, SolverMethod::odeint}) {
    Diagram dg;
    dg.add(std::make_shared<Constant>("r", r));
    dg.add(std::make_shared<Ramp>("y", a));
    dg.add(std::make_shared<Reference>("lim", std::vector<ReferenceStep>{{t0, 1.0}}, ""));
    dg.add(std::make_shared<Precompensator>("pre"));
    dg.connect("r", "y", "pre", "r");
    dg.connect("y", "y", "pre", "y");
    dg.connect("lim", "r", "pre", "limited");
    dg.finalize();
    Trace tr;
    simulate(dg, dg.make_context(), t_end, 1e-4, tight(method), &tr);
    ASSERT_EQ(tr.event_t.size(), 1u) << method;
    EXPECT_NEAR(tr.event_t[0], tc, 1e-10) << method;
    const double I0 = r * t0 - 0.5 * a * t0 * t0;
    for (std::size_t j = 0; j < tr.t.size(); ++j) {
      const double t = tr.t[j], I = tr.x[j][0];
      if (t > 1e-5) {
        EXPECT_GT(tr.u[j], 0.0) << method << " t = " << t;
      }
      if (t >= t0 && t < tc) {
        EXPECT_EQ(tr.hold[j], 1.0) << method << " t = " << t;
        EXPECT_NEAR(I, I0, 1e-9 * I0) << method;
      } else if (t >= tc) {
        EXPECT_EQ(tr.hold[j], 0.0) << method << " t = " << t;
        EXPECT_NEAR(I, I0 + r * (t - tc) - 0.5 * a * (t * t - tc * tc), 1e-9 * I0) << method << " t = " << t;
      }
    }
  }
}

// Smoke test in the real chain: precompensator → amplifier → first-order stage, a
// command beyond the reachable stroke. The amplifier ends at V_max, the clamp holds,
// and the integrator does not wind up (K·I stays of the order of the range command).
TEST(Precompensator, NoWindupBehindSaturatingAmplifier) {
  const double tau = 50e-6, gain = 0.28e-6 * (1.0 - 0.32), r = 30e-6;
  Diagram dg;
  dg.add(std::make_shared<Constant>("r", r));
  dg.add(std::make_shared<Precompensator>("pre"));
  dg.add(std::make_shared<Amplifier>("amp"));
  add_first_order_plant(dg, gain, tau);
  dg.connect("r", "y", "pre", "r");
  dg.connect("plant", "y", "pre", "y");
  dg.connect("amp", "limited", "pre", "limited");
  dg.connect("pre", "u", "amp", "u");
  dg.connect("amp", "v", "plant", "u");
  dg.finalize();
  Trace tr;
  tr.has_plant = true;
  const auto res = simulate(dg, dg.make_context(), 10e-3, 1e-4, tight(SolverMethod::cvode), &tr);
  const Context& c = res.final_context;
  EXPECT_EQ(tr.hold.back(), 1.0);
  EXPECT_DOUBLE_EQ(c.signals[static_cast<std::size_t>(dg.signal("amp", "v").offset)], 120.0);
  EXPECT_NEAR(tr.y.back(), gain * 120.0, 1e-9);
  const double KI = Precompensator("k").gain() * tr.x.back()[0];
  EXPECT_GT(KI, 12.0);  // beyond the range command V_max / G
  EXPECT_LT(KI, 30.0);  // unclamped it would be ~ K·(r − y)·t ≈ 2e4 V
}

// Tracking anti-windup: with a constant error e and an excess x_s = 0 before t0 and
// X from t0 on, İ = e − X/(K T_t), so I(t) is the piecewise-linear
//   I = e t (t < t0),   I = e t0 + (e − X/(K T_t)) (t − t0)   (t ≥ t0),
// written out here from the law, with K = k_i / k̂_p from the parameters.
TEST(Precompensator, TrackingAntiWindupFollowsTheBackCalculationLaw) {
  PrecompensatorParams p;
  p.excess_input = true;
  p.t_track = 0.25e-3;
  const double e = 1e-6, t0 = 1e-3, X = 0.5;
  const double K = p.k_i / p.k_p_hat, slope = e - X / (K * p.t_track);
  for (const SolverMethod method : {SolverMethod::cvode, SolverMethod::odeint}) {
    Diagram dg;
    dg.add(std::make_shared<Constant>("r", e));
    dg.add(std::make_shared<Constant>("y", 0.0));
    dg.add(std::make_shared<Constant>("lim", 0.0));
    dg.add(std::make_shared<Reference>("xs", std::vector<ReferenceStep>{{t0, X}}, "V"));
    dg.add(std::make_shared<Precompensator>("pre", p));
    dg.connect("r", "y", "pre", "r");
    dg.connect("y", "y", "pre", "y");
    dg.connect("lim", "y", "pre", "limited");
    dg.connect("xs", "r", "pre", "excess");
    dg.finalize();
    EXPECT_EQ(dg.block(dg.block_index("pre")).input_index("excess"), 3);
    Trace tr;
    simulate(dg, dg.make_context(), 3e-3, 1e-4, tight(method), &tr);
    int n_after = 0;
    for (std::size_t j = 0; j < tr.t.size(); ++j) {
      const double t = tr.t[j], I = tr.x[j][0];
      const double want = t < t0 ? e * t : e * t0 + slope * (t - t0);
      EXPECT_NEAR(I, want, 1e-9 * e * 3e-3) << method << " t = " << t;
      if (t > t0) ++n_after;
    }
    EXPECT_GE(n_after, 15);
    EXPECT_LT(slope, 0.0);  // the excess pulls the integrator back
  }
  PrecompensatorParams bad;
  bad.t_track = 0.0;
  EXPECT_THROW(Precompensator("k", bad), SimulationError);
}

TEST(Precompensator, ValidationNamesParameterValueAndRule) {
  struct Case {
    const char* name;
    void (*set)(PrecompensatorParams&);
    const char* value;
    const char* rule;
  };
  const Case cases[] = {
      {"k_i", [](PrecompensatorParams& p) { p.k_i = 0.0; }, "k_i = 0", "k_i > 0"},
      {"tau_a", [](PrecompensatorParams& p) { p.tau_a = -1e-3; }, "tau_a = -0.001", "tau_a > 0"},
      {"k_p_hat", [](PrecompensatorParams& p) { p.k_p_hat = 0.0; }, "k_p_hat = 0", "k_p_hat > 0"},
      {"omega_n", [](PrecompensatorParams& p) { p.omega_n = INFINITY; }, "omega_n = inf", "omega_n > 0"},
      {"zeta_z", [](PrecompensatorParams& p) { p.zeta_z = -0.1; }, "zeta_z = -0.1", "zeta_z >= 0"},
      {"zeta_z", [](PrecompensatorParams& p) { p.zeta_z = NAN; }, "zeta_z = nan", "zeta_z >= 0"},
      {"zeta_p", [](PrecompensatorParams& p) { p.zeta_p = 0.0; }, "zeta_p = 0", "zeta_p > 0"},
      {"error_typical", [](PrecompensatorParams& p) { p.error_typical = 0.0; }, "error_typical = 0",
       "error_typical > 0"},
  };
  for (const Case& c : cases) {
    PrecompensatorParams p;
    c.set(p);
    try {
      Precompensator blk("inner", p);
      ADD_FAILURE() << "no error for " << c.name;
    } catch (const SimulationError& err) {
      const std::string w = err.what();
      EXPECT_NE(w.find("'inner'"), std::string::npos) << w;
      EXPECT_NE(w.find(c.value), std::string::npos) << w;
      EXPECT_NE(w.find(c.rule), std::string::npos) << w;
    }
    EXPECT_THROW(precompensator_model(p), SimulationError) << c.name;
  }
  PrecompensatorParams ok;
  ok.zeta_z = 0.0;  // a notch with an exact zero is allowed
  EXPECT_NO_THROW(Precompensator("inner", ok));
}

}  // namespace test_precompensator
