/*
 * maxis_node.c - the multi-axis device of the multi-axis profile; see
 * maxis_node.h.
 */
#include "maxis_node.h"

#include <string.h>

#include "can_profile.h"

static void pdo_defaults(node_pdo *r, node_pdo t[2])
{
    memset(r, 0, sizeof(*r));
    memset(t, 0, 2 * sizeof(*t));
    r->cob = CANP_COB_RPDO1 + CANP_NODE_MAXIS;
    r->type = 1;
    t[0].cob = CANP_COB_TPDO1 + CANP_NODE_MAXIS;
    t[0].type = 1;
    for (int k = 0; k < MAXIS_AXES; k++) {
        r->map[r->n++] = CANP_MAP(CANP_AXIS_OBJ(CANP_OD_CONTROLWORD, k), 0, 16);
        r->map[r->n++] = CANP_MAP(CANP_AXIS_OBJ(CANP_OD_TARGET_VELOCITY_24, k), 0, 24);
        t[0].map[t[0].n++] = CANP_MAP(CANP_AXIS_OBJ(CANP_OD_STATUSWORD, k), 0, 16);
        t[0].map[t[0].n++] = CANP_MAP(CANP_AXIS_OBJ(CANP_OD_POSITION_ACTUAL, k), 0, 32);
        t[0].map[t[0].n++] = CANP_MAP(CANP_AXIS_OBJ(CANP_OD_VELOCITY_SHORT, k), 0, 16);
    }
    r->map[r->n++] = CANP_MAP(CANP_OD_MAXIS_COMMAND, 0, 8);
    r->map[r->n++] = CANP_MAP(CANP_OD_MAXIS_COUNTER, 0, 8);
}

/* The axes follow the device's NMT state (their own bases never see the bus). */
static void mirror_nmt(maxis_node *m)
{
    for (int k = 0; k < MAXIS_AXES; k++)
        m->axis[k]->base.nmt = m->base.nmt;
}

/* The PA10-7C's controller: what a device of the wrong arm answers. */
#define WRONG_PRODUCT 0x000A1070u

void maxis_node_init(maxis_node *m, drive_node *axes[MAXIS_AXES])
{
    memset(m, 0, sizeof(*m));
    node_base_init(&m->base, m, CANP_NODE_MAXIS, CANP_DRIVE_DEVICE_TYPE, CANP_MAXIS_PRODUCT,
                   CANP_DRIVE_REVISION, 0x2000u, "PA10", 1, 1, 1);
    m->base.max_map = NODE_MAP_CAP;
    node_pdo r, t[2];
    pdo_defaults(&r, t);
    node_base_reset_comm(&m->base, &r, t);
    for (int k = 0; k < MAXIS_AXES; k++) {
        m->axis[k] = axes[k];
        axes[k]->emcy_axis = (uint8_t)(k + 1);
        axes[k]->base.id = CANP_NODE_MAXIS; /* its EMCYs come from the device */
        m->axis_type[k] = CANP_DRIVE_DEVICE_TYPE;
        od_add(&m->base.od, CANP_AXIS_OBJ(CANP_OD_AXIS_DEVICE_TYPE, k), 0, OD_U32, OD_R,
               &m->axis_type[k], 1, 0, NULL, "device type of the axis");
        drive_node_add_objects(axes[k], &m->base.od, k);
        od_add(&m->base.od, CANP_AXIS_OBJ(CANP_OD_TARGET_VELOCITY_24, k), 0, OD_I24,
               OD_RW | OD_MAP, &axes[k]->target_vel, 1, 0, NULL, "target velocity (24 bit)");
    }
    od_add(&m->base.od, CANP_OD_MAXIS_COMMAND, 0, OD_U8, OD_RW | OD_MAP, &m->command, 1, 0, NULL,
           "device command");
    od_add(&m->base.od, CANP_OD_MAXIS_COUNTER, 0, OD_U8, OD_RW | OD_MAP, &m->counter, 1, 0, NULL,
           "device set point counter");
    mirror_nmt(m);
}

void maxis_node_reset(maxis_node *m)
{
    node_pdo r, t[2];
    pdo_defaults(&r, t);
    node_base_reset_comm(&m->base, &r, t);
    for (int k = 0; k < MAXIS_AXES; k++) {
        drive_node_reset(m->axis[k]);
        m->axis[k]->base.id = CANP_NODE_MAXIS;
    }
    m->base.ident[1] = m->wrong_identity ? WRONG_PRODUCT : m->base.product_default;
    mirror_nmt(m);
}

int maxis_node_nmt(maxis_node *m, uint8_t cmd, can_msg *out)
{
    int reset_node = 0;
    uint8_t before = m->base.nmt;
    int reset = node_base_nmt(&m->base, cmd, &reset_node);
    if (reset) {
        if (reset_node) {
            maxis_node_reset(m);
        } else {
            node_pdo r, t[2];
            pdo_defaults(&r, t);
            node_base_reset_comm(&m->base, &r, t);
        }
    }
    /* each axis leaves operational as a drive does (drive_node_nmt's rules) */
    for (int k = 0; k < MAXIS_AXES; k++) {
        drive_node *d = m->axis[k];
        d->base.nmt = before;
        uint8_t axis_cmd = cmd;
        if (reset)
            axis_cmd = CANP_NMT_PREOP; /* the axis objects were reset above (or stay) */
        can_msg unused;
        drive_node_nmt(d, axis_cmd, &unused);
        d->base.id = CANP_NODE_MAXIS;
    }
    mirror_nmt(m);
    if (reset) {
        node_base_bootup(&m->base, out);
        return 1;
    }
    return 0;
}

int maxis_node_rpdo(maxis_node *m, const can_msg *f, unsigned drop)
{
    node_pdo *p = &m->base.rpdo;
    if (m->base.nmt != CANP_NMT_OPERATIONAL || (p->cob & CANP_COB_PDO_DISABLED) || p->n == 0)
        return -1;
    drive_setpoint prev[MAXIS_AXES];
    for (int k = 0; k < MAXIS_AXES; k++)
        drive_node_save(m->axis[k], &prev[k]);
    if (od_unpack(&m->base.od, p->map, p->n, f->data, f->len) != 0) {
        for (int k = 0; k < MAXIS_AXES; k++)
            m->axis[k]->rx_short++;
        return -1;
    }
    int taken = 0;
    for (int k = 0; k < MAXIS_AXES; k++) {
        /* the device's command byte and counter are every axis's */
        drive_node *d = m->axis[k];
        d->pa10 = (uint8_t)(((m->command & CANP_PA10_SERVO_ON) ? CANP_PA10_SERVO_ON : 0) |
                            ((m->command & CANP_MAXIS_BRAKE(k)) ? CANP_PA10_BRAKE_RELEASE : 0));
        d->counter = m->counter;
        if (drop & (1u << k)) {
            drive_node_restore(m->axis[k], &prev[k]);
            continue;
        }
        if (drive_node_accept(m->axis[k], &prev[k]) == 0)
            taken++;
    }
    return taken;
}

int maxis_node_tpdo(maxis_node *m, int fd_frames, can_msg *out)
{
    return node_base_tpdo(&m->base, 0, fd_frames, out);
}
