/* Synthesis of a representative cycle from the micro-trips of real trips
 * (thesis section 5.1).  See include/levsim/cycle_synth.h for the method. */
#include "levsim/cycle_synth.h"
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* SAFD used for the score: 5 km/h x 0.25 m/s2 cells */
#define SAFD_NV 30
#define SAFD_NA 24
#define SAFD_DV (5.0 / 3.6)
#define SAFD_DA 0.25

typedef struct {
    size_t trip, b, e;     /* samples b..e of trip, both idle            */
    double duration_s, distance_m, v_max_mps, rpa;
} piece;

typedef struct {
    const lev_cycle *trips;
    const lev_synth_options *o;
    piece *pool;
    size_t npool;
    double target[LEV_SYN_COUNT];
    double target_safd[SAFD_NV * SAFD_NA];
    double want_s, want_m;  /* target duration or distance (one is 0)    */
    double dt;
    lev_cycle work;         /* buffer for a candidate                    */
    size_t *order;          /* scratch for shaping                       */
} synth;

static const char *const NAMES[LEV_SYN_COUNT] = {
    "max speed", "mean speed", "max acceleration", "mean acceleration",
    "max deceleration", "mean deceleration", "distance", "duration",
    "idle time", "RPA", "PKE"};
static const char *const UNITS[LEV_SYN_COUNT] = {
    "km/h", "km/h", "m/s2", "m/s2", "m/s2", "m/s2", "km", "s", "%", "m/s2", "m/s2"};
static const double SCALE[LEV_SYN_COUNT] = {3.6, 3.6, 1, 1, 1, 1, 0.001, 1, 100, 1, 1};
/* weights of the score: the thesis kept the accelerations of the trips
 * above all (section 5.1), and the mean speed sets the energy per km;
 * duration and distance are set by construction */
static const double WEIGHT[LEV_SYN_COUNT] = {1, 3, 2, 2, 2, 2, 0, 0, 1, 1, 1};
/* scale floors so that a target near 0 does not blow the relative error */
static const double FLOOR[LEV_SYN_COUNT] = {1, 1, 0.1, 0.05, 0.1, 0.05, 100, 10, 0.02, 0.02, 0.02};

const char *lev_synth_stat_name(int k) { return k >= 0 && k < LEV_SYN_COUNT ? NAMES[k] : ""; }
const char *lev_synth_stat_unit(int k) { return k >= 0 && k < LEV_SYN_COUNT ? UNITS[k] : ""; }
double lev_synth_display_scale(int k) { return k >= 0 && k < LEV_SYN_COUNT ? SCALE[k] : 1.0; }

void lev_synth_options_default(lev_synth_options *o)
{
    memset(o, 0, sizeof *o);
    lev_stats_options_default(&o->stats);
    o->shape = LEV_SHAPE_THESIS;
    o->seed = 1;
    o->candidates = 400;
    o->improve_steps = 2000;
    for (int q = 0; q < LEV_SYN_COUNT; q++)
        o->set_target[q] = NAN;
}

/* splitmix64: a small, well-mixed generator; the whole run depends only
 * on the seed */
static unsigned long long next_u64(unsigned long long *s)
{
    unsigned long long z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static size_t pick(unsigned long long *s, size_t n)
{
    return (size_t)(next_u64(s) % (unsigned long long)n);
}

static void stats_vector(const lev_cycle_stats *s, double *x)
{
    x[LEV_SYN_VMAX] = s->v_max_mps;
    x[LEV_SYN_VMEAN] = s->v_mean_mps;
    x[LEV_SYN_AMAX] = s->a_max_mps2;
    x[LEV_SYN_AMEAN] = s->a_mean_mps2;
    x[LEV_SYN_DMAX] = s->d_max_mps2;
    x[LEV_SYN_DMEAN] = s->d_mean_mps2;
    x[LEV_SYN_DIST] = s->distance_m;
    x[LEV_SYN_DUR] = s->duration_s;
    x[LEV_SYN_IDLE] = s->idle_share;
    x[LEV_SYN_RPA] = s->rpa_mps2;
    x[LEV_SYN_PKE] = s->pke_mps2;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Writes the pieces sel[0..k) in order into sy->work; speeds below the
 * stop speed become 0 so the cycle starts, stops and ends at rest. */
static void assemble(synth *sy, const size_t *sel, size_t k)
{
    size_t n = 0;
    double vs = sy->o->stats.stop_speed_mps;
    for (size_t j = 0; j < k; j++) {
        const piece *p = &sy->pool[sel[j]];
        const double *v = sy->trips[p->trip].speed_mps;
        for (size_t i = j ? p->b + 1 : p->b; i <= p->e; i++)
            sy->work.speed_mps[n++] = v[i] < vs ? 0.0 : v[i];
    }
    sy->work.n = n;
}

static void shape(synth *sy, size_t *sel, size_t k)
{
    if (sy->o->shape != LEV_SHAPE_THESIS || k < 3)
        return;
    /* sort by top speed; the fastest third goes to the end; of the rest,
     * the more dynamic half (RPA) to the middle, the calmer to the start */
    size_t *o = sy->order;
    memcpy(o, sel, k * sizeof *o);
    for (size_t a = 1; a < k; a++) /* insertion sort: k is small */
        for (size_t b = a; b > 0 && sy->pool[o[b]].v_max_mps < sy->pool[o[b - 1]].v_max_mps; b--) {
            size_t t = o[b];
            o[b] = o[b - 1];
            o[b - 1] = t;
        }
    size_t fast = k / 3, rest = k - fast;
    /* among the first `rest`, mark the half with the highest RPA */
    double *r = malloc(rest * sizeof *r);
    double cut = INFINITY;
    if (r) {
        for (size_t a = 0; a < rest; a++)
            r[a] = sy->pool[o[a]].rpa;
        qsort(r, rest, sizeof *r, cmp_double);
        cut = r[rest / 2];
        free(r);
    }
    size_t n = 0;
    for (size_t a = 0; a < rest; a++) /* calm, by speed */
        if (sy->pool[o[a]].rpa < cut)
            sel[n++] = o[a];
    for (size_t a = 0; a < rest; a++) /* dynamic */
        if (!(sy->pool[o[a]].rpa < cut))
            sel[n++] = o[a];
    for (size_t a = rest; a < k; a++) /* fast, by speed */
        sel[n++] = o[a];
}

/* Score of the pieces sel[0..k) (shaped in place). */
static double score(synth *sy, size_t *sel, size_t k, double *res,
                    double *safd_diff)
{
    shape(sy, sel, k);
    assemble(sy, sel, k);
    lev_cycle_stats st;
    if (lev_cycle_stats_compute(&sy->work, &sy->o->stats, &st, NULL))
        return INFINITY;
    stats_vector(&st, res);
    double cost = 0.0;
    for (int q = 0; q < LEV_SYN_COUNT; q++) {
        double s = fmax(fabs(sy->target[q]), FLOOR[q]);
        double d = (res[q] - sy->target[q]) / s;
        cost += WEIGHT[q] * d * d;
    }
    double h[SAFD_NV * SAFD_NA], diff = 0.0;
    if (lev_cycle_safd(&sy->work, SAFD_NV, SAFD_DV, SAFD_NA, SAFD_DA, h, NULL))
        return INFINITY;
    for (int i = 0; i < SAFD_NV * SAFD_NA; i++)
        diff += fabs(h[i] - sy->target_safd[i]);
    *safd_diff = diff;
    cost += diff * diff;
    /* the length target: duration or distance */
    double len = sy->want_m > 0.0 ? (st.distance_m - sy->want_m) / sy->want_m
                                  : (st.duration_s - sy->want_s) / sy->want_s;
    cost += 4.0 * len * len;
    return cost;
}

/* Draws pieces without repetition until the length target is reached. */
static size_t draw(synth *sy, unsigned long long *rng, size_t *sel,
                   unsigned char *used)
{
    memset(used, 0, sy->npool);
    double dur = 0.0, dist = 0.0;
    size_t k = 0;
    while (k < sy->npool) {
        size_t j = pick(rng, sy->npool);
        while (used[j]) /* next unused: keeps the draw O(n) at worst */
            j = (j + 1) % sy->npool;
        double nd = dur + sy->pool[j].duration_s, nm = dist + sy->pool[j].distance_m;
        double before = sy->want_m > 0.0 ? sy->want_m - dist : sy->want_s - dur;
        double after = sy->want_m > 0.0 ? nm - sy->want_m : nd - sy->want_s;
        if (k > 0 && after > 0.0 && after > before)
            break; /* stopping short is closer to the target */
        used[j] = 1;
        sel[k++] = j;
        dur = nd;
        dist = nm;
        if (after >= 0.0)
            break;
    }
    return k;
}

int lev_cycle_synthesize(const lev_cycle *trips, size_t ntrips,
                         const lev_synth_options *o, lev_cycle *out,
                         lev_synth_report *rep, lev_error *err)
{
    lev_synth_options def;
    if (!o) {
        lev_synth_options_default(&def);
        o = &def;
    }
    memset(rep, 0, sizeof *rep);
    if (!trips || ntrips == 0)
        return lev_fail(err, LEV_E_INVALID, "", 0, "trips",
                        "no trips to build a cycle from");
    if (o->candidates < 1 || o->improve_steps < 0)
        return lev_fail(err, LEV_E_INVALID, "", 0, "candidates",
                        "need at least 1 candidate and >= 0 improvement steps");
    if (!(o->duration_s >= 0.0 && o->distance_m >= 0.0 && isfinite(o->duration_s) &&
          isfinite(o->distance_m)))
        return lev_fail(err, LEV_E_INVALID, "", 0, "target",
                        "duration and distance must be finite and >= 0");
    double dt = trips[0].dt_s;
    for (size_t t = 0; t < ntrips; t++)
        if (fabs(trips[t].dt_s - dt) > 1e-9 * dt)
            return lev_fail(err, LEV_E_INVALID, trips[t].name, 0, "dt_s",
                            "trip step %g s differs from the first trip's %g s",
                            trips[t].dt_s, dt);

    synth sy;
    memset(&sy, 0, sizeof sy);
    sy.trips = trips;
    sy.o = o;
    sy.dt = dt;
    int st = LEV_OK;
    size_t total = 0, cap = 0;
    lev_cycle_stats *ts = calloc(ntrips, sizeof *ts);
    double *col = malloc(ntrips * sizeof *col);
    if (!ts || !col) {
        st = lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
        goto done;
    }
    /* statistics of every trip, and the pool of micro-trips */
    for (size_t t = 0; t < ntrips; t++) {
        st = lev_cycle_stats_compute(&trips[t], &o->stats, &ts[t], err);
        if (st)
            goto done;
        total += trips[t].n;
        cap += ts[t].microtrips;
    }
    sy.pool = calloc(cap ? cap : 1, sizeof *sy.pool);
    if (!sy.pool) {
        st = lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
        goto done;
    }
    double pool_s = 0.0, pool_m = 0.0;
    for (size_t t = 0; t < ntrips; t++) {
        const lev_cycle *c = &trips[t];
        size_t cnt = ts[t].microtrips, got = 0;
        size_t *b = malloc((cnt ? cnt : 1) * sizeof *b), *e = malloc((cnt ? cnt : 1) * sizeof *e);
        if (!b || !e) {
            free(b);
            free(e);
            st = lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
            goto done;
        }
        lev_cycle_microtrips(c, &o->stats, b, e, cnt, &got, NULL);
        for (size_t k = 0; k < got && k < cnt; k++) {
            const double vs = o->stats.stop_speed_mps;
            if (!(c->speed_mps[b[k]] < vs && c->speed_mps[e[k]] < vs))
                continue; /* a trip's leading or trailing motion: no stop */
            piece *p = &sy.pool[sy.npool++];
            p->trip = t;
            p->b = b[k];
            p->e = e[k];
            p->duration_s = (double)(e[k] - b[k]) * dt;
            double rpa = 0.0;
            for (size_t i = b[k] + 1; i <= e[k]; i++) {
                p->distance_m += c->speed_mps[i] * dt;
                p->v_max_mps = fmax(p->v_max_mps, c->speed_mps[i]);
                double a = (c->speed_mps[i] - c->speed_mps[i - 1]) / dt;
                if (a > o->stats.accel_threshold_mps2)
                    rpa += c->speed_mps[i] * a * dt;
            }
            p->rpa = p->distance_m >= LEV_MIN_DISTANCE_M ? rpa / p->distance_m : 0.0;
            pool_s += p->duration_s;
            pool_m += p->distance_m;
        }
        free(b);
        free(e);
    }
    rep->trips = ntrips;
    rep->microtrips_pool = sy.npool;
    if (sy.npool == 0) {
        st = lev_fail(err, LEV_E_INVALID, "", 0, "trips",
                      "no micro-trip: none of the %zu trips stops and starts "
                      "again (idle below %g km/h)", ntrips,
                      o->stats.stop_speed_mps * 3.6);
        goto done;
    }

    /* the target: given, or the median of the trips */
    if (o->target) {
        stats_vector(o->target, sy.target);
    } else {
        double x[LEV_SYN_COUNT];
        for (int q = 0; q < LEV_SYN_COUNT; q++) {
            for (size_t t = 0; t < ntrips; t++) {
                stats_vector(&ts[t], x);
                col[t] = x[q];
            }
            qsort(col, ntrips, sizeof *col, cmp_double);
            sy.target[q] = ntrips % 2 ? col[ntrips / 2]
                                      : 0.5 * (col[ntrips / 2 - 1] + col[ntrips / 2]);
        }
    }
    /* the statistics given a target of their own */
    for (int q = 0; q < LEV_SYN_COUNT; q++) {
        double x = o->set_target[q];
        if (isnan(x))
            continue;
        int decel = q == LEV_SYN_DMAX || q == LEV_SYN_DMEAN;
        if (!isfinite(x) || (decel ? !(x < 0.0) : !(x > 0.0)) ||
            (q == LEV_SYN_IDLE && !(x < 1.0)) || ((q == LEV_SYN_DIST || q == LEV_SYN_DUR) &&
                                                  (o->distance_m > 0.0 || o->duration_s > 0.0))) {
            st = lev_fail(err, LEV_E_INVALID, "", 0, "target",
                          "target %s %g %s is not one a cycle can have (%s)", NAMES[q],
                          x * SCALE[q], UNITS[q],
                          q == LEV_SYN_DIST || q == LEV_SYN_DUR
                              ? "> 0, and not with a distance or duration asked besides"
                          : decel ? "a deceleration is < 0"
                          : q == LEV_SYN_IDLE ? "from above 0 to below 100 %" : "> 0");
            goto done;
        }
        sy.target[q] = x;
    }
    double set_m = isnan(o->set_target[LEV_SYN_DIST]) ? 0.0 : o->set_target[LEV_SYN_DIST];
    double set_s = isnan(o->set_target[LEV_SYN_DUR]) ? 0.0 : o->set_target[LEV_SYN_DUR];
    sy.want_m = o->distance_m > 0.0 ? o->distance_m : set_m;
    sy.want_s = sy.want_m > 0.0 ? 0.0
                : o->duration_s > 0.0 ? o->duration_s
                : set_s > 0.0 ? set_s : sy.target[LEV_SYN_DUR];
    /* a length asked for is the target the report shows (it was the
     * trips' median whatever was asked) */
    if (sy.want_m > 0.0)
        sy.target[LEV_SYN_DIST] = sy.want_m;
    else if (o->duration_s > 0.0)
        sy.target[LEV_SYN_DUR] = o->duration_s;
    if (sy.want_m > pool_m || sy.want_s > pool_s) {
        st = lev_fail(err, LEV_E_RANGE, "", 0, "target",
                      "the %zu micro-trips hold %.0f s and %.2f km in all: "
                      "less than the target %s", sy.npool, pool_s,
                      pool_m / 1000.0, sy.want_m > 0.0 ? "distance" : "duration");
        goto done;
    }
    if (!(sy.want_m > 0.0 || sy.want_s > 0.0)) {
        st = lev_fail(err, LEV_E_INVALID, "", 0, "target",
                      "the target duration is 0");
        goto done;
    }
    /* the pooled speed-acceleration distribution of all trips */
    {
        double h[SAFD_NV * SAFD_NA];
        for (size_t t = 0; t < ntrips; t++) {
            if (lev_cycle_safd(&trips[t], SAFD_NV, SAFD_DV, SAFD_NA, SAFD_DA, h, NULL))
                continue;
            double w = (double)trips[t].n / (double)total;
            for (int i = 0; i < SAFD_NV * SAFD_NA; i++)
                sy.target_safd[i] += w * h[i];
        }
    }

    sy.work.dt_s = dt;
    sy.work.speed_mps = malloc((total + 1) * sizeof(double));
    sy.order = malloc(sy.npool * sizeof *sy.order);
    size_t *sel = malloc(sy.npool * sizeof *sel), *best = malloc(sy.npool * sizeof *best);
    unsigned char *used = malloc(sy.npool);
    if (!sy.work.speed_mps || !sy.order || !sel || !best || !used) {
        free(sel);
        free(best);
        free(used);
        st = lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
        goto done;
    }
    unsigned long long rng = o->seed;
    double best_cost = INFINITY, res[LEV_SYN_COUNT], diff = 0.0;
    size_t nbest = 0;
    for (int cand = 0; cand < o->candidates; cand++) {
        size_t k = draw(&sy, &rng, sel, used);
        double c = score(&sy, sel, k, res, &diff);
        if (c < best_cost) {
            best_cost = c;
            nbest = k;
            memcpy(best, sel, k * sizeof *sel);
        }
    }
    /* improve: swap one piece for an unused one, or drop or add one */
    memset(used, 0, sy.npool);
    for (size_t j = 0; j < nbest; j++)
        used[best[j]] = 1;
    for (int it = 0; it < o->improve_steps; it++) {
        size_t k = nbest;
        memcpy(sel, best, k * sizeof *sel);
        size_t pos = pick(&rng, k), other = pick(&rng, sy.npool);
        int move = (int)pick(&rng, 4);
        if (used[other] && move != 2)
            continue;
        if (move <= 1) {
            sel[pos] = other;          /* swap */
        } else if (move == 2) {
            if (k < 2)
                continue;
            sel[pos] = sel[k - 1];     /* drop */
            k--;
        } else {
            sel[k++] = other;          /* add */
        }
        double c = score(&sy, sel, k, res, &diff);
        if (c < best_cost) {
            for (size_t j = 0; j < nbest; j++)
                used[best[j]] = 0;
            best_cost = c;
            nbest = k;
            memcpy(best, sel, k * sizeof *sel);
            for (size_t j = 0; j < nbest; j++)
                used[best[j]] = 1;
        }
    }
    /* the result */
    best_cost = score(&sy, best, nbest, res, &diff);
    st = lev_cycle_alloc(out, sy.work.n, dt, err);
    if (!st) {
        memcpy(out->speed_mps, sy.work.speed_mps, sy.work.n * sizeof(double));
        snprintf(out->name, sizeof out->name, "synthesised");
        memcpy(rep->target, sy.target, sizeof rep->target);
        memcpy(rep->result, res, sizeof rep->result);
        rep->safd_difference = diff;
        rep->cost = best_cost;
        rep->microtrips_used = nbest;
        for (size_t j = 0; j < nbest && j < 256; j++) {
            rep->source_trip[j] = sy.pool[best[j]].trip;
            rep->source_start[j] = sy.pool[best[j]].b;
            rep->source_end[j] = sy.pool[best[j]].e;
        }
    }
    free(sel);
    free(best);
    free(used);
done:
    free(ts);
    free(col);
    free(sy.pool);
    free(sy.order);
    free(sy.work.speed_mps);
    return st;
}
