/* levsim plot KIND: one figure of a run, of the range test, of a cycle or
 * of a road-test log, as PNG, SVG or PDF, and optionally the series it
 * draws as CSV. */
#include "cli.h"
#include "plot.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#ifdef LEVSIM_HAVE_PLPLOT

static const char PLOT_USAGE[] =
    "usage: levsim plot KIND [options]\n"
    "\n"
    "Draws one figure (docs/plots.md) of the vehicle on the cycle, of the\n"
    "range test, of the cycle alone or of a road-test log, through PLplot's\n"
    "cairo drivers.  With --log FILE the cycle is the log's speed, cleaned and\n"
    "resampled as levsim log does and filtered (--filter, default sg:7:3).\n"
    "\n"
    "kinds:\n";

static const char PLOT_OPTIONS[] =
    "\n"
    "options:\n"
    "  --out FILE           the figure; default KIND.png (KIND.svg, KIND.pdf with\n"
    "                       --format); the format follows the extension\n"
    "  --format F           png, svg or pdf\n"
    "  --size WxH           pixels (PNG) or points (SVG, PDF); default per kind\n"
    "                       (listed above)\n"
    "  --data FILE          also write the series drawn as CSV: series,x,y,z\n"
    "  --vehicle NAME|FILE  preset or vehicle file; default quadricycle\n"
    "  --cycle NAME|FILE    built-in cycle or CSV; default ECE15 (range:\n"
    "                       WMTC_PART1_REDUCED, as levsim range)\n"
    "  --log FILE           a road-test log (docs/logs.md): the log figures draw\n"
    "                       it, the others run the vehicle on its filtered speed\n"
    "  --mapping FILE       the log's column mapping file (as levsim log)\n"
    "  --column Q=COL[:U]   map one log column (repeatable; as levsim log)\n"
    "  --filter SPEC        filter of the log's speed for the run (repeatable,\n"
    "                       in order; as levsim log); default sg:7:3\n"
    "  --zoom T0:T1         (filter figures) the close-up, s of log time;\n"
    "                       default the 120 s where the filters change most\n"
    "  --time-budget X      (eco) at most X times the original's time; 1.05\n"
    "  --set KEY=VALUE      override a vehicle value (repeatable)\n"
    "  --param KEY=VALUES   (sensitivity) a grid parameter as levsim sweep takes\n"
    "                       it (once or twice: panels, then lines); default the\n"
    "                       thesis's vehicle.rolling_coef=0.002,0.004,0.006,0.008\n"
    "                       and aux.power_W=130,200,250,300\n"
    "  --soc0 X             initial state of charge; default 1 (validation,\n"
    "                       sensitivity: the log's first SOC, as levsim\n"
    "                       validate)\n"
    "  --dt S               simulation step, s; default 1\n"
    "  --thermal, --ambient-C T, --battery-temp0-C T\n"
    "                       the temperature model, as levsim run\n"
    "                       (docs/temperature.md)\n"
    "  --band-kmh V         trace tolerance band half-width, km/h; default 2\n"
    "  --band-s T           trace tolerance band in time, s; default 1\n"
    "  --max-cycles N       (range) repetition limit; default 10000\n"
    "  --excursion-s T      (range) longest excursion tolerated, s; default 0\n"
    "  --wmtc               (range) WMTC tolerance: +-3.2 km/h, excursions < 2 s\n"
    "  --strict             (range) stop on any excursion\n"
    "  --quiet              print nothing on success\n"
    "  --help               this text\n"
    "\n"
    "Exit status: 0 ok; 1 usage; 2 unusable input, or a figure the data cannot\n"
    "support (a CVT map of a fixed-ratio gearbox, the GPS figure of a log\n"
    "without GPS); 3 the battery reached its SOC floor (the figure covers the\n"
    "run up to there); 4 output error.\n";

static const char *const SOURCE_NAME[] = {"run", "range test", "cycle", "log",
                                          "validated trip"};

/* The help text with the list of kinds (built once). */
static const char *plot_help(void)
{
    static char buf[8192];
    if (buf[0])
        return buf;
    size_t nk, len = 0;
    const plot_kind *k = plot_kinds(&nk);
    len += (size_t)snprintf(buf + len, sizeof buf - len, "%s", PLOT_USAGE);
    for (size_t i = 0; i < nk && len < sizeof buf; i++)
        len += (size_t)snprintf(buf + len, sizeof buf - len,
                                "  %-16s %s\n                   (%s; %dx%d; thesis: %s)\n",
                                k[i].name, k[i].caption, SOURCE_NAME[k[i].source],
                                k[i].width, k[i].height, k[i].thesis);
    if (len < sizeof buf)
        snprintf(buf + len, sizeof buf - len, "%s", PLOT_OPTIONS);
    return buf;
}

static void list_kinds(FILE *f)
{
    size_t nk;
    const plot_kind *k = plot_kinds(&nk);
    for (size_t i = 0; i < nk; i++)
        fprintf(f, "%s%s", i ? ", " : "", k[i].name);
    fputc('\n', f);
}

int cmd_plot(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "levsim plot: name the figure to draw, one of: ");
        list_kinds(stderr);
        fprintf(stderr, "(see levsim plot --help)\n");
        return EXIT_USAGE;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
        fputs(plot_help(), stdout);
        return EXIT_OK_;
    }
    const plot_kind *kind = plot_kind_find(argv[1]);
    if (!kind) {
        fprintf(stderr, "levsim plot: unknown figure '%s'; the figures are: ", argv[1]);
        list_kinds(stderr);
        return EXIT_USAGE;
    }

    static plot_job job; /* holds a vehicle (150 KB): not on the stack */
    plot_job_init(&job);
    const char *out = NULL, *format_s = NULL, *size_s = NULL, *data = NULL,
               *zoom_s = NULL;
    int quiet = 0, wmtc = 0, strict = 0;
    static cli_list sets, columns, filters, params;
    sets.n = columns.n = filters.n = params.n = 0;
    double soc0 = NAN;
    double band_kmh = 2.0, band_s = 1.0, max_cycles = 10000, excursion = 0.0;
    const cli_option options[] = {
        {"--out", CLI_STRING, &out},          {"--format", CLI_STRING, &format_s},
        {"--size", CLI_STRING, &size_s},      {"--data", CLI_STRING, &data},
        {"--vehicle", CLI_STRING, &job.vehicle}, {"--cycle", CLI_STRING, &job.cycle},
        {"--set", CLI_LIST, &sets},           {"--soc0", CLI_NUMBER, &soc0},
        {"--dt", CLI_NUMBER, &job.dt_s},      {"--band-kmh", CLI_NUMBER, &band_kmh},
        {"--band-s", CLI_NUMBER, &band_s},    {"--max-cycles", CLI_NUMBER, &max_cycles},
        {"--excursion-s", CLI_NUMBER, &excursion}, {"--wmtc", CLI_FLAG, &wmtc},
        {"--strict", CLI_FLAG, &strict},      {"--quiet", CLI_FLAG, &quiet},
        {"--log", CLI_STRING, &job.log_path}, {"--mapping", CLI_STRING, &job.mapping},
        {"--column", CLI_LIST, &columns},     {"--filter", CLI_LIST, &filters},
        {"--thermal", CLI_FLAG, &job.thermal}, {"--ambient-C", CLI_NUMBER, &job.ambient_C},
        {"--battery-temp0-C", CLI_NUMBER, &job.temp0_C},
        {"--zoom", CLI_STRING, &zoom_s},      {"--param", CLI_LIST, &params},
        {"--time-budget", CLI_NUMBER, &job.eco_time_budget},
        {NULL, 0, NULL}};
    int p = cli_parse_options("plot", argc - 1, argv + 1, options, plot_help());
    if (p)
        return p > 0 ? EXIT_OK_ : EXIT_USAGE;
    if (plot_log_options("plot", &job, &columns, &filters, zoom_s))
        return EXIT_USAGE;
    if ((kind->source == PLOT_SRC_LOG || kind->source == PLOT_SRC_TRIP) &&
        !job.log_path) {
        fprintf(stderr, "levsim plot %s: the figure %s a road-test log: give "
                "--log FILE (and --mapping FILE when its columns do not have "
                "levsim's standard names)\n", kind->name,
                kind->source == PLOT_SRC_LOG ? "draws" : "simulates and compares");
        return EXIT_USAGE;
    }
    if (params.n && strcmp(kind->name, "sensitivity") != 0) {
        fprintf(stderr, "levsim plot %s: --param is for the sensitivity figure\n",
                kind->name);
        return EXIT_USAGE;
    }
    if (!isnan(soc0)) {
        if (!(soc0 > 0.0 && soc0 <= 1.0)) {
            fprintf(stderr, "levsim plot: --soc0 must be in (0, 1]\n");
            return EXIT_USAGE;
        }
        job.run_opts.soc0 = soc0;
        job.trip_soc0 = soc0;
    }
    job.trip_mode = kind->source == PLOT_SRC_TRIP;
    job.sets = sets.item;
    job.nsets = sets.n;
    job.run_opts.band_speed_mps = band_kmh / 3.6;
    job.run_opts.band_time_s = band_s;
    if (plot_range_options("plot", &job.range_opts, max_cycles, excursion, wmtc, strict,
                      band_kmh, band_s))
        return EXIT_USAGE;
    job.log_figures_only = kind->source == PLOT_SRC_LOG;
    if (!job.cycle && !job.log_path && kind->source == PLOT_SRC_RANGE)
        job.cycle = "WMTC_PART1_REDUCED";

    int format = PLOT_PNG;
    if (format_s && (format = plot_format_parse(format_s)) < 0) {
        fprintf(stderr, "levsim plot: --format: '%s' is not one of png, svg, pdf\n",
                format_s);
        return EXIT_USAGE;
    }
    if (out) {
        int from_ext = plot_format_of_path(out);
        if (format_s && from_ext >= 0 && from_ext != format) {
            fprintf(stderr, "levsim plot: --out %s is not a .%s file (--format %s)\n",
                    out, plot_format_name(format), format_s);
            return EXIT_USAGE;
        }
        if (!format_s) {
            if (from_ext < 0) {
                fprintf(stderr, "levsim plot: --out %s: cannot tell the format: "
                        "end the name in .png, .svg or .pdf, or give --format\n", out);
                return EXIT_USAGE;
            }
            format = from_ext;
        }
    }
    char default_out[64];
    if (!out) {
        snprintf(default_out, sizeof default_out, "%s.%s", kind->name,
                 plot_format_name(format));
        out = default_out;
    }
    int width = kind->width, height = kind->height;
    if (size_s && plot_parse_size(size_s, &width, &height)) {
        fprintf(stderr, "levsim plot: --size: '%s' is not WIDTHxHEIGHT with each "
                "from 200 to 10000\n", size_s);
        return EXIT_USAGE;
    }

    int rc = plot_job_load(&job, "plot", kind->source != PLOT_SRC_CYCLE &&
                                             kind->source != PLOT_SRC_LOG);
    if (!rc && kind->source == PLOT_SRC_RUN)
        rc = plot_job_run(&job, "plot");
    if (!rc && kind->source == PLOT_SRC_RANGE)
        rc = plot_job_range(&job, "plot");
    if (!rc && kind->source == PLOT_SRC_TRIP)
        rc = plot_job_trip(&job, "plot");
    if (!rc && kind->source == PLOT_SRC_TRIP && !strcmp(kind->name, "sensitivity"))
        rc = plot_job_sensitivity(&job, "plot", &params);
    if (rc) {
        plot_job_free(&job);
        return rc;
    }

    plot_input in;
    plot_job_input(&job, &in);
    cli_out dout = {0};
    if (data) {
        if (cli_out_open(&dout, data)) {
            plot_job_free(&job);
            return EXIT_OUTPUT;
        }
        plot_data_header(dout.f);
    }
    char why[1024];
    int st = plot_figure(kind, &in, out, format, width, height, data ? dout.f : NULL,
                         why, sizeof why);
    if (st == PLOT_E_INPUT) {
        fprintf(stderr, "levsim plot %s: %s\n", kind->name, why);
        rc = EXIT_INPUT;
    } else if (st) {
        rc = EXIT_OUTPUT;
    }
    if (data) {
        if (rc) { /* no half-written data file */
            cli_out_abort(&dout);
        } else if (cli_out_close(&dout)) {
            rc = EXIT_OUTPUT;
        }
    }
    if (!rc && !quiet)
        printf("levsim plot: wrote %s (%s, %d x %d %s)%s%s\n", out,
               plot_format_name(format), width, height,
               format == PLOT_PNG ? "px" : "pt", data ? " and " : "", data ? data : "");
    if (!rc && job.run_status == LEV_E_DEPLETED) {
        fprintf(stderr, "levsim plot: %s\n", job.run_message);
        rc = EXIT_DEPLETED;
    }
    plot_job_free(&job);
    return rc;
}

#else /* built without PLplot */

int cmd_plot(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fputs("levsim plot: this levsim was built without PLplot "
          "(cmake -DLEVSIM_PLOTS=OFF); install libplplot-dev, "
          "plplot-driver-cairo and pkg-config, and configure again\n", stderr);
    return EXIT_USAGE;
}

#endif
