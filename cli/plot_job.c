/* The simulation behind `levsim plot` and `levsim report`: load the vehicle
 * and the cycle (or a road-test log, as `levsim log` reads it), run, run
 * the range test, as `levsim run` and `levsim range` do, keeping every step
 * for the figures. */
#include "cli.h"
#include "log_cli.h"
#include "plot.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void plot_job_init(plot_job *j)
{
    memset(j, 0, sizeof *j);
    j->dt_s = 1.0;
    j->zoom_t0 = j->zoom_t1 = NAN;
    lev_run_options_default(&j->run_opts);
    lev_range_options_default(&j->range_opts);
}

static int fail(const char *cmd, int st, const lev_error *err)
{
    fprintf(stderr, "levsim %s: %s\n", cmd,
            err->message[0] ? err->message : lev_status_name(st));
    return EXIT_INPUT;
}

_Static_assert(PLOT_FILTERS_MAX >= CLI_FILTERS_MAX,
               "plot_job holds a chain of levsim's longest");

/* A log error: its message names the file when it came from the file. */
static int fail_log(const char *cmd, const char *path, int st,
                    const lev_error *err)
{
    const char *m = err->message[0] ? err->message : lev_status_name(st);
    if (err->file[0] == '\0' && !strstr(m, path))
        fprintf(stderr, "levsim %s: %s: %s\n", cmd, path, m);
    else
        fprintf(stderr, "levsim %s: %s\n", cmd, m);
    return EXIT_INPUT;
}

/* The log read, mapped and cleaned as levsim log reads it by default (gaps
 * bridged, so one part), resampled to the step; the cycle is its speed
 * filtered by the run's chain, as levsim log --filter ... --out writes it;
 * the GPS speed of every cleaned row, as levsim log compares it. */
static int load_log(plot_job *j, const char *cmd)
{
    lev_error err;
    lev_error_clear(&err);
    lev_clean_options co;
    lev_clean_options_default(&co);
    co.gap_mode = LEV_GAP_BRIDGE;
    const char *path = j->log_path;
    int st = cli_log_read_clean(path, j->mapping, j->columns, &co, &j->log_raw,
                                &j->log_clean, &j->log_rep, &err);
    if (!st && j->log_clean.nseg != 1) {
        snprintf(err.message, sizeof err.message, "%s: the cleaned log has %zu "
                 "parts: the figures need one trip", path, j->log_clean.nseg);
        st = LEV_E_INVALID;
    }
    if (!st)
        st = lev_log_resample(&j->log_clean, 0, j->dt_s, &j->log_res, &err);
    if (!st && j->nlog_filter == 0) {
        st = lev_filter_parse("thesis", "--filter", &j->log_filter[0], &err);
        j->nlog_filter = st ? 0 : 1;
    }
    if (st)
        return fail_log(cmd, path, st, &err);
    st = lev_log_to_cycle(&j->log_res, j->dt_s, NULL, &j->cyc, &err);
    lev_filter_report frep;
    if (!st)
        st = lev_filter_profile(j->log_filter, j->nlog_filter,
                                j->log_res.q[LEV_LOG_SPEED], j->log_res.n,
                                j->dt_s, j->cyc.speed_mps, &frep, &err);
    if (st && !j->log_figures_only)
        return fail_log(cmd, path, st, &err);
    if (st) /* the log's own figures do not need the cycle */
        lev_cycle_free(&j->cyc);
    j->have_log = 1;

    const lev_log *g = &j->log_clean;
    if (!g->q[LEV_LOG_LAT] || !g->q[LEV_LOG_LON]) {
        snprintf(j->gps_why, sizeof j->gps_why, "the log %s has no GPS "
                 "position: no %s column is mapped (lat_deg and lon_deg, or "
                 "--column lat=COLUMN --column lon=COLUMN): there is no GPS "
                 "speed to draw", path,
                 !g->q[LEV_LOG_LAT] && !g->q[LEV_LOG_LON] ? "latitude or longitude"
                 : !g->q[LEV_LOG_LAT] ? "latitude" : "longitude");
        return EXIT_OK_;
    }
    j->gps_mps = malloc(g->n * sizeof *j->gps_mps);
    if (!j->gps_mps)
        return fail(cmd, LEV_E_NOMEM, &err);
    st = lev_log_gps_compare(g, j->gps_mps, &j->gps, &err);
    if (st) {
        snprintf(j->gps_why, sizeof j->gps_why, "%s", err.message);
        free(j->gps_mps);
        j->gps_mps = NULL;
    }
    return EXIT_OK_;
}

int plot_job_load(plot_job *j, const char *cmd, int need_vehicle)
{
    lev_error err;
    lev_error_clear(&err);
    int st;
    if (j->log_path) {
        int rc = load_log(j, cmd);
        if (rc)
            return rc;
    } else if ((st = cli_load_cycle(j->cycle, j->dt_s, &j->cyc, &err)) != 0) {
        return fail(cmd, st, &err);
    }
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
    in->zoom_t0 = j->zoom_t0;
    in->zoom_t1 = j->zoom_t1;
    if (j->have_log) {
        in->log = &j->log_clean;
        in->log_res = &j->log_res;
        in->log_dt_s = j->dt_s;
        in->gps_mps = j->gps_mps;
        in->gps = j->gps_mps ? &j->gps : NULL;
        in->gps_why = j->gps_why;
    }
}

void plot_job_free(plot_job *j)
{
    free(j->steps);
    free(j->reps);
    free(j->model);
    free(j->gps_mps);
    lev_cycle_free(&j->cyc);
    lev_log_free(&j->log_res);
    lev_log_free(&j->log_clean);
    lev_log_free(&j->log_raw);
    lev_clean_report_free(&j->log_rep);
    j->gps_mps = NULL;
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

int plot_log_options(const char *cmd, plot_job *j, const struct cli_list *columns,
                     const struct cli_list *filters, const char *zoom)
{
    if (j->log_path && j->cycle) {
        fprintf(stderr, "levsim %s: give either --cycle or --log: with --log the "
                "cycle is the log's filtered speed\n", cmd);
        return -1;
    }
    if (!j->log_path && (j->mapping || (columns && columns->n) ||
                         (filters && filters->n))) {
        fprintf(stderr, "levsim %s: %s reads a road-test log: give --log FILE\n",
                cmd, j->mapping ? "--mapping" : columns && columns->n ? "--column"
                                                                      : "--filter");
        return -1;
    }
    j->columns = columns && columns->n ? columns : NULL;
    if (filters && cli_parse_filters(cmd, filters, 0, j->log_filter,
                                     &j->nlog_filter))
        return -1;
    if (zoom) {
        char *end;
        double a = strtod(zoom, &end), b = NAN;
        if (end != zoom && *end == ':') {
            const char *bs = end + 1;
            b = strtod(bs, &end);
            if (end == bs || *end != '\0')
                b = NAN;
        }
        if (!(isfinite(a) && isfinite(b) && a < b)) {
            fprintf(stderr, "levsim %s: --zoom: '%s' is not T0:T1 in seconds with "
                    "T0 < T1 (e.g. --zoom 300:420)\n", cmd, zoom);
            return -1;
        }
        j->zoom_t0 = a;
        j->zoom_t1 = b;
    }
    return 0;
}
