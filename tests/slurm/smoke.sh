#!/usr/bin/env bash
# tests/slurm/smoke.sh - end-to-end smoke test of scripts/slurm-local.sh.
#
# Brings up a throw-away single-node Slurm cluster with `slurm-local.sh run`, submits a 6-task
# job array whose tasks each write DIR/out.<index>, waits for the array to leave the queue
# (squeue polling; the cluster has no accounting, so no sacct), checks every task's state and
# output, and lets the harness stop the cluster.
#
# Exit codes (CTest/automake convention): 0 pass, 77 skip (Slurm cannot start on this machine),
# 1 failure. SLURM_LOCAL_STRICT=1 turns a start failure into 1 as well.
# Usage: tests/slurm/smoke.sh            (SMOKE_KEEP=1 keeps the cluster directory)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
harness="$here/../../scripts/slurm-local.sh"
tasks=6
wait_secs="${SMOKE_TIMEOUT:-60}"

# ---------------------------------------------------------------- inside the cluster
# Runs as the harness's COMMAND, with SLURM_CONF pointing at the throw-away cluster.
if [[ "${1:-}" == --inner ]]; then
  dir="$2"
  fail() { echo "smoke: FAIL: $*" >&2; squeue >&2 || true; scontrol -o show job >&2 || true; exit 1; }

  wrap="echo task \$SLURM_ARRAY_TASK_ID > $(printf %q "$dir")/out.\$SLURM_ARRAY_TASK_ID"
  job="$(sbatch --parsable --array=0-$((tasks - 1)) --job-name=smoke \
           --output="$dir/slurm-%A_%a.out" --wrap "$wrap")" || fail "sbatch failed"
  job="${job%%;*}"   # --parsable prints "jobid[;cluster]"
  echo "smoke: submitted array job $job" >&2

  # Poll until no task of the array is pending/running/completing. Stop on a squeue error
  # (slurmctld gone) instead of mistaking the empty output for success.
  deadline=$((SECONDS + wait_secs))
  while :; do
    if ! queued="$(squeue -h -j "$job" -o %i 2>&1)"; then
      [[ "$queued" == *"Invalid job id"* ]] && break   # record already purged: finished
      fail "squeue failed: $queued"
    fi
    [[ -z "$queued" ]] && break
    ((SECONDS < deadline)) || fail "array $job still queued after ${wait_secs}s"
    sleep 0.2
  done

  # Every task COMPLETED with exit code 0 (job records stay for MinJobAge=300 s).
  states="$(scontrol -o show job "$job" | grep -o 'JobState=[A-Z_]* .*ExitCode=[0-9:]*' |
            awk '{ print $1, $NF }' | sort | uniq -c)"
  echo "smoke: task states: $(tr -s ' \n' ' ' <<<"$states")" >&2
  [[ "$(scontrol -o show job "$job" | grep -c 'JobState=COMPLETED .*ExitCode=0:0')" -eq $tasks ]] ||
    fail "not all $tasks tasks COMPLETED with ExitCode=0:0"

  for ((i = 0; i < tasks; i++)); do
    [[ -f "$dir/out.$i" ]] || fail "missing $dir/out.$i"
    [[ "$(cat "$dir/out.$i")" == "task $i" ]] || fail "$dir/out.$i holds '$(cat "$dir/out.$i")'"
  done
  echo "smoke: all $tasks outputs present and correct" >&2
  exit 0
fi

# ---------------------------------------------------------------- outside
# Short directory on purpose: unix socket paths inside it must stay under 108 bytes.
dir="$(mktemp -d /tmp/slurm-smoke.XXXXXX)"
# shellcheck disable=SC2317  # invoked by the EXIT trap
cleanup() { if [[ "${SMOKE_KEEP:-0}" == 1 ]]; then echo "smoke: kept $dir" >&2; else rm -rf -- "$dir"; fi; }
trap cleanup EXIT

rc=0
"$harness" run "$dir" -- "$here/smoke.sh" --inner "$dir" || rc=$?
case "$rc" in
  0)  echo "smoke: PASS" >&2; exit 0 ;;
  77) echo "smoke: SKIP (Slurm cannot start here)" >&2; exit 77 ;;
  *)  echo "smoke: FAIL (exit $rc); logs:" >&2
      for f in slurmctld.log slurmd.log munged.log; do
        [[ -s "$dir/$f" ]] && { echo "---- $f" >&2; tail -n 20 "$dir/$f" >&2; }
      done
      exit 1 ;;
esac
