/* levsim-bench-sweep: throughput of a parameter sweep on 1 and 2 threads.
 *
 * Runs the thesis's grid (K_r 0.002 .. 0.008 x aux 130 .. 300 W, 16
 * combinations) and a 10 x 10 grid for the twizy preset on the Twizy trips
 * shipped in data/logs, through the same engine as levsim sweep
 * (levsim/batch.h: one workspace per thread, trips shared read-only), and reports simulated time steps per second.  Each figure is
 * the best of 3 batches of whole sweeps lasting at least the given
 * seconds.
 * Usage: levsim-bench-sweep [seconds-per-figure [max-threads]] */
#define _POSIX_C_SOURCE 200809L
#include "levsim/batch.h"
#include "levsim/version.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A reference for the figures: how much faster n threads of plain
 * arithmetic run than one on this machine right now (other processes take
 * cores too). */
static void spin_job(void *ctx, size_t j, int worker)
{
    (void)worker;
    volatile double x = 0.0;
    for (long i = 0; i < 20000000; i++)
        x += 1e-9 * (double)i;
    ((double *)ctx)[j] = x;
}

static double machine_speedup(int n)
{
    double out[64];
    double t0 = lev_clock_s();
    lev_parallel(1, 1, spin_job, out, NULL, NULL);
    double t1 = lev_clock_s();
    lev_parallel((size_t)n, n, spin_job, out, NULL, NULL);
    double t2 = lev_clock_s();
    return (double)n * (t1 - t0) / (t2 - t1);
}

#ifndef LEVSIM_SOURCE_DIR
#define LEVSIM_SOURCE_DIR "."
#endif

static const char *const TRIPS[] = {
    LEVSIM_SOURCE_DIR "/data/logs/twizy_T3_05_25_2021_1.csv",
    LEVSIM_SOURCE_DIR "/data/logs/twizy_T1_06_30_2021_1_rows1-900.csv"};
#define NTRIPS (sizeof TRIPS / sizeof *TRIPS)

/* Best rate (steps/s) of whole sweeps over 3 batches of >= min_s each. */
static int rate(lev_sweep *s, int th, double min_s, double *best_rate,
                size_t *steps_per_sweep)
{
    size_t runs = lev_grid_size(s->params) * s->ntrips;
    *best_rate = 0.0;
    for (int rep = 0; rep < 3; rep++) {
        size_t steps = 0;
        double t0 = lev_clock_s(), t;
        do {
            if (lev_sweep_run(s, th, NULL, NULL, NULL)) {
                fprintf(stderr, "levsim-bench-sweep: out of memory\n");
                return 1;
            }
            for (size_t k = 0; k < runs; k++)
                if (s->status[k]) {
                    fprintf(stderr, "levsim-bench-sweep: a run failed: %s\n",
                            s->trip_err[k % s->ntrips].message);
                    lev_sweep_free(s);
                    return 1;
                }
            steps += s->steps_run;
            *steps_per_sweep = s->steps_run;
            lev_sweep_free(s);
            t = lev_clock_s() - t0;
        } while (t < min_s);
        if ((double)steps / t > *best_rate)
            *best_rate = (double)steps / t;
    }
    return 0;
}

int main(int argc, char **argv)
{
    double min_s = argc > 1 ? atof(argv[1]) : 0.5;
    int max_threads = argc > 2 ? atoi(argv[2]) : 2;
    if (!(min_s > 0.0))
        min_s = 0.5;
    if (max_threads < 1 || max_threads > 64)
        max_threads = 2;
    lev_error err;
    lev_error_clear(&err);
    static lev_vehicle veh; /* 150 KB: not on the stack */
    lev_log_mapping map;
    lev_trip_options to;
    lev_trip_options_default(&to);
    static lev_param_set grids[2];
    const char *specs[2][2] = {
        {"vehicle.rolling_coef=0.002,0.004,0.006,0.008",
         "aux.power_W=130,200,250,300"},
        {"vehicle.rolling_coef=0.002:0.012:10", "aux.power_W=100:500:10"}};
    const char *names[2] = {"thesis grid 4 x 4", "grid 10 x 10"};
    if (lev_vehicle_preset("twizy", &veh, &err) ||
        lev_log_mapping_load(LEVSIM_SOURCE_DIR "/data/logs/twizy.map", &map,
                             &err)) {
        fprintf(stderr, "levsim-bench-sweep: %s\n", err.message);
        return 1;
    }
    for (int g = 0; g < 2; g++)
        for (int k = 0; k < 2; k++)
            if (lev_param_add_grid(&grids[g], specs[g][k], &veh, "bench",
                                   &err)) {
                fprintf(stderr, "levsim-bench-sweep: %s\n", err.message);
                return 1;
            }
    lev_trip trips[NTRIPS];
    int status[NTRIPS];
    lev_error errs[NTRIPS];
    if (lev_trips_load(TRIPS, NTRIPS, NULL, &map, &to, 1, trips, status, errs,
                       NULL, NULL) != NTRIPS) {
        for (size_t i = 0; i < NTRIPS; i++)
            if (status[i])
                fprintf(stderr, "levsim-bench-sweep: %s\n", errs[i].message);
        return 1;
    }
    printf("levsim %s sweep benchmark: vehicle '%s' (K_r x aux) on the %zu "
           "shipped Twizy trips, as levsim sweep runs it\n",
           LEVSIM_VERSION, veh.name, NTRIPS);
    printf("%-18s %5s %8s %7s %12s %11s %10s %9s %9s\n", "grid", "runs",
           "steps", "threads", "sweeps/s", "M steps/s", "ns/step", "speed-up",
           "machine");
    for (int g = 0; g < 2; g++) {
        lev_sweep s;
        memset(&s, 0, sizeof s);
        s.base = &veh;
        s.params = &grids[g];
        s.trips = trips;
        s.ntrips = NTRIPS;
        lev_calib_options_default(&s.opt);
        double base_rate = 0.0;
        for (int th = 1; th <= max_threads; th++) {
            double best;
            size_t per_sweep = 0;
            if (rate(&s, th, min_s, &best, &per_sweep))
                return 1;
            if (th == 1)
                base_rate = best;
            printf("%-18s %5zu %8zu %7d %12.1f %11.3f %10.1f %8.2fx %8.2fx\n",
                   names[g], lev_grid_size(&grids[g]) * NTRIPS, per_sweep, th,
                   best / (double)per_sweep, best / 1e6, 1e9 / best,
                   best / base_rate, th == 1 ? 1.0 : machine_speedup(th));
        }
    }
    printf("(a step is one second of a trip; each figure is the best of 3\n"
           " batches of whole sweeps, model set-up per combination included;\n"
           " machine: the speed-up of plain arithmetic on as many threads at\n"
           " the same time, i.e. what other processes leave of the cores)\n");
    for (size_t i = 0; i < NTRIPS; i++)
        lev_trip_free(&trips[i]);
    return 0;
}
