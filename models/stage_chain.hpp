#pragma once
/// \file
/// The physical PZT stage chain as one call that adds its blocks to a diagram:
///
///   u [V] → amplifier ─ v, v̇ → bouc_wen_pzt ─ x_p → [creep] → flexure ─ y [m] → sensor ─ y_meas [m]
///
/// With `pi` set, the PZT block is a prandtl_ishlinskii_pzt (models/prandtl_ishlinskii.hpp)
/// instead, with the same name and ports ("v", "vdot" in; "x", "h" out). The PZT block
/// takes V̇ from the amplifier's state equation (never from a
/// numerical derivative). Creep, when present, acts on the hysteretic stroke x_p (a
/// linear operator on the PZT's output, before the mechanics). Block names are
/// PREFIX + "amp", "pzt", "creep", "flexure", "sensor". The inner loop and the DSP
/// are added around this chain by the caller.
///
/// Operating point (docs/models.md, "Operating point"). The stage rests at the
/// amplifier's offset V_rest = amplifier.offset with the hysteretic state h0, so its
/// rest stroke is x_rest = d V_rest − h0; for the PI model it is its stroke at rest,
///   x_rest = d (w0 V_rest + Σ w_i z_i,rest),  z_rest = initial_play_state(pi)
/// (pi.v0 = V_rest, pi.z0 the play outputs that the history before t = 0 left, so
/// that z_rest is the play state at rest; h0 is then unused). Everything after the PZT is linear and
/// starts from rest, so it is fed the stroke relative to rest, x_p − x_rest (block
/// PREFIX + "rest", added when x_rest ≠ 0): the position y and the sensor's outputs
/// are relative to rest, while v and h stay absolute. The amplifier starts at
/// amplifier.v0, which is V_rest for a stage at rest.

#include <optional>
#include <string>

#include "core/diagram.hpp"
#include "models/amplifier.hpp"
#include "models/bouc_wen.hpp"
#include "models/creep.hpp"
#include "models/flexure.hpp"
#include "models/prandtl_ishlinskii.hpp"
#include "models/sensor.hpp"
#include "models/sensor_noise.hpp"

namespace pztsim {

struct StageChainParams {
  AmplifierParams amplifier;
  BoucWenParams pzt;
  std::optional<CreepParams> creep;  ///< none by default
  FlexureParams flexure;
  SensorParams sensor;
  double h0 = 0.0;  ///< m: the PZT's hysteretic state at t = 0 and at rest (|h0| ≤ h_bound)
  /// The Prandtl–Ishlinskii PZT in place of the Bouc-Wen one (pzt and h0 then unused);
  /// its v0 must be amplifier.offset for a stage at rest.
  std::optional<PrandtlIshlinskiiParams> pi;
  /// The sensor's analog noise and drift (block PREFIX + "sensor_noise" feeding the
  /// sensor's input "n", models/sensor_noise.hpp); none by default.
  std::optional<SensorNoiseParams> sensor_noise;

  /// x_rest (m): the stroke at rest, d V_rest − h0, or the PI's (above).
  double rest_stroke() const;
};

/// Where the chain is fed and read: connect the command to (input_block, "u").
struct StageChainPorts {
  std::string input_block;     ///< the amplifier; its input port is "u" (V)
  std::string amplifier;       ///< outputs "v" (V), "vdot" (V/s), "limited"
  std::string position_block;  ///< the flexure; output "y" (m), the true position
  std::string sensor;          ///< output "y_meas" (m)
};

StageChainPorts add_stage_chain(Diagram& dg, const StageChainParams& p, const std::string& prefix = "");

}  // namespace pztsim
