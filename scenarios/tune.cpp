#include "scenarios/tune.hpp"

#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

#include <Eigen/Dense>

#include "core/interrupt.hpp"
#include "core/statistics.hpp"
#include "scenarios/block_factories.hpp"
#include "scenarios/montecarlo.hpp"
#include "scenarios/params.hpp"
#include "scenarios/preflight.hpp"
#include "scenarios/runner.hpp"
#include "scenarios/study.hpp"
#include "scenarios/units.hpp"

namespace pztsim::scenario {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string trim(std::string_view t) {
  std::size_t a = 0, b = t.size();
  while (a < b && (t[a] == ' ' || t[a] == '\t')) ++a;
  while (b > a && (t[b - 1] == ' ' || t[b - 1] == '\t')) --b;
  return std::string(t.substr(a, b - a));
}

double quantity(const std::string& text, Unit unit, const std::string& key) {
  try {
    return parse_quantity(trim(text), unit);
  } catch (const UnitError& e) {
    throw ConfigIssue(key, key + " = \"" + text + "\": " + e.what());
  }
}

std::string fixed(double v, const char* f) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

/// Runs f(i) for i = 0 … n − 1 on up to `threads` threads; the first exception (an
/// Interrupted too) is rethrown on the caller's thread.
template <class F>
void parallel_for(std::size_t n, unsigned threads, F f) {
  const std::size_t workers = std::min<std::size_t>(std::max(1u, threads), n);
  if (workers <= 1) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
  std::mutex m;
  std::size_t next = 0;
  std::exception_ptr error;
  const auto work = [&] {
    for (;;) {
      std::size_t i;
      {
        const std::lock_guard<std::mutex> lock(m);
        if (next >= n || error) return;
        i = next++;
      }
      try {
        f(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(m);
        if (!error) error = std::current_exception();
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

/// The cost of one run (see the header).
double run_cost(const output::RunRecord& r, double T, double band) {
  if (r.status != "ok") return 11.0 * T;
  if (r.metrics.settled) return r.metrics.settling_time_s;
  const double e = std::abs(r.metrics.final_error_m);
  const double excess = std::isfinite(e) && e > band ? std::log(e / band) : (std::isfinite(e) ? 0.0 : 9.0);
  return T * (1.0 + std::min(9.0, excess));
}

/// Eigenvalues' largest real part of the linearised plant closed by a continuous PID.
double pid_loop_abscissa(const LinearModel& plant, const ControllerSpec& c) {
  const Eigen::Index n = plant.A.rows();
  const bool filter = c.pid.kd > 0;
  const Eigen::Index m = n + 1 + (filter ? 1 : 0);
  const double kdf = filter ? c.pid.kd / c.pid.tf : 0.0;
  // u = kp e + ki I + (kd/tf)(e − w), e = −y = −C x (D = 0: checked by the caller).
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(m, m);
  const Eigen::VectorXd b = plant.B.col(0);
  const Eigen::RowVectorXd cr = plant.C.row(0);
  M.topLeftCorner(n, n) = plant.A - (c.pid.kp + kdf) * b * cr;
  M.block(0, n, n, 1) = c.pid.ki * b;
  if (filter) M.block(0, n + 1, n, 1) = -kdf * b;
  M.block(n, 0, 1, n) = -cr;
  if (filter) {
    M.block(n + 1, 0, 1, n) = -cr / c.pid.tf;
    M(n + 1, n + 1) = -1.0 / c.pid.tf;
  }
  const Eigen::VectorXcd ev = M.eigenvalues();
  double worst = -kInf;
  for (Eigen::Index i = 0; i < ev.size(); ++i) worst = std::max(worst, ev[i].real());
  return worst;
}

struct Evaluator {
  const Scenario& s;
  const TuneProblem& p;
  unsigned threads;
  Scenario base;  ///< the tuned controller alone
  std::optional<LinearModel> plant;
  double largest_step = 0;

  Evaluator(const Scenario& scenario, const TuneProblem& problem, unsigned t)
      : s(scenario), p(problem), threads(t), base(scenario) {
    base.controllers = {s.controllers[p.controller]};
    base.baseline = p.name;
    if (p.type == "nsc" || p.type == "lq") base.controllers[0].nsc.checks = "warn";
    for (const auto& k : s.cases) largest_step = std::max(largest_step, std::abs(k.step));
    if (p.stable && (p.type == "pid" || p.type == "pid_aw")) {
      LinearModel lin = linearize_plant_at_rest(s).model;
      if (lin.D.size() == 0 || lin.D.cwiseAbs().maxCoeff() == 0) plant = std::move(lin);
    }
  }

  Evaluation operator()(std::span<const double> values) const {
    Evaluation ev;
    ev.values.assign(values.begin(), values.end());
    const double T = s.duration;
    const double P = 100.0 * T * static_cast<double>(std::max<std::size_t>(1, s.cases.size()));
    Scenario t = base;
    std::string why;
    for (std::size_t i = 0; i < p.parameters.size() && why.empty(); ++i) {
      const ParameterBinding b = bind_parameter(t, "controllers[0]." + p.parameters[i].key);
      if (const auto bad = b.violation(values[i])) why = *bad;
      *b.value = values[i];
    }
    if (why.empty())
      if (const auto bad = first_violation(t)) why = *bad;
    if (why.empty() && (p.type == "nsc" || p.type == "lq")) {
      Scenario strict = t;
      strict.controllers[0].nsc.checks = "strict";
      ev.beyond_checks = first_violation(strict).has_value();
    }
    if (!why.empty()) {
      ev.violation = 1;
      ev.why = "breaks a rule of the scenario: " + why;
      ev.objective = 11.0 * T * static_cast<double>(s.cases.size());
      ev.penalised = ev.objective + 2 * P;
      return ev;
    }
    double v = 0;
    const auto violate = [&](double amount, const std::string& text) {
      if (!(amount > 0)) return;
      v += amount;
      if (ev.why.empty()) ev.why = text;
    };
    if (plant) {
      const double a = pid_loop_abscissa(*plant, t.controllers[0]);
      violate(a >= 0 ? 1.0 : 0.0,
              "the loop on the linearised plant is unstable (an eigenvalue with Re = " + format_number(a) + " 1/s)");
    }
    // The nominal runs, the cases in parallel.
    std::vector<output::RunRecord> runs(s.cases.size());
    RunOptions ro;
    ro.keep_traces = false;
    ro.position_limit = 20.0 * largest_step;
    parallel_for(s.cases.size(), threads, [&](std::size_t k) {
      try {
        runs[k] = run_one(t, t.controllers[0], t.cases[k], ro);
      } catch (const std::exception& e) {  // a design that fails: the point is infeasible
        runs[k].status = "failed";
        runs[k].message = e.what();
      }
    });
    double total = 0, worst = 0, iae = 0;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const output::RunRecord& r = runs[k];
      CaseOutcome c;
      c.run_case = s.cases[k].name;
      c.status = r.status;
      c.settled = r.status == "ok" && r.metrics.settled;
      c.settling_time_s = r.metrics.settling_time_s;
      c.overshoot = r.metrics.overshoot;
      c.iae = r.metrics.iae;
      c.peak_abs_command = r.metrics.peak_abs_command;
      c.peak_command_rate = r.metrics.peak_command_rate;
      c.saturated_time_s = r.metrics.saturated_time_s;
      c.cost = run_cost(r, T, s.settle_band);
      total += c.cost;
      worst = std::max(worst, c.cost);
      iae += r.status == "ok" && std::isfinite(r.metrics.iae) ? r.metrics.iae / std::abs(s.cases[k].step) : 11.0 * T;
      if (r.status != "ok") violate(1.0, "case " + c.run_case + " failed: " + r.message.substr(0, 200));
      if (r.status == "ok") {
        const double ubar = s.plant.u_bar;
        if (p.no_saturation) {
          const double sat = std::isnan(r.metrics.saturated_command_s) ? 0.0 : r.metrics.saturated_command_s;
          const double over = std::max(0.0, r.metrics.peak_abs_command / ubar - 1.0) + sat / T;
          char text[200];
          std::snprintf(text, sizeof text,
                        "case %s saturates: peak |command| %.5g um against u_bar %.5g um, %.3g ms on the clip",
                        c.run_case.c_str(), r.metrics.peak_abs_command * 1e6, ubar * 1e6, sat * 1e3);
          violate(over, text);
        }
        if (std::isfinite(p.overshoot_max))
          violate(std::max(0.0, r.metrics.overshoot - p.overshoot_max) / std::max(p.overshoot_max, 0.01),
                  "case " + c.run_case + " overshoots " + fixed(100 * r.metrics.overshoot, "%.3g") + " %");
        if (std::isfinite(p.command_rate_max))
          violate(std::max(0.0, r.metrics.peak_command_rate / p.command_rate_max - 1.0),
                  "case " + c.run_case + ": peak command rate " + fixed(r.metrics.peak_command_rate, "%.4g") + " m/s");
      }
      ev.cases.push_back(std::move(c));
    }
    const auto K = static_cast<double>(s.cases.size());
    if (p.objective == "total")
      ev.objective = total;
    else if (p.objective == "mean")
      ev.objective = total / K;
    else if (p.objective == "worst")
      ev.objective = worst;
    else if (p.objective == "iae")
      ev.objective = iae;
    else
      ev.objective = robust_p95(t);
    ev.violation = v;
    ev.feasible = !(v > 0);
    ev.penalised = ev.objective + (ev.feasible ? 0.0 : P * (1.0 + v));
    return ev;
  }

  /// Σ_k P95_k over the montecarlo samples (objective p95).
  double robust_p95(const Scenario& t) const {
    StudyOverrides ov;
    ov.samples = static_cast<std::uint64_t>(p.samples);
    const StudyPlan plan = compile_study(t, ov);
    const Study study(t, plan);
    std::vector<std::vector<double>> costs(s.cases.size());
    StudyRunOptions ro;
    ro.threads = threads;
    ro.sink = [&](std::uint64_t, std::span<const output::StudyRow> rows) {
      for (const auto& r : rows) {
        const double T = s.duration;
        costs[r.run_case].push_back(r.status != output::StudyStatus::ok ? 11.0 * T : r.settled ? r.settling_time_s : T);
      }
    };
    const StudyOutcome out = study.run(ro);
    if (out.signal != 0) throw Interrupted(out.signal);
    double sum = 0;
    for (const auto& c : costs) sum += c.empty() ? 11.0 * s.duration : percentile(std::span<const double>(c), 95.0);
    return sum;
  }
};

/// The key's rule as a bound of the box (the box must lie within it).
void check_within_rule(const ParameterBinding& b, double v, const std::string& key) {
  if (const auto bad = b.violation(v)) throw ConfigIssue(key, key + ": " + *bad);
}

struct Search {
  Search(const Evaluator& e, const TuneProblem& problem, const TuneOptions& options, TuneResult& r)
      : eval(e), p(problem), o(options), result(r) {}
  const Evaluator& eval;
  const TuneProblem& p;
  const TuneOptions& o;
  TuneResult& result;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  long budget = 0;
  const char* phase = "global";
  std::optional<Evaluation> best;         ///< feasible
  std::optional<Evaluation> best_any;     ///< by penalised objective
  std::vector<Evaluation> feasible_seen;  ///< the global phase's feasible points (starts of the local phase)
  std::vector<double> cached_z;           ///< cobyla: the last point, evaluated once
  Evaluation cached;
  nlopt_opt current = nullptr;
  std::optional<Interrupted> interrupted;

  const Evaluation& at(const double* z, unsigned n) {
    if (cached_z.size() == n && std::equal(cached_z.begin(), cached_z.end(), z)) return cached;
    if (interrupt_signal() != 0) {
      interrupted.emplace(interrupt_signal());
      nlopt_force_stop(current);
      return cached;
    }
    cached_z.assign(z, z + n);
    const std::vector<double> x = p.values(std::span<const double>(z, n));
    cached = eval(x);
    ++result.evaluations;
    result.beyond_checks += cached.beyond_checks ? 1 : 0;
    if (cached.feasible && (!best || cached.objective < best->objective)) best = cached;
    if (cached.feasible && std::string(phase) == "global") feasible_seen.push_back(cached);
    if (!best_any || cached.penalised < best_any->penalised) best_any = cached;
    if (o.progress) {
      TuneProgress pr;
      pr.evaluation = result.evaluations;
      pr.budget = budget;
      pr.phase = phase;
      pr.best = best ? &*best : nullptr;
      pr.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      o.progress(pr);
    }
    return cached;
  }

  static double objective(unsigned n, const double* z, double*, void* data) {
    auto* self = static_cast<Search*>(data);
    const Evaluation& e = self->at(z, n);
    return self->cobyla_ ? e.objective : e.penalised;
  }
  static double constraint(unsigned n, const double* z, double*, void* data) {
    auto* self = static_cast<Search*>(data);
    return self->at(z, n).violation;
  }
  bool cobyla_ = false;

  void run(nlopt_algorithm alg, long evaluations, std::vector<double>& z, bool local) {
    if (evaluations <= 0 || interrupted) return;
    const auto n = static_cast<unsigned>(z.size());
    current = nlopt_create(alg, n);
    if (current == nullptr) throw std::runtime_error("nlopt_create failed");
    nlopt_set_lower_bounds1(current, 0.0);
    nlopt_set_upper_bounds1(current, 1.0);
    cobyla_ = alg == NLOPT_LN_COBYLA;
    nlopt_set_min_objective(current, &Search::objective, this);
    if (cobyla_) nlopt_add_inequality_constraint(current, &Search::constraint, this, 0.0);
    nlopt_set_maxeval(current, static_cast<int>(evaluations));
    if (local) nlopt_set_initial_step1(current, 0.05);
    double f = 0;
    (void)nlopt_optimize(current, z.data(), &f);  // the result is tracked in at(), whatever the return code
    nlopt_destroy(current);
    current = nullptr;
    cobyla_ = false;
  }
};

}  // namespace

std::vector<TuneParameterSpec> default_tune_parameters(const std::string& type) {
  if (type == "pid" || type == "pid_aw") {
    std::vector<TuneParameterSpec> v = {{"kp", "0.01", "10", "log"},
                                        {"ki", "10 1/s", "1e5 1/s", "log"},
                                        {"kd", "1e-7 s", "1e-2 s", "log"},
                                        {"tf", "1e-6 s", "1e-2 s", "log"}};
    if (type == "pid_aw") v.push_back({"tt", "1e-5 s", "1e-2 s", "log"});
    return v;
  }
  if (type == "nsc" || type == "lq") return {{"omega", "50 Hz", "2000 Hz", "log"}, {"zeta", "0.5", "1", "linear"}};
  return {};
}

std::vector<double> TuneProblem::values(std::span<const double> z) const {
  std::vector<double> x(parameters.size());
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    const TuneParameter& q = parameters[i];
    const double u = std::clamp(z[i], 0.0, 1.0);
    x[i] = q.log ? std::exp(std::log(q.low) + u * (std::log(q.high) - std::log(q.low))) : q.low + u * (q.high - q.low);
    x[i] = std::clamp(x[i], q.low, q.high);
  }
  return x;
}

std::vector<double> TuneProblem::unit_point(std::span<const double> x) const {
  std::vector<double> z(parameters.size());
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    const TuneParameter& q = parameters[i];
    const double v = std::clamp(x[i], q.low, q.high);
    z[i] =
        q.log ? (std::log(v) - std::log(q.low)) / (std::log(q.high) - std::log(q.low)) : (v - q.low) / (q.high - q.low);
  }
  return z;
}

TuneProblem compile_tune(const Scenario& s) {
  const TuneSpec& t = s.tune;
  TuneProblem p;
  const auto it = std::find_if(s.controllers.begin(), s.controllers.end(),
                               [&](const ControllerSpec& c) { return c.name == t.controller; });
  if (it == s.controllers.end()) {
    std::string names;
    for (const auto& c : s.controllers) names += (names.empty() ? "" : ", ") + c.name;
    throw ConfigIssue("tune.controller",
                      "tune.controller = " + t.controller + " names no controller of the scenario (" + names + ")");
  }
  p.controller = static_cast<std::size_t>(it - s.controllers.begin());
  p.name = it->name;
  p.type = it->type;
  std::vector<TuneParameterSpec> specs = t.parameters;
  p.defaults = specs.empty();
  if (p.defaults) specs = default_tune_parameters(p.type);
  if (specs.empty())
    throw ConfigIssue("tune.controller", "tune.controller = " + t.controller + " is of type " + p.type +
                                             ", which has no free parameters to tune (pid, pid_aw, nsc, lq have)");
  Scenario copy = s;
  const std::string cpath = "controllers[" + std::to_string(p.controller) + "]";
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const TuneParameterSpec& q = specs[i];
    const std::string at = p.defaults ? std::string("tune.controller") : "tune.parameters[" + std::to_string(i) + "]";
    const std::string key_at = p.defaults ? at : at + ".key";
    ParameterBinding b;
    try {
      b = bind_parameter(copy, cpath + "." + q.key);
    } catch (const ScenarioError& e) {
      throw ConfigIssue(key_at, key_at + " = " + q.key + ": not a real-valued key of controller " + p.name + " (type " +
                                    p.type + "): " + e.message());
    }
    for (const auto& other : p.parameters)
      if (other.path == b.path) throw ConfigIssue(key_at, key_at + " = " + q.key + " is tuned twice");
    TuneParameter tp;
    tp.key = q.key;
    tp.path = b.path;
    tp.unit = b.unit;
    tp.initial = *b.value;
    const std::string lo_at = p.defaults ? at : at + ".low", hi_at = p.defaults ? at : at + ".high";
    tp.low = quantity(q.low, b.unit, lo_at);
    tp.high = quantity(q.high, b.unit, hi_at);
    if (!(tp.low < tp.high))
      throw ConfigIssue(lo_at, lo_at + " = \"" + q.low + "\" violates low < high = \"" + q.high + "\"");
    check_within_rule(b, tp.low, lo_at);
    check_within_rule(b, tp.high, hi_at);
    tp.log = q.scale == "log" || (q.scale == "auto" && tp.low > 0 && tp.high / tp.low >= 10);
    if (tp.log && !(tp.low > 0))
      throw ConfigIssue(p.defaults ? at : at + ".scale",
                        (p.defaults ? at : at + ".scale") + " = log needs low > 0, got low = \"" + q.low + "\"");
    p.parameters.push_back(tp);
  }
  p.objective = t.objective;
  p.no_saturation = t.no_saturation;
  p.stable = t.stable;
  if (!t.overshoot.empty()) {
    const std::string x = trim(t.overshoot);
    const std::string key = "tune.constraints.overshoot";
    if (!x.empty() && x.back() == '%') {
      try {
        p.overshoot_max = parse_number(trim(std::string_view(x).substr(0, x.size() - 1))) / 100.0;
      } catch (const UnitError& e) {
        throw ConfigIssue(key, key + " = \"" + t.overshoot + "\": " + e.what());
      }
    } else {
      p.overshoot_max = quantity(x, Unit::Dimensionless, key);
    }
    if (!(p.overshoot_max >= 0)) throw ConfigIssue(key, key + " = \"" + t.overshoot + "\" violates overshoot >= 0");
  }
  if (!t.command_rate.empty()) {
    const std::string key = "tune.constraints.command_rate";
    const std::string x = trim(t.command_rate);
    // m/s: a length over a time ("1e4 m/s", "10 mm/ms"), or a bare number in SI.
    const std::size_t slash = x.find('/');
    if (slash == std::string::npos) {
      p.command_rate_max = quantity(x, Unit::Dimensionless, key);
    } else {
      const std::string num_unit = trim(std::string_view(x).substr(0, slash));
      const std::string den = trim(std::string_view(x).substr(slash + 1));
      const double length = quantity(num_unit, Unit::Length, key);
      const double time = quantity("1 " + den, Unit::Time, key);
      p.command_rate_max = length / time;
    }
    if (!(p.command_rate_max > 0))
      throw ConfigIssue(key, key + " = \"" + t.command_rate + "\" violates command_rate > 0");
  }
  if (p.objective == "p95" && !is_study(s))
    throw ConfigIssue("tune.objective",
                      "tune.objective = p95 takes the percentile over the samples of the montecarlo section, and the "
                      "scenario has no montecarlo.parameters");
  p.global = t.global;
  p.local = t.local;
  p.evaluations = t.evaluations;
  p.local_evaluations = t.local_evaluations;
  p.seed = t.seed;
  p.samples = t.samples;
  if (p.evaluations + p.local_evaluations < 1)
    throw ConfigIssue("tune.search.evaluations",
                      "tune.search.evaluations + local_evaluations = 0: the search would evaluate nothing");
  return p;
}

Evaluation evaluate_point(const Scenario& s, const TuneProblem& p, std::span<const double> values, unsigned threads) {
  const Evaluator e(s, p, threads);
  return e(values);
}

TuneResult tune(const Scenario& s, const TuneProblem& p, const TuneOptions& o) {
  const unsigned threads = o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  const Evaluator eval(s, p, threads);
  TuneResult result;
  std::vector<double> initial;
  for (const auto& q : p.parameters) initial.push_back(q.initial);
  result.initial = eval(initial);
  Search search(eval, p, o, result);
  search.budget = (p.global == "none" ? 0 : p.evaluations) + (p.local == "none" ? 0 : p.local_evaluations);
  std::vector<double> z(p.parameters.size(), 0.5);
  if (p.global != "none") {
    if (p.global == "crs") nlopt_srand(static_cast<unsigned long>(p.seed));
    search.run(p.global == "crs" ? NLOPT_GN_CRS2_LM : NLOPT_GN_DIRECT_L, p.evaluations, z, false);
  }
  if (search.interrupted) throw *search.interrupted;
  if (p.local != "none") {
    search.phase = "local";
    // Starts: the best feasible points of the global phase that lie apart (unit-box
    // distance > 0.2 from every start before), at most kStarts, best first; the local
    // budget is shared between them. Without a feasible point, the least penalised.
    constexpr std::size_t kStarts = 3;
    std::vector<std::vector<double>> starts;
    auto seen = search.feasible_seen;
    std::stable_sort(seen.begin(), seen.end(),
                     [](const Evaluation& a, const Evaluation& b) { return a.objective < b.objective; });
    for (const auto& e : seen) {
      if (starts.size() == kStarts) break;
      const std::vector<double> u = p.unit_point(e.values);
      bool apart = true;
      for (const auto& s0 : starts) {
        double d2 = 0;
        for (std::size_t i = 0; i < u.size(); ++i) d2 += (u[i] - s0[i]) * (u[i] - s0[i]);
        apart = apart && d2 > 0.04;
      }
      if (apart) starts.push_back(u);
    }
    if (starts.empty() && search.best_any) starts.push_back(p.unit_point(search.best_any->values));
    if (starts.empty()) starts.push_back(z);
    const nlopt_algorithm alg = p.local == "cobyla"       ? NLOPT_LN_COBYLA
                                : p.local == "neldermead" ? NLOPT_LN_NELDERMEAD
                                                          : NLOPT_LN_SBPLX;
    const long each = p.local_evaluations / static_cast<long>(starts.size());
    for (std::size_t i = 0; i < starts.size(); ++i) {
      z = starts[i];
      search.run(alg, i + 1 == starts.size() ? p.local_evaluations - each * static_cast<long>(i) : each, z, true);
    }
  }
  if (search.interrupted) throw *search.interrupted;
  result.found = search.best.has_value();
  result.best = result.found ? *search.best : result.initial;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - search.t0).count();
  return result;
}

std::string tuned_value_text(double value, Unit unit, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, value);
  std::string t = b;
  if (unit != Unit::Dimensionless) t += " " + std::string(si_symbol(unit));
  return t;
}

}  // namespace pztsim::scenario
