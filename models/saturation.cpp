#include "models/saturation.hpp"

#include <cmath>

#include "core/checks.hpp"
#include "core/error.hpp"

namespace pztsim {

Saturation::Saturation(std::string name, double u_bar, const std::string& unit)
    : Block(std::move(name)), u_bar_(u_bar) {
  require_finite(u_bar > 0.0, "saturation block '" + this->name() + "'", "u_bar", u_bar, unit, "u_bar > 0 (finite)");
  declare_discrete({"mode", "", 0.0});
  declare_input({"u", 1, unit});
  declare_output({"y", 1, unit});
  declare_output({"clipped", 1, ""});
  declare_guard({"upper_edge", Direction::Rising, 1});  // affine in u
  declare_guard({"lower_edge", Direction::Rising, 1});
  declare_parameter({"u_bar", u_bar, unit, "saturation level of sgn(u) min(u_bar, |u|)"});
}

int Saturation::select_mode(double u, double u_bar, int current) {
  if (current == 0 && u >= -u_bar && u <= u_bar) return 0;
  if (current == 1 && u >= u_bar) return 1;
  if (current == -1 && u <= -u_bar) return -1;
  return u > u_bar ? 1 : (u < -u_bar ? -1 : 0);
}

void Saturation::outputs(double, ConstVec, ConstVec d, const Inputs& u, MutVec y) const {
  const int m = static_cast<int>(d[0]);
  y[0] = through_mode(u.scalar(0), u_bar_, m);
  y[1] = m != 0 ? 1.0 : 0.0;
}

void Saturation::guard_values(double, ConstVec, ConstVec d, const Inputs& u, MutVec g) const {
  const int m = static_cast<int>(d[0]);
  g[0] = upper_edge(u.scalar(0), u_bar_, m);
  g[1] = lower_edge(u.scalar(0), u_bar_, m);
}

EventEffect Saturation::on_guard(int guard, int, double, MutVec, MutVec d, const Inputs&) const {
  const int m = static_cast<int>(d[0]);
  if (guard == 0)
    d[0] = m == 1 ? 0.0 : 1.0;
  else
    d[0] = m == -1 ? 0.0 : -1.0;
  return {true, false};
}

EventEffect Saturation::refresh_modes(double, ConstVec, MutVec d, const Inputs& u) const {
  const int m = static_cast<int>(d[0]);
  const int next = select_mode(u.scalar(0), u_bar_, m);
  if (next == m) return {};
  d[0] = next;
  return {true, false};
}

}  // namespace pztsim
