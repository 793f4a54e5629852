/* Private to the vehicle-file reader, what its three parts share:
 *
 *   vehicle_toml.c  the TOML reading: the lexer (line ends, blanks and
 *                   comments, strings, numbers, arrays, maps, values)
 *                   and the statements (section headers, base, keys):
 *                   text -> sections, keys and values;
 *   vehicle_keys.c  the schema: the key table (section, type, unit
 *                   conversion, range), sections and keys by name
 *                   ("did you mean"), and the keys by name of the API
 *                   (numbers set and read without text, the key list,
 *                   the range check of a vehicle);
 *   vehicle_file.c  the parse state, errors and notes, the values into
 *                   the vehicle, the conflicts, derived values, tables
 *                   and checks after the last key, and the public entry
 *                   points.
 *
 * Internal. */
#ifndef LEVSIM_VEHICLE_PARSE_H
#define LEVSIM_VEHICLE_PARSE_H

#include "internal.h"

#include <stddef.h>

#define PI 3.14159265358979323846
/* the same expressions as vehicle.c, so that a file giving the thesis values
 * reproduces the default bit for bit */
#define RPM_TO_RADPS (PI / 30.0)
#define KMH_PER_MPS 3.6
#define DEG_TO_RAD (PI / 180.0)

#define MAX_STR 256
#define MAX_CELLS (LEV_TABLE2_MAX * LEV_TABLE2_MAX)

/* ------------------------------------------------------------------ */
/* Keys (the table is vehicle_keys.c)                                   */
/* ------------------------------------------------------------------ */

enum section {
    S_VEHICLE, S_ENVIRONMENT, S_DRIVELINE, S_GEARBOX, S_MOTOR, S_INVERTER,
    S_AUX, S_BATTERY, S_THERMAL, S_MODEL, S_BRAKE, S_COUNT
};

/* The sections' names, by enum section. */
extern const char *const vt_section_names[S_COUNT];

enum key_id {
    /* [vehicle] */
    K_NAME, K_MASS, K_MASS_BODY, K_MASS_PT, K_MASS_DRIVER, K_CAT,
    K_WHEEL_INERTIA, K_AXLE_SHARE, K_ROLL, K_RD, K_TYRE, K_TYRE_FACTOR,
    K_AREA, K_WIDTH, K_HEIGHT, K_CLEARANCE, K_TYRE_WIDTH, K_CX, K_VMAX_KMH,
    K_VMAX_MPS, K_LENGTH, K_ROAD_LOAD, K_ROAD_A, K_ROAD_B, K_ROAD_C,
    K_ROAD_B_KMH, K_ROAD_C_KMH2,
    /* [environment] */
    K_RHO, K_G, K_GRADE_PCT, K_GRADE_DEG, K_GRADE_RAD, K_RHO_AMBIENT,
    K_PRESSURE,
    /* [driveline] */
    K_FD_RATIO, K_FD_EFF,
    /* [gearbox] */
    K_GB_TYPE, K_GB_RATIO, K_GB_RMIN, K_GB_RMAX, K_GB_COUNT, K_MAP_SPEED,
    K_MAP_POWER, K_MAP_RATIO, K_MAP_FILE, K_GB_EFF_RATIO, K_GB_EFF,
    /* [motor] */
    K_M_PEAK_P, K_M_RATED_P, K_M_PEAK_T, K_M_MAX_RPM, K_M_MAX_RADPS,
    K_M_INERTIA, K_M_CURVE_W, K_M_CURVE_T, K_M_EFF_T, K_M_EFF_W, K_M_EFF,
    K_M_EFF_FILE, K_M_DERATE, K_M_DERATE_AFTER, K_M_DERATE_REC, K_M_CAP,
    K_M_LOSS_MODEL, K_M_LOSS_CU, K_M_LOSS_T, K_M_LOSS_FE, K_M_LOSS_W, K_M_LOSS_0,
    /* [inverter], [aux] */
    K_INV_EFF, K_AUX_P, K_AUX_DC, K_AUX_ADDS, K_AUX_DRIVING,
    /* [battery] */
    K_CAP, K_UNITS, K_UNIT_OCV, K_UNIT_R, K_UNIT_MASS, K_SOC_OCV, K_OCV,
    K_SOC_R, K_R, K_SOC_MIN, K_SOC_MAX, K_CHG_SOC, K_CHG_P,
    /* [thermal] */
    K_TH_ENABLED, K_TH_AMBIENT, K_TH_TEMP, K_TH_OCV_SHIFT, K_TH_R_FACTOR,
    K_TH_CAP_FACTOR, K_TH_MAP_SOC, K_TH_MAP_TEMP, K_TH_OCV, K_TH_R,
    K_TH_PEUKERT_K, K_TH_PEUKERT_H, K_TH_PEUKERT_A, K_TH_MASS, K_TH_CP,
    K_TH_UA, K_TH_UA_CABIN, K_TH_COMFORT, K_TH_DEADBAND, K_TH_HEAT,
    K_TH_HEAT_MAX, K_TH_COOL, K_TH_COOL_MAX, K_TH_CHG_TEMP, K_TH_CHG_FACTOR,
    /* [model] */
    K_SPEED_POINT,
    /* [brake] */
    K_BR_STRATEGY, K_BR_SHARE, K_BR_DECEL, K_BR_FADE0_KMH, K_BR_FADE1_KMH,
    K_BR_FADE0_MPS, K_BR_FADE1_MPS,
    K_COUNT
};

enum value_type { T_NUM, T_INT, T_STR, T_ARR1, T_ARR2 };

enum action {
    A_FIELD,   /* double at off, after conv                       */
    A_INT,     /* int at off                                      */
    A_LOCAL,   /* an input only: kept in ctx->num, used at finish */
    A_NAME, A_GEARBOX, A_DERATE, A_TYRE, A_SPEED_POINT, A_BRAKE, A_LOSS_MODEL,
    A_ABC,     /* a coast-down coefficient: A_FIELD, and switches to A+Bv+Cv^2 */
    A_ROAD_LOAD,
    A_T1X, A_T1Y,           /* axis / values of 1-D table `tab`   */
    A_T2X, A_T2Y, A_T2Z,    /* axes / values of 2-D table `tab`   */
    A_T2FILE,               /* 2-D table `tab` from a CSV file    */
    A_TEMP_AXIS             /* thermal.temp_C: the axis of every 1-D
                               temperature table given with it    */
};

enum conversion { C_NONE, C_KMH, C_RPM, C_PCT, C_DEG, C_PER_KMH, C_PER_KMH2 };

/* The temperature tables of [thermal] come after the others: the three
 * 1-D tables share one axis key (temp_C), the two maps one pair of axis
 * keys (map_soc, map_temp_C) and have no map file. */
enum table1 {
    T1_GEAR_EFF, T1_MOTOR_PEAK, T1_OCV, T1_R, T1_CHARGE, T1_CHARGE_FACTOR,
    T1_OCV_SHIFT, T1_R_FACTOR, T1_CAP_FACTOR, T1_COUNT
};
enum table2 {
    T2_CVT, T2_MOTOR_EFF,
    T2_WITH_FILE,            /* the maps before it may come from a file */
    T2_OCV_T = T2_WITH_FILE, T2_R_T, T2_COUNT
};

/* range flags: the value must lie in lo..hi, ends open or closed */
#define R_LO 1u
#define R_LO_OPEN 2u
#define R_HI 4u
#define R_HI_OPEN 8u
#define R_AXIS 16u /* strictly increasing */

typedef struct key_spec {
    unsigned char sect, type, act, conv, tab;
    const char *key;
    size_t off;
    double lo, hi;
    unsigned flags;
} key_spec;

/* The key table: every key of a vehicle file, by enum key_id. */
extern const key_spec vt_keys[K_COUNT];

/* ------------------------------------------------------------------ */
/* Parse state                                                          */
/* ------------------------------------------------------------------ */

enum value_kind { V_NUM, V_STR, V_BOOL, V_WORD, V_ARR1, V_ARR2 };

/* The value of the statement being read.  Arrays keep the line of every
 * element so that a range error points at the element. */
typedef struct value {
    int kind;
    double num;
    char str[MAX_STR];
    int n;             /* elements of a 1-D array      */
    int rows, cols;    /* shape of a 2-D array         */
    double d[MAX_CELLS];
    int dline[MAX_CELLS];
    int rline[LEV_TABLE2_MAX];
    double rowbuf[LEV_TABLE2_MAX];
    int rowline[LEV_TABLE2_MAX];
} value;

typedef struct ctx {
    const char *file;     /* for messages                         */
    const char *dir;      /* map files are relative to it         */
    int set_mode;         /* lev_vehicle_set: lines reported as 0 */
    int base_line;        /* line of `base = "NAME"`, 0: none      */
    int base_thesis;      /* the base named is a thesis preset    */
    lev_error *err;
    const lev_vehicle *base;
    lev_vehicle_derived *der;
    lev_vehicle work;     /* the result being built               */
    lev_vehicle defbase;  /* base when the caller gives none      */

    int given[K_COUNT];
    int line[K_COUNT];
    double num[K_COUNT];
    int section_line[S_COUNT];

    double tyre_w, tyre_aspect, tyre_rim; /* parsed tyre code        */
    char tyre[MAX_STR];

    /* table parts as given, combined with the current tables at finish */
    lev_table1 t1[T1_COUNT];
    int t1_nx[T1_COUNT], t1_ny[T1_COUNT];
    lev_table2 t2[T2_COUNT];
    int t2_nx[T2_COUNT], t2_ny[T2_COUNT], t2_rows[T2_COUNT],
        t2_cols[T2_COUNT], t2_file[T2_COUNT];
    lev_table2 tmp2;

    /* lexer */
    const char *p;
    int lineno;
    value val;
} ctx;

/* ------------------------------------------------------------------ */
/* Functions shared by the three files                                  */
/* ------------------------------------------------------------------ */

/* vehicle_file.c */

/* "file:line: field: text" into c->err (line 0 with --set); status. */
int vt_fail_at(ctx *c, int status, int line, const char *field,
               const char *fmt, ...) LEV_PRINTF(5, 6);
/* Checks and stores the value just read, c->val, for `key` on `line`. */
int vt_apply(ctx *c, int key, int line);

/* vehicle_toml.c */

/* Skips the blanks (spaces, tabs) at c->p. */
void vt_skip_blank(ctx *c);
/* Reads the value at c->p for `key` into c->val (raw_strings: --set). */
int vt_read_value(ctx *c, int key, int raw_strings);
/* Reads the whole text, statement by statement, applying every key. */
int vt_parse_statements(ctx *c, const char *text);

/* vehicle_keys.c */

/* "section.key" of `key`, for messages. */
void vt_key_field(int key, char *buf, size_t size);
/* What a value of type T_* is, for messages ("a whole number"). */
const char *vt_type_name(int type);
/* 1 when x lies in the range of the key k. */
int vt_in_range(const key_spec *k, double x);
/* The range of the key k in words ("in [0, 1]", "> 0", "finite"). */
void vt_range_text(const key_spec *k, char *buf, size_t size);
/* x from the unit of the file (enum conversion) to SI. */
double vt_convert(int conv, double x);
/* The section named `name`, or -1. */
int vt_find_section(const char *name);
/* The key `name` of the section `sect`, or -1. */
int vt_find_key(int sect, const char *name);
/* Fails for a key [sect] does not have: where it belongs, or the nearest. */
int vt_unknown_key(ctx *c, int line, int sect, const char *name);
/* Fails for a section that does not exist: the nearest, or the list. */
int vt_unknown_section(ctx *c, int line, const char *name);

#endif
