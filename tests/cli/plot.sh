# levsim plot and levsim report: every figure is produced, is a real image
# of the stated size, draws the data the simulation gives, and bad requests
# are refused with a clear message.
. "$(dirname "$0")/lib.inc" "$@"
case $LEVSIM in /*) ;; *) LEVSIM=$(pwd)/$LEVSIM ;; esac # one check runs elsewhere

if "$LEVSIM" plot speed --out "$TMP/probe.png" 2>&1 | grep -q "built without PLplot"; then
  echo "plot.sh: levsim built without PLplot (LEVSIM_PLOTS=OFF): figures not tested"
  expect 1 "built without PLplot" -- "$LEVSIM" report --out "$TMP/r"
  finish
fi

# The figures and their stated sizes (docs/plots.md).
KINDS="speed:1200x900 torque:1200x800 efficiency:1200x800 cvt:1200x900
cvt-map:1200x800 power:1200x900 battery:1200x1100 soc:1200x700
range:1200x1100 cycle:1200x700 safd:1200x800 eco:1200x900"

. "$(dirname "$0")/plot.inc"

# ---- every figure: produced, a PNG of the stated size, its data written --
for ks in $KINDS; do
  k=${ks%%:*}; size=${ks#*:}
  expect 0 "wrote $TMP/$k.png (png, ${size%x*} x ${size#*x} px)" -- \
    "$LEVSIM" plot "$k" --out "$TMP/$k.png" --data "$TMP/$k.csv"
  check "$k.png is a PNG of $size (got $(png_size "$TMP/$k.png"))" png_ok "$TMP/$k.png" "$size"
  check "$k.csv has its header and rows" test "$(head -n 1 "$TMP/$k.csv")" = "series,x,y,z" -a \
    "$(wc -l < "$TMP/$k.csv")" -gt 2
  check "no temporary left for $k" test ! -e "$TMP/$k.png.tmp" -a ! -e "$TMP/$k.csv.tmp"
done
# the eco figure draws levsim eco's profile: its energy ends where levsim eco's does
"$LEVSIM" eco --json "$TMP/eco.json" --quiet
lastv() { awk -F, -v s="$1" '$1 == s { y = $3 } END { print y }' "$2"; }
check "plot eco's eco energy ends at levsim eco's energy_eco_kWh" awk -v a="$(lastv e_eco_kWh "$TMP/eco.csv")" \
  -v b="$(sed -n 's/.*"energy_eco_kWh": \([^,]*\),*/\1/p' "$TMP/eco.json")" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 1e-6 * b) }'
# no working point at 0 rpm with a torque (the step that ends at standstill)
check "torque: no working point at 0 rpm with a torque" \
  awk -F, '($1 == "torque_motor_Nm" || $1 == "torque_motor_derated_Nm") && $2 == 0 && $3 != 0 { bad = 1 } END { exit bad }' "$TMP/torque.csv"
check "efficiency: no working point at 0 rpm with a torque" \
  awk -F, '($1 == "torque_motor_Nm" || $1 == "torque_motor_derated_Nm") && $2 == 0 && $3 != 0 { bad = 1 } END { exit bad }' "$TMP/efficiency.csv"
# the battery's resistance axis starts at 0 (a 0.06 mOhm change is shown as small)
check "battery: the resistance panel's axis starts at 0" \
  awk -F, '$1 == "axis_y" && $2 == 0 { found = 1; if ($3 != 0) bad = 1 } END { exit !(found && !bad) }' "$TMP/battery.csv"
# the kinds the help lists are the kinds tested here
"$LEVSIM" plot --help > "$TMP/help.txt"
listed=$(awk '/^kinds:/ { on = 1; next } /^options:/ { on = 0 } on && /^  [a-z]/ { print $1 }' "$TMP/help.txt" | sort | tr '\n' ' ')
# the log figures are tested in plot_logs.sh, the validation ones in
# plot_validate.sh
LOG_KINDS="gps filter-ma-hampel filter-sg validation sensitivity estimate"
tested=$(for ks in $KINDS $LOG_KINDS; do echo "${ks%%:*}"; done | sort | tr '\n' ' ')
check "help lists the tested kinds ($listed)" test "$listed" = "$tested"

# ---- other sizes and formats ----------------------------------------------
"$LEVSIM" plot speed --out "$TMP/small.png" --size 800x500 --quiet
check "--size 800x500 gives an 800x500 PNG" png_ok "$TMP/small.png" 800x500
"$LEVSIM" plot speed --out "$TMP/speed.svg" --quiet
check "SVG of 1200x900 pt" grep -q 'width="1200pt" height="900pt"' "$TMP/speed.svg"
check "SVG draws text and lines" grep -q '<path' "$TMP/speed.svg"
"$LEVSIM" plot efficiency --out "$TMP/eff.pdf" --quiet
check "PDF of 1200x800 pt" grep -aq 'MediaBox \[ 0 0 1200 800 \]' "$TMP/eff.pdf"
check "PDF signature" test "$(head -c 5 "$TMP/eff.pdf")" = "%PDF-"
(cd "$TMP" && "$LEVSIM" plot soc --format svg --quiet)
check "default name KIND.FORMAT" test -s "$TMP/soc.svg"

# ---- the data drawn are the data simulated --------------------------------
"$LEVSIM" run --quiet --out "$TMP/steps.csv"
S=$TMP/steps.csv
check "speed: real speed" same speed_kmh "$TMP/speed.csv" "$S" speed_kmh 1 time_s 1
check "speed: cycle speed" same speed_target_kmh "$TMP/speed.csv" "$S" speed_target_kmh 1 time_s 1
check "speed: resistant power" same p_wheel_kW "$TMP/speed.csv" "$S" p_wheel_W 0.001 time_s 1
check "speed: motor mechanical power" same p_motor_mech_kW "$TMP/speed.csv" "$S" p_motor_mech_W 0.001 time_s 1
# the working points are the steps with the motor turning (or no torque):
# a column wp marks them
awk -F, -v OFS=, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; print $0, "wp"; next }
  { print $0, ($c["motor_speed_rpm"] > 0 || $c["torque_motor_Nm"] == 0) ? 1 : 0 }' "$S" > "$TMP/steps_wp.csv"
check "torque: working points" same torque_motor_Nm "$TMP/torque.csv" "$TMP/steps_wp.csv" torque_motor_Nm 1 motor_speed_rpm 1 wp
check "efficiency: working points" same torque_motor_Nm "$TMP/efficiency.csv" "$TMP/steps_wp.csv" torque_motor_Nm 1 motor_speed_rpm 1 wp
check "cvt: ratio" same ratio_gearbox "$TMP/cvt.csv" "$S" ratio_gearbox 1 time_s 1
check "cvt: motor speed" same motor_speed_rpm "$TMP/cvt.csv" "$S" motor_speed_rpm 1 time_s 1
check "cvt-map: working points" same p_wheel_kW "$TMP/cvt-map.csv" "$S" p_wheel_W 0.001 omega_fd_radps 1
check "power: motor mechanical" same p_motor_mech_kW "$TMP/power.csv" "$S" p_motor_mech_W 0.001 time_s 1
check "power: motor electrical" same p_motor_elec_kW "$TMP/power.csv" "$S" p_motor_elec_W 0.001 time_s 1
check "power: battery" same p_battery_kW "$TMP/power.csv" "$S" p_battery_W 0.001 time_s 1
check "battery: resistance" same r_mohm "$TMP/battery.csv" "$S" r_ohm 1000 time_s 1
check "battery: OCV" same ocv_V "$TMP/battery.csv" "$S" ocv_V 1 time_s 1
check "battery: terminal voltage" same voltage_V "$TMP/battery.csv" "$S" voltage_V 1 time_s 1
check "battery: current" same current_A "$TMP/battery.csv" "$S" current_A 1 time_s 1
check "soc" same soc_pct "$TMP/soc.csv" "$S" soc 100 time_s 1
check "cycle: the trace the run follows" same speed_kmh "$TMP/cycle.csv" "$S" speed_target_kmh 1 time_s 1
# the range test's repetitions, as levsim range tables them (same defaults)
"$LEVSIM" range --quiet --table "$TMP/reps.csv"
R=$TMP/reps.csv
check "range: Wh/km" same battery_Wh_per_km "$TMP/range.csv" "$R" battery_Wh_per_km 1 repetition 1 complete
check "range: internal Wh/km" same internal_Wh_per_km "$TMP/range.csv" "$R" internal_Wh_per_km 1 repetition 1 complete
check "range: Ah/km" same Ah_per_km "$TMP/range.csv" "$R" Ah_per_km 1 repetition 1 complete
check "range: SOC" same soc_end_pct "$TMP/range.csv" "$R" soc_end 100 repetition 1 complete
# the SAFD cells, as levsim cycle stats --safd writes them
"$LEVSIM" cycle stats ECE15 --safd "$TMP/safd-ref.csv" > /dev/null
check "safd: every cell" awk -F, '
  NR == FNR { if ($1 == "share_pct") { x[++n] = $2; y[n] = $3; z[n] = $4 } next }
  FNR > 1 { k++; d = z[k] - 100 * $5; if (d < 0) d = -d
            if (x[k] != $1 || y[k] != $3 || d > 1e-8) { print "  cell " k; bad = 1; exit } }
  END { exit bad || k != n || n != 720 }' "$TMP/safd.csv" "$TMP/safd-ref.csv"
# the options reach the simulation: another cycle, another vehicle value
"$LEVSIM" plot soc --cycle EUDC --set aux.power_W=400 --data "$TMP/soc2.csv" --out "$TMP/soc2.png" --quiet
"$LEVSIM" run --cycle EUDC --set aux.power_W=400 --quiet --out "$TMP/steps2.csv"
check "soc of EUDC with 400 W aux" same soc_pct "$TMP/soc2.csv" "$TMP/steps2.csv" soc 100 time_s 1

# ---- bad requests -------------------------------------------------------------
expect 2 "fixed-ratio gearbox" -- "$LEVSIM" plot cvt-map --set gearbox.type=fixed \
  --set gearbox.ratio=9 --out "$TMP/none.png"
check "no figure for a CVT map without a CVT" test ! -e "$TMP/none.png" -a ! -e "$TMP/none.png.tmp"
expect 2 "no complete repetition" -- "$LEVSIM" plot range --set battery.capacity_Ah=0.5 \
  --out "$TMP/none.png" --data "$TMP/none.csv"
check "no data file for a refused figure" test ! -e "$TMP/none.csv" -a ! -e "$TMP/none.csv.tmp"
expect 1 "name the figure" -- "$LEVSIM" plot
expect 1 "unknown figure 'bogus'" -- "$LEVSIM" plot bogus
expect 1 "unknown option" -- "$LEVSIM" plot speed --bogus
expect 1 "--size" -- "$LEVSIM" plot speed --size 12
expect 1 "--size" -- "$LEVSIM" plot speed --size 100x100
expect 1 "cannot tell the format" -- "$LEVSIM" plot speed --out "$TMP/x.jpg"
expect 1 "is not a .svg file" -- "$LEVSIM" plot speed --format svg --out "$TMP/x.png"
expect 1 "is not one of png, svg, pdf" -- "$LEVSIM" plot speed --format gif
expect 1 "whole number" -- "$LEVSIM" plot range --max-cycles 0
expect 2 "unknown" -- "$LEVSIM" plot speed --vehicle nosuchpreset
expect 2 "cannot open" -- "$LEVSIM" plot cycle --cycle "$TMP/nothing.csv"
expect 4 "cannot write" -- "$LEVSIM" plot speed --out "$TMP/no/such/dir/x.png"
# a depleted battery: the figure covers the run up to there, exit 3
expect 3 "SOC floor" -- "$LEVSIM" plot soc --set battery.capacity_Ah=0.3 --out "$TMP/dep.png"
check "depleted run still drawn" png_ok "$TMP/dep.png" 1200x700

# ---- levsim report ----------------------------------------------------------
D=$TMP/report/sub
expect 0 "12 figures" -- "$LEVSIM" report --out "$D"
for ks in $KINDS; do
  k=${ks%%:*}; size=${ks#*:}
  check "report $k.png of $size" png_ok "$D/$k.png" "$size"
  check "report $k.svg" grep -q "width=\"${size%x*}pt\" height=\"${size#*x}pt\"" "$D/$k.svg"
  check "report $k.pdf" grep -aq "MediaBox \[ 0 0 ${size%x*} ${size#*x} \]" "$D/$k.pdf"
  check "report data/$k.csv" test -s "$D/data/$k.csv"
  check "index.html shows $k" grep -q "<img src=\"$k.png\"" "$D/index.html"
done
for f in steps.csv summary.json summary.txt range.csv index.html; do
  check "report $f" test -s "$D/$f"
done
check "report: no temporary files" test -z "$(find "$TMP/report" -name '*.tmp')"
# the CVT map's isolines are the boundaries between admissible ratios (half-
# way between them), never the end ratios on the map's clamped plateaus
check "cvt-map: isolines between the admissible ratios, none on the end ratios 2.00 and 4.50" \
  awk -F, '$1 == "isoline_ratio" { n++; if (!($2 > 2.0 + 1e-6 && $2 < 4.5 - 1e-6)) bad++ }
           END { exit !(n >= 2 && bad == 0) }' "$D/data/cvt-map.csv"
# the redraw commands name the cycle the report ran (its default, ECE15;
# levsim plot range's own default is another)
check "report: the range figure's redraw command names the report's cycle" \
  grep -q 'Redraw: <code>levsim plot range --cycle ECE15</code>' "$D/index.html"
check "index.html has the summary table" grep -q "battery consumption" "$D/index.html"
check "index.html gives the redraw command" grep -q "<code>levsim plot speed --cycle ECE15</code>" "$D/index.html"
check "report data = plot data" cmp -s "$D/data/speed.csv" "$TMP/speed.csv"
check "report steps = run steps" cmp -s "$D/steps.csv" "$S"
# a fixed-ratio vehicle: the report leaves the CVT map out and says why
F=$TMP/report-fixed
expect 0 "cvt-map not drawn: vehicle 'quadricycle' has a fixed-ratio gearbox" -- \
  "$LEVSIM" report --out "$F" --set gearbox.type=fixed --set gearbox.ratio=9 \
  --cycle EUDC --formats png --no-range
check "no CVT map file" test ! -e "$F/cvt-map.png"
check "index.html says why" grep -q "Not drawn:</b> vehicle" "$F/index.html"
check "no range figure with --no-range" test ! -e "$F/range.png" -a ! -e "$F/range.csv"
check "only PNG with --formats png" test ! -e "$F/speed.svg" -a -s "$F/speed.png"
check "redraw command keeps the options" grep -q "levsim plot speed --set gearbox.type=fixed --set gearbox.ratio=9 --cycle EUDC" "$F/index.html"
expect 1 "--out DIR" -- "$LEVSIM" report
expect 1 "--formats" -- "$LEVSIM" report --out "$TMP/r" --formats png,gif
expect 2 "unknown" -- "$LEVSIM" report --out "$TMP/r2" --cycle nosuchcycle
check "nothing written for unusable input" test ! -e "$TMP/r2"
# ---- the temperature model: the pack's temperature in the battery figure ----
"$LEVSIM" plot battery --ambient-C -7 --cycle WMTC_PART1_REDUCED --out "$TMP/bt.png" \
  --data "$TMP/bt.csv" --quiet
"$LEVSIM" run --ambient-C -7 --cycle WMTC_PART1_REDUCED --out "$TMP/bt_run.csv" --quiet
check "battery figure at -7 °C: 1200x1100" png_ok "$TMP/bt.png" 1200x1100
check "the pack's temperature drawn is the run's" same battery_temp_C "$TMP/bt.csv" "$TMP/bt_run.csv" battery_temp_C 1 time_s 1
check "the ambient drawn is -7 °C" same ambient_C "$TMP/bt.csv" "$TMP/bt_run.csv" ambient_C 1 time_s 1
check "the pack warms from -7 °C" awk -F, '$1 == "battery_temp_C" { y = $3 } END { exit !(y > -6.5) }' "$TMP/bt.csv"
"$LEVSIM" plot battery --cycle WMTC_PART1_REDUCED --out "$TMP/bt0.png" --data "$TMP/bt0.csv" --quiet
check "no temperature panel without the model" test "$(grep -c '^battery_temp_C,' "$TMP/bt0.csv")" -eq 0
expect 1 "--ambient-C 99: not a temperature a road vehicle meets" -- "$LEVSIM" plot battery --ambient-C 99 --out "$TMP/x.png"
"$LEVSIM" report --ambient-C -7 --out "$TMP/rt" --formats png --no-range --quiet
check "report at -7 °C: the pack's temperature in the summary" grep -q "battery pack at the end" "$TMP/rt/index.html"
check "report at -7 °C: its battery figure has the temperature" grep -q "^battery_temp_C," "$TMP/rt/data/battery.csv"
finish
