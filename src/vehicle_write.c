/* The vehicle-file writer: a lev_vehicle given back as a complete vehicle
 * file (lev_vehicle_format), every key with its unit, that the reader
 * (vehicle_file.c) reads back to the same vehicle, bit for bit. */
#include "internal.h"
#include "map_csv.h"
#include "vehicle_text.h"

#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846
#define RPM_TO_RADPS (PI / 30.0)
#define KMH_PER_MPS 3.6
#define DEG_TO_RAD (PI / 180.0)

/* ------------------------------------------------------------------ */
/* Writing                                                              */
/* ------------------------------------------------------------------ */

void vt_put(wbuf *w, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    char *dst = w->buf && w->len < w->size ? w->buf + w->len : NULL;
    size_t room = dst ? w->size - w->len : 0;
    int n = vsnprintf(dst, room, fmt, ap);
    va_end(ap);
    if (n > 0)
        w->len += (size_t)n;
}

/* The fewest significant digits (15 to 17) that read back to x. */
void vt_fmt_double(double x, char *out, size_t size)
{
    char buf[32];
    for (int prec = 15; prec <= 17; prec++) {
        size_t n = lev_format_double(x, prec, buf);
        double back = 0.0;
        if ((lev_scan_double(buf, n, &back) == 0 && back == x) || prec == 17)
            break;
    }
    snprintf(out, size, "%s", buf);
}

void vt_num(wbuf *w, double x)
{
    char s[40];
    vt_fmt_double(x, s, sizeof s);
    vt_put(w, "%s", s);
}

static void put_key_num(wbuf *w, const char *key, double x,
                        const char *comment)
{
    vt_put(w, "%s = ", key);
    vt_num(w, x);
    if (comment && *comment)
        vt_put(w, "  # %s", comment);
    vt_put(w, "\n");
}

static void put_string(wbuf *w, const char *s)
{
    vt_put(w, "\"");
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        switch (*p) {
        case '"': vt_put(w, "\\\""); break;
        case '\\': vt_put(w, "\\\\"); break;
        case '\b': vt_put(w, "\\b"); break;
        case '\t': vt_put(w, "\\t"); break;
        case '\n': vt_put(w, "\\n"); break;
        case '\f': vt_put(w, "\\f"); break;
        case '\r': vt_put(w, "\\r"); break;
        default:
            if (*p < 0x20 || *p == 0x7F)
                vt_put(w, "\\u%04X", (unsigned)*p);
            else
                vt_put(w, "%c", (char)*p);
        }
    }
    vt_put(w, "\"");
}

static void put_list(wbuf *w, const double *d, int n)
{
    for (int i = 0; i < n; i++) {
        if (i)
            vt_put(w, ", ");
        vt_num(w, d[i]);
    }
}

static void put_array(wbuf *w, const char *key, const double *d, int n)
{
    vt_put(w, "%s = [", key);
    if (n <= 8) {
        put_list(w, d, n);
        vt_put(w, "]\n");
        return;
    }
    for (int i = 0; i < n; i += 6) {
        vt_put(w, "\n    ");
        put_list(w, d + i, n - i < 6 ? n - i : 6);
        vt_put(w, ",");
    }
    vt_put(w, "\n]\n");
}

static void put_map(wbuf *w, const char *key, const lev_table2 *t,
                    const char *xkey, const char *ykey)
{
    vt_put(w, "%s = [  # %d rows (%s) x %d columns (%s)\n", key, t->nx, xkey,
         t->ny, ykey);
    for (int i = 0; i < t->nx; i++) {
        vt_put(w, "    [");
        put_list(w, t->z + i * t->ny, t->ny);
        vt_put(w, "],\n");
    }
    vt_put(w, "]\n");
}

/* ---- [thermal] tables --------------------------------------------- */

/* The interval of axis ax (n nodes) holding x: the nodes i0, i1 and the
 * weight f of i1.  At a node, or outside the axis (held), i0 = i1 and f =
 * 0, so that a table read at its own nodes gives its values exactly. */
static void axis_weight(const double *ax, int n, double x, int *i0, int *i1,
                        double *f)
{
    *f = 0.0;
    if (n <= 1 || !(x > ax[0])) {
        *i0 = *i1 = 0;
        return;
    }
    if (!(x < ax[n - 1])) {
        *i0 = *i1 = n - 1;
        return;
    }
    int i = 0;
    while (i + 1 < n - 1 && ax[i + 1] <= x)
        i++;
    *i0 = *i1 = i;
    if (x != ax[i]) {
        *i1 = i + 1;
        *f = (x - ax[i]) / (ax[i + 1] - ax[i]);
    }
}

static double lerp(double a, double b, double f)
{
    return f == 0.0 ? a : a + (b - a) * f;
}

static double table1_at(const lev_table1 *t, double x)
{
    int i0, i1;
    double f;
    axis_weight(t->x, t->n, x, &i0, &i1, &f);
    return lerp(t->y[i0], t->y[i1], f);
}

static double table2_at(const lev_table2 *t, double x, double y)
{
    int i0, i1, j0, j1;
    double f, g;
    axis_weight(t->x, t->nx, x, &i0, &i1, &f);
    axis_weight(t->y, t->ny, y, &j0, &j1, &g);
    const double *z = t->z;
    int ny = t->ny;
    return lerp(lerp(z[i0 * ny + j0], z[i0 * ny + j1], g),
                lerp(z[i1 * ny + j0], z[i1 * ny + j1], g), f);
}

static int same_axis(const double *a, int na, const double *b, int nb)
{
    if (na != nb)
        return 0;
    for (int i = 0; i < na; i++)
        if (!(a[i] == b[i]))
            return 0;
    return 1;
}

/* a (na nodes) becomes the union of a and b, both increasing; 0 when it
 * would have more than max nodes (a is then unchanged). */
static int axis_union(double *a, int *na, const double *b, int nb, int max)
{
    double u[LEV_TABLE1_MAX];
    int i = 0, j = 0, n = 0;
    while (i < *na || j < nb) {
        double x;
        if (j >= nb || (i < *na && a[i] < b[j]))
            x = a[i++];
        else if (i >= *na || b[j] < a[i])
            x = b[j++];
        else {
            x = a[i++];
            j++;
        }
        if (n == max)
            return 0;
        u[n++] = x;
    }
    memcpy(a, u, (size_t)n * sizeof(double));
    *na = n;
    return 1;
}

static int map_present(const lev_table2 *t)
{
    return t->nx > 0 && t->ny > 0 && t->nx <= LEV_TABLE2_MAX &&
           t->ny <= LEV_TABLE2_MAX;
}

static int table1_nodes(const lev_table1 *t)
{
    return t->n < 0 ? 0 : t->n > LEV_TABLE1_MAX ? LEV_TABLE1_MAX : t->n;
}

/* temp_C and the separable tables (each but the ones a map replaces).  The
 * file has one temperature axis: tables on one axis are written as they
 * are; tables on different axes are written at the union of their nodes,
 * which gives the same piecewise-linear curves (values at each table's own
 * nodes exactly).  An empty table (shift 0, factor 1) is written as that
 * constant. */
static void put_thermal_tables(wbuf *w, const lev_vehicle *v)
{
    const struct {
        const char *key;
        const lev_table1 *t;
        double none;
        int write;
    } tab[3] = {
        {"ocv_shift_V", &v->ocv_shift_T, 0.0, !map_present(&v->battery_ocv_T)},
        {"r_factor", &v->r_factor_T, 1.0, !map_present(&v->battery_r_T)},
        {"capacity_factor", &v->capacity_factor_T, 1.0, 1}};
    double axis[LEV_TABLE1_MAX];
    int n = 0, merged = 0, lossy = 0, widest = -1;
    for (int k = 0; k < 3; k++) {
        int nk = table1_nodes(tab[k].t);
        if (!tab[k].write || nk == 0)
            continue;
        if (widest < 0 || nk > table1_nodes(tab[widest].t))
            widest = k;
        if (n == 0) {
            memcpy(axis, tab[k].t->x, (size_t)nk * sizeof(double));
            n = nk;
        } else if (!same_axis(axis, n, tab[k].t->x, nk)) {
            merged = 1;
            if (!axis_union(axis, &n, tab[k].t->x, nk, LEV_TABLE1_MAX))
                lossy = 1;
        }
    }
    if (lossy) {
        n = table1_nodes(tab[widest].t);
        memcpy(axis, tab[widest].t->x, (size_t)n * sizeof(double));
    }
    if (n == 0) {
        axis[0] = 20.0;
        n = 1;
    }
    if (lossy)
        vt_put(w, "# the tables had more than %d temperature nodes together: "
                "resampled onto the\n# axis of %s\n",
             LEV_TABLE1_MAX, tab[widest].key);
    else if (merged)
        vt_put(w, "# the tables had different temperature axes: written at "
                "the union of their nodes\n");
    put_array(w, "temp_C", axis, n);
    double y[LEV_TABLE1_MAX];
    for (int k = 0; k < 3; k++) {
        if (!tab[k].write)
            continue;
        for (int i = 0; i < n; i++)
            y[i] = table1_nodes(tab[k].t) ? table1_at(tab[k].t, axis[i])
                                          : tab[k].none;
        put_array(w, tab[k].key, y, n);
    }
}

/* map_soc, map_temp_C and the maps present.  Two maps on different axes
 * are written at the union of their nodes (the same bilinear surfaces),
 * or, beyond LEV_TABLE2_MAX nodes, on the axes of the OCV map. */
static void put_thermal_maps(wbuf *w, const lev_vehicle *v)
{
    const lev_table2 *map[2] = {&v->battery_ocv_T, &v->battery_r_T};
    static const char *const KEY[2] = {"ocv_V", "r_ohm"};
    int has[2] = {map_present(map[0]), map_present(map[1])};
    if (!has[0] && !has[1])
        return;
    lev_table2 *out = malloc(sizeof *out);
    if (!out)
        return;
    const lev_table2 *first = has[0] ? map[0] : map[1];
    memset(out, 0, sizeof *out);
    out->nx = first->nx;
    out->ny = first->ny;
    memcpy(out->x, first->x, (size_t)first->nx * sizeof(double));
    memcpy(out->y, first->y, (size_t)first->ny * sizeof(double));
    if (has[0] && has[1] &&
        !(same_axis(out->x, out->nx, map[1]->x, map[1]->nx) &&
          same_axis(out->y, out->ny, map[1]->y, map[1]->ny))) {
        double ux[LEV_TABLE1_MAX], uy[LEV_TABLE1_MAX];
        int nx = out->nx, ny = out->ny;
        memcpy(ux, out->x, (size_t)nx * sizeof(double));
        memcpy(uy, out->y, (size_t)ny * sizeof(double));
        if (axis_union(ux, &nx, map[1]->x, map[1]->nx, LEV_TABLE2_MAX) &&
            axis_union(uy, &ny, map[1]->y, map[1]->ny, LEV_TABLE2_MAX)) {
            vt_put(w, "# the maps had different axes: written at the union of "
                    "their nodes\n");
            out->nx = nx;
            out->ny = ny;
            memcpy(out->x, ux, (size_t)nx * sizeof(double));
            memcpy(out->y, uy, (size_t)ny * sizeof(double));
        } else {
            vt_put(w, "# the maps had more than %d nodes together on an axis: "
                    "r_ohm resampled onto\n# the axes of ocv_V\n",
                 LEV_TABLE2_MAX);
        }
    }
    put_array(w, "map_soc", out->x, out->nx);
    put_array(w, "map_temp_C", out->y, out->ny);
    for (int m = 0; m < 2; m++) {
        if (!has[m])
            continue;
        for (int i = 0; i < out->nx; i++)
            for (int j = 0; j < out->ny; j++)
                out->z[i * out->ny + j] = table2_at(map[m], out->x[i], out->y[j]);
        put_map(w, KEY[m], out, "map_soc", "map_temp_C");
    }
    free(out);
}

size_t lev_vehicle_format(const lev_vehicle *v, char *buf, size_t size)
{
    wbuf w = {buf, size, 0};
    if (buf && size)
        buf[0] = '\0';
    char c1[64];

    vt_put(&w, "# levsim vehicle file, written by levsim %s.\n", LEVSIM_VERSION);
    vt_put(&w, "# Every key is given, so this file reproduces the vehicle "
             "exactly whatever\n# base it is loaded over.  Keys, units and "
             "rules: docs/vehicle-file.md.\n");

    vt_put(&w, "\n[vehicle]\nname = ");
    put_string(&w, v->name);
    vt_put(&w, "\n");
    put_key_num(&w, "mass_kg", v->mass_kg, "test mass: kerb + driver");
    put_key_num(&w, "apparent_mass_coef", v->apparent_mass_coef, "C_at");
    put_key_num(&w, "wheel_inertia_kgm2", v->wheel_inertia_kgm2,
                "all wheels; > 0 replaces C_at");
    put_key_num(&w, "driving_axle_share", v->driving_axle_share,
                "weight share of the driving axle");
    put_key_num(&w, "rolling_coef", v->rolling_coef, "K_r");
    put_key_num(&w, "rolling_radius_m", v->rolling_radius_m, "r_d");
    put_key_num(&w, "frontal_area_m2", v->frontal_area_m2, "A_f");
    put_key_num(&w, "drag_coef", v->drag_coef, "C_x");
    put_key_num(&w, "road_A_N", v->road_A_N, "coast-down A");
    put_key_num(&w, "road_B_Nspm", v->road_B_Nspm, "coast-down B");
    put_key_num(&w, "road_C_Ns2pm2", v->road_C_Ns2pm2, "coast-down C");
    /* after A, B, C: each of them alone switches to "abc" */
    vt_put(&w, "road_load = ");
    put_string(&w, v->road_load_abc ? "abc" : "physical");
    vt_put(&w, "  # physical: K_r and C_x; abc: A + B v + C v^2 above\n");
    snprintf(c1, sizeof c1, "%.6g km/h; 0: no governor",
             v->max_speed_mps * KMH_PER_MPS);
    put_key_num(&w, "max_speed_mps", v->max_speed_mps, c1);

    vt_put(&w, "\n[environment]\n");
    put_key_num(&w, "air_density_kgpm3", v->air_density_kgpm3, "rho");
    put_key_num(&w, "gravity_mps2", v->gravity_mps2, "g");
    snprintf(c1, sizeof c1, "%.6g %%", tan(v->grade_rad) * 100.0);
    put_key_num(&w, "grade_rad", v->grade_rad, c1);
    vt_put(&w, "air_density_from_ambient = %d  # 1: rho from the ambient and "
             "air_pressure_Pa; air_density_kgpm3 is then the road load's\n",
         v->air_density_from_ambient);
    put_key_num(&w, "air_pressure_Pa", v->air_pressure_Pa, NULL);

    vt_put(&w, "\n[driveline]\n");
    put_key_num(&w, "final_drive_ratio", v->final_drive_ratio, "tau_fd");
    put_key_num(&w, "final_drive_eff", v->final_drive_eff, "eta_fd");

    vt_put(&w, "\n[gearbox]\ntype = ");
    put_string(&w, v->gearbox == LEV_GEARBOX_CVT     ? "cvt"
                   : v->gearbox == LEV_GEARBOX_FIXED ? "fixed"
                                                     : "unknown");
    vt_put(&w, "\n");
    put_key_num(&w, "ratio_min", v->ratio_min, "tau_g; the ratio if fixed");
    put_key_num(&w, "ratio_max", v->ratio_max, NULL);
    vt_put(&w, "ratio_count = %d  # admissible ratios, equally spaced\n",
         v->ratio_count);
    put_array(&w, "map_speed_radps", v->cvt_map.x, v->cvt_map.nx);
    put_array(&w, "map_power_W", v->cvt_map.y, v->cvt_map.ny);
    put_map(&w, "map_ratio", &v->cvt_map, "map_speed_radps", "map_power_W");
    put_array(&w, "eff_ratio", v->gearbox_eff.x, v->gearbox_eff.n);
    put_array(&w, "eff", v->gearbox_eff.y, v->gearbox_eff.n);

    vt_put(&w, "\n[motor]\n");
    put_key_num(&w, "peak_power_W", v->motor_peak_power_W, NULL);
    put_key_num(&w, "rated_power_W", v->motor_rated_power_W, "continuous");
    put_key_num(&w, "peak_torque_Nm", v->motor_peak_torque_Nm, NULL);
    snprintf(c1, sizeof c1, "%.6g rpm",
             v->motor_max_speed_radps / RPM_TO_RADPS);
    put_key_num(&w, "max_speed_radps", v->motor_max_speed_radps, c1);
    put_key_num(&w, "inertia_kgm2", v->motor_inertia_kgm2, "rotor");
    put_array(&w, "torque_speed_radps", v->motor_peak_torque.x,
              v->motor_peak_torque.n);
    put_array(&w, "torque_peak_Nm", v->motor_peak_torque.y,
              v->motor_peak_torque.n);
    vt_put(&w, "cap_peak_power = %d  # 1: torque at most peak_power_W / speed "
               "between the table's nodes\n", v->motor_power_capped);
    put_array(&w, "eff_torque_Nm", v->motor_eff.x, v->motor_eff.nx);
    put_array(&w, "eff_speed_radps", v->motor_eff.y, v->motor_eff.ny);
    put_map(&w, "eff", &v->motor_eff, "eff_torque_Nm", "eff_speed_radps");
    vt_put(&w, "derate = ");
    put_string(&w, v->derate == LEV_DERATE_TIMER  ? "timer"
                   : v->derate == LEV_DERATE_NONE ? "none"
                                                  : "unknown");
    vt_put(&w, "\n");
    put_key_num(&w, "derate_after_s", v->derate_after_s,
                "time at peak before the derate");
    put_key_num(&w, "derate_recovery", v->derate_recovery,
                "timer decrease per second off peak");
    vt_put(&w, "loss_model = ");
    put_string(&w, v->motor_loss_model == LEV_LOSS_PMSM ? "pmsm" : "quadricycle");
    vt_put(&w, "  # the efficiency map's source when no map is given\n");
    put_key_num(&w, "loss_copper", v->motor_loss_copper,
                "PMSM losses, fractions of peak power: (T/T_peak)^2");
    put_key_num(&w, "loss_torque", v->motor_loss_torque, "|T/T_peak|");
    put_key_num(&w, "loss_iron", v->motor_loss_iron, "w/w_base");
    put_key_num(&w, "loss_windage", v->motor_loss_windage, "(w/w_base)^2");
    put_key_num(&w, "loss_const", v->motor_loss_const, NULL);

    vt_put(&w, "\n[brake]\nstrategy = ");
    put_string(&w, v->brake_strategy == LEV_BRAKE_REGEN_FIRST ? "regen_first"
                                                              : "axle_share");
    vt_put(&w, "  # axle_share (thesis) or regen_first\n");
    put_key_num(&w, "regen_share", v->regen_share,
                "regen first: share of the braking asked of the motor");
    put_key_num(&w, "regen_max_decel_mps2", v->regen_max_decel_mps2, "0: no cap");
    snprintf(c1, sizeof c1, "%.6g km/h", v->regen_fade_start_mps * KMH_PER_MPS);
    put_key_num(&w, "regen_fade_start_mps", v->regen_fade_start_mps, c1);
    snprintf(c1, sizeof c1, "%.6g km/h", v->regen_fade_end_mps * KMH_PER_MPS);
    put_key_num(&w, "regen_fade_end_mps", v->regen_fade_end_mps, c1);

    vt_put(&w, "\n[inverter]\n");
    put_key_num(&w, "eff", v->inverter_eff, "eta_inv");
    vt_put(&w, "\n[aux]\n");
    put_key_num(&w, "power_W", v->aux_power_W, "auxiliaries");
    put_key_num(&w, "driving_W", v->aux_driving_W,
                "more while the vehicle moves (steering, pumps, fans)");
    vt_put(&w, "dc_side = %d  # 1: on the DC bus, 0: through the inverter\n",
         v->aux_dc_side);
    vt_put(&w, "logged_adds = %d  # 1: a logged aux power adds to power_W, 0: "
             "replaces it\n",
         v->aux_logged_adds);

    vt_put(&w, "\n[battery]\n");
    put_key_num(&w, "capacity_Ah", v->capacity_Ah, NULL);
    put_array(&w, "soc_ocv", v->battery_ocv.x, v->battery_ocv.n);
    put_array(&w, "ocv_V", v->battery_ocv.y, v->battery_ocv.n);
    put_array(&w, "soc_r", v->battery_r.x, v->battery_r.n);
    put_array(&w, "r_ohm", v->battery_r.y, v->battery_r.n);
    put_key_num(&w, "soc_min", v->soc_min, "a run stops here");
    put_key_num(&w, "soc_max", v->soc_max, "no regeneration at or above");
    if (v->charge_power_W.n > 0) {
        put_array(&w, "charge_soc", v->charge_power_W.x, v->charge_power_W.n);
        put_array(&w, "charge_power_W", v->charge_power_W.y, v->charge_power_W.n);
    } else {
        vt_put(&w, "# charge_soc, charge_power_W: no charge-power limit but soc_max\n");
    }

    vt_put(&w, "\n[thermal]\n");
    vt_put(&w, "enabled = %d  # 1: the temperature model acts "
             "(docs/temperature.md)\n",
         v->thermal);
    put_key_num(&w, "ambient_C", v->ambient_C, "when the cycle has none");
    put_thermal_tables(&w, v);
    put_thermal_maps(&w, v);
    put_key_num(&w, "peukert_exponent", v->peukert_exponent, "k; 1: none");
    put_key_num(&w, "peukert_ref_A", v->peukert_ref_A,
                "current of the rated capacity");
    put_key_num(&w, "battery_mass_kg", v->battery_mass_kg, NULL);
    put_key_num(&w, "battery_cp_J_per_kgK", v->battery_cp_JpkgK,
                "specific heat of the pack");
    put_key_num(&w, "battery_ua_W_per_K", v->battery_ua_WpK, "to ambient");
    put_key_num(&w, "battery_ua_cabin_W_per_K", v->battery_ua_cabin_WpK,
                "to the cabin at comfort_C");
    put_key_num(&w, "comfort_C", v->comfort_C, "cabin set point");
    put_key_num(&w, "deadband_K", v->climate_deadband_K,
                "no climate load within comfort_C +- deadband_K/2");
    put_key_num(&w, "heating_W_per_K", v->heating_WpK, "electric");
    put_key_num(&w, "heating_max_W", v->heating_max_W, NULL);
    put_key_num(&w, "cooling_W_per_K", v->cooling_WpK, "electric");
    put_key_num(&w, "cooling_max_W", v->cooling_max_W, NULL);
    if (v->charge_factor_T.n > 0) {
        put_array(&w, "charge_temp_C", v->charge_factor_T.x, v->charge_factor_T.n);
        put_array(&w, "charge_factor", v->charge_factor_T.y, v->charge_factor_T.n);
    }

    vt_put(&w, "\n[model]\n");
    vt_put(&w, "speed_point = ");
    put_string(&w, v->speed_point == LEV_SPEED_MID ? "mid" : "end");
    vt_put(&w, "  # road load at the step's end speed (thesis) or mean speed\n");
    return w.len;
}

