/* Figures of levsim: the figure kinds of `levsim plot` and `levsim report`
 * (plot_figures.c) and the drawing helpers they share (plot.c), on PLplot's
 * C API with its cairo drivers.  Plotting lives in the command only; the
 * library knows nothing of it.  docs/plots.md lists every figure. */
#ifndef LEVSIM_CLI_PLOT_H
#define LEVSIM_CLI_PLOT_H

#include "levsim/levsim.h"
#include "levsim/log.h"
#include "levsim/procedure.h"
#include "levsim/validate.h"

#include <stddef.h>
#include <stdio.h>

/* ---- output formats ---------------------------------------------------- */

enum { PLOT_PNG = 0, PLOT_SVG = 1, PLOT_PDF = 2, PLOT_NFORMATS = 3 };

/* "png", "svg", "pdf". */
const char *plot_format_name(int format);
/* The format named s ("png", ...; case-insensitive), or -1. */
int plot_format_parse(const char *s);
/* The format a file name's extension gives, or -1. */
int plot_format_of_path(const char *path);

/* ---- what a figure is drawn from ---------------------------------------- */

enum {
    PLOT_SRC_RUN = 0,   /* one run of the vehicle on the cycle               */
    PLOT_SRC_RANGE = 1, /* the range test of the vehicle on the cycle        */
    PLOT_SRC_CYCLE = 2, /* the cycle alone                                   */
    PLOT_SRC_LOG = 3,   /* a road-test log (--log FILE)                      */
    PLOT_SRC_TRIP = 4   /* a logged trip simulated and compared with what was
                           measured, as levsim validate does (--log FILE)    */
};

/* The sensitivity figure's grid: every combination of one or two vehicle
 * parameters (the thesis's K_r x aux) simulated on the trip. */
#define PLOT_SENS_PANELS_MAX 6  /* values of the first parameter: panels   */
#define PLOT_SENS_LINES_MAX 4   /* values of the second: lines per panel   */
typedef struct plot_sens {
    int na, nb;                         /* nb = 1 with one parameter        */
    char key_a[96], key_b[96];          /* "" for b with one parameter      */
    double a[PLOT_SENS_PANELS_MAX], b[PLOT_SENS_LINES_MAX];
    size_t n;                           /* samples of the trip             */
    double *soc;                        /* combination k = ia * nb + ib:
                                           soc[k * n + i], fraction        */
    double final_error[PLOT_SENS_PANELS_MAX * PLOT_SENS_LINES_MAX];
    double rms_error[PLOT_SENS_PANELS_MAX * PLOT_SENS_LINES_MAX];
    double reg_rms_error[PLOT_SENS_PANELS_MAX * PLOT_SENS_LINES_MAX];
    int best;                           /* smallest RMS against the
                                           measured SOC's regression       */
} plot_sens;

/* Everything a figure may need; what its source does not need may be NULL. */
typedef struct plot_input {
    const lev_vehicle *veh;
    const lev_cycle *cyc;
    const lev_step *steps;          /* PLOT_SRC_RUN: the run's steps       */
    size_t nsteps;
    const lev_summary *sum;
    const lev_range_cycle *reps;    /* PLOT_SRC_RANGE: every repetition    */
    size_t nreps;
    const lev_range_result *range;
    /* PLOT_SRC_LOG (plot_logs.c) */
    const lev_log *log;             /* the cleaned log, one part (bridged) */
    const lev_log *log_res;         /* the same resampled to log_dt_s      */
    double log_dt_s;
    const double *gps_mps;          /* GPS interval speed of every row of
                                       log, or NULL: gps_why says why      */
    const lev_gps_report *gps;
    const char *gps_why;
    double zoom_t0, zoom_t1;        /* filter figures' close-up, log time;
                                       NAN: chosen from the data           */
    /* PLOT_SRC_TRIP (plot_validate.c): the trip, its validation and the
     * validation's steps (trip->cycle.n of them) */
    const lev_trip *trip;
    const lev_validation *val;
    const lev_step *trip_steps;
    const char *trip_why;           /* why there is no trip, or NULL        */
    const plot_sens *sens;          /* the sensitivity grid, or NULL       */
    double eco_time_budget;         /* the eco figure's budget (> 0)       */
    double soc0;                    /* the run's initial SOC               */
} plot_input;

/* Drawing state of one figure (plot.c). */
typedef struct plot_ctx plot_ctx;

typedef struct plot_kind {
    const char *name;     /* "speed": the KIND of levsim plot, the file stem */
    const char *caption;  /* one line: what the figure shows                */
    const char *thesis;   /* where the reference thesis has it: "figures 3.2,
                             3.9", "section 5.2"                          */
    int source;           /* PLOT_SRC_*                                     */
    int width, height;    /* default size, px (PNG) or pt (SVG, PDF)        */
    /* NULL, or: 0 when the data support the figure, else -1 with why[]
     * saying what is missing */
    int (*check)(const plot_input *in, char *why, size_t nwhy);
    void (*draw)(plot_ctx *c, const plot_input *in);
} plot_kind;

/* The figure kinds, in the order of docs/plots.md and of the report. */
const plot_kind *plot_kinds(size_t *count);
/* The kind called name, or NULL. */
const plot_kind *plot_kind_find(const char *name);

/* Status of plot_figure. */
enum { PLOT_OK = 0, PLOT_E_INPUT = 1, PLOT_E_OUTPUT = 2 };

/* Draws figure k into path (format PLOT_*, width x height px or pt).  The
 * image goes to "<path>.tmp" and is renamed to path once complete.  data,
 * when not NULL, receives the series drawn as CSV rows "series,x,y,z"
 * (without the header: plot_data_header writes it).  Returns PLOT_OK;
 * PLOT_E_INPUT with why[] when the data cannot support the figure;
 * PLOT_E_OUTPUT (after printing the reason) when a file cannot be
 * written. */
int plot_figure(const plot_kind *k, const plot_input *in, const char *path,
                int format, int width, int height, FILE *data, char *why,
                size_t nwhy);

/* Writes the header line of a data file. */
void plot_data_header(FILE *f);

/* Parses "WxH" (each 200 .. 10000); 0 ok, -1 not a size. */
int plot_parse_size(const char *s, int *width, int *height);

/* ---- drawing helpers (used by plot_figures.c) --------------------------- */

/* Series styles: colour, line pattern and marker differ together, so that
 * every series stays apart in greyscale too. */
enum {
    PLOT_S_REF = 0,  /* reference (the cycle): wide light grey, solid      */
    PLOT_S_A,        /* dark blue, solid                                   */
    PLOT_S_B,        /* vermillion, long dashes                            */
    PLOT_S_C,        /* bluish green, dash-dot                             */
    PLOT_S_D,        /* reddish purple, short dashes                       */
    PLOT_S_ENVELOPE, /* black, solid (limits drawn over maps)              */
    PLOT_S_ENVELOPE2,/* black, long dashes                                 */
    PLOT_NSTYLES
};

/* Markers for point series. */
enum { PLOT_M_DOT = 0, PLOT_M_CIRCLE, PLOT_M_TRIANGLE, PLOT_M_SQUARE,
       PLOT_M_CROSS, PLOT_M_RING }; /* RING: white dot with black edge    */

/* Splits the page into n panels stacked vertically (top first) sharing
 * the x axis; right_ch reserves that many character heights on the right
 * (a colour bar).  The figure title goes above the top panel. */
void plot_layout(plot_ctx *c, int n, double right_ch, const char *title);

/* The same, but the panels whose bit is set in own_x (bit i for panel i)
 * draw their own x axis (tick labels and label), for a panel whose x range
 * differs from the panels below it (an overview above a close-up). */
void plot_layout_x(plot_ctx *c, int n, double right_ch, const char *title,
                   unsigned own_x);

/* Starts panel i (0 = top) with world x0..x1, y0..y1.  xlabel is drawn
 * under the bottom panel only; ylabel beside the panel.  grid: draw the
 * light grid. */
void plot_panel(plot_ctx *c, int i, double x0, double x1, double y0,
                double y1, const char *xlabel, const char *ylabel, int grid);

/* Draws the frame, ticks and labels of the current panel over what was
 * drawn, and its legend above it (right-aligned). */
void plot_panel_finish(plot_ctx *c);

/* A line series: drawn, added to the panel's legend (label, may be NULL)
 * and written to the data file under `series` (may be NULL: not data). */
void plot_line(plot_ctx *c, int style, const char *series, const char *label,
               const double *x, const double *y, size_t n);

/* A point series with marker m (PLOT_M_*), colour of style. */
void plot_points(plot_ctx *c, int style, int marker, const char *series,
                 const char *label, const double *x, const double *y,
                 size_t n);

/* A line and markers at every point. */
void plot_line_points(plot_ctx *c, int style, int marker, const char *series,
                      const char *label, const double *x, const double *y,
                      size_t n);

/* Only to the data file (values computed for the figure but not a series of
 * their own, e.g. the cells of a colour map). */
void plot_data_row(plot_ctx *c, const char *series, double x, double y,
                   double z);

/* Horizontal line at y over the whole panel (e.g. a limit), in the legend
 * as label (may be NULL); not data. */
void plot_hline(plot_ctx *c, int style, const char *label, double y);

/* The same on a white box with a grey edge, over what was drawn (a note
 * that may lie on data); draw it after the series. */
void plot_note_box(plot_ctx *c, double rx, double ry, double just,
                   const char *text);

/* A light shaded span x0 .. x1 over the whole height of the panel, edged
 * in grey (draw it before the series); in the legend as label (may be
 * NULL) with a small shaded box; not data. */
void plot_xspan(plot_ctx *c, double x0, double x1, const char *label);

/* A text in the panel's legend row, with no sample. */
void plot_legend_note(plot_ctx *c, const char *text);

/* A text inside the panel at relative position (rx, ry) in 0..1, justified
 * by just (0 left, 0.5 centre, 1 right). */
void plot_note(plot_ctx *c, double rx, double ry, double just,
               const char *text);

/* A shaded map z(x_i, y_j) = z[i * ny + j] on the regular grid x0..x1 (nx
 * nodes), y0..y1 (ny nodes): bands between the nlev levels (increasing)
 * coloured by a perceptually ordered scale whose lightness rises with z,
 * so it reads in greyscale.  Values outside the levels take the end
 * colours. */
void plot_shades(plot_ctx *c, const double *z, int nx, int ny, double x0,
                 double x1, double y0, double y1, const double *lev,
                 int nlev);

/* Contour lines of the same grid at the given levels, labelled with
 * `digits` significant digits (0: no labels). */
void plot_contours(plot_ctx *c, const double *z, int nx, int ny, double x0,
                   double x1, double y0, double y1, const double *lev,
                   int nlev, int digits);

/* A colour bar at the right of the current panel (plot_layout's right_ch
 * must leave 7.5 characters): one box of equal height per band between the
 * nlev levels, in plot_shades's colours, titled `title`.  Labels printed
 * with fmt ("%.2f") at the level values, or with centres at the middle of
 * each band (the value the band stands for). */
void plot_colorbar(plot_ctx *c, const char *title, const double *lev,
                   int nlev, const char *fmt, int centres);

/* Fills a polygon (world coordinates) in the background colour: masks what
 * lies outside a region of interest. */
void plot_mask(plot_ctx *c, const double *x, const double *y, int n);

/* Chooses the colour scale of plot_shades, plot_cell and plot_colorbar:
 * reversed 0 runs dark to light with rising z (maps: the best values
 * bright), 1 light to dark (frequencies: empty cells stay apart from the
 * background). */
void plot_colour_scale(plot_ctx *c, int reversed);

/* Fills a rectangle in the colour of value z on plot_shades's scale
 * (band k for lev[k] <= z < lev[k+1]). */
void plot_cell(plot_ctx *c, double x0, double x1, double y0, double y1,
               double z, const double *lev, int nlev);

/* A "nice" axis range holding [lo, hi]: ends on multiples of a 1-2-5 step.
 * A flat range is widened. */
void plot_nice_range(double *lo, double *hi);

/* Running extent of several series. */
typedef struct plot_extent {
    double lo, hi;
    int any;
} plot_extent;
void plot_extent_init(plot_extent *e);
void plot_extent_add(plot_extent *e, const double *v, size_t n);
void plot_extent_value(plot_extent *e, double v);
/* The nice range of the extent (or lo..hi when empty). */
void plot_extent_range(const plot_extent *e, double *lo, double *hi,
                       double empty_lo, double empty_hi);

/* ---- the road-test log figures (plot_logs.c) ---------------------------- */

/* The figures of a log: GPS-derived vs sensor speed (thesis figure 4.1),
 * moving average and Hampel (4.2), Savitzky-Golay orders 5 and 3 (4.3). */
int plot_check_gps(const plot_input *in, char *why, size_t nwhy);
int plot_check_filter_ma_hampel(const plot_input *in, char *why, size_t nwhy);
int plot_check_filter_sg(const plot_input *in, char *why, size_t nwhy);
void plot_draw_gps(plot_ctx *c, const plot_input *in);
void plot_draw_filter_ma_hampel(plot_ctx *c, const plot_input *in);
void plot_draw_filter_sg(plot_ctx *c, const plot_input *in);

/* ---- the validation figures (plot_validate.c) -------------------------- */

/* A logged trip simulated from its initial SOC against what was measured:
 * speed, power, SOC with the measured SOC's regression (thesis figures 4.5,
 * 4.6), battery power and energy when the log has current and voltage; and
 * the sensitivity of the simulated SOC to a grid of two parameters (4.7 to
 * 4.9). */
int plot_check_validation(const plot_input *in, char *why, size_t nwhy);
int plot_check_sensitivity(const plot_input *in, char *why, size_t nwhy);
void plot_draw_validation(plot_ctx *c, const plot_input *in);
void plot_draw_sensitivity(plot_ctx *c, const plot_input *in);

/* ---- the estimator replayed on a trip (plot_estimate.c) ---------------- */
int plot_check_estimate(const plot_input *in, char *why, size_t nwhy);
void plot_draw_estimate(plot_ctx *c, const plot_input *in);
/* the eco profile of the run's cycle (plot_estimate.c) */
void plot_draw_eco(plot_ctx *c, const plot_input *in);

/* ---- the simulation behind the figures (plot_job.c) --------------------- */

#define PLOT_FILTERS_MAX 16

struct cli_list;

/* What `levsim plot` and `levsim report` simulate: options in, results out. */
typedef struct plot_job {
    /* options (the caller fills them; plot_job_init sets the defaults) */
    const char *vehicle, *cycle;
    char **sets;
    int nsets;
    double dt_s;
    lev_run_options run_opts;
    lev_range_options range_opts;
    int thermal;                        /* --thermal                        */
    double ambient_C, temp0_C;          /* --ambient-C, --battery-temp0-C;
                                           NAN: not given                  */
    /* results */
    lev_vehicle veh;
    lev_vehicle_derived derived;
    lev_cycle cyc;
    lev_model *model;
    lev_step *steps;
    lev_summary sum;
    int run_status;        /* LEV_OK or LEV_E_DEPLETED                      */
    char run_message[1024];/* the depletion message                         */
    int have_run;
    lev_range_cycle *reps;
    lev_range_result range;
    int have_range;
    /* a road-test log instead of a cycle: options (log_path NULL: none) */
    const char *log_path, *mapping;
    const struct cli_list *columns;     /* --column assignments, or NULL   */
    lev_filter_spec log_filter[PLOT_FILTERS_MAX]; /* the run's speed filter */
    int nlog_filter;                    /* 0: the thesis's sg:7:3          */
    double zoom_t0, zoom_t1;            /* --zoom; NAN: from the data      */
    int log_figures_only;               /* 1: only the log's own figures
                                           are drawn: a speed filter that
                                           cannot run leaves no cycle, not
                                           an error                        */
    /* results: the log read and cleaned as levsim log does (gaps bridged),
     * resampled to dt_s; the cycle (cyc) is its filtered speed */
    int have_log;
    lev_log log_raw, log_clean, log_res;
    lev_clean_report log_rep;
    double *gps_mps;                    /* per row of log_clean, or NULL   */
    lev_gps_report gps;
    char gps_why[1024];
    /* a trip to validate (PLOT_SRC_TRIP): options */
    int trip_mode;                      /* 1: plot_job_load prepares only the
                                           vehicle; plot_job_trip the trip */
    double trip_soc0;                   /* NAN: from the log (as levsim
                                           validate's auto)                */
    /* results */
    int have_trip;
    lev_trip trip;
    lev_validation val;
    lev_step *trip_steps;
    char trip_why[1024];                /* why the trip failed, or ""      */
    int have_sens;
    plot_sens sens;
    double eco_time_budget;             /* --time-budget (eco); default 1.05 */
} plot_job;

void plot_job_init(plot_job *j);

/* Loads the cycle (or, with log_path, reads the log and makes the cycle of
 * its filtered speed) and, with need_vehicle, the vehicle and its model.
 * Prints the error (prefixed "levsim CMD: ") and returns EXIT_INPUT, or
 * EXIT_OK_. */
int plot_job_load(plot_job *j, const char *cmd, int need_vehicle);

/* Runs the vehicle on the cycle (a depleted battery is not an error here:
 * run_status says it).  Returns EXIT_OK_ or EXIT_INPUT after printing. */
int plot_job_run(plot_job *j, const char *cmd);

/* Runs the range test.  Returns EXIT_OK_ or EXIT_INPUT after printing. */
int plot_job_range(plot_job *j, const char *cmd);

/* Prepares the log as levsim validate does (lev_trip_load with the job's
 * mapping, columns and filters; grade from the altitude) and validates it
 * (its steps in trip_steps).  Returns EXIT_OK_, or EXIT_INPUT after
 * printing with trip_why saying why. */
int plot_job_trip(plot_job *j, const char *cmd);

/* Simulates the trip for every combination of the grid parameters
 * (--param specs as levsim sweep reads them; none: the thesis's grid of
 * vehicle.rolling_coef and aux.power_W).  Needs plot_job_trip first and a
 * measured SOC (else nothing is run: the figure's check says why).  One or
 * two parameters, at most PLOT_SENS_PANELS_MAX and PLOT_SENS_LINES_MAX
 * values.  Returns EXIT_OK_, EXIT_USAGE for a bad --param, EXIT_INPUT. */
int plot_job_sensitivity(plot_job *j, const char *cmd,
                         const struct cli_list *params);

/* The figures' view of the results. */
void plot_job_input(const plot_job *j, plot_input *in);

void plot_job_free(plot_job *j);

/* The log options of levsim plot and levsim report into the job: --log
 * and --cycle exclude each other, --mapping, --column and --filter need
 * --log, --filter specs as levsim log reads them, --zoom "T0:T1" with
 * T0 < T1 (may be NULL).  Prints the error and returns -1 on a bad one. */
int plot_log_options(const char *cmd, plot_job *j, const struct cli_list *columns,
                     const struct cli_list *filters, const char *zoom);

/* Sets the range-test options as levsim range reads them (--max-cycles a
 * whole number 1 .. 1e6, --wmtc, --strict, the band).  Prints the error and
 * returns -1 on a bad value. */
int plot_range_options(const char *cmd, lev_range_options *ro, double max_cycles,
                       double excursion, int wmtc, int strict, double band_kmh,
                       double band_s);

#endif
