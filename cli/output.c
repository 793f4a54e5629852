#define _XOPEN_SOURCE 700 /* mkstemp, realpath, sigaction, fsync, fchmod */
/* Output of a run: the printed summary, the per-step CSV, the JSON summary;
 * and the one output module every file levsim writes goes through. */
#include "cli.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

/* ---- the output module (cli.h) ---------------------------------------- */

#define MAX_TRACKED 64

/* files this command reads, and the targets it has written or is writing
 * (grown as needed: a command may read hundreds of logs) */
static struct input_id {
    dev_t dev;
    ino_t ino;
} *g_inputs;
static size_t g_ninputs, g_cinputs;
static char (*g_outputs)[4096];
static size_t g_noutputs, g_coutputs;
/* temporaries to remove if a signal ends the process */
static char g_tmps[MAX_TRACKED][4096];
static volatile sig_atomic_t g_tmp_used[MAX_TRACKED];
static int g_handlers;

/* the tables are freed at exit (valgrind counts what is still reachable) */
static void free_tables(void)
{
    free(g_inputs);
    free(g_outputs);
    g_inputs = NULL;
    g_outputs = NULL;
    g_ninputs = g_cinputs = g_noutputs = g_coutputs = 0;
}

static void on_free_at_exit(void)
{
    static int registered;
    if (!registered)
        registered = atexit(free_tables) == 0;
}

static void on_signal(int sig)
{
    for (int i = 0; i < MAX_TRACKED; i++)
        if (g_tmp_used[i])
            unlink(g_tmps[i]); /* async-signal-safe */
    signal(sig, SIG_DFL);
    raise(sig);
}

static void install_handlers(void)
{
    if (g_handlers)
        return;
    g_handlers = 1;
    static const int SIGS[] = {SIGINT, SIGTERM, SIGHUP, SIGXFSZ};
    for (size_t i = 0; i < sizeof SIGS / sizeof *SIGS; i++) {
        struct sigaction sa, old;
        /* a signal the caller ignores (nohup, trap '' HUP) stays ignored */
        if (sigaction(SIGS[i], NULL, &old) == 0 && old.sa_handler == SIG_IGN)
            continue;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_signal;
        sigemptyset(&sa.sa_mask);
        sigaction(SIGS[i], &sa, NULL);
    }
}

static int track_tmp(const char *tmp)
{
    for (int i = 0; i < MAX_TRACKED; i++)
        if (!g_tmp_used[i]) {
            snprintf(g_tmps[i], sizeof g_tmps[i], "%s", tmp);
            g_tmp_used[i] = 1;
            return 0;
        }
    return -1;
}

static void untrack_tmp(const char *tmp)
{
    for (int i = 0; i < MAX_TRACKED; i++)
        if (g_tmp_used[i] && strcmp(g_tmps[i], tmp) == 0)
            g_tmp_used[i] = 0;
}

int cli_note_input(const char *path, lev_error *err)
{
    struct stat st;
    if (!path || strcmp(path, "-") == 0 || stat(path, &st) != 0)
        return LEV_OK; /* the reader says what is wrong with it */
    if (!S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) {
        if (err) {
            lev_error_clear(err);
            snprintf(err->file, sizeof err->file, "%s", path);
            snprintf(err->message, sizeof err->message,
                     "%s: not a regular file (a FIFO, a device or a socket, "
                     "which could block or never end): levsim reads files; "
                     "give - for standard input",
                     path);
        }
        return LEV_E_IO;
    }
    if (g_ninputs == g_cinputs) {
        on_free_at_exit();
        size_t cap = g_cinputs ? 2 * g_cinputs : 64;
        struct input_id *p = realloc(g_inputs, cap * sizeof *p);
        if (!p) {
            if (err) {
                lev_error_clear(err);
                snprintf(err->message, sizeof err->message, "out of memory");
            }
            return LEV_E_NOMEM;
        }
        g_inputs = p;
        g_cinputs = cap;
    }
    g_inputs[g_ninputs].dev = st.st_dev;
    g_inputs[g_ninputs].ino = st.st_ino;
    g_ninputs++;
    return LEV_OK;
}

const char *cli_input_path(const char *path)
{
    return path && strcmp(path, "-") == 0 ? "/dev/stdin" : path;
}

int cli_read_stdin(char **text, lev_error *err)
{
    const size_t max = (size_t)512 << 20;
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    *text = NULL;
    if (!buf)
        goto nomem;
    for (;;) {
        if (n + 1 >= cap) {
            if (cap >= max) {
                free(buf);
                lev_error_clear(err);
                snprintf(err->file, sizeof err->file, "standard input");
                snprintf(err->message, sizeof err->message,
                         "standard input: more than %zu MiB", max >> 20);
                return LEV_E_IO;
            }
            char *nb = realloc(buf, cap * 2);
            if (!nb) {
                free(buf);
                goto nomem;
            }
            buf = nb;
            cap *= 2;
        }
        size_t got = fread(buf + n, 1, cap - 1 - n, stdin);
        n += got;
        if (got == 0)
            break;
    }
    if (ferror(stdin)) {
        free(buf);
        lev_error_clear(err);
        snprintf(err->file, sizeof err->file, "standard input");
        snprintf(err->message, sizeof err->message, "standard input: read error");
        return LEV_E_IO;
    }
    buf[n] = '\0';
    *text = buf;
    return LEV_OK;
nomem:
    lev_error_clear(err);
    snprintf(err->message, sizeof err->message, "out of memory");
    return LEV_E_NOMEM;
}

static int out_fail(cli_out *o, const char *why)
{
    fprintf(stderr, "levsim: %s: cannot write: %s\n", o->path, why);
    return -1;
}

/* The folder of `target` resolved, and its name: a canonical key for the
 * outputs of this command. */
static void canonical(const char *target, char *key, size_t size)
{
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", target);
    char *slash = strrchr(dir, '/');
    const char *base = target;
    char real[PATH_MAX];
    if (slash) {
        base = target + (slash - dir) + 1;
        if (slash == dir)
            slash[1] = '\0';
        else
            *slash = '\0';
    } else {
        snprintf(dir, sizeof dir, ".");
    }
    /* a key too long for the buffer is cut: two such outputs may then
     * be taken for one, which only refuses the second */
    if (realpath(dir, real)) {
        size_t n = strlen(real);
        if (n + 1 < size) {
            memcpy(key, real, n);
            key[n] = '/';
            size_t nb = strlen(base);
            if (nb > size - n - 2)
                nb = size - n - 2;
            memcpy(key + n + 1, base, nb);
            key[n + 1 + nb] = '\0';
            return;
        }
    }
    snprintf(key, size, "%s", target);
}

/* The file a path names, for comparing outputs: a symlink resolved. */
static void resolved_key(const char *path, char *key, size_t size)
{
    char target[4096];
    struct stat lst;
    snprintf(target, sizeof target, "%s", path);
    if (lstat(path, &lst) == 0 && S_ISLNK(lst.st_mode)) {
        char real[PATH_MAX];
        if (realpath(path, real))
            snprintf(target, sizeof target, "%s", real);
    }
    canonical(target, key, size);
}

int cli_plan_outputs(const char *const *outs, int nouts,
                     const char *const *ins, int nins)
{
    static char keys[16][4096];
    int nk = 0;
    for (int i = 0; i < nouts; i++) {
        const char *p = outs[i];
        struct stat st, lst0;
        if (!p || !*p || strcmp(p, "-") == 0)
            continue;
        /* what cli_out_open would refuse later, after other outputs */
        const char *base = strrchr(p, '/');
        base = base ? base + 1 : p;
        const char *why = strlen(p) >= sizeof ((cli_out *)0)->path ? "path too long"
                          : strlen(base) + 8 > NAME_MAX ? strerror(ENAMETOOLONG)
                                                        : NULL;
        if (!why && lstat(p, &lst0) == 0 && S_ISLNK(lst0.st_mode) && stat(p, &st) != 0)
            why = "a symlink whose target does not exist (levsim writes through a "
                  "symlink, never replaces it)";
        if (why) {
            fprintf(stderr, "levsim: %s: cannot write: %s\n", p, why);
            return -1;
        }
        int exists = stat(p, &st) == 0;
        if (exists && S_ISDIR(st.st_mode)) {
            fprintf(stderr, "levsim: %s: cannot write: %s\n", p, strerror(EISDIR));
            return -1;
        }
        if (exists && !S_ISREG(st.st_mode))
            continue; /* a device is written in place */
        /* the folder it goes into must be there and writable: else the
         * other outputs would be written and this one not */
        {
            char dir[4096];
            struct stat lst;
            int is_link = lstat(p, &lst) == 0 && S_ISLNK(lst.st_mode);
            char real[PATH_MAX];
            snprintf(dir, sizeof dir, "%s", is_link && realpath(p, real) ? real : p);
            char *slash = strrchr(dir, '/');
            if (!slash)
                snprintf(dir, sizeof dir, ".");
            else if (slash == dir)
                slash[1] = '\0';
            else
                *slash = '\0';
            struct stat ds;
            int e = stat(dir, &ds) != 0        ? errno
                    : !S_ISDIR(ds.st_mode)       ? ENOTDIR
                    : access(dir, W_OK | X_OK) ? errno
                                               : 0;
            if (e) {
                fprintf(stderr, "levsim: %s: cannot write: %s\n", p, strerror(e));
                return -1;
            }
        }
        if (exists)
            for (int j = 0; j < nins; j++) {
                struct stat is;
                if (ins[j] && strcmp(ins[j], "-") != 0 && stat(ins[j], &is) == 0 &&
                    is.st_dev == st.st_dev && is.st_ino == st.st_ino) {
                    fprintf(stderr, "levsim: %s: cannot write: it is also an input "
                                    "of this command: refusing to replace it (give "
                                    "another name)\n", p);
                    return -1;
                }
            }
        char key[4096];
        resolved_key(p, key, sizeof key);
        for (int k = 0; k < nk; k++)
            if (strcmp(keys[k], key) == 0) {
                fprintf(stderr, "levsim: %s: cannot write: it is already an output "
                                "of this command (two outputs cannot share a "
                                "file)\n", p);
                return -1;
            }
        if (nk < 16)
            snprintf(keys[nk++], sizeof keys[0], "%s", key);
    }
    return 0;
}

/* Removes the temporaries that an earlier levsim left beside target when
 * it was killed (SIGKILL, a power cut): names .NAME.PID.XXXXXX, with NAME
 * the target's, PID a process that no longer exists and XXXXXX mkstemp's
 * six letters or digits, regular files of this user.  Nothing else is
 * touched: another target's temporaries, a live process's (even one with
 * a reused PID), a user's own .NAME.tmp. */
static void remove_stale_tmps(const char *target)
{
    const char *slash = strrchr(target, '/');
    char dir[PATH_MAX];
    if (slash)
        snprintf(dir, sizeof dir, "%.*s", (int)(slash - target) + 1, target);
    else
        snprintf(dir, sizeof dir, "./");
    const char *base = slash ? slash + 1 : target;
    size_t blen = strlen(base);
    DIR *d = opendir(dir);
    if (!d)
        return;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        const char *n = e->d_name;
        if (n[0] != '.' || strncmp(n + 1, base, blen) != 0 || n[1 + blen] != '.')
            continue;
        const char *p = n + blen + 2, *q = p;
        while (*q >= '0' && *q <= '9')
            q++;
        if (q == p || q - p > 10 || *q != '.' || strlen(q + 1) != 6)
            continue;
        int alnum = 1;
        for (const char *c = q + 1; *c; c++)
            alnum &= (*c >= '0' && *c <= '9') || (*c >= 'a' && *c <= 'z') ||
                     (*c >= 'A' && *c <= 'Z');
        long pid = strtol(p, NULL, 10);
        if (!alnum || pid <= 0 || pid == (long)getpid())
            continue;
        if (kill((pid_t)pid, 0) == 0 || errno != ESRCH)
            continue; /* alive, or not ours to ask about: keep */
        char full[PATH_MAX];
        struct stat st;
        if ((size_t)snprintf(full, sizeof full, "%s%s", dir, n) >= sizeof full)
            continue;
        if (lstat(full, &st) == 0 && S_ISREG(st.st_mode) &&
            st.st_uid == geteuid())
            unlink(full);
    }
    closedir(d);
}

int cli_out_open(cli_out *o, const char *path)
{
    memset(o, 0, sizeof *o);
    snprintf(o->path, sizeof o->path, "%s", path);
    if (strlen(path) >= sizeof o->path || strlen(path) == 0)
        return out_fail(o, strlen(path) ? "path too long" : "empty path");
    if (strcmp(path, "-") == 0) {
        snprintf(o->path, sizeof o->path, "standard output");
        o->f = stdout;
        o->direct = o->is_stdout = 1;
        return 0;
    }
    /* a symlink is written through, to the file it names */
    struct stat lst, st;
    snprintf(o->target, sizeof o->target, "%s", path);
    if (lstat(path, &lst) == 0 && S_ISLNK(lst.st_mode)) {
        char real[PATH_MAX];
        if (!realpath(path, real))
            return out_fail(o, "a symlink whose target does not exist (levsim "
                               "writes through a symlink, never replaces it)");
        snprintf(o->target, sizeof o->target, "%s", real);
    }
    int exists = stat(o->target, &st) == 0;
    if (exists && S_ISDIR(st.st_mode))
        return out_fail(o, strerror(EISDIR));
    if (exists)
        for (size_t i = 0; i < g_ninputs; i++)
            if (g_inputs[i].dev == st.st_dev && g_inputs[i].ino == st.st_ino)
                return out_fail(o, "it is also an input of this command: "
                                   "refusing to replace it (give another name)");
    if (exists && !S_ISREG(st.st_mode)) {
        /* a device, a FIFO, a terminal: written in place, never replaced */
        o->direct = 1;
        snprintf(o->tmp, sizeof o->tmp, "%s", o->target);
        o->f = fopen(o->target, "w");
        if (!o->f)
            return out_fail(o, strerror(errno));
        return 0;
    }
    /* two outputs of one command in one file: the second would replace the
     * first */
    char key[4096];
    canonical(o->target, key, sizeof key);
    for (size_t i = 0; i < g_noutputs; i++)
        if (strcmp(g_outputs[i], key) == 0)
            return out_fail(o, "it is already an output of this command (two "
                               "outputs cannot share a file)");
    if (g_noutputs == g_coutputs) {
        on_free_at_exit();
        size_t cap = g_coutputs ? 2 * g_coutputs : 16;
        char(*p)[4096] = realloc(g_outputs, cap * sizeof *p);
        if (!p)
            return out_fail(o, "out of memory");
        g_outputs = p;
        g_coutputs = cap;
    }
    snprintf(g_outputs[g_noutputs++], sizeof g_outputs[0], "%s", key);
    /* a unique temporary beside the target, hidden: .NAME.PID.XXXXXX (the
     * PID lets a later run tell a killed run's temporary from a live one's) */
    const char *slash = strrchr(o->target, '/');
    int dirlen = slash ? (int)(slash - o->target) + 1 : 0;
    char pid[24];
    snprintf(pid, sizeof pid, ".%ld", (long)getpid());
    if (strlen(o->target + dirlen) + strlen(pid) + 8 > NAME_MAX)
        pid[0] = '\0'; /* a name near the limit: .NAME.XXXXXX, as it fits */
    if ((size_t)snprintf(o->tmp, sizeof o->tmp, "%.*s.%s%s.XXXXXX", dirlen,
                         o->target, o->target + dirlen, pid) >= sizeof o->tmp)
        return out_fail(o, "path too long");
    remove_stale_tmps(o->target);
    install_handlers();
    /* the temporary is created and tracked with the signals held: one that
     * lands in between would leave a file the handler does not know */
    sigset_t hold, prev;
    sigemptyset(&hold);
    sigaddset(&hold, SIGINT);
    sigaddset(&hold, SIGTERM);
    sigaddset(&hold, SIGHUP);
    sigaddset(&hold, SIGXFSZ);
    sigprocmask(SIG_BLOCK, &hold, &prev);
    int fd = mkstemp(o->tmp);
    int mk_errno = errno;
    int tracked = fd >= 0 ? track_tmp(o->tmp) : 0;
    if (fd >= 0 && tracked) {
        close(fd);
        unlink(o->tmp);
    }
    sigprocmask(SIG_SETMASK, &prev, NULL);
    if (fd < 0)
        return out_fail(o, strerror(mk_errno));
    if (tracked)
        return out_fail(o, "too many outputs at once");
    mode_t mask = umask(0);
    umask(mask);
    if (fchmod(fd, exists ? st.st_mode & 07777 : 0666 & ~mask) != 0) {
        int e = errno;
        close(fd);
        unlink(o->tmp);
        untrack_tmp(o->tmp);
        return out_fail(o, strerror(e));
    }
    o->f = fdopen(fd, "w");
    if (!o->f) {
        int e = errno;
        close(fd);
        unlink(o->tmp);
        untrack_tmp(o->tmp);
        return out_fail(o, strerror(e));
    }
    return 0;
}

void cli_out_abort(cli_out *o)
{
    if (o->f && !o->is_stdout)
        fclose(o->f);
    o->f = NULL;
    if (!o->direct && o->tmp[0]) {
        unlink(o->tmp);
        untrack_tmp(o->tmp);
    }
}

/* Renames the finished temporary over the target. */
static int commit_tmp(cli_out *o)
{
    if (rename(o->tmp, o->target) != 0) {
        int e = errno;
        unlink(o->tmp);
        untrack_tmp(o->tmp);
        return out_fail(o, strerror(e));
    }
    untrack_tmp(o->tmp);
    return 0;
}

int cli_out_close(cli_out *o)
{
    int e = 0;
    if (ferror(o->f))
        e = errno ? errno : EIO;
    errno = 0;
    if (fflush(o->f) != 0 && !e)
        e = errno ? errno : EIO;
    if (!o->direct && !e && fsync(fileno(o->f)) != 0)
        e = errno;
    if (o->is_stdout) {
        o->f = NULL;
        return e ? out_fail(o, strerror(e)) : 0;
    }
    if (fclose(o->f) != 0 && !e)
        e = errno ? errno : EIO;
    o->f = NULL;
    if (e) {
        if (!o->direct) {
            unlink(o->tmp);
            untrack_tmp(o->tmp);
        }
        return out_fail(o, strerror(e));
    }
    return o->direct ? 0 : commit_tmp(o);
}

void cli_out_release(cli_out *o)
{
    if (o->f && !o->is_stdout)
        fclose(o->f);
    o->f = NULL;
}

int cli_out_commit(cli_out *o)
{
    if (o->direct)
        return 0;
    struct stat st;
    if (stat(o->tmp, &st) != 0 || st.st_size == 0) {
        unlink(o->tmp);
        untrack_tmp(o->tmp);
        return out_fail(o, "the file came out empty (a full disk?)");
    }
    int fd = open(o->tmp, O_RDONLY);
    if (fd >= 0) {
        fsync(fd);
        close(fd);
    }
    return commit_tmp(o);
}

int cli_stdout_check(void)
{
    errno = 0;
    if (fflush(stdout) != 0 || ferror(stdout)) {
        fprintf(stderr, "levsim: standard output: write error: %s\n",
                strerror(errno ? errno : EIO));
        return -1;
    }
    return 0;
}

/* Flag names, in bit order. */
static const char *const FLAG_NAMES[] = {
    "torque_limit", "friction", "derated", "battery_limit", "speed_limit",
    "trace_miss", "regen_blocked", "map_outside", "stall", "depleted",
    "temp_outside", "aux_limit", "regen_motor", "regen_charge",
    "regen_decel", "regen_fade"};

/* The flags as name|name..., into p; returns the end. */
static char *put_flags(char *p, unsigned flags)
{
    int any = 0;
    for (unsigned b = 0; b < sizeof FLAG_NAMES / sizeof *FLAG_NAMES; b++) {
        if (flags & (1u << b)) {
            if (any)
                *p++ = '|';
            size_t n = strlen(FLAG_NAMES[b]);
            memcpy(p, FLAG_NAMES[b], n);
            p += n;
            any = 1;
        }
    }
    return p;
}

static void steps_csv_header(FILE *f)
{
    fputs("time_s,speed_target_mps,speed_mps,speed_target_kmh,speed_kmh,"
          "accel_mps2,grade_rad,f_roll_N,f_grade_N,f_aero_N,f_inertia_N,"
          "f_total_N,p_wheel_W,omega_wheel_radps,omega_fd_radps,"
          "omega_motor_radps,motor_speed_rpm,torque_wheel_Nm,torque_fd_Nm,"
          "ratio_gearbox,eff_gearbox,torque_req_Nm,torque_peak_Nm,"
          "torque_motor_Nm,torque_friction_Nm,f_friction_N,p_motor_mech_W,"
          "eff_motor,p_motor_elec_W,p_aux_W,p_battery_W,p_battery_max_W,"
          "ocv_V,r_ohm,current_A,voltage_V,soc,loss_driveline_W,"
          "loss_motor_W,loss_inverter_W,loss_battery_W,loss_friction_W,"
          "peak_timer_s,ambient_C,battery_temp_C,p_climate_W,heat_to_env_W,"
          "current_soc_A,flags\n", f);
}

void cli_steps_csv_begin(cli_steps_csv *w, FILE *f)
{
    memset(w, 0, sizeof *w);
    w->f = f;
    steps_csv_header(f);
}

/* One row is formatted into a buffer and written with one call.  A column
 * whose value is the same double as on the row before (a grade, an
 * ambient, a constant load, a ratio held) reuses its text; a non-finite
 * number (the model guards against them: this is the last line of
 * defence) is written as empty. */
void cli_steps_csv_row(cli_steps_csv *w, const lev_step *s)
{
    const double row[CLI_STEPS_CSV_NUMBERS] = {
        s->time_s,
        s->speed_target_mps, s->speed_mps, s->speed_target_mps * 3.6,
        s->speed_mps * 3.6, s->accel_mps2, s->grade_rad, s->f_roll_N,
        s->f_grade_N, s->f_aero_N, s->f_inertia_N, s->f_total_N,
        s->p_wheel_W, s->omega_wheel_radps, s->omega_fd_radps,
        s->omega_motor_radps, s->omega_motor_radps * 30.0 / 3.14159265358979,
        s->torque_wheel_Nm, s->torque_fd_Nm, s->ratio_gearbox,
        s->eff_gearbox, s->torque_req_Nm, s->torque_peak_Nm,
        s->torque_motor_Nm, s->torque_friction_Nm, s->f_friction_N,
        s->p_motor_mech_W, s->eff_motor, s->p_motor_elec_W, s->p_aux_W,
        s->p_battery_W, s->p_battery_max_W, s->ocv_V, s->r_ohm,
        s->current_A, s->voltage_V, s->soc, s->loss_driveline_W,
        s->loss_motor_W, s->loss_inverter_W, s->loss_battery_W,
        s->loss_friction_W, s->peak_timer_s, s->ambient_C,
        s->battery_temp_C, s->p_climate_W, s->heat_to_env_W,
        s->current_soc_A};
    char line[CLI_STEPS_CSV_NUMBERS * 26 + 256], *p = line;
    for (int k = 0; k < CLI_STEPS_CSV_NUMBERS; k++) {
        if (k)
            *p++ = ',';
        uint64_t bits;
        memcpy(&bits, &row[k], sizeof bits);
        if (!w->have || bits != w->last[k]) {
            w->last[k] = bits;
            w->len[k] = isfinite(row[k])
                            ? (unsigned char)lev_format_double(row[k], 10, w->text[k])
                            : 0;
        }
        memcpy(p, w->text[k], 24);
        p += w->len[k];
    }
    w->have = 1;
    *p++ = ',';
    p = put_flags(p, s->flags);
    *p++ = '\n';
    fwrite(line, 1, (size_t)(p - line), w->f);
}

int write_steps_csv(const char *path, const lev_step *steps, size_t n)
{
    cli_out o;
    if (cli_out_open(&o, path))
        return -1;
    cli_steps_csv w;
    cli_steps_csv_begin(&w, o.f);
    for (size_t i = 0; i < n; i++)
        cli_steps_csv_row(&w, &steps[i]);
    return cli_out_close(&o);
}

void cli_json_value(FILE *f, double x)
{
    if (isfinite(x))
        cli_put_g10(f, x);
    else
        fputs("null", f);
}

void cli_json_num(FILE *f, const char *key, double x, int last)
{
    fputs("  ", f);
    cli_json_string(f, key);
    fputs(": ", f);
    cli_json_value(f, x);
    fputs(last ? "\n" : ",\n", f);
}

/* Length of the valid UTF-8 sequence at s (1 to 4), 0 when it is not one
 * (overlong forms, surrogates and code points above U+10FFFF included). */
static int utf8_len(const unsigned char *s)
{
    unsigned c = s[0];
    int n = c < 0x80 ? 1 : (c & 0xE0) == 0xC0 ? 2 : (c & 0xF0) == 0xE0 ? 3
            : (c & 0xF8) == 0xF0 ? 4 : 0;
    if (n <= 1)
        return n;
    unsigned cp = c & (0x7F >> n);
    for (int k = 1; k < n; k++) {
        if ((s[k] & 0xC0) != 0x80)
            return 0;
        cp = cp << 6 | (s[k] & 0x3F);
    }
    static const unsigned MIN[5] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < MIN[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))
        return 0;
    return n;
}

void cli_json_string(FILE *f, const char *s)
{
    fputc('"', f);
    const unsigned char *p = (const unsigned char *)s;
    while (*p) {
        int n = utf8_len(p);
        if (n == 0) { /* a byte that is not UTF-8: the replacement character */
            fputs("\\ufffd", f);
            p++;
        } else if (*p == '"' || *p == '\\') {
            fprintf(f, "\\%c", *p++);
        } else if (*p < 0x20 || *p == 0x7F) {
            fprintf(f, "\\u%04x", *p++);
        } else {
            fwrite(p, 1, (size_t)n, f);
            p += n;
        }
    }
    fputc('"', f);
}

static void jstr(FILE *f, const char *key, const char *s)
{
    fprintf(f, "  \"%s\": ", key);
    cli_json_string(f, s);
    fputs(",\n", f);
}

int write_range_table_csv(const char *path, const lev_range_cycle *rows, size_t n)
{
    cli_out o;
    if (cli_out_open(&o, path))
        return -1;
    int nk = lev_range_row_key_count();
    double vals[32];
    for (int k = 0; k < nk; k++)
        fprintf(o.f, "%s%s", k ? "," : "", lev_range_row_key(k));
    fputc('\n', o.f);
    for (size_t r = 0; r < n && nk <= 32; r++) {
        lev_range_row_values(&rows[r], vals, 32);
        for (int k = 0; k < nk; k++)
            fprintf(o.f, k < 2 ? "%s%.0f" : "%s%.10g", k ? "," : "", vals[k]);
        fputc('\n', o.f);
    }
    return cli_out_close(&o);
}

int write_summary_json(const char *path, const lev_vehicle *v,
                       const lev_cycle *c, const lev_summary *s,
                       const lev_run_options *o, int status)
{
    cli_out out;
    if (cli_out_open(&out, path))
        return -1;
    FILE *f = out.f;
    fputs("{\n", f);
    jstr(f, "levsim_version", LEVSIM_VERSION);
    jstr(f, "vehicle", v->name);
    jstr(f, "cycle", c->name);
    jstr(f, "status", status == LEV_E_DEPLETED ? "depleted" : "ok");
    int n = lev_summary_key_count();
    double values[128];
    if (n > 128 || lev_summary_values(s, v, c, o, values, 128)) {
        cli_out_abort(&out);
        return -1;
    }
    for (int k = 0; k < n; k++)
        cli_json_num(f, lev_summary_key(k), values[k], k == n - 1);
    fputs("}\n", f);
    return cli_out_close(&out);
}

void print_summary(FILE *f, const lev_vehicle *v, const lev_cycle *c,
                   const lev_summary *s, const lev_run_options *o,
                   const lev_vehicle_derived *derived)
{
    const double Wh = 3600.0, km = s->distance_m / 1000.0;
    fprintf(f, "levsim %s: vehicle '%s' on cycle '%s' (step %g s)\n"
               "  road load at the step's %s speed, braking %s\n",
            LEVSIM_VERSION, v->name, c->name, c->dt_s,
            v->speed_point == LEV_SPEED_MID ? "mean (mid)" : "end (thesis)",
            v->brake_strategy == LEV_BRAKE_REGEN_FIRST ? "regen first"
                                                       : "by axle share");
    if (derived && derived->notes[0])
        fprintf(f, "derived values:\n%s", derived->notes);
    fprintf(f, "\n  distance            %10.4f km   (cycle %.4f km)\n", km,
            s->distance_target_m / 1000.0);
    fprintf(f, "  duration            %10.0f s\n", s->duration_s);
    fprintf(f, "\nenergy [Wh]              positive   negative\n");
    fprintf(f, "  wheels (road load) %10.2f %10.2f\n", s->e_wheel_pos_J / Wh,
            s->e_wheel_neg_J / Wh);
    fprintf(f, "  motor, mechanical  %10.2f %10.2f\n", s->e_motor_mech_pos_J / Wh,
            s->e_motor_mech_neg_J / Wh);
    fprintf(f, "  motor, electrical  %10.2f %10.2f\n", s->e_motor_elec_pos_J / Wh,
            s->e_motor_elec_neg_J / Wh);
    fprintf(f, "  battery terminals  %10.2f %10.2f   net %.2f\n",
            s->e_battery_pos_J / Wh, s->e_battery_neg_J / Wh, s->e_battery_J / Wh);
    fprintf(f, "\nconsumption\n");
    fprintf(f, "  battery            %10.2f Wh/km\n", s->battery_Wh_per_km);
    fprintf(f, "  charge             %10.4f Ah\n", s->charge_Ah);
    fprintf(f, "  SOC                %10.5f -> %.5f   (delta %.3f %%)\n", s->soc0,
            s->soc_final, 100.0 * s->delta_soc);
    fprintf(f, "\npeaks\n");
    fprintf(f, "  wheel power        %10.0f W\n", s->p_wheel_peak_W);
    fprintf(f, "  motor mech. power  %10.0f W\n", s->p_motor_mech_peak_W);
    fprintf(f, "  battery power      %10.0f W   (min %.0f W)\n", s->p_battery_peak_W,
            s->p_battery_min_W);
    fprintf(f, "  battery current    %10.1f A\n", s->current_peak_A);
    fprintf(f, "  motor speed        %10.0f rpm\n",
            s->omega_motor_peak_radps * 30.0 / 3.14159265358979);
    fprintf(f, "  mean CVT ratio     %10.3f     (while moving)\n", s->ratio_mean);
    fprintf(f, "  motor efficiency   %10.3f     (motoring, energy-weighted)\n",
            s->eff_motor_mean);
    fprintf(f, "\ntrace (band +-%.1f km/h, +-%.1f s)\n", o->band_speed_mps * 3.6,
            o->band_time_s);
    fprintf(f, "  speed deficit      %10.2f km/h max, %.2f km/h mean over %zu "
               "steps below the trace\n",
            s->speed_deficit_max_mps * 3.6, s->speed_deficit_mean_mps * 3.6,
            s->n_trace_miss);
    fprintf(f, "  outside the band   %10.0f s\n", s->time_outside_band_s);
    fprintf(f, "  distance deficit   %10.4f km\n", s->distance_deficit_m / 1000.0);
    fprintf(f, "\nlimits applied [steps]\n");
    fprintf(f, "  motor torque %zu, governed speed %zu, battery power %zu, "
               "derated %zu (%.0f s),\n  friction brake %zu, regeneration "
               "blocked at full SOC %zu, map read outside its axes %zu, stall %zu\n",
            s->n_torque_limit, s->n_speed_limit, s->n_batt_limit, s->n_derated,
            s->derate_time_s, s->n_friction, s->n_regen_blocked, s->n_map_outside,
            s->n_stall);
    fprintf(f, "\nbraking [Wh]\n");
    fprintf(f, "  regenerated        %10.2f   (motor shaft)\n",
            -s->e_motor_mech_neg_J / Wh);
    fprintf(f, "  friction brakes    %10.2f\n", s->loss_friction_J / Wh);
    if (v->brake_strategy == LEV_BRAKE_REGEN_FIRST)
        fprintf(f, "  regeneration limited [steps]: motor torque %zu, battery charge "
                   "limit %zu, deceleration cap %zu, low-speed fade %zu\n",
                s->n_regen_motor, s->n_regen_charge, s->n_regen_decel,
                s->n_regen_fade);
    if (v->thermal) {
        fprintf(f, "\ntemperature (thermal model, docs/temperature.md)\n");
        fprintf(f, "  ambient            %10.1f °C mean\n", s->ambient_mean_C);
        fprintf(f, "  battery            %10.2f -> %.2f °C   (min %.2f, max %.2f)\n",
                s->battery_temp_start_C, s->battery_temp_end_C,
                s->battery_temp_min_C, s->battery_temp_max_C);
        fprintf(f, "  climate load       %10.2f Wh   (inside the auxiliaries)\n",
                s->e_climate_J / Wh);
        fprintf(f, "  SOC-counted charge %10.4f Ah   (Peukert, usable capacity)\n",
                s->charge_soc_Ah);
        if (s->n_temp_outside)
            fprintf(f, "  beyond the tables  %10zu steps: the pack's temperature "
                       "lay outside a temperature table, its end value was used\n",
                    s->n_temp_outside);
    }
    if (s->n_aux_limit)
        fprintf(f, "\nauxiliaries held on %zu steps: the climate load or the logged "
                   "aux asked more than the pack could give (OCV^2/4R); held there, "
                   "the motor got nothing\n", s->n_aux_limit);
    fprintf(f, "\nenergy audit [Wh]: battery internal energy = wheels + losses\n");
    fprintf(f, "  battery internal   %10.3f\n", s->e_battery_chem_J / Wh);
    fprintf(f, "  wheels (net)       %10.3f\n", (s->e_wheel_pos_J + s->e_wheel_neg_J) / Wh);
    fprintf(f, "  driveline loss     %10.3f\n", s->loss_driveline_J / Wh);
    fprintf(f, "  motor loss         %10.3f\n", s->loss_motor_J / Wh);
    fprintf(f, "  inverter loss      %10.3f\n", s->loss_inverter_J / Wh);
    fprintf(f, "  auxiliaries        %10.3f\n", s->e_aux_J / Wh);
    fprintf(f, "  battery resistance %10.3f\n", s->loss_battery_J / Wh);
    fprintf(f, "  friction brakes    %10.3f\n", s->loss_friction_J / Wh);
    fprintf(f, "  residual           %10.3g   (%.2g %% of the battery throughput)\n",
            s->audit_residual_J / Wh, s->audit_residual_pct);
    fprintf(f, "\nindependent closures\n");
    fprintf(f, "  kinetic energy     %10.3f Wh change; inertia work - change - end-speed "
               "bias %.3g Wh\n",
            s->ke_change_J / Wh, s->mech_residual_J / Wh);
    fprintf(f, "  inertia, end-speed bias %5.3f Wh   (1/2 M sum dv^2; 0 with "
               "[model] speed_point = \"mid\")\n", s->inertia_bias_J / Wh);
    fprintf(f, "  charge             %10.4f Ah; minus delta SOC x capacity: %.3g Ah\n",
            v->thermal ? s->charge_soc_Ah : s->charge_Ah, s->charge_residual_Ah);
    if (s->depleted)
        fprintf(f, "\nbattery depleted at t = %.0f s\n", s->depleted_time_s);
}
