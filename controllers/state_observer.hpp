#pragma once
/// \file
/// A sampled state observer: a state source for state-feedback controllers on a
/// measured position, built on a continuous design model such as (35)
/// (models/paper_plants.hpp, model35_matrices: x = [position m, velocity m/s],
/// input ũ in m). It plays the role of the sampled VelocityEstimator
/// (controllers/velocity_estimator.hpp) and has the same output layout.
///
/// Symbols (SI units)
///   A, B, C   continuous design model ẋ = A x + B u, y = C x   (n×n, n×1, 1×n; D = 0)
///   Ts   s    sample period (> 0); ticks t_k = k·Ts
///   y_k  m    measured position at tick k (input "y", e.g. the sensor's y_meas)
///   u_k  m    command applied to the plant over [t_k, t_{k+1}) (input "u", the DAC's
///             held output u_held), read at tick k
///   x̂_k       estimate after tick k, held over [t_k, t_{k+1}) (output "x")
///
/// ## Discretisation (exact for a piecewise-constant input: zero-order hold)
///   Ad = e^{A Ts},   Bd = ∫0^Ts e^{Aτ} dτ B,
/// both read off one matrix exponential of the augmented matrix
///   exp([A B; 0 0]·Ts) = [Ad Bd; 0 1]
/// (Eigen's Padé scaling-and-squaring, taken on a diagonal power-of-two balancing of
/// the augmented matrix, which is exact in floating point and undone afterwards).
///
/// ## Current estimator (Franklin, Powell & Workman), at tick k = 0, 1, 2, ...
///   predict:  x̄_k = Ad x̂_{k−1} + Bd u_{k−1}
///   correct:  x̂_k = x̄_k + M (y_k − C x̄_k)
///   store:    u_k ← input "u" at tick k (used at tick k + 1)
/// Start from rest: x̂_{−1} = 0 and u_{−1} = 0, so x̂_0 = M y_0.
/// With the plant equal to the model (x_k = Ad x_{k−1} + Bd u_{k−1}, y_k = C x_k) the
/// estimation error e_k = x_k − x̂_k obeys
///   e_k = Φ e_{k−1},   Φ = (I − M C) Ad,
/// whose eigenvalues are the observer poles.
///
/// ## Gain M (n×1): two designs (StateObserverOptions::design)
/// (a) Kalman (steady state). Noise model: the applied input carries a white
///     disturbance w_k ~ N(0, q), held over each sample interval like the DAC's
///     output, and the measurement white noise v_k ~ N(0, r), r = σ²:
///       x_{k+1} = Ad x_k + Bd (u_k + w_k),   y_k = C x_k + v_k,
///     so the discrete process-noise covariance is exactly Qd = q Bd Bdᵀ.
///     P (a-priori error covariance, n×n) is the stabilising solution of the
///     filter DARE
///       P = Ad P Adᵀ − Ad P Cᵀ (C P Cᵀ + r)⁻¹ C P Adᵀ + Qd
///     (solve_filter_dare, controllers/dare.hpp: SLICOT SB02OD, generalised Schur
///     method on the dual control problem (Adᵀ, Cᵀ)), and
///       M = P Cᵀ (C P Cᵀ + r)⁻¹,    P⁺ = (I − M C) P  (a-posteriori covariance of
///                                                    e_k = x_k − x̂_k).
///     q in m² (variance of the input disturbance per sample), r in m².
/// (b) Luenberger (pole placement). Continuous poles s_i are mapped to
///     z_i = exp(s_i Ts) and M places eig((I − M C) Ad) = {z_i} by Ackermann's
///     formula on the pair (Ad, C Ad):
///       M = φ(Ad) O⁻¹ [0 … 0 1]ᵀ,   O = [C Ad; C Ad²; …; C Adⁿ],
///       φ(z) = Π (z − z_i).
///     Supported pole sets:
///       - StateObserverOptions::poles empty and n = 2: s² + 2ζ_o ω_o s + ω_o² = 0,
///         s_{1,2} = −ζ_o ω_o ± ω_o √(ζ_o² − 1) (ω_o in rad/s, ζ_o > 0);
///       - poles empty and n = 1: s_1 = −ω_o;
///       - any n ≥ 1: StateObserverOptions::poles, n continuous poles (rad/s), each
///         finite with Re < 0, the set closed under complex conjugation.
///     Ackermann's formula is meant for small n (it is ill-conditioned for large n).
///
/// ## Validation
/// The constructor and design_state_observer throw SimulationError naming the block,
/// the parameter, its value and the rule: Ts > 0 and finite; q ≥ 0 and r > 0
/// (Kalman); ω_o > 0 and ζ_o > 0 (Luenberger); A n×n, B n×1, C 1×n, D zero or empty,
/// all finite; (Ad, C) observable (the observability matrix O above has full rank,
/// judged by σ_min/σ_max > kObservabilityTolerance of O formed in the coordinates
/// that balance Ad, x = T z with T diagonal);
/// the stabilising Riccati solution found; the resulting Φ Schur stable (spectral
/// radius < 1).
///
/// ## Block kind "state_observer", class StateObserver, sampled at Ts
///   inputs:  "y" (m) measured position;  "u" (m) applied (held) command
///   outputs: "x" (width n) x̂_k in the design model's state layout ([position m,
///            velocity m/s] for (35), as the NSC controller's state source);
///            "y_hat" (m) = C x̂_k
///   discrete states: "x_hat_1" … "x_hat_n" (x̂, in the model's state units), then
///            "u_prev" (m, the stored u_{k−1}); all initially 0
///   No continuous states. Outputs depend only on discrete states:
///   direct_feedthrough is false. on_tick reports a changed vector field when an
///   output changes.
///
/// ## Order at a common instant
/// The block reads inputs of blocks that tick at the same instant. Ticks run in the
/// diagram's evaluation order (core/simulator.hpp), which for these blocks (none has
/// direct feedthrough) is the order in which they were added. Add, with the SAME
/// sample period (pass e.g. sensor.ts(), so that all share one clock):
///   1. the sensor (so the observer reads the new sample y_k, not y_{k−1}) and
///   2. the DAC (so the observer reads u_k, the value held over [t_k, t_{k+1}), and
///      not the previous one), in either order,
///   3. the observer,
///   4. the sampled state-feedback controller that reads "x" (so it sees x̂_k).
/// (With StateObserverOptions::input_timing = AppliedBeforeTick, input "u" is the
/// command applied over the interval that ends at t_k, e.g. the held output of a
/// controller added after the observer and applied without delay; see there.)
/// Added before the sensor, the observer corrects with the previous sample; added
/// before the DAC, it stores each command one sample late; either way the error no
/// longer obeys e_k = Φ e_{k−1}. Input "u" may also be a continuous signal: it is
/// then read at t_k and assumed held, which is the ZOH assumption itself.
/// The model must describe everything between "u" and "y": a sensor transport delay
/// (SensorParams::delay_samples > 0) or a sensor bandwidth near the loop's is not
/// part of (35) and biases the estimate unless included in (A, B, C).

#include <complex>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "controllers/dare.hpp"
#include "core/block.hpp"
#include "models/state_space.hpp"

namespace pztsim {

/// Smallest accepted ratio σ_min/σ_max of the (balanced) observability matrix.
inline constexpr double kObservabilityTolerance = 1e-10;

enum class ObserverDesign { Kalman, Luenberger };

/// Gain design of the observer (see the file comment). Only the fields of the chosen
/// design are read and validated.
struct StateObserverOptions {
  ObserverDesign design = ObserverDesign::Kalman;
  // Kalman
  double q = 1e-16;            ///< m², variance of the held input disturbance w_k (≥ 0); default (10 nm)²
  double r = 4.7e-9 * 4.7e-9;  ///< m², measurement noise variance σ² (> 0); default the sensor's (4.7 nm)²
  // Luenberger
  double omega_o = 2.0 * std::numbers::pi * 1000.0;  ///< rad/s, natural frequency (> 0)
  double zeta_o = 0.7;                               ///< damping (> 0)
  /// Explicit continuous observer poles (rad/s); when non-empty they replace
  /// (ω_o, ζ_o) and must be n poles with Re < 0, closed under conjugation.
  std::vector<std::complex<double>> poles;
  /// What input "u" read at tick k is:
  ///   AppliedFromTick (default): the value applied over [t_k, t_{k+1}) (a DAC added
  ///     before the observer, or a command that the plant receives one sample after a
  ///     controller added after the observer computes it); stored for tick k + 1;
  ///   AppliedBeforeTick: the value applied over [t_{k−1}, t_k) (the held output of a
  ///     sampled controller added after the observer and applied without delay); used
  ///     at tick k itself.
  enum class InputTiming { AppliedFromTick, AppliedBeforeTick } input_timing = InputTiming::AppliedFromTick;
};

/// Ad, Bd of the zero-order-hold discretisation (file comment).
struct ZohDiscretisation {
  Eigen::MatrixXd Ad;  ///< n×n
  Eigen::MatrixXd Bd;  ///< n×m
};

/// Exact ZOH discretisation of (A, B) at period ts via exp([A B; 0 0]·ts).
/// Throws std::invalid_argument on shapes, non-finite entries or ts not > 0 (finite).
ZohDiscretisation zoh_discretise(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double ts);

/// z_i = exp(s_i ts) for the continuous poles of the Luenberger design, in the order
/// given (explicit poles) or s_{1,2} = −ζω ± ω√(ζ²−1) (n = 2; the + root first),
/// s_1 = −ω (n = 1). Throws SimulationError naming `who` and the parameter.
std::vector<std::complex<double>> observer_discrete_poles(int n, double ts, const StateObserverOptions& opt,
                                                          const std::string& who = "observer_discrete_poles");

/// Current-estimator gain M (n×1) placing eig((I − M C) Ad) at `z` (n values, closed
/// under conjugation) by Ackermann's formula on (Ad, C Ad). Throws SimulationError
/// (naming `who`) when (Ad, C) is not observable.
Eigen::MatrixXd current_estimator_gain(const Eigen::MatrixXd& Ad, const Eigen::MatrixXd& C,
                                       const std::vector<std::complex<double>>& z,
                                       const std::string& who = "current_estimator_gain");

/// Everything the observer runs on, for the block, tests and documentation: the
/// result of design_state_observer, taken by the block as it is.
struct StateObserverDesign {
  double ts = 0.0;               ///< s, the sample period designed for
  StateObserverOptions options;  ///< the options designed with (input_timing is the block's)
  Eigen::MatrixXd Ad, Bd, C;     ///< discrete model (n×n, n×1, 1×n)
  Eigen::MatrixXd M;             ///< n×1 current-estimator gain
  Eigen::MatrixXd Qd;            ///< q Bd Bdᵀ (Kalman), empty (Luenberger)
  Eigen::MatrixXd P;             ///< a-priori covariance (Kalman), empty (Luenberger)
  Eigen::MatrixXd P_post;        ///< a-posteriori (I − M C) P (Kalman), empty (Luenberger)
  Eigen::MatrixXd Phi;           ///< error dynamics (I − M C) Ad
  double dare_residual = 0.0;    ///< relative DARE residual (Kalman), 0 (Luenberger)
};

/// Validates the model and the options and designs the observer (the gain from the
/// model, the noise or pole options and the sample time). `who` starts every error
/// message (the block's model constructor uses "state observer block 'NAME'").
StateObserverDesign design_state_observer(const StateSpaceModel& model, double ts, const StateObserverOptions& opt,
                                          const std::string& who = "design_state_observer");

/// Block kind "state_observer"; see the file comment.
class StateObserver : public Block {
 public:
  /// Runs a designed observer. Throws SimulationError naming the block when the
  /// design's shapes do not fit (Ad n×n with n ≥ 1, Bd n×1, C 1×n, M n×1, all finite)
  /// or ts is not > 0 (finite).
  StateObserver(std::string name, StateObserverDesign design);
  /// Same as StateObserver(name, design_state_observer(model, ts, options,
  /// "state observer block 'NAME'")).
  StateObserver(const std::string& name, const StateSpaceModel& model, double ts,
                const StateObserverOptions& options = {});

  std::string kind() const override { return "state_observer"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int) const override { return false; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  EventEffect on_tick(std::int64_t k, double t, MutVec x, MutVec d, const Inputs& u) const override;

  double ts() const { return des_.ts; }  ///< s
  int order() const { return n_; }       ///< n
  const StateObserverOptions& options() const { return des_.options; }
  const StateObserverDesign& design() const { return des_; }
  const Eigen::MatrixXd& Ad() const { return des_.Ad; }
  const Eigen::MatrixXd& Bd() const { return des_.Bd; }
  const Eigen::MatrixXd& M() const { return des_.M; }
  /// A-priori covariance (Kalman design), empty for the Luenberger design.
  const Eigen::MatrixXd& P() const { return des_.P; }
  /// A-posteriori covariance (I − M C) P (Kalman design), empty for Luenberger.
  const Eigen::MatrixXd& P_post() const { return des_.P_post; }

 private:
  StateObserverDesign des_;
  int n_;
};

}  // namespace pztsim
