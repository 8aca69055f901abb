#include "scenarios/block_factories.hpp"

#include <complex>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <tuple>

#include "controllers/cnf.hpp"
#include "controllers/compensated_stage.hpp"
#include "controllers/mpc.hpp"
#include "controllers/nsc_controller.hpp"
#include "controllers/pid.hpp"
#include "controllers/ptos.hpp"
#include "controllers/state_observer.hpp"
#include "controllers/velocity_estimator.hpp"
#include "core/error.hpp"
#include "core/linearize.hpp"
#include "models/creep.hpp"
#include "models/dsp.hpp"
#include "models/paper_plants.hpp"
#include "models/reference.hpp"
#include "models/saturation.hpp"
#include "models/state_space.hpp"
#include "models/transfer_function.hpp"
#include "models/waveform.hpp"
#include "scenarios/bound.hpp"
#include "scenarios/builtin_types.hpp"
#include "scenarios/preflight.hpp"
#include "scenarios/registry.hpp"
#include "scenarios/runner.hpp"

namespace pztsim::scenario {

PrandtlIshlinskiiOperator pi_operator(const StageChainSpec& c) {
  if (!c.pi.thresholds.empty()) {
    PrandtlIshlinskiiOperator op;
    op.w0 = c.pi.w0;
    op.r = c.pi.thresholds;
    op.w = c.pi.weights;
    return op;
  }
  // The fit takes milliseconds and is asked for by the reach check, the inner-loop
  // design and the chain of every run: memoised per (Bouc-Wen, range, operators).
  using Key = std::tuple<double, double, double, double, double, double, double, int>;
  static std::mutex mutex;
  static std::map<Key, PrandtlIshlinskiiOperator> fits;
  const Key key{c.pzt.d, c.pzt.alpha,       c.pzt.beta,        c.pzt.gamma,
                c.pzt.n, c.amplifier.v_min, c.amplifier.v_max, c.pi.operators};
  const std::lock_guard<std::mutex> lock(mutex);
  if (const auto it = fits.find(key); it != fits.end()) return it->second;
  PrandtlIshlinskiiFitOptions o;
  o.operators = c.pi.operators;
  o.v_min = c.amplifier.v_min;
  o.v_max = c.amplifier.v_max;
  return fits.emplace(key, fit_prandtl_ishlinskii(c.pzt, o).op).first->second;
}

InnerLoopDesign design_inner_loop(const StageChainSpec& c) {
  const InnerLoopSpec& il = c.inner_loop;
  InnerLoopDesign d;
  d.precompensator = il.pre;
  d.inverse_bouc_wen = il.feedforward == "inverse_bouc_wen";
  d.inverse_prandtl_ishlinskii = il.feedforward == "inverse_prandtl_ishlinskii";
  const bool pi = c.pzt_model == "prandtl_ishlinskii";
  std::optional<PrandtlIshlinskiiParams> pp;
  if (pi || d.inverse_prandtl_ishlinskii) pp = rest_pi_params(c);
  // Small-signal gain per volt at the amplifier input: d(1 − α) is the Bouc-Wen slope
  // at h = 0 and d w0 the PI's just after a reversal; with a hysteresis feedforward
  // the PZT is linear with gain d.
  const double slope = pi ? pp->op.w0 : 1.0 - c.pzt.alpha;
  const bool ff = d.inverse_bouc_wen || d.inverse_prandtl_ishlinskii;
  const double k_lin = c.amplifier.gain * c.pzt.d * (ff ? 1.0 : slope);
  double k_default = k_lin;
  if (il.type == "integral_irc") {
    d.irc = true;
    d.irc_params = irc_params(k_lin, 2 * std::numbers::pi * c.flexure.modes.front().frequency_hz, il.irc_d_f);
    d.precompensator.notch = false;
    k_default = k_lin * il.irc_d_f / (il.irc_d_f - 1.0);
  }
  if (d.inverse_bouc_wen) {
    d.hysteresis.model = c.pzt;
    d.hysteresis.amp_gain = c.amplifier.gain;
    // The copy starts where the PZT rests, and leaves the rest where it is.
    d.hysteresis.h0 = rest_h0(c);
    d.hysteresis.h_ref = d.hysteresis.h0;
  }
  if (d.inverse_prandtl_ishlinskii) {
    // The PI copy (rate independent: its closed-form inverse) starts at the play state
    // at rest, and leaves the rest where it is (y_ref = Γ at rest).
    auto& m = d.pi_compensator;
    m.model = *pp;
    m.model.rate_gain = 0.0;
    m.amp_gain = c.amplifier.gain;
    m.offset = c.rest;
    m.y_ref = pi_output(pp->op, c.rest, initial_play_state(*pp));
  }
  d.precompensator.k_p_hat = il.k_p_hat.value_or(k_default);
  d.enabled = il.type != "none";
  return d;
}

namespace {

/// The physical chain of the scenario's plant with the inner loop as designed.
CompensatedStageParams chain_params(const Scenario& s, const InnerLoopDesign& il, bool open_loop) {
  const StageChainSpec& c = s.plant.chain;
  CompensatedStageParams p;
  p.chain.amplifier = c.amplifier;
  p.chain.amplifier.offset = c.rest;
  p.chain.amplifier.v0 = c.rest;
  p.chain.pzt = c.pzt;
  if (c.pzt_model == "prandtl_ishlinskii")
    p.chain.pi = rest_pi_params(c);
  else
    p.chain.h0 = rest_h0(c);
  if (c.creep.enabled) {
    CreepParams cp;
    cp.elements = log_law_elements(c.creep.rate_per_decade, c.creep.t_min, c.creep.t_max, c.creep.per_decade);
    p.chain.creep = cp;
  }
  p.chain.flexure = c.flexure;
  p.chain.sensor = c.sensor;
  p.chain.sensor.f_adc = s.sample_rate;
  p.chain.sensor.seed = s.seed;
  p.chain.sensor.sample = s.noise_sample;
  if (const SensorNoiseSpec& a = c.sensor_noise; a.enabled()) {
    SensorNoiseParams n;
    n.rms = a.rms.value_or(0.0);
    n.f_s = c.sensor.f_s;
    n.rate = a.rate.value_or(10.0 * s.sample_rate);
    n.flicker_corner = a.flicker_corner.value_or(0.0);
    n.flicker_min = a.flicker_min;
    n.drift_rate = a.drift_rate.value_or(0.0);
    n.walk = a.drift_walk.value_or(0.0);
    n.seed = s.seed;
    n.sample = s.noise_sample;
    n.stream = p.chain.sensor.stream;
    p.chain.sensor_noise = n;
  }
  p.precompensator = il.precompensator;
  p.irc = il.irc;
  p.irc_params = il.irc_params;
  p.inverse_bouc_wen = il.inverse_bouc_wen;
  p.hysteresis = il.hysteresis;
  p.inverse_prandtl_ishlinskii = il.inverse_prandtl_ishlinskii;
  p.pi_compensator = il.pi_compensator;
  p.open_loop = open_loop;
  p.inner_loop = il.enabled;
  return p;
}

}  // namespace

StageChainLayout add_stage_chain_plant(const Scenario& s, Diagram& dg, bool amplifier_input,
                                       const InnerLoopDesign* inner_loop) {
  const InnerLoopDesign own = inner_loop != nullptr ? InnerLoopDesign{} : design_inner_loop(s.plant.chain);
  const CompensatedStagePorts ports =
      add_compensated_stage(dg, chain_params(s, inner_loop != nullptr ? *inner_loop : own, amplifier_input));
  StageChainLayout lay;
  lay.input_block = ports.input_block;
  lay.input_port = ports.input_port;
  // The recorded chain state: amplifier voltage, hysteresis, true and analog-measured position.
  dg.add(std::make_shared<Mux>("chain_x", 4));
  dg.connect(ports.chain.amplifier, "v", "chain_x", "in0");
  dg.connect("pzt", "h", "chain_x", "in1");
  dg.connect(ports.chain.position_block, "y", "chain_x", "in2");
  dg.connect(ports.chain.sensor, "y_analog", "chain_x", "in3");
  lay.amplifier = ports.chain.amplifier;
  lay.position_block = ports.chain.position_block;
  lay.sensor = ports.chain.sensor;
  return lay;
}

void add_stage_chain_dac(const Scenario& s, Diagram& dg, const std::string& block, const std::string& port) {
  const DacSpec& c = s.plant.chain.dac;
  DspParams dp;
  dp.f_sample = s.sample_rate;
  dp.bits = c.bits;
  dp.u_min = c.min;
  dp.u_max = c.max;
  dp.delay_samples = c.delay_samples;
  dp.unit = "m";
  dg.add(std::make_shared<DspDac>("dac", dp));
  dg.connect("dac", "u_held", block, port);
}

// ---------------------------------------------------------------------------------
// The factories of the built-in plant types (registry.cpp): one block "plant", or
// the blocks of the stage chain; input "u"; outputs "y", "x" and, where the model
// provides it, the exact derivative "ydot".
// ---------------------------------------------------------------------------------

PlantPorts build_stage_chain_plant(const PlantBuild& pb, Diagram& dg) {
  PlantPorts info;
  const StageChainLayout lay = add_stage_chain_plant(pb.scenario, dg, pb.amplifier_input, pb.inner_loop);
  info.order = 4;
  info.names = {"v_amp", "h", "y", "y_analog"};
  info.units = {"V", "m", "m", "m"};
  info.in_block = lay.input_block;
  info.in_port = lay.input_port;
  info.y_block = lay.position_block;
  info.meas_block = lay.sensor;
  info.meas_port = "y_meas";
  info.x_block = "chain_x";
  info.x_port = "y";
  info.amp_block = lay.amplifier;
  return info;
}

PlantPorts build_model35_plant(const PlantBuild& pb, Diagram& dg) {
  const PlantSpec& p = pb.scenario.plant;
  PlantPorts info;
  dg.add(std::make_shared<Model35>("plant", p.model35.a1, p.model35.a2, p.model35.b_tilde));
  info.has_ydot = true;
  info.order = 2;
  info.names = {"position", "velocity"};
  info.units = {"m", "m/s"};
  return info;
}

PlantPorts build_plant1_plant(const PlantBuild& pb, Diagram& dg) {
  const PlantSpec& p = pb.scenario.plant;
  PlantPorts info;
  dg.add(make_plant1("plant", p.tau0, p.tau1));
  info.has_ydot = true;
  info.order = 5;
  for (const auto& st : dg.block(dg.num_blocks() - 1).states()) {
    info.names.push_back(st.name);
    info.units.push_back(st.unit);
  }
  return info;
}

PlantPorts build_state_space_plant(const PlantBuild& pb, Diagram& dg) {
  const PlantSpec& p = pb.scenario.plant;
  PlantPorts info;
  Eigen::MatrixXd D = p.D ? *p.D : Eigen::MatrixXd::Zero(p.C->rows(), p.B->cols());
  const int n = static_cast<int>(p.A->rows());
  // Units as declared (state_names, state_units), else unknown: nothing in a general
  // (A, B, C) says what its states are.
  StateSpaceOptions so;
  so.states = numbered_states(n, output::kUnknownUnit);
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (k < p.state_names.size()) so.states[k].name = p.state_names[k];
    if (k < p.state_units.size()) so.states[k].unit = p.state_units[k];
  }
  auto b = std::make_shared<StateSpace>("plant", *p.A, *p.B, *p.C, D, so);
  info.order = n;
  for (const auto& st : b->states()) {
    info.names.push_back(st.name);
    info.units.push_back(st.unit);
  }
  dg.add(b);
  return info;
}

PlantPorts build_transfer_function_plant(const PlantBuild& pb, Diagram& dg) {
  const PlantSpec& p = pb.scenario.plant;
  PlantPorts info;
  TransferFunction tf = [&] {
    if (!p.den.empty()) return TransferFunction::from_coefficients(p.num, p.den);
    std::vector<std::complex<double>> z(p.zeros.begin(), p.zeros.end()), q(p.poles.begin(), p.poles.end());
    return TransferFunction::from_zpk(z, q, p.gain.value_or(1.0));
  }();
  auto b = make_transfer_function_block("plant", tf);
  info.order = tf.order();
  // The controllable canonical form (models/transfer_function.hpp): x_k = w^(k-1) with
  // w^(n) + ... = u (m), so w is in m s^n and x_k in m s^(n-k+1).
  for (const auto& st : b->states()) {
    const int power = info.order - static_cast<int>(info.names.size());
    info.names.push_back(st.name);
    info.units.push_back(power == 1 ? std::string("m*s") : "m*s^" + std::to_string(power));
  }
  dg.add(b);
  return info;
}

namespace {

/// Adds the plant of the scenario's type (its registry row's factory).
PlantPorts add_plant(const Scenario& s, Diagram& dg, bool amplifier_input = false,
                     const InnerLoopDesign* inner_loop = nullptr) {
  const PlantType* t = find_plant_type(s.plant.type);
  if (t == nullptr) throw SimulationError("unknown plant type '" + s.plant.type + "'");
  return t->build(PlantBuild{s, amplifier_input, inner_loop}, dg);
}

PidConfig pid_config(const Scenario& s, const ControllerSpec& c, bool anti_windup) {
  PidConfig cfg;
  cfg.kp = c.pid.kp;
  cfg.ki = c.pid.ki;
  cfg.kd = c.pid.kd;
  cfg.tf = c.pid.tf;
  cfg.timing = c.pid.timing;
  cfg.ts = cfg.timing == PidTiming::Sampled ? 1.0 / s.sample_rate : 0.0;
  cfg.u_bar = s.plant.u_bar;
  if (anti_windup) {
    cfg.anti_windup = c.pid.anti_windup;
    cfg.tracking_time = tracking_time(c.pid);
  }
  return cfg;
}

}  // namespace

AnalysisPorts add_plant_for_analysis(const Scenario& s, Diagram& dg) {
  const PlantPorts plant = add_plant(s, dg);
  const bool chain = is_stage_chain(s.plant);
  return {plant.in_block, plant.in_port, chain ? plant.meas_block : plant.y_block, chain ? "y_analog" : plant.y_port};
}

PlantAtRest linearize_plant_at_rest(const Scenario& s) {
  Diagram dg;
  dg.add(std::make_shared<Sine>("cmd", SineParams{0.0, 0.0, 1.0, 0.0, "m"}));
  const AnalysisPorts ports = add_plant_for_analysis(s, dg);
  dg.connect("cmd", "y", ports.in_block, ports.in_port);
  dg.finalize();
  LinearizeOptions lo;
  lo.input_typical = 1e-6;
  const SignalRef out = dg.signal(ports.out_block, ports.out_port);
  return {ports, out, linearize(dg, dg.make_context(), dg.signal("cmd", "y"), out, lo)};
}

namespace {

bool same_matrix(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && (a.size() == 0 || a == b);
}

}  // namespace

SecondOrderFit fit_design_model(const Scenario& s, const DesignModelSpec& m) {
  const LinearModel lin = linearize_plant_at_rest(s).model;
  // The frequency response and the fit are most of a design's cost, and every run of a
  // fitted controller on the same plant asks for them: memoised per (linearised model,
  // band), compared exactly, the newest 16 kept. The linearisation itself is cheap.
  struct Entry {
    Eigen::MatrixXd A, B, C, D;
    double f_min, f_max;
    SecondOrderFit fit;
  };
  static std::mutex mutex;
  static std::deque<Entry> fits;
  const auto matches = [&](const Entry& e) {
    return e.f_min == m.fit_f_min && e.f_max == m.fit_f_max && same_matrix(e.A, lin.A) && same_matrix(e.B, lin.B) &&
           same_matrix(e.C, lin.C) && same_matrix(e.D, lin.D);
  };
  {
    const std::lock_guard<std::mutex> lock(mutex);
    for (const Entry& e : fits)
      if (matches(e)) return e.fit;
  }
  const double g0 = lin.response(0.0).real();
  std::vector<double> w;
  std::vector<std::complex<double>> g;
  const int n = 60;
  for (int i = 0; i < n; ++i) {
    const double f = m.fit_f_min * std::pow(m.fit_f_max / m.fit_f_min, i / double(n - 1));
    w.push_back(2 * std::numbers::pi * f);
    g.push_back(lin.response(w.back()));
  }
  const SecondOrderFit fit = fit_second_order(w, g, g0);
  const std::lock_guard<std::mutex> lock(mutex);
  fits.push_front({lin.A, lin.B, lin.C, lin.D, m.fit_f_min, m.fit_f_max, fit});
  if (fits.size() > 16) fits.pop_back();
  return fit;
}

namespace {

/// "controllers[i]" of the controller named like c (names are unique).
std::string path_of(const Scenario& s, const ControllerSpec& c) {
  for (std::size_t i = 0; i < s.controllers.size(); ++i)
    if (s.controllers[i].name == c.name) return controller_path(i);
  return "controllers";
}

/// The hint for a design model of order n whose state the plant cannot give.
std::string state_source_hint(Eigen::Index n) {
  if (n == 2)
    return "use state_source: estimated (the measured position and a filtered backward-difference velocity), "
           "or state_source: observer with timing: sampled";
  return "use state_source: observer with timing: sampled (a sampled observer on the " + std::to_string(n) +
         "-state design model; state_source: estimated needs a 2-state design model)";
}

/// Names and units of the design state x_e = x − x_r: [position_error (m),
/// velocity_error (m/s)] for a companion form (its C = [1 0] and first row [0 1]
/// make x = [y, ẏ]); else the design model's declared ones; else the plant's, when
/// the design model is the state_space plant itself; else unknown.
void design_state_names(const Scenario& s, const ControllerSpec& c, const nsc::DesignModel& m,
                        std::vector<std::string>& names, std::vector<std::string>& units) {
  const auto n = static_cast<std::size_t>(m.A.rows());
  names.clear();
  units.clear();
  const bool companion =
      n == 2 && m.A(0, 0) == 0.0 && m.A(0, 1) == 1.0 && m.B(0) == 0.0 && m.C(0) == 1.0 && m.C(1) == 0.0;
  if (companion) {
    names = {"position_error", "velocity_error"};
    units = {"m", "m/s"};
    return;
  }
  const DesignModelSpec& dm = c.nsc.design_model;
  std::vector<std::string> base_names = dm.state_names, base_units = dm.state_units;
  const PlantSpec& p = s.plant;
  const PlantType* pt = find_plant_type(p.type);
  // (Only a state_space plant, of the plant types that hold the state, has A, B, C.)
  if (base_names.empty() && base_units.empty() && pt != nullptr && pt->holds_state && p.A && p.B && p.C && dm.A &&
      dm.B && dm.C && *p.A == *dm.A && *p.B == *dm.B && *p.C == *dm.C) {
    base_names = p.state_names;
    base_units = p.state_units;
  }
  for (std::size_t i = 0; i < n; ++i) {
    names.push_back(i < base_names.size() ? base_names[i] + "_error" : "xe" + std::to_string(i + 1));
    units.push_back(i < base_units.size() ? base_units[i] : std::string(output::kUnknownUnit));
  }
}

}  // namespace

ObserverSetup observer_setup(const Scenario& s, const ControllerSpec& c) {
  const bool chain = is_stage_chain(s.plant);
  const std::string cpath = path_of(s, c);
  const nsc::DesignModel m = design_model_for(s, c);
  ObserverSetup o;
  o.model.A = m.A;
  o.model.B = m.B;
  o.model.C = m.C;
  o.model.D = Eigen::MatrixXd::Zero(1, 1);
  o.ts = 1.0 / s.sample_rate;
  StateObserverOptions& oo = o.options;
  oo.design = c.nsc.observer_design;
  oo.q = c.nsc.observer_process_rms * c.nsc.observer_process_rms;
  const double noise = c.nsc.observer_noise_rms.value_or(chain ? s.plant.chain.sensor.sigma : 4.7e-9);
  if (oo.design == ObserverDesign::Kalman && !(noise > 0))
    throw ConfigIssue(cpath + ".observer.measurement_noise",
                      cpath +
                          ".observer.measurement_noise is not given and plant.sensor.noise = 0: the Kalman "
                          "observer of controller '" +
                          c.name +
                          "' needs a measurement noise > 0; give "
                          "observer.measurement_noise (e.g. \"1 nm\"), or use observer.design: luenberger");
  oo.r = noise * noise;
  oo.omega_o = c.nsc.observer_omega;
  oo.zeta_o = c.nsc.observer_zeta;
  // The stage chain's DAC (added after the controller, one sample of delay) applies
  // the command read now over the coming interval; without a DAC the command read
  // now was applied over the interval that ends now.
  oo.input_timing =
      chain ? StateObserverOptions::InputTiming::AppliedFromTick : StateObserverOptions::InputTiming::AppliedBeforeTick;
  return o;
}

void design_state_labels(const Scenario& s, const ControllerSpec& c, const nsc::DesignModel& m,
                         std::vector<std::string>& names, std::vector<std::string>& units) {
  design_state_names(s, c, m, names, units);
}

// ---------------------------------------------------------------------------------
// The design, then the loop of one run
// ---------------------------------------------------------------------------------

DesignedController design_controller(const Scenario& basis, const ControllerSpec& c, const CaseSpec& k) {
  const ControllerType* t = find_controller_type(c.type);
  if (t == nullptr) throw SimulationError("unknown controller type '" + c.type + "'");
  DesignedController d;
  d.spec = c;
  d.path = path_of(basis, c);
  if (is_stage_chain(basis.plant)) d.inner_loop = design_inner_loop(basis.plant.chain);
  if (t->prepare) d.prepared = t->prepare(basis, c, k);
  return d;
}

ControllerLoop::ControllerLoop(const Scenario& plant, const DesignedController& d, const CaseSpec& k, Diagram& dg,
                               output::RunRecord& rec)
    : s_(plant), d_(d), k_(k), dg_(dg), rec_(rec), chain_(is_stage_chain(plant.plant)) {}

const PlantPorts& ControllerLoop::plant(bool amplifier_input) {
  if (!plant_added_) {
    plant_ = add_plant(s_, dg_, amplifier_input, d_.inner_loop ? &*d_.inner_loop : nullptr);
    plant_added_ = true;
  }
  return plant_;
}
void ControllerLoop::add_step_reference() {
  if (k_.type == "step") {
    dg_.add(Reference::step("ref", k_.step));
    return;
  }
  CaseReference::Params p;
  if (k_.type == "staircase") {
    p.shape = CaseReference::Shape::staircase;
    p.levels = k_.levels;
    for (std::size_t i = 0; i < k_.levels.size(); ++i) p.dwells.push_back(stair_dwell(k_, i));
  } else {
    p.shape = k_.type == "triangle" ? CaseReference::Shape::triangle : CaseReference::Shape::sine;
    p.amplitude = k_.amplitude;
    p.rate = k_.type == "triangle" ? k_.line_rate : k_.frequency;
    p.count = k_.type == "triangle" ? k_.lines : k_.cycles;
  }
  dg_.add(std::make_shared<CaseReference>("ref", std::move(p)));
}

void ControllerLoop::add_saturation() { dg_.add(std::make_shared<Saturation>("sat", s_.plant.u_bar)); }

void ControllerLoop::record_plant_signals() {
  lay_.x_names = plant_.names;
  lay_.x_units = plant_.units;
  lay_.y = dg_.signal(plant_.y_block, plant_.y_port);
  lay_.y_meas = dg_.signal(plant_.meas_block, plant_.meas_port);
  lay_.plant_x = dg_.signal(plant_.x_block, plant_.x_port);
  if (!plant_.amp_block.empty()) {
    lay_.v_amp = dg_.signal(plant_.amp_block, "v");
    lay_.amp_mode = dg_.discrete_index(plant_.amp_block, "mode");
    lay_.amp_v_min = s_.plant.chain.amplifier.v_min;
    lay_.amp_v_max = s_.plant.chain.amplifier.v_max;
  }
}

void ControllerLoop::close_loop(const std::string& command_block, const std::string& command_port) {
  const PlantPorts& p = plant();
  if (chain_) {
    // The DAC last: at a tick it reads the command the controller has just computed.
    add_stage_chain_dac(s_, dg_, p.in_block, p.in_port);
    dg_.connect("sat", "y", "dac", "u");
  } else {
    dg_.connect("sat", "y", p.in_block, p.in_port);
  }
  dg_.finalize();
  record_plant_signals();
  lay_.r = dg_.signal("ref", "r");
  if (k_.type != "step") lay_.ref_segment = dg_.signal("ref", "segment");
  lay_.u = dg_.signal("sat", "y");
  lay_.command = dg_.signal(command_block, command_port);
  lay_.clipped = dg_.signal("sat", "clipped");
  if (chain_) lay_.dac_clipped = dg_.signal("dac", "clipped");
}

void ControllerLoop::finish_open_loop() {
  plant();
  dg_.finalize();
  record_plant_signals();
}

LoopLayout build_loop(const Scenario& plant, const DesignedController& d, const CaseSpec& k, Diagram& dg,
                      output::RunRecord& rec) {
  const ControllerType* t = find_controller_type(d.spec.type);
  if (t == nullptr) throw SimulationError("unknown controller type '" + d.spec.type + "'");
  if (is_stage_chain(plant.plant) && !d.inner_loop)
    throw SimulationError("controller '" + d.spec.name +
                          "' was designed on a plant without the stage chain's inner loop, and cannot drive one");
  const ControllerSpec& c = d.spec;
  ControllerLoop loop(plant, d, k, dg, rec);
  // The stage chain goes first: its sensor must tick before the sampled controller
  // and estimator of the same rate read it (blocks tick in the order they are added).
  if (loop.stage_chain()) loop.plant(t->drives_amplifier && t->drives_amplifier(c));
  t->build(loop);
  return loop.layout();
}

LoopLayout build_loop(const Scenario& s, const ControllerSpec& c, const CaseSpec& k, Diagram& dg,
                      output::RunRecord& rec) {
  return build_loop(s, design_controller(s, c, k), k, dg, rec);
}

// ---------------------------------------------------------------------------------
// The factories of the built-in controller types (registry.cpp)
// ---------------------------------------------------------------------------------

namespace {

/// The design of nsc (switching between the levels) and lq (level 0 only).
StateFeedbackDesign prepare_state_feedback(const Scenario& s, const ControllerSpec& c, const CaseSpec& k) {
  StateFeedbackDesign d;
  d.ts = c.nsc.timing == "sampled" ? 1.0 / s.sample_rate : 0.0;
  d.design = design_for(s, c, k);
  const auto n = d.design.x0.size();
  if (c.nsc.state_source == "estimated" && n != 2) {
    const std::string cpath = path_of(s, c);
    throw ConfigIssue(cpath + ".state_source",
                      cpath +
                          ".state_source = estimated needs a 2-state design model [position, velocity], "
                          "but the design model of controller '" +
                          c.name + "' has " + std::to_string(n) + " states; " + state_source_hint(n));
  }
  if (c.nsc.state_source == "observer") d.observer = observer_setup(s, c);
  // A design model fitted to the plant is a companion form whatever its coefficients,
  // so its state names need no second fit (the fit is most of a design's cost).
  const bool fitted = c.nsc.design_model.fit == "plant";
  design_state_names(s, c, fitted ? nsc::companion_model(0.0, 0.0, 1.0) : design_model_for(s, c), d.xe_names,
                     d.xe_units);
  return d;
}

/// The state source of a model-based controller as prepared.
struct StateSource {
  double ts = 0;  ///< s, the sample period (sampled timing), else 0
  const ObserverSetup* observer = nullptr;
};

/// The loop of a model-based controller (nsc, lq, mpc, ptos, cnf): the step
/// reference, the state source, the controller block (named "controller", input
/// "x" the design-model state, outputs "u" and "clipped"), the clip and the plant.
/// The state source: the estimator (state_source: estimated) or the observer, added
/// before the controller, which reads it in the same tick; or the exact state: the
/// plant's own where it is the design model's (model35 for a 2-state model, a
/// state_space plant of the design order), or [y, ẏ] from the exact output
/// derivative of plants that have one.
void build_model_based(ControllerLoop& loop, const StateSource& src, int n, std::shared_ptr<Block> controller) {
  const Scenario& s = loop.scenario();
  const ControllerSpec& c = loop.controller();
  Diagram& dg = loop.diagram();
  const std::string& cpath = loop.path();
  loop.add_step_reference();
  std::string state_from;  // "block.port" feeding the controller's x input
  if (c.nsc.state_source == "estimated") {
    dg.add(std::make_shared<VelocityEstimator>("estimator", c.nsc.velocity_filter_hz, src.ts));
    state_from = "estimator.x";
  } else if (src.observer != nullptr) {
    const ObserverSetup& o = *src.observer;
    dg.add(std::make_shared<StateObserver>("estimator", o.model, o.ts, o.options));
    state_from = "estimator.x";
  }
  dg.add(std::move(controller));
  loop.add_saturation();
  const PlantPorts& plant = loop.plant();
  if (state_from.empty()) {
    const PlantType* pt = find_plant_type(s.plant.type);
    const bool holds = pt != nullptr && pt->holds_state;
    if (holds && plant.order == n) {
      state_from = "plant.x";
    } else if (plant.has_ydot && n == 2) {
      dg.add(std::make_shared<Mux>("state", 2));
      dg.connect("plant", "y", "state", "in0");
      dg.connect("plant", "ydot", "state", "in1");
      state_from = "state.y";
    } else {
      std::string have = "plant " + s.plant.type;
      if (holds)
        have += " has " + std::to_string(plant.order) + " states";
      else if (pt != nullptr && !pt->state_note.empty())
        have += pt->state_note;
      else
        have += " has no state of the design model";
      throw ConfigIssue(cpath + ".state_source",
                        cpath +
                            ".state_source = exact needs the plant to hold the design model's state, but the "
                            "design model of controller '" +
                            c.name + "' has " + std::to_string(n) + " states and " + have + "; " +
                            state_source_hint(n));
    }
  }
  const auto dot = state_from.find('.');
  dg.connect(state_from.substr(0, dot), state_from.substr(dot + 1), "controller", "x");
  if (loop.run_case().type != "step") {
    // Tracking (nsc, lq): the reference and its segment (controllers/nsc_controller.hpp).
    dg.connect("ref", "r", "controller", "r");
    dg.connect("ref", "segment", "controller", "segment");
  }
  if (c.nsc.state_source != "exact") dg.connect(plant.meas_block, plant.meas_port, "estimator", "y");
  if (c.nsc.state_source == "observer") dg.connect("sat", "y", "estimator", "u");
  dg.connect("controller", "u", "sat", "u");
  loop.close_loop();
  loop.layout().ctrl_clipped = dg.signal("controller", "clipped");
}

/// nsc (switching between the levels of the design) and lq (level 0 only).
void build_state_feedback(ControllerLoop& loop) {
  const ControllerSpec& c = loop.controller();
  Diagram& dg = loop.diagram();
  LoopLayout& lay = loop.layout();
  output::RunRecord& rec = loop.record();
  const StateFeedbackDesign& sf = loop.designed().as<StateFeedbackDesign>();
  const nsc::Design& design = sf.design;

  for (const auto& l : design.levels) rec.design.push_back({l.rho, l.P, l.K, l.K_physical, l.mu});
  for (const auto& ch : design.checks)
    if (!ch.passed && ch.severity == nsc::Check::Severity::warning)
      rec.warnings.push_back("design: " + ch.name + ": " + ch.detail);
  NscControllerOptions opt;
  opt.kind = c.type;
  opt.sample_period = sf.ts;
  opt.switching = c.nsc.switching;
  opt.hysteresis = c.nsc.hysteresis;
  opt.tracking = loop.run_case().type != "step";
  opt.state_feedthrough = c.nsc.state_source == "exact";
  build_model_based(loop, {sf.ts, sf.observer ? &*sf.observer : nullptr}, static_cast<int>(design.x0.size()),
                    std::make_shared<NscController>("controller", design, opt));
  lay.xe_names = sf.xe_names;
  lay.xe_units = sf.xe_units;
  lay.mode_fixed = 0;
  lay.level = dg.signal("controller", "level");
  lay.xe = dg.signal("controller", "xe");
  lay.switch_count = dg.discrete_index("controller", "switch_count");
  lay.last_switch_t = dg.discrete_index("controller", "last_switch_t");
  lay.last_switch_from = dg.discrete_index("controller", "last_switch_from");
}

RivalSource prepare_rival_source(const Scenario& s, const ControllerSpec& c, bool sampled, Eigen::Index n) {
  RivalSource r;
  r.ts = sampled ? 1.0 / s.sample_rate : 0.0;
  if (c.nsc.state_source == "estimated" && n != 2) {
    const std::string cpath = path_of(s, c);
    throw ConfigIssue(cpath + ".state_source",
                      cpath +
                          ".state_source = estimated needs a 2-state design model [position, velocity], "
                          "but the design model of controller '" +
                          c.name + "' has " + std::to_string(n) + " states; " + state_source_hint(n));
  }
  if (c.nsc.state_source == "observer") r.observer = observer_setup(s, c);
  return r;
}

/// The design checks relaxed to warnings that did not pass, as run warnings (an
/// info check only describes the design, as (49) does for nsc).
void record_checks(output::RunRecord& rec, const std::vector<nsc::Check>& checks) {
  for (const auto& ch : checks)
    if (!ch.passed && ch.severity != nsc::Check::Severity::info)
      rec.warnings.push_back("design: " + ch.name + ": " + ch.detail);
}

/// pid, and pid_aw (its configuration holds the anti-windup).
void build_pid_feedback(ControllerLoop& loop) {
  const Scenario& s = loop.scenario();
  Diagram& dg = loop.diagram();
  const std::string& cpath = loop.path();
  loop.add_step_reference();
  auto pid = std::make_shared<Pid>("controller", loop.designed().as<PidDesign>().config);
  const bool wants_ydot = pid->inputs().size() > 2;
  dg.add(pid);
  loop.add_saturation();
  const PlantPorts& plant = loop.plant();
  dg.connect("ref", "r", "controller", "r");
  dg.connect(plant.meas_block, plant.meas_port, "controller", "y");
  if (wants_ydot) {
    if (!plant.has_ydot)
      throw ConfigIssue(cpath + ".anti_windup",
                        cpath +
                            ".anti_windup = clamping with timing: continuous needs the exact output "
                            "derivative of the plant, which plant " +
                            s.plant.type +
                            " does not give; use timing: sampled, or anti_windup: back_calculation or "
                            "conditional");
    dg.connect("plant", "ydot", "controller", "ydot");
  }
  dg.connect("controller", "u", "sat", "u");
  loop.close_loop();
  loop.layout().mode_fixed = -1;
}

}  // namespace

std::any prepare_nsc(const Scenario& s, const ControllerSpec& c, const CaseSpec& k) {
  return prepare_state_feedback(s, c, k);
}
std::any prepare_lq(const Scenario& s, const ControllerSpec& c, const CaseSpec& k) {
  return prepare_state_feedback(s, c, k);
}
std::any prepare_pid(const Scenario& s, const ControllerSpec& c, const CaseSpec&) {
  return PidDesign{pid_config(s, c, false)};
}
std::any prepare_pid_aw(const Scenario& s, const ControllerSpec& c, const CaseSpec&) {
  return PidDesign{pid_config(s, c, true)};
}
std::any prepare_mpc(const Scenario& s, const ControllerSpec& c, const CaseSpec& k) {
  const nsc::DesignModel m = design_model_for(s, c);
  MpcSpec spec;
  spec.sample_period = 1.0 / s.sample_rate;
  spec.horizon = c.mpc.horizon;
  spec.Q = c.mpc.Q;
  spec.q_bandwidth = c.mpc.q_bandwidth;
  spec.r = c.mpc.r;
  spec.rate_bound = c.mpc.rate_bound;
  spec.max_qp_iterations = c.mpc.max_qp_iterations;
  spec.warm_start = c.mpc.warm_start == "none"       ? MpcWarmStart::None
                    : c.mpc.warm_start == "previous" ? MpcWarmStart::Previous
                                                     : MpcWarmStart::Shifted;
  return MpcPrepared{design_mpc(m, s.plant.u_bar, k.step, spec), prepare_rival_source(s, c, true, m.A.rows())};
}
std::any prepare_ptos(const Scenario& s, const ControllerSpec& c, const CaseSpec& k) {
  const nsc::DesignModel m = design_model_for(s, c);
  return PtosPrepared{design_ptos(m, s.plant.u_bar, k.step, c.ptos),
                      prepare_rival_source(s, c, c.nsc.timing == "sampled", m.A.rows())};
}
std::any prepare_cnf(const Scenario& s, const ControllerSpec& c, const CaseSpec& k) {
  const nsc::DesignModel m = design_model_for(s, c);
  return CnfPrepared{design_cnf(m, s.plant.u_bar, k.step, c.cnf),
                     prepare_rival_source(s, c, c.nsc.timing == "sampled", m.A.rows())};
}
void build_mpc_loop(ControllerLoop& loop) {
  const MpcPrepared& p = loop.designed().as<MpcPrepared>();
  build_model_based(loop, {p.source.ts, p.source.observer ? &*p.source.observer : nullptr},
                    static_cast<int>(p.design.Ad.rows()), std::make_shared<MpcController>("controller", p.design));
  loop.layout().mode_fixed = -1;
}
void build_ptos_loop(ControllerLoop& loop) {
  const PtosPrepared& p = loop.designed().as<PtosPrepared>();
  record_checks(loop.record(), p.design.checks);
  PtosControllerOptions o;
  o.sample_period = p.source.ts;
  build_model_based(loop, {p.source.ts, p.source.observer ? &*p.source.observer : nullptr}, 2,
                    std::make_shared<PtosController>("controller", p.design, o));
  loop.layout().mode_fixed = -1;
}
void build_cnf_loop(ControllerLoop& loop) {
  const CnfPrepared& p = loop.designed().as<CnfPrepared>();
  record_checks(loop.record(), p.design.checks);
  CnfControllerOptions o;
  o.sample_period = p.source.ts;
  build_model_based(loop, {p.source.ts, p.source.observer ? &*p.source.observer : nullptr}, 2,
                    std::make_shared<CnfController>("controller", p.design, o));
  loop.layout().mode_fixed = -1;
}
std::any prepare_time_optimal(const Scenario& s, const ControllerSpec& c, const CaseSpec& k) {
  std::string basis;
  bool certified = true;
  const TimeOptimalProblem p = bound_problem(s, k, &basis, &certified);
  TimeOptimalOptions o;
  o.tolerance = c.time_optimal.tolerance;
  o.keep_trajectory = true;
  const auto r = cached_time_optimal_bound(p, o);
  if (!r->reachable)
    throw DesignError("step", "the time-optimal bound finds the step " + format_number(k.step) +
                                  " m unreachable with |u| <= u_bar = " + format_number(s.plant.u_bar) +
                                  " m by the end of the run");
  TimeOptimalPlan plan;
  plan.t_star = r->t_star;
  plan.tolerance = r->tolerance;
  plan.h = r->h;
  plan.converged = r->converged;
  plan.basis = basis;
  plan.certified = certified;
  // The held input as a staircase: one step where the value changes.
  double last = 0.0;
  for (std::size_t j = 0; j < r->u.size(); ++j)
    if (j == 0 || r->u[j] != last) {
      plan.steps.push_back({static_cast<double>(j) * r->h, r->u[j]});
      last = r->u[j];
    }
  if (plan.steps.empty()) plan.steps.push_back({0.0, 0.0});
  return plan;
}
void build_time_optimal_loop(ControllerLoop& loop) {
  const TimeOptimalPlan& p = loop.designed().as<TimeOptimalPlan>();
  Diagram& dg = loop.diagram();
  loop.add_step_reference();
  dg.add(std::make_shared<Reference>("plan", p.steps, "m"));
  loop.add_saturation();
  dg.connect("plan", "r", "sat", "u");
  loop.close_loop("plan", "r");
  loop.layout().mode_fixed = -1;
  if (!p.certified)
    loop.record().warnings.push_back("the plan is the time-optimal input of the " + p.basis +
                                     ", played back open loop through a plant it does not bound");
}
void build_nsc_loop(ControllerLoop& loop) { build_state_feedback(loop); }
void build_lq_loop(ControllerLoop& loop) { build_state_feedback(loop); }
void build_pid_loop(ControllerLoop& loop) { build_pid_feedback(loop); }
void build_pid_aw_loop(ControllerLoop& loop) { build_pid_feedback(loop); }

void build_open_loop(ControllerLoop& loop) {
  const OpenLoopSpec& o = loop.controller().open_loop;
  Diagram& dg = loop.diagram();
  LoopLayout& lay = loop.layout();
  const bool amp = o.input == "amplifier";
  dg.add(std::make_shared<Sine>(
      "ref", SineParams{o.offset, o.amplitude, o.frequency, -std::numbers::pi / 2, amp ? "V" : "m"}));
  const PlantPorts& plant = loop.plant();
  dg.connect("ref", "y", plant.in_block, plant.in_port);
  loop.finish_open_loop();
  lay.mode_fixed = -1;
  lay.r = dg.signal("ref", "y");
  lay.u = lay.r;
  lay.clipped = SignalRef{-1, 0};  // no command clip: the drive bypasses sigma_p (the amplifier's limits: amp_mode)
  lay.command_unit = amp ? "V" : "m";
  lay.drive_period = 1.0 / o.frequency;
}

}  // namespace pztsim::scenario
