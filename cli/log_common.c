/* Shared pieces of levsim log, filter and cvt. */
#include "log_cli.h"
#include "validate_common.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int cli_log_mapping(const char *mapping_file, const cli_list *columns,
                    lev_log_mapping *m, lev_error *err)
{
    return vc_mapping(mapping_file, columns ? columns->item : NULL,
                      columns ? columns->n : 0, m, err);
}

int cli_log_read_clean(const char *path, const char *mapping_file,
                       const cli_list *columns, const lev_clean_options *co,
                       lev_log *raw, lev_log *clean, lev_clean_report *rep,
                       lev_error *err)
{
    lev_log_mapping m;
    memset(raw, 0, sizeof *raw);
    memset(clean, 0, sizeof *clean);
    memset(rep, 0, sizeof *rep);
    int rc = cli_log_mapping(mapping_file, columns, &m, err);
    if (!rc)
        rc = cli_note_input(path, err);
    if (!rc) /* "-": standard input */
        rc = lev_log_load(cli_input_path(path), &m, raw, err);
    if (!rc)
        rc = lev_log_clean(raw, co, clean, rep, err);
    return rc;
}

int cli_parse_filters(const char *cmd, const cli_list *specs, int thesis,
                      lev_filter_spec *chain, int *nchain)
{
    *nchain = 0;
    int total = (specs ? specs->n : 0) + (thesis ? 1 : 0);
    if (total > CLI_FILTERS_MAX) {
        fprintf(stderr, "levsim %s: at most %d filters in a chain\n", cmd,
                CLI_FILTERS_MAX);
        return -1;
    }
    lev_error err;
    lev_error_clear(&err);
    for (int i = 0; specs && i < specs->n; i++) {
        if (lev_filter_parse(specs->item[i], "--filter", &chain[*nchain],
                             &err)) {
            fprintf(stderr, "levsim %s: %s\n", cmd, err.message);
            return -1;
        }
        (*nchain)++;
    }
    if (thesis) {
        lev_filter_parse("thesis", "--thesis", &chain[*nchain], &err);
        (*nchain)++;
    }
    return 0;
}

void cli_filter_chain_text(const lev_filter_spec *chain, int n, char *buf,
                           size_t size)
{
    size_t used = 0;
    buf[0] = '\0';
    if (n == 0)
        snprintf(buf, size, "none");
    for (int i = 0; i < n && used < size; i++) {
        char one[64];
        lev_filter_format(&chain[i], one, sizeof one);
        used += (size_t)snprintf(buf + used, size - used, "%s%s",
                                 i ? " then " : "", one);
    }
}

void cli_print_filter_report(FILE *f, const char *chain_text,
                             const lev_filter_report *r)
{
    const double K = 3.6;
    double dd = r->distance_before_m > 0.0
                    ? 100.0 * (r->distance_after_m - r->distance_before_m) /
                          r->distance_before_m
                    : 0.0;
    fprintf(f, "filter %s on %zu samples\n", chain_text, r->n);
    fprintf(f, "  RMS change             %8.3f km/h   (largest %.2f km/h)\n",
            r->rms_change_mps * K, r->max_change_mps * K);
    fprintf(f, "  distance               %8.4f km -> %.4f km   (%+.3f %%)\n",
            r->distance_before_m / 1000.0, r->distance_after_m / 1000.0, dd);
    fprintf(f, "  peak acceleration      %8.3f m/s2 -> %.3f m/s2\n",
            r->accel_max_before_mps2, r->accel_max_after_mps2);
    fprintf(f, "  peak deceleration      %8.3f m/s2 -> %.3f m/s2\n",
            r->decel_max_before_mps2, r->decel_max_after_mps2);
    fprintf(f, "  Hampel replaced        %8zu points\n", r->n_replaced);
    fprintf(f, "  below 0 set to 0       %8zu points\n", r->n_clamped);
}

void cli_csv_num(FILE *f, double x)
{
    if (isfinite(x))
        cli_put_g10(f, x);
}

void cli_put_g10(FILE *f, double x)
{
    char buf[40];
    size_t n = lev_format_double(x, 10, buf);
    fwrite(buf, 1, n, f);
}

int cli_write_cycle_csv(const char *path, const double *time_s,
                        const double *speed_mps, const double *extra,
                        const char *extra_name, size_t n)
{
    cli_out o;
    if (cli_out_open(&o, path))
        return -1;
    FILE *f = o.f;
    fprintf(f, "time_s,speed_kmh%s%s\n", extra ? "," : "",
            extra ? extra_name : "");
    for (size_t i = 0; i < n; i++) {
        cli_csv_num(f, time_s[i] - time_s[0]);
        fputc(',', f);
        cli_csv_num(f, speed_mps[i] * 3.6);
        if (extra) {
            fputc(',', f);
            cli_csv_num(f, extra[i]);
        }
        fputc('\n', f);
    }
    return cli_out_close(&o);
}

void cli_part_path(const char *path, size_t part, char *buf, size_t size)
{
    const char *slash = strrchr(path, '/');
    const char *dot = strrchr(path, '.');
    if (!dot || (slash && dot < slash) || dot == path ||
        (slash && dot == slash + 1))
        dot = path + strlen(path);
    snprintf(buf, size, "%.*s_part%zu%s", (int)(dot - path), path, part, dot);
}
