#include "core/limiting_state.hpp"

#include <cmath>

#include "core/text.hpp"

namespace pztsim {

int largest_weighted(const double* e, const double* w, int n) {
  int best = -1;
  double best_v = 0.0;
  for (int i = 0; i < n; ++i) {
    const double v = std::abs(e[i] * w[i]);
    if (std::isnan(v)) return i;
    if (v > best_v) {
      best_v = v;
      best = i;
    }
  }
  return best;
}

double weighted_share(const double* e, const double* w, int n, int i) {
  if (i < 0 || i >= n) return 0.0;
  double sum = 0.0;
  for (int j = 0; j < n; ++j) sum += (e[j] * w[j]) * (e[j] * w[j]);
  const double mine = (e[i] * w[i]) * (e[i] * w[i]);
  if (!(sum > 0.0) || !std::isfinite(sum)) return std::isfinite(mine) ? 0.0 : 1.0;
  return mine / sum;
}

std::string state_label(const Diagram& dg, int i) {
  if (i < 0 || i >= dg.num_states()) return "the placeholder state (the diagram has no continuous state)";
  for (int b = 0; b < dg.num_blocks(); ++b) {
    const auto& st = dg.block(b).states();
    const int off = dg.state_offset(b);
    if (i >= off && i < off + static_cast<int>(st.size()))
      return "'" + dg.block(b).name() + "." + st[static_cast<std::size_t>(i - off)].name + "' (x[" + std::to_string(i) +
             "])";
  }
  return "x[" + std::to_string(i) + "]";
}

std::string limiting_state_text(const Diagram& dg, int i, double value, double atol) {
  std::string unit;
  if (i >= 0 && i < dg.num_states())
    for (int b = 0; b < dg.num_blocks(); ++b) {
      const int off = dg.state_offset(b);
      const auto& st = dg.block(b).states();
      if (i >= off && i < off + static_cast<int>(st.size())) unit = st[static_cast<std::size_t>(i - off)].unit;
    }
  const std::string u = unit.empty() ? "" : " " + unit;
  return "state " + state_label(dg, i) + " = " + format_value(value, 6) + u + ", atol = " + format_value(atol, 6) + u;
}

std::string step_limit_note(const Diagram& dg, const double* e, const double* w, int n, int i, double value,
                            double atol) {
  return "; the step is limited by " + limiting_state_text(dg, i, value, atol) + " (" +
         format_value(100.0 * weighted_share(e, w, n, i), 3) + " % of the squared weighted local error)";
}

}  // namespace pztsim
