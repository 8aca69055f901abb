// The sensor's analog noise and drift (models/sensor_noise.hpp) against independent
// references: the variance of first-order-filtered piecewise-constant white noise at
// and between the steps (closed form of the AR(1) recursion, here through CVODE on the
// sensor's filter), its correlation over one ADC period; the 1/f part's PSD slope and
// level by an averaged Hann periodogram (Goertzel sums, not the synthesis); the drift
// rate through the filter against the exact ramp response, the random walk's variance
// across keys; same key, same trace; another sample, another trace; validation.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdint>
#include <functional>
#include <iostream>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/random.hpp"
#include "core/simulator.hpp"
#include "models/sensor.hpp"
#include "models/sensor_noise.hpp"
#include "tests/core/test_blocks.hpp"

namespace test_sensor_noise {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;
using namespace pztsim::testing_blocks;

namespace {

/// Records y_f of block "sen" at every grid sample.
class YfRecorder : public Observer {
 public:
  explicit YfRecorder(int state) : st_(state) {}
  void sample(const Diagram&, const Context& c, SampleKind k) override {
    if (k != SampleKind::Grid) return;
    t.push_back(c.t);
    y.push_back(c.x[static_cast<std::size_t>(st_)]);
  }
  std::vector<double> t, y;

 private:
  int st_;
};

/// The clean sensor (no ADC noise, 32 bits) fed y = y_in, with the noise block n.
struct NoiseRun {
  std::vector<double> t, y;
  SimulationStats stats;
};
NoiseRun run_sensor(const SensorNoiseParams& n, double t_end, double grid, double y_in = 0.0) {
  SensorParams p;
  p.sigma = 0.0;
  p.bits = 32;
  p.range_min = -1.0;
  p.range_max = 1.0;
  p.f_s = n.f_s;
  p.noise_input = true;
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", y_in));
  dg.add(std::make_shared<Sensor>("sen", p));
  dg.add(std::make_shared<SensorNoise>("noise", n));
  dg.connect("src", "y", "sen", "y");
  dg.connect("noise", "n", "sen", "n");
  dg.finalize();
  YfRecorder rec(dg.state_index("sen", "y_f"));
  SolverOptions o;
  o.rtol = 1e-10;
  o.atol_scale = 1e-6;
  NoiseRun r;
  r.stats = simulate(dg, dg.make_context(), t_end, grid, o, &rec).stats;
  r.t = rec.t;
  r.y = rec.y;
  return r;
}

double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (const double x : v) s += x;
  return s / static_cast<double>(v.size());
}
double variance_of(const std::vector<double>& v) {
  const double m = mean_of(v);
  double s = 0;
  for (const double x : v) s += (x - m) * (x - m);
  return s / static_cast<double>(v.size() - 1);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const SimulationError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// White part: at the steps y_f is the AR(1) y_k+1 = φ y_k + (1 − φ) a_k, var σ_a²;
// half-way between steps φ_θ² σ_a² + (1 − φ_θ)² s²; the correlation over one ADC
// period (10 steps) φ^10.
TEST(SensorNoise, WhiteNoiseAtTheAnalogOutputHasTheExactFilteredVariance) {
  SensorNoiseParams n;
  n.rms = 5e-9;
  n.seed = 3;
  const double h = 1.0 / n.rate, tau = 1.0 / (2 * std::numbers::pi * n.f_s), phi = std::exp(-h / tau);
  const double s = n.rms * std::sqrt((1 + phi) / (1 - phi));
  EXPECT_NEAR(sensor_noise_step_sigma(n), s, 1e-15);
  // Record at half steps; skip the first 2 ms (y_f starts at 0, 10 τ).
  const NoiseRun r = run_sensor(n, 0.2, h / 2);
  std::vector<double> at_steps, mid;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    if (r.t[i] < 2e-3) continue;
    (i % 2 == 0 ? at_steps : mid).push_back(r.y[i]);
  }
  ASSERT_GT(at_steps.size(), 35000u);
  // Standard error of a sample variance of an AR(1) series: 2σ⁴/N (1 + φ²)/(1 − φ²).
  const double n_eff = static_cast<double>(at_steps.size()) * (1 - phi * phi) / (1 + phi * phi);
  const double var = variance_of(at_steps), want = n.rms * n.rms, se = want * std::sqrt(2 / n_eff);
  std::cout << "  var at steps " << var << " m^2, exact " << want << " (se " << se << ")\n";
  EXPECT_NEAR(var, want, 5 * se);
  const double ph = std::exp(-h / 2 / tau), want_mid = ph * ph * want + (1 - ph) * (1 - ph) * s * s;
  EXPECT_NEAR(variance_of(mid), want_mid, 5 * se);
  EXPECT_LT(want_mid, want);
  // Correlation over 10 steps (one 20 kHz ADC period).
  const double m = mean_of(at_steps);
  double c = 0;
  for (std::size_t i = 0; i + 10 < at_steps.size(); ++i) c += (at_steps[i] - m) * (at_steps[i + 10] - m);
  c /= static_cast<double>(at_steps.size() - 10) * var;
  EXPECT_NEAR(c, std::pow(phi, 10), 5 / std::sqrt(n_eff));
  // Every step restarts the integrator.
  EXPECT_GE(r.stats.clock_ticks, 40000);
  EXPECT_GE(r.stats.restarts, 40000);
  // The density: S_0 = 2 s² h, and its h → 0 limit 2 σ_a²/(π f_s) within 1 % here.
  EXPECT_NEAR(sensor_noise_density(n), 2 * s * s * h, 1e-30);
  EXPECT_NEAR(sensor_noise_density(n), 2 * want / (std::numbers::pi * n.f_s), 0.01 * sensor_noise_density(n));
}

// Flicker part: the sum of its processes (the discrete states after step()), by an
// averaged Hann periodogram: log-log slope −1 ± 0.05 over 10 f_min … f_s (30 Hz …
// 1 kHz: f_min = 3 Hz, f_s = 1 kHz, f_n = 50 kHz) and the level S_0 f_c/f within 10 %.
TEST(SensorNoise, FlickerNoiseHasAOneOverFSpectrum) {
  SensorNoiseParams n;
  n.rms = 5e-9;
  n.f_s = 1e3;
  n.rate = 50e3;
  n.flicker_corner = 300.0;
  n.flicker_min = 3.0;
  n.seed = 11;
  const SensorNoise blk("noise", n);
  const std::size_t states = 2 + blk.flicker_corners().size();
  std::vector<double> d(states, 0.0);
  const std::size_t seg = 16384, segments = 128;
  std::vector<double> x(seg * segments);
  for (std::size_t k = 0; k < x.size(); ++k) {
    blk.step(static_cast<std::int64_t>(k), d);
    double f = 0;
    for (std::size_t j = 2; j < states; ++j) f += d[j];
    x[k] = f;
  }
  const double fs = n.rate, df = fs / static_cast<double>(seg);
  std::vector<double> w(seg);
  double w2 = 0;
  for (std::size_t i = 0; i < seg; ++i) {
    w[i] = 0.5 - 0.5 * std::cos(2 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(seg));
    w2 += w[i] * w[i];
  }
  // One-sided PSD at bin b, averaged over the segments (Goertzel-free: a direct sum).
  const auto psd_at = [&](std::size_t b) {
    double acc = 0;
    const double om = 2 * std::numbers::pi * static_cast<double>(b) / static_cast<double>(seg);
    const std::complex<double> step = std::polar(1.0, -om);
    for (std::size_t sgi = 0; sgi < segments; ++sgi) {
      std::complex<double> z = 1.0, sum = 0.0;
      const double* xs = x.data() + sgi * seg;
      for (std::size_t i = 0; i < seg; ++i) {
        sum += w[i] * xs[i] * z;
        z *= step;
        if ((i & 1023) == 1023) z /= std::abs(z);
      }
      acc += std::norm(sum);
    }
    return 2 * acc / (fs * w2 * static_cast<double>(segments));
  };
  const double s0 = sensor_noise_density(n);
  std::vector<double> lf, lp;
  for (int q = 0; q <= 10; ++q) {
    const double f = 30.0 * std::pow(1000.0 / 30.0, q / 10.0);
    const auto b0 = static_cast<std::size_t>(std::lround(f / df));
    double p = 0;
    for (std::size_t b = b0 - 4; b <= b0 + 4; b += 2) p += psd_at(b) / 5;
    const double fb = static_cast<double>(b0) * df;
    lf.push_back(std::log10(fb));
    lp.push_back(std::log10(p));
    std::cout << "  f " << fb << " Hz: PSD / (S_0 f_c/f) = " << p / (s0 * n.flicker_corner / fb) << "\n";
    EXPECT_NEAR(p / (s0 * n.flicker_corner / fb), 1.0, 0.1) << "f = " << fb << " Hz";
  }
  const double mf = mean_of(lf), mp = mean_of(lp);
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < lf.size(); ++i) sxy += (lf[i] - mf) * (lp[i] - mp), sxx += (lf[i] - mf) * (lf[i] - mf);
  const double slope = sxy / sxx;
  std::cout << "  flicker PSD slope over 30 Hz ... 1 kHz: " << slope << " per decade\n";
  EXPECT_NEAR(slope, -1.0, 0.05);
}

// Drift rate through the filter from y_f(0) = 0: y_f = ḋ (t − τ (1 − e^(−t/τ))), within
// the integrator's absolute tolerance (1e-12 m). With the rate alone the block has no
// steps.
TEST(SensorNoise, DriftRateMatchesTheRampResponse) {
  SensorNoiseParams n;
  n.drift_rate = 2e-6;  // m/s
  const double tau = 1.0 / (2 * std::numbers::pi * n.f_s);
  const NoiseRun r = run_sensor(n, 5e-3, 1e-5, 1e-7);
  ASSERT_GT(r.t.size(), 400u);
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    const double t = r.t[i];
    const double want = n.drift_rate * (t - tau * -std::expm1(-t / tau)) + 1e-7 * -std::expm1(-t / tau);
    EXPECT_NEAR(r.y[i], want, 1e-11) << "t = " << t;
  }
  EXPECT_EQ(r.stats.clock_ticks, 101);  // the ADC's alone: 5 ms at 20 kHz, k = 0 … 100
}

// Random walk: var(w(t)) = σ_w² t, across 2000 Monte Carlo samples at t = 0.5 s and 1 s.
TEST(SensorNoise, RandomWalkVarianceGrowsLinearly) {
  SensorNoiseParams n;
  n.f_s = 100.0;
  n.rate = 2000.0;
  n.walk = 3e-9;  // m/√s
  std::vector<double> half, one;
  for (std::uint64_t sm = 0; sm < 2000; ++sm) {
    n.sample = sm;
    const SensorNoise blk("noise", n);
    std::vector<double> d(2, 0.0);
    for (std::int64_t k = 0; k <= 2000; ++k) {
      blk.step(k, d);
      if (k == 1000) half.push_back(d[1]);
    }
    one.push_back(d[1]);
  }
  const double se = std::sqrt(2.0 / 2000.0);
  EXPECT_NEAR(variance_of(half) / (n.walk * n.walk * 0.5), 1.0, 5 * se);
  EXPECT_NEAR(variance_of(one) / (n.walk * n.walk * 1.0), 1.0, 5 * se);
  EXPECT_NEAR(mean_of(one), 0.0, 5 * n.walk / std::sqrt(2000.0));
}

TEST(SensorNoise, SameKeySameTraceAnotherSampleAnotherTrace) {
  SensorNoiseParams n;
  n.rms = 5e-9;
  n.flicker_corner = 100.0;
  n.walk = 1e-9;
  n.seed = 5;
  n.sample = 17;
  const NoiseRun a = run_sensor(n, 5e-3, 5e-6), b = run_sensor(n, 5e-3, 5e-6);
  n.sample = 18;
  const NoiseRun c = run_sensor(n, 5e-3, 5e-6);
  n.sample = 17;
  n.stream = 1;
  const NoiseRun d = run_sensor(n, 5e-3, 5e-6);
  ASSERT_EQ(a.y.size(), b.y.size());
  EXPECT_EQ(a.y, b.y);
  std::size_t differ_c = 0, differ_d = 0;
  for (std::size_t i = 1; i < a.y.size(); ++i) differ_c += a.y[i] != c.y[i], differ_d += a.y[i] != d.y[i];
  EXPECT_EQ(differ_c, a.y.size() - 1);
  EXPECT_EQ(differ_d, a.y.size() - 1);
  // The ADC's own draws (counter k) are not among the analog ones.
  const RandomStream rs(5, 17, 0);
  EXPECT_NE(rs.normal(0), rs.normal(std::uint64_t{1} << 48));
}

TEST(SensorNoise, ValidationNamesTheParameter) {
  const auto bad = [](const std::function<void(SensorNoiseParams&)>& f) {
    SensorNoiseParams p;
    f(p);
    return error_of([&] { SensorNoise("n", p); });
  };
  EXPECT_EQ(bad([](auto& p) { p.rms = -1e-9; }), "sensor_noise block 'n': parameter rms = -1e-09 m violates rms >= 0");
  EXPECT_EQ(bad([](auto& p) { p.rate = 1e3; }),
            "sensor_noise block 'n': parameter rate = 1000 Hz violates rate > f_s = 4970 Hz");
  EXPECT_EQ(bad([](auto& p) { p.flicker_corner = 10; }),
            "sensor_noise block 'n': parameter flicker_corner = 10 Hz violates rms > 0 (the 1/f density is rms's at "
            "the corner)");
  EXPECT_EQ(bad([](auto& p) { p.walk = -1; }),
            "sensor_noise block 'n': parameter walk = -1 m/sqrt(s) violates walk >= 0");
  EXPECT_EQ(bad([](auto& p) { p.flicker_min = 1e5; }),
            "sensor_noise block 'n': parameter flicker_min = 100000 Hz violates flicker_min < 10 f_s");
}

}  // namespace test_sensor_noise
