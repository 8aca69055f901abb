#!/usr/bin/python3
"""Rewrites a study file of pztsim montecarlo as an earlier pztsim wrote it: the
table /montecarlo/samples without its members segment, rms_error, peak_error, gain
and phase_deg, its units without theirs, and without the attributes segments,
segment_kinds and segment_durations_s. Needs h5py and numpy.

    /usr/bin/python3 tests/reference/make_older_study.py STUDY.h5 OLD.h5
"""

import shutil
import sys

import h5py
import numpy as np

DROPPED = ("segment", "rms_error", "peak_error", "gain", "phase_deg")


def main():
    src, dst = sys.argv[1:]
    shutil.copyfile(src, dst)
    with h5py.File(dst, "r+") as f:
        old = f["/montecarlo/samples"]
        table = old[...]
        attrs = {k: old.attrs[k] for k in old.attrs.keys()}
        names = list(table.dtype.names)
        keep = [n for n in names if n not in DROPPED]
        # Packed, as the writer packs: each field where the one before ends.
        dtype = np.dtype({"names": keep, "formats": [table.dtype[n] for n in keep]})
        out = np.zeros(len(table), dtype=dtype)
        for n in keep:
            out[n] = table[n]
        units = [u for u, n in zip(attrs["units"], names) if n not in DROPPED]
        del f["/montecarlo/samples"]
        ds = f["/montecarlo"].create_dataset("samples", data=out, maxshape=(None,), chunks=old.chunks)
        for k, v in attrs.items():
            if k in ("segments", "segment_kinds", "segment_durations_s"):
                continue
            ds.attrs[k] = units if k == "units" else v
    return 0


if __name__ == "__main__":
    sys.exit(main())
