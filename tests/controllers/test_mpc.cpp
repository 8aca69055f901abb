// Tests of the linear MPC (controllers/mpc.hpp) against independent references:
// the unconstrained discrete LQ law from the Riccati difference equation iterated to
// its fixed point (not SLICOT), the constrained QP solved by CLP in the
// non-condensed form (states as variables, the dynamics as equality rows), the
// Lyapunov decrease of the cost-to-go, and the block in pztsim's simulator against
// the discrete loop on the exact ZOH model.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "controllers/clp_qp_reference.hpp"
#include "controllers/mpc.hpp"
#include "controllers/state_observer.hpp"
#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "models/paper_plants.hpp"

namespace test_mpc {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using namespace pztsim;

constexpr double kTs = 1.0 / 20e3;  // s, the paper's DSP
constexpr double kUbar = 12.5e-6;   // m
constexpr double kInf = std::numeric_limits<double>::infinity();

nsc::DesignModel model35() { return nsc::companion_model(kPaperA1, kPaperA2, kPaperBTilde); }
nsc::DesignModel double_integrator() { return nsc::companion_model(0.0, 0.0, kPaperBTilde); }

/// Q = diag(1, 1/ω²) (m² per m², per (m/s)²), ω = 2π·300 rad/s: given explicitly so
/// that the tests do not depend on the default.
MatrixXd test_Q() {
  const double w = 2 * std::numbers::pi * 300;
  return (MatrixXd(2, 2) << 1.0, 0.0, 0.0, 1.0 / (w * w)).finished();
}

MpcSpec spec(int N, double r = 1e-2) {
  MpcSpec s;
  s.horizon = N;
  s.sample_period = kTs;
  s.Q = test_Q();
  s.r = r;
  return s;
}

/// The discrete LQ problem solved without SLICOT: P_{k+1} = Q + AᵀP_kA − AᵀP_kB
/// (R + BᵀP_kB)⁻¹BᵀP_kA from P_0 = Q to its fixed point, K = (R + BᵀPB)⁻¹BᵀPA.
struct Lq {
  MatrixXd Ad, Bd, P;
  Eigen::RowVectorXd K;
};

Lq lq_by_iteration(const nsc::DesignModel& m, const MatrixXd& Q, double R) {
  Lq lq;
  const ZohDiscretisation z = zoh_discretise(m.A, MatrixXd(m.B), kTs);
  lq.Ad = z.Ad;
  lq.Bd = z.Bd;
  const MatrixXd& A = lq.Ad;
  const MatrixXd& B = lq.Bd;
  MatrixXd P = Q;
  for (int it = 0; it < 100000; ++it) {
    const double s = R + (B.transpose() * P * B)(0, 0);
    const MatrixXd PA = P * A;
    const MatrixXd BtPA = B.transpose() * PA;
    MatrixXd Pn = Q + A.transpose() * PA - BtPA.transpose() * BtPA / s;
    Pn = 0.5 * (Pn + Pn.transpose());
    const double change = (Pn - P).norm() / Pn.norm();
    P = Pn;
    if (change < 1e-16) break;
  }
  lq.P = P;
  lq.K = (B.transpose() * P * A) / (R + (B.transpose() * P * B)(0, 0));
  return lq;
}

/// V(x̃_0, ũ) = Σ_{j<N} (x̃_jᵀQx̃_j + R ũ_j²) + x̃_NᵀPx̃_N by simulation of the model.
double cost_to_go(const Lq& lq, const MatrixXd& Q, double R, VectorXd xe, const VectorXd& ut) {
  double V = 0.0;
  for (Eigen::Index j = 0; j < ut.size(); ++j) {
    V += xe.dot(Q * xe) + R * ut[j] * ut[j];
    xe = lq.Ad * xe + lq.Bd.col(0) * ut[j];
  }
  return V + xe.dot(lq.P * xe);
}

// ---------------------------------------------------------------------------
// (b) With no bound active the MPC is the unconstrained LQ law.

void expect_lq_equivalence(const nsc::DesignModel& m, double u_bar, double y_r, int N, const VectorXd& x0,
                           const char* what) {
  SCOPED_TRACE(std::string(what) + ", N = " + std::to_string(N));
  const MpcDesign d = design_mpc(m, u_bar, y_r, spec(N));
  const Lq lq = lq_by_iteration(m, d.Q, d.R);
  // The terminal weight and gain are the LQ's.
  EXPECT_LE((d.P - lq.P).norm(), 1e-9 * lq.P.norm());
  EXPECT_LE((d.K - lq.K).norm(), 1e-10 * lq.K.norm());
  // The LQ sequence ũ_j = −K (Ad − Bd K)^j x̃_0 stays inside the bounds: the
  // precondition of the equivalence.
  const VectorXd xe0 = x0 - d.x_r;
  VectorXd ref(N);
  VectorXd xe = xe0;
  for (int j = 0; j < N; ++j) {
    ref[j] = -lq.K.dot(xe);
    xe = lq.Ad * xe + lq.Bd.col(0) * ref[j];
  }
  ASSERT_LT((ref.array() + d.u_r).abs().maxCoeff(), u_bar);
  MpcLaw law(d);
  std::vector<double> codes(static_cast<std::size_t>(N), 0.0);
  const MpcStep s = law.solve({x0.data(), 2}, 0.0, codes);
  EXPECT_EQ(s.status, MpcSolveStatus::Optimal);
  EXPECT_FALSE(s.clipped);
  EXPECT_EQ(s.active_count, 0);
  const double u0_ref = d.u_r + ref[0];
  EXPECT_NEAR(s.u, u0_ref, 1e-10 * std::abs(ref[0]));
  const VectorXd seq = law.predicted_inputs();
  EXPECT_LE((seq - ref).cwiseAbs().maxCoeff(), 1e-9 * ref.cwiseAbs().maxCoeff());
}

TEST(Mpc, EqualsUnconstrainedLqWhenNoBoundIsActiveModel35) {
  // A 500 nm step from rest (Table 1's smallest MPC case here) within ±12.5 µm, and
  // an inactive bound (1 m) from random states.
  for (int N : {1, 5, 20, 40}) {
    expect_lq_equivalence(model35(), kUbar, 0.5e-6, N, VectorXd::Zero(2), "model (35), 500 nm from rest");
  }
  std::mt19937_64 rng(35);
  std::normal_distribution<double> nd(0.0, 1.0);
  for (int k = 0; k < 5; ++k) {
    const VectorXd x0 = (VectorXd(2) << 5e-6 * nd(rng), 2e-2 * nd(rng)).finished();
    expect_lq_equivalence(model35(), 1.0, 3e-6, 10 + 7 * k, x0, "model (35), random state");
  }
}

TEST(Mpc, EqualsUnconstrainedLqWhenNoBoundIsActiveDoubleIntegrator) {
  const MpcDesign d = design_mpc(double_integrator(), kUbar, 1e-6, spec(20));
  EXPECT_EQ(d.u_r, 0.0);  // an integrating model needs no steady input
  EXPECT_NEAR(d.x_r[0], 1e-6, 1e-21);
  EXPECT_EQ(d.x_r[1], 0.0);
  std::mt19937_64 rng(2);
  std::normal_distribution<double> nd(0.0, 1.0);
  for (int N : {1, 8, 20, 40}) {
    const VectorXd x0 = (VectorXd(2) << 2e-6 * nd(rng), 1e-2 * nd(rng)).finished();
    expect_lq_equivalence(double_integrator(), 1.0, 1e-6, N, x0, "double integrator");
  }
}

// ---------------------------------------------------------------------------
// (c) Big steps: constraints hold, the output converges, the cost-to-go decreases
// as the terminal cost promises, and the moves are CLP's optimum of the
// non-condensed QP.

/// The MPC problem at x̃_0 with u_{−1} in the non-condensed form, for CLP, in
/// scaled units (inputs and positions in µm, velocities in mm/s, the cost per µm²):
/// variables [û_0 … û_{N−1}, x̂_1 … x̂_N], rows x̂_{j+1} − Âd x̂_j − B̂d û_j = 0
/// (with Âd x̂_0 on the right for j = 0) and the rate rows û_j − û_{j−1}.
pztsim::test::QpProblem sparse_mpc_problem(const MpcDesign& d, const Lq& lq, const VectorXd& xe0, double u_prev) {
  const int N = d.N, n = 2;
  const double su = 1e-6;
  const VectorXd s = (VectorXd(2) << 1e-6, 1e-3).finished();
  const MatrixXd S = s.asDiagonal(), Si = s.cwiseInverse().asDiagonal();
  const MatrixXd Ah = Si * lq.Ad * S, Bh = Si * lq.Bd * su;
  const MatrixXd Qh = S * d.Q * S / (su * su), Ph = S * lq.P * S / (su * su);
  const double Rh = d.R;
  const int nv = N + n * N;
  const bool rate = std::isfinite(d.du_max);
  const int nrow = n * N + (rate ? N - 1 : 0);
  pztsim::test::QpProblem p;
  p.H = MatrixXd::Zero(nv, nv);
  p.g = VectorXd::Zero(nv);
  for (int j = 0; j < N; ++j) p.H(j, j) = 2 * Rh;
  for (int j = 1; j <= N; ++j) p.H.block(N + n * (j - 1), N + n * (j - 1), n, n) = 2 * (j < N ? Qh : Ph);
  p.lo = VectorXd::Constant(nv, -kInf);
  p.hi = VectorXd::Constant(nv, kInf);
  for (int j = 0; j < N; ++j) {
    p.lo[j] = d.u_lo / su;
    p.hi[j] = d.u_hi / su;
  }
  if (rate) {
    p.lo[0] = std::max(p.lo[0], (u_prev - d.du_max - d.u_r) / su);
    p.hi[0] = std::min(p.hi[0], (u_prev + d.du_max - d.u_r) / su);
  }
  p.G = MatrixXd::Zero(nrow, nv);
  p.lo_G = VectorXd::Zero(nrow);
  p.hi_G = VectorXd::Zero(nrow);
  const VectorXd xh0 = Si * xe0;
  for (int j = 0; j < N; ++j) {
    const int r = n * j;
    p.G.block(r, N + n * j, n, n) = MatrixXd::Identity(n, n);
    if (j > 0) p.G.block(r, N + n * (j - 1), n, n) = -Ah;
    p.G.block(r, j, n, 1) = -Bh;
    if (j == 0) {
      p.lo_G.segment(r, n) = Ah * xh0;
      p.hi_G.segment(r, n) = Ah * xh0;
    }
  }
  if (rate) {
    for (int j = 1; j < N; ++j) {
      const int r = n * N + j - 1;
      p.G(r, j) = 1.0;
      p.G(r, j - 1) = -1.0;
      p.lo_G[r] = -d.du_max / su;
      p.hi_G[r] = d.du_max / su;
    }
  }
  return p;
}

struct LoopStats {
  int saturated = 0, rate_limited = 0, clp_checks = 0, lyapunov = 0;
  double worst_clp = 0.0;
};

void run_big_step(double y_r, std::optional<double> rate_bound, int samples, LoopStats& st) {
  SCOPED_TRACE("step " + std::to_string(y_r * 1e6) + " um");
  MpcSpec sp = spec(20);
  sp.rate_bound = rate_bound;
  const MpcDesign d = design_mpc(model35(), kUbar, y_r, sp);
  const Lq lq = lq_by_iteration(model35(), d.Q, d.R);
  const double du = rate_bound ? *rate_bound * kTs : kInf;
  MpcLaw law(d);
  std::vector<double> codes(20, 0.0);
  VectorXd x = VectorXd::Zero(2);
  double u_prev = 0.0;
  double V_prev = 0.0, J_candidate = 0.0, V0 = 0.0;
  for (int k = 0; k < samples; ++k) {
    const VectorXd xe = x - d.x_r;
    const MpcStep s = law.solve({x.data(), 2}, u_prev, codes);
    ASSERT_EQ(s.status, MpcSolveStatus::Optimal) << "k = " << k;
    ASSERT_FALSE(s.fallback);
    // The bounds, at every sample.
    EXPECT_LE(std::abs(s.u), kUbar) << "k = " << k;  // exactly: the move is clamped into its bounds
    if (rate_bound) {
      EXPECT_LE(std::abs(s.u - u_prev), du * (1 + 1e-12)) << "k = " << k;  // up to the rounding of u_{-1} ± δ
    }
    if (std::abs(std::abs(s.u) - kUbar) <= 1e-12 * kUbar) ++st.saturated;
    if (rate_bound && std::abs(std::abs(s.u - u_prev) - du) <= 1e-9 * du) ++st.rate_limited;
    // The predicted sequence obeys the bounds too.
    const VectorXd ut = law.predicted_inputs();
    const double tol = 1e-9 * kUbar;
    EXPECT_LE((ut.array() + d.u_r).abs().maxCoeff(), kUbar + tol);
    if (rate_bound) {
      EXPECT_LE(std::abs(ut[0] + d.u_r - u_prev), du + tol);
      for (int j = 1; j < 20; ++j) EXPECT_LE(std::abs(ut[j] - ut[j - 1]), du + tol);
    }
    // The cost-to-go (by simulation of the plan). Optimality against a feasible
    // candidate: the last plan shifted by one sample and completed with the LQ move
    // −K x̃_N clamped into the bounds (and within δ of the last move) is feasible
    // now, so V(x_k) ≤ J(candidate); when the clamp is inactive J(candidate) =
    // V(x_{k−1}) − ℓ(x_{k−1}, u_{k−1}) (the DARE terminal cost), the decrease of
    // Rawlings, Mayne & Diehl, ch. 2.
    const double V = cost_to_go(lq, d.Q, d.R, xe, ut);
    if (k == 0) V0 = V;
    if (k > 0) {
      EXPECT_LE(V, J_candidate + 1e-12 * V0) << "k = " << k;
      EXPECT_LE(V, V_prev + 1e-12 * V0) << "k = " << k;
    }
    {
      VectorXd xN = xe;
      for (int j = 0; j < 20; ++j) xN = lq.Ad * xN + lq.Bd.col(0) * ut[j];
      const double lq_move = -lq.K.dot(xN);
      const double last = std::clamp(lq_move, std::max(d.u_lo, ut[19] - du), std::min(d.u_hi, ut[19] + du));
      VectorXd cand(20);
      cand.head(19) = ut.tail(19);
      cand[19] = last;
      const VectorXd xe_next = lq.Ad * xe + lq.Bd.col(0) * ut[0];
      J_candidate = cost_to_go(lq, d.Q, d.R, xe_next, cand);
      if (last == lq_move) {
        const double ell = xe.dot(d.Q * xe) + d.R * ut[0] * ut[0];
        EXPECT_NEAR(J_candidate, V - ell, 1e-9 * V0) << "k = " << k;
        ++st.lyapunov;
      }
    }
    V_prev = V;
    // CLP on the non-condensed problem at samples in the saturated phase and after it.
    if (k == 0 || k == 12 || k == 30) {
      const auto p = sparse_mpc_problem(d, lq, xe, u_prev);
      // One CLP run (primal() until the objective settles) suffices here: its point
      // is checked feasible; optimality is what the comparison tests.
      const pztsim::test::ClpAnswer c = pztsim::test::clp_run(p, false);
      ASSERT_EQ(c.status, 0) << "k = " << k;
      ASSERT_TRUE(pztsim::test::feasible(p, c.z, 1e-9)) << "k = " << k;
      const double diff = (c.z.head(20) * 1e-6 - ut).cwiseAbs().maxCoeff() / kUbar;
      EXPECT_LE(diff, 1e-7) << "k = " << k;
      st.worst_clp = std::max(st.worst_clp, diff);
      ++st.clp_checks;
    }
    u_prev = s.u;
    x = lq.Ad * x + lq.Bd.col(0) * s.u;
  }
  EXPECT_LE(std::abs(x[0] - y_r), 1e-9 * std::abs(y_r));
  EXPECT_LE(std::abs(x[1]), 1e-6 * std::abs(y_r) / kTs);
}

TEST(Mpc, BigStepsKeepTheBoundsAndConverge) {
  LoopStats st;
  for (double y : {5e-6, 10e-6, -8e-6}) run_big_step(y, std::nullopt, 300, st);
  for (double y : {5e-6, 10e-6}) run_big_step(y, 0.02, 300, st);  // Δ = 0.02 m/s: δ = 1 µm per sample
  std::printf(
      "[ big steps ] %d samples at |u| = u_bar, %d at the rate bound; %d CLP checks, worst move "
      "difference %.3g u_bar; %d samples with the unclamped LQ tail (strict decrease)\n",
      st.saturated, st.rate_limited, st.clp_checks, st.worst_clp, st.lyapunov);
  EXPECT_GT(st.saturated, 20);  // the bounds really bind
  EXPECT_GT(st.rate_limited, 10);
}

// The warm start changes the number of QP steps, not the moves.
TEST(Mpc, WarmStartModesGiveTheSameLoop) {
  std::vector<std::vector<double>> u(3);
  std::vector<int> steps(3, 0);
  const MpcWarmStart modes[] = {MpcWarmStart::None, MpcWarmStart::Previous, MpcWarmStart::Shifted};
  for (int i = 0; i < 3; ++i) {
    MpcSpec sp = spec(20);
    sp.rate_bound = 0.02;
    sp.warm_start = modes[i];
    const MpcDesign d = design_mpc(model35(), kUbar, 10e-6, sp);
    MpcLaw law(d);
    std::vector<double> codes(20, 0.0);
    VectorXd x = VectorXd::Zero(2);
    double up = 0.0;
    for (int k = 0; k < 150; ++k) {
      const MpcStep s = law.solve({x.data(), 2}, up, codes);
      ASSERT_EQ(s.status, MpcSolveStatus::Optimal);
      u[static_cast<std::size_t>(i)].push_back(s.u);
      steps[static_cast<std::size_t>(i)] += s.iterations;
      up = s.u;
      x = d.Ad * x + d.Bd.col(0) * s.u;
    }
  }
  std::printf("[ warm start ] QP steps over 150 samples: none %d, previous %d, shifted %d\n", steps[0], steps[1],
              steps[2]);
  for (int i = 1; i < 3; ++i)
    for (std::size_t k = 0; k < u[0].size(); ++k)
      EXPECT_NEAR(u[static_cast<std::size_t>(i)][k], u[0][k], 1e-12 * kUbar) << "mode " << i << ", k = " << k;
}

// ---------------------------------------------------------------------------
// (d) The block in the simulator, on model (35) as a continuous plant, against the
// discrete loop x_{k+1} = Ad x_k + Bd u_k.

struct Recorder : Observer {
  std::vector<SignalRef> refs;
  std::vector<double> t;
  std::vector<std::vector<double>> v;
  void sample(const Diagram&, const Context& c, SampleKind) override {
    t.push_back(c.t);
    std::vector<double> row;
    for (const auto& r : refs)
      for (int i = 0; i < r.width; ++i) row.push_back(c.signals[static_cast<std::size_t>(r.offset + i)]);
    v.push_back(std::move(row));
  }
};

TEST(Mpc, BlockInTheSimulatorMatchesTheDiscreteLoop) {
  const double y_r = 8e-6;
  MpcSpec sp = spec(20);
  sp.rate_bound = 0.02;
  const MpcDesign d = design_mpc(model35(), kUbar, y_r, sp);
  auto mpc = std::make_shared<MpcController>("mpc", d);
  EXPECT_EQ(mpc->kind(), "mpc");
  EXPECT_FALSE(mpc->direct_feedthrough(0));
  EXPECT_EQ(mpc->sample_period(), kTs);
  EXPECT_EQ(mpc->discrete_states().size(), static_cast<std::size_t>(MpcController::kFirstCode + 20));

  Diagram dg;
  dg.add(std::make_shared<Model35>("plant"));
  dg.add(mpc);
  dg.connect("plant", "x", "mpc", "x");
  dg.connect("mpc", "u", "plant", "u");
  dg.finalize();
  Recorder rec;
  rec.refs = {dg.signal("plant", "x"), dg.signal("mpc", "u"), dg.signal("mpc", "clipped")};
  SolverOptions so;
  so.rtol = 1e-12;
  so.atol_scale = 1e-10;
  const int K = 120;
  const SimulationResult res = simulate(dg, dg.make_context(), K * kTs, kTs, so, &rec);
  ASSERT_GE(rec.t.size(), static_cast<std::size_t>(K));

  MpcLaw law(d);
  std::vector<double> codes(20, 0.0);
  VectorXd x = VectorXd::Zero(2);
  double up = 0.0, worst_x = 0.0, worst_u = 0.0;
  int clipped = 0;
  for (int k = 0; k < K; ++k) {
    const auto& row = rec.v[static_cast<std::size_t>(k)];
    ASSERT_NEAR(rec.t[static_cast<std::size_t>(k)], k * kTs, 1e-12);
    const MpcStep s = law.solve({x.data(), 2}, up, codes);
    worst_x = std::max({worst_x, std::abs(row[0] - x[0]) / y_r, std::abs(row[1] - x[1]) * kTs / y_r});
    worst_u = std::max(worst_u, std::abs(row[2] - s.u) / kUbar);
    EXPECT_EQ(row[3], s.clipped ? 1.0 : 0.0) << "k = " << k;
    clipped += s.clipped;
    up = s.u;
    x = d.Ad * x + d.Bd.col(0) * s.u;
  }
  std::printf(
      "[ simulator ] %d ticks (%d clipped): worst state difference %.3g of the step, worst input "
      "difference %.3g u_bar\n",
      K, clipped, worst_x, worst_u);
  EXPECT_GT(clipped, 5);
  EXPECT_LE(worst_x, 1e-8);
  EXPECT_LE(worst_u, 1e-8);
  const auto& ctx = res.final_context;
  EXPECT_EQ(ctx.d[static_cast<std::size_t>(dg.discrete_index("mpc", "fallback_count"))], 0.0);
  EXPECT_EQ(ctx.d[static_cast<std::size_t>(dg.discrete_index("mpc", "qp_status"))], 0.0);
}

// ---------------------------------------------------------------------------
// Fallbacks: the law never throws and keeps the bounds.

TEST(Mpc, IterationLimitAndBadStatesFallBackInsideTheBounds) {
  MpcSpec sp = spec(20);
  sp.rate_bound = 0.02;
  sp.max_qp_iterations = 2;
  sp.warm_start = MpcWarmStart::None;  // every sample from cold: the limit binds while saturated
  const MpcDesign d = design_mpc(model35(), kUbar, 10e-6, sp);
  MpcLaw law(d);
  std::vector<double> codes(20, 0.0);
  VectorXd x = VectorXd::Zero(2);
  double up = 0.0;
  int fallbacks = 0;
  for (int k = 0; k < 200; ++k) {
    const MpcStep s = law.solve({x.data(), 2}, up, codes);
    fallbacks += s.fallback;
    if (s.fallback) {
      EXPECT_EQ(s.status, MpcSolveStatus::IterationLimit);
    }
    EXPECT_LE(std::abs(s.u), kUbar);
    EXPECT_LE(std::abs(s.u - up), 1e-6 * (1 + 1e-12));
    up = s.u;
    x = d.Ad * x + d.Bd.col(0) * s.u;
  }
  EXPECT_GT(fallbacks, 0);
  // A non-finite state: the input moves at most δ towards the range, here stays.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> bad = {nan, 0.0};
  const MpcStep s = law.solve(bad, 3e-6, codes);
  EXPECT_EQ(s.status, MpcSolveStatus::NonFiniteState);
  EXPECT_TRUE(s.fallback);
  EXPECT_EQ(s.u, 3e-6);
  // u_{−1} beyond ū + δ (only a caller can do that): infeasible, u moves by δ.
  const std::vector<double> rest = {0.0, 0.0};
  const MpcStep t = law.solve(rest, 20e-6, codes);
  EXPECT_EQ(t.status, MpcSolveStatus::Infeasible);
  EXPECT_NEAR(t.u, 19e-6, 1e-20);
}

// ---------------------------------------------------------------------------
// Design: defaults and validation.

TEST(Mpc, DefaultQIsTheOutputAndItsScaledDerivative) {
  const MpcDesign d = design_mpc(model35(), kUbar, 1e-6, MpcSpec{});
  const double w = 2 * std::numbers::pi * 300;
  EXPECT_NEAR(d.Q(0, 0), 1.0, 1e-15);
  EXPECT_NEAR(d.Q(1, 1), 1.0 / (w * w), 1e-22);
  EXPECT_EQ(d.Q(0, 1), 0.0);
  EXPECT_EQ(d.N, 20);
  EXPECT_EQ(d.ts, kTs);
  EXPECT_EQ(d.R, 1e-2);
  EXPECT_FALSE(std::isfinite(d.du_max));
  // Steady state of (35): u_r = −a1/b̃ y_r, x_r = [y_r, 0].
  EXPECT_NEAR(d.u_r, -kPaperA1 / kPaperBTilde * 1e-6, 1e-18);
  EXPECT_NEAR(d.x_r[0], 1e-6, 1e-20);
  EXPECT_NEAR(d.x_r[1], 0.0, 1e-20);
}

void expect_rejected(const MpcSpec& s, const std::string& key, double u_bar = kUbar, double y_r = 1e-6,
                     const nsc::DesignModel& m = model35()) {
  try {
    (void)design_mpc(m, u_bar, y_r, s);
    ADD_FAILURE() << key << ": no DesignError";
  } catch (const DesignError& e) {
    EXPECT_EQ(e.parameter(), key) << e.what();
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    std::printf("  %s\n", e.what());
  }
}

/// A default spec changed by f.
template <class F>
MpcSpec with(F f) {
  MpcSpec s;
  f(s);
  return s;
}

TEST(Mpc, RejectsBadParameters) {
  expect_rejected(with([](MpcSpec& s) { s.horizon = 0; }), "horizon");
  expect_rejected(with([](MpcSpec& s) { s.horizon = kMpcMaxHorizon + 1; }), "horizon");
  expect_rejected(with([](MpcSpec& s) { s.r = 0.0; }), "r");
  expect_rejected(with([](MpcSpec& s) { s.sample_period = -1e-5; }), "sample_period");
  expect_rejected(with([](MpcSpec& s) { s.rate_bound = 0.0; }), "rate_bound");
  expect_rejected(with([](MpcSpec& s) { s.Q = (MatrixXd(2, 2) << 1, 0, 0, -1).finished(); }), "Q");
  expect_rejected(with([](MpcSpec& s) { s.Q = MatrixXd::Identity(3, 3); }), "Q");
  expect_rejected(with([](MpcSpec& s) { s.q_bandwidth = 0.0; }), "q_bandwidth");
  expect_rejected(with([](MpcSpec& s) { s.u_initial = 2 * kUbar; }), "u_initial");
  expect_rejected(with([](MpcSpec& s) { s.max_qp_iterations = -1; }), "max_qp_iterations");
  expect_rejected(MpcSpec{}, "u_bar", 0.0);
  expect_rejected(MpcSpec{}, "step", kUbar, 13e-6);  // u_r = 12.66 µm > ū
  nsc::DesignModel bad = model35();
  bad.C = Eigen::RowVectorXd::Zero(3);
  expect_rejected(MpcSpec{}, "design_model", kUbar, 1e-6, bad);
}

}  // namespace

}  // namespace test_mpc
