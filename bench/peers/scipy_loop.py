"""The loop of the paper (Zheng & Fu 2011, model (35)) as a SciPy user writes it, shared
by the peers of bench/peers/: model (35) in positive-gain form with the input
saturated at ±ū, the NSC and the LQ gain of `pztsim design --json`, the PID (53) and
the anti-windup PID, each simulated with scipy.integrate.solve_ivp from event to
event. The NSC's guards (entry into an inner ellipsoid X_j), the corners of its unit
saturation (K_i x_e = ±1) and the corners of σ_p (u = ±ū) for the PIDs are terminal
events that end a segment, after which the mode is switched and the solve restarts.

`Loop` holds what a run depends on besides its controller: the plant (a1, a2, b̃, ū),
the tolerances (rtol, and atol = atol_scale × each state's typical magnitude, as
pztsim's solver.atol_scale), the run's length, the output grid and the settling band.
`Loop()` is the nominal model (35) of paper_table1.yaml with its CVODE tolerances.
"""
import math

import numpy as np
from scipy.integrate import solve_ivp

# Model (35) as printed (scenarios/examples/paper_table1.yaml, paper_robustness.yaml).
A1, A2, BT, UBAR = -1.1109e6, -1.9227e3, 1.1409e6, 12.5e-6
T_END, GRID, BAND = 10e-3, 10e-6, 30e-9
RTOL, ATOL_SCALE = 1e-10, 1e-9
# Typical magnitudes of the states, which atol_scale multiplies: position 1 µm,
# velocity 1 cm/s (the scenario's 1 fm and 10 pm/s at atol_scale 1e-9); the PIDs'
# integral 1 nm·s and derivative filter state 1 µm.
TYPICAL_X = np.array([1e-6, 1e-2])
TYPICAL_PID = np.array([1e-9, 1e-6])
PID53 = dict(kp=0.42, ki=17.5, kd=7e-5, tf=6.36e-5)
PIDAW = dict(kp=0.5184, ki=483.4, kd=1.091e-5, tf=5.011e-5, tt=2.722e-3)
DELTA = 1e-9


class Loop:
    """The plant, the tolerances, the run's length, grid and band of one run."""

    def __init__(self, a1=A1, a2=A2, bt=BT, ubar=UBAR, rtol=RTOL, atol_scale=ATOL_SCALE, t_end=T_END, grid=GRID,
                 band=BAND):
        self.a1, self.a2, self.bt, self.ubar = a1, a2, bt, ubar
        self.rtol, self.atol_scale = rtol, atol_scale
        self.t_end, self.grid_step, self.band = t_end, grid, band
        self.atol_x = atol_scale * TYPICAL_X
        self.atol_pid = np.concatenate([self.atol_x, atol_scale * TYPICAL_PID])
        self.grid = np.arange(0.0, t_end + grid / 2, grid)

    def perturbed(self, a1, a2, bt):
        """The same loop on another plant (a Monte Carlo sample)."""
        return Loop(a1, a2, bt, self.ubar, self.rtol, self.atol_scale, self.t_end, self.grid_step, self.band)


NOMINAL = Loop()


def sat(v, lim):
    return max(-lim, min(lim, v))


def corner_events(region):
    """(threshold, direction) of the corners that end a segment in `region` of a
    saturation of unit width: from the linear region out through ±(1 + δ); from a
    limit back in through ±(1 − δ)."""
    if region == 0:
        return [(1 + DELTA, 1), (-1 - DELTA, -1)]
    return [(region * (1 - DELTA), -region)]


# ------------------------------------------------------------------ the NSC and LQ


def nsc_run(design, method, loop=NOMINAL, segments=None):
    """Piecewise: mode (level i, unit-saturation region s in {-1, 0, +1}). Returns the
    traces (t, y, u, level) on the output grid; with `segments` (a list), appends
    (t_start, t_end, level, s) for every segment between events."""
    a1, a2, bt, ubar, t_end = loop.a1, loop.a2, loop.bt, loop.ubar, loop.t_end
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
    grid = loop.grid
    while t < t_end * (1 - 1e-12):
        lvl, mode = level, s

        def rhs(_t, z):
            # Model (35), positive gain: ẍ = a1 x + a2 ẋ + b̃ σ_p(u) (σ_p by the mode).
            return [z[1], a1 * z[0] + a2 * z[1] + bt * command(z - xr, lvl, mode)]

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
        t_eval = grid[(grid >= t) & (grid <= t_end)]
        sol = solve_ivp(rhs, (t, t_end), x, method=method, rtol=loop.rtol, atol=loop.atol_x, events=events,
                        t_eval=t_eval, dense_output=False)
        if sol.status < 0:
            raise RuntimeError(sol.message)
        for k in range(len(sol.t)):
            ts.append(sol.t[k])
            ys.append(sol.y[0, k])
            us_out.append(sat(command(sol.y[:, k] - xr, lvl, mode), ubar))
            levels_out.append(lvl)
        if sol.status == 0:
            if segments is not None:
                segments.append((t, t_end, lvl, mode))
            break
        # The first event: its time and state; then the new mode.
        te, ze, which = None, None, -1
        for k, tev in enumerate(sol.t_events):
            if len(tev) and (te is None or tev[0] < te):
                te, ze, which = tev[0], sol.y_events[k][0], k
        if segments is not None:
            segments.append((t, te, lvl, mode))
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


# ------------------------------------------------------------------ the PIDs


def pid_run(g, r, method, aw, loop=NOMINAL, segments=None):
    """States [x, ẋ, I, w]; mode s: σ_p region of the unsaturated command. Returns the
    traces (t, y, u, 0) on the output grid; with `segments`, appends (t_start, t_end,
    0, s) for every segment between events."""
    a1, a2, bt, ubar, t_end = loop.a1, loop.a2, loop.bt, loop.ubar, loop.t_end
    kp, ki, kd, tf = g["kp"], g["ki"], g["kd"], g["tf"]
    tt = g.get("tt")

    def cmd(z):
        e = r - z[0]
        return kp * e + ki * z[2] + (kd / tf) * (e - z[3])

    def rhs_for(s):
        def rhs(_t, z):
            u = cmd(z)
            us = ubar * s if s != 0 else u
            e = r - z[0]
            di = e + ((us - u) / (ki * tt) if aw else 0.0)
            return [z[1], a1 * z[0] + a2 * z[1] + bt * us, di, (e - z[3]) / tf]
        return rhs

    def region(u):
        return 1 if u >= ubar else (-1 if u <= -ubar else 0)

    z = np.zeros(4)
    t = 0.0
    s = region(cmd(z))
    grid = loop.grid
    ts, ys, uo = [], [], []
    atol = loop.atol_pid
    while t < t_end * (1 - 1e-12):
        mode = s
        events = []
        for edge, direction in corner_events(mode):
            def c(_t, zz, edge=edge):
                return cmd(zz) / ubar - edge
            c.terminal, c.direction = True, direction
            events.append(c)
        t_eval = grid[(grid >= t) & (grid <= t_end)]
        sol = solve_ivp(rhs_for(mode), (t, t_end), z, method=method, rtol=loop.rtol, atol=atol, events=events,
                        t_eval=t_eval)
        if sol.status < 0:
            raise RuntimeError(sol.message)
        for k in range(len(sol.t)):
            ts.append(sol.t[k])
            ys.append(sol.y[0, k])
            u = cmd(sol.y[:, k])
            uo.append(ubar * mode if mode != 0 else u)
        if sol.status == 0:
            if segments is not None:
                segments.append((t, t_end, 0, mode))
            break
        te, ze = None, None
        for k, tev in enumerate(sol.t_events):
            if len(tev) and (te is None or tev[0] < te):
                te, ze = tev[0], sol.y_events[k][0]
        if segments is not None:
            segments.append((t, te, 0, mode))
        t, z = te, np.array(ze)
        s = (1 if cmd(z) > 0 else -1) if mode == 0 else 0
    return np.array(ts), np.array(ys), np.array(uo), np.zeros(len(ts), dtype=int)


# ------------------------------------------------------------------ metrics (docs/hdf5-format.md, "Metric definitions")


def settling_time(t, y, r, band=BAND):
    """The last time |y − r| leaves the band, by linear interpolation; NaN if it ends outside."""
    e = np.abs(y - r) - band
    if e[-1] > 0:
        return math.nan
    out = np.nonzero(e > 0)[0]
    if len(out) == 0:
        return 0.0
    k = out[-1]
    return t[k] + (t[k + 1] - t[k]) * e[k] / (e[k] - e[k + 1])


def overshoot(y, r):
    """max(0, max_k (y_k − r) sgn(r) / |r|); 0 for r = 0."""
    if r == 0:
        return 0.0
    return max(0.0, float(np.max((y - r) * math.copysign(1.0, r))) / abs(r))


def iae(t, y, r):
    """∫|y − r| dt by trapezoids, each interval split at the zero crossing of e when e
    changes sign (exact for piecewise-linear e)."""
    e = y - r
    e0, e1, dt = e[:-1], e[1:], np.diff(t)
    same = e0 * e1 >= 0
    a0, a1 = np.abs(e0), np.abs(e1)
    whole = 0.5 * (a0 + a1) * dt
    with np.errstate(invalid="ignore", divide="ignore"):
        split = 0.5 * (a0 * a0 + a1 * a1) / (a0 + a1) * dt
    return float(np.sum(np.where(same, whole, split)))


def saturated_time(segments):
    """Time spent in a saturated region s ≠ 0 (the unit saturation of the NSC and LQ,
    σ_p for the PIDs), from the segments between events: exact."""
    return sum(t1 - t0 for t0, t1, _lvl, s in segments if s != 0)


def switches(segments):
    """The number of level changes between consecutive segments."""
    return sum(1 for a, b in zip(segments, segments[1:]) if a[2] != b[2])
