/*
 * pa10-sim - the PA10-6C's six joint drives and its force/torque sensor as
 * virtual CANopen nodes on a CAN interface (vcan0 in the tests), with the
 * profile of proto/can_profile.h, backed by a simulated plant.
 *
 *   pa10-sim --can IFACE [--backend ideal|mujoco] [--fd [--multi-axis]] [--lockstep]
 *            [--inject 'LINE']... [--inject-file FILE] [--q0 DEG,..x6]
 *            [--sync-timeout S] [--priority N] [--ready FILE] [-v]
 *            [--control PATH] [--fts-noise SIGMA] [--seed N]
 *
 * main() reads top to bottom: usage, parse, open the plant and the nodes,
 * open the socket, loop (wait for a frame or a timer, hand frames to the
 * bus, send what the nodes answer), close. See bus_sim.h for the timing and
 * faults.h for the fault injection lines. --control PATH binds a local
 * (AF_UNIX) datagram socket: each datagram holds lines of the --inject
 * syntax without 'at', applied before the next CAN frame is handled, so a
 * peer that sends its line before the SYNC of a cycle has it applied in that
 * cycle's step, deterministically (modicas-experiments --can: the hand).
 *
 * Exit codes: 0 stopped by SIGINT/SIGTERM; 1 a system call failed; 2 usage.
 */
#include <errno.h>
#include <getopt.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include "bus_sim.h"
#include "can_io.h"
#include "can_profile.h"

static volatile sig_atomic_t running = 1;

static void on_signal(int sig)
{
    (void)sig;
    running = 0;
}

static void usage(FILE *out)
{
    fprintf(out,
            "usage: pa10-sim --can IFACE [options]\n"
            "\n"
            "Plays the PA10-6C's six CiA 402 joint drives (nodes 1..6) and its\n"
            "force/torque sensor (node 16) on IFACE, with the profile of\n"
            "docs/can-profile.md. Each SYNC steps the plant by one period (0x1006).\n"
            "\n"
            "  --can IFACE          CAN interface (vcan0, can0, ...)\n"
            "  --backend NAME       plant: ideal (integrator, default) or mujoco\n"
            "  --model FILE         MJCF model for --backend mujoco\n"
            "  --fd                 send PDOs as CAN FD frames (bit-rate switch)\n"
            "  --multi-axis         the multi-axis profile: the six drives are the axes\n"
            "                       of one CiA 402 device, node 1 (needs --fd; modicasd\n"
            "                       --can IFACE,fd,multi_axis)\n"
            "  --lockstep           drive time advances only with SYNC: no wall-clock\n"
            "                       SYNC-loss check (for modicasd --clock sim)\n"
            "  --sync-timeout S     without --lockstep: drives trip after S s without\n"
            "                       a SYNC (default 0.1; 0: never)\n"
            "  --inject 'LINE'      a fault, e.g. 'at 2.0 silent E1 0.5' (repeatable)\n"
            "  --inject-file FILE   faults, one per line (see sim_hal/pa10-sim/faults.h)\n"
            "  --q0 A,B,C,D,E,F     initial joint angles [deg] (default 0,30,90,0,60,0)\n"
            "  --seed N             plant noise seed\n"
            "  --fts-noise SIGMA    the plant's FT sensor noise, 1 sigma [N] (default 0)\n"
            "  --control PATH       a local datagram socket (AF_UNIX) at PATH: each\n"
            "                       datagram is fault lines without 'at', applied at\n"
            "                       once (e.g. 'hand 1 0 0 0 0 0', 'switch 3')\n"
            "  --priority N         SCHED_FIFO priority (default: normal scheduling)\n"
            "  --ready FILE         create FILE once the nodes are on the bus\n"
            "  -v, --verbose        one line per injected fault and drive event\n"
            "  -h, --help           this text\n"
            "\n"
            "Fault lines: silent NODE [D], heartbeat-stop NODE [D], emcy NODE CODE,\n"
            "identity NODE, drop-tpdo NODE N, drop-rpdo NODE N, delay-tpdo NODE C [D],\n"
            "bus-off D, error-passive D, hand FX FY FZ MX MY MZ | hand off, switch M;\n"
            "each may start with 'at T' (drive time [s]). NODE: S1..W3, 1..6, fts,\n"
            "dev (the multi-axis device; with --multi-axis a joint's name is its axis).\n");
}

static void log_line(void *user, const char *line)
{
    (void)user;
    fprintf(stderr, "pa10-sim: %s\n", line);
}

static uint64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

static int parse_q0(const char *s, double q0[6])
{
    char *end = NULL;
    const char *p = s;
    for (int i = 0; i < 6; i++) {
        errno = 0;
        double v = strtod(p, &end);
        if (errno || end == p)
            return -1;
        q0[i] = v * 3.14159265358979323846 / 180.0;
        if (i < 5) {
            if (*end != ',')
                return -1;
            p = end + 1;
        }
    }
    return *end == '\0' ? 0 : -1;
}

/* The --control socket: a bound AF_UNIX datagram socket, non-blocking. */
static int control_open(const char *path, char *err, size_t errlen)
{
    struct sockaddr_un a;
    memset(&a, 0, sizeof(a));
    a.sun_family = AF_UNIX;
    if (strlen(path) >= sizeof(a.sun_path)) {
        snprintf(err, errlen, "--control: path longer than %zu bytes", sizeof(a.sun_path) - 1);
        return -1;
    }
    strcpy(a.sun_path, path);
    int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        snprintf(err, errlen, "--control: socket: %s", strerror(errno));
        return -1;
    }
    unlink(path);
    if (bind(fd, (struct sockaddr *)&a, sizeof(a)) != 0) {
        snprintf(err, errlen, "--control %s: bind: %s", path, strerror(errno));
        close(fd);
        return -1;
    }
    return fd;
}

/* Applies every datagram waiting on the control socket; returns the number
 * of bad lines (each reported on stderr). */
static int control_drain(int fd, bus_sim *b, uint64_t now)
{
    char buf[4096];
    int bad = 0;
    for (;;) {
        ssize_t n = recv(fd, buf, sizeof(buf) - 1, 0);
        if (n < 0)
            break;
        buf[n] = '\0';
        char *save = NULL;
        for (char *line = strtok_r(buf, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
            char err[256];
            if (bus_sim_apply_line(b, line, now, err, sizeof(err)) != 0) {
                fprintf(stderr, "pa10-sim: --control '%s': %s\n", line, err);
                bad++;
            }
        }
    }
    return bad;
}

static bus_sim sim;
static fi_event events[FI_MAX];

int main(int argc, char **argv)
{
    static const struct option opts[] = {
        { "can", required_argument, 0, 'c' },
        { "backend", required_argument, 0, 'b' },
        { "model", required_argument, 0, 'm' },
        { "fd", no_argument, 0, 'f' },
        { "lockstep", no_argument, 0, 'l' },
        { "multi-axis", no_argument, 0, 'M' },
        { "sync-timeout", required_argument, 0, 's' },
        { "inject", required_argument, 0, 'i' },
        { "inject-file", required_argument, 0, 'I' },
        { "q0", required_argument, 0, 'q' },
        { "seed", required_argument, 0, 'S' },
        { "fts-noise", required_argument, 0, 'N' },
        { "control", required_argument, 0, 'C' },
        { "priority", required_argument, 0, 'p' },
        { "ready", required_argument, 0, 'r' },
        { "verbose", no_argument, 0, 'v' },
        { "help", no_argument, 0, 'h' },
        { 0, 0, 0, 0 },
    };
    const char *iface = NULL, *ready = NULL, *control = NULL;
    bus_sim_options o;
    memset(&o, 0, sizeof(o));
    o.backend = "ideal";
    o.sync_timeout = 0.1;
    o.seed = 1;
    const double q0_deg[6] = { 0, 30, 90, 0, 60, 0 };
    for (int i = 0; i < 6; i++)
        o.q0[i] = q0_deg[i] * 3.14159265358979323846 / 180.0;
    int nev = 0, priority = 0, verbose = 0;
    char err[300];
    int c;
    while ((c = getopt_long(argc, argv, "vh", opts, NULL)) != -1) {
        char *end = NULL;
        switch (c) {
        case 'c': iface = optarg; break;
        case 'b': o.backend = optarg; break;
        case 'm': o.model_path = optarg; break;
        case 'f': o.fd_frames = 1; break;
        case 'l': o.lockstep = 1; break;
        case 'M': o.multi_axis = 1; break;
        case 's':
            o.sync_timeout = strtod(optarg, &end);
            if (end == optarg || *end || o.sync_timeout < 0) {
                fprintf(stderr, "pa10-sim: --sync-timeout: '%s' is not a time >= 0 [s]\n", optarg);
                return 2;
            }
            break;
        case 'i': {
            int got = 0;
            if (nev >= FI_MAX) {
                fprintf(stderr, "pa10-sim: more than %d faults\n", FI_MAX);
                return 2;
            }
            if (fi_parse_line(optarg, &events[nev], &got, err, sizeof(err)) != 0) {
                fprintf(stderr, "pa10-sim: --inject '%s': %s\n", optarg, err);
                return 2;
            }
            nev += got;
            break;
        }
        case 'I':
            if (fi_parse_file(optarg, events, FI_MAX, &nev, err, sizeof(err)) != 0) {
                fprintf(stderr, "pa10-sim: %s\n", err);
                return 2;
            }
            break;
        case 'q':
            if (parse_q0(optarg, o.q0) != 0) {
                fprintf(stderr, "pa10-sim: --q0: expected six angles [deg], got '%s'\n", optarg);
                return 2;
            }
            break;
        case 'S': o.seed = strtoull(optarg, NULL, 0); break;
        case 'N':
            o.fts_noise_sigma = strtod(optarg, &end);
            if (end == optarg || *end || !(o.fts_noise_sigma >= 0)) {
                fprintf(stderr, "pa10-sim: --fts-noise: '%s' is not a sigma >= 0 [N]\n", optarg);
                return 2;
            }
            break;
        case 'C': control = optarg; break;
        case 'p': priority = atoi(optarg); break;
        case 'r': ready = optarg; break;
        case 'v': verbose = 1; break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (optind < argc || !iface) {
        fprintf(stderr, optind < argc ? "pa10-sim: unexpected argument '%s'\n"
                                      : "pa10-sim: --can IFACE is required%s\n",
                optind < argc ? argv[optind] : "");
        usage(stderr);
        return 2;
    }

    if (verbose) {
        sim.log = log_line;
        sim.log_user = NULL;
    }
    if (bus_sim_open(&sim, &o, events, nev, err, sizeof(err)) != 0) {
        fprintf(stderr, "pa10-sim: %s\n", err);
        return 1;
    }
    const can_port_filter filters[] = {
        { CANP_COB_NMT, 0x7FF }, { CANP_COB_SYNC, 0x7FF }, { CANP_COB_RPDO1, 0x780 },
        { CANP_COB_SDO_RX, 0x780 },
    };
    can_port port;
    /* CAN FD frames are received whenever the interface can carry them: the
     * master decides the frame format; --fd decides ours */
    int fd_ok = can_port_open(&port, NULL, iface, 1, filters, 4, 0, err, sizeof(err)) == 0;
    if (!fd_ok) {
        if (o.fd_frames) {
            fprintf(stderr, "pa10-sim: %s\n", err);
            bus_sim_close(&sim);
            return 1;
        }
        if (can_port_open(&port, NULL, iface, 0, filters, 4, 0, err, sizeof(err)) != 0) {
            fprintf(stderr, "pa10-sim: %s\n", err);
            bus_sim_close(&sim);
            return 1;
        }
    }
    int ctl = -1;
    if (control && (ctl = control_open(control, err, sizeof(err))) < 0) {
        fprintf(stderr, "pa10-sim: %s\n", err);
        can_port_close(&port);
        bus_sim_close(&sim);
        return 1;
    }
    if (priority > 0) {
        struct sched_param sp = { .sched_priority = priority };
        if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
            fprintf(stderr, "pa10-sim: sched_setscheduler(SCHED_FIFO, %d): %s (continuing)\n",
                    priority, strerror(errno));
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof(sa));
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    if (ready) {
        FILE *f = fopen(ready, "w");
        if (!f) {
            fprintf(stderr, "pa10-sim: %s: %s\n", ready, strerror(errno));
            can_port_close(&port);
            bus_sim_close(&sim);
            return 1;
        }
        fprintf(f, "%s\n", iface);
        fclose(f);
    }
    fprintf(stderr, "pa10-sim: on %s, backend %s, %s%s%s, %d fault(s) scheduled\n", iface,
            sim.backend->name, o.fd_frames ? "CAN FD PDOs" : "classic PDOs",
            o.multi_axis ? ", multi-axis device" : "",
            o.lockstep ? ", lockstep" : "", nev);

    int rc = 0;
    uint64_t send_errors = 0;
    while (running) {
        int w = can_port_wait(&port, bus_sim_timeout_ms(&sim, now_ns()));
        if (w < 0 && w != -EINTR) {
            fprintf(stderr, "pa10-sim: poll: %s\n", strerror(-w));
            rc = 1;
            break;
        }
        can_msg m;
        int r;
        /* due heartbeats first: after a stall (a frozen VM) they must not
         * queue behind the TPDOs that the master's lockstep wait ends on,
         * or it reads a consumer timeout that was none */
        bus_sim_tick(&sim, now_ns());
        while (bus_sim_pop(&sim, &m))
            if (can_port_send(&port, &m) != 0)
                send_errors++;
        /* control lines sent before a frame are applied before it */
        if (ctl >= 0)
            control_drain(ctl, &sim, now_ns());
        while ((r = can_port_recv(&port, &m)) > 0) {
            if (ctl >= 0 && m.id == CANP_COB_SYNC && !(m.flags & CAN_MSG_ERR))
                control_drain(ctl, &sim, now_ns());
            bus_sim_rx(&sim, &m, now_ns());
        }
        if (r < 0 && r != -EINTR) {
            fprintf(stderr, "pa10-sim: recv: %s\n", strerror(-r));
            rc = 1;
            break;
        }
        bus_sim_tick(&sim, now_ns());
        while (bus_sim_pop(&sim, &m))
            if (can_port_send(&port, &m) != 0)
                send_errors++;
    }
    const bus_sim_stats *s = &sim.stats;
    fprintf(stderr,
            "pa10-sim: %llu SYNCs, %llu set points (%llu lost), %llu TPDOs (%llu lost, %llu "
            "delayed), %llu EMCYs, %llu SDOs, %llu heartbeats, %llu error frames, %llu send "
            "errors%s\n",
            (unsigned long long)s->syncs, (unsigned long long)s->rpdos,
            (unsigned long long)s->rpdos_dropped, (unsigned long long)s->tpdos,
            (unsigned long long)s->tpdos_dropped, (unsigned long long)s->tpdos_delayed,
            (unsigned long long)s->emcys, (unsigned long long)s->sdos,
            (unsigned long long)s->heartbeats, (unsigned long long)s->error_frames,
            (unsigned long long)send_errors, s->plant_errors ? ", PLANT ERRORS" : "");
    if (ctl >= 0) {
        close(ctl);
        unlink(control);
    }
    can_port_close(&port);
    bus_sim_close(&sim);
    return rc;
}
