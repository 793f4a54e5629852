# Shared helpers of the command-line tests (sourced, not a test itself).
# usage in a test: . "$(dirname "$0")/lib.inc" "$@"
LEVSIM=$1
SRC=$2
TMP=$3/cli-$(basename "$0" .sh)
rm -rf "$TMP" && mkdir -p "$TMP"
passed=0
failed=0

# expect STATUS SUBSTRING -- command...: runs the command, checks its exit
# status and that stdout+stderr contain SUBSTRING.
expect() {
  want=$1; text=$2; shift 3
  "$@" >"$TMP/out" 2>&1
  got=$?
  if [ "$got" -ne "$want" ]; then
    echo "FAIL: $* -> exit $got, expected $want"; sed 's/^/  | /' "$TMP/out" | head -20
    failed=$((failed + 1)); return
  fi
  if [ -n "$text" ] && ! grep -qF -- "$text" "$TMP/out"; then
    echo "FAIL: $* -> output lacks '$text'"; sed 's/^/  | /' "$TMP/out" | head -20
    failed=$((failed + 1)); return
  fi
  passed=$((passed + 1))
}

# check DESCRIPTION test-expression...
check() {
  desc=$1; shift
  if "$@"; then passed=$((passed + 1)); else echo "FAIL: $desc"; failed=$((failed + 1)); fi
}

finish() {
  echo "$(basename "$0"): $passed passed, $failed failed"
  [ "$failed" -eq 0 ] && [ "$passed" -gt 0 ]
  exit $?
}
