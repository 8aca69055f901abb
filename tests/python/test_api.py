"""The Python module against the pztsim program (docs/python.md).

Every reference here is the program itself, run as a subprocess (PZTSIM_CLI, the
path ctest passes): the HDF5 file of `pztsim run` read with h5py, the JSON of
`pztsim design --json`, the first line of `pztsim validate`'s error. The module is
imported from PYTHONPATH (build/python).
"""

import json
import math
import os
import struct
import subprocess
import textwrap
from pathlib import Path

import h5py
import numpy as np
import pytest

import pztsim

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "scenarios" / "examples"
CLI = os.environ.get("PZTSIM_CLI", str(ROOT / "build" / "cli" / "pztsim"))

# Attributes that differ between two runs of the same scenario by their nature: the
# run's wall-clock time, and the file's creation time.
TIMING_ATTRS = {"wall_time_s"}
ROOT_TIME_ATTRS = {"created_utc"}


def cli(*args, check=True):
    r = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"pztsim {' '.join(map(str, args))} exited {r.returncode}:\n{r.stderr}")
    return r


def same_bits(a, b):
    """Two numbers (or arrays) with the same dtype kind, shape and bytes (NaN == NaN)."""
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype.kind == b.dtype.kind and a.shape == b.shape and a.astype(a.dtype.newbyteorder("=")).tobytes() == \
        b.astype(b.dtype.newbyteorder("=")).tobytes()


def h5_value(v):
    """An h5py attribute as the module gives it: str, list of str, int or float."""
    if isinstance(v, bytes):
        return v.decode("utf-8", "surrogateescape")
    if isinstance(v, str):
        return v
    a = np.asarray(v)
    if a.dtype.kind in "SO" or a.dtype.kind == "U":
        return [x.decode("utf-8", "surrogateescape") if isinstance(x, bytes) else str(x) for x in a.reshape(-1)]
    return a


def assert_attr_equal(where, name, ours, theirs):
    theirs = h5_value(theirs)
    if isinstance(theirs, (str, list)):
        assert ours == theirs, f"{where} attribute {name}: {ours!r} != file {theirs!r}"
        return
    assert theirs.shape in ((), (1,)), f"{where} attribute {name} has shape {theirs.shape}"
    if theirs.dtype.kind == "f":
        assert isinstance(ours, float), f"{where} attribute {name}: {ours!r} is not a float"
        assert struct.pack("<d", ours) == struct.pack("<d", float(theirs.reshape(-1)[0])), \
            f"{where} attribute {name}: {ours!r} != file {theirs!r}"
    else:
        assert theirs.dtype.kind in "iu", f"{where} attribute {name}: file type {theirs.dtype}"
        assert isinstance(ours, int) and ours == int(theirs.reshape(-1)[0]), \
            f"{where} attribute {name}: {ours!r} != file {theirs!r}"


def assert_group_equal(group, h5group, where, skip_attrs=frozenset()):
    """The module's Group against the file's group: the same attributes, datasets
    (dtype, shape, bytes, attributes) and subgroups, recursively."""
    file_attrs = set(h5group.attrs) - skip_attrs
    assert set(group.attrs) - skip_attrs == file_attrs, f"{where}: attributes differ"
    for name in file_attrs:
        assert_attr_equal(where, name, group.attrs[name], h5group.attrs[name])
    file_datasets = {k for k, v in h5group.items() if isinstance(v, h5py.Dataset)}
    file_groups = {k for k, v in h5group.items() if isinstance(v, h5py.Group)}
    assert set(group.datasets) == file_datasets, f"{where}: datasets differ"
    assert set(group.groups) == file_groups, f"{where}: groups differ"
    for name in file_datasets:
        ours, theirs = group.datasets[name], h5group[name][()]
        assert isinstance(ours, np.ndarray), f"{where}/{name} is not a NumPy array"
        assert ours.dtype == theirs.dtype.newbyteorder("="), f"{where}/{name}: dtype {ours.dtype} != {theirs.dtype}"
        assert ours.shape == theirs.shape, f"{where}/{name}: shape {ours.shape} != {theirs.shape}"
        assert ours.tobytes() == theirs.astype(theirs.dtype.newbyteorder("=")).tobytes(), \
            f"{where}/{name}: values differ"
        attrs = h5group[name].attrs
        assert set(group.dataset_attrs[name]) == set(attrs), f"{where}/{name}: dataset attributes differ"
        for a in attrs:
            assert_attr_equal(f"{where}/{name}", a, group.dataset_attrs[name][a], attrs[a])
    for name in file_groups:
        assert_group_equal(group.groups[name], h5group[name], f"{where}/{name}")


def file_runs(h5file):
    """The file's runs in their order (the attribute index)."""
    runs = sorted(h5file["runs"].items(), key=lambda kv: int(kv[1].attrs["index"]))
    assert [int(g.attrs["index"]) for _, g in runs] == list(range(len(runs)))
    return runs


# paper_table1: NSC with its design and switch events; staircase: a case beyond a
# step, with its segments.
RUN_SCENARIOS = [
    ("paper_table1.yaml", []),
    ("staircase.yaml", []),
]


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("example,sets", RUN_SCENARIOS, ids=[e for e, _ in RUN_SCENARIOS])
def test_run_matches_the_file_of_pztsim_run(tmp_path, example, sets, threads):
    # The program on one thread, pztsim.run on one and on two: the same runs.
    out = tmp_path / "cli.h5"
    cli("run", EXAMPLES / example, "-o", out, "-q", "--threads", "1", *[a for s in sets for a in ("--set", s)])
    runs = pztsim.run(pztsim.load(EXAMPLES / example, set=sets), threads=threads)
    with h5py.File(out, "r") as f:
        expected = file_runs(f)
        assert [r.name for r in runs] == [name for name, _ in expected]
        for r, (name, g) in zip(runs, expected):
            assert_group_equal(r, g, f"/runs/{name}", skip_attrs=TIMING_ATTRS)
            assert isinstance(r.wall_time_s, float) and r.wall_time_s > 0
            # By name, as documented: attributes, arrays, metrics.
            assert r.controller == h5_value(g.attrs["controller"])
            assert r.case == h5_value(g.attrs["case"])
            assert same_bits(r.step_m, g.attrs["step_m"])
            assert r.t.tobytes() == g["t"][()].tobytes() and r.y.tobytes() == g["y"][()].tobytes()
            assert r.x.shape == g["x"].shape
            assert set(r.metrics) == set(g["metrics"].attrs)
            assert same_bits(r.metrics["iae"], g["metrics"].attrs["iae"])
    assert len(runs) > 0


def test_run_output_writes_the_file_pztsim_run_writes(tmp_path):
    scen = EXAMPLES / "paper_table1.yaml"
    sets = ["cases=[\"500 nm\", \"5 um\"]"]
    ref, ours = tmp_path / "cli.h5", tmp_path / "py.h5"
    cli("run", scen, "-o", ref, "-q", "--set", sets[0])
    runs = pztsim.run(pztsim.load(scen, set=sets), output=ours)
    assert len(runs) == 4 * 2
    with h5py.File(ref, "r") as a, h5py.File(ours, "r") as b:
        assert set(a.attrs) == set(b.attrs)
        for k in set(a.attrs) - ROOT_TIME_ATTRS:
            va, vb = h5_value(a.attrs[k]), h5_value(b.attrs[k])
            assert same_bits(va, vb) if isinstance(va, np.ndarray) else va == vb, k
        assert set(a) == set(b)
        for k in ("summary",):
            assert a[k].dtype == b[k].dtype and a[k][()].tobytes() == b[k][()].tobytes()
        for (name, ga), (name_b, gb) in zip(file_runs(a), file_runs(b)):
            assert name == name_b
            for ds in ("t", "y", "y_meas", "r", "u", "x", "mode"):
                assert ga[ds][()].tobytes() == gb[ds][()].tobytes(), f"{name}/{ds}"


def write(tmp_path, text):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    return p


def table1_text(**replace):
    text = (EXAMPLES / "paper_table1.yaml").read_text()
    for old, new in replace.items():
        assert text.count(old) >= 1, old
        text = text.replace(old, new, 1)
    return text


def line_of(text, needle):
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def cli_error(path, *args):
    r = cli("validate", path, *args, check=False)
    assert r.returncode == 2, r
    return r.stderr.splitlines()[0]


def test_unknown_key_raises_scenario_error_at_its_line(tmp_path):
    text = table1_text(**{"    zeta: 0.785\n    switching": "    zetta: 0.785\n    switching"})
    p = write(tmp_path, text)
    with pytest.raises(pztsim.ScenarioError) as e:
        pztsim.load(p)
    err = e.value
    assert isinstance(err, ValueError)
    assert err.file == str(p)
    assert err.line == line_of(text, "zetta:")
    assert err.column == 5
    assert err.key == "controllers[0].zetta"
    assert str(err) == cli_error(p)


def test_bad_value_raises_scenario_error_with_key_and_rule(tmp_path):
    text = table1_text(**{"    zeta: 0.785\n    switching": "    zeta: 1.2\n    switching"})
    p = write(tmp_path, text)
    with pytest.raises(pztsim.ScenarioError) as e:
        pztsim.load(p)
    err = e.value
    assert (err.file, err.line, err.key) == (str(p), line_of(text, "zeta: 1.2"), "controllers[0].zeta")
    assert err.column is not None and err.column > 0
    assert "1.2" in err.message and "zeta" in err.message
    assert str(err) == cli_error(p)


def test_set_option_error_names_the_option(tmp_path):
    scen = EXAMPLES / "paper_table1.yaml"
    with pytest.raises(pztsim.ScenarioError) as e:
        pztsim.load(scen, set={"plant.u_bar": "10 s"})
    err = e.value
    assert err.file == "--set plant.u_bar=10 s"
    assert err.line is None and err.column is None
    assert err.key == "plant.u_bar"
    assert str(err) == cli_error(scen, "--set", "plant.u_bar=10 s")


def test_set_then_get_round_trips_with_units():
    s = pztsim.load(EXAMPLES / "paper_table1.yaml")
    assert s.get("plant.a1") == -1.1109e6
    s.set("plant.a1", "-1.2e6 1/s^2")
    assert s.get("plant.a1") == -1.2e6
    s.set("plant.u_bar", "15 um")
    assert s.get("plant.u_bar") == pytest.approx(15e-6, rel=1e-15, abs=0)
    s.set("plant.u_bar", 14e-6)  # a float in SI, set again on the same path
    assert s.get("plant.u_bar") == 14e-6
    s.set("controllers[0].omega", "320 Hz")
    assert s.get("controllers[0].omega") == pytest.approx(2 * math.pi * 320, rel=1e-15)
    assert s.get("solver.type") == "exact"
    assert s.sets == ["plant.a1=-1.2e6 1/s^2", "plant.u_bar=1.4e-05", "controllers[0].omega=320 Hz"]
    # A rejected set leaves the scenario as it was.
    with pytest.raises(pztsim.ScenarioError) as e:
        s.set("controllers[0].zeta", 1.5)
    assert e.value.key == "controllers[0].zeta"
    assert s.get("controllers[0].zeta") == 0.785
    with pytest.raises(pztsim.ScenarioError):
        s.get("plant.no_such_key")


def test_get_in_a_unit_gives_back_the_number_written():
    s = pztsim.load(EXAMPLES / "paper_table1.yaml", set={"plant.u_bar": "15 um", "controllers[0].omega": "320 Hz"})
    assert s.get("plant.u_bar", "um") == 15.0
    assert s.get("plant.u_bar", "nm") == 15000.0
    assert s.get("plant.u_bar", "mm") == 0.015
    assert s.get("controllers[0].omega", "Hz") == 320.0       # an angular frequency, in Hz
    assert s.get("controllers[0].omega", "kHz") == 0.32
    assert s.get("plant.a1", "1/s^2") == s.get("plant.a1")
    with pytest.raises(ValueError, match=r"plant.u_bar \(a length\): unit 'Hz' is not a length"):
        s.get("plant.u_bar", "Hz")
    with pytest.raises(pztsim.ScenarioError):
        s.get("solver.type", "um")  # not a number


def test_set_values_reach_the_run_as_the_program_sets_them(tmp_path):
    """The same --set options through the module and through the program give the
    same scenario: the file's root attribute `scenario` (the resolved YAML)."""
    scen = EXAMPLES / "paper_table1.yaml"
    sets = {"plant.a1": "-1.2e6 1/s^2", "plant.u_bar": "10 um", "cases": "[\"1 um\"]",
            "controllers": "[{name: nsc, type: nsc, omega: \"320 Hz\", zeta: 0.8}]", "comparison.baseline": "nsc"}
    out = tmp_path / "cli.h5"
    cli("run", scen, "-o", out, "-q", *[a for k, v in sets.items() for a in ("--set", f"{k}={v}")])
    s = pztsim.load(scen, set=sets)
    with h5py.File(out, "r") as f:
        expected = h5_value(f.attrs["scenario"])
    assert s.resolved_yaml() == expected
    (r,) = pztsim.run(s)
    with h5py.File(out, "r") as f:
        assert_group_equal(r, f["runs"][r.name], r.name, skip_attrs=TIMING_ATTRS)


@pytest.mark.parametrize("example,sets", [
    ("paper_table1.yaml", []),
    ("paper_table1.yaml", ["controllers[0].zeta=0.8"]),
    ("double_integrator_lag.yaml", []),
    ("shootout.yaml", []),
], ids=["paper_table1", "paper_table1_zeta", "double_integrator_lag", "shootout"])
def test_design_matches_pztsim_design_json(example, sets):
    expected = json.loads(cli("design", EXAMPLES / example, "--json",
                              *[a for s in sets for a in ("--set", s)]).stdout)
    got = pztsim.design(pztsim.load(EXAMPLES / example, set=sets))
    assert got == expected
    assert got["designs"] or got["rival_designs"]


@pytest.mark.parametrize("threads", [1, 2, 5])
def test_montecarlo_matches_the_table_of_pztsim_montecarlo(tmp_path, threads):
    """The DataFrame against /montecarlo/samples of the program's file (one thread),
    read here with h5py field by field, at 1, 2 and 5 threads (more than the cores
    here): the table does not depend on the thread count."""
    scen = EXAMPLES / "paper_robustness.yaml"
    ref = tmp_path / "cli.h5"
    cli("montecarlo", scen, "-n", 6, "--seed", 7, "--threads", 1, "-o", ref, "-q")
    df = pztsim.montecarlo(pztsim.load(scen), n=6, seed=7, threads=threads, progress=False)
    with h5py.File(ref, "r") as f:
        d = f["montecarlo/samples"]
        table = d[()]
        assert list(df.columns) == list(table.dtype.names)
        assert len(df) == len(table) == 6 * 3 * len(f["montecarlo/samples"].attrs["cases"])
        status_names = {v: k for k, v in h5py.check_enum_dtype(d.dtype["status"]).items()}
        for name in table.dtype.names:
            col = table[name]
            if name == "status":
                assert list(df[name].astype(str)) == [status_names[int(v)] for v in col]
            elif col.dtype.kind == "S":
                assert list(df[name]) == [v.decode() for v in col]
            else:
                ours = df[name].to_numpy()
                assert ours.dtype == col.dtype.newbyteorder("="), name
                assert ours.tobytes() == col.astype(col.dtype.newbyteorder("=")).tobytes(), name
        assert df.attrs["units"]["settling_time_s"] == "s"
    assert set(df["controller"]) == {"nsc", "lq", "pid_aw"}
    assert list(df["sample"].unique()) == list(range(6))


def test_montecarlo_error_is_the_programs(tmp_path):
    s = pztsim.load(EXAMPLES / "paper_table1.yaml")
    with pytest.raises(pztsim.StudyError) as e:
        pztsim.montecarlo(s, n=2)
    assert e.value.status == 2
    assert "is no study" in str(e.value)
    assert str(e.value) == cli("montecarlo", EXAMPLES / "paper_table1.yaml", "-n", 2, "-q", check=False).stderr.rstrip("\n")


def test_report_is_pztsim_report_json(tmp_path):
    """report() against `pztsim report --json` on the same study file, and the report
    written to a directory against the one the program writes."""
    study = tmp_path / "study.h5"
    cli("montecarlo", EXAMPLES / "paper_robustness.yaml", "-n", 8, "--seed", 3, "-o", study, "-q")
    expected = json.loads(cli("report", study, "--json", "-q").stdout)
    ours_dir, cli_dir = tmp_path / "ours", tmp_path / "theirs"
    got = pztsim.report(study, output=ours_dir, plots=False)
    assert got == expected
    assert got["samples_done"] == 8
    cli("report", study, "-o", cli_dir, "--no-plots", "-q")
    assert (ours_dir / "report.md").read_text() == (cli_dir / "report.md").read_text()
    assert not list(ours_dir.glob("*.png"))


def test_report_error_is_the_programs(tmp_path):
    runs = tmp_path / "runs.h5"
    cli("run", EXAMPLES / "double_integrator.yaml", "-o", runs, "-q")
    with pytest.raises(pztsim.CommandError) as e:
        pztsim.report(runs)
    assert e.value.status == 2
    assert str(e.value) == cli("report", runs, "--json", "-q", check=False).stderr.rstrip("\n")


def without_seconds(j):
    return {k: v for k, v in j.items() if k != "seconds"}


def test_bound_is_pztsim_bound_json(monkeypatch):
    monkeypatch.setenv("PZTSIM_CACHE_DIR", "off")  # both compute the bound: "cached" is false on both sides
    scen = EXAMPLES / "double_integrator.yaml"
    expected = json.loads(cli("bound", scen, "--json", "--tolerance", "10 us", "-q").stdout)
    got = pztsim.bound(pztsim.load(scen), tolerance="10 us")
    assert without_seconds(got) == without_seconds(expected)
    assert got["bounds"] and all(b["converged"] for b in got["bounds"])


TUNE_SETS = ["tune.search.global=none", "tune.search.local_evaluations=30"]


def test_tune_values_are_those_pztsim_tune_prints(tmp_path):
    """The tuned values against the lines `pztsim tune` prints without -o, and with an
    output file against the file the program writes."""
    scen = EXAMPLES / "paper_table1_tuned.yaml"
    args = [a for s in TUNE_SETS for a in ("--set", s)]
    printed = cli("tune", scen, *args, "-q").stdout
    lines = printed.split("tuned values (")[1].splitlines()[1:]
    expected = {k.strip(): v.strip()[1:-1] for k, _, v in (l.partition(": ") for l in lines) if v}
    s = pztsim.load(scen, set=TUNE_SETS)
    got = pztsim.tune(s)
    assert got["controller"] == "pid_aw"
    assert got["values"] == expected and expected
    assert got["scenario"] is None
    def untimed(text):  # the line "N evaluations in T s (M ms each)" holds the search's time
        return [line for line in text.splitlines() if " evaluations in " not in line]

    assert untimed(got["table"]) == untimed(printed.split("tuned values (")[0])
    assert "pid_aw" in got["table"]
    ours, theirs = tmp_path / "ours.yaml", tmp_path / "theirs.yaml"
    written = pztsim.tune(s, output=ours)
    cli("tune", scen, *args, "-o", theirs, "-q")
    assert ours.read_text() == theirs.read_text()
    # The tuned file holds the values printed: each key reads back as the option sets it.
    index = list(s.controllers).index("pid_aw")
    assert got["sets"] == [f"controllers[{index}].{k}={v}" for k, v in expected.items()]
    applied = pztsim.load(scen, set=TUNE_SETS + got["sets"])
    for key in expected:
        path = f"controllers[{index}].{key}"
        assert written["scenario"].get(path) == applied.get(path)
    assert written["values"] == {k: applied.get(f"controllers[{index}].{k}") for k in expected}


def test_the_example_script_runs_and_writes_its_files(tmp_path):
    """examples/python/table1_and_tornado.py (docs/python.md) on a small study: it
    exits 0, writes its four files, and its table holds the program's settling times."""
    import sys
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "python" / "table1_and_tornado.py"), str(tmp_path),
                        "-n", "12"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for name in ("table1.csv", "table1.png", "study.h5", "tornado.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    ref = tmp_path / "cli.h5"
    cli("run", EXAMPLES / "paper_table1.yaml", "-o", ref, "-q")
    rows = (tmp_path / "table1.csv").read_text().splitlines()
    header = rows[0].split(",")
    with h5py.File(ref, "r") as f:
        for g in f["runs"].values():
            m = g["metrics"].attrs
            step_um = float(g.attrs["step_m"]) * 1e6
            row = next(r.split(",") for r in rows[1:] if math.isclose(float(r.split(",")[0]), step_um))
            cell = row[header.index(h5_value(g.attrs["controller"]))]
            if int(m["settled"]):
                assert float(cell) == float(m["settling_time_s"]) * 1e3
            else:
                assert cell == ""


def test_import_needs_no_numpy_and_a_call_that_does_says_so(tmp_path):
    """`import pztsim` in an interpreter without NumPy, h5py and pandas (the machine's
    `python3` may be another CPython 3.11 than Debian's): the import and load work, and
    run and montecarlo raise an ImportError that names the package."""
    import sys
    script = tmp_path / "no_numpy.py"
    script.write_text(textwrap.dedent(f"""
        import sys
        for name in ("numpy", "h5py", "pandas"):
            sys.modules[name] = None   # import fails as when it is not installed
        import pztsim
        s = pztsim.load({str(EXAMPLES / "paper_table1.yaml")!r})
        print(s.get("solver.type"))
        for call in (lambda: pztsim.run(s), lambda: pztsim.montecarlo(s, n=2)):
            try:
                call()
            except ImportError as e:
                print(e)
        """))
    env = dict(os.environ, PYTHONPATH=str(Path(pztsim.__file__).resolve().parents[1]))
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == "exact"
    assert lines[1].startswith("pztsim: pztsim.run needs numpy, which this interpreter") and "python3-numpy" in lines[1]
    assert lines[2].startswith("pztsim: pztsim.montecarlo needs h5py") and "python3-h5py" in lines[2]


BODE_SETS = ["bode.sweep_points=4"]


def test_bode_is_the_file_and_the_summary_of_pztsim_bode(tmp_path):
    """bode() against the file `pztsim bode -o` writes, read with h5py (every attribute
    and array of /bode, bit for bit), and its summary against what the program prints."""
    scen = EXAMPLES / "hifi_bode.yaml"
    ref = tmp_path / "cli_bode.h5"
    printed = cli("bode", scen, *[a for s in BODE_SETS for a in ("--set", s)], "-o", ref, "--no-png", "-q").stdout
    reports = []
    got = pztsim.bode(pztsim.load(scen, set=BODE_SETS), progress=reports.append)
    assert got.summary == printed and printed.startswith("plant stage_chain, linearised: DC gain")
    with h5py.File(ref, "r") as f:
        assert_group_equal(got, f["bode"], "/bode")
        assert set(got.groups) == {"linearized", "sweep", "model1"}
        assert len(got.sweep.f) == 4 and len(got.linearized.f) == 300
    assert [(p.done, p.total, p.unit) for p in reports] == [(i, 4, "frequencies") for i in range(1, 5)]
    ours = tmp_path / "ours_bode.h5"
    pztsim.bode(pztsim.load(scen, set=BODE_SETS), output=ours, plots=True, progress=False)
    assert ours.stat().st_size > 0 and ours.with_suffix(".png").stat().st_size > 0
    with pytest.raises(ValueError, match="plots=True"):
        pztsim.bode(pztsim.load(scen), plots=True)


def test_warnings_are_those_pztsim_validate_prints():
    """Scenario.warnings() against the warning lines of `pztsim validate` on a scenario
    with three (a step inside the band, u_bar in metres, (40) relaxed), and none on the
    scenario as shipped."""
    scen = EXAMPLES / "paper_table1_printed_bound.yaml"
    sets = ["controllers[0].omega=280 Hz", "controllers[0].checks=warn", 'cases=["500 nm", "12 nm"]',
            "plant.u_bar=12.5"]
    r = cli("validate", scen, *[a for s in sets for a in ("--set", s)])
    expected = [line for line in r.stderr.splitlines() if ": warning: " in line]
    got = pztsim.load(scen, set=sets).warnings()
    assert [str(w) for w in got] == expected and len(expected) == 3
    assert r.stdout.rstrip("\n").endswith(", 3 warnings")
    assert {(w.controller, w.case) for w in got} == {("nsc", "step_500nm"), ("nsc", "step_12nm")}
    assert any(w.message.startswith("design: eq40_zeta:") for w in got)
    assert pztsim.load(scen).warnings() == []


def assert_same_group(ours, theirs, where, skip_attrs=frozenset()):
    """Two Groups with the same attributes (value and Python type), datasets (dtype,
    shape, bytes, attributes) and subgroups, recursively (in any order: h5py lists a
    run group's members by name, the layout in the writer's order)."""
    assert set(ours.attrs) - skip_attrs == set(theirs.attrs) - skip_attrs, f"{where}: attributes differ"
    for k in set(ours.attrs) - skip_attrs:
        a, b = ours.attrs[k], theirs.attrs[k]
        assert type(a) is type(b), f"{where} attribute {k}: {type(a).__name__} != {type(b).__name__}"
        assert (struct.pack("<d", a) == struct.pack("<d", b)) if isinstance(a, float) else a == b, \
            f"{where} attribute {k}: {a!r} != {b!r}"
    assert set(ours.datasets) == set(theirs.datasets), f"{where}: datasets differ"
    for k in ours.datasets:
        assert same_bits(ours.datasets[k], theirs.datasets[k]) and ours.datasets[k].dtype == theirs.datasets[k].dtype, \
            f"{where}/{k}: values differ"
        assert ours.dataset_attrs[k] == theirs.dataset_attrs[k], f"{where}/{k}: dataset attributes differ"
    assert set(ours.groups) == set(theirs.groups), f"{where}: groups differ"
    for k in ours.groups:
        assert_same_group(ours.groups[k], theirs.groups[k], f"{where}/{k}")


def test_read_runs_of_the_programs_file_is_what_run_returns(tmp_path):
    """read_runs (h5py) on the file of `pztsim run` against pztsim.run (the C++ layout):
    the same runs, in the same order, with the same attribute types and values."""
    ref = tmp_path / "cli.h5"
    cli("run", EXAMPLES / "staircase.yaml", "-o", ref, "-q")
    read = pztsim.read_runs(ref)
    ran = pztsim.run(pztsim.load(EXAMPLES / "staircase.yaml"), progress=False)
    assert [r.name for r in read] == [r.name for r in ran] and read
    for a, b in zip(read, ran):
        assert_same_group(a, b, f"/runs/{a.name}", skip_attrs=TIMING_ATTRS)
    with pytest.raises(ValueError, match="no group /runs"):
        study = tmp_path / "study.h5"
        cli("montecarlo", EXAMPLES / "paper_robustness.yaml", "-n", 2, "-o", study, "-q")
        pztsim.read_runs(study)


def test_replay_is_pztsim_montecarlo_replay(tmp_path):
    scen = EXAMPLES / "paper_robustness.yaml"
    ref = tmp_path / "cli_replay.h5"
    cli("montecarlo", scen, "-n", 20, "--seed", 4, "--replay", 13, "-o", ref, "-q")
    got = pztsim.replay(pztsim.load(scen), 13, n=20, seed=4)
    expected = pztsim.read_runs(ref)
    assert [r.name for r in got] == [r.name for r in expected] and len(got) == 3
    for a, b in zip(got, expected):
        assert_same_group(a, b, f"/runs/{a.name}", skip_attrs=TIMING_ATTRS)


def test_montecarlo_resume_completes_an_interrupted_study_to_the_whole_table(tmp_path):
    """A study stopped by its progress callback, resumed with resume=True: the table of
    the same study run whole by the program."""
    scen = EXAMPLES / "paper_robustness.yaml"
    study, whole = tmp_path / "study.h5", tmp_path / "whole.h5"
    s = pztsim.load(scen)

    def stop(p):
        if p.done == 7:
            raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        pztsim.montecarlo(s, n=30, seed=9, threads=2, output=study, progress=stop)
    with h5py.File(study, "r") as f:
        assert int(f.attrs["complete"]) == 0 and 7 <= int(f.attrs["samples_done"]) < 30
    df = pztsim.montecarlo(s, n=30, seed=9, threads=2, output=study, resume=True, progress=False)
    cli("montecarlo", scen, "-n", 30, "--seed", 9, "--threads", 1, "-o", whole, "-q")
    with h5py.File(whole, "r") as f:
        expected = pztsim.samples_frame(f)
    assert df.equals(expected) and len(df) == 30 * 3
    with pytest.raises(ValueError, match="resume=True"):
        pztsim.montecarlo(s, n=3, resume=True)
