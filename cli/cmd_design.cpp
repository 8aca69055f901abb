// pztsim design: the designs of the model-based controllers, as text or JSON.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/json_writer.hpp"
#include "scenarios/block_factories.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/runner.hpp"

namespace pztsim::cli {
namespace {

void design_json(Json& j, const scenario::ControllerSpec& c, const scenario::CaseSpec& k,
                 const nsc::Design& d) {
  j.begin_object();
  j.member("controller", c.name);
  j.member("controller_type", c.type);
  j.member("case", k.name);
  j.member("step", d.step);
  j.member("omega", d.omega);
  j.member("zeta", d.zeta);
  j.member("Q", d.Q);
  j.member("r", d.r);
  j.member("H", d.H);
  j.member("u_bar", d.u_bar);
  j.member("u_s_bar", d.u_s_bar);
  j.member("x0", Eigen::MatrixXd(d.x0.transpose()));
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
    j.member("detail", ch.detail);
    j.end_object();
  }
  j.end_object();
  j.end_object();
}

void design_text(std::ostream& os, const scenario::ControllerSpec& c, const scenario::CaseSpec& k,
                 const nsc::Design& d) {
  Eigen::IOFormat fmt(6, 0, ", ", "; ", "", "", "[", "]");
  os << c.name << " (" << c.type << ") on " << k.name << ": step " << d.step << " m, omega "
     << d.omega << " rad/s (" << d.omega / (2 * M_PI) << " Hz), zeta " << d.zeta << ", r " << d.r
     << "\n  H = " << d.H << ", u_bar = " << d.u_bar << " m, u_s_bar = " << d.u_s_bar
     << " m, x0 = " << d.x0.transpose().format(fmt) << " (state [m, m/s])\n"
     << "  Q = " << d.Q.format(fmt) << "\n";
  for (std::size_t i = 0; i < d.levels.size(); ++i) {
    const auto& l = d.levels[i];
    os << "  level " << i << ": rho = " << l.rho << ", mu = " << l.mu << "\n      P = "
       << l.P.format(fmt) << "\n      K = " << l.K.format(fmt)
       << " (normalised), K_physical = " << l.K_physical.format(fmt) << " (m/m, s)\n";
  }
  os << "  starts in level " << d.initial_level << "\n";
  for (const auto& ch : d.checks)
    os << "  [" << (ch.passed ? "pass" : "FAIL") << "] " << ch.name << ": " << ch.detail << "\n";
}

}  // namespace

int cmd_design(const Args& a) {
  const scenario::Scenario s = scenario::load_scenario(a.scenario, a.sets);
  Json j;
  j.begin_object();
  j.key("designs");
  j.begin_array();
  int count = 0;
  bool failed = false;
  for (const auto& c : s.controllers) {
    if (c.type != "nsc") continue;
    if (c.nsc.design_model.fit == "plant" && !a.json) {
      try {
        const SecondOrderFit f = scenario::fit_design_model(s, c.nsc.design_model);
        std::cout << c.name << ": design model fitted to the plant (" << c.nsc.design_model.fit_f_min << " ... "
                  << c.nsc.design_model.fit_f_max << " Hz): a1 = " << f.a1 << " 1/s^2, a2 = " << f.a2
                  << " 1/s, b_tilde = " << f.b_tilde << " 1/s^2, DC gain " << f.dc_gain
                  << ", max relative error " << f.max_rel_error << "\n";
      } catch (const std::exception& e) {
        std::cerr << s.source_file << ": error: fitting the design model of controller '" << c.name
                  << "' failed: " << e.what() << "\n";
        failed = true;
        continue;
      }
    }
    for (const auto& k : s.cases) {
      try {
        const auto d = scenario::design_for(s, c, k);
        ++count;
        if (a.json)
          design_json(j, c, k, d);
        else
          design_text(std::cout, c, k, d);
      } catch (const std::exception& e) {
        failed = true;
        std::cerr << s.source_file << ": error: design of controller '" << c.name << "' for case '"
                  << k.name << "' failed: " << e.what() << "\n";
      }
    }
  }
  j.end_array();
  j.end_object();
  if (a.json) std::cout << j.str() << "\n";
  if (count == 0 && !failed && !a.json) std::cout << "no nsc controllers in " << s.source_file << "\n";
  return failed ? kExitRunFailed : kExitOk;
}

}  // namespace pztsim::cli
