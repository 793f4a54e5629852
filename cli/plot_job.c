/* The simulation behind `levsim plot` and `levsim report`: load the vehicle
 * and the cycle, run, run the range test, as `levsim run` and `levsim
 * range` do, keeping every step for the figures. */
#include "cli.h"
#include "plot.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void plot_job_init(plot_job *j)
{
    memset(j, 0, sizeof *j);
    j->dt_s = 1.0;
    lev_run_options_default(&j->run_opts);
    lev_range_options_default(&j->range_opts);
}

static int fail(const char *cmd, int st, const lev_error *err)
{
    fprintf(stderr, "levsim %s: %s\n", cmd,
            err->message[0] ? err->message : lev_status_name(st));
    return EXIT_INPUT;
}

int plot_job_load(plot_job *j, const char *cmd, int need_vehicle)
{
    lev_error err;
    lev_error_clear(&err);
    int st = cli_load_cycle(j->cycle, j->dt_s, &j->cyc, &err);
    if (st)
        return fail(cmd, st, &err);
    if (!need_vehicle)
        return EXIT_OK_;
    st = cli_load_vehicle(j->vehicle, j->sets, j->nsets, &j->veh, &j->derived,
                          &err);
    if (st)
        return fail(cmd, st, &err);
    j->model = malloc(sizeof *j->model);
    if (!j->model)
        return fail(cmd, LEV_E_NOMEM, &err);
    st = lev_model_init(j->model, &j->veh, &err);
    if (st)
        return fail(cmd, st, &err);
    return EXIT_OK_;
}

int plot_job_run(plot_job *j, const char *cmd)
{
    lev_error err;
    lev_error_clear(&err);
    j->steps = calloc(j->cyc.n ? j->cyc.n : 1, sizeof *j->steps);
    if (!j->steps)
        return fail(cmd, LEV_E_NOMEM, &err);
    int st = lev_run(j->model, &j->cyc, &j->run_opts, j->steps, &j->sum, &err);
    if (st && st != LEV_E_DEPLETED)
        return fail(cmd, st, &err);
    j->run_status = st;
    snprintf(j->run_message, sizeof j->run_message, "%s", st ? err.message : "");
    j->have_run = 1;
    return EXIT_OK_;
}

int plot_job_range(plot_job *j, const char *cmd)
{
    lev_error err;
    lev_error_clear(&err);
    size_t cap = (size_t)(j->range_opts.max_cycles > 0 ? j->range_opts.max_cycles : 1);
    j->reps = calloc(cap, sizeof *j->reps);
    if (!j->reps)
        return fail(cmd, LEV_E_NOMEM, &err);
    int st = lev_range_test(j->model, &j->cyc, &j->range_opts, j->reps, cap,
                            NULL, NULL, &j->range, &err);
    if (st)
        return fail(cmd, st, &err);
    j->have_range = 1;
    return EXIT_OK_;
}

void plot_job_input(const plot_job *j, plot_input *in)
{
    memset(in, 0, sizeof *in);
    in->veh = &j->veh;
    in->cyc = &j->cyc;
    if (j->have_run) {
        in->steps = j->steps;
        in->nsteps = j->sum.steps;
        in->sum = &j->sum;
    }
    if (j->have_range) {
        in->reps = j->reps;
        in->nreps = j->range.rows;
        in->range = &j->range;
    }
}

void plot_job_free(plot_job *j)
{
    free(j->steps);
    free(j->reps);
    free(j->model);
    lev_cycle_free(&j->cyc);
    j->steps = NULL;
    j->reps = NULL;
    j->model = NULL;
}

/* Range options shared with levsim range. */
int plot_range_options(const char *cmd, lev_range_options *ro, double max_cycles,
                       double excursion, int wmtc, int strict, double band_kmh,
                       double band_s)
{
    if (!(max_cycles >= 1 && max_cycles <= 1e6 && max_cycles == floor(max_cycles))) {
        fprintf(stderr, "levsim %s: --max-cycles: must be a whole number from 1 "
                        "to 1000000\n", cmd);
        return -1;
    }
    ro->max_cycles = (int)max_cycles;
    ro->band_speed_mps = band_kmh / 3.6;
    ro->band_time_s = band_s;
    ro->excursion_max_s = excursion;
    if (wmtc) {
        ro->band_speed_mps = 3.2 / 3.6;
        ro->band_time_s = 1.0;
        ro->excursion_max_s = 1.999; /* "under 2 s" at whole-second steps */
    }
    ro->strict = strict;
    return 0;
}
