# levsim log, filter and cvt: the shipped real logs, the outputs that levsim
# run takes back, the round trip of the CVT identification, and bad input.
. "$(dirname "$0")/lib.inc" "$@"

LOGS=$SRC/data/logs
T1=$LOGS/twizy_T1_06_30_2021_1_rows1-900.csv
T3=$LOGS/twizy_T3_05_25_2021_1.csv
CC=$LOGS/changchun_trip_022.csv
num() { sed -n "s/.*\"$1\": \([-0-9.e]*\).*/\1/p" "$2"; }

# --- import and cleaning of the shipped logs --------------------------------
expect 0 "rows                 900 read, 900 kept" -- "$LEVSIM" log --log "$T1" --mapping "$LOGS/twizy.map"
expect 0 "bridged linearly (line 233)" -- "$LEVSIM" log --log "$T1"
expect 0 "altitude glitch            40  interpolated (lines 405, 406" -- "$LEVSIM" log --log "$T1"
expect 0 "longest 20 s (before line 233)" -- "$LEVSIM" log --log "$T1"
expect 0 "GPS speed vs the speed sensor" -- "$LEVSIM" log --log "$T3"
expect 0 "rows                 961 read, 961 kept" -- "$LEVSIM" log --log "$T3"
# the Changchun current is negative when discharging: the mapping says so,
# and the net energy per km is the dataset's (122.8 Wh/km)
expect 0 "current <- batt_current_A [-A]" -- "$LEVSIM" log --log "$CC" --mapping "$LOGS/changchun.map"
expect 0 "123.3 Wh/km" -- "$LEVSIM" log --log "$CC" --mapping "$LOGS/changchun.map"
expect 0 "not used: clock_start" -- "$LEVSIM" log --log "$CC"

# the cycle it writes runs, and its distance is the one printed
expect 0 "wrote $TMP/t1.csv (919 samples)" -- "$LEVSIM" log --log "$T1" --out "$TMP/t1.csv" --grade --flags "$TMP/t1_flags.csv" --resampled "$TMP/t1_res.csv"
check "cycle header" test "$(head -n 1 "$TMP/t1.csv")" = "time_s,speed_kmh,grade_rad"
check "flags list the 40 altitude rows" test "$(grep -c altitude_glitch "$TMP/t1_flags.csv")" -eq 40
check "flags list the gap" grep -q '^233,250,gap,bridged linearly,20,' "$TMP/t1_flags.csv"
check "resampled has the flags column" grep -q 'altitude_glitch' "$TMP/t1_res.csv"
expect 0 "cycle 't1'" -- "$LEVSIM" run --cycle "$TMP/t1.csv" --json "$TMP/t1.json" --set vehicle.max_speed_kmh=0
d=$(num distance_target_km "$TMP/t1.json")
expect 0 "resampled to 1 s: 919 samples in 1 part, $(printf '%.3f' "$d") km" -- "$LEVSIM" log --log "$T1"
# split at the gap: two cycles
expect 0 "2 parts" -- "$LEVSIM" log --log "$T1" --split --out "$TMP/split.csv"
check "part 1 written" test -s "$TMP/split_part1.csv"
check "part 2 written" test -s "$TMP/split_part2.csv"
check "part 1 ends before the gap" test "$(wc -l < "$TMP/split_part1.csv")" -eq 232
expect 0 "cycle 'split_part2'" -- "$LEVSIM" run --cycle "$TMP/split_part2.csv"

# --- filters ----------------------------------------------------------------
"$LEVSIM" log --log "$T3" --out "$TMP/t3.csv" --quiet
expect 0 "filter sg:7:3 on 961 samples" -- "$LEVSIM" filter --cycle "$TMP/t3.csv" --thesis --out "$TMP/t3f.csv"
expect 0 "peak acceleration         6.600 m/s2 -> 2.200 m/s2" -- "$LEVSIM" filter --cycle "$TMP/t3.csv" --thesis
expect 0 "Hampel replaced              50 points" -- "$LEVSIM" filter --cycle "$TMP/t3.csv" --filter hampel:7:1.5
expect 0 "hampel:7:1.5 then sg:7:3" -- "$LEVSIM" filter --cycle "$TMP/t3.csv" --filter hampel:7:1.5 --thesis
expect 0 "cycle 't3f'" -- "$LEVSIM" run --cycle "$TMP/t3f.csv"
expect 0 "sg:7:5" -- "$LEVSIM" filter --cycle "$TMP/t3.csv" --compare
# levsim log applies the same filter: same file
"$LEVSIM" log --log "$T3" --thesis --out "$TMP/t3f_log.csv" --quiet
check "log --thesis = filter --thesis" cmp -s "$TMP/t3f.csv" "$TMP/t3f_log.csv"

# --- CVT identification -----------------------------------------------------
expect 0 "energy difference" -- "$LEVSIM" cvt --roundtrip --out "$TMP/map.csv" --log-out "$TMP/synth.csv"
"$LEVSIM" cvt --roundtrip > "$TMP/rt.txt"
share=$(sed -n 's/.*nodes with data *[0-9]*: within one step \([0-9.]*\) %.*/\1/p' "$TMP/rt.txt")
check "round trip: $share % of the data nodes within one ratio step" awk -v s="$share" 'BEGIN { exit !(s >= 95) }'
de=$(sed -n 's/^energy difference *\([-+0-9.]*\) %.*/\1/p' "$TMP/rt.txt")
check "round trip: energy difference $de %" awk -v d="$de" 'BEGIN { exit !(d < 0.5 && d > -0.5) }'
# the simulated log read back as a log gives the same map
expect 0 "wrote $TMP/map2.csv" -- "$LEVSIM" cvt --log "$TMP/synth.csv" --out "$TMP/map2.csv"
check "same map from the log file" cmp -s "$TMP/map.csv" "$TMP/map2.csv"
expect 0 "motor_speed <- motor_rpm [rpm]" -- "$LEVSIM" log --log "$TMP/synth.csv"
# levsim run takes the map: --set and a vehicle file next to it
expect 0 "energy audit" -- "$LEVSIM" run --set "gearbox.map_file=$TMP/map.csv" --json "$TMP/idmap.json"
"$LEVSIM" run --json "$TMP/true.json" --quiet
a=$(num battery_Wh_per_km "$TMP/true.json")
b=$(num battery_Wh_per_km "$TMP/idmap.json")
check "ECE-15 with the identified map within 1 % ($a, $b)" awk -v a="$a" -v b="$b" 'BEGIN { d = (b - a) / a; exit !(d < 0.01 && d > -0.01) }'
printf '[gearbox]\nmap_file = "map.csv"\n' > "$TMP/idcar.toml"
expect 0 "vehicle 'quadricycle'" -- "$LEVSIM" run --vehicle "$TMP/idcar.toml"
# the shared logs have no motor speed
expect 2 "no motor speed column" -- "$LEVSIM" cvt --log "$T3"

# --- bad input --------------------------------------------------------------
expect 1 "no log given" -- "$LEVSIM" log
expect 2 "cannot open" -- "$LEVSIM" log --log "$TMP/none.csv"
expect 2 "column 'velocity' (mapped to speed) is not in the header" -- "$LEVSIM" log --log "$T3" --column speed=velocity:kmh
expect 1 "unknown unit 'mph'" -- "$LEVSIM" log --log "$T3" --column speed=speed_kmh:mph
expect 1 "--column: sped: unknown quantity" -- "$LEVSIM" log --log "$T3" --column sped=speed_kmh
printf 'time_s,speed_kmh\n0,0\n1,5\n2,fast\n' > "$TMP/text.csv"
expect 2 "text.csv:4: speed_kmh: 'fast' is not a number" -- "$LEVSIM" log --log "$TMP/text.csv"
printf '' > "$TMP/empty.csv"
expect 2 "empty log" -- "$LEVSIM" log --log "$TMP/empty.csv"
printf 'time_s,speed_kmh\n0,5\n' > "$TMP/one.csv"
expect 2 "one.csv:2: a log needs at least 2 rows, found 1" -- "$LEVSIM" log --log "$TMP/one.csv"
printf 'time_s,speed_kmh\n0,0\n1,NaN\n' > "$TMP/nan.csv"
expect 2 "nan.csv:3: speed_kmh: 'NaN' is not a finite number" -- "$LEVSIM" log --log "$TMP/nan.csv"
awk 'BEGIN { print "time_s,speed_kmh"; for (i = 0; i < 20; i++) print 100 + i ",5"; for (i = 0; i < 20; i++) print i ",5" }' > "$TMP/back.csv"
expect 2 "back.csv:22: time_s: time goes back from 119 s (line 21) to 0 s" -- "$LEVSIM" log --log "$TMP/back.csv"
printf 'time_s,speed_kmh\n0,0\n1,5\n1,6\n2,6\n' > "$TMP/dup.csv"
expect 0 "duplicate time              1  row dropped (line 4)" -- "$LEVSIM" log --log "$TMP/dup.csv"
printf 'time_s,speed_kmh\n0,0\n1,5\n2,6\n3,0\n' > "$TMP/short.csv"
expect 2 "the sg window of 7 samples is longer than the signal (4 samples)" -- "$LEVSIM" filter --cycle "$TMP/short.csv" --thesis
expect 2 "longer than the signal" -- "$LEVSIM" log --log "$TMP/short.csv" --thesis
expect 1 "--filter: sg window 6 is even" -- "$LEVSIM" filter --cycle "$TMP/t3.csv" --filter sg:6:3
expect 1 "--filter: Savitzky-Golay order 7 must be >= 0 and below the window (7)" -- "$LEVSIM" filter --cycle "$TMP/t3.csv" --filter sg:7:7
expect 1 "unknown filter 'median'" -- "$LEVSIM" filter --cycle "$TMP/t3.csv" --filter median:5
expect 1 "no filter given" -- "$LEVSIM" filter --cycle "$TMP/t3.csv"
expect 1 "give either --log FILE or --roundtrip" -- "$LEVSIM" cvt
expect 1 "--nx must be a whole number" -- "$LEVSIM" cvt --roundtrip --nx 2.5
expect 4 "cannot write" -- "$LEVSIM" log --log "$T3" --out "$TMP/no/such/dir/x.csv" --quiet
check "no partial file" test ! -e "$TMP/no/such/dir/x.csv.tmp"
finish
