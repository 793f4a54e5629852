/* The default vehicle (the thesis quadricycle), its presets, the physical
 * checks of a parameter set, and the builders of the default maps.
 *
 * Where each number comes from is stated beside it; docs/model.md explains
 * the maps the thesis does not publish (motor efficiency, CVT schedule,
 * battery OCV/R shapes). */
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define PI 3.14159265358979323846
#define RPM_TO_RADPS (PI / 30.0)

/* ---- default loss model of the motor (docs/model.md, "Motor") --------
 * P_loss = kc*T^2 + kh*w + ke*w^2 + p0 + kp*|T w|
 * copper (kc), hysteresis (kh), eddy current and windage (ke), a constant
 * (p0: bearings, sensors) and stray-load/PWM losses proportional to the
 * converted power (kp).  Values for the 12 kW / 37 N m reference motor;
 * they put the best efficiency at 0.90 and the low-speed peak-torque corner
 * near 0.85, the range of table 3.2 (0.3 to 0.9). */
#define LOSS_KC_W_PER_NM2 1.2
#define LOSS_KH_W_S 0.10
#define LOSS_KE_W_S2 3.0e-4
#define LOSS_P0_W 12.0
#define LOSS_KP 0.055
#define EFF_FLOOR 0.30 /* lowest value of table 3.2, used near zero load */
#define EFF_CEIL 0.90  /* highest value of table 3.2 (the thesis's motor) */
#define REF_PEAK_POWER_W 12000.0

/* ---- default lead-acid shapes (docs/model.md, "Battery") ------------
 * OCV of one 12 V unit vs SOC, normalised to 1 at SOC 1: nearly linear in
 * the acid concentration from 20 % to 100 %, with the knee of acid
 * depletion below; 10 V at SOC 0 gives the 60 V pack floor of table 3.2.
 * Resistance normalised to R(1) = 1 (4.5 mOhm per unit, table 2.1): a
 * shallow minimum near 80 % SOC and a steep rise when empty, spanning the
 * 26 to 42 mOhm pack range of table 3.2. */
static const double SOC_NODES[11] = {0.0, 0.1, 0.2, 0.3, 0.4, 0.5,
                                     0.6, 0.7, 0.8, 0.9, 1.0};
static const double OCV_UNIT_V[11] = {10.00, 10.85, 11.12, 11.28,
                                      11.42, 11.54, 11.64, 11.74,
                                      11.83, 11.92, 12.00};
static const double R_PACK_MOHM[11] = {42.0, 38.5, 35.0, 32.0, 29.8, 28.2,
                                       27.0, 26.3, 26.0, 26.4, 27.0};

static double motor_loss_W(double torque_Nm, double omega_radps, double scale)
{
    /* Scaling to another rating keeps the efficiency at the same fraction
     * of torque and speed: losses scale with power for torque-scaled
     * machines at equal speed range. */
    double t = torque_Nm / scale;
    return scale * (LOSS_KC_W_PER_NM2 * t * t + LOSS_KH_W_S * omega_radps +
                    LOSS_KE_W_S2 * omega_radps * omega_radps + LOSS_P0_W) +
           LOSS_KP * fabs(torque_Nm * omega_radps);
}

double lev_pmsm_loss_W(const lev_vehicle *v, double torque_Nm,
                       double omega_radps, double w_base)
{
    double tn = torque_Nm / v->motor_peak_torque_Nm, wn = omega_radps / w_base;
    return v->motor_peak_power_W *
           (v->motor_loss_copper * tn * tn + v->motor_loss_torque * fabs(tn) +
            v->motor_loss_iron * wn +
            v->motor_loss_windage * wn * wn + v->motor_loss_const);
}

void lev_build_motor_curve(lev_vehicle *v)
{
    lev_table1 *c = &v->motor_peak_torque;
    double t_peak = v->motor_peak_torque_Nm;
    double w_max = v->motor_max_speed_radps;
    double w_base = v->motor_peak_power_W / t_peak;
    if (w_base > w_max)
        w_base = w_max;
    /* 0 and the base speed, then 30 points of the constant-power branch. */
    int n = 0;
    c->x[n] = 0.0;
    c->y[n++] = t_peak;
    c->x[n] = w_base;
    c->y[n++] = t_peak;
    const int branch = 30;
    for (int k = 1; k <= branch && w_base < w_max; k++) {
        double w = w_base + (w_max - w_base) * k / branch;
        c->x[n] = w;
        c->y[n++] = v->motor_peak_power_W / w;
    }
    c->n = n;
}

void lev_build_motor_eff_map(lev_vehicle *v)
{
    lev_table2 *m = &v->motor_eff;
    double scale = v->motor_peak_power_W / REF_PEAK_POWER_W;
    double t_top = ceil(v->motor_peak_torque_Nm * 1.1);
    double w_top = v->motor_max_speed_radps;
    /* torque nodes as fractions of t_top, dense near zero where the
     * efficiency changes fastest (light load: cruising, coasting) */
    static const double FRAC[] = {0.005, 0.01, 0.02, 0.035, 0.05, 0.075, 0.1,
                                  0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8,
                                  0.9, 1.0};
    const int nf = (int)(sizeof FRAC / sizeof *FRAC), nt = 2 * nf + 1, nw = 20;
    m->nx = nt;
    m->ny = nw;
    for (int k = 0; k < nf; k++) {
        m->x[nf - 1 - k] = -t_top * FRAC[k];
        m->x[nf + 1 + k] = t_top * FRAC[k];
    }
    m->x[nf] = 0.0;
    for (int j = 0; j < nw; j++)
        m->y[j] = w_top * j / (nw - 1);
    /* PMSM: losses as fractions of the peak power at the base speed */
    double w_base = v->motor_peak_power_W / v->motor_peak_torque_Nm;
    for (int i = 0; i < nt; i++) {
        for (int j = 0; j < nw; j++) {
            double t = m->x[i], w = m->y[j];
            double p = fabs(t * w), eta = EFF_FLOOR;
            if (p > 0.0) {
                double loss = v->motor_loss_model == LEV_LOSS_PMSM
                                  ? lev_pmsm_loss_W(v, t, w, w_base)
                                  : motor_loss_W(t, w, scale);
                eta = t > 0.0 ? p / (p + loss) : (p - loss) / p;
            }
            m->z[i * nw + j] = eta < EFF_FLOOR ? EFF_FLOOR : eta;
        }
    }
}

void lev_build_cvt_map(lev_vehicle *v)
{
    /* Ratio schedule of a CVT controlled for motor speed: the target motor
     * speed rises with the power demand, from W_LO at no load to W_HI at
     * the motor's peak power; the ratio is target / omega_fd clamped to the
     * ratio range.  Values chosen so that the quadricycle on ECE-15 runs at
     * a mean ratio near 3.4 and below 5000 rpm (thesis section 3.3.1). */
    const double W_LO = 3200.0 * RPM_TO_RADPS, W_HI = 4500.0 * RPM_TO_RADPS;
    lev_table2 *m = &v->cvt_map;
    const int nw = 20, np = 25;
    double p_top = v->motor_peak_power_W;
    /* speed axis up to the final-drive speed at the governed top speed
     * (+20 %), or at 60 km/h when there is no governor */
    double v_top = v->max_speed_mps > 0.0 ? v->max_speed_mps : 60.0 / 3.6;
    double w_top = 1.2 * v_top / v->rolling_radius_m * v->final_drive_ratio;
    m->nx = nw;
    m->ny = np;
    for (int i = 0; i < nw; i++)
        m->x[i] = w_top * i / (nw - 1);
    for (int j = 0; j < np; j++)
        m->y[j] = -p_top + 2.0 * p_top * j / (np - 1);
    for (int i = 0; i < nw; i++) {
        for (int j = 0; j < np; j++) {
            double frac = fmin(fabs(m->y[j]) / p_top, 1.0);
            double target = W_LO + (W_HI - W_LO) * frac;
            double r = m->x[i] > 0.0 ? target / m->x[i] : v->ratio_max;
            r = fmin(fmax(r, v->ratio_min), v->ratio_max);
            m->z[i * np + j] = r;
        }
    }
}

void lev_build_battery_tables(lev_vehicle *v, int units, double unit_ocv_V,
                              double unit_r_ohm)
{
    v->battery_ocv.n = 11;
    v->battery_r.n = 11;
    for (int i = 0; i < 11; i++) {
        v->battery_ocv.x[i] = SOC_NODES[i];
        v->battery_r.x[i] = SOC_NODES[i];
        v->battery_ocv.y[i] = units * unit_ocv_V * (OCV_UNIT_V[i] / 12.0);
        v->battery_r.y[i] = units * unit_r_ohm * (R_PACK_MOHM[i] / 27.0);
    }
}

/* NMC Li-ion cell: OCV vs SOC (a typical curve: 3.30 V empty, a plateau
 * near 3.6-3.8 V, 4.15 V full) and a resistance that rises below 20 % SOC.
 * `cells` in series; r_pack_ohm at SOC 1. */
static const double NMC_OCV_V[11] = {3.30, 3.50, 3.58, 3.63, 3.68, 3.73,
                                     3.80, 3.88, 3.96, 4.05, 4.15};
static const double NMC_R_REL[11] = {1.60, 1.25, 1.10, 1.04, 1.01, 1.00,
                                     1.00, 1.00, 1.00, 1.00, 1.00};

void lev_build_li_ion_tables(lev_vehicle *v, int cells, double capacity_Ah,
                             double r_pack_ohm)
{
    (void)capacity_Ah;
    v->battery_ocv.n = 11;
    v->battery_r.n = 11;
    for (int i = 0; i < 11; i++) {
        v->battery_ocv.x[i] = SOC_NODES[i];
        v->battery_r.x[i] = SOC_NODES[i];
        v->battery_ocv.y[i] = cells * NMC_OCV_V[i];
        v->battery_r.y[i] = r_pack_ohm * NMC_R_REL[i];
    }
}

/* ---- temperature defaults (docs/temperature.md) ----------------------- */

/* Temperature nodes of the default tables, °C. */
static const double TEMP_NODES_C[8] = {-20, -10, 0, 10, 20, 30, 40, 50};

/* Lead-acid (the thesis's 6-EVF-120 pack).  Capacity vs temperature: the
 * shape of VRLA and flooded datasheet curves (about 0.6 %/K near room
 * temperature, steeper in the cold), normalised to 20 °C.  Resistance: a
 * rise of about 30 % at 0 °C and a doubling at -20 °C, the electrolyte's
 * conductivity falling with temperature.  OCV: +0.2 mV/K per cell, 6
 * cells per 12 V unit, the usual lead-acid temperature coefficient.
 * Peukert k = 1.15 (lead-acid traction batteries: 1.1-1.3) against the
 * 10-hour rate of table 2.1 (140 Ah at 14 A).  Thermal: the pack's 168 kg
 * at 700 J/(kg K) (lead, acid and case) and 5 W/K to ambient (a closed
 * battery box, a time constant of about 6.5 h).  All assumed, none
 * measured. */
static const double LA_CAP[8] = {0.60, 0.73, 0.85, 0.93, 1.00, 1.03, 1.06, 1.08};
static const double LA_R[8] = {2.00, 1.60, 1.30, 1.12, 1.00, 0.92, 0.86, 0.82};

/* Lithium-ion (NMC, the Twizy and Changchun packs).  Resistance: about
 * 1.75 at 0 °C and 2.6 at -10 °C, an apparent activation energy near 20
 * kJ/mol below 20 °C, flattening above it where the ohmic part dominates;
 * capacity: 82 % at -10 °C, 90 % at 0 °C, 2 % more at 40 °C; OCV shift 0
 * (entropic coefficients of some 0.1 mV/K per cell).  Assumed, shaped
 * after published NMC cell data. */
static const double LI_CAP[8] = {0.70, 0.82, 0.90, 0.96, 1.00, 1.01, 1.02, 1.02};
static const double LI_R[8] = {4.00, 2.60, 1.75, 1.30, 1.00, 0.85, 0.77, 0.72};

/* Charge acceptance of an NMC pack vs its temperature, over the limit at
 * 20-45 °C: lithium plating limits charging in the cold (a quarter at
 * -10 °C, under half at 0 °C) and packs derate above 45 °C.  Assumed,
 * shaped after published cold-weather recuperation losses
 * (docs/temperature.md); acts with the thermal model only. */
static void li_ion_charge_factor(lev_vehicle *v)
{
    static const double t[8] = {-20, -10, 0, 10, 20, 45, 55, 60};
    static const double f[8] = {0.10, 0.25, 0.45, 0.75, 1.0, 1.0, 0.5, 0.0};
    v->charge_factor_T.n = 8;
    memcpy(v->charge_factor_T.x, t, sizeof t);
    memcpy(v->charge_factor_T.y, f, sizeof f);
}

static void temperature_tables(lev_vehicle *v, const double *cap,
                               const double *r, double ocv_V_per_K)
{
    v->capacity_factor_T.n = v->r_factor_T.n = v->ocv_shift_T.n = 8;
    for (int i = 0; i < 8; i++) {
        double t = TEMP_NODES_C[i];
        v->capacity_factor_T.x[i] = v->r_factor_T.x[i] = v->ocv_shift_T.x[i] = t;
        v->capacity_factor_T.y[i] = cap[i];
        v->r_factor_T.y[i] = r[i];
        v->ocv_shift_T.y[i] = ocv_V_per_K * (t - 20.0) + 0.0; /* no -0 */
    }
    v->battery_ocv_T.nx = v->battery_ocv_T.ny = 0;
    v->battery_r_T.nx = v->battery_r_T.ny = 0;
}

/* The climate defaults of a vehicle without heating or air conditioning
 * (the thesis's quadricycle, the Twizy: a demister fan at most, inside
 * aux_power_W): comfort 21 °C, nothing drawn. */
static void no_climate(lev_vehicle *v)
{
    v->comfort_C = 21.0;
    v->climate_deadband_K = 4.0;
    v->heating_WpK = v->heating_max_W = 0.0;
    v->cooling_WpK = v->cooling_max_W = 0.0;
}

int lev_vehicle_default_abi(lev_vehicle *v, lev_abi caller)
{
    if (lev_abi_check(caller, NULL))
        return LEV_E_ABI;
    if (!v)
        return LEV_E_INVALID;
    memset(v, 0, sizeof *v);
    snprintf(v->name, sizeof v->name, "quadricycle");

    /* table 3.2 and section 3.2 */
    v->mass_kg = 898.0;             /* 650 + 10 + 6*28 + 70 (section 3.2)  */
    v->apparent_mass_coef = 1.05;   /* C_at, table 3.2                     */
    v->driving_axle_share = 0.54;   /* table 3.1                           */
    v->rolling_coef = 0.006;        /* calibrated, section 4.3             */
    v->rolling_radius_m = 0.257;    /* 125/80R13 at 97 %, section 3.2      */
    v->frontal_area_m2 = 2.14;      /* section 3.2                         */
    v->drag_coef = 0.65;            /* Twizy value, section 3.2            */
    v->max_speed_mps = 50.0 / 3.6;  /* V_max, table 3.1                    */
    v->air_density_kgpm3 = 1.25;    /* table 3.2                           */
    v->gravity_mps2 = 9.81;         /* table 3.2                           */
    v->grade_rad = 0.0;             /* slope 0 deg, table 3.2              */

    v->final_drive_ratio = 3.6;     /* section 3.2                         */
    v->final_drive_eff = 0.97;      /* section 3.2                         */
    v->gearbox = LEV_GEARBOX_CVT;
    v->ratio_min = 2.0;             /* section 2.2.1                       */
    v->ratio_max = 4.5;
    v->ratio_count = 13;            /* 2, 4.5 and 11 between               */
    /* gearbox efficiency 0.98 at the lowest ratio to 0.97 at the highest
     * (table 3.2): like a manual gearbox, whose higher gears lose less. */
    v->gearbox_eff.n = 2;
    v->gearbox_eff.x[0] = 2.0;
    v->gearbox_eff.y[0] = 0.98;
    v->gearbox_eff.x[1] = 4.5;
    v->gearbox_eff.y[1] = 0.97;

    v->motor_peak_power_W = 12000.0;  /* table 3.1                         */
    v->motor_rated_power_W = 6300.0;  /* table 3.1                         */
    v->motor_peak_torque_Nm = 37.0;   /* table 3.2                         */
    /* 9000 rpm: above the 8360 rpm that tau_g = 4.5 imposes at the governed
     * 50 km/h, so the governor, not the motor, sets the top speed. */
    v->motor_max_speed_radps = 9000.0 * RPM_TO_RADPS;
    v->derate = LEV_DERATE_TIMER;
    v->derate_after_s = 10.0;         /* section 2.3.3                     */
    v->derate_recovery = 1.0;         /* docs/model.md                     */

    v->inverter_eff = 0.95;           /* table 3.2                         */
    v->aux_power_W = 200.0;           /* calibrated, section 4.3           */
    /* braking as the thesis: the weight share of the driving axle to the
     * motor (regen_share and the regen-first limits act only with
     * brake.strategy = "regen_first") */
    v->brake_strategy = LEV_BRAKE_AXLE_SHARE;
    v->regen_share = 1.0;
    v->air_pressure_Pa = 101325.0;    /* standard atmosphere, sea level    */

    v->capacity_Ah = 140.0;           /* table 2.1                         */
    v->soc_min = 0.0;
    v->soc_max = 1.0;

    lev_build_cvt_map(v);
    lev_build_motor_curve(v);
    /* table 3.2's 12 kW peak holds between the curve's nodes too (their
     * linear interpolation of the constant-power part reached 12 007.9 W) */
    v->motor_power_capped = 1;
    lev_build_motor_eff_map(v);
    /* the thesis's motor: its efficiency within table 3.2's 0.3 .. 0.9
     * (the loss model puts a few cells at up to 0.909) */
    for (int k = 0; k < v->motor_eff.nx * v->motor_eff.ny; k++)
        if (v->motor_eff.z[k] > EFF_CEIL)
            v->motor_eff.z[k] = EFF_CEIL;
    lev_build_battery_tables(v, 6, 12.0, 0.0045); /* table 2.1 */

    /* temperature: off, as in the thesis; the values below act with
     * thermal = 1 (docs/temperature.md says where each comes from) */
    v->thermal = 0;
    v->ambient_C = 20.0;              /* the test's 20 °C, section 5.2     */
    temperature_tables(v, LA_CAP, LA_R, 6 * 6 * 0.0002);
    v->peukert_exponent = 1.15;
    v->peukert_ref_A = 140.0 / 10.0;  /* 10-hour rate, table 2.1           */
    v->battery_mass_kg = 6 * 28.0;    /* table 2.1                         */
    v->battery_cp_JpkgK = 700.0;
    v->battery_ua_WpK = 5.0;
    v->battery_ua_cabin_WpK = 0.0;
    no_climate(v);
    return LEV_OK;
}

static const char *const PRESETS[] = {"quadricycle", "quadricycle-initial",
                                      "twizy", "changchun", "changchun-dyno",
                                      NULL};

const char *const *lev_vehicle_preset_names(void) { return PRESETS; }

/* Renault Twizy 80 (L7e), for the RSK logs.  Published (data/logs README,
 * manufacturer data): kerb mass 474 kg with a 6.1 kWh Li-ion pack, 13 kW
 * peak and 57 N m motor, 80 km/h, 2338 x 1237 x 1454 mm, tyres 125/80R13
 * front and 145/80R13 rear (rear drive), a fixed reduction of 9.23.
 * Assumed (docs/presets.md): driver 75 kg, C_x 0.64 on 2.0 m2, K_r 0.010,
 * rated power 8 kW, 7500 rpm, 55 % of the weight on the driven rear axle,
 * pack 16 series NMC cells of 106 Ah (57.6 V nominal), 15 mOhm (fitted
 * to the RSK logs), aux 150 W,
 * inverter 0.95, reduction efficiency 0.96. */
static void preset_twizy(lev_vehicle *v)
{
    lev_vehicle_default(v);
    snprintf(v->name, sizeof v->name, "twizy");
    /* the step's mean speed: exact kinetic energy (the thesis's end speed
     * stays for its own presets only) */
    v->speed_point = LEV_SPEED_MID;
    v->mass_kg = 474.0 + 75.0;
    v->driving_axle_share = 0.55;
    v->rolling_coef = 0.010;
    v->rolling_radius_m = (145.0 * 0.80 + 25.4 * 13.0 / 2.0) * 0.97 / 1000.0;
    v->frontal_area_m2 = 2.0;
    v->drag_coef = 0.64;
    v->max_speed_mps = 80.0 / 3.6;
    v->final_drive_ratio = 9.23;
    v->final_drive_eff = 0.96;
    v->gearbox = LEV_GEARBOX_FIXED;
    v->ratio_min = v->ratio_max = 1.0;
    v->ratio_count = 1;
    v->gearbox_eff.n = 1;
    v->gearbox_eff.x[0] = 1.0;
    v->gearbox_eff.y[0] = 1.0;
    v->motor_peak_power_W = 13000.0;
    v->motor_rated_power_W = 8000.0;
    v->motor_peak_torque_Nm = 57.0;
    v->motor_max_speed_radps = 7500.0 * RPM_TO_RADPS;
    lev_build_motor_curve(v);
    lev_build_motor_eff_map(v);
    v->aux_power_W = 150.0;
    v->capacity_Ah = 106.0;
    /* 15 mOhm: fitted on the 17 RSK trips (docs/validation.md); the
     * first guess, 60 mOhm, drained the simulated pack 12 points too fast */
    lev_build_li_ion_tables(v, 16, 106.0, 0.015);
    /* temperature: an NMC pack of about 60 kg (6.1 kWh at ~100 Wh/kg
     * including its case), 1000 J/(kg K), passively cooled (5 W/K); no
     * heating or air conditioning (the Twizy has neither) */
    temperature_tables(v, LI_CAP, LI_R, 0.0);
    v->peukert_exponent = 1.0;
    v->peukert_ref_A = 106.0;
    v->battery_mass_kg = 60.0;
    v->battery_cp_JpkgK = 1000.0;
    v->battery_ua_WpK = 5.0;
    no_climate(v);
}

/* Changchun BEV (logs of Yuan et al. 2024).  Published: chassis-dyno road
 * load A 179.4 N, B 0.28 N/(km/h), C 0.0235 N/(km/h)^2 at a test mass of
 * 1919 kg; a 375-400 V pack.  Assumed (docs/presets.md): a front-drive
 * mid-size BEV with a 150 kW / 310 N m motor to 12000 rpm, a 9.0 reduction
 * at 0.97, 0.3295 m tyres (225/55R17), 96 series NMC cells of 150 Ah,
 * 0.10 Ohm, aux 400 W, inverter 0.96, governed 160 km/h. */
static void preset_changchun(lev_vehicle *v)
{
    lev_vehicle_default(v);
    snprintf(v->name, sizeof v->name, "changchun");
    v->mass_kg = 1919.0;
    v->apparent_mass_coef = 1.03;
    v->driving_axle_share = 0.58;
    v->road_load_abc = 1;
    /* A on the road: 193.4 N, calibrated with aux.driving_W on road trips
     * 001-021 and judged on 022-030 (docs/validation.md), against the
     * 179.4 N of the dynamometer setting (K_r 0.0103 against 0.0095: real
     * roads roll a little harder than a coast-down track); the dynamometer
     * tests take --set vehicle.road_A_N=179.4 */
    v->road_A_N = 193.4;
    v->road_B_Nspm = 0.28 * 3.6;           /* N/(km/h) -> N s/m        */
    v->road_C_Ns2pm2 = 0.0235 * 3.6 * 3.6; /* N/(km/h)^2 -> N s2/m2    */
    v->rolling_coef = 193.4 / (1919.0 * 9.81); /* for reference only */
    /* the coast-down's air: 20 °C at sea level; the C term is scaled by
     * the density at each step's ambient (air_density_from_ambient) */
    v->air_density_from_ambient = 1;
    v->air_pressure_Pa = 101325.0;
    v->air_density_kgpm3 = lev_air_density_kgpm3(20.0, 101325.0);
    v->frontal_area_m2 = 2.3;
    v->drag_coef = 2.0 * v->road_C_Ns2pm2 / (v->air_density_kgpm3 * 2.3);
    v->speed_point = LEV_SPEED_MID;
    v->rolling_radius_m = (225.0 * 0.55 + 25.4 * 17.0 / 2.0) * 0.97 / 1000.0;
    v->max_speed_mps = 160.0 / 3.6;
    v->final_drive_ratio = 9.0;
    v->final_drive_eff = 0.97;
    v->gearbox = LEV_GEARBOX_FIXED;
    v->ratio_min = v->ratio_max = 1.0;
    v->ratio_count = 1;
    v->gearbox_eff.n = 1;
    v->gearbox_eff.x[0] = 1.0;
    v->gearbox_eff.y[0] = 1.0;
    v->motor_peak_power_W = 150000.0;
    v->motor_rated_power_W = 70000.0;
    v->motor_peak_torque_Nm = 310.0;
    v->motor_max_speed_radps = 12000.0 * RPM_TO_RADPS;
    lev_build_motor_curve(v);
    /* PMSM losses from the DC input to the shaft, fitted to the published
     * inverter-to-motor map (150 points, 4-160 km/h x 30-310 N m) and
     * coasting losses of a 150 kW / 310 N m machine (VW ID.3, docs/model.md
     * "Motor"): the inverter's losses are in the map, so the inverter
     * itself is lossless here. */
    v->motor_loss_model = LEV_LOSS_PMSM;
    v->motor_loss_copper = 0.026;
    v->motor_loss_torque = 0.036;
    v->motor_loss_iron = 0.0;
    v->motor_loss_windage = 0.0027;
    v->motor_loss_const = 0.0002;
    lev_build_motor_eff_map(v);
    v->inverter_eff = 1.0;
    /* 430 W on the DC bus (the DC/DC converter's 12 V loads): the median
     * battery power at standstill of road trips 001-021 (docs/validation.md) */
    v->aux_power_W = 430.0;
    /* and 356 W more while the car moves (power steering, the brake vacuum
     * pump, the blower: loads a dynamometer test does not draw), calibrated
     * with A on road trips 001-021 */
    v->aux_driving_W = 356.0;
    v->aux_dc_side = 1;
    v->capacity_Ah = 150.0;
    lev_build_li_ion_tables(v, 96, 150.0, 0.10);
    /* full at 4.20 V per cell (403.2 V), the usual NMC end of charge: the
     * logs reach 400.1 V at rest (dynamometer test wltc_01), above the
     * generic curve's 4.15 V */
    v->battery_ocv.y[10] = 96 * 4.20;
    /* braking: regen first on the driven front axle up to 1.0 m/s2 (the
     * "D" position of production BEVs, 0.7-1.3 m/s2; the dynamometer
     * cycles' braking events put the cap there), fading out between 18 and
     * 6 km/h (the same events binned by speed: 0.21 of the wheels' braking
     * power reaches the pack at 8-12 km/h, 0.52 at 12-16); the pack
     * takes at most 80 kW (1.4 C) to 80 % SOC, tapering to 0 at full */
    v->brake_strategy = LEV_BRAKE_REGEN_FIRST;
    v->regen_share = 1.0;
    v->regen_max_decel_mps2 = 1.0;
    v->regen_fade_start_mps = 6.0 / 3.6;
    v->regen_fade_end_mps = 18.0 / 3.6;
    {
        static const double soc[4] = {0.0, 0.8, 0.95, 1.0};
        static const double pw[4] = {80e3, 80e3, 30e3, 0.0};
        v->charge_power_W.n = 4;
        memcpy(v->charge_power_W.x, soc, sizeof soc);
        memcpy(v->charge_power_W.y, pw, sizeof pw);
    }
    /* temperature: a 57.6 kWh NMC pack of about 400 kg at 1000 J/(kg K),
     * 10 W/K to ambient.  Climate: heating 12 W/K below 19 °C, calibrated
     * on the Changchun logs (docs/temperature-data.md: 11.75 W/K with the
     * motor-loss scale and aux fitted alongside; 150 W/K, a resistive
     * heater for a whole cabin, put the cold trips 67-94 % too high: the
     * drivers heated little at 6-14 °C), at most 5 kW; air conditioning
     * (COP ~2.5) of 60 W per kelvin above 23 °C up to 2.5 kW, assumed */
    temperature_tables(v, LI_CAP, LI_R, 0.0);
    v->peukert_exponent = 1.0;
    v->peukert_ref_A = 150.0;
    v->battery_mass_kg = 400.0;
    v->battery_cp_JpkgK = 1000.0;
    v->battery_ua_WpK = 10.0;
    v->comfort_C = 21.0;
    v->climate_deadband_K = 4.0;
    /* no climate load: the standstill draw of the 30 road trips is 430 W
     * whatever the ambient (6-27 °C; docs/validation.md), so these drivers
     * used neither heating nor air conditioning to speak of */
    v->heating_WpK = 0.0;
    v->heating_max_W = 5000.0;
    v->cooling_WpK = 0.0;
    v->cooling_max_W = 2500.0;
    li_ion_charge_factor(v);
}

int lev_vehicle_preset_abi(const char *name, lev_vehicle *v, lev_error *err,
                           lev_abi caller)
{
    int abi = lev_abi_check(caller, err);
    if (abi)
        return abi;
    if (!v)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_vehicle_preset: no vehicle");
    if (!name || strcmp(name, "quadricycle") == 0) {
        lev_vehicle_default(v);
        return LEV_OK;
    }
    if (strcmp(name, "quadricycle-initial") == 0) {
        lev_vehicle_default(v);
        snprintf(v->name, sizeof v->name, "quadricycle-initial");
        v->rolling_coef = 0.002; /* first estimate, table 3.2 */
        v->aux_power_W = 130.0;  /* headlights, section 3.2   */
        return LEV_OK;
    }
    if (strcmp(name, "twizy") == 0) {
        preset_twizy(v);
        return LEV_OK;
    }
    if (strcmp(name, "changchun") == 0) {
        preset_changchun(v);
        return LEV_OK;
    }
    if (strcmp(name, "changchun-dyno") == 0) {
        /* the same car in the dynamometer's test cell: the road load the
         * dynamometer applies (its A, not the road's), 15 W at standstill
         * (the median battery power at standstill of the 26 cycle tests),
         * none of the loads of driving on a road */
        preset_changchun(v);
        snprintf(v->name, sizeof v->name, "changchun-dyno");
        v->road_A_N = 179.4;
        v->rolling_coef = 179.4 / (1919.0 * 9.81); /* for reference only */
        v->aux_power_W = 15.0;
        v->aux_driving_W = 0.0;
        /* the dynamometer's C term does not follow the cell's air */
        v->air_density_from_ambient = 0;
        return LEV_OK;
    }
    return lev_fail(err, LEV_E_UNKNOWN, "", 0, "vehicle",
                    "unknown vehicle preset '%s' (presets: quadricycle, "
                    "quadricycle-initial, twizy, changchun, changchun-dyno; or "
                    "give a vehicle "
                    "file path)",
                    name);
}

/* ---- physical checks -------------------------------------------------- */

typedef struct {
    const char *file;
    lev_error *err;
    int status;
} checker;

static int bad(checker *c, const char *field, const char *fmt, double val)
{
    if (c->status)
        return c->status;
    char text[160];
    snprintf(text, sizeof text, fmt, val);
    c->status = lev_fail(c->err, LEV_E_INVALID, c->file, 0, field, "%s", text);
    return c->status;
}

static void positive(checker *c, const char *field, double x)
{
    if (!(isfinite(x) && x > 0.0))
        bad(c, field, "must be a finite number above 0, is %g", x);
}

/* a value a vehicle can have: lo .. hi (what it is, for the message) */
static void physical(checker *c, const char *field, double x, double lo,
                     double hi, const char *what)
{
    if (c->status || (isfinite(x) && x >= lo && x <= hi))
        return;
    char fmt[200];
    snprintf(fmt, sizeof fmt, "must be from %g to %g (%s), is %%g", lo, hi, what);
    bad(c, field, fmt, x);
}

static void nonneg(checker *c, const char *field, double x)
{
    if (!(isfinite(x) && x >= 0.0))
        bad(c, field, "must be a finite number >= 0, is %g", x);
}

static void fraction(checker *c, const char *field, double x)
{
    if (!(isfinite(x) && x > 0.0 && x <= 1.0))
        bad(c, field, "must be above 0 and at most 1, is %g", x);
}

static void table_range(checker *c, const char *field, const double *z, int n,
                        double lo, double hi, const char *what)
{
    for (int i = 0; i < n && !c->status; i++) {
        if (!(z[i] >= lo && z[i] <= hi)) {
            char fmt[160];
            snprintf(fmt, sizeof fmt, "value %d is %%g; %s", i + 1, what);
            bad(c, field, fmt, z[i]);
        }
    }
}

static void temperature(checker *c, const char *field, double t)
{
    if (!(isfinite(t) && t >= LEV_TEMP_MIN_C && t <= LEV_TEMP_MAX_C))
        bad(c, field, "%g °C is not a temperature a road vehicle meets "
            "(-60 to 80 °C)", t);
}

/* A 1-D table over temperature: empty (not used), one node (a constant) or
 * an increasing axis within the temperature limits, values in lo..hi. */
static void temp_axis_table(checker *c, const char *field, const lev_table1 *t,
                            double lo, double hi, const char *what,
                            lev_error *err)
{
    if (c->status || t->n == 0)
        return;
    if (t->n > 1 && lev_table1_check(t, field, err)) {
        c->status = LEV_E_INVALID;
        return;
    }
    if (t->n < 0 || t->n > LEV_TABLE1_MAX) {
        bad(c, field, "has %g nodes", t->n);
        return;
    }
    for (int i = 0; i < t->n && !c->status; i++)
        if (!(t->x[i] >= LEV_TEMP_MIN_C && t->x[i] <= LEV_TEMP_MAX_C)) {
            char fmt[160];
            snprintf(fmt, sizeof fmt, "temperature node %d is %%g °C, outside "
                     "-60 to 80 °C", i + 1);
            bad(c, field, fmt, t->x[i]);
        }
    table_range(c, field, t->y, t->n, lo, hi, what);
}

/* A 2-D table over (SOC, temperature): empty or checked like every map,
 * SOC within 0..1, temperatures within the limits. */
static void temp_map(checker *c, const char *field, const lev_table2 *t,
                     double lo, double hi, const char *what, lev_error *err)
{
    if (c->status || (t->nx == 0 && t->ny == 0))
        return;
    if (lev_table2_check(t, field, err)) {
        c->status = LEV_E_INVALID;
        return;
    }
    if (!(t->x[0] >= 0.0 && t->x[t->nx - 1] <= 1.0))
        bad(c, field, "the SOC axis must lie within 0 .. 1, starts at %g",
            t->x[0]);
    if (!c->status && !(t->y[0] >= LEV_TEMP_MIN_C && t->y[t->ny - 1] <= LEV_TEMP_MAX_C))
        bad(c, field, "the temperature axis must lie within -60 .. 80 °C, "
            "starts at %g", t->y[0]);
    table_range(c, field, t->z, t->nx * t->ny, lo, hi, what);
}

int lev_vehicle_check(const lev_vehicle *v, const char *file, lev_error *err)
{
    checker c = {file ? file : "", err, LEV_OK};
    physical(&c, "vehicle.mass_kg", v->mass_kg, 1.0, 1e6, "kg, a road vehicle");
    if (!(isfinite(v->apparent_mass_coef) && v->apparent_mass_coef >= 1.0 &&
          v->apparent_mass_coef < 3.0))
        bad(&c, "vehicle.apparent_mass_coef",
            "must be from 1 to 3 (apparent mass over mass), is %g",
            v->apparent_mass_coef);
    nonneg(&c, "vehicle.wheel_inertia_kgm2", v->wheel_inertia_kgm2);
    nonneg(&c, "motor.inertia_kgm2", v->motor_inertia_kgm2);
    fraction(&c, "vehicle.driving_axle_share", v->driving_axle_share);
    nonneg(&c, "vehicle.rolling_coef", v->rolling_coef);
    if (v->rolling_coef > 0.1)
        bad(&c, "vehicle.rolling_coef",
            "%g is not a rolling coefficient (tyres: 0.002 to 0.03)",
            v->rolling_coef);
    physical(&c, "vehicle.rolling_radius_m", v->rolling_radius_m, 0.05, 2.0,
             "m, a wheel");
    if (v->rolling_radius_m > 2.0)
        bad(&c, "vehicle.rolling_radius_m",
            "%g m is not a wheel radius (give metres)", v->rolling_radius_m);
    nonneg(&c, "vehicle.frontal_area_m2", v->frontal_area_m2);
    nonneg(&c, "vehicle.drag_coef", v->drag_coef);
    if (v->road_load_abc) {
        nonneg(&c, "vehicle.road_A_N", v->road_A_N);
        nonneg(&c, "vehicle.road_B_Nspm", v->road_B_Nspm);
        nonneg(&c, "vehicle.road_C_Ns2pm2", v->road_C_Ns2pm2);
    }
    if (!isfinite(v->max_speed_mps) || v->max_speed_mps < 0.0)
        bad(&c, "vehicle.max_speed_kmh", "must be >= 0 (0: no governor), "
            "is %g m/s", v->max_speed_mps);
    physical(&c, "environment.air_density_kgpm3", v->air_density_kgpm3, 0.01, 10.0,
             "kg/m3; air at sea level 1.2");
    physical(&c, "environment.gravity_mps2", v->gravity_mps2, 1.0, 30.0, "m/s2");
    if (!(isfinite(v->grade_rad) && fabs(v->grade_rad) < 0.8))
        bad(&c, "environment.grade_pct", "slope %g rad is beyond +-0.8 rad",
            v->grade_rad);

    /* ratios from 0.05 to 100 (the CVT map's range): a ratio near 0 makes
     * the motor torque per wheel force infinite and 0 x inf a NaN (found by
     * fuzzing: ratio = 0x1p-1074, fuzz/crashes/vehicle_file/) */
    if (!(isfinite(v->final_drive_ratio) && v->final_drive_ratio >= 0.05 &&
          v->final_drive_ratio <= 100.0))
        bad(&c, "driveline.final_drive_ratio", "must be from 0.05 to 100, is %g",
            v->final_drive_ratio);
    fraction(&c, "driveline.final_drive_eff", v->final_drive_eff);
    if (!(isfinite(v->ratio_min) && v->ratio_min >= 0.05 && v->ratio_min <= 100.0))
        bad(&c, v->gearbox == LEV_GEARBOX_FIXED ? "gearbox.ratio" : "gearbox.ratio_min",
            "must be from 0.05 to 100, is %g", v->ratio_min);
    if (v->gearbox == LEV_GEARBOX_CVT && !(v->ratio_max <= 100.0))
        bad(&c, "gearbox.ratio_max", "must be from 0.05 to 100, is %g", v->ratio_max);
    if (v->gearbox != LEV_GEARBOX_CVT && v->gearbox != LEV_GEARBOX_FIXED)
        bad(&c, "gearbox.type", "unknown gearbox kind %g", v->gearbox);
    if (v->gearbox == LEV_GEARBOX_CVT) {
        if (!(isfinite(v->ratio_max) && v->ratio_max > v->ratio_min))
            bad(&c, "gearbox.ratio_max", "must be above ratio_min, is %g",
                v->ratio_max);
        if (v->ratio_count < 2 || v->ratio_count > LEV_GEARS_MAX)
            bad(&c, "gearbox.ratio_count", "must be 2 to 256, is %g",
                v->ratio_count);
        if (!c.status &&
            lev_table2_check(&v->cvt_map, "gearbox.map_ratio", err))
            c.status = LEV_E_INVALID;
        table_range(&c, "gearbox.map_ratio", v->cvt_map.z,
                    v->cvt_map.nx * v->cvt_map.ny, 0.05, 100.0,
                    "ratios must be from 0.05 to 100");
    }
    if (!c.status && v->gearbox_eff.n == 1) {
        /* a one-point table is a constant */
    } else if (!c.status &&
               lev_table1_check(&v->gearbox_eff, "gearbox.eff", err)) {
        c.status = LEV_E_INVALID;
    }
    table_range(&c, "gearbox.eff", v->gearbox_eff.y, v->gearbox_eff.n, 0.01,
                1.0, "an efficiency must be from 0.01 to 1");

    physical(&c, "motor.peak_power_W", v->motor_peak_power_W, 1.0, 1e7, "W");
    physical(&c, "motor.rated_power_W", v->motor_rated_power_W, 1.0, 1e7, "W");
    if (!c.status && v->motor_rated_power_W > v->motor_peak_power_W)
        bad(&c, "motor.rated_power_W",
            "rated power %g W is above the peak power", v->motor_rated_power_W);
    physical(&c, "motor.peak_torque_Nm", v->motor_peak_torque_Nm, 1e-3, 1e5, "N m");
    positive(&c, "motor.max_speed_rpm", v->motor_max_speed_radps);
    if (!c.status &&
        lev_table1_check(&v->motor_peak_torque, "motor.torque_peak_Nm", err))
        c.status = LEV_E_INVALID;
    table_range(&c, "motor.torque_peak_Nm", v->motor_peak_torque.y,
                v->motor_peak_torque.n, 0.0, 1e6,
                "peak torque must be >= 0 (the curve is symmetric)");
    /* the curve must cover the motor's speed range and stay within its
     * peak power (0.5 % for rounding of given curves) */
    if (!c.status && v->motor_peak_torque.n >= 2 &&
        v->motor_peak_torque.x[v->motor_peak_torque.n - 1] <
            v->motor_max_speed_radps * (1.0 - 1e-9))
        bad(&c, "motor.torque_speed_radps",
            "the peak-torque curve ends at %g rad/s, below the motor's "
            "max_speed: give it up to the maximum speed",
            v->motor_peak_torque.x[v->motor_peak_torque.n - 1]);
    for (int i = 0; i < v->motor_peak_torque.n && !c.status; i++) {
        double pw = v->motor_peak_torque.x[i] * v->motor_peak_torque.y[i];
        if (pw > v->motor_peak_power_W * 1.005) {
            char fmt[160];
            snprintf(fmt, sizeof fmt, "point %d gives %%g W, above the peak "
                     "power %g W", i + 1, v->motor_peak_power_W);
            bad(&c, "motor.torque_peak_Nm", fmt, pw);
        }
    }
    if (!c.status && lev_table2_check(&v->motor_eff, "motor.eff", err))
        c.status = LEV_E_INVALID;
    table_range(&c, "motor.eff", v->motor_eff.z,
                v->motor_eff.nx * v->motor_eff.ny, 0.01, 1.0,
                "an efficiency must be from 0.01 to 1");
    if (v->derate != LEV_DERATE_TIMER && v->derate != LEV_DERATE_NONE)
        bad(&c, "motor.derate", "unknown derate kind %g", v->derate);
    if (v->motor_loss_model != LEV_LOSS_QUADRICYCLE &&
        v->motor_loss_model != LEV_LOSS_PMSM)
        bad(&c, "motor.loss_model", "unknown loss model %g", v->motor_loss_model);
    /* each loss a fraction of the peak power: 0 to 0.2 (a machine that
     * loses a fifth of its rating in any one term is not a traction motor) */
    {
        const char *nm[5] = {"motor.loss_copper", "motor.loss_torque",
                             "motor.loss_iron", "motor.loss_windage",
                             "motor.loss_const"};
        double val[5] = {v->motor_loss_copper, v->motor_loss_torque,
                         v->motor_loss_iron, v->motor_loss_windage,
                         v->motor_loss_const};
        double sum = 0.0;
        for (int k = 0; k < 5; k++) {
            if (!(isfinite(val[k]) && val[k] >= 0.0 && val[k] <= 0.2))
                bad(&c, nm[k], "must be from 0 to 0.2 of the peak power, is %g",
                    val[k]);
            sum += val[k];
        }
        if (v->motor_loss_model == LEV_LOSS_PMSM && !(sum > 1e-6))
            bad(&c, "motor.loss_model",
                "\"pmsm\" needs its loss coefficients (loss_copper, loss_torque, "
                "loss_iron, loss_windage, loss_const): all %g would be a "
                "lossless motor", sum);
    }

    if (v->brake_strategy != LEV_BRAKE_AXLE_SHARE &&
        v->brake_strategy != LEV_BRAKE_REGEN_FIRST)
        bad(&c, "brake.strategy", "unknown strategy %g", v->brake_strategy);
    fraction(&c, "brake.regen_share", v->regen_share);
    if (!(isfinite(v->regen_max_decel_mps2) && v->regen_max_decel_mps2 >= 0.0 &&
          v->regen_max_decel_mps2 <= 15.0))
        bad(&c, "brake.regen_max_decel_mps2",
            "must be from 0 (no cap) to 15 m/s2, is %g", v->regen_max_decel_mps2);
    if (!(isfinite(v->regen_fade_start_mps) && v->regen_fade_start_mps >= 0.0 &&
          v->regen_fade_start_mps <= 50.0 / 3.6))
        bad(&c, "brake.regen_fade_start_kmh", "must be from 0 to 50 km/h, is %g",
            v->regen_fade_start_mps * 3.6);
    if (!(isfinite(v->regen_fade_end_mps) && v->regen_fade_end_mps >= 0.0 &&
          v->regen_fade_end_mps <= 60.0 / 3.6))
        bad(&c, "brake.regen_fade_end_kmh", "must be from 0 to 60 km/h, is %g",
            v->regen_fade_end_mps * 3.6);
    positive(&c, "motor.derate_after_s", v->derate_after_s);
    nonneg(&c, "motor.derate_recovery", v->derate_recovery);

    fraction(&c, "inverter.eff", v->inverter_eff);
    if (!c.status && v->inverter_eff < 0.01)
        bad(&c, "inverter.eff", "must be from 0.01 to 1, is %g", v->inverter_eff);
    if (!c.status && v->final_drive_eff < 0.01)
        bad(&c, "driveline.final_drive_eff", "must be from 0.01 to 1, is %g",
            v->final_drive_eff);
    nonneg(&c, "aux.power_W", v->aux_power_W);
    if (v->aux_dc_side != 0 && v->aux_dc_side != 1)
        bad(&c, "aux.dc_side", "must be 0 or 1, is %g", v->aux_dc_side);
    if (!(isfinite(v->aux_driving_W) && v->aux_driving_W >= 0.0 &&
          v->aux_driving_W < 1e6))
        bad(&c, "aux.driving_W", "must be from 0 to 1 MW, is %g", v->aux_driving_W);
    if (v->motor_power_capped != 0 && v->motor_power_capped != 1)
        bad(&c, "motor.cap_peak_power", "must be 0 or 1, is %g", v->motor_power_capped);
    if (v->aux_logged_adds != 0 && v->aux_logged_adds != 1)
        bad(&c, "aux.logged_adds", "must be 0 or 1, is %g", v->aux_logged_adds);

    physical(&c, "battery.capacity_Ah", v->capacity_Ah, 1e-3, 1e6, "Ah");
    if (!c.status && lev_table1_check(&v->battery_ocv, "battery.ocv_V", err))
        c.status = LEV_E_INVALID;
    table_range(&c, "battery.ocv_V", v->battery_ocv.y, v->battery_ocv.n, 1e-3,
                1e5, "an open-circuit voltage must be above 0");
    if (!c.status && lev_table1_check(&v->battery_r, "battery.r_ohm", err))
        c.status = LEV_E_INVALID;
    table_range(&c, "battery.r_ohm", v->battery_r.y, v->battery_r.n, 1e-9,
                1e3, "a resistance must be above 0");
    if (!(isfinite(v->soc_min) && isfinite(v->soc_max) && v->soc_min >= 0.0 &&
          v->soc_max <= 1.0 && v->soc_min < v->soc_max))
        bad(&c, "battery.soc_min",
            "need 0 <= soc_min < soc_max <= 1 (soc_min is %g)", v->soc_min);
    if (!c.status && v->charge_power_W.n > 0) {
        if (v->charge_power_W.n > 1 &&
            lev_table1_check(&v->charge_power_W, "battery.charge_power_W", err))
            c.status = LEV_E_INVALID;
        else if (v->charge_power_W.n < 0 || v->charge_power_W.n > LEV_TABLE1_MAX)
            bad(&c, "battery.charge_power_W", "has %g nodes", v->charge_power_W.n);
        table_range(&c, "battery.charge_soc", v->charge_power_W.x,
                    v->charge_power_W.n, 0.0, 1.0, "a SOC must be from 0 to 1");
        table_range(&c, "battery.charge_power_W", v->charge_power_W.y,
                    v->charge_power_W.n, 0.0, 1e7,
                    "a charge-power limit must be from 0 to 10 MW");
    }
    /* the battery must at least feed the auxiliaries at every SOC, or no
     * step could balance its power */
    for (int i = 0; i < v->battery_ocv.n && !c.status; i++) {
        double soc = v->battery_ocv.x[i];
        double ocv = v->battery_ocv.y[i];
        double r = lev_table1_eval(&v->battery_r, soc, NULL);
        double p_max = ocv * ocv / (4.0 * r);
        double aux = v->aux_power_W + v->aux_driving_W;
        double p_aux = v->aux_dc_side ? aux : aux / v->inverter_eff;
        if (p_aux >= p_max) {
            char fmt[200];
            snprintf(fmt, sizeof fmt, "%%g W %s is more than the battery "
                     "can give at SOC %g (OCV^2/4R = %g W)",
                     v->aux_dc_side ? "on the DC bus" : "through the inverter",
                     soc, p_max);
            bad(&c, v->aux_driving_W > 0.0 ? "aux.driving_W" : "aux.power_W", fmt,
                p_aux);
        }
    }

    /* temperature */
    if (v->thermal != 0 && v->thermal != 1)
        bad(&c, "thermal.enabled", "must be 0 or 1, is %g", v->thermal);
    temperature(&c, "thermal.ambient_C", v->ambient_C);
    temp_axis_table(&c, "thermal.ocv_shift_V", &v->ocv_shift_T, -1e3, 1e3,
                    "an OCV shift must be within +-1000 V", err);
    temp_axis_table(&c, "thermal.r_factor", &v->r_factor_T, 1e-3, 1e3,
                    "a resistance factor must be from 0.001 to 1000", err);
    temp_axis_table(&c, "thermal.capacity_factor", &v->capacity_factor_T, 1e-3,
                    2.0, "a capacity factor must be from 0.001 to 2", err);
    temp_map(&c, "thermal.ocv_V", &v->battery_ocv_T, 1e-3, 1e5,
             "an open-circuit voltage must be above 0", err);
    temp_map(&c, "thermal.r_ohm", &v->battery_r_T, 1e-9, 1e3,
             "a resistance must be above 0", err);
    if (!(isfinite(v->peukert_exponent) && v->peukert_exponent >= 1.0 &&
          v->peukert_exponent <= 2.0))
        bad(&c, "thermal.peukert_exponent", "must be from 1 (none) to 2, is %g",
            v->peukert_exponent);
    physical(&c, "thermal.peukert_ref_A", v->peukert_ref_A, 1e-3, 1e6, "A");
    /* a pack has mass and heat capacity: a tiny m c would make its
     * temperature run away in one step */
    if (!(isfinite(v->battery_mass_kg) && v->battery_mass_kg >= 0.1 &&
          v->battery_mass_kg <= 1e5))
        bad(&c, "thermal.battery_mass_kg", "must be from 0.1 to 100000 kg, is %g",
            v->battery_mass_kg);
    if (!(isfinite(v->battery_cp_JpkgK) && v->battery_cp_JpkgK >= 100.0 &&
          v->battery_cp_JpkgK <= 1e4))
        bad(&c, "thermal.battery_cp_J_per_kgK",
            "must be from 100 to 10000 J/(kg K) (packs: 700-1100), is %g",
            v->battery_cp_JpkgK);
    nonneg(&c, "thermal.battery_ua_W_per_K", v->battery_ua_WpK);
    nonneg(&c, "thermal.battery_ua_cabin_W_per_K", v->battery_ua_cabin_WpK);
    temperature(&c, "thermal.comfort_C", v->comfort_C);
    if (!(isfinite(v->climate_deadband_K) && v->climate_deadband_K >= 0.0 &&
          v->climate_deadband_K <= 40.0))
        bad(&c, "thermal.deadband_K", "must be from 0 to 40 K, is %g",
            v->climate_deadband_K);
    nonneg(&c, "thermal.heating_W_per_K", v->heating_WpK);
    nonneg(&c, "thermal.heating_max_W", v->heating_max_W);
    nonneg(&c, "thermal.cooling_W_per_K", v->cooling_WpK);
    nonneg(&c, "thermal.cooling_max_W", v->cooling_max_W);
    temp_axis_table(&c, "thermal.charge_factor", &v->charge_factor_T, 0.0, 2.0,
                    "a charge-power factor must be from 0 to 2", err);
    if (v->air_density_from_ambient != 0 && v->air_density_from_ambient != 1)
        bad(&c, "environment.air_density_from_ambient", "must be 0 or 1, is %g",
            v->air_density_from_ambient);
    if (!(isfinite(v->air_pressure_Pa) && v->air_pressure_Pa >= 3e4 &&
          v->air_pressure_Pa <= 1.2e5))
        bad(&c, "environment.air_pressure_Pa",
            "must be from 30000 to 120000 Pa (sea level 101325), is %g",
            v->air_pressure_Pa);
    /* and every number within its key's range in the file */
    if (!c.status)
        c.status = lev_vehicle_check_keys(v, file, err);

    if (c.status && err && file && *file && !err->file[0]) {
        /* table checks do not know the file; add it */
        lev_error copy = *err;
        lev_fail(err, c.status, file, 0, copy.field, "%s",
                 copy.message + (copy.field[0] ? strlen(copy.field) + 2 : 0));
    }
    return c.status;
}

/* ---- road load in coast-down form ------------------------------------- */

void lev_road_load_to_abc(const lev_vehicle *v, double *A_N, double *B_Nspm,
                          double *C_Ns2pm2)
{
    *A_N = v->mass_kg * v->gravity_mps2 * v->rolling_coef;
    *B_Nspm = 0.0;
    *C_Ns2pm2 = 0.5 * v->air_density_kgpm3 * v->frontal_area_m2 * v->drag_coef;
}

int lev_road_load_from_abc(const lev_vehicle *v, double A_N, double B_Nspm,
                           double C_Ns2pm2, double v_max_mps, double *kr,
                           double *cx, lev_error *err)
{
    if (!(isfinite(A_N) && isfinite(B_Nspm) && isfinite(C_Ns2pm2) &&
          v_max_mps > 0.0 && isfinite(v_max_mps)))
        return lev_fail(err, LEV_E_INVALID, "", 0, "road load",
                        "A, B, C must be finite and the speed range above 0");
    if (!(v->frontal_area_m2 > 0.0 && v->mass_kg > 0.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, "vehicle.frontal_area_m2",
                        "the conversion needs a mass and a frontal area");
    /* least squares of a + c u^2 against A + B u + C u^2 on u in [0, V]:
     * the normal equations of the moments  int u^k du = V^(k+1)/(k+1) */
    double V = v_max_mps;
    double m0 = V, m1 = V * V / 2, m2 = V * V * V / 3, m3 = m2 * V * 3 / 4,
           m4 = m3 * V * 4 / 5;
    /* target f(u) = A + B u + C u^2;  basis 1, u^2 */
    double r0 = A_N * m0 + B_Nspm * m1 + C_Ns2pm2 * m2;
    double r2 = A_N * m2 + B_Nspm * m3 + C_Ns2pm2 * m4;
    double det = m0 * m4 - m2 * m2;
    double a = (r0 * m4 - r2 * m2) / det, c = (m0 * r2 - m2 * r0) / det;
    *kr = a / (v->mass_kg * v->gravity_mps2);
    *cx = c / (0.5 * v->air_density_kgpm3 * v->frontal_area_m2);
    if (*kr < 0.0 || *cx < 0.0)
        return lev_fail(err, LEV_E_RANGE, "", 0, "road load",
                        "A = %g N, B = %g N s/m, C = %g N s2/m2 fit K_r = %g "
                        "and C_x = %g: a negative coefficient is not physical",
                        A_N, B_Nspm, C_Ns2pm2, *kr, *cx);
    return LEV_OK;
}
