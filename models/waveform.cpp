#include "models/waveform.hpp"

#include <cmath>
#include <numbers>

#include "core/checks.hpp"
#include "core/error.hpp"

namespace pztsim {

Sine::Sine(std::string name, SineParams p) : Block(std::move(name)), p_(std::move(p)) {
  const std::string who = "sine block '" + this->name() + "'";
  require_finite(p_.frequency_hz > 0.0, who, "frequency", p_.frequency_hz, "Hz", "frequency > 0 (finite)");
  require_finite(true, who, "offset", p_.offset, p_.unit, "offset finite");
  require_finite(true, who, "amplitude", p_.amplitude, p_.unit, "amplitude finite");
  require_finite(true, who, "phase", p_.phase, "rad", "phase finite");
  declare_output({"y", 1, p_.unit});
  std::string rate = p_.unit;
  rate.append("/s");
  declare_output({"ydot", 1, rate});
  declare_parameter({"offset", p_.offset, p_.unit, "mean value"});
  declare_parameter({"amplitude", p_.amplitude, p_.unit, "peak deviation from the offset"});
  declare_parameter({"frequency", p_.frequency_hz, "Hz", "frequency"});
  declare_parameter({"phase", p_.phase, "rad", "phase at t = 0"});
}

void Sine::outputs(double t, ConstVec, ConstVec, const Inputs&, MutVec y) const {
  const double w = 2.0 * std::numbers::pi * p_.frequency_hz;
  y[0] = p_.offset + p_.amplitude * std::sin(w * t + p_.phase);
  y[1] = w * p_.amplitude * std::cos(w * t + p_.phase);
}

}  // namespace pztsim
