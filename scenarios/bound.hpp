#pragma once
/// \file
/// The time-optimal lower bound (controllers/time_optimal.hpp) for every case of a
/// scenario: the least settling time into metrics.settle_band that any controller
/// could reach with the command bounded by plant.u_bar, from rest, over the run's
/// duration.
///
/// The plant. A linear plant type (PlantType::linear: model35, plant1,
/// state_space, transfer_function) is linearised at rest from its command input
/// (m) to its position (scenarios/block_factories.hpp, linearize_plant_at_rest;
/// exact for a linear plant up to rounding), and the bound is that plant's.
/// The stage chain is nonlinear (Bouc-Wen's incremental gain can exceed its
/// linearisation's, the amplifier slews and clips), so no bound of it is certified:
/// for it the bound is that of the design model of the first nsc or lq controller
/// (its A, B̃, C, with the command bound plant.u_bar), and CaseBound::basis says so.
/// Without such a controller a stage chain has no bound (ScenarioError).

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "controllers/time_optimal.hpp"
#include "scenarios/scenario.hpp"

namespace pztsim::scenario {

struct CaseBound {
  std::string case_name;
  double step = 0;  ///< m
  TimeOptimalResult result;
  bool cached = false;  ///< taken from the cache (within the process or on disk), not computed now
};

struct ScenarioBounds {
  /// "plant" for a linear plant, else "design model of controller 'NAME'".
  std::string basis;
  bool certified = true;                     ///< false when the bound is a design model's, not the plant's
  double u_bar = 0, band = 0, duration = 0;  ///< m, m, s
  std::vector<CaseBound> cases;
};

struct BoundOptions {
  double tolerance = 1e-6;  ///< s (TimeOptimalOptions::tolerance)
  int max_intervals = 1 << 14;
  bool keep_trajectory = false;
  unsigned threads = 1;  ///< cases computed in parallel (0: every core); the result does not depend on it
  /// Called after each case (from the worker that computed it, serialised).
  std::function<void(const CaseBound&)> progress{};
};

/// The problem of the bound: the plant (or design model) with ū, the band, the run.
TimeOptimalProblem bound_problem(const Scenario& s, const CaseSpec& k, std::string* basis = nullptr,
                                 bool* certified = nullptr);

/// time_optimal_bound(p, o) through two caches, keyed by the problem's and the
/// options' exact values (the bound of a case costs seconds to a minute; pztsim
/// bound -o, comparison.bound and pztsim report ask for the same one again):
/// - within the process, always;
/// - on disk, in bound_cache_directory() when it is set: DIR/bounds/HASH.bound
///   holds the key's bytes and the result's (bit for bit: a cached T* equals the
///   computed one). A file is used only when its key equals the problem's byte for
///   byte (the 64-bit hash only names the file), and it is written through a
///   temporary file and a rename, so processes may share the directory. A file
///   that cannot be read (damaged, another format) is recomputed and replaced; one
///   that cannot be written is left out (the cache is an optimisation).
/// A result with the trajectory also answers a request without it. Thread-safe.
/// *cached (if given) says whether the result came from a cache.
std::shared_ptr<const TimeOptimalResult> cached_time_optimal_bound(const TimeOptimalProblem& p,
                                                                   const TimeOptimalOptions& o, bool* cached = nullptr);

/// The directory of the cache on disk; empty (the default) keeps the cache within
/// the process. Set it before bounds are computed (not synchronised with them).
void set_bound_cache_directory(const std::filesystem::path& dir);
const std::filesystem::path& bound_cache_directory();

/// The directory the command-line tool uses: $PZTSIM_CACHE_DIR, none when it is
/// "off" or empty; else $XDG_CACHE_HOME/pztsim, else $HOME/.cache/pztsim; none
/// when neither is set.
std::filesystem::path default_bound_cache_directory();

/// The bound of every case. Throws ScenarioError for a stage chain without an nsc
/// or lq controller, and what time_optimal_bound throws.
ScenarioBounds scenario_bounds(const Scenario& s, const BoundOptions& o = {});

}  // namespace pztsim::scenario
