/* Road-test logs: cleaning (time order, gaps, impossible values) and
 * resampling onto the simulation step.  Every action is one event of the
 * report, with the file line of its row: nothing is dropped or changed
 * without being counted.  Rules and defaults: docs/logs.md. */
#include "log_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define IRREGULAR_TOL 0.01       /* relative to the median interval       */
/* Samples of a resampled segment: the cycle reader's 1e7 (116 days at 1
 * s).  Was 1e8: a log whose time jumps by 3e7 s (a timestamp glitch,
 * bridged as a gap) took 8 s and 3 GB to resample (found by fuzzing,
 * fuzz/crashes/log_csv/time-jump-resample-3e7-samples.csv). */
#define RESAMPLE_MAX 10000000.0
#define NODE_EPS 1e-9

static const char *const KIND_NAMES[LEV_CLEAN_KIND_COUNT] = {
    "duplicate_time", "backward_time", "gap", "irregular_interval",
    "short_segment", "negative_speed", "speed_above_max", "accel_above_max",
    "decel_above_max", "gps_glitch", "altitude_glitch", "soc_out_of_range",
    "aux_power_negative"};

const char *lev_clean_kind_name(int kind)
{
    return kind >= 0 && kind < LEV_CLEAN_KIND_COUNT ? KIND_NAMES[kind] : NULL;
}

const char *lev_clean_kind_action(int kind, int gap_mode)
{
    switch (kind) {
    case LEV_CLEAN_DUPLICATE:
    case LEV_CLEAN_BACKWARD:
    case LEV_CLEAN_SHORT_SEGMENT: return "row dropped";
    case LEV_CLEAN_GAP:
        return gap_mode == LEV_GAP_SPLIT ? "trip split" : "bridged linearly";
    case LEV_CLEAN_IRREGULAR: return "resampled";
    case LEV_CLEAN_NEG_SPEED:
    case LEV_CLEAN_AUX_NEGATIVE: return "set to 0";
    case LEV_CLEAN_GPS_GLITCH: return "fix not used";
    case LEV_CLEAN_ALT_GLITCH: return "interpolated";
    case LEV_CLEAN_SPEED_HIGH:
    case LEV_CLEAN_ACCEL:
    case LEV_CLEAN_DECEL:
    case LEV_CLEAN_SOC_RANGE: return "flagged, kept";
    default: return NULL;
    }
}

void lev_clean_options_default(lev_clean_options *o)
{
    memset(o, 0, sizeof *o);
    o->gap_s = 0.0;
    o->gap_mode = LEV_GAP_BRIDGE;
    o->accel_max_mps2 = 4.0;
    o->decel_max_mps2 = 9.81;
    o->speed_max_mps = 200.0 / LEV_KMH_PER_MPS;
    o->gps_speed_max_mps = 250.0 / LEV_KMH_PER_MPS;
    o->gps_tol_m = 50.0;
    o->alt_jump_m = 30.0;
    o->alt_window_s = 120.0;
    o->backward_rows_max = 10;
}

void lev_clean_report_free(lev_clean_report *rep)
{
    if (!rep)
        return;
    free(rep->events);
    memset(rep, 0, sizeof *rep);
}

/* ------------------------------------------------------------------ */
/* Events                                                               */
/* ------------------------------------------------------------------ */

typedef struct events {
    lev_clean_report *rep;
    size_t cap;
    int nomem;
} events;

static void add_event(events *ev, int kind, int line, double t, double before,
                      double after)
{
    lev_clean_report *r = ev->rep;
    r->count[kind]++;
    if (ev->nomem)
        return;
    if (r->n_events == ev->cap) {
        size_t cap = ev->cap ? ev->cap * 2 : 64;
        lev_clean_event *p = realloc(r->events, cap * sizeof *p);
        if (!p) {
            ev->nomem = 1;
            return;
        }
        r->events = p;
        ev->cap = cap;
    }
    lev_clean_event *e = &r->events[r->n_events++];
    e->kind = kind;
    e->line = line;
    e->time_s = t;
    e->before = before;
    e->after = after;
}

static int cmp_event(const void *a, const void *b)
{
    const lev_clean_event *x = a, *y = b;
    if (x->line != y->line)
        return (x->line > y->line) - (x->line < y->line);
    return (x->kind > y->kind) - (x->kind < y->kind);
}

/* ------------------------------------------------------------------ */
/* Options                                                              */
/* ------------------------------------------------------------------ */

static int check_options(const lev_clean_options *o, const char *file,
                         lev_error *err)
{
    const struct {
        double x;
        const char *name;
        int zero_ok;
    } v[] = {
        {o->gap_s, "gap_s", 1},
        {o->accel_max_mps2, "accel_max_mps2", 0},
        {o->decel_max_mps2, "decel_max_mps2", 0},
        {o->speed_max_mps, "speed_max_mps", 0},
        {o->gps_speed_max_mps, "gps_speed_max_mps", 0},
        {o->gps_tol_m, "gps_tol_m", 1},
        {o->alt_jump_m, "alt_jump_m", 0},
        {o->alt_window_s, "alt_window_s", 0},
    };
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
        if (!isfinite(v[i].x) || v[i].x < 0.0 ||
            (!v[i].zero_ok && v[i].x == 0.0))
            return lev_fail(err, LEV_E_INVALID, file, 0, v[i].name,
                            "%g is not valid: a finite number %s 0 is needed",
                            v[i].x, v[i].zero_ok ? ">=" : ">");
    }
    if (o->gap_mode != LEV_GAP_BRIDGE && o->gap_mode != LEV_GAP_SPLIT)
        return lev_fail(err, LEV_E_INVALID, file, 0, "gap_mode",
                        "unknown gap mode %d", o->gap_mode);
    if (o->backward_rows_max < 0)
        return lev_fail(err, LEV_E_INVALID, file, 0, "backward_rows_max",
                        "%d is not valid: it must be >= 0",
                        o->backward_rows_max);
    return LEV_OK;
}

/* ------------------------------------------------------------------ */
/* Value checks on the kept rows                                        */
/* ------------------------------------------------------------------ */

static int same_segment(const lev_log *g, size_t i)
{
    for (size_t s = 1; s < g->nseg; s++)
        if (g->seg_start[s] == i)
            return 0;
    return 1;
}

static void check_speed(lev_log *g, const lev_clean_options *o, events *ev)
{
    double *t = g->q[LEV_LOG_TIME], *v = g->q[LEV_LOG_SPEED];
    for (size_t i = 0; i < g->n; i++) {
        if (v[i] < 0.0) {
            add_event(ev, LEV_CLEAN_NEG_SPEED, g->line[i], t[i], v[i], 0.0);
            g->flags[i] |= LEV_QBIT(LEV_CLEAN_NEG_SPEED);
            v[i] = 0.0;
        }
        if (v[i] > o->speed_max_mps) {
            add_event(ev, LEV_CLEAN_SPEED_HIGH, g->line[i], t[i], v[i], NAN);
            g->flags[i] |= LEV_QBIT(LEV_CLEAN_SPEED_HIGH);
        }
    }
    for (size_t i = 1; i < g->n; i++) {
        if (!same_segment(g, i))
            continue;
        double a = (v[i] - v[i - 1]) / (t[i] - t[i - 1]);
        if (a > o->accel_max_mps2) {
            add_event(ev, LEV_CLEAN_ACCEL, g->line[i], t[i], a, NAN);
            g->flags[i] |= LEV_QBIT(LEV_CLEAN_ACCEL);
        } else if (-a > o->decel_max_mps2) {
            add_event(ev, LEV_CLEAN_DECEL, g->line[i], t[i], a, NAN);
            g->flags[i] |= LEV_QBIT(LEV_CLEAN_DECEL);
        }
    }
}

static void check_gps(lev_log *g, const lev_clean_options *o, events *ev)
{
    double *t = g->q[LEV_LOG_TIME], *la = g->q[LEV_LOG_LAT],
           *lo = g->q[LEV_LOG_LON];
    if (!la || !lo)
        return;
    int have = 0;
    double la_g = 0.0, lo_g = 0.0, t_g = 0.0;
    for (size_t i = 0; i < g->n; i++) {
        int bad = fabs(la[i]) > 90.0 || fabs(lo[i]) > 180.0 ||
                  (la[i] == 0.0 && lo[i] == 0.0);
        double d = NAN;
        if (!bad && have) {
            d = lev_haversine_m(la_g, lo_g, la[i], lo[i]);
            bad = d > o->gps_speed_max_mps * (t[i] - t_g) + o->gps_tol_m;
        }
        if (bad) {
            add_event(ev, LEV_CLEAN_GPS_GLITCH, g->line[i], t[i], d, NAN);
            g->flags[i] |= LEV_QBIT(LEV_CLEAN_GPS_GLITCH);
            continue;
        }
        /* the time of a fix is the first row that shows it: a receiver
         * holds its last position between fixes */
        if (!have || la[i] != la_g || lo[i] != lo_g)
            t_g = t[i];
        have = 1;
        la_g = la[i];
        lo_g = lo[i];
    }
}

static int check_altitude(lev_log *g, const lev_clean_options *o, events *ev)
{
    double *t = g->q[LEV_LOG_TIME], *z = g->q[LEV_LOG_ALT];
    if (!z)
        return LEV_OK;
    /* GPS altitude comes in steps (held between fixes).  A glitch is an
     * excursion: a step that jumps away from the level before by more than
     * alt_jump_m, holds its value and comes back within alt_window_s to
     * less than half that jump from the level before.  A shift that does
     * not come back is taken as the new level. */
    unsigned char *bad = calloc(g->n, 1);
    if (!bad)
        return LEV_E_NOMEM;
    size_t i = 1;
    while (i < g->n) {
        if (z[i] == z[i - 1] || bad[i - 1]) {
            i++;
            continue;
        }
        double before = z[i - 1], jump = z[i] - before;
        if (fabs(jump) <= o->alt_jump_m) {
            i++;
            continue;
        }
        /* the excursion: the rows from i on that hold its value (a real
         * hill changes the level step by step, a glitch holds one value) */
        size_t j = i;
        while (j < g->n && z[j] == z[i] && t[j] - t[i] <= o->alt_window_s)
            j++;
        int back = j < g->n && t[j] - t[i] <= o->alt_window_s &&
                   fabs(z[j] - before) < 0.5 * fabs(jump);
        if (back)
            for (size_t k = i; k < j; k++)
                bad[k] = 1;
        i = back ? j : i + 1;
    }
    /* replace each run of glitches by the line between its good ends */
    i = 0;
    while (i < g->n) {
        if (!bad[i]) {
            i++;
            continue;
        }
        size_t j = i;
        while (j < g->n && bad[j])
            j++;
        int has_a = i > 0, has_b = j < g->n;
        for (size_t k = i; k < j; k++) {
            double nz;
            if (has_a && has_b) {
                double w = (t[k] - t[i - 1]) / (t[j] - t[i - 1]);
                nz = z[i - 1] + w * (z[j] - z[i - 1]);
            } else {
                nz = has_a ? z[i - 1] : has_b ? z[j] : z[k];
            }
            add_event(ev, LEV_CLEAN_ALT_GLITCH, g->line[k], t[k], z[k], nz);
            g->flags[k] |= LEV_QBIT(LEV_CLEAN_ALT_GLITCH);
            z[k] = nz;
        }
        i = j;
    }
    free(bad);
    return LEV_OK;
}

/* a logged aux power a little below 0 (the parser refuses more): a
 * sensor's offset, set to 0 and counted */
static void clip_aux(lev_log *g, events *ev)
{
    double *aux = g->q[LEV_LOG_AUX];
    if (!aux)
        return;
    for (size_t i = 0; i < g->n; i++)
        if (aux[i] < 0.0) {
            add_event(ev, LEV_CLEAN_AUX_NEGATIVE, g->line[i],
                      g->q[LEV_LOG_TIME][i], aux[i], 0.0);
            g->flags[i] |= LEV_QBIT(LEV_CLEAN_AUX_NEGATIVE);
            aux[i] = 0.0;
        }
}

static void check_soc(lev_log *g, events *ev)
{
    double *soc = g->q[LEV_LOG_SOC];
    if (!soc)
        return;
    for (size_t i = 0; i < g->n; i++)
        if (soc[i] < 0.0 || soc[i] > 1.0) {
            add_event(ev, LEV_CLEAN_SOC_RANGE, g->line[i],
                      g->q[LEV_LOG_TIME][i], soc[i], NAN);
            g->flags[i] |= LEV_QBIT(LEV_CLEAN_SOC_RANGE);
        }
}

/* ------------------------------------------------------------------ */
/* Cleaning                                                             */
/* ------------------------------------------------------------------ */

int lev_log_clean(const lev_log *in, const lev_clean_options *o_in,
                  lev_log *out, lev_clean_report *rep, lev_error *err)
{
    if (out)
        memset(out, 0, sizeof *out);
    if (rep)
        memset(rep, 0, sizeof *rep);
    if (!in || !out || !rep || !in->q[LEV_LOG_TIME] || !in->q[LEV_LOG_SPEED])
        return lev_fail(err, LEV_E_INVALID, in ? in->file : "", 0, "",
                        "lev_log_clean: a log with time and speed, an output "
                        "log and a report are needed");
    const char *file = in->file;
    lev_clean_options o;
    if (o_in)
        o = *o_in;
    else
        lev_clean_options_default(&o);
    int rc = check_options(&o, file, err);
    if (rc)
        return rc;

    events ev = {rep, 0, 0};
    const double *t = in->q[LEV_LOG_TIME];
    size_t *keep = malloc(in->n * sizeof *keep);
    unsigned char *gap = calloc(in->n, 1);
    double *dts = malloc(in->n * sizeof *dts);
    if (!keep || !gap || !dts) {
        rc = lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
        goto fail;
    }

    /* 1. time order: drop duplicates and isolated backward stamps */
    size_t k = 0, back_run = 0, first_back = 0;
    for (size_t i = 0; i < in->n; i++) {
        double last = k ? t[keep[k - 1]] : 0.0;
        if (k && t[i] == last) {
            add_event(&ev, LEV_CLEAN_DUPLICATE, in->line[i], t[i], t[i], NAN);
            continue;
        }
        if (k && t[i] < last) {
            if (back_run++ == 0)
                first_back = i;
            add_event(&ev, LEV_CLEAN_BACKWARD, in->line[i], t[i], t[i], last);
            if ((int)back_run > o.backward_rows_max) {
                rc = lev_fail(err, LEV_E_INVALID, file, in->line[first_back],
                              in->column[LEV_LOG_TIME],
                              "time goes back from %g s (line %d) to %g s "
                              "and stays before it for more than %d rows: "
                              "this is not one trip in time order (split the "
                              "file or fix its clock)",
                              last, in->line[keep[k - 1]], t[first_back],
                              o.backward_rows_max);
                goto fail;
            }
            continue;
        }
        back_run = 0;
        keep[k++] = i;
    }
    if (k < 2) {
        rc = lev_fail(err, LEV_E_INVALID, file, in->line[in->n - 1],
                      in->column[LEV_LOG_TIME],
                      "fewer than 2 rows with increasing time are left "
                      "(%zu of %zu)",
                      k, in->n);
        goto fail;
    }

    /* 2. intervals: median, gaps, irregular steps */
    for (size_t j = 1; j < k; j++)
        dts[j - 1] = t[keep[j]] - t[keep[j - 1]];
    double *sorted = malloc((k - 1) * sizeof *sorted);
    if (!sorted) {
        rc = lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
        goto fail;
    }
    memcpy(sorted, dts, (k - 1) * sizeof *sorted);
    rep->dt_median_s = lev_sort_median(sorted, k - 1);
    free(sorted);
    rep->gap_threshold_s = o.gap_s > 0.0 ? o.gap_s : 2.0 * rep->dt_median_s;
    const double *v_in = in->q[LEV_LOG_SPEED];
    for (size_t j = 1; j < k; j++) {
        double dt = dts[j - 1];
        size_t i = keep[j];
        if (dt > rep->gap_threshold_s) {
            gap[i] = 1;
            add_event(&ev, LEV_CLEAN_GAP, in->line[i], t[i], dt, NAN);
            rep->gap_total_s += dt;
            if (dt > rep->gap_max_s) {
                rep->gap_max_s = dt;
                rep->gap_max_line = in->line[i];
            }
            if (o.gap_mode == LEV_GAP_BRIDGE)
                rep->gap_distance_m +=
                    0.5 * (fmax(v_in[i], 0.0) + fmax(v_in[keep[j - 1]], 0.0)) *
                    dt;
        } else if (fabs(dt - rep->dt_median_s) >
                   IRREGULAR_TOL * rep->dt_median_s) {
            add_event(&ev, LEV_CLEAN_IRREGULAR, in->line[i], t[i], dt, NAN);
        }
    }

    /* 3. split: segments start after gaps; one-row segments are dropped */
    size_t nk = 0, nseg = 0;
    size_t *seg = malloc((k + 1) * sizeof *seg);
    if (!seg) {
        rc = lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
        goto fail;
    }
    if (o.gap_mode == LEV_GAP_SPLIT) {
        size_t j = 0;
        while (j < k) {
            size_t e = j + 1;
            while (e < k && !gap[keep[e]])
                e++;
            if (e - j < 2) {
                add_event(&ev, LEV_CLEAN_SHORT_SEGMENT, in->line[keep[j]],
                          t[keep[j]], NAN, NAN);
            } else {
                seg[nseg++] = nk;
                for (size_t m = j; m < e; m++)
                    keep[nk++] = keep[m];
            }
            j = e;
        }
        if (nseg == 0) {
            free(seg);
            rc = lev_fail(err, LEV_E_INVALID, file, in->line[keep[0]],
                          in->column[LEV_LOG_TIME],
                          "splitting at every gap above %g s leaves no part "
                          "of 2 rows or more: bridge the gaps or raise the "
                          "gap threshold",
                          rep->gap_threshold_s);
            goto fail;
        }
    } else {
        seg[nseg++] = 0;
        nk = k;
    }
    seg[nseg] = nk;

    /* 4. the kept rows */
    unsigned mask = 0;
    for (int q = 0; q < LEV_LOG_QTY_COUNT; q++)
        if (in->q[q])
            mask |= LEV_QBIT(q);
    rc = lev_log_alloc(out, nk, mask, err);
    if (rc) {
        free(seg);
        goto fail;
    }
    lev_log_copy_meta(out, in);
    free(out->seg_start);
    out->seg_start = seg;
    out->nseg = nseg;
    for (size_t j = 0; j < nk; j++) {
        size_t i = keep[j];
        for (int q = 0; q < LEV_LOG_QTY_COUNT; q++)
            if (in->q[q])
                out->q[q][j] = in->q[q][i];
        out->line[j] = in->line[i];
        out->flags[j] = in->flags ? in->flags[i] : 0u;
        if (gap[i])
            out->flags[j] |= LEV_QBIT(LEV_CLEAN_GAP);
    }
    /* 5. values */
    check_speed(out, &o, &ev);
    check_gps(out, &o, &ev);
    if (check_altitude(out, &o, &ev)) {
        rc = lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
        goto fail;
    }
    check_soc(out, &ev);
    clip_aux(out, &ev);
    if (ev.nomem) {
        rc = lev_fail(err, LEV_E_NOMEM, file, 0, "",
                      "out of memory for the cleaning report");
        goto fail;
    }

    const double *to = out->q[LEV_LOG_TIME], *vo = out->q[LEV_LOG_SPEED];
    for (size_t j = 1; j < nk; j++)
        if (same_segment(out, j))
            rep->distance_sensor_m += 0.5 * (vo[j] + vo[j - 1]) *
                                      (to[j] - to[j - 1]);
    rep->duration_s = to[nk - 1] - to[0];
    rep->rows_read = in->n;
    rep->rows_kept = nk;
    rep->n_segments = nseg;
    if (rep->n_events > 1)
        qsort(rep->events, rep->n_events, sizeof *rep->events, cmp_event);
    free(keep);
    free(gap);
    free(dts);
    return LEV_OK;

fail:
    free(keep);
    free(gap);
    free(dts);
    lev_log_free(out);
    lev_clean_report_free(rep);
    return rc;
}

/* ------------------------------------------------------------------ */
/* Resampling                                                           */
/* ------------------------------------------------------------------ */

int lev_log_resample(const lev_log *in, size_t seg, double dt_s,
                     lev_log *out, lev_error *err)
{
    if (out)
        memset(out, 0, sizeof *out);
    if (!in || !out || !in->q[LEV_LOG_TIME])
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_log_resample: no log given");
    const char *file = in->file;
    if (!isfinite(dt_s) || dt_s <= 0.0 || dt_s > 10.0)
        return lev_fail(err, LEV_E_INVALID, file, 0, "dt_s",
                        "time step %g s is not valid: it must be a finite "
                        "number > 0 and <= 10 s",
                        dt_s);
    size_t nseg = in->nseg ? in->nseg : 1;
    if (seg >= nseg)
        return lev_fail(err, LEV_E_INVALID, file, 0, "segment",
                        "segment %zu does not exist (the log has %zu)",
                        seg + 1, nseg);
    size_t a = in->seg_start ? in->seg_start[seg] : 0;
    size_t b = in->seg_start ? in->seg_start[seg + 1] : in->n;
    if (b < a + 2)
        return lev_fail(err, LEV_E_INVALID, file, 0, "segment",
                        "segment %zu has fewer than 2 rows", seg + 1);
    const double *t = in->q[LEV_LOG_TIME];
    for (size_t i = a + 1; i < b; i++)
        if (!(t[i] > t[i - 1]))
            return lev_fail(err, LEV_E_INVALID, file, in->line[i],
                            in->column[LEV_LOG_TIME],
                            "time %g s is not after %g s: clean the log "
                            "before resampling it",
                            t[i], t[i - 1]);
    double span_s = t[b - 1] - t[a];
    if (span_s / dt_s > RESAMPLE_MAX)
        return lev_fail(err, LEV_E_INVALID, file, in->line[b - 1],
                        in->column[LEV_LOG_TIME],
                        "the log runs from %g s (line %d) to %g s: at a %g s "
                        "step that is more than %.0f samples; a time stamp "
                        "this far off is a glitch (remove the row) or the "
                        "time column's unit is wrong",
                        t[a], in->line[a], t[b - 1], dt_s, RESAMPLE_MAX);
    size_t n = (size_t)floor(span_s / dt_s + NODE_EPS) + 1;
    unsigned mask = 0;
    for (int q = 0; q < LEV_LOG_QTY_COUNT; q++)
        if (in->q[q])
            mask |= LEV_QBIT(q);
    int rc = lev_log_alloc(out, n, mask, err);
    if (rc)
        return rc;
    lev_log_copy_meta(out, in);
    if (nseg > 1) {
        snprintf(out->name, sizeof out->name, "%.40s_part%u", in->name,
                 (unsigned)((seg + 1) % 100000u));
    }
    size_t j = a;
    for (size_t k = 0; k < n; k++) {
        double tk = t[a] + (double)k * dt_s;
        if (tk > t[b - 1])
            tk = t[b - 1];
        while (j + 2 < b && t[j + 1] <= tk)
            j++;
        double w = (tk - t[j]) / (t[j + 1] - t[j]);
        if (w < NODE_EPS)
            w = 0.0;
        else if (w > 1.0 - NODE_EPS)
            w = 1.0;
        for (int q = 1; q < LEV_LOG_QTY_COUNT; q++) {
            if (!in->q[q])
                continue;
            double x0 = in->q[q][j], x1 = in->q[q][j + 1];
            /* a posted limit is a step along the road: the sample's at or
             * before the time, never a value between two limits */
            if (q == LEV_LOG_LIMIT)
                out->q[q][k] = w == 1.0 ? x1 : x0;
            else
                out->q[q][k] = w == 0.0 ? x0 : w == 1.0 ? x1 : x0 + w * (x1 - x0);
        }
        out->q[LEV_LOG_TIME][k] = tk;
        out->line[k] = in->line[w == 1.0 ? j + 1 : j];
        unsigned fa = in->flags ? in->flags[j] : 0u;
        unsigned fb = in->flags ? in->flags[j + 1] : 0u;
        out->flags[k] = w == 0.0 ? fa : w == 1.0 ? fb : (fa | fb);
    }
    return LEV_OK;
}

int lev_log_to_cycle(const lev_log *log, double dt_s,
                     const double *grade_rad, lev_cycle *out, lev_error *err)
{
    if (out)
        memset(out, 0, sizeof *out);
    if (!log || !out || !log->q[LEV_LOG_SPEED])
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_log_to_cycle: a log with speed is needed");
    int rc = lev_cycle_alloc(out, log->n, dt_s, err);
    if (rc)
        return rc;
    for (size_t i = 0; i < log->n; i++) {
        double v = log->q[LEV_LOG_SPEED][i];
        if (!(v >= 0.0)) {
            lev_cycle_free(out);
            return lev_fail(err, LEV_E_INVALID, log->file, log->line[i],
                            log->column[LEV_LOG_SPEED],
                            "negative speed %g m/s: clean the log first", v);
        }
        /* cleaning flags an implausible speed but keeps it (it may be the
         * unit that is wrong); a cycle cannot take it */
        if (!(v <= LEV_CYCLE_SPEED_MAX_MPS)) {
            lev_cycle_free(out);
            return lev_fail(err, LEV_E_INVALID, log->file, log->line[i],
                            log->column[LEV_LOG_SPEED],
                            "speed %g km/h is above the %g km/h a drive cycle "
                            "may ask for: check the speed column's unit",
                            v * 3.6, LEV_CYCLE_SPEED_MAX_MPS * 3.6);
        }
        out->speed_mps[i] = v;
    }
    if (grade_rad) {
        out->grade_rad = malloc(log->n * sizeof *out->grade_rad);
        if (!out->grade_rad) {
            lev_cycle_free(out);
            return lev_fail(err, LEV_E_NOMEM, log->file, 0, "",
                            "out of memory");
        }
        memcpy(out->grade_rad, grade_rad, log->n * sizeof *out->grade_rad);
        /* the model takes slopes within +-0.8 rad (80 %): a steeper one
         * from the altitude is noise, said with its row, never clamped */
        for (size_t i = 0; i < log->n; i++) {
            double g = grade_rad[i];
            if (!(g > -0.8 && g < 0.8)) {
                lev_cycle_free(out);
                return lev_fail(err, LEV_E_INVALID, log->file, log->line[i],
                                log->column[LEV_LOG_ALT][0] ? log->column[LEV_LOG_ALT] : "grade",
                                "grade %g rad from the altitude is beyond the "
                                "model's +-0.8 rad (80 %%): the altitude is too "
                                "noisy there; use a longer grade window or no "
                                "grade", g);
            }
        }
    }
    if (log->q[LEV_LOG_AMBIENT]) {
        /* the logged ambient, for the thermal model */
        out->ambient_C = malloc(log->n * sizeof *out->ambient_C);
        if (!out->ambient_C) {
            lev_cycle_free(out);
            return lev_fail(err, LEV_E_NOMEM, log->file, 0, "", "out of memory");
        }
        memcpy(out->ambient_C, log->q[LEV_LOG_AMBIENT],
               log->n * sizeof *out->ambient_C);
    }
    if (log->q[LEV_LOG_AUX]) {
        out->aux_W = malloc(log->n * sizeof *out->aux_W);
        if (!out->aux_W) {
            lev_cycle_free(out);
            return lev_fail(err, LEV_E_NOMEM, log->file, 0, "", "out of memory");
        }
        memcpy(out->aux_W, log->q[LEV_LOG_AUX], log->n * sizeof *out->aux_W);
    }
    snprintf(out->name, sizeof out->name, "%s", log->name);
    return LEV_OK;
}

/* Altitude at distance x on the rows [a, b) with distances s (non-
 * decreasing): linear between the rows around x, the first row at x when
 * several share it. */
static double alt_at(const double *s, const double *z, size_t a, size_t b,
                     double x)
{
    if (x <= s[a])
        return z[a];
    if (x >= s[b - 1])
        return z[b - 1];
    size_t lo = a, hi = b - 1; /* s[lo] < x <= s[hi] */
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (s[mid] < x)
            lo = mid;
        else
            hi = mid;
    }
    double w = (x - s[lo]) / (s[hi] - s[lo]);
    return z[lo] + w * (z[hi] - z[lo]);
}

int lev_log_grade(const lev_log *log, size_t seg, double window_m,
                  double *grade_rad, lev_error *err)
{
    if (!log || !grade_rad || !log->q[LEV_LOG_SPEED])
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_log_grade: a log and an output are needed");
    if (!log->q[LEV_LOG_ALT])
        return lev_fail(err, LEV_E_INVALID, log->file, log->header_line,
                        "alt", "the log has no altitude");
    if (!isfinite(window_m) || window_m <= 0.0)
        return lev_fail(err, LEV_E_INVALID, log->file, 0, "window_m",
                        "grade window %g m is not valid: it must be > 0",
                        window_m);
    size_t nseg = log->nseg ? log->nseg : 1;
    if (seg >= nseg)
        return lev_fail(err, LEV_E_INVALID, log->file, 0, "segment",
                        "segment %zu does not exist", seg + 1);
    size_t a = log->seg_start ? log->seg_start[seg] : 0;
    size_t b = log->seg_start ? log->seg_start[seg + 1] : log->n;
    const double *t = log->q[LEV_LOG_TIME], *v = log->q[LEV_LOG_SPEED],
                 *z = log->q[LEV_LOG_ALT];
    double *s = malloc(log->n * sizeof *s);
    if (!s)
        return lev_fail(err, LEV_E_NOMEM, log->file, 0, "", "out of memory");
    s[a] = 0.0;
    for (size_t i = a + 1; i < b; i++)
        s[i] = s[i - 1] +
               0.5 * (fmax(v[i], 0.0) + fmax(v[i - 1], 0.0)) * (t[i] - t[i - 1]);
    double h = 0.5 * window_m;
    for (size_t i = a; i < b; i++) {
        double lo = fmax(s[i] - h, s[a]), hi = fmin(s[i] + h, s[b - 1]);
        grade_rad[i - a] =
            hi - lo < 0.25 * window_m
                ? 0.0
                : atan((alt_at(s, z, a, b, hi) - alt_at(s, z, a, b, lo)) /
                       (hi - lo));
    }
    free(s);
    return LEV_OK;
}
