/*
 * bench_runtime - the runtime's benchmark (not a test): writes
 * build/bench/runtime.json.
 *
 *  1. compute time of runtime_cycle() per TCL-ROB sub-state on the `ideal`
 *     HAL (median, p99 over >= 20,000 cycles each);
 *  2. simulated-clock speed on the MuJoCo plant at 1 kHz, as a multiple of
 *     real time (target >= 20x);
 *  3. --clock realtime at 1 kHz: wake-up lateness (p50, p99, p99.9, max) of
 *     modicasd's cycle (MuJoCo plant) side by side with a bare
 *     clock_nanosleep loop at the same SCHED_FIFO priority, in the same run,
 *     and their ratio. The machine's timing is noisy; the bare loop is its
 *     floor.
 *
 * usage: bench_runtime --out FILE.json [--rt-seconds S (default 30)]
 */
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "comm/cpm.h"
#include "core/config.h"
#include "core/executive.h"
#include "core/runtime.h"
#include "core/scenario.h"

#include "bench_util.h"

static modicas_runtime rt;
static scenario scen;

static double pct(double *v, size_t n, double p)
{
    qsort(v, n, sizeof(double), bench_cmp_double);
    return bench_pct_sorted(v, n, p);
}

/* ---- 1. compute time per sub-state -------------------------------------------- */

#define PHASE_CYCLES 20000
static double samples[ROB__COUNT][PHASE_CYCLES];
static size_t nsamples[ROB__COUNT];

static int submit(cpm *p, const char *line, uint32_t seq)
{
    command c;
    char err[200];
    if (scenario_parse_command(line, &c, err, sizeof(err)) != 0) {
        fprintf(stderr, "bench: %s: %s\n", line, err);
        return -1;
    }
    c.seq = seq;
    c.host = 1;
    ack fail;
    if (cpm_handle(p, &c, &fail) != ERR_NONE) {
        fprintf(stderr, "bench: %s refused: %s\n", line, fail.reason);
        return -1;
    }
    return 0;
}

static void run_cycles(int n, int measure)
{
    for (int k = 0; k < n; k++) {
        rob_substate before = rt.rob.sub;
        double t0 = bench_now_s();
        runtime_cycle(&rt);
        double dt = bench_now_s() - t0;
        hal_sim_step(rt.hal, rt.dt);
        ack a;
        while (runtime_pop_ack(&rt, &a)) {
        }
        telemetry_sample s;
        while (runtime_pop_telemetry(&rt, &s)) {
        }
        if (measure && before == rt.rob.sub && nsamples[before] < PHASE_CYCLES)
            samples[before][nsamples[before]++] = dt;
    }
}

static int bench_substates(FILE *out)
{
    modicas_config cfg;
    config_defaults(&cfg);
    strcpy(cfg.hal, "ideal");
    char err[256];
    if (runtime_open(&rt, &cfg, err, sizeof(err)) != 0) {
        fprintf(stderr, "bench: %s\n", err);
        return -1;
    }
    cpm p;
    cpm_init(&p, &rt);
    uint32_t seq = 1;
    if (submit(&p, "INIT", seq++) || (run_cycles(2, 0), 0) || submit(&p, "START", seq++) ||
        (run_cycles(2, 0), 0) || submit(&p, "UNLOCK", seq++))
        return -1;
    run_cycles(2, 0);
    run_cycles(PHASE_CYCLES + 10, 1); /* HOLD */
    /* JVEL: refreshed well within the timeout */
    for (int k = 0; k < PHASE_CYCLES / 50 + 2; k++) {
        if (submit(&p, k % 2 ? "JVEL 2 -2 2 -2 2 -2" : "JVEL -2 2 -2 2 -2 2", seq++))
            return -1;
        run_cycles(50, 1);
    }
    for (int k = 0; k < PHASE_CYCLES / 50 + 2; k++) {
        if (submit(&p, k % 2 ? "CVEL 0 0 10 0 0 0" : "CVEL 0 0 -10 0 0 0", seq++))
            return -1;
        run_cycles(50, 1);
    }
    /* PTP back and forth, LIN back and forth */
    for (int k = 0; nsamples[ROB_PTP] < PHASE_CYCLES && k < 40; k++) {
        if (submit(&p, k % 2 ? "PTP 0 30 90 0 60 0" : "PTP 10 40 80 10 50 -10", seq++))
            return -1;
        run_cycles(3000, 1);
    }
    for (int k = 0; nsamples[ROB_LIN] < PHASE_CYCLES && k < 40; k++) {
        runtime_snapshot s;
        runtime_snapshot_read(&rt, &s);
        if (submit(&p, k % 2 ? "LIN 0 640.69 296.71 180 0 0" : "LIN 40 600 330 180 0 0", seq++))
            return -1;
        run_cycles(3000, 1);
    }
    runtime_close(&rt);
    fprintf(out, "  \"compute_per_substate_ideal_hal\": {\n");
    const rob_substate subs[] = { ROB_HOLD, ROB_JVEL, ROB_CVEL, ROB_PTP, ROB_LIN };
    printf("%-8s %12s %12s %8s\n", "substate", "median [ns]", "p99 [ns]", "cycles");
    for (size_t i = 0; i < sizeof(subs) / sizeof(subs[0]); i++) {
        rob_substate s = subs[i];
        size_t n = nsamples[s];
        double p99 = pct(samples[s], n, 0.99), p50 = pct(samples[s], n, 0.5);
        fprintf(out, "    \"%s\": {\"median_ns\": %.0f, \"p99_ns\": %.0f, \"cycles\": %zu}%s\n",
                rob_substate_name(s), p50 * 1e9, p99 * 1e9, n,
                i + 1 < sizeof(subs) / sizeof(subs[0]) ? "," : "");
        printf("%-8s %12.0f %12.0f %8zu\n", rob_substate_name(s), p50 * 1e9, p99 * 1e9, n);
    }
    fprintf(out, "  },\n");
    return 0;
}

/* ---- 2. sim speed on the plant -------------------------------------------------- */

static const char *speed_scenario =
    "@0 INIT\n@1 START\n@2 UNLOCK\n@200 PTP 10 40 80 10 50 -10 wait\n"
    "done PTP 0 30 90 0 60 0 wait\ndone PTP 10 40 80 10 50 -10 wait\n"
    "done PTP 0 30 90 0 60 0 wait\nt=20 EXIT\n";

/* Opens the runtime with cfg and runs the scenario scen to its end (the
 * executive; max_time [s], 0: none): 0, or -1 if the runtime does not open.
 * *wall: the run's wall-clock time [s]. */
static int run_scen(const modicas_config *cfg, double max_time, exec_stats *st, double *wall)
{
    char err[256];
    if (runtime_open(&rt, cfg, err, sizeof(err)) != 0) {
        fprintf(stderr, "bench: %s\n", err);
        return -1;
    }
    cpm p;
    cpm_init(&p, &rt);
    exec_options eo;
    memset(&eo, 0, sizeof(eo));
    eo.max_time = max_time;
    double w0 = bench_now_s();
    executive_run(&rt, &p, &scen, &eo, st);
    *wall = bench_now_s() - w0;
    return 0;
}

static int bench_sim_speed(FILE *out)
{
    modicas_config cfg;
    config_defaults(&cfg);
    char err[256];
    if (scenario_parse(&scen, speed_scenario, "speed", err, sizeof(err)) != 0) {
        fprintf(stderr, "bench: %s\n", err);
        return -1;
    }
    static exec_stats st;
    double wall;
    if (run_scen(&cfg, 0.0, &st, &wall) != 0)
        return -1;
    double x = st.sim_time / wall;
    fprintf(out, "  \"sim_clock_mujoco_1khz\": {\"sim_time_s\": %.3f, \"wall_time_s\": %.3f, "
                 "\"speed_x_realtime\": %.1f, \"target_x\": 20, \"meets_target\": %s},\n",
            st.sim_time, wall, x, x >= 20 ? "true" : "false");
    printf("sim clock, MuJoCo plant, 1 kHz: %.1f s simulated in %.2f s: %.1f x real time (target 20x: %s)\n",
           st.sim_time, wall, x, x >= 20 ? "PASS" : "MISS");
    return 0;
}

/* ---- 3. realtime lateness vs a bare loop ------------------------------------------- */

static uint64_t bare_hist[EXEC_HIST_BINS];
static double bare_max;

typedef struct { double seconds; int ok; } bare_ctx;

static void *bare_loop(void *arg)
{
    bare_ctx *c = arg;
    struct timespec next, woke;
    clock_gettime(CLOCK_MONOTONIC, &next);
    long n = (long)(c->seconds * 1000.0);
    for (long k = 0; k < n; k++) {
        next.tv_nsec += 1000000L;
        if (next.tv_nsec >= 1000000000L) {
            next.tv_nsec -= 1000000000L;
            next.tv_sec++;
        }
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL) == EINTR) {
        }
        clock_gettime(CLOCK_MONOTONIC, &woke);
        double late = (double)(woke.tv_sec - next.tv_sec) + (double)(woke.tv_nsec - next.tv_nsec) * 1e-9;
        long bin = (long)(late * 1e6);
        if (bin < 0) bin = 0;
        if (bin >= EXEC_HIST_BINS) bin = EXEC_HIST_BINS - 1;
        bare_hist[bin]++;
        if (late > bare_max)
            bare_max = late;
    }
    c->ok = 1;
    return NULL;
}

static int run_bare(double seconds, int prio)
{
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    struct sched_param sp = { .sched_priority = prio };
    pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
    pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
    pthread_attr_setschedparam(&attr, &sp);
    bare_ctx c = { seconds, 0 };
    pthread_t th;
    int rc = pthread_create(&th, &attr, bare_loop, &c);
    pthread_attr_destroy(&attr);
    if (rc != 0) {
        fprintf(stderr, "bench: SCHED_FIFO not available (%s): bare loop at normal priority\n",
                strerror(rc));
        if (pthread_create(&th, NULL, bare_loop, &c) != 0)
            return -1;
    }
    pthread_join(th, NULL);
    return c.ok ? 0 : -1;
}

static int bench_realtime(FILE *out, double seconds)
{
    mlockall(MCL_CURRENT | MCL_FUTURE);
    modicas_config cfg;
    config_defaults(&cfg);
    cfg.clock = CLOCK_MODE_REALTIME;
    cfg.max_time = seconds;
    char err[256];
    /* Same work as in the sim test: hold, then moves. */
    char text[512];
    snprintf(text, sizeof(text),
             "t=0 INIT\nt=0.01 START\nt=0.02 UNLOCK\nt=0.5 PTP 10 40 80 10 50 -10\n"
             "t=%.1f PTP 0 30 90 0 60 0\n", seconds / 2);
    if (scenario_parse(&scen, text, "rt", err, sizeof(err)) != 0) {
        fprintf(stderr, "bench: %s\n", err);
        return -1;
    }
    printf("realtime: bare clock_nanosleep loop, %.0f s at 1 kHz ...\n", seconds);
    fflush(stdout);
    if (run_bare(seconds, cfg.rt_priority) != 0)
        return -1;
    printf("realtime: modicasd cycle on the MuJoCo plant, %.0f s at 1 kHz ...\n", seconds);
    fflush(stdout);
    static exec_stats st;
    double wall;
    if (run_scen(&cfg, seconds, &st, &wall) != 0)
        return -1;

    double b50 = exec_hist_percentile(bare_hist, 0.5), b99 = exec_hist_percentile(bare_hist, 0.99);
    double b999 = exec_hist_percentile(bare_hist, 0.999);
    double m50 = exec_hist_percentile(st.late_hist, 0.5), m99 = exec_hist_percentile(st.late_hist, 0.99);
    double m999 = exec_hist_percentile(st.late_hist, 0.999);
    double c50 = exec_hist_percentile(st.compute_hist, 0.5), c99 = exec_hist_percentile(st.compute_hist, 0.99);
    fprintf(out,
            "  \"realtime_1khz\": {\"seconds\": %.1f, \"histogram_bin_us\": 1,\n"
            "    \"bare_clock_nanosleep\": {\"late_p50_us\": %.1f, \"late_p99_us\": %.1f, \"late_p999_us\": %.1f, \"late_max_us\": %.1f},\n"
            "    \"modicasd\": {\"late_p50_us\": %.1f, \"late_p99_us\": %.1f, \"late_p999_us\": %.1f, \"late_max_us\": %.1f,\n"
            "                 \"compute_p50_us\": %.1f, \"compute_p99_us\": %.1f, \"compute_max_us\": %.1f,\n"
            "                 \"cycles\": %llu, \"overruns\": %llu},\n"
            "    \"ratio_modicasd_over_bare\": {\"p50\": %.2f, \"p99\": %.2f, \"p999\": %.2f, \"max\": %.2f}\n"
            "  }\n",
            seconds, b50 * 1e6, b99 * 1e6, b999 * 1e6, bare_max * 1e6, m50 * 1e6, m99 * 1e6,
            m999 * 1e6, st.late_max * 1e6, c50 * 1e6, c99 * 1e6, st.compute_max * 1e6,
            (unsigned long long)st.cycles, (unsigned long long)st.overruns, m50 / b50, m99 / b99,
            m999 / b999, st.late_max / bare_max);
    printf("%-22s %10s %10s %10s %10s  [us]\n", "wake-up lateness", "p50", "p99", "p99.9", "max");
    printf("%-22s %10.1f %10.1f %10.1f %10.1f\n", "bare clock_nanosleep", b50 * 1e6, b99 * 1e6,
           b999 * 1e6, bare_max * 1e6);
    printf("%-22s %10.1f %10.1f %10.1f %10.1f\n", "modicasd (mujoco)", m50 * 1e6, m99 * 1e6,
           m999 * 1e6, st.late_max * 1e6);
    printf("%-22s %10.2f %10.2f %10.2f %10.2f\n", "ratio", m50 / b50, m99 / b99, m999 / b999,
           st.late_max / bare_max);
    printf("compute per cycle: p50 %.1f us, p99 %.1f us; overruns %llu of %llu cycles\n", c50 * 1e6,
           c99 * 1e6, (unsigned long long)st.overruns, (unsigned long long)st.cycles);
    return 0;
}

int main(int argc, char **argv)
{
    const char *outp = NULL;
    double rt_seconds = 30.0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--out") == 0 && i + 1 < argc)
            outp = argv[++i];
        else if (strcmp(argv[i], "--rt-seconds") == 0 && i + 1 < argc)
            rt_seconds = atof(argv[++i]);
        else if (strcmp(argv[i], "--help") == 0) {
            printf("usage: bench_runtime --out FILE.json [--rt-seconds S]\n");
            return 0;
        } else {
            fprintf(stderr, "usage: bench_runtime --out FILE.json [--rt-seconds S]\n");
            return 2;
        }
    }
    if (!outp || !(rt_seconds > 0)) {
        fprintf(stderr, "usage: bench_runtime --out FILE.json [--rt-seconds S]\n");
        return 2;
    }
    FILE *out = fopen(outp, "w");
    if (!out) {
        perror(outp);
        return 1;
    }
    time_t now = time(NULL);
    char date[32];
    strftime(date, sizeof(date), "%Y-%m-%dT%H:%M:%SZ", gmtime(&now));
    fprintf(out, "{\n  \"date\": \"%s\",\n", date);
    if (bench_substates(out) != 0 || bench_sim_speed(out) != 0 ||
        bench_realtime(out, rt_seconds) != 0) {
        fclose(out);
        return 1;
    }
    fprintf(out, "}\n");
    fclose(out);
    printf("wrote %s\n", outp);
    return 0;
}
