/* Vehicle files (a strict TOML subset) and "section.key=value" overrides:
 * the key table (the schema: section, type, unit conversion, range), the
 * lexer and parser, the checks after the last key, and the keys by name.
 * The writer is vehicle_write.c, the 2-D map CSV map_csv.c.
 *
 * Units are converted here, at the edge: the file speaks km/h, rpm, percent
 * and millimetres where a user would, lev_vehicle holds SI.  Every error
 * names the file, the line and the key (docs/vehicle-file.md). */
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
#include <sys/stat.h>

#define PI 3.14159265358979323846
/* the same expressions as vehicle.c, so that a file giving the thesis values
 * reproduces the default bit for bit */
#define RPM_TO_RADPS (PI / 30.0)
#define KMH_PER_MPS 3.6
#define DEG_TO_RAD (PI / 180.0)

/* Battery unit of the thesis (table 2.1, 6-EVF-120): used for the values a
 * file leaves out when it derives the mass or the battery tables. */
#define BASE_UNITS 6
#define BASE_UNIT_OCV_V 12.0
#define BASE_UNIT_R_OHM 0.0045
#define BASE_UNIT_MASS_KG 28.0
/* rolling radius over free radius (section 3.2) */
#define BASE_TYRE_FACTOR 0.97

#define MAX_STR 256
#define MAX_CELLS (LEV_TABLE2_MAX * LEV_TABLE2_MAX)

/* ------------------------------------------------------------------ */
/* Keys                                                                 */
/* ------------------------------------------------------------------ */

enum section {
    S_VEHICLE, S_ENVIRONMENT, S_DRIVELINE, S_GEARBOX, S_MOTOR, S_INVERTER,
    S_AUX, S_BATTERY, S_THERMAL, S_MODEL, S_BRAKE, S_COUNT
};

static const char *const SECTION_NAMES[S_COUNT] = {
    "vehicle", "environment", "driveline", "gearbox", "motor",
    "inverter", "aux",        "battery",   "thermal", "model", "brake"};

enum key_id {
    /* [vehicle] */
    K_NAME, K_MASS, K_MASS_BODY, K_MASS_PT, K_MASS_DRIVER, K_CAT,
    K_WHEEL_INERTIA, K_AXLE_SHARE, K_ROLL, K_RD, K_TYRE, K_TYRE_FACTOR,
    K_AREA, K_WIDTH, K_HEIGHT, K_CLEARANCE, K_TYRE_WIDTH, K_CX, K_VMAX_KMH,
    K_VMAX_MPS, K_LENGTH, K_ROAD_LOAD, K_ROAD_A, K_ROAD_B, K_ROAD_C,
    K_ROAD_B_KMH, K_ROAD_C_KMH2,
    /* [environment] */
    K_RHO, K_G, K_GRADE_PCT, K_GRADE_DEG, K_GRADE_RAD, K_RHO_AMBIENT,
    K_PRESSURE,
    /* [driveline] */
    K_FD_RATIO, K_FD_EFF,
    /* [gearbox] */
    K_GB_TYPE, K_GB_RATIO, K_GB_RMIN, K_GB_RMAX, K_GB_COUNT, K_MAP_SPEED,
    K_MAP_POWER, K_MAP_RATIO, K_MAP_FILE, K_GB_EFF_RATIO, K_GB_EFF,
    /* [motor] */
    K_M_PEAK_P, K_M_RATED_P, K_M_PEAK_T, K_M_MAX_RPM, K_M_MAX_RADPS,
    K_M_INERTIA, K_M_CURVE_W, K_M_CURVE_T, K_M_EFF_T, K_M_EFF_W, K_M_EFF,
    K_M_EFF_FILE, K_M_DERATE, K_M_DERATE_AFTER, K_M_DERATE_REC,
    K_M_LOSS_MODEL, K_M_LOSS_CU, K_M_LOSS_T, K_M_LOSS_FE, K_M_LOSS_W, K_M_LOSS_0,
    /* [inverter], [aux] */
    K_INV_EFF, K_AUX_P, K_AUX_DC, K_AUX_ADDS, K_AUX_DRIVING,
    /* [battery] */
    K_CAP, K_UNITS, K_UNIT_OCV, K_UNIT_R, K_UNIT_MASS, K_SOC_OCV, K_OCV,
    K_SOC_R, K_R, K_SOC_MIN, K_SOC_MAX, K_CHG_SOC, K_CHG_P,
    /* [thermal] */
    K_TH_ENABLED, K_TH_AMBIENT, K_TH_TEMP, K_TH_OCV_SHIFT, K_TH_R_FACTOR,
    K_TH_CAP_FACTOR, K_TH_MAP_SOC, K_TH_MAP_TEMP, K_TH_OCV, K_TH_R,
    K_TH_PEUKERT_K, K_TH_PEUKERT_H, K_TH_PEUKERT_A, K_TH_MASS, K_TH_CP,
    K_TH_UA, K_TH_UA_CABIN, K_TH_COMFORT, K_TH_DEADBAND, K_TH_HEAT,
    K_TH_HEAT_MAX, K_TH_COOL, K_TH_COOL_MAX, K_TH_CHG_TEMP, K_TH_CHG_FACTOR,
    /* [model] */
    K_SPEED_POINT,
    /* [brake] */
    K_BR_STRATEGY, K_BR_SHARE, K_BR_DECEL, K_BR_FADE0_KMH, K_BR_FADE1_KMH,
    K_BR_FADE0_MPS, K_BR_FADE1_MPS,
    K_COUNT
};

enum value_type { T_NUM, T_INT, T_STR, T_ARR1, T_ARR2 };

enum action {
    A_FIELD,   /* double at off, after conv                       */
    A_INT,     /* int at off                                      */
    A_LOCAL,   /* an input only: kept in ctx->num, used at finish */
    A_NAME, A_GEARBOX, A_DERATE, A_TYRE, A_SPEED_POINT, A_BRAKE, A_LOSS_MODEL,
    A_ABC,     /* a coast-down coefficient: A_FIELD, and switches to A+Bv+Cv^2 */
    A_ROAD_LOAD,
    A_T1X, A_T1Y,           /* axis / values of 1-D table `tab`   */
    A_T2X, A_T2Y, A_T2Z,    /* axes / values of 2-D table `tab`   */
    A_T2FILE,               /* 2-D table `tab` from a CSV file    */
    A_TEMP_AXIS             /* thermal.temp_C: the axis of every 1-D
                               temperature table given with it    */
};

enum conversion { C_NONE, C_KMH, C_RPM, C_PCT, C_DEG, C_PER_KMH, C_PER_KMH2 };

/* The temperature tables of [thermal] come after the others: the three
 * 1-D tables share one axis key (temp_C), the two maps one pair of axis
 * keys (map_soc, map_temp_C) and have no map file. */
enum table1 {
    T1_GEAR_EFF, T1_MOTOR_PEAK, T1_OCV, T1_R, T1_CHARGE, T1_CHARGE_FACTOR,
    T1_OCV_SHIFT, T1_R_FACTOR, T1_CAP_FACTOR, T1_COUNT
};
enum table2 {
    T2_CVT, T2_MOTOR_EFF,
    T2_WITH_FILE,            /* the maps before it may come from a file */
    T2_OCV_T = T2_WITH_FILE, T2_R_T, T2_COUNT
};

/* keys of each table: axis, values (1-D); x, y, z, file (2-D; -1: none) */
static const int T1_KEYS[T1_COUNT][2] = {
    {K_GB_EFF_RATIO, K_GB_EFF},
    {K_M_CURVE_W, K_M_CURVE_T},
    {K_SOC_OCV, K_OCV},
    {K_SOC_R, K_R},
    {K_CHG_SOC, K_CHG_P},
    {K_TH_CHG_TEMP, K_TH_CHG_FACTOR},
    {K_TH_TEMP, K_TH_OCV_SHIFT},
    {K_TH_TEMP, K_TH_R_FACTOR},
    {K_TH_TEMP, K_TH_CAP_FACTOR}};
static const int T2_KEYS[T2_COUNT][4] = {
    {K_MAP_SPEED, K_MAP_POWER, K_MAP_RATIO, K_MAP_FILE},
    {K_M_EFF_T, K_M_EFF_W, K_M_EFF, K_M_EFF_FILE},
    {K_TH_MAP_SOC, K_TH_MAP_TEMP, K_TH_OCV, -1},
    {K_TH_MAP_SOC, K_TH_MAP_TEMP, K_TH_R, -1}};

/* range flags: the value must lie in lo..hi, ends open or closed */
#define R_LO 1u
#define R_LO_OPEN 2u
#define R_HI 4u
#define R_HI_OPEN 8u
#define R_AXIS 16u /* strictly increasing */

typedef struct key_spec {
    unsigned char sect, type, act, conv, tab;
    const char *key;
    size_t off;
    double lo, hi;
    unsigned flags;
} key_spec;

#define OFF(f) offsetof(lev_vehicle, f)
#define ANY 0.0, 0.0, 0u
#define GT0 0.0, 0.0, R_LO | R_LO_OPEN
#define GE0 0.0, 0.0, R_LO
#define FRAC 0.0, 1.0, R_LO | R_LO_OPEN | R_HI
#define UNIT 0.0, 1.0, R_LO | R_HI
#define TEMP LEV_TEMP_MIN_C, LEV_TEMP_MAX_C, R_LO | R_HI

static const key_spec KEYS[K_COUNT] = {
    [K_NAME] = {S_VEHICLE, T_STR, A_NAME, C_NONE, 0, "name", 0, ANY},
    [K_MASS] = {S_VEHICLE, T_NUM, A_FIELD, C_NONE, 0, "mass_kg", OFF(mass_kg),
                1.0, 1e6, R_LO | R_HI},
    [K_MASS_BODY] = {S_VEHICLE, T_NUM, A_LOCAL, C_NONE, 0, "mass_bodywork_kg", 0, GT0},
    [K_MASS_PT] = {S_VEHICLE, T_NUM, A_LOCAL, C_NONE, 0, "mass_powertrain_kg", 0, GE0},
    [K_MASS_DRIVER] = {S_VEHICLE, T_NUM, A_LOCAL, C_NONE, 0, "mass_driver_kg", 0, GE0},
    [K_CAT] = {S_VEHICLE, T_NUM, A_FIELD, C_NONE, 0, "apparent_mass_coef",
               OFF(apparent_mass_coef), 1.0, 3.0, R_LO | R_HI | R_HI_OPEN},
    [K_WHEEL_INERTIA] = {S_VEHICLE, T_NUM, A_FIELD, C_NONE, 0, "wheel_inertia_kgm2",
                         OFF(wheel_inertia_kgm2), GE0},
    [K_AXLE_SHARE] = {S_VEHICLE, T_NUM, A_FIELD, C_NONE, 0, "driving_axle_share",
                      OFF(driving_axle_share), FRAC},
    [K_ROLL] = {S_VEHICLE, T_NUM, A_FIELD, C_NONE, 0, "rolling_coef",
                OFF(rolling_coef), 0.0, 0.1, R_LO | R_HI},
    [K_RD] = {S_VEHICLE, T_NUM, A_FIELD, C_NONE, 0, "rolling_radius_m",
              OFF(rolling_radius_m), 0.05, 2.0, R_LO | R_HI},
    [K_TYRE] = {S_VEHICLE, T_STR, A_TYRE, C_NONE, 0, "tyre", 0, ANY},
    [K_TYRE_FACTOR] = {S_VEHICLE, T_NUM, A_LOCAL, C_NONE, 0, "tyre_radius_factor", 0, FRAC},
    [K_AREA] = {S_VEHICLE, T_NUM, A_FIELD, C_NONE, 0, "frontal_area_m2",
                OFF(frontal_area_m2), GE0},
    [K_WIDTH] = {S_VEHICLE, T_NUM, A_LOCAL, C_NONE, 0, "width_mm", 0, GT0},
    [K_HEIGHT] = {S_VEHICLE, T_NUM, A_LOCAL, C_NONE, 0, "height_mm", 0, GT0},
    [K_CLEARANCE] = {S_VEHICLE, T_NUM, A_LOCAL, C_NONE, 0, "ground_clearance_mm", 0, GE0},
    [K_TYRE_WIDTH] = {S_VEHICLE, T_NUM, A_LOCAL, C_NONE, 0, "tyre_width_mm", 0, GT0},
    [K_CX] = {S_VEHICLE, T_NUM, A_FIELD, C_NONE, 0, "drag_coef", OFF(drag_coef),
              0.0, 3.0, R_LO | R_HI},
    [K_ROAD_LOAD] = {S_VEHICLE, T_STR, A_ROAD_LOAD, C_NONE, 0, "road_load", 0, ANY},
    [K_ROAD_A] = {S_VEHICLE, T_NUM, A_ABC, C_NONE, 0, "road_A_N", OFF(road_A_N), GE0},
    [K_ROAD_B] = {S_VEHICLE, T_NUM, A_ABC, C_NONE, 0, "road_B_Nspm", OFF(road_B_Nspm), GE0},
    [K_ROAD_C] = {S_VEHICLE, T_NUM, A_ABC, C_NONE, 0, "road_C_Ns2pm2", OFF(road_C_Ns2pm2), GE0},
    [K_ROAD_B_KMH] = {S_VEHICLE, T_NUM, A_ABC, C_PER_KMH, 0, "road_B_N_per_kmh",
                      OFF(road_B_Nspm), GE0},
    [K_ROAD_C_KMH2] = {S_VEHICLE, T_NUM, A_ABC, C_PER_KMH2, 0, "road_C_N_per_kmh2",
                       OFF(road_C_Ns2pm2), GE0},
    [K_VMAX_KMH] = {S_VEHICLE, T_NUM, A_FIELD, C_KMH, 0, "max_speed_kmh",
                    OFF(max_speed_mps), GE0},
    [K_VMAX_MPS] = {S_VEHICLE, T_NUM, A_FIELD, C_NONE, 0, "max_speed_mps",
                    OFF(max_speed_mps), GE0},
    [K_LENGTH] = {S_VEHICLE, T_NUM, A_LOCAL, C_NONE, 0, "length_mm", 0, GT0},

    [K_RHO] = {S_ENVIRONMENT, T_NUM, A_FIELD, C_NONE, 0, "air_density_kgpm3",
               OFF(air_density_kgpm3), 0.01, 10.0, R_LO | R_HI},
    [K_G] = {S_ENVIRONMENT, T_NUM, A_FIELD, C_NONE, 0, "gravity_mps2",
             OFF(gravity_mps2), 1.0, 30.0, R_LO | R_HI},
    [K_GRADE_PCT] = {S_ENVIRONMENT, T_NUM, A_FIELD, C_PCT, 0, "grade_pct",
                     OFF(grade_rad), -100.0, 100.0, R_LO | R_HI},
    [K_GRADE_DEG] = {S_ENVIRONMENT, T_NUM, A_FIELD, C_DEG, 0, "grade_deg",
                     OFF(grade_rad), -45.0, 45.0, R_LO | R_HI},
    [K_GRADE_RAD] = {S_ENVIRONMENT, T_NUM, A_FIELD, C_NONE, 0, "grade_rad",
                     OFF(grade_rad), -0.8, 0.8,
                     R_LO | R_LO_OPEN | R_HI | R_HI_OPEN},

    [K_FD_RATIO] = {S_DRIVELINE, T_NUM, A_FIELD, C_NONE, 0, "final_drive_ratio",
                    OFF(final_drive_ratio), GT0},
    [K_FD_EFF] = {S_DRIVELINE, T_NUM, A_FIELD, C_NONE, 0, "final_drive_eff",
                  OFF(final_drive_eff), FRAC},

    [K_GB_TYPE] = {S_GEARBOX, T_STR, A_GEARBOX, C_NONE, 0, "type", 0, ANY},
    [K_GB_RATIO] = {S_GEARBOX, T_NUM, A_LOCAL, C_NONE, 0, "ratio", 0, GT0},
    [K_GB_RMIN] = {S_GEARBOX, T_NUM, A_FIELD, C_NONE, 0, "ratio_min", OFF(ratio_min), GT0},
    [K_GB_RMAX] = {S_GEARBOX, T_NUM, A_FIELD, C_NONE, 0, "ratio_max", OFF(ratio_max), GT0},
    [K_GB_COUNT] = {S_GEARBOX, T_INT, A_INT, C_NONE, 0, "ratio_count",
                    OFF(ratio_count), 1.0, LEV_GEARS_MAX, R_LO | R_HI},
    [K_MAP_SPEED] = {S_GEARBOX, T_ARR1, A_T2X, C_NONE, T2_CVT, "map_speed_radps", 0,
                     0.0, 0.0, R_LO | R_AXIS},
    [K_MAP_POWER] = {S_GEARBOX, T_ARR1, A_T2Y, C_NONE, T2_CVT, "map_power_W", 0,
                     0.0, 0.0, R_AXIS},
    [K_MAP_RATIO] = {S_GEARBOX, T_ARR2, A_T2Z, C_NONE, T2_CVT, "map_ratio", 0,
                     0.05, 100.0, R_LO | R_HI},
    [K_MAP_FILE] = {S_GEARBOX, T_STR, A_T2FILE, C_NONE, T2_CVT, "map_file", 0, ANY},
    [K_GB_EFF_RATIO] = {S_GEARBOX, T_ARR1, A_T1X, C_NONE, T1_GEAR_EFF, "eff_ratio", 0,
                        0.0, 0.0, R_LO | R_LO_OPEN | R_AXIS},
    [K_GB_EFF] = {S_GEARBOX, T_ARR1, A_T1Y, C_NONE, T1_GEAR_EFF, "eff", 0, FRAC},

    [K_M_PEAK_P] = {S_MOTOR, T_NUM, A_FIELD, C_NONE, 0, "peak_power_W",
                    OFF(motor_peak_power_W), 1.0, 1e7, R_LO | R_HI},
    [K_M_RATED_P] = {S_MOTOR, T_NUM, A_FIELD, C_NONE, 0, "rated_power_W",
                     OFF(motor_rated_power_W), 1.0, 1e7, R_LO | R_HI},
    [K_M_PEAK_T] = {S_MOTOR, T_NUM, A_FIELD, C_NONE, 0, "peak_torque_Nm",
                    OFF(motor_peak_torque_Nm), 1e-3, 1e5, R_LO | R_HI},
    [K_M_MAX_RPM] = {S_MOTOR, T_NUM, A_FIELD, C_RPM, 0, "max_speed_rpm",
                     OFF(motor_max_speed_radps), GT0},
    [K_M_MAX_RADPS] = {S_MOTOR, T_NUM, A_FIELD, C_NONE, 0, "max_speed_radps",
                       OFF(motor_max_speed_radps), GT0},
    [K_M_INERTIA] = {S_MOTOR, T_NUM, A_FIELD, C_NONE, 0, "inertia_kgm2",
                     OFF(motor_inertia_kgm2), GE0},
    [K_M_CURVE_W] = {S_MOTOR, T_ARR1, A_T1X, C_NONE, T1_MOTOR_PEAK, "torque_speed_radps",
                     0, 0.0, 0.0, R_LO | R_AXIS},
    [K_M_CURVE_T] = {S_MOTOR, T_ARR1, A_T1Y, C_NONE, T1_MOTOR_PEAK, "torque_peak_Nm",
                     0, GE0},
    [K_M_EFF_T] = {S_MOTOR, T_ARR1, A_T2X, C_NONE, T2_MOTOR_EFF, "eff_torque_Nm", 0,
                   0.0, 0.0, R_AXIS},
    [K_M_EFF_W] = {S_MOTOR, T_ARR1, A_T2Y, C_NONE, T2_MOTOR_EFF, "eff_speed_radps", 0,
                   0.0, 0.0, R_LO | R_AXIS},
    [K_M_EFF] = {S_MOTOR, T_ARR2, A_T2Z, C_NONE, T2_MOTOR_EFF, "eff", 0, FRAC},
    [K_M_EFF_FILE] = {S_MOTOR, T_STR, A_T2FILE, C_NONE, T2_MOTOR_EFF, "eff_file", 0, ANY},
    [K_M_DERATE] = {S_MOTOR, T_STR, A_DERATE, C_NONE, 0, "derate", 0, ANY},
    [K_M_DERATE_AFTER] = {S_MOTOR, T_NUM, A_FIELD, C_NONE, 0, "derate_after_s",
                          OFF(derate_after_s), GT0},
    [K_M_DERATE_REC] = {S_MOTOR, T_NUM, A_FIELD, C_NONE, 0, "derate_recovery",
                        OFF(derate_recovery), GE0},

    [K_INV_EFF] = {S_INVERTER, T_NUM, A_FIELD, C_NONE, 0, "eff", OFF(inverter_eff), FRAC},
    [K_AUX_P] = {S_AUX, T_NUM, A_FIELD, C_NONE, 0, "power_W", OFF(aux_power_W), GE0},
    [K_SPEED_POINT] = {S_MODEL, T_STR, A_SPEED_POINT, C_NONE, 0, "speed_point", 0, ANY},
    [K_AUX_DC] = {S_AUX, T_INT, A_INT, C_NONE, 0, "dc_side", OFF(aux_dc_side),
                  0.0, 1.0, R_LO | R_HI},
    [K_AUX_DRIVING] = {S_AUX, T_NUM, A_FIELD, C_NONE, 0, "driving_W",
                       OFF(aux_driving_W), 0.0, 1e6, R_LO | R_HI | R_HI_OPEN},
    [K_AUX_ADDS] = {S_AUX, T_INT, A_INT, C_NONE, 0, "logged_adds", OFF(aux_logged_adds),
                    0.0, 1.0, R_LO | R_HI},
    [K_RHO_AMBIENT] = {S_ENVIRONMENT, T_INT, A_INT, C_NONE, 0,
                       "air_density_from_ambient", OFF(air_density_from_ambient),
                       0.0, 1.0, R_LO | R_HI},
    [K_PRESSURE] = {S_ENVIRONMENT, T_NUM, A_FIELD, C_NONE, 0, "air_pressure_Pa",
                    OFF(air_pressure_Pa), 3e4, 1.2e5, R_LO | R_HI},
    [K_M_LOSS_MODEL] = {S_MOTOR, T_STR, A_LOSS_MODEL, C_NONE, 0, "loss_model", 0, ANY},
    [K_M_LOSS_CU] = {S_MOTOR, T_NUM, A_FIELD, C_NONE, 0, "loss_copper",
                     OFF(motor_loss_copper), 0.0, 0.2, R_LO | R_HI},
    [K_M_LOSS_T] = {S_MOTOR, T_NUM, A_FIELD, C_NONE, 0, "loss_torque",
                    OFF(motor_loss_torque), 0.0, 0.2, R_LO | R_HI},
    [K_M_LOSS_FE] = {S_MOTOR, T_NUM, A_FIELD, C_NONE, 0, "loss_iron",
                     OFF(motor_loss_iron), 0.0, 0.2, R_LO | R_HI},
    [K_M_LOSS_W] = {S_MOTOR, T_NUM, A_FIELD, C_NONE, 0, "loss_windage",
                    OFF(motor_loss_windage), 0.0, 0.2, R_LO | R_HI},
    [K_M_LOSS_0] = {S_MOTOR, T_NUM, A_FIELD, C_NONE, 0, "loss_const",
                    OFF(motor_loss_const), 0.0, 0.2, R_LO | R_HI},
    [K_CHG_SOC] = {S_BATTERY, T_ARR1, A_T1X, C_NONE, T1_CHARGE, "charge_soc", 0,
                   0.0, 1.0, R_LO | R_HI | R_AXIS},
    [K_CHG_P] = {S_BATTERY, T_ARR1, A_T1Y, C_NONE, T1_CHARGE, "charge_power_W", 0,
                 0.0, 1e7, R_LO | R_HI},
    [K_TH_CHG_TEMP] = {S_THERMAL, T_ARR1, A_T1X, C_NONE, T1_CHARGE_FACTOR,
                       "charge_temp_C", 0, LEV_TEMP_MIN_C, LEV_TEMP_MAX_C,
                       R_LO | R_HI | R_AXIS},
    [K_TH_CHG_FACTOR] = {S_THERMAL, T_ARR1, A_T1Y, C_NONE, T1_CHARGE_FACTOR,
                         "charge_factor", 0, 0.0, 2.0, R_LO | R_HI},
    [K_BR_STRATEGY] = {S_BRAKE, T_STR, A_BRAKE, C_NONE, 0, "strategy", 0, ANY},
    [K_BR_SHARE] = {S_BRAKE, T_NUM, A_FIELD, C_NONE, 0, "regen_share",
                    OFF(regen_share), FRAC},
    [K_BR_DECEL] = {S_BRAKE, T_NUM, A_FIELD, C_NONE, 0, "regen_max_decel_mps2",
                    OFF(regen_max_decel_mps2), 0.0, 15.0, R_LO | R_HI},
    [K_BR_FADE0_KMH] = {S_BRAKE, T_NUM, A_FIELD, C_KMH, 0, "regen_fade_start_kmh",
                        OFF(regen_fade_start_mps), 0.0, 50.0, R_LO | R_HI},
    [K_BR_FADE1_KMH] = {S_BRAKE, T_NUM, A_FIELD, C_KMH, 0, "regen_fade_end_kmh",
                        OFF(regen_fade_end_mps), 0.0, 60.0, R_LO | R_HI},
    [K_BR_FADE0_MPS] = {S_BRAKE, T_NUM, A_FIELD, C_NONE, 0, "regen_fade_start_mps",
                        OFF(regen_fade_start_mps), 0.0, 50.0 / 3.6, R_LO | R_HI},
    [K_BR_FADE1_MPS] = {S_BRAKE, T_NUM, A_FIELD, C_NONE, 0, "regen_fade_end_mps",
                        OFF(regen_fade_end_mps), 0.0, 60.0 / 3.6, R_LO | R_HI},

    [K_CAP] = {S_BATTERY, T_NUM, A_FIELD, C_NONE, 0, "capacity_Ah", OFF(capacity_Ah),
               1e-3, 1e6, R_LO | R_HI},
    [K_UNITS] = {S_BATTERY, T_INT, A_LOCAL, C_NONE, 0, "units", 0, 1.0, 1000.0,
                 R_LO | R_HI},
    [K_UNIT_OCV] = {S_BATTERY, T_NUM, A_LOCAL, C_NONE, 0, "unit_ocv_V", 0, GT0},
    [K_UNIT_R] = {S_BATTERY, T_NUM, A_LOCAL, C_NONE, 0, "unit_resistance_ohm", 0, GT0},
    [K_UNIT_MASS] = {S_BATTERY, T_NUM, A_LOCAL, C_NONE, 0, "unit_mass_kg", 0, GE0},
    [K_SOC_OCV] = {S_BATTERY, T_ARR1, A_T1X, C_NONE, T1_OCV, "soc_ocv", 0,
                   0.0, 1.0, R_LO | R_HI | R_AXIS},
    [K_OCV] = {S_BATTERY, T_ARR1, A_T1Y, C_NONE, T1_OCV, "ocv_V", 0, GT0},
    [K_SOC_R] = {S_BATTERY, T_ARR1, A_T1X, C_NONE, T1_R, "soc_r", 0,
                 0.0, 1.0, R_LO | R_HI | R_AXIS},
    [K_R] = {S_BATTERY, T_ARR1, A_T1Y, C_NONE, T1_R, "r_ohm", 0, GT0},
    [K_SOC_MIN] = {S_BATTERY, T_NUM, A_FIELD, C_NONE, 0, "soc_min", OFF(soc_min),
                   0.0, 1.0, R_LO | R_HI | R_HI_OPEN},
    [K_SOC_MAX] = {S_BATTERY, T_NUM, A_FIELD, C_NONE, 0, "soc_max", OFF(soc_max), FRAC},

    /* [thermal]: the ranges are those of lev_vehicle_check, so that a bad
     * value is refused on its line */
    [K_TH_ENABLED] = {S_THERMAL, T_INT, A_INT, C_NONE, 0, "enabled", OFF(thermal),
                      0.0, 1.0, R_LO | R_HI},
    [K_TH_AMBIENT] = {S_THERMAL, T_NUM, A_FIELD, C_NONE, 0, "ambient_C",
                      OFF(ambient_C), TEMP},
    [K_TH_TEMP] = {S_THERMAL, T_ARR1, A_TEMP_AXIS, C_NONE, 0, "temp_C", 0,
                   LEV_TEMP_MIN_C, LEV_TEMP_MAX_C, R_LO | R_HI | R_AXIS},
    [K_TH_OCV_SHIFT] = {S_THERMAL, T_ARR1, A_T1Y, C_NONE, T1_OCV_SHIFT,
                        "ocv_shift_V", 0, -1e3, 1e3, R_LO | R_HI},
    [K_TH_R_FACTOR] = {S_THERMAL, T_ARR1, A_T1Y, C_NONE, T1_R_FACTOR, "r_factor",
                       0, 1e-3, 1e3, R_LO | R_HI},
    [K_TH_CAP_FACTOR] = {S_THERMAL, T_ARR1, A_T1Y, C_NONE, T1_CAP_FACTOR,
                         "capacity_factor", 0, 1e-3, 2.0, R_LO | R_HI},
    [K_TH_MAP_SOC] = {S_THERMAL, T_ARR1, A_T2X, C_NONE, T2_OCV_T, "map_soc", 0,
                      0.0, 1.0, R_LO | R_HI | R_AXIS},
    [K_TH_MAP_TEMP] = {S_THERMAL, T_ARR1, A_T2Y, C_NONE, T2_OCV_T, "map_temp_C",
                       0, LEV_TEMP_MIN_C, LEV_TEMP_MAX_C, R_LO | R_HI | R_AXIS},
    [K_TH_OCV] = {S_THERMAL, T_ARR2, A_T2Z, C_NONE, T2_OCV_T, "ocv_V", 0,
                  1e-3, 1e5, R_LO | R_HI},
    [K_TH_R] = {S_THERMAL, T_ARR2, A_T2Z, C_NONE, T2_R_T, "r_ohm", 0,
                1e-9, 1e3, R_LO | R_HI},
    [K_TH_PEUKERT_K] = {S_THERMAL, T_NUM, A_FIELD, C_NONE, 0, "peukert_exponent",
                        OFF(peukert_exponent), 1.0, 2.0, R_LO | R_HI},
    [K_TH_PEUKERT_H] = {S_THERMAL, T_NUM, A_LOCAL, C_NONE, 0,
                        "peukert_rated_hours", 0, GT0},
    [K_TH_PEUKERT_A] = {S_THERMAL, T_NUM, A_FIELD, C_NONE, 0, "peukert_ref_A",
                        OFF(peukert_ref_A), 1e-3, 1e6, R_LO | R_HI},
    [K_TH_MASS] = {S_THERMAL, T_NUM, A_FIELD, C_NONE, 0, "battery_mass_kg",
                   OFF(battery_mass_kg), 0.1, 1e5, R_LO | R_HI},
    [K_TH_CP] = {S_THERMAL, T_NUM, A_FIELD, C_NONE, 0, "battery_cp_J_per_kgK",
                 OFF(battery_cp_JpkgK), 100.0, 1e4, R_LO | R_HI},
    [K_TH_UA] = {S_THERMAL, T_NUM, A_FIELD, C_NONE, 0, "battery_ua_W_per_K",
                 OFF(battery_ua_WpK), GE0},
    [K_TH_UA_CABIN] = {S_THERMAL, T_NUM, A_FIELD, C_NONE, 0,
                       "battery_ua_cabin_W_per_K", OFF(battery_ua_cabin_WpK), GE0},
    [K_TH_COMFORT] = {S_THERMAL, T_NUM, A_FIELD, C_NONE, 0, "comfort_C",
                      OFF(comfort_C), TEMP},
    [K_TH_DEADBAND] = {S_THERMAL, T_NUM, A_FIELD, C_NONE, 0, "deadband_K",
                       OFF(climate_deadband_K), 0.0, 40.0, R_LO | R_HI},
    [K_TH_HEAT] = {S_THERMAL, T_NUM, A_FIELD, C_NONE, 0, "heating_W_per_K",
                   OFF(heating_WpK), GE0},
    [K_TH_HEAT_MAX] = {S_THERMAL, T_NUM, A_FIELD, C_NONE, 0, "heating_max_W",
                       OFF(heating_max_W), GE0},
    [K_TH_COOL] = {S_THERMAL, T_NUM, A_FIELD, C_NONE, 0, "cooling_W_per_K",
                   OFF(cooling_WpK), GE0},
    [K_TH_COOL_MAX] = {S_THERMAL, T_NUM, A_FIELD, C_NONE, 0, "cooling_max_W",
                       OFF(cooling_max_W), GE0},
};

/* ------------------------------------------------------------------ */
/* Parse state                                                          */
/* ------------------------------------------------------------------ */

enum value_kind { V_NUM, V_STR, V_BOOL, V_WORD, V_ARR1, V_ARR2 };

/* The value of the statement being read.  Arrays keep the line of every
 * element so that a range error points at the element. */
typedef struct value {
    int kind;
    double num;
    char str[MAX_STR];
    int n;             /* elements of a 1-D array      */
    int rows, cols;    /* shape of a 2-D array         */
    double d[MAX_CELLS];
    int dline[MAX_CELLS];
    int rline[LEV_TABLE2_MAX];
    double rowbuf[LEV_TABLE2_MAX];
    int rowline[LEV_TABLE2_MAX];
} value;

typedef struct ctx {
    const char *file;     /* for messages                         */
    const char *dir;      /* map files are relative to it         */
    int set_mode;         /* lev_vehicle_set: lines reported as 0 */
    int base_line;        /* line of `base = "NAME"`, 0: none      */
    int base_thesis;      /* the base named is a thesis preset    */
    lev_error *err;
    const lev_vehicle *base;
    lev_vehicle_derived *der;
    lev_vehicle work;     /* the result being built               */
    lev_vehicle defbase;  /* base when the caller gives none      */

    int given[K_COUNT];
    int line[K_COUNT];
    double num[K_COUNT];
    int section_line[S_COUNT];

    double tyre_w, tyre_aspect, tyre_rim; /* parsed tyre code        */
    char tyre[MAX_STR];

    /* table parts as given, combined with the current tables at finish */
    lev_table1 t1[T1_COUNT];
    int t1_nx[T1_COUNT], t1_ny[T1_COUNT];
    lev_table2 t2[T2_COUNT];
    int t2_nx[T2_COUNT], t2_ny[T2_COUNT], t2_rows[T2_COUNT],
        t2_cols[T2_COUNT], t2_file[T2_COUNT];
    lev_table2 tmp2;

    /* lexer */
    const char *p;
    int lineno;
    value val;
} ctx;

/* ------------------------------------------------------------------ */
/* Errors and notes                                                     */
/* ------------------------------------------------------------------ */

static void key_field(int key, char *buf, size_t size)
{
    snprintf(buf, size, "%s.%s", SECTION_NAMES[KEYS[key].sect], KEYS[key].key);
}

static int vfail(ctx *c, int status, int line, const char *field,
                 const char *fmt, va_list ap)
{
    char text[400];
    vsnprintf(text, sizeof text, fmt, ap);
    return lev_fail(c->err, status, c->file, c->set_mode ? 0 : line, field,
                    "%s", text);
}

static int fail_at(ctx *c, int status, int line, const char *field,
                   const char *fmt, ...) LEV_PRINTF(5, 6);
static int fail_at(ctx *c, int status, int line, const char *field,
                   const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int st = vfail(c, status, line, field, fmt, ap);
    va_end(ap);
    return st;
}

static int failk(ctx *c, int status, int line, int key, const char *fmt, ...)
    LEV_PRINTF(5, 6);
static int failk(ctx *c, int status, int line, int key, const char *fmt, ...)
{
    char field[96];
    key_field(key, field, sizeof field);
    va_list ap;
    va_start(ap, fmt);
    int st = vfail(c, status, line, field, fmt, ap);
    va_end(ap);
    return st;
}

static void note(ctx *c, const char *fmt, ...) LEV_PRINTF(2, 3);
static void note(ctx *c, const char *fmt, ...)
{
    char *notes = c->der->notes;
    size_t size = sizeof c->der->notes, used = strlen(notes);
    if (used + 1 >= size)
        return;
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(notes + used, size - used, fmt, ap);
    va_end(ap);
    if (n < 0)
        return;
    used += (size_t)n;
    if (used + 1 < size) {
        notes[used] = '\n';
        notes[used + 1] = '\0';
    } else {
        notes[size - 1] = '\0';
    }
}

/* ------------------------------------------------------------------ */
/* Small text helpers                                                   */
/* ------------------------------------------------------------------ */

static int is_bare(char ch)
{
    unsigned char u = (unsigned char)ch;
    return isalnum(u) || ch == '_' || ch == '-';
}

/* end of a number or word token */
static int is_delim(char ch)
{
    return ch == '\0' || ch == ' ' || ch == '\t' || ch == '\r' ||
           ch == '\n' || ch == '#' || ch == ',' || ch == ']' || ch == '[';
}

/* 1 when s[0..len) is a TOML decimal integer or float: an optional sign,
 * "0" or a digit string without a leading zero, then a fraction (a dot with
 * digits on both sides) and/or an exponent; or TOML's inf / nan.  No
 * underscores (a levsim restriction), no hex, octal or binary. */
static int toml_number(const char *s, size_t len)
{
    size_t i = 0;
    if (i < len && (s[i] == '+' || s[i] == '-'))
        i++;
    if (len - i == 3 && (memcmp(s + i, "inf", 3) == 0 || memcmp(s + i, "nan", 3) == 0))
        return 1;
    size_t d0 = i;
    while (i < len && isdigit((unsigned char)s[i]))
        i++;
    if (i == d0 || (s[d0] == '0' && i - d0 > 1))
        return 0; /* no digit, or a leading zero */
    if (i < len && s[i] == '.') {
        size_t f0 = ++i;
        while (i < len && isdigit((unsigned char)s[i]))
            i++;
        if (i == f0)
            return 0; /* "9." */
    }
    if (i < len && (s[i] == 'e' || s[i] == 'E')) {
        i++;
        if (i < len && (s[i] == '+' || s[i] == '-'))
            i++;
        size_t e0 = i;
        while (i < len && isdigit((unsigned char)s[i]))
            i++;
        if (i == e0)
            return 0;
    }
    return i == len;
}

int vt_scan_number(const char *s, size_t len, double *x)
{
    /* the TOML grammar is checked by the caller (toml_number) where it
     * applies; the value is read whatever the C locale */
    if (len == 0 || len >= 80)
        return 1;
    return lev_scan_double(s, len, x);
}

/* Optimal string alignment distance (edits and transpositions), for "did
 * you mean"; large when a string is too long to matter. */
static int edit_distance(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b);
    if (la > 40 || lb > 40)
        return 99;
    unsigned char d[41][41];
    for (size_t i = 0; i <= la; i++)
        d[i][0] = (unsigned char)i;
    for (size_t j = 0; j <= lb; j++)
        d[0][j] = (unsigned char)j;
    for (size_t i = 1; i <= la; i++) {
        for (size_t j = 1; j <= lb; j++) {
            int cost = a[i - 1] != b[j - 1];
            int best = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < best)
                best = d[i][j - 1] + 1;
            if (d[i - 1][j - 1] + cost < best)
                best = d[i - 1][j - 1] + cost;
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] &&
                d[i - 2][j - 2] + 1 < best)
                best = d[i - 2][j - 2] + 1;
            d[i][j] = (unsigned char)best;
        }
    }
    return d[la][lb];
}

static int find_section(const char *name)
{
    for (int s = 0; s < S_COUNT; s++)
        if (strcmp(SECTION_NAMES[s], name) == 0)
            return s;
    return -1;
}

static int find_key(int sect, const char *name)
{
    for (int k = 0; k < K_COUNT; k++)
        if (KEYS[k].sect == sect && strcmp(KEYS[k].key, name) == 0)
            return k;
    return -1;
}

/* The known key of `sect` nearest to `name`, or -1: a small edit distance,
 * or the key with its unit suffix left out ("mass" -> "mass_kg"). */
static int nearest_key(int sect, const char *name)
{
    size_t len = strlen(name);
    int best = -1, best_d = 99;
    for (int k = 0; k < K_COUNT; k++) {
        if (KEYS[k].sect != sect)
            continue;
        const char *known = KEYS[k].key;
        int d = edit_distance(name, known);
        if (len > 0 && strncmp(known, name, len) == 0 && known[len] == '_' &&
            strchr(known + len + 1, '_') == NULL)
            d = 1; /* only the unit suffix is missing */
        if (d < best_d) {
            best_d = d;
            best = k;
        }
    }
    int limit = len >= 6 ? 2 : 1;
    return best_d <= limit && (size_t)best_d < len ? best : -1;
}

static int unknown_key(ctx *c, int line, int sect, const char *name)
{
    char field[200];
    snprintf(field, sizeof field, "%s.%s", SECTION_NAMES[sect], name);
    for (int s = 0; s < S_COUNT; s++) {
        if (s != sect && find_key(s, name) >= 0)
            return fail_at(c, LEV_E_UNKNOWN, line, field,
                           "unknown key '%s' in [%s]; it belongs in [%s]",
                           name, SECTION_NAMES[sect], SECTION_NAMES[s]);
    }
    size_t nl = strlen(name);
    if ((nl > 6 && strcmp(name + nl - 6, ".scale") == 0) ||
        (nl > 11 && strcmp(name + nl - 11, ".loss_scale") == 0))
        return fail_at(c, LEV_E_UNKNOWN, line, field,
                       "'%s' is a parameter of levsim sweep and levsim fit "
                       "(--param %s=...), not a vehicle key: set the table "
                       "itself, or write the scaled vehicle with levsim fit "
                       "--vehicle-out", field, field);
    int k = nearest_key(sect, name);
    if (k >= 0)
        return fail_at(c, LEV_E_UNKNOWN, line, field,
                       "unknown key '%s' in [%s]; did you mean '%s'?", name,
                       SECTION_NAMES[sect], KEYS[k].key);
    return fail_at(c, LEV_E_UNKNOWN, line, field,
                   "unknown key '%s' in [%s] (docs/vehicle-file.md lists "
                   "the keys)",
                   name, SECTION_NAMES[sect]);
}

static int unknown_section(ctx *c, int line, const char *name)
{
    int best = -1, best_d = 99;
    for (int s = 0; s < S_COUNT; s++) {
        int d = edit_distance(name, SECTION_NAMES[s]);
        if (d < best_d) {
            best_d = d;
            best = s;
        }
    }
    if (best >= 0 && best_d <= 2 && (size_t)best_d < strlen(name))
        return fail_at(c, LEV_E_UNKNOWN, line, "",
                       "unknown section [%s]; did you mean [%s]?", name,
                       SECTION_NAMES[best]);
    char list[200] = "";
    size_t used = 0;
    for (int s = 0; s < S_COUNT && used < sizeof list; s++)
        used += (size_t)snprintf(list + used, sizeof list - used, "%s[%s]",
                                 s ? ", " : "", SECTION_NAMES[s]);
    return fail_at(c, LEV_E_UNKNOWN, line, "",
                   "unknown section [%s] (sections: %s)", name, list);
}

/* ------------------------------------------------------------------ */
/* Lexer                                                                */
/* ------------------------------------------------------------------ */

static void skip_blank(ctx *c)
{
    while (*c->p == ' ' || *c->p == '\t')
        c->p++;
}

static int at_line_end(const ctx *c)
{
    char ch = *c->p;
    return ch == '\0' || ch == '\n' || ch == '#' ||
           (ch == '\r' && c->p[1] == '\n');
}

/* Consumes one line end; at '\0' does nothing. */
static int newline(ctx *c, const char *field)
{
    if (*c->p == '\r') {
        if (c->p[1] != '\n')
            return fail_at(c, LEV_E_PARSE, c->lineno, field,
                           "carriage return without a line feed");
        c->p++;
    }
    if (*c->p == '\n') {
        c->p++;
        c->lineno++;
    }
    return LEV_OK;
}

static void skip_comment(ctx *c)
{
    if (*c->p == '#')
        while (*c->p && *c->p != '\n' && *c->p != '\r')
            c->p++;
}

/* After a statement: blanks, an optional comment, then the line end. */
static int end_statement(ctx *c, const char *field, const char *after)
{
    skip_blank(c);
    skip_comment(c);
    if (*c->p == '\0')
        return LEV_OK;
    if (*c->p == '\n' || *c->p == '\r')
        return newline(c, field);
    const char *s = c->p;
    size_t n = 0;
    while (s[n] && s[n] != '\n' && s[n] != '\r' && n < 40)
        n++;
    /* "mass_kg = 898,5": say what the ',5' most likely is */
    int comma = s[0] == ',' && isdigit((unsigned char)s[1]) &&
                c->val.kind == V_NUM && strcmp(after, "the value") == 0;
    return fail_at(c, LEV_E_PARSE, c->lineno, field,
                   "unexpected text after %s: '%.*s'%s", after, (int)n, s,
                   comma ? " (a decimal comma? write decimals with '.')" : "");
}

/* Inside arrays: blanks, comments and line ends. */
static int skip_space_nl(ctx *c, const char *field)
{
    for (;;) {
        skip_blank(c);
        skip_comment(c);
        if (*c->p == '\n' || *c->p == '\r') {
            int st = newline(c, field);
            if (st)
                return st;
            continue;
        }
        return LEV_OK;
    }
}

static void put_utf8(unsigned long cp, char *out, size_t *n)
{
    if (cp < 0x80) {
        out[(*n)++] = (char)cp;
    } else if (cp < 0x800) {
        out[(*n)++] = (char)(0xC0 | (cp >> 6));
        out[(*n)++] = (char)(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
        out[(*n)++] = (char)(0xE0 | (cp >> 12));
        out[(*n)++] = (char)(0x80 | ((cp >> 6) & 0x3F));
        out[(*n)++] = (char)(0x80 | (cp & 0x3F));
    } else {
        out[(*n)++] = (char)(0xF0 | (cp >> 18));
        out[(*n)++] = (char)(0x80 | ((cp >> 12) & 0x3F));
        out[(*n)++] = (char)(0x80 | ((cp >> 6) & 0x3F));
        out[(*n)++] = (char)(0x80 | (cp & 0x3F));
    }
}

/* A "basic" (escapes) or 'literal' string on one line. */
static int read_string(ctx *c, const char *field)
{
    value *v = &c->val;
    char quote = *c->p++;
    int line = c->lineno;
    size_t n = 0;
    for (;;) {
        unsigned char ch = (unsigned char)*c->p;
        if (ch == '\0' || ch == '\n' || ch == '\r')
            return fail_at(c, LEV_E_PARSE, line, field,
                           "unterminated string: no closing %c on the line",
                           quote);
        if (ch == (unsigned char)quote) {
            c->p++;
            break;
        }
        if ((ch < 0x20 && ch != '\t') || ch == 0x7F)
            return fail_at(c, LEV_E_PARSE, line, field,
                           "control character 0x%02X in a string", ch);
        if (n + 5 >= MAX_STR)
            return fail_at(c, LEV_E_PARSE, line, field,
                           "string too long (at most %d bytes)", MAX_STR - 5);
        if (quote == '"' && ch == '\\') {
            char e = c->p[1];
            c->p += 2;
            switch (e) {
            case 'b': v->str[n++] = '\b'; break;
            case 't': v->str[n++] = '\t'; break;
            case 'n': v->str[n++] = '\n'; break;
            case 'f': v->str[n++] = '\f'; break;
            case 'r': v->str[n++] = '\r'; break;
            case '"': v->str[n++] = '"'; break;
            case '\\': v->str[n++] = '\\'; break;
            case 'u':
            case 'U': {
                int digits = e == 'u' ? 4 : 8;
                unsigned long cp = 0;
                for (int i = 0; i < digits; i++) {
                    char h = c->p[i];
                    if (!isxdigit((unsigned char)h))
                        return fail_at(c, LEV_E_PARSE, line, field,
                                       "\\%c needs %d hex digits", e, digits);
                    cp = cp * 16 + (unsigned long)(isdigit((unsigned char)h)
                                                       ? h - '0'
                                                       : tolower((unsigned char)h) - 'a' + 10);
                }
                c->p += digits;
                if (cp == 0 || (cp >= 0xD800 && cp <= 0xDFFF) || cp > 0x10FFFF)
                    return fail_at(c, LEV_E_PARSE, line, field,
                                   "\\%c escape U+%04lX is not allowed", e, cp);
                put_utf8(cp, v->str, &n);
                break;
            }
            default:
                return fail_at(c, LEV_E_PARSE, line, field,
                               "invalid escape '\\%c' in a string",
                               e ? e : '0');
            }
            continue;
        }
        v->str[n++] = (char)ch;
        c->p++;
    }
    v->str[n] = '\0';
    v->kind = V_STR;
    return LEV_OK;
}

static int unterminated(ctx *c, int open_line, const char *field)
{
    return fail_at(c, LEV_E_PARSE, open_line, field,
                   "unterminated array: no ']' for the '[' on line %d",
                   open_line);
}

/* Numbers up to ']' (the '[' is consumed).  At most `max` of them. */
static int read_numbers(ctx *c, const char *field, int open_line, int max,
                        double *d, int *dline, int *count, const char *what)
{
    int n = 0;
    *count = 0;
    for (;;) {
        int st = skip_space_nl(c, field);
        if (st)
            return st;
        char ch = *c->p;
        if (ch == '\0')
            return unterminated(c, open_line, field);
        if (ch == ']') {
            c->p++;
            *count = n;
            return LEV_OK;
        }
        if (ch == '[')
            return fail_at(c, LEV_E_PARSE, c->lineno, field,
                           "element %d: expected a number, got an array "
                           "(arrays nest at most two deep)",
                           n + 1);
        if (ch == '"' || ch == '\'')
            return fail_at(c, LEV_E_PARSE, c->lineno, field,
                           "element %d: expected a number, got a string",
                           n + 1);
        if (ch == ',')
            return fail_at(c, LEV_E_PARSE, c->lineno, field,
                           "element %d: missing value before ','", n + 1);
        int el_line = c->lineno;
        const char *s = c->p;
        while (!is_delim(*c->p))
            c->p++;
        size_t len = (size_t)(c->p - s);
        double x = 0.0;
        int r = toml_number(s, len) ? vt_scan_number(s, len, &x) : 1;
        if (r == 1)
            return fail_at(c, LEV_E_PARSE, el_line, field,
                           "element %d: expected a number as TOML writes one "
                           "(e.g. 12, -0.5, 1e-3; no leading zero, digits on "
                           "both sides of the dot), got '%.*s'", n + 1,
                           len > 40 ? 40 : (int)len, s);
        if (r == 2)
            return fail_at(c, LEV_E_INVALID, el_line, field,
                           "element %d is NaN: only finite numbers are "
                           "allowed",
                           n + 1);
        if (r == 3)
            return fail_at(c, LEV_E_INVALID, el_line, field,
                           "element %d is infinite or beyond the range of "
                           "a double",
                           n + 1);
        if (n == max)
            return fail_at(c, LEV_E_RANGE, el_line, field,
                           "too many values: at most %d %s", max, what);
        d[n] = x;
        dline[n] = el_line;
        n++;
        st = skip_space_nl(c, field);
        if (st)
            return st;
        ch = *c->p;
        if (ch == ',') {
            c->p++;
            continue;
        }
        if (ch == ']') {
            c->p++;
            *count = n;
            return LEV_OK;
        }
        if (ch == '\0')
            return unterminated(c, open_line, field);
        return fail_at(c, LEV_E_PARSE, c->lineno, field,
                       "expected ',' or ']' after element %d (is the '[' "
                       "on line %d missing its ']'?)",
                       n, open_line);
    }
}

static int read_array(ctx *c, int key, const char *field)
{
    value *v = &c->val;
    int open_line = c->lineno;
    c->p++;
    int st = skip_space_nl(c, field);
    if (st)
        return st;
    if (KEYS[key].type == T_ARR1) {
        if (*c->p == '[')
            return fail_at(c, LEV_E_PARSE, c->lineno, field,
                           "expected an array of numbers, got an array of "
                           "arrays");
        v->kind = V_ARR1;
        st = read_numbers(c, field, open_line, LEV_TABLE1_MAX, v->d, v->dline,
                          &v->n, "in a table");
        if (!st && v->n == 0)
            return fail_at(c, LEV_E_PARSE, open_line, field,
                           "empty array: give at least one value");
        return st;
    }
    v->kind = V_ARR2;
    v->rows = v->cols = 0;
    if (*c->p != '[' && *c->p != ']' && *c->p != '\0')
        return fail_at(c, LEV_E_PARSE, c->lineno, field,
                       "expected a map: an array of rows, [[...], [...]]");
    for (;;) {
        st = skip_space_nl(c, field);
        if (st)
            return st;
        char ch = *c->p;
        if (ch == '\0')
            return unterminated(c, open_line, field);
        if (ch == ']') {
            c->p++;
            break;
        }
        if (ch != '[')
            return fail_at(c, LEV_E_PARSE, c->lineno, field,
                           "row %d: expected a row '[...]' of the map",
                           v->rows + 1);
        if (v->rows == LEV_TABLE2_MAX)
            return fail_at(c, LEV_E_RANGE, c->lineno, field,
                           "too many rows: at most %d", LEV_TABLE2_MAX);
        int row_line = c->lineno;
        c->p++;
        int n = 0;
        st = read_numbers(c, field, row_line, LEV_TABLE2_MAX, v->rowbuf,
                          v->rowline, &n, "in a row");
        if (st)
            return st;
        if (n == 0)
            return fail_at(c, LEV_E_PARSE, row_line, field, "row %d is empty",
                           v->rows + 1);
        if (v->rows == 0)
            v->cols = n;
        else if (n != v->cols)
            return fail_at(c, LEV_E_PARSE, row_line, field,
                           "ragged map: row %d has %d value%s, row 1 has %d",
                           v->rows + 1, n, n == 1 ? "" : "s", v->cols);
        for (int j = 0; j < n; j++) {
            v->d[v->rows * v->cols + j] = v->rowbuf[j];
            v->dline[v->rows * v->cols + j] = v->rowline[j];
        }
        v->rline[v->rows++] = row_line;
        st = skip_space_nl(c, field);
        if (st)
            return st;
        ch = *c->p;
        if (ch == ',') {
            c->p++;
            continue;
        }
        if (ch == ']') {
            c->p++;
            break;
        }
        if (ch == '\0')
            return unterminated(c, open_line, field);
        return fail_at(c, LEV_E_PARSE, c->lineno, field,
                       "expected ',' or ']' after row %d (is the '[' on "
                       "line %d missing its ']'?)",
                       v->rows, open_line);
    }
    if (v->rows == 0)
        return fail_at(c, LEV_E_PARSE, open_line, field,
                       "empty map: give at least one row");
    return LEV_OK;
}

static const char *type_name(int type)
{
    switch (type) {
    case T_NUM: return "a number";
    case T_INT: return "a whole number";
    case T_STR: return "a string";
    case T_ARR1: return "an array of numbers";
    default: return "a map (an array of rows)";
    }
}

/* Reads the value at c->p for `key`.  `raw_strings`: a string key takes
 * the rest of the text as it is when it is not quoted (--set). */
static int read_value(ctx *c, int key, int raw_strings)
{
    value *v = &c->val;
    char field[96];
    key_field(key, field, sizeof field);
    char ch = *c->p;
    if (ch == '[') {
        if (KEYS[key].type != T_ARR1 && KEYS[key].type != T_ARR2)
            return fail_at(c, LEV_E_PARSE, c->lineno, field,
                           "expected %s, got an array",
                           type_name(KEYS[key].type));
        return read_array(c, key, field);
    }
    if (ch == '"' || ch == '\'')
        return read_string(c, field);
    if (raw_strings && KEYS[key].type == T_STR) {
        size_t n = strlen(c->p);
        while (n > 0 && isspace((unsigned char)c->p[n - 1]))
            n--;
        if (n >= MAX_STR - 5)
            return fail_at(c, LEV_E_PARSE, 0, field,
                           "string too long (at most %d bytes)", MAX_STR - 5);
        memcpy(v->str, c->p, n);
        v->str[n] = '\0';
        c->p += n;
        v->kind = V_STR;
        return LEV_OK;
    }
    const char *s = c->p;
    while (!is_delim(*c->p))
        c->p++;
    size_t len = (size_t)(c->p - s);
    if (len == 0)
        return fail_at(c, LEV_E_PARSE, c->lineno, field,
                       "expected a value, got '%c'", *s);
    size_t keep = len < MAX_STR - 1 ? len : MAX_STR - 1;
    memcpy(v->str, s, keep);
    v->str[keep] = '\0';
    if (strcmp(v->str, "true") == 0 || strcmp(v->str, "false") == 0) {
        v->kind = V_BOOL;
        return LEV_OK;
    }
    int r = vt_scan_number(s, len, &v->num);
    /* what starts as a number must be one as TOML writes it (0x1p10, 9.,
     * 0900 are not) */
    int numeric = isdigit((unsigned char)s[0]) ||
                  (len > 1 && (s[0] == '+' || s[0] == '-' || s[0] == '.') &&
                   (isdigit((unsigned char)s[1]) || s[1] == '.'));
    for (size_t i = 0; numeric && i < len; i++)
        numeric = isxdigit((unsigned char)s[i]) || strchr("+-.xXpP", s[i]);
    if ((r != 1 || numeric) && !toml_number(s, len))
        return fail_at(c, LEV_E_PARSE, c->lineno, field,
                       "'%s' is not a number as TOML writes one (e.g. 12, "
                       "-0.5, 1e-3; no leading zero, digits on both sides of "
                       "the dot, no hexadecimal)",
                       v->str);
    if (r == 2)
        return fail_at(c, LEV_E_INVALID, c->lineno, field,
                       "NaN is not allowed: give a finite number");
    if (r == 3)
        return fail_at(c, LEV_E_INVALID, c->lineno, field,
                       "'%s' is infinite or beyond the range of a double: "
                       "give a finite number",
                       v->str);
    v->kind = r == 0 ? V_NUM : V_WORD;
    return LEV_OK;
}

/* ------------------------------------------------------------------ */
/* Values into the vehicle                                              */
/* ------------------------------------------------------------------ */

static int in_range(const key_spec *k, double x)
{
    if (k->flags & R_LO) {
        if ((k->flags & R_LO_OPEN) ? !(x > k->lo) : !(x >= k->lo))
            return 0;
    }
    if (k->flags & R_HI) {
        if ((k->flags & R_HI_OPEN) ? !(x < k->hi) : !(x <= k->hi))
            return 0;
    }
    return 1;
}

static void range_text(const key_spec *k, char *buf, size_t size)
{
    unsigned f = k->flags;
    if ((f & R_LO) && (f & R_HI))
        snprintf(buf, size, "in %c%g, %g%c", (f & R_LO_OPEN) ? '(' : '[',
                 k->lo, k->hi, (f & R_HI_OPEN) ? ')' : ']');
    else if (f & R_LO)
        snprintf(buf, size, "%s %g", (f & R_LO_OPEN) ? ">" : ">=", k->lo);
    else if (f & R_HI)
        snprintf(buf, size, "%s %g", (f & R_HI_OPEN) ? "<" : "<=", k->hi);
    else
        snprintf(buf, size, "finite");
}

/* Checks the elements of an array value for `key`: range and, for axes,
 * strictly increasing.  Returns the status and fills msg / *bad. cols > 0:
 * a map, elements named by row and column. */
static int check_elements(int key, const double *d, int n, int cols,
                          char *msg, size_t size, int *bad)
{
    const key_spec *k = &KEYS[key];
    char where[48], range[64];
    for (int i = 0; i < n; i++) {
        if (cols > 0)
            snprintf(where, sizeof where, "row %d, column %d", i / cols + 1,
                     i % cols + 1);
        else
            snprintf(where, sizeof where, "element %d", i + 1);
        if (!in_range(k, d[i])) {
            range_text(k, range, sizeof range);
            snprintf(msg, size, "%s must be %s, got %.17g", where, range,
                     d[i]);
            *bad = i;
            return LEV_E_INVALID;
        }
        if ((k->flags & R_AXIS) && i > 0 && !(d[i] > d[i - 1])) {
            snprintf(msg, size,
                     "axis must be strictly increasing: element %d (%.17g) is "
                     "not above element %d (%.17g)",
                     i + 1, d[i], i, d[i - 1]);
            *bad = i;
            return LEV_E_INVALID;
        }
    }
    return LEV_OK;
}

static lev_table1 *table1_of(lev_vehicle *v, int t)
{
    switch (t) {
    case T1_GEAR_EFF: return &v->gearbox_eff;
    case T1_MOTOR_PEAK: return &v->motor_peak_torque;
    case T1_OCV: return &v->battery_ocv;
    case T1_R: return &v->battery_r;
    case T1_CHARGE: return &v->charge_power_W;
    case T1_CHARGE_FACTOR: return &v->charge_factor_T;
    case T1_OCV_SHIFT: return &v->ocv_shift_T;
    case T1_R_FACTOR: return &v->r_factor_T;
    default: return &v->capacity_factor_T;
    }
}

static lev_table2 *table2_of(lev_vehicle *v, int t)
{
    switch (t) {
    case T2_CVT: return &v->cvt_map;
    case T2_MOTOR_EFF: return &v->motor_eff;
    case T2_OCV_T: return &v->battery_ocv_T;
    default: return &v->battery_r_T;
    }
}

static int parse_digits(const char **pp, double *x)
{
    const char *p = *pp, *s = p;
    while (isdigit((unsigned char)*p))
        p++;
    if (p == s || p - s > 4)
        return 0;
    if (*p == '.' && isdigit((unsigned char)p[1])) {
        p++;
        while (isdigit((unsigned char)*p))
            p++;
    }
    char buf[16];
    size_t n = (size_t)(p - s);
    if (n >= sizeof buf)
        return 0;
    memcpy(buf, s, n);
    buf[n] = '\0';
    if (lev_scan_double(buf, n, x))
        return 0;
    *pp = p;
    return 1;
}

/* ISO metric tyre size: [P|LT|T|ST]width/aspect[ ][Z]R|D|B|-rim, optionally
 * followed by a service description ("62T").  1 when it reads. */
static int parse_tyre(const char *s, double *w, double *aspect, double *rim)
{
    const char *p = s;
    while (*p == ' ')
        p++;
    for (int i = 0; i < 2 && isalpha((unsigned char)*p); i++)
        p++;
    if (!parse_digits(&p, w) || *p != '/')
        return 0;
    p++;
    if (!parse_digits(&p, aspect))
        return 0;
    while (*p == ' ')
        p++;
    if (*p == '-') {
        p++;
    } else {
        if (toupper((unsigned char)*p) == 'Z')
            p++;
        int ch = toupper((unsigned char)*p);
        if (ch != 'R' && ch != 'D' && ch != 'B')
            return 0;
        p++;
    }
    while (*p == ' ')
        p++;
    if (!parse_digits(&p, rim))
        return 0;
    while (*p == ' ')
        p++;
    if (isdigit((unsigned char)*p)) { /* load index (or dual "62/60") */
        while (isdigit((unsigned char)*p) || *p == '/')
            p++;
        while (*p == ' ')
            p++;
        if (!isalpha((unsigned char)*p)) /* then the speed symbol */
            return 0;
        p++;
        while (*p == ' ')
            p++;
    }
    return *p == '\0';
}

static void resolve_path(const char *dir, const char *name, char *out,
                         size_t size, int *too_long)
{
    int absolute = name[0] == '/' || name[0] == '\\' ||
                   (isalpha((unsigned char)name[0]) && name[1] == ':');
    int n;
    if (!dir || !*dir || absolute)
        n = snprintf(out, size, "%s", name);
    else
        n = snprintf(out, size, "%s/%s", dir, name);
    *too_long = n < 0 || (size_t)n >= size;
}

static int load_map_file(ctx *c, int key, int line)
{
    int t = KEYS[key].tab;
    const int *keys = T2_KEYS[t];
    char path[1024];
    int too_long;
    resolve_path(c->dir, c->val.str, path, sizeof path, &too_long);
    if (too_long)
        return failk(c, LEV_E_INVALID, line, key, "map file path too long");
    if (!c->val.str[0])
        return failk(c, LEV_E_INVALID, line, key, "empty file name");
    char *text = NULL;
    lev_error e;
    lev_error_clear(&e);
    int st = lev_read_file(path, &text, NULL, &e);
    if (st)
        return failk(c, st, line, key, "%s", e.message);
    lev_table2 *m = &c->t2[t];
    int rl[LEV_TABLE2_MAX], hl = 0;
    st = vt_map_parse(text, path, m, rl, &hl, &e);
    free(text);
    if (st)
        return failk(c, st, line, key, "%s", e.message);
    /* the values must pass the same checks as inline arrays */
    char msg[200], zf[96];
    int bad = 0;
    if ((st = check_elements(keys[0], m->x, m->nx, 0, msg, sizeof msg, &bad)))
        return failk(c, st, line, key, "%s:%d: x axis (%s): %s", path,
                     rl[bad], KEYS[keys[0]].key, msg);
    if ((st = check_elements(keys[1], m->y, m->ny, 0, msg, sizeof msg, &bad)))
        return failk(c, st, line, key, "%s:%d: y axis (%s): %s", path, hl,
                     KEYS[keys[1]].key, msg);
    if ((st = check_elements(keys[2], m->z, m->nx * m->ny, m->ny, msg,
                             sizeof msg, &bad))) {
        key_field(keys[2], zf, sizeof zf);
        return failk(c, st, line, key, "%s:%d: %s: %s", path,
                     rl[bad / m->ny], zf, msg);
    }
    c->t2_nx[t] = c->t2_rows[t] = m->nx;
    c->t2_ny[t] = c->t2_cols[t] = m->ny;
    c->t2_file[t] = 1;
    return LEV_OK;
}

static const char *kind_text(const value *v, char *buf, size_t size)
{
    switch (v->kind) {
    case V_NUM: snprintf(buf, size, "a number (%.60s)", v->str); break;
    case V_STR: snprintf(buf, size, "a string (\"%.60s\")", v->str); break;
    case V_BOOL: snprintf(buf, size, "%.60s", v->str); break;
    case V_WORD: snprintf(buf, size, "'%.60s'", v->str); break;
    case V_ARR1: snprintf(buf, size, "an array"); break;
    default: snprintf(buf, size, "a map"); break;
    }
    return buf;
}

static double convert(int conv, double x)
{
    switch (conv) {
    case C_KMH: return x / KMH_PER_MPS;
    case C_RPM: return x * RPM_TO_RADPS;
    case C_PCT: return atan(x / 100.0);
    case C_DEG: return x * DEG_TO_RAD;
    case C_PER_KMH: return x * KMH_PER_MPS;               /* N/(km/h) -> N s/m */
    case C_PER_KMH2: return x * KMH_PER_MPS * KMH_PER_MPS; /* N/(km/h)^2       */
    default: return x;
    }
}

/* Stores the value just read for `key` given on `line`. */
static int apply(ctx *c, int key, int line)
{
    const key_spec *k = &KEYS[key];
    value *v = &c->val;
    lev_vehicle *w = &c->work;
    char buf[96], range[64], msg[200];
    c->given[key] = 1;
    c->line[key] = line;

    if (k->type == T_NUM || k->type == T_INT) {
        if (v->kind != V_NUM)
            return failk(c, LEV_E_PARSE, line, key, "expected %s, got %s",
                         type_name(k->type), kind_text(v, buf, sizeof buf));
        if (!in_range(k, v->num)) {
            range_text(k, range, sizeof range);
            return failk(c, LEV_E_INVALID, line, key, "must be %s, got %s",
                         range, v->str);
        }
        if (k->type == T_INT && v->num != floor(v->num))
            return failk(c, LEV_E_INVALID, line, key,
                         "must be a whole number, got %s", v->str);
        c->num[key] = v->num;
    } else if (k->type == T_STR) {
        if (v->kind == V_WORD)
            return failk(c, LEV_E_PARSE, line, key,
                         "expected a string: write it in double quotes, "
                         "\"%s\"",
                         v->str);
        if (v->kind != V_STR)
            return failk(c, LEV_E_PARSE, line, key, "expected a string, got %s",
                         kind_text(v, buf, sizeof buf));
    } else {
        /* A number, string or word given for a table key used to fall
         * through to the elements of whatever array was read last: with
         * "eff_ratio = [0.5, 0.9]" then "eff = 0.97", gearbox.eff silently
         * became [0.5, 0.9] (tests/catalogue: "scalar for an array"). */
        int want = k->type == T_ARR2 ? V_ARR2 : V_ARR1;
        if (v->kind != want)
            return failk(c, LEV_E_PARSE, line, key,
                         "expected %s, got %s%s", type_name(k->type),
                         kind_text(v, buf, sizeof buf),
                         v->kind == V_NUM && k->type == T_ARR1
                             ? " (a table of one value is written [x])"
                             : "");
        int cols = k->type == T_ARR2 ? v->cols : 0;
        int n = k->type == T_ARR2 ? v->rows * v->cols : v->n;
        int bad = 0;
        int st = check_elements(key, v->d, n, cols, msg, sizeof msg, &bad);
        if (st)
            return failk(c, st, v->dline[bad], key, "%s", msg);
    }

    switch (k->act) {
    case A_FIELD:
        *(double *)(void *)((char *)w + k->off) = convert(k->conv, v->num);
        break;
    case A_ABC:
        *(double *)(void *)((char *)w + k->off) = convert(k->conv, v->num);
        w->road_load_abc = 1;
        break;
    case A_ROAD_LOAD:
        if (strcmp(v->str, "physical") == 0)
            w->road_load_abc = 0;
        else if (strcmp(v->str, "abc") == 0)
            w->road_load_abc = 1;
        else
            return failk(c, LEV_E_INVALID, line, key,
                         "must be \"physical\" (K_r, C_x) or \"abc\" "
                         "(A + B v + C v^2), got \"%s\"", v->str);
        break;
    case A_INT:
        *(int *)(void *)((char *)w + k->off) = (int)v->num;
        break;
    case A_LOCAL:
        break;
    case A_NAME: {
        size_t n = strlen(v->str);
        if (n >= sizeof w->name)
            return failk(c, LEV_E_INVALID, line, key,
                         "too long: %zu bytes, at most %zu", n,
                         sizeof w->name - 1);
        memset(w->name, 0, sizeof w->name);
        memcpy(w->name, v->str, n);
        break;
    }
    case A_GEARBOX:
        if (strcmp(v->str, "cvt") == 0)
            w->gearbox = LEV_GEARBOX_CVT;
        else if (strcmp(v->str, "fixed") == 0)
            w->gearbox = LEV_GEARBOX_FIXED;
        else
            return failk(c, LEV_E_INVALID, line, key,
                         "must be \"cvt\" or \"fixed\", got \"%s\"", v->str);
        break;
    case A_DERATE:
        if (strcmp(v->str, "timer") == 0)
            w->derate = LEV_DERATE_TIMER;
        else if (strcmp(v->str, "none") == 0)
            w->derate = LEV_DERATE_NONE;
        else
            return failk(c, LEV_E_INVALID, line, key,
                         "must be \"timer\" or \"none\", got \"%s\"", v->str);
        break;
    case A_BRAKE:
        if (strcmp(v->str, "axle_share") == 0)
            w->brake_strategy = LEV_BRAKE_AXLE_SHARE;
        else if (strcmp(v->str, "regen_first") == 0)
            w->brake_strategy = LEV_BRAKE_REGEN_FIRST;
        else
            return failk(c, LEV_E_INVALID, line, key,
                         "must be \"axle_share\" (thesis) or \"regen_first\", "
                         "got \"%s\"", v->str);
        break;
    case A_LOSS_MODEL:
        if (strcmp(v->str, "quadricycle") == 0)
            w->motor_loss_model = LEV_LOSS_QUADRICYCLE;
        else if (strcmp(v->str, "pmsm") == 0)
            w->motor_loss_model = LEV_LOSS_PMSM;
        else
            return failk(c, LEV_E_INVALID, line, key,
                         "must be \"quadricycle\" (thesis) or \"pmsm\", got "
                         "\"%s\"", v->str);
        break;
    case A_SPEED_POINT:
        if (strcmp(v->str, "end") == 0)
            w->speed_point = LEV_SPEED_END;
        else if (strcmp(v->str, "mid") == 0)
            w->speed_point = LEV_SPEED_MID;
        else
            return failk(c, LEV_E_INVALID, line, key,
                         "must be \"end\" (thesis) or \"mid\", got \"%s\"",
                         v->str);
        break;
    case A_TYRE:
        if (!parse_tyre(v->str, &c->tyre_w, &c->tyre_aspect, &c->tyre_rim))
            return failk(c, LEV_E_INVALID, line, key,
                         "\"%s\" is not a tyre size: expected width/aspect "
                         "R rim, e.g. \"125/80R13\", \"145/80 R13\" or "
                         "\"125/80-13\"",
                         v->str);
        if (c->tyre_w < 50.0 || c->tyre_w > 500.0 || c->tyre_aspect < 10.0 ||
            c->tyre_aspect > 150.0 || c->tyre_rim < 4.0 || c->tyre_rim > 30.0)
            return failk(c, LEV_E_INVALID, line, key,
                         "\"%s\" is not a plausible tyre: width 50 to 500 "
                         "mm, aspect 10 to 150 %%, rim 4 to 30 in",
                         v->str);
        snprintf(c->tyre, sizeof c->tyre, "%s", v->str);
        break;
    case A_T1X:
        memcpy(c->t1[k->tab].x, v->d, (size_t)v->n * sizeof(double));
        c->t1_nx[k->tab] = v->n;
        break;
    case A_T1Y:
        memcpy(c->t1[k->tab].y, v->d, (size_t)v->n * sizeof(double));
        c->t1_ny[k->tab] = v->n;
        break;
    case A_T2X:
    case A_T2Y:
        if (v->n > LEV_TABLE2_MAX)
            return failk(c, LEV_E_RANGE, v->dline[LEV_TABLE2_MAX], key,
                         "too many values: at most %d on a map axis",
                         LEV_TABLE2_MAX);
        /* the two thermal maps share their axes: map_soc and map_temp_C
         * go to both */
        for (int t = k->tab; t <= (k->tab == T2_OCV_T ? T2_R_T : k->tab); t++) {
            if (k->act == A_T2X) {
                memcpy(c->t2[t].x, v->d, (size_t)v->n * sizeof(double));
                c->t2_nx[t] = v->n;
            } else {
                memcpy(c->t2[t].y, v->d, (size_t)v->n * sizeof(double));
                c->t2_ny[t] = v->n;
            }
        }
        break;
    case A_TEMP_AXIS:
        for (int t = T1_OCV_SHIFT; t <= T1_CAP_FACTOR; t++) {
            memcpy(c->t1[t].x, v->d, (size_t)v->n * sizeof(double));
            c->t1_nx[t] = v->n;
        }
        break;
    case A_T2Z:
        memcpy(c->t2[k->tab].z, v->d,
               (size_t)(v->rows * v->cols) * sizeof(double));
        c->t2_rows[k->tab] = v->rows;
        c->t2_cols[k->tab] = v->cols;
        break;
    case A_T2FILE:
        return load_map_file(c, key, line);
    default:
        break;
    }
    return LEV_OK;
}

/* ------------------------------------------------------------------ */
/* After the last key: conflicts, derived values, tables, checks        */
/* ------------------------------------------------------------------ */

static int conflict(ctx *c, int a, int b)
{
    if (!c->given[a] || !c->given[b])
        return LEV_OK;
    int later = c->line[b] >= c->line[a] ? b : a;
    int other = later == a ? b : a;
    return failk(c, LEV_E_INVALID, c->line[later], later,
                 "conflicts with %s on line %d: give one or the other",
                 KEYS[other].key, c->line[other]);
}

static int first_given(const ctx *c, const int *keys, int n)
{
    int best = -1;
    for (int i = 0; i < n; i++)
        if (c->given[keys[i]] &&
            (best < 0 || c->line[keys[i]] < c->line[best]))
            best = keys[i];
    return best;
}

static int check_conflicts(ctx *c)
{
    static const int MASS_PARTS[3] = {K_MASS_BODY, K_MASS_PT, K_MASS_DRIVER};
    static const int DIMS[4] = {K_WIDTH, K_HEIGHT, K_CLEARANCE, K_TYRE_WIDTH};
    int st;
    int part = first_given(c, MASS_PARTS, 3);
    if (c->given[K_MASS] && part >= 0) {
        int later = c->line[part] > c->line[K_MASS] ? part : K_MASS;
        return failk(c, LEV_E_INVALID, c->line[later], later,
                     "give either mass_kg (line %d) or its parts "
                     "mass_bodywork_kg, mass_powertrain_kg, mass_driver_kg "
                     "(line %d), not both",
                     c->line[K_MASS], c->line[part]);
    }
    if ((st = conflict(c, K_RD, K_TYRE)) || (st = conflict(c, K_RD, K_TYRE_FACTOR)))
        return st;
    int dim = first_given(c, DIMS, 4);
    if (c->given[K_AREA] && dim >= 0)
        return conflict(c, K_AREA, dim);
    if ((st = conflict(c, K_VMAX_KMH, K_VMAX_MPS)) ||
        (st = conflict(c, K_GRADE_PCT, K_GRADE_DEG)) ||
        (st = conflict(c, K_GRADE_PCT, K_GRADE_RAD)) ||
        (st = conflict(c, K_GRADE_DEG, K_GRADE_RAD)) ||
        (st = conflict(c, K_M_MAX_RPM, K_M_MAX_RADPS)) ||
        (st = conflict(c, K_GB_RATIO, K_GB_RMIN)) ||
        (st = conflict(c, K_GB_RATIO, K_GB_RMAX)) ||
        (st = conflict(c, K_GB_RATIO, K_GB_COUNT)) ||
        (st = conflict(c, K_TH_OCV_SHIFT, K_TH_OCV)) ||
        (st = conflict(c, K_TH_R_FACTOR, K_TH_R)) ||
        (st = conflict(c, K_TH_PEUKERT_H, K_TH_PEUKERT_A)))
        return st;
    for (int t = 0; t < T2_WITH_FILE; t++)
        for (int i = 0; i < 3; i++)
            if ((st = conflict(c, T2_KEYS[t][3], T2_KEYS[t][i])))
                return st;

    if (part >= 0) {
        for (int i = 0; i < 3; i++)
            if (!c->given[MASS_PARTS[i]])
                return failk(c, LEV_E_INVALID, c->line[part], part,
                             "the mass parts come together: %s is missing "
                             "(mass_kg = bodywork + powertrain + battery "
                             "units * unit mass + driver)%s",
                             KEYS[MASS_PARTS[i]].key,
                             c->set_mode ? "; with --set, set vehicle.mass_kg"
                                         : "");
    }
    if (c->given[K_TYRE_FACTOR] && !c->given[K_TYRE])
        return failk(c, LEV_E_INVALID, c->line[K_TYRE_FACTOR], K_TYRE_FACTOR,
                     "applies to a tyre code: give tyre = \"...\" too");
    if (dim >= 0) {
        for (int i = 0; i < 3; i++)
            if (!c->given[DIMS[i]])
                return failk(c, LEV_E_INVALID, c->line[dim], dim,
                             "the frontal area dimensions come together: %s "
                             "is missing (A_f = (w*(h-hgc) + "
                             "2*hgc*w_tyre)/1e6)%s",
                             KEYS[DIMS[i]].key,
                             c->set_mode
                                 ? "; with --set, set vehicle.frontal_area_m2"
                                 : "");
        if (!c->given[K_TYRE_WIDTH] && !c->given[K_TYRE])
            return failk(c, LEV_E_INVALID, c->line[dim], dim,
                         "the frontal area needs tyre_width_mm (or a tyre "
                         "code to take the width from)");
    }
    return LEV_OK;
}

static void derive_values(ctx *c)
{
    lev_vehicle *w = &c->work;
    lev_vehicle_derived *der = c->der;

    if (c->given[K_MASS_BODY]) {
        int units = c->given[K_UNITS] ? (int)c->num[K_UNITS] : BASE_UNITS;
        double unit_kg =
            c->given[K_UNIT_MASS] ? c->num[K_UNIT_MASS] : BASE_UNIT_MASS_KG;
        double body = c->num[K_MASS_BODY], pt = c->num[K_MASS_PT],
               driver = c->num[K_MASS_DRIVER];
        w->mass_kg = body + pt + units * unit_kg + driver;
        der->mass_kg = 1;
        note(c, "mass_kg = %g + %g + %d*%g + %g = %g (derived: bodywork + "
                "powertrain + battery units*unit mass + driver)",
             body, pt, units, unit_kg, driver, w->mass_kg);
        if (!c->given[K_UNITS] || !c->given[K_UNIT_MASS])
            note(c, "mass_kg: battery.%s not given, base value %s (table 2.1)",
                 !c->given[K_UNITS] && !c->given[K_UNIT_MASS]
                     ? "units and unit_mass_kg"
                     : (!c->given[K_UNITS] ? "units" : "unit_mass_kg"),
                 !c->given[K_UNITS] && !c->given[K_UNIT_MASS]
                     ? "6 and 28 kg"
                     : (!c->given[K_UNITS] ? "6" : "28 kg"));
    } else if (c->given[K_UNIT_MASS] || c->given[K_UNITS]) {
        note(c, "mass_kg = %g kept: battery units and unit_mass_kg change it "
                "only with the [vehicle] mass parts",
             w->mass_kg);
    }

    if (c->given[K_TYRE]) {
        double factor = c->given[K_TYRE_FACTOR] ? c->num[K_TYRE_FACTOR]
                                                : BASE_TYRE_FACTOR;
        w->rolling_radius_m = (c->tyre_w * c->tyre_aspect / 100.0 +
                               25.4 * c->tyre_rim / 2.0) *
                              factor / 1000.0;
        der->rolling_radius_m = 1;
        note(c, "rolling_radius_m = (%g*%g/100 + 25.4*%g/2) * %g / 1000 = %g "
                "(derived from tyre \"%s\"%s)",
             c->tyre_w, c->tyre_aspect, c->tyre_rim, factor,
             w->rolling_radius_m, c->tyre,
             c->given[K_TYRE_FACTOR] ? "" : ", factor 0.97 of section 3.2");
    }

    if (c->given[K_WIDTH]) {
        double wd = c->num[K_WIDTH], h = c->num[K_HEIGHT],
               hgc = c->num[K_CLEARANCE];
        double wt = c->given[K_TYRE_WIDTH] ? c->num[K_TYRE_WIDTH] : c->tyre_w;
        w->frontal_area_m2 = (wd * (h - hgc) + 2.0 * hgc * wt) / 1e6;
        der->frontal_area_m2 = 1;
        note(c, "frontal_area_m2 = (%g*(%g - %g) + 2*%g*%g) / 1e6 = %g "
                "(derived: width, height, ground clearance, tyre width%s)",
             wd, h, hgc, hgc, wt, w->frontal_area_m2,
             c->given[K_TYRE_WIDTH] ? "" : " from the tyre code");
    }

    if (c->given[K_GB_RATIO]) {
        w->ratio_min = w->ratio_max = c->num[K_GB_RATIO];
        w->ratio_count = 1;
    }

    /* after the whole file: the capacity may come later than the hours */
    if (c->given[K_TH_PEUKERT_H]) {
        double hours = c->num[K_TH_PEUKERT_H];
        w->peukert_ref_A = w->capacity_Ah / hours;
        note(c, "peukert_ref_A = %g Ah / %g h = %g A (derived from "
                "capacity_Ah and peukert_rated_hours)",
             w->capacity_Ah, hours, w->peukert_ref_A);
    }
}

static int assemble_table1(ctx *c, int t)
{
    int kx = T1_KEYS[t][0], ky = T1_KEYS[t][1];
    int gx = c->given[kx], gy = c->given[ky];
    if (!gx && !gy)
        return LEV_OK;
    lev_table1 *dst = table1_of(&c->work, t);
    const lev_table1 *part = &c->t1[t];
    int n = gx ? c->t1_nx[t] : dst->n;
    if (gy && c->t1_ny[t] != n) {
        if (gx)
            return failk(c, LEV_E_INVALID, c->line[ky], ky,
                         "has %d values but %s has %d", c->t1_ny[t],
                         KEYS[kx].key, n);
        return failk(c, LEV_E_INVALID, c->line[ky], ky,
                     "has %d values but the current %s has %d: give %s too",
                     c->t1_ny[t], KEYS[kx].key, n, KEYS[kx].key);
    }
    if (gx && !gy && n != dst->n)
        return failk(c, LEV_E_INVALID, c->line[kx], kx,
                     "has %d values but the current %s has %d: give %s too",
                     n, KEYS[ky].key, dst->n, KEYS[ky].key);
    lev_table1 out;
    memset(&out, 0, sizeof out);
    out.n = n;
    for (int i = 0; i < n; i++) {
        out.x[i] = gx ? part->x[i] : dst->x[i];
        out.y[i] = gy ? part->y[i] : dst->y[i];
    }
    *dst = out;
    return LEV_OK;
}

static int assemble_table2(ctx *c, int t)
{
    const int *k = T2_KEYS[t];
    lev_table2 *dst = table2_of(&c->work, t);
    if (c->t2_file[t]) {
        memset(&c->tmp2, 0, sizeof c->tmp2);
        const lev_table2 *m = &c->t2[t];
        c->tmp2.nx = m->nx;
        c->tmp2.ny = m->ny;
        memcpy(c->tmp2.x, m->x, (size_t)m->nx * sizeof(double));
        memcpy(c->tmp2.y, m->y, (size_t)m->ny * sizeof(double));
        memcpy(c->tmp2.z, m->z, (size_t)(m->nx * m->ny) * sizeof(double));
        *dst = c->tmp2;
        return LEV_OK;
    }
    int gx = c->given[k[0]], gy = c->given[k[1]], gz = c->given[k[2]];
    if (!gx && !gy && !gz)
        return LEV_OK;
    int rows = gz ? c->t2_rows[t] : dst->nx;
    int cols = gz ? c->t2_cols[t] : dst->ny;
    if (gx && c->t2_nx[t] != rows)
        return failk(c, LEV_E_INVALID, c->line[k[0]], k[0],
                     "has %d values but %s %s %d rows%s", c->t2_nx[t],
                     gz ? "" : "the current", KEYS[k[2]].key, rows,
                     gz ? "" : ": give the map too");
    if (gy && c->t2_ny[t] != cols)
        return failk(c, LEV_E_INVALID, c->line[k[1]], k[1],
                     "has %d values but %s %s has %d columns%s", c->t2_ny[t],
                     gz ? "" : "the current", KEYS[k[2]].key, cols,
                     gz ? "" : ": give the map too");
    if (gz && !gx && rows != dst->nx)
        return failk(c, LEV_E_INVALID, c->line[k[2]], k[2],
                     "has %d rows but the current %s has %d values: give %s "
                     "too",
                     rows, KEYS[k[0]].key, dst->nx, KEYS[k[0]].key);
    if (gz && !gy && cols != dst->ny)
        return failk(c, LEV_E_INVALID, c->line[k[2]], k[2],
                     "has %d columns but the current %s has %d values: give "
                     "%s too",
                     cols, KEYS[k[1]].key, dst->ny, KEYS[k[1]].key);
    lev_table2 *out = &c->tmp2;
    memset(out, 0, sizeof *out);
    out->nx = rows;
    out->ny = cols;
    const lev_table2 *part = &c->t2[t];
    for (int i = 0; i < rows; i++)
        out->x[i] = gx ? part->x[i] : dst->x[i];
    for (int j = 0; j < cols; j++)
        out->y[j] = gy ? part->y[j] : dst->y[j];
    for (int i = 0; i < rows * cols; i++)
        out->z[i] = gz ? part->z[i] : dst->z[i];
    *dst = *out;
    return LEV_OK;
}

static int table1_given(const ctx *c, int t)
{
    return c->given[T1_KEYS[t][0]] || c->given[T1_KEYS[t][1]];
}

static int table2_given(const ctx *c, int t)
{
    for (int i = 0; i < 4; i++)
        if (T2_KEYS[t][i] >= 0 && c->given[T2_KEYS[t][i]])
            return 1;
    return 0;
}

/* With --set one key comes alone: say so where a key needs another. */
static const char *set_hint(const ctx *c)
{
    return c->set_mode ? "; with --set it cannot be given alone: give the "
                         "[thermal] tables in a vehicle file"
                       : "";
}

/* [thermal] ocv_shift_V, r_factor, capacity_factor over the one axis
 * temp_C: every table given takes temp_C (and must have its length), a
 * table not given is left as it is.  The separable OCV or R table given
 * replaces the full map of the same quantity (the map is cleared), so that
 * the later source (file over base, --set over file) decides. */
static int thermal_tables(ctx *c)
{
    lev_vehicle *w = &c->work;
    int gx = c->given[K_TH_TEMP], any = 0;
    for (int t = T1_OCV_SHIFT; t <= T1_CAP_FACTOR; t++) {
        int ky = T1_KEYS[t][1];
        if (!c->given[ky])
            continue;
        any = 1;
        if (!gx)
            return failk(c, LEV_E_INVALID, c->line[ky], ky,
                         "needs its temperature axis: give temp_C = [...] "
                         "too, with as many values (%d)%s",
                         c->t1_ny[t], set_hint(c));
        if (c->t1_ny[t] != c->t1_nx[t])
            return failk(c, LEV_E_INVALID, c->line[ky], ky,
                         "has %d values but temp_C (line %d) has %d",
                         c->t1_ny[t], c->line[K_TH_TEMP], c->t1_nx[t]);
    }
    if (gx && !any)
        return failk(c, LEV_E_INVALID, c->line[K_TH_TEMP], K_TH_TEMP,
                     "is the axis of ocv_shift_V, r_factor and "
                     "capacity_factor: give at least one of them with it%s",
                     set_hint(c));
    for (int t = T1_OCV_SHIFT; t <= T1_CAP_FACTOR; t++) {
        if (!c->given[T1_KEYS[t][1]])
            continue;
        lev_table1 out;
        memset(&out, 0, sizeof out);
        out.n = c->t1_nx[t];
        memcpy(out.x, c->t1[t].x, (size_t)out.n * sizeof(double));
        memcpy(out.y, c->t1[t].y, (size_t)out.n * sizeof(double));
        *table1_of(w, t) = out;
    }
    if (c->given[K_TH_OCV_SHIFT])
        memset(&w->battery_ocv_T, 0, sizeof w->battery_ocv_T);
    if (c->given[K_TH_R_FACTOR])
        memset(&w->battery_r_T, 0, sizeof w->battery_r_T);
    return LEV_OK;
}

/* [thermal] maps ocv_V and r_ohm over the shared axes map_soc (rows) and
 * map_temp_C (columns).  A map given without an axis takes that axis from
 * the current map of the same quantity, else from the other current map;
 * axes given apply to both maps, so a current map not given must fit them
 * (it keeps its values on the new axes).  A map given clears the separable
 * table it replaces. */
static int thermal_maps(ctx *c)
{
    lev_vehicle *w = &c->work;
    const int kx = K_TH_MAP_SOC, ky = K_TH_MAP_TEMP;
    int gx = c->given[kx], gy = c->given[ky];
    int gz[2] = {c->given[K_TH_OCV], c->given[K_TH_R]};
    if (!gx && !gy && !gz[0] && !gz[1])
        return LEV_OK;
    lev_table2 *dst[2] = {table2_of(w, T2_OCV_T), table2_of(w, T2_R_T)};
    if (!gz[0] && !gz[1] && dst[0]->nx == 0 && dst[1]->nx == 0) {
        static const int AXES[2] = {K_TH_MAP_SOC, K_TH_MAP_TEMP};
        int k = first_given(c, AXES, 2);
        return failk(c, LEV_E_INVALID, c->line[k], k,
                     "is an axis of the maps ocv_V and r_ohm: give at least "
                     "one of them with it%s",
                     set_hint(c));
    }
    lev_table2 *out = &c->tmp2;
    for (int m = 0; m < 2; m++) {
        int t = T2_OCV_T + m, kz = T2_KEYS[t][2];
        const lev_table2 *part = &c->t2[t];
        const lev_table2 *cur = dst[m]->nx > 0       ? dst[m]
                                : dst[1 - m]->nx > 0 ? dst[1 - m]
                                                     : NULL;
        int rows, cols;
        if (gz[m]) {
            rows = c->t2_rows[t];
            cols = c->t2_cols[t];
        } else if (dst[m]->nx > 0 && (gx || gy)) {
            rows = dst[m]->nx;
            cols = dst[m]->ny;
        } else {
            continue;
        }
        if (gx && c->t2_nx[t] != rows) {
            if (gz[m])
                return failk(c, LEV_E_INVALID, c->line[kx], kx,
                             "has %d values but %s (line %d) has %d rows",
                             c->t2_nx[t], KEYS[kz].key, c->line[kz], rows);
            return failk(c, LEV_E_INVALID, c->line[kx], kx,
                         "has %d values but the current %s map has %d rows: "
                         "give %s too",
                         c->t2_nx[t], KEYS[kz].key, rows, KEYS[kz].key);
        }
        if (gy && c->t2_ny[t] != cols) {
            if (gz[m])
                return failk(c, LEV_E_INVALID, c->line[ky], ky,
                             "has %d values but %s (line %d) has %d columns",
                             c->t2_ny[t], KEYS[kz].key, c->line[kz], cols);
            return failk(c, LEV_E_INVALID, c->line[ky], ky,
                         "has %d values but the current %s map has %d "
                         "columns: give %s too",
                         c->t2_ny[t], KEYS[kz].key, cols, KEYS[kz].key);
        }
        if ((!gx || !gy) && !cur)
            return failk(c, LEV_E_INVALID, c->line[kz], kz,
                         "has no current map to take its %s from: give %s "
                         "too%s",
                         !gx ? "SOC axis" : "temperature axis",
                         !gx ? KEYS[kx].key : KEYS[ky].key, set_hint(c));
        if (!gx && cur->nx != rows)
            return failk(c, LEV_E_INVALID, c->line[kz], kz,
                         "has %d rows but the current map_soc has %d values: "
                         "give map_soc too",
                         rows, cur->nx);
        if (!gy && cur->ny != cols)
            return failk(c, LEV_E_INVALID, c->line[kz], kz,
                         "has %d columns but the current map_temp_C has %d "
                         "values: give map_temp_C too",
                         cols, cur->ny);
        memset(out, 0, sizeof *out);
        out->nx = rows;
        out->ny = cols;
        for (int i = 0; i < rows; i++)
            out->x[i] = gx ? part->x[i] : cur->x[i];
        for (int j = 0; j < cols; j++)
            out->y[j] = gy ? part->y[j] : cur->y[j];
        for (int i = 0; i < rows * cols; i++)
            out->z[i] = gz[m] ? part->z[i] : dst[m]->z[i];
        *dst[m] = *out;
    }
    if (gz[0])
        memset(&w->ocv_shift_T, 0, sizeof w->ocv_shift_T);
    if (gz[1])
        memset(&w->r_factor_T, 0, sizeof w->r_factor_T);
    return LEV_OK;
}

static int build_tables(ctx *c)
{
    lev_vehicle *w = &c->work;
    const lev_vehicle *b = c->base;
    lev_vehicle_derived *der = c->der;
    int st;
    for (int t = 0; t < T2_WITH_FILE; t++)
        if ((st = assemble_table2(c, t)))
            return st;
    if ((st = assemble_table1(c, T1_GEAR_EFF)) ||
        (st = assemble_table1(c, T1_MOTOR_PEAK)))
        return st;

    /* motor ratings changed, curves not given: rebuild them */
    int changed = (c->given[K_M_PEAK_P] &&
                   w->motor_peak_power_W != b->motor_peak_power_W) ||
                  (c->given[K_M_PEAK_T] &&
                   w->motor_peak_torque_Nm != b->motor_peak_torque_Nm) ||
                  ((c->given[K_M_MAX_RPM] || c->given[K_M_MAX_RADPS]) &&
                   w->motor_max_speed_radps != b->motor_max_speed_radps);
    if (changed && !table1_given(c, T1_MOTOR_PEAK)) {
        lev_build_motor_curve(w);
        note(c, "motor peak torque curve rebuilt from peak_torque_Nm %g, "
                "peak_power_W %g, max speed %g rpm: constant torque up to "
                "%g rad/s, constant power above (derived)",
             w->motor_peak_torque_Nm, w->motor_peak_power_W,
             w->motor_max_speed_radps / RPM_TO_RADPS,
             fmin(w->motor_peak_power_W / w->motor_peak_torque_Nm,
                  w->motor_max_speed_radps));
    }
    int loss_changed = (c->given[K_M_LOSS_MODEL] &&
                        w->motor_loss_model != b->motor_loss_model) ||
                       (c->given[K_M_LOSS_CU] && w->motor_loss_copper != b->motor_loss_copper) ||
                       (c->given[K_M_LOSS_T] && w->motor_loss_torque != b->motor_loss_torque) ||
                       (c->given[K_M_LOSS_FE] && w->motor_loss_iron != b->motor_loss_iron) ||
                       (c->given[K_M_LOSS_W] && w->motor_loss_windage != b->motor_loss_windage) ||
                       (c->given[K_M_LOSS_0] && w->motor_loss_const != b->motor_loss_const);
    if ((changed || loss_changed) && !table2_given(c, T2_MOTOR_EFF)) {
        lev_build_motor_eff_map(w);
        note(c, "motor efficiency map rebuilt from the %s loss model "
                "scaled to %g W, %g N m, %g rpm (derived)",
             w->motor_loss_model == LEV_LOSS_PMSM ? "PMSM" : "default",
             w->motor_peak_power_W, w->motor_peak_torque_Nm,
             w->motor_max_speed_radps / RPM_TO_RADPS);
    }

    /* the ratio range of a CVT changed, map not given: rebuild it */
    if (w->gearbox == LEV_GEARBOX_CVT && !table2_given(c, T2_CVT) &&
        ((c->given[K_GB_RMIN] && w->ratio_min != b->ratio_min) ||
         (c->given[K_GB_RMAX] && w->ratio_max != b->ratio_max)) &&
        w->ratio_min > 0.0 && w->ratio_max > w->ratio_min) {
        lev_build_cvt_map(w);
        note(c, "gearbox map_ratio rebuilt from the default schedule for "
                "ratios %g to %g (derived)",
             w->ratio_min, w->ratio_max);
    }

    /* battery unit data given: scale the default OCV and R shapes */
    if (c->given[K_UNITS] || c->given[K_UNIT_OCV] || c->given[K_UNIT_R]) {
        int ocv_given = table1_given(c, T1_OCV), r_given = table1_given(c, T1_R);
        if (ocv_given && r_given) {
            note(c, "battery unit data not used for the tables: soc_ocv/ocv_V "
                    "and soc_r/r_ohm are given");
        } else {
            int units = c->given[K_UNITS] ? (int)c->num[K_UNITS] : BASE_UNITS;
            double ocv = c->given[K_UNIT_OCV] ? c->num[K_UNIT_OCV]
                                              : BASE_UNIT_OCV_V;
            double r = c->given[K_UNIT_R] ? c->num[K_UNIT_R] : BASE_UNIT_R_OHM;
            lev_build_battery_tables(w, units, ocv, r);
            der->battery_tables = 1;
            if (!ocv_given)
                note(c, "battery ocv_V(soc) = default shape scaled to %d*%g V "
                        "= %g V at SOC 1 (derived)",
                     units, ocv, units * ocv);
            if (!r_given)
                note(c, "battery r_ohm(soc) = default shape scaled to %d*%g "
                        "ohm = %g ohm at SOC 1 (derived)",
                     units, r, units * r);
            static const struct {
                int key;
                const char *value;
            } BASE[3] = {{K_UNITS, "6"},
                         {K_UNIT_OCV, "12 V"},
                         {K_UNIT_R, "0.0045 ohm"}};
            char keys[96] = "", values[64] = "";
            int missing = 0;
            for (int i = 0; i < 3; i++) {
                if (c->given[BASE[i].key])
                    continue;
                size_t nk = strlen(keys), nv = strlen(values);
                snprintf(keys + nk, sizeof keys - nk, "%s%s",
                         missing ? ", " : "", KEYS[BASE[i].key].key);
                snprintf(values + nv, sizeof values - nv, "%s%s",
                         missing ? ", " : "", BASE[i].value);
                missing++;
            }
            if (missing)
                note(c, "battery tables: %s not given, base value%s %s "
                        "(table 2.1)",
                     keys, missing > 1 ? "s" : "", values);
        }
    }
    if ((st = assemble_table1(c, T1_OCV)) || (st = assemble_table1(c, T1_R)) ||
        (st = assemble_table1(c, T1_CHARGE)) ||
        (st = assemble_table1(c, T1_CHARGE_FACTOR)))
        return st;
    /* the separable tables first: giving one clears the map it replaces,
     * which the maps' axes must then not be fitted to */
    if ((st = thermal_tables(c)) || (st = thermal_maps(c)))
        return st;
    return LEV_OK;
}

static int cross_checks(ctx *c)
{
    const lev_vehicle *w = &c->work;
    if (c->given[K_GB_RATIO] && w->gearbox != LEV_GEARBOX_FIXED)
        return failk(c, LEV_E_INVALID, c->line[K_GB_RATIO], K_GB_RATIO,
                     "applies to type = \"fixed\"; the gearbox is a CVT "
                     "(give ratio_min and ratio_max, or type = \"fixed\")");
    if ((c->given[K_M_RATED_P] || c->given[K_M_PEAK_P]) &&
        w->motor_rated_power_W > w->motor_peak_power_W) {
        int k = c->given[K_M_RATED_P] ? K_M_RATED_P : K_M_PEAK_P;
        return failk(c, LEV_E_INVALID, c->line[k], k,
                     "rated power %g W is above the peak power %g W",
                     w->motor_rated_power_W, w->motor_peak_power_W);
    }
    if ((c->given[K_SOC_MIN] || c->given[K_SOC_MAX]) &&
        !(w->soc_min < w->soc_max)) {
        int k = c->given[K_SOC_MIN] ? K_SOC_MIN : K_SOC_MAX;
        return failk(c, LEV_E_INVALID, c->line[k], k,
                     "soc_min %g must be below soc_max %g", w->soc_min,
                     w->soc_max);
    }
    if (w->gearbox == LEV_GEARBOX_CVT &&
        (c->given[K_GB_RMIN] || c->given[K_GB_RMAX]) &&
        !(w->ratio_max > w->ratio_min)) {
        int k = c->given[K_GB_RMAX] ? K_GB_RMAX : K_GB_RMIN;
        return failk(c, LEV_E_INVALID, c->line[k], k,
                     "ratio_max %g must be above ratio_min %g for a CVT",
                     w->ratio_max, w->ratio_min);
    }
    if (c->given[K_HEIGHT] && c->num[K_HEIGHT] <= c->num[K_CLEARANCE])
        return failk(c, LEV_E_INVALID, c->line[K_HEIGHT], K_HEIGHT,
                     "height %g mm must be above the ground clearance %g mm",
                     c->num[K_HEIGHT], c->num[K_CLEARANCE]);
    return LEV_OK;
}

static int finish(ctx *c)
{
    int st;
    if ((st = check_conflicts(c)))
        return st;
    derive_values(c);
    if ((st = build_tables(c)) || (st = cross_checks(c)))
        return st;
    return lev_vehicle_check(&c->work, c->file, c->err);
}

/* ------------------------------------------------------------------ */
/* Statements                                                           */
/* ------------------------------------------------------------------ */

static int section_header(ctx *c, int *sect)
{
    int line = c->lineno;
    c->p++;
    if (*c->p == '[')
        return fail_at(c, LEV_E_PARSE, line, "",
                       "arrays of tables ([[...]]) are not supported");
    const char *s = c->p;
    while (*c->p && *c->p != ']' && *c->p != '\n' && *c->p != '\r' &&
           *c->p != '#')
        c->p++;
    if (*c->p != ']')
        return fail_at(c, LEV_E_PARSE, line, "",
                       "section header without its closing ']'");
    const char *e = c->p;
    c->p++;
    while (s < e && (*s == ' ' || *s == '\t'))
        s++;
    while (e > s && (e[-1] == ' ' || e[-1] == '\t'))
        e--;
    char name[64];
    size_t n = (size_t)(e - s);
    if (n == 0)
        return fail_at(c, LEV_E_PARSE, line, "", "empty section name");
    if (n >= sizeof name)
        n = sizeof name - 1;
    memcpy(name, s, n);
    name[n] = '\0';
    for (size_t i = 0; i < n; i++)
        if (!is_bare(name[i]) && name[i] != '.')
            return fail_at(c, LEV_E_PARSE, line, "",
                           "invalid section name [%s]", name);
    int found = find_section(name);
    if (found < 0)
        return unknown_section(c, line, name);
    if (c->section_line[found])
        return fail_at(c, LEV_E_PARSE, line, "",
                       "section [%s] appears twice (first on line %d)", name,
                       c->section_line[found]);
    c->section_line[found] = line;
    *sect = found;
    return end_statement(c, "", "the section header");
}

/* `base = "NAME"` before any section: the file starts from that preset
 * (in place of the base the caller gave), so that a car's file does not
 * inherit the quadricycle's values it leaves out. */
static int base_key(ctx *c, int line)
{
    if (c->base_line)
        return fail_at(c, LEV_E_PARSE, line, "base",
                       "duplicate key (first given on line %d)", c->base_line);
    if (c->set_mode)
        return fail_at(c, LEV_E_PARSE, line, "base",
                       "base names the preset a vehicle file starts from: "
                       "give it with --vehicle, not --set");
    skip_blank(c);
    if (*c->p != '=')
        return fail_at(c, LEV_E_PARSE, line, "base", "expected '=' after the key");
    c->p++;
    skip_blank(c);
    if (*c->p != '"' && *c->p != '\'')
        return fail_at(c, LEV_E_PARSE, line, "base",
                       "expected a preset name in quotes, e.g. base = \"changchun\"");
    int st = read_string(c, "base");
    if (st)
        return st;
    lev_error perr;
    lev_error_clear(&perr);
    if (lev_vehicle_preset(c->val.str, &c->defbase, &perr)) {
        const char *msg = perr.message;
        size_t nf = strlen(perr.field);
        if (nf && strncmp(msg, perr.field, nf) == 0 && msg[nf] == ':')
            msg += nf + 2; /* the preset's own "vehicle: " */
        return fail_at(c, LEV_E_UNKNOWN, line, "base", "%s", msg);
    }
    c->base = &c->defbase;
    memcpy(&c->work, c->base, sizeof c->work);
    c->base_line = line;
    c->base_thesis = strcmp(c->val.str, "quadricycle") == 0 ||
                     strcmp(c->val.str, "quadricycle-initial") == 0;
    return end_statement(c, "base", "the value");
}

static int key_value(ctx *c, int sect)
{
    int line = c->lineno;
    const char *s = c->p;
    while (is_bare(*c->p))
        c->p++;
    char name[96];
    size_t n = (size_t)(c->p - s);
    if (n >= sizeof name)
        return fail_at(c, LEV_E_PARSE, line, "", "key too long: '%.40s...'", s);
    memcpy(name, s, n);
    name[n] = '\0';
    if (sect < 0 && strcmp(name, "base") == 0)
        return base_key(c, line);
    if (sect < 0) {
        for (int k = 0; k < K_COUNT; k++)
            if (strcmp(KEYS[k].key, name) == 0)
                return fail_at(c, LEV_E_PARSE, line, name,
                               "key '%s' comes before any section header "
                               "(it belongs in [%s])",
                               name, SECTION_NAMES[KEYS[k].sect]);
        return fail_at(c, LEV_E_PARSE, line, name,
                       "key '%s' comes before any section header", name);
    }
    if (*c->p == '.')
        return fail_at(c, LEV_E_PARSE, line, name,
                       "dotted keys are not supported: put the key under "
                       "its [section] header");
    int key = find_key(sect, name);
    if (key < 0)
        return unknown_key(c, line, sect, name);
    char field[96];
    key_field(key, field, sizeof field);
    skip_blank(c);
    if (*c->p != '=')
        return fail_at(c, LEV_E_PARSE, line, field,
                       "expected '=' after the key");
    c->p++;
    skip_blank(c);
    if (at_line_end(c))
        return fail_at(c, LEV_E_PARSE, line, field,
                       "missing value after '='");
    if (c->given[key])
        return fail_at(c, LEV_E_PARSE, line, field,
                       "duplicate key (first given on line %d)",
                       c->line[key]);
    int st = read_value(c, key, 0);
    if (!st)
        st = apply(c, key, line);
    if (!st)
        st = end_statement(c, field, "the value");
    return st;
}

/* The line of the first byte of text that is not UTF-8 (overlong forms,
 * surrogates and code points above U+10FFFF included), 0 when all is. */
static int bad_utf8_line(const char *text)
{
    const unsigned char *p = (const unsigned char *)text;
    int line = 1;
    while (*p) {
        unsigned c = *p;
        int n = c < 0x80 ? 1 : (c & 0xE0) == 0xC0 ? 2 : (c & 0xF0) == 0xE0 ? 3
                : (c & 0xF8) == 0xF0 ? 4 : 0;
        if (n == 0)
            return line;
        unsigned cp = n == 1 ? c : c & (0x7Fu >> n);
        for (int k = 1; k < n; k++) {
            if ((p[k] & 0xC0) != 0x80)
                return line;
            cp = cp << 6 | (p[k] & 0x3F);
        }
        static const unsigned MIN[5] = {0, 0, 0x80, 0x800, 0x10000};
        if (cp < MIN[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))
            return line;
        line += c == '\n';
        p += n;
    }
    return 0;
}

static int parse_statements(ctx *c, const char *text)
{
    c->p = text;
    c->lineno = 1;
    if ((unsigned char)c->p[0] == 0xEF && (unsigned char)c->p[1] == 0xBB &&
        (unsigned char)c->p[2] == 0xBF)
        return fail_at(c, LEV_E_PARSE, 1, "",
                       "the file starts with a byte-order mark, which TOML "
                       "does not allow: save it as UTF-8 without one");
    int bad = c->set_mode ? 0 : bad_utf8_line(text);
    if (bad)
        return fail_at(c, LEV_E_PARSE, bad, "",
                       "a byte that is not UTF-8: a vehicle file is UTF-8 "
                       "text (TOML)");
    int sect = -1;
    for (;;) {
        skip_blank(c);
        char ch = *c->p;
        int st;
        if (ch == '\0')
            return LEV_OK;
        if (ch == '#' || ch == '\n' || ch == '\r')
            st = end_statement(c, "", "a comment");
        else if (ch == '[')
            st = section_header(c, &sect);
        else if (is_bare(ch))
            st = key_value(c, sect);
        else if (ch == '"' || ch == '\'')
            st = fail_at(c, LEV_E_PARSE, c->lineno, "",
                         "quoted keys are not supported");
        else if (isprint((unsigned char)ch))
            st = fail_at(c, LEV_E_PARSE, c->lineno, "",
                         "unexpected character '%c'", ch);
        else
            st = fail_at(c, LEV_E_PARSE, c->lineno, "",
                         "unexpected byte 0x%02X", (unsigned char)ch);
        if (st)
            return st;
    }
}

static ctx *ctx_new(const lev_vehicle *base, const char *file,
                    lev_vehicle_derived *der, lev_error *err)
{
    ctx *c = calloc(1, sizeof *c);
    if (!c)
        return NULL;
    c->file = file ? file : "";
    c->err = err;
    if (base) {
        c->base = base;
    } else {
        lev_vehicle_default(&c->defbase);
        c->base = &c->defbase;
    }
    memcpy(&c->work, c->base, sizeof c->work);
    c->der = der;
    return c;
}

/* ------------------------------------------------------------------ */
/* Public entry points                                                  */
/* ------------------------------------------------------------------ */

int lev_vehicle_parse(const char *text, const char *file, const char *dir,
                      const lev_vehicle *base, lev_vehicle *out,
                      lev_vehicle_derived *derived, lev_error *err)
{
    if (!text || !out)
        return lev_fail(err, LEV_E_INVALID, file, 0, "",
                        "lev_vehicle_parse: no text or no output");
    lev_vehicle_derived local;
    lev_vehicle_derived *der = derived ? derived : &local;
    memset(der, 0, sizeof *der);
    ctx *c = ctx_new(base, file, der, err);
    if (!c)
        return lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
    c->dir = dir;
    int st = parse_statements(c, text);
    /* a vehicle file integrates at the step's mean speed unless it says
     * "end" or starts from a thesis preset, whose figures keep the end
     * speed point */
    if (!st && !c->given[K_SPEED_POINT] && !c->base_thesis)
        c->work.speed_point = LEV_SPEED_MID;
    if (!st)
        st = finish(c);
    if (!st)
        memcpy(out, &c->work, sizeof *out);
    else
        memset(der, 0, sizeof *der);
    free(c);
    return st;
}

int lev_vehicle_load(const char *path, const lev_vehicle *base,
                     lev_vehicle *out, lev_vehicle_derived *derived,
                     lev_error *err)
{
    if (!path)
        return lev_fail(err, LEV_E_INVALID, "", 0, "", "no vehicle file path");
    char *text = NULL;
    int st = lev_read_file(path, &text, NULL, err);
    if (st)
        return st;
    /* map files are relative to the vehicle file's folder */
    char dir[1024];
    const char *slash = strrchr(path, '/');
    const char *bslash = strrchr(path, '\\');
    if (bslash && (!slash || bslash > slash))
        slash = bslash;
    const char *dirp = NULL;
    if (slash) {
        size_t n = slash == path ? 1 : (size_t)(slash - path);
        if (n < sizeof dir) {
            memcpy(dir, path, n);
            dir[n] = '\0';
            dirp = dir;
        } else {
            free(text);
            return lev_fail(err, LEV_E_INVALID, path, 0, "", "path too long");
        }
    }
    st = lev_vehicle_parse(text, path, dirp, base, out, derived, err);
    free(text);
    return st;
}

const char *lev_vehicle_name(const lev_vehicle *v)
{
    return v ? v->name : "";
}

int lev_vehicle_spec_is_file(const char *spec)
{
    if (!spec)
        return 0;
    for (const char *const *n = lev_vehicle_preset_names(); *n; n++)
        if (strcmp(*n, spec) == 0)
            return 0; /* a preset, even beside a file of that name */
    struct stat st;
    return (stat(spec, &st) == 0 && S_ISREG(st.st_mode)) || strchr(spec, '/') ||
           strchr(spec, '.');
}

int lev_vehicle_open(const char *spec, lev_vehicle *v,
                     lev_vehicle_derived *derived, lev_error *err)
{
    lev_vehicle_derived local;
    if (!derived)
        derived = &local;
    memset(derived, 0, sizeof *derived);
    if (!v)
        return lev_fail(err, LEV_E_INVALID, "", 0, "", "lev_vehicle_open: no vehicle");
    if (!spec)
        spec = "quadricycle";
    if (!lev_vehicle_spec_is_file(spec))
        return lev_vehicle_preset(spec, v, err);
    lev_vehicle *base = malloc(sizeof *base); /* 150 KB: not on the stack */
    if (!base)
        return lev_fail(err, LEV_E_NOMEM, spec, 0, "", "out of memory");
    lev_vehicle_default(base);
    int st = lev_vehicle_load(spec, base, v, derived, err);
    free(base);
    return st;
}

int lev_vehicle_set(lev_vehicle *v, const char *assignment, lev_error *err)
{
    const char *file = "--set";
    if (!v || !assignment)
        return lev_fail(err, LEV_E_INVALID, file, 0, "",
                        "lev_vehicle_set: no vehicle or no assignment");
    const char *eq = strchr(assignment, '=');
    if (!eq)
        return lev_fail(err, LEV_E_PARSE, file, 0, "",
                        "expected section.key=value, got '%.200s'", assignment);
    const char *s = assignment, *e = eq;
    while (s < e && isspace((unsigned char)*s))
        s++;
    while (e > s && isspace((unsigned char)e[-1]))
        e--;
    char name[128];
    size_t n = (size_t)(e - s);
    if (n == 0 || n >= sizeof name)
        return lev_fail(err, LEV_E_PARSE, file, 0, "",
                        "expected section.key=value, got '%.200s'", assignment);
    memcpy(name, s, n);
    name[n] = '\0';
    char *dot = strchr(name, '.');
    if (!dot) {
        for (int k = 0; k < K_COUNT; k++)
            if (strcmp(KEYS[k].key, name) == 0)
                return lev_fail(err, LEV_E_UNKNOWN, file, 0, name,
                                "the key needs its section: did you mean "
                                "%s.%s=...?",
                                SECTION_NAMES[KEYS[k].sect], name);
        return lev_fail(err, LEV_E_PARSE, file, 0, name,
                        "expected section.key=value (e.g. "
                        "vehicle.mass_kg=900)");
    }
    *dot = '\0';
    const char *keyname = dot + 1;

    lev_vehicle_derived der;
    memset(&der, 0, sizeof der);
    ctx *c = ctx_new(v, file, &der, err);
    if (!c)
        return lev_fail(err, LEV_E_NOMEM, file, 0, "", "out of memory");
    c->set_mode = 1;
    int st = LEV_OK;
    int sect = find_section(name);
    int key = -1;
    if (sect < 0) {
        st = unknown_section(c, 0, name);
    } else if ((key = find_key(sect, keyname)) < 0) {
        st = unknown_key(c, 0, sect, keyname);
    } else {
        c->p = eq + 1;
        c->lineno = 0;
        skip_blank(c);
        while (isspace((unsigned char)*c->p))
            c->p++;
        if (*c->p == '\0') {
            st = failk(c, LEV_E_PARSE, 0, key, "missing value after '='");
        } else {
            st = read_value(c, key, 1);
            if (!st)
                st = apply(c, key, 0);
            if (!st) {
                while (isspace((unsigned char)*c->p))
                    c->p++;
                if (*c->p)
                    st = failk(c, LEV_E_PARSE, 0, key,
                               "unexpected text after the value: '%.40s'",
                               c->p);
            }
        }
    }
    if (!st)
        st = finish(c);
    if (!st)
        memcpy(v, &c->work, sizeof *v);
    free(c);
    return st;
}

/* ------------------------------------------------------------------ */
/* Keys by name: numbers set and read without text, the key list        */
/* ------------------------------------------------------------------ */

/* "section.key" -> the key's index, or -1. */
static int resolve_key(const char *name)
{
    const char *dot = strchr(name, '.');
    if (!dot || dot == name)
        return -1;
    char sect[32];
    size_t n = (size_t)(dot - name);
    if (n >= sizeof sect)
        return -1;
    memcpy(sect, name, n);
    sect[n] = '\0';
    int s = find_section(sect);
    return s < 0 ? -1 : find_key(s, dot + 1);
}

/* A number held in one field whose setting derives nothing else: setting
 * it is the range check, the store and the checks of the whole vehicle.
 * The motor ratings and loss coefficients rebuild the motor's curve and
 * map, a CVT's ratio range its map: those go through lev_vehicle_set. */
static int direct_key(int k)
{
    const key_spec *s = &KEYS[k];
    if (s->type != T_NUM && s->type != T_INT)
        return 0;
    if (s->act != A_FIELD && s->act != A_ABC && s->act != A_INT)
        return 0;
    switch (k) {
    case K_M_PEAK_P: case K_M_PEAK_T: case K_M_MAX_RPM: case K_M_MAX_RADPS:
    case K_M_LOSS_CU: case K_M_LOSS_T: case K_M_LOSS_FE: case K_M_LOSS_W:
    case K_M_LOSS_0: case K_GB_RMIN: case K_GB_RMAX:
        return 0;
    default:
        return 1;
    }
}

static int set_by_text(lev_vehicle *v, const char *key, double x,
                       lev_error *err)
{
    char text[200];
    snprintf(text, sizeof text, "%.160s=%.17g", key, x);
    return lev_vehicle_set(v, text, err);
}

int lev_vehicle_set_number(lev_vehicle *v, const char *key, double x,
                           lev_error *err)
{
    if (!v || !key)
        return lev_fail(err, LEV_E_INVALID, "--set", 0, "",
                        "lev_vehicle_set_number: no vehicle or no key");
    if (!isfinite(x))
        return lev_fail(err, LEV_E_INVALID, "--set", 0, key,
                        "value %g is not a finite number", x);
    int k = resolve_key(key);
    if (k < 0 || !direct_key(k))
        return set_by_text(v, key, x, err);
    const key_spec *s = &KEYS[k];
    if (!in_range(s, x) || (s->type == T_INT && x != floor(x)))
        return set_by_text(v, key, x, err); /* its message */
    char *field = (char *)v + s->off;
    double old_d = 0.0;
    int old_i = 0, old_abc = v->road_load_abc;
    if (s->act == A_INT) {
        int iv = (int)x;
        memcpy(&old_i, field, sizeof old_i);
        memcpy(field, &iv, sizeof iv);
    } else {
        double d = convert(s->conv, x);
        memcpy(&old_d, field, sizeof old_d);
        memcpy(field, &d, sizeof d);
        if (s->act == A_ABC)
            v->road_load_abc = 1;
    }
    /* the cross checks of the file for one key given (cross_checks) */
    int ok = 1;
    if (k == K_M_RATED_P && v->motor_rated_power_W > v->motor_peak_power_W)
        ok = 0;
    if ((k == K_SOC_MIN || k == K_SOC_MAX) && !(v->soc_min < v->soc_max))
        ok = 0;
    if (ok && lev_vehicle_check(v, "--set", NULL) == LEV_OK)
        return LEV_OK;
    if (s->act == A_INT)
        memcpy(field, &old_i, sizeof old_i);
    else
        memcpy(field, &old_d, sizeof old_d);
    v->road_load_abc = old_abc;
    return set_by_text(v, key, x, err); /* its message */
}

static double unconvert(int conv, double x)
{
    switch (conv) {
    case C_KMH: return x * KMH_PER_MPS;
    case C_RPM: return x / RPM_TO_RADPS;
    case C_PCT: return 100.0 * tan(x);
    case C_DEG: return x / DEG_TO_RAD;
    case C_PER_KMH: return x / KMH_PER_MPS;
    case C_PER_KMH2: return x / (KMH_PER_MPS * KMH_PER_MPS);
    default: return x;
    }
}

int lev_vehicle_get(const lev_vehicle *v, const char *key, double *x,
                    lev_error *err)
{
    if (!v || !key || !x)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_vehicle_get: no vehicle, key or value");
    *x = NAN;
    int k = resolve_key(key);
    if (k < 0) {
        if (strlen(key) >= 120)
            return lev_fail(err, LEV_E_UNKNOWN, "", 0, key,
                            "unknown key '%.60s...': no key is that long", key);
        for (const char *q = key; *q; q++)
            if (isspace((unsigned char)*q) || *q == '=')
                return lev_fail(err, LEV_E_UNKNOWN, "", 0, key,
                                "unknown key '%.200s' (a key is section.key, "
                                "without spaces or '=')", key);
        /* the message of --set: the unknown section or key, the nearest */
        lev_vehicle *tmp = malloc(sizeof *tmp);
        if (!tmp)
            return lev_fail(err, LEV_E_NOMEM, "", 0, key, "out of memory");
        *tmp = *v;
        char text[512];
        snprintf(text, sizeof text, "%.400s=0", key);
        lev_error e;
        lev_error_clear(&e);
        int st = lev_vehicle_set(tmp, text, &e);
        free(tmp);
        if (st == LEV_OK || st == LEV_E_INVALID)
            st = LEV_E_UNKNOWN; /* (not a key of the table either way) */
        /* "--set: KEY: text" -> "KEY: text" */
        const char *m = e.message;
        if (strncmp(m, "--set: ", 7) == 0)
            m += 7;
        size_t kl = strlen(key);
        if (strncmp(m, key, kl) == 0 && m[kl] == ':' && m[kl + 1] == ' ')
            m += kl + 2;
        return lev_fail(err, st, "", 0, key, "%s", *m ? m : "unknown key");
    }
    const key_spec *s = &KEYS[k];
    if (s->act == A_LOCAL)
        return lev_fail(err, LEV_E_INVALID, "", 0, key,
                        "is an input from which the vehicle derives a value "
                        "(see docs/vehicle-file.md), not a value it holds");
    if (s->act != A_FIELD && s->act != A_ABC && s->act != A_INT)
        return lev_fail(err, LEV_E_INVALID, "", 0, key,
                        "is %s, not a number: lev_vehicle_format writes it",
                        s->type == T_STR ? "a string" : "a table");
    const char *field = (const char *)v + s->off;
    if (s->act == A_INT) {
        int iv;
        memcpy(&iv, field, sizeof iv);
        *x = iv;
    } else {
        double d;
        memcpy(&d, field, sizeof d);
        *x = unconvert(s->conv, d);
    }
    return LEV_OK;
}

int lev_vehicle_key_count(void)
{
    return K_COUNT;
}

/* The unit of a key from its name's suffix (docs/vehicle-file.md: the unit
 * is in every name). */
static void key_unit(const char *key, char *out, size_t size)
{
    static const char *const SUFFIX[][2] = {
        {"_J_per_kgK", "J/(kg K)"}, {"_W_per_K", "W/K"},
        {"_N_per_kmh2", "N/(km/h)^2"}, {"_N_per_kmh", "N/(km/h)"},
        {"_Ns2pm2", "N s^2/m^2"}, {"_Nspm", "N s/m"}, {"_kgpm3", "kg/m^3"},
        {"_kgm2", "kg m^2"}, {"_mps2", "m/s^2"}, {"_radps", "rad/s"},
        {"_mps", "m/s"}, {"_kmh", "km/h"}, {"_rpm", "rpm"}, {"_Nm", "N m"},
        {"_m2", "m^2"}, {"_mm", "mm"}, {"_kg", "kg"}, {"_Ah", "Ah"},
        {"_Pa", "Pa"}, {"_pct", "%"}, {"_deg", "deg"}, {"_rad", "rad"},
        {"_ohm", "ohm"}, {"_hours", "h"}, {"_W", "W"}, {"_V", "V"},
        {"_A", "A"}, {"_C", "degC"}, {"_K", "K"}, {"_N", "N"}, {"_s", "s"},
        {"_m", "m"}};
    size_t n = strlen(key), best = 0;
    const char *unit = "";
    for (size_t i = 0; i < sizeof SUFFIX / sizeof *SUFFIX; i++) {
        size_t m = strlen(SUFFIX[i][0]);
        if (m <= n && m > best && strcmp(key + n - m, SUFFIX[i][0]) == 0) {
            best = m;
            unit = SUFFIX[i][1];
        }
    }
    snprintf(out, size, "%s", unit);
}

int lev_vehicle_key(int index, lev_key_info *info)
{
    if (!info || index < 0 || index >= K_COUNT)
        return LEV_E_INVALID;
    const key_spec *s = &KEYS[index];
    memset(info, 0, sizeof *info);
    snprintf(info->name, sizeof info->name, "%s.%s", SECTION_NAMES[s->sect],
             s->key);
    info->kind = s->type == T_NUM    ? LEV_KEY_NUMBER
                 : s->type == T_INT  ? LEV_KEY_INTEGER
                 : s->type == T_STR  ? LEV_KEY_STRING
                 : s->type == T_ARR1 ? LEV_KEY_TABLE
                                     : LEV_KEY_MAP;
    if (s->act == A_FIELD || s->act == A_ABC || s->act == A_INT)
        info->flags |= LEV_KEY_VALUE;
    if (s->act == A_LOCAL)
        info->flags |= LEV_KEY_INPUT;
    if (s->flags & R_AXIS)
        info->flags |= LEV_KEY_AXIS;
    key_unit(s->key, info->unit, sizeof info->unit);
    if (s->type == T_STR)
        snprintf(info->range, sizeof info->range, "a string");
    else
        range_text(s, info->range, sizeof info->range);
    info->lo = (s->flags & R_LO) ? s->lo : -INFINITY;
    info->hi = (s->flags & R_HI) ? s->hi : INFINITY;
    info->lo_open = !(s->flags & R_LO) || (s->flags & R_LO_OPEN);
    info->hi_open = !(s->flags & R_HI) || (s->flags & R_HI_OPEN);
    return LEV_OK;
}

/* lev_vehicle_check's pass over the key table: every number the vehicle
 * holds within the range its key has in the file. */
int lev_vehicle_check_keys(const lev_vehicle *v, const char *file,
                           lev_error *err)
{
    for (int k = 0; k < K_COUNT; k++) {
        const key_spec *s = &KEYS[k];
        if (s->conv != C_NONE ||
            (s->act != A_FIELD && s->act != A_ABC && s->act != A_INT))
            continue;
        if (s->act == A_ABC && !v->road_load_abc)
            continue;
        double x;
        const char *field = (const char *)v + s->off;
        if (s->act == A_INT) {
            int iv;
            memcpy(&iv, field, sizeof iv);
            x = iv;
        } else {
            memcpy(&x, field, sizeof x);
        }
        if (!isfinite(x) || !in_range(s, x)) {
            char range[64], name[64];
            range_text(s, range, sizeof range);
            snprintf(name, sizeof name, "%s.%s", SECTION_NAMES[s->sect], s->key);
            return lev_fail(err, LEV_E_INVALID, file ? file : "", 0, name,
                            "must be %s, is %.17g", range, x);
        }
    }
    return LEV_OK;
}

