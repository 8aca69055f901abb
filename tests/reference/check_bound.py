#!/usr/bin/python3
"""Acceptance check of `pztsim bound`: no controller settles faster than the bound.

Runs `pztsim bound --json` and `pztsim run` on the scenario into a temporary
directory and, for every run of the file, checks that its settling time (the
metrics group's settling_time_s, NaN when not settled) is not below the case's
time-optimal bound T* less the stated tolerance. Also checks the JSON's shape
(one entry per case with case, step, t_star, tolerance and grid in SI units) and
that every bound converged.

    /usr/bin/python3 tests/reference/check_bound.py PZTSIM SCENARIO [--no-replay] [BOUND_OPTION...]

(BOUND_OPTIONs, such as --tolerance "4 us", go to pztsim bound. --no-replay skips
the replay of the bound's inputs, `pztsim bound -o`, which costs one more LP per
case: for scenarios whose plant and cases another check replays already.)

Exit status 0 when every check holds, 1 when one fails, 2 on a usage or I/O error.
"""
import json
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import acceptance  # noqa: E402
from acceptance import text  # noqa: E402

import h5py  # noqa: E402
import yaml  # noqa: E402

PREFIX = {"p": 1e-12, "n": 1e-9, "u": 1e-6, "µ": 1e-6, "m": 1e-3, "": 1.0, "k": 1e3}


def quantity(v, unit):
    """A scenario quantity in SI: a number, or "VALUE PREFIXUNIT" (e.g. "12.5 um")."""
    if isinstance(v, (int, float)):
        return float(v)
    number, symbol = str(v).split()
    assert symbol.endswith(unit), (v, unit)
    return float(number) * PREFIX[symbol[: -len(unit)]]


def double_integrator_t_star(a, r, delta, t_end):
    """The least settling time of y'' = u, |u| <= a, from rest into r +- delta, kept to
    t_end: enter the band's near edge at the largest speed from which full braking
    stays inside until t_end (2 sqrt(a delta) if the stop comes first, else
    2 delta/tau + a tau/2 for the tau left), reached by full acceleration or
    accelerate-brake; T* is the fixed point over tau = t_end - T (bisection)."""
    d = abs(r) - delta
    if d <= 0:
        return 0.0

    def entry_speed(tau):
        return 2 * math.sqrt(a * delta) if tau >= 2 * math.sqrt(delta / a) else 2 * delta / tau + a * tau / 2

    def reach(vm):
        if math.sqrt(2 * a * d) <= vm:
            return math.sqrt(2 * d / a)
        vp = math.sqrt(a * d + vm * vm / 2)
        return (2 * vp - vm) / a

    lo, hi = 0.0, t_end
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid >= reach(entry_speed(t_end - mid)):
            hi = mid
        else:
            lo = mid
    return hi


def closed_form_bounds(scenario):
    """For a state_space double integrator [[0, 1], [0, 0]], [0, b], [1, 0]: the
    closed-form T* of each case, else None."""
    with open(scenario) as f:
        doc = yaml.safe_load(f)
    p = doc["plant"]
    if p.get("type") != "state_space" or p.get("A") != [[0, 1], [0, 0]] or p.get("C") != [1, 0]:
        return None
    b = float(p["B"][1])
    a = b * quantity(p["u_bar"], "m")
    delta = quantity(doc.get("metrics", {}).get("settle_band", 30e-9), "m")
    t_end = quantity(doc.get("duration", 10e-3), "s")
    out = {}
    for c in doc["cases"]:
        step = quantity(c if not isinstance(c, dict) else c["step"], "m")
        name = c["name"] if isinstance(c, dict) and "name" in c else None
        out[name or step] = double_integrator_t_star(a, step, delta, t_end)
    return out


def body(binary, scenario, tmp, log):
    played = os.path.join(tmp, "bound.h5")
    replay = [] if NO_REPLAY else ["-o", played]
    p = subprocess.run([binary, "bound", scenario, "--json", *replay, *BOUND_OPTIONS],
                       capture_output=True, text=True)
    if p.returncode != 0:
        sys.stderr.write(p.stdout + p.stderr)
        raise OSError(f"pztsim bound exited with {p.returncode}")
    doc = json.loads(p.stdout)
    bounds = {b["case"]: b for b in doc["bounds"]}
    for b in doc["bounds"]:
        log(set(b) >= {"case", "step", "t_star", "tolerance", "grid"} and b["converged"],
            f"bound of {b['case']}: T* = {1e6 * b['t_star']:.2f} us, tolerance {1e6 * b['tolerance']:.2f} us, "
            f"grid {1e6 * b['grid']:.3f} us, converged {b['converged']}")
    log(doc["certified"], f"the bound is the plant's ({doc['basis']})")
    exact = closed_form_bounds(scenario)
    if exact is not None:
        for b in doc["bounds"]:
            t = exact.get(b["case"])
            for key, v in exact.items():
                if t is None and not isinstance(key, str) and abs(key - b["step"]) <= 1e-9 * abs(key):
                    t = v
            if t is None:
                raise acceptance.CheckError(f"case {b['case']} is not in the scenario's cases")
            log(abs(b["t_star"] - t) <= b["tolerance"],
                f"{b['case']}: T* = {1e6 * b['t_star']:.3f} us against the double integrator's closed form "
                f"{1e6 * t:.3f} us (tolerance {1e6 * b['tolerance']:.2f} us)")
    # The LP's input played back by CVODE through the plant (pztsim bound -o): its
    # settling time, measured on the output grid as for any run, is T* within the
    # tolerance plus one output grid step (the LP checks the band at its own samples).
    grid = None
    with (h5py.File(played, "r") if not NO_REPLAY else _Empty()) as f:
        for name, g in f["runs"].items():
            b = bounds[text(g.attrs["case"])]
            t = g["t"][:]
            grid = float(max(t[1:] - t[:-1]))
            ts = float(g["metrics"].attrs["settling_time_s"])
            # Agreement is asserted at the default 1 us tolerance only: on a coarser
            # grid the LP's band is kept at its samples, and between them a plant
            # with fast modes (plant (1): 32 us lags) leaves it by up to h^2/8 max|y''|
            # (0.26 nm at a 2.44 us grid), which moves the replay's entry later.
            # The bound itself (t_s >= T* - tolerance) holds either way.
            agree = abs(ts - b["t_star"]) <= b["tolerance"] + grid
            log(text(g.attrs["controller_type"]) == "time_optimal"
                and ts >= b["t_star"] - b["tolerance"] and (agree or "--tolerance" in BOUND_OPTIONS),
                f"{name}: played back, t_s = {1e6 * ts:.2f} us against T* = {1e6 * b['t_star']:.2f} us "
                f"(tolerance {1e6 * b['tolerance']:.2f} us + output grid {1e6 * grid:.2f} us)")
    out = os.path.join(tmp, "run.h5")
    acceptance.run_pztsim(binary, ["run", scenario], out, ok_codes=(0, 1))
    with h5py.File(out, "r") as f:
        for name, g in f["runs"].items():
            case = text(g.attrs["case"])
            if case not in bounds:
                continue
            ts = float(g["metrics"].attrs["settling_time_s"])
            b = bounds[case]
            if math.isnan(ts):
                log(True, f"{name}: not settled (no settling time to compare)", quiet=True)
                continue
            log(ts >= b["t_star"] - b["tolerance"],
                f"{name}: t_s = {1e6 * ts:.2f} us >= T* - tol = {1e6 * (b['t_star'] - b['tolerance']):.2f} us "
                f"(ratio {ts / b['t_star']:.2f})")


class _Empty:
    """Stands for the replay file when there is none: no runs."""

    def __enter__(self):
        return {"runs": {}}

    def __exit__(self, *exc):
        return False


NO_REPLAY = "--no-replay" in sys.argv[3:]
BOUND_OPTIONS = [a for a in sys.argv[3:] if a != "--no-replay"]

if __name__ == "__main__":
    sys.exit(acceptance.main(sys.argv[:3], body, "pztsim_bound_"))
