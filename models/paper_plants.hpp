#pragma once
/// \file
/// The two plants of Zheng & Fu (2011): the stage model (1) and the second-order
/// design model (35). Both are SI: positions in m, the input ũ in m (the paper's
/// actuator units: ū = 12.5 µm is the travel range), times in s.

#include <memory>
#include <string>

#include "core/block.hpp"
#include "models/state_space.hpp"

namespace pztsim {

/// τ0 and τ1 of eq. (1), s.
inline constexpr double kPaperTau0 = 8.0e-4;
inline constexpr double kPaperTau1 = 3.2e-5;
/// a1 (1/s²), a2 (1/s) and b̃ (1/s²) of eq. (35).
inline constexpr double kPaperA1 = -1.1109e6;
inline constexpr double kPaperA2 = -1.9227e3;
inline constexpr double kPaperBTilde = 1.1409e6;

/// Plant (1), P(s) = y/ũ = 1 / ((τ0 s + 1)² (τ1 s + 1)³), DC gain 1, as a cascade of
/// five first-order lags (each τ ẋ = input − x):
///   ũ → lag0a (τ0) → lag0b (τ0) → lag1a (τ1) → lag1b (τ1) → lag1c (τ1) = y.
/// State order [lag0a, lag0b, lag1a, lag1b, lag1c], all in m. Returns (A, B, C) and
/// D = 0 (1×1):
///   A = [−1/τ0 0 0 0 0; 1/τ0 −1/τ0 0 0 0; 0 1/τ1 −1/τ1 0 0; 0 0 1/τ1 −1/τ1 0;
///        0 0 0 1/τ1 −1/τ1],  B = [1/τ0 0 0 0 0]ᵀ,  C = [0 0 0 0 1].
/// Throws SimulationError unless τ0, τ1 are finite and > 0.
StateSpaceModel plant1_matrices(double tau0 = kPaperTau0, double tau1 = kPaperTau1);

/// Block kind "plant1": plant (1) as above.
///   input:   "u"    (m)  the saturated actuator input ũ = σ_p(·)
///   outputs: "y"    (m)  = lag1c
///            "ydot" (m/s) the exact derivative ẏ = (lag1b − y)/τ1 = C A x
///            "x"    (width 5, m) the state [lag0a, lag0b, lag1a, lag1b, lag1c]
///   states:  lag0a, lag0b, lag1a, lag1b, lag1c (m, typical `typical`, start at rest)
/// No direct feedthrough. Parameters tau0, tau1 (s).
class Plant1 : public Block {
 public:
  Plant1(std::string name, double tau0 = kPaperTau0, double tau1 = kPaperTau1, double typical = 1e-6);

  std::string kind() const override { return "plant1"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int) const override { return false; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const override;

  double tau0() const { return tau0_; }
  double tau1() const { return tau1_; }
  StateSpaceModel matrices() const { return plant1_matrices(tau0_, tau1_); }

 private:
  double tau0_, tau1_;
};

/// Plant (1) as a block named `name`.
std::shared_ptr<Plant1> make_plant1(std::string name, double tau0 = kPaperTau0, double tau1 = kPaperTau1);

/// Design model (35) in POSITIVE-gain form:
///   ẋ = [0 1; a1 a2] x + [0; b̃] ũ,   y = [1 0] x,   x = [position (m), velocity (m/s)],
///   P35(s) = b̃ / (s² − a2 s − a1),  DC gain b̃/(−a1) = 1.027 with the paper's values.
/// Sign convention: the paper prints (35) with −[0; b̃] (DC gain −1.027). Flipping the
/// sign of B̃ flips H of (4) and every NSC gain K_ρ and leaves the NSC closed loop
/// unchanged, but a PID with positive gains such as (53) is only stable on the
/// positive form, which is what plant (1) (DC gain +1) also has. So b̃ > 0 here.
/// Throws SimulationError unless b̃ > 0 and all are finite. a1 and a2 may have
/// any sign: a1 = a2 = 0 is a double integrator, a1 > 0 an unstable plant (Section
/// 3.1 assumes a Hurwitz A; the design takes its feedforward from the steady-state
/// equations instead, controllers/nsc_design.hpp).
StateSpaceModel model35_matrices(double a1 = kPaperA1, double a2 = kPaperA2, double b_tilde = kPaperBTilde);

/// Block kind "model35": (35) in positive-gain form as above.
///   input:   "u"    (m)   ũ
///   outputs: "y"    (m)   = x1
///            "ydot" (m/s) = x2
///            "x"    (width 2) = [position, velocity]
///   states:  position (m, typical position_typical), velocity (m/s, typical
///            velocity_typical), starting at rest
/// No direct feedthrough. Parameters a1 (1/s²), a2 (1/s), b_tilde (1/s²).
class Model35 : public Block {
 public:
  Model35(std::string name, double a1 = kPaperA1, double a2 = kPaperA2, double b_tilde = kPaperBTilde,
          double position_typical = 1e-6, double velocity_typical = 1e-2);

  std::string kind() const override { return "model35"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int) const override { return false; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const override;

  double a1() const { return a1_; }
  double a2() const { return a2_; }
  double b_tilde() const { return b_; }
  /// b̃ / (−a1).
  double dc_gain() const { return b_ / -a1_; }
  StateSpaceModel matrices() const { return model35_matrices(a1_, a2_, b_); }

 private:
  double a1_, a2_, b_;
};

}  // namespace pztsim
