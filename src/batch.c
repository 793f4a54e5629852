/* Batch runs: the unit of work, the pthread runner, trips, grids and a
 * fit's objective in parallel (levsim/batch.h). */
#define _POSIX_C_SOURCE 200809L
#include "levsim/batch.h"
#include "internal.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

int lev_threads_online(void)
{
    long c = sysconf(_SC_NPROCESSORS_ONLN);
    if (c < 1)
        c = 1;
    return c > LEV_THREADS_MAX ? LEV_THREADS_MAX : (int)c;
}

double lev_clock_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int clamp_threads(int n)
{
    return n < 1 ? 1 : n > LEV_THREADS_MAX ? LEV_THREADS_MAX : n;
}

/* ---- the runner ---------------------------------------------------------- */

typedef struct pool {
    pthread_mutex_t lock;
    size_t next, done, njobs;
    lev_job_fn job;
    void *ctx;
    lev_progress_fn progress;
    void *pctx;
    double last_told;
} pool;

typedef struct pool_arg {
    pool *p;
    int worker;
} pool_arg;

static void *pool_main(void *a_)
{
    pool_arg *a = a_;
    pool *p = a->p;
    for (;;) {
        pthread_mutex_lock(&p->lock);
        size_t j = p->next < p->njobs ? p->next++ : p->njobs;
        pthread_mutex_unlock(&p->lock);
        if (j >= p->njobs)
            break;
        p->job(p->ctx, j, a->worker);
        pthread_mutex_lock(&p->lock);
        p->done++;
        if (p->progress) {
            double t = lev_clock_s();
            if (t - p->last_told > 0.1) {
                p->last_told = t;
                p->progress(p->pctx, p->done, p->njobs);
            }
        }
        pthread_mutex_unlock(&p->lock);
    }
    return NULL;
}

int lev_parallel(size_t njobs, int nthreads, lev_job_fn job, void *ctx,
                 lev_progress_fn progress, void *pctx)
{
    if (!job)
        return 0;
    nthreads = clamp_threads(nthreads);
    if ((size_t)nthreads > njobs)
        nthreads = njobs ? (int)njobs : 1;
    pool p;
    memset(&p, 0, sizeof p);
    pthread_mutex_init(&p.lock, NULL);
    p.njobs = njobs;
    p.job = job;
    p.ctx = ctx;
    p.progress = progress;
    p.pctx = pctx;
    p.last_told = lev_clock_s();
    pthread_t th[LEV_THREADS_MAX];
    pool_arg args[LEV_THREADS_MAX];
    int started = 0;
    for (int w = 1; w < nthreads; w++) {
        args[w].p = &p;
        args[w].worker = w;
        if (pthread_create(&th[w], NULL, pool_main, &args[w]) != 0)
            break; /* fewer threads: the jobs still all run */
        started = w;
    }
    args[0].p = &p;
    args[0].worker = 0;
    pool_main(&args[0]);
    for (int w = 1; w <= started; w++)
        pthread_join(th[w], NULL);
    if (progress && njobs)
        progress(pctx, p.done, p.njobs);
    pthread_mutex_destroy(&p.lock);
    return started + 1;
}

/* ---- the unit of work ---------------------------------------------------- */

struct lev_workspace {
    lev_model model;
    lev_vehicle veh;       /* the variant's vehicle                        */
    lev_step *steps;
    size_t cap;            /* steps the buffer holds                       */
    int have_model;
    size_t steps_run;
};

int lev_workspace_new(size_t max_steps, lev_workspace **out, lev_error *err)
{
    if (!out)
        return lev_fail(err, LEV_E_INVALID, "", 0, "", "lev_workspace_new: no out");
    *out = NULL;
    lev_workspace *w = malloc(sizeof *w);
    if (!w)
        return lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    w->have_model = 0;
    w->steps_run = 0;
    w->cap = max_steps ? max_steps : 1;
    if (w->cap > SIZE_MAX / sizeof *w->steps) {
        free(w);
        return lev_fail(err, LEV_E_NOMEM, "", 0, "",
                        "a workspace of %zu steps is beyond the address space",
                        max_steps);
    }
    w->steps = malloc(w->cap * sizeof *w->steps);
    if (!w->steps) {
        free(w);
        return lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    }
    *out = w;
    return LEV_OK;
}

void lev_workspace_free(lev_workspace *w)
{
    if (!w)
        return;
    free(w->steps);
    free(w);
}

int lev_workspace_set_variant(lev_workspace *w, const lev_vehicle *base,
                              const lev_param_set *params, const double *x,
                              lev_error *err)
{
    if (!w || !base || !params || (params->n > 0 && !x))
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_workspace_set_variant: no workspace, vehicle, "
                        "parameters or values");
    w->have_model = 0;
    int rc = lev_param_apply(base, params, x, &w->veh, err);
    if (!rc)
        rc = lev_model_init(&w->model, &w->veh, err);
    w->have_model = rc == LEV_OK;
    return rc;
}

int lev_workspace_set_model(lev_workspace *w, const lev_model *m,
                            lev_error *err)
{
    if (!w || !m)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_workspace_set_model: no workspace or model");
    w->model = *m;
    w->have_model = 1;
    return LEV_OK;
}

int lev_workspace_run(lev_workspace *w, const lev_trip *t,
                      const lev_calib_options *o, lev_step *steps,
                      double *value, lev_validation *v_out, lev_error *err)
{
    double local_value;
    lev_validation local_v;
    double *val = value ? value : &local_value;
    lev_validation *v = v_out ? v_out : &local_v;
    *val = NAN;
    memset(v, 0, sizeof *v);
    if (!w || !t || !o)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_workspace_run: no workspace, trip or options");
    if (!w->have_model)
        return lev_fail(err, LEV_E_INVALID, t->file, 0, "",
                        "the workspace holds no model (its variant was "
                        "refused, or none was set)");
    if (!steps) {
        if (t->cycle.n > w->cap) {
            if (t->cycle.n > SIZE_MAX / sizeof *w->steps)
                return lev_fail(err, LEV_E_NOMEM, t->file, 0, "", "out of memory");
            lev_step *grown = realloc(w->steps, t->cycle.n * sizeof *grown);
            if (!grown)
                return lev_fail(err, LEV_E_NOMEM, t->file, 0, "",
                                "out of memory");
            w->steps = grown;
            w->cap = t->cycle.n;
        }
        steps = w->steps;
    }
    int rc = lev_validate(&w->model, t, &o->validate, steps, v, err);
    w->steps_run += v->run.steps;
    if (!rc && o->metric >= 0)
        rc = lev_metric_value(v, o->metric, t, val, err);
    return rc;
}

size_t lev_workspace_steps_run(const lev_workspace *w)
{
    return w ? w->steps_run : 0;
}

/* Workspaces for n workers, each holding nmax steps. */
static int workspaces_new(lev_workspace **ws, int n, size_t nmax)
{
    for (int i = 0; i < n; i++)
        ws[i] = NULL;
    for (int i = 0; i < n; i++)
        if (lev_workspace_new(nmax, &ws[i], NULL))
            return LEV_E_NOMEM;
    return LEV_OK;
}

static void workspaces_free(lev_workspace **ws, int n)
{
    for (int i = 0; i < n; i++) {
        lev_workspace_free(ws[i]);
        ws[i] = NULL;
    }
}

/* ---- trips --------------------------------------------------------------- */

typedef struct load_ctx {
    const char *const *paths;
    const unsigned char *skip;
    const lev_log_mapping *m;
    const lev_trip_options *o;
    lev_trip *trips;
    int *status;
    lev_error *errs;
} load_ctx;

static void load_job(void *c_, size_t j, int worker)
{
    (void)worker;
    load_ctx *c = c_;
    if (c->skip && c->skip[j])
        return;
    lev_error_clear(&c->errs[j]);
    c->status[j] =
        lev_trip_load(c->paths[j], c->m, c->o, &c->trips[j], &c->errs[j]);
}

size_t lev_trips_load(const char *const *paths, size_t n,
                      const unsigned char *skip, const lev_log_mapping *m,
                      const lev_trip_options *o, int nthreads,
                      lev_trip *trips, int *status, lev_error *errs,
                      lev_progress_fn progress, void *pctx)
{
    if (!paths || !m || !o || !trips || !status || !errs)
        return 0;
    load_ctx c = {paths, skip, m, o, trips, status, errs};
    lev_parallel(n, nthreads, load_job, &c, progress, pctx);
    size_t ok = 0;
    for (size_t i = 0; i < n; i++)
        ok += (!skip || !skip[i]) && status[i] == LEV_OK;
    return ok;
}

typedef struct run_ctx {
    lev_workspace *ws[LEV_THREADS_MAX];
    const lev_trip *trips;
    const lev_calib_options *o;
    lev_trip_result *res;
    lev_step **keep;
    size_t *map; /* job -> trip */
} run_ctx;

static void run_job(void *c_, size_t j, int worker)
{
    run_ctx *c = c_;
    size_t i = c->map[j];
    lev_trip_result *r = &c->res[i];
    const lev_trip *t = &c->trips[i];
    lev_error_clear(&r->err);
    r->value = NAN;
    lev_step *steps = NULL;
    if (c->keep) {
        c->keep[i] = malloc((t->cycle.n ? t->cycle.n : 1) * sizeof *c->keep[i]);
        steps = c->keep[i];
        if (!steps) {
            memset(&r->v, 0, sizeof r->v);
            r->status = lev_fail(&r->err, LEV_E_NOMEM, t->file, 0, "",
                                 "out of memory");
            return;
        }
    }
    r->status = lev_workspace_run(c->ws[worker], t, c->o, steps, &r->value,
                                  &r->v, &r->err);
}

/* lev_trips_run on the workspaces `kept` (nkept of them, kept by the
 * caller across calls), or on workspaces of its own when kept is NULL. */
static size_t trips_run(const lev_model *m, const lev_trip *trips, size_t ntrips,
                        const unsigned char *use, const lev_calib_options *o,
                        int nthreads, lev_trip_result *res, lev_step **keep,
                        lev_progress_fn progress, void *pctx,
                        lev_workspace *const *kept, int nkept)
{
    if (!res)
        return 0;
    if (!m || !o || (ntrips && !trips)) {
        for (size_t i = 0; i < ntrips; i++) {
            res[i].value = NAN;
            res[i].status = lev_fail(&res[i].err, LEV_E_INVALID, "", 0, "",
                                     "lev_trips_run: no model, trips or options");
        }
        return 0;
    }
    run_ctx c;
    memset(&c, 0, sizeof c);
    c.trips = trips;
    c.o = o;
    c.res = res;
    c.keep = keep;
    size_t njobs = 0, nmax = 1;
    c.map = malloc((ntrips ? ntrips : 1) * sizeof *c.map);
    for (size_t i = 0; i < ntrips; i++) {
        if (keep)
            keep[i] = NULL;
        if (use && !use[i]) {
            res[i].status = -1;
            res[i].value = NAN;
            continue;
        }
        if (c.map)
            c.map[njobs] = i;
        njobs++;
        if (trips[i].cycle.n > nmax)
            nmax = trips[i].cycle.n;
    }
    nthreads = clamp_threads(nthreads);
    if ((size_t)nthreads > njobs)
        nthreads = njobs ? (int)njobs : 1;
    if (kept && nthreads > nkept)
        nthreads = nkept;
    size_t before[LEV_THREADS_MAX] = {0};
    int ok = c.map != NULL;
    if (ok && kept) {
        for (int w = 0; w < nthreads; w++) {
            c.ws[w] = kept[w];
            before[w] = lev_workspace_steps_run(kept[w]);
        }
    } else if (ok) {
        ok = workspaces_new(c.ws, nthreads, keep ? 1 : nmax) == LEV_OK;
    }
    for (int w = 0; ok && w < nthreads; w++)
        ok = lev_workspace_set_model(c.ws[w], m, NULL) == LEV_OK;
    if (!ok) {
        for (size_t i = 0; i < ntrips; i++) {
            if (use && !use[i])
                continue;
            res[i].value = NAN;
            memset(&res[i].v, 0, sizeof res[i].v);
            res[i].status = lev_fail(&res[i].err,
                                     m && trips && o ? LEV_E_NOMEM
                                                     : LEV_E_INVALID,
                                     "", 0, "",
                                     m && trips && o
                                         ? "out of memory"
                                         : "lev_trips_run: no model, trips "
                                           "or options");
        }
    } else {
        lev_parallel(njobs, nthreads, run_job, &c, progress, pctx);
    }
    size_t total = 0;
    for (int w = 0; w < nthreads; w++)
        total += lev_workspace_steps_run(c.ws[w]) - before[w];
    if (!kept)
        workspaces_free(c.ws, nthreads);
    free(c.map);
    return total;
}

size_t lev_trips_run(const lev_model *m, const lev_trip *trips, size_t ntrips,
                     const unsigned char *use, const lev_calib_options *o,
                     int nthreads, lev_trip_result *res, lev_step **keep,
                     lev_progress_fn progress, void *pctx)
{
    return trips_run(m, trips, ntrips, use, o, nthreads, res, keep, progress,
                     pctx, NULL, 0);
}

/* ---- the grid -------------------------------------------------------------- */

typedef struct sweep_worker {
    lev_workspace *ws;
    size_t combo;
    int have;        /* ws holds combination `combo`                      */
    int refused;     /* ... whose vehicle was refused                     */
} sweep_worker;

typedef struct sweep_ctx {
    lev_sweep *s;
    sweep_worker w[LEV_THREADS_MAX];
    size_t *map;     /* job -> trip among the used ones                   */
    size_t nused;
    int whole;       /* a job is a whole combination                      */
    size_t err_combo;        /* the combination of combo_err              */
    size_t *trip_err_combo;  /* ntrips: the combination of each trip_err  */
    pthread_mutex_t lock;
} sweep_ctx;

/* One combination on one trip. */
static void sweep_cell(sweep_ctx *c, size_t combo, size_t trip, int worker)
{
    lev_sweep *s = c->s;
    sweep_worker *w = &c->w[worker];
    size_t cell = combo * s->ntrips + trip;
    if (!w->have || w->combo != combo) {
        double x[LEV_PARAMS_MAX];
        lev_error e;
        lev_error_clear(&e);
        lev_grid_point(s->params, combo, x);
        int rc = lev_workspace_set_variant(w->ws, s->base, s->params, x, &e);
        w->have = 1;
        w->combo = combo;
        w->refused = rc;
        if (rc) {
            pthread_mutex_lock(&c->lock);
            /* the first refusal in grid order, whatever thread finds it */
            if (!s->combo_err.message[0] || combo < c->err_combo) {
                s->combo_err = e;
                c->err_combo = combo;
            }
            s->combo_status[combo] = rc;
            pthread_mutex_unlock(&c->lock);
        }
    }
    if (w->refused) {
        s->status[cell] = w->refused;
        s->value[cell] = NAN;
        return;
    }
    lev_error e;
    lev_error_clear(&e);
    double val = NAN;
    int rc = lev_workspace_run(w->ws, &s->trips[trip], &s->opt, NULL, &val,
                               NULL, &e);
    s->status[cell] = rc;
    s->value[cell] = rc ? NAN : val;
    if (rc) {
        pthread_mutex_lock(&c->lock);
        if (!s->trip_err[trip].message[0] || combo < c->trip_err_combo[trip]) {
            s->trip_err[trip] = e;
            c->trip_err_combo[trip] = combo;
        }
        pthread_mutex_unlock(&c->lock);
    }
}

/* A job is one cell, or with many combinations a whole combination (one
 * model built per combination, not per cell). */
static void sweep_job(void *c_, size_t j, int worker)
{
    sweep_ctx *c = c_;
    if (c->whole) {
        for (size_t i = 0; i < c->nused; i++)
            sweep_cell(c, j, c->map[i], worker);
    } else {
        sweep_cell(c, j / c->nused, c->map[j % c->nused], worker);
    }
}

void lev_sweep_free(lev_sweep *s)
{
    if (!s)
        return;
    free(s->value);
    free(s->status);
    free(s->combo_status);
    free(s->trip_err);
    s->value = NULL;
    s->status = NULL;
    s->combo_status = NULL;
    s->trip_err = NULL;
}

int lev_sweep_run(lev_sweep *s, int nthreads, lev_progress_fn progress,
                  void *pctx, lev_error *err)
{
    if (!s)
        return lev_fail(err, LEV_E_INVALID, "", 0, "", "lev_sweep_run: no sweep");
    s->value = NULL;
    s->status = NULL;
    s->combo_status = NULL;
    s->trip_err = NULL;
    if (!s->base || !s->params || (s->ntrips && !s->trips))
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_sweep_run: no vehicle, parameters or trips");
    s->ncombo = s->params->n ? lev_grid_size(s->params) : 1;
    size_t cells = s->ncombo * s->ntrips;
    s->value = malloc((cells ? cells : 1) * sizeof *s->value);
    s->status = malloc((cells ? cells : 1) * sizeof *s->status);
    s->combo_status = calloc(s->ncombo, sizeof *s->combo_status);
    s->trip_err = calloc(s->ntrips ? s->ntrips : 1, sizeof *s->trip_err);
    lev_error_clear(&s->combo_err);
    s->steps_run = 0;
    s->threads_used = 0;
    sweep_ctx c;
    memset(&c, 0, sizeof c);
    c.s = s;
    c.map = malloc((s->ntrips ? s->ntrips : 1) * sizeof *c.map);
    c.trip_err_combo = calloc(s->ntrips ? s->ntrips : 1, sizeof *c.trip_err_combo);
    nthreads = clamp_threads(nthreads);
    int ok = s->value && s->status && s->combo_status && s->trip_err && c.map &&
             c.trip_err_combo;
    size_t nmax = 1;
    for (size_t i = 0; ok && i < s->ntrips; i++) {
        if (s->use && !s->use[i])
            continue;
        c.map[c.nused++] = i;
        if (s->trips[i].cycle.n > nmax)
            nmax = s->trips[i].cycle.n;
    }
    for (size_t k = 0; ok && k < cells; k++) {
        s->value[k] = NAN;
        s->status[k] = -1;
    }
    lev_workspace *ws[LEV_THREADS_MAX];
    if (ok)
        ok = workspaces_new(ws, nthreads, nmax) == LEV_OK;
    else
        for (int w = 0; w < nthreads; w++)
            ws[w] = NULL;
    for (int w = 0; w < nthreads; w++)
        c.w[w].ws = ws[w];
    double t0 = lev_clock_s();
    if (ok && c.nused) {
        pthread_mutex_init(&c.lock, NULL);
        c.whole = s->ncombo >= 4 * (size_t)nthreads;
        s->threads_used =
            lev_parallel(c.whole ? s->ncombo : s->ncombo * c.nused, nthreads,
                         sweep_job, &c, progress, pctx);
        pthread_mutex_destroy(&c.lock);
    }
    s->seconds = lev_clock_s() - t0;
    for (int w = 0; w < nthreads; w++)
        s->steps_run += lev_workspace_steps_run(ws[w]);
    workspaces_free(ws, nthreads);
    free(c.map);
    free(c.trip_err_combo);
    if (!ok) {
        lev_sweep_free(s);
        return lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    }
    return LEV_OK;
}

/* ---- the fit's objective ------------------------------------------------- */

struct lev_batch_fit_state {
    lev_vehicle veh;
    lev_model model;
    double *vals;     /* ntrips */
    lev_workspace *ws[LEV_THREADS_MAX]; /* kept for every evaluation */
    int nws;
};

int lev_batch_fit_init(lev_batch_fit *f, lev_error *err)
{
    if (!f)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_batch_fit_init: no fit");
    f->state = NULL;
    f->res = NULL;
    f->evals = 0;
    f->steps_run = 0;
    f->best = INFINITY;
    if (!f->base || !f->params || !f->trips || !f->ntrips)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_batch_fit_init: no vehicle, parameters or trips");
    f->state = calloc(1, sizeof *f->state);
    f->res = calloc(f->ntrips, sizeof *f->res);
    if (f->state)
        f->state->vals = malloc(f->ntrips * sizeof *f->state->vals);
    if (f->state && f->state->vals) {
        /* one workspace per thread, for the fit's whole length */
        size_t nmax = 1, nused = 0;
        for (size_t i = 0; i < f->ntrips; i++)
            if (!f->use || f->use[i]) {
                nused++;
                if (f->trips[i].cycle.n > nmax)
                    nmax = f->trips[i].cycle.n;
            }
        int nw = clamp_threads(f->nthreads);
        if ((size_t)nw > nused)
            nw = nused ? (int)nused : 1;
        if (workspaces_new(f->state->ws, nw, nmax) == LEV_OK)
            f->state->nws = nw;
        else
            workspaces_free(f->state->ws, nw);
    }
    if (!f->state || !f->res || !f->state->vals || !f->state->nws) {
        lev_batch_fit_free(f);
        return lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    }
    return LEV_OK;
}

void lev_batch_fit_free(lev_batch_fit *f)
{
    if (!f)
        return;
    if (f->state) {
        free(f->state->vals);
        workspaces_free(f->state->ws, f->state->nws);
    }
    free(f->state);
    free(f->res);
    f->state = NULL;
    f->res = NULL;
}

int lev_batch_fit_objective(void *ctx, const double *x, double *f,
                            lev_error *err)
{
    lev_batch_fit *p = ctx;
    *f = INFINITY;
    if (!p || !p->state)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_batch_fit_objective: lev_batch_fit_init first");
    struct lev_batch_fit_state *st = p->state;
    p->evals++;
    lev_error e;
    if (lev_param_apply(p->base, p->params, x, &st->veh, &e) ||
        lev_model_init(&st->model, &st->veh, &e)) {
        if (p->on_eval) /* a vehicle the checks refuse: counted, told */
            p->on_eval(p->on_eval_ctx, p->evals, p->best);
        return LEV_OK;
    }
    p->steps_run += trips_run(&st->model, p->trips, p->ntrips, p->use, &p->opt,
                              p->nthreads, p->res, NULL, NULL, NULL, st->ws,
                              st->nws);
    int depleted = 0;
    for (size_t i = 0; i < p->ntrips; i++) {
        st->vals[i] = NAN;
        if (p->use && !p->use[i])
            continue;
        int status = p->res[i].status;
        if (status == LEV_E_DEPLETED) {
            depleted = 1;
            continue;
        }
        if (status) {
            if (err)
                *err = p->res[i].err;
            return status;
        }
        st->vals[i] = p->res[i].value;
    }
    if (!depleted)
        *f = lev_aggregate_values(st->vals, p->ntrips, p->opt.aggregate);
    if (*f < p->best || p->evals == 1)
        p->best = *f;
    if (p->on_eval)
        p->on_eval(p->on_eval_ctx, p->evals, p->best);
    return LEV_OK;
}

/* ---- flat entry points for bindings ---------------------------------------- */

/* The trips of logs[0..n) with the mapping file, loaded in parallel. */
static int load_logs(const char *const *logs, size_t n, const char *mapping,
                     int nthreads, lev_trip **trips_out, int *status,
                     lev_error *errs, lev_error *err)
{
    lev_log_mapping m;
    lev_log_mapping_init(&m);
    int rc = mapping ? lev_log_mapping_load(mapping, &m, err) : LEV_OK;
    if (rc)
        return rc;
    lev_trip *trips = calloc(n ? n : 1, sizeof *trips);
    if (!trips)
        return lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    lev_trip_options to;
    lev_trip_options_default(&to);
    lev_trips_load(logs, n, NULL, &m, &to, nthreads, trips, status, errs, NULL,
                   NULL);
    *trips_out = trips;
    return LEV_OK;
}

static void free_trips(lev_trip *trips, size_t n)
{
    for (size_t i = 0; trips && i < n; i++)
        lev_trip_free(&trips[i]);
    free(trips);
}

static void validate_options(lev_calib_options *o, double soc0, int metric)
{
    lev_calib_options_default(o);
    o->metric = metric;
    if (!isnan(soc0)) {
        o->validate.soc0_source = LEV_SOC0_GIVEN;
        o->validate.soc0 = soc0;
    }
}

int lev_validate_logs(const lev_vehicle *v, const char *const *logs, size_t n,
                      const char *mapping, double soc0, int nthreads,
                      double *values, int *status, lev_error *errs,
                      char *names, lev_error *err)
{
    if (!v || (n && (!logs || !values || !status || !errs)))
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_validate_logs: no vehicle, logs or outputs");
    if (!isnan(soc0) && !(soc0 > 0.0 && soc0 <= 1.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, "soc0",
                        "must be in (0, 1], got %g", soc0);
    int nk = lev_validation_key_count();
    for (size_t i = 0; i < n * (size_t)nk; i++)
        values[i] = NAN;
    lev_model *m = malloc(sizeof *m);
    if (!m)
        return lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    int rc = lev_model_init(m, v, err);
    lev_trip *trips = NULL;
    if (!rc)
        rc = load_logs(logs, n, mapping, nthreads, &trips, status, errs, err);
    lev_trip_result *res = rc ? NULL : calloc(n ? n : 1, sizeof *res);
    if (!rc && !res)
        rc = lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    if (!rc) {
        unsigned char *use = calloc(n ? n : 1, 1);
        if (!use) {
            rc = lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
        } else {
            for (size_t i = 0; i < n; i++) {
                use[i] = status[i] == LEV_OK;
                if (names)
                    snprintf(names + i * LEV_LOG_NAME_MAX, LEV_LOG_NAME_MAX, "%s",
                             use[i] ? trips[i].name : "");
            }
            lev_calib_options o;
            validate_options(&o, soc0, -1);
            lev_trips_run(m, trips, n, use, &o, nthreads, res, NULL, NULL, NULL);
            for (size_t i = 0; i < n; i++) {
                if (!use[i])
                    continue;
                status[i] = res[i].status;
                errs[i] = res[i].err;
                if (!res[i].status)
                    lev_validation_values(&res[i].v, v->thermal,
                                          values + i * (size_t)nk, nk);
            }
            free(use);
        }
    }
    free(res);
    free_trips(trips, n);
    free(m);
    return rc;
}

int lev_grid_count(const lev_vehicle *v, const char *const *specs, int nspecs,
                   size_t *count, lev_error *err)
{
    if (!v || !count || (nspecs > 0 && !specs))
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_grid_count: no vehicle, parameters or count");
    lev_param_set *ps = calloc(1, sizeof *ps);
    if (!ps)
        return lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    int rc = LEV_OK;
    for (int k = 0; !rc && k < nspecs; k++)
        rc = lev_param_add_grid(ps, specs[k], v, "--param", err);
    *count = rc ? 0 : (ps->n ? lev_grid_size(ps) : 1);
    free(ps);
    return rc;
}

int lev_sweep_logs(const lev_vehicle *v, const char *const *logs, size_t n,
                   const char *mapping, const char *const *specs, int nspecs,
                   const char *metric, double soc0, int nthreads, double *x,
                   double *values, int *status, int *load_status,
                   lev_error *load_errs, lev_error *err)
{
    if (!v || (n && (!logs || !load_status || !load_errs)) || !x || !values ||
        !status || (nspecs > 0 && !specs))
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_sweep_logs: no vehicle, logs, parameters or outputs");
    int met = LEV_METRIC_SOC_FINAL;
    if (metric && lev_metric_parse(metric, &met, err))
        return LEV_E_INVALID;
    if (!isnan(soc0) && !(soc0 > 0.0 && soc0 <= 1.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, "soc0",
                        "must be in (0, 1], got %g", soc0);
    lev_param_set *ps = calloc(1, sizeof *ps);
    if (!ps)
        return lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    int rc = LEV_OK;
    for (int k = 0; !rc && k < nspecs; k++)
        rc = lev_param_add_grid(ps, specs[k], v, "--param", err);
    lev_trip *trips = NULL;
    if (!rc)
        rc = load_logs(logs, n, mapping, nthreads, &trips, load_status,
                       load_errs, err);
    unsigned char *use = rc ? NULL : calloc(n ? n : 1, 1);
    if (!rc && !use)
        rc = lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    if (!rc) {
        for (size_t i = 0; i < n; i++)
            use[i] = load_status[i] == LEV_OK;
        lev_sweep s;
        memset(&s, 0, sizeof s);
        s.base = v;
        s.params = ps;
        s.trips = trips;
        s.ntrips = n;
        s.use = use;
        validate_options(&s.opt, soc0, met);
        rc = lev_sweep_run(&s, nthreads, NULL, NULL, err);
        if (!rc) {
            for (size_t k = 0; k < s.ncombo; k++)
                lev_grid_point(ps, k, x + k * (size_t)(ps->n ? ps->n : 1));
            memcpy(values, s.value, s.ncombo * n * sizeof *values);
            memcpy(status, s.status, s.ncombo * n * sizeof *status);
            for (size_t i = 0; i < n; i++)
                if (use[i] && s.trip_err[i].message[0] && !load_errs[i].message[0])
                    load_errs[i] = s.trip_err[i];
            if (s.combo_err.message[0] && err)
                *err = s.combo_err;
        }
        lev_sweep_free(&s);
    }
    free(use);
    free_trips(trips, n);
    free(ps);
    return rc;
}

int lev_fit_logs(const lev_vehicle *v, const char *const *logs, size_t n,
                 const char *mapping, const char *const *specs, int nspecs,
                 const char *metric, const char *aggregate,
                 const unsigned char *is_test, int starts, int max_evals,
                 double soc0, int nthreads, double *x, int *at_bound,
                 double *before, double *after, int *status, lev_error *errs,
                 double *figures, lev_error *err)
{
    if (!v || !logs || !n || !specs || nspecs < 1 || !is_test || !x ||
        !at_bound || !before || !after || !status || !errs || !figures)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_fit_logs: no vehicle, logs, parameters, split or "
                        "outputs");
    int met = LEV_METRIC_SOC_FINAL, agg = LEV_AGG_RMS;
    if ((metric && lev_metric_parse(metric, &met, err)) ||
        (aggregate && lev_aggregate_parse(aggregate, &agg, err)))
        return LEV_E_INVALID;
    if (!isnan(soc0) && !(soc0 > 0.0 && soc0 <= 1.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, "soc0",
                        "must be in (0, 1], got %g", soc0);
    for (int k = 0; k < 7; k++)
        figures[k] = NAN;
    for (size_t i = 0; i < n; i++)
        before[i] = after[i] = NAN;
    lev_param_set *ps = calloc(1, sizeof *ps);
    lev_vehicle *vx = malloc(sizeof *vx);
    lev_model *m = malloc(sizeof *m);
    lev_trip_result *res = calloc(n, sizeof *res);
    unsigned char *use = calloc(n, 1), *train = calloc(n, 1);
    double *vals = calloc(n, sizeof *vals);
    lev_trip *trips = NULL;
    lev_batch_fit fit;
    memset(&fit, 0, sizeof fit);
    int rc = ps && vx && m && res && use && train && vals
                 ? LEV_OK
                 : lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    for (int k = 0; !rc && k < nspecs; k++)
        rc = lev_param_add_bounds(ps, specs[k], v, "--param", err);
    if (!rc)
        rc = load_logs(logs, n, mapping, nthreads, &trips, status, errs, err);
    lev_calib_options co;
    validate_options(&co, soc0, met);
    co.aggregate = agg;
    double x0[LEV_PARAMS_MAX];
    if (!rc) {
        for (int k = 0; k < ps->n; k++)
            x0[k] = ps->p[k].start;
        rc = lev_param_apply(v, ps, x0, vx, err);
        if (!rc)
            rc = lev_model_init(m, vx, err);
    }
    size_t ntrain = 0, ntest = 0;
    if (!rc) {
        for (size_t i = 0; i < n; i++)
            use[i] = status[i] == LEV_OK;
        lev_trips_run(m, trips, n, use, &co, nthreads, res, NULL, NULL, NULL);
        for (size_t i = 0; i < n; i++) {
            if (!use[i])
                continue;
            if (res[i].status) {
                status[i] = res[i].status;
                errs[i] = res[i].err;
                use[i] = 0;
                continue;
            }
            before[i] = res[i].value;
            train[i] = !is_test[i];
            ntrain += !is_test[i];
            ntest += is_test[i] != 0;
        }
        if (!ntrain)
            rc = lev_fail(err, LEV_E_INVALID, "", 0, "",
                          "no training trip left (every trip is held out or "
                          "failed)");
    }
    if (!rc) {
        fit.base = v;
        fit.params = ps;
        fit.trips = trips;
        fit.ntrips = n;
        fit.use = train;
        fit.opt = co;
        fit.nthreads = nthreads;
        rc = lev_batch_fit_init(&fit, err);
    }
    lev_fit_result fr;
    if (!rc) {
        lev_nm_options nmo;
        lev_nm_options_default(&nmo);
        if (max_evals > 0)
            nmo.max_evals = max_evals;
        if (starts > 0)
            nmo.starts = starts;
        rc = lev_fit_nelder_mead(ps, lev_batch_fit_objective, &fit, &nmo, &fr, err);
    }
    if (!rc) {
        rc = lev_param_apply(v, ps, fr.x, vx, err);
        if (!rc)
            rc = lev_model_init(m, vx, err);
    }
    if (!rc) {
        lev_trips_run(m, trips, n, use, &co, nthreads, res, NULL, NULL, NULL);
        for (size_t i = 0; i < n; i++) {
            if (!use[i])
                continue;
            if (!res[i].status) {
                after[i] = res[i].value;
            } else { /* fails at the fitted point: its status says why */
                status[i] = res[i].status;
                errs[i] = res[i].err;
            }
        }
        for (int k = 0; k < ps->n; k++) {
            x[k] = fr.x[k];
            at_bound[k] = fr.at_bound[k];
        }
        /* the aggregates over each block, before and after */
        for (int pass = 0; pass < 2; pass++)
            for (int when = 0; when < 2; when++) {
                for (size_t i = 0; i < n; i++)
                    vals[i] = use[i] && (is_test[i] != 0) == pass
                                  ? (when ? after[i] : before[i])
                                  : NAN;
                figures[2 * pass + when] =
                    pass && !ntest ? NAN
                                   : lev_aggregate_values(vals, n, agg);
            }
        figures[4] = fr.f;
        figures[5] = fr.evals;
        figures[6] = fr.converged;
    }
    lev_batch_fit_free(&fit);
    free_trips(trips, n);
    free(ps);
    free(vx);
    free(m);
    free(res);
    free(use);
    free(train);
    free(vals);
    return rc;
}
