#!/usr/bin/env bash
# bench/sweep_overhead.sh - what a sweep costs through Slurm, and how fast shards merge.
#
# The same 10-run sweep (seeds 0..9 of a simulator config whose runs take about 10-20 s each on
# one core) is run twice on this machine:
#   1. `pcid sweep local -j 2`: two `pcid sweep task` processes at a time;
#   2. through a throw-away single-node Slurm with 2 CPUs (scripts/slurm-local.sh), one array
#      task per run with --cpus-per-task=1: from `pcid sweep slurm --submit` until
#      `pcid sweep status --wait` sees every task done (cluster start and stop not counted).
# Target: Slurm wall time <= 1.2 x local wall time. Then the 10 Slurm shards are merged
# (`pcid merge`, rows per second), merged again (must add nothing and leave the file's bytes
# as they were), and the merged rows are checked against the local sweep's (`pcid dump`).
#
# Both run inside one cluster start (its start and stop are not timed), local first, and with
# BENCH_ROUNDS=N (default 1) N times alternately: the machine's load is printed with each figure.
#
# Usage: bench/sweep_overhead.sh [BUILD_DIR]    (default: build; BENCH_KEEP=1 keeps the files)
# Exit codes: 0 measured (the ratio is reported, not enforced), 77 Slurm cannot start, 1 error.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
pcid="$build/eval/pcid"
harness="$root/scripts/slurm-local.sh"
[[ -x "$pcid" ]] || { echo "sweep_overhead: no $pcid (build first)" >&2; exit 1; }

now_ms() { local t="${EPOCHREALTIME/./}"; echo $((10#$t / 1000)); }
secs() { awk -v ms="$1" 'BEGIN { printf "%.1f", ms / 1000 }'; }

# ---------------------------------------------------------------- inside the cluster
# Round r: the local sweep into local-r, then the Slurm sweep into slurm-r, each timed; the two
# alternate so that a change in the machine's load between them shows as a spread of ratios.
if [[ "${2:-}" == --inner ]]; then
  work="$3" rounds="$4"
  for ((r = 1; r <= rounds; r++)); do
    echo "sweep_overhead: round $r: 10 runs with pcid sweep local -j 2 (load: $(cut -d' ' -f1-3 /proc/loadavg)) ..." >&2
    t0="$(now_ms)"
    "$pcid" sweep local "$work/sweep.toml" --out "$work/local-$r" -j 2 >"$work/local-$r.out" 2>&1 ||
      { cat "$work/local-$r.out" >&2; exit 1; }
    echo "$(($(now_ms) - t0)) $(cut -d' ' -f1 /proc/loadavg)" >>"$work/local.ms"
    echo "sweep_overhead: round $r: the same 10 runs through Slurm (load: $(cut -d' ' -f1-3 /proc/loadavg)) ..." >&2
    t0="$(now_ms)"
    "$pcid" sweep slurm "$work/sweep.toml" --out "$work/slurm-$r" --submit >&2
    "$pcid" sweep status "$work/slurm-$r" --wait --interval 0.25 >"$work/slurm-$r.status" || {
      cat "$work/slurm-$r.status" >&2
      exit 1
    }
    echo "$(($(now_ms) - t0)) $(cut -d' ' -f1 /proc/loadavg)" >>"$work/slurm.ms"
  done
  exit 0
fi

# ---------------------------------------------------------------- outside
work="$(mktemp -d /tmp/pcid-bench.XXXXXX)"
# shellcheck disable=SC2317  # invoked by the EXIT trap
cleanup() { if [[ "${BENCH_KEEP:-0}" == 1 ]]; then echo "kept $work" >&2; else rm -rf -- "$work"; fi; }
trap cleanup EXIT
cat >"$work/medium.toml" <<'EOF'
num_threads = 1
[ensemble]
samples = 2048
max_iterations = 20
[history]
samples = 2048
max_iterations = 20
[direct]
samples = 1024
max_iterations = 100
[variable_horizon]
samples = 1024
max_iterations = 100
[intervals]
replicates = 500
EOF
cat >"$work/sweep.toml" <<'EOF'
config = "medium.toml"
seeds = "0..9"
[slurm]
job_name = "pcid-bench"
cpus_per_task = 1
EOF

rounds="${BENCH_ROUNDS:-1}"
rc=0
SLURM_LOCAL_CPUS=2 "$harness" run "$work/c" -- "$0" "$build" --inner "$work" "$rounds" || rc=$?
[[ $rc -eq 77 ]] && { echo "sweep_overhead: Slurm cannot start here; skipped" >&2; exit 77; }
[[ $rc -eq 0 ]] || { echo "sweep_overhead: the sweeps failed (exit $rc)" >&2; exit 1; }
for ((r = 1; r <= rounds; r++)); do
  read -r l_ms l_load < <(sed -n "${r}p" "$work/local.ms")
  read -r s_ms s_load < <(sed -n "${r}p" "$work/slurm.ms")
  echo "sweep_overhead: round $r: local -j 2: $(secs "$l_ms") s (1-min load after: $l_load);" \
    "Slurm: $(secs "$s_ms") s (load after: $s_load); ratio" \
    "$(awk -v s="$s_ms" -v l="$l_ms" 'BEGIN { printf "%.3f", s / l }')"
done
t_local="$(awk '{ t += $1 } END { print t }' "$work/local.ms")"
t_slurm="$(awk '{ t += $1 } END { print t }' "$work/slurm.ms")"
ln -s "slurm-$rounds" "$work/slurm"
ln -s "local-$rounds" "$work/local"

t0="$(now_ms)"
merge1="$("$pcid" merge "$work/merged.sqlite" "$work/slurm")"
t_merge=$(($(now_ms) - t0))
rows="$(tail -n 1 <<<"$merge1" | sed -n 's/.*run(s), \([0-9]*\) rows.*/\1/p')"
counts() {
  sqlite3 "$1" "SELECT (SELECT COUNT(*) FROM runs) || ' runs, ' || (SELECT COUNT(*) FROM windows)
    || ' windows, ' || (SELECT COUNT(*) FROM scores) || ' scores, ' || (SELECT COUNT(*) FROM
    intervals) || ' intervals'"
}
bytes_before="$(sha256sum <"$work/merged.sqlite")" counts_before="$(counts "$work/merged.sqlite")"
merge2="$("$pcid" merge "$work/merged.sqlite" "$work/slurm")"
bytes_after="$(sha256sum <"$work/merged.sqlite")" counts_after="$(counts "$work/merged.sqlite")"
"$pcid" merge "$work/local-merged.sqlite" "$work/local" >/dev/null
"$pcid" dump --db "$work/local-merged.sqlite" >"$work/local.dump"
"$pcid" dump --db "$work/merged.sqlite" >"$work/slurm.dump"

ratio="$(awk -v s="$t_slurm" -v l="$t_local" 'BEGIN { printf "%.3f", s / l }')"
verdict="$(awk -v r="$ratio" 'BEGIN { print (r <= 1.2 ? "met" : "NOT met") }')"
echo "sweep_overhead: $rounds round(s): local -j 2: $(secs "$t_local") s; Slurm: $(secs "$t_slurm") s;" \
  "ratio $ratio (target <= 1.2: $verdict)"
echo "sweep_overhead: merge of 10 shards: $rows rows in $(secs "$t_merge") s wall" \
  "($(awk -v r="$rows" -v ms="$t_merge" 'BEGIN { printf "%.0f", r / (ms / 1000) }') rows/s," \
  "pcid's own timing: $(tail -n 1 <<<"$merge1" | sed -n 's/.*(\(.*rows\/s\)).*/\1/p'))"
echo "sweep_overhead: merge again: $(tail -n 1 <<<"$merge2" | cut -d';' -f1);" \
  "file bytes $([[ "$bytes_before" == "$bytes_after" ]] && echo unchanged || echo CHANGED);" \
  "rows $counts_before before, $counts_after after"
echo "sweep_overhead: merged Slurm rows vs local sweep rows (pcid dump):" \
  "$(cmp -s "$work/local.dump" "$work/slurm.dump" && echo identical || echo DIFFERENT)"
