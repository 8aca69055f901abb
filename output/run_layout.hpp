#pragma once
/// \file
/// The layout of one run's group /runs/<id> (docs/hdf5-format.md), written once for
/// every consumer: the HDF5 writer (output/hdf5_writer.cpp) and the Python module
/// (python/module.cpp) both lay a RunRecord out through lay_out_run, so the names,
/// the units, the shapes and the values of the file and of the Python objects are
/// the same by construction.
///
/// The layout is a tree of groups. Each group holds
///   attributes  scalars: int32, int64, float64, a string; or a 1-D array of strings
///   datasets    float64 of rank 1, 2 or 3, or 1-D int32, each with the attribute
///               `units` (one string, or one per column / entry) and, for the state
///               trajectories x and xe, `names` (one per column)
///   groups      events, design, metrics, segments, solver_stats
/// in the order in which lay_out_run emits them (the file's creation order).

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "output/run_record.hpp"

namespace pztsim::output {

/// What a run's layout is written to: one group of the tree (see above).
class LayoutSink {
 public:
  virtual ~LayoutSink() = default;

  virtual void attr_int(const std::string& name, int v) = 0;
  virtual void attr_long(const std::string& name, long v) = 0;
  virtual void attr_double(const std::string& name, double v) = 0;
  virtual void attr_string(const std::string& name, const std::string& v) = 0;
  virtual void attr_strings(const std::string& name, const std::vector<std::string>& v) = 0;

  /// A float64 dataset of shape `dims` (row-major `v`, of prod(dims) values) whose
  /// attribute `units` is one string; with `names`, also the attribute `names`.
  virtual void doubles(const std::string& name, const std::vector<double>& v, const std::vector<std::size_t>& dims,
                       const std::string& units) = 0;
  /// The same with `units` an array of strings (one per column or entry).
  virtual void doubles(const std::string& name, const std::vector<double>& v, const std::vector<std::size_t>& dims,
                       const std::vector<std::string>& units, const std::vector<std::string>* names) = 0;
  /// A 1-D int32 dataset with the attribute `units`.
  virtual void ints(const std::string& name, const std::vector<int>& v, const std::string& units) = 0;

  /// The subgroup `name`, created now; it is complete when the returned sink is
  /// destroyed (before the next call on this sink).
  virtual std::unique_ptr<LayoutSink> group(const std::string& name) = 0;
};

/// Lays out run number `index` (the attribute `index`) of a file into its group
/// `g`: attributes, trace datasets, then the groups events, [design], metrics,
/// [segments], solver_stats, exactly as docs/hdf5-format.md lists them. The run is
/// taken as it is: write_hdf5 checks it before (its trace columns, ids, shapes).
void lay_out_run(LayoutSink& g, std::size_t index, const RunRecord& run);

}  // namespace pztsim::output
