// The floor of the paper's Table 1 (scenarios/examples/paper_table1.yaml): the same
// 32 runs written by hand for this one workload, with the least work a C++ program
// can do for them, against which pztsim's overhead is measured (issue 13).
//
// The plant, model (35) in positive-gain form, x = [p, v] (m, m/s):
//   ṗ = v,   v̇ = a1 p + a2 v + b̃ σ_p(c),   σ_p(c) = clamp(c, −ū, ū),
//   a1 = −1.1109e6 1/s², a2 = −1.9227e3 1/s, b̃ = 1.1409e6 1/s², ū = 12.5 µm,
// steps r of 50 nm … 10 µm from rest at t = 0, 10 ms, traces on a 10 µs grid.
//
// The controllers (the designs of NSC and LQ come from pztsim's own design code,
// controllers/nsc_design.hpp, the CARE per level as a user would call it):
// - nsc / lq: x_e = x − x_r, v = K_i x_e, c = ū_s σ(v) + H r (σ the unit saturation,
//   through its mode s ∈ {−1, 0, +1}: σ = v for s = 0, else s). Level i moves inward
//   only (latch_inward): when x_e enters X_{i−1} = {x_eᵀ P_{i−1} x_e ≤ μ_{i−1}²} the
//   level becomes the innermost j ≤ i − 1 whose set holds x_e. lq is level 0 alone.
//   |c| ≤ ū_s + |H r| = ū, so σ_p never clips the NSC (u = c to rounding).
// - pid53 (53) and pid_aw (back calculation), states I (m·s) and w (m), e = r − p:
//   c = kp e + ki I + (kd/tf)(e − w),  tf ẇ = e − w,  u = σ_p(c) through its mode,
//   İ = e (pid53),  İ = e + (u − c)/(ki T_t) (pid_aw).
// Within a mode the loop is affine, ż = M z with z = [x; 1] augmented (z = [p, v, 1]
// for nsc/lq, [p, v, I, w, 1] for the PIDs), so a grid step h is z ← Φ z with
// Φ = exp(h M), computed once per mode (balanced, Eigen's Padé exponential).
// Guards, each written to rise through 0 when the loop leaves its mode's region:
//   level:  μ_{i−1}² − x_eᵀ P_{i−1} x_e   (i > 0)
//   corners, s = 0:   v − 1 and −v − 1 (nsc/lq),  c/ū − 1 and −c/ū − 1 (PIDs);
//            s = ±1:  back through the corner, 1 − v resp. v + 1 (nsc/lq),
//                     1 − c/ū resp. c/ū + 1 (PIDs).
// After a switch the saturation mode is re-selected from the new command (the sticky
// closed regions of pztsim's refresh: at exactly ±1 the current mode stands).
// A guard ≤ 0 at the start of a step and > 0 at its end is an event: its time is the
// root of g(exp(τ M) z) on [0, h], by the Illinois method on the exact solution to a
// bracket of 1e-15 s; the state is taken at the bracket's far end (just past the
// crossing), the mode switched, and the step finished with exp((h − τ) M).
// Samples as pztsim records them (docs/hdf5-format.md, "Sampling rules"): t_j = j h
// while t_j < t_end, plus t_end; an event gives two samples at its t, the state before
// (old mode) and after (new mode). Metrics on the samples, e = y − r, band δ = 30 nm:
// t_s = the last entry into |e| ≤ δ, e linear between samples; overshoot, IAE (split
// at sign changes), peak |u|, peak |c|, peak |Δc/Δt|, time with a clip active.
//
//   floor_paper_table1 [-o FILE.h5] [--repeat N] [--json FILE] [--check PZTSIM.csv]
//                      [--scenario FILE] [-q]
//
// Prints each run's settling time and the in-process time per run (median over the
// --repeat repetitions of the whole table: designs, runs, metrics, the HDF5 file and
// its CSV, as `pztsim run` does them). --check compares the settling times with the
// CSV that `pztsim run ... -o X.h5` writes as X.csv (exit 1 beyond 1 % relative).
// The file has every object of pztsim's (docs/hdf5-format.md), with these differences:
// `solver` is "exact" (the method of pztsim's solver.type: exact, so `pztsim plot` reads it),
// `scenario` is the scenario file's text (not the resolved YAML), `software_version`
// is "floor", the solver_stats count grid steps and root evaluations, and the CSV has
// the first eleven columns only.
// Known limits: a guard that crosses and crosses back within one 10 µs step is not
// seen (pztsim's CVODE steps are longer still); σ_p of the nsc/lq loop is a clip of the
// recorded u, not a mode, so the second pair pztsim can record when the rounding of
// ū_s + H r puts the command a hair above ū (lq at 8 µm) does not appear here.
#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "bench/warm_heap.hpp"
#include "controllers/nsc_design.hpp"

namespace {

// ------------------------------------------------------------------ the workload

constexpr double kA1 = -1.1109e6, kA2 = -1.9227e3, kBt = 1.1409e6, kUbar = 12.5e-6;
constexpr double kTend = 10e-3, kGrid = 10e-6, kBand = 30e-9;
constexpr double kPi = 3.14159265358979323846;
const std::array<double, 8> kSteps = {50e-9, 100e-9, 500e-9, 1e-6, 3e-6, 5e-6, 8e-6, 10e-6};

struct PidGains {
  double kp, ki, kd, tf, tt;  // tt = 0: no anti-windup
};
constexpr PidGains kPid53{0.42, 17.5, 7e-5, 6.36e-5, 0.0};
constexpr PidGains kPidAw{0.5184, 483.4, 1.091e-5, 5.011e-5, 2.722e-3};

enum class Kind { nsc, pid53, lq, pid_aw };
constexpr std::array<Kind, 4> kControllers = {Kind::nsc, Kind::pid53, Kind::lq, Kind::pid_aw};
const char* name_of(Kind k) {
  switch (k) {
    case Kind::nsc:
      return "nsc";
    case Kind::pid53:
      return "pid53";
    case Kind::lq:
      return "lq";
    case Kind::pid_aw:
      return "pid_aw";
  }
  return "";
}
const char* type_of(Kind k) { return k == Kind::pid53 ? "pid" : name_of(k); }
std::string case_name(double step) { return "step_" + std::to_string(std::lround(step * 1e9)) + "nm"; }

// ------------------------------------------------------------------ exact stepping

template <int N>
using Mat = Eigen::Matrix<double, N, N>;
template <int N>
using Vec = Eigen::Matrix<double, N, 1>;

/// exp(M) for an augmented M = [[A, b], [0, 0]]: A balanced by powers of 2
/// (Parlett–Reinsch), the constant column scaled to A's size, then Eigen's Padé.
template <int N>
Mat<N> expm(const Mat<N>& m) {
  Vec<N> d = Vec<N>::Ones();
  Mat<N> s = m;
  for (int sweep = 0; sweep < 8; ++sweep) {
    bool done = true;
    for (int i = 0; i < N - 1; ++i) {
      double c = 0, r = 0;
      for (int j = 0; j < N - 1; ++j)
        if (j != i) c += std::abs(s(j, i)), r += std::abs(s(i, j));
      if (c == 0 || r == 0) continue;
      const double f = std::exp2(std::round(0.5 * std::log2(r / c)));
      if (f == 1) continue;
      done = false;
      s.col(i) *= f;
      s.row(i) /= f;
      d[i] *= f;
    }
    if (done) break;
  }
  const double a = s.template topLeftCorner<N - 1, N - 1>().template lpNorm<1>();
  const double b = s.col(N - 1).template lpNorm<1>();
  if (a > 0 && b > 0) {
    const double f = std::exp2(std::round(std::log2(a / b)));
    s.col(N - 1) *= f;
    d[N - 1] = f;
  }
  Mat<N> e = s.exp();
  // exp(D⁻¹ M D) = D⁻¹ exp(M) D: undo the scaling.
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) e(i, j) *= d[i] / d[j];
  return e;
}

struct Sample {
  double t, y, u, c;
  int mode;
  double x0, x1, xe0, xe1;
  bool clipped;
};

struct Metrics {
  double settling = NAN, overshoot = NAN, iae = 0, peak_u = 0, peak_c = 0, peak_rate = 0, sat = 0;
  int settled = 0, switches = 0;
};

struct Run {
  Kind kind;
  double step;
  std::vector<double> t, y, r, u, x, xe;
  std::vector<int> mode;
  std::vector<double> ev_t;
  std::vector<int> ev_from, ev_to;
  Metrics m;
  long steps = 0, guard_events = 0, root_evals = 0;
  double wall = 0;
  const pztsim::nsc::Design* design = nullptr;
};

/// The online metrics of docs/hdf5-format.md ("Metric definitions").
class Meter {
 public:
  explicit Meter(double step) : step_(step) {}
  void add(const Sample& s, double r) {
    const double e = s.y - r;
    const bool inside = std::abs(e) <= kBand;
    if (n_ == 0) {
      if (inside) entry_ = s.t;
    } else {
      const double dt = s.t - t_;
      const double a = std::abs(e_), b = std::abs(e);
      iae_ += ((e_ >= 0) == (e >= 0) || a + b == 0) ? dt * (a + b) / 2 : dt * (a * a + b * b) / (2 * (a + b));
      if (dt > 0) rate_ = std::max(rate_, std::abs(s.c - c_) / dt);
      if (clip_) sat_ += dt;
      if (inside && !inside_)
        entry_ = e != e_ ? t_ + dt * std::clamp(((e_ > 0 ? kBand : -kBand) - e_) / (e - e_), 0.0, 1.0) : s.t;
    }
    dev_ = std::max(dev_, (s.y - step_) * (step_ > 0 ? 1.0 : -1.0));
    peak_u_ = std::max(peak_u_, std::abs(s.u));
    peak_c_ = std::max(peak_c_, std::abs(s.c));
    t_ = s.t, e_ = e, c_ = s.c, clip_ = s.clipped, inside_ = inside;
    ++n_;
  }
  Metrics finish(int switches) const {
    Metrics m;
    m.settled = inside_ ? 1 : 0;
    m.settling = inside_ ? entry_ : NAN;
    m.overshoot = std::max(0.0, dev_ / std::abs(step_));
    m.iae = iae_, m.peak_u = peak_u_, m.peak_c = peak_c_, m.peak_rate = rate_, m.sat = sat_;
    m.switches = switches;
    return m;
  }

 private:
  double step_, t_ = 0, e_ = 0, c_ = 0, entry_ = NAN, iae_ = 0, rate_ = 0, sat_ = 0;
  double dev_ = -std::numeric_limits<double>::infinity(), peak_u_ = 0, peak_c_ = 0;
  bool clip_ = false, inside_ = false;
  long n_ = 0;
};

/// One closed loop: the modes' matrices and Φ, the guards, the mode switches.
/// Loop provides: static constexpr int N; bool has_xe; int modes(); Mat<N> matrix(int mode);
/// int guards(int mode, const Vec<N>& z, double* g) (fills g, returns the count);
/// int switch_mode(int mode, int guard, const Vec<N>& z, Run&, double t);
/// Sample sample(int mode, const Vec<N>& z, double t).
template <class Loop>
void simulate(Loop& loop, int mode, Run& run) {
  constexpr int N = Loop::N;
  // The modes' matrices and their Φ, made when a mode is first entered.
  const int nm = loop.modes();
  std::vector<Mat<N>> mats(nm), phis(nm);
  std::vector<char> ready(nm, 0);
  auto enter = [&](int m) {
    if (ready[m]) return;
    mats[m] = loop.matrix(m);
    phis[m] = expm<N>(mats[m] * kGrid);
    ready[m] = 1;
  };
  enter(mode);
  Meter meter(run.step);
  const std::size_t n_expect = static_cast<std::size_t>(kTend / kGrid) + 8;
  run.t.reserve(n_expect), run.y.reserve(n_expect), run.u.reserve(n_expect), run.mode.reserve(n_expect);
  run.x.reserve(2 * n_expect);
  if (loop.has_xe) run.xe.reserve(2 * n_expect);
  auto record = [&](const Sample& s) {
    run.t.push_back(s.t), run.y.push_back(s.y), run.u.push_back(s.u), run.mode.push_back(s.mode);
    run.x.push_back(s.x0), run.x.push_back(s.x1);
    if (loop.has_xe) run.xe.push_back(s.xe0), run.xe.push_back(s.xe1);
    meter.add(s, run.step);
  };
  Vec<N> z = Vec<N>::Zero();
  z[N - 1] = 1;
  double t = 0;
  record(loop.sample(mode, z, t));
  double g0[8], g1[8];
  int ng = loop.guards(mode, z, g0);
  for (long j = 1;; ++j) {
    double tj = static_cast<double>(j) * kGrid;
    const bool last = !(tj < kTend) || kTend - tj <= 16 * std::numeric_limits<double>::epsilon() * kTend;
    if (last) tj = kTend;
    bool replaced = false;
    ++run.steps;
    for (bool full = true;; full = false) {
      const double h = tj - t;
      // A whole grid step takes the precomputed Φ (t_j − t_{j−1} is h to rounding).
      const Vec<N> z1 = full ? Vec<N>(phis[mode] * z) : Vec<N>(expm<N>(mats[mode] * h) * z);
      loop.guards(mode, z1, g1);
      int which = -1;
      double tb = h;
      Vec<N> ze = z1;
      for (int k = 0; k < ng; ++k) {
        if (!(g0[k] <= 0 && g1[k] > 0)) continue;
        // Illinois on [a, b] with f(a) <= 0 < f(b); b is kept just past the crossing.
        double a = 0, b = h, fa = g0[k], fb = g1[k];
        Vec<N> zb = z1;
        int side = 0;
        for (int it = 0; it < 200 && b - a > 1e-15; ++it) {
          double c = b - fb * (b - a) / (fb - fa);
          if (!(c > a && c < b)) c = 0.5 * (a + b);
          const Vec<N> zc = expm<N>(mats[mode] * c) * z;
          double gc[8];
          loop.guards(mode, zc, gc);
          ++run.root_evals;
          const double fc = gc[k];
          if (fc > 0) {
            b = c, fb = fc, zb = zc;
            if (side == 1) fa *= 0.5;
            side = 1;
          } else {
            a = c, fa = fc;
            if (side == -1) fb *= 0.5;
            side = -1;
          }
        }
        if (which < 0 || b < tb) which = k, tb = b, ze = zb;
      }
      if (which < 0) {
        z = z1;
        t = tj;
        std::copy(g1, g1 + ng, g0);
        break;
      }
      const double te = t + tb;
      ++run.guard_events;
      record(loop.sample(mode, ze, te));
      mode = loop.switch_mode(mode, which, ze, run, te);
      enter(mode);
      record(loop.sample(mode, ze, te));
      z = ze;
      t = te;
      ng = loop.guards(mode, z, g0);
      if (tj - te <= 16 * std::numeric_limits<double>::epsilon() * tj) {
        t = tj;  // the pair stands for the grid sample
        replaced = true;
        break;
      }
    }
    if (!replaced) record(loop.sample(mode, z, tj));
    if (last) break;
  }
  run.m = meter.finish(static_cast<int>(run.ev_t.size()));
}

/// nsc and lq: z = [p, v, 1]; mode = 3 level + (s + 1).
struct NscLoop {
  static constexpr int N = 3;
  const pztsim::nsc::Design& d;
  double r;
  bool has_xe = true;
  int levels() const { return static_cast<int>(d.levels.size()); }
  int modes() const { return 3 * levels(); }
  double v_of(int level, const Vec<N>& z) const {
    const auto& k = d.levels[level].K;
    return k[0] * (z[0] - d.x_r[0]) + k[1] * (z[1] - d.x_r[1]);
  }
  double quad(int level, const Vec<N>& z) const {
    const auto& p = d.levels[level].P;
    const double e0 = z[0] - d.x_r[0], e1 = z[1] - d.x_r[1];
    return p(0, 0) * e0 * e0 + 2 * p(0, 1) * e0 * e1 + p(1, 1) * e1 * e1;
  }
  Mat<N> matrix(int mode) const {
    const int level = mode / 3, s = mode % 3 - 1;
    Mat<N> m = Mat<N>::Zero();
    m(0, 1) = 1;
    m(1, 0) = kA1, m(1, 1) = kA2;
    if (s == 0) {
      const auto& k = d.levels[level].K;
      m(1, 0) += kBt * d.u_s_bar * k[0];
      m(1, 1) += kBt * d.u_s_bar * k[1];
      m(1, 2) = kBt * (d.H * r - d.u_s_bar * (k[0] * d.x_r[0] + k[1] * d.x_r[1]));
    } else {
      m(1, 2) = kBt * (d.u_s_bar * s + d.H * r);
    }
    return m;
  }
  int guards(int mode, const Vec<N>& z, double* g) const {
    const int level = mode / 3, s = mode % 3 - 1;
    const double v = v_of(level, z);
    if (level > 0) {
      const double mu = d.levels[level - 1].mu;
      g[0] = mu * mu - quad(level - 1, z);
    } else {
      g[0] = -1;
    }
    g[1] = s == 0 ? v - 1 : (s == 1 ? 1 - v : -1);
    g[2] = s == 0 ? -v - 1 : (s == -1 ? v + 1 : -1);
    return 3;
  }
  static int sat_mode(double v, int current) {
    if (v > 1) return 1;
    if (v < -1) return -1;
    return (v == 1 || v == -1) ? current : 0;
  }
  int switch_mode(int mode, int guard, const Vec<N>& z, Run& run, double t) const {
    int level = mode / 3, s = mode % 3 - 1;
    if (guard == 0) {
      int to = level - 1;
      while (to > 0 && quad(to - 1, z) <= d.levels[to - 1].mu * d.levels[to - 1].mu) --to;
      run.ev_t.push_back(t), run.ev_from.push_back(level), run.ev_to.push_back(to);
      level = to;
    } else if (guard == 1) {
      s = s == 0 ? 1 : 0;
    } else {
      s = s == 0 ? -1 : 0;
    }
    s = sat_mode(v_of(level, z), s);  // the refresh after the event
    return 3 * level + s + 1;
  }
  int initial_mode() const {
    const Vec<N> z(0, 0, 1);
    return 3 * d.initial_level + sat_mode(v_of(d.initial_level, z), 0) + 1;
  }
  Sample sample(int mode, const Vec<N>& z, double t) const {
    const int level = mode / 3, s = mode % 3 - 1;
    const double c = d.u_s_bar * (s == 0 ? v_of(level, z) : s) + d.H * r;
    return {t, z[0], std::clamp(c, -kUbar, kUbar), c, level, z[0], z[1], z[0] - d.x_r[0], z[1] - d.x_r[1], s != 0};
  }
};

/// pid53 and pid_aw: z = [p, v, I, w, 1]; mode = s + 1, the region of σ_p.
struct PidLoop {
  static constexpr int N = 5;
  PidGains g;
  double r;
  bool has_xe = false;
  Vec<N> crow;  // c = crow · z
  PidLoop(const PidGains& gains, double step) : g(gains), r(step) {
    const double kdf = g.kd / g.tf;
    crow << -(g.kp + kdf), 0, g.ki, -kdf, (g.kp + kdf) * r;
  }
  int modes() const { return 3; }
  const Vec<N>& command_row() const { return crow; }
  double command(const Vec<N>& z) const { return crow.dot(z); }
  Mat<N> matrix(int mode) const {
    const int s = mode - 1;
    const Vec<N>& c = command_row();
    Vec<N> u = Vec<N>::Zero();
    if (s == 0)
      u = c;
    else
      u[N - 1] = kUbar * s;
    Vec<N> e = Vec<N>::Zero();
    e[0] = -1, e[N - 1] = r;
    Mat<N> m = Mat<N>::Zero();
    m(0, 1) = 1;
    m.row(1) = kBt * u.transpose();
    m(1, 0) += kA1, m(1, 1) += kA2;
    m.row(2) = e.transpose();
    if (g.tt > 0) m.row(2) += (u - c).transpose() / (g.ki * g.tt);
    m.row(3) = e.transpose() / g.tf;
    m(3, 3) -= 1 / g.tf;
    return m;
  }
  int guards(int mode, const Vec<N>& z, double* gv) const {
    const int s = mode - 1;
    const double c = command(z) / kUbar;
    gv[0] = s == 0 ? c - 1 : (s == 1 ? 1 - c : -1);
    gv[1] = s == 0 ? -c - 1 : (s == -1 ? c + 1 : -1);
    return 2;
  }
  static int select(double c, int current) {  // the closed regions, sticky modes
    if (current == 1 && c >= kUbar) return 1;
    if (current == -1 && c <= -kUbar) return -1;
    if (current == 0 && c >= -kUbar && c <= kUbar) return 0;
    return c > kUbar ? 1 : (c < -kUbar ? -1 : 0);
  }
  int switch_mode(int mode, int guard, const Vec<N>& z, Run&, double) const {
    int s = mode - 1;
    if (guard == 0)
      s = s == 0 ? 1 : 0;
    else
      s = s == 0 ? -1 : 0;
    return select(command(z), s) + 1;
  }
  int initial_mode() const { return select(command(Vec<N>(0, 0, 0, 0, 1)), 0) + 1; }
  Sample sample(int mode, const Vec<N>& z, double t) const {
    const int s = mode - 1;
    const double c = command(z);
    return {t, z[0], s == 0 ? c : kUbar * s, c, -1, z[0], z[1], 0, 0, s != 0};
  }
};

// ------------------------------------------------------------------ the table

struct Table {
  std::vector<pztsim::nsc::Design> nsc, lq;
  std::vector<Run> runs;  // controllers in scenario order, then cases
  double t_design = 0, t_sim = 0, t_write = 0;
};

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
/// The process's CPU time (s): on a loaded machine, wall time counts the other jobs too.
double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void run_table(Table& tab) {
  const double t0 = now();
  tab.nsc.clear(), tab.lq.clear(), tab.runs.clear();
  for (const double step : kSteps) {
    pztsim::nsc::DesignSpec spec;
    spec.omega = 2 * kPi * 300;
    spec.zeta = 0.785;
    const auto model = pztsim::nsc::companion_model(kA1, kA2, kBt);
    tab.nsc.push_back(pztsim::nsc::design(model, kUbar, step, spec));
    spec.levels_only_zero = true;
    tab.lq.push_back(pztsim::nsc::design(model, kUbar, step, spec));
  }
  const double t1 = now();
  for (const Kind k : kControllers) {
    for (std::size_t i = 0; i < kSteps.size(); ++i) {
      const double ts = now();
      Run run;
      run.kind = k;
      run.step = kSteps[i];
      if (k == Kind::nsc || k == Kind::lq) {
        const auto& d = k == Kind::nsc ? tab.nsc[i] : tab.lq[i];
        run.design = &d;
        NscLoop loop{d, kSteps[i]};
        simulate(loop, loop.initial_mode(), run);
      } else {
        PidLoop loop{k == Kind::pid53 ? kPid53 : kPidAw, kSteps[i]};
        simulate(loop, loop.initial_mode(), run);
      }
      run.r.assign(run.t.size(), kSteps[i]);
      run.wall = now() - ts;
      tab.runs.push_back(std::move(run));
    }
  }
  tab.t_design = t1 - t0;
  tab.t_sim = now() - t1;
}

// ------------------------------------------------------------------ HDF5 (C API)

void h5check(herr_t rc, const char* what) {
  if (rc < 0) {
    std::fprintf(stderr, "floor_paper_table1: HDF5 call %s failed\n", what);
    std::exit(1);
  }
}
hid_t h5id(hid_t id, const char* what) {
  if (id < 0) {
    std::fprintf(stderr, "floor_paper_table1: HDF5 call %s failed\n", what);
    std::exit(1);
  }
  return id;
}

hid_t str_type(std::size_t size) {  // fixed-length, null-terminated UTF-8
  const hid_t t = h5id(H5Tcopy(H5T_C_S1), "H5Tcopy");
  h5check(H5Tset_size(t, std::max<std::size_t>(size, 1)), "H5Tset_size");
  h5check(H5Tset_strpad(t, H5T_STR_NULLTERM), "H5Tset_strpad");
  h5check(H5Tset_cset(t, H5T_CSET_UTF8), "H5Tset_cset");
  return t;
}

void attr_raw(hid_t loc, const char* name, hid_t file_type, hid_t mem_type, hid_t space, const void* data) {
  const hid_t a = h5id(H5Acreate2(loc, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT), "H5Acreate2");
  h5check(H5Awrite(a, mem_type, data), "H5Awrite");
  H5Aclose(a);
}
void attr_str(hid_t loc, const char* name, const std::string& v) {
  const hid_t t = str_type(v.size() + 1), s = H5Screate(H5S_SCALAR);
  attr_raw(loc, name, t, t, s, v.c_str());
  H5Sclose(s), H5Tclose(t);
}
void attr_strs(hid_t loc, const char* name, const std::vector<std::string>& v) {
  std::size_t len = 1;
  for (const auto& x : v) len = std::max(len, x.size() + 1);
  std::vector<char> buf(std::max<std::size_t>(v.size(), 1) * len, '\0');
  for (std::size_t i = 0; i < v.size(); ++i) std::memcpy(buf.data() + i * len, v[i].data(), v[i].size());
  const hsize_t dims[1] = {v.size()};
  const hid_t t = str_type(len), s = H5Screate_simple(1, dims, nullptr);
  attr_raw(loc, name, t, t, s, buf.data());
  H5Sclose(s), H5Tclose(t);
}
void attr_f64(hid_t loc, const char* name, double v) {
  const hid_t s = H5Screate(H5S_SCALAR);
  attr_raw(loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, s, &v);
  H5Sclose(s);
}
void attr_i32(hid_t loc, const char* name, int v) {
  const hid_t s = H5Screate(H5S_SCALAR);
  attr_raw(loc, name, H5T_STD_I32LE, H5T_NATIVE_INT, s, &v);
  H5Sclose(s);
}
void attr_i64(hid_t loc, const char* name, long v) {
  const long long x = v;
  const hid_t s = H5Screate(H5S_SCALAR);
  attr_raw(loc, name, H5T_STD_I64LE, H5T_NATIVE_LLONG, s, &x);
  H5Sclose(s);
}

hid_t dataset(hid_t loc, const char* name, hid_t file_type, hid_t mem_type, std::vector<hsize_t> dims,
              const void* data) {
  const hid_t s = h5id(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "H5Screate_simple");
  const hid_t d = h5id(H5Dcreate2(loc, name, file_type, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "H5Dcreate2");
  hsize_t n = 1;
  for (const hsize_t x : dims) n *= x;
  if (n > 0) h5check(H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "H5Dwrite");
  H5Sclose(s);
  return d;
}
void ds_f64(hid_t loc, const char* name, const std::vector<double>& v, std::vector<hsize_t> dims,
            const std::string& units) {
  const hid_t d = dataset(loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, std::move(dims), v.data());
  attr_str(d, "units", units);
  H5Dclose(d);
}
void ds_f64(hid_t loc, const char* name, const std::vector<double>& v, std::vector<hsize_t> dims,
            const std::vector<std::string>& units, const std::vector<std::string>& names = {}) {
  const hid_t d = dataset(loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, std::move(dims), v.data());
  attr_strs(d, "units", units);
  if (!names.empty()) attr_strs(d, "names", names);
  H5Dclose(d);
}
void ds_i32(hid_t loc, const char* name, const std::vector<int>& v) {
  const hid_t d = dataset(loc, name, H5T_STD_I32LE, H5T_NATIVE_INT, {v.size()}, v.data());
  attr_str(d, "units", "1");
  H5Dclose(d);
}
hid_t group(hid_t loc, const char* name, hid_t gcpl = H5P_DEFAULT) {
  return h5id(H5Gcreate2(loc, name, H5P_DEFAULT, gcpl, H5P_DEFAULT), "H5Gcreate2");
}

std::string run_id(const Run& r) { return std::string(name_of(r.kind)) + "__" + case_name(r.step); }

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

void write_design(hid_t run, const pztsim::nsc::Design& d) {
  const hid_t g = group(run, "design");
  attr_strs(g, "state_units", {"m", "m/s"});
  attr_str(g, "input_units", "m");
  const std::size_t L = d.levels.size();
  std::vector<double> rho, p, k, kp, mu;
  for (const auto& l : d.levels) {
    rho.push_back(l.rho), mu.push_back(l.mu);
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) p.push_back(l.P(i, j));
    for (int i = 0; i < 2; ++i) k.push_back(l.K[i]), kp.push_back(l.K_physical[i]);
  }
  ds_f64(g, "rho", rho, {L}, std::string("1"));
  ds_f64(g, "P", p, {L, 2, 2}, std::vector<std::string>{"1/m^2", "s/m^2", "s/m^2", "s^2/m^2"});
  ds_f64(g, "K", k, {L, 2}, std::vector<std::string>{"1/m", "s/m"});
  ds_f64(g, "K_physical", kp, {L, 2}, std::vector<std::string>{"1", "s"});
  ds_f64(g, "mu", mu, {L}, std::string("1"));
  H5Gclose(g);
}

void write_metrics(hid_t run, const Metrics& m) {
  const hid_t g = group(run, "metrics");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::pair<const char*, double> f64[] = {
      {"settling_time_s", m.settling}, {"overshoot", m.overshoot},     {"iae", m.iae},
      {"peak_abs_u", m.peak_u},        {"peak_abs_command", m.peak_c}, {"peak_command_rate", m.peak_rate},
      {"saturated_time_s", m.sat},     {"saturated_command_s", m.sat}, {"saturated_dac_s", nan},
      {"saturated_amp_range_s", nan},  {"saturated_amp_slew_s", nan},  {"band_m", kBand}};
  const char* units[] = {"s", "1", "m*s", "m", "m", "m/s", "s", "s", "s", "s", "s", "m"};
  for (std::size_t i = 0; i < std::size(f64); ++i) {
    attr_f64(g, f64[i].first, f64[i].second);
    attr_str(g, ("units_" + std::string(f64[i].first)).c_str(), units[i]);
  }
  attr_i32(g, "settled", m.settled), attr_str(g, "units_settled", "1");
  attr_i32(g, "switches", m.switches), attr_str(g, "units_switches", "1");
  H5Gclose(g);
}

struct SummaryRow {
  char run[32], controller[16], controller_type[16], case_[16];
  double step_m;
  char status[4];
  double settling_time_s;
  int settled;
  double overshoot, iae, peak_abs_u, saturated_time_s;
  int switches;
};

void write_summary(hid_t file, const std::vector<Run>& runs) {
  std::vector<SummaryRow> rows(runs.size());
  std::size_t lr = 1, lc = 1, lt = 1, lk = 1;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const Run& r = runs[i];
    SummaryRow& s = rows[i];
    std::memset(&s, 0, sizeof s);
    const std::string id = run_id(r), cs = case_name(r.step);
    std::snprintf(s.run, sizeof s.run, "%s", id.c_str());
    std::snprintf(s.controller, sizeof s.controller, "%s", name_of(r.kind));
    std::snprintf(s.controller_type, sizeof s.controller_type, "%s", type_of(r.kind));
    std::snprintf(s.case_, sizeof s.case_, "%s", cs.c_str());
    std::snprintf(s.status, sizeof s.status, "ok");
    s.step_m = r.step, s.settling_time_s = r.m.settling, s.settled = r.m.settled, s.overshoot = r.m.overshoot;
    s.iae = r.m.iae, s.peak_abs_u = r.m.peak_u, s.saturated_time_s = r.m.sat, s.switches = r.m.switches;
    lr = std::max(lr, id.size() + 1), lc = std::max(lc, std::strlen(name_of(r.kind)) + 1);
    lt = std::max(lt, std::strlen(type_of(r.kind)) + 1), lk = std::max(lk, cs.size() + 1);
  }
  // The file type: packed, strings sized to their longest value; the memory type: the struct.
  struct Member {
    const char* name;
    std::size_t off;
    hid_t mem, file;
  };
  const hid_t sr = str_type(lr), sc = str_type(lc), st = str_type(lt), sk = str_type(lk), ss = str_type(3);
  const hid_t mr = str_type(sizeof(SummaryRow::run)), mc = str_type(sizeof(SummaryRow::controller)),
              mk = str_type(sizeof(SummaryRow::case_)), ms = str_type(sizeof(SummaryRow::status));
  const Member members[] = {
      {"run", offsetof(SummaryRow, run), mr, sr},
      {"controller", offsetof(SummaryRow, controller), mc, sc},
      {"controller_type", offsetof(SummaryRow, controller_type), mc, st},
      {"case", offsetof(SummaryRow, case_), mk, sk},
      {"step_m", offsetof(SummaryRow, step_m), H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE},
      {"status", offsetof(SummaryRow, status), ms, ss},
      {"settling_time_s", offsetof(SummaryRow, settling_time_s), H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE},
      {"settled", offsetof(SummaryRow, settled), H5T_NATIVE_INT, H5T_STD_I32LE},
      {"overshoot", offsetof(SummaryRow, overshoot), H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE},
      {"iae", offsetof(SummaryRow, iae), H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE},
      {"peak_abs_u", offsetof(SummaryRow, peak_abs_u), H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE},
      {"saturated_time_s", offsetof(SummaryRow, saturated_time_s), H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE},
      {"switches", offsetof(SummaryRow, switches), H5T_NATIVE_INT, H5T_STD_I32LE}};
  std::size_t fsize = 0;
  for (const auto& m : members) fsize += H5Tget_size(m.file);
  const hid_t memt = h5id(H5Tcreate(H5T_COMPOUND, sizeof(SummaryRow)), "H5Tcreate");
  const hid_t filet = h5id(H5Tcreate(H5T_COMPOUND, fsize), "H5Tcreate");
  std::size_t off = 0;
  std::vector<std::string> fields;
  for (const auto& m : members) {
    h5check(H5Tinsert(memt, m.name, m.off, m.mem), "H5Tinsert");
    h5check(H5Tinsert(filet, m.name, off, m.file), "H5Tinsert");
    off += H5Tget_size(m.file);
    fields.push_back(m.name);
  }
  const hid_t d = dataset(file, "summary", filet, memt, {rows.size()}, rows.data());
  attr_strs(d, "fields", fields);
  attr_strs(d, "units", {"", "", "", "", "m", "", "s", "1", "1", "m*s", "m", "s", "1"});
  H5Dclose(d);
  for (const hid_t t : {sr, sc, st, sk, ss, mr, mc, mk, ms, memt, filet}) H5Tclose(t);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void fsync_path(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd >= 0) {
    if (::fsync(fd) != 0) std::perror("fsync");
    ::close(fd);
  }
}

/// The file of `pztsim run`: written as FILE.partial, fsync'ed and renamed.
void write_hdf5(const std::string& path, const Table& tab, const std::string& scenario_file,
                const std::string& scenario_text) {
  const std::string partial = path + ".partial";
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  h5check(H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V18), "H5Pset_libver_bounds");
  h5check(H5Pset_meta_block_size(fapl, 65536), "H5Pset_meta_block_size");
  const hid_t f = h5id(H5Fcreate(partial.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), "H5Fcreate");
  H5Pclose(fapl);
  attr_str(f, "software_version", "floor");
  attr_str(f, "scenario", scenario_text);
  attr_str(f, "scenario_file", scenario_file);
  attr_str(f, "created_utc", utc_now());
  attr_i32(f, "format_version", 1);
  const hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
  h5check(H5Pset_link_creation_order(gcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED), "creation order");
  const hid_t runs = group(f, "runs", gcpl);
  H5Pclose(gcpl);
  for (std::size_t i = 0; i < tab.runs.size(); ++i) {
    const Run& r = tab.runs[i];
    const hid_t g = group(runs, run_id(r).c_str());
    attr_i32(g, "index", static_cast<int>(i));
    attr_str(g, "controller", name_of(r.kind));
    attr_str(g, "controller_type", type_of(r.kind));
    attr_str(g, "case", case_name(r.step));
    attr_f64(g, "step_m", r.step);
    attr_str(g, "status", "ok");
    attr_str(g, "failure", "");
    attr_str(g, "message", "");
    attr_strs(g, "warnings", {});
    attr_str(g, "end_limit", "");
    attr_str(g, "solver", "exact");
    attr_f64(g, "wall_time_s", r.wall);
    const hsize_t n = r.t.size();
    ds_f64(g, "t", r.t, {n}, std::string("s"));
    ds_f64(g, "y", r.y, {n}, std::string("m"));
    ds_f64(g, "y_meas", r.y, {n}, std::string("m"));
    ds_f64(g, "r", r.r, {n}, std::string("m"));
    ds_f64(g, "u", r.u, {n}, std::string("m"));
    ds_i32(g, "mode", r.mode);
    ds_f64(g, "x", r.x, {n, 2}, {"m", "m/s"}, {"position", "velocity"});
    if (r.design != nullptr) {
      ds_f64(g, "xe", r.xe, {n, 2}, {"m", "m/s"}, {"position_error", "velocity_error"});
    }
    const hid_t ev = group(g, "events");
    ds_f64(ev, "t", r.ev_t, {r.ev_t.size()}, std::string("s"));
    ds_i32(ev, "from", r.ev_from);
    ds_i32(ev, "to", r.ev_to);
    H5Gclose(ev);
    if (r.design != nullptr) write_design(g, *r.design);
    write_metrics(g, r.m);
    const hid_t ss = group(g, "solver_stats");
    attr_i64(ss, "steps", r.steps);
    for (const char* z : {"rhs_evals", "jac_evals", "nonlinear_iters", "error_test_fails"}) attr_i64(ss, z, 0);
    attr_i64(ss, "root_evals", r.root_evals);
    attr_i64(ss, "restarts", r.guard_events);
    attr_i64(ss, "guard_events", r.guard_events);
    attr_i64(ss, "clock_ticks", 0);
    H5Gclose(ss);
    H5Gclose(g);
  }
  H5Gclose(runs);
  write_summary(f, tab.runs);
  h5check(H5Fclose(f), "H5Fclose");
  fsync_path(partial);
  std::filesystem::rename(partial, path);
}

std::string g10(double v) {
  if (!std::isfinite(v)) return "";
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

/// The first eleven columns of pztsim's CSV (docs/hdf5-format.md), beside the file.
void write_csv(const std::string& path, const Table& tab) {
  std::string out =
      "case,step_nm,controller,status,settled,settling_time_ms,overshoot_pct,iae_nm_ms,switches,improvement_pct,"
      "message\n";
  const std::size_t nc = kSteps.size();
  for (std::size_t i = 0; i < nc; ++i) {
    const Run& base = tab.runs[3 * nc + i];  // pid_aw
    for (std::size_t k = 0; k < kControllers.size(); ++k) {
      const Run& r = tab.runs[k * nc + i];
      std::string imp;
      if (k != 3 && r.m.settled && base.m.settled && base.m.settling > 0)
        imp = g10(100 * (base.m.settling - r.m.settling) / base.m.settling);
      out += case_name(r.step) + "," + g10(r.step * 1e9) + "," + name_of(r.kind) + ",ok," +
             std::to_string(r.m.settled) + "," + g10(r.m.settling * 1e3) + "," + g10(r.m.overshoot * 100) + "," +
             g10(r.m.iae * 1e12) + "," + std::to_string(r.m.switches) + "," + imp + ",\n";
    }
  }
  const std::string partial = path + ".partial";
  std::FILE* f = std::fopen(partial.c_str(), "wb");
  if (f == nullptr || std::fwrite(out.data(), 1, out.size(), f) != out.size() || std::fclose(f) != 0) {
    std::fprintf(stderr, "floor_paper_table1: cannot write %s\n", partial.c_str());
    std::exit(1);
  }
  std::filesystem::rename(partial, path);
}

// ------------------------------------------------------------------ main

/// pztsim's settling times (ms, NaN when not settled) from its CSV, by controller and case.
std::map<std::pair<std::string, std::string>, double> read_pztsim_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "floor_paper_table1: cannot read %s\n", path.c_str());
    std::exit(2);
  }
  std::string line;
  std::getline(in, line);
  auto split = [](const std::string& s) {  // the lines read here have no quoted commas before the columns used
    std::vector<std::string> v;
    std::string cell;
    std::istringstream is(s);
    while (std::getline(is, cell, ',')) v.push_back(cell);
    return v;
  };
  const auto head = split(line);
  auto col = [&](const char* n) {
    const auto it = std::find(head.begin(), head.end(), n);
    if (it == head.end()) {
      std::fprintf(stderr, "floor_paper_table1: %s has no column %s\n", path.c_str(), n);
      std::exit(2);
    }
    return static_cast<std::size_t>(it - head.begin());
  };
  const std::size_t cc = col("case"), ck = col("controller"), cs = col("settled"), ct = col("settling_time_ms");
  std::map<std::pair<std::string, std::string>, double> out;
  while (std::getline(in, line)) {
    const auto v = split(line);
    if (v.size() <= std::max({cc, ck, cs, ct})) continue;
    out[{v[ck], v[cc]}] = v[cs] == "1" && !v[ct].empty() ? std::strtod(v[ct].c_str(), nullptr) : NAN;
  }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int usage() {
  std::fprintf(stderr,
               "usage: floor_paper_table1 [-o FILE.h5] [--repeat N] [--json FILE] [--check PZTSIM.csv] "
               "[--scenario FILE] [-q]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  pztsim::bench::keep_freed_memory();  // as the benchmarks do (bench/warm_heap.hpp)
  std::string out = "results/floor_paper_table1.h5", json, check;
  std::string scenario = std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples/paper_table1.yaml";
  int repeat = 1;
  bool quiet = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool more = i + 1 < argc;
    if (a == "-o" && more)
      out = argv[++i];
    else if (a == "--repeat" && more)
      repeat = std::max(1, std::atoi(argv[++i]));
    else if (a == "--json" && more)
      json = argv[++i];
    else if (a == "--check" && more)
      check = argv[++i];
    else if (a == "--scenario" && more)
      scenario = argv[++i];
    else if (a == "-q")
      quiet = true;
    else
      return usage();
  }
  const std::filesystem::path outp(out);
  if (outp.has_parent_path()) std::filesystem::create_directories(outp.parent_path());
  const std::string csv = (outp.parent_path() / outp.stem()).string() + ".csv";

  std::map<std::pair<std::string, std::string>, double> ref;  // read first: a bad path fails before any run
  if (!check.empty()) ref = read_pztsim_csv(check);
  std::vector<double> times, cpu, cpu_table, t_design, t_sim, t_write;
  Table tab;
  for (int k = 0; k < repeat; ++k) {
    const double c0 = cpu_now();
    const double t0 = now();
    run_table(tab);
    const double t1 = now();
    cpu_table.push_back(cpu_now() - c0);
    write_hdf5(out, tab, scenario, read_text(scenario));
    write_csv(csv, tab);
    const double t2 = now();
    times.push_back(t2 - t0);
    cpu.push_back(cpu_now() - c0);
    t_design.push_back(tab.t_design), t_sim.push_back(tab.t_sim), t_write.push_back(t2 - t1);
  }
  const std::size_t nr = tab.runs.size();
  const double med = median(times);

  int bad = 0;
  double max_rel = 0;
  for (const Run& r : tab.runs) {
    const double mine = r.m.settling * 1e3;
    std::string verdict;
    double theirs = NAN;
    if (!check.empty()) {
      const auto it = ref.find({name_of(r.kind), case_name(r.step)});
      const bool found = it != ref.end();
      theirs = found ? it->second : NAN;
      bool same;
      if (std::isnan(mine) || std::isnan(theirs)) {
        same = found && std::isnan(mine) && std::isnan(theirs);
      } else {
        const double rel = std::abs(mine - theirs) / std::abs(theirs);
        max_rel = std::max(max_rel, rel);
        same = rel <= 0.01;
      }
      bad += !same;
      verdict = same ? "ok" : "DIFFERS";
    }
    if (!quiet) {
      std::printf("%-7s %-13s ts %9s ms  sw %d  %3zu samples  %7.1f us", name_of(r.kind), case_name(r.step).c_str(),
                  std::isnan(mine) ? "-" : g10(mine).c_str(), r.m.switches, r.t.size(), r.wall * 1e6);
      if (!check.empty())
        std::printf("  pztsim %9s ms  %s", std::isnan(theirs) ? "-" : g10(theirs).c_str(), verdict.c_str());
      std::printf("\n");
    }
  }
  std::printf(
      "floor: %zu runs, whole table median %.3f ms over %d (min %.3f ms): %.1f us per run "
      "(designs %.3f ms, runs %.3f ms, HDF5 + CSV %.3f ms); CPU time median %.3f ms (designs and runs %.3f ms)\n",
      nr, med * 1e3, repeat, *std::min_element(times.begin(), times.end()) * 1e3, med / static_cast<double>(nr) * 1e6,
      median(t_design) * 1e3, median(t_sim) * 1e3, median(t_write) * 1e3, median(cpu) * 1e3, median(cpu_table) * 1e3);
  if (!check.empty())
    std::printf("check against %s: %s, max relative settling difference %.3g\n", check.c_str(),
                bad ? "DIFFERS" : "all within 1 %", max_rel);
  if (!json.empty()) {
    std::FILE* f = std::fopen(json.c_str(), "w");
    if (f == nullptr) {
      std::fprintf(stderr, "floor_paper_table1: cannot write %s\n", json.c_str());
      return 1;
    }
    std::fprintf(f, "{\"peer\":\"floor\",\"workload\":\"paper_table1\",\"median_s\":%.9g,\"per_run_s\":%.9g,", med,
                 med / static_cast<double>(nr));
    std::fprintf(f, "\"times_s\":[");
    for (std::size_t i = 0; i < times.size(); ++i) std::fprintf(f, "%s%.9g", i ? "," : "", times[i]);
    std::fprintf(f, "],\"repeat\":%d,\"runs\":%zu,\"checked\":%s,", repeat, nr, check.empty() ? "false" : "true");
    if (check.empty())
      std::fprintf(f, "\"check_passed\":null,\"max_rel_settling_diff\":null,");
    else
      std::fprintf(f, "\"check_passed\":%s,\"max_rel_settling_diff\":%.9g,", bad ? "false" : "true", max_rel);
    std::fprintf(f, "\"design_median_s\":%.9g,\"sim_median_s\":%.9g,\"write_median_s\":%.9g,", median(t_design),
                 median(t_sim), median(t_write));
    std::fprintf(f, "\"table_cpu_median_s\":%.9g,\"cpu_median_s\":%.9g,\"cpu_times_s\":[", median(cpu_table),
                 median(cpu));
    for (std::size_t i = 0; i < cpu.size(); ++i) std::fprintf(f, "%s%.9g", i ? "," : "", cpu[i]);
    std::fprintf(f, "]}\n");
    std::fclose(f);
  }
  return bad ? 1 : 0;
}
