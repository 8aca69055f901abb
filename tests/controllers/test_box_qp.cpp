// Tests of the dual active-set QP solver (controllers/box_qp.hpp) against
// independent references: COIN-OR CLP's quadratic primal simplex on random
// problems (box only and box + general rows), the KKT conditions checked by hand
// from z and the multipliers alone, and problems whose answer is known in closed
// form (infeasible data, equality bounds, an inactive box).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "controllers/box_qp.hpp"
#include "controllers/clp_qp_reference.hpp"

namespace test_box_qp {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using pztsim::BoxQp;
using pztsim::BoxQpActiveSet;
using pztsim::BoxQpOptions;
using pztsim::BoxQpResult;
using pztsim::BoxQpStatus;
using pztsim::test::ClpAnswer;
using pztsim::test::objective;
using pztsim::test::solve_with_clp;
using Problem = pztsim::test::QpProblem;

constexpr double kInf = std::numeric_limits<double>::infinity();

/// The KKT conditions of the solution from z and the signed multipliers alone:
///   stationarity  H z + g + y_box + Gᵀ y_rows = 0,
///   feasibility   lo ≤ z ≤ hi, lo_G ≤ G z ≤ hi_G,
///   dual sign and complementarity: y_i > 0 only at the upper side, y_i < 0 only at
///   the lower side,
/// each relative to the size of its terms (tol).
::testing::AssertionResult kkt_holds(const Problem& p, const BoxQpResult& r, double tol) {
  const VectorXd z = r.z;
  const VectorXd Hz = p.H * z;
  VectorXd grad = Hz + p.g + r.y_box;
  if (p.G.rows() > 0) grad += p.G.transpose() * r.y_rows;
  const double scale = Hz.cwiseAbs().maxCoeff() + p.g.cwiseAbs().maxCoeff() + r.y_box.cwiseAbs().maxCoeff() +
                       (p.G.rows() > 0 ? (p.G.transpose() * r.y_rows).cwiseAbs().maxCoeff() : 0.0) + 1e-300;
  if (grad.cwiseAbs().maxCoeff() > tol * scale)
    return ::testing::AssertionFailure() << "stationarity residual " << grad.cwiseAbs().maxCoeff() << " vs scale "
                                         << scale;
  const auto check_side = [&](double v, double l, double h, double y, const char* what,
                              Eigen::Index i) -> ::testing::AssertionResult {
    const double s =
        tol * (std::abs(v) + (std::isfinite(l) ? std::abs(l) : 0.0) + (std::isfinite(h) ? std::abs(h) : 0.0) + 1e-300);
    if (v < l - s || v > h + s)
      return ::testing::AssertionFailure() << what << " " << i << " = " << v << " outside [" << l << ", " << h << "]";
    if (y > 0.0 && !(std::abs(v - h) <= s))
      return ::testing::AssertionFailure()
             << what << " " << i << ": multiplier " << y << " > 0 but " << v << " is not at the upper side " << h;
    if (y < 0.0 && !(std::abs(v - l) <= s))
      return ::testing::AssertionFailure()
             << what << " " << i << ": multiplier " << y << " < 0 but " << v << " is not at the lower side " << l;
    return ::testing::AssertionSuccess();
  };
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    auto ok = check_side(z[i], p.lo[i], p.hi[i], r.y_box[i], "z", i);
    if (!ok) return ok;
  }
  if (p.G.rows() > 0) {
    const VectorXd Gz = p.G * z;
    for (Eigen::Index i = 0; i < Gz.size(); ++i) {
      auto ok = check_side(Gz[i], p.lo_G[i], p.hi_G[i], r.y_rows[i], "row", i);
      if (!ok) return ok;
    }
  }
  return ::testing::AssertionSuccess();
}

/// A random problem of size n with m rows: H = MᵀM/n + αI (condition up to ~1e4),
/// g of order 1, a box around a point z_f that the rows also contain (so the problem
/// is feasible), its half-widths drawn small enough that many bounds bind; some
/// sides infinite, some rows equalities.
Problem random_problem(std::mt19937_64& rng, int n, int m, double width) {
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  Problem p;
  MatrixXd M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = nd(rng);
  p.H = M.transpose() * M / n + (1e-4 + ud(rng)) * MatrixXd::Identity(n, n);
  p.H = 0.5 * (p.H + p.H.transpose());
  p.g.resize(n);
  for (int i = 0; i < n; ++i) p.g[i] = 3.0 * nd(rng);
  VectorXd zf(n);
  for (int i = 0; i < n; ++i) zf[i] = 0.3 * nd(rng);
  p.lo.resize(n);
  p.hi.resize(n);
  for (int i = 0; i < n; ++i) {
    p.lo[i] = zf[i] - width * ud(rng);
    p.hi[i] = zf[i] + width * ud(rng);
    const double u = ud(rng);
    if (u < 0.1)
      p.lo[i] = -kInf;
    else if (u < 0.2)
      p.hi[i] = kInf;
  }
  p.G.resize(m, n);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) p.G(i, j) = ud(rng) < 0.5 ? nd(rng) : 0.0;
  for (int i = 0; i < m; ++i) p.G(i, i % n) += 1.0;  // no zero rows
  const VectorXd Gz = p.G * zf;
  p.lo_G.resize(m);
  p.hi_G.resize(m);
  for (int i = 0; i < m; ++i) {
    const double u = ud(rng);
    p.lo_G[i] = Gz[i] - width * ud(rng);
    p.hi_G[i] = Gz[i] + width * ud(rng);
    if (u < 0.1)
      p.lo_G[i] = p.hi_G[i] = Gz[i];  // equality row
    else if (u < 0.2)
      p.lo_G[i] = -kInf;
  }
  return p;
}

struct Tally {
  int problems = 0, active = 0;
  double worst_obj = 0.0, worst_z = 0.0;
};

void compare_with_clp(const Problem& p, Tally& t) {
  BoxQp qp(p.H, p.G);
  BoxQpResult r = qp.make_result();
  const BoxQpStatus st = p.G.rows() > 0 ? qp.solve(p.g, p.lo, p.hi, p.lo_G, p.hi_G, r) : qp.solve(p.g, p.lo, p.hi, r);
  ASSERT_EQ(st, BoxQpStatus::Optimal) << "n = " << p.H.rows() << ", m = " << p.G.rows();
  EXPECT_TRUE(kkt_holds(p, r, 1e-9)) << "n = " << p.H.rows() << ", m = " << p.G.rows();
  EXPECT_EQ(r.active_count, r.active.count());
  const ClpAnswer c = solve_with_clp(p);
  ASSERT_EQ(c.status, 0) << "CLP did not solve n = " << p.H.rows() << ", m = " << p.G.rows();
  // The objective of each answer recomputed here, not taken from either solver.
  const double fo = objective(p, r.z), fc = objective(p, c.z);
  const double zs = std::max(1.0, c.z.cwiseAbs().maxCoeff());
  const double dobj = std::abs(fo - fc) / std::max(1.0, std::abs(fc));
  const double dz = (r.z - c.z).cwiseAbs().maxCoeff() / zs;
  EXPECT_NEAR(r.objective, fo, 1e-12 * std::max(1.0, std::abs(fo)));
  // The QP is strictly convex: one minimiser. CLP's optimum is accurate to its
  // tolerances (1e-10 primal and dual), which bounds the agreement.
  EXPECT_LE(dobj, 1e-9) << "n = " << p.H.rows() << ", m = " << p.G.rows() << ": ours " << fo << ", CLP " << fc;
  EXPECT_LE(dz, 1e-8) << "n = " << p.H.rows() << ", m = " << p.G.rows();
  // Ours is never worse than CLP's beyond rounding (CLP's point is feasible to its tolerance).
  EXPECT_LE(fo, fc + 1e-9 * std::max(1.0, std::abs(fc)));
  ++t.problems;
  t.active += r.active_count;
  t.worst_obj = std::max(t.worst_obj, dobj);
  t.worst_z = std::max(t.worst_z, dz);
}

TEST(BoxQp, AgreesWithClpOnRandomBoxProblems) {
  std::mt19937_64 rng(20240611);
  Tally t;
  for (int k = 0; k < 120; ++k) {
    const int n = 2 + k % 39;                      // 2 … 40
    const double width = k % 3 == 0 ? 0.02 : 0.5;  // a third with nearly every bound binding
    compare_with_clp(random_problem(rng, n, 0, width), t);
  }
  std::printf(
      "[ box only ] %d problems, %d active bounds in all; worst relative objective difference %.3g, "
      "worst z difference %.3g\n",
      t.problems, t.active, t.worst_obj, t.worst_z);
  EXPECT_EQ(t.problems, 120);
  EXPECT_GT(t.active, 120 * 5);  // many bounds bind: the test is not about the unconstrained case
}

TEST(BoxQp, AgreesWithClpOnRandomProblemsWithRows) {
  std::mt19937_64 rng(19830101);
  Tally t;
  for (int k = 0; k < 120; ++k) {
    const int n = 2 + k % 39;
    const int m = 1 + (k * 7) % (2 * n);  // up to 2n rows
    const double width = k % 3 == 0 ? 0.02 : 0.5;
    compare_with_clp(random_problem(rng, n, m, width), t);
  }
  std::printf(
      "[ box + rows ] %d problems, %d active constraints in all; worst relative objective difference %.3g, "
      "worst z difference %.3g\n",
      t.problems, t.active, t.worst_obj, t.worst_z);
  EXPECT_EQ(t.problems, 120);
  EXPECT_GT(t.active, 120 * 5);
}

// Warm starts from the optimal active set, from a perturbed one and from one that
// marks every bound: the same minimiser (the QP is strictly convex), and from the
// optimal set no step is needed.
TEST(BoxQp, WarmStartGivesTheSameSolution) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> side(-1, 1);
  for (int k = 0; k < 40; ++k) {
    const int n = 3 + k % 30;
    const int m = k % 2 == 0 ? 0 : 1 + k % n;
    const Problem p = random_problem(rng, n, m, k % 2 == 0 ? 0.05 : 0.4);
    BoxQp qp(p.H, p.G);
    BoxQpResult cold = qp.make_result(), warm = qp.make_result();
    ASSERT_EQ(qp.solve(p.g, p.lo, p.hi, p.lo_G, p.hi_G, cold), BoxQpStatus::Optimal);
    const BoxQpActiveSet best = cold.active;
    ASSERT_EQ(qp.solve(p.g, p.lo, p.hi, p.lo_G, p.hi_G, warm, &best), BoxQpStatus::Optimal);
    EXPECT_EQ(warm.iterations, 0) << "n = " << n << ", m = " << m;
    EXPECT_LE((warm.z - cold.z).cwiseAbs().maxCoeff(), 1e-10 * std::max(1.0, cold.z.cwiseAbs().maxCoeff()));
    BoxQpActiveSet guess = best;
    for (auto& s : guess.box) s = static_cast<std::int8_t>(side(rng));
    for (auto& s : guess.rows) s = static_cast<std::int8_t>(side(rng));
    ASSERT_EQ(qp.solve(p.g, p.lo, p.hi, p.lo_G, p.hi_G, warm, &guess), BoxQpStatus::Optimal);
    EXPECT_TRUE(kkt_holds(p, warm, 1e-9));
    EXPECT_LE((warm.z - cold.z).cwiseAbs().maxCoeff(), 1e-8 * std::max(1.0, cold.z.cwiseAbs().maxCoeff()));
  }
}

// min ½‖z‖² − 10·1ᵀz on [0, 1]^n with rows: the box alone gives z = 1.
TEST(BoxQp, KnownSolutions) {
  const int n = 4;
  const MatrixXd H = MatrixXd::Identity(n, n);
  const VectorXd g = VectorXd::Constant(n, -10.0);
  {
    BoxQp qp(H);
    BoxQpResult r = qp.make_result();
    ASSERT_EQ(qp.solve(g, VectorXd::Zero(n), VectorXd::Ones(n), r), BoxQpStatus::Optimal);
    EXPECT_LE((r.z - VectorXd::Ones(n)).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LE((r.y_box - VectorXd::Constant(n, 9.0)).cwiseAbs().maxCoeff(), 1e-13);  // H z + g + y = 0
    EXPECT_EQ(r.active_count, n);
  }
  {  // unconstrained optimum inside the box: z = −g, no multiplier
    BoxQp qp(H);
    BoxQpResult r = qp.make_result();
    ASSERT_EQ(qp.solve(g, VectorXd::Constant(n, -kInf), VectorXd::Constant(n, 20.0), r), BoxQpStatus::Optimal);
    EXPECT_LE((r.z - VectorXd::Constant(n, 10.0)).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_EQ(r.active_count, 0);
    EXPECT_EQ(r.iterations, 0);
  }
  {  // equality bounds and an equality row: z_0 = 0.5, z_1 + z_2 = 1 → z_1 = z_2 = 0.5, z_3 = 1
    MatrixXd G = MatrixXd::Zero(1, n);
    G(0, 1) = G(0, 2) = 1.0;
    BoxQp qp(H, G);
    BoxQpResult r = qp.make_result();
    VectorXd lo = VectorXd::Zero(n), hi = VectorXd::Ones(n);
    lo[0] = hi[0] = 0.5;
    const VectorXd lG = VectorXd::Ones(1), hG = VectorXd::Ones(1);
    ASSERT_EQ(qp.solve(g, lo, hi, lG, hG, r), BoxQpStatus::Optimal);
    EXPECT_NEAR(r.z[0], 0.5, 1e-15);
    EXPECT_NEAR(r.z[1], 0.5, 1e-15);
    EXPECT_NEAR(r.z[2], 0.5, 1e-15);
    EXPECT_NEAR(r.z[3], 1.0, 1e-15);
    EXPECT_NEAR(r.y_rows[0], 9.5, 1e-13);  // z_1 − 10 + y = 0
  }
}

TEST(BoxQp, InfeasibleProblemsGiveTheInfeasibleStatus) {
  const int n = 3;
  const MatrixXd H = MatrixXd::Identity(n, n);
  const VectorXd g = VectorXd::Zero(n);
  {  // lo > hi
    BoxQp qp(H);
    BoxQpResult r = qp.make_result();
    VectorXd lo = VectorXd::Zero(n), hi = VectorXd::Ones(n);
    lo[1] = 2.0;
    EXPECT_EQ(qp.solve(g, lo, hi, r), BoxQpStatus::Infeasible);
  }
  {  // box [0, 1]³ and z_0 + z_1 + z_2 ≥ 4: no common point (found by the dual method)
    const MatrixXd G = MatrixXd::Ones(1, n);
    BoxQp qp(H, G);
    BoxQpResult r = qp.make_result();
    const VectorXd lG = VectorXd::Constant(1, 4.0), hG = VectorXd::Constant(1, kInf);
    EXPECT_EQ(qp.solve(g, VectorXd::Zero(n), VectorXd::Ones(n), lG, hG, r), BoxQpStatus::Infeasible);
    // CLP agrees that it is infeasible.
    Problem p{H, G, g, VectorXd::Zero(n), VectorXd::Ones(n), lG, hG};
    EXPECT_NE(solve_with_clp(p).status, 0);
    // With room for it, it is feasible: z = (1, 1, 1) for z_0 + z_1 + z_2 ≥ 3.
    const VectorXd lG3 = VectorXd::Constant(1, 3.0);
    ASSERT_EQ(qp.solve(g, VectorXd::Zero(n), VectorXd::Ones(n), lG3, hG, r), BoxQpStatus::Optimal);
    EXPECT_LE((r.z - VectorXd::Ones(n)).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(BoxQp, IterationLimitIsReported) {
  std::mt19937_64 rng(11);
  const Problem p = random_problem(rng, 20, 0, 0.01);
  BoxQp qp(p.H);
  BoxQpResult r = qp.make_result();
  ASSERT_EQ(qp.solve(p.g, p.lo, p.hi, r), BoxQpStatus::Optimal);
  ASSERT_GT(r.iterations, 3);
  BoxQpOptions o;
  o.max_iterations = 3;
  EXPECT_EQ(qp.solve(p.g, p.lo, p.hi, r, nullptr, o), BoxQpStatus::IterationLimit);
  EXPECT_EQ(r.status, BoxQpStatus::IterationLimit);
  EXPECT_STREQ(pztsim::box_qp_status_name(r.status), "iteration_limit");
}

TEST(BoxQp, RejectsBadData) {
  EXPECT_THROW(BoxQp(MatrixXd::Zero(0, 0)), std::invalid_argument);
  EXPECT_THROW(BoxQp((MatrixXd(2, 2) << 1, 2, 2, 1).finished()), std::invalid_argument);    // indefinite
  EXPECT_THROW(BoxQp((MatrixXd(2, 2) << 1, 0.5, 0, 1).finished()), std::invalid_argument);  // asymmetric
  EXPECT_THROW(BoxQp(MatrixXd::Identity(2, 2), MatrixXd::Ones(1, 3)), std::invalid_argument);
  EXPECT_THROW(BoxQp(MatrixXd::Identity(2, 2), MatrixXd::Zero(1, 2)), std::invalid_argument);  // zero row
  BoxQp qp(MatrixXd::Identity(2, 2));
  BoxQpResult r = qp.make_result();
  EXPECT_THROW(qp.solve(VectorXd::Zero(3), VectorXd::Zero(2), VectorXd::Ones(2), r), std::invalid_argument);
  VectorXd g = VectorXd::Zero(2);
  g[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(qp.solve(g, VectorXd::Zero(2), VectorXd::Ones(2), r), std::invalid_argument);
}

}  // namespace

}  // namespace test_box_qp
