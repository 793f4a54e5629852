/* Whole-cycle run: steps the model over a cycle, integrates energies,
 * charge and losses, checks the trace band, and closes the energy audit. */
#include "internal.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void lev_run_options_default(lev_run_options *o)
{
    memset(o, 0, sizeof *o);
    o->soc0 = 1.0;
    o->band_speed_mps = 2.0 / 3.6;
    o->band_time_s = 1.0;
    o->stop_on_depletion = 1;
    o->battery_temp0_C = NAN;
}

/* Cycle speed at time t (linear between samples, held outside). */
static double cycle_speed_at(const lev_cycle *c, double t)
{
    double x = t / c->dt_s;
    if (x <= 0.0)
        return c->speed_mps[0];
    size_t i = (size_t)x;
    if (i >= c->n - 1)
        return c->speed_mps[c->n - 1];
    double f = x - (double)i;
    return c->speed_mps[i] + f * (c->speed_mps[i + 1] - c->speed_mps[i]);
}

/* Lowest and highest cycle speed over [t - tol, t + tol]. */
static void band_limits(const lev_cycle *c, size_t i, double tol, double *lo,
                        double *hi)
{
    double t = (double)i * c->dt_s;
    double a = cycle_speed_at(c, t - tol), b = cycle_speed_at(c, t + tol);
    double mn = fmin(a, b), mx = fmax(a, b);
    double k = tol / c->dt_s;
    size_t first = (double)i > k ? i - (size_t)k : 0;
    size_t last = i + (size_t)k;
    if (last > c->n - 1)
        last = c->n - 1;
    for (size_t j = first; j <= last; j++) {
        double s = c->speed_mps[j];
        mn = s < mn ? s : mn;
        mx = s > mx ? s : mx;
    }
    *lo = mn;
    *hi = mx;
}

int lev_fail_values(lev_error *err, const char *name, size_t i, double speed_mps,
                    double grade, double ambient_C, double aux_W)
{
    double aux = isnan(aux_W) ? 0.0 : aux_W;
    if (!(aux >= 0.0 && aux < 1e7))
        return lev_fail(err, LEV_E_INVALID, name, 0, "aux_W",
                        "sample %zu: auxiliary power %g W is not a load (>= 0, "
                        "below 10 MW)", i + 1, aux);
    if (!(ambient_C >= LEV_TEMP_MIN_C && ambient_C <= LEV_TEMP_MAX_C))
        return lev_fail(err, LEV_E_INVALID, name, 0, "ambient_C",
                        "sample %zu: ambient %g °C is not one a road vehicle "
                        "meets (-60 to 80 °C)", i + 1, ambient_C);
    return lev_fail(err, LEV_E_INVALID, name, 0, "speed",
                    "sample %zu: speed %g m/s or grade %g rad is not a finite, "
                    "non-negative value", i + 1, speed_mps, grade);
}

int lev_fail_sample(lev_error *err, const lev_cycle *c, size_t i, double grade,
                    double ambient_C)
{
    return lev_fail_values(err, c->name, i, c->speed_mps[i], grade, ambient_C,
                           c->aux_W ? c->aux_W[i] : 0.0);
}

int lev_outside_band(const lev_cycle *c, size_t i, double v, double dv,
                     double dt_tol)
{
    double lo, hi;
    band_limits(c, i, dt_tol, &lo, &hi);
    return v < lo - dv - 1e-9 || v > hi + dv + 1e-9;
}

double lev_trace_time_outside(const lev_cycle *c, const lev_step *steps,
                              size_t n, double band_speed_mps,
                              double band_time_s)
{
    double t = 0.0;
    for (size_t i = 1; i < n && i < c->n; i++) /* step 0 takes no time */
        if (lev_outside_band(c, i, steps[i].speed_mps, band_speed_mps, band_time_s))
            t += c->dt_s;
    return t;
}

static inline void add_flags(lev_summary *s, unsigned f)
{
    s->n_torque_limit += (f & LEV_F_TORQUE_LIMIT) != 0;
    s->n_friction += (f & LEV_F_FRICTION) != 0;
    s->n_derated += (f & LEV_F_DERATED) != 0;
    s->n_batt_limit += (f & LEV_F_BATT_LIMIT) != 0;
    s->n_speed_limit += (f & LEV_F_SPEED_LIMIT) != 0;
    s->n_trace_miss += (f & LEV_F_TRACE_MISS) != 0;
    s->n_regen_blocked += (f & LEV_F_REGEN_BLOCKED) != 0;
    s->n_map_outside += (f & LEV_F_MAP_OUTSIDE) != 0;
    s->n_stall += (f & LEV_F_STALL) != 0;
    s->n_temp_outside += (f & LEV_F_TEMP_OUTSIDE) != 0;
    s->n_aux_limit += (f & LEV_F_AUX_LIMIT) != 0;
    s->n_regen_motor += (f & LEV_F_REGEN_MOTOR) != 0;
    s->n_regen_charge += (f & LEV_F_REGEN_CHARGE) != 0;
    s->n_regen_decel += (f & LEV_F_REGEN_DECEL) != 0;
    s->n_regen_fade += (f & LEV_F_REGEN_FADE) != 0;
}

/* ---- the run, fed one sample at a time ------------------------------- */

/* The trace band of a step needs the cycle's speeds from band_time_s before
 * it to band_time_s after it: the runner keeps the last `cap` target speeds
 * in a ring, and the steps that missed the trace wait there (at most as
 * many as the window holds) until the samples after them have come. */
struct lev_runner {
    const lev_model *m;
    lev_run_options o;
    double dt;
    char name[64];
    int mid;
    lev_run_step_fn fn;
    void *user;
    size_t n_total; /* the cycle's length when known (messages), else 0 */
    /* sums of powers, multiplied by dt once at the end */
    double w_pos, w_neg, mm_pos, mm_neg, me_pos, me_neg;
    double b_pos, b_neg, chem, chem_abs, aux;
    double l_dl, l_m, l_inv, l_b, l_f, amp, amp_soc;
    double clim, amb_sum, tb_min, tb_max, tb_start, amb0;
    double dist, dist_t, def_max, def_sum, outside_n;
    double pk_w, pk_m, pk_b, mn_b, pk_i, pk_wm;
    double ratio_sum, w_inertia, dv2, v_first, v_last, target_prev;
    size_t moving, nsteps, i;
    lev_summary acc; /* flag counts, depletion */
    lev_state st;
    int status; /* LEV_OK until the run stopped (an error, or depleted) */
    /* the band: k = band_time_s / dt, the ring of target speeds (index j
     * at ring[j & mask]) and the steps waiting for their band check */
    double band_k;
    size_t reach, mask;
    double *ring;
    size_t *wait_i;
    double *wait_v;
    size_t wait_head, wait_n;
    size_t n_after; /* samples given after the run stopped (their band) */
    lev_step local;
};

static size_t ring_cap(double band_k)
{
    size_t need = (size_t)band_k * 2 + 8, cap = 16;
    while (cap < need)
        cap <<= 1;
    return cap;
}

/* lev_runner_new, with the status of a refusal in *st. */
static lev_runner *runner_new(const lev_model *m, const lev_run_options *o,
                              double dt_s, const char *name, lev_run_step_fn fn,
                              void *user, lev_error *err, int *st)
{
    lev_run_options def;
    if (!o) {
        lev_run_options_default(&def);
        o = &def;
    }
    if (!name)
        name = "";
    if (!m) {
        *st = lev_fail(err, LEV_E_INVALID, "", 0, "", "lev_run: no model");
        return NULL;
    }
    if (m->abi_stamp != LEV_ABI_STAMP) {
        *st = lev_fail(err, LEV_E_INVALID, "", 0, "model",
                 "not a model lev_model_init prepared (or one it refused)");
        return NULL;
    }
    if (!(isfinite(dt_s) && dt_s > 0.0)) {
        *st = lev_fail(err, LEV_E_INVALID, name, 0, "dt_s",
                 "time step must be above 0, is %g", dt_s);
        return NULL;
    }
    if (!(isfinite(o->soc0) && o->soc0 > m->veh.soc_min && o->soc0 <= 1.0)) {
        *st = lev_fail(err, LEV_E_INVALID, "", 0, "soc0",
                 "initial SOC must be above the floor %g and at most 1, is %g",
                 m->veh.soc_min, o->soc0);
        return NULL;
    }
    if (!isnan(o->battery_temp0_C) &&
        !(o->battery_temp0_C >= LEV_TEMP_MIN_C && o->battery_temp0_C <= LEV_TEMP_MAX_C)) {
        *st = lev_fail(err, LEV_E_INVALID, "", 0, "battery_temp0_C",
                 "initial battery temperature %g °C is not one a road vehicle "
                 "meets (-60 to 80 °C)", o->battery_temp0_C);
        return NULL;
    }
    if (!(isfinite(o->band_speed_mps) && o->band_speed_mps >= 0.0 &&
          o->band_time_s >= 0.0 && o->band_time_s <= 60.0)) {
        *st = lev_fail(err, LEV_E_INVALID, "", 0, "band",
                 "trace band must be >= 0 in speed and from 0 to 60 s in time");
        return NULL;
    }
    double k = o->band_time_s / dt_s;
    if (k > 1e8) {
        *st = lev_fail(err, LEV_E_INVALID, name, 0, "dt_s",
                 "a %g s trace band at a %g s step spans more than 10^8 "
                 "samples", o->band_time_s, dt_s);
        return NULL;
    }
    lev_runner *r = calloc(1, sizeof *r);
    size_t cap = ring_cap(k);
    if (r) {
        r->ring = malloc(cap * sizeof *r->ring);
        r->wait_i = malloc(cap * sizeof *r->wait_i);
        r->wait_v = malloc(cap * sizeof *r->wait_v);
    }
    if (!r || !r->ring || !r->wait_i || !r->wait_v) {
        lev_runner_free(r);
        *st = lev_fail(err, LEV_E_NOMEM, name, 0, "", "out of memory for a run");
        return NULL;
    }
    r->m = m;
    r->o = *o;
    r->dt = dt_s;
    snprintf(r->name, sizeof r->name, "%s", name);
    r->mid = m->veh.speed_point == LEV_SPEED_MID;
    r->fn = fn;
    r->user = user;
    r->band_k = k;
    r->reach = (size_t)k + 2;
    r->mask = cap - 1;
    lev_state_init(m, &r->st, o->soc0);
    return r;
}

lev_runner *lev_runner_new(const lev_model *m, const lev_run_options *o,
                           double dt_s, const char *name, lev_run_step_fn fn,
                           void *user, lev_error *err)
{
    int st;
    return runner_new(m, o, dt_s, name, fn, user, err, &st);
}

void lev_runner_free(lev_runner *r)
{
    if (!r)
        return;
    free(r->ring);
    free(r->wait_i);
    free(r->wait_v);
    free(r);
}

/* Target speed at time t from the ring (as cycle_speed_at on the cycle);
 * n: the samples that will ever exist (the cycle's end), or SIZE_MAX. */
static double ring_speed_at(const lev_runner *r, size_t n, double t)
{
    double x = t / r->dt;
    if (x <= 0.0) /* a step this near the start: sample 0 is still held */
        return r->ring[0];
    size_t i = (size_t)x;
    if (i >= n - 1)
        return r->ring[(n - 1) & r->mask];
    double f = x - (double)i;
    double a = r->ring[i & r->mask], b = r->ring[(i + 1) & r->mask];
    return a + f * (b - a);
}

/* lev_outside_band for step i at speed v, on the ring. */
static int ring_outside(const lev_runner *r, size_t n, size_t i, double v)
{
    double dv = r->o.band_speed_mps, tol = r->o.band_time_s;
    double t = (double)i * r->dt;
    double a = ring_speed_at(r, n, t - tol), b = ring_speed_at(r, n, t + tol);
    double mn = fmin(a, b), mx = fmax(a, b);
    double k = r->band_k;
    size_t first = (double)i > k ? i - (size_t)k : 0;
    size_t last = i + (size_t)k;
    if (last > n - 1)
        last = n - 1;
    for (size_t j = first; j <= last; j++) {
        double s = r->ring[j & r->mask];
        mn = s < mn ? s : mn;
        mx = s > mx ? s : mx;
    }
    return v < mn - dv - 1e-9 || v > mx + dv + 1e-9;
}

/* Band checks whose window the samples so far (n_known of them; the end
 * of the cycle when final) cover. */
static void band_drain(lev_runner *r, size_t n_known, int final)
{
    while (r->wait_n) {
        size_t i = r->wait_i[r->wait_head & r->mask];
        if (!final && i + r->reach >= n_known)
            break;
        if (ring_outside(r, final ? n_known : SIZE_MAX, i,
                         r->wait_v[r->wait_head & r->mask]))
            r->outside_n += 1.0;
        r->wait_head++;
        r->wait_n--;
    }
}

int lev_runner_push(lev_runner *r, double speed_mps, double grade_rad,
                    double ambient_C, double aux_W, lev_step *out,
                    lev_error *err)
{
    if (!r)
        return lev_fail(err, LEV_E_INVALID, "", 0, "", "lev_runner_push: no runner");
    if (r->status)
        return lev_fail(err, r->status, r->name, 0, "",
                        "the run has stopped (at step %zu)", r->i);
    const lev_model *m = r->m;
    const size_t i = r->i;
    lev_step *restrict s = out ? out : &r->local;
    if (i == 0) {
        /* the pack starts at the given temperature, else at the first
         * ambient */
        r->amb0 = ambient_C;
        r->st.battery_temp_C = isnan(r->o.battery_temp0_C) ? ambient_C
                                                           : r->o.battery_temp0_C;
        if (!(r->st.battery_temp_C >= LEV_TEMP_MIN_C &&
              r->st.battery_temp_C <= LEV_TEMP_MAX_C))
            r->st.battery_temp_C = m->veh.ambient_C; /* the step refuses it */
        r->tb_min = r->tb_max = r->tb_start = r->st.battery_temp_C;
    }
    /* the ring's oldest entry is no longer needed once every waiting step
     * is past it: the window is at most `reach` back */
    r->ring[i & r->mask] = speed_mps;
    int rc = lev_step_advance_env(m, &r->st, speed_mps, grade_rad, ambient_C,
                                  aux_W, r->dt, s);
    if (rc == LEV_E_INVALID) {
        r->status = lev_fail_values(err, r->name, i, speed_mps, grade_rad,
                                    ambient_C, aux_W);
        return r->status;
    }
    /* a model that gives a non-finite result (a vehicle value far beyond
     * any vehicle's) must never be reported as a run: NaN and infinity
     * propagate through the sum */
    if (!isfinite(s->soc + s->p_battery_W + s->distance_m + s->speed_mps +
                  s->current_A + s->p_wheel_W + s->p_motor_mech_W)) {
        r->status = lev_fail(err, LEV_E_INVALID, r->name, 0, "result",
                             "step %zu (t = %g s): the model gives a "
                             "non-finite SOC, power, current, speed or "
                             "distance: a vehicle value is beyond what a "
                             "vehicle has (check the vehicle's parameters)",
                             i + 1, (double)i * r->dt);
        return r->status;
    }
    r->tb_min = s->battery_temp_C < r->tb_min ? s->battery_temp_C : r->tb_min;
    r->tb_max = s->battery_temp_C > r->tb_max ? s->battery_temp_C : r->tb_max;
    s->time_s = (double)i * r->dt;
    r->nsteps++;
    r->i = i + 1;
    if (r->fn)
        r->fn(r->user, i, s);
    r->v_last = s->speed_mps;
    double target_prev = r->target_prev;
    r->target_prev = speed_mps;
    if (i == 0) { /* the initial operating point: no time passes */
        r->v_first = s->speed_mps;
        if (s->flags)
            add_flags(&r->acc, s->flags);
        if (s->flags & LEV_F_TRACE_MISS) {
            r->def_max = s->speed_target_mps - s->speed_mps;
            r->def_sum = r->def_max;
        }
        return LEV_OK;
    }

    double pw = s->p_wheel_W, pm = s->p_motor_mech_W,
           pe = s->p_motor_elec_W, pb = s->p_battery_W;
    double pc = s->ocv_V * s->current_A;
    r->w_pos += pw > 0.0 ? pw : 0.0;
    r->w_neg += pw < 0.0 ? pw : 0.0;
    r->mm_pos += pm > 0.0 ? pm : 0.0;
    r->mm_neg += pm < 0.0 ? pm : 0.0;
    r->me_pos += pe > 0.0 ? pe : 0.0;
    r->me_neg += pe < 0.0 ? pe : 0.0;
    r->b_pos += pb > 0.0 ? pb : 0.0;
    r->b_neg += pb < 0.0 ? pb : 0.0;
    r->chem += pc;
    r->chem_abs += fabs(pc);
    r->aux += s->p_aux_W;
    r->l_dl += s->loss_driveline_W;
    r->l_m += s->loss_motor_W;
    r->l_inv += s->loss_inverter_W;
    r->l_b += s->loss_battery_W;
    r->l_f += s->loss_friction_W;
    r->amp += s->current_A;
    r->amp_soc += s->current_soc_A;
    r->clim += s->p_climate_W;
    r->amb_sum += s->ambient_C;
    r->dist += s->distance_m;
    r->w_inertia += s->f_inertia_N * s->distance_m;
    r->dv2 += s->accel_mps2 * s->accel_mps2;
    r->dist_t += r->mid ? 0.5 * (speed_mps + target_prev) : speed_mps;

    r->pk_w = pw > r->pk_w ? pw : r->pk_w;
    r->pk_m = pm > r->pk_m ? pm : r->pk_m;
    r->pk_b = pb > r->pk_b ? pb : r->pk_b;
    r->mn_b = pb < r->mn_b ? pb : r->mn_b;
    r->pk_i = s->current_A > r->pk_i ? s->current_A : r->pk_i;
    r->pk_wm = s->omega_motor_radps > r->pk_wm ? s->omega_motor_radps : r->pk_wm;
    if (s->speed_mps > 0.0) {
        r->ratio_sum += s->ratio_gearbox;
        r->moving++;
    }
    if (s->flags) {
        add_flags(&r->acc, s->flags);
        if (s->flags & LEV_F_DERATED)
            r->acc.derate_time_s += r->dt;
        if (s->flags & LEV_F_TRACE_MISS) {
            double deficit = s->speed_target_mps - s->speed_mps;
            r->def_max = deficit > r->def_max ? deficit : r->def_max;
            r->def_sum += deficit;
            /* a step on the trace is inside the band by definition; one
             * off it waits for the samples after it */
            size_t w = r->wait_head + r->wait_n;
            r->wait_i[w & r->mask] = i;
            r->wait_v[w & r->mask] = s->speed_mps;
            r->wait_n++;
        }
    }
    if (r->wait_n)
        band_drain(r, r->i, 0);

    if (rc == LEV_E_DEPLETED) {
        r->acc.depleted = 1;
        r->acc.depleted_time_s = s->time_s;
        if (r->o.stop_on_depletion) {
            char of[48] = "";
            if (r->n_total)
                snprintf(of, sizeof of, " of %zu", r->n_total);
            r->status = lev_fail(err, LEV_E_DEPLETED, r->name, 0, "soc",
                                 "battery reached its SOC floor %g at t = %g s "
                                 "(step %zu%s, %.3f km driven)",
                                 m->veh.soc_min, s->time_s, i + 1, of,
                                 r->dist / 1000.0);
            return r->status;
        }
    }
    return LEV_OK;
}

int lev_runner_after(lev_runner *r, double speed_mps)
{
    if (!r || !r->status || !r->wait_n)
        return 0;
    size_t j = r->i + r->n_after;
    if (j > r->i - 1 + r->reach)
        return 0; /* enough: every waiting step's window is covered */
    r->ring[j & r->mask] = speed_mps;
    r->n_after++;
    /* the steps whose window is now whole, before the ring turns over */
    band_drain(r, r->i + r->n_after, 0);
    return 1;
}

int lev_runner_finish(lev_runner *r, lev_summary *sum, lev_error *err)
{
    if (!r || !sum)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_runner_finish: no runner or no summary");
    memset(sum, 0, sizeof *sum);
    if (r->nsteps == 0 && r->status == LEV_OK)
        return lev_fail(err, LEV_E_INVALID, r->name, 0, "cycle",
                        "the cycle has no samples");
    /* the band checks still waiting: the cycle ends at the last sample
     * pushed (after a stop, at the last step run, as a whole-cycle run's
     * window would reach on: see lev_run) */
    band_drain(r, r->i + r->n_after, 1);
    const lev_model *m = r->m;
    const double dt = r->dt;
    const int mid = r->mid;
    *sum = r->acc;
    sum->steps = r->nsteps;
    sum->soc0 = r->o.soc0;
    sum->e_wheel_pos_J = r->w_pos * dt;
    sum->e_wheel_neg_J = r->w_neg * dt;
    sum->e_motor_mech_pos_J = r->mm_pos * dt;
    sum->e_motor_mech_neg_J = r->mm_neg * dt;
    sum->e_motor_elec_pos_J = r->me_pos * dt;
    sum->e_motor_elec_neg_J = r->me_neg * dt;
    sum->e_battery_pos_J = r->b_pos * dt;
    sum->e_battery_neg_J = r->b_neg * dt;
    sum->e_battery_J = (r->b_pos + r->b_neg) * dt;
    sum->e_battery_chem_J = r->chem * dt;
    sum->e_aux_J = r->aux * dt;
    sum->loss_driveline_J = r->l_dl * dt;
    sum->loss_motor_J = r->l_m * dt;
    sum->loss_inverter_J = r->l_inv * dt;
    sum->loss_battery_J = r->l_b * dt;
    sum->loss_friction_J = r->l_f * dt;
    sum->charge_Ah = r->amp * dt / 3600.0;
    sum->distance_m = r->dist;
    sum->distance_target_m = r->dist_t * dt;
    sum->speed_deficit_max_mps = r->def_max;
    sum->time_outside_band_s = r->outside_n * dt;
    sum->p_wheel_peak_W = r->pk_w;
    sum->p_motor_mech_peak_W = r->pk_m;
    sum->p_battery_peak_W = r->pk_b;
    sum->p_battery_min_W = r->mn_b;
    sum->current_peak_A = r->pk_i;
    sum->omega_motor_peak_radps = r->pk_wm;
    sum->duration_s = r->nsteps ? (double)(r->nsteps - 1) * dt : 0.0;
    sum->soc_final = r->st.soc;
    sum->delta_soc = sum->soc0 - r->st.soc;
    sum->distance_deficit_m = sum->distance_target_m - sum->distance_m;
    sum->speed_deficit_mean_mps =
        sum->n_trace_miss ? r->def_sum / (double)sum->n_trace_miss : 0.0;
    sum->ratio_mean = r->moving ? r->ratio_sum / (double)r->moving : 0.0;
    sum->eff_motor_mean = sum->e_motor_elec_pos_J > 1e-9
                              ? sum->e_motor_mech_pos_J / sum->e_motor_elec_pos_J
                              : 0.0;
    sum->battery_Wh_per_km = sum->distance_m >= LEV_MIN_DISTANCE_M
                                 ? (sum->e_battery_J / 3600.0) /
                                       (sum->distance_m / 1000.0)
                                 : 0.0;
    double flows = sum->e_wheel_pos_J + sum->e_wheel_neg_J +
                   sum->loss_driveline_J + sum->loss_motor_J +
                   sum->loss_inverter_J + sum->loss_battery_J +
                   sum->loss_friction_J + sum->e_aux_J;
    sum->audit_residual_J = sum->e_battery_chem_J - flows;
    double mat = m->mass_at_kg;
    sum->ke_change_J = 0.5 * mat * (r->v_last * r->v_last - r->v_first * r->v_first);
    sum->inertia_bias_J = mid ? 0.0 : 0.5 * mat * r->dv2 * dt * dt;
    /* with component inertias the apparent mass moves with the ratio: the
     * closure holds for C_at only */
    sum->mech_residual_J = m->has_inertia ? 0.0
        : r->w_inertia - sum->ke_change_J - sum->inertia_bias_J;
    /* the charge the SOC counted (equal to charge_Ah without the thermal
     * model; with it, Peukert's weighting and the capacity factor) */
    sum->charge_soc_Ah = r->amp_soc * dt / 3600.0;
    sum->charge_residual_Ah =
        sum->charge_soc_Ah - sum->delta_soc * m->veh.capacity_Ah;
    sum->e_climate_J = r->clim * dt;
    sum->ambient_mean_C = r->nsteps > 1 ? r->amb_sum / (double)(r->nsteps - 1)
                                        : r->amb0;
    sum->battery_temp_start_C = r->tb_start;
    sum->battery_temp_end_C = r->st.battery_temp_C;
    sum->battery_temp_min_C = r->tb_min;
    sum->battery_temp_max_C = r->tb_max;
    sum->audit_residual_pct =
        r->chem_abs > 0.0 ? 100.0 * sum->audit_residual_J / (r->chem_abs * dt) : 0.0;
    return r->status;
}

/* The run over a whole cycle: every sample pushed through a runner. */
static int run_impl(const lev_model *m, const lev_cycle *c,
                    const lev_run_options *o, lev_step *steps_out,
                    lev_run_step_fn fn, void *user, lev_summary *sum,
                    lev_error *err)
{
    if (!m || !sum)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_run: no model or no summary");
    memset(sum, 0, sizeof *sum);
    if (m->abi_stamp != LEV_ABI_STAMP)
        return lev_fail(err, LEV_E_INVALID, "", 0, "model",
                        "not a model lev_model_init prepared (or one it "
                        "refused)");
    if (!c || c->n < 1 || !c->speed_mps)
        return lev_fail(err, LEV_E_INVALID, c ? c->name : "", 0, "cycle",
                        "the cycle has no samples");
    int st = LEV_OK;
    lev_runner *r = runner_new(m, o, c->dt_s, c->name, fn, user, err, &st);
    if (!r)
        return st;
    r->n_total = c->n;
    for (size_t i = 0; i < c->n; i++) {
        double grade = c->grade_rad ? c->grade_rad[i] : m->veh.grade_rad;
        double amb = c->ambient_C ? c->ambient_C[i] : m->veh.ambient_C;
        if (lev_runner_push(r, c->speed_mps[i], grade, amb,
                            c->aux_W ? c->aux_W[i] : NAN,
                            steps_out ? &steps_out[i] : NULL, err))
            break;
    }
    /* a run that stopped still sees the cycle's samples after its last
     * step in the band of the steps before it */
    for (size_t j = r->i; j < c->n && lev_runner_after(r, c->speed_mps[j]); j++)
        ;
    st = lev_runner_finish(r, sum, err);
    lev_runner_free(r);
    return st;
}

int lev_run(const lev_model *m, const lev_cycle *c, const lev_run_options *o,
            lev_step *steps_out, lev_summary *sum, lev_error *err)
{
    return run_impl(m, c, o, steps_out, NULL, NULL, sum, err);
}

int lev_run_stream(const lev_model *m, const lev_cycle *c,
                   const lev_run_options *o, lev_run_step_fn fn, void *user,
                   lev_summary *sum, lev_error *err)
{
    return run_impl(m, c, o, NULL, fn, user, sum, err);
}
