/*
 * comm_dds.c - see comm_dds.h. QoS choices are explained in
 * docs/protocol.md ("Transport"); the numbers live here.
 */
#include "comm/comm_dds.h"

#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <dds/dds.h>

#include "comm/cpm_packet.h"
#include "core/bell.h"
#include "dds_security.h"
#include "comm/cpm_wire.h"
#include "modicas_dds.h"

#define ACK_DEPTH 256          /* transient-local history: a host matched late still gets its ack */
#define TEL_DEPTH 1000         /* per loop: 1 s at 1 kHz for a reliable recorder to catch up */
#define SLICE_S 25e-6          /* realtime: wait slice while an ack is due */

void comm_dds_options_default(comm_dds_options *o)
{
    memset(o, 0, sizeof(*o));
    o->domain = 0;
    snprintf(o->partition, sizeof(o->partition), "modicas");
    o->host_lease = 0.5;
    o->verbose = 0;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static dds_duration_t dur(double s)
{
    return (dds_duration_t)llround(s * 1e9);
}

/* ---- the liveliness listener (Cyclone's thread) ------------------------------------- */

static void on_liveliness(dds_entity_t reader, const dds_liveliness_changed_status_t st, void *arg)
{
    (void)reader;
    comm_dds *d = arg;
    /* A writer that stops asserting liveliness counts as not alive; one that
     * says goodbye (a host process that exits normally) only leaves. Only
     * the first is a lost host. */
    if (st.not_alive_count_change <= 0)
        return;
    pthread_mutex_lock(&d->lost_lock);
    if (d->nlost < COMM_LOST_MAX)
        d->lost[d->nlost++] = st.last_publication_handle;
    pthread_mutex_unlock(&d->lost_lock);
    dds_set_guardcondition(d->gc, true);
}

/* ---- open / close ------------------------------------------------------------------------- */

static int fail(char *err, size_t errlen, const char *what, dds_return_t rc)
{
    snprintf(err, errlen, "dds: %s: %s", what, dds_strretcode(rc));
    return -1;
}

static int publish_mdl(comm_dds *d)
{
    int n = proto_entry_count();
    modicas_dds_MdlEntry *e = calloc((size_t)n, sizeof(*e));
    char *text = calloc((size_t)n, PROTO_TYPEDEF_MAX);
    if (!e || !text) {
        free(e);
        free(text);
        return DDS_RETCODE_OUT_OF_RESOURCES;
    }
    for (int i = 0; i < n; i++) {
        const proto_entry *pe = proto_entry_at(i);
        e[i].id = pe->id;
        e[i].cls = pe->cls;
        snprintf(e[i].tag, sizeof(e[i].tag), "%s", pe->tag);
        proto_typedef_string(pe, text + (size_t)i * PROTO_TYPEDEF_MAX, PROTO_TYPEDEF_MAX);
        e[i].typedef_text = text + (size_t)i * PROTO_TYPEDEF_MAX;
        e[i].reply = (char *)pe->reply;
    }
    char target[160];
    snprintf(target, sizeof(target), "modicasd (hal %s, clock %s, %.0f Hz)", d->rt->cfg.hal,
             d->rt->cfg.clock == CLOCK_MODE_REALTIME ? "realtime" : "sim", d->rt->cfg.rate_hz);
    modicas_dds_Mdl m;
    memset(&m, 0, sizeof(m));
    m.version = PROTO_VERSION;
    m.target = target;
    m.period_s = d->rt->dt;
    m.host_lease_s = d->opt.host_lease;
    m.entries._length = m.entries._maximum = (uint32_t)n;
    m.entries._buffer = e;
    m.entries._release = false;
    dds_return_t rc = dds_write(d->w_mdl, &m);
    free(e);
    free(text);
    return rc;
}

int comm_dds_open(comm_dds *d, const comm_dds_options *o, modicas_runtime *rt, char *err,
                  size_t errlen)
{
    memset(d, 0, sizeof(*d));
    d->rt = rt;
    d->opt = *o;
    d->realtime = rt->cfg.clock == CLOCK_MODE_REALTIME;
    d->fts_divider = rt->cfg.fts_divider > 0 ? (uint32_t)rt->cfg.fts_divider : 1;
    d->next_seq = PROTO_SEQ_NET_BASE;
    d->snap = &rt->snap;
    d->cmd_out = &rt->cmd_q;
    d->acks_due = &rt->ack_q;
    d->tel_dropped_a = &rt->tel_q.dropped;
    d->tel_dropped_b = NULL;
    pthread_mutex_init(&d->lost_lock, NULL);
    if (!(o->host_lease > 0.0 && o->host_lease <= 3600.0)) {
        snprintf(err, errlen, "host lease %g s outside (0, 3600]", o->host_lease);
        return -1;
    }
    if (o->domain > 230) {
        snprintf(err, errlen, "domain %u outside [0, 230] (Cyclone's port mapping)", o->domain);
        return -1;
    }

    dds_qos_t *sq = NULL;
    if (o->security) {
        sq = dds_create_qos();
        if (dds_security_qos(sq, o->security, NULL, err, errlen) != 0) {
            dds_delete_qos(sq);
            return -1;
        }
    }
    d->participant = dds_create_participant(o->domain, sq, NULL);
    if (sq)
        dds_delete_qos(sq);
    if (d->participant < 0)
        return fail(err, errlen,
                    o->security ? "create participant with DDS Security (Cyclone refused the "
                                  "keystore: see docs/security.md)"
                                : "create participant (check CYCLONEDDS_URI)",
                    d->participant);
    d->opened = 1;

    dds_qos_t *pq = dds_create_qos();
    const char *parts[1] = { d->opt.partition };
    dds_qset_partition(pq, 1, parts);
    dds_entity_t pub = dds_create_publisher(d->participant, pq, NULL);
    dds_entity_t sub = dds_create_subscriber(d->participant, pq, NULL);
    dds_delete_qos(pq);
    if (pub < 0 || sub < 0)
        return fail(err, errlen, "create publisher/subscriber", pub < 0 ? pub : sub);

    d->t_cmd = dds_create_topic(d->participant, &modicas_dds_Command_desc, "modicas/Command", NULL, NULL);
    d->t_ack = dds_create_topic(d->participant, &modicas_dds_Ack_desc, "modicas/Ack", NULL, NULL);
    d->t_tel = dds_create_topic(d->participant, &modicas_dds_Telemetry_desc, "modicas/Telemetry", NULL, NULL);
    d->t_mdl = dds_create_topic(d->participant, &modicas_dds_Mdl_desc, "modicas/MDL", NULL, NULL);
    if (d->t_cmd < 0 || d->t_ack < 0 || d->t_tel < 0 || d->t_mdl < 0)
        return fail(err, errlen, "create topics", d->t_cmd < 0 ? d->t_cmd : d->t_ack);

    /* MDL: reliable, transient-local, keep the last: a host that starts
     * later still receives it once (thesis: "sent once at the beginning"). */
    dds_qos_t *q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
    d->w_mdl = dds_create_writer(pub, d->t_mdl, q, NULL);
    dds_delete_qos(q);

    /* Ack: reliable; transient-local with a history, so that a host whose
     * reader the target's writer discovers a moment after the command
     * arrived still gets the answer. Hosts filter by client id. */
    q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
    dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, ACK_DEPTH);
    d->w_ack = dds_create_writer(pub, d->t_ack, q, NULL);
    dds_delete_qos(q);

    /* Telemetry: the writer offers reliable so that a recorder may ask for
     * it; live viewers ask best-effort keep-last 1 (RxO). Never blocks:
     * max_blocking_time 0 makes a full buffer a counted failure. */
    q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, 0);
    dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, TEL_DEPTH);
    d->w_tel = dds_create_writer(pub, d->t_tel, q, NULL);
    dds_delete_qos(q);

    /* Command: reliable, keep-all (nothing a host sent is dropped before
     * the CPM took it); liveliness AUTOMATIC with the lease a host's writer
     * must offer at most (RxO: a host without a lease does not match). */
    q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
    dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, dur(o->host_lease));
    dds_listener_t *l = dds_create_listener(d);
    dds_lset_liveliness_changed(l, on_liveliness);
    d->r_cmd = dds_create_reader(sub, d->t_cmd, q, l);
    dds_delete_listener(l);
    dds_delete_qos(q);
    if (d->w_mdl < 0 || d->w_ack < 0 || d->w_tel < 0 || d->r_cmd < 0)
        return fail(err, errlen, "create readers/writers", d->r_cmd < 0 ? d->r_cmd : d->w_tel);

    d->ws = dds_create_waitset(d->participant);
    d->rcond = dds_create_readcondition(d->r_cmd, DDS_ANY_STATE);
    d->gc = dds_create_guardcondition(d->participant);
    d->gc_wake = dds_create_guardcondition(d->participant);
    if (d->ws < 0 || d->rcond < 0 || d->gc < 0 || d->gc_wake < 0)
        return fail(err, errlen, "create waitset", d->ws < 0 ? d->ws : d->rcond);
    dds_return_t rc = dds_waitset_attach(d->ws, d->rcond, d->rcond);
    if (rc == DDS_RETCODE_OK)
        rc = dds_waitset_attach(d->ws, d->gc, d->gc);
    if (rc == DDS_RETCODE_OK)
        rc = dds_waitset_attach(d->ws, d->gc_wake, d->gc_wake);
    if (rc != DDS_RETCODE_OK)
        return fail(err, errlen, "attach waitset", rc);

    rc = publish_mdl(d);
    if (rc != DDS_RETCODE_OK)
        return fail(err, errlen, "publish MDL", rc);
    return 0;
}

void comm_dds_redirect(comm_dds *d, snapshot_lock *snap, spsc_queue *cmd_out,
                       const spsc_queue *acks_due, MODICAS_ATOMIC(uint32_t) *drop_a,
                       MODICAS_ATOMIC(uint32_t) *drop_b, uint32_t seq_base)
{
    d->snap = snap;
    d->cmd_out = cmd_out;
    d->acks_due = acks_due;
    d->tel_dropped_a = drop_a;
    d->tel_dropped_b = drop_b;
    d->next_seq = seq_base >= PROTO_SEQ_NET_BASE ? seq_base : PROTO_SEQ_NET_BASE;
    d->realtime = 1;
}

void comm_dds_set_bell(comm_dds *d, MODICAS_ATOMIC(uint32_t) *bell)
{
    d->bell = bell;
    d->bell_head = atomic_load(&d->cmd_out->head);
}

/* Rings the bell if the command queue moved since the last ring. */
static void ring_if_handed(comm_dds *d)
{
    if (!d->bell)
        return;
    uint32_t h = atomic_load_explicit(&d->cmd_out->head, memory_order_relaxed);
    if (h != d->bell_head) {
        d->bell_head = h;
        bell_ring(d->bell);
    }
}

void comm_dds_close(comm_dds *d)
{
    if (!d->opened)
        return;
    /* The last acknowledgements (EXIT's CMD-DONE) should reach the host
     * before the writer goes; bounded, because the host may be gone. */
    if (d->w_ack > 0)
        dds_wait_for_acks(d->w_ack, DDS_MSECS(500));
    dds_delete(d->participant);
    pthread_mutex_destroy(&d->lost_lock);
    d->opened = 0;
}

/* ---- acknowledgements ---------------------------------------------------------------------- */

static void publish_ack(comm_dds *d, const ack *a)
{
    modicas_dds_Ack s;
    memset(&s, 0, sizeof(s));
    ack out = *a;
    s.host = a->host;
    if (a->seq >= PROTO_SEQ_NET_BASE) {
        const comm_route *r = &d->route[a->seq & (COMM_ROUTES - 1)];
        if (r->internal == a->seq) {
            s.client = r->client;
            s.host = r->host;
            out.seq = r->client_seq;
        }
    }
    s.seq = out.seq;
    uint8_t buf[PROTO_PACKET_MAX];
    int len = cpm_encode_ack(&out, buf, sizeof(buf));
    if (len < 0)
        return;
    s.packet._buffer = buf;
    s.packet._length = s.packet._maximum = (uint32_t)len;
    s.packet._release = false;
    if (dds_write(d->w_ack, &s) == DDS_RETCODE_OK)
        d->st.acks++;
}

void comm_dds_on_ack(void *user, const ack *a)
{
    comm_dds *d = user;
    if (!d || !d->opened)
        return;
    publish_ack(d, a);
    if (a->seq >= PROTO_SEQ_NET_BASE && (a->kind == ACK_CMD_DONE || a->kind == ACK_CMD_FAIL) &&
        d->outstanding > 0)
        d->outstanding--;
}

/* ---- the DTM -------------------------------------------------------------------------------- */

static void publish_tel(comm_dds *d, int loop, const telemetry_sample *s)
{
    uint8_t buf[PROTO_PACKET_MAX];
    int len = cpm_encode_telemetry(loop, s, buf, sizeof(buf));
    if (len < 0)
        return;
    modicas_dds_Telemetry t;
    memset(&t, 0, sizeof(t));
    t.loop = (uint16_t)loop;
    t.count = ++d->tel_count[loop];
    t.dropped = atomic_load_explicit(d->tel_dropped_a, memory_order_relaxed);
    if (d->tel_dropped_b)
        t.dropped += atomic_load_explicit(d->tel_dropped_b, memory_order_relaxed);
    t.packet._buffer = buf;
    t.packet._length = t.packet._maximum = (uint32_t)len;
    t.packet._release = false;
    if (dds_write(d->w_tel, &t) == DDS_RETCODE_OK)
        d->st.telemetry++;
    else
        d->st.telemetry_failed++;
}

void comm_dds_on_sample(void *user, const telemetry_sample *s)
{
    comm_dds *d = user;
    if (!d || !d->opened)
        return;
    /* TCL-ROB runs every cycle: every sample is new. */
    publish_tel(d, 0, s);
    /* HPL-FTS: only on its ticks in RUNNING, and only if the wrench is new
     * (a loop that is off, or a sensor that repeats itself, sends nothing). */
    if (s->state == SYS_RUNNING && s->tick % d->fts_divider == 0 &&
        (!d->have_wrench || memcmp(d->last_wrench, s->wrench, sizeof(d->last_wrench)) != 0)) {
        memcpy(d->last_wrench, s->wrench, sizeof(d->last_wrench));
        d->have_wrench = 1;
        publish_tel(d, 1, s);
    }
    /* HPL-NAV: one packet per new camera frame (nav_seq 0: none yet) */
    if (s->nav_seq != 0 && s->nav_seq != d->last_nav_seq) {
        d->last_nav_seq = s->nav_seq;
        publish_tel(d, 2, s);
    }
}

/* ---- the CPM --------------------------------------------------------------------------------- */

static void note_writer(comm_dds *d, uint64_t handle, uint32_t host)
{
    for (int i = 0; i < COMM_WRITERS; i++)
        if (d->writer[i].handle == handle) {
            d->writer[i].host = host;
            return;
        }
    d->writer[d->writer_next].handle = handle;
    d->writer[d->writer_next].host = host;
    d->writer_next = (d->writer_next + 1) % COMM_WRITERS;
}

/* With security: the host id of the authenticated identity behind a
 * Command writer (dds_security.h), from the GUID of its participant; the
 * table keeps it, so Cyclone is asked once per writer. 0: unknown. */
static uint32_t authenticated_host(comm_dds *d, uint64_t handle)
{
    for (int i = 0; i < COMM_WRITERS; i++)
        if (d->writer[i].handle == handle && d->writer[i].host)
            return d->writer[i].host;
    dds_builtintopic_endpoint_t *ep = dds_get_matched_publication_data(d->r_cmd, handle);
    if (!ep)
        return 0;
    uint32_t h = dds_security_host_id_of_guid(ep->participant_key.v);
    dds_builtintopic_free_endpoint(ep);
    return h;
}

static uint32_t writer_host(const comm_dds *d, uint64_t handle)
{
    for (int i = 0; i < COMM_WRITERS; i++)
        if (d->writer[i].handle == handle)
            return d->writer[i].host;
    return 0;
}

static void signal_host_lost(comm_dds *d, uint32_t host)
{
    command c;
    memset(&c, 0, sizeof(c));
    c.kind = CMD_INTERNAL_HOST_LOST;
    c.host = host;
    if (spsc_push(d->cmd_out, &c)) {
        d->lost_pending_host = 0;
        d->st.hosts_lost++;
        if (d->opt.verbose)
            fprintf(stderr, "modicasd: host %u lost (liveliness lease expired)\n", host);
    } else {
        d->lost_pending_host = host; /* the queue is full: again at the next poll */
    }
}

static void handle_lost(comm_dds *d)
{
    uint64_t lost[COMM_LOST_MAX];
    int n;
    pthread_mutex_lock(&d->lost_lock);
    n = d->nlost;
    memcpy(lost, d->lost, sizeof(lost[0]) * (size_t)n);
    d->nlost = 0;
    pthread_mutex_unlock(&d->lost_lock);
    if (n > 0)
        dds_set_guardcondition(d->gc, false);
    if (d->lost_pending_host)
        signal_host_lost(d, d->lost_pending_host);
    if (n == 0)
        return;
    runtime_snapshot s;
    snapshot_lock_read(d->snap, &s);
    for (int i = 0; i < n; i++) {
        uint32_t host = writer_host(d, lost[i]);
        if (host && host == s.owner)
            signal_host_lost(d, host);
        else if (d->opt.verbose)
            fprintf(stderr, "modicasd: a writer of host %u lost liveliness (not the owner)\n", host);
    }
}

static int take_commands(comm_dds *d, cpm *parser)
{
    enum { BATCH = 16 };
    void *samples[BATCH] = { 0 };
    dds_sample_info_t info[BATCH];
    int handed = 0;
    for (;;) {
        int n = dds_take(d->r_cmd, samples, info, BATCH, BATCH);
        if (n <= 0)
            break;
        for (int i = 0; i < n; i++) {
            if (!info[i].valid_data)
                continue;
            const modicas_dds_Command *c = samples[i];
            d->st.received++;
            /* With security, the host field must be the writer's identity's. */
            uint32_t auth = d->opt.security ? authenticated_host(d, info[i].publication_handle) : c->host;
            /* Remembered as the identity's host (not the claim): its lease
             * then speaks for that identity only. */
            if (auth || !d->opt.security)
                note_writer(d, info[i].publication_handle, auth);
            uint32_t seq = d->next_seq++;
            if (d->next_seq == 0)
                d->next_seq = PROTO_SEQ_NET_BASE; /* 2^31 commands later */
            comm_route *r = &d->route[seq & (COMM_ROUTES - 1)];
            r->internal = seq;
            r->client = c->client;
            r->client_seq = c->seq;
            r->host = c->host;
            ack fail;
            if (auth != c->host) {
                memset(&fail, 0, sizeof(fail));
                fail.kind = ACK_CMD_FAIL;
                fail.seq = seq;
                fail.host = c->host;
                fail.code = ERR_NOT_OWNER;
                uint16_t id;
                const proto_entry *pe = proto_header(c->packet._buffer, c->packet._length, NULL, &id) == 0
                                            ? proto_find_id(id) : NULL;
                fail.cmd = pe && pe->cls == PC_COMMAND ? (cmd_kind)pe->kind : CMD_NONE;
                snprintf(fail.reason, sizeof(fail.reason),
                         "host id %u is not the authenticated identity's (%u)", c->host, auth);
                d->st.refused++;
                if (d->opt.verbose)
                    fprintf(stderr, "modicasd: host %u seq %u: CMD-FAIL NOT_OWNER: %s\n", c->host,
                            c->seq, fail.reason);
                publish_ack(d, &fail);
                continue;
            }
            cmd_error rc = cpm_handle_packet(parser, c->packet._buffer, c->packet._length, c->host,
                                             seq, c->flags, &fail, NULL);
            if (rc == ERR_NONE) {
                d->outstanding++;
                handed++;
            } else {
                d->st.refused++;
                if (d->opt.verbose)
                    fprintf(stderr, "modicasd: host %u seq %u: CMD-FAIL %s: %s\n", c->host, c->seq,
                            cmd_error_name(rc), fail.reason);
                publish_ack(d, &fail);
            }
        }
        dds_return_loan(d->r_cmd, samples, n);
        if (n < BATCH)
            break;
    }
    return handed;
}

void comm_dds_poll(void *user, cpm *parser, double timeout)
{
    comm_dds *d = user;
    if (!d || !d->opened)
        return;
    double t_end = now_s() + (timeout > 0 ? timeout : 0.0);
    for (;;) {
        handle_lost(d);
        take_commands(d, parser);
        ring_if_handed(d);
        /* Realtime: the cycle takes a command within one period; return as
         * soon as its acknowledgement is queued, so that the executive's
         * drain sends it without waiting out the rest of the timeout. */
        if (d->realtime && d->outstanding && spsc_count(d->acks_due) > 0)
            return;
        double left = t_end - now_s();
        if (left <= 0)
            return;
        if (d->realtime && d->outstanding && left > SLICE_S && !d->wake_armed)
            left = SLICE_S;
        dds_waitset_wait(d->ws, NULL, 0, dur(left));
        bool woken = false;
        if (dds_take_guardcondition(d->gc_wake, &woken) == DDS_RETCODE_OK && woken)
            return; /* comm_dds_wake: the caller has something to publish */
    }
}

void comm_dds_wake(comm_dds *d)
{
    if (d && d->opened && d->gc_wake > 0)
        dds_set_guardcondition(d->gc_wake, true);
}

void comm_dds_arm_wake(comm_dds *d)
{
    d->wake_armed = 1;
}
