/* The energy figures (table 5.2) and the range test (section 5.2). */
#include "check.h"
#include "levsim/procedure.h"

#include <stdlib.h>

static lev_model model;
static lev_range_cycle rows[4000];

static void energy_figures(void)
{
    lev_vehicle v;
    lev_vehicle_default(&v);
    CHECK_INT(lev_model_init(&model, &v, NULL), LEV_OK);
    lev_cycle c = {0};
    CHECK_INT(lev_cycle_builtin("ECE15x4_UDC", 1.0, &c, NULL), LEV_OK);
    lev_energy_figures g;
    CHECK_INT(lev_energy_figures_compute(&model, &c, 1.0, 0.1, &g, NULL), LEV_OK);
    /* the same as two plain runs */
    lev_summary s1, s2;
    lev_run_options o;
    lev_run_options_default(&o);
    CHECK_INT(lev_run(&model, &c, &o, NULL, &s1, NULL), LEV_OK);
    o.soc0 = 0.1;
    CHECK_INT(lev_run(&model, &c, &o, NULL, &s2, NULL), LEV_OK);
    CHECK_NEAR(g.energy_no_regen_J, s1.e_wheel_pos_J, 0.0);
    CHECK_NEAR(g.energy_full_regen_J, s1.e_wheel_pos_J + s1.e_wheel_neg_J, 1e-9);
    CHECK(g.energy_full_regen_J < g.energy_no_regen_J);
    CHECK_NEAR(g.peak_power_W, s1.p_motor_mech_peak_W, 0.0);
    CHECK_NEAR(g.charge_Ah[1], s2.charge_Ah, 0.0);
    CHECK_NEAR(g.range_km[0], s1.distance_m / 1000.0 / s1.delta_soc, 1e-9);
    CHECK_NEAR(g.range_mean_km, 0.5 * (g.range_km[0] + g.range_km[1]), 1e-12);
    /* near empty the same cycle takes more charge (lower OCV, higher R) */
    CHECK(g.charge_Ah[1] > g.charge_Ah[0] * 1.1);
    CHECK(g.delta_soc[1] > g.delta_soc[0]);
    CHECK_INT(g.depleted[0] + g.depleted[1], 0);
    lev_cycle_free(&c);
    /* a cycle longer than what SOC 0.1 holds: that run covers what it drove */
    CHECK_INT(lev_cycle_builtin("TWIZY_RSK_SYNTH", 1.0, &c, NULL), LEV_OK);
    CHECK_INT(lev_energy_figures_compute(&model, &c, 1.0, 0.1, &g, NULL), LEV_OK);
    CHECK_INT(g.depleted[0], 0);
    CHECK_INT(g.depleted[1], 1);
    CHECK(g.distance_run_m[1] < g.distance_run_m[0]);
    CHECK_NEAR(g.delta_soc[1], 0.1, 1e-3); /* it used the 0.1 it had */
    lev_cycle_free(&c);
}

static double sum_rows_km(const lev_range_result *r)
{
    double d = 0.0;
    for (size_t k = 0; k < r->rows; k++)
        d += rows[k].distance_m / 1000.0;
    return d;
}

static void range_to_the_floor(void)
{
    lev_vehicle v;
    lev_vehicle_default(&v);
    CHECK_INT(lev_model_init(&model, &v, NULL), LEV_OK);
    lev_cycle c = {0};
    CHECK_INT(lev_cycle_builtin("WMTC_PART1_REDUCED", 1.0, &c, NULL), LEV_OK);
    lev_range_result r;
    CHECK_INT(lev_range_test(&model, &c, NULL, rows, 4000, NULL, NULL, &r, NULL), LEV_OK);
    /* the quadricycle's battery can always give the power: the test runs to
     * the SOC floor; the 6 s its motor misses on a full battery repeat and
     * do not stop it */
    CHECK_INT(r.stop_reason, LEV_STOP_FLOOR);
    /* it ends on the floor, not a step below it: the last step counts the
     * share of it the SOC above the floor pays for (its distance too,
     * less than one step's) */
    CHECK(r.soc_end == v.soc_min);
    CHECK(rows[r.rows - 1].soc_end == v.soc_min && !rows[r.rows - 1].complete);
    {
        lev_range_cycle last = rows[r.rows - 1];
        double per_s = last.distance_m > 0.0 ? last.distance_m : 0.0;
        CHECK(per_s > 0.0);
        /* the stop time lies inside the last step, not on its end */
        double frac = r.stop_time_s - floor(r.stop_time_s);
        CHECK_(frac > 0.0 && frac < 1.0, "stop at %.6f s", r.stop_time_s);
    }
    CHECK_NEAR(r.outside_first_cycle_s, 6.0, 0.0);
    CHECK_NEAR(r.range_km, sum_rows_km(&r), 1e-9);
    /* the thesis's order of magnitude: about 100 km */
    CHECK(r.range_km > 80.0 && r.range_km < 120.0);
    CHECK_NEAR(r.charge_Ah, 140.0, 0.5); /* the whole capacity */
    CHECK_INT(r.rows, (size_t)r.cycles_complete + 1);
    /* consumption rises as the SOC falls: charge per km every repetition */
    for (int k = 1; k < r.cycles_complete; k++)
        CHECK_(rows[k].Ah_per_km > rows[k - 1].Ah_per_km, "rep %d", k + 1);
    CHECK(rows[r.cycles_complete - 1].internal_Wh_per_km > rows[0].internal_Wh_per_km);
    /* recharge: constant current C/10 for the whole capacity */
    CHECK_NEAR(r.recharge_current_A, 14.0, 0.0);
    CHECK_NEAR(r.recharge_time_h, 140.0 * (1.0 - r.soc_end) / 14.0, 1e-9);
    CHECK(r.recharge_battery_Wh > r.battery_Wh); /* charging loses in R too */
    CHECK_NEAR(r.mains_Wh, r.recharge_battery_Wh / 0.90, 1e-9);
    CHECK_NEAR(r.mains_Wh_per_km, r.mains_Wh / r.range_km, 1e-9);
    /* --strict: the 6 s the motor misses end the test in the first cycle */
    lev_range_options o;
    lev_range_options_default(&o);
    o.strict = 1;
    CHECK_INT(lev_range_test(&model, &c, &o, rows, 4000, NULL, NULL, &r, NULL), LEV_OK);
    CHECK_INT(r.stop_reason, LEV_STOP_TRACE);
    CHECK_INT(r.cycles_complete, 0);
    CHECK(r.stop_time_s > 180.0 && r.stop_time_s < 200.0);
    lev_cycle_free(&c);
}

static void recharge_hand_calculation(void)
{
    /* flat OCV 70 V and R 0.05 ohm: charging Q coulombs at I takes
     * (OCV + I R) Q into the terminals and I R Q lost */
    lev_vehicle v;
    lev_vehicle_default(&v);
    v.capacity_Ah = 2.0;
    for (int i = 0; i < v.battery_ocv.n; i++)
        v.battery_ocv.y[i] = 70.0;
    for (int i = 0; i < v.battery_r.n; i++)
        v.battery_r.y[i] = 0.05;
    CHECK_INT(lev_model_init(&model, &v, NULL), LEV_OK);
    lev_cycle c = {0};
    CHECK_INT(lev_cycle_builtin("ECE15", 1.0, &c, NULL), LEV_OK);
    lev_range_options o;
    lev_range_options_default(&o);
    o.charge_current_A = 10.0;
    o.charger_eff = 0.8;
    lev_range_result r;
    CHECK_INT(lev_range_test(&model, &c, &o, rows, 4000, NULL, NULL, &r, NULL), LEV_OK);
    CHECK_INT(r.stop_reason, LEV_STOP_FLOOR);
    double q_As = 3600.0 * 2.0 * (1.0 - r.soc_end);
    CHECK_REL(r.recharge_battery_Wh, (70.0 + 10.0 * 0.05) * q_As / 3600.0, 1e-9);
    CHECK_REL(r.recharge_loss_Wh, 10.0 * 0.05 * q_As / 3600.0, 1e-9);
    CHECK_REL(r.mains_Wh, r.recharge_battery_Wh / 0.8, 1e-12);
    CHECK_REL(r.charger_loss_Wh, r.mains_Wh * 0.2, 1e-9);
    lev_cycle_free(&c);
}

static void battery_power_stop(void)
{
    /* a battery whose resistance soars when empty: OCV^2/4R falls below
     * what the cycle needs before the floor, and the vehicle leaves the
     * band: the test stops for the battery's power */
    lev_vehicle v;
    lev_vehicle_default(&v);
    v.capacity_Ah = 5.0;
    v.battery_r.y[0] = 3.0;  /* SOC 0: 60^2/12 = 300 W */
    v.battery_r.y[1] = 1.0;  /* SOC 0.1 */
    v.battery_r.y[2] = 0.3;  /* SOC 0.2 */
    CHECK_INT(lev_model_init(&model, &v, NULL), LEV_OK);
    lev_cycle c = {0};
    CHECK_INT(lev_cycle_builtin("ECE15", 1.0, &c, NULL), LEV_OK);
    lev_range_result r;
    CHECK_INT(lev_range_test(&model, &c, NULL, rows, 4000, NULL, NULL, &r, NULL), LEV_OK);
    CHECK_INT(r.stop_reason, LEV_STOP_POWER);
    CHECK(r.soc_end > 0.0);
    CHECK(r.cycles_complete >= 1);
    lev_cycle_free(&c);
}

static int steps_seen;
static void count_steps(void *user, int rep, const lev_step *s)
{
    (void)user;
    (void)rep;
    CHECK(isfinite(s->soc));
    steps_seen++;
}

static void callback_and_limits(void)
{
    lev_vehicle v;
    lev_vehicle_default(&v);
    CHECK_INT(lev_model_init(&model, &v, NULL), LEV_OK);
    lev_cycle c = {0};
    CHECK_INT(lev_cycle_builtin("ECE15", 1.0, &c, NULL), LEV_OK);
    lev_range_options o;
    lev_range_options_default(&o);
    o.max_cycles = 3;
    lev_range_result r;
    steps_seen = 0;
    CHECK_INT(lev_range_test(&model, &c, &o, rows, 2, count_steps, NULL, &r, NULL), LEV_OK);
    CHECK_INT(r.stop_reason, LEV_STOP_MAX_CYCLES);
    CHECK_INT(r.cycles_complete, 3);
    CHECK_INT(r.rows, 2); /* the caller's table holds 2 */
    /* 196 samples, then 195 per repetition: one shared end/start point */
    CHECK_INT(steps_seen, 196 + 195 + 195);
    CHECK_INT(r.steps, 196 + 195 + 195);
    CHECK_NEAR(r.range_km, 3.0 * lev_cycle_distance_m(&c) / 1000.0, 1e-9);
    /* bad options */
    lev_error err;
    o.max_cycles = 0;
    CHECK_INT(lev_range_test(&model, &c, &o, rows, 2, NULL, NULL, &r, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "max_cycles");
    lev_range_options_default(&o);
    o.charger_eff = 1.5;
    CHECK_INT(lev_range_test(&model, &c, &o, rows, 2, NULL, NULL, &r, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "charger_eff");
    lev_range_options_default(&o);
    o.soc0 = 0.0;
    CHECK_INT(lev_range_test(&model, &c, &o, rows, 2, NULL, NULL, &r, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "soc0");
    lev_cycle_free(&c);
}

static void cycle_it_cannot_start(void)
{
    /* 75 % all the way: the quadricycle cannot move; one repetition, not
     * thousands until the auxiliaries empty the battery */
    lev_vehicle v;
    lev_vehicle_default(&v);
    CHECK_INT(lev_model_init(&model, &v, NULL), LEV_OK);
    double sp[31], gr[31];
    for (int i = 0; i <= 30; i++) {
        sp[i] = i < 10 ? 2.0 * i / 3.6 : i < 20 ? 20.0 / 3.6 : (30 - i) * 2.0 / 3.6;
        gr[i] = atan(0.75);
    }
    lev_cycle c = {.name = "wall", .dt_s = 1.0, .n = 31, .speed_mps = sp, .grade_rad = gr};
    lev_range_result r;
    CHECK_INT(lev_range_test(&model, &c, NULL, rows, 10, NULL, NULL, &r, NULL), LEV_OK);
    CHECK_INT(r.stop_reason, LEV_STOP_NO_MOTION);
    CHECK_INT(r.cycles_complete, 1);
    CHECK(r.range_km < 0.01 * lev_cycle_distance_m(&c) / 1000.0);
    CHECK(strcmp(lev_range_stop_name(r.stop_reason), "cannot_start") == 0);
}

int main(void)
{
    energy_figures();
    range_to_the_floor();
    recharge_hand_calculation();
    battery_power_stop();
    callback_and_limits();
    cycle_it_cannot_start();
    return CHECK_DONE();
}
