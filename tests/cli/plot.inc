# Shared checks of the figure tests (plot.sh, plot_logs.sh; sourced after
# lib.inc, not a test itself).

# png_size FILE: "WIDTHxHEIGHT" from the IHDR chunk; png_sig FILE: the
# eight signature bytes in hex.
png_size() {
  od -An -tu1 -j16 -N8 "$1" | awk '{ printf "%dx%d", $1*16777216 + $2*65536 + $3*256 + $4, $5*16777216 + $6*65536 + $7*256 + $8 }'
}
png_sig() { od -An -tx1 -N8 "$1" | tr -d ' \n'; }
png_ok() { # FILE SIZE
  [ -s "$1" ] && [ "$(png_sig "$1")" = "89504e470d0a1a0a" ] && [ "$(png_size "$1")" = "$2" ] &&
    [ "$(od -An -c -j12 -N4 "$1" | tr -d ' \n')" = "IHDR" ]
}

# same SERIES DATA REF YCOL YSCALE XCOL XSCALE [ONLY]: the rows of SERIES in
# the figure's data file equal, in order and number, column YCOL (times
# YSCALE) and XCOL (times XSCALE; "-" for none) of the CSV REF, restricted
# to the rows whose column ONLY is 1.  Both are printed with 10 significant
# digits, so 1e-8 relative is rounding.
same() {
  awk -F, -v s="$1" -v yc="$4" -v ys="$5" -v xc="$6" -v xs="$7" -v only="${8:-}" '
    function near(a, b,   d, m) {
      d = a - b; if (d < 0) d = -d
      m = a < 0 ? -a : a; if (b < 0 && -b > m) m = -b; if (b > m) m = b
      return d <= 1e-8 * m + 1e-9
    }
    NR == FNR { if ($1 == s) { dx[++nd] = $2; dy[nd] = $3 } next }
    FNR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
    {
      if (only != "" && $col[only] != 1) next
      k++
      if (k > nd) { print "  more simulated rows than drawn (" nd + 0 ")"; bad = 1; exit }
      if (!near(dy[k], $col[yc] * ys)) { print "  row " k ": drawn " dy[k] ", simulated " $col[yc] * ys; bad = 1; exit }
      if (xc != "-" && !near(dx[k], $col[xc] * xs)) { print "  row " k ": x drawn " dx[k] ", simulated " $col[xc] * xs; bad = 1; exit }
    }
    END { if (!bad && k != nd) { print "  " nd " rows drawn, " k " simulated"; bad = 1 }; exit bad }
  ' "$2" "$3"
}
