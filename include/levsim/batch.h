/*
 * levsim batch runs: many trips, many vehicle variants, in parallel.
 *
 *   lev_workspace      the unit of work's memory: one vehicle variant built
 *                      into a model, and a step buffer.  A workspace is
 *                      used by one thread at a time; any scheduler (the
 *                      runner below, OpenMP, a Python or cluster worker)
 *                      gives each of its workers one, and shares the trips
 *                      read-only.  Setting a variant and running a trip
 *                      allocate nothing once the buffer fits the longest
 *                      trip.
 *   lev_parallel       the library's pthread runner: jobs 0..n-1 handed out
 *                      in order to n threads (the caller's is one of them)
 *   lev_trips_load     logs -> trips, in parallel
 *   lev_trips_run      every trip under one model, in parallel
 *   lev_sweep_run      a grid of parameter combinations x trips
 *   lev_batch_fit_*    the objective of a fit over trips, in parallel
 *
 * The conventions are those of levsim.h: status codes with a lev_error, no
 * global state, no printing.  Progress is reported through a callback the
 * caller may give (it is called under the runner's lock, at most every
 * 0.1 s, and once at the end).  Results do not depend on the number of
 * threads: each cell is computed by the same code from the same inputs.
 */
#ifndef LEVSIM_BATCH_H
#define LEVSIM_BATCH_H

#include "levsim/validate.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__)
#pragma GCC visibility push(default)
#endif

#define LEV_THREADS_MAX 64

/* The online processors, 1 .. LEV_THREADS_MAX. */
int lev_threads_online(void);

/* Seconds on a monotonic clock. */
double lev_clock_s(void);

/* ---- the runner -------------------------------------------------------- */

typedef void (*lev_job_fn)(void *ctx, size_t job, int worker);

/* Told how many of the total jobs are done. */
typedef void (*lev_progress_fn)(void *ctx, size_t done, size_t total);

/* Runs job(ctx, j, worker) for j = 0 .. njobs-1 on up to nthreads threads
 * (1 .. LEV_THREADS_MAX; worker = 0 .. threads-1, the calling thread is
 * worker 0), handing out jobs in order.  progress (may be NULL) is called
 * with pctx.  Returns the threads used (fewer when the system refuses a
 * thread: the jobs still all run), 0 when job is NULL. */
int lev_parallel(size_t njobs, int nthreads, lev_job_fn job, void *ctx,
                 lev_progress_fn progress, void *pctx);

/* ---- the unit of work ---------------------------------------------------- */

typedef struct lev_workspace lev_workspace;

/* A workspace whose step buffer holds max_steps steps (it grows when a
 * longer trip comes).  *out is NULL on failure. */
int lev_workspace_new(size_t max_steps, lev_workspace **out, lev_error *err);
void lev_workspace_free(lev_workspace *w);

/* The variant base + params at x (lev_param_apply, then lev_model_init).
 * Returns the status of a refused vehicle (err says why); the workspace
 * then holds no model until the next variant. */
int lev_workspace_set_variant(lev_workspace *w, const lev_vehicle *base,
                              const lev_param_set *params, const double *x,
                              lev_error *err);

/* A copy of a prepared model. */
int lev_workspace_set_model(lev_workspace *w, const lev_model *m,
                            lev_error *err);

/* Validates trip t under the workspace's model into steps (NULL: the
 * workspace's buffer; else t->cycle.n steps) and, with o->metric >= 0,
 * takes the metric into *value (NAN otherwise or on failure).  v (may be
 * NULL) receives the validation.  Errors: no model set, those of
 * lev_validate and lev_metric_value. */
int lev_workspace_run(lev_workspace *w, const lev_trip *t,
                      const lev_calib_options *o, lev_step *steps,
                      double *value, lev_validation *v, lev_error *err);

/* Steps simulated in this workspace since it was made. */
size_t lev_workspace_steps_run(const lev_workspace *w);

/* ---- trips --------------------------------------------------------------- */

/* Loads paths[i] (lev_trip_load) for every i without skip[i] (skip may be
 * NULL), on nthreads threads; status[i] and errs[i] say how each went
 * (trips[i] is zeroed on failure; a skipped entry's status and error are
 * left as they are).  Returns how many loaded. */
size_t lev_trips_load(const char *const *paths, size_t n,
                      const unsigned char *skip, const lev_log_mapping *m,
                      const lev_trip_options *o, int nthreads,
                      lev_trip *trips, int *status, lev_error *errs,
                      lev_progress_fn progress, void *pctx);

/* One trip's outcome. */
typedef struct lev_trip_result {
    int status;         /* lev_status of the validation (and the metric);
                           -1 for a trip not run                          */
    double value;       /* the metric, NAN when none or failed            */
    lev_validation v;
    lev_error err;
} lev_trip_result;

/* Validates trips[i] for every i with use[i] (use NULL: all) under model m
 * on nthreads threads (each its own copy of m); with o->metric >= 0 also
 * takes the metric.  keep (NULL, or ntrips pointers) receives each trip's
 * steps (malloc'd; the caller frees).  Returns the steps simulated. */
size_t lev_trips_run(const lev_model *m, const lev_trip *trips, size_t ntrips,
                     const unsigned char *use, const lev_calib_options *o,
                     int nthreads, lev_trip_result *res, lev_step **keep,
                     lev_progress_fn progress, void *pctx);

/* ---- a grid -------------------------------------------------------------- */

typedef struct lev_sweep {
    /* inputs */
    const lev_vehicle *base;
    const lev_param_set *params;  /* with value lists (lev_param_add_grid) */
    const lev_trip *trips;
    size_t ntrips;
    const unsigned char *use;     /* trips to run (NULL: all)              */
    lev_calib_options opt;
    /* outputs (lev_sweep_run allocates, lev_sweep_free releases) */
    size_t ncombo;
    double *value;                /* [combo * ntrips + trip], NAN: failed  */
    int *status;                  /* same layout; -1 for trips not used    */
    int *combo_status;            /* the vehicle of the combination refused */
    lev_error combo_err;          /* the first refusal                     */
    lev_error *trip_err;          /* ntrips: each trip's first failure     */
    size_t steps_run;
    int threads_used;
    double seconds;
} lev_sweep;

/* Runs every combination on every used trip (one model built per
 * combination and thread).  Returns LEV_E_INVALID for a missing input,
 * LEV_E_NOMEM; failed cells are in status. */
int lev_sweep_run(lev_sweep *s, int nthreads, lev_progress_fn progress,
                  void *pctx, lev_error *err);
void lev_sweep_free(lev_sweep *s);

/* ---- a fit's objective --------------------------------------------------- */

/* The objective over trips evaluated in parallel (lev_fit_nelder_mead's
 * fn with this as its ctx).  Fill the inputs, lev_batch_fit_init, fit,
 * lev_batch_fit_free. */
typedef struct lev_batch_fit {
    /* inputs */
    const lev_vehicle *base;
    const lev_param_set *params;
    const lev_trip *trips;
    size_t ntrips;
    const unsigned char *use;     /* trips the objective takes (NULL: all) */
    lev_calib_options opt;
    int nthreads;
    /* told after each evaluation (may be NULL) */
    void (*on_eval)(void *ctx, size_t evals, double best);
    void *on_eval_ctx;
    /* outputs */
    lev_trip_result *res;         /* ntrips: the last evaluation's trips   */
    size_t evals, steps_run;
    double best;
    /* private */
    struct lev_batch_fit_state *state;
} lev_batch_fit;

int lev_batch_fit_init(lev_batch_fit *f, lev_error *err);
/* f = aggregate of the metric over the used trips for base + x; INFINITY
 * for a vehicle the checks refuse or a trip that reaches the battery's
 * floor; another failure of a trip stops the fit with its error. */
int lev_batch_fit_objective(void *ctx, const double *x, double *f,
                            lev_error *err);
void lev_batch_fit_free(lev_batch_fit *f);

/* ---- flat entry points (for bindings: arrays in, arrays out) ------------ */

/* Validates every log (its initial SOC from the log, or soc0 for all when
 * soc0 is not NAN) with the mapping file (NULL: the columns' own names), on
 * nthreads threads: values[i * lev_validation_key_count() + k] is key k of
 * trip i (NAN where the trip failed or lacks the quantity), status[i] and
 * errs[i] say how trip i went; names (NULL, or n * LEV_LOG_NAME_MAX bytes)
 * receives each loaded trip's name ("" for a log that did not load).
 * Returns a status for the whole call (the
 * vehicle, the mapping, memory). */
int lev_validate_logs(const lev_vehicle *v, const char *const *logs, size_t n,
                      const char *mapping, double soc0, int nthreads,
                      double *values, int *status, lev_error *errs,
                      char *names, lev_error *err);

/* The number of combinations of the grid "KEY=V1,V2,..." / "KEY=LO:HI:N"
 * specs over v (lev_param_add_grid's checks). */
int lev_grid_count(const lev_vehicle *v, const char *const *specs, int nspecs,
                   size_t *count, lev_error *err);

/* The grid of specs over the logs (levsim sweep): for combination c (of
 * lev_grid_count's count), x[c * nspecs + k] is its value of parameter k,
 * values[c * n + i] the metric (metric's name, NULL: soc-final) on trip i
 * and status[c * n + i] its status (-1: a trip that did not load);
 * load_status and load_errs say how each log loaded (or its first failure
 * under the grid).  err names the first refused combination, if any. */
int lev_sweep_logs(const lev_vehicle *v, const char *const *logs, size_t n,
                   const char *mapping, const char *const *specs, int nspecs,
                   const char *metric, double soc0, int nthreads, double *x,
                   double *values, int *status, int *load_status,
                   lev_error *load_errs, lev_error *err);

/* levsim fit in one call: the parameters "KEY=LO:HI[@START]" (specs)
 * fitted by Nelder-Mead (starts, max_evals per start; <= 0: the defaults)
 * on the trips with is_test[i] == 0, judged on the others.  Outputs: x and
 * at_bound per parameter; before and after, each trip's metric at the
 * start and at the fit (NAN for a trip that failed: status, errs);
 * figures[0..7) = training aggregate before, after, held-out aggregate
 * before, after (NAN without held-out trips), the objective, evaluations,
 * converged (1/0). */
int lev_fit_logs(const lev_vehicle *v, const char *const *logs, size_t n,
                 const char *mapping, const char *const *specs, int nspecs,
                 const char *metric, const char *aggregate,
                 const unsigned char *is_test, int starts, int max_evals,
                 double soc0, int nthreads, double *x, int *at_bound,
                 double *before, double *after, int *status, lev_error *errs,
                 double *figures, lev_error *err);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#ifdef __cplusplus
}
#endif

#endif
