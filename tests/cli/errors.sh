# levsim: bad input gets a clear message and a non-zero exit, and no file
# that looks complete.
. "$(dirname "$0")/lib.inc" "$@"

expect 1 "unknown command" -- "$LEVSIM" fly
expect 1 "unknown option '--bogus'" -- "$LEVSIM" run --bogus
expect 1 "missing value" -- "$LEVSIM" run --cycle
expect 1 "not a finite number" -- "$LEVSIM" run --soc0 abc
expect 1 "not a finite number" -- "$LEVSIM" run --dt nan
expect 2 "unknown vehicle preset 'tractor'" -- "$LEVSIM" run --vehicle tractor
expect 2 "cannot open" -- "$LEVSIM" run --cycle "$TMP/none.csv"
expect 2 "cannot open" -- "$LEVSIM" run --vehicle "$TMP/none.toml"
expect 2 "unknown" -- "$LEVSIM" run --cycle NOSUCHCYCLE
expect 2 "soc0" -- "$LEVSIM" run --soc0 1.5
expect 2 "aux.power_W" -- "$LEVSIM" run --set aux.power_W=-5
expect 2 "unknown key" -- "$LEVSIM" run --set aux.powr_W=5
expect 2 "inverter.eff" -- "$LEVSIM" run --set inverter.eff=1.2
# malformed cycle files: the message names the line
printf 'time_s,speed_kmh\n0,0\n1,5\n1,6\n' > "$TMP/backward.csv"
expect 2 ":4:" -- "$LEVSIM" run --cycle "$TMP/backward.csv"
printf 'time_s,speed_kmh\n0,0\n1,nan\n' > "$TMP/nan.csv"
expect 2 ":3:" -- "$LEVSIM" run --cycle "$TMP/nan.csv"
printf 'time_s,speed_kmh\n0,0\n1,-4\n' > "$TMP/neg.csv"
expect 2 ":3:" -- "$LEVSIM" run --cycle "$TMP/neg.csv"
# a vehicle file with an unknown key: file, line and key
printf '[vehicle]\nmass_kg = 900\nmass_kgg = 5\n' > "$TMP/bad.toml"
expect 2 "bad.toml:3" -- "$LEVSIM" run --vehicle "$TMP/bad.toml"
expect 2 "mass_kgg" -- "$LEVSIM" run --vehicle "$TMP/bad.toml"
# the battery runs out: exit 3, the summary and files up to there
expect 3 "SOC floor" -- "$LEVSIM" run --set battery.capacity_Ah=0.02 --json "$TMP/dep.json" --out "$TMP/dep.csv"
check "depleted json written" grep -q '"status": "depleted"' "$TMP/dep.json"
check "depleted csv written" test -s "$TMP/dep.csv"
# an output that cannot be written: exit 4 and no partial file
expect 4 "cannot write" -- "$LEVSIM" run --quiet --out "$TMP/no/such/dir/steps.csv"
check "no partial file" test ! -e "$TMP/no/such/dir/steps.csv.tmp"
finish
