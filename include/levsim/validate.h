/*
 * levsim validation and calibration: a simulation compared with a logged
 * trip, and vehicle parameters swept and fitted across many trips (the
 * thesis's chapter 4.2-4.3).  docs/validation.md explains every figure.
 *
 *   lev_trip_load / lev_trip_from_log   a log -> a prepared trip: the
 *                      filtered speed profile (and its grade from the
 *                      altitude) as a cycle, with the measured SOC, battery
 *                      current and voltage on the same samples
 *   lev_validate       simulate a trip from its initial SOC and compare:
 *                      SOC over time, its linear regression, final SOC and
 *                      delta-SOC error, RMS; battery energy and current
 *   lev_param_*        "section.key" parameters with value lists (a grid)
 *                      or bounds (a fit), applied over a base vehicle
 *   lev_fit_nelder_mead  bounded Nelder-Mead on any objective
 *   lev_calib_objective  the objective over many trips, single thread
 *   lev_split_trips    a reproducible train/test split by trip
 *
 * Conventions are those of levsim.h: SI units inside (errors are reported
 * in the units of their metric, named below), status codes with a
 * lev_error naming file, line and field, no global state, no printing, no
 * threads.  Every function is re-entrant: callers that run trips in
 * parallel give each thread its own lev_model and step buffer and share the
 * trips read-only.
 */
#ifndef LEVSIM_VALIDATE_H
#define LEVSIM_VALIDATE_H

#include "levsim/levsim.h"
#include "levsim/log.h"

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__)
#pragma GCC visibility push(default)
#endif

/* ------------------------------------------------------------------ */
/* A prepared trip                                                      */
/* ------------------------------------------------------------------ */

#define LEV_TRIP_FILTERS_MAX 8

typedef struct lev_trip_options {
    double dt_s;                 /* simulation step, default 1 s          */
    int nfilter;                 /* filters applied to the speed, in order */
    lev_filter_spec filter[LEV_TRIP_FILTERS_MAX]; /* default: the thesis's
                                    Savitzky-Golay sg:7:3                  */
    int grade;                   /* 1 (default): road grade from the
                                    altitude when the log has one          */
    double grade_window_m;       /* lev_log_grade's window, default 100 m  */
    lev_clean_options clean;     /* lev_log_clean's (defaults; gaps are
                                    bridged: a trip is one piece)          */
} lev_trip_options;

void lev_trip_options_default(lev_trip_options *o);

/* One trip ready to simulate: cycle.n samples at t_i = i * dt from the
 * log's first row.  soc, current_A and voltage_V hold the measured values
 * at the same samples (linear between the log's rows), or are NULL when
 * the log does not carry them. */
typedef struct lev_trip {
    char name[LEV_LOG_NAME_MAX];  /* file stem                             */
    char file[256];               /* source, for messages                  */
    lev_cycle cycle;              /* filtered speed, grade or NULL          */
    double *soc;                  /* fraction                               */
    double *current_A;            /* discharge > 0                          */
    double *voltage_V;
    int *line;                    /* file line of the row at or before each
                                     sample                                */
    size_t rows;                  /* rows of the cleaned log               */
    size_t gaps;                  /* gaps bridged                          */
    double gap_total_s;
    int dropped_line[LEV_LOG_QTY_COUNT]; /* a quantity its log dropped for
                                     a long run of empty fields: the run's
                                     first line (0: not dropped)           */
    double mass_kg;               /* the vehicle's mass on this trip (the
                                     median of a mapped mass column); 0:
                                     the vehicle's own                     */
    double *speed_limit_mps;      /* the posted limit at each sample (0:
                                     none known), or NULL                  */
} lev_trip;

/* Resamples a cleaned log (lev_log_clean, one segment) to o->dt_s, filters
 * its speed, takes the grade from its altitude (when o->grade and the log
 * has one) and keeps its SOC, current and voltage.  A log split into parts
 * is refused (validate each part as its own log).  o NULL: the defaults. */
int lev_trip_from_log(const lev_log *clean, const lev_trip_options *o,
                      lev_trip *out, lev_error *err);

/* Reads (lev_log_load with `mapping`, NULL: the standard names), cleans
 * (o->clean) and prepares a log. */
int lev_trip_load(const char *path, const lev_log_mapping *mapping,
                  const lev_trip_options *o, lev_trip *out, lev_error *err);

/* Releases the arrays and zeroes the struct; safe on a zeroed struct. */
void lev_trip_free(lev_trip *t);

/* The speed profile of a logged trip as a cycle (lev_trip_load with the
 * default trip options: filtered speed, grade from the altitude, a mapped
 * ambient and aux): the log at log_path read with the mapping file at
 * mapping_path (NULL: the columns' own names).  The caller frees with
 * lev_cycle_free. */
int lev_trip_cycle_load(const char *log_path, const char *mapping_path,
                        lev_cycle *out, lev_error *err);

/* ------------------------------------------------------------------ */
/* Validation of one trip                                               */
/* ------------------------------------------------------------------ */

/* Where the initial SOC of the simulation comes from. */
typedef enum lev_soc0_source {
    LEV_SOC0_AUTO = 0,  /* the log's SOC; without one, from the voltage;
                           without either, soc0                           */
    LEV_SOC0_LOG,       /* the first measured SOC (an error without one)   */
    LEV_SOC0_VOLTAGE,   /* the SOC at which the vehicle's OCV(SOC) minus
                           I R(SOC) gives the first measured voltage       */
    LEV_SOC0_GIVEN      /* soc0                                           */
} lev_soc0_source;

typedef struct lev_validate_options {
    int soc0_source;        /* lev_soc0_source, default AUTO               */
    double soc0;            /* for GIVEN (and AUTO without SOC or voltage),
                               default 1                                   */
    lev_run_options run;    /* band and depletion; run.soc0 is replaced;
                               run.stop_on_depletion defaults to 0 here:
                               the simulated SOC goes on below the floor
                               to the end of the trip (the summary's
                               depleted and depleted_time_s say when)     */
} lev_validate_options;

void lev_validate_options_default(lev_validate_options *o);

/* Driving states of lev_validation's energy breakdown. */
enum {
    LEV_STATE_STANDSTILL = 0,
    LEV_STATE_ACCELERATING = 1,
    LEV_STATE_CRUISING = 2,
    LEV_STATE_BRAKING = 3,
    LEV_STATE_COUNT = 4
};

/* The driving state of a logged sample at speed v after speed v_prev, dt
 * later (LEV_STATE_*). */
int lev_driving_state(double v_prev_mps, double v_mps, double dt_s);

/* What lev_validate found.  SOC as a fraction, energies in J, currents in
 * A; errors are simulated minus measured.  Figures that need what the log
 * does not carry are NAN (has_soc, has_power say which). */
typedef struct lev_validation {
    size_t n;                   /* samples                                 */
    double duration_s, distance_m;  /* of the trip's cycle                 */
    int has_soc;                /* the log has SOC                         */
    int has_power;              /* the log has current and voltage         */
    int soc0_source;            /* lev_soc0_source used (never AUTO)       */
    double soc0;                /* initial SOC of the simulation           */
    /* SOC */
    double soc_meas_first, soc_meas_last;
    double soc_sim_last;
    double soc_final_error;     /* soc_sim_last - soc_meas_last            */
    double dsoc_meas, dsoc_sim; /* first - last (> 0: discharged)          */
    double dsoc_error_pct;      /* (dsoc_sim - dsoc_meas) / dsoc_meas * 100,
                                   NAN when dsoc_meas is 0                 */
    double soc_rms_error;       /* RMS over the samples of sim - measured  */
    double soc_max_error;       /* largest |sim - measured|                */
    double soc_reg_intercept;   /* measured SOC ~ a + b t (least squares)  */
    double soc_reg_slope_per_s;
    double soc_reg_r2;
    double soc_reg_last;        /* a + b t_end                             */
    double dsoc_reg;            /* -b t_end: the regression's delta SOC    */
    double soc_reg_rms_error;   /* RMS of sim - regression                 */
    /* battery energy and current: sum over the steps i >= 1 of V_i I_i dt
     * for the log, the terminal energy of lev_run for the simulation */
    double e_meas_J, e_sim_J;   /* net, > 0 discharged                     */
    double e_meas_pos_J, e_meas_neg_J; /* out of and into the battery      */
    double energy_error_pct;    /* (e_sim - e_meas) / e_meas * 100         */
    double wh_per_km_meas, wh_per_km_sim;  /* over the trip's distance     */
    double charge_meas_Ah, charge_sim_Ah;
    double current_rms_error_A; /* RMS over the steps of sim - measured    */
    double current_mean_error_A;
    double current_meas_rms_A;  /* RMS of the measured current (a scale)   */
    /* battery energy by driving state of the logged speed (sample i and the
     * one before: standstill below 0.1 m/s at both, accelerating above +0.1
     * m/s2, braking below -0.1 m/s2, cruising otherwise), measured and
     * simulated, J, > 0 discharged; the samples in each (has_power) */
    double e_state_meas_J[LEV_STATE_COUNT], e_state_sim_J[LEV_STATE_COUNT];
    size_t n_state[LEV_STATE_COUNT];
    lev_summary run;            /* the simulation's summary                */
} lev_validation;

/* Simulates trip t with model m from its initial SOC and compares; a trip
 * with its own mass (t->mass_kg > 0, a mapped mass column) runs m's vehicle
 * at that mass (a model is built for the call).  steps
 * is NULL (a buffer is allocated for the call) or holds t->cycle.n entries
 * and receives every step (steps[i].soc against t->soc[i]).  Errors: a
 * trip without samples, no SOC for LEV_SOC0_LOG, no voltage for
 * LEV_SOC0_VOLTAGE, an initial SOC at or below the vehicle's floor, what
 * lev_run refuses; LEV_E_DEPLETED when the simulated battery reaches its
 * floor and o->run.stop_on_depletion is 1 (the figures then cover the run
 * up to there; by default the run goes on and v->run.depleted is set). */
int lev_validate(const lev_model *m, const lev_trip *t,
                 const lev_validate_options *o, lev_step *steps,
                 lev_validation *out, lev_error *err);

/* ------------------------------------------------------------------ */
/* Error metrics                                                        */
/* ------------------------------------------------------------------ */

typedef enum lev_metric {
    LEV_METRIC_SOC_FINAL = 0, /* "soc-final": final SOC error, % points    */
    LEV_METRIC_DSOC,          /* "dsoc": delta-SOC error, % of measured    */
    LEV_METRIC_SOC_RMS,       /* "soc-rms": RMS SOC error, % points        */
    LEV_METRIC_ENERGY,        /* "energy": battery energy error, % of the
                                 measured (needs current and voltage)      */
    LEV_METRIC_CURRENT_RMS,   /* "current-rms": RMS current error, A       */
    LEV_METRIC_COUNT
} lev_metric;

/* "soc-final", ... and the unit of its values ("% points", "%", "A"). */
const char *lev_metric_name(int metric);
const char *lev_metric_unit(int metric);

/* Parses a metric name; LEV_E_UNKNOWN (listing the names) otherwise. */
int lev_metric_parse(const char *name, int *metric, lev_error *err);

/* The metric's value for one validated trip, signed where it has a sign
 * (soc-final, dsoc, energy).  LEV_E_INVALID, naming the trip's file, when
 * the trip does not carry what the metric needs (SOC; current and
 * voltage) or the figure is not defined (a measured delta SOC of 0). */
int lev_metric_value(const lev_validation *v, int metric, const lev_trip *t,
                     double *value, lev_error *err);

/* How per-trip errors become one objective. */
typedef enum lev_aggregate {
    LEV_AGG_RMS = 0,     /* "rms": root mean square (default)            */
    LEV_AGG_MEAN_ABS,    /* "mean": mean of the absolute values           */
    LEV_AGG_MAX_ABS      /* "max": the largest absolute value             */
} lev_aggregate;

const char *lev_aggregate_name(int agg);
int lev_aggregate_parse(const char *name, int *agg, lev_error *err);

/* The aggregate of the finite values among x[0..n-1]; NAN when none. */
double lev_aggregate_values(const double *x, size_t n, int agg);

/* Mean, median and worst of per-trip errors (the finite ones). */
typedef struct lev_error_stats {
    size_t n;            /* finite values                                 */
    double mean;         /* signed                                        */
    double mean_abs;
    double median;       /* signed                                        */
    double rms;
    double worst;        /* the value of largest magnitude (signed)       */
    size_t worst_index;  /* its index in x                                */
} lev_error_stats;

/* Fills *s; `work` is NULL (allocated for the call) or holds n doubles. */
int lev_error_stats_compute(const double *x, size_t n, double *work,
                            lev_error_stats *s, lev_error *err);

/* ------------------------------------------------------------------ */
/* Parameters: grids and bounds                                         */
/* ------------------------------------------------------------------ */

#define LEV_PARAMS_MAX 8
#define LEV_PARAM_VALUES_MAX 64
#define LEV_PARAM_KEY_MAX 96
#define LEV_GRID_MAX 1000000  /* combinations in one grid                */

/* How a parameter's value acts on the vehicle. */
typedef enum lev_param_op {
    LEV_PARAM_SET = 0,   /* "section.key": lev_vehicle_set(key=value)      */
    LEV_PARAM_SCALE,     /* "section.key.scale": every value of the number
                            or table multiplied by the value              */
    LEV_PARAM_LOSS_SCALE /* "section.key.loss_scale" for an efficiency:
                            eta -> 1 - value (1 - eta) at every point      */
} lev_param_op;

typedef struct lev_param {
    char key[LEV_PARAM_KEY_MAX]; /* as given, e.g. "aux.power_W"           */
    int op;                      /* lev_param_op                           */
    int target;                  /* internal: the table of SCALE/LOSS_SCALE */
    size_t nvalues;              /* grid values                            */
    double values[LEV_PARAM_VALUES_MAX];
    double lo, hi;               /* fit bounds (lo < hi)                   */
    double start;                /* fit start                              */
} lev_param;

typedef struct lev_param_set {
    int n;
    lev_param p[LEV_PARAMS_MAX];
} lev_param_set;

/* Keys that take .scale: battery.r_ohm, battery.ocv_V, motor.eff,
 * motor.torque_peak_Nm, gearbox.eff, inverter.eff,
 * driveline.final_drive_eff; .loss_scale: motor.eff, gearbox.eff,
 * inverter.eff, driveline.final_drive_eff. */

/* Adds a grid parameter "KEY=V1,V2,..." or "KEY=LO:HI:N" (N values evenly
 * spaced from LO to HI).  Every value is tried on `base` (each must give a
 * vehicle lev_vehicle_check accepts) so that an unknown key or a value
 * out of range is refused here.  `source` names the option in messages
 * ("--param").  Errors: no '=', an unknown key (LEV_E_UNKNOWN, with the
 * nearest key), no values or an empty range (LO > HI, N < 1), a value that
 * is not a number, more than LEV_PARAM_VALUES_MAX values, a key given
 * twice, more than LEV_PARAMS_MAX parameters, a grid above LEV_GRID_MAX. */
int lev_param_add_grid(lev_param_set *s, const char *spec,
                       const lev_vehicle *base, const char *source,
                       lev_error *err);

/* Adds a fit parameter "KEY=LO:HI" or "KEY=LO:HI@START".  Without START
 * the fit starts from the base vehicle's value when the key is a number
 * lev_vehicle_format writes and it lies inside the bounds (1 for .scale
 * and .loss_scale when inside), else from the middle.  Both bounds must
 * give a vehicle lev_vehicle_check accepts.  Errors as lev_param_add_grid,
 * and LO >= HI (an empty range), START outside the bounds. */
int lev_param_add_bounds(lev_param_set *s, const char *spec,
                         const lev_vehicle *base, const char *source,
                         lev_error *err);

/* Number of combinations of the grid: the product of the value counts
 * (0 for an empty set). */
size_t lev_grid_size(const lev_param_set *s);

/* The values of combination `index` (0 .. lev_grid_size - 1) into x; the
 * first parameter varies slowest. */
void lev_grid_point(const lev_param_set *s, size_t index, double *x);

/* out = base with parameter k set to x[k], in order, then checked
 * (lev_vehicle_check).  On error *out is unspecified. */
int lev_param_apply(const lev_vehicle *base, const lev_param_set *s,
                    const double *x, lev_vehicle *out, lev_error *err);

/* ------------------------------------------------------------------ */
/* Objective over trips, bounded Nelder-Mead, train/test split          */
/* ------------------------------------------------------------------ */

typedef struct lev_calib_options {
    int metric;                     /* lev_metric, default soc-final       */
    int aggregate;                  /* lev_aggregate, default rms          */
    lev_validate_options validate;
} lev_calib_options;

void lev_calib_options_default(lev_calib_options *o);

/* A validated trip as named numbers: the columns of `levsim validate
 * --out` after trip, file, status and message, in its order and units
 * (soc0_source as its lev_soc0_source code; lev_soc0_source_name gives its
 * word), NAN where the CSV leaves the field empty; battery_temp_end_C only
 * with thermal.  Errors: NULL (LEV_E_INVALID), n below the count
 * (LEV_E_RANGE). */
int lev_validation_key_count(void);
const char *lev_validation_key(int index);
int lev_validation_values(const lev_validation *v, int thermal,
                          double *values, int n);
const char *lev_soc0_source_name(int source);

/* The metric of one trip under a prepared model (lev_validate, then
 * lev_metric_value).  v (may be NULL) receives the validation. */
int lev_trip_error(const lev_model *m, const lev_trip *t,
                   const lev_calib_options *o, lev_step *steps,
                   double *value, lev_validation *v, lev_error *err);

/* An objective: f(x) for the parameters x.  Returns LEV_OK with *f set
 * (INFINITY or NAN for a point that cannot be evaluated, e.g. a vehicle
 * the checks refuse: the fit moves away from it), or a status that stops
 * the fit (err says why). */
typedef int (*lev_objective_fn)(void *ctx, const double *x, double *f,
                                lev_error *err);

/* The single-thread objective over trips: ctx is a lev_calib_problem. */
typedef struct lev_calib_problem {
    const lev_vehicle *base;
    const lev_param_set *params;
    const lev_trip *trips;
    size_t ntrips;
    lev_calib_options options;
    lev_model *model;      /* workspace (caller-owned)                    */
    lev_step *steps;       /* workspace of the longest trip's samples, or
                              NULL (allocated per run)                    */
    double *per_trip;      /* ntrips values out (may be NULL)             */
    size_t evaluations;    /* counted                                     */
    size_t steps_run;      /* simulated steps, counted                    */
} lev_calib_problem;

/* f = aggregate of the per-trip metric over all trips for the vehicle
 * base + x.  A vehicle the checks refuse gives f = INFINITY, and so does
 * a trip whose simulated battery reaches its floor when
 * options.validate.run.stop_on_depletion is set (by default the run goes
 * on and the error counts); any other failure of a trip (no SOC for an
 * SOC metric, ...) stops with its error. */
int lev_calib_objective(void *problem, const double *x, double *f,
                        lev_error *err);

typedef struct lev_nm_options {
    int max_evals;      /* default 200 per parameter                      */
    double xtol;        /* simplex size in units of each range, 1e-4       */
    double ftol;        /* spread of f over the simplex, default 1e-7      */
    double step;        /* initial simplex edge in units of each range, 0.1 */
    int restarts;       /* fresh simplices around the best point after
                           convergence while they improve it, default 2   */
    int starts;         /* independent starts: the parameters' start, then
                           starts - 1 points of a Halton sequence over the
                           box, each with max_evals of its own; the best
                           result wins.  Default 1                        */
} lev_nm_options;

void lev_nm_options_default(lev_nm_options *o);

typedef struct lev_fit_result {
    double x[LEV_PARAMS_MAX];     /* best point                           */
    double f;                     /* its objective                        */
    double x_start[LEV_PARAMS_MAX];
    double f_start;
    int evals, iterations, restarts;
    int converged;                /* 1: tolerances met; 0: max_evals      */
    int best_start;               /* 0: the given start; k: Halton point k */
    int at_bound[LEV_PARAMS_MAX]; /* 1 when the best x[k] is on a bound   */
} lev_fit_result;

/* Minimises fn over the box of s's bounds, from their start values, by
 * Nelder-Mead on coordinates scaled to [0, 1] with every trial point
 * clipped into the box.  Errors: an empty set, a status from fn, no point
 * with a finite objective. */
int lev_fit_nelder_mead(const lev_param_set *s, lev_objective_fn fn,
                        void *ctx, const lev_nm_options *o,
                        lev_fit_result *r, lev_error *err);

/* A reproducible split of n trips: is_test[i] = 1 for round(n *
 * test_fraction) of them (at least 1, at most n - 1), chosen by a
 * shuffle seeded with `seed`.  Errors: n < 2, a fraction outside (0, 1). */
int lev_split_trips(size_t n, double test_fraction, unsigned long long seed,
                    unsigned char *is_test, lev_error *err);

/* A split in blocks, which judges a model on trips that follow the ones it
 * was fitted to (in time, when the trips are in the order they were
 * driven), not on neighbours of its training trips: is_test[i] = 1 for the
 * last round(n * test_fraction) trips (at least 1, at most n - 1).  Errors
 * as lev_split_trips. */
int lev_split_trips_block(size_t n, double test_fraction, unsigned char *is_test,
                          lev_error *err);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#ifdef __cplusplus
}
#endif

#endif
