#!/usr/bin/env bash
# Two builds of pcid timed side by side on one machine, alternating run by run so that both see
# the same drift: the default real-data run, the default simulator run, Monitor::Score on one
# core, Python's score and score_batch (where the build has the module), and, with --long, the
# block run with the closed loop and the paper-architecture run.
# Usage: bench/side_by_side.sh OLD_BUILD NEW_BUILD [DATA_DIR] [ROUNDS] [--long]
#   ROUNDS  runs of each binary per figure (default 2); the table shows min-max over them.
# Both binaries score one model set (the new build's simulator run's), so the scoring figures
# compare code, not models. Prints a table; the runs' logs and databases stay in a temporary
# directory, whose path is printed. A benchmark, not a test: not in ctest.
set -euo pipefail
old=${1:?usage: side_by_side.sh OLD_BUILD NEW_BUILD [DATA_DIR] [ROUNDS] [--long]}
new=${2:?usage: side_by_side.sh OLD_BUILD NEW_BUILD [DATA_DIR] [ROUNDS] [--long]}
data=${3:-${PCID_DATA_DIR:-$(dirname "$0")/../../shared/data/pusht}}
rounds=${4:-2}
long=0
for a in "$@"; do [ "$a" = --long ] && long=1; done
root=$(cd "$(dirname "$0")/.." && pwd)
zarr="$data/pusht_cchi_v7_replay.zarr"
[ -d "$zarr" ] || { echo "side_by_side: $zarr not found (pass DATA_DIR or set PCID_DATA_DIR)"; exit 2; }
out=$(mktemp -d)
results="$out/results.tsv"
: > "$results"

# timed NAME BUILD ARGS...: one pcid run; records its wall seconds and peak MiB.
timed() {
  local name=$1 build=$2 tag
  shift 2
  tag=$(basename "$(dirname "$build")")/$(basename "$build")
  local db="$out/$name.$(echo "$tag" | tr / _).$RANDOM.sqlite"
  /usr/bin/time -f "%e %M" -o "$out/time" "$build/eval/pcid" run --db "$db" "$@" \
    > "$db.log" 2>&1 || { cat "$db.log"; exit 1; }
  read -r wall rss_kb < "$out/time"
  printf '%s\t%s\t%s\t%.0f\n' "$name" "$build" "$wall" "$((rss_kb / 1024))" >> "$results"
  echo "$db"
}

for ((r = 0; r < rounds; ++r)); do
  for b in "$old" "$new"; do
    timed real "$b" --data "$zarr" > /dev/null
    model_db=$(timed sim "$b")
    [ "$b" = "$new" ] && model="${model_db%.sqlite}.run1.model.json"
    if [ "$long" = 1 ]; then
      timed block "$b" --config "$root/configs/pusht_block.toml" --data "$zarr" > /dev/null
      timed paper_arch "$b" --config "$root/configs/pusht_paper_arch.toml" --data "$zarr" > /dev/null
    fi
  done
done

for ((r = 0; r < rounds; ++r)); do
  for b in "$old" "$new"; do
    for filter in 'BM_MonitorScore$' 'BM_MonitorScoreWithoutDConsist$'; do
      us=$(PCID_BENCH_MODEL=$model taskset -c 0 "$b/bench/online_scoring_bench" \
        --benchmark_filter="$filter" --benchmark_min_time=2 --benchmark_format=csv 2>/dev/null |
        awk -F, 'NR > 1 && $1 !~ /^"?name/ { gsub(/"/, "", $1); print $3; exit }')
      printf '%s\t%s\t%s\t-\n' "score:${filter%\$}" "$b" "$us" >> "$results"
    done
    if [ -d "$b/python" ]; then
      PYTHONPATH="$b/python" /usr/bin/python3 "$root/bench/python_scoring.py" "$model" \
        --threads 1,2 > "$out/python.log" 2>&1 || { cat "$out/python.log"; exit 1; }
      awk -v b="$b" '/score: median/ { printf "python:score\t%s\t%s\t-\n", b, $3 }
        /score_batch:.*threads = 2:/ { for (i = 1; i <= NF; ++i) if ($i ~ /proposals\/s/) v = $(i - 1);
          gsub(/,/, "", v); printf "python:score_batch\t%s\t%s\t-\n", b, v }' "$out/python.log" \
        >> "$results"
    fi
  done
done

echo "side by side, $(nproc) cores, $rounds rounds, load average now $(cut -d' ' -f1-3 /proc/loadavg)"
echo "old: $old"
echo "new: $new"
awk -F'\t' -v old="$old" -v new="$new" '
  { k = $1 SUBSEP ($2 == old ? "old" : "new"); v = $3 + 0
    if (!(k in lo) || v < lo[k]) lo[k] = v; if (!(k in hi) || v > hi[k]) hi[k] = v
    if ($4 != "-" && (!(k in mem) || $4 > mem[k])) mem[k] = $4
    if (!($1 in seen)) { seen[$1] = 1; order[++n] = $1 } }
  END {
    printf "%-34s %-22s %-22s %s\n", "figure (s, us or proposals/s)", "old", "new", "peak MiB old/new"
    for (i = 1; i <= n; ++i) { f = order[i]; o = f SUBSEP "old"; w = f SUBSEP "new"
      printf "%-34s %-22s %-22s %s\n", f, lo[o] "-" hi[o], lo[w] "-" hi[w], \
        ((o in mem) ? mem[o] "/" mem[w] : "") } }' "$results"
echo "runs and logs: $out"
