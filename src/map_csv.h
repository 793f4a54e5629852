/* The 2-D map CSV layout shared by vehicle files (gearbox.map_file,
 * motor.eff_file) and whoever else needs to read or write a lev_table2:
 *
 *     label,y1,y2,...,yn          first row: a free label, then the y axis
 *     x1,z11,z12,...,z1n          one row per x node: x, then z(x, y_j)
 *     x2,z21,...
 *
 * Blank lines and lines starting with '#' are skipped; a UTF-8 BOM and CRLF
 * line ends are accepted; the label may be double-quoted ("" for a quote).
 * Both axes must be strictly increasing; every row has as many values as the
 * header; at most LEV_TABLE2_MAX of each.  The code is in map_csv.c. */
#ifndef LEVSIM_MAP_CSV_H
#define LEVSIM_MAP_CSV_H

#include "levsim/levsim.h"

/* Parses `text` into *t.  `file` names the source in messages, which carry
 * the line and column.  Returns LEV_OK; LEV_E_PARSE (not a number, ragged
 * row, no data), LEV_E_INVALID (NaN, infinite, axis not increasing) or
 * LEV_E_RANGE (too many rows or columns).  *t is only written on success. */
int lev_table2_parse_csv(const char *text, const char *file, lev_table2 *t,
                         lev_error *err);

/* Writes *t in the layout above into buf (at most size bytes, always
 * NUL-terminated when size > 0; buf may be NULL when size is 0).  Values are
 * printed with the fewest digits that read back to the same double.
 * corner_label (NULL: "x") is the first field of the header row.  Returns
 * the length needed, like snprintf. */
size_t lev_table2_format_csv(const lev_table2 *t, const char *corner_label,
                             char *buf, size_t size);

#endif
