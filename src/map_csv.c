/* The 2-D map CSV layout (map_csv.h): its reader and its writer, shared by
 * vehicle files (gearbox.map_file, motor.eff_file) and the commands that
 * read or write a lev_table2. */
#include "internal.h"
#include "map_csv.h"
#include "csv.h"
#include "vehicle_text.h"

#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ */
/* 2-D map CSV                                                          */
/* ------------------------------------------------------------------ */

static int field_number(const csv_field *f, const char *file, int line,
                        int col, double *x, lev_error *err)
{
    char field[32];
    snprintf(field, sizeof field, "column %d", col);
    size_t len = (size_t)(f->e - f->b);
    if (len == 0)
        return lev_fail(err, LEV_E_PARSE, file, line, field, "empty field");
    int r = len < 80 ? csv_number(f, x) : 1;
    if (r == 1)
        return lev_fail(err, LEV_E_PARSE, file, line, field,
                        "expected a number, got '%.*s'",
                        len > 40 ? 40 : (int)len, f->b);
    if (r == 2)
        return lev_fail(err, LEV_E_INVALID, file, line, field,
                        "NaN is not allowed");
    if (r == 3)
        return lev_fail(err, LEV_E_INVALID, file, line, field,
                        "infinite or beyond the range of a double");
    return LEV_OK;
}

/* The fields of one record: the label or x, then at most LEV_TABLE2_MAX
 * values, and one more to tell a ragged row. */
#define MAP_FIELDS (LEV_TABLE2_MAX + 2)

int vt_map_parse(const char *text, const char *file, lev_table2 *t,
                 int *row_line, int *head_line, lev_error *err)
{
    if (!file)
        file = "";
    lev_table2 *m = calloc(1, sizeof *m);
    csv_field *f = malloc(MAP_FIELDS * sizeof *f);
    if (!m || !f) {
        free(m);
        free(f);
        return lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
    }
    csv_reader rd;
    csv_start(&rd, text, file);
    int header = 0, st = LEV_OK, nf = 0, line = 0;
    while (!st) {
        st = csv_next(&rd, f, MAP_FIELDS, &nf, err);
        if (st || nf == 0)
            break;
        line = rd.line;
        if (!header) {
            /* the label (anything), then the y axis */
            if (nf == 1) {
                /* name the likely cause, as the cycle reader does */
                const char *sep = csv_other_separator(&rd);
                st = lev_fail(err, LEV_E_PARSE, file, line, "",
                              "header row needs a label then the y axis: "
                              "label,y1,y2,...%s%s%s",
                              sep ? " (this looks like a " : "",
                              sep ? sep : "",
                              sep ? "-separated file: separate fields with "
                                    "',' and write decimals with '.')"
                                  : "");
                break;
            }
            for (int c = 1; c < nf && !st; c++) {
                if (m->ny == LEV_TABLE2_MAX) {
                    st = lev_fail(err, LEV_E_RANGE, file, line, "",
                                  "too many columns: at most %d y values",
                                  LEV_TABLE2_MAX);
                    break;
                }
                double y = 0.0;
                st = field_number(&f[c], file, line, c + 1, &y, err);
                if (!st && m->ny > 0 && !(y > m->y[m->ny - 1])) {
                    char fl[32];
                    snprintf(fl, sizeof fl, "column %d", c + 1);
                    st = lev_fail(err, LEV_E_INVALID, file, line, fl,
                                  "y axis must be strictly increasing: %.17g "
                                  "is not above %.17g",
                                  y, m->y[m->ny - 1]);
                }
                if (!st)
                    m->y[m->ny++] = y;
            }
            header = 1;
            if (head_line)
                *head_line = line;
            continue;
        }
        if (m->nx == LEV_TABLE2_MAX) {
            st = lev_fail(err, LEV_E_RANGE, file, line, "",
                          "too many rows: at most %d", LEV_TABLE2_MAX);
            break;
        }
        double rowv[LEV_TABLE2_MAX + 1];
        int got = 0;
        for (; got < nf && got <= m->ny; got++) {
            st = field_number(&f[got], file, line, got + 1, &rowv[got], err);
            if (st)
                break;
        }
        if (st)
            break;
        if (nf > m->ny + 1) {
            st = lev_fail(err, LEV_E_PARSE, file, line, "",
                          "ragged row: more than the %d values of the "
                          "header (x and %d z values)",
                          m->ny + 1, m->ny);
            break;
        }
        if (nf != m->ny + 1) {
            st = lev_fail(err, LEV_E_PARSE, file, line, "",
                          "ragged row: %d values, the header has %d (x and "
                          "%d z values)",
                          nf, m->ny + 1, m->ny);
            break;
        }
        if (m->nx > 0 && !(rowv[0] > m->x[m->nx - 1])) {
            st = lev_fail(err, LEV_E_INVALID, file, line, "column 1",
                          "x axis must be strictly increasing: %.17g is not "
                          "above %.17g",
                          rowv[0], m->x[m->nx - 1]);
            break;
        }
        if (row_line)
            row_line[m->nx] = line;
        m->x[m->nx] = rowv[0];
        for (int j = 0; j < m->ny; j++)
            m->z[m->nx * m->ny + j] = rowv[j + 1];
        m->nx++;
    }
    if (!st && !header)
        st = lev_fail(err, LEV_E_PARSE, file, 0, "",
                      "no header row: expected label,y1,y2,...");
    else if (!st && m->nx == 0)
        st = lev_fail(err, LEV_E_PARSE, file, line, "",
                      "no data rows after the header");
    if (!st)
        memcpy(t, m, sizeof *t);
    free(m);
    free(f);
    return st;
}

int lev_table2_parse_csv(const char *text, const char *file, lev_table2 *t,
                         lev_error *err)
{
    if (!text || !t)
        return lev_fail(err, LEV_E_INVALID, file, 0, "",
                        "lev_table2_parse_csv: no text or no table");
    return vt_map_parse(text, file, t, NULL, NULL, err);
}

size_t lev_table2_format_csv(const lev_table2 *t, const char *corner_label,
                             char *buf, size_t size)
{
    wbuf w = {buf, size, 0};
    if (buf && size)
        buf[0] = '\0';
    const char *label = corner_label ? corner_label : "x";
    if (strpbrk(label, ",\"\r\n") || label[0] == '#' || label[0] == ' ') {
        vt_put(&w, "\"");
        for (const char *p = label; *p; p++) {
            if (*p == '"')
                vt_put(&w, "\"\"");
            else
                vt_put(&w, "%c", *p);
        }
        vt_put(&w, "\"");
    } else {
        vt_put(&w, "%s", label);
    }
    for (int j = 0; j < t->ny; j++) {
        vt_put(&w, ",");
        vt_num(&w, t->y[j]);
    }
    vt_put(&w, "\n");
    for (int i = 0; i < t->nx; i++) {
        vt_num(&w, t->x[i]);
        for (int j = 0; j < t->ny; j++) {
            vt_put(&w, ",");
            vt_num(&w, t->z[i * t->ny + j]);
        }
        vt_put(&w, "\n");
    }
    return w.len;
}

