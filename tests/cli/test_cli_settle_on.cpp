// Settling judged on the measured position (metrics.settle_on: y_meas), as the
// paper's experiment could only judge it: through `pztsim run` on hifi_table1.yaml's
// NSC, the file holds both settling times, the one on y_meas is the settling time of
// the recorded y_meas trace recomputed here by the definition (the last sample outside
// the band, the band edge interpolated), the one on y is bit for bit that of the same
// run judged on y, and the table says which it uses. A bad value exits 2 at its key.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "cli_test_util.hpp"
#include "output/hdf5_reader.hpp"

namespace pztsim::cli_test {
namespace test_cli_settle_on {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

/// The settling time of samples (t, y − r) in the band δ, written out from the
/// definition in output/metrics.hpp: NaN when the last sample is outside; t_0 when
/// none is; else the interpolated crossing of the band edge after the last sample
/// outside.
double settling_time(const std::vector<double>& t, const std::vector<double>& y, const std::vector<double>& r,
                     double band) {
  const std::size_t n = t.size();
  std::size_t last_out = n;
  for (std::size_t k = 0; k < n; ++k)
    if (!(std::abs(y[k] - r[k]) <= band)) last_out = k;
  if (last_out == n) return t.front();
  if (last_out == n - 1) return std::nan("");
  const double e0 = y[last_out] - r[last_out], e1 = y[last_out + 1] - r[last_out + 1];
  const double edge = e0 > 0 ? band : -band;
  return t[last_out] + (t[last_out + 1] - t[last_out]) * (edge - e0) / (e1 - e0);
}

TEST(CliSettleOn, MeasuredPositionJudgesAndTheTrueOneIsKept) {
  TempDir d;
  const std::string sets = " --set 'cases=[1 um, -3 um]'";
  const auto meas = run_pztsim(
      "run " + example("hifi_table1.yaml") + sets + " --set metrics.settle_on=y_meas -o " + (d / "m.h5").string(), d);
  ASSERT_EQ(meas.code, 0) << meas.out << meas.err;
  const auto truth = run_pztsim("run " + example("hifi_table1.yaml") + sets + " -q -o " + (d / "y.h5").string(), d);
  ASSERT_EQ(truth.code, 0) << truth.out << truth.err;
  EXPECT_NE(meas.out.find("judged on the measured position y_meas"), std::string::npos) << meas.out;
  EXPECT_EQ(truth.out.find("judged on the measured position"), std::string::npos) << truth.out;

  const auto m = output::read_hdf5(d / "m.h5");
  const auto y = output::read_hdf5(d / "y.h5");
  ASSERT_EQ(m.size(), 8u);  // 4 controllers x 2 cases
  ASSERT_EQ(y.size(), 8u);
  int nsc = 0;
  for (std::size_t i = 0; i < m.size(); ++i) {
    SCOPED_TRACE(m[i].id);
    ASSERT_EQ(m[i].id, y[i].id);
    if (m[i].controller != "nsc") continue;
    ++nsc;
    const auto& mm = m[i].metrics;
    EXPECT_EQ(mm.settle_on, "y_meas");
    EXPECT_EQ(y[i].metrics.settle_on, "y");
    // The run itself is the same: the true position settles as when judged on y.
    EXPECT_EQ(mm.settled_true, y[i].metrics.settled);
    EXPECT_EQ(mm.settling_time_true_s, y[i].metrics.settling_time_s);
    EXPECT_EQ(m[i].trace.y, y[i].trace.y);
    // On y_meas, from the recorded trace by the definition (the output grid and the
    // event samples are what the metrics saw; y_meas is held between ADC samples).
    const auto& tr = m[i].trace;
    const double want = settling_time(tr.t, tr.y_meas, tr.r, mm.band_m);
    ASSERT_TRUE(mm.settled);
    EXPECT_NEAR(mm.settling_time_s, want, 1e-12);
    // The two judge different signals (y_meas lags through the sensor's filter and
    // the ADC's hold, and carries its noise), so they differ, by less than 1 ms here.
    EXPECT_NE(mm.settling_time_s, mm.settling_time_true_s);
    EXPECT_LT(std::abs(mm.settling_time_s - mm.settling_time_true_s), 1e-3);
  }
  EXPECT_EQ(nsc, 2);
}

TEST(CliSettleOn, ABadValueIsAnErrorAtItsKey) {
  TempDir d;
  write_file(d / "s.yaml",
             "name: s\n"
             "plant: {type: model35}\n"
             "controllers:\n  - {name: pid, type: pid, kp: 0.5, ki: 400 1/s}\n"
             "cases: [1 um]\n"
             "metrics:\n"
             "  settle_on: y_true\n");
  const auto r = run_pztsim("run " + (d / "s.yaml").string() + " -o " + (d / "out.h5").string(), d);
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("s.yaml:7:14: error: metrics.settle_on"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("y_meas"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "out.h5"));
}

}  // namespace
}  // namespace test_cli_settle_on
}  // namespace pztsim::cli_test
