/*
 * node.c - the CiA 301 part of the virtual nodes; see node.h.
 */
#include "node.h"

#include <string.h>

#include "can_pdo.h"
#include "can_profile.h"
#include "can_sdo.h"

static node_pdo *pdo_of(node_base *b, uint16_t index)
{
    switch (index) {
    case CANP_OD_RPDO1_COMM:
    case CANP_OD_RPDO1_MAP: return &b->rpdo;
    case CANP_OD_TPDO1_COMM:
    case CANP_OD_TPDO1_MAP: return &b->tpdo[0];
    case CANP_OD_TPDO2_COMM:
    case CANP_OD_TPDO2_MAP: return &b->tpdo[1];
    default: return NULL;
    }
}

static unsigned max_pdo_bytes(const node_base *b)
{
    return b->fd_capable ? 64u : 8u;
}

/* COB-ID: its 11 bits may change only while the PDO is not valid. */
static uint32_t check_cob(void *owner, const od_entry *e, uint32_t v)
{
    node_base *b = owner;
    node_pdo *p = pdo_of(b, e->index);
    if (!p)
        return CAN_SDO_ABORT_GENERAL;
    if (v & 0x60000000u)                    /* no extended frames, no RTR */
        return CAN_SDO_ABORT_RANGE;
    int was_valid = !(p->cob & CANP_COB_PDO_DISABLED), valid = !(v & CANP_COB_PDO_DISABLED);
    if (was_valid && valid && (v & 0x7FFu) != (p->cob & 0x7FFu))
        return CAN_SDO_ABORT_RANGE;
    if (valid && p->n > 0 && od_mapping_bytes(p->map, p->n) > max_pdo_bytes(b))
        return CAN_SDO_ABORT_PDO_LENGTH;
    return 0;
}

/* Mapping count: checks the entries; mapping entries: only while count = 0
 * and the PDO is not valid (CiA 301's procedure). */
static uint32_t check_map(void *owner, const od_entry *e, uint32_t v)
{
    node_base *b = owner;
    node_pdo *p = pdo_of(b, e->index);
    if (!p)
        return CAN_SDO_ABORT_GENERAL;
    if (!(p->cob & CANP_COB_PDO_DISABLED))
        return CAN_SDO_ABORT_STATE;
    if (e->sub == 0) {
        if (v > b->max_map)
            return CAN_SDO_ABORT_PDO_LENGTH;
        return od_check_mapping(&b->od, p->map, (int)v, max_pdo_bytes(b));
    }
    if (p->n != 0)
        return CAN_SDO_ABORT_STATE;
    return 0;
}

static uint32_t check_sync_overflow(void *owner, const od_entry *e, uint32_t v)
{
    node_base *b = owner;
    (void)e;
    if (b->cycle_us != 0)
        return CAN_SDO_ABORT_STATE;
    if (v == 1 || v > 240)
        return CAN_SDO_ABORT_RANGE;
    return 0;
}

static void add_pdo(node_base *b, node_pdo *p, uint16_t comm, uint16_t map, int tx)
{
    od_table *t = &b->od;
    od_add(t, comm, 0, OD_U8, OD_R, &p->n_sub, 0, 0, NULL, "highest sub-index");
    od_add(t, comm, 1, OD_U32, OD_RW, &p->cob, 1, 0, check_cob, "COB-ID");
    od_add(t, comm, 2, OD_U8, OD_RW, &p->type, 0, 255, NULL, "transmission type");
    od_add(t, map, 0, OD_U8, OD_RW, &p->n, 0, b->max_map, check_map, "number of mapped objects");
    for (int i = 0; i < b->max_map; i++)
        od_add(t, map, (uint8_t)(i + 1), OD_U32, OD_RW, &p->map[i], 1, 0, check_map,
               tx ? "TPDO mapping entry" : "RPDO mapping entry");
}

void node_base_init(node_base *b, void *owner, uint8_t id, uint32_t device_type, uint32_t product,
                    uint32_t revision, uint32_t serial, const char name[4], int has_rpdo,
                    int ntpdo, int fd_capable)
{
    memset(b, 0, sizeof(*b));
    b->id = id;
    b->nmt = CANP_NMT_PREOPERATIONAL;
    b->fd_capable = (uint8_t)fd_capable;
    b->device_type = device_type;
    b->ident_n = 4;
    b->ident[0] = CANP_VENDOR_ID;
    b->ident[1] = product;
    b->product_default = product;
    b->ident[2] = revision;
    b->ident[3] = serial;
    memcpy(b->name, name, 4);
    b->has_rpdo = (uint8_t)has_rpdo;
    b->ntpdo = (uint8_t)ntpdo;
    b->max_map = NODE_MAX_MAP;
    od_table *t = &b->od;
    od_init(t, owner, &b->nmt);
    (void)t;
}

/* The dictionary entries of the base: added after init so that the owner
 * (the node struct that embeds the base) is known to the check functions. */
static void add_common(node_base *b)
{
    od_table *t = &b->od;
    od_add(t, CANP_OD_DEVICE_TYPE, 0, OD_U32, OD_R, &b->device_type, 1, 0, NULL, "device type");
    od_add(t, CANP_OD_ERROR_REGISTER, 0, OD_U8, OD_R, &b->err_reg, 1, 0, NULL, "error register");
    od_add(t, CANP_OD_COB_SYNC, 0, OD_U32, OD_R, &b->cob_sync, 1, 0, NULL, "COB-ID SYNC");
    od_add(t, CANP_OD_CYCLE_PERIOD, 0, OD_U32, OD_RW, &b->cycle_us, 0, 1000000, NULL,
           "communication cycle period");
    od_add(t, CANP_OD_DEVICE_NAME, 0, OD_STR4, OD_R, b->name, 1, 0, NULL, "device name");
    od_add(t, CANP_OD_HB_PRODUCER, 0, OD_U16, OD_RW, &b->hb_ms, 0, 65535, NULL,
           "producer heartbeat time");
    od_add(t, CANP_OD_IDENTITY, 0, OD_U8, OD_R, &b->ident_n, 1, 0, NULL, "highest sub-index");
    for (int i = 0; i < 4; i++)
        od_add(t, CANP_OD_IDENTITY, (uint8_t)(i + 1), OD_U32, OD_R, &b->ident[i], 1, 0, NULL,
               "identity");
    od_add(t, CANP_OD_SYNC_OVERFLOW, 0, OD_U8, OD_RW, &b->sync_overflow, 0, 240,
           check_sync_overflow, "synchronous counter overflow value");
    if (b->has_rpdo)
        add_pdo(b, &b->rpdo, CANP_OD_RPDO1_COMM, CANP_OD_RPDO1_MAP, 0);
    if (b->ntpdo >= 1)
        add_pdo(b, &b->tpdo[0], CANP_OD_TPDO1_COMM, CANP_OD_TPDO1_MAP, 1);
    if (b->ntpdo >= 2)
        add_pdo(b, &b->tpdo[1], CANP_OD_TPDO2_COMM, CANP_OD_TPDO2_MAP, 1);
}

void node_base_reset_comm(node_base *b, const node_pdo *rpdo_default, const node_pdo *tpdo_default)
{
    if (b->od.n == 0)
        add_common(b);
    b->err_reg = 0;
    b->cob_sync = CANP_COB_SYNC;
    b->cycle_us = 0;
    b->hb_ms = 0;
    b->sync_overflow = 0;
    if (rpdo_default)
        b->rpdo = *rpdo_default;
    for (int k = 0; k < b->ntpdo; k++)
        b->tpdo[k] = tpdo_default[k];
    b->rpdo.n_sub = 2;
    b->tpdo[0].n_sub = b->tpdo[1].n_sub = 2;
}

int node_base_nmt(node_base *b, uint8_t cmd, int *reset_node)
{
    *reset_node = 0;
    switch (cmd) {
    case CANP_NMT_START:
        b->nmt = CANP_NMT_OPERATIONAL;
        for (int k = 0; k < 2; k++)
            b->tpdo[k].started = b->tpdo[k].sync_count = 0;
        return 0;
    case CANP_NMT_STOP:
        b->nmt = CANP_NMT_STOPPED;
        return 0;
    case CANP_NMT_PREOP:
        b->nmt = CANP_NMT_PREOPERATIONAL;
        return 0;
    case CANP_NMT_RESET_NODE:
        *reset_node = 1;
        b->nmt = CANP_NMT_PREOPERATIONAL;
        return 1;
    case CANP_NMT_RESET_COMM:
        b->nmt = CANP_NMT_PREOPERATIONAL;
        return 1;
    default:
        return 0;
    }
}

int node_base_sdo(node_base *b, const can_msg *req, can_msg *rsp)
{
    if (b->nmt == CANP_NMT_STOPPED)
        return 0;
    memset(rsp, 0, sizeof(*rsp));
    rsp->id = CANP_COB_SDO_TX + b->id;
    rsp->len = 8;
    return od_sdo_serve(&b->od, req->data, req->len, rsp->data);
}

int node_base_tpdo(node_base *b, int k, int fd_frames, can_msg *m)
{
    node_pdo *p = &b->tpdo[k];
    if (k >= b->ntpdo || b->nmt != CANP_NMT_OPERATIONAL || (p->cob & CANP_COB_PDO_DISABLED) ||
        p->n == 0)
        return 0;
    uint8_t every = p->type == 0 ? 1 : p->type;
    if (every > 240)
        return 0; /* event-driven types are not used by the profile */
    if (p->sync_start && !p->started) {
        /* CiA 301 SYNC start value: the phase of an every-n-th TPDO */
        if (b->sync_counter != p->sync_start)
            return 0;
        p->started = 1;
    } else if (++p->sync_count < every) {
        return 0;
    }
    p->sync_count = 0;
    memset(m, 0, sizeof(*m));
    m->id = p->cob & 0x7FFu;
    unsigned len = od_pack(&b->od, p->map, p->n, m->data);
    if (len > 8 || fd_frames) {
        m->flags = CAN_MSG_FD | CAN_MSG_BRS;
        m->len = can_fd_len_round(len);
    } else {
        m->len = (uint8_t)len;
    }
    return 1;
}

void node_base_bootup(const node_base *b, can_msg *m)
{
    canp_heartbeat_msg(b->id, CANP_NMT_BOOTUP, m);
}

void node_base_heartbeat(const node_base *b, can_msg *m)
{
    canp_heartbeat_msg(b->id, b->nmt, m);
}
