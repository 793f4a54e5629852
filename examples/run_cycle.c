/* Runs a built-in drive cycle on a preset vehicle and prints what a user
 * looks at first.  usage: run_cycle [PRESET [CYCLE]]
 * (defaults: quadricycle, ECE15; the presets and cycles are those of
 * `levsim run --vehicle` and `levsim cycles`). */
#include <levsim/levsim.h>

#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv)
{
    const char *preset = argc > 1 ? argv[1] : "quadricycle";
    const char *cycle = argc > 2 ? argv[2] : "ECE15";
    /* the vehicle and the model are large plain values: not on the stack */
    lev_vehicle *v = malloc(sizeof *v);
    lev_model *m = malloc(sizeof *m);
    lev_cycle c;
    lev_summary s;
    lev_error e;
    int st = !v || !m ? LEV_E_NOMEM : lev_vehicle_preset(preset, v, &e);
    if (!st)
        st = lev_model_init(m, v, &e);
    if (!st)
        st = lev_cycle_builtin(cycle, 1.0, &c, &e);
    if (!st) {
        st = lev_run(m, &c, NULL, NULL, &s, &e); /* default options: SOC 1 */
        lev_cycle_free(&c);
    }
    if (st) {
        fprintf(stderr, "run_cycle: %s\n", st == LEV_E_NOMEM ? "out of memory" : e.message);
        free(v);
        free(m);
        return 1;
    }
    printf("%s on %s: %.3f km, %.1f Wh/km at the battery, SOC %.4f -> %.4f\n",
           preset, cycle, s.distance_m / 1000.0, s.battery_Wh_per_km, s.soc0,
           s.soc_final);
    free(v);
    free(m);
    return 0;
}
