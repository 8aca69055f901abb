#!/usr/bin/env python3
"""make coverage: line coverage of pztsim's production code, per folder.

Runs gcovr over the .gcda files that the test suite left in BUILD_DIR (the
coverage preset), keeps the production folders (not tests/, bench/ or the
Debian headers), and prints lines covered / lines in all per folder and in
total. Writes BUILD_DIR/coverage.json (gcovr's summary) and coverage.txt.

usage: tools/coverage.py BUILD_DIR
"""
import json
import os
import subprocess
import sys

FOLDERS = ["core", "models", "controllers", "scenarios", "output", "cli"]


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    build = os.path.abspath(sys.argv[1])
    summary = os.path.join(build, "coverage.json")
    cmd = ["gcovr", "-r", root, "--object-directory", build, "-j", str(os.cpu_count() or 1),
           "--json-summary", summary, "--exclude-unreachable-branches"]
    for f in FOLDERS:
        cmd += ["--filter", f"{root}/{f}/"]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(summary) as fh:
        data = json.load(fh)
    per = {f: [0, 0] for f in FOLDERS}
    for entry in data["files"]:
        top = entry["filename"].split("/")[0]
        if top in per:
            per[top][0] += entry["line_covered"]
            per[top][1] += entry["line_total"]
    lines = [f"{'folder':<12} {'lines covered':>14} {'lines':>7} {'coverage':>9}"]
    for f in FOLDERS:
        c, t = per[f]
        lines.append(f"{f + '/':<12} {c:>14} {t:>7} {100.0 * c / t if t else 0.0:>8.1f}%")
    c = sum(v[0] for v in per.values())
    t = sum(v[1] for v in per.values())
    lines.append(f"{'total':<12} {c:>14} {t:>7} {100.0 * c / t if t else 0.0:>8.1f}%")
    text = "\n".join(lines)
    print(text)
    with open(os.path.join(build, "coverage.txt"), "w") as fh:
        fh.write(text + "\n")


if __name__ == "__main__":
    main()
