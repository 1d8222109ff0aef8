#!/usr/bin/env bash
# The default run on the real PushT replay buffer, measured against pcid's accuracy, detection,
# convergence, speed and memory targets.
# Usage: bench/pusht_targets.sh [BUILD_DIR] [DATA_DIR] [CONFIG]
#   CONFIG  default: the built-in configs/pusht.toml (bench/paper_arch.sh passes the paper's nets)
# Environment: PCID_TARGET_WALL, the wall-time bound in seconds (default 30).
# Prints one line per target with the measured figure and PASS/FAIL; exits 1 if any target fails.
set -euo pipefail
build=${1:-build}
data=${2:-${PCID_DATA_DIR:-$(dirname "$0")/../../shared/data/pusht}}
zarr="$data/pusht_cchi_v7_replay.zarr"
[ -d "$zarr" ] || { echo "pusht_targets: $zarr not found (pass DATA_DIR or set PCID_DATA_DIR)"; exit 2; }
config=${3:-}
wall_bound=${PCID_TARGET_WALL:-30}
out=$(mktemp -d)
db="$out/targets.sqlite"
args=()
[ -n "$config" ] && args=(--config "$config")

/usr/bin/time -f "%e %M" -o "$out/time" "$build/eval/pcid" run "${args[@]}" --data "$zarr" \
  --db "$db" > "$out/run.log" 2>&1 || { cat "$out/run.log"; exit 1; }
read -r wall rss_kb < "$out/time"

q() { sqlite3 "$db" "$1"; }
param() { q "SELECT value FROM run_params WHERE run_id = 1 AND name = '$1'"; }
auc() { q "SELECT value FROM metrics WHERE run_id = 1 AND channel = '$1' AND subset = 'pooled' AND metric = 'auc'"; }

fail=0
check() {  # name measured op bound
  local ok
  ok=$(awk -v m="$2" -v b="$4" -v op="$3" 'BEGIN { print (op == "<=" ? (m <= b) : (m >= b)) }')
  printf '%-40s %-14s %s %-10s %s\n' "$1" "$2" "$3" "$4" "$([ "$ok" = 1 ] && echo PASS || echo FAIL)"
  [ "$ok" = 1 ] || fail=1
}
rel() { awk -v a="$1" -v b="$2" 'BEGIN { d = (a - b) / b; if (d < 0) d = -d; printf "%.3g", d }'; }

echo "pcid run (${config:-built-in default config}) on $zarr ($(nproc) cores)"
check "rollout RMSE_32 ensemble (mean)" "$(param rollout_rmse_mean_ensemble)" "<=" 0.0100
check "rollout RMSE_32 history (mean)" "$(param rollout_rmse_mean_history)" "<=" 0.0010
check "rollout RMSE_32 direct (mean)" "$(param rollout_rmse_mean_direct)" "<=" 0.0226
check "plant one-step RMS (standardized)" "$(param plant_rms)" "<=" 1e-4
check "plant k_p relative error" "$(rel "$(param plant_kp)" 100)" "<=" 0.001
check "plant k_v relative error" "$(rel "$(param plant_kv)" 20)" "<=" 0.001
check "pooled AUC d_rms" "$(auc d_rms)" ">=" 0.98
check "pooled AUC d_plant" "$(auc d_plant)" ">=" 0.999
check "fits not ended by a tolerance" "$(q "SELECT COUNT(*) FROM fits WHERE run_id = 1 AND termination != 'CONVERGENCE'")" "<=" 0
check "wall time, whole run (s)" "$wall" "<=" "$wall_bound"
check "peak memory (MiB)" "$(awk -v k="$rss_kb" 'BEGIN { printf "%.0f", k / 1024 }')" "<=" 2048
echo
echo "rollout std: ensemble $(param rollout_rmse_std_ensemble), history $(param rollout_rmse_std_history), direct $(param rollout_rmse_std_direct)"
echo "plant: k_p $(param plant_kp) +- $(param plant_kp_se), k_v $(param plant_kv) +- $(param plant_kv_se)"
echo "fits:"
q "SELECT printf('  %-9s %d  %-20s %4d it  %.4g -> %.4g  %.1f s', predictor, member, minimizer, iterations, initial_cost, final_cost, seconds) FROM fits WHERE run_id = 1 ORDER BY predictor, member"
echo "database: $db"
exit $fail
