#!/usr/bin/env bash
# Installs pcid's build and test dependencies from Debian 12 packages. Idempotent: packages that are
# already installed are left alone, and apt-get is only called when something is missing.
#
# Usage: scripts/install-deps.sh [--slurm] [--fuzz]
#   (no option)  what the build and the README's test command need
#   --slurm      also Slurm and munge, for the cluster path and its test against a local Slurm
#                (tests/slurm; skipped without them)
#   --fuzz       also clang-14 and libFuzzer, for bench/fuzz.sh (the corpus replays in the test
#                suite need neither)
set -euo pipefail

packages=(
  build-essential cmake pkg-config clang-format
  libceres-dev libeigen3-dev libboost-dev libboost-program-options-dev
  libsqlite3-dev sqlite3 libgtest-dev libgmock-dev libbenchmark-dev
  libblosc-dev nlohmann-json3-dev libtomlplusplus-dev libhdf5-dev hdf5-tools libchipmunk-dev
  python3-dev python3-pybind11 pybind11-dev python3-numpy python3-pandas python3-pytest
  python3-sklearn
  chromium
)

for arg in "$@"; do
  case "$arg" in
    --slurm) packages+=(slurm-wlm munge) ;;
    --fuzz) packages+=(clang-14 libclang-rt-14-dev llvm-14) ;;
    -h | --help)
      sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'
      exit 0
      ;;
    *)
      echo "install-deps: unknown option '$arg' (have --slurm, --fuzz)" >&2
      exit 2
      ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
