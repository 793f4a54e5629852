/* The temperature model (docs/temperature.md) against hand calculations
 * and invariants: switched off it is the core model bit for bit; with flat
 * tables it is the core model; resistance and capacity move the right way;
 * a pack warms by the heat balance; Peukert's weighting; the climate load;
 * the range test at -7, 20 and 40 °C; bad temperatures are refused. */
#include "check.h"
#include "levsim/levsim.h"
#include "levsim/procedure.h"

#include <stdlib.h>
#include <string.h>

#define NMAX 20000
static lev_vehicle veh;
static lev_model model;
static lev_step steps[NMAX], steps2[NMAX];

static int run_cycle(const char *name, const lev_vehicle *v, lev_step *out,
                     lev_summary *sum, double temp0)
{
    lev_error err;
    lev_cycle c;
    if (lev_cycle_builtin(name, 1.0, &c, &err))
        return -1;
    lev_run_options o;
    lev_run_options_default(&o);
    o.battery_temp0_C = temp0;
    int st = lev_model_init(&model, v, &err);
    if (!st)
        st = lev_run(&model, &c, &o, out, sum, &err);
    if (st && st != LEV_E_DEPLETED)
        fprintf(stderr, "run: %s\n", err.message);
    lev_cycle_free(&c);
    return st;
}

/* thermal = 0: the ambient changes nothing but the output field, and the
 * run equals the one without the ambient argument in every step value */
static void test_off_is_core(void)
{
    lev_vehicle_default(&veh);
    lev_error err;
    CHECK(lev_model_init(&model, &veh, &err) == LEV_OK);
    lev_state a, b;
    lev_state_init(&model, &a, 0.9);
    lev_state_init(&model, &b, 0.9);
    lev_step sa, sb;
    const double v[6] = {0.0, 2.0, 5.0, 8.0, 4.0, 0.0};
    int same = 1;
    for (int i = 0; i < 6; i++) {
        memset(&sa, 0, sizeof sa); /* padding compares equal */
        memset(&sb, 0, sizeof sb);
        lev_step_advance(&model, &a, v[i], 0.0, 1.0, &sa);
        lev_step_advance_env(&model, &b, v[i], 0.0, -25.0, NAN, 1.0, &sb);
        CHECK_NEAR(sb.ambient_C, -25.0, 0.0);
        sb.ambient_C = sa.ambient_C;
        same &= memcmp(&sa, &sb, sizeof sa) == 0;
    }
    CHECK(same);
    CHECK(a.soc == b.soc);
    CHECK_NEAR(b.battery_temp_C, 20.0, 0.0); /* no thermal model: unchanged */

    lev_summary s1, s2;
    CHECK(run_cycle("WMTC_PART1_REDUCED", &veh, steps, &s1, NAN) == LEV_OK);
    veh.ambient_C = -7.0; /* without the thermal model: no effect */
    CHECK(run_cycle("WMTC_PART1_REDUCED", &veh, steps2, &s2, NAN) == LEV_OK);
    CHECK(s1.soc_final == s2.soc_final);
    CHECK(s1.e_battery_J == s2.e_battery_J);
    CHECK(s1.charge_soc_Ah == s1.charge_Ah);
    CHECK_NEAR(s1.e_climate_J, 0.0, 0.0);
}

/* thermal = 1 with flat tables (factor 1, shift 0, capacity 1), no
 * Peukert and no climate load: the SOC, currents and energies equal the
 * core model's (the battery tables read through another path: 1e-12) */
static void test_flat_is_core(void)
{
    lev_vehicle_default(&veh);
    lev_summary s1, s2;
    CHECK(run_cycle("WMTC_PART1_REDUCED", &veh, steps, &s1, NAN) == LEV_OK);
    veh.thermal = 1;
    veh.r_factor_T.n = veh.capacity_factor_T.n = veh.ocv_shift_T.n = 0;
    veh.peukert_exponent = 1.0;
    CHECK(run_cycle("WMTC_PART1_REDUCED", &veh, steps2, &s2, NAN) == LEV_OK);
    CHECK_REL(s2.soc_final, s1.soc_final, 1e-12);
    CHECK_REL(s2.e_battery_J, s1.e_battery_J, 1e-12);
    CHECK_REL(s2.charge_soc_Ah, s1.charge_Ah, 1e-12);
    double dmax = 0.0;
    for (size_t i = 0; i < s1.steps; i++) {
        double d = fabs(steps[i].current_A - steps2[i].current_A);
        dmax = d > dmax ? d : dmax;
    }
    CHECK_NEAR(dmax, 0.0, 1e-9);
    /* the pack warmed a little (I^2 R), but flat tables ignore it */
    CHECK(s2.battery_temp_end_C > 20.0);
    CHECK(s2.battery_temp_max_C < 21.0);
}

/* resistance up and capacity down in the cold, the other way when warm,
 * for the lead-acid and the lithium-ion defaults */
static void test_directions(void)
{
    const char *presets[2] = {"quadricycle", "twizy"};
    for (int k = 0; k < 2; k++) {
        lev_error err;
        CHECK(lev_vehicle_preset(presets[k], &veh, &err) == LEV_OK);
        double ocv[3], r[3], cf[3];
        const double t[3] = {-7.0, 20.0, 40.0};
        for (int j = 0; j < 3; j++)
            lev_battery_at(&veh, 0.6, t[j], &ocv[j], &r[j], &cf[j], NULL);
        CHECK(r[0] > 1.5 * r[1]);
        CHECK(r[2] < r[1]);
        CHECK(cf[0] < 0.95 && cf[2] > 1.0);
        CHECK_NEAR(cf[1], 1.0, 1e-15);
        /* at 20 °C the thermal tables are the 1-D ones exactly */
        CHECK_NEAR(r[1], lev_table1_eval(&veh.battery_r, 0.6, NULL), 1e-15);
        CHECK_NEAR(ocv[1], lev_table1_eval(&veh.battery_ocv, 0.6, NULL), 1e-12);
        int out = 0;
        lev_battery_at(&veh, 0.6, -40.0, NULL, NULL, NULL, &out);
        CHECK(out == 1);
        lev_battery_at(&veh, 0.6, 5.0, NULL, NULL, NULL, &out);
        CHECK(out == 0);
    }
    /* lead-acid: OCV 7.2 mV/K for the pack (36 cells at 0.2 mV/K) */
    lev_vehicle_default(&veh);
    double o20, o0;
    lev_battery_at(&veh, 0.8, 20.0, &o20, NULL, NULL, NULL);
    lev_battery_at(&veh, 0.8, 0.0, &o0, NULL, NULL, NULL);
    CHECK_NEAR(o20 - o0, 20.0 * 36 * 0.0002, 1e-12);
}

/* no conductance: the pack's temperature rise is its I^2 R heat over m c;
 * with one, a long idle settles at T_amb + Q / UA */
static void test_heat_balance(void)
{
    lev_vehicle_default(&veh);
    veh.thermal = 1;
    veh.battery_ua_WpK = 0.0;
    lev_summary s;
    CHECK(run_cycle("WMTC_PART1_REDUCED", &veh, steps, &s, -7.0) == LEV_OK);
    double mc = veh.battery_mass_kg * veh.battery_cp_JpkgK;
    CHECK_NEAR(s.battery_temp_start_C, -7.0, 0.0);
    CHECK_REL(s.battery_temp_end_C - (-7.0), s.loss_battery_J / mc, 1e-9);
    CHECK(s.battery_temp_end_C > -7.0);
    /* a cold pack is more resistive: more I^2 R than at 20 °C */
    lev_summary warm;
    CHECK(run_cycle("WMTC_PART1_REDUCED", &veh, steps2, &warm, 20.0) == LEV_OK);
    CHECK(s.loss_battery_J > 1.3 * warm.loss_battery_J);

    /* idle 40 time constants at constant aux current: exponential approach */
    veh.battery_ua_WpK = 50.0;
    veh.aux_power_W = 1500.0;
    CHECK(lev_model_init(&model, &veh, NULL) == LEV_OK);
    lev_state st;
    lev_state_init(&model, &st, 0.9);
    st.battery_temp_C = 20.0;
    lev_step out;
    double tau = mc / veh.battery_ua_WpK; /* s */
    int n = (int)(40 * tau / 60.0);
    lev_step_advance_env(&model, &st, 0.0, 0.0, 0.0, NAN, 60.0, &out); /* initial */
    for (int i = 0; i < n; i++)
        lev_step_advance_env(&model, &st, 0.0, 0.0, 0.0, NAN, 60.0, &out);
    CHECK_NEAR(out.battery_temp_C, 0.0 + out.loss_battery_W / veh.battery_ua_WpK,
               1e-3);
    CHECK_NEAR(out.heat_to_env_W, out.loss_battery_W, 1e-3);
    /* one step from 20 °C with Q = 0 would follow exp(-dt / tau) exactly */
    lev_state_init(&model, &st, 0.9);
    st.battery_temp_C = 30.0;
    veh.aux_power_W = 0.0;
    CHECK(lev_model_init(&model, &veh, NULL) == LEV_OK);
    lev_step_advance_env(&model, &st, 0.0, 0.0, 10.0, NAN, 100.0, &out);
    lev_step_advance_env(&model, &st, 0.0, 0.0, 10.0, NAN, 100.0, &out);
    CHECK_NEAR(out.battery_temp_C, 10.0 + 20.0 * exp(-100.0 / tau), 1e-9);
}

/* Peukert: a discharge current counts as I (I / I_ref)^(k - 1) over the
 * usable capacity; the charge closure holds on the SOC-counted charge */
static void test_peukert(void)
{
    lev_vehicle_default(&veh);
    veh.thermal = 1;
    CHECK(lev_model_init(&model, &veh, NULL) == LEV_OK);
    lev_state st;
    lev_state_init(&model, &st, 0.9);
    lev_step out;
    lev_step_advance(&model, &st, 0.0, 0.0, 1.0, &out);
    double soc_before = st.soc;
    lev_step_advance(&model, &st, 10.0, 0.0, 1.0, &out); /* hard acceleration */
    double i = out.current_A, k = 1.15, iref = 14.0;
    double cf;
    lev_battery_at(&veh, soc_before, 20.0, NULL, NULL, &cf, NULL);
    CHECK(i > 50.0);
    CHECK_REL(out.current_soc_A, i * pow(i / iref, k - 1.0) / cf, 1e-12);
    CHECK_REL(soc_before - st.soc, out.current_soc_A / (3600.0 * 140.0), 1e-12);
    lev_summary s;
    CHECK(run_cycle("WMTC_PART1_REDUCED", &veh, steps, &s, NAN) == LEV_OK);
    CHECK(s.charge_soc_Ah > s.charge_Ah); /* WMTC's currents are above C/10 */
    CHECK_NEAR(s.charge_residual_Ah, 0.0, 1e-9);
    CHECK(fabs(s.audit_residual_pct) < 1e-9);
}

/* the climate load: hand values, and it reaches the battery through the
 * inverter, in the audit */
static void test_climate(void)
{
    lev_error err;
    CHECK(lev_vehicle_preset("changchun", &veh, &err) == LEV_OK);
    /* no climate load by default: the road trips' standstill draw does not
     * move with the ambient (docs/validation.md) */
    CHECK_NEAR(veh.heating_WpK, 0.0, 0.0);
    CHECK_NEAR(veh.cooling_WpK, 0.0, 0.0);
    CHECK_NEAR(lev_climate_power_W(&veh, -30.0), 0.0, 0.0);
    /* comfort 21 °C, band 4 K: heating 150 W/K below 19 °C up to 5 kW,
     * cooling 60 W/K above 23 °C up to 2.5 kW */
    veh.heating_WpK = 150.0;
    veh.cooling_WpK = 60.0;
    CHECK_NEAR(lev_climate_power_W(&veh, 10.0), 150.0 * 9.0, 1e-9);
    CHECK_NEAR(lev_climate_power_W(&veh, -30.0), 5000.0, 1e-9);
    CHECK_NEAR(lev_climate_power_W(&veh, 21.0), 0.0, 0.0);
    CHECK_NEAR(lev_climate_power_W(&veh, 19.0), 0.0, 0.0);
    CHECK_NEAR(lev_climate_power_W(&veh, 30.0), 60.0 * 7.0, 1e-9);
    CHECK_NEAR(lev_climate_power_W(&veh, 80.0), 2500.0, 1e-9);
    veh.thermal = 1;
    veh.ambient_C = 0.0;
    lev_summary s;
    CHECK(run_cycle("ECE15", &veh, steps, &s, NAN) == LEV_OK);
    CHECK_NEAR(s.e_climate_J, 150.0 * 19.0 * s.duration_s, 1e-6);
    CHECK(s.e_aux_J > s.e_climate_J);
    CHECK_NEAR(steps[10].p_aux_W, 430.0 + 2850.0, 1e-9);
    /* on the DC bus: no inverter loss for the auxiliaries */
    CHECK_NEAR(steps[10].p_battery_W - steps[10].p_aux_W,
               steps[10].p_motor_elec_W >= 0.0 ? steps[10].p_motor_elec_W / veh.inverter_eff
                                                : steps[10].p_motor_elec_W * veh.inverter_eff,
               1e-6);
    CHECK(fabs(s.audit_residual_pct) < 1e-9);
    CHECK(s.n_aux_limit == 0);
    /* a load the pack cannot give: held at OCV^2/4R, flagged, audit closed */
    lev_vehicle_default(&veh);
    veh.thermal = 1;
    veh.ambient_C = -20.0;
    veh.heating_WpK = veh.heating_max_W = 1e6;
    CHECK(run_cycle("ECE15", &veh, steps, &s, NAN) == LEV_OK);
    CHECK(s.n_aux_limit > 100);
    CHECK(steps[5].flags & LEV_F_AUX_LIMIT);
    CHECK(steps[5].p_battery_W <= steps[5].p_battery_max_W);
    CHECK(fabs(s.audit_residual_pct) < 1e-9);
    CHECK(s.distance_m < 1.0); /* the motor gets (almost) nothing */
}

/* the range test: shorter in the cold, a little longer when warm, for the
 * lead-acid quadricycle; the per-step ambient of a cycle */
static void test_range(void)
{
    lev_error err;
    lev_cycle c;
    CHECK(lev_cycle_builtin("WMTC_PART1_REDUCED", 1.0, &c, &err) == LEV_OK);
    const double t[3] = {-7.0, 20.0, 40.0};
    double km[3], whkm[3];
    for (int j = 0; j < 3; j++) {
        lev_vehicle_default(&veh);
        veh.thermal = 1;
        veh.ambient_C = t[j];
        CHECK(lev_model_init(&model, &veh, &err) == LEV_OK);
        lev_range_options o;
        lev_range_options_default(&o);
        lev_range_result r;
        CHECK(lev_range_test(&model, &c, &o, NULL, 0, NULL, NULL, &r, &err) == LEV_OK);
        km[j] = r.range_km;
        whkm[j] = r.battery_Wh_per_km;
    }
    CHECK(km[0] < 0.9 * km[1]);
    CHECK(km[2] > km[1]);
    CHECK(whkm[0] > whkm[1]);

    /* flat tables, no Peukert, no climate: the range test, recharge and
     * mains energy included, is the isothermal one */
    lev_range_result iso, flat;
    lev_range_options ro;
    lev_range_options_default(&ro);
    lev_vehicle_default(&veh);
    CHECK(lev_model_init(&model, &veh, &err) == LEV_OK);
    CHECK(lev_range_test(&model, &c, &ro, NULL, 0, NULL, NULL, &iso, &err) == LEV_OK);
    veh.thermal = 1;
    veh.r_factor_T.n = veh.capacity_factor_T.n = veh.ocv_shift_T.n = 0;
    veh.peukert_exponent = 1.0;
    CHECK(lev_model_init(&model, &veh, &err) == LEV_OK);
    CHECK(lev_range_test(&model, &c, &ro, NULL, 0, NULL, NULL, &flat, &err) == LEV_OK);
    CHECK_REL(flat.range_km, iso.range_km, 1e-9);
    CHECK_REL(flat.mains_Wh, iso.mains_Wh, 1e-9);
    CHECK_REL(flat.recharge_time_h, iso.recharge_time_h, 1e-9);
    /* with Peukert the pack gives out sooner, but what was drawn is what
     * goes back: the mains energy per km stays within 2 % */
    lev_range_result pk;
    veh.peukert_exponent = 1.15;
    CHECK(lev_model_init(&model, &veh, &err) == LEV_OK);
    CHECK(lev_range_test(&model, &c, &ro, NULL, 0, NULL, NULL, &pk, &err) == LEV_OK);
    CHECK(pk.range_km < 0.85 * iso.range_km);
    CHECK_REL(pk.mains_Wh_per_km, iso.mains_Wh_per_km, 0.02);

    /* a cycle with its own ambient: the same as the vehicle's at -7 */
    c.ambient_C = malloc(c.n * sizeof *c.ambient_C);
    for (size_t i = 0; i < c.n; i++)
        c.ambient_C[i] = -7.0;
    lev_vehicle_default(&veh);
    veh.thermal = 1;
    CHECK(lev_model_init(&model, &veh, &err) == LEV_OK);
    lev_run_options o;
    lev_run_options_default(&o);
    lev_summary a, b;
    CHECK(lev_run(&model, &c, &o, NULL, &a, &err) == LEV_OK);
    veh.ambient_C = -7.0;
    CHECK(lev_model_init(&model, &veh, &err) == LEV_OK);
    free(c.ambient_C);
    c.ambient_C = NULL;
    CHECK(lev_run(&model, &c, &o, NULL, &b, &err) == LEV_OK);
    CHECK(a.soc_final == b.soc_final);
    CHECK_NEAR(a.battery_temp_start_C, -7.0, 0.0);
    lev_cycle_free(&c);
}

/* temperatures no road vehicle meets are refused with the field named;
 * beyond the tables the end value is used and the steps are counted */
static void test_bad(void)
{
    lev_vehicle_default(&veh);
    veh.thermal = 1;
    lev_error err;
    CHECK(lev_model_init(&model, &veh, &err) == LEV_OK);
    lev_state st;
    lev_state_init(&model, &st, 0.9);
    lev_step out;
    CHECK(lev_step_advance_env(&model, &st, 1.0, 0.0, -70.0, NAN, 1.0, &out) == LEV_E_INVALID);
    CHECK(lev_step_advance_env(&model, &st, 1.0, 0.0, NAN, NAN, 1.0, &out) == LEV_E_INVALID);
    CHECK(lev_step_advance_env(&model, &st, 1.0, 0.0, 85.0, NAN, 1.0, &out) == LEV_E_INVALID);

    lev_vehicle v2 = veh;
    v2.ambient_C = 90.0;
    CHECK(lev_vehicle_check(&v2, "", &err) == LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "thermal.ambient_C");
    v2 = veh;
    v2.r_factor_T.x[3] = v2.r_factor_T.x[2]; /* not increasing */
    CHECK(lev_vehicle_check(&v2, "", &err) == LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "thermal.r_factor");
    v2 = veh;
    v2.capacity_factor_T.y[0] = -0.1;
    CHECK(lev_vehicle_check(&v2, "", &err) == LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "thermal.capacity_factor");
    v2 = veh;
    v2.peukert_exponent = 0.9;
    CHECK(lev_vehicle_check(&v2, "", &err) == LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "thermal.peukert_exponent");

    lev_run_options o;
    lev_run_options_default(&o);
    o.battery_temp0_C = -61.0;
    lev_cycle c;
    CHECK(lev_cycle_builtin("ECE15", 1.0, &c, &err) == LEV_OK);
    lev_summary s;
    CHECK(lev_run(&model, &c, &o, NULL, &s, &err) == LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "battery_temp0_C");
    c.ambient_C = calloc(c.n, sizeof *c.ambient_C);
    c.ambient_C[50] = 200.0;
    o.battery_temp0_C = NAN;
    CHECK(lev_run(&model, &c, &o, NULL, &s, &err) == LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "sample 51: ambient 200");
    /* -40 °C: beyond the tables (from -20 °C), counted, still a result */
    for (size_t i = 0; i < c.n; i++)
        c.ambient_C[i] = -40.0;
    CHECK(lev_run(&model, &c, &o, NULL, &s, &err) == LEV_OK);
    CHECK(s.n_temp_outside == s.steps);
    lev_cycle_free(&c);
}

/* a logged auxiliary power replaces aux.power_W and the climate load */
static void test_logged_aux(void)
{
    lev_error err;
    lev_cycle c;
    CHECK(lev_cycle_builtin("ECE15", 1.0, &c, &err) == LEV_OK);
    lev_run_options o;
    lev_run_options_default(&o);
    lev_summary a, b;
    lev_vehicle_default(&veh);
    veh.aux_power_W = 1000.0;
    CHECK(lev_model_init(&model, &veh, &err) == LEV_OK);
    CHECK(lev_run(&model, &c, &o, NULL, &a, &err) == LEV_OK);
    c.aux_W = malloc(c.n * sizeof *c.aux_W);
    for (size_t i = 0; i < c.n; i++)
        c.aux_W[i] = 1000.0;
    lev_vehicle_default(&veh); /* aux 200 W, replaced by the log's */
    CHECK(lev_model_init(&model, &veh, &err) == LEV_OK);
    CHECK(lev_run(&model, &c, &o, NULL, &b, &err) == LEV_OK);
    CHECK(a.soc_final == b.soc_final);
    CHECK(a.e_aux_J == b.e_aux_J);
    /* with the thermal model in the cold and a heater: no climate load on
     * top of what was measured */
    CHECK(lev_vehicle_preset("changchun", &veh, &err) == LEV_OK);
    veh.thermal = 1;
    veh.ambient_C = -5.0;
    veh.heating_WpK = 150.0; /* 150 W/K x 24 K below 19 °C: 3600 W */
    CHECK(lev_model_init(&model, &veh, &err) == LEV_OK);
    CHECK(lev_run(&model, &c, &o, NULL, &b, &err) == LEV_OK);
    CHECK_NEAR(b.e_climate_J, 0.0, 0.0);
    CHECK_NEAR(b.e_aux_J, 1000.0 * b.duration_s, 1e-6);
    /* aux.logged_adds: the logged power on top of the preset's 430 W and
     * the climate load, all on the DC bus */
    veh.aux_logged_adds = 1;
    veh.aux_driving_W = 0.0; /* the moving loads: tests/test_model.c */
    CHECK(lev_model_init(&model, &veh, &err) == LEV_OK);
    CHECK(lev_run(&model, &c, &o, steps, &b, &err) == LEV_OK);
    CHECK_NEAR(b.e_climate_J, 3600.0 * b.duration_s, 1e-6);
    CHECK_NEAR(b.e_aux_J, (430.0 + 3600.0 + 1000.0) * b.duration_s, 1e-6);
    CHECK_NEAR(steps[20].p_aux_W, 430.0 + 3600.0 + 1000.0, 1e-9);
    CHECK(fabs(b.audit_residual_pct) < 1e-9);
    veh.aux_logged_adds = 0;
    c.aux_W[7] = -1.0;
    CHECK(lev_run(&model, &c, &o, NULL, &b, &err) == LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "sample 8: auxiliary power -1 W");
    lev_cycle_free(&c);
}

/* The step reads the pack's tables through the model's prepared axes:
 * the OCV and R it uses must be lev_battery_at's, bit for bit, with the
 * 1-D temperature tables of the default and with 2-D OCV(SOC, T) and
 * R(SOC, T) on uneven axes, at SOCs and temperatures on and between the
 * nodes and beyond the axes. */
static void test_prepared_tables(void)
{
    static lev_vehicle v;
    lev_vehicle_default(&v);
    v.thermal = 1;
    for (int two_d = 0; two_d < 2; two_d++) {
        if (two_d) {
            const double soc[] = {0.0, 0.1, 0.35, 0.8, 1.0};
            const double t[] = {-20.0, -3.5, 10.0, 45.0};
            v.battery_ocv_T.nx = v.battery_r_T.nx = 5;
            v.battery_ocv_T.ny = v.battery_r_T.ny = 4;
            for (int i = 0; i < 5; i++)
                for (int j = 0; j < 4; j++) {
                    v.battery_ocv_T.x[i] = v.battery_r_T.x[i] = soc[i];
                    v.battery_ocv_T.y[j] = v.battery_r_T.y[j] = t[j];
                    v.battery_ocv_T.z[i * 4 + j] = 66.0 + 10.0 * soc[i] + 0.03 * t[j];
                    v.battery_r_T.z[i * 4 + j] = 0.03 + 0.02 * (1.0 - soc[i]) +
                                                 0.0004 * (45.0 - t[j]);
                }
        }
        lev_model *m = malloc(sizeof *m);
        lev_error err;
        CHECK(m && lev_model_init(m, &v, &err) == LEV_OK);
        long same = 0, tried = 0;
        for (int a = 0; a <= 40; a++) {
            for (int b = 0; b <= 50; b++) {
                double soc = a == 40 ? 1.0 : 0.025 * a + (a % 3 ? 0.0031 : 0.0);
                double temp = -35.0 + 1.7 * b + (b % 4 == 0 ? 0.0 : 0.013);
                if (soc <= v.soc_min)
                    continue;
                lev_state st;
                lev_state_init(m, &st, soc);
                st.battery_temp_C = temp;
                lev_step out;
                lev_step_advance_env(m, &st, 0.0, 0.0, 20.0, NAN, 1.0, &out);
                double ocv, r, cf;
                int o;
                lev_battery_at(&v, soc, temp, &ocv, &r, &cf, &o);
                tried++;
                same += out.ocv_V == ocv && out.r_ohm == r &&
                        ((out.flags & LEV_F_TEMP_OUTSIDE) != 0) >= (o != 0);
            }
        }
        CHECK_(same == tried && tried > 1500, "%s tables: %ld of %ld the same",
               two_d ? "2-D" : "1-D", same, tried);
        free(m);
    }
    /* an uneven axis whose nodes all start a bucket (range 80 over 128
     * buckets): just below each node the bucket's product rounds into the
     * node's bucket, and the lookup must step back */
    {
        static const double T8[8] = {-20, -10, 0, 10, 20, 45, 55, 60};
        static const double F8[8] = {1.9, 1.6, 1.35, 1.15, 1.0, 0.8, 0.75, 0.7};
        lev_vehicle_default(&v);
        v.thermal = 1;
        v.r_factor_T.n = 8;
        for (int k = 0; k < 8; k++) {
            v.r_factor_T.x[k] = T8[k];
            v.r_factor_T.y[k] = F8[k];
        }
        lev_model *m = malloc(sizeof *m);
        lev_error err;
        CHECK(m && lev_model_init(m, &v, &err) == LEV_OK);
        int same = 0, tried = 0;
        for (int k = 1; k < 8; k++)
            for (int d = 0; d < 3; d++) {
                double temp = T8[k];
                for (int s = 0; s <= d; s++)
                    temp = nextafter(temp, -1e9);
                lev_state st;
                lev_state_init(m, &st, 0.8);
                st.battery_temp_C = temp;
                lev_step out;
                lev_step_advance_env(m, &st, 0.0, 0.0, 20.0, NAN, 1.0, &out);
                double ocv, r, cf;
                int o;
                lev_battery_at(&v, 0.8, temp, &ocv, &r, &cf, &o);
                tried++;
                same += out.r_ohm == r;
            }
        CHECK_(same == tried, "just below the nodes: %d of %d the same", same, tried);
        free(m);
    }
}

int main(void)
{
    test_prepared_tables();
    test_logged_aux();
    test_off_is_core();
    test_flat_is_core();
    test_directions();
    test_heat_balance();
    test_peukert();
    test_climate();
    test_range();
    test_bad();
    return CHECK_DONE();
}
