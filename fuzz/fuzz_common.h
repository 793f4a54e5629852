/* Shared helpers of the fuzz targets (fuzz/fuzz_*.c).
 *
 * Each target defines LLVMFuzzerTestOneInput.  Built with clang and
 * -fsanitize=fuzzer it is a libFuzzer binary; built with fuzz/replay.c
 * (any compiler) it runs the files it is given once each, which is how
 * ctest replays the corpus and the crash reproducers.
 *
 * A target checks more than "does not crash": whatever a reader accepts
 * must satisfy the reader's documented guarantees (finite values, increasing
 * axes, ...) and must run through the model without a NaN or an infinity;
 * whatever it refuses must come back with a status code and a message.  A
 * broken guarantee calls fuzz_fail(), which prints what broke and aborts, so
 * libFuzzer records the input as a crash. */
#ifndef LEVSIM_FUZZ_COMMON_H
#define LEVSIM_FUZZ_COMMON_H

#include "levsim/levsim.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Largest input a target looks at: the readers are line oriented and the
 * interesting structure is small; bigger inputs only slow the search. */
#define FUZZ_MAX_INPUT 65536

static inline void fuzz_fail(const char *what, const char *detail)
{
    fprintf(stderr, "levsim fuzz: broken guarantee: %s%s%s\n", what,
            detail && *detail ? ": " : "", detail ? detail : "");
    abort();
}

#define FUZZ_ASSERT(cond, detail)                                             \
    do {                                                                      \
        if (!(cond))                                                          \
            fuzz_fail(#cond, (detail));                                       \
    } while (0)

/* A NUL-terminated copy of the input (the readers take C strings; a NUL
 * inside the input simply ends the text, as lev_read_file would refuse
 * it).  The caller frees. */
static inline char *fuzz_text(const uint8_t *data, size_t size)
{
    char *s = malloc(size + 1);
    if (!s)
        abort();
    if (size)
        memcpy(s, data, size);
    s[size] = '\0';
    return s;
}

/* The known status codes. */
static inline int fuzz_status_ok(int st)
{
    return st >= LEV_OK && st <= LEV_E_RANGE;
}

/* A refusal must say something, and the report must be NUL-terminated. */
static inline void fuzz_check_error(int st, const lev_error *err)
{
    FUZZ_ASSERT(fuzz_status_ok(st), "unknown status code");
    FUZZ_ASSERT(memchr(err->message, '\0', sizeof err->message) != NULL,
                "message not terminated");
    FUZZ_ASSERT(memchr(err->file, '\0', sizeof err->file) != NULL,
                "file not terminated");
    FUZZ_ASSERT(memchr(err->field, '\0', sizeof err->field) != NULL,
                "field not terminated");
    FUZZ_ASSERT(err->message[0] != '\0', "error without a message");
    FUZZ_ASSERT(err->line >= 0, "negative line");
}

/* Every number of a step is finite. */
static inline void fuzz_check_step(const lev_step *s, const char *what)
{
    const double v[] = {
        s->time_s, s->distance_m, s->speed_target_mps, s->speed_mps,
        s->accel_mps2, s->grade_rad, s->f_roll_N, s->f_grade_N, s->f_aero_N,
        s->f_inertia_N, s->f_total_N, s->p_wheel_W, s->omega_wheel_radps,
        s->omega_fd_radps, s->omega_motor_radps, s->torque_wheel_Nm,
        s->torque_fd_Nm, s->ratio_gearbox, s->eff_gearbox, s->torque_req_Nm,
        s->torque_peak_Nm, s->torque_motor_Nm, s->torque_friction_Nm,
        s->f_friction_N, s->p_motor_mech_W, s->eff_motor, s->p_motor_elec_W,
        s->p_aux_W, s->p_battery_W, s->p_battery_max_W, s->ocv_V, s->r_ohm,
        s->current_A, s->voltage_V, s->soc, s->loss_driveline_W,
        s->loss_motor_W, s->loss_inverter_W, s->loss_battery_W,
        s->loss_friction_W, s->peak_timer_s, s->ambient_C, s->battery_temp_C,
        s->p_climate_W, s->heat_to_env_W, s->current_soc_A};
    for (size_t k = 0; k < sizeof v / sizeof *v; k++) {
        if (!isfinite(v[k])) {
            char buf[96];
            snprintf(buf, sizeof buf, "%s: step quantity %zu is %g", what, k,
                     v[k]);
            fuzz_fail("finite step output", buf);
        }
    }
}

/* Known problems outside the readers (in the model files, which this work
 * does not change; fuzz/README.md lists them): while fuzzing they are
 * tolerated, so that the search goes on past them; with LEVSIM_FUZZ_STRICT
 * set in the environment they fail like any other broken guarantee (ctest
 * runs the reproducers of fuzz/open/ that way, expecting the failure). */
static inline int fuzz_tolerate(const char *id)
{
    static int strict = -1;
    if (strict < 0)
        strict = getenv("LEVSIM_FUZZ_STRICT") != NULL;
    if (strict) {
        fprintf(stderr, "levsim fuzz: known open problem: %s\n", id);
        return 0;
    }
    return 1;
}

/* Every number of a summary is finite. */
static inline void fuzz_check_summary(const lev_summary *s, const char *what)
{
    const double v[] = {
        s->duration_s, s->distance_m, s->distance_target_m, s->e_wheel_pos_J,
        s->e_wheel_neg_J, s->e_motor_mech_pos_J, s->e_motor_mech_neg_J,
        s->e_motor_elec_pos_J, s->e_motor_elec_neg_J, s->e_battery_J,
        s->e_battery_pos_J, s->e_battery_neg_J, s->e_battery_chem_J,
        s->e_aux_J, s->loss_driveline_J, s->loss_motor_J, s->loss_inverter_J,
        s->loss_battery_J, s->loss_friction_J, s->audit_residual_J,
        s->audit_residual_pct, s->charge_Ah, s->soc0, s->soc_final,
        s->delta_soc, s->battery_Wh_per_km, s->p_wheel_peak_W,
        s->p_motor_mech_peak_W, s->p_battery_peak_W, s->p_battery_min_W,
        s->current_peak_A, s->omega_motor_peak_radps, s->ratio_mean,
        s->eff_motor_mean, s->speed_deficit_max_mps, s->speed_deficit_mean_mps,
        s->time_outside_band_s, s->distance_deficit_m, s->derate_time_s,
        s->depleted_time_s, s->charge_soc_Ah, s->charge_residual_Ah,
        s->e_climate_J, s->ambient_mean_C, s->battery_temp_start_C,
        s->battery_temp_end_C, s->battery_temp_min_C, s->battery_temp_max_C};
    for (size_t k = 0; k < sizeof v / sizeof *v; k++) {
        if (!isfinite(v[k])) {
            char buf[96];
            snprintf(buf, sizeof buf, "%s: summary quantity %zu is %g", what,
                     k, v[k]);
            fuzz_fail("finite summary", buf);
        }
    }
}

/* Runs vehicle v over cycle c (at most max_steps samples of it) and checks
 * that the model takes both (lev_model_init and lev_run succeed, or the
 * battery runs out) and that every step and the summary are finite.
 * Returns the run's status.
 * Uses static storage: the model and the steps are large. */
static inline int fuzz_run_model(const lev_vehicle *v, const lev_cycle *c,
                          size_t max_steps, const char *what)
{
    static lev_model model;
    static lev_step steps[4096];
    lev_error err;
    lev_error_clear(&err);
    /* what a reader accepted, the model must take */
    int st = lev_model_init(&model, v, &err);
    FUZZ_ASSERT(st == LEV_OK, err.message);
    lev_cycle part = *c;
    if (max_steps > sizeof steps / sizeof *steps)
        max_steps = sizeof steps / sizeof *steps;
    if (part.n > max_steps)
        part.n = max_steps;
    lev_run_options o;
    lev_run_options_default(&o);
    o.stop_on_depletion = 0; /* run past the floor: more states to check */
    lev_summary sum;
    st = lev_run(&model, &part, &o, steps, &sum, &err);
    FUZZ_ASSERT(st == LEV_OK || st == LEV_E_DEPLETED, err.message);
    for (size_t i = 0; i < sum.steps; i++)
        fuzz_check_step(&steps[i], what);
    fuzz_check_summary(&sum, what);
    return st;
}

#endif
