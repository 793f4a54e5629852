/* Logs: the column mapping, the CSV reader and its error reports, the
 * cleaning rules by hand, resampling, haversine and the GPS comparison,
 * and the shipped real logs (data/logs). */
#include "check.h"
#include "levsim/log.h"
#include "levsim/validate.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef LEVSIM_SOURCE_DIR
#error "compile with -DLEVSIM_SOURCE_DIR=\"...\""
#endif

#define KMH (1.0 / 3.6)
#define TEST_PI 3.14159265358979323846

static int parse(const char *text, const lev_log_mapping *m, lev_log *g,
                 lev_error *err)
{
    lev_error_clear(err);
    return lev_log_parse(text, "t.csv", m, g, err);
}

/* ------------------------------------------------------------------ */
/* Mapping and reading                                                  */
/* ------------------------------------------------------------------ */

static void test_read(void)
{
    lev_log g;
    lev_error err;
    /* standard names, unit conversion, text in unmapped columns */
    CHECK_INT(parse("time_s,speed_kmh,note,soc_pct,motor_rpm\n"
                    "0,36,\"a, b\",80,3000\n"
                    "1,72,x,79.5,6000\n",
                    NULL, &g, &err),
              LEV_OK);
    CHECK_INT(g.n, 2);
    CHECK_NEAR(g.q[LEV_LOG_SPEED][0], 10.0, 1e-12);
    CHECK_NEAR(g.q[LEV_LOG_SPEED][1], 20.0, 1e-12);
    CHECK_NEAR(g.q[LEV_LOG_SOC][1], 0.795, 1e-12);
    CHECK_NEAR(g.q[LEV_LOG_MOTOR][0], 3000.0 * 2.0 * TEST_PI / 60.0, 1e-9);
    CHECK(g.q[LEV_LOG_LAT] == NULL);
    CHECK_INT(g.line[1], 3);
    CHECK_CONTAINS(g.unused, "note");
    lev_log_free(&g);

    /* an explicit mapping with units and a sign */
    lev_log_mapping m;
    lev_log_mapping_init(&m);
    CHECK_INT(lev_log_mapping_set(&m, "time=t:ms", "--column", 0, &err),
              LEV_OK);
    CHECK_INT(lev_log_mapping_set(&m, "speed = v : mps", "--column", 0, &err),
              LEV_OK);
    CHECK_INT(lev_log_mapping_set(&m, "current=I:-A", "--column", 0, &err),
              LEV_OK);
    CHECK_INT(lev_log_mapping_set(&m, "motor=n:radps", "--column", 0, &err),
              LEV_OK);
    CHECK_INT(parse("t,v,I,n\n0,1.5,-20,100\n500,2,5,0\n", &m, &g, &err),
              LEV_OK);
    CHECK_NEAR(g.q[LEV_LOG_TIME][1], 0.5, 1e-15);
    CHECK_NEAR(g.q[LEV_LOG_SPEED][0], 1.5, 0.0);
    CHECK_NEAR(g.q[LEV_LOG_CURRENT][0], 20.0, 0.0); /* discharge positive */
    CHECK_NEAR(g.q[LEV_LOG_CURRENT][1], -5.0, 0.0);
    CHECK_NEAR(g.q[LEV_LOG_MOTOR][0], 100.0, 0.0);
    lev_log_free(&g);

    /* a unit from the column name's suffix */
    lev_log_mapping_init(&m);
    lev_log_mapping_set(&m, "speed=vel_mps", NULL, 0, &err);
    CHECK_INT(parse("time_s,vel_mps\n0,3\n1,4\n", &m, &g, &err), LEV_OK);
    CHECK_NEAR(g.q[LEV_LOG_SPEED][1], 4.0, 0.0);
    lev_log_free(&g);
    /* "none" switches a standard column off */
    lev_log_mapping_init(&m);
    lev_log_mapping_set(&m, "alt=none", NULL, 0, &err);
    CHECK_INT(parse("time_s,speed_kmh,alt_m\n0,3,5\n1,4,6\n", &m, &g, &err),
              LEV_OK);
    CHECK(g.q[LEV_LOG_ALT] == NULL);
    lev_log_free(&g);

    /* a mapping file; a quantity given twice names both lines */
    lev_log_mapping_init(&m);
    CHECK_INT(lev_log_mapping_parse("# comment\n\ntime=ts:s\nspeed=kph:kmh\n",
                                    "m.map", &m, &err),
              LEV_OK);
    CHECK(!strcmp(m.column[LEV_LOG_SPEED], "kph"));
    CHECK_INT(lev_log_mapping_parse("time=a:s\nspeed=b:kmh\ntime=c:s\n",
                                    "m.map", &m, &err),
              LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "m.map:3: time: time is mapped twice (also "
                                "on line 1)");
}

static void test_read_errors(void)
{
    lev_log g;
    lev_error err;
    lev_log_mapping m;
    /* wrong column names: the column, the header line, the header */
    lev_log_mapping_init(&m);
    lev_log_mapping_set(&m, "speed=velocity:kmh", NULL, 0, &err);
    CHECK_INT(parse("time_s,vel\n0,1\n1,2\n", &m, &g, &err), LEV_E_PARSE);
    CHECK_CONTAINS(err.message, "t.csv:1: velocity: column 'velocity' "
                                "(mapped to speed) is not in the header; the "
                                "header has: time_s, vel");
    CHECK_INT(parse("zeit,speed_kmh\n0,1\n", NULL, &g, &err), LEV_E_PARSE);
    CHECK_CONTAINS(err.message, "no time column");
    CHECK_INT(parse("time_s,v\n0,1\n", NULL, &g, &err), LEV_E_PARSE);
    CHECK_CONTAINS(err.message, "no speed column");
    /* text in a numeric column: line and column */
    CHECK_INT(parse("time_s,speed_kmh\n0,1\n1,fast\n", NULL, &g, &err),
              LEV_E_PARSE);
    CHECK_CONTAINS(err.message, "t.csv:3: speed_kmh: 'fast' is not a number");
    CHECK_INT(err.line, 3);
    CHECK(!strcmp(err.field, "speed_kmh"));
    /* NaN, empty fields, ragged rows */
    CHECK_INT(parse("time_s,speed_kmh\n0,1\n1,nan\n", NULL, &g, &err),
              LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "t.csv:3: speed_kmh: 'nan' is not a finite");
    CHECK_INT(parse("time_s,speed_kmh\n0,1\n1,\n", NULL, &g, &err),
              LEV_E_PARSE);
    CHECK_CONTAINS(err.message, "t.csv:3: speed_kmh: empty field");
    CHECK_INT(parse("time_s,speed_kmh\n0,1\n1,2,3\n", NULL, &g, &err),
              LEV_E_PARSE);
    CHECK_CONTAINS(err.message, "t.csv:3: row has 3 fields but the header "
                                "(line 1) has 2");
    /* empty file, one row */
    CHECK_INT(parse("", NULL, &g, &err), LEV_E_PARSE);
    CHECK_CONTAINS(err.message, "empty log");
    CHECK_INT(parse("\n# only a comment\n", NULL, &g, &err), LEV_E_PARSE);
    CHECK_INT(parse("time_s,speed_kmh\n", NULL, &g, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "at least 2 rows, found 0");
    CHECK_INT(parse("time_s,speed_kmh\n0,5\n", NULL, &g, &err),
              LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "t.csv:2: a log needs at least 2 rows, "
                                "found 1");
    /* a semicolon file */
    CHECK_INT(parse("time_s;speed_kmh\n0;1\n", NULL, &g, &err), LEV_E_PARSE);
    CHECK_CONTAINS(err.message, "semicolon");
    /* mapping errors */
    lev_log_mapping_init(&m);
    CHECK_INT(lev_log_mapping_set(&m, "sped=v:kmh", "--column", 0, &err),
              LEV_E_UNKNOWN);
    CHECK_CONTAINS(err.message, "--column: sped: unknown quantity 'sped'");
    CHECK_INT(lev_log_mapping_set(&m, "speed=v:mph", "--column", 0, &err),
              LEV_E_UNKNOWN);
    CHECK_CONTAINS(err.message, "unknown unit 'mph' (speed units: kmh or mps)");
    CHECK_INT(lev_log_mapping_set(&m, "soc=s:rpm", "--column", 0, &err),
              LEV_E_INVALID);
    CHECK_INT(lev_log_mapping_set(&m, "speed=none", "--column", 0, &err),
              LEV_E_INVALID);
    CHECK_INT(lev_log_mapping_set(&m, "speed", "--column", 0, &err),
              LEV_E_PARSE);
    /* a current without its sign convention */
    lev_log_mapping_init(&m);
    lev_log_mapping_set(&m, "current=batt_current_A", NULL, 0, &err);
    CHECK_INT(parse("time_s,speed_kmh,batt_current_A\n0,1,2\n1,2,3\n", &m,
                    &g, &err),
              LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "discharge negative");
    /* a speed column of unknown unit */
    lev_log_mapping_init(&m);
    lev_log_mapping_set(&m, "speed=v", NULL, 0, &err);
    CHECK_INT(parse("time_s,v\n0,1\n1,2\n", &m, &g, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "state the unit of column 'v'");
    /* two quantities from one column */
    lev_log_mapping_init(&m);
    lev_log_mapping_set(&m, "alt=speed_kmh:m", NULL, 0, &err);
    CHECK_INT(parse("time_s,speed_kmh\n0,1\n1,2\n", &m, &g, &err),
              LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "mapped to both speed and alt");
}

/* ------------------------------------------------------------------ */
/* Cleaning                                                             */
/* ------------------------------------------------------------------ */

static size_t events_of(const lev_clean_report *r, int kind, int *first_line)
{
    size_t n = 0;
    *first_line = 0;
    for (size_t i = 0; i < r->n_events; i++)
        if (r->events[i].kind == kind && n++ == 0)
            *first_line = r->events[i].line;
    return n;
}

static void test_clean_time(void)
{
    lev_log g, c;
    lev_clean_report r;
    lev_error err;
    int line;
    /* a duplicate (line 4) and an isolated backward stamp (line 6) */
    CHECK_INT(parse("time_s,speed_kmh\n0,0\n1,3.6\n1,7.2\n2,7.2\n1.5,9\n"
                    "3,7.2\n4,0\n",
                    NULL, &g, &err),
              LEV_OK);
    CHECK_INT(lev_log_clean(&g, NULL, &c, &r, &err), LEV_OK);
    CHECK_INT(r.rows_read, 7);
    CHECK_INT(r.rows_kept, 5);
    CHECK_INT(r.count[LEV_CLEAN_DUPLICATE], 1);
    CHECK_INT(r.count[LEV_CLEAN_BACKWARD], 1);
    CHECK_INT(events_of(&r, LEV_CLEAN_DUPLICATE, &line), 1);
    CHECK_INT(line, 4);
    CHECK_INT(events_of(&r, LEV_CLEAN_BACKWARD, &line), 1);
    CHECK_INT(line, 6);
    CHECK_NEAR(c.q[LEV_LOG_SPEED][1], 1.0, 1e-12); /* the first of line 3 */
    /* trapezoid over 0, 1, 2, 2, 0 m/s: 0.5 + 1.5 + 2 + 1 = 5 m */
    CHECK_NEAR(r.distance_sensor_m, 5.0, 1e-12);
    CHECK_NEAR(r.dt_median_s, 1.0, 0.0);
    lev_log_free(&c);
    lev_clean_report_free(&r);
    lev_log_free(&g);

    /* time that goes back and stays back: not one trip */
    char text[2048] = "time_s,speed_kmh\n";
    for (int i = 0; i < 10; i++)
        snprintf(text + strlen(text), sizeof text - strlen(text), "%d,5\n",
                 100 + i);
    for (int i = 0; i < 20; i++)
        snprintf(text + strlen(text), sizeof text - strlen(text), "%d,5\n", i);
    CHECK_INT(parse(text, NULL, &g, &err), LEV_OK);
    lev_clean_options o;
    lev_clean_options_default(&o);
    CHECK_INT(lev_log_clean(&g, &o, &c, &r, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "t.csv:12: time_s: time goes back from 109 s "
                                "(line 11) to 0 s");
    lev_log_free(&g);
}

static void test_clean_gaps(void)
{
    lev_log g, c;
    lev_clean_report r;
    lev_error err;
    int line;
    /* 1 s sampling, a 10 s gap before line 5, a 0.5 s step before line 8,
     * and a lone row between two gaps (line 10) */
    const char *text = "time_s,speed_kmh\n0,0\n1,36\n2,36\n12,36\n13,36\n"
                       "14,36\n14.5,36\n15.5,36\n30,36\n40,0\n41,0\n";
    CHECK_INT(parse(text, NULL, &g, &err), LEV_OK);
    lev_clean_options o;
    lev_clean_options_default(&o);
    CHECK_INT(lev_log_clean(&g, &o, &c, &r, &err), LEV_OK);
    CHECK_NEAR(r.gap_threshold_s, 2.0, 0.0);
    CHECK_INT(r.count[LEV_CLEAN_GAP], 3);
    CHECK_INT(events_of(&r, LEV_CLEAN_GAP, &line), 3);
    CHECK_INT(line, 5);
    CHECK_NEAR(r.gap_total_s, 10.0 + 14.5 + 10.0, 1e-12);
    CHECK_NEAR(r.gap_max_s, 14.5, 1e-12);
    CHECK_INT(r.gap_max_line, 10);
    CHECK_INT(r.count[LEV_CLEAN_IRREGULAR], 1); /* the 0.5 s step */
    CHECK_INT(r.n_segments, 1);
    /* the bridge before line 5 adds 10 s x 10 m/s, the one before line 10
     * 14.5 s x 10 m/s, the last 10 s x 5 m/s */
    CHECK_NEAR(r.gap_distance_m, 100.0 + 145.0 + 50.0, 1e-9);
    CHECK(c.flags[3] & (1u << LEV_CLEAN_GAP));
    lev_log_free(&c);
    lev_clean_report_free(&r);

    o.gap_mode = LEV_GAP_SPLIT;
    CHECK_INT(lev_log_clean(&g, &o, &c, &r, &err), LEV_OK);
    CHECK_INT(r.n_segments, 3); /* 0-2, 12-15.5, (30 dropped), 40-41 */
    CHECK_INT(r.count[LEV_CLEAN_SHORT_SEGMENT], 1);
    CHECK_INT(events_of(&r, LEV_CLEAN_SHORT_SEGMENT, &line), 1);
    CHECK_INT(line, 10);
    CHECK_INT(r.rows_kept, 10);
    CHECK_INT(c.nseg, 3);
    CHECK_INT(c.seg_start[1], 3);
    CHECK_INT(c.seg_start[2], 8);
    /* no distance across the splits: 0-2 s: 5+10, 12-15.5 s: 35 */
    CHECK_NEAR(r.distance_sensor_m, 5.0 + 10.0 + 35.0 + 0.0, 1e-9);
    /* resampling one part at 0.5 s: linear between the rows */
    lev_log p;
    CHECK_INT(lev_log_resample(&c, 1, 0.5, &p, &err), LEV_OK);
    CHECK_INT(p.n, 8); /* 12 .. 15.5 */
    CHECK_NEAR(p.q[LEV_LOG_TIME][0], 12.0, 0.0);
    CHECK_NEAR(p.q[LEV_LOG_TIME][7], 15.5, 1e-12);
    CHECK_CONTAINS(p.name, "_part2");
    lev_log_free(&p);
    CHECK_INT(lev_log_resample(&c, 0, 0.25, &p, &err), LEV_OK);
    CHECK_INT(p.n, 9);
    CHECK_NEAR(p.q[LEV_LOG_SPEED][1], 2.5, 1e-12);  /* a quarter of 10 m/s */
    CHECK_NEAR(p.q[LEV_LOG_SPEED][6], 10.0, 1e-12);
    CHECK_INT(p.line[1], 2);
    lev_cycle cy;
    CHECK_INT(lev_log_to_cycle(&p, 0.25, NULL, &cy, &err), LEV_OK);
    CHECK_INT(cy.n, 9);
    CHECK_NEAR(lev_cycle_distance_m(&cy), 0.25 * (2.5 + 5 + 7.5 + 10 * 5),
               1e-12);
    lev_cycle_free(&cy);
    lev_log_free(&p);
    CHECK_INT(lev_log_resample(&c, 3, 1.0, &p, &err), LEV_E_INVALID);
    CHECK_INT(lev_log_resample(&c, 0, 0.0, &p, &err), LEV_E_INVALID);
    lev_log_free(&c);
    lev_clean_report_free(&r);
    /* a threshold that leaves no part of 2 rows */
    o.gap_s = 0.4;
    CHECK_INT(lev_log_clean(&g, &o, &c, &r, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "leaves no part");
    lev_log_free(&g);
}

static void test_clean_values(void)
{
    lev_log g, c;
    lev_clean_report r;
    lev_error err;
    int line;
    /* negative speed (line 3), a jump of +5.6 m/s in 1 s (line 5: 4 m/s2
     * allowed), a drop of 11.1 m/s in 1 s (line 6), SOC 101 % (line 4) */
    CHECK_INT(parse("time_s,speed_kmh,soc_pct\n0,0,80\n1,-2,80\n2,0,101\n"
                    "3,20,80\n4,40,80\n5,0,80\n6,0,79\n",
                    NULL, &g, &err),
              LEV_OK);
    CHECK_INT(lev_log_clean(&g, NULL, &c, &r, &err), LEV_OK);
    CHECK_INT(r.count[LEV_CLEAN_NEG_SPEED], 1);
    CHECK_NEAR(c.q[LEV_LOG_SPEED][1], 0.0, 0.0);
    CHECK_INT(events_of(&r, LEV_CLEAN_NEG_SPEED, &line), 1);
    CHECK_INT(line, 3);
    CHECK_NEAR(r.events[0].before, -2.0 * KMH, 1e-12);
    CHECK_INT(r.count[LEV_CLEAN_ACCEL], 2); /* 0 -> 20 and 20 -> 40 km/h */
    CHECK_INT(events_of(&r, LEV_CLEAN_ACCEL, &line), 2);
    CHECK_INT(line, 5);
    CHECK_INT(r.count[LEV_CLEAN_DECEL], 1);
    CHECK_INT(events_of(&r, LEV_CLEAN_DECEL, &line), 1);
    CHECK_INT(line, 7);
    CHECK_INT(r.count[LEV_CLEAN_SOC_RANGE], 1);
    CHECK_INT(events_of(&r, LEV_CLEAN_SOC_RANGE, &line), 1);
    CHECK_INT(line, 4);
    CHECK_NEAR(c.q[LEV_LOG_SOC][2], 1.01, 1e-12); /* flagged, kept */
    lev_log_free(&c);
    lev_clean_report_free(&r);
    lev_log_free(&g);

    /* altitude: a held -111 m glitch of 3 rows between 140 and 142 m is
     * replaced by the line between its ends; a step of 40 m that stays is
     * a new level; the hill of 15 m steps is no glitch */
    CHECK_INT(parse("time_s,speed_kmh,alt_m\n0,36,140\n1,36,140\n"
                    "2,36,-111\n3,36,-111\n4,36,-111\n5,36,142\n6,36,142\n"
                    "7,36,157\n8,36,172\n9,36,187\n10,36,227\n11,36,227\n",
                    NULL, &g, &err),
              LEV_OK);
    CHECK_INT(lev_log_clean(&g, NULL, &c, &r, &err), LEV_OK);
    CHECK_INT(r.count[LEV_CLEAN_ALT_GLITCH], 3);
    CHECK_INT(events_of(&r, LEV_CLEAN_ALT_GLITCH, &line), 3);
    CHECK_INT(line, 4);
    CHECK_NEAR(c.q[LEV_LOG_ALT][2], 140.0 + 2.0 * 1.0 / 4.0, 1e-12);
    CHECK_NEAR(c.q[LEV_LOG_ALT][4], 140.0 + 2.0 * 3.0 / 4.0, 1e-12);
    CHECK_NEAR(c.q[LEV_LOG_ALT][10], 227.0, 0.0);
    lev_log_free(&c);
    lev_clean_report_free(&r);
    lev_log_free(&g);

    /* GPS: a fix at latitude 0 is a glitch; the others are 0.001 deg
     * (111 m) apart every 10 s */
    CHECK_INT(parse("time_s,speed_kmh,lat_deg,lon_deg\n0,40,34.000,-6.7\n"
                    "10,40,34.001,-6.7\n20,40,0,-6.7\n30,40,34.003,-6.7\n"
                    "40,40,34.004,-6.7\n",
                    NULL, &g, &err),
              LEV_OK);
    CHECK_INT(lev_log_clean(&g, NULL, &c, &r, &err), LEV_OK);
    CHECK_INT(r.count[LEV_CLEAN_GPS_GLITCH], 1);
    CHECK_INT(events_of(&r, LEV_CLEAN_GPS_GLITCH, &line), 1);
    CHECK_INT(line, 4);
    lev_gps_report p;
    double vg[5];
    CHECK_INT(lev_log_gps_compare(&c, vg, &p, &err), LEV_OK);
    CHECK_INT(p.n_fixes, 4);
    CHECK_INT(p.n_glitches, 1);
    double d1 = lev_haversine_m(34.0, -6.7, 34.001, -6.7);
    CHECK_NEAR(p.distance_gps_m, 4.0 * d1, 1e-6 * d1);
    CHECK_NEAR(p.distance_sensor_m, 40.0 / 3.6 * 40.0, 1e-9);
    CHECK_NEAR(vg[1], d1 / 10.0, 1e-9);
    CHECK_NEAR(vg[3], d1 / 10.0 * 2.0 / 2.0, 1e-9); /* 2 d1 over 20 s */
    CHECK_NEAR(p.fix_interval_median_s, 10.0, 0.0);
    /* sensor 11.111 m/s, GPS 11.12 m/s: bias and RMS are that difference */
    CHECK_NEAR(p.bias_mps, d1 / 10.0 - 40.0 / 3.6, 1e-9);
    CHECK_NEAR(p.rms_interval_mps, fabs(d1 / 10.0 - 40.0 / 3.6), 1e-9);
    CHECK_NEAR(p.distance_diff_pct,
               100.0 * (4.0 * d1 - 40.0 / 3.6 * 40.0) / (40.0 / 3.6 * 40.0),
               1e-9);
    lev_log_free(&c);
    lev_clean_report_free(&r);
    lev_log_free(&g);

    /* a log without GPS */
    CHECK_INT(parse("time_s,speed_kmh\n0,1\n1,2\n", NULL, &g, &err), LEV_OK);
    CHECK_INT(lev_log_gps_compare(&g, NULL, &p, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "no GPS position");
    lev_log_free(&g);
}

static void test_grade(void)
{
    /* 10 m/s, the altitude climbing 1 m a second in steps of 2 m held two
     * rows: 10 % over the window, not 20 % and 0 % by turns */
    char text[4096] = "time_s,speed_mps,alt_m\n";
    for (int i = 0; i <= 60; i++)
        snprintf(text + strlen(text), sizeof text - strlen(text), "%d,10,%d\n",
                 i, 100 + 2 * (i / 2));
    lev_log g;
    lev_error err;
    CHECK_INT(parse(text, NULL, &g, &err), LEV_OK);
    double gr[61];
    CHECK_INT(lev_log_grade(&g, 0, 100.0, gr, &err), LEV_OK);
    for (int i = 10; i <= 50; i++)
        CHECK_NEAR(gr[i], atan(0.1), 0.002);
    CHECK_NEAR(gr[0], atan(0.1), 0.02); /* the window clipped at the start */
    CHECK_INT(lev_log_grade(&g, 0, 0.0, gr, &err), LEV_E_INVALID);
    lev_log_free(&g);
    CHECK_INT(parse("time_s,speed_kmh\n0,1\n1,2\n", NULL, &g, &err), LEV_OK);
    CHECK_INT(lev_log_grade(&g, 0, 100.0, gr, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "no altitude");
    lev_log_free(&g);
}

static void test_haversine(void)
{
    /* one degree of a meridian is 2 pi R / 360 */
    double r = 6371008.8;
    CHECK_NEAR(lev_haversine_m(10.0, 20.0, 11.0, 20.0), 2.0 * TEST_PI * r / 360.0,
               1e-6);
    /* along a parallel: cos(lat) shorter (small angle) */
    double d = lev_haversine_m(60.0, 0.0, 60.0, 0.001);
    CHECK_NEAR(d, 2.0 * TEST_PI * r / 360.0 * 0.001 * 0.5, 1e-4);
    CHECK_NEAR(lev_haversine_m(0.0, 0.0, 0.0, 180.0), TEST_PI * r, 1e-6);
    CHECK_NEAR(lev_haversine_m(45.0, 7.0, 45.0, 7.0), 0.0, 0.0);
}

/* ------------------------------------------------------------------ */
/* The shipped real logs                                                */
/* ------------------------------------------------------------------ */

static void test_real_logs(void)
{
    lev_log g, c;
    lev_clean_report r;
    lev_error err;
    lev_log_mapping m;
    int line;

    /* Twizy, rows 1-900 of T1_06_30_2021_1: a 20 s gap before line 233 and
     * a held -111 m altitude over lines 405-444 */
    const char *t1 =
        LEVSIM_SOURCE_DIR "/data/logs/twizy_T1_06_30_2021_1_rows1-900.csv";
    lev_log_mapping_init(&m);
    CHECK_INT(lev_log_mapping_load(LEVSIM_SOURCE_DIR "/data/logs/twizy.map",
                                   &m, &err),
              LEV_OK);
    CHECK_INT(lev_log_load(t1, &m, &g, &err), LEV_OK);
    CHECK_INT(g.n, 900);
    CHECK_INT(lev_log_clean(&g, NULL, &c, &r, &err), LEV_OK);
    CHECK_INT(r.rows_kept, 900);
    CHECK_INT(r.count[LEV_CLEAN_GAP], 1);
    CHECK_NEAR(r.gap_max_s, 20.0, 0.0);
    CHECK_INT(r.gap_max_line, 233);
    CHECK_INT(r.count[LEV_CLEAN_ALT_GLITCH], 40);
    CHECK_INT(events_of(&r, LEV_CLEAN_ALT_GLITCH, &line), 40);
    CHECK_INT(line, 405);
    for (size_t i = 0; i < c.n; i++)
        CHECK_(c.q[LEV_LOG_ALT][i] > 0.0, "altitude %g at line %d",
               c.q[LEV_LOG_ALT][i], c.line[i]);
    CHECK(r.count[LEV_CLEAN_GPS_GLITCH] >= 1);
    lev_gps_report p;
    CHECK_INT(lev_log_gps_compare(&c, NULL, &p, &err), LEV_OK);
    CHECK(p.n_fixes > 50);
    lev_log_free(&c);
    lev_clean_report_free(&r);
    /* split at the gap: two parts */
    lev_clean_options o;
    lev_clean_options_default(&o);
    o.gap_mode = LEV_GAP_SPLIT;
    CHECK_INT(lev_log_clean(&g, &o, &c, &r, &err), LEV_OK);
    CHECK_INT(r.n_segments, 2);
    CHECK_INT(c.line[c.seg_start[1]], 233);
    lev_log_free(&c);
    lev_clean_report_free(&r);
    lev_log_free(&g);

    /* Twizy T3_05_25_2021_1, whole: 961 rows, no gap, 13.831 km in the
     * dataset's trip summary */
    CHECK_INT(lev_log_load(LEVSIM_SOURCE_DIR
                           "/data/logs/twizy_T3_05_25_2021_1.csv",
                           NULL, &g, &err),
              LEV_OK);
    CHECK_INT(lev_log_clean(&g, NULL, &c, &r, &err), LEV_OK);
    CHECK_INT(r.rows_kept, 961);
    CHECK_INT(r.count[LEV_CLEAN_GAP], 0);
    CHECK_REL(r.distance_sensor_m, 13831.0, 0.002);
    CHECK_NEAR(c.q[LEV_LOG_SOC][0], 0.562, 1e-12);
    lev_log_free(&c);
    lev_clean_report_free(&r);
    lev_log_free(&g);

    /* Changchun trip 22: the mapping gives the current's sign; the net
     * battery energy per km matches the dataset's 122.8 Wh/km */
    lev_log_mapping_init(&m);
    CHECK_INT(lev_log_mapping_load(LEVSIM_SOURCE_DIR
                                   "/data/logs/changchun.map",
                                   &m, &err),
              LEV_OK);
    CHECK_INT(lev_log_load(LEVSIM_SOURCE_DIR
                           "/data/logs/changchun_trip_022.csv",
                           &m, &g, &err),
              LEV_OK);
    CHECK_INT(lev_log_clean(&g, NULL, &c, &r, &err), LEV_OK);
    CHECK_INT(r.rows_kept, 823);
    double e = 0.0;
    const double *t = c.q[LEV_LOG_TIME], *i_a = c.q[LEV_LOG_CURRENT],
                 *u = c.q[LEV_LOG_VOLTAGE];
    for (size_t k = 1; k < c.n; k++)
        e += 0.5 * (i_a[k] * u[k] + i_a[k - 1] * u[k - 1]) * (t[k] - t[k - 1]);
    CHECK_REL(e / 3600.0 / (r.distance_sensor_m / 1000.0), 122.8, 0.01);
    CHECK_REL(r.distance_sensor_m, 14230.0, 0.002);
    lev_log_free(&c);
    lev_clean_report_free(&r);
    lev_log_free(&g);
}

/* Empty fields: short runs bridged linearly in time and counted, long ones
 * drop the quantity with their line, the speed's refuse the log, the
 * time's are an error. */
static void test_empty_fields(void)
{
    lev_log g;
    lev_error err;
    /* soc empty on lines 3, 5, 6; time steps 1, 1, 2, 1, 1 s */
    CHECK_INT(parse("time_s,speed_kmh,soc_pct,alt_m\n"
                    "0,0,90,10\n1,36,,\n2,36,89,\n4,36,,\n5,36,,\n6,36,86,\n"
                    "7,36,85,\n8,0,85,\n",
                    NULL, &g, &err),
              LEV_OK);
    const double *soc = g.q[LEV_LOG_SOC];
    CHECK(soc != NULL);
    if (soc) {
        CHECK_NEAR(soc[1], 0.895, 1e-12);            /* halfway in time */
        CHECK_NEAR(soc[3], 0.89 - 0.03 * 2.0 / 4.0, 1e-12);
        CHECK_NEAR(soc[4], 0.89 - 0.03 * 3.0 / 4.0, 1e-12);
        CHECK_NEAR(soc[5], 0.86, 0.0);               /* values kept */
    }
    CHECK_INT((int)g.empty_bridged[LEV_LOG_SOC], 3);
    CHECK_INT(g.empty_line[LEV_LOG_SOC], 3);
    CHECK_INT(g.empty_dropped[LEV_LOG_SOC], 0);
    /* the altitude is empty from line 3 to the end: dropped, line kept */
    CHECK(g.q[LEV_LOG_ALT] == NULL);
    CHECK_INT(g.empty_dropped[LEV_LOG_ALT], 1);
    CHECK_INT(g.empty_line[LEV_LOG_ALT], 3);
    CHECK_INT((int)g.empty_bridged[LEV_LOG_SPEED], 0);
    /* the cleaned log keeps the record */
    lev_log c;
    lev_clean_report rep;
    CHECK_INT(lev_log_clean(&g, NULL, &c, &rep, &err), LEV_OK);
    CHECK_INT(c.empty_dropped[LEV_LOG_ALT], 1);
    CHECK_INT((int)c.empty_bridged[LEV_LOG_SOC], 3);
    /* a trip made from it knows the altitude was dropped, where */
    lev_trip t;
    CHECK_INT(lev_trip_from_log(&c, NULL, &t, &err), LEV_OK);
    CHECK_INT(t.dropped_line[LEV_LOG_ALT], 3);
    CHECK_INT(t.dropped_line[LEV_LOG_SOC], 0);
    lev_trip_free(&t);
    lev_clean_report_free(&rep);
    lev_log_free(&c);
    lev_log_free(&g);
    /* five in a row are bridged, six drop the column */
    CHECK_INT(parse("time_s,speed_kmh,soc_pct\n0,0,90\n1,1,\n2,1,\n3,1,\n4,1,\n"
                    "5,1,\n6,1,80\n",
                    NULL, &g, &err),
              LEV_OK);
    CHECK_INT((int)g.empty_bridged[LEV_LOG_SOC], 5);
    CHECK_NEAR(g.q[LEV_LOG_SOC][3], 0.85, 1e-12);
    lev_log_free(&g);
    CHECK_INT(parse("time_s,speed_kmh,soc_pct\n0,0,90\n1,1,\n2,1,\n3,1,\n4,1,\n"
                    "5,1,\n6,1,\n7,1,80\n",
                    NULL, &g, &err),
              LEV_OK);
    CHECK(g.q[LEV_LOG_SOC] == NULL);
    CHECK_INT(g.empty_line[LEV_LOG_SOC], 3);
    lev_log_free(&g);
    /* the speed cannot be dropped: refused with the run's first line */
    CHECK_INT(parse("time_s,speed_kmh\n0,0\n1,\n2,\n3,\n4,\n5,\n6,\n7,1\n",
                    NULL, &g, &err),
              LEV_E_PARSE);
    CHECK_CONTAINS(err.message, "t.csv:3: speed_kmh: empty fields: 6 in a row");
    CHECK_INT(parse("time_s,speed_kmh\n0,0\n1,2\n2,\n3,1\n", NULL, &g, &err),
              LEV_OK);
    CHECK_NEAR(g.q[LEV_LOG_SPEED][2], 1.5 / 3.6, 1e-12);
    lev_log_free(&g);
    /* time must be full */
    CHECK_INT(parse("time_s,speed_kmh\n0,0\n,2\n2,1\n", NULL, &g, &err), LEV_E_PARSE);
    CHECK_CONTAINS(err.message, "t.csv:3: time_s: empty field");
}

/* A posted speed limit (speed_limit_kmh, found by name) is a step along
 * the road: resampled to the trip's step and bridged over empty fields it
 * keeps the values the log gives, never one between two limits (0, none
 * known, and 50 km/h must not make 25). */
static void test_speed_limit_held(void)
{
    char path[512];
    snprintf(path, sizeof path, "%s/limit_log.csv", LEVSIM_TEST_TMP);
    FILE *f = fopen(path, "w");
    CHECK(f != NULL);
    if (!f)
        return;
    fputs("time_s,speed_kmh,speed_limit_kmh\n", f);
    for (int i = 0; i < 600; i++) {
        double lim = (i / 37) % 2 ? 50.0 : 0.0; /* switches between the 1 s steps */
        if (i % 97 == 5) /* an empty field, bridged */
            fprintf(f, "%.1f,%.2f,\n", 0.6 * i, 30.0 + 20.0 * sin(0.02 * i));
        else
            fprintf(f, "%.1f,%.2f,%g\n", 0.6 * i, 30.0 + 20.0 * sin(0.02 * i), lim);
    }
    fclose(f);
    lev_trip *t = malloc(sizeof *t);
    lev_error err;
    int st = lev_trip_load(path, NULL, NULL, t, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    if (!st) {
        CHECK(t->speed_limit_mps != NULL);
        int bad = 0, zero = 0, fifty = 0;
        for (size_t i = 0; t->speed_limit_mps && i < t->cycle.n; i++) {
            double l = t->speed_limit_mps[i] * 3.6;
            zero += l == 0.0;
            fifty += fabs(l - 50.0) < 1e-9;
            bad += !(l == 0.0 || fabs(l - 50.0) < 1e-9);
        }
        CHECK_(bad == 0 && zero > 50 && fifty > 50, "%d resampled limits between "
               "the log's (%d at 0, %d at 50)", bad, zero, fifty);
        lev_trip_free(t);
    }
    free(t);
}

int main(void)
{
    test_speed_limit_held();
    test_empty_fields();
    test_read();
    test_read_errors();
    test_clean_time();
    test_clean_gaps();
    test_clean_values();
    test_haversine();
    test_grade();
    test_real_logs();
    return CHECK_DONE();
}
