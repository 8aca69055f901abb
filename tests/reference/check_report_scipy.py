#!/usr/bin/python3
"""`pztsim report --json` against NumPy and SciPy, computed here from the study file.

    /usr/bin/python3 tests/reference/check_report_scipy.py PZTSIM SCENARIO [N [--set KEY=VALUE ...]]

Runs `pztsim montecarlo SCENARIO [-n N]` (N: the scenario's) into a temporary directory,
then `pztsim report FILE --json`, and recomputes from /montecarlo/samples (h5py)
every number the report gives, each independently of core/statistics.cpp:

  - p5, p50, p95: numpy.percentile (method "linear", Hyndman and Fan's definition 7)
    of the settling times with unsettled and failed runs at the run's duration; a
    percentile is censored when an order statistic that carries weight in the
    interpolation is such a run;
  - their 95 % distribution-free intervals: the order statistics of ranks l and u,
    l the largest in [0, n] with binom.cdf(l - 1, n, q) <= 0.025 and u the smallest
    in [1, n + 1] with binom.sf(u - 1, n, q) <= 0.025 (scipy.stats.binom);
  - each spec's pass rate and its Wilson interval:
    scipy.stats.binomtest(k, n).proportion_ci(0.95, method="wilson");
  - the paired differences: the counts of A faster, B faster and ties, and the
    median of t_A - t_B over the samples where both settled with its interval;
  - Spearman's rho and its p-value: scipy.stats.spearmanr;
  - the PRCC and its p-value: residuals of the ranks (scipy.stats.rankdata) of x_j and
    of y after a least-squares fit (numpy.linalg.lstsq) on the other ranks and an
    intercept, their Pearson r (scipy.stats.pearsonr), p from scipy.stats.t with
    n - 2 - (k - 1) degrees of freedom;
  - for a saltelli study, the first-order and total Sobol indices (point estimates):
    numpy over the base points whose k + 2 rows all ran, f_B centred by the pooled
    mean of f_A and f_B, V with divisor 2N - 1 (docs/montecarlo.md).

Values agree to 1e-9 relative (p-values to 1e-7 relative or 1e-12 absolute).
Exit status 0 when every check holds, 1 when one fails, 2 on a usage error.
"""
import json
import os
import warnings
import subprocess
import sys
import tempfile

import h5py
import numpy as np
from scipy import stats

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


def close(a, b, what, rel=1e-9, abs_=0.0):
    if a is None or b is None:
        check(a is None and b is None, "%s: %r vs %r" % (what, a, b))
        return
    a, b = float(a), float(b)
    if np.isinf(b) or np.isinf(a):
        check(a == b, "%s: %r vs %r" % (what, a, b))
        return
    check(abs(a - b) <= max(rel * max(abs(a), abs(b)), abs_), "%s: pztsim %r, reference %r" % (what, a, b))


def order_interval(sorted_vals, censored_sorted, p, conf=0.95):
    n = len(sorted_vals)
    q = p / 100.0
    alpha = (1 - conf) / 2
    lo_rank = max([l for l in range(0, n + 1) if l == 0 or stats.binom.cdf(l - 1, n, q) <= alpha])
    up_rank = min([u for u in range(1, n + 2) if u == n + 1 or stats.binom.sf(u - 1, n, q) <= alpha])
    lower = -np.inf if lo_rank == 0 else sorted_vals[lo_rank - 1]
    upper = np.inf if up_rank == n + 1 or censored_sorted[up_rank - 1] else sorted_vals[up_rank - 1]
    return lower, upper


def json_num(v, inf_sign=1):
    """JSON null stands for a non-finite number; which one, the caller says."""
    return inf_sign * np.inf if v is None else v


def main():
    warnings.simplefilter("ignore")  # SciPy's warning for a constant input: its NaN is checked
    np.seterr(invalid="ignore")  # inf - inf of two unsettled runs, left out by `both`
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    pztsim, scenario = sys.argv[1], sys.argv[2]
    n = ["-n", sys.argv[3]] if len(sys.argv) >= 4 else []  # a grid has its own N
    n += sys.argv[4:]
    with tempfile.TemporaryDirectory() as tmp:
        h5 = os.path.join(tmp, "study.h5")
        subprocess.run([pztsim, "montecarlo", scenario, *n, "-o", h5, "-q"], check=True,
                       stdout=subprocess.DEVNULL)
        rep = json.loads(subprocess.run([pztsim, "report", h5, "--json"], check=True, capture_output=True,
                                        text=True).stdout)
        with h5py.File(h5, "r") as f:
            ds = f["montecarlo/samples"][()]
            T = float(f.attrs["duration_s"])
    ctrl = np.array([v.decode() for v in ds["controller"]])
    case = np.array([v.decode() for v in ds["case"]])
    status = np.asarray(ds["status"]).astype(int)
    ok_settled = (status == 0) & (ds["settled"] == 1)
    t_all = np.where(ok_settled, ds["settling_time_s"], T)
    close(rep["duration_s"], T, "duration_s")
    params = [p["column"] for p in rep["parameters"]]
    specs = [s["name"] for s in rep["specs"]]
    checked = 0

    for g in rep["groups"]:
        sel = (ctrl == g["controller"]) & (case == g["case"])
        t = t_all[sel]
        cens = ~ok_settled[sel]
        order = np.lexsort((t, cens))  # uncensored first, each part ascending
        ts, cs = t[order], cens[order]
        who = "%s/%s" % (g["controller"], g["case"])
        check(g["runs"] == sel.sum(), who + ": runs")
        check(g["settled"] == (~cens).sum(), who + ": settled")
        for pc in g["percentiles"]:
            p = pc["p"]
            h = (len(ts) - 1) * p / 100
            k = int(np.floor(h))
            f = h - k
            censored = bool(cs[k] or (f > 0 and k + 1 < len(ts) and cs[k + 1]))
            check(pc["censored"] == censored, "%s p%g: censored %s, reference %s" % (who, p, pc["censored"], censored))
            if not censored:
                close(pc["value"], np.percentile(ts, p, method="linear"), "%s p%g" % (who, p))
            lo, up = order_interval(ts, cs, p)
            close(json_num(pc["lower"], -1), lo, "%s p%g lower" % (who, p))
            close(json_num(pc["upper"], 1), up, "%s p%g upper" % (who, p))
            checked += 3
        close(g["mean"]["value"], np.mean(t), who + " mean")
        check(g["mean"]["lower_bound"] == bool(cens.any()), who + " mean lower_bound")
        close(g["max"]["value"], ts[-1] if not cs.any() else T, who + " max")
        for sp, name in zip(g["specs"], specs):
            k = int(ds[name][sel].sum())
            check(sp["passed"] == k, "%s %s passed" % (who, name))
            ci = stats.binomtest(k, int(sel.sum())).proportion_ci(0.95, method="wilson")
            close(sp["lower"], max(0.0, ci.low), "%s %s Wilson lower" % (who, name), abs_=1e-15)
            close(sp["upper"], min(1.0, ci.high), "%s %s Wilson upper" % (who, name), abs_=1e-15)
            checked += 2

    for d in rep["paired"]:
        sa = (ctrl == d["a"]) & (case == d["case"])
        sb = (ctrl == d["b"]) & (case == d["case"])
        ka = np.where(ok_settled[sa], ds["settling_time_s"][sa], np.inf)
        kb = np.where(ok_settled[sb], ds["settling_time_s"][sb], np.inf)
        check(np.array_equal(ds["sample"][sa], ds["sample"][sb]), "paired: the same samples")
        who = "paired %s-%s %s" % (d["a"], d["b"], d["case"])
        check(d["a_faster"] == int((ka < kb).sum()), who + " a_faster")
        check(d["b_faster"] == int((kb < ka).sum()), who + " b_faster")
        check(d["ties"] == int((ka == kb).sum()), who + " ties")
        both = np.isfinite(ka) & np.isfinite(kb)
        diff = np.sort((ka - kb)[both])
        check(d["both_settled"] == len(diff), who + " both_settled")
        if len(diff):
            close(d["median"], np.percentile(diff, 50, method="linear"), who + " median")
            lo, up = order_interval(diff, np.zeros(len(diff), bool), 50)
            close(json_num(d["lower"], -1), lo, who + " lower")
            close(json_num(d["upper"], 1), up, who + " upper")
            checked += 3

    metric_col = {"settling_time_s": None, "overshoot": "overshoot", "iae": "iae", "peak_abs_u": "peak_abs_u",
                  "saturated_time_s": "saturated_time_s"}
    for s in rep["sensitivity"]:
        sel = (ctrl == s["controller"]) & (case == s["case"]) & (status == 0)
        m = s["metric"]
        y = np.where(ds["settled"][sel] == 1, ds["settling_time_s"][sel], T) if m == "settling_time_s" \
            else ds[metric_col[m]][sel]
        keep = np.isfinite(y)
        y = y[keep]
        X = np.column_stack([ds[p][sel][keep] for p in params])
        who = "%s/%s %s" % (s["controller"], s["case"], m)
        check(s["rows"] == len(y), who + " rows")
        if len(y) < len(params) + 2:
            continue
        ry = stats.rankdata(y)
        R = np.column_stack([stats.rankdata(X[:, j]) for j in range(X.shape[1])])
        for j, p in enumerate(params):
            rho = stats.spearmanr(X[:, j], y)
            if np.isnan(rho.correlation):
                check(s["spearman"][j]["r"] is None, who + " spearman " + p + " should be undefined")
                continue
            close(s["spearman"][j]["r"], rho.correlation, who + " spearman " + p)
            close(s["spearman"][j]["p_value"], rho.pvalue, who + " spearman p " + p, rel=1e-7, abs_=1e-12)
            others = np.column_stack([np.ones(len(y))] + [R[:, i] for i in range(R.shape[1]) if i != j])
            ex = R[:, j] - others @ np.linalg.lstsq(others, R[:, j], rcond=None)[0]
            ey = ry - others @ np.linalg.lstsq(others, ry, rcond=None)[0]
            r = stats.pearsonr(ex, ey)[0] if len(params) > 1 else rho.correlation
            close(s["prcc"][j]["r"], r, who + " prcc " + p)
            dof = len(y) - 2 - (len(params) - 1)
            tt = r * np.sqrt(dof / (1 - r * r))
            close(s["prcc"][j]["p_value"], 2 * stats.t.sf(abs(tt), dof), who + " prcc p " + p, rel=1e-7, abs_=1e-12)
            checked += 4

    # The running p95 at each convergence point, over the samples before it.
    for c in rep["convergence"]:
        sel = (ctrl == c["controller"]) & (case == c["case"])
        t, cens, smp = t_all[sel], ~ok_settled[sel], ds["sample"][sel]
        for p in c["points"]:
            m = smp < p["samples"]
            order = np.lexsort((t[m], cens[m]))
            ts, cs = t[m][order], cens[m][order]
            h = (len(ts) - 1) * 0.95
            k = int(np.floor(h))
            censored = bool(cs[k] or (h > k and k + 1 < len(ts) and cs[k + 1]))
            who = "convergence %s/%s at %d" % (c["controller"], c["case"], p["samples"])
            check(p["p95_censored"] == censored, who + " censored")
            if not censored:
                close(p["p95"], np.percentile(ts, 95, method="linear"), who + " p95")
            for sp, name in zip(p["pass"], specs):
                kk = int(ds[name][sel][m].sum())
                close(sp["rate"], kk / m.sum(), who + " " + name)
            checked += 1

    if rep["method"] == "saltelli":
        k = len(params)
        g = k + 2
        for s in rep["sobol"]:
            sel = (ctrl == s["controller"]) & (case == s["case"])
            st = status[sel]
            if s["metric"] == "settling_time_s":
                y = np.where(ds["settled"][sel] == 1, ds["settling_time_s"][sel], T)
            else:
                y = ds[s["metric"]][sel].astype(float)
            y = np.where(st == 0, y, np.nan)
            groups = len(y) // g
            Y = y[:groups * g].reshape(groups, g)
            Y = Y[np.isfinite(Y).all(axis=1)]
            who = "sobol %s/%s %s" % (s["controller"], s["case"], s["metric"])
            check(s["base_points"] == len(Y), who + " base points")
            fa, fb = Y[:, 0], Y[:, 1]
            pooled = np.concatenate([fa, fb])
            V = np.var(pooled, ddof=1)
            close(s["variance"], V, who + " variance")
            for m, idx in enumerate(s["indices"]):
                fm = Y[:, 2 + m]
                close(idx["first"], np.mean((fb - pooled.mean()) * (fm - fa)) / V, who + " S " + idx["parameter"],
                      abs_=1e-12)
                close(idx["total"], np.mean((fa - fm) ** 2) / 2 / V, who + " ST " + idx["parameter"], abs_=1e-12)
                check(idx["first_lower"] <= idx["first_upper"] and idx["total_lower"] <= idx["total_upper"],
                      who + " intervals ordered")
                checked += 2

    if failures:
        for f in failures[:40]:
            print("FAIL:", f)
        print("%d of the checks failed" % len(failures))
        return 1
    print("report vs NumPy/SciPy: %d numbers agree (%d groups, %d pairs, %d sensitivity tables)"
          % (checked, len(rep["groups"]), len(rep["paired"]), len(rep["sensitivity"])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
