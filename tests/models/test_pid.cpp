// PID and anti-windup PID on model (35), against references assembled here by hand:
// the closed-loop matrix exponential, an exact ZOH recurrence, a piecewise-exact
// solution of the saturated loop, and a fine fixed-step RK4 of the switched laws.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <unsupported/Eigen/MatrixFunctions>

#include "controllers/pid.hpp"
#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "models/paper_plants.hpp"
#include "models/reference.hpp"
#include "models/saturation.hpp"
#include "tests/models/affine_flow.hpp"
#include "tests/models/model_test_util.hpp"

namespace test_pid {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

using pztsim::testing_util::expect_message;

using pztsim::testing_exact::affine_flow;

// Gains that give a fast, stable loop on (35) and clear windup under ū = 12.5 µm.
constexpr double kKp = 1.0, kKi = 1000.0, kKd = 4e-4, kTf = 3e-5;
constexpr double kA1 = kPaperA1, kA2 = kPaperA2, kB = kPaperBTilde;
constexpr double kUbar = 12.5e-6;

PidConfig gains() {
  PidConfig c;
  c.kp = kKp;
  c.ki = kKi;
  c.kd = kKd;
  c.tf = kTf;
  return c;
}

SolverOptions tight(SolverMethod method, double rtol = 1e-11, double atol_scale = 1e-10) {
  SolverOptions o;
  o.method = method;
  o.rtol = rtol;
  o.atol_scale = atol_scale;
  return o;
}

class Trace : public Observer {
 public:
  void sample(const Diagram&, const Context& c, SampleKind k) override {
    if (k == SampleKind::EventBefore) return;
    t.push_back(c.t);
    kind.push_back(k);
    sig.push_back(c.signals);
    x.push_back(c.x);
    d.push_back(c.d);
  }
  void guard_event(const Diagram& dg, const Context& c, int b, int g, int) override {
    if (dg.block(b).name() == "sat") sat_events.push_back(c.t);
    if (dg.block(b).name() == "pid") pid_events.push_back(g);
  }
  std::vector<double> t, sat_events;
  std::vector<int> pid_events;
  std::vector<SampleKind> kind;
  std::vector<std::vector<double>> sig, x, d;
};

/// ref → pid → [sat →] m35, with m35.y fed back (and m35.ydot for continuous clamping).
struct Loop {
  Diagram dg;
  Loop(const PidConfig& cfg, double step, bool saturate) {
    dg.add(Reference::step("ref", step));
    dg.add(std::make_shared<Pid>("pid", cfg));
    dg.add(std::make_shared<Model35>("m35"));
    dg.connect("ref", "r", "pid", "r");
    dg.connect("m35", "y", "pid", "y");
    if (cfg.anti_windup == AntiWindup::Clamping && cfg.timing == PidTiming::Continuous)
      dg.connect("m35", "ydot", "pid", "ydot");
    if (saturate) {
      dg.add(std::make_shared<Saturation>("sat", kUbar));
      dg.connect("pid", "u", "sat", "u");
      dg.connect("sat", "y", "m35", "u");
    } else {
      dg.connect("pid", "u", "m35", "u");
    }
    dg.finalize();
  }
};

/// The saturated loop with a continuous PID as a switched affine system in
/// z = [position, velocity, integral, filter]; mode m is the saturation region.
struct SwitchedLoop {
  double r, tt;
  bool back_calc;
  /// u = K z + k0 r.
  Eigen::RowVector4d K{-(kKp + kKd / kTf), 0.0, kKi, -kKd / kTf};
  double k0 = kKp + kKd / kTf;

  void system(int m, Eigen::MatrixXd& M, Eigen::VectorXd& c) const {
    M = Eigen::MatrixXd::Zero(4, 4);
    c = Eigen::VectorXd::Zero(4);
    M(0, 1) = 1.0;
    M(1, 0) = kA1;
    M(1, 1) = kA2;
    if (m == 0) {
      M.row(1) += kB * K;
      c(1) = kB * k0 * r;
    } else {
      c(1) = kB * m * kUbar;
    }
    // İ = e (+ (m ū − u)/(ki T_t) when saturated, for back-calculation); e = r − z0.
    M(2, 0) = -1.0;
    c(2) = r;
    if (back_calc && m != 0) {
      const double g = 1.0 / (kKi * tt);
      M.row(2) -= g * K;
      c(2) += g * (m * kUbar - k0 * r);
    }
    M(3, 0) = -1.0 / kTf;
    M(3, 3) = -1.0 / kTf;
    c(3) = r / kTf;
  }
  double u(const Eigen::VectorXd& z) const { return K.dot(z) + k0 * r; }
  /// The saturation's guards in mode m (rising = leaving the region).
  double guard(int m, int g, const Eigen::VectorXd& z) const {
    return g == 0 ? Saturation::upper_edge(u(z), kUbar, m) : Saturation::lower_edge(u(z), kUbar, m);
  }

  /// Exact solution sampled at `grid`, and the switching instants.
  void solve(const std::vector<double>& grid, std::vector<Eigen::VectorXd>& out, std::vector<double>& switches) const {
    const double h = 2e-7;
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(4);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(4);
    int m = Saturation::select_mode(u(z), kUbar, 0);
    double t = 0.0;
    std::size_t next = 0;
    Eigen::MatrixXd M;
    Eigen::VectorXd c;
    system(m, M, c);
    const double t_end = grid.back();
    while (next < grid.size()) {
      const double t1 = std::min(t + h, t_end);
      const Eigen::VectorXd z1 = affine_flow(M, c, z, t1 - t, ones);
      int fired = -1;
      for (int g = 0; g < 2; ++g)
        if (guard(m, g, z) < 0 && guard(m, g, z1) >= 0) fired = g;
      double tn = t1;
      Eigen::VectorXd zn = z1;
      if (fired >= 0) {  // bisect to the crossing
        double lo = t, hi = t1;
        for (int it = 0; it < 80 && hi - lo > 1e-17; ++it) {
          const double mid = 0.5 * (lo + hi);
          (guard(m, fired, affine_flow(M, c, z, mid - t, ones)) >= 0 ? hi : lo) = mid;
        }
        tn = hi;
        zn = affine_flow(M, c, z, hi - t, ones);
      }
      while (next < grid.size() && grid[next] <= tn) {
        out.push_back(affine_flow(M, c, z, grid[next] - t, ones));
        ++next;
      }
      z = zn;
      t = tn;
      if (fired >= 0) {
        m = fired == 0 ? (m == 1 ? 0 : 1) : (m == -1 ? 0 : -1);
        system(m, M, c);
        switches.push_back(t);
      }
    }
  }
};

std::vector<double> grid_of(double t_end, double dt) {
  std::vector<double> g;
  for (int j = 0; j * dt < t_end * (1 - 1e-12); ++j) g.push_back(j * dt);
  g.push_back(t_end);
  return g;
}

class PidLoops : public ::testing::TestWithParam<SolverMethod> {};

// Continuous PID, linear loop: the closed loop [x; I; w] is LTI; compare with its
// matrix exponential, including the derivative kick u(0) = (kp + kd/tf) r.
TEST_P(PidLoops, ContinuousLoopMatchesClosedLoopExponential) {
  const double r = 1e-6, t_end = 1e-2;
  Loop loop(gains(), r, false);
  Trace tr;
  simulate(loop.dg, loop.dg.make_context(), t_end, 5e-5, tight(GetParam()), &tr);
  SwitchedLoop ref{r, 1.0, false};
  Eigen::MatrixXd M;
  Eigen::VectorXd c;
  ref.system(0, M, c);
  const Eigen::VectorXcd poles = M.eigenvalues();
  for (Eigen::Index i = 0; i < poles.size(); ++i) ASSERT_LT(poles(i).real(), 0.0);
  const auto& dg = loop.dg;
  const auto y = dg.signal("m35", "y"), u = dg.signal("pid", "u");
  const auto iI = static_cast<std::size_t>(dg.state_index("pid", "integral"));
  const auto iw = static_cast<std::size_t>(dg.state_index("pid", "filter"));
  ASSERT_EQ(tr.kind[0], SampleKind::Grid);
  EXPECT_NEAR(tr.sig[0][u.offset], (kKp + kKd / kTf) * r, 1e-15 * r);
  const Eigen::Vector4d scale(r, r * 1e3, r * 1e-3, r);
  const double u_peak = (kKp + kKd / kTf) * r;
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    const Eigen::VectorXd z = affine_flow(M, c, Eigen::VectorXd::Zero(4), tr.t[i], scale);
    EXPECT_NEAR(tr.sig[i][y.offset], z(0), 1e-7 * r) << "t = " << tr.t[i];
    EXPECT_NEAR(tr.x[i][iI], z(2), 1e-7 * r * 1e-2) << "t = " << tr.t[i];  // |I| peaks near 1e-8 m·s
    EXPECT_NEAR(tr.x[i][iw], z(3), 1e-7 * r) << "t = " << tr.t[i];
    EXPECT_NEAR(tr.sig[i][u.offset], ref.u(z), 1e-7 * u_peak) << "t = " << tr.t[i];
  }
}

// A pure integral controller (kp = kd = 0) has no direct feedthrough, so it may be
// evaluated before its inputs; its output must not read them. The loop
// ẋ = A x + B ki I, İ = r − x1 is LTI: compare with its exact flow.
TEST_P(PidLoops, IntegralOnlyLoopMatchesItsExactFlow) {
  const double r = 1e-6, t_end = 2e-2, ki = 300.0;
  PidConfig cfg;
  cfg.ki = ki;
  Loop loop(cfg, r, false);
  Trace tr;
  simulate(loop.dg, loop.dg.make_context(), t_end, 1e-4, tight(GetParam()), &tr);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(3, 3);
  M << 0, 1, 0, kA1, kA2, kB * ki, -1, 0, 0;
  const Eigen::Vector3d c(0, 0, r);
  const Eigen::Vector3d scale(r, r * 1e3, r * 1e-2);
  const auto y = loop.dg.signal("m35", "y");
  ASSERT_GT(tr.t.size(), 100u);
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    const Eigen::VectorXd z = affine_flow(M, c, Eigen::VectorXd::Zero(3), tr.t[i], scale);
    ASSERT_TRUE(std::isfinite(tr.sig[i][y.offset])) << "t = " << tr.t[i];
    EXPECT_NEAR(tr.sig[i][y.offset], z(0), 1e-7 * r) << "t = " << tr.t[i];
  }
}

// Sampled PID (20 kHz) on the plant: an independent recurrence with the plant
// discretised exactly under ZOH and the PID difference equations of pid.hpp.
TEST_P(PidLoops, SampledLoopMatchesZohRecurrence) {
  const double r = 1e-6, ts = 5e-5;
  const int n_ticks = 200;
  PidConfig cfg = gains();
  cfg.timing = PidTiming::Sampled;
  cfg.ts = ts;
  Loop loop(cfg, r, false);
  Trace tr;
  simulate(loop.dg, loop.dg.make_context(), n_ticks * ts, ts, tight(GetParam(), 1e-13, 1e-13), &tr);
  const auto m = model35_matrices();
  const Eigen::Vector2d scale(1e-6, 1e-3);
  const Eigen::MatrixXd Phi = scale.asDiagonal() *
                              (scale.cwiseInverse().asDiagonal() * m.A * scale.asDiagonal() * ts).exp() *
                              scale.cwiseInverse().asDiagonal();
  const Eigen::VectorXd Gam = affine_flow(m.A, m.B.col(0), Eigen::Vector2d::Zero(), ts, scale);  // ∫e^{Aτ}dτ B
  const double a = std::exp(-ts / kTf);
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  double I = 0, w = 0;
  const auto y = loop.dg.signal("m35", "y"), u = loop.dg.signal("pid", "u");
  ASSERT_EQ(tr.t.size(), static_cast<std::size_t>(n_ticks + 1));
  for (int k = 0; k <= n_ticks; ++k) {
    const double e = r - x(0);
    const double uk = kKp * e + kKi * I + kKd / kTf * (e - w);
    EXPECT_NEAR(tr.sig[static_cast<std::size_t>(k)][y.offset], x(0), 1e-9 * r) << "k = " << k;
    EXPECT_NEAR(tr.sig[static_cast<std::size_t>(k)][u.offset], uk, 1e-9 * (kKp + kKd / kTf) * r) << "k = " << k;
    if (k == 0) {
      EXPECT_EQ(tr.sig[0][u.offset], (kKp + kKd / kTf) * r);  // the kick
    }
    I += ts * e;
    w = a * w + (1 - a) * e;
    x = Phi * x + Gam * uk;
  }
}

// Saturated loop, continuous back-calculation and plain PID, against the piecewise-
// exact solution; back-calculation must wind up less (lower overshoot).
TEST_P(PidLoops, SaturatedLoopMatchesPiecewiseExactAndBackCalculationWindsUpLess) {
  const double r = 10e-6, t_end = 1e-2, dt = 1e-5;
  const double tt = std::sqrt(kKd / kKi);
  double overshoot[2] = {0, 0};
  for (int aw = 0; aw < 2; ++aw) {
    PidConfig cfg = gains();
    if (aw) {
      cfg.anti_windup = AntiWindup::BackCalculation;
      cfg.u_bar = kUbar;
      cfg.tracking_time = tt;
    }
    Loop loop(cfg, r, true);
    Trace tr;
    simulate(loop.dg, loop.dg.make_context(), t_end, dt, tight(GetParam()), &tr);
    SwitchedLoop ref{r, tt, aw == 1};
    const auto grid = grid_of(t_end, dt);
    std::vector<Eigen::VectorXd> zs;
    std::vector<double> sw;
    ref.solve(grid, zs, sw);
    ASSERT_GE(sw.size(), 1u);
    ASSERT_EQ(tr.sat_events.size(), sw.size()) << "aw = " << aw;
    for (std::size_t i = 0; i < sw.size(); ++i) EXPECT_NEAR(tr.sat_events[i], sw[i], 1e-9) << "switch " << i;
    const auto y = loop.dg.signal("m35", "y");
    std::size_t j = 0;
    double ymax = 0;
    for (std::size_t i = 0; i < tr.t.size(); ++i) {
      if (tr.kind[i] != SampleKind::Grid) continue;
      while (j < grid.size() && !same_instant(grid[j], tr.t[i])) ++j;
      ASSERT_LT(j, grid.size());
      EXPECT_NEAR(tr.sig[i][y.offset], zs[j](0), 1e-7 * r) << "aw = " << aw << ", t = " << tr.t[i];
      ymax = std::max(ymax, tr.sig[i][y.offset]);
    }
    overshoot[aw] = (ymax - r) / r;
  }
  EXPECT_GT(overshoot[0], 0.10);  // plain PID: about 15 %
  EXPECT_LT(overshoot[1], 0.7 * overshoot[0]);
}

// The sampled anti-windup laws against a recurrence with the saturation applied.
TEST_P(PidLoops, SampledAntiWindupMatchesRecurrence) {
  const double r = 12e-6, ts = 5e-5, tt = std::sqrt(kKd / kKi);  // near the reach 1.027 ū: long saturation
  const int n_ticks = 200;
  const auto m = model35_matrices();
  const Eigen::Vector2d scale(1e-6, 1e-3);
  const Eigen::MatrixXd Phi = scale.asDiagonal() *
                              (scale.cwiseInverse().asDiagonal() * m.A * scale.asDiagonal() * ts).exp() *
                              scale.cwiseInverse().asDiagonal();
  const Eigen::VectorXd Gam = affine_flow(m.A, m.B.col(0), Eigen::Vector2d::Zero(), ts, scale);
  const double a = std::exp(-ts / kTf);
  for (AntiWindup aw : {AntiWindup::None, AntiWindup::BackCalculation, AntiWindup::Conditional, AntiWindup::Clamping}) {
    PidConfig cfg = gains();
    cfg.timing = PidTiming::Sampled;
    cfg.ts = ts;
    cfg.anti_windup = aw;
    cfg.u_bar = kUbar;
    cfg.tracking_time = tt;
    Loop loop(cfg, r, true);
    Trace tr;
    simulate(loop.dg, loop.dg.make_context(), n_ticks * ts, ts, tight(GetParam(), 1e-13, 1e-13), &tr);
    const auto y = loop.dg.signal("m35", "y"), u = loop.dg.signal("pid", "u");
    Eigen::Vector2d x = Eigen::Vector2d::Zero();
    double I = 0, w = 0;
    int saturated = 0;
    for (int k = 0; k <= n_ticks; ++k) {
      const double e = r - x(0);
      const double lo = (-kUbar - kKp * e) / kKi, hi = (kUbar - kKp * e) / kKi;
      if (aw == AntiWindup::Clamping) {
        const double clamped = std::min(std::max(I, lo), hi);
        saturated += clamped != I;  // for clamping, count the ticks at which the clamp binds
        I = clamped;
      }
      const double uk = kKp * e + kKi * I + kKd / kTf * (e - w);
      const double us = std::min(std::max(uk, -kUbar), kUbar);
      if (aw != AntiWindup::Clamping) saturated += us != uk;
      const auto i = static_cast<std::size_t>(k);
      EXPECT_NEAR(tr.sig[i][y.offset], x(0), 1e-9 * r) << "aw " << static_cast<int>(aw) << ", k = " << k;
      EXPECT_NEAR(tr.sig[i][u.offset], uk, 1e-9 * std::abs(uk) + 1e-9 * r)
          << "aw " << static_cast<int>(aw) << ", k = " << k;
      if (aw == AntiWindup::BackCalculation)
        I += ts * (e + (us - uk) / (kKi * tt));
      else if (aw == AntiWindup::Conditional)
        I += ((uk > kUbar && e > 0) || (uk < -kUbar && e < 0)) ? 0.0 : ts * e;
      else if (aw == AntiWindup::Clamping) {
        const double clamped = std::min(std::max(I + ts * e, lo), hi);
        saturated += clamped != I + ts * e;
        I = clamped;
      } else
        I += ts * e;
      w = a * w + (1 - a) * e;
      x = Phi * x + Gam * us;
    }
    EXPECT_GT(saturated, 3) << "aw " << static_cast<int>(aw) << ": the test must exercise the limit";
  }
}

// Continuous conditional integration and clamping against a fine fixed-step RK4 of
// the loop in which the laws are applied directly (the integrator switch evaluated
// from the current values; for clamping, the projection after every step). The
// reference is first-order accurate across the switches, hence the tolerance.
TEST_P(PidLoops, ContinuousConditionalAndClampingMatchFineRk4) {
  const double r = 10e-6, t_end = 5e-3, dt = 1e-4;
  for (AntiWindup aw : {AntiWindup::Conditional, AntiWindup::Clamping}) {
    PidConfig cfg = gains();
    cfg.anti_windup = aw;
    cfg.u_bar = kUbar;
    Loop loop(cfg, r, true);
    Trace tr;
    simulate(loop.dg, loop.dg.make_context(), t_end, dt, tight(GetParam()), &tr);
    // RK4 on z = [x1, x2, I, w]; for clamping I is the effective integral.
    const double h = 2e-9;
    const auto uc = [&](const Eigen::Vector4d& z) {
      const double e = r - z(0);
      return kKp * e + kKi * z(2) + kKd / kTf * (e - z(3));
    };
    const auto f = [&](const Eigen::Vector4d& z) {
      const double e = r - z(0), u = uc(z), us = std::min(std::max(u, -kUbar), kUbar);
      Eigen::Vector4d dz;
      dz << z(1), kA1 * z(0) + kA2 * z(1) + kB * us, e, (e - z(3)) / kTf;
      if (aw == AntiWindup::Conditional && ((u > kUbar && e > 0) || (u < -kUbar && e < 0))) dz(2) = 0.0;
      return dz;
    };
    const auto project = [&](Eigen::Vector4d& z) {
      const double e = r - z(0);
      z(2) = std::min(std::max(z(2), (-kUbar - kKp * e) / kKi), (kUbar - kKp * e) / kKi);
    };
    // The law must switch: conditional holds from t = 0 (kick into +ū with e > 0) and
    // releases when the command leaves the limit; clamping clamps and releases.
    if (aw == AntiWindup::Conditional) {
      EXPECT_EQ(tr.d[0][static_cast<std::size_t>(loop.dg.discrete_index("pid", "hold"))], 1.0);
      EXPECT_GE(tr.pid_events.size(), 1u);
    } else {
      EXPECT_GE(tr.pid_events.size(), 2u);
    }
    Eigen::Vector4d z = Eigen::Vector4d::Zero();
    if (aw == AntiWindup::Clamping) project(z);
    const auto y = loop.dg.signal("m35", "y"), u = loop.dg.signal("pid", "u");
    const auto iw = static_cast<std::size_t>(loop.dg.state_index("pid", "filter"));
    long step = 0;
    for (std::size_t i = 0; i < tr.t.size(); ++i) {
      if (tr.kind[i] != SampleKind::Grid) {
        if (aw == AntiWindup::Clamping) {  // v = kp e + ki I_eff = u − D stays within ±ū
          const double e = r - tr.sig[i][y.offset];
          const double v = tr.sig[i][u.offset] - kKd / kTf * (e - tr.x[i][iw]);
          EXPECT_LE(std::abs(v), kUbar * (1 + 1e-9)) << "t = " << tr.t[i];
        }
        continue;
      }
      const long target = std::lround(tr.t[i] / h);
      for (; step < target; ++step) {
        const Eigen::Vector4d k1 = f(z), k2 = f(z + h / 2 * k1), k3 = f(z + h / 2 * k2), k4 = f(z + h * k3);
        z += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
        if (aw == AntiWindup::Clamping) project(z);
      }
      EXPECT_NEAR(tr.sig[i][y.offset], z(0), 1e-5 * r) << "aw " << static_cast<int>(aw) << ", t = " << tr.t[i];
      if (aw == AntiWindup::Clamping) {
        const double e = r - tr.sig[i][y.offset];
        const double v = tr.sig[i][u.offset] - kKd / kTf * (e - tr.x[i][iw]);
        EXPECT_LE(std::abs(v), kUbar * (1 + 1e-9)) << "t = " << tr.t[i];
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, PidLoops,
                         ::testing::Values(SolverMethod::cvode, SolverMethod::odeint, SolverMethod::exact));

// The conditional law's own mode logic, driven by hand: saturated at +ū, the
// integrator holds exactly while e > 0, and "error_sign" watches the next change.
TEST(Pid, ConditionalIntegrationModeLogic) {
  PidConfig cfg = gains();
  cfg.anti_windup = AntiWindup::Conditional;
  cfg.u_bar = kUbar;
  Pid pid("pid", cfg);
  ASSERT_EQ(pid.guards().size(), 3u);
  EXPECT_EQ(pid.guards()[2].name, "error_sign");
  const int off[] = {0, 1}, w[] = {1, 1};
  std::vector<double> x{0.02 / kKi, 0.0}, d{1.0, 0.0}, g(3), dx(2);  // ki I = 20 µm: saturated
  for (double e : {-1e-7, 1e-7}) {
    const std::vector<double> sig{e, 0.0};  // r, y
    Inputs in(sig.data(), off, w, 2);
    d = {1.0, 0.0};
    pid.refresh_modes(0.0, x, d, in);
    EXPECT_EQ(d[0], 1.0);
    EXPECT_EQ(d[1], e > 0 ? 1.0 : 0.0) << "e = " << e;  // hold only while e drives further up
    pid.derivatives(0.0, x, d, in, dx);
    EXPECT_EQ(dx[0], e > 0 ? 0.0 : e);
    pid.guard_values(0.0, x, d, in, g);
    EXPECT_LT(g[2], 0.0);  // rising = e changes sign
    EXPECT_EQ(std::abs(g[2]), std::abs(e));
    pid.on_guard(2, 1, 0.0, x, d, in);
    EXPECT_EQ(d[1], e > 0 ? 0.0 : 1.0);
  }
  // Linear region: the error_sign guard is idle and the integrator runs.
  const std::vector<double> sig{1e-7, 0.0};
  Inputs in(sig.data(), off, w, 2);
  x = {0.0, 0.0};
  d = {1.0, 1.0};
  pid.refresh_modes(0.0, x, d, in);
  EXPECT_EQ(d[0], 0.0);
  EXPECT_EQ(d[1], 0.0);
  pid.guard_values(0.0, x, d, in, g);
  EXPECT_EQ(g[2], -1.0);
}

TEST(Pid, PortsStatesAndValidation) {
  Pid plain("p", gains());
  EXPECT_EQ(plain.kind(), "pid");
  ASSERT_EQ(plain.states().size(), 2u);
  EXPECT_EQ(plain.states()[0].name, "integral");
  EXPECT_DOUBLE_EQ(plain.states()[0].typical, 1e-6 / kKi);
  EXPECT_EQ(plain.states()[1].name, "filter");
  EXPECT_TRUE(plain.direct_feedthrough(0));
  PidConfig pi = gains();
  pi.kd = 0;
  pi.tf = 0;
  EXPECT_EQ(Pid("pi", pi).states().size(), 1u);
  PidConfig s = gains();
  s.timing = PidTiming::Sampled;
  s.ts = 5e-5;
  Pid sampled("s", s);
  EXPECT_EQ(sampled.sample_period(), 5e-5);
  EXPECT_TRUE(sampled.states().empty());
  EXPECT_FALSE(sampled.direct_feedthrough(0));
  EXPECT_DOUBLE_EQ(sampled.filter_pole(), std::exp(-5e-5 / kTf));
  PidConfig cl = gains();
  cl.anti_windup = AntiWindup::Clamping;
  cl.u_bar = kUbar;
  Pid clamp("c", cl);
  EXPECT_EQ(clamp.kind(), "pid_aw");
  EXPECT_EQ(clamp.inputs().size(), 3u);
  EXPECT_EQ(clamp.inputs()[2].name, "ydot");

  PidConfig bad = gains();
  bad.kd = -1e-4;
  expect_message([&] { Pid("pidA", bad); }, {"pid block 'pidA'", "parameter kd = -0.0001 s", "kd >= 0"});
  bad = gains();
  bad.tf = 0;
  expect_message([&] { Pid("pidB", bad); }, {"'pidB'", "parameter tf = 0 s", "tf > 0 when kd > 0"});
  bad = gains();
  bad.anti_windup = AntiWindup::BackCalculation;
  bad.u_bar = kUbar;
  expect_message([&] { Pid("pidC", bad); }, {"pid_aw block 'pidC'", "parameter tracking_time = 0 s"});
  bad.tracking_time = 1e-3;
  bad.u_bar = -1;
  expect_message([&] { Pid("pidD", bad); }, {"'pidD'", "parameter u_bar = -1 m"});
  bad.u_bar = kUbar;
  bad.ki = 0;
  expect_message([&] { Pid("pidE", bad); }, {"'pidE'", "parameter ki = 0 1/s", "ki > 0 for pid_aw"});
  bad = gains();
  bad.timing = PidTiming::Sampled;
  expect_message([&] { Pid("pidF", bad); }, {"'pidF'", "parameter ts = 0 s"});
  bad.ts = 1e-4;
  bad.anti_windup = AntiWindup::BackCalculation;
  bad.u_bar = kUbar;
  bad.tracking_time = 4e-5;
  expect_message([&] { Pid("pidG", bad); }, {"'pidG'", "tracking_time = 4e-05 s", "ts/2"});
  const PidConfig p53 = paper_pid53();
  EXPECT_EQ(p53.kp, 0.42);
  EXPECT_EQ(p53.ki, 17.5);
  EXPECT_EQ(p53.kd, 7e-5);
  EXPECT_EQ(p53.tf, 6.36e-5);
}

}  // namespace

}  // namespace test_pid
