#!/usr/bin/env python3
"""The throughput of a Monte Carlo study, whole process, as a user runs it.

Runs `pztsim montecarlo scenarios/examples/paper_robustness.yaml` (3 runs of 10 ms per
sample: NSC, LQ and pid_aw on model (35)) and reports, each the median of REPEAT runs:
  - samples/s at 2,000 samples with --threads 1 and --threads 2, wall time from the
    start of the process to its exit (start-up, designs and the file included);
  - the parallel efficiency from 1 to 2 threads, rate(2) / (2 rate(1));
  - the peak resident memory (ru_maxrss of the process) at 2,000 and at 20,000 samples
    with --threads 2, and the difference (the study streams its rows: flat in N);
  - with mpirun (when it is installed and pztsim is built with MPI): 20,000 samples
    with -np 1 and -np 2, timed as pztsim reports it, from the end of MPI_Init to the
    file's close, the efficiency between them, and beside it the whole job's wall time
    (mpirun's start-up and MPI_Init included).
Writes the numbers to results/bench_study.json and prints them with the machine.

usage: bench/study_throughput.py PZTSIM [--repeat R] [--out FILE]
"""
import argparse
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIO = os.path.join(ROOT, "scenarios", "examples", "paper_robustness.yaml")


def run_once(pztsim, samples, threads, out_dir):
    """Wall seconds and peak RSS (MB) of one study process."""
    out = os.path.join(out_dir, f"s{samples}_t{threads}.h5")
    cmd = [pztsim, "montecarlo", SCENARIO, "-n", str(samples), "--threads", str(threads), "-q", "-o", out]
    err_path = os.path.join(out_dir, "stderr.txt")
    with open(err_path, "w") as err:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
    code = os.waitstatus_to_exitcode(status)
    if code != 0:
        with open(err_path) as f:
            sys.exit(f"study_throughput: {' '.join(cmd)} exited {code}:\n{f.read()}")
    os.remove(out)
    return wall, usage.ru_maxrss / 1024.0


def run_mpi(pztsim, samples, ranks, out_dir):
    """(seconds from the end of MPI_Init to the file's close, wall seconds of the job)."""
    out = os.path.join(out_dir, f"mpi{ranks}.h5")
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    cmd = ["mpirun", "--oversubscribe", "-np", str(ranks), pztsim, "montecarlo", SCENARIO, "-n", str(samples),
           "-o", out]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"study_throughput: {' '.join(cmd)} exited {p.returncode}:\n{p.stderr}")
    m = re.search(r"([0-9.]+) s from the end of MPI_Init to the file's close", p.stderr)
    if not m:
        sys.exit(f"study_throughput: no MPI timing in:\n{p.stderr}")
    os.remove(out)
    return float(m.group(1)), wall


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("pztsim")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "bench_study.json"))
    a = ap.parse_args()
    res = {"machine": {"cpu": cpu_model(), "cores": os.cpu_count(), "python": platform.python_version()},
           "scenario": os.path.relpath(SCENARIO, ROOT), "repeat": a.repeat}
    with tempfile.TemporaryDirectory(prefix="pztsim_bench_study_") as d:
        walls = {1: [], 2: []}
        # Alternate the thread counts so that a change in the machine's load falls on both.
        for _ in range(a.repeat):
            for t in (1, 2):
                walls[t].append(run_once(a.pztsim, 2000, t, d)[0])
        mem = {2000: [], 20000: []}
        for _ in range(max(1, min(a.repeat, 3))):
            for n in (2000, 20000):
                mem[n].append(run_once(a.pztsim, n, 2, d)[1])
        mpi = None
        if shutil.which("mpirun"):
            mpi = {1: [], 2: []}
            for _ in range(max(1, min(a.repeat, 3))):
                for r in (1, 2):
                    mpi[r].append(run_mpi(a.pztsim, 20000, r, d))
    rate = {t: 2000 / statistics.median(w) for t, w in walls.items()}
    res["samples_per_s"] = {"threads_1": rate[1], "threads_2": rate[2]}
    res["wall_s"] = {f"threads_{t}": w for t, w in walls.items()}
    res["efficiency_1_to_2"] = rate[2] / (2 * rate[1])
    res["peak_rss_mb"] = {"n_2000": statistics.median(mem[2000]), "n_20000": statistics.median(mem[20000])}
    res["peak_rss_growth_mb"] = res["peak_rss_mb"]["n_20000"] - res["peak_rss_mb"]["n_2000"]
    if mpi:
        inner = {r: statistics.median(x[0] for x in v) for r, v in mpi.items()}
        whole = {r: statistics.median(x[1] for x in v) for r, v in mpi.items()}
        res["mpi_20000"] = {"after_init_s": {f"np_{r}": inner[r] for r in inner},
                            "job_wall_s": {f"np_{r}": whole[r] for r in whole},
                            "efficiency_1_to_2": inner[1] / (2 * inner[2])}
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with open(a.out, "w") as f:
        json.dump(res, f, indent=2)
    print(f"study throughput, {res['scenario']}, {res['machine']['cpu']}, {res['machine']['cores']} cores, "
          f"median of {a.repeat}:")
    print(f"  2000 samples, --threads 1: {rate[1]:7.0f} samples/s")
    print(f"  2000 samples, --threads 2: {rate[2]:7.0f} samples/s   (target >= 1000)")
    print(f"  parallel efficiency 1 -> 2 threads: {res['efficiency_1_to_2']:.3f}   (target >= 0.9)")
    print(f"  peak RSS: {res['peak_rss_mb']['n_2000']:.1f} MB at 2000 samples, "
          f"{res['peak_rss_mb']['n_20000']:.1f} MB at 20000: +{res['peak_rss_growth_mb']:.1f} MB   (target <= 30)")
    if mpi:
        e = res["mpi_20000"]
        print(f"  mpirun, 20000 samples: -np 1 {e['after_init_s']['np_1']:.2f} s, -np 2 {e['after_init_s']['np_2']:.2f} s "
              f"from the end of MPI_Init to the file's close: efficiency {e['efficiency_1_to_2']:.3f}   (target >= 0.9)")
        print(f"    the whole job, mpirun's start-up included: -np 1 {e['job_wall_s']['np_1']:.2f} s, "
              f"-np 2 {e['job_wall_s']['np_2']:.2f} s")
    else:
        print("  mpirun: not installed, skipped")
    print(f"  wrote {a.out}")


if __name__ == "__main__":
    main()
