#!/bin/sh
# Rebuilds data/cycles/TWIZY_RSK_SYNTH.csv, the built-in cycle synthesised
# from the micro-trips of the 17 Renault Twizy trips of the RSK dataset
# (NaitMalek et al., IEEE Access 10 (2022) 126412; CC BY 4.0).
#
#   tools/make-twizy-cycle.sh LEVSIM DIR-WITH-THE-TWIZY-TRIPS
#
# Each trip is cleaned and filtered as the thesis did (Savitzky-Golay,
# window 7, order 3; gaps bridged), then `levsim cycle synth` builds the
# cycle with its defaults (target: the trips' median statistics and
# duration; thesis shape; seed 1).
set -eu
levsim=$1
dir=$2
here=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for f in "$dir"/T*.csv; do
  "$levsim" log --log "$f" --mapping "$here/data/logs/twizy.map" --thesis \
    --out "$tmp/$(basename "$f")" --quiet
done
"$levsim" cycle synth "$tmp"/T*.csv --out "$here/data/cycles/TWIZY_RSK_SYNTH.csv"
