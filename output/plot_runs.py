#!/usr/bin/python3
"""Plot step responses from a pztsim result file (docs/hdf5-format.md).

    /usr/bin/python3 output/plot_runs.py FILE.h5 -o OUT.png [--case NAME]...
        [--controllers a,b] [--all] [--band 30e-9] [--dump-settling CSV]

`pztsim plot FILE.h5 [-o PNG] [--cases NAME...]` runs this script.

One column per case and three rows: position y with the reference r and the
settling band r ± δ (µm), plant input u (µm), and the active level of the NSC
runs; below the position, a strip zooms on the tracking error y − r (nm)
around the band, where the settling time is decided (--no-zoom leaves it out).
NSC level switches (events/t) are dotted vertical lines in the controller's
colour. Each controller has its own colour, line style and marker (markers at
intervals, shifted from one controller to the next), earlier controllers drawn
wider and under later ones: a response that coincides with another (an NSC
that never switches is its LQ level) shows as a dashed line over a solid one.

Under the columns, one panel draws the settling time against the step size
(log axis) for every case of the file that has a step, not only the drawn
columns: the comparison table as a picture, one line with markers per
controller. A run that did not settle is an open marker on the "not settled"
line at the top of the panel, a failed run a × on the "failed" line above it.
--dump-settling writes the points of that panel, read back from what was drawn,
as CSV: controller,case,step_m,kind,settling_time_s (kind settled,
not_settled or failed; settling_time_s empty unless settled).

The title is the scenario's name and description, from the resolved scenario
that the file holds (root attribute `scenario`). Runs are found by their
attributes (controller, case, step_m), never by group names. The band is the
runs' own (metrics/band_m) unless --band is given.

Default cases: those with steps of 500 nm, 5 µm and 10 µm if the file has
them, else the first three. Needs h5py, numpy, matplotlib and yaml (Debian's
python3-h5py, python3-numpy, python3-matplotlib, python3-yaml); runs headless.
Exit status: 0 on success, 1 when the file holds no runs or none matches,
2 for a file that is not a run file, an unknown case or controller, or a bad
option.
"""

import argparse
import csv
import difflib
import math
import os
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")  # headless: no display needed

import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.patches  # noqa: E402,F401
import matplotlib.ticker  # noqa: E402,F401
import matplotlib.transforms  # noqa: E402,F401
import numpy as np  # noqa: E402
import yaml  # noqa: E402

DEFAULT_STEPS_M = (500e-9, 5e-6, 10e-6)
DEFAULT_BAND_M = 30e-9
PROG = "plot_runs.py"

# Per controller, in file order: line style and marker. With the colour (the
# property cycle) and the width (earlier wider) they keep coinciding curves apart.
LINESTYLES = ["-", (0, (5, 2)), (0, (4, 1.5, 1, 1.5)), (0, (1, 1.2)), (0, (7, 2, 1, 2, 1, 2))]
MARKERS = ["o", "s", "^", "D", "v", "P", "X"]
MARKS_PER_LINE = 8  # markers along a response curve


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
        self.band_m = float(m.get("band_m", np.nan))

    @property
    def is_nsc(self):
        return self.controller_type.lower() == "nsc"

    @property
    def has_settled(self):
        return self.status == "ok" and self.settled and math.isfinite(self.settling_time_s)

    def column(self, name):
        return np.asarray(self.group[name][()], dtype=float)

    def events(self):
        if "events" in self.group and "t" in self.group["events"]:
            return np.asarray(self.group["events"]["t"][()], dtype=float)
        return np.zeros(0)


def load_runs(f):
    if "runs" not in f or not isinstance(f["runs"], h5py.Group):
        if "bode" in f:
            die(f"{f.filename} is a frequency-response file of pztsim bode, not a run file of pztsim run "
                "(output/plot_bode.py draws it)", 2)
        die(f"{f.filename} is not a run file of pztsim run: it has no /runs group (docs/hdf5-format.md)", 2)
    runs = []
    for name in f["runs"]:  # creation order when the file tracks it
        g = f["runs"][name]
        if isinstance(g, h5py.Group) and "controller" in g.attrs and "case" in g.attrs:
            runs.append(Run(g))
    return runs


def scenario_of(f):
    """The resolved scenario of the file as a dict ({} when absent or unreadable)."""
    try:
        doc = yaml.safe_load(text(f.attrs.get("scenario", b"")))
    except yaml.YAMLError:
        return {}
    return doc if isinstance(doc, dict) else {}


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


def check_names(kind, asked, known, filename):
    """Exits 2 naming the first unknown name, with "did you mean" or the list."""
    for name in asked:
        if name in known:
            continue
        near = difflib.get_close_matches(name, known, n=1, cutoff=0.6)
        hint = f"; did you mean '{near[0]}'?" if near else ""
        die(f"{filename}: no {kind} '{name}'{hint} ({kind}s: {', '.join(known)})", 2)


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


class Style:
    """Colour, line style, marker and width of each controller (by file order)."""

    def __init__(self, all_ctrls, palette):
        self.index = {c: i for i, c in enumerate(all_ctrls)}
        self.n = len(all_ctrls)
        self.palette = palette

    def colour(self, c):
        return self.palette[self.index[c] % len(self.palette)]

    def ls(self, c):
        return LINESTYLES[self.index[c] % len(LINESTYLES)]

    def marker(self, c):
        return MARKERS[self.index[c] % len(MARKERS)]

    def width(self, c):
        return max(1.1, 2.8 - 0.5 * self.index[c])

    def markevery(self, c):
        """Markers at equal distances along the curve, shifted per controller."""
        gap = 1.0 / MARKS_PER_LINE
        return (gap * (0.25 + 0.5 * self.index[c] / max(1, self.n)), gap)

    def zorder(self, c):
        return 2 + 0.1 * self.index[c]  # later controllers over earlier ones

    def line(self, c, failed=False, scale=1.0, marks=True):
        kw = dict(color=self.colour(c), lw=self.width(c) * scale, zorder=self.zorder(c),
                  ls="--" if failed else self.ls(c))
        if marks:
            kw.update(marker=self.marker(c), markevery=self.markevery(c), ms=4.5,
                      markerfacecolor="white", markeredgewidth=1.1)
        return kw

    def handle(self, c):
        return plt.Line2D([], [], color=self.colour(c), lw=self.width(c), ls=self.ls(c),
                          marker=self.marker(c), ms=5.5, markerfacecolor="white", markeredgewidth=1.1)


def settling_panel(ax, runs, controllers, style, fig):
    """Settling time against |step| per controller. Returns the drawn artists,
    each with the list of case names of its points (None at a NaN break)."""
    cases = unique(r.case for r in runs if r.step_m != 0)
    step_of = {}
    for r in runs:
        step_of.setdefault(r.case, r.step_m)
    cases.sort(key=lambda c: abs(step_of[c]))  # along the axis
    settled_ts = [r.settling_time_s * 1e3 for r in runs if r.has_settled and r.step_m != 0]
    top = max(settled_ts) if settled_ts else 1.0
    y_ns, y_fail = 1.12 * top, 1.24 * top  # ms: the lines of the runs without a time
    artists = []
    any_ns = any_fail = False
    n = len(controllers)
    for k, ctrl in enumerate(controllers):
        by_case = {r.case: r for r in runs if r.controller == ctrl}
        # Coinciding points stay apart: each controller is shifted sideways by a
        # few points on the page (the data keep the true step).
        dx = 4.0 * (k - (n - 1) / 2)
        shift = matplotlib.transforms.offset_copy(ax.transData, fig=fig, x=dx, y=0, units="points")
        xs, ys, names = [], [], []
        ns, fail = ([], [], []), ([], [], [])
        for case in cases:
            r = by_case.get(case)
            if r is None:
                continue
            x = abs(r.step_m) * 1e6
            if r.has_settled:
                xs.append(x)
                ys.append(r.settling_time_s * 1e3)
                names.append(case)
                continue
            xs.append(np.nan)  # the line does not join across a run without a time
            ys.append(np.nan)
            names.append(None)
            target = ns if r.status == "ok" else fail
            target[0].append(x)
            target[1].append(y_ns if r.status == "ok" else y_fail)
            target[2].append(case)
        c = style.colour(ctrl)
        ln, = ax.plot(xs, ys, color=c, ls=style.ls(ctrl), lw=style.width(ctrl) * 0.8, marker=style.marker(ctrl),
                      ms=max(4.0, 7.5 - 0.8 * k), zorder=style.zorder(ctrl), transform=shift)
        artists.append((ctrl, "settled", ln, names))
        if ns[0]:
            any_ns = True
            a, = ax.plot(ns[0], ns[1], ls="none", marker=style.marker(ctrl), ms=max(4.5, 8 - 0.8 * k), color=c,
                         markerfacecolor="none", markeredgewidth=1.4, zorder=style.zorder(ctrl) + 1,
                         transform=shift, clip_on=False)
            artists.append((ctrl, "not_settled", a, ns[2]))
        if fail[0]:
            any_fail = True
            a, = ax.plot(fail[0], fail[1], ls="none", marker="x", ms=8, color=c, markeredgewidth=1.8,
                         zorder=style.zorder(ctrl) + 1, transform=shift, clip_on=False)
            artists.append((ctrl, "failed", a, fail[2]))

    ax.set_xscale("log")
    steps = sorted({abs(step_of[c]) for c in cases})
    if steps:
        ax.set_xticks([s * 1e6 for s in steps])
        ax.set_xticklabels([format_step(s) for s in steps], fontsize=8.5)
        ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        lo, hi = steps[0] * 1e6, steps[-1] * 1e6
        ax.set_xlim(lo / 1.35, hi * 1.35)
    ax.set_ylim(0, (y_fail if any_fail else y_ns if any_ns else top) * 1.06)
    # The lines of the runs without a time are labelled on the axis, above the
    # ticks of the settling times.
    ticks = [t for t in matplotlib.ticker.MaxNLocator(nbins=6).tick_values(0, top) if 0 <= t <= top * 1.02]
    labels = [f"{t:g}" for t in ticks]
    for used, y, label in ((any_ns, y_ns, "not settled"), (any_fail, y_fail, "failed")):
        if used:
            ax.axhline(y, color="0.6", ls=":", lw=0.9, zorder=1)
            ticks.append(y)
            labels.append(label)
    ax.set_yticks(ticks)
    ax.set_yticklabels(labels)
    ax.set_xlabel("step size |s| (log scale)")
    ax.set_ylabel("settling time ts [ms]")
    ax.set_title("settling time against step size, every case of the file "
                 f"(open marker: not settled{'; ×: failed' if any_fail else ''})", fontsize=9.5)
    ax.grid(True, color="0.9", lw=0.6)
    return artists


def dump_settling(artists, path):
    """Writes the settling panel's points, read back from the drawn artists."""
    rows = []
    for ctrl, kind, artist, names in artists:
        for x, y, case in zip(artist.get_xdata(), artist.get_ydata(), names):
            if case is None or not (math.isfinite(x) and math.isfinite(y)):
                continue
            rows.append([ctrl, case, repr(float(x) * 1e-6), kind, repr(float(y) * 1e-3) if kind == "settled" else ""])
    out = sys.stdout if path == "-" else open(path, "w", newline="", encoding="utf-8")
    try:
        w = csv.writer(out, lineterminator="\n")
        w.writerow(["controller", "case", "step_m", "kind", "settling_time_s"])
        w.writerows(rows)
    finally:
        if out is not sys.stdout:
            out.close()


def plot(runs, cases, controllers, style, band_m, title, ts_runs, zoom=True):
    """The figure: per case a column; rows y (+ optional error zoom), u, level;
    under them the settling time against the step size (ts_runs: every case)."""
    ncol = len(cases)
    ratios = [3, 1.3, 2, 1.1] if zoom else [3, 2, 1.1]
    nrow = len(ratios)
    width = max(7.0, (4.8 if ncol <= 4 else 4.0) * ncol + 0.8)
    height = (9.6 if zoom else 8.4) + 3.6
    fig = plt.figure(figsize=(width, height))
    # Margins in inches, turned into figure fractions: the title on top, the
    # column titles (up to three lines), the two legend rows at the bottom.
    fit = max(1, int(width / 2.4))  # legend entries per line that fit the width
    n_marks = 3 + any(r.is_nsc for r in runs) + any(r.status != "ok" for r in runs)
    legend_lines = -(-len(controllers) // min(fit + 1, len(controllers))) + -(-n_marks // min(fit, n_marks))
    title_in = 0.15 + 0.2 * (title.count("\n") + 1)
    head_in = 0.2 + 0.16 * 3
    gs = fig.add_gridspec(nrow + 2, ncol, height_ratios=ratios + [0.75, 3.2],
                          left=1.1 / width, right=1 - 0.2 / width, wspace=0.22, hspace=0.14,
                          top=1 - (title_in + head_in) / height, bottom=(0.8 + 0.24 * legend_lines) / height)
    axes = [[None] * ncol for _ in range(nrow)]
    for j in range(ncol):
        for i in range(nrow):
            axes[i][j] = fig.add_subplot(gs[i, j], sharex=axes[0][j] if i > 0 else None)
            if i < nrow - 1:
                axes[i][j].tick_params(labelbottom=False)
    ax_ts = fig.add_subplot(gs[nrow + 1, :])

    any_failed = any(r.status != "ok" for r in runs)
    any_nsc = any(r.is_nsc for r in runs)
    for j, case in enumerate(cases):
        col = [axes[i][j] for i in range(nrow)]
        ax_y, ax_u, ax_m = col[0], col[-2], col[-1]
        ax_e = col[1] if zoom else None
        case_runs = [r for r in runs if r.case == case]
        step = case_runs[0].step_m
        failed, ts_notes = [], []
        top_level = 1.0
        for ctrl in controllers:
            for r in (r for r in case_runs if r.controller == ctrl):
                c = style.colour(ctrl)
                t = r.column("t") * 1e3
                if r.status != "ok":
                    failed.append(ctrl)
                if t.size == 0:
                    continue
                bad = r.status != "ok"
                y = r.column("y")
                ax_y.plot(t, y * 1e6, **style.line(ctrl, bad))
                ax_u.plot(t, r.column("u") * 1e6, **style.line(ctrl, bad, 0.85))
                if ax_e is not None:
                    ax_e.plot(t, (y - r.column("r")) * 1e9, **style.line(ctrl, bad, 0.8, marks=False))
                if bad:  # where the failed run stopped
                    ax_y.plot([t[-1]], [y[-1] * 1e6], marker="X", color=c, ms=8, ls="none")
                if r.is_nsc:
                    mode = r.column("mode")
                    ax_m.step(t, mode, where="post", **style.line(ctrl, bad, 0.9, marks=False))
                    top_level = max(top_level, float(np.nanmax(mode)) if mode.size else 0.0)
                for te in r.events() * 1e3:
                    for ax in col:
                        ax.axvline(te, color=c, ls=":", lw=1.0, alpha=0.8)
                if r.status == "ok":
                    if r.has_settled:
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
            ax_y.plot(ref.column("t") * 1e3, ref.column("r") * 1e6, color="0.35", ls="--", lw=0.9, zorder=1.5)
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

    artists = settling_panel(ax_ts, ts_runs, controllers, style, fig)

    # Two legend rows: the controllers, then the marks.
    ctrl_handles = [style.handle(c) for c in controllers]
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
    line_h = 0.24 / fig.get_figheight()  # one legend line, in figure fractions
    rows_m = -(-len(mark_labels) // min(fit, len(mark_labels)))
    fig.legend(mark_handles, mark_labels, loc="lower center", ncol=min(fit, len(mark_labels)),
               frameon=False, fontsize=9, bbox_to_anchor=(0.5, 0.0))
    fig.legend(ctrl_handles, list(controllers), loc="lower center",
               ncol=min(fit + 1, len(controllers)), frameon=False, fontsize=10,
               bbox_to_anchor=(0.5, line_h * rows_m + 0.004))
    fig.suptitle(title, fontsize=11.5, y=1 - 0.08 / height, va="top")
    return fig, artists


def make_title(f, filename, width_in):
    """Scenario name: description (wrapped to the figure), then file and version."""
    doc = scenario_of(f)
    name = str(doc.get("name") or "")
    description = " ".join(str(doc.get("description") or "").split())
    scen = text(f.attrs.get("scenario_file", b"")) or os.path.basename(filename)
    version = text(f.attrs.get("software_version", b""))
    head = (f"{name}: {description}" if description else name) or os.path.basename(scen)
    chars = max(40, int(width_in * 11))  # ≈ characters per line at this font size
    source = os.path.basename(scen) + (f", pztsim {version}" if version else "")
    return textwrap.fill(head, chars) + f"\n({source})"


def main(argv=None):
    global PROG
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("file", help="pztsim HDF5 result file")
    p.add_argument("-o", "--output", required=True, help="output image (PNG, PDF, SVG…)")
    p.add_argument("--case", action="append", metavar="NAME",
                   help="case to draw (repeat or comma-separate; default: 500 nm, 5 µm, 10 µm steps)")
    p.add_argument("--controllers", action="append", metavar="A,B",
                   help="controllers to draw, in this order (default: all, in file order)")
    p.add_argument("--all", action="store_true", help="draw every case")
    p.add_argument("--band", type=float, default=None, metavar="M",
                   help="settling band δ in m (default: the runs' metrics/band_m, else 30e-9)")
    p.add_argument("--no-zoom", action="store_true",
                   help="leave out the strip with the tracking error y − r around the band")
    p.add_argument("--dump-settling", metavar="CSV",
                   help="also write the points of the settling-time panel as CSV ('-': stdout)")
    p.add_argument("--dpi", type=int, default=130)
    p.add_argument("--prog", help=argparse.SUPPRESS)  # the name in error messages (pztsim plot)
    args = p.parse_args(argv)
    if args.prog:
        PROG = args.prog

    if not os.path.isfile(args.file):
        die(f"{args.file}: no such file", 2)
    try:
        f = h5py.File(args.file, "r")
    except OSError as e:
        die(f"{args.file} is not a run file of pztsim run: cannot open it as HDF5 ({e})", 2)

    with f:
        runs = load_runs(f)
        all_cases = unique(r.case for r in runs)
        all_ctrls = unique(r.controller for r in runs)
        if not runs:
            die(f"{args.file}: the file holds no runs", 1)

        controllers = split_list(args.controllers) or all_ctrls
        check_names("controller", controllers, all_ctrls, args.file)

        if args.all:
            cases = all_cases
        elif args.case:
            cases = split_list(args.case)
            check_names("case", cases, all_cases, args.file)
        else:
            cases = default_cases(runs)
        selected = [r for r in runs if r.case in cases and r.controller in controllers]
        cases = [c for c in cases if any(r.case == c for r in selected)]
        if not selected:
            die(f"no runs match the selection in {args.file} (cases: {', '.join(all_cases)}; "
                f"controllers: {', '.join(all_ctrls)})", 1)

        band = args.band
        if band is None:
            band = next((r.band_m for r in runs if math.isfinite(r.band_m) and r.band_m > 0), DEFAULT_BAND_M)
        palette = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        style = Style(all_ctrls, palette)
        width = max(7.0, (4.8 if len(cases) <= 4 else 4.0) * len(cases) + 0.8)
        title = make_title(f, args.file, width)
        ts_runs = [r for r in runs if r.controller in controllers]
        fig, artists = plot(selected, cases, controllers, style, band, title, ts_runs, zoom=not args.no_zoom)
        try:
            fig.savefig(args.output, dpi=args.dpi)
        except OSError as e:
            die(f"cannot write {args.output}: {e}", 2)
        if args.dump_settling:
            try:
                dump_settling(artists, args.dump_settling)
            except OSError as e:
                die(f"cannot write {args.dump_settling}: {e}", 2)
    if args.dump_settling != "-":
        print(f"wrote {args.output} ({len(cases)} case(s), {len(controllers)} controller(s))")
    return 0


if __name__ == "__main__":
    sys.exit(main())
