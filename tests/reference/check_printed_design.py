#!/usr/bin/python3
"""Checks that the paper's printed design of Section 3.5 is reproduced.

The paper prints, for y_r = 500 nm, omega = 2 pi 280, zeta = 0.785 and its own
choice rho_1 = 13 (in micrometre units):
    q1 = 9.9364,  mu0 = 0.0345,  mu1 = 0.205,
    P0 = [7.6286e-3 2.3457e-6; 2.3457e-6 1.0076e-9],
    P1 = [9.3673e-3 3.3405e-6; 3.3405e-6 1.6059e-9].
At 280 Hz condition (40) fails (q2 < 0), so the design needs `checks: warn`; the
input bound is that of paper_table1_printed_bound.yaml (docs/reproduction.md,
section 2). The script runs

    pztsim design paper_table1_printed_bound.yaml --json
        --set controllers[0].omega="280 Hz" --set controllers[0].checks=warn
        --set controllers[0].rho_n=13 --set cases=["500 nm"]

converts P (SI, 1/m^2 ...) and q1 to micrometres (x'Px is dimensionless, so
P_um = P_SI * 1e-12 entrywise for [m, m/s] states) and requires every printed
number within 2 % (relative), and the (40) check reported as a warning.

    /usr/bin/python3 tests/reference/check_printed_design.py PZTSIM SCENARIO
Exit status 0 when every check holds, 1 otherwise.
"""
import json
import subprocess
import sys

TOL = 0.02
PRINTED = {
    "q1": 9.9364,
    "mu0": 0.0345,
    "mu1": 0.205,
    "P0": [[7.6286e-3, 2.3457e-6], [2.3457e-6, 1.0076e-9]],
    "P1": [[9.3673e-3, 3.3405e-6], [3.3405e-6, 1.6059e-9]],
}
UM2 = 1e-12  # (1/m^2 -> 1/um^2)


def main():
    binary, scenario = sys.argv[1], sys.argv[2]
    args = [binary, "design", scenario, "--json", "--set", "controllers[0].omega=280 Hz",
            "--set", "controllers[0].checks=warn", "--set", "controllers[0].rho_n=13",
            "--set", 'cases=["500 nm"]']
    out = subprocess.run(args, capture_output=True, text=True)
    if out.returncode != 0:
        print(out.stderr)
        return 1
    d = next(x for x in json.loads(out.stdout)["designs"] if x["controller_type"] == "nsc")
    got = {
        "q1": d["Q"][0][0] * UM2,
        "mu0": d["levels"][0]["mu"],
        "mu1": d["levels"][1]["mu"],
        "P0": [[v * UM2 for v in row] for row in d["levels"][0]["P"]],
        "P1": [[v * UM2 for v in row] for row in d["levels"][1]["P"]],
    }
    failures = 0

    def check(name, g, p):
        nonlocal failures
        e = abs(g - p) / abs(p)
        ok = e <= TOL
        failures += not ok
        print(f"{'ok  ' if ok else 'FAIL'} {name}: pztsim {g:.5g}, printed {p:.5g}, error {100 * e:.2f} %")

    for key in ("q1", "mu0", "mu1"):
        check(key, got[key], PRINTED[key])
    for key in ("P0", "P1"):
        for i in range(2):
            for j in range(i, 2):
                check(f"{key}[{i}][{j}]", got[key][i][j], PRINTED[key][i][j])
    ok = len(d["levels"]) == 2 and d["levels"][1]["rho"] == 13
    failures += not ok
    print(f"{'ok  ' if ok else 'FAIL'} two levels, rho = {[lv['rho'] for lv in d['levels']]}")
    w = d["checks"]["eq40_zeta"]
    ok = (not w["passed"]) and w["label"] == "warn"
    failures += not ok
    print(f"{'ok  ' if ok else 'FAIL'} (40) reported as a warning: {w['label']}: {w['detail']}")
    print(f"{'FAILED' if failures else 'passed'}: {failures} check(s) failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
