"""Ctrl-C and progress from Python (docs/python.md, "Progress and Ctrl-C").

A SIGINT is sent by the process to itself from a progress callback, at a known
report, so that the test is deterministic; each such test runs in a child
interpreter of its own (the signal dispositions of the pytest process stay
untouched). The references are the program: a study interrupted from Python and
resumed by `pztsim montecarlo --resume` must hold the table of the same study run
whole by the program.
"""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import h5py
import pytest

import pztsim

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "scenarios" / "examples"
CLI = str(Path(os.environ.get("PZTSIM_CLI", ROOT / "build" / "cli" / "pztsim")).resolve())


def child(tmp_path, body):
    """Runs `body` in a child interpreter with the module on its path: (exit status,
    stdout, stderr)."""
    script = tmp_path / "child.py"
    script.write_text("import os, signal, sys\nimport pztsim\n" + textwrap.dedent(body))
    env = dict(os.environ, PYTHONPATH=str(Path(pztsim.__file__).resolve().parents[1]))
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, cwd=tmp_path, timeout=240,
                       env=env)
    return r.returncode, r.stdout, r.stderr


def table_bytes(path):
    with h5py.File(path, "r") as f:
        return f["montecarlo/samples"][()].tobytes(), int(f.attrs["complete"])


def test_ctrl_c_stops_a_study_which_the_program_resumes_to_the_same_table(tmp_path):
    study, whole = tmp_path / "study.h5", tmp_path / "whole.h5"
    scen = EXAMPLES / "paper_robustness.yaml"
    status, out, err = child(tmp_path, f"""
        s = pztsim.load({str(scen)!r})
        seen = []
        def progress(p):
            seen.append(p.done)
            if p.done == 25:
                os.kill(os.getpid(), signal.SIGINT)
        try:
            pztsim.montecarlo(s, n=300, seed=5, threads=2, output={str(study)!r}, progress=progress)
            print("not interrupted")
        except KeyboardInterrupt as e:
            print("KeyboardInterrupt:", e)
        # The interpreter's handler is back, and the next call is not interrupted.
        print("handler back:", signal.getsignal(signal.SIGINT) is signal.default_int_handler)
        print("next call rows:", len(pztsim.montecarlo(s, n=2, seed=5, threads=2, progress=False)))
        try:
            os.kill(os.getpid(), signal.SIGINT)
            signal.sigtimedwait([], 0.01) if hasattr(signal, "sigtimedwait") else None
            for _ in range(10**6):
                pass
            print("no KeyboardInterrupt from Python's handler")
        except KeyboardInterrupt:
            print("Python's own Ctrl-C works")
        """)
    assert status == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("KeyboardInterrupt: pztsim: interrupted by SIGINT: ") and "--resume" in lines[0], out
    assert lines[1:] == ["handler back: True", "next call rows: 6", "Python's own Ctrl-C works"], out
    _, complete = table_bytes(study)
    assert complete == 0
    with h5py.File(study, "r") as f:
        done = int(f.attrs["samples_done"])
    assert 25 <= done < 300
    r = subprocess.run([CLI, "montecarlo", scen, "-n", "300", "--seed", "5", "-o", study, "--resume", "-q"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    subprocess.run([CLI, "montecarlo", scen, "-n", "300", "--seed", "5", "-o", whole, "-q", "--threads", "1"],
                   check=True, capture_output=True)
    assert table_bytes(study) == table_bytes(whole)


# (call, scenario, its --set options, output file, the report at which SIGINT is sent)
INTERRUPTED_CALLS = [
    ("run", "paper_table1.yaml", [], "runs.h5", 3),
    ("tune", "paper_table1_tuned.yaml", ["tune.search.global=none", "tune.search.local_evaluations=200"],
     "tuned.yaml", 4),
    ("bode", "hifi_bode.yaml", ["bode.sweep_points=6"], "bode.h5", 2),
]


@pytest.mark.parametrize("call,example,sets,output,stop_at", INTERRUPTED_CALLS, ids=[c[0] for c in INTERRUPTED_CALLS])
def test_ctrl_c_stops_the_call_and_writes_no_file(tmp_path, call, example, sets, output, stop_at):
    """run (between two runs), tune (at the next evaluation), bode (in the sweep):
    KeyboardInterrupt with the program's message, no file (nor its .partial), the
    callback called up to the report at which the signal came, and the next call runs."""
    out_file = tmp_path / output
    status, out, err = child(tmp_path, f"""
        s = pztsim.load({str(EXAMPLES / example)!r}, set={sets!r})
        reports = []
        def progress(p):
            reports.append(p.done)
            if p.done == {stop_at}:
                # In this thread: the callback may run on a worker thread of the call,
                # and a signal sent to the process could reach another thread after the
                # callback had returned (a report or more later).
                signal.raise_signal(signal.SIGINT)
        try:
            pztsim.{call}(s, output={str(out_file)!r}, progress=progress)
        except KeyboardInterrupt as e:
            print(e)
        print(reports)
        if {call!r} == "run":
            print(len(pztsim.run(s, progress=False)))
        """)
    assert status == 0, err
    lines = out.splitlines()
    assert lines[:2] == ["pztsim: interrupted by SIGINT; no output written", str(list(range(1, stop_at + 1)))], out
    if call == "run":
        assert lines[2] == "32", out
    assert not out_file.exists() and not list(tmp_path.glob(output + "*"))


def test_an_exception_in_the_callback_stops_the_study_and_is_raised():
    s = pztsim.load(EXAMPLES / "paper_robustness.yaml")
    calls = []

    def progress(p):
        calls.append(p.done)
        if p.done == 3:
            raise ZeroDivisionError("from the callback")

    with pytest.raises(ZeroDivisionError, match="from the callback"):
        pztsim.montecarlo(s, n=500, seed=1, threads=2, progress=progress)
    assert calls == [1, 2, 3]  # not called again after it raised
    assert len(pztsim.montecarlo(s, n=2, seed=1, threads=2, progress=False)) == 6  # the flag is clear again


def test_progress_reports_every_run_sample_evaluation_and_case(monkeypatch):
    monkeypatch.setenv("PZTSIM_CACHE_DIR", "off")
    got = {}

    def keep(name):
        return lambda p: got.setdefault(name, []).append(p)

    pztsim.run(pztsim.load(EXAMPLES / "paper_table1.yaml"), progress=keep("run"))
    pztsim.montecarlo(pztsim.load(EXAMPLES / "paper_robustness.yaml"), n=40, seed=2, threads=2,
                      progress=keep("montecarlo"))
    pztsim.tune(pztsim.load(EXAMPLES / "paper_table1_tuned.yaml",
                            set=["tune.search.global=none", "tune.search.local_evaluations=12"]),
                progress=keep("tune"))
    pztsim.bound(pztsim.load(EXAMPLES / "double_integrator.yaml"), tolerance="10 us", progress=keep("bound"))
    assert [(p.done, p.total, p.unit) for p in got["run"]] == [(i, 32, "runs") for i in range(1, 33)]
    assert [(p.done, p.total, p.unit) for p in got["montecarlo"]] == [(i, 40, "samples") for i in range(1, 41)]
    assert [p.done for p in got["tune"]] == list(range(1, len(got["tune"]) + 1))
    assert 1 <= len(got["tune"]) <= 12 and all(p.total == 12 and p.unit == "evaluations" for p in got["tune"])
    ncases = len(pztsim.load(EXAMPLES / "double_integrator.yaml").cases)
    assert [(p.done, p.total, p.unit) for p in got["bound"]] == [(i, ncases, "cases") for i in range(1, ncases + 1)]
    for reports in got.values():
        times = [p.elapsed_s for p in reports]
        assert times == sorted(times) and times[0] >= 0


def test_a_tqdm_bar_goes_to_stderr_and_nothing_to_stdout(tmp_path):
    pytest.importorskip("tqdm")
    status, out, err = child(tmp_path, f"""
        s = pztsim.load({str(EXAMPLES / "paper_robustness.yaml")!r})
        pztsim.montecarlo(s, n=30, seed=1, threads=2, progress=True)
        pztsim.montecarlo(s, n=3, seed=1, threads=2)   # the default: a bar only after 0.5 s
        pztsim.run(pztsim.load({str(EXAMPLES / "paper_table1.yaml")!r}))
        """)
    assert status == 0, err
    assert out == ""
    # One bar, the study's (of 30 samples, named after the scenario); none for the short
    # calls. tqdm redraws at most every 0.1 s, and a bar that is closed is cleared.
    assert "paper_robustness:" in err and "/30 [" in err and "sample/s" in err, err
    assert "/3 [" not in err and "/32 [" not in err, err


def test_bad_progress_argument_is_refused():
    with pytest.raises(TypeError, match="progress must be a callable"):
        pztsim.run(pztsim.load(EXAMPLES / "double_integrator.yaml"), progress="yes")
