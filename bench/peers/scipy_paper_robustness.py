#!/usr/bin/python3
"""The Monte Carlo study scenarios/examples/paper_robustness.yaml written as a SciPy
user would write it: for every sample of a study that pztsim drew, the NSC, the LQ
gain and the anti-windup PID of the scenario, designed once on the NOMINAL model (35)
(`pztsim design --json`; the PID's gains as the scenario gives them), each facing the
sample's perturbed plant (a1, a2, b̃ from the study's table), simulated with
scipy.integrate.solve_ivp from event to event as bench/peers/scipy_paper_table1.py
does (scipy_loop.py: the NSC's guards, the corners of its unit saturation and of
σ_p are terminal events), at the scenario's tolerances (rtol, atol = atol_scale ×
typical magnitude), its output grid, duration and settling band, all read from the
resolved scenario the study file holds.

    /usr/bin/python3 bench/peers/scipy_paper_robustness.py PZTSIM [--method LSODA|RK45]
        [--samples 20] [--seed S] [--repeat 5] [--json FILE] [--check] [--study FILE.h5]
        [--compare N [--compare-repeat 3]]

Runs `PZTSIM montecarlo scenarios/examples/paper_robustness.yaml -n N --seed S
--threads 1 -q -o STUDY` (STUDY a temporary file unless --study is given), reads each
sample's a1, a2, b̃ from /montecarlo/samples, and simulates its 3 runs. No traces are
written (the study writes none per sample); each run's metrics are computed from its
trace on the grid: settling time, settled, overshoot, IAE, peak |u|, and from the
segments between events the saturated time and the level switches.

The cost per sample is the median over --repeat of (wall time of all N samples) / N,
in-process (the imports, the pztsim calls and the reading of the study file
excluded). With --check, each row's settled flag and settling time are compared with
the study table's (exit 1 when a flag differs or a settling time differs by more than
1 % relative); the other metrics' largest differences are printed for information.
The CPU time (time.process_time) is measured beside the wall time, for a busy machine.
--compare N also times pztsim's own study of N samples at --threads 1, whole process
(start-up, designs and file included, as bench/study_throughput.py), the median of
--compare-repeat runs, and prints the ratio of the costs per sample (SciPy / pztsim).
--json writes {peer, workload, samples, seed, median_s, per_sample_s, times_s,
cpu_per_sample_s, cpu_times_s, repeat, runs, checked, check_passed,
max_rel_settling_diff, max_rel_diff (per metric), switches_differ, scipy_version,
pztsim (with --compare: its median_s, per_sample_s, times_s, cpu_per_sample_s, ...),
ratio, ratio_cpu}.
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np
import scipy
import yaml

from scipy_loop import Loop, iae, nsc_run, overshoot, pid_run, saturated_time, settling_time, switches

SCENARIO = "scenarios/examples/paper_robustness.yaml"


def dec(v):
    return v.decode() if isinstance(v, bytes) else v


def read_study(path):
    """The resolved scenario (a dict) and the table's rows (a structured array)."""
    with h5py.File(path, "r") as f:
        assert dec(f.attrs["kind"]) == "montecarlo", path
        scenario = yaml.safe_load(dec(f.attrs["scenario"]))
        ds = f["montecarlo/samples"]
        rows = ds[()]
        paths = [dec(p) for p in ds.attrs["parameter_paths"]]
    assert paths == ["plant.a1", "plant.a2", "plant.b_tilde"], paths
    return scenario, rows


def nominal_loop(sc):
    p, s = sc["plant"], sc["solver"]
    assert p["type"] == "model35" and sc["metrics"]["settle_on"] == "y", (p["type"], sc["metrics"])
    # PyYAML reads YAML 1.1, where "1e-08" (no dot) is a string: hence float() on every number.
    # The exact solver has no tolerances (it is exact to rounding): SciPy then gets rtol
    # 1e-8 and atol_scale 1e-9, the odeint setting this study once used, which meets
    # its metrics within 1 us against CVODE at rtol 1e-10; a fair, not a tight, demand.
    rtol, atol_scale = (1e-8, 1e-9) if s["type"] == "exact" else (float(s["rtol"]), float(s["atol_scale"]))
    return Loop(float(p["a1"]), float(p["a2"]), float(p["b_tilde"]), float(p["u_bar"]), rtol=rtol,
                atol_scale=atol_scale, t_end=float(sc["duration"]), grid=float(sc["output"]["grid"]),
                band=float(sc["metrics"]["settle_band"]))


def controllers(sc, designs):
    """[(name, run(loop, segments) -> traces, step)] in the scenario's order."""
    (case,) = sc["cases"]
    step = float(case["step"])
    out = []
    for c in sc["controllers"]:
        name = c["name"]
        if c["type"] in ("nsc", "lq"):
            (d,) = [d for d in designs if d["controller"] == name and d["case"] == case["name"]]
            assert d["step"] == step
            assert c.get("timing") == "continuous" and c.get("state_source") == "exact", c
            assert c["type"] == "lq" or c.get("switching") == "latch_inward", c
            out.append((name, lambda loop, segs, method, d=d: nsc_run(d, method, loop, segs), step))
        elif c["type"] == "pid_aw":
            assert c["anti_windup"] == "back_calculation" and c["timing"] == "continuous", c
            g = {k: float(c[k]) for k in ("kp", "ki", "kd", "tf", "tt")}
            out.append((name, lambda loop, segs, method, g=g: pid_run(g, step, method, True, loop, segs), step))
        else:
            raise SystemExit("controller %s: type %s has no SciPy peer here" % (name, c["type"]))
    return case["name"], out


def run_sample(nominal, ctrls, a1, a2, bt, method, limit):
    """The metrics of every controller on one sample's plant."""
    loop = nominal.perturbed(a1, a2, bt)
    res = []
    for name, run, step in ctrls:
        segs = []
        t, y, u, _lvl = run(loop, segs, method)
        ts = settling_time(t, y, step, loop.band)
        res.append(dict(controller=name, unstable=bool(np.max(np.abs(y)) > limit), settled=not math.isnan(ts),
                        settling_time_s=ts, overshoot=overshoot(y, step), iae=iae(t, y, step),
                        peak_abs_u=float(np.max(np.abs(u))), saturated_time_s=saturated_time(segs),
                        switches=switches(segs)))
    return res


def study(nominal, ctrls, params, method, limit):
    return [run_sample(nominal, ctrls, a1, a2, bt, method, limit) for a1, a2, bt in params]


def rel(a, b):
    if a == b:
        return 0.0
    return abs(a - b) / max(abs(b), 1e-300)


def check(results, rows, ctrls):
    """Each row of the study table against the peer's run; returns (bad, max_rel_settling, max_rel per metric)."""
    names = [n for n, _r, _s in ctrls]
    bad, max_ts = 0, 0.0
    other = {k: 0.0 for k in ("overshoot", "iae", "peak_abs_u", "saturated_time_s")}
    sw_diff = 0
    k = 0
    for i, res in enumerate(results):
        for j, mine in enumerate(res):
            row = rows[k]
            k += 1
            assert int(row["sample"]) == i and dec(row["controller"]) == names[j], (i, row)
            status = int(row["status"])
            theirs_settled = bool(row["settled"])
            theirs = float(row["settling_time_s"])
            ok = status == 0 and not mine["unstable"] and mine["settled"] == theirs_settled
            if ok and theirs_settled:
                r = rel(mine["settling_time_s"], theirs)
                ok = r <= 0.01
                max_ts = max(max_ts, r)
            if not ok:
                bad += 1
                print("sample %d %-7s scipy %s %s  pztsim status %d %s %s  DIFFERS" % (
                    i, mine["controller"], "settled" if mine["settled"] else "not settled",
                    "%.4f ms" % (mine["settling_time_s"] * 1e3) if mine["settled"] else "",
                    status, "settled" if theirs_settled else "not settled",
                    "%.4f ms" % (theirs * 1e3) if theirs_settled else ""))
            for m in other:
                other[m] = max(other[m], rel(mine[m], float(row[m])))
            sw_diff += mine["switches"] != int(row["switches"])
    return bad, max_ts, other, sw_diff


def pztsim_cost(pztsim, n, repeat):
    """pztsim's own study of n samples on one thread, as bench/study_throughput.py times
    it: the whole process (start-up, designs, the file), the median of `repeat` runs;
    its CPU time (user + system) beside it."""
    walls, cpus = [], []
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "ref.h5")
        cmd = [pztsim, "montecarlo", SCENARIO, "-n", str(n), "--threads", "1", "-q", "-o", out]
        for _ in range(repeat):
            t0 = time.perf_counter()
            p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL)
            _, status, usage = os.wait4(p.pid, 0)
            walls.append(time.perf_counter() - t0)
            cpus.append(usage.ru_utime + usage.ru_stime)
            if os.waitstatus_to_exitcode(status) != 0:
                raise SystemExit("%s exited %d" % (" ".join(cmd), os.waitstatus_to_exitcode(status)))
            os.remove(out)
    med = statistics.median(walls)
    return {"samples": n, "threads": 1, "median_s": med, "per_sample_s": med / n, "times_s": walls,
            "cpu_per_sample_s": statistics.median(cpus) / n, "cpu_times_s": cpus, "command": " ".join(cmd)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("pztsim")
    ap.add_argument("--method", default="LSODA")
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", help="write the timings (and the check's result) to this file")
    ap.add_argument("--check", action="store_true", help="compare every row with the study table (exit 1 beyond 1 %%)")
    ap.add_argument("--compare", type=int, metavar="N",
                    help="also time pztsim's own study of N samples at --threads 1 (whole process)")
    ap.add_argument("--compare-repeat", type=int, default=3)
    ap.add_argument("--study", help="keep pztsim's study file here (default: a temporary file)")
    a = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        path = a.study or os.path.join(tmp, "study.h5")
        subprocess.run([a.pztsim, "montecarlo", SCENARIO, "-n", str(a.samples), "--seed", str(a.seed),
                        "--threads", "1", "-q", "-o", path], check=True, stdout=subprocess.DEVNULL)
        scenario, rows = read_study(path)
    js = json.loads(subprocess.run([a.pztsim, "design", SCENARIO, "--json"], check=True, capture_output=True,
                                   text=True).stdout)
    nominal = nominal_loop(scenario)
    case, ctrls = controllers(scenario, js["designs"])
    limit = float(scenario["montecarlo"]["position_limit"])
    ncells = len(ctrls)
    assert len(rows) == a.samples * ncells, (len(rows), a.samples)
    params = [(float(r["plant_a1"]), float(r["plant_a2"]), float(r["plant_b_tilde"])) for r in rows[::ncells]]

    times, cpus = [], []
    for _ in range(a.repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        results = study(nominal, ctrls, params, a.method, limit)
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    med = statistics.median(times)
    print("scipy %s: %d samples x %d runs (%s), median %.3f s over %d (min %.3f s): %.2f ms per sample "
          "(CPU %.2f ms)" % (a.method, a.samples, ncells, case, med, a.repeat, min(times), med / a.samples * 1e3,
                             statistics.median(cpus) / a.samples * 1e3))
    ref = None
    if a.compare:
        ref = pztsim_cost(a.pztsim, a.compare, a.compare_repeat)
        print("pztsim --threads 1: %d samples, median %.3f s over %d (whole process): %.3f ms per sample "
              "(CPU %.3f ms); scipy / pztsim = %.1f (CPU %.1f)" % (
                  a.compare, ref["median_s"], a.compare_repeat, ref["per_sample_s"] * 1e3,
                  ref["cpu_per_sample_s"] * 1e3, med / a.samples / ref["per_sample_s"],
                  statistics.median(cpus) / a.samples / ref["cpu_per_sample_s"]))

    bad, max_ts, other, sw_diff = None, None, None, None
    if a.check:
        bad, max_ts, other, sw_diff = check(results, rows, ctrls)
        settled = sum(r["settled"] for res in results for r in res)
        print("check: %d rows (%d settled), %d differ; largest relative settling-time difference %.3g" % (
            len(rows), settled, bad, max_ts))
        print("       largest relative differences (not checked): %s; switches differ in %d rows" % (
            ", ".join("%s %.3g" % kv for kv in other.items()), sw_diff))
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"peer": "scipy-" + a.method, "workload": "paper_robustness", "samples": a.samples,
                       "seed": a.seed, "median_s": med, "per_sample_s": med / a.samples, "times_s": times,
                       "cpu_per_sample_s": statistics.median(cpus) / a.samples, "cpu_times_s": cpus,
                       "repeat": a.repeat, "runs": a.samples * ncells, "checked": a.check,
                       "check_passed": (bad == 0) if a.check else None,
                       "max_rel_settling_diff": max_ts, "max_rel_diff": other,
                       "switches_differ": sw_diff, "scipy_version": scipy.__version__,
                       "pztsim": ref,
                       "ratio": med / a.samples / ref["per_sample_s"] if ref else None,
                       "ratio_cpu": statistics.median(cpus) / a.samples / ref["cpu_per_sample_s"] if ref else None},
                      f, indent=1)
            f.write("\n")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
