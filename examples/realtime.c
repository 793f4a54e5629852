/* Steps the model in real time, one sample at a time, as a program beside a
 * vehicle would: lev_step_advance allocates nothing and keeps its state in
 * a small caller-owned lev_state.  The speed comes from stdin (one target
 * speed in km/h per line, one line per second) or, without input, from a
 * built-in profile (accelerate to 45 km/h, cruise, brake to a stop).  At
 * the end the program runs the same profile as a whole cycle with lev_run
 * and checks that both give the same final SOC.
 * usage: realtime [PRESET] [< speeds.txt] */
#include <levsim/levsim.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#define MAX_SAMPLES 100000

static double profile_kmh(int i)
{
    if (i < 15)
        return 3.0 * i;            /* 0 .. 42 km/h */
    if (i < 45)
        return 45.0;
    if (i < 60)
        return 45.0 - 3.0 * (i - 45);
    return 0.0;
}

int main(int argc, char **argv)
{
    const char *preset = argc > 1 ? argv[1] : "quadricycle";
    lev_vehicle *v = malloc(sizeof *v);
    lev_model *m = malloc(sizeof *m);
    double *speed = malloc(MAX_SAMPLES * sizeof *speed);
    lev_error e;
    if (!v || !m || !speed || lev_vehicle_preset(preset, v, &e) ||
        lev_model_init(m, v, &e)) {
        fprintf(stderr, "realtime: %s\n", v && m && speed ? e.message : "out of memory");
        return 1;
    }
    int n = 0;
    if (!isatty(STDIN_FILENO)) {
        double kmh;
        while (n < MAX_SAMPLES && scanf("%lf", &kmh) == 1)
            speed[n++] = kmh / 3.6;
    }
    if (n == 0)
        for (; n < 65; n++)
            speed[n] = profile_kmh(n) / 3.6;

    lev_state s;
    if (lev_state_init(m, &s, 0.9) != LEV_OK) {
        fputs("realtime: lev_state_init refused\n", stderr);
        return 1;
    }
    lev_step out;
    double peak_W = 0.0;
    for (int i = 0; i < n; i++) {
        int st = lev_step_advance(m, &s, speed[i], 0.0, 1.0, &out);
        if (st && st != LEV_E_DEPLETED) {
            fprintf(stderr, "realtime: step %d: %s\n", i, lev_status_name(st));
            return 1;
        }
        if (out.p_battery_W > peak_W)
            peak_W = out.p_battery_W;
    }
    printf("%d steps: SOC 0.9 -> %.6f, peak battery power %.0f W\n", n, s.soc,
           peak_W);

    /* the same profile as a cycle */
    lev_cycle c = {.dt_s = 1.0, .n = (size_t)n, .speed_mps = speed};
    snprintf(c.name, sizeof c.name, "stdin");
    lev_run_options o;
    lev_run_options_default(&o);
    o.soc0 = 0.9;
    lev_summary sum;
    if (lev_run(m, &c, &o, NULL, &sum, &e) != LEV_OK) {
        fprintf(stderr, "realtime: %s\n", e.message);
        return 1;
    }
    int same = sum.soc_final == s.soc;
    printf("lev_run on the same profile: SOC %.6f (%s)\n", sum.soc_final,
           same ? "the same" : "DIFFERENT");
    free(v);
    free(m);
    free(speed);
    return same ? 0 : 1;
}
