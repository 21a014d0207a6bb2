/*
 * fuzz_can_frames.c - libFuzzer harness for the CAN frame codecs of the
 * profile (hal/can_pdo.c, can_sdo.c, can_cia402.c, can_fault.c) and the
 * socket frame conversion (hal/can_io.c, through a fake system-call table).
 * Built with clang, ASan and UBSan (mk/fuzz.mk); seeds in
 * tests/fuzz/can_frames/corpus, regressions in tests/fuzz/can_frames/regress.
 *
 * The first byte of an input selects the decoder, the rest is the frame's
 * data (or, for 6, the raw bytes the socket hands over):
 *   0  drive RPDO          canp_unpack_drive_rx   (the virtual drives' side)
 *   1  drive TPDO          canp_unpack_drive_tx + the statusword's CiA 402 state
 *   2  FT TPDO1/TPDO2/FD   canp_unpack_fts_*
 *   3  SDO response/request  can_sdo_decode_response / _request
 *   4  EMCY                canp_parse_emcy (length and flags from the input)
 *   5  error frame         can_fault_classify, can_bus_events_str, can_fault_format
 *   6  raw socket frame    can_port_recv (recv returns the input, any size),
 *                          then can_port_send of what it produced
 *   7  NMT / heartbeat / SYNC frames built from the input
 *   8  multi-axis RPDO     canp_unpack_maxis_rx / canp_pack_maxis_rx (32 bytes:
 *                          axis k at 5k: controlword, INTEGER24 target velocity;
 *                          byte 30 servo-ON and brake bits, byte 31 counter)
 *   9  multi-axis TPDO     the 48-byte TPDO as six 8-byte axis payloads
 *                          (canp_unpack_drive_tx at 8k), the device's EMCY
 *                          (byte 4 the axis) and its objects at +k x 0x800
 * Besides not crashing: every decoder accepts exactly the lengths its
 * contract names, fields read back as an independent little-endian read of
 * the bytes says, and what it accepts re-encodes to the same bytes.
 */
#include <errno.h>
#include <linux/can.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_cia402.h"
#include "can_fault.h"
#include "can_io.h"
#include "can_pdo.h"
#include "can_profile.h"
#include "can_sdo.h"

#define CHECK(x)                                                                   \
    do {                                                                           \
        if (!(x)) {                                                                \
            fprintf(stderr, "fuzz_can_frames: %s:%d: check failed: %s\n", __FILE__, \
                    __LINE__, #x);                                                 \
            abort();                                                               \
        }                                                                          \
    } while (0)

/* An independent little-endian read (not can_get_*). */
static uint32_t le(const uint8_t *p, int n)
{
    uint32_t v = 0;
    for (int i = n - 1; i >= 0; i--)
        v = v * 256u + p[i];
    return v;
}

static void fuzz_drive_rx(const uint8_t *d, size_t n)
{
    canp_drive_rx rx;
    int rc = canp_unpack_drive_rx(d, (unsigned)n, &rx);
    CHECK((rc == 0) == (n >= CANP_DRIVE_PDO_LEN));
    if (rc != 0) {
        canp_drive_rx zero;
        memset(&zero, 0, sizeof(zero));
        CHECK(memcmp(&rx, &zero, sizeof(rx)) == 0);
        return;
    }
    CHECK(rx.controlword == le(d, 2));
    CHECK((uint32_t)rx.target_velocity == le(d + 2, 4));
    CHECK(rx.pa10 == d[6] && rx.counter == d[7]);
    uint8_t out[8];
    canp_pack_drive_rx(&rx, out);
    CHECK(memcmp(out, d, 8) == 0);
    /* the group RPDO of CAN FD: six of these */
    if (n >= CANP_GROUP_RPDO_LEN)
        for (int j = 0; j < CANP_NUM_DRIVES; j++)
            CHECK(canp_unpack_drive_rx(d + 8 * j, 8, &rx) == 0);
}

static void fuzz_drive_tx(const uint8_t *d, size_t n)
{
    canp_drive_tx tx;
    int rc = canp_unpack_drive_tx(d, (unsigned)n, &tx);
    CHECK((rc == 0) == (n >= CANP_DRIVE_PDO_LEN));
    if (rc != 0)
        return;
    CHECK(tx.statusword == le(d, 2));
    CHECK((uint32_t)tx.position == le(d + 2, 4));
    CHECK((uint16_t)tx.velocity == le(d + 6, 2));
    uint8_t out[8];
    canp_pack_drive_tx(&tx, out);
    CHECK(memcmp(out, d, 8) == 0);
    /* the state the master reads from the statusword is one of the eight;
     * the bits outside the CiA 402 masks (4, 7..15) do not change it */
    cia402_state s = cia402_from_statusword(tx.statusword);
    CHECK(s >= CIA402_NOT_READY && s < CIA402__COUNT);
    uint16_t noise = (uint16_t)(tx.statusword & 0xFF90u);
    for (int k = 0; k < CIA402__COUNT; k++) {
        uint16_t sw = (uint16_t)(cia402_statusword_bits((cia402_state)k) | noise);
        CHECK(cia402_from_statusword(sw) == (cia402_state)k);
    }
    /* whatever a drive reports, the master never asks for OPERATION ENABLED
     * unless it wants the servos on, and never resets a fault unasked */
    for (int reset = 0; reset < 2; reset++) {
        uint16_t off = cia402_next_controlword(s, CIA402_READY_TO_SWITCH_ON, reset);
        CHECK(cia402_decode(off, 0) != CIA402_CMD_ENABLE_OPERATION);
        if (!reset) {
            CHECK(!(off & CANP_CW_FAULT_RESET));
            CHECK(!(cia402_next_controlword(s, CIA402_OPERATION_ENABLED, 0) & CANP_CW_FAULT_RESET));
        }
    }
    /* the drive's own step from any state under the command of this word */
    cia402_cmd c = cia402_decode(tx.statusword, (uint16_t)le(d + 6, 2));
    CHECK(c >= CIA402_CMD_NONE && c <= CIA402_CMD_FAULT_RESET);
    for (int k = 0; k < CIA402__COUNT; k++) {
        cia402_state t = cia402_step((cia402_state)k, c);
        CHECK(t >= CIA402_NOT_READY && t < CIA402__COUNT);
        /* only a fault reset leaves FAULT */
        if (k == CIA402_FAULT && c != CIA402_CMD_FAULT_RESET)
            CHECK(t == CIA402_FAULT);
        /* the servo loop comes on only by ENABLE OPERATION from SWITCHED ON */
        if (t == CIA402_OPERATION_ENABLED && k != CIA402_OPERATION_ENABLED)
            CHECK(k == CIA402_SWITCHED_ON && c == CIA402_CMD_ENABLE_OPERATION);
    }
}

static void fuzz_fts(const uint8_t *d, size_t n)
{
    canp_fts_tx s;
    memset(&s, 0, sizeof(s));
    int rc1 = canp_unpack_fts_tpdo1(d, (unsigned)n, &s);
    int rc2 = canp_unpack_fts_tpdo2(d, (unsigned)n, &s);
    CHECK((rc1 == 0) == (n >= 8) && (rc2 == 0) == (n >= 8));
    if (rc1 == 0) {
        for (int i = 0; i < 3; i++) {
            CHECK((uint16_t)s.raw[i] == le(d + 2 * i, 2));
            CHECK(s.raw[3 + i] == s.raw[i]);
        }
        CHECK(s.status == d[6] && s.switches == d[6] && s.sample == d[7]);
        uint8_t o1[8], o2[8];
        canp_pack_fts_tpdo1(&s, o1);
        canp_pack_fts_tpdo2(&s, o2);
        CHECK(memcmp(o1, d, 8) == 0 && memcmp(o2, d, 8) == 0);
    }
    int rc = canp_unpack_fts_fd(d, (unsigned)n, &s);
    CHECK((rc == 0) == (n >= CANP_FTS_FD_LEN));
    if (rc == 0) {
        for (int i = 0; i < 6; i++)
            CHECK((uint16_t)s.raw[i] == le(d + 2 * i, 2));
        CHECK(s.status == d[12] && s.switches == d[13] && s.sample == d[14]);
        uint8_t o[16];
        canp_pack_fts_fd(&s, o);
        CHECK(memcmp(o, d, 15) == 0 && o[15] == 0);
    }
}

static int sdo_encodable(const can_sdo *s)
{
    switch (s->kind) {
    case CAN_SDO_UPLOAD_REQ:
    case CAN_SDO_DOWNLOAD_RSP:
    case CAN_SDO_ABORT:
        return 1;
    case CAN_SDO_DOWNLOAD_REQ:
    case CAN_SDO_UPLOAD_RSP:
        return s->size >= 1 && s->size <= 4;
    default:
        return 0;
    }
}

static void check_sdo(const uint8_t *d, size_t n, int response)
{
    can_sdo s;
    int rc = response ? can_sdo_decode_response(d, (unsigned)n, &s)
                      : can_sdo_decode_request(d, (unsigned)n, &s);
    if (n != 8) {
        CHECK(rc != 0 && s.kind == CAN_SDO_INVALID);
        return;
    }
    /* the command specifier: 7 is no command in either direction */
    uint8_t cs = d[0] >> 5;
    CHECK((rc == 0) == (cs != 7));
    if (rc != 0) {
        CHECK(s.kind == CAN_SDO_INVALID);
        return;
    }
    CHECK(s.index == le(d + 1, 2) && s.sub == d[3]);
    CHECK(s.size <= 4);
    if (s.size > 0 && s.size < 4)
        CHECK(s.value < (1u << (8 * s.size)));
    if (response)
        CHECK(s.kind != CAN_SDO_UPLOAD_REQ && s.kind != CAN_SDO_DOWNLOAD_REQ);
    else
        CHECK(s.kind != CAN_SDO_UPLOAD_RSP && s.kind != CAN_SDO_DOWNLOAD_RSP);
    if (s.kind == CAN_SDO_ABORT) {
        CHECK(s.abort_code == le(d + 4, 4));
        const char *t = can_sdo_abort_text(s.abort_code);
        CHECK(t && t[0]);
    }
    uint8_t out[8];
    int erc = can_sdo_encode(&s, out);
    CHECK((erc == 0) == sdo_encodable(&s));
    if (erc != 0)
        return;
    /* what it re-encodes decodes to the same transfer */
    can_sdo s2;
    CHECK((response ? can_sdo_decode_response(out, 8, &s2) : can_sdo_decode_request(out, 8, &s2)) == 0);
    CHECK(s2.kind == s.kind && s2.index == s.index && s2.sub == s.sub && s2.size == s.size &&
          s2.value == s.value && s2.abort_code == s.abort_code);
}

static void fuzz_emcy(const uint8_t *d, size_t n)
{
    if (n < 1)
        return;
    can_msg m;
    memset(&m, 0, sizeof(m));
    m.flags = d[0] & (CAN_MSG_FD | CAN_MSG_BRS | CAN_MSG_ERR | CAN_MSG_RTR);
    size_t len = n - 1 > CAN_MSG_MAX_DATA ? CAN_MSG_MAX_DATA : n - 1;
    m.len = (uint8_t)len;
    memcpy(m.data, d + 1, len);
    m.id = CANP_COB_EMCY + 3;
    uint16_t code;
    uint8_t reg, detail;
    int rc = canp_parse_emcy(&m, &code, &reg, &detail);
    CHECK((rc == 0) == (len >= 3 && !(m.flags & CAN_MSG_ERR)));
    if (rc != 0) {
        CHECK(code == 0 && reg == 0 && detail == 0);
        return;
    }
    CHECK(code == le(m.data, 2) && reg == m.data[2] && detail == (len > 3 ? m.data[3] : 0));
    const char *t = can_emcy_text(code);
    CHECK(t && t[0]);
    can_msg e;
    canp_emcy_msg(3, code, reg, detail, &e);
    CHECK(e.id == m.id && e.len == 8);
    CHECK(memcmp(e.data, m.data, len < 4 ? len : 4) == 0);
    for (int i = 4; i < 8; i++)
        CHECK(e.data[i] == 0);
    /* the master's line for it names the node and the code */
    can_fault_event ev = { CANF_EMCY, 3, code, 0, 0, 0 };
    char line[160];
    int w = can_fault_format(&ev, line, sizeof(line));
    CHECK(w > 0 && (size_t)w < sizeof(line) && strlen(line) == (size_t)w);
    char hex[8];
    snprintf(hex, sizeof(hex), "0x%04x", code);
    CHECK(strstr(line, hex) != NULL && strstr(line, "E1") != NULL);
}

static void fuzz_error_frame(const uint8_t *d, size_t n)
{
    if (n < 5)
        return;
    can_msg m;
    memset(&m, 0, sizeof(m));
    m.id = le(d, 4) & CAN_ERR_MASK;
    m.flags = (d[4] & 1) ? CAN_MSG_ERR : 0;
    size_t len = n - 5 > 8 ? 8 : n - 5;
    m.len = (uint8_t)len;
    memcpy(m.data, d + 5, len);
    uint32_t ev = can_fault_classify(&m);
    const uint32_t all = CAN_BUS_BUS_OFF | CAN_BUS_PASSIVE | CAN_BUS_WARNING | CAN_BUS_ACTIVE |
                         CAN_BUS_RESTARTED | CAN_BUS_OVERFLOW | CAN_BUS_NO_ACK | CAN_BUS_ERROR;
    CHECK((ev & ~all) == 0);
    if (!(m.flags & CAN_MSG_ERR))
        CHECK(ev == 0);
    if (ev & CAN_BUS_BUS_OFF)
        CHECK(m.id & CANF_ERR_BUSOFF);
    /* controller states come only from a CRTL frame's data[1] */
    if (ev & (CAN_BUS_PASSIVE | CAN_BUS_WARNING | CAN_BUS_ACTIVE | CAN_BUS_OVERFLOW))
        CHECK((m.id & CANF_ERR_CRTL) && len >= 2);
    char buf[96];
    const char *s = can_bus_events_str(ev | le(d, 4), buf, sizeof(buf));
    CHECK(s && strlen(s) < sizeof(buf));
    /* every cause with any node, code and detail fits its line */
    char line[160];
    for (int c = 0; c <= CANF__COUNT; c++) {
        can_fault_event e = { (can_fault_cause)c, d[0], (uint16_t)le(d + 1, 2), le(d + 1, 4), 0,
                              (uint8_t)(d[0] & 7) };
        int w = can_fault_format(&e, line, sizeof(line));
        CHECK(w > 0 && (size_t)w < sizeof(line) && strlen(line) == (size_t)w);
    }
    const char *name = can_node_name(d[0]);
    CHECK(name && name[0]);
    CHECK(can_fault_cause_name((can_fault_cause)(d[1] % (CANF__COUNT + 2))) != NULL);
}

/* ---- can_port_recv / can_port_send through a fake system-call table ---- */

static const uint8_t *raw_in;
static size_t raw_n;
static uint8_t sent[sizeof(struct canfd_frame)];
static size_t sent_n;

static ssize_t fake_recv(int fd, void *buf, size_t len, int flags)
{
    (void)fd;
    (void)flags;
    if (raw_n > len) {
        /* a datagram longer than the buffer: the kernel truncates it */
        memcpy(buf, raw_in, len);
        return (ssize_t)len;
    }
    memcpy(buf, raw_in, raw_n);
    return (ssize_t)raw_n;
}

static ssize_t fake_send(int fd, const void *buf, size_t len, int flags)
{
    (void)fd;
    (void)flags;
    CHECK(len <= sizeof(sent));
    memcpy(sent, buf, len);
    sent_n = len;
    return (ssize_t)len;
}

static void fuzz_recv(const uint8_t *d, size_t n)
{
    can_sys sys = can_sys_libc;
    sys.recv = fake_recv;
    sys.send = fake_send;
    can_port p = { &sys, 3, 1, 7, CANFD_MTU };
    /* a raw socket without CAN XL frames delivers at most CANFD_MTU bytes */
    if (n > sizeof(struct canfd_frame))
        n = sizeof(struct canfd_frame);
    raw_in = d;
    raw_n = n;
    can_msg m;
    memset(&m, 0xA5, sizeof(m));
    int rc = can_port_recv(&p, &m);
    if (n != CAN_MTU && n != CANFD_MTU) {
        CHECK(rc == -EPROTO);
        return;
    }
    struct canfd_frame f;
    memset(&f, 0, sizeof(f));
    memcpy(&f, d, n);
    int fd = n == CANFD_MTU;
    /* a classic frame has at most 8 bytes, an FD frame one of the FD lengths */
    int valid_len = fd ? (f.len <= 64 && can_fd_len_round(f.len) == f.len) : f.len <= 8;
    CHECK((rc == 1) == valid_len);
    if (rc != 1)
        return;
    CHECK(m.len == f.len && memcmp(m.data, f.data, f.len) == 0);
    CHECK(!!(m.flags & CAN_MSG_FD) == fd);
    if (m.flags & CAN_MSG_ERR) {
        CHECK(f.can_id & CAN_ERR_FLAG);
        CHECK(m.id == (f.can_id & CAN_ERR_MASK));
    } else if (f.can_id & CAN_EFF_FLAG) {
        CHECK(m.id == (f.can_id & CAN_EFF_MASK));
    } else {
        CHECK(m.id == (f.can_id & CAN_SFF_MASK));
    }
    /* what came in as a standard data (or error) frame goes out the same */
    if ((f.can_id & CAN_EFF_FLAG) && !(f.can_id & CAN_ERR_FLAG))
        return;
    if (fd && (f.can_id & CAN_RTR_FLAG) && !(f.can_id & CAN_ERR_FLAG))
        return; /* no remote frames in CAN FD: the flag of an FD frame means nothing */
    sent_n = 0;
    CHECK(can_port_send(&p, &m) == 0);
    CHECK(sent_n == n);
    struct canfd_frame g;
    memcpy(&g, sent, sizeof(g));
    canid_t keep = CAN_ERR_FLAG | CAN_RTR_FLAG | CAN_SFF_MASK;
    if (f.can_id & CAN_ERR_FLAG)
        keep = CAN_ERR_FLAG | CAN_ERR_MASK;
    else if (fd)
        keep = CAN_SFF_MASK;
    CHECK(g.can_id == (f.can_id & keep));
    CHECK(g.len == f.len && memcmp(g.data, f.data, f.len) == 0);
    if (fd)
        CHECK((g.flags & CANFD_BRS) == (f.flags & CANFD_BRS));
}

/* INTEGER24, sign-extended here by arithmetic (not by bit masks). */
static int32_t i24(const uint8_t *p)
{
    int32_t u = (int32_t)le(p, 3);
    return u >= 0x800000 ? u - 0x1000000 : u;
}

static void fuzz_maxis_rx(const uint8_t *d, size_t n)
{
    canp_drive_rx rx[6];
    int rc = canp_unpack_maxis_rx(d, (unsigned)n, rx);
    CHECK((rc == 0) == (n >= CANP_MAXIS_RPDO_LEN));
    if (rc != 0) {
        canp_drive_rx zero[6];
        memset(zero, 0, sizeof(zero));
        CHECK(memcmp(rx, zero, sizeof(rx)) == 0);
        return;
    }
    for (int k = 0; k < 6; k++) {
        CHECK(rx[k].controlword == le(d + 5 * k, 2));
        CHECK(rx[k].target_velocity == i24(d + 5 * k + 2));
        CHECK(rx[k].target_velocity >= -0x800000 && rx[k].target_velocity <= 0x7FFFFF);
        /* every axis has the device's servo-ON bit and counter, its own brake bit */
        CHECK(!!(rx[k].pa10 & CANP_PA10_SERVO_ON) == !!(d[30] & 1));
        CHECK(!!(rx[k].pa10 & CANP_PA10_BRAKE_RELEASE) == !!(d[30] & (2u << k)));
        CHECK((rx[k].pa10 & ~(CANP_PA10_SERVO_ON | CANP_PA10_BRAKE_RELEASE)) == 0);
        CHECK(rx[k].counter == d[31]);
    }
    /* re-encoded: the same bytes, except bit 7 of the command byte (no axis
     * 7) and -2^23, which the packer saturates to -(2^23 - 1) */
    uint8_t out[32];
    canp_pack_maxis_rx(rx, out);
    for (int k = 0; k < 6; k++) {
        CHECK(le(out + 5 * k, 2) == le(d + 5 * k, 2));
        int32_t v = i24(d + 5 * k + 2);
        CHECK(i24(out + 5 * k + 2) == (v == -0x800000 ? -0x7FFFFF : v));
    }
    CHECK(out[30] == (d[30] & 0x7F) && out[31] == d[31]);
    /* the packer saturates what does not fit in 24 bits */
    canp_drive_rx big[6];
    memcpy(big, rx, sizeof(big));
    for (int k = 0; k < 6; k++)
        big[k].target_velocity = (int32_t)le(d + 4 * k, 4);
    canp_pack_maxis_rx(big, out);
    for (int k = 0; k < 6; k++) {
        int64_t v = big[k].target_velocity;
        int64_t want = v > 0x7FFFFF ? 0x7FFFFF : (v < -0x7FFFFF ? -0x7FFFFF : v);
        CHECK(i24(out + 5 * k + 2) == want);
    }
}

static void fuzz_maxis_tx(const uint8_t *d, size_t n)
{
    /* the device's TPDO: six axis payloads, each what a drive's TPDO is */
    if (n >= 48) {
        for (int k = 0; k < 6; k++) {
            canp_drive_tx tx;
            CHECK(canp_unpack_drive_tx(d + 8 * k, 8, &tx) == 0);
            CHECK(tx.statusword == le(d + 8 * k, 2));
            CHECK((uint32_t)tx.position == le(d + 8 * k + 2, 4));
            CHECK((uint16_t)tx.velocity == le(d + 8 * k + 6, 2));
        }
    }
    if (n < 4)
        return;
    /* axis k's objects at +k x 0x800: distinct for k = 0..7 and inside 16 bits
     * for the CiA 402 range (0x6000..0x67FF) */
    uint16_t idx = (uint16_t)(0x6000u + (le(d, 2) % 0x800u));
    for (int k = 0; k < 8; k++) {
        CHECK(CANP_AXIS_OBJ(idx, k) == idx + 0x800u * (unsigned)k);
        if (k > 0)
            CHECK(CANP_AXIS_OBJ(idx, k) != CANP_AXIS_OBJ(idx, k - 1));
    }
    /* the device's EMCY: the master's line names the axis it faults */
    can_msg m;
    uint8_t axis = (uint8_t)(d[2] % 7);
    canp_emcy_msg(CANP_NODE_MAXIS, (uint16_t)(le(d, 2) | 1), d[3], 0, &m);
    m.data[CANP_EMCY_AXIS_BYTE] = axis;
    uint16_t code;
    uint8_t reg, detail;
    CHECK(canp_parse_emcy(&m, &code, &reg, &detail) == 0);
    CHECK(code == (uint16_t)(le(d, 2) | 1) && m.data[CANP_EMCY_AXIS_BYTE] == axis);
}

static void fuzz_nmt_hb_sync(const uint8_t *d, size_t n)
{
    if (n < 3)
        return;
    can_msg m;
    canp_nmt_msg(d[0], d[1], &m);
    CHECK(m.id == CANP_COB_NMT && m.len == 2 && m.data[0] == d[0] && m.data[1] == d[1]);
    canp_heartbeat_msg(d[1] & 0x7F, d[2], &m);
    CHECK(m.id == CANP_COB_HEARTBEAT + (d[1] & 0x7Fu) && m.len == 1 && m.data[0] == d[2]);
    canp_sync_msg(d[2], d[0] & 1, &m);
    CHECK(m.id == CANP_COB_SYNC && m.len == 1 && m.data[0] == d[2]);
    uint8_t c = canp_sync_next(d[2]);
    CHECK(c >= 1 && c <= CANP_SYNC_OVERFLOW);
    if (d[2] >= 1 && d[2] < CANP_SYNC_OVERFLOW)
        CHECK(c == d[2] + 1);
    CHECK(can_fd_len_round(d[0]) == 0 || can_fd_len_round(d[0]) >= d[0]);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > 256)
        return 0;
    const uint8_t *d = data + 1;
    size_t n = size - 1;
    switch (data[0] % 10) {
    case 0: fuzz_drive_rx(d, n); break;
    case 1: fuzz_drive_tx(d, n); break;
    case 2: fuzz_fts(d, n); break;
    case 3:
        check_sdo(d, n, 1);
        check_sdo(d, n, 0);
        break;
    case 4: fuzz_emcy(d, n); break;
    case 5: fuzz_error_frame(d, n); break;
    case 6: fuzz_recv(d, n); break;
    case 7: fuzz_nmt_hb_sync(d, n); break;
    case 8: fuzz_maxis_rx(d, n); break;
    default: fuzz_maxis_tx(d, n); break;
    }
    return 0;
}
