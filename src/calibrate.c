/* Calibration (thesis 4.3): vehicle parameters given as "section.key" with
 * value lists (a grid) or bounds (a fit), the objective over many trips,
 * a bounded Nelder-Mead, and a reproducible train/test split by trip.
 * docs/validation.md. */
#include "internal.h"
#include "levsim/validate.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ */
/* Parameters                                                           */
/* ------------------------------------------------------------------ */

/* Tables and numbers that .scale and .loss_scale act on. */
enum {
    T_BATT_R = 0,
    T_BATT_OCV,
    T_MOTOR_EFF,
    T_MOTOR_TORQUE,
    T_GEARBOX_EFF,
    T_INVERTER_EFF,
    T_FD_EFF,
    T_COUNT
};

static const struct {
    const char *key;
    int efficiency; /* takes .loss_scale */
} TARGETS[T_COUNT] = {
    {"battery.r_ohm", 0},      {"battery.ocv_V", 0},
    {"motor.eff", 1},          {"motor.torque_peak_Nm", 0},
    {"gearbox.eff", 1},        {"inverter.eff", 1},
    {"driveline.final_drive_eff", 1},
};

static const char *const OP_SUFFIX[] = {"", ".scale", ".loss_scale"};

/* x * value or 1 - x (1 - value) */
static double scaled(double value, int op, double x)
{
    return op == LEV_PARAM_LOSS_SCALE ? 1.0 - x * (1.0 - value) : value * x;
}

static void apply_scale(lev_vehicle *v, int target, int op, double x)
{
    switch (target) {
    case T_BATT_R:
        for (int i = 0; i < v->battery_r.n; i++)
            v->battery_r.y[i] = scaled(v->battery_r.y[i], op, x);
        break;
    case T_BATT_OCV:
        for (int i = 0; i < v->battery_ocv.n; i++)
            v->battery_ocv.y[i] = scaled(v->battery_ocv.y[i], op, x);
        break;
    case T_MOTOR_EFF:
        for (int i = 0; i < v->motor_eff.nx * v->motor_eff.ny; i++)
            v->motor_eff.z[i] = scaled(v->motor_eff.z[i], op, x);
        break;
    case T_MOTOR_TORQUE:
        for (int i = 0; i < v->motor_peak_torque.n; i++)
            v->motor_peak_torque.y[i] = scaled(v->motor_peak_torque.y[i], op, x);
        v->motor_peak_torque_Nm = scaled(v->motor_peak_torque_Nm, op, x);
        break;
    case T_GEARBOX_EFF:
        for (int i = 0; i < v->gearbox_eff.n; i++)
            v->gearbox_eff.y[i] = scaled(v->gearbox_eff.y[i], op, x);
        break;
    case T_INVERTER_EFF:
        v->inverter_eff = scaled(v->inverter_eff, op, x);
        break;
    case T_FD_EFF:
        v->final_drive_eff = scaled(v->final_drive_eff, op, x);
        break;
    default:
        break;
    }
}

/* Applies one parameter value to v. */
static int apply_one(lev_vehicle *v, const lev_param *p, double x,
                     lev_error *err)
{
    if (!isfinite(x))
        return lev_fail(err, LEV_E_INVALID, "", 0, p->key,
                        "value %g is not a finite number", x);
    if (p->op == LEV_PARAM_SET)
        return lev_vehicle_set_number(v, p->key, x, err);
    if (p->op == LEV_PARAM_LOSS_SCALE && !(x >= 0.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, p->key,
                        "a loss scale must be >= 0, got %g", x);
    if (p->op == LEV_PARAM_SCALE && !(x > 0.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, p->key,
                        "a scale must be > 0, got %g", x);
    apply_scale(v, p->target, p->op, x);
    return LEV_OK;
}

int lev_param_apply(const lev_vehicle *base, const lev_param_set *s,
                    const double *x, lev_vehicle *out, lev_error *err)
{
    *out = *base;
    for (int k = 0; k < s->n; k++) {
        int rc = apply_one(out, &s->p[k], x[k], err);
        if (rc)
            return rc;
    }
    return lev_vehicle_check(out, "parameters", err);
}

/* Rewrites an error of lev_vehicle_set or of the checks so that it names
 * the option the parameter came from. */
static int param_fail(lev_error *err, int rc, const char *source,
                      const char *key, const char *what)
{
    if (!err)
        return rc;
    lev_error inner = *err;
    const char *msg = inner.message;
    /* drop the "--set: " or "parameters: " source the message starts with */
    const char *colon = strstr(msg, ": ");
    if (colon && (strncmp(msg, "--set", 5) == 0 ||
                  strncmp(msg, "parameters", 10) == 0))
        msg = colon + 2;
    /* and the key, when it is the parameter's own (it is named already) */
    size_t kl = strlen(key);
    if (strncmp(msg, key, kl) == 0 && strncmp(msg + kl, ": ", 2) == 0)
        msg += kl + 2;
    return lev_fail(err, rc, source, 0, key, "%s%s%s", what ? what : "",
                    what ? ": " : "", msg);
}

/* Splits "KEY=REST": the key (checked against the known suffixes and
 * targets) into p, REST returned. */
static int parse_key(const char *spec, lev_param *p, const char *source,
                     const char **rest, lev_error *err)
{
    memset(p, 0, sizeof *p);
    const char *eq = spec ? strchr(spec, '=') : NULL;
    if (!eq)
        return lev_fail(err, LEV_E_PARSE, source, 0, "",
                        "'%s' is not KEY=VALUES (e.g. "
                        "vehicle.rolling_coef=0.002,0.004)",
                        spec ? spec : "");
    size_t len = (size_t)(eq - spec);
    while (len && (spec[len - 1] == ' ' || spec[len - 1] == '\t'))
        len--;
    if (len == 0)
        return lev_fail(err, LEV_E_PARSE, source, 0, "",
                        "'%s': no parameter name before '='", spec);
    if (len >= sizeof p->key)
        return lev_fail(err, LEV_E_INVALID, source, 0, "",
                        "parameter name of %zu characters: at most %zu", len,
                        sizeof p->key - 1);
    memcpy(p->key, spec, len);
    p->key[len] = '\0';
    *rest = eq + 1;
    p->op = LEV_PARAM_SET;
    for (int op = LEV_PARAM_SCALE; op <= LEV_PARAM_LOSS_SCALE; op++) {
        size_t sl = strlen(OP_SUFFIX[op]);
        if (len > sl && strcmp(p->key + len - sl, OP_SUFFIX[op]) == 0) {
            p->op = op;
            char base[LEV_PARAM_KEY_MAX];
            memcpy(base, p->key, len - sl);
            base[len - sl] = '\0';
            p->target = -1;
            for (int t = 0; t < T_COUNT; t++)
                if (strcmp(base, TARGETS[t].key) == 0 &&
                    (op == LEV_PARAM_SCALE || TARGETS[t].efficiency))
                    p->target = t;
            if (p->target < 0) {
                char list[512];
                size_t used = 0;
                list[0] = '\0';
                for (int t = 0; t < T_COUNT; t++)
                    if (op == LEV_PARAM_SCALE || TARGETS[t].efficiency)
                        used += (size_t)snprintf(list + used, sizeof list - used,
                                                 "%s%s%s", used ? ", " : "",
                                                 TARGETS[t].key, OP_SUFFIX[op]);
                return lev_fail(err, LEV_E_UNKNOWN, source, 0, p->key,
                                "unknown parameter '%s': %s works on %s",
                                p->key, OP_SUFFIX[op], list);
            }
            break;
        }
    }
    return LEV_OK;
}

static int parse_number(const char *b, const char *e, double *x)
{
    while (b < e && (*b == ' ' || *b == '\t'))
        b++;
    while (e > b && (e[-1] == ' ' || e[-1] == '\t'))
        e--;
    if (b == e || e - b > 63)
        return -1;
    char buf[64];
    memcpy(buf, b, (size_t)(e - b));
    buf[e - b] = '\0';
    double v = 0.0;
    if (lev_scan_double(buf, (size_t)(e - b), &v))
        return -1;
    *x = v;
    return 0;
}

/* Checks that the key is new, that the set has room and that every value
 * in vals gives a vehicle the checks accept. */
static int check_values(const lev_param_set *s, const lev_param *p,
                        const double *vals, size_t n, const lev_vehicle *base,
                        const char *source, lev_error *err)
{
    for (int k = 0; k < s->n; k++)
        if (strcmp(s->p[k].key, p->key) == 0)
            return lev_fail(err, LEV_E_INVALID, source, 0, p->key,
                            "parameter '%s' is given twice", p->key);
    if (s->n >= LEV_PARAMS_MAX)
        return lev_fail(err, LEV_E_RANGE, source, 0, p->key,
                        "at most %d parameters", LEV_PARAMS_MAX);
    /* a vehicle is 150 KB: on the heap, not on a caller's stack */
    lev_vehicle *v = malloc(sizeof *v);
    if (!v)
        return lev_fail(err, LEV_E_NOMEM, source, 0, p->key, "out of memory");
    for (size_t i = 0; i < n; i++) {
        *v = *base;
        int rc = apply_one(v, p, vals[i], err);
        if (!rc)
            rc = lev_vehicle_check(v, "parameters", err);
        if (rc) {
            free(v);
            char what[96];
            snprintf(what, sizeof what, "value %.10g", vals[i]);
            return param_fail(err, rc, source, p->key,
                              rc == LEV_E_UNKNOWN ? NULL : what);
        }
    }
    free(v);
    return LEV_OK;
}

int lev_param_add_grid(lev_param_set *s, const char *spec,
                       const lev_vehicle *base, const char *source,
                       lev_error *err)
{
    lev_param p;
    const char *rest;
    if (!source)
        source = "parameter";
    int rc = parse_key(spec, &p, source, &rest, err);
    if (rc)
        return rc;
    const char *end = rest + strlen(rest);
    const char *c1 = strchr(rest, ':');
    if (c1 && !strchr(rest, ',')) {
        const char *c2 = strchr(c1 + 1, ':');
        double lo, hi, nv;
        if (!c2 || strchr(c2 + 1, ':') || parse_number(rest, c1, &lo) ||
            parse_number(c1 + 1, c2, &hi) || parse_number(c2 + 1, end, &nv))
            return lev_fail(err, LEV_E_PARSE, source, 0, p.key,
                            "'%s' is not a range LO:HI:N of numbers (or give "
                            "a list V1,V2,...)",
                            rest);
        if (nv != floor(nv) || nv < 1.0)
            return lev_fail(err, LEV_E_INVALID, source, 0, p.key,
                            "range '%s' has no values: N must be a whole "
                            "number >= 1",
                            rest);
        if (lo > hi)
            return lev_fail(err, LEV_E_INVALID, source, 0, p.key,
                            "range '%s' is empty: LO %g is above HI %g", rest,
                            lo, hi);
        if (nv == 1.0 && lo != hi)
            return lev_fail(err, LEV_E_INVALID, source, 0, p.key,
                            "range '%s': one value from %g to %g is "
                            "ambiguous (give N >= 2, or one value)",
                            rest, lo, hi);
        if (nv > LEV_PARAM_VALUES_MAX)
            return lev_fail(err, LEV_E_RANGE, source, 0, p.key,
                            "range '%s' has %g values: at most %d", rest, nv,
                            LEV_PARAM_VALUES_MAX);
        p.nvalues = (size_t)nv;
        for (size_t i = 0; i < p.nvalues; i++)
            p.values[i] = p.nvalues == 1
                              ? lo
                              : lo + (hi - lo) * (double)i /
                                         (double)(p.nvalues - 1);
    } else {
        const char *b = rest;
        int any = 0;
        for (const char *q = rest; *q; q++)
            if (*q != ' ' && *q != '\t')
                any = 1;
        if (!any)
            return lev_fail(err, LEV_E_INVALID, source, 0, p.key,
                            "parameter '%s' has no values: give a list "
                            "V1,V2,... or a range LO:HI:N",
                            p.key);
        while (1) {
            const char *comma = strchr(b, ',');
            const char *e = comma ? comma : end;
            if (p.nvalues >= LEV_PARAM_VALUES_MAX)
                return lev_fail(err, LEV_E_RANGE, source, 0, p.key,
                                "more than %d values", LEV_PARAM_VALUES_MAX);
            if (parse_number(b, e, &p.values[p.nvalues]))
                return lev_fail(err, LEV_E_PARSE, source, 0, p.key,
                                "'%.*s' is not a number (value %zu of '%s')",
                                (int)(e - b), b, p.nvalues + 1, rest);
            p.nvalues++;
            if (!comma)
                break;
            b = comma + 1;
        }
    }
    rc = check_values(s, &p, p.values, p.nvalues, base, source, err);
    if (rc)
        return rc;
    size_t total = lev_grid_size(s);
    if (s->n && total > LEV_GRID_MAX / p.nvalues)
        return lev_fail(err, LEV_E_RANGE, source, 0, p.key,
                        "the grid would have more than %d combinations",
                        LEV_GRID_MAX);
    p.lo = p.values[0];
    p.hi = p.values[0];
    for (size_t i = 0; i < p.nvalues; i++) {
        p.lo = fmin(p.lo, p.values[i]);
        p.hi = fmax(p.hi, p.values[i]);
    }
    p.start = p.values[0];
    s->p[s->n++] = p;
    return LEV_OK;
}

/* The base vehicle's value of the number "section.key"; 0 when the key
 * is not a number the vehicle holds. */
static int base_value(const lev_vehicle *v, const char *key, double *x)
{
    double val;
    if (lev_vehicle_get(v, key, &val, NULL) != LEV_OK || !isfinite(val))
        return 0;
    *x = val;
    return 1;
}

int lev_param_add_bounds(lev_param_set *s, const char *spec,
                         const lev_vehicle *base, const char *source,
                         lev_error *err)
{
    lev_param p;
    const char *rest;
    if (!source)
        source = "parameter";
    int rc = parse_key(spec, &p, source, &rest, err);
    if (rc)
        return rc;
    const char *end = rest + strlen(rest);
    const char *at = strchr(rest, '@');
    const char *bend = at ? at : end;
    const char *c1 = strchr(rest, ':');
    double lo, hi, start = NAN;
    int any = 0;
    for (const char *q = rest; *q; q++)
        if (*q != ' ' && *q != '\t')
            any = 1;
    if (!any)
        return lev_fail(err, LEV_E_INVALID, source, 0, p.key,
                        "parameter '%s' has no range: give LO:HI", p.key);
    if (!c1 || c1 > bend || memchr(c1 + 1, ':', (size_t)(bend - c1 - 1)) ||
        parse_number(rest, c1, &lo) || parse_number(c1 + 1, bend, &hi) ||
        (at && parse_number(at + 1, end, &start)))
        return lev_fail(err, LEV_E_PARSE, source, 0, p.key,
                        "'%s' is not a range LO:HI or LO:HI@START of numbers",
                        rest);
    if (!(lo < hi))
        return lev_fail(err, LEV_E_INVALID, source, 0, p.key,
                        "range '%s' is empty: LO must be below HI", rest);
    if (at && !(start >= lo && start <= hi))
        return lev_fail(err, LEV_E_INVALID, source, 0, p.key,
                        "start %g is outside the range %g .. %g", start, lo,
                        hi);
    double ends[2] = {lo, hi};
    rc = check_values(s, &p, ends, 2, base, source, err);
    if (rc)
        return rc;
    if (!at) {
        double b;
        if (p.op != LEV_PARAM_SET)
            b = 1.0;
        else if (!base_value(base, p.key, &b))
            b = NAN;
        start = (b >= lo && b <= hi) ? b : 0.5 * (lo + hi);
    }
    p.lo = lo;
    p.hi = hi;
    p.start = start;
    p.nvalues = 0;
    s->p[s->n++] = p;
    return LEV_OK;
}

size_t lev_grid_size(const lev_param_set *s)
{
    if (!s || s->n <= 0)
        return 0;
    size_t total = 1;
    for (int k = 0; k < s->n; k++)
        total *= s->p[k].nvalues;
    return total;
}

void lev_grid_point(const lev_param_set *s, size_t index, double *x)
{
    for (int k = s->n - 1; k >= 0; k--) {
        size_t nv = s->p[k].nvalues ? s->p[k].nvalues : 1;
        x[k] = s->p[k].nvalues ? s->p[k].values[index % nv] : s->p[k].start;
        index /= nv;
    }
}

/* ------------------------------------------------------------------ */
/* Objective over trips                                                 */
/* ------------------------------------------------------------------ */

void lev_calib_options_default(lev_calib_options *o)
{
    memset(o, 0, sizeof *o);
    o->metric = LEV_METRIC_SOC_FINAL;
    o->aggregate = LEV_AGG_RMS;
    lev_validate_options_default(&o->validate);
}

int lev_trip_error(const lev_model *m, const lev_trip *t,
                   const lev_calib_options *o, lev_step *steps,
                   double *value, lev_validation *v_out, lev_error *err)
{
    lev_validation local;
    lev_validation *v = v_out ? v_out : &local;
    *value = NAN;
    int rc = lev_validate(m, t, &o->validate, steps, v, err);
    if (rc)
        return rc;
    return lev_metric_value(v, o->metric, t, value, err);
}

int lev_calib_objective(void *problem, const double *x, double *f,
                        lev_error *err)
{
    lev_calib_problem *p = problem;
    *f = INFINITY;
    p->evaluations++;
    lev_vehicle *veh = malloc(sizeof *veh); /* 150 KB: not on the stack */
    if (!veh)
        return lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    lev_error local;
    int refused = lev_param_apply(p->base, p->params, x, veh, &local) ||
                  lev_model_init(p->model, veh, &local);
    free(veh);
    if (refused)
        return LEV_OK; /* a point the checks refuse */
    double *vals = p->per_trip ? p->per_trip : malloc(p->ntrips * sizeof *vals);
    if (!vals)
        return lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    int rc = LEV_OK, depleted = 0;
    for (size_t i = 0; i < p->ntrips; i++) {
        lev_validation v;
        rc = lev_trip_error(p->model, &p->trips[i], &p->options, p->steps,
                            &vals[i], &v, err);
        p->steps_run += v.run.steps;
        if (rc == LEV_E_DEPLETED) {
            depleted = 1;
            rc = LEV_OK;
            vals[i] = NAN;
        }
        if (rc)
            break;
    }
    if (!rc && !depleted)
        *f = lev_aggregate_values(vals, p->ntrips, p->options.aggregate);
    if (vals != p->per_trip)
        free(vals);
    return rc;
}

/* ------------------------------------------------------------------ */
/* Bounded Nelder-Mead                                                  */
/* ------------------------------------------------------------------ */

void lev_nm_options_default(lev_nm_options *o)
{
    memset(o, 0, sizeof *o);
    o->max_evals = 0; /* 200 per parameter */
    o->xtol = 1e-4;
    o->ftol = 1e-7;
    o->step = 0.1;
    o->restarts = 2;
    o->starts = 1;
}

/* Point k (>= 1) of the Halton sequence in dimension d (< LEV_PARAMS_MAX):
 * the radical inverse of k in the d-th prime base. */
static double halton(int k, int d)
{
    static const int PRIMES[LEV_PARAMS_MAX] = {2, 3, 5, 7, 11, 13, 17, 19};
    double f = 1.0, r = 0.0;
    int b = PRIMES[d];
    for (int i = k; i > 0; i /= b) {
        f /= b;
        r += f * (i % b);
    }
    return r;
}

typedef struct nm {
    const lev_param_set *s;
    lev_objective_fn fn;
    void *ctx;
    int n, evals, max_evals;
    double best_f, first_f;
    double best_u[LEV_PARAMS_MAX];
    lev_error *err;
} nm;

static double clip01(double u) { return u < 0.0 ? 0.0 : u > 1.0 ? 1.0 : u; }

/* f at the scaled point u (clipped in place); non-finite values as +inf. */
static int nm_eval(nm *w, double *u, double *f)
{
    double x[LEV_PARAMS_MAX];
    for (int k = 0; k < w->n; k++) {
        u[k] = clip01(u[k]);
        const lev_param *p = &w->s->p[k];
        x[k] = u[k] >= 1.0 ? p->hi : p->lo + u[k] * (p->hi - p->lo);
    }
    double val = INFINITY;
    int rc = w->fn(w->ctx, x, &val, w->err);
    w->evals++;
    if (rc)
        return rc;
    if (!isfinite(val))
        val = INFINITY;
    if (w->evals == 1)
        w->first_f = val;
    *f = val;
    if (val < w->best_f) {
        w->best_f = val;
        memcpy(w->best_u, u, (size_t)w->n * sizeof *u);
    }
    return LEV_OK;
}

/* One Nelder-Mead run from the simplex around u0; returns a status, sets
 * *converged. */
static int nm_run(nm *w, const double *u0, double step, double xtol,
                  double ftol, int *iterations, int *converged)
{
    const int n = w->n;
    double sx[LEV_PARAMS_MAX + 1][LEV_PARAMS_MAX];
    double fv[LEV_PARAMS_MAX + 1];
    int rc;
    *converged = 0;
    memcpy(sx[0], u0, (size_t)n * sizeof *u0);
    if ((rc = nm_eval(w, sx[0], &fv[0])))
        return rc;
    for (int i = 1; i <= n; i++) {
        memcpy(sx[i], u0, (size_t)n * sizeof *u0);
        double d = u0[i - 1] + step <= 1.0 ? step : -step;
        sx[i][i - 1] += d;
        if ((rc = nm_eval(w, sx[i], &fv[i])))
            return rc;
    }
    while (w->evals < w->max_evals) {
        /* order: insertion sort of the n + 1 vertices by f */
        for (int i = 1; i <= n; i++) {
            double fi = fv[i], xi[LEV_PARAMS_MAX];
            memcpy(xi, sx[i], (size_t)n * sizeof *xi);
            int j = i - 1;
            while (j >= 0 && fv[j] > fi) {
                fv[j + 1] = fv[j];
                memcpy(sx[j + 1], sx[j], (size_t)n * sizeof *xi);
                j--;
            }
            fv[j + 1] = fi;
            memcpy(sx[j + 1], xi, (size_t)n * sizeof *xi);
        }
        double size = 0.0;
        for (int i = 1; i <= n; i++)
            for (int k = 0; k < n; k++)
                size = fmax(size, fabs(sx[i][k] - sx[0][k]));
        if (size <= xtol && isfinite(fv[n]) && fv[n] - fv[0] <= ftol) {
            *converged = 1;
            break;
        }
        if (size <= 1e-12) { /* collapsed (e.g. against a bound) */
            *converged = isfinite(fv[0]);
            break;
        }
        (*iterations)++;
        double c[LEV_PARAMS_MAX], xr[LEV_PARAMS_MAX], xe[LEV_PARAMS_MAX],
            xc[LEV_PARAMS_MAX];
        for (int k = 0; k < n; k++) {
            c[k] = 0.0;
            for (int i = 0; i < n; i++)
                c[k] += sx[i][k];
            c[k] /= (double)n;
        }
        double fr, fe, fc;
        for (int k = 0; k < n; k++)
            xr[k] = c[k] + (c[k] - sx[n][k]);
        if ((rc = nm_eval(w, xr, &fr)))
            return rc;
        if (fr < fv[0]) {
            for (int k = 0; k < n; k++)
                xe[k] = c[k] + 2.0 * (xr[k] - c[k]);
            if ((rc = nm_eval(w, xe, &fe)))
                return rc;
            if (fe < fr) {
                memcpy(sx[n], xe, (size_t)n * sizeof *xe);
                fv[n] = fe;
            } else {
                memcpy(sx[n], xr, (size_t)n * sizeof *xr);
                fv[n] = fr;
            }
            continue;
        }
        if (fr < fv[n - 1]) {
            memcpy(sx[n], xr, (size_t)n * sizeof *xr);
            fv[n] = fr;
            continue;
        }
        int outside = fr < fv[n];
        for (int k = 0; k < n; k++)
            xc[k] = outside ? c[k] + 0.5 * (xr[k] - c[k])
                            : c[k] + 0.5 * (sx[n][k] - c[k]);
        if ((rc = nm_eval(w, xc, &fc)))
            return rc;
        if (outside ? fc <= fr : fc < fv[n]) {
            memcpy(sx[n], xc, (size_t)n * sizeof *xc);
            fv[n] = fc;
            continue;
        }
        /* shrink towards the best vertex */
        for (int i = 1; i <= n; i++) {
            for (int k = 0; k < n; k++)
                sx[i][k] = sx[0][k] + 0.5 * (sx[i][k] - sx[0][k]);
            if ((rc = nm_eval(w, sx[i], &fv[i])))
                return rc;
        }
    }
    return LEV_OK;
}

int lev_fit_nelder_mead(const lev_param_set *s, lev_objective_fn fn,
                        void *ctx, const lev_nm_options *o_in,
                        lev_fit_result *r, lev_error *err)
{
    memset(r, 0, sizeof *r);
    r->f = r->f_start = NAN;
    if (!s || s->n < 1 || !fn)
        return lev_fail(err, LEV_E_INVALID, "", 0, "parameters",
                        "a fit needs at least one parameter with bounds");
    lev_nm_options o;
    if (o_in)
        o = *o_in;
    else
        lev_nm_options_default(&o);
    if (o.max_evals <= 0)
        o.max_evals = 200 * s->n;
    if (!(o.step > 0.0 && o.step <= 1.0) || !(o.xtol > 0.0) || !(o.ftol >= 0.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, "options",
                        "Nelder-Mead options: step in (0, 1], xtol > 0, "
                        "ftol >= 0");
    for (int k = 0; k < s->n; k++)
        if (!(s->p[k].lo < s->p[k].hi))
            return lev_fail(err, LEV_E_INVALID, "", 0, s->p[k].key,
                            "parameter '%s' has no range to fit over",
                            s->p[k].key);
    nm w;
    memset(&w, 0, sizeof w);
    w.s = s;
    w.fn = fn;
    w.ctx = ctx;
    w.n = s->n;
    w.max_evals = o.max_evals;
    w.best_f = INFINITY;
    w.err = err;
    double u0[LEV_PARAMS_MAX];
    for (int k = 0; k < s->n; k++) {
        const lev_param *p = &s->p[k];
        u0[k] = clip01((p->start - p->lo) / (p->hi - p->lo));
        r->x_start[k] = p->start;
    }
    memcpy(w.best_u, u0, sizeof u0);
    if (o.starts < 1 || o.starts > 1000)
        return lev_fail(err, LEV_E_INVALID, "", 0, "starts",
                        "the number of starts must be from 1 to 1000, is %d",
                        o.starts);
    int converged = 0, rc = LEV_OK, best_conv = 0;
    double best_before = INFINITY;
    for (int start = 0; start < o.starts && !rc; start++) {
        double us[LEV_PARAMS_MAX];
        if (start == 0) {
            memcpy(us, u0, sizeof us);
        } else {
            /* each start has a budget of its own */
            w.max_evals = w.evals + o.max_evals;
            for (int k = 0; k < s->n; k++)
                us[k] = halton(start, k);
        }
        rc = nm_run(&w, us, o.step, o.xtol, o.ftol, &r->iterations, &converged);
        if (start == 0)
            r->f_start = w.first_f; /* the start point is evaluated first */
        int restarts = 0;
        while (!rc && converged && restarts < o.restarts &&
               w.evals < w.max_evals) {
            double before = w.best_f;
            double ub[LEV_PARAMS_MAX];
            memcpy(ub, w.best_u, sizeof ub);
            rc = nm_run(&w, ub, o.step, o.xtol, o.ftol, &r->iterations,
                        &converged);
            restarts++;
            r->restarts++;
            if (!(w.best_f < before - o.ftol))
                break;
        }
        if (w.best_f < best_before) {
            best_before = w.best_f;
            r->best_start = start;
            best_conv = converged;
        }
    }
    converged = best_conv;
    if (rc)
        return rc;
    r->evals = w.evals;
    r->converged = converged;
    r->f = w.best_f;
    for (int k = 0; k < s->n; k++) {
        const lev_param *p = &s->p[k];
        double u = w.best_u[k];
        r->x[k] = u >= 1.0 ? p->hi : p->lo + u * (p->hi - p->lo);
        r->at_bound[k] = u <= 1e-9 || u >= 1.0 - 1e-9;
    }
    if (!isfinite(r->f))
        return lev_fail(err, LEV_E_INVALID, "", 0, "objective",
                        "no point inside the bounds gave a finite objective "
                        "(every vehicle tried was refused or every trip "
                        "failed)");
    return LEV_OK;
}

/* ------------------------------------------------------------------ */
/* Train/test split                                                     */
/* ------------------------------------------------------------------ */

static uint64_t splitmix64(uint64_t *st)
{
    uint64_t z = (*st += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* How many of n trips a split holds out: round(n f), at least 1, at most
 * n - 1 (*k); the checks of both splits. */
static int split_size(size_t n, double test_fraction, size_t *k, lev_error *err)
{
    if (n < 2)
        return lev_fail(err, LEV_E_INVALID, "", 0, "trips",
                        "a train/test split needs at least 2 trips, got %zu",
                        n);
    if (!(test_fraction > 0.0 && test_fraction < 1.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, "test_fraction",
                        "test fraction %g is not inside (0, 1)",
                        test_fraction);
    *k = (size_t)floor((double)n * test_fraction + 0.5);
    if (*k < 1)
        *k = 1;
    if (*k > n - 1)
        *k = n - 1;
    return LEV_OK;
}

int lev_split_trips_block(size_t n, double test_fraction, unsigned char *is_test,
                          lev_error *err)
{
    size_t k;
    int rc = split_size(n, test_fraction, &k, err);
    if (rc)
        return rc;
    for (size_t i = 0; i < n; i++)
        is_test[i] = i >= n - k;
    return LEV_OK;
}

int lev_split_trips(size_t n, double test_fraction, unsigned long long seed,
                    unsigned char *is_test, lev_error *err)
{
    size_t k;
    int rc = split_size(n, test_fraction, &k, err);
    if (rc)
        return rc;
    size_t *idx = malloc(n * sizeof *idx);
    if (!idx)
        return lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    for (size_t i = 0; i < n; i++)
        idx[i] = i;
    uint64_t st = (uint64_t)seed;
    for (size_t i = n - 1; i > 0; i--) {
        size_t j = (size_t)(splitmix64(&st) % (uint64_t)(i + 1));
        size_t t = idx[i];
        idx[i] = idx[j];
        idx[j] = t;
    }
    memset(is_test, 0, n);
    for (size_t i = 0; i < k; i++)
        is_test[idx[i]] = 1;
    free(idx);
    return LEV_OK;
}
