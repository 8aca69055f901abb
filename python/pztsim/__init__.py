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

import collections
import contextlib
import json
import importlib
import os
import sys
import tempfile

from . import _core

__all__ = ["ScenarioError", "DesignError", "StudyError", "CommandError", "Scenario", "ScenarioWarning", "Group", "Run",
           "Progress", "load", "run", "read_runs", "design", "montecarlo", "replay", "samples_frame", "report", "bound",
           "tune", "bode"]

ScenarioError = _core.ScenarioError
Scenario = _core.Scenario


def _need(name, what):
    """The module `name` (numpy, h5py, pandas, yaml), imported when a call needs it, so
    that `import pztsim` works in any CPython 3.11; an ImportError that says which
    interpreter lacks it and where it is."""
    try:
        return importlib.import_module(name)
    except ImportError as e:
        package = {"yaml": "python3-yaml", "numpy": "python3-numpy", "h5py": "python3-h5py",
                   "pandas": "python3-pandas"}[name]
        hint = ""
        if sys.version_info[:2] == (3, 11) and os.path.isdir("/usr/lib/python3/dist-packages") and \
                os.path.realpath(sys.executable) != os.path.realpath("/usr/bin/python3"):
            # Debian's packages are built for its CPython 3.11, whose ABI this one shares.
            hint = ", or add /usr/lib/python3/dist-packages to PYTHONPATH after build/python"
        raise ImportError(f"pztsim: {what} needs {name}, which this interpreter ({sys.executable}) cannot import; "
                          f"run it with Debian's /usr/bin/python3, which has it with {package} (bash "
                          f"tools/install-deps.sh){hint}") from e


class DesignError(RuntimeError):
    """A design of `design()` failed: str() is the program's error lines (each names
    the scenario file, the controller and the case); `result` holds what the program
    still prints with --json, the designs that did not fail."""

    def __init__(self, message, result):
        super().__init__(message)
        self.result = result


class StudyError(RuntimeError):
    """`montecarlo()` failed as `pztsim montecarlo` would (exit status 1 or 2, or an
    interrupt): str() is what the program printed on stderr; `status` its exit status."""

    def __init__(self, message, status):
        super().__init__(message)
        self.status = status


class CommandError(RuntimeError):
    """`report()`, `bound()` or `tune()` failed as the program's command would: str()
    is what it printed on stderr; `status` its exit status (1: a run or a search
    failed, 2: bad input)."""

    def __init__(self, message, status):
        super().__init__(message)
        self.status = status


Progress = collections.namedtuple("Progress", "done total unit elapsed_s")
Progress.__doc__ = """How far a long call has got: `done` of `total` `unit` ("runs", "samples",
"evaluations", "cases") after `elapsed_s` seconds; what a progress callback receives."""


class _Bar:
    """A tqdm bar (tqdm.auto: a widget in Jupyter, text on stderr elsewhere), made at
    the first report; `delay` seconds pass before it shows (a short call shows none)."""

    def __init__(self, tqdm, desc, delay):
        self.tqdm, self.desc, self.delay, self.bar = tqdm, desc, delay, None

    def __call__(self, p):
        if self.bar is None:
            unit = {"frequencies": "frequency"}.get(p.unit, p.unit[:-1] if p.unit.endswith("s") else p.unit)
            self.bar = self.tqdm(total=p.total, unit=unit or "it", desc=self.desc, delay=self.delay, leave=False)
        self.bar.update(p.done - self.bar.n)

    def close(self):
        if self.bar is not None:
            self.bar.close()


@contextlib.contextmanager
def _progress(progress, desc):
    """The engine's callback for the `progress` argument of a long call:
      a callable: called with a Progress after each run, sample, evaluation or case;
      None (the default): a tqdm bar when tqdm is installed, shown once the call has
        taken half a second, else nothing;
      True: a tqdm bar at once (ImportError without tqdm); False: nothing.
    Nothing goes to stdout."""
    if progress is False or (progress is None and not _have_tqdm()):
        yield None
        return
    if progress is None or progress is True:
        from tqdm.auto import tqdm
        user = _Bar(tqdm, desc, 0.5 if progress is None else 0)
    elif callable(progress):
        user = progress
    else:
        raise TypeError(f"pztsim: progress must be a callable, None, True or False, not {type(progress).__name__}")
    try:
        yield lambda done, total, elapsed_s, unit: user(Progress(done, total, unit, elapsed_s))
    finally:
        if isinstance(user, _Bar):
            user.close()


def _have_tqdm():
    try:
        import tqdm  # noqa: F401
    except ImportError:
        return False
    return True


def _checked(result, ok=(0,)):
    """A command's (status, stdout, stderr, signal): KeyboardInterrupt when a signal
    stopped it (or came during it), CommandError for a status not in `ok`."""
    status, out, errors, signal = result
    if signal != 0:
        raise KeyboardInterrupt(errors.rstrip("\n") if status >= 128 else
                                "pztsim: interrupted after the command was complete")
    if status not in ok:
        raise CommandError(errors.rstrip("\n") or f"pztsim: exit status {status}", status)
    return status, out, errors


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


def _scenario_get(self, path, unit=None):
    """The value at `path` of the resolved scenario: a number in SI units (a float),
    or in `unit` when given ("um", "Hz", "1/s^2": a unit of the key's kind, else
    ValueError); any other key as resolved_yaml() writes it (str, list or dict)."""
    if unit is not None:
        return self._get_in(path, unit)
    kind, value = self._get(path)
    if kind == "number":
        return value
    return _need("yaml", "Scenario.get").safe_load(value)


class ScenarioWarning(collections.namedtuple("ScenarioWarning", "file controller case message")):
    """A warning of `pztsim validate`: `message` about controller `controller` on case
    `case` (the first run it concerns) of the scenario `file`; str() is the program's
    line, FILE: warning: CONTROLLER on CASE: MESSAGE."""

    __slots__ = ()

    def __str__(self):
        return f"{self.file}: warning: {self.controller} on {self.case}: {self.message}"


def _scenario_warnings(self):
    """The warnings `pztsim validate` prints for the scenario with its options, each
    text once (a list of ScenarioWarning; empty when there are none): the numbers
    that are legal but most likely a mistake (a step inside the settling band, a
    u_bar in metres), and the design checks that checks: warn relaxed ("design: NAME:
    DETAIL"). The runs store the same in their attribute `warnings`."""
    return [ScenarioWarning(self.file, c, k, text) for c, k, text in self._warnings()]


Scenario.set = _scenario_set
Scenario.get = _scenario_get
Scenario.warnings = _scenario_warnings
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


def run(scenario, output=None, progress=None, threads=0):
    """Runs every controller on every case as `pztsim run` does and returns the runs
    (a list of Run, in the file's order). With `output` (a path), also writes the
    HDF5 file the program writes there (not the CSV files). `progress`: see
    Progress (a callable, None for a tqdm bar when installed, False). `threads`: the
    runs on this many threads, 0 (the default) every core, as `pztsim run --threads`;
    the runs do not depend on it. Ctrl-C raises KeyboardInterrupt at the next step,
    and no file is written."""
    _need("numpy", "pztsim.run")  # its arrays
    with _progress(progress, scenario.name) as callback:
        runs = _core._run(scenario, None if output is None else str(output), callback, int(threads))
    return [Run(name, layout) for name, layout in runs]


def design(scenario):
    """What `pztsim design --json` prints for the scenario, parsed: a dict with
    "designs", "rival_designs" and "controllers". Raises DesignError when a design
    fails (the program's exit status 1)."""
    status, text, errors = _core._design(scenario)
    result = json.loads(text)
    if status != 0:
        raise DesignError(errors.rstrip("\n"), result)
    return result


def samples_frame(h5file):
    """The table /montecarlo/samples of an open h5py.File as a pandas DataFrame: one
    column per field of the compound table, in its order, with its values: the
    numbers as stored (uint64, float64, uint32, uint8, int32), the fixed-length
    strings (controller, case) decoded to str, and status as its enum's names (ok,
    failed, invalid_parameters, unstable). The units are in df.attrs["units"] (a dict
    field -> unit, "" for text)."""
    h5py = _need("h5py", "pztsim.samples_frame")
    pandas = _need("pandas", "pztsim.samples_frame")

    d = h5file["montecarlo/samples"]
    table = d[()]
    columns = {}
    for name in table.dtype.names:
        field = d.dtype[name]
        values = table[name]
        enum = h5py.check_enum_dtype(field)
        if enum is not None:
            names = {v: k for k, v in enum.items()}
            columns[name] = pandas.Categorical([names[int(v)] for v in values],
                                               categories=[k for k, _ in sorted(enum.items(), key=lambda kv: kv[1])])
        elif field.kind == "S":
            columns[name] = [v.decode("utf-8", "surrogateescape") for v in values]
        else:
            columns[name] = values
    df = pandas.DataFrame(columns)
    units = [u.decode() if isinstance(u, bytes) else str(u) for u in d.attrs["units"]]
    df.attrs["units"] = dict(zip(table.dtype.names, units))
    return df


def montecarlo(scenario, n=None, seed=None, threads=0, output=None, progress=None, resume=False):
    """Runs the scenario's robustness study as `pztsim montecarlo -n N --seed S
    --threads T -o OUTPUT -q` does (the program's command itself) and returns its
    table /montecarlo/samples as a pandas DataFrame (samples_frame). `n`, `seed`
    default to montecarlo.samples and montecarlo.seed, `threads` 0 to all cores (the
    table does not depend on it). With `output` (a path ending in .h5) the study file
    stays there; without, it is written to a temporary directory and removed.
    `progress`: see Progress. Ctrl-C stops the study at the next sample and raises
    KeyboardInterrupt; a study file of `output` then holds the samples done (complete
    = 0), which resume=True (`--resume`, with the same scenario, options, n and seed)
    continues: the table is then the one a whole run gives."""
    h5py = _need("h5py", "pztsim.montecarlo")
    _need("pandas", "pztsim.montecarlo")
    if resume and output is None:
        raise ValueError("pztsim: montecarlo(resume=True) continues the study file of `output`: give output=PATH.h5")

    def study(path):
        with _progress(progress, scenario.name) as callback:
            status, _, errors, signal = _core._montecarlo(scenario, str(path), n, seed, int(threads), bool(resume),
                                                          None, callback)
        if signal != 0:
            raise KeyboardInterrupt(errors.rstrip("\n") if status >= 128 else
                                    f"pztsim: interrupted after the study was complete; {path} written")
        if status != 0:
            raise StudyError(errors.rstrip("\n"), status)
        with h5py.File(path, "r") as f:
            return samples_frame(f)

    if output is not None:
        return study(output)
    with tempfile.TemporaryDirectory(prefix="pztsim-study-") as d:
        return study(os.path.join(d, "study.h5"))


def replay(scenario, sample, n=None, seed=None, output=None):
    """Sample `sample` of the scenario's study run alone, with full traces, as `pztsim
    montecarlo FILE --replay K -o OUTPUT` runs it (the program's command): the runs
    of every controller on every case with that sample's parameters, as Run objects
    (read_runs of the file it writes), bitwise the runs the study evaluated. `n` and
    `seed` as for montecarlo (they fix the sample's point). The sample's parameter
    values are in the file's root attribute `scenario`; with `output` (a .h5 path)
    the file stays there."""
    def runs(path):
        _checked(_core._montecarlo(scenario, str(path), n, seed, 0, False, int(sample), None), ok=(0, 1))
        return read_runs(path)

    if output is not None:
        return runs(output)
    with tempfile.TemporaryDirectory(prefix="pztsim-replay-") as d:
        return runs(os.path.join(d, "replay.h5"))


def read_runs(path):
    """The runs of an HDF5 file that `pztsim run` (or `montecarlo --replay`, or
    pztsim.run with output) wrote, as the Run objects pztsim.run returns: each group
    /runs/<id> with its attributes, datasets and subgroups (the same values and
    Python types), the runs in the file's order; within a run, its members in h5py's
    order (by name), where pztsim.run gives them in the writer's."""
    h5py = _need("h5py", "pztsim.read_runs")
    with h5py.File(path, "r") as f:
        if "runs" not in f:
            raise ValueError(f"pztsim: {path}: no group /runs: not a file of pztsim run")
        # h5py lists the runs in creation order, the file's run order (docs/hdf5-format.md).
        return [Run(name, _h5_layout(group)) for name, group in f["runs"].items()]


def report(study, output=None, format="md", plots=True, bound=False):
    """What `pztsim report STUDY.h5 --json` prints for a study file of montecarlo()
    (its `output`) or of `pztsim montecarlo`, parsed: every number of the report
    (docs/report.md) as a dict. With `output` (a directory), the report is also
    written there as the program writes it (report.md or, with format="html",
    report.html, and its PNGs unless plots=False). `bound` adds the time-optimal bound
    at the nominal point (`--bound`). Raises CommandError as the program fails."""
    study = str(study)
    _, text, _ = _checked(_core._report(study, True, "", format, not plots, bool(bound)))
    result = json.loads(text)
    if output is not None:
        _checked(_core._report(study, False, str(output), format, not plots, bool(bound)))
    return result


def bound(scenario, tolerance=None, threads=0, output=None, progress=None):
    """What `pztsim bound FILE --json` prints for the scenario, parsed: the
    time-optimal bound of every case (docs/bound.md). `tolerance` is a time ("1 us"
    or seconds), `threads` 0 for all cores; with `output` (a .h5 path) the optimal
    inputs are also written as runs, as `-o` does. A bound that did not converge is
    still returned (the program's exit status 1); bad input raises ScenarioError or
    CommandError. `progress`: see Progress (one report per case). Ctrl-C takes effect
    when it returns, as for the program's `bound`."""
    tol = "" if tolerance is None else _value_text(tolerance)
    with _progress(progress, scenario.name) as callback:
        result = _core._bound(scenario, tol, int(threads), "" if output is None else str(output), callback)
    _, text, _ = _checked(result, ok=(0, 1))
    return json.loads(text)


def tune(scenario, controller=None, objective=None, threads=0, output=None, progress=None):
    """Tunes one controller of the scenario as `pztsim tune` does (docs/tuning.md).
    `controller` and `objective` override tune.controller and tune.objective,
    `threads` 0 for all cores. Returns a dict:
      "controller": its name;
      "values": the tuned keys of that controller: without `output` as the program
        prints them ({"kp": "0.475765", "ki": "457.253 1/s", ...}); with `output`,
        the keys whose values in the written file differ from the scenario's, as the
        resolved scenario holds them (numbers in SI units);
      "sets": the same as --set options ("controllers[INDEX].kp=0.475765"), for
        load(file, set=...) or Scenario.set;
      "table": the table the program prints (the objective and constraints before
        and after);
      "scenario": with `output` (a .yaml path) the tuned scenario file written there,
        loaded; else None.
    Raises CommandError when no point meets the constraints or the input is bad.
    `progress`: see Progress (one report per evaluation). Ctrl-C stops the search at
    the next evaluation and raises KeyboardInterrupt; nothing is written."""
    name = controller or scenario.get("tune.controller")
    with _progress(progress, scenario.name) as callback:
        result = _core._tune(scenario, controller or "", objective or "", int(threads),
                             "" if output is None else str(output), callback)
    status, text, _ = _checked(result)
    values, table = {}, text
    if output is None:
        head, _, tail = text.partition("tuned values (")
        table = head
        for line in tail.splitlines()[1:]:
            key, sep, value = line.strip().partition(": ")
            if sep and len(value) >= 2 and value[0] == value[-1] == '"':
                values[key] = value[1:-1]
        tuned = None
    else:
        # The file holds the tuned keys (the program writes the scenario with them): the
        # keys of the controller whose resolved values differ from the scenario's.
        tuned = load(output)
        before, after = _controller_node(scenario, name), _controller_node(tuned, name)
        values = {k: v for k, v in after.items() if before.get(k) != v}
    index = list(scenario.controllers).index(name)
    sets = [f"controllers[{index}].{k}={_value_text(v)}" for k, v in values.items() if k != "checks"]
    return {"controller": name, "values": values, "sets": sets, "table": table, "scenario": tuned}


def _h5_text(v):
    return v.decode("utf-8", "surrogateescape") if isinstance(v, bytes) else str(v)


def _h5_value(v):
    """An HDF5 attribute as the module's run attributes are given: str, list of str,
    int or float."""
    np = _need("numpy", "pztsim (an HDF5 attribute)")
    if isinstance(v, (bytes, str)):
        return _h5_text(v)
    a = np.asarray(v)
    if a.dtype.kind in "SOU":
        return [_h5_text(x) for x in a.reshape(-1)]
    if a.shape in ((), (1,)):
        x = a.reshape(-1)[0]
        return int(x) if a.dtype.kind in "iu" else float(x)
    return a


def _h5_layout(group):
    """An h5py group as the layout dict of Group (attrs, datasets, dataset_attrs, groups)."""
    h5py = _need("h5py", "pztsim (an HDF5 group)")
    layout = {"attrs": {k: _h5_value(v) for k, v in group.attrs.items()}, "datasets": {}, "dataset_attrs": {},
              "groups": {}}
    for name, item in group.items():
        if isinstance(item, h5py.Group):
            layout["groups"][name] = _h5_layout(item)
        else:
            layout["datasets"][name] = item[()]
            layout["dataset_attrs"][name] = {k: _h5_value(v) for k, v in item.attrs.items()}
    return layout


def bode(scenario, output=None, plots=False, progress=None):
    """The frequency response of the scenario's plant as `pztsim bode FILE -o OUTPUT
    --no-png -q` computes it (the program's command itself; docs/scenario-format.md,
    "pztsim bode"), read back from the file it writes: a Group "bode" with the group
    /bode of the file (docs/hdf5-format.md): its attributes (dc_gain_db,
    bandwidth_hz, peak_db, the deviations, ...) and its subgroups linearized, sweep
    (with bode.sweep) and model1 (with bode.reference: plant1), each with the NumPy
    arrays f (Hz), mag_db, phase_deg (and residual); `.summary` is the text the
    program prints. With `output` (a .h5 path) the file stays there, and plots=True
    draws its PNG beside it. `progress`: see Progress (one report per sweep
    frequency). Ctrl-C stops the sweep and raises KeyboardInterrupt."""
    h5py = _need("h5py", "pztsim.bode")
    if plots and output is None:
        raise ValueError("pztsim: bode(plots=True) draws the PNG beside `output`: give output=PATH.h5")

    def response(path):
        with _progress(progress, scenario.name) as callback:
            result = _core._bode(scenario, str(path), not plots, callback)
        _, text, _ = _checked(result)
        with h5py.File(path, "r") as f:
            g = Group("bode", _h5_layout(f["bode"]))
        g.summary = text
        return g

    if output is not None:
        return response(output)
    with tempfile.TemporaryDirectory(prefix="pztsim-bode-") as d:
        return response(os.path.join(d, "bode.h5"))


def _controller_node(scenario, name):
    for c in scenario.get("controllers"):
        if c.get("name") == name:
            return c
    raise KeyError(f"pztsim: scenario {scenario.name!r} has no controller {name!r}")
