/* levsim plot estimate --log FILE: the on-board estimator replayed on a
 * logged trip (lev_estimate_trip, as levsim estimate runs it): the energy
 * of the rest of the trip predicted at every sample, with its 10-90 %
 * band, beside the model alone and what the log measured over the rest;
 * the SOC estimate against the BMS's; the range driving as so far with its
 * band.  The data file carries every series, so that a test can compare
 * it with levsim estimate --out. */
#include "plot.h"

#ifdef LEVSIM_HAVE_PLPLOT

#include "levsim/eco.h"
#include "levsim/estimate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The y range of k series, 0 included (energies and ranges start there). */
static void range_with_zero(const double *const *y, const size_t *n, int k,
                            double *y0, double *y1)
{
    plot_extent e;
    plot_extent_init(&e);
    for (int i = 0; i < k; i++)
        plot_extent_add(&e, y[i], n[i]);
    plot_extent_value(&e, 0.0);
    plot_extent_range(&e, y0, y1, 0.0, 1.0);
}

int plot_check_estimate(const plot_input *in, char *why, size_t n)
{
    if (!in->trip && in->trip_why) {
        snprintf(why, n, "the trip could not be read: %s", in->trip_why);
        return -1;
    }
    if (!in->trip) {
        snprintf(why, n, "the figure replays a logged trip through the "
                 "estimator: give --log FILE (and --mapping FILE when its "
                 "columns do not have levsim's standard names)");
        return -1;
    }
    if (!(in->trip->current_A && in->trip->voltage_V) && !in->trip->soc) {
        snprintf(why, n, "the log %s has neither battery current and voltage "
                 "nor a SOC: nothing to judge an estimate against (map them "
                 "with --column current=COLUMN:A --column voltage=COLUMN:V, or "
                 "--column soc=COLUMN:pct)", in->trip->file);
        return -1;
    }
    return 0;
}

void plot_draw_estimate(plot_ctx *c, const plot_input *in)
{
    const lev_trip *tr = in->trip;
    size_t n = tr->cycle.n;
    lev_model *m = malloc(sizeof *m);
    lev_estimate *on = malloc(n * sizeof *on), *off = malloc(n * sizeof *off);
    double *rest = malloc(n * sizeof *rest);
    double *t = malloc(n * sizeof *t), *y[12];
    int ok = m && on && off && rest && t;
    for (int k = 0; k < 12; k++) {
        y[k] = malloc(n * sizeof *y[k]);
        ok = ok && y[k];
    }
    lev_error err;
    lev_estimator_options o_on, o_off;
    lev_estimator_options_default(&o_on);
    o_off = o_on;
    o_off.adapt = 0;
    double fr[1] = {0.5};
    lev_estimate_point p_on, p_off;
    if (!ok) {
        plot_layout(c, 1, 0.0, "levsim: out of memory while drawing this figure");
        goto done;
    }
    if (lev_model_init(m, in->veh, &err) ||
        lev_estimate_trip(m, tr, &o_on, NULL, fr, 1, &p_on, on, rest, &err) ||
        lev_estimate_trip(m, tr, &o_off, NULL, fr, 1, &p_off, off, NULL, &err)) {
        char msg[1200];
        snprintf(msg, sizeof msg, "levsim: the estimator could not replay the "
                 "trip: %s", err.message);
        plot_layout(c, 1, 0.0, msg);
        goto done;
    }
    /* y: 0-3 rest measured, p10, p50, p90 (kWh); 4 model alone; 5 SOC
     * estimate, 6 BMS SOC (%); 7-9 range p10, p50, p90; 10 trip left (km);
     * 11 SOC band half-width */
    double total_km = on[n - 1].distance_m / 1000.0;
    for (size_t i = 0; i < n; i++) {
        t[i] = on[i].time_s;
        y[0][i] = rest[i] / 3.6e6;
        for (int k = 0; k < 3; k++)
            y[1 + k][i] = on[i].e_route_J[k] / 3.6e6;
        y[4][i] = off[i].e_route_J[LEV_EST_P50] / 3.6e6;
        y[5][i] = on[i].soc * 100.0;
        y[6][i] = tr->soc ? tr->soc[i] * 100.0 : NAN;
        for (int k = 0; k < 3; k++)
            y[7 + k][i] = on[i].range_km[k];
        y[10][i] = total_km - on[i].distance_m / 1000.0;
        y[11][i] = on[i].soc_sd * 100.0;
    }
    char title[400], note[300];
    snprintf(title, sizeof title, "%s on the logged trip %s: the on-board "
             "estimate, replayed", in->veh->name, tr->name);
    plot_layout(c, 3, 0.0, title);
    double x0 = t[0], x1 = t[n - 1], y0, y1;
    plot_nice_range(&x0, &x1);
    plot_extent e;

    {
        const size_t ns[] = {n, n, n, n, n};
        range_with_zero((const double *const *)y, ns, 5, &y0, &y1);
    }
    plot_panel(c, 0, x0, x1, y0, y1, "time [s]", "rest of the trip [kWh]", 1);
    plot_line(c, PLOT_S_REF, "e_rest_measured_kWh", "measured (the truth)", t, y[0], n);
    plot_line(c, PLOT_S_A, "e_route_p50_kWh", "estimate, median", t, y[2], n);
    plot_line(c, PLOT_S_D, "e_route_p10_kWh", "10 %, 90 %", t, y[1], n);
    plot_line(c, PLOT_S_D, "e_route_p90_kWh", NULL, t, y[3], n);
    plot_line(c, PLOT_S_B, "e_route_model_kWh", "model alone", t, y[4], n);
    /* the curves fall from the top left: the note goes top right */
    snprintf(note, sizeof note, "half-way: %+.1f %% adapted, %+.1f %% model alone",
             p_on.error_pct, p_off.error_pct);
    plot_note_box(c, 0.988, 0.88, 1.0, note);
    snprintf(note, sizeof note, "the truth %s the 10-90 %% band there",
             p_on.inside ? "inside" : "outside");
    plot_note_box(c, 0.988, 0.74, 1.0, note);
    plot_panel_finish(c);

    plot_extent_init(&e);
    plot_extent_add(&e, y[5], n);
    if (tr->soc)
        plot_extent_add(&e, y[6], n);
    plot_extent_range(&e, &y0, &y1, 0.0, 1.0);
    plot_panel(c, 1, x0, x1, y0, y1, "time [s]", "SOC [%]", 1);
    if (tr->soc)
        plot_line(c, PLOT_S_REF, "soc_bms_pct", "the BMS's", t, y[6], n);
    plot_line(c, PLOT_S_A, "soc_pct", "estimate", t, y[5], n);
    /* the SOC falls from the top left: the notes go bottom left */
    plot_note_box(c, 0.012, 0.26, 0.0,
                  tr->current_A && tr->voltage_V
                      ? "measured current, corrected by the voltage"
                      : "the model's SOC change, corrected by the BMS's");
    snprintf(note, sizeof note, "learnt at the end: scale %.3f, load %+.0f W",
             on[n - 1].scale, on[n - 1].load_W);
    plot_note_box(c, 0.012, 0.12, 0.0, note);
    plot_panel_finish(c);

    {
        const size_t ns[] = {n, n, n, n};
        range_with_zero((const double *const *)y + 7, ns, 4, &y0, &y1);
    }
    plot_panel(c, 2, x0, x1, y0, y1, "time [s]", "range [km]", 1);
    plot_line(c, PLOT_S_A, "range_p50_km", "to the SOC floor, driving as so far", t, y[8], n);
    plot_line(c, PLOT_S_D, "range_p10_km", "10 %, 90 %", t, y[7], n);
    plot_line(c, PLOT_S_D, "range_p90_km", NULL, t, y[9], n);
    plot_line(c, PLOT_S_REF, "trip_left_km", "the trip still to drive", t, y[10], n);
    plot_panel_finish(c);
done:
    free(m);
    free(on);
    free(off);
    free(rest);
    free(t);
    for (int k = 0; k < 12; k++)
        free(y[k]);
}

/* ---- eco: the eco profile of the run's cycle (levsim eco) --------------- */

void plot_draw_eco(plot_ctx *c, const plot_input *in)
{
    lev_model *m = malloc(sizeof *m);
    lev_eco_result *r = malloc(sizeof *r);
    lev_error err;
    lev_error_clear(&err);
    lev_eco_options o;
    lev_eco_options_default(&o);
    o.time_budget = in->eco_time_budget;
    o.soc0 = in->soc0 > 0.0 && in->soc0 <= 1.0 ? in->soc0 : 1.0;
    double *t0 = NULL, *v0 = NULL, *e0 = NULL, *t1 = NULL, *v1 = NULL, *e1 = NULL;
    if (!m || !r) {
        plot_layout(c, 1, 0.0, "levsim: out of memory while drawing this figure");
        goto done;
    }
    memset(r, 0, sizeof *r);
    if (lev_model_init(m, in->veh, &err) || lev_eco(m, in->cyc, &o, r, &err)) {
        char msg[1200];
        snprintf(msg, sizeof msg, "levsim: no eco profile: %s", err.message);
        plot_layout(c, 1, 0.0, msg);
        goto done;
    }
    /* the eco profile's own run, for its cumulated energy */
    lev_step *se = malloc(r->eco.n * sizeof *se);
    size_t n0 = in->nsteps, n1 = r->eco.n;
    t0 = malloc(n0 * sizeof *t0), v0 = malloc(n0 * sizeof *v0), e0 = malloc(n0 * sizeof *e0);
    t1 = malloc(n1 * sizeof *t1), v1 = malloc(n1 * sizeof *v1), e1 = malloc(n1 * sizeof *e1);
    lev_run_options ro;
    lev_run_options_default(&ro);
    ro.soc0 = o.soc0;
    ro.stop_on_depletion = 0;
    lev_summary sum;
    int run_st = se && t0 && v0 && e0 && t1 && v1 && e1
                     ? lev_run(m, &r->eco, &ro, se, &sum, &err)
                     : LEV_E_NOMEM;
    if (run_st != LEV_OK && run_st != LEV_E_DEPLETED) {
        free(se);
        plot_layout(c, 1, 0.0, "levsim: the eco profile could not be run");
        goto done;
    }
    for (size_t i = 0; i < n0; i++) {
        t0[i] = in->steps[i].time_s;
        v0[i] = in->steps[i].speed_mps * 3.6;
        e0[i] = (i ? e0[i - 1] : 0.0) + (i ? in->steps[i].p_battery_W * in->cyc->dt_s / 3.6e6 : 0.0);
    }
    for (size_t i = 0; i < n1; i++) {
        t1[i] = se[i].time_s;
        v1[i] = se[i].speed_mps * 3.6;
        e1[i] = (i ? e1[i - 1] : 0.0) + (i ? se[i].p_battery_W * r->eco.dt_s / 3.6e6 : 0.0);
    }
    free(se);
    char title[400], note[300];
    snprintf(title, sizeof title, "%s on %s: the eco profile within %.2f times "
             "the time", in->veh->name, in->cyc->name, o.time_budget);
    plot_layout(c, 2, 0.0, title);
    double x0 = 0.0, x1 = fmax(t0[n0 - 1], t1[n1 - 1]), y0, y1;
    plot_nice_range(&x0, &x1);
    const size_t ns[] = {n0, n1};
    const double *vs[] = {v0, v1}, *es[] = {e0, e1};
    range_with_zero(vs, ns, 2, &y0, &y1);
    plot_panel(c, 0, x0, x1, y0, y1, "time [s]", "speed [km/h]", 1);
    plot_line(c, PLOT_S_REF, "speed_orig_kmh", "what the vehicle drives on the cycle", t0, v0, n0);
    plot_line(c, PLOT_S_A, "speed_eco_kmh", "eco profile", t1, v1, n1);
    plot_panel_finish(c);
    range_with_zero(es, ns, 2, &y0, &y1);
    plot_panel(c, 1, x0, x1, y0, y1, "time [s]", "battery energy [kWh]", 1);
    plot_line(c, PLOT_S_REF, "e_orig_kWh", "original", t0, e0, n0);
    plot_line(c, PLOT_S_A, "e_eco_kWh", "eco", t1, e1, n1);
    double s = r->orig_sum.e_battery_J > 0.0
                   ? 100.0 * (r->orig_sum.e_battery_J - r->eco_sum.e_battery_J) /
                         r->orig_sum.e_battery_J
                   : 0.0;
    snprintf(note, sizeof note, "%.3f kWh instead of %.3f: %.1f %% less, "
             "%+.0f s", r->eco_sum.e_battery_J / 3.6e6,
             r->orig_sum.e_battery_J / 3.6e6, s, r->time_eco_s - r->time_orig_s);
    plot_note_box(c, 0.012, 0.9, 0.0, note);
    plot_panel_finish(c);
done:
    if (r)
        lev_eco_free(r);
    free(r);
    free(m);
    free(t0), free(v0), free(e0), free(t1), free(v1), free(e1);
}

#else

typedef int plot_estimate_unavailable_;

#endif
