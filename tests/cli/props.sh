# A seeded property test of the command line (tests/props/cli_props.py):
# random option vectors with outputs of every kind, checked against the
# output module's rules after every run.  Needs Python 3 (any, no modules).
. "$(dirname "$0")/lib.inc" "$@"

PY=
for p in /usr/bin/python3 python3; do
  command -v "$p" >/dev/null 2>&1 && { PY=$p; break; }
done
if [ -z "$PY" ]; then
  echo "props.sh: no Python 3: skipped"
  check "skipped without Python 3" true
  finish
fi
for seed in 1 2; do
  if "$PY" "$SRC/tests/props/cli_props.py" "$LEVSIM" "$SRC" "$TMP" 250 $seed > "$TMP/props-$seed.log" 2>&1; then
    check "$(tail -n 1 "$TMP/props-$seed.log") (seed $seed)" true
  else
    cat "$TMP/props-$seed.log"
    check "the command line keeps the output rules (seed $seed)" false
  fi
done
finish
