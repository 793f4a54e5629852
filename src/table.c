/* One- and two-dimensional lookup tables: checks and interpolation. */
#include "internal.h"

#include <math.h>
#include <stdio.h>

int lev_axis_index(const double *axis, int n, double x)
{
    int lo = 0, hi = n - 1; /* invariant: axis[lo] <= x < axis[hi] */
    if (x <= axis[0])
        return 0;
    if (x >= axis[n - 1])
        return n - 2;
    while (hi - lo > 1) {
        int mid = (lo + hi) >> 1;
        if (axis[mid] <= x)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

static int check_axis(const double *a, int n, int max, const char *name,
                      const char *axis, lev_error *err)
{
    char field[96];
    snprintf(field, sizeof field, "%s%s%s", name, *axis ? "." : "", axis);
    if (n < 2 || n > max)
        return lev_fail(err, LEV_E_INVALID, "", 0, field,
                        "axis needs 2 to %d points, has %d", max, n);
    for (int i = 0; i < n; i++) {
        if (!isfinite(a[i]))
            return lev_fail(err, LEV_E_INVALID, "", 0, field,
                            "point %d is not a finite number", i + 1);
        if (i > 0 && !(a[i] > a[i - 1]))
            return lev_fail(err, LEV_E_INVALID, "", 0, field,
                            "axis must be strictly increasing: point %d "
                            "(%g) is not above point %d (%g)",
                            i + 1, a[i], i, a[i - 1]);
    }
    return LEV_OK;
}

int lev_table1_check(const lev_table1 *t, const char *name, lev_error *err)
{
    int st = check_axis(t->x, t->n, LEV_TABLE1_MAX, name, "x", err);
    if (st)
        return st;
    for (int i = 0; i < t->n; i++)
        if (!isfinite(t->y[i]))
            return lev_fail(err, LEV_E_INVALID, "", 0, name,
                            "value %d is not a finite number", i + 1);
    return LEV_OK;
}

int lev_table2_check(const lev_table2 *t, const char *name, lev_error *err)
{
    int st = check_axis(t->x, t->nx, LEV_TABLE2_MAX, name, "x", err);
    if (!st)
        st = check_axis(t->y, t->ny, LEV_TABLE2_MAX, name, "y", err);
    if (st)
        return st;
    for (int i = 0; i < t->nx * t->ny; i++)
        if (!isfinite(t->z[i]))
            return lev_fail(err, LEV_E_INVALID, "", 0, name,
                            "value at row %d, column %d is not a finite "
                            "number", i / t->ny + 1, i % t->ny + 1);
    return LEV_OK;
}

double lev_table1_eval(const lev_table1 *t, double x, int *outside)
{
    if (t->n < 1) { /* an empty table: x[n - 1] would be read out of bounds */
        if (outside)
            *outside = 1;
        return 0.0;
    }
    int out = x < t->x[0] || x > t->x[t->n - 1];
    if (outside)
        *outside = out;
    if (x <= t->x[0])
        return t->y[0];
    if (x >= t->x[t->n - 1])
        return t->y[t->n - 1];
    int i = lev_axis_index(t->x, t->n, x);
    double f = (x - t->x[i]) / (t->x[i + 1] - t->x[i]);
    return t->y[i] + f * (t->y[i + 1] - t->y[i]);
}

double lev_table2_eval(const lev_table2 *t, double x, double y, int *outside)
{
    if (t->nx < 1 || t->ny < 1) { /* an empty map (see lev_table1_eval) */
        if (outside)
            *outside = 1;
        return 0.0;
    }
    int out = x < t->x[0] || x > t->x[t->nx - 1] || y < t->y[0] ||
              y > t->y[t->ny - 1];
    if (outside)
        *outside = out;
    double xc = fmin(fmax(x, t->x[0]), t->x[t->nx - 1]);
    double yc = fmin(fmax(y, t->y[0]), t->y[t->ny - 1]);
    /* A one-node axis (lev_table2_parse_csv accepts a single row or
     * column) is a constant along it: interpolating there read the node
     * after the last and could divide 0 by 0. */
    int i = t->nx > 1 ? lev_axis_index(t->x, t->nx, xc) : 0;
    int j = t->ny > 1 ? lev_axis_index(t->y, t->ny, yc) : 0;
    return lev_table2_interp(t, xc, yc, i, j);
}

/* (internal.h) */
double lev_table2_interp(const lev_table2 *t, double xc, double yc, int i, int j)
{
    double fx = t->nx > 1 ? (xc - t->x[i]) / (t->x[i + 1] - t->x[i]) : 0.0;
    double fy = t->ny > 1 ? (yc - t->y[j]) / (t->y[j + 1] - t->y[j]) : 0.0;
    const double *r0 = t->z + i * t->ny;
    const double *r1 = t->nx > 1 ? r0 + t->ny : r0;
    int j1 = t->ny > 1 ? j + 1 : j;
    double a = r0[j] + fy * (r0[j1] - r0[j]);
    double b = r1[j] + fy * (r1[j1] - r1[j]);
    return a + fx * (b - a);
}
