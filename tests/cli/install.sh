# levsim as a library others build on: `cmake --install` into a fresh
# prefix, then a program built against it with pkg-config and with
# find_package(levsim), linked shared and static, runs a cycle and gives
# what the command gives.  The shared library is liblevsim.so.0 and exports
# the public API only.  Skipped under the sanitizers (an instrumented
# library needs their runtime to link).
. "$(dirname "$0")/lib.inc" "$@"

BUILD=$(dirname "$3")
if [ -n "${ASAN_OPTIONS:-}${UBSAN_OPTIONS:-}" ]; then
  echo "install.sh: under the sanitizers: skipped"
  check "skipped under the sanitizers" true
  finish
fi
P=$TMP/prefix
expect 0 "" -- cmake --install "$BUILD" --prefix "$P"
for f in include/levsim/levsim.h include/levsim/version.h include/levsim/validate.h \
         bin/levsim share/man/man1/levsim.1 lib/cmake/levsim/levsimConfig.cmake; do
  check "installs $f" test -e "$P/$f"
done
LIB=$(ls -d "$P"/lib*/ | head -n 1); LIB=${LIB%/}
check "installs liblevsim.a" test -e "$LIB/liblevsim.a"
check "installs liblevsim.so.0 (a symlink to the versioned file)" test -L "$LIB/liblevsim.so.0"
check "installs levsim.pc" test -e "$LIB/pkgconfig/levsim.pc"
if command -v readelf >/dev/null 2>&1; then
  check "the SONAME is liblevsim.so.0" sh -c "readelf -d '$LIB/liblevsim.so' | grep -q 'SONAME.*liblevsim.so.0'"
fi
if command -v nm >/dev/null 2>&1; then
  nm -D --defined-only "$LIB/liblevsim.so" | awk '{ print $3 }' > "$TMP/exported"
  check "every exported symbol is lev_* ($(grep -vc '^lev_' "$TMP/exported") others)" \
    test "$(grep -vc '^lev_' "$TMP/exported")" -eq 0
  for internal in lev_fail lev_read_file lev_build_motor_eff_map lev_pmsm_loss_W lev_sort_median; do
    check "the internal $internal is not exported" sh -c "! grep -qx '$internal' '$TMP/exported'"
  done
  check "the public lev_run, lev_version, lev_validate are" \
    sh -c "grep -qx lev_run '$TMP/exported' && grep -qx lev_version '$TMP/exported' && grep -qx lev_validate '$TMP/exported'"
fi
check "the man page is troff with every command" sh -c "grep -q '^.TH LEVSIM 1' '$P/share/man/man1/levsim.1' && grep -q '^.SS validate' '$P/share/man/man1/levsim.1'"

# a program of a user's
cat > "$TMP/user.c" <<'EOF'
#include <levsim/levsim.h>
#include <stdio.h>
#include <string.h>
int main(void)
{
    static lev_vehicle v;
    static lev_model m;
    lev_cycle c;
    lev_summary s;
    lev_error e;
    lev_vehicle_default(&v);
    if (lev_model_init(&m, &v, &e) || lev_cycle_builtin("ECE15", 1.0, &c, &e) ||
        lev_run(&m, &c, NULL, NULL, &s, &e)) {
        fprintf(stderr, "%s\n", e.message);
        return 1;
    }
    printf("%s %s %.6f\n", lev_version(), LEVSIM_VERSION, s.distance_m / 1000.0);
    lev_cycle_free(&c);
    return strcmp(lev_version(), LEVSIM_VERSION) != 0;
}
EOF
km=$("$LEVSIM" run --json "$TMP/run.json" >/dev/null && python3 -c 'import json,sys; print("%.6f" % json.load(open(sys.argv[1]))["distance_km"])' "$TMP/run.json" 2>/dev/null || echo 1.014583)
if command -v pkg-config >/dev/null 2>&1; then
  export PKG_CONFIG_PATH="$LIB/pkgconfig"
  # shellcheck disable=SC2046
  expect 0 "" -- cc -o "$TMP/user-pc" "$TMP/user.c" $(pkg-config --cflags --libs levsim)
  expect 0 "" -- env LD_LIBRARY_PATH="$LIB" "$TMP/user-pc"
  check "the program built with pkg-config runs ECE-15 as levsim does ($km km)" grep -q " $km\$" "$TMP/out"
  check "it runs with the installed shared library" \
    sh -c "LD_LIBRARY_PATH='$LIB' ldd '$TMP/user-pc' | grep -q '$LIB/liblevsim.so.0'"
  # shellcheck disable=SC2046
  expect 0 "" -- cc -static-libgcc -o "$TMP/user-static" "$TMP/user.c" -I"$P/include" "$LIB/liblevsim.a" -lm
  expect 0 "" -- "$TMP/user-static"
  check "and linked static" grep -q " $km\$" "$TMP/out"
fi
mkdir -p "$TMP/cm"
cat > "$TMP/cm/CMakeLists.txt" <<'EOF'
cmake_minimum_required(VERSION 3.18)
project(user C)
find_package(levsim 0.1 REQUIRED)
add_executable(user-shared user.c)
target_link_libraries(user-shared PRIVATE levsim::levsim)
add_executable(user-static user.c)
target_link_libraries(user-static PRIVATE levsim::levsim_static)
EOF
cp "$TMP/user.c" "$TMP/cm/"
expect 0 "" -- cmake -S "$TMP/cm" -B "$TMP/cm/build" -DCMAKE_PREFIX_PATH="$P"
expect 0 "" -- cmake --build "$TMP/cm/build"
expect 0 "" -- "$TMP/cm/build/user-shared"
check "find_package(levsim): levsim::levsim runs ECE-15 as levsim does" grep -q " $km\$" "$TMP/out"
expect 0 "" -- "$TMP/cm/build/user-static"
check "find_package(levsim): levsim::levsim_static too" grep -q " $km\$" "$TMP/out"
# the examples (examples/), built against the install both ways and run
ref=$("$LEVSIM" run --vehicle twizy --cycle WLTC_CLASS1 --json "$TMP/wltc.json" >/dev/null &&
      python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print("%.3f km, %.1f Wh/km" % (d["distance_km"], d["battery_Wh_per_km"]))' "$TMP/wltc.json" 2>/dev/null)
if command -v pkg-config >/dev/null 2>&1; then
  for ex in run_cycle realtime sweep; do
    # shellcheck disable=SC2046
    expect 0 "" -- cc -Wall -Werror -o "$TMP/ex-$ex" "$SRC/examples/$ex.c" $(pkg-config --cflags --libs levsim) -lm
  done
  expect 0 "twizy on WLTC_CLASS1: $ref" -- env LD_LIBRARY_PATH="$LIB" "$TMP/ex-run_cycle" twizy WLTC_CLASS1
  expect 1 "unknown" -- env LD_LIBRARY_PATH="$LIB" "$TMP/ex-run_cycle" no-such-car
  expect 0 "lev_run on the same profile" -- env LD_LIBRARY_PATH="$LIB" "$TMP/ex-realtime" </dev/null
  check "realtime: stepping and lev_run give the same SOC" grep -q "(the same)" "$TMP/out"
  printf '0\n10\n20\n30\n30\n30\n20\n0\n' > "$TMP/speeds.txt"
  expect 0 "8 steps" -- sh -c "LD_LIBRARY_PATH='$LIB' '$TMP/ex-realtime' twizy < '$TMP/speeds.txt'"
  check "realtime on stdin: the same SOC" grep -q "(the same)" "$TMP/out"
  expect 0 "49 combinations x 2 trips" -- env LD_LIBRARY_PATH="$LIB" "$TMP/ex-sweep" \
    "$SRC/data/logs/twizy.map" "$SRC/data/logs/twizy_T3_05_25_2021_1.csv" \
    "$SRC/data/logs/twizy_T1_06_30_2021_1_rows1-900.csv"
  # the same grid through levsim sweep names the same best cell
  best=$(sed -n 's/^best: \(vehicle.rolling_coef=[^ ]*\) \(aux.power_W=[^,]*\),.*/\1 \2/p' "$TMP/out")
  "$LEVSIM" sweep --vehicle twizy --mapping "$SRC/data/logs/twizy.map" \
    --param vehicle.rolling_coef=0.004:0.016:7 --param aux.power_W=0:600:7 \
    "$SRC/data/logs/twizy_T3_05_25_2021_1.csv" "$SRC/data/logs/twizy_T1_06_30_2021_1_rows1-900.csv" > "$TMP/sweep.txt" 2>&1
  k=$(echo "$best" | sed 's/vehicle.rolling_coef=\([^ ]*\) aux.power_W=\(.*\)/\1/'); a=$(echo "$best" | sed 's/.*aux.power_W=//')
  check "sweep example's best cell ($best) is levsim sweep's" grep -q -- "--set vehicle.rolling_coef=$k --set aux.power_W=$a" "$TMP/sweep.txt"
fi
expect 0 "" -- cmake -S "$SRC/examples" -B "$TMP/exbuild" -DCMAKE_PREFIX_PATH="$P"
expect 0 "" -- cmake --build "$TMP/exbuild"
expect 0 "twizy on WLTC_CLASS1: $ref" -- env LD_LIBRARY_PATH="$LIB" "$TMP/exbuild/run_cycle" twizy WLTC_CLASS1
expect 0 "(the same)" -- env LD_LIBRARY_PATH="$LIB" "$TMP/exbuild/realtime" </dev/null
finish
