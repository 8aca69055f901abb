#include "scenarios/block_factories.hpp"

#include <complex>
#include <memory>

#include "controllers/nsc_controller.hpp"
#include "controllers/pid.hpp"
#include "controllers/velocity_estimator.hpp"
#include "core/error.hpp"
#include "models/paper_plants.hpp"
#include "models/reference.hpp"
#include "models/saturation.hpp"
#include "models/state_space.hpp"
#include "models/transfer_function.hpp"
#include "scenarios/runner.hpp"

namespace pztsim::scenario {

const std::vector<std::string>& plant_types() {
  static const std::vector<std::string> t = {"model35", "plant1", "state_space", "transfer_function"};
  return t;
}
const std::vector<std::string>& controller_types() {
  static const std::vector<std::string> t = {"lq", "nsc", "pid", "pid_aw"};
  return t;
}

namespace {

struct PlantInfo {
  bool has_ydot = false;
  int order = 0;
  std::vector<std::string> names, units;
};

/// Adds the plant as block "plant" (input "u"; outputs "y", "x" and, where the
/// model provides it, the exact derivative "ydot").
PlantInfo add_plant(const PlantSpec& p, Diagram& dg) {
  PlantInfo info;
  if (p.type == "model35") {
    dg.add(std::make_shared<Model35>("plant", p.model35.a1, p.model35.a2, p.model35.b_tilde));
    info = {true, 2, {"position", "velocity"}, {"m", "m/s"}};
  } else if (p.type == "plant1") {
    dg.add(make_plant1("plant", p.tau0, p.tau1));
    info = {true, 5, {}, {}};
    for (const auto& s : dg.block(dg.num_blocks() - 1).states()) {
      info.names.push_back(s.name);
      info.units.push_back(s.unit);
    }
  } else if (p.type == "state_space") {
    Eigen::MatrixXd D = p.D ? *p.D : Eigen::MatrixXd::Zero(p.C->rows(), p.B->cols());
    auto b = std::make_shared<StateSpace>("plant", *p.A, *p.B, *p.C, D);
    info.order = static_cast<int>(p.A->rows());
    for (const auto& s : b->states()) {
      info.names.push_back(s.name);
      info.units.push_back(s.unit);
    }
    dg.add(b);
  } else if (p.type == "transfer_function") {
    TransferFunction tf = [&] {
      if (!p.den.empty()) return TransferFunction::from_coefficients(p.num, p.den);
      std::vector<std::complex<double>> z(p.zeros.begin(), p.zeros.end()), q(p.poles.begin(), p.poles.end());
      return TransferFunction::from_zpk(z, q, p.gain.value_or(1.0));
    }();
    auto b = make_transfer_function_block("plant", tf);
    info.order = tf.order();
    for (const auto& s : b->states()) {
      info.names.push_back(s.name);
      info.units.push_back(s.unit);
    }
    dg.add(b);
  } else {
    throw SimulationError("unknown plant type '" + p.type + "'");
  }
  return info;
}

PidConfig pid_config(const Scenario& s, const ControllerSpec& c) {
  PidConfig cfg;
  cfg.kp = c.pid.kp;
  cfg.ki = c.pid.ki;
  cfg.kd = c.pid.kd;
  cfg.tf = c.pid.tf;
  cfg.timing = c.pid.timing == "sampled" ? PidTiming::Sampled : PidTiming::Continuous;
  cfg.ts = cfg.timing == PidTiming::Sampled ? 1.0 / s.sample_rate : 0.0;
  cfg.u_bar = s.plant.u_bar;
  if (c.type == "pid_aw") {
    if (c.pid.anti_windup == "back_calculation") cfg.anti_windup = AntiWindup::BackCalculation;
    if (c.pid.anti_windup == "conditional") cfg.anti_windup = AntiWindup::Conditional;
    if (c.pid.anti_windup == "clamping") cfg.anti_windup = AntiWindup::Clamping;
    cfg.tracking_time = tracking_time(c.pid);
  }
  return cfg;
}

}  // namespace

LoopLayout build_loop(const Scenario& s, const ControllerSpec& c, const CaseSpec& k, Diagram& dg,
                      output::RunRecord& rec) {
  LoopLayout lay;
  dg.add(Reference::step("ref", k.step));
  const bool is_nsc = c.type == "nsc" || c.type == "lq";
  const bool sampled = is_nsc ? c.nsc.timing == "sampled" : c.pid.timing == "sampled";
  const double ts = sampled ? 1.0 / s.sample_rate : 0.0;

  if (is_nsc) {
    const nsc::Design design = design_for(s, c, k);
    for (const auto& l : design.levels) rec.design.push_back({l.rho, l.P, l.K, l.K_physical, l.mu});
    const int n = static_cast<int>(design.x0.size());
    std::string state_from;  // "block.port" feeding the controller's x input
    if (c.nsc.state_source == "estimated") {
      if (n != 2)
        throw SimulationError("controller '" + c.name +
                              "': state_source estimated needs the 2nd-order design model [position, velocity]");
      dg.add(std::make_shared<VelocityEstimator>("estimator", c.nsc.velocity_filter_hz, ts));
      state_from = "estimator.x";
    }
    NscControllerOptions opt;
    opt.kind = c.type;
    opt.sample_period = ts;
    opt.switching = c.nsc.switching == "hysteresis" ? NscSwitching::Hysteresis : NscSwitching::LatchInward;
    opt.hysteresis = c.nsc.hysteresis;
    dg.add(std::make_shared<NscController>("controller", design, opt));
    dg.add(std::make_shared<Saturation>("sat", s.plant.u_bar));
    const PlantInfo plant = add_plant(s.plant, dg);
    if (state_from.empty()) {
      if (s.plant.type == "model35" || (s.plant.type == "state_space" && plant.order == n)) {
        if (plant.order != n)
          throw SimulationError("controller '" + c.name + "': the design model has " + std::to_string(n) +
                                " states, the plant " + std::to_string(plant.order));
        state_from = "plant.x";
      } else if (plant.has_ydot && n == 2) {
        dg.add(std::make_shared<Mux>("state", 2));
        dg.connect("plant", "y", "state", "in0");
        dg.connect("plant", "ydot", "state", "in1");
        state_from = "state.y";
      } else {
        throw SimulationError("controller '" + c.name + "': state_source exact needs plant model35, plant1, "
                              "or a state_space plant of the design order; use state_source: estimated");
      }
    }
    const auto dot = state_from.find('.');
    dg.connect(state_from.substr(0, dot), state_from.substr(dot + 1), "controller", "x");
    if (c.nsc.state_source == "estimated") dg.connect("plant", "y", "estimator", "y");
    dg.connect("controller", "u", "sat", "u");
    dg.connect("sat", "y", "plant", "u");
    dg.finalize();
    lay.level = dg.signal("controller", "level");
    lay.xe = dg.signal("controller", "xe");
    lay.ctrl_clipped = dg.signal("controller", "clipped");
    lay.switch_count = dg.discrete_index("controller", "switch_count");
    lay.last_switch_t = dg.discrete_index("controller", "last_switch_t");
    lay.last_switch_from = dg.discrete_index("controller", "last_switch_from");
    lay.xe_names = {"position_error", "velocity_error"};
    lay.xe_units = {"m", "m/s"};
    if (n != 2) {
      lay.xe_names.clear();
      lay.xe_units.assign(static_cast<std::size_t>(n), "");
      for (int i = 0; i < n; ++i) lay.xe_names.push_back("xe" + std::to_string(i + 1));
    }
    lay.mode_fixed = 0;
    lay.x_names = plant.names;
    lay.x_units = plant.units;
  } else if (c.type == "pid" || c.type == "pid_aw") {
    const PidConfig cfg = pid_config(s, c);
    auto pid = std::make_shared<Pid>("controller", cfg);
    const bool wants_ydot = pid->inputs().size() > 2;
    dg.add(pid);
    dg.add(std::make_shared<Saturation>("sat", s.plant.u_bar));
    const PlantInfo plant = add_plant(s.plant, dg);
    dg.connect("ref", "r", "controller", "r");
    dg.connect("plant", "y", "controller", "y");
    if (wants_ydot) {
      if (!plant.has_ydot)
        throw SimulationError("controller '" + c.name + "': continuous clamping needs a plant with an exact ydot");
      dg.connect("plant", "ydot", "controller", "ydot");
    }
    dg.connect("controller", "u", "sat", "u");
    dg.connect("sat", "y", "plant", "u");
    dg.finalize();
    lay.mode_fixed = -1;
    lay.x_names = plant.names;
    lay.x_units = plant.units;
  } else {
    throw SimulationError("unknown controller type '" + c.type + "'");
  }
  lay.y = dg.signal("plant", "y");
  lay.y_meas = lay.y;
  lay.r = dg.signal("ref", "r");
  lay.u = dg.signal("sat", "y");
  lay.clipped = dg.signal("sat", "clipped");
  lay.plant_x = dg.signal("plant", "x");
  return lay;
}

}  // namespace pztsim::scenario
