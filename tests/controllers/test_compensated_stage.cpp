// The precompensated stage (controllers/compensated_stage.hpp): the chain with its
// analog inner loop closed, against the paper's plant (1) and against the loop
// formula written out from the blocks' own transfer functions.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <iostream>
#include <memory>
#include <numbers>

#include "controllers/compensated_stage.hpp"
#include "core/linearize.hpp"
#include "core/simulator.hpp"
#include "models/waveform.hpp"
#include "output/hysteresis.hpp"

namespace test_compensated_stage {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

constexpr double kPi = std::numbers::pi;
using cd = std::complex<double>;

/// Plant (1) of the paper: 1/((τ0 s + 1)² (τ1 s + 1)³), τ0 = 0.8 ms, τ1 = 32 µs.
cd plant1(double w) {
  const cd s(0.0, w);
  return 1.0 / (std::pow(8e-4 * s + 1.0, 2) * std::pow(3.2e-5 * s + 1.0, 3));
}

/// The loop closed by hand: T = C G / (1 + C G), G the chain at rest, from the
/// amplifier input to the sensor's analog output:
///   G = gain/(τ_amp s + 1) · d(1 − α) · Σ g_i ω_i²/(s² + 2ζ_i ω_i s + ω_i²) · 1/(τ_s s + 1)
/// (the Bouc-Wen small-signal gain at h = 0 is d(1 − α), since ḣ = α d V̇ there).
cd loop_formula(const CompensatedStageParams& p, double w) {
  const cd s(0.0, w);
  const auto& c = p.chain;
  cd g = c.amplifier.gain / (s / (2 * kPi * c.amplifier.f_bw) + 1.0) * c.pzt.d * (1.0 - c.pzt.alpha);
  cd flex = 0.0;
  for (const auto& m : c.flexure.modes) {
    const double wi = 2 * kPi * m.frequency_hz;
    flex += m.gain * wi * wi / (s * s + 2.0 * m.damping * wi * s + wi * wi);
  }
  g *= flex / (s / (2 * kPi * c.sensor.f_s) + 1.0);
  if (p.irc) {
    // IRC: u = u_r + u_d, u_d = k/(s + K) y, K = k D_f k_dc, so y/u_r = G (s + K)/(s + K − k G).
    const double k = p.irc_params.k, K = k * p.irc_params.d_f * p.irc_params.k_dc;
    g = g * (s + K) / (s + K - k * g);
  }
  const cd cg = precompensator_response(p.precompensator, w) * g;
  return cg / (1.0 + cg);
}

struct Linearised {
  Diagram dg;
  LinearModel lin;
};

Linearised linearise_at_rest(const CompensatedStageParams& p) {
  Linearised out;
  out.dg.add(std::make_shared<Sine>("cmd", SineParams{0.0, 0.0, 1.0, 0.0, "m"}));
  const auto ports = add_compensated_stage(out.dg, p);
  out.dg.connect("cmd", "y", ports.input_block, ports.input_port);
  out.dg.finalize();
  LinearizeOptions lo;
  lo.input_typical = 1e-6;
  out.lin = linearize(out.dg, out.dg.make_context(), out.dg.signal("cmd", "y"),
                      out.dg.signal(ports.chain.sensor, "y_analog"), lo);
  return out;
}

double db(cd z) { return 20.0 * std::log10(std::abs(z)); }
double deg(cd z) { return std::arg(z) * 180.0 / kPi; }

TEST(CompensatedStage, LinearisationEqualsTheLoopClosedByHand) {
  const CompensatedStageParams p;
  const auto l = linearise_at_rest(p);
  // amplifier 1, pzt 1, flexure 4, sensor 1, precompensator 4.
  EXPECT_EQ(l.lin.A.rows(), 11);
  for (int i = 0; i <= 60; ++i) {
    const double f = std::pow(10.0, 4.0 * i / 60.0);  // 1 Hz … 10 kHz
    const cd ref = loop_formula(p, 2 * kPi * f), got = l.lin.response(2 * kPi * f);
    EXPECT_LE(std::abs(got - ref), 1e-6 * std::abs(ref)) << "f = " << f << " Hz";
  }
}

TEST(CompensatedStage, DefaultInnerLoopMatchesPlant1) {
  const auto l = linearise_at_rest(CompensatedStageParams{});
  double max_db = 0, max_deg = 0, f_db = 0, f_deg = 0;
  for (int i = 0; i <= 400; ++i) {
    const double f = std::pow(10.0, std::log10(2000.0) * i / 400.0);  // 1 Hz … 2 kHz
    const cd ratio = l.lin.response(2 * kPi * f) / plant1(2 * kPi * f);
    if (std::abs(db(ratio)) > max_db) max_db = std::abs(db(ratio)), f_db = f;
    if (f <= 1000.0 && std::abs(deg(ratio)) > max_deg) max_deg = std::abs(deg(ratio)), f_deg = f;
  }
  std::cout << "  against (1): max |dB| = " << max_db << " at " << f_db << " Hz (1 Hz - 2 kHz), max |deg| = "
            << max_deg << " at " << f_deg << " Hz (1 Hz - 1 kHz)\n";
  EXPECT_LE(max_db, 1.5);
  EXPECT_LE(max_deg, 15.0);
}

/// The IRC option: damping by integral resonant control instead of the notch.
CompensatedStageParams irc_variant() {
  CompensatedStageParams p;
  const double k_dc = p.chain.amplifier.gain * p.chain.pzt.d * (1 - p.chain.pzt.alpha);
  p.irc = true;
  p.irc_params = irc_params(k_dc, 2 * kPi * p.chain.flexure.modes[0].frequency_hz, 2.0);
  p.precompensator.notch = false;
  p.precompensator.k_p_hat = k_dc * 2.0;  // the IRC's DC factor D_f/(D_f − 1) = 2
  return p;
}

TEST(CompensatedStage, IrcOptionLinearisationEqualsTheLoopClosedByHand) {
  const CompensatedStageParams p = irc_variant();
  const auto l = linearise_at_rest(p);
  double max_db = 0, max_deg = 0;
  for (int i = 0; i <= 60; ++i) {
    const double f = std::pow(10.0, 4.0 * i / 60.0);
    const cd ref = loop_formula(p, 2 * kPi * f), got = l.lin.response(2 * kPi * f);
    EXPECT_LE(std::abs(got - ref), 1e-6 * std::abs(ref)) << "f = " << f << " Hz";
    if (f <= 2000) max_db = std::max(max_db, std::abs(db(got / plant1(2 * kPi * f))));
    if (f <= 1000) max_deg = std::max(max_deg, std::abs(deg(got / plant1(2 * kPi * f))));
  }
  EXPECT_NEAR(std::abs(l.lin.response(1e-3)), 1.0, 1e-6);  // DC gain 1: the integrator
  const Eigen::VectorXcd ev = l.lin.A.eigenvalues();
  for (const auto& e : ev) EXPECT_LT(e.real(), 0.0);
  std::cout << "  IRC option against (1): max |dB| = " << max_db << " (1 Hz - 2 kHz), max |deg| = " << max_deg
            << " (1 Hz - 1 kHz)\n";
}

TEST(CompensatedStage, ClassicNotchMissesThePhaseOfPlant1) {
  // The classic notch (poles at the zeros' frequency, ζ_p = 0.7) keeps the magnitude
  // but loses the phase: the reason for the default biquad (docs/models.md).
  CompensatedStageParams p;
  p.precompensator.omega_p = p.precompensator.omega_n;
  p.precompensator.zeta_p = 0.7;
  const auto l = linearise_at_rest(p);
  const double w = 2 * kPi * 1000.0;
  const double err = std::abs(deg(l.lin.response(w) / plant1(w)));
  std::cout << "  classic notch: phase error at 1 kHz = " << err << " deg\n";
  EXPECT_GT(err, 15.0);
}

struct Recorder : Observer {
  SignalRef a, b;
  double t0;
  std::vector<double> xa, xb;
  Recorder(SignalRef x, SignalRef y, double from) : a(x), b(y), t0(from) {}
  void sample(const Diagram&, const Context& c, SampleKind k) override {
    if (k == SampleKind::EventBefore || c.t < t0) return;
    xa.push_back(c.signals[a.offset]);
    xb.push_back(c.signals[b.offset]);
  }
};

SolverOptions loose() {
  SolverOptions o;
  o.rtol = 1e-8;
  o.atol_scale = 1e-8;
  return o;
}

/// Runs the 1 Hz sine for two periods and returns the loop of y against the command
/// over the second.
output::LoopWidth one_hertz_loop(const CompensatedStageParams& p, const SineParams& cmd, double* y_lo = nullptr,
                                 double* y_hi = nullptr) {
  Diagram dg;
  dg.add(std::make_shared<Sine>("cmd", cmd));
  const auto ports = add_compensated_stage(dg, p);
  dg.connect("cmd", "y", ports.input_block, ports.input_port);
  dg.finalize();
  Recorder rec(dg.signal("cmd", "y"), dg.signal(ports.chain.position_block, "y"), 1.0);
  simulate(dg, dg.make_context(), 2.0, 1e-3, loose(), &rec);
  if (y_lo) *y_lo = *std::min_element(rec.xb.begin(), rec.xb.end());
  if (y_hi) *y_hi = *std::max_element(rec.xb.begin(), rec.xb.end());
  return output::loop_width(rec.xa, rec.xb);
}

TEST(CompensatedStage, InnerLoopRemovesTheHysteresisOfAFullRangeSine) {
  CompensatedStageParams p;
  p.chain.sensor.sigma = 0;
  // Open loop: amplifier output −19 … 119 V; the stroke it reaches is the full range.
  CompensatedStageParams open = p;
  open.open_loop = true;
  double lo = 0, hi = 0;
  const auto ol = one_hertz_loop(open, SineParams{5.0, 6.9, 1.0, -kPi / 2, "V"}, &lo, &hi);
  // Closed loop: the position command sweeps 95 % of that stroke.
  const double mid = 0.5 * (lo + hi), amp = 0.475 * (hi - lo);
  const auto cl = one_hertz_loop(p, SineParams{mid, amp, 1.0, -kPi / 2, "m"});
  std::cout << "  stroke " << lo * 1e6 << " ... " << hi * 1e6 << " um; loop width open " << 100 * ol.ratio
            << " %, closed " << 100 * cl.ratio << " % of the span\n";
  EXPECT_GT(ol.ratio, 0.08);
  EXPECT_LT(ol.ratio, 0.18);
  EXPECT_LT(cl.ratio, 0.03);

  // With the inverse-Bouc-Wen feedforward (exact model) in the loop as well.
  CompensatedStageParams ff = p;
  ff.inverse_bouc_wen = true;
  ff.hysteresis.model = p.chain.pzt;
  ff.hysteresis.amp_gain = p.chain.amplifier.gain;
  ff.precompensator.k_p_hat = p.chain.amplifier.gain * p.chain.pzt.d;  // the compensated PZT is linear, gain d
  const auto cf = one_hertz_loop(ff, SineParams{mid, amp, 1.0, -kPi / 2, "m"});
  // At 1 Hz the closed-loop "loop" is mostly the linear phase lag of the loop, not
  // hysteresis: a linear system with phase φ traces an ellipse of relative width
  // |sin φ|, and (1) itself has φ = −0.0107 rad at 1 Hz, i.e. 1.07 %. So the
  // feedforward cannot shrink this measure much; it stays inside the same bound.
  const double phi = 2 * std::atan(2 * kPi * 8e-4) + 3 * std::atan(2 * kPi * 3.2e-5);
  std::cout << "  closed loop with inverse-Bouc-Wen feedforward: " << 100 * cf.ratio
            << " % of the span; a linear (1) alone: " << 100 * std::sin(phi) << " %\n";
  EXPECT_LT(cf.ratio, 0.03);
}

}  // namespace

}  // namespace test_compensated_stage
