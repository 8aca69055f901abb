#!/usr/bin/python3
"""The paper's Table 1 (scenarios/examples/paper_table1.yaml) written as a SciPy user
would write it: model (35) in positive-gain form with the input saturated at ±ū, the
NSC and the LQ gain of `pztsim design --json` (the same controllers), the printed
PID (53) and the anti-windup PID, simulated with scipy.integrate.solve_ivp from
event to event: the NSC's guards (entry into an inner ellipsoid X_j), the corners
of its unit saturation (K_i x_e = ±1) and the corners of σ_p (u = ±ū) for the PIDs
are events that end a segment, after which the mode is switched and the solve
restarts. The same rtol and absolute tolerances as the scenario (CVODE rtol 1e-10,
atol 1e-9 × typical magnitude), the same output grid (10 µs), the traces saved with
h5py.

    /usr/bin/python3 bench/peers/scipy_paper_table1.py PZTSIM [--method LSODA|RK45]
        [--repeat 5] [--out FILE.h5] [--check PZTSIM_RUN.h5]

Prints the in-process wall time of the whole table (imports and the design call
excluded) as the median of --repeat runs, and, with --check, each settling time
against pztsim's (the file of `pztsim run`), failing (exit 1) beyond 1 %.
"""
import argparse
import json
import math
import statistics
import subprocess
import sys
import time

import h5py
import numpy as np
from scipy.integrate import solve_ivp

SCENARIO = "scenarios/examples/paper_table1.yaml"
A1, A2, BT, UBAR = -1.1109e6, -1.9227e3, 1.1409e6, 12.5e-6
T_END, GRID, BAND = 10e-3, 10e-6, 30e-9
RTOL = 1e-10
ATOL_X = 1e-9 * np.array([1e-6, 1e-2])  # typical magnitudes: 1 µm, 1 cm/s (as the scenario's 1 fm, 10 pm/s)
PID53 = dict(kp=0.42, ki=17.5, kd=7e-5, tf=6.36e-5)
PIDAW = dict(kp=0.5184, ki=483.4, kd=1.091e-5, tf=5.011e-5, tt=2.722e-3)


def sat(v, lim):
    return max(-lim, min(lim, v))


def plant_rhs(x, u):
    """Model (35), positive gain: ẍ = a1 x + a2 ẋ + b̃ σ_p(u) (σ_p by the caller's mode)."""
    return [x[1], A1 * x[0] + A2 * x[1] + BT * u]


# ------------------------------------------------------------------ the NSC and LQ


def nsc_run(design, method):
    """Piecewise: mode (level i, unit-saturation region s in {-1, 0, +1})."""
    r = design["step"]
    H = design["H"]
    us = design["u_s_bar"]
    levels = design["levels"]
    P = [np.array(l["P"]) for l in levels]
    K = [np.array(l["K"]) for l in levels]
    mu2 = [l["mu"] ** 2 for l in levels]
    xr = np.array([r, 0.0])  # model (35): x_r = [y_r, 0]
    level = design["initial_level"]

    def region(v):
        return 1 if v >= 1 else (-1 if v <= -1 else 0)

    def command(xe, lvl, s):
        v = float(K[lvl] @ xe)
        return us * (s if s != 0 else v) + H * r

    t, x = 0.0, np.zeros(2)
    s = region(float(K[level] @ (x - xr)))
    ts, ys, us_out, levels_out = [], [], [], []
    grid = np.arange(0.0, T_END + GRID / 2, GRID)
    while t < T_END * (1 - 1e-12):
        lvl, mode = level, s

        def rhs(_t, z):
            return plant_rhs(z, command(z - xr, lvl, mode))

        events = []
        # Entry into an inner set X_j, j < level: g_j = xe' P_j xe − μ_j² falls through 0.
        for j in range(lvl):
            def g(_t, z, j=j):
                e = z - xr
                return float(e @ P[j] @ e) - mu2[j]
            g.terminal, g.direction = True, -1
            events.append(g)
        # The corners of the unit saturation of the active gain, offset by DELTA into
        # the region the segment leaves, so that a segment that starts on a corner
        # does not start on its own event.
        ncorner = len(events)
        for edge, direction in corner_events(mode):
            def c(_t, z, edge=edge):
                return float(K[lvl] @ (z - xr)) - edge
            c.terminal, c.direction = True, direction
            events.append(c)
        t_eval = grid[(grid >= t) & (grid <= T_END)]
        sol = solve_ivp(rhs, (t, T_END), x, method=method, rtol=RTOL, atol=ATOL_X, events=events,
                        t_eval=t_eval, dense_output=False)
        if sol.status < 0:
            raise RuntimeError(sol.message)
        for k in range(len(sol.t)):
            ts.append(sol.t[k])
            ys.append(sol.y[0, k])
            us_out.append(sat(command(sol.y[:, k] - xr, lvl, mode), UBAR))
            levels_out.append(lvl)
        if sol.status == 0:
            break
        # The first event: its time and state; then the new mode.
        te, ze, which = None, None, -1
        for k, tev in enumerate(sol.t_events):
            if len(tev) and (te is None or tev[0] < te):
                te, ze, which = tev[0], sol.y_events[k][0], k
        t, x = te, np.array(ze)
        e = x - xr
        if which < ncorner:  # entry into an inner set: latch inward to the innermost that holds x
            level = which
            for j in range(which):
                if float(e @ P[j] @ e) <= mu2[j]:
                    level = j
                    break
            s = region(float(K[level] @ e))
        else:  # a corner: into or out of the saturation
            s = (1 if float(K[lvl] @ e) > 0 else -1) if mode == 0 else 0
    return np.array(ts), np.array(ys), np.array(us_out), np.array(levels_out)


DELTA = 1e-9


def corner_events(region):
    """(threshold, direction) of the corners that end a segment in `region` of a
    saturation of unit width: from the linear region out through ±(1 + δ); from a
    limit back in through ±(1 − δ)."""
    if region == 0:
        return [(1 + DELTA, 1), (-1 - DELTA, -1)]
    return [(region * (1 - DELTA), -region)]


# ------------------------------------------------------------------ the PIDs


def pid_run(g, r, method, aw):
    """States [x, ẋ, I, w]; mode s: σ_p region of the unsaturated command."""
    kp, ki, kd, tf = g["kp"], g["ki"], g["kd"], g["tf"]
    tt = g.get("tt")

    def cmd(z):
        e = r - z[0]
        return kp * e + ki * z[2] + (kd / tf) * (e - z[3])

    def rhs_for(s):
        def rhs(_t, z):
            u = cmd(z)
            us = UBAR * s if s != 0 else u
            e = r - z[0]
            di = e + ((us - u) / (ki * tt) if aw else 0.0)
            return [z[1], A1 * z[0] + A2 * z[1] + BT * us, di, (e - z[3]) / tf]
        return rhs

    def region(u):
        return 1 if u >= UBAR else (-1 if u <= -UBAR else 0)

    z = np.zeros(4)
    t = 0.0
    s = region(cmd(z))
    grid = np.arange(0.0, T_END + GRID / 2, GRID)
    ts, ys, uo = [], [], []
    atol = np.concatenate([ATOL_X, [1e-9 * 1e-9, 1e-9 * 1e-6]])
    while t < T_END * (1 - 1e-12):
        mode = s
        events = []
        for edge, direction in corner_events(mode):
            def c(_t, zz, edge=edge):
                return cmd(zz) / UBAR - edge
            c.terminal, c.direction = True, direction
            events.append(c)
        t_eval = grid[(grid >= t) & (grid <= T_END)]
        sol = solve_ivp(rhs_for(mode), (t, T_END), z, method=method, rtol=RTOL, atol=atol, events=events,
                        t_eval=t_eval)
        if sol.status < 0:
            raise RuntimeError(sol.message)
        for k in range(len(sol.t)):
            ts.append(sol.t[k])
            ys.append(sol.y[0, k])
            u = cmd(sol.y[:, k])
            uo.append(UBAR * mode if mode != 0 else u)
        if sol.status == 0:
            break
        te, ze = None, None
        for k, tev in enumerate(sol.t_events):
            if len(tev) and (te is None or tev[0] < te):
                te, ze = tev[0], sol.y_events[k][0]
        t, z = te, np.array(ze)
        s = (1 if cmd(z) > 0 else -1) if mode == 0 else 0
    return np.array(ts), np.array(ys), np.array(uo), np.zeros(len(ts), dtype=int)


# ------------------------------------------------------------------ metrics and the table


def settling_time(t, y, r):
    """The last time |y − r| leaves the band, by linear interpolation; NaN if it ends outside."""
    e = np.abs(y - r) - BAND
    if e[-1] > 0:
        return math.nan
    out = np.nonzero(e > 0)[0]
    if len(out) == 0:
        return 0.0
    k = out[-1]
    return t[k] + (t[k + 1] - t[k]) * e[k] / (e[k] - e[k + 1])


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
    if not a.check:
        return 0
    ref = {}
    with h5py.File(a.check, "r") as f:
        for g in f["runs"].values():
            dec = lambda v: v.decode() if isinstance(v, bytes) else v
            ref[(dec(g.attrs["controller"]), dec(g.attrs["case"]))] = (
                g["metrics"].attrs["settling_time_s"] if g["metrics"].attrs["settled"] else math.nan)
    bad = 0
    for c, case, step, (t, y, u, lvl) in runs:
        mine = settling_time(t, y, step)
        theirs = ref.get((c, case), math.nan)
        same = (math.isnan(mine) and math.isnan(theirs)) or abs(mine - theirs) <= 0.01 * abs(theirs)
        bad += not same
        print("%-7s %-13s scipy %8s  pztsim %8s  %s" % (c, case, "-" if math.isnan(mine) else "%.4f" % (mine * 1e3),
                                                    "-" if math.isnan(theirs) else "%.4f" % (theirs * 1e3),
                                                    "ok" if same else "DIFFERS"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
