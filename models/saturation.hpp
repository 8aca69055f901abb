#pragma once
/// \file
/// The actuator saturation of eq. (3), σ_p(u) = sgn(u) min(ū, |u|) (the OCR copy of
/// the paper lost the ū), as a hybrid block whose region is a discrete mode.
///
/// Mode m ∈ {−1 lower, 0 linear, +1 upper}; the output uses the mode, not a fresh
/// comparison, so it is smooth between events (a solver trial step past a kink sees
/// the linear extension, and the guard locates the kink):
///   y = u (m = 0),  y = ū (m = +1),  y = −ū (m = −1);  clipped = |m|.
///
/// Guards (both declared Rising; their sign depends on the mode so that "rising"
/// always means "leaving the current region", and a guard is never zero right after
/// its own event except exactly at the boundary):
///   upper_edge: m = +1: ū − u (u falls back through ū: leave to linear)
///               else:   u − ū (u rises through ū: enter upper)
///   lower_edge: m = −1: u + ū (u rises back through −ū: leave to linear)
///               else:   −u − ū (u falls through −ū: enter lower)
/// In the lower mode upper_edge = u − ū ≤ −2ū and in the upper mode lower_edge ≤ −2ū,
/// so the idle guard cannot fire.
///
/// Boundary convention (the regions are closed and the mode is sticky): linear holds
/// for −ū ≤ u ≤ ū, upper for u ≥ ū, lower for u ≤ −ū. refresh_modes() — run at t = 0
/// and after every discontinuity, e.g. an input that jumped at a clock tick — keeps the
/// current mode when u lies in its closed region and otherwise selects the region u is
/// strictly in. So the refresh that follows a located crossing never undoes the
/// switch, whatever the rounding of u at the located time. At u = ±ū both adjacent
/// modes give the same output.
///
/// Known limit (of root finding, not of this block): if u sits EXACTLY on ±ū at a
/// restart of the integrator and then leaves the current mode's region, the guard is
/// zero at the restart and CVODE takes its sign from a point just after it (it never
/// reports a root at the initial time), so that departure is not located. A
/// continuous input that starts exactly on the boundary is the only way to hit this.

#include <string>

#include "core/block.hpp"

namespace pztsim {

/// Block kind "saturation".
///   input:    "u" (unit)
///   outputs:  "y" (unit) = σ_p(u) through the mode; "clipped" (1) = 1 when m = ±1, else 0
///             (the runner integrates it to measure saturated time exactly)
///   discrete: "mode" (−1, 0, +1), initially 0 and re-selected at t = 0
///   guards:   "upper_edge", "lower_edge" as above
///   parameter u_bar (unit), > 0 (SimulationError otherwise)
class Saturation : public Block {
 public:
  Saturation(std::string name, double u_bar, const std::string& unit = "m");

  std::string kind() const override { return "saturation"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int) const override { return true; }
  /// σ_p(u) in the current mode: held while u is.
  bool outputs_held_between_events() const override { return true; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void guard_values(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const override;
  EventEffect on_guard(int guard, int direction, double t, MutVec x, MutVec d, const Inputs& u) const override;
  EventEffect refresh_modes(double t, ConstVec x, MutVec d, const Inputs& u) const override;

  double u_bar() const { return u_bar_; }

  /// The sticky region selection above: `current` if u is in its closed region,
  /// otherwise +1 for u > ū, −1 for u < −ū, else 0.
  static int select_mode(double u, double u_bar, int current);
  /// Guard values of the region convention above for mode m (shared with pid_aw).
  static double upper_edge(double u, double u_bar, int m) { return m == 1 ? u_bar - u : u - u_bar; }
  static double lower_edge(double u, double u_bar, int m) { return m == -1 ? u + u_bar : -u - u_bar; }
  /// σ through the mode: u, ū or −ū.
  static double through_mode(double u, double u_bar, int m) { return m == 0 ? u : m * u_bar; }

 private:
  double u_bar_;
};

}  // namespace pztsim
