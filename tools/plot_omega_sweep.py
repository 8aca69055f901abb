#!/usr/bin/env python3
"""Plots a study of scenarios/examples/omega_sweep.yaml: settling time against the
design's omega, one line per zeta, for the NSC and the LQ gain, with pid_aw (which
has no omega) as a band of its values. Failed rows and runs that did not settle are
left out of the lines and listed on stderr.

usage: /usr/bin/python3 tools/plot_omega_sweep.py FILE.h5 [-o FILE.png]
"""
import argparse
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("file")
    ap.add_argument("-o", "--output")
    a = ap.parse_args()
    with h5py.File(a.file, "r") as f:
        kind = f.attrs.get("kind")
        if isinstance(kind, bytes):
            kind = kind.decode()
        if kind != "montecarlo":
            sys.exit(f"{a.file}: not a study file of pztsim montecarlo")
        t = f["montecarlo/samples"][:]
    names = t.dtype.names
    if "controllers_0_omega" not in names or "controllers_0_zeta" not in names:
        sys.exit(f"{a.file}: the table has no controllers_0_omega and controllers_0_zeta columns (omega_sweep.yaml)")
    ctrl = np.array([c.decode() for c in t["controller"]])
    ok = (t["status"] == 0) & (t["settled"] == 1)
    for r in np.nonzero(~ok)[0]:
        print(f"left out: sample {t['sample'][r]} {ctrl[r]}: omega {t['controllers_0_omega'][r] / (2 * np.pi):.0f} Hz, "
              f"zeta {t['controllers_0_zeta'][r]:.3g}, {'did not settle' if t['status'][r] == 0 else 'failed'}",
              file=sys.stderr)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    zetas = sorted(set(t["controllers_0_zeta"]))
    styles = {"nsc": "-", "lq": "--"}
    for name in ("nsc", "lq"):
        for k, z in enumerate(zetas):
            m = (ctrl == name) & (t["controllers_0_zeta"] == z) & ok
            if not m.any():
                continue
            hz = t["controllers_0_omega"][m] / (2 * np.pi)
            order = np.argsort(hz)
            ax.plot(hz[order], 1e3 * t["settling_time_s"][m][order], styles[name], marker="o", ms=3,
                    color=f"C{k}", label=f"{name}, zeta = {z:.3g}")
    pid = (ctrl == "pid_aw") & ok
    if pid.any():
        ts = 1e3 * t["settling_time_s"][pid]
        ax.axhspan(ts.min(), ts.max(), color="0.85", label=f"pid_aw ({ts.min():.2f} ms)")
    ax.set_xlabel("design omega / 2 pi (Hz)")
    ax.set_ylabel("settling time into +-30 nm (ms)")
    ax.set_title("5 um step on model (35): settling time against the design's omega")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    out = a.output or a.file.rsplit(".", 1)[0] + ".png"
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
