// `pztsim bode` end to end: the reference (1) only with bode.reference: plant1, the
// plant's own numbers (DC gain, -3 dB bandwidth, peak) against the analytic transfer
// function of the plant computed here, the default file name, and the refusal to
// overwrite a run file.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <hdf5.h>

#include "cli/cli_test_util.hpp"

namespace test_cli_bode {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

namespace fs = std::filesystem;

namespace {

constexpr double kPi = std::numbers::pi;

using namespace pztsim::cli_test;

std::string g17(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// The test plant: G(s) = k wn^2 / (s^2 + 2 zeta wn s + wn^2), a resonant second
// order with a peak inside the range and its -3 dB point above the peak.
constexpr double kK = 2.0, kFn = 500.0, kZeta = 0.2;
const double kWn = 2 * kPi * kFn;

std::string second_order_scenario(const std::string& extra_bode = "") {
  return "name: resonant\n"
         "plant:\n"
         "  type: state_space\n"
         "  A: [[0, 1], [" + g17(-kWn * kWn) + ", " + g17(-2 * kZeta * kWn) + "]]\n"
         "  B: [0, " + g17(kK * kWn * kWn) + "]\n"
         "  C: [1, 0]\n"
         "controllers:\n"
         "  - name: pid\n"
         "    type: pid\n"
         "    kp: 0.1\n"
         "cases: [100 nm]\n"
         "duration: 2 ms\n"
         "bode:\n"
         "  f_min: 10 Hz\n"
         "  f_max: 5 kHz\n"
         "  points: 300\n"
         "  sweep_points: 3\n"
         "  sweep_f_max: 1 kHz\n" + extra_bode;
}

const char* kModel35 = R"(name: tiny
plant:
  type: model35
controllers:
  - name: nsc
    type: nsc
cases: [500 nm]
duration: 2 ms
bode:
  sweep: false
  points: 100
)";

// --- reading the file ---------------------------------------------------------

struct H5File {
  explicit H5File(const fs::path& p) : id(H5Fopen(p.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)) {}
  ~H5File() {
    if (id >= 0) H5Fclose(id);
  }
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;
  bool has(const char* path) const { return H5Lexists(id, path, H5P_DEFAULT) > 0; }
  bool has_attr(const char* obj, const char* name) const { return H5Aexists_by_name(id, obj, name, H5P_DEFAULT) > 0; }
  std::optional<double> attr(const char* obj, const char* name) const {
    if (!has_attr(obj, name)) return std::nullopt;
    const hid_t a = H5Aopen_by_name(id, obj, name, H5P_DEFAULT, H5P_DEFAULT);
    double v = NAN;
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(a);
    return v;
  }
  std::vector<double> dataset(const char* path) const {
    const hid_t d = H5Dopen2(id, path, H5P_DEFAULT);
    const hid_t sp = H5Dget_space(d);
    const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp));
    std::vector<double> v(n);
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Sclose(sp);
    H5Dclose(d);
    return v;
  }
  hid_t id;
};

/// The numbers of the "plant TYPE, linearised: DC gain ..." line; nullopt when the
/// line is not there in this form.
struct PlantLine {
  double dc_db, bw_hz, peak_db, peak_hz;
};
std::optional<PlantLine> plant_line(const std::string& out, const std::string& type) {
  const std::string head = "plant " + type + ", linearised: DC gain ";
  const auto i = out.find(head);
  if (i == std::string::npos) return std::nullopt;
  PlantLine p{};
  if (std::sscanf(out.c_str() + i + head.size(), "%lf dB, -3 dB bandwidth %lf Hz, peak %lf dB at %lf Hz",
                  &p.dc_db, &p.bw_hz, &p.peak_db, &p.peak_hz) != 4)
    return std::nullopt;
  return p;
}

// --- the independent expectations ---------------------------------------------

double db(double x) { return 20 * std::log10(x); }

/// The test plant at s = j 2 pi f.
std::complex<double> second_order(double f) {
  const std::complex<double> s(0, 2 * kPi * f);
  return kK * kWn * kWn / (s * s + 2 * kZeta * kWn * s + kWn * kWn);
}

/// Model (1) of the paper, 1/((tau0 s + 1)^2 (tau1 s + 1)^3), at s = j 2 pi f.
std::complex<double> model1(double f) {
  const std::complex<double> s(0, 2 * kPi * f);
  return 1.0 / (std::pow(0.8e-3 * s + 1.0, 2) * std::pow(32e-6 * s + 1.0, 3));
}

// --- tests --------------------------------------------------------------------

TEST(CliBode, WithoutAReferenceThereIsNoModel1AndThePlantNumbersAreTheAnalyticOnes) {
  TempDir d;
  write(d / "ss.yaml", second_order_scenario());
  const fs::path h5 = d / "ss_bode.h5";
  const Result b = run("bode " + (d / "ss.yaml").string() + " -q -o " + h5.string());
  ASSERT_EQ(b.code, 0) << b.out;

  // Nothing of (1): no line, no curve, no attribute; the plot is drawn without it.
  EXPECT_EQ(b.out.find("(1)"), std::string::npos) << b.out;
  EXPECT_EQ(b.out.find("chain"), std::string::npos) << b.out;
  EXPECT_NE(b.out.find("sweep vs linearised: max |dmag| = "), std::string::npos) << b.out;
  EXPECT_TRUE(fs::exists(d / "ss_bode.png"));
  const H5File f(h5);
  ASSERT_GE(f.id, 0);
  EXPECT_TRUE(f.has("/bode/linearized"));
  EXPECT_TRUE(f.has("/bode/sweep"));
  EXPECT_FALSE(f.has("/bode/model1"));
  EXPECT_FALSE(f.has_attr("/bode", "max_db_linearized_vs_model1_to_2kHz"));
  EXPECT_FALSE(f.has_attr("/bode", "max_deg_linearized_vs_model1_to_1kHz"));

  // Analytic: G(0) = k; the resonance peak k / (2 zeta sqrt(1 - zeta^2)) at
  // wn sqrt(1 - 2 zeta^2); |G| = k / sqrt(2) at wn sqrt(1 - 2 zeta^2 + sqrt((1 - 2 zeta^2)^2 + 1)).
  const double dc_db = db(kK);
  const double q = 1 - 2 * kZeta * kZeta;
  const double peak_db = db(kK / (2 * kZeta * std::sqrt(1 - kZeta * kZeta)));
  const double peak_hz = kFn * std::sqrt(q);
  const double bw_hz = kFn * std::sqrt(q + std::sqrt(q * q + 1));
  // The file's attributes, at full precision. The linearisation of a linear plant by
  // central differences is exact up to rounding.
  EXPECT_NEAR(f.attr("/bode", "dc_gain_db").value_or(NAN), dc_db, 1e-6);
  EXPECT_NEAR(f.attr("/bode", "bandwidth_3db_hz").value_or(NAN) / bw_hz, 1.0, 1e-7);
  EXPECT_NEAR(f.attr("/bode", "peak_db").value_or(NAN), peak_db, 1e-6);
  // The peak is flat: its frequency is known to about sqrt(rounding).
  EXPECT_NEAR(f.attr("/bode", "peak_hz").value_or(NAN) / peak_hz, 1.0, 1e-5);
  // The printed line, to its printed digits.
  const auto p = plant_line(b.out, "state_space");
  ASSERT_TRUE(p.has_value()) << b.out;
  EXPECT_NEAR(p->dc_db, dc_db, 0.0005 + 1e-9) << b.out;
  EXPECT_NEAR(p->bw_hz, bw_hz, 0.05 + 1e-9) << b.out;
  EXPECT_NEAR(p->peak_db, peak_db, 0.0005 + 1e-9) << b.out;
  EXPECT_NEAR(p->peak_hz, peak_hz, 0.05 + 1e-3) << b.out;

  // The curve itself is the analytic response (the numbers above are not all it has).
  const auto fr = f.dataset("/bode/linearized/f");
  const auto mag = f.dataset("/bode/linearized/mag_db");
  ASSERT_EQ(fr.size(), 300u);
  double worst = 0;
  for (std::size_t i = 0; i < fr.size(); ++i)
    worst = std::max(worst, std::abs(mag[i] - db(std::abs(second_order(fr[i])))));
  EXPECT_LT(worst, 1e-6);
}

TEST(CliBode, Model35DcGainIsMinusBOverA1AndTheBandwidthMayLieAboveTheRange) {
  TempDir d;
  write(d / "m.yaml", kModel35);
  const Result b = run("bode " + (d / "m.yaml").string() + " -q --no-png -o " + (d / "m.h5").string());
  ASSERT_EQ(b.code, 0) << b.out;
  EXPECT_EQ(b.out.find("(1)"), std::string::npos) << b.out;
  EXPECT_EQ(b.out.find("sweep vs"), std::string::npos) << b.out;  // bode.sweep: false
  const H5File f(d / "m.h5");
  EXPECT_FALSE(f.has("/bode/model1"));
  EXPECT_FALSE(f.has("/bode/sweep"));
  // Model (35), x' = [0 1; a1 a2] x + [0; b] u, y = x1 with the documented defaults:
  // G(s) = b / (s^2 - a2 s - a1), G(0) = -b / a1.
  const double a1 = -1.1109e6, a2 = -1.9227e3, bt = 1.1409e6;
  EXPECT_NEAR(f.attr("/bode", "dc_gain_db").value_or(NAN), db(-bt / a1), 1e-6);
  // |G|^2 = b^2 / ((-a1 - w^2)^2 + a2^2 w^2) = G(0)^2 / 2 = b^2 / (2 a1^2):
  // w^4 + (a2^2 + 2 a1) w^2 - a1^2 = 0.
  const double B = a2 * a2 + 2 * a1, C = -a1 * a1;
  const double w2 = (-B + std::sqrt(B * B - 4 * C)) / 2;
  const double bw_hz = std::sqrt(w2) / (2 * kPi);
  EXPECT_NEAR(f.attr("/bode", "bandwidth_3db_hz").value_or(NAN) / bw_hz, 1.0, 1e-7);
  const auto p = plant_line(b.out, "model35");
  ASSERT_TRUE(p.has_value()) << b.out;
  EXPECT_NEAR(p->bw_hz, bw_hz, 0.05 + 1e-9);

  // Up to 100 Hz the -3 dB point (about 123 Hz) is above the range: said so, no attribute.
  const Result c = run("bode " + (d / "m.yaml").string() + " -q --no-png --set bode.f_max=100Hz" +
                       " --set bode.sweep_f_max=100Hz -o " + (d / "m100.h5").string());
  ASSERT_EQ(c.code, 0) << c.out;
  EXPECT_NE(c.out.find(", -3 dB bandwidth above f_max = 100 Hz, peak "), std::string::npos) << c.out;
  EXPECT_FALSE(H5File(d / "m100.h5").has_attr("/bode", "bandwidth_3db_hz"));
}

TEST(CliBode, WithReferencePlant1TheFileAndTheOutputCompareWithModel1) {
  TempDir d;
  write(d / "ss.yaml", second_order_scenario("  reference: plant1\n"));
  const fs::path h5 = d / "ss.h5";
  const Result b = run("bode " + (d / "ss.yaml").string() + " -q --no-png -o " + h5.string());
  ASSERT_EQ(b.code, 0) << b.out;
  const H5File f(h5);
  ASSERT_TRUE(f.has("/bode/model1"));
  const auto fr = f.dataset("/bode/model1/f");
  const auto m1 = f.dataset("/bode/model1/mag_db");
  const auto lin = f.dataset("/bode/linearized/mag_db");
  ASSERT_EQ(fr.size(), m1.size());
  ASSERT_EQ(fr.size(), lin.size());
  // The file's model1 is (1) here; the deviation up to 2 kHz is the analytic one.
  double worst = 0, worst_f = 0;
  for (std::size_t i = 0; i < fr.size(); ++i) {
    EXPECT_NEAR(m1[i], db(std::abs(model1(fr[i]))), 1e-9);
    const double dev = std::abs(db(std::abs(second_order(fr[i]))) - db(std::abs(model1(fr[i]))));
    if (fr[i] <= 2000 * (1 + 1e-12) && dev > worst) worst = dev, worst_f = fr[i];
  }
  EXPECT_NEAR(f.attr("/bode", "max_db_linearized_vs_model1_to_2kHz").value_or(NAN), worst, 1e-6);
  EXPECT_TRUE(f.has_attr("/bode", "max_deg_linearized_vs_model1_to_1kHz"));
  double shown = NAN, shown_f = NAN;
  const auto i = b.out.find("linearised vs (1): max |dmag| = ");
  ASSERT_NE(i, std::string::npos) << b.out;
  ASSERT_EQ(std::sscanf(b.out.c_str() + i, "linearised vs (1): max |dmag| = %lf dB at %lf Hz", &shown, &shown_f), 2);
  EXPECT_NEAR(shown, worst, 0.0005 + 1e-9);
  EXPECT_NEAR(shown_f, worst_f, 0.05 + 1e-9);
  // The plant's own line is still there, before the comparison.
  EXPECT_LT(b.out.find("plant state_space, linearised: DC gain "), i) << b.out;
}

TEST(CliBode, Plant1AgainstItsOwnReferenceDeviatesByNothing) {
  TempDir d;
  std::string yaml = kModel35;
  yaml.replace(yaml.find("type: model35"), 13, "type: plant1");
  yaml += "  reference: plant1\n";
  write(d / "p1.yaml", yaml);
  const Result b = run("bode " + (d / "p1.yaml").string() + " -q --no-png -o " + (d / "p1.h5").string());
  ASSERT_EQ(b.code, 0) << b.out;
  EXPECT_NE(b.out.find("linearised vs (1): max |dmag| = 0.000 dB"), std::string::npos) << b.out;
  // (1): |G|^2 = 1 / ((1 + x0^2)^2 (1 + x1^2)^3) with x = w tau; -3 dB where it is 1/2,
  // found here by bisection on that closed form.
  const auto g2 = [](double f) {
    const double w = 2 * kPi * f;
    return 1 / (std::pow(1 + std::pow(w * 0.8e-3, 2), 2) * std::pow(1 + std::pow(w * 32e-6, 2), 3));
  };
  double lo = 1, hi = 5000;
  for (int k = 0; k < 200; ++k) ((g2(0.5 * (lo + hi)) >= 0.5) ? lo : hi) = 0.5 * (lo + hi);
  const H5File f(d / "p1.h5");
  EXPECT_NEAR(f.attr("/bode", "dc_gain_db").value_or(NAN), 0.0, 1e-6);
  EXPECT_NEAR(f.attr("/bode", "bandwidth_3db_hz").value_or(NAN) / lo, 1.0, 1e-7);
  // Monotone: the peak is the lowest frequency.
  EXPECT_NEAR(f.attr("/bode", "peak_hz").value_or(NAN), 1.0, 1e-12);
}

/// A scenario on `plant` (YAML lines under plant:) without a sweep; open loop, so that a
/// plant with direct feedthrough makes no algebraic loop when the run is checked.
std::string plant_scenario(const std::string& plant) {
  return "name: p\nplant:\n" + plant +
         "controllers:\n  - name: ol\n    type: open_loop\n    input: position\n"
         "    sine: {offset: 0 nm, amplitude: 100 nm, frequency: 1 kHz}\n"
         "cases:\n  - name: sine\nduration: 2 ms\nbode:\n  sweep: false\n  points: 200\n";
}

TEST(CliBode, ASingularAWithAFiniteDcGainAPoleAtZeroAndAZeroAtZero) {
  TempDir d;
  // An integrator the input cannot reach (like the Bouc-Wen memory of a stage_chain):
  // A is singular, G(s) = 2 * 100 / (s + 100), G(0) = 2, -3 dB at 100 rad/s.
  write(d / "u.yaml", plant_scenario("  type: state_space\n  A: [[0, 0], [0, -100]]\n  B: [0, 100]\n"
                                     "  C: [0, 2]\n"));
  const Result u = run("bode " + (d / "u.yaml").string() + " -q --no-png -o " + (d / "u.h5").string());
  ASSERT_EQ(u.code, 0) << u.out;
  const H5File fu(d / "u.h5");
  EXPECT_NEAR(fu.attr("/bode", "dc_gain_db").value_or(NAN), db(2), 1e-6);
  EXPECT_NEAR(fu.attr("/bode", "bandwidth_3db_hz").value_or(NAN) / (100 / (2 * kPi)), 1.0, 1e-7);

  // G(s) = 100 / (s (s + 100)): a pole at s = 0, so no DC gain and no bandwidth.
  write(d / "i.yaml", plant_scenario("  type: state_space\n  A: [[0, 1], [0, -100]]\n  B: [0, 100]\n"
                                     "  C: [1, 0]\n"));
  const Result i = run("bode " + (d / "i.yaml").string() + " -q --no-png -o " + (d / "i.h5").string());
  ASSERT_EQ(i.code, 0) << i.out;
  EXPECT_NE(i.out.find("plant state_space, linearised: no finite DC gain (a pole at s = 0), peak "),
            std::string::npos) << i.out;
  const H5File fi(d / "i.h5");
  EXPECT_FALSE(fi.has_attr("/bode", "dc_gain_db"));
  EXPECT_FALSE(fi.has_attr("/bode", "bandwidth_3db_hz"));
  // |G| falls with f: the peak is at f_min = 1 Hz, |G| = 100 / (w sqrt(w^2 + 100^2)).
  const double w = 2 * kPi;
  EXPECT_NEAR(fi.attr("/bode", "peak_db").value_or(NAN), db(100 / (w * std::sqrt(w * w + 1e4))), 1e-6);

  // G(s) = s / (s + 100): a zero at s = 0.
  write(d / "z.yaml", plant_scenario("  type: transfer_function\n  num: [1, 0]\n  den: [1, 100]\n"));
  const Result z = run("bode " + (d / "z.yaml").string() + " -q --no-png -o " + (d / "z.h5").string());
  ASSERT_EQ(z.code, 0) << z.out;
  EXPECT_NE(z.out.find("plant transfer_function, linearised: DC gain 0 ("), std::string::npos) << z.out;
  EXPECT_FALSE(H5File(d / "z.h5").has_attr("/bode", "dc_gain_db"));
}

TEST(CliBode, TheDefaultFileIsTheRunFileWithBodeBeforeH5) {
  TempDir d;
  write(d / "t.yaml", kModel35);
  // Without output.file: results/<name>.h5 is the run file, results/<name>_bode.h5 the bode file.
  const Result b = run("bode t.yaml -q --no-png", d.path().string());
  ASSERT_EQ(b.code, 0) << b.out;
  EXPECT_TRUE(fs::exists(d / "results/tiny_bode.h5"));
  EXPECT_FALSE(fs::exists(d / "results/tiny.h5"));
  // With output.file: its stem with _bode.
  write(d / "o.yaml", std::string(kModel35) + "output:\n  file: out/sub/run.h5\n");
  const Result o = run("bode o.yaml -q --no-png", d.path().string());
  ASSERT_EQ(o.code, 0) << o.out;
  EXPECT_TRUE(fs::exists(d / "out/sub/run_bode.h5"));
  EXPECT_FALSE(fs::exists(d / "out/sub/run.h5"));
  // ... and the run writes output.file, so the two live side by side.
  ASSERT_EQ(run("run o.yaml -q", d.path().string()).code, 0);
  EXPECT_EQ(run("bode o.yaml -q --no-png", d.path().string()).code, 0);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(d / "out/sub")) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"run.csv", "run.h5", "run_bode.h5"}));
}

TEST(CliBode, RefusesToOverwriteARunFile) {
  TempDir d;
  write(d / "t.yaml", kModel35);
  const fs::path h5 = d / "t.h5";
  ASSERT_EQ(run("run " + (d / "t.yaml").string() + " -q -o " + h5.string()).code, 0);
  const std::string before = slurp(h5);
  const auto names_before = d.names();
  const Result b = run("bode " + (d / "t.yaml").string() + " -o " + h5.string());
  EXPECT_EQ(b.code, 2);
  EXPECT_EQ(b.out, h5.string() +
                       ": error: the file holds the runs of pztsim run (group /runs); pztsim bode does not overwrite "
                       "a run file: give another -o FILE.h5, or remove it\n");
  EXPECT_EQ(slurp(h5), before);
  EXPECT_EQ(d.names(), names_before);  // no PNG, no .partial
  // A bode file is overwritten, as before.
  const fs::path bf = d / "b.h5";
  ASSERT_EQ(run("bode " + (d / "t.yaml").string() + " -q --no-png -o " + bf.string()).code, 0);
  EXPECT_EQ(run("bode " + (d / "t.yaml").string() + " -q --no-png -o " + bf.string()).code, 0);
}

}  // namespace

}  // namespace test_cli_bode
