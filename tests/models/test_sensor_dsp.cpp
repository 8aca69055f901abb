// The sensor (models/sensor.hpp) and the DAC (models/dsp.hpp) against independent
// oracles: the analytic first-order step response sampled at the tick times, keyed
// noise statistics, quantisation by brute-force search over the explicit list of
// levels, whole-sample delays as index shifts, and validation messages.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "models/dsp.hpp"
#include "models/sensor.hpp"
#include "tests/core/test_blocks.hpp"

namespace test_sensor_dsp {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;
using namespace pztsim::testing_blocks;

namespace {

/// Records several signals and continuous states at every grid sample.
class MultiRecorder : public Observer {
 public:
  MultiRecorder(std::vector<SignalRef> sig, std::vector<int> states) : sig_(std::move(sig)), st_(std::move(states)) {
    v.resize(sig_.size());
    x.resize(st_.size());
  }
  void sample(const Diagram&, const Context& c, SampleKind k) override {
    if (k != SampleKind::Grid) return;
    t.push_back(c.t);
    for (std::size_t i = 0; i < sig_.size(); ++i) v[i].push_back(c.signals[static_cast<std::size_t>(sig_[i].offset)]);
    for (std::size_t i = 0; i < st_.size(); ++i) x[i].push_back(c.x[static_cast<std::size_t>(st_[i])]);
  }
  std::vector<double> t;
  std::vector<std::vector<double>> v, x;

 private:
  std::vector<SignalRef> sig_;
  std::vector<int> st_;
};

SolverOptions tight() {
  SolverOptions o;
  o.rtol = 1e-12;
  o.atol_scale = 1e-6;
  return o;
}

/// Index of the latest tick at or before t (grid points are never within 1e-6 Ts of a
/// tick unless they coincide with it).
std::int64_t tick_at(double t, double ts) { return static_cast<std::int64_t>(std::floor(t / ts + 1e-6)); }

/// Nearest level by brute force over the explicit level list min + c (max − min)/2^bits.
double nearest_level(double v, double lo, double hi, int bits) {
  const std::int64_t n = std::int64_t{1} << bits;
  const double q = (hi - lo) / static_cast<double>(n);
  double best = lo, best_err = std::numeric_limits<double>::infinity();
  for (std::int64_t c = 0; c < n; ++c) {
    const double level = lo + static_cast<double>(c) * q;
    const double err = std::abs(level - v);
    if (err < best_err) best = level, best_err = err;
  }
  return best;
}

SensorParams clean_sensor() {
  SensorParams p;
  p.sigma = 0.0;
  p.bits = 32;
  p.range_min = -1.5;
  p.range_max = 1.5;
  return p;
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

TEST(Sensor, StepResponseSampledAtTicksAndHeld) {
  const SensorParams p = clean_sensor();
  auto sen = std::make_shared<Sensor>("sen", p);
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", 1.0));
  dg.add(sen);
  dg.connect("src", "y", "sen", "y");
  dg.finalize();
  const double ts = 1.0 / p.f_adc, tau = 1.0 / (2.0 * std::numbers::pi * p.f_s);
  MultiRecorder rec({dg.signal("sen", "y_meas")}, {dg.state_index("sen", "y_f")});
  simulate(dg, dg.make_context(), 40 * ts, ts / 4, tight(), &rec);
  ASSERT_GE(rec.t.size(), 160u);
  for (std::size_t i = 0; i < rec.t.size(); ++i) {
    const double t = rec.t[i];
    const std::int64_t k = tick_at(t, ts);
    const double tk = static_cast<double>(k) * ts;
    EXPECT_NEAR(rec.v[0][i], 1.0 - std::exp(-tk / tau), 1e-9) << "t = " << t;
    EXPECT_NEAR(rec.x[0][i], 1.0 - std::exp(-t / tau), 1e-9) << "t = " << t;
  }
  // The hold is visible: between ticks the output lags the filtered state.
  EXPECT_GT(rec.x[0][1] - rec.v[0][1], 1e-3);
}

TEST(Sensor, NoiseIsKeyedAndHasTheDeclaredStatistics) {
  auto run = [](std::uint64_t seed, std::uint64_t stream, std::vector<double>* yf) {
    SensorParams p;
    p.bits = 32;
    p.seed = seed;
    p.stream = stream;
    Diagram dg;
    dg.add(std::make_shared<Constant>("src", 2e-6));
    dg.add(std::make_shared<Sensor>("sen", p));
    dg.connect("src", "y", "sen", "y");
    dg.finalize();
    const double ts = 1.0 / p.f_adc;
    MultiRecorder rec({dg.signal("sen", "y_meas")}, {dg.state_index("sen", "y_f")});
    SolverOptions o;
    simulate(dg, dg.make_context(), 19999.5 * ts, ts, o, &rec);
    // grid points 0 … 19999 coincide with ticks 0 … 19999; the last sample is t_end itself
    EXPECT_EQ(rec.t.size(), 20001u);
    rec.x[0].resize(20000);
    rec.v[0].resize(20000);
    if (yf) *yf = rec.x[0];
    return rec.v[0];
  };
  std::vector<double> yf;
  const auto a = run(7, 0, &yf);
  const auto b = run(7, 0, nullptr);
  const auto c = run(8, 0, nullptr);
  const auto d = run(7, 1, nullptr);
  ASSERT_EQ(a.size(), 20000u);
  EXPECT_EQ(a, b);
  int differ_c = 0, differ_d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ_c += a[i] != c[i], differ_d += a[i] != d[i];
  EXPECT_GT(differ_c, 19900);
  EXPECT_GT(differ_d, 19900);

  const double sigma = 4.7e-9;
  const double n = static_cast<double>(a.size());
  double sum = 0, sum2 = 0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += a[i] - yf[i];
  const double mean = sum / n;
  for (std::size_t i = 0; i < a.size(); ++i) sum2 += (a[i] - yf[i] - mean) * (a[i] - yf[i] - mean);
  const double sd = std::sqrt(sum2 / (n - 1));
  EXPECT_LT(std::abs(mean), 5 * sigma / std::sqrt(n));
  EXPECT_LT(std::abs(sd - sigma), 5 * sigma / std::sqrt(2 * n));
}

TEST(Sensor, QuantisationToNearestCodeAndClipping) {
  const Quantizer q{-15e-6, 15e-6, 16};
  const double step = 30e-6 / 65536.0;
  EXPECT_DOUBLE_EQ(q.step(), step);
  EXPECT_EQ(q.quantise(0.0), 0.0);  // mid-tread: zero is a level
  for (int i = 0; i <= 2000; ++i) {
    const double v = -15e-6 + (30e-6 - step) * i / 2000.0 + 1e-13 * std::sin(i);
    const double got = q.quantise(v);
    EXPECT_LE(std::abs(got - v), step / 2 * (1 + 1e-9)) << v;
    const double c = (got + 15e-6) / step;  // an integer code
    EXPECT_NEAR(c, std::round(c), 1e-6);
  }
  EXPECT_EQ(q.quantise(-1.0), -15e-6);
  EXPECT_EQ(q.quantise(-15e-6 - 3 * step), -15e-6);
  EXPECT_DOUBLE_EQ(q.quantise(1.0), 15e-6 - step);
  EXPECT_DOUBLE_EQ(q.quantise(15e-6), 15e-6 - step);
  // Small converter against the brute-force list of levels.
  const Quantizer q4{-1.0, 1.0, 4};
  for (int i = -60; i <= 60; ++i) {
    const double v = i * 0.0371;
    EXPECT_DOUBLE_EQ(q4.quantise(v), nearest_level(v, -1.0, 1.0, 4)) << v;
  }
  // bits = 32 accepted, 33 rejected.
  SensorParams p;
  p.bits = 32;
  EXPECT_NO_THROW(Sensor("s32", p));
  EXPECT_DOUBLE_EQ(Sensor("s32", p).quantizer().step(), 30e-6 / 4294967296.0);
  p.bits = 33;
  EXPECT_THROW(Sensor("s33", p), SimulationError);
}

TEST(Sensor, QuantisedSamplesInASimulation) {
  SensorParams p;
  p.sigma = 0.0;
  p.bits = 4;
  p.range_min = -1.0;
  p.range_max = 1.0;
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", 1.7));  // beyond the range: clips at the top code
  dg.add(std::make_shared<Sensor>("sen", p));
  dg.connect("src", "y", "sen", "y");
  dg.finalize();
  const double ts = 1.0 / p.f_adc, tau = 1.0 / (2.0 * std::numbers::pi * p.f_s);
  MultiRecorder rec({dg.signal("sen", "y_meas")}, {});
  simulate(dg, dg.make_context(), 30 * ts, ts, tight(), &rec);
  for (std::size_t i = 0; i < rec.t.size(); ++i) {
    const double yf = 1.7 * (1.0 - std::exp(-rec.t[i] / tau));
    EXPECT_DOUBLE_EQ(rec.v[0][i], nearest_level(yf, -1.0, 1.0, 4)) << rec.t[i];
  }
  EXPECT_DOUBLE_EQ(rec.v[0].back(), 0.875);
}

TEST(Sensor, DelayShiftsTheSampleSequence) {
  SensorParams p0;
  p0.seed = 42;
  SensorParams p3 = p0;
  p3.delay_samples = 3;
  Diagram dg;
  dg.add(std::make_shared<Ramp>("src", 0.002));  // 2 µm per ms: 10 µm at the end, inside the range
  dg.add(std::make_shared<Sensor>("s0", p0));
  dg.add(std::make_shared<Sensor>("s3", p3));
  dg.connect("src", "y", "s0", "y");
  dg.connect("src", "y", "s3", "y");
  dg.finalize();
  EXPECT_EQ(dg.block(2).discrete_states().size(), 4u);
  const double ts = 1.0 / p0.f_adc;
  MultiRecorder rec({dg.signal("s0", "y_meas"), dg.signal("s3", "y_meas")}, {});
  simulate(dg, dg.make_context(), 100.5 * ts, ts / 2, SolverOptions{}, &rec);
  int checked = 0;
  for (std::size_t i = 0; i < rec.t.size(); ++i) {
    const std::int64_t k = tick_at(rec.t[i], ts);
    if (k < 3) {
      EXPECT_EQ(rec.v[1][i], 0.0);
      continue;
    }
    // the undelayed value at tick k − 3 was recorded at grid point i − 6 (two per tick)
    ASSERT_EQ(tick_at(rec.t[i - 6], ts), k - 3);
    EXPECT_EQ(rec.v[1][i], rec.v[0][i - 6]) << rec.t[i];
    ++checked;
  }
  EXPECT_GT(checked, 190);
  EXPECT_NE(rec.v[0][150], rec.v[0][152]);
}

TEST(Dsp, RampIsQuantisedDelayedAndHeld) {
  for (int delay : {0, 1, 2}) {
    DspParams p;
    p.bits = 6;
    p.u_min = -1.0;
    p.u_max = 1.0;
    p.delay_samples = delay;
    const double ts = 1.0 / p.f_sample;
    const double slope = 0.03 / ts;  // 0.03 per sample: reaches the top of the range at tick 33
    Diagram dg;
    dg.add(std::make_shared<Ramp>("src", slope));
    dg.add(std::make_shared<DspDac>("dac", p));
    dg.connect("src", "y", "dac", "u");
    dg.finalize();
    EXPECT_FALSE(dg.block(1).direct_feedthrough(0));
    MultiRecorder rec({dg.signal("dac", "u_held")}, {});
    simulate(dg, dg.make_context(), 45 * ts, ts / 3, SolverOptions{}, &rec);
    for (std::size_t i = 0; i < rec.t.size(); ++i) {
      const std::int64_t k = tick_at(rec.t[i], ts);
      const double expect =
          k < delay ? 0.0 : nearest_level(slope * static_cast<double>(k - delay) * ts, -1.0, 1.0, 6);
      EXPECT_DOUBLE_EQ(rec.v[0][i], expect) << "delay " << delay << " t = " << rec.t[i];
    }
    EXPECT_DOUBLE_EQ(rec.v[0].back(), 1.0 - 2.0 / 64.0);  // clipped at the top code
  }
}

TEST(Dsp, ClippedFlagMarksHeldValuesFromInputsBeyondTheRangeWithTheirDelay) {
  // The flag travels with the value through the delay line: it is 1 exactly when the
  // held value came from an input below min − q/2 or above max − q/2.
  for (int delay : {0, 2}) {
    DspParams p;
    p.bits = 6;
    p.u_min = -1.0;
    p.u_max = 1.0;
    p.delay_samples = delay;
    const double ts = 1.0 / p.f_sample;
    const double slope = 0.03 / ts;
    Diagram dg;
    dg.add(std::make_shared<Ramp>("src", slope));
    dg.add(std::make_shared<DspDac>("dac", p));
    dg.connect("src", "y", "dac", "u");
    dg.finalize();
    MultiRecorder rec({dg.signal("dac", "clipped")}, {});
    simulate(dg, dg.make_context(), 45 * ts, ts / 3, SolverOptions{}, &rec);
    const double q = 2.0 / 64.0;
    int ones = 0;
    for (std::size_t i = 0; i < rec.t.size(); ++i) {
      const std::int64_t k = tick_at(rec.t[i], ts);
      const double u = slope * static_cast<double>(k - delay) * ts;  // the input held now
      const double expect = k < delay ? 0.0 : (u > 1.0 - q / 2 ? 1.0 : 0.0);
      EXPECT_EQ(rec.v[0][i], expect) << "delay " << delay << " t = " << rec.t[i];
      ones += rec.v[0][i] == 1.0;
    }
    EXPECT_GT(ones, 0);
  }
}

TEST(Dsp, NegativeRampClipsAtTheBottom) {
  DspParams p;
  p.bits = 16;
  p.delay_samples = 1;
  const double ts = 1.0 / p.f_sample;
  const double slope = -0.1 / ts;  // −0.1 V per sample, below −2 V after 20 samples
  Diagram dg;
  dg.add(std::make_shared<Ramp>("src", slope));
  dg.add(std::make_shared<DspDac>("dac", p));
  dg.connect("src", "y", "dac", "u");
  dg.finalize();
  MultiRecorder rec({dg.signal("dac", "u_held")}, {});
  simulate(dg, dg.make_context(), 30 * ts, ts, SolverOptions{}, &rec);
  const double q = 14.0 / 65536.0;
  for (std::size_t i = 0; i < rec.t.size(); ++i) {
    const std::int64_t k = tick_at(rec.t[i], ts);
    if (k < 1) {
      EXPECT_EQ(rec.v[0][i], 0.0);
      continue;
    }
    const double u = slope * static_cast<double>(k - 1) * ts;
    const double got = rec.v[0][i];
    if (u <= -2.0) {
      EXPECT_EQ(got, -2.0);
    } else {
      EXPECT_LE(std::abs(got - u), q / 2 * (1 + 1e-9));
      const double c = (got + 2.0) / q;
      EXPECT_NEAR(c, std::round(c), 1e-6);
    }
  }
  EXPECT_EQ(rec.v[0].back(), -2.0);
}

TEST(Sensor, ValidationNamesTheParameter) {
  struct Case {
    const char* param;
    void (*edit)(SensorParams&);
  };
  const Case cases[] = {
      {"f_s", [](SensorParams& p) { p.f_s = 0.0; }},
      {"f_s", [](SensorParams& p) { p.f_s = std::numeric_limits<double>::infinity(); }},
      {"f_adc", [](SensorParams& p) { p.f_adc = -20e3; }},
      {"f_adc", [](SensorParams& p) { p.f_adc = std::nan(""); }},
      {"sigma", [](SensorParams& p) { p.sigma = -1e-9; }},
      {"sigma", [](SensorParams& p) { p.sigma = std::nan(""); }},
      {"bits", [](SensorParams& p) { p.bits = 0; }},
      {"bits", [](SensorParams& p) { p.bits = 33; }},
      {"range_min", [](SensorParams& p) { p.range_min = 15e-6; }},
      {"range_min", [](SensorParams& p) { p.range_min = -std::numeric_limits<double>::infinity(); }},
      {"range_max", [](SensorParams& p) { p.range_max = std::nan(""); }},
      {"delay_samples", [](SensorParams& p) { p.delay_samples = -1; }},
      {"delay_samples", [](SensorParams& p) { p.delay_samples = 65; }},
      {"sample", [](SensorParams& p) { p.sample = 4294967296u; }},
      {"stream", [](SensorParams& p) { p.stream = 4294967296u; }},
  };
  for (const auto& c : cases) {
    SensorParams p;
    c.edit(p);
    const std::string msg = error_of([&] { Sensor s("my_sensor", p); });
    EXPECT_NE(msg.find("my_sensor"), std::string::npos) << c.param;
    EXPECT_NE(msg.find(c.param), std::string::npos) << msg;
    EXPECT_NE(msg.find("violates"), std::string::npos) << msg;
  }
  SensorParams ok;
  ok.sigma = 0.0;
  ok.delay_samples = 64;
  ok.bits = 1;
  ok.sample = 4294967295u;
  ok.stream = 4294967295u;
  EXPECT_NO_THROW(Sensor("edge", ok));
}

TEST(Dsp, ValidationNamesTheParameter) {
  struct Case {
    const char* param;
    void (*edit)(DspParams&);
  };
  const Case cases[] = {
      {"f_sample", [](DspParams& p) { p.f_sample = 0.0; }},
      {"f_sample", [](DspParams& p) { p.f_sample = std::numeric_limits<double>::infinity(); }},
      {"bits", [](DspParams& p) { p.bits = 0; }},
      {"bits", [](DspParams& p) { p.bits = 33; }},
      {"u_min", [](DspParams& p) { p.u_min = 12.0; }},
      {"u_min", [](DspParams& p) { p.u_min = std::nan(""); }},
      {"u_max", [](DspParams& p) { p.u_max = std::numeric_limits<double>::infinity(); }},
      {"delay_samples", [](DspParams& p) { p.delay_samples = -1; }},
      {"delay_samples", [](DspParams& p) { p.delay_samples = 65; }},
  };
  for (const auto& c : cases) {
    DspParams p;
    c.edit(p);
    const std::string msg = error_of([&] { DspDac d("my_dac", p); });
    EXPECT_NE(msg.find("my_dac"), std::string::npos) << c.param;
    EXPECT_NE(msg.find(c.param), std::string::npos) << msg;
  }
  DspParams ok;
  ok.bits = 32;
  ok.delay_samples = 64;
  EXPECT_NO_THROW(DspDac("edge", ok));
}

}  // namespace test_sensor_dsp
