#pragma once
// Assertions shared by the model tests.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace pztsim::testing_util {

/// |got − want| ≤ tol·scale, printing the numbers when it fails.
inline ::testing::AssertionResult near_rel(double got, double want, double tol, double scale) {
  if (std::abs(got - want) <= tol * scale) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "got " << got << ", want " << want << ", diff " << got - want
                                       << " > " << tol << " x " << scale;
}

/// f must throw SimulationError whose message holds every one of `parts`.
inline void expect_message(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const SimulationError& e) {
    const std::string m = e.what();
    for (const auto& p : parts) EXPECT_NE(m.find(p), std::string::npos) << "'" << p << "' not in: " << m;
  }
}

}  // namespace pztsim::testing_util
