# levsim report in a real browser: index.html opened by headless Chromium
# (Debian's chromium, which .ci/run installs) from the report's folder, with
# no network: no console error and no script error, a screenshot at a fixed
# size kept in the build tree, the extents of every series the page plotted
# equal to those of steps.csv (and range.csv), and the page of a 3600 s log
# drawn quickly.  Skipped, saying so, where Chromium or PLplot is absent.
. "$(dirname "$0")/lib.inc" "$@"
. "$(dirname "$0")/plot.inc"
case $LEVSIM in /*) ;; *) LEVSIM=$(pwd)/$LEVSIM ;; esac

BROWSER=
for b in chromium chromium-browser google-chrome; do
  command -v "$b" >/dev/null 2>&1 && { BROWSER=$b; break; }
done
if [ -z "$BROWSER" ]; then
  echo "report_browser.sh: skip: no Chromium (apt-get install chromium) to open index.html"
  exit 0
fi
if "$LEVSIM" plot speed --out "$TMP/probe.png" 2>&1 | grep -q "built without PLplot"; then
  echo "report_browser.sh: skip: levsim built without PLplot (no report)"
  exit 0
fi
if ! command -v python3 >/dev/null 2>&1; then
  echo "report_browser.sh: skip: no python3 to read the page's numbers"
  exit 0
fi

# open DIR NAME: the page's DOM after its scripts (DIR/NAME.dom), the
# browser's log with every console message (DIR/NAME.log) and a screenshot
# of 1280 x 3000 px (DIR/NAME.png)
open_page() {
  "$BROWSER" --headless --no-sandbox --disable-gpu --no-first-run \
    --user-data-dir="$TMP/profile" --enable-logging=stderr --v=0 \
    --virtual-time-budget=10000 --dump-dom "file://$1/index.html" \
    > "$1/$2.dom" 2> "$1/$2.log"
  "$BROWSER" --headless --no-sandbox --disable-gpu --no-first-run \
    --user-data-dir="$TMP/profile" --hide-scrollbars --window-size=1280,3000 \
    --virtual-time-budget=10000 --screenshot="$1/$2.png" "file://$1/index.html" \
    > /dev/null 2>&1
}

# compare DIR NAME: the page's extents against steps.csv and range.csv
compare() {
  python3 - "$1" "$2" <<'EOF'
import csv, json, re, sys
d, name = sys.argv[1], sys.argv[2]
dom = open("%s/%s.dom" % (d, name), encoding="utf-8").read()
log = open("%s/%s.log" % (d, name), encoding="utf-8", errors="replace").read()
bad = []
errs = re.search(r'<pre id="levsim-errors"[^>]*>([^<]*)</pre>', dom)
if errs is None or errs.group(1).strip():
    bad.append("page errors: %r" % (errs.group(1) if errs else "no #levsim-errors"))
console = [l for l in log.splitlines() if "CONSOLE" in l]
if console:
    bad.append("console: " + " | ".join(console[:3]))
m = re.search(r'<pre id="levsim-extents"[^>]*>([^<]*)</pre>', dom)
if not m or not m.group(1).strip():
    print("no extents: the page did not draw"); sys.exit(1)
ext = json.loads(m.group(1).replace("&quot;", '"'))
rows = list(csv.DictReader(open("%s/steps.csv" % d)))
def col(k, f=1.0):
    v = [float(r[k]) * f for r in rows if r[k] != ""]
    return [min(v), max(v)]
want = {"time_s": col("time_s"), "speed_target_kmh": col("speed_target_kmh"),
        "speed_kmh": col("speed_kmh"), "p_wheel_kW": col("p_wheel_W", 1e-3),
        "p_motor_elec_kW": col("p_motor_elec_W", 1e-3),
        "p_battery_kW": col("p_battery_W", 1e-3), "current_A": col("current_A"),
        "soc_pct": col("soc", 100.0)}
if "battery_temp_C" in ext:  # the temperature model's panel
    want["battery_temp_C"] = col("battery_temp_C")
    want["ambient_C"] = col("ambient_C")
try:
    reps = list(csv.DictReader(open("%s/range.csv" % d)))
    if reps:
        e = [float(r["soc_end"]) * 100.0 for r in reps]
        w = [float(r["battery_Wh_per_km"]) for r in reps]
        want["soc_end_pct"] = [min(e), max(e)]
        want["wh_per_km"] = [min(w), max(w)]
except FileNotFoundError:
    pass
def near(a, b):
    return abs(a - b) <= 1e-8 * max(abs(a), abs(b)) + 1e-12
for k, (lo, hi) in want.items():
    if k not in ext:
        bad.append("%s not plotted" % k)
    elif not (near(ext[k][0], lo) and near(ext[k][1], hi)):
        bad.append("%s: page %r, steps %r" % (k, ext[k], [lo, hi]))
ms = re.search(r'data-draw-ms="([0-9.]+)"', dom)
print("%s: %d series compared, drawn in %s ms" % (name, len(want), ms.group(1) if ms else "?"))
if ms and float(ms.group(1)) > 5000:
    bad.append("drawn in %s ms" % ms.group(1))
for b in bad:
    print("  " + b)
sys.exit(1 if bad else 0)
EOF
}

# a cycle with the range test
"$LEVSIM" report --out "$TMP/cycle" --cycle WMTC_PART1_REDUCED --formats png > /dev/null 2>&1
check "report of a cycle written" test -s "$TMP/cycle/index.html" -a -s "$TMP/cycle/series.js" \
  -a -s "$TMP/cycle/uPlot.iife.min.js" -a -s "$TMP/cycle/uPlot.LICENSE.txt"
open_page "$TMP/cycle" page
check "cycle: the page's series have the extents of steps.csv and range.csv, no error" \
  compare "$TMP/cycle" page
check "cycle: a screenshot of 1280 x 3000" png_ok "$TMP/cycle/page.png" 1280x3000

# the temperature model: the pack's and the ambient's panel
"$LEVSIM" report --out "$TMP/thermal" --thermal --ambient-C -5 --no-range --formats png \
  > /dev/null 2>&1
open_page "$TMP/thermal" page
check "thermal: the pack temperature is plotted" grep -q '"battery_temp_C"' "$TMP/thermal/page.dom"
check "thermal: the extents of steps.csv (temperatures included), no error" compare "$TMP/thermal" page

# a logged trip (the shipped Twizy trip: measured SOC and its regression)
"$LEVSIM" report --out "$TMP/log" --vehicle twizy --log "$SRC/data/logs/twizy_T3_05_25_2021_1.csv" \
  --mapping "$SRC/data/logs/twizy.map" --soc0 0.56 --no-range --formats png > /dev/null 2>&1
check "report of a log written" test -s "$TMP/log/index.html"
open_page "$TMP/log" page
check "log: the page's series have the extents of steps.csv, no error" compare "$TMP/log" page
check "log: a screenshot" png_ok "$TMP/log/page.png" 1280x3000
check "log: the measured SOC and its regression are plotted" \
  grep -q '"soc_measured_pct".*"soc_regression_pct"' "$TMP/log/page.dom"

# a log of an hour (3600 rows at 1 Hz, speed and SOC): drawn within 1 s
awk 'BEGIN { print "time_s,speed_kmh,soc_pct"; for (i = 0; i < 3600; i++) {
  t = i % 400; v = t < 300 ? 60 * sin(3.14159265 * t / 300) : 0; if (v < 0) v = 0
  printf "%d,%.2f,%.2f\n", i, v, 95 - 40 * i / 3600 } }' > "$TMP/hour.csv"
"$LEVSIM" report --out "$TMP/hour" --vehicle changchun --log "$TMP/hour.csv" --no-range \
  --formats png > /dev/null 2>&1
open_page "$TMP/hour" page
check "hour-long log: the extents of steps.csv, no error" compare "$TMP/hour" page
check "hour-long log: drawn within 1 s" awk -v ms="$(sed -n 's/.*data-draw-ms="\([0-9.]*\)".*/\1/p' "$TMP/hour/page.dom")" \
  'BEGIN { exit !(ms != "" && ms < 1000) }'

# a long cycle: 10^5 steps (decimated for display)
awk 'BEGIN { print "time_s,speed_kmh"; for (i = 0; i <= 100000; i++) {
  t = i % 600; v = t < 300 ? 50 * sin(3.14159265 * t / 300) : 0; if (v < 0) v = 0
  printf "%d,%.3f\n", i, v } }' > "$TMP/long.csv"
"$LEVSIM" report --out "$TMP/long" --cycle "$TMP/long.csv" --soc0 1 --no-range --formats png \
  --set battery.capacity_Ah=2000 > /dev/null 2>&1
check "long cycle: decimated to 2000 stretches" grep -q '"n": 100001, "shown": [0-9]*, "buckets": 2000' \
  "$TMP/long/series.js"
open_page "$TMP/long" page
check "long cycle: the extents of all 10^5 steps, no error" compare "$TMP/long" page
echo "report_browser.sh: screenshots in $TMP/cycle/page.png, $TMP/log/page.png, $TMP/hour/page.png, $TMP/long/page.png"
finish
