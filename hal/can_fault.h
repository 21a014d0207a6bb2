/*
 * can_fault.h - what can go wrong on the bus, classified: SocketCAN error
 * frames into bus events, EMCY codes into names, and the master's latched
 * fault causes into one line of text naming the node, the joint and the
 * cause. Pure functions (the error-frame bits are the kernel's ABI values,
 * <linux/can/error.h>; hal/can_io.c checks that they agree).
 *
 * docs/can-profile.md, "Faults", has the table of each cause with its
 * detection time, the runtime fault it becomes and the reaction.
 */
#ifndef MODICAS_CAN_FAULT_H
#define MODICAS_CAN_FAULT_H

#include <stddef.h>
#include <stdint.h>

#include "can_msg.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Error classes in the id of an error frame (CAN_ERR_* of <linux/can/error.h>). */
#define CANF_ERR_TX_TIMEOUT 0x00000001u
#define CANF_ERR_LOSTARB 0x00000002u
#define CANF_ERR_CRTL 0x00000004u
#define CANF_ERR_PROT 0x00000008u
#define CANF_ERR_TRX 0x00000010u
#define CANF_ERR_ACK 0x00000020u
#define CANF_ERR_BUSOFF 0x00000040u
#define CANF_ERR_BUSERROR 0x00000080u
#define CANF_ERR_RESTARTED 0x00000100u
/* data[1] of a CANF_ERR_CRTL frame */
#define CANF_CRTL_RX_OVERFLOW 0x01u
#define CANF_CRTL_TX_OVERFLOW 0x02u
#define CANF_CRTL_RX_WARNING 0x04u
#define CANF_CRTL_TX_WARNING 0x08u
#define CANF_CRTL_RX_PASSIVE 0x10u
#define CANF_CRTL_TX_PASSIVE 0x20u
#define CANF_CRTL_ACTIVE 0x40u

/* Bus events one error frame can carry (a frame may carry several). */
enum can_bus_event {
    CAN_BUS_BUS_OFF = 1u << 0,
    CAN_BUS_PASSIVE = 1u << 1,      /* error-passive (rx or tx counter >= 128) */
    CAN_BUS_WARNING = 1u << 2,      /* error counter >= 96 */
    CAN_BUS_ACTIVE = 1u << 3,       /* back to error-active */
    CAN_BUS_RESTARTED = 1u << 4,    /* the controller restarted after bus-off */
    CAN_BUS_OVERFLOW = 1u << 5,     /* rx/tx buffer overflow: frames lost */
    CAN_BUS_NO_ACK = 1u << 6,       /* nobody acknowledged: alone on the bus */
    CAN_BUS_ERROR = 1u << 7         /* protocol / transceiver / bus error, lost arbitration, tx timeout */
};

/* The bus events of an error frame (0 for a frame that is not one). */
uint32_t can_fault_classify(const can_msg *m);
/* "bus-off|error-passive" for a set of events. */
const char *can_bus_events_str(uint32_t ev, char *buf, size_t len);

/* Name of an EMCY error code ("continuous over-current"). */
const char *can_emcy_text(uint16_t code);

/* Latched causes of the master, per node or for the bus. */
typedef enum {
    CANF_NONE = 0,
    CANF_TPDO_MISSING,      /* no TPDO for CANP_TPDO_MISS_LIMIT cycles */
    CANF_TPDO_STALE,        /* TPDOs answer an older SYNC (delayed) */
    CANF_HEARTBEAT_LOST,    /* no heartbeat within the consumer time */
    CANF_NMT_STATE,         /* the heartbeat reports a state other than operational */
    CANF_BOOTUP,            /* the node restarted (boot-up message) */
    CANF_EMCY,              /* an emergency message (code in `code`) */
    CANF_DRIVE_FAULT,       /* the statusword shows FAULT without an EMCY */
    CANF_WATCHDOG,          /* the drive's own watchdog (EMCY 0x8250) */
    CANF_BUS_OFF,
    CANF_ERROR_PASSIVE,
    CANF_TX_FAILED,         /* a frame could not be queued for sending */
    CANF__COUNT
} can_fault_cause;

typedef struct {
    can_fault_cause cause;
    uint8_t node;           /* 0: the bus */
    uint16_t code;          /* EMCY code, NMT state, ... */
    uint32_t detail;        /* cycles missed, ms since the last heartbeat, errno, ... */
    uint64_t cycle;         /* control cycle of the detection */
    uint8_t axis;           /* multi-axis device: the axis 1..6 (joint axis-1); 0: none */
} can_fault_event;

const char *can_fault_cause_name(can_fault_cause c);
/* Name of the node: "S1".."W3", "FT sensor", "bus", "node N". */
const char *can_node_name(uint8_t node);
/* One line: "drive E1 (node 3): EMCY 0x2310 continuous over-current";
 * an axis of the multi-axis device: "axis E1 (node 1, axis 3): ...". */
int can_fault_format(const can_fault_event *e, char *buf, size_t len);

#ifdef __cplusplus
}
#endif

#endif
