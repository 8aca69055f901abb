#!/usr/bin/python3
"""Plot the responses of the runs of a pztsim result file (docs/hdf5-format.md).

    /usr/bin/python3 output/plot_runs.py FILE.h5 -o OUT.png [--case NAME]...
        [--controllers a,b] [--all] [--band 30e-9] [--dump-settling CSV]
        [--dump-segments CSV] [--dump-titles CSV]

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

A column's title names its case and what the case is: "step 500 nm",
"staircase 5 stairs", "triangle 10 µm 100 Hz", "sine 1 µm 200 Hz" (the
parameters from the resolved scenario of the file, else from the run's segment
table), then the settling times of a step per controller, the stairs settled of
a staircase, the worst rms tracking error of a triangle's lines, the gain and
phase of a sine. In a column of a case beyond a step the band follows r, the
segment boundaries are light grey lines, the markers on y are the settling
times of the stairs, and the error strip of a triangle or sine is widened to
show the peak error of its measured windows.

Under the columns, one panel draws the settling time against the step size
(log axis) for every case of the file that has a step, not only the drawn
columns: the comparison table as a picture, one line with markers per
controller. A run that did not settle is an open marker on the "not settled"
line at the top of the panel, a failed run a × on the "failed" line above it.
--dump-settling writes the points of that panel, read back from what was drawn,
as CSV: controller,case,step_m,kind,settling_time_s (kind settled,
not_settled or failed; settling_time_s empty unless settled).

For the cases beyond a step (staircase, triangle, sine: a /runs/<id>/segments
table each), a panel of their per-segment metrics (output/segment_metrics.hpp),
every such case of the file, its segments side by side along the x axis: the
settling time of each stair (from the stair's start) per controller, a stair
that has not settled by its end an open marker on the "not settled" line; and,
beside it when the file has both, the rms (filled markers, the controller's
line) and peak (open markers, dotted) tracking error of each trace, retrace
and sine over its measured window (a log axis when they differ more than
20-fold), with the gain and phase of each sine as text at its top left. A failed run's segments are × on a "failed" line. A
file of steps only has the settling-time panel, a file without steps the
segment panel only, a file with both the two, one under the other.
--dump-segments writes the points of the segment panel, read back from what was
drawn, as CSV: controller,case,case_type,segment,kind,quantity,status,value
(quantity settling_time_s, rms_error or peak_error, or gain and phase_deg, the
values of the sine's text; status settled, not_settled, failed, ok or text;
value in s, m, 1 or degrees, empty for not_settled and failed).
--dump-titles writes the first line of each column's title, read from the
figure, as CSV: case,title.

The title is the scenario's name and description, from the resolved scenario
that the file holds (root attribute `scenario`). Runs are found by their
attributes (controller, case, step_m, case_type), never by group names. The band is the
runs' own (metrics/band_m) unless --band is given.

Default cases: those with steps of 500 nm, 5 µm and 10 µm if the file has
them, else its first three steps; then the first case of each type beyond a
step (a file without steps: its first three cases). --case picks any case by
name, a step or not. Needs h5py, numpy, matplotlib and yaml (Debian's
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
        self.case_type = text(a.get("case_type", b"step")) or "step"
        self._segments = None

    @property
    def is_step(self):
        return self.case_type == "step"

    def segments(self):
        """The run's segment table (docs/hdf5-format.md) as a list of dicts, one per
        segment in time order (empty for a step case)."""
        if self._segments is None:
            self._segments = []
            g = self.group.get("segments")
            if isinstance(g, h5py.Group) and "index" in g:
                kinds = [text(k) for k in np.atleast_1d(g.attrs.get("kinds", []))]
                cols = {name: np.atleast_1d(g[name][()]) for name in g if isinstance(g[name], h5py.Dataset)}
                for i in range(len(cols["index"])):
                    seg = {name: float(v[i]) for name, v in cols.items()}
                    seg["index"] = int(cols["index"][i])
                    seg["settled"] = bool(cols["settled"][i]) if "settled" in cols else False
                    seg["kind"] = kinds[i] if i < len(kinds) else ""
                    self._segments.append(seg)
        return self._segments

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
    """The steps of 500 nm, 5 µm and 10 µm if the file has them, else its first three
    steps; then the cases beyond a step: all of them up to three in a file without
    steps, else the first of each case type."""
    cases = unique(r.case for r in runs)
    step_of, type_of = {}, {}
    for r in runs:
        step_of.setdefault(r.case, r.step_m)
        type_of.setdefault(r.case, r.case_type)
    steps = [c for c in cases if type_of[c] == "step"]
    others = [c for c in cases if type_of[c] != "step"]
    chosen = []
    for target in DEFAULT_STEPS_M:
        for c in steps:
            if abs(step_of[c] - target) <= 1e-6 * target and c not in chosen:
                chosen.append(c)
                break
    chosen = chosen or steps[:3]
    if not chosen:
        return others[:3]
    first_of_type = {}
    for c in others:
        first_of_type.setdefault(type_of[c], c)
    return chosen + [c for c in others if first_of_type[type_of[c]] == c]


def format_step(step_m):
    a = abs(step_m)
    if a >= 1e-6:
        return f"{step_m * 1e6:g} µm"
    return f"{step_m * 1e9:g} nm"


def format_hz(f_hz):
    if abs(f_hz) >= 1e3:
        return f"{f_hz * 1e-3:g} kHz"
    return f"{f_hz:g} Hz"


def case_specs(f):
    """The cases of the resolved scenario of the file, by name ({} when absent)."""
    cases = scenario_of(f).get("cases")
    out = {}
    for k in cases if isinstance(cases, list) else []:
        if isinstance(k, dict) and "name" in k:
            out[str(k["name"])] = k
    return out


def spec_number(spec, key):
    try:
        v = float(spec.get(key))
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def case_label(run, spec):
    """What a case is, for its column title: "step 500 nm", "staircase 5 stairs",
    "triangle 10 µm 100 Hz", "sine 1 µm 200 Hz". The parameters are the resolved
    scenario's (`spec`), else what the run's segment table tells."""
    if run.is_step:
        return f"step {format_step(run.step_m)}"
    segs = run.segments()
    if run.case_type == "staircase":
        levels = spec.get("levels")
        n = len(levels) if isinstance(levels, list) else len(segs)
        return f"staircase {n} stair{'' if n == 1 else 's'}"
    amp = spec_number(spec, "amplitude")
    if run.case_type == "triangle":
        rate = spec_number(spec, "line_rate")
        if amp is None and segs:
            amp = max(abs(s["r_to"] - s["r_from"]) for s in segs)
        if rate is None and segs and segs[0]["t_end"] > segs[0]["t_start"]:
            rate = 0.5 / (segs[0]["t_end"] - segs[0]["t_start"])
    else:
        rate = spec_number(spec, "frequency")
        if amp is None and segs:
            amp = segs[0]["r_to"]
    words = [run.case_type]
    if amp is not None:
        words.append(format_step(amp))
    if rate is not None:
        words.append(format_hz(rate))
    return " ".join(words)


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


def settling_panel(ax, runs, controllers, style, fig, which="every case of the file"):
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
    ax.set_title(f"settling time against step size, {which} "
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


def _segment_positions(runs, case_types):
    """x positions of the segments of the cases of these types, case after case with
    a gap of one between cases: ({(case, index): x}, [(case, x_first, x_last)], the
    reference run of each case)."""
    cases = unique(r.case for r in runs if r.case_type in case_types)
    pos, groups, ref_of = {}, [], {}
    x = 0.0
    for case in cases:
        of_case = [r for r in runs if r.case == case]
        ref = max(of_case, key=lambda r: len(r.segments()))  # a failed run may have fewer
        ref_of[case] = ref
        if not ref.segments():
            continue
        first = x
        for seg in ref.segments():
            pos[(case, seg["index"])] = x
            x += 1.0
        groups.append((case, first, x - 1.0))
        x += 1.0
    return pos, groups, ref_of


def _label_groups(ax, groups, ref_of, tick_label):
    """Ticks per segment, the case name under each group of segments, light lines
    between the groups."""
    ticks, labels = [], []
    for case, first, last in groups:
        for k, seg in enumerate(ref_of[case].segments()):
            ticks.append(first + k)
            labels.append(tick_label(seg))
    ax.set_xticks(ticks)
    ax.set_xticklabels(labels, fontsize=7.5)
    ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    below = matplotlib.transforms.blended_transform_factory(ax.transData, ax.transAxes)
    for n, (case, first, last) in enumerate(groups):
        ax.text((first + last) / 2, -0.2, case, transform=below, ha="center", va="top", fontsize=8.5,
                color="0.2")
        if n > 0:
            ax.axvline(first - 1.0, color="0.8", lw=0.8, zorder=1)
    if groups:
        ax.set_xlim(groups[0][1] - 0.6, groups[-1][2] + 0.6)


def _no_value_lines(ax, top, any_ns, any_fail, ns_label):
    """y ticks of the values and, above them, the lines of the points without a value."""
    y_ns, y_fail = 1.12 * top, 1.24 * top
    ax.set_ylim(0, (y_fail if any_fail else y_ns if any_ns else top) * 1.06)
    ticks = [t for t in matplotlib.ticker.MaxNLocator(nbins=6).tick_values(0, top) if 0 <= t <= top * 1.02]
    labels = [f"{t:g}" for t in ticks]
    for used, y, label in ((any_ns, y_ns, ns_label), (any_fail, y_fail, "failed")):
        if used:
            ax.axhline(y, color="0.6", ls=":", lw=0.9, zorder=1)
            ticks.append(y)
            labels.append(label)
    ax.set_yticks(ticks)
    ax.set_yticklabels(labels)


def _segment_points(groups, runs, ctrl, pos):
    """Per case of `groups`, the segments of `ctrl`'s runs that have a place on the
    panel's axis (`pos`), as (x, key, run, segment), key = (case, case type, segment
    index, kind): the points of one line, which breaks between cases."""
    for case, _, _ in groups:
        points = []
        for r in (r for r in runs if r.case == case and r.controller == ctrl):
            for seg in r.segments():
                x = pos.get((case, seg["index"]))
                if x is not None:
                    points.append((x, (case, r.case_type, seg["index"], seg["kind"]), r, seg))
        yield points


def stair_panel(ax, runs, controllers, style, fig):
    """Settling time of every stair of every staircase case, per controller. Returns
    the drawn artists as (controller, quantity, status, artist, keys), keys aligned
    with the artist's points: (case, case_type, segment, kind), None at a NaN break."""
    pos, groups, ref_of = _segment_positions(runs, ("staircase",))
    values = [s["settling_time_s"] * 1e3 for r in runs if r.case_type == "staircase" for s in r.segments()
              if r.status == "ok" and s["settled"] and math.isfinite(s["settling_time_s"])]
    top = max(values) if values else 1.0
    y_ns, y_fail = 1.12 * top, 1.24 * top
    artists = []
    any_ns = any_fail = False
    n = len(controllers)
    for k, ctrl in enumerate(controllers):
        dx = 4.0 * (k - (n - 1) / 2)
        shift = matplotlib.transforms.offset_copy(ax.transData, fig=fig, x=dx, y=0, units="points")
        xs, ys, keys = [], [], []
        ns, fail = ([], [], []), ([], [], [])
        for points in _segment_points(groups, runs, ctrl, pos):
            for x, key, r, seg in points:
                if r.status == "ok" and seg["settled"] and math.isfinite(seg["settling_time_s"]):
                    xs.append(x)
                    ys.append(seg["settling_time_s"] * 1e3)
                    keys.append(key)
                    continue
                target = ns if r.status == "ok" else fail
                target[0].append(x)
                target[1].append(y_ns if r.status == "ok" else y_fail)
                target[2].append(key)
                xs.append(np.nan)
                ys.append(np.nan)
                keys.append(None)
            xs.append(np.nan)  # no line from one case to the next
            ys.append(np.nan)
            keys.append(None)
        c = style.colour(ctrl)
        ln, = ax.plot(xs, ys, color=c, ls=style.ls(ctrl), lw=style.width(ctrl) * 0.8, marker=style.marker(ctrl),
                      ms=max(4.0, 7.5 - 0.8 * k), zorder=style.zorder(ctrl), transform=shift)
        artists.append((ctrl, "settling_time_s", "settled", ln, keys))
        if ns[0]:
            any_ns = True
            a, = ax.plot(ns[0], ns[1], ls="none", marker=style.marker(ctrl), ms=max(4.5, 8 - 0.8 * k), color=c,
                         markerfacecolor="none", markeredgewidth=1.4, zorder=style.zorder(ctrl) + 1,
                         transform=shift, clip_on=False)
            artists.append((ctrl, "settling_time_s", "not_settled", a, ns[2]))
        if fail[0]:
            any_fail = True
            a, = ax.plot(fail[0], fail[1], ls="none", marker="x", ms=8, color=c, markeredgewidth=1.8,
                         zorder=style.zorder(ctrl) + 1, transform=shift, clip_on=False)
            artists.append((ctrl, "settling_time_s", "failed", a, fail[2]))
    _label_groups(ax, groups, ref_of, lambda seg: f"{seg['index']}\n{format_step(seg['r_to'])}")
    _no_value_lines(ax, top, any_ns, any_fail, "not settled")
    ax.set_ylabel("settling time per stair [ms]")
    ax.set_title("settling time of each stair (from its start), every staircase case of the file\n"
                 f"(open marker: not settled by the stair's end{'; ×: failed' if any_fail else ''})", fontsize=9.5)
    ax.grid(True, color="0.9", lw=0.6)
    return artists


def error_panel(ax, runs, controllers, style, fig):
    """rms and peak tracking error of every segment of every triangle and sine case,
    per controller (rms: filled markers on the controller's line, peak: open markers
    on a thin dotted line); gain and phase of the sines as text at the top left.
    Returns the artists as stair_panel does, the text of the sines among them with
    the values it shows."""
    pos, groups, ref_of = _segment_positions(runs, ("triangle", "sine"))
    values = [s[q] * 1e9 for r in runs if r.case_type in ("triangle", "sine") and r.status == "ok"
              for s in r.segments() for q in ("rms_error", "peak_error") if math.isfinite(s[q])]
    top = max(values) if values else 1.0
    y_fail = 1.24 * top  # the "failed" line of _no_value_lines
    artists = []
    any_fail = False
    n = len(controllers)
    sine_lines = 0  # text lines of the sines drawn so far
    for k, ctrl in enumerate(controllers):
        dx = 4.0 * (k - (n - 1) / 2)
        shift = matplotlib.transforms.offset_copy(ax.transData, fig=fig, x=dx, y=0, units="points")
        c = style.colour(ctrl)
        for quantity, open_marker in (("rms_error", False), ("peak_error", True)):
            xs, ys, keys = [], [], []
            fail = ([], [], [])
            for points in _segment_points(groups, runs, ctrl, pos):
                for x, key, r, seg in points:
                    v = seg[quantity]
                    if r.status == "ok" and math.isfinite(v):
                        xs.append(x)
                        ys.append(v * 1e9)
                        keys.append(key)
                    elif r.status != "ok" and quantity == "rms_error":
                        fail[0].append(x)
                        fail[1].append(y_fail)
                        fail[2].append(key)
                xs.append(np.nan)
                ys.append(np.nan)
                keys.append(None)
            kw = dict(color=c, marker=style.marker(ctrl), zorder=style.zorder(ctrl), transform=shift)
            if open_marker:
                kw.update(ls=(0, (1, 1.5)), lw=0.9, ms=max(4.0, 7 - 0.8 * k), markerfacecolor="white",
                          markeredgewidth=1.2)
            else:
                kw.update(ls=style.ls(ctrl), lw=style.width(ctrl) * 0.8, ms=max(4.0, 7.5 - 0.8 * k))
            ln, = ax.plot(xs, ys, **kw)
            artists.append((ctrl, quantity, "ok", ln, keys))
            if fail[0]:
                any_fail = True
                a, = ax.plot(fail[0], fail[1], ls="none", marker="x", ms=8, color=c, markeredgewidth=1.8,
                             zorder=style.zorder(ctrl) + 1, transform=shift, clip_on=False)
                artists.append((ctrl, "rms_error", "failed", a, fail[2]))
        # The sines' gain and phase, one line per controller and sine, top left.
        for case, _, _ in groups:
            for r in (r for r in runs if r.case == case and r.controller == ctrl and r.case_type == "sine"):
                for seg in r.segments():
                    g, ph = seg["gain"], seg["phase_deg"]
                    if r.status != "ok" or not (math.isfinite(g) and math.isfinite(ph)):
                        continue
                    t = ax.text(0.008, 0.97 - 0.075 * sine_lines, f"{case}, {ctrl}: gain {g:.4g}, phase {ph:+.2f}°",
                                transform=ax.transAxes, ha="left", va="top", fontsize=7.5, color=c,
                                bbox=dict(facecolor="white", edgecolor="none", alpha=0.7, pad=0.5))
                    sine_lines += 1
                    key = (case, r.case_type, seg["index"], seg["kind"])
                    artists.append((ctrl, "gain", "text", t, [key], [g]))
                    artists.append((ctrl, "phase_deg", "text", t, [key], [ph]))
    _label_groups(ax, groups, ref_of, lambda seg: f"{seg['index']}\n{seg['kind']}")
    low = min((v for v in values if v > 0), default=top)
    room = 1 + 0.09 * sine_lines  # for the text over the points
    if top > 20 * low:  # errors of different sizes (line rates, controllers): a log axis
        ax.set_yscale("log")
        ax.yaxis.set_major_locator(matplotlib.ticker.LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
        ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        span = top / low
        for a in artists:
            if a[2] == "failed":  # onto the failed line of the log axis
                a[3].set_ydata([top * span ** 0.15] * len(a[3].get_xdata()))
        ax.set_ylim(low / span ** 0.08, top * span ** ((0.25 if any_fail else 0.08) + 0.1 * (room - 1) / 0.09))
        if any_fail:
            ax.axhline(top * span ** 0.15, color="0.6", ls=":", lw=0.9, zorder=1)
            ax.text(0.005, top * span ** 0.15, "failed", transform=matplotlib.transforms.blended_transform_factory(
                ax.transAxes, ax.transData), ha="left", va="bottom", fontsize=8, color="0.4")
    else:
        _no_value_lines(ax, top, False, any_fail, "")
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi * room)
    ax.set_ylabel("tracking error |y − r| [nm]" + (" (log)" if ax.get_yscale() == "log" else ""))
    ax.set_title("tracking error of each segment over its measured window, every triangle and sine case\n"
                 "(filled, line: rms; open, dotted: peak" + ("; ×: failed" if any_fail else "")
                 + (", sine: gain and phase of y to r" if sine_lines else "") + ")", fontsize=9.5)
    ax.grid(True, color="0.9", lw=0.6)
    return artists


def segment_panels(fig, cell, runs, controllers, style):
    """The per-segment panel(s) in the grid cell: the stairs' settling times and the
    lines' and sines' tracking errors, side by side when the file has both."""
    seg_runs = [r for r in runs if not r.is_step and r.segments()]
    kinds = [k for k in (("staircase",), ("triangle", "sine")) if any(r.case_type in k for r in seg_runs)]
    if not kinds:
        return []
    widths = [max(3, len(_segment_positions(seg_runs, k)[0])) for k in kinds]
    sub = cell.subgridspec(1, len(kinds), width_ratios=widths, wspace=0.18)
    artists = []
    for i, k in enumerate(kinds):
        ax = fig.add_subplot(sub[0, i])
        draw = stair_panel if k == ("staircase",) else error_panel
        artists += draw(ax, seg_runs, controllers, style, fig)
    return artists


def dump_segments(artists, path):
    """Writes the segment panel's points, read back from the drawn artists (the text
    of the sines with the values it shows)."""
    rows = []
    for item in artists:
        ctrl, quantity, status, artist, keys = item[:5]
        if status == "text":
            values = item[5]
        else:
            xs, ys = artist.get_xdata(), artist.get_ydata()
            values = []
            for x, y in zip(xs, ys):
                values.append(float(y) * (1e-3 if quantity == "settling_time_s" else 1e-9)
                              if math.isfinite(x) and math.isfinite(y) else None)
        for key, v in zip(keys, values):
            if key is None or (v is None and status not in ("not_settled", "failed")):
                continue
            case, case_type, index, kind = key
            shown = "" if status in ("not_settled", "failed") else repr(float(v))
            rows.append([ctrl, case, case_type, str(index), kind, quantity, status, shown])
    out = sys.stdout if path == "-" else open(path, "w", newline="", encoding="utf-8")
    try:
        w = csv.writer(out, lineterminator="\n")
        w.writerow(["controller", "case", "case_type", "segment", "kind", "quantity", "status", "value"])
        w.writerows(rows)
    finally:
        if out is not sys.stdout:
            out.close()


def segment_note_head(run):
    """The start of a column title's second line for a case beyond a step."""
    return {"staircase": "stairs settled: ", "sine": "gain / phase: "}.get(run.case_type, "worst rms e [nm]: ")


def segment_note(run):
    """One controller's entry on that line."""
    segs = run.segments()
    if run.case_type == "staircase":
        return f"{run.controller} {sum(1 for s in segs if s['settled'])}/{len(segs)}"
    if run.case_type == "sine":
        return ", ".join(f"{run.controller} {s['gain']:.3f} / {s['phase_deg']:+.1f}°" for s in segs)
    rms = [s["rms_error"] * 1e9 for s in segs if math.isfinite(s["rms_error"])]
    return f"{run.controller} {nm(max(rms))}" if rms else f"{run.controller} \u2014"


def nm(v):
    """A length in nm, three digits, no exponent."""
    return f"{v:.0f}" if abs(v) >= 100 else f"{v:.3g}"


def figure_width(ncol):
    return max(7.0, (4.8 if ncol <= 4 else 4.0) * ncol + 0.8)


def dump_titles(titles, path):
    """Writes the first line of each column's title, read from the drawn axes."""
    out = sys.stdout if path == "-" else open(path, "w", newline="", encoding="utf-8")
    try:
        w = csv.writer(out, lineterminator="\n")
        w.writerow(["case", "title"])
        w.writerows([case, head.split("\n")[0]] for case, head in titles)
    finally:
        if out is not sys.stdout:
            out.close()


def plot(runs, cases, controllers, style, band_m, title, ts_runs, zoom=True, specs=None):
    """The figure: per case a column; rows y (+ optional error zoom), u, level;
    under them the settling time against the step size for the step cases and the
    per-segment metrics of the cases beyond a step (ts_runs: every case; specs: the
    scenario's cases by name)."""
    specs = specs or {}
    ncol = len(cases)
    ratios = [3, 1.3, 2, 1.1] if zoom else [3, 2, 1.1]
    nrow = len(ratios)
    # The panels under the columns: the settling time against the step size when the
    # file has steps (or nothing else), the segments' metrics when it has other cases.
    with_segments = any(not r.is_step and r.segments() for r in ts_runs)
    with_steps = not with_segments or any(r.is_step and r.step_m != 0 for r in ts_runs)
    panels = [p for p, used in (("steps", with_steps), ("segments", with_segments)) if used]
    width = figure_width(ncol)
    height = (9.6 if zoom else 8.4) + 3.6 * len(panels)
    fig = plt.figure(figsize=(width, height))
    # Margins in inches, turned into figure fractions: the title on top, the
    # column titles (up to three lines), the two legend rows at the bottom.
    fit = max(1, int(width / 2.4))  # legend entries per line that fit the width
    any_segments = any(not r.is_step for r in runs)
    # The settling-time marker is in the legend when a column can have one.
    ts_marks = any(r.is_step or r.case_type == "staircase" for r in runs)
    n_marks = 2 + ts_marks + any(r.is_nsc for r in runs) + any(r.status != "ok" for r in runs) + any_segments
    legend_lines = -(-len(controllers) // min(fit + 1, len(controllers))) + -(-n_marks // min(fit, n_marks))
    title_in = 0.15 + 0.2 * (title.count("\n") + 1)
    head_in = 0.2 + 0.16 * 3
    gs = fig.add_gridspec(nrow + 2 * len(panels), ncol, height_ratios=ratios + [0.75, 3.2] * len(panels),
                          left=1.1 / width, right=1 - 0.2 / width, wspace=0.22, hspace=0.14,
                          top=1 - (title_in + head_in) / height, bottom=(0.8 + 0.24 * legend_lines) / height)
    axes = [[None] * ncol for _ in range(nrow)]
    for j in range(ncol):
        for i in range(nrow):
            axes[i][j] = fig.add_subplot(gs[i, j], sharex=axes[0][j] if i > 0 else None)
            if i < nrow - 1:
                axes[i][j].tick_params(labelbottom=False)
    ax_ts = fig.add_subplot(gs[nrow + 1, :]) if with_steps else None

    any_failed = any(r.status != "ok" for r in runs)
    any_nsc = any(r.is_nsc for r in runs)
    for j, case in enumerate(cases):
        col = [axes[i][j] for i in range(nrow)]
        ax_y, ax_u, ax_m = col[0], col[-2], col[-1]
        ax_e = col[1] if zoom else None
        case_runs = [r for r in runs if r.case == case]
        step = case_runs[0].step_m
        is_step = case_runs[0].is_step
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
                if not is_step:
                    if r.case_type == "staircase":  # each stair's settling time
                        for seg in r.segments():
                            if r.status == "ok" and seg["settled"] and math.isfinite(seg["settling_time_s"]):
                                ts_ms = (seg["t_start"] + seg["settling_time_s"]) * 1e3
                                ax_y.plot([ts_ms], [seg["r_to"] * 1e6], marker="v", color=c, ms=6, ls="none")
                                if ax_e is not None:
                                    up = np.sign(seg["r_to"] - seg["r_from"]) or 1.0
                                    ax_e.plot([ts_ms], [up * band_m * 1e9], marker="v", color=c, ms=5, ls="none")
                    if r.status == "ok":
                        ts_notes.append(segment_note(r))
                elif r.status == "ok":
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
        if is_step:
            ax_y.axhspan((step - band_m) * 1e6, (step + band_m) * 1e6, color="0.55", alpha=0.25, lw=0)
        elif ref is not None:  # the band follows r; the segment boundaries, light
            t_ref, r_ref = ref.column("t") * 1e3, ref.column("r") * 1e6
            ax_y.fill_between(t_ref, r_ref - band_m * 1e6, r_ref + band_m * 1e6, color="0.55", alpha=0.25, lw=0)
            seg_ref = max(case_runs, key=lambda r: len(r.segments()))
            for seg in seg_ref.segments()[1:]:
                for ax in col:
                    ax.axvline(seg["t_start"] * 1e3, color="0.5", ls="-", lw=0.8, alpha=0.5, zorder=1)

        head = f"{case}  ({case_label(case_runs[0], specs.get(case, {}))})"
        if ts_notes and not is_step:
            head += "\n" + segment_note_head(case_runs[0]) + ", ".join(ts_notes)
        elif ts_notes:
            head += "\nts [ms]: " + ", ".join(ts_notes)
        if failed:
            head += "\nfailed: " + ", ".join(failed)
        ax_y.set_title(head, fontsize=9.5)
        if ax_e is not None:
            ax_e.axhspan(-band_m * 1e9, band_m * 1e9, color="0.55", alpha=0.25, lw=0)
            ax_e.axhline(0, color="0.35", ls="--", lw=0.8)
            zoom_nm = 5 * band_m * 1e9
            if not is_step and case_runs[0].case_type != "staircase":  # the measured error in view
                peaks = [s["peak_error"] * 1e9 for r in case_runs if r.controller in controllers
                         for s in r.segments() if math.isfinite(s["peak_error"])]
                zoom_nm = max([zoom_nm] + [1.15 * p for p in peaks])
            ax_e.set_ylim(-zoom_nm, zoom_nm)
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

    artists = []
    if with_steps:
        which = "every step case of the file" if with_segments else "every case of the file"
        artists = settling_panel(ax_ts, ts_runs, controllers, style, fig, which)
    seg_artists = []
    if with_segments:
        seg_artists = segment_panels(fig, gs[nrow + 2 * len(panels) - 1, :], ts_runs, controllers, style)

    # Two legend rows: the controllers, then the marks.
    ctrl_handles = [style.handle(c) for c in controllers]
    mark_handles = [plt.Line2D([], [], color="0.35", ls="--", lw=0.9),
                    matplotlib.patches.Patch(color="0.55", alpha=0.25)]
    mark_labels = ["reference r", f"band r ± {band_m * 1e9:g} nm"]
    if ts_marks:
        mark_handles.append(plt.Line2D([], [], color="0.3", marker="v", ls="none"))
        mark_labels.append("settling time ts (— not settled)")
    if any_nsc:
        mark_handles.append(plt.Line2D([], [], color="0.3", ls=":", lw=1.0))
        mark_labels.append("NSC level switch")
    if any_failed:
        mark_handles.append(plt.Line2D([], [], color="0.3", marker="X", ls="none"))
        mark_labels.append("failed run: dashed, stops at ×")
    if any_segments:
        mark_handles.append(plt.Line2D([], [], color="0.5", ls="-", lw=0.8, alpha=0.5))
        mark_labels.append("segment boundary")
    line_h = 0.24 / fig.get_figheight()  # one legend line, in figure fractions
    rows_m = -(-len(mark_labels) // min(fit, len(mark_labels)))
    fig.legend(mark_handles, mark_labels, loc="lower center", ncol=min(fit, len(mark_labels)),
               frameon=False, fontsize=9, bbox_to_anchor=(0.5, 0.0))
    fig.legend(ctrl_handles, list(controllers), loc="lower center",
               ncol=min(fit + 1, len(controllers)), frameon=False, fontsize=10,
               bbox_to_anchor=(0.5, line_h * rows_m + 0.004))
    fig.suptitle(title, fontsize=11.5, y=1 - 0.08 / height, va="top")
    titles = [(case, axes[0][j].get_title()) for j, case in enumerate(cases)]
    return fig, artists, seg_artists, titles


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
                   help="case to draw, a step or not (repeat or comma-separate; default: 500 nm, 5 µm, "
                        "10 µm steps and the first case of each other type)")
    p.add_argument("--controllers", action="append", metavar="A,B",
                   help="controllers to draw, in this order (default: all, in file order)")
    p.add_argument("--all", action="store_true", help="draw every case")
    p.add_argument("--band", type=float, default=None, metavar="M",
                   help="settling band δ in m (default: the runs' metrics/band_m, else 30e-9)")
    p.add_argument("--no-zoom", action="store_true",
                   help="leave out the strip with the tracking error y − r around the band")
    p.add_argument("--dump-settling", metavar="CSV",
                   help="also write the points of the settling-time panel as CSV ('-': stdout)")
    p.add_argument("--dump-segments", metavar="CSV",
                   help="also write the points of the per-segment panel as CSV ('-': stdout)")
    p.add_argument("--dump-titles", metavar="CSV",
                   help="also write each column's title (its first line, read from the figure) as CSV case,title")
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
        title = make_title(f, args.file, figure_width(len(cases)))
        ts_runs = [r for r in runs if r.controller in controllers]
        fig, artists, seg_artists, titles = plot(selected, cases, controllers, style, band, title, ts_runs,
                                                 zoom=not args.no_zoom, specs=case_specs(f))
        try:
            fig.savefig(args.output, dpi=args.dpi)
        except OSError as e:
            die(f"cannot write {args.output}: {e}", 2)
        for path, dump, drawn in ((args.dump_settling, dump_settling, artists),
                                  (args.dump_segments, dump_segments, seg_artists),
                                  (args.dump_titles, dump_titles, titles)):
            if path:
                try:
                    dump(drawn, path)
                except OSError as e:
                    die(f"cannot write {path}: {e}", 2)
    if "-" not in (args.dump_settling, args.dump_segments, args.dump_titles):
        print(f"wrote {args.output} ({len(cases)} case(s), {len(controllers)} controller(s))")
    return 0


if __name__ == "__main__":
    sys.exit(main())
