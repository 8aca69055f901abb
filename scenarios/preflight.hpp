#pragma once
/// \file
/// The checks that building a run makes, made before any run starts: the loader
/// calls check_buildable() once every key has been read, so `pztsim validate`,
/// `run`, `design` and `bode` all reject a scenario whose runs could not be built,
/// with the error at the key to blame (FILE:LINE:COL). A scenario that loads can
/// then fail at run time only for one of the numerical or physical reasons of
/// output::kFailureReasons.
///
/// For every controller × case it builds the run's loop as the runner would
/// (scenarios/block_factories.hpp): the design model (fitted to the plant where
/// asked), the NSC/LQ design with its checks, the state source (exact, estimated,
/// observer) and its observer design, every block's parameters, and the diagram's
/// connections. Nothing is simulated.

#include <stdexcept>
#include <string>

#include "scenarios/scenario.hpp"

namespace pztsim::scenario {

/// A configuration that no run can be built with. key_path is the scenario key to
/// blame (relative to the top level: "controllers[0].state_source", "cases[2].step",
/// "plant.u_bar"); what() is the whole message, starting with that path.
class ConfigIssue : public std::runtime_error {
 public:
  ConfigIssue(std::string key_path, const std::string& message)
      : std::runtime_error(message), key_path_(std::move(key_path)) {}
  const std::string& key_path() const { return key_path_; }

 private:
  std::string key_path_;
};

/// Builds the loop of every run of `s` without simulating it. Throws ConfigIssue:
/// that of the first run (controllers in order, then cases) whose loop cannot be
/// built. The loops are built on the threads set_check_threads() gives.
void check_buildable(const Scenario& s);

/// The threads on which check_buildable(), and so every load of a scenario, builds its
/// loops: 0 (the default) every core, 1 one after another. The designs of a scenario
/// with many cases (time-optimal bounds, MPC) take seconds each, hence the threads;
/// what is checked and reported does not depend on them. `--threads` sets it.
void set_check_threads(unsigned threads);

/// The key path of controller i, "controllers[i]", and of case k, "cases[k]".
std::string controller_path(std::size_t i);
std::string case_path(std::size_t k);

}  // namespace pztsim::scenario
