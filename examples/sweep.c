/* A parameter sweep with the library's batch engine (levsim/batch.h): the
 * rolling coefficient x the auxiliary power on logged trips, every cell on
 * as many threads as the machine has, then the best cell.
 * usage: sweep MAPPING LOG... (e.g. data/logs/twizy.map
 *        data/logs/twizy_T3_05_25_2021_1.csv; the preset is twizy) */
#include <levsim/batch.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv)
{
    if (argc < 3) {
        fputs("usage: sweep MAPPING LOG...\n", stderr);
        return 1;
    }
    size_t n = (size_t)argc - 2;
    lev_error e;
    lev_log_mapping map;
    lev_log_mapping_init(&map);
    lev_vehicle *v = malloc(sizeof *v);
    lev_trip *trips = calloc(n, sizeof *trips);
    int *status = calloc(n, sizeof *status);
    lev_error *errs = calloc(n, sizeof *errs);
    if (!v || !trips || !status || !errs || lev_vehicle_preset("twizy", v, &e) ||
        lev_log_mapping_load(argv[1], &map, &e)) {
        fprintf(stderr, "sweep: %s\n", v && trips && status && errs ? e.message : "out of memory");
        return 1;
    }
    lev_trip_options to;
    lev_trip_options_default(&to);
    int threads = lev_threads_online();
    if (lev_trips_load((const char *const *)argv + 2, n, NULL, &map, &to, threads,
                       trips, status, errs, NULL, NULL) != n) {
        for (size_t i = 0; i < n; i++)
            if (status[i])
                fprintf(stderr, "sweep: %s\n", errs[i].message);
        return 1;
    }
    lev_param_set grid = {0};
    if (lev_param_add_grid(&grid, "vehicle.rolling_coef=0.004:0.016:7", v, "sweep", &e) ||
        lev_param_add_grid(&grid, "aux.power_W=0:600:7", v, "sweep", &e)) {
        fprintf(stderr, "sweep: %s\n", e.message);
        return 1;
    }
    lev_sweep s = {0};
    s.base = v;
    s.params = &grid;
    s.trips = trips;
    s.ntrips = n;
    lev_calib_options_default(&s.opt); /* final SOC error, RMS over trips */
    if (lev_sweep_run(&s, threads, NULL, NULL, &e)) {
        fprintf(stderr, "sweep: %s\n", e.message);
        return 1;
    }
    size_t best = 0;
    double best_rms = INFINITY;
    for (size_t k = 0; k < s.ncombo; k++) {
        double ss = 0.0;
        int ok = 1;
        for (size_t t = 0; t < n; t++) {
            ok &= s.status[k * n + t] == LEV_OK;
            ss += s.value[k * n + t] * s.value[k * n + t];
        }
        double rms = sqrt(ss / (double)n);
        if (ok && rms < best_rms) {
            best_rms = rms;
            best = k;
        }
    }
    double x[LEV_PARAMS_MAX];
    lev_grid_point(&grid, best, x);
    printf("%zu combinations x %zu trips, %zu steps on %d threads in %.3f s\n",
           s.ncombo, n, s.steps_run, s.threads_used, s.seconds);
    printf("best: vehicle.rolling_coef=%g aux.power_W=%g, final SOC RMS error %.3f %% points\n",
           x[0], x[1], best_rms);
    lev_sweep_free(&s);
    for (size_t i = 0; i < n; i++)
        lev_trip_free(&trips[i]);
    free(trips);
    free(status);
    free(errs);
    free(v);
    return isfinite(best_rms) ? 0 : 1;
}
