# levsim run: the default job, its files, and the documented options.
. "$(dirname "$0")/lib.inc" "$@"

expect 0 "energy audit" -- "$LEVSIM" run
expect 0 "vehicle 'quadricycle' on cycle 'ECE15'" -- "$LEVSIM" run
expect 0 "" -- "$LEVSIM" run --quiet --out "$TMP/steps.csv" --json "$TMP/sum.json"
check "quiet prints nothing" test ! -s "$TMP/out"
# per-step CSV: header plus one row per sample of ECE-15 (196)
check "steps.csv rows" test "$(wc -l < "$TMP/steps.csv")" -eq 197
for col in time_s speed_mps f_total_N omega_motor_radps ratio_gearbox eff_gearbox \
    torque_req_Nm torque_peak_Nm torque_motor_Nm torque_friction_Nm p_motor_mech_W \
    eff_motor p_motor_elec_W p_battery_W ocv_V r_ohm current_A soc flags; do
  check "steps.csv has $col" grep -q "$col" "$TMP/steps.csv"
done
for key in distance_km battery_Wh_per_km delta_soc final_soc audit_residual_pct \
    speed_deficit_max_kmh time_outside_band_s distance_deficit_km; do
  check "summary.json has $key" grep -q "\"$key\"" "$TMP/sum.json"
done
check "no temporary file left" test ! -e "$TMP/steps.csv.tmp"
# the JSON distance equals the ECE-15 trace distance (1.0146 km)
dist=$(sed -n 's/.*"distance_km": \([0-9.]*\).*/\1/p' "$TMP/sum.json")
check "json distance $dist" awk -v d="$dist" 'BEGIN { exit !(d > 1.0145 && d < 1.0147) }'
# the CSV's last SOC equals the JSON's final SOC
last_soc=$(tail -n 1 "$TMP/steps.csv" | awk -F, '{print $37}')
json_soc=$(sed -n 's/.*"final_soc": \([0-9.e-]*\).*/\1/p' "$TMP/sum.json")
check "csv soc = json soc" test "$last_soc" = "$json_soc"
# options change the result the way they should
expect 0 "vehicle 'quadricycle-initial'" -- "$LEVSIM" run --vehicle quadricycle-initial
expect 0 "cycle 'EUDC'" -- "$LEVSIM" run --cycle eudc
expect 0 "0.50000 ->" -- "$LEVSIM" run --soc0 0.5
expect 0 "(step 0.5 s)" -- "$LEVSIM" run --dt 0.5
expect 0 "band +-3.2 km/h" -- "$LEVSIM" run --band-kmh 3.2
"$LEVSIM" run --json "$TMP/a.json" --quiet
"$LEVSIM" run --json "$TMP/b.json" --quiet --set aux.power_W=400
wa=$(sed -n 's/.*"battery_Wh_per_km": \([0-9.]*\).*/\1/p' "$TMP/a.json")
wb=$(sed -n 's/.*"battery_Wh_per_km": \([0-9.]*\).*/\1/p' "$TMP/b.json")
check "more aux, more Wh/km ($wa < $wb)" awk -v a="$wa" -v b="$wb" 'BEGIN { exit !(a < b) }'
# a user cycle file
printf 'time_s,speed_kmh\n0,0\n10,20\n20,20\n30,0\n' > "$TMP/trip.csv"
expect 0 "cycle 'trip'" -- "$LEVSIM" run --cycle "$TMP/trip.csv"
# listing and help
expect 0 "WMTC_PART1_REDUCED" -- "$LEVSIM" cycles
expect 0 "--set KEY=VALUE" -- "$LEVSIM" run --help
expect 0 "commands:" -- "$LEVSIM" --help
expect 0 "levsim" -- "$LEVSIM" --version
# the vehicle's keys: listed with unit, range and value; one read back
expect 0 "vehicle.mass_kg                          number   kg           in [1, 1e+06]          1919" -- "$LEVSIM" vehicle --vehicle changchun --keys
expect 0 "vehicle.road_A_N = 193.40000000000001" -- "$LEVSIM" vehicle --vehicle changchun --get vehicle.road_A_N
expect 0 "vehicle.max_speed_kmh = 75" -- "$LEVSIM" vehicle --set vehicle.max_speed_kmh=75 --get vehicle.max_speed_kmh
expect 1 "did you mean 'mass_kg'" -- "$LEVSIM" vehicle --get vehicle.mass
expect 1 "is an input from which the vehicle derives a value" -- "$LEVSIM" vehicle --get vehicle.width_mm
"$LEVSIM" vehicle --keys > "$TMP/keys.txt"
check "--keys lists every key once (more than 100)" test "$(tail -n +2 "$TMP/keys.txt" | awk '{print $1}' | sort -u | wc -l)" -gt 100
finish
