/* A log from simulated steps, recorded the way a vehicle would: a speed
 * sensor of finite resolution, a noisy motor speed with a few outliers.
 * Used for the round trip of the CVT identification (the shared logs have
 * no motor speed).  The noise comes from a generator whose state lives on
 * the stack: reproducible from the seed, no global state. */
#include "log_internal.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

void lev_log_synth_options_default(lev_log_synth_options *o)
{
    memset(o, 0, sizeof *o);
    o->speed_step_kmh = 1.0;
    o->rpm_noise_sd = 20.0;
    o->outlier_share = 0.005;
    o->outlier_factor_min = 1.6;
    o->outlier_factor_max = 2.2;
    o->seed = 1;
}

/* splitmix64 */
static uint64_t next_u64(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* uniform in (0, 1] */
static double next_unit(uint64_t *s)
{
    return ((double)(next_u64(s) >> 11) + 1.0) * (1.0 / 9007199254740992.0);
}

static double next_gauss(uint64_t *s)
{
    double u1 = next_unit(s), u2 = next_unit(s);
    return sqrt(-2.0 * log(u1)) * cos(2.0 * LEV_PI * u2);
}

int lev_log_from_steps(const lev_step *steps, size_t n,
                       const lev_log_synth_options *o_in, lev_log *out,
                       size_t *n_outliers, lev_error *err)
{
    if (n_outliers)
        *n_outliers = 0;
    if (!steps || !out)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_log_from_steps: steps and a log are needed");
    lev_log_synth_options o;
    if (o_in)
        o = *o_in;
    else
        lev_log_synth_options_default(&o);
    if (!isfinite(o.speed_step_kmh) || o.speed_step_kmh < 0.0)
        return lev_fail(err, LEV_E_INVALID, "", 0, "speed_step_kmh",
                        "%g is not a valid resolution", o.speed_step_kmh);
    if (!isfinite(o.rpm_noise_sd) || o.rpm_noise_sd < 0.0)
        return lev_fail(err, LEV_E_INVALID, "", 0, "rpm_noise_sd",
                        "%g is not a valid noise", o.rpm_noise_sd);
    if (!(o.outlier_share >= 0.0 && o.outlier_share <= 1.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, "outlier_share",
                        "%g is not a share in 0..1", o.outlier_share);
    if (!(o.outlier_factor_min > 0.0) ||
        !(o.outlier_factor_max >= o.outlier_factor_min) ||
        !isfinite(o.outlier_factor_max))
        return lev_fail(err, LEV_E_INVALID, "", 0, "outlier_factor",
                        "factors %g .. %g are not valid", o.outlier_factor_min,
                        o.outlier_factor_max);
    unsigned mask = LEV_QBIT(LEV_LOG_SPEED) | LEV_QBIT(LEV_LOG_MOTOR) |
                    LEV_QBIT(LEV_LOG_SOC) | LEV_QBIT(LEV_LOG_CURRENT) |
                    LEV_QBIT(LEV_LOG_VOLTAGE);
    int rc = lev_log_alloc(out, n, mask, err);
    if (rc)
        return rc;
    snprintf(out->name, sizeof out->name, "simulated");
    snprintf(out->column[LEV_LOG_TIME], LEV_LOG_NAME_MAX, "time_s");
    snprintf(out->column[LEV_LOG_SPEED], LEV_LOG_NAME_MAX, "speed_kmh");
    snprintf(out->column[LEV_LOG_MOTOR], LEV_LOG_NAME_MAX, "motor_rpm");
    snprintf(out->column[LEV_LOG_SOC], LEV_LOG_NAME_MAX, "soc_pct");
    snprintf(out->column[LEV_LOG_CURRENT], LEV_LOG_NAME_MAX, "current_A");
    snprintf(out->column[LEV_LOG_VOLTAGE], LEV_LOG_NAME_MAX, "voltage_V");
    out->unit[LEV_LOG_SPEED] = LEV_UNIT_KMH;
    out->unit[LEV_LOG_MOTOR] = LEV_UNIT_RPM;
    out->unit[LEV_LOG_SOC] = LEV_UNIT_PCT;
    uint64_t state = o.seed;
    const double rpm_per_radps = 60.0 / (2.0 * LEV_PI);
    size_t outliers = 0;
    for (size_t i = 0; i < n; i++) {
        const lev_step *s = &steps[i];
        double kmh = s->speed_mps * LEV_KMH_PER_MPS;
        if (o.speed_step_kmh > 0.0)
            kmh = floor(kmh / o.speed_step_kmh + 0.5) * o.speed_step_kmh;
        double rpm = s->omega_motor_radps * rpm_per_radps;
        /* the draws happen on every row so that a row's noise does not
         * depend on the rows before being moving or not */
        double noise = next_gauss(&state) * o.rpm_noise_sd;
        double pick = next_unit(&state);
        double fac = o.outlier_factor_min +
                     (o.outlier_factor_max - o.outlier_factor_min) *
                         next_unit(&state);
        if (rpm > 0.0) {
            rpm += noise;
            if (pick <= o.outlier_share) {
                rpm *= fac;
                outliers++;
            }
            if (rpm < 0.0)
                rpm = 0.0;
        }
        out->q[LEV_LOG_TIME][i] = s->time_s;
        out->q[LEV_LOG_SPEED][i] = kmh / LEV_KMH_PER_MPS;
        out->q[LEV_LOG_MOTOR][i] = rpm / rpm_per_radps;
        out->q[LEV_LOG_SOC][i] = s->soc;
        out->q[LEV_LOG_CURRENT][i] = s->current_A;
        out->q[LEV_LOG_VOLTAGE][i] = s->voltage_V;
    }
    if (n_outliers)
        *n_outliers = outliers;
    return LEV_OK;
}
