/* The ABI check (levsim.h, LEV_ABI_CALLER): a program compiled against
 * other headers (another ABI version, or a struct of another size) is
 * refused with LEV_E_ABI and a message naming what differs, and nothing is
 * written into its objects; a model that lev_model_init refused, or never
 * prepared, is refused by lev_state_init and lev_run. */
#include "check.h"
#include "levsim/levsim.h"

#include <stddef.h>
#include <stdlib.h>
#include <string.h>

/* every byte of p from `from` on is `pattern` */
static int untouched(const void *p, size_t from, size_t size, unsigned char pattern)
{
    const unsigned char *b = p;
    for (size_t i = from; i < size; i++)
        if (b[i] != pattern)
            return 0;
    return 1;
}

int main(void)
{
    lev_error err;
    lev_abi me = LEV_ABI_CALLER;
    lev_abi lib = lev_abi_library();
    CHECK(me.version == lib.version && me.vehicle == lib.vehicle && me.model == lib.model &&
          me.state == lib.state && me.step == lib.step && me.summary == lib.summary &&
          me.cycle == lib.cycle && me.error == lib.error && me.run_options == lib.run_options &&
          me.key_info == lib.key_info);
    CHECK_INT(lev_abi_check(me, &err), LEV_OK);
    CHECK(strcmp(lev_status_name(LEV_E_ABI), "ABI mismatch") == 0);

    lev_abi other = me;
    other.version = LEV_ABI_VERSION + 1;
    CHECK_INT(lev_abi_check(other, &err), LEV_E_ABI);
    CHECK_CONTAINS(err.message, "ABI 2");
    CHECK_CONTAINS(err.message, "rebuild the program");

    lev_abi bigger = me;
    bigger.model += 8;
    CHECK_INT(lev_abi_check(bigger, &err), LEV_E_ABI);
    CHECK_CONTAINS(err.message, "lev_model");
    /* an error struct of another size is left alone */
    lev_abi small = me;
    small.error -= 100;
    lev_error_clear(&err);
    CHECK_INT(lev_abi_check(small, &err), LEV_E_ABI);
    CHECK(err.message[0] == '\0');
    lev_abi step = me;
    step.step -= 8;
    CHECK_INT(lev_abi_check(step, &err), LEV_E_ABI);
    CHECK_CONTAINS(err.message, "lev_step");

    /* refused: nothing written but the model's stamp */
    lev_vehicle *v = malloc(sizeof *v);
    lev_model *m = malloc(sizeof *m);
    CHECK_INT(lev_vehicle_preset("quadricycle", v, &err), LEV_OK);
    memset(m, 0xAB, sizeof *m);
    CHECK_INT(lev_model_init_abi(m, v, &err, bigger), LEV_E_ABI);
    CHECK_INT(m->abi_stamp, 0);
    CHECK(untouched(m, sizeof m->abi_stamp, sizeof *m, 0xAB));
    lev_state s;
    memset(&s, 0xCD, sizeof s);
    CHECK_INT(lev_state_init_abi(m, &s, 0.8, other), LEV_E_ABI);
    CHECK(untouched(&s, 0, sizeof s, 0xCD));
    /* ... and a model refused, or never prepared, runs nothing */
    CHECK_INT(lev_state_init(m, &s, 0.8), LEV_E_INVALID);
    CHECK(isnan(s.soc));
    lev_cycle c;
    CHECK_INT(lev_cycle_builtin("ECE15", 1.0, &c, &err), LEV_OK);
    lev_summary sum;
    CHECK_INT(lev_run(m, &c, NULL, NULL, &sum, &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "lev_model_init");
    memset(m, 0, sizeof *m);
    CHECK_INT(lev_run(m, &c, NULL, NULL, &sum, &err), LEV_E_INVALID);

    lev_vehicle *w = malloc(sizeof *w);
    memset(w, 0xEE, sizeof *w);
    CHECK_INT(lev_vehicle_preset_abi("twizy", w, &err, other), LEV_E_ABI);
    CHECK(untouched(w, 0, sizeof *w, 0xEE));
    CHECK_INT(lev_vehicle_default_abi(w, bigger), LEV_E_ABI);
    CHECK(untouched(w, 0, sizeof *w, 0xEE));
    CHECK_INT(lev_vehicle_default_abi(NULL, me), LEV_E_INVALID);

    /* the same calls with this program's ABI work */
    CHECK_INT(lev_model_init(m, v, &err), LEV_OK);
    CHECK_INT(lev_state_init(m, &s, 0.8), LEV_OK);
    CHECK_INT(lev_run(m, &c, NULL, NULL, &sum, &err), LEV_OK);
    CHECK(sum.soc_final < 1.0 && sum.soc_final > 0.9);
    CHECK_INT(lev_model_init(NULL, v, &err), LEV_E_INVALID);
    CHECK_INT(lev_model_init(m, NULL, &err), LEV_E_INVALID);
    CHECK_INT(lev_run(NULL, &c, NULL, NULL, &sum, &err), LEV_E_INVALID);
    CHECK_INT(lev_state_init(m, NULL, 0.5), LEV_E_INVALID);

    /* the step's fields: every member once, in order, covering the struct */
    {
        int n = lev_step_field_count();
        size_t covered = 0, prev_end = 0;
        int in_order = 1, flags_last = 0;
        for (int i = 0; i < n; i++) {
            const char *name;
            size_t off;
            int is_u;
            CHECK_INT(lev_step_field(i, &name, &off, &is_u), LEV_OK);
            size_t size = is_u ? sizeof(unsigned) : sizeof(double);
            in_order &= off >= prev_end;
            prev_end = off + size;
            covered += size;
            if (i == n - 1)
                flags_last = is_u && strcmp(name, "flags") == 0 &&
                             off == offsetof(lev_step, flags);
            if (strcmp(name, "soc") == 0)
                CHECK_INT(off, offsetof(lev_step, soc));
        }
        CHECK(in_order);
        CHECK(flags_last);
        /* all but the tail padding */
        CHECK(covered <= sizeof(lev_step) && sizeof(lev_step) - covered < sizeof(double));
        CHECK_INT(lev_step_field(n, NULL, NULL, NULL), LEV_E_INVALID);
    }
    /* the summary's named values: the JSON's keys, with the units applied */
    {
        int n = lev_summary_key_count();
        CHECK(n > 70);
        CHECK(lev_summary_key(n) == NULL && lev_summary_key(-1) == NULL);
        double *vals = malloc((size_t)n * sizeof *vals);
        lev_run_options o;
        lev_run_options_default(&o);
        CHECK_INT(lev_summary_values(&sum, v, &c, &o, vals, n), LEV_OK);
        CHECK_INT(lev_summary_values(&sum, v, &c, &o, vals, n - 1), LEV_E_RANGE);
        CHECK_INT(lev_summary_values(NULL, v, &c, &o, vals, n), LEV_E_INVALID);
        int found = 0;
        for (int i = 0; i < n; i++) {
            if (strcmp(lev_summary_key(i), "distance_km") == 0)
                found += vals[i] == sum.distance_m / 1000.0;
            if (strcmp(lev_summary_key(i), "final_soc") == 0)
                found += vals[i] == sum.soc_final;
            if (strcmp(lev_summary_key(i), "depleted_time_s") == 0)
                found += isnan(vals[i]) && i == n - 1;
        }
        CHECK_INT(found, 3);
        free(vals);
    }

    lev_cycle_free(&c);
    free(v);
    free(w);
    free(m);
    return check_report_("test_abi");
}
