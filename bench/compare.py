#!/usr/bin/python3
"""`make compare`: pztsim side by side with its peers, in one go, alternating.

    /usr/bin/python3 bench/compare.py BUILD_DIR [--rounds 5] [--json results/compare.json]
        [--no-octave]

Each round runs every side once, one after the other (pztsim, then each peer), so
that a change in the machine's load over the minutes the comparison takes falls on
all sides alike; the figures are medians over the rounds. The first round runs each
peer with its check against pztsim's result (settling times within 1 %: a fast peer
must not be a wrong one) and stops on a failed check.

Workloads and the ratios printed (docs/performance.md):
- paper_table1.yaml (32 runs of 10 ms, the HDF5 file written):
  - pztsim's whole process (`pztsim run`, start-up, designs, runs, file), against
    the SciPy peer in-process (solve_ivp, LSODA and RK45; imports excluded) and the
    Octave peer in-process (ode45 with events, care);
  - the floor (bench/floor/floor_paper_table1.cpp, hand-written C++): pztsim's
    overhead per run (in-process, designs and runs with traces, no file:
    bench_paper_table1 BM_WholeScenario/1 against the floor's designs + runs) and for
    the whole process (both writing the same HDF5);
- paper_robustness.yaml: the cost per sample on one thread, pztsim's whole process
  (`pztsim montecarlo -n 2000 --threads 1`, start-up included) / 2000 against the
  SciPy peer's in-process cost per sample (20 samples);
- the full chain (hifi_table1.yaml): one 10 ms NSC step of 10 um at 20 kHz
  (bench_hifi_step BM_FullChainStep/0/7: the controller designed once, before the
  timing; each iteration builds the loop and simulates it) against real time, and
  the same with the design made in every run (BM_FullChainStepWithDesign/0/7).
"""
import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = "/usr/bin/python3"
TARGETS = {
    "table1_vs_scipy": 5.0,  # pztsim whole process at least 5x faster than SciPy in-process
    "study_vs_scipy": 50.0,  # cost per sample at least 50x below SciPy's
    "floor_per_run": 2.0,  # pztsim's overhead per run at most 2x the floor's
    "floor_process": 3.0,  # and at most 3x for the whole process
    "chain_real_time": 10.0,  # at least 10x faster than real time
}


def wall(cmd, **kw):
    t0 = time.perf_counter()
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)
    dt = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"compare: {' '.join(cmd)} failed (exit {r.returncode}):\n{r.stdout[-2000:]}{r.stderr[-2000:]}")
    return dt, r.stdout


def peer_json(cmd, tmp, name):
    """Runs a peer that writes --json FILE; returns its dict."""
    path = os.path.join(tmp, name + ".json")
    wall(cmd + ["--json", path], cwd=ROOT)
    with open(path) as f:
        return json.load(f)


def gbench(exe, flt):
    """Real time of one Google Benchmark, s."""
    _, out = wall([exe, f"--benchmark_filter={flt}", "--benchmark_format=json", "--benchmark_min_time=0.2"], cwd=ROOT)
    b = json.loads(out)["benchmarks"][0]
    scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b["time_unit"]]
    return b["real_time"] * scale


def machine():
    cpu = ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "kernel": platform.release(),
            "load_average_at_start": os.getloadavg()}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("build_dir")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--json", default=os.path.join(ROOT, "results", "compare.json"))
    ap.add_argument("--no-octave", action="store_true", help="leave the Octave peer out")
    a = ap.parse_args()
    b = os.path.abspath(a.build_dir)
    pztsim = os.path.join(b, "cli", "pztsim")
    floor = os.path.join(b, "bench", "floor_paper_table1")
    bench_t1 = os.path.join(b, "bench", "bench_paper_table1")
    bench_chain = os.path.join(b, "bench", "bench_hifi_step")
    for exe in (pztsim, floor, bench_t1, bench_chain):
        if not os.access(exe, os.X_OK):
            sys.exit(f"compare: {exe} is missing: build with -DPZTSIM_BUILD_BENCH=ON (make compare does)")
    octave = None if a.no_octave else shutil.which("octave-cli")
    if not a.no_octave and octave is None:
        sys.exit("compare: octave-cli is missing: bash tools/install-deps.sh bench (or --no-octave)")

    m = machine()
    print(f"compare: {a.rounds} rounds on {m['cpu']} ({m['cores']} cores), load {m['load_average_at_start'][0]:.2f}",
          flush=True)
    samples = {k: [] for k in ("pztsim_t1_process", "floor_process", "scipy_lsoda", "scipy_rk45", "octave",
                               "floor_per_run", "pztsim_per_run", "pztsim_study_sample", "scipy_study_sample",
                               "chain_step", "chain_step_with_design")}
    n_study = 2000
    with tempfile.TemporaryDirectory() as tmp:
        t1 = os.path.join(ROOT, "scenarios", "examples", "paper_table1.yaml")
        rob = os.path.join(ROOT, "scenarios", "examples", "paper_robustness.yaml")
        for r in range(a.rounds):
            first = r == 0
            # Table 1: pztsim's whole process, and its CSV for the peers' checks. One
            # thread, as the peers have (pztsim run takes every core by default).
            out_h5 = os.path.join(tmp, "pztsim_table1.h5")
            dt, _ = wall([pztsim, "run", t1, "-o", out_h5, "-q", "--threads", "1"], cwd=ROOT)
            samples["pztsim_t1_process"].append(dt)
            csv = out_h5[:-3] + ".csv"
            check = ["--check", csv] if first else []  # the Octave peer and the floor read the CSV
            check_h5 = ["--check", out_h5] if first else []  # the SciPy peer reads the file
            for method, key in (("LSODA", "scipy_lsoda"), ("RK45", "scipy_rk45")):
                j = peer_json([PY, "bench/peers/scipy_paper_table1.py", pztsim, "--method", method, "--repeat", "1",
                               "--out", os.path.join(tmp, "scipy.h5")] + check_h5, tmp, key)
                if first and not j.get("check_passed", False):
                    sys.exit(f"compare: the SciPy {method} peer disagrees with pztsim")
                samples[key].append(j["median_s"])
            if octave:
                j = peer_json([octave, "--no-gui", "bench/peers/octave_paper_table1.m", pztsim, "--repeat", "1",
                               "--out", os.path.join(tmp, "octave.h5")] + check, tmp, "octave")
                if first and not j.get("check_passed", j.get("checked", False)):
                    sys.exit("compare: the Octave peer disagrees with pztsim")
                samples["octave"].append(j["median_s"])
            # The floor: whole process, then in-process per run (designs + runs).
            dt, _ = wall([floor, "-o", os.path.join(tmp, "floor.h5"), "-q"], cwd=ROOT)
            samples["floor_process"].append(dt)
            j = peer_json([floor, "-o", os.path.join(tmp, "floor.h5"), "--repeat", "10", "-q"] + check, tmp, "floor")
            if first and not j.get("check_passed", False):
                sys.exit("compare: the floor disagrees with pztsim")
            samples["floor_per_run"].append((j["design_median_s"] + j["sim_median_s"]) / j["runs"])
            samples["pztsim_per_run"].append(gbench(bench_t1, "BM_WholeScenario/1$") / 32)
            # The study: cost per sample on one thread.
            dt, _ = wall([pztsim, "montecarlo", rob, "-n", str(n_study), "--threads", "1", "-q", "-o",
                          os.path.join(tmp, "study.h5")], cwd=ROOT)
            samples["pztsim_study_sample"].append(dt / n_study)
            j = peer_json([PY, "bench/peers/scipy_paper_robustness.py", pztsim, "--samples", "20", "--repeat", "1"] +
                          (["--check"] if first else []), tmp, "scipy_study")
            if first and not j.get("check_passed", False):
                sys.exit("compare: the SciPy study peer disagrees with pztsim")
            samples["scipy_study_sample"].append(j["per_sample_s"])
            # The full chain.
            samples["chain_step"].append(gbench(bench_chain, "BM_FullChainStep/0/7$"))
            samples["chain_step_with_design"].append(gbench(bench_chain, "BM_FullChainStepWithDesign/0/7$"))
            print(f"  round {r + 1}/{a.rounds} done", flush=True)

    med = {k: statistics.median(v) for k, v in samples.items() if v}
    scipy_best = min(med["scipy_lsoda"], med["scipy_rk45"])
    ratios = {
        "table1_vs_scipy": scipy_best / med["pztsim_t1_process"],
        "table1_vs_octave": med["octave"] / med["pztsim_t1_process"] if "octave" in med else None,
        "study_vs_scipy": med["scipy_study_sample"] / med["pztsim_study_sample"],
        "floor_per_run": med["pztsim_per_run"] / med["floor_per_run"],
        "floor_process": med["pztsim_t1_process"] / med["floor_process"],
        "chain_real_time": 10e-3 / med["chain_step"],
    }

    def line(name, ours, theirs, ratio, key, better="faster"):
        target = TARGETS.get(key)
        if ratio is None:
            return f"  {name:<44} {ours:<22} {theirs:<30} {'(skipped)':>10}"
        if key in ("floor_per_run", "floor_process"):
            verdict = "" if target is None else ("met" if ratio <= target else "NOT met")
            tgt = "" if target is None else f"<= {target:g}x"
        else:
            verdict = "" if target is None else ("met" if ratio >= target else "NOT met")
            tgt = "" if target is None else f">= {target:g}x"
        return f"  {name:<44} {ours:<22} {theirs:<30} {ratio:>8.1f}x {better:<12} {tgt:<8} {verdict}"

    print()
    print(f"  {'workload':<44} {'pztsim':<22} {'against':<30} {'ratio':>9}")
    print(line("paper_table1: whole process vs SciPy", f"{med['pztsim_t1_process'] * 1e3:.1f} ms (process)",
               f"SciPy {'LSODA' if med['scipy_lsoda'] <= med['scipy_rk45'] else 'RK45'} "
               f"{scipy_best * 1e3:.0f} ms (in-process)", ratios["table1_vs_scipy"], "table1_vs_scipy"))
    print(f"  {'':<44} {'':<22} (LSODA {med['scipy_lsoda'] * 1e3:.0f} ms, RK45 {med['scipy_rk45'] * 1e3:.0f} ms)")
    if "octave" in med:
        print(line("paper_table1: whole process vs Octave", f"{med['pztsim_t1_process'] * 1e3:.1f} ms (process)",
                   f"Octave ode45 {med['octave'] * 1e3:.0f} ms (in-process)", ratios["table1_vs_octave"], "-"))
    print(line("paper_robustness: cost per sample, 1 thread", f"{med['pztsim_study_sample'] * 1e3:.3f} ms",
               f"SciPy LSODA {med['scipy_study_sample'] * 1e3:.1f} ms", ratios["study_vs_scipy"], "study_vs_scipy"))
    print(line("floor: per run (designs + runs, traces)", f"{med['pztsim_per_run'] * 1e6:.0f} us",
               f"floor {med['floor_per_run'] * 1e6:.0f} us", ratios["floor_per_run"], "floor_per_run", "slower"))
    print(line("floor: whole process (HDF5 written)", f"{med['pztsim_t1_process'] * 1e3:.1f} ms",
               f"floor {med['floor_process'] * 1e3:.1f} ms", ratios["floor_process"], "floor_process", "slower"))
    print(line("full chain: 10 ms NSC step at 20 kHz", f"{med['chain_step'] * 1e3:.2f} ms", "real time 10 ms",
               ratios["chain_real_time"], "chain_real_time", "real time"))
    print(f"  {'':<44} (with its design made in the run too: {med['chain_step_with_design'] * 1e3:.2f} ms, "
          f"{10e-3 / med['chain_step_with_design']:.1f}x real time)")
    os.makedirs(os.path.dirname(os.path.abspath(a.json)), exist_ok=True)
    with open(a.json, "w") as f:
        json.dump({"machine": m, "rounds": a.rounds, "medians_s": med, "samples_s": samples, "ratios": ratios,
                   "targets": TARGETS}, f, indent=1)
    print(f"\ncompare: wrote {a.json}")


if __name__ == "__main__":
    main()
