"""pztsim from Python (docs/python.md).

The scenario, the runs and the designs are those of the pztsim program: this
package calls its C++ functions (the extension pztsim._core) and only turns what
they return into Python objects.

    import pztsim
    s = pztsim.load("scenarios/examples/paper_table1.yaml", set={"plant.u_bar": "10 um"})
    s.set("solver.type", "odeint")
    runs = pztsim.run(s)                      # as `pztsim run`, HDF5 /runs/<id> as objects
    runs[0].controller, runs[0].t, runs[0].metrics["settling_time_s"]
    pztsim.design(s)                          # as `pztsim design --json`, parsed
"""

import json

import yaml

from . import _core

__all__ = ["ScenarioError", "DesignError", "Scenario", "Group", "Run", "load", "run", "design"]

ScenarioError = _core.ScenarioError
Scenario = _core.Scenario


class DesignError(RuntimeError):
    """A design of `design()` failed: str() is the program's error lines (each names
    the scenario file, the controller and the case); `result` holds what the program
    still prints with --json, the designs that did not fail."""

    def __init__(self, message, result):
        super().__init__(message)
        self.result = result


def _value_text(value):
    """A Python value as the VALUE of a --set option (YAML text): a str as it is (with
    its unit, e.g. "10 um"), bool as true/false, numbers in the shortest form that
    reads back to the same float."""
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    raise TypeError(f"pztsim: a --set value must be str, bool, int or float, not {type(value).__name__}")


def _options(set):
    if set is None:
        return []
    if isinstance(set, dict):
        return [f"{path}={_value_text(value)}" for path, value in set.items()]
    return [str(option) for option in set]


def load(path, set=None):
    """Loads and checks a scenario file as the program does, with `set` the --set
    options: a dict {PATH: VALUE} or a list of "PATH=VALUE" texts. Raises
    ScenarioError (with file, line, column, key, message)."""
    return _core._load(str(path), _options(set))


def _scenario_set(self, path, value):
    """Sets the key at `path` as `--set PATH=VALUE` would (a str VALUE with its unit,
    "-1.2e6 1/s^2"), replacing an earlier set of the same path, and checks the whole
    scenario again. Raises ScenarioError and leaves the scenario unchanged."""
    self._set(f"{path}={_value_text(value)}")


def _scenario_get(self, path):
    """The value at `path` of the resolved scenario: a number in SI units (a float),
    else the value as resolved_yaml() writes it (str, list or dict)."""
    kind, value = self._get(path)
    if kind == "number":
        return value
    return yaml.safe_load(value)


Scenario.set = _scenario_set
Scenario.get = _scenario_get
Scenario.__repr__ = lambda self: f"<pztsim.Scenario {self.name!r} from {self.file!r}, set {self.sets!r}>"


class Group:
    """One group of a run's HDF5 layout (docs/hdf5-format.md, /runs/<id> and its
    subgroups): its attributes, datasets (NumPy arrays) and subgroups, also by name
    as Python attributes (group.t, group.status, group.events)."""

    def __init__(self, name, layout):
        self.name = name
        self.attrs = layout["attrs"]
        self.datasets = layout["datasets"]
        self.dataset_attrs = layout["dataset_attrs"]
        self.groups = {k: Group(k, v) for k, v in layout["groups"].items()}

    def __getattr__(self, key):
        d = self.__dict__
        for table in ("attrs", "datasets", "groups"):
            if table in d and key in d[table]:
                return d[table][key]
        raise AttributeError(f"{type(self).__name__} {d.get('name')!r} has no attribute, dataset or group {key!r}")

    def __dir__(self):
        return sorted(set(super().__dir__()) | set(self.attrs) | set(self.datasets) | set(self.groups))

    def __repr__(self):
        return (f"<pztsim.{type(self).__name__} {self.name!r}: attrs {list(self.attrs)}, "
                f"datasets {list(self.datasets)}, groups {list(self.groups)}>")


class Run(Group):
    """One run, the group /runs/<id> of the file `pztsim run` writes; `name` is <id>.
    run.metrics is the dict of the attributes of /runs/<id>/metrics."""

    @property
    def metrics(self):
        return dict(self.groups["metrics"].attrs)


def run(scenario, output=None):
    """Runs every controller on every case as `pztsim run` does and returns the runs
    (a list of Run, in the file's order). With `output` (a path), also writes the
    HDF5 file the program writes there (not the CSV files)."""
    return [Run(name, layout) for name, layout in _core._run(scenario, None if output is None else str(output))]


def design(scenario):
    """What `pztsim design --json` prints for the scenario, parsed: a dict with
    "designs", "rival_designs" and "controllers". Raises DesignError when a design
    fails (the program's exit status 1)."""
    status, text, errors = _core._design(scenario)
    result = json.loads(text)
    if status != 0:
        raise DesignError(errors.rstrip("\n"), result)
    return result
