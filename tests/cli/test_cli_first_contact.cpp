// What a new user meets in the first hour: unknown commands, `pztsim design` for
// every model-based controller, units that are declared or marked unknown.
#include <gtest/gtest.h>

#include <string>

#include "cli/cli_test_util.hpp"
#include "output/hdf5_reader.hpp"

namespace test_cli_first_contact {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

namespace {

using namespace pztsim::cli_test;

TEST(FirstContact, AnUnknownCommandIsNamedWithTheValidOnes) {
  const Result r = run("frobnicate x.yaml");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.out,
            "pztsim: error: unknown command 'frobnicate' (commands: run, design, bode, plot, montecarlo, report, tune, "
            "bound, validate, list; "
            "pztsim --help lists them)\n");
  const Result typo = run("rnu x.yaml");
  EXPECT_EQ(typo.code, 2);
  EXPECT_TRUE(contains(typo.out, "unknown command 'rnu'; did you mean 'run'?")) << typo.out;
}

TEST(FirstContact, DesignOfAQDesignHasNoOmegaAndNamesItsStateUnits) {
  // double_integrator_lag: three states declared [m, m/s, m], designs given by Q.
  const Result text = run("design " + example("double_integrator_lag.yaml"));
  ASSERT_EQ(text.code, 0) << text.out;
  EXPECT_FALSE(contains(text.out, "omega nan")) << text.out;
  EXPECT_FALSE(contains(text.out, " omega ")) << text.out;
  EXPECT_TRUE(contains(text.out, "(state [position_error m, velocity_error m/s, actuator_error m])")) << text.out;
  const Result json = run_stdout("design " + example("double_integrator_lag.yaml") + " --json");
  ASSERT_EQ(json.code, 0);
  EXPECT_TRUE(contains(json.out, "\"omega\":null,\"zeta\":null")) << json.out.substr(0, 400);
  EXPECT_TRUE(contains(json.out, "\"state_units\":[\"m\",\"m/s\",\"m\"]"));
}

TEST(FirstContact, DesignReportsLqControllersObserversAndTheFittedModel) {
  // lq is reported as nsc is; the observer of nsc_observer has a 3-entry gain M.
  const Result json = run_stdout("design " + example("double_integrator_lag.yaml") + " --json");
  ASSERT_EQ(json.code, 0);
  EXPECT_TRUE(contains(json.out, "\"controller\":\"lq\",\"controller_type\":\"lq\",\"case\":\"step_50nm\""));
  EXPECT_TRUE(contains(json.out, "\"observer\":{\"design\":\"kalman\",\"ts\":5e-05,\"M\":[["));
  const Result text = run("design " + example("double_integrator_lag.yaml"));
  EXPECT_TRUE(contains(text.out, "observer: steady-state Kalman, sampled every 50 us")) << text.out;
  // hifi_table1 fits its design models: the JSON carries the fit the text prints.
  const Result fit = run_stdout("design " + example("hifi_table1.yaml") + " --json");
  ASSERT_EQ(fit.code, 0);
  EXPECT_TRUE(contains(fit.out, "\"fitted_model\":{\"a1\":")) << fit.out.substr(0, 400);
}

TEST(FirstContact, ConditionsThatOnlyDescribeTheDesignAreNotFailures) {
  // At 50 nm x(0) lies inside X_0: (49) does not hold, which only means one level.
  const Result r = run("design " + example("paper_table1.yaml"));
  ASSERT_EQ(r.code, 0);
  EXPECT_FALSE(contains(r.out, "[FAIL]")) << r.out;
  EXPECT_TRUE(contains(r.out, "[info] eq49_x0_outside_X0")) << r.out;
}

TEST(FirstContact, ValidatePrintsTheWarningsTheRunsWouldStore) {
  // A step inside the band, a bare (metre) u_bar, and (40) relaxed by checks: warn.
  const Result r = run("validate " + example("paper_table1_printed_bound.yaml") +
                       " --set 'controllers[0].omega=280 Hz' --set controllers[0].checks=warn"
                       " --set 'cases=[\"500 nm\", \"12 nm\"]' --set plant.u_bar=12.5");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(contains(r.out, ", 3 warnings\n")) << r.out;
  EXPECT_TRUE(contains(r.out, "warning: nsc on step_12nm: the step of 12 nm is not larger than the settling band"))
      << r.out;
  EXPECT_TRUE(contains(r.out, "warning: nsc on step_500nm: plant.u_bar = 12.5 m is more than 1 cm")) << r.out;
  EXPECT_TRUE(contains(r.out, "warning: nsc on step_500nm: design: eq40_zeta:")) << r.out;
  // The default scenario has none.
  const Result clean = run("validate " + example("paper_table1_printed_bound.yaml"));
  EXPECT_FALSE(contains(clean.out, "warning")) << clean.out;
}

const char* kGeneral = R"(name: general
plant:
  type: state_space
  A: [[0, 1, 0], [0, 0, 1e6], [0, 0, -1e4]]
  B: [0, 0, 1e4]
  C: [1, 0, 0]
controllers:
  - name: nsc
    type: nsc
    design_model: {A: [[0, 1, 0], [0, 0, 1e6], [0, 0, -1e4]], B: [0, 0, 1e4], C: [1, 0, 0]}
    Q: [[8e10, 0, 0], [0, 2e4, 0], [0, 0, 1e9]]
cases: [1 um]
)";

TEST(FirstContact, UnitsOfAGeneralStateSpacePlantAreDeclaredOrUnknown) {
  TempDir dir;
  write(dir / "g.yaml", kGeneral);
  ASSERT_EQ(run("run -q " + (dir / "g.yaml").string() + " -o " + (dir / "g.h5").string()).code, 0);
  const auto runs = pztsim::output::read_hdf5(dir / "g.h5");
  ASSERT_EQ(runs.size(), 1u);
  using V = std::vector<std::string>;
  EXPECT_EQ(runs[0].trace.x_units, (V{"unknown", "unknown", "unknown"}));
  EXPECT_EQ(runs[0].trace.x_names, (V{"x1", "x2", "x3"}));
  EXPECT_EQ(runs[0].trace.xe_units, (V{"unknown", "unknown", "unknown"}));

  // Declared on the plant, and the design model is the plant: both carry them.
  std::string declared = kGeneral;
  declared.replace(declared.find("  C: [1, 0, 0]\n"), 15,
                   "  C: [1, 0, 0]\n  state_names: [y, v, a]\n  state_units: [m, m/s, m]\n");
  write(dir / "d.yaml", declared);
  ASSERT_EQ(run("run -q " + (dir / "d.yaml").string() + " -o " + (dir / "d.h5").string()).code, 0);
  const auto d = pztsim::output::read_hdf5(dir / "d.h5");
  EXPECT_EQ(d[0].trace.x_units, (V{"m", "m/s", "m"}));
  EXPECT_EQ(d[0].trace.x_names, (V{"y", "v", "a"}));
  EXPECT_EQ(d[0].trace.xe_units, (V{"m", "m/s", "m"}));
  EXPECT_EQ(d[0].trace.xe_names, (V{"y_error", "v_error", "a_error"}));
}

}  // namespace

}  // namespace test_cli_first_contact
