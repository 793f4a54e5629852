/* Fuzz target: command-line overrides (lev_vehicle_set, "--set KEY=VALUE").
 *
 * Input: up to 4 assignments, one per line, applied in turn to the default
 * vehicle as `levsim run --set A --set B ...` does.
 *
 * Guarantees checked: a refused assignment leaves the vehicle exactly as it
 * was (byte for byte) and says why; after every
 * accepted one the vehicle passes lev_vehicle_check, and at the end it runs
 * the first 200 s of ECE-15 with every step and the summary finite. */
#include "fuzz_common.h"

#define MAX_SETS 4

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 4096)
        return 0;
    char *text = fuzz_text(data, size);
    /* map files: only names in the current folder (see fuzz_vehicle_file.c) */
    if (strstr(text, "_file") &&
        (strchr(text, '/') || strstr(text, "\\u") || strstr(text, "\\U"))) {
        free(text);
        return 0;
    }

    static lev_vehicle veh;
    static lev_cycle ece;
    static lev_vehicle before;
    static int init;
    if (!init) {
        if (lev_cycle_builtin("ECE15", 1.0, &ece, NULL))
            abort();
        init = 1;
    }
    lev_vehicle_default(&veh);

    char *line = text;
    int accepted = 0;
    for (int k = 0; k < MAX_SETS && line; k++) {
        char *nl = strchr(line, '\n');
        if (nl)
            *nl = '\0';
        memcpy(&before, &veh, sizeof veh);
        lev_error err;
        lev_error_clear(&err);
        int st = lev_vehicle_set(&veh, line, &err);
        if (st) {
            fuzz_check_error(st, &err);
            FUZZ_ASSERT(err.line == 0, "--set error with a line number");
            FUZZ_ASSERT(memcmp(&before, &veh, sizeof veh) == 0,
                        "a refused --set changed the vehicle");
        } else {
            st = lev_vehicle_check(&veh, "--set", &err);
            FUZZ_ASSERT(st == LEV_OK, err.message);
            accepted++;
        }
        line = nl ? nl + 1 : NULL;
    }
    if (accepted)
        fuzz_run_model(&veh, &ece, 200, "vehicle after --set on ECE-15");
    free(text);
    return 0;
}
