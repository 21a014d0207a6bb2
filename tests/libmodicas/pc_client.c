/*
 * pc_client.c - a third-party host in miniature: built by
 * tests/libmodicas/run.sh with nothing but `pkg-config --cflags --libs
 * modicas` (the build tree's modicas.pc), it uses the installed header set
 * only (libmodicas.h and the proto headers it includes). It checks, each
 * against a value written here by hand (not computed by the library):
 *   - a command in the scenario syntax encodes to the bytes of
 *     docs/protocol.md (header: u32 size, u16 ID; payload little-endian);
 *   - that packet decodes back, compiled and by the MDL's type definition;
 *   - a truncated packet is refused with the documented code;
 *   - the names of states, errors and acks;
 *   - modicas_open() with no target answers MODICAS_E_NOTARGET in time.
 * Exit 0: all passed; 1: a check failed (printed).
 */
#include <libmodicas.h>
#include <proto_text.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static int fails;
#define CHECK(cond, ...)                                  \
    do {                                                  \
        if (!(cond)) {                                    \
            fprintf(stderr, "pc_client: FAIL %s: ", #cond); \
            fprintf(stderr, __VA_ARGS__);                 \
            fputc('\n', stderr);                          \
            fails++;                                      \
        }                                                 \
    } while (0)

static double le_f64(const uint8_t *p)
{
    uint64_t u = 0;
    for (int i = 0; i < 8; i++)
        u |= (uint64_t)p[i] << (8 * i);
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

int main(void)
{
    /* 1. text -> wire struct -> bytes */
    proto_command c;
    char err[256] = "";
    int rc = proto_text_command("PTP 90 0 -45 0 30 180 vmax=10 amax=20 wait", &c, err, sizeof err);
    CHECK(rc == 0, "%s", err);
    CHECK(c.kind == PROTO_CMD_PTP && c.wait == 1, "kind %u wait %u", c.kind, c.wait);
    uint8_t pkt[PROTO_PACKET_MAX];
    int n = proto_encode_command(&c, pkt, sizeof pkt);
    /* PTP_QVA: q, vmax, amax, 6 f64 each = 144 bytes after the 6-byte header */
    CHECK(n == 150, "packet length %d", n);
    CHECK(pkt[0] == 144 && pkt[1] == 0 && pkt[2] == 0 && pkt[3] == 0, "size field %02x%02x", pkt[1], pkt[0]);
    CHECK(pkt[4] == 0x01 && pkt[5] == 0x09, "ID bytes %02x %02x (want 01 09: 0x0901 PTP_QVA)", pkt[4], pkt[5]);
    /* q1 = 90 deg = pi/2, q3 = -45 deg = -pi/4, vmax = 10 deg/s, by hand */
    CHECK(fabs(le_f64(pkt + 6) - 1.5707963267948966) < 1e-15, "q1 %.17g", le_f64(pkt + 6));
    CHECK(fabs(le_f64(pkt + 6 + 16) + 0.7853981633974483) < 1e-15, "q3 %.17g", le_f64(pkt + 22));
    CHECK(fabs(le_f64(pkt + 6 + 48) - 0.17453292519943295) < 1e-15, "vmax1 %.17g", le_f64(pkt + 54));

    /* 2. back: the compiled decoder and the MDL layout agree */
    proto_command d;
    char why[200] = "";
    CHECK(proto_decode_command(pkt, (size_t)n, &d, why, sizeof why) == PROTO_ERR_NONE, "%s", why);
    CHECK(d.u.ptp.has_profile == 3 && d.u.ptp.q[5] == c.u.ptp.q[5], "decoded PTP");
    const proto_entry *e = proto_find_tag("PTP_QVA");
    CHECK(e != NULL && e->id == 0x0901, "PTP_QVA entry");
    char td[PROTO_TYPEDEF_MAX];
    CHECK(e && proto_typedef_string(e, td, sizeof td) == 0, "typedef");
    CHECK(e && strcmp(td, "q:f64[6]@rad,vmax:f64[6]@rad/s,amax:f64[6]@rad/s2") == 0, "typedef %s", td);
    proto_layout L;
    proto_values v;
    CHECK(proto_layout_parse(td, &L, why, sizeof why) == 0, "%s", why);
    CHECK(proto_layout_decode(&L, 0x0901, pkt, (size_t)n, &v, why, sizeof why) == 0, "%s", why);
    int cnt = 0;
    const double *amax = proto_values_get(&L, &v, "amax", &cnt);
    CHECK(amax && cnt == 6 && fabs(amax[0] - 0.3490658503988659) < 1e-15, "amax by name");

    /* 3. refusals */
    CHECK(proto_decode_command(pkt, 5, &d, why, sizeof why) == PROTO_ERR_TRUNCATED, "truncated: %s", why);
    pkt[0] = 143;
    CHECK(proto_decode_command(pkt, (size_t)n, &d, why, sizeof why) == PROTO_ERR_SIZE_MISMATCH, "size: %s", why);

    /* 4. names */
    CHECK(strcmp(proto_state_name(PROTO_STATE_WAIT), "WAIT") == 0, "state");
    CHECK(strcmp(proto_substate_name(PROTO_SUB_GVF), "GVF") == 0, "substate");
    CHECK(strcmp(proto_error_name(3), "JOINT_LIMIT") == 0, "error 3");
    CHECK(strcmp(proto_ack_name(PROTO_ACK_TSK_DONE), "TSK-DONE") == 0, "ack");

    /* 5. the DDS side: no target on this domain and partition */
    modicas_options o;
    modicas_options_default(&o);
    o.domain = 171;
    char part[64];
    snprintf(part, sizeof part, "modicas-pc-test-%d", (int)getpid());
    o.partition = part;
    o.connect_timeout_s = 0.5;
    o.commands = 0;
    modicas_client *m = NULL;
    double t0 = modicas_now();
    rc = modicas_open(&o, &m, err, sizeof err);
    double dt = modicas_now() - t0;
    CHECK(rc == MODICAS_E_NOTARGET, "modicas_open: %d %s (%s)", rc, modicas_strerror(rc), err);
    CHECK(dt < 5.0, "modicas_open took %.1f s", dt);
    if (m)
        modicas_close(m);

    if (fails)
        return 1;
    printf("pc_client: encode, decode, layout, refusals, names and connect: all passed\n");
    return 0;
}
