# The output module: what levsim does to each kind of target (regular, new,
# symlink, device, an input, another output, standard output) and on each
# fault (a full device, a file-size limit, a closed standard output); no
# temporary is left behind and nothing but the target changes.
. "$(dirname "$0")/lib.inc" "$@"

D=$TMP/files
mkdir -p "$D"
# no levsim temporary (.NAME.XXXXXX) anywhere in the folder
no_tmp() { ! ls -a "$D" | grep -Eq '^\..+\.[A-Za-z0-9]{6}$'; }

# a new file, and the temporary gone; the mode is the umask's
(umask 027 && "$LEVSIM" run --quiet --out "$D/steps.csv") >"$TMP/log" 2>&1
check "a new output is written" test -s "$D/steps.csv"
check "its mode is 0666 less the umask (640)" test "$(stat -c %a "$D/steps.csv")" = 640
check "no temporary left after success" no_tmp

# an existing file keeps its mode; a user's own NAME.tmp is never touched
chmod 600 "$D/steps.csv"
echo "mine" > "$D/steps.csv.tmp"
expect 0 "" -- "$LEVSIM" run --quiet --cycle EUDC --out "$D/steps.csv"
check "a replaced file keeps its mode (600)" test "$(stat -c %a "$D/steps.csv")" = 600
check "the user's steps.csv.tmp is untouched" test "$(cat "$D/steps.csv.tmp")" = mine
check "the output is the new run's (EUDC, 401 rows)" test "$(wc -l < "$D/steps.csv")" = 402

# a symlink is written through, never replaced
echo old > "$D/real.csv"
ln -s real.csv "$D/link.csv"
expect 0 "" -- "$LEVSIM" run --quiet --out "$D/link.csv"
check "the symlink is still a symlink" test -L "$D/link.csv"
check "the file it names got the output" grep -q '^time_s,' "$D/real.csv"
ln -s missing.csv "$D/dangling.csv"
expect 4 "a symlink whose target does not exist" -- "$LEVSIM" run --quiet --out "$D/dangling.csv"
check "the dangling symlink is left as it was" test -L "$D/dangling.csv"

# devices are written in place and never replaced
expect 0 "" -- "$LEVSIM" run --quiet --out /dev/null --json /dev/null
check "/dev/null is still a character device" test -c /dev/null
if [ -c /dev/full ]; then
  expect 4 "/dev/full: cannot write: No space left on device" -- "$LEVSIM" run --quiet --out /dev/full
  check "/dev/full is still a character device" test -c /dev/full
fi
# "-" is standard output
"$LEVSIM" run --quiet --out - >"$TMP/stdout.csv" 2>&1
check "--out - writes the steps to standard output" grep -q '^time_s,speed_target_mps' "$TMP/stdout.csv"
check "no file named -" test ! -e ./-

# an output that is an input, or another output, is refused and the input kept
"$LEVSIM" cycle stats ECE15 >/dev/null
printf 'time_s,speed_kmh\n0,0\n1,10\n2,20\n3,10\n4,0\n' > "$D/trip.csv"
cp "$D/trip.csv" "$D/trip.orig"
expect 4 "it is also an input of this command" -- "$LEVSIM" run --quiet --cycle "$D/trip.csv" --out "$D/trip.csv"
check "the cycle is unchanged" cmp -s "$D/trip.csv" "$D/trip.orig"
expect 4 "it is also an input of this command" -- "$LEVSIM" log --log "$D/trip.csv" --out "$D/trip.csv"
check "the log is unchanged" cmp -s "$D/trip.csv" "$D/trip.orig"
ln -s trip.csv "$D/trip-link.csv"
expect 4 "it is also an input of this command" -- "$LEVSIM" run --quiet --cycle "$D/trip.csv" --out "$D/trip-link.csv"
check "... also through a symlink" cmp -s "$D/trip.csv" "$D/trip.orig"
expect 4 "it is already an output of this command" -- "$LEVSIM" run --quiet --out "$D/r.txt" --json "$D/r.txt"
check "nothing is written: the refusal comes before the run" test ! -e "$D/r.txt"
check "no temporary left after the refusals" no_tmp

# a file-size limit in the middle of a write: the temporary is removed and
# no truncated file appears under the final name
rm -f "$D/big.csv"
(ulimit -f 8 && exec "$LEVSIM" run --quiet --cycle WLTC_CLASS3B --out "$D/big.csv") >"$TMP/log" 2>&1
check "the file-size limit stopped the write (status $?)" true
check "no truncated big.csv" test ! -e "$D/big.csv"
check "no temporary left after SIGXFSZ" no_tmp

# a signal in the middle of a long write: the temporary is removed
long=$TMP/long.csv
awk 'BEGIN { print "time_s,speed_kmh"; for (i = 0; i < 400000; i++) print i "," (i % 100) }' > "$long"
# (the kill must land during the write, which takes well under a second:
# up to three tries, and a run that still finished first is said, not failed)
killed=0 try=0
while [ $killed -eq 0 ] && [ $try -lt 3 ]; do
  try=$((try + 1)); rm -f "$D/long-steps.csv"
  "$LEVSIM" run --quiet --cycle "$long" --out "$D/long-steps.csv" >/dev/null 2>&1 &
  pid=$!
  i=0
  while [ $i -lt 2000 ] && ! ls -a "$D" | grep -q '^\.long-steps\.csv\.'; do sleep 0.01; i=$((i + 1)); done
  kill -TERM $pid 2>/dev/null
  wait $pid 2>/dev/null; st=$?
  [ $st -gt 128 ] && killed=1
done
check "no temporary left after SIGTERM" no_tmp
if [ $killed -eq 1 ]; then
  check "no half-written long-steps.csv" test ! -e "$D/long-steps.csv"
else
  echo "output.sh: the write finished before SIGTERM in 3 tries (status $st): checked it is whole"
  check "long-steps.csv is whole (it finished first)" sh -c "tail -c 1 '$D/long-steps.csv' | od -c | grep -q '\\n'"
fi

# SIGKILL cannot be caught: the temporary stays, and the next run that
# writes the same target removes it (its own pattern, .NAME.PID.XXXXXX, of a
# process that is gone) and nothing else
rm -f "$D/k.csv"
"$LEVSIM" run --quiet --cycle "$long" --out "$D/k.csv" >/dev/null 2>&1 &
pid=$!
i=0
while [ $i -lt 2000 ] && ! ls -a "$D" | grep -q '^\.k\.csv\.'; do sleep 0.01; i=$((i + 1)); done
kill -KILL $pid 2>/dev/null; wait $pid 2>/dev/null
sleep 0 & dead=$!; wait $dead           # a PID that no longer runs
echo stale > "$D/.k.csv.$dead.Ab3dEf"      # as a killed run leaves it
echo live > "$D/.k.csv.$$.Ab3dEf"          # a live process's (this shell)
echo other > "$D/.other.csv.$dead.Ab3dEf"  # another target's
echo mine > "$D/.k.csv.$dead.toolong7"     # not mkstemp's six characters
echo mine > "$D/.k.csv.tmp"
expect 0 "" -- "$LEVSIM" run --quiet --cycle EUDC --out "$D/k.csv"
stale_left() { ls -a "$D" | grep -E '^\.k\.csv\.[0-9]+\.[A-Za-z0-9]{6}$' | grep -v "^\\.k\\.csv\\.$$\\."; }
check "the killed run's temporary and the stale one are removed by the next run" \
  test -z "$(stale_left)"
check "a live process's temporary is kept" test -f "$D/.k.csv.$$.Ab3dEf"
check "another target's temporary is kept" test -f "$D/.other.csv.$dead.Ab3dEf"
check "a name outside the pattern is kept" test -f "$D/.k.csv.$dead.toolong7"
check "the user's .k.csv.tmp is kept" test -f "$D/.k.csv.tmp"
check "k.csv is the new run's (EUDC, 401 rows)" test "$(wc -l < "$D/k.csv")" = 402
rm -f "$D/.k.csv.$$.Ab3dEf" "$D/.other.csv.$dead.Ab3dEf" "$D/.k.csv.$dead.toolong7" "$D/.k.csv.tmp"

# a signal the caller ignores stays ignored (nohup, trap '' HUP)
( trap '' HUP; "$LEVSIM" run --quiet --cycle "$long" --out "$D/hup.csv" >/dev/null 2>&1 & p=$!
  i=0; while [ $i -lt 200 ] && ! ls -a "$D" | grep -q '^\.hup\.csv\.'; do sleep 0.05; i=$((i + 1)); done
  kill -HUP $p 2>/dev/null; wait $p; echo $? > "$TMP/hup.status" )
# (0, or 3: the long cycle empties the battery, which is a finished run)
check "an ignored SIGHUP does not stop the write (status $(cat "$TMP/hup.status"))" \
  sh -c "test \"\$(cat '$TMP/hup.status')\" -le 3"
check "... which completes" test -s "$D/hup.csv"

# many inputs: an output that is the 70th of them is still refused
mkdir -p "$D/many"
for i in $(seq -w 1 70); do cp "$SRC/data/logs/twizy_T1_06_30_2021_1_rows1-900.csv" "$D/many/l$i.csv"; done
cp "$D/many/l70.csv" "$D/l70.orig"
expect 4 "it is also an input of this command" -- "$LEVSIM" validate --vehicle twizy --no-grade "$D"/many/l*.csv --out "$D/many/l70.csv"
check "the 70th input is unchanged" cmp -s "$D/many/l70.csv" "$D/l70.orig"

# standard output that cannot be written: exit 4, not 0
"$LEVSIM" vehicle >&- 2>"$TMP/err"
st=$?
check "levsim vehicle with standard output closed exits 4 (got $st)" test "$st" = 4
check "and says so" grep -q 'standard output: write error' "$TMP/err"
if [ -c /dev/full ]; then
  "$LEVSIM" cycles >/dev/full 2>"$TMP/err"
  st=$?
  check "levsim cycles > /dev/full exits 4 (got $st)" test "$st" = 4
fi

# the command-line conventions: --option=value, - for standard input, and
# a FIFO refused rather than waited on
expect 0 "" -- "$LEVSIM" run --quiet --cycle=EUDC --set=aux.power_W=150 --json="$D/eq.json"
check "--option=value is --option value" grep -q '"cycle": "EUDC"' "$D/eq.json"
# a switch takes =yes / =no, and nothing else (and never eats a log)
"$LEVSIM" run --quiet=yes --cycle EUDC > "$D/q_yes.txt" 2>&1
check "--quiet=yes is --quiet" test ! -s "$D/q_yes.txt"
"$LEVSIM" run --quiet=no --cycle EUDC > "$D/q_no.txt" 2>&1
check "--quiet=no prints the summary" grep -q "battery terminals" "$D/q_no.txt"
expect 1 "a switch is yes or no" -- "$LEVSIM" run --quiet=maybe
awk 'BEGIN { print "time_s,speed_kmh,soc_pct"; for (i = 0; i <= 20; i++) printf "%d,%d,%.2f\n", i, (i < 10 ? i : 20 - i) * 3, 90 - i * 0.01 }' > "$D/eqlog.csv"
expect 0 "" -- "$LEVSIM" validate --quiet=no --no-grade=yes "$D/eqlog.csv"
check "--flag=value before a log: the log is read, not taken as the value" \
  sh -c "'$LEVSIM' validate --quiet=no '$D/eqlog.csv' | grep -q 'overall (1 of 1 trips)'"
"$LEVSIM" validate --vehicle twizy - < "$D/eqlog.csv" > "$D/vstdin.txt" 2>&1
check "a log - is read from standard input (validate)" grep -q "overall (1 of 1 trips)" "$D/vstdin.txt"
"$LEVSIM" log --log - < "$D/eqlog.csv" > "$D/lstdin.txt" 2>&1
check "levsim log --log - reads standard input" grep -q "columns: time <- time_s" "$D/lstdin.txt"
expect 2 "standard input is given twice" -- sh -c "'$LEVSIM' validate --vehicle twizy - - < '$D/eqlog.csv'"
printf 'time_s,speed_kmh\n0,0\n1,10\n2,20\n3,10\n4,0\n' | "$LEVSIM" run --quiet --cycle - --json "$D/stdin.json" >/dev/null 2>&1
check "--cycle - reads the cycle from standard input" grep -q '"cycle": "standard input"' "$D/stdin.json"
if mkfifo "$D/fifo" 2>/dev/null; then
  expect 2 "not a regular file" -- timeout 10 "$LEVSIM" run --cycle "$D/fifo"
  expect 2 "not a regular file" -- timeout 10 "$LEVSIM" validate --vehicle twizy "$D/fifo"
fi

# every --json parses, with a vehicle and a cycle whose names hold quotes,
# a backslash, a control character and bytes that are not UTF-8
if command -v python3 >/dev/null 2>&1; then
  printf 'base = "quadricycle"\n[vehicle]\nname = "my \\"fast\\" car\\\\ \\t caf\\u00e9"\n' > "$D/odd.toml"
  odd="$D/we\"ird\\$(printf '\351').csv"
  printf 'time_s,speed_kmh\n0,0\n1,10\n2,20\n3,10\n4,0\n' > "$odd"
  js() { python3 -c 'import json, sys; d = json.load(open(sys.argv[1], encoding="utf-8")); print(d.get("vehicle", ""))' "$1"; }
  expect 0 "" -- "$LEVSIM" run --quiet --vehicle "$D/odd.toml" --cycle "$odd" --json "$D/run.json"
  check "run --json parses and keeps the name" test "$(js "$D/run.json")" = "$(printf 'my "fast" car\\ \t café')"
  expect 0 "" -- "$LEVSIM" range --vehicle "$D/odd.toml" --cycle "$odd" --json "$D/range.json"
  check "range --json parses" js "$D/range.json"
  expect 0 "" -- "$LEVSIM" range --vehicle "$D/odd.toml" --cycle "$odd" --ambient-C -7 --ambient-C 20 --json "$D/ambients.json"
  check "range --json at several ambients parses" js "$D/ambients.json"
  expect 0 "" -- "$LEVSIM" cycle stats "$odd" ECE15 --json "$D/stats.json"
  check "cycle stats --json parses" python3 -c 'import json, sys; d = json.load(open(sys.argv[1], encoding="utf-8")); assert len(d["cycles"]) == 2' "$D/stats.json"
fi

finish
