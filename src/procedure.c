/* Test procedures: the energy figures of a cycle (thesis table 5.2) and the
 * repeat-until-depleted range test with its mains recharge (section 5.2).
 * docs/procedure.md gives the definitions. */
#include "levsim/procedure.h"
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int lev_energy_figures_compute(const lev_model *m, const lev_cycle *c,
                               double soc_a, double soc_b,
                               lev_energy_figures *out, lev_error *err)
{
    memset(out, 0, sizeof *out);
    const double soc0[2] = {soc_a, soc_b};
    const double window = m->veh.soc_max - m->veh.soc_min;
    for (int k = 0; k < 2; k++) {
        lev_run_options o;
        lev_run_options_default(&o);
        o.soc0 = soc0[k];
        lev_summary s;
        int st = lev_run(m, c, &o, NULL, &s, err);
        if (st == LEV_E_DEPLETED) {
            out->depleted[k] = 1; /* the figures of the part it drove */
            lev_error_clear(err);
        } else if (st) {
            return st;
        }
        out->distance_run_m[k] = s.distance_m;
        if (k == 0) {
            out->distance_m = s.distance_m;
            out->cycle_distance_m = s.distance_target_m;
            out->energy_no_regen_J = s.e_wheel_pos_J;
            out->energy_full_regen_J = s.e_wheel_pos_J + s.e_wheel_neg_J;
            out->peak_power_W = s.p_motor_mech_peak_W;
        }
        out->soc_start[k] = soc0[k];
        out->charge_Ah[k] = s.charge_Ah;
        out->delta_soc[k] = s.delta_soc;
        out->battery_Wh_per_km[k] = s.battery_Wh_per_km;
        out->range_km[k] = s.delta_soc > 1e-12
                               ? s.distance_m / 1000.0 * window / s.delta_soc
                               : INFINITY;
    }
    out->range_mean_km = 0.5 * (out->range_km[0] + out->range_km[1]);
    return LEV_OK;
}

const char *lev_range_stop_name(int stop)
{
    switch (stop) {
    case LEV_STOP_TRACE: return "trace";
    case LEV_STOP_POWER: return "battery_power";
    case LEV_STOP_FLOOR: return "soc_floor";
    case LEV_STOP_MAX_CYCLES: return "max_cycles";
    case LEV_STOP_NO_MOTION: return "cannot_start";
    default: return "none";
    }
}

void lev_range_options_default(lev_range_options *o)
{
    memset(o, 0, sizeof *o);
    o->soc0 = 1.0;
    o->band_speed_mps = 2.0 / 3.6;
    o->band_time_s = 1.0;
    o->excursion_max_s = 0.0;
    o->strict = 0;
    o->max_cycles = 10000;
    o->charger_eff = 0.90;
    o->charge_current_A = 0.0;
}

/* Energy into the terminals and I^2 R loss of a constant-current charge
 * from soc_a up to soc_b: integrate (OCV + I R) I dt with
 * dt = 3600 C dSOC / I (trapezoids, 1000 intervals). */
static void recharge(const lev_vehicle *v, double soc_a, double soc_b,
                     double current_A, double temp_C, double charge_Ah,
                     double *term_J, double *loss_J)
{
    *term_J = 0.0;
    *loss_J = 0.0;
    if (!(soc_b > soc_a))
        return;
    const int n = 1000;
    /* with the thermal model the pack charges at its temperature at the
     * end of the test (held: a C/10 charge warms it little), and what goes
     * back is the charge drawn: the capacity Peukert's law and the cold
     * withheld was not used, so it needs no recharge */
    double h = (soc_b - soc_a) / n, q = 3600.0 * v->capacity_Ah * h;
    if (v->thermal)
        q = 3600.0 * (charge_Ah > 0.0 ? charge_Ah : 0.0) / n;
    for (int k = 0; k <= n; k++) {
        double soc = soc_a + h * k, w = (k == 0 || k == n) ? 0.5 : 1.0;
        double ocv, r;
        if (v->thermal) {
            lev_battery_at(v, soc, temp_C, &ocv, &r, NULL, NULL);
        } else {
            ocv = lev_table1_eval(&v->battery_ocv, soc, NULL);
            r = lev_table1_eval(&v->battery_r, soc, NULL);
        }
        *term_J += w * (ocv + current_A * r) * q;
        *loss_J += w * current_A * r * q;
    }
}

int lev_range_test(const lev_model *m, const lev_cycle *c,
                   const lev_range_options *o, lev_range_cycle *rows,
                   size_t rows_cap, lev_step_callback cb, void *user,
                   lev_range_result *res, lev_error *err)
{
    lev_range_options def;
    if (!o) {
        lev_range_options_default(&def);
        o = &def;
    }
    memset(res, 0, sizeof *res);
    const lev_vehicle *v = &m->veh;
    if (!c || c->n < 2 || !c->speed_mps)
        return lev_fail(err, LEV_E_INVALID, c ? c->name : "", 0, "cycle",
                        "the range test needs a cycle of at least 2 samples");
    if (!(o->soc0 > v->soc_min && o->soc0 <= v->soc_max))
        return lev_fail(err, LEV_E_INVALID, "", 0, "soc0",
                        "must be above the floor %g and at most %g, is %g",
                        v->soc_min, v->soc_max, o->soc0);
    if (!(o->band_speed_mps >= 0.0 && o->band_time_s >= 0.0 &&
          o->excursion_max_s >= 0.0 && isfinite(o->band_speed_mps) &&
          isfinite(o->band_time_s) && isfinite(o->excursion_max_s)))
        return lev_fail(err, LEV_E_INVALID, "", 0, "band",
                        "tolerance band and excursion must be >= 0");
    if (o->max_cycles < 1)
        return lev_fail(err, LEV_E_INVALID, "", 0, "max_cycles",
                        "must be at least 1, is %d", o->max_cycles);
    if (!(o->charger_eff > 0.0 && o->charger_eff <= 1.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, "charger_eff",
                        "must be above 0 and at most 1, is %g", o->charger_eff);
    double i_ch = o->charge_current_A > 0.0 ? o->charge_current_A
                                            : v->capacity_Ah / 10.0;
    if (!isfinite(i_ch))
        return lev_fail(err, LEV_E_INVALID, "", 0, "charge_current_A",
                        "must be a finite current, is %g", o->charge_current_A);
    unsigned char *ref = calloc(c->n, 1);
    if (!ref)
        return lev_fail(err, LEV_E_NOMEM, c->name, 0, "", "out of memory");

    const double dt = c->dt_s, cyc_s = (double)(c->n - 1) * dt;
    lev_state st;
    lev_state_init(m, &st, o->soc0);
    /* the vehicle soaked at the first sample's ambient */
    double amb0 = c->ambient_C ? c->ambient_C[0] : v->ambient_C;
    if (amb0 >= LEV_TEMP_MIN_C && amb0 <= LEV_TEMP_MAX_C)
        st.battery_temp_C = amb0;
    lev_step step;
    int stop = LEV_STOP_NONE, status = LEV_OK;
    double run_s = 0.0, dist = 0.0, e_batt = 0.0, amp_s = 0.0;
    int rep;
    for (rep = 0; rep < o->max_cycles && !stop; rep++) {
        lev_range_cycle row;
        memset(&row, 0, sizeof row);
        row.index = rep + 1;
        row.soc_start = st.soc;
        size_t i;
        for (i = rep ? 1 : 0; i < c->n; i++) {
            double soc_before = st.soc;
            double grade = c->grade_rad ? c->grade_rad[i] : v->grade_rad;
            double amb = c->ambient_C ? c->ambient_C[i] : v->ambient_C;
            int rc = lev_step_advance_env(m, &st, c->speed_mps[i], grade, amb,
                                          c->aux_W ? c->aux_W[i] : NAN,
                                          dt, &step);
            if (rc == LEV_E_INVALID) {
                status = lev_fail_sample(err, c, i, grade, amb);
                stop = LEV_STOP_NONE;
                goto out;
            }
            step.time_s = rep * cyc_s + (double)i * dt;
            res->steps++;
            if (cb)
                cb(user, rep, &step);
            if (rep == 0 && i == 0)
                continue; /* the initial point: no time passes */

            /* the step that reaches the floor counts up to the floor: the
             * share f of it that the SOC above the floor pays for (the
             * test ends on the floor, not a step below it) */
            double f = 1.0;
            if (rc == LEV_E_DEPLETED && soc_before > v->soc_min &&
                soc_before > st.soc) {
                f = (soc_before - v->soc_min) / (soc_before - st.soc);
                st.soc = v->soc_min;
            }
            double pc = step.ocv_V * step.current_A;
            row.distance_m += f * step.distance_m;
            row.charge_Ah += f * step.current_A * dt / 3600.0;
            row.battery_Wh += f * step.p_battery_W * dt / 3600.0;
            row.internal_Wh += f * pc * dt / 3600.0;
            res->climate_Wh += f * step.p_climate_W * dt / 3600.0;
            if (f < 1.0)
                step.time_s -= (1.0 - f) * dt;
            res->steps_temp_outside += (step.flags & LEV_F_TEMP_OUTSIDE) != 0;

            int outside = (step.flags & LEV_F_TRACE_MISS) &&
                          lev_outside_band(c, i, step.speed_mps,
                                           o->band_speed_mps, o->band_time_s);
            if (outside)
                row.outside_band_s += dt;
            if (rep == 0)
                ref[i] = (unsigned char)outside;
            /* on a full battery the vehicle's own limits are the reference:
             * only excursions it did not make then end the test */
            int counts = outside && (o->strict || !ref[i]);
            run_s = counts ? run_s + dt : 0.0;
            if (counts && run_s > o->excursion_max_s + 1e-9)
                stop = (step.flags & LEV_F_BATT_LIMIT) ? LEV_STOP_POWER
                                                       : LEV_STOP_TRACE;
            if (rc == LEV_E_DEPLETED)
                stop = LEV_STOP_FLOOR;
            if (stop) {
                res->stop_time_s = step.time_s;
                break;
            }
        }
        row.complete = i >= c->n;
        row.soc_end = st.soc;
        double km = row.distance_m / 1000.0;
        row.Wh_per_km = km >= LEV_MIN_DISTANCE_M / 1000.0 ? row.battery_Wh / km : 0.0;
        row.internal_Wh_per_km = km >= LEV_MIN_DISTANCE_M / 1000.0 ? row.internal_Wh / km : 0.0;
        row.Ah_per_km = km >= LEV_MIN_DISTANCE_M / 1000.0 ? row.charge_Ah / km : 0.0;
        if (rows && (size_t)rep < rows_cap) {
            rows[rep] = row;
            res->rows = (size_t)rep + 1;
        }
        if (rep == 0) {
            res->outside_first_cycle_s = row.outside_band_s;
            /* a cycle the vehicle cannot drive (too steep, too fast for any
             * motion at all): repeating it would only drain the battery */
            double want = lev_cycle_distance_m(c);
            if (!stop && want > 0.0 && row.distance_m < 0.01 * want) {
                stop = LEV_STOP_NO_MOTION;
                res->stop_time_s = step.time_s;
            }
        }
        dist += row.distance_m;
        e_batt += row.battery_Wh;
        amp_s += row.charge_Ah;
        if (row.complete)
            res->cycles_complete++;
        else
            res->cycles = res->cycles_complete +
                          (cyc_s > 0.0 ? (step.time_s - rep * cyc_s) / cyc_s : 0.0);
    }
    if (!stop) {
        stop = LEV_STOP_MAX_CYCLES;
        res->stop_time_s = rep * cyc_s;
    }
    if (res->cycles == 0.0)
        res->cycles = res->cycles_complete;

    res->stop_reason = stop;
    res->range_km = dist / 1000.0;
    res->duration_s = res->stop_time_s;
    res->soc_end = st.soc;
    res->charge_Ah = amp_s;
    res->battery_Wh = e_batt;
    res->battery_Wh_per_km = dist >= LEV_MIN_DISTANCE_M ? e_batt / (dist / 1000.0) : 0.0;
    /* recharge back to the starting SOC at constant current */
    res->recharge_current_A = i_ch;
    double soc_from = st.soc; /* on the floor when the test ran down to it */
    double dsoc = o->soc0 - soc_from;
    res->recharge_time_h = dsoc > 0.0 ? v->capacity_Ah * dsoc / i_ch : 0.0;
    if (v->thermal)
        res->recharge_time_h = amp_s > 0.0 ? amp_s / i_ch : 0.0;
    double term_J, loss_J;
    recharge(v, soc_from, o->soc0, i_ch, st.battery_temp_C, amp_s, &term_J,
             &loss_J);
    res->battery_temp_end_C = v->thermal ? st.battery_temp_C : NAN;
    res->recharge_battery_Wh = term_J / 3600.0;
    res->recharge_loss_Wh = loss_J / 3600.0;
    res->mains_Wh = res->recharge_battery_Wh / o->charger_eff;
    res->charger_loss_Wh = res->mains_Wh - res->recharge_battery_Wh;
    res->mains_Wh_per_km = dist >= LEV_MIN_DISTANCE_M ? res->mains_Wh / (dist / 1000.0) : 0.0;
out:
    free(ref);
    return status;
}

int lev_range_run(const lev_vehicle *v, const lev_cycle *c, double soc0,
                  double band_kmh, double band_s, double excursion_max_s,
                  int strict, int max_cycles, double charger_eff,
                  double charge_current_A, double *values, double *rows,
                  size_t rows_cap, size_t *nrows, int *stop_reason,
                  lev_error *err)
{
    if (!v || !c || !values || !nrows || !stop_reason || (rows_cap && !rows))
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_range_run: no vehicle, cycle or outputs");
    lev_range_options opt;
    lev_range_options_default(&opt);
    const lev_range_options *o = &opt;
    if (!isnan(soc0))
        opt.soc0 = soc0;
    if (!isnan(band_kmh))
        opt.band_speed_mps = band_kmh / 3.6;
    if (!isnan(band_s))
        opt.band_time_s = band_s;
    if (!isnan(excursion_max_s))
        opt.excursion_max_s = excursion_max_s;
    opt.strict = strict;
    if (max_cycles > 0)
        opt.max_cycles = max_cycles;
    if (!isnan(charger_eff))
        opt.charger_eff = charger_eff;
    if (!isnan(charge_current_A))
        opt.charge_current_A = charge_current_A;
    *nrows = 0;
    lev_model *m = malloc(sizeof *m);
    lev_range_cycle *w = calloc(rows_cap ? rows_cap : 1, sizeof *w);
    if (!m || !w) {
        free(m);
        free(w);
        return lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    }
    lev_energy_figures g;
    lev_range_result r;
    int st = lev_model_init(m, v, err);
    if (!st)
        st = lev_energy_figures_compute(m, c, 1.0, 0.1, &g, err);
    if (!st)
        st = lev_range_test(m, c, o, w, rows_cap, NULL, NULL, &r, err);
    if (!st) {
        *stop_reason = r.stop_reason;
        lev_range_values(&r, &g, o, values, lev_range_key_count());
        int nk = lev_range_row_key_count();
        *nrows = r.rows < rows_cap ? r.rows : rows_cap;
        for (size_t k = 0; k < *nrows; k++)
            lev_range_row_values(&w[k], rows + k * (size_t)nk, nk);
    }
    free(m);
    free(w);
    return st;
}
