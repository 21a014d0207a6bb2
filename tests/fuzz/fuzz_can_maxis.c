/*
 * fuzz_can_maxis.c - libFuzzer harness for pa10-sim's multi-axis device
 * (sim_hal/pa10-sim/maxis_node.c through bus_sim.c, the `ideal` plant,
 * CAN FD): the multi-axis profile's frames from a master that the fuzzer
 * plays (docs/can-profile.md, "The multi-axis profile"). Built with clang,
 * ASan and UBSan (mk/fuzz.mk); seeds in tests/fuzz/can_maxis/corpus
 * (tests/fuzz/can_maxis/seeds.py), regressions in tests/fuzz/can_maxis/regress.
 *
 * Each input opens a fresh bus (the device on node 1, the FT sensor on node
 * 16). First byte: bit 0 an NMT start of all nodes first. Then records:
 *   [h & 3 = 0] [id lo] [id hi] [len] [data]   a frame to the nodes (11-bit id;
 *        h bit 5 CAN FD, bit 6 len as is (else reduced to a valid length))
 *   [h & 3 = 1] [k] [o] [sub] [cs] [4 bytes]   an SDO request to the device for
 *        object o (of the list below) of axis k (0..7: CANP_AXIS_OBJ, +k x 0x800),
 *        cs bit 0: download of the 4 bytes, else upload
 *   [h & 3 = 2] [c]   a SYNC with counter c
 *   [h & 3 = 3] [t]   t ms of wall-clock time pass (heartbeats)
 *
 * Besides not crashing, after every record:
 *   - every frame the nodes send has a valid length for its format; an SDO
 *     answer is 8 bytes; the device's TPDO (0x181) is one CAN FD frame of 48
 *     bytes whose axis k part (bytes 8k..8k+7: statusword, position,
 *     16-bit velocity, read here byte by byte) is axis k's state; the
 *     device's EMCY (0x81) is 8 bytes and names an axis 1..6 (or 0) in byte 4;
 *   - an expedited SDO request (8 bytes, initiate upload or download) to the
 *     device gets exactly one answer unless the device is STOPPED, for the
 *     same index and sub-index;
 *   - an upload of axis k's device type (0x67FF + k x 0x800) answers
 *     CiA 402's 0x00020192 for k < 6 and aborts for k = 6, 7 (no such axis);
 *     an upload of axis k's statusword (0x6041 + k x 0x800) answers that
 *     axis's statusword;
 *   - one RPDO is one set point for all six axes: after a frame to 0x201,
 *     either every axis took it (its target velocity is the frame's INTEGER24
 *     at 5k+2, sign-extended here) or none changed.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_pdo.h"
#include "can_profile.h"
#include "hal_registry.h"
#include "pa10-sim/bus_sim.h"

#define CHECK(x)                                                                   \
    do {                                                                           \
        if (!(x)) {                                                                \
            fprintf(stderr, "fuzz_can_maxis: %s:%d: check failed: %s\n", __FILE__, \
                    __LINE__, #x);                                                 \
            abort();                                                               \
        }                                                                          \
    } while (0)

static bus_sim sim;
static uint64_t now_ns_v;

/* An independent little-endian read. */
static uint32_t le(const uint8_t *p, int n)
{
    uint32_t v = 0;
    for (int i = n - 1; i >= 0; i--)
        v = v * 256u + p[i];
    return v;
}

static int valid_len(const can_msg *m)
{
    if (m->flags & CAN_MSG_FD)
        return m->len <= 64 && can_fd_len_round(m->len) == m->len;
    return m->len <= 8;
}

/* Objects an SDO record can address (per axis at +k x 0x800, or the device's). */
static const uint16_t objs[] = {
    CANP_OD_AXIS_DEVICE_TYPE, CANP_OD_STATUSWORD,     CANP_OD_CONTROLWORD,
    CANP_OD_POSITION_ACTUAL,  CANP_OD_TARGET_VELOCITY_24, 0x60FFu, 0x6060u, 0x6061u,
    CANP_OD_MAXIS_COMMAND,    CANP_OD_MAXIS_COUNTER,  0x1000u, 0x1018u, 0x1400u, 0x1600u,
    0x1800u, 0x1A00u, 0x1006u, 0x1017u, 0x2000u, 0x2001u,
};
#define NOBJ (sizeof(objs) / sizeof(objs[0]))

typedef struct {
    int sdo_req;            /* an expedited request was sent: index, sub */
    uint16_t index;
    uint8_t sub, upload;
    int stopped;            /* the device was STOPPED when it came */
} expect;

/* Pops and checks every frame the nodes send. */
static void drain(const expect *e)
{
    can_msg m;
    int answers = 0;
    while (bus_sim_pop(&sim, &m)) {
        if (m.flags & CAN_MSG_ERR)
            continue;
        CHECK(valid_len(&m));
        if (m.id == CANP_COB_TPDO1 + CANP_NODE_MAXIS) {
            CHECK(m.len == 48 && (m.flags & CAN_MSG_FD));
            for (int k = 0; k < MAXIS_AXES; k++) {
                const drive_node *d = &sim.drive[k];
                CHECK(le(m.data + 8 * k, 2) == d->sw);
                CHECK((int32_t)le(m.data + 8 * k + 2, 4) == d->pos);
                CHECK((int16_t)le(m.data + 8 * k + 6, 2) == d->vel16);
            }
        } else if (m.id == CANP_COB_EMCY + CANP_NODE_MAXIS) {
            CHECK(m.len == 8 && m.data[CANP_EMCY_AXIS_BYTE] <= MAXIS_AXES);
        } else if (m.id == CANP_COB_SDO_TX + CANP_NODE_MAXIS) {
            CHECK(m.len == 8);
            answers++;
            if (e->sdo_req) {
                CHECK(le(m.data + 1, 2) == e->index && m.data[3] == e->sub);
                uint8_t cs = m.data[0] >> 5;
                unsigned k = (unsigned)(e->index - CANP_OD_AXIS_DEVICE_TYPE) / CANP_AXIS_OFFSET;
                if (e->upload && (e->index - CANP_OD_AXIS_DEVICE_TYPE) % CANP_AXIS_OFFSET == 0 &&
                    e->index >= CANP_OD_AXIS_DEVICE_TYPE && e->sub == 0) {
                    if (k < MAXIS_AXES)
                        CHECK(cs == 2 && le(m.data + 4, 4) == CANP_DRIVE_DEVICE_TYPE);
                    else
                        CHECK(cs == 4); /* abort: no such axis */
                }
                k = (unsigned)(e->index - CANP_OD_STATUSWORD) / CANP_AXIS_OFFSET;
                if (e->upload && e->index >= CANP_OD_STATUSWORD &&
                    (e->index - CANP_OD_STATUSWORD) % CANP_AXIS_OFFSET == 0 && e->sub == 0 && k < MAXIS_AXES &&
                    cs == 2)
                    CHECK(le(m.data + 4, 2) == sim.drive[k].sw);
                if (e->upload && e->index >= CANP_OD_STATUSWORD &&
                    (e->index - CANP_OD_STATUSWORD) % CANP_AXIS_OFFSET == 0 && e->sub == 0 && k < MAXIS_AXES)
                    CHECK(cs == 2);
            }
        } else if (m.id == CANP_COB_HEARTBEAT + CANP_NODE_MAXIS) {
            CHECK(m.len == 1);
        } else {
            /* nodes 2..6 do not exist in this profile */
            uint32_t node = m.id & 0x7Fu;
            CHECK(node == CANP_NODE_FTS || node == CANP_NODE_MAXIS);
        }
    }
    if (e->sdo_req)
        CHECK(answers == (e->stopped ? 0 : 1));
}

static void send(const can_msg *m, const expect *e)
{
    bus_sim_rx(&sim, m, now_ns_v);
    drain(e);
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > 4096)
        return 0;
    bus_sim_options o;
    memset(&o, 0, sizeof(o));
    o.backend = "ideal";
    const double q0_deg[6] = { 0, 30, 90, 0, 60, 0 };
    for (int i = 0; i < 6; i++)
        o.q0[i] = q0_deg[i] * M_PI / 180.0;
    o.seed = 1;
    o.fd_frames = 1;
    o.multi_axis = 1;
    o.lockstep = 1;
    char err[200];
    memset(&sim, 0, sizeof(sim));
    static fi_event none[1];
    CHECK(bus_sim_open(&sim, &o, none, 0, err, sizeof err) == 0);
    now_ns_v = 1000000000ull;
    expect none_e;
    memset(&none_e, 0, sizeof(none_e));
    if (data[0] & 1) {
        can_msg m;
        canp_nmt_msg(CANP_NMT_START, 0, &m);
        send(&m, &none_e);
    }
    size_t i = 1;
    while (i < size) {
        uint8_t h = data[i++];
        can_msg m;
        memset(&m, 0, sizeof(m));
        expect e = none_e;
        switch (h & 3) {
        case 0: {
            if (i + 3 > size)
                goto end;
            m.id = (data[i] | ((uint32_t)data[i + 1] << 8)) & 0x7FFu;
            uint8_t len = data[i + 2];
            i += 3;
            int fd = !!(h & 32);
            if (!(h & 64))
                len = fd ? can_fd_len_round(len % 65) : (uint8_t)(len % 9);
            if (len > 64)
                len = 64;
            m.len = len;
            m.flags = fd ? (CAN_MSG_FD | CAN_MSG_BRS) : 0;
            size_t take = len;
            if (take > size - i)
                take = size - i;
            memcpy(m.data, data + i, take);
            i += take;
            int32_t before[MAXIS_AXES];
            for (int k = 0; k < MAXIS_AXES; k++)
                before[k] = sim.drive[k].target_vel;
            send(&m, &e);
            if (m.id == CANP_COB_RPDO1 + CANP_NODE_MAXIS) {
                int took = 0, same = 0;
                for (int k = 0; k < MAXIS_AXES; k++) {
                    uint32_t u = le(m.data + 5 * k + 2, 3);
                    int32_t v = (u & 0x800000u) ? (int32_t)u - 0x1000000 : (int32_t)u;
                    int now = sim.drive[k].target_vel;
                    if (m.len >= CANP_MAXIS_RPDO_LEN && now == v)
                        took++;
                    if (now == before[k])
                        same++;
                }
                CHECK(took == MAXIS_AXES || same == MAXIS_AXES);
            }
            break;
        }
        case 1: {
            if (i + 8 > size)
                goto end;
            unsigned k = data[i] & 7u;
            uint16_t idx = objs[data[i + 1] % NOBJ];
            /* the axis objects: CiA 402's and 0x2000..0x2004 (not the device's 0x2010/11) */
            if (idx >= 0x6000u || (idx >= 0x2000u && idx <= CANP_OD_TARGET_VELOCITY_24))
                idx = CANP_AXIS_OBJ(idx, k);
            uint8_t sub = data[i + 2], cs = data[i + 3];
            m.id = CANP_COB_SDO_RX + CANP_NODE_MAXIS;
            m.len = 8;
            m.data[0] = (cs & 1) ? 0x23 : 0x40; /* expedited download of 4 bytes / upload */
            m.data[1] = (uint8_t)idx;
            m.data[2] = (uint8_t)(idx >> 8);
            m.data[3] = sub;
            memcpy(m.data + 4, data + i + 4, 4);
            i += 8;
            e.sdo_req = 1;
            e.index = idx;
            e.sub = sub;
            e.upload = !(cs & 1);
            e.stopped = sim.dev.base.nmt == CANP_NMT_STOPPED;
            send(&m, &e);
            break;
        }
        case 2:
            if (i >= size)
                goto end;
            canp_sync_msg(data[i++], 1, &m);
            send(&m, &e);
            break;
        default:
            if (i >= size)
                goto end;
            now_ns_v += (uint64_t)data[i++] * 1000000ull;
            bus_sim_tick(&sim, now_ns_v);
            drain(&e);
            break;
        }
    }
end:
    bus_sim_close(&sim);
    return 0;
}
