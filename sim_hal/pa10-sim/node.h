/*
 * node.h - what every virtual CANopen node of pa10-sim has in common (CiA
 * 301): NMT state, the communication objects (0x1000..0x1A01) in an object
 * dictionary, PDO communication and mapping parameters with CiA 301's rules
 * for changing them, the SDO server, boot-up and heartbeat frames.
 *
 * NMT states of a node:
 *
 *   (power on / reset node / reset communication)
 *        --> [boot-up message] --> PRE-OPERATIONAL
 *   PRE-OPERATIONAL --start--> OPERATIONAL --stop--> STOPPED
 *   OPERATIONAL --enter pre-op--> PRE-OPERATIONAL --start--> OPERATIONAL
 *   SDO: pre-operational and operational. PDOs, SYNC, EMCY: operational
 *   (EMCY also pre-operational). STOPPED: NMT and heartbeat only.
 *
 * The application objects (CiA 402, FT channels) are added by drive_node.c
 * and fts_node.c. Pure logic.
 */
#ifndef PA10SIM_NODE_H
#define PA10SIM_NODE_H

#include <stdint.h>

#include "can_msg.h"
#include "od.h"

#ifdef __cplusplus
extern "C" {
#endif

#define NODE_MAX_MAP 16             /* mapping entries of a single-axis node's PDO */
#define NODE_MAP_CAP 24             /* ... of the multi-axis device (six axes x 4) */

typedef struct {
    uint8_t n_sub;              /* 0x1x00:0 (2: COB-ID and type) */
    uint32_t cob;               /* bit 31: not valid */
    uint8_t type;               /* transmission type: 1..240 every n-th SYNC */
    uint8_t n;                  /* number of mapped objects (0x1x00:0 of the mapping) */
    uint32_t map[NODE_MAP_CAP];
    uint8_t sync_count;         /* SYNCs since the last transmission */
    uint8_t sync_start;         /* TPDO :6 SYNC start value: first sent at the SYNC with this
                                   counter, then every type-th (0: from the first SYNC on) */
    uint8_t started;            /* the start SYNC has come (since NMT start) */
} node_pdo;

typedef struct {
    uint8_t id;
    uint8_t nmt;                /* canp_nmt_state */
    uint8_t fd_capable;         /* PDOs may be longer than 8 bytes (CAN FD) */
    uint32_t device_type;
    uint8_t err_reg;
    uint32_t cob_sync;
    uint32_t cycle_us;
    char name[4];
    uint16_t hb_ms;
    uint8_t ident_n;
    uint32_t ident[4];          /* vendor, product, revision, serial */
    uint32_t product_default;
    uint8_t sync_overflow;
    uint8_t has_rpdo, ntpdo;
    uint8_t sync_counter;       /* counter of the SYNC being answered (set by the node) */
    uint8_t max_map;            /* mapping entries per PDO (NODE_MAX_MAP; set before the first reset_comm) */
    node_pdo rpdo;
    node_pdo tpdo[2];
    od_table od;
} node_base;

/* Sets up the base and adds the communication objects to its dictionary.
 * The PDO defaults come from the node (node_base_set_*_default). */
void node_base_init(node_base *b, void *owner, uint8_t id, uint32_t device_type, uint32_t product,
                    uint32_t revision, uint32_t serial, const char name[4], int has_rpdo,
                    int ntpdo, int fd_capable);
/* Communication parameters back to their defaults (reset communication). */
void node_base_reset_comm(node_base *b, const node_pdo *rpdo_default, const node_pdo *tpdo_default);

/* Applies an NMT command addressed to this node. Returns 1 for a reset
 * (the caller resets what applies and sends the boot-up), else 0. */
int node_base_nmt(node_base *b, uint8_t cmd, int *reset_node);

/* Serves an SDO request to 0x600+id: fills rsp (0x580+id), returns 1 if
 * there is an answer. No answer in STOPPED. */
int node_base_sdo(node_base *b, const can_msg *req, can_msg *rsp);

/* Builds TPDO k from the dictionary if it is due at this SYNC; 1 if built. */
int node_base_tpdo(node_base *b, int k, int fd_frames, can_msg *m);

void node_base_bootup(const node_base *b, can_msg *m);
void node_base_heartbeat(const node_base *b, can_msg *m);

#ifdef __cplusplus
}
#endif

#endif
