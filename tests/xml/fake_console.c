/*
 * fake_console.c - a stand-in for modicas-console's event consumer
 * (host_tools/console/console_event.h), to test the external producer
 * (ext_producer.h) over real sockets without a target.
 *
 * It implements cev_submit / cev_external_granted as the contract says
 * (a bounded queue, its own thread, replies through the callback) and
 * answers like a small target:
 *   - each line is parsed with proto_text_command (the scenario syntax's one
 *     parser); a parse error -> CEV_ERROR with its message;
 *   - PTP: a joint beyond +-175 deg -> CEV_FAILED JOINT_LIMIT (3); else the
 *     joints become the target (what GET joints then returns);
 *   - LIN: a point farther than 1.2 m from the base -> CEV_FAILED
 *     UNREACHABLE (7);
 *   - PTP/LIN/GVF with wait: CEV_ACCEPTED, then CEV_DONE after --task-ms;
 *     without: CEV_DONE;
 *   - GET joints: the joints [deg]; GET tcp: "620 0 330 180 0 -90";
 *     GET state: "RUNNING"; STOP: CEV_DONE; any other command:
 *     CEV_FAILED NOT_AVAILABLE (9).
 * Every request is logged as one line "REQ src=S client=C id=N wait=W line"
 * (--log FILE) so that a test sees exactly what the producer handed over.
 * SIGUSR1 grants external control, SIGUSR2 withdraws it; SIGTERM/SIGINT end
 * it (exit 0; the producer's counters on stderr).
 *
 *   fake_console [--xml ADDR:PORT] [--allow-external] [--log FILE]
 *                [--ready FILE] [--task-ms N] [--queue N] [--line-max N]
 */
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "console_event.h"
#include "ext_producer.h"
#include "proto_text.h"

#define QMAX 64

typedef struct {
    cev_request rq;
    cev_reply_fn fn;
    void *ctx;
} job;

struct console {
    pthread_mutex_t mu;
    pthread_cond_t cv;
    job q[QMAX];
    int head, count, qmax;
    int stop;
    atomic_int granted;
    FILE *log;
    int task_ms;
    double joints_deg[6];
};

static volatile sig_atomic_t g_sig_stop;
static volatile sig_atomic_t g_sig_grant = -1;

static void on_sig(int s)
{
    if (s == SIGUSR1) g_sig_grant = 1;
    else if (s == SIGUSR2) g_sig_grant = 0;
    else g_sig_stop = 1;
}

int cev_submit(struct console *c, const cev_request *rq, cev_reply_fn fn, void *ctx)
{
    pthread_mutex_lock(&c->mu);
    if (c->count >= c->qmax || c->stop) {
        pthread_mutex_unlock(&c->mu);
        return -1;
    }
    job *j = &c->q[(c->head + c->count) % QMAX];
    j->rq = *rq;
    j->fn = fn;
    j->ctx = ctx;
    c->count++;
    pthread_cond_signal(&c->cv);
    pthread_mutex_unlock(&c->mu);
    return 0;
}

int cev_external_granted(const struct console *c) { return atomic_load(&c->granted); }

static void reply(job *j, cev_status st, int code, const char *reason, const char *data)
{
    cev_reply r;
    memset(&r, 0, sizeof r);
    r.id = j->rq.id;
    r.status = st;
    r.code = code;
    snprintf(r.reason, sizeof r.reason, "%s", reason ? reason : "");
    snprintf(r.data, sizeof r.data, "%s", data ? data : "");
    j->fn(j->ctx, &r);
}

static void sleep_ms(int ms)
{
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
    }
}

static void serve(struct console *c, job *j)
{
    if (c->log) {
        fprintf(c->log, "REQ src=%d client=%u id=%llu wait=%u %s\n", (int)j->rq.source, j->rq.client,
                (unsigned long long)j->rq.id, (unsigned)j->rq.wait, j->rq.line);
        fflush(c->log);
    }
    proto_command cmd;
    char err[256];
    if (proto_text_command(j->rq.line, &cmd, err, sizeof err) != 0) {
        reply(j, CEV_ERROR, 0, err, NULL);
        return;
    }
    const double deg = 180.0 / M_PI;
    char data[CEV_DATA_MAX];
    switch (cmd.kind) {
    case PROTO_CMD_PTP:
        for (int i = 0; i < 6; i++)
            if (!(fabs(cmd.u.ptp.q[i] * deg) <= 175.0)) {
                snprintf(err, sizeof err, "J%d: %g deg is outside -175..175", i + 1, cmd.u.ptp.q[i] * deg);
                reply(j, CEV_FAILED, 3, err, NULL);
                return;
            }
        break;
    case PROTO_CMD_LIN: {
        const double *p = cmd.u.lin.p;
        if (!(sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) <= 1.2)) {
            reply(j, CEV_FAILED, 7, "the pose is out of reach", NULL);
            return;
        }
        break;
    }
    case PROTO_CMD_GVF:
    case PROTO_CMD_STOP:
        break;
    case PROTO_CMD_GET:
        if (cmd.u.get.var == PROTO_VAR_JOINTS) {
            int n = 0;
            for (int i = 0; i < 6; i++)
                n += snprintf(data + n, sizeof data - (size_t)n, "%s%.17g", i ? " " : "", c->joints_deg[i]);
            reply(j, CEV_DONE, 0, NULL, data);
        } else if (cmd.u.get.var == PROTO_VAR_TCP) {
            reply(j, CEV_DONE, 0, NULL, "620 0 330 180 0 -90");
        } else if (cmd.u.get.var == PROTO_VAR_STATE) {
            reply(j, CEV_DONE, 0, NULL, "RUNNING");
        } else {
            reply(j, CEV_FAILED, 9, "not in this fake", NULL);
        }
        return;
    default:
        reply(j, CEV_FAILED, 9, "not in this fake", NULL);
        return;
    }
    if (j->rq.wait) {
        reply(j, CEV_ACCEPTED, 0, NULL, NULL);
        sleep_ms(c->task_ms);
    }
    if (cmd.kind == PROTO_CMD_PTP)
        for (int i = 0; i < 6; i++) c->joints_deg[i] = cmd.u.ptp.q[i] * deg;
    reply(j, CEV_DONE, 0, NULL, NULL);
}

static void *worker(void *arg)
{
    struct console *c = arg;
    pthread_mutex_lock(&c->mu);
    for (;;) {
        while (!c->stop && c->count == 0) pthread_cond_wait(&c->cv, &c->mu);
        if (c->stop && c->count == 0) break;
        job j = c->q[c->head];
        c->head = (c->head + 1) % QMAX;
        c->count--;
        pthread_mutex_unlock(&c->mu);
        serve(c, &j);
        pthread_mutex_lock(&c->mu);
    }
    pthread_mutex_unlock(&c->mu);
    return NULL;
}

static void usage(FILE *f)
{
    fputs("usage: fake_console [--xml ADDR:PORT] [--allow-external] [--log FILE] [--ready FILE]\n"
          "                    [--task-ms N] [--queue N] [--line-max N]\n"
          "A fake event consumer behind the real external producer (tests/xml/).\n"
          "SIGUSR1 grants external control, SIGUSR2 withdraws it, SIGTERM ends it.\n"
          "Exit: 0 ended by a signal, 2 usage, 1 the producer did not start.\n",
          f);
}

int main(int argc, char **argv)
{
    static struct console c;
    const char *listen = "127.0.0.1:0", *log = NULL, *ready = NULL;
    size_t line_max = 0;
    c.task_ms = 50;
    c.qmax = QMAX;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(a, "--allow-external")) {
            atomic_store(&c.granted, 1);
        } else if (v && !strcmp(a, "--xml")) {
            listen = v, i++;
        } else if (v && !strcmp(a, "--log")) {
            log = v, i++;
        } else if (v && !strcmp(a, "--ready")) {
            ready = v, i++;
        } else if (v && !strcmp(a, "--task-ms")) {
            c.task_ms = atoi(v), i++;
        } else if (v && !strcmp(a, "--queue")) {
            c.qmax = atoi(v), i++;
            if (c.qmax < 1 || c.qmax > QMAX) c.qmax = QMAX;
        } else if (v && !strcmp(a, "--line-max")) {
            line_max = (size_t)atol(v), i++;
        } else {
            usage(stderr);
            return 2;
        }
    }
    pthread_mutex_init(&c.mu, NULL);
    pthread_cond_init(&c.cv, NULL);
    if (log && !(c.log = fopen(log, "w"))) {
        perror(log);
        return 2;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_sig;
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGUSR1, &sa, NULL);
    sigaction(SIGUSR2, &sa, NULL);

    pthread_t th;
    pthread_create(&th, NULL, worker, &c);
    ext_options o = {.listen = listen, .line_max = line_max, .log = stderr};
    ext_producer *p = NULL;
    char err[256];
    if (ext_producer_start(&c, &o, &p, err, sizeof err) != 0) {
        fprintf(stderr, "fake_console: %s\n", err);
        return 1;
    }
    if (ready) {
        FILE *f = fopen(ready, "w");
        if (f) {
            fprintf(f, "%u\n", (unsigned)ext_producer_port(p));
            fclose(f);
        }
    }
    while (!g_sig_stop) {
        if (g_sig_grant >= 0) {
            atomic_store(&c.granted, (int)g_sig_grant);
            g_sig_grant = -1;
        }
        sleep_ms(10);
    }
    ext_producer_stop(p);
    pthread_mutex_lock(&c.mu);
    c.stop = 1;
    pthread_cond_signal(&c.cv);
    pthread_mutex_unlock(&c.mu);
    pthread_join(th, NULL);
    ext_stats st;
    ext_producer_stats(p, &st);
    fprintf(stderr, "fake_console: connections %llu requests %llu submitted %llu refused %llu replies %llu\n",
            (unsigned long long)st.connections, (unsigned long long)st.requests,
            (unsigned long long)st.submitted, (unsigned long long)st.refused, (unsigned long long)st.replies);
    ext_producer_free(p);
    if (c.log) fclose(c.log);
    return 0;
}
