/* levsim-bench: speed of the model, single thread.
 *
 * For the default vehicle on WMTC part 1 reduced and on the NEDC it reports
 * the time per simulated step and the whole cycles simulated per second,
 * for the whole-cycle call without a step buffer (the sweep case) and with
 * one (the case that writes every step).  Each figure is the best of
 * several repetitions of at least 0.2 s, so a busy machine inflates it
 * less.  Last, the whole range test (section 5.2) on ECE-15 (about 100
 * repetitions) and on WMTC part 1 reduced.
 * Usage: levsim-bench [seconds-per-figure] [--json]: with --json the table
 * goes to standard error and every figure, named with its unit, to standard
 * output as one JSON object (for machines: CI, plots of the figures over
 * commits). */
#define _POSIX_C_SOURCE 199309L
#include "levsim/levsim.h"
#include "levsim/eco.h"
#include "levsim/estimate.h"
#include "levsim/log.h"
#include "levsim/procedure.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The figures, for --json. */
static FILE *human;
static struct {
    char key[64];
    double value;
} figures[64];
static int nfig;

static void figure(const char *key, double value)
{
    if (nfig < 64) {
        snprintf(figures[nfig].key, sizeof figures[nfig].key, "%s", key);
        figures[nfig++].value = value;
    }
}

/* Best time per cycle run over `reps` batches of at least `min_s`. */
static double time_cycle(const lev_model *m, const lev_cycle *c,
                         lev_step *buf, double min_s, int reps, double *sink)
{
    double best = 1e30;
    for (int r = 0; r < reps; r++) {
        long runs = 0;
        double t0 = now_s(), t;
        do {
            lev_summary s;
            lev_run(m, c, NULL, buf, &s, NULL);
            *sink += s.soc_final;
            runs++;
            t = now_s() - t0;
        } while (t < min_s);
        double per = t / (double)runs;
        if (per < best)
            best = per;
    }
    return best;
}

/* Best time of five whole range tests (section 5.2). */
static double time_range(const lev_model *m, const lev_cycle *c, lev_range_result *r)
{
    double best = 1e30;
    for (int rep = 0; rep < 5; rep++) {
        double a = now_s();
        lev_range_test(m, c, NULL, NULL, 0, NULL, NULL, r, NULL);
        double b = now_s() - a;
        best = b < best ? b : best;
    }
    return best;
}

int main(int argc, char **argv)
{
    double min_s = 0.2;
    int json = 0;
    human = stdout;
    for (int a = 1; a < argc; a++) {
        if (strcmp(argv[a], "--json") == 0) {
            json = 1;
            human = stderr;
        } else if (atof(argv[a]) > 0.0) {
            min_s = atof(argv[a]);
        }
    }
    const char *names[] = {"WMTC_PART1_REDUCED", "NEDC"};
    static lev_vehicle v; /* 150 KB: not on the stack */
    lev_vehicle_default(&v);
    lev_model *m = malloc(sizeof *m);
    lev_error err;
    if (!m || lev_model_init(m, &v, &err)) {
        fprintf(stderr, "levsim-bench: cannot set up the model\n");
        return 1;
    }
    double sink = 0.0;
    fprintf(human, "levsim %s benchmark, default vehicle '%s', single thread\n",
           LEVSIM_VERSION, v.name);
    fprintf(human, "%-20s %7s %14s %14s %14s\n", "cycle", "steps", "ns/step",
           "ns/step (buf)", "cycles/s");
    for (int k = 0; k < 2; k++) {
        lev_cycle c = {0};
        if (lev_cycle_builtin(names[k], 1.0, &c, &err)) {
            fprintf(stderr, "levsim-bench: %s\n", err.message);
            return 1;
        }
        lev_step *buf = malloc(c.n * sizeof *buf);
        if (!buf)
            return 1;
        double t_nobuf = time_cycle(m, &c, NULL, min_s, 5, &sink);
        double t_buf = time_cycle(m, &c, buf, min_s, 5, &sink);
        fprintf(human, "%-20s %7zu %14.1f %14.1f %14.0f\n", names[k], c.n,
               1e9 * t_nobuf / (double)c.n, 1e9 * t_buf / (double)c.n,
               1.0 / t_nobuf);
        char key[64];
        snprintf(key, sizeof key, "%s_ns_per_step", names[k]);
        figure(key, 1e9 * t_nobuf / (double)c.n);
        snprintf(key, sizeof key, "%s_ns_per_step_with_record", names[k]);
        figure(key, 1e9 * t_buf / (double)c.n);
        free(buf);
        lev_cycle_free(&c);
    }
    /* the same with the temperature model on (the pack's temperature, the
     * tables against it, Peukert, the climate load), at 0 degC */
    {
        static lev_vehicle vt;
        vt = v;
        vt.thermal = 1;
        vt.ambient_C = 0.0;
        lev_model *mt = malloc(sizeof *mt);
        if (!mt || lev_model_init(mt, &vt, &err)) {
            fprintf(stderr, "levsim-bench: cannot set up the thermal model: %s\n",
                    err.message);
            return 1;
        }
        for (int k = 0; k < 2; k++) {
            lev_cycle c = {0};
            if (lev_cycle_builtin(names[k], 1.0, &c, &err))
                return 1;
            double t_nobuf = time_cycle(mt, &c, NULL, min_s, 5, &sink);
            fprintf(human, "%-20s %7zu %14.1f %14s %14.0f   (temperature model, 0 degC)\n",
                   names[k], c.n, 1e9 * t_nobuf / (double)c.n, "", 1.0 / t_nobuf);
            char key[64];
            snprintf(key, sizeof key, "%s_thermal_ns_per_step", names[k]);
            figure(key, 1e9 * t_nobuf / (double)c.n);
            lev_cycle_free(&c);
        }
        free(mt);
    }
    /* the real-time call alone: one step at a time on a constant target */
    lev_state st;
    lev_state_init(m, &st, 1.0);
    lev_step out;
    long n = 0;
    double t0 = now_s(), t;
    do {
        for (int i = 0; i < 10000; i++) {
            lev_step_advance(m, &st, 8.0 + 0.001 * (double)(i % 100), 0.0, 1.0, &out);
            if (st.soc < 0.5)
                lev_state_init(m, &st, 1.0);
        }
        n += 10000;
        t = now_s() - t0;
    } while (t < min_s);
    fprintf(human, "%-20s %7s %14.1f\n", "lev_step_advance", "-", 1e9 * t / (double)n);
    figure("lev_step_advance_ns", 1e9 * t / (double)n);
    /* the range test: repeat until the battery is empty */
    for (int k = 0; k < 2; k++) {
        const char *name = k ? "WMTC_PART1_REDUCED" : "ECE15";
        lev_cycle c = {0};
        if (lev_cycle_builtin(name, 1.0, &c, &err))
            return 1;
        lev_range_result r;
        double best = time_range(m, &c, &r);
        fprintf(human, "range test %-19s %.1f repetitions, %zu steps, %.2f ms, %.0f ns/step\n",
               name, r.cycles, r.steps, 1e3 * best, 1e9 * best / (double)r.steps);
        char key[64];
        snprintf(key, sizeof key, "range_%s_ms", name);
        figure(key, 1e3 * best);
        lev_cycle_free(&c);
    }
    /* a range test of about 1000 repetitions: ECE-15 on a pack ten times
     * the default's */
    {
        static lev_vehicle vb;
        vb = v;
        vb.capacity_Ah *= 10.0;
        lev_model *mb = malloc(sizeof *mb);
        lev_cycle c = {0};
        if (!mb || lev_model_init(mb, &vb, &err) ||
            lev_cycle_builtin("ECE15", 1.0, &c, &err))
            return 1;
        lev_range_result r;
        double best = time_range(mb, &c, &r);
        fprintf(human, "range test ECE15, pack x10  %.1f repetitions, %zu steps, %.2f ms, "
               "%.0f ns/step\n", r.cycles, r.steps, 1e3 * best,
               1e9 * best / (double)r.steps);
        figure("range_ECE15_1000_repetitions_ms", 1e3 * best);
        lev_cycle_free(&c);
        free(mb);
    }
    /* the on-board estimator: one update per sample (a model step, the SOC
     * filter, the window), on a steady 50 km/h with a measured V*I */
    {
        lev_estimator *e = malloc(lev_estimator_size());
        if (!e || lev_estimator_init(e, lev_estimator_size(), m, NULL, 0.9, &err))
            return 1;
        lev_est_sample smp;
        lev_est_sample_init(&smp, 1.0, 13.9);
        smp.current_A = 30.0;
        smp.voltage_V = 60.0;
        long k = 0;
        double a = now_s(), b;
        do {
            for (int i = 0; i < 10000; i++) {
                smp.speed_mps = 13.0 + 0.001 * (double)(i % 100);
                lev_estimator_update(e, &smp, NULL);
            }
            k += 10000;
            b = now_s() - a;
        } while (b < min_s);
        lev_estimate q;
        lev_estimator_query(e, NULL, &q);
        sink += q.soc;
        fprintf(human, "%-20s %7s %14.1f\n", "lev_estimator_update", "-", 1e9 * b / (double)k);
        figure("lev_estimator_update_ns", 1e9 * b / (double)k);
        free(e);
    }
    /* eco-driving: the programme on UDDS (10.8 km for the default vehicle,
     * 12 km for a car), budget 1.05 */
    {
        lev_cycle u = {0};
        lev_eco_result *er = malloc(sizeof *er);
        if (!er || lev_cycle_builtin("UDDS", 1.0, &u, &err))
            return 1;
        lev_eco_options eo;
        lev_eco_options_default(&eo);
        double best = 1e30;
        for (int rep = 0; rep < 3; rep++) {
            double a = now_s();
            if (lev_eco(m, &u, &eo, er, &err))
                return 1;
            double b = now_s() - a;
            best = b < best ? b : best;
            sink += er->eco_sum.e_battery_J;
            lev_eco_free(er);
        }
        fprintf(human, "lev_eco UDDS (1.05)        %.3f s for the profile and both runs\n", best);
        figure("lev_eco_UDDS_s", best);
        free(er);
        lev_cycle_free(&u);
    }
    /* the CSV readers: a 200 000-row 1 Hz trace in memory, as a cycle and
     * as a log (the text is built once; parsing and the cycle's checks and
     * resampling are timed) */
    {
        const size_t rows = 200000;
        char *text = malloc(rows * 24 + 64);
        if (!text)
            return 1;
        size_t len = (size_t)sprintf(text, "time_s,speed_kmh\n");
        for (size_t i = 0; i < rows; i++)
            len += (size_t)sprintf(text + len, "%zu,%.3f\n", i,
                                   40.0 + 30.0 * sin((double)i / 50.0));
        double best_c = 1e30, best_l = 1e30;
        lev_log_mapping map;
        lev_log_mapping_init(&map);
        for (int rep = 0; rep < 5; rep++) {
            lev_cycle c = {0};
            double a = now_s();
            if (lev_cycle_parse_csv(text, "bench.csv", 1.0, &c, &err))
                return 1;
            double b = now_s() - a;
            best_c = b < best_c ? b : best_c;
            sink += c.speed_mps[c.n - 1];
            lev_cycle_free(&c);
            lev_log lg;
            a = now_s();
            if (lev_log_parse(text, "bench.csv", &map, &lg, &err))
                return 1;
            b = now_s() - a;
            best_l = b < best_l ? b : best_l;
            sink += lg.q[LEV_LOG_SPEED][lg.n - 1];
            lev_log_free(&lg);
        }
        fprintf(human, "CSV reader, %zu rows: cycle %.0f ns/row, log %.0f ns/row\n", rows,
               1e9 * best_c / (double)rows, 1e9 * best_l / (double)rows);
        figure("cycle_reader_ns_per_row", 1e9 * best_c / (double)rows);
        figure("log_reader_ns_per_row", 1e9 * best_l / (double)rows);
        free(text);
    }
    /* the number writer of every CSV and JSON file: %.10g of values of the
     * size a model writes (1e-6 .. 1e7, both signs) */
    {
        enum { NV = 1 << 16 };
        double *xs = malloc(NV * sizeof *xs);
        if (!xs)
            return 1;
        for (int i = 0; i < NV; i++)
            xs[i] = pow(10.0, -6.0 + 13.0 * (double)((i * 7919) % NV) / NV) *
                    (i & 1 ? -1.0 : 1.0);
        double best = 1e30;
        for (int rep = 0; rep < 5; rep++) {
            char buf[32];
            size_t total = 0;
            double a = now_s();
            for (int i = 0; i < 8 * NV; i++)
                total += lev_format_double(xs[i & (NV - 1)], 10, buf);
            double b = now_s() - a;
            best = b < best ? b : best;
            sink += (double)total;
        }
        fprintf(human, "lev_format_double    %7s %14.1f   ns per number (%%.10g)\n", "-",
               1e9 * best / (8.0 * NV));
        figure("lev_format_double_ns", 1e9 * best / (8.0 * NV));
        free(xs);
    }
    struct rusage ru;
    if (getrusage(RUSAGE_SELF, &ru) == 0) {
        fprintf(human, "peak RSS of this benchmark: %.1f MB\n", (double)ru.ru_maxrss / 1024.0);
        figure("peak_rss_MB", (double)ru.ru_maxrss / 1024.0);
    }
    if (json) {
        printf("{\n  \"levsim_version\": \"%s\",\n  \"seconds_per_figure\": %g", LEVSIM_VERSION,
               min_s);
        for (int k = 0; k < nfig; k++)
            printf(",\n  \"%s\": %.6g", figures[k].key, figures[k].value);
        printf("\n}\n");
    }
    if (sink == 12345.678)
        puts("");
    free(m);
    return 0;
}
