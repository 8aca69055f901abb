// Per-sample solve time of the MPC (controllers/mpc.hpp) on model (35) at 20 kHz,
// against the 50 µs sample period of the paper's DSP.
//
// A closed loop on the ZOH model x_{k+1} = Ad x_k + Bd u_k runs a set-point
// sequence 0 → 0.5 → 5 → 10 → 0.5 → −5 → 0 µm, 200 samples (10 ms) per set-point,
// |u| ≤ 12.5 µm: the large steps saturate the input for tens of samples (cold QP
// solves with up to N active bounds at each set-point change), the small ones do
// not. Every MpcLaw::solve (bounds, linear term, QP, move) is timed on its own
// with std::chrono::steady_clock; the counters are the median, the 99th percentile
// (nearest rank) and the largest of those times over all iterations, in µs, with
// the share of samples whose first move is at a bound and the mean QP steps.
// range(0): horizon N; range(1): 1 with the rate bound Δ = 0.02 m/s (1 µm per
// sample), 0 without.
//
//   cmake -DPZTSIM_BUILD_BENCH=ON … && ./build/bench/bench_mpc
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "controllers/mpc.hpp"
#include "models/paper_plants.hpp"

namespace {

constexpr double kTs = 1.0 / 20e3;  // s
constexpr double kUbar = 12.5e-6;   // m
constexpr int kSamplesPerSetPoint = 200;

double percentile(const std::vector<double>& sorted, double p) {
  const auto n = sorted.size();
  const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(n)));
  return sorted[std::clamp<std::size_t>(rank, 1, n) - 1];
}

void BM_MpcSolvePerSample(benchmark::State& state) {
  using namespace pztsim;
  const int N = static_cast<int>(state.range(0));
  const bool rate = state.range(1) != 0;
  const nsc::DesignModel model = nsc::companion_model(kPaperA1, kPaperA2, kPaperBTilde);
  const std::vector<double> set_points = {0.5e-6, 5e-6, 10e-6, 0.5e-6, -5e-6, 0.0};  // m
  std::vector<MpcLaw> laws;
  laws.reserve(set_points.size());
  MpcSpec spec;
  spec.horizon = N;
  spec.sample_period = kTs;
  if (rate) spec.rate_bound = 0.02;  // m/s
  for (double y : set_points) laws.emplace_back(design_mpc(model, kUbar, y, spec));
  const Eigen::MatrixXd Ad = laws.front().design().Ad;
  const Eigen::VectorXd Bd = laws.front().design().Bd.col(0);

  std::vector<double> times_us;
  times_us.reserve(static_cast<std::size_t>(state.max_iterations) * set_points.size() * kSamplesPerSetPoint);
  std::vector<double> codes(static_cast<std::size_t>(N), 0.0);
  long clipped = 0, qp_steps = 0, fallbacks = 0;
  Eigen::VectorXd x(2), xn(2);
  for (auto _ : state) {
    x.setZero();
    double u = 0.0;
    std::fill(codes.begin(), codes.end(), 0.0);
    for (auto& law : laws) {
      for (int k = 0; k < kSamplesPerSetPoint; ++k) {
        const auto t0 = std::chrono::steady_clock::now();
        const MpcStep s = law.solve({x.data(), 2}, u, codes);
        const auto t1 = std::chrono::steady_clock::now();
        times_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
        clipped += s.clipped;
        qp_steps += s.iterations;
        fallbacks += s.fallback;
        u = s.u;
        xn.noalias() = Ad * x;
        xn += Bd * u;
        x = xn;
      }
    }
    benchmark::DoNotOptimize(x.data());
  }
  if (fallbacks > 0) state.SkipWithError("a QP did not solve (fallback)");
  std::sort(times_us.begin(), times_us.end());
  const double samples = static_cast<double>(times_us.size());
  state.counters["median_us"] = percentile(times_us, 0.5);
  state.counters["p99_us"] = percentile(times_us, 0.99);
  state.counters["max_us"] = times_us.back();
  state.counters["budget_us"] = kTs * 1e6;
  state.counters["clipped_pct"] = 100.0 * static_cast<double>(clipped) / samples;
  state.counters["qp_steps_mean"] = static_cast<double>(qp_steps) / samples;
  state.counters["samples"] = samples;
}
BENCHMARK(BM_MpcSolvePerSample)
    ->ArgsProduct({{10, 20, 40}, {0, 1}})
    ->ArgNames({"N", "rate"})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
