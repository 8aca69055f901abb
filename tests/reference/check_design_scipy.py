#!/usr/bin/python3
"""Checks `pztsim design --json` against an independent solution.

For every design in the JSON the script rebuilds the problem from the scenario's
design model (A, B~ from a1, a2, b_tilde, or A, B, C as written), takes the step's
steady state from [A B~; C 0] [x_r; u_r] = [0; y_r] with NumPy, solves the Riccati equation (21) with
SciPy's solve_continuous_are (a different algorithm and implementation from
SLICOT's SB02MD used by pztsim), recomputes K (23), K_physical = u_s_bar K and
mu (24), and finds the least rho with x0' P_rho x0 = mu_rho^2 with brentq.
Everything must agree to 1e-6 relative (P entrywise relative to sqrt(P_ii P_jj));
pztsim's unrounded root rho_star must agree with brentq's to 1e-9 (rho_N itself is
rounded up by the design's rho_margin).

    /usr/bin/python3 tests/reference/check_design_scipy.py PZTSIM SCENARIO

Exit status 0 when every check holds, 1 otherwise; prints one line per design.
"""
import json
import subprocess
import sys

import numpy as np
import yaml
from scipy.linalg import solve_continuous_are
from scipy.optimize import brentq

TOL = 1e-6


def quantity(v):
    """Scenario numbers are SI or 'VALUE UNIT'; only the units used here."""
    if isinstance(v, (int, float)):
        return float(v)
    num, _, unit = str(v).partition(" ")
    return float(num)


def level(A, Bt, us, Q, r, rho):
    k0 = rho / (2 + rho)
    k1 = (2 + rho) / (2 * (1 + rho))
    B = Bt * us
    R = np.array([[r / (1 - k0 ** 2)]])
    P = solve_continuous_are(A, B, Q, R)
    K = -(1 / k1) * (1 / r) * (B.T @ P)
    mu = r / ((1 - k0) * np.sqrt((B.T @ P @ B).item()))
    return P, K.ravel(), mu


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


def main():
    binary, scenario = sys.argv[1], sys.argv[2]
    out = subprocess.run([binary, "design", scenario, "--json"], capture_output=True, text=True)
    if out.returncode != 0:
        print(out.stderr)
        return 1
    designs = json.loads(out.stdout)["designs"]
    with open(scenario) as f:
        doc = yaml.safe_load(f)
    failures = 0
    for d in designs:
        ctrl = next(c for c in doc["controllers"] if c["name"] == d["controller"])
        dm = ctrl.get("design_model", {})
        if "A" in dm:
            A = np.array(dm["A"], dtype=float)
            Bt = np.array(dm["B"], dtype=float).reshape(-1, 1)
            C = np.array(dm["C"], dtype=float).reshape(1, -1)
        else:
            a1 = quantity(dm.get("a1", -1.1109e6))
            a2 = quantity(dm.get("a2", -1.9227e3))
            bt = quantity(dm.get("b_tilde", 1.1409e6))
            A = np.array([[0.0, 1.0], [a1, a2]])
            Bt = np.array([[0.0], [bt]])
            C = np.array([[1.0, 0.0]])
        # The steady state of the step, [A B; C 0] [x_r; u_r] = [0; y_r] (for a
        # Hurwitz A this is H = -(C A^-1 B)^-1 of (4); it also holds for integrating A).
        n = A.shape[0]
        M = np.block([[A, Bt], [C, np.zeros((1, 1))]])
        z = np.linalg.solve(M, np.r_[np.zeros(n), 1.0])
        H = z[n]
        yr = d["step"]
        us = d["u_bar"] - abs(H * yr)
        Q = np.array(d["Q"])
        r = d["r"]
        x0 = -(z[:n] * yr)
        worst = max(rel(d["H"], H), rel(d["u_s_bar"], us))
        for lv in d["levels"]:
            P, K, mu = level(A, Bt, us, Q, r, lv["rho"])
            Pj = np.array(lv["P"])
            scale = np.sqrt(np.outer(np.diag(P), np.diag(P)))
            worst = max(worst, np.max(np.abs(Pj - P) / scale))
            Kp = np.array(lv["K_physical"])
            worst = max(worst, np.max(np.abs(Kp - us * K) / np.abs(us * K)))
            worst = max(worst, rel(lv["mu"], mu))
        rho_note = ""
        if len(d["levels"]) > 1:
            f = lambda rho: x0 @ level(A, Bt, us, Q, r, rho)[0] @ x0 / level(A, Bt, us, Q, r, rho)[2] ** 2 - 1
            hi = 1.0
            while f(hi) > 0:
                hi *= 2
            rho_star = brentq(f, 0.0, hi, xtol=1e-14, rtol=1e-14)
            rho_n = d["levels"][-1]["rho"]
            e = rel(rho_n, rho_star)
            e_star = rel(d["rho_star"], rho_star)
            rho_note = f", rho_N {rho_n:.9g} vs root {rho_star:.9g} ({e:.1e}; unrounded {e_star:.1e})"
            worst = max(worst, e)
            if e_star > 1e-9:
                worst = max(worst, 1.0)
        ok = worst <= TOL
        failures += not ok
        print(f"{'ok  ' if ok else 'FAIL'} {d['controller']} {d['case']}: {len(d['levels'])} level(s), "
              f"worst relative difference {worst:.2e}{rho_note}")
    if not designs:
        print("no designs")
        return 1
    print(f"{len(designs) - failures} passed, {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
