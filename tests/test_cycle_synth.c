/* Cycle synthesis: reproducible, made of real micro-trips, close to its
 * target, and clear errors when it cannot be built. */
#include "check.h"
#include "levsim/cycle_synth.h"

#include <stdlib.h>

static const char *const TRIPS[] = {"ECE15x4_UDC", "WLTC_CLASS1", "ARTEMIS_URBAN",
                                    "UDDS", "FTP75"};
#define NTRIPS 5
static lev_cycle trips[NTRIPS];
static lev_synth_report rep, rep2;

static void load(void)
{
    for (int k = 0; k < NTRIPS; k++)
        CHECK_INT(lev_cycle_builtin(TRIPS[k], 1.0, &trips[k], NULL), LEV_OK);
}

static void reproducible_and_real(void)
{
    lev_synth_options o;
    lev_synth_options_default(&o);
    lev_cycle a = {0}, b = {0}, c = {0};
    CHECK_INT(lev_cycle_synthesize(trips, NTRIPS, &o, &a, &rep, NULL), LEV_OK);
    CHECK_INT(lev_cycle_synthesize(trips, NTRIPS, &o, &b, &rep2, NULL), LEV_OK);
    /* the same seed gives the same cycle, sample for sample */
    CHECK_INT(a.n, b.n);
    CHECK(a.n == b.n && memcmp(a.speed_mps, b.speed_mps, a.n * sizeof(double)) == 0);
    o.seed = 99;
    CHECK_INT(lev_cycle_synthesize(trips, NTRIPS, &o, &c, &rep2, NULL), LEV_OK);
    CHECK(c.n != a.n || memcmp(a.speed_mps, c.speed_mps, a.n * sizeof(double)) != 0);
    /* it starts and ends at rest, and is the named pieces end to end */
    CHECK_NEAR(a.speed_mps[0], 0.0, 0.0);
    CHECK_NEAR(a.speed_mps[a.n - 1], 0.0, 0.0);
    size_t at = 0;
    int same = 1;
    for (size_t j = 0; j < rep.microtrips_used; j++) {
        const lev_cycle *t = &trips[rep.source_trip[j]];
        for (size_t i = j ? rep.source_start[j] + 1 : rep.source_start[j];
             i <= rep.source_end[j]; i++, at++) {
            double v = t->speed_mps[i] < 1.0 / 3.6 ? 0.0 : t->speed_mps[i];
            if (at >= a.n || a.speed_mps[at] != v)
                same = 0;
        }
    }
    CHECK(same);
    CHECK_INT(at, a.n);
    /* close to the median of the trips on what the thesis kept */
    for (int q = 0; q < LEV_SYN_COUNT; q++)
        CHECK(isfinite(rep.result[q]) && isfinite(rep.target[q]));
    CHECK_REL(rep.result[LEV_SYN_DUR], rep.target[LEV_SYN_DUR], 0.05);
    CHECK_REL(rep.result[LEV_SYN_VMEAN], rep.target[LEV_SYN_VMEAN], 0.10);
    CHECK_REL(rep.result[LEV_SYN_AMEAN], rep.target[LEV_SYN_AMEAN], 0.10);
    CHECK_REL(rep.result[LEV_SYN_DMEAN], rep.target[LEV_SYN_DMEAN], 0.10);
    CHECK_REL(rep.result[LEV_SYN_IDLE], rep.target[LEV_SYN_IDLE], 0.15);
    CHECK(rep.safd_difference < 0.5);
    /* its statistics are those of the cycle it returned */
    lev_cycle_stats s;
    CHECK_INT(lev_cycle_stats_compute(&a, NULL, &s, NULL), LEV_OK);
    CHECK_NEAR(s.duration_s, rep.result[LEV_SYN_DUR], 0.0);
    CHECK_NEAR(s.v_mean_mps, rep.result[LEV_SYN_VMEAN], 1e-12);
    lev_cycle_free(&a);
    lev_cycle_free(&b);
    lev_cycle_free(&c);
}

static void thesis_shape_and_targets(void)
{
    lev_synth_options o;
    lev_synth_options_default(&o);
    o.distance_m = 8600.0; /* the thesis's proposed cycle */
    lev_cycle a = {0};
    CHECK_INT(lev_cycle_synthesize(trips, NTRIPS, &o, &a, &rep, NULL), LEV_OK);
    CHECK_REL(rep.result[LEV_SYN_DIST], 8600.0, 0.10);
    /* thesis shape: the last third of the pieces is faster than the first */
    size_t k = rep.microtrips_used, third = k / 3;
    CHECK(k >= 3);
    double first = 0.0, last = 0.0;
    for (size_t j = 0; j < k; j++) {
        const lev_cycle *t = &trips[rep.source_trip[j]];
        double vm = 0.0;
        for (size_t i = rep.source_start[j]; i <= rep.source_end[j]; i++)
            vm = fmax(vm, t->speed_mps[i]);
        if (j < third)
            first = fmax(first, vm);
        if (j >= k - third)
            last = j == k - third ? vm : fmin(last, vm);
    }
    CHECK(last >= first);
    lev_cycle_free(&a);
}

static void errors(void)
{
    lev_error err;
    lev_cycle out = {0};
    lev_synth_options o;
    lev_synth_options_default(&o);
    CHECK_INT(lev_cycle_synthesize(NULL, 0, &o, &out, &rep, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "no trips");
    /* trips that never stop: no micro-trip */
    double v[50];
    for (int i = 0; i < 50; i++)
        v[i] = 10.0;
    lev_cycle flat = {.name = "flat", .dt_s = 1.0, .n = 50, .speed_mps = v};
    CHECK_INT(lev_cycle_synthesize(&flat, 1, &o, &out, &rep, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "no micro-trip");
    /* a target the pool cannot reach */
    o.duration_s = 1e6;
    CHECK_INT(lev_cycle_synthesize(trips, NTRIPS, &o, &out, &rep, &err), LEV_E_RANGE);
    CHECK_CONTAINS(err.message, "less than the target duration");
    /* trips of different steps */
    lev_synth_options_default(&o);
    lev_cycle half = {0};
    CHECK_INT(lev_cycle_builtin("ECE15", 0.5, &half, NULL), LEV_OK);
    lev_cycle two[2] = {trips[0], half};
    CHECK_INT(lev_cycle_synthesize(two, 2, &o, &out, &rep, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "differs");
    lev_cycle_free(&half);
    CHECK(out.speed_mps == NULL); /* nothing allocated on failure */
}

int main(void)
{
    load();
    reproducible_and_real();
    thesis_shape_and_targets();
    errors();
    for (int k = 0; k < NTRIPS; k++)
        lev_cycle_free(&trips[k]);
    return CHECK_DONE();
}
