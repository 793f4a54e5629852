/* CVT map identification from a log with motor speed (thesis section
 * 2.2.1): ratios per sample, classified over (omega_fd, P_r) on a fine grid,
 * empty cells filled by nearest neighbour, reduced to the map's nodes by
 * medians (which keeps the outliers of tau_g > 7 from spreading) and
 * snapped to the admissible ratios. */
#include "log_internal.h"
#include "map_csv.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define FINE_MAX 1000

void lev_cvt_id_options_default(lev_cvt_id_options *o)
{
    memset(o, 0, sizeof *o);
    o->fine_nx = 100;
    o->fine_ny = 100;
    o->nx = 20;
    o->ny = 25;
    o->speed_min_mps = 5.0 / LEV_KMH_PER_MPS;
    o->omega_fd_max_radps = 0.0;
    o->power_min_W = 0.0;
    o->power_max_W = 0.0;
    o->ratio_reject_max = 0.0; /* 0: 2 x the vehicle's ratio_max */
    o->ratio_reject_min = 0.0; /* 0: the vehicle's ratio_min / 2 */
}

static double snap_ratio(const lev_vehicle *v, double r)
{
    double step = (v->ratio_max - v->ratio_min) / (v->ratio_count - 1);
    double k = floor((r - v->ratio_min) / step + 0.5);
    double s = v->ratio_min + k * step;
    if (s < v->ratio_min)
        s = v->ratio_min;
    if (s > v->ratio_max)
        s = v->ratio_max;
    return s;
}

static int check_gearbox(const lev_vehicle *v, lev_error *err)
{
    if (v->gearbox != LEV_GEARBOX_CVT || v->ratio_count < 2 ||
        !(v->ratio_max > v->ratio_min) || !(v->ratio_min > 0.0))
        return lev_fail(err, LEV_E_INVALID, v->name, 0, "gearbox",
                        "the vehicle needs a CVT with at least 2 admissible "
                        "ratios (ratio_min < ratio_max) for a map");
    return LEV_OK;
}

/* Index of the cell of x in [lo, hi) divided into n cells, clamped. */
static int cell_of(double x, double lo, double hi, int n)
{
    double f = (x - lo) / (hi - lo) * n;
    int i = (int)floor(f);
    if (i < 0)
        i = 0;
    if (i > n - 1)
        i = n - 1;
    return i;
}

/* Nearest node of a cell centre: cells of [lo, hi] in n, nodes nn. */
static int node_of(int cell, int n, int nn)
{
    double u = (cell + 0.5) / n; /* 0..1 */
    int a = (int)floor(u * (nn - 1) + 0.5);
    return a < 0 ? 0 : a > nn - 1 ? nn - 1 : a;
}

/* Fills empty fine cells with the value of the nearest cell with data in
 * grid distance (ring search, first found on ties, deterministic). */
static void fill_nearest(const double *val, const unsigned char *has,
                         double *out, int nx, int ny)
{
    for (int ix = 0; ix < nx; ix++)
        for (int iy = 0; iy < ny; iy++) {
            int c = ix * ny + iy;
            if (has[c]) {
                out[c] = val[c];
                continue;
            }
            long best = -1;
            int best_c = -1;
            int rmax = nx > ny ? nx : ny;
            for (int r = 1; r <= rmax; r++) {
                for (int dx = -r; dx <= r; dx++)
                    for (int dy = -r; dy <= r; dy++) {
                        if (abs(dx) != r && abs(dy) != r)
                            continue;
                        int jx = ix + dx, jy = iy + dy;
                        if (jx < 0 || jx >= nx || jy < 0 || jy >= ny)
                            continue;
                        int d = jx * ny + jy;
                        if (!has[d])
                            continue;
                        long d2 = (long)dx * dx + (long)dy * dy;
                        if (best < 0 || d2 < best) {
                            best = d2;
                            best_c = d;
                        }
                    }
                if (best >= 0 && best <= (long)r * r)
                    break;
            }
            out[c] = best_c >= 0 ? val[best_c] : 0.0;
        }
}

int lev_cvt_identify(const lev_vehicle *v, const double *speed_mps,
                     const double *motor_radps, const double *grade_rad,
                     size_t n, double dt_s, const lev_cvt_id_options *o_in,
                     lev_table2 *map_out, unsigned char *has_data,
                     lev_cvt_id_report *rep, lev_error *err)
{
    if (rep)
        memset(rep, 0, sizeof *rep);
    if (!v || !speed_mps || !motor_radps || !map_out || !rep)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_cvt_identify: vehicle, speed, motor speed, map "
                        "and report are needed");
    int rc = check_gearbox(v, err);
    if (rc)
        return rc;
    lev_cvt_id_options o;
    if (o_in)
        o = *o_in;
    else
        lev_cvt_id_options_default(&o);
    if (o.fine_nx < 2 || o.fine_nx > FINE_MAX || o.fine_ny < 2 ||
        o.fine_ny > FINE_MAX)
        return lev_fail(err, LEV_E_INVALID, "", 0, "fine grid",
                        "the fine grid %d x %d must be 2..%d on each axis",
                        o.fine_nx, o.fine_ny, FINE_MAX);
    if (o.nx < 2 || o.nx > LEV_TABLE2_MAX || o.ny < 2 || o.ny > LEV_TABLE2_MAX)
        return lev_fail(err, LEV_E_INVALID, "", 0, "map grid",
                        "the map %d x %d must be 2..%d on each axis", o.nx,
                        o.ny, LEV_TABLE2_MAX);
    if (!isfinite(dt_s) || dt_s <= 0.0)
        return lev_fail(err, LEV_E_INVALID, "", 0, "dt_s",
                        "time step %g s is not valid", dt_s);
    if (!isfinite(o.speed_min_mps) || o.speed_min_mps < 0.0)
        return lev_fail(err, LEV_E_INVALID, "", 0, "speed_min_mps",
                        "minimum speed %g is not valid", o.speed_min_mps);
    int given_p = o.power_min_W != 0.0 || o.power_max_W != 0.0;
    if (given_p && !(o.power_max_W > o.power_min_W))
        return lev_fail(err, LEV_E_INVALID, "", 0, "power range",
                        "the power range %g .. %g W is empty", o.power_min_W,
                        o.power_max_W);
    double rej_max = o.ratio_reject_max > 0.0 ? o.ratio_reject_max
                                              : 2.0 * v->ratio_max;
    double rej_min = o.ratio_reject_min > 0.0 ? o.ratio_reject_min
                                              : 0.5 * v->ratio_min;

    double *w_fd = malloc(n * sizeof *w_fd), *p_r = malloc(n * sizeof *p_r),
           *tau = malloc(n * sizeof *tau);
    unsigned char *use = calloc(n ? n : 1, 1);
    if (!w_fd || !p_r || !tau || !use) {
        rc = lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
        goto done_samples;
    }

    /* 1. per sample: omega_fd, P_r (the model's road load), tau_g */
    const double m = v->mass_kg, g = v->gravity_mps2, r_d = v->rolling_radius_m;
    int inertia = v->wheel_inertia_kgm2 > 0.0 || v->motor_inertia_kgm2 > 0.0;
    double mass_at = inertia ? m + v->wheel_inertia_kgm2 / (r_d * r_d)
                             : m * v->apparent_mass_coef;
    double aero = 0.5 * v->air_density_kgpm3 * v->frontal_area_m2 * v->drag_coef;
    double wmax = 0.0, pmin = INFINITY, pmax = -INFINITY;
    rep->n_samples = n;
    rep->ratio_sample_min = INFINITY;
    rep->ratio_sample_max = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        double vi = speed_mps[i], vp = i ? speed_mps[i - 1] : vi;
        if (!isfinite(vi) || !isfinite(motor_radps[i]) ||
            (grade_rad && !isfinite(grade_rad[i]))) {
            rc = lev_fail(err, LEV_E_INVALID, "", 0, "sample",
                          "sample %zu is not a finite number", i + 1);
            goto done_samples;
        }
        double a = i ? (vi - vp) / dt_s : 0.0;
        double vr = i && v->speed_point == LEV_SPEED_MID ? 0.5 * (vi + vp) : vi;
        double alpha = grade_rad ? grade_rad[i] : v->grade_rad;
        double f = (vr > 0.0 ? m * g * v->rolling_coef * cos(alpha) : 0.0) +
                   m * g * sin(alpha) + aero * vr * vr + mass_at * a;
        w_fd[i] = vr / r_d * v->final_drive_ratio;
        p_r[i] = f * vr;
        if (vr < o.speed_min_mps || !(w_fd[i] > 0.0)) {
            rep->n_low_speed++;
            continue;
        }
        tau[i] = motor_radps[i] / w_fd[i];
        if (tau[i] > 7.0)
            rep->n_above_7++;
        if (tau[i] > rej_max || tau[i] < rej_min) {
            rep->n_rejected++;
            continue;
        }
        if ((o.omega_fd_max_radps > 0.0 && w_fd[i] > o.omega_fd_max_radps) ||
            (given_p && (p_r[i] < o.power_min_W || p_r[i] > o.power_max_W))) {
            rep->n_outside++;
            continue;
        }
        use[i] = 1;
        rep->n_used++;
        if (w_fd[i] > wmax)
            wmax = w_fd[i];
        if (p_r[i] < pmin)
            pmin = p_r[i];
        if (p_r[i] > pmax)
            pmax = p_r[i];
        if (tau[i] < rep->ratio_sample_min)
            rep->ratio_sample_min = tau[i];
        if (tau[i] > rep->ratio_sample_max)
            rep->ratio_sample_max = tau[i];
    }
    if (rep->n_used == 0) {
        rc = lev_fail(err, LEV_E_INVALID, "", 0, "samples",
                      "no usable sample: %zu of %zu below %.1f km/h, %zu "
                      "with a ratio outside %g .. %g, %zu outside the axes",
                      rep->n_low_speed, n, o.speed_min_mps * LEV_KMH_PER_MPS,
                      rep->n_rejected, rej_min, rej_max, rep->n_outside);
        goto done_samples;
    }
    if (o.omega_fd_max_radps > 0.0)
        wmax = o.omega_fd_max_radps;
    if (given_p) {
        pmin = o.power_min_W;
        pmax = o.power_max_W;
    } else if (!(pmax > pmin)) {
        pmin -= 1.0;
        pmax += 1.0;
    }
    rep->omega_fd_max_radps = wmax;
    rep->power_min_W = pmin;
    rep->power_max_W = pmax;

    /* 2. the fine grid: median of the samples of each cell */
    int fnx = o.fine_nx, fny = o.fine_ny, ncell = fnx * fny;
    size_t *start = calloc((size_t)ncell + 1, sizeof *start);
    size_t *fillp = calloc((size_t)ncell, sizeof *fillp);
    double *vals = malloc(rep->n_used * sizeof *vals);
    double *fv = malloc((size_t)ncell * sizeof *fv);
    double *ff = malloc((size_t)ncell * sizeof *ff);
    unsigned char *fh = calloc((size_t)ncell, 1);
    int *cell = malloc(n * sizeof *cell);
    double *tmp = NULL;
    if (!start || !fillp || !vals || !fv || !ff || !fh || !cell) {
        rc = lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
        goto done_grid;
    }
    for (size_t i = 0; i < n; i++) {
        if (!use[i])
            continue;
        int c = cell_of(w_fd[i], 0.0, wmax, fnx) * fny +
                cell_of(p_r[i], pmin, pmax, fny);
        cell[i] = c;
        start[c + 1]++;
    }
    for (int c = 0; c < ncell; c++)
        start[c + 1] += start[c];
    for (size_t i = 0; i < n; i++)
        if (use[i]) {
            int c = cell[i];
            vals[start[c] + fillp[c]++] = tau[i];
        }
    rep->fine_cells = (size_t)ncell;
    for (int c = 0; c < ncell; c++) {
        size_t k = start[c + 1] - start[c];
        fv[c] = k ? lev_sort_median(vals + start[c], k) : 0.0;
        fh[c] = k > 0;
        rep->fine_cells_data += k > 0;
    }
    fill_nearest(fv, fh, ff, fnx, fny);

    /* 3. each map node: median of the fine cells nearest to it */
    int nx = o.nx, ny = o.ny;
    tmp = malloc((size_t)ncell * sizeof *tmp);
    if (!tmp) {
        rc = lev_fail(err, LEV_E_NOMEM, "", 0, "", "out of memory");
        goto done_grid;
    }
    lev_table2 *t = map_out;
    memset(t, 0, sizeof *t);
    t->nx = nx;
    t->ny = ny;
    for (int a = 0; a < nx; a++)
        t->x[a] = wmax * a / (nx - 1);
    for (int b = 0; b < ny; b++)
        t->y[b] = pmin + (pmax - pmin) * b / (ny - 1);
    rep->cells = (size_t)nx * (size_t)ny;
    for (int a = 0; a < nx; a++)
        for (int b = 0; b < ny; b++) {
            size_t k = 0, kf = 0;
            for (int pass = 0; pass < 2 && k == 0; pass++) {
                for (int ix = 0; ix < fnx; ix++) {
                    if (node_of(ix, fnx, nx) != a)
                        continue;
                    for (int iy = 0; iy < fny; iy++) {
                        if (node_of(iy, fny, ny) != b)
                            continue;
                        int c = ix * fny + iy;
                        if (pass == 0 && fh[c])
                            tmp[k++] = fv[c];
                        else if (pass == 1)
                            tmp[k++] = ff[c];
                    }
                }
                if (pass == 0)
                    kf = k;
            }
            double r;
            if (k > 0) {
                r = lev_sort_median(tmp, k);
            } else { /* a node with no fine cell: the cell holding it */
                int c = cell_of(t->x[a], 0.0, wmax, fnx) * fny +
                        cell_of(t->y[b], pmin, pmax, fny);
                r = ff[c];
            }
            double s = snap_ratio(v, r);
            if (fabs(s - r) > 1e-9)
                rep->n_snap_changed++;
            t->z[a * ny + b] = s;
            if (has_data)
                has_data[a * ny + b] = (unsigned char)(kf > 0);
            rep->cells_data += kf > 0;
        }
    rc = LEV_OK;

done_grid:
    free(tmp);
    free(start);
    free(fillp);
    free(vals);
    free(fv);
    free(ff);
    free(fh);
    free(cell);
done_samples:
    free(w_fd);
    free(p_r);
    free(tau);
    free(use);
    return rc;
}

int lev_cvt_compare_maps(const lev_vehicle *truth, const lev_table2 *id,
                         const unsigned char *has_data, lev_cvt_compare *out,
                         lev_error *err)
{
    if (out)
        memset(out, 0, sizeof *out);
    if (!truth || !id || !out)
        return lev_fail(err, LEV_E_INVALID, "", 0, "",
                        "lev_cvt_compare_maps: vehicle, map and result are "
                        "needed");
    int rc = check_gearbox(truth, err);
    if (rc)
        return rc;
    rc = lev_table2_check(id, "identified map", err);
    if (rc)
        return rc;
    double step = (truth->ratio_max - truth->ratio_min) /
                  (truth->ratio_count - 1);
    out->ratio_step = step;
    double sum = 0.0;
    for (int i = 0; i < id->nx; i++)
        for (int j = 0; j < id->ny; j++) {
            double tr = snap_ratio(
                truth, lev_table2_eval(&truth->cvt_map, id->x[i], id->y[j],
                                       NULL));
            double d = fabs(id->z[i * id->ny + j] - tr);
            int in = d <= step * (1.0 + 1e-9), ex = d <= 1e-9 * step;
            int data = !has_data || has_data[i * id->ny + j];
            out->cells++;
            out->within_step += (size_t)in;
            out->exact += (size_t)ex;
            if (data) {
                out->cells_data++;
                out->within_step_data += (size_t)in;
                out->exact_data += (size_t)ex;
                sum += d;
                if (d > out->max_abs_diff)
                    out->max_abs_diff = d;
            }
        }
    out->mean_abs_diff = out->cells_data ? sum / (double)out->cells_data : 0.0;
    return LEV_OK;
}

size_t lev_cvt_map_format_csv(const lev_table2 *map, char *buf, size_t size)
{
    return lev_table2_format_csv(map, "omega_fd_radps\\P_r_W", buf, size);
}
