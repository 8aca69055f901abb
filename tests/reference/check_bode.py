#!/usr/bin/python3
"""Acceptance check of the frequency responses written by `pztsim bode`.

Runs `pztsim bode` on the scenario (scenarios/examples/hifi_bode.yaml, which sets
bode.reference: plant1) into a temporary directory and reads /bode/linearized,
/bode/sweep and /bode/model1 (f in Hz, mag_db in dB, phase_deg in deg; the sweep
also has residual):

  - the scenario asks for the reference (bode.reference: plant1, read from the
    file's resolved scenario), so the file has /bode/model1 and the output the
    "linearised vs (1)" line, whose max |dmag| is the one computed here;
  - every curve: the units attributes are Hz, dB, deg (and 1 for residual), f is
    finite, positive and strictly increasing, and the linearised curve starts and
    ends at the scenario's bode.f_min and bode.f_max (so f is in Hz, not rad/s);
  - model (1), 1/((tau0 s + 1)^2 (tau1 s + 1)^3) with tau0 = 0.8 ms, tau1 = 32 us, is
    evaluated here as a complex number at the file's frequencies (s = j 2 pi f);
    the file's model1 curve must equal it to MODEL1_TOL_DB / MODEL1_TOL_DEG;
  - the linearised curve must match model (1) within 1.5 dB from 1 Hz to 2 kHz and
    within 15 deg from 1 Hz to 1 kHz;
  - the plant's own numbers (attributes dc_gain_db, bandwidth_3db_hz, peak_db,
    peak_hz, and the printed "plant ..., linearised:" line) agree with the
    linearised curve: no point of it above peak_db, and the curve interpolated in
    log f at bandwidth_3db_hz is dc_gain_db - 3.01 dB, with every point below that
    frequency above that level;
  - the sweep must agree with the linearised response within 1 dB and
    SWEEP_TOL_DEG at every sweep frequency. Sweep frequencies that are also
    linearised frequencies are compared directly; the others against the
    linearised complex response interpolated by a cubic spline in log f (its real
    and imaginary parts), whose error is estimated by the difference to a linear
    interpolation and printed.

Phases are compared modulo 360 deg: the difference is wrapped into (-180, 180].

    /usr/bin/python3 tests/reference/check_bode.py PZTSIM SCENARIO

Exit status 0 when every check holds, 1 when one fails, 2 on a usage or I/O error.
"""
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import acceptance  # noqa: E402
from acceptance import CheckError, frequency_hz, text  # noqa: E402

import h5py  # noqa: E402
import numpy as np
from scipy.interpolate import CubicSpline

try:
    import yaml
except ImportError:  # pragma: no cover - python3-yaml is normally installed
    yaml = None

TAU0, TAU1 = 0.8e-3, 32e-6           # model (1), s
LIN_VS_MODEL1_DB, LIN_DB_F_MAX = 1.5, 2000.0
LIN_VS_MODEL1_DEG, LIN_DEG_F_MAX = 15.0, 1000.0
F_MIN_CHECK = 1.0                    # Hz, lower end of both model (1) bands
SWEEP_TOL_DB = 1.0
# "a few degrees": the sweep drives the nonlinear chain with a small sine (the
# Bouc-Wen loop at 100 nm adds a small lag) and fits its output over a few periods.
SWEEP_TOL_DEG = 5.0
# The file's model1 is model (1) in closed form as well (a sum of logarithms and
# arctangents); both are double precision evaluations of the same numbers, whose
# rounding is ~1e-13 dB / deg, far below these bounds.
MODEL1_TOL_DB = MODEL1_TOL_DEG = 1e-9
SUBSET_RTOL = 1e-9                   # a sweep frequency "is" a linearised one





def bode_section(doc_text):
    """(f_min, f_max in Hz, reference) from the scenario's bode section."""
    if yaml is not None:
        b = yaml.safe_load(doc_text)["bode"]
        return frequency_hz(b["f_min"]), frequency_hz(b["f_max"]), str(b.get("reference", "none"))
    m = re.search(r"^bode:\s*\n((?:[ \t]+.*\n?)*)", doc_text, re.M)
    if not m:
        raise CheckError("no bode section in the scenario")
    vals = []
    for k in ("f_min", "f_max"):
        mk = re.search(rf"\b{k}:\s*['\"]?([^,}}#\n'\"]+)", m.group(1))
        if not mk:
            raise CheckError(f"no bode.{k} in the scenario")
        vals.append(frequency_hz(mk.group(1).strip()))
    mr = re.search(r"\breference:\s*['\"]?([A-Za-z0-9_]+)", m.group(1))
    return vals[0], vals[1], (mr.group(1) if mr else "none")


def model1(f):
    s = 2j * np.pi * f
    return 1.0 / ((TAU0 * s + 1) ** 2 * (TAU1 * s + 1) ** 3)


def wrap_deg(d):
    """d modulo 360, in (-180, 180]."""
    w = np.mod(np.asarray(d, dtype=float) + 180.0, 360.0) - 180.0
    return np.where(w == -180.0, 180.0, w)


def db(g):
    return 20 * np.log10(np.abs(g))


def run_pztsim(binary, scenario, out):
    return acceptance.run_pztsim(binary, ["bode", scenario, "--no-png"], out)[1]


def printed(stdout, pattern, what):
    """The groups of the first line of stdout that matches pattern."""
    m = re.search(pattern, stdout, re.M)
    if not m:
        raise CheckError(f"no {what} line in the output:\n{stdout}")
    return m.groups()


def read_curve(g, name, check):
    c = g[name]
    want = {"f": "Hz", "mag_db": "dB", "phase_deg": "deg"}
    if "residual" in c:
        want["residual"] = "1"
    units = {k: text(c[k].attrs["units"]) for k in want}
    check(units == want, f"{name}: units {units}", quiet=units == want)
    d = {k: c[k][()] for k in want}
    f = d["f"]
    ok = (f.ndim == 1 and len(f) >= 2 and np.all(np.isfinite(f)) and np.all(f > 0) and np.all(np.diff(f) > 0)
          and all(len(d[k]) == len(f) and np.all(np.isfinite(d[k])) for k in want))
    check(ok, f"{name}: {len(f)} points, f {f[0]:.6g} ... {f[-1]:.6g} Hz, strictly increasing, all finite")
    return d


def body(binary, scenario, tmp, check):
    out = os.path.join(tmp, "hifi_bode_bode.h5")
    stdout = run_pztsim(binary, scenario, out)
    with h5py.File(out, "r") as f:
        check(int(f.attrs["format_version"]) == 1, "format_version 1")
        g = f["bode"]
        print(f"     input {text(g.attrs['input'])}, output {text(g.attrs['output'])}, "
              f"operating point: {text(g.attrs['operating_point'])}")
        f_min, f_max, reference = bode_section(text(f.attrs["scenario"]))
        check(reference == "plant1" and "model1" in g,
              f"bode.reference = {reference} in the file's scenario, /bode/model1 "
              f"{'present' if 'model1' in g else 'absent'}")
        lin = read_curve(g, "linearized", check)
        m1 = read_curve(g, "model1", check)
        if "sweep" not in g:
            raise CheckError("no /bode/sweep (the scenario asks for a sweep)")
        sw = read_curve(g, "sweep", check)
        numbers = {k: float(v) for k, v in g.attrs.items() if not isinstance(v, (bytes, str))}

    fl = lin["f"]
    check(abs(fl[0] / f_min - 1) < 1e-9 and abs(fl[-1] / f_max - 1) < 1e-9,
          f"linearized: f spans the scenario's bode range {f_min:g} ... {f_max:g} Hz")
    check(fl[0] <= F_MIN_CHECK * (1 + 1e-12) and fl[-1] >= LIN_DB_F_MAX,
          f"linearized: f covers {F_MIN_CHECK:g} Hz ... {LIN_DB_F_MAX:g} Hz")

    # model1 of the file against model (1) here, at the file's model1 frequencies
    h = model1(m1["f"])
    own_deg = -np.degrees(2 * np.arctan(2 * np.pi * m1["f"] * TAU0) + 3 * np.arctan(2 * np.pi * m1["f"] * TAU1))
    check(np.max(np.abs(wrap_deg(own_deg - np.degrees(np.angle(h))))) < 1e-9,
          "own model (1): arctangent phase = angle of the complex value (mod 360)", quiet=True)
    e_db = np.max(np.abs(m1["mag_db"] - db(h)))
    e_deg = np.max(np.abs(wrap_deg(m1["phase_deg"] - own_deg)))
    e_cont = np.max(np.abs(m1["phase_deg"] - own_deg))
    check(np.array_equal(m1["f"], fl), "model1: same frequencies as linearized")
    check(e_db <= MODEL1_TOL_DB and e_deg <= MODEL1_TOL_DEG,
          f"model1 vs own model (1): max |dmag| {e_db:.2e} dB, max |dphase| {e_deg:.2e} deg "
          f"(unwrapped {e_cont:.2e} deg) <= {MODEL1_TOL_DB:g}")

    # linearised against own model (1)
    hl = model1(fl)
    dmag = np.abs(lin["mag_db"] - db(hl))
    dph = np.abs(wrap_deg(lin["phase_deg"] - np.degrees(np.angle(hl))))
    bmag = (fl >= F_MIN_CHECK * (1 - 1e-12)) & (fl <= LIN_DB_F_MAX * (1 + 1e-12))
    bph = (fl >= F_MIN_CHECK * (1 - 1e-12)) & (fl <= LIN_DEG_F_MAX * (1 + 1e-12))
    im, ip = np.argmax(np.where(bmag, dmag, -1)), np.argmax(np.where(bph, dph, -1))
    check(dmag[im] <= LIN_VS_MODEL1_DB,
          f"linearized vs model (1), {F_MIN_CHECK:g} Hz ... {LIN_DB_F_MAX:g} Hz ({bmag.sum()} points): "
          f"max |dmag| {dmag[im]:.3f} dB at {fl[im]:.1f} Hz <= {LIN_VS_MODEL1_DB:g} dB")
    check(dph[ip] <= LIN_VS_MODEL1_DEG,
          f"linearized vs model (1), {F_MIN_CHECK:g} Hz ... {LIN_DEG_F_MAX:g} Hz ({bph.sum()} points): "
          f"max |dphase| {dph[ip]:.2f} deg at {fl[ip]:.1f} Hz <= {LIN_VS_MODEL1_DEG:g} deg")
    key_db, key_deg = "max_db_linearized_vs_model1_to_2kHz", "max_deg_linearized_vs_model1_to_1kHz"
    check(key_db in numbers and key_deg in numbers, f"/bode attributes {key_db}, {key_deg}", quiet=True)
    print(f"     (file attributes: {key_db} = {numbers[key_db]:.3f} dB, {key_deg} = {numbers[key_deg]:.2f} deg)")
    # The file's attribute is over the file's frequencies <= 2 kHz (from f_min, here 1 Hz).
    (shown,) = printed(stdout, r"^linearised vs \(1\): max \|dmag\| = ([0-9.]+) dB", "linearised vs (1)")
    check(abs(float(shown) - dmag[im]) <= 0.0005 + 1e-9,
          f"printed linearised vs (1): max |dmag| = {shown} dB, own {dmag[im]:.4f} dB")

    # The plant's own numbers against the linearised curve.
    for k in ("dc_gain_db", "bandwidth_3db_hz", "peak_db", "peak_hz"):
        if k not in numbers:
            raise CheckError(f"no /bode attribute {k} (the chain's DC gain is finite and its -3 dB point in range)")
    mag = lin["mag_db"]
    check(np.max(mag) <= numbers["peak_db"] + 1e-9 and numbers["peak_db"] <= np.max(mag) + 0.01,
          f"peak_db {numbers['peak_db']:.4f} dB at {numbers['peak_hz']:.1f} Hz: no point of the curve above it "
          f"(curve max {np.max(mag):.4f} dB)")
    level = numbers["dc_gain_db"] - 20 * np.log10(np.sqrt(2))
    fb = numbers["bandwidth_3db_hz"]
    at_fb = np.interp(np.log(fb), np.log(fl), mag)
    check(abs(at_fb - level) <= 0.01 and np.all(mag[fl < fb] >= level - 1e-9),
          f"bandwidth_3db_hz {fb:.2f} Hz: the curve there is {at_fb:.4f} dB = dc_gain_db "
          f"{numbers['dc_gain_db']:.4f} dB - 3.0103 dB (+- 0.01), and above that level below it")
    dc, bw, pk, pkf = printed(
        stdout, r"^plant stage_chain, linearised: DC gain (-?[0-9.]+) dB, -3 dB bandwidth ([0-9.]+) Hz, "
        r"peak (-?[0-9.]+) dB at ([0-9.]+) Hz$", "plant stage_chain, linearised")
    check(abs(float(dc) - numbers["dc_gain_db"]) <= 0.0005 + 1e-9 and abs(float(bw) - fb) <= 0.05 + 1e-9
          and abs(float(pk) - numbers["peak_db"]) <= 0.0005 + 1e-9
          and abs(float(pkf) - numbers["peak_hz"]) <= 0.05 + 1e-9,
          f"printed plant line (DC gain {dc} dB, bandwidth {bw} Hz, peak {pk} dB at {pkf} Hz) = the attributes")

    # sweep against the linearised response
    fs = sw["f"]
    check(fs[0] >= fl[0] * (1 - 1e-12) and fs[-1] <= fl[-1] * (1 + 1e-12),
          f"sweep: f {fs[0]:.6g} ... {fs[-1]:.6g} Hz inside the linearised range")
    # nearest linearised frequency of each sweep frequency
    j = np.clip(np.searchsorted(fl, fs), 1, len(fl) - 1)
    j = np.where(np.abs(np.log(fl[j - 1] / fs)) < np.abs(np.log(fl[j] / fs)), j - 1, j)
    exact = np.abs(fl[j] / fs - 1) <= SUBSET_RTOL
    gl = 10 ** (lin["mag_db"] / 20) * np.exp(1j * np.radians(lin["phase_deg"]))
    x = np.log(fl)
    spline_re, spline_im = CubicSpline(x, gl.real), CubicSpline(x, gl.imag)
    g_at = spline_re(np.log(fs)) + 1j * spline_im(np.log(fs))
    g_at[exact] = gl[j[exact]]
    g_lin = np.interp(np.log(fs), x, gl.real) + 1j * np.interp(np.log(fs), x, gl.imag)
    g_lin[exact] = gl[j[exact]]
    interp_db = np.max(np.abs(db(g_at) - db(g_lin)))
    interp_deg = np.max(np.abs(np.degrees(np.angle(g_at / g_lin))))
    print(f"     sweep: {exact.sum()} of {len(fs)} frequencies are linearised frequencies; the others are "
          f"interpolated (cubic vs linear in log f differ by at most {interp_db:.2e} dB, {interp_deg:.2e} deg)")
    sd = np.abs(sw["mag_db"] - db(g_at))
    sp = np.abs(wrap_deg(sw["phase_deg"] - np.degrees(np.angle(g_at))))
    ks, kp = int(np.argmax(sd)), int(np.argmax(sp))
    check(np.all(sd <= SWEEP_TOL_DB),
          f"sweep vs linearized, {len(fs)} points: max |dmag| {sd[ks]:.3f} dB at {fs[ks]:.1f} Hz "
          f"<= {SWEEP_TOL_DB:g} dB")
    check(np.all(sp <= SWEEP_TOL_DEG),
          f"sweep vs linearized, {len(fs)} points: max |dphase| {sp[kp]:.2f} deg at {fs[kp]:.1f} Hz "
          f"<= {SWEEP_TOL_DEG:g} deg")
    print(f"     sweep: max residual {np.max(sw['residual']):.3g}")
    for k, own in (("max_db_sweep_vs_linearized", sd[ks]), ("max_deg_sweep_vs_linearized", sp[kp])):
        if k in numbers:
            print(f"     (file attribute {k} = {numbers[k]:.4g}, own {own:.4g})")


if __name__ == "__main__":
    sys.exit(acceptance.main(sys.argv, body, "pztsim_bode_"))
