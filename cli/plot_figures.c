/* The figure kinds: what each draws from a run, a range test or a cycle.
 * Every series drawn also goes to the data file under the name given here
 * (docs/plots.md lists them), so that a test can compare it with the
 * simulation's own outputs. */
#include "plot.h"

#ifdef LEVSIM_HAVE_PLPLOT

#include "levsim/cycle_stats.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846
#define RPM_PER_RADPS (30.0 / PI)

/* Scratch arrays of one figure, freed together. */
#define SCRATCH_MAX 16
typedef struct scratch {
    double *p[SCRATCH_MAX];
    int n, failed;
} scratch;

static double *vec(scratch *s, size_t n)
{
    if (s->n >= SCRATCH_MAX) {
        s->failed = 1;
        return NULL;
    }
    double *v = calloc(n ? n : 1, sizeof *v);
    if (!v)
        s->failed = 1;
    s->p[s->n++] = v;
    return v;
}

static void scratch_free(scratch *s)
{
    for (int k = 0; k < s->n; k++)
        free(s->p[k]);
    s->n = 0;
}

/* Titles name what was simulated. */
static void run_title(char *buf, size_t n, const plot_input *in, const char *what)
{
    snprintf(buf, n, "%s on %s: %s", in->veh->name, in->cyc->name, what);
}

static void no_memory(plot_ctx *c)
{
    plot_layout(c, 1, 0.0, "levsim: out of memory while drawing this figure");
}

/* Range of a set of series, optionally holding zero. */
static void range_of(const double *const *v, int nv, size_t n, int zero,
                     double *lo, double *hi)
{
    plot_extent e;
    plot_extent_init(&e);
    for (int k = 0; k < nv; k++)
        plot_extent_add(&e, v[k], n);
    if (zero)
        plot_extent_value(&e, 0.0);
    plot_extent_range(&e, lo, hi, 0.0, 1.0);
}

/* The time axis of a run. */
static void time_axis(const plot_input *in, double *t, double *x0, double *x1)
{
    for (size_t i = 0; i < in->nsteps; i++)
        t[i] = in->steps[i].time_s;
    *x0 = t[0];
    *x1 = t[in->nsteps - 1];
    plot_nice_range(x0, x1);
}

/* ---- checks ------------------------------------------------------------- */

static int check_run(const plot_input *in, char *why, size_t n)
{
    if (!in->steps || in->nsteps < 2) {
        snprintf(why, n, "the run has fewer than 2 steps: nothing to draw");
        return -1;
    }
    return 0;
}

static int check_cvt_map(const plot_input *in, char *why, size_t n)
{
    if (in->veh->gearbox != LEV_GEARBOX_CVT) {
        snprintf(why, n, "vehicle '%s' has a fixed-ratio gearbox (ratio %g): "
                 "it has no CVT map to draw (the figure needs gearbox.type = "
                 "\"cvt\")", in->veh->name, in->veh->ratio_min);
        return -1;
    }
    if (in->veh->cvt_map.nx < 2 || in->veh->cvt_map.ny < 2) {
        snprintf(why, n, "vehicle '%s': the CVT map has fewer than 2 x 2 nodes",
                 in->veh->name);
        return -1;
    }
    return check_run(in, why, n);
}

static int complete_reps(const plot_input *in)
{
    int k = 0;
    for (size_t i = 0; i < in->nreps; i++)
        k += in->reps[i].complete != 0;
    return k;
}

static int check_range(const plot_input *in, char *why, size_t n)
{
    if (!in->reps || complete_reps(in) == 0) {
        snprintf(why, n, "the range test stopped within its first repetition "
                 "of %s: no complete repetition to draw", in->cyc->name);
        return -1;
    }
    return 0;
}

static int check_cycle(const plot_input *in, char *why, size_t n)
{
    if (!in->cyc || in->cyc->n < 2) {
        snprintf(why, n, "the cycle has fewer than 2 samples: nothing to draw");
        return -1;
    }
    return 0;
}

/* ---- speed: cycle vs real speed, resistant power (3.2, 3.9) ------------- */

static void draw_speed(plot_ctx *c, const plot_input *in)
{
    scratch s = {0};
    size_t n = in->nsteps;
    double *t = vec(&s, n), *vt = vec(&s, n), *v = vec(&s, n),
           *pr = vec(&s, n), *pm = vec(&s, n);
    if (s.failed) {
        no_memory(c);
        scratch_free(&s);
        return;
    }
    double x0, x1, y0, y1;
    time_axis(in, t, &x0, &x1);
    for (size_t i = 0; i < n; i++) {
        const lev_step *st = &in->steps[i];
        vt[i] = st->speed_target_mps * 3.6;
        v[i] = st->speed_mps * 3.6;
        pr[i] = st->p_wheel_W / 1000.0;
        pm[i] = st->p_motor_mech_W / 1000.0;
    }
    char title[400];
    run_title(title, sizeof title, in, "cycle and real speed, resistant power");
    plot_layout(c, 2, 0.0, title);

    const double *sp[] = {vt, v};
    range_of(sp, 2, n, 1, &y0, &y1);
    plot_panel(c, 0, x0, x1, y0, y1, "time [s]", "speed [km/h]", 1);
    plot_line(c, PLOT_S_REF, "speed_target_kmh", "cycle speed", t, vt, n);
    plot_line(c, PLOT_S_A, "speed_kmh", "real speed", t, v, n);
    plot_panel_finish(c);

    const double *pw[] = {pr, pm};
    range_of(pw, 2, n, 1, &y0, &y1);
    plot_panel(c, 1, x0, x1, y0, y1, "time [s]", "power [kW]", 1);
    plot_line(c, PLOT_S_A, "p_wheel_kW", "resistant power P#dr#u (wheels)", t, pr, n);
    plot_line(c, PLOT_S_B, "p_motor_mech_kW", "motor mechanical power P#dm#u", t,
              pm, n);
    plot_panel_finish(c);
    scratch_free(&s);
}

/* ---- the motor's envelope ----------------------------------------------- */

#define ENV_N 241

/* Peak torque over 0 .. the motor's top speed, then the drop to zero:
 * ENV_N + 1 points, x in rpm.  Returns the number of points. */
static int envelope(const lev_vehicle *v, double factor, double *x, double *y)
{
    double wmax = v->motor_max_speed_radps;
    for (int k = 0; k < ENV_N; k++) {
        double w = wmax * k / (ENV_N - 1);
        x[k] = w * RPM_PER_RADPS;
        y[k] = factor * lev_table1_eval(&v->motor_peak_torque, w, NULL);
    }
    x[ENV_N] = x[ENV_N - 1];
    y[ENV_N] = 0.0;
    return ENV_N + 1;
}

static double derate_factor(const lev_vehicle *v)
{
    return v->motor_rated_power_W / v->motor_peak_power_W;
}

/* Axis ranges of the torque-speed plane: 0 .. top speed, +-peak torque. */
static void motor_plane(const plot_input *in, const double *ex, const double *ey,
                        int ne, double *x1, double *y1)
{
    double xmax = ex[ne - 1], tmax = 0.0;
    for (int k = 0; k < ne; k++)
        tmax = ey[k] > tmax ? ey[k] : tmax;
    for (size_t i = 0; i < in->nsteps; i++) {
        double w = in->steps[i].omega_motor_radps * RPM_PER_RADPS;
        double t = fabs(in->steps[i].torque_motor_Nm);
        xmax = w > xmax ? w : xmax;
        tmax = t > tmax ? t : tmax;
    }
    double lo = 0.0;
    *x1 = xmax;
    plot_nice_range(&lo, x1);
    lo = 0.0;
    *y1 = tmax * 1.06;
    plot_nice_range(&lo, y1);
}

/* Working points: split into those with the motor derated and the rest. */
static void working_points(plot_ctx *c, const plot_input *in, scratch *s,
                           int marker)
{
    size_t n = in->nsteps, na = 0, nb = 0;
    double *xa = vec(s, n), *ya = vec(s, n), *xb = vec(s, n), *yb = vec(s, n);
    if (s->failed)
        return;
    for (size_t i = 0; i < n; i++) {
        const lev_step *st = &in->steps[i];
        double w = st->omega_motor_radps * RPM_PER_RADPS;
        /* the step that ends at standstill brakes with a torque at a speed
         * that is 0 only at its end: not a working point of the machine */
        if (!(w > 0.0) && st->torque_motor_Nm != 0.0)
            continue;
        if (st->flags & LEV_F_DERATED) {
            xb[nb] = w;
            yb[nb++] = st->torque_motor_Nm;
        } else {
            xa[na] = w;
            ya[na++] = st->torque_motor_Nm;
        }
    }
    plot_points(c, PLOT_S_A, marker, "torque_motor_Nm", "working points", xa,
                ya, na);
    if (nb)
        plot_points(c, PLOT_S_B, PLOT_M_TRIANGLE, "torque_motor_derated_Nm",
                    "derated points", xb, yb, nb);
}

static void envelope_lines(plot_ctx *c, const lev_vehicle *v, const double *ex,
                           const double *ey, const double *dy, double *neg,
                           int ne)
{
    plot_line(c, PLOT_S_ENVELOPE, "torque_peak_Nm", "peak torque",
              ex, ey, (size_t)ne);
    for (int k = 0; k < ne; k++)
        neg[k] = -ey[k];
    plot_line(c, PLOT_S_ENVELOPE, NULL, NULL, ex, neg, (size_t)ne);
    if (v->derate != LEV_DERATE_NONE) {
        plot_line(c, PLOT_S_ENVELOPE2, "torque_derated_Nm", "derated (rated power)",
                  ex, dy, (size_t)ne);
        for (int k = 0; k < ne; k++)
            neg[k] = -dy[k];
        plot_line(c, PLOT_S_ENVELOPE2, NULL, NULL, ex, neg, (size_t)ne);
    }
}

/* ---- torque: working points on the torque-speed envelope (3.3, 3.10) ---- */

static void draw_torque(plot_ctx *c, const plot_input *in)
{
    scratch s = {0};
    double *ex = vec(&s, ENV_N + 1), *ey = vec(&s, ENV_N + 1),
           *dx = vec(&s, ENV_N + 1), *dy = vec(&s, ENV_N + 1),
           *neg = vec(&s, ENV_N + 1);
    if (s.failed) {
        no_memory(c);
        scratch_free(&s);
        return;
    }
    const lev_vehicle *v = in->veh;
    int ne = envelope(v, 1.0, ex, ey);
    envelope(v, derate_factor(v), dx, dy);
    double x1, y1;
    motor_plane(in, ex, ey, ne, &x1, &y1);
    char title[400];
    run_title(title, sizeof title, in, "working points on the motor torque-speed envelope");
    plot_layout(c, 1, 0.0, title);
    plot_panel(c, 0, 0.0, x1, -y1, y1, "motor speed [rpm]", "motor torque T#dm#u [N m]", 1);
    envelope_lines(c, v, ex, ey, dy, neg, ne);
    working_points(c, in, &s, PLOT_M_DOT);
    plot_note(c, 0.985, 0.93, 1.0, "motoring");
    plot_note(c, 0.985, 0.04, 1.0, "braking (regeneration)");
    plot_panel_finish(c);
    scratch_free(&s);
}

/* ---- efficiency: working points on the efficiency map (3.4, 3.11, 5.3) -- */

static void draw_efficiency(plot_ctx *c, const plot_input *in)
{
    enum { NX = 91, NY = 81 };
    scratch s = {0};
    double *ex = vec(&s, ENV_N + 1), *ey = vec(&s, ENV_N + 1),
           *dx = vec(&s, ENV_N + 1), *dy = vec(&s, ENV_N + 1),
           *neg = vec(&s, ENV_N + 1), *z = vec(&s, (size_t)NX * NY),
           *mx = vec(&s, ENV_N + 5), *my = vec(&s, ENV_N + 5);
    if (s.failed) {
        no_memory(c);
        scratch_free(&s);
        return;
    }
    const lev_vehicle *v = in->veh;
    int ne = envelope(v, 1.0, ex, ey);
    envelope(v, derate_factor(v), dx, dy);
    double x1, y1;
    motor_plane(in, ex, ey, ne, &x1, &y1);

    /* the map as the model reads it (bilinear, held at its edges), and its
     * range inside the envelope */
    double zlo = 1.0, zhi = 0.0;
    for (int i = 0; i < NX; i++) {
        double rpm = x1 * i / (NX - 1), w = rpm / RPM_PER_RADPS;
        double tpk = w <= v->motor_max_speed_radps
                         ? lev_table1_eval(&v->motor_peak_torque, w, NULL) : 0.0;
        for (int j = 0; j < NY; j++) {
            double t = -y1 + 2.0 * y1 * j / (NY - 1);
            double e = lev_table2_eval(&v->motor_eff, t, w, NULL);
            z[i * NY + j] = e;
            if (fabs(t) <= tpk) {
                zlo = e < zlo ? e : zlo;
                zhi = e > zhi ? e : zhi;
            }
        }
    }
    if (zhi < zlo) {
        zlo = 0.0;
        zhi = 1.0;
    }
    double lev[32];
    double step = 0.05;
    double l0 = floor(zlo / step + 1e-9) * step, l1 = ceil(zhi / step - 1e-9) * step;
    if ((l1 - l0) / step > 20) {
        step = 0.1;
        l0 = floor(zlo / step + 1e-9) * step;
        l1 = ceil(zhi / step - 1e-9) * step;
    }
    if (l1 <= l0)
        l1 = l0 + step;
    int nlev = 0;
    for (double l = l0; l <= l1 + 1e-9 && nlev < 32; l += step)
        lev[nlev++] = l;

    char title[400];
    run_title(title, sizeof title, in, "working points on the motor efficiency map");
    plot_layout(c, 1, 7.5, title);
    plot_panel(c, 0, 0.0, x1, -y1, y1, "motor speed [rpm]", "motor torque T#dm#u [N m]", 0);
    plot_shades(c, z, NX, NY, 0.0, x1, -y1, y1, lev, nlev);
    plot_contours(c, z, NX, NY, 0.0, x1, -y1, y1, lev + 1, nlev - 2, 0);
    /* what the motor cannot reach is masked: above the envelope, below its
     * mirror, and beyond the top speed */
    for (int sign = 1; sign >= -1; sign -= 2) {
        int m = 0;
        for (int k = 0; k < ne; k++) {
            mx[m] = ex[k];
            my[m++] = sign * ey[k];
        }
        mx[m] = x1;
        my[m++] = 0.0;
        mx[m] = x1;
        my[m++] = sign * y1;
        mx[m] = 0.0;
        my[m++] = sign * y1;
        plot_mask(c, mx, my, m);
    }
    envelope_lines(c, v, ex, ey, dy, neg, ne);
    working_points(c, in, &s, PLOT_M_RING);
    plot_colorbar(c, "η#dm#u [-]", lev, nlev, "%.2f", 0);
    plot_panel_finish(c);
    scratch_free(&s);
}

/* ---- cvt: ratio and motor speed over time (3.5) ------------------------- */

static void draw_cvt(plot_ctx *c, const plot_input *in)
{
    scratch s = {0};
    size_t n = in->nsteps;
    double *t = vec(&s, n), *r = vec(&s, n), *w = vec(&s, n);
    if (s.failed) {
        no_memory(c);
        scratch_free(&s);
        return;
    }
    double x0, x1, y0, y1;
    time_axis(in, t, &x0, &x1);
    for (size_t i = 0; i < n; i++) {
        r[i] = in->steps[i].ratio_gearbox;
        w[i] = in->steps[i].omega_motor_radps * RPM_PER_RADPS;
    }
    const lev_vehicle *v = in->veh;
    int cvt = v->gearbox == LEV_GEARBOX_CVT;
    char title[400];
    run_title(title, sizeof title, in,
              cvt ? "CVT ratio and motor speed" : "gearbox ratio (fixed) and motor speed");
    plot_layout(c, 2, 0.0, title);
    y0 = v->ratio_min;
    y1 = cvt ? v->ratio_max : v->ratio_min;
    for (size_t i = 0; i < n; i++) {
        y0 = r[i] < y0 ? r[i] : y0;
        y1 = r[i] > y1 ? r[i] : y1;
    }
    /* a little room around the ratios; a fixed ratio sits mid-axis */
    double pad = y1 - y0 > 1e-9 ? 0.05 * (y1 - y0) : 0.1 * fabs(y1) + 0.1;
    y0 -= pad;
    y1 += pad;
    plot_nice_range(&y0, &y1);
    plot_panel(c, 0, x0, x1, y0, y1, "time [s]", "gearbox ratio τ#dg#u [-]", 1);
    plot_line(c, PLOT_S_A, "ratio_gearbox", cvt ? "CVT ratio" : "fixed ratio", t, r, n);
    plot_panel_finish(c);

    const double *wv[] = {w};
    range_of(wv, 1, n, 1, &y0, &y1);
    plot_panel(c, 1, x0, x1, y0, y1, "time [s]", "motor speed [rpm]", 1);
    plot_line(c, PLOT_S_B, "motor_speed_rpm", "motor speed", t, w, n);
    plot_panel_finish(c);
    scratch_free(&s);
}

/* ---- cvt-map: the CVT map with the admissible ratios (2.6, 2.7) --------- */

static void draw_cvt_map(plot_ctx *c, const plot_input *in)
{
    enum { NX = 91, NY = 81 };
    const lev_vehicle *v = in->veh;
    const lev_table2 *map = &v->cvt_map;
    size_t n = in->nsteps;
    scratch s = {0};
    double *z = vec(&s, (size_t)NX * NY), *px = vec(&s, n), *py = vec(&s, n);
    if (s.failed) {
        no_memory(c);
        scratch_free(&s);
        return;
    }
    double x0 = map->x[0], x1 = map->x[map->nx - 1];
    double y0 = map->y[0] / 1000.0, y1 = map->y[map->ny - 1] / 1000.0;
    for (int i = 0; i < NX; i++) {
        double w = x0 + (x1 - x0) * i / (NX - 1);
        for (int j = 0; j < NY; j++) {
            double p = (y0 + (y1 - y0) * j / (NY - 1)) * 1000.0;
            z[i * NY + j] = lev_table2_eval(map, w, p, NULL);
        }
    }
    /* bands centred on the admissible ratios (the ratio the model uses after
     * snapping), and isolines of the unsnapped map where the snapped ratio
     * changes: the boundaries between admissible ratios, half-way between
     * them.  (Isolines at the ratios themselves put the end ones on the
     * map's clamped plateaus, where they are staircases along the
     * plateau's edge, not lines.) */
    int nr = v->ratio_count > 1 ? v->ratio_count : 2;
    if (nr > 30)
        nr = 30;
    double stepr = (v->ratio_max - v->ratio_min) / (nr - 1);
    double edges[32], iso[32];
    for (int k = 0; k <= nr; k++)
        edges[k] = v->ratio_min + (k - 0.5) * stepr;
    int niso = nr - 1;
    for (int k = 0; k < niso; k++) {
        iso[k] = v->ratio_min + (k + 0.5) * stepr;
        plot_data_row(c, "isoline_ratio", iso[k], NAN, NAN);
    }
    for (size_t i = 0; i < n; i++) {
        px[i] = in->steps[i].omega_fd_radps;
        py[i] = in->steps[i].p_wheel_W / 1000.0;
    }
    char title[400];
    run_title(title, sizeof title, in, "CVT map τ#dg#u(ω#dfd#u, P#dr#u) and admissible ratios");
    plot_layout(c, 1, 7.5, title);
    plot_panel(c, 0, x0, x1, y0, y1, "final-drive speed ω#dfd#u [rad/s]",
               "resistant power P#dr#u [kW]", 0);
    plot_shades(c, z, NX, NY, x0, x1, y0, y1, edges, nr + 1);
    plot_contours(c, z, NX, NY, x0, x1, y0, y1, iso, niso, 3);
    plot_points(c, PLOT_S_A, PLOT_M_RING, "p_wheel_kW", "working points of the run",
                px, py, n);
    plot_colorbar(c, "τ#dg#u", edges, nr + 1, "%.2f", 1);
    plot_panel_finish(c);
    scratch_free(&s);
}

/* ---- power: mechanical vs electrical, motor vs battery (3.6) ------------ */

static void draw_power(plot_ctx *c, const plot_input *in)
{
    scratch s = {0};
    size_t n = in->nsteps;
    double *t = vec(&s, n), *pm = vec(&s, n), *pe = vec(&s, n), *pb = vec(&s, n);
    if (s.failed) {
        no_memory(c);
        scratch_free(&s);
        return;
    }
    double x0, x1, y0, y1;
    time_axis(in, t, &x0, &x1);
    for (size_t i = 0; i < n; i++) {
        pm[i] = in->steps[i].p_motor_mech_W / 1000.0;
        pe[i] = in->steps[i].p_motor_elec_W / 1000.0;
        pb[i] = in->steps[i].p_battery_W / 1000.0;
    }
    char title[400];
    run_title(title, sizeof title, in, "motor and battery power");
    plot_layout(c, 2, 0.0, title);
    const double *a[] = {pm, pe, pb};
    range_of(a, 3, n, 1, &y0, &y1);
    plot_panel(c, 0, x0, x1, y0, y1, "time [s]", "power [kW]", 1);
    plot_line(c, PLOT_S_A, "p_motor_mech_kW", "motor mechanical", t, pm, n);
    plot_line(c, PLOT_S_B, "p_motor_elec_kW", "motor electrical", t, pe, n);
    plot_panel_finish(c);
    plot_panel(c, 1, x0, x1, y0, y1, "time [s]", "power [kW]", 1);
    plot_line(c, PLOT_S_B, NULL, "motor electrical", t, pe, n);
    plot_line(c, PLOT_S_C, "p_battery_kW", "battery (terminals)", t, pb, n);
    plot_panel_finish(c);
    scratch_free(&s);
}

/* ---- battery: R, OCV and current (3.7, 3.14) ---------------------------- */

static void draw_battery(plot_ctx *c, const plot_input *in)
{
    scratch s = {0};
    size_t n = in->nsteps;
    double *t = vec(&s, n), *r = vec(&s, n), *ocv = vec(&s, n),
           *u = vec(&s, n), *cur = vec(&s, n), *tb = vec(&s, n), *ta = vec(&s, n);
    int thermal = in->veh->thermal;
    if (s.failed) {
        no_memory(c);
        scratch_free(&s);
        return;
    }
    double x0, x1, y0, y1;
    time_axis(in, t, &x0, &x1);
    for (size_t i = 0; i < n; i++) {
        r[i] = in->steps[i].r_ohm * 1000.0;
        ocv[i] = in->steps[i].ocv_V;
        u[i] = in->steps[i].voltage_V;
        cur[i] = in->steps[i].current_A;
        tb[i] = in->steps[i].battery_temp_C;
        ta[i] = in->steps[i].ambient_C;
    }
    char title[400];
    run_title(title, sizeof title, in, "battery resistance, voltage and current");
    /* with the temperature model, the pack's temperature below */
    plot_layout(c, thermal ? 4 : 3, 0.0, title);
    const double *a[] = {r};
    /* from 0: a change of a few hundredths of a milliohm must look as
     * small as it is (auto-scaled, 26.94-27.00 mOhm filled the panel) */
    range_of(a, 1, n, 1, &y0, &y1);
    plot_panel(c, 0, x0, x1, y0, y1, "time [s]", "resistance R [mΩ]", 1);
    plot_line(c, PLOT_S_A, "r_mohm", thermal ? "internal resistance R(SOC, T)"
                                             : "internal resistance R(SOC)", t, r, n);
    plot_panel_finish(c);
    const double *b[] = {ocv, u};
    range_of(b, 2, n, 0, &y0, &y1);
    plot_panel(c, 1, x0, x1, y0, y1, "time [s]", "voltage [V]", 1);
    plot_line(c, PLOT_S_A, "ocv_V", thermal ? "open-circuit voltage OCV(SOC, T)"
                                            : "open-circuit voltage OCV(SOC)", t, ocv, n);
    plot_line(c, PLOT_S_B, "voltage_V", "terminal voltage", t, u, n);
    plot_panel_finish(c);
    const double *d[] = {cur};
    range_of(d, 1, n, 1, &y0, &y1);
    plot_panel(c, 2, x0, x1, y0, y1, "time [s]", "current I [A]", 1);
    plot_line(c, PLOT_S_C, "current_A", "current (> 0 discharging)", t, cur, n);
    plot_panel_finish(c);
    if (thermal) {
        const double *e[] = {tb, ta};
        range_of(e, 2, n, 0, &y0, &y1);
        plot_panel(c, 3, x0, x1, y0, y1, "time [s]", "temperature [°C]", 1);
        plot_line(c, PLOT_S_REF, "ambient_C", "ambient", t, ta, n);
        plot_line(c, PLOT_S_B, "battery_temp_C", "battery pack", t, tb, n);
        plot_panel_finish(c);
    }
    scratch_free(&s);
}

/* ---- soc (3.8, 3.15) ---------------------------------------------------- */

static void draw_soc(plot_ctx *c, const plot_input *in)
{
    scratch s = {0};
    size_t n = in->nsteps;
    double *t = vec(&s, n), *soc = vec(&s, n);
    if (s.failed) {
        no_memory(c);
        scratch_free(&s);
        return;
    }
    double x0, x1, y0, y1;
    time_axis(in, t, &x0, &x1);
    for (size_t i = 0; i < n; i++)
        soc[i] = in->steps[i].soc * 100.0;
    char title[400];
    run_title(title, sizeof title, in, "battery state of charge");
    plot_layout(c, 1, 0.0, title);
    const double *a[] = {soc};
    range_of(a, 1, n, 0, &y0, &y1);
    plot_panel(c, 0, x0, x1, y0, y1, "time [s]", "SOC [%]", 1);
    plot_line(c, PLOT_S_A, "soc_pct", "state of charge", t, soc, n);
    double floor_pct = in->veh->soc_min * 100.0;
    if (floor_pct > y0 && floor_pct < y1)
        plot_hline(c, PLOT_S_ENVELOPE2, "SOC floor (battery.soc_min)", floor_pct);
    plot_panel_finish(c);
    scratch_free(&s);
}

/* ---- range: the range test's consumption per repetition ----------------- */

static void draw_range(plot_ctx *c, const plot_input *in)
{
    scratch s = {0};
    size_t n = (size_t)complete_reps(in);
    double *k = vec(&s, n), *wh = vec(&s, n), *whi = vec(&s, n),
           *ah = vec(&s, n), *soc = vec(&s, n);
    if (s.failed) {
        no_memory(c);
        scratch_free(&s);
        return;
    }
    size_t m = 0;
    for (size_t i = 0; i < in->nreps && m < n; i++) {
        const lev_range_cycle *r = &in->reps[i];
        if (!r->complete)
            continue;
        k[m] = r->index;
        wh[m] = r->Wh_per_km;
        whi[m] = r->internal_Wh_per_km;
        ah[m] = r->Ah_per_km;
        soc[m++] = r->soc_end * 100.0;
    }
    double x0 = 0.0, x1 = k[m - 1] + 0.5, y0, y1;
    plot_nice_range(&x0, &x1);
    char what[200], title[400];
    if (in->range)
        snprintf(what, sizeof what, "range test per repetition (range %.1f km, "
                 "stop: %s)", in->range->range_km,
                 lev_range_stop_name(in->range->stop_reason));
    else
        snprintf(what, sizeof what, "range test per repetition");
    run_title(title, sizeof title, in, what);
    plot_layout(c, 3, 0.0, title);
    const double *a[] = {wh, whi};
    range_of(a, 2, m, 0, &y0, &y1);
    plot_panel(c, 0, x0, x1, y0, y1, "repetition of the cycle", "energy [Wh/km]", 1);
    plot_line_points(c, PLOT_S_A, PLOT_M_DOT, "battery_Wh_per_km",
                     "at the battery terminals", k, wh, m);
    plot_line_points(c, PLOT_S_B, PLOT_M_TRIANGLE, "internal_Wh_per_km",
                     "internal (OCV·I)", k, whi, m);
    plot_panel_finish(c);
    const double *b[] = {ah};
    range_of(b, 1, m, 0, &y0, &y1);
    plot_panel(c, 1, x0, x1, y0, y1, "repetition of the cycle", "charge [Ah/km]", 1);
    plot_line_points(c, PLOT_S_C, PLOT_M_SQUARE, "Ah_per_km", "charge per km", k, ah, m);
    plot_panel_finish(c);
    const double *d[] = {soc};
    range_of(d, 1, m, 0, &y0, &y1);
    plot_panel(c, 2, x0, x1, y0, y1, "repetition of the cycle", "SOC [%]", 1);
    plot_line_points(c, PLOT_S_D, PLOT_M_CIRCLE, "soc_end_pct",
                     "SOC at the end of the repetition", k, soc, m);
    plot_panel_finish(c);
    scratch_free(&s);
}

/* ---- cycle: the speed trace (5.1) --------------------------------------- */

static void draw_cycle(plot_ctx *c, const plot_input *in)
{
    const lev_cycle *cy = in->cyc;
    size_t n = cy->n;
    scratch s = {0};
    double *t = vec(&s, n), *v = vec(&s, n), *g = vec(&s, n);
    if (s.failed) {
        no_memory(c);
        scratch_free(&s);
        return;
    }
    for (size_t i = 0; i < n; i++) {
        t[i] = (double)i * cy->dt_s;
        v[i] = cy->speed_mps[i] * 3.6;
        if (cy->grade_rad)
            g[i] = tan(cy->grade_rad[i]) * 100.0;
    }
    double x0 = 0.0, x1 = t[n - 1], y0, y1, vtop = 0.0;
    for (size_t i = 0; i < n; i++)
        vtop = v[i] > vtop ? v[i] : vtop;
    plot_nice_range(&x0, &x1);
    char title[400];
    snprintf(title, sizeof title, "%s: speed trace (%.3f km, %.0f s, top %.1f km/h)",
             cy->name, lev_cycle_distance_m(cy) / 1000.0, t[n - 1], vtop);
    plot_layout(c, cy->grade_rad ? 2 : 1, 0.0, title);
    const double *a[] = {v};
    range_of(a, 1, n, 1, &y0, &y1);
    plot_panel(c, 0, x0, x1, y0, y1, "time [s]", "speed [km/h]", 1);
    plot_line(c, PLOT_S_A, "speed_kmh", "cycle speed", t, v, n);
    plot_panel_finish(c);
    if (cy->grade_rad) {
        const double *b[] = {g};
        range_of(b, 1, n, 1, &y0, &y1);
        plot_panel(c, 1, x0, x1, y0, y1, "time [s]", "grade [%]", 1);
        plot_line(c, PLOT_S_B, "grade_pct", "road grade", t, g, n);
        plot_panel_finish(c);
    }
    scratch_free(&s);
}

/* ---- safd: speed-acceleration frequency distribution -------------------- */

/* The cells of levsim cycle stats --safd. */
enum { SAFD_NV = 30, SAFD_NA = 24 };
#define SAFD_DV_KMH 5.0
#define SAFD_DA 0.25

static void draw_safd(plot_ctx *c, const plot_input *in)
{
    const lev_cycle *cy = in->cyc;
    double hist[SAFD_NV * SAFD_NA];
    lev_error err;
    char title[1200];
    if (lev_cycle_safd(cy, SAFD_NV, SAFD_DV_KMH / 3.6, SAFD_NA, SAFD_DA, hist, &err)) {
        snprintf(title, sizeof title, "%s: %s", cy->name, err.message);
        plot_layout(c, 1, 0.0, title);
        return;
    }
    /* the axes cover the cells that hold samples, one cell of margin */
    int vmax = 0, amin = SAFD_NA - 1, amax = 0;
    for (int i = 0; i < SAFD_NV; i++)
        for (int k = 0; k < SAFD_NA; k++)
            if (hist[i * SAFD_NA + k] > 0.0) {
                vmax = i > vmax ? i : vmax;
                amin = k < amin ? k : amin;
                amax = k > amax ? k : amax;
            }
    if (amin > amax) {
        amin = SAFD_NA / 2 - 1;
        amax = SAFD_NA / 2;
    }
    double x0 = 0.0, x1 = (vmax + 1) * SAFD_DV_KMH;
    double y0 = (amin - SAFD_NA / 2) * SAFD_DA - SAFD_DA;
    double y1 = (amax + 1 - SAFD_NA / 2) * SAFD_DA + SAFD_DA;
    plot_nice_range(&x0, &x1);
    plot_nice_range(&y0, &y1);
    static const double lev[] = {0.0, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0};
    const int nlev = (int)(sizeof lev / sizeof *lev);
    snprintf(title, sizeof title, "%s: speed-acceleration frequency distribution "
             "(%.0f km/h x %.2f m/s#u2#d cells)", cy->name, SAFD_DV_KMH, SAFD_DA);
    plot_layout(c, 1, 7.5, title);
    plot_colour_scale(c, 1);
    plot_panel(c, 0, x0, x1, y0, y1, "speed [km/h]", "acceleration [m/s#u2#d]", 1);
    for (int i = 0; i < SAFD_NV; i++)
        for (int k = 0; k < SAFD_NA; k++) {
            double share = hist[i * SAFD_NA + k] * 100.0;
            double v0 = i * SAFD_DV_KMH, a0 = (k - SAFD_NA / 2) * SAFD_DA;
            plot_data_row(c, "share_pct", v0, a0, share);
            if (share > 0.0 && v0 < x1 && a0 + SAFD_DA > y0 && a0 < y1)
                plot_cell(c, v0, v0 + SAFD_DV_KMH, a0, a0 + SAFD_DA, share, lev, nlev);
        }
    plot_legend_note(c, "white cells: no samples");
    plot_colorbar(c, "share [%]", lev, nlev, "%g", 0);
    plot_panel_finish(c);
}

/* ---- the list ----------------------------------------------------------- */

static const plot_kind KINDS[] = {
    {"speed", "cycle speed and real speed; resistant power and motor mechanical power",
     "figures 3.2, 3.9", PLOT_SRC_RUN, 1200, 900, check_run, draw_speed},
    {"torque", "working points on the motor's peak-torque envelope (and the derated one)",
     "figures 3.3, 3.10", PLOT_SRC_RUN, 1200, 800, check_run, draw_torque},
    {"efficiency", "working points on the motor efficiency map (filled contour)",
     "figures 3.4, 3.11, 5.3", PLOT_SRC_RUN, 1200, 800, check_run, draw_efficiency},
    {"cvt", "gearbox (CVT) ratio and motor speed over time",
     "figures 3.5, 3.12", PLOT_SRC_RUN, 1200, 900, check_run, draw_cvt},
    {"cvt-map", "the CVT map as a contour with the boundaries between admissible ratios, and the working points",
     "figures 2.6, 2.7", PLOT_SRC_RUN, 1200, 800, check_cvt_map, draw_cvt_map},
    {"power", "motor mechanical vs electrical power; motor electrical vs battery power",
     "figures 3.6, 3.13", PLOT_SRC_RUN, 1200, 900, check_run, draw_power},
    {"battery", "battery internal resistance, open-circuit and terminal voltage, current (and the pack's temperature with the thermal model)",
     "figures 3.7, 3.14", PLOT_SRC_RUN, 1200, 1100, check_run, draw_battery},
    {"soc", "battery state of charge over time",
     "figures 3.8, 3.15", PLOT_SRC_RUN, 1200, 700, check_run, draw_soc},
    {"range", "range test: consumption (Wh/km, Ah/km) and SOC per repetition",
     "section 5.2", PLOT_SRC_RANGE, 1200, 1100, check_range, draw_range},
    {"cycle", "the cycle's speed trace (and grade, when it has one)",
     "figure 5.1", PLOT_SRC_CYCLE, 1200, 700, check_cycle, draw_cycle},
    {"safd", "the cycle's speed-acceleration frequency distribution",
     "section 5.1", PLOT_SRC_CYCLE, 1200, 800, check_cycle, draw_safd},
    /* the road-test log (plot_logs.c) */
    {"gps", "the log's speed from the GPS fixes vs the speed sensor, and their difference",
     "figure 4.1", PLOT_SRC_LOG, 1200, 1100, plot_check_gps, plot_draw_gps},
    {"filter-ma-hampel", "the log's sensor speed: original vs moving average (7) and Hampel (7, 1.5 sigma)",
     "figure 4.2", PLOT_SRC_LOG, 1200, 1100, plot_check_filter_ma_hampel,
     plot_draw_filter_ma_hampel},
    {"filter-sg", "the log's sensor speed: original vs Savitzky-Golay of order 5 and 3 (window 7)",
     "figure 4.3", PLOT_SRC_LOG, 1200, 1100, plot_check_filter_sg, plot_draw_filter_sg},
    /* the logged trip simulated and compared (plot_validate.c) */
    {"validation", "a logged trip simulated vs measured: speed, power, SOC with the measured SOC's regression (battery energy with current and voltage)",
     "figures 4.5, 4.6", PLOT_SRC_TRIP, 1200, 1200, plot_check_validation,
     plot_draw_validation},
    {"sensitivity", "simulated vs measured SOC of a logged trip over a grid of two parameters (default K_r x aux)",
     "figures 4.7-4.9", PLOT_SRC_TRIP, 1200, 1400, plot_check_sensitivity,
     plot_draw_sensitivity},
    {"eco", "the eco profile of the cycle within the time budget (levsim eco): speed and cumulated battery energy, original vs eco",
     "the conclusions (future work)", PLOT_SRC_RUN, 1200, 900, check_run, plot_draw_eco},
    /* the on-board estimator replayed on the trip (plot_estimate.c) */
    {"estimate", "the on-board estimate replayed on a logged trip: the rest of the trip's energy with its band vs the truth and the model alone, the SOC, the range",
     "the conclusions (future work)", PLOT_SRC_TRIP, 1200, 1200, plot_check_estimate,
     plot_draw_estimate},
};

const plot_kind *plot_kinds(size_t *count)
{
    *count = sizeof KINDS / sizeof *KINDS;
    return KINDS;
}

const plot_kind *plot_kind_find(const char *name)
{
    for (size_t k = 0; k < sizeof KINDS / sizeof *KINDS; k++)
        if (strcmp(KINDS[k].name, name) == 0)
            return &KINDS[k];
    return NULL;
}

#else

typedef int plot_figures_unavailable_;

#endif
