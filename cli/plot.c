/* Drawing helpers of the figures: one PLplot stream per figure through the
 * cairo drivers (pngcairo, svgcairo, pdfcairo), a page layout of panels
 * stacked over a shared x axis, series styles that differ in colour, line
 * pattern and marker together, shaded maps with a colour bar, and the data
 * file that receives every series drawn. */
#include "plot.h"
#include "cli.h"

#ifdef LEVSIM_HAVE_PLPLOT

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <plplot.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define LEGEND_MAX 8
#define PANELS_MAX 8

struct plot_ctx {
    FILE *data;
    double ch_x, ch_y;      /* one character height, normalized page units */
    int npanels;
    double left, right, top, bottom, gap, panel_h; /* normalized */
    unsigned own_x;         /* bit i: panel i labels its own x axis        */
    int grid;               /* the current panel has the light grid        */
    double ptop[PANELS_MAX];/* top edge of each panel                      */
    int panel;              /* current, 0 = top                            */
    double wx0, wx1, wy0, wy1, xtick, ytick;
    char xlabel[128], ylabel[128];
    /* the current panel's legend */
    int nleg;
    int leg_style[LEGEND_MAX], leg_marker[LEGEND_MAX], leg_line[LEGEND_MAX];
    char leg_text[LEGEND_MAX][96];
};

/* Character size relative to the figure's base size.  The base makes the
 * character height 1/60 of the figure's width whatever its height, so that
 * every figure printed at the same width has the same text size (at
 * 1200 px, 20 px: 2.8 mm at an A4 text width of 170 mm). */
static double chr_base = 1.0;

static void chr_size(double f)
{
    plschr(0.0, chr_base * f);
}

/* ---- formats ------------------------------------------------------------ */

static const char *const FORMAT_NAME[PLOT_NFORMATS] = {"png", "svg", "pdf"};
static const char *const FORMAT_DEVICE[PLOT_NFORMATS] = {"pngcairo", "svgcairo",
                                                         "pdfcairo"};

const char *plot_format_name(int format)
{
    return format >= 0 && format < PLOT_NFORMATS ? FORMAT_NAME[format] : "?";
}

static int same_text(const char *a, const char *b)
{
    for (; *a && *b; a++, b++)
        if (tolower((unsigned char)*a) != tolower((unsigned char)*b))
            return 0;
    return *a == *b;
}

int plot_format_parse(const char *s)
{
    for (int f = 0; f < PLOT_NFORMATS; f++)
        if (same_text(s, FORMAT_NAME[f]))
            return f;
    return -1;
}

int plot_format_of_path(const char *path)
{
    const char *dot = strrchr(path, '.');
    const char *slash = strrchr(path, '/');
    if (!dot || (slash && dot < slash))
        return -1;
    return plot_format_parse(dot + 1);
}

int plot_parse_size(const char *s, int *width, int *height)
{
    char *end;
    long w = strtol(s, &end, 10);
    if (end == s || (*end != 'x' && *end != 'X'))
        return -1;
    const char *h_s = end + 1;
    long h = strtol(h_s, &end, 10);
    if (end == h_s || *end != '\0')
        return -1;
    if (w < 200 || w > 10000 || h < 200 || h > 10000)
        return -1;
    *width = (int)w;
    *height = (int)h;
    return 0;
}

void plot_data_header(FILE *f)
{
    fputs("series,x,y,z\n", f);
}

/* ---- colours and styles ------------------------------------------------- */

/* cmap0: 0 background, 1 frame and text, 2 grid, then the series colours
 * (Okabe-Ito, whose lightness differs from one to the next). */
enum { COL_BG = 0, COL_FG = 1, COL_GRID = 2, COL_REF = 3, COL_BLUE = 4,
       COL_VERMILLION = 5, COL_GREEN = 6, COL_PURPLE = 7, COL_WHITE = 8,
       COL_SHADE = 9, NCOLOURS = 10 };

static void set_palette(void)
{
    static const PLINT r[NCOLOURS] = {255, 0, 215, 175, 0, 213, 0, 204, 255, 236};
    static const PLINT g[NCOLOURS] = {255, 0, 215, 175, 84, 94, 158, 121, 255, 236};
    static const PLINT b[NCOLOURS] = {255, 0, 215, 175, 147, 0, 115, 167, 255, 236};
    plscmap0(r, g, b, NCOLOURS);
}

/* Line patterns, in micrometres at the page's 72 dpi (a 1200 px figure is
 * 423 mm wide): long enough to tell apart once printed at A4 width. */
enum { PAT_SOLID = 0, PAT_DASH, PAT_DASHDOT, PAT_DOT, PAT_LONGDASH };

typedef struct style {
    int colour, pattern; /* PAT_*                */
    double width;        /* PLplot line width    */
} style;

static const style STYLES[PLOT_NSTYLES] = {
    [PLOT_S_REF] = {COL_REF, PAT_SOLID, 7.0},
    [PLOT_S_A] = {COL_BLUE, PAT_SOLID, 2.2},
    [PLOT_S_B] = {COL_VERMILLION, PAT_DASH, 2.2},
    [PLOT_S_C] = {COL_GREEN, PAT_DASHDOT, 2.2},
    [PLOT_S_D] = {COL_PURPLE, PAT_DOT, 2.4},
    [PLOT_S_ENVELOPE] = {COL_FG, PAT_SOLID, 2.2},
    [PLOT_S_ENVELOPE2] = {COL_FG, PAT_LONGDASH, 1.8},
};

static void set_pattern(int pattern)
{
    static const PLINT dash_m[] = {4200}, dash_s[] = {2600};
    static const PLINT dd_m[] = {5000, 900}, dd_s[] = {1800, 1800};
    static const PLINT dot_m[] = {900}, dot_s[] = {1600};
    static const PLINT long_m[] = {7000}, long_s[] = {3000};
    switch (pattern) {
    case PAT_DASH: plstyl(1, dash_m, dash_s); break;
    case PAT_DASHDOT: plstyl(2, dd_m, dd_s); break;
    case PAT_DOT: plstyl(1, dot_m, dot_s); break;
    case PAT_LONGDASH: plstyl(1, long_m, long_s); break;
    default: pllsty(1); break;
    }
}

static const char *const MARKER_GLYPH[] = {"●", "○", "▲", "■", "×", "○"};
static const double MARKER_SCALE[] = {0.55, 0.7, 0.6, 0.55, 0.8, 0.7};

static const style *style_of(int s)
{
    return &STYLES[s >= 0 && s < PLOT_NSTYLES ? s : PLOT_S_A];
}

static void use_style(const style *s)
{
    plcol0(s->colour);
    set_pattern(s->pattern);
    plwidth(s->width);
}

/* The colour scale: a perceptually ordered ramp (dark violet, blue,
 * teal, green, yellow) whose lightness rises monotonically, reversed on
 * request. */
static void set_scale(int reversed)
{
    static const PLFLT pos[5] = {0.0, 0.25, 0.5, 0.75, 1.0};
    static const PLFLT r[5] = {0.267, 0.231, 0.129, 0.369, 0.992};
    static const PLFLT g[5] = {0.005, 0.322, 0.569, 0.788, 0.906};
    static const PLFLT b[5] = {0.329, 0.545, 0.549, 0.384, 0.145};
    PLFLT rr[5], gg[5], bb[5];
    for (int k = 0; k < 5; k++) {
        int s = reversed ? 4 - k : k;
        rr[k] = r[s];
        gg[k] = g[s];
        bb[k] = b[s];
    }
    plscmap1n(256);
    plscmap1l(1, 5, pos, rr, gg, bb, NULL);
}

void plot_colour_scale(plot_ctx *c, int reversed)
{
    (void)c;
    set_scale(reversed);
}

/* ---- data file ---------------------------------------------------------- */

static void data_num(FILE *f, double v)
{
    fputc(',', f);
    if (isfinite(v))
        cli_put_g10(f, v);
}

void plot_data_row(plot_ctx *c, const char *series, double x, double y,
                   double z)
{
    if (!c->data || !series)
        return;
    fputs(series, c->data);
    data_num(c->data, x);
    data_num(c->data, y);
    if (isnan(z))
        fputc(',', c->data);
    else
        data_num(c->data, z);
    fputc('\n', c->data);
}

static void data_series(plot_ctx *c, const char *series, const double *x,
                        const double *y, size_t n)
{
    for (size_t i = 0; c->data && series && i < n; i++)
        plot_data_row(c, series, x[i], y[i], NAN);
}

/* ---- layout ------------------------------------------------------------- */

static double text_chars(const char *t);

static double tick_step_n(double span, double nticks)
{
    if (!(span > 0.0))
        return 1.0;
    double raw = span / nticks;
    double mag = pow(10.0, floor(log10(raw)));
    double f = raw / mag;
    double k = f < 1.5 ? 1.0 : f <= 3.2 ? 2.0 : f <= 7.0 ? 5.0 : 10.0;
    return k * mag;
}

static double tick_step(double span)
{
    return tick_step_n(span, 6.0);
}

void plot_nice_range(double *lo, double *hi)
{
    double a = *lo, b = *hi;
    if (!isfinite(a) || !isfinite(b)) {
        a = 0.0;
        b = 1.0;
    }
    if (b < a) {
        double t = a;
        a = b;
        b = t;
    }
    if (b - a < 1e-9 * (fabs(a) + fabs(b)) || b - a < 1e-12) {
        double w = fabs(a) > 0.0 ? 0.1 * fabs(a) : 1.0;
        a -= w;
        b += w;
    }
    double step = tick_step(b - a);
    double na = floor(a / step + 1e-9) * step;
    double nb = ceil(b / step - 1e-9) * step;
    if (nb <= na)
        nb = na + step;
    *lo = na;
    *hi = nb;
}

void plot_extent_init(plot_extent *e)
{
    e->lo = INFINITY;
    e->hi = -INFINITY;
    e->any = 0;
}

void plot_extent_value(plot_extent *e, double v)
{
    if (!isfinite(v))
        return;
    if (v < e->lo)
        e->lo = v;
    if (v > e->hi)
        e->hi = v;
    e->any = 1;
}

void plot_extent_add(plot_extent *e, const double *v, size_t n)
{
    for (size_t i = 0; i < n; i++)
        plot_extent_value(e, v[i]);
}

void plot_extent_range(const plot_extent *e, double *lo, double *hi,
                       double empty_lo, double empty_hi)
{
    *lo = e->any ? e->lo : empty_lo;
    *hi = e->any ? e->hi : empty_hi;
    plot_nice_range(lo, hi);
}

/* Character heights, in the page's normalized units. */
static void measure(plot_ctx *c)
{
    PLFLT def, ht, x0, x1, y0, y1;
    plgchr(&def, &ht);
    plgspa(&x0, &x1, &y0, &y1);
    c->ch_x = ht / (x1 - x0);
    c->ch_y = ht / (y1 - y0);
}

void plot_layout(plot_ctx *c, int n, double right_ch, const char *title)
{
    plot_layout_x(c, n, right_ch, title, 0u);
}

void plot_layout_x(plot_ctx *c, int n, double right_ch, const char *title,
                   unsigned own_x)
{
    pladv(0);
    {
        PLFLT def, ht, x0, x1, y0, y1;
        plschr(0.0, 1.0);
        plgchr(&def, &ht);
        plgspa(&x0, &x1, &y0, &y1);
        chr_base = ht > 0.0 ? (x1 - x0) / 60.0 / ht : 1.0;
        chr_size(1.0);
    }
    measure(c);
    c->npanels = n < 1 ? 1 : n > PANELS_MAX ? PANELS_MAX : n;
    c->left = 8.8 * c->ch_x;
    c->right = 1.0 - (2.5 + right_ch) * c->ch_x;
    c->top = 1.0 - 5.4 * c->ch_y;
    c->bottom = 4.8 * c->ch_y;
    c->gap = 2.6 * c->ch_y;
    /* a panel above the bottom one with its own x axis needs the bottom
     * margin's room for its tick labels and axis label, plus the gap */
    c->own_x = own_x & ((1u << (c->npanels - 1)) - 1u);
    double gaps = 0.0;
    for (int i = 0; i < c->npanels - 1; i++)
        gaps += c->gap + ((c->own_x >> i) & 1u ? c->bottom : 0.0);
    c->panel_h = (c->top - c->bottom - gaps) / c->npanels;
    double y = c->top;
    for (int i = 0; i < c->npanels; i++) {
        c->ptop[i] = y;
        y -= c->panel_h + c->gap + ((c->own_x >> i) & 1u ? c->bottom : 0.0);
    }
    plvpor(0.0, 1.0, 0.0, 1.0);
    plwind(0.0, 1.0, 0.0, 1.0);
    plcol0(COL_FG);
    /* one line if it fits at a slightly smaller size, else two lines split
     * after the "vehicle on cycle:" part */
    double room = 1.0 / c->ch_x - 2.0, size = 1.12;
    double need = text_chars(title) * size;
    const char *colon = strstr(title, ": ");
    if (need > room && need * 0.85 <= room)
        size *= room / need;
    if (text_chars(title) * size > room && colon) {
        char first[256];
        size_t k = (size_t)(colon - title) + 1;
        snprintf(first, sizeof first, "%.*s", (int)(k < 255 ? k : 255), title);
        chr_size(1.0);
        plmtex("t", -1.0, 0.5, 0.5, first);
        plmtex("t", -2.55, 0.5, 0.5, colon + 2);
    } else {
        chr_size(size);
        plmtex("t", -1.4, 0.5, 0.5, title);
    }
    chr_size(1.0);
}

void plot_panel(plot_ctx *c, int i, double x0, double x1, double y0,
                double y1, const char *xlabel, const char *ylabel, int grid)
{
    c->panel = i < 0 ? 0 : i >= c->npanels ? c->npanels - 1 : i;
    double ytop = c->ptop[c->panel];
    plvpor(c->left, c->right, ytop - c->panel_h, ytop);
    plwind(x0, x1, y0, y1);
    plsxax(7, 0); /* plain numbers up to 7 digits, no "(x10^4)" */
    plsyax(7, 0);
    c->wx0 = x0;
    c->wx1 = x1;
    c->wy0 = y0;
    c->wy1 = y1;
    /* the panel's y axis in the data file (x: panel index, y and z: the
     * range), so that a test can see how a quantity is shown */
    plot_data_row(c, "axis_y", (double)c->panel, y0, y1);
    c->xtick = tick_step(x1 - x0);
    /* a short panel gets fewer labels on its y axis */
    double rows = c->panel_h / c->ch_y / 2.8;
    c->ytick = tick_step_n(y1 - y0, rows < 3.0 ? 3.0 : rows > 6.0 ? 6.0 : rows);
    snprintf(c->xlabel, sizeof c->xlabel, "%s", xlabel ? xlabel : "");
    snprintf(c->ylabel, sizeof c->ylabel, "%s", ylabel ? ylabel : "");
    c->nleg = 0;
    c->grid = grid;
    if (grid) {
        plcol0(COL_GRID);
        pllsty(1);
        plwidth(0.8);
        plbox("g", c->xtick, 0, "g", c->ytick, 0);
    }
    if (y0 < 0.0 && y1 > 0.0) { /* the zero line of signed quantities */
        plcol0(COL_REF);
        pllsty(1);
        plwidth(1.2);
        PLFLT xs[2] = {x0, x1}, ys[2] = {0.0, 0.0};
        plline(2, xs, ys);
    }
}

/* Width, in characters, of the longest tick label of an axis. */
static double label_chars(double lo, double hi, double step)
{
    int dec = step < 1.0 ? (int)ceil(-log10(step) - 1e-9) : 0;
    char a[64], b[64];
    snprintf(a, sizeof a, "%.*f", dec, lo);
    snprintf(b, sizeof b, "%.*f", dec, hi);
    size_t n = strlen(a) > strlen(b) ? strlen(a) : strlen(b);
    return (double)n;
}

static void draw_legend(plot_ctx *c);

void plot_panel_finish(plot_ctx *c)
{
    int last = c->panel == c->npanels - 1 || ((c->own_x >> c->panel) & 1u);
    plcol0(COL_FG);
    pllsty(1);
    plwidth(1.0);
    plbox(last ? "bcnst" : "bcst", c->xtick, 0, "bcnstv", c->ytick, 0);
    if (last && c->xlabel[0])
        plmtex("b", 3.2, 0.5, 0.5, c->xlabel);
    if (c->ylabel[0]) {
        double w = label_chars(c->wy0, c->wy1, c->ytick);
        double disp = 0.85 * w + 1.9;
        if (disp > 7.8)
            disp = 7.8;
        plmtex("l", disp, 0.5, 0.5, c->ylabel);
    }
    draw_legend(c);
}

/* ---- series ------------------------------------------------------------- */

static void add_legend(plot_ctx *c, const char *label, int style_i, int marker,
                       int line)
{
    if (!label || c->nleg >= LEGEND_MAX)
        return;
    int k = c->nleg++;
    snprintf(c->leg_text[k], sizeof c->leg_text[k], "%s", label);
    c->leg_style[k] = style_i;
    c->leg_marker[k] = marker;
    c->leg_line[k] = line;
}

/* Draws a polyline in pieces: PLplot takes an int count, and NaN breaks
 * the line (a missing value). */
static void polyline(const double *x, const double *y, size_t n)
{
    size_t i = 0;
    while (i < n) {
        if (!(isfinite(x[i]) && isfinite(y[i]))) {
            i++;
            continue;
        }
        size_t j = i + 1;
        while (j < n && j - i < 100000 && isfinite(x[j]) && isfinite(y[j]))
            j++;
        if (j - i >= 2)
            plline((PLINT)(j - i), x + i, y + i);
        /* a run cut at the chunk size goes on from its last point */
        i = j - i >= 2 && j < n && isfinite(x[j]) && isfinite(y[j]) ? j - 1 : j;
    }
}

void plot_line(plot_ctx *c, int style_i, const char *series, const char *label,
               const double *x, const double *y, size_t n)
{
    use_style(style_of(style_i));
    polyline(x, y, n);
    add_legend(c, label, style_i, -1, 1);
    data_series(c, series, x, y, n);
}

static void markers(const style *s, int marker, const double *x,
                    const double *y, size_t n)
{
    if (marker < 0 || marker > PLOT_M_RING)
        marker = PLOT_M_DOT;
    pllsty(1);
    plwidth(1.0);
    for (size_t i = 0; i < n; i += 100000) {
        PLINT m = (PLINT)(n - i < 100000 ? n - i : 100000);
        if (marker == PLOT_M_RING) {
            chr_size(MARKER_SCALE[PLOT_M_DOT] * 1.25);
            plcol0(COL_WHITE);
            plstring(m, x + i, y + i, MARKER_GLYPH[PLOT_M_DOT]);
            chr_size(MARKER_SCALE[PLOT_M_RING]);
            plcol0(COL_FG);
            plstring(m, x + i, y + i, MARKER_GLYPH[PLOT_M_RING]);
        } else {
            chr_size(MARKER_SCALE[marker]);
            plcol0(s->colour);
            plstring(m, x + i, y + i, MARKER_GLYPH[marker]);
        }
    }
    chr_size(1.0);
}

/* Width of a label in character heights: PLplot's escapes (#d, #u, ...)
 * take no room, a UTF-8 character counts once.  At PLplot's character
 * height the cairo drivers' DejaVu Sans advances about 0.85 of it per digit
 * and 0.72 per letter (measured on the SVG output). */
static double text_chars(const char *t)
{
    double n = 0.0;
    for (const unsigned char *p = (const unsigned char *)t; *p; p++) {
        if (*p == '#' && p[1]) {
            p++;
            continue;
        }
        if ((*p & 0xC0) != 0x80)
            n += isdigit(*p) ? 0.85 : 0.72;
    }
    return n;
}

/* The legend of the current panel: one row just above it, right-aligned,
 * each entry a sample (line, marker or both) and its label. */
static void draw_legend(plot_ctx *c)
{
    if (c->nleg == 0)
        return;
    const double sample = 3.0, pad = 0.6, sep = 2.4; /* character heights */
    double scale = 0.9, width = 0.0;
    for (int k = 0; k < c->nleg; k++) {
        int bare = !c->leg_line[k] && c->leg_marker[k] < 0;
        width += (bare ? 0.0 : sample + pad) + text_chars(c->leg_text[k]) + (k ? sep : 0.0);
    }
    double avail = (c->right - c->left) / c->ch_x;
    if (width * scale > avail)
        scale = avail / width > 0.6 ? avail / width : 0.6;
    double ytop = c->ptop[c->panel];
    double y = ytop + 0.95 * c->ch_y * scale;
    double x = c->right - width * scale * c->ch_x;
    if (x < c->left)
        x = c->left;
    plvpor(0.0, 1.0, 0.0, 1.0);
    plwind(0.0, 1.0, 0.0, 1.0);
    for (int k = 0; k < c->nleg; k++) {
        if (k)
            x += sep * scale * c->ch_x;
        const style *s = style_of(c->leg_style[k]);
        int bare = !c->leg_line[k] && c->leg_marker[k] < 0;
        double x0 = x, x1 = x + (bare ? 0.0 : sample) * scale * c->ch_x;
        if (c->leg_line[k] == 2) { /* a shaded span: a small filled box */
            double h = 0.42 * scale * c->ch_y;
            PLFLT xs[5] = {x0, x1, x1, x0, x0}, ys[5] = {y - h, y - h, y + h, y + h, y - h};
            plcol0(COL_SHADE);
            plpsty(0);
            plfill(4, xs, ys);
            plcol0(COL_REF);
            pllsty(1);
            plwidth(0.8);
            plline(5, xs, ys);
        } else if (c->leg_line[k]) {
            use_style(s);
            PLFLT xs[2] = {x0, x1}, ys[2] = {y, y};
            plline(2, xs, ys);
        }
        if (c->leg_marker[k] >= 0) {
            PLFLT xm = 0.5 * (x0 + x1), ym = y;
            markers(s, c->leg_marker[k], &xm, &ym, 1);
        }
        x = x1 + (bare ? 0.0 : pad) * scale * c->ch_x;
        plcol0(COL_FG);
        chr_size(scale);
        plptex(x, y, 1.0, 0.0, 0.0, c->leg_text[k]);
        chr_size(1.0);
        x += text_chars(c->leg_text[k]) * scale * c->ch_x;
    }
    plvpor(c->left, c->right, ytop - c->panel_h, ytop);
    plwind(c->wx0, c->wx1, c->wy0, c->wy1);
}

void plot_points(plot_ctx *c, int style_i, int marker, const char *series,
                 const char *label, const double *x, const double *y,
                 size_t n)
{
    markers(style_of(style_i), marker, x, y, n);
    add_legend(c, label, style_i, marker, 0);
    data_series(c, series, x, y, n);
}

void plot_line_points(plot_ctx *c, int style_i, int marker, const char *series,
                      const char *label, const double *x, const double *y,
                      size_t n)
{
    const style *s = style_of(style_i);
    use_style(s);
    polyline(x, y, n);
    /* markers on at most about 40 points, so that they stay apart */
    size_t every = n > 40 ? (n + 39) / 40 : 1;
    for (size_t i = 0; i < n; i += every)
        markers(s, marker, x + i, y + i, 1);
    add_legend(c, label, style_i, marker, 1);
    data_series(c, series, x, y, n);
}

void plot_legend_note(plot_ctx *c, const char *text)
{
    add_legend(c, text, PLOT_S_A, -1, 0);
}

void plot_hline(plot_ctx *c, int style_i, const char *label, double y)
{
    use_style(style_of(style_i));
    PLFLT xs[2] = {c->wx0, c->wx1}, ys[2] = {y, y};
    plline(2, xs, ys);
    add_legend(c, label, style_i, -1, 1);
}

void plot_note_box(plot_ctx *c, double rx, double ry, double just,
                   const char *text)
{
    const double size = 0.9;
    double ytop = c->ptop[c->panel];
    double px = c->left + rx * (c->right - c->left);
    double py = ytop - c->panel_h + ry * c->panel_h;
    double w = text_chars(text) * size * c->ch_x, pad = 0.4 * c->ch_x;
    double h = 0.75 * size * c->ch_y;
    PLFLT xs[5] = {px - just * w - pad, px + (1.0 - just) * w + pad, 0, 0, 0};
    xs[2] = xs[1];
    xs[3] = xs[4] = xs[0];
    PLFLT ys[5] = {py - h, py - h, py + h, py + h, py - h};
    plvpor(0.0, 1.0, 0.0, 1.0);
    plwind(0.0, 1.0, 0.0, 1.0);
    plcol0(COL_BG);
    plpsty(0);
    plfill(4, xs, ys);
    plcol0(COL_REF);
    pllsty(1);
    plwidth(0.8);
    plline(5, xs, ys);
    plcol0(COL_FG);
    chr_size(size);
    plptex(px, py, 1.0, 0.0, just, text);
    chr_size(1.0);
    plvpor(c->left, c->right, ytop - c->panel_h, ytop);
    plwind(c->wx0, c->wx1, c->wy0, c->wy1);
}

void plot_xspan(plot_ctx *c, double x0, double x1, const char *label)
{
    double a = x0 > c->wx0 ? x0 : c->wx0, b = x1 < c->wx1 ? x1 : c->wx1;
    if (b > a) {
        PLFLT xs[4] = {a, b, b, a}, ys[4] = {c->wy0, c->wy0, c->wy1, c->wy1};
        plcol0(COL_SHADE);
        plpsty(0);
        plfill(4, xs, ys);
        /* the span's edges, so that it shows on paper that drops the fill */
        plcol0(COL_REF);
        pllsty(1);
        plwidth(1.0);
        PLFLT ex[2] = {a, a}, ey[2] = {c->wy0, c->wy1};
        plline(2, ex, ey);
        ex[0] = ex[1] = b;
        plline(2, ex, ey);
        if (c->grid) { /* the grid again, over the fill */
            plcol0(COL_GRID);
            plwidth(0.8);
            plbox("g", c->xtick, 0, "g", c->ytick, 0);
        }
    }
    add_legend(c, label, PLOT_S_REF, -1, 2);
}

void plot_note(plot_ctx *c, double rx, double ry, double just, const char *text)
{
    plcol0(COL_FG);
    chr_size(0.9);
    plptex(c->wx0 + rx * (c->wx1 - c->wx0), c->wy0 + ry * (c->wy1 - c->wy0),
           1.0, 0.0, just, text);
    chr_size(1.0);
}

/* ---- maps --------------------------------------------------------------- */

typedef struct grid_map {
    double x0, dx, y0, dy;
} grid_map;

static void grid_to_world(PLFLT x, PLFLT y, PLFLT *tx, PLFLT *ty, PLPointer p)
{
    const grid_map *g = p;
    *tx = g->x0 + x * g->dx;
    *ty = g->y0 + y * g->dy;
}

/* Row pointers of z for PLplot's matrix arguments; NULL on no memory. */
static const PLFLT **rows_of(const double *z, int nx, int ny)
{
    const PLFLT **r = malloc((size_t)nx * sizeof *r);
    for (int i = 0; r && i < nx; i++)
        r[i] = z + (size_t)i * (size_t)ny;
    return r;
}

void plot_shades(plot_ctx *c, const double *z, int nx, int ny, double x0,
                 double x1, double y0, double y1, const double *lev, int nlev)
{
    (void)c;
    if (nlev < 2 || nx < 2 || ny < 2)
        return;
    /* clamp into the levels so that the end bands take what lies beyond */
    size_t n = (size_t)nx * (size_t)ny;
    double *zz = malloc(n * sizeof *zz);
    const PLFLT **r = zz ? rows_of(zz, nx, ny) : NULL;
    if (!r) {
        free(zz);
        return;
    }
    double eps = 1e-9 * (lev[nlev - 1] - lev[0]);
    for (size_t k = 0; k < n; k++) {
        double v = z[k];
        zz[k] = v < lev[0] + eps ? lev[0] + eps
                : v > lev[nlev - 1] - eps ? lev[nlev - 1] - eps : v;
    }
    plshades(r, nx, ny, NULL, x0, x1, y0, y1, lev, nlev, 1.0, 0, 0.0, plfill,
             1, NULL, NULL);
    free(r);
    free(zz);
}

void plot_contours(plot_ctx *c, const double *z, int nx, int ny, double x0,
                   double x1, double y0, double y1, const double *lev,
                   int nlev, int digits)
{
    (void)c;
    if (nlev < 1 || nx < 2 || ny < 2)
        return;
    const PLFLT **r = rows_of(z, nx, ny);
    if (!r)
        return;
    grid_map g = {x0, (x1 - x0) / (nx - 1), y0, (y1 - y0) / (ny - 1)};
    plcol0(COL_FG);
    pllsty(1);
    plwidth(0.9);
    chr_size(0.75);
    if (digits > 0) {
        pl_setcontlabelformat(3, digits);
        pl_setcontlabelparam(0.006, 0.5, 0.25, 1);
    }
    plcont(r, nx, ny, 1, nx, 1, ny, lev, nlev, grid_to_world, &g);
    pl_setcontlabelparam(0.006, 0.5, 0.25, 0);
    chr_size(1.0);
    free(r);
}

void plot_colorbar(plot_ctx *c, const char *title, const double *lev,
                   int nlev, const char *fmt, int centres)
{
    int nb = nlev - 1;
    if (nb < 1)
        return;
    double ytop = c->ptop[c->panel];
    double x0 = c->right + 1.3 * c->ch_x, x1 = x0 + 1.5 * c->ch_x;
    double y1 = ytop - 0.4 * c->ch_y, y0 = ytop - c->panel_h;
    plvpor(x0, x1, y0, y1);
    plwind(0.0, 1.0, 0.0, nb);
    plpsty(0);
    for (int k = 0; k < nb; k++) {
        plcol1(nb > 1 ? (double)k / (nb - 1) : 0.5);
        PLFLT xs[4] = {0, 1, 1, 0}, ys[4] = {k, k, k + 1, k + 1};
        plfill(4, xs, ys);
    }
    plcol0(COL_FG);
    pllsty(1);
    plwidth(1.0);
    plbox("bc", 0, 0, "bc", 0, 0);
    chr_size(0.8);
    int nl = centres ? nb : nlev;
    /* no more labels than fit: every step-th */
    int step = 1;
    double room = (y1 - y0) / c->ch_y / 0.8; /* label heights available */
    while (nl / step > room / 1.25)
        step++;
    for (int k = 0; k < nl; k += step) {
        char text[64];
        double v = centres ? 0.5 * (lev[k] + lev[k + 1]) : lev[k];
        /* halves round up, as PLplot's contour labels do */
        snprintf(text, sizeof text, fmt, v + 1e-9 * fabs(v));
        double y = centres ? k + 0.5 : k;
        plmtex("rv", 0.5, y / nb, 0.0, text);
    }
    chr_size(0.9);
    plmtex("t", 1.6, 0.0, 0.0, title);
    chr_size(1.0);
    /* back to the panel */
    plvpor(c->left, c->right, ytop - c->panel_h, ytop);
    plwind(c->wx0, c->wx1, c->wy0, c->wy1);
}

void plot_mask(plot_ctx *c, const double *x, const double *y, int n)
{
    (void)c;
    if (n < 3)
        return;
    plcol0(COL_BG);
    plpsty(0);
    plfill(n, x, y);
}

void plot_cell(plot_ctx *c, double x0, double x1, double y0, double y1,
               double z, const double *lev, int nlev)
{
    (void)c;
    if (nlev < 2)
        return;
    int k = 0;
    while (k < nlev - 2 && z >= lev[k + 1])
        k++;
    plcol1(nlev > 2 ? (double)k / (nlev - 2) : 0.5);
    plpsty(0);
    PLFLT xs[4] = {x0, x1, x1, x0}, ys[4] = {y0, y0, y1, y1};
    plfill(4, xs, ys);
}

/* Whether PLplot can load a file driver: asked before plsdev, which on an
 * unknown device prompts on the terminal for another. */
static int have_device(const char *name)
{
    enum { MAXDEV = 128 };
    const char *menu_a[MAXDEV], *dev_a[MAXDEV];
    const char **menu = menu_a, **dev = dev_a;
    int n = MAXDEV;
    plgFileDevs(&menu, &dev, &n);
    for (int k = 0; k < n; k++)
        if (dev[k] && strcmp(dev[k], name) == 0)
            return 1;
    return 0;
}

/* ---- one figure --------------------------------------------------------- */

int plot_figure(const plot_kind *k, const plot_input *in, const char *path,
                int format, int width, int height, FILE *data, char *why,
                size_t nwhy)
{
    if (why && nwhy)
        why[0] = '\0';
    if (k->check && k->check(in, why, nwhy))
        return PLOT_E_INPUT;
    if (format < 0 || format >= PLOT_NFORMATS)
        format = PLOT_PNG;
    /* the output module's unique temporary, which PLplot writes by name;
     * made first, since PLplot asks on the terminal for another name when
     * it cannot open a file, then exits */
    if (strcmp(path, "-") == 0) {
        fprintf(stderr, "levsim: -: a figure is written to a file, not to "
                        "standard output: give a file name\n");
        return PLOT_E_OUTPUT;
    }
    cli_out o;
    if (cli_out_open(&o, path))
        return PLOT_E_OUTPUT;
    cli_out_release(&o);
    const char *tmp = o.tmp;

    if (!have_device(FORMAT_DEVICE[format])) {
        cli_out_abort(&o);
        fprintf(stderr, "levsim: %s: PLplot has no %s driver here: install its "
                "cairo drivers (Debian: plplot-driver-cairo)\n", path,
                FORMAT_DEVICE[format]);
        return PLOT_E_OUTPUT;
    }
    set_palette();
    plsdev(FORMAT_DEVICE[format]);
    plsfnam(tmp);
    plspage(0.0, 0.0, width, height, 0, 0);
    plinit();
    set_scale(0);
    plot_ctx c;
    memset(&c, 0, sizeof c);
    c.data = data;
    k->draw(&c, in);
    plend1();

    return cli_out_commit(&o) ? PLOT_E_OUTPUT : PLOT_OK;
}

#else /* built without PLplot: the figures are not available */

typedef int plot_unavailable_;

#endif
