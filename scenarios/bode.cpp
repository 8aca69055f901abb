#include "scenarios/bode.hpp"

#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>

#include <Eigen/LU>

#include "core/linearize.hpp"
#include "core/sweep.hpp"
#include "models/paper_plants.hpp"
#include "models/waveform.hpp"
#include "scenarios/block_factories.hpp"

namespace pztsim::scenario {

namespace {

constexpr double kPi = std::numbers::pi;

double to_deg(double rad) { return rad * 180.0 / kPi; }

/// Phases (rad) unwrapped along the list, the first in (−π, π].
std::vector<double> unwrap_deg(const std::vector<std::complex<double>>& g) {
  std::vector<double> out;
  double prev = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    double p = std::arg(g[i]);
    if (i > 0) {
      while (p - prev > kPi) p -= 2 * kPi;
      while (p - prev < -kPi) p += 2 * kPi;
    }
    out.push_back(p);
    prev = p;
  }
  for (auto& p : out) p = to_deg(p);
  return out;
}

output::FrequencyCurve curve(const std::vector<double>& f, const std::vector<std::complex<double>>& g,
                             std::string description) {
  output::FrequencyCurve c;
  c.f_hz = f;
  for (const auto& z : g) c.mag_db.push_back(20 * std::log10(std::abs(z)));
  c.phase_deg = unwrap_deg(g);
  c.description = std::move(description);
  return c;
}

/// Model (1) as a continuous phase (a sum of arctangents, no wrapping), degrees.
double model1_phase_deg(double w) { return -to_deg(2 * std::atan(w * kPaperTau0) + 3 * std::atan(w * kPaperTau1)); }
double model1_db(double w) {
  return -20 * std::log10((1 + std::pow(w * kPaperTau0, 2)) * std::pow(1 + std::pow(w * kPaperTau1, 2), 1.5));
}

/// The linearised value at f by interpolation in log f of a dense curve.
double interp_log(const std::vector<double>& f, const std::vector<double>& y, double x) {
  if (x <= f.front()) return y.front();
  if (x >= f.back()) return y.back();
  std::size_t i = 1;
  while (f[i] < x) ++i;
  const double a = (std::log(x) - std::log(f[i - 1])) / (std::log(f[i]) - std::log(f[i - 1]));
  return y[i - 1] + a * (y[i] - y[i - 1]);
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double db_of(const LinearModel& lin, double f_hz) { return 20 * std::log10(std::abs(lin.response(2 * kPi * f_hz))); }

/// 20 log10 |G(0)|, or NaN with a note when there is no finite, nonzero DC gain.
/// G(0) = D − C A⁻¹ B when A is invertible. A singular A need not mean a pole of G at
/// s = 0: a stage_chain at rest has a line of equilibria (the Bouc-Wen memory h with
/// the amplifier voltage that holds it) that the input does not move, so its G(s) is
/// finite at 0. Then G(0) is the limit of G(jω) as ω → 0, followed from 2π f_min down
/// by decades until it changes by less than 1e-9 (relative) over one, at most 12.
double dc_gain_db(const LinearModel& lin, double f_min, double peak_db, std::string& note) {
  double g0 = std::abs(lin.D(0, 0));
  if (lin.A.rows() > 0) {
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(lin.A);
    if (lu.isInvertible()) {
      g0 = std::abs(lin.D(0, 0) - (lin.C * lu.solve(lin.B))(0, 0));
    } else {
      double w = 2 * kPi * f_min;
      std::complex<double> prev = lin.response(w);
      double ratio = 1;
      bool settled = false;
      for (int k = 0; k < 12 && !settled; ++k) {
        w /= 10;
        const std::complex<double> g = lin.response(w);
        settled = std::abs(g - prev) <= 1e-9 * std::abs(g);
        ratio = std::abs(g) / std::abs(prev);
        prev = g;
      }
      if (!settled) {
        note = ratio > 5     ? "no finite DC gain (a pole at s = 0)"
               : ratio < 0.2 ? "DC gain 0 (a zero at s = 0)"
                             : "DC gain not resolved (|G| still changes below f_min * 1e-12)";
        return kNaN;
      }
      g0 = std::abs(prev);
    }
  }
  const double g0_db = 20 * std::log10(g0);
  // Central differences leave a true zero at s = 0 as a residue of ~1e-10.
  if (!std::isfinite(g0_db) || g0_db < peak_db - 120) {
    note = "DC gain 0 (more than 120 dB below the peak: a zero at s = 0)";
    return kNaN;
  }
  return g0_db;
}

PlantFigures plant_figures(const LinearModel& lin, const std::vector<double>& f, const std::vector<double>& mag_db) {
  PlantFigures p;
  // Peak: the largest grid value, refined between its neighbours.
  std::size_t k = 0;
  for (std::size_t i = 1; i < f.size(); ++i)
    if (mag_db[i] > mag_db[k]) k = i;
  p.peak_db = mag_db[k];
  p.peak_hz = f[k];
  if (k > 0 && k + 1 < f.size()) {
    const double inv_phi = (std::sqrt(5.0) - 1) / 2;
    double a = std::log(f[k - 1]), b = std::log(f[k + 1]);
    double c = b - inv_phi * (b - a), d = a + inv_phi * (b - a);
    double gc = db_of(lin, std::exp(c)), gd = db_of(lin, std::exp(d));
    for (int it = 0; it < 100 && b - a > 1e-13; ++it) {
      if (gc > gd) {
        b = d, d = c, gd = gc;
        c = b - inv_phi * (b - a), gc = db_of(lin, std::exp(c));
      } else {
        a = c, c = d, gc = gd;
        d = a + inv_phi * (b - a), gd = db_of(lin, std::exp(d));
      }
    }
    const double x = (a + b) / 2, gx = db_of(lin, std::exp(x));
    if (gx > p.peak_db) p.peak_db = gx, p.peak_hz = std::exp(x);
  }

  p.dc_gain_db = dc_gain_db(lin, f.front(), p.peak_db, p.dc_note);
  p.bandwidth_hz = kNaN;
  if (std::isnan(p.dc_gain_db)) return p;
  const double level = p.dc_gain_db - 20 * std::log10(std::sqrt(2.0));
  std::size_t i = 0;
  while (i < f.size() && mag_db[i] >= level) ++i;
  if (i == f.size()) {
    p.bandwidth_note = "above f_max";
  } else if (i == 0) {
    p.bandwidth_note = "below f_min";
  } else {
    double a = std::log(f[i - 1]), b = std::log(f[i]);  // |G| >= level at a, < level at b
    for (int it = 0; it < 200 && b - a > 1e-14; ++it) {
      const double m = (a + b) / 2;
      (db_of(lin, std::exp(m)) >= level ? a : b) = m;
    }
    p.bandwidth_hz = std::exp((a + b) / 2);
  }
  return p;
}

}  // namespace

BodeResult compute_bode(const Scenario& s, const std::function<void(std::size_t, std::size_t)>& progress) {
  const BodeSpec& b = s.bode;
  BodeResult out;
  auto& rec = out.record;

  // Linearised at rest.
  const PlantAtRest at_rest = linearize_plant_at_rest(s);
  const AnalysisPorts& ports = at_rest.ports;
  const SignalRef out_ref = at_rest.output;
  const LinearModel& lin = at_rest.model;
  const std::vector<double> f = log_spaced_frequencies(b.f_min, b.f_max, b.points);
  std::vector<std::complex<double>> g;
  g.reserve(f.size());
  for (double fi : f) g.push_back(lin.response(2 * kPi * fi));
  rec.input = ports.in_block + "." + ports.in_port + " (m)";
  rec.output = ports.out_block + "." + ports.out_port + " (m)";
  rec.operating_point = "rest: all states 0 at t = 0, modes at their initial values";
  rec.reference = s.bode.reference;
  rec.linearized = curve(
      f, g, "numerical linearisation (central differences) of the " + s.plant.type + " plant at the operating point");
  rec.linearized.description += ", " + std::to_string(lin.A.rows()) + " states";

  auto& sm = out.summary;
  sm.plant_type = s.plant.type;
  sm.plant = plant_figures(lin, f, rec.linearized.mag_db);
  sm.reference_plant1 = b.reference == "plant1";
  sm.sweep = b.sweep;

  if (sm.reference_plant1) {
    rec.model1.f_hz = f;
    for (double fi : f) {
      rec.model1.mag_db.push_back(model1_db(2 * kPi * fi));
      rec.model1.phase_deg.push_back(model1_phase_deg(2 * kPi * fi));
    }
    rec.model1.description = "the paper's plant (1): 1/((tau0 s + 1)^2 (tau1 s + 1)^3), tau0 = 0.8 ms, tau1 = 32 us";
    // Continuous phase: shift the linearised curve by whole turns to start near (1).
    const double turns = std::round((rec.linearized.phase_deg.front() - rec.model1.phase_deg.front()) / 360.0);
    for (auto& p : rec.linearized.phase_deg) p -= 360.0 * turns;
    for (std::size_t i = 0; i < f.size(); ++i) {
      const double ddb = std::abs(rec.linearized.mag_db[i] - rec.model1.mag_db[i]);
      const double ddeg = std::abs(rec.linearized.phase_deg[i] - rec.model1.phase_deg[i]);
      if (f[i] <= 2000.0 * (1 + 1e-12) && ddb > sm.max_db_vs_model1) sm.max_db_vs_model1 = ddb, sm.max_db_f = f[i];
      if (f[i] <= 1000.0 * (1 + 1e-12) && ddeg > sm.max_deg_vs_model1) sm.max_deg_vs_model1 = ddeg, sm.max_deg_f = f[i];
    }
  }

  if (b.sweep) {
    SweepOptions so;
    so.frequencies_hz = log_spaced_frequencies(b.f_min, b.sweep_f_max, b.sweep_points);
    so.amplitude = b.amplitude;
    so.drive_unit = "m";
    so.settle_periods = b.settle_periods;
    so.settle_time_min_s = b.settle_time;
    so.measure_periods = b.measure_periods;
    so.samples_per_period = b.samples_per_period;
    SolverOptions solver;
    solver.method = s.solver.type;
    solver.rtol = s.solver.rtol;
    solver.atol_scale = s.solver.atol_scale;
    solver.max_steps = s.solver.max_steps;
    if (solver.method == SolverMethod::exact) {
      // The sweep's drive is a sine, which is not affine between events: the exact
      // solver does not take it, so the sweep of a scenario with solver.type exact runs
      // on CVODE at rtol 1e-10, atol_scale 1e-9 (docs/scenario-format.md, solver).
      solver.method = SolverMethod::cvode;
      solver.rtol = 1e-10;
      solver.atol_scale = 1e-9;
    }
    const auto build = [&](const SineParams& drive) {
      Diagram d;
      d.add(std::make_shared<Sine>("cmd", drive));
      const AnalysisPorts p = add_plant_for_analysis(s, d);
      d.connect("cmd", "y", p.in_block, p.in_port);
      d.finalize();
      return d;
    };
    const auto pts = sine_sweep(build, out_ref, so, solver, progress);
    std::vector<std::complex<double>> gs;
    for (const auto& p : pts) {
      rec.sweep.f_hz.push_back(p.f_hz);
      rec.sweep.mag_db.push_back(p.mag_db);
      rec.sweep.phase_deg.push_back(p.phase_deg);
      rec.sweep.residual.push_back(p.residual);
      sm.max_sweep_residual = std::max(sm.max_sweep_residual, p.residual);
    }
    const double t2 =
        std::round((rec.sweep.phase_deg.front() - interp_log(f, rec.linearized.phase_deg, pts.front().f_hz)) / 360.0);
    for (auto& p : rec.sweep.phase_deg) p -= 360.0 * t2;
    rec.sweep.description = "simulated sine sweep of the nonlinear plant, amplitude " + format_number(b.amplitude) +
                            " m about 0, from rest";
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const double fi = pts[i].f_hz;
      // Against the exact linearised response at the sweep frequency (not interpolated).
      const std::complex<double> gl = lin.response(2 * kPi * fi);
      const double ddb = std::abs(rec.sweep.mag_db[i] - 20 * std::log10(std::abs(gl)));
      double ddeg = std::abs(std::arg(pts[i].response / gl)) * 180.0 / kPi;
      if (ddb > sm.max_db_sweep_vs_lin) sm.max_db_sweep_vs_lin = ddb, sm.max_db_sweep_f = fi;
      if (ddeg > sm.max_deg_sweep_vs_lin) sm.max_deg_sweep_vs_lin = ddeg, sm.max_deg_sweep_f = fi;
    }
  }
  rec.numbers.clear();
  if (!std::isnan(sm.plant.dc_gain_db)) rec.numbers.push_back({"dc_gain_db", sm.plant.dc_gain_db});
  if (!std::isnan(sm.plant.bandwidth_hz)) rec.numbers.push_back({"bandwidth_3db_hz", sm.plant.bandwidth_hz});
  rec.numbers.push_back({"peak_db", sm.plant.peak_db});
  rec.numbers.push_back({"peak_hz", sm.plant.peak_hz});
  if (sm.reference_plant1) {
    rec.numbers.push_back({"max_db_linearized_vs_model1_to_2kHz", sm.max_db_vs_model1});
    rec.numbers.push_back({"max_deg_linearized_vs_model1_to_1kHz", sm.max_deg_vs_model1});
  }
  if (b.sweep) {
    rec.numbers.push_back({"sweep_amplitude_m", b.amplitude});
    rec.numbers.push_back({"max_db_sweep_vs_linearized", sm.max_db_sweep_vs_lin});
    rec.numbers.push_back({"max_deg_sweep_vs_linearized", sm.max_deg_sweep_vs_lin});
    rec.numbers.push_back({"max_sweep_residual", sm.max_sweep_residual});
  }
  return out;
}

/// %.3f of a level in dB, without the sign of a value that rounds to 0.
std::string db3(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return std::string(buf) == "-0.000" ? "0.000" : buf;
}

std::string format_bode_summary(const BodeSummary& m, const BodeSpec& b) {
  char buf[512];
  std::string out = "plant " + m.plant_type + ", linearised: ";
  const PlantFigures& p = m.plant;
  if (std::isnan(p.dc_gain_db)) {
    out += p.dc_note;
  } else {
    out += "DC gain " + db3(p.dc_gain_db) + " dB, -3 dB bandwidth ";
    if (!std::isnan(p.bandwidth_hz))
      std::snprintf(buf, sizeof buf, "%.1f Hz", p.bandwidth_hz);
    else if (p.bandwidth_note == "above f_max")
      std::snprintf(buf, sizeof buf, "above f_max = %s Hz", format_number(b.f_max).c_str());
    else
      std::snprintf(buf, sizeof buf, "below f_min = %s Hz", format_number(b.f_min).c_str());
    out += buf;
  }
  std::snprintf(buf, sizeof buf, " dB at %.1f Hz\n", p.peak_hz);
  out += ", peak " + db3(p.peak_db) + buf;
  if (m.reference_plant1) {
    std::snprintf(buf, sizeof buf,
                  "linearised vs (1): max |dmag| = %.3f dB at %.1f Hz (up to 2 kHz), max |dphase| = %.2f deg at "
                  "%.1f Hz (up to 1 kHz)\n",
                  m.max_db_vs_model1, m.max_db_f, m.max_deg_vs_model1, m.max_deg_f);
    out += buf;
  }
  if (m.sweep) {
    std::snprintf(buf, sizeof buf,
                  "sweep vs linearised: max |dmag| = %.3f dB at %.1f Hz, max |dphase| = %.2f deg at %.1f Hz, "
                  "max residual %.3g\n",
                  m.max_db_sweep_vs_lin, m.max_db_sweep_f, m.max_deg_sweep_vs_lin, m.max_deg_sweep_f,
                  m.max_sweep_residual);
    out += buf;
  }
  return out;
}

}  // namespace pztsim::scenario
