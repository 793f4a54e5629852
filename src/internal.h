/* Internal helpers shared by the library's source files. */
#ifndef LEVSIM_INTERNAL_H
#define LEVSIM_INTERNAL_H

#include "levsim/levsim.h"

#if defined(__GNUC__)
#define LEV_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define LEV_PRINTF(a, b)
#endif

/* Fills err (when not NULL) with file, line, field and a formatted message
 * "file:line: field: text" and returns status. */
int lev_fail(lev_error *err, int status, const char *file, int line,
             const char *field, const char *fmt, ...) LEV_PRINTF(6, 7);

/* Below this distance a per-km figure is reported as 0: a subnormal
 * distance would turn it into infinity (1 mm). */
#define LEV_MIN_DISTANCE_M 1e-3

/* Text [s, s + len) as a double, whatever the C locale: 0, or 1 (not a
 * decimal number: [+-] digits [. digits] [e [+-] digits], digits on one
 * side of the point at least), 2 (NaN), 3 (infinity or beyond a double's
 * range).  The value is strtod's, bit for bit (format.c). */
int lev_scan_double(const char *s, size_t len, double *x);

/* The SOC at which OCV(soc) - i R(soc) = u (terminal voltage with current
 * i, discharge > 0), by bisection (validate.c).  When u lies beyond what
 * the OCV table gives, -1 (below) or +1 (above) in *outside and the SOC is
 * 0 or 1; the table's ends at i in *u_lo, *u_hi. */
double lev_soc_from_voltage(const lev_vehicle *veh, double u, double i,
                            int *outside, double *u_lo, double *u_hi);

/* Reads a whole file into a NUL-terminated malloc'd buffer. */
int lev_read_file(const char *path, char **text, size_t *len, lev_error *err);

/* The LEV_E_INVALID of lev_step_advance_env on sample i of cycle c, said:
 * the logged aux, the ambient, else the speed or grade. */
int lev_fail_sample(lev_error *err, const lev_cycle *c, size_t i, double grade,
                    double ambient_C);
/* lev_table2_eval's interpolation on (xc, yc), clamped to the axes, in
 * cells i and j (the model's prepared lookups share it, bit for bit). */
double lev_table2_interp(const lev_table2 *t, double xc, double yc, int i, int j);

/* The same from the sample's values (aux_W NAN: none logged). */
int lev_fail_values(lev_error *err, const char *name, size_t i, double speed_mps,
                    double grade, double ambient_C, double aux_W);

/* 1 when speed v at sample i lies outside the band [min - dv, max + dv]
 * of the cycle over [t_i - dt_tol, t_i + dt_tol]. */
int lev_outside_band(const lev_cycle *c, size_t i, double v, double dv,
                     double dt_tol);

#endif

/* lev_model.abi_stamp of a model lev_model_init prepared. */
#define LEV_ABI_STAMP (0x4C455600u | LEV_ABI_VERSION)

/* Every number of v within the range of its vehicle-file key (the key
 * table of vehicle_keys.c); used by lev_vehicle_check. */
int lev_vehicle_check_keys(const lev_vehicle *v, const char *file,
                           lev_error *err);

/* Builders used by the defaults and by the vehicle file when a user gives
 * the ratings but not the curves. */

/* Rebuilds v->motor_peak_torque from motor_peak_torque_Nm, motor_peak_power_W
 * and motor_max_speed_radps: constant torque to the base speed
 * P_peak / T_peak, constant power above it, up to the maximum speed. */
void lev_build_motor_curve(lev_vehicle *v);

/* Rebuilds v->battery_ocv and v->battery_r for a pack of `units` series
 * units, scaling the default lead-acid shapes so that OCV(1) = units *
 * unit_ocv_V and R(1) = units * unit_r_ohm. */
void lev_build_battery_tables(lev_vehicle *v, int units, double unit_ocv_V,
                              double unit_r_ohm);

/* Rebuilds the battery tables for a Li-ion (NMC) pack of `cells` in
 * series with resistance r_pack_ohm at full charge (docs/presets.md). */
void lev_build_li_ion_tables(lev_vehicle *v, int cells, double capacity_Ah,
                             double r_pack_ohm);

/* Rebuilds v->motor_eff from the default loss model scaled to the motor's
 * ratings (see docs/model.md). */
void lev_build_motor_eff_map(lev_vehicle *v);

/* The PMSM loss model of lev_vehicle (motor_loss_*) at torque T and speed
 * w, with w_base = peak power / peak torque; W, the same in motoring and
 * generating. */
double lev_pmsm_loss_W(const lev_vehicle *v, double torque_Nm,
                       double omega_radps, double w_base);

/* Rebuilds v->cvt_map from the default ratio schedule for the vehicle's
 * ratio range and motor speed range. */
void lev_build_cvt_map(lev_vehicle *v);

/* Table lookup on the index of the interval holding x: returns i with
 * x[i] <= x < x[i+1], clamped to [0, n-2]. */
int lev_axis_index(const double *axis, int n, double x);
