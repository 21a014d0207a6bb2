/*
 * bench_util.h - what the C benchmarks (bench_runtime, bench_gvf, can_load)
 * share: a monotonic clock and sorting and percentiles of samples.
 * Header-only (static inline): each benchmark is one object of its own.
 */
#ifndef MODICAS_BENCH_UTIL_H
#define MODICAS_BENCH_UTIL_H

#include <math.h>
#include <stddef.h>
#include <time.h>

/* CLOCK_MONOTONIC [s]. */
static inline double bench_now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* qsort() comparison of doubles, ascending. */
static inline int bench_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The p-quantile (0 <= p <= 1) of v[0..n-1], sorted ascending: the
 * ceil(p n)-th smallest (at least the first, at most the last); 0 if n == 0. */
static inline double bench_pct_sorted(const double *v, size_t n, double p)
{
    if (n == 0)
        return 0.0;
    size_t k = (size_t)ceil(p * (double)n);
    if (k == 0)
        k = 1;
    if (k > n)
        k = n;
    return v[k - 1];
}

#endif
