/*
 * bus_sim.c - six virtual drives and the FT sensor node in front of a
 * plant; see bus_sim.h.
 */
#include "bus_sim.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "can_fault.h"
#include "can_pdo.h"
#include "can_profile.h"

#define DEFAULT_PERIOD 0.004

static void say(bus_sim *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

static void say(bus_sim *b, const char *fmt, ...)
{
    if (!b->log)
        return;
    char line[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof(line), fmt, ap);
    va_end(ap);
    b->log(b->log_user, line);
}

static node_base *base_of(bus_sim *b, int k)
{
    return k < 6 ? &b->drive[k].base : k == FI_NODE_DEV ? &b->dev.base : &b->fts.base;
}

/* Nodes on the bus: six drives and the FT sensor, or (multi-axis) the
 * device and the FT sensor. */
static int on_bus(const bus_sim *b, int k)
{
    if (b->opt.multi_axis)
        return k == FI_NODE_DEV || k == FI_NODE_FTS;
    return k < FI_NODE_DEV;
}

/* The node of the first drive (0x1006, the period): drive 0 or the device. */
static node_base *first_base(bus_sim *b)
{
    return b->opt.multi_axis ? &b->dev.base : &b->drive[0].base;
}

static const char *name_of(int k)
{
    static const char *const n[BUS_SIM_NODES] = { "S1", "S2", "E1", "W1", "W2", "W3", "FT",
                                                  "device" };
    return (k >= 0 && k < BUS_SIM_NODES) ? n[k] : "bus";
}

static void push(bus_sim *b, const can_msg *m)
{
    if (b->out_n >= BUS_SIM_OUT_MAX) {
        b->stats.out_overflow++;
        return;
    }
    b->out[(b->out_head + b->out_n) % BUS_SIM_OUT_MAX] = *m;
    b->out_n++;
}

int bus_sim_pop(bus_sim *b, can_msg *m)
{
    if (b->out_n == 0)
        return 0;
    *m = b->out[b->out_head];
    b->out_head = (b->out_head + 1) % BUS_SIM_OUT_MAX;
    b->out_n--;
    return 1;
}

static int silent(const bus_sim *b, int k)
{
    return b->t < b->nf[k].silent_until;
}

/* A frame from drive k: in the multi-axis profile the device sends it, and
 * a silent device or axis sends nothing. */
static int quiet(const bus_sim *b, int k)
{
    if (b->opt.multi_axis && k < 6)
        return silent(b, k) || silent(b, FI_NODE_DEV);
    return silent(b, k);
}

static void push_from(bus_sim *b, int k, const can_msg *m)
{
    if (b->bus_off || quiet(b, k))
        return;
    push(b, m);
}

static void error_frame(bus_sim *b, uint32_t cls, uint8_t ctrl)
{
    can_msg m;
    memset(&m, 0, sizeof(m));
    m.flags = CAN_MSG_ERR;
    m.id = cls;
    m.len = 8;
    m.data[1] = ctrl;
    push(b, &m);
    b->stats.error_frames++;
}

static void apply_event(bus_sim *b, const fi_event *e, uint64_t now_ns);

int bus_sim_open(bus_sim *b, const bus_sim_options *o, const fi_event *ev, int nev, char *err,
                 size_t errlen)
{
    void (*log)(void *, const char *) = b->log;
    void *log_user = b->log_user;
    memset(b, 0, sizeof(*b));
    b->log = log;
    b->log_user = log_user;
    b->opt = *o;
    /* ideal is linked in; mujoco is the plant module (hal_mujoco.so, the
     * package modicas-sim), loaded here, at start-up. */
    char why[512];
    if (hal_lookup(o->backend ? o->backend : "ideal", &b->backend, why, sizeof why) != HAL_OK) {
        snprintf(err, errlen, "backend '%s': %s%s", o->backend ? o->backend : "", why,
                 o->backend && strcmp(o->backend, "mujoco") == 0
                     ? " (the plant module is in the package modicas-sim)" : "");
        return -1;
    }
    if (!(b->backend->caps & HAL_CAP_SIM) || !(b->backend->caps & HAL_CAP_ROBOT)) {
        snprintf(err, errlen, "backend '%s' is not a simulated plant (ideal, mujoco)",
                 o->backend ? o->backend : "");
        return -1;
    }
    hal_options ho;
    hal_options_default(&ho);
    ho.control_period = DEFAULT_PERIOD;
    memcpy(ho.q0, o->q0, sizeof(ho.q0));
    ho.seed = o->seed;
    ho.model_path = o->model_path;
    ho.fts_noise_sigma = o->fts_noise_sigma;
    int rc = hal_open(b->backend, &ho);
    if (rc != HAL_OK) {
        snprintf(err, errlen, "backend '%s': open failed: %s", b->backend->name, hal_strerror(rc));
        return -1;
    }
    if (nev > FI_MAX)
        nev = FI_MAX;
    if (nev > 0) /* ev may be NULL with no events */
        memcpy(b->ev, ev, sizeof(fi_event) * (size_t)nev);
    b->nev = nev;
    for (int j = 0; j < 6; j++)
        drive_node_init(&b->drive[j], j, 1);
    fts_node_init(&b->fts, 1);
    if (o->multi_axis) {
        if (!o->fd_frames) {
            snprintf(err, errlen, "the multi-axis profile needs CAN FD (--fd): its PDOs are 48 bytes");
            hal_close(b->backend);
            return -1;
        }
        drive_node *axes[MAXIS_AXES];
        for (int j = 0; j < 6; j++)
            axes[j] = &b->drive[j];
        maxis_node_init(&b->dev, axes);
    }
    for (int i = 0; i < nev; i++) {
        fi_event *e = &b->ev[i];
        if (e->node == FI_NODE_DEV && !o->multi_axis) {
            snprintf(err, errlen, "line %d: 'dev' (the multi-axis device) needs the multi-axis "
                                  "profile (--multi-axis)",
                     e->line);
            hal_close(b->backend);
            return -1;
        }
        /* multi-axis: the faults of a node, whichever joint they name, are the device's */
        if (o->multi_axis && e->node >= 0 && e->node < 6 &&
            (e->kind == FI_HB_STOP || e->kind == FI_DROP_TPDO || e->kind == FI_DELAY_TPDO ||
             e->kind == FI_IDENTITY))
            e->node = FI_NODE_DEV;
    }
    for (int i = 0; i < nev; i++) {
        if (b->ev[i].kind != FI_IDENTITY)
            continue;
        if (b->ev[i].node == FI_NODE_DEV) {
            b->dev.wrong_identity = 1;
            maxis_node_reset(&b->dev);
        } else if (b->ev[i].node < 6) {
            b->drive[b->ev[i].node].wrong_identity = 1;
            drive_node_reset(&b->drive[b->ev[i].node]);
        } else {
            b->fts.wrong_identity = 1;
            fts_node_reset(&b->fts);
        }
        b->ev_done[i] = 1;
        say(b, "%s: answers a wrong identity (0x1018:2)", name_of(b->ev[i].node));
    }
    b->period = DEFAULT_PERIOD;
    for (int k = 0; k < BUS_SIM_NODES; k++)
        b->nf[k].silent_until = b->nf[k].hb_stop_until = b->nf[k].delay_until = -FI_FOREVER;
    b->passive_until = -FI_FOREVER;
    /* faults at drive time 0 hold from power-on (a silent node never boots) */
    for (int i = 0; i < nev; i++) {
        if (b->ev_done[i] || b->ev[i].at > 0.0)
            continue;
        b->ev_done[i] = 1;
        apply_event(b, &b->ev[i], 0);
    }
    /* the drives know where their joints are before the first SYNC */
    hal_robot_state st;
    if (hal_robot_read(b->backend, &st) == HAL_OK) {
        can_msg unused;
        for (int j = 0; j < 6; j++)
            drive_node_report(&b->drive[j], st.q[j], st.qd[j], st.drive[j], 0, &unused);
    }
    return 0;
}

void bus_sim_close(bus_sim *b)
{
    if (b->backend)
        hal_close(b->backend);
    b->backend = NULL;
}

/* ---- faults ------------------------------------------------------------------------------- */

static void apply_event(bus_sim *b, const fi_event *e, uint64_t now_ns)
{
    int k = e->node;
    double until = e->duration >= FI_FOREVER ? FI_FOREVER : b->t + e->duration;
    switch (e->kind) {
    case FI_SILENT:
        b->nf[k].silent_until = until;
        say(b, "t=%.3f s: %s silent%s", b->t, name_of(k), until >= FI_FOREVER ? "" : " for a while");
        break;
    case FI_HB_STOP:
        b->nf[k].hb_stop_until = until;
        say(b, "t=%.3f s: %s stops its heartbeat", b->t, name_of(k));
        break;
    case FI_EMCY: {
        can_msg m;
        if (k == FI_NODE_DEV) {
            /* the device as a whole: every axis in FAULT, one EMCY naming none */
            for (int j = 0; j < 6; j++)
                drive_node_fault(&b->drive[j], (uint16_t)e->code, 0, &m);
            canp_emcy_msg(CANP_NODE_MAXIS, (uint16_t)e->code, b->drive[0].base.err_reg, 0, &m);
            push_from(b, k, &m);
        } else if (k < 6) {
            if (drive_node_fault(&b->drive[k], (uint16_t)e->code, 0, &m))
                push_from(b, k, &m);
        } else {
            canp_emcy_msg(CANP_NODE_FTS, (uint16_t)e->code, CANP_ERR_REG_GENERIC, 0, &m);
            push_from(b, k, &m);
        }
        b->stats.emcys++;
        say(b, "t=%.3f s: %s raises EMCY 0x%04x", b->t, name_of(k), e->code);
        break;
    }
    case FI_DROP_TPDO:
        b->nf[k].drop_tpdo += e->count;
        say(b, "t=%.3f s: %s loses its next %d TPDOs", b->t, name_of(k), e->count);
        break;
    case FI_DROP_RPDO:
        b->nf[k].drop_rpdo += e->count;
        say(b, "t=%.3f s: %s loses its next %d set points", b->t, name_of(k), e->count);
        break;
    case FI_DELAY_TPDO:
        b->nf[k].delay = e->count;
        b->nf[k].delay_until = until;
        say(b, "t=%.3f s: %s TPDOs %d SYNCs late", b->t, name_of(k), e->count);
        break;
    case FI_BUS_OFF:
        error_frame(b, CANF_ERR_BUSOFF, 0);
        b->bus_off = 1;
        b->bus_off_until_ns = now_ns + (uint64_t)(e->duration * 1e9);
        say(b, "t=%.3f s: bus-off for %.3f s (wall clock)", b->t, e->duration);
        break;
    case FI_PASSIVE:
        error_frame(b, CANF_ERR_CRTL, CANF_CRTL_TX_PASSIVE);
        b->passive = 1;
        b->passive_until = until;
        say(b, "t=%.3f s: error-passive", b->t);
        break;
    case FI_HAND:
        b->hand.mode = e->hand_on ? HAL_HAND_WRENCH : HAL_HAND_OFF;
        memcpy(b->hand.wrench, e->wrench, sizeof(b->hand.wrench));
        hal_sim_set_hand(b->backend, &b->hand);
        say(b, "t=%.3f s: hand %s", b->t, e->hand_on ? "wrench" : "off");
        break;
    case FI_SWITCH:
        b->hand.switch_pressed = (uint8_t)e->count;
        hal_sim_set_hand(b->backend, &b->hand);
        say(b, "t=%.3f s: enabling switches %d", b->t, e->count);
        break;
    default:
        break;
    }
}

int bus_sim_apply_line(bus_sim *b, const char *line, uint64_t now_ns, char *err, size_t errlen)
{
    fi_event e;
    int got = 0;
    if (fi_parse_line(line, &e, &got, err, errlen) != 0)
        return -1;
    if (!got)
        return 0;
    if (e.at != 0.0) {
        snprintf(err, errlen, "a control line applies at once: no 'at'");
        return -1;
    }
    if (e.node == FI_NODE_DEV && !b->opt.multi_axis) {
        snprintf(err, errlen, "'dev' needs the multi-axis profile");
        return -1;
    }
    if (b->opt.multi_axis && e.node >= 0 && e.node < 6 &&
        (e.kind == FI_HB_STOP || e.kind == FI_DROP_TPDO || e.kind == FI_DELAY_TPDO))
        e.node = FI_NODE_DEV;
    if (e.kind == FI_IDENTITY) {
        snprintf(err, errlen, "identity holds from start-up on: --inject only");
        return -1;
    }
    apply_event(b, &e, now_ns);
    return 0;
}

/* A TPDO on its way out: silent, lost, delayed or sent. */
static void route_tpdo(bus_sim *b, int k, const can_msg *m)
{
    bus_sim_node_faults *f = &b->nf[k];
    if (b->bus_off || silent(b, k)) {
        b->stats.tpdos_dropped++;
        return;
    }
    if (f->drop_tpdo > 0) {
        f->drop_tpdo--;
        b->stats.tpdos_dropped++;
        return;
    }
    if (f->delay > 0 && b->t < f->delay_until) {
        if (b->ndelayed < BUS_SIM_DELAY_MAX) {
            b->delayed[b->ndelayed].m = *m;
            b->delayed[b->ndelayed].release = b->syncs + (uint64_t)f->delay;
            b->ndelayed++;
            b->stats.tpdos_delayed++;
        }
        return;
    }
    push(b, m);
    b->stats.tpdos++;
}

static void release_delayed(bus_sim *b)
{
    int w = 0;
    for (int i = 0; i < b->ndelayed; i++) {
        if (b->delayed[i].release <= b->syncs) {
            if (!b->bus_off)
                push(b, &b->delayed[i].m);
        } else {
            b->delayed[w++] = b->delayed[i];
        }
    }
    b->ndelayed = w;
}

/* ---- one SYNC --------------------------------------------------------------------------------- */

static void on_sync(bus_sim *b, uint8_t counter, uint64_t now_ns)
{
    uint32_t us = first_base(b)->cycle_us;
    if (us > 0)
        b->period = us * 1e-6;
    for (int i = 0; i < b->nev; i++) {
        if (b->ev_done[i] || b->ev[i].at > b->t + 1e-9)
            continue;
        b->ev_done[i] = 1;
        apply_event(b, &b->ev[i], now_ns);
    }
    drive_joint_cmd cmd[6];
    int any = 0;
    for (int j = 0; j < 6; j++) {
        can_msg emcy;
        if (drive_node_sync(&b->drive[j], counter, &cmd[j], &emcy)) {
            push_from(b, j, &emcy);
            b->stats.emcys++;
            uint16_t code = can_get_u16(emcy.data);
            if (code)
                say(b, "t=%.3f s: %s EMCY 0x%04x (%s)", b->t, name_of(j), code, can_emcy_text(code));
        }
        any |= cmd[j].servo;
    }
    /* one servo-ON for the arm (hal.h): a drive that is not enabled while
     * others are holds its joint on the brake */
    hal_robot_command c;
    memset(&c, 0, sizeof(c));
    c.servo_on = (uint8_t)any;
    for (int j = 0; j < 6; j++) {
        if (cmd[j].servo) {
            c.qd[j] = cmd[j].qd;
            c.brake_release[j] = cmd[j].brake_release;
        } else {
            c.brake_release[j] = any ? 0 : cmd[j].brake_release;
        }
    }
    hal_robot_state st;
    hal_fts_sample fs;
    memset(&fs, 0, sizeof(fs));
    int ok = hal_robot_write(b->backend, &c) == HAL_OK &&
             hal_sim_step(b->backend, b->period) == HAL_OK &&
             hal_robot_read(b->backend, &st) == HAL_OK;
    if (!ok) {
        b->stats.plant_errors++;
        return;
    }
    int frc = hal_fts_read(b->backend, &fs);
    int fts_ok = frc == HAL_OK;

    b->syncs++;
    release_delayed(b);
    for (int j = 0; j < 6; j++) {
        can_msg tp;
        if (b->opt.multi_axis) {
            /* a silent axis keeps its last values and SYNC echo */
            if (!silent(b, j))
                drive_node_report(&b->drive[j], st.q[j], st.qd[j], st.drive[j], 0, &tp);
        } else if (drive_node_report(&b->drive[j], st.q[j], st.qd[j], st.drive[j],
                                     b->opt.fd_frames, &tp)) {
            route_tpdo(b, j, &tp);
        }
    }
    if (b->opt.multi_axis) {
        can_msg tp;
        if (maxis_node_tpdo(&b->dev, b->opt.fd_frames, &tp))
            route_tpdo(b, FI_NODE_DEV, &tp);
    }
    can_msg ft[2];
    int n = fts_node_sync(&b->fts, counter, &fs, fts_ok, b->opt.fd_frames, ft);
    for (int i = 0; i < n; i++)
        route_tpdo(b, 6, &ft[i]);
    b->t += b->period;
    b->last_sync_ns = now_ns;
    b->sync_lost = 0;
    b->stats.syncs++;
    if (b->passive && b->t >= b->passive_until) {
        b->passive = 0;
        error_frame(b, CANF_ERR_CRTL, CANF_CRTL_ACTIVE);
        say(b, "t=%.3f s: back to error-active", b->t);
    }
}

static void on_nmt(bus_sim *b, const can_msg *m, uint64_t now_ns)
{
    if (m->len < 2)
        return;
    uint8_t cmd = m->data[0], node = m->data[1];
    b->stats.nmts++;
    if (cmd == CANP_NMT_RESET_NODE && node == 0) {
        /* a new master: drive time starts again */
        b->t = 0.0;
        b->syncs = 0;
        b->ndelayed = 0;
    }
    if (cmd == CANP_NMT_START && node == 0) {
        /* the master's start-up SYNC comes one period before its first
         * control cycle: so that drive time = the executive's time */
        uint32_t us = first_base(b)->cycle_us;
        if (us > 0)
            b->period = us * 1e-6;
        b->t = -b->period;
    }
    for (int k = 0; k < BUS_SIM_NODES; k++) {
        if (!on_bus(b, k))
            continue;
        node_base *nb = base_of(b, k);
        if (node != 0 && node != nb->id)
            continue;
        can_msg boot;
        int booted = k < 6              ? drive_node_nmt(&b->drive[k], cmd, &boot)
                     : k == FI_NODE_DEV ? maxis_node_nmt(&b->dev, cmd, &boot)
                                        : fts_node_nmt(&b->fts, cmd, &boot);
        if (booted)
            push_from(b, k, &boot);
        /* a state change shows in a heartbeat at once */
        b->next_hb_ns[k] = nb->hb_ms ? now_ns : 0;
    }
}

void bus_sim_rx(bus_sim *b, const can_msg *m, uint64_t now_ns)
{
    if (m->flags & CAN_MSG_ERR)
        return;
    if (b->bus_off) {
        b->stats.rx_while_bus_off++;
        return;
    }
    uint32_t id = m->id;
    if (id == CANP_COB_NMT) {
        on_nmt(b, m, now_ns);
        return;
    }
    if (id == CANP_COB_SYNC) {
        on_sync(b, m->len >= 1 ? m->data[0] : 0, now_ns);
        return;
    }
    if ((id & 0x780u) == CANP_COB_SDO_RX) {
        uint8_t node = (uint8_t)(id & 0x7Fu);
        for (int k = 0; k < BUS_SIM_NODES; k++) {
            if (!on_bus(b, k))
                continue;
            node_base *nb = base_of(b, k);
            if (nb->id != node)
                continue;
            can_msg rsp;
            if (!silent(b, k) && node_base_sdo(nb, m, &rsp)) {
                push(b, &rsp);
                b->stats.sdos++;
                if (nb->hb_ms && b->next_hb_ns[k] == 0)
                    b->next_hb_ns[k] = now_ns; /* heartbeat starts once configured */
            }
        }
        return;
    }
    if (b->opt.multi_axis) {
        node_pdo *p = &b->dev.base.rpdo;
        if ((p->cob & CANP_COB_PDO_DISABLED) || (p->cob & 0x7FFu) != id || silent(b, FI_NODE_DEV))
            return;
        unsigned drop = 0;
        for (int j = 0; j < 6; j++)
            if (b->nf[j].drop_rpdo > 0) {
                b->nf[j].drop_rpdo--;
                b->stats.rpdos_dropped++;
                drop |= 1u << j;
            }
        int n = maxis_node_rpdo(&b->dev, m, drop);
        if (n > 0)
            b->stats.rpdos += (uint64_t)n;
        return;
    }
    /* RPDOs: every drive whose RPDO has this COB-ID (one each, or the FD group) */
    for (int j = 0; j < 6; j++) {
        node_pdo *p = &b->drive[j].base.rpdo;
        if ((p->cob & CANP_COB_PDO_DISABLED) || (p->cob & 0x7FFu) != id)
            continue;
        if (b->nf[j].drop_rpdo > 0) {
            b->nf[j].drop_rpdo--;
            b->stats.rpdos_dropped++;
            continue;
        }
        if (drive_node_rpdo(&b->drive[j], m) == 0)
            b->stats.rpdos++;
    }
}

void bus_sim_tick(bus_sim *b, uint64_t now_ns)
{
    if (b->bus_off) {
        if (now_ns < b->bus_off_until_ns)
            return;
        b->bus_off = 0;
        error_frame(b, CANF_ERR_RESTARTED, 0);
        say(b, "t=%.3f s: bus restarted after bus-off", b->t);
    }
    for (int k = 0; k < BUS_SIM_NODES; k++) {
        node_base *nb = base_of(b, k);
        if (!on_bus(b, k) || nb->hb_ms == 0) {
            b->next_hb_ns[k] = 0;
            continue;
        }
        if (b->next_hb_ns[k] == 0 || now_ns < b->next_hb_ns[k])
            continue;
        if (!silent(b, k) && !(b->t < b->nf[k].hb_stop_until)) {
            can_msg m;
            node_base_heartbeat(nb, &m);
            push(b, &m);
            b->stats.heartbeats++;
        }
        uint64_t p = (uint64_t)nb->hb_ms * 1000000ull;
        b->next_hb_ns[k] += p;
        if (b->next_hb_ns[k] <= now_ns)
            b->next_hb_ns[k] = now_ns + p;
    }
    if (!b->opt.lockstep && b->opt.sync_timeout > 0 && b->last_sync_ns && !b->sync_lost &&
        now_ns > b->last_sync_ns + (uint64_t)(b->opt.sync_timeout * 1e9)) {
        b->sync_lost = 1;
        int tripped = 0;
        for (int j = 0; j < 6; j++) {
            drive_node *d = &b->drive[j];
            /* a drive that holds on its brake with the servo off has
             * nothing to stop */
            int live = d->state == CIA402_OPERATION_ENABLED || !d->brake_applied;
            if (d->base.nmt != CANP_NMT_OPERATIONAL || d->state == CIA402_FAULT || !live)
                continue;
            can_msg emcy;
            if (drive_node_fault(d, CANP_EMCY_RPDO_TIMEOUT, 0, &emcy))
                push_from(b, j, &emcy);
            b->stats.sync_timeouts++;
            tripped++;
        }
        if (tripped)
            say(b, "no SYNC for %.3f s: %d drives stop and brake", b->opt.sync_timeout, tripped);
    }
}

int bus_sim_timeout_ms(const bus_sim *b, uint64_t now_ns)
{
    uint64_t next = now_ns + 100000000ull;
    for (int k = 0; k < BUS_SIM_NODES; k++)
        if (b->next_hb_ns[k] && b->next_hb_ns[k] < next)
            next = b->next_hb_ns[k];
    if (b->bus_off && b->bus_off_until_ns < next)
        next = b->bus_off_until_ns;
    if (!b->opt.lockstep && b->opt.sync_timeout > 0 && b->last_sync_ns && !b->sync_lost) {
        uint64_t s = b->last_sync_ns + (uint64_t)(b->opt.sync_timeout * 1e9);
        if (s < next)
            next = s;
    }
    if (next <= now_ns)
        return 0;
    return (int)((next - now_ns + 999999ull) / 1000000ull);
}
