/*
 * modicasd - the modicas real-time target: one binary (thesis chapter 4).
 *
 * main() reads top to bottom: usage, parse, configure, open the HAL, run the
 * executive, report, close.
 *
 * Exit codes:
 *   0  the run reached EXIT with no fault latched
 *   1  the run ended otherwise (a fault, the time limit, a signal)
 *   2  usage or configuration error (message names the file, line and key)
 *   3  the HAL instance could not be opened
 *   4  the DDS transport could not be opened (--dds)
 *   5  the HAL instance is a loadable module that is not installed or does
 *      not load (`--hal mujoco`: the package modicas-sim, hal_mujoco.so)
 * With --check-rt (the readiness report, docs/check-rt.md):
 *   0  ready (no check failed), 1 not ready (the failing checks listed),
 *   2  usage or configuration error
 *
 * Under systemd (Type=notify, docs/deployment.md "The service"): READY=1
 * once the HAL and the comm process are open, WATCHDOG=1 from the
 * supervisor loop while the cycle and the comm side make progress
 * (comm/svc_notify.h), STOPPING=1 at the end. Without NOTIFY_SOCKET: nothing.
 */
#include <getopt.h>
#include <inttypes.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "comm/comm_dds.h"
#include "comm/comm_proc.h"
#include "comm/cpm.h"
#include "core/check_rt.h"
#include "comm/svc_notify.h"
#include "core/config.h"
#include "core/executive.h"
#include "core/runtime.h"
#include "core/scenario.h"
#include "hal.h"
#include "hal_path.h"

/* The HAL modules this project ships, and the package that has them: what
 * the message for a missing module names. */
static const struct { const char *hal, *package; } hal_modules[] = {
    { "mujoco", "modicas-sim" },
};

static void usage(FILE *out)
{
    fprintf(out,
            "usage: modicasd [options]\n"
            "\n"
            "The modicas target for the PA10-6C: state machine, task loops, motion\n"
            "controllers, on a HAL instance chosen by name.\n"
            "\n"
            "  --hal NAME            HAL instance: linked in: ");
    for (const char *const *n = hal_names(); *n; n++)
        fprintf(out, "%s%s", n == hal_names() ? "" : ", ", *n);
    char dir[256], why[200];
    if (hal_path_module_dir(dir, sizeof dir, why, sizeof why) != 0)
        snprintf(dir, sizeof dir, "(unknown: %.200s)", why);
    fprintf(out, ";\n                        loadable modules (hal_NAME.so in %s,\n"
                 "                        $MODICAS_HAL_DIR overrides): ", dir);
    for (size_t i = 0; i < sizeof hal_modules / sizeof hal_modules[0]; i++)
        fprintf(out, "%s%s (package %s)", i ? ", " : "", hal_modules[i].hal,
                hal_modules[i].package);
    fprintf(out,
            "; default mujoco\n"
            "  --clock sim|realtime  lockstep with the plant, or SCHED_FIFO at absolute\n"
            "                        deadlines (default sim)\n"
            "  --pace X              sim clock: X times real time (0 = as fast as possible)\n"
            "  --rate HZ             control rate (default 1000)\n"
            "  --config FILE         INI configuration (see config/modicasd.ini);\n"
            "                        without it: built-in defaults, safe for the plant\n"
            "  --scenario FILE       commands at given ticks/times (docs/scenario.md)\n"
            "  --telemetry-out FILE  one CSV row per cycle (SI units)\n"
            "  --ack-log FILE        acknowledgements, one per line ('-' = stdout)\n"
            "  --max-time S          stop after S seconds of executive time\n"
            "  --snapshot FILE.png   render the plant at the end (mujoco)\n"
            "  --stats-json FILE     timing statistics of the run\n"
            "  --can IFACE           CAN interface for --hal pa10_can\n"
            "  --nav NAME            navigation instance, apart from the arm's: ndi, mujoco,\n"
            "                        none (default: the arm's instance if it has a camera)\n"
            "  --ndi HOST[:PORT]     the NDI tracker for --nav ndi (default port 8765;\n"
            "                        alone it implies --nav ndi; docs/ndi.md)\n"
            "  --dds, --no-dds       commands, acks and telemetry over Cyclone DDS\n"
            "                        (docs/protocol.md); default: on without --scenario,\n"
            "                        off with one (--domain turns it on)\n"
            "  --domain N            DDS domain id (default 0)\n"
            "  --partition NAME      DDS partition (default modicas)\n"
            "  --host-lease S        liveliness lease a host must offer [s] (default 0.5);\n"
            "                        the owner lost in RUNNING is a fault (ramp, stop);\n"
            "                        also how long the comm process (modicasd-comm) may\n"
            "                        fall silent before it counts as stalled\n"
            "  --security DIR        DDS Security with the keystore DIR (default\n"
            "                        $MODICAS_SECURITY; docs/security.md): only\n"
            "                        authenticated hosts, the owner is an identity\n"
            "  --check-rt            report whether this PC is ready for the cycle (PREEMPT_RT,\n"
            "                        isolated control CPU, limits, the CAN link, a 10 s\n"
            "                        wake-up lateness measurement) and exit; docs/check-rt.md\n"
            "  --check-seconds S     length of that measurement (default 10; 0 = none)\n"
            "  --json                --check-rt: the report as JSON on stdout\n"
            "  -v, --verbose         acknowledgements to stderr\n"
            "  -h, --help            this text\n"
            "\n"
            "Exit codes: 0 reached EXIT without a fault; 1 ended otherwise (fault,\n"
            "time limit, signal); 2 usage or configuration error; 3 HAL open failed;\n"
            "4 DDS could not be opened (also: the --security keystore refused, with why);\n"
            "5 the HAL is a module that is not installed or does not load (the message\n"
            "names the package: modicas-sim for mujoco).\n"
            "With --check-rt: 0 ready, 1 not ready, 2 usage or configuration error.\n"
            "Environment: MODICAS_HAL_DIR (HAL modules), MODICAS_MODEL_DIR (the plant's\n"
            "models; default <exe dir>/../share/modicas/models; [hal] model overrides).\n");
}

static void write_stats(const char *path, const exec_stats *st, const modicas_runtime *rt)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        perror(path);
        return;
    }
    fprintf(f,
            "{\"cycles\": %" PRIu64 ", \"overruns\": %" PRIu64 ", \"wall_time_s\": %.6f, "
            "\"sim_time_s\": %.6f, \"speed_x_realtime\": %.3f, "
            "\"late_p50_s\": %.9f, \"late_p99_s\": %.9f, \"late_p999_s\": %.9f, \"late_max_s\": %.9f, "
            "\"compute_p50_s\": %.9f, \"compute_p99_s\": %.9f, \"compute_max_s\": %.9f, "
            "\"pace_resyncs\": %" PRIu64 ", \"final_state\": \"%s\", \"faults\": %u, "
            "\"nav_instance\": \"%s\", \"nav_frames\": %" PRIu64 ", \"nav_frame_number\": %u}\n",
            st->cycles, st->overruns, st->wall_time, st->sim_time,
            st->wall_time > 0 ? st->sim_time / st->wall_time : 0.0,
            exec_hist_percentile(st->late_hist, 0.5), exec_hist_percentile(st->late_hist, 0.99),
            exec_hist_percentile(st->late_hist, 0.999), st->late_max,
            exec_hist_percentile(st->compute_hist, 0.5),
            exec_hist_percentile(st->compute_hist, 0.99), st->compute_max,
            st->pace_resyncs, sys_state_name(rt->state), rt->faults,
            rt->cfg.nav[0] ? rt->cfg.nav : (rt->hal ? rt->hal->name : ""), rt->nav.frames,
            rt->nav.last.frame_number);
    fclose(f);
}

/* modicasd --check-rt: the readiness report for this configuration. */
static int run_check_rt(const modicas_config *cfg, double seconds, int json)
{
    if (!(seconds >= 0 && seconds <= 3600)) {
        fprintf(stderr, "modicasd: --check-seconds: %g is outside [0, 3600]\n", seconds);
        return 2;
    }
    check_rt_expect e;
    check_rt_expect_default(&e);
    e.cpu = cfg->rt_cpu;
    e.priority = cfg->rt_priority;
    e.period_s = 1.0 / cfg->rate_hz;
    e.late_p99_max_s = 0.05 * e.period_s;
    e.late_max_max_s = 0.20 * e.period_s;
    e.measure_s = seconds;
    /* [hal] can is IFACE[,options]: the interface is what precedes a ',' */
    char iface[CFG_HAL_NAME_LEN];
    snprintf(iface, sizeof(iface), "%.*s", (int)strcspn(cfg->can_iface, ","), cfg->can_iface);
    e.can_iface = strcmp(cfg->hal, "pa10_can") == 0 ? iface : NULL;
    e.can_bitrate = (uint32_t)cfg->can_bitrate;
    e.can_data_bitrate = (uint32_t)cfg->can_data_bitrate;
    e.can_restart_ms = (uint32_t)cfg->can_restart_ms;
    e.can_txqueuelen = (uint32_t)cfg->can_txqueuelen;
    static check_rt_report rep; /* holds a histogram: not on the stack */
    char err[256];
    if (!json && seconds > 0)
        fprintf(stderr, "modicasd: check-rt: measuring wake-up lateness at %.0f Hz for %g s ...\n",
                cfg->rate_hz, seconds);
    if (check_rt_run(&e, &rep, err, sizeof(err)) != 0) {
        fprintf(stderr, "modicasd: %s\n", err);
        return 2;
    }
    if (json)
        check_rt_write_json(stdout, &rep);
    else
        check_rt_write_text(stdout, &rep);
    return rep.failed == 0 ? 0 : 1;
}

/* Large: the runtime holds its queues' storage. Static, not on the stack. */
/* SIGINT/SIGTERM end the run the same way as the time limit: the executive
 * polls this flag (the handler only sets it). The one process-wide flag,
 * owned by main, since a signal handler has no other way to reach state. */
static _Atomic int stop_signalled; /* lock-free: async-signal-safe (C11 7.14.1.1) */

static void on_stop_signal(int sig)
{
    (void)sig;
    atomic_store_explicit(&stop_signalled, 1, memory_order_relaxed);
}

static modicas_runtime runtime;
static scenario scen;

/* The supervisor's turn between cycles (exec_options.poll): the comm
 * process's supervision and relay, then the systemd watchdog, which sees
 * both the cycle's published tick and the comm child's beat. */
typedef struct {
    modicas_runtime *rt;
    comm_proc *comm;                /* NULL: no DDS, no comm process */
    svc_notify *sn;
} supervisor;

static double mono_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void supervisor_poll(void *user, cpm *parser, double timeout)
{
    supervisor *s = user;
    if (s->comm) {
        comm_proc_poll(s->comm, parser, timeout);
    } else if (timeout > 0) {
        struct timespec ts = { (time_t)timeout, (long)((timeout - (double)(time_t)timeout) * 1e9) };
        nanosleep(&ts, NULL);
    }
    if (!svc_watchdog_enabled(s->sn))
        return;
    runtime_snapshot snap;
    runtime_snapshot_read(s->rt, &snap);
    int alive = 0;
    uint64_t beat = 0;
    if (s->comm && s->comm->link) {
        alive = comm_proc_child(s->comm) > 0 &&
                atomic_load(&s->comm->link->child_state) == COMM_CHILD_READY;
        beat = atomic_load(&s->comm->link->beat);
    }
    svc_watchdog_poll(s->sn, mono_s(), snap.tick, s->comm != NULL, alive, beat);
}

int main(int argc, char **argv)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof(sa));
    sa.sa_handler = on_stop_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    static const struct option opts[] = {
        { "hal", required_argument, 0, 'H' },
        { "clock", required_argument, 0, 'c' },
        { "pace", required_argument, 0, 'p' },
        { "rate", required_argument, 0, 'r' },
        { "config", required_argument, 0, 'C' },
        { "scenario", required_argument, 0, 's' },
        { "telemetry-out", required_argument, 0, 't' },
        { "ack-log", required_argument, 0, 'a' },
        { "max-time", required_argument, 0, 'm' },
        { "snapshot", required_argument, 0, 'S' },
        { "stats-json", required_argument, 0, 'j' },
        { "can", required_argument, 0, 'n' },
        { "nav", required_argument, 0, 'N' },
        { "ndi", required_argument, 0, 'I' },
        { "dds", no_argument, 0, 'D' },
        { "no-dds", no_argument, 0, 'X' },
        { "domain", required_argument, 0, 'd' },
        { "partition", required_argument, 0, 'P' },
        { "host-lease", required_argument, 0, 'L' },
        { "security", required_argument, 0, 'K' },
        { "check-rt", no_argument, 0, 'R' },
        { "check-seconds", required_argument, 0, 'T' },
        { "json", no_argument, 0, 'J' },
        { "verbose", no_argument, 0, 'v' },
        { "help", no_argument, 0, 'h' },
        { 0, 0, 0, 0 },
    };
    const char *hal = NULL, *clock = NULL, *config = NULL, *scen_path = NULL;
    const char *tel = NULL, *acklog = NULL, *snapshot = NULL, *stats = NULL, *can = NULL;
    const char *nav = NULL, *ndi = NULL;
    double pace = -1, rate = -1, max_time = -1;
    int verbose = 0;
    int check_rt = 0, json = 0;
    double check_seconds = 10.0;
    int dds = -1; /* -1: the default (on without a scenario) */
    double domain = -1, host_lease = -1;
    const char *partition = NULL;
    const char *security = getenv("MODICAS_SECURITY");
    int o, idx = -1;
    while ((idx = -1, o = getopt_long(argc, argv, "vh", opts, &idx)) != -1) {
        char *end = NULL;
        switch (o) {
        case 'H': hal = optarg; break;
        case 'c': clock = optarg; break;
        case 'p': pace = strtod(optarg, &end); break;
        case 'r': rate = strtod(optarg, &end); break;
        case 'C': config = optarg; break;
        case 's': scen_path = optarg; break;
        case 't': tel = optarg; break;
        case 'a': acklog = optarg; break;
        case 'm': max_time = strtod(optarg, &end); break;
        case 'S': snapshot = optarg; break;
        case 'j': stats = optarg; break;
        case 'n': can = optarg; break;
        case 'N': nav = optarg; break;
        case 'I': ndi = optarg; break;
        case 'D': dds = 1; break;
        case 'X': dds = 0; break;
        case 'd': domain = strtod(optarg, &end); if (dds < 0) dds = 1; break;
        case 'P': partition = optarg; break;
        case 'L': host_lease = strtod(optarg, &end); break;
        case 'K': security = optarg; break;
        case 'R': check_rt = 1; break;
        case 'T': check_seconds = strtod(optarg, &end); break;
        case 'J': json = 1; break;
        case 'v': verbose = 1; break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
        if (end && (*end != '\0' || end == optarg)) {
            fprintf(stderr, "modicasd: --%s: '%s' is not a number\n",
                    idx >= 0 ? opts[idx].name : "?", optarg);
            return 2;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "modicasd: unexpected argument '%s'\n", argv[optind]);
        usage(stderr);
        return 2;
    }

    modicas_config cfg;
    config_defaults(&cfg);
    char err[512];
    if (config && config_load(&cfg, config, err, sizeof(err)) != 0) {
        fprintf(stderr, "modicasd: %s\n", err);
        return 2;
    }
    /* The command line wins over the file. */
    if (hal) {
        if (strlen(hal) >= sizeof(cfg.hal)) {
            fprintf(stderr, "modicasd: --hal: name too long\n");
            return 2;
        }
        strcpy(cfg.hal, hal);
    }
    if (can) {
        if (strlen(can) >= sizeof(cfg.can_iface)) {
            fprintf(stderr, "modicasd: --can: name too long\n");
            return 2;
        }
        strcpy(cfg.can_iface, can);
    }
    if (nav) {
        if (strlen(nav) >= sizeof(cfg.nav)) {
            fprintf(stderr, "modicasd: --nav: name too long\n");
            return 2;
        }
        strcpy(cfg.nav, nav);
    }
    if (ndi) {
        if (strlen(ndi) >= sizeof(cfg.nav_addr)) {
            fprintf(stderr, "modicasd: --ndi: address too long\n");
            return 2;
        }
        strcpy(cfg.nav_addr, ndi);
        if (!nav && cfg.nav[0] == '\0')
            strcpy(cfg.nav, "ndi"); /* --ndi alone: the tracker */
    }
    if (clock) {
        if (strcmp(clock, "sim") == 0)
            cfg.clock = CLOCK_MODE_SIM;
        else if (strcmp(clock, "realtime") == 0)
            cfg.clock = CLOCK_MODE_REALTIME;
        else {
            fprintf(stderr, "modicasd: --clock: expected sim or realtime, got '%s'\n", clock);
            return 2;
        }
    }
    if (pace >= 0) cfg.pace = pace;
    if (rate > 0) cfg.rate_hz = rate;
    if (max_time >= 0) cfg.max_time = max_time;
    if (rate == 0 || (rate > 0 && (rate < 10 || rate > 10000))) {
        fprintf(stderr, "modicasd: --rate: %g is outside [10, 10000] Hz\n", rate);
        return 2;
    }
    if (config_validate(&cfg, err, sizeof(err)) != 0) {
        fprintf(stderr, "modicasd: %s\n", err);
        return 2;
    }

    if (check_rt)
        return run_check_rt(&cfg, check_seconds, json);
    if (json) {
        fprintf(stderr, "modicasd: --json goes with --check-rt\n");
        return 2;
    }

    /* DDS (docs/protocol.md): on by default when no scenario drives the run. */
    if (dds < 0)
        dds = scen_path == NULL;
    comm_dds_options co;
    comm_dds_options_default(&co);
    co.verbose = verbose;
    co.security = security && *security ? security : NULL;
    if (domain >= 0) {
        if (domain > 230 || domain != (double)(uint32_t)domain) {
            fprintf(stderr, "modicasd: --domain: %g is not an integer in [0, 230]\n", domain);
            return 2;
        }
        co.domain = (uint32_t)domain;
    }
    if (host_lease >= 0) {
        if (!(host_lease >= 0.01 && host_lease <= 60.0)) {
            fprintf(stderr, "modicasd: --host-lease: %g s is outside [0.01, 60]\n", host_lease);
            return 2;
        }
        co.host_lease = host_lease;
    }
    if (partition) {
        if (strlen(partition) >= sizeof(co.partition)) {
            fprintf(stderr, "modicasd: --partition: name too long\n");
            return 2;
        }
        strcpy(co.partition, partition);
    }

    scen.n = 0;
    if (scen_path && scenario_load(&scen, scen_path, err, sizeof(err)) != 0) {
        fprintf(stderr, "modicasd: %s\n", err);
        return 2;
    }

    /* The HAL by name: linked in, or a module loaded now (not in the cycle). */
    hal_instance *inst = NULL;
    int lrc = hal_lookup(cfg.hal, &inst, err, sizeof(err));
    if (lrc == HAL_ENOENT || lrc == HAL_EMODULE) {
        const char *pkg = NULL;
        for (size_t i = 0; i < sizeof hal_modules / sizeof hal_modules[0]; i++)
            if (strcmp(hal_modules[i].hal, cfg.hal) == 0)
                pkg = hal_modules[i].package;
        if (pkg) {
            fprintf(stderr, "modicasd: --hal %s: %s\nmodicasd: the '%s' HAL is a loadable module, "
                            "in the package %s: install it (apt install %s), or set "
                            "MODICAS_HAL_DIR to the directory with hal_%s.so\n",
                    cfg.hal, err, cfg.hal, pkg, pkg, cfg.hal);
            return 5;
        }
        if (lrc == HAL_EMODULE) {
            fprintf(stderr, "modicasd: --hal %s: %s\n", cfg.hal, err);
            return 5;
        }
        /* an unknown name: runtime_open below says which names are known (exit 2) */
    }
    if (inst) {
        char warn[1024];
        if (hal_missing_services(inst, warn, sizeof(warn)) > 0)
            fputs(warn, stderr);
    }
    if (runtime_open(&runtime, &cfg, err, sizeof(err)) != 0) {
        fprintf(stderr, "modicasd: %s\n", err);
        return inst ? 3 : 2;
    }
    cpm parser;
    cpm_init(&parser, &runtime);

    FILE *tf = NULL, *af = NULL;
    if (tel && !(tf = fopen(tel, "w"))) {
        perror(tel);
        runtime_close(&runtime);
        return 2;
    }
    if (acklog) {
        af = strcmp(acklog, "-") == 0 ? stdout : fopen(acklog, "w");
        if (!af) {
            perror(acklog);
            runtime_close(&runtime);
            return 2;
        }
    }
    exec_options eo = { tf, af, verbose, cfg.pace, cfg.max_time, snapshot, stats != NULL,
                        NULL, NULL, NULL, NULL, NULL, &stop_signalled, 0 };
    /* The network side runs in a child process, modicasd-comm
     * (firmware/comm/comm_proc.h): nothing a peer does can stop the cycle. */
    static comm_proc comm;
    if (dds) {
        if (comm_proc_start(&comm, &co, &runtime, 10.0, err, sizeof(err)) != 0) {
            fprintf(stderr, "modicasd: %s\n", err);
            runtime_close(&runtime);
            return 4;
        }
        eo.on_ack = comm_proc_on_ack;
        eo.on_sample = comm_proc_on_sample;
        eo.user = &comm;
        if (cfg.max_time <= 0)
            eo.max_time = 1e9; /* a host drives the run: until EXIT or a signal */
        if (cfg.clock == CLOCK_MODE_SIM && cfg.pace <= 0)
            fprintf(stderr, "modicasd: note: --clock sim without --pace: simulated time runs as "
                            "fast as the CPU, whatever a DDS host does\n");
    }
    /* systemd: the service is ready now (no-op without NOTIFY_SOCKET). */
    static svc_notify sn;
    if (svc_notify_open(&sn, getenv("NOTIFY_SOCKET"), getenv("WATCHDOG_USEC"),
                        getenv("WATCHDOG_PID"), getpid(), err, sizeof(err)) != 0)
        fprintf(stderr, "modicasd: systemd notification off: %s\n", err);
    static supervisor sup;
    sup.rt = &runtime;
    sup.comm = dds ? &comm : NULL;
    sup.sn = &sn;
    if (dds || svc_watchdog_enabled(&sn)) {
        eo.poll = supervisor_poll;
        eo.poll_user = &sup;
    }
    if (svc_notify_send(&sn, "READY=1\nSTATUS=cycle running; INITIALIZATION, brakes on") != 0)
        fprintf(stderr, "modicasd: could not send READY=1 to NOTIFY_SOCKET\n");
    static exec_stats st;
    int rc = executive_run(&runtime, &parser, &scen, &eo, &st);
    svc_notify_send(&sn, "STOPPING=1");
    svc_notify_close(&sn);
    comm_proc_stop(&comm);
    if (verbose && dds)
        fprintf(stderr,
                "modicasd: comm process: %" PRIu64 " restarts, %" PRIu64 " deaths, %" PRIu64
                " stalls, %" PRIu64 " commands relayed, %" PRIu64 " acks not delivered\n",
                comm.st.restarts, comm.st.deaths, comm.st.stalls, comm.st.relayed,
                comm.st.acks_dropped);
    if (tf)
        fclose(tf);
    if (af && af != stdout)
        fclose(af);
    if (stats)
        write_stats(stats, &st, &runtime);
    if (rc < 0)
        return 1;
    if (runtime.faults) {
        char fb[128];
        fprintf(stderr, "modicasd: ended with fault %s: %s\n",
                runtime_fault_string(runtime.faults, fb, sizeof(fb)), runtime.fault_reason);
    }
    return rc == 0 ? 0 : 1;
}
