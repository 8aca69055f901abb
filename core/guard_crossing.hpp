#pragma once
/// \file
/// Locating a guard's crossing within a step, for the backends that check guards at
/// their step ends and have the solution between them (the Odeint backend's dense
/// output, the exact backend's matrix exponential). Internal to core/.
///
/// A guard crosses from value a to value b rising (a < 0 ≤ b, direction +1) or
/// falling (a > 0 ≥ b, −1); it counts when its declared direction accepts it (0:
/// either). The crossing is bracketed by [t_a, t_b] and narrowed by the Illinois
/// method (regula falsi whose retained end has its value halved when the same end is
/// kept twice), each trial kept at least 1 % of the bracket from its ends, until the
/// bracket is 4 ulps of the times wide. The returned time is the far end, where the
/// guard has crossed, so the event is taken on the side the guard is heading to.

#include <algorithm>
#include <cmath>
#include <limits>

namespace pztsim {

/// +1, −1 or 0: the crossing from a to b, if the direction `accepted` (−1, 0, +1)
/// takes it.
inline int guard_crossing(int accepted, double a, double b) {
  const int d = a < 0 && b >= 0 ? 1 : (a > 0 && b <= 0 ? -1 : 0);
  if (d == 0) return 0;
  return (accepted == 0 || accepted == d) ? d : 0;
}

/// The crossing of a guard with values ga at a and gb at b (a < b, crossing from ga to
/// gb in direction `accepted`), on a variable whose absolute time is origin + τ;
/// `guard(τ)` is the guard's value at τ. Returns τ at the far end of the final bracket.
template <class Guard>
double locate_crossing(Guard&& guard, int accepted, double a, double ga, double b, double gb, double origin = 0.0) {
  int side = 0;
  for (int it = 0; it < 200; ++it) {
    const double tol =
        4.0 * std::numeric_limits<double>::epsilon() * std::max(std::abs(origin + a), std::abs(origin + b)) + 1e-300;
    if (b - a <= tol) break;
    double c = b - gb * (b - a) / (gb - ga);
    if (!(c > a && c < b)) c = 0.5 * (a + b);
    const double minstep = 0.01 * (b - a);  // keep the bracket shrinking from both ends
    c = std::clamp(c, a + minstep, b - minstep);
    const double gc = guard(c);
    if (guard_crossing(accepted, ga, gc) != 0) {
      b = c;
      gb = gc;
      if (side == -1) ga *= 0.5;
      side = -1;
    } else {
      a = c;
      ga = gc;
      if (side == 1) gb *= 0.5;
      side = 1;
    }
  }
  return b;
}

}  // namespace pztsim
