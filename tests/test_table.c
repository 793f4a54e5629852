/* Lookup tables: values at the nodes, between nodes, outside the axes, and
 * the rejection of bad axes. */
#include "check.h"
#include "levsim/levsim.h"

static void table1(void)
{
    lev_table1 t = {.n = 3, .x = {0.0, 1.0, 3.0}, .y = {10.0, 20.0, 0.0}};
    int out = -1;
    CHECK(lev_table1_check(&t, "t", NULL) == LEV_OK);
    /* at the nodes */
    CHECK_NEAR(lev_table1_eval(&t, 0.0, &out), 10.0, 0.0);
    CHECK_INT(out, 0);
    CHECK_NEAR(lev_table1_eval(&t, 1.0, &out), 20.0, 0.0);
    CHECK_NEAR(lev_table1_eval(&t, 3.0, &out), 0.0, 0.0);
    CHECK_INT(out, 0);
    /* between: hand-computed linear interpolation */
    CHECK_NEAR(lev_table1_eval(&t, 0.25, NULL), 12.5, 1e-12);
    CHECK_NEAR(lev_table1_eval(&t, 2.5, NULL), 5.0, 1e-12);
    /* outside: held at the end values and reported */
    CHECK_NEAR(lev_table1_eval(&t, -5.0, &out), 10.0, 0.0);
    CHECK_INT(out, 1);
    CHECK_NEAR(lev_table1_eval(&t, 7.0, &out), 0.0, 0.0);
    CHECK_INT(out, 1);
}

static void table2(void)
{
    static lev_table2 t; /* large: keep off the stack */
    t.nx = 2;
    t.ny = 3;
    t.x[0] = 0.0;
    t.x[1] = 2.0;
    t.y[0] = 0.0;
    t.y[1] = 1.0;
    t.y[2] = 2.0;
    /* z = x + 10 y (bilinear interpolation is exact for it) */
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 3; j++)
            t.z[i * 3 + j] = t.x[i] + 10.0 * t.y[j];
    int out = -1;
    CHECK(lev_table2_check(&t, "t", NULL) == LEV_OK);
    CHECK_NEAR(lev_table2_eval(&t, 2.0, 1.0, &out), 12.0, 0.0);
    CHECK_INT(out, 0);
    CHECK_NEAR(lev_table2_eval(&t, 0.5, 1.5, &out), 15.5, 1e-12);
    CHECK_NEAR(lev_table2_eval(&t, 1.0, 0.25, NULL), 3.5, 1e-12);
    /* x y term: z = x*y at the corners, bilinear gives x*y inside too */
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 3; j++)
            t.z[i * 3 + j] = t.x[i] * t.y[j];
    CHECK_NEAR(lev_table2_eval(&t, 1.5, 0.5, NULL), 0.75, 1e-12);
    /* outside: clamped per axis */
    CHECK_NEAR(lev_table2_eval(&t, 5.0, 1.0, &out), 2.0, 1e-12);
    CHECK_INT(out, 1);
    CHECK_NEAR(lev_table2_eval(&t, -1.0, -1.0, &out), 0.0, 1e-12);
    CHECK_INT(out, 1);
}

static void bad_axes(void)
{
    lev_error err;
    lev_table1 t = {.n = 3, .x = {0.0, 1.0, 1.0}, .y = {1, 2, 3}};
    CHECK_INT(lev_table1_check(&t, "battery.ocv_V", &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "battery.ocv_V");
    CHECK_CONTAINS(err.message, "strictly increasing");
    CHECK_CONTAINS(err.message, "point 3");
    t.x[2] = 0.5;
    CHECK_INT(lev_table1_check(&t, "m", &err), LEV_E_INVALID);
    t.x[2] = 2.0;
    t.y[1] = NAN;
    CHECK_INT(lev_table1_check(&t, "m", &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "not a finite number");
    t.n = 1;
    CHECK_INT(lev_table1_check(&t, "m", &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "2 to");
    static lev_table2 u;
    u.nx = 2;
    u.ny = 2;
    u.x[0] = 0;
    u.x[1] = 1;
    u.y[0] = 3;
    u.y[1] = 2;
    CHECK_INT(lev_table2_check(&u, "gearbox.map_ratio", &err), LEV_E_INVALID);
    CHECK_CONTAINS(err.message, "gearbox.map_ratio.y");
}

int main(void)
{
    table1();
    table2();
    bad_axes();
    return CHECK_DONE();
}
