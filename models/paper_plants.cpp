#include "models/paper_plants.hpp"

#include <cmath>
#include <sstream>

#include "core/checks.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace pztsim {

namespace {

void check_taus(const std::string& who, double tau0, double tau1) {
  require_finite(tau0 > 0.0, who, "tau0", tau0, "s", "tau0 > 0 (finite)");
  require_finite(tau1 > 0.0, who, "tau1", tau1, "s", "tau1 > 0 (finite)");
}

void check_model35(const std::string& who, double a1, double a2, double b) {
  require_finite(true, who, "a1", a1, "1/s^2", "a1 finite");
  require_finite(true, who, "a2", a2, "1/s", "a2 finite");
  require_finite(b > 0.0, who, "b_tilde", b, "1/s^2",
                 "b_tilde > 0 (positive-gain form; the paper's -b_tilde sign is flipped, see paper_plants.hpp)");
}

}  // namespace

StateSpaceModel plant1_matrices(double tau0, double tau1) {
  check_taus("plant1", tau0, tau1);
  StateSpaceModel m;
  m.A = Eigen::MatrixXd::Zero(5, 5);
  const double k[5] = {1.0 / tau0, 1.0 / tau0, 1.0 / tau1, 1.0 / tau1, 1.0 / tau1};
  for (int i = 0; i < 5; ++i) {
    m.A(i, i) = -k[i];
    if (i > 0) m.A(i, i - 1) = k[i];
  }
  m.B = Eigen::MatrixXd::Zero(5, 1);
  m.B(0, 0) = k[0];
  m.C = Eigen::MatrixXd::Zero(1, 5);
  m.C(0, 4) = 1.0;
  m.D = Eigen::MatrixXd::Zero(1, 1);
  return m;
}

Plant1::Plant1(std::string name, double tau0, double tau1, double typical)
    : Block(std::move(name)), tau0_(tau0), tau1_(tau1) {
  check_taus("plant1 block '" + this->name() + "'", tau0, tau1);
  for (const char* s : {"lag0a", "lag0b", "lag1a", "lag1b", "lag1c"}) declare_state({s, "m", typical, 0.0});
  declare_input({"u", 1, "m"});
  declare_output({"y", 1, "m"});
  declare_output({"ydot", 1, "m/s"});
  declare_output({"x", 5, "m"});
  declare_parameter({"tau0", tau0, "s", "double lag of (1)"});
  declare_parameter({"tau1", tau1, "s", "triple lag of (1)"});
}

void Plant1::outputs(double, ConstVec x, ConstVec, const Inputs&, MutVec y) const {
  y[0] = x[4];
  y[1] = (x[3] - x[4]) / tau1_;
  for (int i = 0; i < 5; ++i) y[2 + i] = x[i];
}

void Plant1::derivatives(double, ConstVec x, ConstVec, const Inputs& u, MutVec dx) const {
  dx[0] = (u.scalar(0) - x[0]) / tau0_;
  dx[1] = (x[0] - x[1]) / tau0_;
  dx[2] = (x[1] - x[2]) / tau1_;
  dx[3] = (x[2] - x[3]) / tau1_;
  dx[4] = (x[3] - x[4]) / tau1_;
}

std::shared_ptr<Plant1> make_plant1(std::string name, double tau0, double tau1) {
  return std::make_shared<Plant1>(std::move(name), tau0, tau1);
}

StateSpaceModel model35_matrices(double a1, double a2, double b_tilde) {
  check_model35("model35", a1, a2, b_tilde);
  StateSpaceModel m;
  m.A = (Eigen::MatrixXd(2, 2) << 0.0, 1.0, a1, a2).finished();
  m.B = (Eigen::MatrixXd(2, 1) << 0.0, b_tilde).finished();
  m.C = (Eigen::MatrixXd(1, 2) << 1.0, 0.0).finished();
  m.D = Eigen::MatrixXd::Zero(1, 1);
  return m;
}

Model35::Model35(std::string name, double a1, double a2, double b_tilde, double position_typical,
                 double velocity_typical)
    : Block(std::move(name)), a1_(a1), a2_(a2), b_(b_tilde) {
  check_model35("model35 block '" + this->name() + "'", a1, a2, b_tilde);
  declare_state({"position", "m", position_typical, 0.0});
  declare_state({"velocity", "m/s", velocity_typical, 0.0});
  declare_input({"u", 1, "m"});
  declare_output({"y", 1, "m"});
  declare_output({"ydot", 1, "m/s"});
  declare_output({"x", 2, ""});
  declare_parameter({"a1", a1, "1/s^2", "(35): stiffness term"});
  declare_parameter({"a2", a2, "1/s", "(35): damping term"});
  declare_parameter({"b_tilde", b_tilde, "1/s^2", "(35): input gain, positive-gain form"});
}

void Model35::outputs(double, ConstVec x, ConstVec, const Inputs&, MutVec y) const {
  y[0] = x[0];
  y[1] = x[1];
  y[2] = x[0];
  y[3] = x[1];
}

void Model35::derivatives(double, ConstVec x, ConstVec, const Inputs& u, MutVec dx) const {
  dx[0] = x[1];
  dx[1] = a1_ * x[0] + a2_ * x[1] + b_ * u.scalar(0);
}

}  // namespace pztsim
