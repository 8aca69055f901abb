#!/usr/bin/python3
"""Plot step responses from a pztsim result file (docs/hdf5-format.md).

    /usr/bin/python3 output/plot_runs.py FILE.h5 -o OUT.png [--case NAME]...
        [--controllers a,b] [--all] [--band 30e-9]

One column per case and three rows: position y with the reference r and the
settling band r ± δ (µm), plant input u (µm), and the active level of the NSC
runs; below the position, a strip zooms on the tracking error y − r (nm)
around the band, where the settling time is decided (--no-zoom leaves it out). NSC level switches (events/t) are dotted vertical lines in the
controller's colour. Runs are found by their attributes (controller, case,
step_m), never by group names.

Default cases: those with steps of 500 nm, 5 µm and 10 µm if the file has
them, else the first three. Needs h5py, numpy and matplotlib (Debian's
python3-h5py, python3-numpy, python3-matplotlib); runs headless.
Exit status: 0 on success, 1 when no run matches, 2 for a bad file or option.
"""

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")  # headless: no display needed

import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.patches  # noqa: E402,F401
import matplotlib.ticker  # noqa: E402,F401
import numpy as np  # noqa: E402

DEFAULT_STEPS_M = (500e-9, 5e-6, 10e-6)
PROG = "plot_runs.py"


def die(message, status):
    print(f"{PROG}: error: {message}", file=sys.stderr)
    sys.exit(status)


def text(value):
    """An HDF5 string attribute (fixed-length bytes or str) as str."""
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        return text(value[()])
    return str(value)


class Run:
    """One run of the file, with its attributes; arrays are read on demand."""

    def __init__(self, group):
        a = group.attrs
        self.group = group
        self.controller = text(a["controller"])
        self.controller_type = text(a.get("controller_type", b""))
        self.case = text(a["case"])
        self.step_m = float(a["step_m"])
        self.status = text(a.get("status", b"ok"))
        self.message = text(a.get("message", b""))
        m = group["metrics"].attrs if "metrics" in group else {}
        self.settled = bool(m.get("settled", 0))
        self.settling_time_s = float(m.get("settling_time_s", np.nan))

    @property
    def is_nsc(self):
        return self.controller_type.lower() == "nsc"

    def column(self, name):
        return np.asarray(self.group[name][()], dtype=float)

    def events(self):
        if "events" in self.group and "t" in self.group["events"]:
            return np.asarray(self.group["events"]["t"][()], dtype=float)
        return np.zeros(0)


def load_runs(f):
    if "runs" not in f or not isinstance(f["runs"], h5py.Group):
        die(f"{f.filename}: no /runs group (not a pztsim result file?)", 2)
    runs = []
    for name in f["runs"]:  # creation order when the file tracks it
        g = f["runs"][name]
        if isinstance(g, h5py.Group) and "controller" in g.attrs and "case" in g.attrs:
            runs.append(Run(g))
    return runs


def unique(seq):
    seen, out = set(), []
    for x in seq:
        if x not in seen:
            seen.add(x)
            out.append(x)
    return out


def split_list(values):
    out = []
    for v in values or []:
        out.extend(s.strip() for s in v.split(",") if s.strip())
    return out


def default_cases(runs):
    cases = unique(r.case for r in runs)
    step_of = {}
    for r in runs:
        step_of.setdefault(r.case, r.step_m)
    chosen = []
    for target in DEFAULT_STEPS_M:
        for c in cases:
            if abs(step_of[c] - target) <= 1e-6 * target and c not in chosen:
                chosen.append(c)
                break
    return chosen or cases[:3]


def format_step(step_m):
    a = abs(step_m)
    if a >= 1e-6:
        return f"{step_m * 1e6:g} µm"
    return f"{step_m * 1e9:g} nm"


def plot(runs, cases, controllers, colours, band_m, title, zoom=True):
    """The figure: per case a column; rows y (+ optional error zoom), u, level."""
    ncol = len(cases)
    ratios = [3, 1.3, 2, 1.1] if zoom else [3, 2, 1.1]
    width = max(7.0, (4.8 if ncol <= 4 else 4.0) * ncol + 0.8)
    fig, axes = plt.subplots(
        len(ratios), ncol, figsize=(width, 9.6 if zoom else 8.4), squeeze=False,
        sharex="col", gridspec_kw={"height_ratios": ratios},
    )
    # Earlier controllers are drawn wider, so that identical responses (an NSC
    # that never switches is its LQ level) stay visible under later ones.
    widths = {c: max(1.1, 2.6 - 0.45 * i) for i, c in enumerate(controllers)}
    any_failed = any(r.status != "ok" for r in runs)
    any_nsc = any(r.is_nsc for r in runs)
    for j, case in enumerate(cases):
        col = [axes[i][j] for i in range(len(ratios))]
        ax_y, ax_u, ax_m = col[0], col[-2], col[-1]
        ax_e = col[1] if zoom else None
        case_runs = [r for r in runs if r.case == case]
        step = case_runs[0].step_m
        failed, ts_notes = [], []
        top_level = 1.0
        for ctrl in controllers:
            for r in (r for r in case_runs if r.controller == ctrl):
                c = colours[ctrl]
                t = r.column("t") * 1e3
                if r.status != "ok":
                    failed.append(ctrl)
                if t.size == 0:
                    continue
                style = "-" if r.status == "ok" else "--"
                y = r.column("y")
                lw = widths[ctrl]
                ax_y.plot(t, y * 1e6, style, color=c, lw=lw)
                ax_u.plot(t, r.column("u") * 1e6, style, color=c, lw=lw * 0.85)
                if ax_e is not None:
                    ax_e.plot(t, (y - r.column("r")) * 1e9, style, color=c, lw=lw * 0.8)
                if r.status != "ok":  # where the failed run stopped
                    ax_y.plot([t[-1]], [y[-1] * 1e6], marker="X", color=c, ms=8, ls="none")
                if r.is_nsc:
                    mode = r.column("mode")
                    ax_m.step(t, mode, where="post", color=c, lw=lw * 0.9)
                    top_level = max(top_level, float(np.nanmax(mode)) if mode.size else 0.0)
                for te in r.events() * 1e3:
                    for ax in col:
                        ax.axvline(te, color=c, ls=":", lw=1.0, alpha=0.8)
                if r.status == "ok":
                    if r.settled and np.isfinite(r.settling_time_s):
                        ts_ms = r.settling_time_s * 1e3
                        ax_y.plot([ts_ms], [step * 1e6], marker="v", color=c, ms=6, ls="none")
                        if ax_e is not None:
                            ax_e.plot([ts_ms], [np.sign(step) * band_m * 1e9 if step else band_m * 1e9],
                                      marker="v", color=c, ms=5, ls="none")
                        ts_notes.append(f"{ctrl} {ts_ms:.3f}")
                    else:
                        ts_notes.append(f"{ctrl} \u2014")
        # reference: one dashed grey line (all runs of a case share it)
        ref = next((r for r in case_runs if r.column("t").size > 0), None)
        if ref is not None:
            ax_y.plot(ref.column("t") * 1e3, ref.column("r") * 1e6, color="0.35", ls="--", lw=0.9)
        ax_y.axhspan((step - band_m) * 1e6, (step + band_m) * 1e6, color="0.55", alpha=0.25, lw=0)

        head = f"{case}  (step {format_step(step)})"
        if ts_notes:
            head += "\nts [ms]: " + ", ".join(ts_notes)
        if failed:
            head += "\nfailed: " + ", ".join(failed)
        ax_y.set_title(head, fontsize=9.5)
        if ax_e is not None:
            ax_e.axhspan(-band_m * 1e9, band_m * 1e9, color="0.55", alpha=0.25, lw=0)
            ax_e.axhline(0, color="0.35", ls="--", lw=0.8)
            ax_e.set_ylim(-5 * band_m * 1e9, 5 * band_m * 1e9)
        ax_m.set_xlabel("time [ms]")
        if j == 0:
            ax_y.set_ylabel("position y, reference r [µm]")
            if ax_e is not None:
                ax_e.set_ylabel("y − r [nm]\n(zoom)")
            ax_u.set_ylabel("plant input u [µm]")
            ax_m.set_ylabel("NSC level i")
        if not any(r.is_nsc for r in case_runs if r.controller in controllers):
            ax_m.text(0.5, 0.5, "no NSC run", transform=ax_m.transAxes, ha="center", va="center",
                      color="0.5", fontsize=9)
        ax_m.set_ylim(-0.3, top_level + 0.3)
        ax_m.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True, min_n_ticks=2))
        for ax in col:
            ax.grid(True, color="0.9", lw=0.6)
            ax.margins(x=0)

    # Two legend rows: the controllers, then the marks.
    ctrl_handles = [plt.Line2D([], [], color=colours[c], lw=2.0) for c in controllers]
    mark_handles = [plt.Line2D([], [], color="0.35", ls="--", lw=0.9),
                    matplotlib.patches.Patch(color="0.55", alpha=0.25),
                    plt.Line2D([], [], color="0.3", marker="v", ls="none")]
    mark_labels = ["reference r", f"band r ± {band_m * 1e9:g} nm", "settling time ts (— not settled)"]
    if any_nsc:
        mark_handles.append(plt.Line2D([], [], color="0.3", ls=":", lw=1.0))
        mark_labels.append("NSC level switch")
    if any_failed:
        mark_handles.append(plt.Line2D([], [], color="0.3", marker="X", ls="none"))
        mark_labels.append("failed run: dashed, stops at ×")
    fit = max(1, int(width / 2.4))  # entries per legend line that fit the width
    rows_c = -(-len(controllers) // min(fit + 1, len(controllers)))
    rows_m = -(-len(mark_labels) // min(fit, len(mark_labels)))
    line_h = 0.22 / fig.get_figheight()  # one legend line, in figure fractions
    fig.legend(mark_handles, mark_labels, loc="lower center", ncol=min(fit, len(mark_labels)),
               frameon=False, fontsize=9, bbox_to_anchor=(0.5, 0.0))
    fig.legend(ctrl_handles, list(controllers), loc="lower center",
               ncol=min(fit + 1, len(controllers)), frameon=False, fontsize=10,
               bbox_to_anchor=(0.5, line_h * rows_m + 0.005))
    lines = rows_c + rows_m
    fig.suptitle(title, fontsize=12)
    fig.tight_layout(rect=(0, line_h * lines + 0.02, 1, 0.98))
    return fig


def main(argv=None):
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("file", help="pztsim HDF5 result file")
    p.add_argument("-o", "--output", required=True, help="output image (PNG, PDF, SVG…)")
    p.add_argument("--case", action="append", metavar="NAME",
                   help="case to draw (repeat or comma-separate; default: 500 nm, 5 µm, 10 µm steps)")
    p.add_argument("--controllers", action="append", metavar="A,B",
                   help="controllers to draw, in this order (default: all, in file order)")
    p.add_argument("--all", action="store_true", help="draw every case")
    p.add_argument("--band", type=float, default=30e-9, metavar="M",
                   help="settling band δ in m (default 30e-9)")
    p.add_argument("--no-zoom", action="store_true",
                   help="leave out the strip with the tracking error y − r around the band")
    p.add_argument("--dpi", type=int, default=130)
    args = p.parse_args(argv)

    if not os.path.isfile(args.file):
        die(f"{args.file}: no such file", 2)
    try:
        f = h5py.File(args.file, "r")
    except OSError as e:
        die(f"{args.file}: cannot open as HDF5: {e}", 2)

    with f:
        runs = load_runs(f)
        all_cases = unique(r.case for r in runs)
        all_ctrls = unique(r.controller for r in runs)
        if not runs:
            die(f"{args.file}: the file holds no runs", 1)

        controllers = split_list(args.controllers) or all_ctrls
        unknown = [c for c in controllers if c not in all_ctrls]
        if unknown:
            die(f"no runs of controller(s) {', '.join(unknown)} in {args.file}; "
                f"it has: {', '.join(all_ctrls)}", 1)

        if args.all:
            cases = all_cases
        elif args.case:
            cases = split_list(args.case)
            unknown = [c for c in cases if c not in all_cases]
            if unknown:
                die(f"no case(s) {', '.join(unknown)} in {args.file}; it has: {', '.join(all_cases)}", 1)
        else:
            cases = default_cases(runs)
        selected = [r for r in runs if r.case in cases and r.controller in controllers]
        cases = [c for c in cases if any(r.case == c for r in selected)]
        if not selected:
            die(f"no runs match the selection in {args.file} (cases: {', '.join(all_cases)}; "
                f"controllers: {', '.join(all_ctrls)})", 1)

        palette = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        colours = {c: palette[i % len(palette)] for i, c in enumerate(all_ctrls)}

        scen = text(f.attrs.get("scenario_file", b"")) or os.path.basename(args.file)
        version = text(f.attrs.get("software_version", b""))
        title = os.path.basename(scen) + (f"  (pztsim {version})" if version else "")
        fig = plot(selected, cases, controllers, colours, args.band, title, zoom=not args.no_zoom)
        try:
            fig.savefig(args.output, dpi=args.dpi)
        except OSError as e:
            die(f"cannot write {args.output}: {e}", 2)
    print(f"wrote {args.output} ({len(cases)} case(s), {len(controllers)} controller(s))")
    return 0


if __name__ == "__main__":
    sys.exit(main())
