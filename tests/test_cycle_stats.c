/* Cycle statistics against the shipped check figures and hand
 * calculations; micro-trips; the speed-acceleration distribution. */
#include "check.h"
#include "levsim/cycle_stats.h"

#include <stdlib.h>

/* data/cycles/check_figures.csv: independent figures of each cycle */
static void against_check_figures(void)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/data/cycles/check_figures.csv", LEVSIM_SOURCE_DIR);
    FILE *f = fopen(path, "r");
    CHECK(f != NULL);
    if (!f)
        return;
    char line[1024];
    int compared = 0;
    CHECK(fgets(line, sizeof line, f) != NULL); /* header */
    while (fgets(line, sizeof line, f)) {
        char name[128];
        double n, dur, dtrap, drect, vmax, vmean, vmov, idle, vsum, amax, amin;
        if (sscanf(line, "%127[^,],%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", name, &n,
                   &dur, &dtrap, &drect, &vmax, &vmean, &vmov, &idle, &vsum, &amax,
                   &amin) != 12)
            continue;
        lev_cycle c = {0};
        if (lev_cycle_builtin(name, 1.0, &c, NULL) != LEV_OK)
            continue; /* a cycle the project does not ship */
        /* the file counts a sample idle when its speed is 0; the cycles
         * are on a 0.1 km/h grid, so a 0.05 km/h threshold is the same */
        lev_stats_options o;
        lev_stats_options_default(&o);
        o.stop_speed_mps = 0.05 / 3.6;
        lev_cycle_stats s;
        CHECK_INT(lev_cycle_stats_compute(&c, &o, &s, NULL), LEV_OK);
        /* the file rounds to 0.01 km/h, 0.1 %, 0.001 m/s2 */
        CHECK_NEAR(s.v_max_mps * 3.6, vmax, 0.006);
        CHECK_NEAR(s.v_mean_mps * 3.6, vmean, 0.006);
        CHECK_NEAR(s.v_mean_running_mps * 3.6, vmov, 0.006);
        CHECK_NEAR(s.idle_share * 100.0, idle, 0.06);
        CHECK_NEAR(s.a_max_mps2, amax, 0.0006);
        CHECK_NEAR(s.d_max_mps2, amin, 0.0006);
        CHECK_NEAR(s.distance_m / 1000.0, drect, 0.00006);
        CHECK_NEAR(s.duration_s, dur, 0.0);
        compared++;
        lev_cycle_free(&c);
    }
    fclose(f);
    CHECK(compared >= 18);
}

/* A hand-made cycle: 0, 2, 4, 4, 4, 2, 0, 0 m/s at 1 s. */
static void hand_calculation(void)
{
    double v[] = {0, 2, 4, 4, 4, 2, 0, 0, 3, 0};
    lev_cycle c = {.name = "hand", .dt_s = 1.0, .n = 10, .speed_mps = v};
    lev_cycle_stats s;
    CHECK_INT(lev_cycle_stats_compute(&c, NULL, &s, NULL), LEV_OK);
    /* a = 2, 2, 0, 0, -2, -2, 0, 3, -3, 0 */
    CHECK_NEAR(s.distance_m, 2 + 4 + 4 + 4 + 2 + 3, 1e-12);
    CHECK_NEAR(s.duration_s, 9.0, 0.0);
    CHECK_NEAR(s.a_max_mps2, 3.0, 1e-12);
    CHECK_NEAR(s.d_max_mps2, -3.0, 1e-12);
    CHECK_NEAR(s.a_mean_mps2, (2 + 2 + 3) / 3.0, 1e-12);
    CHECK_NEAR(s.d_mean_mps2, (-2 - 2 - 3) / 3.0, 1e-12);
    /* idle: v < 1 km/h at samples 0, 6, 7, 9 */
    CHECK_NEAR(s.idle_share, 0.4, 1e-12);
    /* moving: 1 (acc), 2 (cruise), 3 (cruise), 4 (dec), 5 (dec), 8 (dec) */
    CHECK_NEAR(s.accel_share, 0.1, 1e-12);
    CHECK_NEAR(s.decel_share, 0.3, 1e-12);
    CHECK_NEAR(s.cruise_share, 0.2, 1e-12);
    CHECK_INT(s.stops, 2);
    CHECK_NEAR(s.stops_per_km, 2.0 / 0.019, 1e-9);
    /* RPA: v a dt over a > 0.1 at samples 0 (0*2), 1 (2*2), 7 (0*3) */
    CHECK_NEAR(s.rpa_mps2, 4.0 / 19.0, 1e-12);
    /* PKE: (4 + 12 + 9) / 19 */
    CHECK_NEAR(s.pke_mps2, 25.0 / 19.0, 1e-12);
    /* v a+ values 0, 4, 0 -> 95th percentile (type 7): 0 + 0.9 * 4 */
    CHECK_NEAR(s.va_pos_p95_m2ps3, 3.6, 1e-12);
    CHECK_NEAR(s.v_mean_running_mps, 19.0 / 6.0, 1e-12);
    CHECK_INT(s.microtrips, 2);

    size_t b[4], e[4], n = 0;
    CHECK_INT(lev_cycle_microtrips(&c, NULL, b, e, 4, &n, NULL), LEV_OK);
    CHECK_INT(n, 2);
    CHECK_INT(b[0], 0);
    CHECK_INT(e[0], 6);
    CHECK_INT(b[1], 6);
    CHECK_INT(e[1], 9);
    /* a cycle that starts and ends moving */
    double w[] = {5, 5, 0, 0, 5, 5};
    lev_cycle d = {.name = "moving", .dt_s = 1.0, .n = 6, .speed_mps = w};
    CHECK_INT(lev_cycle_microtrips(&d, NULL, b, e, 4, &n, NULL), LEV_OK);
    CHECK_INT(n, 2);
    CHECK_INT(b[0], 0);
    CHECK_INT(e[0], 2);
    CHECK_INT(b[1], 2);
    CHECK_INT(e[1], 5);
    /* a larger threshold counts less as accelerating */
    lev_stats_options o;
    lev_stats_options_default(&o);
    o.accel_threshold_mps2 = 2.5;
    CHECK_INT(lev_cycle_stats_compute(&c, &o, &s, NULL), LEV_OK);
    CHECK_NEAR(s.a_mean_mps2, 3.0, 1e-12);
    CHECK_NEAR(s.accel_share, 0.0, 1e-12);
}

static void safd(void)
{
    lev_cycle c = {0};
    CHECK_INT(lev_cycle_builtin("ECE15", 1.0, &c, NULL), LEV_OK);
    enum { NV = 12, NA = 8 };
    double h[NV * NA], total = 0.0;
    CHECK_INT(lev_cycle_safd(&c, NV, 5.0 / 3.6, NA, 0.5, h, NULL), LEV_OK);
    for (int i = 0; i < NV * NA; i++) {
        CHECK(h[i] >= 0.0);
        total += h[i];
    }
    CHECK_NEAR(total, 1.0, 1e-12);
    /* idle samples (v = 0, a = 0) sit in speed bin 0, acceleration bin
     * NA/2 (0 to 0.5 m/s2); ECE-15 has 64 of its 196 samples there, less
     * the 3 that start an acceleration (a = 1.04) */
    CHECK_NEAR(h[0 * NA + NA / 2], 61.0 / 196.0, 1e-12);
    lev_cycle_free(&c);
}

static void bad_input(void)
{
    lev_error err;
    double v[] = {0, 1, NAN};
    lev_cycle c = {.name = "bad", .dt_s = 1.0, .n = 3, .speed_mps = v};
    lev_cycle_stats s;
    CHECK_INT(lev_cycle_stats_compute(&c, NULL, &s, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "sample 3");
    c.n = 1;
    CHECK_INT(lev_cycle_stats_compute(&c, NULL, &s, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "at least 2 samples");
    c.n = 2;
    lev_stats_options o;
    lev_stats_options_default(&o);
    o.stop_speed_mps = 0.0;
    CHECK_INT(lev_cycle_stats_compute(&c, &o, &s, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "stop speed");
    double h[4];
    CHECK_INT(lev_cycle_safd(&c, 0, 1.0, 4, 1.0, h, &err), LEV_E_INVALID);
}

int main(void)
{
    against_check_figures();
    hand_calculation();
    safd();
    bad_input();
    return CHECK_DONE();
}
