// Tests of the PTOS design and block (controllers/ptos.hpp) against hand-derived
// properties: the textbook law of Franklin, Powell & Workman on the double
// integrator, continuity of f and f' at y_l (by formula and by differences), the
// braking curve against an independent backward integration of the model, the
// linear region's poles from a numerical linearisation of the loop, the slow manifold
// v ≈ Γ(e) − δ + w along which the loop brakes, and settling on (35) and on a double
// integrator.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "controllers/cnf.hpp"
#include "controllers/ptos.hpp"
#include "controllers/step_loop.hpp"
#include "core/error.hpp"
#include "core/linearize.hpp"
#include "core/test_blocks.hpp"

namespace test_ptos {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

constexpr double kA1 = -1.1109e6;  // model (35), positive-gain form
constexpr double kA2 = -1.9227e3;
constexpr double kB35 = 1.1409e6;
constexpr double kBdi = 1e6;  // double integrator of scenarios/examples/double_integrator.yaml
constexpr double kUBar = 12.5e-6;
constexpr double kBand = 30e-9;  // the paper's settling band
constexpr double kPi = std::numbers::pi;

struct Plant {
  const char* name;
  double a1, a2, b;
};
const Plant kModel35{"model35", kA1, kA2, kB35};
const Plant kDoubleIntegrator{"double integrator", 0.0, 0.0, kBdi};
const Plant kSoftDamped{"soft damped", -1e4, -150.0, kBdi};   // 16 Hz, ζ = 0.75: long braking phases
const Plant kOverdamped{"overdamped", -1e4, -3000.0, kBdi};   // D > 0
const Plant kPureDamping{"pure damping", 0.0, -500.0, kBdi};  // a1 = 0, D = σ²
const Plant kCritical{"critical", -250000.0, -1000.0, kBdi};  // D = 0, σ = 500

PtosDesign design_for(const Plant& p, double y_r, PtosSpec spec = {}) {
  return design_ptos(nsc::companion_model(p.a1, p.a2, p.b), kUBar, y_r, spec);
}

const nsc::Check& find_check(const PtosDesign& d, const std::string& name) {
  for (const auto& c : d.checks)
    if (c.name == name) return c;
  ADD_FAILURE() << "no check " << name;
  static const nsc::Check none{"", false, ""};
  return none;
}

// ---------------------------------------------------------------------------
// Design

// The double integrator with Workman's rule is the textbook law
//   f(e) = sgn(e) (√(2 α a_m |e|) − a_m/k2), y_l = a_m/k1, k2 = √(2 k1/α).
TEST(PtosDesign, DoubleIntegratorIsTheTextbookLaw) {
  const double y_r = 10e-6;
  const PtosDesign d = design_for(kDoubleIntegrator, y_r);
  const double w = 2 * kPi * 1000, alpha = 0.9;
  const double a_m = kBdi * kUBar;
  const double k1 = w * w, k2 = std::sqrt(2 * k1 / alpha);
  EXPECT_NEAR(d.zeta, 1 / std::sqrt(2 * alpha), 1e-15);
  EXPECT_NEAR(d.k1, k1, 1e-12 * k1);
  EXPECT_NEAR(d.k2, k2, 1e-12 * k2);
  EXPECT_NEAR(d.u_r, 0.0, 0.0);
  for (int side : {kPtosSidePos, kPtosSideNeg}) {
    EXPECT_NEAR(d.y_l[side], a_m / k1, 1e-12 * a_m / k1);
    EXPECT_NEAR(d.offset[side], a_m / k2, 1e-12 * a_m / k2);
    EXPECT_NEAR(d.shift[side], (1 - alpha) * a_m / k2, 1e-10 * a_m / k2);
  }
  for (double e : {-9e-6, -2e-6, -1.01 * a_m / k1, -0.5 * a_m / k1, 0.0, 0.3 * a_m / k1, a_m / k1, 1.5 * a_m / k1, 4e-6,
                   1e-5, 1e-3}) {
    const double textbook =
        std::abs(e) > a_m / k1 ? std::copysign(std::sqrt(2 * alpha * a_m * std::abs(e)) - a_m / k2, e) : k1 / k2 * e;
    EXPECT_NEAR(ptos::f(d, e), textbook, 1e-12 * std::max(std::abs(textbook), 1e-9)) << "e = " << e;
  }
  EXPECT_TRUE(find_check(d, "workman_rule").passed);
  for (const auto& c : d.checks) EXPECT_TRUE(c.passed) << c.name << ": " << c.detail;

  // Any other ζ: (C0) and (C1) give y_l = α a_m k2²/(2 k1²) = 2αζ² a_m/k1, c = α a_m k2/(2 k1).
  PtosSpec s;
  s.zeta = 1.0;
  const PtosDesign d1 = design_for(kDoubleIntegrator, y_r, s);
  const double k2b = 2 * w;
  EXPECT_NEAR(d1.y_l[0], alpha * a_m * k2b * k2b / (2 * k1 * k1), 1e-12 * d1.y_l[0]);
  EXPECT_NEAR(d1.y_l[0], 2 * alpha * a_m / k1, 1e-12 * d1.y_l[0]);
  EXPECT_NEAR(d1.offset[0], alpha * a_m * k2b / (2 * k1), 1e-12 * d1.offset[0]);
  EXPECT_FALSE(find_check(d1, "workman_rule").passed);
  EXPECT_EQ(find_check(d1, "workman_rule").severity, nsc::Check::Severity::info);
}

// f and f' are continuous at ±y_l: the linear formula and the braking curve meet with
// equal slopes (by the functions), and one-sided differences agree (numerically).
TEST(PtosDesign, FAndSlopeContinuousAtTheBoundary) {
  const std::vector<std::pair<Plant, double>> cases = {
      {kModel35, 0.5e-6},   {kModel35, 5e-6},    {kModel35, 10e-6},    {kDoubleIntegrator, 5e-6},
      {kSoftDamped, 10e-6}, {kOverdamped, 3e-6}, {kPureDamping, 3e-6}, {kCritical, 3e-6}};
  for (const auto& [plant, y_r] : cases) {
    const PtosDesign d = design_for(plant, y_r);
    const double slope = d.k1 / d.k2;
    for (int side : {kPtosSidePos, kPtosSideNeg}) {
      const double s = side == kPtosSidePos ? 1.0 : -1.0;
      const int region = side == kPtosSidePos ? 1 : -1;
      const double yl = d.y_l[side], e = s * yl;
      SCOPED_TRACE(std::string(plant.name) + ", y_r = " + std::to_string(y_r) + ", side " + std::to_string(side));
      // By formula: the two regions' expressions and slopes at the boundary.
      EXPECT_NEAR(ptos::f_in_region(d, e, region), ptos::f_in_region(d, e, 0), 1e-10 * slope * yl);
      EXPECT_NEAR(ptos::braking_slope(d, side, yl), slope, 1e-10 * slope);
      // Numerically: central and one-sided differences across the boundary.
      for (double rel : {1e-4, 1e-5}) {
        const double h = rel * yl;
        const double left = (ptos::f(d, e) - ptos::f(d, e - s * h)) / h * s;
        const double right = (ptos::f(d, e + s * h) - ptos::f(d, e)) / h * s;
        // No jump in f: the values across are within the slope's reach; no kink: the
        // one-sided slopes differ by O(h) only (f'' is finite on each side).
        EXPECT_NEAR(left, slope, 1e-3 * slope) << "h = " << h;
        EXPECT_NEAR(right, slope, 2.0 * rel * slope + 1e-7 * slope) << "h = " << h;
      }
    }
    EXPECT_TRUE(find_check(d, "f_continuous_at_yl").passed);
    EXPECT_TRUE(find_check(d, "fprime_continuous_at_yl").passed);
  }
}

// The braking curve is the model's own trajectory into the target under the constant
// input u_r − sα(ū + s u_r): an RK4 integration backward in time (independent of the
// closed forms) against braking_point, time_to_go and braking_speed.
TEST(PtosDesign, BrakingCurveIsTheModelsTrajectory) {
  for (const Plant& plant : {kModel35, kSoftDamped, kOverdamped, kPureDamping, kCritical, kDoubleIntegrator}) {
    const double y_r = 4e-6;
    const PtosDesign d = design_for(plant, y_r);
    for (int side : {kPtosSidePos, kPtosSideNeg}) {
      const double s = side == kPtosSidePos ? 1.0 : -1.0;
      const double g = 0.9 * plant.b * (kUBar + s * (-plant.a1 * y_r / plant.b));  // by hand
      EXPECT_NEAR(d.braking_accel[side], g, 1e-12 * g);
      // d|e|/dτ = |v|, d|v|/dτ = a1|e| − a2|v| + g, from (0, 0), in long double.
      const double sg = -plant.a2 / 2, disc = sg * sg + plant.a1;
      const double m = sg + std::sqrt(std::abs(disc));
      double tau_max = m > 0 ? 12.0 / m : 2e-3;
      if (disc < 0) tau_max = std::min(tau_max, 0.95 * d.tau_end);
      const int steps = 200000;
      const long double h = static_cast<long double>(tau_max) / steps;
      long double E = 0, V = 0;
      const auto fe = [&](long double, long double vv) { return vv; };
      const auto fv = [&](long double ee, long double vv) {
        return static_cast<long double>(plant.a1) * ee - static_cast<long double>(plant.a2) * vv + g;
      };
      SCOPED_TRACE(std::string(plant.name) + ", side " + std::to_string(side));
      int compared = 0;
      for (int i = 1; i <= steps; ++i) {
        const long double k1e = fe(E, V), k1v = fv(E, V);
        const long double k2e = fe(E + h / 2 * k1e, V + h / 2 * k1v), k2v = fv(E + h / 2 * k1e, V + h / 2 * k1v);
        const long double k3e = fe(E + h / 2 * k2e, V + h / 2 * k2v), k3v = fv(E + h / 2 * k2e, V + h / 2 * k2v);
        const long double k4e = fe(E + h * k3e, V + h * k3v), k4v = fv(E + h * k3e, V + h * k3v);
        E += h / 6 * (k1e + 2 * k2e + 2 * k3e + k4e);
        V += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
        if (i % 2000 != 0) continue;
        const double tau = static_cast<double>(h * i);
        const double e = static_cast<double>(E), v = static_cast<double>(V);
        const ptos::BrakingPoint b = ptos::braking_point(d, tau);
        ASSERT_NEAR(g * b.P, e, 1e-10 * e) << "tau = " << tau;
        ASSERT_NEAR(g * b.k, v, 1e-10 * v) << "tau = " << tau;
        // k' = dk/dτ = (a1 e − a2 v + g)/g along the trajectory.
        ASSERT_NEAR(g * b.dk, static_cast<double>(fv(E, V)), 1e-9 * std::abs(g * b.dk) + 1e-12 * g) << tau;
        ASSERT_NEAR(ptos::time_to_go(d, side, e), tau, 1e-9 * tau) << "tau = " << tau;
        ASSERT_NEAR(ptos::braking_speed(d, side, e), v, 1e-10 * v) << "tau = " << tau;
        ++compared;
      }
      EXPECT_EQ(compared, 100);
      if (plant.a1 == 0 && plant.a2 == 0) {
        // Franklin, Powell & Workman's curve: v = √(2 α a_m e).
        for (double e : {1e-9, 1e-6, 1e-4})
          EXPECT_NEAR(ptos::braking_speed(d, side, e), std::sqrt(2 * 0.9 * kBdi * kUBar * e),
                      1e-14 * std::sqrt(2 * 0.9 * kBdi * kUBar * e));
      }
    }
  }
  // The underdamped model (35): beyond e_end the curve is held (f' = 0, C¹).
  const PtosDesign d = design_for(kModel35, 5e-6);
  ASSERT_TRUE(std::isfinite(d.tau_end));
  const ptos::BrakingPoint end = ptos::braking_point(d, d.tau_end);
  EXPECT_NEAR(end.dk, 0.0, 1e-12 * end.k * d.omega);
  EXPECT_GT(d.e_end[0], 1e-3);  // about 10 mm: far beyond any step of Table 1
  EXPECT_EQ(ptos::braking_slope(d, 0, 2 * d.e_end[0]), 0.0);
  EXPECT_DOUBLE_EQ(ptos::braking_speed(d, 0, 2 * d.e_end[0]), ptos::braking_speed(d, 0, d.e_end[0]));
}

// The linear region's closed-loop poles are the design's (−ζ ± j√(1−ζ²)) ω: the
// eigenvalues of the numerically linearised loop (plant, block, saturation).
TEST(PtosDesign, LinearRegionPolesOfTheLinearisedLoop) {
  for (const Plant& plant : {kModel35, kDoubleIntegrator, kSoftDamped}) {
    for (double zeta : {0.745, 1.3}) {
      PtosSpec spec;
      spec.zeta = zeta;
      const double y_r = 5e-6;
      const PtosDesign d = design_for(plant, y_r, spec);
      auto dg = test::step_loop(std::make_shared<PtosController>("controller", d), plant.a1, plant.a2, plant.b, kUBar);
      dg->add(std::make_shared<testing_blocks::Constant>("probe", 0.0));
      dg->finalize();
      Context ctx = dg->make_context();
      // A state inside the linear region, where the law is unsaturated.
      ctx.x[static_cast<std::size_t>(dg->state_index("plant", "position"))] = y_r - 0.3 * d.y_l[0];
      ctx.x[static_cast<std::size_t>(dg->state_index("plant", "velocity"))] = 0.0;
      ctx.d[static_cast<std::size_t>(dg->discrete_index("controller", "region"))] = 0;
      ctx.d[static_cast<std::size_t>(dg->discrete_index("controller", "sat"))] = 0;
      const LinearModel lin = linearize(*dg, ctx, dg->signal("probe", "y"), dg->signal("plant", "y"));
      const Eigen::VectorXcd ev = lin.A.eigenvalues();
      ASSERT_EQ(ev.size(), 2);
      const std::complex<double> root = std::sqrt(std::complex<double>(zeta * zeta - 1, 0)) * d.omega;
      const std::complex<double> p1 = -zeta * d.omega + root, p2 = -zeta * d.omega - root;
      const double err = std::min(std::max(std::abs(ev(0) - p1), std::abs(ev(1) - p2)),
                                  std::max(std::abs(ev(0) - p2), std::abs(ev(1) - p1)));
      EXPECT_LT(err, 1e-5 * d.omega) << plant.name << ", zeta " << zeta << ": " << ev.transpose();
    }
  }
}

TEST(PtosDesign, RejectsBadParametersNamingThem) {
  const auto expect_error = [](const Plant& p, double y_r, const PtosSpec& s, const std::string& param,
                               const std::vector<std::string>& parts, double u_bar = kUBar) {
    try {
      design_ptos(nsc::companion_model(p.a1, p.a2, p.b), u_bar, y_r, s);
      ADD_FAILURE() << "no DesignError for " << param;
    } catch (const DesignError& e) {
      EXPECT_EQ(e.parameter(), param);
      for (const auto& part : parts) EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  PtosSpec s;
  s.alpha = 1.2;
  expect_error(kModel35, 1e-6, s, "alpha", {"parameter alpha = 1.2 violates 0 < alpha < 1"});
  s = {};
  s.alpha = 0.0;
  expect_error(kModel35, 1e-6, s, "alpha", {"alpha = 0 violates"});
  s = {};
  s.omega = -5.0;
  expect_error(kModel35, 1e-6, s, "omega", {"omega = -5 rad/s violates omega > 0"});
  s = {};
  s.omega = 500.0;  // below √−a1 = 1054 rad/s: k1 < 0
  expect_error(kModel35, 1e-6, s, "omega", {"omega = 500 rad/s", "k1 = omega^2 + a1 > 0"});
  s = {};
  s.zeta = -0.1;
  expect_error(kModel35, 1e-6, s, "zeta", {"zeta = -0.1 violates zeta > 0"});
  s = {};
  s.omega = 1100.0;
  s.zeta = 0.5;  // 2ζω + a2 = 1100 − 1922.7 < 0
  expect_error(kModel35, 1e-6, s, "zeta", {"zeta = 0.5", "2 zeta omega + a2 > 0"});
  s = {};
  expect_error(kModel35, 13e-6, s, "step", {"step = 1.3e-05 m", "|u_r| < u_bar"});
  expect_error(kModel35, 1e-6, s, "u_bar", {"u_bar = 0 m violates u_bar > 0"}, 0.0);
  expect_error(Plant{"unstable", 1e4, -100.0, kBdi}, 1e-6, s, "a1", {"a1 = 10000 1/s^2 violates a1 <= 0"});
  s.omega = 2000.0;  // overdamped: k1/k2 = 798 1/s must exceed σ + √D = 2997 1/s
  s.zeta = 2.0;
  expect_error(kOverdamped, 1e-6, s, "omega", {"omega = 2000 rad/s", "least slope of the braking curve"});
  nsc::DesignModel bad = nsc::companion_model(kA1, kA2, kB35);
  bad.C(0) = 2.0;
  try {
    design_ptos(bad, kUBar, 1e-6, {});
    ADD_FAILURE() << "no DesignError for a non-companion model";
  } catch (const DesignError& e) {
    EXPECT_EQ(e.parameter(), "design_model");
  }
}

// ---------------------------------------------------------------------------
// The loop

// On the double integrator, in the nonlinear region the loop brakes on the scaled
// time-optimal curve v² = 2αa_m e shifted by δ = (1 − α) a_m/k2, with the quasi-static
// correction w = −δ Γ'/(k2 − Γ'), and with the input at about −α ū (unsaturated).
TEST(PtosLoop, DoubleIntegratorBrakesOnTheScaledCurve) {
  PtosSpec spec;
  spec.omega = 2 * kPi * 3000;  // a small linear region (y_l = 35 nm) and a long braking phase
  const double y_r = 10e-6, alpha = spec.alpha;
  const PtosDesign d = design_for(kDoubleIntegrator, y_r, spec);
  auto dg = test::step_loop(std::make_shared<PtosController>("controller", d), 0, 0, kBdi, kUBar);
  const test::StepTrace tr = test::run_step(*dg, 3e-3, 1e-6, "region");
  const double a_m = kBdi * kUBar, k2 = std::sqrt(2 * d.omega * d.omega / alpha), yl = a_m / (d.omega * d.omega);
  const double delta = (1 - alpha) * a_m / k2;
  const std::size_t peak = static_cast<std::size_t>(std::max_element(tr.v.begin(), tr.v.end()) - tr.v.begin());
  int checked = 0;
  for (std::size_t i = peak; i < tr.t.size(); ++i) {
    const double e = y_r - tr.y[i];
    if (e < 10 * yl) break;
    if (e > 0.3 * y_r) continue;  // the transient from the switch onto the curve
    const double G = std::sqrt(2 * alpha * a_m * e), Gp = alpha * a_m / G;
    const double w = -delta * Gp / (k2 - Gp);
    EXPECT_NEAR(tr.v[i], G - delta + w, 0.05 * delta) << "e = " << e;
    EXPECT_NEAR(tr.v[i], G - delta, 0.5 * delta) << "e = " << e;
    // b̃ũ = k2 (f − v) = −α a_m − k2 w on the manifold.
    EXPECT_NEAR(tr.u[i], -(alpha * a_m + k2 * w) / kBdi, 0.05 * k2 * delta / kBdi) << "e = " << e;
    EXPECT_EQ(tr.clipped[i], 0.0);
    EXPECT_EQ(tr.extra[i], 1.0);  // nonlinear region
    ++checked;
  }
  EXPECT_GT(checked, 300);
  EXPECT_LT(test::settling_time(tr, y_r, kBand), 3e-3);
}

// The same on a damped model, with its own braking curve Γ (checked against the model
// in BrakingCurveIsTheModelsTrajectory): v ≈ Γ − δ + w, w = −δ (Γ' + a2)/(k2 − a2 − Γ'),
// δ = c − g/k2, and b̃ũ = k2 (f − v) ≈ −g − k2 w: about α of the braking authority.
TEST(PtosLoop, DampedModelBrakesOnItsOwnCurve) {
  PtosSpec spec;
  spec.omega = 2 * kPi * 3000;
  const double y_r = 10e-6;
  const Plant& p = kSoftDamped;
  const PtosDesign d = design_for(p, y_r, spec);
  auto dg = test::step_loop(std::make_shared<PtosController>("controller", d), p.a1, p.a2, p.b, kUBar);
  const test::StepTrace tr = test::run_step(*dg, 3e-3, 1e-6, "region");
  const double u_r = -p.a1 * y_r / p.b;
  const double g = spec.alpha * p.b * (kUBar + u_r);
  const double delta = d.offset[0] - g / d.k2;
  ASSERT_GT(delta, 0.0);
  const std::size_t peak = static_cast<std::size_t>(std::max_element(tr.v.begin(), tr.v.end()) - tr.v.begin());
  int checked = 0;
  for (std::size_t i = peak; i < tr.t.size(); ++i) {
    const double e = y_r - tr.y[i];
    if (e < 10 * d.y_l[0]) break;
    if (e > 0.25 * y_r) continue;
    const double G = ptos::braking_speed(d, 0, e), Gp = ptos::braking_slope(d, 0, e);
    const double w = -delta * (Gp + p.a2) / (d.k2 - p.a2 - Gp);
    EXPECT_NEAR(tr.v[i], G - delta + w, 0.05 * delta) << "e = " << e;
    EXPECT_NEAR(tr.u[i] - u_r, -(g + d.k2 * w) / p.b, 0.05 * d.k2 * delta / p.b) << "e = " << e;
    EXPECT_NEAR((tr.u[i] - u_r) / (kUBar + u_r), -spec.alpha, 0.03) << "e = " << e;
    EXPECT_EQ(tr.clipped[i], 0.0);
    ++checked;
  }
  EXPECT_GT(checked, 200);
}

struct Settle {
  double t, overshoot;
};

Settle settle_ptos(const Plant& p, double y_r, const PtosSpec& spec, double ts = 0.0) {
  const PtosDesign d = design_for(p, y_r, spec);
  PtosControllerOptions opt;
  opt.sample_period = ts;
  auto dg = test::step_loop(std::make_shared<PtosController>("controller", d, opt), p.a1, p.a2, p.b, kUBar);
  const test::StepTrace tr = test::run_step(*dg, 6e-3, 1e-6);
  // The block's u stays within ±ū, so the plant's own clip passes it unchanged.
  for (std::size_t i = 0; i < tr.t.size(); ++i) EXPECT_EQ(tr.applied[i], tr.u[i]) << "t = " << tr.t[i];
  return {test::settling_time(tr, y_r, kBand), test::overshoot(tr, y_r)};
}

/// The saturated linear law with the linear region's ω, ζ: CNF with β = 0.
Settle settle_linear(const Plant& p, double y_r, double omega, double zeta) {
  CnfSpec s;
  s.omega = omega;
  s.zeta = zeta;
  s.beta = 0.0;
  const CnfDesign d = design_cnf(nsc::companion_model(p.a1, p.a2, p.b), kUBar, y_r, s);
  auto dg = test::step_loop(std::make_shared<CnfController>("controller", d), p.a1, p.a2, p.b, kUBar);
  const test::StepTrace tr = test::run_step(*dg, 6e-3, 1e-6);
  return {test::settling_time(tr, y_r, kBand), test::overshoot(tr, y_r)};
}

// Steps of 0.5, 5 and 10 µm settle into ±30 nm on (35) and on the double integrator;
// the overshoot stays at most that of the linear region's poles, exp(−πζ/√(1−ζ²)); on
// the double integrator PTOS beats the saturated linear law with the same poles (which
// winds up and overshoots), on (35) it is at least as fast.
TEST(PtosLoop, SettlesOnModel35AndDoubleIntegrator) {
  const PtosSpec spec;
  const double zeta = 1 / std::sqrt(2 * spec.alpha);
  const double linear_overshoot = std::exp(-kPi * zeta / std::sqrt(1 - zeta * zeta));
  for (const Plant& p : {kModel35, kDoubleIntegrator}) {
    for (double y_r : {0.5e-6, 5e-6, 10e-6}) {
      const Settle s = settle_ptos(p, y_r, spec);
      const Settle lin = settle_linear(p, y_r, spec.omega, zeta);
      std::printf(
          "[ ptos %s %4.1f um ] settles in %.3f ms (band 30 nm), overshoot %.2f %%; linear law %.3f ms, %.2f %%\n",
          p.name, y_r * 1e6, s.t * 1e3, s.overshoot * 100, lin.t * 1e3, lin.overshoot * 100);
      ASSERT_TRUE(std::isfinite(s.t)) << p.name << " " << y_r;
      EXPECT_LT(s.t, 4e-3) << p.name << " " << y_r;
      EXPECT_LE(s.overshoot, 1.05 * linear_overshoot) << p.name << " " << y_r;
      if (p.a1 == 0 && y_r > 1e-6) {
        EXPECT_LT(s.t, 0.9 * lin.t) << p.name << " " << y_r;
      } else {
        EXPECT_LE(s.t, 1.01 * lin.t) << p.name << " " << y_r;
      }
    }
  }
}

// A negative step is the mirror image of the positive one: the model is linear and the
// law odd under (e, v, u − u_r) → −(e, v, u − u_r) with the sides' authorities swapped.
TEST(PtosLoop, NegativeStepMirrorsThePositiveOne) {
  for (double y_r : {5e-6, 10e-6}) {
    test::StepTrace tr[2];
    for (int k = 0; k < 2; ++k) {
      const PtosDesign d = design_for(kModel35, k == 0 ? y_r : -y_r);
      auto dg = test::step_loop(std::make_shared<PtosController>("controller", d), kA1, kA2, kB35, kUBar);
      tr[k] = test::run_step(*dg, 3e-3, 1e-5);
    }
    ASSERT_EQ(tr[0].t.size(), tr[1].t.size());
    for (std::size_t i = 0; i < tr[0].t.size(); ++i) {
      EXPECT_NEAR(tr[1].y[i], -tr[0].y[i], 1e-9 * y_r) << "t = " << tr[0].t[i];
      EXPECT_NEAR(tr[1].u[i], -tr[0].u[i], 1e-9 * kUBar) << "t = " << tr[0].t[i];
    }
  }
}

// Sampled at Ts: u is held between the ticks and equals the law at the tick's state.
TEST(PtosLoop, SampledTimingHoldsTheLawBetweenTicks) {
  const double ts = 50e-6, y_r = 5e-6;
  const PtosDesign d = design_for(kModel35, y_r);
  PtosControllerOptions opt;
  opt.sample_period = ts;
  auto dg = test::step_loop(std::make_shared<PtosController>("controller", d, opt), kA1, kA2, kB35, kUBar);
  const test::StepTrace tr = test::run_step(*dg, 4e-3, ts / 10, "region");
  int ticks = 0;
  for (std::size_t i = 0; i + 1 < tr.t.size(); ++i) {
    if (i % 10 == 0) {
      const double expected = std::clamp(ptos::raw_command(d, tr.y[i], tr.v[i]), -kUBar, kUBar);
      EXPECT_NEAR(tr.u[i], expected, 1e-12 * kUBar) << "t = " << tr.t[i];
      EXPECT_EQ(tr.extra[i], ptos::region_of(d, y_r - tr.y[i]) != 0 ? 1.0 : 0.0);
      ++ticks;
    } else {
      EXPECT_EQ(tr.u[i], tr.u[i - 1]) << "t = " << tr.t[i];
    }
  }
  EXPECT_GE(ticks, 79);
  EXPECT_TRUE(std::isfinite(test::settling_time(tr, y_r, kBand)));
}

}  // namespace

}  // namespace test_ptos
