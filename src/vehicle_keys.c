/* Vehicle files: the schema.  The key table (the section, type, unit
 * conversion and range of every key), what a key says (its name, type
 * and range in words, its unit into SI), the sections and keys by name
 * with "did you mean", and the keys by name of the API: numbers set and
 * read without text, the key list, the range check of a vehicle.  The
 * reader is vehicle_file.c and vehicle_toml.c. */
#include "vehicle_parse.h"

#include <ctype.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ */
/* Keys                                                                 */
/* ------------------------------------------------------------------ */

const char *const vt_section_names[S_COUNT] = {
    "vehicle", "environment", "driveline", "gearbox", "motor",
    "inverter", "aux",        "battery",   "thermal", "model", "brake"};

#define OFF(f) offsetof(lev_vehicle, f)
#define ANY 0.0, 0.0, 0u
#define GT0 0.0, 0.0, R_LO | R_LO_OPEN
#define GE0 0.0, 0.0, R_LO
#define FRAC 0.0, 1.0, R_LO | R_LO_OPEN | R_HI
#define UNIT 0.0, 1.0, R_LO | R_HI
#define TEMP LEV_TEMP_MIN_C, LEV_TEMP_MAX_C, R_LO | R_HI

const key_spec vt_keys[K_COUNT] = {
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
    [K_M_CAP] = {S_MOTOR, T_INT, A_INT, C_NONE, 0, "cap_peak_power",
                 OFF(motor_power_capped), 0.0, 1.0, R_LO | R_HI},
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
/* What a key says: its name, type, range, unit                         */
/* ------------------------------------------------------------------ */

void vt_key_field(int key, char *buf, size_t size)
{
    snprintf(buf, size, "%s.%s", vt_section_names[vt_keys[key].sect],
             vt_keys[key].key);
}

const char *vt_type_name(int type)
{
    switch (type) {
    case T_NUM: return "a number";
    case T_INT: return "a whole number";
    case T_STR: return "a string";
    case T_ARR1: return "an array of numbers";
    default: return "a map (an array of rows)";
    }
}

int vt_in_range(const key_spec *k, double x)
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

void vt_range_text(const key_spec *k, char *buf, size_t size)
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

double vt_convert(int conv, double x)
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

/* ------------------------------------------------------------------ */
/* Sections and keys by name, "did you mean"                            */
/* ------------------------------------------------------------------ */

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

int vt_find_section(const char *name)
{
    for (int s = 0; s < S_COUNT; s++)
        if (strcmp(vt_section_names[s], name) == 0)
            return s;
    return -1;
}

int vt_find_key(int sect, const char *name)
{
    for (int k = 0; k < K_COUNT; k++)
        if (vt_keys[k].sect == sect && strcmp(vt_keys[k].key, name) == 0)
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
        if (vt_keys[k].sect != sect)
            continue;
        const char *known = vt_keys[k].key;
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

int vt_unknown_key(ctx *c, int line, int sect, const char *name)
{
    char field[200];
    snprintf(field, sizeof field, "%s.%s", vt_section_names[sect], name);
    for (int s = 0; s < S_COUNT; s++) {
        if (s != sect && vt_find_key(s, name) >= 0)
            return vt_fail_at(c, LEV_E_UNKNOWN, line, field,
                              "unknown key '%s' in [%s]; it belongs in [%s]",
                              name, vt_section_names[sect],
                              vt_section_names[s]);
    }
    size_t nl = strlen(name);
    if ((nl > 6 && strcmp(name + nl - 6, ".scale") == 0) ||
        (nl > 11 && strcmp(name + nl - 11, ".loss_scale") == 0))
        return vt_fail_at(c, LEV_E_UNKNOWN, line, field,
                          "'%s' is a parameter of levsim sweep and levsim fit "
                          "(--param %s=...), not a vehicle key: set the table "
                          "itself, or write the scaled vehicle with levsim fit "
                          "--vehicle-out", field, field);
    int k = nearest_key(sect, name);
    if (k >= 0)
        return vt_fail_at(c, LEV_E_UNKNOWN, line, field,
                          "unknown key '%s' in [%s]; did you mean '%s'?", name,
                          vt_section_names[sect], vt_keys[k].key);
    return vt_fail_at(c, LEV_E_UNKNOWN, line, field,
                      "unknown key '%s' in [%s] (docs/vehicle-file.md lists "
                      "the keys)",
                      name, vt_section_names[sect]);
}

int vt_unknown_section(ctx *c, int line, const char *name)
{
    int best = -1, best_d = 99;
    for (int s = 0; s < S_COUNT; s++) {
        int d = edit_distance(name, vt_section_names[s]);
        if (d < best_d) {
            best_d = d;
            best = s;
        }
    }
    if (best >= 0 && best_d <= 2 && (size_t)best_d < strlen(name))
        return vt_fail_at(c, LEV_E_UNKNOWN, line, "",
                          "unknown section [%s]; did you mean [%s]?", name,
                          vt_section_names[best]);
    char list[200] = "";
    size_t used = 0;
    for (int s = 0; s < S_COUNT && used < sizeof list; s++)
        used += (size_t)snprintf(list + used, sizeof list - used, "%s[%s]",
                                 s ? ", " : "", vt_section_names[s]);
    return vt_fail_at(c, LEV_E_UNKNOWN, line, "",
                      "unknown section [%s] (sections: %s)", name, list);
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
    int s = vt_find_section(sect);
    return s < 0 ? -1 : vt_find_key(s, dot + 1);
}

/* A number held in one field whose setting derives nothing else: setting
 * it is the range check, the store and the checks of the whole vehicle.
 * The motor ratings and loss coefficients rebuild the motor's curve and
 * map, a CVT's ratio range its map: those go through lev_vehicle_set. */
static int direct_key(int k)
{
    const key_spec *s = &vt_keys[k];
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
    const key_spec *s = &vt_keys[k];
    if (!vt_in_range(s, x) || (s->type == T_INT && x != floor(x)))
        return set_by_text(v, key, x, err); /* its message */
    char *field = (char *)v + s->off;
    double old_d = 0.0;
    int old_i = 0, old_abc = v->road_load_abc;
    if (s->act == A_INT) {
        int iv = (int)x;
        memcpy(&old_i, field, sizeof old_i);
        memcpy(field, &iv, sizeof iv);
    } else {
        double d = vt_convert(s->conv, x);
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
    const key_spec *s = &vt_keys[k];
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
    const key_spec *s = &vt_keys[index];
    memset(info, 0, sizeof *info);
    snprintf(info->name, sizeof info->name, "%s.%s", vt_section_names[s->sect],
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
        vt_range_text(s, info->range, sizeof info->range);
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
        const key_spec *s = &vt_keys[k];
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
        if (!isfinite(x) || !vt_in_range(s, x)) {
            char range[64], name[64];
            vt_range_text(s, range, sizeof range);
            snprintf(name, sizeof name, "%s.%s", vt_section_names[s->sect],
                     s->key);
            return lev_fail(err, LEV_E_INVALID, file ? file : "", 0, name,
                            "must be %s, is %.17g", range, x);
        }
    }
    return LEV_OK;
}
