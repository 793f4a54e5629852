/* Status names, error reports and whole-file reading. */
#include "internal.h"
#include "levsim/version.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *lev_status_name(int status)
{
    switch (status) {
    case LEV_OK: return "ok";
    case LEV_E_INVALID: return "invalid value";
    case LEV_E_PARSE: return "parse error";
    case LEV_E_IO: return "input/output error";
    case LEV_E_NOMEM: return "out of memory";
    case LEV_E_UNKNOWN: return "unknown name";
    case LEV_E_DEPLETED: return "battery depleted";
    case LEV_E_RANGE: return "out of range";
    case LEV_E_ABI: return "ABI mismatch";
    default: return "unknown status";
    }
}

void lev_error_clear(lev_error *err)
{
    if (err)
        memset(err, 0, sizeof *err);
}

static void copy_str(char *dst, size_t size, const char *src)
{
    if (!src)
        src = "";
    size_t n = strlen(src);
    if (n >= size)
        n = size - 1;
    memcpy(dst, src, n);
    dst[n] = '\0';
}

int lev_fail(lev_error *err, int status, const char *file, int line,
             const char *field, const char *fmt, ...)
{
    if (!err)
        return status;
    copy_str(err->file, sizeof err->file, file);
    copy_str(err->field, sizeof err->field, field);
    err->line = line;

    char text[768];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);

    char where[400] = "";
    size_t used = 0;
    if (file && *file)
        used += (size_t)snprintf(where + used, sizeof where - used, "%s:", file);
    if (line > 0 && used < sizeof where)
        used += (size_t)snprintf(where + used, sizeof where - used, "%d:", line);
    if (field && *field && used < sizeof where)
        snprintf(where + used, sizeof where - used, "%s%s:", used ? " " : "",
                 field);
    if (where[0]) /* precisions keep the sum within the message's 1024 */
        snprintf(err->message, sizeof err->message, "%.250s %.767s", where,
                 text);
    else
        snprintf(err->message, sizeof err->message, "%s", text);
    /* a message quotes file content and names: a control character (a lone
     * CR, an escape sequence) would garble the terminal it is printed on */
    for (char *c = err->message; *c; c++)
        if ((unsigned char)*c < 0x20 || *c == 0x7F)
            *c = '?';
    for (char *c = err->field; *c; c++)
        if ((unsigned char)*c < 0x20 || *c == 0x7F)
            *c = '?';
    return status;
}

/* Largest file read: 2 GiB.  The text is held in one buffer of at most
 * LEV_READ_MAX + 1 bytes. */
#define LEV_READ_MAX ((size_t)1 << 31)

int lev_read_file(const char *path, char **text, size_t *len, lev_error *err)
{
    *text = NULL;
    if (len)
        *len = 0;
    FILE *f = fopen(path, "rb");
    if (!f)
        return lev_fail(err, LEV_E_IO, path, 0, "", "cannot open: %s",
                        strerror(errno));
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    if (!buf) {
        fclose(f);
        return lev_fail(err, LEV_E_NOMEM, path, 0, "", "out of memory");
    }
    for (;;) {
        if (n + 1 >= cap) {
            /* The old test (cap > 2^31 before doubling) let the buffer
             * reach 4 GiB before it gave up; the limit is now exact. */
            if (cap > LEV_READ_MAX) {
                free(buf);
                fclose(f);
                return lev_fail(err, LEV_E_IO, path, 0, "",
                                "file too large: the limit is %zu MiB",
                                LEV_READ_MAX >> 20);
            }
            size_t ncap = cap * 2 > LEV_READ_MAX + 1 ? LEV_READ_MAX + 1
                                                     : cap * 2;
            char *nb = realloc(buf, ncap);
            if (!nb) {
                free(buf);
                fclose(f);
                return lev_fail(err, LEV_E_NOMEM, path, 0, "", "out of memory");
            }
            buf = nb;
            cap = ncap;
        }
        size_t got = fread(buf + n, 1, cap - 1 - n, f);
        /* A text file holds no NUL byte: stop at the first one rather than
         * read on.  Before, a path naming a device that never ends
         * (map_file = "/dev/zero", --cycle /dev/zero) made the reader fill
         * 4 GiB before giving up (tests/catalogue: "device"). */
        if (got && memchr(buf + n, '\0', got)) {
            free(buf);
            fclose(f);
            return lev_fail(err, LEV_E_PARSE, path, 0, "",
                            "file contains a NUL byte: not a text file");
        }
        n += got;
        if (got == 0)
            break;
    }
    /* fread sets errno on a failed read (a folder: EISDIR); say why */
    int bad = ferror(f), why = errno;
    fclose(f);
    if (bad) {
        free(buf);
        return lev_fail(err, LEV_E_IO, path, 0, "", "cannot read: %s",
                        strerror(why));
    }
    buf[n] = '\0';
    *text = buf;
    if (len)
        *len = n;
    return LEV_OK;
}

lev_abi lev_abi_library(void)
{
    return LEV_ABI_CALLER;
}

int lev_abi_check(lev_abi caller, lev_error *err)
{
    lev_abi lib = LEV_ABI_CALLER;
    static const char *const NAMES[] = {"lev_vehicle", "lev_model", "lev_state",
                                        "lev_step", "lev_summary", "lev_cycle",
                                        "lev_error", "lev_run_options",
                                        "lev_key_info"};
    const size_t mine[9] = {lib.vehicle, lib.model, lib.state, lib.step,
                            lib.summary, lib.cycle, lib.error, lib.run_options,
                            lib.key_info};
    const size_t theirs[9] = {caller.vehicle, caller.model, caller.state,
                              caller.step, caller.summary, caller.cycle,
                              caller.error, caller.run_options, caller.key_info};
    /* an error struct of another size is not written: the caller's is not
     * ours */
    if (caller.error != lib.error)
        err = NULL;
    if (caller.version != lib.version)
        return lev_fail(err, LEV_E_ABI, "", 0, "",
                        "the program was compiled against the headers of ABI "
                        "%u, this liblevsim %s is ABI %u: rebuild the program "
                        "against this library",
                        caller.version, LEVSIM_VERSION, lib.version);
    for (int i = 0; i < 9; i++)
        if (mine[i] != theirs[i])
            return lev_fail(err, LEV_E_ABI, "", 0, "",
                            "the program's %s has %zu bytes, this liblevsim "
                            "%s's %zu: it was compiled against other headers; "
                            "rebuild it against this library",
                            NAMES[i], theirs[i], LEVSIM_VERSION, mine[i]);
    return LEV_OK;
}
