#!/usr/bin/python3
"""The paper's Table 1 (scenarios/examples/paper_table1.yaml) written as a SciPy user
would write it: model (35) in positive-gain form with the input saturated at ±ū, the
NSC and the LQ gain of `pztsim design --json` (the same controllers), the printed
PID (53) and the anti-windup PID, simulated with scipy.integrate.solve_ivp from
event to event: the NSC's guards (entry into an inner ellipsoid X_j), the corners
of its unit saturation (K_i x_e = ±1) and the corners of σ_p (u = ±ū) for the PIDs
are events that end a segment, after which the mode is switched and the solve
restarts. rtol 1e-10 and atol 1e-9 × typical magnitude (the scenario's CVODE setting
before it took the exact solver, which is exact to rounding and has no tolerance),
the same output grid (10 µs), the traces saved with h5py.

    /usr/bin/python3 bench/peers/scipy_paper_table1.py PZTSIM [--method LSODA|RK45]
        [--repeat 5] [--out FILE.h5] [--check PZTSIM_RUN.h5] [--json FILE]

Prints the in-process wall time of the whole table (imports and the design call
excluded) as the median of --repeat runs, and, with --check, each settling time
against pztsim's (the file of `pztsim run`), failing (exit 1) beyond 1 %. --json
writes {peer, workload, median_s, times_s, repeat, runs, checked, check_passed,
max_rel_settling_diff (over the runs that settled; null unless every run agreed),
scipy_version}. The loop itself (plant, tolerances, controllers, metrics) is in
scipy_loop.py, shared with scipy_paper_robustness.py.
"""
import argparse
import json
import math
import statistics
import subprocess
import sys
import time

import h5py
import scipy

from scipy_loop import PID53, PIDAW, nsc_run, pid_run, settling_time

SCENARIO = "scenarios/examples/paper_table1.yaml"


def table(designs, method):
    runs = []
    for d in designs:
        name = d["controller"]
        if name in ("nsc", "lq"):
            tr = nsc_run(d, method)
        else:
            continue
        runs.append((name, d["case"], d["step"], tr))
    steps = sorted({d["step"]: d["case"] for d in designs}.items())
    for step, case in steps:
        runs.append(("pid53", case, step, pid_run(PID53, step, method, False)))
        runs.append(("pid_aw", case, step, pid_run(PIDAW, step, method, True)))
    return runs


def save(runs, path):
    with h5py.File(path, "w") as f:
        for i, (c, case, step, (t, y, u, lvl)) in enumerate(runs):
            g = f.create_group("runs/%03d_%s_%s" % (i, c, case))
            g.attrs["controller"], g.attrs["case"], g.attrs["step_m"] = c, case, step
            for n, v in (("t", t), ("y", y), ("u", u), ("mode", lvl)):
                g.create_dataset(n, data=v)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("pztsim")
    ap.add_argument("--method", default="LSODA")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", default="results/peer_scipy_paper_table1.h5")
    ap.add_argument("--check")
    ap.add_argument("--json", help="write the timings (and the check's result) to this file")
    a = ap.parse_args()
    js = json.loads(subprocess.run([a.pztsim, "design", SCENARIO, "--json"], check=True, capture_output=True,
                                   text=True).stdout)
    designs = js["designs"]
    times = []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        runs = table(designs, a.method)
        save(runs, a.out)
        times.append(time.perf_counter() - t0)
    print("scipy %s: %d runs, median %.3f s over %d (min %.3f s)" % (a.method, len(runs), statistics.median(times),
                                                                 a.repeat, min(times)))
    bad, max_rel = 0, None
    if a.check:
        ref = {}
        with h5py.File(a.check, "r") as f:
            for g in f["runs"].values():
                dec = lambda v: v.decode() if isinstance(v, bytes) else v
                ref[(dec(g.attrs["controller"]), dec(g.attrs["case"]))] = (
                    g["metrics"].attrs["settling_time_s"] if g["metrics"].attrs["settled"] else math.nan)
        max_rel = 0.0
        for c, case, step, (t, y, u, lvl) in runs:
            mine = settling_time(t, y, step)
            theirs = ref.get((c, case), math.nan)
            same = (math.isnan(mine) and math.isnan(theirs)) or abs(mine - theirs) <= 0.01 * abs(theirs)
            if same and not math.isnan(mine):
                max_rel = max(max_rel, abs(mine - theirs) / abs(theirs))
            bad += not same
            print("%-7s %-13s scipy %8s  pztsim %8s  %s" % (c, case, "-" if math.isnan(mine) else "%.4f" % (mine * 1e3),
                                                        "-" if math.isnan(theirs) else "%.4f" % (theirs * 1e3),
                                                        "ok" if same else "DIFFERS"))
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"peer": "scipy-" + a.method, "workload": "paper_table1", "median_s": statistics.median(times),
                       "times_s": times, "repeat": a.repeat, "runs": len(runs), "checked": bool(a.check),
                       "check_passed": (bad == 0) if a.check else None,
                       "max_rel_settling_diff": max_rel if bad == 0 else None,
                       "scipy_version": scipy.__version__}, f, indent=1)
            f.write("\n")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
