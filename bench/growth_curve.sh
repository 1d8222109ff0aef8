#!/usr/bin/env bash
# How the default run grows with the data: the embedded simulator at 206, 618 and 2,060 episodes
# and the real PushT replay with each episode read 1, 3 and 10 times (data.repeat, fresh noise of
# data.repeat_noise px per copy), one run each, then both 1x runs again to show the machine's
# noise. data.max_frames is raised to 10^7 in every run so that it caps none of them.
# Usage: bench/growth_curve.sh [BUILD_DIR] [DATA_DIR] [CSV]
#   CSV  default: growth_curve.csv in the run directory (a fresh temporary directory)
# Prints one row per run: episodes kept (and of them test episodes, the bootstrap's clusters),
# frames read, wall seconds, user CPU seconds, peak RSS (MiB, /usr/bin/time's "Maximum resident
# set size") and each stage's wall seconds from the run's stage clock; then time and memory at 10x
# over 1x against the targets (at most 10x and 2x). A benchmark, not a test: not in ctest.
set -euo pipefail
build=${1:-build}
data=${2:-${PCID_DATA_DIR:-$(dirname "$0")/../../shared/data/pusht}}
zarr="$data/pusht_cchi_v7_replay.zarr"
[ -d "$zarr" ] || { echo "growth_curve: $zarr not found (pass DATA_DIR or set PCID_DATA_DIR)"; exit 2; }
out=$(mktemp -d)
csv=${3:-$out/growth_curve.csv}

# Stage seconds from a run's log: data is its read time; every other stage is the clock at its
# "done" line minus the clock at the stage before it.
stages() {
  awk '
    / data: .* frames read in / { for (i = 1; i <= NF; ++i) if ($i == "in") read = $(i + 1) }
    /^  [a-z ]+: done \(/ {
      name = $0; sub(/^  /, "", name); sub(/: done.*/, "", name)
      t = $0; sub(/.*\(/, "", t); sub(/ s\).*/, "", t)
      at[name] = t
    }
    END {
      n = split("prepare,fit,score windows,simulate windows,metrics,intervals", names, ",")
      printf "%s", read
      for (k = 1; k <= n; ++k) { printf ",%.1f", at[names[k]] - last; last = at[names[k]] }
      printf "\n"
    }' "$1"
}

# run NAME ARGS...: one timed pcid run; appends its CSV row.
run() {
  local name=$1
  shift
  /usr/bin/time -f "%e %M %U" -o "$out/$name.time" "$build/eval/pcid" run --db "$out/$name.sqlite" \
    --set data.max_frames=10000000 "$@" > "$out/$name.log" 2>&1 || { cat "$out/$name.log"; exit 1; }
  local wall rss_kb user episodes frames test
  read -r wall rss_kb user < "$out/$name.time"
  test=$(sqlite3 "$out/$name.sqlite" "SELECT value FROM run_params WHERE name = 'episodes_test'")
  episodes=$(sed -n 's/.*: \([0-9]*\) episodes kept.*/\1/p' "$out/$name.log")
  frames=$(sed -n 's/.* \([0-9]*\) frames read in .*/\1/p' "$out/$name.log")
  printf '%s,%s,%.0f,%s,%s,%s,%.0f,%s\n' "$name" "$episodes" "$test" "$frames" "$wall" "$user" \
    "$(awk -v k="$rss_kb" 'BEGIN { print k / 1024 }')" "$(stages "$out/$name.log")" >> "$csv"
  rm -f "$out/$name.sqlite" "$out/$name.sqlite-wal" "$out/$name.sqlite-shm" "$out"/"$name".run*.json
}

echo "run,episodes,test_episodes,frames,wall_s,user_s,peak_mib,data_s,prepare_s,fit_s,score_s,simulate_s,metrics_s,intervals_s" > "$csv"
for n in 206 618 2060; do run "sim_$n" --set simulator.episodes=$n; done
for r in 1 3 10; do run "replay_x$r" --data "$zarr" --set data.repeat=$r; done
run sim_206_again --set simulator.episodes=206
run replay_x1_again --data "$zarr" --set data.repeat=1

echo "pcid run (built-in default config), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
column -s, -t < "$csv"
echo
ratio() {  # first second column: the second run's figure over the first's
  awk -F, -v a="$1" -v b="$2" -v c="$3" '$1 == a { x = $c } $1 == b { y = $c } END { printf "%.2f", y / x }' "$csv"
}
for pair in "sim_206 sim_2060" "replay_x1 replay_x10"; do
  set -- $pair
  printf '%-22s frames x%s  time x%s (target <= 10)  memory x%s (target <= 2)\n' "$2 / $1" \
    "$(ratio "$1" "$2" 4)" "$(ratio "$1" "$2" 5)" "$(ratio "$1" "$2" 7)"
done
echo "csv: $csv (logs in $out)"
