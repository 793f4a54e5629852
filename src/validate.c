/* Validation against logged trips (thesis 4.2): a log prepared as a trip,
 * simulated from its initial SOC and compared with what was measured; the
 * error metrics and their statistics over trips.  docs/validation.md. */
#include "log_internal.h"
#include "levsim/validate.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ */
/* Trips                                                                */
/* ------------------------------------------------------------------ */

void lev_trip_options_default(lev_trip_options *o)
{
    memset(o, 0, sizeof *o);
    o->dt_s = 1.0;
    o->nfilter = 1;
    lev_filter_parse("thesis", "filter", &o->filter[0], NULL);
    o->grade = 1;
    o->grade_window_m = 100.0;
    lev_clean_options_default(&o->clean);
}

void lev_trip_free(lev_trip *t)
{
    if (!t)
        return;
    lev_cycle_free(&t->cycle);
    free(t->soc);
    free(t->current_A);
    free(t->voltage_V);
    free(t->speed_limit_mps);
    free(t->line);
    memset(t, 0, sizeof *t);
}

/* Moves quantity q of log g into *dst (NULL when absent). */
static void take(lev_log *g, int q, double **dst)
{
    *dst = g->q[q];
    g->q[q] = NULL;
}

int lev_trip_from_log(const lev_log *clean, const lev_trip_options *o_in,
                      lev_trip *out, lev_error *err)
{
    if (out)
        memset(out, 0, sizeof *out);
    if (!clean || !out || !clean->q[LEV_LOG_TIME] || !clean->q[LEV_LOG_SPEED])
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_trip_from_log: a log with time and speed and a "
                        "trip are needed");
    lev_trip_options o;
    if (o_in)
        o = *o_in;
    else
        lev_trip_options_default(&o);
    const char *file = clean->file[0] ? clean->file : clean->name;
    if (o.nfilter < 0 || o.nfilter > LEV_TRIP_FILTERS_MAX)
        return lev_fail(err, LEV_E_INVALID, file, 0, "filter",
                        "%d filters: at most %d in a chain", o.nfilter,
                        LEV_TRIP_FILTERS_MAX);
    size_t nseg = clean->nseg ? clean->nseg : 1;
    if (nseg != 1)
        return lev_fail(err, LEV_E_INVALID, file, 0, "segment",
                        "the log is split into %zu parts at its gaps: a "
                        "trip is one piece (bridge the gaps, or write each "
                        "part as its own log)",
                        nseg);
    lev_log r;
    int rc = lev_log_resample(clean, 0, o.dt_s, &r, err);
    if (rc)
        return rc;
    size_t n = r.n;
    double *v = malloc(n * sizeof *v);
    double *grade = NULL;
    if (!v) {
        rc = lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
        goto fail;
    }
    if (o.nfilter > 0) {
        lev_filter_report frep;
        rc = lev_filter_profile(o.filter, o.nfilter, r.q[LEV_LOG_SPEED], n,
                                o.dt_s, v, &frep, err);
        if (rc) {
            /* name the log: the filter's message names only the filter */
            if (err && !err->file[0]) {
                lev_error inner = *err;
                const char *msg = inner.message;
                size_t fl = strlen(inner.field);
                if (fl && strncmp(msg, inner.field, fl) == 0 &&
                    strncmp(msg + fl, ": ", 2) == 0)
                    msg += fl + 2;
                rc = lev_fail(err, rc, file, 0, inner.field, "%s", msg);
            }
            goto fail;
        }
    } else {
        memcpy(v, r.q[LEV_LOG_SPEED], n * sizeof *v);
    }
    if (o.grade && r.q[LEV_LOG_ALT]) {
        grade = malloc(n * sizeof *grade);
        if (!grade) {
            rc = lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
            goto fail;
        }
        rc = lev_log_grade(&r, 0, o.grade_window_m, grade, err);
        if (rc)
            goto fail;
    }
    memcpy(r.q[LEV_LOG_SPEED], v, n * sizeof *v);
    rc = lev_log_to_cycle(&r, o.dt_s, grade, &out->cycle, err);
    if (rc)
        goto fail;
    snprintf(out->name, sizeof out->name, "%s", clean->name);
    snprintf(out->file, sizeof out->file, "%s", file);
    snprintf(out->cycle.name, sizeof out->cycle.name, "%s", clean->name);
    take(&r, LEV_LOG_SOC, &out->soc);
    take(&r, LEV_LOG_CURRENT, &out->current_A);
    take(&r, LEV_LOG_VOLTAGE, &out->voltage_V);
    take(&r, LEV_LOG_LIMIT, &out->speed_limit_mps);
    for (int q = 0; q < LEV_LOG_QTY_COUNT; q++)
        out->dropped_line[q] = clean->empty_dropped[q] ? clean->empty_line[q] : 0;
    if (clean->q[LEV_LOG_MASS]) {
        /* a payload logged per row is one figure per trip: its median */
        double *w = malloc(clean->n * sizeof *w);
        if (!w) {
            rc = lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
            goto fail;
        }
        memcpy(w, clean->q[LEV_LOG_MASS], clean->n * sizeof *w);
        out->mass_kg = lev_sort_median(w, clean->n);
        free(w);
    }
    out->line = r.line;
    r.line = NULL;
    out->rows = clean->n;
    free(v);
    free(grade);
    lev_log_free(&r);
    return LEV_OK;

fail:
    free(v);
    free(grade);
    lev_log_free(&r);
    lev_trip_free(out);
    return rc;
}

int lev_trip_load(const char *path, const lev_log_mapping *mapping,
                  const lev_trip_options *o_in, lev_trip *out, lev_error *err)
{
    if (out)
        memset(out, 0, sizeof *out);
    if (!path || !out)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_trip_load: a path and a trip are needed");
    lev_trip_options o;
    if (o_in)
        o = *o_in;
    else
        lev_trip_options_default(&o);
    lev_log raw, clean;
    lev_clean_report rep;
    memset(&clean, 0, sizeof clean);
    memset(&rep, 0, sizeof rep);
    int rc = lev_log_load(path, mapping, &raw, err);
    if (!rc)
        rc = lev_log_clean(&raw, &o.clean, &clean, &rep, err);
    if (!rc)
        rc = lev_trip_from_log(&clean, &o, out, err);
    if (!rc) {
        out->gaps = rep.count[LEV_CLEAN_GAP];
        out->gap_total_s = rep.gap_total_s;
    }
    lev_clean_report_free(&rep);
    lev_log_free(&clean);
    lev_log_free(&raw);
    return rc;
}

int lev_trip_cycle_load(const char *log_path, const char *mapping_path,
                        lev_cycle *out, lev_error *err)
{
    if (out)
        memset(out, 0, sizeof *out);
    if (!log_path || !out)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_trip_cycle_load: a log path and a cycle are needed");
    lev_log_mapping m;
    lev_log_mapping_init(&m);
    int rc = mapping_path ? lev_log_mapping_load(mapping_path, &m, err) : LEV_OK;
    if (rc)
        return rc;
    lev_trip *t = malloc(sizeof *t);
    if (!t)
        return lev_fail(err, LEV_E_NOMEM, log_path, 0, "", "out of memory");
    rc = lev_trip_load(log_path, &m, NULL, t, err);
    if (!rc) {
        *out = t->cycle; /* the trip's arrays move to the caller */
        memset(&t->cycle, 0, sizeof t->cycle);
        snprintf(out->name, sizeof out->name, "%s", t->name);
    }
    lev_trip_free(t);
    free(t);
    return rc;
}

/* ------------------------------------------------------------------ */
/* Validation                                                           */
/* ------------------------------------------------------------------ */

void lev_validate_options_default(lev_validate_options *o)
{
    memset(o, 0, sizeof *o);
    o->soc0_source = LEV_SOC0_AUTO;
    o->soc0 = 1.0;
    lev_run_options_default(&o->run);
    /* a trip the model would not finish is still compared to the end: the
     * SOC goes on below the floor, run.depleted says so */
    o->run.stop_on_depletion = 0;
}

/* (internal.h) */
double lev_soc_from_voltage(const lev_vehicle *veh, double u, double i,
                               int *outside, double *u_lo, double *u_hi)
{
    double lo = 0.0, hi = 1.0;
    *u_lo = lev_table1_eval(&veh->battery_ocv, lo, NULL) -
            i * lev_table1_eval(&veh->battery_r, lo, NULL);
    *u_hi = lev_table1_eval(&veh->battery_ocv, hi, NULL) -
            i * lev_table1_eval(&veh->battery_r, hi, NULL);
    *outside = 0;
    if (*u_lo - u >= 0.0) {
        *outside = -1;
        return 0.0;
    }
    if (*u_hi - u <= 0.0) {
        *outside = 1;
        return 1.0;
    }
    for (int k = 0; k < 60; k++) {
        double mid = 0.5 * (lo + hi);
        double g = lev_table1_eval(&veh->battery_ocv, mid, NULL) -
                   i * lev_table1_eval(&veh->battery_r, mid, NULL) - u;
        if (g < 0.0)
            lo = mid;
        else
            hi = mid;
    }
    return 0.5 * (lo + hi);
}

static void set_nan(lev_validation *v)
{
    double *soc_fields[] = {
        &v->soc_meas_first, &v->soc_meas_last, &v->soc_final_error,
        &v->dsoc_meas, &v->dsoc_error_pct, &v->soc_rms_error,
        &v->soc_max_error, &v->soc_reg_intercept, &v->soc_reg_slope_per_s,
        &v->soc_reg_r2, &v->soc_reg_last, &v->dsoc_reg,
        &v->soc_reg_rms_error, &v->e_meas_J, &v->e_meas_pos_J,
        &v->e_meas_neg_J, &v->energy_error_pct, &v->wh_per_km_meas,
        &v->charge_meas_Ah, &v->current_rms_error_A,
        &v->current_mean_error_A, &v->current_meas_rms_A};
    for (size_t k = 0; k < sizeof soc_fields / sizeof *soc_fields; k++)
        *soc_fields[k] = NAN;
}

/* Least-squares line y = a + b t over t_i = i dt (i < n), with r^2. */
static void regression(const double *y, size_t n, double dt, double *a,
                       double *b, double *r2)
{
    double st = 0.0, sy = 0.0;
    for (size_t i = 0; i < n; i++) {
        st += (double)i * dt;
        sy += y[i];
    }
    double mt = st / (double)n, my = sy / (double)n;
    double stt = 0.0, sty = 0.0, syy = 0.0;
    for (size_t i = 0; i < n; i++) {
        double dt_i = (double)i * dt - mt, dy = y[i] - my;
        stt += dt_i * dt_i;
        sty += dt_i * dy;
        syy += dy * dy;
    }
    *b = stt > 0.0 ? sty / stt : 0.0;
    *a = my - *b * mt;
    *r2 = (stt > 0.0 && syy > 0.0) ? (sty * sty) / (stt * syy) : NAN;
}

static void compare_soc(const lev_trip *t, const lev_step *steps, size_t ns,
                        lev_validation *v)
{
    size_t n = t->cycle.n;
    double dt = t->cycle.dt_s;
    const double *soc = t->soc;
    v->soc_meas_first = soc[0];
    v->soc_meas_last = soc[ns - 1];
    v->soc_final_error = v->soc_sim_last - v->soc_meas_last;
    v->dsoc_meas = soc[0] - soc[ns - 1];
    v->dsoc_error_pct = v->dsoc_meas != 0.0
                            ? 100.0 * (v->dsoc_sim - v->dsoc_meas) / v->dsoc_meas
                            : NAN;
    regression(soc, n, dt, &v->soc_reg_intercept, &v->soc_reg_slope_per_s,
               &v->soc_reg_r2);
    double t_end = (double)(ns - 1) * dt;
    v->soc_reg_last = v->soc_reg_intercept + v->soc_reg_slope_per_s * t_end;
    v->dsoc_reg = -v->soc_reg_slope_per_s * t_end;
    double sq = 0.0, sq_reg = 0.0, mx = 0.0;
    for (size_t i = 0; i < ns; i++) {
        double e = steps[i].soc - soc[i];
        double line = v->soc_reg_intercept + v->soc_reg_slope_per_s * (double)i * dt;
        double er = steps[i].soc - line;
        sq += e * e;
        sq_reg += er * er;
        mx = fabs(e) > mx ? fabs(e) : mx;
    }
    v->soc_rms_error = sqrt(sq / (double)ns);
    v->soc_reg_rms_error = sqrt(sq_reg / (double)ns);
    v->soc_max_error = mx;
}

int lev_driving_state(double v_prev_mps, double v_mps, double dt_s)
{
    if (v_prev_mps < 0.1 && v_mps < 0.1)
        return LEV_STATE_STANDSTILL;
    double a = (v_mps - v_prev_mps) / dt_s;
    return a > 0.1 ? LEV_STATE_ACCELERATING
                   : a < -0.1 ? LEV_STATE_BRAKING : LEV_STATE_CRUISING;
}

static void compare_power(const lev_trip *t, const lev_step *steps, size_t ns,
                          lev_validation *v)
{
    for (int k = 0; k < LEV_STATE_COUNT; k++) {
        v->e_state_meas_J[k] = v->e_state_sim_J[k] = 0.0;
        v->n_state[k] = 0;
    }
    double dt = t->cycle.dt_s;
    const double *i_a = t->current_A, *u = t->voltage_V;
    double pos = 0.0, neg = 0.0, ah = 0.0, sq = 0.0, sum_e = 0.0, sq_m = 0.0;
    for (size_t i = 1; i < ns; i++) {
        double p = i_a[i] * u[i];
        if (p > 0.0)
            pos += p;
        else
            neg += p;
        const double *sp = t->cycle.speed_mps;
        int k = lev_driving_state(sp[i - 1], sp[i], dt);
        v->e_state_meas_J[k] += p * dt;
        v->e_state_sim_J[k] += steps[i].p_battery_W * dt;
        v->n_state[k]++;
        ah += i_a[i];
        double e = steps[i].current_A - i_a[i];
        sq += e * e;
        sum_e += e;
        sq_m += i_a[i] * i_a[i];
    }
    v->e_meas_pos_J = pos * dt;
    v->e_meas_neg_J = neg * dt;
    v->e_meas_J = (pos + neg) * dt;
    v->energy_error_pct = v->e_meas_J != 0.0
                              ? 100.0 * (v->e_sim_J - v->e_meas_J) / fabs(v->e_meas_J)
                              : NAN;
    v->wh_per_km_meas = v->distance_m > 0.0
                            ? v->e_meas_J / 3600.0 / (v->distance_m / 1000.0)
                            : NAN;
    v->charge_meas_Ah = ah * dt / 3600.0;
    size_t m = ns > 1 ? ns - 1 : 1;
    v->current_rms_error_A = sqrt(sq / (double)m);
    v->current_mean_error_A = sum_e / (double)m;
    v->current_meas_rms_A = sqrt(sq_m / (double)m);
}

static int validate_with(const lev_model *m, const lev_trip *t,
                         const lev_validate_options *o_in, lev_step *steps,
                         lev_validation *v, lev_error *err);

int lev_validate(const lev_model *m, const lev_trip *t,
                 const lev_validate_options *o_in, lev_step *steps,
                 lev_validation *v, lev_error *err)
{
    if (!m || !t || !(t->mass_kg > 0.0) || t->mass_kg == m->veh.mass_kg)
        return validate_with(m, t, o_in, steps, v, err);
    /* the trip's own mass (a logged payload): the vehicle at that mass */
    if (v)
        memset(v, 0, sizeof *v);
    lev_model *mm = malloc(sizeof *mm);
    lev_vehicle *veh = malloc(sizeof *veh);
    int rc = LEV_E_NOMEM;
    if (!mm || !veh) {
        lev_fail(err, rc, t->file, 0, "", "out of memory");
    } else {
        *veh = m->veh;
        /* a coast-down's A is rolling resistance, in proportion to the
         * mass it was measured at */
        if (veh->road_load_abc)
            veh->road_A_N *= t->mass_kg / veh->mass_kg;
        veh->mass_kg = t->mass_kg;
        rc = lev_model_init(mm, veh, err);
        if (!rc)
            rc = validate_with(mm, t, o_in, steps, v, err);
    }
    free(veh);
    free(mm);
    return rc;
}

static int validate_with(const lev_model *m, const lev_trip *t,
                         const lev_validate_options *o_in, lev_step *steps,
                         lev_validation *v, lev_error *err)
{
    if (v)
        memset(v, 0, sizeof *v);
    if (!m || !t || !v)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_validate: a model, a trip and a result are "
                        "needed");
    const char *file = t->file[0] ? t->file : t->name;
    if (t->cycle.n < 2 || !t->cycle.speed_mps)
        return lev_fail(err, LEV_E_INVALID, file, 0, "trip",
                        "the trip has %zu samples: at least 2 are needed",
                        t->cycle.n);
    lev_validate_options o;
    if (o_in)
        o = *o_in;
    else
        lev_validate_options_default(&o);
    set_nan(v);
    size_t n = t->cycle.n;
    v->n = n;
    v->duration_s = (double)(n - 1) * t->cycle.dt_s;
    v->distance_m = lev_cycle_distance_m(&t->cycle);
    v->has_soc = t->soc != NULL;
    v->has_power = t->current_A && t->voltage_V;

    int src = o.soc0_source;
    if (src == LEV_SOC0_AUTO)
        src = t->soc ? LEV_SOC0_LOG
              : t->voltage_V ? LEV_SOC0_VOLTAGE
              /* a SOC column it had to drop: nothing to start from but it */
              : t->dropped_line[LEV_LOG_SOC] ? LEV_SOC0_LOG : LEV_SOC0_GIVEN;
    double soc0;
    switch (src) {
    case LEV_SOC0_LOG:
        if (!t->soc && t->dropped_line[LEV_LOG_SOC])
            return lev_fail(err, LEV_E_INVALID, file, t->dropped_line[LEV_LOG_SOC],
                            "soc",
                            "the SOC column has more than %d empty fields in "
                            "a row from here (or at an end of the log), so "
                            "the initial SOC cannot come from it: fill them, "
                            "or start from the voltage or a given SOC",
                            LEV_LOG_EMPTY_BRIDGE_MAX);
        if (!t->soc)
            return lev_fail(err, LEV_E_INVALID, file, 0, "soc",
                            "the log has no SOC column: the initial SOC "
                            "cannot come from it (map one, or start from "
                            "the voltage or a given SOC)");
        soc0 = t->soc[0];
        break;
    case LEV_SOC0_VOLTAGE:
        if (!t->voltage_V)
            return lev_fail(err, LEV_E_INVALID, file, 0, "voltage",
                            "the log has no battery voltage: the initial "
                            "SOC cannot come from it");
    {
        int outside;
        double i0 = t->current_A ? t->current_A[0] : 0.0, u_lo, u_hi;
        soc0 = lev_soc_from_voltage(&m->veh, t->voltage_V[0], i0, &outside, &u_lo,
                                &u_hi);
        if (outside)
            return lev_fail(err, LEV_E_INVALID, file, t->line ? t->line[0] : 0,
                            "voltage",
                            "the first battery voltage, %g V at %g A, lies %s "
                            "what the vehicle's OCV table gives (%g to %g V "
                            "at that current): its pack does not match this "
                            "battery; give the initial SOC (--soc0) or the "
                            "pack's battery.ocv_V",
                            t->voltage_V[0], i0 + 0.0 /* no -0 */,
                            outside < 0 ? "below" : "above",
                            u_lo, u_hi);
        break;
    }
    case LEV_SOC0_GIVEN:
        soc0 = o.soc0;
        break;
    default:
        return lev_fail(err, LEV_E_INVALID, file, 0, "soc0_source",
                        "unknown initial SOC source %d", o.soc0_source);
    }
    v->soc0_source = src;
    v->soc0 = soc0;
    if (!(isfinite(soc0) && soc0 > m->veh.soc_min && soc0 <= 1.0))
        return lev_fail(err, LEV_E_INVALID, file, t->line ? t->line[0] : 0,
                        src == LEV_SOC0_LOG ? "soc" : "soc0",
                        "initial SOC %g is not above the vehicle's floor %g "
                        "and at most 1: the trip cannot be simulated from it",
                        soc0, m->veh.soc_min);

    lev_step *buf = steps;
    if (!buf && !(buf = malloc(n * sizeof *buf)))
        return lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
    o.run.soc0 = soc0;
    lev_error run_err;
    lev_error_clear(&run_err);
    int rc = lev_run(m, &t->cycle, &o.run, buf, &v->run, &run_err);
    if (rc && rc != LEV_E_DEPLETED) {
        if (buf != steps)
            free(buf);
        return lev_fail(err, rc, file, 0, run_err.field, "%s",
                        run_err.message);
    }
    size_t ns = v->run.steps;
    if (ns < 1)
        ns = 1;
    /* lev_run keeps the last depleted step when it goes on: the first */
    for (size_t i = 0; v->run.depleted && i < ns; i++)
        if (buf[i].flags & LEV_F_DEPLETED) {
            v->run.depleted_time_s = buf[i].time_s;
            break;
        }
    v->soc_sim_last = buf[ns - 1].soc;
    v->dsoc_sim = soc0 - v->soc_sim_last;
    v->e_sim_J = v->run.e_battery_J;
    v->wh_per_km_sim = v->distance_m > 0.0
                           ? v->e_sim_J / 3600.0 / (v->distance_m / 1000.0)
                           : NAN;
    v->charge_sim_Ah = v->run.charge_Ah;
    if (t->soc)
        compare_soc(t, buf, ns, v);
    if (v->has_power)
        compare_power(t, buf, ns, v);
    if (buf != steps)
        free(buf);
    if (rc == LEV_E_DEPLETED)
        return lev_fail(err, rc, file, 0, "soc",
                        "the simulated battery reached its floor: %s",
                        run_err.message);
    return LEV_OK;
}

/* ------------------------------------------------------------------ */
/* Metrics                                                              */
/* ------------------------------------------------------------------ */

static const char *const METRIC_NAMES[LEV_METRIC_COUNT] = {
    "soc-final", "dsoc", "soc-rms", "energy", "current-rms"};
static const char *const METRIC_UNITS[LEV_METRIC_COUNT] = {
    "% points", "%", "% points", "%", "A"};

const char *lev_metric_name(int metric)
{
    return metric >= 0 && metric < LEV_METRIC_COUNT ? METRIC_NAMES[metric]
                                                    : NULL;
}

const char *lev_metric_unit(int metric)
{
    return metric >= 0 && metric < LEV_METRIC_COUNT ? METRIC_UNITS[metric]
                                                    : NULL;
}

int lev_metric_parse(const char *name, int *metric, lev_error *err)
{
    for (int k = 0; name && k < LEV_METRIC_COUNT; k++)
        if (strcmp(name, METRIC_NAMES[k]) == 0) {
            *metric = k;
            return LEV_OK;
        }
    return lev_fail(err, LEV_E_UNKNOWN, "", 0, "metric",
                    "unknown metric '%s' (metrics: soc-final, dsoc, soc-rms, "
                    "energy, current-rms)",
                    name ? name : "");
}

int lev_metric_value(const lev_validation *v, int metric, const lev_trip *t,
                     double *value, lev_error *err)
{
    const char *file = t ? (t->file[0] ? t->file : t->name) : "";
    *value = NAN;
    int need_soc = metric == LEV_METRIC_SOC_FINAL || metric == LEV_METRIC_DSOC ||
                   metric == LEV_METRIC_SOC_RMS;
    if (metric < 0 || metric >= LEV_METRIC_COUNT)
        return lev_fail(err, LEV_E_INVALID, file, 0, "metric",
                        "unknown metric %d", metric);
    for (int k = 0; t && k < 3; k++) {
        static const int Q[3] = {LEV_LOG_SOC, LEV_LOG_CURRENT, LEV_LOG_VOLTAGE};
        int q = Q[k];
        if ((q == LEV_LOG_SOC) == need_soc && t->dropped_line[q] &&
            !(q == LEV_LOG_SOC ? v->has_soc : v->has_power))
            return lev_fail(err, LEV_E_INVALID, file, t->dropped_line[q],
                            lev_log_qty_name(q),
                            "the %s column has more than %d empty fields in a "
                            "row from here (or at an end of the log): the "
                            "metric %s needs it; fill them, or cut the log",
                            lev_log_qty_name(q), LEV_LOG_EMPTY_BRIDGE_MAX,
                            METRIC_NAMES[metric]);
    }
    if (need_soc && !v->has_soc)
        return lev_fail(err, LEV_E_INVALID, file, 0, "soc",
                        "the log has no SOC: the metric %s compares the "
                        "simulated SOC with a measured one (map a SOC "
                        "column, or use the metric energy on a log with "
                        "current and voltage)",
                        METRIC_NAMES[metric]);
    if (!need_soc && !v->has_power)
        return lev_fail(err, LEV_E_INVALID, file, 0,
                        t && t->current_A ? "voltage" : "current",
                        "the log has no battery %s: the metric %s needs "
                        "the current and voltage",
                        t && t->current_A ? "voltage" : "current",
                        METRIC_NAMES[metric]);
    double x = NAN;
    switch (metric) {
    case LEV_METRIC_SOC_FINAL: x = 100.0 * v->soc_final_error; break;
    case LEV_METRIC_DSOC: x = v->dsoc_error_pct; break;
    case LEV_METRIC_SOC_RMS: x = 100.0 * v->soc_rms_error; break;
    case LEV_METRIC_ENERGY: x = v->energy_error_pct; break;
    case LEV_METRIC_CURRENT_RMS: x = v->current_rms_error_A; break;
    default: break;
    }
    if (!isfinite(x))
        return lev_fail(err, LEV_E_INVALID, file, 0, METRIC_NAMES[metric],
                        "the metric %s is not defined on this trip (%s)",
                        METRIC_NAMES[metric],
                        metric == LEV_METRIC_DSOC
                            ? "the measured SOC does not change"
                            : "the measured battery energy is 0");
    *value = x;
    return LEV_OK;
}

static const char *const AGG_NAMES[] = {"rms", "mean", "max"};

const char *lev_aggregate_name(int agg)
{
    return agg >= 0 && agg <= LEV_AGG_MAX_ABS ? AGG_NAMES[agg] : NULL;
}

int lev_aggregate_parse(const char *name, int *agg, lev_error *err)
{
    for (int k = 0; name && k <= LEV_AGG_MAX_ABS; k++)
        if (strcmp(name, AGG_NAMES[k]) == 0) {
            *agg = k;
            return LEV_OK;
        }
    return lev_fail(err, LEV_E_UNKNOWN, "", 0, "aggregate",
                    "unknown aggregate '%s' (rms, mean or max)",
                    name ? name : "");
}

double lev_aggregate_values(const double *x, size_t n, int agg)
{
    double acc = 0.0;
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(x[i]))
            continue;
        double a = fabs(x[i]);
        if (agg == LEV_AGG_MAX_ABS)
            acc = a > acc ? a : acc;
        else if (agg == LEV_AGG_MEAN_ABS)
            acc += a;
        else
            acc += a * a;
        k++;
    }
    if (!k)
        return NAN;
    if (agg == LEV_AGG_MAX_ABS)
        return acc;
    if (agg == LEV_AGG_MEAN_ABS)
        return acc / (double)k;
    return sqrt(acc / (double)k);
}

int lev_error_stats_compute(const double *x, size_t n, double *work,
                            lev_error_stats *s, lev_error *err)
{
    memset(s, 0, sizeof *s);
    s->mean = s->mean_abs = s->median = s->rms = s->worst = NAN;
    double *w = work;
    if (!w && n && !(w = malloc(n * sizeof *w)))
        return lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    size_t k = 0;
    double sum = 0.0, sum_abs = 0.0, sq = 0.0, worst = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(x[i]))
            continue;
        w[k++] = x[i];
        sum += x[i];
        sum_abs += fabs(x[i]);
        sq += x[i] * x[i];
        if (k == 1 || fabs(x[i]) > fabs(worst)) {
            worst = x[i];
            s->worst_index = i;
        }
    }
    s->n = k;
    if (k) {
        s->mean = sum / (double)k;
        s->mean_abs = sum_abs / (double)k;
        s->rms = sqrt(sq / (double)k);
        s->worst = worst;
        s->median = lev_sort_median(w, k);
    }
    if (w != work)
        free(w);
    return LEV_OK;
}
