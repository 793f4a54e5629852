/* Speed-profile filters of the thesis's section 4.1.1: moving average
 * (trailing, as the thesis writes it, or centred), Hampel and
 * Savitzky-Golay, with the statistics `levsim filter` prints.  Edge rules
 * are in log.h and docs/logs.md. */
#include "log_internal.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* 1 / Phi^-1(3/4): the scaled MAD estimates the standard deviation of
 * normal data ("1.4826"). */
#define MAD_SCALE 1.482602218505602

/* ------------------------------------------------------------------ */
/* Specs                                                                */
/* ------------------------------------------------------------------ */

static const char *const KIND_WORDS[] = {"ma", "ma-centred", "hampel", "sg"};

static const char filter_forms[] =
    "filters: ma:W (trailing moving average), ma-centred:W, hampel:W:T "
    "(T in scaled MAD units), sg:W:ORDER (Savitzky-Golay), thesis (= sg:7:3)";

static int parse_int(const char *s, int *out)
{
    char *end;
    errno = 0;
    long x = strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno == ERANGE || x < -1000000 ||
        x > 1000000)
        return -1;
    *out = (int)x;
    return 0;
}

int lev_filter_parse(const char *text, const char *field,
                     lev_filter_spec *out, lev_error *err)
{
    if (!field)
        field = "filter";
    if (!text || !out)
        return lev_fail(err, LEV_E_INVALID, "", 0, field,
                        "no filter text or no spec given");
    char buf[96];
    if (strlen(text) >= sizeof buf)
        return lev_fail(err, LEV_E_PARSE, "", 0, field,
                        "filter text too long; %s", filter_forms);
    snprintf(buf, sizeof buf, "%s", text);
    for (char *p = buf; *p; p++)
        *p = (char)tolower((unsigned char)*p);
    if (!strcmp(buf, "thesis"))
        snprintf(buf, sizeof buf, "sg:7:3");
    char *part[4] = {buf, NULL, NULL, NULL};
    int np = 1;
    for (char *p = buf; *p && np < 4; p++)
        if (*p == ':') {
            *p = '\0';
            part[np++] = p + 1;
        }
    lev_filter_spec f;
    memset(&f, 0, sizeof f);
    f.kind = -1;
    for (int k = 0; k < 4; k++)
        if (!strcmp(part[0], KIND_WORDS[k]))
            f.kind = k;
    if (!strcmp(part[0], "ma-centered") || !strcmp(part[0], "mac"))
        f.kind = LEV_FILTER_MA_CENTRED;
    if (!strcmp(part[0], "savgol") || !strcmp(part[0], "savitzky-golay"))
        f.kind = LEV_FILTER_SG;
    if (f.kind < 0)
        return lev_fail(err, LEV_E_UNKNOWN, "", 0, field,
                        "unknown filter '%s'; %s", part[0], filter_forms);
    int want = f.kind == LEV_FILTER_HAMPEL || f.kind == LEV_FILTER_SG ? 3 : 2;
    if (np != want)
        return lev_fail(err, LEV_E_PARSE, "", 0, field,
                        "'%s' needs %d value%s after the name; %s", text,
                        want - 1, want == 2 ? "" : "s", filter_forms);
    if (parse_int(part[1], &f.window))
        return lev_fail(err, LEV_E_PARSE, "", 0, field,
                        "window '%s' is not a whole number", part[1]);
    if (f.kind == LEV_FILTER_SG && parse_int(part[2], &f.order))
        return lev_fail(err, LEV_E_PARSE, "", 0, field,
                        "order '%s' is not a whole number", part[2]);
    if (f.kind == LEV_FILTER_HAMPEL) {
        if (lev_scan_double(part[2], strlen(part[2]), &f.threshold))
            return lev_fail(err, LEV_E_PARSE, "", 0, field,
                            "threshold '%s' is not a number", part[2]);
    }
    int rc = lev_filter_check(&f, 0, field, err);
    if (rc)
        return rc;
    *out = f;
    return LEV_OK;
}

int lev_filter_check(const lev_filter_spec *f, size_t n, const char *field,
                     lev_error *err)
{
    if (!field)
        field = "filter";
    if (!f || f->kind < 0 || f->kind > LEV_FILTER_SG)
        return lev_fail(err, LEV_E_INVALID, "", 0, field, "unknown filter");
    const char *name = KIND_WORDS[f->kind];
    int odd = f->kind != LEV_FILTER_MA;
    int wmin = f->kind == LEV_FILTER_SG ? 3 : 1;
    if (f->window < wmin || f->window > LEV_FILTER_WINDOW_MAX)
        return lev_fail(err, LEV_E_INVALID, "", 0, field,
                        "%s window %d is not valid: it must be %d to %d "
                        "samples",
                        name, f->window, wmin, LEV_FILTER_WINDOW_MAX);
    if (odd && f->window % 2 == 0)
        return lev_fail(err, LEV_E_INVALID, "", 0, field,
                        "%s window %d is even: a centred window needs an odd "
                        "number of samples (e.g. %d or %d)",
                        name, f->window, f->window - 1, f->window + 1);
    if (f->kind == LEV_FILTER_SG) {
        if (f->order < 0 || f->order >= f->window)
            return lev_fail(err, LEV_E_INVALID, "", 0, field,
                            "Savitzky-Golay order %d must be >= 0 and below "
                            "the window (%d)",
                            f->order, f->window);
        if (f->order > LEV_SG_ORDER_MAX)
            return lev_fail(err, LEV_E_INVALID, "", 0, field,
                            "Savitzky-Golay order %d is above %d", f->order,
                            LEV_SG_ORDER_MAX);
    }
    if (f->kind == LEV_FILTER_HAMPEL &&
        (!isfinite(f->threshold) || f->threshold < 0.0))
        return lev_fail(err, LEV_E_INVALID, "", 0, field,
                        "Hampel threshold %g must be a number >= 0",
                        f->threshold);
    if (n > 0 && (size_t)f->window > n)
        return lev_fail(err, LEV_E_INVALID, "", 0, field,
                        "the %s window of %d samples is longer than the "
                        "signal (%zu samples)",
                        name, f->window, n);
    return LEV_OK;
}

void lev_filter_format(const lev_filter_spec *f, char *buf, size_t size)
{
    if (!f || f->kind < 0 || f->kind > LEV_FILTER_SG) {
        snprintf(buf, size, "?");
        return;
    }
    switch (f->kind) {
    case LEV_FILTER_HAMPEL:
        snprintf(buf, size, "hampel:%d:%g", f->window, f->threshold);
        break;
    case LEV_FILTER_SG:
        snprintf(buf, size, "sg:%d:%d", f->window, f->order);
        break;
    default: snprintf(buf, size, "%s:%d", KIND_WORDS[f->kind], f->window);
    }
}

/* ------------------------------------------------------------------ */
/* Savitzky-Golay weights                                               */
/* ------------------------------------------------------------------ */

/* q (window x (order+1), row-major) receives an orthonormal basis of the
 * polynomials of degree <= order sampled at the window positions, scaled to
 * [-1, 1] for conditioning: modified Gram-Schmidt, run twice.  The fitted
 * polynomial at the window points is then Q Q^T x. */
static int sg_basis(int window, int order, double *q)
{
    int m = order + 1;
    double c = 0.5 * (window - 1), scale = c > 0.0 ? c : 1.0;
    for (int i = 0; i < window; i++) {
        double u = (i - c) / scale, p = 1.0;
        for (int j = 0; j < m; j++) {
            q[i * m + j] = p;
            p *= u;
        }
    }
    for (int j = 0; j < m; j++) {
        for (int pass = 0; pass < 2; pass++) {
            for (int k = 0; k < j; k++) {
                double r = 0.0;
                for (int i = 0; i < window; i++)
                    r += q[i * m + k] * q[i * m + j];
                for (int i = 0; i < window; i++)
                    q[i * m + j] -= r * q[i * m + k];
            }
        }
        double norm = 0.0;
        for (int i = 0; i < window; i++)
            norm += q[i * m + j] * q[i * m + j];
        norm = sqrt(norm);
        if (!(norm > 1e-12))
            return -1;
        for (int i = 0; i < window; i++)
            q[i * m + j] /= norm;
    }
    return 0;
}

/* All weights: h[pos * window + i]. */
static int sg_matrix(int window, int order, double *h)
{
    int m = order + 1;
    double *q = malloc((size_t)window * (size_t)m * sizeof *q);
    if (!q)
        return LEV_E_NOMEM;
    if (sg_basis(window, order, q)) {
        free(q);
        return LEV_E_INVALID;
    }
    for (int p = 0; p < window; p++)
        for (int i = 0; i < window; i++) {
            double s = 0.0;
            for (int k = 0; k < m; k++)
                s += q[p * m + k] * q[i * m + k];
            h[p * window + i] = s;
        }
    free(q);
    return LEV_OK;
}

int lev_savgol_weights(int window, int order, int pos, double *h,
                       lev_error *err)
{
    lev_filter_spec f = {LEV_FILTER_SG, window, order, 0.0};
    int rc = lev_filter_check(&f, 0, "savgol", err);
    if (rc)
        return rc;
    if (pos < 0 || pos >= window)
        return lev_fail(err, LEV_E_INVALID, "", 0, "pos",
                        "position %d is outside the window 0..%d", pos,
                        window - 1);
    double *all = malloc((size_t)window * (size_t)window * sizeof *all);
    if (!all)
        return lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    rc = sg_matrix(window, order, all);
    if (rc) {
        free(all);
        return lev_fail(err, rc, "", 0, "savgol",
                        "the least-squares problem is singular");
    }
    memcpy(h, all + (size_t)pos * (size_t)window, (size_t)window * sizeof *h);
    free(all);
    return LEV_OK;
}

/* ------------------------------------------------------------------ */
/* The filters                                                          */
/* ------------------------------------------------------------------ */

static void moving_average(const double *x, size_t n, int window, int centred,
                           double *y)
{
    size_t w = (size_t)window, h = (w - 1) / 2;
    for (size_t i = 0; i < n; i++) {
        size_t a, b; /* inclusive */
        if (centred) {
            size_t r = h;
            if (i < r)
                r = i;
            if (n - 1 - i < r)
                r = n - 1 - i;
            a = i - r;
            b = i + r;
        } else {
            a = i + 1 >= w ? i + 1 - w : 0;
            b = i;
        }
        double s = 0.0;
        for (size_t j = a; j <= b; j++)
            s += x[j];
        y[i] = s / (double)(b - a + 1);
    }
}

static int hampel(const double *x, size_t n, int window, double threshold,
                  double *y, size_t *n_replaced, unsigned char *replaced)
{
    size_t h = ((size_t)window - 1) / 2;
    double *buf = malloc((size_t)window * sizeof *buf);
    if (!buf)
        return LEV_E_NOMEM;
    size_t count = 0;
    for (size_t i = 0; i < n; i++) {
        size_t a = i >= h ? i - h : 0, b = i + h < n ? i + h : n - 1;
        size_t k = b - a + 1;
        memcpy(buf, x + a, k * sizeof *buf);
        double med = lev_sort_median(buf, k);
        for (size_t j = 0; j < k; j++)
            buf[j] = fabs(x[a + j] - med);
        double scale = MAD_SCALE * lev_sort_median(buf, k);
        int out = fabs(x[i] - med) > threshold * scale;
        y[i] = out ? med : x[i];
        count += (size_t)out;
        if (replaced)
            replaced[i] = (unsigned char)out;
    }
    free(buf);
    if (n_replaced)
        *n_replaced = count;
    return LEV_OK;
}

static int savgol(const double *x, size_t n, int window, int order, double *y)
{
    size_t w = (size_t)window, c = (w - 1) / 2;
    double *hm = malloc(w * w * sizeof *hm);
    if (!hm)
        return LEV_E_NOMEM;
    int rc = sg_matrix(window, order, hm);
    if (rc) {
        free(hm);
        return rc;
    }
    const double *mid = hm + c * w;
    for (size_t i = c; i + c < n; i++) {
        double s = 0.0;
        for (size_t j = 0; j < w; j++)
            s += mid[j] * x[i - c + j];
        y[i] = s;
    }
    /* edges: the polynomial of the first and last full window */
    for (size_t p = 0; p < c; p++) {
        double s = 0.0, e = 0.0;
        const double *hp = hm + p * w, *hq = hm + (w - 1 - p) * w;
        for (size_t j = 0; j < w; j++) {
            s += hp[j] * x[j];
            e += hq[j] * x[n - w + j];
        }
        y[p] = s;
        y[n - 1 - p] = e;
    }
    free(hm);
    return LEV_OK;
}

int lev_filter_apply(const lev_filter_spec *f, const double *x, size_t n,
                     double *y, size_t *n_replaced, unsigned char *replaced,
                     lev_error *err)
{
    if (n_replaced)
        *n_replaced = 0;
    if (!x || !y || x == y)
        return lev_fail(err, LEV_E_INVALID, "", 0, "filter",
                        "lev_filter_apply: distinct input and output arrays "
                        "are needed");
    if (n == 0)
        return lev_fail(err, LEV_E_INVALID, "", 0, "filter",
                        "the signal is empty");
    int rc = lev_filter_check(f, n, "filter", err);
    if (rc)
        return rc;
    if (replaced)
        memset(replaced, 0, n);
    switch (f->kind) {
    case LEV_FILTER_MA: moving_average(x, n, f->window, 0, y); break;
    case LEV_FILTER_MA_CENTRED: moving_average(x, n, f->window, 1, y); break;
    case LEV_FILTER_HAMPEL:
        rc = hampel(x, n, f->window, f->threshold, y, n_replaced, replaced);
        break;
    default: rc = savgol(x, n, f->window, f->order, y); break;
    }
    if (rc)
        return lev_fail(err, rc, "", 0, "filter",
                        rc == LEV_E_NOMEM ? "out of memory"
                                          : "the least-squares problem is "
                                            "singular");
    return LEV_OK;
}

/* ------------------------------------------------------------------ */
/* A filtered speed profile and what changed                            */
/* ------------------------------------------------------------------ */

static void profile_stats(const double *v, size_t n, double dt, double *dist,
                          double *acc, double *dec)
{
    double d = 0.0, a = 0.0, b = 0.0;
    for (size_t i = 1; i < n; i++) {
        d += v[i];
        double x = (v[i] - v[i - 1]) / dt;
        if (x > a)
            a = x;
        if (-x > b)
            b = -x;
    }
    *dist = d * dt;
    *acc = a;
    *dec = b;
}

int lev_filter_profile(const lev_filter_spec *chain, int nchain,
                       const double *v_mps, size_t n, double dt_s,
                       double *out_mps, lev_filter_report *rep,
                       lev_error *err)
{
    if (rep)
        memset(rep, 0, sizeof *rep);
    if (!v_mps || !out_mps || !rep || nchain < 0 || (nchain && !chain))
        return lev_fail(err, LEV_E_INVALID, "", 0, "filter",
                        "lev_filter_profile: input, output and report are "
                        "needed");
    if (!isfinite(dt_s) || dt_s <= 0.0)
        return lev_fail(err, LEV_E_INVALID, "", 0, "dt_s",
                        "time step %g s is not valid", dt_s);
    if (n < 2)
        return lev_fail(err, LEV_E_INVALID, "", 0, "filter",
                        "a profile needs at least 2 samples, found %zu", n);
    for (int k = 0; k < nchain; k++) {
        char field[32];
        snprintf(field, sizeof field, "filter %d", k + 1);
        int rc = lev_filter_check(&chain[k], n, field, err);
        if (rc)
            return rc;
    }
    double *tmp = malloc(n * sizeof *tmp);
    if (!tmp)
        return lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
    memcpy(out_mps, v_mps, n * sizeof *out_mps);
    for (int k = 0; k < nchain; k++) {
        size_t nr = 0;
        int rc = lev_filter_apply(&chain[k], out_mps, n, tmp, &nr, NULL, err);
        if (rc) {
            free(tmp);
            return rc;
        }
        memcpy(out_mps, tmp, n * sizeof *out_mps);
        rep->n_replaced += nr;
    }
    free(tmp);
    double sq = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (out_mps[i] < 0.0) {
            out_mps[i] = 0.0;
            rep->n_clamped++;
        }
        double d = out_mps[i] - v_mps[i];
        sq += d * d;
        if (fabs(d) > rep->max_change_mps)
            rep->max_change_mps = fabs(d);
    }
    rep->n = n;
    rep->rms_change_mps = sqrt(sq / (double)n);
    profile_stats(v_mps, n, dt_s, &rep->distance_before_m,
                  &rep->accel_max_before_mps2, &rep->decel_max_before_mps2);
    profile_stats(out_mps, n, dt_s, &rep->distance_after_m,
                  &rep->accel_max_after_mps2, &rep->decel_max_after_mps2);
    return LEV_OK;
}
