/*
 * ext_producer.h - modicas-console's external producer (thesis 4.6, Fig.
 * 4.19): the planning software's interface, XML over TCP
 * (docs/external-interface.md; the schema is proto/external.xsd).
 *
 * Contract:
 *   - One thread of its own listens on ADDR:PORT (default 127.0.0.1:5601)
 *     and serves up to max_clients connections at once (a further one gets
 *     an error reply and is closed).
 *   - A message is one line: a complete XML document without a newline,
 *     ended by "\n" ("\r\n" too). Each request is parsed (libxml2, no
 *     network, no DTD: a DOCTYPE is refused), validated against the
 *     embedded proto/external.xsd (xmlSchemaValidateDoc), turned into one
 *     command line in the scenario syntax (mm, deg) and handed to the event
 *     consumer with cev_submit (console_event.h). Its replies come back
 *     through the callback and go to the connection that asked, in the
 *     order the consumer gave them, as <reply .../> lines that validate
 *     against the same schema.
 *   - What the producer answers itself (status="error", the connection
 *     stays open): not well-formed XML, a document the schema refuses, a
 *     line longer than line_max bytes (the rest of that line is skipped),
 *     external control not granted (cev_external_granted), the consumer's
 *     queue full ("busy"), too many requests in flight.
 *   - Any bytes are safe input: nothing a client sends can crash the
 *     console, block the consumer or grow memory beyond fixed bounds
 *     (line_max per connection; the replies not yet read by a client up to
 *     EXT_OUT_MAX bytes, then that connection is closed).
 *   - Every function that can fail returns 0 or -1 with a message in err.
 */
#ifndef MODICAS_EXT_PRODUCER_H
#define MODICAS_EXT_PRODUCER_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "console_event.h"

#ifdef __cplusplus
extern "C" {
#endif

#define EXT_DEFAULT_LISTEN "127.0.0.1:5601"
#define EXT_DEFAULT_CLIENTS 8
#define EXT_DEFAULT_LINE_MAX 4096
#define EXT_MAX_CLIENTS 64
#define EXT_PENDING_MAX 256     /* requests submitted and not yet finally answered */
#define EXT_OUT_MAX (256 * 1024)

typedef struct {
    const char *listen;     /* "ADDR:PORT" (IPv4); NULL: EXT_DEFAULT_LISTEN; port 0: any free */
    int max_clients;        /* 0: EXT_DEFAULT_CLIENTS; at most EXT_MAX_CLIENTS */
    size_t line_max;        /* 0: EXT_DEFAULT_LINE_MAX; 256 .. CEV_LINE_MAX * 16 */
    FILE *log;              /* NULL: silent; else a line per connection and per refusal */
} ext_options;

typedef struct ext_producer ext_producer;

typedef struct {
    uint64_t connections;   /* accepted */
    uint64_t requests;      /* lines read (empty lines not counted) */
    uint64_t submitted;     /* handed to the consumer */
    uint64_t refused;       /* answered by the producer itself (status="error") */
    uint64_t replies;       /* reply lines queued to clients */
} ext_stats;

/* Binds, listens and starts the thread. c is the console whose consumer
 * gets the requests (passed to cev_submit / cev_external_granted only). */
int ext_producer_start(struct console *c, const ext_options *o, ext_producer **out,
                       char *err, size_t errlen);

/* The port it listens on (the one chosen when the option said 0). */
uint16_t ext_producer_port(const ext_producer *p);

void ext_producer_stats(ext_producer *p, ext_stats *s);

/* Stops the thread and closes every connection; replies that arrive later
 * are dropped. Idempotent. */
void ext_producer_stop(ext_producer *p);

/* Frees it (stopping it first). Call only once the consumer can no longer
 * call back for a request of this producer (the consumer stopped). */
void ext_producer_free(ext_producer *p);

/* The translation alone (the producer's thread uses one; tests and the fuzz
 * harness their own): the embedded schema, loaded once. */
typedef struct ext_codec ext_codec;
int ext_codec_new(ext_codec **out, char *err, size_t errlen);
void ext_codec_free(ext_codec *x);

/* One message (without its newline) to the consumer's request. 0: rq's id,
 * line and wait filled (source and client left as they are); -1: *reply is
 * the producer's own error reply (a complete line without "\n"). `kind`
 * (may be NULL) gets 'j', 't', 's' for GET joints / tcp / state, else 0.
 * One call at a time per codec. */
int ext_translate(ext_codec *x, const char *msg, size_t len, cev_request *rq, char *kind, char *reply,
                  size_t replylen);

/* A consumer's reply as the XML line (without "\n") for a request of that
 * kind; 0, or -1 if it does not fit (then an error reply is written). */
int ext_format_reply(const cev_reply *r, char kind, char *out, size_t outlen);

#ifdef __cplusplus
}
#endif

#endif
