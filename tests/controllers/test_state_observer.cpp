// The sampled state observer against independent references: closed-form and
// numerically integrated ZOH matrices, the Riccati equation and its difference
// recursion, the designed pole locations, and simulated loops (noise-free error
// decay, seeded-noise error covariance).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "controllers/state_observer.hpp"
#include "controllers/test_helpers.hpp"
#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/random.hpp"
#include "core/simulator.hpp"
#include "models/dsp.hpp"
#include "models/paper_plants.hpp"
#include "models/sensor.hpp"
#include "models/waveform.hpp"

namespace test_state_observer {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using pztsim::test::MatrixNear;
using cplx = std::complex<double>;

namespace {

constexpr double kTs = 1.0 / 20e3;  // s, the DSP and ADC rate

StateSpaceModel model(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C) {
  return {A, B, C, MatrixXd::Zero(1, 1)};
}

// ---------------------------------------------------------------------------
// ZOH discretisation

// ẋ = A x + B u over [0, Ts] by classical RK4 in long double with `steps` substeps:
// column i of Ad from x(0) = e_i, u = 0; Bd from x(0) = 0, u = 1.
using MatL = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
ZohDiscretisation rk4_zoh(const MatrixXd& A, const MatrixXd& B, double ts, int steps) {
  const Eigen::Index n = A.rows();
  const MatL Al = A.cast<long double>();
  const MatL Bl = B.cast<long double>();
  const long double h = static_cast<long double>(ts) / steps;
  // Columns 0..n−1: homogeneous responses; column n: forced response.
  MatL X = MatL::Zero(n, n + 1);
  X.leftCols(n) = MatL::Identity(n, n);
  MatL U = MatL::Zero(n, n + 1);
  U.col(n) = Bl;  // the constant input term of the last column
  const auto f = [&](const MatL& Y) -> MatL { return Al * Y + U; };
  for (int s = 0; s < steps; ++s) {
    const MatL k1 = f(X);
    const MatL k2 = f(X + 0.5L * h * k1);
    const MatL k3 = f(X + 0.5L * h * k2);
    const MatL k4 = f(X + h * k3);
    X += (h / 6.0L) * (k1 + 2.0L * k2 + 2.0L * k3 + k4);
  }
  return {X.leftCols(n).cast<double>(), X.col(n).cast<double>()};
}

// Double integrator ẍ = b u: Ad = [1 Ts; 0 1], Bd = b [Ts²/2; Ts].
// First-order lag τ ẋ = u − x: Ad = e^{−Ts/τ}, Bd = 1 − e^{−Ts/τ}.
// Model (35) (underdamped, A = [0 1; −ω²; −2σ]): Ad = e^{−σT} [c + σ s/ω_d, s/ω_d;
// −ω² s/ω_d, c − σ s/ω_d] (c = cos ω_d T, s = sin ω_d T), Bd = A⁻¹ (Ad − I) B.
TEST(StateObserver, ZohMatchesClosedForms) {
  {
    const double b = 3.7e5;
    const MatrixXd A = (MatrixXd(2, 2) << 0, 1, 0, 0).finished();
    const MatrixXd B = (MatrixXd(2, 1) << 0, b).finished();
    const auto z = zoh_discretise(A, B, kTs);
    const MatrixXd Ad = (MatrixXd(2, 2) << 1, kTs, 0, 1).finished();
    const MatrixXd Bd = (MatrixXd(2, 1) << b * kTs * kTs / 2, b * kTs).finished();
    EXPECT_TRUE(MatrixNear(z.Ad, Ad, 1e-14, 1e-18));
    EXPECT_TRUE(MatrixNear(z.Bd, Bd, 1e-14));
  }
  {
    for (double tau : {8e-4, 3.2e-5, 1e-6}) {
      const auto z = zoh_discretise(MatrixXd::Constant(1, 1, -1 / tau), MatrixXd::Constant(1, 1, 1 / tau), kTs);
      EXPECT_NEAR(z.Ad(0, 0), std::exp(-kTs / tau), 1e-13 * std::exp(-kTs / tau)) << tau;
      EXPECT_NEAR(z.Bd(0, 0), -std::expm1(-kTs / tau), 1e-14) << tau;
    }
  }
  {
    const StateSpaceModel m = model35_matrices();
    const double w2 = -kPaperA1, sig = -kPaperA2 / 2, wd = std::sqrt(w2 - sig * sig);
    const double e = std::exp(-sig * kTs), c = std::cos(wd * kTs), s = std::sin(wd * kTs);
    const MatrixXd Ad = (MatrixXd(2, 2) << e * (c + sig * s / wd), e * s / wd,  //
                         -e * w2 * s / wd, e * (c - sig * s / wd))
                            .finished();
    const MatrixXd Bd = m.A.fullPivLu().solve((Ad - MatrixXd::Identity(2, 2)) * m.B);
    const auto z = zoh_discretise(m.A, m.B, kTs);
    EXPECT_TRUE(MatrixNear(z.Ad, Ad, 1e-13));
    EXPECT_TRUE(MatrixNear(z.Bd, Bd, 1e-11));  // Ad − I loses ~3 digits in the reference
    std::printf("[ model35 ZOH ] max rel. diff Ad %.3g, Bd %.3g\n",
                ((z.Ad - Ad).cwiseAbs().array() / Ad.cwiseAbs().array()).maxCoeff(),
                ((z.Bd - Bd).cwiseAbs().array() / Bd.cwiseAbs().array()).maxCoeff());
  }
}

TEST(StateObserver, ZohMatchesHighAccuracyIntegration) {
  struct Case {
    const char* name;
    StateSpaceModel m;
  };
  const std::vector<Case> cases = {{"model35", model35_matrices()}, {"plant1", plant1_matrices()}};
  for (const auto& c : cases) {
    const auto z = zoh_discretise(c.m.A, c.m.B, kTs);
    const auto ref = rk4_zoh(c.m.A, c.m.B, kTs, 20000);
    const double sa = ref.Ad.cwiseAbs().maxCoeff(), sb = ref.Bd.cwiseAbs().maxCoeff();
    EXPECT_TRUE(MatrixNear(z.Ad, ref.Ad, 1e-11, 1e-13 * sa)) << c.name;
    EXPECT_TRUE(MatrixNear(z.Bd, ref.Bd, 1e-11, 1e-13 * sb)) << c.name;
    std::printf("[ %s ZOH vs RK4 ] max |diff| / max|entry|: Ad %.3g, Bd %.3g\n", c.name,
                (z.Ad - ref.Ad).cwiseAbs().maxCoeff() / sa, (z.Bd - ref.Bd).cwiseAbs().maxCoeff() / sb);
  }
}

// ---------------------------------------------------------------------------
// Kalman design: the Riccati equation

// One step of the Riccati difference equation (a-priori covariance).
MatrixXd riccati_step(const MatrixXd& Ad, const MatrixXd& C, const MatrixXd& Qd, double r, const MatrixXd& P) {
  const MatrixXd PCt = P * C.transpose();
  const double s = (C * PCt)(0, 0) + r;
  const MatrixXd next = Ad * (P - PCt * PCt.transpose() / s) * Ad.transpose() + Qd;
  return 0.5 * (next + next.transpose());
}

double dare_relative_residual(const MatrixXd& Ad, const MatrixXd& C, const MatrixXd& Qd, double r,
                              const MatrixXd& P) {
  const MatrixXd APA = Ad * P * Ad.transpose();
  const MatrixXd APC = Ad * P * C.transpose();
  const double s = (C * P * C.transpose())(0, 0) + r;
  const MatrixXd corr = APC * APC.transpose() / s;
  return (APA - corr + Qd - P).norm() / (P.norm() + APA.norm() + corr.norm() + Qd.norm());
}

// The same residual after scaling the states to unit prior variance, so that the
// small (position) entries are checked as strictly as the large (velocity) ones.
double dare_scaled_residual(const MatrixXd& Ad, const MatrixXd& C, const MatrixXd& Qd, double r, const MatrixXd& P) {
  const VectorXd d = P.diagonal().cwiseSqrt();
  const VectorXd di = d.cwiseInverse();
  return dare_relative_residual(di.asDiagonal() * Ad * d.asDiagonal(), C * d.asDiagonal(),
                                di.asDiagonal() * Qd * di.asDiagonal(), r, di.asDiagonal() * P * di.asDiagonal());
}

struct KalmanCase {
  const char* name;
  StateSpaceModel m;
  double q, r;
};

std::vector<KalmanCase> kalman_cases() {
  const MatrixXd A2 = (MatrixXd(2, 2) << 0, 1, 0, 0).finished();
  const MatrixXd B2 = (MatrixXd(2, 1) << 0, 1.1409e6).finished();
  const MatrixXd C2 = (MatrixXd(1, 2) << 1, 0).finished();
  return {
      {"model35", model35_matrices(), 1e-14, 4.7e-9 * 4.7e-9},
      {"model35 low q", model35_matrices(), 1e-18, 4.7e-9 * 4.7e-9},
      {"double integrator", model(A2, B2, C2), 1e-16, 4.7e-9 * 4.7e-9},
  };
}

TEST(StateObserver, KalmanSolvesRiccatiEquationAndEqualsRecursionLimit) {
  for (const auto& c : kalman_cases()) {
    StateObserverOptions o;
    o.design = ObserverDesign::Kalman;
    o.q = c.q;
    o.r = c.r;
    const StateObserver obs("obs", c.m, kTs, o);
    const MatrixXd& Ad = obs.Ad();
    const MatrixXd& C = c.m.C;
    const MatrixXd Qd = c.q * obs.Bd() * obs.Bd().transpose();
    const MatrixXd& P = obs.P();

    const double res = dare_relative_residual(Ad, C, Qd, c.r, P);
    const double res_scaled = dare_scaled_residual(Ad, C, Qd, c.r, P);
    EXPECT_LE(res, 1e-10) << c.name;
    EXPECT_LE(res_scaled, 1e-10) << c.name;
    EXPECT_TRUE(pztsim::test::is_positive_definite(P)) << c.name;

    // Second method: iterate the difference equation from P0 = 0 to its fixed point.
    MatrixXd Pk = MatrixXd::Zero(Ad.rows(), Ad.rows());
    int iters = 0;
    for (; iters < 2000000; ++iters) {
      const MatrixXd next = riccati_step(Ad, C, Qd, c.r, Pk);
      const VectorXd dd = next.diagonal().cwiseSqrt().cwiseInverse();
      const double change = (dd.asDiagonal() * (next - Pk) * dd.asDiagonal()).cwiseAbs().maxCoeff();
      Pk = next;
      if (iters > 10 && change < 1e-15) break;
    }
    EXPECT_TRUE(MatrixNear(P, Pk, 1e-9)) << c.name << " after " << iters << " iterations";

    // The gain from P and a stable error dynamics (I − M C) Ad.
    const double s = (C * P * C.transpose())(0, 0) + c.r;
    const MatrixXd M = P * C.transpose() / s;
    EXPECT_TRUE(MatrixNear(obs.M(), M, 1e-12)) << c.name;
    const MatrixXd Phi = (MatrixXd::Identity(Ad.rows(), Ad.rows()) - M * C) * Ad;
    const double rad = Eigen::EigenSolver<MatrixXd>(Phi).eigenvalues().cwiseAbs().maxCoeff();
    EXPECT_LT(rad, 1.0) << c.name;
    std::printf("[ %s ] DARE residual %.3g (scaled %.3g), recursion: %d iterations, max rel. diff %.3g, "
                "spectral radius of (I-MC)Ad %.6f\n",
                c.name, res, res_scaled, iters,
                ((P - Pk).cwiseAbs().array() / Pk.cwiseAbs().array()).maxCoeff(), rad);
  }
}

// ---------------------------------------------------------------------------
// Luenberger design: pole placement

// Sorts by real part, then imaginary part, for pairing eigenvalues with targets.
std::vector<cplx> sorted(std::vector<cplx> v) {
  std::sort(v.begin(), v.end(), [](cplx a, cplx b) {
    if (std::abs(a.real() - b.real()) > 1e-12) return a.real() < b.real();
    return a.imag() < b.imag();
  });
  return v;
}

void expect_poles(const MatrixXd& Phi, std::vector<cplx> expected, double tol, const std::string& what) {
  Eigen::EigenSolver<MatrixXd> es(Phi);
  std::vector<cplx> got;
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) got.push_back(es.eigenvalues()(i));
  got = sorted(got);
  expected = sorted(expected);
  ASSERT_EQ(got.size(), expected.size()) << what;
  double worst = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_LE(std::abs(got[i] - expected[i]), tol) << what << ": eigenvalue " << got[i] << " vs " << expected[i];
    worst = std::max(worst, std::abs(got[i] - expected[i]));
  }
  std::printf("[ %s ] max |eig - exp(s Ts)| = %.3g\n", what.c_str(), worst);
}

TEST(StateObserver, LuenbergerPlacesErrorPolesAtExpSTs) {
  const StateSpaceModel m35 = model35_matrices();
  struct Case {
    double f_hz, zeta;
  };
  for (const Case c : {Case{1000, 0.7}, Case{300, 0.3}, Case{2500, 1.6}}) {
    StateObserverOptions o;
    o.design = ObserverDesign::Luenberger;
    o.omega_o = 2 * std::numbers::pi * c.f_hz;
    o.zeta_o = c.zeta;
    const StateObserver obs("obs", m35, kTs, o);
    const double w = o.omega_o, z = c.zeta;
    const cplx root = std::sqrt(cplx(z * z - 1.0, 0.0));
    const std::vector<cplx> zs = {std::exp((-z * w + w * root) * kTs), std::exp((-z * w - w * root) * kTs)};
    const MatrixXd Phi = (MatrixXd::Identity(2, 2) - obs.M() * m35.C) * obs.Ad();
    expect_poles(Phi, zs, 1e-9, "model35 f_o = " + std::to_string(c.f_hz) + " Hz, zeta_o = " + std::to_string(z));
  }
  // Third order (plant (1) reduced to three lags) with explicit poles.
  {
    const MatrixXd A = (MatrixXd(3, 3) << -1250, 0, 0, 1250, -1250, 0, 0, 31250, -31250).finished();
    const MatrixXd B = (MatrixXd(3, 1) << 1250, 0, 0).finished();
    const MatrixXd C = (MatrixXd(1, 3) << 0, 0, 1).finished();
    StateObserverOptions o;
    o.design = ObserverDesign::Luenberger;
    o.poles = {cplx(-4000, 3000), cplx(-6000, 0), cplx(-4000, -3000)};
    const StateObserver obs("obs", model(A, B, C), kTs, o);
    std::vector<cplx> zs;
    for (cplx s : o.poles) zs.push_back(std::exp(s * kTs));
    const MatrixXd Phi = (MatrixXd::Identity(3, 3) - obs.M() * C) * obs.Ad();
    expect_poles(Phi, zs, 1e-9, "third-order lag cascade, explicit poles");
  }
}

// ---------------------------------------------------------------------------
// Simulated loops

struct LoopRecorder : Observer {
  std::vector<SignalRef> refs;
  std::vector<double> t;
  std::vector<std::vector<double>> v;  // one row per sample, the signals concatenated
  void sample(const Diagram&, const Context& c, SampleKind) override {
    t.push_back(c.t);
    std::vector<double> row;
    for (const auto& r : refs)
      for (int i = 0; i < r.width; ++i) row.push_back(c.signals[r.offset + i]);
    v.push_back(std::move(row));
  }
};

DspParams dac_params() {
  DspParams p;
  p.f_sample = 1.0 / kTs;
  p.bits = 32;  // a fine DAC; the observer reads the held value the plant gets anyway
  p.u_min = -1e-4;
  p.u_max = 1e-4;
  p.delay_samples = 1;
  p.unit = "m";
  return p;
}

SensorParams sensor_params(double sigma, double f_s) {
  SensorParams p;
  p.f_s = f_s;  // far above the loop: the design model has no sensor lag
  p.f_adc = 1.0 / kTs;
  p.sigma = sigma;
  p.bits = 32;  // quantisation step 4.7e-14 m: negligible against σ
  p.range_min = -1e-4;
  p.range_max = 1e-4;
  p.seed = 2011;
  return p;
}

// Noise-free, plant = design model: e_k = x(t_k) − x̂_k obeys e_k = Φ e_{k−1}, so by
// Cayley–Hamilton every component satisfies the designed characteristic recurrence
//   e_{k+2} − (z1 + z2) e_{k+1} + z1 z2 e_k = 0,  z_{1,2} = exp(s_{1,2} Ts),
// independently of M and of the command (which moves the plant through the DAC: a
// one-sample slip of u_{k−1} would break the recurrence while the command moves).
TEST(StateObserver, NoiseFreeLoopErrorDecaysWithTheDesignedPoles) {
  StateObserverOptions o;
  o.design = ObserverDesign::Luenberger;
  o.omega_o = 2 * std::numbers::pi * 1000;
  o.zeta_o = 0.7;

  Diagram dg;
  SineParams sp;
  sp.amplitude = 2e-6;
  sp.frequency_hz = 300;
  sp.unit = "m";
  dg.add(std::make_shared<Sine>("cmd", sp));
  dg.add(std::make_shared<DspDac>("dac", dac_params()));
  dg.add(std::make_shared<Model35>("plant"));
  dg.add(std::make_shared<Sensor>("sensor", sensor_params(0.0, 1e10)));
  dg.add(std::make_shared<StateObserver>("obs", model35_matrices(), kTs, o));
  dg.connect("cmd", "y", "dac", "u");
  dg.connect("dac", "u_held", "plant", "u");
  dg.connect("plant", "y", "sensor", "y");
  dg.connect("sensor", "y_meas", "obs", "y");
  dg.connect("dac", "u_held", "obs", "u");
  dg.finalize();

  Context ctx = dg.make_context();
  const double x0 = 1e-6, v0 = -2e-3;  // m, m/s: an initial state the observer does not know
  ctx.x[static_cast<std::size_t>(dg.state_index("plant", "position"))] = x0;
  ctx.x[static_cast<std::size_t>(dg.state_index("plant", "velocity"))] = v0;
  ctx.x[static_cast<std::size_t>(dg.state_index("sensor", "y_f"))] = x0;

  LoopRecorder rec;
  rec.refs = {dg.signal("plant", "x"), dg.signal("obs", "x"), dg.signal("obs", "y_hat")};
  SolverOptions so;
  so.rtol = 1e-12;
  so.atol_scale = 1e-10;
  const int K = 200;
  simulate(dg, ctx, K * kTs, kTs, so, &rec);
  ASSERT_GE(rec.t.size(), static_cast<std::size_t>(K));

  const double w = o.omega_o, z = o.zeta_o, wd = w * std::sqrt(1 - z * z);
  const double sum = 2 * std::exp(-z * w * kTs) * std::cos(wd * kTs), prod = std::exp(-2 * z * w * kTs);
  std::vector<double> ep, ev;  // errors at t_k = k Ts (sample k is taken after tick k)
  double plant_max = 0;
  for (int k = 0; k < K; ++k) {
    const auto& r = rec.v[static_cast<std::size_t>(k)];
    ASSERT_NEAR(rec.t[static_cast<std::size_t>(k)], k * kTs, 1e-12);
    ep.push_back(r[0] - r[2]);
    ev.push_back(r[1] - r[3]);
    EXPECT_EQ(r[4], r[2]);  // y_hat = C x̂ with C = [1 0]
    if (k >= K / 2) plant_max = std::max(plant_max, std::abs(r[0]));
  }
  const auto maxabs = [](const std::vector<double>& e, int from, int to) {
    double m = 0;
    for (int k = from; k < to; ++k) m = std::max(m, std::abs(e[static_cast<std::size_t>(k)]));
    return m;
  };
  const double ep_max = maxabs(ep, 0, K), ev_max = maxabs(ev, 0, K);
  double worst_p = 0, worst_v = 0;
  for (int k = 0; k + 2 < K; ++k) {
    const auto i = static_cast<std::size_t>(k);
    worst_p = std::max(worst_p, std::abs(ep[i + 2] - sum * ep[i + 1] + prod * ep[i]) / ep_max);
    worst_v = std::max(worst_v, std::abs(ev[i + 2] - sum * ev[i + 1] + prod * ev[i]) / ev_max);
  }
  const double tail_p = maxabs(ep, K - 50, K), tail_v = maxabs(ev, K - 50, K);
  std::printf("[ noise-free loop ] plant |x| (second half) up to %.3g m; max |e|: %.3g m, %.3g m/s; recurrence residual "
              "(rel. to max |e|): position %.3g, velocity %.3g; last 50 samples max |e|: %.3g m, %.3g m/s; "
              "|z|^150 = %.3g\n",
              plant_max, ep_max, ev_max, worst_p, worst_v, tail_p, tail_v, std::pow(prod, 75.0));
  EXPECT_GT(plant_max, 1e-7);  // the command really moves the plant (the start has decayed)
  EXPECT_GT(ep_max, 1e-7);     // and the observer really starts wrong
  EXPECT_LE(worst_p, 1e-6);
  EXPECT_LE(worst_v, 1e-6);
  // Converged: after 150 samples (|z|^150 ≈ 5e-15) only the integration error of the
  // plant (rtol 1e-12) and the 16 ps sensor lag are left, ~1e-8 of the initial error.
  EXPECT_LE(tail_p, 1e-6 * ep_max);
  EXPECT_LE(tail_v, 1e-6 * ev_max);
}

/// Held input with a seeded disturbance: at tick k, u_applied = u(t_k) + √q · n_k,
/// n_k = RandomStream(seed, 0, stream).normal(k), held over [t_k, t_{k+1}).
class DisturbedHold : public Block {
 public:
  DisturbedHold(std::string n, double ts, double q, std::uint64_t seed, std::uint64_t stream)
      : Block(std::move(n)), sd_(std::sqrt(q)), rng_(seed, 0, stream) {
    declare_sample_period(ts);
    declare_input({"u", 1, "m"});
    declare_output({"u_applied", 1, "m"});
    declare_discrete({"held", "m", 0.0});
  }
  std::string kind() const override { return "test_disturbed_hold"; }
  bool direct_feedthrough(int) const override { return false; }
  void outputs(double, ConstVec, ConstVec d, const Inputs&, MutVec y) const override { y[0] = d[0]; }
  EventEffect on_tick(std::int64_t k, double, MutVec, MutVec d, const Inputs& u) const override {
    d[0] = u.scalar(0) + sd_ * rng_.normal(static_cast<std::uint64_t>(k));
    return {true, false};
  }

 private:
  double sd_;
  RandomStream rng_;
};

// Seeded input disturbance (variance q per sample, held) and sensor noise (σ² = r):
// the plant is exactly the Kalman filter's noise model, so in steady state the error
// e_k = x(t_k) − x̂_k has covariance P⁺ = (I − M C) P. The sample covariance over N
// samples is compared entrywise with a tolerance of 4.5 standard errors from
// Bartlett's formula for a stationary Gaussian sequence,
//   Var(Ĉ_ab) ≈ (1/N) Σ_h [γ_aa(h) γ_bb(h) + γ_ab(h) γ_ba(h)],
//   γ(h) = Cov(e_{k+h}, e_k) = Φ^h P⁺ (h ≥ 0), γ(−h) = γ(h)ᵀ,
// since e_{k+1} = Φ e_k + (I − MC) Bd w_k − M v_{k+1} with the noises independent
// of e_k.
struct CovarianceCheck {
  MatrixXd sample, predicted, z;  ///< Ĉ, P⁺, (Ĉ − P⁺)/SE entrywise
  VectorXd mean, z_mean;
  MatrixXd se;
  double radius = 0;
};

CovarianceCheck covariance_run(std::uint64_t seed, int burn_in, int N, double sigma, double q) {
  StateObserverOptions o;
  o.design = ObserverDesign::Kalman;
  o.q = q;
  o.r = sigma * sigma;

  auto obs = std::make_shared<StateObserver>("obs", model35_matrices(), kTs, o);
  Diagram dg;
  SineParams sp;
  sp.amplitude = 1e-6;
  sp.frequency_hz = 150;
  sp.unit = "m";
  SensorParams sen = sensor_params(sigma, 1e10);
  sen.seed = seed;
  dg.add(std::make_shared<Sine>("cmd", sp));
  dg.add(std::make_shared<DspDac>("dac", dac_params()));
  dg.add(std::make_shared<DisturbedHold>("disturbance", kTs, q, seed, 1));
  dg.add(std::make_shared<Model35>("plant"));
  dg.add(std::make_shared<Sensor>("sensor", sen));
  dg.add(obs);
  dg.connect("cmd", "y", "dac", "u");
  dg.connect("dac", "u_held", "disturbance", "u");
  dg.connect("disturbance", "u_applied", "plant", "u");
  dg.connect("plant", "y", "sensor", "y");
  dg.connect("sensor", "y_meas", "obs", "y");
  dg.connect("dac", "u_held", "obs", "u");  // the observer knows the command, not w
  dg.finalize();

  LoopRecorder rec;
  rec.refs = {dg.signal("plant", "x"), dg.signal("obs", "x")};
  simulate(dg, dg.make_context(), (burn_in + N) * kTs, kTs, SolverOptions{}, &rec);
  EXPECT_GE(rec.t.size(), static_cast<std::size_t>(burn_in + N));

  CovarianceCheck c;
  c.sample = MatrixXd::Zero(2, 2);
  c.mean = VectorXd::Zero(2);
  for (int k = burn_in; k < burn_in + N; ++k) {
    const auto& r = rec.v[static_cast<std::size_t>(k)];
    const VectorXd e = (VectorXd(2) << r[0] - r[2], r[1] - r[3]).finished();
    c.sample += e * e.transpose();  // the mean is known (0): second moments
    c.mean += e;
  }
  c.sample /= N;
  c.mean /= N;

  c.predicted = obs->P_post();
  const MatrixXd& Pp = c.predicted;
  const MatrixXd Phi = (MatrixXd::Identity(2, 2) - obs->M() * model35_matrices().C) * obs->Ad();
  c.radius = Eigen::EigenSolver<MatrixXd>(Phi).eigenvalues().cwiseAbs().maxCoeff();
  // Bartlett sums, truncated where Φ^h has decayed below 1e-12.
  MatrixXd var = MatrixXd::Zero(2, 2);
  VectorXd var_mean = VectorXd::Zero(2);
  MatrixXd Ph = MatrixXd::Identity(2, 2);
  for (int h = 0; h < 100000; ++h) {
    const MatrixXd g = Ph * Pp;  // γ(h)
    // γ(−h) = γ(h)ᵀ gives the same products as +h: weight 2 for h > 0.
    const double wgt = h == 0 ? 1.0 : 2.0;
    for (int a = 0; a < 2; ++a) {
      var_mean(a) += wgt * g(a, a);
      for (int b = 0; b < 2; ++b) var(a, b) += wgt * (g(a, a) * g(b, b) + g(a, b) * g(b, a));
    }
    Ph = (Ph * Phi).eval();
    if (Ph.cwiseAbs().maxCoeff() < 1e-12) break;
  }
  c.se = (var / N).cwiseSqrt();
  c.z = (c.sample - Pp).cwiseQuotient(c.se);
  c.z_mean = c.mean.cwiseQuotient((var_mean / N).cwiseSqrt());
  return c;
}

// Seeded input disturbance (variance q per sample, held) and sensor noise (σ² = r):
// the plant is exactly the Kalman filter's noise model, so in steady state the error
// e_k = x(t_k) − x̂_k has covariance P⁺ = (I − M C) P. The sample covariance over N
// samples is compared entrywise with a tolerance of 4.5 standard errors from
// Bartlett's formula for a stationary Gaussian sequence,
//   Var(Ĉ_ab) ≈ (1/N) Σ_h [γ_aa(h) γ_bb(h) + γ_ab(h) γ_ba(h)],
//   γ(h) = Cov(e_{k+h}, e_k) = Φ^h P⁺ (h ≥ 0), γ(−h) = γ(h)ᵀ,
// since e_{k+1} = Φ e_k + (I − MC) Bd w_k − M v_{k+1} with the noises independent
// of e_k; likewise the sample mean against 0 with Var = (1/N) Σ_h γ_aa(h). The burn-in
// (400 samples, |z|^800 < 1e-29) removes the start from rest. Calibration: over seeds
// 1…40 these z-scores had means within ±0.27 and rms 0.94…1.15 (max |z| 2.96), so the
// standard errors are right and 4.5 is a ~1e-5 two-sided level.
TEST(StateObserver, KalmanErrorCovarianceMatchesPosterior) {
  const double sigma = 4.7e-9, q = 4e-16;  // m, m²
  const int N = 24000;
  const CovarianceCheck c = covariance_run(2011, 400, N, sigma, q);
  std::printf("[ Kalman loop ] N = %d samples, spectral radius of (I-MC)Ad %.4f\n", N, c.radius);
  const char* names[2] = {"position", "velocity"};
  for (int a = 0; a < 2; ++a) {
    std::printf("  mean error %s %.4g (z = %.2f)\n", names[a], c.mean(a), c.z_mean(a));
    EXPECT_LE(std::abs(c.z_mean(a)), 4.5) << names[a];
    for (int b = a; b < 2; ++b) {
      std::printf("  cov(%s, %s): sample %.5g, P+ %.5g, ratio %.4f, standard error %.3g (%.2f%%), z = %.2f\n",
                  names[a], names[b], c.sample(a, b), c.predicted(a, b), c.sample(a, b) / c.predicted(a, b),
                  c.se(a, b), 100 * c.se(a, b) / std::abs(c.predicted(a, b)), c.z(a, b));
      EXPECT_LE(std::abs(c.z(a, b)), 4.5) << names[a] << "," << names[b];
    }
  }
  // The filter does better than the raw measurement: position error below σ.
  EXPECT_LT(std::sqrt(c.predicted(0, 0)), sigma);
}

// ---------------------------------------------------------------------------
// The block runs the design it is given

// A scalar design by hand (Ad = 0.5, Bd = 1, C = 1, M = 0.25, Ts = 1 s) on constant
// inputs y = 2, u = 1: the block's estimate after each tick must follow the current
// estimator x̄_k = Ad x̂_{k−1} + Bd u_{k−1}, x̂_k = x̄_k + M (y − C x̄_k) from rest
// (u_{−1} = 0), whose fixed point is x̂ = 2 (0.375 x̂ + 1.25 = x̂).
TEST(StateObserver, BlockRunsTheDesignItIsGiven) {
  StateObserverDesign d;
  d.ts = 1.0;
  d.options.design = ObserverDesign::Luenberger;
  d.Ad = MatrixXd::Constant(1, 1, 0.5);
  d.Bd = MatrixXd::Constant(1, 1, 1.0);
  d.C = MatrixXd::Constant(1, 1, 1.0);
  d.M = MatrixXd::Constant(1, 1, 0.25);
  d.Phi = (1.0 - 0.25) * d.Ad;
  double expected = 0.0, u_prev = 0.0;
  for (int K : {1, 2, 3, 12}) {
    Diagram dg;
    SineParams y{2.0, 0.0, 1e-6, 0.0, "m"}, u{1.0, 0.0, 1e-6, 0.0, "m"};  // constants: amplitude 0
    dg.add(std::make_shared<Sine>("y", y));
    dg.add(std::make_shared<Sine>("u", u));
    dg.add(std::make_shared<StateObserver>("obs", d));
    dg.connect("y", "y", "obs", "y");
    dg.connect("u", "y", "obs", "u");
    dg.finalize();
    const SimulationResult r = simulate(dg, dg.make_context(), (K - 1) + 0.5, 1.0, SolverOptions{});
    const double got = r.final_context.d[static_cast<std::size_t>(dg.discrete_index("obs", "x_hat_1"))];
    expected = 0.0;
    u_prev = 0.0;
    for (int k = 0; k < K; ++k) {
      const double xbar = 0.5 * expected + 1.0 * u_prev;
      expected = xbar + 0.25 * (2.0 - xbar);
      u_prev = 1.0;
    }
    EXPECT_DOUBLE_EQ(got, expected) << K << " ticks";
  }
  EXPECT_NEAR(expected, 2.0, 1e-4);  // 0.375^12 of the way from the start

  // The model constructor is the design function followed by this one.
  StateObserverOptions o;
  const StateObserverDesign designed = design_state_observer(model35_matrices(), kTs, o);
  const StateObserver from_design("a", designed), from_model("b", model35_matrices(), kTs, o);
  EXPECT_EQ(from_design.M(), from_model.M());
  EXPECT_EQ(from_design.Ad(), from_model.Ad());
  EXPECT_EQ(from_design.P(), from_model.P());
  EXPECT_EQ(from_design.ts(), kTs);

  // A design that does not fit is refused with the block's name.
  StateObserverDesign bad = d;
  bad.M = MatrixXd::Constant(2, 1, 0.25);
  try {
    StateObserver obs("odd", bad);
    ADD_FAILURE() << "no error";
  } catch (const SimulationError& e) {
    EXPECT_EQ(std::string(e.what()), "state observer block 'odd': parameter M = 2x1 violates M is n x 1 (n = 1)");
  }
  bad = d;
  bad.ts = 0.0;
  EXPECT_THROW(StateObserver("odd", bad), SimulationError);
}

// ---------------------------------------------------------------------------
// Validation

std::string error_of(const StateSpaceModel& m, double ts, const StateObserverOptions& o) {
  try {
    StateObserver obs("est", m, ts, o);
  } catch (const SimulationError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(StateObserver, BadParametersAreNamed) {
  const StateSpaceModel m35 = model35_matrices();
  StateObserverOptions kal;
  kal.design = ObserverDesign::Kalman;
  StateObserverOptions lue;
  lue.design = ObserverDesign::Luenberger;
  const auto has = [](const std::string& msg, const std::string& part) {
    return msg.find(part) != std::string::npos;
  };

  std::string msg = error_of(m35, 0.0, kal);
  EXPECT_TRUE(has(msg, "state observer block 'est'") && has(msg, "ts = 0 s") && has(msg, "ts > 0")) << msg;
  msg = error_of(m35, -1e-5, lue);
  EXPECT_TRUE(has(msg, "ts = -1e-05 s")) << msg;
  msg = error_of(m35, std::nan(""), kal);
  EXPECT_TRUE(has(msg, "parameter ts = nan")) << msg;
  msg = error_of(m35, INFINITY, kal);
  EXPECT_TRUE(has(msg, "parameter ts = inf")) << msg;

  auto k = kal;
  k.q = -1e-16;
  msg = error_of(m35, kTs, k);
  EXPECT_TRUE(has(msg, "parameter q = -1e-16 m^2") && has(msg, "q >= 0")) << msg;
  k = kal;
  k.r = 0.0;
  msg = error_of(m35, kTs, k);
  EXPECT_TRUE(has(msg, "parameter r = 0 m^2") && has(msg, "r > 0")) << msg;

  auto l = lue;
  l.omega_o = 0.0;
  msg = error_of(m35, kTs, l);
  EXPECT_TRUE(has(msg, "parameter omega_o = 0 rad/s") && has(msg, "omega_o > 0")) << msg;
  l = lue;
  l.zeta_o = -0.5;
  msg = error_of(m35, kTs, l);
  EXPECT_TRUE(has(msg, "parameter zeta_o = -0.5") && has(msg, "zeta_o > 0")) << msg;
  l = lue;
  l.poles = {cplx(-100, 50), cplx(-100, 40)};
  msg = error_of(m35, kTs, l);
  EXPECT_TRUE(has(msg, "parameter poles[0]") && has(msg, "conjugation")) << msg;
  l.poles = {cplx(-100, 0), cplx(10, 0)};
  msg = error_of(m35, kTs, l);
  EXPECT_TRUE(has(msg, "parameter poles[1] = 10") && has(msg, "Re < 0")) << msg;

  StateSpaceModel bad = m35;
  bad.B = MatrixXd::Ones(2, 2);
  msg = error_of(bad, kTs, kal);
  EXPECT_TRUE(has(msg, "parameter B = 2x2") && has(msg, "n x 1")) << msg;
  bad = m35;
  bad.C = MatrixXd::Ones(1, 3);
  msg = error_of(bad, kTs, kal);
  EXPECT_TRUE(has(msg, "parameter C = 1x3")) << msg;
  bad = m35;
  bad.D = MatrixXd::Constant(1, 1, 0.5);
  msg = error_of(bad, kTs, kal);
  EXPECT_TRUE(has(msg, "parameter D = 0.5")) << msg;
  bad = m35;
  bad.A(1, 0) = std::nan("");
  msg = error_of(bad, kTs, kal);
  EXPECT_TRUE(has(msg, "parameter A") && has(msg, "finite")) << msg;

  // Unobservable: a decoupled second mode that the position does not see.
  const MatrixXd A = (MatrixXd(2, 2) << -1000, 0, 0, -2000).finished();
  const MatrixXd B = (MatrixXd(2, 1) << 1000, 2000).finished();
  const MatrixXd C = (MatrixXd(1, 2) << 1, 0).finished();
  for (const auto& o : {kal, lue}) {
    msg = error_of(model(A, B, C), kTs, o);
    EXPECT_TRUE(has(msg, "parameter C = [1, 0]") && has(msg, "observable")) << msg;
  }
  // Observable in continuous time but not after sampling: ω_d Ts = π.
  const double wd = std::numbers::pi / kTs;
  const MatrixXd Aosc = (MatrixXd(2, 2) << 0, 1, -wd * wd, 0).finished();
  msg = error_of(model(Aosc, (MatrixXd(2, 1) << 0, wd * wd).finished(), C), kTs, lue);
  EXPECT_TRUE(has(msg, "observable")) << msg;

  // No stabilising Riccati solution: a double integrator without process noise.
  const MatrixXd A2 = (MatrixXd(2, 2) << 0, 1, 0, 0).finished();
  const MatrixXd B2 = (MatrixXd(2, 1) << 0, 1e6).finished();
  k = kal;
  k.q = 0.0;
  msg = error_of(model(A2, B2, C), kTs, k);
  EXPECT_TRUE(has(msg, "parameter q = 0 m^2") && has(msg, "Riccati")) << msg;
  std::printf("[ Riccati failure message ] %s\n", msg.c_str());
}

}  // namespace

}  // namespace test_state_observer
