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
    j->trip_soc0 = NAN;
    j->eco_time_budget = 1.05;
    j->ambient_C = j->temp0_C = NAN;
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
    return strcmp(err->file, "--column") == 0 ? EXIT_USAGE : EXIT_INPUT;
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
    if (j->trip_mode) {
        /* the trip is read by plot_job_trip, with the vehicle at hand */
    } else if (j->log_path) {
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
    if (cli_thermal_options(cmd, &j->veh, &j->run_opts, j->thermal, j->ambient_C,
                            j->temp0_C))
        return EXIT_USAGE;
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

/* A trip failure: printed, and kept for the figures that need the trip. */
static int fail_trip(plot_job *j, const char *cmd, int st, const lev_error *err)
{
    const char *m = err->message[0] ? err->message : lev_status_name(st);
    if (err->file[0] == '\0' && !strstr(m, j->log_path))
        snprintf(j->trip_why, sizeof j->trip_why, "%.300s: %.700s", j->log_path, m);
    else
        snprintf(j->trip_why, sizeof j->trip_why, "%s", m);
    fprintf(stderr, "levsim %s: %s\n", cmd, j->trip_why);
    return EXIT_INPUT;
}

int plot_job_trip(plot_job *j, const char *cmd)
{
    lev_error err;
    lev_error_clear(&err);
    lev_log_mapping map;
    lev_trip_options to;
    lev_trip_options_default(&to);
    to.dt_s = j->dt_s;
    if (j->nlog_filter > LEV_TRIP_FILTERS_MAX) {
        snprintf(err.message, sizeof err.message, "at most %d filters for a "
                 "validated trip", LEV_TRIP_FILTERS_MAX);
        return fail_trip(j, cmd, LEV_E_INVALID, &err);
    }
    if (j->nlog_filter > 0) {
        to.nfilter = j->nlog_filter;
        memcpy(to.filter, j->log_filter, (size_t)j->nlog_filter * sizeof *to.filter);
    }
    int st = cli_log_mapping(j->mapping, j->columns, &map, &err);
    if (!st)
        st = cli_note_input(j->log_path, &err);
    if (!st)
        st = lev_trip_load(j->log_path, &map, &to, &j->trip, &err);
    if (st)
        return fail_trip(j, cmd, st, &err);
    j->trip_steps = calloc(j->trip.cycle.n ? j->trip.cycle.n : 1,
                           sizeof *j->trip_steps);
    if (!j->trip_steps)
        return fail_trip(j, cmd, LEV_E_NOMEM, &err);
    lev_validate_options vo;
    lev_validate_options_default(&vo);
    vo.run.band_speed_mps = j->run_opts.band_speed_mps;
    vo.run.band_time_s = j->run_opts.band_time_s;
    if (isfinite(j->trip_soc0)) {
        vo.soc0_source = LEV_SOC0_GIVEN;
        vo.soc0 = j->trip_soc0;
    }
    vo.run.battery_temp0_C = j->temp0_C; /* NAN: the log's first ambient */
    st = lev_validate(j->model, &j->trip, &vo, j->trip_steps, &j->val, &err);
    if (st)
        return fail_trip(j, cmd, st, &err);
    j->have_trip = 1;
    return EXIT_OK_;
}

/* The combination's SOC errors against the measured SOC and against its
 * regression line, over the samples. */
static void sens_errors(const lev_trip *t, const lev_validation *v,
                        const double *soc, double *rms, double *reg_rms)
{
    double s = 0.0, r = 0.0;
    size_t n = t->cycle.n;
    for (size_t i = 0; i < n; i++) {
        double ti = (double)i * t->cycle.dt_s;
        double d = soc[i] - t->soc[i];
        double e = soc[i] - (v->soc_reg_intercept + v->soc_reg_slope_per_s * ti);
        s += d * d;
        r += e * e;
    }
    *rms = n ? sqrt(s / (double)n) : NAN;
    *reg_rms = n ? sqrt(r / (double)n) : NAN;
}

int plot_job_sensitivity(plot_job *j, const char *cmd,
                         const struct cli_list *params)
{
    lev_error err;
    lev_error_clear(&err);
    static lev_param_set ps;
    memset(&ps, 0, sizeof ps);
    if (params && params->n) {
        for (int i = 0; i < params->n; i++)
            if (lev_param_add_grid(&ps, params->item[i], &j->veh, "--param", &err)) {
                fprintf(stderr, "levsim %s: %s\n", cmd, err.message);
                return EXIT_USAGE;
            }
    } else {
        const char *grid[] = {"vehicle.rolling_coef=0.002,0.004,0.006,0.008",
                              "aux.power_W=130,200,250,300"};
        for (int k = 0; k < 2; k++)
            if (lev_param_add_grid(&ps, grid[k], &j->veh, "the thesis's grid", &err)) {
                fprintf(stderr, "levsim %s: %s\n", cmd, err.message);
                return EXIT_INPUT;
            }
    }
    if (ps.n > 2) {
        fprintf(stderr, "levsim %s: --param: the sensitivity figure takes one or "
                "two parameters (%d given): one panel per value of the first, "
                "one line per value of the second; levsim sweep takes more\n",
                cmd, ps.n);
        return EXIT_USAGE;
    }
    if (ps.p[0].nvalues > PLOT_SENS_PANELS_MAX ||
        (ps.n == 2 && ps.p[1].nvalues > PLOT_SENS_LINES_MAX)) {
        fprintf(stderr, "levsim %s: --param: the sensitivity figure draws at "
                "most %d values of the first parameter (panels) and %d of the "
                "second (lines); %s has %zu%s%s\n", cmd, PLOT_SENS_PANELS_MAX,
                PLOT_SENS_LINES_MAX, ps.p[0].key, ps.p[0].nvalues,
                ps.n == 2 ? ", " : "", ps.n == 2 ? ps.p[1].key : "");
        return EXIT_USAGE;
    }
    if (!j->have_trip || !j->val.has_soc)
        return EXIT_OK_; /* the figure's check says what is missing */
    plot_sens *g = &j->sens;
    g->na = (int)ps.p[0].nvalues;
    g->nb = ps.n == 2 ? (int)ps.p[1].nvalues : 1;
    snprintf(g->key_a, sizeof g->key_a, "%s", ps.p[0].key);
    snprintf(g->key_b, sizeof g->key_b, "%s", ps.n == 2 ? ps.p[1].key : "");
    memcpy(g->a, ps.p[0].values, (size_t)g->na * sizeof *g->a);
    if (ps.n == 2)
        memcpy(g->b, ps.p[1].values, (size_t)g->nb * sizeof *g->b);
    g->n = j->trip.cycle.n;
    size_t nk = (size_t)g->na * (size_t)g->nb;
    g->soc = malloc(nk * g->n * sizeof *g->soc);
    lev_model *m = malloc(sizeof *m);
    lev_step *steps = calloc(g->n ? g->n : 1, sizeof *steps);
    static lev_vehicle v;
    int rc = EXIT_OK_;
    if (!g->soc || !m || !steps) {
        rc = fail(cmd, LEV_E_NOMEM, &err);
        goto done;
    }
    lev_validate_options vo;
    lev_validate_options_default(&vo);
    vo.soc0_source = LEV_SOC0_GIVEN; /* every combination from the same SOC */
    vo.soc0 = j->val.soc0;
    vo.run.battery_temp0_C = j->temp0_C;
    vo.run.band_speed_mps = j->run_opts.band_speed_mps;
    vo.run.band_time_s = j->run_opts.band_time_s;
    double best = INFINITY;
    for (size_t k = 0; k < nk; k++) {
        double x[LEV_PARAMS_MAX];
        lev_grid_point(&ps, k, x);
        lev_validation val;
        int st = lev_param_apply(&j->veh, &ps, x, &v, &err);
        if (!st)
            st = lev_model_init(m, &v, &err);
        if (!st)
            st = lev_validate(m, &j->trip, &vo, steps, &val, &err);
        if (st) {
            char combo[256];
            int len = snprintf(combo, sizeof combo, "%s = %g", ps.p[0].key, x[0]);
            if (ps.n == 2 && len > 0 && (size_t)len < sizeof combo)
                snprintf(combo + len, sizeof combo - (size_t)len, ", %s = %g",
                         ps.p[1].key, x[1]);
            fprintf(stderr, "levsim %s: %s: %s\n", cmd, combo, err.message);
            rc = EXIT_INPUT;
            goto done;
        }
        double *soc = g->soc + k * g->n;
        for (size_t i = 0; i < g->n; i++)
            soc[i] = steps[i].soc;
        g->final_error[k] = val.soc_final_error;
        sens_errors(&j->trip, &val, soc, &g->rms_error[k], &g->reg_rms_error[k]);
        if (g->reg_rms_error[k] < best) {
            best = g->reg_rms_error[k];
            g->best = (int)k;
        }
    }
    j->have_sens = 1;
done:
    free(m);
    free(steps);
    return rc;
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
    in->eco_time_budget = j->eco_time_budget;
    in->soc0 = j->run_opts.soc0;
    if (j->have_trip) {
        in->trip = &j->trip;
        in->val = &j->val;
        in->trip_steps = j->trip_steps;
        in->sens = j->have_sens ? &j->sens : NULL;
        if (j->trip_mode) /* titles name the trip */
            in->cyc = &j->trip.cycle;
    }
    in->trip_why = j->trip_why[0] ? j->trip_why : NULL;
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
    free(j->sens.soc);
    free(j->trip_steps);
    j->sens.soc = NULL;
    j->trip_steps = NULL;
    lev_trip_free(&j->trip);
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
