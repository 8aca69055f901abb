#pragma once
/// \file
/// nsc::design, memoised per exact inputs, process-wide: every run of an nsc or lq
/// controller makes its design, and `pztsim run` makes each twice, in the check of the
/// scenario before any run (scenarios/preflight.hpp) and for the run. A design asked
/// for again is handed out bitwise the same as nsc::design would make it (it is a pure
/// function of its inputs); the newest 64 are kept, a design that throws is not.
/// Thread-safe (a study's workers design concurrently).

#include "controllers/nsc_design.hpp"

namespace pztsim::scenario {

/// nsc::design(m, u_bar, y_r, spec), from the memo when it holds these inputs.
nsc::Design memoised_design(const nsc::DesignModel& m, double u_bar, double y_r, const nsc::DesignSpec& spec);

/// Forgets the memoised designs (for benchmarks that time the design of every run).
void clear_design_memo();

}  // namespace pztsim::scenario
