#!/usr/bin/env bash
# Runs each libFuzzer target of a fuzz build (see `make fuzz`) for SECONDS seconds,
# one after the other, and prints one line per target with its runs, speed and
# coverage. Exits non-zero when a target finds a crash, a leak, a timeout or an
# out-of-memory (libFuzzer's own exit status), or when a target is missing.
#
# Usage: tools/run-fuzz.sh BUILD_DIR [SECONDS] [TARGET...]
# Everything it writes is under BUILD_DIR/tests/fuzz/run/TARGET/: corpus/ (the
# inputs libFuzzer adds; the seeds are read from BUILD_DIR/tests/fuzz/seeds and
# tests/fuzz/seeds), artifacts/ (crash-*, leak-*, timeout-*, oom-* inputs), log.
set -uo pipefail

build=${1:?usage: run-fuzz.sh BUILD_DIR [SECONDS] [TARGET...]}
seconds=${2:-60}
shift $(( $# >= 2 ? 2 : 1 ))
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then targets=(quantity set_path schema); fi
src=$(cd "$(dirname "$0")/.." && pwd)
fuzz_dir="$build/tests/fuzz"
# One input may take this long before libFuzzer calls it a timeout (seconds).
per_input_timeout=${FUZZ_TIMEOUT:-30}

# The longest input of each target: a quantity or a --set option is a short text
# (the parsers' "did you mean" is quadratic in the length), a scenario a file; the
# schema target skips longer inputs itself (tests/fuzz/fuzz_schema.cpp).
max_len() {
  case "$1" in
    quantity) echo 128 ;;
    set_path) echo 512 ;;
    *) echo 8192 ;;
  esac
}

status=0
for t in "${targets[@]}"; do
  exe="$fuzz_dir/fuzz_$t"
  run="$fuzz_dir/run/$t"
  if [ ! -x "$exe" ]; then
    echo "fuzz_$t: missing ($exe; build the fuzz_targets target first)"
    status=1
    continue
  fi
  mkdir -p "$run/corpus" "$run/artifacts"
  seeds=("$fuzz_dir/seeds/$t")
  if [ -d "$src/tests/fuzz/seeds/$t" ]; then seeds+=("$src/tests/fuzz/seeds/$t"); fi
  "$exe" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout="$per_input_timeout" -max_len="$(max_len "$t")" \
    -dict="$fuzz_dir/$t.dict" -artifact_prefix="$run/artifacts/" -print_final_stats=1 \
    "$run/corpus" "${seeds[@]}" >"$run/log" 2>&1
  rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$run/log" | tail -1)
  speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$run/log" | tail -1)
  last=$(grep -E '^#[0-9]+' "$run/log" | grep -E 'cov: ' | tail -1)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  corp=$(sed -n 's/.* corp: \([0-9]*\/[0-9A-Za-z]*\).*/\1/p' <<<"$last")
  if [ $rc -eq 0 ]; then
    verdict=ok
  else
    verdict="FAILED (exit $rc; artefacts in $run/artifacts, log $run/log)"
    status=1
  fi
  echo "fuzz_$t: ${runs:-?} runs in ${seconds} s (${speed:-?} exec/s), cov ${cov:-?}, ft ${ft:-?}, corpus ${corp:-?}: $verdict"
  if [ $rc -ne 0 ]; then grep -E 'ERROR: |fuzz finding|SUMMARY' "$run/log" | head -5 | sed 's/^/  /'; fi
done
exit $status
