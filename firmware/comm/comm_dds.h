/*
 * comm_dds.h - the target's end of the command interface over Cyclone DDS
 * (thesis 4.2.4 CPM, 4.2.5 DTM; docs/protocol.md).
 *
 * What it does, all in ONE thread, which is therefore the only producer
 * into its command queue: in modicasd the main thread of the comm process
 * (firmware/comm/comm_proc.h, after comm_dds_redirect); in process (tests)
 * the executive's normal-priority side (exec_options.poll / on_ack /
 * on_sample; --clock sim: between cycles, --clock realtime: the comm loop):
 *
 *   comm_dds_open()    participant on the domain, topics Command, Ack,
 *                      Telemetry, MDL in the partition; publishes the MDL
 *                      (transient-local: a host that comes later gets it).
 *   comm_dds_poll()    the CPM: asleep on a waitset until a command or a
 *                      liveliness event comes (at most `timeout`); decodes
 *                      by the MDL and checks (cpm_handle_packet), hands
 *                      accepted commands to the cycle, answers refusals at
 *                      once with CMD-FAIL. A host whose Command writer's
 *                      liveliness lease expires while it owns the target is
 *                      reported to the cycle (CMD_INTERNAL_HOST_LOST): in
 *                      RUNNING that is FAULT_HOST_LOST, motion ramps to zero.
 *   comm_dds_on_ack()  every acknowledgement of the cycle, to the host
 *                      that sent the command (CMD-DONE, TSK-DONE, INIT-DONE).
 *   comm_dds_on_sample() the DTM: one packet per task loop when that loop
 *                      has new data; the telemetry writer never blocks (a
 *                      full buffer drops and counts).
 *   comm_dds_close()   waits briefly for the last acks to be delivered,
 *                      then deletes everything.
 *
 * Sequence numbers: each network command gets a target-wide number
 * (PROTO_SEQ_NET_BASE + n) for its way through the cycle; acknowledgements
 * are translated back to the host's own number and client id, so that two
 * host processes with the same host id never see each other's acks.
 *
 * With opt.security (a keystore directory, dds_security.h, docs/security.md)
 * the participant authenticates with DDS Security and every Command whose
 * host field is not the host id of its writer's authenticated identity is
 * refused (CMD-FAIL NOT_OWNER); the owner is then an identity, not a claim.
 * The writer's identity is looked up once per writer (Cyclone allocates)
 * and remembered as the host of that writer, for the liveliness lease.
 *
 * Start-up and shut-down may allocate; poll, on_ack and on_sample do not
 * allocate in this module (Cyclone may, inside dds_write / dds_take).
 */
#ifndef MODICAS_COMM_DDS_H
#define MODICAS_COMM_DDS_H

#include <pthread.h>
#include <stddef.h>
#include <stdint.h>

#include "comm/cpm.h"
#include "core/runtime.h"

#ifdef __cplusplus
extern "C" {
#endif

#define COMM_PARTITION_MAX 64
#define COMM_ROUTES 4096            /* network commands in flight (power of two) */
#define COMM_WRITERS 64             /* hosts' Command writers remembered */
#define COMM_LOST_MAX 16

typedef struct {
    uint32_t domain;                /* DDS domain id */
    char partition[COMM_PARTITION_MAX];
    double host_lease;              /* [s] liveliness lease a host's writer must offer */
    int verbose;                    /* refusals and host events to stderr */
    const char *security;           /* NULL: no DDS Security; else a keystore (dds_security.h) */
} comm_dds_options;

typedef struct {
    uint32_t internal;              /* 0: free */
    uint32_t client_seq;
    uint64_t client;
    uint32_t host;
} comm_route;

typedef struct {
    uint64_t received;              /* command samples taken */
    uint64_t refused;               /* answered CMD-FAIL by the CPM / decoder */
    uint64_t acks;                  /* acknowledgements published */
    uint64_t telemetry;             /* telemetry packets published */
    uint64_t telemetry_failed;      /* dds_write would have blocked or failed */
    uint64_t hosts_lost;            /* owner liveliness losses signalled */
} comm_dds_stats;

typedef struct {
    modicas_runtime *rt;
    comm_dds_options opt;
    int realtime;                   /* --clock realtime: return to let acks drain */
    int32_t participant, t_cmd, t_ack, t_tel, t_mdl;
    int32_t r_cmd, w_ack, w_tel, w_mdl, ws, rcond, gc;
    uint32_t next_seq;
    uint32_t outstanding;           /* network commands without CMD-DONE/FAIL yet */
    comm_route route[COMM_ROUTES];
    struct { uint64_t handle; uint32_t host; } writer[COMM_WRITERS]; /* with security: the authenticated host */
    int writer_next;
    pthread_mutex_t lost_lock;      /* the liveliness listener runs in Cyclone's thread */
    uint64_t lost[COMM_LOST_MAX];
    int nlost;
    uint32_t lost_pending_host;     /* a host-lost the full queue could not take yet */
    uint32_t tel_count[3];              /* per task loop: TEL_ROB, TEL_FTS, TEL_NAV */
    uint32_t last_nav_seq;              /* TEL_NAV: the last frame sent */
    uint32_t fts_divider;
    double last_wrench[6];
    int have_wrench;
    comm_dds_stats st;
    int opened;
    /* Where the runtime's side is: the runtime itself (comm_dds_open), or
     * the comm process's shared hand-overs (comm_dds_redirect). */
    snapshot_lock *snap;            /* the state the CPM and host-lost check read */
    spsc_queue *cmd_out;            /* where host-lost signals go (the CPM's own queue) */
    const spsc_queue *acks_due;     /* acks waiting to be published: non-empty ends a poll early */
    /* telemetry lost before it reached this module: the sum of these two
     * counters goes into each Telemetry sample's `dropped` (b may be NULL) */
    MODICAS_ATOMIC(uint32_t) *tel_dropped_a, *tel_dropped_b;
    MODICAS_ATOMIC(uint32_t) *bell; /* rung when cmd_out got something (NULL: none) */
    uint32_t bell_head;             /* cmd_out's head when it was last rung */
    int32_t gc_wake;                /* comm_dds_wake's guard condition */
    int wake_armed;                 /* someone calls comm_dds_wake when acks are due */
} comm_dds;

void comm_dds_options_default(comm_dds_options *o);

/* 0, or -1 with err (what failed and Cyclone's reason). rt must be open
 * (CONFIGURATION); it is read, never written, except through its queues. */
int comm_dds_open(comm_dds *d, const comm_dds_options *o, modicas_runtime *rt, char *err,
                  size_t errlen);
/* After comm_dds_open, for the comm process (firmware/comm/comm_proc.h):
 * the state from `snap`, host-lost signals into `cmd_out` (the parser must
 * be attached to the same queue), a poll returns early once `acks_due` holds
 * an ack, the telemetry loss count is *drop_a + *drop_b (b may be NULL); network
 * sequence numbers start at `seq_base` (>= PROTO_SEQ_NET_BASE), so that a
 * restarted comm process never reuses one still in flight. Always
 * asynchronous (as --clock realtime). */
void comm_dds_redirect(comm_dds *d, snapshot_lock *snap, spsc_queue *cmd_out,
                       const spsc_queue *acks_due, MODICAS_ATOMIC(uint32_t) *drop_a,
                       MODICAS_ATOMIC(uint32_t) *drop_b, uint32_t seq_base);
/* The comm process: ring `bell` (firmware/core/bell.h) whenever a poll put
 * something into cmd_out, so that the other side need not poll for it. */
void comm_dds_set_bell(comm_dds *d, MODICAS_ATOMIC(uint32_t) *bell);
void comm_dds_poll(void *user, cpm *parser, double timeout);
/* From any thread of the process: a poll under way returns now (its caller
 * has acks or telemetry to publish). comm_dds_arm_wake: the caller promises
 * to wake it whenever an ack is due, so a poll need not slice its waits. */
void comm_dds_wake(comm_dds *d);
void comm_dds_arm_wake(comm_dds *d);
void comm_dds_on_ack(void *user, const ack *a);
void comm_dds_on_sample(void *user, const telemetry_sample *s);
void comm_dds_close(comm_dds *d);

#ifdef __cplusplus
}
#endif

#endif
