#!/usr/bin/python3
"""Merges the JSON files of the Google Benchmark executables (--benchmark_out) into
one results/bench.json: {"machine": {...}, "benchmarks": [...]}, each benchmark
tagged with the executable that ran it, the context (CPU, caches, load, build type)
of the first file kept as the machine's.

    /usr/bin/python3 bench/merge_results.py OUT.json IN.json...
"""
import json
import os
import platform
import sys


def main():
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    out, ins = sys.argv[1], sys.argv[2:]
    merged = {"machine": None, "benchmarks": []}
    for path in ins:
        with open(path) as f:
            d = json.load(f)
        if merged["machine"] is None:
            ctx = dict(d.get("context", {}))
            ctx["platform"] = platform.platform()
            ctx["cpu_model"] = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo")
                                     if line.startswith("model name")), "")
            merged["machine"] = ctx
        exe = os.path.splitext(os.path.basename(path))[0]
        for b in d.get("benchmarks", []):
            b = dict(b)
            b["executable"] = exe
            merged["benchmarks"].append(b)
    tmp = out + ".partial"
    with open(tmp, "w") as f:
        json.dump(merged, f, indent=1)
    os.replace(tmp, out)
    print("wrote %s: %d benchmarks from %d executables" % (out, len(merged["benchmarks"]), len(ins)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
