/* A cycle read as it is run (lev_cycle_reader, lev_runner) against the
 * same cycle held (lev_cycle_load, lev_run): the samples, the steps and the
 * summary bit for bit, on every shipped cycle file, on made-up files whose
 * lines cross the reader's 64 KiB blocks (CR LF, lone CR, BOM, comments,
 * elevation with a long standstill at the start), at several steps and
 * trace bands, with a stop at the SOC floor; and a bad row half-way is
 * reported with its line after the samples before it were given. */
#include "check.h"
#include "levsim/levsim.h"

#include <dirent.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static int same_bits(double a, double b)
{
    uint64_t x, y;
    memcpy(&x, &a, sizeof x);
    memcpy(&y, &b, sizeof y);
    return x == y;
}

/* Reads path both ways at dt; 1 when every sample is the same. */
static int compare_samples(const char *path, double dt)
{
    lev_cycle c;
    lev_error e1, e2;
    int st1 = lev_cycle_load(path, dt, &c, &e1);
    lev_cycle_reader *r = lev_cycle_reader_open(path, NULL, dt, &e2);
    if (st1 || !r) {
        /* both refuse, with the same message */
        int ok = st1 && !r && strcmp(e1.message, e2.message) == 0;
        if (!ok)
            fprintf(stderr, "%s: held %d '%s', streamed %s '%s'\n", path, st1,
                    st1 ? e1.message : "", r ? "ok" : "refused",
                    r ? "" : e2.message);
        lev_cycle_free(&c);
        lev_cycle_reader_close(r);
        return ok;
    }
    size_t n = 0;
    int ok = strcmp(c.name, lev_cycle_reader_name(r)) == 0 &&
             (c.grade_rad != NULL) == lev_cycle_reader_has_grade(r);
    for (;;) {
        double v, g;
        int got = 0;
        if (lev_cycle_reader_next(r, &v, &g, &got, &e2)) {
            ok = 0;
            break;
        }
        if (!got)
            break;
        if (n >= c.n || !same_bits(v, c.speed_mps[n]) ||
            (c.grade_rad && !same_bits(g, c.grade_rad[n])))
            ok = 0;
        n++;
    }
    ok = ok && n == c.n;
    if (!ok)
        fprintf(stderr, "%s at %g s: %zu samples streamed, %zu held\n", path, dt,
                n, c.n);
    lev_cycle_free(&c);
    lev_cycle_reader_close(r);
    return ok;
}

typedef struct collect {
    lev_step *steps;
    size_t n, cap;
} collect;

static void keep_step(void *user, size_t index, const lev_step *s)
{
    collect *k = user;
    (void)index;
    if (k->n < k->cap)
        k->steps[k->n] = *s;
    k->n++;
}

/* lev_run on the held cycle against a runner fed by the reader. */
static int last_status;
static double last_outside_s;

static int compare_runs(const lev_model *m, const char *path, double dt,
                        const lev_run_options *o)
{
    lev_cycle c;
    lev_error err;
    if (lev_cycle_load(path, dt, &c, &err))
        return 0;
    lev_step *held = calloc(c.n, sizeof *held);
    collect k = {calloc(c.n, sizeof *k.steps), 0, c.n};
    lev_summary s1, s2;
    int st1 = lev_run(m, &c, o, held, &s1, &err);
    lev_cycle_reader *r = lev_cycle_reader_open(path, NULL, dt, &err);
    lev_runner *run = lev_runner_new(m, o, dt, lev_cycle_reader_name(r), keep_step,
                                     &k, &err);
    int st2 = LEV_OK, more = 1;
    for (;;) {
        double v, g;
        int got = 0;
        if (lev_cycle_reader_next(r, &v, &g, &got, &err) || !got)
            break;
        if (st2 == LEV_OK) {
            st2 = lev_runner_push(run, v, c.grade_rad ? g : m->veh.grade_rad,
                                  m->veh.ambient_C, NAN, NULL, &err);
        } else if (more) {
            more = lev_runner_after(run, v);
        }
    }
    int st3 = lev_runner_finish(run, &s2, NULL);
    size_t n1 = s1.steps;
    last_status = st1;
    last_outside_s = s1.time_outside_band_s;
    /* the band against the check on finished steps (no runner in it) */
    double outside = lev_trace_time_outside(&c, held, n1, o->band_speed_mps,
                                            o->band_time_s);
    if (outside != s1.time_outside_band_s) {
        fprintf(stderr, "%s: %g s outside the band, the run says %g s\n", path,
                outside, s1.time_outside_band_s);
        last_status = -1;
    }
    int ok = last_status == st1 && st1 == st2 && st2 == st3 && k.n == n1 &&
             memcmp(&s1, &s2, sizeof s1) == 0 &&
             memcmp(held, k.steps, n1 * sizeof *held) == 0;
    if (!ok)
        fprintf(stderr, "%s at %g s (band %g s): status %d/%d/%d, %zu/%zu steps, "
                "summary %s, outside band %g/%g s\n", path, dt, o->band_time_s,
                st1, st2, st3, n1, k.n,
                memcmp(&s1, &s2, sizeof s1) ? "differs" : "same",
                s1.time_outside_band_s, s2.time_outside_band_s);
    lev_runner_free(run);
    lev_cycle_reader_close(r);
    free(held);
    free(k.steps);
    lev_cycle_free(&c);
    return ok;
}

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

/* A long made-up cycle: n rows with the given line end, optional BOM,
 * comments and elevation (standing still for the first `stand` rows). */
static void make_cycle(const char *path, size_t n, const char *eol, int bom,
                       int elevation, size_t stand)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return;
    if (bom)
        fputs("\xEF\xBB\xBF", f);
    fprintf(f, "time_s,speed_kmh%s%s", elevation ? ",elevation_m" : "", eol);
    for (size_t i = 0; i < n; i++) {
        double t = 0.5 * (double)i;
        double v = i < stand ? 0.0 : 40.0 + 35.0 * sin(0.01 * (double)i);
        if (v < 0.0)
            v = 0.0;
        if (i % 997 == 0)
            fprintf(f, "# a comment at row %zu%s", i, eol);
        if (elevation)
            fprintf(f, "%.3f,%.4f,%.3f%s", t, v, 100.0 + 5.0 * sin(0.002 * (double)i),
                    eol);
        else
            fprintf(f, "%.3f,%.4f%s", t, v, eol);
    }
    fclose(f);
}

int main(void)
{
    static lev_vehicle veh;
    lev_vehicle_default(&veh);
    lev_model *m = malloc(sizeof *m);
    lev_error err;
    CHECK(m && lev_model_init(m, &veh, &err) == LEV_OK);

    /* every shipped cycle file, at 1 s and 0.1 s */
    const char *dir = LEVSIM_SOURCE_DIR "/data/cycles";
    DIR *d = opendir(dir);
    CHECK(d != NULL);
    int files = 0;
    lev_run_options o;
    lev_run_options_default(&o);
    for (struct dirent *de; d && (de = readdir(d));) {
        size_t len = strlen(de->d_name);
        if (len < 5 || strcmp(de->d_name + len - 4, ".csv") != 0 ||
            strcmp(de->d_name, "check_figures.csv") == 0)
            continue;
        char path[512];
        snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
        CHECK_(compare_samples(path, 1.0), "%s: samples", de->d_name);
        CHECK_(compare_samples(path, 0.1), "%s: samples at 0.1 s", de->d_name);
        CHECK_(compare_runs(m, path, 1.0, &o), "%s: run", de->d_name);
        files++;
    }
    if (d)
        closedir(d);
    CHECK_(files >= 20, "%d cycle files", files);

    /* made-up files across the reader's blocks */
    char path[512];
    const char *eols[] = {"\n", "\r\n", "\r"};
    for (int k = 0; k < 3; k++) {
        snprintf(path, sizeof path, "%s/stream_%d.csv", LEVSIM_TEST_TMP, k);
        make_cycle(path, 60000, eols[k], k == 1, 0, 0);
        CHECK_(compare_samples(path, 1.0), "line end %d", k);
        CHECK_(compare_samples(path, 0.3), "line end %d at 0.3 s", k);
        CHECK_(compare_runs(m, path, 0.5, &o), "line end %d: run", k);
    }
    snprintf(path, sizeof path, "%s/stream_elev.csv", LEVSIM_TEST_TMP);
    make_cycle(path, 50000, "\n", 0, 1, 20000);
    CHECK_(compare_samples(path, 1.0), "elevation");
    CHECK_(compare_runs(m, path, 1.0, &o), "elevation: run");
    snprintf(path, sizeof path, "%s/stream_flat.csv", LEVSIM_TEST_TMP);
    make_cycle(path, 3000, "\n", 0, 1, 3000); /* never moves: grade 0 */
    CHECK_(compare_samples(path, 1.0), "elevation, standing");

    /* trace bands of several widths (the band reaches across the ring),
     * and a stop at the SOC floor half-way (the band of the last steps
     * still sees the samples after them) */
    snprintf(path, sizeof path, "%s/stream_0.csv", LEVSIM_TEST_TMP);
    const double bands[] = {0.0, 1.0, 7.3, 60.0};
    for (int k = 0; k < 4; k++) {
        lev_run_options ob = o;
        ob.band_time_s = bands[k];
        ob.band_speed_mps = 0.1;
        CHECK_(compare_runs(m, path, 1.0, &ob), "band %g s", bands[k]);
        ob.soc0 = 0.3;
        CHECK_(compare_runs(m, path, 1.0, &ob), "band %g s, depleted", bands[k]);
        CHECK_(last_status == LEV_E_DEPLETED, "band %g s: status %d", bands[k],
               last_status);
    }
    {
        static lev_vehicle slow;
        lev_vehicle_default(&slow);
        slow.max_speed_mps = 40.0 / 3.6; /* governed: misses the trace */
        lev_model *ms = malloc(sizeof *ms);
        CHECK(ms && lev_model_init(ms, &slow, &err) == LEV_OK);
        lev_run_options ob = o;
        ob.band_time_s = 3.0;
        CHECK_(compare_runs(ms, path, 1.0, &ob), "governed, band 3 s");
        /* the case is one: steps outside the band */
        CHECK_(last_outside_s > 100.0, "%g s outside the band", last_outside_s);
        ob.soc0 = 0.25;
        CHECK_(compare_runs(ms, path, 1.0, &ob), "governed, depleted");
        CHECK_(last_status == LEV_E_DEPLETED && last_outside_s > 10.0,
               "status %d, %g s outside", last_status, last_outside_s);
        free(ms);
    }

    {
        /* a run that stops (here: a grade the model refuses at sample 101)
         * just before the target falls: the steps before the stop see the
         * fall in their band through lev_runner_after, as lev_run sees the
         * cycle's samples after its last step */
        static lev_vehicle slow;
        lev_vehicle_default(&slow);
        slow.max_speed_mps = 40.0 / 3.6;
        lev_model *ms = malloc(sizeof *ms);
        CHECK(ms && lev_model_init(ms, &slow, &err) == LEV_OK);
        lev_cycle c;
        CHECK(lev_cycle_alloc(&c, 200, 1.0, &err) == LEV_OK);
        c.grade_rad = calloc(200, sizeof *c.grade_rad);
        for (int i = 0; i < 200; i++)
            c.speed_mps[i] = i < 10 ? 6.0 * i / 3.6 : i <= 101 ? 60.0 / 3.6 : 0.0;
        c.grade_rad[101] = 1.0;
        lev_run_options ob = o;
        ob.band_time_s = 3.0;
        lev_summary s1, s2;
        lev_step *steps = calloc(c.n, sizeof *steps);
        CHECK(lev_run(ms, &c, &ob, steps, &s1, &err) == LEV_E_INVALID);
        /* the band counted on the finished steps over the whole cycle (the
         * check that does not go through a runner) */
        double outside = lev_trace_time_outside(&c, steps, s1.steps,
                                                ob.band_speed_mps, ob.band_time_s);
        CHECK_(outside == s1.time_outside_band_s, "outside %g s, the run says %g s",
               outside, s1.time_outside_band_s);
        free(steps);
        lev_runner *run = lev_runner_new(ms, &ob, 1.0, "fall", NULL, NULL, &err);
        size_t i = 0;
        for (; i < c.n; i++)
            if (lev_runner_push(run, c.speed_mps[i], c.grade_rad[i], slow.ambient_C,
                                NAN, NULL, &err))
                break;
        CHECK(i == 101);
        int given = 0;
        for (; i < c.n && lev_runner_after(run, c.speed_mps[i]); i++)
            given++;
        CHECK_(given >= 3 && given <= 6, "%d samples after the stop", given);
        CHECK(lev_runner_finish(run, &s2, NULL) == LEV_E_INVALID);
        CHECK_(memcmp(&s1, &s2, sizeof s1) == 0 &&
                   s1.time_outside_band_s > 50.0 && s1.time_outside_band_s < 98.0,
               "outside the band %g s held, %g s streamed", s1.time_outside_band_s,
               s2.time_outside_band_s);
        lev_runner_free(run);
        lev_cycle_free(&c);
        free(ms);
    }

    /* a bad row half-way: the samples before it come, then the line */
    snprintf(path, sizeof path, "%s/stream_bad.csv", LEVSIM_TEST_TMP);
    {
        FILE *f = fopen(path, "wb");
        fputs("time_s,speed_kmh\n", f);
        for (int i = 0; i < 100000; i++)
            fprintf(f, "%d,%d\n", i, i == 70000 ? -5 : 30);
        fclose(f);
    }
    lev_cycle_reader *r = lev_cycle_reader_open(path, NULL, 1.0, &err);
    CHECK(r != NULL);
    size_t n = 0;
    int st = LEV_OK;
    for (;;) {
        double v, g;
        int got = 0;
        st = lev_cycle_reader_next(r, &v, &g, &got, &err);
        if (st || !got)
            break;
        n++;
    }
    CHECK_(st == LEV_E_INVALID && err.line == 70002 &&
               strstr(err.message, "negative speed") != NULL,
           "status %d, line %d: %s", st, err.line, err.message);
    CHECK_(n >= 69990 && n <= 70000, "%zu samples before the bad row", n);
    lev_cycle_reader_close(r);

    /* a header error at open; a missing file */
    snprintf(path, sizeof path, "%s/stream_head.csv", LEVSIM_TEST_TMP);
    write_file(path, "time_s,velocity\n0,0\n1,1\n");
    CHECK(lev_cycle_reader_open(path, NULL, 1.0, &err) == NULL &&
          strstr(err.message, "unknown column 'velocity'") != NULL);
    CHECK(lev_cycle_reader_open(LEVSIM_TEST_TMP "/no-such.csv", NULL, 1.0, &err) ==
              NULL &&
          strstr(err.message, "cannot open") != NULL);

    free(m);
    return check_report_("test_stream");
}
