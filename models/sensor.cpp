#include "models/sensor.hpp"

#include <cmath>
#include <numbers>

#include "core/error.hpp"
#include "core/random.hpp"

namespace pztsim {

Sensor::Sensor(std::string name, SensorParams p) : Block(std::move(name)), p_(p) {
  using namespace converter_detail;
  const std::string& n = this->name();
  const std::string what = "sensor";
  require_positive(what, n, "f_s", p_.f_s, "Hz");
  require_positive(what, n, "f_adc", p_.f_adc, "Hz");
  if (!std::isfinite(1.0 / p_.f_adc)) reject(what, n, "f_adc", p_.f_adc, "Hz", "1/f_adc finite");
  require_finite(what, n, "sigma", p_.sigma, "m");
  if (!(p_.sigma >= 0.0)) reject(what, n, "sigma", p_.sigma, "m", "sigma >= 0");
  require_int_range(what, n, "bits", p_.bits, 1, 32);
  require_range_order(what, n, "range_min", p_.range_min, "range_max", p_.range_max, "m");
  if (!std::isfinite(p_.range_max - p_.range_min))
    reject(what, n, "range_max", p_.range_max, "m", "range_max - range_min finite");
  require_int_range(what, n, "delay_samples", p_.delay_samples, 0, 64);
  // The noise key's sample and stream have 32 bits each of the Philox counter (core/random.hpp).
  if (p_.sample > RandomStream::kMaxIndex)
    reject(what, n, "sample", static_cast<double>(p_.sample), "", "sample <= 2^32 - 1 = 4294967295");
  if (p_.stream > RandomStream::kMaxIndex)
    reject(what, n, "stream", static_cast<double>(p_.stream), "", "stream <= 2^32 - 1 = 4294967295");
  tau_ = 1.0 / (2.0 * std::numbers::pi * p_.f_s);
  if (!(std::isfinite(tau_) && tau_ > 0.0)) reject(what, n, "f_s", p_.f_s, "Hz", "tau = 1/(2 pi f_s) finite and > 0");
  q_ = Quantizer{p_.range_min, p_.range_max, p_.bits};
  delay_ = DelayLine{p_.delay_samples};

  declare_sample_period(1.0 / p_.f_adc);
  declare_state({"y_f", "m", 1e-6, 0.0});
  declare_input({"y", 1, "m"});
  if (p_.noise_input) declare_input({"n", 1, "m"});
  declare_output({"y_meas", 1, "m"});
  declare_output({"y_analog", 1, "m"});
  declare_discrete({"y_meas", "m", 0.0});
  for (int i = 0; i < p_.delay_samples; ++i) {
    std::string s = "delay_";
    s.append(std::to_string(i));
    declare_discrete({s, "m", 0.0});
  }
  declare_parameter({"f_s", p_.f_s, "Hz", "first-order sensor bandwidth, tau = 1/(2 pi f_s)"});
  declare_parameter({"f_adc", p_.f_adc, "Hz", "ADC sample rate, Ts = 1/f_adc"});
  declare_parameter({"sigma", p_.sigma, "m", "white noise standard deviation per sample"});
  declare_parameter({"bits", static_cast<double>(p_.bits), "", "ADC resolution, 2^bits codes"});
  declare_parameter({"range_min", p_.range_min, "m", "ADC range, lowest level (code 0)"});
  declare_parameter(
      {"range_max", p_.range_max, "m", "ADC range top; top code = range_max - (range_max - range_min)/2^bits"});
  declare_parameter(
      {"delay_samples", static_cast<double>(p_.delay_samples), "samples", "transport delay in whole samples"});
  declare_parameter({"seed", static_cast<double>(p_.seed), "", "noise key: seed"});
  declare_parameter({"sample", static_cast<double>(p_.sample), "", "noise key: Monte Carlo sample"});
  declare_parameter({"stream", static_cast<double>(p_.stream), "", "noise key: stream"});
}

double Sensor::noise(std::int64_t k) const {
  if (p_.sigma == 0.0) return 0.0;
  return p_.sigma * RandomStream(p_.seed, p_.sample, p_.stream).normal(static_cast<std::uint64_t>(k));
}

void Sensor::outputs(double, ConstVec x, ConstVec d, const Inputs&, MutVec y) const {
  y[0] = d[0];
  y[1] = x[0];
}

void Sensor::derivatives(double, ConstVec x, ConstVec, const Inputs& u, MutVec xdot) const {
  const double in = p_.noise_input ? u.scalar(0) + u.scalar(1) : u.scalar(0);
  xdot[0] = (in - x[0]) / tau_;
}

EventEffect Sensor::on_tick(std::int64_t k, double, MutVec x, MutVec d, const Inputs&) const {
  const double sample = q_.quantise(x[0] + noise(k));
  const double out = delay_.shift(k, sample, d.subspan(1));
  const bool changed = out != d[0];
  d[0] = out;
  return {changed, false};
}

}  // namespace pztsim
