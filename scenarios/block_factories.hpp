#pragma once
/// \file
/// Builds the closed loop of one run from a scenario, through the registries of
/// plant and controller types (scenarios/registry.hpp: each type's factory), and the
/// blocks of the built-in types.
///
/// Plants (plant.type): model35, plant1, stage_chain, state_space, transfer_function.
/// Controllers (controllers[i].type): nsc, lq, pid, pid_aw, open_loop.

#include <any>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "controllers/hysteresis_compensator.hpp"
#include "controllers/irc.hpp"
#include "controllers/model_fit.hpp"
#include "controllers/nsc_design.hpp"
#include "controllers/prandtl_ishlinskii_compensator.hpp"
#include "controllers/precompensator.hpp"
#include "controllers/state_observer.hpp"
#include "core/diagram.hpp"
#include "core/linearize.hpp"
#include "output/run_record.hpp"
#include "scenarios/scenario.hpp"

namespace pztsim::scenario {

/// Where the signals a run records live in the context.
struct LoopLayout {
  SignalRef y, y_meas, r, u, clipped, plant_x;
  SignalRef command{-1, 0};        ///< the controller's output before the clip (= u where there is none)
  SignalRef v_amp{-1, 0};          ///< stage_chain: amplifier output (V)
  std::string command_unit = "m";  ///< unit of r and u
  double drive_period = 0;         ///< open_loop: period of the sine drive, s
  SignalRef level{-1, 0}, xe{-1, 0}, ctrl_clipped{-1, 0};
  SignalRef ref_segment{-1, 0};  ///< a case beyond a step: the reference's segment index
  int mode_fixed = -1;           ///< mode written for controllers without levels
  int switch_count = -1, last_switch_t = -1, last_switch_from = -1;  ///< indices in Context::d
  std::vector<std::string> x_names, x_units, xe_names, xe_units;
  // The limits of the loop beyond the command clip (stage_chain only):
  SignalRef dac_clipped{-1, 0};         ///< the DAC's "clipped" output (1 at the end of its range)
  int amp_mode = -1;                    ///< index in Context::d of the amplifier's mode (±1 slew, ±2 range)
  double amp_v_min = 0, amp_v_max = 0;  ///< V, the amplifier's range (for messages)
};

/// Where a plant, once added to a diagram, is fed and read ("block", "port"), and what
/// it offers a controller.
struct PlantPorts {
  bool has_ydot = false;                              ///< block "plant" has the exact output derivative "ydot"
  int order = 0;                                      ///< states of the recorded state "x"
  std::vector<std::string> names, units;              ///< of the recorded state
  std::string in_block = "plant", in_port = "u";      ///< the command u~ (m, or V at an amplifier input)
  std::string y_block = "plant", y_port = "y";        ///< true position (m)
  std::string meas_block = "plant", meas_port = "y";  ///< what a controller measures (m)
  std::string x_block = "plant", x_port = "x";        ///< the recorded state
  std::string amp_block;                              ///< stage_chain: the amplifier
};

/// The analog inner loop of a stage chain (controllers/compensated_stage.hpp) as
/// designed on a stage: the precompensator with its k̂_p resolved (the key, else the
/// small-signal gain per volt, g d (1 − α), or g d behind the inverse-Bouc-Wen
/// feedforward, times the IRC's D_f/(D_f − 1)), the IRC tuned to the first flexure
/// mode, and the feedforward's copy of the Bouc-Wen model. It is part of the
/// controller: designed on the nominal stage, it faces the true (perturbed) one.
struct InnerLoopDesign {
  PrecompensatorParams precompensator;
  bool enabled = true;  ///< inner_loop.type != none
  bool irc = false;
  IrcParams irc_params;
  bool inverse_bouc_wen = false;
  HysteresisCompensatorParams hysteresis;
  bool inverse_prandtl_ishlinskii = false;
  PrandtlIshlinskiiCompensatorParams pi_compensator;
};
InnerLoopDesign design_inner_loop(const StageChainSpec& stage);

/// A controller before it meets a plant: everything that is computed from what the
/// controller's designer knows (the design basis: the nominal scenario) and nothing
/// from the plant it will face. design_controller() runs once per (controller, case);
/// build_loop() then puts the same design in front of any plant, so a Monte Carlo
/// study designs once and perturbs only the plant, as a fielded controller is
/// designed once and meets every unit of a production run.
///
/// What is designed: the type's own design (ControllerType::prepare: for nsc/lq the
/// NSC/LQ levels, the design model (fitted to the basis' plant where asked), the
/// observer with its measurement noise; for pid/pid_aw the gains with the basis'
/// sample rate and u_bar), and, on a stage chain, the inner loop. What is the plant's:
/// every other key under plant (amplifier, pzt, creep, flexure, sensor, dac, u_bar of
/// the clip), the sampling rate of the ADC and DAC, the run's duration, band and solver.
struct DesignedController {
  ControllerSpec spec;                        ///< the controller's keys, as designed
  std::string path;                           ///< "controllers[i]" (for ConfigIssue)
  std::optional<InnerLoopDesign> inner_loop;  ///< on a stage chain
  std::any prepared;                          ///< ControllerType::prepare's value; empty without one

  /// The prepared value of type T; throws std::logic_error when it holds another.
  template <class T>
  const T& as() const {
    const T* p = std::any_cast<T>(&prepared);
    if (p == nullptr) throw std::logic_error("controller '" + spec.name + "': its design is not of the type asked");
    return *p;
  }
};

/// Designs controller `c` (one of basis.controllers) for case `k` on the scenario
/// `basis`. Throws DesignError or ConfigIssue as the build would.
DesignedController design_controller(const Scenario& basis, const ControllerSpec& c, const CaseSpec& k);

/// Adds the blocks of the loop to `dg`, connects and finalizes it: the controller as
/// designed in `d`, the plant of `plant` (its plant keys, sampling rate and seed). For
/// nsc/lq the design goes into rec.design. A configuration no loop can be built with
/// throws ConfigIssue (scenarios/preflight.hpp) at the key to blame, with a hint that
/// works; the loader calls this for every run before any run starts.
LoopLayout build_loop(const Scenario& plant, const DesignedController& d, const CaseSpec& k, Diagram& dg,
                      output::RunRecord& rec);
/// The loop with the controller designed on the same scenario:
/// build_loop(s, design_controller(s, c, k), k, dg, rec).
LoopLayout build_loop(const Scenario& s, const ControllerSpec& c, const CaseSpec& k, Diagram& dg,
                      output::RunRecord& rec);

/// The stage chain of a stage_chain plant (plant.chain) with its inner loop, without
/// the DAC: blocks "pre" (unless amplifier_input), "amp", "pzt", ["creep"], "flexure",
/// "sensor" and the recorder "chain_x" = [v_amp (V), h (m), y (m), y_analog (m)].
/// amplifier_input: no inner loop, the command enters at the amplifier input (V).
struct StageChainLayout {
  std::string input_block, input_port;  ///< where the command enters
  std::string amplifier, position_block, sensor;
};
/// What a plant type's factory (PlantType::build) builds from.
struct PlantBuild {
  const Scenario& scenario;                     ///< the plant's keys: the plant the controller faces
  bool amplifier_input = false;                 ///< stage_chain: a drive in volts at the amplifier input, no inner loop
  const InnerLoopDesign* inner_loop = nullptr;  ///< stage_chain: the inner loop as designed; nullptr: on this stage
};

/// inner_loop: the inner loop as designed (nullptr: designed on this stage,
/// design_inner_loop(s.plant.chain)).
StageChainLayout add_stage_chain_plant(const Scenario& s, Diagram& dg, bool amplifier_input = false,
                                       const InnerLoopDesign* inner_loop = nullptr);

/// The plant alone (no controller, no DAC), for analysis: where its command enters (m)
/// and where the measured position is read in continuous time (a stage_chain: the
/// sensor's analog output y_analog; otherwise the plant's y).
struct AnalysisPorts {
  std::string in_block, in_port, out_block, out_port;
};
AnalysisPorts add_plant_for_analysis(const Scenario& s, Diagram& dg);

/// The plant alone linearised at rest (core/linearize: all states 0 at t = 0, modes at
/// their initial values; input_typical 1e-6 m) from its command input (m) to the
/// measured position of add_plant_for_analysis. The diagram is a zero sine "cmd"
/// driving the plant; `output` is the position's SignalRef in it, and so in every
/// diagram built the same way (add the "cmd" sine, then add_plant_for_analysis).
struct PlantAtRest {
  AnalysisPorts ports;
  SignalRef output;
  LinearModel model;
};
PlantAtRest linearize_plant_at_rest(const Scenario& s);

/// The second-order design model fitted to the scenario's plant (design_model.fit:
/// plant): the plant linearised at rest from its command input (m) to what the
/// controller measures (the sensor's analog output for a stage_chain; the DAC's hold
/// and delay are sampling effects, left out as for the other plants), its response
/// on 60 log-spaced points over [fit_f_min, fit_f_max], its DC gain matched.
SecondOrderFit fit_design_model(const Scenario& s, const DesignModelSpec& m);

/// The sampled observer of an nsc/lq controller with state_source: observer: its
/// design model (as designed on, fitted where asked), period and options. Throws
/// ConfigIssue for a Kalman observer without measurement noise.
struct ObserverSetup {
  StateSpaceModel model;
  double ts = 0;  ///< s, 1 / sampling.rate
  StateObserverOptions options;
};
ObserverSetup observer_setup(const Scenario& s, const ControllerSpec& c);

/// Names and units of the design state x_e = x − x_r of an nsc/lq controller:
/// [position_error (m), velocity_error (m/s)] for a companion form; else the design
/// model's state_names/state_units (with "_error"); else the state_space plant's,
/// when the design model is that plant; else xe1..xen in unit "unknown".
void design_state_labels(const Scenario& s, const ControllerSpec& c, const nsc::DesignModel& m,
                         std::vector<std::string>& names, std::vector<std::string>& units);

}  // namespace pztsim::scenario
