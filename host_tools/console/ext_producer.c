/*
 * ext_producer.c - the external producer: XML over TCP to the event
 * consumer (ext_producer.h has the contract; docs/external-interface.md the
 * protocol).
 *
 * One thread polls the listening socket, an eventfd (replies queued by the
 * consumer's thread, stop) and the connections. Input is read into a
 * fixed buffer per connection (line_max); replies are appended under the
 * producer's mutex by the consumer's callback and written by this thread,
 * never blocking. A request in flight holds a ticket (a fixed pool) that
 * names its connection by slot and generation, so a reply for a connection
 * that has gone (or whose slot was reused) is dropped.
 */
#include "ext_producer.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <libxml/parser.h>
#include <libxml/tree.h>
#include <libxml/xmlerror.h>
#include <libxml/xmlschemas.h>

#include "external_xsd.h"   /* proto/external.xsd, embedded at build time (xxd -i) */

#define REPLY_MAX 2048
#define MSG_MAX 320

struct conn {
    int fd;                 /* -1: free */
    uint32_t gen;           /* cev_request.client; tickets name it */
    char *in;               /* line_max bytes */
    size_t inlen;
    int skipping;           /* the line was too long: skip to its newline */
    char *out;              /* replies not yet written (under mu) */
    size_t outlen, outoff, outcap;
    int drop;               /* close at once (2: output overflow; under mu) */
    int eof;                /* the client shut its side: close once answered */
};

struct ticket {
    ext_producer *p;
    int in_use;
    int slot;
    uint32_t gen;
    char kind;
};

struct ext_producer {
    struct console *c;
    ext_options o;
    int lfd, evfd;
    uint16_t port;
    pthread_t th;
    int started;
    atomic_int stop;
    pthread_mutex_t mu;
    int stopped;                        /* under mu: replies dropped */
    uint32_t next_gen;
    struct conn conns[EXT_MAX_CLIENTS];
    struct ticket tk[EXT_PENDING_MAX];
    ext_stats st;                       /* under mu */
    ext_codec *codec;                   /* used by the thread only */
};

struct ext_codec {
    xmlSchemaPtr schema;
    xmlSchemaValidCtxtPtr vctxt;
    char verr[MSG_MAX];                 /* the first schema error of a validation */
    char perr[MSG_MAX];                 /* the first parser error of a document */
    int perr_col;
};

static void set_err(char *err, size_t n, const char *fmt, ...)
{
    if (!err || n == 0) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, n, fmt, ap);
    va_end(ap);
}

static void logf_(ext_producer *p, const char *fmt, ...)
{
    if (!p->o.log) return;
    va_list ap;
    va_start(ap, fmt);
    fputs("modicas-console: xml: ", p->o.log);
    vfprintf(p->o.log, fmt, ap);
    fputc('\n', p->o.log);
    fflush(p->o.log);
    va_end(ap);
}

/* ---- output text ------------------------------------------------------------ */

typedef struct {
    char *b;
    size_t n, len;
    int over;
} sbuf;

static void sb_put(sbuf *s, const char *t, size_t k)
{
    if (s->over || s->len + k + 1 > s->n) {
        s->over = 1;
        return;
    }
    memcpy(s->b + s->len, t, k);
    s->len += k;
    s->b[s->len] = 0;
}

static void sb_str(sbuf *s, const char *t) { sb_put(s, t, strlen(t)); }

static void sb_fmt(sbuf *s, const char *fmt, ...)
{
    char tmp[128];
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    if (k < 0 || (size_t)k >= sizeof tmp) {
        s->over = 1;
        return;
    }
    sb_put(s, tmp, (size_t)k);
}

/* Text for an attribute or element: markup escaped, control characters and
 * bytes outside ASCII as ' ' and '?' (always valid XML in UTF-8), at most
 * max bytes of the source. */
static void sb_escaped(sbuf *s, const char *t, size_t max)
{
    for (size_t i = 0; t[i] && i < max; i++) {
        unsigned char ch = (unsigned char)t[i];
        switch (ch) {
        case '&': sb_str(s, "&amp;"); break;
        case '<': sb_str(s, "&lt;"); break;
        case '>': sb_str(s, "&gt;"); break;
        case '"': sb_str(s, "&quot;"); break;
        default:
            if (ch < 0x20 || ch == 0x7f) sb_put(s, " ", 1);
            else if (ch >= 0x80) sb_put(s, "?", 1);
            else sb_put(s, (const char *)&ch, 1);
        }
    }
}

/* A double as xs:double spells it, the shortest text that reads back to
 * the same value. */
static void fmt_double(double v, char *out, size_t n)
{
    if (isnan(v)) {
        snprintf(out, n, "NaN");
        return;
    }
    if (isinf(v)) {
        snprintf(out, n, v > 0 ? "INF" : "-INF");
        return;
    }
    for (int prec = 15; prec <= 17; prec++) {
        snprintf(out, n, "%.*g", prec, v);
        if (strtod(out, NULL) == v) return;
    }
}

/* Up to max numbers from text (blank-separated); their count, or -1 if a
 * word is not a number. */
static int read_numbers(const char *text, double *v, int max)
{
    int n = 0;
    const char *s = text;
    for (;;) {
        while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r') s++;
        if (!*s) return n;
        char *end = NULL;
        errno = 0;
        double x = strtod(s, &end);
        if (end == s || (*end && *end != ' ' && *end != '\t' && *end != '\n' && *end != '\r')) return -1;
        if (n >= max) return -1;
        v[n++] = x;
        s = end;
    }
}

static void sb_numbers(sbuf *s, const double *v, int n)
{
    char t[40];
    for (int i = 0; i < n; i++) {
        fmt_double(v[i], t, sizeof t);
        if (i) sb_put(s, " ", 1);
        sb_str(s, t);
    }
}

static const char *status_name(cev_status st)
{
    switch (st) {
    case CEV_ACCEPTED: return "accepted";
    case CEV_DONE: return "done";
    case CEV_FAILED: return "failed";
    default: return "error";
    }
}

static void error_reply(char *out, size_t n, int has_id, uint64_t id, const char *reason)
{
    sbuf s = {out, n, 0, 0};
    out[0] = 0;
    sb_str(&s, "<reply");
    if (has_id) sb_fmt(&s, " id=\"%llu\"", (unsigned long long)id);
    sb_str(&s, " status=\"error\" reason=\"");
    sb_escaped(&s, reason, MSG_MAX);
    sb_str(&s, "\"/>");
    if (s.over) snprintf(out, n, "<reply status=\"error\" reason=\"reply too long\"/>");
}

int ext_format_reply(const cev_reply *r, char kind, char *out, size_t outlen)
{
    if (!out || outlen < 64) return -1;
    sbuf s = {out, outlen, 0, 0};
    out[0] = 0;
    double v[6];
    const char *bad = NULL;
    int with_data = r->status == CEV_DONE && kind && r->data[0];
    if (with_data && (kind == 'j' || kind == 't')) {
        size_t dl = strnlen(r->data, sizeof r->data);
        char tmp[CEV_DATA_MAX + 1];
        memcpy(tmp, r->data, dl);
        tmp[dl] = 0;
        if (read_numbers(tmp, v, 6) != 6) bad = "the consumer's GET data is not six numbers";
    }
    if (bad) {
        error_reply(out, outlen, 1, r->id, bad);
        return 0;
    }
    sb_fmt(&s, "<reply id=\"%llu\" status=\"%s\"", (unsigned long long)r->id, status_name(r->status));
    if (r->status == CEV_FAILED) sb_fmt(&s, " code=\"%d\"", r->code);
    if (r->reason[0]) {
        sb_str(&s, " reason=\"");
        sb_escaped(&s, r->reason, sizeof r->reason);
        sb_str(&s, "\"");
    }
    if (!with_data) {
        sb_str(&s, "/>");
    } else if (kind == 'j') {
        sb_str(&s, "><joints unit=\"deg\">");
        sb_numbers(&s, v, 6);
        sb_str(&s, "</joints></reply>");
    } else if (kind == 't') {
        sb_str(&s, "><tcp p=\"");
        sb_numbers(&s, v, 3);
        sb_str(&s, "\" rpy=\"");
        sb_numbers(&s, v + 3, 3);
        sb_str(&s, "\"/></reply>");
    } else {
        /* the state's name: trimmed, one line */
        const char *d = r->data;
        size_t dl = strnlen(d, sizeof r->data);
        while (dl && (unsigned char)*d <= ' ') d++, dl--;
        while (dl && (unsigned char)d[dl - 1] <= ' ') dl--;
        if (dl == 0) {
            sb_str(&s, "/>");
        } else {
            sb_str(&s, "><state>");
            sb_escaped(&s, d, dl);
            sb_str(&s, "</state></reply>");
        }
    }
    if (s.over) {
        error_reply(out, outlen, 1, r->id, "reply too long");
        return -1;
    }
    return 0;
}

/* ---- the translation ------------------------------------------------------------ */

#if LIBXML_VERSION >= 21200
static void on_schema_error(void *ctx, const xmlError *e)
#else
static void on_schema_error(void *ctx, xmlErrorPtr e)
#endif
{
    ext_codec *p = ctx;
    if (p->verr[0] || !e || !e->message) return;
    snprintf(p->verr, sizeof p->verr, "%s", e->message);
}

/* The parser's errors (its structured channel: the first one is the cause;
 * the last, which xmlCtxtGetLastError keeps, is often a consequence). */
#if LIBXML_VERSION >= 21200
static void on_parse_error(void *ctx, const xmlError *e)
#else
static void on_parse_error(void *ctx, xmlErrorPtr e)
#endif
{
    xmlParserCtxtPtr pc = ctx;
    ext_codec *p = pc ? pc->_private : NULL;
    if (!p || p->perr[0] || !e || !e->message || e->level < XML_ERR_ERROR) return;
    snprintf(p->perr, sizeof p->perr, "%s", e->message);
    p->perr_col = e->int2;
}

static void chomp(char *s)
{
    size_t n = strlen(s);
    while (n && (s[n - 1] == '\n' || s[n - 1] == ' ' || s[n - 1] == '\r')) s[--n] = 0;
}

/* A request id: decimal digits that fit in 64 bits (the schema's unsignedLong
 * also allows a '+' and leading blanks, which the schema has already let
 * through when this matters). */
static int parse_id(const char *s, uint64_t *id)
{
    while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r') s++;
    if (*s == '+') s++;
    if (!(*s >= '0' && *s <= '9')) return -1;
    uint64_t v = 0;
    for (; *s >= '0' && *s <= '9'; s++) {
        unsigned d = (unsigned)(*s - '0');
        if (v > (UINT64_MAX - d) / 10) return -1;
        v = v * 10 + d;
    }
    while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r') s++;
    if (*s) return -1;
    *id = v;
    return 0;
}

static char *prop(xmlNodePtr n, const char *name)
{
    return (char *)xmlGetProp(n, (const xmlChar *)name);
}

static int prop_bool(xmlNodePtr n, const char *name)
{
    char *v = prop(n, name);
    if (!v) return 0;
    const char *t = v;
    while (*t == ' ' || *t == '\t' || *t == '\n' || *t == '\r') t++;
    int on = strncmp(t, "true", 4) == 0 || t[0] == '1';
    xmlFree(v);
    return on;
}

/* The numbers of an attribute (the schema checked the count) appended to
 * the line. */
static int put_numbers(sbuf *s, xmlNodePtr n, const char *name, int count)
{
    char *v = prop(n, name);
    if (!v) return -1;
    double x[6];
    int k = read_numbers(v, x, 6);
    xmlFree(v);
    if (k != count) return -1;
    sb_put(s, " ", 1);
    sb_numbers(s, x, k);
    return 0;
}

int ext_codec_new(ext_codec **out, char *err, size_t errlen)
{
    *out = NULL;
    ext_codec *x = calloc(1, sizeof *x);
    if (!x) {
        set_err(err, errlen, "xml: out of memory");
        return -1;
    }
    xmlInitParser();
    xmlSchemaParserCtxtPtr pc =
        xmlSchemaNewMemParserCtxt((const char *)proto_external_xsd, (int)proto_external_xsd_len);
    if (pc) {
        xmlSchemaSetParserStructuredErrors(pc, on_schema_error, x);
        x->schema = xmlSchemaParse(pc);
        xmlSchemaFreeParserCtxt(pc);
    }
    if (!x->schema || !(x->vctxt = xmlSchemaNewValidCtxt(x->schema))) {
        set_err(err, errlen, "xml: the embedded schema (proto/external.xsd) does not load: %s", x->verr);
        ext_codec_free(x);
        return -1;
    }
    xmlSchemaSetValidStructuredErrors(x->vctxt, on_schema_error, x);
    *out = x;
    return 0;
}

void ext_codec_free(ext_codec *x)
{
    if (!x) return;
    if (x->vctxt) xmlSchemaFreeValidCtxt(x->vctxt);
    if (x->schema) xmlSchemaFree(x->schema);
    free(x);
}

int ext_translate(ext_codec *p, const char *msg, size_t len, cev_request *rq, char *kind, char *reply,
                  size_t replylen)
{
    int has_id = 0;
    uint64_t id = 0;
    char why[MSG_MAX + 64] = "";
    xmlParserCtxtPtr ctxt = NULL;
    xmlDocPtr doc = NULL;
    if (kind) *kind = 0;

    if (len > INT32_MAX) {
        snprintf(why, sizeof why, "line too long");
        goto fail;
    }
    /* No DTDs: nothing to expand, nothing to fetch. */
    for (size_t i = 0; i + 9 <= len; i++)
        if (msg[i] == '<' && memcmp(msg + i, "<!DOCTYPE", 9) == 0) {
            snprintf(why, sizeof why, "not allowed: a DOCTYPE (the interface takes no DTD)");
            goto fail;
        }
    ctxt = xmlNewParserCtxt();
    if (!ctxt) {
        snprintf(why, sizeof why, "out of memory");
        goto fail;
    }
    ctxt->_private = p;
    ctxt->sax->serror = on_parse_error;
    p->perr[0] = 0;
    p->perr_col = 0;
    doc = xmlCtxtReadMemory(ctxt, msg, (int)len, NULL, NULL,
                            XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING);
    if (!doc || !ctxt->wellFormed) {
        const xmlError *e = xmlCtxtGetLastError(ctxt);
        char m[MSG_MAX] = "unknown error";
        int col = 0;
        if (p->perr[0]) {
            snprintf(m, sizeof m, "%s", p->perr);
            col = p->perr_col;
        } else if (e && e->message) {
            snprintf(m, sizeof m, "%s", e->message);
            col = e->int2;
        }
        chomp(m);
        if (col > 0) snprintf(why, sizeof why, "not well-formed: %s (column %d)", m, col);
        else snprintf(why, sizeof why, "not well-formed: %s", m);
        goto fail;
    }
    if (doc->intSubset || doc->extSubset) {
        snprintf(why, sizeof why, "not allowed: a DOCTYPE (the interface takes no DTD)");
        goto fail;
    }
    xmlNodePtr root = xmlDocGetRootElement(doc);
    if (!root || !root->name || strcmp((const char *)root->name, "request") != 0) {
        snprintf(why, sizeof why, "invalid: the document must be a <request>, not <%.64s>",
                 root && root->name ? (const char *)root->name : "");
        goto fail;
    }
    char *idv = prop(root, "id");
    if (idv) {
        has_id = parse_id(idv, &id) == 0;
        xmlFree(idv);
    }
    if (root->ns) {
        snprintf(why, sizeof why, "invalid: <request> takes no namespace");
        goto fail;
    }
    p->verr[0] = 0;
    int vr = xmlSchemaValidateDoc(p->vctxt, doc);
    if (vr != 0) {
        char m[MSG_MAX];
        snprintf(m, sizeof m, "%s", p->verr[0] ? p->verr : "the schema refuses it");
        chomp(m);
        snprintf(why, sizeof why, "invalid: %s", m);
        goto fail;
    }
    if (!has_id) {  /* the schema requires it: cannot happen */
        snprintf(why, sizeof why, "invalid: no id");
        goto fail;
    }
    xmlNodePtr cmd = root->children;
    while (cmd && cmd->type != XML_ELEMENT_NODE) cmd = cmd->next;
    if (!cmd) {
        snprintf(why, sizeof why, "invalid: no command");
        goto fail;
    }
    const char *name = (const char *)cmd->name;
    sbuf s = {rq->line, sizeof rq->line, 0, 0};
    rq->line[0] = 0;
    rq->wait = 0;
    int bad = 0;
    if (strcmp(name, "ptp") == 0) {
        sb_str(&s, "PTP");
        bad = put_numbers(&s, cmd, "q", 6);
        rq->wait = (uint8_t)prop_bool(cmd, "wait");
    } else if (strcmp(name, "lin") == 0) {
        sb_str(&s, "LIN");
        bad = put_numbers(&s, cmd, "p", 3) || put_numbers(&s, cmd, "rpy", 3);
        rq->wait = (uint8_t)prop_bool(cmd, "wait");
    } else if (strcmp(name, "gvf") == 0) {
        char *spec = prop(cmd, "spec");
        if (!spec) {
            bad = 1;
        } else {
            const char *t = spec;
            while (*t == ' ') t++;
            /* the word `wait` would set the command's own wait flag: the
             * request's attribute is the one way to ask for it */
            for (const char *w = t; *w;) {
                while (*w == ' ' || *w == '\t') w++;
                size_t k = strcspn(w, " \t");
                if (k == 4 && strncasecmp(w, "wait", 4) == 0) bad = 2;
                w += k;
            }
            sb_str(&s, "GVF ");
            sb_str(&s, t);
            for (char *c = rq->line; *c; c++)  /* one line: the schema allows no control character */
                if ((unsigned char)*c < 0x20) *c = ' ';
            xmlFree(spec);
        }
        rq->wait = (uint8_t)prop_bool(cmd, "wait");
    } else if (strcmp(name, "get") == 0) {
        char *w = prop(cmd, "what");
        const char *t = w ? w : "";
        while (*t == ' ') t++;
        if (strncmp(t, "joints", 6) == 0) {
            sb_str(&s, "GET joints");
            if (kind) *kind = 'j';
        } else if (strncmp(t, "tcp", 3) == 0) {
            sb_str(&s, "GET tcp");
            if (kind) *kind = 't';
        } else if (strncmp(t, "state", 5) == 0) {
            sb_str(&s, "GET state");
            if (kind) *kind = 's';
        } else {
            bad = 1;
        }
        if (w) xmlFree(w);
    } else if (strcmp(name, "stop") == 0) {
        sb_str(&s, "STOP");
    } else {
        bad = 1;
    }
    if (bad || s.over) {
        snprintf(why, sizeof why, "%s",
                 s.over     ? "invalid: the command is too long"
                 : bad == 2 ? "invalid: spec: no word 'wait' (the attribute wait=\"true\" asks for it)"
                            : "invalid: unknown command");
        goto fail;
    }
    rq->id = id;
    xmlFreeDoc(doc);
    xmlFreeParserCtxt(ctxt);
    return 0;

fail:
    if (doc) xmlFreeDoc(doc);
    if (ctxt) xmlFreeParserCtxt(ctxt);
    error_reply(reply, replylen, has_id, id, why);
    return -1;
}

/* ---- connections ------------------------------------------------------------------ */

/* Under mu. */
static void queue_line(ext_producer *p, struct conn *c, const char *line)
{
    if (c->fd < 0 || c->drop) return;
    size_t k = strlen(line);
    if (c->outoff > 0 && c->outoff == c->outlen) c->outoff = c->outlen = 0;
    if (c->outlen + k + 1 > c->outcap) {
        if (c->outoff > 0) {
            memmove(c->out, c->out + c->outoff, c->outlen - c->outoff);
            c->outlen -= c->outoff;
            c->outoff = 0;
        }
        if (c->outlen + k + 1 > c->outcap) {
            size_t cap = c->outcap ? c->outcap : 4096;
            while (cap < c->outlen + k + 1) cap *= 2;
            if (cap > EXT_OUT_MAX) {
                c->drop = 2;    /* the client does not read its replies */
                return;
            }
            char *o = realloc(c->out, cap);
            if (!o) {
                c->drop = 1;
                return;
            }
            c->out = o;
            c->outcap = cap;
        }
    }
    memcpy(c->out + c->outlen, line, k);
    c->out[c->outlen + k] = '\n';
    c->outlen += k + 1;
    p->st.replies++;
}

static void wake(ext_producer *p)
{
    uint64_t one = 1;
    ssize_t r = write(p->evfd, &one, sizeof one);
    (void)r;
}

static void on_reply(void *ctx, const cev_reply *r)
{
    struct ticket *t = ctx;
    ext_producer *p = t->p;
    char line[REPLY_MAX];
    ext_format_reply(r, t->kind, line, sizeof line);
    pthread_mutex_lock(&p->mu);
    if (t->in_use) {
        struct conn *c = &p->conns[t->slot];
        if (!p->stopped && c->fd >= 0 && c->gen == t->gen) queue_line(p, c, line);
        if (r->status != CEV_ACCEPTED) t->in_use = 0;
    }
    pthread_mutex_unlock(&p->mu);
    wake(p);
}

static void refuse(ext_producer *p, struct conn *c, const char *line)
{
    pthread_mutex_lock(&p->mu);
    p->st.refused++;
    queue_line(p, c, line);
    pthread_mutex_unlock(&p->mu);
}

static void handle_line(ext_producer *p, int slot, char *msg, size_t len)
{
    struct conn *c = &p->conns[slot];
    while (len && (msg[len - 1] == '\r' || msg[len - 1] == ' ' || msg[len - 1] == '\t')) len--;
    size_t a = 0;
    while (a < len && (msg[a] == ' ' || msg[a] == '\t')) a++;
    if (a == len) return;
    pthread_mutex_lock(&p->mu);
    p->st.requests++;
    pthread_mutex_unlock(&p->mu);

    cev_request rq;
    memset(&rq, 0, sizeof rq);
    char kind = 0;
    char reply[REPLY_MAX];
    if (ext_translate(p->codec, msg + a, len - a, &rq, &kind, reply, sizeof reply) != 0) {
        logf_(p, "client %u: %s", c->gen, reply);
        refuse(p, c, reply);
        return;
    }
    if (!cev_external_granted(p->c)) {
        error_reply(reply, sizeof reply, 1, rq.id,
                    "external control not granted (the console's switch, or --allow-external)");
        refuse(p, c, reply);
        return;
    }
    rq.source = CEV_SRC_EXTERNAL;
    rq.client = c->gen;
    struct ticket *t = NULL;
    pthread_mutex_lock(&p->mu);
    for (int i = 0; i < EXT_PENDING_MAX; i++)
        if (!p->tk[i].in_use) {
            t = &p->tk[i];
            t->in_use = 1;
            t->slot = slot;
            t->gen = c->gen;
            t->kind = kind;
            break;
        }
    pthread_mutex_unlock(&p->mu);
    if (!t) {
        error_reply(reply, sizeof reply, 1, rq.id, "busy: too many requests in flight");
        refuse(p, c, reply);
        return;
    }
    if (cev_submit(p->c, &rq, on_reply, t) != 0) {
        pthread_mutex_lock(&p->mu);
        t->in_use = 0;
        pthread_mutex_unlock(&p->mu);
        error_reply(reply, sizeof reply, 1, rq.id, "busy: the console's queue is full");
        refuse(p, c, reply);
        return;
    }
    pthread_mutex_lock(&p->mu);
    p->st.submitted++;
    pthread_mutex_unlock(&p->mu);
}

static void conn_close(ext_producer *p, int slot)
{
    struct conn *c = &p->conns[slot];
    pthread_mutex_lock(&p->mu);
    if (c->fd >= 0) {
        if (c->drop == 2) logf_(p, "client %u: closed: more than %d bytes of replies not read", c->gen, EXT_OUT_MAX);
        else logf_(p, "client %u: closed", c->gen);
        close(c->fd);
    }
    c->fd = -1;
    c->drop = 0;
    c->eof = 0;
    c->outlen = c->outoff = 0;
    c->inlen = 0;
    c->skipping = 0;
    pthread_mutex_unlock(&p->mu);
}

/* Under mu: requests of this connection still waiting for their final reply. */
static int in_flight(const ext_producer *p, int slot)
{
    int n = 0;
    for (int i = 0; i < EXT_PENDING_MAX; i++)
        if (p->tk[i].in_use && p->tk[i].slot == slot && p->tk[i].gen == p->conns[slot].gen) n++;
    return n;
}

/* 0, or -1: the connection is to be closed. */
static int conn_read(ext_producer *p, int slot)
{
    struct conn *c = &p->conns[slot];
    char buf[4096];
    for (int rounds = 0; rounds < 16; rounds++) {
        ssize_t n = recv(c->fd, buf, sizeof buf, MSG_DONTWAIT);
        if (n == 0) {
            c->eof = 1;     /* answer what is in flight, then close */
            if (c->inlen && !c->skipping) handle_line(p, slot, c->in, c->inlen);  /* a last line without \n */
            c->inlen = 0;
            return 0;
        }
        if (n < 0) return (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) ? 0 : -1;
        for (ssize_t i = 0; i < n; i++) {
            char ch = buf[i];
            if (ch == '\n') {
                if (!c->skipping) handle_line(p, slot, c->in, c->inlen);
                c->skipping = 0;
                c->inlen = 0;
                continue;
            }
            if (c->skipping) continue;
            if (c->inlen >= p->o.line_max) {
                char reply[REPLY_MAX], why[96];
                snprintf(why, sizeof why, "line too long: more than %zu bytes", p->o.line_max);
                error_reply(reply, sizeof reply, 0, 0, why);
                refuse(p, c, reply);
                c->skipping = 1;
                c->inlen = 0;
                continue;
            }
            c->in[c->inlen++] = ch;
        }
        if ((size_t)n < sizeof buf) return 0;
    }
    return 0;
}

/* Under mu; 0, or -1: close. */
static int conn_flush(struct conn *c)
{
    while (c->outoff < c->outlen) {
        ssize_t n = send(c->fd, c->out + c->outoff, c->outlen - c->outoff, MSG_DONTWAIT | MSG_NOSIGNAL);
        if (n < 0) return (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) ? 0 : -1;
        c->outoff += (size_t)n;
    }
    c->outoff = c->outlen = 0;
    return 0;
}

static void do_accept(ext_producer *p)
{
    for (;;) {
        struct sockaddr_in a;
        socklen_t al = sizeof a;
        int fd = accept4(p->lfd, (struct sockaddr *)&a, &al, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd < 0) return;
        int slot = -1;
        for (int i = 0; i < p->o.max_clients; i++)
            if (p->conns[i].fd < 0) {
                slot = i;
                break;
            }
        if (slot < 0) {
            static const char msg[] = "<reply status=\"error\" reason=\"too many connections\"/>\n";
            ssize_t r = send(fd, msg, sizeof msg - 1, MSG_DONTWAIT | MSG_NOSIGNAL);
            (void)r;
            close(fd);
            pthread_mutex_lock(&p->mu);
            p->st.refused++;
            pthread_mutex_unlock(&p->mu);
            logf_(p, "connection refused: %d clients already", p->o.max_clients);
            continue;
        }
        /* a small kernel buffer: a client that stops reading is noticed
         * after EXT_OUT_MAX plus this, not after megabytes */
        int sndbuf = 64 * 1024;
        setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
        struct conn *c = &p->conns[slot];
        if (!c->in) c->in = malloc(p->o.line_max + 1);
        if (!c->in) {
            close(fd);
            continue;
        }
        pthread_mutex_lock(&p->mu);
        c->fd = fd;
        c->gen = ++p->next_gen;
        if (c->gen == 0) c->gen = ++p->next_gen;
        c->inlen = 0;
        c->skipping = 0;
        c->outlen = c->outoff = 0;
        c->drop = 0;
        c->eof = 0;
        p->st.connections++;
        pthread_mutex_unlock(&p->mu);
        char ip[INET_ADDRSTRLEN] = "?";
        inet_ntop(AF_INET, &a.sin_addr, ip, sizeof ip);
        logf_(p, "client %u: connected from %s:%u", c->gen, ip, (unsigned)ntohs(a.sin_port));
    }
}

static void *run(void *arg)
{
    ext_producer *p = arg;
    struct pollfd pf[EXT_MAX_CLIENTS + 2];
    int slot_of[EXT_MAX_CLIENTS + 2];
    while (!atomic_load(&p->stop)) {
        int n = 0;
        pf[n] = (struct pollfd){.fd = p->lfd, .events = POLLIN};
        slot_of[n++] = -1;
        pf[n] = (struct pollfd){.fd = p->evfd, .events = POLLIN};
        slot_of[n++] = -1;
        pthread_mutex_lock(&p->mu);
        for (int i = 0; i < p->o.max_clients; i++) {
            struct conn *c = &p->conns[i];
            if (c->fd < 0) continue;
            short ev = c->eof ? 0 : POLLIN;
            if (c->outlen > c->outoff) ev |= POLLOUT;
            pf[n] = (struct pollfd){.fd = c->fd, .events = ev};
            slot_of[n++] = i;
        }
        pthread_mutex_unlock(&p->mu);
        int r = poll(pf, (nfds_t)n, 250);
        if (r < 0 && errno != EINTR) break;
        if (atomic_load(&p->stop)) break;
        if (pf[1].revents & POLLIN) {
            uint64_t v;
            ssize_t k = read(p->evfd, &v, sizeof v);
            (void)k;
        }
        if (pf[0].revents & POLLIN) do_accept(p);
        for (int k = 2; k < n; k++) {
            int i = slot_of[k];
            struct conn *c = &p->conns[i];
            if (c->fd != pf[k].fd) continue;
            int close_it = 0;
            if (c->eof && (pf[k].revents & (POLLHUP | POLLERR))) close_it = 1;  /* gone altogether */
            else if (pf[k].revents & (POLLIN | POLLHUP | POLLERR)) close_it = conn_read(p, i) != 0;
            if (!close_it) {
                pthread_mutex_lock(&p->mu);
                close_it = c->drop || conn_flush(c) != 0;
                pthread_mutex_unlock(&p->mu);
            }
            if (close_it) conn_close(p, i);
        }
        /* replies queued meanwhile for connections not polled for output */
        pthread_mutex_lock(&p->mu);
        for (int i = 0; i < p->o.max_clients; i++) {
            struct conn *c = &p->conns[i];
            if (c->fd >= 0 && !c->drop && c->outlen > c->outoff && conn_flush(c) != 0) c->drop = 1;
            if (c->fd >= 0 && c->eof && c->outlen == c->outoff && in_flight(p, i) == 0) c->drop = 1;
        }
        pthread_mutex_unlock(&p->mu);
        for (int i = 0; i < p->o.max_clients; i++)
            if (p->conns[i].fd >= 0 && p->conns[i].drop) conn_close(p, i);
    }
    return NULL;
}

/* ---- start / stop ------------------------------------------------------------------ */

static int parse_listen(const char *s, struct sockaddr_in *a, char *err, size_t errlen)
{
    char host[64];
    const char *colon = strrchr(s, ':');
    if (!colon || (size_t)(colon - s) >= sizeof host || colon == s) {
        set_err(err, errlen, "--xml %s: expected ADDR:PORT", s);
        return -1;
    }
    memcpy(host, s, (size_t)(colon - s));
    host[colon - s] = 0;
    char *end = NULL;
    long port = strtol(colon + 1, &end, 10);
    if (!colon[1] || *end || port < 0 || port > 65535) {
        set_err(err, errlen, "--xml %s: the port must be 0..65535", s);
        return -1;
    }
    memset(a, 0, sizeof *a);
    a->sin_family = AF_INET;
    a->sin_port = htons((uint16_t)port);
    if (inet_pton(AF_INET, host, &a->sin_addr) != 1) {
        set_err(err, errlen, "--xml %s: '%s' is not an IPv4 address", s, host);
        return -1;
    }
    return 0;
}

int ext_producer_start(struct console *c, const ext_options *o, ext_producer **out, char *err, size_t errlen)
{
    *out = NULL;
    ext_options opt = o ? *o : (ext_options){0};
    if (!opt.listen) opt.listen = EXT_DEFAULT_LISTEN;
    if (opt.max_clients == 0) opt.max_clients = EXT_DEFAULT_CLIENTS;
    if (opt.line_max == 0) opt.line_max = EXT_DEFAULT_LINE_MAX;
    if (opt.max_clients < 1 || opt.max_clients > EXT_MAX_CLIENTS) {
        set_err(err, errlen, "xml: max_clients must be 1..%d", EXT_MAX_CLIENTS);
        return -1;
    }
    if (opt.line_max < 256 || opt.line_max > (size_t)CEV_LINE_MAX * 16) {
        set_err(err, errlen, "xml: line_max must be 256..%d", CEV_LINE_MAX * 16);
        return -1;
    }
    struct sockaddr_in addr;
    if (parse_listen(opt.listen, &addr, err, errlen) != 0) return -1;

    ext_producer *p = calloc(1, sizeof *p);
    if (!p) {
        set_err(err, errlen, "xml: out of memory");
        return -1;
    }
    p->c = c;
    p->o = opt;
    p->lfd = p->evfd = -1;
    for (int i = 0; i < EXT_MAX_CLIENTS; i++) p->conns[i].fd = -1;
    for (int i = 0; i < EXT_PENDING_MAX; i++) p->tk[i].p = p;
    pthread_mutex_init(&p->mu, NULL);

if (ext_codec_new(&p->codec, err, errlen) != 0) {
        ext_producer_free(p);
        return -1;
    }

    p->lfd = socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    int one = 1;
    if (p->lfd < 0 || setsockopt(p->lfd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0 ||
        bind(p->lfd, (struct sockaddr *)&addr, sizeof addr) != 0 || listen(p->lfd, 16) != 0) {
        set_err(err, errlen, "xml: cannot listen on %s: %s", opt.listen, strerror(errno));
        ext_producer_free(p);
        return -1;
    }
    socklen_t al = sizeof addr;
    getsockname(p->lfd, (struct sockaddr *)&addr, &al);
    p->port = ntohs(addr.sin_port);
    p->evfd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (p->evfd < 0) {
        set_err(err, errlen, "xml: eventfd: %s", strerror(errno));
        ext_producer_free(p);
        return -1;
    }
    if (pthread_create(&p->th, NULL, run, p) != 0) {
        set_err(err, errlen, "xml: cannot start its thread");
        ext_producer_free(p);
        return -1;
    }
    p->started = 1;
    *out = p;
    return 0;
}

uint16_t ext_producer_port(const ext_producer *p) { return p ? p->port : 0; }

void ext_producer_stats(ext_producer *p, ext_stats *s)
{
    pthread_mutex_lock(&p->mu);
    *s = p->st;
    pthread_mutex_unlock(&p->mu);
}

void ext_producer_stop(ext_producer *p)
{
    if (!p) return;
    atomic_store(&p->stop, 1);
    if (p->started) {
        if (p->evfd >= 0) wake(p);
        pthread_join(p->th, NULL);
        p->started = 0;
    }
    pthread_mutex_lock(&p->mu);
    p->stopped = 1;
    for (int i = 0; i < EXT_MAX_CLIENTS; i++)
        if (p->conns[i].fd >= 0) {
            close(p->conns[i].fd);
            p->conns[i].fd = -1;
        }
    if (p->lfd >= 0) close(p->lfd);
    p->lfd = -1;
    pthread_mutex_unlock(&p->mu);
}

void ext_producer_free(ext_producer *p)
{
    if (!p) return;
    ext_producer_stop(p);
    if (p->evfd >= 0) close(p->evfd);
    for (int i = 0; i < EXT_MAX_CLIENTS; i++) {
        free(p->conns[i].in);
        free(p->conns[i].out);
    }
    ext_codec_free(p->codec);
    pthread_mutex_destroy(&p->mu);
    free(p);
}
