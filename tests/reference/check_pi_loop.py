#!/usr/bin/python3
"""Acceptance check of plant.pzt.model: prandtl_ishlinskii through the CLI.

Runs the scenario (scenarios/examples/hysteresis_loop.yaml) twice with `pztsim run`:
as written (the Bouc-Wen stage) and with --set plant.pzt.model=prandtl_ishlinskii
(the PI operator fitted to that stage, models/prandtl_ishlinskii_fit.hpp). Over the
last period of the open-loop drive the loop y(v_amp) is measured here with the
functions of check_hysteresis_loop.py (independent of output/hysteresis.cpp).

Acceptance (docs/models.md §5.10, the fit):
  - the loop widths differ by at most 1 % of the Bouc-Wen span;
  - the spans differ by at most 1 %;
  - max |y_PI(t) - y_BW(t)| over the period (both interpolated on 4001 points) is at
    most 1 % of the span (the fit's largest residual is 0.86 % of the span over its
    conditioning signal, with a flexure DC gain of 1);
  - the PI run's inner loop (the position command) still closes the loop below 3 %.

    /usr/bin/python3 tests/reference/check_pi_loop.py PZTSIM SCENARIO

Exit status 0 when every check holds, 1 when one fails, 2 on a usage or I/O error.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import acceptance  # noqa: E402
from acceptance import CheckError, text  # noqa: E402
from check_hysteresis_loop import drive_frequencies, loop_gap  # noqa: E402

import h5py  # noqa: E402
import numpy as np  # noqa: E402

WIDTH_TOL = 0.01     # of the span
SPAN_TOL = 0.01      # relative
TRACE_TOL = 0.01     # of the span
INNER_RATIO_MAX = 0.03


def loops(path):
    out = {}
    with h5py.File(path, "r") as f:
        freqs = drive_frequencies(text(f.attrs["scenario"]))
        for g in f["runs"].values():
            ctrl = text(g.attrs["controller"])
            if text(g.attrs["status"]) != "ok":
                raise CheckError(f"{path}: {ctrl} status {text(g.attrs['status'])}")
            period = 1.0 / freqs[ctrl]
            t = g["t"][()]
            xname = "v_amp" if ctrl == "open_loop" else "r"
            x, y = g[xname][()], g["y"][()]
            last = t >= t[-1] - period * (1 + 1e-12)
            xs, gap, lo, hi = loop_gap(x[last], y[last])
            span = y[last].max() - y[last].min()
            out[ctrl] = dict(t=t[last], y=y[last], ratio=gap.max() / span, span=span)
    return out


def body(binary, scenario, tmp, check):
    bw_file, pi_file = os.path.join(tmp, "bw.h5"), os.path.join(tmp, "pi.h5")
    rc = acceptance.run_pztsim(binary, ["run", scenario], bw_file, ok_codes=(0, 1))[0]
    check(rc == 0, f"Bouc-Wen run exit status {rc}")
    rc = acceptance.run_pztsim(binary, ["run", scenario, "--set", "plant.pzt.model=prandtl_ishlinskii"], pi_file,
                               ok_codes=(0, 1))[0]
    check(rc == 0, f"PI run exit status {rc}")
    bw, pi = loops(bw_file), loops(pi_file)
    a, b = bw["open_loop"], pi["open_loop"]
    print(f"     open loop: Bouc-Wen width {a['ratio'] * 100:.3f} % of {a['span'] * 1e6:.4f} um, "
          f"PI {b['ratio'] * 100:.3f} % of {b['span'] * 1e6:.4f} um")
    dw = abs(a["ratio"] * a["span"] - b["ratio"] * b["span"]) / a["span"]
    check(dw <= WIDTH_TOL, f"loop widths differ by {dw * 100:.3f} % of the span (<= {WIDTH_TOL * 100:g} %)")
    ds = abs(a["span"] - b["span"]) / a["span"]
    check(ds <= SPAN_TOL, f"spans differ by {ds * 100:.3f} % (<= {SPAN_TOL * 100:g} %)")
    # Both on one grid over the common part of the last period (the traces also hold
    # event samples, at times of their own).
    tg = np.linspace(max(a["t"][0], b["t"][0]), min(a["t"][-1], b["t"][-1]), 4001)
    dy = np.max(np.abs(np.interp(tg, a["t"], a["y"]) - np.interp(tg, b["t"], b["y"]))) / a["span"]
    check(dy <= TRACE_TOL, f"max |y_PI - y_BW| = {dy * 100:.3f} % of the span (<= {TRACE_TOL * 100:g} %)")
    r = pi["inner_loop"]["ratio"]
    check(r < INNER_RATIO_MAX, f"PI inner loop width {r * 100:.3f} % of the span (< {INNER_RATIO_MAX * 100:g} %)")


if __name__ == "__main__":
    sys.exit(acceptance.main(sys.argv, body, "pztsim_pi_loop_"))
