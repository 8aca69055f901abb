#include "models/state_space.hpp"

#include <cmath>

#include "core/error.hpp"

namespace pztsim {

namespace {

std::string shape(const Eigen::MatrixXd& m) { return std::to_string(m.rows()) + "x" + std::to_string(m.cols()); }

std::string shapes(const StateSpaceModel& m) {
  return "A " + shape(m.A) + ", B " + shape(m.B) + ", C " + shape(m.C) + ", D " + shape(m.D);
}

bool all_finite(const Eigen::MatrixXd& m) { return m.size() == 0 || m.allFinite(); }

}  // namespace

void StateSpaceModel::validate(const std::string& who) const {
  const auto fail = [&](const std::string& why) {
    throw SimulationError(who + ": " + why + " (shapes: " + shapes(*this) + ")");
  };
  if (A.rows() != A.cols()) fail("A must be square (n x n)");
  const auto n = A.rows();
  if (B.rows() != n) fail("B must have n = " + std::to_string(n) + " rows");
  if (B.cols() < 1) fail("B must have at least one column (m >= 1 inputs)");
  if (C.cols() != n) fail("C must have n = " + std::to_string(n) + " columns");
  if (C.rows() < 1) fail("C must have at least one row (p >= 1 outputs)");
  if (D.rows() != C.rows() || D.cols() != B.cols())
    fail("D must be p x m = " + std::to_string(C.rows()) + "x" + std::to_string(B.cols()));
  if (!all_finite(A) || !all_finite(B) || !all_finite(C) || !all_finite(D))
    fail("every entry of A, B, C, D must be finite");
}

Eigen::MatrixXcd StateSpaceModel::frequency_response(std::complex<double> s) const {
  const auto n = A.rows();
  Eigen::MatrixXcd G = D.cast<std::complex<double>>();
  if (n == 0) return G;
  Eigen::MatrixXcd M = -A.cast<std::complex<double>>();
  M.diagonal().array() += s;
  const Eigen::MatrixXcd X = M.partialPivLu().solve(B.cast<std::complex<double>>());
  G += C.cast<std::complex<double>>() * X;
  return G;
}

std::vector<StateDecl> numbered_states(int n, const std::string& unit, double typical) {
  std::vector<StateDecl> s;
  for (int i = 0; i < n; ++i) {
    std::string id = "x";  // not "x" + to_string(): GCC 12 -Wrestrict false positive
    id += std::to_string(i + 1);
    s.push_back({std::move(id), unit, typical, 0.0});
  }
  return s;
}

StateSpace::StateSpace(std::string name, StateSpaceModel model, StateSpaceOptions options)
    : Block(std::move(name)), m_(std::move(model)) {
  const std::string who = "state_space block '" + this->name() + "'";
  if (m_.D.size() == 0 && m_.B.cols() > 0 && m_.C.rows() > 0) m_.D = Eigen::MatrixXd::Zero(m_.C.rows(), m_.B.cols());
  m_.validate(who);
  const int n = m_.num_states();
  if (options.states.empty()) options.states = numbered_states(n);
  if (static_cast<int>(options.states.size()) != n)
    throw SimulationError(who + ": " + std::to_string(options.states.size()) +
                          " state declarations given for n = " + std::to_string(n) + " states");
  for (auto& s : options.states) declare_state(std::move(s));
  declare_input({"u", m_.num_inputs(), options.input_unit});
  declare_output({"y", m_.num_outputs(), options.output_unit});
  declare_output({"x", n, ""});
  feedthrough_ = (m_.D.array() != 0.0).any();
  for (int i = 0; i < m_.A.rows(); ++i)
    for (int j = 0; j < m_.A.cols(); ++j)
      declare_parameter({"A(" + std::to_string(i + 1) + "," + std::to_string(j + 1) + ")", m_.A(i, j), "", ""});
  for (int i = 0; i < m_.B.rows(); ++i)
    for (int j = 0; j < m_.B.cols(); ++j)
      declare_parameter({"B(" + std::to_string(i + 1) + "," + std::to_string(j + 1) + ")", m_.B(i, j), "", ""});
  for (int i = 0; i < m_.C.rows(); ++i)
    for (int j = 0; j < m_.C.cols(); ++j)
      declare_parameter({"C(" + std::to_string(i + 1) + "," + std::to_string(j + 1) + ")", m_.C(i, j), "", ""});
  for (int i = 0; i < m_.D.rows(); ++i)
    for (int j = 0; j < m_.D.cols(); ++j)
      declare_parameter({"D(" + std::to_string(i + 1) + "," + std::to_string(j + 1) + ")", m_.D(i, j), "", ""});
}

StateSpace::StateSpace(std::string name, Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::MatrixXd C, Eigen::MatrixXd D,
                       StateSpaceOptions options)
    : StateSpace(std::move(name), StateSpaceModel{std::move(A), std::move(B), std::move(C), std::move(D)},
                 std::move(options)) {}

bool StateSpace::direct_feedthrough(int port) const {
  (void)port;
  return feedthrough_;
}

void StateSpace::outputs(double, ConstVec x, ConstVec, const Inputs& u, MutVec y) const {
  const auto n = m_.A.rows();
  const auto p = m_.C.rows();
  Eigen::Map<const Eigen::VectorXd> xm(x.data(), n);
  Eigen::Map<Eigen::VectorXd> ym(y.data(), p);
  ym.noalias() = m_.C * xm;
  if (feedthrough_) {
    const ConstVec uv = u[0];
    Eigen::Map<const Eigen::VectorXd> um(uv.data(), m_.B.cols());
    ym.noalias() += m_.D * um;
  }
  for (Eigen::Index i = 0; i < n; ++i) y[static_cast<std::size_t>(p + i)] = x[static_cast<std::size_t>(i)];
}

void StateSpace::derivatives(double, ConstVec x, ConstVec, const Inputs& u, MutVec xdot) const {
  const auto n = m_.A.rows();
  const ConstVec uv = u[0];
  Eigen::Map<const Eigen::VectorXd> xm(x.data(), n);
  Eigen::Map<const Eigen::VectorXd> um(uv.data(), m_.B.cols());
  Eigen::Map<Eigen::VectorXd> dx(xdot.data(), n);
  dx.noalias() = m_.A * xm;
  dx.noalias() += m_.B * um;
}

}  // namespace pztsim
