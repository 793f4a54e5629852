/* Cycle statistics, micro-trips and the speed-acceleration distribution. */
#include "levsim/cycle_stats.h"
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void lev_stats_options_default(lev_stats_options *o)
{
    o->stop_speed_mps = 1.0 / 3.6;
    o->accel_threshold_mps2 = 0.1;
}

static int check_cycle(const lev_cycle *c, lev_error *err)
{
    if (!c || c->n < 2 || !c->speed_mps)
        return lev_fail(err, LEV_E_INVALID, c ? c->name : "", 0, "cycle",
                        "statistics need at least 2 samples");
    if (!(isfinite(c->dt_s) && c->dt_s > 0.0))
        return lev_fail(err, LEV_E_INVALID, c->name, 0, "dt_s",
                        "time step must be above 0, is %g", c->dt_s);
    for (size_t i = 0; i < c->n; i++)
        if (!(c->speed_mps[i] >= 0.0 && c->speed_mps[i] < 1e3))
            return lev_fail(err, LEV_E_INVALID, c->name, 0, "speed",
                            "sample %zu: speed %g m/s is not a finite, "
                            "non-negative value", i + 1, c->speed_mps[i]);
    return LEV_OK;
}

static int check_inputs(const lev_cycle *c, const lev_stats_options *o,
                        lev_error *err)
{
    int st = check_cycle(c, err);
    if (st)
        return st;
    if (!(isfinite(o->stop_speed_mps) && o->stop_speed_mps > 0.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, "stop speed",
                        "must be above 0, is %g m/s", o->stop_speed_mps);
    if (!(isfinite(o->accel_threshold_mps2) && o->accel_threshold_mps2 >= 0.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, "acceleration threshold",
                        "must be >= 0, is %g m/s2", o->accel_threshold_mps2);
    return LEV_OK;
}

static double accel_at(const lev_cycle *c, size_t i)
{
    return i + 1 < c->n ? (c->speed_mps[i + 1] - c->speed_mps[i]) / c->dt_s
                        : 0.0;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int lev_cycle_stats_compute(const lev_cycle *c, const lev_stats_options *o,
                            lev_cycle_stats *out, lev_error *err)
{
    lev_stats_options def;
    if (!o) {
        lev_stats_options_default(&def);
        o = &def;
    }
    int st = check_inputs(c, o, err);
    if (st)
        return st;
    memset(out, 0, sizeof *out);
    const size_t n = c->n;
    const double dt = c->dt_s, thr = o->accel_threshold_mps2;
    const double *v = c->speed_mps;
    double *va = malloc(n * sizeof *va);
    if (!va)
        return lev_fail(err, LEV_E_NOMEM, c->name, 0, "", "out of memory");

    size_t idle = 0, acc = 0, dec = 0, nva = 0, n_acc = 0, n_dec = 0;
    double a_sum = 0.0, d_sum = 0.0, rpa = 0.0, pke = 0.0, dist = 0.0;
    out->a_max_mps2 = 0.0;
    out->d_max_mps2 = 0.0;
    for (size_t i = 0; i < n; i++) {
        double a = accel_at(c, i);
        if (i > 0)
            dist += v[i] * dt;
        if (v[i] > out->v_max_mps)
            out->v_max_mps = v[i];
        if (a > out->a_max_mps2)
            out->a_max_mps2 = a;
        if (a < out->d_max_mps2)
            out->d_max_mps2 = a;
        if (i + 1 < n) {
            double dke = v[i + 1] * v[i + 1] - v[i] * v[i];
            if (dke > 0.0)
                pke += dke;
        }
        if (v[i] < o->stop_speed_mps) {
            idle++;
            if (i > 0 && v[i - 1] >= o->stop_speed_mps)
                out->stops++;
        } else if (a > thr) {
            acc++;
        } else if (a < -thr) {
            dec++;
        }
        /* mean accelerations over every sample beyond the threshold,
         * moving or starting from rest */
        if (a > thr) {
            a_sum += a;
            n_acc++;
            rpa += v[i] * a * dt;
            va[nva++] = v[i] * a;
        } else if (a < -thr) {
            d_sum += a;
            n_dec++;
        }
    }
    out->samples = n;
    out->duration_s = (double)(n - 1) * dt;
    out->distance_m = dist;
    out->v_mean_mps = out->duration_s > 0.0 ? dist / out->duration_s : 0.0;
    double moving_s = (double)(n - idle) * dt;
    out->v_mean_running_mps = moving_s > 0.0 ? dist / moving_s : 0.0;
    out->a_mean_mps2 = n_acc ? a_sum / (double)n_acc : 0.0;
    out->d_mean_mps2 = n_dec ? d_sum / (double)n_dec : 0.0;
    out->idle_share = (double)idle / (double)n;
    out->accel_share = (double)acc / (double)n;
    out->decel_share = (double)dec / (double)n;
    out->cruise_share = 1.0 - out->idle_share - out->accel_share - out->decel_share;
    out->stops_per_km = dist >= LEV_MIN_DISTANCE_M ? (double)out->stops / (dist / 1000.0) : 0.0;
    out->rpa_mps2 = dist >= LEV_MIN_DISTANCE_M ? rpa / dist : 0.0;
    out->pke_mps2 = dist >= LEV_MIN_DISTANCE_M ? pke / dist : 0.0;
    if (nva) {
        /* 95th percentile, linear between order statistics (the "type 7"
         * rule of common statistics packages) */
        qsort(va, nva, sizeof *va, cmp_double);
        double pos = 0.95 * (double)(nva - 1);
        size_t k = (size_t)pos;
        double f = pos - (double)k;
        out->va_pos_p95_m2ps3 =
            k + 1 < nva ? va[k] + f * (va[k + 1] - va[k]) : va[k];
    }
    free(va);
    size_t count = 0;
    st = lev_cycle_microtrips(c, o, NULL, NULL, 0, &count, err);
    out->microtrips = count;
    return st;
}

int lev_cycle_microtrips(const lev_cycle *c, const lev_stats_options *o,
                         size_t *start, size_t *end, size_t cap,
                         size_t *count, lev_error *err)
{
    lev_stats_options def;
    if (!o) {
        lev_stats_options_default(&def);
        o = &def;
    }
    int st = check_inputs(c, o, err);
    if (st)
        return st;
    const double vs = o->stop_speed_mps;
    const double *v = c->speed_mps;
    size_t found = 0, i = 0, n = c->n;
    while (i < n) {
        size_t b = i; /* piece start: an idle run, or the cycle's start */
        while (i < n && v[i] < vs)
            i++;
        if (i >= n)
            break; /* trailing idle without motion: not a micro-trip */
        while (i < n && v[i] >= vs)
            i++;
        size_t e = i < n ? i : n - 1; /* first idle sample after motion */
        if (found < cap) {
            start[found] = b;
            end[found] = e;
        }
        found++;
        /* the next piece starts at this stop */
    }
    *count = found;
    return LEV_OK;
}

int lev_cycle_safd(const lev_cycle *c, int nv, double dv_mps, int na,
                   double da_mps2, double *hist, lev_error *err)
{
    int st = check_cycle(c, err);
    if (st)
        return st;
    if (nv < 1 || na < 1 || !(dv_mps > 0.0) || !(da_mps2 > 0.0) ||
        !isfinite(dv_mps) || !isfinite(da_mps2))
        return lev_fail(err, LEV_E_INVALID, "", 0, "safd",
                        "needs at least one bin of positive width per axis");
    memset(hist, 0, sizeof(double) * (size_t)nv * (size_t)na);
    double w = 1.0 / (double)c->n;
    for (size_t i = 0; i < c->n; i++) {
        double a = accel_at(c, i);
        /* clamp in floating point: an out-of-range value never meets an
         * integer conversion */
        double fv = floor(c->speed_mps[i] / dv_mps);
        double fa = floor(a / da_mps2 + 0.5 * na);
        int kv = fv < 0.0 ? 0 : fv >= nv ? nv - 1 : (int)fv;
        int ka = fa < 0.0 ? 0 : fa >= na ? na - 1 : (int)fa;
        hist[kv * na + ka] += w;
    }
    return LEV_OK;
}
