/*
 * drive_node.c - a virtual PA10 joint drive (CiA 402, csv mode); see
 * drive_node.h.
 */
#include "drive_node.h"

#include <math.h>
#include <string.h>

#include "can_pdo.h"
#include "can_profile.h"
#include "can_sdo.h"
#include "hal.h"

static const double limit_deg[CANP_NUM_DRIVES] = CANP_LIMIT_DEG;
static const double vmax_deg[CANP_NUM_DRIVES] = CANP_VMAX_DEG_S;

/* The PA10-7C's product code: what a drive of the wrong arm answers. */
#define WRONG_PRODUCT 0x000A1007u

static uint32_t check_mode(void *owner, const od_entry *e, uint32_t v)
{
    (void)owner;
    (void)e;
    return (int8_t)(uint8_t)v == CANP_MODE_CSV ? 0 : CAN_SDO_ABORT_RANGE;
}

static void pdo_defaults(const drive_node *d, node_pdo *r, node_pdo t[2])
{
    uint8_t node = CANP_NODE_DRIVE(d->joint);
    memset(r, 0, sizeof(*r));
    memset(t, 0, 2 * sizeof(*t));
    r->cob = CANP_COB_RPDO1 + node;
    r->type = 1;
    r->n = 4;
    r->map[0] = CANP_MAP(CANP_OD_CONTROLWORD, 0, 16);
    r->map[1] = CANP_MAP(CANP_OD_TARGET_VELOCITY, 0, 32);
    r->map[2] = CANP_MAP(CANP_OD_PA10_COMMAND, 0, 8);
    r->map[3] = CANP_MAP(CANP_OD_PA10_COUNTER, 0, 8);
    t[0].cob = CANP_COB_TPDO1 + node;
    t[0].type = 1;
    t[0].n = 3;
    t[0].map[0] = CANP_MAP(CANP_OD_STATUSWORD, 0, 16);
    t[0].map[1] = CANP_MAP(CANP_OD_POSITION_ACTUAL, 0, 32);
    t[0].map[2] = CANP_MAP(CANP_OD_VELOCITY_SHORT, 0, 16);
}

static void app_defaults(drive_node *d)
{
    int j = d->joint;
    d->state = CIA402_SWITCH_ON_DISABLED; /* transitions 0 and 1 at power-on */
    d->cw = d->cw_prev = 0;
    d->err_code = 0;
    d->mode = d->mode_display = CANP_MODE_CSV;
    d->target_vel = 0;
    d->lim_n = 2;
    d->lim[0] = canp_rad_to_pos(-limit_deg[j] * M_PI / 180.0);
    d->lim[1] = canp_rad_to_pos(limit_deg[j] * M_PI / 180.0);
    d->vmax = (uint32_t)canp_rads_to_vel(vmax_deg[j] * M_PI / 180.0);
    d->supported_modes = CANP_SUPPORTED_MODES_CSV;
    d->pa10 = 0;
    d->counter = 0;
    d->wd_cycles = CANP_WATCHDOG_CYCLES;
    d->rx_fresh = 0;
    d->have_counter = 0;
    d->missed = 0;
    d->brake_applied = 1;
}

/* The drive's application objects, in its own dictionary (axis 0) or in a
 * multi-axis device's at +axis x 0x800. */
void drive_node_add_objects(drive_node *d, od_table *o, int axis)
{
#define AX(idx) CANP_AXIS_OBJ(idx, axis)
    od_add(o, AX(CANP_OD_PA10_COMMAND), 0, OD_U8, OD_RW | OD_MAP, &d->pa10, 0, 3, NULL, "PA10 command");
    od_add(o, AX(CANP_OD_PA10_COUNTER), 0, OD_U8, OD_RW | OD_MAP, &d->counter, 1, 0, NULL,
           "set point counter");
    od_add(o, AX(CANP_OD_VELOCITY_SHORT), 0, OD_I16, OD_R | OD_MAP, &d->vel16, 1, 0, NULL,
           "velocity actual (16 bit)");
    od_add(o, AX(CANP_OD_WATCHDOG_CYCLES), 0, OD_U8, OD_RW, &d->wd_cycles, 1, 100, NULL,
           "watchdog cycles");
    od_add(o, AX(CANP_OD_ERROR_CODE), 0, OD_U16, OD_R, &d->err_code, 1, 0, NULL, "error code");
    od_add(o, AX(CANP_OD_CONTROLWORD), 0, OD_U16, OD_RW | OD_MAP, &d->cw, 1, 0, NULL, "controlword");
    od_add(o, AX(CANP_OD_STATUSWORD), 0, OD_U16, OD_R | OD_MAP, &d->sw, 1, 0, NULL, "statusword");
    od_add(o, AX(CANP_OD_MODES), 0, OD_I8, OD_RW, &d->mode, 1, 0, check_mode, "modes of operation");
    od_add(o, AX(CANP_OD_MODES_DISPLAY), 0, OD_I8, OD_R, &d->mode_display, 1, 0, NULL,
           "modes of operation display");
    od_add(o, AX(CANP_OD_POSITION_ACTUAL), 0, OD_I32, OD_R | OD_MAP, &d->pos, 1, 0, NULL,
           "position actual value");
    od_add(o, AX(CANP_OD_VELOCITY_ACTUAL), 0, OD_I32, OD_R | OD_MAP, &d->vel, 1, 0, NULL,
           "velocity actual value");
    od_add(o, AX(CANP_OD_SW_POSITION_LIMIT), 0, OD_U8, OD_R, &d->lim_n, 1, 0, NULL, "highest sub-index");
    od_add(o, AX(CANP_OD_SW_POSITION_LIMIT), 1, OD_I32, OD_RW, &d->lim[0], 1, 0, NULL,
           "min position limit");
    od_add(o, AX(CANP_OD_SW_POSITION_LIMIT), 2, OD_I32, OD_RW, &d->lim[1], 1, 0, NULL,
           "max position limit");
    od_add(o, AX(CANP_OD_MAX_PROFILE_VELOCITY), 0, OD_U32, OD_RW, &d->vmax, 1, 0, NULL,
           "max profile velocity");
    od_add(o, AX(CANP_OD_TARGET_VELOCITY), 0, OD_I32, OD_RW | OD_MAP, &d->target_vel, 1, 0, NULL,
           "target velocity");
    od_add(o, AX(CANP_OD_SUPPORTED_MODES), 0, OD_U32, OD_R, &d->supported_modes, 1, 0, NULL,
           "supported drive modes");
#undef AX
}

void drive_node_init(drive_node *d, int joint, int fd_capable)
{
    memset(d, 0, sizeof(*d));
    d->joint = joint;
    node_base_init(&d->base, d, CANP_NODE_DRIVE(joint), CANP_DRIVE_DEVICE_TYPE,
                   CANP_DRIVE_PRODUCT, CANP_DRIVE_REVISION, 0x1000u + (uint32_t)joint, "PA10", 1, 1,
                   fd_capable);
    node_pdo r, t[2];
    pdo_defaults(d, &r, t);
    node_base_reset_comm(&d->base, &r, t);
    drive_node_add_objects(d, &d->base.od, 0);
    app_defaults(d);
}

void drive_node_reset(drive_node *d)
{
    node_pdo r, t[2];
    pdo_defaults(d, &r, t);
    node_base_reset_comm(&d->base, &r, t);
    app_defaults(d);
    d->base.ident[1] = d->wrong_identity ? WRONG_PRODUCT : d->base.product_default;
}

/* Leaving NMT operational: a drive without its master stops the joint
 * (CiA 402's "abort connection" reaction: disable operation). */
static void leave_operational(drive_node *d)
{
    if (d->state == CIA402_OPERATION_ENABLED)
        d->state = CIA402_SWITCHED_ON;
    d->rx_fresh = 0;
    d->missed = 0;
    d->have_counter = 0;
}

int drive_node_nmt(drive_node *d, uint8_t cmd, can_msg *out)
{
    uint8_t before = d->base.nmt;
    int reset_node = 0;
    int reset = node_base_nmt(&d->base, cmd, &reset_node);
    if (reset) {
        if (reset_node) {
            drive_node_reset(d);
        } else {
            node_pdo r, t[2];
            pdo_defaults(d, &r, t);
            node_base_reset_comm(&d->base, &r, t);
            leave_operational(d);
        }
        node_base_bootup(&d->base, out);
        return 1;
    }
    if (before == CANP_NMT_OPERATIONAL && d->base.nmt != CANP_NMT_OPERATIONAL)
        leave_operational(d);
    return 0;
}

int drive_node_rpdo(drive_node *d, const can_msg *m)
{
    node_pdo *p = &d->base.rpdo;
    if (d->base.nmt != CANP_NMT_OPERATIONAL || (p->cob & CANP_COB_PDO_DISABLED) || p->n == 0)
        return -1;
    drive_setpoint prev;
    drive_node_save(d, &prev);
    if (od_unpack(&d->base.od, p->map, p->n, m->data, m->len) != 0) {
        d->rx_short++;
        return -1;
    }
    return drive_node_accept(d, &prev);
}

void drive_node_save(const drive_node *d, drive_setpoint *s)
{
    s->cw = d->cw;
    s->target_vel = d->target_vel;
    s->pa10 = d->pa10;
    s->counter = d->counter;
}

void drive_node_restore(drive_node *d, const drive_setpoint *s)
{
    d->cw = s->cw;
    d->target_vel = s->target_vel;
    d->pa10 = s->pa10;
    d->counter = s->counter;
}

int drive_node_accept(drive_node *d, const drive_setpoint *prev)
{
    /* a duplicate or older set point (delayed on the way) is not a new one */
    if (d->have_counter && (int8_t)(uint8_t)(d->counter - d->last_counter) <= 0) {
        drive_node_restore(d, prev);
        d->rx_stale++;
        return -1;
    }
    d->have_counter = 1;
    d->last_counter = d->counter;
    d->rx_fresh = 1;
    return 0;
}

static void enter_fault(drive_node *d, uint16_t code)
{
    d->state = CIA402_FAULT;
    d->err_code = code;
    uint8_t reg = CANP_ERR_REG_GENERIC;
    if ((code & 0xF000) == 0x2000)
        reg |= CANP_ERR_REG_CURRENT;
    else if ((code & 0xF000) == 0x3000)
        reg |= CANP_ERR_REG_VOLTAGE;
    else if ((code & 0xF000) == 0x4000)
        reg |= CANP_ERR_REG_TEMPERATURE;
    else if ((code & 0xF000) == 0x8000)
        reg |= CANP_ERR_REG_COMM;
    else if ((code & 0xFF00) == 0xFF00)
        reg |= CANP_ERR_REG_MANUFACTURER;
    d->base.err_reg = reg;
}

int drive_node_fault(drive_node *d, uint16_t code, uint8_t detail, can_msg *emcy)
{
    enter_fault(d, code);
    if (d->base.nmt == CANP_NMT_STOPPED)
        return 0;
    canp_emcy_msg(d->base.id, code, d->base.err_reg, detail, emcy);
    emcy->data[CANP_EMCY_AXIS_BYTE] = d->emcy_axis;
    return 1;
}

int drive_node_sync(drive_node *d, uint8_t counter, drive_joint_cmd *cmd, can_msg *emcy)
{
    memset(cmd, 0, sizeof(*cmd));
    int raised = 0;
    d->echo = (uint8_t)(counter & 3u);
    if (d->base.nmt != CANP_NMT_OPERATIONAL) {
        /* no PDOs, no watchdog: the joint holds on its brake */
        return 0;
    }
    if (d->rx_fresh) {
        d->missed = 0;
    } else if (++d->missed >= d->wd_cycles && d->state != CIA402_FAULT) {
        raised = drive_node_fault(d, CANP_EMCY_RPDO_TIMEOUT, (uint8_t)d->missed, emcy);
    }
    d->rx_fresh = 0;

    cia402_cmd c = cia402_decode(d->cw, d->cw_prev);
    d->cw_prev = d->cw;
    cia402_state before = d->state;
    cia402_state next = cia402_step(d->state, c);
    /* PA10: the servo runs only while every set point says servo-ON */
    if (next == CIA402_OPERATION_ENABLED && !(d->pa10 & CANP_PA10_SERVO_ON))
        next = CIA402_SWITCHED_ON;
    d->state = next;
    if (before == CIA402_FAULT && next != CIA402_FAULT && !raised) {
        /* fault reset: the error is gone; say so (CiA 301: EMCY 0x0000) */
        d->err_code = 0;
        d->base.err_reg = 0;
        d->missed = 0;
        canp_emcy_msg(d->base.id, CANP_EMCY_NONE, 0, 0, emcy);
        emcy->data[CANP_EMCY_AXIS_BYTE] = d->emcy_axis;
        raised = 1;
    }

    int faulted = d->state == CIA402_FAULT || d->state == CIA402_FAULT_REACTION_ACTIVE ||
                  d->state == CIA402_NOT_READY;
    cmd->brake_release = (uint8_t)(!faulted && (d->pa10 & CANP_PA10_BRAKE_RELEASE));
    if (d->state == CIA402_OPERATION_ENABLED) {
        double vmax = canp_vel_to_rads((int32_t)d->vmax);
        double qd = canp_vel_to_rads(d->target_vel);
        if (qd > vmax) qd = vmax;
        if (qd < -vmax) qd = -vmax;
        /* software position limits: no motion further out */
        if ((d->pos <= d->lim[0] && qd < 0) || (d->pos >= d->lim[1] && qd > 0))
            qd = 0.0;
        cmd->servo = 1;
        cmd->qd = qd;
    }
    return raised;
}

int drive_node_report(drive_node *d, double q, double qd, uint32_t plant_bits, int fd_frames,
                      can_msg *tpdo)
{
    d->pos = canp_rad_to_pos(q);
    d->vel = canp_rads_to_vel(qd);
    d->vel16 = canp_rads_to_vel16(qd);
    d->brake_applied = (plant_bits & HAL_DRV_BRAKE_ON) ? 1 : 0;
    d->at_limit = (plant_bits & HAL_DRV_LIMIT) || d->pos <= d->lim[0] || d->pos >= d->lim[1];
    uint16_t sw = cia402_statusword_bits(d->state);
    if (d->brake_applied)
        sw |= CANP_SW_BRAKE_APPLIED;
    if (d->at_limit)
        sw |= CANP_SW_INTERNAL_LIMIT;
    if (d->state == CIA402_OPERATION_ENABLED)
        sw |= CANP_SW_FOLLOWING;
    if (d->base.nmt == CANP_NMT_OPERATIONAL)
        sw |= CANP_SW_REMOTE;
    sw |= (uint16_t)(d->echo << CANP_SW_SYNC_ECHO_SHIFT);
    d->sw = sw;
    return node_base_tpdo(&d->base, 0, fd_frames, tpdo);
}
