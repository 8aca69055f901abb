#pragma once
/// \file
/// The closed-form time-optimal settling time of the double integrator with a band
/// and an end of the run (derived by hand; the reference of the bound's tests in
/// tests/controllers/test_time_optimal.cpp and tests/cli/test_cli_report.cpp).

#include <cmath>

namespace pztsim::test_util {

/// The double integrator ÿ = b u, |u| ≤ ū, from rest to r > δ > 0 (a = b ū).
/// The trajectory enters the band at its lower edge r − δ with velocity v ≥ 0 and
/// must stay below r + δ until T_end, τ = T_end − T after entry. Braking at −a
/// from entry, the excursion above the entry point is v²/(2a) if the stop (after
/// v/a) comes before T_end, else v τ − a τ²/2, so the largest entry velocity is
///   v_m(τ) = 2 √(a δ)            if τ ≥ 2 √(δ/a),
///          = 2 δ/τ + a τ/2       otherwise.
/// The least time to reach D = r − δ from rest with a velocity ≤ v_m there:
///   full acceleration, T = √(2D/a), if √(2aD) ≤ v_m;
///   else accelerate to v_p and brake to v_m: D = (2 v_p² − v_m²)/(2a),
///   v_p = √(a D + v_m²/2), T = (2 v_p − v_m)/a.
/// T* is the fixed point T = T_reach(v_m(T_end − T)), found by bisection
/// (T_reach falls as τ shrinks... v_m grows, so T − T_reach(T) is increasing).
inline double double_integrator_t_star(double a, double r, double delta, double t_end) {
  const double D = r - delta;
  auto v_m = [&](double tau) {
    return tau >= 2 * std::sqrt(delta / a) ? 2 * std::sqrt(a * delta) : 2 * delta / tau + a * tau / 2;
  };
  auto reach = [&](double vm) {
    if (std::sqrt(2 * a * D) <= vm) return std::sqrt(2 * D / a);
    const double vp = std::sqrt(a * D + vm * vm / 2);
    return (2 * vp - vm) / a;
  };
  double lo = 0, hi = t_end;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (mid - reach(v_m(t_end - mid)) >= 0)
      hi = mid;
    else
      lo = mid;
  }
  return hi;
}

}  // namespace pztsim::test_util
