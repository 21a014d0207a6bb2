/*
 * ndi.c - the `ndi` HAL instance (see ndi.h; the protocol: docs/ndi.md).
 *
 * State: one static data block (the Zephyr "data" of hal.h). Two threads
 * touch it: the reader thread (socket, parser, seqlock writer, counters)
 * and the cycle (nav_read: seqlock reader, read_seq). open/close run in the
 * caller's thread while the reader thread is not running (before it is
 * started, after it is joined); the counters are atomics so that
 * ndi_hal_stats may be called at any time.
 */
#include "ndi.h"

#include <errno.h>
#include <math.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "hal_registry.h"
#include "ndi_bx.h"

#define NDI_REPLY_TIMEOUT_MS 2000   /* start-up commands */
#define NDI_BX_TIMEOUT_MS 1000      /* a BX reply */
#define NDI_RECONNECT_MS 250
#define NDI_TOOL_MAX 65536          /* largest tool definition file [bytes] */
#define NDI_FRAME_WORDS ((sizeof(hal_nav_frame) + 7) / 8)

typedef struct {
    /* configuration (open) */
    char host[128];
    char port[16];
    uint8_t *tool[HAL_NAV_MAX_BODIES];
    size_t tool_len[HAL_NAV_MAX_BODIES];
    int n_bodies;                   /* highest loaded index + 1 */
    double poll_period;             /* [s] between BX requests */
    uint64_t t0_ns;                 /* CLOCK_MONOTONIC at open */

    /* the reader thread's */
    int fd;
    uint8_t rbuf[4096];
    size_t rlen;
    uint16_t handle_of[HAL_NAV_MAX_BODIES]; /* 0: not loaded */
    uint32_t last_frame_number;
    int have_frame;
    pthread_t thread;
    int thread_running;
    atomic_int stop;

    /* the seqlock: odd while the thread writes */
    atomic_uint seq;
    _Atomic uint64_t words[NDI_FRAME_WORDS];
    uint32_t published;             /* frames published (thread) */
    uint32_t read_seq;              /* the cycle's: last seq handed out */

    /* counters */
    atomic_uint_fast64_t frames, bx_replies, crc_errors, malformed, error_replies, timeouts,
        connects, disconnects;
    atomic_int last_error, connected;
    pthread_mutex_t text_lock;      /* last_error_text only (never the cycle) */
    char last_error_text[128];
    int opened;
} ndi_data;

static ndi_data ndi_state = { .fd = -1, .text_lock = PTHREAD_MUTEX_INITIALIZER };

static uint64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static void set_error(ndi_data *d, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void set_error(ndi_data *d, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    pthread_mutex_lock(&d->text_lock);
    vsnprintf(d->last_error_text, sizeof(d->last_error_text), fmt, ap);
    pthread_mutex_unlock(&d->text_lock);
    va_end(ap);
}

/* ---- the link ---------------------------------------------------------------------- */

static void link_close(ndi_data *d)
{
    if (d->fd >= 0)
        close(d->fd);
    d->fd = -1;
    d->rlen = 0;
    atomic_store(&d->connected, 0);
}

static int link_connect(ndi_data *d)
{
    struct addrinfo hints, *res = NULL;
    memset(&hints, 0, sizeof(hints));
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    int gai = getaddrinfo(d->host, d->port, &hints, &res);
    if (gai != 0) {
        set_error(d, "%s:%s: %s", d->host, d->port, gai_strerror(gai));
        return -1;
    }
    int fd = -1;
    for (struct addrinfo *a = res; a; a = a->ai_next) {
        fd = socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
        if (fd < 0)
            continue;
        if (connect(fd, a->ai_addr, a->ai_addrlen) == 0)
            break;
        close(fd);
        fd = -1;
    }
    int err = errno;
    freeaddrinfo(res);
    if (fd < 0) {
        set_error(d, "connect to %s:%s: %s", d->host, d->port, strerror(err));
        return -1;
    }
    int one = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
    d->fd = fd;
    d->rlen = 0;
    return 0;
}

static int send_all(ndi_data *d, const char *buf, size_t n)
{
    while (n > 0) {
        ssize_t w = send(d->fd, buf, n, MSG_NOSIGNAL);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            set_error(d, "send: %s", strerror(errno));
            return -1;
        }
        buf += w;
        n -= (size_t)w;
    }
    return 0;
}

/* Reads more bytes into rbuf within the deadline. 0, or -1 (closed, error,
 * timeout: *timed_out set). */
static int fill(ndi_data *d, uint64_t deadline_ns, int *timed_out)
{
    if (d->rlen >= sizeof(d->rbuf)) {
        set_error(d, "reply longer than %zu bytes", sizeof(d->rbuf));
        return -1;
    }
    for (;;) {
        uint64_t now = mono_ns();
        if (now >= deadline_ns) {
            *timed_out = 1;
            set_error(d, "no reply from the tracker");
            return -1;
        }
        struct pollfd p = { .fd = d->fd, .events = POLLIN };
        int pr = poll(&p, 1, (int)((deadline_ns - now) / 1000000u) + 1);
        if (pr < 0 && errno == EINTR)
            continue;
        if (pr < 0)
            return -1;
        if (pr == 0)
            continue;
        ssize_t r = recv(d->fd, d->rbuf + d->rlen, sizeof(d->rbuf) - d->rlen, 0);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0) {
            set_error(d, "the tracker closed the connection");
            return -1;
        }
        d->rlen += (size_t)r;
        return 0;
    }
}

static void consume(ndi_data *d, size_t n)
{
    memmove(d->rbuf, d->rbuf + n, d->rlen - n);
    d->rlen -= n;
}

enum { R_ASCII = 1, R_BX = 2, R_BAD = 3 };

/* Reads one reply: an ASCII line (payload copied to line, NUL-terminated,
 * CRC checked) or a BX reply (bytes copied to bx). R_ASCII, R_BX, R_BAD (a
 * reply that was counted and dropped: CRC error, malformed; the stream is
 * resynchronised), or -1 (link lost or timeout). */
static int read_reply(ndi_data *d, int timeout_ms, char *line, size_t line_cap, uint8_t *bx,
                      size_t *bx_len)
{
    uint64_t deadline = mono_ns() + (uint64_t)timeout_ms * 1000000u;
    int timed_out = 0;
    for (;;) {
        if (d->rlen > 0 && d->rbuf[0] == (NDI_BX_MAGIC & 0xFF)) {
            if (d->rlen >= 2 && d->rbuf[1] != (NDI_BX_MAGIC >> 8))
                goto ascii;
            size_t total = 0;
            int rc = ndi_bx_size(d->rbuf, d->rlen, &total);
            if (rc == NDI_OK && d->rlen >= total) {
                memcpy(bx, d->rbuf, total);
                *bx_len = total;
                consume(d, total);
                return R_BX;
            }
            if (rc != NDI_OK && rc != NDI_E_SHORT) {
                /* a broken header: the length cannot be trusted, drop what came */
                if (rc == NDI_E_HDR_CRC)
                    atomic_fetch_add(&d->crc_errors, 1);
                else
                    atomic_fetch_add(&d->malformed, 1);
                set_error(d, "BX reply dropped: %s", ndi_strstatus(rc));
                d->rlen = 0;
                return R_BAD;
            }
        } else if (d->rlen > 0) {
        ascii:;
            uint8_t *cr = memchr(d->rbuf, '\r', d->rlen);
            if (cr) {
                size_t n = (size_t)(cr - d->rbuf);
                size_t plen = 0;
                int rc = ndi_reply_check((const char *)d->rbuf, n, &plen);
                if (rc != NDI_OK || plen + 1 > line_cap) {
                    if (rc == NDI_E_BODY_CRC)
                        atomic_fetch_add(&d->crc_errors, 1);
                    else
                        atomic_fetch_add(&d->malformed, 1);
                    set_error(d, "reply dropped: %s", ndi_strstatus(rc == NDI_OK ? NDI_E_SPACE : rc));
                    consume(d, n + 1);
                    return R_BAD;
                }
                memcpy(line, d->rbuf, plen);
                line[plen] = '\0';
                consume(d, n + 1);
                return R_ASCII;
            }
        }
        if (fill(d, deadline, &timed_out) != 0) {
            if (timed_out)
                atomic_fetch_add(&d->timeouts, 1);
            return -1;
        }
    }
}

/* Sends a command and reads its ASCII reply into payload. 0 (payload set),
 * -1 (failure, reason set). An ERROR reply is counted and fails. */
static int command(ndi_data *d, const char *name, const char *args, char *payload, size_t cap)
{
    char cmd[NDI_LINE_MAX];
    size_t n = ndi_cmd_format(cmd, sizeof(cmd), name, args);
    if (n == 0) {
        set_error(d, "%s: command too long", name);
        return -1;
    }
    if (send_all(d, cmd, n) != 0)
        return -1;
    uint8_t bx[NDI_BX_MAX_BYTES];
    size_t bxn;
    int r = read_reply(d, NDI_REPLY_TIMEOUT_MS, payload, cap, bx, &bxn);
    if (r != R_ASCII) {
        if (r == R_BX)
            set_error(d, "%s: binary reply to an ASCII command", name);
        else if (r == R_BAD)
            set_error(d, "%s: reply dropped (CRC or format)", name);
        else {
            char why[128];
            pthread_mutex_lock(&d->text_lock);
            snprintf(why, sizeof(why), "%s", d->last_error_text);
            pthread_mutex_unlock(&d->text_lock);
            set_error(d, "%s: %s", name, why);
        }
        return -1;
    }
    int code = ndi_reply_error(payload, strlen(payload));
    if (code != 0) {
        atomic_fetch_add(&d->error_replies, 1);
        atomic_store(&d->last_error, code > 0 ? code : 0);
        set_error(d, "%s: ERROR%02X (%s)", name, code > 0 ? code : 0,
                  code > 0 ? ndi_error_text(code) : "malformed");
        return -1;
    }
    return 0;
}

static int expect_okay(ndi_data *d, const char *name, const char *args)
{
    char rep[NDI_LINE_MAX];
    if (command(d, name, args, rep, sizeof(rep)) != 0)
        return -1;
    if (strcmp(rep, "OKAY") != 0) {
        atomic_fetch_add(&d->malformed, 1);
        set_error(d, "%s: unexpected reply '%.40s'", name, rep);
        return -1;
    }
    return 0;
}

static int hexn(const char *s, int n, unsigned *v)
{
    unsigned x = 0;
    for (int i = 0; i < n; i++) {
        char c = s[i];
        int dgt = c >= '0' && c <= '9' ? c - '0' : c >= 'A' && c <= 'F' ? c - 'A' + 10
                : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
        if (dgt < 0)
            return -1;
        x = x << 4 | (unsigned)dgt;
    }
    *v = x;
    return 0;
}

/* PHSR with option opt: the handles listed, at most cap. Count or -1. */
static int phsr(ndi_data *d, const char *opt, unsigned *handles, int cap)
{
    char rep[NDI_LINE_MAX];
    if (command(d, "PHSR", opt, rep, sizeof(rep)) != 0)
        return -1;
    unsigned n;
    size_t len = strlen(rep);
    if (len < 2 || hexn(rep, 2, &n) != 0 || len != 2 + 5 * (size_t)n || (int)n > cap) {
        atomic_fetch_add(&d->malformed, 1);
        set_error(d, "PHSR %s: malformed reply '%.40s'", opt, rep);
        return -1;
    }
    for (unsigned i = 0; i < n; i++)
        if (hexn(rep + 2 + 5 * i, 2, &handles[i]) != 0) {
            atomic_fetch_add(&d->malformed, 1);
            set_error(d, "PHSR %s: malformed reply", opt);
            return -1;
        }
    return (int)n;
}

/* The whole start-up on a connected socket. 0 or -1. */
static int startup(ndi_data *d)
{
    char args[NDI_LINE_MAX], rep[NDI_LINE_MAX];
    unsigned h[NDI_BX_MAX_HANDLES];
    memset(d->handle_of, 0, sizeof(d->handle_of));
    d->have_frame = 0;
    if (expect_okay(d, "INIT", "") != 0)
        return -1;
    int n = phsr(d, "01", h, NDI_BX_MAX_HANDLES);
    if (n < 0)
        return -1;
    for (int i = 0; i < n; i++) {
        snprintf(args, sizeof(args), "%02X", h[i]);
        if (expect_okay(d, "PHF", args) != 0)
            return -1;
    }
    for (int b = 0; b < d->n_bodies; b++) {
        if (!d->tool[b])
            continue;
        if (command(d, "PHRQ", "*********1****", rep, sizeof(rep)) != 0)
            return -1;
        unsigned handle;
        if (strlen(rep) != 2 || hexn(rep, 2, &handle) != 0 || handle == 0) {
            atomic_fetch_add(&d->malformed, 1);
            set_error(d, "PHRQ: malformed reply '%.40s'", rep);
            return -1;
        }
        d->handle_of[b] = (uint16_t)handle;
        for (size_t off = 0; off < d->tool_len[b]; off += 64) {
            int k = snprintf(args, sizeof(args), "%02X%04X", handle, (unsigned)off);
            for (size_t j = 0; j < 64; j++) {
                uint8_t byte = off + j < d->tool_len[b] ? d->tool[b][off + j] : 0;
                k += snprintf(args + k, sizeof(args) - (size_t)k, "%02X", byte);
            }
            if (expect_okay(d, "PVWR", args) != 0)
                return -1;
        }
    }
    n = phsr(d, "02", h, NDI_BX_MAX_HANDLES);
    if (n < 0)
        return -1;
    for (int i = 0; i < n; i++) {
        snprintf(args, sizeof(args), "%02X", h[i]);
        if (expect_okay(d, "PINIT", args) != 0)
            return -1;
    }
    n = phsr(d, "03", h, NDI_BX_MAX_HANDLES);
    if (n < 0)
        return -1;
    for (int i = 0; i < n; i++) {
        snprintf(args, sizeof(args), "%02XD", h[i]);
        if (expect_okay(d, "PENA", args) != 0)
            return -1;
    }
    if (expect_okay(d, "TSTART", "") != 0)
        return -1;
    atomic_fetch_add(&d->connects, 1);
    atomic_store(&d->connected, 1);
    return 0;
}

/* ---- frames ---------------------------------------------------------------------------- */

static void publish(ndi_data *d, const hal_nav_frame *f)
{
    uint64_t w[NDI_FRAME_WORDS];
    memset(w, 0, sizeof(w));
    memcpy(w, f, sizeof(*f));
    /* No fences (TSan cannot model them): each word is a release store, so
     * a reader that sees any new word also sees the odd sequence number. */
    unsigned s = atomic_load_explicit(&d->seq, memory_order_relaxed);
    atomic_store_explicit(&d->seq, s + 1, memory_order_relaxed);
    for (size_t i = 0; i < NDI_FRAME_WORDS; i++)
        atomic_store_explicit(&d->words[i], w[i], memory_order_release);
    atomic_store_explicit(&d->seq, s + 2, memory_order_release);
}

static void to_frame(ndi_data *d, const ndi_bx_reply *r, uint64_t stamp, hal_nav_frame *f)
{
    memset(f, 0, sizeof(*f));
    f->n_bodies = (uint32_t)d->n_bodies;
    f->stamp_ns = stamp;
    f->system_status = r->system_status;
    uint32_t fn = 0;
    int have_fn = 0;
    for (int b = 0; b < d->n_bodies; b++) {
        hal_nav_body *o = &f->body[b];
        o->q[0] = 1.0;
        o->handle = d->handle_of[b];
        if (!d->handle_of[b]) {
            o->status = HAL_NAV_B_DISABLED;
            continue;
        }
        const ndi_bx_handle *h = NULL;
        for (unsigned i = 0; i < r->n; i++)
            if (r->h[i].handle == d->handle_of[b])
                h = &r->h[i];
        if (!h || h->status == NDI_HANDLE_DISABLED) {
            o->status = HAL_NAV_B_DISABLED;
            continue;
        }
        if (!have_fn || h->frame_number > fn)
            fn = h->frame_number;
        have_fn = 1;
        if (h->port_status & NDI_PORT_OUT_OF_VOLUME)
            o->status |= HAL_NAV_B_OUT_OF_VOLUME;
        if (h->status != NDI_HANDLE_VALID) {
            o->status |= HAL_NAV_B_MISSING;
            continue;
        }
        double q[4], nq = 0.0;
        for (int j = 0; j < 4; j++) {
            q[j] = h->q[j];
            nq += q[j] * q[j];
        }
        nq = sqrt(nq);
        int finite = isfinite(nq) && nq > 0.5 && nq < 1.5;
        for (int j = 0; j < 3; j++)
            finite = finite && isfinite(h->t[j]);
        if (!finite || (o->status & HAL_NAV_B_OUT_OF_VOLUME)) {
            o->status |= HAL_NAV_B_MISSING;
            continue;
        }
        for (int j = 0; j < 4; j++)
            o->q[j] = q[j] / nq;
        for (int j = 0; j < 3; j++)
            o->p[j] = h->t[j] * 1e-3;
        o->rms = isfinite(h->rms) && h->rms >= 0.0f ? h->rms * 1e-3 : 0.0;
        o->valid = 1;
        o->status |= HAL_NAV_B_VALID;
        if (h->port_status & NDI_PORT_PARTIAL)
            o->status |= HAL_NAV_B_PARTIAL;
    }
    f->frame_number = fn;
}

/* One BX exchange. 0 (also for a dropped reply), -1 (link lost). */
static int poll_bx(ndi_data *d)
{
    char cmd[32], line[NDI_LINE_MAX];
    size_t n = ndi_cmd_format(cmd, sizeof(cmd), "BX", "0001");
    if (send_all(d, cmd, n) != 0)
        return -1;
    uint8_t bx[NDI_BX_MAX_BYTES];
    size_t bxn = 0;
    int r = read_reply(d, NDI_BX_TIMEOUT_MS, line, sizeof(line), bx, &bxn);
    if (r < 0)
        return -1;
    if (r == R_BAD)
        return 0;
    if (r == R_ASCII) {
        int code = ndi_reply_error(line, strlen(line));
        if (code != 0) {
            atomic_fetch_add(&d->error_replies, 1);
            atomic_store(&d->last_error, code > 0 ? code : 0);
            set_error(d, "BX: ERROR%02X (%s)", code > 0 ? code : 0,
                      code > 0 ? ndi_error_text(code) : "malformed");
        } else {
            atomic_fetch_add(&d->malformed, 1);
            set_error(d, "BX: ASCII reply '%.40s'", line);
        }
        return 0;
    }
    uint64_t stamp = mono_ns() - d->t0_ns;
    ndi_bx_reply rep;
    int rc = ndi_bx_parse(bx, bxn, &rep);
    if (rc != NDI_OK) {
        if (rc == NDI_E_BODY_CRC || rc == NDI_E_HDR_CRC)
            atomic_fetch_add(&d->crc_errors, 1);
        else
            atomic_fetch_add(&d->malformed, 1);
        set_error(d, "BX reply dropped: %s", ndi_strstatus(rc));
        return 0;
    }
    atomic_fetch_add(&d->bx_replies, 1);
    hal_nav_frame f;
    to_frame(d, &rep, stamp, &f);
    if (d->have_frame && f.frame_number == d->last_frame_number)
        return 0; /* the camera has no new frame yet */
    d->have_frame = 1;
    d->last_frame_number = f.frame_number;
    f.seq = ++d->published;
    publish(d, &f);
    atomic_fetch_add(&d->frames, 1);
    return 0;
}

static void sleep_until(uint64_t t_ns)
{
    struct timespec ts = { (time_t)(t_ns / 1000000000u), (long)(t_ns % 1000000000u) };
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
    }
}

static void *reader(void *arg)
{
    ndi_data *d = arg;
    uint64_t period = (uint64_t)llround(d->poll_period * 1e9);
    uint64_t next = mono_ns();
    while (!atomic_load(&d->stop)) {
        if (d->fd < 0) {
            if (link_connect(d) != 0 || startup(d) != 0) {
                link_close(d);
                for (int i = 0; i < NDI_RECONNECT_MS / 10 && !atomic_load(&d->stop); i++)
                    sleep_until(mono_ns() + 10000000u);
                next = mono_ns();
                continue;
            }
        }
        if (poll_bx(d) != 0) {
            /* the link is lost: wait as after a failed attempt, so that a
             * drop always shows as a pause of the frames (HPL-NAV's timeout) */
            link_close(d);
            atomic_fetch_add(&d->disconnects, 1);
            for (int i = 0; i < NDI_RECONNECT_MS / 10 && !atomic_load(&d->stop); i++)
                sleep_until(mono_ns() + 10000000u);
            next = mono_ns();
            continue;
        }
        next += period;
        uint64_t now = mono_ns();
        if (next < now)
            next = now;
        sleep_until(next);
    }
    if (d->fd >= 0) {
        char rep[NDI_LINE_MAX];
        (void)command(d, "TSTOP", "", rep, sizeof(rep));
        link_close(d);
    }
    return NULL;
}

/* ---- hal_api ----------------------------------------------------------------------------- */

static void free_tools(ndi_data *d)
{
    for (int b = 0; b < HAL_NAV_MAX_BODIES; b++) {
        free(d->tool[b]);
        d->tool[b] = NULL;
        d->tool_len[b] = 0;
    }
}

static int load_tool(ndi_data *d, int b, const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "ndi: tool file %s: %s\n", path, strerror(errno));
        return -1;
    }
    uint8_t *buf = malloc(NDI_TOOL_MAX);
    size_t n = buf ? fread(buf, 1, NDI_TOOL_MAX, f) : 0;
    int more = fgetc(f) != EOF;
    fclose(f);
    if (!buf || n == 0 || more) {
        fprintf(stderr, "ndi: tool file %s: empty or larger than %d bytes\n", path, NDI_TOOL_MAX);
        free(buf);
        return -1;
    }
    d->tool[b] = buf;
    d->tool_len[b] = n;
    return 0;
}

static int ndi_open(hal_instance *inst, const hal_options *opt)
{
    ndi_data *d = inst->data;
    const char *addr = opt->nav_addr && opt->nav_addr[0] ? opt->nav_addr : "127.0.0.1";
    const char *colon = strrchr(addr, ':');
    size_t hl = colon ? (size_t)(colon - addr) : strlen(addr);
    const char *port = colon ? colon + 1 : NDI_DEFAULT_PORT;
    if (hl == 0 || hl >= sizeof(d->host) || strlen(port) == 0 || strlen(port) >= sizeof(d->port)) {
        fprintf(stderr, "ndi: bad tracker address '%s' (HOST[:PORT])\n", addr);
        return HAL_EINVAL;
    }
    double rate = opt->nav_rate_hz > 0 ? opt->nav_rate_hz : 60.0;
    if (!isfinite(rate) || rate > 1000.0)
        return HAL_EINVAL;

    free_tools(d);
    memcpy(d->host, addr, hl);
    d->host[hl] = '\0';
    snprintf(d->port, sizeof(d->port), "%s", port);
    d->poll_period = 0.5 / rate;
    int any = 0;
    d->n_bodies = 0;
    for (int b = 0; b < HAL_NAV_MAX_BODIES; b++)
        if (opt->nav_tool_files[b]) {
            if (load_tool(d, b, opt->nav_tool_files[b]) != 0) {
                free_tools(d);
                return HAL_EINVAL;
            }
            any = 1;
            d->n_bodies = b + 1;
        }
    if (!any) { /* stubs for ROBOT, PATIENT, POINTER (ndi-sim takes any file) */
        for (int b = 0; b <= HAL_NAV_POINTER; b++) {
            d->tool[b] = calloc(1, 64);
            if (!d->tool[b]) {
                free_tools(d);
                return HAL_EIO;
            }
            snprintf((char *)d->tool[b], 64, "modicas tool definition stub, body %d", b);
            d->tool_len[b] = 64;
        }
        d->n_bodies = HAL_NAV_POINTER + 1;
    }
    atomic_store(&d->stop, 0);
    atomic_store(&d->seq, 0);
    for (size_t i = 0; i < NDI_FRAME_WORDS; i++)
        atomic_store(&d->words[i], 0);
    d->published = d->read_seq = 0;
    atomic_store(&d->frames, 0);
    atomic_store(&d->bx_replies, 0);
    atomic_store(&d->crc_errors, 0);
    atomic_store(&d->malformed, 0);
    atomic_store(&d->error_replies, 0);
    atomic_store(&d->timeouts, 0);
    atomic_store(&d->connects, 0);
    atomic_store(&d->disconnects, 0);
    atomic_store(&d->last_error, 0);
    set_error(d, "%s", "");
    d->t0_ns = mono_ns();

    if (link_connect(d) != 0 || startup(d) != 0) {
        fprintf(stderr, "ndi: %s\n", d->last_error_text);
        link_close(d);
        free_tools(d);
        return HAL_EIO;
    }
    if (pthread_create(&d->thread, NULL, reader, d) != 0) {
        link_close(d);
        free_tools(d);
        return HAL_EIO;
    }
    d->thread_running = 1;
    d->opened = 1;
    return HAL_OK;
}

static void ndi_close(hal_instance *inst)
{
    ndi_data *d = inst->data;
    if (d->thread_running) {
        atomic_store(&d->stop, 1);
        pthread_join(d->thread, NULL);
        d->thread_running = 0;
    }
    link_close(d);
    free_tools(d);
    d->opened = 0;
}

static int ndi_nav_read(hal_instance *inst, hal_nav_frame *f)
{
    ndi_data *d = inst->data;
    if (!d->opened)
        return HAL_ESTATE;
    if (!f)
        return HAL_EINVAL;
    uint64_t w[NDI_FRAME_WORDS];
    for (int tries = 0; tries < 8; tries++) {
        unsigned s0 = atomic_load_explicit(&d->seq, memory_order_acquire);
        if (s0 & 1u)
            continue;
        for (size_t i = 0; i < NDI_FRAME_WORDS; i++)
            w[i] = atomic_load_explicit(&d->words[i], memory_order_acquire);
        if (atomic_load_explicit(&d->seq, memory_order_relaxed) != s0)
            continue;
        if (s0 == 0)
            return HAL_ENODATA; /* nothing published yet */
        hal_nav_frame tmp;
        memcpy(&tmp, w, sizeof(tmp));
        if (tmp.seq == d->read_seq)
            return HAL_ENODATA;
        d->read_seq = tmp.seq;
        *f = tmp;
        return HAL_OK;
    }
    return HAL_ENODATA; /* the writer was busy: next time */
}

static const hal_api ndi_api = {
    .open = ndi_open,
    .close = ndi_close,
    .nav_read = ndi_nav_read,
};

static hal_instance ndi_instance = {
    .name = "ndi",
    .description = "NDI optical tracker (Polaris Vega) over TCP, Combined API (docs/ndi.md)",
    .caps = HAL_CAP_NAV,
    .api = &ndi_api,
    .data = &ndi_state,
};
HAL_INSTANCE_REGISTER(ndi, ndi_instance);

int ndi_hal_stats(const hal_instance *inst, ndi_stats *out)
{
    if (!inst || inst->data != &ndi_state || !out)
        return HAL_EINVAL;
    ndi_data *d = &ndi_state;
    memset(out, 0, sizeof(*out));
    out->frames = atomic_load(&d->frames);
    out->bx_replies = atomic_load(&d->bx_replies);
    out->crc_errors = atomic_load(&d->crc_errors);
    out->malformed = atomic_load(&d->malformed);
    out->error_replies = atomic_load(&d->error_replies);
    out->timeouts = atomic_load(&d->timeouts);
    out->connects = atomic_load(&d->connects);
    out->disconnects = atomic_load(&d->disconnects);
    out->last_error = atomic_load(&d->last_error);
    out->connected = atomic_load(&d->connected);
    pthread_mutex_lock(&d->text_lock);
    memcpy(out->last_error_text, d->last_error_text, sizeof(out->last_error_text));
    out->last_error_text[sizeof(out->last_error_text) - 1] = '\0';
    pthread_mutex_unlock(&d->text_lock);
    return HAL_OK;
}
