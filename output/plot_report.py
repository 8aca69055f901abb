#!/usr/bin/python3
"""The plots of `pztsim report` (cli/cmd_report.cpp) for a study file of `pztsim montecarlo`.

    /usr/bin/python3 output/plot_report.py STUDY.h5 DATA.json DIR

DATA.json is the report's JSON (`pztsim report --json`): every statistic drawn here
(the correlations, the running p95 and pass rates with their intervals, the Sobol
indices) is computed by pztsim; this script only reads the raw rows of
/montecarlo/samples for the distributions and scatters. It writes into DIR:

  settling_cdf.png  the empirical CDF of the settling time per controller, one panel
                    per case; runs that did not settle (or failed) are censored at the
                    run's end: the curve stops below 1 there, by their share; with
                    the bound (comparison.bound or --bound), its nominal T* as a
                    dashed line;
  tornado.png       per controller and case, the PRCC of each parameter with the
                    settling time (bars) and Spearman's rho (markers), ranked;
  scatter.png       the settling time against the top-ranked parameter, per case;
                    censored runs drawn at the end of the run as crosses;
  convergence.png   the running p95 of the settling time and the pass rate of the first
                    spec, with their 95 % intervals, against the number of samples;
  grid.png          for a grid study only: the median settling time against the swept
                    parameter, one curve per controller (one parameter), or a heat map
                    per controller (two parameters; with more, the first two, the
                    median taken over the others);
  sobol.png         for a saltelli study only: first-order and total Sobol indices of
                    the settling time with their bootstrap intervals.

Needs h5py, numpy and matplotlib; runs headless. Exit status 0, or 2 for a bad file.
"""

import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")

import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def dec(s):
    return s.decode() if isinstance(s, bytes) else str(s)


def save(fig, path):
    """Writes through a temporary name, so that a PNG is whole or absent."""
    tmp = path + ".partial.png"
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)


def settling_ms(rows, T):
    """Settling time in ms with censored runs at their cell's censoring time (a stair:
    its end; rows["censor_s"]), else at T, and the censored mask."""
    ok = (rows["status"] == 0) & (rows["settled"] == 1)
    t = np.where(ok, rows["settling_time_s"], rows["censor_s"] if "censor_s" in rows else T) * 1e3
    return t, ~ok


def panels(n):
    cols = min(n, 3)
    return cols, int(math.ceil(n / cols))


def width(cols):
    """Figure width (in) for `cols` panels: room for the overall title with one panel too."""
    return max(8.0, 5.2 * cols)


STYLES = ["-", "--", ":", "-."]  # controllers that coincide (nsc and lq) stay visible


def cell(e):
    """The cell of a report entry as the report's "cases" name it: "case", or "case #j" for stair j."""
    return e["case"] + (" #%d" % e["segment"] if e.get("segment") else "")


def bound_of(d, case):
    """The nominal time-optimal bound T* (s) of the case, or None."""
    b = d.get("bound")
    if not b:
        return None
    for e in b["bounds"]:
        if e["case"] == case and e["t_star"] is not None:
            return e["t_star"]
    return None


def settling_cases(d):
    """The cells judged by settling: steps and stairs (not the lines of a scan or a sine)."""
    kinds = d.get("cell_kinds", ["step"] * len(d["cases"]))
    return [c for c, k in zip(d["cases"], kinds) if k in ("step", "stair")]


def plot_cdf(rows, d, out):
    T = d["duration_s"]
    cases = settling_cases(d)
    if not cases:
        return
    cols, nrows = panels(len(cases))
    fig, axes = plt.subplots(nrows, cols, figsize=(width(cols), 3.6 * nrows), squeeze=False, constrained_layout=True)
    for k, case in enumerate(cases):
        ax = axes[k // cols][k % cols]
        for j, c in enumerate(d["controllers"]):
            sel = (rows["controller"] == c) & (rows["case"] == case)
            t, cens = settling_ms(rows[sel], T)
            if len(t) == 0:
                continue
            x = np.sort(t[~cens])
            y = np.arange(1, len(x) + 1) / len(t)
            label = c if not cens.any() else "%s (%.1f %% not settled)" % (c, 100 * cens.mean())
            ax.step(np.concatenate([[x[0] if len(x) else T * 1e3], x, [T * 1e3]]),
                    np.concatenate([[0], y, [y[-1] if len(y) else 0]]), where="post", label=label,
                    ls=STYLES[j % len(STYLES)])
        ax.axvline(T * 1e3, color="0.6", lw=3, alpha=0.5)
        bound = bound_of(d, case)
        if bound is not None:
            ax.axvline(bound * 1e3, color="k", lw=1, ls="--", label="bound T* = %.4g ms (nominal %s)"
                       % (bound * 1e3, "plant" if d["bound"]["certified"] else "design model"))
        ax.set_xlabel("settling time (ms)")
        ax.set_ylabel("fraction of runs settled")
        ax.set_ylim(0, 1.02)
        ax.set_title(case)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    for k in range(len(cases), nrows * cols):
        axes[k // cols][k % cols].set_visible(False)
    fig.suptitle("Settling time: empirical CDF (%d samples; the grey bar is the end of the run)"
                 % d["samples_done"])
    save(fig, out)


def plot_tornado(d, out):
    sens = [s for s in d["sensitivity"] if s["metric"] == "settling_time_s"]
    if not sens or not d["parameters"]:
        return
    cols, nrows = panels(len(sens))
    npar = len(d["parameters"])
    fig, axes = plt.subplots(nrows, cols, figsize=(width(cols), 0.45 * npar * nrows + 1.6 * nrows), squeeze=False, constrained_layout=True)
    for k, s in enumerate(sens):
        ax = axes[k // cols][k % cols]
        prcc = np.array([np.nan if p["r"] is None else p["r"] for p in s["prcc"]], dtype=float)
        rho = np.array([np.nan if p["r"] is None else p["r"] for p in s["spearman"]], dtype=float)
        names = [p["parameter"] for p in s["prcc"]]
        order = np.argsort(-np.nan_to_num(np.abs(prcc), nan=-1))[::-1]
        yy = np.arange(len(order))
        ax.barh(yy, np.nan_to_num(prcc[order]), color=["C3" if v > 0 else "C0" for v in np.nan_to_num(prcc[order])])
        ax.barh([], [], color="0.6", label="PRCC (red +, blue -)")
        ax.plot(rho[order], yy, "kD", ms=4, label="Spearman")
        ax.set_yticks(yy)
        ax.set_yticklabels([names[i] for i in order], fontsize=8)
        ax.axvline(0, color="k", lw=0.8)
        ax.set_xlim(-1, 1)
        ax.set_title("%s, %s (%d runs)" % (s["controller"], cell(s), s["rows"]), fontsize=9)
        ax.grid(alpha=0.3, axis="x")
        if k == 0:
            ax.legend(fontsize=7, loc="lower right")
    for k in range(len(sens), nrows * cols):
        axes[k // cols][k % cols].set_visible(False)
    fig.suptitle("Sensitivity of the settling time: rank correlations")
    save(fig, out)


def plot_scatter(rows, d, out):
    if not d["parameter_ranking"]:
        return
    top = d["parameter_ranking"][0]
    unit = next(p["unit"] for p in d["parameters"] if p["column"] == top)
    T = d["duration_s"]
    cases = settling_cases(d)
    if not cases:
        return
    cols, nrows = panels(len(cases))
    fig, axes = plt.subplots(nrows, cols, figsize=(width(cols), 3.6 * nrows), squeeze=False, constrained_layout=True)
    for k, case in enumerate(cases):
        ax = axes[k // cols][k % cols]
        for j, c in enumerate(d["controllers"]):
            sel = (rows["controller"] == c) & (rows["case"] == case)
            t, cens = settling_ms(rows[sel], T)
            x = rows[sel][top]
            ax.plot(x[~cens], t[~cens], ".os^"[j % 4], ms=3, color="C%d" % j, alpha=0.6, label=c, ls="none")
            if cens.any():
                ax.plot(x[cens], t[cens], "x", ms=4, color="C%d" % j, alpha=0.6)
        ax.set_xlabel("%s (%s)" % (top, unit))
        ax.set_ylabel("settling time (ms)")
        ax.set_title(case)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    for k in range(len(cases), nrows * cols):
        axes[k // cols][k % cols].set_visible(False)
    fig.suptitle("Settling time against the top-ranked parameter (x: not settled, drawn at the end of the run)")
    save(fig, out)


def plot_convergence(d, out):
    conv = d["convergence"]
    if not conv or max(len(c["points"]) for c in conv) < 2:
        return
    has_spec = bool(d["specs"])
    fig, axes = plt.subplots(1, 2 if has_spec else 1, figsize=(11 if has_spec else 6, 3.8), squeeze=False, constrained_layout=True)
    T = d["duration_s"] * 1e3
    for j, c in enumerate(conv):
        pts = c["points"]
        if not pts:  # a scan line or a sine: no settling time to converge
            continue
        n = np.array([p["samples"] for p in pts])
        label = c["controller"] if len(d["cases"]) == 1 else "%s, %s" % (c["controller"], cell(c))
        p95 = np.array([p["p95"] for p in pts]) * 1e3
        lo = np.array([np.nan if p["lower"] is None else p["lower"] for p in pts], dtype=float) * 1e3
        hi = np.array([T if p["upper"] is None else p["upper"] for p in pts], dtype=float) * 1e3
        hi = np.minimum(hi, T)
        ax = axes[0][0]
        cens = np.array([p["p95_censored"] for p in pts], dtype=bool)
        ax.plot(n, p95, ls=STYLES[j % len(STYLES)], color="C%d" % (j % 10), label=label)
        ax.plot(n[~cens], p95[~cens], "o", ms=3, color="C%d" % (j % 10))
        ax.plot(n[cens], p95[cens], "^", ms=5, mfc="none", color="C%d" % (j % 10))
        ax.fill_between(n, lo, hi, color="C%d" % (j % 10), alpha=0.15)
        if has_spec:
            ax = axes[0][1]
            rate = np.array([p["pass"][0]["rate"] for p in pts]) * 100
            ax.plot(n, rate, marker="o", ms=3, ls=STYLES[j % len(STYLES)], color="C%d" % (j % 10), label=label)
            ax.fill_between(n, [p["pass"][0]["lower"] * 100 for p in pts], [p["pass"][0]["upper"] * 100 for p in pts],
                            color="C%d" % (j % 10), alpha=0.15)
    axes[0][0].set_xscale("log", base=2)
    axes[0][0].set_xlabel("samples")
    axes[0][0].set_ylabel("p95 of settling time (ms)")
    axes[0][0].set_title("running p95, 95 % interval (open triangles: censored, p95 > end of run)", fontsize=9)
    axes[0][0].grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    if has_spec:
        axes[0][1].set_xscale("log", base=2)
        axes[0][1].set_xlabel("samples")
        axes[0][1].set_ylabel("pass rate (%)")
        axes[0][1].set_title("%s: pass rate, 95 %% Wilson interval" % d["specs"][0]["text"], fontsize=9)
        axes[0][1].grid(alpha=0.3)
    fig.suptitle("Convergence of the study")
    save(fig, out)


def plot_grid(rows, d, out):
    if d["method"] != "grid" or not d["parameters"]:
        return
    T = d["duration_s"]
    cols_p = [p["column"] for p in d["parameters"]]
    if not settling_cases(d):
        return
    case = settling_cases(d)[0]
    if len(cols_p) == 1:
        fig, ax = plt.subplots(figsize=(6.5, 4), constrained_layout=True)
        for j, c in enumerate(d["controllers"]):
            for case in settling_cases(d):
                sel = (rows["controller"] == c) & (rows["case"] == case)
                t, cens = settling_ms(rows[sel], T)
                x = rows[sel][cols_p[0]]
                order = np.argsort(x)
                label = c if len(d["cases"]) == 1 else "%s, %s" % (c, case)
                ax.plot(x[order], t[order], "-o", ms=3, label=label)
        ax.axhline(T * 1e3, color="0.6", ls=":", lw=1)
        ax.set_xlabel("%s (%s)" % (cols_p[0], d["parameters"][0]["unit"]))
        ax.set_ylabel("settling time (ms)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title("Grid: settling time against the swept parameter (dotted: not settled)")
        save(fig, out)
        return
    nc = len(d["controllers"])
    fig, axes = plt.subplots(1, nc, figsize=(4.6 * nc, 3.9), squeeze=False, constrained_layout=True)
    xs = np.unique(rows[cols_p[0]])
    ys = np.unique(rows[cols_p[1]])
    for j, c in enumerate(d["controllers"]):
        sel = (rows["controller"] == c) & (rows["case"] == case)
        t, _ = settling_ms(rows[sel], T)
        t = np.where(rows[sel]["status"] == 0, t, np.nan)  # no run: drawn grey
        z = np.full((len(ys), len(xs)), np.nan)
        for a, xv in enumerate(xs):
            for b, yv in enumerate(ys):
                m = (rows[sel][cols_p[0]] == xv) & (rows[sel][cols_p[1]] == yv)
                if m.any() and not np.isnan(t[m]).all():
                    z[b, a] = np.nanmedian(t[m])
        ax = axes[0][j]
        cmap = matplotlib.colormaps["viridis"].copy()
        cmap.set_bad("0.8")
        im = ax.imshow(z, origin="lower", aspect="auto", cmap=cmap,
                       extent=(-0.5, len(xs) - 0.5, -0.5, len(ys) - 0.5), vmin=0, vmax=T * 1e3)
        ax.set_xticks(range(len(xs)))
        ax.set_xticklabels(["%.4g" % v for v in xs], rotation=60, fontsize=7)
        ax.set_yticks(range(len(ys)))
        ax.set_yticklabels(["%.4g" % v for v in ys], fontsize=7)
        ax.set_xlabel(cols_p[0])
        ax.set_ylabel(cols_p[1])
        ax.set_title(c, fontsize=9)
        fig.colorbar(im, ax=ax, label="settling time (ms)")
    extra = "" if len(cols_p) == 2 else " (median over the other parameters)"
    fig.suptitle("Grid: settling time over the first two parameters, case %s%s; grey: no run (invalid or failed), "
                 "%.4g ms: not settled" % (case, extra, T * 1e3))
    save(fig, out)


def plot_sobol(d, out):
    sob = [s for s in d.get("sobol", []) if s["metric"] == "settling_time_s"]
    if not sob:
        return
    cols, nrows = panels(len(sob))
    fig, axes = plt.subplots(nrows, cols, figsize=(width(cols), 3.6 * nrows), squeeze=False, constrained_layout=True)
    for k, s in enumerate(sob):
        ax = axes[k // cols][k % cols]
        names = [i["parameter"] for i in s["indices"]]
        x = np.arange(len(names))
        for off, key, lab in ((-0.18, "first", "first order S"), (0.18, "total", "total ST")):
            v = np.array([i[key] for i in s["indices"]])
            lo = np.array([i[key + "_lower"] for i in s["indices"]])
            hi = np.array([i[key + "_upper"] for i in s["indices"]])
            ax.bar(x + off, v, 0.36, yerr=[v - lo, hi - v], capsize=3, label=lab)
        ax.set_xticks(x)
        ax.set_xticklabels(names, rotation=30, ha="right", fontsize=8)
        ax.set_ylim(min(0, ax.get_ylim()[0]), max(1, ax.get_ylim()[1]))
        ax.set_title("%s, %s" % (s["controller"], cell(s)), fontsize=9)
        ax.grid(alpha=0.3, axis="y")
        ax.legend(fontsize=7)
    for k in range(len(sob), nrows * cols):
        axes[k // cols][k % cols].set_visible(False)
    fig.suptitle("Sobol indices of the settling time (bootstrap 95 % intervals)")
    save(fig, out)


def main():
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    study, data, out = sys.argv[1:]
    with open(data) as f:
        d = json.load(f)
    try:
        with h5py.File(study, "r") as f:
            ds = f["montecarlo/samples"][()]
    except (OSError, KeyError) as e:
        print("%s: error: cannot read /montecarlo/samples: %s" % (study, e), file=sys.stderr)
        return 2
    names = ds.dtype.names
    rows = {n: ds[n] for n in names}
    rows["controller"] = np.array([dec(v) for v in ds["controller"]])
    # A staircase has one row per stair (column segment, 1, 2, ...): its cells are "case #j".
    seg = ds["segment"] if "segment" in names else np.zeros(len(ds), dtype=int)
    rows["case"] = np.array([dec(v) + (" #%d" % j if j else "") for v, j in zip(ds["case"], seg)])
    if "censor_s" in d:
        at = dict(zip(d["cases"], d["censor_s"]))
        rows["censor_s"] = np.array([at.get(c, d["duration_s"]) for c in rows["case"]])
    rows["status"] = np.asarray(ds["status"]).astype(int)

    class Rows(dict):
        def __getitem__(self, key):
            if isinstance(key, np.ndarray):
                return Rows({k: v[key] for k, v in self.items()})
            return dict.__getitem__(self, key)

    rows = Rows(rows)
    plot_cdf(rows, d, os.path.join(out, "settling_cdf.png"))
    plot_tornado(d, os.path.join(out, "tornado.png"))
    plot_scatter(rows, d, os.path.join(out, "scatter.png"))
    plot_convergence(d, os.path.join(out, "convergence.png"))
    plot_grid(rows, d, os.path.join(out, "grid.png"))
    plot_sobol(d, os.path.join(out, "sobol.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
