/* Vehicle files: round trip, derived values, overrides, the map CSV layout
 * and a catalogue of bad inputs (status and message). */
#include "check.h"
#include "map_csv.h"

#include "levsim/levsim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef LEVSIM_SOURCE_DIR
#error "LEVSIM_SOURCE_DIR must name the source tree"
#endif
#ifndef LEVSIM_TEST_TMP
#error "LEVSIM_TEST_TMP must name a writable folder"
#endif

#define PI 3.14159265358979323846

/* ---- helpers --------------------------------------------------------- */

static char *format_alloc(const lev_vehicle *v)
{
    size_t n = lev_vehicle_format(v, NULL, 0);
    char *buf = malloc(n + 1);
    if (!buf)
        return NULL;
    size_t m = lev_vehicle_format(v, buf, n + 1);
    CHECK_INT(m, n);
    CHECK_INT(strlen(buf), n);
    return buf;
}

static int write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return 0;
    size_t n = strlen(text);
    int ok = fwrite(text, 1, n, f) == n;
    return fclose(f) == 0 && ok;
}

/* parse over the default vehicle */
static int parse(const char *text, lev_vehicle *out, lev_vehicle_derived *d,
                 lev_error *err)
{
    lev_vehicle base;
    lev_vehicle_default(&base);
    lev_error_clear(err);
    return lev_vehicle_parse(text, "t.toml", LEVSIM_TEST_TMP, &base, out, d,
                             err);
}

/* The text must fail with `status`, and the message contain each of the
 * substrings (NULL ends the list early). */
static void expect_fail(const char *text, int status, const char *s1,
                        const char *s2, const char *s3)
{
    lev_vehicle *v = malloc(sizeof *v);
    lev_error err;
    if (!v)
        return;
    int st = parse(text, v, NULL, &err);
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

static void expect_set_fail(const char *assignment, int status,
                            const char *s1, const char *s2)
{
    lev_vehicle *v = malloc(sizeof *v), *before = malloc(sizeof *before);
    if (!v || !before) {
        free(v);
        free(before);
        return;
    }
    lev_vehicle_default(v);
    memcpy(before, v, sizeof *v);
    lev_error err;
    lev_error_clear(&err);
    int st = lev_vehicle_set(v, assignment, &err);
    CHECK_(st == status, "set '%s': status %d, expected %d (%s)", assignment,
           st, status, err.message);
    CHECK_CONTAINS(err.message, "--set");
    CHECK_INT(err.line, 0);
    if (s1)
        CHECK_CONTAINS(err.message, s1);
    if (s2)
        CHECK_CONTAINS(err.message, s2);
    CHECK_(memcmp(v, before, sizeof *v) == 0,
           "set '%s' changed the vehicle although it failed", assignment);
    free(v);
    free(before);
}

static int tables1_equal(const lev_table1 *a, const lev_table1 *b)
{
    if (a->n != b->n)
        return 0;
    for (int i = 0; i < a->n; i++)
        if (a->x[i] != b->x[i] || a->y[i] != b->y[i])
            return 0;
    return 1;
}

static int tables2_equal(const lev_table2 *a, const lev_table2 *b)
{
    if (a->nx != b->nx || a->ny != b->ny)
        return 0;
    for (int i = 0; i < a->nx; i++)
        if (a->x[i] != b->x[i])
            return 0;
    for (int j = 0; j < a->ny; j++)
        if (a->y[j] != b->y[j])
            return 0;
    for (int i = 0; i < a->nx * a->ny; i++)
        if (a->z[i] != b->z[i])
            return 0;
    return 1;
}

/* Scalar fields within rel (0: exactly), skipping the ones named in
 * `skip` (a space-separated list); tables exactly.  Reports each field. */
static void compare_vehicles(const lev_vehicle *a, const lev_vehicle *b,
                             double rel, const char *skip)
{
    struct {
        const char *name;
        double x, y;
    } f[] = {
        {"mass_kg", a->mass_kg, b->mass_kg},
        {"apparent_mass_coef", a->apparent_mass_coef, b->apparent_mass_coef},
        {"wheel_inertia_kgm2", a->wheel_inertia_kgm2, b->wheel_inertia_kgm2},
        {"motor_inertia_kgm2", a->motor_inertia_kgm2, b->motor_inertia_kgm2},
        {"driving_axle_share", a->driving_axle_share, b->driving_axle_share},
        {"rolling_coef", a->rolling_coef, b->rolling_coef},
        {"rolling_radius_m", a->rolling_radius_m, b->rolling_radius_m},
        {"frontal_area_m2", a->frontal_area_m2, b->frontal_area_m2},
        {"drag_coef", a->drag_coef, b->drag_coef},
        {"max_speed_mps", a->max_speed_mps, b->max_speed_mps},
        {"air_density_kgpm3", a->air_density_kgpm3, b->air_density_kgpm3},
        {"gravity_mps2", a->gravity_mps2, b->gravity_mps2},
        {"grade_rad", a->grade_rad, b->grade_rad},
        {"final_drive_ratio", a->final_drive_ratio, b->final_drive_ratio},
        {"final_drive_eff", a->final_drive_eff, b->final_drive_eff},
        {"gearbox", a->gearbox, b->gearbox},
        {"ratio_min", a->ratio_min, b->ratio_min},
        {"ratio_max", a->ratio_max, b->ratio_max},
        {"ratio_count", a->ratio_count, b->ratio_count},
        {"motor_peak_power_W", a->motor_peak_power_W, b->motor_peak_power_W},
        {"motor_rated_power_W", a->motor_rated_power_W, b->motor_rated_power_W},
        {"motor_peak_torque_Nm", a->motor_peak_torque_Nm,
         b->motor_peak_torque_Nm},
        {"motor_max_speed_radps", a->motor_max_speed_radps,
         b->motor_max_speed_radps},
        {"derate", a->derate, b->derate},
        {"derate_after_s", a->derate_after_s, b->derate_after_s},
        {"derate_recovery", a->derate_recovery, b->derate_recovery},
        {"inverter_eff", a->inverter_eff, b->inverter_eff},
        {"aux_power_W", a->aux_power_W, b->aux_power_W},
        {"capacity_Ah", a->capacity_Ah, b->capacity_Ah},
        {"soc_min", a->soc_min, b->soc_min},
        {"soc_max", a->soc_max, b->soc_max},
    };
    for (size_t i = 0; i < sizeof f / sizeof f[0]; i++) {
        char word[64];
        snprintf(word, sizeof word, " %s ", f[i].name);
        char list[512];
        snprintf(list, sizeof list, " %s ", skip ? skip : "");
        if (strstr(list, word))
            continue;
        CHECK_(fabs(f[i].x - f[i].y) <= rel * fabs(f[i].y),
               "%s: %.17g vs %.17g (rel %g)", f[i].name, f[i].x, f[i].y, rel);
    }
    CHECK_(strcmp(a->name, b->name) == 0, "name '%s' vs '%s'", a->name,
           b->name);
    CHECK_(tables2_equal(&a->cvt_map, &b->cvt_map), "cvt_map differs");
    CHECK_(tables1_equal(&a->gearbox_eff, &b->gearbox_eff),
           "gearbox_eff differs");
    CHECK_(tables1_equal(&a->motor_peak_torque, &b->motor_peak_torque),
           "motor_peak_torque differs");
    CHECK_(tables2_equal(&a->motor_eff, &b->motor_eff), "motor_eff differs");
    CHECK_(tables1_equal(&a->battery_ocv, &b->battery_ocv),
           "battery_ocv differs");
    CHECK_(tables1_equal(&a->battery_r, &b->battery_r), "battery_r differs");
}

/* ---- round trips ------------------------------------------------------ */

static void test_round_trip_default(void)
{
    lev_vehicle *def = calloc(1, sizeof *def), *back = calloc(1, sizeof *back),
                *base = calloc(1, sizeof *base);
    if (!def || !back || !base)
        return;
    memset(def, 0, sizeof *def);
    memset(back, 0, sizeof *back);
    lev_vehicle_default(def);
    /* a base unlike the vehicle: every value must come from the file */
    CHECK_INT(lev_vehicle_preset("quadricycle-initial", base, NULL), LEV_OK);
    base->mass_kg = 1234.5;
    base->gearbox = LEV_GEARBOX_FIXED;
    base->battery_ocv.n = 3;
    base->cvt_map.nx = 4;

    char *text = format_alloc(def);
    CHECK(text != NULL);
    if (!text)
        return;
    CHECK_CONTAINS(text, "# levsim vehicle file");
    CHECK_CONTAINS(text, "[battery]");
    lev_vehicle_derived d;
    lev_error err;
    lev_error_clear(&err);
    int st = lev_vehicle_parse(text, "roundtrip", NULL, base, back, &d, &err);
    CHECK_(st == LEV_OK, "round trip parse: %s", err.message);
    compare_vehicles(back, def, 0.0, NULL);
    CHECK_(memcmp(back, def, sizeof *def) == 0,
           "round trip of the default is not bit-identical");
    CHECK_INT(d.mass_kg + d.frontal_area_m2 + d.rolling_radius_m +
                  d.battery_tables,
              0);
    CHECK_INT(strlen(d.notes), 0);

    /* truncation: always terminated, returns the full length */
    char small[16];
    size_t need = lev_vehicle_format(def, small, sizeof small);
    CHECK_INT(need, strlen(text));
    CHECK_INT(strlen(small), sizeof small - 1);
    CHECK(strncmp(small, text, sizeof small - 1) == 0);
    free(text);
    free(def);
    free(back);
    free(base);
}

/* A vehicle unlike the default: fixed gearbox, full-size tables, awkward
 * doubles and an awkward name, must come back bit for bit. */
static void test_round_trip_odd(void)
{
    lev_vehicle *v = calloc(1, sizeof *v), *back = calloc(1, sizeof *back);
    if (!v || !back)
        return;
    lev_vehicle_default(v);
    snprintf(v->name, sizeof v->name, "Quadri \"L7e\" \\ tab\t \xc3\xa9 \x01");
    v->gearbox = LEV_GEARBOX_FIXED;
    v->ratio_min = v->ratio_max = 1.0 / 3.0;
    v->ratio_count = 1;
    v->derate = LEV_DERATE_NONE;
    v->mass_kg = 1.1 + 0.2; /* 1.3000000000000003 */
    v->rolling_coef = 1e-300;
    v->wheel_inertia_kgm2 = 4.9406564584124654e-324; /* smallest denormal */
    v->grade_rad = -0.0;
    v->max_speed_mps = 0.0;
    v->aux_power_W = 1234.56789123456789;
    v->motor_peak_power_W = 60000.0; /* the odd curve below stays within it */
    v->gearbox_eff.n = LEV_TABLE1_MAX;
    v->motor_peak_torque.n = LEV_TABLE1_MAX;
    v->battery_ocv.n = v->battery_r.n = LEV_TABLE1_MAX;
    for (int i = 0; i < LEV_TABLE1_MAX; i++) {
        v->gearbox_eff.x[i] = 1.0 + i / 7.0;
        v->gearbox_eff.y[i] = 0.9 + i * 0.0007;
        v->motor_peak_torque.x[i] = i * 10.1;
        v->motor_peak_torque.y[i] = 37.0 - i * 0.1;
        v->battery_ocv.x[i] = v->battery_r.x[i] = i / 127.0;
        v->battery_ocv.y[i] = 60.0 + i * 0.1;
        v->battery_r.y[i] = 0.042 - i * 0.0001;
    }
    v->cvt_map.nx = v->cvt_map.ny = LEV_TABLE2_MAX;
    v->motor_eff.nx = v->motor_eff.ny = LEV_TABLE2_MAX;
    for (int i = 0; i < LEV_TABLE2_MAX; i++) {
        v->cvt_map.x[i] = i * 3.3;
        v->cvt_map.y[i] = -12000.0 + i * 377.7;
        v->motor_eff.x[i] = -41.0 + i * 1.3;
        v->motor_eff.y[i] = i * 15.1;
    }
    for (int i = 0; i < LEV_TABLE2_MAX * LEV_TABLE2_MAX; i++) {
        v->cvt_map.z[i] = 2.0 + (i % 97) / 41.0;
        v->motor_eff.z[i] = 0.3 + (i % 89) / 150.0;
    }
    lev_error err;
    lev_error_clear(&err);
    CHECK_(lev_vehicle_check(v, "odd", &err) == LEV_OK, "odd vehicle: %s",
           err.message);
    char *text = format_alloc(v);
    if (!text)
        return;
    lev_error_clear(&err);
    int st = lev_vehicle_parse(text, "odd", NULL, NULL, back, NULL, &err);
    CHECK_(st == LEV_OK, "odd round trip: %s", err.message);
    compare_vehicles(back, v, 0.0, NULL);
    CHECK_(memcmp(back, v, sizeof *v) == 0,
           "round trip of the odd vehicle is not bit-identical");
    CHECK(signbit(back->grade_rad));
    free(text);
    free(v);
    free(back);
}

/* ---- derived values ---------------------------------------------------- */

static const char *THESIS_INPUTS =
    "[vehicle]\n"
    "mass_bodywork_kg = 650\n"
    "mass_powertrain_kg = 10\n"
    "mass_driver_kg = 70\n"
    "tyre = \"125/80R13\"\n"
    "width_mm = 1500\n"
    "height_mm = 1565\n"
    "ground_clearance_mm = 165\n"
    "tyre_width_mm = 125\n"
    "[battery]\n"
    "units = 6\n"
    "unit_mass_kg = 28\n";

static void test_derived(void)
{
    lev_vehicle *v = malloc(sizeof *v), *def = malloc(sizeof *def);
    if (!v || !def)
        return;
    lev_vehicle_default(def);
    lev_vehicle_derived d;
    lev_error err;
    int st = parse(THESIS_INPUTS, v, &d, &err);
    CHECK_(st == LEV_OK, "thesis inputs: %s", err.message);
    /* hand calculations of section 3.2 */
    CHECK_NEAR(v->mass_kg, 898.0, 1e-12);            /* 650+10+6*28+70 */
    CHECK_NEAR(v->frontal_area_m2, 2.14125, 1e-12);  /* (1500*1400 + 2*165*125)/1e6 */
    CHECK_NEAR(v->rolling_radius_m, 0.2571470, 1e-12); /* (100 + 165.1)*0.97/1000 */
    CHECK_INT(d.mass_kg, 1);
    CHECK_INT(d.frontal_area_m2, 1);
    CHECK_INT(d.rolling_radius_m, 1);
    CHECK_INT(d.battery_tables, 1); /* units given: the tables are scaled */
    CHECK_CONTAINS(d.notes, "mass_kg = 650 + 10 + 6*28 + 70 = 898 (derived");
    CHECK_CONTAINS(d.notes, "frontal_area_m2 = (1500*(1565 - 165) + 2*165*125) / 1e6 = 2.14125");
    CHECK_CONTAINS(d.notes, "rolling_radius_m = (125*80/100 + 25.4*13/2) * 0.97 / 1000 = 0.257147");
    CHECK_CONTAINS(d.notes, "unit_ocv_V, unit_resistance_ohm not given, base values 12 V, 0.0045 ohm");
    /* the battery of table 2.1 gives the default tables back */
    CHECK(tables1_equal(&v->battery_ocv, &def->battery_ocv));
    CHECK(tables1_equal(&v->battery_r, &def->battery_r));

    /* units alone: base unit values, 8 * 12 V */
    st = parse("[battery]\nunits = 8\n", v, &d, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_NEAR(lev_table1_eval(&v->battery_ocv, 1.0, NULL), 96.0, 1e-12);
    CHECK_NEAR(lev_table1_eval(&v->battery_r, 1.0, NULL), 8 * 0.0045, 1e-15);
    CHECK_NEAR(v->mass_kg, 898.0, 0.0); /* no parts: mass kept */
    CHECK_CONTAINS(d.notes, "mass_kg = 898 kept");
    CHECK_CONTAINS(d.notes, "8*12 V = 96 V");

    /* units with the OCV table given: only R is scaled */
    st = parse("[battery]\nunits = 8\nsoc_ocv = [0, 1]\nocv_V = [80, 100]\n",
               v, &d, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_INT(v->battery_ocv.n, 2);
    CHECK_NEAR(v->battery_ocv.y[1], 100.0, 0.0);
    CHECK_NEAR(lev_table1_eval(&v->battery_r, 1.0, NULL), 8 * 0.0045, 1e-15);

    /* the tyre width of the frontal area from the tyre code */
    st = parse("[vehicle]\ntyre = \"125/80R13\"\nwidth_mm = 1500\n"
               "height_mm = 1565\nground_clearance_mm = 165\n",
               v, &d, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_NEAR(v->frontal_area_m2, 2.14125, 1e-12);
    CHECK_CONTAINS(d.notes, "tyre width from the tyre code");

    /* motor ratings changed without curves: curve and map rebuilt */
    st = parse("[motor]\npeak_power_W = 15000\nrated_power_W = 8000\n", v, &d,
               &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    const lev_table1 *c = &v->motor_peak_torque;
    CHECK_NEAR(c->y[0], 37.0, 0.0);
    CHECK_NEAR(c->x[c->n - 1] * c->y[c->n - 1], 15000.0, 1e-9);
    CHECK_CONTAINS(d.notes, "motor peak torque curve rebuilt");
    CHECK_CONTAINS(d.notes, "motor efficiency map rebuilt");
    CHECK(!tables2_equal(&v->motor_eff, &def->motor_eff));

    /* the same values as the base: nothing rebuilt */
    st = parse("[motor]\npeak_power_W = 12000\nmax_speed_rpm = 9000\n", v, &d,
               &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_INT(strlen(d.notes), 0);
    CHECK_NEAR(v->motor_max_speed_radps, def->motor_max_speed_radps, 0.0);

    /* a curve given with the ratings: kept as given */
    st = parse("[motor]\npeak_torque_Nm = 40\ntorque_speed_radps = [0, 300, "
               "950]\ntorque_peak_Nm = [40, 40, 12.6]\n",
               v, &d, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_INT(v->motor_peak_torque.n, 3);
    CHECK(strstr(d.notes, "curve rebuilt") == NULL);

    /* gearbox: fixed ratio; and a new CVT range rebuilds the map */
    st = parse("[gearbox]\ntype = \"fixed\"\nratio = 3.2\n", v, &d, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_INT(v->gearbox, LEV_GEARBOX_FIXED);
    CHECK_NEAR(v->ratio_min, 3.2, 0.0);
    CHECK_NEAR(v->ratio_max, 3.2, 0.0);
    CHECK_INT(v->ratio_count, 1);
    st = parse("[gearbox]\nratio_max = 5\n", v, &d, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_CONTAINS(d.notes, "map_ratio rebuilt");
    free(v);
    free(def);
}

static void test_tyres(void)
{
    static const struct {
        const char *code;
        double r_m;
    } good[] = {
        {"125/80R13", (125 * 0.80 + 25.4 * 6.5) * 0.97 / 1000},
        {"145/80 R13", (145 * 0.80 + 25.4 * 6.5) * 0.97 / 1000},
        {"125/80-13", (125 * 0.80 + 25.4 * 6.5) * 0.97 / 1000},
        {"125/80 r13", (125 * 0.80 + 25.4 * 6.5) * 0.97 / 1000},
        {"P195/65R15", (195 * 0.65 + 25.4 * 7.5) * 0.97 / 1000},
        {"225/45ZR17", (225 * 0.45 + 25.4 * 8.5) * 0.97 / 1000},
        {"125/80R13 62T", (125 * 0.80 + 25.4 * 6.5) * 0.97 / 1000},
    };
    lev_vehicle *v = malloc(sizeof *v);
    if (!v)
        return;
    for (size_t i = 0; i < sizeof good / sizeof good[0]; i++) {
        char text[160];
        snprintf(text, sizeof text, "[vehicle]\ntyre = \"%s\"\n", good[i].code);
        lev_error err;
        int st = parse(text, v, NULL, &err);
        CHECK_(st == LEV_OK, "tyre %s: %s", good[i].code, err.message);
        CHECK_NEAR(v->rolling_radius_m, good[i].r_m, 1e-12);
    }
    lev_error err;
    int st = parse("[vehicle]\ntyre = \"125/80R13\"\ntyre_radius_factor = 1\n",
                   v, NULL, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_NEAR(v->rolling_radius_m, 0.2651, 1e-12);

    static const char *const bad[] = {"125R13", "125/80", "abc",
                                      "125/80R13x", "125/80/13", "",
                                      "1250/80R13", "125/80R99"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char text[160];
        snprintf(text, sizeof text, "[vehicle]\n\ntyre = \"%s\"\n", bad[i]);
        expect_fail(text, LEV_E_INVALID, "t.toml:3:", "vehicle.tyre", "tyre");
    }
    free(v);
}

static void test_grade(void)
{
    lev_vehicle *v = malloc(sizeof *v);
    if (!v)
        return;
    lev_error err;
    int st = parse("[environment]\ngrade_pct = 10\n", v, NULL, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_NEAR(v->grade_rad, atan(0.10), 1e-15);
    CHECK_NEAR(v->grade_rad, 0.0996686524911620, 1e-15);
    st = parse("[environment]\ngrade_pct = -4.5\n", v, NULL, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_NEAR(v->grade_rad, atan(-0.045), 1e-15);
    st = parse("[environment]\ngrade_deg = 5\n", v, NULL, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_NEAR(v->grade_rad, 5.0 * PI / 180.0, 1e-15);
    st = parse("[vehicle]\nmax_speed_kmh = 45\n[motor]\nmax_speed_rpm = 6000\n",
               v, NULL, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_NEAR(v->max_speed_mps, 12.5, 1e-15);
    CHECK_NEAR(v->motor_max_speed_radps, 200.0 * PI, 1e-12);
    free(v);
}

/* ---- syntax that must be accepted ------------------------------------ */

static void test_syntax(void)
{
    lev_vehicle *v = malloc(sizeof *v);
    if (!v)
        return;
    lev_error err;
    /* CRLF, comments everywhere, a multi-line map with a trailing comma,
     * blanks around '=' and inside the header */
    const char *text =
        "# a vehicle\r\n"
        "[ vehicle ]   # body\r\n"
        "name='lit\\eral'\r\n"
        "mass_kg=900.5\r\n"
        "\r\n"
        "[motor]\r\n"
        "eff_torque_Nm = [ -40, 0, 40 ]\r\n"
        "eff_speed_radps = [0, 500]\r\n"
        "eff = [  # one row per torque\r\n"
        "    [0.80, 0.85],   # -40 N m\r\n"
        "    [0.30, 0.30],\r\n"
        "    [0.82, 0.9],\r\n"
        "]\r\n";
    /* what TOML refuses levsim refuses: a byte-order mark, bytes that are
     * not UTF-8, numbers TOML does not write */
    CHECK_INT(parse("\xEF\xBB\xBF[aux]\npower_W = 100\n", v, NULL, &err), LEV_E_PARSE);
    CHECK_CONTAINS(err.message, "t.toml:1: the file starts with a byte-order mark");
    CHECK_INT(parse("[vehicle]\nname = \"caf\xe9\"\n", v, NULL, &err), LEV_E_PARSE);
    CHECK_CONTAINS(err.message, "t.toml:2: a byte that is not UTF-8");
    static const char *const NOT_TOML[] = {"07500", "9.", ".9e3", "0x1p10", "0x10",
                                           "1_000", "+.5", "1e", "1.e3", "00"};
    for (size_t k = 0; k < sizeof NOT_TOML / sizeof *NOT_TOML; k++) {
        char t[80];
        snprintf(t, sizeof t, "[aux]\npower_W = %s\n", NOT_TOML[k]);
        CHECK_(parse(t, v, NULL, &err) == LEV_E_PARSE, "'%s' accepted", NOT_TOML[k]);
        snprintf(t, sizeof t, "[battery]\nsoc_r = [0, %s]\n", NOT_TOML[k]);
        CHECK_(parse(t, v, NULL, &err) == LEV_E_PARSE, "'%s' in an array accepted",
               NOT_TOML[k]);
    }
    static const char *const TOML[] = {"0", "-0", "+12", "12.5", "1e3", "1E-03", "-0.5e+2"};
    for (size_t k = 0; k < sizeof TOML / sizeof *TOML; k++) {
        char t[80];
        snprintf(t, sizeof t, "[aux]\npower_W = %s\n", TOML[k]);
        int st2 = parse(t, v, NULL, &err);
        CHECK_(st2 == LEV_OK || st2 == LEV_E_INVALID, "'%s' not read as a number: %s",
               TOML[k], err.message);
    }
    int st = parse(text, v, NULL, &err);
    CHECK_(st == LEV_OK, "syntax: %s", err.message);
    CHECK(strcmp(v->name, "lit\\eral") == 0);
    CHECK_NEAR(v->mass_kg, 900.5, 0.0);
    CHECK_INT(v->motor_eff.nx, 3);
    CHECK_INT(v->motor_eff.ny, 2);
    CHECK_NEAR(v->motor_eff.z[2 * 2 + 1], 0.9, 0.0);
    CHECK_NEAR(lev_table2_eval(&v->motor_eff, 20.0, 250.0, NULL),
               0.25 * (0.30 + 0.30 + 0.82 + 0.9), 1e-12);

    /* an empty file: the base itself, at the step's mean speed (a file
     * that names no thesis preset as its base) */
    lev_vehicle def;
    lev_vehicle_default(&def);
    def.speed_point = LEV_SPEED_MID;
    st = parse("", v, NULL, &err);
    CHECK_INT(st, LEV_OK);
    CHECK(memcmp(v, &def, sizeof def) == 0);
    /* NULL base: the default vehicle */
    st = lev_vehicle_parse("# nothing\n", "x", NULL, NULL, v, NULL, &err);
    CHECK_INT(st, LEV_OK);
    CHECK(memcmp(v, &def, sizeof def) == 0);
    /* a thesis base keeps the thesis's end speed point, bit for bit */
    lev_vehicle_default(&def);
    st = lev_vehicle_parse("base = \"quadricycle\"\n", "x", NULL, NULL, v, NULL, &err);
    CHECK_INT(st, LEV_OK);
    CHECK(memcmp(v, &def, sizeof def) == 0);
    CHECK_INT(v->speed_point, LEV_SPEED_END);
    /* ... and a file that says "end" has it */
    st = lev_vehicle_parse("[model]\nspeed_point = \"end\"\n", "x", NULL, NULL, v,
                           NULL, &err);
    CHECK_INT(st, LEV_OK);
    CHECK_INT(v->speed_point, LEV_SPEED_END);
    /* a car's base: its preset, not the quadricycle's lead-acid values */
    lev_vehicle cc;
    CHECK_INT(lev_vehicle_preset("changchun", &cc, NULL), LEV_OK);
    st = lev_vehicle_parse("# a BEV\nbase = 'changchun'\n[aux]\npower_W = 300\n",
                           "x", NULL, NULL, v, NULL, &err);
    CHECK_INT(st, LEV_OK);
    cc.aux_power_W = 300.0;
    CHECK(memcmp(v, &cc, sizeof cc) == 0);
    /* refused: an unknown preset, a second base, a base under a section,
     * a base that is not a string, a base with --set */
    st = lev_vehicle_parse("base = \"tesla\"\n", "f.toml", NULL, NULL, v, NULL, &err);
    CHECK_INT(st, LEV_E_UNKNOWN);
    CHECK_CONTAINS(err.message, "f.toml:1: base: unknown vehicle preset 'tesla'");
    st = lev_vehicle_parse("base = \"twizy\"\nbase = \"twizy\"\n", "f.toml", NULL,
                           NULL, v, NULL, &err);
    CHECK_INT(st, LEV_E_PARSE);
    CHECK_CONTAINS(err.message, "f.toml:2: base: duplicate key");
    st = lev_vehicle_parse("[vehicle]\nbase = \"twizy\"\n", "f.toml", NULL, NULL, v,
                           NULL, &err);
    CHECK(st != LEV_OK);
    CHECK_CONTAINS(err.message, "f.toml:2");
    st = lev_vehicle_parse("base = 3\n", "f.toml", NULL, NULL, v, NULL, &err);
    CHECK_INT(st, LEV_E_PARSE);
    CHECK_CONTAINS(err.message, "preset name in quotes");
    CHECK(lev_vehicle_set(v, "base=twizy", &err) != LEV_OK);

    /* out aliasing base */
    lev_vehicle_default(v);
    st = lev_vehicle_parse("[aux]\npower_W = 150\n", "x", NULL, v, v, NULL,
                           &err);
    CHECK_INT(st, LEV_OK);
    CHECK_NEAR(v->aux_power_W, 150.0, 0.0);
    CHECK_NEAR(v->mass_kg, 898.0, 0.0);

    /* a partial table: new values over the current axis */
    st = parse("[battery]\nr_ohm = [0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, "
               "0.05, 0.05, 0.05, 0.05]\n",
               v, NULL, &err);
    CHECK_(st == LEV_OK, "%s", err.message);
    CHECK_NEAR(lev_table1_eval(&v->battery_r, 0.33, NULL), 0.05, 0.0);
    free(v);
}

/* ---- overrides --------------------------------------------------------- */

static void test_set(void)
{
    lev_vehicle *v = malloc(sizeof *v);
    if (!v)
        return;
    lev_vehicle_default(v);
    lev_error err;
    lev_error_clear(&err);
    CHECK_INT(lev_vehicle_set(v, "vehicle.rolling_coef=0.004", &err), LEV_OK);
    CHECK_NEAR(v->rolling_coef, 0.004, 0.0);
    CHECK_INT(lev_vehicle_set(v, " aux.power_W = 250 ", &err), LEV_OK);
    CHECK_NEAR(v->aux_power_W, 250.0, 0.0);
    CHECK_INT(lev_vehicle_set(v, "vehicle.max_speed_kmh=60", &err), LEV_OK);
    CHECK_NEAR(v->max_speed_mps, 60.0 / 3.6, 0.0);
    CHECK_INT(lev_vehicle_set(v, "vehicle.name=My car", &err), LEV_OK);
    CHECK(strcmp(v->name, "My car") == 0);
    CHECK_INT(lev_vehicle_set(v, "vehicle.name=\"quoted\"", &err), LEV_OK);
    CHECK(strcmp(v->name, "quoted") == 0);
    CHECK_INT(lev_vehicle_set(v, "vehicle.tyre=145/80R13", &err), LEV_OK);
    CHECK_NEAR(v->rolling_radius_m, (116 + 165.1) * 0.97 / 1000, 1e-12);
    CHECK_INT(lev_vehicle_set(v, "gearbox.eff=[0.96,0.95]", &err), LEV_OK);
    CHECK_NEAR(v->gearbox_eff.y[1], 0.95, 0.0);
    CHECK_INT(lev_vehicle_set(v, "gearbox.type=fixed", &err), LEV_OK);
    CHECK_INT(lev_vehicle_set(v, "gearbox.ratio=3", &err), LEV_OK);
    CHECK_INT(v->gearbox, LEV_GEARBOX_FIXED);
    CHECK_NEAR(v->ratio_min, 3.0, 0.0);
    CHECK_INT(v->ratio_count, 1);
    CHECK_INT(lev_vehicle_set(v, "battery.units=5", &err), LEV_OK);
    CHECK_NEAR(lev_table1_eval(&v->battery_ocv, 1.0, NULL), 60.0, 1e-12);
    CHECK_INT(lev_vehicle_set(v, "motor.eff_speed_radps=[0,100,200,300,400,"
                                 "500,600,700,800,900,1000,1100,1200,1300,"
                                 "1400,1500,1600,1700,1800,1900]",
                              &err),
              LEV_OK);
    CHECK_NEAR(v->motor_eff.y[19], 1900.0, 0.0);

    expect_set_fail("vehicle.rolling_coef", LEV_E_PARSE, "section.key=value",
                    NULL);
    expect_set_fail("vehicle.mas_kg=900", LEV_E_UNKNOWN, "vehicle.mas_kg",
                    "did you mean 'mass_kg'");
    expect_set_fail("vehicel.mass_kg=900", LEV_E_UNKNOWN, "[vehicel]",
                    "did you mean [vehicle]");
    expect_set_fail("mass_kg=900", LEV_E_UNKNOWN, "vehicle.mass_kg", NULL);
    expect_set_fail("vehicle.mass_kg=", LEV_E_PARSE, "vehicle.mass_kg",
                    "missing value");
    expect_set_fail("vehicle.mass_kg=-3", LEV_E_INVALID, "vehicle.mass_kg",
                    "must be in [1, 1e+06]");
    expect_set_fail("vehicle.mass_kg=heavy", LEV_E_PARSE, "expected a number",
                    NULL);
    expect_set_fail("vehicle.mass_kg=900 kg", LEV_E_PARSE, "unexpected text",
                    NULL);
    expect_set_fail("vehicle.mass_bodywork_kg=600", LEV_E_INVALID,
                    "mass_powertrain_kg", "vehicle.mass_kg");
    expect_set_fail("gearbox.ratio=3", LEV_E_INVALID, "gearbox.ratio",
                    "fixed");
    expect_set_fail("motor.rated_power_W=20000", LEV_E_INVALID,
                    "above the peak power", NULL);
    expect_set_fail("gearbox.eff=[0.9,0.9,0.9]", LEV_E_INVALID, "eff_ratio",
                    "give eff_ratio too");
    expect_set_fail("inverter.eff=nan", LEV_E_INVALID, "NaN", NULL);
    free(v);
}

/* ---- map files and the CSV layout ---------------------------------- */

static void test_map_csv(void)
{
    lev_vehicle *v = malloc(sizeof *v), *def = malloc(sizeof *def);
    lev_table2 *t = malloc(sizeof *t);
    if (!v || !def || !t)
        return;
    lev_vehicle_default(def);
    size_t n = lev_table2_format_csv(&def->cvt_map, "omega_fd\\P_r", NULL, 0);
    char *csv = malloc(n + 1);
    if (!csv)
        return;
    CHECK_INT(lev_table2_format_csv(&def->cvt_map, "omega_fd\\P_r", csv, n + 1),
              n);
    lev_error err;
    lev_error_clear(&err);
    CHECK_INT(lev_table2_parse_csv(csv, "m.csv", t, &err), LEV_OK);
    CHECK(tables2_equal(t, &def->cvt_map));

    /* a map file next to the vehicle file */
    char path[512];
    snprintf(path, sizeof path, "%s/vf_cvt_map.csv", LEVSIM_TEST_TMP);
    CHECK(write_file(path, csv));
    lev_vehicle_set(def, "gearbox.ratio_count=13", &err);
    int st = parse("[gearbox]\nmap_file = \"vf_cvt_map.csv\"\n", v, NULL, &err);
    CHECK_(st == LEV_OK, "map_file: %s", err.message);
    CHECK(tables2_equal(&v->cvt_map, &def->cvt_map));
    /* through lev_vehicle_load, relative to the file's folder */
    char vpath[512];
    snprintf(vpath, sizeof vpath, "%s/vf_vehicle.toml", LEVSIM_TEST_TMP);
    CHECK(write_file(vpath, "[gearbox]\nmap_file = \"vf_cvt_map.csv\"\n"
                            "[motor]\neff_file = \"vf_eff.csv\"\n"));
    snprintf(path, sizeof path, "%s/vf_eff.csv", LEVSIM_TEST_TMP);
    CHECK(write_file(path, "\xEF\xBB\xBF# motor efficiency\r\n"
                           "\"T \"\"Nm\"\", w\",0,500,1000\r\n"
                           "-40, 0.8, 0.85, 0.86\r\n"
                           "\r\n"
                           "40, 0.82, 0.9, 0.91\r\n"));
    lev_vehicle_derived d;
    st = lev_vehicle_load(vpath, NULL, v, &d, &err);
    CHECK_(st == LEV_OK, "load with map files: %s", err.message);
    CHECK(tables2_equal(&v->cvt_map, &def->cvt_map));
    CHECK_INT(v->motor_eff.nx, 2);
    CHECK_INT(v->motor_eff.ny, 3);
    CHECK_NEAR(v->motor_eff.z[5], 0.91, 0.0);

    /* CSV errors carry the CSV line */
    static const struct {
        const char *csv;
        int status;
        const char *s1, *s2;
    } bad[] = {
        {"x,1,2\n0,1,1\n1,1\n", LEV_E_PARSE, "m.csv:3:", "ragged"},
        {"x,1,2\n0,1,1\n1,1,1,1\n", LEV_E_PARSE, "m.csv:3:", "ragged"},
        {"x,1,2\n0,1,nan\n", LEV_E_INVALID, "m.csv:2:", "column 3"},
        {"x,1,2\n0,1,abc\n", LEV_E_PARSE, "m.csv:2:", "'abc'"},
        {"x,2,1\n0,1,1\n", LEV_E_INVALID, "m.csv:1:", "strictly increasing"},
        {"x,1,2\n1,1,1\n0,1,1\n", LEV_E_INVALID, "m.csv:3:", "strictly"},
        {"x,1,2\n", LEV_E_PARSE, "no data rows", NULL},
        {"# only\n", LEV_E_PARSE, "no header", NULL},
        {"x,1,,2\n0,1,1,1\n", LEV_E_PARSE, "empty field", "column 3"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        lev_error_clear(&err);
        st = lev_table2_parse_csv(bad[i].csv, "m.csv", t, &err);
        CHECK_(st == bad[i].status, "csv %zu: status %d (%s)", i, st,
               err.message);
        CHECK_CONTAINS(err.message, bad[i].s1);
        if (bad[i].s2)
            CHECK_CONTAINS(err.message, bad[i].s2);
    }
    /* too many columns */
    char big[8192];
    size_t used = (size_t)snprintf(big, sizeof big, "x");
    for (int j = 0; j <= LEV_TABLE2_MAX; j++)
        used += (size_t)snprintf(big + used, sizeof big - used, ",%d", j);
    snprintf(big + used, sizeof big - used, "\n");
    lev_error_clear(&err);
    CHECK_INT(lev_table2_parse_csv(big, "m.csv", t, &err), LEV_E_RANGE);
    CHECK_CONTAINS(err.message, "too many columns");

    /* a bad value inside a map file: both files named */
    snprintf(path, sizeof path, "%s/vf_bad_eff.csv", LEVSIM_TEST_TMP);
    CHECK(write_file(path, "T,0,500\n-40,0.8,0.8\n40,0.8,1.3\n"));
    expect_fail("[motor]\n\neff_file = \"vf_bad_eff.csv\"\n", LEV_E_INVALID,
                "t.toml:3: motor.eff_file:", "vf_bad_eff.csv:3:",
                "row 2, column 2 must be in (0, 1]");
    snprintf(path, sizeof path, "%s/vf_ragged.csv", LEVSIM_TEST_TMP);
    CHECK(write_file(path, "T,0,500\n-40,0.8,0.8\n40,0.8\n"));
    expect_fail("[motor]\neff_file = \"vf_ragged.csv\"\n", LEV_E_PARSE,
                "t.toml:2: motor.eff_file:", "vf_ragged.csv:3:", "ragged");
    free(csv);
    free(t);
    free(v);
    free(def);
}

static void test_example_file(void)
{
    lev_vehicle *v = malloc(sizeof *v), *def = malloc(sizeof *def);
    if (!v || !def)
        return;
    lev_vehicle_default(def);
    lev_vehicle_derived d;
    lev_error err;
    lev_error_clear(&err);
    int st = lev_vehicle_load(LEVSIM_SOURCE_DIR "/data/vehicles/quadricycle.toml",
                              NULL, v, &d, &err);
    CHECK_(st == LEV_OK, "quadricycle.toml: %s", err.message);
    /* Every scalar equals the default to 1e-12, except the two values the
     * file derives from dimensions: the default holds the thesis's rounded
     * 0.257 m and 2.14 m^2, the file the unrounded 0.257147 and 2.14125.
     * Those two are checked to the thesis's three digits. */
    compare_vehicles(v, def, 1e-12, "rolling_radius_m frontal_area_m2");
    CHECK_NEAR(v->rolling_radius_m, def->rolling_radius_m, 0.0005);
    CHECK_NEAR(v->frontal_area_m2, def->frontal_area_m2, 0.005);
    CHECK_INT(d.mass_kg, 1);
    CHECK_INT(d.rolling_radius_m, 1);
    CHECK_INT(d.frontal_area_m2, 1);
    CHECK_INT(d.battery_tables, 1);
    free(v);
    free(def);
}

/* ---- the catalogue of bad inputs --------------------------------------- */

static void test_bad_inputs(void)
{
    expect_fail("[vehicle]\nmass_kg = 900\nmas_kg = 1\n", LEV_E_UNKNOWN,
                "t.toml:3:", "unknown key 'mas_kg' in [vehicle]",
                "did you mean 'mass_kg'");
    expect_fail("[motor]\npeak_power = 1\n", LEV_E_UNKNOWN, "t.toml:2:",
                "motor.peak_power", "did you mean 'peak_power_W'");
    expect_fail("[vehicle]\nair_density_kgpm3 = 1.2\n", LEV_E_UNKNOWN,
                "t.toml:2:", "belongs in [environment]", NULL);
    expect_fail("[vehicle]\nfoo = 1\n", LEV_E_UNKNOWN, "t.toml:2:",
                "unknown key 'foo'", NULL);
    expect_fail("# x\n[engine]\n", LEV_E_UNKNOWN, "t.toml:2:",
                "unknown section [engine]", NULL);
    expect_fail("[vehicel]\n", LEV_E_UNKNOWN, "t.toml:1:", "[vehicel]",
                "did you mean [vehicle]");
    expect_fail("[vehicle]\nmass_kg = 900\n\nmass_kg = 910\n", LEV_E_PARSE,
                "t.toml:4: vehicle.mass_kg:", "duplicate key",
                "first given on line 2");
    expect_fail("[vehicle]\n[aux]\n[vehicle]\n", LEV_E_PARSE, "t.toml:3:",
                "appears twice", NULL);
    expect_fail("[vehicle]\nmass_kg =\n", LEV_E_PARSE,
                "t.toml:2: vehicle.mass_kg:", "missing value", NULL);
    expect_fail("[vehicle]\nmass_kg = # none\n", LEV_E_PARSE, "t.toml:2:",
                "missing value", NULL);
    expect_fail("[vehicle]\nmass_kg 900\n", LEV_E_PARSE, "t.toml:2:",
                "expected '='", NULL);
    expect_fail("[vehicle]\nmass_kg = \"900\"\n", LEV_E_PARSE,
                "t.toml:2: vehicle.mass_kg:",
                "expected a number, got a string", NULL);
    expect_fail("[vehicle]\nmass_kg = true\n", LEV_E_PARSE, "t.toml:2:",
                "expected a number, got true", NULL);
    expect_fail("[vehicle]\nmass_kg = 900kg\n", LEV_E_PARSE, "t.toml:2:",
                "expected a number, got '900kg'", NULL);
    expect_fail("[vehicle]\nname = 5\n", LEV_E_PARSE, "vehicle.name",
                "expected a string", NULL);
    expect_fail("[gearbox]\ntype = cvt\n", LEV_E_PARSE, "gearbox.type",
                "double quotes", NULL);
    expect_fail("[gearbox]\ntype = \"auto\"\n", LEV_E_INVALID, "t.toml:2:",
                "\"cvt\" or \"fixed\"", NULL);
    expect_fail("[vehicle]\nmass_kg = nan\n", LEV_E_INVALID,
                "t.toml:2: vehicle.mass_kg:", "NaN", NULL);
    expect_fail("[vehicle]\nmass_kg = inf\n", LEV_E_INVALID, "t.toml:2:",
                "infinite", NULL);
    expect_fail("[vehicle]\nmass_kg = -inf\n", LEV_E_INVALID, "t.toml:2:",
                "infinite", NULL);
    expect_fail("[vehicle]\nmass_kg = 1e999\n", LEV_E_INVALID, "t.toml:2:",
                "range of a double", NULL);
    expect_fail("[gearbox]\neff_ratio = [2,\n  3,\n  nan]\n", LEV_E_INVALID,
                "t.toml:4: gearbox.eff_ratio:", "element 3 is NaN", NULL);
    expect_fail("[gearbox]\neff_ratio = [2, 3,\n", LEV_E_PARSE, "t.toml:2:",
                "unterminated array", NULL);
    expect_fail("[gearbox]\neff_ratio = [2, 3\neff = [0.9, 0.9]\n",
                LEV_E_PARSE, "t.toml:3:", "missing its ']'", NULL);
    expect_fail("[vehicle]\nname = \"open\n", LEV_E_PARSE, "t.toml:2:",
                "unterminated string", NULL);
    expect_fail("[motor]\neff_torque_Nm = [-40, 40]\neff_speed_radps = [0, "
                "500]\neff = [\n  [0.8, 0.8],\n  [0.8],\n]\n",
                LEV_E_PARSE, "t.toml:6: motor.eff:",
                "ragged map: row 2 has 1 value, row 1 has 2", NULL);
    expect_fail("[gearbox]\neff_ratio = [2, 3, 3]\neff = [0.9, 0.9, 0.9]\n",
                LEV_E_INVALID, "t.toml:2: gearbox.eff_ratio:",
                "strictly increasing: element 3", NULL);
    expect_fail("[battery]\nsoc_ocv = [0,\n 0.5,\n 0.4,\n 1]\nocv_V = [1, 2, "
                "3, 4]\n",
                LEV_E_INVALID, "t.toml:4: battery.soc_ocv:", "element 3",
                NULL);
    expect_fail("[gearbox]\neff_ratio = [2, 4.5]\neff = [0.97,\n 1.2]\n",
                LEV_E_INVALID, "t.toml:4: gearbox.eff:",
                "element 2 must be in (0, 1], got 1.2", NULL);
    expect_fail("[inverter]\neff = 1.2\n", LEV_E_INVALID,
                "t.toml:2: inverter.eff:", "must be in (0, 1], got 1.2", NULL);
    expect_fail("[driveline]\nfinal_drive_eff = 0\n", LEV_E_INVALID,
                "t.toml:2:", "(0, 1]", NULL);
    expect_fail("[vehicle]\ndriving_axle_share = 1.5\n", LEV_E_INVALID,
                "t.toml:2:", "driving_axle_share", "(0, 1]");
    expect_fail("[vehicle]\n\nmass_kg = -898\n", LEV_E_INVALID,
                "t.toml:3: vehicle.mass_kg:", "must be in [1, 1e+06], got -898", NULL);
    expect_fail("[vehicle]\nmass_driver_kg = -70\n", LEV_E_INVALID,
                "t.toml:2:", ">= 0", NULL);
    expect_fail("[vehicle]\nmass_kg = 898\nmass_bodywork_kg = 650\n"
                "mass_powertrain_kg = 10\nmass_driver_kg = 70\n",
                LEV_E_INVALID, "t.toml:3: vehicle.mass_bodywork_kg:",
                "either mass_kg (line 2) or its parts", NULL);
    expect_fail("[vehicle]\nmass_bodywork_kg = 650\nmass_driver_kg = 70\n",
                LEV_E_INVALID, "t.toml:2:", "mass_powertrain_kg is missing",
                NULL);
    expect_fail("[vehicle]\nrolling_radius_m = 0.26\ntyre = \"125/80R13\"\n",
                LEV_E_INVALID, "t.toml:3: vehicle.tyre:",
                "conflicts with rolling_radius_m on line 2", NULL);
    expect_fail("[vehicle]\nfrontal_area_m2 = 2\nwidth_mm = 1500\n",
                LEV_E_INVALID, "t.toml:3:", "frontal_area_m2", NULL);
    expect_fail("[vehicle]\nwidth_mm = 1500\nheight_mm = 1565\n",
                LEV_E_INVALID, "t.toml:2:", "ground_clearance_mm is missing",
                NULL);
    expect_fail("[vehicle]\nwidth_mm = 1500\nheight_mm = 100\n"
                "ground_clearance_mm = 165\ntyre_width_mm = 125\n",
                LEV_E_INVALID, "t.toml:3:", "above the ground clearance",
                NULL);
    expect_fail("[vehicle]\ntyre_radius_factor = 0.96\n", LEV_E_INVALID,
                "t.toml:2:", "tyre = ", NULL);
    expect_fail("[environment]\ngrade_pct = 3\ngrade_deg = 1\n",
                LEV_E_INVALID, "t.toml:3:", "conflicts with grade_pct", NULL);
    expect_fail("[vehicle]\nmax_speed_kmh = 50\nmax_speed_mps = 13\n",
                LEV_E_INVALID, "t.toml:3:", "conflicts", NULL);
    expect_fail("[gearbox]\nratio_count = 12.5\n", LEV_E_INVALID, "t.toml:2:",
                "whole number", NULL);
    expect_fail("[gearbox]\nratio_max = 1.5\n", LEV_E_INVALID,
                "t.toml:2: gearbox.ratio_max:", "above ratio_min", NULL);
    expect_fail("[battery]\nsoc_min = 0.5\nsoc_max = 0.4\n", LEV_E_INVALID,
                "t.toml:2:", "below soc_max", NULL);
    expect_fail("[battery]\nunits = 0\n", LEV_E_INVALID, "t.toml:2:",
                "battery.units", NULL);
    /* too many elements: 1-D, map axis, map rows, map columns */
    {
        char text[8192];
        size_t n = (size_t)snprintf(text, sizeof text,
                                    "[gearbox]\neff_ratio = [\n");
        for (int i = 0; i <= LEV_TABLE1_MAX; i++)
            n += (size_t)snprintf(text + n, sizeof text - n, "%d,\n", i + 1);
        snprintf(text + n, sizeof text - n, "]\n");
        /* element 129 is on line 3 + 128 */
        expect_fail(text, LEV_E_RANGE, "t.toml:131: gearbox.eff_ratio:",
                    "too many values: at most 128", NULL);
        n = (size_t)snprintf(text, sizeof text, "[gearbox]\nmap_power_W = [");
        for (int i = 0; i <= LEV_TABLE2_MAX; i++)
            n += (size_t)snprintf(text + n, sizeof text - n, "%d, ", i);
        snprintf(text + n, sizeof text - n, "]\n");
        expect_fail(text, LEV_E_RANGE, "t.toml:2: gearbox.map_power_W:",
                    "at most 64", NULL);
        n = (size_t)snprintf(text, sizeof text, "[gearbox]\nmap_ratio = [\n");
        for (int i = 0; i <= LEV_TABLE2_MAX; i++)
            n += (size_t)snprintf(text + n, sizeof text - n, "[2],\n");
        snprintf(text + n, sizeof text - n, "]\n");
        expect_fail(text, LEV_E_RANGE, "t.toml:67:", "too many rows", NULL);
        n = (size_t)snprintf(text, sizeof text, "[gearbox]\nmap_ratio = [[");
        for (int i = 0; i <= LEV_TABLE2_MAX; i++)
            n += (size_t)snprintf(text + n, sizeof text - n, "2, ");
        snprintf(text + n, sizeof text - n, "]]\n");
        expect_fail(text, LEV_E_RANGE, "t.toml:2:", "at most 64 in a row",
                    NULL);
    }
    /* table parts that do not fit together */
    expect_fail("[gearbox]\neff_ratio = [2, 3, 4.5]\neff = [0.9, 0.9]\n",
                LEV_E_INVALID, "t.toml:3: gearbox.eff:",
                "has 2 values but eff_ratio has 3", NULL);
    expect_fail("[battery]\nocv_V = [60, 72]\n", LEV_E_INVALID,
                "t.toml:2:", "give soc_ocv too", NULL);
    expect_fail("[gearbox]\nmap_ratio = [[2, 3], [3, 4]]\n", LEV_E_INVALID,
                "t.toml:2: gearbox.map_ratio:", "give map_speed_radps too",
                NULL);
    expect_fail("[gearbox]\nmap_file = \"vf_cvt_map.csv\"\nmap_ratio = [[2]]\n",
                LEV_E_INVALID, "t.toml:3:", "conflicts with map_file", NULL);
    expect_fail("[gearbox]\neff = [[0.9]]\n", LEV_E_PARSE, "t.toml:2:",
                "array of arrays", NULL);
    expect_fail("[motor]\neff = [0.9, 0.9]\n", LEV_E_PARSE, "t.toml:2:",
                "array of rows", NULL);
    expect_fail("[vehicle]\nmass_kg = [900]\n", LEV_E_PARSE, "t.toml:2:",
                "expected a number, got an array", NULL);
    expect_fail("[gearbox]\neff_ratio = []\n", LEV_E_PARSE, "t.toml:2:",
                "empty array", NULL);
    expect_fail("[gearbox]\neff_ratio = [2,, 3]\n", LEV_E_PARSE, "t.toml:2:",
                "missing value before ','", NULL);
    /* map file that does not exist */
    expect_fail("[gearbox]\n# the map\nmap_file = \"no_such_map.csv\"\n",
                LEV_E_IO, "t.toml:3: gearbox.map_file:", "no_such_map.csv",
                "cannot open");
    /* syntax outside values */
    expect_fail("mass_kg = 900\n", LEV_E_PARSE, "t.toml:1:",
                "before any section header", "[vehicle]");
    expect_fail("[vehicle]\nmass_kg = 900 900\n", LEV_E_PARSE, "t.toml:2:",
                "unexpected text after the value", NULL);
    expect_fail("[vehicle\n", LEV_E_PARSE, "t.toml:1:", "closing ']'", NULL);
    expect_fail("[[vehicle]]\n", LEV_E_PARSE, "t.toml:1:", "not supported",
                NULL);
    expect_fail("[vehicle]\nbody.mass = 1\n", LEV_E_PARSE, "t.toml:2:",
                "dotted keys", NULL);
    expect_fail("[vehicle]\n\"mass_kg\" = 1\n", LEV_E_PARSE, "t.toml:2:",
                "quoted keys", NULL);
    expect_fail("[vehicle]\nmass_kg = 900\r\rx", LEV_E_PARSE, "t.toml:2:",
                "carriage return", NULL);
    expect_fail("[vehicle]\nname = \"a\\qb\"\n", LEV_E_PARSE, "t.toml:2:",
                "invalid escape", NULL);
    expect_fail("[vehicle]\nname = \"0123456789012345678901234567890123456789"
                "012345678901234567890123\"\n",
                LEV_E_INVALID, "t.toml:2:", "too long", NULL);
    /* caught by lev_vehicle_check after the per-key checks */
    expect_fail("[motor]\ntorque_speed_radps = [0]\ntorque_peak_Nm = [37]\n",
                LEV_E_INVALID, "t.toml", "motor.torque_peak_Nm", NULL);
}

int main(void)
{
    test_round_trip_default();
    test_round_trip_odd();
    test_derived();
    test_tyres();
    test_grade();
    test_syntax();
    test_set();
    test_map_csv();
    test_example_file();
    test_bad_inputs();
    return CHECK_DONE();
}
