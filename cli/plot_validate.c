/* The validation figures (levsim plot validation|sensitivity --log FILE):
 * a logged trip simulated from its initial SOC, as levsim validate runs it
 * (lev_trip_load, lev_validate), against what the vehicle measured: speed,
 * power and SOC with the regression line of the measured SOC (thesis
 * figures 4.5, 4.6), and the simulated SOC over a grid of two parameters,
 * K_r x aux by default (figures 4.7 to 4.9).  The data file carries every
 * series drawn, so that a test can compare it with levsim validate
 * --series. */
#include "plot.h"

#ifdef LEVSIM_HAVE_PLPLOT

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define KMH 3.6

/* ---- checks ------------------------------------------------------------- */

static int need_trip(const plot_input *in, char *why, size_t n)
{
    if (!in->trip && in->trip_why) {
        snprintf(why, n, "the trip could not be validated: %s", in->trip_why);
        return -1;
    }
    if (!in->trip || !in->val || !in->trip_steps) {
        snprintf(why, n, "the figure compares a simulation with a logged trip: "
                 "give --log FILE (and --mapping FILE or --column Q=COLUMN "
                 "when its columns do not have levsim's standard names)");
        return -1;
    }
    if (in->trip->cycle.n < 2) {
        snprintf(why, n, "the trip has fewer than 2 samples: nothing to draw");
        return -1;
    }
    return 0;
}

int plot_check_validation(const plot_input *in, char *why, size_t n)
{
    if (need_trip(in, why, n))
        return -1;
    if (!in->val->has_soc && !in->val->has_power) {
        snprintf(why, n, "the log %s has no measured SOC and no battery current "
                 "and voltage: there is nothing to compare the simulation with "
                 "(map them with --column soc=COLUMN:pct, --column "
                 "current=COLUMN:A --column voltage=COLUMN:V)", in->trip->file);
        return -1;
    }
    return 0;
}

int plot_check_sensitivity(const plot_input *in, char *why, size_t n)
{
    if (need_trip(in, why, n))
        return -1;
    if (!in->val->has_soc) {
        snprintf(why, n, "the sensitivity figure compares the simulated SOC with "
                 "the measured one, and the log %s has no SOC (map it with "
                 "--column soc=COLUMN:pct); for a log with battery current and "
                 "voltage, levsim sweep --metric energy ranks the parameters",
                 in->trip->file);
        return -1;
    }
    if (!in->sens) {
        snprintf(why, n, "the sensitivity grid was not simulated");
        return -1;
    }
    return 0;
}

/* ---- helpers ------------------------------------------------------------ */

static double *vec(size_t n)
{
    return calloc(n ? n : 1, sizeof(double));
}

static void range_of(const double *const *v, int nv, size_t n, int zero,
                     double *lo, double *hi)
{
    plot_extent e;
    plot_extent_init(&e);
    for (int k = 0; k < nv; k++)
        if (v[k])
            plot_extent_add(&e, v[k], n);
    if (zero)
        plot_extent_value(&e, 0.0);
    plot_extent_range(&e, lo, hi, 0.0, 1.0);
}

/* ---- validation: simulated vs measured (figures 4.5, 4.6) --------------- */

void plot_draw_validation(plot_ctx *c, const plot_input *in)
{
    const lev_trip *tr = in->trip;
    const lev_validation *v = in->val;
    size_t n = tr->cycle.n;
    double *t = vec(n), *vl = vec(n), *vs = vec(n), *pm = vec(n),
           *pbm = vec(n), *pbs = vec(n), *sm = vec(n), *sr = vec(n),
           *ss = vec(n), *em = vec(n), *es = vec(n);
    if (!t || !vl || !vs || !pm || !pbm || !pbs || !sm || !sr || !ss || !em ||
        !es) {
        plot_layout(c, 1, 0.0, "levsim: out of memory while drawing this figure");
        goto done;
    }
    double dt = tr->cycle.dt_s;
    for (size_t i = 0; i < n; i++) {
        const lev_step *st = &in->trip_steps[i];
        t[i] = st->time_s;
        vl[i] = st->speed_target_mps * KMH;
        vs[i] = st->speed_mps * KMH;
        pm[i] = st->p_motor_mech_W / 1000.0;
        pbs[i] = st->p_battery_W / 1000.0;
        if (v->has_power)
            pbm[i] = tr->voltage_V[i] * tr->current_A[i] / 1000.0;
        if (v->has_soc) {
            sm[i] = tr->soc[i] * 100.0;
            sr[i] = (v->soc_reg_intercept + v->soc_reg_slope_per_s * t[i]) * 100.0;
            ss[i] = st->soc * 100.0;
        }
        /* energy out of the battery from the start, as lev_validate sums
         * it: the steps i >= 1, each over the dt that ends at it */
        em[i] = i ? em[i - 1] + pbm[i] * dt / 3600.0 : 0.0;
        es[i] = i ? es[i - 1] + pbs[i] * dt / 3600.0 : 0.0;
    }
    int np = 2 + (v->has_soc != 0) + (v->has_power != 0);
    char title[400], note[240];
    snprintf(title, sizeof title, "%s on the logged trip %s: simulated vs "
             "measured", in->veh->name, tr->name);
    plot_layout(c, np, 0.0, title);
    double x0 = t[0], x1 = t[n - 1], y0, y1;
    plot_nice_range(&x0, &x1);
    int p = 0;

    const double *sp[] = {vl, vs};
    range_of(sp, 2, n, 1, &y0, &y1);
    plot_panel(c, p++, x0, x1, y0, y1, "time [s]", "speed [km/h]", 1);
    plot_line(c, PLOT_S_REF, "speed_log_kmh", "logged speed (filtered)", t, vl, n);
    plot_line(c, PLOT_S_A, "speed_sim_kmh", "simulated real speed", t, vs, n);
    snprintf(note, sizeof note, "%.2f km, %.0f s outside the band",
             v->distance_m / 1000.0, v->run.time_outside_band_s);
    plot_legend_note(c, note);
    plot_panel_finish(c);

    const double *pw[] = {pm, v->has_power ? pbm : NULL, v->has_power ? pbs : NULL};
    range_of(pw, 3, n, 1, &y0, &y1);
    plot_panel(c, p++, x0, x1, y0, y1, "time [s]", "power [kW]", 1);
    if (v->has_power)
        plot_line(c, PLOT_S_REF, "p_battery_meas_kW", "battery, measured (V·I)",
                  t, pbm, n);
    plot_line(c, PLOT_S_A, "p_motor_mech_kW", "motor mechanical (simulated)", t,
              pm, n);
    if (v->has_power)
        plot_line(c, PLOT_S_B, "p_battery_sim_kW", "battery (simulated)", t, pbs, n);
    plot_panel_finish(c);

    if (v->has_soc) {
        const double *so[] = {sm, sr, ss};
        range_of(so, 3, n, 0, &y0, &y1);
        plot_panel(c, p++, x0, x1, y0, y1, "time [s]", "SOC [%]", 1);
        plot_line(c, PLOT_S_REF, "soc_meas_pct", "measured", t, sm, n);
        plot_line(c, PLOT_S_ENVELOPE2, "soc_reg_pct", "measured, linear regression",
                  t, sr, n);
        plot_line(c, PLOT_S_A, "soc_sim_pct", "simulated", t, ss, n);
        /* two short lines, top right: the SOC falls from the top left */
        snprintf(note, sizeof note, "end: measured %.1f %%, simulated %.1f %%: "
                 "%+.2f points", v->soc_meas_last * 100.0,
                 v->soc_sim_last * 100.0, v->soc_final_error * 100.0);
        plot_note_box(c, 0.988, 0.88, 1.0, note);
        snprintf(note, sizeof note, "regression %.1f %% at the end; RMS error "
                 "%.2f points", v->soc_reg_last * 100.0, v->soc_rms_error * 100.0);
        plot_note_box(c, 0.988, 0.74, 1.0, note);
        plot_panel_finish(c);
    }
    if (v->has_power) {
        const double *en[] = {em, es};
        range_of(en, 2, n, 1, &y0, &y1);
        plot_panel(c, p++, x0, x1, y0, y1, "time [s]", "battery energy [kWh]", 1);
        plot_line(c, PLOT_S_REF, "e_meas_kWh", "measured (Σ V·I·dt)", t, em, n);
        plot_line(c, PLOT_S_B, "e_sim_kWh", "simulated", t, es, n);
        snprintf(note, sizeof note, "measured %.3f kWh, simulated %.3f kWh: "
                 "%+.1f %%; %.0f vs %.0f Wh/km", v->e_meas_J / 3.6e6,
                 v->e_sim_J / 3.6e6, v->energy_error_pct, v->wh_per_km_meas,
                 v->wh_per_km_sim);
        plot_note_box(c, 0.012, 0.9, 0.0, note);
        plot_panel_finish(c);
    }
done:
    free(t), free(vl), free(vs), free(pm), free(pbm), free(pbs);
    free(sm), free(sr), free(ss), free(em), free(es);
}

/* ---- sensitivity: the SOC over a parameter grid (figures 4.7-4.9) ------- */

/* A short name and unit for the parameters users sweep most. */
static const struct {
    const char *key, *name, *unit;
} PARAM_NAMES[] = {{"vehicle.rolling_coef", "K#dr#u", ""},
                   {"aux.power_W", "aux", " W"},
                   {"vehicle.mass_kg", "mass", " kg"},
                   {"vehicle.drag_coef", "C#dx#u", ""},
                   {"battery.r_ohm.scale", "R ×", ""},
                   {"motor.eff.loss_scale", "motor losses ×", ""}};

static const char *param_name(const char *key)
{
    for (size_t k = 0; k < sizeof PARAM_NAMES / sizeof *PARAM_NAMES; k++)
        if (!strcmp(key, PARAM_NAMES[k].key))
            return PARAM_NAMES[k].name;
    return key;
}

static void param_label(const char *key, double x, char *buf, size_t n)
{
    for (size_t k = 0; k < sizeof PARAM_NAMES / sizeof *PARAM_NAMES; k++)
        if (!strcmp(key, PARAM_NAMES[k].key)) {
            snprintf(buf, n, "%s %g%s", PARAM_NAMES[k].name, x, PARAM_NAMES[k].unit);
            return;
        }
    snprintf(buf, n, "%s %g", key, x);
}

void plot_draw_sensitivity(plot_ctx *c, const plot_input *in)
{
    const lev_trip *tr = in->trip;
    const lev_validation *v = in->val;
    const plot_sens *g = in->sens;
    size_t n = g->n;
    size_t nk = (size_t)g->na * (size_t)g->nb;
    double *t = vec(n), *sm = vec(n), *sr = vec(n), *y = vec(n * nk);
    if (!t || !sm || !sr || !y) {
        plot_layout(c, 1, 0.0, "levsim: out of memory while drawing this figure");
        goto done;
    }
    for (size_t i = 0; i < n; i++) {
        t[i] = in->trip_steps[i].time_s;
        sm[i] = tr->soc[i] * 100.0;
        sr[i] = (v->soc_reg_intercept + v->soc_reg_slope_per_s * t[i]) * 100.0;
    }
    for (size_t k = 0; k < nk; k++)
        for (size_t i = 0; i < n; i++)
            y[k * n + i] = g->soc[k * g->n + i] * 100.0;
    /* one SOC scale for every panel, so that they compare at a glance */
    plot_extent e;
    plot_extent_init(&e);
    plot_extent_add(&e, sm, n);
    plot_extent_add(&e, sr, n);
    plot_extent_add(&e, y, n * nk);
    double x0 = t[0], x1 = t[n - 1], y0, y1;
    plot_extent_range(&e, &y0, &y1, 0.0, 100.0);
    /* the top quarter of every panel kept free for its note: the curves
     * stay below it (the note box sat on the regression line) */
    y1 = y0 + (y1 - y0) / 0.75;
    plot_nice_range(&x0, &x1);

    char title[400], label[160], note[600], series[64];
    snprintf(title, sizeof title, "%s on the logged trip %s: simulated SOC over "
             "%s%s%s", in->veh->name, tr->name, param_name(g->key_a),
             g->nb > 1 ? " × " : "", g->nb > 1 ? param_name(g->key_b) : "");
    plot_layout(c, g->na, 0.0, title);
    /* "best": the smallest RMS difference from the measured SOC's
     * regression line over the trip (the thesis compares with that line,
     * the measured SOC having a coarse resolution) */
    static const int STYLE[PLOT_SENS_LINES_MAX] = {PLOT_S_A, PLOT_S_B, PLOT_S_C,
                                                   PLOT_S_D};
    for (int ia = 0; ia < g->na; ia++) {
        plot_panel(c, ia, x0, x1, y0, y1, "time [s]", "SOC [%]", 1);
        /* the legend once, every panel having the same lines: the
         * measured SOC and its regression over the top panel, the grid's
         * lines over the second (on one row above one panel they were
         * shrunk to fit) */
        int leg_meas = ia == 0, leg_grid = g->na > 1 ? ia == 1 : ia == 0;
        plot_line(c, PLOT_S_REF, ia ? NULL : "soc_meas_pct", leg_meas ? "measured" : NULL,
                  t, sm, n);
        plot_line(c, PLOT_S_ENVELOPE2, ia ? NULL : "soc_reg_pct",
                  leg_meas ? "measured, regression" : NULL, t, sr, n);
        int len = 0;
        param_label(g->key_a, g->a[ia], label, sizeof label);
        len = snprintf(note, sizeof note, "%s: final error", label);
        for (int ib = 0; ib < g->nb; ib++) {
            size_t k = (size_t)ia * (size_t)g->nb + (size_t)ib;
            snprintf(series, sizeof series, "soc_sim_pct_%zu", k);
            if (g->nb > 1)
                param_label(g->key_b, g->b[ib], label, sizeof label);
            else
                snprintf(label, sizeof label, "simulated");
            plot_line(c, STYLE[ib], series, leg_grid ? label : NULL, t, y + k * n, n);
            if (len > 0 && (size_t)len < sizeof note)
                len += snprintf(note + len, sizeof note - (size_t)len, "%s %+.2f",
                                ib ? "," : "", g->final_error[k] * 100.0);
            plot_data_row(c, "final_error_points", (double)k,
                          g->final_error[k] * 100.0, g->reg_rms_error[k] * 100.0);
        }
        if (len > 0 && (size_t)len < sizeof note)
            len += snprintf(note + len, sizeof note - (size_t)len, " points");
        if (g->best / g->nb == ia && len > 0 && (size_t)len < sizeof note) {
            if (g->nb > 1)
                param_label(g->key_b, g->b[g->best % g->nb], label, sizeof label);
            snprintf(note + len, sizeof note - (size_t)len, "; best: %s",
                     g->nb > 1 ? label : "this one");
        }
        /* top right: the SOC falls from the top left, so that corner is free */
        plot_note_box(c, 0.988, 0.88, 1.0, note);
        plot_panel_finish(c);
    }
    /* the grid itself: combination k, the first and second values */
    for (size_t k = 0; k < nk; k++)
        plot_data_row(c, "grid", (double)k, g->a[k / (size_t)g->nb],
                      g->nb > 1 ? g->b[k % (size_t)g->nb] : NAN);
done:
    free(t), free(sm), free(sr), free(y);
}

#else

typedef int plot_validate_unavailable_;

#endif
