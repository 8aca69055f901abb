#include "models/reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "core/simulator.hpp"

namespace pztsim {

Reference::Reference(std::string name, std::vector<ReferenceStep> steps, std::string unit)
    : Block(std::move(name)), steps_(std::move(steps)) {
  const auto fail = [&](std::size_t k, const std::string& why) {
    std::ostringstream os;
    os.precision(15);
    os << "step_reference block '" << this->name() << "': step " << k + 1 << " (t = " << steps_[k].time
       << " s, value = " << steps_[k].value << " " << unit << ") " << why;
    throw SimulationError(os.str());
  };
  if (steps_.empty()) throw SimulationError("step_reference block '" + this->name() + "': needs at least one step");
  for (std::size_t k = 0; k < steps_.size(); ++k) {
    if (!std::isfinite(steps_[k].time) || steps_[k].time < 0.0) fail(k, "must have a finite time >= 0 s");
    if (!std::isfinite(steps_[k].value)) fail(k, "must have a finite value");
    if (k > 0 && (!(steps_[k].time > steps_[k - 1].time) || same_instant(steps_[k].time, steps_[k - 1].time)))
      fail(k, "must come strictly after the step before it");
  }
  declare_discrete({"segment", "", static_cast<double>(segment_at(0.0))});
  declare_output({"r", 1, unit});
  declare_guard({"next_step", Direction::Rising});
  for (std::size_t k = 0; k < steps_.size(); ++k) {
    const std::string id = std::to_string(k + 1);
    declare_parameter({"t" + id, steps_[k].time, "s", "time of step " + id});
    declare_parameter({"r" + id, steps_[k].value, unit, "reference from step " + id + " on"});
  }
}

std::shared_ptr<Reference> Reference::step(std::string name, double value, double at) {
  return std::make_shared<Reference>(std::move(name), std::vector<ReferenceStep>{{at, value}});
}

int Reference::segment_at(double t) const {
  int n = 0;
  for (const auto& s : steps_)
    if (s.time <= t || same_instant(s.time, t)) ++n;
  return n;
}

double Reference::value_at(double t) const { return value_of(segment_at(t)); }

void Reference::outputs(double, ConstVec, ConstVec d, const Inputs&, MutVec y) const {
  y[0] = value_of(static_cast<int>(d[0]));
}

void Reference::guard_values(double t, ConstVec, ConstVec d, const Inputs&, MutVec g) const {
  const auto seg = static_cast<std::size_t>(d[0]);
  if (seg >= steps_.size()) {
    g[0] = -1.0;
    return;
  }
  const double tk = steps_[seg].time;
  g[0] = t - (tk - 32.0 * std::numeric_limits<double>::epsilon() * tk);
}

EventEffect Reference::on_guard(int, int, double t, MutVec, MutVec d, const Inputs&) const {
  const int seg = static_cast<int>(d[0]);
  const int next = std::max(seg + 1, segment_at(t));
  d[0] = std::min<double>(next, static_cast<double>(steps_.size()));
  return {true, false};
}

EventEffect Reference::refresh_modes(double t, ConstVec, MutVec d, const Inputs&) const {
  const int seg = static_cast<int>(d[0]);
  const int next = std::max(seg, segment_at(t));
  if (next == seg) return {};
  d[0] = next;
  return {true, false};
}

}  // namespace pztsim
