#include "output/segment_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace pztsim::output {

SegmentTracker::SegmentTracker(std::vector<SegmentPlan> plan, double band_m) : plan_(std::move(plan)), band_(band_m) {
  if (!(std::isfinite(band_m) && band_m > 0)) throw std::invalid_argument("SegmentTracker: the band must be > 0");
  state_.reserve(plan_.size());
  for (std::size_t j = 0; j < plan_.size(); ++j) {
    const SegmentPlan& p = plan_[j];
    const auto fail = [&](const char* why) {
      std::ostringstream s;
      s << "SegmentTracker: segment " << j + 1 << " (" << p.kind << ") " << why;
      throw std::invalid_argument(s.str());
    };
    if (p.kind == "stair" && p.r_to == p.r_from) fail("is a stair that does not change the level");
    if (!(p.t_start <= p.measure_from && p.measure_from <= p.measure_to && p.measure_to <= p.t_end))
      fail("has a window outside its span");
    state_.emplace_back(p.kind == "stair" ? p.r_to - p.r_from : 0.0, band_);
  }
}

void SegmentTracker::window(const SegmentPlan& p, State& st, double t, double e, double y, double r) const {
  const double a = p.measure_from, b = p.measure_to;
  if (t >= a && t <= b) st.peak = std::fmax(st.peak, std::abs(e));
  if (!st.have_prev || !(t > st.t_prev)) return;
  const double lo = std::max(st.t_prev, a), hi = std::min(t, b);
  if (!(hi > lo)) return;
  const double h = t - st.t_prev;
  const auto at = [&](double v0, double v1, double tt) { return v0 + (v1 - v0) * (tt - st.t_prev) / h; };
  const double e_lo = at(st.e_prev, e, lo), e_hi = at(st.e_prev, e, hi);
  st.peak = std::fmax(st.peak, std::fmax(std::abs(e_lo), std::abs(e_hi)));
  const double dt = hi - lo;
  st.e2 += dt * (e_lo * e_lo + e_hi * e_hi) / 2;
  st.covered += dt;
  if (p.frequency > 0) {
    const double w = 2 * std::numbers::pi * p.frequency;
    const double y_lo = at(st.y_prev, y, lo), y_hi = at(st.y_prev, y, hi);
    const double r_lo = at(st.r_prev, r, lo), r_hi = at(st.r_prev, r, hi);
    const double s_lo = std::sin(w * lo), s_hi = std::sin(w * hi);
    const double c_lo = std::cos(w * lo), c_hi = std::cos(w * hi);
    st.ys += dt * (y_lo * s_lo + y_hi * s_hi) / 2;
    st.yc += dt * (y_lo * c_lo + y_hi * c_hi) / 2;
    st.rs += dt * (r_lo * s_lo + r_hi * s_hi) / 2;
    st.rc += dt * (r_lo * c_lo + r_hi * c_hi) / 2;
  }
}

void SegmentTracker::add(int segment, double t, double y, double r) {
  if (segment < 1 || static_cast<std::size_t>(segment) > plan_.size()) return;
  const SegmentPlan& p = plan_[static_cast<std::size_t>(segment) - 1];
  State& st = state_[static_cast<std::size_t>(segment) - 1];
  st.stair.add(t - p.t_start, y - p.r_from, r - p.r_from, 0.0, Limits{});
  const double e = y - r;
  window(p, st, t, e, y, r);
  st.have_prev = true;
  st.t_prev = t;
  st.e_prev = e;
  st.y_prev = y;
  st.r_prev = r;
}

std::vector<SegmentMetrics> SegmentTracker::finish() const {
  std::vector<SegmentMetrics> out;
  out.reserve(plan_.size());
  for (std::size_t j = 0; j < plan_.size(); ++j) {
    const SegmentPlan& p = plan_[j];
    const State& st = state_[j];
    SegmentMetrics m;
    m.index = static_cast<int>(j + 1);
    m.kind = p.kind;
    m.t_start = p.t_start;
    m.t_end = p.t_end;
    m.r_from = p.r_from;
    m.r_to = p.r_to;
    m.measure_from = p.measure_from;
    m.measure_to = p.measure_to;
    const Metrics sm = st.stair.finish();
    m.iae = sm.iae;
    if (p.kind == "stair") {
      m.settled = sm.settled;
      m.settling_time_s = sm.settling_time_s;
      m.overshoot = sm.overshoot;
    }
    if (st.covered > 0) m.rms_error = std::sqrt(st.e2 / st.covered);
    m.peak_error = st.peak;
    if (p.frequency > 0 && st.covered > 0) {
      const double k = 2 / st.covered;
      const double ay = k * st.ys, by = k * st.yc, ar = k * st.rs, br = k * st.rc;
      const double nr = std::hypot(ar, br);
      if (nr > 0) {
        m.gain = std::hypot(ay, by) / nr;
        double ph = (std::atan2(by, ay) - std::atan2(br, ar)) * 180 / std::numbers::pi;
        while (ph > 180) ph -= 360;
        while (ph <= -180) ph += 360;
        m.phase_deg = ph;
      }
    }
    out.push_back(m);
  }
  return out;
}

}  // namespace pztsim::output
