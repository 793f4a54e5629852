/*
 * levsim test procedures: the energy figures of one cycle (thesis table
 * 5.2) and the range test of thesis section 5.2 (drive the cycle again and
 * again from full charge until the vehicle can no longer follow it or the
 * battery is empty, then recharge from the mains).
 *
 * Same conventions as levsim.h: SI units, status codes, the caller owns
 * memory, nothing printed.  Definitions are in docs/procedure.md.
 */
#ifndef LEVSIM_PROCEDURE_H
#define LEVSIM_PROCEDURE_H

#include "levsim/levsim.h"

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__)
#pragma GCC visibility push(default)
#endif

/* ---- energy figures of one cycle (table 5.2) ------------------------- */

typedef struct lev_energy_figures {
    double distance_m;           /* driven from soc_a: less than the cycle's
                                    where the vehicle cannot follow it     */
    double energy_no_regen_J;    /* sum of positive wheel power * dt        */
    double energy_full_regen_J;  /* sum of all wheel power * dt             */
    double peak_power_W;         /* peak mechanical power of the motor      */
    double soc_start[2];         /* the two initial SOCs (1 and 0.1)       */
    double charge_Ah[2];         /* net charge drawn over one cycle         */
    double delta_soc[2];
    double battery_Wh_per_km[2];
    double distance_run_m[2];    /* driven in each run: less than the cycle
                                    when the battery ran out (depleted)    */
    int depleted[2];
    double range_km[2];          /* distance * (soc_max - soc_min) / dSOC:
                                    the whole window at that consumption   */
    double range_mean_km;
    double cycle_distance_m;     /* the cycle's own trace, as lev_run
                                    integrates it                          */
} lev_energy_figures;

/* Runs the cycle once from SOC soc_a and once from soc_b (thesis: 1 and
 * 0.1) and fills the figures.  A run that reaches the SOC floor before the
 * cycle ends gives its figures over the distance it drove (depleted[k]). */
int lev_energy_figures_compute(const lev_model *m, const lev_cycle *c,
                               double soc_a, double soc_b,
                               lev_energy_figures *out, lev_error *err);

/* ---- range test (section 5.2) ----------------------------------------- */

typedef enum lev_range_stop {
    LEV_STOP_NONE = 0,
    LEV_STOP_TRACE = 1,      /* left the tolerance band (motor, derate)   */
    LEV_STOP_POWER = 2,      /* left it because the battery power fell    */
    LEV_STOP_FLOOR = 3,      /* the SOC reached the battery's floor        */
    LEV_STOP_MAX_CYCLES = 4, /* the repetition limit was reached          */
    LEV_STOP_NO_MOTION = 5   /* the first repetition covered under 1 % of
                                the cycle's distance: it cannot be driven */
} lev_range_stop;

/* "trace", "battery_power", "soc_floor", "max_cycles", "cannot_start" or
 * "none". */
const char *lev_range_stop_name(int stop);

typedef struct lev_range_options {
    double soc0;               /* start of the test (default 1)            */
    double band_speed_mps;     /* tolerance band half-width (2 km/h)       */
    double band_time_s;        /* and in time (1 s)                        */
    double excursion_max_s;    /* longest excursion tolerated (0: none)    */
    int strict;                /* 1: excursions the vehicle also makes on
                                  a full battery stop the test too         */
    int max_cycles;            /* safety limit (default 10000)             */
    double charger_eff;        /* mains to battery terminals (0.90)        */
    double charge_current_A;   /* recharge current; 0: C/10 (default)      */
} lev_range_options;

void lev_range_options_default(lev_range_options *o);

/* One repetition of the cycle. */
typedef struct lev_range_cycle {
    int index;                 /* 1-based                                   */
    int complete;              /* 0 for the one the test stopped in         */
    double soc_start, soc_end;
    double distance_m;
    double charge_Ah;          /* net, > 0 discharge                        */
    double battery_Wh;         /* net at the terminals                      */
    double internal_Wh;        /* net OCV * I (terminals + I^2 R)           */
    double Wh_per_km;          /* terminals                                 */
    double internal_Wh_per_km;
    double Ah_per_km;
    double outside_band_s;     /* all excursions, counted or not            */
} lev_range_cycle;

typedef struct lev_range_result {
    int stop_reason;           /* lev_range_stop                            */
    double stop_time_s;        /* test time of the stop                     */
    int cycles_complete;
    double cycles;             /* complete + the fraction of the last one   */
    double range_km;
    double duration_s;
    double soc_end;
    double charge_Ah;
    double battery_Wh;         /* net energy out of the terminals           */
    double battery_Wh_per_km;
    double outside_first_cycle_s; /* excursions on a full battery           */
    /* recharge from soc_end back to soc0 */
    double recharge_current_A;
    double recharge_time_h;
    double recharge_battery_Wh;   /* into the terminals                     */
    double recharge_loss_Wh;      /* of which I^2 R in the battery          */
    double charger_loss_Wh;
    double mains_Wh;
    double mains_Wh_per_km;
    size_t steps;              /* simulated                                 */
    size_t rows;               /* repetitions written to rows              */
    double battery_temp_end_C; /* the pack at the stop; NAN without the
                                  thermal model                             */
    double climate_Wh;         /* heating and cooling over the test         */
    size_t steps_temp_outside; /* the pack beyond a temperature table       */
} lev_range_result;

/* Called for every simulated step (test time in step->time_s) with the
 * 0-based repetition index; may be NULL. */
typedef void (*lev_step_callback)(void *user, int cycle_index,
                                  const lev_step *step);

/* Runs the range test.  rows (may be NULL) receives up to rows_cap
 * repetitions.  Allocates one byte per cycle sample for the full-battery
 * reference (freed before return).  Returns LEV_OK whatever the stop
 * reason; errors are bad options or inputs. */
int lev_range_test(const lev_model *m, const lev_cycle *c,
                   const lev_range_options *o, lev_range_cycle *rows,
                   size_t rows_cap, lev_step_callback cb, void *user,
                   lev_range_result *res, lev_error *err);

/* The range test's results as named numbers: the keys of `levsim range
 * --json` after vehicle, cycle and stop_reason (lev_range_stop_name), in
 * its order and units, from the test, the energy figures (SOC 1 and 0.1)
 * and the options; and a repetition's row as `--table` writes it.  Errors:
 * NULL (LEV_E_INVALID), n below the count (LEV_E_RANGE). */
int lev_range_key_count(void);
const char *lev_range_key(int index);
int lev_range_values(const lev_range_result *r, const lev_energy_figures *g,
                     const lev_range_options *o, double *values, int n);
int lev_range_row_key_count(void);
const char *lev_range_row_key(int index);
int lev_range_row_values(const lev_range_cycle *w, double *values, int n);

/* levsim range in one call (for bindings): the test of v on c with the
 * options given as numbers (NAN, and max_cycles <= 0: the default; band in
 * km/h) and the energy figures at SOC 1 and 0.1;
 * values[0 .. lev_range_key_count()) as lev_range_values, rows[k *
 * lev_range_row_key_count() + j] for the first *nrows repetitions (at most
 * rows_cap), the stop reason (lev_range_stop). */
int lev_range_run(const lev_vehicle *v, const lev_cycle *c, double soc0,
                  double band_kmh, double band_s, double excursion_max_s,
                  int strict, int max_cycles, double charger_eff,
                  double charge_current_A, double *values, double *rows,
                  size_t rows_cap, size_t *nrows, int *stop_reason,
                  lev_error *err);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#ifdef __cplusplus
}
#endif

#endif
