#!/usr/bin/env bash
# make lint: clang-format and clang-tidy over pztsim's production code (core,
# models, controllers, scenarios, output, cli; not tests/ or bench/, to keep CI
# time). The rules are .clang-format and .clang-tidy at the top of the tree.
#   tools/lint.sh BUILD_DIR [FILE...]
# BUILD_DIR holds compile_commands.json; FILEs (production sources or headers)
# narrow the run to them, e.g. those a change touched: tools/lint.sh build-lint
# $(git diff --name-only main).
# Exit status 0 when both pass; 1 with every finding printed otherwise.
set -uo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
build=${1:?usage: tools/lint.sh BUILD_DIR [FILE...]}
shift
jobs=${JOBS:-$(nproc)}
[ -f "$build/compile_commands.json" ] || { echo "lint: no $build/compile_commands.json" >&2; exit 2; }

mapfile -t files < <(git ls-files 'core/*.cpp' 'core/*.hpp' 'models/*.cpp' 'models/*.hpp' \
  'controllers/*.cpp' 'controllers/*.hpp' 'scenarios/*.cpp' 'scenarios/*.hpp' \
  'output/*.cpp' 'output/*.hpp' 'cli/*.cpp' 'cli/*.hpp')
if [ $# -gt 0 ]; then
  chosen=()
  for f in "${files[@]}"; do
    for g in "$@"; do [ "$f" = "$g" ] && chosen+=("$f"); done
  done
  files=("${chosen[@]}")
fi
sources=()
for f in "${files[@]}"; do [[ $f == *.cpp ]] && sources+=("$f"); done

status=0
start=$SECONDS
if ! clang-format --dry-run --Werror "${files[@]}" 2>"$build/clang-format.log"; then
  n=$(grep -c 'clang-format-violations' "$build/clang-format.log")
  head -n 60 "$build/clang-format.log"
  echo "lint: clang-format: $n places differ from .clang-format (fix: clang-format -i FILE)"
  status=1
else
  echo "lint: clang-format: ${#files[@]} files ok"
fi

# One clang-tidy per translation unit, $jobs at a time; headers of pztsim are
# checked through the sources that include them.
log="$build/clang-tidy.log"
: >"$log"
printf '%s\n' "${sources[@]}" | xargs -P "$jobs" -I{} sh -c \
  'out=$(clang-tidy --quiet -p "$1" --header-filter="^$2/(core|models|controllers|scenarios|output|cli)/" \
         --extra-arg=-Wno-unknown-warning-option "$3" 2>&1) || { printf "%s\n" "$out" >>"$4"; exit 1; }' \
  _ "$build" "$root" {} "$log"
if [ $? -ne 0 ] || grep -q 'error:\|warning:' "$log"; then
  grep -E 'error:|warning:' "$log" | grep -v 'warnings generated' | sort -u
  echo "lint: clang-tidy: $(grep -E '(error|warning):' "$log" | grep -v 'warnings generated' | sort -u | wc -l) findings in ${#sources[@]} sources"
  status=1
else
  echo "lint: clang-tidy: ${#sources[@]} sources ok"
fi
echo "lint: $((SECONDS - start)) s"
exit $status
