/* Fuzz target: the vehicle file reader (lev_vehicle_parse), with the map
 * CSV files it opens (gearbox.map_file, motor.eff_file) resolved in
 * fuzz/maps/.
 *
 * Guarantees checked on an accepted vehicle (docs/vehicle-file.md): it
 * passes lev_vehicle_check and lev_model_init; written back with
 * lev_vehicle_format and read again over another base it gives the same
 * text (the file "gives the vehicle back bit for bit"); it runs the first
 * 200 s of ECE-15 with every step and the summary finite.  On a refusal: a
 * known status and a message.
 *
 * So that the target only ever opens the fixture maps, an input that names
 * a map file and holds a '/' or a \u escape (which could spell one) is
 * skipped: it could reach /dev or /proc. */
#include "fuzz_common.h"

#ifndef LEVSIM_FUZZ_MAPS_DIR
#define LEVSIM_FUZZ_MAPS_DIR "fuzz/maps"
#endif

static int may_escape(const char *text)
{
    return strstr(text, "_file") &&
           (strchr(text, '/') || strstr(text, "\\u") || strstr(text, "\\U"));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > FUZZ_MAX_INPUT)
        return 0;
    char *text = fuzz_text(data, size);
    if (may_escape(text)) {
        free(text);
        return 0;
    }

    static lev_vehicle base, initial, veh, back;
    static lev_cycle ece;
    static char buf1[1 << 17], buf2[1 << 17];
    static int init;
    if (!init) {
        lev_vehicle_default(&base);
        lev_vehicle_preset("quadricycle-initial", &initial, NULL);
        if (lev_cycle_builtin("ECE15", 1.0, &ece, NULL))
            abort();
        init = 1;
    }

    lev_vehicle_derived der;
    lev_error err;
    lev_error_clear(&err);
    int st = lev_vehicle_parse(text, "fuzz.toml", LEVSIM_FUZZ_MAPS_DIR, &base,
                               &veh, &der, &err);
    if (st) {
        fuzz_check_error(st, &err);
        free(text);
        return 0;
    }
    FUZZ_ASSERT(memchr(der.notes, '\0', sizeof der.notes) != NULL,
                "notes not terminated");
    FUZZ_ASSERT(memchr(veh.name, '\0', sizeof veh.name) != NULL,
                "name not terminated");
    st = lev_vehicle_check(&veh, "fuzz.toml", &err);
    FUZZ_ASSERT(st == LEV_OK, err.message);

    /* round trip through the writer, over a different base */
    size_t n1 = lev_vehicle_format(&veh, buf1, sizeof buf1);
    FUZZ_ASSERT(n1 < sizeof buf1, "vehicle file longer than the buffer");
    st = lev_vehicle_parse(buf1, "written.toml", NULL, &initial, &back, NULL,
                           &err);
    FUZZ_ASSERT(st == LEV_OK, err.message);
    size_t n2 = lev_vehicle_format(&back, buf2, sizeof buf2);
    FUZZ_ASSERT(n1 == n2 && memcmp(buf1, buf2, n1) == 0,
                "written vehicle does not read back the same");

    fuzz_run_model(&veh, &ece, 200, "fuzzed vehicle on ECE-15");
    free(text);
    return 0;
}
