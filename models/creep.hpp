#pragma once
/// \file
/// Linear PZT creep as a sum of Kelvin–Voigt elements in series with the elastic
/// compliance (normalised to 1):
///
///   Y(s)/X(s) = 1 + Σ_k w_k / (τ_k s + 1)     (compliance 1/k0 + Σ_k 1/(c_k s + k_k),
///                                             w_k = k0/k_k, τ_k = c_k/k_k),
///   realised as  τ_k ż_k = w_k x − z_k,   y = x + Σ_k z_k.
///
/// The unit step response is 1 + Σ_k w_k (1 − e^{−t/τ_k}); the DC gain 1 + Σ_k w_k.
///
/// log_law_elements() fits the logarithmic creep law (docs/models.md, "creep")
/// y/x ≈ 1 + γ log10(t / t_min) on [t_min, t_max]. Derivation: a continuum
/// of elements with weight density γ per decade of τ over [τ_a, ∞) has the step
/// response (γ/ln10)·Ein(t/τ_a), Ein(u) = ∫₀ᵘ (1 − e^{−v})/v dv = ln u + γ_E + E1(u),
/// so for t ≫ τ_a it is exactly γ log10(t e^{γ_E}/τ_a): the slope is γ per decade and
/// the law is met with τ_a = t_min·e^{γ_E} ≈ 1.781 t_min (γ_E Euler's constant). The
/// continuum is discretised by the trapezoid rule in log10 τ on [τ_a, τ_b], τ_b =
/// 3 t_max, with K = ⌈per_decade · log10(τ_b/τ_a)⌉ intervals of h = log10(τ_b/τ_a)/K
/// decades: K + 1 elements τ_k = τ_a·10^{k h}, weight γ h (γ h/2 at both ends). The
/// missing tail τ > τ_b adds (γ/ln10)·Ein(t/τ_b) ≈ (γ/ln10)·t/τ_b for t ≲ τ_b, which is
/// what one element at τ_b of weight γ/ln10 adds, so the last weight is γ h/2 + γ/ln10.
///
/// Accuracy (γ = 0.015, 0.1–100 s, per_decade 2: 8 elements): the slope is within
/// 0.0119–0.0150 per decade at 0.3–30 s and the response within 1e-3 of the law on
/// [3 t_min, t_max]. At t = t_min itself the response is 0.0034 above the law (1 + 0).
/// That end error cannot be removed: a sum of Kelvin–Voigt steps F(t) is concave with
/// F(0) = 0, so F(3 t_min) ≤ 3 F(t_min), while the law needs F(3 t_min) − F(t_min) =
/// 0.477 γ; any positive fit is off by ≥ 0.477γ/4 ≈ 0.0018 at t_min or 3 t_min.

#include <string>
#include <vector>

#include "core/block.hpp"
#include "models/state_space.hpp"

namespace pztsim {

struct CreepElement {
  double tau = 1.0;     ///< τ_k = c_k/k_k, s (> 0)
  double weight = 0.0;  ///< w_k = k0/k_k (≥ 0): the element's share of the creep
};

/// Elements for y/x ≈ 1 + γ log10(t/t_min) on [t_min, t_max] (derivation above).
/// Requires γ ≥ 0 finite, 0 < t_min < t_max finite, per_decade ≥ 1; throws
/// SimulationError naming the argument otherwise. Time constants ascending.
std::vector<CreepElement> log_law_elements(double gamma_per_decade, double t_min, double t_max, int per_decade);

struct CreepParams {
  /// Default: 1.5 % per decade from 0.1 s to 100 s, two elements per decade.
  std::vector<CreepElement> elements = log_law_elements(0.015, 0.1, 100.0, 2);
  /// Typical magnitude of the input, m; element k's state has typical · max(w_k, 1e-6).
  double typical = 1e-6;
};

/// Checks every element: τ > 0 and w ≥ 0, finite; typical > 0. No element is allowed
/// (the block is then y = x). Throws SimulationError
/// "WHO: element K: parameter KEY = VALUE UNIT violates RULE" (core/checks.hpp).
void validate_creep(const CreepParams& p, const std::string& who);

/// (A, B, C, D): A = diag(−1/τ_k), B = [w_k/τ_k], C = [1 … 1], D = [1]; states z_k.
/// Validates first (SimulationError, who = "creep").
StateSpaceModel creep_model(const CreepParams& p = {});

/// Block kind "creep".
///   input:   "x" (m)  the (hysteresis-free) PZT stroke
///   output:  "y" (m)  x + Σ z_k, the stroke with creep
///   states:  z1, z2, ... (m), starting at rest
/// Direct feedthrough from "x". Parameters element<k>.tau (s), element<k>.w.
class Creep : public Block {
 public:
  explicit Creep(std::string name, CreepParams params = {});

  std::string kind() const override { return "creep"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int) const override { return true; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const override;

  const CreepParams& params() const { return p_; }
  /// 1 + Σ w_k.
  double dc_gain() const;
  StateSpaceModel model() const { return creep_model(p_); }

 private:
  CreepParams p_;
};

}  // namespace pztsim
