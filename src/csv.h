/* The one CSV dialect levsim reads: cycles (lev_cycle_parse_csv), logs
 * (lev_log_parse) and 2-D maps (lev_table2_parse_csv) all split their text
 * with this reader, so a file that one of them accepts is read the same way
 * by the others (docs/logs.md, "The CSV dialect").
 *
 * - UTF-8 text; a byte order mark at the start is skipped.
 * - A record ends at LF, CR LF or a lone CR.
 * - Fields are separated by ','; spaces and tabs around a field are
 *   ignored.
 * - A field may be enclosed in double quotes; a quote inside is written
 *   twice (""); a quoted field may hold commas but not a line break, and
 *   only blanks may follow its closing quote before the next ','.
 * - A line that is blank, or whose first character that is not a blank is
 *   '#', is a comment: it is skipped (it still counts in line numbers).
 * - Numbers (csv_number): [+-] digits [. digits] [e|E [+-] digits], with
 *   digits on at least one side of the point; no hexadecimal, no
 *   thousands separator, read the same whatever the C locale says.
 *
 * The reader allocates nothing: fields are spans of the caller's text. */
#ifndef LEVSIM_CSV_H
#define LEVSIM_CSV_H

#include "internal.h"

#include <stddef.h>

typedef struct csv_field {
    const char *b, *e; /* the text, without the quotes and outer blanks */
    int quoted;        /* was enclosed in double quotes                 */
} csv_field;

typedef struct csv_reader {
    const char *p;     /* the next unread byte                          */
    const char *file;  /* for messages                                  */
    int line;          /* line of the record last read (1-based)        */
    int next_line;     /* line the next record starts on                */
    const char *rec_b, *rec_e; /* the record last read, without its end */
} csv_reader;

/* Starts reading text (NUL-terminated); skips a UTF-8 byte order mark. */
void csv_start(csv_reader *r, const char *text, const char *file);

/* Reads the next record that is not a comment: its first max fields into
 * f, and the number of fields it has (which may exceed max) into *nf;
 * *nf = 0 at the end of the text.  A quote that does not close on its line,
 * or text after a closing quote, is LEV_E_PARSE with the line. */
int csv_next(csv_reader *r, csv_field *f, int max, int *nf, lev_error *err);

/* The field's text with "" turned into ", NUL-terminated and truncated to
 * size. */
void csv_text(const csv_field *f, char *dst, size_t size);

/* The field as a number: 0, or 1 (not a number in the dialect's grammar),
 * 2 (NaN), 3 (infinity, or beyond the range of a double). */
int csv_number(const csv_field *f, double *x);

/* "semicolon" or "tab" when the record holds that character and no ','
 * would explain it, else NULL: the likely separator of a file that is not
 * comma-separated, for messages. */
const char *csv_other_separator(const csv_reader *r);

#endif
