/* Numbers as text: printf's "%.*g" without printf.
 *
 * The digits of %.Pg are those of |x| correctly rounded to P significant
 * digits.  x * 10^k is computed in long double (x86-64: a 64-bit
 * significand, so the product's relative error is below 2^-62 with two
 * roundings), which fixes the rounding digit unless the scaled value lies
 * within that error of a halfway point; those rare values, and platforms
 * whose long double is no wider than a double, go to snprintf.  The result
 * is byte for byte what snprintf gives (tests/test_format.c checks
 * millions of doubles against it); the shape (exponent or not, trailing
 * zeros dropped) follows C's rules for %g. */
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

size_t lev_format_double(double x, int digits, char *buf)
{
    if (digits < 1)
        digits = 1;
    if (digits > 17)
        digits = 17; /* the documented range: buf holds 32 bytes */
    /* the margin holds for round-to-nearest; printf follows the caller's
     * rounding mode, and so does the fallback */
    if (!isfinite(x) || LDBL_MANT_DIG < 64 || fegetround() != FE_TONEAREST)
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
        return (size_t)(p - buf) + fallback(x, digits, p);
    long double f = floorl(s);
    long double frac = s - f;
    /* the exact value may lie this far from s: a rounding digit within it
     * of a halfway point is decided by snprintf */
    long double margin = s * (8.0L * LDBL_EPSILON);
    if (fabsl(frac - 0.5L) <= margin)
        return (size_t)(p - buf) + fallback(x, digits, p);
    uint64_t r = (uint64_t)f + (frac > 0.5L);
    if (r >= hi) { /* rounded up to the next power of ten */
        r = lo;
        e++;
    }
    /* the digits, and how many are significant once zeros are dropped */
    char d[20];
    for (int i = digits - 1; i >= 0; i--) {
        d[i] = (char)('0' + r % 10);
        r /= 10;
    }
    int nd = digits;
    while (nd > 1 && d[nd - 1] == '0')
        nd--;
    if (e < -4 || e >= digits) {
        *p++ = d[0];
        if (nd > 1) {
            *p++ = '.';
            memcpy(p, d + 1, (size_t)(nd - 1));
            p += nd - 1;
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
        for (int i = 0; i < -e - 1; i++)
            *p++ = '0';
        memcpy(p, d, (size_t)nd);
        p += nd;
    } else {
        int ip = e + 1; /* digits before the point */
        if (nd <= ip) {
            memcpy(p, d, (size_t)ip > (size_t)nd ? (size_t)nd : (size_t)ip);
            p += nd < ip ? nd : ip;
            for (int i = nd; i < ip; i++)
                *p++ = '0';
        } else {
            memcpy(p, d, (size_t)ip);
            p += ip;
            *p++ = '.';
            memcpy(p, d + ip, (size_t)(nd - ip));
            p += nd - ip;
        }
    }
    *p = '\0';
    return (size_t)(p - buf);
}

/* ------------------------------------------------------------------ */
/* Text to number                                                       */
/* ------------------------------------------------------------------ */

/* 10^0 .. 10^22 are exact doubles (5^22 < 2^53). */
static const double D10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                               1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                               1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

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
