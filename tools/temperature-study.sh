#!/bin/sh
# The runs behind docs/temperature-data.md: does the temperature model
# ([thermal], --set thermal.enabled=1) improve the error on held-out trips?
#
#   tools/temperature-study.sh [LOGS [OUT]]
#
# LOGS  the shared logs folder (default ../shared/data/logs), holding
#       bev_changchun/trip_001.csv ... trip_030.csv and renault_twizy/T*.csv
# OUT   the output folder (default temperature-study), created; every
#       command's printout (NAME.txt), its CSV and vehicle files, the
#       commands as run (commands.sh) and the tables (tables.md)
#
# Environment: LEVSIM, the levsim binary (default build/levsim);
# THREADS, the threads of each command (default 2).  Paths must not
# contain spaces.
#
# Data (nobody on this project wrote it; keep this attribution):
#   bev_changchun/: Yuan et al., "Data-driven evaluation of electric vehicle
#     energy consumption for generalizing standard testing to real-world
#     driving", Patterns 5(4), 2024; repository licence MIT (its README asks
#     for non-commercial use).
#   renault_twizy/: the RSK Twizy EV dataset (NaitMalek et al., IEEE Access
#     10 (2022) 126412; Sustainability 14 (2022) 9993), licence CC BY 4.0.
set -eu
# shellcheck disable=SC2086,SC2016  # word splitting of the option lists is intended

here=$(cd "$(dirname "$0")/.." && pwd)
abs() {
  case $1 in
    /*) printf '%s\n' "$1" ;;
    *) printf '%s/%s\n' "$(pwd)" "$1" ;;
  esac
}
logs=$(abs "${1:-../shared/data/logs}")
out=$(abs "${2:-temperature-study}")
levsim=${LEVSIM:-build/levsim}
case $levsim in
  /*) ;;
  */*) levsim=$(abs "$levsim") ;;
esac
threads=${THREADS:-2}

cc=$logs/bev_changchun
tw=$logs/renault_twizy
for f in "$cc/trip_001.csv" "$cc/trip_030.csv" "$tw/T1_03_29_2021.csv"; do
  [ -r "$f" ] || { echo "temperature-study: cannot read $f" >&2; exit 2; }
done
"$levsim" --version >/dev/null 2>&1 || {
  echo "temperature-study: cannot run $levsim (set LEVSIM)" >&2; exit 2; }

mkdir -p "$out"
logs=$(cd "$logs" && pwd)
out=$(cd "$out" && pwd)
cc=$logs/bev_changchun
tw=$logs/renault_twizy
cd "$here"
start=$(date +%s)
# the commit of the source tree when the study starts (the binary is the
# caller's: build it from that tree); "+ changes" when src/, cli/ or
# include/ differ from it
commit=$(git log --oneline 2>/dev/null | head -n 1)
if [ -n "$(git status --porcelain -- src cli include 2>/dev/null)" ]; then
  commit="$commit (+ changes in src/, cli/ or include/)"
fi
{
  echo "# tools/temperature-study.sh, $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "# levsim: $levsim, $("$levsim" --version 2>&1 | head -n 1)"
  echo "# source: $commit"
  echo "cd $here"
} >"$out/commands.sh"

# run NAME COMMAND...: the printout goes to OUT/NAME.txt
run() {
  name=$1
  shift
  printf '%s' "$levsim" >>"$out/commands.sh"
  printf ' %s' "$@" >>"$out/commands.sh"
  printf ' > %s\n' "$out/$name.txt" >>"$out/commands.sh"
  "$levsim" "$@" >"$out/$name.txt" 2>&1 || {
    echo "temperature-study: $name failed (exit $?), see $out/$name.txt" >&2
    exit 1
  }
}

# ---- Changchun BEV: train on the odd trips, test on the even ones --------
cc_all=
cc_train=
cc_test=
i=1
while [ "$i" -le 30 ]; do
  f=$cc/trip_$(printf '%03d' "$i").csv
  cc_all="$cc_all $f"
  if [ $((i % 2)) -eq 1 ]; then
    cc_train="$cc_train $f"
  else
    cc_test="$cc_test --test $f"
  fi
  i=$((i + 1))
done
ccv="--vehicle changchun --mapping data/logs/changchun.map --threads $threads"
ccfit="fit $ccv --metric energy"
two="--param motor.eff.loss_scale=0.25:1.4 --param aux.power_W=0:3000"
heat="--param thermal.heating_W_per_K=0:400"
on="--set thermal.enabled=1"

# (a) without temperature, as docs/validation.md
run cc-a $ccfit $two $cc_train $cc_test \
  --out "$out/cc-a.csv" --vehicle-out "$out/cc-a.toml"
# (b) with temperature: the same two plus the heating coefficient
run cc-b $ccfit $on $two $heat $cc_train $cc_test \
  --out "$out/cc-b.csv" --vehicle-out "$out/cc-b.toml"
# every trip on the vehicle of (b): measured energy, distance, mean ambient,
# the climate load (the errors are those of cc-b's "after")
run cc-validate validate --vehicle "$out/cc-b.toml" \
  --mapping data/logs/changchun.map --threads "$threads" \
  --out "$out/cc-validate.csv" $cc_all
# (b) from other starts of the heating coefficient
run cc-b-start0 $ccfit $on $two \
  --param thermal.heating_W_per_K=0:400@0 $cc_train $cc_test
run cc-b-start300 $ccfit $on $two \
  --param thermal.heating_W_per_K=0:400@300 $cc_train $cc_test
# (c) cooling fitted too
run cc-c $ccfit $on $two $heat \
  --param thermal.cooling_W_per_K=0:300 $cc_train $cc_test --out "$out/cc-c.csv"
# (d) the heating coefficient alone, on the vehicle of (a)
run cc-d fit --vehicle "$out/cc-a.toml" \
  --mapping data/logs/changchun.map --threads "$threads" --metric energy \
  $on $heat $cc_train $cc_test --out "$out/cc-d.csv"
# (d0) the same with no cooling load
run cc-d0 fit --vehicle "$out/cc-a.toml" \
  --mapping data/logs/changchun.map --threads "$threads" --metric energy \
  $on --set thermal.cooling_W_per_K=0 $heat $cc_train $cc_test \
  --out "$out/cc-d0.csv"
# (e) the battery's temperature only: no climate load
run cc-e $ccfit $on --set thermal.heating_W_per_K=0 \
  --set thermal.cooling_W_per_K=0 $two $cc_train $cc_test --out "$out/cc-e.csv"
# (f) as (b) with no cooling load
run cc-f $ccfit $on --set thermal.cooling_W_per_K=0 $two $heat \
  $cc_train $cc_test --out "$out/cc-f.csv"
# profile: the heating coefficient held, the other two fitted from the
# neighbourhood of (a) (from the default start, 1 and 400 W, the fit stops
# at a poorer point for some of them)
for h in 0 5 10 20 30 40 80 150; do
  run "cc-h$h" $ccfit $on --set "thermal.heating_W_per_K=$h" \
    --param motor.eff.loss_scale=0.25:1.4@0.25 --param aux.power_W=0:3000@250 \
    $cc_train $cc_test
done
# the same, held at 10 W/K, from the default start
run cc-h10-start1 $ccfit $on --set thermal.heating_W_per_K=10 $two \
  $cc_train $cc_test

# ---- Renault Twizy: the split of docs/validation.md (and seeds 2-4) ------
twv="--vehicle twizy --mapping data/logs/twizy.map --threads $threads"
run tw-validate validate $twv $on --out "$out/tw-validate.csv" "$tw"/T*.csv
for s in 1 2 3 4; do
  run "tw-a-s$s" fit $twv --param battery.r_ohm.scale=0.1:2 \
    --test-fraction 0.5 --seed "$s" "$tw"/T*.csv --out "$out/tw-a-s$s.csv"
  run "tw-b-s$s" fit $twv $on --param battery.r_ohm.scale=0.1:2 \
    --test-fraction 0.5 --seed "$s" "$tw"/T*.csv --out "$out/tw-b-s$s.csv"
done

# ---- tables -----------------------------------------------------------------
# trips VALIDATE.csv FIT-A.csv FIT-B.csv: per trip (table 1) and per ambient
# band (table 2) for role ROLE, errors "after the fit" of A and B.
tables_awk='
function csv(line, f,   n, c, q, i, ch) {
  n = 1; f[1] = ""; q = 0
  for (i = 1; i <= length(line); i++) {
    ch = substr(line, i, 1)
    if (ch == "\"") q = !q
    else if (ch == "," && !q) f[++n] = ""
    else f[n] = f[n] ch
  }
  return n
}
function band(t) { t += 0; return t < lo + 0 ? 1 : (t <= hi + 0 ? 2 : 3) }
FNR == 1 {
  file++
  n = csv($0, h)
  for (k in col) delete col[k]
  for (k = 1; k <= n; k++) col[h[k]] = k
  next
}
{
  sub(/\r$/, "")
  csv($0, f)
  t = f[col["trip"]]
  if (file == 1) {
    amb[t] = f[col["ambient_mean_C"]]; km[t] = f[col["distance_km"]]
    em[t] = f[col["e_meas_kWh"]]; sm[t] = 100 * f[col["soc_meas_last"]]
    x[t] = f[col[xcol]]
    next
  }
  for (k in col) if (k ~ /_after$/) ac = col[k]
  if (f[col["status"]] != "ok") next
  if (file == 2) { order[++nt] = t; role[t] = f[col["role"]]; a[t] = f[ac] }
  else b[t] = f[ac]
}
END {
  printf "| trip | role | km | ambient mean, C | %s | %s | %s without | %s with |\n", \
    xlbl, mcol, unit, unit
  print "|---|---|---|---|---|---|---|---|"
  for (i = 1; i <= nt; i++) {
    t = order[i]
    if (want != "all" && role[t] != want) continue
    m = (mcol ~ /kWh/) ? sprintf("%.3f", em[t]) : sprintf("%.2f", sm[t])
    printf "| %s | %s | %.2f | %.1f | " xfmt " | %s | %+.2f | %+.2f |\n", t, role[t], \
      km[t], amb[t], x[t], m, a[t], b[t]
  }
  print ""
  for (r = 1; r <= 2; r++) {
    rl = (r == 1) ? "test" : "train"
    for (k = 1; k <= 4; k++) { n_[k] = 0; sa[k] = 0; qa[k] = 0; sb[k] = 0; qb[k] = 0 }
    for (i = 1; i <= nt; i++) {
      t = order[i]
      if (role[t] != rl) continue
      for (j = 1; j <= 2; j++) {
        k = (j == 1) ? band(amb[t]) : 4
        n_[k]++; sa[k] += a[t]; qa[k] += a[t] * a[t]; sb[k] += b[t]; qb[k] += b[t] * b[t]
      }
    }
    printf "%s trips:\n\n", rl
    printf "| ambient mean | n | mean without | RMS without | mean with | RMS with |\n"
    print "|---|---|---|---|---|---|"
    for (k = 1; k <= 4; k++) {
      lbl = (k == 1) ? "< " lo " C" : (k == 2) ? lo "-" hi " C" : (k == 3) ? "> " hi " C" : "all"
      if (n_[k] == 0) { printf "| %s | 0 | | | | |\n", lbl; continue }
      printf "| %s | %d | %+.2f | %.2f | %+.2f | %.2f |\n", lbl, n_[k], sa[k] / n_[k], \
        sqrt(qa[k] / n_[k]), sb[k] / n_[k], sqrt(qb[k] / n_[k])
    }
    print ""
  }
}'

# summary NAME...: fitted values and the objective of each fit printout
summary_awk='
FNR == 1 { name = FILENAME; sub(/.*\//, "", name); sub(/\.txt$/, "", name); inpar = 0; fit = "" }
/^parameter/ { inpar = 1; next }
inpar && NF == 0 { inpar = 0; next }
inpar { v = $5; if ($0 ~ /at a bound/) v = v " (bound)"; fit = fit (fit == "" ? "" : ", ") $1 " " v }
/^  before  train/ { trb = $5 }
/^  after   train/ { tra = $5 }
/^  before  test/ { teb = $5 }
/^  after   test/ {
  tea = $5
  printf "| %s | %s | %s -> %s | %s -> %s |\n", name, fit, trb, tra, teb, tea
}'

{
  echo "# Tables of tools/temperature-study.sh"
  echo
  echo "Source: $commit"
  echo
  echo "## Changchun: energy error, %, after the fit; without = cc-a, with = cc-b"
  echo
  awk -v lo=12 -v hi=20 -v want=all -v xcol=climate_kWh -v xfmt=%.3f \
    -v xlbl="climate load (b), kWh" -v mcol="E measured, kWh" -v unit="error, %" \
    "$tables_awk" "$out/cc-validate.csv" "$out/cc-a.csv" "$out/cc-b.csv"
  for v in c d d0 e f; do
    echo "### without = cc-a, with = cc-$v"
    echo
    awk -v lo=12 -v hi=20 -v want=none -v xcol=climate_kWh -v xfmt=%.3f -v xlbl= -v mcol="E measured, kWh" -v unit="error, %" \
      "$tables_awk" "$out/cc-validate.csv" "$out/cc-a.csv" "$out/cc-$v.csv" | sed '1,3d'
  done
  echo "Short trips (6-8 km), mean energy error after the fit, %:"
  echo
  echo "| run | trips 001-005 (19-27 C) | trips 006-015 (5-14 C) |"
  echo "|---|---|---|"
  for v in a b; do
    awk -F, -v run="cc-$v" 'FNR > 1 { n = substr($1, 6) + 0
        if (n <= 5) { w += $5; nw++ } else if (n <= 15) { c += $5; nc++ } }
      END { printf "| %s | %+.2f (n %d) | %+.2f (n %d) |\n", run, w / nw, nw, c / nc, nc }' \
      "$out/cc-$v.csv"
  done
  echo
  echo "## Changchun fits (objective: RMS energy error, %, before -> after)"
  echo
  echo "| run | fitted | train | test |"
  echo "|---|---|---|---|"
  awk "$summary_awk" "$out"/cc-a.txt "$out"/cc-b.txt "$out"/cc-b-start0.txt \
    "$out"/cc-b-start300.txt "$out"/cc-c.txt "$out"/cc-d.txt "$out"/cc-d0.txt \
    "$out"/cc-e.txt "$out"/cc-f.txt
  echo
  echo "Heating coefficient held (cc-hN: N W/K), loss scale and aux fitted:"
  echo
  echo "| run | fitted | train | test |"
  echo "|---|---|---|---|"
  for h in 0 5 10 20 30 40 80 150; do awk "$summary_awk" "$out/cc-h$h.txt"; done
  awk "$summary_awk" "$out/cc-h10-start1.txt"
  echo
  echo "## Twizy, seed 1: final SOC error, % points, after the fit; without = tw-a-s1, with = tw-b-s1"
  echo
  awk -v lo=20 -v hi=23 -v want=all -v xcol=battery_temp_end_C -v xfmt=%.1f \
    -v xlbl="pack at the end, C (thermal on, preset)" -v mcol="SOC measured at the end, %" -v unit="error, pts" \
    "$tables_awk" "$out/tw-validate.csv" "$out/tw-a-s1.csv" "$out/tw-b-s1.csv"
  echo "## Twizy fits (objective: RMS final SOC error, % points, before -> after)"
  echo
  echo "| run | fitted | train | test |"
  echo "|---|---|---|---|"
  for s in 1 2 3 4; do
    awk "$summary_awk" "$out/tw-a-s$s.txt" "$out/tw-b-s$s.txt"
  done
  echo
  echo "Run time: $(( $(date +%s) - start )) s"
} >"$out/tables.md"

echo "temperature-study: $(( $(date +%s) - start )) s; tables in $out/tables.md"
