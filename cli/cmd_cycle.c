/* levsim cycle: statistics of speed profiles (thesis table 5.1 and the
 * usual kinematic parameters) and their micro-trips. */
#include "cli.h"
#include "levsim/cycle_stats.h"
#include "levsim/cycle_synth.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

static const char CYCLE_HELP[] =
    "usage: levsim cycle stats [options] CYCLE...\n"
    "       levsim cycle microtrips [options] CYCLE\n"
    "       levsim cycle synth [options] --out FILE TRIP...\n"
    "\n"
    "stats: the statistics of each cycle (built-in name or CSV file), one\n"
    "column per cycle, and with several cycles their median (as the first\n"
    "column of the thesis's table 5.1). The first rows are table 5.1's.\n"
    "microtrips: the stop-to-stop pieces of a cycle (sample ranges).\n"
    "synth: a representative cycle built from the micro-trips of the trips\n"
    "(cycles or CSV files) so that its statistics match their median (thesis\n"
    "section 5.1); prints the comparison, statistic by statistic.\n"
    "docs/cycles.md defines every statistic.\n"
    "\n"
    "options:\n"
    "  --stop-kmh V         below this speed a sample is idle; default 1\n"
    "  --accel-mps2 A       |acceleration| above this is accelerating or\n"
    "                       decelerating, below it cruising; default 0.1\n"
    "  --dt S               resample the cycles to this step; default 1\n"
    "  --json FILE          (stats) the statistics as JSON\n"
    "  --safd FILE          (stats, one cycle) the speed-acceleration frequency\n"
    "                       distribution as CSV: 5 km/h x 0.25 m/s2 cells\n"
    "  --out FILE           (synth) the cycle, as a time_s,speed_kmh CSV\n"
    "  --duration-s T       (synth) target duration; default the trips' median\n"
    "  --distance-km D      (synth) target distance instead\n"
    "  --target KEY=VALUE   (synth) a target of its own for one statistic, in\n"
    "                       the units printed (repeatable): max_speed_kmh,\n"
    "                       mean_speed_kmh, max_accel_mps2, mean_accel_mps2,\n"
    "                       max_decel_mps2, mean_decel_mps2 (< 0), distance_km,\n"
    "                       duration_s, idle_pct, rpa_mps2, pke_mps2; the others\n"
    "                       stay at the trips' median\n"
    "  --thesis-targets     (synth) the thesis's (section 5.1, table 5.1): max\n"
    "                       51 and mean 21 km/h, 1192 s, 11 % idle, the\n"
    "                       accelerations at the trips' median\n"
    "  --seed N             (synth) random seed; default 1 (same seed, same cycle)\n"
    "  --shape thesis|none  (synth) thesis: lower speeds first, the most dynamic\n"
    "                       micro-trips in the middle, higher speeds at the end\n"
    "                       (default); none: in the order drawn\n"
    "  --help               this text\n";

typedef struct {
    const char *label, *unit, *key;
    double scale;
    size_t offset; /* of a double in lev_cycle_stats, or (size_t)-1 */
} stat_row;

#define ROW(label, unit, key, scale, field)                                   \
    {label, unit, key, scale, offsetof(lev_cycle_stats, field)}

static const stat_row ROWS[] = {
    ROW("max speed", "km/h", "v_max_kmh", 3.6, v_max_mps),
    ROW("mean speed", "km/h", "v_mean_kmh", 3.6, v_mean_mps),
    ROW("max acceleration", "m/s2", "a_max_mps2", 1.0, a_max_mps2),
    ROW("mean acceleration", "m/s2", "a_mean_mps2", 1.0, a_mean_mps2),
    ROW("max deceleration", "m/s2", "d_max_mps2", 1.0, d_max_mps2),
    ROW("mean deceleration", "m/s2", "d_mean_mps2", 1.0, d_mean_mps2),
    ROW("distance", "km", "distance_km", 0.001, distance_m),
    ROW("duration", "s", "duration_s", 1.0, duration_s),
    ROW("idle time", "%", "idle_pct", 100.0, idle_share),
    ROW("mean running speed", "km/h", "v_mean_running_kmh", 3.6, v_mean_running_mps),
    ROW("stops per km", "1/km", "stops_per_km", 1.0, stops_per_km),
    ROW("RPA", "m/s2", "rpa_mps2", 1.0, rpa_mps2),
    ROW("PKE", "m/s2", "pke_mps2", 1.0, pke_mps2),
    ROW("95th pct of v*a+", "m2/s3", "va_pos_p95_m2ps3", 1.0, va_pos_p95_m2ps3),
    ROW("accelerating", "%", "accel_pct", 100.0, accel_share),
    ROW("decelerating", "%", "decel_pct", 100.0, decel_share),
    ROW("cruising", "%", "cruise_pct", 100.0, cruise_share),
};
#define NROWS (sizeof ROWS / sizeof *ROWS)

static double row_value(const lev_cycle_stats *s, const stat_row *r)
{
    double x;
    memcpy(&x, (const char *)s + r->offset, sizeof x);
    return x * r->scale;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *x, size_t n)
{
    qsort(x, n, sizeof *x, cmp_double);
    return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

static int write_safd(const char *path, const lev_cycle *c)
{
    enum { NV = 30, NA = 24 };
    const double dv = 5.0 / 3.6, da = 0.25;
    double hist[NV * NA];
    lev_error err;
    if (lev_cycle_safd(c, NV, dv, NA, da, hist, &err)) {
        fprintf(stderr, "levsim cycle: %s\n", err.message);
        return -1;
    }
    cli_out o;
    if (cli_out_open(&o, path))
        return -1;
    fputs("speed_from_kmh,speed_to_kmh,accel_from_mps2,accel_to_mps2,share\n", o.f);
    for (int i = 0; i < NV; i++)
        for (int k = 0; k < NA; k++)
            fprintf(o.f, "%g,%g,%g,%g,%.10g\n", i * 5.0, (i + 1) * 5.0,
                    (k - NA / 2) * da, (k + 1 - NA / 2) * da, hist[i * NA + k]);
    return cli_out_close(&o);
}

static int stats(char **names, int nnames,
                 const lev_stats_options *so, double dt, const char *json,
                 const char *safd)
{
    lev_cycle_stats *st = calloc((size_t)nnames, sizeof *st);
    char(*label)[64] = calloc((size_t)nnames, sizeof *label);
    double *col = malloc((size_t)nnames * sizeof *col);
    int rc = st && label && col ? EXIT_OK_ : EXIT_INPUT;
    for (int k = 0; k < nnames && rc == EXIT_OK_; k++) {
        lev_cycle c = {0};
        lev_error err;
        int e = cli_load_cycle(names[k], dt, &c, &err);
        if (!e)
            e = lev_cycle_stats_compute(&c, so, &st[k], &err);
        if (!e && safd && nnames == 1 && write_safd(safd, &c))
            rc = EXIT_OUTPUT;
        if (e) {
            fprintf(stderr, "levsim cycle stats: %s\n", err.message);
            rc = EXIT_INPUT;
        }
        snprintf(label[k], sizeof label[k], "%s", c.name);
        lev_cycle_free(&c);
    }
    if (rc == EXIT_INPUT)
        goto done;
    if (safd && nnames != 1)
        fprintf(stderr, "levsim cycle stats: --safd takes exactly one cycle; "
                        "not written\n");
    printf("cycle statistics (idle below %.2f km/h; accelerating above %.3f "
           "m/s2, decelerating below -%.3f m/s2)\n\n",
           so->stop_speed_mps * 3.6, so->accel_threshold_mps2,
           so->accel_threshold_mps2);
    printf("%-20s %-6s", "", "unit");
    if (nnames > 1)
        printf(" %12s", "median");
    for (int k = 0; k < nnames; k++)
        printf(" %12.12s", label[k]);
    putchar('\n');
    for (size_t r = 0; r < NROWS; r++) {
        printf("%-20s %-6s", ROWS[r].label, ROWS[r].unit);
        for (int k = 0; k < nnames; k++)
            col[k] = row_value(&st[k], &ROWS[r]);
        if (nnames > 1) {
            double *tmp = malloc((size_t)nnames * sizeof *tmp);
            if (tmp) {
                memcpy(tmp, col, (size_t)nnames * sizeof *tmp);
                printf(" %12.4g", median(tmp, (size_t)nnames));
                free(tmp);
            }
        }
        for (int k = 0; k < nnames; k++)
            printf(" %12.4g", col[k]);
        putchar('\n');
    }
    printf("%-20s %-6s", "stops", "");
    if (nnames > 1)
        printf(" %12s", "");
    for (int k = 0; k < nnames; k++)
        printf(" %12zu", st[k].stops);
    printf("\n%-20s %-6s", "micro-trips", "");
    if (nnames > 1)
        printf(" %12s", "");
    for (int k = 0; k < nnames; k++)
        printf(" %12zu", st[k].microtrips);
    putchar('\n');
    if (json) {
        cli_out o;
        if (cli_out_open(&o, json)) {
            rc = EXIT_OUTPUT;
            goto done;
        }
        fprintf(o.f, "{\n  \"stop_speed_kmh\": %.10g,\n  \"accel_threshold_mps2\": %.10g,\n"
                     "  \"cycles\": [\n",
                so->stop_speed_mps * 3.6, so->accel_threshold_mps2);
        for (int k = 0; k < nnames; k++) {
            fputs("    {\"name\": ", o.f);
            cli_json_string(o.f, label[k]);
            for (size_t r = 0; r < NROWS; r++)
                fprintf(o.f, ", \"%s\": %.10g", ROWS[r].key, row_value(&st[k], &ROWS[r]));
            fprintf(o.f, ", \"stops\": %zu, \"microtrips\": %zu}%s\n", st[k].stops,
                    st[k].microtrips, k + 1 < nnames ? "," : "");
        }
        fputs("  ]\n}\n", o.f);
        if (cli_out_close(&o))
            rc = EXIT_OUTPUT;
    }
done:
    free(st);
    free(label);
    free(col);
    return rc;
}

static int microtrips(const char *name, const lev_stats_options *so, double dt)
{
    lev_cycle c = {0};
    lev_error err;
    size_t count = 0;
    int e = cli_load_cycle(name, dt, &c, &err);
    if (!e)
        e = lev_cycle_microtrips(&c, so, NULL, NULL, 0, &count, &err);
    size_t *b = NULL, *en = NULL;
    if (!e && count) {
        b = malloc(count * sizeof *b);
        en = malloc(count * sizeof *en);
        if (!b || !en)
            e = LEV_E_NOMEM;
        else
            e = lev_cycle_microtrips(&c, so, b, en, count, &count, &err);
    }
    if (e) {
        fprintf(stderr, "levsim cycle microtrips: %s\n",
                err.message[0] ? err.message : lev_status_name(e));
    } else {
        printf("micro-trips of %s (idle below %.2f km/h): %zu\n", c.name,
               so->stop_speed_mps * 3.6, count);
        printf("%4s %10s %10s %10s %10s\n", "#", "start_s", "end_s", "km", "vmax_kmh");
        for (size_t k = 0; k < count; k++) {
            double d = 0.0, vm = 0.0;
            for (size_t i = b[k] + 1; i <= en[k]; i++) {
                d += c.speed_mps[i] * c.dt_s;
                vm = fmax(vm, c.speed_mps[i]);
            }
            printf("%4zu %10.1f %10.1f %10.3f %10.1f\n", k + 1, (double)b[k] * c.dt_s,
                   (double)en[k] * c.dt_s, d / 1000.0, vm * 3.6);
        }
    }
    free(b);
    free(en);
    lev_cycle_free(&c);
    return e ? EXIT_INPUT : EXIT_OK_;
}

static int synth(char **names, int nnames, const lev_synth_options *o,
                 double dt, const char *out)
{
    lev_cycle *trips = calloc((size_t)nnames, sizeof *trips);
    int rc = trips ? EXIT_OK_ : EXIT_INPUT;
    lev_error err;
    lev_error_clear(&err);
    for (int k = 0; k < nnames && rc == EXIT_OK_; k++) {
        if (cli_load_cycle(names[k], dt, &trips[k], &err)) {
            fprintf(stderr, "levsim cycle synth: %s\n", err.message);
            rc = EXIT_INPUT;
        }
    }
    lev_cycle c = {0};
    static lev_synth_report rep;
    if (rc == EXIT_OK_ &&
        lev_cycle_synthesize(trips, (size_t)nnames, o, &c, &rep, &err)) {
        fprintf(stderr, "levsim cycle synth: %s\n", err.message);
        rc = EXIT_INPUT;
    }
    if (rc == EXIT_OK_) {
        printf("synthesised cycle: %zu micro-trips of %zu from %zu trips, "
               "seed %llu, shape %s\n\n",
               rep.microtrips_used, rep.microtrips_pool, rep.trips, o->seed,
               o->shape == LEV_SHAPE_THESIS ? "thesis" : "none");
        printf("%-20s %-6s %12s %12s %9s\n", "", "unit", "target", "cycle", "diff %");
        for (int q = 0; q < LEV_SYN_COUNT; q++) {
            double k = lev_synth_display_scale(q), t = rep.target[q] * k,
                   r = rep.result[q] * k;
            printf("%-20s %-6s %12.4g %12.4g %9.1f\n", lev_synth_stat_name(q),
                   lev_synth_stat_unit(q), t, r, t != 0.0 ? 100.0 * (r - t) / fabs(t) : 0.0);
        }
        printf("\nSAFD difference (sum of |share - target share| over 5 km/h x "
               "0.25 m/s2 cells): %.3f (0: identical, 2: disjoint)\n",
               rep.safd_difference);
        printf("idle below %.2f km/h, accelerating above %.3f m/s2\n",
               o->stats.stop_speed_mps * 3.6, o->stats.accel_threshold_mps2);
        printf("\npieces (trip: samples):");
        for (size_t j = 0; j < rep.microtrips_used && j < 256; j++)
            printf("%s%s: %zu-%zu", j % 4 ? ", " : "\n  ",
                   trips[rep.source_trip[j]].name, rep.source_start[j], rep.source_end[j]);
        putchar('\n');
        cli_out f;
        if (out && !cli_out_open(&f, out)) {
            fprintf(f.f, "# levsim cycle synth: %zu micro-trips of %d trips, seed %llu\n",
                    rep.microtrips_used, nnames, o->seed);
            fputs("time_s,speed_kmh\n", f.f);
            for (size_t i = 0; i < c.n; i++)
                fprintf(f.f, "%.10g,%.10g\n", (double)i * c.dt_s, c.speed_mps[i] * 3.6);
            if (cli_out_close(&f))
                rc = EXIT_OUTPUT;
        } else if (out) {
            rc = EXIT_OUTPUT;
        }
    }
    lev_cycle_free(&c);
    for (int k = 0; k < nnames && trips; k++)
        lev_cycle_free(&trips[k]);
    free(trips);
    return rc;
}

/* --target KEY=VALUE: the statistics of lev_synth_options.set_target in
 * the units the report prints */
static const struct {
    const char *key;
    int q;
    double to_si;
} TARGET_KEYS[] = {
    {"max_speed_kmh", LEV_SYN_VMAX, 1.0 / 3.6},  {"mean_speed_kmh", LEV_SYN_VMEAN, 1.0 / 3.6},
    {"max_accel_mps2", LEV_SYN_AMAX, 1.0},       {"mean_accel_mps2", LEV_SYN_AMEAN, 1.0},
    {"max_decel_mps2", LEV_SYN_DMAX, 1.0},       {"mean_decel_mps2", LEV_SYN_DMEAN, 1.0},
    {"distance_km", LEV_SYN_DIST, 1000.0},       {"duration_s", LEV_SYN_DUR, 1.0},
    {"idle_pct", LEV_SYN_IDLE, 0.01},            {"rpa_mps2", LEV_SYN_RPA, 1.0},
    {"pke_mps2", LEV_SYN_PKE, 1.0}};

static int set_target(double *set, const char *spec)
{
    const char *eq = strchr(spec, '=');
    size_t klen = eq ? (size_t)(eq - spec) : 0;
    for (size_t k = 0; eq && k < sizeof TARGET_KEYS / sizeof *TARGET_KEYS; k++) {
        if (strlen(TARGET_KEYS[k].key) != klen || strncmp(spec, TARGET_KEYS[k].key, klen))
            continue;
        double x;
        if (cli_parse_double("cycle synth", "--target", eq + 1, &x))
            return -1;
        set[TARGET_KEYS[k].q] = x * TARGET_KEYS[k].to_si;
        return 0;
    }
    fprintf(stderr, "levsim cycle synth: --target: '%s' is not KEY=VALUE with KEY one "
                    "of", spec);
    for (size_t k = 0; k < sizeof TARGET_KEYS / sizeof *TARGET_KEYS; k++)
        fprintf(stderr, "%s %s", k ? "," : "", TARGET_KEYS[k].key);
    fputc('\n', stderr);
    return -1;
}

int cmd_cycle(int argc, char **argv)
{
    if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
        fputs(CYCLE_HELP, argc < 2 ? stderr : stdout);
        return argc < 2 ? EXIT_USAGE : EXIT_OK_;
    }
    const char *sub = argv[1];
    if (strcmp(sub, "stats") && strcmp(sub, "microtrips") && strcmp(sub, "synth")) {
        fprintf(stderr, "levsim cycle: unknown subcommand '%s' (stats, "
                        "microtrips, synth)\n", sub);
        return EXIT_USAGE;
    }
    /* options anywhere; everything else names a cycle */
    lev_stats_options so;
    lev_stats_options_default(&so);
    double stop_kmh = so.stop_speed_mps * 3.6, dt = 1.0, duration = 0.0,
           distance_km = 0.0, seed = 1.0;
    const char *json = NULL, *safd = NULL, *out = NULL, *shape = "thesis";
    char **names = calloc((size_t)argc, sizeof *names);
    int nnames = 0;
    if (!names)
        return EXIT_INPUT;
    double targets[LEV_SYN_COUNT];
    for (int q = 0; q < LEV_SYN_COUNT; q++)
        targets[q] = NAN;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        const char *val = i + 1 < argc ? argv[i + 1] : NULL;
        int bad = 0;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            fputs(CYCLE_HELP, stdout);
            free(names);
            return EXIT_OK_;
        } else if (strncmp(a, "--", 2) != 0) {
            names[nnames++] = argv[i];
            continue;
        } else if (!strcmp(a, "--thesis-targets")) {
            /* section 5.1, table 5.1: speeds, duration and idle time raised
             * to the proposed cycle's, the accelerations left at the trips'
             * median */
            targets[LEV_SYN_VMAX] = 51.0 / 3.6;
            targets[LEV_SYN_VMEAN] = 21.0 / 3.6;
            targets[LEV_SYN_DUR] = 1192.0;
            targets[LEV_SYN_IDLE] = 0.11;
            continue;
        } else if (!val) {
            fprintf(stderr, "levsim cycle: missing value for option %s\n", a);
            bad = 1;
        } else if (!strcmp(a, "--stop-kmh")) {
            bad = cli_parse_double("cycle", a, val, &stop_kmh);
        } else if (!strcmp(a, "--accel-mps2")) {
            bad = cli_parse_double("cycle", a, val, &so.accel_threshold_mps2);
        } else if (!strcmp(a, "--dt")) {
            bad = cli_parse_double("cycle", a, val, &dt);
        } else if (!strcmp(a, "--json")) {
            json = val;
        } else if (!strcmp(a, "--safd")) {
            safd = val;
        } else if (!strcmp(a, "--out")) {
            out = val;
        } else if (!strcmp(a, "--shape")) {
            shape = val;
        } else if (!strcmp(a, "--duration-s")) {
            bad = cli_parse_double("cycle", a, val, &duration);
        } else if (!strcmp(a, "--distance-km")) {
            bad = cli_parse_double("cycle", a, val, &distance_km);
        } else if (!strcmp(a, "--target")) {
            bad = set_target(targets, val);
        } else if (!strcmp(a, "--seed")) {
            bad = cli_parse_double("cycle", a, val, &seed);
            if (!bad && !(seed >= 0 && seed <= 1e15 && seed == floor(seed))) {
                fprintf(stderr, "levsim cycle: --seed: a whole number from 0 "
                                "to 1e15\n");
                bad = 1;
            }
        } else {
            fprintf(stderr, "levsim cycle: unknown option '%s'\n", a);
            bad = 1;
        }
        if (bad) {
            free(names);
            return EXIT_USAGE;
        }
        i++;
    }
    so.stop_speed_mps = stop_kmh / 3.6;
    int rc;
    if (nnames == 0) {
        fprintf(stderr, "levsim cycle %s: name at least one cycle (levsim cycles "
                        "lists the built-in ones)\n", sub);
        rc = EXIT_USAGE;
    } else if (!strcmp(sub, "stats")) {
        rc = stats(names, nnames, &so, dt, json, safd);
    } else if (!strcmp(sub, "synth")) {
        lev_synth_options o;
        lev_synth_options_default(&o);
        o.stats = so;
        o.duration_s = duration;
        o.distance_m = distance_km * 1000.0;
        o.seed = (unsigned long long)seed;
        memcpy(o.set_target, targets, sizeof targets);
        if (!strcmp(shape, "thesis")) {
            o.shape = LEV_SHAPE_THESIS;
            rc = synth(names, nnames, &o, dt, out);
        } else if (!strcmp(shape, "none")) {
            o.shape = LEV_SHAPE_NONE;
            rc = synth(names, nnames, &o, dt, out);
        } else {
            fprintf(stderr, "levsim cycle synth: --shape: thesis or none, not '%s'\n", shape);
            rc = EXIT_USAGE;
        }
    } else if (nnames != 1) {
        fprintf(stderr, "levsim cycle microtrips: takes one cycle\n");
        rc = EXIT_USAGE;
    } else {
        rc = microtrips(names[0], &so, dt);
    }
    free(names);
    return rc;
}
