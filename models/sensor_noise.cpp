#include "models/sensor_noise.hpp"

#include <cmath>
#include <numbers>

#include "core/checks.hpp"
#include "core/error.hpp"
#include "core/random.hpp"
#include "models/dsp.hpp"

namespace pztsim {

namespace {

constexpr std::uint64_t kComponentShift = 48;  // counter = 2^48 (c + 1) + k
constexpr int kPerDecade = 3;                  // flicker corners per decade

double phi_of(const SensorNoiseParams& p) {
  const double tau = 1.0 / (2.0 * std::numbers::pi * p.f_s);
  return std::exp(-1.0 / (p.rate * tau));
}

}  // namespace

double sensor_noise_step_sigma(const SensorNoiseParams& p) {
  const double phi = phi_of(p);
  return p.rms * std::sqrt((1.0 + phi) / (1.0 - phi));
}

double sensor_noise_density(const SensorNoiseParams& p) {
  const double s = sensor_noise_step_sigma(p);
  return 2.0 * s * s / p.rate;
}

SensorNoise::SensorNoise(std::string name, SensorNoiseParams p) : Block(std::move(name)), p_(p) {
  using namespace converter_detail;
  const std::string& n = this->name();
  const std::string what = "sensor_noise";
  require_finite(what, n, "rms", p_.rms, "m");
  if (!(p_.rms >= 0.0)) reject(what, n, "rms", p_.rms, "m", "rms >= 0");
  require_positive(what, n, "f_s", p_.f_s, "Hz");
  require_positive(what, n, "rate", p_.rate, "Hz");
  if (!(p_.rate > p_.f_s)) reject(what, n, "rate", p_.rate, "Hz", "rate > f_s = " + value_text(p_.f_s, "Hz"));
  require_finite(what, n, "flicker_corner", p_.flicker_corner, "Hz");
  if (!(p_.flicker_corner >= 0.0)) reject(what, n, "flicker_corner", p_.flicker_corner, "Hz", "flicker_corner >= 0");
  if (p_.flicker_corner > 0.0 && !(p_.rms > 0.0))
    reject(what, n, "flicker_corner", p_.flicker_corner, "Hz", "rms > 0 (the 1/f density is rms's at the corner)");
  require_positive(what, n, "flicker_min", p_.flicker_min, "Hz");
  if (!(p_.flicker_min < 10.0 * p_.f_s)) reject(what, n, "flicker_min", p_.flicker_min, "Hz", "flicker_min < 10 f_s");
  require_finite(what, n, "drift_rate", p_.drift_rate, "m/s");
  require_finite(what, n, "walk", p_.walk, "m/sqrt(s)");
  if (!(p_.walk >= 0.0)) reject(what, n, "walk", p_.walk, "m/sqrt(s)", "walk >= 0");
  if (p_.sample > RandomStream::kMaxIndex)
    reject(what, n, "sample", static_cast<double>(p_.sample), "", "sample <= 2^32 - 1 = 4294967295");
  if (p_.stream > RandomStream::kMaxIndex)
    reject(what, n, "stream", static_cast<double>(p_.stream), "", "stream <= 2^32 - 1 = 4294967295");

  h_ = 1.0 / p_.rate;
  s_ = sensor_noise_step_sigma(p_);
  walk_step_ = p_.walk * std::sqrt(h_);
  v_ = 0.0;
  if (p_.flicker_corner > 0.0) {
    const double rho = std::pow(10.0, 1.0 / kPerDecade);
    v_ = sensor_noise_density(p_) * p_.flicker_corner * std::log(rho);
    const int count = static_cast<int>(std::ceil(kPerDecade * std::log10(10.0 * p_.f_s / p_.flicker_min))) + 1;
    for (int j = 0; j < count; ++j) {
      const double f = p_.flicker_min * std::pow(rho, j);
      const double a = std::exp(-2.0 * std::numbers::pi * f * h_);
      f_j_.push_back(f);
      a_j_.push_back(a);
      b_j_.push_back(std::sqrt(v_ * -std::expm1(-4.0 * std::numbers::pi * f * h_)));
    }
  }
  if (!(std::isfinite(s_) && std::isfinite(v_))) reject(what, n, "rate", p_.rate, "Hz", "a finite step size s");

  if (s_ > 0.0 || walk_step_ > 0.0 || !f_j_.empty()) declare_sample_period(h_);
  declare_output({"n", 1, "m"});
  declare_discrete({"white", "m", 0.0});
  declare_discrete({"walk", "m", 0.0});
  for (std::size_t j = 0; j < f_j_.size(); ++j) {
    std::string s = "flicker";
    s.append(std::to_string(j + 1));
    declare_discrete({s, "m", 0.0});
  }
  declare_parameter({"rms", p_.rms, "m", "RMS of the white part at y_analog (sensor bandwidth)"});
  declare_parameter({"f_s", p_.f_s, "Hz", "sensor bandwidth the noise is filtered by"});
  declare_parameter({"rate", p_.rate, "Hz", "noise step rate f_n"});
  declare_parameter({"flicker_corner", p_.flicker_corner, "Hz", "1/f corner (0: none)"});
  declare_parameter({"flicker_min", p_.flicker_min, "Hz", "lowest flicker corner f_min"});
  declare_parameter({"drift_rate", p_.drift_rate, "m/s", "thermal drift rate"});
  declare_parameter({"walk", p_.walk, "m/sqrt(s)", "drift random walk, RMS after 1 s"});
  declare_parameter({"seed", static_cast<double>(p_.seed), "", "noise key: seed"});
  declare_parameter({"sample", static_cast<double>(p_.sample), "", "noise key: Monte Carlo sample"});
  declare_parameter({"stream", static_cast<double>(p_.stream), "", "noise key: stream"});
}

void SensorNoise::step(std::int64_t k, MutVec d) const {
  const RandomStream rs(p_.seed, p_.sample, p_.stream);
  const auto draw = [&](std::uint64_t c) {
    return rs.normal(((c + 1) << kComponentShift) | static_cast<std::uint64_t>(k));
  };
  d[0] = s_ > 0.0 ? s_ * draw(0) : 0.0;
  if (k > 0 && walk_step_ > 0.0) d[1] += walk_step_ * draw(1);
  for (std::size_t j = 0; j < f_j_.size(); ++j) {
    const double nu = draw(2 + j);
    d[2 + j] = k == 0 ? std::sqrt(v_) * nu : a_j_[j] * d[2 + j] + b_j_[j] * nu;
  }
}

double SensorNoise::value(double t, ConstVec d) const {
  double n = p_.drift_rate * t;
  for (const double x : d) n += x;
  return n;
}

void SensorNoise::outputs(double t, ConstVec, ConstVec d, const Inputs&, MutVec y) const { y[0] = value(t, d); }

EventEffect SensorNoise::on_tick(std::int64_t k, double, MutVec, MutVec d, const Inputs&) const {
  step(k, d);
  return {true, false};
}

}  // namespace pztsim
