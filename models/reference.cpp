#include "models/reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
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
  declare_guard({"next_step", Direction::Rising, 1});  // t − t_k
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

CaseReference::CaseReference(std::string name, Params p, std::string unit) : Block(std::move(name)), p_(std::move(p)) {
  const auto fail = [&](const std::string& why) {
    throw SimulationError("case_reference block '" + this->name() + "': " + why);
  };
  bounds_.push_back(0.0);
  switch (p_.shape) {
    case Shape::staircase:
      if (p_.levels.empty() || p_.levels.size() != p_.dwells.size())
        fail("needs as many dwells as levels, and at least one");
      for (std::size_t k = 0; k < p_.levels.size(); ++k) {
        if (!std::isfinite(p_.levels[k])) fail("level " + std::to_string(k + 1) + " is not finite");
        if (!(std::isfinite(p_.dwells[k]) && p_.dwells[k] > 0)) fail("dwell " + std::to_string(k + 1) + " is not > 0");
        bounds_.push_back(bounds_.back() + p_.dwells[k]);
      }
      break;
    case Shape::triangle:
    case Shape::sine: {
      if (!(std::isfinite(p_.amplitude) && std::isfinite(p_.rate) && p_.rate > 0 && p_.count >= 1))
        fail("needs a finite amplitude, a rate > 0 and a count >= 1");
      const int m = p_.shape == Shape::triangle ? 2 * p_.count : 1;
      const double len = p_.shape == Shape::triangle ? 0.5 / p_.rate : p_.count / p_.rate;
      for (int j = 1; j <= m; ++j) bounds_.push_back(j * len);
      break;
    }
  }
  for (std::size_t j = 1; j < bounds_.size(); ++j)
    if (!(bounds_[j] > bounds_[j - 1]) || same_instant(bounds_[j], bounds_[j - 1]))
      fail("its segment boundaries do not increase strictly");
  declare_discrete({"segment", "", static_cast<double>(segment_at(0.0))});
  declare_output({"r", 1, std::move(unit)});
  declare_output({"segment", 1, "1"});
  declare_guard({"next_boundary", Direction::Rising, 1});  // t − t_k
}

int CaseReference::segment_at(double t) const {
  int n = 0;
  for (const double b : bounds_)
    if (b <= t || same_instant(b, t)) ++n;
  return n;
}

double CaseReference::value(int segment, double t) const {
  const int last = static_cast<int>(bounds_.size()) - 1;  // M
  switch (p_.shape) {
    case Shape::staircase:
      if (segment <= 0) return 0.0;
      return p_.levels[static_cast<std::size_t>(std::min(segment, last)) - 1];
    case Shape::triangle: {
      if (segment <= 0 || segment > last) return 0.0;
      const double th = 0.5 / p_.rate;
      const double tau = (t - bounds_[static_cast<std::size_t>(segment) - 1]) / th;
      return segment % 2 == 1 ? p_.amplitude * tau : p_.amplitude * (1.0 - tau);
    }
    case Shape::sine:
      if (segment <= 0 || segment > last) return 0.0;
      return p_.amplitude * std::sin(2.0 * std::numbers::pi * p_.rate * t);
  }
  return 0.0;
}

void CaseReference::outputs(double t, ConstVec, ConstVec d, const Inputs&, MutVec y) const {
  y[0] = value(static_cast<int>(d[0]), t);
  y[1] = d[0];
}

void CaseReference::guard_values(double t, ConstVec, ConstVec d, const Inputs&, MutVec g) const {
  const auto seg = static_cast<std::size_t>(d[0]);
  if (seg >= bounds_.size()) {
    g[0] = -1.0;
    return;
  }
  const double b = bounds_[seg];
  g[0] = t - (b - 32.0 * std::numeric_limits<double>::epsilon() * b);
}

EventEffect CaseReference::on_guard(int, int, double t, MutVec, MutVec d, const Inputs&) const {
  const int seg = static_cast<int>(d[0]);
  const int next = std::max(seg + 1, segment_at(t));
  d[0] = std::min<double>(next, static_cast<double>(bounds_.size()));
  return {true, false};
}

EventEffect CaseReference::refresh_modes(double t, ConstVec, MutVec d, const Inputs&) const {
  const int seg = static_cast<int>(d[0]);
  const int next = std::max(seg, segment_at(t));
  if (next == seg) return {};
  d[0] = next;
  return {true, false};
}

}  // namespace pztsim
