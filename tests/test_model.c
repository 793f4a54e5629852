/* The per-step model against hand calculations and invariants. */
#include "check.h"
#include "levsim/levsim.h"

#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NMAX 4000
static lev_vehicle veh;
static lev_model model;
static lev_step steps[NMAX];
static double speed[NMAX], grade[NMAX];

/* Runs the current `veh` on speed[0..n) (grade[] when use_grade). */
static int run(size_t n, int use_grade, double soc0, lev_summary *sum,
               lev_error *err)
{
    lev_cycle c = {.name = "test", .dt_s = 1.0, .n = n, .speed_mps = speed,
                   .grade_rad = use_grade ? grade : NULL};
    lev_run_options o;
    lev_run_options_default(&o);
    o.soc0 = soc0;
    if (lev_model_init(&model, &veh, err))
        return -1;
    return lev_run(&model, &c, &o, steps, sum, err);
}

/* Gearbox efficiency of the default vehicle: 0.98 at 2 to 0.97 at 4.5. */
static double eta_g_default(double ratio) { return 0.98 - 0.01 * (ratio - 2.0) / 2.5; }

/* Checks one traction step against the chain written out by hand. */
static void check_traction_step(const lev_step *s, double v, double a,
                                double alpha, double soc_before, double dt)
{
    const double m = 898.0, g = 9.81, kr = 0.006, rho = 1.25, af = 2.14,
                 cx = 0.65, r = 0.257, tfd = 3.6, efd = 0.97, inv = 0.95;
    double f_roll = m * g * kr * cos(alpha);
    double f_grade = m * g * sin(alpha);
    double f_aero = 0.5 * rho * af * cx * v * v;
    double f_in = m * 1.05 * a;
    double f = f_roll + f_grade + f_aero + f_in;
    CHECK_NEAR(s->f_roll_N, f_roll, 1e-9);
    CHECK_NEAR(s->f_grade_N, f_grade, 1e-9);
    CHECK_NEAR(s->f_aero_N, f_aero, 1e-9);
    CHECK_NEAR(s->f_inertia_N, f_in, 1e-9);
    CHECK_NEAR(s->p_wheel_W, f * v, 1e-6);
    /* speeds through the driveline */
    CHECK_NEAR(s->omega_wheel_radps, v / r, 1e-9);
    CHECK_NEAR(s->omega_fd_radps, v / r * tfd, 1e-9);
    double tg = s->ratio_gearbox;
    /* an admissible ratio: 2 + k * (2.5 / 12) */
    double k = (tg - 2.0) / (2.5 / 12.0);
    CHECK_NEAR(k, floor(k + 0.5), 1e-9);
    CHECK_NEAR(s->eff_gearbox, eta_g_default(tg), 1e-12);
    CHECK_NEAR(s->omega_motor_radps, v / r * tfd * tg, 1e-9);
    /* torques divided by ratio and efficiency stage by stage */
    double t_req = f * r / (tfd * efd) / (tg * eta_g_default(tg));
    CHECK_NEAR(s->torque_req_Nm, t_req, 1e-9);
    CHECK_NEAR(s->torque_motor_Nm, t_req, 1e-9);
    double p_mech = t_req * v / r * tfd * tg;
    CHECK_NEAR(s->p_motor_mech_W, p_mech, 1e-6);
    /* efficiency as read from the map, divided when motoring */
    double eta_m = lev_table2_eval(&veh.motor_eff, t_req, v / r * tfd * tg, NULL);
    CHECK_NEAR(s->eff_motor, eta_m, 1e-12);
    CHECK_NEAR(s->p_motor_elec_W, p_mech / eta_m, 1e-6);
    double p_batt = (p_mech / eta_m + 200.0) / inv;
    CHECK_NEAR(s->p_battery_W, p_batt, 1e-6);
    /* battery: OCV*I = P + R I^2 with the tables at the SOC before */
    double ocv = lev_table1_eval(&veh.battery_ocv, soc_before, NULL);
    double res = lev_table1_eval(&veh.battery_r, soc_before, NULL);
    double i = (ocv - sqrt(ocv * ocv - 4.0 * res * p_batt)) / (2.0 * res);
    CHECK_NEAR(s->current_A, i, 1e-9);
    CHECK_NEAR(ocv * s->current_A - res * s->current_A * s->current_A, p_batt, 1e-6);
    CHECK_NEAR(s->soc, soc_before - i * dt / (3600.0 * 140.0), 1e-15);
}

static void constant_speed_flat(void)
{
    lev_vehicle_default(&veh);
    size_t n = 20;
    for (size_t i = 0; i < n; i++)
        speed[i] = 10.0;
    lev_summary s;
    CHECK_INT(run(n, 0, 1.0, &s, NULL), LEV_OK);
    /* the first step is the initial point: no time passes, SOC unchanged */
    check_traction_step(&steps[0], 10.0, 0.0, 0.0, 1.0, 0.0);
    check_traction_step(&steps[7], 10.0, 0.0, 0.0, steps[6].soc, 1.0);
    /* hand value of the road load: 52.857 + 86.944 N */
    CHECK_NEAR(steps[5].f_total_N, 898.0 * 9.81 * 0.006 + 0.5 * 1.25 * 2.14 * 0.65 * 100.0,
               1e-9);
    CHECK_NEAR(steps[5].f_total_N, 139.80, 0.01);
    CHECK_NEAR(s.distance_m, 190.0, 1e-9); /* 19 intervals of 1 s */
    CHECK_NEAR(s.duration_s, 19.0, 0.0);
    /* SOC falls monotonically under traction */
    for (size_t i = 1; i < n; i++)
        CHECK(steps[i].soc < steps[i - 1].soc);
}

static void constant_speed_grade(void)
{
    lev_vehicle_default(&veh);
    size_t n = 10;
    double alpha = atan(0.05); /* 5 % */
    for (size_t i = 0; i < n; i++) {
        speed[i] = 8.0;
        grade[i] = alpha;
    }
    lev_summary s;
    CHECK_INT(run(n, 1, 0.8, &s, NULL), LEV_OK);
    check_traction_step(&steps[3], 8.0, 0.0, alpha, steps[2].soc, 1.0);
    CHECK_NEAR(steps[3].f_grade_N, 898.0 * 9.81 * 0.05 / sqrt(1.0025), 1e-9);
    /* the vehicle's constant grade is used when the cycle has none */
    veh.grade_rad = alpha;
    CHECK_INT(run(n, 0, 0.8, &s, NULL), LEV_OK);
    CHECK_NEAR(steps[3].f_grade_N, 898.0 * 9.81 * 0.05 / sqrt(1.0025), 1e-9);
}

static void constant_acceleration(void)
{
    lev_vehicle_default(&veh);
    size_t n = 12;
    for (size_t i = 0; i < n; i++)
        speed[i] = 0.5 * (double)i; /* 0.5 m/s2 */
    lev_summary s;
    CHECK_INT(run(n, 0, 1.0, &s, NULL), LEV_OK);
    /* zero acceleration at the first step, the derivative after it */
    CHECK_NEAR(steps[0].accel_mps2, 0.0, 0.0);
    CHECK_NEAR(steps[0].f_inertia_N, 0.0, 0.0);
    for (size_t i = 1; i < n; i++) {
        CHECK_NEAR(steps[i].accel_mps2, 0.5, 1e-12);
        CHECK_NEAR(steps[i].f_inertia_N, 898.0 * 1.05 * 0.5, 1e-9);
        check_traction_step(&steps[i], speed[i], 0.5, 0.0, steps[i - 1].soc, 1.0);
    }
    /* a cycle starting at speed: still no inertia at the first step */
    for (size_t i = 0; i < n; i++)
        speed[i] = 5.0 + 0.5 * (double)i;
    CHECK_INT(run(n, 0, 1.0, &s, NULL), LEV_OK);
    CHECK_NEAR(steps[0].f_inertia_N, 0.0, 0.0);
    CHECK_NEAR(steps[1].f_inertia_N, 898.0 * 1.05 * 0.5, 1e-9);
}

static void inertia_from_components(void)
{
    lev_vehicle_default(&veh);
    veh.wheel_inertia_kgm2 = 2.0;
    veh.motor_inertia_kgm2 = 0.01;
    size_t n = 6;
    for (size_t i = 0; i < n; i++)
        speed[i] = 1.0 * (double)i;
    lev_summary s;
    CHECK_INT(run(n, 0, 1.0, &s, NULL), LEV_OK);
    /* M_at = m + (I_w + I_m (tau_fd tau_g)^2) / r^2 */
    double tg = steps[3].ratio_gearbox, r = 0.257;
    double mat = 898.0 + (2.0 + 0.01 * pow(3.6 * tg, 2)) / (r * r);
    CHECK_NEAR(steps[3].f_inertia_N, mat * 1.0, 1e-9);
}

static void braking_split(void)
{
    lev_vehicle_default(&veh);
    /* hold 40 km/h, then brake at 1 m/s2 (well within the motor's torque) */
    size_t n = 20;
    for (size_t i = 0; i < n; i++)
        speed[i] = i < 10 ? 11.0 : 11.0 - 0.3 * (double)(i - 9);
    lev_summary s;
    CHECK_INT(run(n, 0, 0.9, &s, NULL), LEV_OK);
    const lev_step *b = &steps[12];
    CHECK(b->f_total_N < 0.0);
    double tau = 3.6 * b->ratio_gearbox, eta = 0.97 * b->eff_gearbox;
    /* only the driving axle's 54 % goes through the driveline, and the
     * efficiencies multiply on the way back */
    double t_req = 0.54 * b->f_total_N * 0.257 * eta / tau;
    CHECK_NEAR(b->torque_req_Nm, t_req, 1e-9);
    CHECK(fabs(t_req) < fabs(b->torque_peak_Nm));
    CHECK_NEAR(b->torque_motor_Nm, t_req, 1e-9);
    /* the driven axle brakes by friction */
    CHECK_NEAR(b->f_friction_N, 0.46 * b->f_total_N, 1e-9);
    /* generating: electrical = mechanical * efficiency, battery charged */
    CHECK_NEAR(b->p_motor_elec_W, b->p_motor_mech_W * b->eff_motor, 1e-9);
    CHECK(b->current_A < 0.0);
    CHECK(steps[12].soc > steps[11].soc);

    /* hard braking: the motor's peak torque caps regeneration, the friction
     * brake on the driving axle takes Delta T */
    for (size_t i = 0; i < n; i++)
        speed[i] = i < 10 ? 13.8 : fmax(0.0, 13.8 - 3.0 * (double)(i - 9));
    CHECK_INT(run(n, 0, 0.9, &s, NULL), LEV_OK);
    b = &steps[10];
    CHECK(b->flags & LEV_F_FRICTION);
    CHECK_NEAR(b->torque_motor_Nm, b->torque_peak_Nm, 1e-9);
    CHECK_NEAR(b->torque_friction_Nm, b->torque_req_Nm - b->torque_motor_Nm, 1e-9);
    CHECK(b->torque_friction_Nm < 0.0);
    CHECK(b->speed_mps == speed[10]); /* braking never misses the trace */
}

static void regen_blocked_when_full(void)
{
    lev_vehicle_default(&veh);
    size_t n = 3;
    speed[0] = 10.0;
    speed[1] = 9.0;
    speed[2] = 8.0;
    lev_summary s;
    /* braking at SOC 1: the battery cannot take the charge */
    CHECK_INT(run(n, 0, 1.0, &s, NULL), LEV_OK);
    CHECK(steps[1].flags & LEV_F_REGEN_BLOCKED);
    CHECK_NEAR(steps[1].torque_motor_Nm, 0.0, 0.0);
    CHECK_NEAR(steps[1].f_friction_N, steps[1].f_total_N, 1e-9);
    CHECK(steps[1].soc <= 1.0);
    /* below full it regenerates */
    CHECK_INT(run(n, 0, 0.99, &s, NULL), LEV_OK);
    CHECK(!(steps[1].flags & LEV_F_REGEN_BLOCKED));
    CHECK(steps[1].torque_motor_Nm < 0.0);
    CHECK(steps[1].soc > 0.99);
    CHECK_INT(s.n_regen_blocked, 0);
}

static void zero_speed_costs_only_aux(void)
{
    lev_vehicle_default(&veh);
    size_t n = 100;
    for (size_t i = 0; i < n; i++)
        speed[i] = 0.0;
    lev_summary s;
    CHECK_INT(run(n, 0, 1.0, &s, NULL), LEV_OK);
    for (size_t i = 0; i < n; i++) {
        CHECK_NEAR(steps[i].p_motor_mech_W, 0.0, 0.0);
        CHECK_NEAR(steps[i].p_battery_W, 200.0 / 0.95, 1e-9);
    }
    CHECK_NEAR(s.e_wheel_pos_J, 0.0, 0.0);
    CHECK_NEAR(s.e_wheel_neg_J, 0.0, 0.0);
    CHECK_NEAR(s.loss_motor_J + s.loss_driveline_J + s.loss_friction_J, 0.0, 0.0);
    CHECK_NEAR(s.e_battery_J, 99.0 * 200.0 / 0.95, 1e-6); /* 99 s */
    CHECK_NEAR(s.battery_Wh_per_km, 0.0, 0.0); /* no distance: reported 0 */
}

static void battery_power_limit(void)
{
    /* a pack whose OCV^2/4R (72^2 / 4 / 2 = 648 W) is far below the demand */
    lev_vehicle_default(&veh);
    for (int i = 0; i < veh.battery_r.n; i++)
        veh.battery_r.y[i] = 2.0;
    size_t n = 30;
    for (size_t i = 0; i < n; i++)
        speed[i] = 0.8 * (double)i;
    lev_summary s;
    int rc = run(n, 0, 1.0, &s, NULL);
    CHECK_INT(rc, LEV_OK);
    CHECK(s.n_batt_limit > 0);
    CHECK(s.n_trace_miss > 0);
    for (size_t i = 0; i < n; i++) {
        CHECK(isfinite(steps[i].current_A));
        CHECK(steps[i].p_battery_W <= steps[i].p_battery_max_W * (1.0 + 1e-9));
        /* the current never passes OCV / 2R, the maximum-power current */
        CHECK(steps[i].current_A <= steps[i].ocv_V / (2.0 * steps[i].r_ohm) + 1e-9);
    }
    /* at the achieved speed the chain is exactly at or below the limit */
    CHECK_NEAR(steps[n - 1].p_battery_W, steps[n - 1].p_battery_max_W,
               1e-3 * steps[n - 1].p_battery_max_W);
    /* the audit still closes */
    CHECK(fabs(s.audit_residual_pct) < 1e-6);
}

static void derate_after_ten_seconds(void)
{
    /* 25 % grade at 20 km/h needs 12.2 kW, more than the 12 kW peak: the
     * motor works at its limit and is derated to 6.3 kW after 10 s */
    lev_vehicle_default(&veh);
    size_t n = 30;
    for (size_t i = 0; i < n; i++) {
        speed[i] = 20.0 / 3.6;
        grade[i] = atan(0.25);
    }
    lev_summary s;
    CHECK_INT(run(n, 1, 1.0, &s, NULL), LEV_OK);
    /* step 0 is the initial point; steps 1..10 are the 10 s at peak */
    for (size_t i = 0; i <= 10; i++) {
        CHECK(!(steps[i].flags & LEV_F_DERATED));
        CHECK(steps[i].flags & LEV_F_TORQUE_LIMIT);
        CHECK_NEAR(fabs(steps[i].torque_motor_Nm), fabs(steps[i].torque_peak_Nm),
                   1e-6 * fabs(steps[i].torque_peak_Nm));
        CHECK(steps[i].p_motor_mech_W <= 12000.0 * (1.0 + 1e-9));
    }
    /* at this low speed the CVT is at 4.5 and the limit is the 37 N m of
     * the constant-torque range; derated it is 37 * 6.3 / 12 N m */
    CHECK_NEAR(steps[2].torque_motor_Nm, 37.0, 1e-6);
    for (size_t i = 11; i < n; i++) {
        CHECK(steps[i].flags & LEV_F_DERATED);
        CHECK(steps[i].p_motor_mech_W <= 6300.0 * (1.0 + 1e-6));
        CHECK_NEAR(steps[i].torque_motor_Nm, 37.0 * 6.3 / 12.0, 1e-4);
    }
    CHECK_NEAR(s.derate_time_s, 19.0, 0.0);
    /* recovery: after the grade ends, time below the limit empties the
     * budget at 1 s per s and lifts the derate */
    for (size_t i = 0; i < n; i++)
        grade[i] = i < 15 ? atan(0.25) : 0.0;
    CHECK_INT(run(n, 1, 1.0, &s, NULL), LEV_OK);
    CHECK(steps[14].flags & LEV_F_DERATED);
    CHECK(!(steps[n - 1].flags & LEV_F_DERATED));
    CHECK_NEAR(steps[n - 1].peak_timer_s, 0.0, 0.0);
}

static void governed_top_speed(void)
{
    lev_vehicle_default(&veh);
    size_t n = 120;
    for (size_t i = 0; i < n; i++)
        speed[i] = fmin(0.7 * (double)i, 80.0 / 3.6);
    lev_summary s;
    CHECK_INT(run(n, 0, 1.0, &s, NULL), LEV_OK);
    double vmax = 0.0;
    for (size_t i = 0; i < n; i++)
        vmax = fmax(vmax, steps[i].speed_mps);
    CHECK(vmax <= 50.0 / 3.6 * (1.0 + 1e-9));
    CHECK(vmax >= 50.0 / 3.6 * 0.999);
    CHECK(s.n_speed_limit > 0);
    CHECK_NEAR(s.speed_deficit_max_mps, 30.0 / 3.6, 0.01);
    /* with no governor the same motor goes faster */
    veh.max_speed_mps = 0.0;
    CHECK_INT(run(n, 0, 1.0, &s, NULL), LEV_OK);
    vmax = 0.0;
    for (size_t i = 0; i < n; i++)
        vmax = fmax(vmax, steps[i].speed_mps);
    CHECK(vmax > 60.0 / 3.6);
}

static void depletion(void)
{
    lev_vehicle_default(&veh);
    veh.capacity_Ah = 0.05;
    size_t n = 600;
    for (size_t i = 0; i < n; i++)
        speed[i] = 10.0;
    lev_summary s;
    lev_error err;
    int rc = run(n, 0, 1.0, &s, &err);
    CHECK_INT(rc, LEV_E_DEPLETED);
    CHECK(s.depleted);
    CHECK(s.steps < n);
    CHECK(s.soc_final <= 0.0);
    /* past the floor by at most the last step's charge */
    const lev_step *last = &steps[s.steps - 1];
    CHECK(s.soc_final >= -last->current_A * 1.0 / (3600.0 * 0.05) - 1e-12);
    CHECK_CONTAINS(err.message, "SOC floor");
    CHECK_CONTAINS(err.message, "t = ");
}

static void bad_inputs(void)
{
    lev_error err;
    lev_vehicle_default(&veh);
    veh.mass_kg = -5.0;
    CHECK_INT(lev_model_init(&model, &veh, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "vehicle.mass_kg");
    lev_vehicle_default(&veh);
    veh.inverter_eff = 1.2;
    CHECK_INT(lev_model_init(&model, &veh, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "inverter.eff");
    lev_vehicle_default(&veh);
    veh.motor_eff.z[17] = 1.5;
    CHECK_INT(lev_model_init(&model, &veh, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "motor.eff");
    lev_vehicle_default(&veh);
    veh.cvt_map.x[3] = veh.cvt_map.x[2];
    CHECK_INT(lev_model_init(&model, &veh, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "gearbox.map_ratio");
    CHECK_CONTAINS(err.message, "strictly increasing");
    lev_vehicle_default(&veh);
    veh.motor_rated_power_W = 20000.0;
    CHECK_INT(lev_model_init(&model, &veh, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "motor.rated_power_W");
    lev_vehicle_default(&veh);
    veh.driving_axle_share = 0.0;
    CHECK_INT(lev_model_init(&model, &veh, &err), LEV_E_INVALID);
    veh.driving_axle_share = NAN;
    CHECK_INT(lev_model_init(&model, &veh, &err), LEV_E_INVALID);

    /* non-finite or negative step input */
    lev_vehicle_default(&veh);
    lev_model_init(&model, &veh, NULL);
    lev_state st;
    lev_state_init(&model, &st, 1.0);
    lev_step out;
    CHECK_INT(lev_step_advance(&model, &st, NAN, 0.0, 1.0, &out), LEV_E_INVALID);
    CHECK_INT(lev_step_advance(&model, &st, -1.0, 0.0, 1.0, &out), LEV_E_INVALID);
    CHECK_INT(lev_step_advance(&model, &st, 1.0, INFINITY, 1.0, &out), LEV_E_INVALID);
    CHECK_INT(lev_step_advance(&model, &st, 1.0, 0.0, 0.0, &out), LEV_E_INVALID);
    CHECK_NEAR(st.soc, 1.0, 0.0); /* rejected steps change nothing */

    /* a run with a bad SOC or an empty cycle */
    lev_summary s;
    CHECK_INT(run(10, 0, 1.5, &s, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "soc0");
    CHECK_INT(run(0, 0, 1.0, &s, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "no samples");
    speed[3] = NAN;
    CHECK_INT(run(10, 0, 1.0, &s, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "sample 4");
}

static void stall_on_a_wall(void)
{
    /* 80 % grade (38.7 deg): beyond the motor even at standstill */
    lev_vehicle_default(&veh);
    size_t n = 5;
    for (size_t i = 0; i < n; i++) {
        speed[i] = 2.0;
        grade[i] = 0.67;
    }
    lev_summary s;
    CHECK_INT(run(n, 1, 1.0, &s, NULL), LEV_OK);
    CHECK(s.n_stall > 0);
    for (size_t i = 0; i < n; i++)
        CHECK_NEAR(steps[i].speed_mps, 0.0, 1e-9);
}

static void soc_never_above_max(void)
{
    /* a long 8 % descent at constant speed from just below full: the
     * regeneration tapers so the SOC reaches soc_max and stays there */
    lev_vehicle_default(&veh);
    veh.aux_power_W = 0.0;
    size_t n = 600;
    for (size_t i = 0; i < n; i++) {
        speed[i] = 8.0;
        grade[i] = -atan(0.08);
    }
    lev_summary s;
    CHECK_INT(run(n, 1, 0.999, &s, NULL), LEV_OK);
    double top = 0.0;
    for (size_t i = 0; i < n; i++)
        top = fmax(top, steps[i].soc);
    CHECK(top <= 1.0 + 1e-9);
    CHECK(top > 1.0 - 1e-6); /* it did fill up */
    CHECK(s.n_regen_blocked > 0);
    CHECK(fabs(s.audit_residual_pct) < 1e-6);
    /* blocked steps brake by friction: no charge flows into a full pack */
    for (size_t i = 1; i < n; i++)
        if (steps[i - 1].soc >= 1.0 - 1e-12)
            CHECK(steps[i].current_A >= -1e-6);
}

static void physical_checks(void)
{
    lev_error err;
    /* auxiliaries the battery cannot feed: 60^2 / (4 * 10) = 90 W at SOC 0 */
    lev_vehicle_default(&veh);
    for (int i = 0; i < veh.battery_r.n; i++)
        veh.battery_r.y[i] = 10.0;
    CHECK_INT(lev_model_init(&model, &veh, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "aux.power_W");
    CHECK_CONTAINS(err.message, "OCV^2/4R");
    lev_vehicle_default(&veh);
    veh.inverter_eff = 1e-300;
    CHECK_INT(lev_model_init(&model, &veh, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "inverter.eff");
    /* a peak-torque curve that stops short of the motor's top speed, or
     * gives more than the peak power */
    lev_vehicle_default(&veh);
    veh.motor_peak_torque.n = 2;
    veh.motor_peak_torque.x[0] = 0.0;
    veh.motor_peak_torque.x[1] = 100.0;
    veh.motor_peak_torque.y[0] = veh.motor_peak_torque.y[1] = 37.0;
    CHECK_INT(lev_model_init(&model, &veh, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "ends at 100 rad/s");
    veh.motor_peak_torque.x[1] = 1000.0;
    CHECK_INT(lev_model_init(&model, &veh, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "above the peak power");
}

static void trace_miss_at_the_first_step(void)
{
    /* a cycle that starts above the governed 50 km/h: every step, the
     * first included, is 30 km/h short */
    lev_vehicle_default(&veh);
    size_t n = 3;
    for (size_t i = 0; i < n; i++)
        speed[i] = 80.0 / 3.6;
    lev_summary s;
    CHECK_INT(run(n, 0, 1.0, &s, NULL), LEV_OK);
    CHECK_INT(s.n_trace_miss, 3);
    CHECK_NEAR(s.speed_deficit_max_mps * 3.6, 30.0, 1e-6);
    CHECK_NEAR(s.speed_deficit_mean_mps * 3.6, 30.0, 1e-6);
    /* time outside the band: the two 1 s intervals (step 0 takes none) */
    CHECK_NEAR(s.time_outside_band_s, 2.0, 0.0);
    lev_cycle c = {.name = "t", .dt_s = 1.0, .n = n, .speed_mps = speed};
    CHECK_NEAR(lev_trace_time_outside(&c, steps, n, 2.0 / 3.6, 1.0), 2.0, 0.0);
    /* governed, not torque-limited: the binding limit is reported */
    CHECK_INT(s.n_speed_limit, 3);
    CHECK_INT(s.n_torque_limit, 0);
}

static void closures(void)
{
    /* a lossless triangle trip 0 -> 10 -> 0 m/s: no rolling, drag or
     * auxiliaries; with the mean speed point the net wheel energy is 0 and
     * with the end speed point it is exactly the reported bias */
    lev_vehicle_default(&veh);
    veh.rolling_coef = 0.0;
    veh.drag_coef = 0.0;
    veh.aux_power_W = 0.0;
    size_t n = 21;
    for (size_t i = 0; i < n; i++)
        speed[i] = i <= 10 ? (double)i : (double)(20 - i);
    lev_summary s;
    veh.speed_point = LEV_SPEED_MID;
    CHECK_INT(run(n, 0, 0.9, &s, NULL), LEV_OK);
    CHECK_NEAR(s.e_wheel_pos_J + s.e_wheel_neg_J, 0.0, 1e-9);
    CHECK_NEAR(s.inertia_bias_J, 0.0, 0.0);
    CHECK_NEAR(s.mech_residual_J, 0.0, 1e-9);
    veh.speed_point = LEV_SPEED_END;
    CHECK_INT(run(n, 0, 0.9, &s, NULL), LEV_OK);
    /* 20 steps of |dv| = 1 m/s: 1/2 * 898 * 1.05 * 20 J */
    CHECK_NEAR(s.inertia_bias_J, 0.5 * 898.0 * 1.05 * 20.0, 1e-9);
    CHECK_NEAR(s.e_wheel_pos_J + s.e_wheel_neg_J, s.inertia_bias_J, 1e-9);
    CHECK_NEAR(s.mech_residual_J, 0.0, 1e-9);
    CHECK_NEAR(s.ke_change_J, 0.0, 0.0);
    /* the charge against the SOC */
    CHECK_NEAR(s.charge_residual_Ah, 0.0, 1e-12);
}

static void coast_down_road_load(void)
{
    /* F = A + B v + C v^2 replaces rolling and aerodynamic drag */
    lev_vehicle_default(&veh);
    CHECK_INT(lev_vehicle_set(&veh, "vehicle.road_A_N=150", NULL), LEV_OK);
    CHECK_INT(lev_vehicle_set(&veh, "vehicle.road_B_N_per_kmh=0.5", NULL), LEV_OK);
    CHECK_INT(lev_vehicle_set(&veh, "vehicle.road_C_N_per_kmh2=0.02", NULL), LEV_OK);
    CHECK_INT(veh.road_load_abc, 1);
    CHECK_NEAR(veh.road_B_Nspm, 0.5 * 3.6, 1e-12);
    CHECK_NEAR(veh.road_C_Ns2pm2, 0.02 * 12.96, 1e-12);
    size_t n = 5;
    for (size_t i = 0; i < n; i++)
        speed[i] = 10.0; /* 36 km/h */
    lev_summary s;
    CHECK_INT(run(n, 0, 0.9, &s, NULL), LEV_OK);
    CHECK_NEAR(steps[2].f_roll_N + steps[2].f_aero_N, 150.0 + 0.5 * 36.0 + 0.02 * 36.0 * 36.0, 1e-9);
    CHECK(fabs(s.audit_residual_pct) < 1e-6);
    /* back to the physical form */
    CHECK_INT(lev_vehicle_set(&veh, "vehicle.road_load=physical", NULL), LEV_OK);
    CHECK_INT(run(n, 0, 0.9, &s, NULL), LEV_OK);
    CHECK_NEAR(steps[2].f_roll_N, 898.0 * 9.81 * 0.006, 1e-9);
    lev_error err;
    CHECK_INT(lev_vehicle_set(&veh, "vehicle.road_load=cubic", &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "physical");

    /* conversions: K_r, C_x -> A, 0, C -> the same K_r, C_x */
    lev_vehicle_default(&veh);
    double A, B, C, kr, cx;
    lev_road_load_to_abc(&veh, &A, &B, &C);
    CHECK_NEAR(A, 898.0 * 9.81 * 0.006, 1e-9);
    CHECK_NEAR(B, 0.0, 0.0);
    CHECK_NEAR(C, 0.5 * 1.25 * 2.14 * 0.65, 1e-12);
    CHECK_INT(lev_road_load_from_abc(&veh, A, B, C, 50.0 / 3.6, &kr, &cx, NULL), LEV_OK);
    CHECK_NEAR(kr, 0.006, 1e-12);
    CHECK_NEAR(cx, 0.65, 1e-12);
    /* a B term is shared out: the fitted force matches A + B v + C v^2 in
     * least squares, so it equals it at two speeds inside the range */
    CHECK_INT(lev_road_load_from_abc(&veh, 50.0, 3.0, 0.3, 20.0, &kr, &cx, NULL), LEV_OK);
    CHECK(kr > 50.0 / (898.0 * 9.81) && cx > 0.3 / (0.5 * 1.25 * 2.14));
    double err_lo = 0, err_hi = 0;
    for (int k = 0; k <= 200; k++) {
        double u = 20.0 * k / 200.0;
        double d = (kr * 898.0 * 9.81 + 0.5 * 1.25 * 2.14 * cx * u * u) -
                   (50.0 + 3.0 * u + 0.3 * u * u);
        err_lo = fmin(err_lo, d);
        err_hi = fmax(err_hi, d);
    }
    CHECK(err_lo < 0.0 && err_hi > 0.0); /* it crosses: a least-squares fit */
    /* the fit error stays well inside the B v term it spreads (60 N) */
    CHECK_(err_hi - err_lo < 0.5 * 3.0 * 20.0, "spread %g N", err_hi - err_lo);
    /* a falling drag (negative C) has no physical K_r, C_x */
    CHECK_INT(lev_road_load_from_abc(&veh, 50.0, 0.0, -0.1, 20.0, &kr, &cx, &err), LEV_E_RANGE);
    CHECK_CONTAINS(err.message, "not physical");
}

static void presets_run(void)
{
    const char *const *names = lev_vehicle_preset_names();
    int count = 0;
    for (const char *const *p = names; *p; p++, count++) {
        lev_error err;
        CHECK_INT(lev_vehicle_preset(*p, &veh, &err), LEV_OK);
        CHECK_(lev_model_init(&model, &veh, &err) == LEV_OK, "%s: %s", *p, err.message);
        size_t n = 120;
        for (size_t i = 0; i < n; i++)
            speed[i] = i < 60 ? 0.3 * (double)i : 18.0 - 0.3 * (double)(i - 60);
        lev_summary s;
        CHECK_INT(run(n, 0, 0.9, &s, NULL), LEV_OK);
        CHECK(s.battery_Wh_per_km > 30.0 && s.battery_Wh_per_km < 400.0);
        CHECK(fabs(s.audit_residual_pct) < 1e-6);
    }
    CHECK_INT(count, 5);
    /* the test cell's Changchun: the dynamometer's A and 15 W, no loads
     * of the road, all else the road car's */
    lev_vehicle road, cell;
    CHECK_INT(lev_vehicle_preset("changchun", &road, NULL), LEV_OK);
    CHECK_INT(lev_vehicle_preset("changchun-dyno", &cell, NULL), LEV_OK);
    CHECK_NEAR(cell.road_A_N, 179.4, 0.0);
    CHECK_NEAR(cell.aux_power_W, 15.0, 0.0);
    CHECK_NEAR(cell.aux_driving_W, 0.0, 0.0);
    cell.road_A_N = road.road_A_N;
    cell.rolling_coef = road.rolling_coef;
    cell.aux_power_W = road.aux_power_W;
    cell.aux_driving_W = road.aux_driving_W;
    CHECK_INT(cell.air_density_from_ambient, 0); /* the dynamometer's C is fixed */
    cell.air_density_from_ambient = road.air_density_from_ambient;
    memcpy(cell.name, road.name, sizeof cell.name);
    CHECK(memcmp(&cell, &road, sizeof road) == 0);
}


/* Regen first: the motor takes regen_share of the braking, up to the
 * deceleration cap, faded at low speed, within the battery's charge-power
 * limit; friction takes the rest; each limit flagged; the audit closes. */
static void regen_first(void)
{
    lev_vehicle_default(&veh);
    veh.brake_strategy = LEV_BRAKE_REGEN_FIRST;
    veh.regen_share = 1.0;
    /* hold 40 km/h, then brake at 0.3 m/s2 down to 0 */
    size_t n = 60;
    for (size_t i = 0; i < n; i++)
        speed[i] = i < 10 ? 11.0 : fmax(0.0, 11.0 - 0.3 * (double)(i - 9));
    lev_summary s;
    CHECK_INT(run(n, 0, 0.9, &s, NULL), LEV_OK);
    const lev_step *b = &steps[12];
    CHECK(b->f_total_N < 0.0);
    double tau = 3.6 * b->ratio_gearbox, eta = 0.97 * b->eff_gearbox;
    /* all of the braking to the motor, nothing to friction */
    CHECK_NEAR(b->torque_req_Nm, b->f_total_N * 0.257 * eta / tau, 1e-9);
    CHECK_NEAR(b->torque_motor_Nm, b->torque_req_Nm, 1e-9);
    CHECK_NEAR(b->f_friction_N, 0.0, 1e-9);
    CHECK((b->flags & (LEV_F_REGEN_DECEL | LEV_F_REGEN_FADE | LEV_F_REGEN_CHARGE |
                       LEV_F_REGEN_MOTOR)) == 0);
    CHECK(fabs(s.audit_residual_pct) < 1e-9);
    double regen_all = s.e_motor_mech_neg_J, t_all = b->torque_motor_Nm;
    /* the thesis split on the same trace regenerates 54 % of it */
    veh.brake_strategy = LEV_BRAKE_AXLE_SHARE;
    lev_summary s2;
    CHECK_INT(run(n, 0, 0.9, &s2, NULL), LEV_OK);
    CHECK(s2.e_motor_mech_neg_J > regen_all * 0.999); /* less (negative) */
    CHECK_NEAR(steps[12].torque_motor_Nm, 0.54 * t_all, 1e-9);

    /* a share of 0.7: 70 % to the motor, 30 % to friction */
    veh.brake_strategy = LEV_BRAKE_REGEN_FIRST;
    veh.regen_share = 0.7;
    CHECK_INT(run(n, 0, 0.9, &s, NULL), LEV_OK);
    b = &steps[12];
    CHECK_NEAR(b->torque_req_Nm, 0.7 * b->f_total_N * 0.257 * eta / tau, 1e-9);
    CHECK_NEAR(b->f_friction_N, 0.3 * b->f_total_N, 1e-9);

    /* the deceleration cap: at most mass x 0.05 m/s2 through the motor */
    veh.regen_share = 1.0;
    veh.regen_max_decel_mps2 = 0.05;
    CHECK_INT(run(n, 0, 0.9, &s, NULL), LEV_OK);
    b = &steps[12];
    CHECK(b->f_total_N < -898.0 * 0.05);
    CHECK(b->flags & LEV_F_REGEN_DECEL);
    CHECK_NEAR(b->torque_req_Nm, -898.0 * 0.05 * 0.257 * eta / tau, 1e-9);
    CHECK_NEAR(b->f_friction_N, b->f_total_N + 898.0 * 0.05, 1e-9);
    CHECK(s.n_regen_decel > 0);
    CHECK(fabs(s.audit_residual_pct) < 1e-9);

    /* the fade: none below 10 km/h, full above 30, linear between */
    veh.regen_max_decel_mps2 = 0.0;
    veh.regen_fade_start_mps = 10.0 / 3.6;
    veh.regen_fade_end_mps = 30.0 / 3.6;
    CHECK_INT(run(n, 0, 0.9, &s, NULL), LEV_OK);
    int seen_mid = 0, seen_none = 0;
    for (size_t i = 11; i < n; i++) {
        b = &steps[i];
        if (!(b->f_total_N < 0.0))
            continue;
        double vr = b->speed_mps; /* end speed point (the default) */
        double k = fmin(1.0, fmax(0.0, (vr - 10.0 / 3.6) / (20.0 / 3.6)));
        double g_tau = 3.6 * b->ratio_gearbox, g_eta = 0.97 * b->eff_gearbox;
        CHECK_NEAR(b->torque_req_Nm, k * b->f_total_N * 0.257 * g_eta / g_tau, 1e-9);
        CHECK_NEAR(b->f_friction_N + b->torque_motor_Nm * g_tau / (g_eta * 0.257),
                   b->f_total_N, 1e-6);
        if (k > 0.0 && k < 1.0) {
            seen_mid = 1;
            CHECK(b->flags & LEV_F_REGEN_FADE);
        }
        if (k == 0.0) {
            seen_none = 1;
            CHECK_NEAR(b->torque_motor_Nm, 0.0, 0.0);
            CHECK_NEAR(b->f_friction_N, b->f_total_N, 1e-9);
        }
    }
    CHECK(seen_mid && seen_none);
    CHECK(fabs(s.audit_residual_pct) < 1e-9);
    /* an end below the start is a cut-off: none below 20 km/h, all above */
    veh.regen_fade_start_mps = 20.0 / 3.6;
    veh.regen_fade_end_mps = 0.0;
    CHECK_INT(run(n, 0, 0.9, &s, NULL), LEV_OK);
    for (size_t i = 11; i < n; i++) {
        b = &steps[i];
        if (!(b->f_total_N < 0.0))
            continue;
        double g_tau = 3.6 * b->ratio_gearbox, g_eta = 0.97 * b->eff_gearbox;
        double k = b->speed_mps < 20.0 / 3.6 ? 0.0 : 1.0;
        CHECK_NEAR(b->torque_req_Nm, k * b->f_total_N * 0.257 * g_eta / g_tau, 1e-9);
    }

    /* the charge-power limit: the pack takes at most 800 W */
    veh.regen_fade_start_mps = veh.regen_fade_end_mps = 0.0;
    veh.charge_power_W.n = 1;
    veh.charge_power_W.x[0] = 0.5;
    veh.charge_power_W.y[0] = 800.0;
    CHECK_INT(run(n, 0, 0.9, &s, NULL), LEV_OK);
    int limited = 0;
    for (size_t i = 1; i < n; i++) {
        CHECK(steps[i].p_battery_W > -800.0 * (1.0 + 1e-3));
        if (steps[i].flags & LEV_F_REGEN_CHARGE) {
            limited++;
            CHECK_NEAR(steps[i].p_battery_W, -800.0, 800.0 * 1e-3);
            CHECK(steps[i].f_friction_N < 0.0);
        }
    }
    CHECK(limited > 0 && (size_t)limited == s.n_regen_charge);
    /* every step on which friction brakes is flagged so */
    size_t nf = 0;
    for (size_t i = 1; i < n; i++) {
        if (steps[i].f_friction_N < 0.0) {
            nf++;
            CHECK(steps[i].flags & LEV_F_FRICTION);
        }
    }
    CHECK(nf > 0 && nf == s.n_friction);
    CHECK(fabs(s.audit_residual_pct) < 1e-9);
}

/* The PMSM loss model: the map is P/(P+L) motoring and (P-L)/P generating
 * with L by hand, and a 10 kW and a 150 kW machine both peak near 0.96. */
static void pmsm_loss_map(void)
{
    double peaks[2];
    const double kw[2] = {10e3, 150e3}, nm[2] = {40.0, 310.0};
    for (int k = 0; k < 2; k++) {
        /* through the vehicle-file keys, which rebuild the map */
        lev_error err;
        lev_vehicle w;
        lev_vehicle_default(&w);
        char set[8][80];
        snprintf(set[0], sizeof set[0], "motor.peak_power_W=%g", kw[k]);
        snprintf(set[1], sizeof set[1], "motor.rated_power_W=%g", kw[k] / 2);
        snprintf(set[2], sizeof set[2], "motor.peak_torque_Nm=%g", nm[k]);
        snprintf(set[3], sizeof set[3], "motor.max_speed_radps=%.17g", 4.0 * kw[k] / nm[k]);
        snprintf(set[4], sizeof set[4], "motor.loss_copper=0.02");
        snprintf(set[5], sizeof set[5], "motor.loss_torque=0.0443");
        snprintf(set[6], sizeof set[6], "motor.loss_windage=0.00264");
        snprintf(set[7], sizeof set[7], "motor.loss_const=0.0002");
        for (int q = 0; q < 8; q++)
            CHECK_INT(lev_vehicle_set(&w, set[q], &err), LEV_OK);
        CHECK_INT(lev_vehicle_set(&w, "motor.loss_model=pmsm", &err), LEV_OK);
        const lev_table2 *m = &w.motor_eff;
        double wb = kw[k] / nm[k], best = 0.0;
        for (int i = 0; i < m->nx; i++)
            for (int j = 1; j < m->ny; j++) {
                double t = m->x[i], om = m->y[j], p = fabs(t * om);
                if (p == 0.0)
                    continue;
                double tn = t / nm[k], wn = om / wb;
                double loss = kw[k] * (0.02 * tn * tn + 0.0443 * fabs(tn) +
                                       0.00264 * wn * wn + 0.0002);
                double eta = t > 0 ? p / (p + loss) : (p - loss) / p;
                eta = eta < 0.30 ? 0.30 : eta;
                CHECK_NEAR(m->z[i * m->ny + j], eta, 1e-12);
                if (t > 0 && fabs(t) <= nm[k] && om * fabs(t) <= kw[k] * 1.0001 &&
                    eta > best)
                    best = eta;
            }
        peaks[k] = best;
        CHECK(best > 0.94 && best < 0.975);
    }
    /* the model scales: the same shape at any rating */
    CHECK_NEAR(peaks[0], peaks[1], 0.01);
}

/* Air density from the ambient: the ideal gas, and the aero force scales
 * with it; DC-side auxiliaries cost no inverter loss. */
static void air_density_and_dc_aux(void)
{
    CHECK_NEAR(lev_air_density_kgpm3(20.0, 101325.0),
               101325.0 / (287.05 * 293.15), 1e-12);
    lev_vehicle_default(&veh);
    veh.air_density_from_ambient = 1;
    veh.air_density_kgpm3 = lev_air_density_kgpm3(20.0, 101325.0);
    lev_error err;
    CHECK_INT(lev_model_init(&model, &veh, &err), LEV_OK);
    lev_state st;
    lev_step a, b;
    lev_state_init(&model, &st, 0.9);
    CHECK_INT(lev_step_advance_env(&model, &st, 12.0, 0.0, 20.0, NAN, 1.0, &a), LEV_OK);
    lev_state_init(&model, &st, 0.9);
    CHECK_INT(lev_step_advance_env(&model, &st, 12.0, 0.0, -7.0, NAN, 1.0, &b), LEV_OK);
    CHECK_NEAR(a.f_aero_N, 0.5 * veh.air_density_kgpm3 * 2.14 * 0.65 * 144.0, 1e-9);
    CHECK_NEAR(b.f_aero_N / a.f_aero_N, 293.15 / 266.15, 1e-12);
    /* a state that cannot be: refused at init, and every step of it */
    lev_vehicle_default(&veh);
    CHECK_INT(lev_model_init(&model, &veh, NULL), LEV_OK);
    CHECK_INT(lev_state_init(&model, &st, NAN), LEV_E_INVALID);
    CHECK_INT(lev_step_advance(&model, &st, 1.0, 0.0, 1.0, &a), LEV_E_INVALID);
    CHECK_INT(lev_state_init(&model, &st, 1.5), LEV_E_INVALID);
    CHECK_INT(lev_state_init(&model, &st, -0.1), LEV_E_INVALID);
    CHECK_INT(lev_state_init(&model, &st, 0.0), LEV_OK);
    CHECK_INT(lev_state_init(&model, &st, 1.0), LEV_OK);
    /* loads while moving: on top of aux.power_W whenever the vehicle moves
     * or is asked to, none at standstill; the audit still closes */
    lev_vehicle_default(&veh);
    veh.aux_driving_W = 300.0;
    for (size_t i = 0; i < 40; i++)
        speed[i] = i < 10 || i >= 30 ? 0.0 : 8.0;
    lev_summary sd;
    CHECK_INT(run(40, 0, 0.9, &sd, NULL), LEV_OK);
    CHECK_NEAR(steps[5].p_aux_W, 200.0, 0.0);
    CHECK_NEAR(steps[5].p_battery_W, 200.0 / 0.95, 1e-9); /* only the aux */
    CHECK_NEAR(steps[20].p_aux_W, 500.0, 1e-12);
    CHECK_NEAR(steps[35].p_aux_W, 200.0, 0.0);
    CHECK(fabs(sd.audit_residual_pct) < 1e-9);
    /* a model that gives no number, whatever the cause (here a prepared
     * constant spoilt after the checks), is never reported as a run */
    lev_vehicle_default(&veh);
    lev_error ferr;
    for (size_t i = 0; i < 40; i++)
        speed[i] = (double)i * 0.2;
    CHECK_INT(lev_model_init(&model, &veh, &ferr), LEV_OK);
    model.mass_at_kg = NAN;
    {
        lev_cycle cf = {.name = "test", .dt_s = 1.0, .n = 40, .speed_mps = speed};
        CHECK_INT(lev_run(&model, &cf, NULL, steps, &sd, &ferr), LEV_E_INVALID);
        CHECK_CONTAINS(ferr.message, "step 1 (t = 0 s): the model gives a non-finite");
    }
    /* aux on the DC bus */
    lev_vehicle_default(&veh);
    veh.aux_dc_side = 1;
    CHECK_INT(lev_model_init(&model, &veh, &err), LEV_OK);
    lev_state_init(&model, &st, 0.9);
    CHECK_INT(lev_step_advance(&model, &st, 0.0, 0.0, 1.0, &a), LEV_OK);
    CHECK_NEAR(a.p_battery_W, 200.0, 1e-12);
    CHECK_NEAR(a.loss_inverter_W, 0.0, 0.0);
}

/* The motor's stated peak power is an envelope: with motor.cap_peak_power
 * (every preset) no step's mechanical power exceeds it (the rated power
 * while derated), where the peak-torque table, linear between its nodes,
 * gives more: without the cap the thesis quadricycle reaches 12 007.47 W
 * on US06. */
static void peak_power_envelope(void)
{
    static lev_vehicle v;
    lev_model *m = malloc(sizeof *m);
    lev_cycle c = {0};
    lev_error err;
    CHECK(lev_cycle_builtin("US06", 1.0, &c, &err) == LEV_OK);
    lev_step *st = calloc(c.n, sizeof *st);
    for (int k = 0; k < 3; k++) {
        if (k == 1) {
            lev_vehicle_default(&v);
            v.motor_power_capped = 0;
        } else if (k == 2) {
            lev_vehicle_default(&v);
        } else {
            lev_vehicle_preset(k ? "quadricycle" : "twizy", &v, &err);
        }
        CHECK(lev_model_init(m, &v, &err) == LEV_OK);
        lev_summary sum;
        lev_run_options o;
        lev_run_options_default(&o);
        o.stop_on_depletion = 0;
        lev_run(m, &c, &o, st, &sum, &err);
        double worst = 0.0;
        for (size_t i = 0; i < sum.steps; i++) {
            double lim = (st[i].flags & LEV_F_DERATED) ? v.motor_rated_power_W
                                                       : v.motor_peak_power_W;
            double over = st[i].p_motor_mech_W - lim;
            worst = over > worst ? over : worst;
        }
        if (k == 1) /* the table as interpolated, without the cap */
            CHECK_(sum.p_motor_mech_peak_W > v.motor_peak_power_W + 1.0,
                   "thesis quadricycle: %.2f W", sum.p_motor_mech_peak_W);
        else
            CHECK_(worst <= 1e-9 * v.motor_peak_power_W &&
                       sum.p_motor_mech_peak_W > 0.99 * v.motor_peak_power_W,
                   "%s: %.6f W over the envelope, peak %.2f W", v.name, worst,
                   sum.p_motor_mech_peak_W);
    }
    free(st);
    free(m);
    lev_cycle_free(&c);
}

int main(void)
{
    peak_power_envelope();
    constant_speed_flat();
    constant_speed_grade();
    constant_acceleration();
    inertia_from_components();
    braking_split();
    regen_blocked_when_full();
    zero_speed_costs_only_aux();
    battery_power_limit();
    derate_after_ten_seconds();
    governed_top_speed();
    depletion();
    bad_inputs();
    stall_on_a_wall();
    soc_never_above_max();
    physical_checks();
    trace_miss_at_the_first_step();
    closures();
    coast_down_road_load();
    presets_run();
    regen_first();
    pmsm_loss_map();
    air_density_and_dc_aux();
    return CHECK_DONE();
}
