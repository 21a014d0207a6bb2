/*
 * ndi-sim - a simulated NDI Polaris Vega on TCP (127.0.0.1): the Combined
 * API subset of docs/ndi.md, for the `ndi` HAL instance's tests.
 *
 *   ndi-sim --port P --tools robot,patient,pointer [--backend scripted|mujoco]
 *           [--rate 60] [--noise-mm 0.25] [--latency-ms L] [--seed N]
 *           [--truth-udp 127.0.0.1:PORT] [--missing NAME]... [--out-of-volume NAME]...
 *           [--bad-crc-every N] [--drop-after N] [--bx-error-every N] [--fail CMD]
 *           [--ready FILE] [--json] [-v]
 *
 * main() reads top to bottom: usage, parse, listen, loop (poll the listener,
 * the client and the truth socket; hand each command line to the session,
 * ndi_sim_core.h, and send its reply), report. One client at a time: a new
 * connection replaces the old one and starts a new session.
 *
 * Exit codes: 0 stopped by SIGINT/SIGTERM; 1 a system call failed; 2 usage.
 */
#include <arpa/inet.h>
#include <errno.h>
#include <getopt.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "ndi_sim_core.h"

static volatile sig_atomic_t running = 1;

static void on_signal(int sig)
{
    (void)sig;
    running = 0;
}

static void usage(FILE *out)
{
    fprintf(out,
            "usage: ndi-sim --port P --tools robot,patient,pointer [options]\n"
            "A simulated NDI Polaris Vega: the Combined API subset of docs/ndi.md over TCP\n"
            "on 127.0.0.1 (INIT PHSR PHF PHRQ PVWR PINIT PENA TSTART TSTOP BX).\n"
            "  --port P              TCP port (0: any free one; see --ready)\n"
            "  --tools LIST          names for the handles in load order (robot, patient, pointer)\n"
            "  --backend B           scripted (default: the motion of docs/ndi.md) or mujoco\n"
            "                        (poses from the plant's ground-truth datagrams, --truth-udp)\n"
            "  --rate HZ             camera frame rate (default 60)\n"
            "  --noise-mm S          3D RMS position noise (default 0.25)\n"
            "  --latency-ms L        a frame is reported L ms after its capture (default 0)\n"
            "  --seed N              noise seed (default 1)\n"
            "  --truth-udp H:P       where the plant's datagrams come in (mujoco backend)\n"
            "  --missing NAME        that tool is never seen (BX status missing)\n"
            "  --out-of-volume NAME  that tool is out of the volume (missing, port bit 6)\n"
            "  --bad-crc-every N     every N-th BX reply has a wrong body CRC\n"
            "  --drop-after N        close the first connection after its N-th BX reply\n"
            "  --bx-error-every N    every N-th BX is answered ERROR0C\n"
            "  --fail CMD            that command always answers its ERROR (e.g. TSTART: ERROR12)\n"
            "  --ready FILE          write the port there once listening\n"
            "  --json                at exit, the counters as one JSON object on stdout\n"
            "  -v                    log every command on stderr\n"
            "Exit codes: 0 stopped by SIGINT/SIGTERM, 1 a system call failed, 2 usage.\n");
}

static uint64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static int parse_hostport(const char *s, struct sockaddr_in *a)
{
    const char *c = strrchr(s, ':');
    if (!c)
        return -1;
    char host[64];
    size_t hl = (size_t)(c - s);
    if (hl == 0 || hl >= sizeof(host))
        return -1;
    memcpy(host, s, hl);
    host[hl] = '\0';
    memset(a, 0, sizeof(*a));
    a->sin_family = AF_INET;
    a->sin_port = htons((uint16_t)atoi(c + 1));
    return inet_pton(AF_INET, host, &a->sin_addr) == 1 ? 0 : -1;
}

static int set_tool_flag(int *flags, const char *name)
{
    int b = ndi_sim_tool_index(name);
    if (b < 0) {
        fprintf(stderr, "ndi-sim: unknown tool '%s' (robot, patient, pointer)\n", name);
        return -1;
    }
    flags[b] = 1;
    return 0;
}

static int send_all(int fd, const uint8_t *p, size_t n)
{
    while (n > 0) {
        ssize_t w = send(fd, p, n, MSG_NOSIGNAL);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return -1;
        p += w;
        n -= (size_t)w;
    }
    return 0;
}

int main(int argc, char **argv)
{
    ndi_sim_config cfg;
    memset(&cfg, 0, sizeof(cfg));
    cfg.rate = 60.0;
    cfg.noise_mm = 0.25;
    cfg.seed = 1;
    int port = -1, drop_after = 0, verbose = 0, json = 0;
    const char *tools = NULL, *ready = NULL, *truth = NULL;
    enum { O_TOOLS = 256, O_BACKEND, O_RATE, O_NOISE, O_LAT, O_SEED, O_TRUTH, O_MISSING, O_OOV,
           O_BADCRC, O_DROP, O_BXERR, O_FAIL, O_READY, O_JSON };
    static const struct option opts[] = {
        { "port", required_argument, 0, 'p' },     { "tools", required_argument, 0, O_TOOLS },
        { "backend", required_argument, 0, O_BACKEND }, { "rate", required_argument, 0, O_RATE },
        { "noise-mm", required_argument, 0, O_NOISE }, { "latency-ms", required_argument, 0, O_LAT },
        { "seed", required_argument, 0, O_SEED },  { "truth-udp", required_argument, 0, O_TRUTH },
        { "missing", required_argument, 0, O_MISSING },
        { "out-of-volume", required_argument, 0, O_OOV },
        { "bad-crc-every", required_argument, 0, O_BADCRC },
        { "drop-after", required_argument, 0, O_DROP },
        { "bx-error-every", required_argument, 0, O_BXERR },
        { "fail", required_argument, 0, O_FAIL },  { "ready", required_argument, 0, O_READY },
        { "json", no_argument, 0, O_JSON },        { "help", no_argument, 0, 'h' },
        { 0, 0, 0, 0 }
    };
    int c;
    while ((c = getopt_long(argc, argv, "p:vh", opts, NULL)) != -1) {
        switch (c) {
        case 'p': port = atoi(optarg); break;
        case O_TOOLS: tools = optarg; break;
        case O_BACKEND:
            if (strcmp(optarg, "mujoco") == 0)
                cfg.backend_mujoco = 1;
            else if (strcmp(optarg, "scripted") != 0) {
                fprintf(stderr, "ndi-sim: --backend scripted|mujoco\n");
                return 2;
            }
            break;
        case O_RATE: cfg.rate = atof(optarg); break;
        case O_NOISE: cfg.noise_mm = atof(optarg); break;
        case O_LAT: cfg.latency = atof(optarg) * 1e-3; break;
        case O_SEED: cfg.seed = strtoull(optarg, NULL, 0); break;
        case O_TRUTH: truth = optarg; break;
        case O_MISSING:
            if (set_tool_flag(cfg.missing, optarg))
                return 2;
            break;
        case O_OOV:
            if (set_tool_flag(cfg.out_of_volume, optarg))
                return 2;
            break;
        case O_BADCRC: cfg.bad_crc_every = atoi(optarg); break;
        case O_DROP: drop_after = atoi(optarg); break;
        case O_BXERR: cfg.bx_error_every = atoi(optarg); break;
        case O_FAIL: snprintf(cfg.fail_cmd, sizeof(cfg.fail_cmd), "%s", optarg); break;
        case O_READY: ready = optarg; break;
        case O_JSON: json = 1; break;
        case 'v': verbose = 1; break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (optind < argc || port < 0 || port > 65535 || !tools || !(cfg.rate > 0 && cfg.rate <= 1000) ||
        !(cfg.noise_mm >= 0) || !(cfg.latency >= 0) || cfg.bad_crc_every < 0 || drop_after < 0 ||
        cfg.bx_error_every < 0 || (cfg.backend_mujoco && !truth)) {
        usage(stderr);
        return 2;
    }
    char list[256];
    snprintf(list, sizeof(list), "%s", tools);
    for (char *save = NULL, *t = strtok_r(list, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
        int b = ndi_sim_tool_index(t);
        if (b < 0 || cfg.n_tools >= NDI_SIM_MAX_TOOLS) {
            fprintf(stderr, "ndi-sim: --tools: unknown or too many ('%s')\n", t);
            return 2;
        }
        cfg.tool_index[cfg.n_tools++] = b;
    }

    static ndi_sim sim;
    ndi_sim_init(&sim, &cfg);
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGPIPE, SIG_IGN);

    int lfd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    int one = 1;
    setsockopt(lfd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
    struct sockaddr_in a;
    memset(&a, 0, sizeof(a));
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t al = sizeof(a);
    if (lfd < 0 || bind(lfd, (struct sockaddr *)&a, sizeof(a)) != 0 || listen(lfd, 4) != 0 ||
        getsockname(lfd, (struct sockaddr *)&a, &al) != 0) {
        fprintf(stderr, "ndi-sim: listen on 127.0.0.1:%d: %s\n", port, strerror(errno));
        return 1;
    }
    int ufd = -1;
    if (truth) {
        struct sockaddr_in u;
        if (parse_hostport(truth, &u) != 0) {
            fprintf(stderr, "ndi-sim: --truth-udp HOST:PORT (IPv4)\n");
            return 2;
        }
        ufd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
        if (ufd < 0 || bind(ufd, (struct sockaddr *)&u, sizeof(u)) != 0) {
            fprintf(stderr, "ndi-sim: --truth-udp %s: %s\n", truth, strerror(errno));
            return 1;
        }
    }
    if (ready) {
        FILE *f = fopen(ready, "w");
        if (!f) {
            fprintf(stderr, "ndi-sim: --ready %s: %s\n", ready, strerror(errno));
            return 1;
        }
        fprintf(f, "%d\n", ntohs(a.sin_port));
        fclose(f);
    }
    if (verbose)
        fprintf(stderr, "ndi-sim: listening on 127.0.0.1:%d\n", ntohs(a.sin_port));

    uint64_t t0 = mono_ns();
    int cfd = -1, dropped = 0;
    uint64_t sessions = 0, truth_bad = 0;
    char line[NDI_LINE_MAX + 1];
    size_t llen = 0;
    uint8_t out[NDI_BX_MAX_BYTES + NDI_LINE_MAX];
    while (running) {
        struct pollfd p[3] = { { lfd, POLLIN, 0 }, { cfd, POLLIN, 0 }, { ufd, POLLIN, 0 } };
        int pr = poll(p, 3, 100);
        if (pr < 0) {
            if (errno == EINTR)
                continue;
            fprintf(stderr, "ndi-sim: poll: %s\n", strerror(errno));
            return 1;
        }
        uint64_t now = mono_ns() - t0;
        if (ufd >= 0 && (p[2].revents & POLLIN)) {
            uint8_t dg[2048];
            ssize_t n = recv(ufd, dg, sizeof(dg), 0);
            if (n > 0 && ndi_sim_truth_datagram(&sim, dg, (size_t)n, now) != 0)
                truth_bad++;
        }
        if (p[0].revents & POLLIN) {
            int nfd = accept4(lfd, NULL, NULL, SOCK_CLOEXEC);
            if (nfd >= 0) {
                if (cfd >= 0)
                    close(cfd);
                cfd = nfd;
                setsockopt(cfd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
                llen = 0;
                ndi_sim_reset_session(&sim);
                sessions++;
                if (verbose)
                    fprintf(stderr, "ndi-sim: connection %llu\n", (unsigned long long)sessions);
                continue;
            }
        }
        if (cfd >= 0 && (p[1].revents & (POLLIN | POLLHUP | POLLERR))) {
            ssize_t n = recv(cfd, line + llen, sizeof(line) - 1 - llen, 0);
            if (n <= 0) {
                close(cfd);
                cfd = -1;
                continue;
            }
            llen += (size_t)n;
            for (;;) {
                char *cr = memchr(line, '\r', llen);
                if (!cr) {
                    if (llen >= sizeof(line) - 1) { /* a line longer than any command */
                        size_t k = ndi_reply_format((char *)out, sizeof(out), "ERROR02");
                        (void)send_all(cfd, out, k);
                        llen = 0;
                    }
                    break;
                }
                *cr = '\0';
                size_t used = (size_t)(cr - line) + 1;
                if (verbose)
                    fprintf(stderr, "ndi-sim: > %s\n", line);
                size_t k = ndi_sim_handle(&sim, line, now, out, sizeof(out));
                memmove(line, line + used, llen - used);
                llen -= used;
                if (k > 0 && send_all(cfd, out, k) != 0) {
                    close(cfd);
                    cfd = -1;
                    break;
                }
                if (drop_after > 0 && !dropped && sim.bx_count >= (uint64_t)drop_after) {
                    dropped = 1;
                    if (verbose)
                        fprintf(stderr, "ndi-sim: dropping the connection (--drop-after)\n");
                    close(cfd);
                    cfd = -1;
                    break;
                }
            }
        }
    }
    if (cfd >= 0)
        close(cfd);
    close(lfd);
    if (ufd >= 0)
        close(ufd);
    if (json)
        printf("{\"sessions\": %llu, \"commands\": %llu, \"errors\": %llu, \"bx\": %llu, "
               "\"bad_crc_sent\": %llu, \"truth_datagrams\": %llu, \"truth_rejected\": %llu}\n",
               (unsigned long long)sessions, (unsigned long long)sim.commands,
               (unsigned long long)sim.errors, (unsigned long long)sim.bx_total,
               (unsigned long long)sim.bad_crc_sent, (unsigned long long)sim.truth_count,
               (unsigned long long)truth_bad);
    return 0;
}
