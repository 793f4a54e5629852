/* The batch engine (levsim/batch.h): the runner hands out every job once;
 * a workspace refuses to run without a model; a sweep's cells, a fit's
 * objective and trips run in parallel equal, bit for bit, the single-thread
 * library functions they are built from, on 1, 2 and 5 threads; bad
 * arguments get a status, never a crash. */
#include "check.h"
#include "levsim/batch.h"

#include <stdlib.h>
#include <string.h>

#ifndef LEVSIM_SOURCE_DIR
#error "compile with -DLEVSIM_SOURCE_DIR=\"...\""
#endif
#define LOGS LEVSIM_SOURCE_DIR "/data/logs/"

typedef struct count_ctx {
    int hits[1000];
    int worker_max;
} count_ctx;

static void count_job(void *c_, size_t j, int worker)
{
    count_ctx *c = c_;
    __atomic_add_fetch(&c->hits[j], 1, __ATOMIC_RELAXED);
    int seen = __atomic_load_n(&c->worker_max, __ATOMIC_RELAXED);
    while (worker > seen &&
           !__atomic_compare_exchange_n(&c->worker_max, &seen, worker, 0,
                                        __ATOMIC_RELAXED, __ATOMIC_RELAXED))
        ;
}

typedef struct prog_ctx {
    size_t last_done, last_total, calls;
} prog_ctx;

static void progress(void *c_, size_t done, size_t total)
{
    prog_ctx *p = c_;
    p->calls++;
    p->last_done = done;
    p->last_total = total;
}

static void test_runner(void)
{
    static count_ctx c;
    for (int th = 1; th <= 5; th += 2) {
        memset(&c, 0, sizeof c);
        prog_ctx p = {0, 0, 0};
        int used = lev_parallel(1000, th, count_job, &c, progress, &p);
        CHECK(used >= 1 && used <= th);
        int once = 1;
        for (int j = 0; j < 1000; j++)
            once &= c.hits[j] == 1;
        CHECK(once);
        CHECK(c.worker_max < used);
        /* told at the end, with everything done */
        CHECK(p.calls >= 1);
        CHECK_INT(p.last_done, 1000);
        CHECK_INT(p.last_total, 1000);
    }
    memset(&c, 0, sizeof c);
    CHECK_INT(lev_parallel(3, 64, count_job, &c, NULL, NULL), 3); /* no more threads than jobs */
    CHECK_INT(lev_parallel(0, 2, count_job, &c, NULL, NULL), 1);
    CHECK_INT(lev_parallel(10, 2, NULL, &c, NULL, NULL), 0);
    CHECK(lev_threads_online() >= 1 && lev_threads_online() <= LEV_THREADS_MAX);
    double t0 = lev_clock_s(), t1 = lev_clock_s();
    CHECK(t1 >= t0 && t0 > 0.0);
}

static int load(lev_trip *trips, lev_log_mapping *map)
{
    static const char *const paths[2] = {
        LOGS "twizy_T3_05_25_2021_1.csv", LOGS "twizy_T1_06_30_2021_1_rows1-900.csv"};
    lev_error err, errs[2];
    int status[2] = {0, 0};
    lev_log_mapping_init(map);
    CHECK_INT(lev_log_mapping_load(LOGS "twizy.map", map, &err), LEV_OK);
    lev_trip_options to;
    lev_trip_options_default(&to);
    size_t ok = lev_trips_load(paths, 2, NULL, map, &to, 2, trips, status,
                               errs, NULL, NULL);
    CHECK_INT(ok, 2);
    /* a skipped entry keeps its status; a missing file gets one */
    static const char *const more[2] = {LOGS "no-such-log.csv",
                                        LOGS "twizy_T3_05_25_2021_1.csv"};
    lev_trip t2[2];
    unsigned char skip[2] = {0, 1};
    int st2[2] = {0, 12345};
    CHECK_INT(lev_trips_load(more, 2, skip, map, &to, 2, t2, st2, errs, NULL,
                             NULL),
              0);
    CHECK_INT(st2[0], LEV_E_IO);
    CHECK_CONTAINS(errs[0].message, "no-such-log.csv");
    CHECK_INT(st2[1], 12345);
    return (int)ok;
}

static void test_workspace(const lev_trip *trips)
{
    lev_error err;
    lev_workspace *w = NULL;
    CHECK_INT(lev_workspace_new(1, &w, &err), LEV_OK);
    CHECK(w != NULL);
    lev_calib_options o;
    lev_calib_options_default(&o);
    double val = 0.0;
    /* no model yet */
    CHECK_INT(lev_workspace_run(w, &trips[0], &o, NULL, &val, NULL, &err),
              LEV_E_INVALID);
    CHECK(isnan(val));
    CHECK_CONTAINS(err.message, "no model");

    static lev_vehicle v;
    CHECK_INT(lev_vehicle_preset("twizy", &v, &err), LEV_OK);
    lev_param_set ps;
    memset(&ps, 0, sizeof ps);
    CHECK_INT(lev_param_add_grid(&ps, "vehicle.rolling_coef=0.006,0.5", &v,
                                 "test", &err),
              LEV_E_INVALID); /* 0.5 is outside the key's range */
    memset(&ps, 0, sizeof ps);
    CHECK_INT(lev_param_add_grid(&ps, "vehicle.rolling_coef=0.006,0.009", &v,
                                 "test", &err),
              LEV_OK);
    double x = 0.5;
    CHECK(lev_workspace_set_variant(w, &v, &ps, &x, &err) != LEV_OK);
    CHECK_CONTAINS(err.message, "rolling_coef");
    CHECK_INT(lev_workspace_run(w, &trips[0], &o, NULL, &val, NULL, &err),
              LEV_E_INVALID);
    x = 0.009;
    CHECK_INT(lev_workspace_set_variant(w, &v, &ps, &x, &err), LEV_OK);
    /* the buffer grows from 1 step to the trip's */
    lev_validation vv;
    CHECK_INT(lev_workspace_run(w, &trips[0], &o, NULL, &val, &vv, &err), LEV_OK);
    CHECK_INT(lev_workspace_steps_run(w), trips[0].cycle.n);

    /* the same as the library's single-thread path */
    static lev_vehicle v2;
    static lev_model m;
    CHECK_INT(lev_param_apply(&v, &ps, &x, &v2, &err), LEV_OK);
    CHECK_INT(lev_model_init(&m, &v2, &err), LEV_OK);
    lev_step *steps = malloc(trips[0].cycle.n * sizeof *steps);
    double ref = NAN;
    CHECK_INT(lev_trip_error(&m, &trips[0], &o, steps, &ref, NULL, &err), LEV_OK);
    CHECK(memcmp(&ref, &val, sizeof val) == 0);
    free(steps);

    /* NULLs */
    CHECK_INT(lev_workspace_new(5, NULL, &err), LEV_E_INVALID);
    CHECK_INT(lev_workspace_run(NULL, &trips[0], &o, NULL, &val, NULL, &err),
              LEV_E_INVALID);
    CHECK_INT(lev_workspace_set_variant(w, NULL, &ps, &x, &err), LEV_E_INVALID);
    CHECK_INT(lev_workspace_set_model(w, NULL, &err), LEV_E_INVALID);
    lev_workspace_free(w);
    lev_workspace_free(NULL);
}

static void test_sweep_and_fit(const lev_trip *trips)
{
    lev_error err;
    static lev_vehicle v, vx;
    static lev_model m;
    CHECK_INT(lev_vehicle_preset("twizy", &v, &err), LEV_OK);
    lev_param_set ps;
    memset(&ps, 0, sizeof ps);
    CHECK_INT(lev_param_add_grid(&ps, "vehicle.rolling_coef=0.004:0.012:5", &v,
                                 "test", &err),
              LEV_OK);
    CHECK_INT(lev_param_add_grid(&ps, "aux.power_W=100,250,400", &v, "test", &err),
              LEV_OK);
    lev_calib_options o;
    lev_calib_options_default(&o);

    /* the reference: each cell by lev_trip_error, one thread */
    double ref[15][2];
    size_t nmax = trips[0].cycle.n > trips[1].cycle.n ? trips[0].cycle.n
                                                      : trips[1].cycle.n;
    lev_step *steps = malloc(nmax * sizeof *steps);
    for (size_t k = 0; k < 15; k++) {
        double x[LEV_PARAMS_MAX];
        lev_grid_point(&ps, k, x);
        CHECK_INT(lev_param_apply(&v, &ps, x, &vx, &err), LEV_OK);
        CHECK_INT(lev_model_init(&m, &vx, &err), LEV_OK);
        for (int t = 0; t < 2; t++)
            CHECK_INT(lev_trip_error(&m, &trips[t], &o, steps, &ref[k][t], NULL,
                                     &err),
                      LEV_OK);
    }
    for (int th = 1; th <= 5; th += 1) {
        lev_sweep s;
        memset(&s, 0, sizeof s);
        s.base = &v;
        s.params = &ps;
        s.trips = trips;
        s.ntrips = 2;
        s.opt = o;
        CHECK_INT(lev_sweep_run(&s, th, NULL, NULL, &err), LEV_OK);
        CHECK_INT(s.ncombo, 15);
        int same = 1;
        for (size_t k = 0; k < 15; k++)
            for (int t = 0; t < 2; t++)
                same &= s.status[k * 2 + t] == LEV_OK &&
                        memcmp(&s.value[k * 2 + t], &ref[k][t], sizeof(double)) == 0;
        CHECK_(same, "sweep on %d threads differs from the single-thread cells", th);
        CHECK_INT(s.steps_run, 15 * (trips[0].cycle.n + trips[1].cycle.n));
        lev_sweep_free(&s);
        CHECK(s.value == NULL);
    }
    /* a trip left out, a refused combination */
    {
        lev_param_set bad;
        memset(&bad, 0, sizeof bad);
        CHECK_INT(lev_param_add_grid(&bad, "battery.r_ohm.scale=1,0.5", &v, "test", &err),
                  LEV_OK);
        bad.p[0].values[1] = -1.0; /* a scale below 0: refused when applied */
        unsigned char use[2] = {1, 0};
        lev_sweep s;
        memset(&s, 0, sizeof s);
        s.base = &v;
        s.params = &bad;
        s.trips = trips;
        s.ntrips = 2;
        s.use = use;
        s.opt = o;
        CHECK_INT(lev_sweep_run(&s, 2, NULL, NULL, &err), LEV_OK);
        CHECK_INT(s.status[0], LEV_OK);
        CHECK_INT(s.status[1], -1);
        CHECK(s.status[2] != LEV_OK && s.status[2] != -1);
        CHECK(s.combo_status[1] != LEV_OK);
        CHECK_CONTAINS(s.combo_err.message, "scale");
        CHECK(isnan(s.value[2]));
        lev_sweep_free(&s);
    }
    CHECK_INT(lev_sweep_run(NULL, 2, NULL, NULL, &err), LEV_E_INVALID);
    {
        lev_sweep s;
        memset(&s, 0, sizeof s);
        CHECK_INT(lev_sweep_run(&s, 2, NULL, NULL, &err), LEV_E_INVALID);
        lev_sweep_free(&s);
    }

    /* the fit's objective in parallel = lev_calib_objective */
    lev_param_set fp;
    memset(&fp, 0, sizeof fp);
    CHECK_INT(lev_param_add_bounds(&fp, "vehicle.rolling_coef=0.004:0.02", &v,
                                   "test", &err),
              LEV_OK);
    CHECK_INT(lev_param_add_bounds(&fp, "aux.power_W=0:600", &v, "test", &err),
              LEV_OK);
    lev_calib_problem cp;
    memset(&cp, 0, sizeof cp);
    cp.base = &v;
    cp.params = &fp;
    cp.trips = trips;
    cp.ntrips = 2;
    cp.options = o;
    cp.model = &m;
    cp.steps = steps;
    lev_batch_fit bf;
    memset(&bf, 0, sizeof bf);
    CHECK_INT(lev_batch_fit_objective(&bf, (double[]){0.01, 200}, &(double){0}, &err),
              LEV_E_INVALID);
    bf.base = &v;
    bf.params = &fp;
    bf.trips = trips;
    bf.ntrips = 2;
    bf.opt = o;
    for (int th = 1; th <= 2; th++) {
        bf.nthreads = th;
        CHECK_INT(lev_batch_fit_init(&bf, &err), LEV_OK);
        const double pts[3][2] = {{0.01, 200}, {0.005, 0}, {0.019, 600}};
        for (int k = 0; k < 3; k++) {
            double f1 = 0, f2 = 1;
            CHECK_INT(lev_calib_objective(&cp, pts[k], &f1, &err), LEV_OK);
            CHECK_INT(lev_batch_fit_objective(&bf, pts[k], &f2, &err), LEV_OK);
            CHECK_(memcmp(&f1, &f2, sizeof f1) == 0 && isfinite(f1),
                   "objective %.17g vs %.17g on %d threads", f1, f2, th);
        }
        CHECK_INT(bf.evals, 3);
        /* a refused vehicle: infinite, not an error */
        double fi = 0;
        CHECK_INT(lev_batch_fit_objective(&bf, (double[]){-1.0, 200}, &fi, &err),
                  LEV_OK);
        CHECK(isinf(fi));
        lev_batch_fit_free(&bf);
        CHECK(bf.state == NULL && bf.res == NULL);
    }
    lev_batch_fit empty;
    memset(&empty, 0, sizeof empty);
    CHECK_INT(lev_batch_fit_init(&empty, &err), LEV_E_INVALID);
    lev_batch_fit_free(&empty);

    /* trips under one model: equal to lev_trip_error, steps kept */
    CHECK_INT(lev_model_init(&m, &v, &err), LEV_OK);
    lev_trip_result res[2];
    lev_step *keep[2];
    size_t n = lev_trips_run(&m, trips, 2, NULL, &o, 2, res, keep, NULL, NULL);
    CHECK_INT(n, trips[0].cycle.n + trips[1].cycle.n);
    for (int t = 0; t < 2; t++) {
        double r = NAN;
        CHECK_INT(lev_trip_error(&m, &trips[t], &o, steps, &r, NULL, &err), LEV_OK);
        CHECK_INT(res[t].status, LEV_OK);
        CHECK(memcmp(&r, &res[t].value, sizeof r) == 0);
        CHECK(keep[t] != NULL &&
              memcmp(&keep[t][trips[t].cycle.n - 1].soc,
                     &steps[trips[t].cycle.n - 1].soc, sizeof(double)) == 0);
        free(keep[t]);
    }
    n = lev_trips_run(NULL, trips, 2, NULL, &o, 2, res, NULL, NULL, NULL);
    CHECK_INT(n, 0);
    CHECK_INT(res[0].status, LEV_E_INVALID);
    n = lev_trips_run(&m, NULL, 2, NULL, &o, 2, res, NULL, NULL, NULL);
    CHECK_INT(n, 0);
    CHECK_INT(res[1].status, LEV_E_INVALID);
    /* a workspace beyond the address space is refused, not wrapped */
    lev_workspace *huge = NULL;
    CHECK_INT(lev_workspace_new((size_t)-1 / 8, &huge, &err), LEV_E_NOMEM);
    CHECK(huge == NULL);
    free(steps);
}

int main(void)
{
    test_runner();
    lev_trip trips[2];
    lev_log_mapping map;
    if (load(trips, &map) == 2) {
        test_workspace(trips);
        test_sweep_and_fit(trips);
        for (int i = 0; i < 2; i++)
            lev_trip_free(&trips[i]);
    }
    return check_report_("test_batch");
}
