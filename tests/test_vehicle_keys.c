/* Vehicle keys by name (levsim.h): lev_vehicle_set_number gives the same
 * vehicle, bit for bit, and the same status and message as the text path
 * lev_vehicle_set for every numeric key of every preset at values inside,
 * on and outside its range; lev_vehicle_get reads back what was set; the
 * key list is the file's (every key documented in docs/vehicle-file.md,
 * units from the names); lev_vehicle_check applies the keys' ranges. */
#include "check.h"
#include "levsim/levsim.h"

#include <stdlib.h>
#include <string.h>

#ifndef LEVSIM_SOURCE_DIR
#error "compile with -DLEVSIM_SOURCE_DIR=\"...\""
#endif

static const char *const PRESETS[] = {"quadricycle", "quadricycle-initial",
                                      "twizy", "changchun", "changchun-dyno"};

static void test_same_as_text(void)
{
    lev_vehicle *base = malloc(sizeof *base), *a = malloc(sizeof *a),
                *b = malloc(sizeof *b);
    int n = lev_vehicle_key_count();
    size_t compared = 0, refused = 0, mismatches = 0;
    for (size_t p = 0; p < sizeof PRESETS / sizeof *PRESETS; p++) {
        lev_error err;
        CHECK_INT(lev_vehicle_preset(PRESETS[p], base, &err), LEV_OK);
        for (int k = 0; k < n; k++) {
            lev_key_info ki;
            CHECK_INT(lev_vehicle_key(k, &ki), LEV_OK);
            if (!(ki.flags & LEV_KEY_VALUE))
                continue;
            double cur = NAN;
            CHECK_INT(lev_vehicle_get(base, ki.name, &cur, &err), LEV_OK);
            double lo = isfinite(ki.lo) ? ki.lo : -1e3;
            double hi = isfinite(ki.hi) ? ki.hi : (isfinite(cur) ? 2.0 * fabs(cur) + 10.0 : 1e3);
            double xs[8] = {cur, lo, hi, 0.5 * (lo + hi), lo + 0.1 * (hi - lo),
                            lo - 1.0, hi + 1.0, 0.0};
            if (ki.kind == LEV_KEY_INTEGER)
                xs[3] = floor(xs[3]), xs[4] = 0.5; /* 0.5: not whole */
            for (int i = 0; i < 8; i++) {
                lev_error e1, e2;
                lev_error_clear(&e1);
                lev_error_clear(&e2);
                memcpy(a, base, sizeof *a);
                memcpy(b, base, sizeof *b);
                int s1 = lev_vehicle_set_number(a, ki.name, xs[i], &e1);
                char text[200];
                snprintf(text, sizeof text, "%s=%.17g", ki.name, xs[i]);
                int s2 = lev_vehicle_set(b, text, &e2);
                compared++;
                refused += s2 != LEV_OK;
                int same = s1 == s2 && memcmp(a, b, sizeof *a) == 0 &&
                           (s1 == LEV_OK || strcmp(e1.message, e2.message) == 0);
                if (!same) {
                    mismatches++;
                    CHECK_(0, "%s %s=%.17g: %d \"%s\" vs text %d \"%s\"",
                           PRESETS[p], ki.name, xs[i], s1, e1.message, s2,
                           e2.message);
                }
                if (s1 == LEV_OK) {
                    double back = NAN;
                    CHECK_INT(lev_vehicle_get(a, ki.name, &back, &err), LEV_OK);
                    CHECK_(fabs(back - xs[i]) <= 1e-12 * (1.0 + fabs(xs[i])),
                           "%s: set %.17g, read %.17g", ki.name, xs[i], back);
                }
            }
        }
    }
    CHECK(compared > 1000);
    CHECK(refused > 100);      /* the outside values were tried */
    CHECK(refused < compared); /* and the inside ones */
    CHECK_INT(mismatches, 0);
    free(base);
    free(a);
    free(b);
}

static void test_get_and_errors(void)
{
    lev_vehicle *v = malloc(sizeof *v);
    lev_error err;
    CHECK_INT(lev_vehicle_preset("quadricycle", v, &err), LEV_OK);
    double x = 0.0;
    CHECK_INT(lev_vehicle_get(v, "vehicle.mass_kg", &x, &err), LEV_OK);
    CHECK_NEAR(x, v->mass_kg, 0.0);
    CHECK_INT(lev_vehicle_get(v, "vehicle.max_speed_kmh", &x, &err), LEV_OK);
    CHECK_NEAR(x, v->max_speed_mps * 3.6, 1e-9);
    CHECK_INT(lev_vehicle_get(v, "vehicle.mass", &x, &err), LEV_E_UNKNOWN);
    CHECK_CONTAINS(err.message, "mass_kg");
    CHECK(isnan(x));
    CHECK_INT(lev_vehicle_get(v, "vehicel.mass_kg", &x, &err), LEV_E_UNKNOWN);
    CHECK_INT(lev_vehicle_get(v, "mass_kg", &x, &err), LEV_E_UNKNOWN);
    CHECK_INT(lev_vehicle_get(v, "vehicle.mass_kg ", &x, &err), LEV_E_UNKNOWN);
    CHECK_INT(lev_vehicle_get(v, "vehicle.mass_kg=3", &x, &err), LEV_E_UNKNOWN);
    {
        char longkey[200];
        memset(longkey, 'a', sizeof longkey);
        memcpy(longkey, "vehicle.", 8);
        longkey[sizeof longkey - 1] = '\0';
        CHECK_INT(lev_vehicle_get(v, longkey, &x, &err), LEV_E_UNKNOWN);
        CHECK_CONTAINS(err.message, "unknown key");
    }
    CHECK_INT(lev_vehicle_get(v, "vehicle.tyre_width_mm", &x, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "input");
    CHECK_INT(lev_vehicle_get(v, "vehicle.name", &x, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "string");
    CHECK_INT(lev_vehicle_get(v, "battery.ocv_V", &x, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "table");
    CHECK_INT(lev_vehicle_get(NULL, "vehicle.mass_kg", &x, &err), LEV_E_INVALID);
    CHECK_INT(lev_vehicle_get(v, NULL, &x, &err), LEV_E_INVALID);
    CHECK_INT(lev_vehicle_set_number(v, "vehicle.mass_kg", NAN, &err), LEV_E_INVALID);
    CHECK_INT(lev_vehicle_set_number(v, "vehicle.mass_kg", INFINITY, &err),
              LEV_E_INVALID);
    CHECK_INT(lev_vehicle_set_number(NULL, "vehicle.mass_kg", 1.0, &err),
              LEV_E_INVALID);
    CHECK_INT(lev_vehicle_set_number(v, "vehicle.nope", 1.0, &err), LEV_E_UNKNOWN);
    /* a rebuilding key goes through the text path and rebuilds */
    lev_vehicle *w = malloc(sizeof *w);
    memcpy(w, v, sizeof *w);
    CHECK_INT(lev_vehicle_set_number(w, "motor.peak_power_W", 15000.0, &err), LEV_OK);
    CHECK(memcmp(&w->motor_peak_torque, &v->motor_peak_torque,
                 sizeof w->motor_peak_torque) != 0);
    /* cross checks: rated above peak, soc_min above soc_max */
    memcpy(w, v, sizeof *w);
    CHECK_INT(lev_vehicle_set_number(w, "motor.rated_power_W", 1e6, &err),
              LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "above the peak");
    CHECK(memcmp(w, v, sizeof *w) == 0);
    CHECK_INT(lev_vehicle_set_number(w, "battery.soc_min", 0.3, &err), LEV_OK);
    CHECK_INT(lev_vehicle_set_number(w, "battery.soc_max", 0.2, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "below soc_max");
    CHECK_NEAR(w->soc_max, v->soc_max, 0.0);

    /* lev_vehicle_check applies the keys' ranges to a struct set by hand */
    memcpy(w, v, sizeof *w);
    w->drag_coef = 5.0;
    CHECK_INT(lev_vehicle_check(w, "struct", &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "vehicle.drag_coef");
    CHECK_CONTAINS(err.message, "in [0, 3]");
    memcpy(w, v, sizeof *w);
    w->regen_max_decel_mps2 = 20.0;
    CHECK_INT(lev_vehicle_check(w, "struct", &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "brake.regen_max_decel_mps2");
    memcpy(w, v, sizeof *w);
    CHECK_INT(lev_vehicle_check(w, "struct", &err), LEV_OK);
    free(w);
    free(v);
}

static void test_key_list(void)
{
    int n = lev_vehicle_key_count();
    CHECK(n > 100);
    lev_key_info ki;
    CHECK_INT(lev_vehicle_key(-1, &ki), LEV_E_INVALID);
    CHECK_INT(lev_vehicle_key(n, &ki), LEV_E_INVALID);
    CHECK_INT(lev_vehicle_key(0, NULL), LEV_E_INVALID);
    FILE *f = fopen(LEVSIM_SOURCE_DIR "/docs/vehicle-file.md", "rb");
    CHECK(f != NULL);
    static char doc[400000];
    size_t len = f ? fread(doc, 1, sizeof doc - 1, f) : 0;
    doc[len] = '\0';
    if (f)
        fclose(f);
    int undocumented = 0, units_ok = 0, values = 0;
    for (int k = 0; k < n; k++) {
        CHECK_INT(lev_vehicle_key(k, &ki), LEV_OK);
        const char *dot = strchr(ki.name, '.');
        CHECK(dot != NULL);
        if (!dot)
            continue;
        char quoted[80], in_section[96];
        snprintf(quoted, sizeof quoted, "`%s`", dot + 1);
        snprintf(in_section, sizeof in_section, "`[%.*s] %s`", (int)(dot - ki.name),
                 ki.name, dot + 1);
        if (!strstr(doc, quoted) && !strstr(doc, in_section)) {
            undocumented++;
            CHECK_(0, "%s is not in docs/vehicle-file.md", ki.name);
        }
        for (int j = 0; j < k; j++) {
            lev_key_info kj;
            lev_vehicle_key(j, &kj);
            CHECK_(strcmp(kj.name, ki.name) != 0, "%s listed twice", ki.name);
        }
        if (strcmp(ki.name, "vehicle.mass_kg") == 0)
            units_ok += strcmp(ki.unit, "kg") == 0 && ki.lo == 1.0 &&
                        !ki.lo_open && ki.kind == LEV_KEY_NUMBER;
        if (strcmp(ki.name, "vehicle.max_speed_kmh") == 0)
            units_ok += strcmp(ki.unit, "km/h") == 0;
        if (strcmp(ki.name, "thermal.battery_cp_J_per_kgK") == 0)
            units_ok += strcmp(ki.unit, "J/(kg K)") == 0;
        if (strcmp(ki.name, "motor.peak_torque_Nm") == 0)
            units_ok += strcmp(ki.unit, "N m") == 0;
        if (strcmp(ki.name, "inverter.eff") == 0)
            units_ok += ki.unit[0] == '\0' && ki.lo_open && !ki.hi_open &&
                        strcmp(ki.range, "in (0, 1]") == 0;
        if (strcmp(ki.name, "battery.soc_ocv") == 0)
            units_ok += ki.kind == LEV_KEY_TABLE && (ki.flags & LEV_KEY_AXIS);
        if (strcmp(ki.name, "vehicle.width_mm") == 0)
            units_ok += (ki.flags & LEV_KEY_INPUT) && !(ki.flags & LEV_KEY_VALUE);
        values += (ki.flags & LEV_KEY_VALUE) != 0;
    }
    CHECK_INT(undocumented, 0);
    CHECK_INT(units_ok, 7);
    CHECK(values > 60);
}

int main(void)
{
    test_same_as_text();
    test_get_and_errors();
    test_key_list();
    return check_report_("test_vehicle_keys");
}
