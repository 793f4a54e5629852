/*
 * levsim logs: road-test logs turned into speed profiles, the filters of the
 * thesis's section 4.1.1, and the CVT map identified from a log (section
 * 2.2.1).  docs/logs.md explains every rule with its default.
 *
 * The pipeline:
 *
 *   lev_log_parse      CSV text + column mapping -> lev_log (SI units)
 *   lev_log_clean      time order, gaps, impossible values -> lev_log and
 *                      a report listing every action with its file line
 *   lev_log_gps_compare  speed from GPS fixes (haversine) vs the sensor
 *   lev_log_resample   one segment onto the simulation step
 *   lev_filter_*       moving average, Hampel, Savitzky-Golay
 *   lev_cvt_identify   tau_g = omega_m / omega_fd classified over
 *                      (omega_fd, P_r), filled, reduced, snapped
 *
 * Conventions are those of levsim.h: SI units inside with the unit in the
 * name (latitude and longitude stay in degrees, named _deg), status codes
 * with a lev_error naming file, line and field, no global state, no
 * printing.  Whatever a function allocates into a struct the caller owns and
 * releases with the matching _free; every _free is safe on a zeroed struct.
 */
#ifndef LEVSIM_LOG_H
#define LEVSIM_LOG_H

#include "levsim/levsim.h"

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__)
#pragma GCC visibility push(default)
#endif

/* ------------------------------------------------------------------ */
/* Column mapping                                                       */
/* ------------------------------------------------------------------ */

/* The quantities a log may carry. */
typedef enum lev_log_qty {
    LEV_LOG_TIME = 0,    /* s                                     (required) */
    LEV_LOG_SPEED,       /* vehicle speed sensor, m/s             (required) */
    LEV_LOG_LAT,         /* GPS latitude, deg                                */
    LEV_LOG_LON,         /* GPS longitude, deg                               */
    LEV_LOG_ALT,         /* altitude or elevation, m                         */
    LEV_LOG_MOTOR,       /* motor speed, rad/s                               */
    LEV_LOG_SOC,         /* state of charge, fraction                        */
    LEV_LOG_CURRENT,     /* battery current, A, > 0 discharging              */
    LEV_LOG_VOLTAGE,     /* battery voltage, V                               */
    LEV_LOG_AMBIENT,     /* ambient (outside air) temperature, °C; values
                            beyond -60 .. 80 °C are refused with the line   */
    LEV_LOG_AUX,         /* auxiliary (low-voltage, climate) electric power,
                            W; negative values are refused with the line    */
    LEV_LOG_MASS,        /* the vehicle's mass on the trip (with its payload),
                            kg; 10 .. 1e5, else refused with the line       */
    LEV_LOG_LIMIT,       /* the posted speed limit where the vehicle is, m/s
                            (eco-driving keeps to it); 0: none known; a
                            negative one is refused with the line          */
    LEV_LOG_QTY_COUNT
} lev_log_qty;

/* Units a log column may be written in; each quantity accepts some. */
typedef enum lev_log_unit {
    LEV_UNIT_AUTO = 0,   /* from the column name's suffix (_kmh, _rpm, ...) */
    LEV_UNIT_S,          /* time: seconds                                    */
    LEV_UNIT_MS,         /* time: milliseconds                               */
    LEV_UNIT_KMH,        /* speed: km/h                                      */
    LEV_UNIT_MPS,        /* speed: m/s                                       */
    LEV_UNIT_DEG,        /* latitude, longitude: degrees                     */
    LEV_UNIT_M,          /* altitude: metres                                 */
    LEV_UNIT_RPM,        /* motor speed: revolutions per minute              */
    LEV_UNIT_RADPS,      /* motor speed: rad/s                               */
    LEV_UNIT_PCT,        /* SOC: percent                                     */
    LEV_UNIT_FRACTION,   /* SOC: fraction 0..1                               */
    LEV_UNIT_A,          /* current: A, discharge positive (levsim's sign)   */
    LEV_UNIT_A_NEG,      /* current: A, discharge negative (the log's sign)  */
    LEV_UNIT_V,          /* voltage: volts                                   */
    LEV_UNIT_C,          /* temperature: degrees Celsius                     */
    LEV_UNIT_W,          /* power: watts                                     */
    LEV_UNIT_KW,         /* power: kilowatts                                 */
    LEV_UNIT_KG,         /* mass: kilograms                                  */
    LEV_UNIT_COUNT
} lev_log_unit;

#define LEV_LOG_NAME_MAX 64

/* Which column holds each quantity.  A quantity not set explicitly is
 * looked for under levsim's standard names (docs/logs.md: time_s, speed_kmh,
 * speed_mps, lat_deg, lon_deg, alt_m, elevation_m, motor_rpm, soc_pct, ...);
 * "none" as the column switches a quantity off. */
typedef struct lev_log_mapping {
    char column[LEV_LOG_QTY_COUNT][LEV_LOG_NAME_MAX];
    int unit[LEV_LOG_QTY_COUNT];   /* lev_log_unit                          */
    int given[LEV_LOG_QTY_COUNT];  /* 1: set explicitly (maybe to none)     */
} lev_log_mapping;

/* An empty mapping: every quantity found under the standard names. */
void lev_log_mapping_init(lev_log_mapping *m);

/* Applies one "quantity=column[:unit]" assignment, e.g. "speed=v:kmh",
 * "current=batt_current_A:-A", "alt=none".  `file` and `line` name the
 * source in messages ("--column" and 0 for a command-line option).
 * Unknown quantities and units, and units that do not fit the quantity,
 * are rejected (LEV_E_UNKNOWN, LEV_E_INVALID). */
int lev_log_mapping_set(lev_log_mapping *m, const char *assignment,
                        const char *file, int line, lev_error *err);

/* A mapping file: one assignment per line as lev_log_mapping_set; blank
 * lines and lines starting with '#' are skipped.  A quantity given twice is
 * an error naming both lines.  The assignments are added to *m (start from
 * lev_log_mapping_init). */
int lev_log_mapping_parse(const char *text, const char *file,
                          lev_log_mapping *m, lev_error *err);
int lev_log_mapping_load(const char *path, lev_log_mapping *m,
                         lev_error *err);

/* Names: "time", "speed", ... and "s", "kmh", ... (NULL when out of range). */
const char *lev_log_qty_name(int qty);
const char *lev_log_unit_name(int unit);

/* ------------------------------------------------------------------ */
/* A log                                                                */
/* ------------------------------------------------------------------ */

/* The rows of a log in SI units.  q[k] holds quantity k for every row, or
 * is NULL when the log does not carry it; q[LEV_LOG_TIME] is always there.
 * Segments: rows seg_start[s] .. seg_start[s+1]-1 form segment s (one
 * segment unless lev_log_clean split the log at its gaps). */
/* The most negative logged auxiliary power taken as a sensor's offset
 * around zero (and set to 0, counted), W; below it a row is refused. */
#define LEV_LOG_AUX_OFFSET_W 50.0

/* The most empty fields in a row that a log's column may have and still be
 * bridged (lev_log.empty_bridged). */
#define LEV_LOG_EMPTY_BRIDGE_MAX 5

typedef struct lev_log {
    char name[LEV_LOG_NAME_MAX];   /* file stem                            */
    char file[256];                /* source, for messages                 */
    size_t n;                      /* rows                                 */
    double *q[LEV_LOG_QTY_COUNT];  /* n values each, or NULL               */
    int *line;                     /* file line of each row                */
    unsigned *flags;               /* 1 << lev_clean_kind bits of each row,
                                      set by lev_log_clean                 */
    size_t nseg;
    size_t *seg_start;             /* nseg + 1 entries                     */
    /* where each quantity came from ("" when absent) */
    char column[LEV_LOG_QTY_COUNT][LEV_LOG_NAME_MAX];
    int unit[LEV_LOG_QTY_COUNT];
    int header_line;               /* file line of the header              */
    /* empty fields in mapped columns (time excepted, which must be full):
     * up to LEV_LOG_EMPTY_BRIDGE_MAX in a row between two values are
     * bridged linearly in time and counted; a longer run, or one at the
     * start or end, drops the quantity from the log (its column stays
     * named) and keeps the run's first line, so that what needs it can
     * say where; speed cannot be dropped: the log is refused */
    size_t empty_bridged[LEV_LOG_QTY_COUNT];
    int empty_line[LEV_LOG_QTY_COUNT];  /* first bridged field's line, or
                                           the dropping run's first line */
    int empty_dropped[LEV_LOG_QTY_COUNT];
    int ncols;                     /* columns in the file                  */
    char unused[512];              /* columns not mapped, comma-separated  */
} lev_log;

/* Parses a CSV log: a header row, then one row per sample.  Fields are
 * separated by ',', may be double-quoted; columns that are not mapped may
 * hold anything (text, dates).  Mapped columns must hold finite numbers or
 * be empty (short runs bridged, long ones drop the quantity: see
 * lev_log.empty_bridged; the time column must be full).
 * Errors name the file, line and column: a mapped column missing from the
 * header (the header's columns are listed), text or an empty field in a
 * mapped column, NaN or infinity, a row with another number of fields, an
 * empty file, fewer than 2 rows.  Time order is not checked here (that is
 * lev_log_clean's job, which reports what it does about it).  `mapping`
 * NULL: the standard names. */
int lev_log_parse(const char *text, const char *file,
                  const lev_log_mapping *mapping, lev_log *out,
                  lev_error *err);

/* Reads a file (lev_read_file) and parses it. */
int lev_log_load(const char *path, const lev_log_mapping *mapping,
                 lev_log *out, lev_error *err);

/* Allocates a log of n rows carrying time plus the quantities whose bit
 * (1 << qty) is set in `qty_mask`; values zero, lines 1..n, one segment. */
int lev_log_alloc(lev_log *log, size_t n, unsigned qty_mask, lev_error *err);

void lev_log_free(lev_log *log);

/* ------------------------------------------------------------------ */
/* Cleaning                                                             */
/* ------------------------------------------------------------------ */

/* What cleaning found and did; each kind is one flag bit (1 << kind). */
typedef enum lev_clean_kind {
    LEV_CLEAN_DUPLICATE = 0, /* same time stamp as the row before: dropped  */
    LEV_CLEAN_BACKWARD,      /* time before the row before: dropped         */
    LEV_CLEAN_GAP,           /* interval > gap threshold: bridged or split  */
    LEV_CLEAN_IRREGULAR,     /* interval off the median by > 1 %: resampled */
    LEV_CLEAN_SHORT_SEGMENT, /* split segment of one row: dropped           */
    LEV_CLEAN_NEG_SPEED,     /* negative speed: set to 0                    */
    LEV_CLEAN_SPEED_HIGH,    /* speed above the plausible maximum: flagged  */
    LEV_CLEAN_ACCEL,         /* speed rise beyond accel_max: flagged        */
    LEV_CLEAN_DECEL,         /* speed drop beyond decel_max: flagged        */
    LEV_CLEAN_GPS_GLITCH,    /* GPS fix impossible to reach: not used       */
    LEV_CLEAN_ALT_GLITCH,    /* altitude jump: replaced by interpolation    */
    LEV_CLEAN_SOC_RANGE,     /* SOC outside 0..1: flagged                   */
    LEV_CLEAN_AUX_NEGATIVE,  /* logged aux power slightly below 0 (a sensor
                                offset, at most LEV_LOG_AUX_OFFSET_W): set
                                to 0; below that the log is refused        */
    LEV_CLEAN_KIND_COUNT
} lev_clean_kind;

typedef enum lev_gap_mode {
    LEV_GAP_BRIDGE = 0,  /* interpolate across: one trip                    */
    LEV_GAP_SPLIT = 1    /* start a new segment after every gap             */
} lev_gap_mode;

typedef struct lev_clean_options {
    double gap_s;             /* interval above it is a gap; <= 0: twice the
                                 median interval (default 0)               */
    int gap_mode;             /* lev_gap_mode (default bridge)              */
    double accel_max_mps2;    /* default 4: above any L7e's traction        */
    double decel_max_mps2;    /* default 9.81: 1 g, above tyre grip         */
    double speed_max_mps;     /* default 200 km/h                           */
    double gps_speed_max_mps; /* fix farther than this x dt + tol: glitch
                                 (default 250 km/h)                         */
    double gps_tol_m;         /* default 50 m                               */
    double alt_jump_m;        /* altitude glitch: a step that jumps by more
                                 than alt_jump_m, holds its value and
                                 comes back (to less than half the jump)
                                 within                                  */
    double alt_window_s;      /*   alt_window_s (defaults 30 m, 120 s)   */
    int backward_rows_max;    /* more consecutive rows before the last time
                                 stamp than this: the log cannot be used
                                 (default 10)                              */
} lev_clean_options;

void lev_clean_options_default(lev_clean_options *o);

/* One action of the cleaning, on the row of file line `line`.  `before`
 * and `after` are the value concerned (speed in m/s, time in s, altitude in
 * m, interval in s for gaps and irregular steps), NAN when not applicable. */
typedef struct lev_clean_event {
    int kind;          /* lev_clean_kind */
    int line;
    double time_s;
    double before, after;
} lev_clean_event;

typedef struct lev_clean_report {
    size_t rows_read, rows_kept;
    size_t count[LEV_CLEAN_KIND_COUNT];
    double dt_median_s;        /* median interval of the kept rows         */
    double gap_threshold_s;    /* the threshold used                       */
    double gap_total_s;        /* time inside gaps                         */
    double gap_max_s;
    int gap_max_line;          /* line of the row after the longest gap    */
    double gap_distance_m;     /* distance the bridges interpolate         */
    size_t n_segments;
    double duration_s;         /* first to last kept row                   */
    double distance_sensor_m;  /* trapezoid over the kept rows (bridged)   */
    lev_clean_event *events;   /* every action, in file order              */
    size_t n_events;
} lev_clean_report;

/* Cleans `in` into `out` (a new log; `in` is not changed) and fills the
 * report.  Fails, naming the row, when the log cannot be used: time that
 * goes back and stays back for more than backward_rows_max rows, fewer
 * than 2 rows left, a split that leaves no segment of 2 rows. */
int lev_log_clean(const lev_log *in, const lev_clean_options *o,
                  lev_log *out, lev_clean_report *rep, lev_error *err);

void lev_clean_report_free(lev_clean_report *rep);

/* "duplicate time", ... and what was done: "dropped", ... */
const char *lev_clean_kind_name(int kind);
const char *lev_clean_kind_action(int kind, int gap_mode);

/* ------------------------------------------------------------------ */
/* GPS speed vs the speed sensor                                        */
/* ------------------------------------------------------------------ */

/* Great-circle distance [m] on a sphere of radius 6 371 008.8 m. */
double lev_haversine_m(double lat1_deg, double lon1_deg, double lat2_deg,
                       double lon2_deg);

/* A fix is a row whose position differs from the row before and that is
 * not flagged LEV_CLEAN_GPS_GLITCH.  The GPS speed over the interval
 * between two fixes is their haversine distance over their time difference;
 * the sensor is compared over the same intervals. */
typedef struct lev_gps_report {
    size_t n_fixes;
    size_t n_glitches;          /* rows flagged LEV_CLEAN_GPS_GLITCH       */
    double fix_interval_median_s;
    double span_s;              /* first to last fix                        */
    double distance_gps_m;      /* sum of haversine distances over the span */
    double distance_sensor_m;   /* trapezoid of the sensor over the span    */
    double distance_diff_pct;   /* (gps - sensor) / sensor * 100            */
    double rms_interval_mps;    /* time-weighted RMS, GPS mean - sensor mean
                                   speed per fix interval                   */
    double rms_sample_mps;      /* RMS over rows, GPS interval speed - sensor */
    double bias_mps;            /* time-weighted mean of GPS - sensor       */
    double gps_speed_max_mps, sensor_speed_max_mps;
} lev_gps_report;

/* Needs latitude and longitude (LEV_E_INVALID otherwise) and at least two
 * fixes.  gps_speed_mps, when not NULL, receives n values: each row's GPS
 * interval speed (0 before the first and after the last fix).  Segments are
 * compared separately and summed; no interval crosses a split. */
int lev_log_gps_compare(const lev_log *log, double *gps_speed_mps,
                        lev_gps_report *rep, lev_error *err);

/* ------------------------------------------------------------------ */
/* Resampling                                                           */
/* ------------------------------------------------------------------ */

/* Resamples segment `seg` of `in` linearly onto t = t_first + k dt_s (every
 * quantity, the last sample at or before the segment's last row).  out is a
 * new log with one segment; its lines are the file line of the row at or
 * before each sample.  dt_s in (0, 10]. */
int lev_log_resample(const lev_log *in, size_t seg, double dt_s,
                     lev_log *out, lev_error *err);

/* Road grade from the altitude of segment `seg`, over the distance the
 * speed sensor gives: grade_rad[i] = atan((z(s_i + L/2) - z(s_i - L/2)) /
 * L) with z(s) linear between rows and the window clipped at the ends of
 * the segment (0 when less than L/4 of road remains); L = window_m.  A
 * window of some tens of metres turns GPS altitude steps of 1 m into
 * grades a vehicle can drive.  grade_rad receives the segment's rows
 * (seg_start[seg+1] - seg_start[seg] values). */
int lev_log_grade(const lev_log *log, size_t seg, double window_m,
                  double *grade_rad, lev_error *err);

/* Speed of a regular log (from lev_log_resample, dt_s its step) as a drive
 * cycle; grade_rad (NULL: none) is copied as the cycle's grade.  A negative
 * speed, a speed above LEV_CYCLE_SPEED_MAX_MPS (cleaning flags those above
 * its speed_max_mps but keeps them) or a grade beyond +-0.8 rad is
 * LEV_E_INVALID with the row.  A logged ambient temperature becomes the
 * cycle's ambient_C, a logged auxiliary power its aux_W. */
int lev_log_to_cycle(const lev_log *log, double dt_s,
                     const double *grade_rad, lev_cycle *out, lev_error *err);

/* ------------------------------------------------------------------ */
/* Filters (section 4.1.1)                                              */
/* ------------------------------------------------------------------ */

typedef enum lev_filter_kind {
    LEV_FILTER_MA = 0,       /* moving average, trailing (the thesis)      */
    LEV_FILTER_MA_CENTRED,   /* moving average, centred (no lag)           */
    LEV_FILTER_HAMPEL,       /* outliers replaced by the window median     */
    LEV_FILTER_SG            /* Savitzky-Golay                              */
} lev_filter_kind;

typedef struct lev_filter_spec {
    int kind;          /* lev_filter_kind                                   */
    int window;        /* samples; odd for all but the trailing average     */
    int order;         /* Savitzky-Golay polynomial order, < window         */
    double threshold;  /* Hampel: in scaled MAD units (1.4826 MAD)          */
} lev_filter_spec;

#define LEV_FILTER_WINDOW_MAX 1001
#define LEV_SG_ORDER_MAX 10

/* Parses "ma:W", "ma-centred:W", "hampel:W:T", "sg:W:ORDER" and the alias
 * "thesis" (= sg:7:3).  `field` names the option in messages.  Errors: an
 * unknown kind, a missing or non-integer window, an even window where an
 * odd one is needed, an order >= window or > LEV_SG_ORDER_MAX, a threshold
 * that is not a number >= 0. */
int lev_filter_parse(const char *text, const char *field,
                     lev_filter_spec *out, lev_error *err);

/* Checks a spec against a signal of n samples (a window longer than the
 * signal is an error naming `field`). */
int lev_filter_check(const lev_filter_spec *f, size_t n, const char *field,
                     lev_error *err);

/* Writes the spec as lev_filter_parse reads it. */
void lev_filter_format(const lev_filter_spec *f, char *buf, size_t size);

/* Savitzky-Golay weights: h[0..window-1] such that sum h_j x_j is the value
 * at window position `pos` (0 .. window-1; (window-1)/2 is the centre) of
 * the least-squares polynomial of degree `order` through the window. */
int lev_savgol_weights(int window, int order, int pos, double *h,
                       lev_error *err);

/* Applies one filter: x and y hold n samples (y may not alias x).  Edges:
 *  - trailing average: y_i is the mean of x_0..x_i while i < window - 1;
 *  - centred average and Hampel: the window shrinks symmetrically (average)
 *    or is truncated to the samples that exist (Hampel), so that it never
 *    reaches outside the signal;
 *  - Savitzky-Golay: the first and last (window-1)/2 samples take the value
 *    of the polynomial fitted to the first and last full window.
 * n_replaced (may be NULL) counts the samples the Hampel filter replaced
 * (0 for the others); `replaced` (may be NULL) receives n 0/1 marks.
 * Allocates a work area of the window's size. */
int lev_filter_apply(const lev_filter_spec *f, const double *x, size_t n,
                     double *y, size_t *n_replaced, unsigned char *replaced,
                     lev_error *err);

/* What a chain of filters did to a speed profile sampled every dt_s. */
typedef struct lev_filter_report {
    size_t n;
    size_t n_replaced;          /* by Hampel filters in the chain          */
    size_t n_clamped;           /* outputs below 0 set to 0                */
    double rms_change_mps;      /* RMS of filtered - original              */
    double max_change_mps;
    double distance_before_m;   /* sum v_i dt, i >= 1 (as lev_run)         */
    double distance_after_m;
    double accel_max_before_mps2, accel_max_after_mps2; /* backward diff.  */
    double decel_max_before_mps2, decel_max_after_mps2; /* as a positive   */
} lev_filter_report;

/* Applies the filters in order to a speed profile v (n samples, step dt_s)
 * into out, sets outputs below zero to zero (a speed cannot be negative;
 * counted) and fills the report. */
int lev_filter_profile(const lev_filter_spec *chain, int nchain,
                       const double *v_mps, size_t n, double dt_s,
                       double *out_mps, lev_filter_report *rep,
                       lev_error *err);

/* ------------------------------------------------------------------ */
/* CVT map identification (section 2.2.1)                               */
/* ------------------------------------------------------------------ */

typedef struct lev_cvt_id_options {
    int fine_nx, fine_ny;       /* high-resolution grid over (omega_fd, P_r),
                                   default 100 x 100                       */
    int nx, ny;                 /* the map: omega_fd nodes x P_r nodes,
                                   default 20 x 25                         */
    double speed_min_mps;       /* samples below are not used (ratio ill-
                                   defined near standstill), default 5 km/h */
    double omega_fd_max_radps;  /* map axis end; <= 0: the data's maximum  */
    double power_min_W;         /* map axis; both 0: the data's range      */
    double power_max_W;
    double ratio_reject_max;    /* samples with tau_g above: rejected as
                                   impossible; <= 0 (default): 2 x the
                                   vehicle's ratio_max                     */
    double ratio_reject_min;    /* below: rejected; <= 0 (default): the
                                   vehicle's ratio_min / 2                 */
} lev_cvt_id_options;

void lev_cvt_id_options_default(lev_cvt_id_options *o);

typedef struct lev_cvt_id_report {
    size_t n_samples;
    size_t n_low_speed;         /* below speed_min_mps                     */
    size_t n_rejected;          /* tau_g outside the reject bounds         */
    size_t n_above_7;           /* tau_g > 7, the thesis's outliers (used) */
    size_t n_outside;           /* beyond a given axis range: not used     */
    size_t n_used;
    double ratio_sample_min, ratio_sample_max;  /* of the used samples     */
    size_t fine_cells, fine_cells_data;         /* cells, cells with data   */
    size_t cells, cells_data;   /* map nodes, nodes whose region has data  */
    size_t n_snap_changed;      /* map values moved by snapping (> 1e-9)   */
    double omega_fd_max_radps, power_min_W, power_max_W; /* axes used      */
} lev_cvt_id_report;

/* Identifies the CVT map of vehicle v (road load, r_d, tau_fd and the
 * admissible ratios) from n samples at step dt_s: speed_mps (filtered by
 * the caller), motor_radps, grade_rad (NULL: the vehicle's grade).  Per
 * sample: omega_fd = V tau_fd / r_d, tau_g = omega_m / omega_fd, P_r from
 * the road load of docs/model.md at V with a = backward difference (the
 * model's own formula, speed point included).  Samples are classified into
 * the fine grid, each cell taking the median of its samples; empty cells
 * take the nearest cell with data (grid distance); each map node takes the
 * median of the fine cells nearest to it (those with data if any), which
 * keeps outliers from spreading; the values are snapped to the admissible
 * ratios.  map_out receives the map (axes: omega_fd in rad/s from 0, P_r in
 * W).  has_data (NULL or nx * ny bytes) marks the nodes whose region held
 * data.  Errors: no usable sample, grid sizes outside 2..LEV_TABLE2_MAX
 * (map) or 2..1000 (fine), a non-CVT vehicle. */
int lev_cvt_identify(const lev_vehicle *v, const double *speed_mps,
                     const double *motor_radps, const double *grade_rad,
                     size_t n, double dt_s, const lev_cvt_id_options *o,
                     lev_table2 *map_out, unsigned char *has_data,
                     lev_cvt_id_report *rep, lev_error *err);

/* Compares an identified map with a vehicle's own: at every node of `id`,
 * the truth is the vehicle's map there, snapped as the model does. */
typedef struct lev_cvt_compare {
    size_t cells, cells_data;
    size_t within_step, within_step_data;   /* |id - true| <= one step      */
    size_t exact, exact_data;               /* same admissible ratio        */
    double mean_abs_diff, max_abs_diff;     /* over the data nodes          */
    double ratio_step;
} lev_cvt_compare;

int lev_cvt_compare_maps(const lev_vehicle *truth, const lev_table2 *id,
                         const unsigned char *has_data, lev_cvt_compare *out,
                         lev_error *err);

/* Writes a map in the vehicle file's map CSV layout (gearbox.map_file,
 * docs/vehicle-file.md) into buf; returns the length needed (snprintf). */
size_t lev_cvt_map_format_csv(const lev_table2 *map, char *buf, size_t size);

/* ------------------------------------------------------------------ */
/* A log from a simulation (round-trip tests of the identification)     */
/* ------------------------------------------------------------------ */

typedef struct lev_log_synth_options {
    double speed_step_kmh;      /* sensor resolution, default 1 (rounding) */
    double rpm_noise_sd;        /* Gaussian noise on the motor rpm, 20     */
    double outlier_share;       /* share of rows whose rpm is multiplied   */
    double outlier_factor_min;  /*   by a factor drawn in [min, max]:      */
    double outlier_factor_max;  /*   defaults 0.005, 1.6, 2.2              */
    unsigned long long seed;    /* the noise is reproducible from it       */
} lev_log_synth_options;

void lev_log_synth_options_default(lev_log_synth_options *o);

/* Turns n simulated steps into a log as a vehicle would record it: time,
 * the achieved speed quantized to speed_step_kmh, the motor rpm with noise
 * and outliers (never below 0), SOC, battery current and voltage.  The
 * number of outlier rows goes to *n_outliers (may be NULL). */
int lev_log_from_steps(const lev_step *steps, size_t n,
                       const lev_log_synth_options *o, lev_log *out,
                       size_t *n_outliers, lev_error *err);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#ifdef __cplusplus
}
#endif

#endif
