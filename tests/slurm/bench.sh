#!/usr/bin/env bash
# tests/slurm/bench.sh - exercise and time scripts/slurm-local.sh over repeated start/stop cycles.
#
# Each cycle, in a fresh directory:
#   1. start the cluster (timed) with 2 CPUs
#   2. 6-task array: every task writes DIR/out.<index>; check all outputs
#   3. cancel one running array task (scancel JOB_3), check it is CANCELLED and its output is
#      missing, resubmit just that index (sbatch --array=3) and check it completes
#   4. 10-task array of `sleep 1` on 2 CPUs: makespan vs the 5 s ideal, delay from submission to
#      the first start, hand-off delay (a task ending -> the next one starting on its CPU)
#   5. stop the cluster (timed) and check that no process of the cluster is alive and that its
#      ports are no longer listening
# Running several cycles back to back proves the harness cleans up (processes, ports, state).
#
# Usage: tests/slurm/bench.sh [CYCLES]        (default 2)
# Exit codes: 0 all cycles ok, 77 Slurm cannot start here, 1 failure.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
harness="$here/../../scripts/slurm-local.sh"
cycles="${1:-2}"
export SLURM_LOCAL_CPUS=2   # the latency figures below assume 2 CPUs

now_ms() { local t="${EPOCHREALTIME/./}"; echo $((10#$t / 1000)); }
secs() { awk -v ms="$1" 'BEGIN { printf "%.2f", ms / 1000 }'; }
fail() { echo "bench: FAIL: $*" >&2; exit 1; }

# Poll until no task of JOB is queued (pending/running/completing); fail after $2 seconds.
wait_gone() {
  local job="$1" limit="${2:-60}" out deadline=$((SECONDS + ${2:-60}))
  while :; do
    if ! out="$(squeue -h -j "$job" -o %i 2>&1)"; then
      [[ "$out" == *"Invalid job id"* ]] && return 0
      fail "squeue -j $job: $out"
    fi
    [[ -z "$out" ]] && return 0
    ((SECONDS < deadline)) || fail "job $job still queued after ${limit}s"
    sleep 0.05
  done
}

job_state() { scontrol -o show job "$1" | grep -o 'JobState=[A-Z_]*' | head -n1 | cut -d= -f2; }

# Non-zombie processes still tied to DIR (command line or the harness's environment marker).
leftovers() {
  local dir="$1" f p st
  for f in $( { grep -lzsF -- "$dir/" /proc/[0-9]*/cmdline
                grep -lzsFx -- "SLURM_LOCAL_HARNESS_DIR=$dir" /proc/[0-9]*/environ; } 2>/dev/null | sort -u); do
    p="${f#/proc/}"; p="${p%%/*}"
    [[ "$p" == "$$" || "$p" == "$BASHPID" ]] && continue
    st="$(awk '{ sub(/.*\) /, ""); print $1 }' "/proc/$p/stat" 2>/dev/null || true)"
    [[ -z "$st" || "$st" == Z ]] && continue
    echo "$p $(tr '\0' ' ' </proc/"$p"/cmdline 2>/dev/null)"
  done
}

port_listening() {   # /proc/net/tcp state 0A = LISTEN
  local hex; hex="$(printf '%04X' "$1")"
  awk -v h="$hex" 'NR > 1 && $4 == "0A" { split($2, a, ":"); if (a[2] == h) found = 1 } END { exit !found }' \
    /proc/net/tcp /proc/net/tcp6 2>/dev/null
}

cleanup_dir=""
# shellcheck disable=SC2317  # invoked by the EXIT trap
on_exit() { [[ -z "$cleanup_dir" ]] || { "$harness" stop "$cleanup_dir" 2>/dev/null || true; rm -rf -- "$cleanup_dir"; }; }
trap on_exit EXIT

summary=()
for ((c = 1; c <= cycles; c++)); do
  dir="$(mktemp -d /tmp/slurm-bench.XXXXXX)"; cleanup_dir="$dir"
  echo "bench: ---- cycle $c in $dir" >&2

  # 1. start
  t0="$(now_ms)"
  rc=0; env_line="$("$harness" start "$dir")" || rc=$?
  [[ $rc -eq 0 ]] || { [[ $rc -eq 77 ]] && { echo "bench: SKIP" >&2; exit 77; }; fail "start exited $rc"; }
  t_start=$(($(now_ms) - t0))
  eval "$env_line"
  ports="$(awk -F= '/^Slurm(ctld|d)Port=/ { print $2 }' "$SLURM_CONF" | tr '\n' ' ')"

  # 2. 6-task array
  t0="$(now_ms)"
  job="$(sbatch --parsable --array=0-5 --output="$dir/slurm-%A_%a.out" \
           --wrap "echo task \$SLURM_ARRAY_TASK_ID > $dir/out.\$SLURM_ARRAY_TASK_ID")"
  wait_gone "$job"
  for i in 0 1 2 3 4 5; do
    [[ "$(cat "$dir/out.$i" 2>/dev/null)" == "task $i" ]] || fail "out.$i wrong or missing"
  done
  t_six=$(($(now_ms) - t0))

  # 3. cancel a running task, resubmit that index
  t0="$(now_ms)"
  wrap="sleep 2; echo task \$SLURM_ARRAY_TASK_ID > $dir/c.\$SLURM_ARRAY_TASK_ID"
  job="$(sbatch --parsable --array=0-5 --output="$dir/c-%A_%a.out" --wrap "$wrap")"
  deadline=$((SECONDS + 30))
  until [[ -n "$(squeue -h -j "${job}_3" -t R -o %i 2>/dev/null)" ]]; do
    ((SECONDS < deadline)) || fail "task ${job}_3 never ran"
    sleep 0.05
  done
  scancel "${job}_3"
  wait_gone "$job"
  [[ "$(job_state "${job}_3")" == CANCELLED ]] || fail "${job}_3 is $(job_state "${job}_3"), not CANCELLED"
  [[ ! -e "$dir/c.3" ]] || fail "cancelled task 3 still wrote its output"
  for i in 0 1 2 4 5; do [[ -e "$dir/c.$i" ]] || fail "c.$i missing"; done
  job2="$(sbatch --parsable --array=3 --output="$dir/c-%A_%a.out" --wrap "$wrap")"
  wait_gone "$job2"
  [[ "$(job_state "${job2}_3")" == COMPLETED ]] || fail "resubmitted ${job2}_3 is $(job_state "${job2}_3")"
  [[ "$(cat "$dir/c.3")" == "task 3" ]] || fail "resubmitted task 3 did not write c.3"
  t_cancel=$(($(now_ms) - t0))

  # 4. 10 x sleep 1 on 2 CPUs
  mkdir -p "$dir/lat"
  wrap="echo \${EPOCHREALTIME/./} > $dir/lat/\$SLURM_ARRAY_TASK_ID.start; sleep 1;"
  wrap+=" echo \${EPOCHREALTIME/./} > $dir/lat/\$SLURM_ARRAY_TASK_ID.end"
  t_sub="$(now_ms)"
  job="$(sbatch --parsable --array=0-9 --output=/dev/null --wrap "bash -c '$wrap'")"
  wait_gone "$job"
  t_ten=$(($(now_ms) - t_sub))
  lat="$(for i in 0 1 2 3 4 5 6 7 8 9; do
           echo "$(cat "$dir/lat/$i.start") $(cat "$dir/lat/$i.end")"
         done | sort -n | awk -v sub_us="$((t_sub * 1000))" '
           { s[NR] = $1; e[NR] = $2 }
           END {
             first = (s[1] - sub_us) / 1e6
             # 2 CPUs: task k (by start order) takes the CPU freed by task k-2.
             for (k = 3; k <= NR; k++) { g = (s[k] - e[k - 2]) / 1e6; sum += g; if (g > max) max = g }
             printf "first start +%.2f s, hand-off mean %.2f s max %.2f s", first, sum / (NR - 2), max
           }')"

  # 5. stop + leftovers
  t0="$(now_ms)"
  "$harness" stop "$dir"
  t_stop=$(($(now_ms) - t0))
  left="$(leftovers "$dir")"
  [[ -z "$left" ]] || fail "processes left after stop: $left"
  for p in $ports; do port_listening "$p" && fail "port $p still listening after stop"; done
  unset SLURM_CONF
  rm -rf -- "$dir"; cleanup_dir=""

  line="cycle $c: start $(secs "$t_start") s | 6-task array $(secs "$t_six") s |"
  line+=" cancel+resubmit $(secs "$t_cancel") s | 10 x sleep 1 on 2 CPUs $(secs "$t_ten") s"
  line+=" (ideal 5.00; $lat) | stop $(secs "$t_stop") s | ports $ports freed, no processes left"
  summary+=("$line")
  echo "bench: $line" >&2
done

echo "bench: ==== summary" >&2
printf 'bench: %s\n' "${summary[@]}" >&2
echo "bench: PASS ($cycles cycles)" >&2
