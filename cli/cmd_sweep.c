/* levsim sweep: a grid of vehicle parameters over many logged trips (the
 * sensitivity analysis of thesis 4.3), every combination x trip in
 * parallel threads, and the combination that fits all trips best. */
#include "validate_common.h"
#include "log_cli.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char SWEEP_HELP[] =
    "usage: levsim sweep --param KEY=VALUES [--param ...] [options] LOG...\n"
    "\n"
    "Simulates every combination of the given vehicle parameter values on every\n"
    "logged trip (each from its initial SOC, as levsim validate), writes the\n"
    "error of every combination on every trip, and names the combination that\n"
    "fits all trips together best: the smallest aggregate (--aggregate) of the\n"
    "per-trip error (--metric).  Runs in parallel threads, with a progress\n"
    "display on a terminal (docs/validation.md).\n"
    "\n"
    "grid:\n"
    "  --param KEY=VALUES   a vehicle key as in --set (section.key), with a list\n"
    "                       V1,V2,... or a range LO:HI:N (N values); repeatable,\n"
    "                       the first varies slowest.  KEY.scale multiplies a\n"
    "                       table (battery.r_ohm.scale, motor.eff.scale, ...),\n"
    "                       KEY.loss_scale scales an efficiency's losses\n"
    "                       (motor.eff.loss_scale, inverter.eff.loss_scale, ...)\n"
    "  --thesis-grid        the thesis's grid: vehicle.rolling_coef=0.002,0.004,\n"
    "                       0.006,0.008 and aux.power_W=130,200,250,300\n"
    "  --metric NAME        soc-final (final SOC error, % points; default when\n"
    "                       the logs have SOC), dsoc (delta-SOC error, %),\n"
    "                       soc-rms (% points), energy (battery energy error, %;\n"
    "                       default when they have current and voltage but no\n"
    "                       SOC), current-rms (A)\n"
    "  --aggregate A        rms (default), mean (of the absolute errors) or max\n"
    "\n" VC_TRIP_HELP
    "outputs:\n"
    "  --out FILE           the table of every combination x trip (CSV)\n"
    "  --matrix             print one column per trip even for many trips\n"
    "  --quiet              print only the best combination\n"
    "  --help               this text\n"
    "\n"
    "Exit status: 0 ok; 1 usage (a bad --param: unknown key, no values, a\n"
    "value out of range); 2 a log that cannot be used (reported; the others\n"
    "still run) or no usable trip; 4 output error.\n";

static int write_csv(const char *path, const lev_sweep *s,
                     const lev_trip *trips)
{
    cli_out o;
    if (cli_out_open(&o, path))
        return -1;
    FILE *f = o.f;
    fputs("combination", f);
    for (int k = 0; k < s->params->n; k++)
        fprintf(f, ",%s", s->params->p[k].key);
    fprintf(f, ",trip,%s,status\n", lev_metric_name(s->opt.metric));
    for (size_t c = 0; c < s->ncombo; c++) {
        double x[LEV_PARAMS_MAX];
        lev_grid_point(s->params, c, x);
        for (size_t t = 0; t < s->ntrips; t++) {
            if (s->use && !s->use[t])
                continue;
            size_t cell = c * s->ntrips + t;
            fprintf(f, "%zu", c + 1);
            for (int k = 0; k < s->params->n; k++)
                fprintf(f, ",%.10g", x[k]);
            fprintf(f, ",%s,", trips[t].name);
            cli_csv_num(f, s->value[cell]);
            fprintf(f, ",%s\n", s->status[cell] ? lev_status_name(s->status[cell])
                                                : "ok");
        }
    }
    return cli_out_close(&o);
}

enum { PT_SET_ONLY = 1, PT_VARYING_ONLY = 2 };

/* The parameters of a point; PT_SET_ONLY: only those --set takes (the
 * scales are not vehicle keys); PT_VARYING_ONLY: only those with more
 * than one value. */
static void print_point(FILE *f, const lev_param_set *p, const double *x,
                        const char *sep, const char *prefix, int mode)
{
    int first = 1;
    for (int k = 0; k < p->n; k++) {
        if ((mode & PT_SET_ONLY) && p->p[k].op != LEV_PARAM_SET)
            continue;
        if ((mode & PT_VARYING_ONLY) && p->p[k].nvalues < 2)
            continue;
        fprintf(f, "%s%s%s=%.10g", first ? "" : sep, prefix, p->p[k].key, x[k]);
        first = 0;
    }
}

int cmd_sweep(int argc, char **argv)
{
    static vc_cli c;
    static cli_list params;
    params.n = 0;
    const char *out = NULL, *metric_name = NULL, *agg_name = NULL;
    int quiet = 0, thesis = 0, matrix = 0;
    const cli_option extra[] = {{"--param", CLI_LIST, &params},
                                {"--thesis-grid", CLI_FLAG, &thesis},
                                {"--metric", CLI_STRING, &metric_name},
                                {"--aggregate", CLI_STRING, &agg_name},
                                {"--out", CLI_STRING, &out},
                                {"--matrix", CLI_FLAG, &matrix},
                                {"--quiet", CLI_FLAG, &quiet},
                                {NULL, 0, NULL}};
    int pr = vc_cli_parse("sweep", argc, argv, extra, SWEEP_HELP, &c);
    if (pr)
        return pr > 0 ? EXIT_OK_ : EXIT_USAGE;
    if (vc_cli_plan(&c, (const char *const[]){out}, 1))
        return EXIT_OUTPUT;
    if (c.logs.n == 0) {
        fputs("levsim sweep: no log given: levsim sweep --param KEY=VALUES "
              "LOG... (see levsim sweep --help)\n",
              stderr);
        return EXIT_USAGE;
    }
    if (params.n == 0 && !thesis) {
        fputs("levsim sweep: no parameter to sweep: --param KEY=VALUES or "
              "--thesis-grid\n",
              stderr);
        return EXIT_USAGE;
    }
    static lev_vehicle veh; /* 150 KB: not on the stack */
    lev_log_mapping map;
    lev_trip_options to;
    lev_calib_options co;
    lev_calib_options_default(&co);
    int rc = vc_cli_setup("sweep", &c, &veh, &map, &to, &co.validate);
    if (rc)
        return rc;
    lev_error err;
    lev_error_clear(&err);
    int metric_given = metric_name != NULL;
    if ((metric_name && lev_metric_parse(metric_name, &co.metric, &err)) ||
        (agg_name && lev_aggregate_parse(agg_name, &co.aggregate, &err))) {
        fprintf(stderr, "levsim sweep: %s: %s\n",
                metric_name && !strcmp(err.field, "metric") ? "--metric"
                                                            : "--aggregate",
                err.message);
        return EXIT_USAGE;
    }
    static lev_param_set ps;
    memset(&ps, 0, sizeof ps);
    if (thesis) {
        const char *grid[] = {"vehicle.rolling_coef=0.002,0.004,0.006,0.008",
                              "aux.power_W=130,200,250,300"};
        for (int k = 0; k < 2; k++)
            if (lev_param_add_grid(&ps, grid[k], &veh, "--thesis-grid", &err)) {
                vc_print_error("sweep", &err, LEV_E_INVALID);
                return EXIT_USAGE;
            }
    }
    for (int i = 0; i < params.n; i++)
        if (lev_param_add_grid(&ps, params.item[i], &veh, "--param", &err)) {
            vc_print_error("sweep", &err, LEV_E_INVALID);
            return EXIT_USAGE;
        }

    int nthreads = vc_threads(c.threads);
    size_t n = (size_t)c.logs.n;
    lev_trip *trips = calloc(n, sizeof *trips);
    int *load_st = calloc(n, sizeof *load_st);
    unsigned char *use = calloc(n, 1);
    double *vals = calloc(n, sizeof *vals), *work = calloc(n, sizeof *work);
    size_t gsize = lev_grid_size(&ps);
    double *obj = calloc(gsize, sizeof *obj);
    lev_sweep s;
    memset(&s, 0, sizeof s);
    if (!trips || !load_st || !use || !vals || !work || !obj) {
        fputs("levsim sweep: out of memory\n", stderr);
        rc = EXIT_INPUT;
        goto done;
    }
    size_t loaded = vc_cli_load("sweep", c.logs.item, n, &map, &to, nthreads,
                                trips, load_st);
    if (!metric_given && loaded) {
        /* soc-final, unless the logs have current and voltage and no SOC */
        int soc = 0, power = 0;
        for (size_t i = 0; i < n; i++)
            if (!load_st[i]) {
                soc += trips[i].soc != NULL;
                power += trips[i].current_A && trips[i].voltage_V;
            }
        if (!soc && power)
            co.metric = LEV_METRIC_ENERGY;
    }
    int need_soc = co.metric <= LEV_METRIC_SOC_RMS;
    size_t nuse = 0, failed = n - loaded;
    for (size_t i = 0; i < n; i++) {
        if (load_st[i])
            continue;
        const lev_trip *t = &trips[i];
        if (need_soc && !t->soc) {
            fprintf(stderr, "levsim sweep: %s: the log has no SOC: the metric "
                            "%s compares the simulated SOC with a measured "
                            "one (map a SOC column, or use --metric energy on "
                            "logs with current and voltage); trip left out\n",
                    t->file, lev_metric_name(co.metric));
            failed++;
            continue;
        }
        if (!need_soc && !(t->current_A && t->voltage_V)) {
            fprintf(stderr, "levsim sweep: %s: the log has no battery %s: the "
                            "metric %s needs current and voltage; trip left "
                            "out\n",
                    t->file, t->current_A ? "voltage" : "current",
                    lev_metric_name(co.metric));
            failed++;
            continue;
        }
        use[i] = 1;
        nuse++;
    }
    if (!nuse) {
        fprintf(stderr, "levsim sweep: no trip can be used (%zu given, all "
                        "failed)\n", n);
        rc = EXIT_INPUT;
        goto done;
    }
    s.base = &veh;
    s.params = &ps;
    s.trips = trips;
    s.ntrips = n;
    s.use = use;
    s.opt = co;
    if (lev_sweep_run(&s, nthreads, vc_progress, "sweep", NULL)) {
        fputs("levsim sweep: out of memory\n", stderr);
        rc = EXIT_INPUT;
        goto done;
    }

    /* the objective of every combination, complete ones only */
    size_t best = (size_t)-1, incomplete = 0;
    for (size_t k = 0; k < gsize; k++) {
        int complete = 1;
        for (size_t i = 0; i < n; i++) {
            vals[i] = use[i] ? s.value[k * n + i] : NAN;
            if (use[i] && s.status[k * n + i])
                complete = 0;
        }
        obj[k] = complete ? lev_aggregate_values(vals, n, co.aggregate) : NAN;
        if (!complete)
            incomplete++;
        if (complete && (best == (size_t)-1 || obj[k] < obj[best]))
            best = k;
    }
    const char *unit = lev_metric_unit(co.metric);
    const char *mname = lev_metric_name(co.metric);
    const char *aname = lev_aggregate_name(co.aggregate);
    int per_trip = matrix || nuse <= 8;
    if (!quiet) {
        char desc[400];
        vc_cli_describe(desc, sizeof desc, &to);
        printf("levsim sweep: vehicle '%s', %zu combination%s x %zu trip%s = "
               "%zu runs (%s)\n",
               veh.name, gsize, gsize == 1 ? "" : "s", nuse,
               nuse == 1 ? "" : "s", gsize * nuse, desc);
        printf("metric %s (%s, simulated - measured), objective: %s over the "
               "trips\n",
               mname, unit, aname);
        printf("ran %zu steps in %.3f s on %d thread%s: %.2f M steps/s\n\n",
               s.steps_run, s.seconds, s.threads_used,
               s.threads_used == 1 ? "" : "s",
               s.seconds > 0.0 ? (double)s.steps_run / s.seconds / 1e6 : 0.0);
        printf("%5s", "#");
        for (int k = 0; k < ps.n; k++)
            printf(" %*s", (int)(strlen(ps.p[k].key) > 12 ? strlen(ps.p[k].key) : 12),
                   ps.p[k].key);
        printf(" %9s %9s %9s", aname, "mean", "worst");
        for (size_t i = 0; per_trip && i < n; i++)
            if (use[i])
                printf(" %14.14s", trips[i].name);
        putchar('\n');
        for (size_t k = 0; k < gsize; k++) {
            double x[LEV_PARAMS_MAX];
            lev_grid_point(&ps, k, x);
            printf("%5zu", k + 1);
            for (int j = 0; j < ps.n; j++)
                printf(" %*.6g",
                       (int)(strlen(ps.p[j].key) > 12 ? strlen(ps.p[j].key) : 12),
                       x[j]);
            for (size_t i = 0; i < n; i++)
                vals[i] = use[i] ? s.value[k * n + i] : NAN;
            lev_error_stats st;
            lev_error_stats_compute(vals, n, work, &st, NULL);
            vc_num(stdout, 10, 3, 0, obj[k]);
            vc_num(stdout, 10, 3, 1, st.mean);
            vc_num(stdout, 10, 3, 1, st.worst);
            for (size_t i = 0; per_trip && i < n; i++)
                if (use[i])
                    vc_num(stdout, 15, 3, 1, s.value[k * n + i]);
            printf("%s\n", k == best ? "  <- best" : isfinite(obj[k]) ? "" :
                   "  (a trip failed)");
        }
        /* two parameters with several values: the objective as a table */
        int var[LEV_PARAMS_MAX], nvar = 0;
        size_t stride[LEV_PARAMS_MAX], acc = 1;
        for (int k = ps.n - 1; k >= 0; k--) {
            stride[k] = acc;
            acc *= ps.p[k].nvalues;
        }
        for (int k = 0; k < ps.n; k++)
            if (ps.p[k].nvalues > 1)
                var[nvar++] = k;
        if (nvar == 2) {
            const lev_param *a = &ps.p[var[0]], *b = &ps.p[var[1]];
            /* one trip: its signed error, as the thesis's figures show it */
            if (nuse == 1)
                printf("\n%s (%s, simulated - measured) by %s (rows) and %s "
                       "(columns):\n%14s", mname, unit, a->key, b->key, "");
            else
                printf("\n%s (%s) by %s (rows) and %s (columns):\n%14s",
                       aname, unit, a->key, b->key, "");
            for (size_t j = 0; j < b->nvalues; j++)
                printf(" %9.6g", b->values[j]);
            putchar('\n');
            for (size_t i = 0; i < a->nvalues; i++) {
                printf("%14.6g", a->values[i]);
                for (size_t j = 0; j < b->nvalues; j++) {
                    size_t k = i * stride[var[0]] + j * stride[var[1]];
                    double val = obj[k];
                    for (size_t t = 0; nuse == 1 && t < n; t++)
                        if (use[t])
                            val = s.value[k * n + t];
                    vc_num(stdout, 10, 3, nuse == 1, val);
                }
                putchar('\n');
            }
        }
        if (nuse > 1) {
            printf("\nbest combination per trip:\n");
            for (size_t i = 0; i < n; i++) {
                if (!use[i])
                    continue;
                size_t bk = (size_t)-1;
                for (size_t k = 0; k < gsize; k++) {
                    double e = fabs(s.value[k * n + i]);
                    if (isfinite(e) && (bk == (size_t)-1 ||
                                        e < fabs(s.value[bk * n + i])))
                        bk = k;
                }
                printf("  %-20.20s ", trips[i].name);
                if (bk == (size_t)-1) {
                    printf("every combination failed: %s\n",
                           s.trip_err[i].message);
                    continue;
                }
                double x[LEV_PARAMS_MAX];
                lev_grid_point(&ps, bk, x);
                print_point(stdout, &ps, x, " ", "", PT_VARYING_ONLY);
                printf("  ");
                vc_num(stdout, 0, 3, 1, s.value[bk * n + i]);
                printf(" %s\n", unit);
            }
        }
        putchar('\n');
    }
    for (size_t i = 0; i < n; i++)
        if (use[i] && s.trip_err[i].message[0])
            fprintf(stderr, "levsim sweep: %s (combinations where this trip "
                            "failed are left out of the best)\n",
                    s.trip_err[i].message);
    if (s.combo_err.message[0])
        fprintf(stderr, "levsim sweep: a combination was refused: %s\n",
                s.combo_err.message);
    if (best == (size_t)-1) {
        fprintf(stderr, "levsim sweep: no combination ran on every trip\n");
        rc = EXIT_INPUT;
    } else {
        double x[LEV_PARAMS_MAX];
        lev_grid_point(&ps, best, x);
        for (size_t i = 0; i < n; i++)
            vals[i] = use[i] ? s.value[best * n + i] : NAN;
        lev_error_stats st;
        lev_error_stats_compute(vals, n, work, &st, NULL);
        printf("best combination over %zu trip%s: ", nuse, nuse == 1 ? "" : "s");
        print_point(stdout, &ps, x, " ", "", 0);
        printf("\n  %s %.4g %s (mean %+.4g, median %+.4g, worst %+.4g on %s)\n",
               aname, obj[best], unit, st.mean, st.median, st.worst,
               trips[st.worst_index].name);
        int scales = 0;
        for (int k = 0; k < ps.n; k++)
            scales += ps.p[k].op != LEV_PARAM_SET;
        if (scales < ps.n) {
            printf("  ");
            print_point(stdout, &ps, x, " ", "--set ", PT_SET_ONLY);
            printf("%s\n", scales ? " (the scales are not vehicle keys: apply "
                                    "them with levsim fit --vehicle-out)" : "");
        }
        if (incomplete)
            printf("  (%zu combination%s left out: a trip failed on %s)\n",
                   incomplete, incomplete == 1 ? "" : "s",
                   incomplete == 1 ? "it" : "them");
    }
    if (out && write_csv(out, &s, trips))
        rc = EXIT_OUTPUT;
    if (!rc && failed) {
        fprintf(stderr, "levsim sweep: %zu of %zu trips could not be used; the "
                        "others are reported above\n", failed, n);
        rc = EXIT_INPUT;
    }

done:
    lev_sweep_free(&s);
    for (size_t i = 0; trips && i < n; i++)
        lev_trip_free(&trips[i]);
    free(trips);
    free(load_st);
    free(use);
    free(vals);
    free(work);
    free(obj);
    return rc;
}
