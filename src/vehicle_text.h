/* Text helpers shared by the vehicle-file reader (vehicle_file.c,
 * vehicle_toml.c), its writer (vehicle_write.c) and the 2-D map CSV
 * (map_csv.c).  Internal. */
#ifndef LEVSIM_VEHICLE_TEXT_H
#define LEVSIM_VEHICLE_TEXT_H

#include "internal.h"

#include <stddef.h>

/* A growing text: what would not fit is counted, not written, so that
 * the length a caller needs comes back like snprintf's. */
typedef struct wbuf {
    char *buf;
    size_t size, len;
} wbuf;

void vt_put(wbuf *w, const char *fmt, ...) LEV_PRINTF(2, 3);

/* x with the fewest significant digits (15 to 17) that read back to it. */
void vt_num(wbuf *w, double x);
void vt_fmt_double(double x, char *out, size_t size);

/* The number s[0 .. len): 0 and *x set, 1 not a number, 2 NaN, 3
 * infinite. */
int vt_scan_number(const char *s, size_t len, double *x);

/* The 2-D map CSV reader of map_csv.h, which also gives the line of every
 * row and of the header (row_line, head_line may be NULL) so that range
 * errors can point at them. */
int vt_map_parse(const char *text, const char *file, lev_table2 *t,
                 int *row_line, int *head_line, lev_error *err);

#endif
