/* Drive cycles: the CSV reader, linear resampling to the simulation step and
 * the built-in cycles (CSV text embedded by cmake/cycles.cmake, read with the
 * same parser as user files).  Load-time code: clarity over speed. */
#include "internal.h"
#include "csv.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ */
/* Built-in table (generated source, see cmake/cycles.cmake)            */
/* ------------------------------------------------------------------ */

/* Must match the declaration written by cmake/cycles.cmake. */
struct lev_builtin_cycle {
    const char *name;
    const char *description;
    const char *const *aliases; /* NULL-terminated */
    const char *text;           /* NUL-terminated CSV text */
    size_t text_len;
};

const struct lev_builtin_cycle *lev_builtin_cycle_table(size_t *count);
const char *const *lev_builtin_cycle_name_list(void);

/* ------------------------------------------------------------------ */
/* Limits                                                               */
/* ------------------------------------------------------------------ */

#define CYCLE_DT_MAX_S 10.0
#define CYCLE_SPEED_MAX_KMH (LEV_CYCLE_SPEED_MAX_MPS * 3.6)
/* Resampled length guard.  Was 1e8: a two-row file ("0,0" and "99999999,0")
 * then made the reader allocate and fill 1.6 GB, and `levsim run` ask for
 * 1e8 steps of ~400 bytes (found by fuzzing, fuzz/crashes/cycle_csv/
 * huge-resample-*).  1e7 samples is 116 days at 1 s, 11 days at 0.1 s. */
#define CYCLE_SAMPLES_MAX 10000000.0
#define CYCLE_DS_MIN_M 1e-3           /* below: step too short for a grade */
#define CYCLE_NODE_EPS 1e-9           /* relative snap to a data node      */
#define CYCLE_MAX_COLS 3              /* time, speed, one grade source     */
/* The steepest grade lev_step_advance takes (it refuses |grade| >= 0.8 rad
 * with LEV_E_INVALID).  The reader used to accept up to pi/2, so a cycle it
 * had read was then refused by `levsim run` at "sample N" without a line
 * (found with the bad-input catalogue, tests/catalogue/; the cycle fuzz
 * target now checks that the default vehicle runs every cycle read). */
#define CYCLE_GRADE_MAX_RAD 0.8

static const char accepted_columns[] =
    "accepted columns: time_s (or t_s), exactly one of speed_kmh and "
    "speed_mps, and optionally one of grade_pct, grade_rad, elevation_m";

/* ------------------------------------------------------------------ */
/* Allocation                                                           */
/* ------------------------------------------------------------------ */

static int check_dt(double dt_s, const char *file, lev_error *err)
{
    if (!isfinite(dt_s) || dt_s <= 0.0 || dt_s > CYCLE_DT_MAX_S)
        return lev_fail(err, LEV_E_INVALID, file, 0, "dt_s",
                        "time step %g s is not valid: it must be a finite "
                        "number > 0 and <= %g s",
                        dt_s, CYCLE_DT_MAX_S);
    return LEV_OK;
}

int lev_cycle_alloc(lev_cycle *c, size_t n, double dt_s, lev_error *err)
{
    if (!c)
        return lev_fail(err, LEV_E_INVALID, "", 0, "", "no cycle given");
    memset(c, 0, sizeof *c);
    int rc = check_dt(dt_s, "", err);
    if (rc)
        return rc;
    if (n == 0)
        return lev_fail(err, LEV_E_INVALID, "", 0, "n",
                        "a cycle needs at least one sample");
    c->speed_mps = calloc(n, sizeof *c->speed_mps);
    if (!c->speed_mps)
        return lev_fail(err, LEV_E_NOMEM, "", 0, "",
                        "out of memory for a cycle of %zu samples", n);
    c->n = n;
    c->dt_s = dt_s;
    return LEV_OK;
}

void lev_cycle_free(lev_cycle *c)
{
    if (!c)
        return;
    free(c->speed_mps);
    free(c->grade_rad);
    free(c->ambient_C);
    free(c->aux_W);
    memset(c, 0, sizeof *c);
}

double lev_cycle_distance_m(const lev_cycle *c)
{
    if (!c || !c->speed_mps)
        return 0.0;
    double sum = 0.0;
    for (size_t i = 1; i < c->n; i++) /* interval i ends at sample i */
        sum += c->speed_mps[i];
    return sum * c->dt_s;
}

/* ------------------------------------------------------------------ */
/* Small text helpers                                                   */
/* ------------------------------------------------------------------ */

/* Copies [b, e) into dst (size bytes), truncating. */
static void copy_span(char *dst, size_t size, const char *b, const char *e)
{
    size_t n = (size_t)(e - b);
    if (n >= size)
        n = size - 1;
    memcpy(dst, b, n);
    dst[n] = '\0';
}

/* Case-insensitive name comparison that treats '-', '_' and ' ' alike. */
static int name_char(unsigned char ch)
{
    if (ch == '-' || ch == ' ')
        return '_';
    return tolower(ch);
}

static int names_equal(const char *a, const char *b)
{
    for (;; a++, b++) {
        int ca = name_char((unsigned char)*a), cb = name_char((unsigned char)*b);
        if (ca != cb)
            return 0;
        if (ca == '\0')
            return 1;
    }
}

static int span_equal_ci(const char *b, const char *e, const char *word)
{
    size_t n = (size_t)(e - b);
    if (strlen(word) != n)
        return 0;
    for (size_t i = 0; i < n; i++)
        if (tolower((unsigned char)b[i]) != (unsigned char)word[i])
            return 0;
    return 1;
}

/* Cycle name from a file path: the base name without its extension. */
static void stem_of(const char *path, char *dst, size_t size)
{
    if (!path || !*path) {
        snprintf(dst, size, "cycle");
        return;
    }
    const char *b = path;
    for (const char *p = path; *p; p++)
        if (*p == '/' || *p == '\\')
            b = p + 1;
    const char *e = b + strlen(b);
    const char *dot = strrchr(b, '.');
    if (dot && dot > b)
        e = dot;
    if (e == b) {
        snprintf(dst, size, "cycle");
        return;
    }
    copy_span(dst, size, b, e);
}

/* ------------------------------------------------------------------ */
/* CSV reader                                                           */
/* ------------------------------------------------------------------ */

enum col_role {
    COL_TIME,
    COL_SPEED_KMH,
    COL_SPEED_MPS,
    COL_GRADE_PCT,
    COL_GRADE_RAD,
    COL_ELEVATION_M
};

static const struct {
    const char *name;
    int role;
} known_columns[] = {
    {"time_s", COL_TIME},           {"t_s", COL_TIME},
    {"speed_kmh", COL_SPEED_KMH},   {"speed_mps", COL_SPEED_MPS},
    {"grade_pct", COL_GRADE_PCT},   {"grade_rad", COL_GRADE_RAD},
    {"elevation_m", COL_ELEVATION_M},
};

typedef struct csv_header {
    int ncols;
    int role[CYCLE_MAX_COLS];
    char name[CYCLE_MAX_COLS][32];
    int time_col, speed_col, grade_col; /* column index, -1 when absent */
    int speed_role, grade_role;
} csv_header;

/* One sample as read (time not yet shifted), with its file line. */
typedef struct raw_sample {
    double t, v, g; /* s, m/s, grade_rad (elevation_m before conversion) */
    int line;
} raw_sample;

/* Explains a record that has no comma where one is expected. */
static int separator_error(lev_error *err, const csv_reader *r, int line,
                           const char *field)
{
    const char *sep = csv_other_separator(r);
    if (sep && sep[0] == 's')
        return lev_fail(err, LEV_E_PARSE, r->file, line, field,
                        "expected ',' between fields; this looks like a "
                        "semicolon-separated file (separate fields with ',' "
                        "and write decimals with '.')");
    if (sep)
        return lev_fail(err, LEV_E_PARSE, r->file, line, field,
                        "expected ',' between fields; this looks like a "
                        "tab-separated file (separate fields with ',')");
    return LEV_OK;
}

/* f holds the header's first nf (at most CYCLE_MAX_COLS + 1) fields: a
 * fourth column is always an unknown name or a repeat. */
static int parse_header(const csv_reader *r, const csv_field *f, int nf,
                        csv_header *h, lev_error *err)
{
    const char *file = r->file;
    memset(h, 0, sizeof *h);
    h->time_col = h->speed_col = h->grade_col = -1;

    if (nf == 1) {
        int rc = separator_error(err, r, r->line, "");
        if (rc)
            return rc;
    }

    int col = 0;
    for (; col < nf && col <= CYCLE_MAX_COLS; col++) {
        const char *fb = f[col].b, *fe = f[col].e;
        char name[64];
        csv_text(&f[col], name, sizeof name);
        if (fb == fe)
            return lev_fail(err, LEV_E_PARSE, file, r->line, "",
                            "header column %d has no name; %s", col + 1,
                            accepted_columns);

        int role = -1;
        for (size_t k = 0; k < sizeof known_columns / sizeof known_columns[0];
             k++)
            if (span_equal_ci(fb, fe, known_columns[k].name))
                role = known_columns[k].role;
        if (role < 0)
            return lev_fail(err, LEV_E_PARSE, file, r->line, name,
                            "unknown column '%s'; %s", name, accepted_columns);

        int *slot = NULL;
        const char *what = "";
        switch (role) {
        case COL_TIME: slot = &h->time_col; what = "time"; break;
        case COL_SPEED_KMH:
        case COL_SPEED_MPS: slot = &h->speed_col; what = "speed"; break;
        default: slot = &h->grade_col; what = "grade"; break;
        }
        if (*slot >= 0)
            return lev_fail(err, LEV_E_PARSE, file, r->line, name,
                            "column '%s' repeats the %s already given by "
                            "column '%s'; give only one %s column",
                            name, what, h->name[*slot], what);
        if (col >= CYCLE_MAX_COLS) /* unreachable: a repeat is caught above */
            return lev_fail(err, LEV_E_PARSE, file, r->line, name,
                            "too many columns; %s", accepted_columns);
        *slot = col;
        h->role[col] = role;
        csv_text(&f[col], h->name[col], sizeof h->name[col]);
    }
    h->ncols = col;

    if (h->time_col < 0)
        return lev_fail(err, LEV_E_PARSE, file, r->line, "time_s",
                        "no time column; %s", accepted_columns);
    if (h->speed_col < 0)
        return lev_fail(err, LEV_E_PARSE, file, r->line, "speed_kmh",
                        "no speed column (speed_kmh or speed_mps); %s",
                        accepted_columns);
    h->speed_role = h->role[h->speed_col];
    h->grade_role = h->grade_col >= 0 ? h->role[h->grade_col] : -1;
    return LEV_OK;
}

/* Parses one numeric field. */
static int parse_number(const csv_field *fd, double *out, const csv_reader *r,
                        const char *col, lev_error *err)
{
    char buf[128];
    int line = r->line;
    if (fd->b == fd->e)
        return lev_fail(err, LEV_E_PARSE, r->file, line, col,
                        "empty field: a number is expected");
    if ((size_t)(fd->e - fd->b) >= sizeof buf)
        return lev_fail(err, LEV_E_PARSE, r->file, line, col,
                        "field too long for a number");
    csv_text(fd, buf, sizeof buf);
    double x = 0.0;
    int bad = csv_number(fd, &x);
    if (bad == 1) {
        if (strchr(buf, ';')) {
            int rc = separator_error(err, r, line, col);
            if (rc)
                return rc;
        }
        return lev_fail(err, LEV_E_PARSE, r->file, line, col,
                        "'%s' is not a number", buf);
    }
    if (bad)
        return lev_fail(err, LEV_E_INVALID, r->file, line, col,
                        "'%s' is not a finite number", buf);
    *out = x;
    return LEV_OK;
}

/* One row into *out; prev: the row before (NULL for the first). */
static int parse_row(const csv_reader *r, const csv_field *f, int nf,
                     const csv_header *h, const raw_sample *prev,
                     raw_sample *out, lev_error *err)
{
    const char *file = r->file;
    if (nf != h->ncols) {
        int rc = separator_error(err, r, r->line, "");
        if (rc)
            return rc;
        if (nf > h->ncols)
            return lev_fail(err, LEV_E_PARSE, file, r->line, "",
                            "row has %d fields but the header has %d (a "
                            "decimal comma, as in 12,5, also gives this: "
                            "write decimals with '.')",
                            nf, h->ncols);
        return lev_fail(err, LEV_E_PARSE, file, r->line, "",
                        "row has %d fields but the header has %d", nf,
                        h->ncols);
    }

    double val[CYCLE_MAX_COLS] = {0};
    for (int c = 0; c < h->ncols; c++) {
        int rc = parse_number(&f[c], &val[c], r, h->name[c], err);
        if (rc)
            return rc;
    }

    double t = val[h->time_col];
    double v = val[h->speed_col];
    const char *tname = h->name[h->time_col];
    const char *vname = h->name[h->speed_col];
    if (prev && !(t > prev->t))
        return lev_fail(err, LEV_E_INVALID, file, r->line, tname,
                        "time %g s is not after %g s of line %d: time must "
                        "increase strictly",
                        t, prev->t, prev->line);
    double v_kmh = h->speed_role == COL_SPEED_KMH ? v : v * 3.6;
    if (v < 0.0)
        return lev_fail(err, LEV_E_INVALID, file, r->line, vname,
                        "negative speed %g", v);
    if (v_kmh > CYCLE_SPEED_MAX_KMH)
        return lev_fail(err, LEV_E_INVALID, file, r->line, vname,
                        "speed %g is above the %g km/h limit", v,
                        CYCLE_SPEED_MAX_KMH);

    double g = 0.0;
    if (h->grade_col >= 0) {
        double x = val[h->grade_col];
        const char *gname = h->name[h->grade_col];
        switch (h->grade_role) {
        case COL_GRADE_PCT:
            g = atan(x / 100.0);
            if (!(fabs(g) < CYCLE_GRADE_MAX_RAD))
                return lev_fail(err, LEV_E_INVALID, file, r->line, gname,
                                "grade %g %% is steeper than the model "
                                "takes: at most %.4g %% (%g rad) either way",
                                x, 100.0 * tan(CYCLE_GRADE_MAX_RAD),
                                CYCLE_GRADE_MAX_RAD);
            break;
        case COL_GRADE_RAD:
            if (fabs(x) >= 2.0 * atan(1.0))
                return lev_fail(err, LEV_E_INVALID, file, r->line, gname,
                                "grade %g rad is not between -pi/2 and pi/2 "
                                "(the model takes at most %g rad either way)",
                                x, CYCLE_GRADE_MAX_RAD);
            if (!(fabs(x) < CYCLE_GRADE_MAX_RAD))
                return lev_fail(err, LEV_E_INVALID, file, r->line, gname,
                                "grade %g rad is steeper than the model "
                                "takes: at most %g rad (%.4g %%) either way",
                                x, CYCLE_GRADE_MAX_RAD,
                                100.0 * tan(CYCLE_GRADE_MAX_RAD));
            g = x;
            break;
        default: g = x; break; /* elevation_m, converted later */
        }
    }

    out->t = t;
    out->v = h->speed_role == COL_SPEED_KMH ? v / 3.6 : v;
    out->g = g;
    out->line = r->line;
    return LEV_OK;
}

/* ------------------------------------------------------------------ */
/* The reader: rows (or given samples) in, samples at t = k dt out      */
/* ------------------------------------------------------------------ */

/* One reader serves every cycle levsim reads: a file read in blocks as it
 * is run (lev_cycle_reader_open: memory does not grow with its length), a
 * text in memory, or arrays of samples; lev_cycle_load,
 * lev_cycle_parse_csv, lev_cycle_from_samples and the built-in cycles
 * collect what it gives into a lev_cycle.
 *
 * The samples as read are shifted to start at 0 and, for an elevation
 * column, turned into grades: the grade of sample i is the slope of the
 * step that ends there, alpha_i = atan(dz / ds) with dz = z_i - z_(i-1) and
 * ds = (v_(i-1) + v_i) / 2 * (t_i - t_(i-1)) from the speed trace.  A step
 * shorter than 1 mm keeps the previous grade (its dz is ignored); samples
 * before the first moving step take that step's grade, so a vehicle
 * standing at the start already sees the hill ahead (they are held until
 * it comes); a trace that never moves has grade 0.  Then they are
 * resampled linearly onto t = k dt, up to the last sample's time. */

#define CYCLE_BLOCK 65536                /* bytes read at a time          */
#define CYCLE_LINE_MAX ((size_t)1 << 24) /* a longer line is refused      */
#define CYCLE_STREAM_SAMPLES_MAX 1e10    /* a cycle read as it is run     */

enum { SRC_MEM, SRC_FILE, SRC_ARRAYS };

struct lev_cycle_reader {
    int src;
    /* text: the whole of it (memory), or a block of whole lines (file) */
    FILE *f;
    int own_file;
    char *buf;
    size_t cap, len, cut;
    char saved;
    int eof, header_done;
    csv_reader rd;
    csv_header h;
    int header_line, last_line;
    /* arrays */
    size_t a_n, a_i;
    const double *a_t, *a_v, *a_g;
    char file[256];
    char name[64];
    double dt, max_samples;
    int with_grade, elevation;
    char grade_name[32], time_name[32];
    /* the samples read so far */
    size_t n_read;
    raw_sample prev;     /* the last one, as read                         */
    double t0, t_prev;   /* the first time; the last one, shifted         */
    double z_prev, g_prev;
    int moved;           /* an elevation cycle's first moving step seen   */
    /* samples whose grade is known, waiting for the resampler */
    raw_sample *q;
    size_t q_head, q_n, q_cap;
    /* the resampler: the segment (a, b) and the next output index */
    raw_sample a, b;
    int have_a, have_b, at_end;
    size_t k, n_out;
};

static int q_push(lev_cycle_reader *r, raw_sample s, lev_error *err)
{
    if (r->q_n == 0)
        r->q_head = 0;
    if (r->q_head + r->q_n == r->q_cap) {
        size_t cap = r->q_cap ? r->q_cap * 2 : 16;
        raw_sample *q = realloc(r->q, cap * sizeof *q);
        if (!q)
            return lev_fail(err, LEV_E_NOMEM, r->file, s.line, "",
                            "out of memory");
        r->q = q;
        r->q_cap = cap;
    }
    r->q[r->q_head + r->q_n++] = s;
    return LEV_OK;
}

/* A sample as read (s.t unshifted): the checks that need the samples
 * before it, the shift, the grade; then to the resampler's queue. */
static int take_sample(lev_cycle_reader *r, raw_sample s, lev_error *err)
{
    if (r->n_read == 0) {
        r->t0 = s.t;
    } else {
        double t = s.t - r->t0;
        if (!isfinite(t)) /* was reported as "a inf s cycle" */
            return lev_fail(err, LEV_E_INVALID, r->file, 0, r->time_name,
                            "the times run from %g s to %g s: a span beyond "
                            "the range of a double",
                            r->t0, s.t);
        if (t / r->dt > r->max_samples)
            return lev_fail(err, LEV_E_INVALID, r->file, 0, "dt_s",
                            "a %g s cycle at a %g s step needs more than %.0f "
                            "samples",
                            t, r->dt, r->max_samples);
        /* The shift rounds: two times the file gives apart can become
         * equal (rows at -9e7, 1e-9 and 2e-9 s), and the resampler would
         * then divide 0 by 0 and put a NaN speed into the cycle (found in
         * review while writing the fuzz target, which now checks every
         * speed: fuzz/crashes/cycle_csv/shift-equal-times-nan.csv). */
        if (!(t > r->t_prev))
            return lev_fail(err, LEV_E_INVALID, r->file, s.line, r->time_name,
                            "time is too close to that of line %d to be told "
                            "apart once the cycle is shifted to start at 0 "
                            "(the first time is %g s)",
                            r->prev.line, r->t0);
    }
    raw_sample sh = s;
    sh.t = s.t - r->t0;
    int held = 0;
    if (r->elevation) {
        double z = s.g;
        if (r->n_read == 0) {
            held = 1;
        } else {
            double ds = 0.5 * (r->prev.v + s.v) * (sh.t - r->t_prev);
            if (ds >= CYCLE_DS_MIN_M) {
                r->g_prev = atan((z - r->z_prev) / ds);
                /* as for a grade column: no slope the model refuses */
                if (!(fabs(r->g_prev) < CYCLE_GRADE_MAX_RAD))
                    return lev_fail(err, LEV_E_INVALID, r->file, s.line,
                                    r->grade_name,
                                    "the elevation changes by %g m over the %g "
                                    "m driven since line %d: a slope of %.4g "
                                    "%%, steeper than the %.4g %% (%g rad) the "
                                    "model takes",
                                    z - r->z_prev, ds, r->prev.line,
                                    100.0 * (z - r->z_prev) / ds,
                                    100.0 * tan(CYCLE_GRADE_MAX_RAD),
                                    CYCLE_GRADE_MAX_RAD);
                if (!r->moved) { /* the samples held take this grade */
                    r->moved = 1;
                    for (size_t i = 0; i < r->q_n; i++)
                        r->q[r->q_head + i].g = r->g_prev;
                }
            }
            held = !r->moved;
        }
        r->z_prev = z;
        sh.g = held ? 0.0 : r->g_prev;
    }
    r->prev = s;
    r->t_prev = sh.t;
    r->n_read++;
    return q_push(r, sh, err);
}

/* The next block of whole lines of a file into buf, NUL-terminated at
 * r->cut; *more = 0 once the file is read. */
static int next_block(lev_cycle_reader *r, int *more, lev_error *err)
{
    /* what the last block left unread moves to the front */
    size_t keep = 0;
    if (r->buf) {
        r->buf[r->cut] = r->saved;
        const char *p = r->rd.p;
        keep = r->len - (size_t)(p - r->buf);
        memmove(r->buf, p, keep);
    }
    r->len = keep;
    for (;;) {
        if (r->len + CYCLE_BLOCK + 1 > r->cap) {
            size_t cap = r->cap ? r->cap * 2 : 4 * CYCLE_BLOCK;
            if (cap > CYCLE_LINE_MAX + CYCLE_BLOCK + 1)
                return lev_fail(err, LEV_E_PARSE, r->file, r->rd.next_line, "",
                                "line longer than %zu MiB: not a cycle",
                                CYCLE_LINE_MAX >> 20);
            char *nb = realloc(r->buf, cap);
            if (!nb)
                return lev_fail(err, LEV_E_NOMEM, r->file, 0, "", "out of memory");
            r->buf = nb;
            r->cap = cap;
        }
        size_t got = r->eof ? 0 : fread(r->buf + r->len, 1, CYCLE_BLOCK, r->f);
        /* a text file holds no NUL byte (lev_read_file says the same) */
        if (got && memchr(r->buf + r->len, '\0', got))
            return lev_fail(err, LEV_E_PARSE, r->file, 0, "",
                            "file contains a NUL byte: not a text file");
        r->len += got;
        if (got == 0 && !r->eof) {
            int bad = ferror(r->f), why = errno;
            if (bad)
                return lev_fail(err, LEV_E_IO, r->file, 0, "", "cannot read: %s",
                                strerror(why));
            r->eof = 1;
        }
        /* cut after the last line break (a lone CR only when what follows
         * it has been read: it may be the start of CR LF) */
        size_t cut = 0;
        if (r->eof) {
            cut = r->len;
        } else {
            for (size_t i = r->len; i > 0; i--) {
                char c = r->buf[i - 1];
                if (c == '\n' || (c == '\r' && i < r->len)) {
                    cut = i;
                    break;
                }
            }
        }
        if (cut || r->eof) {
            r->cut = cut;
            r->saved = r->buf[cut];
            r->buf[cut] = '\0';
            *more = cut > 0;
            if (!r->header_done && r->rd.next_line == 0) {
                csv_start(&r->rd, r->buf, r->file);
            } else {
                r->rd.p = r->buf;
            }
            return LEV_OK;
        }
    }
}

/* The next record of the text: *nf = 0 at its end. */
static int next_record(lev_cycle_reader *r, csv_field *f, int *nf, lev_error *err)
{
    for (;;) {
        int rc = csv_next(&r->rd, f, CYCLE_MAX_COLS + 1, nf, err);
        if (rc || *nf || r->src != SRC_FILE || r->eof)
            return rc;
        int more = 0;
        rc = next_block(r, &more, err);
        if (rc)
            return rc;
        if (!more && r->eof && !*r->rd.p)
            return LEV_OK;
    }
}

/* A given sample's checks ("sample N: ..."). */
static int array_sample(lev_cycle_reader *r, raw_sample *s, lev_error *err)
{
    size_t i = r->a_i;
    int line = (int)i + 1; /* the sample's number, 1-based */
    double t = r->a_t[i], v = r->a_v[i];
    double g = r->a_g ? r->a_g[i] : 0.0;
    const char *field = "";
    char why[160] = "";
    if (!isfinite(t)) {
        field = "time_s";
        snprintf(why, sizeof why, "time %g is not a finite number", t);
    } else if (r->n_read > 0 && !(t > r->prev.t)) {
        field = "time_s";
        snprintf(why, sizeof why,
                 "time %g s is not after %g s of sample %d: time must "
                 "increase strictly",
                 t, r->prev.t, r->prev.line);
    } else if (!isfinite(v)) {
        field = "speed_mps";
        snprintf(why, sizeof why, "speed %g is not a finite number", v);
    } else if (v < 0.0) {
        field = "speed_mps";
        snprintf(why, sizeof why, "negative speed %g", v);
    } else if (v * 3.6 > CYCLE_SPEED_MAX_KMH) {
        field = "speed_mps";
        snprintf(why, sizeof why, "speed %g m/s is above the %g km/h limit",
                 v, CYCLE_SPEED_MAX_KMH);
    } else if (!(fabs(g) < CYCLE_GRADE_MAX_RAD)) {
        field = "grade_rad";
        snprintf(why, sizeof why,
                 "grade %g rad is not finite or steeper than the model "
                 "takes: at most %g rad (%.4g %%) either way",
                 g, CYCLE_GRADE_MAX_RAD, 100.0 * tan(CYCLE_GRADE_MAX_RAD));
    }
    if (why[0])
        return lev_fail(err, LEV_E_INVALID, r->file, line, field, "sample %d: %s",
                        line, why);
    s->t = t;
    s->v = v;
    s->g = g;
    s->line = line;
    r->a_i++;
    return LEV_OK;
}

/* Reads on until a sample waits in the queue or the source ends. */
static int fill(lev_cycle_reader *r, lev_error *err)
{
    while (!r->at_end && (r->q_n == 0 || (r->elevation && !r->moved))) {
        raw_sample s = {0.0, 0.0, 0.0, 0};
        int rc;
        if (r->src == SRC_ARRAYS) {
            if (r->a_i == r->a_n) {
                r->at_end = 1;
                break;
            }
            rc = array_sample(r, &s, err);
        } else {
            csv_field f[CYCLE_MAX_COLS + 1];
            int nf = 0;
            rc = next_record(r, f, &nf, err);
            if (!rc && nf == 0) {
                r->at_end = 1;
                break;
            }
            if (!rc)
                rc = parse_row(&r->rd, f, nf, &r->h, r->n_read ? &r->prev : NULL,
                               &s, err);
            if (!rc)
                r->last_line = r->rd.line;
        }
        if (!rc)
            rc = take_sample(r, s, err);
        if (rc)
            return rc;
    }
    if (r->at_end && r->elevation && !r->moved)
        for (size_t i = 0; i < r->q_n; i++) /* never moved: grade 0 */
            r->q[r->q_head + i].g = 0.0;
    return LEV_OK;
}

int lev_cycle_reader_next(lev_cycle_reader *r, double *speed_mps,
                          double *grade_rad, int *got, lev_error *err)
{
    *got = 0;
    if (!r)
        return lev_fail(err, LEV_E_INVALID, "", 0, "", "no cycle reader");
    for (;;) {
        if (r->have_b) {
            double t = (double)r->k * r->dt;
            int emit = r->n_out ? r->k < r->n_out : t < r->b.t;
            if (emit) {
                if (t > r->b.t)
                    t = r->b.t;
                const raw_sample *a = &r->a, *b = &r->b;
                double w = (t - a->t) / (b->t - a->t);
                if (w < CYCLE_NODE_EPS)
                    w = 0.0;
                else if (w > 1.0 - CYCLE_NODE_EPS)
                    w = 1.0;
                *speed_mps = w == 1.0 ? b->v : a->v + w * (b->v - a->v);
                if (grade_rad)
                    *grade_rad = !r->with_grade ? 0.0
                                 : w == 1.0 ? b->g
                                            : a->g + w * (b->g - a->g);
                r->k++;
                *got = 1;
                return LEV_OK;
            }
            if (r->n_out)
                return LEV_OK; /* the end */
        }
        int rc = (r->elevation && !r->moved) || r->q_n == 0 ? fill(r, err) : LEV_OK;
        if (rc)
            return rc;
        if (r->q_n && (!r->elevation || r->moved || r->at_end)) {
            raw_sample s = r->q[r->q_head++];
            r->q_n--;
            if (!r->have_a) {
                r->a = s;
                r->have_a = 1;
            } else if (!r->have_b) {
                r->b = s;
                r->have_b = 1;
            } else {
                r->a = r->b;
                r->b = s;
            }
            continue;
        }
        if (r->at_end && r->q_n == 0) {
            if (!r->have_b)
                return lev_fail(err, LEV_E_INVALID, r->file,
                                r->n_read ? r->last_line : r->header_line, "",
                                "a cycle needs at least 2 samples, found %zu",
                                r->n_read);
            double t_end = r->b.t;
            r->n_out = (size_t)floor(t_end / r->dt + 1e-9) + 1;
            if (r->k >= r->n_out)
                return LEV_OK;
        }
    }
}

static lev_cycle_reader *reader_new(int src, const char *file, double dt_s,
                                    lev_error *err, int *st)
{
    *st = check_dt(dt_s, file, err);
    if (*st)
        return NULL;
    lev_cycle_reader *r = calloc(1, sizeof *r);
    if (!r) {
        *st = lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
        return NULL;
    }
    r->src = src;
    r->dt = dt_s;
    r->max_samples = CYCLE_SAMPLES_MAX;
    snprintf(r->file, sizeof r->file, "%s", file);
    snprintf(r->time_name, sizeof r->time_name, "time_s");
    return r;
}

/* The header of a CSV text (the first record). */
static int read_header(lev_cycle_reader *r, lev_error *err)
{
    csv_field f[CYCLE_MAX_COLS + 1];
    int nf = 0;
    int rc = next_record(r, f, &nf, err);
    if (rc)
        return rc;
    if (nf == 0)
        return lev_fail(err, LEV_E_PARSE, r->file, 0, "",
                        "empty cycle: no header row (expected e.g. "
                        "'time_s,speed_kmh')");
    rc = parse_header(&r->rd, f, nf, &r->h, err);
    if (rc)
        return rc;
    r->header_done = 1;
    r->header_line = r->last_line = r->rd.line;
    r->with_grade = r->h.grade_col >= 0;
    r->elevation = r->h.grade_role == COL_ELEVATION_M;
    copy_span(r->time_name, sizeof r->time_name, r->h.name[r->h.time_col],
              r->h.name[r->h.time_col] + strlen(r->h.name[r->h.time_col]));
    if (r->with_grade)
        copy_span(r->grade_name, sizeof r->grade_name, r->h.name[r->h.grade_col],
                  r->h.name[r->h.grade_col] + strlen(r->h.name[r->h.grade_col]));
    return LEV_OK;
}

lev_cycle_reader *lev_cycle_reader_open(const char *path, FILE *f, double dt_s,
                                        lev_error *err)
{
    const char *file = path && *path ? path : f ? "standard input" : "";
    if (!f && !*file) {
        lev_fail(err, LEV_E_INVALID, "", 0, "", "no cycle file given");
        return NULL;
    }
    int st;
    lev_cycle_reader *r = reader_new(SRC_FILE, file, dt_s, err, &st);
    if (!r)
        return NULL;
    r->max_samples = CYCLE_STREAM_SAMPLES_MAX;
    r->f = f;
    if (!f) {
        r->f = fopen(path, "rb");
        if (!r->f) {
            lev_fail(err, LEV_E_IO, path, 0, "", "cannot open: %s", strerror(errno));
            free(r);
            return NULL;
        }
        r->own_file = 1;
    }
    int more = 0;
    if (next_block(r, &more, err) || read_header(r, err)) {
        lev_cycle_reader_close(r);
        return NULL;
    }
    stem_of(r->file, r->name, sizeof r->name);
    return r;
}

const char *lev_cycle_reader_name(const lev_cycle_reader *r)
{
    return r ? r->name : "";
}

int lev_cycle_reader_has_grade(const lev_cycle_reader *r)
{
    return r ? r->with_grade : 0;
}

void lev_cycle_reader_close(lev_cycle_reader *r)
{
    if (!r)
        return;
    if (r->own_file && r->f)
        fclose(r->f);
    free(r->buf);
    free(r->q);
    free(r);
}

/* Every sample of a reader into a cycle named `name`; closes the reader. */
static int collect(lev_cycle_reader *r, const char *name, lev_cycle *out,
                   lev_error *err)
{
    size_t cap = 0, n = 0;
    double *v = NULL, *g = NULL;
    int rc = LEV_OK;
    for (;;) {
        double sv, sg;
        int got = 0;
        rc = lev_cycle_reader_next(r, &sv, &sg, &got, err);
        if (rc || !got)
            break;
        if (n == cap) {
            size_t nc = cap ? cap * 2 : 1024;
            double *nv = realloc(v, nc * sizeof *nv);
            if (nv)
                v = nv;
            double *ng = r->with_grade ? realloc(g, nc * sizeof *ng) : NULL;
            if (ng)
                g = ng;
            if (!nv || (r->with_grade && !ng)) {
                rc = lev_fail(err, LEV_E_NOMEM, r->file, 0, "",
                              "out of memory for a cycle of %zu samples", nc);
                break;
            }
            cap = nc;
        }
        v[n] = sv;
        if (g)
            g[n] = sg;
        n++;
    }
    double dt = r->dt;
    lev_cycle_reader_close(r);
    if (rc) {
        free(v);
        free(g);
        return rc;
    }
    memset(out, 0, sizeof *out);
    out->speed_mps = v;
    out->grade_rad = g;
    out->n = n;
    out->dt_s = dt;
    copy_span(out->name, sizeof out->name, name, name + strlen(name));
    return LEV_OK;
}

/* The parser of a text in memory: `file` names the source in messages,
 * `name` becomes lev_cycle.name. */
static int parse_cycle(const char *text, const char *file, const char *name,
                       double dt_s, lev_cycle *out, lev_error *err)
{
    if (!file)
        file = "";
    if (!out)
        return lev_fail(err, LEV_E_INVALID, file, 0, "", "no cycle given");
    memset(out, 0, sizeof *out);
    if (!text)
        return lev_fail(err, LEV_E_INVALID, file, 0, "", "no text given");
    int st;
    lev_cycle_reader *r = reader_new(SRC_MEM, file, dt_s, err, &st);
    if (!r)
        return st;
    csv_start(&r->rd, text, r->file);
    int rc = read_header(r, err);
    if (rc) {
        lev_cycle_reader_close(r);
        return rc;
    }
    return collect(r, name, out, err);
}

int lev_cycle_parse_csv(const char *text, const char *file, double dt_s,
                        lev_cycle *out, lev_error *err)
{
    char name[sizeof out->name];
    stem_of(file, name, sizeof name);
    return parse_cycle(text, file, name, dt_s, out, err);
}

int lev_cycle_load(const char *path, double dt_s, lev_cycle *out,
                   lev_error *err)
{
    if (out)
        memset(out, 0, sizeof *out);
    if (!path || !*path)
        return lev_fail(err, LEV_E_INVALID, "", 0, "", "no cycle file given");
    int rc = check_dt(dt_s, path, err);
    if (rc)
        return rc;
    char *text = NULL;
    rc = lev_read_file(path, &text, NULL, err);
    if (rc)
        return rc;
    rc = lev_cycle_parse_csv(text, path, dt_s, out, err);
    free(text);
    return rc;
}

/* ------------------------------------------------------------------ */
/* Built-in cycles                                                      */
/* ------------------------------------------------------------------ */

static const struct lev_builtin_cycle *find_builtin(const char *name)
{
    if (!name)
        return NULL;
    size_t count = 0;
    const struct lev_builtin_cycle *tab = lev_builtin_cycle_table(&count);
    for (size_t i = 0; i < count; i++)
        if (names_equal(name, tab[i].name))
            return &tab[i];
    for (size_t i = 0; i < count; i++)
        for (const char *const *a = tab[i].aliases; a && *a; a++)
            if (names_equal(name, *a))
                return &tab[i];
    return NULL;
}

const char *const *lev_cycle_builtin_names(void)
{
    return lev_builtin_cycle_name_list();
}

const char *lev_cycle_builtin_describe(const char *name)
{
    const struct lev_builtin_cycle *b = find_builtin(name);
    return b ? b->description : NULL;
}

int lev_cycle_from_samples(const char *name, size_t n, const double *time_s,
                           const double *speed_mps, const double *grade_rad,
                           double dt_s, lev_cycle *out, lev_error *err)
{
    const char *file = name ? name : "";
    if (!out)
        return lev_fail(err, LEV_E_INVALID, file, 0, "", "no cycle given");
    memset(out, 0, sizeof *out);
    if (!time_s || !speed_mps)
        return lev_fail(err, LEV_E_INVALID, file, 0, "",
                        "no time or no speed samples given");
    int rc = check_dt(dt_s, file, err);
    if (rc)
        return rc;
    if (n > (size_t)CYCLE_SAMPLES_MAX)
        return lev_fail(err, LEV_E_INVALID, file, 0, "",
                        "%zu samples: at most %.0f", n, CYCLE_SAMPLES_MAX);
    lev_cycle_reader *r = reader_new(SRC_ARRAYS, file, dt_s, err, &rc);
    if (!r)
        return rc;
    r->a_n = n;
    r->a_t = time_s;
    r->a_v = speed_mps;
    r->a_g = grade_rad;
    r->with_grade = grade_rad != NULL;
    snprintf(r->grade_name, sizeof r->grade_name, "grade_rad");
    r->header_line = r->last_line = (int)(n ? n : 1);
    return collect(r, name ? name : "samples", out, err);
}

int lev_cycle_builtin(const char *name, double dt_s, lev_cycle *out,
                      lev_error *err)
{
    if (out)
        memset(out, 0, sizeof *out);
    if (!name)
        return lev_fail(err, LEV_E_INVALID, "", 0, "cycle",
                        "no cycle name given");
    const struct lev_builtin_cycle *b = find_builtin(name);
    if (!b) {
        char list[320] = "";
        size_t used = 0;
        for (const char *const *nm = lev_builtin_cycle_name_list(); *nm; nm++) {
            size_t len = strlen(*nm);
            if (used + len + 8 >= sizeof list) {
                memcpy(list + used, "...", 4);
                break;
            }
            if (used) {
                memcpy(list + used, ", ", 2);
                used += 2;
            }
            memcpy(list + used, *nm, len + 1);
            used += len;
        }
        return lev_fail(err, LEV_E_UNKNOWN, "", 0, "cycle",
                        "unknown built-in cycle '%.32s' (`levsim cycles` and "
                        "docs/cycles.md list them with their aliases); "
                        "built-in: %s",
                        name, list);
    }
    char file[96];
    snprintf(file, sizeof file, "%s (built-in)", b->name);
    return parse_cycle(b->text, file, b->name, dt_s, out, err);
}
