# levsim plot and levsim report on a road-test log: the log figures (GPS vs
# sensor speed, the filter comparisons) are produced at their stated size,
# draw what levsim log --resampled and levsim filter give, the run figures
# and the report run the vehicle on the log's filtered speed, and bad input
# is refused with a clear message.
. "$(dirname "$0")/lib.inc" "$@"
. "$(dirname "$0")/plot.inc"
case $LEVSIM in /*) ;; *) LEVSIM=$(pwd)/$LEVSIM ;; esac

if "$LEVSIM" plot speed --out "$TMP/probe.png" 2>&1 | grep -q "built without PLplot"; then
  echo "plot_logs.sh: levsim built without PLplot (LEVSIM_PLOTS=OFF): figures not tested"
  expect 1 "built without PLplot" -- "$LEVSIM" plot gps --log "$SRC/data/logs/twizy.map"
  finish
fi

LOGS=$SRC/data/logs
T1=$LOGS/twizy_T1_06_30_2021_1_rows1-900.csv
T3=$LOGS/twizy_T3_05_25_2021_1.csv
CC=$LOGS/changchun_trip_022.csv

# The log figures and their stated sizes (docs/plots.md).
LOG_KINDS="gps:1200x1100 filter-ma-hampel:1200x1100 filter-sg:1200x1100"

# rows SERIES DATA: the number of rows of SERIES in a data file
rows() { awk -F, -v s="$1" '$1 == s { n++ } END { print n + 0 }' "$2"; }

# ---- every log figure: produced, a PNG of the stated size, its data --------
for ks in $LOG_KINDS; do
  k=${ks%%:*}; size=${ks#*:}
  expect 0 "wrote $TMP/$k.png (png, ${size%x*} x ${size#*x} px)" -- \
    "$LEVSIM" plot "$k" --log "$T3" --mapping "$LOGS/twizy.map" --out "$TMP/$k.png" --data "$TMP/$k.csv"
  check "$k.png is a PNG of $size (got $(png_size "$TMP/$k.png"))" png_ok "$TMP/$k.png" "$size"
  check "$k.csv has its header and rows" test "$(head -n 1 "$TMP/$k.csv")" = "series,x,y,z" -a \
    "$(wc -l < "$TMP/$k.csv")" -gt 2
  check "no temporary left for $k" test ! -e "$TMP/$k.png.tmp" -a ! -e "$TMP/$k.csv.tmp"
done
"$LEVSIM" plot gps --log "$T3" --out "$TMP/gps.svg" --quiet
check "gps SVG of 1200x1100 pt" grep -q 'width="1200pt" height="1100pt"' "$TMP/gps.svg"
"$LEVSIM" plot filter-sg --log "$T3" --out "$TMP/sg.pdf" --quiet
check "filter-sg PDF of 1200x1100 pt" grep -aq 'MediaBox \[ 0 0 1200 1100 \]' "$TMP/sg.pdf"
"$LEVSIM" plot filter-ma-hampel --log "$T3" --out "$TMP/small.png" --size 800x700 --quiet
check "--size 800x700 gives an 800x700 PNG" png_ok "$TMP/small.png" 800x700

# ---- the data drawn are what levsim log and levsim filter give ---------------
"$LEVSIM" log --log "$T3" --mapping "$LOGS/twizy.map" --resampled "$TMP/res.csv" --out "$TMP/t3.csv" --quiet
R=$TMP/res.csv
# T3 is logged every second without gaps: its cleaned rows are the samples
check "T3: 961 rows at 1 s" test "$(($(wc -l < "$R") - 1))" -eq 961
check "gps: the sensor speed" same speed_sensor_kmh "$TMP/gps.csv" "$R" speed_kmh 1 time_s 1
# the GPS speed from the positions of --resampled: a fix is a row whose
# position differs from the last fix (glitch rows aside); every row after a
# fix up to the next one gets haversine distance / time between them
awk -F, '
  function asin(x) { return atan2(x, sqrt(1 - x * x)) }
  function hav(a1, o1, a2, o2,   k, p1, p2, s1, s2, h) {
    k = 3.14159265358979323846 / 180; p1 = a1 * k; p2 = a2 * k
    s1 = sin((p2 - p1) / 2); s2 = sin((o2 - o1) * k / 2)
    h = s1 * s1 + cos(p1) * cos(p2) * s2 * s2; if (h > 1) h = 1
    return 2 * 6371008.8 * asin(sqrt(h))
  }
  NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
  {
    n++; t[n] = $c["time_s"]; la[n] = $c["lat_deg"]; lo[n] = $c["lon_deg"]
    g[n] = index($c["flags"], "gps_glitch") > 0
  }
  END {
    p = 0
    for (i = 1; i <= n; i++) {
      if (g[i]) continue
      if (p && la[i] == la[p] && lo[i] == lo[p]) continue
      if (p) { v = hav(la[p], lo[p], la[i], lo[i]) / (t[i] - t[p]) * 3.6
               for (r = p + 1; r <= i; r++) printf "%.10g,%.10g\n", t[r], v }
      p = i
    }
  }' "$R" > "$TMP/gps-ref.body"
{ echo "time_s,speed_gps_kmh"; cat "$TMP/gps-ref.body"; } > "$TMP/gps-ref.csv"
check "gps: $(rows speed_gps_kmh "$TMP/gps.csv") rows with a GPS speed" test "$(rows speed_gps_kmh "$TMP/gps.csv")" -gt 900
check "gps: the GPS speed from the positions" same speed_gps_kmh "$TMP/gps.csv" "$TMP/gps-ref.csv" speed_gps_kmh 1 time_s 1
check "gps: the difference is GPS - sensor" awk -F, '
  $1 == "speed_sensor_kmh" { s[$2] = $3 } $1 == "speed_gps_kmh" { g[$2] = $3 }
  $1 == "speed_diff_kmh" { n++; d = $3 - (g[$2] - s[$2]); if (d < 0) d = -d; if (d > 1e-7) bad = 1 }
  END { exit bad || n == 0 }' "$TMP/gps.csv"
# the filters, as levsim filter applies them to the cycle levsim log writes
for fs in ma:7:ma_7_kmh:filter-ma-hampel hampel:7:1.5:hampel_7_1.5_kmh:filter-ma-hampel \
          sg:7:5:sg_7_5_kmh:filter-sg sg:7:3:sg_7_3_kmh:filter-sg; do
  fig=${fs##*:}; rest=${fs%:*}; series=${rest##*:}; spec=${rest%:*}
  "$LEVSIM" filter --cycle "$TMP/t3.csv" --filter "$spec" --out "$TMP/f.csv" --quiet
  check "$fig: $spec = levsim filter --filter $spec" same "$series" "$TMP/$fig.csv" "$TMP/f.csv" speed_kmh 1 time_s 1
done
check "filter-ma-hampel: the original" same speed_kmh "$TMP/filter-ma-hampel.csv" "$R" speed_kmh 1 time_s 1
check "filter-sg: the original" same speed_kmh "$TMP/filter-sg.csv" "$R" speed_kmh 1 time_s 1
n=$("$LEVSIM" filter --cycle "$TMP/t3.csv" --filter hampel:7:1.5 | sed -n 's/.*Hampel replaced *\([0-9]*\) points.*/\1/p')
check "filter-ma-hampel: the $n points Hampel replaced are marked" test "$(rows hampel_replaced_kmh "$TMP/filter-ma-hampel.csv")" = "$n" -a "$n" -gt 0
check "close-up of 120 s" awk -F, '$1 == "close_up_s" { k++; if ($3 - $2 != 120) bad = 1 } END { exit bad || k != 1 }' "$TMP/filter-sg.csv"
"$LEVSIM" plot filter-sg --log "$T3" --zoom 300:420 --out "$TMP/zoom.png" --data "$TMP/zoom.csv" --quiet
check "--zoom 300:420" grep -q '^close_up_s,300,420,$' "$TMP/zoom.csv"
check "--zoom draws the same series" same sg_7_3_kmh "$TMP/zoom.csv" "$TMP/f.csv" speed_kmh 1 time_s 1

# another step, on a log with a gap bridged and GPS glitches
"$LEVSIM" plot filter-sg --log "$T1" --dt 0.5 --out "$TMP/t1.png" --data "$TMP/t1-sg.csv" --quiet
"$LEVSIM" log --log "$T1" --dt 0.5 --resampled "$TMP/t1-res.csv" --out "$TMP/t1.csv" --quiet
"$LEVSIM" filter --cycle "$TMP/t1.csv" --dt 0.5 --filter sg:7:3 --out "$TMP/t1-f.csv" --quiet
check "T1 at 0.5 s: the original" same speed_kmh "$TMP/t1-sg.csv" "$TMP/t1-res.csv" speed_kmh 1 time_s 1
check "T1 at 0.5 s: sg:7:3" same sg_7_3_kmh "$TMP/t1-sg.csv" "$TMP/t1-f.csv" speed_kmh 1 time_s 1
expect 0 "wrote" -- "$LEVSIM" plot gps --log "$T1" --out "$TMP/t1-gps.png" --data "$TMP/t1-gps.csv"
check "T1 gps is a PNG of 1200x1100" png_ok "$TMP/t1-gps.png" 1200x1100
# a bridged gap: the GPS figure draws the cleaned rows (here every row of
# the file), not samples interpolated across the gap
check "T1 gps: the sensor on the log's 900 rows" same speed_sensor_kmh "$TMP/t1-gps.csv" "$T1" speed_kmh 1 time_s 1
# the Changchun trip with its mapping: GPS every second
expect 0 "wrote" -- "$LEVSIM" plot gps --log "$CC" --mapping "$LOGS/changchun.map" --out "$TMP/cc.png" --data "$TMP/cc.csv"
"$LEVSIM" log --log "$CC" --mapping "$LOGS/changchun.map" --resampled "$TMP/cc-res.csv" --quiet
check "changchun gps: the sensor speed" same speed_sensor_kmh "$TMP/cc.csv" "$TMP/cc-res.csv" speed_kmh 1 time_s 1

# ---- the run figures on a log: the vehicle drives the filtered speed ---------
"$LEVSIM" log --log "$T3" --thesis --out "$TMP/t3f.csv" --quiet
"$LEVSIM" run --cycle "$TMP/t3f.csv" --set vehicle.max_speed_kmh=0 --out "$TMP/steps.csv" --quiet
S=$TMP/steps.csv
"$LEVSIM" plot speed --log "$T3" --set vehicle.max_speed_kmh=0 --out "$TMP/sp.png" --data "$TMP/sp.csv" --quiet
check "speed on the log: the cycle is the sg:7:3-filtered speed" same speed_target_kmh "$TMP/sp.csv" "$S" speed_target_kmh 1 time_s 1
check "speed on the log: the real speed" same speed_kmh "$TMP/sp.csv" "$S" speed_kmh 1 time_s 1
"$LEVSIM" log --log "$T3" --filter ma:7 --out "$TMP/t3ma.csv" --quiet
"$LEVSIM" plot cycle --log "$T3" --filter ma:7 --out "$TMP/cy.png" --data "$TMP/cy.csv" --quiet
check "--filter ma:7 gives the cycle levsim log --filter ma:7 writes" same speed_kmh "$TMP/cy.csv" "$TMP/t3ma.csv" speed_kmh 1 time_s 1

# ---- levsim report --log -------------------------------------------------------
D=$TMP/report
expect 0 "17 figures (png) of vehicle 'quadricycle' on the log 'twizy_T3_05_25_2021_1'" -- \
  "$LEVSIM" report --log "$T3" --mapping "$LOGS/twizy.map" --set vehicle.max_speed_kmh=0 \
  --out "$D" --formats png --no-range
RUN_KINDS="speed:1200x900 torque:1200x800 efficiency:1200x800 cvt:1200x900
cvt-map:1200x800 power:1200x900 battery:1200x1100 soc:1200x700 cycle:1200x700 safd:1200x800"
for ks in $RUN_KINDS $LOG_KINDS; do
  k=${ks%%:*}; size=${ks#*:}
  check "report $k.png of $size" png_ok "$D/$k.png" "$size"
  check "report data/$k.csv" test -s "$D/data/$k.csv"
  check "index.html shows $k" grep -q "<img src=\"$k.png\"" "$D/index.html"
done
for k in gps filter-ma-hampel filter-sg; do
  check "report data/$k.csv = plot data" cmp -s "$D/data/$k.csv" "$TMP/$k.csv"
done
check "log_cycle.csv = levsim log --thesis --out" cmp -s "$D/log_cycle.csv" "$TMP/t3f.csv"
check "report: the run drives the log's cycle (speed)" same speed_kmh "$D/data/speed.csv" "$S" speed_kmh 1 time_s 1
check "report: the run drives the log's cycle (SOC)" same soc_pct "$D/data/soc.csv" "$S" soc 100 time_s 1
check "index.html has the log's section" grep -q '<h2 id="log">Road-test log</h2>' "$D/index.html"
check "index.html has the GPS comparison" grep -q "GPS - sensor speed: RMS per fix interval" "$D/index.html"
check "index.html names the run's filter" grep -q "filtered with <code>sg:7:3</code>" "$D/index.html"
check "index.html gives the redraw command" grep -qF "levsim plot gps --log $T3 --mapping $LOGS/twizy.map" "$D/index.html"
check "report: no temporary files" test -z "$(find "$D" -name '*.tmp')"
# with the range test: the log's cycle driven again and again
expect 0 "18 figures (png)" -- "$LEVSIM" report --log "$T3" --out "$TMP/report2" --formats png
check "report: the range test on the log's cycle" png_ok "$TMP/report2/range.png" 1200x1100
check "report: range.csv" test -s "$TMP/report2/range.csv"
# a log without GPS: the GPS figure is left out, and index.html says why
cut -d, -f1,3 "$T3" > "$TMP/nogps.csv"
expect 0 "gps not drawn: the log $TMP/nogps.csv has no GPS position" -- \
  "$LEVSIM" report --log "$TMP/nogps.csv" --out "$TMP/report3" --formats png --no-range
check "no GPS figure" test ! -e "$TMP/report3/gps.png" -a ! -e "$TMP/report3/data/gps.csv"
check "index.html says why" grep -q "Not drawn:</b> the log .*has no GPS position" "$TMP/report3/index.html"
check "the filter figures are there" png_ok "$TMP/report3/filter-ma-hampel.png" 1200x1100

# ---- bad input -------------------------------------------------------------------
expect 2 "levsim plot gps: the log $TMP/nogps.csv has no GPS position: no latitude or longitude column is mapped" -- \
  "$LEVSIM" plot gps --log "$TMP/nogps.csv" --out "$TMP/none.png" --data "$TMP/none.csv"
check "no figure and no data for a log without GPS" test ! -e "$TMP/none.png" -a ! -e "$TMP/none.png.tmp" -a ! -e "$TMP/none.csv"
expect 2 "has no GPS position" -- "$LEVSIM" plot gps --log "$T3" --column lat=none --column lon=none --out "$TMP/none.png"
printf 'time_s,speed_kmh,lat_deg,lon_deg\n0,0,33.9,-6.7\n1,5,33.9,-6.7\n2,6,33.9,-6.7\n' > "$TMP/onefix.csv"
expect 2 "fewer than 2 GPS fixes" -- "$LEVSIM" plot gps --log "$TMP/onefix.csv" --out "$TMP/none.png"
expect 1 "the figure draws a road-test log: give --log FILE" -- "$LEVSIM" plot gps
expect 1 "the figure draws a road-test log: give --log FILE" -- "$LEVSIM" plot filter-sg --cycle EUDC
expect 1 "give either --cycle or --log" -- "$LEVSIM" plot speed --log "$T3" --cycle EUDC
expect 1 "give either --cycle or --log" -- "$LEVSIM" report --out "$TMP/r" --log "$T3" --cycle EUDC
expect 1 "--mapping reads a road-test log: give --log FILE" -- "$LEVSIM" plot speed --mapping "$LOGS/twizy.map"
expect 1 "--filter reads a road-test log" -- "$LEVSIM" report --out "$TMP/r" --filter ma:7
expect 1 "--zoom: '5:2' is not T0:T1" -- "$LEVSIM" plot filter-sg --log "$T3" --zoom 5:2
expect 1 "--zoom: 'x' is not T0:T1" -- "$LEVSIM" plot filter-sg --log "$T3" --zoom x
expect 2 "--zoom 5000:6000 s holds fewer than 2 samples of the log, which runs from 0 to 960 s" -- \
  "$LEVSIM" plot filter-sg --log "$T3" --zoom 5000:6000 --out "$TMP/none.png"
expect 1 "sg window 6 is even" -- "$LEVSIM" plot speed --log "$T3" --filter sg:6:3
expect 2 "cannot open" -- "$LEVSIM" plot gps --log "$TMP/nothing.csv"
expect 2 "cannot open" -- "$LEVSIM" report --log "$TMP/nothing.csv" --out "$TMP/r4"
check "nothing written for an unusable log" test ! -e "$TMP/r4"
printf 'time_s,speed_kmh\n0,0\n1,5\n2,6\n3,0\n' > "$TMP/short.csv"
expect 2 "sg:7:5: the sg window of 7 samples is longer than the signal (4 samples)" -- \
  "$LEVSIM" plot filter-sg --log "$TMP/short.csv" --out "$TMP/none.png"
expect 2 "longer than the signal" -- "$LEVSIM" report --log "$TMP/short.csv" --out "$TMP/r5"
expect 2 "column 'velocity' (mapped to speed) is not in the header" -- \
  "$LEVSIM" plot gps --log "$T3" --column speed=velocity:kmh
check "no figure left by refused requests" test ! -e "$TMP/none.png" -a ! -e "$TMP/none.png.tmp"
finish
