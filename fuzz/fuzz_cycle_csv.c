/* Fuzz target: the drive-cycle CSV reader (lev_cycle_parse_csv).
 *
 * Input: the CSV text.  An optional first line "#dt=X" (a comment to the
 * reader) sets the simulation step passed to the reader; 1 s otherwise.
 *
 * Guarantees checked on an accepted cycle (docs/cycles.md): at least one
 * sample, the step asked for, every speed finite in [0, 500 km/h], every
 * grade finite and inside (-0.8, 0.8) rad, the slopes lev_step_advance
 * takes; the default vehicle runs the first samples of it (lev_run does not
 * refuse it) with every step and the summary finite; the statistics,
 * micro-trips and SAFD of it are finite.  On a refusal: a known status, a
 * message, and the cycle left empty. */
#include "fuzz_common.h"
#include "levsim/cycle_stats.h"

#define GRADE_MAX_RAD 0.8 /* what lev_step_advance takes */

static void check_stats(const lev_cycle *c)
{
    lev_cycle_stats s;
    lev_error err;
    lev_error_clear(&err);
    int st = lev_cycle_stats_compute(c, NULL, &s, &err);
    if (st) {
        fuzz_check_error(st, &err);
        FUZZ_ASSERT(c->n < 2, "statistics refused a valid cycle");
        return;
    }
    const double v[] = {s.duration_s, s.distance_m, s.v_max_mps, s.v_mean_mps,
                        s.v_mean_running_mps, s.a_max_mps2, s.a_mean_mps2,
                        s.d_max_mps2, s.d_mean_mps2, s.idle_share,
                        s.accel_share, s.decel_share, s.cruise_share,
                        s.stops_per_km, s.rpa_mps2, s.pke_mps2,
                        s.va_pos_p95_m2ps3};
    for (size_t k = 0; k < sizeof v / sizeof *v; k++)
        FUZZ_ASSERT(isfinite(v[k]), "cycle statistic not finite");
    FUZZ_ASSERT(s.microtrips <= c->n, "more micro-trips than samples");

    enum { NV = 30, NA = 24 };
    static double hist[NV * NA];
    st = lev_cycle_safd(c, NV, 5.0 / 3.6, NA, 0.25, hist, &err);
    FUZZ_ASSERT(st == LEV_OK, "SAFD refused a valid cycle");
    double sum = 0.0;
    for (int i = 0; i < NV * NA; i++) {
        FUZZ_ASSERT(isfinite(hist[i]) && hist[i] >= 0.0, "SAFD share");
        sum += hist[i];
    }
    FUZZ_ASSERT(fabs(sum - 1.0) < 1e-6, "SAFD shares do not sum to 1");
}

#ifdef LEVSIM_FUZZING
/* Case-insensitive comparison of n bytes with a lower-case word. */
static int same_word(const char *s, size_t n, const char *word)
{
    if (strlen(word) != n)
        return 0;
    for (size_t i = 0; i < n; i++) {
        char c = s[i] >= 'A' && s[i] <= 'Z' ? (char)(s[i] - 'A' + 'a') : s[i];
        if (c != word[i])
            return 0;
    }
    return 1;
}

/* Samples the cycle would have, roughly: the span of the time column over
 * dt.  Long cycles are correct but slow (the reader takes up to 1e7
 * samples); they only cost executions, so the libFuzzer build skips them.
 * The replay (ctest) runs every input: the length guard is covered by
 * fuzz/crashes/cycle_csv/huge-resample-1e8-samples.csv. */
static double rough_samples(const char *text, double dt)
{
    const char *p = text;
    int col = -1, line = 0;
    double lo = INFINITY, hi = -INFINITY;
    while (*p) {
        const char *e = strchr(p, '\n');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        if (len && p[0] != '#') {
            int k = 0;
            const char *f = p, *end = p + len;
            while (f <= end) {
                const char *g = memchr(f, ',', (size_t)(end - f));
                if (!g)
                    g = end;
                if (line == 0) {
                    while (f < g && (*f == ' ' || *f == '\t' || *f < 0))
                        f++; /* blanks and a byte-order mark */
                    size_t n = (size_t)(g - f);
                    while (n && (f[n - 1] == ' ' || f[n - 1] == '\r'))
                        n--;
                    if (same_word(f, n, "time_s") || same_word(f, n, "t_s"))
                        col = k;
                } else if (k == col) {
                    double t = strtod(f, NULL);
                    if (isfinite(t)) {
                        lo = fmin(lo, t);
                        hi = fmax(hi, t);
                    }
                }
                k++;
                f = g + 1;
            }
            line++;
        }
        p += len + (e ? 1 : 0);
    }
    return hi > lo ? (hi - lo) / dt : 0.0;
}
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > FUZZ_MAX_INPUT)
        return 0;
    char *text = fuzz_text(data, size);
    double dt = 1.0;
    if (strncmp(text, "#dt=", 4) == 0)
        dt = strtod(text + 4, NULL);
#ifdef LEVSIM_FUZZING
    if (dt > 0.0 && !(rough_samples(text, dt) < 2e4)) {
        free(text);
        return 0;
    }
#endif

    static lev_vehicle veh;
    static int init;
    if (!init) {
        lev_vehicle_default(&veh);
        init = 1;
    }

    lev_cycle c;
    memset(&c, 0xA5, sizeof c); /* the reader must set every field */
    lev_error err;
    lev_error_clear(&err);
    int st = lev_cycle_parse_csv(text, "fuzz.csv", dt, &c, &err);
    if (st) {
        fuzz_check_error(st, &err);
        FUZZ_ASSERT(c.n == 0 && c.speed_mps == NULL && c.grade_rad == NULL,
                    "a refused cycle is not left empty");
        free(text);
        return 0;
    }
    FUZZ_ASSERT(c.n >= 1, "empty cycle accepted");
    FUZZ_ASSERT(c.dt_s == dt, "step changed");
    FUZZ_ASSERT(memchr(c.name, '\0', sizeof c.name) != NULL,
                "name not terminated");
    for (size_t i = 0; i < c.n; i++) {
        double v = c.speed_mps[i];
        FUZZ_ASSERT(isfinite(v) && v >= 0.0 && v <= 500.0 / 3.6 * (1 + 1e-12),
                    "speed out of range");
        if (c.grade_rad) {
            double g = c.grade_rad[i];
            FUZZ_ASSERT(isfinite(g) && fabs(g) < GRADE_MAX_RAD,
                        "grade out of range");
        }
    }
    FUZZ_ASSERT(isfinite(lev_cycle_distance_m(&c)), "distance not finite");

    fuzz_run_model(&veh, &c, 2000, "default vehicle on the fuzzed cycle");
    if (c.n <= 100000) /* the statistics of longer ones only cost time */
        check_stats(&c);

    lev_cycle_free(&c);
    FUZZ_ASSERT(c.n == 0 && c.speed_mps == NULL, "free did not zero");
    free(text);
    return 0;
}
