# levsim range and levsim cycle: the test procedure and cycle statistics.
. "$(dirname "$0")/lib.inc" "$@"

expect 0 "stopped by" -- "$LEVSIM" range --json "$TMP/r.json" --table "$TMP/t.csv"
for key in range_km cycles stop_reason battery_Wh_per_km mains_Wh_per_km \
    energy_request_no_regen_kJ energy_request_full_regen_kJ peak_power_request_kW mean_range_km; do
  check "range json has $key" grep -q "\"$key\"" "$TMP/r.json"
done
check "stopped at the SOC floor" grep -q '"stop_reason": "soc_floor"' "$TMP/r.json"
# the per-repetition table: a header and one row per repetition
reps=$(sed -n 's/.*"cycles_complete": \([0-9]*\).*/\1/p' "$TMP/r.json")
check "table rows = repetitions + 1 partial ($reps)" test "$(wc -l < "$TMP/t.csv")" -eq $((reps + 2))
# mains consumption exceeds battery consumption
bw=$(sed -n 's/.*"battery_Wh_per_km": \([0-9.]*\).*/\1/p' "$TMP/r.json")
mw=$(sed -n 's/.*"mains_Wh_per_km": \([0-9.]*\).*/\1/p' "$TMP/r.json")
check "mains $mw > battery $bw Wh/km" awk -v b="$bw" -v m="$mw" 'BEGIN { exit !(m > b) }'
expect 0 "stopped by                trace" -- "$LEVSIM" range --strict
expect 0 "excursions up to 1.999 s" -- "$LEVSIM" range --wmtc --cycle ECE15x4_UDC
expect 0 "at 7.0 A" -- "$LEVSIM" range --cycle ECE15 --charge-current-A 7 --max-cycles 2
"$LEVSIM" range --cycle ECE15 --max-cycles 2 --quiet --out "$TMP/steps.csv"
check "range steps csv: 196 + 195 rows + header" test "$(wc -l < "$TMP/steps.csv")" -eq 392
expect 1 "whole number" -- "$LEVSIM" range --max-cycles 0.5
expect 1 "unknown option" -- "$LEVSIM" range --bogus
expect 2 "charger_eff" -- "$LEVSIM" range --charger-eff 2

# a cycle the vehicle cannot even start: one repetition and a clear message
printf 'time_s,speed_kmh,grade_pct\n0,0,75\n10,20,75\n20,20,75\n30,0,75\n' > "$TMP/wall.csv"
expect 2 "cannot drive cycle 'wall'" -- "$LEVSIM" range --cycle "$TMP/wall.csv"
# synthesis: no trips, trips that never stop, an unreachable target
expect 1 "name at least one cycle" -- "$LEVSIM" cycle synth --out "$TMP/s.csv"
printf 'time_s,speed_kmh\n0,30\n100,30\n' > "$TMP/flat.csv"
expect 2 "no micro-trip" -- "$LEVSIM" cycle synth "$TMP/flat.csv" --out "$TMP/s.csv"
expect 2 "less than the target duration" -- "$LEVSIM" cycle synth ECE15 --duration-s 100000 --out "$TMP/s.csv"
check "no cycle written on failure" test ! -e "$TMP/s.csv"
expect 0 "synthesised cycle" -- "$LEVSIM" cycle synth ECE15x4_UDC UDDS --seed 3 --out "$TMP/s.csv"
# a duration or distance asked for is the target the table shows
"$LEVSIM" cycle synth ECE15x4_UDC UDDS --duration-s 1192 --out "$TMP/sd.csv" > "$TMP/sd.txt" 2>&1
check "--duration-s 1192 is the duration target shown" grep -Eq '^duration +s +1192 ' "$TMP/sd.txt"
"$LEVSIM" cycle synth ECE15x4_UDC UDDS --distance-km 9 --out "$TMP/sk.csv" > "$TMP/sk.txt" 2>&1
check "--distance-km 9 is the distance target shown" grep -Eq '^distance +km +9 ' "$TMP/sk.txt"
check "synth csv" test "$(head -2 "$TMP/s.csv" | tail -1)" = "time_s,speed_kmh"
# the thesis's targets (section 5.1): raised speeds, duration and idle time;
# the accelerations at the median; and one statistic's own target
"$LEVSIM" cycle synth ECE15x4_UDC WMTC_PART1 ARTEMIS_URBAN UDDS --thesis-targets \
  --out "$TMP/st.csv" > "$TMP/st.txt" 2>&1
"$LEVSIM" cycle synth ECE15x4_UDC WMTC_PART1 ARTEMIS_URBAN UDDS --out "$TMP/sm.csv" > "$TMP/sm.txt" 2>&1
check "--thesis-targets: max 51, mean 21 km/h, 1192 s, 11 % idle" sh -c \
  "grep -Eq '^max speed +km/h +51 ' '$TMP/st.txt' && grep -Eq '^mean speed +km/h +21 ' '$TMP/st.txt' &&
   grep -Eq '^duration +s +1192 ' '$TMP/st.txt' && grep -Eq '^idle time +% +11 ' '$TMP/st.txt'"
check "--thesis-targets: the accelerations stay at the median" \
  test "$(grep '^mean acceleration' "$TMP/st.txt" | awk '{print $4}')" = "$(grep '^mean acceleration' "$TMP/sm.txt" | awk '{print $4}')"
"$LEVSIM" cycle synth ECE15x4_UDC UDDS --target mean_speed_kmh=30 > "$TMP/sv.txt" 2>&1
check "--target mean_speed_kmh=30 is the target shown" grep -Eq '^mean speed +km/h +30 ' "$TMP/sv.txt"
expect 1 "is not KEY=VALUE" -- "$LEVSIM" cycle synth UDDS --target speed=3
expect 2 "a deceleration is < 0" -- "$LEVSIM" cycle synth UDDS ECE15 --target max_decel_mps2=2

expect 0 "max speed" -- "$LEVSIM" cycle stats ECE15
expect 0 "median" -- "$LEVSIM" cycle stats ECE15 EUDC WMTC_PART1_REDUCED
expect 0 "idle below 0.50 km/h" -- "$LEVSIM" cycle stats --stop-kmh 0.5 ECE15
"$LEVSIM" cycle stats ECE15 --json "$TMP/s.json" --safd "$TMP/safd.csv" > /dev/null
check "stats json" grep -q '"v_mean_kmh": 18.7' "$TMP/s.json"
check "safd csv: header + 30 x 24 cells" test "$(wc -l < "$TMP/safd.csv")" -eq 721
expect 0 "micro-trips of ECE15 (idle below 1.00 km/h): 3" -- "$LEVSIM" cycle microtrips ECE15
expect 1 "name at least one cycle" -- "$LEVSIM" cycle stats
expect 1 "unknown subcommand" -- "$LEVSIM" cycle bogus
expect 2 "cannot open" -- "$LEVSIM" cycle stats "$TMP/nothing.csv"
# the JSON's cycle_distance_km is the cycle's own distance, distance_driven_km
# what the vehicle drove of it (less where it cannot follow)
"$LEVSIM" range --vehicle quadricycle --cycle US06 --json "$TMP/us06.json" --quiet
cd_km=$(sed -n 's/.*"cycle_distance_km": \([^,]*\),*/\1/p' "$TMP/us06.json")
dd_km=$(sed -n 's/.*"distance_driven_km": \([^,]*\),*/\1/p' "$TMP/us06.json")
check "cycle_distance_km is US06's 12.888 km (got $cd_km)" awk -v x="$cd_km" 'BEGIN { exit !(x > 12.887 && x < 12.889) }'
check "distance_driven_km is less: the quadricycle cannot follow US06 (got $dd_km)" awk -v x="$dd_km" -v c="$cd_km" 'BEGIN { exit !(x < c) }'
finish
