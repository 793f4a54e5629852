/* Vehicle files: the TOML reading (a strict subset), text -> sections,
 * keys and values.  The lexer reads line ends, blanks and comments,
 * strings, numbers as TOML writes them, arrays and maps into c->val; the
 * statements loop reads the section headers, `base = "NAME"` and the
 * key = value lines, and hands every value to vt_apply (vehicle_file.c).
 * The key table is vehicle_keys.c. */
#include "vehicle_parse.h"
#include "vehicle_text.h"

#include <ctype.h>
#include <stddef.h>
#include <string.h>

/* ------------------------------------------------------------------ */
/* Small text helpers                                                   */
/* ------------------------------------------------------------------ */

static int is_bare(char ch)
{
    unsigned char u = (unsigned char)ch;
    return isalnum(u) || ch == '_' || ch == '-';
}

/* end of a number or word token */
static int is_delim(char ch)
{
    return ch == '\0' || ch == ' ' || ch == '\t' || ch == '\r' ||
           ch == '\n' || ch == '#' || ch == ',' || ch == ']' || ch == '[';
}

/* 1 when s[0..len) is a TOML decimal integer or float: an optional sign,
 * "0" or a digit string without a leading zero, then a fraction (a dot with
 * digits on both sides) and/or an exponent; or TOML's inf / nan.  No
 * underscores (a levsim restriction), no hex, octal or binary. */
static int toml_number(const char *s, size_t len)
{
    size_t i = 0;
    if (i < len && (s[i] == '+' || s[i] == '-'))
        i++;
    if (len - i == 3 && (memcmp(s + i, "inf", 3) == 0 || memcmp(s + i, "nan", 3) == 0))
        return 1;
    size_t d0 = i;
    while (i < len && isdigit((unsigned char)s[i]))
        i++;
    if (i == d0 || (s[d0] == '0' && i - d0 > 1))
        return 0; /* no digit, or a leading zero */
    if (i < len && s[i] == '.') {
        size_t f0 = ++i;
        while (i < len && isdigit((unsigned char)s[i]))
            i++;
        if (i == f0)
            return 0; /* "9." */
    }
    if (i < len && (s[i] == 'e' || s[i] == 'E')) {
        i++;
        if (i < len && (s[i] == '+' || s[i] == '-'))
            i++;
        size_t e0 = i;
        while (i < len && isdigit((unsigned char)s[i]))
            i++;
        if (i == e0)
            return 0;
    }
    return i == len;
}

int vt_scan_number(const char *s, size_t len, double *x)
{
    /* the TOML grammar is checked by the caller (toml_number) where it
     * applies; the value is read whatever the C locale */
    if (len == 0 || len >= 80)
        return 1;
    return lev_scan_double(s, len, x);
}

/* ------------------------------------------------------------------ */
/* Lexer                                                                */
/* ------------------------------------------------------------------ */

void vt_skip_blank(ctx *c)
{
    while (*c->p == ' ' || *c->p == '\t')
        c->p++;
}

static int at_line_end(const ctx *c)
{
    char ch = *c->p;
    return ch == '\0' || ch == '\n' || ch == '#' ||
           (ch == '\r' && c->p[1] == '\n');
}

/* Consumes one line end; at '\0' does nothing. */
static int newline(ctx *c, const char *field)
{
    if (*c->p == '\r') {
        if (c->p[1] != '\n')
            return vt_fail_at(c, LEV_E_PARSE, c->lineno, field,
                              "carriage return without a line feed");
        c->p++;
    }
    if (*c->p == '\n') {
        c->p++;
        c->lineno++;
    }
    return LEV_OK;
}

static void skip_comment(ctx *c)
{
    if (*c->p == '#')
        while (*c->p && *c->p != '\n' && *c->p != '\r')
            c->p++;
}

/* After a statement: blanks, an optional comment, then the line end. */
static int end_statement(ctx *c, const char *field, const char *after)
{
    vt_skip_blank(c);
    skip_comment(c);
    if (*c->p == '\0')
        return LEV_OK;
    if (*c->p == '\n' || *c->p == '\r')
        return newline(c, field);
    const char *s = c->p;
    size_t n = 0;
    while (s[n] && s[n] != '\n' && s[n] != '\r' && n < 40)
        n++;
    /* "mass_kg = 898,5": say what the ',5' most likely is */
    int comma = s[0] == ',' && isdigit((unsigned char)s[1]) &&
                c->val.kind == V_NUM && strcmp(after, "the value") == 0;
    return vt_fail_at(c, LEV_E_PARSE, c->lineno, field,
                      "unexpected text after %s: '%.*s'%s", after, (int)n, s,
                      comma ? " (a decimal comma? write decimals with '.')"
                            : "");
}

/* Inside arrays: blanks, comments and line ends. */
static int skip_space_nl(ctx *c, const char *field)
{
    for (;;) {
        vt_skip_blank(c);
        skip_comment(c);
        if (*c->p == '\n' || *c->p == '\r') {
            int st = newline(c, field);
            if (st)
                return st;
            continue;
        }
        return LEV_OK;
    }
}

static void put_utf8(unsigned long cp, char *out, size_t *n)
{
    if (cp < 0x80) {
        out[(*n)++] = (char)cp;
    } else if (cp < 0x800) {
        out[(*n)++] = (char)(0xC0 | (cp >> 6));
        out[(*n)++] = (char)(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
        out[(*n)++] = (char)(0xE0 | (cp >> 12));
        out[(*n)++] = (char)(0x80 | ((cp >> 6) & 0x3F));
        out[(*n)++] = (char)(0x80 | (cp & 0x3F));
    } else {
        out[(*n)++] = (char)(0xF0 | (cp >> 18));
        out[(*n)++] = (char)(0x80 | ((cp >> 12) & 0x3F));
        out[(*n)++] = (char)(0x80 | ((cp >> 6) & 0x3F));
        out[(*n)++] = (char)(0x80 | (cp & 0x3F));
    }
}

/* A "basic" (escapes) or 'literal' string on one line. */
static int read_string(ctx *c, const char *field)
{
    value *v = &c->val;
    char quote = *c->p++;
    int line = c->lineno;
    size_t n = 0;
    for (;;) {
        unsigned char ch = (unsigned char)*c->p;
        if (ch == '\0' || ch == '\n' || ch == '\r')
            return vt_fail_at(c, LEV_E_PARSE, line, field,
                              "unterminated string: no closing %c on the line",
                              quote);
        if (ch == (unsigned char)quote) {
            c->p++;
            break;
        }
        if ((ch < 0x20 && ch != '\t') || ch == 0x7F)
            return vt_fail_at(c, LEV_E_PARSE, line, field,
                              "control character 0x%02X in a string", ch);
        if (n + 5 >= MAX_STR)
            return vt_fail_at(c, LEV_E_PARSE, line, field,
                              "string too long (at most %d bytes)",
                              MAX_STR - 5);
        if (quote == '"' && ch == '\\') {
            char e = c->p[1];
            c->p += 2;
            switch (e) {
            case 'b': v->str[n++] = '\b'; break;
            case 't': v->str[n++] = '\t'; break;
            case 'n': v->str[n++] = '\n'; break;
            case 'f': v->str[n++] = '\f'; break;
            case 'r': v->str[n++] = '\r'; break;
            case '"': v->str[n++] = '"'; break;
            case '\\': v->str[n++] = '\\'; break;
            case 'u':
            case 'U': {
                int digits = e == 'u' ? 4 : 8;
                unsigned long cp = 0;
                for (int i = 0; i < digits; i++) {
                    char h = c->p[i];
                    if (!isxdigit((unsigned char)h))
                        return vt_fail_at(c, LEV_E_PARSE, line, field,
                                          "\\%c needs %d hex digits", e,
                                          digits);
                    cp = cp * 16 + (unsigned long)(isdigit((unsigned char)h)
                                                       ? h - '0'
                                                       : tolower((unsigned char)h) - 'a' + 10);
                }
                c->p += digits;
                if (cp == 0 || (cp >= 0xD800 && cp <= 0xDFFF) || cp > 0x10FFFF)
                    return vt_fail_at(c, LEV_E_PARSE, line, field,
                                      "\\%c escape U+%04lX is not allowed",
                                      e, cp);
                put_utf8(cp, v->str, &n);
                break;
            }
            default:
                return vt_fail_at(c, LEV_E_PARSE, line, field,
                                  "invalid escape '\\%c' in a string",
                                  e ? e : '0');
            }
            continue;
        }
        v->str[n++] = (char)ch;
        c->p++;
    }
    v->str[n] = '\0';
    v->kind = V_STR;
    return LEV_OK;
}

static int unterminated(ctx *c, int open_line, const char *field)
{
    return vt_fail_at(c, LEV_E_PARSE, open_line, field,
                      "unterminated array: no ']' for the '[' on line %d",
                      open_line);
}

/* Numbers up to ']' (the '[' is consumed).  At most `max` of them. */
static int read_numbers(ctx *c, const char *field, int open_line, int max,
                        double *d, int *dline, int *count, const char *what)
{
    int n = 0;
    *count = 0;
    for (;;) {
        int st = skip_space_nl(c, field);
        if (st)
            return st;
        char ch = *c->p;
        if (ch == '\0')
            return unterminated(c, open_line, field);
        if (ch == ']') {
            c->p++;
            *count = n;
            return LEV_OK;
        }
        if (ch == '[')
            return vt_fail_at(c, LEV_E_PARSE, c->lineno, field,
                              "element %d: expected a number, got an array "
                              "(arrays nest at most two deep)",
                              n + 1);
        if (ch == '"' || ch == '\'')
            return vt_fail_at(c, LEV_E_PARSE, c->lineno, field,
                              "element %d: expected a number, got a string",
                              n + 1);
        if (ch == ',')
            return vt_fail_at(c, LEV_E_PARSE, c->lineno, field,
                              "element %d: missing value before ','", n + 1);
        int el_line = c->lineno;
        const char *s = c->p;
        while (!is_delim(*c->p))
            c->p++;
        size_t len = (size_t)(c->p - s);
        double x = 0.0;
        int r = toml_number(s, len) ? vt_scan_number(s, len, &x) : 1;
        if (r == 1)
            return vt_fail_at(c, LEV_E_PARSE, el_line, field,
                              "element %d: expected a number as TOML writes "
                              "one (e.g. 12, -0.5, 1e-3; no leading zero, "
                              "digits on both sides of the dot), got '%.*s'",
                              n + 1, len > 40 ? 40 : (int)len, s);
        if (r == 2)
            return vt_fail_at(c, LEV_E_INVALID, el_line, field,
                              "element %d is NaN: only finite numbers are "
                              "allowed",
                              n + 1);
        if (r == 3)
            return vt_fail_at(c, LEV_E_INVALID, el_line, field,
                              "element %d is infinite or beyond the range of "
                              "a double",
                              n + 1);
        if (n == max)
            return vt_fail_at(c, LEV_E_RANGE, el_line, field,
                              "too many values: at most %d %s", max, what);
        d[n] = x;
        dline[n] = el_line;
        n++;
        st = skip_space_nl(c, field);
        if (st)
            return st;
        ch = *c->p;
        if (ch == ',') {
            c->p++;
            continue;
        }
        if (ch == ']') {
            c->p++;
            *count = n;
            return LEV_OK;
        }
        if (ch == '\0')
            return unterminated(c, open_line, field);
        return vt_fail_at(c, LEV_E_PARSE, c->lineno, field,
                          "expected ',' or ']' after element %d (is the '[' "
                          "on line %d missing its ']'?)",
                          n, open_line);
    }
}

static int read_array(ctx *c, int key, const char *field)
{
    value *v = &c->val;
    int open_line = c->lineno;
    c->p++;
    int st = skip_space_nl(c, field);
    if (st)
        return st;
    if (vt_keys[key].type == T_ARR1) {
        if (*c->p == '[')
            return vt_fail_at(c, LEV_E_PARSE, c->lineno, field,
                              "expected an array of numbers, got an array of "
                              "arrays");
        v->kind = V_ARR1;
        st = read_numbers(c, field, open_line, LEV_TABLE1_MAX, v->d, v->dline,
                          &v->n, "in a table");
        if (!st && v->n == 0)
            return vt_fail_at(c, LEV_E_PARSE, open_line, field,
                              "empty array: give at least one value");
        return st;
    }
    v->kind = V_ARR2;
    v->rows = v->cols = 0;
    if (*c->p != '[' && *c->p != ']' && *c->p != '\0')
        return vt_fail_at(c, LEV_E_PARSE, c->lineno, field,
                          "expected a map: an array of rows, [[...], [...]]");
    for (;;) {
        st = skip_space_nl(c, field);
        if (st)
            return st;
        char ch = *c->p;
        if (ch == '\0')
            return unterminated(c, open_line, field);
        if (ch == ']') {
            c->p++;
            break;
        }
        if (ch != '[')
            return vt_fail_at(c, LEV_E_PARSE, c->lineno, field,
                              "row %d: expected a row '[...]' of the map",
                              v->rows + 1);
        if (v->rows == LEV_TABLE2_MAX)
            return vt_fail_at(c, LEV_E_RANGE, c->lineno, field,
                              "too many rows: at most %d", LEV_TABLE2_MAX);
        int row_line = c->lineno;
        c->p++;
        int n = 0;
        st = read_numbers(c, field, row_line, LEV_TABLE2_MAX, v->rowbuf,
                          v->rowline, &n, "in a row");
        if (st)
            return st;
        if (n == 0)
            return vt_fail_at(c, LEV_E_PARSE, row_line, field,
                              "row %d is empty", v->rows + 1);
        if (v->rows == 0)
            v->cols = n;
        else if (n != v->cols)
            return vt_fail_at(c, LEV_E_PARSE, row_line, field,
                              "ragged map: row %d has %d value%s, row 1 has %d",
                              v->rows + 1, n, n == 1 ? "" : "s", v->cols);
        for (int j = 0; j < n; j++) {
            v->d[v->rows * v->cols + j] = v->rowbuf[j];
            v->dline[v->rows * v->cols + j] = v->rowline[j];
        }
        v->rline[v->rows++] = row_line;
        st = skip_space_nl(c, field);
        if (st)
            return st;
        ch = *c->p;
        if (ch == ',') {
            c->p++;
            continue;
        }
        if (ch == ']') {
            c->p++;
            break;
        }
        if (ch == '\0')
            return unterminated(c, open_line, field);
        return vt_fail_at(c, LEV_E_PARSE, c->lineno, field,
                          "expected ',' or ']' after row %d (is the '[' on "
                          "line %d missing its ']'?)",
                          v->rows, open_line);
    }
    if (v->rows == 0)
        return vt_fail_at(c, LEV_E_PARSE, open_line, field,
                          "empty map: give at least one row");
    return LEV_OK;
}

/* Reads the value at c->p for `key`.  `raw_strings`: a string key takes
 * the rest of the text as it is when it is not quoted (--set). */
int vt_read_value(ctx *c, int key, int raw_strings)
{
    value *v = &c->val;
    char field[96];
    vt_key_field(key, field, sizeof field);
    char ch = *c->p;
    if (ch == '[') {
        if (vt_keys[key].type != T_ARR1 && vt_keys[key].type != T_ARR2)
            return vt_fail_at(c, LEV_E_PARSE, c->lineno, field,
                              "expected %s, got an array",
                              vt_type_name(vt_keys[key].type));
        return read_array(c, key, field);
    }
    if (ch == '"' || ch == '\'')
        return read_string(c, field);
    if (raw_strings && vt_keys[key].type == T_STR) {
        size_t n = strlen(c->p);
        while (n > 0 && isspace((unsigned char)c->p[n - 1]))
            n--;
        if (n >= MAX_STR - 5)
            return vt_fail_at(c, LEV_E_PARSE, 0, field,
                              "string too long (at most %d bytes)",
                              MAX_STR - 5);
        memcpy(v->str, c->p, n);
        v->str[n] = '\0';
        c->p += n;
        v->kind = V_STR;
        return LEV_OK;
    }
    const char *s = c->p;
    while (!is_delim(*c->p))
        c->p++;
    size_t len = (size_t)(c->p - s);
    if (len == 0)
        return vt_fail_at(c, LEV_E_PARSE, c->lineno, field,
                          "expected a value, got '%c'", *s);
    size_t keep = len < MAX_STR - 1 ? len : MAX_STR - 1;
    memcpy(v->str, s, keep);
    v->str[keep] = '\0';
    if (strcmp(v->str, "true") == 0 || strcmp(v->str, "false") == 0) {
        v->kind = V_BOOL;
        return LEV_OK;
    }
    int r = vt_scan_number(s, len, &v->num);
    /* what starts as a number must be one as TOML writes it (0x1p10, 9.,
     * 0900 are not) */
    int numeric = isdigit((unsigned char)s[0]) ||
                  (len > 1 && (s[0] == '+' || s[0] == '-' || s[0] == '.') &&
                   (isdigit((unsigned char)s[1]) || s[1] == '.'));
    for (size_t i = 0; numeric && i < len; i++)
        numeric = isxdigit((unsigned char)s[i]) || strchr("+-.xXpP", s[i]);
    if ((r != 1 || numeric) && !toml_number(s, len))
        return vt_fail_at(c, LEV_E_PARSE, c->lineno, field,
                          "'%s' is not a number as TOML writes one (e.g. "
                          "12, -0.5, 1e-3; no leading zero, digits on both "
                          "sides of the dot, no hexadecimal)",
                          v->str);
    if (r == 2)
        return vt_fail_at(c, LEV_E_INVALID, c->lineno, field,
                          "NaN is not allowed: give a finite number");
    if (r == 3)
        return vt_fail_at(c, LEV_E_INVALID, c->lineno, field,
                          "'%s' is infinite or beyond the range of a double: "
                          "give a finite number",
                          v->str);
    v->kind = r == 0 ? V_NUM : V_WORD;
    return LEV_OK;
}

/* ------------------------------------------------------------------ */
/* Statements                                                           */
/* ------------------------------------------------------------------ */

static int section_header(ctx *c, int *sect)
{
    int line = c->lineno;
    c->p++;
    if (*c->p == '[')
        return vt_fail_at(c, LEV_E_PARSE, line, "",
                          "arrays of tables ([[...]]) are not supported");
    const char *s = c->p;
    while (*c->p && *c->p != ']' && *c->p != '\n' && *c->p != '\r' &&
           *c->p != '#')
        c->p++;
    if (*c->p != ']')
        return vt_fail_at(c, LEV_E_PARSE, line, "",
                          "section header without its closing ']'");
    const char *e = c->p;
    c->p++;
    while (s < e && (*s == ' ' || *s == '\t'))
        s++;
    while (e > s && (e[-1] == ' ' || e[-1] == '\t'))
        e--;
    char name[64];
    size_t n = (size_t)(e - s);
    if (n == 0)
        return vt_fail_at(c, LEV_E_PARSE, line, "", "empty section name");
    if (n >= sizeof name)
        n = sizeof name - 1;
    memcpy(name, s, n);
    name[n] = '\0';
    for (size_t i = 0; i < n; i++)
        if (!is_bare(name[i]) && name[i] != '.')
            return vt_fail_at(c, LEV_E_PARSE, line, "",
                              "invalid section name [%s]", name);
    int found = vt_find_section(name);
    if (found < 0)
        return vt_unknown_section(c, line, name);
    if (c->section_line[found])
        return vt_fail_at(c, LEV_E_PARSE, line, "",
                          "section [%s] appears twice (first on line %d)", name,
                          c->section_line[found]);
    c->section_line[found] = line;
    *sect = found;
    return end_statement(c, "", "the section header");
}

/* `base = "NAME"` before any section: the file starts from that preset
 * (in place of the base the caller gave), so that a car's file does not
 * inherit the quadricycle's values it leaves out. */
static int base_key(ctx *c, int line)
{
    if (c->base_line)
        return vt_fail_at(c, LEV_E_PARSE, line, "base",
                          "duplicate key (first given on line %d)",
                          c->base_line);
    if (c->set_mode)
        return vt_fail_at(c, LEV_E_PARSE, line, "base",
                          "base names the preset a vehicle file starts from: "
                          "give it with --vehicle, not --set");
    vt_skip_blank(c);
    if (*c->p != '=')
        return vt_fail_at(c, LEV_E_PARSE, line, "base",
                          "expected '=' after the key");
    c->p++;
    vt_skip_blank(c);
    if (*c->p != '"' && *c->p != '\'')
        return vt_fail_at(c, LEV_E_PARSE, line, "base",
                          "expected a preset name in quotes, e.g. "
                          "base = \"changchun\"");
    int st = read_string(c, "base");
    if (st)
        return st;
    lev_error perr;
    lev_error_clear(&perr);
    if (lev_vehicle_preset(c->val.str, &c->defbase, &perr)) {
        const char *msg = perr.message;
        size_t nf = strlen(perr.field);
        if (nf && strncmp(msg, perr.field, nf) == 0 && msg[nf] == ':')
            msg += nf + 2; /* the preset's own "vehicle: " */
        return vt_fail_at(c, LEV_E_UNKNOWN, line, "base", "%s", msg);
    }
    c->base = &c->defbase;
    memcpy(&c->work, c->base, sizeof c->work);
    c->base_line = line;
    c->base_thesis = strcmp(c->val.str, "quadricycle") == 0 ||
                     strcmp(c->val.str, "quadricycle-initial") == 0;
    return end_statement(c, "base", "the value");
}

static int key_value(ctx *c, int sect)
{
    int line = c->lineno;
    const char *s = c->p;
    while (is_bare(*c->p))
        c->p++;
    char name[96];
    size_t n = (size_t)(c->p - s);
    if (n >= sizeof name)
        return vt_fail_at(c, LEV_E_PARSE, line, "",
                          "key too long: '%.40s...'", s);
    memcpy(name, s, n);
    name[n] = '\0';
    if (sect < 0 && strcmp(name, "base") == 0)
        return base_key(c, line);
    if (sect < 0) {
        for (int k = 0; k < K_COUNT; k++)
            if (strcmp(vt_keys[k].key, name) == 0)
                return vt_fail_at(c, LEV_E_PARSE, line, name,
                                  "key '%s' comes before any section header "
                                  "(it belongs in [%s])",
                                  name, vt_section_names[vt_keys[k].sect]);
        return vt_fail_at(c, LEV_E_PARSE, line, name,
                          "key '%s' comes before any section header", name);
    }
    if (*c->p == '.')
        return vt_fail_at(c, LEV_E_PARSE, line, name,
                          "dotted keys are not supported: put the key under "
                          "its [section] header");
    int key = vt_find_key(sect, name);
    if (key < 0)
        return vt_unknown_key(c, line, sect, name);
    char field[96];
    vt_key_field(key, field, sizeof field);
    vt_skip_blank(c);
    if (*c->p != '=')
        return vt_fail_at(c, LEV_E_PARSE, line, field,
                          "expected '=' after the key");
    c->p++;
    vt_skip_blank(c);
    if (at_line_end(c))
        return vt_fail_at(c, LEV_E_PARSE, line, field,
                          "missing value after '='");
    if (c->given[key])
        return vt_fail_at(c, LEV_E_PARSE, line, field,
                          "duplicate key (first given on line %d)",
                          c->line[key]);
    int st = vt_read_value(c, key, 0);
    if (!st)
        st = vt_apply(c, key, line);
    if (!st)
        st = end_statement(c, field, "the value");
    return st;
}

/* The line of the first byte of text that is not UTF-8 (overlong forms,
 * surrogates and code points above U+10FFFF included), 0 when all is. */
static int bad_utf8_line(const char *text)
{
    const unsigned char *p = (const unsigned char *)text;
    int line = 1;
    while (*p) {
        unsigned c = *p;
        int n = c < 0x80 ? 1 : (c & 0xE0) == 0xC0 ? 2 : (c & 0xF0) == 0xE0 ? 3
                : (c & 0xF8) == 0xF0 ? 4 : 0;
        if (n == 0)
            return line;
        unsigned cp = n == 1 ? c : c & (0x7Fu >> n);
        for (int k = 1; k < n; k++) {
            if ((p[k] & 0xC0) != 0x80)
                return line;
            cp = cp << 6 | (p[k] & 0x3F);
        }
        static const unsigned MIN[5] = {0, 0, 0x80, 0x800, 0x10000};
        if (cp < MIN[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))
            return line;
        line += c == '\n';
        p += n;
    }
    return 0;
}

int vt_parse_statements(ctx *c, const char *text)
{
    c->p = text;
    c->lineno = 1;
    if ((unsigned char)c->p[0] == 0xEF && (unsigned char)c->p[1] == 0xBB &&
        (unsigned char)c->p[2] == 0xBF)
        return vt_fail_at(c, LEV_E_PARSE, 1, "",
                          "the file starts with a byte-order mark, which TOML "
                          "does not allow: save it as UTF-8 without one");
    int bad = c->set_mode ? 0 : bad_utf8_line(text);
    if (bad)
        return vt_fail_at(c, LEV_E_PARSE, bad, "",
                          "a byte that is not UTF-8: a vehicle file is UTF-8 "
                          "text (TOML)");
    int sect = -1;
    for (;;) {
        vt_skip_blank(c);
        char ch = *c->p;
        int st;
        if (ch == '\0')
            return LEV_OK;
        if (ch == '#' || ch == '\n' || ch == '\r')
            st = end_statement(c, "", "a comment");
        else if (ch == '[')
            st = section_header(c, &sect);
        else if (is_bare(ch))
            st = key_value(c, sect);
        else if (ch == '"' || ch == '\'')
            st = vt_fail_at(c, LEV_E_PARSE, c->lineno, "",
                            "quoted keys are not supported");
        else if (isprint((unsigned char)ch))
            st = vt_fail_at(c, LEV_E_PARSE, c->lineno, "",
                            "unexpected character '%c'", ch);
        else
            st = vt_fail_at(c, LEV_E_PARSE, c->lineno, "",
                            "unexpected byte 0x%02X", (unsigned char)ch);
        if (st)
            return st;
    }
}
