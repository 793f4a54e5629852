/* Helpers shared by the log, filter and CVT identification sources. */
#ifndef LEVSIM_LOG_INTERNAL_H
#define LEVSIM_LOG_INTERNAL_H

#include "internal.h"
#include "levsim/log.h"

#include <stddef.h>

#define LEV_KMH_PER_MPS 3.6
#define LEV_PI 3.14159265358979323846

/* Sorts a[0..n-1] ascending (insertion sort below 32 elements, else qsort)
 * and returns the median (mean of the two middle values for even n);
 * NAN for n == 0. */
double lev_sort_median(double *a, size_t n);

/* The quantity bit of a log's mask. */
#define LEV_QBIT(q) (1u << (unsigned)(q))

/* Copies the column bookkeeping (name, file, columns, units, unused list)
 * of src into dst. */
void lev_log_copy_meta(lev_log *dst, const lev_log *src);

#endif
