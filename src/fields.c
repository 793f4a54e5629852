/* The run's results as named fields: the summary's numbers in the order and
 * units of `levsim run --json`, and the per-step record's members with their
 * offsets (for bindings that view an array of lev_step without its C
 * declaration, such as numpy). */
#include "internal.h"

#include <math.h>
#include <stddef.h>

/* One list for the names and the values: X(name, expression). */
#define KWH 3.6e6
#define LEV_SUMMARY_FIELDS(X)                                                 \
    X("dt_s", c->dt_s)                                                        \
    X("steps", (double)s->steps)                                              \
    X("duration_s", s->duration_s)                                            \
    X("distance_km", s->distance_m / 1000.0)                                  \
    X("distance_target_km", s->distance_target_m / 1000.0)                    \
    X("wheel_energy_pos_kWh", s->e_wheel_pos_J / KWH)                         \
    X("wheel_energy_neg_kWh", s->e_wheel_neg_J / KWH)                         \
    X("motor_mech_energy_pos_kWh", s->e_motor_mech_pos_J / KWH)               \
    X("motor_mech_energy_neg_kWh", s->e_motor_mech_neg_J / KWH)               \
    X("motor_elec_energy_pos_kWh", s->e_motor_elec_pos_J / KWH)               \
    X("motor_elec_energy_neg_kWh", s->e_motor_elec_neg_J / KWH)               \
    X("battery_energy_kWh", s->e_battery_J / KWH)                             \
    X("battery_energy_out_kWh", s->e_battery_pos_J / KWH)                     \
    X("battery_energy_in_kWh", -s->e_battery_neg_J / KWH)                     \
    X("battery_internal_energy_kWh", s->e_battery_chem_J / KWH)               \
    X("aux_energy_kWh", s->e_aux_J / KWH)                                     \
    X("loss_driveline_kWh", s->loss_driveline_J / KWH)                        \
    X("loss_motor_kWh", s->loss_motor_J / KWH)                                \
    X("loss_inverter_kWh", s->loss_inverter_J / KWH)                          \
    X("loss_battery_kWh", s->loss_battery_J / KWH)                            \
    X("loss_friction_brake_kWh", s->loss_friction_J / KWH)                    \
    X("audit_residual_kWh", s->audit_residual_J / KWH)                        \
    X("audit_residual_pct", s->audit_residual_pct)                            \
    X("kinetic_energy_change_kWh", s->ke_change_J / KWH)                      \
    X("inertia_end_speed_bias_kWh", s->inertia_bias_J / KWH)                  \
    X("mech_closure_residual_kWh", s->mech_residual_J / KWH)                  \
    X("charge_closure_residual_Ah", s->charge_residual_Ah)                    \
    X("battery_Wh_per_km", s->battery_Wh_per_km)                              \
    X("charge_Ah", s->charge_Ah)                                              \
    X("soc0", s->soc0)                                                        \
    X("final_soc", s->soc_final)                                              \
    X("delta_soc", s->delta_soc)                                              \
    X("peak_wheel_power_W", s->p_wheel_peak_W)                                \
    X("peak_motor_mech_power_W", s->p_motor_mech_peak_W)                      \
    X("peak_battery_power_W", s->p_battery_peak_W)                            \
    X("min_battery_power_W", s->p_battery_min_W)                              \
    X("peak_current_A", s->current_peak_A)                                    \
    X("peak_motor_speed_rpm", s->omega_motor_peak_radps * 30.0 / 3.14159265358979) \
    X("mean_gearbox_ratio_moving", s->ratio_mean)                             \
    X("motor_efficiency_motoring", s->eff_motor_mean)                         \
    X("trace_band_kmh", o->band_speed_mps * 3.6)                              \
    X("trace_band_s", o->band_time_s)                                         \
    X("speed_deficit_max_kmh", s->speed_deficit_max_mps * 3.6)                \
    X("speed_deficit_mean_kmh", s->speed_deficit_mean_mps * 3.6)              \
    X("time_outside_band_s", s->time_outside_band_s)                          \
    X("distance_deficit_km", s->distance_deficit_m / 1000.0)                  \
    X("steps_torque_limited", (double)s->n_torque_limit)                      \
    X("steps_friction_brake", (double)s->n_friction)                          \
    X("steps_derated", (double)s->n_derated)                                  \
    X("derate_time_s", s->derate_time_s)                                      \
    X("steps_battery_limited", (double)s->n_batt_limit)                       \
    X("steps_speed_governed", (double)s->n_speed_limit)                       \
    X("steps_trace_missed", (double)s->n_trace_miss)                          \
    X("steps_regen_blocked", (double)s->n_regen_blocked)                      \
    X("regen_kWh", -s->e_motor_mech_neg_J / KWH)                              \
    X("friction_brake_kWh", s->loss_friction_J / KWH)                         \
    X("steps_regen_motor_limited", (double)s->n_regen_motor)                  \
    X("steps_regen_charge_limited", (double)s->n_regen_charge)                \
    X("steps_regen_decel_capped", (double)s->n_regen_decel)                   \
    X("steps_regen_faded", (double)s->n_regen_fade)                           \
    X("steps_map_outside", (double)s->n_map_outside)                          \
    X("steps_stalled", (double)s->n_stall)                                    \
    X("thermal_model", (double)v->thermal)                                    \
    X("ambient_mean_C", s->ambient_mean_C)                                    \
    X("battery_temp_start_C", s->battery_temp_start_C)                        \
    X("battery_temp_end_C", s->battery_temp_end_C)                            \
    X("battery_temp_min_C", s->battery_temp_min_C)                            \
    X("battery_temp_max_C", s->battery_temp_max_C)                            \
    X("climate_energy_kWh", s->e_climate_J / KWH)                             \
    X("charge_soc_Ah", s->charge_soc_Ah)                                      \
    X("steps_temp_outside_tables", (double)s->n_temp_outside)                 \
    X("steps_aux_limited", (double)s->n_aux_limit)                            \
    X("depleted", (double)s->depleted)                                        \
    X("depleted_time_s", s->depleted ? s->depleted_time_s : NAN)

#define NAME_OF(name, expr) name,

/* The names of one table of fields, its count and its two lookups:
 * PREFIX_key_count() and PREFIX_key(index) (NULL outside). */
#define FIELD_NAMES(PREFIX, NAMES, COUNT, LIST)                               \
    static const char *const NAMES[] = {LIST(NAME_OF)};                       \
    enum { COUNT = (int)(sizeof NAMES / sizeof *NAMES) };                     \
    int PREFIX##_key_count(void) { return COUNT; }                            \
    const char *PREFIX##_key(int index)                                       \
    {                                                                         \
        return index >= 0 && index < COUNT ? NAMES[index] : NULL;             \
    }

FIELD_NAMES(lev_summary, SUMMARY_NAMES, SUMMARY_COUNT, LEV_SUMMARY_FIELDS)

/* The body of a PREFIX_values function: values[0 .. COUNT) from LIST's
 * expressions, in order (the arguments checked by the caller). */
#define VALUE_OF(name, expr) values[i++] = (expr);
#define FILL_VALUES(LIST, COUNT)                                              \
    do {                                                                      \
        if (n < COUNT)                                                        \
            return LEV_E_RANGE;                                               \
        int i = 0;                                                            \
        LIST(VALUE_OF)                                                        \
        return LEV_OK;                                                        \
    } while (0)

int lev_summary_values(const lev_summary *s, const lev_vehicle *v,
                       const lev_cycle *c, const lev_run_options *o,
                       double *values, int n)
{
    if (!s || !v || !c || !o || !values)
        return LEV_E_INVALID;
    FILL_VALUES(LEV_SUMMARY_FIELDS, SUMMARY_COUNT);
}

/* ---- the step record ------------------------------------------------------ */

#define STEP_D(f) {#f, offsetof(lev_step, f), 0}
static const struct {
    const char *name;
    size_t offset;
    int is_unsigned;
} STEP_FIELDS[] = {
    STEP_D(time_s), STEP_D(distance_m), STEP_D(speed_target_mps),
    STEP_D(speed_mps), STEP_D(accel_mps2), STEP_D(grade_rad), STEP_D(f_roll_N),
    STEP_D(f_grade_N), STEP_D(f_aero_N), STEP_D(f_inertia_N), STEP_D(f_total_N),
    STEP_D(p_wheel_W), STEP_D(omega_wheel_radps), STEP_D(omega_fd_radps),
    STEP_D(omega_motor_radps), STEP_D(torque_wheel_Nm), STEP_D(torque_fd_Nm),
    STEP_D(ratio_gearbox), STEP_D(eff_gearbox), STEP_D(torque_req_Nm),
    STEP_D(torque_peak_Nm), STEP_D(torque_motor_Nm), STEP_D(torque_friction_Nm),
    STEP_D(f_friction_N), STEP_D(p_motor_mech_W), STEP_D(eff_motor),
    STEP_D(p_motor_elec_W), STEP_D(p_aux_W), STEP_D(p_battery_W),
    STEP_D(p_battery_max_W), STEP_D(ocv_V), STEP_D(r_ohm), STEP_D(current_A),
    STEP_D(voltage_V), STEP_D(soc), STEP_D(loss_driveline_W),
    STEP_D(loss_motor_W), STEP_D(loss_inverter_W), STEP_D(loss_battery_W),
    STEP_D(loss_friction_W), STEP_D(peak_timer_s), STEP_D(ambient_C),
    STEP_D(battery_temp_C), STEP_D(p_climate_W), STEP_D(heat_to_env_W),
    STEP_D(current_soc_A),
    {"flags", offsetof(lev_step, flags), 1},
};
#define STEP_COUNT ((int)(sizeof STEP_FIELDS / sizeof *STEP_FIELDS))

int lev_step_field_count(void)
{
    return STEP_COUNT;
}

int lev_step_field(int index, const char **name, size_t *offset,
                   int *is_unsigned)
{
    if (index < 0 || index >= STEP_COUNT)
        return LEV_E_INVALID;
    if (name)
        *name = STEP_FIELDS[index].name;
    if (offset)
        *offset = STEP_FIELDS[index].offset;
    if (is_unsigned)
        *is_unsigned = STEP_FIELDS[index].is_unsigned;
    return LEV_OK;
}

/* ---- a validated trip ---------------------------------------------------- */

#include "levsim/validate.h"

#define LEV_VALIDATION_FIELDS(X)                                              \
    X("samples", (double)v->n)                                                \
    X("duration_s", v->duration_s)                                            \
    X("distance_km", v->distance_m / 1000.0)                                  \
    X("soc0", v->soc0)                                                        \
    X("soc0_source", (double)v->soc0_source)                                  \
    X("soc_meas_first", v->soc_meas_first)                                    \
    X("soc_meas_last", v->soc_meas_last)                                      \
    X("soc_sim_last", v->soc_sim_last)                                        \
    X("soc_final_error_pts", 100.0 * v->soc_final_error)                      \
    X("dsoc_meas_pct", 100.0 * v->dsoc_meas)                                  \
    X("dsoc_sim_pct", 100.0 * v->dsoc_sim)                                    \
    X("dsoc_error_pct", v->dsoc_error_pct)                                    \
    X("soc_rms_error_pts", 100.0 * v->soc_rms_error)                          \
    X("soc_max_error_pts", 100.0 * v->soc_max_error)                          \
    X("soc_reg_intercept", v->soc_reg_intercept)                              \
    X("soc_reg_slope_per_h", 3600.0 * v->soc_reg_slope_per_s)                 \
    X("soc_reg_r2", v->soc_reg_r2)                                            \
    X("dsoc_reg_pct", 100.0 * v->dsoc_reg)                                    \
    X("soc_reg_rms_error_pts", 100.0 * v->soc_reg_rms_error)                  \
    X("e_meas_kWh", v->e_meas_J / 3.6e6)                                      \
    X("e_sim_kWh", v->e_sim_J / 3.6e6)                                        \
    X("energy_error_pct", v->energy_error_pct)                                \
    X("wh_per_km_meas", v->wh_per_km_meas)                                    \
    X("wh_per_km_sim", v->wh_per_km_sim)                                      \
    X("charge_meas_Ah", v->charge_meas_Ah)                                    \
    X("charge_sim_Ah", v->charge_sim_Ah)                                      \
    X("current_rms_error_A", v->current_rms_error_A)                          \
    X("current_mean_error_A", v->current_mean_error_A)                        \
    X("current_meas_rms_A", v->current_meas_rms_A)                            \
    X("time_outside_band_s", v->run.time_outside_band_s)                      \
    X("ambient_mean_C", v->run.ambient_mean_C)                                \
    X("battery_temp_end_C", thermal ? v->run.battery_temp_end_C : NAN)        \
    X("climate_kWh", v->run.e_climate_J / 3.6e6)                              \
    X("regen_kWh", -v->run.e_motor_mech_neg_J / 3.6e6)                        \
    X("friction_brake_kWh", v->run.loss_friction_J / 3.6e6)                   \
    X("steps_regen_motor_limited", (double)v->run.n_regen_motor)              \
    X("steps_regen_charge_limited", (double)v->run.n_regen_charge)            \
    X("steps_regen_decel_capped", (double)v->run.n_regen_decel)               \
    X("steps_regen_faded", (double)v->run.n_regen_fade)                       \
    X("e_meas_standstill_kWh", STATE_E(meas, LEV_STATE_STANDSTILL))           \
    X("e_sim_standstill_kWh", STATE_E(sim, LEV_STATE_STANDSTILL))             \
    X("e_meas_accelerating_kWh", STATE_E(meas, LEV_STATE_ACCELERATING))       \
    X("e_sim_accelerating_kWh", STATE_E(sim, LEV_STATE_ACCELERATING))         \
    X("e_meas_cruising_kWh", STATE_E(meas, LEV_STATE_CRUISING))               \
    X("e_sim_cruising_kWh", STATE_E(sim, LEV_STATE_CRUISING))                 \
    X("e_meas_braking_kWh", STATE_E(meas, LEV_STATE_BRAKING))                 \
    X("e_sim_braking_kWh", STATE_E(sim, LEV_STATE_BRAKING))

#define STATE_E(which, k) (v->has_power ? v->e_state_##which##_J[k] / 3.6e6 : NAN)

FIELD_NAMES(lev_validation, VALIDATION_NAMES, VALIDATION_COUNT,
            LEV_VALIDATION_FIELDS)

int lev_validation_values(const lev_validation *v, int thermal,
                          double *values, int n)
{
    if (!v || !values)
        return LEV_E_INVALID;
    FILL_VALUES(LEV_VALIDATION_FIELDS, VALIDATION_COUNT);
}

const char *lev_soc0_source_name(int source)
{
    static const char *const SRC[] = {"auto", "log", "voltage", "given"};
    return SRC[source & 3];
}

/* ---- the range test ------------------------------------------------------ */

#include "levsim/procedure.h"

#define LEV_RANGE_FIELDS(X)                                                   \
    X("range_km", r->range_km)                                                \
    X("cycles", r->cycles)                                                    \
    X("cycles_complete", (double)r->cycles_complete)                          \
    X("stop_time_s", r->stop_time_s)                                          \
    X("soc_end", r->soc_end)                                                  \
    X("charge_Ah", r->charge_Ah)                                              \
    X("battery_Wh", r->battery_Wh)                                            \
    X("battery_Wh_per_km", r->battery_Wh_per_km)                              \
    X("recharge_current_A", r->recharge_current_A)                            \
    X("recharge_time_h", r->recharge_time_h)                                  \
    X("recharge_battery_Wh", r->recharge_battery_Wh)                          \
    X("recharge_battery_loss_Wh", r->recharge_loss_Wh)                        \
    X("charger_eff", o->charger_eff)                                          \
    X("charger_loss_Wh", r->charger_loss_Wh)                                  \
    X("mains_Wh", r->mains_Wh)                                                \
    X("mains_Wh_per_km", r->mains_Wh_per_km)                                  \
    X("outside_band_first_cycle_s", r->outside_first_cycle_s)                 \
    X("band_kmh", o->band_speed_mps * 3.6)                                    \
    X("band_s", o->band_time_s)                                               \
    X("excursion_max_s", o->excursion_max_s)                                  \
    X("strict", (double)o->strict)                                            \
    X("cycle_distance_km", g->cycle_distance_m / 1000.0)                      \
    X("distance_driven_km", g->distance_m / 1000.0)                           \
    X("energy_request_no_regen_kJ", g->energy_no_regen_J / 1000.0)            \
    X("energy_request_full_regen_kJ", g->energy_full_regen_J / 1000.0)        \
    X("peak_power_request_kW", g->peak_power_W / 1000.0)                      \
    X("soc_a", g->soc_start[0])                                               \
    X("soc_a_charge_Ah", g->charge_Ah[0])                                     \
    X("soc_a_delta_soc", g->delta_soc[0])                                     \
    X("soc_a_range_km", g->range_km[0])                                       \
    X("soc_b", g->soc_start[1])                                               \
    X("soc_b_charge_Ah", g->charge_Ah[1])                                     \
    X("soc_b_delta_soc", g->delta_soc[1])                                     \
    X("soc_b_range_km", g->range_km[1])                                       \
    X("mean_range_km", g->range_mean_km)

FIELD_NAMES(lev_range, RANGE_NAMES, RANGE_COUNT, LEV_RANGE_FIELDS)

int lev_range_values(const lev_range_result *r, const lev_energy_figures *g,
                     const lev_range_options *o, double *values, int n)
{
    if (!r || !g || !o || !values)
        return LEV_E_INVALID;
    FILL_VALUES(LEV_RANGE_FIELDS, RANGE_COUNT);
}

#define LEV_RANGE_ROW_FIELDS(X)                                               \
    X("repetition", (double)w->index)                                         \
    X("complete", (double)w->complete)                                        \
    X("soc_start", w->soc_start)                                              \
    X("soc_end", w->soc_end)                                                  \
    X("distance_km", w->distance_m / 1000.0)                                  \
    X("charge_Ah", w->charge_Ah)                                              \
    X("battery_Wh", w->battery_Wh)                                            \
    X("internal_Wh", w->internal_Wh)                                          \
    X("battery_Wh_per_km", w->Wh_per_km)                                      \
    X("internal_Wh_per_km", w->internal_Wh_per_km)                            \
    X("Ah_per_km", w->Ah_per_km)                                              \
    X("outside_band_s", w->outside_band_s)

FIELD_NAMES(lev_range_row, ROW_NAMES, ROW_COUNT, LEV_RANGE_ROW_FIELDS)

int lev_range_row_values(const lev_range_cycle *w, double *values, int n)
{
    if (!w || !values)
        return LEV_E_INVALID;
    FILL_VALUES(LEV_RANGE_ROW_FIELDS, ROW_COUNT);
}
