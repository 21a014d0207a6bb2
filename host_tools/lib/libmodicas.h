/*
 * libmodicas.h - the host's end of the modicas command interface (thesis
 * 4.2.2-4.2.6), in C, over Cyclone DDS: the command sender module (CSM)
 * and the data receiver module (DRM). docs/protocol.md describes the wire.
 *
 * A client is one DDS participant. modicas_open() waits for the target's
 * MDL (the Meta Data List, published transient-local by modicasd) and, if
 * commands are wanted, for its Command writer to match the target. From
 * then on every command is encoded from the MDL *received* - by tag and
 * field name - so that a host and a target built from different tables
 * never silently disagree: a tag the target does not offer, or a field it
 * does not have, is MODICAS_E_MDL with a message that names it.
 *
 * CSM: modicas_send_*() send one command and block until CMD-DONE or
 * CMD-FAIL (INIT: until INIT-DONE), and with MODICAS_WAIT until TSK-DONE,
 * all within the timeout.
 * DRM: modicas_drm_start() runs a receive thread asleep on a waitset,
 * driven at the rate telemetry comes; it keeps the latest packet of each
 * task loop, counts gaps, and calls an optional callback (from that thread).
 *
 * Host identity: `host_id` (0: MODICAS_HOST_ID from the environment, else a
 * hash of uid@hostname). Only the host that sent INIT may command; several
 * processes of one host may take turns (the acks find the right process by
 * a random per-client id).
 *
 * Every function that can fail returns MODICAS_OK or a negative
 * MODICAS_E_*, with a message in err for a person.
 *
 * Published as libmodicas.so.0 (pkg-config `modicas`; docs/protocol.md,
 * "Linking a host"), with libmodicas_proto inside: this header includes only
 * proto.h (and through it proto_wire.h, names.def), never a firmware header,
 * so a firmware refactor is no change of this ABI. Commands, acks and
 * telemetry are the wire structs of proto_wire.h.
 */
#ifndef MODICAS_LIBMODICAS_H
#define MODICAS_LIBMODICAS_H

#include <stddef.h>
#include <stdint.h>

#include "proto.h"

#ifdef __cplusplus
extern "C" {
#endif

enum {
    MODICAS_OK = 0,
    MODICAS_E_REFUSED = -1,     /* CMD-FAIL: the target refused; nothing changed */
    MODICAS_E_TASK = -2,        /* TSK-DONE with an error (aborted, superseded, fault) */
    MODICAS_E_USAGE = -3,       /* bad arguments to the library */
    MODICAS_E_MDL = -4,         /* the target's MDL lacks the tag / field, or is malformed */
    MODICAS_E_NOTARGET = -5,    /* no target (no MDL, or the Command topic did not match) */
    MODICAS_E_TIMEOUT = -6,     /* no acknowledgement in time */
    MODICAS_E_DDS = -7          /* Cyclone DDS failed */
};

#define MODICAS_WAIT 0x01u      /* wait until done (TSK-DONE) */
#define MODICAS_MDL_MAX 128

typedef struct {
    uint32_t domain;            /* DDS domain (default 0) */
    const char *partition;      /* NULL: "modicas" */
    uint32_t host_id;           /* 0: MODICAS_HOST_ID or hash of uid@hostname */
    double lease_s;             /* liveliness lease to offer; 0: the target's (MDL) */
    double connect_timeout_s;   /* wait for the MDL and the match (default 5) */
    int commands;               /* 1: create the Command writer (CSM) */
    const char *security;       /* NULL: no DDS Security; else a keystore directory
                                   (docs/security.md); the host id is then the
                                   identity's (host_id must be 0 or the same) */
} modicas_options;

typedef struct {
    uint16_t id;
    uint8_t cls;                /* proto_class */
    char tag[32];
    char typedef_text[PROTO_TYPEDEF_MAX];
    char reply_text[256];
    proto_layout layout;
    proto_layout reply;         /* GET: layout of the CMD-DONE data */
} modicas_mdl_entry;

typedef struct {
    proto_ack done;             /* CMD-DONE, or the CMD-FAIL */
    proto_ack task;             /* TSK-DONE (MODICAS_WAIT) */
    int got_task;
    const modicas_mdl_entry *entry;   /* the instance sent */
    double rtt_s;               /* send -> CMD-DONE/CMD-FAIL [s] */
} modicas_result;

typedef struct {
    uint16_t loop;              /* 0 TCL-ROB, 1 HPL-FTS, 2 HPL-NAV (TEL_NAV) */
    uint32_t count;             /* per loop; gaps are losses */
    uint32_t dropped;           /* dropped at the source so far */
    double host_time;           /* CLOCK_MONOTONIC when received [s] */
    const modicas_mdl_entry *entry;
    proto_values v;
} modicas_tel;

typedef struct {
    uint64_t received;
    uint64_t lost;              /* gaps in count */
    uint32_t source_dropped;    /* the latest `dropped` */
    uint32_t last_count;
} modicas_drm_stats;

typedef void (*modicas_tel_cb)(void *user, const modicas_tel *t);

typedef struct modicas_client modicas_client;

void modicas_options_default(modicas_options *o);
/* The host id these options resolve to. */
uint32_t modicas_resolve_host_id(uint32_t host_id);

int modicas_open(const modicas_options *o, modicas_client **out, char *err, size_t errlen);
void modicas_close(modicas_client *m);
uint32_t modicas_host_id(const modicas_client *m);
/* With security: the certificate subject (RFC 2253) of this host; else "". */
const char *modicas_identity(const modicas_client *m);

/* The MDL as received. */
int modicas_mdl_count(const modicas_client *m);
const modicas_mdl_entry *modicas_mdl_at(const modicas_client *m, int i);
const modicas_mdl_entry *modicas_mdl_find(const modicas_client *m, const char *tag);
const modicas_mdl_entry *modicas_mdl_find_id(const modicas_client *m, uint16_t id);
double modicas_target_period(const modicas_client *m);
double modicas_target_lease(const modicas_client *m);
const char *modicas_target_name(const modicas_client *m);

/* CSM. The result's `done`/`task` are filled as far as they came. */
int modicas_send_named(modicas_client *m, const char *tag, const proto_named *vals, int nvals,
                       unsigned flags, double timeout_s, modicas_result *res, char *err,
                       size_t errlen);
/* A wire command (e.g. from proto_text_command, proto_text.h), through
 * the compiled table's names, encoded by the received MDL. */
int modicas_send_command(modicas_client *m, const proto_command *c, unsigned flags, double timeout_s,
                         modicas_result *res, char *err, size_t errlen);
/* The same, and with MODICAS_WAIT: on_accepted(user, res) from the calling
 * thread as soon as CMD-DONE (INIT: INIT-DONE) came, before the wait for
 * TSK-DONE (res->done filled), e.g. to report "accepted" early. Not called
 * when the command was refused or timed out. (0.2) */
typedef void (*modicas_accepted_cb)(void *user, const modicas_result *res);
int modicas_send_command_cb(modicas_client *m, const proto_command *c, unsigned flags,
                            double timeout_s, modicas_accepted_cb on_accepted, void *user,
                            modicas_result *res, char *err, size_t errlen);
/* Raw bytes (tests of the target's decoder). */
int modicas_send_packet(modicas_client *m, const uint8_t *pkt, size_t len, uint8_t flags,
                        double timeout_s, modicas_result *res, char *err, size_t errlen);
/* GET: the values of a reply field by name (NULL if none). */
const double *modicas_reply_get(const modicas_result *res, const char *name, int *n);

/* DRM. reliable: 1 for recording (reliable, keep-all), 0 for live viewing
 * (best-effort, keep-last depth, default 1). */
int modicas_drm_start(modicas_client *m, int reliable, int depth, modicas_tel_cb cb, void *user,
                      char *err, size_t errlen);
/* The task loops with telemetry: 0 TCL-ROB (TEL_ROB), 1 HPL-FTS (TEL_FTS),
 * 2 HPL-NAV (TEL_NAV: one packet per new camera frame; its fields by name:
 * "seq", "frame_number", "stamp", "status", "robot_p", "robot_q",
 * "patient_p", "patient_q", "pointer_p", "pointer_q", "rms"). */
#define MODICAS_TEL_LOOPS 3

/* The latest packet of a loop: 1 if there is one. */
int modicas_drm_latest(modicas_client *m, uint16_t loop, modicas_tel *out);
void modicas_drm_get_stats(modicas_client *m, uint16_t loop, modicas_drm_stats *st);
void modicas_drm_stop(modicas_client *m);
/* Values of a telemetry field by name (NULL if none). */
const double *modicas_tel_get(const modicas_tel *t, const char *name, int *n);

const char *modicas_strerror(int rc);
double modicas_now(void);   /* CLOCK_MONOTONIC [s] */

#ifdef __cplusplus
}
#endif

#endif
