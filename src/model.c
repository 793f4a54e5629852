/* The per-step model: road load -> wheel, final drive, gearbox -> motor ->
 * inverter and auxiliaries -> battery, and the forward correction to the
 * speed the vehicle really reaches.  See docs/model.md for the equations
 * and where levsim departs from the thesis (and why). */
#include "internal.h"

#include <math.h>
#include <string.h>

static void axis_prepare(lev_axis *a, const double *x, int n)
{
    memset(a, 0, sizeof *a);
    a->n = n;
    a->x0 = x[0];
    a->x_last = x[n - 1];
    if (n < 2)
        return;
    double range = x[n - 1] - x[0], dx = range / (n - 1);
    a->inv_dx = 1.0 / dx;
    a->uniform = 1;
    for (int i = 1; i < n && a->uniform; i++)
        if (fabs(x[i] - (x[0] + dx * i)) > 1e-9 * dx)
            a->uniform = 0;
    for (int i = 0; i + 1 < n; i++)
        a->inv_w[i] = 1.0 / (x[i + 1] - x[i]);
    a->inv_bucket = LEV_AXIS_BUCKETS / range;
    int i = 0;
    for (int b = 0; b < LEV_AXIS_BUCKETS; b++) {
        double start = x[0] + range * b / LEV_AXIS_BUCKETS;
        while (i < n - 2 && x[i + 1] <= start)
            i++;
        a->bucket[b] = (unsigned char)i;
    }
}

int lev_model_init_abi(lev_model *m, const lev_vehicle *v, lev_error *err,
                       lev_abi caller)
{
    int st = lev_abi_check(caller, err);
    if (st) {
        if (m)
            m->abi_stamp = 0; /* the first member, at any size: refused */
        return st;
    }
    if (!m || !v)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_model_init: no model or no vehicle");
    m->abi_stamp = 0;
    st = lev_vehicle_check(v, "", err);
    if (st)
        return st;
    memset(m, 0, sizeof *m);
    m->abi_stamp = LEV_ABI_STAMP;
    m->veh = *v;
    m->mass_at_kg = v->mass_kg * v->apparent_mass_coef;
    if (v->gearbox == LEV_GEARBOX_CVT && v->ratio_count > 1) {
        m->ratio_step = (v->ratio_max - v->ratio_min) / (v->ratio_count - 1);
        m->inv_ratio_step = 1.0 / m->ratio_step;
    }
    m->aero_coef = 0.5 * v->air_density_kgpm3 * v->frontal_area_m2 * v->drag_coef;
    m->inv_r_d = 1.0 / v->rolling_radius_m;
    m->fd_trac = 1.0 / (v->final_drive_ratio * v->final_drive_eff);
    m->fd_brake = v->final_drive_eff / v->final_drive_ratio;
    m->inv_eta_inv = 1.0 / v->inverter_eff;
    /* auxiliaries through the inverter (thesis) or on the DC bus; the
     * constant load keeps the thesis's division (bit for bit), the loads
     * added per step use the factor */
    m->p_aux_dc_W = v->aux_dc_side ? v->aux_power_W : v->aux_power_W / v->inverter_eff;
    m->aux_dc_per_W = v->aux_dc_side ? 1.0 : m->inv_eta_inv;
    m->aux_inv_loss_per_W = v->aux_dc_side ? 0.0 : m->inv_eta_inv - 1.0;
    m->regen_cap_N = v->regen_max_decel_mps2 > 0.0
                         ? v->mass_kg * v->regen_max_decel_mps2 : INFINITY;
    /* an end at or below the start: a cut-off at the start */
    m->fade_end_mps = fmax(v->regen_fade_start_mps, v->regen_fade_end_mps);
    m->inv_fade_width = v->regen_fade_end_mps > v->regen_fade_start_mps
                            ? 1.0 / (v->regen_fade_end_mps - v->regen_fade_start_mps)
                            : 0.0;
    m->inv_air_density = 1.0 / v->air_density_kgpm3;
    m->inv_t_peak = 1.0 / v->motor_peak_torque_Nm;
    m->inv_v_max = v->max_speed_mps > 0.0 ? 1.0 / v->max_speed_mps : 0.0;
    m->derate_factor = v->motor_rated_power_W / v->motor_peak_power_W;
    m->inv_capacity_As = 1.0 / (3600.0 * v->capacity_Ah);
    m->ocv_r_same_axis = v->battery_ocv.n == v->battery_r.n &&
        memcmp(v->battery_ocv.x, v->battery_r.x,
               sizeof(double) * (size_t)v->battery_ocv.n) == 0;
    m->cos_grade = cos(v->grade_rad);
    m->sin_grade = sin(v->grade_rad);
    m->has_inertia = v->wheel_inertia_kgm2 > 0.0 || v->motor_inertia_kgm2 > 0.0;
    const lev_vehicle *w = &m->veh;
    if (w->gearbox == LEV_GEARBOX_CVT) {
        axis_prepare(&m->ax_cvt_w, w->cvt_map.x, w->cvt_map.nx);
        axis_prepare(&m->ax_cvt_p, w->cvt_map.y, w->cvt_map.ny);
    }
    axis_prepare(&m->ax_eff_t, w->motor_eff.x, w->motor_eff.nx);
    axis_prepare(&m->ax_eff_w, w->motor_eff.y, w->motor_eff.ny);
    axis_prepare(&m->ax_peak, w->motor_peak_torque.x, w->motor_peak_torque.n);
    axis_prepare(&m->ax_geff, w->gearbox_eff.x, w->gearbox_eff.n);
    axis_prepare(&m->ax_ocv, w->battery_ocv.x, w->battery_ocv.n);
    axis_prepare(&m->ax_r, w->battery_r.x, w->battery_r.n);
    if (w->charge_power_W.n > 0)
        axis_prepare(&m->ax_chg, w->charge_power_W.x, w->charge_power_W.n);
    if (w->ocv_shift_T.n > 0)
        axis_prepare(&m->ax_ocv_shift_T, w->ocv_shift_T.x, w->ocv_shift_T.n);
    if (w->r_factor_T.n > 0)
        axis_prepare(&m->ax_r_factor_T, w->r_factor_T.x, w->r_factor_T.n);
    if (w->capacity_factor_T.n > 0)
        axis_prepare(&m->ax_cap_T, w->capacity_factor_T.x, w->capacity_factor_T.n);
    if (w->charge_factor_T.n > 0)
        axis_prepare(&m->ax_chg_T, w->charge_factor_T.x, w->charge_factor_T.n);
    if (w->battery_ocv_T.nx > 0 && w->battery_ocv_T.ny > 0) {
        axis_prepare(&m->ax_ocvT_s, w->battery_ocv_T.x, w->battery_ocv_T.nx);
        axis_prepare(&m->ax_ocvT_t, w->battery_ocv_T.y, w->battery_ocv_T.ny);
    }
    if (w->battery_r_T.nx > 0 && w->battery_r_T.ny > 0) {
        axis_prepare(&m->ax_rT_s, w->battery_r_T.x, w->battery_r_T.nx);
        axis_prepare(&m->ax_rT_t, w->battery_r_T.y, w->battery_r_T.ny);
    }
    m->ngears = w->gearbox == LEV_GEARBOX_CVT ? w->ratio_count : 1;
    for (int k = 0; k < m->ngears; k++) {
        lev_gear *g = &m->gear[k];
        g->ratio = w->ratio_min + k * m->ratio_step;
        g->eta_g = lev_table1_eval(&w->gearbox_eff, g->ratio, NULL);
        if (w->gearbox_eff.n == 1)
            g->eta_g = w->gearbox_eff.y[0];
        g->eta_dl = g->eta_g * w->final_drive_eff;
        g->inv_eta_dl = 1.0 / g->eta_dl;
        double tau = w->final_drive_ratio * g->ratio, r = w->rolling_radius_m;
        g->w_per_v = tau / r;
        g->t_trac = r / (tau * g->eta_dl);
        g->t_brake = r * g->eta_dl / tau;
        g->f_per_t = tau / (g->eta_dl * r);
    }
    return LEV_OK;
}

/* The interval of an uneven prepared axis that holds v (strictly inside):
 * from its bucket's first interval on.  The product can round v just below
 * a node that starts a bucket into that bucket (a fraction of -1e-16
 * then): step back, then on. */
static inline int bucket_interval(const lev_axis *a, const double *x, double v)
{
    int n = a->n;
    int b = (int)((v - a->x0) * a->inv_bucket);
    if (b > LEV_AXIS_BUCKETS - 1)
        b = LEV_AXIS_BUCKETS - 1;
    int i = a->bucket[b];
    while (i > 0 && x[i] > v)
        i--;
    while (i < n - 2 && x[i + 1] <= v)
        i++;
    return i;
}

/* Interval index and fraction of v on a prepared axis; v is clamped to the
 * axis and *outside set when it had to be. */
static inline int axis_locate(const lev_axis *a, const double *x, double v,
                              double *frac, int *outside)
{
    int n = a->n;
    if (!(v > a->x0 && v < a->x_last)) {
        *outside |= v < a->x0 || v > a->x_last;
        int last = v > x[0];
        *frac = last ? 1.0 : 0.0;
        return last ? n - 2 : 0;
    }
    int i;
    if (a->uniform) {
        double f = (v - a->x0) * a->inv_dx;
        i = (int)f;
        if (i > n - 2)
            i = n - 2;
        *frac = f - i;
        return i;
    }
    i = bucket_interval(a, x, v);
    *frac = (v - x[i]) * a->inv_w[i];
    return i;
}

static inline double eval1(const lev_axis *a, const lev_table1 *t, double x,
                           int *outside)
{
    if (t->n == 1)
        return t->y[0];
    double f;
    int i = axis_locate(a, t->x, x, &f, outside);
    return t->y[i] + f * (t->y[i + 1] - t->y[i]);
}

static inline double eval2(const lev_axis *ax, const lev_axis *ay,
                           const lev_table2 *t, double x, double y,
                           int *outside)
{
    double fx, fy;
    int i = axis_locate(ax, t->x, x, &fx, outside);
    int j = axis_locate(ay, t->y, y, &fy, outside);
    const double *r0 = t->z + i * t->ny, *r1 = r0 + t->ny;
    double a = r0[j] + fy * (r0[j + 1] - r0[j]);
    double b = r1[j] + fy * (r1[j + 1] - r1[j]);
    return a + fx * (b - a);
}

/* The interval of a prepared axis that holds x, strictly inside the
 * axis: the one lev_axis_index finds, without its search. */
static inline int axis_interval(const lev_axis *a, const double *x, double v)
{
    int n = a->n, i;
    if (a->uniform) {
        i = (int)((v - a->x0) * a->inv_dx);
        if (i > n - 2)
            i = n - 2;
        /* the product can land one interval off near a node */
        while (i > 0 && x[i] > v)
            i--;
        while (i < n - 2 && x[i + 1] <= v)
            i++;
        return i;
    }
    return bucket_interval(a, x, v);
}

/* lev_table1_eval, bit for bit, on a prepared axis (n >= 1). */
static inline double eval1_exact(const lev_axis *a, const lev_table1 *t, double x)
{
    if (x <= t->x[0])
        return t->y[0];
    if (x >= t->x[t->n - 1])
        return t->y[t->n - 1];
    int i = axis_interval(a, t->x, x);
    double f = (x - t->x[i]) / (t->x[i + 1] - t->x[i]);
    return t->y[i] + f * (t->y[i + 1] - t->y[i]);
}

/* lev_table2_eval, bit for bit, on prepared axes (nx, ny >= 1). */
static inline double eval2_exact(const lev_axis *ax, const lev_axis *ay,
                                 const lev_table2 *t, double x, double y)
{
    double xc = fmin(fmax(x, t->x[0]), t->x[t->nx - 1]);
    double yc = fmin(fmax(y, t->y[0]), t->y[t->ny - 1]);
    int i = t->nx > 1 ? (xc <= t->x[0] ? 0 : xc >= t->x[t->nx - 1] ? t->nx - 2
                                                 : axis_interval(ax, t->x, xc))
                      : 0;
    int j = t->ny > 1 ? (yc <= t->y[0] ? 0 : yc >= t->y[t->ny - 1] ? t->ny - 2
                                                 : axis_interval(ay, t->y, yc))
                      : 0;
    return lev_table2_interp(t, xc, yc, i, j);
}

static int temp_beyond1(const lev_table1 *tab, double t);
static int temp_beyond2(const lev_table2 *tab, double t);

/* lev_battery_at on the model's prepared axes: the same numbers. */
static void battery_at(const lev_model *m, double soc, double temp_C,
                       double *ocv_V, double *r_ohm, double *capacity_factor,
                       int *outside)
{
    const lev_vehicle *v = &m->veh;
    int o = 0;
    double ocv, r;
    if (v->battery_ocv_T.nx > 0) {
        ocv = eval2_exact(&m->ax_ocvT_s, &m->ax_ocvT_t, &v->battery_ocv_T, soc, temp_C);
        o |= temp_beyond2(&v->battery_ocv_T, temp_C);
    } else {
        ocv = eval1_exact(&m->ax_ocv, &v->battery_ocv, soc) +
              (v->ocv_shift_T.n == 0 ? 0.0
                                     : eval1_exact(&m->ax_ocv_shift_T, &v->ocv_shift_T,
                                                   temp_C));
        o |= temp_beyond1(&v->ocv_shift_T, temp_C);
    }
    if (v->battery_r_T.nx > 0) {
        r = eval2_exact(&m->ax_rT_s, &m->ax_rT_t, &v->battery_r_T, soc, temp_C);
        o |= temp_beyond2(&v->battery_r_T, temp_C);
    } else {
        r = eval1_exact(&m->ax_r, &v->battery_r, soc) *
            (v->r_factor_T.n == 0 ? 1.0
                                  : eval1_exact(&m->ax_r_factor_T, &v->r_factor_T, temp_C));
        o |= temp_beyond1(&v->r_factor_T, temp_C);
    }
    *capacity_factor = v->capacity_factor_T.n == 0
                           ? 1.0
                           : eval1_exact(&m->ax_cap_T, &v->capacity_factor_T, temp_C);
    o |= temp_beyond1(&v->capacity_factor_T, temp_C);
    *ocv_V = ocv;
    *r_ohm = r;
    *outside = o;
}

int lev_state_init_abi(const lev_model *m, lev_state *s, double soc0,
                       lev_abi caller)
{
    if (lev_abi_check(caller, NULL) || !s)
        return s ? LEV_E_ABI : LEV_E_INVALID;
    memset(s, 0, sizeof *s);
    if (!m || m->abi_stamp != LEV_ABI_STAMP) {
        s->soc = NAN; /* not a model lev_model_init prepared */
        return LEV_E_INVALID;
    }
    if (!(soc0 >= 0.0 && soc0 <= 1.0)) { /* NaN included */
        s->soc = NAN; /* a stepper fed this state refuses every step */
        return LEV_E_INVALID;
    }
    s->soc = soc0;
    s->ratio_prev = m->veh.ratio_min;
    s->battery_temp_C = m->veh.ambient_C;
    return LEV_OK;
}

/* ---- temperature (docs/temperature.md) -------------------------------- */

double lev_air_density_kgpm3(double ambient_C, double pressure_Pa)
{
    /* ideal gas, dry air: R = 287.05 J/(kg K) */
    return pressure_Pa / (287.05 * (ambient_C + 273.15));
}

/* The climate load at ambient t_amb: heating below the comfort band,
 * cooling above it, each capped. */
double lev_climate_power_W(const lev_vehicle *v, double t_amb)
{
    double lo = v->comfort_C - 0.5 * v->climate_deadband_K;
    double hi = v->comfort_C + 0.5 * v->climate_deadband_K;
    if (t_amb < lo) {
        double p = v->heating_WpK * (lo - t_amb);
        return p < v->heating_max_W ? p : v->heating_max_W;
    }
    if (t_amb > hi) {
        double p = v->cooling_WpK * (t_amb - hi);
        return p < v->cooling_max_W ? p : v->cooling_max_W;
    }
    return 0.0;
}

/* The cabin the pack exchanges heat with: held at the comfort band's edge
 * by the heating or the air conditioning where the vehicle has them, else
 * at the ambient. */
double lev_cabin_temp_C(const lev_vehicle *v, double t_amb)
{
    double lo = v->comfort_C - 0.5 * v->climate_deadband_K;
    double hi = v->comfort_C + 0.5 * v->climate_deadband_K;
    if (t_amb < lo && v->heating_WpK > 0.0 && v->heating_max_W > 0.0)
        return lo;
    if (t_amb > hi && v->cooling_WpK > 0.0 && v->cooling_max_W > 0.0)
        return hi;
    return t_amb;
}

/* A 1-D temperature table at t: n = 0 gives `none`, one node a constant;
 * *outside is set when t lies beyond the axis (the end value is used). */
static double temp_table(const lev_table1 *tab, double t, double none,
                         int *outside)
{
    if (tab->n == 0)
        return none;
    if (tab->n == 1)
        return tab->y[0];
    return lev_table1_eval(tab, t, outside);
}


/* 1 when t lies beyond the temperature axis of a table in use. */
static int temp_beyond1(const lev_table1 *tab, double t)
{
    return tab->n > 1 && (t < tab->x[0] || t > tab->x[tab->n - 1]);
}

static int temp_beyond2(const lev_table2 *tab, double t)
{
    return tab->nx > 0 && tab->ny > 1 && (t < tab->y[0] || t > tab->y[tab->ny - 1]);
}

void lev_battery_at(const lev_vehicle *v, double soc, double temp_C,
                    double *ocv_V, double *r_ohm, double *capacity_factor,
                    int *outside)
{
    int o = 0;
    double ocv, r;
    if (v->battery_ocv_T.nx > 0) {
        ocv = lev_table2_eval(&v->battery_ocv_T, soc, temp_C, NULL);
        o |= temp_beyond2(&v->battery_ocv_T, temp_C);
    } else {
        ocv = lev_table1_eval(&v->battery_ocv, soc, NULL) +
              temp_table(&v->ocv_shift_T, temp_C, 0.0, NULL);
        o |= temp_beyond1(&v->ocv_shift_T, temp_C);
    }
    if (v->battery_r_T.nx > 0) {
        r = lev_table2_eval(&v->battery_r_T, soc, temp_C, NULL);
        o |= temp_beyond2(&v->battery_r_T, temp_C);
    } else {
        r = lev_table1_eval(&v->battery_r, soc, NULL) *
            temp_table(&v->r_factor_T, temp_C, 1.0, NULL);
        o |= temp_beyond1(&v->r_factor_T, temp_C);
    }
    double cf = temp_table(&v->capacity_factor_T, temp_C, 1.0, NULL);
    o |= temp_beyond1(&v->capacity_factor_T, temp_C);
    if (ocv_V)
        *ocv_V = ocv;
    if (r_ohm)
        *r_ohm = r;
    if (capacity_factor)
        *capacity_factor = cf;
    if (outside)
        *outside = o;
}

/* Gear for the final-drive speed and resistant power: the map value
 * snapped to the nearest admissible ratio. */
static inline int gear_index(const lev_model *m, double omega_fd, double p_r,
                             unsigned *flags)
{
    const lev_vehicle *v = &m->veh;
    if (v->gearbox == LEV_GEARBOX_FIXED)
        return 0;
    int outside = 0;
    double r = eval2(&m->ax_cvt_w, &m->ax_cvt_p, &v->cvt_map, omega_fd, p_r,
                     &outside);
    if (outside)
        *flags |= LEV_F_MAP_OUTSIDE;
    double k = (r - v->ratio_min) * m->inv_ratio_step + 0.5;
    int i = k > 0.0 ? (int)k : 0;
    return i < m->ngears ? i : m->ngears - 1;
}

/* Reasons a demand cannot be met. */
enum { LIM_TORQUE = 1, LIM_BATTERY = 2, LIM_SPEED = 4, LIM_STALL = 8 };

/* What stays the same for every speed tried within one step. */
typedef struct step_ctx {
    double grade, dt, inv_dt;
    double f_roll_N, f_grade_N; /* rolling (when moving) and grade forces  */
    double ocv, res, p_max, inv_p_max; /* battery at the SOC at step start */
    double p_aux_W, p_aux_dc_W; /* auxiliaries (with the climate load)     */
    double inv_cap_As;          /* 1 / usable capacity, A s                */
    double p_charge_max_W;      /* charge-power limit; INFINITY: none      */
    double aero_scale;          /* air density over air_density_kgpm3      */
} step_ctx;

/* Evaluates the whole chain at speed v (end of step), with the acceleration
 * (v - v_prev) / dt (0 on the first step).  Fills *o, sets *excess to how
 * far the demand exceeds the tightest limit (> 0: infeasible; relative to
 * that limit) and returns the limits exceeded (0: feasible). */
#if defined(__GNUC__)
#define LEV_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define LEV_ALWAYS_INLINE inline
#endif

/* The road load at speed vr and acceleration a: rolling, aero, grade and
 * the apparent mass (with component inertias, the wheels' share only). */
static LEV_ALWAYS_INLINE double road_load(const lev_model *m, double vr, double a,
                                          const step_ctx *cx, double *f_roll,
                                          double *f_aero, double *f_grade,
                                          double *mass_at)
{
    const lev_vehicle *p = &m->veh;
    if (p->road_load_abc) { /* coast-down: A + B v as rolling, C v^2 as aero */
        *f_roll = vr > 0.0 ? p->road_A_N + p->road_B_Nspm * vr : 0.0;
        *f_aero = p->road_C_Ns2pm2 * vr * vr;
    } else {
        *f_roll = vr > 0.0 ? cx->f_roll_N : 0.0;
        *f_aero = m->aero_coef * vr * vr;
    }
    if (p->air_density_from_ambient)
        *f_aero *= cx->aero_scale;
    *f_grade = cx->f_grade_N;
    *mass_at = m->mass_at_kg;
    if (m->has_inertia) /* wheels now; the motor's share once tau_g is known */
        *mass_at = p->mass_kg + p->wheel_inertia_kgm2 * m->inv_r_d * m->inv_r_d;
    return *f_roll + *f_grade + *f_aero + *mass_at * a;
}

static LEV_ALWAYS_INLINE int chain_impl(const lev_model *m, const lev_state *s,
                                        double v, const step_ctx *cx,
                                        lev_step *o, double *excess,
                                        const int full)
{
    const lev_vehicle *p = &m->veh;
    int lim = 0;
    unsigned flags = 0;
    double ex = -1.0;
    double a = s->started ? (v - s->speed_mps) * cx->inv_dt : 0.0;
    /* the speed at which the road load and the driveline are evaluated:
     * the step's end speed (thesis) or the mean over the step */
    double vr = s->started && p->speed_point == LEV_SPEED_MID
                    ? 0.5 * (v + s->speed_mps) : v;
    double r_d = p->rolling_radius_m;

    /* 1. road load */
    double f_roll, f_aero, f_grade, mass_at;
    double f_total = road_load(m, vr, a, cx, &f_roll, &f_aero, &f_grade, &mass_at);
    double p_r = f_total * vr;

    /* 2. driveline speeds and the gearbox ratio */
    double w_w = vr * m->inv_r_d;
    double w_fd = w_w * p->final_drive_ratio;
    const lev_gear *g = &m->gear[gear_index(m, w_fd, p_r, &flags)];
    if (m->has_inertia && p->motor_inertia_kgm2 > 0.0) {
        mass_at += p->motor_inertia_kgm2 * g->w_per_v * g->w_per_v;
        f_total = f_roll + f_grade + f_aero + mass_at * a;
        p_r = f_total * vr;
    }
    double w_m = vr * g->w_per_v;

    /* 3. torques: traction divides by the efficiencies, braking multiplies
     * (power then flows from the wheels to the motor), and in braking only
     * the driving axle's share goes through the driveline. */
    double t_w = f_total * r_d;
    int braking = f_total < 0.0;
    double share = braking ? p->driving_axle_share : 1.0;
    double t_fd, t_req;
    /* the braking force asked of the motor, at the wheels (regen first) */
    double f_motor = f_total;
    if (braking && p->brake_strategy == LEV_BRAKE_REGEN_FIRST) {
        f_motor = p->regen_share * f_total;
        if (f_motor < -m->regen_cap_N) {
            f_motor = -m->regen_cap_N;
            flags |= LEV_F_REGEN_DECEL;
        }
        if (vr < m->fade_end_mps) {
            /* below the start (or below a cut-off) inv_fade_width gives 0 */
            double k = (vr - p->regen_fade_start_mps) * m->inv_fade_width;
            k = k > 0.0 ? k : 0.0;
            f_motor *= k;
            flags |= LEV_F_REGEN_FADE;
        }
        t_fd = f_motor * r_d * m->fd_brake;
        t_req = f_motor * g->t_brake;
    } else {
        t_fd = share * t_w * (braking ? m->fd_brake : m->fd_trac);
        t_req = braking ? share * f_total * g->t_brake : f_total * g->t_trac;
    }

    /* 4. available torque: symmetric peak curve, derated to rated power */
    int outside = 0;
    double t_avail = 0.0;
    if (w_m <= p->motor_max_speed_radps) {
        t_avail = eval1(&m->ax_peak, &p->motor_peak_torque, w_m, &outside);
        /* the stated peak power holds between the table's nodes too */
        if (p->motor_power_capped && w_m * t_avail > p->motor_peak_power_W)
            t_avail = p->motor_peak_power_W / w_m;
        if (s->derated)
            t_avail *= m->derate_factor;
    }
    double t_m, t_fric = 0.0, f_fric = 0.0;
    if (t_req > 0.0) {
        t_m = t_req;
        if (t_req > t_avail * (1.0 + 1e-12)) {
            lim |= v > 0.0 || s->speed_mps > 0.0 ? LIM_TORQUE : LIM_STALL;
            t_m = t_avail;
        }
        double e = (t_req - t_avail) * m->inv_t_peak;
        ex = e > ex ? e : ex;
    } else if (t_req < 0.0) {
        if (s->soc >= p->soc_max) {
            t_m = 0.0;
            flags |= LEV_F_REGEN_BLOCKED;
        } else {
            t_m = t_req < -t_avail ? -t_avail : t_req;
            if (t_req < -t_avail && p->brake_strategy == LEV_BRAKE_REGEN_FIRST)
                flags |= LEV_F_REGEN_MOTOR;
            /* the battery may take at most the charge that brings it to
             * soc_max this step, and at most its charge-power limit: the
             * motor brakes less, friction more.  The charging current is at
             * most |P_mech| / OCV and the charging power at most |P_mech|
             * (every efficiency <= 1), so far from full and below the limit
             * there is nothing to check. */
            double room_A = (p->soc_max - s->soc) / (cx->dt * cx->inv_cap_As);
            int near_full = room_A * cx->ocv < -t_m * w_m;
            int at_limit = cx->p_charge_max_W < -t_m * w_m;
            if (s->started && w_m > 0.0 && (near_full || at_limit)) {
                double p_min = -INFINITY;
                unsigned why = 0;
                if (near_full) {
                    double i_min = -room_A;
                    p_min = cx->ocv * i_min - cx->res * i_min * i_min;
                    why = LEV_F_REGEN_BLOCKED;
                }
                if (at_limit && -cx->p_charge_max_W > p_min) {
                    p_min = -cx->p_charge_max_W;
                    why = LEV_F_REGEN_CHARGE;
                }
                double p_elec_min = (p_min - cx->p_aux_dc_W) / p->inverter_eff;
                double t_cap = 0.0;
                if (p_elec_min < 0.0) {
                    t_cap = t_m;
                    for (int k = 0; k < 4; k++) { /* eta_m depends on T */
                        int o2 = 0;
                        double eta = eval2(&m->ax_eff_t, &m->ax_eff_w, &p->motor_eff,
                                           t_cap, w_m, &o2);
                        t_cap = p_elec_min / (eta * w_m);
                    }
                }
                if (t_cap > t_m) {
                    t_m = t_cap;
                    flags |= why;
                }
            }
        }
        t_fric = t_req - t_m;
        /* friction: what was not asked of the motor (the driven axle's
         * share, or beyond the regen cap and fade), plus the part the motor
         * does not take, back at the wheels */
        f_fric = (p->brake_strategy == LEV_BRAKE_REGEN_FIRST ? f_total - f_motor
                                                             : (1.0 - share) * f_total) +
                 t_fric * g->f_per_t;
        if (t_fric < 0.0 ||
            (p->brake_strategy == LEV_BRAKE_REGEN_FIRST && f_fric < 0.0))
            flags |= LEV_F_FRICTION;
    } else {
        t_m = 0.0;
        if (braking) { /* regen faded out or capped to nothing */
            f_fric = f_total;
            flags |= LEV_F_FRICTION;
        }
    }
    if (m->inv_v_max > 0.0 && f_total > 0.0) {
        if (v > p->max_speed_mps * (1.0 + 1e-12))
            lim |= LIM_SPEED;
        double e = (v - p->max_speed_mps) * m->inv_v_max;
        ex = e > ex ? e : ex;
    }

    /* 5. motor power through the efficiency map: divided when motoring,
     * multiplied when generating */
    double p_mech = t_m * w_m;
    double eta_m = eval2(&m->ax_eff_t, &m->ax_eff_w, &p->motor_eff, t_m, w_m,
                         &outside);
    if (outside)
        flags |= LEV_F_MAP_OUTSIDE;
    double p_elec, loss_motor;
    if (p_mech >= 0.0) {
        double inv = 1.0 / eta_m;
        p_elec = p_mech * inv;
        loss_motor = p_mech * (inv - 1.0);
    } else {
        p_elec = p_mech * eta_m;
        loss_motor = -p_mech * (1.0 - eta_m);
    }

    /* 6. inverter and auxiliaries (the auxiliaries draw through it) */
    double eta_inv = p->inverter_eff;
    double p_motor_dc = p_elec >= 0.0 ? p_elec * m->inv_eta_inv : p_elec * eta_inv;
    double p_batt = p_motor_dc + cx->p_aux_dc_W;

    /* 7. battery: Rint, I from the power balance OCV*I = P + R*I^2 */
    double ocv = cx->ocv, res = cx->res, p_max = cx->p_max;
    {
        double e = (p_batt - p_max) * cx->inv_p_max;
        ex = e > ex ? e : ex;
    }
    if (p_batt > p_max * (1.0 + 1e-12)) {
        lim |= LIM_BATTERY;
        p_batt = p_max;
    }
    *excess = ex;
    if (!full) /* the speed solve needs only the excess */
        return lim;
    double disc = ocv * ocv - 4.0 * res * p_batt;
    if (disc < 0.0)
        disc = 0.0;
    /* 2P / (OCV + sqrt(.)) is the thesis's root without the cancellation */
    double cur = 2.0 * p_batt / (ocv + sqrt(disc));

    o->speed_mps = v;
    o->distance_m = s->started ? vr * cx->dt : 0.0;
    o->accel_mps2 = a;
    o->grade_rad = cx->grade;
    o->f_roll_N = f_roll;
    o->f_grade_N = f_grade;
    o->f_aero_N = f_aero;
    o->f_inertia_N = mass_at * a;
    o->f_total_N = f_total;
    o->p_wheel_W = p_r;
    o->omega_wheel_radps = w_w;
    o->omega_fd_radps = w_fd;
    o->omega_motor_radps = w_m;
    o->torque_wheel_Nm = t_w;
    o->torque_fd_Nm = t_fd;
    o->ratio_gearbox = g->ratio;
    o->eff_gearbox = g->eta_g;
    o->torque_req_Nm = t_req;
    o->torque_peak_Nm = t_req < 0.0 ? -t_avail : t_avail;
    o->torque_motor_Nm = t_m;
    o->torque_friction_Nm = t_fric;
    o->f_friction_N = f_fric;
    o->p_motor_mech_W = p_mech;
    o->eff_motor = eta_m;
    o->p_motor_elec_W = p_elec;
    o->p_aux_W = cx->p_aux_W;
    o->p_battery_W = p_batt;
    o->p_battery_max_W = p_max;
    o->ocv_V = ocv;
    o->r_ohm = res;
    o->current_A = cur;
    o->voltage_V = ocv - cur * res;
    /* losses, each from its own definition (the audit sums them) */
    o->loss_driveline_W = p_mech >= 0.0 ? p_mech * (1.0 - g->eta_dl)
                                        : -p_mech * (g->inv_eta_dl - 1.0);
    o->loss_motor_W = loss_motor;
    o->loss_inverter_W = (p_elec >= 0.0 ? p_elec * (m->inv_eta_inv - 1.0)
                                        : -p_elec * (1.0 - eta_inv)) +
                         cx->p_aux_W * m->aux_inv_loss_per_W;
    o->loss_battery_W = cur * cur * res;
    o->loss_friction_W = -f_fric * vr;
    o->flags = flags;
    return lim;
}

/* The whole step at speed v, every output filled. */
static int chain(const lev_model *m, const lev_state *s, double v,
                 const step_ctx *cx, lev_step *o, double *excess)
{
    return chain_impl(m, s, v, cx, o, excess, 1);
}

/* Only whether speed v is feasible and by how much (*excess). */
static int chain_excess(const lev_model *m, const lev_state *s, double v,
                        const step_ctx *cx, double *excess)
{
    return chain_impl(m, s, v, cx, NULL, excess, 0);
}

/* Highest speed in [lo, hi] whose demand is feasible, given feasible(lo)
 * and !feasible(hi): Illinois (regula falsi with halving) on the excess,
 * falling back to bisection when the bracket stops shrinking, to 1e-8 of
 * the speed (relative), or to within 1e-9 of the limit. */
static double solve_speed(const lev_model *m, const lev_state *s,
                          const step_ctx *cx, double lo, double f_lo,
                          double hi, double f_hi)
{
    int side = 0;
    double width = hi - lo;
    for (int it = 0; it < 100 && hi - lo > 1e-8 * (1.0 + hi); it++) {
        double x;
        if (it % 3 == 2 && hi - lo > 0.5 * width) {
            x = 0.5 * (lo + hi); /* the bracket shrank too little: bisect */
        } else {
            x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
            double guard = 1e-3 * (hi - lo);
            if (!(x > lo + guard && x < hi - guard))
                x = !(x > lo + guard) ? lo + guard : hi - guard;
        }
        if (it % 3 == 2)
            width = hi - lo;
        double fx;
        if (chain_excess(m, s, x, cx, &fx)) {
            hi = x;
            f_hi = fx > 0.0 ? fx : 1e-300;
            if (side == 1)
                f_lo *= 0.5;
            side = 1;
        } else {
            lo = x;
            f_lo = fx;
            if (side == -1)
                f_hi *= 0.5;
            side = -1;
            if (fx > -1e-9)
                break; /* on the limit (to 1e-9 of it) */
        }
    }
    return lo;
}

/* 1 when the chain at v would report the governor (LIM_SPEED): a top
 * speed, v above it, and a traction force there.  Without component
 * inertias the force needs no gear; with them the general path decides. */
static int governed_at(const lev_model *m, const lev_state *s, double v,
                       const step_ctx *cx)
{
    const lev_vehicle *p = &m->veh;
    if (!(m->inv_v_max > 0.0 && v > p->max_speed_mps * (1.0 + 1e-12)) ||
        m->has_inertia)
        return 0;
    double a = s->started ? (v - s->speed_mps) * cx->inv_dt : 0.0;
    double vr = s->started && p->speed_point == LEV_SPEED_MID
                    ? 0.5 * (v + s->speed_mps) : v;
    double f_roll, f_aero, f_grade, mass_at;
    return road_load(m, vr, a, cx, &f_roll, &f_aero, &f_grade, &mass_at) > 0.0;
}

int lev_step_advance(const lev_model *m, lev_state *s, double v_target_mps,
                     double grade_rad, double dt_s, lev_step *out)
{
    return lev_step_advance_env(m, s, v_target_mps, grade_rad, m->veh.ambient_C,
                                NAN, dt_s, out);
}

int lev_step_advance_env(const lev_model *m, lev_state *s, double v_target_mps,
                         double grade_rad, double ambient_C, double aux_W,
                         double dt_s, lev_step *out)
{
    /* comparisons are false for NaN, so this also rejects NaN and inf */
    if (!(v_target_mps >= 0.0 && v_target_mps < 1e3 && grade_rad > -0.8 &&
          grade_rad < 0.8 && dt_s > 0.0 && dt_s < 1e6 && isfinite(s->soc) &&
          ambient_C >= LEV_TEMP_MIN_C && ambient_C <= LEV_TEMP_MAX_C &&
          (isnan(aux_W) || (aux_W >= 0.0 && aux_W < 1e7))))
        return LEV_E_INVALID;
    const lev_vehicle *p = &m->veh;
    step_ctx cx;
    cx.grade = grade_rad;
    double cos_a = m->cos_grade, sin_a = m->sin_grade;
    if (grade_rad != p->grade_rad) {
        cos_a = cos(grade_rad);
        sin_a = sin(grade_rad);
    }
    double weight_N = p->mass_kg * p->gravity_mps2;
    cx.f_roll_N = weight_N * p->rolling_coef * cos_a;
    cx.f_grade_N = weight_N * sin_a;
    cx.dt = dt_s;
    cx.inv_dt = 1.0 / dt_s;
    int ob = 0;
    if (m->ocv_r_same_axis) {
        double f;
        int i = axis_locate(&m->ax_ocv, p->battery_ocv.x, s->soc, &f, &ob);
        const double *yo = p->battery_ocv.y, *yr = p->battery_r.y;
        cx.ocv = yo[i] + f * (yo[i + 1] - yo[i]);
        cx.res = yr[i] + f * (yr[i + 1] - yr[i]);
    } else {
        cx.ocv = eval1(&m->ax_ocv, &p->battery_ocv, s->soc, &ob);
        cx.res = eval1(&m->ax_r, &p->battery_r, s->soc, &ob);
    }
    cx.p_aux_W = p->aux_power_W;
    cx.p_aux_dc_W = m->p_aux_dc_W;
    if (p->aux_driving_W > 0.0 && (v_target_mps > 0.0 || s->speed_mps > 0.0)) {
        /* loads that run only while the vehicle moves */
        cx.p_aux_W += p->aux_driving_W;
        cx.p_aux_dc_W = cx.p_aux_W * m->aux_dc_per_W;
    }
    cx.inv_cap_As = m->inv_capacity_As;
    double climate = 0.0;
    int t_out = 0;
    if (p->thermal) {
        /* the battery at its temperature at the step's start, the climate
         * load at the ambient */
        double cf;
        battery_at(m, s->soc, s->battery_temp_C, &cx.ocv, &cx.res, &cf, &t_out);
        climate = lev_climate_power_W(p, ambient_C);
        cx.p_aux_W += climate;
        cx.p_aux_dc_W = cx.p_aux_W * m->aux_dc_per_W;
        cx.inv_cap_As = m->inv_capacity_As / cf;
    }
    if (!isnan(aux_W)) {
        if (p->aux_logged_adds) {
            /* a measured load on top of the model's (an HVAC compressor's
             * power, say) */
            cx.p_aux_W += aux_W;
            cx.p_aux_dc_W = cx.p_aux_W * m->aux_dc_per_W;
        } else {
            /* a measured auxiliary power replaces the model's, climate
             * included */
            climate = 0.0;
            cx.p_aux_W = aux_W;
            cx.p_aux_dc_W = aux_W * m->aux_dc_per_W;
        }
    }
    cx.p_charge_max_W = INFINITY;
    if (p->charge_power_W.n > 0) {
        int o_chg = 0; /* a SOC beyond the table: its end value, as for
                          every SOC table, not worth a flag */
        cx.p_charge_max_W = eval1(&m->ax_chg, &p->charge_power_W, s->soc, &o_chg);
        if (p->thermal && p->charge_factor_T.n > 0)
            cx.p_charge_max_W *= eval1_exact(&m->ax_chg_T, &p->charge_factor_T,
                                             s->battery_temp_C);
    }
    cx.aero_scale = 1.0;
    if (p->air_density_from_ambient)
        cx.aero_scale = lev_air_density_kgpm3(ambient_C, p->air_pressure_Pa) *
                        m->inv_air_density;
    cx.p_max = cx.ocv * cx.ocv / (4.0 * cx.res);
    cx.inv_p_max = 1.0 / cx.p_max;
    int aux_capped = 0;
    if (cx.p_aux_dc_W >= cx.p_max * (1.0 - 1e-9) && (p->thermal || !isnan(aux_W))) {
        /* a climate load or a logged aux beyond what the pack can give (a
         * cold, resistive pack): the auxiliaries get what it can give, the
         * motor nothing, and the step says so (the audit stays closed) */
        cx.p_aux_dc_W = cx.p_max * (1.0 - 1e-9);
        cx.p_aux_W = p->aux_dc_side ? cx.p_aux_dc_W : cx.p_aux_dc_W * p->inverter_eff;
        aux_capped = 1;
    }

    double ex_t;
    int lim, first_lim;
    if (governed_at(m, s, v_target_mps, &cx) &&
        !chain(m, s, p->max_speed_mps, &cx, out, &ex_t)) {
        /* A target above the top speed with a traction demand: the step
         * at the top speed, when feasible, is the answer, and the demand at
         * the target (which the general path computes and then drops) is
         * not needed: only that it exceeded the governor. */
        lim = 0;
        first_lim = LIM_SPEED;
    } else {
        lim = chain(m, s, v_target_mps, &cx, out, &ex_t);
        first_lim = lim;
    }
    if (lim && v_target_mps > 0.0) {
        /* The demand cannot be met: find the highest speed whose demand the
         * motor, battery and governor can meet over this step (the force
         * balance of thesis section 2.6 solved at the achieved speed), and
         * compute the step there. */
        double hi = v_target_mps, f_hi = ex_t, lo = 0.0, f_lo;
        int done = 0;
        if ((lim & LIM_SPEED) && p->max_speed_mps < hi) {
            /* governed: the top speed itself is the usual answer */
            double fv;
            if (!chain(m, s, p->max_speed_mps, &cx, out, &fv)) {
                done = 1;
                lim = 0;
            } else {
                hi = p->max_speed_mps;
                f_hi = fv;
            }
        }
        if (!done) {
            /* bracket: the previous speed is usually feasible and close */
            int lim_lo = 0;
            double guess = s->started ? s->speed_mps : 0.0;
            if (guess > 0.0 && guess < hi) {
                double fg;
                if (!chain_excess(m, s, guess, &cx, &fg)) {
                    lo = guess;
                    f_lo = fg;
                } else {
                    hi = guess;
                    f_hi = fg;
                }
            }
            if (lo == 0.0)
                lim_lo = chain_excess(m, s, 0.0, &cx, &f_lo);
            if (!lim_lo) {
                double v = solve_speed(m, s, &cx, lo, f_lo, hi,
                                       f_hi > 0.0 ? f_hi : 1e-300);
                double fv;
                chain(m, s, v, &cx, out, &fv);
                lim = 0;
            } else {
                /* cannot even stand still (too steep, or the battery cannot
                 * feed the auxiliaries): held at zero, reported as a stall */
                double f0;
                chain(m, s, 0.0, &cx, out, &f0);
                lim = lim_lo | LIM_STALL;
            }
        }
    }
    out->speed_target_mps = v_target_mps;
    if (ob)
        out->flags |= LEV_F_MAP_OUTSIDE;

    unsigned flags = out->flags;
    if (first_lim) {
        /* report the limit that binds at the speed reached, not every one
         * the demand at the cycle speed exceeded */
        int binds = 0;
        if (out->torque_req_Nm > 0.0 &&
            out->torque_req_Nm >= fabs(out->torque_peak_Nm) * (1.0 - 1e-6))
            binds |= LIM_TORQUE;
        if (out->p_battery_W >= out->p_battery_max_W * (1.0 - 1e-6))
            binds |= LIM_BATTERY;
        if (p->max_speed_mps > 0.0 && out->speed_mps >= p->max_speed_mps * (1.0 - 1e-9))
            binds |= LIM_SPEED;
        if (!binds)
            binds = first_lim; /* within the solve's tolerance of a limit */
        if (binds & LIM_TORQUE)
            flags |= LEV_F_TORQUE_LIMIT;
        if ((binds | lim) & LIM_BATTERY)
            flags |= LEV_F_BATT_LIMIT;
        if (binds & LIM_SPEED)
            flags |= LEV_F_SPEED_LIMIT;
    }
    if (lim & LIM_STALL || first_lim & LIM_STALL)
        flags |= LEV_F_STALL;
    if (v_target_mps - out->speed_mps > 1e-6)
        flags |= LEV_F_TRACE_MISS;
    if (s->derated)
        flags |= LEV_F_DERATED;

    /* thermal derate: time at the torque limit (traction or braking) fills
     * a budget of derate_after_s; time below it empties the budget at
     * derate_recovery per second; while derated, running at the rated
     * limit neither fills nor empties it. */
    /* the first call is the initial operating point: no time passes */
    double span = s->started ? dt_s : 0.0;
    if (p->derate == LEV_DERATE_TIMER && s->started) {
        double t_lim = fabs(out->torque_peak_Nm);
        int at_limit = t_lim > 0.0 &&
                       fabs(out->torque_motor_Nm) >= t_lim * (1.0 - 1e-6);
        if (at_limit && !s->derated)
            s->peak_timer_s += dt_s;
        else if (!at_limit)
            s->peak_timer_s -= p->derate_recovery * dt_s;
        if (s->peak_timer_s < 0.0)
            s->peak_timer_s = 0.0;
        if (!s->derated && s->peak_timer_s >= p->derate_after_s - 1e-9)
            s->derated = 1;
        else if (s->derated && s->peak_timer_s <= 0.0)
            s->derated = 0;
    }
    out->peak_timer_s = s->peak_timer_s;

    /* Coulomb counting; with temperature, over the usable capacity at the
     * pack's temperature, a discharge current weighted by Peukert's law */
    double i_soc = out->current_A;
    out->current_soc_A = i_soc;
    if (p->thermal) {
        /* Peukert: a current above the rated one takes more capacity; one
         * below it is held at the rated capacity (no gain) */
        if (i_soc > p->peukert_ref_A && p->peukert_exponent > 1.0)
            i_soc *= pow(i_soc / p->peukert_ref_A, p->peukert_exponent - 1.0);
        out->current_soc_A = i_soc * (cx.inv_cap_As / m->inv_capacity_As);
    }
    s->soc -= i_soc * span * cx.inv_cap_As;
    out->soc = s->soc;
    out->ambient_C = ambient_C;
    out->p_climate_W = climate;
    if (aux_capped) {
        flags |= LEV_F_AUX_LIMIT;
        if (climate > out->p_aux_W)
            out->p_climate_W = climate = out->p_aux_W;
    }
    if (p->thermal) {
        /* lumped pack: m c dT/dt = Q - UA (T - T_amb) - UA_c (T - T_cabin),
         * Q = I^2 R of the step, solved exactly over the step in a form
         * without cancellation: T1 = T0 + (Q - UA (T0 - T_amb) - UA_c (T0 -
         * T_cabin)) span / mc * phi(x), x = (UA + UA_c) span / mc, phi(x) =
         * (1 - e^-x) / x (1 at x = 0) */
        double mc = p->battery_mass_kg * p->battery_cp_JpkgK;
        double ua = p->battery_ua_WpK + p->battery_ua_cabin_WpK;
        double q = out->loss_battery_W, t0 = s->battery_temp_C;
        double t_cab = lev_cabin_temp_C(p, ambient_C);
        double drive = q - p->battery_ua_WpK * (t0 - ambient_C) -
                       p->battery_ua_cabin_WpK * (t0 - t_cab);
        double x = ua * span / mc;
        double phi = x > 1e-12 ? -expm1(-x) / x : 1.0;
        double t1 = t0 + drive * (span / mc) * phi;
        /* the heat it gave to its surroundings over the step, mean W */
        out->heat_to_env_W = span > 0.0 ? q - mc * (t1 - t0) / span : 0.0;
        s->battery_temp_C = t1;
        /* beyond the tables, or beyond what a pack survives: reported */
        if (t_out || !(t1 >= LEV_TEMP_MIN_C && t1 <= LEV_TEMP_MAX_C))
            flags |= LEV_F_TEMP_OUTSIDE;
    } else {
        out->heat_to_env_W = 0.0;
    }
    out->battery_temp_C = s->battery_temp_C;
    s->speed_mps = out->speed_mps;
    s->ratio_prev = out->ratio_gearbox;
    s->started = 1;
    int status = LEV_OK;
    if (s->soc <= p->soc_min) {
        flags |= LEV_F_DEPLETED;
        status = LEV_E_DEPLETED;
    }
    out->flags = flags;
    return status;
}
