/*
 * fuzz_scenario.c - libFuzzer harness for the scenario parser
 * (firmware/core/scenario.c: scenario_parse, the same entry point
 * scenario_load calls after reading the file, and scenario_parse_command,
 * which `modicas run` uses line by line). Built with clang, ASan and UBSan
 * (mk/fuzz.mk); seeds: the repository's scenario files
 * (tests/fuzz/scenario/corpus), regressions in tests/fuzz/scenario/regress.
 *
 * The input is the text of a scenario file (up to the first NUL). Besides
 * not crashing:
 *   - a refused file names itself and the line: "fuzz.scn:LINE: ...";
 *   - an accepted one has at most SCENARIO_MAX_EVENTS events, in line order,
 *     with finite non-negative times, commands numbered 1, 2, ... from the
 *     host of the last HOST line, `done` only after a command with `wait`;
 *   - every command line parses to the same command through
 *     scenario_parse_command (without its WHEN), as `modicas run` reads it;
 *   - a command that encodes for the wire decodes on the target to the same
 *     kind and MDL entry and re-encodes to the same bytes (LIN's roll-pitch-yaw
 *     instance: the same rotation to 1e-12); the target refuses it only for
 *     a NaN/Inf (plausibility is the CPM's);
 *   - parsing is deterministic (a second parse gives the same events).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "comm/cpm_wire.h"
#include "core/scenario.h"

#define CHECK(x)                                                                 \
    do {                                                                         \
        if (!(x)) {                                                              \
            fprintf(stderr, "fuzz_scenario: %s:%d: check failed: %s\n", __FILE__, \
                    __LINE__, #x);                                               \
            abort();                                                             \
        }                                                                        \
    } while (0)

#define MAX_TEXT 16384

static scenario s1, s2;
static char text[MAX_TEXT + 1];

/* Line `no` (1-based) of t without its comment, into buf; 0 if there is none. */
static int line_of(const char *t, int no, char *buf, size_t len)
{
    const char *p = t;
    for (int i = 1; i < no; i++) {
        p = strchr(p, '\n');
        if (!p)
            return 0;
        p++;
    }
    const char *nl = strchr(p, '\n');
    size_t n = nl ? (size_t)(nl - p) : strlen(p);
    if (n >= len)
        return 0;
    memcpy(buf, p, n);
    buf[n] = '\0';
    char *hash = strchr(buf, '#');
    if (hash)
        *hash = '\0';
    return 1;
}

static void check_wire(const command *c)
{
    uint8_t out[PROTO_PACKET_MAX], out2[PROTO_PACKET_MAX];
    int m = cpm_encode_command(c, out, sizeof out);
    if (m < 0)
        return;
    command d;
    char why[160];
    cmd_error rc = cpm_decode_command(out, (size_t)m, &d, why, sizeof why);
    CHECK(rc == ERR_NONE || rc == ERR_NOT_FINITE);
    if (rc != ERR_NONE)
        return;
    CHECK(d.kind == c->kind && cpm_entry_of_command(&d) == cpm_entry_of_command(c));
    int m2 = cpm_encode_command(&d, out2, sizeof out2);
    CHECK(m2 == m);
    if (c->kind == CMD_LIN && cpm_entry_of_command(c)->instance == 1) {
        /* roll-pitch-yaw on the wire, a rotation matrix inside: R -> rpy ->
         * R holds to rounding, not to the bit (and so do the bytes) */
        for (int i = 0; i < 3; i++)
            CHECK(d.u.lin.p[i] == c->u.lin.p[i]);
        for (int i = 0; i < 9; i++)
            CHECK(fabs(d.u.lin.R[i] - c->u.lin.R[i]) <= 1e-12);
        return;
    }
    CHECK(memcmp(out, out2, (size_t)m) == 0);
}

static int same_command(const command *a, const command *b)
{
    uint8_t x[PROTO_PACKET_MAX], y[PROTO_PACKET_MAX];
    if (a->kind != b->kind || a->wait != b->wait ||
        cpm_entry_of_command(a) != cpm_entry_of_command(b))
        return 0;
    int n = cpm_encode_command(a, x, sizeof x);
    int m = cpm_encode_command(b, y, sizeof y);
    return n == m && (n < 0 || memcmp(x, y, (size_t)n) == 0);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > MAX_TEXT)
        return 0;
    memcpy(text, data, size);
    text[size] = '\0';
    char err[300];
    err[0] = '\0';
    int rc = scenario_parse(&s1, text, "fuzz.scn", err, sizeof err);
    if (rc != 0) {
        CHECK(rc == -1);
        CHECK(strncmp(err, "fuzz.scn:", 9) == 0 && strlen(err) > 9);
        char err2[300];
        CHECK(scenario_parse(&s2, text, "fuzz.scn", err2, sizeof err2) == -1);
        CHECK(strcmp(err, err2) == 0);
        return 0;
    }
    CHECK(s1.n >= 0 && s1.n <= SCENARIO_MAX_EVENTS);
    uint32_t host = 1, seq = 1;
    int prev_line = 0, prev_wait = 0;
    char line[1100];
    for (int i = 0; i < s1.n; i++) {
        const scenario_event *e = &s1.ev[i];
        CHECK(e->line > prev_line);
        prev_line = e->line;
        CHECK(e->when >= WHEN_TICK && e->when <= WHEN_AFTER_DONE);
        if (e->when != WHEN_TICK)
            CHECK(isfinite(e->t) && e->t >= 0.0);
        if (e->when == WHEN_AFTER_DONE)
            CHECK(prev_wait);
        switch (e->kind) {
        case EV_HOST:
            host = e->host;
            break;
        case EV_COMMAND: {
            const command *c = &e->cmd;
            CHECK(c->kind > CMD_NONE && c->kind < CMD__COUNT);
            CHECK(c->host == host && c->seq == seq);
            seq++;
            prev_wait = c->wait;
            check_wire(c);
            /* the same line without its WHEN, as `modicas run` reads it */
            CHECK(line_of(text, e->line, line, sizeof line));
            char *p = line + strspn(line, " \t\r");
            p += strcspn(p, " \t\r");
            command c2;
            char err2[300];
            CHECK(scenario_parse_command(p, &c2, err2, sizeof err2) == 0);
            CHECK(same_command(c, &c2));
            break;
        }
        case EV_HAND:
            break;
        case EV_PATIENT:
            CHECK(e->patient.op >= HAL_PATIENT_STILL && e->patient.op <= HAL_PATIENT_POSE);
            for (int k = 0; k < 6; k++)
                CHECK(isfinite(e->patient.v[k]));
            break;
        case EV_POINTER:
            for (int k = 0; k < 6; k++)
                CHECK(isfinite(e->pointer[k]));
            break;
        case EV_FAULT:
            CHECK(e->fault_arg >= 0);
            break;
        default:
            CHECK(!"event kind");
        }
    }
    CHECK(scenario_parse(&s2, text, "fuzz.scn", err, sizeof err) == 0 && s2.n == s1.n);
    for (int i = 0; i < s1.n; i++) {
        CHECK(s2.ev[i].line == s1.ev[i].line && s2.ev[i].kind == s1.ev[i].kind);
        if (s1.ev[i].kind == EV_COMMAND)
            CHECK(same_command(&s1.ev[i].cmd, &s2.ev[i].cmd));
    }
    return 0;
}
