/*
 * check_rt.h - the readiness report of the real-time PC (modicasd --check-rt).
 *
 * Each check has a name (the JSON key, documented in docs/check-rt.md), the
 * value found, what it should be, and a verdict: pass, fail, or skip (does not
 * apply, e.g. the CAN checks with a simulated HAL). The PC is ready when no
 * check fails.
 *
 * Contract:
 *   - Reads the kernel's files under `root` + "/sys", "/proc", "/dev" (root ""
 *     is the running system; the tests give a directory with a made-up tree),
 *     asks the kernel about the CAN interface (can_link.h), and measures the
 *     wake-up lateness of a SCHED_FIFO thread at the control period on the
 *     control CPU, as the executive's realtime clock does
 *     (clock_nanosleep(TIMER_ABSTIME)). It blocks (the measurement for
 *     `measure_s` seconds); never call it from the cycle.
 *   - Every function returns 0, or -1 with err when it could not run at all
 *     (a bad expectation); a check that fails is a verdict, not an error.
 *   - No heap: the report and the histogram live in the caller's struct.
 */
#ifndef MODICAS_CHECK_RT_H
#define MODICAS_CHECK_RT_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "core/executive.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { CHECK_PASS = 0, CHECK_FAIL = 1, CHECK_SKIP = 2 } check_verdict;

#define CHECK_RT_MAX 24
#define CHECK_RT_TEXT 160

typedef struct {
    char name[32];                 /* JSON key: "preempt_rt", "isolcpus", ... */
    check_verdict verdict;
    char value[CHECK_RT_TEXT];     /* what was found */
    char expected[CHECK_RT_TEXT];  /* what it should be */
} check_rt_item;

/* What the PC should be: from modicasd's configuration. */
typedef struct {
    const char *root;        /* "" = this system; else a directory standing for "/" */
    int cpu;                 /* the control CPU ([executive] rt_cpu; -1: none configured) */
    int priority;            /* SCHED_FIFO priority of the cycle ([executive] rt_priority) */
    double period_s;         /* control period (1 / [executive] rate_hz) */
    double measure_s;        /* how long to measure wake-up lateness (0: do not measure) */
    double late_p99_max_s;   /* the wake-up lateness the cycle tolerates: p99 ... */
    double late_max_max_s;   /* ... and the maximum */
    const char *can_iface;   /* NULL: the HAL is not on CAN, CAN checks skipped */
    uint32_t can_bitrate;    /* [bit/s] */
    uint32_t can_data_bitrate; /* CAN FD data phase [bit/s] (0: classic CAN, not checked) */
    uint32_t can_restart_ms; /* automatic bus-off restart the link must have (0: any) */
    uint32_t can_txqueuelen; /* at least this */
} check_rt_expect;

typedef struct {
    check_rt_item item[CHECK_RT_MAX];
    int n;
    int failed;              /* how many checks failed */
    /* the measurement (valid when measured = 1) */
    int measured;
    int fifo;                /* the thread ran SCHED_FIFO at the priority */
    int pinned;              /* ... on the control CPU */
    uint64_t samples;
    double period_s;         /* the period measured at */
    double late_p50_s, late_p99_s, late_max_s;
    uint64_t hist[EXEC_HIST_BINS]; /* lateness histogram, 1 us bins */
} check_rt_report;

/* Defaults for everything but root and the configuration's values:
 * measure 10 s, p99 <= 5 % and max <= 20 % of the period. */
void check_rt_expect_default(check_rt_expect *e);

/* The kernel, CPU and limit checks from files under e->root. */
int check_rt_system(const check_rt_expect *e, check_rt_report *r, char *err, size_t errlen);
/* The CAN interface checks (skipped when e->can_iface is NULL). */
int check_rt_can(const check_rt_expect *e, check_rt_report *r, char *err, size_t errlen);
/* The wake-up lateness measurement (skipped when e->measure_s is 0). */
int check_rt_latency(const check_rt_expect *e, check_rt_report *r, char *err, size_t errlen);

/* All of the above. */
int check_rt_run(const check_rt_expect *e, check_rt_report *r, char *err, size_t errlen);

/* The report as a table for people, and as JSON (docs/check-rt.md). */
void check_rt_write_text(FILE *out, const check_rt_report *r);
void check_rt_write_json(FILE *out, const check_rt_report *r);

/* Is `cpu` in the kernel's CPU list syntax ("0-3,8,10-11")? 1 yes, 0 no. */
int check_rt_cpulist_has(const char *list, int cpu);

#ifdef __cplusplus
}
#endif

#endif
