#include "scenarios/study.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/error.hpp"
#include "pztsim/version.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/preflight.hpp"

namespace pztsim::scenario {

namespace {

const std::string kSection = "montecarlo";

std::string trim(std::string_view t) {
  std::size_t a = 0, b = t.size();
  while (a < b && (t[a] == ' ' || t[a] == '\t')) ++a;
  while (b > a && (t[b - 1] == ' ' || t[b - 1] == '\t')) --b;
  return std::string(t.substr(a, b - a));
}

/// How a percentage reads in an argument.
enum class Relative { width, value };

/// An argument of a distribution: "P %" relative to the nominal value, or a quantity
/// of the key's unit. Throws ConfigIssue at key_path.
double argument(const std::string& text, Unit unit, double nominal, Relative relative, const std::string& key_path) {
  const std::string t = trim(text);
  const auto fail = [&](const std::string& why) -> double {
    throw ConfigIssue(key_path, key_path + " = \"" + text + "\": " + why);
  };
  if (!t.empty() && t.back() == '%') {
    std::string number = trim(std::string_view(t).substr(0, t.size() - 1));
    if (!number.empty() && number.front() == '+') number.erase(0, 1);
    double p = 0;
    try {
      p = parse_number(number);
    } catch (const UnitError& e) {
      return fail(std::string("expected a percentage such as \"3 %\": ") + e.what());
    }
    if (relative == Relative::width) {
      if (nominal == 0)
        return fail("a width relative to the nominal value is 0 when the nominal value is 0; give it in " +
                    std::string(si_symbol(unit)));
      return std::abs(nominal) * p / 100.0;
    }
    return nominal * (1.0 + p / 100.0);
  }
  try {
    return parse_quantity(t, unit);
  } catch (const UnitError& e) {
    return fail(std::string(e.what()) + ", or a percentage of the nominal value (\"" +
                (relative == Relative::width ? "3 %" : "-5 %") + "\")");
  }
}

std::string column_name(const std::string& path) {
  std::string c;
  for (char ch : path) {
    if (ch == '.' || ch == '[') {
      if (!c.empty() && c.back() != '_') c += '_';
    } else if (ch != ']') {
      c += ch;
    }
  }
  return c;
}

StudyParameter resolve_parameter(const Scenario& s, const StudyParameterSpec& p, std::size_t i) {
  const std::string at = kSection + ".parameters[" + std::to_string(i) + "]";
  if (p.path.compare(0, kSection.size(), kSection) == 0 &&
      (p.path.size() == kSection.size() || p.path[kSection.size()] == '.'))
    throw ConfigIssue(at + ".path", at + ".path = " + p.path + ": the keys of the study itself are not parameters");
  Scenario copy = s;
  ParameterBinding b;
  try {
    b = bind_parameter(copy, p.path);
  } catch (const ScenarioError& e) {
    throw ConfigIssue(at + ".path", at + ".path: " + e.message());
  }
  StudyParameter out;
  out.path = b.path;
  out.unit = b.unit;
  out.nominal = *b.value;
  out.column = column_name(b.path);
  for (std::size_t k = 0; k < p.also.size(); ++k) {
    const std::string key = at + ".also[" + std::to_string(k) + "]";
    const std::string& q = p.also[k];
    if (q.compare(0, kSection.size(), kSection) == 0 && (q.size() == kSection.size() || q[kSection.size()] == '.'))
      throw ConfigIssue(key, key + " = " + q + ": the keys of the study itself are not parameters");
    ParameterBinding t;
    try {
      t = bind_parameter(copy, q);
    } catch (const ScenarioError& e) {
      throw ConfigIssue(key, key + ": " + e.message());
    }
    if (t.unit != b.unit)
      throw ConfigIssue(key, key + " = " + t.path + " is in " + std::string(si_symbol(t.unit)) + ", " + at +
                                 ".path = " + b.path + " in " + std::string(si_symbol(b.unit)) +
                                 ": a tied key takes the same value, so it needs the same unit");
    if (t.path == b.path || std::find(out.also.begin(), out.also.end(), t.path) != out.also.end())
      throw ConfigIssue(key, key + " = " + t.path + " is given twice in " + at);
    out.also.push_back(t.path);
  }
  const auto value = [&](const std::string& text, const char* key) {
    return argument(text, b.unit, out.nominal, Relative::value, at + "." + key);
  };
  const auto value_or_nominal = [&](const std::string& text, const char* key) {
    return text.empty() ? out.nominal : value(text, key);
  };
  const auto width = [&](const std::string& text, const char* key) {
    const double w = argument(text, b.unit, out.nominal, Relative::width, at + "." + key);
    if (!(w >= 0)) throw ConfigIssue(at + "." + key, at + "." + key + " = \"" + text + "\" violates " + key + " >= 0");
    return w;
  };
  const auto ordered = [&](double low, double high, bool strict) {
    if (strict ? !(low < high) : !(low <= high))
      throw ConfigIssue(at + ".low", at + ".low = \"" + p.low + "\" (" + format_number(low) + " " +
                                         std::string(si_symbol(b.unit)) + ") violates low < high = \"" + p.high +
                                         "\" (" + format_number(high) + ")");
  };
  if (!p.levels.empty()) {
    for (std::size_t k = 0; k < p.levels.size(); ++k)
      out.levels.push_back(
          argument(p.levels[k], b.unit, out.nominal, Relative::value, at + ".levels[" + std::to_string(k) + "]"));
    return out;
  }
  const std::string& d = p.distribution;
  const std::string who = at;
  try {
    if (d == "normal") {
      out.distribution = Distribution::normal(value_or_nominal(p.mean, "mean"), width(p.sigma, "sigma"), who);
    } else if (d == "uniform") {
      const double lo = value(p.low, "low"), hi = value(p.high, "high");
      ordered(lo, hi, true);
      out.distribution = Distribution::uniform(lo, hi, who);
    } else if (d == "lognormal") {
      const double m = value_or_nominal(p.median, "median");
      if (!(m > 0))
        throw ConfigIssue(at + (p.median.empty() ? ".path" : ".median"),
                          at + (p.median.empty() ? ".path: the nominal value " : ".median = ") + format_number(m) +
                              " violates median > 0 (a lognormal parameter is positive)");
      out.distribution = Distribution::lognormal(m, p.sigma_log, who);
    } else if (d == "truncated_normal") {
      const double lo = value(p.low, "low"), hi = value(p.high, "high");
      ordered(lo, hi, true);
      const double sd = width(p.sigma, "sigma");
      if (!(sd > 0)) throw ConfigIssue(at + ".sigma", at + ".sigma = \"" + p.sigma + "\" violates sigma > 0");
      out.distribution = Distribution::truncated_normal(value_or_nominal(p.mean, "mean"), sd, lo, hi, who);
    } else if (d == "triangular") {
      const double lo = value(p.low, "low"), hi = value(p.high, "high");
      ordered(lo, hi, true);
      const double mode = value_or_nominal(p.mode, "mode");
      if (!(lo <= mode && mode <= hi))
        throw ConfigIssue(at + (p.mode.empty() ? ".low" : ".mode"),
                          at + ".mode = " + format_number(mode) + " violates low <= mode <= high (" +
                              format_number(lo) + " ... " + format_number(hi) + ")");
      out.distribution = Distribution::triangular(lo, mode, hi, who);
    } else if (d == "discrete") {
      if (p.values.empty())
        throw ConfigIssue(at + ".values", at + ".values is missing: a discrete parameter lists its values");
      std::vector<double> v;
      for (std::size_t k = 0; k < p.values.size(); ++k)
        v.push_back(
            argument(p.values[k], b.unit, out.nominal, Relative::value, at + ".values[" + std::to_string(k) + "]"));
      if (!p.weights.empty() && p.weights.size() != v.size())
        throw ConfigIssue(at + ".weights", at + ".weights has " + std::to_string(p.weights.size()) +
                                               " entries, values has " + std::to_string(v.size()) +
                                               ": give one weight per value");
      out.distribution =
          p.weights.empty() ? Distribution::discrete_uniform(v, who) : Distribution::discrete(v, p.weights, who);
    } else {
      throw ConfigIssue(at + ".distribution", at + ".distribution = " + d + " is not a distribution");
    }
  } catch (const SimulationError& e) {
    throw ConfigIssue(at, e.what());
  }
  return out;
}

Unit metric_kind(const std::string& metric) {
  if (metric == "settling_time_s" || metric == "saturated_time_s") return Unit::Time;
  if (metric == "peak_abs_u" || metric == "rms_error" || metric == "peak_error") return Unit::Length;
  return Unit::Dimensionless;
}

StudySpec resolve_spec(const StudySpecSpec& c, std::size_t i) {
  const std::string at = kSection + ".specs[" + std::to_string(i) + "]";
  StudySpec out;
  out.name = c.name;
  out.metric = c.metric;
  out.at_most = !c.max.empty();
  const std::string& text = out.at_most ? c.max : c.min;
  const std::string key = at + (out.at_most ? ".max" : ".min");
  const std::string t = trim(text);
  const auto fail = [&](const std::string& why) -> double {
    throw ConfigIssue(key, key + " = \"" + text + "\": " + why);
  };
  const auto number = [&](const std::string& n) -> double {
    try {
      return parse_number(n);
    } catch (const UnitError& e) {
      return fail(e.what());
    }
  };
  if (c.metric == "overshoot" && !t.empty() && t.back() == '%') {
    out.bound = number(trim(std::string_view(t).substr(0, t.size() - 1))) / 100.0;
  } else if (c.metric == "iae") {
    // m*s: a bare number in SI, or "VALUE LENGTH*s" ("2 nm*s").
    const auto star = t.rfind('*');
    if (star == std::string::npos) {
      out.bound = number(t);
    } else {
      if (trim(std::string_view(t).substr(star + 1)) != "s")
        fail("expected an IAE in m*s: a number, or a length times s such as \"2 nm*s\"");
      try {
        out.bound = parse_quantity(trim(std::string_view(t).substr(0, star)), Unit::Length);
      } catch (const UnitError& e) {
        fail(std::string(e.what()) + " (an IAE is a length times s, such as \"2 nm*s\")");
      }
    }
  } else {
    try {
      out.bound = parse_quantity(t, metric_kind(c.metric));
    } catch (const UnitError& e) {
      fail(std::string(e.what()) + (c.metric == "overshoot" ? ", or a percentage such as \"5 %\"" : ""));
    }
  }
  if (!std::isfinite(out.bound)) fail("the bound must be finite");
  return out;
}

DesignMethod method_of(const std::string& m) {
  if (m == "lhs") return DesignMethod::latin_hypercube;
  if (m == "sobol" || m == "saltelli") return DesignMethod::sobol;
  if (m == "grid") return DesignMethod::grid;
  return DesignMethod::random;
}

}  // namespace

bool StudySpec::passes(double value) const {
  if (!std::isfinite(value)) return false;
  return at_most ? value <= bound : value >= bound;
}

std::string_view metric_unit(std::string_view metric) {
  if (metric == "settling_time_s" || metric == "saturated_time_s") return "s";
  if (metric == "iae") return "m*s";
  if (metric == "peak_abs_u" || metric == "rms_error" || metric == "peak_error") return "m";
  if (metric == "switches") return "count";
  if (metric == "phase_deg") return "deg";
  return "1";
}

void StudyPlan::draw(std::uint64_t i, std::span<double> values) const {
  if (values.size() != parameters.size()) throw std::invalid_argument("StudyPlan::draw: one value per parameter");
  if (method == DesignMethod::grid) {
    std::vector<std::size_t> k(parameters.size());
    design->point(i, std::span<std::size_t>(k));
    for (std::size_t j = 0; j < k.size(); ++j) values[j] = parameters[j].levels[k[j]];
    return;
  }
  if (saltelli)
    saltelli_point(*design, i, values);
  else
    design->point(i, values);
  for (std::size_t j = 0; j < parameters.size(); ++j) values[j] = parameters[j].distribution->quantile(values[j]);
}

bool is_study(const Scenario& s) { return !s.montecarlo.parameters.empty(); }

StudyPlan compile_study(const Scenario& s, const StudyOverrides& overrides) {
  const MonteCarloSpec& m = s.montecarlo;
  if (m.parameters.empty())
    throw ConfigIssue(kSection + ".parameters", kSection + ".parameters is missing: scenario '" + s.name +
                                                    "' is no study (give montecarlo.parameters, see "
                                                    "docs/montecarlo.md)");
  if (m.stop_width > 0 && m.specs.empty())
    throw ConfigIssue(kSection + ".stop.width", kSection + ".stop.width = " + format_number(m.stop_width) +
                                                    " needs montecarlo.specs: the early stop is a rule on the "
                                                    "failure probability of each spec (docs/montecarlo.md)");
  StudyPlan plan;
  plan.method = method_of(m.method);
  plan.saltelli = m.method == "saltelli";
  plan.seed = overrides.seed.value_or(m.seed);
  plan.per_sample_design = m.design == "per_sample";
  plan.stop_width = m.stop_width;
  plan.traces_first = m.traces_first;
  plan.traces_worst = m.traces_worst;
  plan.position_limit = m.position_limit;
  std::vector<std::pair<std::string, std::string>> keys;  // every perturbed key, and where it is given
  for (std::size_t i = 0; i < m.parameters.size(); ++i) {
    plan.parameters.push_back(resolve_parameter(s, m.parameters[i], i));
    const std::string at = kSection + ".parameters[" + std::to_string(i) + "]";
    std::vector<std::pair<std::string, std::string>> mine = {{plan.parameters.back().path, at + ".path"}};
    for (std::size_t k = 0; k < plan.parameters.back().also.size(); ++k)
      mine.emplace_back(plan.parameters.back().also[k], at + ".also[" + std::to_string(k) + "]");
    for (const auto& [key, where] : mine) {
      for (const auto& [other, other_where] : keys)
        if (other == key)
          throw ConfigIssue(where, where + " = " + key + " is perturbed already, by " + other_where +
                                       ": each key takes one value per sample");
      keys.emplace_back(key, where);
    }
  }
  for (std::size_t i = 0; i < m.specs.size(); ++i) {
    plan.specs.push_back(resolve_spec(m.specs[i], i));
    // A spec holds on every row: its metric must be one that every case's rows have.
    const std::string& metric = m.specs[i].metric;
    const std::string at = kSection + ".specs[" + std::to_string(i) + "].metric";
    for (const CaseSpec& k : s.cases) {
      const auto refuse = [&](const std::string& why) {
        throw ConfigIssue(at, at + " = " + metric + ", but case '" + k.name + "' is a " + k.type + ": " + why);
      };
      if ((metric == "rms_error" || metric == "peak_error") && k.type == "step")
        refuse(
            "the tracking error is measured on the segments of a staircase, triangle or sine, and a step's row "
            "has none (bound settling_time_s, overshoot or iae)");
      if ((metric == "gain" || metric == "phase_deg") && k.type != "sine")
        refuse("gain and phase_deg are a sine's, at its frequency");
      if ((metric == "settling_time_s" || metric == "overshoot") && (k.type == "triangle" || k.type == "sine"))
        refuse("a scan line or a sine does not settle: bound rms_error or peak_error");
    }
  }
  const auto d = static_cast<std::int64_t>(plan.parameters.size());
  try {
    if (plan.method == DesignMethod::grid) {
      if (overrides.samples)
        throw ConfigIssue(kSection + ".method",
                          "-n " + std::to_string(*overrides.samples) +
                              ": a grid study (montecarlo.method: grid) has one sample per combination of its levels");
      std::vector<std::int64_t> levels;
      for (const auto& p : plan.parameters) levels.push_back(static_cast<std::int64_t>(p.levels.size()));
      plan.design = SampleDesign::grid(levels);
    } else {
      const auto n = static_cast<std::int64_t>(overrides.samples.value_or(static_cast<std::uint64_t>(m.samples)));
      if (plan.method == DesignMethod::latin_hypercube)
        plan.design = SampleDesign::latin_hypercube(plan.seed, n, d);
      else if (plan.saltelli) {
        if (2 * d > kSobolMaxDimension)
          throw ConfigIssue(kSection + ".parameters",
                            kSection + ".parameters has " + std::to_string(d) +
                                " parameters: a saltelli study of k parameters draws from a Sobol sequence of 2k "
                                "dimensions, at most 3667 (Boost.Random's table), so k <= 1833");
        plan.design = SampleDesign::sobol(plan.seed, n, 2 * d);
      } else if (plan.method == DesignMethod::sobol)
        plan.design = SampleDesign::sobol(plan.seed, n, d);
      else
        plan.design = SampleDesign::random(plan.seed, n, d);
    }
  } catch (const SimulationError& e) {
    throw ConfigIssue(kSection + (plan.method == DesignMethod::grid ? ".parameters" : ".samples"),
                      kSection + ": " + e.what());
  }
  plan.base_samples = plan.samples = plan.design->samples();
  if (plan.saltelli) {
    const std::uint64_t group = plan.parameters.size() + 2;
    if (plan.base_samples > static_cast<std::uint64_t>(kMaxDesignSamples) / group)
      throw ConfigIssue(kSection + ".samples", kSection + ".samples = " + std::to_string(plan.base_samples) +
                                                   " violates N (k + 2) <= 2^52 (a saltelli study of k = " +
                                                   std::to_string(plan.parameters.size()) +
                                                   " parameters runs N (k + 2) samples)");
    plan.samples = plan.base_samples * group;
  }
  return plan;
}

std::string study_identity(const Scenario& s, const StudyPlan& plan) {
  Scenario k = s;
  k.montecarlo.seed = plan.seed;
  const bool n_matters =
      plan.method == DesignMethod::latin_hypercube || plan.method == DesignMethod::grid || plan.saltelli;
  k.montecarlo.samples = n_matters ? static_cast<long>(plan.base_samples) : 0;
  // The kept traces are replays at the end: the rows do not depend on them.
  k.montecarlo.traces_first = k.montecarlo.traces_worst = 0;
  return std::string("pztsim ") + kVersion + "\n" + resolved_yaml(k);
}

}  // namespace pztsim::scenario
