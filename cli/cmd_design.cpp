// pztsim design: the designs of the model-based controllers (nsc, lq and their
// observers), as text or JSON.
#include <algorithm>
#include <cmath>
#include <complex>
#include <iostream>
#include <numbers>
#include <string>
#include <vector>

#include "cli/api.hpp"
#include "cli/commands.hpp"
#include "cli/json_writer.hpp"
#include "core/text.hpp"
#include "scenarios/block_factories.hpp"
#include "scenarios/builtin_types.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/registry.hpp"
#include "scenarios/runner.hpp"

namespace pztsim::cli {
namespace {

using scenario::CaseSpec;
using scenario::ControllerSpec;
using scenario::Scenario;

constexpr double kTwoPi = 2 * std::numbers::pi;

/// What a model-based controller is designed on, once per controller.
struct ControllerDesign {
  nsc::DesignModel model;
  std::vector<std::string> state_names, state_units;
  bool fitted = false;
  SecondOrderFit fit;
  bool has_observer = false;
  scenario::ObserverSetup observer;
  StateObserverDesign observer_design;
};

ControllerDesign controller_design(const Scenario& s, const ControllerSpec& c) {
  ControllerDesign d;
  if (c.nsc.design_model.fit == "plant") {
    d.fitted = true;
    d.fit = scenario::fit_design_model(s, c.nsc.design_model);
    d.model = nsc::companion_model(d.fit.a1, d.fit.a2, d.fit.b_tilde);
  } else {
    d.model = scenario::design_model_of(c.nsc);
  }
  scenario::design_state_labels(s, c, d.model, d.state_names, d.state_units);
  if (c.nsc.state_source == "observer") {
    d.has_observer = true;
    d.observer = scenario::observer_setup(s, c);
    d.observer_design = design_state_observer(d.observer.model, d.observer.ts, d.observer.options,
                                              "observer of controller '" + c.name + "'");
  }
  return d;
}

/// The observer poles z_i (eigenvalues of Φ) and their continuous equivalents s = ln(z)/Ts.
Eigen::VectorXcd observer_poles(const StateObserverDesign& d) { return d.Phi.eigenvalues(); }

std::string units_text(const std::vector<std::string>& names, const std::vector<std::string>& units) {
  std::string t;
  for (std::size_t i = 0; i < units.size(); ++i)
    t += (i ? ", " : "") + (i < names.size() ? names[i] + " " : std::string()) + units[i];
  return "[" + t + "]";
}

void controller_json(Json& j, const ControllerSpec& c, const ControllerDesign& d) {
  j.begin_object();
  j.member("controller", c.name);
  j.member("controller_type", c.type);
  j.key("design_model");
  j.begin_object();
  j.member("A", d.model.A);
  j.member("B", Eigen::MatrixXd(d.model.B));
  j.member("C", Eigen::MatrixXd(d.model.C));
  j.member("state_names", d.state_names);
  j.member("state_units", d.state_units);
  j.end_object();
  j.key("fitted_model");
  if (d.fitted) {
    j.begin_object();
    j.member("a1", d.fit.a1);
    j.member("a2", d.fit.a2);
    j.member("b_tilde", d.fit.b_tilde);
    j.member("dc_gain", d.fit.dc_gain);
    j.member("max_rel_error", d.fit.max_rel_error);
    j.member("f_min", c.nsc.design_model.fit_f_min);
    j.member("f_max", c.nsc.design_model.fit_f_max);
    j.end_object();
  } else {
    j.null();
  }
  j.key("observer");
  if (d.has_observer) {
    const auto& o = d.observer_design;
    const bool kalman = d.observer.options.design == ObserverDesign::Kalman;
    j.begin_object();
    j.member("design", kalman ? "kalman" : "luenberger");
    j.member("ts", d.observer.ts);
    j.member("M", o.M);
    j.member("Ad", o.Ad);
    j.member("Bd", o.Bd);
    const Eigen::VectorXcd z = observer_poles(o);
    j.key("poles_z");
    j.begin_array();
    for (Eigen::Index i = 0; i < z.size(); ++i) {
      j.begin_array();
      j.value(z(i).real());
      j.value(z(i).imag());
      j.end_array();
    }
    j.end_array();
    if (kalman) {
      j.member("q", d.observer.options.q);
      j.member("r", d.observer.options.r);
      j.member("dare_residual", o.dare_residual);
    } else {
      j.member("omega", d.observer.options.omega_o);
      j.member("zeta", d.observer.options.zeta_o);
    }
    j.end_object();
  } else {
    j.null();
  }
  j.end_object();
}

void design_json(Json& j, const ControllerSpec& c, const CaseSpec& k, const nsc::Design& d,
                 const ControllerDesign& cd) {
  j.begin_object();
  j.member("controller", c.name);
  j.member("controller_type", c.type);
  j.member("case", k.name);
  j.member("step", d.step);
  j.member("omega", d.omega);  // null for a design given by Q
  j.member("zeta", d.zeta);
  j.member("Q", d.Q);
  j.member("r", d.r);
  j.member("H", d.H);
  j.member("u_bar", d.u_bar);
  j.member("u_s_bar", d.u_s_bar);
  j.member("x0", Eigen::MatrixXd(d.x0.transpose()));
  j.member("state_names", cd.state_names);
  j.member("state_units", cd.state_units);
  j.member("initial_level", d.initial_level);
  j.member("rho_star", d.rho_star);
  j.key("levels");
  j.begin_array();
  for (const auto& l : d.levels) {
    j.begin_object();
    j.member("rho", l.rho);
    j.member("P", l.P);
    j.member("K", l.K);
    j.member("K_physical", l.K_physical);
    j.member("mu", l.mu);
    j.end_object();
  }
  j.end_array();
  j.key("checks");
  j.begin_object();
  for (const auto& ch : d.checks) {
    j.key(ch.name);
    j.begin_object();
    j.member("passed", ch.passed);
    j.member("label", nsc::check_label(ch));
    j.member("detail", ch.detail);
    j.end_object();
  }
  j.end_object();
  j.end_object();
}

void controller_text(std::ostream& os, const ControllerSpec& c, const ControllerDesign& d) {
  Eigen::IOFormat fmt(6, 0, ", ", "; ", "", "", "[", "]");
  os << c.name << " (" << c.type << "): design model of order " << d.model.A.rows() << ", state "
     << units_text(d.state_names, d.state_units) << "\n";
  if (d.fitted)
    os << "  fitted to the plant (" << c.nsc.design_model.fit_f_min << " ... " << c.nsc.design_model.fit_f_max
       << " Hz): a1 = " << d.fit.a1 << " 1/s^2, a2 = " << d.fit.a2 << " 1/s, b_tilde = " << d.fit.b_tilde
       << " 1/s^2, DC gain " << d.fit.dc_gain << ", max relative error " << d.fit.max_rel_error << "\n";
  else if (d.model.A.rows() != 2 || c.nsc.design_model.A)
    os << "  A = " << d.model.A.format(fmt) << ", B = " << Eigen::MatrixXd(d.model.B).transpose().format(fmt)
       << "', C = " << Eigen::MatrixXd(d.model.C).format(fmt) << "\n";
  if (d.has_observer) {
    const auto& o = d.observer_design;
    const bool kalman = d.observer.options.design == ObserverDesign::Kalman;
    os << "  observer: " << (kalman ? "steady-state Kalman" : "Luenberger") << ", sampled every "
       << format_value(d.observer.ts * 1e6) << " us";
    if (kalman)
      os << ", q = " << d.observer.options.q << " m^2, r = " << d.observer.options.r << " m^2, DARE residual "
         << o.dare_residual;
    else
      os << ", omega = " << d.observer.options.omega_o << " rad/s, zeta = " << d.observer.options.zeta_o;
    os << "\n      M = " << Eigen::MatrixXd(o.M).transpose().format(fmt) << "'\n      poles:";
    const Eigen::VectorXcd z = observer_poles(o);
    for (Eigen::Index i = 0; i < z.size(); ++i) {
      const std::complex<double> sc = std::log(z(i)) / d.observer.ts;
      os << " z = " << format_value(z(i).real(), 6) << (z(i).imag() >= 0 ? "+" : "") << format_value(z(i).imag(), 6)
         << "j (" << format_value(std::abs(sc) / kTwoPi, 5) << " Hz)";
    }
    os << "\n";
  }
}

void design_text(std::ostream& os, const ControllerSpec& c, const CaseSpec& k, const nsc::Design& d,
                 const ControllerDesign& cd) {
  Eigen::IOFormat fmt(6, 0, ", ", "; ", "", "", "[", "]");
  os << c.name << " (" << c.type << ") on " << k.name << ": step " << d.step << " m";
  if (std::isfinite(d.omega))  // a design made from omega and zeta (not from Q)
    os << ", omega " << d.omega << " rad/s (" << d.omega / kTwoPi << " Hz), zeta " << d.zeta;
  os << ", r " << d.r << "\n  H = " << d.H << ", u_bar = " << d.u_bar << " m, u_s_bar = " << d.u_s_bar
     << " m, x0 = " << d.x0.transpose().format(fmt) << " (state " << units_text(cd.state_names, cd.state_units) << ")\n"
     << "  Q = " << d.Q.format(fmt) << "\n";
  for (std::size_t i = 0; i < d.levels.size(); ++i) {
    const auto& l = d.levels[i];
    os << "  level " << i << ": rho = " << l.rho << ", mu = " << l.mu << "\n      P = " << l.P.format(fmt)
       << "\n      K = " << l.K.format(fmt) << " (normalised), K_physical = " << l.K_physical.format(fmt)
       << " (m per state unit)\n";
  }
  os << "  starts in level " << d.initial_level << "\n";
  for (const auto& ch : d.checks) os << "  [" << nsc::check_label(ch) << "] " << ch.name << ": " << ch.detail << "\n";
}

void checks_json(Json& j, const std::vector<nsc::Check>& checks) {
  j.key("checks");
  j.begin_object();
  for (const auto& ch : checks) {
    j.key(ch.name);
    j.begin_object();
    j.member("passed", ch.passed);
    j.member("label", nsc::check_label(ch));
    j.member("detail", ch.detail);
    j.end_object();
  }
  j.end_object();
}

bool is_rival(const std::string& type) { return type == "mpc" || type == "ptos" || type == "cnf"; }

/// The design of an mpc, ptos or cnf controller for a case (their prepared values,
/// scenarios/builtin_types.hpp), as JSON or text; SI units.
void rival_design(Json* j, std::ostream* os, const ControllerSpec& c, const CaseSpec& k,
                  const scenario::DesignedController& d) {
  Eigen::IOFormat fmt(6, 0, ", ", "; ", "", "", "[", "]");
  const std::vector<nsc::Check>* checks = nullptr;
  if (j) {
    j->begin_object();
    j->member("controller", c.name);
    j->member("controller_type", c.type);
    j->member("case", k.name);
    j->member("step", k.step);
  }
  if (os) *os << c.name << " (" << c.type << ") on " << k.name << ": step " << k.step << " m\n";
  if (c.type == "mpc") {
    const MpcDesign& m = d.as<scenario::MpcPrepared>().design;
    if (j) {
      j->member("ts", m.ts);
      j->member("horizon", m.N);
      j->member("u_bar", m.u_bar);
      j->member("u_r", m.u_r);
      j->member("x_r", Eigen::MatrixXd(m.x_r));
      j->member("Ad", m.Ad);
      j->member("Bd", m.Bd);
      j->member("Q", m.Q);
      j->member("R", m.R);
      j->member("P", m.P);
      j->member("K", Eigen::MatrixXd(m.K));
      j->member("dare_residual", m.dare_residual);
      j->key("rate_bound");
      if (m.spec.rate_bound)
        j->value(*m.spec.rate_bound);
      else
        j->null();
    } else {
      *os << "  Ts " << m.ts << " s, horizon " << m.N << " samples, u_r " << m.u_r << " m, x_r "
          << m.x_r.transpose().format(fmt) << "\n  Q " << m.Q.format(fmt) << ", R " << m.R << "\n  P (DARE) "
          << m.P.format(fmt) << ", residual " << m.dare_residual << "\n  K (LQ gain, u - u_r = -K (x - x_r)) "
          << m.K.format(fmt) << "\n  rate bound "
          << (m.spec.rate_bound ? std::to_string(*m.spec.rate_bound) + " m/s" : std::string("none")) << "\n";
    }
  } else if (c.type == "ptos") {
    const PtosDesign& p = d.as<scenario::PtosPrepared>().design;
    checks = &p.checks;
    if (j) {
      j->member("double_integrator", p.double_integrator);
      j->member("omega", p.omega);
      j->member("zeta", p.zeta);
      j->member("alpha", p.alpha);
      j->member("k1", p.k1);
      j->member("k2", p.k2);
      j->member("u_r", p.u_r);
      j->member("K", Eigen::MatrixXd(p.K));
      j->member("y_l", Eigen::MatrixXd(Eigen::RowVector2d(p.y_l[0], p.y_l[1])));
      j->member("braking_accel", Eigen::MatrixXd(Eigen::RowVector2d(p.braking_accel[0], p.braking_accel[1])));
      j->member("offset", Eigen::MatrixXd(Eigen::RowVector2d(p.offset[0], p.offset[1])));
    } else {
      *os << "  " << (p.double_integrator ? "double integrator" : "damped model") << ", omega " << p.omega
          << " rad/s, zeta " << p.zeta << (p.zeta_from_alpha ? " (1/sqrt(2 alpha))" : "") << ", alpha " << p.alpha
          << "\n  k1 " << p.k1 << " 1/s^2, k2 " << p.k2 << " 1/s, u_r " << p.u_r << " m\n  linear region y_l "
          << p.y_l[0] << " m (e > 0), " << p.y_l[1] << " m (e < 0); braking deceleration " << p.braking_accel[0] << ", "
          << p.braking_accel[1] << " m/s^2\n";
    }
  } else {
    const CnfDesign& p = d.as<scenario::CnfPrepared>().design;
    checks = &p.checks;
    if (j) {
      j->member("omega", p.omega);
      j->member("zeta", p.zeta);
      j->member("F", Eigen::MatrixXd(p.F));
      j->member("W", Eigen::MatrixXd(p.W));
      j->member("P", Eigen::MatrixXd(p.P));
      j->member("lyapunov_residual", p.lyapunov_residual);
      j->member("beta", p.beta);
      j->member("alpha", p.alpha);
      j->member("rho_target", p.rho_target);
      j->member("omega_final", p.omega_final);
      j->member("zeta_final", p.zeta_final);
      j->member("in_invariant_set", p.in_invariant_set);
    } else {
      *os << "  F " << p.F.format(fmt) << " (poles at omega " << p.omega << " rad/s, zeta " << p.zeta
          << ")\n  P (Lyapunov) " << p.P.format(fmt) << ", residual " << p.lyapunov_residual << "\n  rho: beta "
          << p.beta << ", alpha " << p.alpha << " 1/m, rho(0) " << p.rho_target << ": final poles at omega "
          << p.omega_final << " rad/s, zeta " << p.zeta_final << "\n  x(0) "
          << (p.in_invariant_set ? "inside" : "outside (saturated start)") << " the invariant set\n";
    }
  }
  if (j) {
    if (checks) checks_json(*j, *checks);
    j->end_object();
  } else if (checks) {
    for (const auto& ch : *checks) *os << "  [" << nsc::check_label(ch) << "] " << ch.name << ": " << ch.detail << "\n";
  }
}
}  // namespace

std::vector<ScenarioWarning> scenario_warnings(const Scenario& s) {
  std::vector<ScenarioWarning> out;
  std::vector<std::string> seen;
  for (const auto& c : s.controllers)
    for (const auto& k : s.cases) {
      std::vector<std::string> w = scenario::plausibility_warnings(s, c, k);
      if (const auto* t = scenario::find_controller_type(c.type); t != nullptr && t->design)
        for (const auto& ch : scenario::design_for(s, c, k).checks)
          if (!ch.passed && ch.severity == nsc::Check::Severity::warning)
            w.push_back("design: " + ch.name + ": " + ch.detail);
      for (auto& text : w) {
        if (std::find(seen.begin(), seen.end(), text) != seen.end()) continue;
        seen.push_back(text);
        out.push_back({c.name, k.name, std::move(text)});
      }
    }
  return out;
}

int design_report(const Scenario& s, bool json, std::ostream& out, std::ostream& err) {
  Json j;
  j.begin_object();
  Json controllers;  // collected beside the designs, written after them
  controllers.begin_array();
  j.key("designs");
  j.begin_array();
  int count = 0;
  bool failed = false;
  for (const auto& c : s.controllers) {
    // The types with a design report (nsc, lq).
    if (const auto* t = scenario::find_controller_type(c.type); t == nullptr || !t->design) continue;
    ControllerDesign cd;
    try {
      cd = controller_design(s, c);
    } catch (const std::exception& e) {
      err << s.source_file << ": error: the design model of controller '" << c.name << "' failed: " << e.what() << "\n";
      failed = true;
      continue;
    }
    if (json)
      controller_json(controllers, c, cd);
    else
      controller_text(out, c, cd);
    for (const auto& k : s.cases) {
      try {
        const auto d = scenario::design_for(s, c, k);
        ++count;
        if (json)
          design_json(j, c, k, d, cd);
        else
          design_text(out, c, k, d, cd);
      } catch (const std::exception& e) {
        failed = true;
        err << s.source_file << ": error: design of controller '" << c.name << "' for case '" << k.name
            << "' failed: " << e.what() << "\n";
      }
    }
  }
  j.end_array();
  // mpc, ptos and cnf: their designs per case, beside the NSC/LQ designs.
  j.key("rival_designs");
  j.begin_array();
  for (const auto& c : s.controllers) {
    if (!is_rival(c.type)) continue;
    for (const auto& k : s.cases) {
      try {
        const auto d = scenario::design_controller(s, c, k);
        ++count;
        rival_design(json ? &j : nullptr, json ? nullptr : &out, c, k, d);
      } catch (const std::exception& e) {
        failed = true;
        err << s.source_file << ": error: design of controller '" << c.name << "' for case '" << k.name
            << "' failed: " << e.what() << "\n";
      }
    }
  }
  j.end_array();
  controllers.end_array();
  j.key("controllers");
  j.raw(controllers.str());
  j.end_object();
  if (json) out << j.str() << "\n";
  if (count == 0 && !failed && !json)
    out << "no model-based controllers (nsc, lq, mpc, ptos, cnf) in " << s.source_file << "\n";
  return failed ? kExitRunFailed : kExitOk;
}

int cmd_design(const Args& a) {
  return design_report(scenario::load_scenario(a.scenario, a.sets), a.json, std::cout, std::cerr);
}

}  // namespace pztsim::cli
