// pztsim._core: the C++ side of the Python module `pztsim` (docs/python.md). It wraps
// the program's own functions and adds no engine logic:
//
//   load        scenario::load_scenario (every check, --set options as the program's)
//   set         a --set option more (scenarios/set_option.hpp parses its path), the
//               file loaded again with every option, so the checks are the program's
//   get         scenario::get_parameter (SI) for a number, else the node at the path
//               in resolved_yaml
//   run         cli::with_bound + scenario::run_all, each run laid out by
//               output::lay_out_run (output/run_layout.hpp), the function that lays out
//               the HDF5 group /runs/<id>; with an output path, output::write_hdf5
//   design      cli::design_report, the JSON of `pztsim design --json`
//   warnings    cli::scenario_warnings, the warnings of `pztsim validate`
//   montecarlo  cli::cmd_montecarlo itself, the command of `pztsim montecarlo -q`, into
//               the file given (the Python side reads /montecarlo/samples from it)
//   report      cli::cmd_report (`pztsim report --json`, or the report written to a
//               directory), bound cli::cmd_bound (`--json`), tune cli::cmd_tune (the
//               tuned scenario written to the file given), bode cli::cmd_bode (into
//               the file given, which the Python side reads): the commands themselves
//
// A pztsim::ScenarioError becomes the Python exception pztsim.ScenarioError (a
// ValueError) with the attributes file, line, column, key and message. The engine
// calls run without the GIL (py::gil_scoped_release): the objects they touch are C++
// objects owned by this call, and Python objects are made only after them.
//
// Ctrl-C: run, montecarlo, tune and bode run inside an InterruptScope (core/interrupt.hpp),
// which lends SIGINT to the engine for the call, so a SIGINT stops them at their next
// safe point as it stops the program; the interpreter's handler is back when they
// return, and the Interrupted that unwinds (or a signal that came too late to stop the
// work) is raised as KeyboardInterrupt. A progress callback (ProgressRelay) is called
// with the GIL; an exception it raises stops the work as a SIGINT would
// (request_interrupt) and is raised in place of the KeyboardInterrupt.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <exception>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "cli/api.hpp"
#include "cli/commands.hpp"
#include "cli/file_info.hpp"
#include "cli/output_path.hpp"
#include "core/error.hpp"
#include "core/interrupt.hpp"
#include "output/hdf5_writer.hpp"
#include "output/run_layout.hpp"
#include "scenarios/key_error.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/params.hpp"
#include "scenarios/runner.hpp"
#include "scenarios/set_option.hpp"
#include "scenarios/units.hpp"

namespace py = pybind11;

namespace pztsim::python {
namespace {

/// A loaded scenario: the file, the --set options in force, and what they load to.
struct PyScenario {
  std::string file;
  std::vector<std::string> sets;
  scenario::Scenario s;
};

PyScenario load(const std::string& file, const std::vector<std::string>& sets) {
  PyScenario p{file, sets, {}};
  {
    py::gil_scoped_release nogil;
    p.s = scenario::load_scenario(file, sets);
  }
  return p;
}

/// The canonical path of a --set option "PATH=VALUE".
std::string option_path(const std::string& option) { return scenario::path_text(scenario::parse_set_path(option)); }

/// Adds the option "PATH=VALUE" (replacing an earlier one on the same path) and loads
/// the file again; on an error the scenario is left as it was.
void set_option(PyScenario& p, const std::string& option) {
  const std::string path = option_path(option);
  std::vector<std::string> sets;
  for (const auto& o : p.sets)
    if (option_path(o) != path) sets.push_back(o);
  sets.push_back(option);
  scenario::Scenario s;
  {
    py::gil_scoped_release nogil;
    s = scenario::load_scenario(p.file, sets);
  }
  p.s = std::move(s);
  p.sets = std::move(sets);
}

/// The value at `path`: a number (SI) by get_parameter, else the node of the
/// resolved YAML at the path as YAML text (tagged "yaml"), for the Python side to read.
std::pair<std::string, py::object> get_value(const PyScenario& p, const std::string& path) {
  try {
    return {"number", py::float_(scenario::get_parameter(p.s, path))};
  } catch (const ScenarioError&) {
    // Not a number: the node of the resolved YAML, or get_parameter's error as it was.
    const std::exception_ptr number_error = std::current_exception();
    std::vector<scenario::PathStep> steps;
    try {
      steps = scenario::parse_path(path);
    } catch (const std::invalid_argument&) {
      std::rethrow_exception(number_error);
    }
    // Read through const nodes (no key is created) and rebound with reset (a Node's
    // operator= would write the child into the tree).
    YAML::Node n = YAML::Load(scenario::resolved_yaml(p.s));
    for (const auto& step : steps) {
      const YAML::Node& here = n;
      if (!step.key.empty()) {
        if (!here.IsMap() || !here[step.key]) std::rethrow_exception(number_error);
        n.reset(here[step.key]);
      }
      if (step.index) {
        const YAML::Node& list = n;
        if (!list.IsSequence() || *step.index >= list.size()) std::rethrow_exception(number_error);
        n.reset(list[*step.index]);
      }
    }
    YAML::Emitter out;
    out << n;
    return {"yaml", py::str(out.c_str())};
  }
}

/// The number at `path` in `unit` ("um", "Hz", "1/s^2"): scenario::from_si of its SI
/// value in the key's own unit kind (so "15 um" comes back as 15). A unit of another
/// kind raises ValueError with the key, its kind and the accepted units.
double get_in_unit(const PyScenario& p, const std::string& path, const std::string& unit) {
  scenario::Scenario copy = p.s;  // bind_parameter takes a Scenario it may write to
  const scenario::ParameterBinding b = scenario::bind_parameter(copy, path);
  try {
    return scenario::from_si(*b.value, unit, b.unit);
  } catch (const scenario::UnitError& e) {
    throw py::value_error("pztsim: " + b.path + " (" + std::string(scenario::kind_name(b.unit)) + "): " + e.what());
  }
}

// --- a run's layout as Python objects ---------------------------------------------

/// One group of output/run_layout.hpp as dicts: attrs (name -> int, float, str or
/// list of str), datasets (name -> NumPy array), dataset_attrs (name -> {units[,
/// names]}), groups (name -> the same), each in the order of the layout.
class PySink final : public output::LayoutSink {
 public:
  py::dict attrs, datasets, dataset_attrs, groups;

  py::dict as_dict() const {
    py::dict d;
    d["attrs"] = attrs;
    d["datasets"] = datasets;
    d["dataset_attrs"] = dataset_attrs;
    d["groups"] = groups;
    return d;
  }

  void attr_int(const std::string& name, int v) override { attrs[py::str(name)] = py::int_(v); }
  void attr_long(const std::string& name, long v) override { attrs[py::str(name)] = py::int_(v); }
  void attr_double(const std::string& name, double v) override { attrs[py::str(name)] = py::float_(v); }
  void attr_string(const std::string& name, const std::string& v) override { attrs[py::str(name)] = text(v); }
  void attr_strings(const std::string& name, const std::vector<std::string>& v) override {
    attrs[py::str(name)] = texts(v);
  }
  void doubles(const std::string& name, const std::vector<double>& v, const std::vector<std::size_t>& dims,
               const std::string& units) override {
    datasets[py::str(name)] = array<double>(v, dims);
    py::dict a;
    a["units"] = text(units);
    dataset_attrs[py::str(name)] = a;
  }
  void doubles(const std::string& name, const std::vector<double>& v, const std::vector<std::size_t>& dims,
               const std::vector<std::string>& units, const std::vector<std::string>* names) override {
    datasets[py::str(name)] = array<double>(v, dims);
    py::dict a;
    a["units"] = texts(units);
    if (names != nullptr) a["names"] = texts(*names);
    dataset_attrs[py::str(name)] = a;
  }
  void ints(const std::string& name, const std::vector<int>& v, const std::string& units) override {
    std::vector<std::int32_t> w(v.begin(), v.end());
    datasets[py::str(name)] = array<std::int32_t>(w, {v.size()});
    py::dict a;
    a["units"] = text(units);
    dataset_attrs[py::str(name)] = a;
  }
  std::unique_ptr<LayoutSink> group(const std::string& name) override;

 private:
  /// Strings as the file stores them (bytes); an invalid UTF-8 byte becomes a
  /// surrogate escape instead of an error.
  static py::object text(const std::string& s) {
    return py::reinterpret_steal<py::object>(
        PyUnicode_DecodeUTF8(s.data(), static_cast<Py_ssize_t>(s.size()), "surrogateescape"));
  }
  static py::list texts(const std::vector<std::string>& v) {
    py::list l;
    for (const auto& s : v) l.append(text(s));
    return l;
  }
  /// A C-contiguous copy of `v` of shape dims (its bytes, so the values are the file's).
  template <class T>
  static py::array_t<T> array(const std::vector<T>& v, const std::vector<std::size_t>& dims) {
    std::vector<py::ssize_t> shape(dims.begin(), dims.end());
    py::array_t<T> a(shape);
    if (!v.empty()) std::memcpy(a.mutable_data(), v.data(), v.size() * sizeof(T));
    return a;
  }
};

std::unique_ptr<output::LayoutSink> PySink::group(const std::string& name) {
  // The child's dicts are entered now; what it receives later is seen through them.
  auto child = std::make_unique<PySink>();
  groups[py::str(name)] = child->as_dict();
  return child;
}

/// A Python progress callback, called as callback(done, total, elapsed_s, unit) with
/// the GIL. The first exception it raises is kept (the callback is not called again)
/// and stops the work as a SIGINT would; rethrow() raises it, with the GIL held.
class ProgressRelay {
 public:
  explicit ProgressRelay(py::object callback) : callback_(std::move(callback)) {}
  bool active() const { return !callback_.is_none(); }
  void operator()(const cli::Progress& p) {
    if (error_) return;
    const py::gil_scoped_acquire gil;
    try {
      callback_(p.done, p.total, p.elapsed_s, p.unit);
    } catch (...) {
      error_ = std::current_exception();
      request_interrupt(SIGINT);
    }
  }
  void rethrow() {
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  }

 private:
  py::object callback_;
  std::exception_ptr error_;
};

/// Runs the scenario as `pztsim run` does; with `output`, writes its HDF5 file.
/// Returns [(run id, layout dict)] in the file's order. Ctrl-C stops it between two
/// steps (no file is written); `progress` is called after each run, in run order.
/// `threads`: as `pztsim run --threads` (0: every core).
py::list run(const PyScenario& p, const std::optional<std::string>& output, const py::object& progress,
             unsigned threads) {
  std::vector<output::RunRecord> runs;
  if (output) {
    if (const std::string e = cli::runs_output_error(*output); !e.empty()) throw py::value_error(e);
  }
  ProgressRelay relay(progress);
  int signal = 0;
  try {
    py::gil_scoped_release nogil;
    const InterruptScope scope;
    const scenario::Scenario s = cli::with_bound(p.s);
    scenario::RunOptions opt;
    opt.threads = threads;  // 0: every core; the progress relay is called one run at a time, in order
    const auto t0 = std::chrono::steady_clock::now();
    opt.progress = [&](std::size_t i, std::size_t n, const output::RunRecord&) {
      if (relay.active())
        relay({.done = i,
               .total = n,
               .elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
               .unit = "runs"});
      throw_if_interrupted();  // between two runs: a safe point, as in `pztsim run`
    };
    runs = scenario::run_all(s, opt);
    if (output) output::write_hdf5(*output, cli::file_info(p.s, p.s.source_file), runs);
    signal = interrupt_signal();
  } catch (const Interrupted&) {
    relay.rethrow();
    throw;
  }
  relay.rethrow();
  if (signal != 0) {
    // The signal came after the last safe point: the work is complete, and the
    // interrupt is raised as Python raises one that comes during a C call.
    const std::string what = output ? "; " + *output + " written" : "";
    PyErr_SetString(PyExc_KeyboardInterrupt, ("pztsim: interrupted by " + std::string(signal_name(signal)) +
                                              " after the runs were complete" + what)
                                                 .c_str());
    throw py::error_already_set();
  }
  py::list out;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    PySink g;
    output::lay_out_run(g, i, runs[i]);
    out.append(py::make_tuple(py::str(runs[i].id), g.as_dict()));
  }
  return out;
}

/// The warnings `pztsim validate` prints: [(controller, case, text)].
std::vector<std::tuple<std::string, std::string, std::string>> warnings(const PyScenario& p) {
  std::vector<cli::ScenarioWarning> w;
  {
    py::gil_scoped_release nogil;
    w = cli::scenario_warnings(p.s);
  }
  std::vector<std::tuple<std::string, std::string, std::string>> out;
  out.reserve(w.size());
  for (auto& x : w) out.emplace_back(std::move(x.controller), std::move(x.case_name), std::move(x.text));
  return out;
}

/// `pztsim design --json` for the scenario: (exit status, JSON text, error text).
py::tuple design(const PyScenario& p) {
  std::ostringstream out, err;
  int status = 0;
  {
    py::gil_scoped_release nogil;
    status = cli::design_report(p.s, true, out, err);
  }
  return py::make_tuple(status, out.str(), err.str());
}

/// std::cout and std::cerr into strings while it lives (the command prints its
/// summary and its errors there).
class CaptureStreams {
 public:
  CaptureStreams() : out_(std::cout.rdbuf(out_text.rdbuf())), err_(std::cerr.rdbuf(err_text.rdbuf())) {}
  ~CaptureStreams() {
    std::cout.rdbuf(out_);
    std::cerr.rdbuf(err_);
  }
  CaptureStreams(const CaptureStreams&) = delete;
  CaptureStreams& operator=(const CaptureStreams&) = delete;
  std::ostringstream out_text, err_text;

 private:
  std::streambuf* out_;
  std::streambuf* err_;
};

/// One of the program's commands on `a`, without the GIL and with std::cout and
/// std::cerr captured, `progress` (None or a callable) called as it goes on, and,
/// when `interruptible`, inside an InterruptScope: (exit status, what it printed on
/// stdout, on stderr, the signal that stopped it or came during it, or 0). A command
/// that unwinds as Interrupted (no output written) returns 128 + the signal and the
/// program's message.
py::tuple command(int (*cmd)(const cli::Args&), cli::Args a, const py::object& progress, bool interruptible) {
  ProgressRelay relay(progress);
  if (relay.active()) a.progress = [&relay](const cli::Progress& pr) { relay(pr); };
  int status = 0, signal = 0;
  std::string out, err;
  {
    py::gil_scoped_release nogil;
    std::optional<InterruptScope> scope;
    if (interruptible) scope.emplace();
    CaptureStreams capture;
    try {
      status = cmd(a);
    } catch (const Interrupted& e) {
      status = e.exit_status();
      capture.err_text << "pztsim: interrupted by " << e.signal_name() << "; no output written\n";
    }
    out = capture.out_text.str();
    err = capture.err_text.str();
    if (interruptible) signal = interrupt_signal();
  }
  relay.rethrow();
  return py::make_tuple(status, out, err, signal);
}

/// The Args of a command on the scenario's file with its --set options, quiet.
cli::Args scenario_args(const PyScenario& p) {
  cli::Args a;
  a.scenario = p.file;
  a.sets = p.sets;
  a.quiet = true;
  return a;
}

/// `pztsim montecarlo FILE --set ... -n N --seed S --threads T -o OUTPUT [--resume]
/// [--replay K] -q` for the scenario's file and options (see command).
py::tuple montecarlo(const PyScenario& p, const std::string& output, std::optional<std::uint64_t> n,
                     std::optional<std::uint64_t> seed, unsigned threads, bool resume,
                     std::optional<std::uint64_t> replay, const py::object& progress) {
  cli::Args a = scenario_args(p);
  a.output = output;
  a.samples = n;
  a.seed = seed;
  a.threads = threads;
  a.resume = resume;
  a.replay = replay;
  return command(&cli::cmd_montecarlo, std::move(a), progress, true);
}

/// `pztsim report STUDY.h5 [--json] [-o DIR] [--format F] [--no-plots] [--bound] -q`.
py::tuple report(const std::string& study, bool json, const std::string& output, const std::string& format,
                 bool no_plots, bool bound) {
  cli::Args a;
  a.file = study;
  a.json = json;
  a.output = output;
  a.format = format;
  a.no_png = no_plots;
  a.bound = bound;
  a.quiet = true;
  return command(&cli::cmd_report, std::move(a), py::none(), false);
}

/// `pztsim bound FILE --set ... --json [--tolerance T] [--threads N] [-o OUTPUT] -q`.
py::tuple bound(const PyScenario& p, const std::string& tolerance, unsigned threads, const std::string& output,
                const py::object& progress) {
  cli::Args a = scenario_args(p);
  a.json = true;
  a.tolerance = tolerance;
  a.threads = threads;
  a.output = output;
  return command(&cli::cmd_bound, std::move(a), progress, false);
}

/// `pztsim bode FILE --set ... -o OUTPUT [--no-png] -q`.
py::tuple bode(const PyScenario& p, const std::string& output, bool no_png, const py::object& progress) {
  cli::Args a = scenario_args(p);
  a.output = output;
  a.no_png = no_png;
  return command(&cli::cmd_bode, std::move(a), progress, true);
}

/// `pztsim tune FILE --set ... [--controller C] [--objective O] [--threads N] -o OUTPUT -q`.
py::tuple tune(const PyScenario& p, const std::string& controller, const std::string& objective, unsigned threads,
               const std::string& output, const py::object& progress) {
  cli::Args a = scenario_args(p);
  a.controller = controller;
  a.objective = objective;
  a.threads = threads;
  a.output = output;
  return command(&cli::cmd_tune, std::move(a), progress, true);
}

}  // namespace
}  // namespace pztsim::python

PYBIND11_MODULE(_core, m) {
  using pztsim::python::PyScenario;
  m.doc() = "pztsim's C++ API (docs/python.md); use the package pztsim, not this module";

  // A new reference kept for the life of the process (the translator uses it).
  static PyObject* const scenario_error = PyErr_NewExceptionWithDoc(
      "pztsim.ScenarioError",
      "A scenario breaks a rule: str() is the program's FILE:LINE:COL: error: MESSAGE; attributes file (the "
      "file, or '--set PATH=VALUE' for an option), line, column (1-based, or None), key (the key path, or None) "
      "and message.",
      PyExc_ValueError, nullptr);
  m.attr("ScenarioError") = py::handle(scenario_error);
  // NOLINTNEXTLINE(performance-unnecessary-value-param): the type pybind11 takes
  py::register_exception_translator([](std::exception_ptr e) {
    try {
      if (e) std::rethrow_exception(e);
    } catch (const pztsim::ScenarioError& err) {
      py::object x = py::reinterpret_borrow<py::object>(scenario_error)(py::str(err.what()));
      x.attr("file") = err.where();
      x.attr("line") = err.line() ? py::object(py::int_(*err.line())) : py::none();
      x.attr("column") = err.col() ? py::object(py::int_(*err.col())) : py::none();
      const auto* keyed = dynamic_cast<const pztsim::scenario::ScenarioKeyError*>(&err);
      x.attr("key") = keyed ? py::object(py::str(keyed->key())) : py::none();
      x.attr("message") = err.message();
      PyErr_SetObject(scenario_error, x.ptr());
    } catch (const pztsim::Interrupted& i) {
      PyErr_SetString(PyExc_KeyboardInterrupt,
                      (std::string("pztsim: interrupted by ") + i.signal_name() + "; no output written").c_str());
    }
  });

  py::class_<PyScenario>(m, "Scenario")
      .def_readonly("file", &PyScenario::file)
      .def_readonly("sets", &PyScenario::sets)
      .def_property_readonly("name", [](const PyScenario& p) { return p.s.name; })
      .def_property_readonly("controllers",
                             [](const PyScenario& p) {
                               std::vector<std::string> v;
                               for (const auto& c : p.s.controllers) v.push_back(c.name);
                               return v;
                             })
      .def_property_readonly("cases",
                             [](const PyScenario& p) {
                               std::vector<std::string> v;
                               for (const auto& k : p.s.cases) v.push_back(k.name);
                               return v;
                             })
      .def("resolved_yaml", [](const PyScenario& p) { return pztsim::scenario::resolved_yaml(p.s); })
      .def("_set", &pztsim::python::set_option)
      .def("_get", &pztsim::python::get_value)
      .def("_warnings", &pztsim::python::warnings)
      .def("_get_in", &pztsim::python::get_in_unit);

  m.def("_load", &pztsim::python::load);
  m.def("_run", &pztsim::python::run);
  m.def("_design", &pztsim::python::design);
  m.def("_montecarlo", &pztsim::python::montecarlo);
  m.def("_report", &pztsim::python::report);
  m.def("_bound", &pztsim::python::bound);
  m.def("_tune", &pztsim::python::tune);
  m.def("_bode", &pztsim::python::bode);
}
