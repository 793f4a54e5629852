/* The CSV dialect of csv.h: one reader for every table levsim reads. */
#include "csv.h"

#include <string.h>

static int blank(char ch)
{
    return ch == ' ' || ch == '\t';
}

void csv_start(csv_reader *r, const char *text, const char *file)
{
    memset(r, 0, sizeof *r);
    r->file = file ? file : "";
    r->p = text ? text : "";
    if ((unsigned char)r->p[0] == 0xEF && (unsigned char)r->p[1] == 0xBB &&
        (unsigned char)r->p[2] == 0xBF)
        r->p += 3;
    r->next_line = 1;
    r->rec_b = r->rec_e = r->p;
}

/* The end of the line that starts at p (at '\r', '\n' or NUL). */
static const char *line_end(const char *p)
{
    while (*p && *p != '\n' && *p != '\r')
        p++;
    return p;
}

static const char *after_break(const char *e)
{
    if (*e == '\r')
        return e[1] == '\n' ? e + 2 : e + 1;
    return *e == '\n' ? e + 1 : e;
}

int csv_next(csv_reader *r, csv_field *f, int max, int *nf, lev_error *err)
{
    *nf = 0;
    for (;;) {
        if (!*r->p) {
            r->rec_b = r->rec_e = r->p;
            return LEV_OK;
        }
        const char *b = r->p, *e = line_end(b);
        r->line = r->next_line++;
        r->p = after_break(e);
        const char *q = b;
        while (q < e && blank(*q))
            q++;
        if (q == e || *q == '#')
            continue;
        r->rec_b = b;
        r->rec_e = e;
        break;
    }

    const char *p = r->rec_b, *e = r->rec_e;
    int n = 0;
    for (;;) {
        while (p < e && blank(*p))
            p++;
        csv_field fd = {p, p, 0};
        if (p < e && *p == '"') {
            fd.quoted = 1;
            fd.b = ++p;
            for (;;) {
                if (p >= e)
                    return lev_fail(err, LEV_E_PARSE, r->file, r->line, "",
                                    "field %d: the quote that opens it does "
                                    "not close on this line (a quoted field "
                                    "may hold ',' but not a line break; a "
                                    "quote inside is written \"\")",
                                    n + 1);
                if (*p == '"' && p + 1 < e && p[1] == '"')
                    p += 2;
                else if (*p == '"')
                    break;
                else
                    p++;
            }
            fd.e = p++;
            while (p < e && blank(*p))
                p++;
            if (p < e && *p != ',')
                return lev_fail(err, LEV_E_PARSE, r->file, r->line, "",
                                "field %d: '%c' after its closing quote (only "
                                "blanks may come before the next ',')",
                                n + 1, *p);
        } else {
            while (p < e && *p != ',')
                p++;
            fd.e = p;
            while (fd.e > fd.b && blank(fd.e[-1]))
                fd.e--;
        }
        if (n < max)
            f[n] = fd;
        n++;
        if (p >= e)
            break;
        p++; /* the comma */
    }
    *nf = n;
    return LEV_OK;
}

void csv_text(const csv_field *f, char *dst, size_t size)
{
    if (!size)
        return;
    size_t k = 0;
    for (const char *p = f->b; p < f->e && k + 1 < size; p++) {
        dst[k++] = *p;
        if (f->quoted && *p == '"' && p + 1 < f->e && p[1] == '"')
            p++;
    }
    dst[k] = '\0';
}

int csv_number(const csv_field *f, double *x)
{
    return lev_scan_double(f->b, (size_t)(f->e - f->b), x);
}

const char *csv_other_separator(const csv_reader *r)
{
    size_t len = (size_t)(r->rec_e - r->rec_b);
    if (memchr(r->rec_b, ';', len))
        return "semicolon";
    if (memchr(r->rec_b, '\t', len))
        return "tab";
    return NULL;
}
