#!/usr/bin/python3
"""A study file (docs/hdf5-format.md, "Study files") as h5py sees it.

Checks, independently of output/study_writer.cpp, the layout a user reads:

  - the root attributes: kind = "montecarlo", seed, samples, samples_done of
    unsigned 64-bit integers, complete 0 or 1, format_version 1;
  - /montecarlo/samples: 1-D, extendible (maxshape None), chunked in CHUNK rows;
    a compound whose fields are packed (each offset is the sum of the sizes before
    it, the item size their total), in the documented order; sample uint64, one
    float64 per parameter of /montecarlo/parameters (named by the column), controller
    and case fixed-length byte strings of the longest name of the attributes
    controllers and cases plus one, status an enum over uint8 of exactly
    {ok: 0, failed: 1, invalid_parameters: 2, unstable: 3}, settled uint8, the five
    metrics float64, switches int32, then one uint8 per spec;
  - its units attribute, derived here from the rule of the format;
  - /montecarlo/failures {row uint64, reason variable-length string}, its rows
    increasing and exactly the rows whose status is not ok;
  - /montecarlo/parameters {path, distribution, unit}, variable-length strings.

Then prints the table, one line per row, fields separated by tabs: sample, the
parameters (float.hex), controller, case, the status name, settled, the metrics
(float.hex), switches, the specs, the reason (empty for ok rows). The C++ test
(tests/output/test_study_writer.cpp) compares these lines with the rows it wrote.

    /usr/bin/python3 tests/reference/check_study_h5py.py FILE CHUNK

Exit status 0 when every check holds, 1 when one fails, 2 on a usage error.
"""
import sys

import h5py
import numpy as np

STATUS = {"ok": 0, "failed": 1, "invalid_parameters": 2, "unstable": 3}
METRICS = [("settling_time_s", "s"), ("overshoot", "1"), ("iae", "m*s"), ("peak_abs_u", "m"),
           ("saturated_time_s", "s"), ("rms_error", "m"), ("peak_error", "m"), ("gain", "1"), ("phase_deg", "deg")]
FIXED = ["controller", "case", "segment", "status", "settled"]


class CheckError(Exception):
    pass


def expect(cond, msg):
    if not cond:
        raise CheckError(msg)


def strings(attr):
    return [x.decode("utf-8") if isinstance(x, bytes) else str(x) for x in np.atleast_1d(attr)]


def vlen(x):
    return x.decode("utf-8") if isinstance(x, bytes) else x


def check(path, chunk):
    with h5py.File(path, "r") as f:
        a = f.attrs
        expect(a["kind"] == b"montecarlo", f"kind is {a['kind']!r}")
        expect(int(a["format_version"]) == 1, "format_version is not 1")
        for name in ("seed", "samples", "samples_done"):
            expect(a[name].dtype == np.uint64, f"{name} is {a[name].dtype}, expected uint64")
        expect(int(a["complete"]) in (0, 1), "complete is not 0 or 1")

        params = f["/montecarlo/parameters"]
        expect([n for n in params.dtype.names] == ["path", "distribution", "unit"],
               f"parameters fields {params.dtype.names}")
        for n in params.dtype.names:
            info = h5py.check_string_dtype(params.dtype[n])
            expect(info is not None and info.length is None, f"parameters/{n} is not a variable-length string")
        param_units = [vlen(u) for u in params["unit"]]

        ds = f["/montecarlo/samples"]
        expect(ds.ndim == 1, "samples is not 1-D")
        expect(ds.maxshape == (None,), f"samples maxshape is {ds.maxshape}")
        expect(ds.chunks == (chunk,), f"samples chunks are {ds.chunks}, expected ({chunk},)")
        dt = ds.dtype
        names = list(dt.names)
        offset = 0
        for n in names:
            sub, off = dt.fields[n][0], dt.fields[n][1]
            expect(off == offset, f"field {n} at offset {off}, expected {offset} (packed)")
            offset += sub.itemsize
        expect(dt.itemsize == offset, f"itemsize {dt.itemsize}, the fields add up to {offset}")

        np_ = len(param_units)
        expect(names[0] == "sample" and dt["sample"] == np.uint64, "field 0 is not sample uint64")
        columns = names[1:1 + np_]
        for c in columns:
            expect(dt[c] == np.float64, f"parameter {c} is {dt[c]}")
        nf = len(FIXED) + len(METRICS) + 1
        fixed = names[1 + np_:1 + np_ + nf]
        expect(fixed == FIXED + [m for m, _ in METRICS] + ["switches"], f"fixed fields are {fixed}")
        specs = names[1 + np_ + nf:]
        controllers = strings(ds.attrs["controllers"])
        cases = strings(ds.attrs["cases"])
        for field, values in (("controller", controllers), ("case", cases)):
            info = h5py.check_string_dtype(dt[field])
            want = max([len(v.encode("utf-8")) for v in values] + [0]) + 1
            expect(info is not None and info.length == want,
                   f"{field} is {dt[field]}, expected a fixed-length string of {want} bytes")
        mapping = h5py.check_enum_dtype(dt["status"])
        expect(mapping == STATUS, f"status enum is {mapping}")
        expect(dt["status"] == np.uint8, f"status base is {dt['status']}")
        expect(dt["settled"] == np.uint8, "settled is not uint8")
        expect(dt["segment"] == np.uint32, "segment is not uint32")
        # The cells: one entry per case x segment in each of the four attributes.
        segments = [int(v) for v in ds.attrs["segments"]]
        kinds = strings(ds.attrs["segment_kinds"])
        spans = [float(v) for v in ds.attrs["segment_durations_s"]]
        expect(len(segments) == len(cases) == len(kinds) == len(spans), "the cell attributes differ in length")
        expect(len(set(zip(cases, segments))) == len(cases), "a (case, segment) cell repeats")
        expect(all(k == ("step" if j == 0 else "stair") for k, j in zip(kinds, segments)),
               f"segment kinds {kinds} for segments {segments}")
        for m, _ in METRICS:
            expect(dt[m] == np.float64, f"{m} is not float64")
        expect(dt["switches"] == np.int32, "switches is not int32")
        for s in specs:
            expect(dt[s] == np.uint8, f"spec {s} is {dt[s]}")

        want_units = (["1"] + param_units + ["", "", "1", "", "1"] + [u for _, u in METRICS] + ["count"] +
                      ["1"] * len(specs))
        units = strings(ds.attrs["units"])
        expect(units == want_units, f"units are {units}, expected {want_units}")
        expect(len(strings(ds.attrs["parameter_paths"])) == np_, "parameter_paths")
        expect(len(strings(ds.attrs["spec_texts"])) == len(specs), "spec_texts")

        table = ds[...]
        fails = f["/montecarlo/failures"]
        expect(list(fails.dtype.names) == ["row", "reason"], f"failures fields {fails.dtype.names}")
        expect(fails.dtype["row"] == np.uint64, "failures/row is not uint64")
        info = h5py.check_string_dtype(fails.dtype["reason"])
        expect(info is not None and info.length is None, "failures/reason is not a variable-length string")
        expect(fails.maxshape == (None,), "failures is not extendible")
        reasons = {}
        for r in fails[...]:
            reasons[int(r["row"])] = vlen(r["reason"])
        rows = [int(r["row"]) for r in fails[...]]
        expect(rows == sorted(set(rows)), "failures rows are not increasing")
        not_ok = [i for i, r in enumerate(table) if r["status"] != STATUS["ok"]]
        expect(rows == not_ok, f"failures rows {rows}, rows not ok {not_ok}")

        name_of = {v: k for k, v in STATUS.items()}
        for i, r in enumerate(table):
            cells = [str(int(r["sample"]))]
            cells += [float(r[c]).hex() for c in columns]
            cell = (r["case"].decode("utf-8"), int(r["segment"]))
            expect(cell in set(zip(cases, segments)), f"row {i}: (case, segment) {cell} is not a cell")
            cells += [r["controller"].decode("utf-8"), cell[0], str(cell[1]), name_of[int(r["status"])],
                      str(int(r["settled"]))]
            cells += [float(r[m]).hex() for m, _ in METRICS]
            cells += [str(int(r["switches"]))]
            cells += [str(int(r[s])) for s in specs]
            cells += [reasons.get(i, "")]
            print("\t".join(cells))


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    try:
        check(sys.argv[1], int(sys.argv[2]))
    except CheckError as e:
        print(f"check_study_h5py: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
