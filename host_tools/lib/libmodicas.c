/*
 * libmodicas.c - see libmodicas.h. QoS: docs/protocol.md, "Transport".
 */
#include "libmodicas.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <time.h>
#include <unistd.h>

#include <dds/dds.h>

#include "dds_security.h"
#include "modicas_dds.h"

#define ACK_STASH 64

struct modicas_client {
    modicas_options o;
    char partition[64];
    char subject[DDS_SECURITY_SUBJECT_MAX]; /* with security: the identity */
    uint32_t host;
    uint64_t client;
    uint32_t next_seq;
    dds_entity_t participant, pub, sub;
    dds_entity_t t_cmd, t_ack, t_tel, t_mdl;
    dds_entity_t r_mdl, r_ack, w_cmd;
    dds_entity_t ws_ack, rc_ack;
    /* the MDL */
    uint16_t version;
    double period_s, lease_s;
    char target[160];
    int nentries;
    modicas_mdl_entry entries[MODICAS_MDL_MAX];
    /* acks of this client that came while another was awaited */
    proto_ack stash[ACK_STASH];
    int nstash;
    /* DRM */
    dds_entity_t r_tel, ws_tel, rc_tel, gc_tel;
    pthread_t drm_thread;
    int drm_running;
    pthread_mutex_t drm_lock;
    modicas_tel latest[MODICAS_TEL_LOOPS];
    int have_latest[MODICAS_TEL_LOOPS];
    modicas_drm_stats drm_st[MODICAS_TEL_LOOPS];
    modicas_tel_cb cb;
    void *cb_user;
};

static void set_err(char *err, size_t errlen, const char *fmt, ...)
{
    if (!err || errlen == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
}

/* Copies a string, cutting it to the destination (a reason, a tag). */
static void copy_str(char *dst, size_t cap, const char *src)
{
    size_t n = src ? strnlen(src, cap - 1) : 0;
    if (n)
        memcpy(dst, src, n);
    dst[n] = '\0';
}

double modicas_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static dds_duration_t dur(double s)
{
    if (!(s > 0))
        return 0;
    if (s > 1e6)
        return DDS_INFINITY;
    return (dds_duration_t)llround(s * 1e9);
}

const char *modicas_strerror(int rc)
{
    switch (rc) {
    case MODICAS_OK: return "done";
    case MODICAS_E_REFUSED: return "refused (CMD-FAIL)";
    case MODICAS_E_TASK: return "task ended with an error";
    case MODICAS_E_USAGE: return "usage";
    case MODICAS_E_MDL: return "not in the target's MDL";
    case MODICAS_E_NOTARGET: return "no target";
    case MODICAS_E_TIMEOUT: return "timeout";
    case MODICAS_E_DDS: return "DDS error";
    default: return "?";
    }
}

void modicas_options_default(modicas_options *o)
{
    memset(o, 0, sizeof(*o));
    o->domain = 0;
    o->partition = NULL;
    o->host_id = 0;
    o->lease_s = 0;
    o->connect_timeout_s = 5.0;
    o->commands = 1;
}

uint32_t modicas_resolve_host_id(uint32_t host_id)
{
    if (host_id)
        return host_id;
    const char *env = getenv("MODICAS_HOST_ID");
    if (env && *env) {
        char *end;
        unsigned long v = strtoul(env, &end, 0);
        if (*end == '\0' && v > 0 && v <= UINT32_MAX)
            return (uint32_t)v;
    }
    char name[128], hn[64] = "localhost";
    gethostname(hn, sizeof(hn) - 1);
    hn[sizeof(hn) - 1] = '\0';
    snprintf(name, sizeof(name), "%u@%s", (unsigned)geteuid(), hn);
    uint32_t h = 2166136261u; /* FNV-1a */
    for (const char *p = name; *p; p++) {
        h ^= (uint8_t)*p;
        h *= 16777619u;
    }
    return h ? h : 1;
}

uint32_t modicas_host_id(const modicas_client *m)
{
    return m->host;
}

const char *modicas_identity(const modicas_client *m)
{
    return m->subject;
}

/* ---- the MDL ------------------------------------------------------------------------ */

int modicas_mdl_count(const modicas_client *m)
{
    return m->nentries;
}

const modicas_mdl_entry *modicas_mdl_at(const modicas_client *m, int i)
{
    return (i >= 0 && i < m->nentries) ? &m->entries[i] : NULL;
}

const modicas_mdl_entry *modicas_mdl_find(const modicas_client *m, const char *tag)
{
    for (int i = 0; i < m->nentries; i++)
        if (strcmp(m->entries[i].tag, tag) == 0)
            return &m->entries[i];
    return NULL;
}

const modicas_mdl_entry *modicas_mdl_find_id(const modicas_client *m, uint16_t id)
{
    for (int i = 0; i < m->nentries; i++)
        if (m->entries[i].id == id)
            return &m->entries[i];
    return NULL;
}

double modicas_target_period(const modicas_client *m)
{
    return m->period_s;
}

double modicas_target_lease(const modicas_client *m)
{
    return m->lease_s;
}

const char *modicas_target_name(const modicas_client *m)
{
    return m->target;
}

static int take_mdl(modicas_client *m, char *err, size_t errlen)
{
    void *samples[1] = { NULL };
    dds_sample_info_t info[1];
    int n = dds_take(m->r_mdl, samples, info, 1, 1);
    if (n <= 0)
        return 0;
    int rc = 0;
    if (info[0].valid_data) {
        const modicas_dds_Mdl *mdl = samples[0];
        if (mdl->version != PROTO_VERSION) {
            set_err(err, errlen, "the target speaks protocol version %u, this host %u",
                    mdl->version, PROTO_VERSION);
            rc = MODICAS_E_MDL;
        } else if (mdl->entries._length > MODICAS_MDL_MAX) {
            set_err(err, errlen, "the target's MDL has %u entries, at most %d here",
                    mdl->entries._length, MODICAS_MDL_MAX);
            rc = MODICAS_E_MDL;
        } else {
            m->version = mdl->version;
            m->period_s = mdl->period_s;
            m->lease_s = mdl->host_lease_s;
            copy_str(m->target, sizeof(m->target), mdl->target);
            m->nentries = 0;
            for (uint32_t i = 0; i < mdl->entries._length && rc == 0; i++) {
                const modicas_dds_MdlEntry *e = &mdl->entries._buffer[i];
                modicas_mdl_entry *x = &m->entries[m->nentries];
                memset(x, 0, sizeof(*x));
                x->id = e->id;
                x->cls = e->cls;
                copy_str(x->tag, sizeof(x->tag), e->tag);
                copy_str(x->typedef_text, sizeof(x->typedef_text), e->typedef_text);
                copy_str(x->reply_text, sizeof(x->reply_text), e->reply);
                char why[160];
                if (proto_layout_parse(x->typedef_text, &x->layout, why, sizeof(why)) != 0 ||
                    proto_layout_parse(x->reply_text, &x->reply, why, sizeof(why)) != 0) {
                    set_err(err, errlen, "the target's MDL entry %s: %s", x->tag, why);
                    rc = MODICAS_E_MDL;
                    break;
                }
                m->nentries++;
            }
            if (rc == 0)
                rc = 1;
        }
    }
    dds_return_loan(m->r_mdl, samples, n);
    return rc;
}

/* ---- open / close ------------------------------------------------------------------- */

static int ddsfail(char *err, size_t errlen, const char *what, dds_return_t rc)
{
    set_err(err, errlen, "dds: %s: %s", what, dds_strretcode(rc));
    return MODICAS_E_DDS;
}

static int wait_until(double t_end, int (*cond)(modicas_client *), modicas_client *m)
{
    while (!cond(m)) {
        if (modicas_now() >= t_end)
            return 0;
        struct timespec ts = { 0, 2 * 1000 * 1000 };
        nanosleep(&ts, NULL);
    }
    return 1;
}

static int cmd_matched(modicas_client *m)
{
    dds_publication_matched_status_t st;
    return dds_get_publication_matched_status(m->w_cmd, &st) == DDS_RETCODE_OK &&
           st.current_count > 0;
}

static int ack_matched(modicas_client *m)
{
    dds_subscription_matched_status_t st;
    return dds_get_subscription_matched_status(m->r_ack, &st) == DDS_RETCODE_OK &&
           st.current_count > 0;
}

int modicas_open(const modicas_options *o, modicas_client **out, char *err, size_t errlen)
{
    *out = NULL;
    if (!o || o->domain > 230 || o->lease_s < 0) {
        set_err(err, errlen, "bad options (domain 0..230, lease >= 0)");
        return MODICAS_E_USAGE;
    }
    modicas_client *m = calloc(1, sizeof(*m));
    if (!m) {
        set_err(err, errlen, "out of memory");
        return MODICAS_E_DDS;
    }
    m->o = *o;
    copy_str(m->partition, sizeof(m->partition), o->partition ? o->partition : "modicas");
    m->host = modicas_resolve_host_id(o->host_id);
    dds_qos_t *sq = NULL;
    dds_security_identity id;
    if (o->security) {
        sq = dds_create_qos();
        if (dds_security_qos(sq, o->security, &id, err, errlen) != 0) {
            dds_delete_qos(sq);
            free(m);
            return MODICAS_E_USAGE;
        }
        if (o->host_id && o->host_id != id.host_id) {
            set_err(err, errlen,
                    "with --security the host id is the identity's: %u for \"%s\", not %u",
                    id.host_id, id.subject, o->host_id);
            dds_delete_qos(sq);
            free(m);
            return MODICAS_E_USAGE;
        }
        m->host = id.host_id;
        copy_str(m->subject, sizeof(m->subject), id.subject);
    }
    if (getrandom(&m->client, sizeof(m->client), 0) != (ssize_t)sizeof(m->client))
        m->client = ((uint64_t)getpid() << 32) ^ (uint64_t)(modicas_now() * 1e9);
    if (m->client == 0)
        m->client = 1;
    pthread_mutex_init(&m->drm_lock, NULL);
    double timeout = o->connect_timeout_s > 0 ? o->connect_timeout_s : 5.0;
    double t_end = modicas_now() + timeout;
    int rc;

    m->participant = dds_create_participant(o->domain, sq, NULL);
    if (sq)
        dds_delete_qos(sq);
    if (m->participant < 0) {
        rc = ddsfail(err, errlen,
                     o->security ? "create participant with DDS Security (Cyclone refused the "
                                   "keystore: see docs/security.md)"
                                 : "create participant (check CYCLONEDDS_URI)",
                     m->participant);
        free(m);
        return rc;
    }
    *out = m;
    if (o->security) {
        /* The plugin made our GUID from the certificate: the target will
         * read the same host id from it (dds_security.h). */
        dds_guid_t g;
        if (dds_get_guid(m->participant, &g) != DDS_RETCODE_OK ||
            dds_security_host_id_of_guid(g.v) != m->host) {
            set_err(err, errlen, "security: the participant's GUID does not carry the identity's "
                                 "host id %u (are the security plugins active?)", m->host);
            return MODICAS_E_DDS;
        }
    }
    dds_qos_t *pq = dds_create_qos();
    const char *parts[1] = { m->partition };
    dds_qset_partition(pq, 1, parts);
    m->pub = dds_create_publisher(m->participant, pq, NULL);
    m->sub = dds_create_subscriber(m->participant, pq, NULL);
    dds_delete_qos(pq);
    /* The Command topic only for a session that commands: with security an
     * identity without the right to publish it may not even create it. */
    m->t_cmd = o->commands ? dds_create_topic(m->participant, &modicas_dds_Command_desc,
                                              "modicas/Command", NULL, NULL)
                           : 1;
    if (m->t_cmd == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
        set_err(err, errlen,
                "refused by DDS Security: the permissions of \"%s\" (%s/permissions.p7s) do not "
                "allow publishing modicas/Command: this identity may not command (nothing was sent)",
                m->subject, o->security ? o->security : "?");
        return MODICAS_E_REFUSED;
    }
    m->t_ack = dds_create_topic(m->participant, &modicas_dds_Ack_desc, "modicas/Ack", NULL, NULL);
    m->t_tel = dds_create_topic(m->participant, &modicas_dds_Telemetry_desc, "modicas/Telemetry", NULL, NULL);
    m->t_mdl = dds_create_topic(m->participant, &modicas_dds_Mdl_desc, "modicas/MDL", NULL, NULL);
    if (m->pub < 0 || m->sub < 0 || m->t_cmd < 0 || m->t_ack < 0 || m->t_tel < 0 || m->t_mdl < 0)
        return ddsfail(err, errlen, "create topics", m->t_cmd < 0 ? m->t_cmd : m->pub);

    dds_qos_t *q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
    m->r_mdl = dds_create_reader(m->sub, m->t_mdl, q, NULL);
    dds_delete_qos(q);
    if (m->r_mdl < 0)
        return ddsfail(err, errlen, "create MDL reader", m->r_mdl);
    if (o->commands) {
        q = dds_create_qos();
        dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
        dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
        dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 256);
        m->r_ack = dds_create_reader(m->sub, m->t_ack, q, NULL);
        dds_delete_qos(q);
        if (m->r_ack < 0)
            return ddsfail(err, errlen, "create Ack reader", m->r_ack);
        m->ws_ack = dds_create_waitset(m->participant);
        m->rc_ack = dds_create_readcondition(m->r_ack, DDS_ANY_STATE);
        dds_waitset_attach(m->ws_ack, m->rc_ack, 0);
    }

    /* The MDL first: it says what the target offers and which lease it wants. */
    dds_entity_t ws = dds_create_waitset(m->participant);
    dds_entity_t rc_mdl = dds_create_readcondition(m->r_mdl, DDS_ANY_STATE);
    dds_waitset_attach(ws, rc_mdl, 0);
    int got = 0;
    while (!got) {
        double left = t_end - modicas_now();
        if (left <= 0)
            break;
        dds_waitset_wait(ws, NULL, 0, dur(left));
        got = take_mdl(m, err, errlen);
        if (got < 0) {
            dds_delete(ws);
            return got;
        }
    }
    dds_delete(rc_mdl);
    dds_delete(ws);
    if (!got) {
        set_err(err, errlen,
                "no target on DDS domain %u, partition '%s' within %.1f s (is modicasd running "
                "with --domain %u? the same CYCLONEDDS_URI?)",
                o->domain, m->partition, timeout, o->domain);
        return MODICAS_E_NOTARGET;
    }
    if (!o->commands)
        return MODICAS_OK;

    double lease = o->lease_s > 0 ? o->lease_s : m->lease_s;
    if (lease > m->lease_s + 1e-9) {
        set_err(err, errlen, "a lease of %.3f s is longer than the target accepts (%.3f s)", lease,
                m->lease_s);
        return MODICAS_E_USAGE;
    }
    q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 64);
    dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, dur(lease));
    m->w_cmd = dds_create_writer(m->pub, m->t_cmd, q, NULL);
    dds_delete_qos(q);
    if (m->w_cmd == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
        set_err(err, errlen,
                "refused by DDS Security: the permissions of \"%s\" (%s/permissions.p7s) do not "
                "allow publishing modicas/Command in partition '%s': this identity may not command "
                "(nothing was sent)",
                m->subject, o->security ? o->security : "?", m->partition);
        return MODICAS_E_REFUSED;
    }
    if (m->w_cmd < 0)
        return ddsfail(err, errlen, "create Command writer", m->w_cmd);
    if (!wait_until(t_end, cmd_matched, m) || !wait_until(t_end, ack_matched, m)) {
        dds_offered_incompatible_qos_status_t iq;
        dds_get_offered_incompatible_qos_status(m->w_cmd, &iq);
        set_err(err, errlen,
                "the target's MDL came, but its Command/Ack topics did not match within %.1f s%s",
                timeout, iq.total_count ? " (incompatible QoS: the liveliness lease?)" : "");
        return MODICAS_E_NOTARGET;
    }
    return MODICAS_OK;
}

void modicas_close(modicas_client *m)
{
    if (!m)
        return;
    modicas_drm_stop(m);
    if (m->w_cmd > 0)
        dds_wait_for_acks(m->w_cmd, DDS_MSECS(200));
    if (m->participant > 0)
        dds_delete(m->participant);
    pthread_mutex_destroy(&m->drm_lock);
    free(m);
}

/* ---- the CSM ------------------------------------------------------------------------- */

static int decode_ack(const modicas_client *m, const uint8_t *buf, size_t len, proto_ack *a)
{
    uint16_t id;
    memset(a, 0, sizeof(*a));
    if (proto_header(buf, len, NULL, &id) != 0)
        return -1;
    const modicas_mdl_entry *e = modicas_mdl_find_id(m, id);
    if (!e || e->cls != PC_ACK)
        return -1;
    proto_values v;
    if (proto_layout_decode(&e->layout, id, buf, len, &v, NULL, 0) != 0)
        return -1;
    int n;
    const double *x;
    if (!(x = proto_values_get(&e->layout, &v, "seq", &n)) || n != 1)
        return -1;
    a->seq = (uint32_t)x[0];
    if ((x = proto_values_get(&e->layout, &v, "cmd", &n)) && n == 1)
        a->cmd = (uint32_t)x[0];
    if ((x = proto_values_get(&e->layout, &v, "tick", &n)) && n == 1)
        a->tick = (uint64_t)x[0];
    if ((x = proto_values_get(&e->layout, &v, "code", &n)) && n == 1)
        a->code = (uint32_t)x[0];
    if ((x = proto_values_get(&e->layout, &v, "data", &n))) {
        a->ndata = (uint8_t)(n < PROTO_ACK_MAX_DATA ? n : PROTO_ACK_MAX_DATA);
        for (int i = 0; i < a->ndata; i++)
            a->data[i] = x[i];
    }
    if (proto_layout_find(&e->layout, "reason") >= 0)
        copy_str(a->reason, sizeof(a->reason), v.str);
    /* Which kind: by the tag the target gave this ID. */
    if (strcmp(e->tag, "CMD_DONE") == 0) a->kind = PROTO_ACK_CMD_DONE;
    else if (strcmp(e->tag, "CMD_FAIL") == 0) a->kind = PROTO_ACK_CMD_FAIL;
    else if (strcmp(e->tag, "TSK_DONE") == 0) a->kind = PROTO_ACK_TSK_DONE;
    else if (strcmp(e->tag, "INIT_DONE") == 0) a->kind = PROTO_ACK_INIT_DONE;
    else return -1;
    return 0;
}

/* Waits for an ack of this client with seq and one of the kinds (bit mask
 * of 1 << ack_kind). 1 if found, 0 on timeout. */
static int wait_ack(modicas_client *m, uint32_t seq, unsigned kinds, double t_end, proto_ack *out)
{
    for (;;) {
        for (int i = 0; i < m->nstash; i++)
            if (m->stash[i].seq == seq && (kinds & (1u << m->stash[i].kind))) {
                *out = m->stash[i];
                m->stash[i] = m->stash[--m->nstash];
                return 1;
            }
        enum { BATCH = 16 };
        void *samples[BATCH] = { 0 };
        dds_sample_info_t info[BATCH];
        int n;
        int found = 0;
        while (!found && (n = dds_take(m->r_ack, samples, info, BATCH, BATCH)) > 0) {
            for (int i = 0; i < n; i++) {
                if (!info[i].valid_data)
                    continue;
                const modicas_dds_Ack *s = samples[i];
                if (s->client != m->client)
                    continue;
                proto_ack a;
                if (decode_ack(m, s->packet._buffer, s->packet._length, &a) != 0)
                    continue;
                if (!found && a.seq == seq && (kinds & (1u << a.kind))) {
                    *out = a;
                    found = 1;
                } else if (m->nstash < ACK_STASH) {
                    m->stash[m->nstash++] = a;
                } else {
                    memmove(m->stash, m->stash + 1, sizeof(m->stash[0]) * (ACK_STASH - 1));
                    m->stash[ACK_STASH - 1] = a;
                }
            }
            dds_return_loan(m->r_ack, samples, n);
        }
        if (found)
            return 1;
        double left = t_end - modicas_now();
        if (left <= 0)
            return 0;
        dds_waitset_wait(m->ws_ack, NULL, 0, dur(left));
    }
}

static int send_packet(modicas_client *m, const uint8_t *pkt, size_t len, uint8_t flags,
                       double timeout_s, modicas_accepted_cb on_accepted, void *user,
                       modicas_result *res, char *err, size_t errlen)
{
    modicas_result dummy;
    if (!res)
        res = &dummy;
    memset(res, 0, sizeof(*res));
    if (!m || !m->w_cmd || (!pkt && len) || len > PROTO_PACKET_MAX) {
        set_err(err, errlen, "no command writer, or a packet longer than %d bytes", PROTO_PACKET_MAX);
        return MODICAS_E_USAGE;
    }
    uint16_t id = 0;
    proto_header(pkt, len, NULL, &id);
    res->entry = modicas_mdl_find_id(m, id);
    modicas_dds_Command s;
    memset(&s, 0, sizeof(s));
    s.client = m->client;
    s.host = m->host;
    s.seq = ++m->next_seq;
    s.flags = flags;
    s.packet._buffer = (uint8_t *)pkt;
    s.packet._length = s.packet._maximum = (uint32_t)len;
    s.packet._release = false;
    double t0 = modicas_now();
    double t_end = t0 + (timeout_s > 0 ? timeout_s : 5.0);
    dds_return_t rc = dds_write(m->w_cmd, &s);
    if (rc != DDS_RETCODE_OK)
        return ddsfail(err, errlen, "write Command", rc);
    const char *tag = res->entry ? res->entry->tag : "?";
    if (!wait_ack(m, s.seq, (1u << PROTO_ACK_CMD_DONE) | (1u << PROTO_ACK_CMD_FAIL), t_end, &res->done)) {
        set_err(err, errlen, "%s: no CMD-DONE / CMD-FAIL within %.1f s", tag, t_end - t0);
        return MODICAS_E_TIMEOUT;
    }
    res->rtt_s = modicas_now() - t0;
    if (res->done.kind == PROTO_ACK_CMD_FAIL) {
        set_err(err, errlen, "%s refused: %s: %s", tag, proto_error_name(res->done.code),
                res->done.reason);
        return MODICAS_E_REFUSED;
    }
    if (res->done.cmd == PROTO_CMD_INIT) {
        proto_ack a;
        if (!wait_ack(m, s.seq, 1u << PROTO_ACK_INIT_DONE, t_end, &a)) {
            set_err(err, errlen, "%s: no INIT-DONE within %.1f s", tag, t_end - t0);
            return MODICAS_E_TIMEOUT;
        }
    }
    if (on_accepted)
        on_accepted(user, res);
    if (flags & PROTO_FLAG_WAIT) {
        if (!wait_ack(m, s.seq, 1u << PROTO_ACK_TSK_DONE, t_end, &res->task)) {
            set_err(err, errlen, "%s: no TSK-DONE within %.1f s", tag, t_end - t0);
            return MODICAS_E_TIMEOUT;
        }
        res->got_task = 1;
        if (res->task.code != PROTO_ERR_NONE) {
            set_err(err, errlen, "%s did not complete: %s: %s", tag, proto_error_name(res->task.code),
                    res->task.reason);
            return MODICAS_E_TASK;
        }
    }
    return MODICAS_OK;
}

int modicas_send_packet(modicas_client *m, const uint8_t *pkt, size_t len, uint8_t flags,
                        double timeout_s, modicas_result *res, char *err, size_t errlen)
{
    return send_packet(m, pkt, len, flags, timeout_s, NULL, NULL, res, err, errlen);
}

static int send_named(modicas_client *m, const char *tag, const proto_named *vals, int nvals,
                      unsigned flags, double timeout_s, modicas_accepted_cb on_accepted, void *user,
                      modicas_result *res, char *err, size_t errlen)
{
    if (!m || !tag) {
        set_err(err, errlen, "no client or tag");
        return MODICAS_E_USAGE;
    }
    const modicas_mdl_entry *e = modicas_mdl_find(m, tag);
    if (!e || e->cls != PC_COMMAND) {
        set_err(err, errlen, "the target does not offer the command %s (its MDL has %d entries)",
                tag, m->nentries);
        return MODICAS_E_MDL;
    }
    uint8_t buf[PROTO_PACKET_MAX];
    char why[200];
    int len = proto_layout_encode(&e->layout, e->id, vals, nvals, buf, sizeof(buf), why, sizeof(why));
    if (len < 0) {
        set_err(err, errlen, "%s: %s (the target's type: \"%s\")", tag, why, e->typedef_text);
        return MODICAS_E_MDL;
    }
    return send_packet(m, buf, (size_t)len, (uint8_t)(flags & MODICAS_WAIT), timeout_s, on_accepted,
                       user, res, err, errlen);
}

int modicas_send_named(modicas_client *m, const char *tag, const proto_named *vals, int nvals,
                       unsigned flags, double timeout_s, modicas_result *res, char *err,
                       size_t errlen)
{
    return send_named(m, tag, vals, nvals, flags, timeout_s, NULL, NULL, res, err, errlen);
}

int modicas_send_command_cb(modicas_client *m, const proto_command *c, unsigned flags,
                            double timeout_s, modicas_accepted_cb on_accepted, void *user,
                            modicas_result *res, char *err, size_t errlen)
{
    proto_named vals[PROTO_MAX_FIELDS];
    double storage[PROTO_MAX_SLOTS];
    const proto_entry *pe = NULL;
    int n = proto_command_named(c, &pe, vals, storage, PROTO_MAX_SLOTS);
    if (n < 0 || !pe) {
        set_err(err, errlen, "command %s has no instance in this host's table", proto_cmd_name(c->kind));
        return MODICAS_E_USAGE;
    }
    return send_named(m, pe->tag, vals, n, flags, timeout_s, on_accepted, user, res, err, errlen);
}

int modicas_send_command(modicas_client *m, const proto_command *c, unsigned flags, double timeout_s,
                         modicas_result *res, char *err, size_t errlen)
{
    return modicas_send_command_cb(m, c, flags, timeout_s, NULL, NULL, res, err, errlen);
}

const double *modicas_reply_get(const modicas_result *res, const char *name, int *n)
{
    if (n)
        *n = 0;
    if (!res || !res->entry)
        return NULL;
    int i = proto_layout_find(&res->entry->reply, name);
    if (i < 0)
        return NULL;
    const proto_lfield *f = &res->entry->reply.f[i];
    if (f->slot + f->n > res->done.ndata)
        return NULL;
    if (n)
        *n = f->n;
    return &res->done.data[f->slot];
}

/* ---- the DRM ---------------------------------------------------------------------------- */

static void *drm_main(void *arg)
{
    modicas_client *m = arg;
    enum { BATCH = 64 };
    void *samples[BATCH] = { 0 };
    dds_sample_info_t info[BATCH];
    for (;;) {
        dds_attach_t trig[2];
        dds_waitset_wait(m->ws_tel, trig, 2, DDS_SECS(1));
        bool stop = false;
        dds_read_guardcondition(m->gc_tel, &stop);
        if (stop)
            break;
        int n;
        while ((n = dds_take(m->r_tel, samples, info, BATCH, BATCH)) > 0) {
            double now = modicas_now();
            for (int i = 0; i < n; i++) {
                if (!info[i].valid_data)
                    continue;
                const modicas_dds_Telemetry *s = samples[i];
                if (s->loop >= MODICAS_TEL_LOOPS)
                    continue;
                modicas_tel t;
                memset(&t, 0, sizeof(t));
                uint16_t id;
                if (proto_header(s->packet._buffer, s->packet._length, NULL, &id) != 0)
                    continue;
                t.entry = modicas_mdl_find_id(m, id);
                if (!t.entry || t.entry->cls != PC_TELEMETRY ||
                    proto_layout_decode(&t.entry->layout, id, s->packet._buffer, s->packet._length,
                                        &t.v, NULL, 0) != 0)
                    continue;
                t.loop = s->loop;
                t.count = s->count;
                t.dropped = s->dropped;
                t.host_time = now;
                pthread_mutex_lock(&m->drm_lock);
                modicas_drm_stats *st = &m->drm_st[t.loop];
                if (st->received && t.count > st->last_count + 1)
                    st->lost += t.count - st->last_count - 1;
                st->received++;
                st->last_count = t.count;
                st->source_dropped = t.dropped;
                m->latest[t.loop] = t;
                m->have_latest[t.loop] = 1;
                pthread_mutex_unlock(&m->drm_lock);
                if (m->cb)
                    m->cb(m->cb_user, &t);
            }
            dds_return_loan(m->r_tel, samples, n);
        }
    }
    return NULL;
}

int modicas_drm_start(modicas_client *m, int reliable, int depth, modicas_tel_cb cb, void *user,
                      char *err, size_t errlen)
{
    if (!m || m->drm_running) {
        set_err(err, errlen, "no client, or the DRM runs already");
        return MODICAS_E_USAGE;
    }
    dds_qos_t *q = dds_create_qos();
    if (reliable) {
        dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
        dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
    } else {
        dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
        dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth > 0 ? depth : 1);
    }
    m->r_tel = dds_create_reader(m->sub, m->t_tel, q, NULL);
    dds_delete_qos(q);
    if (m->r_tel < 0)
        return ddsfail(err, errlen, "create Telemetry reader", m->r_tel);
    m->ws_tel = dds_create_waitset(m->participant);
    m->rc_tel = dds_create_readcondition(m->r_tel, DDS_ANY_STATE);
    m->gc_tel = dds_create_guardcondition(m->participant);
    dds_waitset_attach(m->ws_tel, m->rc_tel, 0);
    dds_waitset_attach(m->ws_tel, m->gc_tel, 1);
    m->cb = cb;
    m->cb_user = user;
    int rc = pthread_create(&m->drm_thread, NULL, drm_main, m);
    if (rc != 0) {
        set_err(err, errlen, "pthread_create: %s", strerror(rc));
        return MODICAS_E_DDS;
    }
    m->drm_running = 1;
    return MODICAS_OK;
}

int modicas_drm_latest(modicas_client *m, uint16_t loop, modicas_tel *out)
{
    if (!m || loop >= MODICAS_TEL_LOOPS)
        return 0;
    pthread_mutex_lock(&m->drm_lock);
    int have = m->have_latest[loop];
    if (have)
        *out = m->latest[loop];
    pthread_mutex_unlock(&m->drm_lock);
    return have;
}

void modicas_drm_get_stats(modicas_client *m, uint16_t loop, modicas_drm_stats *st)
{
    memset(st, 0, sizeof(*st));
    if (!m || loop >= MODICAS_TEL_LOOPS)
        return;
    pthread_mutex_lock(&m->drm_lock);
    *st = m->drm_st[loop];
    pthread_mutex_unlock(&m->drm_lock);
}

void modicas_drm_stop(modicas_client *m)
{
    if (!m || !m->drm_running)
        return;
    dds_set_guardcondition(m->gc_tel, true);
    pthread_join(m->drm_thread, NULL);
    m->drm_running = 0;
}

const double *modicas_tel_get(const modicas_tel *t, const char *name, int *n)
{
    if (!t || !t->entry) {
        if (n)
            *n = 0;
        return NULL;
    }
    return proto_values_get(&t->entry->layout, &t->v, name, n);
}
