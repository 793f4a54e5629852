/* Whole runs on the built-in cycles: trace following, the energy audit on
 * every cycle, the thesis's ECE-15 observations, and golden summaries. */
#include "check.h"
#include "levsim/levsim.h"

#include <stddef.h>
#include <stdlib.h>
#include <string.h>

static lev_model model;

static lev_step *run_cycle(const char *preset, const char *cycle,
                           lev_cycle *c, lev_summary *s)
{
    lev_vehicle v;
    lev_error err;
    CHECK_INT(lev_vehicle_preset(preset, &v, &err), LEV_OK);
    CHECK_INT(lev_model_init(&model, &v, &err), LEV_OK);
    CHECK_INT(lev_cycle_builtin(cycle, 1.0, c, &err), LEV_OK);
    lev_step *steps = calloc(c->n, sizeof *steps);
    CHECK(steps != NULL);
    int rc = lev_run(&model, c, NULL, steps, s, &err);
    CHECK_INT(rc, LEV_OK);
    return steps;
}

static void ece_followed_exactly(void)
{
    lev_cycle c = {0};
    lev_summary s;
    lev_step *st = run_cycle("quadricycle", "ECE15", &c, &s);
    for (size_t i = 0; i < c.n; i++)
        CHECK(st[i].speed_mps == c.speed_mps[i]);
    CHECK_INT(s.n_trace_miss, 0);
    CHECK_NEAR(s.time_outside_band_s, 0.0, 0.0);
    CHECK_NEAR(s.distance_m, lev_cycle_distance_m(&c), 1e-9);
    /* SOC falls whenever the battery delivers power, rises when it takes */
    for (size_t i = 1; i < c.n; i++) {
        if (st[i].p_battery_W > 0.0)
            CHECK(st[i].soc < st[i - 1].soc);
        if (st[i].p_battery_W < 0.0)
            CHECK(st[i].soc > st[i - 1].soc);
    }
    free(st);
    lev_cycle_free(&c);
}

static void eudc_not_followed_above_50(void)
{
    lev_cycle c = {0};
    lev_summary s;
    lev_step *st = run_cycle("quadricycle", "EUDC", &c, &s);
    double vmax = 0.0;
    size_t first_above = c.n;
    for (size_t i = 0; i < c.n; i++) {
        vmax = fmax(vmax, st[i].speed_mps);
        if (first_above == c.n && c.speed_mps[i] > 50.0 / 3.6)
            first_above = i;
        if (c.speed_mps[i] > 52.0 / 3.6)
            CHECK(st[i].flags & LEV_F_TRACE_MISS);
    }
    CHECK(first_above < c.n);
    /* up to 50 km/h the cycle is followed exactly */
    for (size_t i = 0; i < first_above; i++)
        CHECK(st[i].speed_mps == c.speed_mps[i]);
    CHECK(vmax <= 50.0 / 3.6 * (1.0 + 1e-9));
    CHECK(vmax > 49.9 / 3.6);
    CHECK_NEAR(s.speed_deficit_max_mps * 3.6, 70.0, 0.01); /* 120 - 50 */
    CHECK(s.time_outside_band_s > 200.0);
    CHECK(s.distance_deficit_m > 1500.0);
    CHECK(s.n_speed_limit > 0);
    /* the governor binds, not the motor's torque */
    CHECK_INT(s.n_torque_limit, 0);
    CHECK_NEAR(s.charge_residual_Ah, 0.0, 1e-9);
    CHECK(fabs(s.mech_residual_J) < 1e-6 * s.e_wheel_pos_J);
    free(st);
    lev_cycle_free(&c);
}

static void audit_on_every_builtin_cycle(void)
{
    const char *const *names = lev_cycle_builtin_names();
    int count = 0;
    for (const char *const *n = names; *n; n++) {
        for (int p = 0; p < 2; p++) {
            lev_cycle c = {0};
            lev_summary s;
            lev_step *st = run_cycle(p ? "quadricycle-initial" : "quadricycle", *n, &c, &s);
            /* The audit closes analytically; what remains is rounding
             * (~1e-13 %).  1e-6 % is far above rounding and far below any
             * missing loss term (the smallest, friction on a gentle cycle,
             * is > 0.01 % of the throughput). */
            CHECK_(fabs(s.audit_residual_pct) < 1e-6, "%s: audit residual %g %%",
                   *n, s.audit_residual_pct);
            CHECK(s.e_battery_chem_J > 0.0);
            /* the charge and kinetic-energy closures */
            CHECK_(fabs(s.charge_residual_Ah) < 1e-9, "%s: charge %g Ah", *n,
                   s.charge_residual_Ah);
            CHECK_(fabs(s.mech_residual_J) < 1e-9 * s.e_wheel_pos_J + 1e-6,
                   "%s: kinetic %g J", *n, s.mech_residual_J);
            /* every loss is non-negative, step by step */
            for (size_t i = 0; i < s.steps; i++) {
                CHECK(st[i].loss_driveline_W >= 0.0 && st[i].loss_motor_W >= 0.0 &&
                      st[i].loss_inverter_W >= 0.0 && st[i].loss_battery_W >= 0.0 &&
                      st[i].loss_friction_W >= -1e-9);
                CHECK(isfinite(st[i].soc) && isfinite(st[i].current_A));
            }
            free(st);
            lev_cycle_free(&c);
        }
        count++;
    }
    CHECK(count >= 18);
}

static void thesis_ece_observations(void)
{
    /* Section 3.3.1 runs ECE with the table 3.2 parameters: the CVT varies
     * around a mean of 3.4, the motor stays below 5000 rpm and works at
     * efficiencies above 65 %. */
    lev_cycle c = {0};
    lev_summary s;
    lev_step *st = run_cycle("quadricycle-initial", "ECE15", &c, &s);
    CHECK_NEAR(s.ratio_mean, 3.4, 0.1);
    CHECK(s.omega_motor_peak_radps * 30.0 / 3.14159265358979 < 5000.0);
    CHECK(s.eff_motor_mean > 0.80);
    /* every working point of the cycle */
    for (size_t i = 0; i < c.n; i++)
        if (fabs(st[i].p_motor_mech_W) > 0.0)
            CHECK_(st[i].eff_motor > 0.65, "t=%zu eta_m %g", i, st[i].eff_motor);
    /* and the map spans the 0.3 to 0.9 range of table 3.2 */
    lev_vehicle v;
    lev_vehicle_default(&v);
    double lo = 1.0, hi = 0.0;
    for (int i = 0; i < v.motor_eff.nx * v.motor_eff.ny; i++) {
        lo = fmin(lo, v.motor_eff.z[i]);
        hi = fmax(hi, v.motor_eff.z[i]);
    }
    CHECK_NEAR(lo, 0.30, 1e-12);
    CHECK_NEAR(hi, 0.90, 1e-12); /* at most table 3.2's 0.9, and reaching it */
    free(st);
    lev_cycle_free(&c);
}

/* Golden summaries of the default vehicle.  Regenerate after an intended
 * model change with: build/levsim run --cycle NAME --json out.json.
 * Tolerance 1e-6 relative: compiler and libm differences move these by
 * < 1e-12, the speed search's 1e-9 m/s tolerance by ~1e-9; any change of a
 * model parameter by 0.1 % moves them by more than 1e-4. */
typedef struct {
    const char *cycle;
    double distance_m, wh_per_km, delta_soc, charge_Ah, outside_s;
} golden;

static void golden_summaries(void)
{
    static const golden G[] = {
        /* (table 3.2's limits kept since 2026-12-18, the efficiency map
         * within 0.9 and the motor within its 12 kW peak: +0.010 % and
         * +0.004 % Wh/km) */
        {"ECE15", 1014.58333333, 90.2179704276, 0.00943157909118, 1.32042107276, 0.0},
        {"WMTC_PART1_REDUCED", 3915.80992708, 94.7297051049, 0.0389025281141,
         5.44635393598, 6.0},
    };
    for (size_t k = 0; k < sizeof G / sizeof *G; k++) {
        lev_cycle c = {0};
        lev_summary s;
        lev_step *st = run_cycle("quadricycle", G[k].cycle, &c, &s);
        CHECK_REL(s.distance_m, G[k].distance_m, 1e-6);
        CHECK_REL(s.battery_Wh_per_km, G[k].wh_per_km, 1e-6);
        CHECK_REL(s.delta_soc, G[k].delta_soc, 1e-6);
        CHECK_REL(s.charge_Ah, G[k].charge_Ah, 1e-6);
        CHECK_NEAR(s.time_outside_band_s, G[k].outside_s, 0.0);
        free(st);
        lev_cycle_free(&c);
    }
}

/* The thesis evaluates the road load at the step's end speed: with the
 * backward-difference acceleration that overstates the inertia energy by
 * M (dv)^2 / 2 per step, so the result depends on the step.  The mean-speed
 * option integrates the kinetic energy exactly and converges. */
static double wh_per_km(const char *speed_point, double dt)
{
    lev_vehicle v;
    lev_vehicle_default(&v);
    char set[64];
    snprintf(set, sizeof set, "model.speed_point=%s", speed_point);
    CHECK_INT(lev_vehicle_set(&v, set, NULL), LEV_OK);
    lev_cycle c = {0};
    lev_summary s;
    CHECK_INT(lev_model_init(&model, &v, NULL), LEV_OK);
    CHECK_INT(lev_cycle_builtin("ECE15", dt, &c, NULL), LEV_OK);
    CHECK_INT(lev_run(&model, &c, NULL, NULL, &s, NULL), LEV_OK);
    CHECK(fabs(s.audit_residual_pct) < 1e-6);
    CHECK_NEAR(s.distance_m, 1014.58, 0.01); /* both integrate the trace */
    lev_cycle_free(&c);
    return s.battery_Wh_per_km;
}

static void speed_point_and_step_size(void)
{
    double end1 = wh_per_km("end", 1.0), end002 = wh_per_km("end", 0.02);
    double mid1 = wh_per_km("mid", 1.0), mid01 = wh_per_km("mid", 0.1);
    CHECK(end1 / end002 - 1.0 > 0.05); /* the thesis form's step bias: 5.7 % */
    CHECK(fabs(mid1 / mid01 - 1.0) < 0.001); /* 0.07 % */
    /* both converge to one value (0.12 % apart at 0.02 s, 1st order) */
    CHECK(fabs(end002 / mid01 - 1.0) < 0.002);
}

/* lev_run_stream hands over exactly lev_run's steps, in order, and the
 * same summary, on every preset (depletion included). */
typedef struct stream_ctx {
    const lev_step *ref;
    size_t next, mismatches;
} stream_ctx;

static void stream_check(void *user, size_t index, const lev_step *s)
{
    stream_ctx *c = user;
    if (index != c->next || memcmp(s, &c->ref[index], offsetof(lev_step, flags) +
                                   sizeof s->flags) != 0)
        c->mismatches++;
    c->next++;
}

static void stream_equals_run(void)
{
    const char *const *names = lev_vehicle_preset_names();
    for (int k = 0; names[k]; k++) {
        lev_vehicle *v = malloc(sizeof *v);
        lev_model *m = malloc(sizeof *m);
        lev_error err;
        lev_cycle c;
        CHECK(lev_vehicle_preset(names[k], v, &err) == LEV_OK);
        CHECK(lev_model_init(m, v, &err) == LEV_OK);
        CHECK(lev_cycle_builtin("WLTC_CLASS1", 1.0, &c, &err) == LEV_OK);
        for (int depl = 0; depl < 2; depl++) {
            lev_run_options o;
            lev_run_options_default(&o);
            if (depl)
                o.soc0 = v->soc_min + 0.01;
            lev_step *steps = calloc(c.n, sizeof *steps);
            lev_summary a, b;
            int sa = lev_run(m, &c, &o, steps, &a, &err);
            stream_ctx ctx = {steps, 0, 0};
            int sb = lev_run_stream(m, &c, &o, stream_check, &ctx, &b, &err);
            CHECK(sa == sb);
            CHECK(ctx.next == a.steps && ctx.mismatches == 0);
            CHECK(memcmp(&a, &b, sizeof a) == 0);
            if (depl)
                CHECK(a.depleted == 1 && a.steps < c.n);
            free(steps);
        }
        lev_cycle_free(&c);
        free(v);
        free(m);
    }
}

int main(void)
{
    ece_followed_exactly();
    eudc_not_followed_above_50();
    audit_on_every_builtin_cycle();
    thesis_ece_observations();
    golden_summaries();
    speed_point_and_step_size();
    stream_equals_run();
    return CHECK_DONE();
}
