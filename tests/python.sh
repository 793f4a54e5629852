# The Python package (python/): its pytest suite against the library and
# the command line of this build, then an offline install with pip into a
# fresh folder and a run from there.  Skipped (exit 77) without a Python 3
# that has cffi, numpy and pytest (Debian: python3-cffi python3-numpy
# python3-pytest), and under the sanitizers (an instrumented library cannot
# be loaded into an uninstrumented interpreter).
# usage: sh tests/python.sh LEVSIM_CLI LIBLEVSIM_SO SOURCE_DIR BUILD_DIR
set -u
CLI=$1 LIB=$2 SRC=$3 BUILD=$4
if [ -n "${ASAN_OPTIONS:-}${UBSAN_OPTIONS:-}" ]; then
  echo "python.sh: under the sanitizers: skipped"
  exit 77
fi
PY=
for p in ${LEVSIM_PYTHON:-} /usr/bin/python3 python3; do
  if command -v "$p" >/dev/null 2>&1 && "$p" -c 'import cffi, numpy, pytest' 2>/dev/null; then
    PY=$p
    break
  fi
done
if [ -z "$PY" ]; then
  echo "python.sh: no Python 3 with cffi, numpy and pytest: skipped"
  exit 77
fi
export LEVSIM_LIBRARY="$LIB" LEVSIM_CLI="$CLI"
cd "$SRC/python" || exit 1
"$PY" -m pytest -q -p no:cacheprovider tests || exit 1

# installed offline, the library copied into the package
T=$BUILD/python-install
rm -rf "$T" && mkdir -p "$T"
if "$PY" -m pip --version >/dev/null 2>&1; then
  cp -r "$SRC/python" "$T/src"
  if ! env LEVSIM_LIBRARY="$LIB" "$PY" -m pip install -q --no-index --no-build-isolation \
         --no-deps --target "$T/site" "$T/src" > "$T/pip.log" 2>&1; then
    cat "$T/pip.log"
    echo "python.sh: pip install of python/ failed"
    exit 1
  fi
  (cd "$T" && env -u LEVSIM_LIBRARY PYTHONPATH="$T/site" "$PY" -c '
import levsim, sys
assert levsim.LIBRARY_PATH.startswith(sys.argv[1]), levsim.LIBRARY_PATH
r = levsim.run("twizy", "ECE15")
print("installed package:", levsim.LIBRARY_PATH, r.summary["battery_Wh_per_km"])
' "$T/site") || { echo "python.sh: the installed package does not run"; exit 1; }
else
  echo "python.sh: no pip: the install check is skipped"
fi
echo "python.sh: passed"
