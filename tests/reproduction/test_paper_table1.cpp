// The paper's Table-1 loop (scenarios/examples/paper_table1.yaml) against an
// independent simulation: the piecewise-affine closed loop solved exactly with the
// matrix exponential (tests/reproduction/piecewise_affine.hpp). NSC settling times
// must agree within 2 %, NSC and PID-(53) trajectories within 1 nm.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "scenarios/loader.hpp"
#include "scenarios/runner.hpp"
#include "tests/reproduction/nsc_piecewise.hpp"
#include "tests/reproduction/piecewise_affine.hpp"

namespace test_paper_table1 {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;
using namespace pztsim::reference;

namespace {

const scenario::Scenario& paper() {
  static const scenario::Scenario s =
      scenario::load_scenario(std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples/paper_table1.yaml");
  return s;
}

const scenario::ControllerSpec& controller(const std::string& type) {
  for (const auto& c : paper().controllers)
    if (c.type == type) return c;
  throw std::runtime_error("no controller of type " + type);
}

/// Grid samples of a trace (the second of two equal times is an event's "after").
std::vector<std::size_t> grid_rows(const output::Trace& tr, double dt) {
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < tr.size(); ++i) {
    const double k = std::round(tr.t[i] / dt);
    if (std::abs(tr.t[i] - k * dt) < 1e-12 && (rows.empty() || tr.t[rows.back()] != tr.t[i])) rows.push_back(i);
  }
  return rows;
}

TEST(PaperTable1, NscMatchesAnExactPiecewiseSolution) {
  const auto& s = paper();
  const auto& c = controller("nsc");
  ASSERT_EQ(c.nsc.timing, "continuous");
  ASSERT_EQ(c.nsc.state_source, "exact");
  ASSERT_EQ(s.plant.type, "model35");
  for (const auto& k : s.cases) {
    const auto design = scenario::design_for(s, c, k);
    const auto model = scenario::design_model_of(c.nsc);
    const auto rec = scenario::run_one(s, c, k);
    ASSERT_EQ(rec.status, "ok") << rec.message;

    ExactSolver ref(nsc_loop(design, model.A, model.B), 0.25e-6);
    const auto exact = ref.run(design.x0, nsc_initial_mode(design), s.duration, s.output.grid);

    const auto rows = grid_rows(rec.trace, s.output.grid);
    ASSERT_EQ(rows.size(), exact.size()) << k.name;
    double worst = 0;
    std::vector<double> t, e;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const double y_ref = exact[i].x[0] + design.x_r[0];
      worst = std::max(worst, std::abs(rec.trace.y[rows[i]] - y_ref));
      t.push_back(exact[i].t);
      e.push_back(y_ref - k.step);
    }
    EXPECT_LT(worst, 1e-9) << k.name << ": worst |y − y_exact| = " << worst << " m";
    std::cout << "  " << c.name << " " << k.name << ": worst |y - y_exact| = " << worst << " m\n";

    // Level switches at the same instants.
    int level_switches = 0;
    for (const auto& sw : ref.switches) level_switches += (sw.from / 3 != sw.to / 3);
    ASSERT_EQ(static_cast<int>(rec.events.size()), level_switches) << k.name;
    std::size_t j = 0;
    for (const auto& sw : ref.switches) {
      if (sw.from / 3 == sw.to / 3) continue;
      EXPECT_NEAR(rec.events[j].t, sw.t, 1e-9) << k.name;
      EXPECT_EQ(rec.events[j].to, sw.to / 3);
      ++j;
    }

    // Settling time on a fine exact grid, against the run's metric.
    ExactSolver fine(nsc_loop(design, model.A, model.B), 0.25e-6);
    const auto dense = fine.run(design.x0, nsc_initial_mode(design), s.duration, 1e-6);
    std::vector<double> tf, ef;
    for (const auto& smp : dense) {
      tf.push_back(smp.t);
      ef.push_back(smp.x[0] + design.x_r[0] - k.step);
    }
    const double ts_exact = settling_time(tf, ef, s.settle_band);
    ASSERT_TRUE(std::isfinite(ts_exact)) << k.name;
    ASSERT_TRUE(rec.metrics.settled) << k.name;
    EXPECT_NEAR(rec.metrics.settling_time_s, ts_exact, 0.02 * ts_exact) << k.name;
    std::cout << "  nsc " << k.name << ": settling " << rec.metrics.settling_time_s << " s, exact "
              << ts_exact << " s\n";
  }
}

TEST(PaperTable1, Pid53MatchesAnExactPiecewiseSolution) {
  const auto& s = paper();
  const auto& c = controller("pid");
  ASSERT_EQ(c.pid.timing, PidTiming::Continuous);
  const auto m = nsc::companion_model(s.plant.model35.a1, s.plant.model35.a2, s.plant.model35.b_tilde);
  const double kp = c.pid.kp, ki = c.pid.ki, kd = c.pid.kd, tf = c.pid.tf, ub = s.plant.u_bar;
  for (const auto& k : s.cases) {
    const double yr = k.step;
    // X = [x1, x2, z, w]; u = cX + d0.
    Eigen::RowVector4d cu(-kp - kd / tf, 0, ki, -kd / tf);
    const double d0 = (kp + kd / tf) * yr;
    PiecewiseAffine p;
    p.dynamics = [=](int sat, Eigen::MatrixXd& F, Eigen::VectorXd& f) {
      F = Eigen::MatrixXd::Zero(4, 4);
      f = Eigen::VectorXd::Zero(4);
      F.topLeftCorner(2, 2) = m.A;
      F(2, 0) = -1;
      f[2] = yr;
      F(3, 0) = -1 / tf;
      F(3, 3) = -1 / tf;
      f[3] = yr / tf;
      if (sat == 1) {
        F.row(1) += m.B[1] * cu;
        f[1] += m.B[1] * d0;
      } else {
        f[1] += m.B[1] * ub * (sat == 2 ? 1.0 : -1.0);
      }
    };
    // mode 0: clipped low, 1: linear, 2: clipped high
    p.guards = [=](int, const Eigen::VectorXd& x) {
      const double u = cu.dot(x) + d0;
      Eigen::VectorXd g(2);
      g << u - ub, u + ub;
      return g;
    };
    p.next_mode = [](int mode, int g, const Eigen::VectorXd&) {
      if (g == 0) return mode == 1 ? 2 : 1;
      return mode == 1 ? 0 : 1;
    };
    const double u0 = d0;
    const int mode0 = u0 > ub ? 2 : (u0 < -ub ? 0 : 1);
    ExactSolver ref(p, 0.25e-6);
    const auto exact = ref.run(Eigen::Vector4d::Zero(), mode0, s.duration, s.output.grid);
    const auto rec = scenario::run_one(s, c, k);
    ASSERT_EQ(rec.status, "ok") << rec.message;
    const auto rows = grid_rows(rec.trace, s.output.grid);
    ASSERT_EQ(rows.size(), exact.size()) << k.name;
    double worst = 0;
    for (std::size_t i = 0; i < rows.size(); ++i)
      worst = std::max(worst, std::abs(rec.trace.y[rows[i]] - exact[i].x[0]));
    EXPECT_LT(worst, 1e-9) << k.name << ": worst |y − y_exact| = " << worst << " m";
    std::cout << "  " << c.name << " " << k.name << ": worst |y - y_exact| = " << worst << " m\n";
  }
}

}  // namespace

}  // namespace test_paper_table1
