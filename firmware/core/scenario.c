/*
 * scenario.c - the scenario file parser (see scenario.h). Start-up only:
 * it may use the C library freely; nothing here runs in the cycle.
 */
#include "scenario.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "comm/cpm_wire.h"
#include "proto_text.h"

/* The command syntax is libmodicas_proto's (proto_text.h: one parser for the
 * target's scenario files and the hosts); the result is translated to the
 * firmware's command by the CPM (cpm_wire.h). */

#define MAX_TOK PROTO_TEXT_MAX_WORDS

typedef struct {
    char *tok[MAX_TOK];
    int n;
} tokens;

static void split(char *line, tokens *t)
{
    t->n = proto_text_split(line, t->tok, MAX_TOK);
}

static int num(const char *s, double *out)
{
    return proto_text_number(s, out);
}

#define ERR(...) do { snprintf(err, errlen, __VA_ARGS__); return -1; } while (0)

static int parse_hand(const tokens *t, int first, hal_hand *h, int *next, char *err, size_t errlen)
{
    proto_text_hand w;
    memset(h, 0, sizeof(*h));
    if (proto_text_hand_words(t->tok, t->n, first, &w, next, err, errlen) != 0)
        return -1;
    h->mode = w.wrench_on ? HAL_HAND_WRENCH : HAL_HAND_OFF;
    memcpy(h->wrench, w.wrench, sizeof(h->wrench));
    h->switch_pressed = (uint8_t)w.switch_pressed;
    return 0;
}

static int parse_cmd_tokens(tokens *t, command *c, char *err, size_t errlen)
{
    proto_command w;
    if (proto_text_command_words(t->tok, t->n, &w, err, errlen) != 0)
        return -1;
    cpm_from_wire(&w, c);
    return 0;
}

int scenario_parse_command(const char *line, command *cmd, char *err, size_t errlen)
{
    proto_command w;
    if (proto_text_command(line, &w, err, errlen) != 0)
        return -1;
    cpm_from_wire(&w, cmd);
    return 0;
}
static int parse_line(char *line, scenario_event *ev, char *err, size_t errlen)
{
    tokens t;
    split(line, &t);
    if (t.n == 0)
        return 1; /* blank */
    memset(ev, 0, sizeof(*ev));
    const char *w = t.tok[0];
    char *end;
    if (w[0] == '@') {
        errno = 0;
        unsigned long long tick = strtoull(w + 1, &end, 10);
        if (end == w + 1 || *end != '\0' || errno)
            ERR("'%s': expected @TICK", w);
        ev->when = WHEN_TICK;
        ev->tick = tick;
    } else if (strncmp(w, "t=", 2) == 0) {
        if (num(w + 2, &ev->t) != 0 || !(ev->t >= 0.0) || !isfinite(ev->t))
            ERR("'%s': expected t=SECONDS", w);
        ev->when = WHEN_TIME;
    } else if (w[0] == '+') {
        if (num(w + 1, &ev->t) != 0 || !(ev->t >= 0.0) || !isfinite(ev->t))
            ERR("'%s': expected +SECONDS", w);
        ev->when = WHEN_AFTER_PREV;
    } else if (strncmp(w, "done", 4) == 0) {
        ev->when = WHEN_AFTER_DONE;
        if (w[4] == '+') {
            if (num(w + 5, &ev->t) != 0 || !(ev->t >= 0.0) || !isfinite(ev->t))
                ERR("'%s': expected done+SECONDS", w);
        } else if (w[4] != '\0') {
            ERR("'%s': expected done or done+SECONDS", w);
        }
    } else {
        ERR("'%s': a line starts with @TICK, t=SEC, +SEC or done[+SEC]", w);
    }
    if (t.n < 2)
        ERR("nothing to do after '%s'", w);
    tokens rest = { { 0 }, 0 };
    for (int i = 1; i < t.n; i++)
        rest.tok[rest.n++] = t.tok[i];
    if (strcasecmp(rest.tok[0], "HAND") == 0) {
        ev->kind = EV_HAND;
        int next = 0;
        if (parse_hand(&rest, 1, &ev->hand, &next, err, errlen) != 0)
            return -1;
        if (next < rest.n)
            ERR("HAND: unexpected '%s'", rest.tok[next]);
        return 0;
    }
    if (strcasecmp(rest.tok[0], "PATIENT") == 0) {
        proto_text_patient p;
        int next = 0;
        if (proto_text_patient_words(rest.tok, rest.n, 1, &p, &next, err, errlen) != 0)
            return -1;
        if (next < rest.n)
            ERR("PATIENT: unexpected '%s'", rest.tok[next]);
        ev->kind = EV_PATIENT;
        ev->patient.op = (hal_patient_op)p.op;
        memcpy(ev->patient.v, p.v, sizeof(ev->patient.v));
        return 0;
    }
    if (strcasecmp(rest.tok[0], "POINTER") == 0) {
        int next = 0;
        if (proto_text_pointer_words(rest.tok, rest.n, 1, ev->pointer, &next, err, errlen) != 0)
            return -1;
        if (next < rest.n)
            ERR("POINTER: unexpected '%s'", rest.tok[next]);
        ev->kind = EV_POINTER;
        return 0;
    }
    if (strcasecmp(rest.tok[0], "HOST") == 0) {
        double h;
        if (rest.n != 2 || num(rest.tok[1], &h) != 0 || !(h >= 0 && h <= 4294967295.0) ||
            h != floor(h))
            ERR("HOST needs an integer 0..4294967295");
        ev->kind = EV_HOST;
        ev->host = (uint32_t)h;
        return 0;
    }
    if (strcasecmp(rest.tok[0], "FAULT") == 0) {
        ev->kind = EV_FAULT;
        static const struct { const char *name; hal_inject_kind kind; int has_arg; } f[] = {
            { "drive", HAL_INJECT_DRIVE_FAULT, 1 }, { "read", HAL_INJECT_READ_ERROR, 1 },
            { "fts-stale", HAL_INJECT_FTS_STALE, 1 }, { "fts-nan", HAL_INJECT_FTS_NAN, 0 },
            { "lose-writes", HAL_INJECT_STOP_WRITES, 1 }, { "nav-silent", HAL_INJECT_NAV_SILENT, 1 },
            { "nav-occlude", HAL_INJECT_NAV_OCCLUDE, 1 },
        };
        if (rest.n < 2)
            ERR("FAULT needs a kind: drive, read, fts-stale, fts-nan, lose-writes, nav-silent, "
                "nav-occlude, encoder-offset");
        if (strcasecmp(rest.tok[1], "encoder-offset") == 0) {
            /* FAULT encoder-offset J DEG: joint J (1..6) reads DEG more (mujoco) */
            double j = 0, d = 0;
            if (rest.n != 4 || num(rest.tok[2], &j) != 0 || num(rest.tok[3], &d) != 0 ||
                !(j >= 1 && j <= 6) || j != floor(j) || !(fabs(d) <= 8000.0))
                ERR("FAULT encoder-offset needs a joint 1..6 and an offset in degrees (|DEG| <= 8000)");
            ev->fault = HAL_INJECT_ENCODER_OFFSET;
            ev->fault_arg = HAL_INJECT_ENC_ARG((int)j - 1, (int)lround(d * 1e3));
            return 0;
        }
        for (size_t i = 0; i < sizeof(f) / sizeof(f[0]); i++) {
            if (strcasecmp(rest.tok[1], f[i].name) != 0)
                continue;
            ev->fault = f[i].kind;
            double a = 0;
            if (f[i].has_arg && (rest.n != 3 || num(rest.tok[2], &a) != 0 ||
                                 !(a >= 0 && a <= 2147483647.0) || a != floor(a)))
                ERR("FAULT %s needs an integer 0..2147483647", f[i].name);
            if (!f[i].has_arg && rest.n != 2)
                ERR("FAULT %s takes no argument", f[i].name);
            ev->fault_arg = (int)a;
            return 0;
        }
        ERR("FAULT: unknown kind '%s'", rest.tok[1]);
    }
    ev->kind = EV_COMMAND;
    return parse_cmd_tokens(&rest, &ev->cmd, err, errlen);
}

int scenario_parse(scenario *s, const char *text, const char *name, char *err, size_t errlen)
{
    s->n = 0;
    int lineno = 0;
    const char *p = text;
    uint32_t host = 1, seq = 1;
    int prev_wait = 0;
    while (*p) {
        const char *nl = strchr(p, '\n');
        size_t len = nl ? (size_t)(nl - p) : strlen(p);
        char line[1024];
        lineno++;
        if (len >= sizeof(line)) {
            snprintf(err, errlen, "%s:%d: line too long", name, lineno);
            return -1;
        }
        memcpy(line, p, len);
        line[len] = '\0';
        p += len + (nl ? 1 : 0);
        char *hash = strchr(line, '#');
        if (hash)
            *hash = '\0';
        if (s->n >= SCENARIO_MAX_EVENTS) {
            snprintf(err, errlen, "%s:%d: more than %d events", name, lineno, SCENARIO_MAX_EVENTS);
            return -1;
        }
        char msg[200];
        scenario_event *ev = &s->ev[s->n];
        int rc = parse_line(line, ev, msg, sizeof(msg));
        if (rc == 1)
            continue;
        if (rc != 0) {
            snprintf(err, errlen, "%s:%d: %s", name, lineno, msg);
            return -1;
        }
        if (ev->when == WHEN_AFTER_DONE && !prev_wait) {
            snprintf(err, errlen, "%s:%d: 'done' needs the previous command to carry 'wait'",
                     name, lineno);
            return -1;
        }
        ev->line = lineno;
        if (ev->kind == EV_HOST) {
            host = ev->host;
        } else if (ev->kind == EV_COMMAND) {
            ev->cmd.host = host;
            ev->cmd.seq = seq++;
            prev_wait = ev->cmd.wait;
        }
        s->n++;
    }
    return 0;
}

int scenario_load(scenario *s, const char *path, char *err, size_t errlen)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    static char text[1 << 20]; /* start-up only */
    size_t n = fread(text, 1, sizeof(text) - 1, f);
    int toolong = !feof(f);
    fclose(f);
    if (toolong) {
        snprintf(err, errlen, "%s: larger than %zu bytes", path, sizeof(text) - 1);
        return -1;
    }
    text[n] = '\0';
    return scenario_parse(s, text, path, err, errlen);
}
