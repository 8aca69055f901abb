// Integral resonant control: closed-loop poles of the assembled diagram (core/linearize)
// against the roots of the characteristic polynomial written out by hand, the
// maximum-damping design rule, and the damping of the full stage chain's resonance
// measured by simulated sine responses.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "controllers/irc.hpp"
#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/linearize.hpp"
#include "core/simulator.hpp"
#include "models/amplifier.hpp"
#include "models/flexure.hpp"
#include "models/stage_chain.hpp"
#include "models/waveform.hpp"
#include "tests/core/test_blocks.hpp"
#include "tests/models/model_test_util.hpp"

namespace test_irc {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

using pztsim::testing_blocks::Constant;
using pztsim::testing_blocks::Gain;
using pztsim::testing_util::expect_message;

constexpr double kPi = std::numbers::pi;

/// Constant-gain actuator (m/V) → single-mode flexure (gain 1), closed by the IRC.
struct SingleMode {
  Diagram dg;
  SingleMode(double actuator_gain, FlexureMode mode, const IrcParams& p) {
    dg.add(std::make_shared<Constant>("ur", 0.0));
    dg.add(std::make_shared<Irc>("irc", p));
    dg.add(std::make_shared<Gain>("act", actuator_gain));
    FlexureParams fp;
    fp.modes = {mode};
    dg.add(std::make_shared<Flexure>("flex", fp));
    dg.connect("ur", "y", "irc", "u_r");
    dg.connect("irc", "u", "act", "u");
    dg.connect("act", "y", "flex", "x");
    dg.connect("flex", "y", "irc", "y");
    dg.finalize();
  }
  LinearModel linear() const { return linearize(dg, dg.make_context(), dg.signal("ur", "y"), dg.signal("flex", "y")); }
};

/// Roots of s³ + c2 s² + c1 s + c0 (eigenvalues of the companion matrix).
std::vector<std::complex<double>> cubic_roots(double c2, double c1, double c0) {
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  M(0, 0) = -c2;
  M(0, 1) = -c1;
  M(0, 2) = -c0;
  M(1, 0) = 1.0;
  M(2, 1) = 1.0;
  const Eigen::VectorXcd ev = M.eigenvalues();
  return {ev.data(), ev.data() + ev.size()};
}

std::vector<std::complex<double>> eigenvalues(const Eigen::MatrixXd& A) {
  const Eigen::VectorXcd ev = A.eigenvalues();
  return {ev.data(), ev.data() + ev.size()};
}

void sort_roots(std::vector<std::complex<double>>& r) {
  std::sort(r.begin(), r.end(), [](auto a, auto b) { return a.imag() != b.imag() ? a.imag() < b.imag() : a.real() < b.real(); });
}

/// Damping ratio of the complex pair with the largest imaginary part.
double pair_damping(const std::vector<std::complex<double>>& r) {
  const auto it = std::max_element(r.begin(), r.end(), [](auto a, auto b) { return a.imag() < b.imag(); });
  return -it->real() / std::abs(*it);
}

/// The closed-loop characteristic polynomial of one mode, by hand:
///   s (s² + 2ζω s + ω²) + K (s² + 2ζω s + z²),  K = k D_f k_dc,  z² = ω² (1 − 1/D_f).
std::vector<std::complex<double>> hand_roots(const IrcParams& p, double w, double zeta) {
  const double K = p.k * p.d_f * p.k_dc, z2 = w * w * (1.0 - 1.0 / p.d_f);
  return cubic_roots(2 * zeta * w + K, w * w + 2 * zeta * w * K, K * z2);
}

}  // namespace

TEST(Irc, DeclarationsAndFeedthrough) {
  const Irc c("irc", irc_params(1.904e-6, 2 * kPi * 2500, 2.0));
  EXPECT_EQ(c.kind(), "irc");
  ASSERT_EQ(c.inputs().size(), 2u);
  EXPECT_EQ(c.inputs()[0].name, "y");
  EXPECT_EQ(c.inputs()[0].unit, "m");
  EXPECT_EQ(c.inputs()[1].name, "u_r");
  EXPECT_EQ(c.inputs()[1].unit, "V");
  EXPECT_FALSE(c.direct_feedthrough(c.input_index("y")));
  EXPECT_TRUE(c.direct_feedthrough(c.input_index("u_r")));
  ASSERT_EQ(c.outputs().size(), 2u);
  EXPECT_EQ(c.outputs()[0].name, "u");
  EXPECT_EQ(c.outputs()[1].name, "u_d");
  ASSERT_EQ(c.states().size(), 1u);
  EXPECT_EQ(c.states()[0].unit, "V");
  // u = u_r + u_d and u̇_d = k (y − D_f k_dc u_d).
  const double x[1] = {0.3}, sig[2] = {2e-7, 1.5};
  const int off[2] = {0, 1}, w[2] = {1, 1};
  const Inputs in(sig, off, w, 2);
  double y[2], dx[1];
  c.outputs(0.0, ConstVec(x, 1), {}, in, MutVec(y, 2));
  c.derivatives(0.0, ConstVec(x, 1), {}, in, MutVec(dx, 1));
  EXPECT_DOUBLE_EQ(y[0], 1.8);
  EXPECT_DOUBLE_EQ(y[1], 0.3);
  const auto& p = c.params();
  EXPECT_NEAR(dx[0], p.k * (2e-7 - 2.0 * 1.904e-6 * 0.3), 1e-12 * std::abs(dx[0]));
  EXPECT_DOUBLE_EQ(c.loop_gain(), p.k * p.d_f * p.k_dc);
  // No algebraic loop through a direct-feedthrough amplifier: irc.u → amplifier → a
  // feedthrough gain → irc.y closes only through "y", which is not direct feedthrough.
  Diagram dg;
  dg.add(std::make_shared<Constant>("ur", 0.0));
  dg.add(std::make_shared<Irc>("irc", p));
  dg.add(std::make_shared<Amplifier>("amp", AmplifierParams{}));
  dg.add(std::make_shared<Gain>("stroke", 0.28e-6));
  dg.connect("ur", "y", "irc", "u_r");
  dg.connect("irc", "u", "amp", "u");
  dg.connect("amp", "v", "stroke", "u");
  dg.connect("stroke", "y", "irc", "y");
  EXPECT_NO_THROW(dg.finalize());
}

// The design rule's numbers: z = ω √(1 − 1/D_f), K* = ω √(ω/z), ζ = (ω − z)/(2z), and at
// K* the hand polynomial of the undamped mode factors as (s + √(zω))(s² + 2ζ √(zω) s + zω).
TEST(Irc, DesignRuleFormulas) {
  const double w = 2 * kPi * 2500, kdc = 1.904e-6;
  for (const double df : {1.5, 2.0, 4.0}) {
    const IrcDesign d = irc_design(kdc, w, df);
    const double z = w * std::sqrt(1 - 1 / df);
    EXPECT_NEAR(d.omega_z, z, 1e-12 * w);
    EXPECT_NEAR(d.loop_gain, w * std::sqrt(w / z), 1e-12 * w);
    EXPECT_NEAR(d.k * df * kdc, d.loop_gain, 1e-12 * d.loop_gain);
    EXPECT_NEAR(d.zeta, (w - z) / (2 * z), 1e-15);
    EXPECT_NEAR(d.dc_factor, df / (df - 1), 1e-15);
    IrcParams p;
    p.k_dc = kdc;
    p.d_f = df;
    p.k = d.k;
    auto r = hand_roots(p, w, 0.0);
    sort_roots(r);
    EXPECT_NEAR(r[1].real(), d.real_pole, 1e-9 * w);
    EXPECT_NEAR(std::abs(r[2]), d.omega_c, 1e-9 * w);
    EXPECT_NEAR(pair_damping(r), d.zeta, 1e-9);
  }
  EXPECT_NEAR(irc_design(kdc, w, 2.0).zeta, (std::sqrt(2.0) - 1) / 2, 1e-12);
}

// Single mode, ideal actuator: the poles of the linearised diagram are the roots of the
// hand-written characteristic polynomial; the frequency response is the hand-written
// G (s + K)/(s − k G̃); the damping of the mode-1 pair reaches the design value and is
// maximal at k* (10 % either way gives less).
TEST(Irc, SingleModePolesMatchHandPolynomialAndDesignDamping) {
  const double act = 2.8e-6, f1 = 2500.0, w = 2 * kPi * f1;
  for (const double zeta : {1e-4, 0.02}) {
    for (const double df : {1.5, 2.0, 4.0}) {
      const IrcDesign d = irc_design(act, w, df);
      const IrcParams p = irc_params(act, w, df);
      const SingleMode sys(act, {f1, zeta, 1.0}, p);
      const LinearModel m = sys.linear();
      ASSERT_EQ(m.A.rows(), 3);
      auto got = eigenvalues(m.A), want = hand_roots(p, w, zeta);
      sort_roots(got);
      sort_roots(want);
      for (std::size_t i = 0; i < 3; ++i)
        EXPECT_LT(std::abs(got[i] - want[i]), 1e-6 * w) << "zeta " << zeta << " D_f " << df << " root " << i;
      // Frequency response Y/U_r = g ω² (s + K) / (s³ + ... ), by hand.
      const double K = p.k * p.d_f * p.k_dc, z2 = w * w * (1 - 1 / df);
      for (const double f : {10.0, 1000.0, 2500.0, 6000.0}) {
        const std::complex<double> s(0.0, 2 * kPi * f);
        const std::complex<double> hand =
            act * w * w * (s + K) / (s * (s * s + 2 * zeta * w * s + w * w) + K * (s * s + 2 * zeta * w * s + z2));
        EXPECT_LT(std::abs(m.response(2 * kPi * f) - hand), 1e-5 * std::abs(hand)) << "f = " << f;
      }
      EXPECT_NEAR(std::abs(m.response(2 * kPi * 0.01)), act * d.dc_factor, 1e-6 * act);
      const double zc = pair_damping(got);
      std::cout << "[ Irc ] single mode zeta " << zeta << ", D_f " << df << ": closed-loop damping " << zc
                << " (rule, undamped mode: " << d.zeta << ")\n";
      if (zeta < 1e-3) {
        EXPECT_NEAR(zc, d.zeta, 2e-3) << "D_f " << df;
        // k* maximises the damping.
        for (const double scale : {0.9, 1.1}) {
          IrcParams q = p;
          q.k *= scale;
          EXPECT_LT(pair_damping(hand_roots(q, w, zeta)), zc) << "scale " << scale;
          const SingleMode other(act, {f1, zeta, 1.0}, q);
          EXPECT_LT(pair_damping(eigenvalues(other.linear().A)), zc) << "scale " << scale;
        }
      } else {
        // The plant's own damping adds to the rule's value (never less).
        EXPECT_GE(zc, d.zeta);
        EXPECT_LE(zc, d.zeta + 2 * zeta);
      }
      RecordProperty("damping_zeta" + std::to_string(zeta) + "_df" + std::to_string(df), std::to_string(zc));
    }
  }
}

namespace {

/// Amplitude of the fundamental of y at f (m per V of u_r), from a simulated sine of
/// u_r through the stage chain, optionally closed by the IRC through the sensor.
double chain_gain(const StageChainParams& sp, const std::optional<IrcParams>& irc, double f, double amplitude,
                  int settle_periods, int periods) {
  Diagram dg;
  dg.add(std::make_shared<Sine>("ur", SineParams{0.0, amplitude, f, 0.0, "V"}));
  const auto ports = add_stage_chain(dg, sp);
  if (irc) {
    dg.add(std::make_shared<Irc>("irc", *irc));
    dg.connect("ur", "y", "irc", "u_r");
    dg.connect("irc", "u", ports.input_block, "u");
    dg.connect(ports.sensor, "y_meas", "irc", "y");
  } else {
    dg.connect("ur", "y", ports.input_block, "u");
  }
  dg.finalize();
  struct Rec : Observer {
    SignalRef y;
    double t0 = 0.0, t1 = 0.0, w = 0.0, a = 0.0, b = 0.0;
    long n = 0;
    void sample(const Diagram&, const Context& c, SampleKind k) override {
      // Whole periods [t0, t1): the sample at t1 repeats the phase of the one at t0.
      if (k != SampleKind::Grid || c.t < t0 || c.t >= t1) return;
      const double v = c.signals[static_cast<std::size_t>(y.offset)];
      a += v * std::sin(w * c.t);
      b += v * std::cos(w * c.t);
      ++n;
    }
  } rec;
  const double T = 1.0 / f;
  const int per = 40;
  rec.y = dg.signal(ports.position_block, "y");
  rec.t0 = (settle_periods - 0.25 / per) * T;
  rec.t1 = (settle_periods + periods - 0.25 / per) * T;
  rec.w = 2 * kPi * f;
  SolverOptions opt;
  opt.rtol = 1e-8;
  opt.atol_scale = 1e-6;
  simulate(dg, dg.make_context(), (settle_periods + periods) * T, T / per, opt, &rec);
  EXPECT_EQ(rec.n, static_cast<long>(per) * periods) << "f = " << f;
  return 2.0 * std::hypot(rec.a, rec.b) / static_cast<double>(rec.n) / amplitude;
}

}  // namespace

// The stage chain (amplifier → Bouc-Wen PZT → two-mode flexure → sampled sensor, default
// parameters), damped by the IRC through the sensor's measurement, with the rule's k for
// mode 1 (k_dc = g d (1 − α), D_f = 2): the resonance peak of y/u_r over its
// low-frequency gain falls by at least 15 dB. The bare chain's peak comes from its
// linearisation (a fine scan) and is confirmed by one simulated sine at the peak.
TEST(Irc, StageChainResonancePeakReduction) {
  StageChainParams sp;
  const double kdc = sp.amplifier.gain * sp.pzt.d * (1 - sp.pzt.alpha);
  const double w1 = 2 * kPi * sp.flexure.modes[0].frequency_hz;
  const IrcParams p = irc_params(kdc, w1, 2.0);
  const double amp = 0.1;  // V at the amplifier input: 1 V at the PZT, far from the slew limit

  // Bare chain: linearised from u to the flexure's y (the sensor is not in this path).
  Diagram bare;
  bare.add(std::make_shared<Constant>("ur", 0.0));
  const auto ports = add_stage_chain(bare, sp);
  bare.connect("ur", "y", ports.input_block, "u");
  bare.finalize();
  const LinearModel lin = linearize(bare, bare.make_context(), bare.signal("ur", "y"), bare.signal(ports.position_block, "y"));
  double f_peak = 0.0, g_peak = 0.0;
  for (double f = 2000.0; f <= 3000.0; f += 0.5) {
    const double g = std::abs(lin.response(2 * kPi * f));
    if (g > g_peak) g_peak = g, f_peak = f;
  }
  const double g_low = std::abs(lin.response(2 * kPi * 100.0));
  const double bare_peak_sim = chain_gain(sp, std::nullopt, f_peak, amp, 100, 10);
  const double bare_low_sim = chain_gain(sp, std::nullopt, 100.0, amp, 2, 4);
  const double bare_db = 20 * std::log10(g_peak / g_low);
  std::cout << "[ Irc ] bare chain: low-frequency gain " << g_low << " m/V (simulated " << bare_low_sim
            << "), peak " << g_peak << " m/V at " << f_peak << " Hz (simulated " << bare_peak_sim << "): "
            << bare_db << " dB above the low-frequency gain\n";
  EXPECT_NEAR(bare_peak_sim, g_peak, 0.05 * g_peak);
  EXPECT_NEAR(bare_low_sim, g_low, 0.03 * g_low);

  // Damped chain: simulated sines (the sensor is sampled), a coarse scan and a refinement.
  std::vector<std::pair<double, double>> scan;
  for (double f = 1000.0; f <= 4000.0; f += 250.0) scan.push_back({f, chain_gain(sp, p, f, amp, 20, 10)});
  auto best = *std::max_element(scan.begin(), scan.end(), [](auto a, auto b) { return a.second < b.second; });
  for (const double df : {-125.0, -62.5, 62.5, 125.0}) {
    const double f = best.first + df, g = chain_gain(sp, p, f, amp, 20, 10);
    if (g > best.second) best = {f, g};
  }
  const double damped_low = chain_gain(sp, p, 100.0, amp, 2, 4);
  const double damped_db = 20 * std::log10(best.second / damped_low);
  const double reduction = bare_db - damped_db;
  const double abs_reduction = 20 * std::log10(bare_peak_sim / best.second);
  std::cout << "[ Irc ] damped chain (k = " << p.k << " V/(m s), D_f = " << p.d_f << "): low-frequency gain "
            << damped_low << " m/V (rule D_f/(D_f - 1) k_dc = " << kdc * 2.0 << "), peak " << best.second
            << " m/V at " << best.first << " Hz: " << damped_db << " dB above the low-frequency gain\n";
  std::cout << "[ Irc ] resonance peak reduced by " << reduction << " dB (relative to the low-frequency gain), "
            << abs_reduction << " dB in absolute terms\n";
  // For comparison, the same loop closed from the flexure's continuous y (no sampling,
  // no sensor lag), linearised: stable (apart from the Bouc-Wen state, a pure integral
  // of V̇ in the linearisation, eigenvalue 0) and the damping of the mode-1 pair.
  {
    Diagram dg;
    dg.add(std::make_shared<Constant>("ur", 0.0));
    const auto pc = add_stage_chain(dg, sp);
    dg.add(std::make_shared<Irc>("irc", p));
    dg.connect("ur", "y", "irc", "u_r");
    dg.connect("irc", "u", pc.input_block, "u");
    dg.connect(pc.position_block, "y", "irc", "y");
    dg.finalize();
    const LinearModel m = linearize(dg, dg.make_context(), dg.signal("ur", "y"), dg.signal(pc.position_block, "y"));
    double zeta1 = -1.0, f1 = 0.0;
    for (const auto& ev : eigenvalues(m.A)) {
      if (std::abs(ev) > 1.0) {
        EXPECT_LT(ev.real(), 0.0) << ev;
      }
      const double fn = std::abs(ev) / (2 * kPi);
      if (ev.imag() > 0.0 && fn > 1000.0 && fn < 5000.0) zeta1 = -ev.real() / std::abs(ev), f1 = fn;
    }
    std::cout << "[ Irc ] chain closed from the continuous y (linearised): mode-1 pair at " << f1
              << " Hz with damping " << zeta1 << " (rule for an undamped mode with an ideal actuator: "
              << irc_design(kdc, w1, 2.0).zeta << ")\n";
    EXPECT_GT(zeta1, 0.1);
  }
  RecordProperty("peak_reduction_db", std::to_string(reduction));
  RecordProperty("peak_reduction_abs_db", std::to_string(abs_reduction));
  EXPECT_GE(reduction, 15.0);
  EXPECT_GE(abs_reduction, 15.0);
  EXPECT_NEAR(damped_low, 2.0 * kdc, 0.05 * 2.0 * kdc);
}

TEST(Irc, ParameterValidation) {
  IrcParams ok = irc_params(1.904e-6, 2 * kPi * 2500, 2.0);
  const auto with = [&](const std::function<void(IrcParams&)>& set) {
    IrcParams p = ok;
    set(p);
    return p;
  };
  EXPECT_NO_THROW(Irc("ok", ok));
  expect_message([&] { Irc("i1", with([](auto& p) { p.d_f = 1.0; })); }, {"irc block 'i1'", "d_f = 1", "d_f > 1"});
  expect_message([&] { Irc("i2", with([](auto& p) { p.k = -3.0; })); }, {"'i2'", "k = -3", "k > 0"});
  expect_message([&] { Irc("i3", with([](auto& p) { p.k_dc = 0.0; })); }, {"'i3'", "k_dc = 0", "k_dc > 0"});
  expect_message([&] { Irc("i4", with([](auto& p) { p.k = std::nan(""); })); }, {"'i4'", "k = nan", "finite"});
  expect_message([&] { Irc("i5", with([](auto& p) { p.u_typical = 0.0; })); }, {"'i5'", "u_typical = 0"});
  expect_message([&] { irc_design(1e-6, -1.0, 2.0); }, {"irc_design", "omega1 = -1", "omega1 > 0"});
  expect_message([&] { irc_design(1e-6, 1.0, 0.5); }, {"irc_design", "d_f = 0.5", "d_f > 1"});
}

}  // namespace test_irc
