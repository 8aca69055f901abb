#pragma once
/// \file
/// The stage flexure: a modal sum of lightly damped second-order modes between the
/// PZT stroke x and the stage position y,
///
///   G(s) = Y(s)/X(s) = Σ_i g_i ω_i² / (s² + 2ζ_i ω_i s + ω_i²),   ω_i = 2π f_i,
///
/// with DC gain Σ_i g_i. Defaults (docs/models.md, "Flexure
/// mechanics", both assumed): mode 1 at 2.5 kHz, ζ = 0.02, g = 0.97; mode 2 at 8 kHz,
/// ζ = 0.02, g = 0.03 (DC gain 1).
///
/// Realisation, mode by mode (block-diagonal A): state q_i (m) and v_i = q̇_i (m/s),
///   q̇_i = v_i,   v̇_i = −ω_i² q_i − 2ζ_i ω_i v_i + g_i ω_i² x,
///   y = Σ_i q_i,  ẏ = Σ_i v_i (exact: no direct feedthrough, so ẏ is a state sum).
/// For a single mode the peak of |G(jω)| lies at f·√(1 − 2ζ²) with height
/// g / (2ζ √(1 − ζ²)) (for ζ < 1/√2); with several modes the others shift it slightly.

#include <string>
#include <vector>

#include "core/block.hpp"
#include "models/state_space.hpp"

namespace pztsim {

struct FlexureMode {
  double frequency_hz = 2500.0;  ///< f_i, Hz (> 0): undamped natural frequency
  double damping = 0.02;         ///< ζ_i (> 0)
  double gain = 0.97;            ///< g_i (finite): the mode's share of the DC gain
};

struct FlexureParams {
  std::vector<FlexureMode> modes{{2500.0, 0.02, 0.97}, {8000.0, 0.02, 0.03}};
  /// Typical displacement of every mode, m; a mode's velocity has typical · ω_i.
  double typical = 1e-6;
};

/// Checks the parameters: at least one mode; per mode f > 0, ζ > 0, g finite (all
/// finite); typical > 0. Throws SimulationError
/// "WHO: mode I: parameter KEY = VALUE UNIT violates RULE" (core/checks.hpp).
void validate_flexure(const FlexureParams& p, const std::string& who);

/// (A, B, C, D) of the realisation above, state order [q1, v1, q2, v2, ...], one input
/// (x), one output (y), D = 0. Validates first (SimulationError, who = "flexure").
StateSpaceModel flexure_model(const FlexureParams& p = {});

/// Block kind "flexure".
///   input:   "x"    (m)    the PZT stroke
///   outputs: "y"    (m)    stage position Σ q_i
///            "ydot" (m/s)  stage velocity Σ v_i
///   states:  q1, v1, q2, v2, ... (m with typical `typical`, m/s with typical·ω_i),
///            starting at rest
/// No direct feedthrough. Parameters mode<i>.f (Hz), mode<i>.zeta, mode<i>.g.
class Flexure : public Block {
 public:
  explicit Flexure(std::string name, FlexureParams params = {});

  std::string kind() const override { return "flexure"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int) const override { return false; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const override;

  const FlexureParams& params() const { return p_; }
  /// Σ g_i.
  double dc_gain() const;
  StateSpaceModel model() const { return flexure_model(p_); }

 private:
  FlexureParams p_;
  std::vector<double> w_;  ///< ω_i, rad/s
};

}  // namespace pztsim
