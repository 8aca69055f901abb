// The simulated sine sweep against closed forms (plant (1), one flexure mode, the
// describing function of a saturation, a zero-order hold) and against linearize().
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/linearize.hpp"
#include "core/sweep.hpp"
#include "models/dsp.hpp"
#include "models/flexure.hpp"
#include "models/paper_plants.hpp"
#include "models/saturation.hpp"
#include "models/waveform.hpp"
#include "tests/core/test_blocks.hpp"

namespace test_sweep {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

double db(cd g) { return 20.0 * std::log10(std::abs(g)); }
double deg(double rad) { return rad * 180.0 / kPi; }
/// a − b in degrees, wrapped to (−180°, 180°].
double phase_diff_deg(cd a, cd b) { return deg(std::arg(a / b)); }

/// e = r − y.
class Difference : public Block {
 public:
  explicit Difference(std::string n) : Block(std::move(n)) {
    declare_input({"r", 1, "m"});
    declare_input({"y", 1, "m"});
    declare_output({"e", 1, "m"});
  }
  std::string kind() const override { return "test_difference"; }
  void outputs(double, ConstVec, ConstVec, const Inputs& u, MutVec y) const override {
    y[0] = u.scalar(0) - u.scalar(1);
  }
};

/// sine "drive" → block `name` (input `in`); built fresh for every frequency.
template <class MakeBlock>
SweepBuilder chain(MakeBlock make, std::string name, std::string in) {
  return [=](const SineParams& p) {
    Diagram dg;
    dg.add(std::make_shared<Sine>("drive", p));
    dg.add(make());
    dg.connect("drive", "y", name, in);
    dg.finalize();
    return dg;
  };
}

/// The signal of `block.port` in the diagram `build` makes (the layout is the same at
/// every frequency).
SignalRef signal_of(const SweepBuilder& build, const std::string& block, const std::string& port) {
  SineParams p;
  return build(p).signal(block, port);
}

SolverOptions tight_solver() {
  SolverOptions s;
  s.rtol = 1e-10;
  s.atol_scale = 1e-9;
  return s;
}

// Plant (1), P(s) = 1/((τ0 s + 1)²(τ1 s + 1)³), driven by a 1 µm sine from rest.
// Settling: the slowest transient is the double pole at −1/τ0, ~ (t/τ0) e^{−t/τ0};
// relative to the steady-state output it also carries a factor ~ ωτ0 (≈ 25 at 5 kHz).
// settle_time_min_s = 25 τ0 = 20 ms gives 25·25·e^{−25} ≈ 1e-8, far below the
// 0.01 dB (1.2e-3) and 0.1° (1.7e-3 rad) tolerances; at low frequency the two settling
// periods are ≥ 1 s ≫ τ0. Tolerances: atol = 1e-9 × 1e-6 m = 1e-15 m against an output
// of 5.6e-10 m at 5 kHz (−65 dB). The analytic phase −2 atan(ωτ0) − 3 atan(ωτ1) is
// continuous, so it checks the unwrapping below −180° directly (no modulo).
TEST(Sweep, Plant1MatchesItsTransferFunctionFrom1HzTo5kHz) {
  const double t0 = kPaperTau0, t1 = kPaperTau1;
  const auto build = chain([] { return make_plant1("plant"); }, "plant", "u");
  SweepOptions o;
  o.frequencies_hz = log_spaced_frequencies(1.0, 5000.0, 13);
  o.amplitude = 1e-6;
  o.drive_unit = "m";
  o.settle_periods = 2;
  o.settle_time_min_s = 25 * t0;
  o.measure_periods = 2;
  o.samples_per_period = 32;
  std::vector<std::size_t> progress;
  const auto pts = sine_sweep(build, signal_of(build, "plant", "y"), o, tight_solver(),
                              [&](std::size_t done, std::size_t total) {
                                EXPECT_EQ(total, o.frequencies_hz.size());
                                progress.push_back(done);
                              });
  ASSERT_EQ(pts.size(), o.frequencies_hz.size());
  ASSERT_EQ(progress.size(), pts.size());
  EXPECT_EQ(progress.back(), pts.size());
  double max_db = 0, max_deg = 0, max_res = 0;
  for (const auto& p : pts) {
    const double w = 2 * kPi * p.f_hz;
    const cd s(0, w);
    const cd exact = 1.0 / (std::pow(t0 * s + 1.0, 2) * std::pow(t1 * s + 1.0, 3));
    const double exact_phase = -deg(2 * std::atan(w * t0) + 3 * std::atan(w * t1));
    EXPECT_NEAR(p.mag_db, db(exact), 0.01) << p.f_hz << " Hz";
    EXPECT_NEAR(p.phase_deg, exact_phase, 0.1) << p.f_hz << " Hz";
    EXPECT_LT(p.residual, 1e-5) << p.f_hz << " Hz";
    EXPECT_NEAR(p.output_mean, 0.0, 1e-4 * std::abs(exact) * o.amplitude) << p.f_hz << " Hz";
    max_db = std::max(max_db, std::abs(p.mag_db - db(exact)));
    max_deg = std::max(max_deg, std::abs(p.phase_deg - exact_phase));
    max_res = std::max(max_res, p.residual);
  }
  EXPECT_LT(pts.back().phase_deg, -300.0);  // continued below −180°, not wrapped
  EXPECT_EQ(pts.back().settle_periods, 100);  // 20 ms at 5 kHz
  std::printf("plant1 sweep: max |dB error| %.3g, max |phase error| %.3g deg, max residual %.3g\n",
              max_db, max_deg, max_res);
}

// One flexure mode, G(s) = g ω0²/(s² + 2ζω0 s + ω0²), f0 = 2.5 kHz, ζ = 0.02, near its
// resonance. The transient decays as e^{−ζω0 t} (time constant 3.2 ms) and starts as
// large as the response itself: 60 ms = 19 time constants leaves e^{−19} ≈ 6e-9.
TEST(Sweep, LightlyDampedModeMatchesItsClosedFormNearResonance) {
  const double f0 = 2500.0, zeta = 0.02, g = 1.0;
  FlexureParams fp;
  fp.modes = {{f0, zeta, g}};
  const auto build = chain([fp] { return std::make_shared<Flexure>("mode", fp); }, "mode", "x");
  SweepOptions o;
  o.frequencies_hz = {2000, 2300, 2400, 2450, 2475, 2490, 2500, 2510, 2525, 2550, 2600, 2700, 3000};
  o.amplitude = 1e-7;
  o.drive_unit = "m";
  o.settle_time_min_s = 0.06;
  o.measure_periods = 2;
  o.samples_per_period = 16;
  const auto pts = sine_sweep(build, signal_of(build, "mode", "y"), o, tight_solver());
  double max_db = 0, max_deg = 0, peak = 0;
  for (const auto& p : pts) {
    const double w0 = 2 * kPi * f0;
    const cd s(0, 2 * kPi * p.f_hz);
    const cd exact = g * w0 * w0 / (s * s + 2 * zeta * w0 * s + w0 * w0);
    // The mode's phase runs continuously from 0 to −180°: arg in (−180°, 0].
    const double exact_phase = deg(std::arg(exact));
    EXPECT_NEAR(p.mag_db, db(exact), 0.01) << p.f_hz << " Hz";
    EXPECT_NEAR(p.phase_deg, exact_phase, 0.1) << p.f_hz << " Hz";
    EXPECT_LT(p.residual, 1e-5) << p.f_hz << " Hz";
    max_db = std::max(max_db, std::abs(p.mag_db - db(exact)));
    max_deg = std::max(max_deg, std::abs(p.phase_deg - exact_phase));
    peak = std::max(peak, std::abs(p.response));
  }
  // At f0 itself G = −j g/(2ζ): −90° and 25 (28 dB).
  EXPECT_NEAR(pts[6].phase_deg, -90.0, 0.1);
  EXPECT_NEAR(std::abs(pts[6].response), g / (2 * zeta), 1e-3 * g / (2 * zeta));
  EXPECT_GT(peak, 24.9);
  std::printf("flexure mode sweep: max |dB error| %.3g, max |phase error| %.3g deg\n", max_db, max_deg);
}

// A second method on the same linear diagram: the loop r → (r − y) → gain 4 → plant (1)
// → flexure (both default modes) → y, linearised about rest by core/linearize, against
// the simulated sweep from r to y. The largest difference (3e-4 dB at 8 kHz, where
// |G| ≈ −70 dB) is the solver's absolute tolerance: atol_scale = 1e-12 brings it to 2e-6 dB.
TEST(Sweep, AgreesWithLinearizeOnAClosedLoop) {
  const SweepBuilder build = [](const SineParams& p) {
    Diagram dg;
    dg.add(std::make_shared<Sine>("r", p));
    dg.add(std::make_shared<Difference>("err"));
    dg.add(std::make_shared<testing_blocks::Gain>("k", 4.0));
    dg.add(make_plant1("plant"));
    dg.add(std::make_shared<Flexure>("stage"));
    dg.connect("r", "y", "err", "r");
    dg.connect("stage", "y", "err", "y");
    dg.connect("err", "e", "k", "u");
    dg.connect("k", "y", "plant", "u");
    dg.connect("plant", "y", "stage", "x");
    dg.finalize();
    return dg;
  };
  const Diagram ref = build(SineParams{});
  const auto lin = linearize(ref, ref.make_context(), ref.signal("r", "y"), ref.signal("stage", "y"),
                             {1e-6, 1e-6});
  // The loop must be stable for a steady state to exist.
  const Eigen::VectorXcd poles = lin.A.eigenvalues();
  double slowest = -std::numeric_limits<double>::infinity();
  for (const auto& p : poles) slowest = std::max(slowest, p.real());
  ASSERT_LT(slowest, 0.0);
  SweepOptions o;
  o.frequencies_hz = {10, 100, 300, 1000, 2000, 2500, 3000, 5000, 8000};
  o.amplitude = 1e-6;
  o.drive_unit = "m";
  o.settle_periods = 2;
  o.settle_time_min_s = 20.0 / -slowest;  // e^{−20} ≈ 2e-9
  o.measure_periods = 2;
  o.samples_per_period = 16;
  const auto pts = sine_sweep(build, ref.signal("stage", "y"), o, tight_solver());
  double max_db = 0, max_deg = 0;
  for (const auto& p : pts) {
    const cd g = lin.response(2 * kPi * p.f_hz);
    EXPECT_NEAR(p.mag_db, db(g), 0.01) << p.f_hz << " Hz";
    EXPECT_NEAR(phase_diff_deg(p.response, g), 0.0, 0.1) << p.f_hz << " Hz";
    max_db = std::max(max_db, std::abs(p.mag_db - db(g)));
    max_deg = std::max(max_deg, std::abs(phase_diff_deg(p.response, g)));
  }
  std::printf("closed loop, sweep vs linearize: max |dB error| %.3g, max |phase error| %.3g deg "
              "(slowest pole %.4g 1/s)\n", max_db, max_deg, slowest);
}

// A pure saturation σ(u) = sgn(u) min(ū, |u|) driven by A sin θ: the fundamental of
// the output is the describing function N(A) = (2/π)(asin r + r√(1 − r²)), r = ū/A
// (real: no phase), and the mean square of the clipped sine is
//   (2/π)[A²(θ0/2 − sin 2θ0 / 4) + ū²(π/2 − θ0)],  θ0 = asin r,
// so the residual is known in closed form. Below ū the block is the identity and the
// residual is rounding only. P = 512 keeps the aliased harmonics (amplitudes ~ 1/n²
// for the kinked wave, n ≥ 511) below 1e-5.
TEST(Sweep, SaturationShowsItsDescribingFunctionAndResidual) {
  const double u_bar = 1.0;
  const auto build = chain([u_bar] { return std::make_shared<Saturation>("sat", u_bar, "V"); }, "sat", "u");
  SweepOptions o;
  o.frequencies_hz = {50.0, 1000.0};
  o.settle_periods = 1;
  o.measure_periods = 2;
  o.samples_per_period = 512;
  const SignalRef out = signal_of(build, "sat", "y");

  o.amplitude = 2.0;
  const auto clipped = sine_sweep(build, out, o, SolverOptions{});
  const double r = u_bar / o.amplitude, th0 = std::asin(r);
  const double n_a = 2 / kPi * (th0 + r * std::sqrt(1 - r * r));
  const double ms = 2 / kPi * (o.amplitude * o.amplitude * (th0 / 2 - std::sin(2 * th0) / 4) +
                               u_bar * u_bar * (kPi / 2 - th0));
  const double fund_ms = std::pow(n_a * o.amplitude, 2) / 2;
  const double residual = std::sqrt(ms - fund_ms) / std::sqrt(fund_ms);
  for (const auto& p : clipped) {
    EXPECT_NEAR(p.response.real(), n_a, 1e-5) << p.f_hz << " Hz";
    EXPECT_NEAR(p.response.imag(), 0.0, 1e-5) << p.f_hz << " Hz";
    EXPECT_NEAR(p.residual, residual, 1e-3 * residual) << p.f_hz << " Hz";
    EXPECT_GT(p.residual, 0.05);
    std::printf("saturation A = 2 ū at %g Hz: G = %.7f%+.2gj (N(A) = %.7f), residual %.5f (closed form %.5f)\n",
                p.f_hz, p.response.real(), p.response.imag(), n_a, p.residual, residual);
  }

  o.amplitude = 0.5;  // never reaches ū: linear
  const auto linear = sine_sweep(build, out, o, SolverOptions{});
  for (const auto& p : linear) {
    EXPECT_NEAR(std::abs(p.response - 1.0), 0.0, 1e-12) << p.f_hz << " Hz";
    EXPECT_LT(p.residual, 1e-12) << p.f_hz << " Hz";
  }
}

// A held output: the DSP DAC (zero-order hold, Ts = 1/20 kHz, one sample of delay,
// 32-bit converter) driven at f = f_s/N. Sampled on P = m·N points per period (the
// right-continuous value at a tick is the new one), its fundamental is exactly
//   G = e^{−jθD} (1/m)(1 − e^{−jθ})/(1 − e^{−jθ/m}),   θ = 2π/N, D = 1,
// the hold's e^{−jθ/2} sinc-like lag seen on the measurement grid.
TEST(Sweep, HeldOutputOfASampledDacMatchesTheZeroOrderHold) {
  DspParams dp;
  dp.f_sample = 20e3;
  dp.bits = 32;
  dp.u_min = -2.0;
  dp.u_max = 2.0;
  dp.delay_samples = 1;
  const auto build = chain([dp] { return std::make_shared<DspDac>("dac", dp); }, "dac", "u");
  const SignalRef out = signal_of(build, "dac", "u_held");
  for (int n : {10, 25, 80}) {
    const int m = 4;
    SweepOptions o;
    o.frequencies_hz = {dp.f_sample / n};
    o.settle_periods = 1;
    o.measure_periods = 2;
    o.samples_per_period = m * n;
    const auto pts = sine_sweep(build, out, o, SolverOptions{});
    const double th = 2 * kPi / n;
    const cd j(0, 1);
    const cd exact = std::exp(-j * th * double(dp.delay_samples)) / double(m) * (1.0 - std::exp(-j * th)) /
                     (1.0 - std::exp(-j * th / double(m)));
    EXPECT_LT(std::abs(pts[0].response - exact), 1e-8) << "N = " << n;
    EXPECT_GT(pts[0].residual, 0.01) << "N = " << n;  // the staircase is not a sine
  }
}

// The correlation itself: exact for a mean, the fundamental and higher harmonics below P/2.
TEST(Sweep, ExtractFundamentalSeparatesMeanFundamentalAndHarmonics) {
  const int p = 16;
  std::vector<double> y;
  for (int k = 0; k < 3 * p; ++k) {
    const double th = 2 * kPi * k / p;
    y.push_back(3.0 + 2.0 * std::sin(th) - 0.5 * std::cos(th) + 0.7 * std::sin(3 * th) + 0.2 * std::cos(5 * th));
  }
  const auto f = extract_fundamental(y, p);
  EXPECT_NEAR(f.mean, 3.0, 1e-14);
  EXPECT_NEAR(f.phasor.real(), 2.0, 1e-14);
  EXPECT_NEAR(f.phasor.imag(), -0.5, 1e-14);
  EXPECT_NEAR(f.residual_rms, std::sqrt((0.7 * 0.7 + 0.2 * 0.2) / 2), 1e-14);
  EXPECT_THROW(extract_fundamental(std::vector<double>(20, 0.0), p), SimulationError);
  EXPECT_THROW(extract_fundamental(std::vector<double>(4, 0.0), 2), SimulationError);
}

TEST(Sweep, LogSpacedFrequencies) {
  const auto f = log_spaced_frequencies(1.0, 1000.0, 4);
  ASSERT_EQ(f.size(), 4u);
  EXPECT_EQ(f.front(), 1.0);
  EXPECT_NEAR(f[1], 10.0, 1e-12);
  EXPECT_NEAR(f[2], 100.0, 1e-10);
  EXPECT_EQ(f.back(), 1000.0);
  EXPECT_EQ(log_spaced_frequencies(5.0, 5.0, 1), std::vector<double>{5.0});
  EXPECT_THROW(log_spaced_frequencies(0.0, 10.0, 3), SimulationError);
  EXPECT_THROW(log_spaced_frequencies(10.0, 1.0, 3), SimulationError);
  EXPECT_THROW(log_spaced_frequencies(1.0, 10.0, 0), SimulationError);
}

/// Runs `f` and returns the SimulationError's text ("" if nothing was thrown).
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const SimulationError& e) {
    return e.what();
  }
  return "";
}

TEST(Sweep, RejectsBadOptionsNamingTheOptionValueAndRule) {
  const auto build = chain([] { return std::make_shared<testing_blocks::Lag>("lag", 1e-3); }, "lag", "u");
  const SignalRef out = signal_of(build, "lag", "y");
  SweepOptions good;
  good.frequencies_hz = {100.0};
  good.settle_periods = 1;
  good.measure_periods = 1;
  good.samples_per_period = 8;
  EXPECT_NO_THROW(sine_sweep(build, out, good, SolverOptions{}));

  struct Case {
    void (*edit)(SweepOptions&);
    const char* expect;
  };
  const Case cases[] = {
      {[](SweepOptions& o) { o.frequencies_hz.clear(); }, "frequencies_hz = [] (empty)"},
      {[](SweepOptions& o) { o.frequencies_hz = {10.0, -5.0}; }, "frequencies_hz[1] = -5 Hz violates frequency > 0"},
      {[](SweepOptions& o) { o.frequencies_hz = {0.0}; }, "frequencies_hz[0] = 0 Hz violates"},
      {[](SweepOptions& o) { o.frequencies_hz = {std::nan("")}; }, "frequencies_hz[0] = nan Hz violates"},
      {[](SweepOptions& o) { o.frequencies_hz = {INFINITY}; }, "frequencies_hz[0] = inf Hz violates"},
      {[](SweepOptions& o) { o.amplitude = 0.0; }, "amplitude = 0 V violates amplitude != 0"},
      {[](SweepOptions& o) { o.amplitude = INFINITY; }, "amplitude = inf V violates"},
      {[](SweepOptions& o) { o.offset = std::nan(""); }, "offset = nan V violates"},
      {[](SweepOptions& o) { o.settle_periods = 0; }, "settle_periods = 0 violates settle_periods >= 1"},
      {[](SweepOptions& o) { o.settle_time_min_s = -1.0; }, "settle_time_min_s = -1 s violates settle_time_min_s >= 0"},
      {[](SweepOptions& o) { o.measure_periods = 0; }, "measure_periods = 0 violates measure_periods >= 1"},
      {[](SweepOptions& o) { o.samples_per_period = 7; }, "samples_per_period = 7 violates samples_per_period >= 8"},
      {[](SweepOptions& o) { o.settle_time_min_s = 1e9; }, "sine_sweep: at f = 100 Hz: the run needs"},
  };
  for (const auto& c : cases) {
    SweepOptions o = good;
    c.edit(o);
    const std::string msg = error_of([&] { sine_sweep(build, out, o, SolverOptions{}); });
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "got: '" << msg << "', want: '" << c.expect << "'";
  }
  // A wide output, an output outside the diagram, no builder.
  EXPECT_NE(error_of([&] { sine_sweep(build, {0, 2}, good, SolverOptions{}); }).find("width 2"),
            std::string::npos);
  EXPECT_NE(error_of([&] { sine_sweep(build, {99, 1}, good, SolverOptions{}); }).find("at f = 100 Hz"),
            std::string::npos);
  EXPECT_THROW(sine_sweep(SweepBuilder{}, out, good, SolverOptions{}), SimulationError);
}

}  // namespace

}  // namespace test_sweep
