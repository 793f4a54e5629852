/* Speed from GPS fixes (haversine distance between fixes, differentiated)
 * against the speed sensor: the comparison of the thesis's section 4.1 that
 * made it choose the sensor. */
#include "log_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define EARTH_RADIUS_M 6371008.8 /* mean radius (IUGG) */

double lev_haversine_m(double lat1_deg, double lon1_deg, double lat2_deg,
                       double lon2_deg)
{
    const double d2r = LEV_PI / 180.0;
    double p1 = lat1_deg * d2r, p2 = lat2_deg * d2r;
    double dp = p2 - p1, dl = (lon2_deg - lon1_deg) * d2r;
    double s1 = sin(0.5 * dp), s2 = sin(0.5 * dl);
    double h = s1 * s1 + cos(p1) * cos(p2) * s2 * s2;
    if (h > 1.0)
        h = 1.0;
    return 2.0 * EARTH_RADIUS_M * asin(sqrt(h));
}

static int is_glitch(const lev_log *g, size_t i)
{
    return g->flags && (g->flags[i] & LEV_QBIT(LEV_CLEAN_GPS_GLITCH));
}

int lev_log_gps_compare(const lev_log *g, double *gps_speed_mps,
                        lev_gps_report *rep, lev_error *err)
{
    if (rep)
        memset(rep, 0, sizeof *rep);
    if (!g || !rep || !g->q[LEV_LOG_TIME] || !g->q[LEV_LOG_SPEED])
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_log_gps_compare: a log and a report are needed");
    const double *la = g->q[LEV_LOG_LAT], *lo = g->q[LEV_LOG_LON];
    const double *t = g->q[LEV_LOG_TIME], *v = g->q[LEV_LOG_SPEED];
    if (!la || !lo)
        return lev_fail(err, LEV_E_INVALID, g->file, g->header_line, "lat",
                        "the log has no GPS position (latitude and "
                        "longitude are both needed)");
    if (gps_speed_mps)
        for (size_t i = 0; i < g->n; i++)
            gps_speed_mps[i] = 0.0;
    double *intervals = malloc(g->n * sizeof *intervals);
    if (!intervals)
        return lev_fail(err, LEV_E_NOMEM, g->file, 0, "", "out of memory");

    size_t nint = 0, nsamp = 0;
    double sum_sq_t = 0.0, sum_t = 0.0, sum_bias = 0.0, sum_sq_s = 0.0;
    double first_t = NAN, last_t = NAN;
    size_t nseg = g->nseg && g->seg_start ? g->nseg : 1;
    for (size_t i = 0; i < g->n; i++) {
        if (is_glitch(g, i))
            rep->n_glitches++;
        if (v[i] > rep->sensor_speed_max_mps)
            rep->sensor_speed_max_mps = v[i];
    }
    for (size_t s = 0; s < nseg; s++) {
        size_t a = g->seg_start ? g->seg_start[s] : 0;
        size_t b = g->seg_start ? g->seg_start[s + 1] : g->n;
        size_t prev = (size_t)-1;
        for (size_t i = a; i < b; i++) {
            if (is_glitch(g, i))
                continue;
            if (prev != (size_t)-1 && la[i] == la[prev] && lo[i] == lo[prev])
                continue;
            rep->n_fixes++;
            if (prev == (size_t)-1) {
                prev = i;
                if (isnan(first_t) || t[i] < first_t)
                    first_t = t[i];
                continue;
            }
            double dt = t[i] - t[prev];
            double d = lev_haversine_m(la[prev], lo[prev], la[i], lo[i]);
            double vg = d / dt;
            double sens = 0.0;
            for (size_t r = prev + 1; r <= i; r++)
                sens += 0.5 * (v[r] + v[r - 1]) * (t[r] - t[r - 1]);
            double diff = vg - sens / dt;
            rep->distance_gps_m += d;
            rep->distance_sensor_m += sens;
            sum_sq_t += diff * diff * dt;
            sum_bias += diff * dt;
            sum_t += dt;
            for (size_t r = prev + 1; r <= i; r++) {
                double e = vg - v[r];
                sum_sq_s += e * e;
                nsamp++;
                if (gps_speed_mps)
                    gps_speed_mps[r] = vg;
            }
            if (vg > rep->gps_speed_max_mps)
                rep->gps_speed_max_mps = vg;
            intervals[nint++] = dt;
            prev = i;
            last_t = t[i];
        }
    }
    if (nint == 0) {
        free(intervals);
        return lev_fail(err, LEV_E_INVALID, g->file, 0, g->column[LEV_LOG_LAT],
                        "fewer than 2 GPS fixes (%zu position%s that "
                        "differ%s): no GPS speed can be computed",
                        rep->n_fixes, rep->n_fixes == 1 ? "" : "s",
                        rep->n_fixes == 1 ? "s" : "");
    }
    rep->fix_interval_median_s = lev_sort_median(intervals, nint);
    free(intervals);
    rep->span_s = last_t - first_t;
    rep->distance_diff_pct =
        rep->distance_sensor_m > 0.0
            ? 100.0 * (rep->distance_gps_m - rep->distance_sensor_m) /
                  rep->distance_sensor_m
            : 0.0;
    rep->rms_interval_mps = sqrt(sum_sq_t / sum_t);
    rep->bias_mps = sum_bias / sum_t;
    rep->rms_sample_mps = nsamp ? sqrt(sum_sq_s / (double)nsamp) : 0.0;
    return LEV_OK;
}
