#pragma once
/// \file
/// Linear model predictive control (`mpc`) on the design model, with |u| ≤ ū, an
/// optional rate bound and the DARE solution as terminal cost: a QP solved at every
/// sample by the dual active-set solver of controllers/box_qp.hpp.
///
/// ## Constructor API
///   MpcDesign design_mpc(const nsc::DesignModel& model, double u_bar, double y_r,
///                        const MpcSpec& spec);        // throws DesignError
///   MpcController(std::string name, MpcDesign design); // the sampled block
///   MpcLaw(MpcDesign design);                          // the law alone (tests, bench)
///
/// ## Model and target (SI units)
/// The design model ẋ = A x + B̃ u, y = C x (nsc::DesignModel, positive-gain form;
/// for (35) x = [position m, velocity m/s], u in m) is discretised by zero-order
/// hold at the sample period Ts (zoh_discretise, controllers/state_observer.hpp):
///   x_{k+1} = Ad x_k + Bd u_k,   Ad = e^{A Ts},  Bd = ∫0^Ts e^{Aτ} dτ B̃.
/// The step y_r sets the steady state from [A B̃; C 0]·[x_r; u_r] = [0; y_r], which is
/// also the discrete one (Ad x_r + Bd u_r = x_r under ZOH). Deviation variables
///   x̃ = x − x_r,   ũ = u − u_r.
///
/// ## Optimal control problem at sample k (state x̃_0 = x(t_k) − x_r)
///   minimise   V = Σ_{j=0}^{N−1} (x̃_jᵀ Q x̃_j + R ũ_j²) + x̃_Nᵀ P x̃_N
///   subject to x̃_{j+1} = Ad x̃_j + Bd ũ_j,
///              −ū − u_r ≤ ũ_j ≤ ū − u_r                 (|u_j| ≤ ū),
///              |ũ_j − ũ_{j−1}| ≤ δ = Δ Ts, j ≥ 1        (rate bound, optional),
///              |u_r + ũ_0 − u_{−1}| ≤ δ                 (u_{−1}: the input applied
///                                                       over the last sample),
/// with P the stabilising DARE solution of (Ad, Bd, Q, R) (solve_dare,
/// controllers/dare.hpp) and K = (R + Bdᵀ P Bd)⁻¹ Bdᵀ P Ad its gain. The cost is in m²
/// (Q in m² per state unit squared, R dimensionless: ũ is in m).
///
/// ## Condensed QP (decision variables ũ = [ũ_0 … ũ_{N−1}])
///   [x̃_1; …; x̃_N] = Φ x̃_0 + Γ ũ,   Φ = [Ad; …; Ad^N],  Γ_{ij} = Ad^{i−j} Bd (j ≤ i),
///   V = ũᵀ H ũ + 2 ũᵀ F x̃_0 + x̃_0ᵀ W x̃_0,
///   H = Γᵀ Q̄ Γ + R I,  F = Γᵀ Q̄ Φ,  W = Q + Φᵀ Q̄ Φ,  Q̄ = blkdiag(Q, …, Q, P),
/// so the QP is min ½ ũᵀ H ũ + (F x̃_0)ᵀ ũ: H (N×N) is fixed at design time and
/// factorised once; only the linear term depends on x̃_0, and only the bounds of
/// ũ_0 on u_{−1} (the rate bound at j = 0 is folded into the box of ũ_0:
/// max(−ū, u_{−1} − δ) − u_r ≤ ũ_0 ≤ min(ū, u_{−1} + δ) − u_r). The rate bounds for
/// j ≥ 1 are N − 1 two-sided rows. The QP is solved in z = ũ/ū with the Hessian
/// scaled to unit largest diagonal entry (the scaling changes nothing but the
/// rounding).
///
/// ## Equivalence with unconstrained LQ
/// Since P solves the DARE, x̃_Nᵀ P x̃_N is the exact infinite-horizon cost-to-go of
/// the LQ law, and dynamic programming gives, when no bound is active at the
/// optimum, ũ_j = −K (Ad − Bd K)^j x̃_0 for all j; the applied move is ũ_0 = −K x̃_0,
/// the discrete LQ law, for every horizon N ≥ 1.
///
/// ## Warm start (MpcSpec::warm_start)
/// The active set of the last sample is kept per move as a code c_j = b_j + 3 ρ_j
/// (b_j: −1 lower / +1 upper bound of ũ_j active, ρ_j: the same for the rate row
/// of ũ_j − ũ_{j−1}, 0 inactive). `shifted` (default) starts from the set moved one
/// sample ahead (move j takes the codes of move j + 1, the last repeats; move 0
/// takes b_1, or ρ_1 when b_1 = 0, since the row of ũ_1 − ũ_0 becomes the rate
/// bound of the new ũ_0), `previous` from the set as it was, `none` from the
/// unconstrained minimiser. The solution does not depend on it, only the number of
/// QP steps.
///
/// ## Defaults
///   Ts = 50 µs (the paper's 20 kHz DSP), N = 20,
///   Q = Σ_{i=0}^{n−1} ω_q^{−2i} (C Aⁱ)ᵀ (C Aⁱ), ω_q = 2π·300 rad/s: the output and
///       its first n − 1 derivatives, each in m after scaling by ω_q^{−i}
///       (positive definite iff (A, C) is observable); for the companion model
///       (35) Q = diag(1, ω_q⁻²) (entries dimensionless and in s²),
///   R = 1e-2 (an input deviation 10 times the position error costs as much); on
///       (35) at 20 kHz the unconstrained loop Ad − Bd K then has its poles at
///       s = −1.96e3 and −5.83e3 rad/s (real; 312 Hz and 927 Hz), near the
///       bandwidth of the paper's level-0 LQ design (ω = 2π·300 rad/s),
///   no rate bound, u_{−1} = 0 before the first sample, warm start `shifted`.
///
/// ## Block kind "mpc", class MpcController, sampled at Ts
///   input:   "x" (n)  the design-model state (from the plant, or an observer)
///   outputs: "u" (m)  u = u_r + ũ_0, held by zero-order hold over [t_k, t_{k+1});
///            "clipped" (1) 1 when the first move is at a bound (|u| = ū or the
///            rate bound), else 0
///   discrete states: "held_u" (m), "held_clipped", "qp_status" (MpcSolveStatus:
///            0 optimal, 1 iteration limit, 2 infeasible, 3 non-finite state),
///            "qp_iterations" (QP steps at the last sample), "qp_active" (size of
///            the active set), "fallback_count" (samples whose QP did not solve),
///            "active_0" … "active_{N−1}" (the warm-start codes c_j above)
///   No continuous states; direct_feedthrough is false: the QP is solved from "x"
///   read at the tick t_k = k Ts, and the output changes only at ticks.
///   The tick never throws: when the QP stops at its iteration limit the first
///   move of the last iterate is clipped into its bounds and applied; when it is
///   infeasible (only possible when u_{−1} lies more than δ outside ±ū), or "x" is
///   not finite, u moves from u_{−1} by at most δ towards [−ū, ū]; each such sample
///   counts in fallback_count.
///   Add the block after whatever it reads "x" from in the same tick (a sampled
///   observer, see controllers/state_observer.hpp), with the same sample period.
///   The per-sample solve time is measured by bench/bench_mpc.cpp.
///
/// Sources: J. B. Rawlings, D. Q. Mayne, M. M. Diehl, Model Predictive Control:
/// Theory, Computation, and Design, 2nd ed. (Nob Hill, 2017), ch. 1–2 (condensed
/// QP, terminal cost from the DARE); D. Goldfarb, A. Idnani, Math. Prog. 27 (1983)
/// 1–33 (the QP method).

#include <cstdint>
#include <mutex>
#include <numbers>
#include <optional>
#include <span>
#include <string>

#include <Eigen/Dense>

#include "controllers/box_qp.hpp"
#include "controllers/nsc_design.hpp"
#include "core/block.hpp"

namespace pztsim {

/// The largest horizon accepted (the dense QP is meant for N ≲ 50).
inline constexpr int kMpcMaxHorizon = 200;

enum class MpcWarmStart { None, Previous, Shifted };

struct MpcSpec {
  double sample_period = 1.0 / 20e3;  ///< Ts, s (> 0, finite)
  int horizon = 20;                   ///< N, samples (1 … kMpcMaxHorizon)
  /// Q, n×n symmetric positive definite (m² per state unit squared); default from
  /// q_bandwidth (file comment).
  std::optional<Eigen::MatrixXd> Q;
  double q_bandwidth = 2.0 * std::numbers::pi * 300.0;  ///< ω_q, rad/s (> 0), of the default Q
  double r = 1e-2;                                      ///< R (> 0), weight of ũ² (dimensionless)
  /// Δ, m/s (> 0, finite): |u_k − u_{k−1}| ≤ Δ Ts; none when empty.
  std::optional<double> rate_bound;
  double u_initial = 0.0;  ///< m, u_{−1} before the first sample (|u_initial| ≤ ū)
  /// QP step limit per sample (≥ 0); 0 = BoxQp's default 5 (N + m) + 10, m = N − 1 rate
  /// rows or 0.
  int max_qp_iterations = 0;
  MpcWarmStart warm_start = MpcWarmStart::Shifted;
};

/// Everything the law runs on (file comment for the symbols).
struct MpcDesign {
  MpcSpec spec;
  nsc::DesignModel model;
  double ts = 0.0;         ///< s
  int N = 0;               ///< horizon, samples
  double u_bar = 0.0;      ///< m
  double y_r = 0.0;        ///< m, the step
  Eigen::VectorXd x_r;     ///< steady state (n)
  double u_r = 0.0;        ///< m, steady input
  Eigen::MatrixXd Ad, Bd;  ///< ZOH model (n×n, n×1)
  Eigen::MatrixXd Q;       ///< n×n
  double R = 0.0;
  Eigen::MatrixXd P;     ///< DARE solution (terminal weight), n×n
  Eigen::RowVectorXd K;  ///< DARE gain, ũ = −K x̃ (1×n, m per state unit)
  double dare_residual = 0.0;
  Eigen::MatrixXd H;              ///< N×N condensed Hessian (cost ũᵀHũ + 2ũᵀF x̃_0 + x̃_0ᵀW x̃_0)
  Eigen::MatrixXd F;              ///< N×n
  Eigen::MatrixXd W;              ///< n×n
  double u_lo = 0.0, u_hi = 0.0;  ///< m, bounds of ũ_j: −ū − u_r, ū − u_r
  double du_max = 0.0;            ///< m per sample, δ = Δ Ts (+∞ without a rate bound)
  // The QP as solved, in z = ũ / ū with its Hessian scaled by 1 / cost_scale.
  double cost_scale = 1.0;  ///< largest diagonal entry of ū² H
  Eigen::MatrixXd Hz;       ///< ū² H / cost_scale
  Eigen::MatrixXd Fz;       ///< ū F / cost_scale (g_z = Fz x̃_0)
  Eigen::MatrixXd Gz;       ///< (N−1)×N rate rows z_j − z_{j−1} (0×N without a rate bound)
};

/// Validates the inputs and builds the design. Throws pztsim::DesignError naming
/// the parameter (DesignError::parameter(): "design_model", "u_bar", "step",
/// "sample_period", "horizon", "Q", "q_bandwidth", "r", "rate_bound", "u_initial",
/// "max_qp_iterations") as "design_mpc: parameter KEY = VALUE violates RULE" or a
/// sentence for shapes and the steady state, and pztsim::NumericalError when the
/// DARE fails ((Ad, Bd) not stabilisable).
MpcDesign design_mpc(const nsc::DesignModel& model, double u_bar, double y_r, const MpcSpec& spec);

/// Outcome of one sample, as the block's discrete state "qp_status" records it.
enum class MpcSolveStatus { Optimal = 0, IterationLimit = 1, Infeasible = 2, NonFiniteState = 3 };

/// One sample of the law.
struct MpcStep {
  double u = 0.0;        ///< m, the input to apply over [t_k, t_{k+1})
  bool clipped = false;  ///< the first move is at a bound
  MpcSolveStatus status = MpcSolveStatus::Optimal;
  int iterations = 0;     ///< QP steps
  int active_count = 0;   ///< size of the QP's active set
  bool fallback = false;  ///< u is not the QP's optimum (status not Optimal)
};

/// The law without the simulator: solves the QP of a sample. Preallocates at
/// construction; solve() allocates nothing. Not for concurrent use.
class MpcLaw {
 public:
  explicit MpcLaw(MpcDesign design);

  /// x: the state x(t_k) (n, the model's units); u_prev: u_{−1}, m; codes: the
  /// warm-start codes of the last sample (N entries, file comment), replaced by
  /// this sample's, or empty (no warm start, nothing recorded). Never throws.
  MpcStep solve(std::span<const double> x, double u_prev, std::span<double> codes);

  const MpcDesign& design() const { return des_; }
  /// The last QP result (in z = ũ / ū).
  const BoxQpResult& qp_result() const { return res_; }
  /// ũ_0 … ũ_{N−1} of the last solve, m (allocates).
  Eigen::VectorXd predicted_inputs() const { return des_.u_bar * res_.z; }

 private:
  MpcDesign des_;
  BoxQp qp_;
  BoxQpResult res_;
  BoxQpActiveSet warm_;
  BoxQpOptions opt_;
  Eigen::VectorXd g_, lo_, hi_, lo_g_, hi_g_, xe_;
};

class MpcController : public Block {
 public:
  /// Runs a design (design_mpc). Throws SimulationError naming the block when the
  /// design's shapes do not fit.
  MpcController(std::string name, MpcDesign design);

  std::string kind() const override { return "mpc"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int) const override { return false; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  EventEffect on_tick(std::int64_t k, double t, MutVec x, MutVec d, const Inputs& u) const override;

  const MpcDesign& design() const { return law_.design(); }
  int order() const { return n_; }

  /// Indices of the discrete states; the warm-start codes follow from kFirstCode.
  enum Discrete { kHeldU = 0, kHeldClipped, kStatus, kIterations, kActive, kFallbackCount, kFirstCode };

 private:
  int n_;
  // The QP workspace: scratch only (the state that matters, the held input and the
  // warm-start codes, lives in the discrete states), guarded so that two runs
  // sharing the block cannot interleave in it.
  mutable std::mutex mutex_;
  mutable MpcLaw law_;
};

}  // namespace pztsim
