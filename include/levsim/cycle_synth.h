/*
 * levsim cycle synthesis: build a representative driving cycle from the
 * micro-trips of real trips so that its statistics match a target (thesis
 * section 5.1), reproducibly from a seed.
 *
 * Method (docs/cycles.md, "Synthesis"): the micro-trips of every input trip
 * are pooled; candidates are drawn at random until they reach the target
 * duration (or distance), ordered by the requested shape, and scored by the
 * weighted distance of their statistics to the target plus the difference
 * of their speed-acceleration distribution to the pooled one; the best is
 * improved by swapping micro-trips (hill climbing).  All randomness comes
 * from the seed.
 */
#ifndef LEVSIM_CYCLE_SYNTH_H
#define LEVSIM_CYCLE_SYNTH_H

#include "levsim/cycle_stats.h"

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__)
#pragma GCC visibility push(default)
#endif

typedef enum lev_synth_shape {
    LEV_SHAPE_NONE = 0,   /* micro-trips in the order drawn               */
    LEV_SHAPE_THESIS = 1  /* lower speeds first, the most dynamic in the
                             middle, the highest speeds at the end         */
} lev_synth_shape;

/* The statistics compared, their order in the report arrays. */
enum {
    LEV_SYN_VMAX, LEV_SYN_VMEAN, LEV_SYN_AMAX, LEV_SYN_AMEAN, LEV_SYN_DMAX,
    LEV_SYN_DMEAN, LEV_SYN_DIST, LEV_SYN_DUR, LEV_SYN_IDLE, LEV_SYN_RPA,
    LEV_SYN_PKE, LEV_SYN_COUNT
};

typedef struct lev_synth_options {
    lev_stats_options stats;    /* stop speed and acceleration threshold   */
    double duration_s;          /* target duration; 0: the target's        */
    double distance_m;          /* or target distance (when > 0)           */
    int shape;                  /* lev_synth_shape                         */
    unsigned long long seed;    /* default 1                               */
    int candidates;             /* random candidates (default 400)         */
    int improve_steps;          /* swap attempts on the best (default 2000) */
    /* target statistics; NULL: the median of the input trips */
    const lev_cycle_stats *target;
    /* a target of its own for any statistic, by its index (LEV_SYN_VMAX
     * ...; SI: m/s, m/s2 (decelerations negative), m, s, idle as a
     * fraction); NAN (the default): the target's.  The thesis (section
     * 5.1) raised the speeds, distance and duration above the trips'
     * median and kept their accelerations. */
    double set_target[LEV_SYN_COUNT];
} lev_synth_options;

void lev_synth_options_default(lev_synth_options *o);


typedef struct lev_synth_report {
    size_t trips, microtrips_pool;  /* inputs                                */
    size_t microtrips_used;
    double target[LEV_SYN_COUNT];   /* SI: m/s, m/s2, m, s, fraction        */
    double result[LEV_SYN_COUNT];
    double safd_difference;         /* sum |H - H_target| over cells, 0..2  */
    double cost;                    /* the minimised score                  */
    size_t source_trip[256];        /* the trip and the sample range of     */
    size_t source_start[256];       /* the first 256 micro-trips used, in   */
    size_t source_end[256];         /* the order of the cycle               */
} lev_synth_report;

/* Names of the compared statistics ("max speed", ...) and their units
 * after lev_synth_display_scale (km/h, m/s2, km, s, %). */
const char *lev_synth_stat_name(int k);
const char *lev_synth_stat_unit(int k);
double lev_synth_display_scale(int k);

/* Builds the cycle into *out (allocated; free with lev_cycle_free) from
 * ntrips cycles of one time step.  Errors: no trips, trips of different
 * steps, no micro-trip (no trip has a stop), a target duration or distance
 * the pool cannot reach even using every micro-trip (the message says what
 * the pool holds). */
int lev_cycle_synthesize(const lev_cycle *trips, size_t ntrips,
                         const lev_synth_options *o, lev_cycle *out,
                         lev_synth_report *rep, lev_error *err);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#ifdef __cplusplus
}
#endif

#endif
