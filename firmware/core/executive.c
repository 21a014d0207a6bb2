/*
 * executive.c - see executive.h.
 */
#include "executive.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>
#include <time.h>

#include "kin/kin_quat.h"

/* An external stop request (the caller's flag, e.g. set by its signal
 * handler): the executive only reads it. */
static int stop_requested(const exec_options *opt)
{
    return opt->stop != NULL && atomic_load_explicit(opt->stop, memory_order_relaxed) != 0;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void hist_add(uint64_t *hist, double seconds)
{
    double us = seconds * 1e6;
    long bin = us < 0 ? 0 : (long)us;
    if (bin >= EXEC_HIST_BINS)
        bin = EXEC_HIST_BINS - 1;
    hist[bin]++;
}

double exec_hist_percentile(const uint64_t *hist, double p)
{
    uint64_t total = 0;
    for (int i = 0; i < EXEC_HIST_BINS; i++)
        total += hist[i];
    if (total == 0)
        return 0.0;
    uint64_t want = (uint64_t)ceil(p * (double)total);
    if (want == 0)
        want = 1;
    uint64_t acc = 0;
    for (int i = 0; i < EXEC_HIST_BINS; i++) {
        acc += hist[i];
        if (acc >= want)
            return (i + 0.5) * 1e-6;
    }
    return EXEC_HIST_BINS * 1e-6;
}

/* ---- the scenario feeder (shared by both clocks) ------------------------------ */

typedef struct {
    const scenario *sc;
    int next;                 /* next event */
    double prev_issue_t;      /* when the previous event was issued [s] */
    uint32_t waiting_seq;     /* seq whose TSK-DONE a "done" event waits for */
    int done_seen;
    double done_t;
    int failed_cmds;
} feeder;

static double event_time(const feeder *f, const scenario_event *ev, double dt)
{
    switch (ev->when) {
    case WHEN_TICK: return (double)ev->tick * dt;
    case WHEN_TIME: return ev->t;
    case WHEN_AFTER_PREV: return f->prev_issue_t + ev->t;
    case WHEN_AFTER_DONE: return f->done_seen ? f->done_t + ev->t : INFINITY;
    }
    return INFINITY;
}

static void log_ack(const exec_options *opt, const ack *a, double t)
{
    FILE *out = opt->ack_log ? opt->ack_log : (opt->verbose ? stderr : NULL);
    if (!out)
        return;
    static const char *const kinds[] = { "?", "CMD-DONE", "CMD-FAIL", "TSK-DONE", "INIT-DONE" };
    fprintf(out, "t=%.3f seq=%u %s %s", t, a->seq, kinds[a->kind <= 4 ? a->kind : 0],
            cmd_name(a->cmd));
    if (a->code != ERR_NONE)
        fprintf(out, " code=%s", cmd_error_name(a->code));
    if (a->reason[0])
        fprintf(out, " \"%s\"", a->reason);
    for (int i = 0; i < a->ndata; i++)
        fprintf(out, "%s%.9g", i ? " " : " data=", a->data[i]);
    fputc('\n', out);
}

static void feeder_on_ack(feeder *f, const ack *a, double t)
{
    if (a->kind == ACK_CMD_FAIL && a->seq != 0)
        f->failed_cmds++;
    if (f->waiting_seq && a->seq == f->waiting_seq &&
        (a->kind == ACK_TSK_DONE || a->kind == ACK_CMD_FAIL)) {
        f->done_seen = 1;
        f->done_t = t;
        f->waiting_seq = 0;
    }
}

/* Issues every event due at time t. HAND and FAULT lines go to the cycle
 * through its queue (runtime_submit_sim): the plant belongs to the cycle's
 * thread; if that queue is full, this event and the ones after it wait for
 * the next call. `tick` is the cycle the refusals of the parser are
 * stamped with. */
static void feeder_run(feeder *f, modicas_runtime *rt, cpm *parser, double t, double dt,
                       uint64_t tick, const exec_options *opt)
{
    while (f->next < f->sc->n) {
        const scenario_event *ev = &f->sc->ev[f->next];
        double te = event_time(f, ev, dt);
        if (!(te <= t + 1e-12))
            return;
        if (ev->kind == EV_HAND || ev->kind == EV_FAULT || ev->kind == EV_PATIENT ||
            ev->kind == EV_POINTER) {
            rt_sim_event e;
            memset(&e, 0, sizeof(e));
            e.line = ev->line;
            if (ev->kind == EV_HAND) {
                e.kind = RT_SIM_HAND;
                e.hand = ev->hand;
            } else if (ev->kind == EV_PATIENT) {
                e.kind = RT_SIM_PATIENT;
                e.patient = ev->patient;
            } else if (ev->kind == EV_POINTER) {
                e.kind = RT_SIM_POINTER;
                memcpy(e.pointer, ev->pointer, sizeof(e.pointer));
            } else {
                e.kind = RT_SIM_FAULT;
                e.fault = ev->fault;
                e.fault_arg = ev->fault_arg;
            }
            if (!runtime_submit_sim(rt, &e))
                return;
        }
        f->next++;
        f->prev_issue_t = t;
        if (ev->kind == EV_COMMAND) {
            if (ev->cmd.wait) {
                f->waiting_seq = ev->cmd.seq;
                f->done_seen = 0;
            }
            ack fail;
            if (cpm_handle(parser, &ev->cmd, &fail) != ERR_NONE) {
                fail.tick = tick;
                log_ack(opt, &fail, t);
                feeder_on_ack(f, &fail, t);
                if (opt->on_ack)
                    opt->on_ack(opt->user, &fail);
            }
        }
    }
}

static void drain(modicas_runtime *rt, feeder *f, const exec_options *opt)
{
    rt_sim_event e;
    while (runtime_pop_sim_refusal(rt, &e)) {
        /* what the feeder printed when it called the HAL itself */
        if (e.kind == RT_SIM_FAULT)
            fprintf(stderr, "scenario line %d: FAULT: %s\n", e.line, hal_strerror(e.rc));
        else if (e.kind == RT_SIM_PATIENT || e.kind == RT_SIM_POINTER)
            fprintf(stderr, "scenario line %d: %s: %s\n", e.line,
                    e.kind == RT_SIM_PATIENT ? "PATIENT" : "POINTER", hal_strerror(e.rc));
        else if (opt->verbose)
            fprintf(stderr, "scenario line %d: HAND: %s\n", e.line, hal_strerror(e.rc));
    }
    ack a;
    while (runtime_pop_ack(rt, &a)) {
        double t = (double)a.tick / rt->cfg.rate_hz;
        log_ack(opt, &a, t);
        feeder_on_ack(f, &a, t);
        if (opt->on_ack)
            opt->on_ack(opt->user, &a);
    }
    telemetry_sample s;
    while (runtime_pop_telemetry(rt, &s)) {
        if (opt->telemetry_csv)
            telemetry_csv_row(opt->telemetry_csv, &s);
        if (opt->on_sample)
            opt->on_sample(opt->user, &s);
    }
}

/* ---- --clock sim ----------------------------------------------------------------- */

/* Seconds until cycle n of a paced schedule that started at wall time t0
 * with period h (negative: late). */
static double pace_wait(double t0, uint64_t n, double h)
{
    return t0 + (double)n * h - now_s();
}

static int run_sim(modicas_runtime *rt, cpm *parser, const scenario *sc,
                   const exec_options *opt, exec_stats *st)
{
    const double dt = rt->dt;
    double max_time = opt->max_time > 0 ? opt->max_time : 600.0;
    feeder f = { sc, 0, 0.0, 0, 0, 0.0, 0 };
    double wall0 = now_s();
    double pace0 = wall0;      /* the paced schedule: cycle pace_c0 due at pace0 */
    uint64_t pace_c0 = 0;
    int alive = 1;
    while (alive && !stop_requested(opt)) {
        double t = rt->t;
        if (t > max_time + 1e-9)
            break;
        feeder_run(&f, rt, parser, t, dt, rt->tick, opt);
        double c0 = opt->record_compute ? now_s() : 0.0;
        alive = runtime_cycle(rt);
        if (opt->record_compute) {
            double c = now_s() - c0;
            hist_add(st->compute_hist, c);
            if (c > st->compute_max)
                st->compute_max = c;
            /* in sim time there is no lateness, and overruns do not apply */
            runtime_note_timing(rt, 0.0, c, 0);
        }
        st->cycles++;
        drain(rt, &f, opt);
        if (!alive)
            break;
        if (rt->hal->caps & HAL_CAP_SIM) {
            int rc = hal_sim_step(rt->hal, dt);
            if (rc != HAL_OK) {
                fprintf(stderr, "modicasd: plant step failed: %s\n", hal_strerror(rc));
                runtime_close(rt); /* servos off, brakes on, the HAL closed */
                drain(rt, &f, opt);
                return -1;
            }
        }
        double wait = 0.0;
        if (opt->pace > 0) {
            wait = pace_wait(pace0, st->cycles - pace_c0, dt / opt->pace);
            if (wait < -dt / opt->pace) {
                /* more than a paced period behind: restart the schedule here
                 * rather than run the next cycles back to back (header) */
                pace0 = now_s();
                pace_c0 = st->cycles;
                st->pace_resyncs++;
                wait = 0.0;
            }
        }
        if (opt->poll) {
            /* the comm side may sleep on its waitset while we pace */
            opt->poll(opt->poll_user, parser, wait > 0 ? wait : 0.0);
            if (opt->pace > 0)
                wait = pace_wait(pace0, st->cycles - pace_c0, dt / opt->pace);
        }
        if (wait > 0) {
            struct timespec ts = { (time_t)wait, (long)((wait - floor(wait)) * 1e9) };
            nanosleep(&ts, NULL);
        }
    }
    st->wall_time = now_s() - wall0;
    st->sim_time = rt->t;
    if (opt->snapshot_png && rt->hal->opened)
        hal_render_png(rt->hal, opt->snapshot_png, 640, 480);
    int ended_in_exit = rt->state == SYS_EXIT;
    runtime_close(rt);
    drain(rt, &f, opt);
    if (!ended_in_exit && opt->max_time <= 0)
        fprintf(stderr, "modicasd: no EXIT within %.0f s of simulated time; stopped\n", max_time);
    return (ended_in_exit && rt->faults == 0) ? 0 : 1;
}

/* ---- --clock realtime --------------------------------------------------------------- */

typedef struct {
    modicas_runtime *rt;
    const exec_options *opt;
    exec_stats *st;
    double max_time;
    _Atomic int done;
    int result;
} rt_thread_ctx;

static void prefault_stack(void)
{
    volatile unsigned char buf[256 * 1024];
    for (size_t i = 0; i < sizeof(buf); i += 4096)
        buf[i] = 0;
}

static void ts_add_ns(struct timespec *t, long ns)
{
    t->tv_nsec += ns;
    while (t->tv_nsec >= 1000000000L) {
        t->tv_nsec -= 1000000000L;
        t->tv_sec++;
    }
}

static double ts_diff(const struct timespec *a, const struct timespec *b)
{
    return (double)(a->tv_sec - b->tv_sec) + (double)(a->tv_nsec - b->tv_nsec) * 1e-9;
}

static void *rt_thread(void *arg)
{
    rt_thread_ctx *c = arg;
    modicas_runtime *rt = c->rt;
    prefault_stack();
    const long period_ns = (long)llround(rt->dt * 1e9);
    struct timespec next, woke, end;
    clock_gettime(CLOCK_MONOTONIC, &next);
    ts_add_ns(&next, period_ns);
    int alive = 1;
    while (alive && !stop_requested(c->opt) && rt->t <= c->max_time + 1e-9) {
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL) == EINTR) {
        }
        clock_gettime(CLOCK_MONOTONIC, &woke);
        double late = ts_diff(&woke, &next);
        alive = runtime_cycle(rt);
        if (alive && (rt->hal->caps & HAL_CAP_SIM))
            hal_sim_step(rt->hal, rt->dt);
        clock_gettime(CLOCK_MONOTONIC, &end);
        double compute = ts_diff(&end, &woke);
        hist_add(c->st->late_hist, late);
        hist_add(c->st->compute_hist, compute);
        if (late > c->st->late_max)
            c->st->late_max = late;
        if (compute > c->st->compute_max)
            c->st->compute_max = compute;
        int overran = late + compute > rt->dt;
        if (overran)
            c->st->overruns++;
        runtime_note_timing(rt, late, compute, overran);
        c->st->cycles++;
        ts_add_ns(&next, period_ns);
        /* After a long stall, do not try to catch up with a burst of
         * cycles: skip to the next deadline in the future (counted). */
        struct timespec now;
        clock_gettime(CLOCK_MONOTONIC, &now);
        while (ts_diff(&now, &next) > 0)
            ts_add_ns(&next, period_ns);
    }
    atomic_store(&c->done, 1);
    return NULL;
}

static int run_realtime(modicas_runtime *rt, cpm *parser, const scenario *sc,
                        const exec_options *opt, exec_stats *st)
{
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
    /* A sanitizer build (make tsan, make asan) maps terabytes of shadow
     * memory: locking all of it would exhaust the machine's memory. */
#else
    if (!opt->no_mlock && mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
        fprintf(stderr, "modicasd: mlockall: %s (continuing without)\n", strerror(errno));
#endif
    /* Keep the CPUs out of deep idle states while the cycle runs: the PM QoS
     * request holds as long as the file stays open (kernel
     * Documentation/power/pm_qos_interface.rst). modicasd --check-rt
     * reports whether the device is there. */
    int dma_fd = open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
    if (dma_fd >= 0) {
        int32_t zero = 0;
        if (write(dma_fd, &zero, sizeof(zero)) != (ssize_t)sizeof(zero)) {
            close(dma_fd);
            dma_fd = -1;
        }
    }
    if (dma_fd < 0)
        fprintf(stderr, "modicasd: /dev/cpu_dma_latency: %s (CPU idle states not limited)\n",
                strerror(errno));
    rt_thread_ctx c;
    memset(&c, 0, sizeof(c));
    c.rt = rt;
    c.opt = opt;
    c.st = st;
    c.max_time = opt->max_time > 0 ? opt->max_time : 1e9;
    atomic_init(&c.done, 0);

    pthread_attr_t attr;
    pthread_attr_init(&attr);
    struct sched_param sp = { .sched_priority = rt->cfg.rt_priority };
    int have_fifo = 1;
    if (pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED) != 0 ||
        pthread_attr_setschedpolicy(&attr, SCHED_FIFO) != 0 ||
        pthread_attr_setschedparam(&attr, &sp) != 0)
        have_fifo = 0;
    if (rt->cfg.rt_cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(rt->cfg.rt_cpu, &set);
        pthread_attr_setaffinity_np(&attr, sizeof(set), &set);
    }
    pthread_t th;
    double wall0 = now_s();
    int rc = have_fifo ? pthread_create(&th, &attr, rt_thread, &c) : -1;
    if (rc != 0) {
        fprintf(stderr, "modicasd: SCHED_FIFO thread: %s (running at normal priority)\n",
                strerror(rc > 0 ? rc : EPERM));
        pthread_attr_destroy(&attr);
        pthread_attr_init(&attr);
        rc = pthread_create(&th, &attr, rt_thread, &c);
        if (rc != 0) {
            fprintf(stderr, "modicasd: pthread_create: %s\n", strerror(rc));
            if (dma_fd >= 0)
                close(dma_fd);
            return -1;
        }
    }
    pthread_attr_destroy(&attr);

    /* This thread is the normal-priority side: the scenario feeder (the
     * command parser's caller) and the recorder. */
    feeder f = { sc, 0, 0.0, 0, 0, 0.0, 0 };
    while (!atomic_load(&c.done)) {
        double t = now_s() - wall0;
        /* the cycle thread owns rt->tick: the parser's refusals carry the
         * tick of the last published cycle */
        runtime_snapshot snap;
        runtime_snapshot_read(rt, &snap);
        feeder_run(&f, rt, parser, t, rt->dt, snap.tick, opt);
        drain(rt, &f, opt);
        if (opt->poll) {
            opt->poll(opt->poll_user, parser, 0.001);
        } else {
            struct timespec ts = { 0, 1000 * 1000 };
            nanosleep(&ts, NULL);
        }
    }
    pthread_join(th, NULL);
    if (dma_fd >= 0)
        close(dma_fd);
    st->wall_time = now_s() - wall0;
    st->sim_time = rt->t;
    if (opt->snapshot_png && rt->hal->opened)
        hal_render_png(rt->hal, opt->snapshot_png, 640, 480);
    int ended_in_exit = rt->state == SYS_EXIT;
    runtime_close(rt);
    drain(rt, &f, opt);
    return (ended_in_exit && rt->faults == 0) ? 0 : 1;
}

int executive_run(modicas_runtime *rt, cpm *parser, const scenario *sc,
                  const exec_options *opt, exec_stats *st)
{
    memset(st, 0, sizeof(*st));
    if (opt->telemetry_csv)
        telemetry_csv_header(opt->telemetry_csv);
    if (rt->cfg.clock == CLOCK_MODE_REALTIME)
        return run_realtime(rt, parser, sc, opt, st);
    return run_sim(rt, parser, sc, opt, st);
}
