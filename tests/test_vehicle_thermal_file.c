/* The [thermal] section of vehicle files: every key into its field, the
 * separable tables over temp_C, the full maps over (SOC, T), the errors
 * (status, line and key), peukert_rated_hours against the final capacity,
 * --set, the parameter layer (--param), and format -> parse round trips of
 * the presets with the temperature model on. */
#include "check.h"

#include "levsim/levsim.h"
#include "levsim/validate.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- helpers --------------------------------------------------------- */

static char *format_alloc(const lev_vehicle *v)
{
    size_t n = lev_vehicle_format(v, NULL, 0);
    char *buf = malloc(n + 1);
    if (!buf)
        return NULL;
    size_t m = lev_vehicle_format(v, buf, n + 1);
    CHECK_INT(m, n);
    return buf;
}

static lev_vehicle *preset(const char *name)
{
    lev_vehicle *v = calloc(1, sizeof *v);
    if (v)
        CHECK_INT(lev_vehicle_preset(name, v, NULL), LEV_OK);
    return v;
}

/* parse over `base` (the default vehicle when NULL) */
static int parse_over(const char *text, const lev_vehicle *base,
                      lev_vehicle *out, lev_vehicle_derived *d, lev_error *err)
{
    lev_vehicle def;
    if (!base) {
        lev_vehicle_default(&def);
        base = &def;
    }
    lev_error_clear(err);
    return lev_vehicle_parse(text, "t.toml", NULL, base, out, d, err);
}

/* The text must fail with `status` and the message hold each substring. */
static void expect_fail(const char *text, int status, const char *s1,
                        const char *s2, const char *s3)
{
    lev_vehicle *v = malloc(sizeof *v);
    if (!v)
        return;
    lev_error err;
    int st = parse_over(text, NULL, v, NULL, &err);
    CHECK_(st == status, "status %d (%s), expected %d, message \"%s\" for:\n%s",
           st, lev_status_name(st), status, err.message, text);
    if (s1)
        CHECK_CONTAINS(err.message, s1);
    if (s2)
        CHECK_CONTAINS(err.message, s2);
    if (s3)
        CHECK_CONTAINS(err.message, s3);
    free(v);
}

/* The override must fail with `status`, name --set and leave v alone. */
static void expect_set_fail(const lev_vehicle *base, const char *assignment,
                            int status, const char *s1, const char *s2)
{
    lev_vehicle *v = malloc(sizeof *v);
    if (!v)
        return;
    memcpy(v, base, sizeof *v);
    lev_error err;
    lev_error_clear(&err);
    int st = lev_vehicle_set(v, assignment, &err);
    CHECK_(st == status, "set '%s': status %d, expected %d (%s)", assignment,
           st, status, err.message);
    CHECK_CONTAINS(err.message, "--set");
    if (s1)
        CHECK_CONTAINS(err.message, s1);
    if (s2)
        CHECK_CONTAINS(err.message, s2);
    CHECK_(memcmp(v, base, sizeof *v) == 0,
           "set '%s' changed the vehicle although it failed", assignment);
    free(v);
}

static void fill1(lev_table1 *t, int n, const double *x, const double *y)
{
    memset(t, 0, sizeof *t);
    t->n = n;
    memcpy(t->x, x, (size_t)n * sizeof(double));
    memcpy(t->y, y, (size_t)n * sizeof(double));
}

static int tables1_equal(const lev_table1 *a, const lev_table1 *b)
{
    return memcmp(a, b, sizeof *a) == 0;
}

/* ---- every key --------------------------------------------------------- */

static const char *EVERY_KEY =
    "[thermal]\n"
    "enabled = 1\n"
    "ambient_C = -7.5\n"
    "temp_C = [-10, 0, 25]\n"
    "ocv_shift_V = [-0.3, -0.1, 0.05]\n"
    "r_factor = [2.5, 1.6, 0.9]\n"
    "capacity_factor = [0.8, 0.9, 1.01]\n"
    "peukert_exponent = 1.2\n"
    "peukert_ref_A = 13.5\n"
    "battery_mass_kg = 171\n"
    "battery_cp_J_per_kgK = 820\n"
    "battery_ua_W_per_K = 3.25\n"
    "battery_ua_cabin_W_per_K = 1.75\n"
    "comfort_C = 22.5\n"
    "deadband_K = 3\n"
    "heating_W_per_K = 111\n"
    "heating_max_W = 2222\n"
    "cooling_W_per_K = 33\n"
    "cooling_max_W = 1444\n";

static void test_every_key(void)
{
    lev_vehicle *v = calloc(1, sizeof *v), *want = calloc(1, sizeof *want);
    if (!v || !want)
        return;
    lev_error err;
    lev_vehicle_derived d;
    int st = parse_over(EVERY_KEY, NULL, v, &d, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_INT(v->thermal, 1);
    CHECK_NEAR(v->ambient_C, -7.5, 0.0);
    CHECK_NEAR(v->peukert_exponent, 1.2, 0.0);
    CHECK_NEAR(v->peukert_ref_A, 13.5, 0.0);
    CHECK_NEAR(v->battery_mass_kg, 171.0, 0.0);
    CHECK_NEAR(v->battery_cp_JpkgK, 820.0, 0.0);
    CHECK_NEAR(v->battery_ua_WpK, 3.25, 0.0);
    CHECK_NEAR(v->battery_ua_cabin_WpK, 1.75, 0.0);
    CHECK_NEAR(v->comfort_C, 22.5, 0.0);
    CHECK_NEAR(v->climate_deadband_K, 3.0, 0.0);
    CHECK_NEAR(v->heating_WpK, 111.0, 0.0);
    CHECK_NEAR(v->heating_max_W, 2222.0, 0.0);
    CHECK_NEAR(v->cooling_WpK, 33.0, 0.0);
    CHECK_NEAR(v->cooling_max_W, 1444.0, 0.0);
    CHECK_INT(v->ocv_shift_T.n, 3);
    CHECK_NEAR(v->ocv_shift_T.x[0], -10.0, 0.0);
    CHECK_NEAR(v->ocv_shift_T.y[0], -0.3, 0.0);
    CHECK_NEAR(v->r_factor_T.x[2], 25.0, 0.0);
    CHECK_NEAR(v->r_factor_T.y[1], 1.6, 0.0);
    CHECK_NEAR(v->capacity_factor_T.y[2], 1.01, 0.0);
    CHECK_INT(v->battery_ocv_T.nx, 0);
    CHECK_INT(v->battery_r_T.nx, 0);
    CHECK_INT(strlen(d.notes), 0);

    /* and nothing else: the default with exactly these values */
    lev_vehicle_default(want);
    static const double T[3] = {-10, 0, 25}, SH[3] = {-0.3, -0.1, 0.05},
                        RF[3] = {2.5, 1.6, 0.9}, CF[3] = {0.8, 0.9, 1.01};
    want->thermal = 1;
    want->ambient_C = -7.5;
    want->speed_point = LEV_SPEED_MID; /* a file names no thesis base */
    fill1(&want->ocv_shift_T, 3, T, SH);
    fill1(&want->r_factor_T, 3, T, RF);
    fill1(&want->capacity_factor_T, 3, T, CF);
    want->peukert_exponent = 1.2;
    want->peukert_ref_A = 13.5;
    want->battery_mass_kg = 171;
    want->battery_cp_JpkgK = 820;
    want->battery_ua_WpK = 3.25;
    want->battery_ua_cabin_WpK = 1.75;
    want->comfort_C = 22.5;
    want->climate_deadband_K = 3;
    want->heating_WpK = 111;
    want->heating_max_W = 2222;
    want->cooling_WpK = 33;
    want->cooling_max_W = 1444;
    CHECK_(memcmp(v, want, sizeof *v) == 0,
           "the [thermal] keys changed more than their fields");
    free(v);
    free(want);
}

/* ---- separable tables over temp_C ------------------------------------ */

static void test_separable(void)
{
    lev_vehicle *base = preset("changchun"), *v = calloc(1, sizeof *v);
    if (!base || !v)
        return;
    lev_error err;
    /* one table given: it takes temp_C, the other two keep their own axis */
    int st = parse_over("[thermal]\ntemp_C = [-30, -5, 15, 35, 60]\n"
                        "capacity_factor = [0.5, 0.8, 0.97, 1.02, 1.03]\n",
                        base, v, NULL, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_INT(v->capacity_factor_T.n, 5);
    CHECK_NEAR(v->capacity_factor_T.x[0], -30.0, 0.0);
    CHECK_NEAR(v->capacity_factor_T.x[4], 60.0, 0.0);
    CHECK_NEAR(v->capacity_factor_T.y[1], 0.8, 0.0);
    CHECK_NEAR(lev_table1_eval(&v->capacity_factor_T, 5.0, NULL),
               (0.8 + 0.97) / 2.0, 1e-15);
    CHECK(tables1_equal(&v->r_factor_T, &base->r_factor_T));
    CHECK(tables1_equal(&v->ocv_shift_T, &base->ocv_shift_T));

    /* two tables on one axis, in any order after it */
    st = parse_over("[thermal]\nr_factor = [3, 1]\ntemp_C = [-10, 20]\n"
                    "ocv_shift_V = [-0.5, 0.25]\n",
                    base, v, NULL, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_INT(v->r_factor_T.n, 2);
    CHECK_INT(v->ocv_shift_T.n, 2);
    CHECK_NEAR(v->r_factor_T.x[0], -10.0, 0.0);
    CHECK_NEAR(v->ocv_shift_T.x[1], 20.0, 0.0);
    CHECK_NEAR(v->r_factor_T.y[0], 3.0, 0.0);
    CHECK_NEAR(v->ocv_shift_T.y[1], 0.25, 0.0);
    CHECK(tables1_equal(&v->capacity_factor_T, &base->capacity_factor_T));

    /* a one-node table is a constant */
    st = parse_over("[thermal]\ntemp_C = [25]\nr_factor = [1.3]\n", base, v,
                    NULL, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_INT(v->r_factor_T.n, 1);
    CHECK_NEAR(lev_table1_eval(&v->r_factor_T, -40.0, NULL), 1.3, 0.0);
    CHECK_NEAR(lev_table1_eval(&v->r_factor_T, 70.0, NULL), 1.3, 0.0);
    free(base);
    free(v);
}

/* ---- full maps over (SOC, T) ------------------------------------------ */

static const char *MAPS =
    "[thermal]\n"
    "map_soc = [0, 0.5, 1]\n"
    "map_temp_C = [-20, 0, 25, 45]\n"
    "ocv_V = [\n"
    "  [300, 301, 302, 302.5],\n"
    "  [350, 351, 352, 352.5],\n"
    "  [390, 391, 392, 392.5],\n"
    "]\n"
    "r_ohm = [[0.40, 0.20, 0.11, 0.10],\n"
    "         [0.36, 0.18, 0.10, 0.09],\n"
    "         [0.34, 0.17, 0.095, 0.085]]\n";

static void test_maps(void)
{
    lev_vehicle *base = preset("changchun"), *v = calloc(1, sizeof *v),
                *w = calloc(1, sizeof *w);
    if (!base || !v || !w)
        return;
    lev_error err;
    int st = parse_over(MAPS, base, v, NULL, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    const lev_table2 *o = &v->battery_ocv_T, *r = &v->battery_r_T;
    CHECK_INT(o->nx, 3);
    CHECK_INT(o->ny, 4);
    CHECK_INT(r->nx, 3);
    CHECK_INT(r->ny, 4);
    CHECK_NEAR(o->x[1], 0.5, 0.0);
    CHECK_NEAR(o->y[0], -20.0, 0.0);
    CHECK_NEAR(r->y[3], 45.0, 0.0);
    /* rows are SOC nodes, columns temperature nodes */
    CHECK_NEAR(o->z[1 * 4 + 2], 352.0, 0.0);
    CHECK_NEAR(o->z[0 * 4 + 3], 302.5, 0.0);
    CHECK_NEAR(r->z[2 * 4 + 0], 0.34, 0.0);
    CHECK_NEAR(r->z[0 * 4 + 2], 0.11, 0.0);
    CHECK_NEAR(lev_table2_eval(o, 0.5, 25.0, NULL), 352.0, 0.0);
    CHECK_NEAR(lev_table2_eval(r, 1.0, -20.0, NULL), 0.34, 0.0);
    /* the maps replace the separable OCV and R tables: those are cleared,
     * the capacity factor stays */
    CHECK_INT(v->ocv_shift_T.n, 0);
    CHECK_INT(v->r_factor_T.n, 0);
    CHECK(tables1_equal(&v->capacity_factor_T, &base->capacity_factor_T));
    CHECK_INT(lev_vehicle_check(v, "maps", &err), LEV_OK);

    /* one map alone: the other quantity keeps its separable table */
    st = parse_over("[thermal]\nmap_soc = [0, 1]\nmap_temp_C = [0, 40]\n"
                    "r_ohm = [[0.2, 0.1], [0.15, 0.08]]\n",
                    base, w, NULL, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_INT(w->battery_ocv_T.nx, 0);
    CHECK_INT(w->battery_r_T.nx, 2);
    CHECK_NEAR(w->battery_r_T.z[1 * 2 + 1], 0.08, 0.0);
    CHECK(tables1_equal(&w->ocv_shift_T, &base->ocv_shift_T));
    CHECK_INT(w->r_factor_T.n, 0);

    /* the other map given later (by --set) takes the shared axes */
    lev_error_clear(&err);
    st = lev_vehicle_set(w, "thermal.ocv_V=[[300,302],[390,392]]", &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_INT(w->battery_ocv_T.nx, 2);
    CHECK_INT(w->battery_ocv_T.ny, 2);
    CHECK_NEAR(w->battery_ocv_T.y[1], 40.0, 0.0);
    CHECK_NEAR(w->battery_ocv_T.z[1 * 2 + 0], 390.0, 0.0);
    CHECK_INT(w->ocv_shift_T.n, 0);
    /* an axis alone moves both maps */
    st = lev_vehicle_set(w, "thermal.map_temp_C=[-10,30]", &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_NEAR(w->battery_ocv_T.y[0], -10.0, 0.0);
    CHECK_NEAR(w->battery_r_T.y[1], 30.0, 0.0);
    CHECK_NEAR(w->battery_r_T.z[1 * 2 + 1], 0.08, 0.0);

    /* a separable table given over the maps clears the map it replaces */
    st = parse_over("[thermal]\ntemp_C = [0, 30]\nocv_shift_V = [-0.2, 0]\n", v,
                    w, NULL, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_INT(w->battery_ocv_T.nx, 0);
    CHECK_INT(w->battery_r_T.nx, 3);
    CHECK_INT(w->ocv_shift_T.n, 2);
    free(base);
    free(v);
    free(w);
}

/* ---- errors ---------------------------------------------------------- */

static void test_errors(void)
{
    /* separable tables */
    expect_fail("[thermal]\nr_factor = [1.2, 1]\n", LEV_E_INVALID,
                "t.toml:2: thermal.r_factor:", "give temp_C", NULL);
    expect_fail("[thermal]\ntemp_C = [0, 20, 40]\n\ncapacity_factor = [0.9, 1]\n",
                LEV_E_INVALID, "t.toml:4: thermal.capacity_factor:",
                "has 2 values but temp_C (line 2) has 3", NULL);
    expect_fail("[thermal]\ntemp_C = [0, 20]\n", LEV_E_INVALID,
                "t.toml:2: thermal.temp_C:", "give at least one", NULL);
    expect_fail("[thermal]\ntemp_C = [0,\n 20,\n 20]\nr_factor = [1, 1, 1]\n",
                LEV_E_INVALID, "t.toml:4: thermal.temp_C:",
                "strictly increasing", NULL);
    expect_fail("[thermal]\ntemp_C = [-70, 20]\nr_factor = [1, 1]\n",
                LEV_E_INVALID, "t.toml:2: thermal.temp_C:",
                "element 1 must be in [-60, 80]", NULL);
    expect_fail("[thermal]\ntemp_C = [0, 20]\ncapacity_factor = [0.9, 2.5]\n",
                LEV_E_INVALID, "t.toml:3: thermal.capacity_factor:",
                "element 2", NULL);
    /* maps */
    expect_fail("[thermal]\ntemp_C = [0, 20]\nocv_shift_V = [0, 0.1]\n"
                "map_soc = [0, 1]\nmap_temp_C = [0, 20]\n"
                "ocv_V = [[60, 61], [70, 71]]\n",
                LEV_E_INVALID, "t.toml:6: thermal.ocv_V:",
                "conflicts with ocv_shift_V on line 3", NULL);
    expect_fail("[thermal]\nmap_soc = [0, 1]\nmap_temp_C = [0, 20]\n"
                "r_ohm = [[0.1, 0.1], [0.1, 0.1]]\ntemp_C = [0, 20]\n"
                "r_factor = [1.1, 1]\n",
                LEV_E_INVALID, "t.toml:6: thermal.r_factor:",
                "conflicts with r_ohm on line 4", NULL);
    expect_fail("[thermal]\nmap_soc = [0, 1]\nmap_temp_C = [0, 20]\nocv_V = [\n"
                "  [60, 61],\n  [70],\n]\n",
                LEV_E_PARSE, "t.toml:6: thermal.ocv_V:",
                "ragged map: row 2 has 1 value, row 1 has 2", NULL);
    expect_fail("[thermal]\nmap_soc = [0, 0.5, 1]\nmap_temp_C = [0, 20]\n"
                "ocv_V = [[60, 61], [70, 71]]\n",
                LEV_E_INVALID, "t.toml:2: thermal.map_soc:",
                "has 3 values but ocv_V (line 4) has 2 rows", NULL);
    expect_fail("[thermal]\nmap_soc = [0, 1]\nmap_temp_C = [0, 20, 40]\n"
                "ocv_V = [[60, 61], [70, 71]]\n",
                LEV_E_INVALID, "t.toml:3: thermal.map_temp_C:",
                "has 3 values but ocv_V (line 4) has 2 columns", NULL);
    expect_fail("[thermal]\nmap_soc = [0, 1]\nmap_temp_C = [0,\n  20,\n  10]\n"
                "ocv_V = [[60, 61, 62], [70, 71, 72]]\n",
                LEV_E_INVALID, "t.toml:5: thermal.map_temp_C:",
                "strictly increasing: element 3", NULL);
    expect_fail("[thermal]\nmap_soc = [0, 1.5]\nmap_temp_C = [0, 20]\n"
                "ocv_V = [[60, 61], [70, 71]]\n",
                LEV_E_INVALID, "t.toml:2: thermal.map_soc:",
                "element 2 must be in [0, 1]", NULL);
    expect_fail("[thermal]\nmap_soc = [0, 1]\nmap_temp_C = [0, 20]\n"
                "r_ohm = [[0.1, 0.1], [0.1, -0.1]]\n",
                LEV_E_INVALID, "t.toml:4: thermal.r_ohm:",
                "row 2, column 2", NULL);
    expect_fail("[thermal]\nocv_V = [[60, 61], [70, 71]]\n", LEV_E_INVALID,
                "t.toml:2: thermal.ocv_V:", "give map_soc too", NULL);
    expect_fail("[thermal]\nmap_temp_C = [0, 20]\n", LEV_E_INVALID,
                "t.toml:2: thermal.map_temp_C:", "give at least one", NULL);
    expect_fail("[thermal]\nocv_V = [60, 61]\n", LEV_E_PARSE,
                "t.toml:2: thermal.ocv_V:", "array of rows", NULL);
    /* numbers */
    expect_fail("[thermal]\n\nambient_C = 90\n", LEV_E_INVALID,
                "t.toml:3: thermal.ambient_C:", "must be in [-60, 80], got 90",
                NULL);
    expect_fail("[thermal]\ncomfort_C = -61\n", LEV_E_INVALID,
                "t.toml:2: thermal.comfort_C:", "[-60, 80]", NULL);
    expect_fail("[thermal]\nenabled = 2\n", LEV_E_INVALID,
                "t.toml:2: thermal.enabled:", "[0, 1]", NULL);
    expect_fail("[thermal]\nenabled = 0.5\n", LEV_E_INVALID,
                "t.toml:2: thermal.enabled:", "whole number", NULL);
    expect_fail("[thermal]\nenabled = true\n", LEV_E_PARSE,
                "t.toml:2: thermal.enabled:", "expected a whole number", NULL);
    expect_fail("[thermal]\npeukert_exponent = 0.9\n", LEV_E_INVALID,
                "t.toml:2: thermal.peukert_exponent:", "[1, 2]", NULL);
    expect_fail("[thermal]\npeukert_rated_hours = 0\n", LEV_E_INVALID,
                "t.toml:2: thermal.peukert_rated_hours:", "> 0", NULL);
    expect_fail("[thermal]\ndeadband_K = 41\n", LEV_E_INVALID,
                "t.toml:2: thermal.deadband_K:", "[0, 40]", NULL);
    expect_fail("[thermal]\nheating_max_W = -1\n", LEV_E_INVALID,
                "t.toml:2: thermal.heating_max_W:", ">= 0", NULL);
    expect_fail("[thermal]\nbattery_mass_kg = 0\n", LEV_E_INVALID,
                "t.toml:2: thermal.battery_mass_kg:", "[0.1, 100000]", NULL);
    /* Peukert both ways, in either order */
    expect_fail("[thermal]\npeukert_ref_A = 14\npeukert_rated_hours = 10\n",
                LEV_E_INVALID, "t.toml:3: thermal.peukert_rated_hours:",
                "conflicts with peukert_ref_A on line 2", NULL);
    expect_fail("[thermal]\npeukert_rated_hours = 10\n\npeukert_ref_A = 14\n",
                LEV_E_INVALID, "t.toml:4: thermal.peukert_ref_A:",
                "conflicts with peukert_rated_hours on line 2", NULL);
    /* names */
    expect_fail("[thermal]\nheating_W_perK = 100\n", LEV_E_UNKNOWN,
                "t.toml:2: thermal.heating_W_perK:",
                "unknown key 'heating_W_perK' in [thermal]",
                "did you mean 'heating_W_per_K'");
    expect_fail("[thermal]\n# the air\nambient = 5\n", LEV_E_UNKNOWN,
                "t.toml:3:", "did you mean 'ambient_C'", NULL);
    expect_fail("[thermal]\nsoc_ocv = [0, 1]\n", LEV_E_UNKNOWN, "t.toml:2:",
                "belongs in [battery]", NULL);
    expect_fail("[battery]\nheating_max_W = 1\n", LEV_E_UNKNOWN, "t.toml:2:",
                "belongs in [thermal]", NULL);
    expect_fail("[thermla]\n", LEV_E_UNKNOWN, "t.toml:1:",
                "did you mean [thermal]", NULL);
    expect_fail("[thermal]\nenabled = 1\n[thermal]\n", LEV_E_PARSE,
                "t.toml:3:", "appears twice", NULL);
}

/* ---- Peukert reference from the rated hours ------------------------- */

static void test_peukert_hours(void)
{
    lev_vehicle *v = calloc(1, sizeof *v), *base = preset("changchun");
    if (!v || !base)
        return;
    lev_error err;
    lev_vehicle_derived d;
    /* the capacity comes after the hours: the final one counts */
    int st = parse_over("[thermal]\npeukert_rated_hours = 5\n\n[battery]\n"
                        "capacity_Ah = 120\n",
                        NULL, v, &d, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_NEAR(v->capacity_Ah, 120.0, 0.0);
    CHECK_NEAR(v->peukert_ref_A, 24.0, 0.0);
    CHECK_CONTAINS(d.notes, "peukert_ref_A = 120 Ah / 5 h = 24 A");
    /* without a capacity in the file: the base's (changchun, 150 Ah) */
    st = parse_over("[thermal]\npeukert_rated_hours = 20\n", base, v, NULL,
                    &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_NEAR(v->peukert_ref_A, 7.5, 0.0);
    /* --set: against the vehicle's capacity */
    memcpy(v, base, sizeof *v);
    lev_error_clear(&err);
    CHECK_INT(lev_vehicle_set(v, "thermal.peukert_rated_hours=3", &err), LEV_OK);
    CHECK_NEAR(v->peukert_ref_A, 50.0, 0.0);
    CHECK_INT(lev_vehicle_set(v, "thermal.peukert_ref_A=42", &err), LEV_OK);
    CHECK_NEAR(v->peukert_ref_A, 42.0, 0.0);
    free(v);
    free(base);
}

/* ---- --set -------------------------------------------------------------- */

static void test_set(void)
{
    lev_vehicle *v = preset("changchun"), *base = preset("changchun");
    if (!v || !base)
        return;
    lev_error err;
    lev_error_clear(&err);
    CHECK_INT(lev_vehicle_set(v, "thermal.enabled=1", &err), LEV_OK);
    CHECK_INT(v->thermal, 1);
    CHECK_INT(lev_vehicle_set(v, "thermal.heating_W_per_K=120", &err), LEV_OK);
    CHECK_NEAR(v->heating_WpK, 120.0, 0.0);
    CHECK_INT(lev_vehicle_set(v, " thermal.ambient_C = -15 ", &err), LEV_OK);
    CHECK_NEAR(v->ambient_C, -15.0, 0.0);
    CHECK_INT(lev_vehicle_set(v, "thermal.deadband_K=2.5", &err), LEV_OK);
    CHECK_NEAR(v->climate_deadband_K, 2.5, 0.0);
    /* only those changed */
    base->thermal = 1;
    base->heating_WpK = 120.0;
    base->ambient_C = -15.0;
    base->climate_deadband_K = 2.5;
    CHECK(memcmp(v, base, sizeof *v) == 0);

    expect_set_fail(base, "thermal.enabled=2", LEV_E_INVALID,
                    "thermal.enabled", "[0, 1]");
    expect_set_fail(base, "thermal.ambient_C=90", LEV_E_INVALID,
                    "thermal.ambient_C", "got 90");
    expect_set_fail(base, "thermal.heating_W_perK=1", LEV_E_UNKNOWN,
                    "did you mean 'heating_W_per_K'", NULL);
    expect_set_fail(base, "heating_W_per_K=1", LEV_E_UNKNOWN,
                    "thermal.heating_W_per_K", NULL);
    expect_set_fail(base, "thermal.r_factor=[1.5,1]", LEV_E_INVALID,
                    "temp_C", "vehicle file");
    expect_set_fail(base, "thermal.temp_C=[0,20]", LEV_E_INVALID,
                    "thermal.temp_C", "vehicle file");
    /* no map yet: a map cannot be started with --set */
    expect_set_fail(base, "thermal.ocv_V=[[300,301],[390,391]]", LEV_E_INVALID,
                    "map_soc", "vehicle file");
    free(v);
    free(base);
}

/* ---- the parameter layer (--param, --fit) ------------------------------ */

static void test_param(void)
{
    lev_vehicle *base = preset("changchun"), *out = calloc(1, sizeof *out);
    lev_param_set *s = calloc(1, sizeof *s);
    if (!base || !out || !s)
        return;
    lev_error err;
    lev_error_clear(&err);
    int st = lev_param_add_grid(s, "thermal.heating_W_per_K=0,100", base,
                                "--param", &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_INT(s->n, 1);
    CHECK_INT(lev_grid_size(s), 2);
    double x[1] = {100.0};
    st = lev_param_apply(base, s, x, out, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_NEAR(out->heating_WpK, 100.0, 0.0);
    x[0] = 0.0;
    st = lev_param_apply(base, s, x, out, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_NEAR(out->heating_WpK, 0.0, 0.0);
    CHECK_NEAR(out->cooling_WpK, base->cooling_WpK, 0.0);

    /* a fit starts from the base's value, read from the written file */
    memset(s, 0, sizeof *s);
    st = lev_param_add_bounds(s, "thermal.battery_ua_W_per_K=1:30", base,
                              "--fit", &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_NEAR(s->p[0].start, 10.0, 0.0);
    /* values the checks refuse are refused when the parameter is added */
    memset(s, 0, sizeof *s);
    st = lev_param_add_grid(s, "thermal.ambient_C=20,90", base, "--param",
                            &err);
    CHECK_INT(st, LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "thermal.ambient_C");
    free(base);
    free(out);
    free(s);
}

/* ---- round trips ---------------------------------------------------------- */

/* A base unlike any preset in every [thermal] value, with both maps. */
static void odd_base(lev_vehicle *b)
{
    CHECK_INT(lev_vehicle_preset("quadricycle-initial", b, NULL), LEV_OK);
    static const double T[3] = {-5, 15, 35}, Y[3] = {0.7, 0.8, 0.9};
    fill1(&b->ocv_shift_T, 3, T, Y);
    fill1(&b->r_factor_T, 3, T, Y);
    fill1(&b->capacity_factor_T, 2, T, Y);
    lev_table2 *m[2] = {&b->battery_ocv_T, &b->battery_r_T};
    for (int k = 0; k < 2; k++) {
        memset(m[k], 0, sizeof *m[k]);
        m[k]->nx = 2;
        m[k]->ny = 3;
        m[k]->x[0] = 0.0;
        m[k]->x[1] = 1.0;
        m[k]->y[0] = -10.0;
        m[k]->y[1] = 10.0;
        m[k]->y[2] = 30.0;
        for (int i = 0; i < 6; i++)
            m[k]->z[i] = k ? 0.01 * (i + 1) : 60.0 + i;
    }
    b->thermal = 0;
    b->ambient_C = 33.0;
    b->peukert_exponent = 1.9;
    b->peukert_ref_A = 1.0;
    b->battery_mass_kg = 1.0;
    b->battery_cp_JpkgK = 1.0;
    b->battery_ua_WpK = 99.0;
    b->battery_ua_cabin_WpK = 99.0;
    b->comfort_C = 5.0;
    b->climate_deadband_K = 39.0;
    b->heating_WpK = b->heating_max_W = 7.0;
    b->cooling_WpK = b->cooling_max_W = 7.0;
}

static void clear_tail1(lev_table1 *t)
{
    for (int i = t->n; i < LEV_TABLE1_MAX; i++)
        t->x[i] = t->y[i] = 0.0;
}

static void clear_tail2(lev_table2 *t)
{
    for (int i = t->nx; i < LEV_TABLE2_MAX; i++)
        t->x[i] = 0.0;
    for (int j = t->ny; j < LEV_TABLE2_MAX; j++)
        t->y[j] = 0.0;
    for (int i = t->nx * t->ny; i < LEV_TABLE2_MAX * LEV_TABLE2_MAX; i++)
        t->z[i] = 0.0;
}

/* The presets built over the default keep its bytes beyond the end of the
 * name and of a shorter table (twizy: gearbox_eff), which no file holds:
 * zero them so that memcmp compares what a vehicle means. */
static void canonical(lev_vehicle *v)
{
    size_t n = strlen(v->name);
    memset(v->name + n, 0, sizeof v->name - n);
    lev_table1 *t1[] = {&v->gearbox_eff, &v->motor_peak_torque,
                        &v->battery_ocv, &v->battery_r, &v->ocv_shift_T,
                        &v->r_factor_T, &v->capacity_factor_T};
    for (size_t i = 0; i < sizeof t1 / sizeof t1[0]; i++)
        clear_tail1(t1[i]);
    lev_table2 *t2[] = {&v->cvt_map, &v->motor_eff, &v->battery_ocv_T,
                        &v->battery_r_T};
    for (size_t i = 0; i < sizeof t2 / sizeof t2[0]; i++)
        clear_tail2(t2[i]);
}

/* format -> parse over `base` gives v back bit for bit (v canonical), and
 * formatting the result gives the same text. */
static void round_trip(const lev_vehicle *v0, const lev_vehicle *base,
                       const char *what)
{
    lev_vehicle *back = calloc(1, sizeof *back), *v = malloc(sizeof *v);
    char *text = format_alloc(v0);
    if (!back || !v || !text) {
        free(back);
        free(v);
        free(text);
        return;
    }
    memcpy(v, v0, sizeof *v);
    canonical(v);
    CHECK_CONTAINS(text, "[thermal]");
    lev_error err;
    lev_error_clear(&err);
    lev_vehicle_derived d;
    int st = lev_vehicle_parse(text, what, NULL, base, back, &d, &err);
    CHECK_(st == LEV_OK, "%s: %s", what, err.message);
    CHECK_(memcmp(back, v, sizeof *v) == 0,
           "%s: the round trip is not bit-identical", what);
    CHECK_INT(strlen(d.notes), 0);
    char *again = format_alloc(back);
    CHECK_(again && strcmp(again, text) == 0, "%s: formatted twice differs",
           what);
    free(again);
    free(text);
    free(back);
    free(v);
}

static void test_round_trip_presets(void)
{
    static const char *const NAMES[3] = {"quadricycle", "twizy", "changchun"};
    lev_vehicle *base = calloc(1, sizeof *base), *v = calloc(1, sizeof *v),
                *m = calloc(1, sizeof *m);
    if (!base || !v || !m)
        return;
    odd_base(base);
    lev_error err;
    for (int i = 0; i < 3; i++) {
        CHECK_INT(lev_vehicle_preset(NAMES[i], v, NULL), LEV_OK);
        v->thermal = 1;
        CHECK_INT(lev_vehicle_check(v, NAMES[i], &err), LEV_OK);
        round_trip(v, base, NAMES[i]);
        /* and with the full maps and the Peukert hours */
        int st = parse_over(MAPS, v, m, NULL, &err);
        CHECK_(st == LEV_OK, "%s with maps: %s", NAMES[i], err.message);
        round_trip(m, base, NAMES[i]);
    }
    /* the written file holds the values as plain keys */
    CHECK_INT(lev_vehicle_preset("changchun", v, NULL), LEV_OK);
    char *text = format_alloc(v);
    if (text) {
        CHECK_CONTAINS(text, "\n[thermal]\nenabled = 0");
        CHECK_CONTAINS(text, "\nheating_W_per_K = 0");
        CHECK_CONTAINS(text, "\ncharge_factor = [0.1, 0.25, 0.45, 0.75, 1, 1, 0.5, 0]\n");
        CHECK_CONTAINS(text, "\ncooling_max_W = 2500");
        CHECK_CONTAINS(text, "\ntemp_C = [-20, -10, 0, 10, 20, 30, 40, 50]\n");
        CHECK_CONTAINS(text, "\nr_factor = [4, 2.6, 1.75, 1.3, 1, 0.85, 0.77, 0.72]\n");
        CHECK(strstr(text, "map_soc") == NULL);
        free(text);
    }
    free(base);
    free(v);
    free(m);
}

/* Tables on different axes (which the file cannot hold as they are) come
 * back as the same curves, at their own nodes exactly; empty tables as
 * their constants. */
static void test_round_trip_axes(void)
{
    lev_vehicle *v = preset("twizy"), *back = calloc(1, sizeof *back),
                *base = calloc(1, sizeof *base);
    if (!v || !back || !base)
        return;
    odd_base(base);
    lev_error err;
    /* 1-D: no shift table, the two factors on their own axes */
    static const double TR[3] = {-20, 0, 40}, YR[3] = {3.1, 1.7, 0.8};
    static const double TC[4] = {-30, -10, 5, 45}, YC[4] = {0.6, 0.8, 0.93, 1.02};
    memset(&v->ocv_shift_T, 0, sizeof v->ocv_shift_T);
    fill1(&v->r_factor_T, 3, TR, YR);
    fill1(&v->capacity_factor_T, 4, TC, YC);
    CHECK_INT(lev_vehicle_check(v, "axes", &err), LEV_OK);
    char *text = format_alloc(v);
    if (!text)
        return;
    CHECK_CONTAINS(text, "different temperature axes");
    CHECK_CONTAINS(text, "temp_C = [-30, -20, -10, 0, 5, 40, 45]\n"
                         "ocv_shift_V = [0, 0, 0, 0, 0, 0, 0]\n");
    lev_error_clear(&err);
    int st = lev_vehicle_parse(text, "axes", NULL, base, back, NULL, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    for (int i = 0; i < 3; i++)
        CHECK_NEAR(lev_table1_eval(&back->r_factor_T, TR[i], NULL), YR[i], 0.0);
    for (int i = 0; i < 4; i++)
        CHECK_NEAR(lev_table1_eval(&back->capacity_factor_T, TC[i], NULL),
                   YC[i], 0.0);
    for (double t = -60.0; t <= 80.0; t += 0.37) {
        CHECK_NEAR(lev_table1_eval(&back->r_factor_T, t, NULL),
                   lev_table1_eval(&v->r_factor_T, t, NULL), 1e-13);
        CHECK_NEAR(lev_table1_eval(&back->capacity_factor_T, t, NULL),
                   lev_table1_eval(&v->capacity_factor_T, t, NULL), 1e-13);
        CHECK_NEAR(lev_table1_eval(&back->ocv_shift_T, t, NULL), 0.0, 0.0);
    }
    CHECK_INT(back->battery_ocv_T.nx + back->battery_r_T.nx, 0);
    /* now on one axis: written as it is, and back bit for bit */
    char *again = format_alloc(back);
    CHECK(again && strstr(again, "different") == NULL);
    free(again);
    round_trip(back, base, "one temperature axis");
    free(text);

    /* 2-D: two maps on different axes; the maps replace the separable OCV
     * and R tables, which are then not written */
    lev_table2 *o = &v->battery_ocv_T, *r = &v->battery_r_T;
    memset(o, 0, sizeof *o);
    memset(r, 0, sizeof *r);
    o->nx = 2;
    o->ny = 2;
    o->x[0] = 0.0;
    o->x[1] = 1.0;
    o->y[0] = 0.0;
    o->y[1] = 40.0;
    o->z[0] = 50.0;
    o->z[1] = 52.0;
    o->z[2] = 66.0;
    o->z[3] = 67.0;
    r->nx = 3;
    r->ny = 2;
    r->x[0] = 0.0;
    r->x[1] = 0.4;
    r->x[2] = 1.0;
    r->y[0] = -20.0;
    r->y[1] = 20.0;
    for (int i = 0; i < 6; i++)
        r->z[i] = 0.02 + 0.003 * i;
    CHECK_INT(lev_vehicle_check(v, "maps", &err), LEV_OK);
    text = format_alloc(v);
    if (!text)
        return;
    CHECK_CONTAINS(text, "different axes");
    CHECK_CONTAINS(text, "map_soc = [0, 0.4, 1]\nmap_temp_C = [-20, 0, 20, 40]\n");
    CHECK_CONTAINS(text, "temp_C = [-30, -10, 5, 45]\ncapacity_factor");
    CHECK(strstr(text, "ocv_shift_V") == NULL);
    CHECK(strstr(text, "r_factor") == NULL);
    lev_error_clear(&err);
    st = lev_vehicle_parse(text, "maps", NULL, base, back, NULL, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_INT(back->battery_ocv_T.nx, 3);
    CHECK_INT(back->battery_r_T.ny, 4);
    for (double t = -60.0; t <= 80.0; t += 0.37)
        for (double soc = -0.05; soc <= 1.05; soc += 0.07) {
            CHECK_NEAR(lev_table2_eval(&back->battery_ocv_T, soc, t, NULL),
                       lev_table2_eval(o, soc, t, NULL), 1e-11);
            CHECK_NEAR(lev_table2_eval(&back->battery_r_T, soc, t, NULL),
                       lev_table2_eval(r, soc, t, NULL), 1e-14);
        }
    CHECK_INT(back->ocv_shift_T.n + back->r_factor_T.n, 0);
    CHECK(tables1_equal(&back->capacity_factor_T, &v->capacity_factor_T));
    again = format_alloc(back);
    CHECK(again && strstr(again, "different") == NULL);
    free(again);
    round_trip(back, base, "maps on one pair of axes");
    free(text);

    /* no temperature table at all: written as the constants */
    memcpy(back, v, sizeof *v);
    memset(&back->battery_ocv_T, 0, sizeof back->battery_ocv_T);
    memset(&back->battery_r_T, 0, sizeof back->battery_r_T);
    memset(&back->r_factor_T, 0, sizeof back->r_factor_T);
    memset(&back->capacity_factor_T, 0, sizeof back->capacity_factor_T);
    text = format_alloc(back);
    if (text) {
        CHECK_CONTAINS(text, "temp_C = [20]\nocv_shift_V = [0]\nr_factor = "
                             "[1]\ncapacity_factor = [1]\n");
        st = lev_vehicle_parse(text, "empty", NULL, base, v, NULL, &err);
        CHECK_(st == LEV_OK, "%s", err.message);
        CHECK_INT(v->battery_ocv_T.nx + v->battery_r_T.nx, 0);
        CHECK_NEAR(lev_table1_eval(&v->r_factor_T, -30.0, NULL), 1.0, 0.0);
        CHECK_NEAR(lev_table1_eval(&v->ocv_shift_T, 50.0, NULL), 0.0, 0.0);
        CHECK_NEAR(lev_table1_eval(&v->capacity_factor_T, 0.0, NULL), 1.0, 0.0);
        free(text);
    }
    free(v);
    free(back);
    free(base);
}

int main(void)
{
    test_every_key();
    test_separable();
    test_maps();
    test_errors();
    test_peukert_hours();
    test_set();
    test_param();
    test_round_trip_presets();
    test_round_trip_axes();
    return CHECK_DONE();
}
