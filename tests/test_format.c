/* lev_format_double against snprintf's %.*g: byte for byte on random bit
 * patterns, on decimal values (k / 10^j, integers, halfway cases), near
 * powers of ten and at every precision 1 .. 17. */
#include "check.h"
#include "levsim/levsim.h"

#include <fenv.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static uint64_t rng = 0x9E3779B97F4A7C15ull;
static uint64_t next(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

static long mismatches = 0, tried = 0;

static void one(double x, int digits)
{
    char a[64], b[64];
    lev_format_double(x, digits, a);
    snprintf(b, sizeof b, "%.*g", digits, x);
    tried++;
    if (strcmp(a, b) != 0) {
        if (mismatches < 10)
            fprintf(stderr, "%.17g at %d digits: %s, snprintf %s\n", x, digits, a, b);
        mismatches++;
    }
}

int main(void)
{
    /* random bit patterns (every exponent) */
    for (long i = 0; i < 2000000; i++) {
        uint64_t u = next();
        double x;
        memcpy(&x, &u, sizeof x);
        if (x != x)
            continue;
        one(x, 10);
        if (i % 8 == 0)
            one(x, 1 + (int)(next() % 17));
    }
    /* values of the size a model writes: uniform over 1e-6 .. 1e7 */
    for (long i = 0; i < 2000000; i++) {
        double m = (double)(next() >> 11) / 9007199254740992.0;
        double x = pow(10.0, -6.0 + 13.0 * m) * ((next() & 1) ? -1.0 : 1.0);
        one(x, 10);
    }
    /* decimals and integers, and their halfway neighbours */
    for (long k = -200000; k <= 200000; k++) {
        for (int j = 0; j <= 12; j += 3) {
            double x = (double)k / pow(10.0, j);
            one(x, 10);
            one(x, 3);
            one(x, 17);
            one(nextafter(x, 1e300), 10);
        }
        one((double)k * 1e9 + 0.5, 10);
        one((double)k + 0.5, 1 + (int)((k & 0xffff) % 17));
    }
    /* around every power of ten */
    for (int e = -320; e <= 308; e++) {
        double p = pow(10.0, e);
        for (int d = 1; d <= 17; d++) {
            one(p, d);
            one(nextafter(p, 0.0), d);
            one(nextafter(p, 1e308), d);
            one(p * 9.9999999995, d);
            one(p * 9.99999999949, d);
        }
    }
    /* signed zeros, extremes, subnormals */
    const double special[] = {0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308,
                              1.7976931348623157e308, -1.7976931348623157e308, 1.0, -1.0,
                              0.1, 0.5, 2.5, 1e-5, 1e-4, 123456789012.0, 9999999999.5};
    for (size_t i = 0; i < sizeof special / sizeof *special; i++)
        for (int d = 1; d <= 17; d++)
            one(special[i], d);
    char buf[64];
    /* another rounding mode: printf's digits, not round-to-nearest's */
    fesetround(FE_UPWARD);
    for (int i = 0; i < 20000; i++) {
        uint64_t u = next();
        double x;
        memcpy(&x, &u, sizeof x);
        if (x == x)
            one(x, 1 + (int)(u % 17));
    }
    fesetround(FE_TONEAREST);
    /* beyond 17 digits: 17 (the documented range), never past 32 bytes */
    memset(buf, 'X', sizeof buf);
    size_t nb = lev_format_double(-1.2345e-300, 30, buf);
    CHECK(nb < 32 && buf[nb] == '\0' && buf[40] == 'X');
    char ref[64];
    snprintf(ref, sizeof ref, "%.17g", -1.2345e-300);
    CHECK(strcmp(buf, ref) == 0);
    CHECK_INT(lev_format_double(1.5, 10, buf), 3);
    CHECK(strcmp(buf, "1.5") == 0);
    lev_format_double(INFINITY, 10, buf);
    CHECK(strcmp(buf, "inf") == 0);
    printf("test_format: %ld values compared with snprintf, %ld differ\n", tried,
           mismatches);
    CHECK(tried > 10000000);
    CHECK_INT(mismatches, 0);
    return check_report_("test_format");
}
