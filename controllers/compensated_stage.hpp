#pragma once
/// \file
/// The precompensated stage: the physical chain of models/stage_chain.hpp with its
/// analog inner loop closed, i.e. the plant that the paper's model (1) summarises.
///
///   r [m] → precompensator ─ u [V] → amplifier → bouc_wen_pzt → [creep] → flexure ─ y [m]
///              ↑  ↑  ↑                  │ limited, limit_dir                       │
///              │  └──┴──────────────────┘                                          ↓
///              └──────────── y_analog [m] ─────────────────────────────────── sensor ─ y_meas [m] (ADC)
///
/// The inner loop is analog (continuous): it feeds back the sensor's band-limited
/// analog output y_analog, as an analog servo module does, while the DSP's outer loop
/// reads the sampled, quantised and noisy y_meas. So the inner loop adds no sample
/// hold and no computation delay (a 20 kHz digital inner loop would: ZOH plus one
/// sample is 75 µs, 27° at 1 kHz, which (1) has no room for), and the measurement
/// noise, which the ADC adds when it samples, does not enter it. The sensor's analog
/// noise and drift (models/sensor_noise.hpp, StageChainParams::sensor_noise; off by
/// default) do: they are added before the sensor's filter, so y_analog carries them.
/// Anti-windup of the precompensator's integrator:
///   - at a RANGE limit, the clamp (conditional integration) on the amplifier's
///     "at_range", with the direction from "limit_dir";
///   - at the SLEW limit, tracking (back-calculation) on the amplifier's
///     "slew_excess": İ = e − x_s/(K T_t) (controllers/precompensator.hpp).
/// Not the clamp at the slew limit: holding the integrator lowers u̇, so the drive
/// e = G u − v falls back below the threshold s at once; released, the integrator
/// raises the drive through s again. The two vector fields point at each other
/// across e = s (a Filippov sliding mode), which the located events resolve as one
/// switch every ~0.5 µs: 2954 slew events in one 10 ms run of the NSC's 10 µm step in
/// scenarios/examples/slew_limited.yaml, against 54 located events in all with
/// tracking. x_s is 0 at the threshold, so the vector field stays continuous there
/// (v̇ = e/τ = S on both sides) and a slew is entered and left once. With no
/// anti-windup at the slew limit the same step overshoots by 47 %.
///
/// With open_loop = true the precompensator is left out and the input port is the
/// amplifier's input "u" (V): the open-loop chain, e.g. for hysteresis loops.
/// Options of the inner loop:
///   - irc: an integral resonant controller (controllers/irc.hpp, block PREFIX + "irc")
///     damps the flexure between the precompensator and the amplifier, fed back from
///     y_analog: pre.u → irc.u_r, irc.u → amplifier; the notch is then usually
///     disabled (precompensator.notch = false) and k̂_p must include the IRC's DC
///     factor D_f/(D_f − 1).
///   - inverse_bouc_wen: the hysteresis compensator (controllers/hysteresis_compensator.hpp,
///     block PREFIX + "hc") in front of the amplifier, driven by the amplifier's v
///     and v̇; the PZT then has the linear gain d per volt, so k̂_p = g·d.
///   - inverse_prandtl_ishlinskii: the inverse-PI feedforward
///     (controllers/prandtl_ishlinskii_compensator.hpp, block PREFIX + "pic") in the
///     same place and with the same inputs, for a PI model of the PZT; likewise
///     k̂_p = g·d. At most one of the two feedforwards.
/// With inner_loop = false (and open_loop = false) a static gain block PREFIX + "pre"
/// (kind "command_gain") turns the position command into the amplifier input by the
/// nominal gain, u = r / k̂_p (V), with no feedback: an uncompensated stage that
/// still takes its command in metres.

#include <string>

#include "controllers/hysteresis_compensator.hpp"
#include "controllers/irc.hpp"
#include "controllers/prandtl_ishlinskii_compensator.hpp"
#include "controllers/precompensator.hpp"
#include "core/diagram.hpp"
#include "models/stage_chain.hpp"

namespace pztsim {

struct CompensatedStageParams {
  StageChainParams chain;
  PrecompensatorParams precompensator;
  bool open_loop = false;  ///< true: no inner loop, the command drives the amplifier input
  bool inner_loop = true;  ///< false: u = r / k̂_p (precompensator.k_p_hat), no feedback
  bool irc = false;        ///< add the IRC damping loop (irc_params)
  IrcParams irc_params;
  bool inverse_bouc_wen = false;  ///< add the inverse-Bouc-Wen feedforward (hysteresis)
  HysteresisCompensatorParams hysteresis;
  bool inverse_prandtl_ishlinskii = false;  ///< add the inverse-PI feedforward (pi_compensator)
  PrandtlIshlinskiiCompensatorParams pi_compensator;
};

/// Where the compensated stage is fed and read.
struct CompensatedStagePorts {
  std::string input_block, input_port;  ///< the command: precompensator "r" (m), or amplifier "u" (V)
  std::string precompensator;           ///< empty in open loop
  std::string irc, hysteresis;          ///< the option blocks, empty when absent
  StageChainPorts chain;                ///< amplifier, position (true y), sensor (y_meas, y_analog)
};

/// Adds the blocks (names PREFIX + "pre" and those of add_stage_chain) and the
/// internal connections; the caller connects the command to (input_block, input_port).
CompensatedStagePorts add_compensated_stage(Diagram& dg, const CompensatedStageParams& p,
                                            const std::string& prefix = "");

}  // namespace pztsim
