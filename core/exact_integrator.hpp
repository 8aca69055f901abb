#pragma once
/// \file
/// The exact backend for loops that are affine between events (solver.type: exact).
///
/// Every block of the diagram declares Block::affine_between_events(): at fixed
/// discrete state its outputs and derivatives are affine in (t, x, u). The diagram's
/// vector field is then, between two events,
///
///   ẋ = A (x − x₀) + c (t − t₀) + f₀,     f₀ = f(t₀, x₀),
///
/// with A = ∂f/∂x and c = ∂f/∂t constant. At each restart (t₀, x₀) the backend reads
/// A column by column, A e_i = (f(t₀, x₀ + s_i e_i) − f₀) / s_i with s_i the typical
/// magnitude of state i, and c = (f(t₀ + τ_s, x₀) − f₀) / τ_s (τ_s = 1 ms). For an
/// affine field these differences are exact up to the rounding of f, about
/// ε ‖A‖ (ε the double epsilon), so no truncation error enters anywhere.
///
/// In the coordinates w = x − x₀, s = t − t₀ the augmented state z = [w; s; 1] obeys
/// ż = M z with
///
///   M = | A  c  f₀ |
///       | 0  0  1  |
///       | 0  0  0  |,
///
/// formed in the states' scale (w_i / s_i, s / τ_s: M̃ = D⁻¹ M D, D = diag(s, τ_s, 1)),
/// so that the rounding of the exponential, relative to its norm, does not swamp a
/// state whose typical magnitude is far below another's;
/// so one step of length h is z ← e^{M h} z, the matrix exponential computed once per
/// step length by Eigen's scaling-and-squaring Padé approximant (MatrixFunctions),
/// accurate to a few ulps. Steps are no longer than h_max = 0.5 / ρ(A), ρ the spectral
/// radius (the fastest mode turns by at most half a radian per step), and than
/// solver.max_step: guards are checked at the end of every step, and a sign change in
/// an accepted direction is located on the exact solution z(τ) = e^{M τ} z_k by the
/// Illinois method to a few ulps of t, as the Odeint backend does on its dense output.
/// A guard that crosses and re-crosses within one step is missed, as by any
/// integrator that checks guards at its step ends.
///
/// rtol and atol do not apply: the solution is exact to rounding. Without guards a
/// step runs to the requested output time in one exponential.
///
/// A step's guard check does not evaluate the diagram: the signals are affine in
/// (t, x) over the mode, and their map, read from the same probes as M and checked at
/// a test point, gives them (core/mode_map.hpp); the grid samples record them. Each
/// crossing they show is confirmed on an evaluation, and located on evaluations, so
/// the events are those of the evaluated diagram; the recorded signals agree with an
/// evaluation to rounding (about 1e-14 of their magnitude), not bit for bit.

#include <memory>

#include "core/hybrid_system.hpp"

namespace pztsim {

/// Throws SimulationError naming the first block that is not affine between events.
std::unique_ptr<Integrator> make_exact_integrator(HybridSystem& system, const SolverOptions& options);

/// The first block (in declaration order) whose affine_between_events() is false,
/// or −1 when the diagram is affine between events.
int first_non_affine_block(const Diagram& diagram);

}  // namespace pztsim
