/* Road-test logs: the column mapping and the CSV reader.  Load-time code:
 * clarity over speed.  Cleaning is log_clean.c, GPS log_gps.c. */
#include "log_internal.h"
#include "csv.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define LOG_COLS_MAX 512      /* fields of one row                         */
#define LOG_FIELD_MAX 128     /* characters of a numeric field             */

/* ------------------------------------------------------------------ */
/* Names                                                                */
/* ------------------------------------------------------------------ */

static const char *const QTY_NAMES[LEV_LOG_QTY_COUNT] = {
    "time", "speed", "lat", "lon", "alt", "motor_speed", "soc", "current",
    "voltage", "ambient", "aux_power", "mass", "speed_limit"};

/* Accepted spellings of each unit (first is the canonical name). */
static const struct {
    int unit;
    const char *name;
} UNIT_WORDS[] = {
    {LEV_UNIT_S, "s"},          {LEV_UNIT_MS, "ms"},
    {LEV_UNIT_KMH, "kmh"},      {LEV_UNIT_KMH, "km/h"},
    {LEV_UNIT_KMH, "kph"},      {LEV_UNIT_MPS, "mps"},
    {LEV_UNIT_MPS, "m/s"},      {LEV_UNIT_DEG, "deg"},
    {LEV_UNIT_M, "m"},          {LEV_UNIT_RPM, "rpm"},
    {LEV_UNIT_RADPS, "radps"},  {LEV_UNIT_RADPS, "rad/s"},
    {LEV_UNIT_PCT, "pct"},      {LEV_UNIT_PCT, "%"},
    {LEV_UNIT_FRACTION, "fraction"}, {LEV_UNIT_FRACTION, "frac"},
    {LEV_UNIT_A, "A"},          {LEV_UNIT_A_NEG, "-A"},
    {LEV_UNIT_V, "V"},
    {LEV_UNIT_C, "C"},          {LEV_UNIT_C, "degC"},
    {LEV_UNIT_W, "W"},          {LEV_UNIT_KW, "kW"},
    {LEV_UNIT_KG, "kg"},
};
#define N_UNIT_WORDS (sizeof UNIT_WORDS / sizeof UNIT_WORDS[0])

/* Units each quantity accepts (0-terminated). */
static const int QTY_UNITS[LEV_LOG_QTY_COUNT][3] = {
    {LEV_UNIT_S, LEV_UNIT_MS, 0},     {LEV_UNIT_KMH, LEV_UNIT_MPS, 0},
    {LEV_UNIT_DEG, 0, 0},             {LEV_UNIT_DEG, 0, 0},
    {LEV_UNIT_M, 0, 0},               {LEV_UNIT_RPM, LEV_UNIT_RADPS, 0},
    {LEV_UNIT_PCT, LEV_UNIT_FRACTION, 0}, {LEV_UNIT_A, LEV_UNIT_A_NEG, 0},
    {LEV_UNIT_V, 0, 0},               {LEV_UNIT_C, 0, 0},
    {LEV_UNIT_W, LEV_UNIT_KW, 0},     {LEV_UNIT_KG, 0, 0},
    {LEV_UNIT_KMH, LEV_UNIT_MPS, 0}};

/* Standard column names tried, in order, for a quantity not mapped. */
static const struct {
    int qty;
    const char *name;
    int unit;
} STANDARD[] = {
    {LEV_LOG_TIME, "time_s", LEV_UNIT_S},
    {LEV_LOG_TIME, "t_s", LEV_UNIT_S},
    {LEV_LOG_TIME, "time_ms", LEV_UNIT_MS},
    {LEV_LOG_SPEED, "speed_kmh", LEV_UNIT_KMH},
    {LEV_LOG_SPEED, "speed_mps", LEV_UNIT_MPS},
    {LEV_LOG_LAT, "lat_deg", LEV_UNIT_DEG},
    {LEV_LOG_LAT, "latitude_deg", LEV_UNIT_DEG},
    {LEV_LOG_LON, "lon_deg", LEV_UNIT_DEG},
    {LEV_LOG_LON, "longitude_deg", LEV_UNIT_DEG},
    {LEV_LOG_ALT, "alt_m", LEV_UNIT_M},
    {LEV_LOG_ALT, "altitude_m", LEV_UNIT_M},
    {LEV_LOG_ALT, "elevation_m", LEV_UNIT_M},
    {LEV_LOG_MOTOR, "motor_rpm", LEV_UNIT_RPM},
    {LEV_LOG_MOTOR, "motor_speed_rpm", LEV_UNIT_RPM},
    {LEV_LOG_MOTOR, "motor_radps", LEV_UNIT_RADPS},
    {LEV_LOG_MOTOR, "motor_speed_radps", LEV_UNIT_RADPS},
    {LEV_LOG_SOC, "soc_pct", LEV_UNIT_PCT},
    {LEV_LOG_SOC, "soc_frac", LEV_UNIT_FRACTION},
    {LEV_LOG_SOC, "soc", LEV_UNIT_FRACTION},
    {LEV_LOG_CURRENT, "current_A", LEV_UNIT_A},
    {LEV_LOG_VOLTAGE, "voltage_V", LEV_UNIT_V},
    {LEV_LOG_VOLTAGE, "batt_voltage_V", LEV_UNIT_V},
    {LEV_LOG_VOLTAGE, "battery_voltage_V", LEV_UNIT_V},
    /* a posted limit changes no simulation, only eco-driving's profile */
    {LEV_LOG_LIMIT, "speed_limit_kmh", LEV_UNIT_KMH},
    {LEV_LOG_LIMIT, "speed_limit_mps", LEV_UNIT_MPS},
    /* no standard names for ambient, aux_power and mass: they change a
     * simulation (or refuse a log for a sentinel value) and are used only
     * when mapped (--column ambient=COL:C, a mapping file) */
};
#define N_STANDARD (sizeof STANDARD / sizeof STANDARD[0])

/* Name suffixes that state a unit. */
static const struct {
    const char *suffix;
    int unit;
} SUFFIXES[] = {
    {"_ms", LEV_UNIT_MS},     {"_s", LEV_UNIT_S},       {"_kmh", LEV_UNIT_KMH},
    {"_kph", LEV_UNIT_KMH},   {"_mps", LEV_UNIT_MPS},   {"_deg", LEV_UNIT_DEG},
    {"_m", LEV_UNIT_M},       {"_rpm", LEV_UNIT_RPM},   {"_radps", LEV_UNIT_RADPS},
    {"_pct", LEV_UNIT_PCT},   {"_percent", LEV_UNIT_PCT},
    {"_frac", LEV_UNIT_FRACTION}, {"_v", LEV_UNIT_V},   {"_degc", LEV_UNIT_C},
    {"_c", LEV_UNIT_C},       {"_kw", LEV_UNIT_KW},     {"_w", LEV_UNIT_W},
    {"_kg", LEV_UNIT_KG},
};
#define N_SUFFIXES (sizeof SUFFIXES / sizeof SUFFIXES[0])

const char *lev_log_qty_name(int qty)
{
    return qty >= 0 && qty < LEV_LOG_QTY_COUNT ? QTY_NAMES[qty] : NULL;
}

const char *lev_log_unit_name(int unit)
{
    if (unit == LEV_UNIT_AUTO)
        return "auto";
    for (size_t i = 0; i < N_UNIT_WORDS; i++)
        if (UNIT_WORDS[i].unit == unit)
            return UNIT_WORDS[i].name;
    return NULL;
}

static int unit_fits(int qty, int unit)
{
    for (int k = 0; k < 3 && QTY_UNITS[qty][k]; k++)
        if (QTY_UNITS[qty][k] == unit)
            return 1;
    return 0;
}

/* "kmh or mps" for messages. */
static void units_text(int qty, char *buf, size_t size)
{
    buf[0] = '\0';
    size_t used = 0;
    for (int k = 0; k < 3 && QTY_UNITS[qty][k]; k++)
        used += (size_t)snprintf(buf + used, used < size ? size - used : 0,
                                 "%s%s", k ? " or " : "",
                                 lev_log_unit_name(QTY_UNITS[qty][k]));
}

static int ieq(const char *a, const char *b)
{
    for (; *a && *b; a++, b++)
        if (tolower((unsigned char)*a) != tolower((unsigned char)*b))
            return 0;
    return *a == *b;
}

/* Unit stated by a column name's suffix, LEV_UNIT_AUTO when none fits. */
static int unit_from_suffix(int qty, const char *name)
{
    size_t n = strlen(name);
    for (size_t i = 0; i < N_SUFFIXES; i++) {
        size_t k = strlen(SUFFIXES[i].suffix);
        if (n > k && ieq(name + n - k, SUFFIXES[i].suffix) &&
            unit_fits(qty, SUFFIXES[i].unit))
            return SUFFIXES[i].unit;
    }
    return LEV_UNIT_AUTO;
}

/* ------------------------------------------------------------------ */
/* Mapping                                                              */
/* ------------------------------------------------------------------ */

void lev_log_mapping_init(lev_log_mapping *m)
{
    memset(m, 0, sizeof *m);
}

static void trim(const char **b, const char **e)
{
    while (*b < *e && isspace((unsigned char)**b))
        (*b)++;
    while (*e > *b && isspace((unsigned char)(*e)[-1]))
        (*e)--;
}

static void copy_span(char *dst, size_t size, const char *b, const char *e)
{
    size_t n = (size_t)(e - b);
    if (n >= size)
        n = size - 1;
    memcpy(dst, b, n);
    dst[n] = '\0';
}

static int qty_of_name(const char *name)
{
    for (int k = 0; k < LEV_LOG_QTY_COUNT; k++)
        if (ieq(name, QTY_NAMES[k]))
            return k;
    if (ieq(name, "motor") || ieq(name, "rpm"))
        return LEV_LOG_MOTOR;
    return -1;
}

int lev_log_mapping_set(lev_log_mapping *m, const char *assignment,
                        const char *file, int line, lev_error *err)
{
    if (!file)
        file = "";
    if (!m || !assignment)
        return lev_fail(err, LEV_E_INVALID, file, line, "",
                        "no mapping or no assignment given");
    const char *eq = strchr(assignment, '=');
    if (!eq)
        return lev_fail(err, LEV_E_PARSE, file, line, "",
                        "expected quantity=column[:unit], got '%.100s'",
                        assignment);
    const char *qb = assignment, *qe = eq;
    trim(&qb, &qe);
    char qname[32];
    copy_span(qname, sizeof qname, qb, qe);
    int qty = qty_of_name(qname);
    if (qty < 0)
        return lev_fail(err, LEV_E_UNKNOWN, file, line, qname,
                        "unknown quantity '%s'; quantities: time, speed, lat, "
                        "lon, alt, motor_speed, soc, current, voltage, ambient, aux_power, "
                        "mass, speed_limit",
                        qname);

    const char *cb = eq + 1, *ce = eq + 1 + strlen(eq + 1);
    const char *colon = strrchr(cb, ':');
    const char *ub = NULL, *ue = NULL;
    if (colon) {
        ub = colon + 1;
        ue = ce;
        ce = colon;
        trim(&ub, &ue);
    }
    trim(&cb, &ce);
    if (cb == ce)
        return lev_fail(err, LEV_E_PARSE, file, line, QTY_NAMES[qty],
                        "no column name after '='");
    if ((size_t)(ce - cb) >= LEV_LOG_NAME_MAX)
        return lev_fail(err, LEV_E_INVALID, file, line, QTY_NAMES[qty],
                        "column name longer than %d characters",
                        LEV_LOG_NAME_MAX - 1);
    char col[LEV_LOG_NAME_MAX];
    copy_span(col, sizeof col, cb, ce);

    int unit = LEV_UNIT_AUTO;
    char allowed[64];
    units_text(qty, allowed, sizeof allowed);
    if (ub) {
        char uname[32];
        if (ub == ue || (size_t)(ue - ub) >= sizeof uname)
            return lev_fail(err, LEV_E_PARSE, file, line, QTY_NAMES[qty],
                            "no unit after ':' (%s units: %s)",
                            QTY_NAMES[qty], allowed);
        copy_span(uname, sizeof uname, ub, ue);
        for (size_t i = 0; i < N_UNIT_WORDS; i++)
            if (ieq(uname, UNIT_WORDS[i].name))
                unit = UNIT_WORDS[i].unit;
        if (unit == LEV_UNIT_AUTO)
            return lev_fail(err, LEV_E_UNKNOWN, file, line, QTY_NAMES[qty],
                            "unknown unit '%s' (%s units: %s)", uname,
                            QTY_NAMES[qty], allowed);
        if (!unit_fits(qty, unit))
            return lev_fail(err, LEV_E_INVALID, file, line, QTY_NAMES[qty],
                            "unit '%s' does not fit %s (%s units: %s)", uname,
                            QTY_NAMES[qty], QTY_NAMES[qty], allowed);
    }
    if (ieq(col, "none")) {
        if (ub)
            return lev_fail(err, LEV_E_INVALID, file, line, QTY_NAMES[qty],
                            "'none' takes no unit");
        if (qty == LEV_LOG_TIME || qty == LEV_LOG_SPEED)
            return lev_fail(err, LEV_E_INVALID, file, line, QTY_NAMES[qty],
                            "a log needs %s: it cannot be 'none'",
                            QTY_NAMES[qty]);
        col[0] = '\0';
    }
    snprintf(m->column[qty], sizeof m->column[qty], "%s", col);
    m->unit[qty] = unit;
    m->given[qty] = 1;
    return LEV_OK;
}

int lev_log_mapping_parse(const char *text, const char *file,
                          lev_log_mapping *m, lev_error *err)
{
    if (!file)
        file = "";
    if (!text || !m)
        return lev_fail(err, LEV_E_INVALID, file, 0, "",
                        "no text or no mapping given");
    int seen[LEV_LOG_QTY_COUNT] = {0};
    const char *p = text;
    if ((unsigned char)p[0] == 0xEF && (unsigned char)p[1] == 0xBB &&
        (unsigned char)p[2] == 0xBF)
        p += 3;
    int lineno = 0, any = 0;
    while (*p) {
        const char *b = p;
        while (*p && *p != '\n')
            p++;
        const char *e = p;
        if (*p)
            p++;
        lineno++;
        trim(&b, &e);
        if (b == e || *b == '#')
            continue;
        char buf[256];
        if ((size_t)(e - b) >= sizeof buf)
            return lev_fail(err, LEV_E_PARSE, file, lineno, "",
                            "line longer than %zu characters", sizeof buf - 1);
        copy_span(buf, sizeof buf, b, e);
        const char *eq = strchr(buf, '=');
        const char *qb = buf, *qe = eq ? eq : buf;
        trim(&qb, &qe);
        char qname[32];
        copy_span(qname, sizeof qname, qb, qe);
        int q = qty_of_name(qname);
        if (q >= 0 && seen[q])
            return lev_fail(err, LEV_E_INVALID, file, lineno, QTY_NAMES[q],
                            "%s is mapped twice (also on line %d)",
                            QTY_NAMES[q], seen[q]);
        int rc = lev_log_mapping_set(m, buf, file, lineno, err);
        if (rc)
            return rc;
        if (q >= 0)
            seen[q] = lineno;
        any = 1;
    }
    if (!any)
        return lev_fail(err, LEV_E_PARSE, file, 0, "",
                        "empty mapping file: expected lines such as "
                        "'speed=speed_kmh:kmh'");
    return LEV_OK;
}

int lev_log_mapping_load(const char *path, lev_log_mapping *m,
                         lev_error *err)
{
    if (!path || !*path)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "no mapping file given");
    char *text = NULL;
    int rc = lev_read_file(path, &text, NULL, err);
    if (rc)
        return rc;
    rc = lev_log_mapping_parse(text, path, m, err);
    free(text);
    return rc;
}

/* ------------------------------------------------------------------ */
/* Allocation                                                           */
/* ------------------------------------------------------------------ */

void lev_log_free(lev_log *log)
{
    if (!log)
        return;
    for (int q = 0; q < LEV_LOG_QTY_COUNT; q++)
        free(log->q[q]);
    free(log->line);
    free(log->flags);
    free(log->seg_start);
    memset(log, 0, sizeof *log);
}

int lev_log_alloc(lev_log *log, size_t n, unsigned qty_mask, lev_error *err)
{
    if (!log)
        return lev_fail(err, LEV_E_INVALID, "", 0, "", "no log given");
    memset(log, 0, sizeof *log);
    if (n == 0)
        return lev_fail(err, LEV_E_INVALID, "", 0, "n",
                        "a log needs at least one row");
    qty_mask |= LEV_QBIT(LEV_LOG_TIME);
    int bad = 0;
    for (int q = 0; q < LEV_LOG_QTY_COUNT; q++)
        if (qty_mask & LEV_QBIT(q))
            bad |= !(log->q[q] = calloc(n, sizeof(double)));
    log->line = calloc(n, sizeof *log->line);
    log->flags = calloc(n, sizeof *log->flags);
    log->seg_start = calloc(2, sizeof *log->seg_start);
    if (bad || !log->line || !log->flags || !log->seg_start) {
        lev_log_free(log);
        return lev_fail(err, LEV_E_NOMEM, "", 0, "",
                        "out of memory for a log of %zu rows", n);
    }
    for (size_t i = 0; i < n; i++)
        log->line[i] = (int)(i + 1 < (size_t)2147483647 ? i + 1 : 0);
    log->n = n;
    log->nseg = 1;
    log->seg_start[0] = 0;
    log->seg_start[1] = n;
    snprintf(log->name, sizeof log->name, "log");
    for (int q = 0; q < LEV_LOG_QTY_COUNT; q++)
        if (qty_mask & LEV_QBIT(q)) {
            snprintf(log->column[q], sizeof log->column[q], "%s",
                     QTY_NAMES[q]);
            log->unit[q] = QTY_UNITS[q][0];
        }
    return LEV_OK;
}

void lev_log_copy_meta(lev_log *dst, const lev_log *src)
{
    memcpy(dst->name, src->name, sizeof dst->name);
    memcpy(dst->file, src->file, sizeof dst->file);
    memcpy(dst->column, src->column, sizeof dst->column);
    memcpy(dst->unit, src->unit, sizeof dst->unit);
    memcpy(dst->unused, src->unused, sizeof dst->unused);
    dst->header_line = src->header_line;
    dst->ncols = src->ncols;
    memcpy(dst->empty_bridged, src->empty_bridged, sizeof dst->empty_bridged);
    memcpy(dst->empty_line, src->empty_line, sizeof dst->empty_line);
    memcpy(dst->empty_dropped, src->empty_dropped, sizeof dst->empty_dropped);
}

/* ------------------------------------------------------------------ */
/* CSV reader                                                           */
/* ------------------------------------------------------------------ */

/* Largest magnitude of any logged quantity in SI units. */
#define LOG_VALUE_MAX_SI 1e12

static int parse_field(const csv_field *f, double *out, const char *file,
                       int line, const char *col, lev_error *err)
{
    char buf[LOG_FIELD_MAX];
    if (f->b == f->e)
        return lev_fail(err, LEV_E_PARSE, file, line, col,
                        "empty field: a number is expected");
    if ((size_t)(f->e - f->b) >= sizeof buf)
        return lev_fail(err, LEV_E_PARSE, file, line, col,
                        "field too long for a number");
    csv_text(f, buf, sizeof buf);
    double x = 0.0;
    int bad = csv_number(f, &x);
    if (bad == 1) {
        if (strchr(buf, ';'))
            return lev_fail(err, LEV_E_PARSE, file, line, col,
                            "'%s' is not a number: this looks like a "
                            "semicolon-separated file (separate fields with "
                            "',' and write decimals with '.')",
                            buf);
        return lev_fail(err, LEV_E_PARSE, file, line, col,
                        "'%s' is not a number", buf);
    }
    if (bad)
        return lev_fail(err, LEV_E_INVALID, file, line, col,
                        "'%s' is not a finite number (NaN and infinity are "
                        "not accepted: remove the row or fill the value)",
                        buf);
    *out = x;
    return LEV_OK;
}

static double to_si(int unit, double x)
{
    switch (unit) {
    case LEV_UNIT_MS: return x / 1000.0;
    case LEV_UNIT_KMH: return x / LEV_KMH_PER_MPS;
    case LEV_UNIT_RPM: return x * 2.0 * LEV_PI / 60.0;
    case LEV_UNIT_PCT: return x / 100.0;
    case LEV_UNIT_A_NEG: return -x;
    case LEV_UNIT_KW: return x * 1000.0;
    default: return x;
    }
}

static void stem_of(const char *path, char *dst, size_t size)
{
    const char *b = path;
    for (const char *p = path; *p; p++)
        if (*p == '/' || *p == '\\')
            b = p + 1;
    const char *e = b + strlen(b);
    const char *dot = strrchr(b, '.');
    if (dot && dot > b)
        e = dot;
    if (e == b)
        snprintf(dst, size, "log");
    else
        copy_span(dst, size, b, e);
}

typedef struct reader {
    const char *file;
    lev_error *err;
    int ncols;
    char (*names)[LEV_LOG_NAME_MAX];
    int col_of[LEV_LOG_QTY_COUNT]; /* header index, -1 when absent */
    int unit[LEV_LOG_QTY_COUNT];
    size_t cap;
} reader;

/* The header's column names as "a, b, c" (for messages). */
static void header_list(const reader *r, char *buf, size_t size)
{
    size_t used = 0;
    buf[0] = '\0';
    for (int c = 0; c < r->ncols && used + 8 < size; c++) {
        size_t len = strlen(r->names[c]);
        if (used + len + 8 >= size) {
            snprintf(buf + used, size - used, "%s...", c ? ", " : "");
            return;
        }
        used += (size_t)snprintf(buf + used, size - used, "%s%s",
                                 c ? ", " : "", r->names[c]);
    }
}

static int find_col(const reader *r, const char *name)
{
    for (int c = 0; c < r->ncols; c++)
        if (strcmp(r->names[c], name) == 0)
            return c;
    for (int c = 0; c < r->ncols; c++)
        if (ieq(r->names[c], name))
            return c;
    return -1;
}

static int resolve_mapping(reader *r, const lev_log_mapping *m, int hline)
{
    char list[400];
    header_list(r, list, sizeof list);
    for (int q = 0; q < LEV_LOG_QTY_COUNT; q++) {
        r->col_of[q] = -1;
        r->unit[q] = LEV_UNIT_AUTO;
        if (m && m->given[q]) {
            if (!m->column[q][0])
                continue; /* "none" */
            int c = find_col(r, m->column[q]);
            if (c < 0)
                return lev_fail(r->err, LEV_E_PARSE, r->file, hline,
                                m->column[q],
                                "column '%s' (mapped to %s) is not in the "
                                "header; the header has: %s",
                                m->column[q], QTY_NAMES[q], list);
            r->col_of[q] = c;
            int unit = m->unit[q];
            if (unit == LEV_UNIT_AUTO && q != LEV_LOG_CURRENT)
                unit = unit_from_suffix(q, r->names[c]);
            if (unit == LEV_UNIT_AUTO && !QTY_UNITS[q][1])
                unit = QTY_UNITS[q][0]; /* a quantity with one unit */
            if (unit == LEV_UNIT_AUTO) {
                char allowed[64];
                units_text(q, allowed, sizeof allowed);
                return lev_fail(r->err, LEV_E_INVALID, r->file, hline,
                                m->column[q],
                                "state the unit of column '%s' (%s): e.g. "
                                "%s=%s:%s (units: %s%s)",
                                m->column[q], QTY_NAMES[q], QTY_NAMES[q],
                                m->column[q],
                                lev_log_unit_name(QTY_UNITS[q][0]), allowed,
                                q == LEV_LOG_CURRENT
                                    ? "; A: discharge positive, -A: "
                                      "discharge negative"
                                    : "");
            }
            r->unit[q] = unit;
            continue;
        }
        for (size_t k = 0; k < N_STANDARD && r->col_of[q] < 0; k++) {
            if (STANDARD[k].qty != q)
                continue;
            int c = find_col(r, STANDARD[k].name);
            if (c >= 0) {
                r->col_of[q] = c;
                r->unit[q] = STANDARD[k].unit;
            }
        }
    }
    if (r->col_of[LEV_LOG_TIME] < 0)
        return lev_fail(r->err, LEV_E_PARSE, r->file, hline, "time",
                        "no time column: map one, e.g. --column "
                        "time=COLUMN:s (standard names time_s, t_s, "
                        "time_ms); the header has: %s",
                        list);
    if (r->col_of[LEV_LOG_SPEED] < 0)
        return lev_fail(r->err, LEV_E_PARSE, r->file, hline, "speed",
                        "no speed column: map one, e.g. --column "
                        "speed=COLUMN:kmh (standard names speed_kmh, "
                        "speed_mps); the header has: %s",
                        list);
    for (int a = 0; a < LEV_LOG_QTY_COUNT; a++)
        for (int b = a + 1; b < LEV_LOG_QTY_COUNT; b++)
            if (r->col_of[a] >= 0 && r->col_of[a] == r->col_of[b])
                return lev_fail(r->err, LEV_E_INVALID, r->file, hline,
                                r->names[r->col_of[a]],
                                "column '%s' is mapped to both %s and %s",
                                r->names[r->col_of[a]], QTY_NAMES[a],
                                QTY_NAMES[b]);
    return LEV_OK;
}

static int grow(lev_log *log, reader *r)
{
    size_t cap = r->cap ? r->cap * 2 : 1024;
    for (int q = 0; q < LEV_LOG_QTY_COUNT; q++) {
        if (r->col_of[q] < 0)
            continue;
        double *p = realloc(log->q[q], cap * sizeof *p);
        if (!p)
            return LEV_E_NOMEM;
        log->q[q] = p;
    }
    int *l = realloc(log->line, cap * sizeof *l);
    if (!l)
        return LEV_E_NOMEM;
    log->line = l;
    r->cap = cap;
    return LEV_OK;
}

static int parse_rows(reader *r, csv_reader *rd, csv_field *f, lev_log *log,
                      int hline)
{
    for (;;) {
        int nf = 0;
        int rc = csv_next(rd, f, LOG_COLS_MAX, &nf, r->err);
        if (rc)
            return rc;
        if (nf == 0)
            break;
        int line = rd->line;
        int *number = &line;
        if (nf != r->ncols) {
            if (nf == 1 && memchr(rd->rec_b, ';', (size_t)(rd->rec_e - rd->rec_b)))
                return lev_fail(r->err, LEV_E_PARSE, r->file, *number, "",
                                "expected ',' between fields; this looks "
                                "like a semicolon-separated file");
            return lev_fail(r->err, LEV_E_PARSE, r->file, *number, "",
                            "row has %s%d fields but the header (line %d) "
                            "has %d",
                            nf > LOG_COLS_MAX ? "more than " : "",
                            nf > LOG_COLS_MAX ? LOG_COLS_MAX : nf, hline,
                            r->ncols);
        }
        if (log->n == r->cap && grow(log, r))
            return lev_fail(r->err, LEV_E_NOMEM, r->file, *number, "",
                            "out of memory");
        for (int q = 0; q < LEV_LOG_QTY_COUNT; q++) {
            int c = r->col_of[q];
            if (c < 0)
                continue;
            double x = 0.0;
            if (q != LEV_LOG_TIME && f[c].b == f[c].e) {
                log->q[q][log->n] = NAN; /* empty: bridged or dropped later */
                continue;
            }
            rc = parse_field(&f[c], &x, r->file, *number, r->names[c],
                             r->err);
            if (rc)
                return rc;
            double si = to_si(r->unit[q], x);
            /* no quantity of a road log comes near 1e12 in SI units (3e4
             * years, 3.6e12 km/h, a TW); beyond it sums and products such
             * as the distance overflow (found by fuzzing: a speed of
             * .91e308 km/h made the distance infinite) */
            if (q == LEV_LOG_AMBIENT &&
                !(si >= LEV_TEMP_MIN_C && si <= LEV_TEMP_MAX_C))
                return lev_fail(r->err, LEV_E_INVALID, r->file, *number,
                                r->names[c],
                                "ambient %g °C is not a temperature a road "
                                "vehicle meets (-60 to 80 °C): check the "
                                "field and its unit", x);
            if (q == LEV_LOG_AUX && !(si >= -LEV_LOG_AUX_OFFSET_W && si < 1e7))
                return lev_fail(r->err, LEV_E_INVALID, r->file, *number,
                                r->names[c],
                                "auxiliary power %g %s: it must be >= 0 (a "
                                "load; down to -%g W is taken as a sensor "
                                "offset and set to 0) and below 10 MW", x,
                                r->unit[q] == LEV_UNIT_KW ? "kW" : "W",
                                LEV_LOG_AUX_OFFSET_W);
            if (q == LEV_LOG_LIMIT && !(si >= 0.0 && si <= LEV_CYCLE_SPEED_MAX_MPS))
                return lev_fail(r->err, LEV_E_INVALID, r->file, *number,
                                r->names[c],
                                "speed limit %g: a posted limit is from 0 (none "
                                "known) to %g km/h", x, LEV_CYCLE_SPEED_MAX_MPS * 3.6);
            if (q == LEV_LOG_MASS && !(si >= 10.0 && si <= 1e5))
                return lev_fail(r->err, LEV_E_INVALID, r->file, *number,
                                r->names[c],
                                "vehicle mass %g kg: a road vehicle's is from "
                                "10 to 100000 kg", x);
            if (!(fabs(si) <= LOG_VALUE_MAX_SI))
                return lev_fail(r->err, LEV_E_INVALID, r->file, *number,
                                r->names[c],
                                "%g is beyond what a road log holds (more "
                                "than %g in SI units): check the field and "
                                "its unit",
                                x, LOG_VALUE_MAX_SI);
            log->q[q][log->n] = si;
        }
        log->line[log->n] = *number;
        log->n++;
    }
    return LEV_OK;
}

/* Empty fields (NAN after parse_rows): runs of at most
 * LEV_LOG_EMPTY_BRIDGE_MAX between two values bridged linearly in time,
 * longer ones (or at an end) drop the quantity; a speed that would be
 * dropped refuses the log with the run's first line. */
static int fill_empty(lev_log *log, reader *r)
{
    const double *t = log->q[LEV_LOG_TIME];
    for (int q = 0; q < LEV_LOG_QTY_COUNT; q++) {
        double *x = log->q[q];
        if (q == LEV_LOG_TIME || !x)
            continue;
        for (size_t i = 0; i < log->n; i++) {
            if (!isnan(x[i]))
                continue;
            size_t j = i;
            while (j < log->n && isnan(x[j]))
                j++;
            /* x[i .. j-1] empty */
            size_t run = j - i;
            if (i == 0 || j == log->n || run > LEV_LOG_EMPTY_BRIDGE_MAX) {
                if (q == LEV_LOG_SPEED && (i == 0 || j == log->n))
                    return lev_fail(r->err, LEV_E_PARSE, r->file, log->line[i],
                                    r->names[r->col_of[q]],
                                    "empty field%s at the %s of the log (%zu): "
                                    "levsim bridges empty fields between two "
                                    "values only (fill the speed, or cut the "
                                    "log there)",
                                    run > 1 ? "s" : "", i == 0 ? "start" : "end",
                                    run);
                if (q == LEV_LOG_SPEED)
                    return lev_fail(r->err, LEV_E_PARSE, r->file, log->line[i],
                                    r->names[r->col_of[q]],
                                    "empty fields: %zu in a row, more than the "
                                    "%d levsim bridges (fill the speed, or cut "
                                    "the log there)",
                                    run, LEV_LOG_EMPTY_BRIDGE_MAX);
                log->empty_dropped[q] = 1;
                log->empty_line[q] = log->line[i];
                free(log->q[q]);
                log->q[q] = NULL;
                break;
            }
            for (size_t k = i; k < j; k++) {
                /* time may go back here (the cleaning says so later): never
                 * beyond the two values */
                double f = (t[k] - t[i - 1]) / (t[j] - t[i - 1]);
                f = isfinite(f) ? (f < 0.0 ? 0.0 : f > 1.0 ? 1.0 : f) : 0.0;
                /* a posted limit is a step along the road: held, not
                 * interpolated (between 0, none known, and 50 km/h there
                 * is no 25 km/h limit) */
                x[k] = q == LEV_LOG_LIMIT ? x[i - 1] : x[i - 1] + f * (x[j] - x[i - 1]);
            }
            if (!log->empty_bridged[q])
                log->empty_line[q] = log->line[i];
            log->empty_bridged[q] += run;
            i = j - 1;
        }
    }
    return LEV_OK;
}

int lev_log_parse(const char *text, const char *file,
                  const lev_log_mapping *mapping, lev_log *out,
                  lev_error *err)
{
    if (!file)
        file = "";
    if (!out)
        return lev_fail(err, LEV_E_INVALID, file, 0, "", "no log given");
    memset(out, 0, sizeof *out);
    if (!text)
        return lev_fail(err, LEV_E_INVALID, file, 0, "", "no text given");

    csv_reader rd;
    csv_start(&rd, text, file);
    csv_field *f = malloc(LOG_COLS_MAX * sizeof *f);
    if (!f)
        return lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
    int nf = 0;
    int rc = csv_next(&rd, f, LOG_COLS_MAX, &nf, err);
    if (!rc && nf == 0)
        rc = lev_fail(err, LEV_E_PARSE, file, 0, "",
                      "empty log: no header row (expected column names "
                      "such as 'time_s,speed_kmh')");
    if (rc) {
        free(f);
        return rc;
    }
    int hline = rd.line;

    reader r;
    memset(&r, 0, sizeof r);
    r.file = file;
    r.err = err;
    r.names = malloc(LOG_COLS_MAX * sizeof *r.names);
    if (!r.names) {
        free(f);
        return lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
    }
    if (nf > LOG_COLS_MAX)
        rc = lev_fail(err, LEV_E_PARSE, file, hline, "",
                      "more than %d columns", LOG_COLS_MAX);
    for (int c = 0; !rc && c < nf; c++) {
        if (f[c].b == f[c].e)
            rc = lev_fail(err, LEV_E_PARSE, file, hline, "",
                          "header column %d has no name", c + 1);
        else
            csv_text(&f[c], r.names[c], LEV_LOG_NAME_MAX);
    }
    if (!rc) {
        r.ncols = nf;
        if (nf == 1 && memchr(rd.rec_b, ';', (size_t)(rd.rec_e - rd.rec_b)))
            rc = lev_fail(err, LEV_E_PARSE, file, hline, "",
                          "expected ',' between column names; this looks "
                          "like a semicolon-separated file");
    }
    if (!rc)
        rc = resolve_mapping(&r, mapping, hline);
    if (!rc)
        rc = parse_rows(&r, &rd, f, out, hline);
    if (!rc && out->n < 2)
        rc = lev_fail(err, LEV_E_INVALID, file, out->n ? out->line[0] : hline,
                      "", "a log needs at least 2 rows, found %zu", out->n);
    if (!rc)
        rc = fill_empty(out, &r);
    if (!rc) {
        out->flags = calloc(out->n, sizeof *out->flags);
        out->seg_start = calloc(2, sizeof *out->seg_start);
        if (!out->flags || !out->seg_start)
            rc = lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
    }
    if (rc) {
        free(f);
        free(r.names);
        lev_log_free(out);
        return rc;
    }
    out->nseg = 1;
    out->seg_start[0] = 0;
    out->seg_start[1] = out->n;
    out->header_line = hline;
    out->ncols = r.ncols;
    snprintf(out->file, sizeof out->file, "%s", file);
    stem_of(file, out->name, sizeof out->name);
    for (int q = 0; q < LEV_LOG_QTY_COUNT; q++) {
        if (r.col_of[q] < 0)
            continue;
        snprintf(out->column[q], sizeof out->column[q], "%s",
                 r.names[r.col_of[q]]);
        out->unit[q] = r.unit[q];
    }
    size_t used = 0;
    for (int c = 0; c < r.ncols; c++) {
        int mapped = 0;
        for (int q = 0; q < LEV_LOG_QTY_COUNT; q++)
            mapped |= r.col_of[q] == c;
        if (mapped)
            continue;
        size_t len = strlen(r.names[c]);
        if (used + len + 6 >= sizeof out->unused) {
            snprintf(out->unused + used, sizeof out->unused - used, "%s...",
                     used ? ", " : "");
            break;
        }
        used += (size_t)snprintf(out->unused + used,
                                 sizeof out->unused - used, "%s%s",
                                 used ? ", " : "", r.names[c]);
    }
    free(f);
    free(r.names);
    return LEV_OK;
}

int lev_log_load(const char *path, const lev_log_mapping *mapping,
                 lev_log *out, lev_error *err)
{
    if (out)
        memset(out, 0, sizeof *out);
    if (!path || !*path)
        return lev_fail(err, LEV_E_INVALID, "", 0, "", "no log file given");
    char *text = NULL;
    int rc = lev_read_file(path, &text, NULL, err);
    if (rc)
        return rc;
    rc = lev_log_parse(text, path, mapping, out, err);
    free(text);
    return rc;
}

/* ------------------------------------------------------------------ */
/* Shared helper                                                        */
/* ------------------------------------------------------------------ */

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

double lev_sort_median(double *a, size_t n)
{
    if (n == 0)
        return NAN;
    if (n < 32) {
        for (size_t i = 1; i < n; i++) {
            double x = a[i];
            size_t j = i;
            while (j > 0 && a[j - 1] > x) {
                a[j] = a[j - 1];
                j--;
            }
            a[j] = x;
        }
    } else {
        qsort(a, n, sizeof *a, cmp_double);
    }
    return n % 2 ? a[n / 2] : 0.5 * (a[n / 2 - 1] + a[n / 2]);
}
