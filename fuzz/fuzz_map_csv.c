/* Fuzz target: the 2-D map CSV reader (lev_table2_parse_csv, src/map_csv.h),
 * used by gearbox.map_file and motor.eff_file.
 *
 * Guarantees checked on an accepted map: 1 to LEV_TABLE2_MAX nodes on each
 * axis, both strictly increasing, every value finite; written back with
 * lev_table2_format_csv and read again it gives the same doubles bit for
 * bit; with two nodes or more per axis it passes lev_table2_check; it
 * evaluates (lev_table2_eval) to finite values within the range of its
 * nodes, inside and outside its axes.  On a refusal: a
 * known status, a message, and the table untouched. */
#include "fuzz_common.h"
#include "map_csv.h"

static int same_double(double a, double b)
{
    return memcmp(&a, &b, sizeof a) == 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > FUZZ_MAX_INPUT)
        return 0;
    char *text = fuzz_text(data, size);
    static lev_table2 t, back, guard;
    static char buf[1 << 18];

    memset(&t, 0x5A, sizeof t);
    guard = t;
    lev_error err;
    lev_error_clear(&err);
    int st = lev_table2_parse_csv(text, "fuzz-map.csv", &t, &err);
    if (st) {
        fuzz_check_error(st, &err);
        FUZZ_ASSERT(memcmp(&t, &guard, sizeof t) == 0,
                    "a refused map wrote the table");
        free(text);
        return 0;
    }
    FUZZ_ASSERT(t.nx >= 1 && t.nx <= LEV_TABLE2_MAX, "nx");
    FUZZ_ASSERT(t.ny >= 1 && t.ny <= LEV_TABLE2_MAX, "ny");
    for (int i = 0; i < t.nx; i++)
        FUZZ_ASSERT(isfinite(t.x[i]) && (i == 0 || t.x[i] > t.x[i - 1]),
                    "x axis");
    for (int j = 0; j < t.ny; j++)
        FUZZ_ASSERT(isfinite(t.y[j]) && (j == 0 || t.y[j] > t.y[j - 1]),
                    "y axis");
    for (int k = 0; k < t.nx * t.ny; k++)
        FUZZ_ASSERT(isfinite(t.z[k]), "z value");

    size_t n = lev_table2_format_csv(&t, "label", buf, sizeof buf);
    FUZZ_ASSERT(n < sizeof buf, "map text longer than the buffer");
    st = lev_table2_parse_csv(buf, "written.csv", &back, &err);
    FUZZ_ASSERT(st == LEV_OK, err.message);
    FUZZ_ASSERT(back.nx == t.nx && back.ny == t.ny, "shape changed");
    for (int i = 0; i < t.nx; i++)
        FUZZ_ASSERT(same_double(back.x[i], t.x[i]), "x changed");
    for (int j = 0; j < t.ny; j++)
        FUZZ_ASSERT(same_double(back.y[j], t.y[j]), "y changed");
    for (int k = 0; k < t.nx * t.ny; k++)
        FUZZ_ASSERT(same_double(back.z[k], t.z[k]), "z changed");

    if (t.nx >= 2 && t.ny >= 2) {
        st = lev_table2_check(&t, "map", &err);
        FUZZ_ASSERT(st == LEV_OK, err.message);
    }
    {
        const double fx[] = {-1.0, 0.0, 0.3, 0.5, 1.0, 2.0};
        for (size_t a = 0; a < sizeof fx / sizeof *fx; a++) {
            for (size_t b = 0; b < sizeof fx / sizeof *fx; b++) {
                double x = t.x[0] + fx[a] * (t.x[t.nx - 1] - t.x[0]);
                double y = t.y[0] + fx[b] * (t.y[t.ny - 1] - t.y[0]);
                if (!isfinite(x) || !isfinite(y))
                    continue; /* the axis span itself overflows */
                int outside = 0;
                double z = lev_table2_eval(&t, x, y, &outside);
                double zmin = INFINITY, zmax = -INFINITY;
                for (int k = 0; k < t.nx * t.ny; k++) {
                    zmin = fmin(zmin, t.z[k]);
                    zmax = fmax(zmax, t.z[k]);
                }
                /* bilinear: within the range of the nodes, to rounding
                 * relative to the largest node (a + f (b - a) loses a
                 * small b next to a huge a); finite when the differences
                 * of the node values are */
                double tol = 1e-12 * fmax(fabs(zmin), fabs(zmax));
                if (isfinite(zmax - zmin))
                    FUZZ_ASSERT(isfinite(z) && z >= zmin - tol &&
                                    z <= zmax + tol,
                                "map value outside its nodes");
            }
        }
    }
    free(text);
    return 0;
}
