#pragma once
/// \file
/// Numerical linearisation of a diagram's continuous dynamics about an operating
/// point, and the frequency response of the result.
///
/// With the discrete states (modes, held values) frozen at the operating point, the
/// diagram is an ODE ẋ = f(t, x, u), y = g(t, x, u), where u is the value of one
/// chosen signal (an output port of width 1, typically a command source) and y the
/// value of another. Central differences give
///   A = ∂f/∂x,  B = ∂f/∂u,  C = ∂g/∂x,  D = ∂g/∂u,
/// with steps δx_i = ε·max(|x_i|, typical_i) and δu = ε·max(|u|, u_typical),
/// ε = 10⁻⁶ by default. The frequency response is G(jω) = C (jωI − A)⁻¹ B + D.
/// The signal u is overridden after its block has been evaluated, so whatever the
/// block computes for it is replaced by the perturbed value.

#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

#include "core/diagram.hpp"

namespace pztsim {

struct LinearModel {
  Eigen::MatrixXd A, B, C, D;
  std::vector<std::string> state_names;  ///< "block.state", in Context::x order

  /// G(jω) = C (jωI − A)⁻¹ B + D at ω (rad/s).
  std::complex<double> response(double omega) const;
};

struct LinearizeOptions {
  double relative_step = 1e-6;
  double input_typical = 1.0;  ///< typical magnitude of the input signal (its unit)
};

/// Linearises from `input` to `output` about the operating point `ctx` (t, x and d;
/// signals are recomputed). Both signals must have width 1. Throws SimulationError.
LinearModel linearize(const Diagram& diagram, const Context& ctx, const SignalRef& input, const SignalRef& output,
                      const LinearizeOptions& options = {});

}  // namespace pztsim
