// Tests of the NSC design (Zheng & Fu, Section 3) and of the closed forms (36)–(50).
// References are independent of the code under test: SLICOT against the closed
// forms, the closed forms against identities (46)–(49) recomputed here, the paper's
// printed gain, analytic properties (30), Lemma 1, (11), and boundary sampling.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include "controllers/care.hpp"
#include "controllers/nsc_closed_form.hpp"
#include "controllers/nsc_design.hpp"
#include "controllers/test_helpers.hpp"
#include "core/error.hpp"

namespace test_nsc_design {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using pztsim::DesignError;
using namespace pztsim::nsc;
namespace cf = pztsim::nsc::closed_form;
using pztsim::test::is_positive_definite;
using pztsim::test::MatrixNear;

// Design model (35) in positive-gain form, SI units.
constexpr double kA1 = -1.1109e6;
constexpr double kA2 = -1.9227e3;
constexpr double kBTilde = 1.1409e6;
constexpr double kUBar = 12.5e-6;  // m
const double kOmega300 = 2.0 * M_PI * 300.0;
constexpr double kZeta = 0.785;

const std::vector<double> kTable1StepsNm = {50, 100, 500, 1000, 3000, 5000, 8000, 10000};

DesignSpec spec300() {
  DesignSpec s;
  s.omega = kOmega300;
  s.zeta = kZeta;
  return s;
}

/// ū_s = ū − |H y_r| with H = −(C A⁻¹ B̃)⁻¹ = −a1/b̃ for the companion model, by hand.
double u_s_bar_by_hand(double y_r) { return kUBar - std::abs(-kA1 / kBTilde * y_r); }

/// (49) evaluated here from the paper's formula, independent of the library.
double eq49_by_hand(double y_r, double omega, double zeta) {
  const double b = kBTilde * u_s_bar_by_hand(y_r);
  return y_r * y_r * (2.0 * zeta * omega * omega * omega - kA1 * kA2) -
         b * b / (kA2 + 2.0 * zeta * omega);
}

const Check& find_check(const Design& d, const std::string& name) {
  for (const Check& c : d.checks) {
    if (c.name == name) return c;
  }
  ADD_FAILURE() << "no check named " << name;
  static const Check none{"", false, ""};
  return none;
}

/// max over sampled boundary points of X = {xᵀPx ≤ μ²} (2-D) of |K x|.
double sampled_max_on_boundary(const MatrixXd& P, double mu, const Eigen::RowVectorXd& K,
                               int samples) {
  const Eigen::LLT<MatrixXd> llt(P);  // P = L Lᵀ, boundary x = μ L⁻ᵀ [cos θ, sin θ]
  const MatrixXd Linv_t = llt.matrixU().solve(MatrixXd::Identity(2, 2));
  double best = 0.0;
  for (int k = 0; k < samples; ++k) {
    const double th = 2.0 * M_PI * k / samples;
    const VectorXd x = mu * Linv_t * Eigen::Vector2d(std::cos(th), std::sin(th));
    best = std::max(best, std::abs(K.dot(x)));
  }
  return best;
}

// ---------------------------------------------------------------------------
// Closed forms against SLICOT.

TEST(NscClosedForm, CareMatchesClosedFormAcrossRhoAndSteps) {
  const auto model = companion_model(kA1, kA2, kBTilde);
  for (const double y_r : {50e-9, 500e-9, 3e-6, 10e-6}) {
    const double b = kBTilde * u_s_bar_by_hand(y_r);
    const cf::Companion m{kA1, kA2, b};
    // Q̄ of (36)–(38), recomputed here.
    const double w2 = kOmega300 * kOmega300;
    MatrixXd Q = MatrixXd::Zero(2, 2);
    Q(0, 0) = (w2 * w2 - kA1 * kA1) / (b * b);
    Q(1, 1) = (4 * kZeta * kZeta * w2 - 2 * w2 - 2 * kA1 - kA2 * kA2) / (b * b);
    for (const double rho : {0.0, 0.1, 1.0, 5.0, 13.0, 100.0}) {
      const double k0 = rho / (2 + rho);
      const VectorXd B = model.B * u_s_bar_by_hand(y_r);
      const MatrixXd G = (1 - k0 * k0) * B * B.transpose();
      const auto sol = pztsim::solve_care(model.A, G, Q);
      EXPECT_TRUE(MatrixNear(sol.P, cf::P_omega_zeta(m, kOmega300, kZeta, rho), 1e-8))
          << "y_r = " << y_r << ", rho = " << rho;
      EXPECT_LE(sol.residual_rel, 1e-12);
    }
  }
}

TEST(NscClosedForm, PrintedEq43IsWrongForPositiveRho) {
  // (43) as printed: −κ₀²a1² under the root. It agrees at ρ = 0 only.
  const double b = kBTilde * u_s_bar_by_hand(500e-9);
  const cf::Companion m{kA1, kA2, b};
  const double w4 = std::pow(kOmega300, 4);
  for (const double rho : {0.0, 1.0, 13.0}) {
    const double k0 = rho / (2 + rho);
    const double printed =
        (kA1 + std::sqrt((1 - k0 * k0) * w4 - k0 * k0 * kA1 * kA1)) / (b * b * (1 - k0 * k0));
    const double corrected = cf::P_omega_zeta(m, kOmega300, kZeta, rho)(0, 1);
    if (rho == 0.0) {
      EXPECT_NEAR(printed, corrected, 1e-14 * corrected);
    } else {
      // 1.8 % off at ρ = 1, a factor 2.4 at ρ = 13 — far outside the 1e-8 agreement
      // of the corrected form with SLICOT.
      EXPECT_GT(std::abs(printed - corrected), 1e-2 * corrected) << "rho = " << rho;
      // The printed p2 does not satisfy the (1,1) entry of (21): β p2² − 2 a1 p2 − q1 = 0.
      const double beta = b * b * (1 - k0 * k0);
      const double q1 = (w4 - kA1 * kA1) / (b * b);
      EXPECT_GT(std::abs(beta * printed * printed - 2 * kA1 * printed - q1), 1e-3 * q1);
      EXPECT_NEAR(beta * corrected * corrected - 2 * kA1 * corrected - q1, 0.0, 1e-10 * q1);
    }
  }
}

TEST(NscClosedForm, RhoZeroPlacesPolesAndMatchesEq46To49) {
  const double y_r = 1e-6;
  const double b = kBTilde * u_s_bar_by_hand(y_r);
  const cf::Companion m{kA1, kA2, b};
  const Eigen::Matrix2d P0 = cf::P_omega_zeta(m, kOmega300, kZeta, 0.0);
  // (46): b² p2 − a1 = ω², b² p3 − a2 = 2ζω.
  EXPECT_NEAR(b * b * P0(0, 1) - kA1, kOmega300 * kOmega300, 1e-9 * kOmega300 * kOmega300);
  EXPECT_NEAR(b * b * P0(1, 1) - kA2, 2 * kZeta * kOmega300, 1e-9 * kOmega300);
  // Poles of A + B K0 at (−ζ ± j√(1−ζ²))ω.
  Eigen::Matrix2d Acl;
  const Eigen::RowVector2d K0 = cf::K(m, P0, 0.0);
  Acl << 0, 1, kA1 + b * K0(0), kA2 + b * K0(1);
  const Eigen::Vector2cd ev = Acl.eigenvalues();
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(ev(i).real(), -kZeta * kOmega300, 1e-6 * kOmega300);
    EXPECT_NEAR(std::abs(ev(i).imag()), std::sqrt(1 - kZeta * kZeta) * kOmega300,
                1e-6 * kOmega300);
  }
  // (48) and (49).
  EXPECT_NEAR(cf::mu_squared(m, P0, 0.0), 1.0 / (kA2 + 2 * kZeta * kOmega300), 1e-15);
  EXPECT_NEAR(cf::eq49_lhs(m, kOmega300, kZeta, y_r), eq49_by_hand(y_r, kOmega300, kZeta),
              1e-9 * std::abs(eq49_by_hand(y_r, kOmega300, kZeta)));
  EXPECT_NEAR(P0(0, 0) * y_r * y_r - 1.0 / (kA2 + 2 * kZeta * kOmega300),
              eq49_by_hand(y_r, kOmega300, kZeta) / (b * b), 1e-12);
}

// ---------------------------------------------------------------------------
// design() on the PZT model.

TEST(NscDesign, KPhysicalAtRhoZeroReproducesPrintedK0) {
  const auto model = companion_model(kA1, kA2, kBTilde);
  for (const double y_r : {50e-9, 1e-6, 10e-6}) {
    const Design d = design(model, kUBar, y_r, spec300());
    Eigen::RowVectorXd expected(2);
    expected << -(kA1 + kOmega300 * kOmega300) / kBTilde, -(2 * kZeta * kOmega300 + kA2) / kBTilde;
    EXPECT_TRUE(MatrixNear(d.levels[0].K_physical, expected, 1e-9)) << "y_r = " << y_r;
    // Printed K0 = [−2.141, 0.0009] (51): the magnitudes, to the printed digits.
    EXPECT_DOUBLE_EQ(std::round(std::abs(d.levels[0].K_physical(0)) * 1e3) / 1e3, 2.141);
    EXPECT_DOUBLE_EQ(std::round(std::abs(d.levels[0].K_physical(1)) * 1e4) / 1e4, 0.0009);
  }
}

TEST(NscDesign, Mu0SquaredIsEq48) {
  const auto model = companion_model(kA1, kA2, kBTilde);
  for (const double nm : kTable1StepsNm) {
    const Design d = design(model, kUBar, nm * 1e-9, spec300());
    EXPECT_NEAR(d.levels[0].mu * d.levels[0].mu, 1.0 / (kA2 + 2 * kZeta * kOmega300), 1e-14);
    EXPECT_NEAR(d.H, -kA1 / kBTilde, 1e-14);
    EXPECT_NEAR(d.u_s_bar, u_s_bar_by_hand(nm * 1e-9), 1e-18);
    EXPECT_NEAR(d.x0(0), -nm * 1e-9, 1e-20);  // (47): x(0) = [−y_r, 0]
    EXPECT_NEAR(d.x0(1), 0.0, 1e-20);
  }
}

TEST(NscDesign, Table1StepsInsideX0AreSingleLevel) {
  const auto model = companion_model(kA1, kA2, kBTilde);
  std::vector<double> single;
  for (const double nm : kTable1StepsNm) {
    const double y_r = nm * 1e-9;
    const bool outside = eq49_by_hand(y_r, kOmega300, kZeta) > 0.0;
    const Design d = design(model, kUBar, y_r, spec300());
    EXPECT_EQ(find_check(d, "eq49_x0_outside_X0").passed, outside) << nm << " nm";
    if (outside) {
      EXPECT_GE(d.levels.size(), 2u) << nm << " nm";
      EXPECT_EQ(d.initial_level, static_cast<int>(d.levels.size()) - 1);
    } else {
      EXPECT_EQ(d.levels.size(), 1u) << nm << " nm";
      EXPECT_EQ(d.initial_level, 0);
      EXPECT_TRUE(std::isnan(d.rho_star));
      single.push_back(nm);
    }
    for (const Check& c : d.checks) {
      if (c.name != "eq49_x0_outside_X0") {
        EXPECT_TRUE(c.passed) << c.name << ": " << c.detail;
      }
    }
  }
  // With the physical ū_s, (49) fails for every step up to 3 µm at ω = 2π·300.
  EXPECT_EQ(single, (std::vector<double>{50, 100, 500, 1000, 3000}));
}

TEST(NscDesign, RhoNFromBracketingMatchesEq50) {
  const auto model = companion_model(kA1, kA2, kBTilde);
  for (const double nm : {5000.0, 8000.0, 10000.0}) {
    const double y_r = nm * 1e-9;
    const Design d = design(model, kUBar, y_r, spec300());
    const cf::Companion m{kA1, kA2, kBTilde * u_s_bar_by_hand(y_r)};
    const double rho50 = cf::eq50_rho_N(m, kOmega300, kZeta, y_r);
    EXPECT_NEAR(d.rho_star, rho50, 1e-9 * rho50) << nm << " nm";
    // Root-finder-independent: (50) changes sign across the returned root.
    EXPECT_LT(cf::eq50_residual(m, kOmega300, kZeta, y_r, d.rho_star * (1 - 1e-8)), 0.0);
    EXPECT_GT(cf::eq50_residual(m, kOmega300, kZeta, y_r, d.rho_star * (1 + 1e-8)), 0.0);
    // ρ_N rounded up; x0 strictly inside X_N, and on the boundary of X_{ρ*}.
    const Level& LN = d.levels.back();
    EXPECT_GT(LN.rho, d.rho_star);
    EXPECT_NEAR(LN.rho, d.rho_star * (1 + DesignSpec{}.rho_margin) + kRhoAbsoluteFloor, 1e-12 * d.rho_star);
    EXPECT_LT(level_guard(LN, d.x0), 0.0);
    const Eigen::Matrix2d Pstar = cf::P_omega_zeta(m, kOmega300, kZeta, d.rho_star);
    EXPECT_NEAR(d.x0.dot(Pstar * d.x0) / cf::mu_squared(m, Pstar, d.rho_star), 1.0, 1e-10);
  }
}

TEST(NscDesign, PIncreasingAndSetsNested) {
  const auto model = companion_model(kA1, kA2, kBTilde);
  DesignSpec s = spec300();
  s.interim_rho = {0.1, 1.0, 5.0, 13.0};
  const Design d = design(model, kUBar, 10e-6, s);
  ASSERT_EQ(d.levels.size(), 6u);
  for (std::size_t i = 0; i + 1 < d.levels.size(); ++i) {
    const Level& a = d.levels[i];
    const Level& b = d.levels[i + 1];
    EXPECT_LT(a.rho, b.rho);
    EXPECT_TRUE(is_positive_definite(b.P - a.P)) << "(30) fails between levels " << i;
    // X_i ⊂ X_{i+1}: every boundary point of X_i lies inside X_{i+1}.
    const Eigen::LLT<MatrixXd> llt(a.P);
    const MatrixXd Linv_t = llt.matrixU().solve(MatrixXd::Identity(2, 2));
    for (int k = 0; k < 720; ++k) {
      const double th = 2.0 * M_PI * k / 720;
      const VectorXd x = a.mu * Linv_t * Eigen::Vector2d(std::cos(th), std::sin(th));
      EXPECT_NEAR(level_guard(a, x), 0.0, 1e-12);
      EXPECT_LT(level_guard(b, x), 0.0) << "levels " << i << "," << i + 1 << " theta " << th;
    }
    EXPECT_TRUE(is_positive_definite(a.P / (a.mu * a.mu) - b.P / (b.mu * b.mu)));
  }
  EXPECT_TRUE(find_check(d, "eq30_P_increasing").passed);
  EXPECT_TRUE(find_check(d, "lemma1_nested").passed);
  EXPECT_TRUE(find_check(d, "closed_form_41_48").passed);
}

TEST(NscDesign, LargestControlOnBoundaryIsOnePlusRho) {
  const auto model = companion_model(kA1, kA2, kBTilde);
  DesignSpec s = spec300();
  s.interim_rho = {0.1, 1.0, 5.0, 13.0};
  const Design d = design(model, kUBar, 10e-6, s);
  for (const Level& L : d.levels) {
    const double analytic = L.mu * std::sqrt(L.K.dot(L.P.ldlt().solve(L.K.transpose())));
    EXPECT_NEAR(analytic, 1.0 + L.rho, 1e-9 * (1.0 + L.rho)) << "rho = " << L.rho;
    const double sampled = sampled_max_on_boundary(L.P, L.mu, L.K, 200000);
    EXPECT_LE(sampled, (1.0 + L.rho) * (1 + 1e-9));
    EXPECT_GT(sampled, (1.0 + L.rho) * (1 - 1e-8));
    EXPECT_NEAR(L.sector_mid, (2 + L.rho) / (2 * (1 + L.rho)), 1e-15);
    EXPECT_NEAR(L.sector_ratio, L.rho / (2 + L.rho), 1e-15);
  }
}

TEST(NscDesign, InterimCountIsEvenlySpaced) {
  const auto model = companion_model(kA1, kA2, kBTilde);
  DesignSpec s = spec300();
  s.interim_count = 3;
  const Design d = design(model, kUBar, 8e-6, s);
  ASSERT_EQ(d.levels.size(), 5u);
  const double rhoN = d.levels.back().rho;
  for (int k = 1; k <= 3; ++k) EXPECT_NEAR(d.levels[k].rho, rhoN * k / 4.0, 1e-12 * rhoN);
  EXPECT_EQ(d.initial_level, 4);
}

TEST(NscDesign, SignOfBTildeFlipsHAndKOnly) {
  const Design pos = design(companion_model(kA1, kA2, kBTilde), kUBar, 10e-6, spec300());
  const Design neg = design(companion_model(kA1, kA2, -kBTilde), kUBar, 10e-6, spec300());
  EXPECT_NEAR(neg.H, -pos.H, 1e-15);
  EXPECT_NEAR(neg.u_s_bar, pos.u_s_bar, 1e-18);
  ASSERT_EQ(neg.levels.size(), pos.levels.size());
  for (std::size_t i = 0; i < pos.levels.size(); ++i) {
    EXPECT_TRUE(MatrixNear(neg.levels[i].P, pos.levels[i].P, 1e-10));
    EXPECT_TRUE(MatrixNear(neg.levels[i].K, -pos.levels[i].K, 1e-10));
    EXPECT_NEAR(neg.levels[i].mu, pos.levels[i].mu, 1e-12 * pos.levels[i].mu);
  }
}

TEST(NscDesign, WeightRIsANormalisation) {
  // Q̄ = r·diag(q1, q2): P scales with r, K and the sets X_ρ do not change.
  const auto model = companion_model(kA1, kA2, kBTilde);
  DesignSpec s = spec300();
  const Design d1 = design(model, kUBar, 8e-6, s);
  s.r = 7.0;
  const Design d7 = design(model, kUBar, 8e-6, s);
  EXPECT_NEAR(d7.rho_star, d1.rho_star, 1e-9 * d1.rho_star);
  for (std::size_t i = 0; i < d1.levels.size(); ++i) {
    EXPECT_TRUE(MatrixNear(d7.levels[i].P, 7.0 * d1.levels[i].P, 1e-9));
    EXPECT_TRUE(MatrixNear(d7.levels[i].K, d1.levels[i].K, 1e-9));
  }
}

TEST(NscDesign, LqBaselineHasOnlyLevelZero) {
  const auto model = companion_model(kA1, kA2, kBTilde);
  DesignSpec s = spec300();
  s.levels_only_zero = true;
  const Design d = design(model, kUBar, 10e-6, s);
  ASSERT_EQ(d.levels.size(), 1u);
  EXPECT_EQ(d.levels[0].rho, 0.0);
  EXPECT_TRUE(find_check(d, "eq49_x0_outside_X0").passed);
  EXPECT_FALSE(find_check(d, "x0_inside_XN").passed);  // 10 µm: x0 is outside X_0
  EXPECT_GT(level_guard(d.levels[0], d.x0), 0.0);
}

TEST(NscDesign, IncreaseOmegaLoopEndsWithEq49Holding) {
  const auto model = companion_model(kA1, kA2, kBTilde);
  const double y_r = 500e-9;
  ASSERT_LE(eq49_by_hand(y_r, kOmega300, kZeta), 0.0);  // (49) fails at 2π·300
  DesignSpec s = spec300();
  s.increase_omega = true;
  const Design d = design(model, kUBar, y_r, s);
  EXPECT_GT(d.omega, kOmega300);
  EXPECT_GT(eq49_by_hand(y_r, d.omega, kZeta), 0.0);
  EXPECT_LE(eq49_by_hand(y_r, d.omega / s.omega_growth, kZeta), 0.0);  // the first such ω
  const double k = std::log(d.omega / kOmega300) / std::log(s.omega_growth);
  EXPECT_NEAR(k, std::round(k), 1e-6);
  EXPECT_TRUE(find_check(d, "eq49_x0_outside_X0").passed);
  EXPECT_GE(d.levels.size(), 2u);
  // K0 now places the poles at the increased ω.
  EXPECT_NEAR(d.levels[0].K_physical(0), -(kA1 + d.omega * d.omega) / kBTilde,
              1e-9 * d.omega * d.omega / kBTilde);
  s.omega_max_iterations = 3;
  EXPECT_THROW(design(model, kUBar, y_r, s), DesignError);
}

// ---------------------------------------------------------------------------
// General n: a 3rd-order model with explicit Q̄.

DesignModel third_order_model() {
  // 1/((τ0 s + 1)²(τ1 s + 1)), τ0 = 8e-4, τ1 = 3.2e-5, states [y, ẏ, ÿ].
  const double p0 = 1250.0, p1 = 31250.0;
  const double c2 = 2 * p0 + p1, c1 = p0 * p0 + 2 * p0 * p1, c0 = p0 * p0 * p1;
  DesignModel m;
  m.A.resize(3, 3);
  m.A << 0, 1, 0, 0, 0, 1, -c0, -c1, -c2;
  m.B.resize(3);
  m.B << 0, 0, c0;
  m.C.resize(3);
  m.C << 1, 0, 0;
  return m;
}

MatrixXd third_order_Q() {
  const double w = 2000.0;
  return (Eigen::Vector3d(1e11, 1e11 / (w * w), 1e11 / std::pow(w, 4))).asDiagonal();
}

TEST(NscDesign, ThirdOrderExplicitQ) {
  const DesignModel m = third_order_model();
  DesignSpec s;
  s.Q = third_order_Q();
  s.interim_count = 2;
  const double y_r = 5e-6;
  const Design d = design(m, kUBar, y_r, s);
  EXPECT_TRUE(std::isnan(d.omega));
  EXPECT_NEAR(d.H, 1.0, 1e-12);  // unit DC gain
  EXPECT_TRUE(MatrixNear(d.x0, Eigen::Vector3d(-y_r, 0, 0), 0.0, 1e-20));
  ASSERT_EQ(d.levels.size(), 4u);
  for (std::size_t i = 0; i < d.levels.size(); ++i) {
    const Level& L = d.levels[i];
    const double k0 = L.rho / (2 + L.rho);
    const MatrixXd G = (1 - k0 * k0) * d.B * d.B.transpose();
    EXPECT_LE(pztsim::test::care_residual(m.A, G, d.Q, L.P), 1e-9);
    EXPECT_TRUE(is_positive_definite(L.P));
    // Stabilising: A − G P Hurwitz.
    EXPECT_LT((m.A - G * L.P).eigenvalues().real().maxCoeff(), 0.0);
    // μ from (24) and the tight bound (11).
    const double BtPB = d.B.col(0).dot(L.P * d.B.col(0));
    EXPECT_NEAR(L.mu, (2 + L.rho) / 2 / std::sqrt(BtPB), 1e-12 * L.mu);
    EXPECT_NEAR(L.mu * std::sqrt(L.K.dot(L.P.ldlt().solve(L.K.transpose()))), 1 + L.rho,
                1e-9 * (1 + L.rho));
    if (i + 1 < d.levels.size()) {
      const Level& N = d.levels[i + 1];
      EXPECT_TRUE(is_positive_definite(N.P - L.P));
      EXPECT_TRUE(is_positive_definite(L.P / (L.mu * L.mu) - N.P / (N.mu * N.mu)));
    }
  }
  // x0 outside X_0, on the boundary of X_{ρ*}, strictly inside X_N.
  EXPECT_GT(level_guard(d.levels[0], d.x0), 0.0);
  EXPECT_LT(level_guard(d.levels.back(), d.x0), 0.0);
  EXPECT_EQ(d.initial_level, 3);
  {
    const double k0 = d.rho_star / (2 + d.rho_star);
    const auto sol = pztsim::solve_care(m.A, (1 - k0 * k0) * d.B * d.B.transpose(), d.Q);
    const double mu = (2 + d.rho_star) / 2 / std::sqrt(d.B.col(0).dot(sol.P * d.B.col(0)));
    EXPECT_NEAR(d.x0.dot(sol.P * d.x0) / (mu * mu), 1.0, 1e-10);
  }
  for (const Check& c : d.checks) EXPECT_TRUE(c.passed) << c.name << ": " << c.detail;
  EXPECT_NE(find_check(d, "closed_form_41_48").detail.find("not applicable"), std::string::npos);
}

// ---------------------------------------------------------------------------
// DesignError cases.

template <class F>
std::string design_error_message(F&& f) {
  try {
    f();
  } catch (const DesignError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("WRONG EXCEPTION TYPE: ") + e.what();
  }
  return "NO EXCEPTION";
}

TEST(NscDesignErrors, ZetaViolatingEq40) {
  const auto model = companion_model(kA1, kA2, kBTilde);
  DesignSpec s = spec300();
  s.zeta = 0.3;
  const std::string msg = design_error_message([&] { design(model, kUBar, 1e-6, s); });
  EXPECT_NE(msg.find("(40)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("zeta = 0.3"), std::string::npos) << msg;
  // The paper's ω = 2π·280 with ζ = 0.785 violates (40) as well (q2 < 0).
  s.zeta = kZeta;
  s.omega = 2 * M_PI * 280;
  EXPECT_NE(design_error_message([&] { design(model, kUBar, 1e-6, s); }).find("(40)"),
            std::string::npos);
  s.omega = kOmega300;
  s.zeta = 1.2;
  EXPECT_NE(design_error_message([&] { design(model, kUBar, 1e-6, s); }).find("(40)"),
            std::string::npos);
}

TEST(NscDesignErrors, OmegaViolatingEq39) {
  const auto model = companion_model(kA1, kA2, kBTilde);
  DesignSpec s = spec300();
  s.omega = 2 * M_PI * 100;  // 628 rad/s < √|a1| = 1054 rad/s
  const std::string msg = design_error_message([&] { design(model, kUBar, 1e-6, s); });
  EXPECT_NE(msg.find("(39)"), std::string::npos) << msg;
}

TEST(NscDesignErrors, InputRangeExhausted) {
  const auto model = companion_model(kA1, kA2, kBTilde);
  // |H y_r| = 0.9737 · 13 µm = 12.66 µm > ū = 12.5 µm.
  const std::string msg = design_error_message([&] { design(model, kUBar, 13e-6, spec300()); });
  EXPECT_NE(msg.find("u_s_bar"), std::string::npos) << msg;
  EXPECT_NE(msg.find("H = "), std::string::npos) << msg;
  EXPECT_NE(msg.find("y_r = "), std::string::npos) << msg;
  EXPECT_THROW(design(model, kUBar, -13e-6, spec300()), DesignError);
}

TEST(NscDesignErrors, InterimRhoOutsideRange) {
  const auto model = companion_model(kA1, kA2, kBTilde);
  const double rhoN = design(model, kUBar, 8e-6, spec300()).levels.back().rho;
  for (const double bad : {0.0, -1.0, rhoN, rhoN + 1.0}) {
    DesignSpec s = spec300();
    s.interim_rho = {1.0, bad};
    const std::string msg = design_error_message([&] { design(model, kUBar, 8e-6, s); });
    EXPECT_NE(msg.find("interim rho"), std::string::npos) << "rho = " << bad << ": " << msg;
  }
  DesignSpec s = spec300();
  s.interim_rho = {1.0, 1.0};
  EXPECT_THROW(design(model, kUBar, 8e-6, s), DesignError);
  s.interim_rho = {1.0};
  s.interim_count = 2;
  EXPECT_THROW(design(model, kUBar, 8e-6, s), DesignError);
}

TEST(NscDesignErrors, ExplicitQNotSymmetricPositiveDefinite) {
  const DesignModel m = third_order_model();
  DesignSpec s;
  MatrixXd Q = third_order_Q();
  Q(0, 0) = -1.0;  // indefinite
  s.Q = Q;
  EXPECT_NE(design_error_message([&] { design(m, kUBar, 5e-6, s); }).find("positive definite"),
            std::string::npos);
  Q = third_order_Q();
  Q(0, 1) = 1.0;  // not symmetric
  s.Q = Q;
  EXPECT_NE(design_error_message([&] { design(m, kUBar, 5e-6, s); }).find("symmetric"),
            std::string::npos);
  s.Q = MatrixXd::Identity(2, 2);  // wrong size
  EXPECT_THROW(design(m, kUBar, 5e-6, s), DesignError);
  s.Q = MatrixXd::Zero(3, 3);  // semidefinite
  EXPECT_THROW(design(m, kUBar, 5e-6, s), DesignError);
}

TEST(NscDesignErrors, OmegaZetaNeedCompanionModel) {
  DesignSpec s = spec300();
  EXPECT_NE(design_error_message([&] { design(third_order_model(), kUBar, 5e-6, s); })
                .find("companion"),
            std::string::npos);
  s.Q = third_order_Q();  // both given
  EXPECT_THROW(design(third_order_model(), kUBar, 5e-6, s), DesignError);
  DesignSpec none;
  EXPECT_THROW(design(third_order_model(), kUBar, 5e-6, none), DesignError);
}

// --- general LTI design models: the steady state from [A B; C 0] --------------

/// The DesignError parameter of f(), or "(none)".
template <class F>
std::string design_error_parameter(F&& f) {
  try {
    f();
  } catch (const DesignError& e) {
    return e.parameter();
  }
  return "(none)";
}

TEST(NscDesignGeneral, DoubleIntegratorHasZeroFeedforwardAndItsPolesWherePlaced) {
  // y'' = b u: the steady state of a step is x_r = [y_r, 0] with u_r = 0, so H = 0
  // and u_s_bar = u_bar; the level-0 loop A + B K_0 (B = B~ u_s_bar) has the
  // characteristic polynomial s^2 + 2 zeta omega s + omega^2 of (46).
  const double b = 1e6, y_r = 3e-6;
  const Design d = design(companion_model(0.0, 0.0, b), kUBar, y_r, spec300());
  EXPECT_EQ(d.H, 0.0);
  EXPECT_EQ(d.u_s_bar, kUBar);
  EXPECT_DOUBLE_EQ(d.x_r(0), y_r);
  EXPECT_EQ(d.x_r(1), 0.0);
  const MatrixXd Acl = companion_model(0.0, 0.0, b).A + d.B * d.levels[0].K;
  EXPECT_NEAR(-Acl.trace(), 2 * kZeta * kOmega300, 1e-9 * kOmega300);
  EXPECT_NEAR(Acl.determinant(), kOmega300 * kOmega300, 1e-9 * kOmega300 * kOmega300);
  // x(0) is outside X_0 for this step, so there is an outer level, and x(0) lies in it.
  ASSERT_EQ(d.levels.size(), 2u);
  EXPECT_LT(level_guard(d.levels.back(), d.x0), 0.0);
}

TEST(NscDesignGeneral, AHurwitzModelKeepsTheFeedforwardOf4) {
  // For a Hurwitz A the steady state equals H = -(C A^-1 B~)^-1, x_r = -A^-1 B~ H y_r.
  const DesignModel m = third_order_model();
  DesignSpec s;
  s.Q = third_order_Q();
  const double y_r = 2e-6;
  const Design d = design(m, kUBar, y_r, s);
  const VectorXd AinvB = m.A.fullPivLu().solve(m.B);
  const double H = -1.0 / m.C.dot(AinvB);
  EXPECT_NEAR(d.H, H, 1e-12 * std::abs(H));
  EXPECT_TRUE(MatrixNear(d.x_r, VectorXd(-AinvB * H * y_r), 1e-12));
}

TEST(NscDesignGeneral, AnUnstableStabilisableModelIsDesignedAndAFarStepIsRefused) {
  // a1 > 0: a pole at about +1000 rad/s. Stabilisable, so level 0 exists; its loop is stable.
  const DesignModel m = companion_model(1.0e6, -2.0e3, kBTilde);
  DesignSpec s;
  s.Q = (Eigen::Vector2d(1e13, 1e5)).asDiagonal();
  s.levels_only_zero = true;
  const Design d = design(m, kUBar, 1e-6, s);
  const MatrixXd Acl = m.A + d.B * d.levels[0].K;
  EXPECT_LT(Acl.eigenvalues().real().maxCoeff(), 0.0);
  EXPECT_NEAR(d.H, -1.0 / m.C.dot(m.A.fullPivLu().solve(m.B)), 1e-12);
  // The NSC's invariant sets stay bounded for an unstable model: for a step close to
  // the actuator's reach, x(0) lies outside every X_rho.
  DesignSpec n;
  n.Q = s.Q;
  EXPECT_EQ(design_error_parameter([&] { design(m, kUBar, 10e-6, n); }), "step");
}

TEST(NscDesignGeneral, ModelsWithoutAFeedbackOrASteadyStateAreNamed) {
  // Not stabilisable: the unstable mode x1' = x1 is not driven by the input.
  DesignModel u;
  u.A = (Eigen::Matrix2d() << 1.0, 0.0, 0.0, -1.0).finished();
  u.B = Eigen::Vector2d(0.0, 1.0);
  u.C = Eigen::RowVector2d(1.0, 1.0);
  DesignSpec q;
  q.Q = MatrixXd::Identity(2, 2);
  EXPECT_EQ(design_error_parameter([&] { design(u, kUBar, 1e-6, q); }), "design_model");
  EXPECT_NE(design_error_message([&] { design(u, kUBar, 1e-6, q); }).find("not stabilisable"), std::string::npos);
  // A zero at s = 0 (the output is the velocity): no constant input holds y at y_r.
  DesignModel v = companion_model(kA1, kA2, kBTilde);
  v.C = Eigen::RowVector2d(0.0, 1.0);
  EXPECT_EQ(design_error_parameter([&] { design(v, kUBar, 1e-6, q); }), "design_model");
  EXPECT_NE(design_error_message([&] { design(v, kUBar, 1e-6, q); }).find("no steady state"), std::string::npos);
}

TEST(NscDesignGeneral, ErrorsNameTheInputToBlame) {
  DesignSpec s = spec300();
  EXPECT_EQ(design_error_parameter([&] { design(companion_model(kA1, kA2, kBTilde), kUBar, 13e-6, s); }), "step");
  DesignSpec q;
  q.Q = (Eigen::Matrix2d() << 1.0, 2.0, 2.0, 1.0).finished();  // indefinite
  EXPECT_EQ(design_error_parameter([&] { design(companion_model(kA1, kA2, kBTilde), kUBar, 1e-6, q); }), "Q");
  DesignSpec z = spec300();
  z.omega = 2 * M_PI * 280;  // (40) fails
  EXPECT_EQ(design_error_parameter([&] { design(companion_model(kA1, kA2, kBTilde), kUBar, 5e-6, z); }), "zeta");
}

// --- checks: warn and an explicit rho_N ---------------------------------------

TEST(NscDesignOptions, WarnOnlyReportsAFailed40AsAWarningAndStillDesigns) {
  // omega = 2 pi 280, zeta = 0.785: (40) fails (q2 < 0), yet the CARE has a
  // stabilising solution (the paper's printed design).
  DesignSpec s = spec300();
  s.omega = 2 * M_PI * 280;
  s.warn_only = true;
  const Design d = design(companion_model(kA1, kA2, kBTilde), 1.29e-6, 0.5e-6, s);
  EXPECT_LT(d.Q(1, 1), 0.0);
  bool found = false;
  for (const auto& c : d.checks)
    if (c.name == "eq40_zeta") {
      found = true;
      EXPECT_FALSE(c.passed);
      EXPECT_EQ(c.severity, Check::Severity::warning);
      EXPECT_STREQ(check_label(c), "warn");
    } else if (c.name == "riccati_residual" || c.name == "P_positive_definite") {
      EXPECT_TRUE(c.passed) << c.detail;
    }
  EXPECT_TRUE(found);
  // The level-0 loop is stable with the poles placed by (36)-(38) all the same.
  const MatrixXd Acl = companion_model(kA1, kA2, kBTilde).A + d.B * d.levels[0].K;
  EXPECT_NEAR(-Acl.trace(), 2 * kZeta * s.omega.value(), 1e-9 * s.omega.value());
}

TEST(NscDesignOptions, AnExplicitRhoNIsTheOuterLevelAndMustContainX0) {
  const DesignModel m = companion_model(kA1, kA2, kBTilde);
  DesignSpec s = spec300();
  const Design least = design(m, kUBar, 10e-6, s);
  ASSERT_EQ(least.levels.size(), 2u);
  const double rho_star = least.rho_star;
  s.rho_n = 2 * rho_star;
  const Design d = design(m, kUBar, 10e-6, s);
  ASSERT_EQ(d.levels.size(), 2u);
  EXPECT_EQ(d.levels.back().rho, 2 * rho_star);
  EXPECT_LT(level_guard(d.levels.back(), d.x0), 0.0);
  s.rho_n = 0.5 * rho_star;  // x(0) outside X_N
  EXPECT_EQ(design_error_parameter([&] { design(m, kUBar, 10e-6, s); }), "rho_n");
}

// ---------------------------------------------------------------------------

TEST(NscRootFinder, FindsKnownRoots) {
  EXPECT_NEAR(find_root_bracketed([](double x) { return std::cos(x); }, 0.0, 2.0), M_PI / 2,
              1e-13);
  EXPECT_NEAR(find_root_bracketed([](double x) { return x * x * x - 2.0; }, 0.0, 5.0),
              std::cbrt(2.0), 1e-13);
  // Very flat on one side (regula falsi stalls without the Illinois rule).
  EXPECT_NEAR(find_root_bracketed([](double x) { return std::pow(x, 9) - 1e-9; }, 0.0, 4.0),
              0.1, 1e-13);
  EXPECT_THROW(find_root_bracketed([](double x) { return x * x + 1.0; }, -1.0, 1.0),
               std::invalid_argument);
}

}  // namespace

}  // namespace test_nsc_design
