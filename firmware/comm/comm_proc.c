/*
 * comm_proc.c - see comm_proc.h.
 */
#include "comm/comm_proc.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "comm/cpm_wire.h"
#include "core/bell.h"

#define SLICE_S 1e-3            /* the supervisor's longest sleep (the child rings when it hands over) */
#define ACK_SLICE_S 25e-6       /* ... while an ack is due from the cycle thread */
#define CHILD_TURN_S 0.001      /* the child's longest wait on its waitset */
#define QUICK_DEATH_S 2.0       /* a child dying sooner than this after its start backs off */
#define BACKOFF_MIN_S 0.5
#define BACKOFF_MAX_S 8.0
#define STOP_WAIT_S 3.0

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void sleep_s(double s)
{
    if (s <= 0)
        return;
    struct timespec ts = { (time_t)s, (long)((s - floor(s)) * 1e9) };
    nanosleep(&ts, NULL);
}

/* ---- the child: modicasd-comm ------------------------------------------------------- */

static void child_publish_queued(comm_link *L, comm_dds *d)
{
    ack a;
    while (spsc_pop(&L->ack, &a))
        comm_dds_on_ack(d, &a);
    telemetry_sample s;
    while (spsc_pop(&L->tel, &s))
        comm_dds_on_sample(d, &s);
}

/* The child's doorbell thread: the parent rings out_bell when it queued an
 * ack or a telemetry sample; this wakes the child's waitset, so they are
 * published at once rather than at the next turn. */
typedef struct {
    comm_link *L;
    comm_dds *d;
} child_bell;

static void *child_bell_thread(void *arg)
{
    child_bell *b = arg;
    while (!atomic_load(&b->L->stop)) {
        uint32_t seen = bell_read(&b->L->out_bell);
        if (spsc_count(&b->L->ack) == 0 && spsc_count(&b->L->tel) == 0)
            bell_wait(&b->L->out_bell, seen, 0.1);
        comm_dds_wake(b->d);
        /* at most one wake per 100 us: the main loop publishes in batches */
        sleep_s(100e-6);
    }
    return NULL;
}

/* Never returns. Start-up allocates (the comm_dds state, Cyclone); the loop
 * does not, apart from what Cyclone does inside write and take. */
static void child_main(comm_proc *p, pid_t parent)
{
    comm_link *L = p->link;
    prctl(PR_SET_NAME, "modicasd-comm", 0, 0, 0);
    prctl(PR_SET_PDEATHSIG, SIGKILL, 0, 0, 0);
    if (getppid() != parent)
        _exit(0); /* the parent went before PDEATHSIG was armed */
    signal(SIGINT, SIG_IGN);  /* a Ctrl-C is the parent's to handle */
    signal(SIGTERM, SIG_DFL); /* the parent's handler would only set its own flag */
    signal(SIGPIPE, SIG_IGN);

    comm_dds *d = calloc(1, sizeof(*d));
    if (!d) {
        snprintf(L->err, sizeof(L->err), "comm process: out of memory");
        atomic_store(&L->child_state, COMM_CHILD_FAILED);
        _exit(4);
    }
    cpm parser;
    cpm_init(&parser, p->rt);
    cpm_attach(&parser, &L->snap, &L->cmd);
    char err[sizeof(L->err)];
    if (comm_dds_open(d, &p->opt, p->rt, err, sizeof(err)) != 0) {
        memcpy(L->err, err, sizeof(L->err));
        atomic_store(&L->child_state, COMM_CHILD_FAILED);
        comm_dds_close(d);
        _exit(4);
    }
    comm_dds_redirect(d, &L->snap, &L->cmd, &L->ack, &L->tel_dropped, &L->tel.dropped,
                      L->seq_base);
    comm_dds_set_bell(d, &L->cmd_bell);
    child_bell bell = { L, d };
    pthread_t bell_th;
    int have_bell = pthread_create(&bell_th, NULL, child_bell_thread, &bell) == 0;
    if (have_bell)
        comm_dds_arm_wake(d);
    atomic_store(&L->child_state, COMM_CHILD_READY);
    while (!atomic_load(&L->stop)) {
        atomic_fetch_add(&L->beat, 1);
        child_publish_queued(L, d);
        comm_dds_poll(d, &parser, CHILD_TURN_S);
    }
    if (have_bell)
        pthread_join(bell_th, NULL);
    child_publish_queued(L, d);
    comm_dds_close(d);
    /* _exit, not exit: the stdio buffers are copies of the parent's (its
     * telemetry file, its ack log) and must not be flushed twice. */
    _exit(0);
}

/* ---- the parent: the supervisor ------------------------------------------------------ */

static void link_reset(comm_link *L)
{
    spsc_init(&L->cmd, L->cmd_store, sizeof(L->cmd_store[0]), COMM_LINK_CMDS);
    spsc_init(&L->ack, L->ack_store, sizeof(L->ack_store[0]), COMM_LINK_ACKS);
    spsc_init(&L->tel, L->tel_store, sizeof(L->tel_store[0]), COMM_LINK_TELS);
    atomic_store(&L->beat, 0);
    atomic_store(&L->child_state, COMM_CHILD_STARTING);
    atomic_store(&L->stop, 0);
    L->err[0] = '\0';
}

static void copy_snapshot(comm_proc *p)
{
    runtime_snapshot s;
    runtime_snapshot_read(p->rt, &s);
    snapshot_lock_write(&p->link->snap, &s);
    atomic_store_explicit(&p->link->tel_dropped,
                          atomic_load_explicit(&p->rt->tel_q.dropped, memory_order_relaxed),
                          memory_order_relaxed);
}

static int spawn(comm_proc *p)
{
    comm_link *L = p->link;
    link_reset(L);
    /* 2^24 network sequence numbers per generation, 128 generations */
    L->seq_base = PROTO_SEQ_NET_BASE + ((p->generation & 0x7fu) << 24);
    copy_snapshot(p);
    p->have_pending = 0;
    pid_t parent = getpid();
    pid_t pid = fork();
    if (pid < 0)
        return -1;
    if (pid == 0)
        child_main(p, parent);
    p->pid = pid;
    p->generation++;
    p->started_t = now_s();
    p->last_beat = 0;
    p->last_beat_t = p->started_t;
    p->seen_ready = 0;
    return 0;
}

/* Waits up to wait_s for the child to end by itself, then kills it; reaps
 * it either way. Returns its waitpid status. */
static int end_child(pid_t pid, double wait_s)
{
    int status = 0;
    pid_t r = 0;
    double t_end = now_s() + wait_s;
    while ((r = waitpid(pid, &status, WNOHANG)) == 0 && now_s() < t_end)
        sleep_s(0.005);
    if (r != pid) {
        kill(pid, SIGKILL); /* also ends a stopped process */
        while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
        }
    }
    return status;
}

static void describe_status(int status, char *buf, size_t len)
{
    if (WIFSIGNALED(status))
        snprintf(buf, len, "killed by signal %d (%s)", WTERMSIG(status), strsignal(WTERMSIG(status)));
    else if (WIFEXITED(status))
        snprintf(buf, len, "exited with code %d", WEXITSTATUS(status));
    else
        snprintf(buf, len, "ended (status 0x%x)", status);
}

/* The current child is gone (reaped). A child that had been serving hosts
 * is a loss the cycle must know about. */
static void child_gone(comm_proc *p, int status, const char *how)
{
    comm_link *L = p->link;
    int was_ready = atomic_load(&L->child_state) == COMM_CHILD_READY;
    double now = now_s();
    char st[96];
    describe_status(status, st, sizeof(st));
    p->st.last_status = status;
    if (was_ready)
        p->lost_due = 1;
    if (now - p->started_t < QUICK_DEATH_S) {
        p->backoff_s = p->backoff_s > 0 ? fmin(2 * p->backoff_s, BACKOFF_MAX_S) : BACKOFF_MIN_S;
        p->next_start_t = now + p->backoff_s;
    } else {
        p->backoff_s = 0;
        p->next_start_t = now;
    }
    fprintf(stderr, "modicasd: comm process %d %s (%s); %s\n", (int)p->pid, how, st,
            p->backoff_s > 0 ? "restarting after a back-off" : "restarting");
    if (L->err[0])
        fprintf(stderr, "modicasd: comm process said: %s\n", L->err);
    p->pid = -1;
}

static void kill_child(comm_proc *p, const char *how)
{
    child_gone(p, end_child(p->pid, 0.0), how);
}

static void supervise(comm_proc *p)
{
    comm_link *L = p->link;
    double now = now_s();
    if (p->pid > 0) {
        int status = 0;
        pid_t r = waitpid(p->pid, &status, WNOHANG);
        uint32_t cs = atomic_load(&L->child_state);
        if (r == p->pid) {
            p->st.deaths++;
            child_gone(p, status, "died");
        } else if (cs == COMM_CHILD_READY) {
            uint64_t b = atomic_load(&L->beat);
            if (!p->seen_ready) { /* the lease counts from here, not from the fork */
                p->seen_ready = 1;
                p->last_beat = b;
                p->last_beat_t = now;
            } else if (b != p->last_beat) {
                p->last_beat = b;
                p->last_beat_t = now;
            } else if (now - p->last_beat_t > p->stall_s) {
                p->st.stalls++;
                kill_child(p, "stalled (no beat within the host lease), killed");
            }
        } else if (cs == COMM_CHILD_STARTING && now - p->started_t > p->ready_timeout_s) {
            p->st.stalls++;
            kill_child(p, "did not open DDS in time, killed");
        }
    }
    if (p->lost_due) {
        command c;
        memset(&c, 0, sizeof(c));
        c.kind = CMD_INTERNAL_COMM_LOST;
        if (runtime_submit(p->rt, &c))
            p->lost_due = 0; /* else: the queue is full, again at the next poll */
    }
    if (p->pid < 0 && now >= p->next_start_t) {
        if (spawn(p) == 0)
            p->st.restarts++;
        else
            p->next_start_t = now + BACKOFF_MIN_S;
    }
}

/* Commands the child's CPM accepted, into the runtime's queue (whose only
 * producer is this thread). A dead child's leftovers are dropped. */
static void relay(comm_proc *p)
{
    if (p->pid <= 0)
        return;
    for (;;) {
        if (!p->have_pending) {
            if (!spsc_pop(&p->link->cmd, &p->pending))
                return;
            p->have_pending = 1;
        }
        if (!runtime_submit(p->rt, &p->pending))
            return; /* full: the cycle takes 4 per period; next slice */
        p->have_pending = 0;
        p->st.relayed++;
    }
}

int comm_proc_start(comm_proc *p, const comm_dds_options *o, modicas_runtime *rt,
                    double ready_wait_s, char *err, size_t errlen)
{
    memset(p, 0, sizeof(*p));
    p->pid = -1;
    p->opt = *o;
    p->rt = rt;
    p->stall_s = o->host_lease;
    p->ready_timeout_s = 10.0;
    void *m = mmap(NULL, sizeof(comm_link), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS,
                   -1, 0);
    if (m == MAP_FAILED) {
        snprintf(err, errlen, "comm process: shared memory: %s", strerror(errno));
        return -1;
    }
    p->link = m;
    if (spawn(p) != 0) {
        snprintf(err, errlen, "comm process: fork: %s", strerror(errno));
        munmap(p->link, sizeof(comm_link));
        p->link = NULL;
        return -1;
    }
    double t_end = now_s() + ready_wait_s;
    for (;;) {
        uint32_t cs = atomic_load(&p->link->child_state);
        if (cs == COMM_CHILD_READY)
            return 0;
        int status = 0;
        pid_t r = waitpid(p->pid, &status, WNOHANG);
        if (cs == COMM_CHILD_FAILED || r == p->pid || now_s() > t_end) {
            if (p->link->err[0])
                snprintf(err, errlen, "%s", p->link->err);
            else if (r == p->pid)
                snprintf(err, errlen, "comm process ended before it was ready");
            else
                snprintf(err, errlen, "comm process: DDS not open within %.0f s", ready_wait_s);
            if (r != p->pid)
                end_child(p->pid, 0.0);
            p->pid = -1;
            munmap(p->link, sizeof(comm_link));
            p->link = NULL;
            return -1;
        }
        sleep_s(0.002);
    }
}

void comm_proc_poll(void *user, cpm *parser, double timeout)
{
    (void)parser; /* the network's parser lives in the child */
    comm_proc *p = user;
    if (!p || !p->link)
        return;
    supervise(p);
    copy_snapshot(p);
    double t_end = now_s() + (timeout > 0 ? timeout : 0.0);
    for (;;) {
        uint32_t bell = bell_read(&p->link->cmd_bell);
        uint64_t before = p->st.relayed;
        relay(p);
        if (p->st.relayed != before)
            p->awaiting_ack = 1;
        /* --clock realtime: the cycle thread takes a relayed command within
         * one period; return as soon as its acknowledgement is queued, so
         * that the executive's drain hands it on without waiting out the
         * rest of the timeout (in sim no cycle runs meanwhile). */
        if (p->awaiting_ack && spsc_count(&p->rt->ack_q) > 0) {
            p->awaiting_ack = 0;
            return;
        }
        double left = t_end - now_s();
        if (left <= 0)
            return;
        double slice = p->awaiting_ack ? ACK_SLICE_S : SLICE_S;
        /* until the child rings (a command for the cycle) or the time is up */
        bell_wait(&p->link->cmd_bell, bell, left < slice ? left : slice);
    }
}

void comm_proc_on_ack(void *user, const ack *a)
{
    comm_proc *p = user;
    if (!p || !p->link)
        return;
    if (p->pid <= 0 || !spsc_push(&p->link->ack, a))
        p->st.acks_dropped++; /* the target's own ack log still has it */
    else
        bell_ring(&p->link->out_bell);
}

void comm_proc_on_sample(void *user, const telemetry_sample *s)
{
    comm_proc *p = user;
    if (!p || !p->link)
        return;
    /* Only to a child that serves hosts: one still opening DDS would
     * publish a burst of stale samples when it gets there. */
    if (p->pid > 0 && atomic_load(&p->link->child_state) == COMM_CHILD_READY) {
        spsc_push_overwrite(&p->link->tel, s);
        bell_ring(&p->link->out_bell);
    }
}

void comm_proc_stop(comm_proc *p)
{
    if (!p->link)
        return;
    if (p->pid > 0) {
        atomic_store(&p->link->stop, 1);
        end_child(p->pid, STOP_WAIT_S);
        p->pid = -1;
    }
    munmap(p->link, sizeof(comm_link));
    p->link = NULL;
}

pid_t comm_proc_child(const comm_proc *p)
{
    return p->pid;
}
