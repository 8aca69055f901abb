#pragma once
/// \file
/// A linear time-invariant block in state-space form, MIMO through port widths.
///
///   ẋ = A x + B u,   y = C x + D u,
///
/// with x ∈ ℝⁿ, u ∈ ℝᵐ (input port "u", width m), y ∈ ℝᵖ (output port "y", width p).
/// A second output port "x" (width n) carries the full state, in declaration order,
/// for state feedback. The block has direct feedthrough from "u" only when D has a
/// nonzero entry, so a strictly proper plant breaks algebraic loops.
///
/// Units: the caller names them. The default suits a plant whose states are
/// positions: every state in m with typical magnitude 1e-6 (so atol = atol_scale ×
/// 1e-6 m), input and output in m. A state whose magnitude differs (a velocity, a
/// canonical-form state) must be given its own typical magnitude, or the solver's
/// absolute tolerance is meaningless for it.

#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "core/block.hpp"

namespace pztsim {

/// The four matrices of ẋ = A x + B u, y = C x + D u.
struct StateSpaceModel {
  Eigen::MatrixXd A, B, C, D;

  int num_states() const { return static_cast<int>(A.rows()); }
  int num_inputs() const { return static_cast<int>(B.cols()); }
  int num_outputs() const { return static_cast<int>(C.rows()); }

  /// Checks that A is n×n, B n×m, C p×n, D p×m with m, p ≥ 1 and every entry finite.
  /// Throws SimulationError naming `who` and the shapes found.
  void validate(const std::string& who) const;

  /// G(s) = C (sI − A)⁻¹ B + D, a p×m complex matrix (dense LU of sI − A).
  Eigen::MatrixXcd frequency_response(std::complex<double> s) const;
};

/// x1..xn, all with `unit` and `typical` magnitude, initial value 0.
std::vector<StateDecl> numbered_states(int n, const std::string& unit = "m", double typical = 1e-6);

struct StateSpaceOptions {
  /// One declaration per state (name, unit, typical magnitude, initial value).
  /// Empty: numbered_states(n) — x1..xn in m, typical 1e-6, starting at rest.
  std::vector<StateDecl> states;
  std::string input_unit = "m";
  std::string output_unit = "m";
};

/// Block kind "state_space".
///   inputs:  "u" (width m, input_unit)
///   outputs: "y" (width p, output_unit) = C x + D u;  "x" (width n) = x
///   states:  options.states, in order (x1..xn by default)
/// The constructor validates the shapes (SimulationError naming the block and the
/// shapes) and that options.states, when given, has n entries. D may be passed as an
/// empty (0×0) matrix for D = 0.
class StateSpace : public Block {
 public:
  StateSpace(std::string name, StateSpaceModel model, StateSpaceOptions options = {});
  StateSpace(std::string name, Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::MatrixXd C, Eigen::MatrixXd D,
             StateSpaceOptions options = {});

  std::string kind() const override { return "state_space"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int port) const override;
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const override;

  const StateSpaceModel& model() const { return m_; }

 private:
  StateSpaceModel m_;
  bool feedthrough_ = false;
};

}  // namespace pztsim
