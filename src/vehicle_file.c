/* Vehicle files (a strict TOML subset) and "section.key=value" overrides:
 * the parse state, errors and notes, the values into the vehicle, the
 * conflicts, derived values, tables and checks after the last key, and
 * the public entry points.  The TOML reading is vehicle_toml.c, the key
 * table (the schema: section, type, unit conversion, range) and the keys
 * by name vehicle_keys.c, what the three share vehicle_parse.h.  The
 * writer is vehicle_write.c, the 2-D map CSV map_csv.c.
 *
 * Units are converted here, at the edge: the file speaks km/h, rpm, percent
 * and millimetres where a user would, lev_vehicle holds SI.  Every error
 * names the file, the line and the key (docs/vehicle-file.md). */
#include "internal.h"
#include "map_csv.h"
#include "vehicle_parse.h"
#include "vehicle_text.h"

#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* Battery unit of the thesis (table 2.1, 6-EVF-120): used for the values a
 * file leaves out when it derives the mass or the battery tables. */
#define BASE_UNITS 6
#define BASE_UNIT_OCV_V 12.0
#define BASE_UNIT_R_OHM 0.0045
#define BASE_UNIT_MASS_KG 28.0
/* rolling radius over free radius (section 3.2) */
#define BASE_TYRE_FACTOR 0.97

/* ------------------------------------------------------------------ */
/* Parse state                                                          */
/* ------------------------------------------------------------------ */

static ctx *ctx_new(const lev_vehicle *base, const char *file,
                    lev_vehicle_derived *der, lev_error *err)
{
    ctx *c = calloc(1, sizeof *c);
    if (!c)
        return NULL;
    c->file = file ? file : "";
    c->err = err;
    if (base) {
        c->base = base;
    } else {
        lev_vehicle_default(&c->defbase);
        c->base = &c->defbase;
    }
    memcpy(&c->work, c->base, sizeof c->work);
    c->der = der;
    return c;
}

/* ------------------------------------------------------------------ */
/* Errors and notes                                                     */
/* ------------------------------------------------------------------ */

static int vfail(ctx *c, int status, int line, const char *field,
                 const char *fmt, va_list ap)
{
    char text[400];
    vsnprintf(text, sizeof text, fmt, ap);
    return lev_fail(c->err, status, c->file, c->set_mode ? 0 : line, field,
                    "%s", text);
}

int vt_fail_at(ctx *c, int status, int line, const char *field,
               const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int st = vfail(c, status, line, field, fmt, ap);
    va_end(ap);
    return st;
}

static int failk(ctx *c, int status, int line, int key, const char *fmt, ...)
    LEV_PRINTF(5, 6);
static int failk(ctx *c, int status, int line, int key, const char *fmt, ...)
{
    char field[96];
    vt_key_field(key, field, sizeof field);
    va_list ap;
    va_start(ap, fmt);
    int st = vfail(c, status, line, field, fmt, ap);
    va_end(ap);
    return st;
}

static void note(ctx *c, const char *fmt, ...) LEV_PRINTF(2, 3);
static void note(ctx *c, const char *fmt, ...)
{
    char *notes = c->der->notes;
    size_t size = sizeof c->der->notes, used = strlen(notes);
    if (used + 1 >= size)
        return;
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(notes + used, size - used, fmt, ap);
    va_end(ap);
    if (n < 0)
        return;
    used += (size_t)n;
    if (used + 1 < size) {
        notes[used] = '\n';
        notes[used + 1] = '\0';
    } else {
        notes[size - 1] = '\0';
    }
}

/* ------------------------------------------------------------------ */
/* Values into the vehicle                                              */
/* ------------------------------------------------------------------ */

/* keys of each table: axis, values (1-D); x, y, z, file (2-D; -1: none) */
static const int T1_KEYS[T1_COUNT][2] = {
    {K_GB_EFF_RATIO, K_GB_EFF},
    {K_M_CURVE_W, K_M_CURVE_T},
    {K_SOC_OCV, K_OCV},
    {K_SOC_R, K_R},
    {K_CHG_SOC, K_CHG_P},
    {K_TH_CHG_TEMP, K_TH_CHG_FACTOR},
    {K_TH_TEMP, K_TH_OCV_SHIFT},
    {K_TH_TEMP, K_TH_R_FACTOR},
    {K_TH_TEMP, K_TH_CAP_FACTOR}};
static const int T2_KEYS[T2_COUNT][4] = {
    {K_MAP_SPEED, K_MAP_POWER, K_MAP_RATIO, K_MAP_FILE},
    {K_M_EFF_T, K_M_EFF_W, K_M_EFF, K_M_EFF_FILE},
    {K_TH_MAP_SOC, K_TH_MAP_TEMP, K_TH_OCV, -1},
    {K_TH_MAP_SOC, K_TH_MAP_TEMP, K_TH_R, -1}};

/* Checks the elements of an array value for `key`: range and, for axes,
 * strictly increasing.  Returns the status and fills msg / *bad. cols > 0:
 * a map, elements named by row and column. */
static int check_elements(int key, const double *d, int n, int cols,
                          char *msg, size_t size, int *bad)
{
    const key_spec *k = &vt_keys[key];
    char where[48], range[64];
    for (int i = 0; i < n; i++) {
        if (cols > 0)
            snprintf(where, sizeof where, "row %d, column %d", i / cols + 1,
                     i % cols + 1);
        else
            snprintf(where, sizeof where, "element %d", i + 1);
        if (!vt_in_range(k, d[i])) {
            vt_range_text(k, range, sizeof range);
            snprintf(msg, size, "%s must be %s, got %.17g", where, range,
                     d[i]);
            *bad = i;
            return LEV_E_INVALID;
        }
        if ((k->flags & R_AXIS) && i > 0 && !(d[i] > d[i - 1])) {
            snprintf(msg, size,
                     "axis must be strictly increasing: element %d (%.17g) is "
                     "not above element %d (%.17g)",
                     i + 1, d[i], i, d[i - 1]);
            *bad = i;
            return LEV_E_INVALID;
        }
    }
    return LEV_OK;
}

static lev_table1 *table1_of(lev_vehicle *v, int t)
{
    switch (t) {
    case T1_GEAR_EFF: return &v->gearbox_eff;
    case T1_MOTOR_PEAK: return &v->motor_peak_torque;
    case T1_OCV: return &v->battery_ocv;
    case T1_R: return &v->battery_r;
    case T1_CHARGE: return &v->charge_power_W;
    case T1_CHARGE_FACTOR: return &v->charge_factor_T;
    case T1_OCV_SHIFT: return &v->ocv_shift_T;
    case T1_R_FACTOR: return &v->r_factor_T;
    default: return &v->capacity_factor_T;
    }
}

static lev_table2 *table2_of(lev_vehicle *v, int t)
{
    switch (t) {
    case T2_CVT: return &v->cvt_map;
    case T2_MOTOR_EFF: return &v->motor_eff;
    case T2_OCV_T: return &v->battery_ocv_T;
    default: return &v->battery_r_T;
    }
}

static int parse_digits(const char **pp, double *x)
{
    const char *p = *pp, *s = p;
    while (isdigit((unsigned char)*p))
        p++;
    if (p == s || p - s > 4)
        return 0;
    if (*p == '.' && isdigit((unsigned char)p[1])) {
        p++;
        while (isdigit((unsigned char)*p))
            p++;
    }
    char buf[16];
    size_t n = (size_t)(p - s);
    if (n >= sizeof buf)
        return 0;
    memcpy(buf, s, n);
    buf[n] = '\0';
    if (lev_scan_double(buf, n, x))
        return 0;
    *pp = p;
    return 1;
}

/* ISO metric tyre size: [P|LT|T|ST]width/aspect[ ][Z]R|D|B|-rim, optionally
 * followed by a service description ("62T").  1 when it reads. */
static int parse_tyre(const char *s, double *w, double *aspect, double *rim)
{
    const char *p = s;
    while (*p == ' ')
        p++;
    for (int i = 0; i < 2 && isalpha((unsigned char)*p); i++)
        p++;
    if (!parse_digits(&p, w) || *p != '/')
        return 0;
    p++;
    if (!parse_digits(&p, aspect))
        return 0;
    while (*p == ' ')
        p++;
    if (*p == '-') {
        p++;
    } else {
        if (toupper((unsigned char)*p) == 'Z')
            p++;
        int ch = toupper((unsigned char)*p);
        if (ch != 'R' && ch != 'D' && ch != 'B')
            return 0;
        p++;
    }
    while (*p == ' ')
        p++;
    if (!parse_digits(&p, rim))
        return 0;
    while (*p == ' ')
        p++;
    if (isdigit((unsigned char)*p)) { /* load index (or dual "62/60") */
        while (isdigit((unsigned char)*p) || *p == '/')
            p++;
        while (*p == ' ')
            p++;
        if (!isalpha((unsigned char)*p)) /* then the speed symbol */
            return 0;
        p++;
        while (*p == ' ')
            p++;
    }
    return *p == '\0';
}

static void resolve_path(const char *dir, const char *name, char *out,
                         size_t size, int *too_long)
{
    int absolute = name[0] == '/' || name[0] == '\\' ||
                   (isalpha((unsigned char)name[0]) && name[1] == ':');
    int n;
    if (!dir || !*dir || absolute)
        n = snprintf(out, size, "%s", name);
    else
        n = snprintf(out, size, "%s/%s", dir, name);
    *too_long = n < 0 || (size_t)n >= size;
}

static int load_map_file(ctx *c, int key, int line)
{
    int t = vt_keys[key].tab;
    const int *keys = T2_KEYS[t];
    char path[1024];
    int too_long;
    resolve_path(c->dir, c->val.str, path, sizeof path, &too_long);
    if (too_long)
        return failk(c, LEV_E_INVALID, line, key, "map file path too long");
    if (!c->val.str[0])
        return failk(c, LEV_E_INVALID, line, key, "empty file name");
    char *text = NULL;
    lev_error e;
    lev_error_clear(&e);
    int st = lev_read_file(path, &text, NULL, &e);
    if (st)
        return failk(c, st, line, key, "%s", e.message);
    lev_table2 *m = &c->t2[t];
    int rl[LEV_TABLE2_MAX], hl = 0;
    st = vt_map_parse(text, path, m, rl, &hl, &e);
    free(text);
    if (st)
        return failk(c, st, line, key, "%s", e.message);
    /* the values must pass the same checks as inline arrays */
    char msg[200], zf[96];
    int bad = 0;
    if ((st = check_elements(keys[0], m->x, m->nx, 0, msg, sizeof msg, &bad)))
        return failk(c, st, line, key, "%s:%d: x axis (%s): %s", path,
                     rl[bad], vt_keys[keys[0]].key, msg);
    if ((st = check_elements(keys[1], m->y, m->ny, 0, msg, sizeof msg, &bad)))
        return failk(c, st, line, key, "%s:%d: y axis (%s): %s", path, hl,
                     vt_keys[keys[1]].key, msg);
    if ((st = check_elements(keys[2], m->z, m->nx * m->ny, m->ny, msg,
                             sizeof msg, &bad))) {
        vt_key_field(keys[2], zf, sizeof zf);
        return failk(c, st, line, key, "%s:%d: %s: %s", path,
                     rl[bad / m->ny], zf, msg);
    }
    c->t2_nx[t] = c->t2_rows[t] = m->nx;
    c->t2_ny[t] = c->t2_cols[t] = m->ny;
    c->t2_file[t] = 1;
    return LEV_OK;
}

static const char *kind_text(const value *v, char *buf, size_t size)
{
    switch (v->kind) {
    case V_NUM: snprintf(buf, size, "a number (%.60s)", v->str); break;
    case V_STR: snprintf(buf, size, "a string (\"%.60s\")", v->str); break;
    case V_BOOL: snprintf(buf, size, "%.60s", v->str); break;
    case V_WORD: snprintf(buf, size, "'%.60s'", v->str); break;
    case V_ARR1: snprintf(buf, size, "an array"); break;
    default: snprintf(buf, size, "a map"); break;
    }
    return buf;
}

/* Stores the value just read for `key` given on `line`. */
int vt_apply(ctx *c, int key, int line)
{
    const key_spec *k = &vt_keys[key];
    value *v = &c->val;
    lev_vehicle *w = &c->work;
    char buf[96], range[64], msg[200];
    c->given[key] = 1;
    c->line[key] = line;

    if (k->type == T_NUM || k->type == T_INT) {
        if (v->kind != V_NUM)
            return failk(c, LEV_E_PARSE, line, key, "expected %s, got %s",
                         vt_type_name(k->type), kind_text(v, buf, sizeof buf));
        if (!vt_in_range(k, v->num)) {
            vt_range_text(k, range, sizeof range);
            return failk(c, LEV_E_INVALID, line, key, "must be %s, got %s",
                         range, v->str);
        }
        if (k->type == T_INT && v->num != floor(v->num))
            return failk(c, LEV_E_INVALID, line, key,
                         "must be a whole number, got %s", v->str);
        c->num[key] = v->num;
    } else if (k->type == T_STR) {
        if (v->kind == V_WORD)
            return failk(c, LEV_E_PARSE, line, key,
                         "expected a string: write it in double quotes, "
                         "\"%s\"",
                         v->str);
        if (v->kind != V_STR)
            return failk(c, LEV_E_PARSE, line, key, "expected a string, got %s",
                         kind_text(v, buf, sizeof buf));
    } else {
        /* A number, string or word given for a table key used to fall
         * through to the elements of whatever array was read last: with
         * "eff_ratio = [0.5, 0.9]" then "eff = 0.97", gearbox.eff silently
         * became [0.5, 0.9] (tests/catalogue: "scalar for an array"). */
        int want = k->type == T_ARR2 ? V_ARR2 : V_ARR1;
        if (v->kind != want)
            return failk(c, LEV_E_PARSE, line, key,
                         "expected %s, got %s%s", vt_type_name(k->type),
                         kind_text(v, buf, sizeof buf),
                         v->kind == V_NUM && k->type == T_ARR1
                             ? " (a table of one value is written [x])"
                             : "");
        int cols = k->type == T_ARR2 ? v->cols : 0;
        int n = k->type == T_ARR2 ? v->rows * v->cols : v->n;
        int bad = 0;
        int st = check_elements(key, v->d, n, cols, msg, sizeof msg, &bad);
        if (st)
            return failk(c, st, v->dline[bad], key, "%s", msg);
    }

    switch (k->act) {
    case A_FIELD:
        *(double *)(void *)((char *)w + k->off) = vt_convert(k->conv, v->num);
        break;
    case A_ABC:
        *(double *)(void *)((char *)w + k->off) = vt_convert(k->conv, v->num);
        w->road_load_abc = 1;
        break;
    case A_ROAD_LOAD:
        if (strcmp(v->str, "physical") == 0)
            w->road_load_abc = 0;
        else if (strcmp(v->str, "abc") == 0)
            w->road_load_abc = 1;
        else
            return failk(c, LEV_E_INVALID, line, key,
                         "must be \"physical\" (K_r, C_x) or \"abc\" "
                         "(A + B v + C v^2), got \"%s\"", v->str);
        break;
    case A_INT:
        *(int *)(void *)((char *)w + k->off) = (int)v->num;
        break;
    case A_LOCAL:
        break;
    case A_NAME: {
        size_t n = strlen(v->str);
        if (n >= sizeof w->name)
            return failk(c, LEV_E_INVALID, line, key,
                         "too long: %zu bytes, at most %zu", n,
                         sizeof w->name - 1);
        memset(w->name, 0, sizeof w->name);
        memcpy(w->name, v->str, n);
        break;
    }
    case A_GEARBOX:
        if (strcmp(v->str, "cvt") == 0)
            w->gearbox = LEV_GEARBOX_CVT;
        else if (strcmp(v->str, "fixed") == 0)
            w->gearbox = LEV_GEARBOX_FIXED;
        else
            return failk(c, LEV_E_INVALID, line, key,
                         "must be \"cvt\" or \"fixed\", got \"%s\"", v->str);
        break;
    case A_DERATE:
        if (strcmp(v->str, "timer") == 0)
            w->derate = LEV_DERATE_TIMER;
        else if (strcmp(v->str, "none") == 0)
            w->derate = LEV_DERATE_NONE;
        else
            return failk(c, LEV_E_INVALID, line, key,
                         "must be \"timer\" or \"none\", got \"%s\"", v->str);
        break;
    case A_BRAKE:
        if (strcmp(v->str, "axle_share") == 0)
            w->brake_strategy = LEV_BRAKE_AXLE_SHARE;
        else if (strcmp(v->str, "regen_first") == 0)
            w->brake_strategy = LEV_BRAKE_REGEN_FIRST;
        else
            return failk(c, LEV_E_INVALID, line, key,
                         "must be \"axle_share\" (thesis) or \"regen_first\", "
                         "got \"%s\"", v->str);
        break;
    case A_LOSS_MODEL:
        if (strcmp(v->str, "quadricycle") == 0)
            w->motor_loss_model = LEV_LOSS_QUADRICYCLE;
        else if (strcmp(v->str, "pmsm") == 0)
            w->motor_loss_model = LEV_LOSS_PMSM;
        else
            return failk(c, LEV_E_INVALID, line, key,
                         "must be \"quadricycle\" (thesis) or \"pmsm\", got "
                         "\"%s\"", v->str);
        break;
    case A_SPEED_POINT:
        if (strcmp(v->str, "end") == 0)
            w->speed_point = LEV_SPEED_END;
        else if (strcmp(v->str, "mid") == 0)
            w->speed_point = LEV_SPEED_MID;
        else
            return failk(c, LEV_E_INVALID, line, key,
                         "must be \"end\" (thesis) or \"mid\", got \"%s\"",
                         v->str);
        break;
    case A_TYRE:
        if (!parse_tyre(v->str, &c->tyre_w, &c->tyre_aspect, &c->tyre_rim))
            return failk(c, LEV_E_INVALID, line, key,
                         "\"%s\" is not a tyre size: expected width/aspect "
                         "R rim, e.g. \"125/80R13\", \"145/80 R13\" or "
                         "\"125/80-13\"",
                         v->str);
        if (c->tyre_w < 50.0 || c->tyre_w > 500.0 || c->tyre_aspect < 10.0 ||
            c->tyre_aspect > 150.0 || c->tyre_rim < 4.0 || c->tyre_rim > 30.0)
            return failk(c, LEV_E_INVALID, line, key,
                         "\"%s\" is not a plausible tyre: width 50 to 500 "
                         "mm, aspect 10 to 150 %%, rim 4 to 30 in",
                         v->str);
        snprintf(c->tyre, sizeof c->tyre, "%s", v->str);
        break;
    case A_T1X:
        memcpy(c->t1[k->tab].x, v->d, (size_t)v->n * sizeof(double));
        c->t1_nx[k->tab] = v->n;
        break;
    case A_T1Y:
        memcpy(c->t1[k->tab].y, v->d, (size_t)v->n * sizeof(double));
        c->t1_ny[k->tab] = v->n;
        break;
    case A_T2X:
    case A_T2Y:
        if (v->n > LEV_TABLE2_MAX)
            return failk(c, LEV_E_RANGE, v->dline[LEV_TABLE2_MAX], key,
                         "too many values: at most %d on a map axis",
                         LEV_TABLE2_MAX);
        /* the two thermal maps share their axes: map_soc and map_temp_C
         * go to both */
        for (int t = k->tab; t <= (k->tab == T2_OCV_T ? T2_R_T : k->tab); t++) {
            if (k->act == A_T2X) {
                memcpy(c->t2[t].x, v->d, (size_t)v->n * sizeof(double));
                c->t2_nx[t] = v->n;
            } else {
                memcpy(c->t2[t].y, v->d, (size_t)v->n * sizeof(double));
                c->t2_ny[t] = v->n;
            }
        }
        break;
    case A_TEMP_AXIS:
        for (int t = T1_OCV_SHIFT; t <= T1_CAP_FACTOR; t++) {
            memcpy(c->t1[t].x, v->d, (size_t)v->n * sizeof(double));
            c->t1_nx[t] = v->n;
        }
        break;
    case A_T2Z:
        memcpy(c->t2[k->tab].z, v->d,
               (size_t)(v->rows * v->cols) * sizeof(double));
        c->t2_rows[k->tab] = v->rows;
        c->t2_cols[k->tab] = v->cols;
        break;
    case A_T2FILE:
        return load_map_file(c, key, line);
    default:
        break;
    }
    return LEV_OK;
}

/* ------------------------------------------------------------------ */
/* After the last key: conflicts, derived values, tables, checks        */
/* ------------------------------------------------------------------ */

static int conflict(ctx *c, int a, int b)
{
    if (!c->given[a] || !c->given[b])
        return LEV_OK;
    int later = c->line[b] >= c->line[a] ? b : a;
    int other = later == a ? b : a;
    return failk(c, LEV_E_INVALID, c->line[later], later,
                 "conflicts with %s on line %d: give one or the other",
                 vt_keys[other].key, c->line[other]);
}

static int first_given(const ctx *c, const int *keys, int n)
{
    int best = -1;
    for (int i = 0; i < n; i++)
        if (c->given[keys[i]] &&
            (best < 0 || c->line[keys[i]] < c->line[best]))
            best = keys[i];
    return best;
}

static int check_conflicts(ctx *c)
{
    static const int MASS_PARTS[3] = {K_MASS_BODY, K_MASS_PT, K_MASS_DRIVER};
    static const int DIMS[4] = {K_WIDTH, K_HEIGHT, K_CLEARANCE, K_TYRE_WIDTH};
    int st;
    int part = first_given(c, MASS_PARTS, 3);
    if (c->given[K_MASS] && part >= 0) {
        int later = c->line[part] > c->line[K_MASS] ? part : K_MASS;
        return failk(c, LEV_E_INVALID, c->line[later], later,
                     "give either mass_kg (line %d) or its parts "
                     "mass_bodywork_kg, mass_powertrain_kg, mass_driver_kg "
                     "(line %d), not both",
                     c->line[K_MASS], c->line[part]);
    }
    if ((st = conflict(c, K_RD, K_TYRE)) || (st = conflict(c, K_RD, K_TYRE_FACTOR)))
        return st;
    int dim = first_given(c, DIMS, 4);
    if (c->given[K_AREA] && dim >= 0)
        return conflict(c, K_AREA, dim);
    if ((st = conflict(c, K_VMAX_KMH, K_VMAX_MPS)) ||
        (st = conflict(c, K_GRADE_PCT, K_GRADE_DEG)) ||
        (st = conflict(c, K_GRADE_PCT, K_GRADE_RAD)) ||
        (st = conflict(c, K_GRADE_DEG, K_GRADE_RAD)) ||
        (st = conflict(c, K_M_MAX_RPM, K_M_MAX_RADPS)) ||
        (st = conflict(c, K_GB_RATIO, K_GB_RMIN)) ||
        (st = conflict(c, K_GB_RATIO, K_GB_RMAX)) ||
        (st = conflict(c, K_GB_RATIO, K_GB_COUNT)) ||
        (st = conflict(c, K_TH_OCV_SHIFT, K_TH_OCV)) ||
        (st = conflict(c, K_TH_R_FACTOR, K_TH_R)) ||
        (st = conflict(c, K_TH_PEUKERT_H, K_TH_PEUKERT_A)))
        return st;
    for (int t = 0; t < T2_WITH_FILE; t++)
        for (int i = 0; i < 3; i++)
            if ((st = conflict(c, T2_KEYS[t][3], T2_KEYS[t][i])))
                return st;

    if (part >= 0) {
        for (int i = 0; i < 3; i++)
            if (!c->given[MASS_PARTS[i]])
                return failk(c, LEV_E_INVALID, c->line[part], part,
                             "the mass parts come together: %s is missing "
                             "(mass_kg = bodywork + powertrain + battery "
                             "units * unit mass + driver)%s",
                             vt_keys[MASS_PARTS[i]].key,
                             c->set_mode ? "; with --set, set vehicle.mass_kg"
                                         : "");
    }
    if (c->given[K_TYRE_FACTOR] && !c->given[K_TYRE])
        return failk(c, LEV_E_INVALID, c->line[K_TYRE_FACTOR], K_TYRE_FACTOR,
                     "applies to a tyre code: give tyre = \"...\" too");
    if (dim >= 0) {
        for (int i = 0; i < 3; i++)
            if (!c->given[DIMS[i]])
                return failk(c, LEV_E_INVALID, c->line[dim], dim,
                             "the frontal area dimensions come together: %s "
                             "is missing (A_f = (w*(h-hgc) + "
                             "2*hgc*w_tyre)/1e6)%s",
                             vt_keys[DIMS[i]].key,
                             c->set_mode
                                 ? "; with --set, set vehicle.frontal_area_m2"
                                 : "");
        if (!c->given[K_TYRE_WIDTH] && !c->given[K_TYRE])
            return failk(c, LEV_E_INVALID, c->line[dim], dim,
                         "the frontal area needs tyre_width_mm (or a tyre "
                         "code to take the width from)");
    }
    return LEV_OK;
}

static void derive_values(ctx *c)
{
    lev_vehicle *w = &c->work;
    lev_vehicle_derived *der = c->der;

    if (c->given[K_MASS_BODY]) {
        int units = c->given[K_UNITS] ? (int)c->num[K_UNITS] : BASE_UNITS;
        double unit_kg =
            c->given[K_UNIT_MASS] ? c->num[K_UNIT_MASS] : BASE_UNIT_MASS_KG;
        double body = c->num[K_MASS_BODY], pt = c->num[K_MASS_PT],
               driver = c->num[K_MASS_DRIVER];
        w->mass_kg = body + pt + units * unit_kg + driver;
        der->mass_kg = 1;
        note(c, "mass_kg = %g + %g + %d*%g + %g = %g (derived: bodywork + "
                "powertrain + battery units*unit mass + driver)",
             body, pt, units, unit_kg, driver, w->mass_kg);
        if (!c->given[K_UNITS] || !c->given[K_UNIT_MASS])
            note(c, "mass_kg: battery.%s not given, base value %s (table 2.1)",
                 !c->given[K_UNITS] && !c->given[K_UNIT_MASS]
                     ? "units and unit_mass_kg"
                     : (!c->given[K_UNITS] ? "units" : "unit_mass_kg"),
                 !c->given[K_UNITS] && !c->given[K_UNIT_MASS]
                     ? "6 and 28 kg"
                     : (!c->given[K_UNITS] ? "6" : "28 kg"));
    } else if (c->given[K_UNIT_MASS] || c->given[K_UNITS]) {
        note(c, "mass_kg = %g kept: battery units and unit_mass_kg change it "
                "only with the [vehicle] mass parts",
             w->mass_kg);
    }

    if (c->given[K_TYRE]) {
        double factor = c->given[K_TYRE_FACTOR] ? c->num[K_TYRE_FACTOR]
                                                : BASE_TYRE_FACTOR;
        w->rolling_radius_m = (c->tyre_w * c->tyre_aspect / 100.0 +
                               25.4 * c->tyre_rim / 2.0) *
                              factor / 1000.0;
        der->rolling_radius_m = 1;
        note(c, "rolling_radius_m = (%g*%g/100 + 25.4*%g/2) * %g / 1000 = %g "
                "(derived from tyre \"%s\"%s)",
             c->tyre_w, c->tyre_aspect, c->tyre_rim, factor,
             w->rolling_radius_m, c->tyre,
             c->given[K_TYRE_FACTOR] ? "" : ", factor 0.97 of section 3.2");
    }

    if (c->given[K_WIDTH]) {
        double wd = c->num[K_WIDTH], h = c->num[K_HEIGHT],
               hgc = c->num[K_CLEARANCE];
        double wt = c->given[K_TYRE_WIDTH] ? c->num[K_TYRE_WIDTH] : c->tyre_w;
        w->frontal_area_m2 = (wd * (h - hgc) + 2.0 * hgc * wt) / 1e6;
        der->frontal_area_m2 = 1;
        note(c, "frontal_area_m2 = (%g*(%g - %g) + 2*%g*%g) / 1e6 = %g "
                "(derived: width, height, ground clearance, tyre width%s)",
             wd, h, hgc, hgc, wt, w->frontal_area_m2,
             c->given[K_TYRE_WIDTH] ? "" : " from the tyre code");
    }

    if (c->given[K_GB_RATIO]) {
        w->ratio_min = w->ratio_max = c->num[K_GB_RATIO];
        w->ratio_count = 1;
    }

    /* after the whole file: the capacity may come later than the hours */
    if (c->given[K_TH_PEUKERT_H]) {
        double hours = c->num[K_TH_PEUKERT_H];
        w->peukert_ref_A = w->capacity_Ah / hours;
        note(c, "peukert_ref_A = %g Ah / %g h = %g A (derived from "
                "capacity_Ah and peukert_rated_hours)",
             w->capacity_Ah, hours, w->peukert_ref_A);
    }
}

static int assemble_table1(ctx *c, int t)
{
    int kx = T1_KEYS[t][0], ky = T1_KEYS[t][1];
    int gx = c->given[kx], gy = c->given[ky];
    if (!gx && !gy)
        return LEV_OK;
    lev_table1 *dst = table1_of(&c->work, t);
    const lev_table1 *part = &c->t1[t];
    int n = gx ? c->t1_nx[t] : dst->n;
    if (gy && c->t1_ny[t] != n) {
        if (gx)
            return failk(c, LEV_E_INVALID, c->line[ky], ky,
                         "has %d values but %s has %d", c->t1_ny[t],
                         vt_keys[kx].key, n);
        return failk(c, LEV_E_INVALID, c->line[ky], ky,
                     "has %d values but the current %s has %d: give %s too",
                     c->t1_ny[t], vt_keys[kx].key, n, vt_keys[kx].key);
    }
    if (gx && !gy && n != dst->n)
        return failk(c, LEV_E_INVALID, c->line[kx], kx,
                     "has %d values but the current %s has %d: give %s too",
                     n, vt_keys[ky].key, dst->n, vt_keys[ky].key);
    lev_table1 out;
    memset(&out, 0, sizeof out);
    out.n = n;
    for (int i = 0; i < n; i++) {
        out.x[i] = gx ? part->x[i] : dst->x[i];
        out.y[i] = gy ? part->y[i] : dst->y[i];
    }
    *dst = out;
    return LEV_OK;
}

static int assemble_table2(ctx *c, int t)
{
    const int *k = T2_KEYS[t];
    lev_table2 *dst = table2_of(&c->work, t);
    if (c->t2_file[t]) {
        memset(&c->tmp2, 0, sizeof c->tmp2);
        const lev_table2 *m = &c->t2[t];
        c->tmp2.nx = m->nx;
        c->tmp2.ny = m->ny;
        memcpy(c->tmp2.x, m->x, (size_t)m->nx * sizeof(double));
        memcpy(c->tmp2.y, m->y, (size_t)m->ny * sizeof(double));
        memcpy(c->tmp2.z, m->z, (size_t)(m->nx * m->ny) * sizeof(double));
        *dst = c->tmp2;
        return LEV_OK;
    }
    int gx = c->given[k[0]], gy = c->given[k[1]], gz = c->given[k[2]];
    if (!gx && !gy && !gz)
        return LEV_OK;
    int rows = gz ? c->t2_rows[t] : dst->nx;
    int cols = gz ? c->t2_cols[t] : dst->ny;
    if (gx && c->t2_nx[t] != rows)
        return failk(c, LEV_E_INVALID, c->line[k[0]], k[0],
                     "has %d values but %s %s %d rows%s", c->t2_nx[t],
                     gz ? "" : "the current", vt_keys[k[2]].key, rows,
                     gz ? "" : ": give the map too");
    if (gy && c->t2_ny[t] != cols)
        return failk(c, LEV_E_INVALID, c->line[k[1]], k[1],
                     "has %d values but %s %s has %d columns%s", c->t2_ny[t],
                     gz ? "" : "the current", vt_keys[k[2]].key, cols,
                     gz ? "" : ": give the map too");
    if (gz && !gx && rows != dst->nx)
        return failk(c, LEV_E_INVALID, c->line[k[2]], k[2],
                     "has %d rows but the current %s has %d values: give %s "
                     "too",
                     rows, vt_keys[k[0]].key, dst->nx, vt_keys[k[0]].key);
    if (gz && !gy && cols != dst->ny)
        return failk(c, LEV_E_INVALID, c->line[k[2]], k[2],
                     "has %d columns but the current %s has %d values: give "
                     "%s too",
                     cols, vt_keys[k[1]].key, dst->ny, vt_keys[k[1]].key);
    lev_table2 *out = &c->tmp2;
    memset(out, 0, sizeof *out);
    out->nx = rows;
    out->ny = cols;
    const lev_table2 *part = &c->t2[t];
    for (int i = 0; i < rows; i++)
        out->x[i] = gx ? part->x[i] : dst->x[i];
    for (int j = 0; j < cols; j++)
        out->y[j] = gy ? part->y[j] : dst->y[j];
    for (int i = 0; i < rows * cols; i++)
        out->z[i] = gz ? part->z[i] : dst->z[i];
    *dst = *out;
    return LEV_OK;
}

static int table1_given(const ctx *c, int t)
{
    return c->given[T1_KEYS[t][0]] || c->given[T1_KEYS[t][1]];
}

static int table2_given(const ctx *c, int t)
{
    for (int i = 0; i < 4; i++)
        if (T2_KEYS[t][i] >= 0 && c->given[T2_KEYS[t][i]])
            return 1;
    return 0;
}

/* With --set one key comes alone: say so where a key needs another. */
static const char *set_hint(const ctx *c)
{
    return c->set_mode ? "; with --set it cannot be given alone: give the "
                         "[thermal] tables in a vehicle file"
                       : "";
}

/* [thermal] ocv_shift_V, r_factor, capacity_factor over the one axis
 * temp_C: every table given takes temp_C (and must have its length), a
 * table not given is left as it is.  The separable OCV or R table given
 * replaces the full map of the same quantity (the map is cleared), so that
 * the later source (file over base, --set over file) decides. */
static int thermal_tables(ctx *c)
{
    lev_vehicle *w = &c->work;
    int gx = c->given[K_TH_TEMP], any = 0;
    for (int t = T1_OCV_SHIFT; t <= T1_CAP_FACTOR; t++) {
        int ky = T1_KEYS[t][1];
        if (!c->given[ky])
            continue;
        any = 1;
        if (!gx)
            return failk(c, LEV_E_INVALID, c->line[ky], ky,
                         "needs its temperature axis: give temp_C = [...] "
                         "too, with as many values (%d)%s",
                         c->t1_ny[t], set_hint(c));
        if (c->t1_ny[t] != c->t1_nx[t])
            return failk(c, LEV_E_INVALID, c->line[ky], ky,
                         "has %d values but temp_C (line %d) has %d",
                         c->t1_ny[t], c->line[K_TH_TEMP], c->t1_nx[t]);
    }
    if (gx && !any)
        return failk(c, LEV_E_INVALID, c->line[K_TH_TEMP], K_TH_TEMP,
                     "is the axis of ocv_shift_V, r_factor and "
                     "capacity_factor: give at least one of them with it%s",
                     set_hint(c));
    for (int t = T1_OCV_SHIFT; t <= T1_CAP_FACTOR; t++) {
        if (!c->given[T1_KEYS[t][1]])
            continue;
        lev_table1 out;
        memset(&out, 0, sizeof out);
        out.n = c->t1_nx[t];
        memcpy(out.x, c->t1[t].x, (size_t)out.n * sizeof(double));
        memcpy(out.y, c->t1[t].y, (size_t)out.n * sizeof(double));
        *table1_of(w, t) = out;
    }
    if (c->given[K_TH_OCV_SHIFT])
        memset(&w->battery_ocv_T, 0, sizeof w->battery_ocv_T);
    if (c->given[K_TH_R_FACTOR])
        memset(&w->battery_r_T, 0, sizeof w->battery_r_T);
    return LEV_OK;
}

/* [thermal] maps ocv_V and r_ohm over the shared axes map_soc (rows) and
 * map_temp_C (columns).  A map given without an axis takes that axis from
 * the current map of the same quantity, else from the other current map;
 * axes given apply to both maps, so a current map not given must fit them
 * (it keeps its values on the new axes).  A map given clears the separable
 * table it replaces. */
static int thermal_maps(ctx *c)
{
    lev_vehicle *w = &c->work;
    const int kx = K_TH_MAP_SOC, ky = K_TH_MAP_TEMP;
    int gx = c->given[kx], gy = c->given[ky];
    int gz[2] = {c->given[K_TH_OCV], c->given[K_TH_R]};
    if (!gx && !gy && !gz[0] && !gz[1])
        return LEV_OK;
    lev_table2 *dst[2] = {table2_of(w, T2_OCV_T), table2_of(w, T2_R_T)};
    if (!gz[0] && !gz[1] && dst[0]->nx == 0 && dst[1]->nx == 0) {
        static const int AXES[2] = {K_TH_MAP_SOC, K_TH_MAP_TEMP};
        int k = first_given(c, AXES, 2);
        return failk(c, LEV_E_INVALID, c->line[k], k,
                     "is an axis of the maps ocv_V and r_ohm: give at least "
                     "one of them with it%s",
                     set_hint(c));
    }
    lev_table2 *out = &c->tmp2;
    for (int m = 0; m < 2; m++) {
        int t = T2_OCV_T + m, kz = T2_KEYS[t][2];
        const lev_table2 *part = &c->t2[t];
        const lev_table2 *cur = dst[m]->nx > 0       ? dst[m]
                                : dst[1 - m]->nx > 0 ? dst[1 - m]
                                                     : NULL;
        int rows, cols;
        if (gz[m]) {
            rows = c->t2_rows[t];
            cols = c->t2_cols[t];
        } else if (dst[m]->nx > 0 && (gx || gy)) {
            rows = dst[m]->nx;
            cols = dst[m]->ny;
        } else {
            continue;
        }
        if (gx && c->t2_nx[t] != rows) {
            if (gz[m])
                return failk(c, LEV_E_INVALID, c->line[kx], kx,
                             "has %d values but %s (line %d) has %d rows",
                             c->t2_nx[t], vt_keys[kz].key, c->line[kz], rows);
            return failk(c, LEV_E_INVALID, c->line[kx], kx,
                         "has %d values but the current %s map has %d rows: "
                         "give %s too",
                         c->t2_nx[t], vt_keys[kz].key, rows, vt_keys[kz].key);
        }
        if (gy && c->t2_ny[t] != cols) {
            if (gz[m])
                return failk(c, LEV_E_INVALID, c->line[ky], ky,
                             "has %d values but %s (line %d) has %d columns",
                             c->t2_ny[t], vt_keys[kz].key, c->line[kz], cols);
            return failk(c, LEV_E_INVALID, c->line[ky], ky,
                         "has %d values but the current %s map has %d "
                         "columns: give %s too",
                         c->t2_ny[t], vt_keys[kz].key, cols, vt_keys[kz].key);
        }
        if ((!gx || !gy) && !cur)
            return failk(c, LEV_E_INVALID, c->line[kz], kz,
                         "has no current map to take its %s from: give %s "
                         "too%s",
                         !gx ? "SOC axis" : "temperature axis",
                         !gx ? vt_keys[kx].key : vt_keys[ky].key, set_hint(c));
        if (!gx && cur->nx != rows)
            return failk(c, LEV_E_INVALID, c->line[kz], kz,
                         "has %d rows but the current map_soc has %d values: "
                         "give map_soc too",
                         rows, cur->nx);
        if (!gy && cur->ny != cols)
            return failk(c, LEV_E_INVALID, c->line[kz], kz,
                         "has %d columns but the current map_temp_C has %d "
                         "values: give map_temp_C too",
                         cols, cur->ny);
        memset(out, 0, sizeof *out);
        out->nx = rows;
        out->ny = cols;
        for (int i = 0; i < rows; i++)
            out->x[i] = gx ? part->x[i] : cur->x[i];
        for (int j = 0; j < cols; j++)
            out->y[j] = gy ? part->y[j] : cur->y[j];
        for (int i = 0; i < rows * cols; i++)
            out->z[i] = gz[m] ? part->z[i] : dst[m]->z[i];
        *dst[m] = *out;
    }
    if (gz[0])
        memset(&w->ocv_shift_T, 0, sizeof w->ocv_shift_T);
    if (gz[1])
        memset(&w->r_factor_T, 0, sizeof w->r_factor_T);
    return LEV_OK;
}

static int build_tables(ctx *c)
{
    lev_vehicle *w = &c->work;
    const lev_vehicle *b = c->base;
    lev_vehicle_derived *der = c->der;
    int st;
    for (int t = 0; t < T2_WITH_FILE; t++)
        if ((st = assemble_table2(c, t)))
            return st;
    if ((st = assemble_table1(c, T1_GEAR_EFF)) ||
        (st = assemble_table1(c, T1_MOTOR_PEAK)))
        return st;

    /* motor ratings changed, curves not given: rebuild them */
    int changed = (c->given[K_M_PEAK_P] &&
                   w->motor_peak_power_W != b->motor_peak_power_W) ||
                  (c->given[K_M_PEAK_T] &&
                   w->motor_peak_torque_Nm != b->motor_peak_torque_Nm) ||
                  ((c->given[K_M_MAX_RPM] || c->given[K_M_MAX_RADPS]) &&
                   w->motor_max_speed_radps != b->motor_max_speed_radps);
    if (changed && !table1_given(c, T1_MOTOR_PEAK)) {
        lev_build_motor_curve(w);
        note(c, "motor peak torque curve rebuilt from peak_torque_Nm %g, "
                "peak_power_W %g, max speed %g rpm: constant torque up to "
                "%g rad/s, constant power above (derived)",
             w->motor_peak_torque_Nm, w->motor_peak_power_W,
             w->motor_max_speed_radps / RPM_TO_RADPS,
             fmin(w->motor_peak_power_W / w->motor_peak_torque_Nm,
                  w->motor_max_speed_radps));
    }
    int loss_changed = (c->given[K_M_LOSS_MODEL] &&
                        w->motor_loss_model != b->motor_loss_model) ||
                       (c->given[K_M_LOSS_CU] && w->motor_loss_copper != b->motor_loss_copper) ||
                       (c->given[K_M_LOSS_T] && w->motor_loss_torque != b->motor_loss_torque) ||
                       (c->given[K_M_LOSS_FE] && w->motor_loss_iron != b->motor_loss_iron) ||
                       (c->given[K_M_LOSS_W] && w->motor_loss_windage != b->motor_loss_windage) ||
                       (c->given[K_M_LOSS_0] && w->motor_loss_const != b->motor_loss_const);
    if ((changed || loss_changed) && !table2_given(c, T2_MOTOR_EFF)) {
        lev_build_motor_eff_map(w);
        note(c, "motor efficiency map rebuilt from the %s loss model "
                "scaled to %g W, %g N m, %g rpm (derived)",
             w->motor_loss_model == LEV_LOSS_PMSM ? "PMSM" : "default",
             w->motor_peak_power_W, w->motor_peak_torque_Nm,
             w->motor_max_speed_radps / RPM_TO_RADPS);
    }

    /* the ratio range of a CVT changed, map not given: rebuild it */
    if (w->gearbox == LEV_GEARBOX_CVT && !table2_given(c, T2_CVT) &&
        ((c->given[K_GB_RMIN] && w->ratio_min != b->ratio_min) ||
         (c->given[K_GB_RMAX] && w->ratio_max != b->ratio_max)) &&
        w->ratio_min > 0.0 && w->ratio_max > w->ratio_min) {
        lev_build_cvt_map(w);
        note(c, "gearbox map_ratio rebuilt from the default schedule for "
                "ratios %g to %g (derived)",
             w->ratio_min, w->ratio_max);
    }

    /* battery unit data given: scale the default OCV and R shapes */
    if (c->given[K_UNITS] || c->given[K_UNIT_OCV] || c->given[K_UNIT_R]) {
        int ocv_given = table1_given(c, T1_OCV), r_given = table1_given(c, T1_R);
        if (ocv_given && r_given) {
            note(c, "battery unit data not used for the tables: soc_ocv/ocv_V "
                    "and soc_r/r_ohm are given");
        } else {
            int units = c->given[K_UNITS] ? (int)c->num[K_UNITS] : BASE_UNITS;
            double ocv = c->given[K_UNIT_OCV] ? c->num[K_UNIT_OCV]
                                              : BASE_UNIT_OCV_V;
            double r = c->given[K_UNIT_R] ? c->num[K_UNIT_R] : BASE_UNIT_R_OHM;
            lev_build_battery_tables(w, units, ocv, r);
            der->battery_tables = 1;
            if (!ocv_given)
                note(c, "battery ocv_V(soc) = default shape scaled to %d*%g V "
                        "= %g V at SOC 1 (derived)",
                     units, ocv, units * ocv);
            if (!r_given)
                note(c, "battery r_ohm(soc) = default shape scaled to %d*%g "
                        "ohm = %g ohm at SOC 1 (derived)",
                     units, r, units * r);
            static const struct {
                int key;
                const char *value;
            } BASE[3] = {{K_UNITS, "6"},
                         {K_UNIT_OCV, "12 V"},
                         {K_UNIT_R, "0.0045 ohm"}};
            char keys[96] = "", values[64] = "";
            int missing = 0;
            for (int i = 0; i < 3; i++) {
                if (c->given[BASE[i].key])
                    continue;
                size_t nk = strlen(keys), nv = strlen(values);
                snprintf(keys + nk, sizeof keys - nk, "%s%s",
                         missing ? ", " : "", vt_keys[BASE[i].key].key);
                snprintf(values + nv, sizeof values - nv, "%s%s",
                         missing ? ", " : "", BASE[i].value);
                missing++;
            }
            if (missing)
                note(c, "battery tables: %s not given, base value%s %s "
                        "(table 2.1)",
                     keys, missing > 1 ? "s" : "", values);
        }
    }
    if ((st = assemble_table1(c, T1_OCV)) || (st = assemble_table1(c, T1_R)) ||
        (st = assemble_table1(c, T1_CHARGE)) ||
        (st = assemble_table1(c, T1_CHARGE_FACTOR)))
        return st;
    /* the separable tables first: giving one clears the map it replaces,
     * which the maps' axes must then not be fitted to */
    if ((st = thermal_tables(c)) || (st = thermal_maps(c)))
        return st;
    return LEV_OK;
}

static int cross_checks(ctx *c)
{
    const lev_vehicle *w = &c->work;
    if (c->given[K_GB_RATIO] && w->gearbox != LEV_GEARBOX_FIXED)
        return failk(c, LEV_E_INVALID, c->line[K_GB_RATIO], K_GB_RATIO,
                     "applies to type = \"fixed\"; the gearbox is a CVT "
                     "(give ratio_min and ratio_max, or type = \"fixed\")");
    if ((c->given[K_M_RATED_P] || c->given[K_M_PEAK_P]) &&
        w->motor_rated_power_W > w->motor_peak_power_W) {
        int k = c->given[K_M_RATED_P] ? K_M_RATED_P : K_M_PEAK_P;
        return failk(c, LEV_E_INVALID, c->line[k], k,
                     "rated power %g W is above the peak power %g W",
                     w->motor_rated_power_W, w->motor_peak_power_W);
    }
    if ((c->given[K_SOC_MIN] || c->given[K_SOC_MAX]) &&
        !(w->soc_min < w->soc_max)) {
        int k = c->given[K_SOC_MIN] ? K_SOC_MIN : K_SOC_MAX;
        return failk(c, LEV_E_INVALID, c->line[k], k,
                     "soc_min %g must be below soc_max %g", w->soc_min,
                     w->soc_max);
    }
    if (w->gearbox == LEV_GEARBOX_CVT &&
        (c->given[K_GB_RMIN] || c->given[K_GB_RMAX]) &&
        !(w->ratio_max > w->ratio_min)) {
        int k = c->given[K_GB_RMAX] ? K_GB_RMAX : K_GB_RMIN;
        return failk(c, LEV_E_INVALID, c->line[k], k,
                     "ratio_max %g must be above ratio_min %g for a CVT",
                     w->ratio_max, w->ratio_min);
    }
    if (c->given[K_HEIGHT] && c->num[K_HEIGHT] <= c->num[K_CLEARANCE])
        return failk(c, LEV_E_INVALID, c->line[K_HEIGHT], K_HEIGHT,
                     "height %g mm must be above the ground clearance %g mm",
                     c->num[K_HEIGHT], c->num[K_CLEARANCE]);
    return LEV_OK;
}

static int finish(ctx *c)
{
    int st;
    if ((st = check_conflicts(c)))
        return st;
    derive_values(c);
    if ((st = build_tables(c)) || (st = cross_checks(c)))
        return st;
    return lev_vehicle_check(&c->work, c->file, c->err);
}

/* ------------------------------------------------------------------ */
/* Public entry points                                                  */
/* ------------------------------------------------------------------ */

int lev_vehicle_parse(const char *text, const char *file, const char *dir,
                      const lev_vehicle *base, lev_vehicle *out,
                      lev_vehicle_derived *derived, lev_error *err)
{
    if (!text || !out)
        return lev_fail(err, LEV_E_INVALID, file, 0, "",
                        "lev_vehicle_parse: no text or no output");
    lev_vehicle_derived local;
    lev_vehicle_derived *der = derived ? derived : &local;
    memset(der, 0, sizeof *der);
    ctx *c = ctx_new(base, file, der, err);
    if (!c)
        return lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
    c->dir = dir;
    int st = vt_parse_statements(c, text);
    /* a vehicle file integrates at the step's mean speed unless it says
     * "end" or starts from a thesis preset, whose figures keep the end
     * speed point */
    if (!st && !c->given[K_SPEED_POINT] && !c->base_thesis)
        c->work.speed_point = LEV_SPEED_MID;
    if (!st)
        st = finish(c);
    if (!st)
        memcpy(out, &c->work, sizeof *out);
    else
        memset(der, 0, sizeof *der);
    free(c);
    return st;
}

int lev_vehicle_load(const char *path, const lev_vehicle *base,
                     lev_vehicle *out, lev_vehicle_derived *derived,
                     lev_error *err)
{
    if (!path)
        return lev_fail(err, LEV_E_INVALID, "", 0, "", "no vehicle file path");
    char *text = NULL;
    int st = lev_read_file(path, &text, NULL, err);
    if (st)
        return st;
    /* map files are relative to the vehicle file's folder */
    char dir[1024];
    const char *slash = strrchr(path, '/');
    const char *bslash = strrchr(path, '\\');
    if (bslash && (!slash || bslash > slash))
        slash = bslash;
    const char *dirp = NULL;
    if (slash) {
        size_t n = slash == path ? 1 : (size_t)(slash - path);
        if (n < sizeof dir) {
            memcpy(dir, path, n);
            dir[n] = '\0';
            dirp = dir;
        } else {
            free(text);
            return lev_fail(err, LEV_E_INVALID, path, 0, "", "path too long");
        }
    }
    st = lev_vehicle_parse(text, path, dirp, base, out, derived, err);
    free(text);
    return st;
}

const char *lev_vehicle_name(const lev_vehicle *v)
{
    return v ? v->name : "";
}

int lev_vehicle_spec_is_file(const char *spec)
{
    if (!spec)
        return 0;
    for (const char *const *n = lev_vehicle_preset_names(); *n; n++)
        if (strcmp(*n, spec) == 0)
            return 0; /* a preset, even beside a file of that name */
    struct stat st;
    return (stat(spec, &st) == 0 && S_ISREG(st.st_mode)) || strchr(spec, '/') ||
           strchr(spec, '.');
}

int lev_vehicle_open(const char *spec, lev_vehicle *v,
                     lev_vehicle_derived *derived, lev_error *err)
{
    lev_vehicle_derived local;
    if (!derived)
        derived = &local;
    memset(derived, 0, sizeof *derived);
    if (!v)
        return lev_fail(err, LEV_E_INVALID, "", 0, "", "lev_vehicle_open: no vehicle");
    if (!spec)
        spec = "quadricycle";
    if (!lev_vehicle_spec_is_file(spec))
        return lev_vehicle_preset(spec, v, err);
    lev_vehicle *base = malloc(sizeof *base); /* 150 KB: not on the stack */
    if (!base)
        return lev_fail(err, LEV_E_NOMEM, spec, 0, "", "out of memory");
    lev_vehicle_default(base);
    int st = lev_vehicle_load(spec, base, v, derived, err);
    free(base);
    return st;
}

int lev_vehicle_set(lev_vehicle *v, const char *assignment, lev_error *err)
{
    const char *file = "--set";
    if (!v || !assignment)
        return lev_fail(err, LEV_E_INVALID, file, 0, "",
                        "lev_vehicle_set: no vehicle or no assignment");
    const char *eq = strchr(assignment, '=');
    if (!eq)
        return lev_fail(err, LEV_E_PARSE, file, 0, "",
                        "expected section.key=value, got '%.200s'", assignment);
    const char *s = assignment, *e = eq;
    while (s < e && isspace((unsigned char)*s))
        s++;
    while (e > s && isspace((unsigned char)e[-1]))
        e--;
    char name[128];
    size_t n = (size_t)(e - s);
    if (n == 0 || n >= sizeof name)
        return lev_fail(err, LEV_E_PARSE, file, 0, "",
                        "expected section.key=value, got '%.200s'", assignment);
    memcpy(name, s, n);
    name[n] = '\0';
    char *dot = strchr(name, '.');
    if (!dot) {
        for (int k = 0; k < K_COUNT; k++)
            if (strcmp(vt_keys[k].key, name) == 0)
                return lev_fail(err, LEV_E_UNKNOWN, file, 0, name,
                                "the key needs its section: did you mean "
                                "%s.%s=...?",
                                vt_section_names[vt_keys[k].sect], name);
        return lev_fail(err, LEV_E_PARSE, file, 0, name,
                        "expected section.key=value (e.g. "
                        "vehicle.mass_kg=900)");
    }
    *dot = '\0';
    const char *keyname = dot + 1;

    lev_vehicle_derived der;
    memset(&der, 0, sizeof der);
    ctx *c = ctx_new(v, file, &der, err);
    if (!c)
        return lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
    c->set_mode = 1;
    int st = LEV_OK;
    int sect = vt_find_section(name);
    int key = -1;
    if (sect < 0) {
        st = vt_unknown_section(c, 0, name);
    } else if ((key = vt_find_key(sect, keyname)) < 0) {
        st = vt_unknown_key(c, 0, sect, keyname);
    } else {
        c->p = eq + 1;
        c->lineno = 0;
        vt_skip_blank(c);
        while (isspace((unsigned char)*c->p))
            c->p++;
        if (*c->p == '\0') {
            st = failk(c, LEV_E_PARSE, 0, key, "missing value after '='");
        } else {
            st = vt_read_value(c, key, 1);
            if (!st)
                st = vt_apply(c, key, 0);
            if (!st) {
                while (isspace((unsigned char)*c->p))
                    c->p++;
                if (*c->p)
                    st = failk(c, LEV_E_PARSE, 0, key,
                               "unexpected text after the value: '%.40s'",
                               c->p);
            }
        }
    }
    if (!st)
        st = finish(c);
    if (!st)
        memcpy(v, &c->work, sizeof *v);
    free(c);
    return st;
}
