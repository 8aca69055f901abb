#pragma once
/// \file
/// The names of an enum's values, in one table per enum: the scenario layer parses a
/// YAML choice into the enum with it and writes the resolved YAML, the HDF5
/// attributes and its messages from it; inside core/ the values are compared as
/// enums only.
///
///   inline constexpr EnumNames<SolverMethod, 2> kSolverMethodNames{
///       {SolverMethod::cvode, SolverMethod::odeint}, {"cvode", "odeint"}};
///   kSolverMethodNames.name(SolverMethod::odeint)  == "odeint"
///   kSolverMethodNames.find("odeint")             == SolverMethod::odeint
///   kSolverMethodNames.find("rk4")                == std::nullopt

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

namespace pztsim {

template <class E, std::size_t N>
struct EnumNames {
  std::array<E, N> values;
  std::array<std::string_view, N> names;  ///< names[i] is the name of values[i]

  /// The name of e; "" for a value the table does not hold.
  constexpr std::string_view name(E e) const {
    for (std::size_t i = 0; i < N; ++i)
      if (values[i] == e) return names[i];
    return {};
  }
  /// The value named s, if any.
  constexpr std::optional<E> find(std::string_view s) const {
    for (std::size_t i = 0; i < N; ++i)
      if (names[i] == s) return values[i];
    return std::nullopt;
  }
};

}  // namespace pztsim
