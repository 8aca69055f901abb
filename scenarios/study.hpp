#pragma once
/// \file
/// A Monte Carlo study compiled from a scenario's `montecarlo:` section
/// (scenario.hpp: MonteCarloSpec): each perturbed path resolved on the loaded scenario
/// with its defaults, the arguments of its distribution turned into SI numbers, the
/// specifications parsed, and the design of experiments made (core/sampling.hpp).
/// compile_study() runs when the scenario loads, so a bad section fails before
/// anything runs, with FILE:LINE:COL at the key (the loader turns ConfigIssue into a
/// positioned error).
///
/// Arguments. Each is a quantity in the unit of the key at the parameter's path
/// ("5 nm", "-1.2e6 1/s^2", a bare number in SI), or a percentage of the key's nominal
/// value x₀ (the value of the loaded scenario):
///   a width (sigma)                      "P %" → |x₀| · P/100
///   a value (mean, median, low, mode, high, values, levels)
///                                        "P %" → x₀ · (1 + P/100)   ("-5 %", "+5 %")
/// A relative width of a key whose nominal value is 0 is refused (it would be 0).
/// `%` is legal only there and in a specification on overshoot ("5 %" = 0.05): the keys
/// of a scenario, dimensionless or not, never take it.
///
/// Sample i. The design gives u_i ∈ (0, 1)^d (random, lhs, sobol, saltelli) or level
/// indices (grid); parameter j takes quantile_j(u_ij) or levels_j[k_ij]. draw(i) is a
/// pure function of (seed, N, i): the same on any thread, in any order.
///
/// Saltelli (montecarlo.method: saltelli, core/sensitivity.hpp). N = montecarlo.samples
/// (or -n) base points, d = k parameters: the design is SampleDesign::sobol(seed, N, 2k)
/// and the study runs N·(k + 2) samples, sample i = j·(k + 2) + b being block b of base
/// point j (b = 0: A_j, the first k coordinates of Sobol point j; b = 1: B_j, the last
/// k; b = 2 + m: A_j with column m from B_j); saltelli_point() makes u_i. A prefix of
/// whole groups is the design of fewer base points. Such a study takes no stop.width
/// (its samples are not independent draws) and N enters its identity, as for lhs.
///
/// Specifications: a run passes a spec when its metric is finite and within the bound;
/// a run that did not settle, or failed, fails every spec (StudySpec::passes takes
/// that from the caller).

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/distributions.hpp"
#include "core/sampling.hpp"
#include "core/sensitivity.hpp"
#include "scenarios/params.hpp"
#include "scenarios/scenario.hpp"

namespace pztsim::scenario {

/// One perturbed parameter, resolved.
struct StudyParameter {
  std::string path;               ///< canonical
  std::vector<std::string> also;  ///< canonical: keys set to the same value (montecarlo.parameters[i].also)
  Unit unit = Unit::Dimensionless;
  double nominal = 0;                        ///< SI, the loaded scenario's value
  std::optional<Distribution> distribution;  ///< random, lhs, sobol
  std::vector<double> levels;                ///< grid, SI
  /// Its column in the table: the path with [ ] and . as _ (plant_flexure_modes_0_frequency).
  std::string column;
};

/// One specification, parsed.
struct StudySpec {
  std::string name, metric;
  bool at_most = true;  ///< metric <= bound; false: metric >= bound
  double bound = 0;     ///< SI
  /// True when value is finite and within the bound.
  bool passes(double value) const;
};

/// The unit of a metric of the study table ("s", "1", "m*s", "m", "count").
std::string_view metric_unit(std::string_view metric);

struct StudyPlan {
  /// The design the points come from (sobol for a saltelli study).
  DesignMethod method = DesignMethod::random;
  /// montecarlo.method: saltelli (design: sobol of dimension 2k, see the file comment).
  bool saltelli = false;
  std::uint64_t samples = 0;       ///< N (a grid: the product of the level counts; saltelli: N·(k + 2))
  std::uint64_t base_samples = 0;  ///< N, the base points of a saltelli study (= samples otherwise)
  std::uint64_t seed = 0;
  bool per_sample_design = false;
  std::vector<StudyParameter> parameters;
  std::vector<StudySpec> specs;
  double stop_width = 0;
  long traces_first = 0;
  long traces_worst = 0;
  double position_limit = 0;
  std::optional<SampleDesign> design;

  /// The parameter values of sample i (SI), one per parameter.
  void draw(std::uint64_t i, std::span<double> values) const;
  /// The layout of a saltelli study's samples: {base_samples, parameters.size()}.
  SaltelliLayout saltelli_layout() const { return {base_samples, parameters.size()}; }
};

/// True when the scenario lists study parameters (montecarlo.parameters).
bool is_study(const Scenario& s);

/// Overrides of the command line: -n N and --seed S.
struct StudyOverrides {
  std::optional<std::uint64_t> samples, seed;
};

/// Compiles the section. Throws ConfigIssue (scenarios/preflight.hpp) naming the key
/// path ("montecarlo.parameters[1].sigma") for an unknown path, an argument that is not
/// a quantity of the key's unit, σ < 0, low ≥ high, a spec bound of the wrong unit, a
/// scenario without parameters, an override that the method does not take (N for
/// a grid), and a saltelli study of more than 2⁵² samples.
StudyPlan compile_study(const Scenario& s, const StudyOverrides& overrides = {});

/// The identity of a study's rows, as text: the pztsim version, then the resolved
/// scenario (loader.hpp: resolved_yaml, after --set) with the plan's seed, and with
/// the plan's sample count where the rows depend on it (lhs, whose strata are 1/N
/// wide; grid, whose N is fixed; saltelli, whose indices need all N base points: its
/// N base points) and 0 otherwise (random and Sobol point i do not
/// depend on N, so a study of N samples continues to a larger N), and without
/// montecarlo.traces (replays at the end, which the rows do not depend on). Two studies whose
/// identities are equal give the same rows for the same sample index: `--resume`
/// continues a journal or a file only of the same identity.
std::string study_identity(const Scenario& s, const StudyPlan& plan);

}  // namespace pztsim::scenario
