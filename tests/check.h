/* Minimal test harness: each test program counts its checks and returns
 * non-zero when any failed; CTest runs the programs and sums them up. */
#ifndef LEVSIM_TESTS_CHECK_H
#define LEVSIM_TESTS_CHECK_H

#include <math.h>
#include <stdio.h>
#include <string.h>

static int check_failed_ = 0;
static int check_passed_ = 0;

#define CHECK_(cond, ...)                                                     \
    do {                                                                      \
        if (cond) {                                                           \
            check_passed_++;                                                  \
        } else {                                                              \
            check_failed_++;                                                  \
            fprintf(stderr, "%s:%d: check failed: ", __FILE__, __LINE__);     \
            fprintf(stderr, __VA_ARGS__);                                     \
            fputc('\n', stderr);                                              \
        }                                                                     \
    } while (0)

#define CHECK(cond) CHECK_((cond), "%s", #cond)

/* |a - b| <= tol */
#define CHECK_NEAR(a, b, tol)                                                 \
    do {                                                                      \
        double a_ = (a), b_ = (b), t_ = (tol);                                \
        CHECK_(fabs(a_ - b_) <= t_, "%s = %.12g, expected %s = %.12g (tol %g)", \
               #a, a_, #b, b_, t_);                                           \
    } while (0)

/* |a - b| <= rel * |b| */
#define CHECK_REL(a, b, rel)                                                  \
    do {                                                                      \
        double a_ = (a), b_ = (b), r_ = (rel);                                \
        CHECK_(fabs(a_ - b_) <= r_ * fabs(b_),                                \
               "%s = %.12g, expected %s = %.12g (rel %g)", #a, a_, #b, b_, r_); \
    } while (0)

#define CHECK_INT(a, b)                                                       \
    do {                                                                      \
        long a_ = (long)(a), b_ = (long)(b);                                  \
        CHECK_(a_ == b_, "%s = %ld, expected %ld", #a, a_, b_);               \
    } while (0)

/* The text s contains the substring sub. */
#define CHECK_CONTAINS(s, sub)                                                \
    do {                                                                      \
        const char *s_ = (s), *u_ = (sub);                                    \
        CHECK_(s_ && strstr(s_, u_) != NULL, "\"%s\" does not contain \"%s\"", \
               s_ ? s_ : "(null)", u_);                                       \
    } while (0)

static int check_report_(const char *name)
{
    printf("%s: %d checks passed, %d failed\n", name, check_passed_,
           check_failed_);
    return check_failed_ ? 1 : (check_passed_ ? 0 : 1);
}
#define CHECK_DONE() check_report_(__FILE__)

#endif
