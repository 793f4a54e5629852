/* Filters: Savitzky-Golay weights against the published tables and against
 * GSL's least squares (gsl_multifit_linear), Hampel against GSL's
 * gsl_filter_impulse, moving averages and the profile report by hand. */
#include "check.h"
#include "levsim/log.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef LEVSIM_HAVE_GSL
#include <gsl/gsl_filter.h>
#include <gsl/gsl_multifit.h>
#include <gsl/gsl_vector.h>
#endif

/* ------------------------------------------------------------------ */
/* Published Savitzky-Golay tables                                      */
/* ------------------------------------------------------------------ */

/* Savitzky and Golay (1964), smoothing weights of the centre point, as
 * corrected by Steinier, Termonia and Deltour (1972). */
static void check_table(int w, int order, const double *num, double norm)
{
    double h[32];
    CHECK_INT(lev_savgol_weights(w, order, (w - 1) / 2, h, NULL), LEV_OK);
    for (int i = 0; i < w; i++)
        CHECK_NEAR(h[i], num[i] / norm, 1e-13);
}

static void test_tables(void)
{
    const double q5[] = {-3, 12, 17, 12, -3};
    const double q7[] = {-2, 3, 6, 7, 6, 3, -2};
    const double q9[] = {-21, 14, 39, 54, 59, 54, 39, 14, -21};
    const double r7[] = {5, -30, 75, 131, 75, -30, 5};
    const double r9[] = {15, -55, 30, 135, 179, 135, 30, -55, 15};
    check_table(5, 2, q5, 35.0);
    check_table(5, 3, q5, 35.0); /* odd orders share the centre weights */
    check_table(7, 2, q7, 21.0);
    check_table(7, 3, q7, 21.0);
    check_table(9, 2, q9, 231.0);
    check_table(9, 3, q9, 231.0);
    check_table(7, 4, r7, 231.0);
    check_table(7, 5, r7, 231.0);
    check_table(9, 4, r9, 429.0);
    /* the end point of the 5-point quadratic: (31, 9, -3, -5, 3)/35 */
    const double e5[] = {31, 9, -3, -5, 3};
    double h[5];
    CHECK_INT(lev_savgol_weights(5, 2, 0, h, NULL), LEV_OK);
    for (int i = 0; i < 5; i++)
        CHECK_NEAR(h[i], e5[i] / 35.0, 1e-13);
    /* and the last point mirrors it */
    CHECK_INT(lev_savgol_weights(5, 2, 4, h, NULL), LEV_OK);
    for (int i = 0; i < 5; i++)
        CHECK_NEAR(h[i], e5[4 - i] / 35.0, 1e-13);
    /* every row of weights sums to 1 (a constant passes unchanged) */
    for (int w = 3; w <= 31; w += 2)
        for (int p = 0; p < w && p <= 6; p++)
            for (int pos = 0; pos < w; pos++) {
                double hh[31], s = 0.0;
                lev_savgol_weights(w, p, pos, hh, NULL);
                for (int i = 0; i < w; i++)
                    s += hh[i];
                CHECK_NEAR(s, 1.0, 1e-11);
            }
}

/* ------------------------------------------------------------------ */
/* Savitzky-Golay on signals                                            */
/* ------------------------------------------------------------------ */

static void test_savgol_signals(void)
{
    /* a polynomial of degree <= order passes unchanged, edges included */
    enum { N = 40 };
    double x[N], y[N];
    for (int i = 0; i < N; i++) {
        double t = i * 0.25;
        x[i] = 2.0 - 0.5 * t + 0.3 * t * t - 0.02 * t * t * t;
    }
    lev_filter_spec sg = {LEV_FILTER_SG, 7, 3, 0.0};
    CHECK_INT(lev_filter_apply(&sg, x, N, y, NULL, NULL, NULL), LEV_OK);
    for (int i = 0; i < N; i++)
        CHECK_NEAR(y[i], x[i], 1e-10);
    /* order 2 does not keep the cubic, but keeps a parabola */
    lev_filter_spec sg2 = {LEV_FILTER_SG, 7, 2, 0.0};
    CHECK_INT(lev_filter_apply(&sg2, x, N, y, NULL, NULL, NULL), LEV_OK);
    double dev = 0.0;
    for (int i = 0; i < N; i++)
        dev = fmax(dev, fabs(y[i] - x[i]));
    CHECK(dev > 1e-4);
    for (int i = 0; i < N; i++)
        x[i] = 1.0 + 0.1 * i * i;
    CHECK_INT(lev_filter_apply(&sg2, x, N, y, NULL, NULL, NULL), LEV_OK);
    for (int i = 0; i < N; i++)
        CHECK_NEAR(y[i], x[i], 1e-9);
    /* a spike at i = 10 of height 35: the centre weights spread it */
    for (int i = 0; i < N; i++)
        x[i] = i == 10 ? 35.0 : 0.0;
    lev_filter_spec s5 = {LEV_FILTER_SG, 5, 2, 0.0};
    CHECK_INT(lev_filter_apply(&s5, x, N, y, NULL, NULL, NULL), LEV_OK);
    CHECK_NEAR(y[8], -3.0, 1e-12);
    CHECK_NEAR(y[9], 12.0, 1e-12);
    CHECK_NEAR(y[10], 17.0, 1e-12);
    CHECK_NEAR(y[11], 12.0, 1e-12);
    CHECK_NEAR(y[12], -3.0, 1e-12);
    CHECK_NEAR(y[13], 0.0, 1e-12);
    /* a spike at the first sample: the edge rows of the first window */
    for (int i = 0; i < N; i++)
        x[i] = i == 0 ? 35.0 : 0.0;
    CHECK_INT(lev_filter_apply(&s5, x, N, y, NULL, NULL, NULL), LEV_OK);
    CHECK_NEAR(y[0], 31.0, 1e-12);
    CHECK_NEAR(y[1], 9.0, 1e-12); /* pos 1 row: (9, 13, 12, 6, -5)/35 */
    CHECK_NEAR(y[2], -3.0, 1e-12);
}

/* ------------------------------------------------------------------ */
/* Moving averages and Hampel by hand                                   */
/* ------------------------------------------------------------------ */

static void test_by_hand(void)
{
    double x[10], y[10];
    for (int i = 0; i < 10; i++)
        x[i] = i + 1;
    lev_filter_spec ma = {LEV_FILTER_MA, 3, 0, 0.0};
    CHECK_INT(lev_filter_apply(&ma, x, 10, y, NULL, NULL, NULL), LEV_OK);
    CHECK_NEAR(y[0], 1.0, 1e-15);   /* mean of x0 */
    CHECK_NEAR(y[1], 1.5, 1e-15);   /* mean of x0, x1 */
    CHECK_NEAR(y[2], 2.0, 1e-15);   /* (1+2+3)/3: lags one sample */
    CHECK_NEAR(y[9], 9.0, 1e-15);
    lev_filter_spec ma4 = {LEV_FILTER_MA, 4, 0, 0.0}; /* even: fine */
    CHECK_INT(lev_filter_apply(&ma4, x, 10, y, NULL, NULL, NULL), LEV_OK);
    CHECK_NEAR(y[5], 4.5, 1e-15);
    lev_filter_spec mc = {LEV_FILTER_MA_CENTRED, 5, 0, 0.0};
    CHECK_INT(lev_filter_apply(&mc, x, 10, y, NULL, NULL, NULL), LEV_OK);
    for (int i = 0; i < 10; i++) /* a line passes unchanged: no lag */
        CHECK_NEAR(y[i], x[i], 1e-14);
    double z[7] = {1, 1, 1, 10, 1, 1, 1}, w[7];
    CHECK_INT(lev_filter_apply(&mc, z, 7, w, NULL, NULL, NULL), LEV_OK);
    CHECK_NEAR(w[3], 14.0 / 5.0, 1e-14);
    CHECK_NEAR(w[1], 1.0, 1e-14); /* window 3 there: 1, 1, 1 */
    CHECK_NEAR(w[2], 14.0 / 5.0, 1e-14);

    /* Hampel: the spike goes, the rest stays */
    lev_filter_spec hp = {LEV_FILTER_HAMPEL, 3, 0, 3.0};
    size_t nr = 99;
    unsigned char rep[7];
    CHECK_INT(lev_filter_apply(&hp, z, 7, w, &nr, rep, NULL), LEV_OK);
    CHECK_INT(nr, 1);
    CHECK_INT(rep[3], 1);
    CHECK_NEAR(w[3], 1.0, 0.0);
    for (int i = 0; i < 7; i++)
        if (i != 3)
            CHECK_NEAR(w[i], 1.0, 0.0);
    /* a genuine step is no outlier: window 5 around a step of 1..1,5..5 */
    double s[10] = {1, 1, 1, 1, 1, 5, 5, 5, 5, 5}, t[10];
    lev_filter_spec h5 = {LEV_FILTER_HAMPEL, 5, 0, 3.0};
    CHECK_INT(lev_filter_apply(&h5, s, 10, t, &nr, NULL, NULL), LEV_OK);
    /* at i = 4 the window is 1,1,1,5,5: median 1, MAD 0: x = median, kept */
    CHECK_INT(nr, 0);
    /* scaled MAD by hand: window 0,1,2,3,20 -> median 2, |d| 2,1,0,1,18,
     * MAD 1, S 1.4826: 20 deviates 18 > 3 S -> replaced by 2 */
    double u[5] = {0, 1, 2, 3, 20}, v[5];
    lev_filter_spec h5b = {LEV_FILTER_HAMPEL, 5, 0, 3.0};
    CHECK_INT(lev_filter_apply(&h5b, u, 5, v, &nr, NULL, NULL), LEV_OK);
    /* at the edge the window is truncated to 2, 3, 20: median 3, MAD 1 */
    CHECK_NEAR(v[4], 3.0, 0.0);
    CHECK_INT(nr, 1);
}

/* ------------------------------------------------------------------ */
/* Specs and errors                                                     */
/* ------------------------------------------------------------------ */

static void test_specs(void)
{
    lev_filter_spec f;
    lev_error err;
    CHECK_INT(lev_filter_parse("thesis", "--thesis", &f, &err), LEV_OK);
    CHECK_INT(f.kind, LEV_FILTER_SG);
    CHECK_INT(f.window, 7);
    CHECK_INT(f.order, 3);
    CHECK_INT(lev_filter_parse("hampel:7:1.5", NULL, &f, &err), LEV_OK);
    CHECK_NEAR(f.threshold, 1.5, 0.0);
    char buf[64];
    lev_filter_format(&f, buf, sizeof buf);
    CHECK(!strcmp(buf, "hampel:7:1.5"));
    CHECK_INT(lev_filter_parse("ma-centred:9", NULL, &f, &err), LEV_OK);
    CHECK_INT(f.kind, LEV_FILTER_MA_CENTRED);
    CHECK_INT(lev_filter_parse("sg:6:3", "--filter", &f, &err),
              LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "--filter");
    CHECK_CONTAINS(err.message, "even");
    CHECK_INT(lev_filter_parse("sg:7:7", "--filter", &f, &err),
              LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "order 7");
    CHECK_INT(lev_filter_parse("sg:7:9", "--filter", &f, &err),
              LEV_E_INVALID);
    CHECK_INT(lev_filter_parse("median:5", "--filter", &f, &err),
              LEV_E_UNKNOWN);
    CHECK_CONTAINS(err.message, "unknown filter 'median'");
    CHECK_INT(lev_filter_parse("sg:seven:3", "--filter", &f, &err),
              LEV_E_PARSE);
    CHECK_INT(lev_filter_parse("sg:7", "--filter", &f, &err), LEV_E_PARSE);
    CHECK_INT(lev_filter_parse("hampel:7:-1", "--filter", &f, &err),
              LEV_E_INVALID);
    CHECK_INT(lev_filter_parse("hampel:7:nan", "--filter", &f, &err),
              LEV_E_PARSE);
    CHECK_INT(lev_filter_parse("hampel:6:3", "--filter", &f, &err),
              LEV_E_INVALID);
    CHECK_INT(lev_filter_parse("ma:0", "--filter", &f, &err), LEV_E_INVALID);
    /* a window longer than the signal */
    double x[5] = {1, 2, 3, 4, 5}, y[5];
    lev_filter_spec sg = {LEV_FILTER_SG, 7, 3, 0.0};
    CHECK_INT(lev_filter_apply(&sg, x, 5, y, NULL, NULL, &err),
              LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "longer than the signal (5 samples)");
    CHECK_INT(lev_filter_apply(&sg, x, 5, x, NULL, NULL, &err),
              LEV_E_INVALID);
}

/* ------------------------------------------------------------------ */
/* The profile report                                                   */
/* ------------------------------------------------------------------ */

static void test_profile(void)
{
    /* identity chain: distances and peaks by hand */
    double v[6] = {0, 1, 3, 3, 1, 0}, out[6];
    lev_filter_report r;
    CHECK_INT(lev_filter_profile(NULL, 0, v, 6, 0.5, out, &r, NULL), LEV_OK);
    CHECK_NEAR(r.distance_before_m, (1 + 3 + 3 + 1 + 0) * 0.5, 1e-15);
    CHECK_NEAR(r.accel_max_before_mps2, 4.0, 1e-15); /* (3-1)/0.5 */
    CHECK_NEAR(r.decel_max_before_mps2, 4.0, 1e-15);
    CHECK_NEAR(r.rms_change_mps, 0.0, 0.0);
    /* a stop after a drop: the polynomial undershoots, outputs below 0 are
     * set to 0 and counted, and the RMS change is sqrt(mean d^2) */
    enum { N = 30 };
    double a[N], b[N];
    for (int i = 0; i < N; i++)
        a[i] = i < 15 ? 10.0 : 0.0;
    lev_filter_spec sg = {LEV_FILTER_SG, 7, 3, 0.0};
    CHECK_INT(lev_filter_profile(&sg, 1, a, N, 1.0, b, &r, NULL), LEV_OK);
    CHECK(r.n_clamped > 0);
    double sq = 0.0;
    for (int i = 0; i < N; i++) {
        CHECK(b[i] >= 0.0);
        sq += (b[i] - a[i]) * (b[i] - a[i]);
    }
    CHECK_NEAR(r.rms_change_mps, sqrt(sq / N), 1e-12);
    CHECK(r.decel_max_after_mps2 < r.decel_max_before_mps2);
    /* a chain: hampel then sg, replaced points add up */
    double c[N], d[N];
    for (int i = 0; i < N; i++)
        c[i] = 5.0 + (i == 8 ? 20.0 : 0.0) + (i == 20 ? -4.0 : 0.0);
    lev_filter_spec chain[2] = {{LEV_FILTER_HAMPEL, 5, 0, 3.0},
                                {LEV_FILTER_SG, 7, 3, 0.0}};
    CHECK_INT(lev_filter_profile(chain, 2, c, N, 1.0, d, &r, NULL), LEV_OK);
    CHECK_INT(r.n_replaced, 2);
    for (int i = 0; i < N; i++)
        CHECK_NEAR(d[i], 5.0, 1e-12);
}

/* ------------------------------------------------------------------ */
/* GSL as an independent implementation                                 */
/* ------------------------------------------------------------------ */

#ifdef LEVSIM_HAVE_GSL
/* Weights of position pos by a least-squares fit of each unit vector:
 * gsl_multifit_linear on the Vandermonde matrix of the raw positions. */
static void gsl_weights(int w, int order, int pos, double *h)
{
    int m = order + 1;
    gsl_matrix *X = gsl_matrix_alloc((size_t)w, (size_t)m);
    gsl_vector *y = gsl_vector_alloc((size_t)w);
    gsl_vector *c = gsl_vector_alloc((size_t)m);
    gsl_matrix *cov = gsl_matrix_alloc((size_t)m, (size_t)m);
    gsl_multifit_linear_workspace *ws =
        gsl_multifit_linear_alloc((size_t)w, (size_t)m);
    double mid = 0.5 * (w - 1);
    for (int i = 0; i < w; i++)
        for (int j = 0; j < m; j++)
            gsl_matrix_set(X, (size_t)i, (size_t)j, pow(i - mid, j));
    for (int k = 0; k < w; k++) {
        gsl_vector_set_basis(y, (size_t)k);
        double chisq;
        gsl_multifit_linear(X, y, c, cov, &chisq, ws);
        double val = 0.0;
        for (int j = m - 1; j >= 0; j--)
            val = val * (pos - mid) + gsl_vector_get(c, (size_t)j);
        h[k] = val;
    }
    gsl_multifit_linear_free(ws);
    gsl_matrix_free(cov);
    gsl_vector_free(c);
    gsl_vector_free(y);
    gsl_matrix_free(X);
}

static void test_gsl_savgol(void)
{
    int compared = 0;
    for (int w = 3; w <= 25; w += 2)
        for (int p = 0; p < w && p <= 6; p++)
            for (int pos = 0; pos < w; pos++) {
                double a[25], b[25];
                CHECK_INT(lev_savgol_weights(w, p, pos, a, NULL), LEV_OK);
                gsl_weights(w, p, pos, b);
                double dev = 0.0;
                for (int i = 0; i < w; i++)
                    dev = fmax(dev, fabs(a[i] - b[i]));
                CHECK_(dev < 1e-9, "sg:%d:%d pos %d: max |levsim - GSL| %g",
                       w, p, pos, dev);
                compared++;
            }
    printf("Savitzky-Golay weights compared with gsl_multifit_linear: %d "
           "rows\n",
           compared);
}

/* A signal with steps, quantization and spikes (deterministic). */
static void test_signal(double *x, size_t n, unsigned seed)
{
    unsigned s = seed;
    for (size_t i = 0; i < n; i++) {
        s = s * 1103515245u + 12345u;
        double r = (double)((s >> 8) & 0xffff) / 65536.0;
        double base = 30.0 + 20.0 * sin((double)i * 0.05);
        x[i] = floor(base + 3.0 * (r - 0.5)); /* 1 km/h steps */
        if (i % 37 == 5)
            x[i] += 25.0;
        if (i % 53 == 11)
            x[i] -= 18.0;
    }
}

static void test_gsl_hampel(void)
{
    enum { N = 600 };
    double x[N], y[N];
    gsl_vector *gx = gsl_vector_alloc(N), *gy = gsl_vector_alloc(N),
               *med = gsl_vector_alloc(N), *sig = gsl_vector_alloc(N);
    gsl_vector_int *out = gsl_vector_int_alloc(N);
    const int windows[] = {3, 5, 7, 11, 21};
    const double thr[] = {0.0, 1.5, 3.0};
    for (unsigned seed = 1; seed <= 3; seed++) {
        test_signal(x, N, seed);
        for (size_t i = 0; i < N; i++)
            gsl_vector_set(gx, i, x[i]);
        for (size_t wi = 0; wi < sizeof windows / sizeof *windows; wi++) {
            int w = windows[wi];
            gsl_filter_impulse_workspace *ws =
                gsl_filter_impulse_alloc((size_t)w);
            for (size_t ti = 0; ti < sizeof thr / sizeof *thr; ti++) {
                size_t nout = 0, nr = 0;
                gsl_filter_impulse(GSL_FILTER_END_TRUNCATE,
                                   GSL_FILTER_SCALE_MAD, thr[ti], gx, gy, med,
                                   sig, &nout, out, ws);
                lev_filter_spec hp = {LEV_FILTER_HAMPEL, w, 0, thr[ti]};
                unsigned char rep[N];
                CHECK_INT(lev_filter_apply(&hp, x, N, y, &nr, rep, NULL),
                          LEV_OK);
                CHECK_(nr == nout, "hampel:%d:%g seed %u: levsim %zu, GSL %zu "
                       "replaced", w, thr[ti], seed, nr, nout);
                double dev = 0.0;
                int mism = 0;
                for (size_t i = 0; i < N; i++) {
                    dev = fmax(dev, fabs(y[i] - gsl_vector_get(gy, i)));
                    mism += rep[i] != gsl_vector_int_get(out, i);
                }
                CHECK_(dev < 1e-12 && mism == 0,
                       "hampel:%d:%g seed %u: max |levsim - GSL| %g, %d "
                       "outlier marks differ", w, thr[ti], seed, dev, mism);
                if (seed == 1 && w == 7 && thr[ti] == 1.5)
                    printf("Hampel 7/1.5 on the test signal: levsim %zu, GSL "
                           "%zu points replaced\n", nr, nout);
            }
            gsl_filter_impulse_free(ws);
        }
    }
    gsl_vector_int_free(out);
    gsl_vector_free(sig);
    gsl_vector_free(med);
    gsl_vector_free(gy);
    gsl_vector_free(gx);
}
#endif

int main(void)
{
    test_tables();
    test_savgol_signals();
    test_by_hand();
    test_specs();
    test_profile();
#ifdef LEVSIM_HAVE_GSL
    test_gsl_savgol();
    test_gsl_hampel();
#else
    printf("note: GSL was not found at configure time: the comparisons with "
           "gsl_multifit_linear and gsl_filter_impulse are skipped\n");
#endif
    return CHECK_DONE();
}
