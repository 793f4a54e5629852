/* levsim fit: calibrate vehicle parameters on some logged trips by bounded
 * Nelder-Mead and report the error on the held-out ones. */
#include "validate_common.h"
#include "log_cli.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char FIT_HELP[] =
    "usage: levsim fit --param KEY=LO:HI [--param ...] (--test LOG... |\n"
    "                  --test-fraction F) [options] LOG...\n"
    "\n"
    "Fits vehicle parameters within bounds so that the simulation matches the\n"
    "training trips (the smallest aggregate of the per-trip error: bounded\n"
    "Nelder-Mead), then reports the error on the held-out test trips, which\n"
    "the fit never saw, before and after.  A fit judged on its own training\n"
    "trips only proves nothing, so held-out trips are required\n"
    "(docs/validation.md).\n"
    "\n"
    "fit:\n"
    "  --param KEY=LO:HI[@START]  a vehicle key (section.key as in --set, or\n"
    "                       KEY.scale / KEY.loss_scale as in levsim sweep) and\n"
    "                       its bounds; the fit starts from START, else from the\n"
    "                       vehicle's value when it is inside (1 for scales),\n"
    "                       else from the middle; repeatable\n"
    "  --metric NAME        soc-final (default when the logs have SOC), dsoc,\n"
    "                       soc-rms, energy (default when they have current and\n"
    "                       voltage but no SOC), current-rms\n"
    "  --aggregate A        rms (default), mean or max over the trips\n"
    "  --max-evals N        objective evaluations at most; default 200 per\n"
    "                       parameter (per start)\n"
    "  --starts N           N independent starts: the given one, then N - 1\n"
    "                       points of a Halton sequence over the bounds; the\n"
    "                       best fit wins (a local fit can stop in a poor\n"
    "                       corner); default 1\n"
    "split by trip:\n"
    "  --train LOG          a training trip (repeatable; the LOG arguments are\n"
    "                       training trips when --test is given)\n"
    "  --test LOG           a held-out trip (repeatable)\n"
    "  --test-fraction F    or: hold out round(F n) of the LOG arguments, drawn\n"
    "                       reproducibly from --seed\n"
    "  --split KIND         with --test-fraction: random (default, the draw) or\n"
    "                       block: the last round(F n) LOG arguments in the\n"
    "                       order given, so that the model is judged on trips\n"
    "                       that follow its training ones, not among them\n"
    "  --seed N             the draw's seed; default 1\n"
    "\n" VC_TRIP_HELP
    "outputs:\n"
    "  --out FILE           per trip: role, error before and after (CSV)\n"
    "  --vehicle-out FILE   the calibrated vehicle as a vehicle file\n"
    "  --quiet              print only the fitted values and the errors\n"
    "  --help               this text\n"
    "\n"
    "Exit status: 0 ok; 1 usage (a bad --param, no held-out trips); 2 a log\n"
    "that cannot be used (reported; the fit runs on the others), no trip left\n"
    "to train or test on, or a fit that found no usable point; 4 output error.\n";

enum { ROLE_TRAIN = 0, ROLE_TEST = 1 };

static void stats_line(FILE *f, const char *what, size_t count, const double *x,
                       size_t n, double *work, int agg)
{
    lev_error_stats s;
    lev_error_stats_compute(x, n, work, &s, NULL);
    fprintf(f, "  %-8s %3zu trips %-7s", what, count, "");
    vc_num(f, 9, 3, 0, lev_aggregate_values(x, n, agg));
    vc_num(f, 9, 3, 1, s.mean);
    vc_num(f, 9, 3, 1, s.median);
    vc_num(f, 9, 3, 1, s.worst);
    fputc('\n', f);
}

/* The evaluations so far, on a terminal. */
static void show_eval(void *ctx, size_t evals, double best)
{
    (void)ctx;
    fprintf(stderr, "\rfit: %zu evaluations, best %.6g   ", evals, best);
    fflush(stderr);
}

int cmd_fit(int argc, char **argv)
{
    static vc_cli c;
    static cli_list params, train_l, test_l;
    params.n = train_l.n = test_l.n = 0;
    const char *out = NULL, *vehicle_out = NULL, *metric_name = NULL,
               *agg_name = NULL, *split = NULL;
    double fraction = NAN, seed = 1.0, max_evals = 0.0, starts = 1.0;
    int quiet = 0;
    const cli_option extra[] = {{"--param", CLI_LIST, &params},
                                {"--metric", CLI_STRING, &metric_name},
                                {"--aggregate", CLI_STRING, &agg_name},
                                {"--max-evals", CLI_NUMBER, &max_evals},
                                {"--starts", CLI_NUMBER, &starts},
                                {"--train", CLI_LIST, &train_l},
                                {"--test", CLI_LIST, &test_l},
                                {"--test-fraction", CLI_NUMBER, &fraction},
                                {"--seed", CLI_NUMBER, &seed},
                                {"--split", CLI_STRING, &split},
                                {"--out", CLI_STRING, &out},
                                {"--vehicle-out", CLI_STRING, &vehicle_out},
                                {"--quiet", CLI_FLAG, &quiet},
                                {NULL, 0, NULL}};
    int pr = vc_cli_parse("fit", argc, argv, extra, FIT_HELP, &c);
    if (pr)
        return pr > 0 ? EXIT_OK_ : EXIT_USAGE;
    {
        const char *outs[] = {out, vehicle_out};
        if (vc_cli_plan(&c, outs, 2))
            return EXIT_OUTPUT;
    }
    if (params.n == 0) {
        fputs("levsim fit: no parameter to fit: --param KEY=LO:HI (see levsim "
              "fit --help)\n",
              stderr);
        return EXIT_USAGE;
    }
    if (test_l.n && isfinite(fraction)) {
        fputs("levsim fit: give the held-out trips either with --test or with "
              "--test-fraction, not both\n",
              stderr);
        return EXIT_USAGE;
    }
    if (!test_l.n && !isfinite(fraction)) {
        fputs("levsim fit: no held-out trips: a fit reported on its own "
              "training trips does not count; give --test LOG (repeatable) or "
              "--test-fraction F\n",
              stderr);
        return EXIT_USAGE;
    }
    int block = 0;
    if (split) {
        if (strcmp(split, "block") == 0)
            block = 1;
        else if (strcmp(split, "random") != 0) {
            fprintf(stderr, "levsim fit: --split %s: random or block\n", split);
            return EXIT_USAGE;
        }
        if (!isfinite(fraction)) {
            fputs("levsim fit: --split goes with --test-fraction\n", stderr);
            return EXIT_USAGE;
        }
    }
    if (!(starts >= 1.0 && starts <= 1000.0 && starts == floor(starts))) {
        fputs("levsim fit: --starts must be a whole number from 1 to 1000\n",
              stderr);
        return EXIT_USAGE;
    }
    if (max_evals < 0.0 || max_evals > 1e7 || max_evals != floor(max_evals) ||
        seed < 0.0 || seed != floor(seed) || seed > 1.8e19) {
        fputs("levsim fit: --max-evals and --seed must be whole numbers >= 0\n",
              stderr);
        return EXIT_USAGE;
    }
    static lev_vehicle veh; /* 150 KB: not on the stack */
    lev_log_mapping map;
    lev_trip_options to;
    lev_calib_options co;
    lev_calib_options_default(&co);
    int rc = vc_cli_setup("fit", &c, &veh, &map, &to, &co.validate);
    if (rc)
        return rc;
    lev_error err;
    lev_error_clear(&err);
    int metric_given = metric_name != NULL;
    if ((metric_name && lev_metric_parse(metric_name, &co.metric, &err)) ||
        (agg_name && lev_aggregate_parse(agg_name, &co.aggregate, &err))) {
        vc_print_error("fit", &err, LEV_E_UNKNOWN);
        return EXIT_USAGE;
    }
    static lev_param_set ps;
    memset(&ps, 0, sizeof ps);
    for (int i = 0; i < params.n; i++)
        if (lev_param_add_bounds(&ps, params.item[i], &veh, "--param", &err)) {
            vc_print_error("fit", &err, LEV_E_INVALID);
            return EXIT_USAGE;
        }

    /* the trips and their roles */
    size_t n = (size_t)(train_l.n + test_l.n + c.logs.n);
    char **paths = calloc(n ? n : 1, sizeof *paths);
    int *role = calloc(n ? n : 1, sizeof *role);
    unsigned char *drawn = calloc(c.logs.n ? (size_t)c.logs.n : 1, 1);
    if (!paths || !role || !drawn) {
        fputs("levsim fit: out of memory\n", stderr);
        free(paths);
        free(role);
        free(drawn);
        return EXIT_INPUT;
    }
    size_t k = 0;
    for (int i = 0; i < train_l.n; i++, k++) {
        paths[k] = train_l.item[i];
        role[k] = ROLE_TRAIN;
    }
    if (!test_l.n &&
        (block ? lev_split_trips_block((size_t)c.logs.n, fraction, drawn, &err)
               : lev_split_trips((size_t)c.logs.n, fraction,
                                 (unsigned long long)seed, drawn, &err))) {
        fprintf(stderr, "levsim fit: --test-fraction: %s\n", err.message);
        free(paths);
        free(role);
        free(drawn);
        return EXIT_USAGE;
    }
    for (int i = 0; i < c.logs.n; i++, k++) {
        paths[k] = c.logs.item[i];
        role[k] = drawn[i] ? ROLE_TEST : ROLE_TRAIN;
    }
    for (int i = 0; i < test_l.n; i++, k++) {
        paths[k] = test_l.item[i];
        role[k] = ROLE_TEST;
    }
    free(drawn);

    int nthreads = vc_threads(c.threads);
    lev_batch_fit fit;
    memset(&fit, 0, sizeof fit);
    lev_trip *trips = calloc(n, sizeof *trips);
    int *load_st = calloc(n, sizeof *load_st);
    unsigned char *use = calloc(n, 1), *train = calloc(n, 1);
    lev_trip_result *res0 = calloc(n, sizeof *res0), *res1 = calloc(n, sizeof *res1);
    double *vals = calloc(n, sizeof *vals), *work = calloc(n, sizeof *work);
    lev_model *model = malloc(sizeof *model);
    if (!trips || !load_st || !use || !train || !res0 || !res1 || !vals ||
        !work || !model) {
        fputs("levsim fit: out of memory\n", stderr);
        rc = EXIT_INPUT;
        goto done;
    }
    size_t loaded =
        vc_cli_load("fit", paths, n, &map, &to, nthreads, trips, load_st);
    size_t failed = n - loaded;
    if (!metric_given && loaded) {
        int soc = 0, power = 0;
        for (size_t i = 0; i < n; i++)
            if (!load_st[i]) {
                soc += trips[i].soc != NULL;
                power += trips[i].current_A && trips[i].voltage_V;
            }
        if (!soc && power)
            co.metric = LEV_METRIC_ENERGY;
    }
    double x0[LEV_PARAMS_MAX];
    for (int j = 0; j < ps.n; j++)
        x0[j] = ps.p[j].start;
    static lev_vehicle v0; /* 150 KB: not on the stack */
    if (lev_param_apply(&veh, &ps, x0, &v0, &err) ||
        lev_model_init(model, &v0, &err)) {
        fprintf(stderr, "levsim fit: the start point is refused: %s\n",
                err.message);
        rc = EXIT_USAGE;
        goto done;
    }
    /* every trip at the start: those that cannot give the metric are out */
    for (size_t i = 0; i < n; i++)
        use[i] = load_st[i] == LEV_OK;
    lev_trips_run(model, trips, n, use, &co, nthreads, res0, NULL, NULL, NULL);
    size_t ntrain = 0, ntest = 0;
    for (size_t i = 0; i < n; i++) {
        if (!use[i])
            continue;
        if (res0[i].status) {
            vc_print_error("fit", &res0[i].err, res0[i].status);
            fprintf(stderr, "levsim fit: %s left out of the %s trips\n",
                    trips[i].name, role[i] == ROLE_TEST ? "test" : "training");
            use[i] = 0;
            failed++;
            continue;
        }
        train[i] = role[i] == ROLE_TRAIN;
        ntrain += role[i] == ROLE_TRAIN;
        ntest += role[i] == ROLE_TEST;
    }
    if (!ntrain || !ntest) {
        fprintf(stderr, "levsim fit: no %s trip left%s\n",
                !ntrain ? "training" : "test",
                !ntrain ? "" : ": a fit reported on its own training trips "
                                "does not count");
        rc = EXIT_INPUT;
        goto done;
    }

    fit.base = &veh;
    fit.params = &ps;
    fit.trips = trips;
    fit.ntrips = n;
    fit.use = train;
    fit.opt = co;
    fit.nthreads = nthreads;
    int progress = isatty(STDERR_FILENO), st0;
    if (progress)
        fit.on_eval = show_eval;
    if ((st0 = lev_batch_fit_init(&fit, &err))) {
        vc_print_error("fit", &err, st0);
        rc = EXIT_INPUT;
        goto done;
    }
    lev_nm_options nmo;
    lev_nm_options_default(&nmo);
    nmo.max_evals = (int)max_evals;
    nmo.starts = (int)starts;
    lev_fit_result fr;
    double t0 = lev_clock_s();
    int st = lev_fit_nelder_mead(&ps, lev_batch_fit_objective, &fit, &nmo, &fr,
                                 &err);
    double secs = lev_clock_s() - t0;
    if (progress)
        fprintf(stderr, "\r%70s\r", "");
    if (st) {
        vc_print_error("fit", &err, st);
        rc = EXIT_INPUT;
        goto done;
    }
    /* a parameter the objective does not depend on (aux.power_W while a
     * logged aux replaces it, say): its "fitted" value is only its start.
     * Probe each at its two bounds, the others at the fitted point. */
    int flat[LEV_PARAMS_MAX] = {0};
    {
        double f0, flo, fhi, x[LEV_PARAMS_MAX];
        lev_error pe;
        memcpy(x, fr.x, sizeof(double) * (size_t)ps.n);
        if (lev_batch_fit_objective(&fit, x, &f0, &pe) == LEV_OK && isfinite(f0))
            for (int j = 0; j < ps.n; j++) {
                x[j] = ps.p[j].lo;
                int a = lev_batch_fit_objective(&fit, x, &flo, &pe);
                x[j] = ps.p[j].hi;
                int b = lev_batch_fit_objective(&fit, x, &fhi, &pe);
                x[j] = fr.x[j];
                double tol = 1e-12 * (1.0 + fabs(f0));
                flat[j] = a == LEV_OK && b == LEV_OK && fabs(flo - f0) <= tol &&
                          fabs(fhi - f0) <= tol;
            }
    }
    static lev_vehicle v1; /* 150 KB: not on the stack */
    if (lev_param_apply(&veh, &ps, fr.x, &v1, &err) ||
        lev_model_init(model, &v1, &err)) {
        vc_print_error("fit", &err, LEV_E_INVALID);
        rc = EXIT_INPUT;
        goto done;
    }
    lev_trips_run(model, trips, n, use, &co, nthreads, res1, NULL, NULL, NULL);

    const char *unit = lev_metric_unit(co.metric);
    const char *aname = lev_aggregate_name(co.aggregate);
    if (!quiet) {
        char desc[400];
        vc_cli_describe(desc, sizeof desc, &to);
        printf("levsim fit: vehicle '%s' (%s)\n", veh.name, desc);
        printf("metric %s (%s, simulated - measured), objective: %s over the "
               "%zu training trips; %zu held out\n",
               lev_metric_name(co.metric), unit, aname, ntrain, ntest);
        if (!test_l.n && block)
            printf("split: the last %zu of the %d LOG arguments held out, a "
                   "block (fraction %g)\n",
                   ntest, c.logs.n, fraction);
        else if (!test_l.n)
            printf("split: %zu of the %d LOG arguments held out (fraction %g, "
                   "seed %.0f)\n",
                   ntest, c.logs.n, fraction, seed);
        printf("Nelder-Mead: %d evaluations, %d iterations, %s (%d restart%s), "
               "%.2f s on %d thread%s, %zu steps\n",
               fr.evals, fr.iterations,
               fr.converged ? "converged" : "stopped at --max-evals",
               fr.restarts, fr.restarts == 1 ? "" : "s", secs, nthreads,
               nthreads == 1 ? "" : "s", fit.steps_run);
        if (nmo.starts > 1)
            printf("best of %d starts: %s\n", nmo.starts,
                   fr.best_start ? "a Halton point of the box"
                                 : "the given start");
        int any_bound = 0;
        for (int j = 0; j < ps.n; j++)
            any_bound |= fr.at_bound[j];
        if (any_bound && nmo.starts == 1)
            printf("a parameter ended on its bound: widen it, or try --starts N "
                   "(a local fit can stop at a bound it could leave)\n");
        putchar('\n');
    }
    printf("%-28s %12s %12s %12s %12s\n", "parameter", "low", "high", "start",
           "fitted");
    for (int j = 0; j < ps.n; j++)
        printf("%-28s %12.6g %12.6g %12.6g %12.6g%s\n", ps.p[j].key, ps.p[j].lo,
               ps.p[j].hi, fr.x_start[j], fr.x[j],
               flat[j] ? "  (no effect: the objective does not depend on "
                         "it, so this value means nothing; hold it with --set)"
               : fr.at_bound[j] ? "  (at a bound: a term may be missing)"
                                : "");
    if (!quiet) {
        printf("\n%-20s %-6s %9s %9s   (%s, %s)\n", "trip", "role", "before",
               "after", lev_metric_name(co.metric), unit);
        for (int pass = 0; pass < 2; pass++)
            for (size_t i = 0; i < n; i++) {
                if (!use[i] || role[i] != pass)
                    continue;
                printf("%-20.20s %-6s", trips[i].name,
                       role[i] == ROLE_TEST ? "test" : "train");
                vc_num(stdout, 10, 3, 1, res0[i].value);
                vc_num(stdout, 10, 3, 1, res1[i].value);
                if (res1[i].status)
                    printf("  failed: %s", res1[i].err.message);
                putchar('\n');
            }
    }
    printf("\n%-30s %9s %9s %9s %9s\n", "", aname, "mean", "median", "worst");
    for (int pass = 0; pass < 2; pass++) {
        for (int when = 0; when < 2; when++) {
            const lev_trip_result *r = when ? res1 : res0;
            for (size_t i = 0; i < n; i++)
                vals[i] = use[i] && role[i] == pass ? r[i].value : NAN;
            char what[32];
            snprintf(what, sizeof what, "%s", pass ? "test" : "train");
            printf("%s", when ? "  after " : "  before");
            stats_line(stdout, what, pass ? ntest : ntrain, vals, n, work,
                       co.aggregate);
        }
    }
    printf("held-out (test) %s error after the fit: %.4g %s over %zu trip%s\n",
           aname, lev_aggregate_values(vals, n, co.aggregate), unit, ntest,
           ntest == 1 ? "" : "s");
    int scales = 0;
    for (int j = 0; j < ps.n; j++)
        scales += ps.p[j].op != LEV_PARAM_SET;
    if (scales < ps.n) {
        printf("  as overrides:");
        for (int j = 0; j < ps.n; j++)
            if (ps.p[j].op == LEV_PARAM_SET)
                printf(" --set %s=%.10g", ps.p[j].key, fr.x[j]);
        putchar('\n');
    }
    if (scales)
        printf("  the scales are not vehicle keys: --vehicle-out FILE writes "
               "the calibrated vehicle\n");

    if (out) {
        cli_out o;
        if (cli_out_open(&o, out)) {
            rc = EXIT_OUTPUT;
        } else {
            fprintf(o.f, "trip,file,role,%s_before,%s_after,status\n",
                    lev_metric_name(co.metric), lev_metric_name(co.metric));
            for (size_t i = 0; i < n; i++) {
                fprintf(o.f, "%s,%s,%s,", load_st[i] ? "" : trips[i].name,
                        paths[i], role[i] == ROLE_TEST ? "test" : "train");
                if (use[i]) {
                    cli_csv_num(o.f, res0[i].value);
                    fputc(',', o.f);
                    cli_csv_num(o.f, res1[i].value);
                    fprintf(o.f, ",%s\n", res1[i].status ? "failed" : "ok");
                } else {
                    fputs(",,failed\n", o.f);
                }
            }
            if (cli_out_close(&o))
                rc = EXIT_OUTPUT;
        }
    }
    if (vehicle_out) {
        snprintf(v1.name, sizeof v1.name, "%.50s-fitted", veh.name);
        size_t need = lev_vehicle_format(&v1, NULL, 0) + 1;
        char *text = malloc(need);
        cli_out o;
        if (!text || cli_out_open(&o, vehicle_out)) {
            rc = EXIT_OUTPUT;
        } else {
            lev_vehicle_format(&v1, text, need);
            fprintf(o.f, "# levsim fit: ");
            for (int j = 0; j < ps.n; j++)
                fprintf(o.f, "%s%s=%.10g", j ? ", " : "", ps.p[j].key, fr.x[j]);
            fprintf(o.f, "\n%s", text);
            if (cli_out_close(&o))
                rc = EXIT_OUTPUT;
        }
        free(text);
    }
    if (!rc && failed) {
        fprintf(stderr, "levsim fit: %zu of %zu trips could not be used; the "
                        "fit ran on the others\n", failed, n);
        rc = EXIT_INPUT;
    }

done:
    lev_batch_fit_free(&fit);
    for (size_t i = 0; trips && i < n; i++)
        lev_trip_free(&trips[i]);
    free(trips);
    free(paths);
    free(role);
    free(load_st);
    free(use);
    free(train);
    free(res0);
    free(res1);
    free(vals);
    free(work);
    free(model);
    return rc;
}
