/*
 * pa10_can.c - the `pa10_can` HAL instance: a small CiA 301/402 master for
 * the PA10-6C's six joint drives and its FT sensor node (see pa10_can.h,
 * proto/can_profile.h and docs/can-profile.md).
 *
 * States of the instance:
 *
 *   [closed] --open(): NMT reset node, boot-up of all 7 nodes, SDO
 *              configuration + identity/mode checks, NMT start, heartbeats
 *              say operational, start-up cycle (servo-off set points +
 *              SYNC) answered by every node's TPDOs--> [cyclic]
 *   [cyclic]  each cycle: robot_read (drain the socket; per node: fresh
 *              TPDO?, EMCY?, heartbeat age?, NMT state?; latch the first
 *              cause) ... robot_write (RPDOs with the next controlword of
 *              the CiA 402 machine, servo-ON and brake bits, then SYNC)
 *   [cyclic]  --close(): servos off + brakes (RPDO + SYNC), NMT
 *              pre-operational--> [closed]
 *
 * A latched cause per node stays until robot_clear_fault() (RESET) finds
 * that node communicating again: the first cause is what a person has to
 * read, and a fault that clears itself would hide it. A drive that is in
 * FAULT gets one controlword with the fault reset bit after the clear.
 *
 * The multi-axis profile (spec multi_axis): the six joints are the axes of
 * one device, node 1. The six node_links stay (one per joint: feedback,
 * freshness by each axis's own SYNC echo, latch, controlword); they share
 * the node's heartbeat, NMT state and the one SDO script, and one TPDO
 * fills all six.
 *
 * Real-time: robot_read/write, fts_read never allocate or print and do not
 * block (MSG_DONTWAIT), except in the lockstep mode (pa10_can.h). open and
 * close print their diagnostics to stderr. Everything lives in one static
 * data block.
 */
#include "pa10_can.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "can_cia402.h"
#include "can_pdo.h"
#include "can_profile.h"
#include "can_sdo.h"
#include "hal_registry.h"

_Static_assert(HAL_NJ == CANP_NUM_DRIVES, "one drive per joint");
_Static_assert(HAL_WATCHDOG_CYCLES == CANP_WATCHDOG_CYCLES, "the PA10's 3 missed cycles");

#define MAX_STEPS 160
#define RX_BUDGET 256            /* frames taken per drain: a flood cannot stretch the cycle */

/* ---- one CANopen node as the master sees it ---------------------------------------------- */

typedef struct {
    uint8_t node;
    uint8_t axis;                /* multi-axis device: 1..6; 0: a node of its own */
    canp_drive_tx fb;            /* the last fresh feedback (drives) */
    uint8_t fresh;               /* a TPDO answering the last SYNC arrived */
    uint8_t stale_seen;          /* a TPDO answering an older SYNC arrived */
    uint32_t missed;             /* consecutive cycles without a fresh TPDO */
    uint64_t hb_ns;              /* last heartbeat (or start of monitoring) */
    uint8_t nmt;                 /* NMT state of the last heartbeat */
    uint8_t hb_seen;             /* a heartbeat since the last NMT command */
    uint8_t booted;              /* a boot-up message since the last reset */
    uint8_t emcy_pending;        /* an EMCY (code != 0) since the last evaluation */
    uint16_t emcy_code;
    uint16_t cw_prev;
    uint8_t reset_pending;       /* send a fault reset (RESET was taken) */
    can_fault_event latch;       /* cause CANF_NONE: nothing latched */
    uint32_t serial;
    /* SDO mailbox (start-up) */
    uint8_t sdo_have;
    can_sdo sdo_rsp;
} node_link;

/* One step of a node's start-up configuration. */
enum { STEP_WRITE, STEP_CHECK, STEP_STORE };

typedef struct {
    uint8_t op, size, sub;
    uint16_t index;
    uint32_t value, mask;
    uint32_t *store;
    const char *what;
} cfg_step;

typedef struct {
    node_link *link;
    cfg_step s[MAX_STEPS];
    int n, i;
    int waiting;
    uint64_t deadline_ns;
} cfg_script;

typedef struct {
    pa10_can_spec spec;
    can_port port;
    double period;               /* [s] */
    uint32_t period_us;
    node_link drive[CANP_NUM_DRIVES];
    node_link fts;
    canp_fts_tx fts_cur;         /* being assembled from TPDO1 + TPDO2 */
    uint8_t fts_halves;
    canp_fts_tx fts_last;        /* the last complete, fresh sample */
    uint32_t fts_seq, fts_seq_read;
    uint64_t fts_stamp_ns;
    double fts_scale[6];
    uint32_t fts_scale_bits[6];
    uint32_t init_sw[CANP_NUM_DRIVES], init_pos[CANP_NUM_DRIVES], init_vel[CANP_NUM_DRIVES];
    uint8_t sync_counter;        /* of the last SYNC sent (0: none yet) */
    uint8_t set_counter;
    uint8_t sync_outstanding;    /* a SYNC was sent since the last evaluation */
    uint8_t fts_every;           /* the FT sample answers every n-th SYNC (1 up to 1 kHz) */
    uint8_t fts_due;             /* ... and the last SYNC is one of them */
    uint64_t cycle;
    uint64_t t0_ns;
    uint8_t bus_off, passive;
    can_fault_event bus_latch;
    can_fault_event log[PA10_CAN_MAX_LOG];
    int nlog, log_lost;
    pa10_can_stats stats;
    cfg_script script[CANP_NUM_NODES];
    int nscripts;
} pa10_data;

static pa10_data pa10_state;
static const can_sys *pa10_sys;

void pa10_can_set_sys(const can_sys *sys)
{
    pa10_sys = sys;
}

/* ---- the interface specification ----------------------------------------------------------- */

int pa10_can_parse_spec(const char *s, pa10_can_spec *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof(*out));
    if (!s || !s[0]) {
        snprintf(err, errlen,
                 "no CAN interface given (--can IFACE[,fd][,lockstep][,per_joint|,multi_axis])");
        return -1;
    }
    const char *comma = strchr(s, ',');
    size_t n = comma ? (size_t)(comma - s) : strlen(s);
    if (n == 0 || n >= sizeof(out->iface)) {
        snprintf(err, errlen, "CAN interface name in '%s' is empty or longer than %d characters",
                 s, (int)sizeof(out->iface) - 1);
        return -1;
    }
    memcpy(out->iface, s, n);
    out->iface[n] = '\0';
    while (comma) {
        const char *opt = comma + 1;
        comma = strchr(opt, ',');
        size_t m = comma ? (size_t)(comma - opt) : strlen(opt);
        if (m == 2 && strncmp(opt, "fd", 2) == 0)
            out->fd = 1;
        else if (m == 8 && strncmp(opt, "lockstep", 8) == 0)
            out->lockstep = 1;
        else if (m == 10 && strncmp(opt, "multi_axis", 10) == 0)
            out->multi_axis = 1;
        else if (m == 9 && strncmp(opt, "per_joint", 9) == 0)
            out->multi_axis = 0;
        else {
            snprintf(err, errlen,
                     "unknown CAN option '%.*s' in '%s' (known: fd, lockstep, per_joint, "
                     "multi_axis)",
                     (int)m, opt, s);
            return -1;
        }
    }
    if (out->multi_axis && !out->fd) {
        snprintf(err, errlen,
                 "'%s': the multi_axis profile needs CAN FD (its PDOs are 48 bytes): add ,fd", s);
        return -1;
    }
    return 0;
}

/* ---- helpers ------------------------------------------------------------------------------- */

static uint64_t now_ns(pa10_data *d)
{
    return can_port_now_ns(&d->port);
}

static void log_event(pa10_data *d, const can_fault_event *e)
{
    if (d->nlog < PA10_CAN_MAX_LOG)
        d->log[d->nlog++] = *e;
    else
        d->log_lost++;
}

/* Latches the first cause of a node (later causes are not kept: see the
 * header of this file). */
static void latch(pa10_data *d, node_link *l, can_fault_cause cause, uint16_t code, uint32_t detail)
{
    if (l->latch.cause != CANF_NONE)
        return;
    l->latch.cause = cause;
    l->latch.node = l->node;
    l->latch.axis = l->axis;
    l->latch.code = code;
    l->latch.detail = detail;
    l->latch.cycle = d->cycle;
    log_event(d, &l->latch);
}

static void latch_bus(pa10_data *d, can_fault_cause cause, uint32_t detail)
{
    if (d->bus_latch.cause != CANF_NONE)
        return;
    d->bus_latch.cause = cause;
    d->bus_latch.node = 0;
    d->bus_latch.code = 0;
    d->bus_latch.detail = detail;
    d->bus_latch.cycle = d->cycle;
    log_event(d, &d->bus_latch);
}

static int send_msg(pa10_data *d, const can_msg *m)
{
    int rc = can_port_send(&d->port, m);
    if (rc < 0) {
        d->stats.tx_errors++;
        latch_bus(d, CANF_TX_FAILED, (uint32_t)-rc);
        return rc;
    }
    d->stats.tx_frames++;
    return 0;
}

static node_link *link_of(pa10_data *d, uint8_t node)
{
    if (d->spec.multi_axis && node >= 1 && node <= CANP_NUM_DRIVES)
        return node == CANP_NODE_MAXIS ? &d->drive[0] : NULL;
    if (node >= 1 && node <= CANP_NUM_DRIVES)
        return &d->drive[node - 1];
    if (node == CANP_NODE_FTS)
        return &d->fts;
    return NULL;
}

/* ---- receiving ----------------------------------------------------------------------------- */

static void on_error_frame(pa10_data *d, const can_msg *m)
{
    uint32_t ev = can_fault_classify(m);
    d->stats.error_frames++;
    d->stats.bus_events |= ev;
    if (ev & CAN_BUS_BUS_OFF) {
        d->bus_off = 1;
        latch_bus(d, CANF_BUS_OFF, 0);
    }
    if (ev & CAN_BUS_RESTARTED)
        d->bus_off = 0;
    if (ev & CAN_BUS_PASSIVE) {
        d->passive = 1;
        latch_bus(d, CANF_ERROR_PASSIVE, 0);
    }
    if (ev & (CAN_BUS_ACTIVE | CAN_BUS_RESTARTED))
        d->passive = 0;
}

static void on_drive_tpdo(pa10_data *d, node_link *l, const can_msg *m)
{
    canp_drive_tx tx;
    if (canp_unpack_drive_tx(m->data, m->len, &tx) != 0) {
        d->stats.rx_other++;
        return;
    }
    uint8_t echo = (uint8_t)((tx.statusword & CANP_SW_SYNC_ECHO_MASK) >> CANP_SW_SYNC_ECHO_SHIFT);
    if (d->sync_counter != 0 && echo == (d->sync_counter & 3u)) {
        l->fb = tx;
        l->fresh = 1;
    } else {
        l->stale_seen = 1;
    }
}

/* The multi-axis device's TPDO: six per-axis payloads, each fresh by its
 * own SYNC echo (an axis that stopped updating shows as stale). */
static void on_maxis_tpdo(pa10_data *d, const can_msg *m)
{
    if (m->len != CANP_GROUP_RPDO_LEN) {
        d->stats.rx_other++;
        return;
    }
    for (int j = 0; j < CANP_NUM_DRIVES; j++) {
        can_msg one;
        memset(&one, 0, sizeof(one));
        one.id = m->id;
        one.len = CANP_DRIVE_PDO_LEN;
        memcpy(one.data, m->data + CANP_DRIVE_PDO_LEN * j, CANP_DRIVE_PDO_LEN);
        on_drive_tpdo(d, &d->drive[j], &one);
    }
}

static void fts_complete(pa10_data *d)
{
    if (d->fts_cur.sample == d->sync_counter && d->sync_counter != 0) {
        d->fts_last = d->fts_cur;
        d->fts_seq++;
        d->fts_stamp_ns = d->spec.lockstep ? d->cycle * (uint64_t)d->period_us * 1000u
                                           : now_ns(d) - d->t0_ns;
        d->fts.fresh = 1;
    } else {
        d->fts.stale_seen = 1;
    }
    d->fts_halves = 0;
}

static void on_fts_tpdo(pa10_data *d, int which, const can_msg *m)
{
    if (which == 1 && m->len >= CANP_FTS_FD_LEN) {
        if (canp_unpack_fts_fd(m->data, m->len, &d->fts_cur) == 0)
            fts_complete(d);
        return;
    }
    canp_fts_tx half;
    memset(&half, 0, sizeof(half));
    int rc = which == 1 ? canp_unpack_fts_tpdo1(m->data, m->len, &half)
                        : canp_unpack_fts_tpdo2(m->data, m->len, &half);
    if (rc != 0) {
        d->stats.rx_other++;
        return;
    }
    if (d->fts_halves == 0 || half.sample != d->fts_cur.sample) {
        d->fts_halves = 0;
        d->fts_cur.sample = half.sample;
    }
    if (which == 1) {
        memcpy(d->fts_cur.raw, half.raw, 3 * sizeof(half.raw[0]));
        d->fts_cur.status = half.status;
        d->fts_halves |= 1;
    } else {
        memcpy(d->fts_cur.raw + 3, half.raw + 3, 3 * sizeof(half.raw[0]));
        d->fts_cur.switches = half.switches;
        d->fts_halves |= 2;
    }
    if (d->fts_halves == 3)
        fts_complete(d);
}

static void dispatch(pa10_data *d, const can_msg *m)
{
    d->stats.rx_frames++;
    if (m->flags & CAN_MSG_ERR) {
        on_error_frame(d, m);
        return;
    }
    /* A remote frame (a request, no data of its own) and an extended id are
     * never a node's answer: the socket's filters drop them, and so does
     * this (a socket without filters took an RTR to 0x183 as E1's TPDO). */
    if ((m->flags & CAN_MSG_RTR) || m->id > 0x7FFu) {
        d->stats.rx_other++;
        return;
    }
    uint32_t fn = m->id & 0x780u;
    uint8_t node = (uint8_t)(m->id & 0x7Fu);
    node_link *l = link_of(d, node);
    if (!l) {
        d->stats.rx_other++;
        return;
    }
    switch (fn) {
    case CANP_COB_TPDO1:
        if (l == &d->fts)
            on_fts_tpdo(d, 1, m);
        else if (d->spec.multi_axis)
            on_maxis_tpdo(d, m);
        else
            on_drive_tpdo(d, l, m);
        return;
    case CANP_COB_TPDO2:
        if (l == &d->fts)
            on_fts_tpdo(d, 2, m);
        else
            d->stats.rx_other++;
        return;
    case CANP_COB_EMCY: {
        uint16_t code;
        uint8_t reg, detail;
        if (canp_parse_emcy(m, &code, &reg, &detail) == 0 && code != CANP_EMCY_NONE) {
            if (l != &d->fts && d->spec.multi_axis) {
                /* the device names the axis; 0 (or nonsense): the whole device */
                uint8_t axis = m->data[CANP_EMCY_AXIS_BYTE];
                for (int j = 0; j < CANP_NUM_DRIVES; j++)
                    if (axis == 0 || axis > CANP_NUM_DRIVES || axis == j + 1) {
                        d->drive[j].emcy_pending = 1;
                        d->drive[j].emcy_code = code;
                    }
            } else {
                l->emcy_pending = 1;
                l->emcy_code = code;
            }
        }
        return;
    }
    case CANP_COB_HEARTBEAT: {
        if (m->len < 1)
            return;
        /* the multi-axis device's heartbeat is every axis's */
        int n = (l != &d->fts && d->spec.multi_axis) ? CANP_NUM_DRIVES : 1;
        uint64_t t = now_ns(d);
        for (int k = 0; k < n; k++, l++) {
            l->nmt = m->data[0];
            if (l->nmt == CANP_NMT_BOOTUP)
                l->booted = 1;
            else
                l->hb_seen = 1;
            l->hb_ns = t;
        }
        return;
    }
    case CANP_COB_SDO_TX:
        if (can_sdo_decode_response(m->data, m->len, &l->sdo_rsp) == 0)
            l->sdo_have = 1;
        return;
    default:
        d->stats.rx_other++;
        return;
    }
}

static void drain(pa10_data *d)
{
    can_msg m;
    for (int k = 0; k < RX_BUDGET; k++) {
        int rc = can_port_recv(&d->port, &m);
        if (rc <= 0)
            return;
        dispatch(d, &m);
    }
}

/* Waits (blocking) until pred() holds or timeout_ms passed; 1 if it holds. */
static int wait_until(pa10_data *d, int (*pred)(pa10_data *), int timeout_ms)
{
    uint64_t deadline = now_ns(d) + (uint64_t)timeout_ms * 1000000ull;
    for (;;) {
        drain(d);
        if (pred(d))
            return 1;
        uint64_t now = now_ns(d);
        if (now >= deadline)
            return 0;
        int left = (int)((deadline - now + 999999ull) / 1000000ull);
        if (can_port_wait(&d->port, left) < 0)
            return pred(d);
    }
}

/* ---- the cyclic evaluation ------------------------------------------------------------------ */

static int lost(const node_link *l)
{
    return l->missed >= CANP_TPDO_MISS_LIMIT;
}

static int all_answered(pa10_data *d)
{
    if (d->bus_off)
        return 1;
    for (int j = 0; j < CANP_NUM_DRIVES; j++)
        if (!d->drive[j].fresh && !lost(&d->drive[j]))
            return 0;
    return !d->fts_due || d->fts.fresh || lost(&d->fts);
}

static int all_answered_strict(pa10_data *d)
{
    for (int j = 0; j < CANP_NUM_DRIVES; j++)
        if (!d->drive[j].fresh)
            return 0;
    return d->fts.fresh;
}

static void evaluate(pa10_data *d, node_link *l, uint64_t now, int is_drive, int expected)
{
    if (d->sync_outstanding && expected) {
        if (l->fresh) {
            l->missed = 0;
        } else {
            l->missed++;
            d->stats.tpdo_late++;
            if (l->missed == CANP_TPDO_MISS_LIMIT)
                latch(d, l, l->stale_seen ? CANF_TPDO_STALE : CANF_TPDO_MISSING, 0, l->missed);
        }
    }
    if (l->emcy_pending) {
        l->emcy_pending = 0;
        latch(d, l, l->emcy_code == CANP_EMCY_RPDO_TIMEOUT ? CANF_WATCHDOG : CANF_EMCY,
              l->emcy_code, 0);
    }
    if (is_drive && l->fresh && (l->fb.statusword & CANP_SW_FAULT) && !l->reset_pending)
        latch(d, l, CANF_DRIVE_FAULT, 0, 0);
    uint64_t age = now > l->hb_ns ? now - l->hb_ns : 0;
    if (age > (uint64_t)CANP_HB_CONSUMER_MS * 1000000ull)
        latch(d, l, CANF_HEARTBEAT_LOST, 0, (uint32_t)(age / 1000000ull));
    if (l->booted)
        latch(d, l, CANF_BOOTUP, CANP_NMT_BOOTUP, 0);
    else if (l->hb_seen && l->nmt != CANP_NMT_OPERATIONAL)
        latch(d, l, CANF_NMT_STATE, l->nmt, 0);
}

static int pa10_robot_read(hal_instance *inst, hal_robot_state *st)
{
    pa10_data *d = inst->data;
    if (d->spec.lockstep && d->sync_outstanding && !d->bus_off) {
        uint64_t deadline = now_ns(d) + (uint64_t)PA10_CAN_LOCKSTEP_TIMEOUT_MS * 1000000ull;
        drain(d);
        while (!all_answered(d)) {
            uint64_t now = now_ns(d);
            if (now >= deadline) {
                d->stats.lockstep_timeouts++;
                break;
            }
            int left = (int)((deadline - now + 999999ull) / 1000000ull);
            if (can_port_wait(&d->port, left) < 0)
                break;
            drain(d);
        }
    }
    drain(d);
    uint64_t now = now_ns(d);
    for (int j = 0; j < CANP_NUM_DRIVES; j++)
        evaluate(d, &d->drive[j], now, 1, 1);
    evaluate(d, &d->fts, now, 0, d->fts_due);
    d->sync_outstanding = 0;

    memset(st, 0, sizeof(*st));
    for (int j = 0; j < CANP_NUM_DRIVES; j++) {
        const node_link *l = &d->drive[j];
        st->q[j] = canp_pos_to_rad(l->fb.position);
        st->qd[j] = canp_vel16_to_rads(l->fb.velocity);
        st->tau[j] = 0.0;
        uint32_t bits = 0;
        if (cia402_from_statusword(l->fb.statusword) == CIA402_OPERATION_ENABLED)
            bits |= HAL_DRV_SERVO_ON;
        if (l->fb.statusword & CANP_SW_BRAKE_APPLIED)
            bits |= HAL_DRV_BRAKE_ON;
        if (l->fb.statusword & CANP_SW_INTERNAL_LIMIT)
            bits |= HAL_DRV_LIMIT;
        if (l->latch.cause == CANF_WATCHDOG)
            bits |= HAL_DRV_WATCHDOG;
        else if (l->latch.cause != CANF_NONE)
            bits |= HAL_DRV_FAULT;
        st->drive[j] = bits;
    }
    st->stamp_ns = d->spec.lockstep ? d->cycle * (uint64_t)d->period_us * 1000u : now - d->t0_ns;
    return d->bus_off ? HAL_EIO : HAL_OK;
}

static int send_cycle(pa10_data *d, const hal_robot_command *c)
{
    int failed = 0;
    d->set_counter++;
    canp_drive_rx rx[CANP_NUM_DRIVES];
    for (int j = 0; j < CANP_NUM_DRIVES; j++) {
        node_link *l = &d->drive[j];
        cia402_state s = cia402_from_statusword(l->fb.statusword);
        cia402_state target = c->servo_on ? CIA402_OPERATION_ENABLED : CIA402_READY_TO_SWITCH_ON;
        int reset = l->reset_pending && s == CIA402_FAULT && !(l->cw_prev & CANP_CW_FAULT_RESET);
        rx[j].controlword = cia402_next_controlword(s, target, reset);
        if (reset || s != CIA402_FAULT)
            l->reset_pending = 0;
        l->cw_prev = rx[j].controlword;
        rx[j].target_velocity = c->servo_on ? canp_rads_to_vel(c->qd[j]) : 0;
        rx[j].pa10 = (uint8_t)((c->servo_on ? CANP_PA10_SERVO_ON : 0) |
                               (c->brake_release[j] ? CANP_PA10_BRAKE_RELEASE : 0));
        rx[j].counter = d->set_counter;
    }
    can_msg m;
    if (d->spec.fd) {
        /* per joint: the group RPDO 0x200 that every drive maps its slot
         * of; multi-axis: the device's own RPDO1 with the same six slots */
        memset(&m, 0, sizeof(m));
        m.flags = CAN_MSG_FD | CAN_MSG_BRS;
        if (d->spec.multi_axis) {
            m.id = CANP_COB_RPDO1 + CANP_NODE_MAXIS;
            m.len = CANP_MAXIS_RPDO_LEN;
            canp_pack_maxis_rx(rx, m.data);
        } else {
            m.id = CANP_COB_RPDO_GROUP;
            m.len = CANP_GROUP_RPDO_LEN;
            for (int j = 0; j < CANP_NUM_DRIVES; j++)
                canp_pack_drive_rx(&rx[j], m.data + 8 * j);
        }
        failed |= send_msg(d, &m) != 0;
    } else {
        for (int j = 0; j < CANP_NUM_DRIVES; j++) {
            memset(&m, 0, sizeof(m));
            m.id = CANP_COB_RPDO1 + CANP_NODE_DRIVE(j);
            m.len = CANP_DRIVE_PDO_LEN;
            canp_pack_drive_rx(&rx[j], m.data);
            failed |= send_msg(d, &m) != 0;
        }
    }
    /* the SYNC last: the drives act on the set points received before it */
    d->sync_counter = canp_sync_next(d->sync_counter);
    /* the FT node's SYNC start value is 1 and n divides 240: it answers the
     * SYNCs with counter 1, 1 + n, ... */
    d->fts_due = d->fts_every <= 1 || (d->sync_counter - 1u) % d->fts_every == 0;
    canp_sync_msg(d->sync_counter, d->spec.fd, &m);
    for (int j = 0; j < CANP_NUM_DRIVES; j++)
        d->drive[j].fresh = d->drive[j].stale_seen = 0;
    d->fts.fresh = d->fts.stale_seen = 0;
    d->fts_halves = 0;
    failed |= send_msg(d, &m) != 0;
    d->sync_outstanding = 1;
    d->cycle++;
    d->stats.cycles++;
    return failed;
}

static int pa10_robot_write(hal_instance *inst, const hal_robot_command *c)
{
    pa10_data *d = inst->data;
    if (d->bus_off)
        return HAL_EIO;
    int failed = send_cycle(d, c);
    return (failed || d->passive) ? HAL_EIO : HAL_OK;
}

/* A node may have its latch cleared if it talks again: TPDOs of the last
 * cycle, a recent heartbeat, operational. */
static int healthy(pa10_data *d, const node_link *l, uint64_t now)
{
    (void)d;
    uint64_t age = now > l->hb_ns ? now - l->hb_ns : 0;
    return !lost(l) && l->missed == 0 && age <= (uint64_t)CANP_HB_CONSUMER_MS * 1000000ull &&
           l->nmt == CANP_NMT_OPERATIONAL && !l->booted;
}

static int pa10_clear_fault(hal_instance *inst)
{
    pa10_data *d = inst->data;
    if (d->bus_off || d->passive)
        return HAL_EIO;
    uint64_t now = now_ns(d);
    for (int j = 0; j < CANP_NUM_DRIVES; j++)
        if (!healthy(d, &d->drive[j], now))
            return HAL_EIO;
    /* an FT sensor that faulted must be back too: otherwise the RESET would
     * be taken and the fault come again with the next START */
    if (d->fts.latch.cause != CANF_NONE && !healthy(d, &d->fts, now))
        return HAL_EIO;
    for (int j = 0; j < CANP_NUM_DRIVES; j++) {
        node_link *l = &d->drive[j];
        l->latch.cause = CANF_NONE;
        l->emcy_pending = 0;
        if (cia402_from_statusword(l->fb.statusword) == CIA402_FAULT)
            l->reset_pending = 1;
    }
    d->fts.latch.cause = CANF_NONE;
    d->bus_latch.cause = CANF_NONE;
    return HAL_OK;
}

static int pa10_fts_read(hal_instance *inst, hal_fts_sample *s)
{
    pa10_data *d = inst->data;
    memset(s, 0, sizeof(*s));
    const canp_fts_tx *t = &d->fts_last;
    for (int i = 0; i < 6; i++)
        s->raw[i] = (double)t->raw[i] * d->fts_scale[i];
    if (t->status & CANP_FTS_ST_VALID)
        s->status |= HAL_FTS_VALID;
    if (t->status & CANP_FTS_ST_SATURATED)
        s->status |= HAL_FTS_SATURATED;
    s->switches = t->switches;
    s->seq = d->fts_seq;
    s->stamp_ns = d->fts_stamp_ns;
    switch (d->fts.latch.cause) {
    case CANF_HEARTBEAT_LOST:
    case CANF_EMCY:
    case CANF_NMT_STATE:
    case CANF_BOOTUP:
        return HAL_EIO;
    default:
        break;
    }
    if (d->fts_seq == d->fts_seq_read) {
        s->status |= HAL_FTS_STALE;
        return HAL_ENODATA;
    }
    d->fts_seq_read = d->fts_seq;
    return HAL_OK;
}

/* ---- start-up ------------------------------------------------------------------------------- */

static void step(cfg_script *sc, uint8_t op, uint16_t index, uint8_t sub, uint8_t size,
                 uint32_t value, uint32_t mask, uint32_t *store, const char *what)
{
    if (sc->n >= MAX_STEPS)
        return;
    sc->s[sc->n++] = (cfg_step){ op, size, sub, index, value, mask, store, what };
}

/* start: the TPDO's SYNC start value (:6; 0 = not written) */
static void map_pdo_start(cfg_script *sc, uint16_t comm, uint16_t map, uint32_t cob, uint8_t type,
                          const uint32_t *entries, int n, uint8_t start)
{
    step(sc, STEP_WRITE, comm, 1, 4, cob | CANP_COB_PDO_DISABLED, 0, NULL, "PDO COB-ID (disable)");
    step(sc, STEP_WRITE, map, 0, 1, 0, 0, NULL, "PDO mapping count (clear)");
    for (int i = 0; i < n; i++)
        step(sc, STEP_WRITE, map, (uint8_t)(i + 1), 4, entries[i], 0, NULL, "PDO mapping entry");
    step(sc, STEP_WRITE, map, 0, 1, (uint32_t)n, 0, NULL, "PDO mapping count");
    step(sc, STEP_WRITE, comm, 2, 1, type, 0, NULL, "PDO transmission type");
    if (start)
        step(sc, STEP_WRITE, comm, 6, 1, start, 0, NULL, "PDO SYNC start value");
    step(sc, STEP_WRITE, comm, 1, 4, cob, 0, NULL, "PDO COB-ID (enable)");
}

static void map_pdo(cfg_script *sc, uint16_t comm, uint16_t map, uint32_t cob, uint8_t type,
                    const uint32_t *entries, int n)
{
    map_pdo_start(sc, comm, map, cob, type, entries, n, 0);
}

static void common_steps(pa10_data *d, cfg_script *sc, uint32_t type, uint32_t product,
                         uint32_t revision)
{
    step(sc, STEP_CHECK, CANP_OD_DEVICE_TYPE, 0, 4, type, 0xFFFFFFFFu, NULL, "device type");
    step(sc, STEP_CHECK, CANP_OD_IDENTITY, 1, 4, CANP_VENDOR_ID, 0xFFFFFFFFu, NULL,
         "identity: vendor ID");
    step(sc, STEP_CHECK, CANP_OD_IDENTITY, 2, 4, product, 0xFFFFFFFFu, NULL,
         "identity: product code");
    step(sc, STEP_CHECK, CANP_OD_IDENTITY, 3, 4, revision, CANP_REVISION_MAJOR_MASK, NULL,
         "identity: revision (major)");
    step(sc, STEP_STORE, CANP_OD_IDENTITY, 4, 4, 0, 0, &sc->link->serial, "identity: serial");
    step(sc, STEP_WRITE, CANP_OD_HB_PRODUCER, 0, 2, CANP_HB_PRODUCER_MS, 0, NULL,
         "producer heartbeat time");
    step(sc, STEP_WRITE, CANP_OD_CYCLE_PERIOD, 0, 4, 0, 0, NULL, "communication cycle period (0)");
    step(sc, STEP_WRITE, CANP_OD_SYNC_OVERFLOW, 0, 1, CANP_SYNC_OVERFLOW, 0, NULL,
         "synchronous counter overflow");
    step(sc, STEP_WRITE, CANP_OD_CYCLE_PERIOD, 0, 4, d->period_us, 0, NULL,
         "communication cycle period");
}

/* Joint j's drive objects: a drive's own (axis 0) or axis `axis` of the
 * multi-axis device (index + axis x 0x800). */
static void axis_steps(pa10_data *d, cfg_script *sc, int j, int axis)
{
    static const double lim_deg[CANP_NUM_DRIVES] = CANP_LIMIT_DEG;
    static const double vmax_deg[CANP_NUM_DRIVES] = CANP_VMAX_DEG_S;
#define AX(idx) CANP_AXIS_OBJ(idx, axis)
    step(sc, STEP_WRITE, AX(CANP_OD_MODES), 0, 1, CANP_MODE_CSV, 0, NULL,
         "mode of operation (cyclic synchronous velocity)");
    step(sc, STEP_CHECK, AX(CANP_OD_MODES_DISPLAY), 0, 1, CANP_MODE_CSV, 0xFFu, NULL,
         "mode of operation display");
    double lim = lim_deg[j] * M_PI / 180.0;
    step(sc, STEP_WRITE, AX(CANP_OD_SW_POSITION_LIMIT), 1, 4, (uint32_t)canp_rad_to_pos(-lim), 0,
         NULL, "software position limit (min)");
    step(sc, STEP_WRITE, AX(CANP_OD_SW_POSITION_LIMIT), 2, 4, (uint32_t)canp_rad_to_pos(lim), 0,
         NULL, "software position limit (max)");
    step(sc, STEP_WRITE, AX(CANP_OD_MAX_PROFILE_VELOCITY), 0, 4,
         (uint32_t)canp_rads_to_vel(vmax_deg[j] * M_PI / 180.0), 0, NULL, "max velocity");
    step(sc, STEP_WRITE, AX(CANP_OD_WATCHDOG_CYCLES), 0, 1, CANP_WATCHDOG_CYCLES, 0, NULL,
         "watchdog cycles");
    step(sc, STEP_STORE, AX(CANP_OD_STATUSWORD), 0, 2, 0, 0, &d->init_sw[j], "statusword");
    step(sc, STEP_STORE, AX(CANP_OD_POSITION_ACTUAL), 0, 4, 0, 0, &d->init_pos[j],
         "position actual");
    step(sc, STEP_STORE, AX(CANP_OD_VELOCITY_ACTUAL), 0, 4, 0, 0, &d->init_vel[j],
         "velocity actual");
#undef AX
}

static void build_drive_script(pa10_data *d, int j, cfg_script *sc)
{
    uint8_t node = CANP_NODE_DRIVE(j);
    sc->link = &d->drive[j];
    sc->n = sc->i = sc->waiting = 0;
    common_steps(d, sc, CANP_DRIVE_DEVICE_TYPE, CANP_DRIVE_PRODUCT, CANP_DRIVE_REVISION);
    uint32_t rmap[16];
    int n = 0;
    uint32_t rcob = CANP_COB_RPDO1 + node;
    if (d->spec.fd) {
        /* the group RPDO: this drive's 8 bytes at slot j, dummies elsewhere */
        rcob = CANP_COB_RPDO_GROUP;
        for (int k = 0; k < j; k++) {
            rmap[n++] = CANP_MAP_DUMMY32;
            rmap[n++] = CANP_MAP_DUMMY32;
        }
    }
    rmap[n++] = CANP_MAP(CANP_OD_CONTROLWORD, 0, 16);
    rmap[n++] = CANP_MAP(CANP_OD_TARGET_VELOCITY, 0, 32);
    rmap[n++] = CANP_MAP(CANP_OD_PA10_COMMAND, 0, 8);
    rmap[n++] = CANP_MAP(CANP_OD_PA10_COUNTER, 0, 8);
    if (d->spec.fd)
        for (int k = j + 1; k < CANP_NUM_DRIVES; k++) {
            rmap[n++] = CANP_MAP_DUMMY32;
            rmap[n++] = CANP_MAP_DUMMY32;
        }
    map_pdo(sc, CANP_OD_RPDO1_COMM, CANP_OD_RPDO1_MAP, rcob, 1, rmap, n);
    const uint32_t tmap[] = { CANP_MAP(CANP_OD_STATUSWORD, 0, 16),
                              CANP_MAP(CANP_OD_POSITION_ACTUAL, 0, 32),
                              CANP_MAP(CANP_OD_VELOCITY_SHORT, 0, 16) };
    map_pdo(sc, CANP_OD_TPDO1_COMM, CANP_OD_TPDO1_MAP, CANP_COB_TPDO1 + node, 1, tmap, 3);
    axis_steps(d, sc, j, 0);
}

/* The multi-axis device (node 1): one script for all six axes; axis k's
 * objects at +k x 0x800. */
static void build_maxis_script(pa10_data *d, cfg_script *sc)
{
    sc->link = &d->drive[0];
    sc->n = sc->i = sc->waiting = 0;
    common_steps(d, sc, CANP_DRIVE_DEVICE_TYPE, CANP_MAXIS_PRODUCT, CANP_DRIVE_REVISION);
    for (int k = 0; k < CANP_NUM_DRIVES; k++)
        step(sc, STEP_CHECK, CANP_AXIS_OBJ(CANP_OD_AXIS_DEVICE_TYPE, k), 0, 4,
             CANP_DRIVE_DEVICE_TYPE, 0xFFFFFFFFu, NULL, "device type of an axis");
    uint32_t rmap[2 * CANP_NUM_DRIVES + 2], tmap[3 * CANP_NUM_DRIVES];
    for (int k = 0; k < CANP_NUM_DRIVES; k++) {
        rmap[2 * k + 0] = CANP_MAP(CANP_AXIS_OBJ(CANP_OD_CONTROLWORD, k), 0, 16);
        rmap[2 * k + 1] = CANP_MAP(CANP_AXIS_OBJ(CANP_OD_TARGET_VELOCITY_24, k), 0, 24);
        tmap[3 * k + 0] = CANP_MAP(CANP_AXIS_OBJ(CANP_OD_STATUSWORD, k), 0, 16);
        tmap[3 * k + 1] = CANP_MAP(CANP_AXIS_OBJ(CANP_OD_POSITION_ACTUAL, k), 0, 32);
        tmap[3 * k + 2] = CANP_MAP(CANP_AXIS_OBJ(CANP_OD_VELOCITY_SHORT, k), 0, 16);
    }
    rmap[2 * CANP_NUM_DRIVES] = CANP_MAP(CANP_OD_MAXIS_COMMAND, 0, 8);
    rmap[2 * CANP_NUM_DRIVES + 1] = CANP_MAP(CANP_OD_MAXIS_COUNTER, 0, 8);
    map_pdo(sc, CANP_OD_RPDO1_COMM, CANP_OD_RPDO1_MAP, CANP_COB_RPDO1 + CANP_NODE_MAXIS, 1, rmap,
            2 * CANP_NUM_DRIVES + 2);
    map_pdo(sc, CANP_OD_TPDO1_COMM, CANP_OD_TPDO1_MAP, CANP_COB_TPDO1 + CANP_NODE_MAXIS, 1, tmap,
            3 * CANP_NUM_DRIVES);
    for (int k = 0; k < CANP_NUM_DRIVES; k++)
        axis_steps(d, sc, k, k);
}

static void build_fts_script(pa10_data *d, cfg_script *sc)
{
    sc->link = &d->fts;
    sc->n = sc->i = sc->waiting = 0;
    common_steps(d, sc, CANP_FTS_DEVICE_TYPE, CANP_FTS_PRODUCT, CANP_FTS_REVISION);
    if (d->spec.fd) {
        const uint32_t m1[] = {
            CANP_MAP(CANP_OD_FTS_RAW, 1, 16), CANP_MAP(CANP_OD_FTS_RAW, 2, 16),
            CANP_MAP(CANP_OD_FTS_RAW, 3, 16), CANP_MAP(CANP_OD_FTS_RAW, 4, 16),
            CANP_MAP(CANP_OD_FTS_RAW, 5, 16), CANP_MAP(CANP_OD_FTS_RAW, 6, 16),
            CANP_MAP(CANP_OD_FTS_STATUS, 0, 8), CANP_MAP(CANP_OD_FTS_SWITCHES, 0, 8),
            CANP_MAP(CANP_OD_FTS_SAMPLE, 0, 8), CANP_MAP(0x0005, 0, 8),
        };
        map_pdo_start(sc, CANP_OD_TPDO1_COMM, CANP_OD_TPDO1_MAP, CANP_COB_TPDO1 + CANP_NODE_FTS,
                      d->fts_every, m1, 10, d->fts_every > 1 ? 1 : 0);
        step(sc, STEP_WRITE, CANP_OD_TPDO2_COMM, 1, 4,
             (CANP_COB_TPDO2 + CANP_NODE_FTS) | CANP_COB_PDO_DISABLED, 0, NULL,
             "TPDO2 COB-ID (disabled in CAN FD)");
    } else {
        const uint32_t m1[] = {
            CANP_MAP(CANP_OD_FTS_RAW, 1, 16), CANP_MAP(CANP_OD_FTS_RAW, 2, 16),
            CANP_MAP(CANP_OD_FTS_RAW, 3, 16), CANP_MAP(CANP_OD_FTS_STATUS, 0, 8),
            CANP_MAP(CANP_OD_FTS_SAMPLE, 0, 8),
        };
        const uint32_t m2[] = {
            CANP_MAP(CANP_OD_FTS_RAW, 4, 16), CANP_MAP(CANP_OD_FTS_RAW, 5, 16),
            CANP_MAP(CANP_OD_FTS_RAW, 6, 16), CANP_MAP(CANP_OD_FTS_SWITCHES, 0, 8),
            CANP_MAP(CANP_OD_FTS_SAMPLE, 0, 8),
        };
        map_pdo_start(sc, CANP_OD_TPDO1_COMM, CANP_OD_TPDO1_MAP, CANP_COB_TPDO1 + CANP_NODE_FTS,
                      d->fts_every, m1, 5, d->fts_every > 1 ? 1 : 0);
        map_pdo(sc, CANP_OD_TPDO2_COMM, CANP_OD_TPDO2_MAP, CANP_COB_TPDO2 + CANP_NODE_FTS,
                d->fts_every, m2, 5);
    }
    for (int i = 0; i < 6; i++)
        step(sc, STEP_STORE, CANP_OD_FTS_SCALE, (uint8_t)(i + 1), 4, 0, 0, &d->fts_scale_bits[i],
             "raw scale factor");
}

static void who(const node_link *l, char *buf, size_t len)
{
    if (l->axis)
        snprintf(buf, len, "multi-axis device (node %u)", l->node);
    else if (l->node >= 1 && l->node <= CANP_NUM_DRIVES)
        snprintf(buf, len, "drive %s (node %u)", can_node_name(l->node), l->node);
    else
        snprintf(buf, len, "FT sensor (node %u)", l->node);
}

static int script_send(pa10_data *d, cfg_script *sc)
{
    const cfg_step *s = &sc->s[sc->i];
    can_sdo q;
    memset(&q, 0, sizeof(q));
    q.index = s->index;
    q.sub = s->sub;
    if (s->op == STEP_WRITE) {
        q.kind = CAN_SDO_DOWNLOAD_REQ;
        q.size = s->size;
        q.value = s->value;
    } else {
        q.kind = CAN_SDO_UPLOAD_REQ;
    }
    can_msg m;
    memset(&m, 0, sizeof(m));
    m.id = CANP_COB_SDO_RX + sc->link->node;
    m.len = 8;
    can_sdo_encode(&q, m.data);
    sc->link->sdo_have = 0;
    sc->waiting = 1;
    sc->deadline_ns = now_ns(d) + (uint64_t)PA10_CAN_SDO_TIMEOUT_MS * 1000000ull;
    return send_msg(d, &m);
}

/* Checks the answer of the current step. 0 ok, -1 failed (message printed). */
static int script_check(cfg_script *sc)
{
    const cfg_step *s = &sc->s[sc->i];
    const can_sdo *r = &sc->link->sdo_rsp;
    char w[40];
    who(sc->link, w, sizeof(w));
    if (r->index != s->index || r->sub != s->sub) {
        fprintf(stderr, "pa10_can: %s: SDO answer for 0x%04x:%02x while asking 0x%04x:%02x (%s)\n",
                w, r->index, r->sub, s->index, s->sub, s->what);
        return -1;
    }
    if (r->kind == CAN_SDO_ABORT) {
        fprintf(stderr, "pa10_can: %s: %s 0x%04x:%02x (%s): SDO abort 0x%08x (%s)\n", w,
                s->op == STEP_WRITE ? "writing" : "reading", s->index, s->sub, s->what,
                r->abort_code, can_sdo_abort_text(r->abort_code));
        return -1;
    }
    if (s->op == STEP_WRITE) {
        if (r->kind != CAN_SDO_DOWNLOAD_RSP) {
            fprintf(stderr, "pa10_can: %s: writing 0x%04x:%02x (%s): unexpected SDO answer\n", w,
                    s->index, s->sub, s->what);
            return -1;
        }
        return 0;
    }
    if (r->kind != CAN_SDO_UPLOAD_RSP) {
        fprintf(stderr, "pa10_can: %s: reading 0x%04x:%02x (%s): not an expedited answer\n", w,
                s->index, s->sub, s->what);
        return -1;
    }
    if (s->op == STEP_CHECK && (r->value & s->mask) != (s->value & s->mask)) {
        fprintf(stderr,
                "pa10_can: %s: wrong %s: 0x%04x:%02x is 0x%08x, expected 0x%08x (mask 0x%08x)\n",
                w, s->what, s->index, s->sub, r->value, s->value, s->mask);
        return -1;
    }
    if (s->op == STEP_STORE && s->store)
        *s->store = r->value;
    return 0;
}

/* Runs every node's script, all nodes in parallel (one SDO each at a time). */
static int run_scripts(pa10_data *d, int n)
{
    for (;;) {
        int busy = 0;
        for (int k = 0; k < n; k++) {
            cfg_script *sc = &d->script[k];
            if (sc->i >= sc->n)
                continue;
            busy = 1;
            if (!sc->waiting) {
                if (script_send(d, sc) != 0) {
                    fprintf(stderr, "pa10_can: SDO request could not be sent\n");
                    return -1;
                }
                continue;
            }
            if (sc->link->sdo_have) {
                if (script_check(sc) != 0)
                    return -1;
                sc->waiting = 0;
                sc->i++;
                continue;
            }
            if (now_ns(d) >= sc->deadline_ns) {
                char w[40];
                who(sc->link, w, sizeof(w));
                const cfg_step *s = &sc->s[sc->i];
                fprintf(stderr, "pa10_can: %s: no SDO answer within %d ms (0x%04x:%02x, %s)\n", w,
                        PA10_CAN_SDO_TIMEOUT_MS, s->index, s->sub, s->what);
                return -1;
            }
        }
        if (!busy)
            return 0;
        can_port_wait(&d->port, 5);
        drain(d);
    }
}

static int all_booted(pa10_data *d)
{
    for (int j = 0; j < CANP_NUM_DRIVES; j++)
        if (!d->drive[j].booted)
            return 0;
    return d->fts.booted;
}

static int all_operational(pa10_data *d)
{
    for (int j = 0; j < CANP_NUM_DRIVES; j++)
        if (!d->drive[j].hb_seen || d->drive[j].nmt != CANP_NMT_OPERATIONAL)
            return 0;
    return d->fts.hb_seen && d->fts.nmt == CANP_NMT_OPERATIONAL;
}

static void report_missing(pa10_data *d, const char *what, int booted)
{
    for (int k = 0; k <= CANP_NUM_DRIVES; k++) {
        node_link *l = k < CANP_NUM_DRIVES ? &d->drive[k] : &d->fts;
        if (d->spec.multi_axis && k >= 1 && k < CANP_NUM_DRIVES)
            continue; /* the device's axes share its messages */
        int ok = booted ? l->booted : (l->hb_seen && l->nmt == CANP_NMT_OPERATIONAL);
        if (!ok) {
            char w[40];
            who(l, w, sizeof(w));
            fprintf(stderr, "pa10_can: %s: %s\n", w, what);
        }
    }
}

static int pa10_open(hal_instance *inst, const hal_options *opt)
{
    pa10_data *d = inst->data;
    memset(d, 0, sizeof(*d));
    d->port.fd = -1;
    char err[200];
    if (pa10_can_parse_spec(opt->can_iface, &d->spec, err, sizeof(err)) != 0) {
        fprintf(stderr, "pa10_can: %s\n", err);
        return HAL_EINVAL;
    }
    if (!(opt->control_period >= 1e-4 && opt->control_period <= 0.1)) {
        fprintf(stderr, "pa10_can: control period %g s outside [0.0001, 0.1]\n",
                opt->control_period);
        return HAL_EINVAL;
    }
    d->period = opt->control_period;
    d->period_us = (uint32_t)llround(opt->control_period * 1e6);
    /* the FT sensor samples at 1 kHz at most: above that it answers every
     * n-th SYNC, n the smallest divisor of the SYNC counter's 240 with
     * n x period >= 1 ms (2 at 2 kHz); CAN FD only (classic CAN does not
     * reach 1 kHz, and its two FT halves would need two start values) */
    d->fts_every = 1;
    while (d->spec.fd && (d->fts_every * d->period_us < 1000u ||
                          CANP_SYNC_OVERFLOW % d->fts_every != 0))
        d->fts_every++;
    d->fts_due = 1;
    for (int j = 0; j < CANP_NUM_DRIVES; j++) {
        d->drive[j].node = d->spec.multi_axis ? (uint8_t)CANP_NODE_MAXIS : CANP_NODE_DRIVE(j);
        d->drive[j].axis = d->spec.multi_axis ? (uint8_t)(j + 1) : 0;
    }
    d->fts.node = CANP_NODE_FTS;

    const can_port_filter filters[] = {
        { CANP_COB_EMCY, 0x780 },  { CANP_COB_TPDO1, 0x780 },     { CANP_COB_TPDO2, 0x780 },
        { CANP_COB_SDO_TX, 0x780 }, { CANP_COB_HEARTBEAT, 0x780 },
    };
    const uint32_t err_mask = CANF_ERR_BUSOFF | CANF_ERR_CRTL | CANF_ERR_RESTARTED |
                              CANF_ERR_ACK | CANF_ERR_PROT | CANF_ERR_TRX | CANF_ERR_BUSERROR |
                              CANF_ERR_TX_TIMEOUT;
    if (can_port_open(&d->port, pa10_sys, d->spec.iface, d->spec.fd, filters,
                      (int)(sizeof(filters) / sizeof(filters[0])), err_mask, err,
                      sizeof(err)) != 0) {
        fprintf(stderr, "pa10_can: %s\n", err);
        return HAL_EIO;
    }
    drain(d);
    uint64_t t_start = now_ns(d);

    /* NMT: reset every node; each answers with its boot-up message and
     * waits in pre-operational */
    can_msg m;
    canp_nmt_msg(CANP_NMT_RESET_NODE, 0, &m);
    if (send_msg(d, &m) != 0) {
        fprintf(stderr, "pa10_can: %s: NMT reset could not be sent\n", d->spec.iface);
        can_port_close(&d->port);
        return HAL_EIO;
    }
    if (!wait_until(d, all_booted, PA10_CAN_BOOT_TIMEOUT_MS)) {
        report_missing(d, "no boot-up message within 2 s of the NMT reset", 1);
        can_port_close(&d->port);
        return HAL_EIO;
    }

    uint64_t t_boot = now_ns(d);
    d->nscripts = 0;
    if (d->spec.multi_axis) {
        build_maxis_script(d, &d->script[d->nscripts++]);
    } else {
        for (int j = 0; j < CANP_NUM_DRIVES; j++)
            build_drive_script(d, j, &d->script[d->nscripts++]);
    }
    build_fts_script(d, &d->script[d->nscripts++]);
    if (run_scripts(d, d->nscripts) != 0) {
        can_port_close(&d->port);
        return HAL_EIO;
    }
    for (int i = 0; i < 6; i++) {
        float f;
        memcpy(&f, &d->fts_scale_bits[i], sizeof(f));
        if (!(f > 0.0f) || !isfinite(f)) {
            fprintf(stderr, "pa10_can: FT sensor (node %u): scale factor 0x%04x:%02x = %g is not "
                            "positive\n",
                    CANP_NODE_FTS, CANP_OD_FTS_SCALE, i + 1, (double)f);
            can_port_close(&d->port);
            return HAL_EIO;
        }
        d->fts_scale[i] = (double)f;
    }

    uint64_t t_sdo = now_ns(d);
    int transfers = 0;
    for (int k = 0; k < d->nscripts; k++)
        transfers += d->script[k].n;

    /* NMT start; the heartbeats confirm it */
    for (int k = 0; k <= CANP_NUM_DRIVES; k++) {
        node_link *l = k < CANP_NUM_DRIVES ? &d->drive[k] : &d->fts;
        l->hb_seen = 0;
        l->booted = 0;
    }
    canp_nmt_msg(CANP_NMT_START, 0, &m);
    if (send_msg(d, &m) != 0 ||
        !wait_until(d, all_operational, 3 * (int)CANP_HB_PRODUCER_MS + 200)) {
        report_missing(d, "did not report operational after NMT start", 0);
        can_port_close(&d->port);
        return HAL_EIO;
    }
    for (int j = 0; j < CANP_NUM_DRIVES; j++) {
        node_link *l = &d->drive[j];
        l->fb.statusword = (uint16_t)d->init_sw[j];
        l->fb.position = (int32_t)d->init_pos[j];
        l->fb.velocity = canp_rads_to_vel16(canp_vel_to_rads((int32_t)d->init_vel[j]));
        l->cw_prev = 0;
    }
    /* the start-up cycle: servos off, brakes applied, one SYNC; every node
     * must answer it with its TPDOs, which proves the PDO configuration
     * before the first control cycle depends on it */
    hal_robot_command off;
    memset(&off, 0, sizeof(off));
    if (send_cycle(d, &off) != 0 || !wait_until(d, all_answered_strict, PA10_CAN_SDO_TIMEOUT_MS)) {
        for (int k = 0; k <= CANP_NUM_DRIVES; k++) {
            node_link *l = k < CANP_NUM_DRIVES ? &d->drive[k] : &d->fts;
            if (!l->fresh) {
                char w[40];
                who(l, w, sizeof(w));
                fprintf(stderr, "pa10_can: %s: no TPDO answered the start-up SYNC within %d ms\n",
                        w, PA10_CAN_SDO_TIMEOUT_MS);
            }
        }
        can_port_close(&d->port);
        return HAL_EIO;
    }
    d->sync_outstanding = 0;
    d->cycle = 0;
    d->t0_ns = now_ns(d);
    fprintf(stderr,
            "pa10_can: %s: %d nodes up in %.0f ms (boot-up %.0f ms, %d SDO transfers %.0f ms, "
            "NMT start %.0f ms)%s%s%s\n",
            d->spec.iface, d->nscripts, (double)(d->t0_ns - t_start) * 1e-6, (double)(t_boot - t_start) * 1e-6,
            transfers, (double)(t_sdo - t_boot) * 1e-6, (double)(d->t0_ns - t_sdo) * 1e-6,
            d->spec.fd ? ", CAN FD" : "", d->spec.multi_axis ? ", multi-axis" : "",
            d->spec.lockstep ? ", lockstep" : "");
    for (int k = 0; k <= CANP_NUM_DRIVES; k++) {
        node_link *l = k < CANP_NUM_DRIVES ? &d->drive[k] : &d->fts;
        if (l->hb_ns == 0)
            l->hb_ns = d->t0_ns;
    }
    memset(&d->stats, 0, sizeof(d->stats));
    return HAL_OK;
}

static void pa10_close(hal_instance *inst)
{
    pa10_data *d = inst->data;
    if (d->port.fd >= 0 && !d->bus_off) {
        /* servos off, brakes applied, acted upon at the SYNC; then the nodes
         * leave operational: no PDOs, no watchdog, only heartbeats */
        hal_robot_command off;
        memset(&off, 0, sizeof(off));
        send_cycle(d, &off);
        /* their answers to that SYNC come before the NMT command, so that
         * nothing but heartbeats follows it */
        wait_until(d, all_answered, 100);
        can_msg m;
        canp_nmt_msg(CANP_NMT_PREOP, 0, &m);
        send_msg(d, &m);
    }
    char line[160];
    for (int i = 0; i < d->nlog; i++) {
        can_fault_format(&d->log[i], line, sizeof(line));
        fprintf(stderr, "pa10_can: fault at cycle %llu (t=%.3f s): %s\n",
                (unsigned long long)d->log[i].cycle, (double)d->log[i].cycle * d->period, line);
    }
    if (d->log_lost)
        fprintf(stderr, "pa10_can: %d more faults not logged\n", d->log_lost);
    char ev[96];
    fprintf(stderr,
            "pa10_can: %s%s%s: %llu cycles, %llu frames sent, %llu received, %llu late TPDOs, "
            "%llu send errors, %llu error frames (%s)%s\n",
            d->spec.iface, d->spec.fd ? " (CAN FD)" : "", d->spec.lockstep ? " (lockstep)" : "",
            (unsigned long long)d->stats.cycles, (unsigned long long)d->stats.tx_frames,
            (unsigned long long)d->stats.rx_frames, (unsigned long long)d->stats.tpdo_late,
            (unsigned long long)d->stats.tx_errors, (unsigned long long)d->stats.error_frames,
            can_bus_events_str(d->stats.bus_events, ev, sizeof(ev)),
            d->stats.lockstep_timeouts ? ", lockstep waits ran out" : "");
    can_port_close(&d->port);
}

/* ---- accessors ------------------------------------------------------------------------------- */

int pa10_can_stats_get(pa10_can_stats *s)
{
    *s = pa10_state.stats;
    return HAL_OK;
}

int pa10_can_fault_count(void)
{
    return pa10_state.nlog;
}

int pa10_can_fault_get(int i, can_fault_event *e)
{
    if (i < 0 || i >= pa10_state.nlog)
        return HAL_EINVAL;
    *e = pa10_state.log[i];
    return HAL_OK;
}

static const hal_api pa10_api = {
    .open = pa10_open,
    .close = pa10_close,
    .robot_read = pa10_robot_read,
    .robot_write = pa10_robot_write,
    .robot_clear_fault = pa10_clear_fault,
    .fts_read = pa10_fts_read,
    .nav_read = NULL,
    .sim_step = NULL,
    .sim_set_hand = NULL,
    .sim_true_wrench = NULL,
    .render_png = NULL,
    .sim_inject = NULL,
};

static hal_instance pa10_instance = {
    .name = "pa10_can",
    .description = "PA10-6C drives (CiA 402) and FT sensor over SocketCAN (--can IFACE[,fd][,lockstep])",
    .caps = HAL_CAP_ROBOT | HAL_CAP_FTS,
    .api = &pa10_api,
    .data = &pa10_state,
    .opened = 0,
};

HAL_INSTANCE_REGISTER(pa10_can, pa10_instance);

hal_instance *hal_pa10_can_instance(void)
{
    return &pa10_instance;
}
