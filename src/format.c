/* Numbers as text: printf's "%.*g" without printf.
 *
 * The digits of %.Pg are those of |x| correctly rounded to P significant
 * digits.  Up to 15 digits and for x from about 1e-13 to 1e31 (every value
 * a model writes), x * 10^k is formed exactly as a sum of two doubles
 * (Dekker's product with an exact power of ten, or a quotient with its
 * remainder), which fixes the integer part and the rounding digit unless
 * the fraction lies within 2^-40 of a half.  Other values, and those near
 * a halfway point, are scaled in long double (x86-64: a 64-bit
 * significand, so the product's relative error is below 2^-62 with two
 * roundings); what is still too close to call, and everything on
 * platforms whose long double is no wider than a double, goes to
 * snprintf.  The result is byte for byte what snprintf gives
 * (tests/test_format.c checks millions of doubles against it); the shape
 * (exponent or not, trailing zeros dropped) follows C's rules for %g. */
#include "internal.h"

#include <fenv.h>
#include <locale.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* 10^0 .. 10^27 are exact in a 64-bit significand (5^27 < 2^64). */
static const long double P10[28] = {
    1e0L,  1e1L,  1e2L,  1e3L,  1e4L,  1e5L,  1e6L,  1e7L,  1e8L,  1e9L,
    1e10L, 1e11L, 1e12L, 1e13L, 1e14L, 1e15L, 1e16L, 1e17L, 1e18L, 1e19L,
    1e20L, 1e21L, 1e22L, 1e23L, 1e24L, 1e25L, 1e26L, 1e27L};

/* 10^0 .. 10^22 are exact doubles (5^22 < 2^53). */
static const double D10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                               1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                               1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/* |x| * 10^k with at most two roundings. */
static long double scale10(long double x, int k)
{
    int a = k < 0 ? -k : k;
    long double p = a <= 27 ? P10[a] : P10[27] * (a - 27 <= 27 ? P10[a - 27] : 0.0L);
    if (a > 54) { /* beyond 10^54: powl, one more rounding (the margin allows) */
        p = powl(10.0L, (long double)a);
    }
    return k < 0 ? x / p : x * p;
}

static size_t fallback(double x, int digits, char *buf)
{
    /* at most 17 digits: "-d.dddddddddddddddde-308" is 24 bytes */
    int n = snprintf(buf, 32, "%.*g", digits, x);
    /* the text is the file's, not the locale's: a decimal comma becomes
     * the point */
    const char *radix = localeconv()->decimal_point;
    if (n > 0 && radix && radix[0] && radix[0] != '.' && !radix[1]) {
        char *c = memchr(buf, radix[0], (size_t)n);
        if (c)
            *c = '.';
    }
    return n > 0 ? (size_t)(n < 31 ? n : 31) : 0;
}

/* Two doubles whose sum is a * b exactly (Dekker, with Veltkamp's split;
 * no FMA needed, and the ISO C mode the library is built in does not
 * contract the expressions into one). */
static void two_prod(double a, double b, double *p, double *e)
{
    double c = 134217729.0 * a, ah = c - (c - a), al = a - ah;
    double d = 134217729.0 * b, bh = d - (d - b), bl = b - bh;
    *p = a * b;
    *e = ((ah * bh - *p) + ah * bl + al * bh) + al * bl;
}

/* The fast path for 1 .. 15 digits of a positive normal x from about
 * 1e-13 to 1e31 (the values a model writes): x * 10^k as a double-double
 * with 10^k exact (|k| <= 22), so that the integer part and the fraction
 * are known to within 2^-50; a fraction within 2^-40 of a half goes to the
 * careful path.  Gives the digits as an integer r in [10^(P-1), 10^P) and
 * the decimal exponent, or returns 0. */
static int digits_fast(double x, int digits, uint64_t *r_out, int *e_out)
{
    if (digits > 15)
        return 0;
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    int b = (int)((bits >> 52) & 0x7ff) - 1023;
    if (b < -44 || b > 100)
        return 0;
    /* floor(b log10 2): e is this or one more */
    int e = b >= 0 ? (b * 78913) >> 18 : -((-b * 78913 + (1 << 18) - 1) >> 18);
    /* 10^-22 .. 10^23 as the nearest doubles: enough to pick e */
    static const double NEAR10[46] = {
        1e-22, 1e-21, 1e-20, 1e-19, 1e-18, 1e-17, 1e-16, 1e-15, 1e-14, 1e-13,
        1e-12, 1e-11, 1e-10, 1e-9,  1e-8,  1e-7,  1e-6,  1e-5,  1e-4,  1e-3,
        1e-2,  1e-1,  1e0,   1e1,   1e2,   1e3,   1e4,   1e5,   1e6,   1e7,
        1e8,   1e9,   1e10,  1e11,  1e12,  1e13,  1e14,  1e15,  1e16,  1e17,
        1e18,  1e19,  1e20,  1e21,  1e22,  1e23};
    if (e >= -22 && e <= 22 && x >= NEAR10[e + 23])
        e++;
    const double lo_b = D10[digits - 1], hi_b = D10[digits];
    for (int tries = 0; tries < 3; tries++) {
        int k = digits - 1 - e;
        if (k > 22 || k < -22)
            return 0;
        double hi, lo;
        if (k >= 0) {
            two_prod(x, D10[k], &hi, &lo);
        } else {
            double q = x / D10[-k], ph, pl;
            two_prod(q, D10[-k], &ph, &pl);
            hi = q;
            lo = ((x - ph) - pl) / D10[-k];
        }
        double ipd = (double)(uint64_t)hi; /* hi < 2^50: the floor */
        double frac = (hi - ipd) + lo;
        if (frac < 0.0) {
            ipd -= 1.0;
            frac += 1.0;
        } else if (frac >= 1.0) {
            ipd += 1.0;
            frac -= 1.0;
        }
        if (ipd >= hi_b) {
            e++;
            continue;
        }
        if (ipd < lo_b) {
            e--;
            continue;
        }
        if (fabs(frac - 0.5) <= 0x1p-40)
            return 0;
        uint64_t r = (uint64_t)ipd + (frac > 0.5);
        if ((double)r >= hi_b) { /* rounded up to the next power of ten */
            r = (uint64_t)lo_b;
            e++;
        }
        *r_out = r;
        *e_out = e;
        return 1;
    }
    return 0;
}

static int digits_careful(double x, int digits, uint64_t *r_out, int *e_out);
static size_t shape(uint64_t r, int e, int digits, char *p0);

size_t lev_format_double(double x, int digits, char *buf)
{
    if (digits < 1)
        digits = 1;
    if (digits > 17)
        digits = 17; /* the documented range: buf holds 32 bytes */
    /* the margin holds for round-to-nearest; printf follows the caller's
     * rounding mode, and so does the fallback */
    if (!isfinite(x) || fegetround() != FE_TONEAREST)
        return fallback(x, digits, buf);
    char *p = buf;
    if (signbit(x)) {
        *p++ = '-';
        x = -x;
    }
    if (x == 0.0) {
        *p++ = '0';
        *p = '\0';
        return (size_t)(p - buf);
    }
    uint64_t r;
    int e;
    if (!(x >= 0x1p-1022 && digits_fast(x, digits, &r, &e)) &&
        (LDBL_MANT_DIG < 64 || !digits_careful(x, digits, &r, &e)))
        return (size_t)(p - buf) + fallback(x, digits, p);
    return (size_t)(p - buf) + shape(r, e, digits, p);
}

/* The digits of x (positive, finite) with long double: see the top. */
static int digits_careful(double x, int digits, uint64_t *r_out, int *e_out)
{
    /* the decimal exponent, then the P digits correctly rounded */
    int e = (int)floor(log10(x));
    uint64_t lo = (uint64_t)P10[digits - 1], hi = (uint64_t)P10[digits];
    long double s = 0.0L;
    int tries = 0;
    for (; tries < 4; tries++) {
        s = scale10((long double)x, digits - 1 - e);
        if (s >= (long double)hi)
            e++;
        else if (s < (long double)lo)
            e--;
        else
            break;
    }
    if (tries == 4)
        return 0;
    long double f = floorl(s);
    long double frac = s - f;
    /* the exact value may lie this far from s: a rounding digit within it
     * of a halfway point is decided by snprintf */
    long double margin = s * (8.0L * LDBL_EPSILON);
    if (fabsl(frac - 0.5L) <= margin)
        return 0;
    uint64_t r = (uint64_t)f + (frac > 0.5L);
    if (r >= hi) { /* rounded up to the next power of ten */
        r = lo;
        e++;
    }
    *r_out = r;
    *e_out = e;
    return 1;
}

static const char PAIRS[201] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/* %g's text of the digits r (exactly `digits` of them) at decimal exponent
 * e, into p; returns the length. */
static size_t shape(uint64_t r, int e, int digits, char *p0)
{
    char *p = p0;
    /* the digits, and how many are significant once zeros are dropped */
    char d[20];
    int i = digits;
    /* the last 8 digits in 32-bit arithmetic, then the rest */
    uint32_t low = (uint32_t)r;
    if (digits > 8) {
        uint64_t q8 = r / 100000000u;
        uint32_t l8 = (uint32_t)(r - q8 * 100000000u);
        for (int k = 0; k < 4; k++) {
            uint32_t q = l8 % 100u;
            l8 /= 100u;
            d[--i] = PAIRS[2 * q + 1];
            d[--i] = PAIRS[2 * q];
        }
        if (digits > 17 - 1) { /* 16 or 17 digits: 8 or 9 more */
            uint64_t q16 = q8 / 100000000u;
            l8 = (uint32_t)(q8 - q16 * 100000000u);
            for (int k = 0; k < 4; k++) {
                uint32_t q = l8 % 100u;
                l8 /= 100u;
                d[--i] = PAIRS[2 * q + 1];
                d[--i] = PAIRS[2 * q];
            }
            q8 = q16;
        }
        low = (uint32_t)q8;
    }
    while (i >= 2) {
        uint32_t q = low % 100u;
        low /= 100u;
        d[--i] = PAIRS[2 * q + 1];
        d[--i] = PAIRS[2 * q];
    }
    if (i == 1)
        d[0] = (char)('0' + low);
    int nd = digits;
    while (nd > 1 && d[nd - 1] == '0')
        nd--;
    if (e < -4 || e >= digits) {
        *p++ = d[0];
        if (nd > 1) {
            *p++ = '.';
            for (int k = 1; k < nd; k++)
                *p++ = d[k];
        }
        *p++ = 'e';
        int ae = e < 0 ? -e : e;
        *p++ = e < 0 ? '-' : '+';
        if (ae >= 100)
            *p++ = (char)('0' + ae / 100);
        *p++ = (char)('0' + ae / 10 % 10);
        *p++ = (char)('0' + ae % 10);
    } else if (e < 0) {
        *p++ = '0';
        *p++ = '.';
        for (int k = 0; k < -e - 1; k++)
            *p++ = '0';
        for (int k = 0; k < nd; k++)
            *p++ = d[k];
    } else {
        int ip = e + 1; /* digits before the point */
        if (nd <= ip) {
            for (int k = 0; k < nd; k++)
                *p++ = d[k];
            for (int k = nd; k < ip; k++)
                *p++ = '0';
        } else {
            for (int k = 0; k < ip; k++)
                *p++ = d[k];
            *p++ = '.';
            for (int k = ip; k < nd; k++)
                *p++ = d[k];
        }
    }
    *p = '\0';
    return (size_t)(p - p0);
}

/* ------------------------------------------------------------------ */
/* Text to number                                                       */
/* ------------------------------------------------------------------ */


static int word_ci(const char *p, const char *e, const char *w)
{
    size_t n = strlen(w);
    if ((size_t)(e - p) != n)
        return 0;
    for (size_t i = 0; i < n; i++)
        if ((p[i] | 0x20) != w[i])
            return 0;
    return 1;
}

/* The slow path: strtod on a copy, with the point the C locale in force
 * expects (a program that calls setlocale must not change what a file
 * means). */
static int scan_strtod(const char *s, size_t len, double *x)
{
    char buf[512];
    if (len >= sizeof buf)
        return 1;
    memcpy(buf, s, len);
    buf[len] = '\0';
    const char *radix = localeconv()->decimal_point;
    if (radix && radix[0] && radix[0] != '.' && !radix[1]) {
        char *dot = memchr(buf, '.', len);
        if (dot)
            *dot = radix[0];
    }
    char *end = NULL;
    double d = strtod(buf, &end);
    if (end != buf + len)
        return 1;
    if (isinf(d))
        return 3;
    *x = d;
    return 0;
}

int lev_scan_double(const char *s, size_t len, double *x)
{
    const char *p = s, *e = s + len;
    int neg = 0;
    if (p < e && (*p == '+' || *p == '-'))
        neg = *p++ == '-';
    if (p < e && ((*p | 0x20) == 'n' || (*p | 0x20) == 'i')) {
        if (word_ci(p, e, "nan"))
            return 2;
        if (word_ci(p, e, "inf") || word_ci(p, e, "infinity"))
            return 3;
        return 1;
    }
    uint64_t m = 0;
    int nd = 0, digits = 0, dexp = 0, cut = 0;
    while (p < e && *p >= '0' && *p <= '9') {
        int d = *p++ - '0';
        digits++;
        if (m == 0 && d == 0)
            continue;
        if (nd < 19) {
            m = m * 10 + (uint64_t)d;
            nd++;
        } else {
            dexp++;
            cut |= d;
        }
    }
    if (p < e && *p == '.') {
        p++;
        while (p < e && *p >= '0' && *p <= '9') {
            int d = *p++ - '0';
            digits++;
            if (m == 0 && d == 0) {
                dexp--;
                continue;
            }
            if (nd < 19) {
                m = m * 10 + (uint64_t)d;
                nd++;
                dexp--;
            } else {
                cut |= d;
            }
        }
    }
    if (!digits)
        return 1;
    long ex = 0;
    if (p < e && (*p | 0x20) == 'e') {
        p++;
        int eneg = 0;
        if (p < e && (*p == '+' || *p == '-'))
            eneg = *p++ == '-';
        if (!(p < e && *p >= '0' && *p <= '9'))
            return 1;
        while (p < e && *p >= '0' && *p <= '9') {
            if (ex < 100000)
                ex = ex * 10 + (*p - '0');
            p++;
        }
        if (eneg)
            ex = -ex;
    }
    if (p != e)
        return 1;
    if (m == 0) { /* every digit a zero, whatever the exponent */
        *x = neg ? -0.0 : 0.0;
        return 0;
    }
    long k = dexp + ex;
    if (!cut && m <= ((uint64_t)1 << 53) && k >= -22 && k <= 22 &&
        fegetround() == FE_TONEAREST) {
        /* Clinger's fast path: both operands exact, one rounding */
        double d = (double)m;
        d = k < 0 ? d / D10[-k] : d * D10[k];
        *x = neg ? -d : d;
        return 0;
    }
    return scan_strtod(s, len, x);
}
