/*
 * faults.c - parser of pa10-sim's fault injection lines; see faults.h.
 */
#include "faults.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define MAX_TOK 12

static int tokenize(char *s, char *tok[], int max)
{
    int n = 0;
    char *save = NULL;
    for (char *t = strtok_r(s, " \t\r\n", &save); t && n < max; t = strtok_r(NULL, " \t\r\n", &save))
        tok[n++] = t;
    return n;
}

static int parse_double(const char *s, double *v)
{
    char *end = NULL;
    errno = 0;
    *v = strtod(s, &end);
    return (errno == 0 && end != s && *end == '\0') ? 0 : -1;
}

static int parse_u32(const char *s, uint32_t *v)
{
    char *end = NULL;
    errno = 0;
    unsigned long x = strtoul(s, &end, 0);
    if (errno != 0 || end == s || *end != '\0' || x > 0xFFFFFFFFul || s[0] == '-')
        return -1;
    *v = (uint32_t)x;
    return 0;
}

static int parse_node(const char *s, int *node)
{
    static const char *const names[6] = { "S1", "S2", "E1", "W1", "W2", "W3" };
    for (int i = 0; i < 6; i++)
        if (strcasecmp(s, names[i]) == 0) {
            *node = i;
            return 0;
        }
    if (strcasecmp(s, "fts") == 0 || strcasecmp(s, "ft") == 0 || strcmp(s, "16") == 0) {
        *node = FI_NODE_FTS;
        return 0;
    }
    if (strcasecmp(s, "dev") == 0 || strcasecmp(s, "device") == 0) {
        *node = FI_NODE_DEV;
        return 0;
    }
    if (s[0] >= '1' && s[0] <= '6' && s[1] == '\0') {
        *node = s[0] - '1';
        return 0;
    }
    return -1;
}

const char *fi_kind_name(fi_kind k)
{
    switch (k) {
    case FI_SILENT: return "silent";
    case FI_HB_STOP: return "heartbeat-stop";
    case FI_EMCY: return "emcy";
    case FI_IDENTITY: return "identity";
    case FI_DROP_TPDO: return "drop-tpdo";
    case FI_DROP_RPDO: return "drop-rpdo";
    case FI_DELAY_TPDO: return "delay-tpdo";
    case FI_BUS_OFF: return "bus-off";
    case FI_PASSIVE: return "error-passive";
    case FI_HAND: return "hand";
    case FI_SWITCH: return "switch";
    default: return "?";
    }
}

int fi_parse_line(const char *line, fi_event *ev, int *got, char *err, size_t errlen)
{
    char buf[256];
    memset(ev, 0, sizeof(*ev));
    *got = 0;
    if (strlen(line) >= sizeof(buf)) {
        snprintf(err, errlen, "line too long");
        return -1;
    }
    strcpy(buf, line);
    char *hash = strchr(buf, '#');
    if (hash)
        *hash = '\0';
    char *tok[MAX_TOK];
    int n = tokenize(buf, tok, MAX_TOK);
    if (n == 0)
        return 0;
    int i = 0;
    ev->duration = FI_FOREVER;
    if (strcasecmp(tok[0], "at") == 0) {
        if (n < 3 || parse_double(tok[1], &ev->at) != 0 || ev->at < 0) {
            snprintf(err, errlen, "'at' needs a time >= 0 [s] and an event");
            return -1;
        }
        i = 2;
    }
    const char *k = tok[i++];
    int args = n - i;
    char **a = tok + i;
#define NEED(lo, hi, usage)                                                           \
    do {                                                                              \
        if (args < (lo) || args > (hi)) {                                             \
            snprintf(err, errlen, "%s: expected '%s'", k, usage);                     \
            return -1;                                                                \
        }                                                                             \
    } while (0)
#define NODE(s)                                                                        \
    do {                                                                               \
        if (parse_node((s), &ev->node) != 0) {                                         \
            snprintf(err, errlen, "%s: '%s' is not a node (S1 S2 E1 W1 W2 W3, 1..6, fts, dev)", \
                     k, (s));                                                          \
            return -1;                                                                 \
        }                                                                              \
    } while (0)
#define DURATION(s)                                                                    \
    do {                                                                               \
        if (parse_double((s), &ev->duration) != 0 || !(ev->duration > 0)) {            \
            snprintf(err, errlen, "%s: '%s' is not a duration > 0 [s]", k, (s));       \
            return -1;                                                                 \
        }                                                                              \
    } while (0)
#define COUNT(s)                                                                       \
    do {                                                                               \
        uint32_t c_;                                                                   \
        if (parse_u32((s), &c_) != 0 || c_ < 1 || c_ > 100000) {                       \
            snprintf(err, errlen, "%s: '%s' is not a count 1..100000", k, (s));        \
            return -1;                                                                 \
        }                                                                              \
        ev->count = (int)c_;                                                           \
    } while (0)

    if (strcasecmp(k, "silent") == 0) {
        NEED(1, 2, "silent NODE [DURATION]");
        ev->kind = FI_SILENT;
        NODE(a[0]);
        if (args == 2)
            DURATION(a[1]);
    } else if (strcasecmp(k, "heartbeat-stop") == 0) {
        NEED(1, 2, "heartbeat-stop NODE [DURATION]");
        ev->kind = FI_HB_STOP;
        NODE(a[0]);
        if (args == 2)
            DURATION(a[1]);
    } else if (strcasecmp(k, "emcy") == 0) {
        NEED(2, 2, "emcy NODE CODE");
        ev->kind = FI_EMCY;
        NODE(a[0]);
        if (parse_u32(a[1], &ev->code) != 0 || ev->code == 0 || ev->code > 0xFFFF) {
            snprintf(err, errlen, "emcy: '%s' is not an error code 0x0001..0xFFFF", a[1]);
            return -1;
        }
    } else if (strcasecmp(k, "identity") == 0) {
        NEED(1, 1, "identity NODE");
        ev->kind = FI_IDENTITY;
        NODE(a[0]);
    } else if (strcasecmp(k, "drop-tpdo") == 0 || strcasecmp(k, "drop-rpdo") == 0) {
        NEED(2, 2, "drop-tpdo|drop-rpdo NODE COUNT");
        ev->kind = strcasecmp(k, "drop-tpdo") == 0 ? FI_DROP_TPDO : FI_DROP_RPDO;
        NODE(a[0]);
        if (ev->kind == FI_DROP_RPDO && ev->node == FI_NODE_FTS) {
            snprintf(err, errlen, "drop-rpdo: the FT sensor has no RPDO");
            return -1;
        }
        COUNT(a[1]);
    } else if (strcasecmp(k, "delay-tpdo") == 0) {
        NEED(2, 3, "delay-tpdo NODE CYCLES [DURATION]");
        ev->kind = FI_DELAY_TPDO;
        NODE(a[0]);
        COUNT(a[1]);
        if (ev->count > 100) {
            snprintf(err, errlen, "delay-tpdo: at most 100 cycles");
            return -1;
        }
        if (args == 3)
            DURATION(a[2]);
    } else if (strcasecmp(k, "bus-off") == 0 || strcasecmp(k, "error-passive") == 0) {
        NEED(1, 1, "bus-off|error-passive DURATION");
        ev->kind = strcasecmp(k, "bus-off") == 0 ? FI_BUS_OFF : FI_PASSIVE;
        ev->node = FI_NODE_BUS;
        DURATION(a[0]);
    } else if (strcasecmp(k, "hand") == 0) {
        ev->kind = FI_HAND;
        ev->node = FI_NODE_BUS;
        if (args == 1 && strcasecmp(a[0], "off") == 0) {
            ev->hand_on = 0;
        } else {
            NEED(6, 6, "hand FX FY FZ MX MY MZ | hand off");
            for (int j = 0; j < 6; j++)
                if (parse_double(a[j], &ev->wrench[j]) != 0) {
                    snprintf(err, errlen, "hand: '%s' is not a number", a[j]);
                    return -1;
                }
            ev->hand_on = 1;
        }
    } else if (strcasecmp(k, "switch") == 0) {
        NEED(1, 1, "switch MASK (0..3)");
        ev->kind = FI_SWITCH;
        ev->node = FI_NODE_BUS;
        uint32_t m;
        if (parse_u32(a[0], &m) != 0 || m > 3) {
            snprintf(err, errlen, "switch: '%s' is not 0..3", a[0]);
            return -1;
        }
        ev->count = (int)m;
    } else {
        snprintf(err, errlen, "unknown fault '%s' (silent, heartbeat-stop, emcy, identity, "
                              "drop-tpdo, drop-rpdo, delay-tpdo, bus-off, error-passive, hand, "
                              "switch)",
                 k);
        return -1;
    }
#undef NEED
#undef NODE
#undef DURATION
#undef COUNT
    *got = 1;
    return 0;
}

int fi_parse_file(const char *path, fi_event *ev, int max, int *n, char *err, size_t errlen)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return -1;
    }
    char line[512];
    int lineno = 0;
    while (fgets(line, sizeof(line), f)) {
        lineno++;
        if (!strchr(line, '\n') && !feof(f)) {
            snprintf(err, errlen, "%s:%d: line too long", path, lineno);
            fclose(f);
            return -1;
        }
        fi_event e;
        int got = 0;
        char why[200];
        if (fi_parse_line(line, &e, &got, why, sizeof(why)) != 0) {
            snprintf(err, errlen, "%s:%d: %s", path, lineno, why);
            fclose(f);
            return -1;
        }
        if (!got)
            continue;
        if (*n >= max) {
            snprintf(err, errlen, "%s:%d: more than %d events", path, lineno, max);
            fclose(f);
            return -1;
        }
        e.line = lineno;
        ev[(*n)++] = e;
    }
    fclose(f);
    return 0;
}
