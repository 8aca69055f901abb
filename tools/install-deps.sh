#!/usr/bin/env bash
# Installs the Debian packages pztsim needs to build, test and plot, and, on
# request, those of the reliability tools:
#   bash tools/install-deps.sh            build, test, plot, the Python module and its
#                                         tests (make test, make demo)
#   bash tools/install-deps.sh lint       + clang-format, clang-tidy (make lint)
#   bash tools/install-deps.sh fuzz       + clang and its runtime libraries (make fuzz)
#   bash tools/install-deps.sh coverage   + gcovr (make coverage)
#   bash tools/install-deps.sh bench      + GNU Octave and its control package
#                                         (the peers of bench/peers/, not make test)
# Idempotent: packages already present are not touched, and apt-get runs only
# when something is missing.
set -euo pipefail

packages=(
  build-essential cmake gfortran
  libsundials-dev libeigen3-dev libboost-dev libhdf5-dev librandom123-dev
  libyaml-cpp-dev libcli11-dev libslicot-dev liblapack-dev libblas-dev
  libgtest-dev googletest libbenchmark-dev
  python3-h5py python3-matplotlib python3-numpy python3-scipy python3-yaml
  ninja-build libopenmpi-dev openmpi-bin libnlopt-dev coinor-libclp-dev pkg-config
  pybind11-dev python3-dev python3-pandas python3-pytest python3-tqdm
)

for group in "$@"; do
  case "$group" in
    lint) packages+=(clang-format clang-tidy) ;;
    # libclang-rt-14-dev holds libFuzzer and the sanitizer runtimes of clang;
    # --no-install-recommends would leave it out.
    fuzz) packages+=(clang libclang-rt-14-dev) ;;
    coverage) packages+=(gcovr) ;;
    # octave-cli runs bench/peers/octave_paper_table1.m: ode45, and care() of
    # the control package; HDF5 output is built into Octave.
    bench) packages+=(octave octave-control) ;;
    *) echo "install-deps: unknown group '$group' (known: lint, fuzz, coverage, bench)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
