/* Drive cycles: the CSV reader, linear resampling to the simulation step and
 * the built-in cycles (CSV text embedded by cmake/cycles.cmake, read with the
 * same parser as user files).  Load-time code: clarity over speed. */
#include "internal.h"
#include "csv.h"

#include <ctype.h>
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

/* The raw samples, as read. */
typedef struct csv_data {
    size_t n, cap;
    double *t_s;   /* shifted so that t_s[0] = 0 at the end */
    double *v_mps;
    double *g;     /* grade_rad, or elevation_m before conversion */
    int *line;     /* file line of each sample (for messages) */
} csv_data;

static void csv_data_free(csv_data *d)
{
    free(d->t_s);
    free(d->v_mps);
    free(d->g);
    free(d->line);
    memset(d, 0, sizeof *d);
}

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

static int grow(csv_data *d)
{
    size_t cap = d->cap ? d->cap * 2 : 256;
    double *t = realloc(d->t_s, cap * sizeof *t);
    if (t)
        d->t_s = t;
    double *v = realloc(d->v_mps, cap * sizeof *v);
    if (v)
        d->v_mps = v;
    double *g = realloc(d->g, cap * sizeof *g);
    if (g)
        d->g = g;
    int *l = realloc(d->line, cap * sizeof *l);
    if (l)
        d->line = l;
    if (!t || !v || !g || !l)
        return LEV_E_NOMEM;
    d->cap = cap;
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

static int parse_row(const csv_reader *r, const csv_field *f, int nf,
                     const csv_header *h, csv_data *d, lev_error *err)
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
    if (d->n > 0 && !(t > d->t_s[d->n - 1]))
        return lev_fail(err, LEV_E_INVALID, file, r->line, tname,
                        "time %g s is not after %g s of line %d: time must "
                        "increase strictly",
                        t, d->t_s[d->n - 1], d->line[d->n - 1]);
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

    if (d->n == d->cap && grow(d))
        return lev_fail(err, LEV_E_NOMEM, file, r->line, "",
                        "out of memory");
    d->t_s[d->n] = t;
    d->v_mps[d->n] = h->speed_role == COL_SPEED_KMH ? v / 3.6 : v;
    d->g[d->n] = g;
    d->line[d->n] = r->line;
    d->n++;
    return LEV_OK;
}

/* Elevation to grade, on the raw samples.  The grade of sample i is the
 * slope of the step that ends there: alpha_i = atan(dz / ds) with
 * dz = z_i - z_(i-1) and ds = (v_(i-1) + v_i) / 2 * (t_i - t_(i-1)) from the
 * speed trace.  A step shorter than 1 mm keeps the previous grade (its dz is
 * ignored); samples before the first moving step take that step's grade, so
 * a vehicle standing at the start already sees the hill ahead; a trace that
 * never moves has grade 0. */
static int elevation_to_grade(csv_data *d, const char *file,
                              const char *col, lev_error *err)
{
    double prev = 0.0;
    double z_prev = d->g[0];
    size_t first = 0; /* first sample with a known grade, 0: none yet */
    for (size_t i = 1; i < d->n; i++) {
        double ds = 0.5 * (d->v_mps[i - 1] + d->v_mps[i]) *
                    (d->t_s[i] - d->t_s[i - 1]);
        double z = d->g[i];
        if (ds >= CYCLE_DS_MIN_M) {
            prev = atan((z - z_prev) / ds);
            /* as for a grade column: no slope the model refuses */
            if (!(fabs(prev) < CYCLE_GRADE_MAX_RAD))
                return lev_fail(err, LEV_E_INVALID, file, d->line[i], col,
                                "the elevation changes by %g m over the %g m "
                                "driven since line %d: a slope of %.4g %%, "
                                "steeper than the %.4g %% (%g rad) the model "
                                "takes",
                                z - z_prev, ds, d->line[i - 1],
                                100.0 * (z - z_prev) / ds,
                                100.0 * tan(CYCLE_GRADE_MAX_RAD),
                                CYCLE_GRADE_MAX_RAD);
            if (!first)
                first = i;
        }
        z_prev = z;
        d->g[i] = prev;
    }
    if (first) {
        for (size_t i = 0; i < first; i++)
            d->g[i] = d->g[first];
    } else {
        for (size_t i = 0; i < d->n; i++)
            d->g[i] = 0.0;
    }
    return LEV_OK;
}

/* Linear resampling of the raw samples (t_s[0] = 0) onto t = k * dt. */
static void resample(const csv_data *d, lev_cycle *c, int with_grade)
{
    double t_end = d->t_s[d->n - 1];
    size_t j = 0;
    for (size_t k = 0; k < c->n; k++) {
        double t = (double)k * c->dt_s;
        if (t > t_end)
            t = t_end;
        while (j + 2 < d->n && d->t_s[j + 1] <= t)
            j++;
        double ta = d->t_s[j], tb = d->t_s[j + 1];
        double w = (t - ta) / (tb - ta);
        if (w < CYCLE_NODE_EPS)
            w = 0.0;
        else if (w > 1.0 - CYCLE_NODE_EPS)
            w = 1.0;
        c->speed_mps[k] = w == 1.0 ? d->v_mps[j + 1]
                                   : d->v_mps[j] + w * (d->v_mps[j + 1] -
                                                        d->v_mps[j]);
        if (with_grade)
            c->grade_rad[k] = w == 1.0 ? d->g[j + 1]
                                       : d->g[j] + w * (d->g[j + 1] - d->g[j]);
    }
}

/* The samples read (by the CSV reader or from arrays) into the cycle:
 * shifted to start at 0, elevation turned into grade, resampled to dt_s.
 * Frees d.  last_line: where a too-short cycle is reported. */
static int finish_cycle(csv_data *d, const char *file, const char *name,
                        double dt_s, int with_grade, int elevation,
                        const char *grade_name, const char *time_name,
                        int last_line, lev_cycle *out, lev_error *err)
{
    int rc;
    if (d->n < 2) {
        size_t found = d->n;
        csv_data_free(d);
        return lev_fail(err, LEV_E_INVALID, file,
                        last_line, "",
                        "a cycle needs at least 2 samples, found %zu", found);
    }

    /* the cycle starts at 0 whatever the first time in the file */
    double t0 = d->t_s[0], t_last = d->t_s[d->n - 1];
    for (size_t i = 0; i < d->n; i++)
        d->t_s[i] -= t0;
    double t_end = d->t_s[d->n - 1];
    if (!isfinite(t_end)) { /* was reported as "a inf s cycle" */
        csv_data_free(d);
        return lev_fail(err, LEV_E_INVALID, file, 0, "time_s",
                        "the times run from %g s to %g s: a span beyond the "
                        "range of a double",
                        t0, t_last);
    }
    if (t_end / dt_s > CYCLE_SAMPLES_MAX) {
        csv_data_free(d);
        return lev_fail(err, LEV_E_INVALID, file, 0, "dt_s",
                        "a %g s cycle at a %g s step needs more than %.0f "
                        "samples",
                        t_end, dt_s, CYCLE_SAMPLES_MAX);
    }
    /* The shift rounds: two times the file gives apart can become equal
     * (rows at -9e7, 1e-9 and 2e-9 s), and resample() would then divide
     * 0 by 0 and put a NaN speed into the cycle (found in review while
     * writing the fuzz target, which now checks every speed: fuzz/crashes/
     * cycle_csv/shift-equal-times-nan.csv). */
    for (size_t i = 1; i < d->n; i++) {
        if (!(d->t_s[i] > d->t_s[i - 1])) {
            int line = d->line[i], prev = d->line[i - 1];
            csv_data_free(d);
            return lev_fail(err, LEV_E_INVALID, file, line, time_name,
                            "time is too close to that of line %d to be told "
                            "apart once the cycle is shifted to start at 0 "
                            "(the first time is %g s)",
                            prev, t0);
        }
    }
    if (elevation &&
        (rc = elevation_to_grade(d, file, grade_name, err))) {
        csv_data_free(d);
        return rc;
    }

    double n_steps = floor(t_end / dt_s + 1e-9);
    size_t n = (size_t)n_steps + 1;
    rc = lev_cycle_alloc(out, n, dt_s, err);
    if (rc) {
        csv_data_free(d);
        return rc;
    }
    if (with_grade) {
        out->grade_rad = calloc(n, sizeof *out->grade_rad);
        if (!out->grade_rad) {
            csv_data_free(d);
            lev_cycle_free(out);
            return lev_fail(err, LEV_E_NOMEM, file, 0, "",
                            "out of memory for a cycle of %zu samples", n);
        }
    }
    resample(d, out, with_grade);
    copy_span(out->name, sizeof out->name, name, name + strlen(name));
    csv_data_free(d);
    return LEV_OK;
}

/* The parser proper: `file` names the source in messages, `name` becomes
 * lev_cycle.name. */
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
    int rc = check_dt(dt_s, file, err);
    if (rc)
        return rc;

    csv_reader rd;
    csv_start(&rd, text, file);
    csv_field f[CYCLE_MAX_COLS + 1];
    int nf = 0;
    rc = csv_next(&rd, f, CYCLE_MAX_COLS + 1, &nf, err);
    if (rc)
        return rc;
    if (nf == 0)
        return lev_fail(err, LEV_E_PARSE, file, 0, "",
                        "empty cycle: no header row (expected e.g. "
                        "'time_s,speed_kmh')");
    csv_header h;
    rc = parse_header(&rd, f, nf, &h, err);
    if (rc)
        return rc;
    int header_line = rd.line, last_line = rd.line;

    csv_data d = {0};
    for (;;) {
        rc = csv_next(&rd, f, CYCLE_MAX_COLS + 1, &nf, err);
        if (!rc && nf == 0)
            break;
        if (!rc)
            rc = parse_row(&rd, f, nf, &h, &d, err);
        if (rc) {
            csv_data_free(&d);
            return rc;
        }
        last_line = rd.line;
    }
    return finish_cycle(&d, file, name, dt_s, h.grade_col >= 0,
                        h.grade_role == COL_ELEVATION_M,
                        h.grade_col >= 0 ? h.name[h.grade_col] : "",
                        h.name[h.time_col], d.n ? last_line : header_line, out,
                        err);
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
    csv_data d = {0};
    for (size_t i = 0; i < n; i++) {
        int line = (int)i + 1; /* the sample's number, 1-based */
        double t = time_s[i], v = speed_mps[i];
        double g = grade_rad ? grade_rad[i] : 0.0;
        const char *bad = NULL, *field = "";
        char why[160] = "";
        if (!isfinite(t)) {
            field = "time_s";
            snprintf(why, sizeof why, "time %g is not a finite number", t);
        } else if (d.n > 0 && !(t > d.t_s[d.n - 1])) {
            field = "time_s";
            snprintf(why, sizeof why,
                     "time %g s is not after %g s of sample %d: time must "
                     "increase strictly",
                     t, d.t_s[d.n - 1], d.line[d.n - 1]);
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
        bad = why[0] ? why : NULL;
        if (bad) {
            csv_data_free(&d);
            return lev_fail(err, LEV_E_INVALID, file, line, field, "sample %d: %s",
                            line, bad);
        }
        if (d.n == d.cap && grow(&d)) {
            csv_data_free(&d);
            return lev_fail(err, LEV_E_NOMEM, file, line, "", "out of memory");
        }
        d.t_s[d.n] = t;
        d.v_mps[d.n] = v;
        d.g[d.n] = g;
        d.line[d.n] = line;
        d.n++;
    }
    return finish_cycle(&d, file, name ? name : "samples", dt_s,
                        grade_rad != NULL, 0, "grade_rad", "time_s",
                        (int)(n ? n : 1), out, err);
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
