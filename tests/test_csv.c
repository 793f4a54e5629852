/* The one CSV dialect (src/csv.h) and its number reader: lev_scan_double
 * against strtod bit for bit on millions of decimal strings; the record
 * splitter on every line end, quotes, comments and faults; and the three
 * readers built on it (cycles, logs, 2-D maps) reading one table the same
 * way. */
#include "check.h"
#include "csv.h"
#include "map_csv.h"
#include "levsim/levsim.h"
#include "levsim/log.h"

#include <locale.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static uint64_t rng = 0x2545F4914F6CDD1Dull;
static uint64_t next(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

static long mismatches = 0, tried = 0;

/* s must read as strtod reads it, to the bit */
static void same(const char *s)
{
    double a = 0.0, b = strtod(s, NULL);
    int r = lev_scan_double(s, strlen(s), &a);
    tried++;
    int ok = r == 0 ? memcmp(&a, &b, sizeof a) == 0 : (r == 3 && isinf(b));
    if (!ok) {
        if (mismatches < 10)
            fprintf(stderr, "'%s': scan %d %.17g, strtod %.17g\n", s, r, a, b);
        mismatches++;
    }
}

static int scan(const char *s, double *x)
{
    return lev_scan_double(s, strlen(s), x);
}

static void numbers(void)
{
    char buf[96];
    /* random decimal strings: 1..24 digits, a point anywhere or none, an
     * exponent or none, signs */
    for (long i = 0; i < 3000000; i++) {
        uint64_t u = next();
        int nd = 1 + (int)(u % 24), point = (int)((u >> 8) % (unsigned)(nd + 2)) - 1;
        char *p = buf;
        if ((u >> 16) & 1)
            *p++ = (u >> 17) & 1 ? '-' : '+';
        for (int k = 0; k < nd; k++) {
            if (k == point)
                *p++ = '.';
            *p++ = (char)('0' + next() % 10);
        }
        if (point == nd)
            *p++ = '.';
        if ((u >> 20) & 1) {
            int ex = (int)((u >> 24) % 700) - 350;
            p += sprintf(p, "%c%d", (u >> 40) & 1 ? 'e' : 'E', ex);
        }
        *p = '\0';
        same(buf);
    }
    /* every double printed at 1..17 digits, as writers write them */
    for (long i = 0; i < 1000000; i++) {
        uint64_t u = next();
        double x;
        memcpy(&x, &u, sizeof x);
        if (!isfinite(x))
            continue;
        snprintf(buf, sizeof buf, "%.*g", 1 + (int)(i % 17), x);
        same(buf);
        snprintf(buf, sizeof buf, "%.6f", (double)(u % 100000000) / 1000.0);
        same(buf);
    }
    static const char *const edges[] = {
        "0", "-0", "0.0", "-0.000", "0e999999", "00012", "1.", ".5", "-.5e-3",
        "9007199254740992", "9007199254740993", "9007199254740991.5",
        "1e22", "1e23", "1e-22", "1e-23", "123456789012345678901234567890",
        "4.9406564584124654e-324", "2.4703282292062327e-324",
        "2.4703282292062328e-324", "2.2250738585072011e-308",
        "1.7976931348623157e308", "1.7976931348623158e308", "1e-400",
        "0.1", "0.2", "0.3", "3.14159265358979323846264338327950288",
        "179.4", "-111.0", "12.5", "1e+5", "1E-5", "+7"};
    for (size_t i = 0; i < sizeof edges / sizeof edges[0]; i++)
        same(edges[i]);
    CHECK_(mismatches == 0, "%ld of %ld strings read otherwise than strtod",
           mismatches, tried);

    double x = 42.0;
    static const char *const bad[] = {"", "+", "-", ".", "e5", "1e", "1e+",
                                      "0x10", "0x1p3", "1.2.3", "1,5", "1 2",
                                      "12a", "nan(1)", "--1", "1e5.0", "inff"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
        CHECK_(scan(bad[i], &x) == 1, "'%s' is not a number", bad[i]);
    CHECK(x == 42.0); /* never written on failure */
    CHECK(scan("nan", &x) == 2 && scan("-NaN", &x) == 2);
    CHECK(scan("inf", &x) == 3 && scan("-Infinity", &x) == 3);
    CHECK(scan("1e309", &x) == 3 && scan("-2e308", &x) == 3);
    CHECK(scan("-0", &x) == 0 && x == 0.0 && signbit(x));

    /* a program in a locale whose decimal point is ',' still reads '.' */
    const char *locs[] = {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "nl_NL.UTF-8"};
    int switched = 0;
    for (size_t i = 0; !switched && i < sizeof locs / sizeof locs[0]; i++)
        switched = setlocale(LC_NUMERIC, locs[i]) != NULL;
    if (switched && strcmp(localeconv()->decimal_point, ",") == 0) {
        CHECK(scan("12.5", &x) == 0 && x == 12.5);
        CHECK(scan("1234567890.12345678901234", &x) == 0 &&
              x == 1234567890.1234567);
        CHECK(scan("12,5", &x) == 1);
        /* and writes '.': numbers, and a vehicle file that reads back */
        char nb[32];
        lev_format_double(0.1, 3, nb);
        CHECK(strcmp(nb, "0.1") == 0);
        lev_vehicle v, w;
        lev_vehicle_preset("twizy", &v, NULL);
        size_t need = lev_vehicle_format(&v, NULL, 0);
        char *text = malloc(need + 1);
        lev_error e;
        CHECK(text && lev_vehicle_format(&v, text, need + 1) == need);
        CHECK(text && strstr(text, "drag_coef = 0.64") != NULL);
        CHECK(text && lev_vehicle_parse(text, "w.toml", NULL, NULL, &w, NULL, &e) == LEV_OK &&
              w.drag_coef == v.drag_coef && w.mass_kg == v.mass_kg);
        free(text);
    } else {
        printf("skip: no locale with a decimal comma installed\n");
    }
    setlocale(LC_NUMERIC, "C");
}

static int split(const char *text, csv_reader *r, csv_field *f, int max, int *nf,
                 lev_error *e)
{
    csv_start(r, text, "t.csv");
    return csv_next(r, f, max, nf, e);
}

static void records(void)
{
    csv_reader r;
    csv_field f[8];
    int nf = 0;
    lev_error e;
    char t[64];

    /* line ends: LF, CR LF, lone CR; comments and blank lines counted */
    const char *text = "\xEF\xBB\xBF# c\n\r\na,b\r1,2\r\n  # x\n3 , \"4,5\"\n";
    csv_start(&r, text, "t.csv");
    CHECK(csv_next(&r, f, 8, &nf, &e) == LEV_OK && nf == 2 && r.line == 3);
    csv_text(&f[0], t, sizeof t);
    CHECK(strcmp(t, "a") == 0);
    CHECK(csv_next(&r, f, 8, &nf, &e) == LEV_OK && nf == 2 && r.line == 4);
    csv_text(&f[1], t, sizeof t);
    CHECK(strcmp(t, "2") == 0);
    CHECK(csv_next(&r, f, 8, &nf, &e) == LEV_OK && nf == 2 && r.line == 6);
    csv_text(&f[0], t, sizeof t);
    CHECK(strcmp(t, "3") == 0);
    csv_text(&f[1], t, sizeof t);
    CHECK(strcmp(t, "4,5") == 0 && f[1].quoted);
    CHECK(csv_next(&r, f, 8, &nf, &e) == LEV_OK && nf == 0);
    CHECK(csv_next(&r, f, 8, &nf, &e) == LEV_OK && nf == 0); /* stays at the end */

    /* quotes: "" inside, blanks around, empty quoted field */
    CHECK(split(" \"say \"\"hi\"\"\" , \"\" ,x", &r, f, 8, &nf, &e) == LEV_OK && nf == 3);
    csv_text(&f[0], t, sizeof t);
    CHECK(strcmp(t, "say \"hi\"") == 0);
    CHECK(f[1].b == f[1].e && f[1].quoted);
    /* empty fields and a trailing comma */
    CHECK(split("1,,3,", &r, f, 8, &nf, &e) == LEV_OK && nf == 4);
    CHECK(f[1].b == f[1].e && f[3].b == f[3].e);
    /* more fields than asked for: counted, not stored */
    CHECK(split("1,2,3,4,5", &r, f, 2, &nf, &e) == LEV_OK && nf == 5);
    /* a quote that does not close on its line */
    CHECK(split("a,b\n1,\"2\n3\"\n", &r, f, 8, &nf, &e) == LEV_OK);
    CHECK(csv_next(&r, f, 8, &nf, &e) == LEV_E_PARSE && e.line == 2);
    CHECK(strstr(e.message, "does not close") != NULL);
    /* text after a closing quote */
    CHECK(split("\"1\"2,3", &r, f, 8, &nf, &e) == LEV_E_PARSE);
    CHECK(strstr(e.message, "after its closing quote") != NULL);
    /* separators named */
    CHECK(split("a;b", &r, f, 8, &nf, &e) == LEV_OK && nf == 1);
    CHECK(csv_other_separator(&r) && strcmp(csv_other_separator(&r), "semicolon") == 0);
    CHECK(split("a\tb", &r, f, 8, &nf, &e) == LEV_OK && nf == 1);
    CHECK(csv_other_separator(&r) && strcmp(csv_other_separator(&r), "tab") == 0);
    /* empty text */
    CHECK(split("", &r, f, 8, &nf, &e) == LEV_OK && nf == 0);
    CHECK(split("\n# only\n  \n", &r, f, 8, &nf, &e) == LEV_OK && nf == 0);
}

/* One table, written in every way the dialect allows, read by the cycle,
 * log and map readers: the same numbers everywhere. */
static void readers(void)
{
    const char *plain = "time_s,speed_kmh\n0,0\n1,3.6\n2,7.25\n3,10.5\n";
    const char *odd = "\xEF\xBB\xBF# a comment\r\"time_s\" , \"speed_kmh\"\r"
                      "0,\"0\"\r\n\r\n1, 3.6 \r2,+7.25e0\n# x\r3,\"10.50\"";
    lev_error e;
    lev_cycle a, b;
    CHECK(lev_cycle_parse_csv(plain, "p.csv", 1.0, &a, &e) == LEV_OK);
    int rc = lev_cycle_parse_csv(odd, "o.csv", 1.0, &b, &e);
    CHECK_(rc == LEV_OK, "%s", e.message);
    if (rc == LEV_OK) {
        CHECK(a.n == b.n);
        for (size_t i = 0; i < a.n && i < b.n; i++)
            CHECK(a.speed_mps[i] == b.speed_mps[i]);
        lev_cycle_free(&b);
    }

    lev_log_mapping m;
    lev_log_mapping_init(&m);
    lev_log la, lb;
    CHECK(lev_log_parse(plain, "p.csv", &m, &la, &e) == LEV_OK);
    rc = lev_log_parse(odd, "o.csv", &m, &lb, &e);
    CHECK_(rc == LEV_OK, "%s", e.message);
    if (rc == LEV_OK) {
        CHECK(la.n == 4 && lb.n == 4);
        for (size_t i = 0; i < la.n && i < lb.n; i++) {
            CHECK(la.q[LEV_LOG_SPEED][i] == lb.q[LEV_LOG_SPEED][i]);
            CHECK(la.q[LEV_LOG_SPEED][i] == a.speed_mps[i] || i >= a.n);
        }
        /* the rows' file lines follow every line end */
        CHECK(lb.line[0] == 3 && lb.line[1] == 5 && lb.line[2] == 6 &&
              lb.line[3] == 8);
        lev_log_free(&lb);
    }
    lev_log_free(&la);
    lev_cycle_free(&a);

    lev_table2 t1, t2;
    CHECK(lev_table2_parse_csv("x\\y,1,2\n0,0.5,0.25\n10,1,2\n", "m.csv", &t1, &e) == LEV_OK);
    rc = lev_table2_parse_csv("\xEF\xBB\xBF\"x, y\",\"1\",2\r0,.5,\"2.5e-1\"\r10 , 1 ,2.", "n.csv", &t2, &e);
    CHECK_(rc == LEV_OK, "%s", e.message);
    if (rc == LEV_OK)
        CHECK(t1.nx == t2.nx && t1.ny == t2.ny &&
              memcmp(t1.z, t2.z, sizeof(double) * (size_t)(t1.nx * t1.ny)) == 0 &&
              memcmp(t1.x, t2.x, sizeof(double) * (size_t)t1.nx) == 0);

    /* the same faults, the same words, in every reader */
    CHECK(lev_cycle_parse_csv("time_s,speed_kmh\n0,0x10\n", "c.csv", 1.0, &a, &e) ==
          LEV_E_PARSE);
    CHECK(strstr(e.message, "'0x10' is not a number") != NULL);
    CHECK(lev_log_parse("time_s,speed_kmh\n0,0\n1,0x10\n", "l.csv", &m, &la, &e) ==
          LEV_E_PARSE);
    CHECK(strstr(e.message, "'0x10' is not a number") != NULL);
    CHECK(lev_table2_parse_csv("x,1\n0,0x10\n", "m.csv", &t1, &e) == LEV_E_PARSE);
    CHECK(strstr(e.message, "0x10") != NULL);
    CHECK(lev_cycle_parse_csv("time_s,speed_kmh\n0,\"1\n", "c.csv", 1.0, &a, &e) ==
          LEV_E_PARSE && e.line == 2);
    CHECK(lev_log_parse("time_s,speed_kmh\n0,\"1\n", "l.csv", &m, &la, &e) ==
          LEV_E_PARSE && e.line == 2);
    CHECK(lev_table2_parse_csv("x,1\n0,\"1\n", "m.csv", &t1, &e) == LEV_E_PARSE &&
          e.line == 2);
}

int main(void)
{
    numbers();
    records();
    readers();
    printf("%ld number strings read as strtod reads them\n", tried);
    return CHECK_DONE();
}
