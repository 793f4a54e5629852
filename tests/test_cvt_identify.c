/* CVT map identification: hand-made samples with known ratios, outliers,
 * rejection, the simulated log, the round trip through a simulation of the
 * default vehicle, and the map file that levsim run reads back. */
#include "check.h"
#include "levsim/log.h"
#include "map_csv.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef LEVSIM_TEST_TMP
#error "compile with -DLEVSIM_TEST_TMP=\"...\""
#endif

#define TEST_PI 3.14159265358979323846

static double ratio_step(const lev_vehicle *v)
{
    return (v->ratio_max - v->ratio_min) / (v->ratio_count - 1);
}

/* Samples on a speed ramp up and down (accelerating and braking), with the
 * motor speed from ratio(omega_fd). */
static size_t make_samples(const lev_vehicle *v, double (*ratio)(double),
                           double *speed, double *motor, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        double ph = (double)(i % 200) / 200.0;
        double s = 14.0 * (ph < 0.5 ? 2.0 * ph : 2.0 - 2.0 * ph);
        speed[i] = s;
        double w_fd = s / v->rolling_radius_m * v->final_drive_ratio;
        motor[i] = ratio(w_fd) * w_fd;
    }
    return n;
}

static double ratio_const(double w)
{
    (void)w;
    return 2.0 + 5.0 * 2.5 / 12.0; /* an admissible ratio: 3.0417 */
}

static double ratio_two(double w)
{
    return w < 100.0 ? 4.5 : 2.0;
}

static void test_hand_made(void)
{
    lev_vehicle v;
    lev_vehicle_default(&v);
    enum { N = 4000 };
    double *sp = malloc(N * sizeof *sp), *mo = malloc(N * sizeof *mo);
    lev_table2 map;
    unsigned char has[LEV_TABLE2_MAX * LEV_TABLE2_MAX];
    lev_cvt_id_report rep;
    lev_error err;
    lev_cvt_id_options o;
    lev_cvt_id_options_default(&o);
    CHECK_INT(o.fine_nx, 100);
    CHECK_INT(o.nx, 20);
    CHECK_INT(o.ny, 25);

    /* one ratio everywhere: every node gets it exactly */
    make_samples(&v, ratio_const, sp, mo, N);
    CHECK_INT(lev_cvt_identify(&v, sp, mo, NULL, N, 1.0, &o, &map, has, &rep,
                               &err),
              LEV_OK);
    CHECK_INT(map.nx, 20);
    CHECK_INT(map.ny, 25);
    CHECK_NEAR(map.x[0], 0.0, 0.0);
    for (int k = 0; k < map.nx * map.ny; k++)
        CHECK_NEAR(map.z[k], ratio_const(0.0), 1e-12);
    /* below 5 km/h: the samples of the ramp under 1.389 m/s; speeds are
     * 0.14 k m/s on the way up, so k < 10 (10 per half period, x 2) */
    size_t low = 0;
    for (size_t i = 0; i < N; i++)
        low += sp[i] < 5.0 / 3.6;
    CHECK_INT(rep.n_low_speed, low);
    CHECK_INT(rep.n_used + rep.n_low_speed, N);
    CHECK_NEAR(rep.ratio_sample_min, ratio_const(0.0), 1e-12);
    CHECK_NEAR(rep.ratio_sample_max, ratio_const(0.0), 1e-12);
    CHECK_NEAR(rep.omega_fd_max_radps, 14.0 / v.rolling_radius_m * 3.6,
               1e-9);
    CHECK(rep.cells_data > 0 && rep.cells_data < rep.cells);

    /* outliers: 3 % of the samples at tau 8 (> 7, below the rejection at
     * 9): the medians keep every node exact */
    for (size_t i = 0; i < N; i += 33)
        if (sp[i] > 2.0)
            mo[i] = 8.0 * sp[i] / v.rolling_radius_m * v.final_drive_ratio;
    CHECK_INT(lev_cvt_identify(&v, sp, mo, NULL, N, 1.0, &o, &map, has, &rep,
                               &err),
              LEV_OK);
    CHECK(rep.n_above_7 > 100);
    CHECK_INT(rep.n_rejected, 0);
    size_t off = 0;
    for (int k = 0; k < map.nx * map.ny; k++)
        off += fabs(map.z[k] - ratio_const(0.0)) > 1e-12;
    CHECK_INT(off, 0);
    /* impossible ratios (> 2 x 4.5) are rejected and counted */
    for (size_t i = 0; i < N; i += 33)
        if (sp[i] > 2.0)
            mo[i] *= 1.5; /* tau 12 */
    CHECK_INT(lev_cvt_identify(&v, sp, mo, NULL, N, 1.0, &o, &map, has, &rep,
                               &err),
              LEV_OK);
    CHECK(rep.n_rejected > 100);
    CHECK_INT(rep.n_rejected, rep.n_above_7);

    /* two regions: 4.5 below omega_fd 100 rad/s, 2 above; the nodes away
     * from the border are exact */
    make_samples(&v, ratio_two, sp, mo, N);
    CHECK_INT(lev_cvt_identify(&v, sp, mo, NULL, N, 1.0, &o, &map, has, &rep,
                               &err),
              LEV_OK);
    double cell = map.x[1];
    for (int i = 0; i < map.nx; i++)
        for (int j = 0; j < map.ny; j++) {
            /* nodes without data take their nearest neighbour's value,
             * which may lie across the border */
            if (fabs(map.x[i] - 100.0) < 1.5 * cell || !has[i * map.ny + j])
                continue;
            CHECK_NEAR(map.z[i * map.ny + j], ratio_two(map.x[i]), 1e-12);
        }

    /* a coarse node's region lists the cells nearest to it: with a fine
     * grid equal to the map the nodes are the cells */
    o.fine_nx = 20;
    o.fine_ny = 25;
    CHECK_INT(lev_cvt_identify(&v, sp, mo, NULL, N, 1.0, &o, &map, has, &rep,
                               &err),
              LEV_OK);
    CHECK_INT(rep.fine_cells, 500);
    CHECK_INT(rep.cells_data, rep.fine_cells_data);

    /* errors */
    lev_cvt_id_options_default(&o);
    lev_vehicle fixed = v;
    fixed.gearbox = LEV_GEARBOX_FIXED;
    CHECK_INT(lev_cvt_identify(&fixed, sp, mo, NULL, N, 1.0, &o, &map, has,
                               &rep, &err),
              LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "CVT");
    for (size_t i = 0; i < N; i++)
        sp[i] = 0.5;
    CHECK_INT(lev_cvt_identify(&v, sp, mo, NULL, N, 1.0, &o, &map, has, &rep,
                               &err),
              LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "no usable sample");
    o.nx = 65;
    CHECK_INT(lev_cvt_identify(&v, sp, mo, NULL, N, 1.0, &o, &map, has, &rep,
                               &err),
              LEV_E_INVALID);
    free(sp);
    free(mo);
}

/* ------------------------------------------------------------------ */
/* The simulated log                                                    */
/* ------------------------------------------------------------------ */

static int simulate(const lev_vehicle *v, lev_cycle *c, lev_step **steps,
                    lev_summary *s)
{
    const char *names[] = {"WMTC_PART1", "ARTEMIS_URBAN", "UDDS"};
    lev_cycle part[3];
    size_t n = 0;
    lev_error err;
    for (int k = 0; k < 3; k++) {
        CHECK_INT(lev_cycle_builtin(names[k], 1.0, &part[k], &err), LEV_OK);
        n += part[k].n;
    }
    CHECK_INT(lev_cycle_alloc(c, n, 1.0, &err), LEV_OK);
    size_t at = 0;
    for (int k = 0; k < 3; k++) {
        memcpy(c->speed_mps + at, part[k].speed_mps,
               part[k].n * sizeof(double));
        at += part[k].n;
        lev_cycle_free(&part[k]);
    }
    lev_model *m = malloc(sizeof *m);
    *steps = calloc(n, sizeof **steps);
    CHECK_INT(lev_model_init(m, v, &err), LEV_OK);
    lev_run_options o;
    lev_run_options_default(&o);
    int rc = lev_run(m, c, &o, *steps, s, &err);
    free(m);
    return rc;
}

static void test_synth_log(const lev_step *steps, size_t n)
{
    lev_log_synth_options o;
    lev_log_synth_options_default(&o);
    lev_log a, b;
    size_t na = 0, nb = 0;
    lev_error err;
    CHECK_INT(lev_log_from_steps(steps, n, &o, &a, &na, &err), LEV_OK);
    CHECK_INT(lev_log_from_steps(steps, n, &o, &b, &nb, &err), LEV_OK);
    CHECK_INT(na, nb); /* reproducible from the seed */
    size_t moving = 0, big = 0, diff = 0;
    for (size_t i = 0; i < n; i++) {
        double kmh = a.q[LEV_LOG_SPEED][i] * 3.6;
        CHECK_NEAR(kmh, floor(kmh + 0.5), 1e-9);           /* 1 km/h steps */
        CHECK(fabs(kmh - steps[i].speed_mps * 3.6) <= 0.5 + 1e-9);
        diff += a.q[LEV_LOG_MOTOR][i] != b.q[LEV_LOG_MOTOR][i];
        if (steps[i].omega_motor_radps > 0.0) {
            moving++;
            double f = a.q[LEV_LOG_MOTOR][i] / steps[i].omega_motor_radps;
            big += f > 1.5;
        } else {
            CHECK_NEAR(a.q[LEV_LOG_MOTOR][i], 0.0, 0.0);
        }
        CHECK_NEAR(a.q[LEV_LOG_SOC][i], steps[i].soc, 0.0);
    }
    CHECK_INT(diff, 0);
    CHECK_INT(big, na); /* every outlier is x 1.6 .. 2.2 */
    CHECK(na > 0 && (double)na < 0.02 * (double)moving);
    lev_log_free(&b);
    o.seed = 2;
    CHECK_INT(lev_log_from_steps(steps, n, &o, &b, &nb, &err), LEV_OK);
    diff = 0;
    for (size_t i = 0; i < n; i++)
        diff += a.q[LEV_LOG_MOTOR][i] != b.q[LEV_LOG_MOTOR][i];
    CHECK(diff > moving / 2);
    lev_log_free(&a);
    lev_log_free(&b);
}

/* ------------------------------------------------------------------ */
/* The round trip                                                       */
/* ------------------------------------------------------------------ */

static void test_round_trip(void)
{
    lev_vehicle v;
    lev_vehicle_default(&v);
    lev_cycle c = {0};
    lev_step *steps = NULL;
    lev_summary s1, s2;
    CHECK_INT(simulate(&v, &c, &steps, &s1), LEV_OK);
    test_synth_log(steps, s1.steps);

    lev_error err;
    lev_log_synth_options so;
    lev_log_synth_options_default(&so);
    lev_log g;
    CHECK_INT(lev_log_from_steps(steps, s1.steps, &so, &g, NULL, &err),
              LEV_OK);
    lev_filter_spec sg;
    lev_filter_parse("thesis", NULL, &sg, &err);
    double *vf = malloc(g.n * sizeof *vf);
    lev_filter_report fr;
    CHECK_INT(lev_filter_profile(&sg, 1, g.q[LEV_LOG_SPEED], g.n, 1.0, vf, &fr,
                                 &err),
              LEV_OK);
    lev_table2 map;
    unsigned char has[LEV_TABLE2_MAX * LEV_TABLE2_MAX];
    lev_cvt_id_report rep;
    CHECK_INT(lev_cvt_identify(&v, vf, g.q[LEV_LOG_MOTOR], NULL, g.n, 1.0,
                               NULL, &map, has, &rep, &err),
              LEV_OK);
    /* every value is an admissible ratio */
    double step = ratio_step(&v);
    for (int k = 0; k < map.nx * map.ny; k++) {
        double q = (map.z[k] - v.ratio_min) / step;
        CHECK_NEAR(q, floor(q + 0.5), 1e-9);
    }
    lev_cvt_compare cmp;
    CHECK_INT(lev_cvt_compare_maps(&v, &map, has, &cmp, &err), LEV_OK);
    double share = (double)cmp.within_step_data / (double)cmp.cells_data;
    printf("round trip: %zu of %zu nodes with data, %.1f %% within one ratio "
           "step, %.1f %% exact, mean |diff| %.3f\n",
           cmp.cells_data, cmp.cells, 100.0 * share,
           100.0 * (double)cmp.exact_data / (double)cmp.cells_data,
           cmp.mean_abs_diff);
    CHECK(cmp.cells_data > 200);
    CHECK(share >= 0.95);
    CHECK(cmp.mean_abs_diff < 0.1);
    /* the true map, snapped, compared with itself is exact */
    lev_cvt_compare self;
    lev_table2 truth = v.cvt_map;
    for (int k = 0; k < truth.nx * truth.ny; k++)
        truth.z[k] = v.ratio_min +
                     step * floor((truth.z[k] - v.ratio_min) / step + 0.5);
    CHECK_INT(lev_cvt_compare_maps(&v, &truth, NULL, &self, &err), LEV_OK);
    CHECK_INT(self.exact, self.cells);

    /* the energy of a run with the identified map */
    lev_vehicle v2 = v;
    v2.cvt_map = map;
    CHECK_INT(lev_vehicle_check(&v2, "identified", &err), LEV_OK);
    lev_model *m = malloc(sizeof *m);
    CHECK_INT(lev_model_init(m, &v2, &err), LEV_OK);
    lev_run_options ro;
    lev_run_options_default(&ro);
    lev_step *st2 = calloc(c.n, sizeof *st2);
    CHECK_INT(lev_run(m, &c, &ro, st2, &s2, &err), LEV_OK);
    double de = (s2.battery_Wh_per_km - s1.battery_Wh_per_km) /
                s1.battery_Wh_per_km;
    printf("round trip: %.3f Wh/km with the true map, %.3f with the "
           "identified one (%+.3f %%)\n",
           s1.battery_Wh_per_km, s2.battery_Wh_per_km, 100.0 * de);
    CHECK(fabs(de) < 0.005);
    CHECK_NEAR(s2.ratio_mean, s1.ratio_mean, 0.05);

    /* the map file: written in the vehicle file's layout, read back by the
     * map reader and by gearbox.map_file */
    size_t need = lev_cvt_map_format_csv(&map, NULL, 0);
    char *text = malloc(need + 1);
    lev_cvt_map_format_csv(&map, text, need + 1);
    lev_table2 back;
    CHECK_INT(lev_table2_parse_csv(text, "map.csv", &back, &err), LEV_OK);
    CHECK_INT(back.nx, map.nx);
    CHECK_INT(back.ny, map.ny);
    CHECK(!memcmp(back.x, map.x, sizeof(double) * (size_t)map.nx));
    CHECK(!memcmp(back.y, map.y, sizeof(double) * (size_t)map.ny));
    CHECK(!memcmp(back.z, map.z, sizeof(double) * (size_t)(map.nx * map.ny)));
    const char *path = LEVSIM_TEST_TMP "/identified_map.csv";
    FILE *f = fopen(path, "w");
    CHECK(f != NULL);
    if (f) {
        fputs(text, f);
        fclose(f);
    }
    char set[600];
    snprintf(set, sizeof set, "gearbox.map_file=%s", path);
    lev_vehicle v3;
    lev_vehicle_default(&v3);
    CHECK_INT(lev_vehicle_set(&v3, set, &err), LEV_OK);
    CHECK(!memcmp(v3.cvt_map.z, map.z,
                  sizeof(double) * (size_t)(map.nx * map.ny)));
    CHECK_INT(lev_model_init(m, &v3, &err), LEV_OK);
    lev_summary s3;
    CHECK_INT(lev_run(m, &c, &ro, st2, &s3, &err), LEV_OK);
    CHECK_NEAR(s3.battery_Wh_per_km, s2.battery_Wh_per_km, 1e-12);

    free(text);
    free(st2);
    free(m);
    free(vf);
    lev_log_free(&g);
    free(steps);
    lev_cycle_free(&c);
}

int main(void)
{
    test_hand_made();
    test_round_trip();
    return CHECK_DONE();
}
