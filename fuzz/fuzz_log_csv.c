/* Fuzz target: the road-test log reader (lev_log_parse, include/levsim/
 * log.h) and the steps `levsim log` takes after it: lev_log_clean,
 * lev_log_gps_compare, lev_log_resample, lev_log_grade, lev_log_to_cycle.
 *
 * Input: the CSV log.  Leading lines "#map QTY=COLUMN[:UNIT]" (comments to
 * the reader) are column-mapping assignments (lev_log_mapping_set).
 *
 * Guarantees checked: a refusal gives a known status and a message; an
 * accepted log has at least 2 rows, one segment, finite values and file
 * lines that increase; cleaning keeps at most the rows read, leaves time
 * strictly increasing within each segment and every value finite; the
 * GPS comparison, when it runs, gives finite figures; the first segment
 * resampled to 1 s and turned into a cycle satisfies the cycle reader's
 * guarantees and runs through the default vehicle with every step finite. */
#include "fuzz_common.h"
#include "levsim/log.h"

#define GRADE_MAX_RAD 0.8 /* what lev_step_advance takes */

static void check_log(const lev_log *g, int cleaned)
{
    FUZZ_ASSERT(g->n >= 2, "log of fewer than 2 rows");
    FUZZ_ASSERT(g->q[LEV_LOG_TIME] != NULL, "log without time");
    FUZZ_ASSERT(g->nseg >= 1 && g->seg_start, "no segment");
    FUZZ_ASSERT(g->seg_start[0] == 0 && g->seg_start[g->nseg] == g->n,
                "segments do not cover the rows");
    for (size_t s = 0; s < g->nseg; s++)
        FUZZ_ASSERT(g->seg_start[s] < g->seg_start[s + 1], "empty segment");
    for (int q = 0; q < LEV_LOG_QTY_COUNT; q++) {
        if (!g->q[q])
            continue;
        for (size_t i = 0; i < g->n; i++)
            FUZZ_ASSERT(isfinite(g->q[q][i]), "log value not finite");
    }
    for (size_t i = 1; i < g->n; i++)
        FUZZ_ASSERT(g->line[i] >= g->line[i - 1], "file lines go back");
    if (!cleaned)
        return;
    const double *t = g->q[LEV_LOG_TIME];
    for (size_t s = 0; s < g->nseg; s++)
        for (size_t i = g->seg_start[s] + 1; i < g->seg_start[s + 1]; i++)
            FUZZ_ASSERT(t[i] > t[i - 1], "cleaned time not increasing");
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 16384)
        return 0;
    char *text = fuzz_text(data, size);
    static lev_vehicle veh, veh_thermal;
    static int init;
    if (!init) {
        lev_vehicle_default(&veh);
        veh_thermal = veh;
        veh_thermal.thermal = 1;
        init = 1;
    }
    lev_error err;
    lev_error_clear(&err);

    lev_log_mapping map;
    lev_log_mapping_init(&map);
    for (char *p = text; strncmp(p, "#map ", 5) == 0;) {
        char *nl = strchr(p, '\n');
        char line[256];
        size_t n = nl ? (size_t)(nl - p) : strlen(p);
        n -= 5;
        if (n >= sizeof line)
            n = sizeof line - 1;
        memcpy(line, p + 5, n);
        line[n] = '\0';
        int st = lev_log_mapping_set(&map, line, "#map", 0, &err);
        if (st)
            fuzz_check_error(st, &err);
        if (!nl)
            break;
        p = nl + 1;
    }

    lev_log log, clean, one;
    memset(&clean, 0, sizeof clean);
    memset(&one, 0, sizeof one);
    lev_clean_report rep;
    memset(&rep, 0, sizeof rep);
    lev_cycle cyc;
    memset(&cyc, 0, sizeof cyc);
    double *gps = NULL, *grade = NULL;

    int st = lev_log_parse(text, "fuzz-log.csv", &map, &log, &err);
    if (st) {
        fuzz_check_error(st, &err);
        goto done;
    }
    check_log(&log, 0);
    FUZZ_ASSERT(log.nseg == 1, "a parsed log has one segment");

    lev_clean_options co;
    lev_clean_options_default(&co);
    if (log.n % 2)
        co.gap_mode = LEV_GAP_SPLIT; /* both modes, chosen by the input */
    st = lev_log_clean(&log, &co, &clean, &rep, &err);
    if (st) {
        fuzz_check_error(st, &err);
        goto done;
    }
    check_log(&clean, 1);
    FUZZ_ASSERT(rep.rows_kept <= rep.rows_read && rep.rows_read == log.n,
                "row counts");
    FUZZ_ASSERT(isfinite(rep.dt_median_s) && isfinite(rep.duration_s) &&
                    isfinite(rep.distance_sensor_m) &&
                    isfinite(rep.gap_total_s),
                "clean report not finite");

    if (clean.q[LEV_LOG_LAT] && clean.q[LEV_LOG_LON]) {
        lev_gps_report gr;
        gps = calloc(clean.n, sizeof *gps);
        if (!gps)
            abort();
        st = lev_log_gps_compare(&clean, gps, &gr, &err);
        if (st) {
            fuzz_check_error(st, &err);
        } else {
            FUZZ_ASSERT(isfinite(gr.distance_gps_m) &&
                            isfinite(gr.distance_sensor_m) &&
                            isfinite(gr.rms_interval_mps) &&
                            isfinite(gr.rms_sample_mps) &&
                            isfinite(gr.bias_mps),
                        "GPS report not finite");
            for (size_t i = 0; i < clean.n; i++)
                FUZZ_ASSERT(isfinite(gps[i]), "GPS speed not finite");
        }
    }

#ifdef LEVSIM_FUZZING
    /* a log spanning more than 2e4 s resamples into that many samples:
     * correct (up to the 1e7 cap) but slow, so the libFuzzer build skips
     * it (a campaign's slow unit, 9.6e6 s); the replay runs every input */
    if (clean.n > 0 && clean.q[LEV_LOG_TIME] &&
        !(clean.q[LEV_LOG_TIME][clean.n - 1] - clean.q[LEV_LOG_TIME][0] < 2e4))
        goto done;
#endif
    st = lev_log_resample(&clean, 0, 1.0, &one, &err);
    if (st) {
        fuzz_check_error(st, &err);
        goto done;
    }
    if (one.n > 20000) /* long but correct: only costs time */
        goto done;
    if (one.q[LEV_LOG_ALT]) {
        grade = calloc(one.n, sizeof *grade);
        if (!grade)
            abort();
        st = lev_log_grade(&one, 0, 30.0, grade, &err);
        if (st) {
            fuzz_check_error(st, &err);
            free(grade);
            grade = NULL;
        }
    }
    st = lev_log_to_cycle(&one, 1.0, grade, &cyc, &err);
    if (st) {
        fuzz_check_error(st, &err);
        goto done;
    }
    FUZZ_ASSERT(cyc.n >= 1 && cyc.dt_s == 1.0, "cycle shape");
    for (size_t i = 0; i < cyc.n; i++) {
        FUZZ_ASSERT(isfinite(cyc.speed_mps[i]) && cyc.speed_mps[i] >= 0.0,
                    "cycle speed");
        if (cyc.grade_rad)
            FUZZ_ASSERT(isfinite(cyc.grade_rad[i]) &&
                            fabs(cyc.grade_rad[i]) < GRADE_MAX_RAD,
                        "cycle grade beyond what the model takes");
    }
    fuzz_run_model(&veh, &cyc, 2000, "default vehicle on the fuzzed log");
    /* and with the thermal model, at the log's ambient when it has one */
    fuzz_run_model(&veh_thermal, &cyc, 2000,
                   "default vehicle, thermal model, on the fuzzed log");

done:
    lev_cycle_free(&cyc);
    free(gps);
    free(grade);
    lev_log_free(&one);
    lev_clean_report_free(&rep);
    lev_log_free(&clean);
    lev_log_free(&log); /* zeroed by lev_log_parse, also on a refusal */
    free(text);
    return 0;
}
