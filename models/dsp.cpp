#include "models/dsp.hpp"

#include <algorithm>
#include <cmath>

#include "core/checks.hpp"
#include "core/error.hpp"

namespace pztsim {

namespace converter_detail {

void reject(const std::string& what, const std::string& block, const std::string& param, double value,
            const std::string& unit, const std::string& rule) {
  throw_violation(what + " block '" + block + "'", param, value, unit, rule);
}

void require_positive(const std::string& what, const std::string& block, const std::string& param, double value,
                      const std::string& unit) {
  if (!(std::isfinite(value) && value > 0.0)) {
    std::string rule = param;
    rule.append(" > 0 (finite)");
    reject(what, block, param, value, unit, rule);
  }
}

void require_finite(const std::string& what, const std::string& block, const std::string& param, double value,
                    const std::string& unit) {
  if (!std::isfinite(value)) {
    std::string rule = param;
    rule.append(" finite");
    reject(what, block, param, value, unit, rule);
  }
}

void require_int_range(const std::string& what, const std::string& block, const std::string& param, int value, int lo,
                       int hi) {
  if (value < lo || value > hi) {
    std::string rule = std::to_string(lo);
    rule.append(" <= ").append(param).append(" <= ").append(std::to_string(hi));
    reject(what, block, param, static_cast<double>(value), "", rule);
  }
}

void require_range_order(const std::string& what, const std::string& block, const std::string& lo_name, double lo,
                         const std::string& hi_name, double hi, const std::string& unit) {
  require_finite(what, block, lo_name, lo, unit);
  require_finite(what, block, hi_name, hi, unit);
  if (!(lo < hi)) {
    std::string rule = lo_name;
    rule.append(" < ").append(hi_name).append(" (").append(hi_name).append(" = ").append(value_text(hi, unit));
    rule.append(")");
    reject(what, block, lo_name, lo, unit, rule);
  }
}

}  // namespace converter_detail

double Quantizer::codes() const { return std::ldexp(1.0, bits); }

double Quantizer::step() const { return (max - min) / codes(); }

double Quantizer::code(double v) const {
  const double c = std::round((v - min) / step());
  if (std::isnan(c)) return c;
  return std::clamp(c, 0.0, codes() - 1.0);
}

double Quantizer::quantise(double v) const { return min + code(v) * step(); }

double DelayLine::shift(std::int64_t k, double value, MutVec slots) const {
  if (length <= 0) return value;
  const auto slot = static_cast<std::size_t>(k % length);
  const double out = slots[slot];
  slots[slot] = value;
  return out;
}

DspDac::DspDac(std::string name, DspParams p) : Block(std::move(name)), p_(std::move(p)) {
  using namespace converter_detail;
  const std::string& n = this->name();
  const std::string what = "dsp_dac";
  require_positive(what, n, "f_sample", p_.f_sample, "Hz");
  if (!(std::isfinite(1.0 / p_.f_sample))) reject(what, n, "f_sample", p_.f_sample, "Hz", "1/f_sample finite");
  require_int_range(what, n, "bits", p_.bits, 1, 32);
  require_range_order(what, n, "u_min", p_.u_min, "u_max", p_.u_max, p_.unit);
  if (!std::isfinite(p_.u_max - p_.u_min)) reject(what, n, "u_max", p_.u_max, p_.unit, "u_max - u_min finite");
  require_int_range(what, n, "delay_samples", p_.delay_samples, 0, 64);
  q_ = Quantizer{p_.u_min, p_.u_max, p_.bits};
  delay_ = DelayLine{p_.delay_samples};

  declare_sample_period(1.0 / p_.f_sample);
  declare_input({"u", 1, p_.unit});
  declare_output({"u_held", 1, p_.unit});
  declare_output({"clipped", 1, ""});
  declare_discrete({"u_held", p_.unit, 0.0});
  for (int i = 0; i < p_.delay_samples; ++i) {
    std::string s = "delay_";
    s.append(std::to_string(i));
    declare_discrete({s, p_.unit, 0.0});
  }
  declare_discrete({"clipped", "", 0.0});
  for (int i = 0; i < p_.delay_samples; ++i) {
    std::string s = "clip_delay_";
    s.append(std::to_string(i));
    declare_discrete({s, "", 0.0});
  }
  declare_parameter({"f_sample", p_.f_sample, "Hz", "sample rate, Ts = 1/f_sample"});
  declare_parameter({"bits", static_cast<double>(p_.bits), "", "DAC resolution, 2^bits codes"});
  declare_parameter({"u_min", p_.u_min, p_.unit, "lowest output level (code 0)"});
  declare_parameter({"u_max", p_.u_max, p_.unit, "top of the range; top code = u_max - (u_max - u_min)/2^bits"});
  declare_parameter(
      {"delay_samples", static_cast<double>(p_.delay_samples), "samples", "computation delay in whole samples"});
}

void DspDac::outputs(double, ConstVec, ConstVec d, const Inputs&, MutVec y) const {
  y[0] = d[0];
  y[1] = d[1 + static_cast<std::size_t>(p_.delay_samples)];
}

EventEffect DspDac::on_tick(std::int64_t k, double, MutVec, MutVec d, const Inputs& u) const {
  const double v = u.scalar(0);
  const std::size_t D = static_cast<std::size_t>(p_.delay_samples);
  const double half = 0.5 * q_.step();
  const double clip = (v < q_.min - half || v > q_.max - half) ? 1.0 : 0.0;
  const double out = delay_.shift(k, q_.quantise(v), d.subspan(1, D));
  d[1 + D] = delay_.shift(k, clip, d.subspan(2 + D, D));
  const bool changed = out != d[0];
  d[0] = out;
  return {changed, false};
}

}  // namespace pztsim
