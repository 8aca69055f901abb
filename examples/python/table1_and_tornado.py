"""Table 1 of Zheng & Fu (2011) and a robustness study's tornado plot, from Python.

    make demo
    PYTHONPATH=build/python /usr/bin/python3 examples/python/table1_and_tornado.py [OUTDIR] [-n SAMPLES]

Writes OUTDIR/table1.csv, OUTDIR/table1.png (the settling times of every controller
against the step size), OUTDIR/study.h5 (the study of paper_robustness.yaml) and
OUTDIR/tornado.png (the partial rank correlation of each plant parameter with the
settling time, per controller), and prints the table. OUTDIR defaults to
results/python. Every number comes from pztsim itself (docs/python.md): the runs of
`pztsim run`, the study of `pztsim montecarlo`, the statistics of `pztsim report`.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

import pztsim  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "scenarios" / "examples"

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("outdir", nargs="?", default="results/python")
ap.add_argument("-n", type=int, default=400, help="samples of the study (default 400)")
args = ap.parse_args()
out = Path(args.outdir)
out.mkdir(parents=True, exist_ok=True)

# --- Table 1: every controller on every step of paper_table1.yaml ------------------
runs = pztsim.run(pztsim.load(EXAMPLES / "paper_table1.yaml"))
table = pd.DataFrame([{"step_um": r.step_m * 1e6, "controller": r.controller,
                       "settling_ms": r.metrics["settling_time_s"] * 1e3 if r.metrics["settled"] else float("nan")}
                      for r in runs])
wide = table.pivot(index="step_um", columns="controller", values="settling_ms")
print("settling time (ms, NaN: not settled within the run) by step (um)")
print(wide.round(4).to_string())
wide.to_csv(out / "table1.csv")

fig, ax = plt.subplots(figsize=(6.4, 4))
for name in wide.columns:
    ax.plot(wide.index, wide[name], marker="o", label=name)
ax.set(xscale="log", xlabel="step (um)", ylabel="settling time (ms)", title="Table 1 on model (35)")
ax.grid(True, which="both", alpha=0.3)
ax.legend()
fig.tight_layout()
fig.savefig(out / "table1.png", dpi=120)

# --- the study and its tornado ---------------------------------------------------
study = out / "study.h5"
samples = pztsim.montecarlo(pztsim.load(EXAMPLES / "paper_robustness.yaml"), n=args.n, seed=1, output=study)
print(f"\nstudy: {len(samples)} runs, "
      + ", ".join(f"{c} median {g.settling_time_s.median() * 1e3:.3f} ms" for c, g in samples.groupby("controller")))
rep = pztsim.report(study)
cells = [s for s in rep["sensitivity"] if s["metric"] == "settling_time_s"]
fig, axes = plt.subplots(1, len(cells), figsize=(4 * len(cells), 3), sharey=True, squeeze=False)
for ax, cell in zip(axes[0], cells):
    prcc = sorted(cell["prcc"], key=lambda p: abs(p["r"]))
    ax.barh([p["parameter"] for p in prcc], [p["r"] for p in prcc],
            color=["tab:red" if p["r"] > 0 else "tab:blue" for p in prcc])
    ax.set(xlim=(-1, 1), xlabel="PRCC with the settling time", title=f"{cell['controller']}, {cell['rows']} runs")
    ax.axvline(0, color="k", lw=0.8)
fig.tight_layout()
fig.savefig(out / "tornado.png", dpi=120)
print(f"wrote {out / 'table1.csv'}, {out / 'table1.png'}, {study} and {out / 'tornado.png'}")
