#!/usr/bin/env bash
# How far window-level scores move under a tiny perturbation of the input: the same config and
# seed run on the PushT CSV as stored and on a copy with every state and command value multiplied
# by (1 + 1e-7 g), g ~ N(0, 1) (bench/perturb_csv.py); bench/score_drift.py then prints, per
# channel, the relative change of each window's score at the median, the 99th percentile and the
# maximum. Converged fits keep the 99th percentile of d_rms, u and r_spread near 1e-3; fits
# stopped at an iteration cap moved them by tens of percent.
#
# Usage: bench/sensitivity.sh [BUILD_DIR] [DATA_DIR] [CONFIG]
#   BUILD_DIR  default build;  DATA_DIR  default ../shared/data/pusht (holds pusht.csv)
#   CONFIG     default: the built-in configs/pusht.toml
# Environment: PCID_SENSITIVITY_EPS (default 1e-7), PCID_SENSITIVITY_OUT (default a temp dir).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
data=${2:-$root/../shared/data/pusht}
config=${3:-}
eps=${PCID_SENSITIVITY_EPS:-1e-7}
out=${PCID_SENSITIVITY_OUT:-$(mktemp -d)}
pcid=$build/eval/pcid
[ -x "$pcid" ] || { echo "sensitivity.sh: $pcid not found (build first)" >&2; exit 2; }
[ -f "$data/pusht.csv" ] || { echo "sensitivity.sh: $data/pusht.csv not found" >&2; exit 2; }
py=/usr/bin/python3

"$py" "$root/bench/perturb_csv.py" "$data/pusht.csv" "$out/as_stored.csv" --eps 0
"$py" "$root/bench/perturb_csv.py" "$data/pusht.csv" "$out/perturbed.csv" --eps "$eps"
args=()
[ -n "$config" ] && args=(--config "$config")
for name in as_stored perturbed; do
  rm -f "$out/$name.sqlite"*
  /usr/bin/time -f "$name: %e s wall" "$pcid" run "${args[@]}" --data "$out/$name.csv" \
    --db "$out/$name.sqlite" > "$out/$name.log" 2>&1 || { cat "$out/$name.log"; exit 1; }
  tail -1 "$out/$name.log"
done
echo "fits (as stored): predictor, fits, mean and max iterations, terminations, seconds"
sqlite3 "$out/as_stored.sqlite" "SELECT predictor, COUNT(*), ROUND(AVG(iterations)), \
  MAX(iterations), GROUP_CONCAT(DISTINCT termination), ROUND(SUM(seconds), 1) FROM fits \
  GROUP BY predictor"
echo "relative change of window-level scores, input perturbed by $eps (relative):"
"$py" "$root/bench/score_drift.py" "$out/as_stored.sqlite" "$out/perturbed.sqlite" \
  --channels d_rms,u,r_spread,d_max,r_state
echo "databases and logs in $out"
