/* Whole-cycle run: steps the model over a cycle, integrates energies,
 * charge and losses, checks the trace band, and closes the energy audit. */
#include "internal.h"

#include <math.h>
#include <string.h>

void lev_run_options_default(lev_run_options *o)
{
    memset(o, 0, sizeof *o);
    o->soc0 = 1.0;
    o->band_speed_mps = 2.0 / 3.6;
    o->band_time_s = 1.0;
    o->stop_on_depletion = 1;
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

static int outside_band(const lev_cycle *c, size_t i, double v, double dv,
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
    for (size_t i = 0; i < n && i < c->n; i++)
        if (outside_band(c, i, steps[i].speed_mps, band_speed_mps, band_time_s))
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
}

int lev_run(const lev_model *m, const lev_cycle *c, const lev_run_options *o,
            lev_step *steps_out, lev_summary *sum, lev_error *err)
{
    lev_run_options def;
    if (!o) {
        lev_run_options_default(&def);
        o = &def;
    }
    memset(sum, 0, sizeof *sum);
    if (!c || c->n < 1 || !c->speed_mps)
        return lev_fail(err, LEV_E_INVALID, c ? c->name : "", 0, "cycle",
                        "the cycle has no samples");
    if (!(isfinite(c->dt_s) && c->dt_s > 0.0))
        return lev_fail(err, LEV_E_INVALID, c->name, 0, "dt_s",
                        "time step must be above 0, is %g", c->dt_s);
    if (!(isfinite(o->soc0) && o->soc0 > m->veh.soc_min && o->soc0 <= 1.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, "soc0",
                        "initial SOC must be above the floor %g and at most "
                        "1, is %g", m->veh.soc_min, o->soc0);
    if (!(isfinite(o->band_speed_mps) && o->band_speed_mps >= 0.0 &&
          isfinite(o->band_time_s) && o->band_time_s >= 0.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, "band",
                        "trace band must be >= 0 in speed and time");

    /* accumulate in a local: the compiler keeps it in registers, which it
     * cannot do through a pointer that may alias the step it reads */
    lev_summary acc;
    memset(&acc, 0, sizeof acc);
    acc.soc0 = o->soc0;
    lev_state st;
    lev_state_init(m, &st, o->soc0);
    const double dt = c->dt_s;
    const int mid = m->veh.speed_point == LEV_SPEED_MID;
    double deficit_sum = 0.0, chem_abs = 0.0, ratio_sum = 0.0;
    size_t moving = 0;
    lev_step local;
    int status = LEV_OK;

    for (size_t i = 0; i < c->n; i++) {
        lev_step *s = steps_out ? &steps_out[i] : &local;
        double grade = c->grade_rad ? c->grade_rad[i] : m->veh.grade_rad;
        int rc = lev_step_advance(m, &st, c->speed_mps[i], grade, dt, s);
        if (rc == LEV_E_INVALID) {
            status = lev_fail(err, LEV_E_INVALID, c->name, 0, "speed",
                              "sample %zu: speed %g m/s or grade %g rad is "
                              "not a finite, non-negative value",
                              i + 1, c->speed_mps[i], grade);
            break;
        }
        s->time_s = (double)i * dt;
        acc.steps++;
        if (i == 0) { /* the initial operating point: no time passes */
            if (s->flags)
                add_flags(&acc, s->flags);
            continue;
        }

        double pw = s->p_wheel_W, pm = s->p_motor_mech_W,
               pe = s->p_motor_elec_W, pb = s->p_battery_W;
        double chem = s->ocv_V * s->current_A;
        if (pw > 0.0) acc.e_wheel_pos_J += pw * dt; else acc.e_wheel_neg_J += pw * dt;
        if (pm > 0.0) acc.e_motor_mech_pos_J += pm * dt; else acc.e_motor_mech_neg_J += pm * dt;
        if (pe > 0.0) acc.e_motor_elec_pos_J += pe * dt; else acc.e_motor_elec_neg_J += pe * dt;
        if (pb > 0.0) acc.e_battery_pos_J += pb * dt; else acc.e_battery_neg_J += pb * dt;
        acc.e_battery_J += pb * dt;
        acc.e_battery_chem_J += chem * dt;
        chem_abs += fabs(chem) * dt;
        acc.e_aux_J += s->p_aux_W * dt;
        acc.loss_driveline_J += s->loss_driveline_W * dt;
        acc.loss_motor_J += s->loss_motor_W * dt;
        acc.loss_inverter_J += s->loss_inverter_W * dt;
        acc.loss_battery_J += s->loss_battery_W * dt;
        acc.loss_friction_J += s->loss_friction_W * dt;
        acc.charge_Ah += s->current_A * dt / 3600.0;

        acc.distance_m += s->distance_m;
        acc.distance_target_m +=
            (mid ? 0.5 * (c->speed_mps[i] + c->speed_mps[i - 1]) : c->speed_mps[i]) * dt;
        double deficit = s->speed_target_mps - s->speed_mps;
        if (deficit > acc.speed_deficit_max_mps)
            acc.speed_deficit_max_mps = deficit;
        if (s->flags & LEV_F_TRACE_MISS)
            deficit_sum += deficit;
        /* a step on the trace is inside the band by definition */
        if (s->speed_mps != s->speed_target_mps &&
            outside_band(c, i, s->speed_mps, o->band_speed_mps, o->band_time_s))
            acc.time_outside_band_s += dt;

        if (pw > acc.p_wheel_peak_W) acc.p_wheel_peak_W = pw;
        if (pm > acc.p_motor_mech_peak_W) acc.p_motor_mech_peak_W = pm;
        if (pb > acc.p_battery_peak_W) acc.p_battery_peak_W = pb;
        if (pb < acc.p_battery_min_W) acc.p_battery_min_W = pb;
        if (s->current_A > acc.current_peak_A) acc.current_peak_A = s->current_A;
        if (s->omega_motor_radps > acc.omega_motor_peak_radps)
            acc.omega_motor_peak_radps = s->omega_motor_radps;
        if (s->speed_mps > 0.0) {
            ratio_sum += s->ratio_gearbox;
            moving++;
        }
        if (s->flags) {
            add_flags(&acc, s->flags);
            if (s->flags & LEV_F_DERATED)
                acc.derate_time_s += dt;
        }

        if (rc == LEV_E_DEPLETED) {
            acc.depleted = 1;
            acc.depleted_time_s = s->time_s;
            if (o->stop_on_depletion) {
                status = lev_fail(err, LEV_E_DEPLETED, c->name, 0, "soc",
                                  "battery reached its SOC floor %g at t = "
                                  "%g s (step %zu of %zu, %.3f km driven)",
                                  m->veh.soc_min, s->time_s, i + 1, c->n,
                                  acc.distance_m / 1000.0);
                break;
            }
        }
    }

    *sum = acc;
    sum->duration_s = sum->steps ? (double)(sum->steps - 1) * dt : 0.0;
    sum->soc_final = st.soc;
    sum->delta_soc = sum->soc0 - st.soc;
    sum->distance_deficit_m = sum->distance_target_m - sum->distance_m;
    sum->speed_deficit_mean_mps =
        sum->n_trace_miss ? deficit_sum / (double)sum->n_trace_miss : 0.0;
    sum->ratio_mean = moving ? ratio_sum / (double)moving : 0.0;
    sum->eff_motor_mean = sum->e_motor_elec_pos_J > 0.0
                              ? sum->e_motor_mech_pos_J / sum->e_motor_elec_pos_J
                              : 0.0;
    sum->battery_Wh_per_km = sum->distance_m > 0.0
                                 ? (sum->e_battery_J / 3600.0) /
                                       (sum->distance_m / 1000.0)
                                 : 0.0;
    double flows = sum->e_wheel_pos_J + sum->e_wheel_neg_J +
                   sum->loss_driveline_J + sum->loss_motor_J +
                   sum->loss_inverter_J + sum->loss_battery_J +
                   sum->loss_friction_J + sum->e_aux_J;
    sum->audit_residual_J = sum->e_battery_chem_J - flows;
    sum->audit_residual_pct =
        chem_abs > 0.0 ? 100.0 * sum->audit_residual_J / chem_abs : 0.0;
    return status;
}
