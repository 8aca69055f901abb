#pragma once
/// \file
/// The continuous state that limits an integrator's step, named in the message of
/// a solver failure. Internal to core/ (the integrator backends).
///
/// Both backends accept a step when the estimated local errors e_i, weighted by the
/// reciprocals of the tolerances, w_i = 1 / (rtol |y_i| + atol_i), are small: CVODE
/// tests the weighted RMS norm of (e_i w_i) (CVodeGetEstLocalErrors and
/// CVodeGetErrWeights give e and w), Odeint's controlled Dormand–Prince stepper the
/// largest |e_i| w_i (with |y_i| + h |ẏ_i| in place of |y_i|). The state i with the
/// largest |e_i| w_i is the one whose error makes steps fail or shrink: when the
/// solver gives up, that is the state to look at (its atol_scale × typical, its
/// dynamics).

#include <string>

#include "core/diagram.hpp"

namespace pztsim {

/// The index i < n with the largest |e_i| w_i; a NaN product counts as larger than
/// any number (a NaN error is the worst). -1 when n ≤ 0 or every product is 0.
int largest_weighted(const double* e, const double* w, int n);

/// The share of component i in the sum of squares of (e_j w_j), in [0, 1].
double weighted_share(const double* e, const double* w, int n, int i);

/// Text naming state i of the diagram: "'BLOCK.STATE' (x[i])".
/// i ≥ dg.num_states() (the dummy state of a diagram without states) reads
/// "the placeholder state (the diagram has no continuous state)".
std::string state_label(const Diagram& dg, int i);

/// "state 'BLOCK.STATE' (x[i]) = VALUE UNIT, atol = ATOL UNIT", for a solver
/// failure's message.
std::string limiting_state_text(const Diagram& dg, int i, double value, double atol);

/// "; the step is limited by " + limiting_state_text(...) + " (P % of the squared
/// weighted local error)", P = 100 weighted_share(e, w, n, i): the note a backend
/// appends to a failure of its error test.
std::string step_limit_note(const Diagram& dg, const double* e, const double* w, int n, int i, double value,
                            double atol);

}  // namespace pztsim
