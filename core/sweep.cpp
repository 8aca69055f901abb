#include "core/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

#include "core/checks.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace pztsim {

namespace {

/// Upper bound on the output-grid points of one frequency's run.
constexpr double kMaxGridPoints = 1e9;

[[noreturn]] void reject(const std::string& option, const std::string& value, const std::string& rule) {
  throw_violation("sine_sweep", option, value, rule);
}

/// Records one scalar signal on the grid points j_first … j_first + n − 1 of step dt.
/// At an instant with several samples (an event pair, a restart probe) the last one
/// wins: values are right-continuous.
class GridRecorder : public Observer {
 public:
  GridRecorder(SignalRef signal, double dt, std::int64_t j_first, std::int64_t n)
      : offset_(signal.offset),
        dt_(dt),
        j_first_(j_first),
        values_(static_cast<std::size_t>(n), std::numeric_limits<double>::quiet_NaN()),
        seen_(static_cast<std::size_t>(n), 0) {}

  void sample(const Diagram&, const Context& ctx, SampleKind kind) override {
    if (kind == SampleKind::EventBefore) return;
    const double jd = std::round(ctx.t / dt_);
    const auto n = static_cast<std::int64_t>(values_.size());
    if (!(jd >= static_cast<double>(j_first_)) || jd >= static_cast<double>(j_first_ + n)) return;
    const auto j = static_cast<std::int64_t>(jd);
    if (!same_instant(ctx.t, static_cast<double>(j) * dt_)) return;
    const auto i = static_cast<std::size_t>(j - j_first_);
    values_[i] = ctx.signals[static_cast<std::size_t>(offset_)];
    seen_[i] = 1;
  }

  /// Index of the first grid point never sampled, or −1 when all were.
  std::int64_t first_missing() const {
    for (std::size_t i = 0; i < seen_.size(); ++i)
      if (!seen_[i]) return static_cast<std::int64_t>(i);
    return -1;
  }
  const std::vector<double>& values() const { return values_; }

 private:
  int offset_;
  double dt_;
  std::int64_t j_first_;
  std::vector<double> values_;
  std::vector<char> seen_;
};

/// K = max(settle_periods, ⌈settle_time_min_s · f⌉), with a relative slack of 1e-9 so
/// that a product that should be a whole number is not pushed up by rounding.
double settle_period_count(const SweepOptions& o, double f) {
  const double periods = o.settle_time_min_s * f;
  const double by_time = std::ceil(periods - 1e-9 * std::max(1.0, periods));
  return std::max(static_cast<double>(o.settle_periods), by_time);
}

}  // namespace

Fundamental extract_fundamental(std::span<const double> samples, int samples_per_period) {
  if (samples_per_period < 3)
    throw_violation("extract_fundamental", "samples_per_period", samples_per_period, "", "samples_per_period >= 3");
  const auto p = static_cast<std::size_t>(samples_per_period);
  if (samples.empty() || samples.size() % p != 0)
    throw_violation("extract_fundamental", "samples", std::to_string(samples.size()) + " values",
                    "a positive multiple of samples_per_period = " + std::to_string(samples_per_period) +
                        " values (whole periods)");
  std::vector<double> s(p), c(p);
  for (std::size_t k = 0; k < p; ++k) {
    const double theta = 2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(p);
    s[k] = std::sin(theta);
    c[k] = std::cos(theta);
  }
  const double n = static_cast<double>(samples.size());
  double sum = 0.0;
  for (double v : samples) sum += v;
  const double mean = sum / n;
  double a = 0.0, b = 0.0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const double v = samples[k] - mean;
    a += v * s[k % p];
    b += v * c[k % p];
  }
  a *= 2.0 / n;
  b *= 2.0 / n;
  double rest = 0.0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const double e = samples[k] - mean - (a * s[k % p] + b * c[k % p]);
    rest += e * e;
  }
  Fundamental out;
  out.mean = mean;
  out.phasor = {a, b};
  out.residual_rms = std::sqrt(rest / n);
  return out;
}

void validate_sweep_options(const SweepOptions& o) {
  if (o.frequencies_hz.empty()) reject("frequencies_hz", "[] (empty)", "'at least one frequency'");
  for (std::size_t i = 0; i < o.frequencies_hz.size(); ++i) {
    const double f = o.frequencies_hz[i];
    if (!(std::isfinite(f) && f > 0.0))
      reject("frequencies_hz[" + std::to_string(i) + "]", value_text(f, "Hz"), "frequency > 0 (finite)");
  }
  if (!(std::isfinite(o.amplitude) && o.amplitude != 0.0))
    reject("amplitude", value_text(o.amplitude, o.drive_unit), "amplitude != 0 (finite)");
  if (!std::isfinite(o.offset)) reject("offset", value_text(o.offset, o.drive_unit), "offset finite");
  if (o.settle_periods < 1) reject("settle_periods", std::to_string(o.settle_periods), "settle_periods >= 1");
  if (!(std::isfinite(o.settle_time_min_s) && o.settle_time_min_s >= 0.0))
    reject("settle_time_min_s", value_text(o.settle_time_min_s, "s"), "settle_time_min_s >= 0 (finite)");
  if (o.measure_periods < 1) reject("measure_periods", std::to_string(o.measure_periods), "measure_periods >= 1");
  if (o.samples_per_period < 8)
    reject("samples_per_period", std::to_string(o.samples_per_period), "samples_per_period >= 8");
}

std::vector<SweepPoint> sine_sweep(const SweepBuilder& build, const SignalRef& output, const SweepOptions& options,
                                   const SolverOptions& solver, const SweepProgress& progress) {
  validate_sweep_options(options);
  if (!build) throw SimulationError("sine_sweep: no diagram builder given");
  if (output.width != 1)
    throw SimulationError("sine_sweep: the output signal has width " + std::to_string(output.width) +
                          "; it must have width 1");
  const std::size_t total = options.frequencies_hz.size();
  const double p = static_cast<double>(options.samples_per_period);
  const double m = static_cast<double>(options.measure_periods);
  std::vector<SweepPoint> points;
  points.reserve(total);
  for (std::size_t i = 0; i < total; ++i) {
    const double f = options.frequencies_hz[i];
    const std::string where = "sine_sweep: at f = " + format_value(f) + " Hz: ";
    const double k = settle_period_count(options, f);
    const double grid_points = (k + m) * p;
    if (!(grid_points <= kMaxGridPoints))
      throw SimulationError(where + "the run needs " + format_value(k + m) + " periods of " + format_value(p) +
                            " samples, more than " + format_value(kMaxGridPoints) +
                            " grid points; lower settle_time_min_s or samples_per_period");
    const double dt = 1.0 / (f * p);
    const auto j_first = static_cast<std::int64_t>(k * p);
    const auto n = static_cast<std::int64_t>(m * p);
    const double t_end = grid_points * dt;

    SineParams drive;
    drive.offset = options.offset;
    drive.amplitude = options.amplitude;
    drive.frequency_hz = f;
    drive.phase = 0.0;
    drive.unit = options.drive_unit;

    SolverOptions opt = solver;
    if (!(opt.max_step > 0.0) || opt.max_step > dt) opt.max_step = dt;

    GridRecorder recorder(output, dt, j_first, n);
    try {
      Diagram dg = build(drive);
      dg.finalize();
      if (output.offset < 0 || output.offset >= dg.num_signals())
        throw SimulationError("the output signal (offset " + std::to_string(output.offset) +
                              ") is not a signal of the built diagram (" + std::to_string(dg.num_signals()) +
                              " signals)");
      simulate(dg, dg.make_context(), t_end, dt, opt, &recorder);
    } catch (const SimulationError& e) {
      throw SimulationError(where + e.what());
    }
    if (const auto missing = recorder.first_missing(); missing >= 0)
      throw SimulationError(
          where + "no sample was recorded at t = " + format_value(static_cast<double>(j_first + missing) * dt) + " s");

    const Fundamental fund = extract_fundamental(recorder.values(), options.samples_per_period);
    SweepPoint pt;
    pt.f_hz = f;
    pt.response = fund.phasor / options.amplitude;
    pt.mag_db = 20.0 * std::log10(std::abs(pt.response));
    pt.phase_deg = std::arg(pt.response) * 180.0 / std::numbers::pi;
    if (!points.empty()) {
      const double prev = points.back().phase_deg;
      pt.phase_deg += 360.0 * std::round((prev - pt.phase_deg) / 360.0);
    }
    const double fund_rms = std::abs(fund.phasor) / std::numbers::sqrt2;
    if (fund_rms > 0.0)
      pt.residual = fund.residual_rms / fund_rms;
    else
      pt.residual = fund.residual_rms > 0.0 ? std::numeric_limits<double>::infinity() : 0.0;
    pt.output_mean = fund.mean;
    pt.settle_periods = static_cast<int>(k);
    points.push_back(pt);
    if (progress) progress(points.size(), total);
  }
  return points;
}

std::vector<double> log_spaced_frequencies(double f_min, double f_max, int count) {
  const char* who = "log_spaced_frequencies";
  require_finite(f_min > 0.0, who, "f_min", f_min, "Hz", "f_min > 0 (finite)");
  require_finite(f_max >= f_min, who, "f_max", f_max, "Hz",
                 "f_max >= f_min = " + value_text(f_min, "Hz") + " (finite)");
  require(count >= 1, who, "count", count, "", "count >= 1");
  std::vector<double> f(static_cast<std::size_t>(count));
  if (count == 1) {
    f[0] = f_min;
    return f;
  }
  const double span = std::log(f_max / f_min);
  for (int i = 0; i < count; ++i)
    f[static_cast<std::size_t>(i)] = f_min * std::exp(span * static_cast<double>(i) / (count - 1));
  f.front() = f_min;
  f.back() = f_max;
  return f;
}

}  // namespace pztsim
