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

int lev_fail_sample(lev_error *err, const lev_cycle *c, size_t i, double grade,
                    double ambient_C)
{
    double aux = c->aux_W ? c->aux_W[i] : 0.0;
    if (!(aux >= 0.0 && aux < 1e7))
        return lev_fail(err, LEV_E_INVALID, c->name, 0, "aux_W",
                        "sample %zu: auxiliary power %g W is not a load (>= 0, "
                        "below 10 MW)", i + 1, aux);
    if (!(ambient_C >= LEV_TEMP_MIN_C && ambient_C <= LEV_TEMP_MAX_C))
        return lev_fail(err, LEV_E_INVALID, c->name, 0, "ambient_C",
                        "sample %zu: ambient %g °C is not one a road vehicle "
                        "meets (-60 to 80 °C)", i + 1, ambient_C);
    return lev_fail(err, LEV_E_INVALID, c->name, 0, "speed",
                    "sample %zu: speed %g m/s or grade %g rad is not a finite, "
                    "non-negative value", i + 1, c->speed_mps[i], grade);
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

/* The run, its steps into steps_out (may be NULL) and to fn (may be
 * NULL) as they are made. */
static int run_impl(const lev_model *m, const lev_cycle *c,
                    const lev_run_options *o, lev_step *steps_out,
                    lev_run_step_fn fn, void *user, lev_summary *sum,
                    lev_error *err)
{
    lev_run_options def;
    if (!o) {
        lev_run_options_default(&def);
        o = &def;
    }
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
    if (!(isfinite(c->dt_s) && c->dt_s > 0.0))
        return lev_fail(err, LEV_E_INVALID, c->name, 0, "dt_s",
                        "time step must be above 0, is %g", c->dt_s);
    if (!(isfinite(o->soc0) && o->soc0 > m->veh.soc_min && o->soc0 <= 1.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, "soc0",
                        "initial SOC must be above the floor %g and at most "
                        "1, is %g", m->veh.soc_min, o->soc0);
    if (!isnan(o->battery_temp0_C) &&
        !(o->battery_temp0_C >= LEV_TEMP_MIN_C && o->battery_temp0_C <= LEV_TEMP_MAX_C))
        return lev_fail(err, LEV_E_INVALID, "", 0, "battery_temp0_C",
                        "initial battery temperature %g °C is not one a road "
                        "vehicle meets (-60 to 80 °C)", o->battery_temp0_C);
    if (!(isfinite(o->band_speed_mps) && o->band_speed_mps >= 0.0 &&
          o->band_time_s >= 0.0 && o->band_time_s <= 60.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, "band",
                        "trace band must be >= 0 in speed and from 0 to 60 s "
                        "in time");

    /* Power sums over the steps, multiplied by dt once at the end; kept in
     * locals, which the compiler can hold in registers (it cannot through a
     * pointer that may alias the step being read). */
    double w_pos = 0, w_neg = 0, mm_pos = 0, mm_neg = 0, me_pos = 0, me_neg = 0;
    double b_pos = 0, b_neg = 0, chem = 0, chem_abs = 0, aux = 0;
    double l_dl = 0, l_m = 0, l_inv = 0, l_b = 0, l_f = 0, amp = 0, amp_soc = 0;
    double clim = 0, amb_sum = 0, tb_min = 0, tb_max = 0;
    double dist = 0, dist_t = 0, def_max = 0, def_sum = 0, outside_n = 0;
    double pk_w = 0, pk_m = 0, pk_b = 0, mn_b = 0, pk_i = 0, pk_wm = 0;
    double ratio_sum = 0.0, w_inertia = 0.0, dv2 = 0.0, v_first = 0.0, v_last = 0.0;
    size_t moving = 0, nsteps = 0;
    lev_summary acc; /* flag counts, depletion */
    memset(&acc, 0, sizeof acc);
    lev_state st;
    lev_state_init(m, &st, o->soc0);
    /* the pack starts at the given temperature, else at the first ambient */
    double amb0 = c->ambient_C ? c->ambient_C[0] : m->veh.ambient_C;
    st.battery_temp_C = isnan(o->battery_temp0_C) ? amb0 : o->battery_temp0_C;
    if (!(st.battery_temp_C >= LEV_TEMP_MIN_C && st.battery_temp_C <= LEV_TEMP_MAX_C))
        st.battery_temp_C = m->veh.ambient_C; /* the step refuses the sample */
    tb_min = tb_max = st.battery_temp_C;
    double tb_start = st.battery_temp_C;
    const double dt = c->dt_s;
    const int mid = m->veh.speed_point == LEV_SPEED_MID;
    lev_step local;
    int status = LEV_OK;

    for (size_t i = 0; i < c->n; i++) {
        lev_step *s = steps_out ? &steps_out[i] : &local;
        double grade = c->grade_rad ? c->grade_rad[i] : m->veh.grade_rad;
        double amb = c->ambient_C ? c->ambient_C[i] : m->veh.ambient_C;
        int rc = lev_step_advance_env(m, &st, c->speed_mps[i], grade, amb,
                                          c->aux_W ? c->aux_W[i] : NAN, dt, s);
        if (rc == LEV_E_INVALID) {
            status = lev_fail_sample(err, c, i, grade, amb);
            break;
        }
        /* a model that gives a non-finite result (a vehicle value far
         * beyond any vehicle's) must never be reported as a run: NaN and
         * infinity propagate through the sum */
        if (!isfinite(s->soc + s->p_battery_W + s->distance_m + s->speed_mps +
                      s->current_A + s->p_wheel_W + s->p_motor_mech_W)) {
            status = lev_fail(err, LEV_E_INVALID, c->name, 0, "result",
                              "step %zu (t = %g s): the model gives a "
                              "non-finite SOC, power, current, speed or "
                              "distance: a vehicle value is beyond what a "
                              "vehicle has (check the vehicle's parameters)",
                              i + 1, (double)i * c->dt_s);
            break;
        }
        tb_min = s->battery_temp_C < tb_min ? s->battery_temp_C : tb_min;
        tb_max = s->battery_temp_C > tb_max ? s->battery_temp_C : tb_max;
        s->time_s = (double)i * dt;
        nsteps++;
        if (fn)
            fn(user, i, s);
        v_last = s->speed_mps;
        if (i == 0) { /* the initial operating point: no time passes */
            v_first = s->speed_mps;
            if (s->flags)
                add_flags(&acc, s->flags);
            if (s->flags & LEV_F_TRACE_MISS) {
                def_max = s->speed_target_mps - s->speed_mps;
                def_sum = def_max;
            }
            continue;
        }

        double pw = s->p_wheel_W, pm = s->p_motor_mech_W,
               pe = s->p_motor_elec_W, pb = s->p_battery_W;
        double pc = s->ocv_V * s->current_A;
        w_pos += pw > 0.0 ? pw : 0.0;
        w_neg += pw < 0.0 ? pw : 0.0;
        mm_pos += pm > 0.0 ? pm : 0.0;
        mm_neg += pm < 0.0 ? pm : 0.0;
        me_pos += pe > 0.0 ? pe : 0.0;
        me_neg += pe < 0.0 ? pe : 0.0;
        b_pos += pb > 0.0 ? pb : 0.0;
        b_neg += pb < 0.0 ? pb : 0.0;
        chem += pc;
        chem_abs += fabs(pc);
        aux += s->p_aux_W;
        l_dl += s->loss_driveline_W;
        l_m += s->loss_motor_W;
        l_inv += s->loss_inverter_W;
        l_b += s->loss_battery_W;
        l_f += s->loss_friction_W;
        amp += s->current_A;
        amp_soc += s->current_soc_A;
        clim += s->p_climate_W;
        amb_sum += s->ambient_C;
        dist += s->distance_m;
        w_inertia += s->f_inertia_N * s->distance_m;
        dv2 += s->accel_mps2 * s->accel_mps2;
        dist_t += mid ? 0.5 * (c->speed_mps[i] + c->speed_mps[i - 1])
                      : c->speed_mps[i];

        pk_w = pw > pk_w ? pw : pk_w;
        pk_m = pm > pk_m ? pm : pk_m;
        pk_b = pb > pk_b ? pb : pk_b;
        mn_b = pb < mn_b ? pb : mn_b;
        pk_i = s->current_A > pk_i ? s->current_A : pk_i;
        pk_wm = s->omega_motor_radps > pk_wm ? s->omega_motor_radps : pk_wm;
        if (s->speed_mps > 0.0) {
            ratio_sum += s->ratio_gearbox;
            moving++;
        }
        if (s->flags) {
            add_flags(&acc, s->flags);
            if (s->flags & LEV_F_DERATED)
                acc.derate_time_s += dt;
            if (s->flags & LEV_F_TRACE_MISS) {
                double deficit = s->speed_target_mps - s->speed_mps;
                def_max = deficit > def_max ? deficit : def_max;
                def_sum += deficit;
                /* a step on the trace is inside the band by definition */
                if (lev_outside_band(c, i, s->speed_mps, o->band_speed_mps,
                                 o->band_time_s))
                    outside_n += 1.0;
            }
        }

        if (rc == LEV_E_DEPLETED) {
            acc.depleted = 1;
            acc.depleted_time_s = s->time_s;
            if (o->stop_on_depletion) {
                status = lev_fail(err, LEV_E_DEPLETED, c->name, 0, "soc",
                                  "battery reached its SOC floor %g at t = "
                                  "%g s (step %zu of %zu, %.3f km driven)",
                                  m->veh.soc_min, s->time_s, i + 1, c->n,
                                  dist / 1000.0);
                break;
            }
        }
    }

    *sum = acc;
    sum->steps = nsteps;
    sum->soc0 = o->soc0;
    sum->e_wheel_pos_J = w_pos * dt;
    sum->e_wheel_neg_J = w_neg * dt;
    sum->e_motor_mech_pos_J = mm_pos * dt;
    sum->e_motor_mech_neg_J = mm_neg * dt;
    sum->e_motor_elec_pos_J = me_pos * dt;
    sum->e_motor_elec_neg_J = me_neg * dt;
    sum->e_battery_pos_J = b_pos * dt;
    sum->e_battery_neg_J = b_neg * dt;
    sum->e_battery_J = (b_pos + b_neg) * dt;
    sum->e_battery_chem_J = chem * dt;
    sum->e_aux_J = aux * dt;
    sum->loss_driveline_J = l_dl * dt;
    sum->loss_motor_J = l_m * dt;
    sum->loss_inverter_J = l_inv * dt;
    sum->loss_battery_J = l_b * dt;
    sum->loss_friction_J = l_f * dt;
    sum->charge_Ah = amp * dt / 3600.0;
    sum->distance_m = dist;
    sum->distance_target_m = dist_t * dt;
    sum->speed_deficit_max_mps = def_max;
    sum->time_outside_band_s = outside_n * dt;
    sum->p_wheel_peak_W = pk_w;
    sum->p_motor_mech_peak_W = pk_m;
    sum->p_battery_peak_W = pk_b;
    sum->p_battery_min_W = mn_b;
    sum->current_peak_A = pk_i;
    sum->omega_motor_peak_radps = pk_wm;
    sum->duration_s = nsteps ? (double)(nsteps - 1) * dt : 0.0;
    sum->soc_final = st.soc;
    sum->delta_soc = sum->soc0 - st.soc;
    sum->distance_deficit_m = sum->distance_target_m - sum->distance_m;
    sum->speed_deficit_mean_mps =
        sum->n_trace_miss ? def_sum / (double)sum->n_trace_miss : 0.0;
    sum->ratio_mean = moving ? ratio_sum / (double)moving : 0.0;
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
    sum->ke_change_J = 0.5 * mat * (v_last * v_last - v_first * v_first);
    sum->inertia_bias_J = mid ? 0.0 : 0.5 * mat * dv2 * dt * dt;
    /* with component inertias the apparent mass moves with the ratio: the
     * closure holds for C_at only */
    sum->mech_residual_J = m->has_inertia ? 0.0
        : w_inertia - sum->ke_change_J - sum->inertia_bias_J;
    /* the charge the SOC counted (equal to charge_Ah without the thermal
     * model; with it, Peukert's weighting and the capacity factor) */
    sum->charge_soc_Ah = amp_soc * dt / 3600.0;
    sum->charge_residual_Ah =
        sum->charge_soc_Ah - sum->delta_soc * m->veh.capacity_Ah;
    sum->e_climate_J = clim * dt;
    sum->ambient_mean_C = nsteps > 1 ? amb_sum / (double)(nsteps - 1) : amb0;
    sum->battery_temp_start_C = tb_start;
    sum->battery_temp_end_C = st.battery_temp_C;
    sum->battery_temp_min_C = tb_min;
    sum->battery_temp_max_C = tb_max;
    sum->audit_residual_pct =
        chem_abs > 0.0 ? 100.0 * sum->audit_residual_J / (chem_abs * dt) : 0.0;
    return status;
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
