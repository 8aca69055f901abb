#!/usr/bin/python3
"""Tunes the anti-windup PID baseline of a scenario by seeded random search.

The objective is the sum over the scenario's cases of the settling time into the
scenario's band, with a run that does not settle counted as the run's duration
plus a penalty. Each candidate is evaluated by `pztsim run` on a copy of the
scenario that holds only the tuned controller (the file is written to a
temporary folder). The search is reproducible: a fixed seed, log-uniform
samples, then a shrinking local search around the best point.

    /usr/bin/python3 tools/tune_pid_aw.py scenarios/examples/paper_table1.yaml \
        --controller pid_aw --samples 300 --refine 200

With --unsaturated the search keeps only gains whose command never reaches the
input bound in any case (saturated_time_s = 0 in every run): the criterion the
paper states for its PID (53), "minimum settling time with non-saturated control
input".

Prints the best gains as YAML lines to paste into the scenario.
"""
import argparse
import csv
import math
import os
import random
import subprocess
import sys
import tempfile

import h5py  # python3-h5py (Debian)
import yaml  # python3-yaml (Debian)


def evaluate(binary, scenario, name, gains, tmp, unsaturated=False):
    sets = []
    for k, v in gains.items():
        sets += ["--set", f"controllers[0].{k}={v!r}"]
    out = os.path.join(tmp, "t.h5")
    r = subprocess.run([binary, "run", scenario, "-q", "-o", out] + sets,
                       capture_output=True, text=True)
    if r.returncode not in (0, 1):
        return math.inf, r.stderr.strip()
    total = 0.0
    if unsaturated:
        with h5py.File(out, "r") as h5:
            if any(row["saturated_time_s"] > 0 for row in h5["summary"][()]):
                return math.inf, "saturates"
    with open(os.path.join(tmp, "t.csv")) as f:
        for row in csv.DictReader(f):
            if row["settling_time_ms"] == "":
                total += 20.0
            else:
                total += float(row["settling_time_ms"])
    return total, ""


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario")
    ap.add_argument("--controller", default="pid_aw")
    ap.add_argument("--binary", default="build/cli/pztsim")
    ap.add_argument("--samples", type=int, default=300)
    ap.add_argument("--refine", type=int, default=200)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--unsaturated", action="store_true",
                    help="reject gains whose command saturates in any case")
    a = ap.parse_args()

    with open(a.scenario) as f:
        doc = yaml.safe_load(f)
    ctrl = [c for c in doc["controllers"] if c["name"] == a.controller]
    if not ctrl:
        sys.exit(f"{a.scenario}: error: no controller named {a.controller}")
    doc["controllers"] = ctrl
    doc.pop("comparison", None)
    ranges = {"kp": (0.1, 5.0), "ki": (100.0, 2e4), "kd": (1e-5, 2e-3), "tf": (5e-6, 2e-4), "tt": (1e-5, 5e-3)}
    rng = random.Random(a.seed)

    def sample(center=None, scale=1.0):
        g = {}
        for k, (lo, hi) in ranges.items():
            if center is None:
                g[k] = math.exp(rng.uniform(math.log(lo), math.log(hi)))
            else:
                g[k] = min(hi, max(lo, center[k] * math.exp(rng.gauss(0.0, 0.3 * scale))))
        return g

    with tempfile.TemporaryDirectory() as tmp:
        scen = os.path.join(tmp, "tune.yaml")
        with open(scen, "w") as f:
            yaml.safe_dump(doc, f)
        best, best_cost = None, math.inf
        for i in range(a.samples):
            g = sample()
            cost, err = evaluate(a.binary, scen, a.controller, g, tmp, a.unsaturated)
            if cost < best_cost:
                best, best_cost = g, cost
                print(f"[{i:4d}] {cost:8.3f} ms  {g}", file=sys.stderr)
        for i in range(a.refine):
            scale = 1.0 - i / max(1, a.refine)
            g = sample(best, scale + 0.05)
            cost, err = evaluate(a.binary, scen, a.controller, g, tmp, a.unsaturated)
            if cost < best_cost:
                best, best_cost = g, cost
                print(f"[r{i:3d}] {cost:8.3f} ms  {g}", file=sys.stderr)
    print(f"# sum of settling times over the cases: {best_cost:.3f} ms")
    for k in ("kp", "ki", "kd", "tf", "tt"):
        unit = {"kp": "", "ki": " 1/s", "kd": " s", "tf": " s", "tt": " s"}[k]
        v = f"{best[k]:.4g}"
        print(f"    {k}: \"{v}{unit}\"" if unit else f"    {k}: {v}")


if __name__ == "__main__":
    main()
