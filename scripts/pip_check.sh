#!/usr/bin/env bash
# scripts/pip_check.sh - `pip install .` into a fresh virtual environment, then use what it
# installed as a user would: the pcid command (--help, a small run on the embedded simulator) and
# the Python package (load the run's models, score one proposal, read the database).
#
# Usage: scripts/pip_check.sh [--build-dir DIR] [VENV_DIR]
#   VENV_DIR     the virtual environment to make (default: a new temporary one, removed after)
#   --build-dir  CMake's build directory for scikit-build-core (default: a temporary one, so the
#                whole C++ build runs, ~11 minutes on two cores). CI passes its release tree,
#                already compiled with the same flags, so that only linking and installing run.
# Prints the install time. Needs the C++ libraries of scripts/install-deps.sh and Python's
# package index (for scikit-build-core, numpy and pandas).
set -euo pipefail
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir=()
if [[ "${1:-}" == --build-dir ]]; then
  dir="$(cd "$2" && pwd)"
  build_dir=(--config-settings="build-dir=$dir")
  # scikit-build-core picks Ninja where it finds one; a tree already configured keeps its own.
  generator="$(sed -n 's/^CMAKE_GENERATOR:INTERNAL=//p' "$dir/CMakeCache.txt" 2>/dev/null || true)"
  if [[ -n "$generator" ]]; then export CMAKE_GENERATOR="$generator"; fi
  shift 2
fi
venv="${1:-}" own_venv=0
if [[ -z "$venv" ]]; then
  venv="$(mktemp -d /tmp/pcid-pip.XXXXXX)" own_venv=1
fi
work="$(mktemp -d /tmp/pcid-pip-run.XXXXXX)"
cleanup() {
  rm -rf "$work"
  if ((own_venv)); then rm -rf "$venv"; fi
}
trap cleanup EXIT
/usr/bin/python3 -m venv "$venv"
start=$SECONDS
CMAKE_BUILD_PARALLEL_LEVEL="${CMAKE_BUILD_PARALLEL_LEVEL:-2}" \
  "$venv/bin/pip" install --quiet --disable-pip-version-check "${build_dir[@]}" "$src"
echo "pip_check: pip install . took $((SECONDS - start)) s"

help="$("$venv/bin/pcid" --help)"
[[ "$help" == *"Usage: pcid <command>"* ]] || { echo "pip_check: pcid --help: $help" >&2; exit 1; }
"$venv/bin/pcid" run --config "$src/tests/fixtures/regression.toml" --db "$work/r.sqlite" \
  >"$work/run.log" 2>&1 || { cat "$work/run.log" >&2; exit 1; }
cd "$work"  # import the installed package, not the source tree's
"$venv/bin/python" - "$work" <<'PY'
import sys

import numpy as np
import pcid

work = sys.argv[1]
assert pcid.__file__.startswith(sys.prefix), pcid.__file__
monitor = pcid.Monitor.load(f"{work}/r.run1.model.json")
K, d_z, d_a = monitor.shape.horizon, monitor.shape.state_dim, monitor.shape.command_dim
rng = np.random.default_rng(0)
scores = monitor.score(rng.normal(size=(K + 1, d_z)), rng.normal(size=(K, d_a)))
assert np.isfinite(scores["d_rms"]) and isinstance(scores["trigger"], bool)
with pcid.Results(f"{work}/r.sqlite") as results:
    assert results.runs().status.tolist() == ["complete"]
print(f"pip_check: pcid {pcid.__version__} from {pcid.__file__}: one proposal scored, "
      f"d_rms = {scores['d_rms']:.4g}")
PY
