#!/bin/sh
# A fuzzing campaign: runs each libFuzzer target for a fixed time, one at a
# time, from the repository's corpus and crash reproducers, and writes per
# target the coverage over time and a summary row (fuzz/README.md,
# "Campaigns").  New inputs stay in the work folder; merge them into
# fuzz/corpus/ with libFuzzer's -merge=1 when they are worth keeping.
#
# usage: sh tools/fuzz-campaign.sh BUILD_FUZZ_DIR WORK_DIR SECONDS [TARGET...]
#   BUILD_FUZZ_DIR  a build with -DLEVSIM_FUZZ=ON (clang)
#   WORK_DIR        where corpora, artifacts, logs and summary.csv go
#   SECONDS         time per target
# The summary row: target, seconds, executions, final edge coverage
# (libFuzzer's cov:), final features (ft:), corpus size, seconds to the last
# coverage increase (the plateau starts there), crashes found.
set -u
B=$1
W=$2
T=$3
shift 3
SRC=$(cd "$(dirname "$0")/.." && pwd)
targets=${*:-"cycle_csv log_csv map_csv vehicle_file vehicle_set"}
mkdir -p "$W"
summary=$W/summary.csv
[ -f "$summary" ] ||
  echo "target,seconds,executions,cov,ft,corpus,last_cov_increase_s,crashes" >"$summary"
for t in $targets; do
  case $t in cycle_csv) d=cycle;; map_csv) d=map;; log_csv) d=log;; *) d=vehicle;; esac
  w=$W/$t
  rm -rf "$w" && mkdir -p "$w/corpus" "$w/artifacts"
  cp "$SRC"/fuzz/corpus/$t/* "$w/corpus/"
  cp "$SRC"/fuzz/crashes/$t/* "$w/corpus/" 2>/dev/null
  # every output line with the seconds since the start in front
  (cd "$SRC" && "$B/fuzz_$t" -max_total_time="$T" -timeout=10 -rss_limit_mb=2048 \
      -max_len=4096 -dict="fuzz/dict/$d.dict" -print_final_stats=1 \
      -artifact_prefix="$w/artifacts/" "$w/corpus" </dev/null 2>&1) |
    awk -v t0="$(date +%s)" '{ cmd = "date +%s"; cmd | getline now; close(cmd);
                               print now - t0, $0; fflush() }' >"$w/log.txt"
  execs=$(sed -n 's/.*stat::number_of_executed_units: *//p' "$w/log.txt" | tail -n 1)
  line=$(grep -E ' cov: [0-9]+' "$w/log.txt" | tail -n 1)
  cov=$(printf '%s\n' "$line" | sed -n 's/.* cov: \([0-9]*\).*/\1/p')
  ft=$(printf '%s\n' "$line" | sed -n 's/.* ft: \([0-9]*\).*/\1/p')
  # the last line at which cov: grew
  last=$(awk '{ for (i = 1; i < NF; i++) if ($i == "cov:") { c = $(i + 1) + 0;
                if (c > best) { best = c; at = $1 } } } END { print at + 0 }' "$w/log.txt")
  ncorp=$(ls "$w/corpus" | wc -l)
  ncrash=$(ls "$w/artifacts" | wc -l)
  echo "$t,$T,${execs:-0},${cov:-0},${ft:-0},$ncorp,$last,$ncrash" >>"$summary"
  tail -n 1 "$summary"
done
