/*
 * console_event.h - the event consumer's interface in modicas-console (thesis
 * 4.6, Fig. 4.19): the one place where events from any producer (the GUI
 * producer: browsers over a WebSocket; the external producer: the planning
 * software over XML/TCP) become commands to the target or application tasks.
 *
 * A producer hands over a request whose body is one command in the scenario
 * syntax of docs/scenario.md (mm, deg), without the WHEN column and without
 * the trailing `wait`: e.g. "PTP 0 30 90 0 60 0", "LIN 620 0 330 180 0 -90",
 * "GVF cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2", "GET joints",
 * "STOP". The consumer checks who may command (control held by this browser;
 * external control granted), parses with proto_text_command(), sends through
 * libmodicas, and answers through the producer's callback:
 *
 *   CEV_ACCEPTED  the target acknowledged the command (CMD-DONE; for a task:
 *                 it started). Always first for a task with wait set.
 *   CEV_DONE      finished: the command (wait unset) or the task (wait set,
 *                 TSK-DONE). `data` holds a GET's values (numbers separated by
 *                 spaces, mm/deg at this edge, or the state's name).
 *   CEV_FAILED    refused or failed: `code` is the protocol's error code
 *                 (proto/names.def), `reason` the target's or the consumer's
 *                 reason in words.
 *   CEV_ERROR     the request itself is unusable (parse error, no control):
 *                 `reason` says why; code 0.
 *
 * Threading: cev_submit may be called from any producer thread; it never
 * blocks on the target (the wait happens in the consumer's own thread), and
 * the callback may run on the consumer's thread. The callback must not call
 * cev_submit recursively.
 */
#ifndef MODICAS_CONSOLE_EVENT_H
#define MODICAS_CONSOLE_EVENT_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CEV_LINE_MAX 1024
#define CEV_REASON_MAX 256
#define CEV_DATA_MAX 512

typedef enum {
    CEV_SRC_GUI = 0,        /* a browser (client = its WebSocket connection id) */
    CEV_SRC_EXTERNAL = 1    /* the planning software (client = its TCP connection id) */
} cev_source;

typedef enum {
    CEV_ACCEPTED = 0,
    CEV_DONE = 1,
    CEV_FAILED = 2,
    CEV_ERROR = 3
} cev_status;

typedef struct {
    cev_source source;
    uint32_t client;
    uint64_t id;                    /* the producer's request id, echoed in every reply */
    char line[CEV_LINE_MAX];        /* one command, scenario syntax (see above) */
    uint8_t wait;                   /* 1: reply CEV_DONE when the task ends (TSK-DONE) */
} cev_request;

typedef struct {
    uint64_t id;
    cev_status status;
    int code;                       /* protocol error code for CEV_FAILED, else 0 */
    char reason[CEV_REASON_MAX];
    char data[CEV_DATA_MAX];
} cev_reply;

typedef void (*cev_reply_fn)(void *ctx, const cev_reply *r);

struct console;

/* Queues the request; 0, or -1 if the consumer's queue is full (the
 * producer answers CEV_ERROR "busy" itself). */
int cev_submit(struct console *c, const cev_request *rq, cev_reply_fn fn, void *ctx);

/* Whether the planning software may command now (--allow-external, or the
 * switch on the page). Producers may use it to refuse early; the consumer
 * checks it again. */
int cev_external_granted(const struct console *c);

#ifdef __cplusplus
}
#endif

#endif
