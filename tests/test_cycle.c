/* Drive cycles: built-in data against data/cycles/check_figures.csv, the
 * resampling, grades and the CSV reader's error reports. */
#include "check.h"
#include "levsim/levsim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef LEVSIM_SOURCE_DIR
#error "compile with -DLEVSIM_SOURCE_DIR=\"...\""
#endif
#ifndef LEVSIM_TEST_TMP
#error "compile with -DLEVSIM_TEST_TMP=\"...\""
#endif

#define KMH (1.0 / 3.6)

/* ------------------------------------------------------------------ */
/* check_figures.csv                                                    */
/* ------------------------------------------------------------------ */

typedef struct figures {
    char cycle[64];
    long n_samples;
    double duration_s, dist_rect_km, v_max_kmh, speed_sum_kmh;
} figures;

#define MAX_FIGURES 64

/* Reads the columns used here, by header name. Returns the row count. */
static int read_figures(figures *rows, int max)
{
    const char *path = LEVSIM_SOURCE_DIR "/data/cycles/check_figures.csv";
    FILE *f = fopen(path, "r");
    CHECK_(f != NULL, "cannot open %s", path);
    if (!f)
        return 0;
    char line[1024];
    int col_n = -1, col_dur = -1, col_dist = -1, col_vmax = -1, col_sum = -1;
    int count = 0, header = 1;
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = '\0';
        if (!line[0])
            continue;
        char *fields[32];
        int nf = 0;
        for (char *p = line; nf < 32;) {
            fields[nf++] = p;
            char *comma = strchr(p, ',');
            if (!comma)
                break;
            *comma = '\0';
            p = comma + 1;
        }
        if (header) {
            for (int i = 0; i < nf; i++) {
                if (!strcmp(fields[i], "n_samples")) col_n = i;
                if (!strcmp(fields[i], "duration_s")) col_dur = i;
                if (!strcmp(fields[i], "dist_rect_km")) col_dist = i;
                if (!strcmp(fields[i], "v_max_kmh")) col_vmax = i;
                if (!strcmp(fields[i], "speed_sum_kmh")) col_sum = i;
            }
            CHECK(col_n > 0 && col_dur > 0 && col_dist > 0 && col_vmax > 0 &&
                  col_sum > 0);
            header = 0;
            continue;
        }
        if (count >= max || col_n < 0 || col_dur < 0 || col_dist < 0 ||
            col_vmax < 0 || col_sum < 0 || nf <= col_sum)
            continue;
        figures *r = &rows[count++];
        snprintf(r->cycle, sizeof r->cycle, "%s", fields[0]);
        r->n_samples = strtol(fields[col_n], NULL, 10);
        r->duration_s = strtod(fields[col_dur], NULL);
        r->dist_rect_km = strtod(fields[col_dist], NULL);
        r->v_max_kmh = strtod(fields[col_vmax], NULL);
        r->speed_sum_kmh = strtod(fields[col_sum], NULL);
    }
    fclose(f);
    return count;
}

static double vmax_mps(const lev_cycle *c)
{
    double m = 0.0;
    for (size_t i = 0; i < c->n; i++)
        if (c->speed_mps[i] > m)
            m = c->speed_mps[i];
    return m;
}

/* ------------------------------------------------------------------ */
/* Built-in cycles                                                      */
/* ------------------------------------------------------------------ */

static void test_builtin_figures(void)
{
    static figures rows[MAX_FIGURES];
    int nrows = read_figures(rows, MAX_FIGURES);
    CHECK(nrows >= 20);

    const char *const *names = lev_cycle_builtin_names();
    CHECK(names != NULL);
    if (!names)
        return;
    int count = 0;
    for (const char *const *nm = names; *nm; nm++) {
        count++;
        const char *name = *nm;
        for (const char *const *other = names; other < nm; other++)
            CHECK_(strcmp(*other, name) != 0, "duplicate name %s", name);

        lev_cycle c = {0};
        lev_error err;
        lev_error_clear(&err);
        int rc = lev_cycle_builtin(name, 1.0, &c, &err);
        CHECK_(rc == LEV_OK, "%s: %s", name, err.message);
        if (rc)
            continue;
        CHECK_(strcmp(c.name, name) == 0, "name %s, expected %s", c.name,
               name);
        CHECK(c.grade_rad == NULL);
        CHECK_NEAR(c.dt_s, 1.0, 0.0);

        const figures *fig = NULL;
        for (int i = 0; i < nrows; i++)
            if (!strcmp(rows[i].cycle, name))
                fig = &rows[i];
        CHECK_(fig != NULL, "%s has no row in check_figures.csv", name);
        if (fig) {
            double dist_km = lev_cycle_distance_m(&c) / 1000.0;
            CHECK_INT(c.n, fig->n_samples);
            CHECK_NEAR((double)(c.n - 1) * c.dt_s, fig->duration_s, 1e-9);
            /* the brief's criterion: the 4-decimal figure within 1 m */
            CHECK_NEAR(dist_km, fig->dist_rect_km, 1e-3);
            /* and the published speed sum (1 s steps), which is rounded to
             * 0.1 km/h*s (the US cycles have 7-decimal speeds) */
            CHECK_NEAR(dist_km, fig->speed_sum_kmh / 3600.0, 0.05 / 3600.0 + 1e-9);
            /* v_max is rounded to 0.01 km/h in the file (US06: 80.3 mph =
             * 129.2303 km/h) */
            CHECK_NEAR(vmax_mps(&c) * 3.6, fig->v_max_kmh, 0.005 + 1e-9);
            CHECK(c.speed_mps[0] == 0.0 && c.speed_mps[c.n - 1] == 0.0);
        }

        /* the description carries the figures of the data and the aliases,
         * and every alias leads back to this cycle */
        const char *desc = lev_cycle_builtin_describe(name);
        CHECK_(desc != NULL, "%s has no description", name);
        if (desc) {
            char fig_text[64];
            snprintf(fig_text, sizeof fig_text, "%.0f s, %.3f km",
                     (double)(c.n - 1) * c.dt_s,
                     lev_cycle_distance_m(&c) / 1000.0);
            CHECK_CONTAINS(desc, fig_text);
            CHECK(strchr(desc, '\n') == NULL);
            const char *al = strstr(desc, "; aliases: ");
            if (al) {
                char buf[256];
                snprintf(buf, sizeof buf, "%s", al + strlen("; aliases: "));
                for (char *tok = strtok(buf, ", "); tok;
                     tok = strtok(NULL, ", ")) {
                    CHECK_(lev_cycle_builtin_describe(tok) == desc,
                           "alias '%s' does not lead to %s", tok, name);
                    lev_cycle a = {0};
                    rc = lev_cycle_builtin(tok, 1.0, &a, &err);
                    CHECK_(rc == LEV_OK && !strcmp(a.name, name),
                           "alias '%s': %s", tok, a.name);
                    lev_cycle_free(&a);
                }
            }
        }

        /* the shipped file, read from disk, is the same cycle: the built-in
         * text is the CSV and goes through the same parser */
        char path[512];
        snprintf(path, sizeof path, "%s/data/cycles/%s.csv", LEVSIM_SOURCE_DIR,
                 name);
        lev_cycle f = {0};
        rc = lev_cycle_load(path, 1.0, &f, &err);
        CHECK_(rc == LEV_OK, "%s: %s", path, err.message);
        if (rc == LEV_OK) {
            CHECK_(!strcmp(f.name, name), "file name %s", f.name);
            CHECK_INT(f.n, c.n);
            int same = f.n == c.n;
            for (size_t i = 0; same && i < c.n; i++)
                same = f.speed_mps[i] == c.speed_mps[i];
            CHECK_(same, "%s: file and built-in differ", name);
        }
        lev_cycle_free(&f);
        lev_cycle_free(&c);
    }
    CHECK_INT(count, 21);
}

static void expect_builtin(const char *query, const char *name)
{
    lev_cycle c = {0};
    lev_error err;
    int rc = lev_cycle_builtin(query, 1.0, &c, &err);
    CHECK_(rc == LEV_OK, "'%s': %s", query, rc ? err.message : "");
    CHECK_(rc || !strcmp(c.name, name), "'%s' gave %s, expected %s", query,
           c.name, name);
    lev_cycle_free(&c);
}

static void test_builtin_lookup(void)
{
    expect_builtin("ECE15", "ECE15");
    expect_builtin("ece15", "ECE15");
    expect_builtin("ece", "ECE15");
    expect_builtin("ECE-15", "ECE15");
    expect_builtin("udc", "ECE15x4_UDC");
    expect_builtin("4xECE15", "ECE15x4_UDC");
    expect_builtin("eudc", "EUDC");
    expect_builtin("nedc", "NEDC");
    expect_builtin("wmtc1", "WMTC_PART1");
    expect_builtin("wmtc-part1", "WMTC_PART1");
    expect_builtin("wmtc1-reduced", "WMTC_PART1_REDUCED");
    expect_builtin("wmtc-part1-reduced", "WMTC_PART1_REDUCED");
    expect_builtin("Wmtc_Part1_Reduced", "WMTC_PART1_REDUCED");
    expect_builtin("wltc1", "WLTC_CLASS1");
    expect_builtin("wltc2", "WLTC_CLASS2");
    expect_builtin("wltc3b", "WLTC_CLASS3B");
    expect_builtin("udds", "UDDS");
    expect_builtin("ftp75", "FTP75");
    expect_builtin("hwfet", "HWFET");
    expect_builtin("us06", "US06");
    expect_builtin("artemis-urban", "ARTEMIS_URBAN");
    expect_builtin("artemis-rural", "ARTEMIS_RURAL");
    expect_builtin("artemis-motorway130", "ARTEMIS_MOTORWAY130");

    /* unknown: the message says what exists */
    lev_cycle c = {0};
    lev_error err;
    lev_error_clear(&err);
    int rc = lev_cycle_builtin("wmtc9", 1.0, &c, &err);
    CHECK_INT(rc, LEV_E_UNKNOWN);
    CHECK_CONTAINS(err.message, "unknown built-in cycle 'wmtc9'");
    CHECK_CONTAINS(err.message, "ECE15");
    CHECK_CONTAINS(err.message, "ARTEMIS_MOTORWAY130");
    CHECK_CONTAINS(err.message, "docs/cycles.md");
    CHECK_CONTAINS(err.message, "levsim cycles");
    CHECK(c.speed_mps == NULL && c.n == 0);
    rc = lev_cycle_builtin("a-very-long-name-that-does-not-exist-anywhere-at-all"
                           "-really-not", 1.0, &c, &err);
    CHECK_INT(rc, LEV_E_UNKNOWN);
    CHECK_CONTAINS(err.message, "ARTEMIS_MOTORWAY130"); /* not truncated */
    CHECK(lev_cycle_builtin_describe("wmtc9") == NULL);
    CHECK(lev_cycle_builtin_describe(NULL) == NULL);
    CHECK_INT(lev_cycle_builtin(NULL, 1.0, &c, &err), LEV_E_INVALID);
}

/* ------------------------------------------------------------------ */
/* Resampling                                                           */
/* ------------------------------------------------------------------ */

static void test_resample_half_second(const char *name)
{
    lev_cycle a = {0}, b = {0};
    lev_error err;
    CHECK_INT(lev_cycle_builtin(name, 1.0, &a, &err), LEV_OK);
    CHECK_INT(lev_cycle_builtin(name, 0.5, &b, &err), LEV_OK);
    if (!a.speed_mps || !b.speed_mps) {
        lev_cycle_free(&a);
        lev_cycle_free(&b);
        return;
    }
    CHECK_INT(b.n, 2 * (a.n - 1) + 1);
    CHECK_NEAR(b.dt_s, 0.5, 0.0);
    int nodes = 1, mids = 1;
    for (size_t i = 0; i < a.n; i++)
        nodes = nodes && b.speed_mps[2 * i] == a.speed_mps[i];
    for (size_t i = 0; i + 1 < a.n; i++)
        mids = mids && fabs(b.speed_mps[2 * i + 1] -
                            0.5 * (a.speed_mps[i] + a.speed_mps[i + 1])) <
                           1e-12;
    CHECK_(nodes, "%s: 0.5 s samples miss the 1 Hz nodes", name);
    CHECK_(mids, "%s: 0.5 s midpoints are not the linear interpolation", name);
    /* With linear interpolation, sum(v * 0.5 s) on the half grid is
     * 0.5 * (S + S - (v_0 + v_N) / 2) = S - (v_0 + v_N) / 4 where S is the
     * 1 Hz sum: identical because every cycle starts and ends at rest, so
     * only floating-point rounding (~1e-15 relative) remains. */
    CHECK_REL(lev_cycle_distance_m(&b), lev_cycle_distance_m(&a), 1e-12);
    lev_cycle_free(&a);
    lev_cycle_free(&b);
}

static void test_resample(void)
{
    test_resample_half_second("ECE15");
    test_resample_half_second("NEDC");
    test_resample_half_second("WMTC_PART1_REDUCED");
    test_resample_half_second("US06");

    /* 0.1 s: not exact in binary, n = floor(T/dt + 1e-9) + 1 still lands on
     * the last second; distance again equal (rest at both ends) up to
     * rounding of the interpolation weights */
    lev_cycle a = {0}, b = {0};
    lev_error err;
    CHECK_INT(lev_cycle_builtin("ECE15", 1.0, &a, &err), LEV_OK);
    CHECK_INT(lev_cycle_builtin("ECE15", 0.1, &b, &err), LEV_OK);
    CHECK_INT(b.n, 1951);
    CHECK_REL(lev_cycle_distance_m(&b), lev_cycle_distance_m(&a), 1e-9);
    if (b.n == 1951 && a.n == 196) {
        CHECK_NEAR(b.speed_mps[130], a.speed_mps[13], 1e-12); /* t = 13 s */
        /* t = 12.5 s: halfway between 3.75 and 7.5 km/h */
        CHECK_NEAR(b.speed_mps[125], 5.625 * KMH, 1e-12);
    }
    lev_cycle_free(&b);

    /* 2 s: every other 1 Hz sample, T = 195 s -> t = 0 .. 194 s */
    CHECK_INT(lev_cycle_builtin("ECE15", 2.0, &b, &err), LEV_OK);
    CHECK_INT(b.n, 98);
    int nodes = b.n == 98;
    for (size_t i = 0; nodes && i < b.n; i++)
        nodes = b.speed_mps[i] == a.speed_mps[2 * i];
    CHECK(nodes);
    lev_cycle_free(&a);
    lev_cycle_free(&b);
}

static void test_irregular(void)
{
    /* nodes (0 s, 0), (1.5 s, 9), (4 s, 36), (4.5 s, 18) km/h, dt 1 s:
     * t=1: 9 * 1/1.5 = 6;   t=2: 9 + 27 * 0.5/2.5 = 14.4
     * t=3: 9 + 27 * 1.5/2.5 = 25.2;  t=4: 36 (a node); T = 4.5 -> n = 5 */
    const char *text = "time_s,speed_kmh\n0,0\n1.5,9\n4,36\n4.5,18\n";
    lev_cycle c = {0};
    lev_error err;
    int rc = lev_cycle_parse_csv(text, "irregular.csv", 1.0, &c, &err);
    CHECK_INT(rc, LEV_OK);
    CHECK_INT(c.n, 5);
    if (c.n == 5) {
        CHECK_NEAR(c.speed_mps[0], 0.0, 1e-12);
        CHECK_NEAR(c.speed_mps[1], 6.0 * KMH, 1e-12);
        CHECK_NEAR(c.speed_mps[2], 14.4 * KMH, 1e-12);
        CHECK_NEAR(c.speed_mps[3], 25.2 * KMH, 1e-12);
        CHECK_NEAR(c.speed_mps[4], 36.0 * KMH, 1e-12);
        /* (6 + 14.4 + 25.2 + 36) km/h * 1 s */
        CHECK_NEAR(lev_cycle_distance_m(&c), 81.6 * KMH, 1e-9);
    }
    CHECK(!strcmp(c.name, "irregular"));
    lev_cycle_free(&c);

    /* same at 0.25 s: t = 4.25 s lies halfway between 36 and 18 -> 27 */
    rc = lev_cycle_parse_csv(text, "irregular.csv", 0.25, &c, &err);
    CHECK_INT(rc, LEV_OK);
    CHECK_INT(c.n, 19);
    if (c.n == 19) {
        CHECK_NEAR(c.speed_mps[17], 27.0 * KMH, 1e-12);
        CHECK_NEAR(c.speed_mps[18], 18.0 * KMH, 1e-12);
        CHECK_NEAR(c.speed_mps[6], 9.0 * KMH, 1e-12); /* node at 1.5 s */
    }
    lev_cycle_free(&c);

    /* first time not zero: shifted to start at 0; t_s and speed_mps names,
     * header case and blanks around fields are accepted */
    rc = lev_cycle_parse_csv(" T_S , Speed_Mps \n10 , 0\n11,1  \n12.5,4\n",
                             "dir/sub/late.start.csv", 0.5, &c, &err);
    CHECK_INT(rc, LEV_OK);
    CHECK_INT(c.n, 6);
    if (c.n == 6) {
        CHECK_NEAR(c.speed_mps[0], 0.0, 0.0);
        CHECK_NEAR(c.speed_mps[1], 0.5, 1e-12);
        CHECK_NEAR(c.speed_mps[2], 1.0, 1e-12);
        CHECK_NEAR(c.speed_mps[3], 2.0, 1e-12);
        CHECK_NEAR(c.speed_mps[5], 4.0, 1e-12);
    }
    CHECK_(!strcmp(c.name, "late.start"), "name %s", c.name);
    lev_cycle_free(&c);

    /* a last time that is not a multiple of dt: the tail is dropped */
    rc = lev_cycle_parse_csv("time_s,speed_kmh\n0,0\n2.9,3.6\n", NULL, 1.0,
                             &c, &err);
    CHECK_INT(rc, LEV_OK);
    CHECK_INT(c.n, 3);
    if (c.n == 3)
        CHECK_NEAR(c.speed_mps[2], 2.0 / 2.9, 1e-12);
    CHECK(!strcmp(c.name, "cycle"));
    lev_cycle_free(&c);
}

/* ------------------------------------------------------------------ */
/* Grade                                                                */
/* ------------------------------------------------------------------ */

static void test_grade(void)
{
    lev_cycle c = {0};
    lev_error err;
    int rc = lev_cycle_parse_csv("time_s,speed_kmh,grade_pct\n"
                                 "0,0,0\n1,36,5\n2,36,-10\n",
                                 "g.csv", 0.5, &c, &err);
    CHECK_INT(rc, LEV_OK);
    CHECK(c.grade_rad != NULL);
    CHECK_INT(c.n, 5);
    if (c.grade_rad && c.n == 5) {
        CHECK_NEAR(c.grade_rad[0], 0.0, 1e-15);
        CHECK_NEAR(c.grade_rad[1], 0.5 * atan(0.05), 1e-15);
        CHECK_NEAR(c.grade_rad[2], atan(0.05), 1e-15);   /* 0.049958 rad */
        CHECK_NEAR(c.grade_rad[2], 0.0499583957, 1e-9);
        CHECK_NEAR(c.grade_rad[3], 0.5 * (atan(0.05) + atan(-0.1)), 1e-15);
        CHECK_NEAR(c.grade_rad[4], -0.0996686525, 1e-9); /* atan(-0.1) */
    }
    lev_cycle_free(&c);

    rc = lev_cycle_parse_csv("time_s,speed_kmh,grade_rad\n0,0,0.02\n1,10,-0.03\n",
                             "g.csv", 1.0, &c, &err);
    CHECK_INT(rc, LEV_OK);
    if (c.grade_rad && c.n == 2) {
        CHECK_NEAR(c.grade_rad[0], 0.02, 0.0);
        CHECK_NEAR(c.grade_rad[1], -0.03, 0.0);
    }
    lev_cycle_free(&c);

    /* elevation: ds over each step is the trapezoid of the speeds
     *   step 0->1: ds = (0+10)/2 = 5 m,  dz = 0.5 -> atan(0.1)
     *   step 1->2: ds = 10 m,            dz = 2   -> atan(0.2)
     *   step 2->3: ds = 5 m,             dz = 0.5 -> atan(0.1)
     *   step 3->4: ds = 0 (standing)     -> keeps atan(0.1), dz ignored
     *   step 4->5: ds = 5 m,             dz = 0   -> 0
     *   sample 0 takes the grade of the first moving step: atan(0.1) */
    rc = lev_cycle_parse_csv("time_s,speed_mps,elevation_m\n"
                             "0,0,100\n1,10,100.5\n2,10,102.5\n3,0,103\n"
                             "4,0,103.7\n5,10,103.7\n",
                             "hill.csv", 1.0, &c, &err);
    CHECK_INT(rc, LEV_OK);
    CHECK_INT(c.n, 6);
    if (c.grade_rad && c.n == 6) {
        CHECK_NEAR(c.grade_rad[0], atan(0.1), 1e-12);
        CHECK_NEAR(c.grade_rad[1], atan(0.1), 1e-12);
        CHECK_NEAR(c.grade_rad[2], atan(0.2), 1e-12);
        CHECK_NEAR(c.grade_rad[3], atan(0.1), 1e-12);
        CHECK_NEAR(c.grade_rad[4], atan(0.1), 1e-12);
        CHECK_NEAR(c.grade_rad[5], 0.0, 1e-12);
    }
    lev_cycle_free(&c);

    /* never moving: grade 0 */
    rc = lev_cycle_parse_csv("time_s,speed_kmh,elevation_m\n0,0,5\n1,0,9\n",
                             "flat.csv", 1.0, &c, &err);
    CHECK_INT(rc, LEV_OK);
    if (c.grade_rad && c.n == 2)
        CHECK(c.grade_rad[0] == 0.0 && c.grade_rad[1] == 0.0);
    lev_cycle_free(&c);
}

/* ------------------------------------------------------------------ */
/* Accepted variants: BOM, CRLF, comments, files                        */
/* ------------------------------------------------------------------ */

static void test_accepted(void)
{
    const char *text = "\xEF\xBB\xBF# exported by a logger\r\n"
                       "\r\n"
                       "time_s,speed_kmh\r\n"
                       "0,0\r\n"
                       "# a comment between rows\r\n"
                       "1,7.2\r\n"
                       "2,0"; /* no final line break */
    lev_cycle c = {0};
    lev_error err;
    int rc = lev_cycle_parse_csv(text, "bom.csv", 1.0, &c, &err);
    CHECK_(rc == LEV_OK, "%s", err.message);
    CHECK_INT(c.n, 3);
    if (c.n == 3)
        CHECK_NEAR(c.speed_mps[1], 2.0, 1e-12);
    lev_cycle_free(&c);

    /* the same through a file */
    const char *path = LEVSIM_TEST_TMP "/test_cycle_bom_crlf.csv";
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL);
    if (f) {
        fputs(text, f);
        fclose(f);
        rc = lev_cycle_load(path, 0.5, &c, &err);
        CHECK_(rc == LEV_OK, "%s", err.message);
        CHECK_INT(c.n, 5);
        CHECK_(!strcmp(c.name, "test_cycle_bom_crlf"), "name %s", c.name);
        lev_cycle_free(&c);
        remove(path);
    }

    /* a BOM-less error line number counts every physical line */
    rc = lev_cycle_parse_csv("\xEF\xBB\xBF# c\r\n\r\ntime_s,speed_kmh\r\n0,0\r\n"
                             "\r\n1,-3\r\n",
                             "lines.csv", 1.0, &c, &err);
    CHECK_INT(rc, LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "lines.csv:6: speed_kmh:");
    CHECK_INT(err.line, 6);
    CHECK(!strcmp(err.field, "speed_kmh"));
    CHECK(!strcmp(err.file, "lines.csv"));
}

/* ------------------------------------------------------------------ */
/* Bad input                                                            */
/* ------------------------------------------------------------------ */

/* Parses text as "t.csv" at 1 s and checks the status and two substrings of
 * the message (where, what). */
#define EXPECT_FAIL(text, status, where, what)                                \
    do {                                                                      \
        lev_cycle c_ = {0};                                                   \
        lev_error e_;                                                         \
        lev_error_clear(&e_);                                                 \
        int rc_ = lev_cycle_parse_csv((text), "t.csv", 1.0, &c_, &e_);        \
        CHECK_(rc_ == (status), "status %d (%s), expected %d for: %s", rc_,   \
               e_.message, (int)(status), #text);                             \
        CHECK_CONTAINS(e_.message, (where));                                  \
        CHECK_CONTAINS(e_.message, (what));                                   \
        CHECK(c_.speed_mps == NULL && c_.grade_rad == NULL && c_.n == 0);     \
        lev_cycle_free(&c_);                                                  \
    } while (0)

#define H "time_s,speed_kmh\n"

static void test_bad_input(void)
{
    EXPECT_FAIL("", LEV_E_PARSE, "t.csv:", "no header row");
    EXPECT_FAIL("# nothing\n\n  \n", LEV_E_PARSE, "t.csv:", "no header row");
    EXPECT_FAIL(H, LEV_E_INVALID, "t.csv:1:", "at least 2 samples, found 0");
    EXPECT_FAIL(H "0,0\n", LEV_E_INVALID, "t.csv:2:",
                "at least 2 samples, found 1");

    /* header */
    EXPECT_FAIL("time_s,grade_pct\n0,0\n1,0\n", LEV_E_PARSE,
                "t.csv:1: speed_kmh:", "no speed column (speed_kmh or speed_mps)");
    EXPECT_FAIL("speed_kmh\n0\n1\n", LEV_E_PARSE, "t.csv:1: time_s:",
                "no time column");
    EXPECT_FAIL("time_s,speed_kmh,speed_mps\n0,0,0\n1,0,0\n", LEV_E_PARSE,
                "t.csv:1: speed_mps:", "already given by column 'speed_kmh'");
    EXPECT_FAIL("time_s,t_s,speed_kmh\n0,0,0\n1,1,0\n", LEV_E_PARSE,
                "t.csv:1: t_s:", "repeats the time");
    EXPECT_FAIL("time_s,speed_kmh,grade_pct,elevation_m\n", LEV_E_PARSE,
                "t.csv:1: elevation_m:", "repeats the grade");
    EXPECT_FAIL("time_s,speed_kmh,temp_c\n0,0,20\n1,0,20\n", LEV_E_PARSE,
                "t.csv:1: temp_c:", "unknown column 'temp_c'; accepted columns");
    EXPECT_FAIL("time_s,speed_kmh,temp_c\n", LEV_E_PARSE, "t.csv:1:",
                "grade_pct, grade_rad, elevation_m");
    EXPECT_FAIL("time_s,,speed_kmh\n", LEV_E_PARSE, "t.csv:1:",
                "column 2 has no name");

    /* values */
    EXPECT_FAIL(H "0,0\n1,nan\n2,0\n", LEV_E_INVALID, "t.csv:3: speed_kmh:",
                "'nan' is not a finite number");
    EXPECT_FAIL(H "0,0\n1,NaN\n2,0\n", LEV_E_INVALID, "t.csv:3: speed_kmh:",
                "not a finite number");
    EXPECT_FAIL(H "0,0\ninf,3\n", LEV_E_INVALID, "t.csv:3: time_s:",
                "'inf' is not a finite number");
    EXPECT_FAIL(H "0,0\n1,-inf\n", LEV_E_INVALID, "t.csv:3: speed_kmh:",
                "not a finite number");
    EXPECT_FAIL(H "0,0\n1,1e400\n", LEV_E_INVALID, "t.csv:3: speed_kmh:",
                "not a finite number");
    EXPECT_FAIL(H "0,0\n1,-0.1\n", LEV_E_INVALID, "t.csv:3: speed_kmh:",
                "negative speed");
    EXPECT_FAIL(H "0,0\n1,500.1\n", LEV_E_INVALID, "t.csv:3: speed_kmh:",
                "above the 500 km/h limit");
    EXPECT_FAIL("time_s,speed_mps\n0,0\n1,139\n", LEV_E_INVALID,
                "t.csv:3: speed_mps:", "above the 500 km/h limit");
    EXPECT_FAIL(H "0,0\n1,5\n1,6\n", LEV_E_INVALID, "t.csv:4: time_s:",
                "is not after 1 s of line 3");
    EXPECT_FAIL(H "0,0\n\n2,5\n1,6\n", LEV_E_INVALID, "t.csv:5: time_s:",
                "time 1 s is not after 2 s of line 4");
    EXPECT_FAIL(H "0,0\n1,abc\n", LEV_E_PARSE, "t.csv:3: speed_kmh:",
                "'abc' is not a number");
    EXPECT_FAIL(H "0,0\n1,5 km/h\n", LEV_E_PARSE, "t.csv:3: speed_kmh:",
                "'5 km/h' is not a number");
    EXPECT_FAIL(H "0,0\n1s,5\n", LEV_E_PARSE, "t.csv:3: time_s:",
                "'1s' is not a number");
    EXPECT_FAIL(H "0,0\n1,\n", LEV_E_PARSE, "t.csv:3: speed_kmh:",
                "empty field");
    EXPECT_FAIL("time_s,speed_kmh,grade_rad\n0,0,0\n1,0,1.6\n", LEV_E_INVALID,
                "t.csv:3: grade_rad:", "not between -pi/2 and pi/2");
    EXPECT_FAIL("time_s,speed_kmh,grade_pct\n0,0,0\n1,0,x\n", LEV_E_PARSE,
                "t.csv:3: grade_pct:", "'x' is not a number");

    /* shape of the rows */
    EXPECT_FAIL(H "0,0\n1\n", LEV_E_PARSE, "t.csv:3:",
                "row has 1 fields but the header has 2");
    EXPECT_FAIL(H "0,0\n1,2,3\n", LEV_E_PARSE, "t.csv:3:",
                "row has 3 fields but the header has 2");
    EXPECT_FAIL("time_s,speed_kmh,grade_pct\n0,0,0\n1,2\n", LEV_E_PARSE,
                "t.csv:3:", "row has 2 fields but the header has 3");

    /* separators */
    EXPECT_FAIL("time_s;speed_kmh\n0;0\n1;5\n", LEV_E_PARSE, "t.csv:1:",
                "expected ',' between fields; this looks like a "
                "semicolon-separated file");
    EXPECT_FAIL(H "0;0\n1;5\n", LEV_E_PARSE, "t.csv:2:",
                "semicolon-separated");
    EXPECT_FAIL("time_s,speed_kmh,grade_pct\n0;0,0\n", LEV_E_PARSE,
                "t.csv:2:", "semicolon-separated");
    EXPECT_FAIL("time_s,speed_kmh\n0,0\n1;0,0\n", LEV_E_PARSE,
                "t.csv:3: time_s:", "semicolon-separated");
    EXPECT_FAIL("time_s\tspeed_kmh\n0\t0\n", LEV_E_PARSE, "t.csv:1:",
                "tab-separated");
    /* decimal comma, in a semicolon file and in a comma file */
    EXPECT_FAIL("time_s;speed_kmh\n0;0,0\n1;12,5\n", LEV_E_PARSE, "t.csv:1:",
                "write decimals with '.'");
    EXPECT_FAIL(H "0,0\n1,12,5\n", LEV_E_PARSE, "t.csv:3:",
                "decimal comma");

    /* NULL text, NULL out */
    lev_cycle c = {0};
    lev_error err;
    CHECK_INT(lev_cycle_parse_csv(NULL, "t.csv", 1.0, &c, &err), LEV_E_INVALID);
    CHECK_INT(lev_cycle_parse_csv(H "0,0\n1,1\n", "t.csv", 1.0, NULL, &err),
              LEV_E_INVALID);
    /* no error report: still the status */
    CHECK_INT(lev_cycle_parse_csv(H "0,0\n1,-1\n", "t.csv", 1.0, &c, NULL),
              LEV_E_INVALID);
}

static void test_dt(void)
{
    const double bad[] = {0.0, -1.0, NAN, INFINITY, 10.5};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        lev_cycle c = {0};
        lev_error err;
        lev_error_clear(&err);
        int rc = lev_cycle_parse_csv(H "0,0\n1,1\n", "t.csv", bad[i], &c, &err);
        CHECK_INT(rc, LEV_E_INVALID);
        CHECK_CONTAINS(err.message, "dt_s:");
        CHECK_CONTAINS(err.message, "time step");
        CHECK(!strcmp(err.field, "dt_s"));
        rc = lev_cycle_builtin("ECE15", bad[i], &c, &err);
        CHECK_INT(rc, LEV_E_INVALID);
        CHECK_CONTAINS(err.message, "dt_s:");
        rc = lev_cycle_load(LEVSIM_SOURCE_DIR "/data/cycles/ECE15.csv", bad[i],
                            &c, &err);
        CHECK_INT(rc, LEV_E_INVALID);
        CHECK_CONTAINS(err.message, "dt_s:");
        rc = lev_cycle_alloc(&c, 10, bad[i], &err);
        CHECK_INT(rc, LEV_E_INVALID);
        CHECK(c.speed_mps == NULL);
        lev_cycle_free(&c);
    }
    /* the limit itself is accepted */
    lev_cycle c = {0};
    lev_error err;
    CHECK_INT(lev_cycle_builtin("ECE15", 10.0, &c, &err), LEV_OK);
    CHECK_INT(c.n, 20);
    lev_cycle_free(&c);
}

static void test_files_and_alloc(void)
{
    lev_cycle c = {0};
    lev_error err;
    lev_error_clear(&err);
    const char *path = LEVSIM_TEST_TMP "/no/such/cycle.csv";
    int rc = lev_cycle_load(path, 1.0, &c, &err);
    CHECK_INT(rc, LEV_E_IO);
    CHECK_CONTAINS(err.message, path);
    CHECK_CONTAINS(err.message, "cannot open");
    CHECK(c.speed_mps == NULL);

    /* errors of a loaded file name the file */
    const char *bad = LEVSIM_TEST_TMP "/test_cycle_bad.csv";
    FILE *f = fopen(bad, "wb");
    CHECK(f != NULL);
    if (f) {
        fputs("time_s,speed_kmh\n0,0\n1,fast\n", f);
        fclose(f);
        rc = lev_cycle_load(bad, 1.0, &c, &err);
        CHECK_INT(rc, LEV_E_PARSE);
        CHECK_CONTAINS(err.message, "test_cycle_bad.csv:3: speed_kmh:");
        remove(bad);
    }

    rc = lev_cycle_alloc(&c, 4, 0.5, &err);
    CHECK_INT(rc, LEV_OK);
    CHECK_INT(c.n, 4);
    CHECK(c.grade_rad == NULL);
    if (c.speed_mps) {
        CHECK(c.speed_mps[0] == 0.0 && c.speed_mps[3] == 0.0);
        c.speed_mps[1] = 2.0;
        c.speed_mps[2] = 4.0;
        CHECK_NEAR(lev_cycle_distance_m(&c), 3.0, 1e-15);
    }
    lev_cycle_free(&c);
    CHECK(c.speed_mps == NULL && c.n == 0);
    lev_cycle_free(&c); /* twice: safe */
    lev_cycle_free(NULL);
    CHECK_NEAR(lev_cycle_distance_m(&c), 0.0, 0.0);
    CHECK_INT(lev_cycle_alloc(&c, 0, 1.0, &err), LEV_E_INVALID);
}

/* Arrays give the same cycle as the same samples written as CSV; bad
 * samples are refused with their number. */
static void test_from_samples(void)
{
    enum { N = 57 };
    double t[N], v[N], g[N];
    char *csv = malloc(N * 80 + 64);
    size_t len = (size_t)sprintf(csv, "time_s,speed_mps,grade_rad\n");
    for (int i = 0; i < N; i++) {
        t[i] = 3.0 + 0.7 * i + 0.05 * (i % 3);      /* irregular, not from 0 */
        v[i] = 10.0 * fabs(sin(0.3 * i)) + 0.1 * i;
        g[i] = 0.02 * sin(0.11 * i);
        len += (size_t)sprintf(csv + len, "%.17g,%.17g,%.17g\n", t[i], v[i], g[i]);
    }
    lev_error err;
    for (int k = 0; k < 3; k++) {
        double dt = k == 0 ? 1.0 : k == 1 ? 0.1 : 2.5;
        lev_cycle a, b;
        CHECK(lev_cycle_from_samples("arrays", N, t, v, g, dt, &a, &err) == LEV_OK);
        CHECK(lev_cycle_parse_csv(csv, "text", dt, &b, &err) == LEV_OK);
        CHECK(a.n == b.n && a.n > 10);
        CHECK(a.grade_rad != NULL && b.grade_rad != NULL);
        CHECK(memcmp(a.speed_mps, b.speed_mps, a.n * sizeof(double)) == 0);
        CHECK(memcmp(a.grade_rad, b.grade_rad, a.n * sizeof(double)) == 0);
        CHECK(strcmp(a.name, "arrays") == 0);
        lev_cycle_free(&a);
        lev_cycle_free(&b);
    }
    lev_cycle c;
    CHECK(lev_cycle_from_samples("x", N, t, v, NULL, 1.0, &c, &err) == LEV_OK);
    CHECK(c.grade_rad == NULL);
    lev_cycle_free(&c);
    /* bad samples: their number in the message */
    double keep = v[9];
    v[9] = NAN;
    CHECK(lev_cycle_from_samples("x", N, t, v, NULL, 1.0, &c, &err) == LEV_E_INVALID);
    CHECK(err.line == 10 && strstr(err.message, "sample 10") && strstr(err.message, "finite"));
    v[9] = -1.0;
    CHECK(lev_cycle_from_samples("x", N, t, v, NULL, 1.0, &c, &err) == LEV_E_INVALID);
    CHECK(strstr(err.message, "negative speed") != NULL);
    v[9] = 1e4;
    CHECK(lev_cycle_from_samples("x", N, t, v, NULL, 1.0, &c, &err) == LEV_E_INVALID);
    CHECK(strstr(err.message, "above") != NULL);
    v[9] = keep;
    double tk = t[20];
    t[20] = t[19];
    CHECK(lev_cycle_from_samples("x", N, t, v, NULL, 1.0, &c, &err) == LEV_E_INVALID);
    CHECK(err.line == 21 && strstr(err.message, "increase strictly"));
    t[20] = tk;
    g[5] = 1.0;
    CHECK(lev_cycle_from_samples("x", N, t, v, g, 1.0, &c, &err) == LEV_E_INVALID);
    CHECK(strcmp(err.field, "grade_rad") == 0);
    CHECK(lev_cycle_from_samples("x", 1, t, v, NULL, 1.0, &c, &err) == LEV_E_INVALID);
    CHECK(strstr(err.message, "at least 2 samples") != NULL);
    CHECK(lev_cycle_from_samples("x", N, NULL, v, NULL, 1.0, &c, &err) == LEV_E_INVALID);
    CHECK(lev_cycle_from_samples("x", N, t, v, NULL, 0.0, &c, &err) == LEV_E_INVALID);
    CHECK(lev_cycle_from_samples("x", N, t, v, NULL, 1.0, NULL, &err) == LEV_E_INVALID);
    free(csv);
}

int main(void)
{
    test_builtin_figures();
    test_builtin_lookup();
    test_resample();
    test_irregular();
    test_grade();
    test_accepted();
    test_bad_input();
    test_dt();
    test_files_and_alloc();
    test_from_samples();
    return CHECK_DONE();
}
