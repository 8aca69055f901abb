#!/usr/bin/python3
"""Plot the frequency responses written by `pztsim bode` (docs/hdf5-format.md).

    /usr/bin/python3 output/plot_bode.py FILE.h5 -o OUT.png

Two panels over frequency (Hz, log): magnitude (dB) and phase (deg) of the
linearised plant (solid) and the simulated sine sweep (markers), labelled with
the plant's type ("stage_chain, linearised"); the title names the scenario. Only
when the file has /bode/model1 (bode.reference: plant1): the paper's plant (1)
(dashed) -- the equivalent of the paper's Fig. 2 -- with the bands of the
acceptance (1.5 dB to 2 kHz, 15 deg to 1 kHz around (1)) shaded.
The plant type and the scenario name are read from the root attribute `scenario`
(the resolved scenario YAML).
Needs h5py, numpy and matplotlib (and PyYAML, else a line match); runs headless.
Exit status: 0 on success, 2 for a bad file or option.
"""

import argparse
import re
import sys

import matplotlib

matplotlib.use("Agg")

import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

try:
    import yaml
except ImportError:  # pragma: no cover - python3-yaml is normally installed
    yaml = None


def curve(g, name):
    if name not in g:
        return None
    c = g[name]
    return np.asarray(c["f"]), np.asarray(c["mag_db"]), np.asarray(c["phase_deg"])


def dec(s):
    return s.decode() if isinstance(s, bytes) else str(s)


def scenario_name_and_plant(doc):
    """(name, plant type) of the resolved scenario YAML; the plant type defaults to model35."""
    if yaml is not None:
        try:
            d = yaml.safe_load(doc) or {}
            return str(d.get("name", "")), str((d.get("plant") or {}).get("type", "model35"))
        except yaml.YAMLError:
            pass
    name = re.search(r"^name:\s*['\"]?([^'\"#\n]*?)['\"]?\s*(#.*)?$", doc, re.M)
    plant = re.search(r"^plant:\s*\n(?:[ \t]+.*\n)*?[ \t]+type:\s*['\"]?([A-Za-z0-9_]+)", doc, re.M)
    return (name.group(1) if name else ""), (plant.group(1) if plant else "model35")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    try:
        with h5py.File(a.file, "r") as f:
            if "bode" not in f:
                print(f"{a.file}: error: no /bode group (not written by pztsim bode)", file=sys.stderr)
                return 2
            g = f["bode"]
            lin, sw, m1 = curve(g, "linearized"), curve(g, "sweep"), curve(g, "model1")
            title = dec(g.attrs.get("input", b""))
            out = dec(g.attrs.get("output", b""))
            amp = g.attrs.get("sweep_amplitude_m", float("nan"))
            name, plant = scenario_name_and_plant(dec(f.attrs.get("scenario", b"")))
            if not name:
                name = dec(f.attrs.get("scenario_file", b""))
    except OSError as e:
        print(f"{a.file}: error: {e}", file=sys.stderr)
        return 2
    if lin is None:
        print(f"{a.file}: error: no /bode/linearized", file=sys.stderr)
        return 2
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    if m1 is not None:
        f1, db1, ph1 = m1
        ax1.fill_between(f1, db1 - 1.5, db1 + 1.5, where=f1 <= 2000, color="0.9", label="(1) ± 1.5 dB to 2 kHz")
        ax2.fill_between(f1, ph1 - 15, ph1 + 15, where=f1 <= 1000, color="0.9", label="(1) ± 15° to 1 kHz")
        ax1.semilogx(f1, db1, "k--", lw=1.2, label="model (1)")
        ax2.semilogx(f1, ph1, "k--", lw=1.2, label="model (1)")
    ax1.semilogx(lin[0], lin[1], "C0-", lw=1.5, label=f"{plant}, linearised")
    ax2.semilogx(lin[0], lin[2], "C0-", lw=1.5, label=f"{plant}, linearised")
    if sw is not None:
        lab = f"{plant}, sine sweep ({amp * 1e9:g} nm)"
        ax1.semilogx(sw[0], sw[1], "C3o", ms=4, label=lab)
        ax2.semilogx(sw[0], sw[2], "C3o", ms=4, label=lab)
    ax1.set_ylabel("magnitude [dB]")
    ax2.set_ylabel("phase [deg]")
    ax2.set_xlabel("frequency [Hz]")
    ax1.set_ylim(max(-100, np.min(lin[1]) - 5), np.max(lin[1]) + 10)
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="lower left", fontsize=8)
    ax1.set_title(f"{name}: {title} → {out}", fontsize=9)
    fig.tight_layout()
    fig.savefig(a.output, dpi=120)
    return 0


if __name__ == "__main__":
    sys.exit(main())
