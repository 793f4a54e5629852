/* The figures of a road-test log (levsim plot KIND --log FILE, levsim report
 * --log FILE): the speed from the GPS fixes against the speed sensor
 * (thesis figure 4.1) and the filters of section 4.1.1 on the sensor speed
 * (figures 4.2, 4.3).  The log is the one levsim log reads (cleaned, gaps
 * bridged); the GPS figure draws its rows, as lev_log_gps_compare compares
 * them, and the filter figures its speed resampled to the step, filtered
 * as levsim filter does (lev_filter_profile), so that the data file equals
 * levsim log --resampled and levsim filter --out. */
#include "plot.h"

#ifdef LEVSIM_HAVE_PLPLOT

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define KMH 3.6
#define ZOOM_S 120.0 /* length of the filter figures' close-up, s */

/* ---- checks ------------------------------------------------------------- */

static int need_log(const plot_input *in, char *why, size_t n)
{
    if (!in->log || !in->log_res) {
        snprintf(why, n, "the figure draws a road-test log: give --log FILE "
                 "(and --mapping FILE or --column Q=COLUMN when its columns do "
                 "not have levsim's standard names)");
        return -1;
    }
    if (in->log->n < 2 || in->log_res->n < 2) {
        snprintf(why, n, "the log has fewer than 2 rows: nothing to draw");
        return -1;
    }
    return 0;
}

int plot_check_gps(const plot_input *in, char *why, size_t n)
{
    if (need_log(in, why, n))
        return -1;
    if (!in->gps_mps || !in->gps) {
        snprintf(why, n, "%s", in->gps_why && in->gps_why[0]
                                   ? in->gps_why
                                   : "the log has no GPS speed to draw");
        return -1;
    }
    return 0;
}

/* The two filters each filter figure compares with the original. */
static const char *const MA_HAMPEL[2] = {"ma:7", "hampel:7:1.5"};
static const char *const SAVGOL[2] = {"sg:7:5", "sg:7:3"};

static int check_filters(const plot_input *in, const char *const spec[2],
                         char *why, size_t n)
{
    if (need_log(in, why, n))
        return -1;
    const lev_log *r = in->log_res;
    for (int k = 0; k < 2; k++) {
        lev_filter_spec f;
        lev_error err;
        lev_error_clear(&err);
        if (lev_filter_parse(spec[k], "the figure's filter", &f, &err) ||
            lev_filter_check(&f, r->n, spec[k], &err)) {
            snprintf(why, n, "%s", err.message);
            return -1;
        }
    }
    if (!isnan(in->zoom_t0)) {
        const double *t = r->q[LEV_LOG_TIME];
        double a = in->zoom_t0 > t[0] ? in->zoom_t0 : t[0];
        double b = in->zoom_t1 < t[r->n - 1] ? in->zoom_t1 : t[r->n - 1];
        if (!(b - a >= in->log_dt_s)) {
            snprintf(why, n, "--zoom %g:%g s holds fewer than 2 samples of the "
                     "log, which runs from %g to %g s", in->zoom_t0,
                     in->zoom_t1, t[0], t[r->n - 1]);
            return -1;
        }
    }
    return 0;
}

int plot_check_filter_ma_hampel(const plot_input *in, char *why, size_t n)
{
    return check_filters(in, MA_HAMPEL, why, n);
}

int plot_check_filter_sg(const plot_input *in, char *why, size_t n)
{
    return check_filters(in, SAVGOL, why, n);
}

/* ---- helpers ------------------------------------------------------------ */

static void no_memory(plot_ctx *c)
{
    plot_layout(c, 1, 0.0, "levsim: out of memory while drawing this figure");
}

static double *vec(size_t n)
{
    return calloc(n ? n : 1, sizeof(double));
}

/* Nice range of series over rows a .. b-1, optionally holding zero. */
static void range_of(const double *const *v, int nv, size_t a, size_t b,
                     int zero, double *lo, double *hi)
{
    plot_extent e;
    plot_extent_init(&e);
    for (int k = 0; k < nv; k++)
        if (v[k])
            plot_extent_add(&e, v[k] + a, b - a);
    if (zero)
        plot_extent_value(&e, 0.0);
    plot_extent_range(&e, lo, hi, 0.0, 1.0);
}

/* ---- gps: GPS-derived vs sensor speed (figure 4.1) ---------------------- */

void plot_draw_gps(plot_ctx *c, const plot_input *in)
{
    const lev_log *g = in->log;
    const lev_gps_report *r = in->gps;
    size_t n = g->n;
    double *t = vec(n), *vs = vec(n), *vg = vec(n), *d = vec(n);
    if (!t || !vs || !vg || !d) {
        no_memory(c);
        free(t), free(vs), free(vg), free(d);
        return;
    }
    /* lev_log_gps_compare leaves 0 on the rows before the first fix and
     * after the last one (of each part): no GPS speed there, so no line.
     * Between fixes the speed is a distance > 0 over a time. */
    for (size_t i = 0; i < n; i++) {
        t[i] = g->q[LEV_LOG_TIME][i];
        vs[i] = g->q[LEV_LOG_SPEED][i] * KMH;
        vg[i] = in->gps_mps[i] > 0.0 ? in->gps_mps[i] * KMH : NAN;
        d[i] = vg[i] - vs[i];
    }
    double x0 = t[0], x1 = t[n - 1], y0, y1;
    plot_nice_range(&x0, &x1);

    char title[400], note[200];
    snprintf(title, sizeof title, "%s: speed from the GPS fixes and from the "
             "speed sensor", g->name);
    plot_layout(c, 3, 0.0, title);

    /* Positions rounded to a few metres, or a fix far off, give GPS speeds
     * of several times the real one: the axes stop at 1.5 times the
     * sensor's top speed (the sensor's own panel at its range) and say how
     * many rows lie beyond; the data file has them all. */
    double vmax = 0.0, gmax = 0.0, dmax = 0.0;
    for (size_t i = 0; i < n; i++) {
        vmax = vs[i] > vmax ? vs[i] : vmax;
        if (isfinite(vg[i])) {
            gmax = vg[i] > gmax ? vg[i] : gmax;
            dmax = fabs(d[i]) > dmax ? fabs(d[i]) : dmax;
        }
    }
    double lo = 0.0, cap = 1.5 * (vmax > 1.0 ? vmax : 1.0);
    plot_nice_range(&lo, &cap);
    size_t beyond = 0;
    for (size_t i = 0; i < n; i++)
        beyond += isfinite(vg[i]) && vg[i] > cap;

    const double *sp[] = {vs, vg};
    range_of(sp, 2, 0, n, 1, &y0, &y1);
    if (beyond) {
        y0 = 0.0;
        y1 = cap;
    }
    plot_panel(c, 0, x0, x1, y0, y1, "time [s]", "speed [km/h]", 1);
    plot_line(c, PLOT_S_REF, NULL, "speed sensor", t, vs, n);
    plot_line(c, PLOT_S_B, NULL, "GPS (distance between fixes / time)", t, vg, n);
    snprintf(note, sizeof note, "%zu fixes, median %.3g s apart", r->n_fixes,
             r->fix_interval_median_s);
    plot_legend_note(c, note);
    if (beyond) {
        snprintf(note, sizeof note, "off scale: GPS above %g km/h on %zu rows "
                 "(up to %.0f km/h)", cap, beyond, gmax);
        plot_note_box(c, 0.012, 0.9, 0.0, note);
    }
    plot_panel_finish(c);

    const double *so[] = {vs};
    range_of(so, 1, 0, n, 1, &y0, &y1);
    plot_panel(c, 1, x0, x1, y0, y1, "time [s]", "speed [km/h]", 1);
    plot_line(c, PLOT_S_A, "speed_sensor_kmh", "speed sensor", t, vs, n);
    snprintf(note, sizeof note, "distance: sensor %.3f km, GPS %.3f km (%+.1f %%)",
             r->distance_sensor_m / 1000.0, r->distance_gps_m / 1000.0,
             r->distance_diff_pct);
    plot_legend_note(c, note);
    plot_panel_finish(c);

    const double *dv[] = {d};
    range_of(dv, 1, 0, n, 1, &y0, &y1);
    double dcap = cap - vmax; /* the GPS speed at the cap, less the top speed */
    plot_nice_range(&lo, &dcap);
    size_t dbeyond = 0;
    for (size_t i = 0; i < n; i++)
        dbeyond += isfinite(d[i]) && fabs(d[i]) > dcap;
    if (dbeyond) {
        y0 = y0 < -dcap ? -dcap : y0;
        y1 = y1 > dcap ? dcap : y1;
    }
    plot_panel(c, 2, x0, x1, y0, y1, "time [s]", "GPS − sensor [km/h]", 1);
    plot_line(c, PLOT_S_ENVELOPE, NULL, "GPS − sensor", t, d, n);
    snprintf(note, sizeof note, "mean %+.2f km/h", r->bias_mps * KMH);
    plot_hline(c, PLOT_S_ENVELOPE2, note, r->bias_mps * KMH);
    snprintf(note, sizeof note, "RMS %.1f km/h per fix interval",
             r->rms_interval_mps * KMH);
    plot_legend_note(c, note);
    if (dbeyond) {
        snprintf(note, sizeof note, "off scale: %zu rows beyond %g km/h (up to "
                 "%.0f km/h)", dbeyond, dcap, dmax);
        plot_note_box(c, 0.012, 0.9, 0.0, note);
    }
    plot_panel_finish(c);

    /* the data: the GPS speed only where there is one */
    for (size_t i = 0; i < n; i++)
        if (isfinite(vg[i]))
            plot_data_row(c, "speed_gps_kmh", t[i], vg[i], NAN);
    for (size_t i = 0; i < n; i++)
        if (isfinite(d[i]))
            plot_data_row(c, "speed_diff_kmh", t[i], d[i], NAN);
    free(t), free(vs), free(vg), free(d);
}

/* ---- filters: original vs two filters, whole trip and close-ups --------- */

typedef struct filter_fig {
    const char *const *spec;  /* the two filters                          */
    const char *what;         /* title                                    */
    const char *label[2];     /* legend of the close-ups                  */
    const char *short_label[2]; /* legend of the overview (one row)       */
    const char *series[2];    /* data                                     */
    int mark_replaced;        /* filter 1 is a Hampel filter: mark points */
} filter_fig;

/* The close-up: zoom given, or the ZOOM_S window where the two filters
 * change the signal most, each filter's change counted relative to its
 * total over the trip (so that a gentle filter weighs as much as a strong
 * one).  Returns the sample range [a, b). */
static void close_up(const plot_input *in, const double *t, const double *x,
                     double *const y[2], size_t n, size_t *a, size_t *b)
{
    if (!isnan(in->zoom_t0)) {
        size_t i = 0, j = n;
        while (i < n && t[i] < in->zoom_t0 - 1e-9)
            i++;
        while (j > i && t[j - 1] > in->zoom_t1 + 1e-9)
            j--;
        *a = i;
        *b = j > i + 1 ? j : (i + 2 <= n ? i + 2 : n);
        return;
    }
    size_t w = (size_t)floor(ZOOM_S / in->log_dt_s + 1e-9) + 1;
    if (w >= n) {
        *a = 0;
        *b = n;
        return;
    }
    double total[2] = {0.0, 0.0};
    for (int k = 0; k < 2; k++)
        for (size_t i = 0; i < n; i++)
            total[k] += fabs(y[k][i] - x[i]);
    double *score = vec(n);
    if (!score) {
        *a = 0;
        *b = w;
        return;
    }
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 2; k++)
            if (total[k] > 0.0)
                score[i] += fabs(y[k][i] - x[i]) / total[k];
    double s = 0.0;
    for (size_t i = 0; i < w; i++)
        s += score[i];
    double best = s;
    size_t at = 0;
    for (size_t i = w; i < n; i++) {
        s += score[i] - score[i - w];
        if (s > best + 1e-12) {
            best = s;
            at = i - w + 1;
        }
    }
    free(score);
    *a = at;
    *b = at + w;
}

static void draw_filters(plot_ctx *c, const plot_input *in, const filter_fig *ff)
{
    const lev_log *r = in->log_res;
    size_t n = r->n;
    double *t = vec(n), *x = vec(n), *y[2] = {vec(n), vec(n)}, *tm = vec(n),
           *xm = vec(n);
    unsigned char *marks = calloc(n, 1);
    int ok = t && x && y[0] && y[1] && tm && xm && marks;
    lev_error err;
    lev_error_clear(&err);
    size_t nrep = 0;
    for (int k = 0; ok && k < 2; k++) {
        lev_filter_spec f;
        lev_filter_report rep;
        ok = !lev_filter_parse(ff->spec[k], "filter", &f, &err) &&
             !lev_filter_profile(&f, 1, r->q[LEV_LOG_SPEED], n, in->log_dt_s,
                                 y[k], &rep, &err);
        if (ok && k == 1 && ff->mark_replaced)
            ok = !lev_filter_apply(&f, r->q[LEV_LOG_SPEED], n, xm, &nrep, marks,
                                   &err);
    }
    if (!ok) {
        if (err.message[0])
            plot_layout(c, 1, 0.0, err.message);
        else
            no_memory(c);
        goto done;
    }
    for (size_t i = 0; i < n; i++) {
        t[i] = r->q[LEV_LOG_TIME][i];
        x[i] = r->q[LEV_LOG_SPEED][i] * KMH;
        y[0][i] *= KMH;
        y[1][i] *= KMH;
    }
    size_t a, b;
    close_up(in, t, x, y, n, &a, &b);
    size_t m = 0; /* the replaced points: all in the data, those in view drawn */
    for (size_t i = 0; i < n; i++)
        if (marks[i]) {
            plot_data_row(c, "hampel_replaced_kmh", t[i], x[i], NAN);
            if (i >= a && i < b) {
                tm[m] = t[i];
                xm[m++] = x[i];
            }
        }
    plot_data_row(c, "close_up_s", t[a], t[b - 1], NAN);

    char title[400], note[160];
    snprintf(title, sizeof title, "%s: %s (windows of 7 samples at %g s)",
             r->name, ff->what, in->log_dt_s);
    plot_layout_x(c, 3, 0.0, title, 1u);

    double x0 = t[0], x1 = t[n - 1], y0, y1;
    plot_nice_range(&x0, &x1);
    const double *all[] = {x, y[0], y[1]};
    range_of(all, 3, 0, n, 1, &y0, &y1);
    plot_panel(c, 0, x0, x1, y0, y1, "time [s]", "speed [km/h]", 1);
    plot_xspan(c, t[a], t[b - 1], "close-up below");
    plot_line(c, PLOT_S_REF, "speed_kmh", "original (sensor)", t, x, n);
    plot_line(c, PLOT_S_A, ff->series[0], ff->short_label[0], t, y[0], n);
    plot_line(c, PLOT_S_B, ff->series[1], ff->short_label[1], t, y[1], n);
    plot_panel_finish(c);

    /* the close-ups: from the first to the last sample in view */
    double z0 = t[a], z1 = t[b - 1];
    range_of(all, 3, a, b, 0, &y0, &y1);
    if (y0 < 0.0 && y1 > 0.0) /* a speed is never below 0 */
        y0 = 0.0;
    for (int k = 0; k < 2; k++) {
        plot_panel(c, 1 + k, z0, z1, y0, y1, "time [s]", "speed [km/h]", 1);
        plot_line(c, PLOT_S_REF, NULL, "original (sensor)", t + a, x + a, b - a);
        plot_line(c, k ? PLOT_S_B : PLOT_S_A, NULL, ff->label[k], t + a,
                  y[k] + a, b - a);
        if (k == 1 && ff->mark_replaced) {
            snprintf(note, sizeof note, "replaced (%zu in the trip)",
                     nrep);
            plot_points(c, PLOT_S_ENVELOPE, PLOT_M_TRIANGLE, NULL, note, tm, xm, m);
        }
        plot_panel_finish(c);
    }
done:
    free(t), free(x), free(y[0]), free(y[1]), free(tm), free(xm);
    free(marks);
}

void plot_draw_filter_ma_hampel(plot_ctx *c, const plot_input *in)
{
    static const filter_fig ff = {
        MA_HAMPEL, "moving average and Hampel filter of the sensor speed",
        {"moving average (ma:7)", "Hampel, 1.5 σ (hampel:7:1.5)"},
        {"ma:7", "hampel:7:1.5"},
        {"ma_7_kmh", "hampel_7_1.5_kmh"}, 1};
    draw_filters(c, in, &ff);
}

void plot_draw_filter_sg(plot_ctx *c, const plot_input *in)
{
    static const filter_fig ff = {
        SAVGOL, "Savitzky-Golay filters of the sensor speed",
        {"Savitzky-Golay, order 5 (sg:7:5)", "Savitzky-Golay, order 3 (sg:7:3)"},
        {"sg:7:5", "sg:7:3"},
        {"sg_7_5_kmh", "sg_7_3_kmh"}, 0};
    draw_filters(c, in, &ff);
}

#else

typedef int plot_logs_unavailable_;

#endif
