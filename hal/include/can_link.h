/*
 * can_link.h - what the kernel says about a CAN network interface: its
 * flags, bit timing, restart delay, controller state and error counters
 * (rtnetlink RTM_GETLINK, IFLA_LINKINFO / IFLA_INFO_DATA, linux/can/netlink.h),
 * and its transmit queue length.
 *
 * Contract:
 *   - can_link_query() asks the kernel once (one netlink request and its
 *     reply, blocking): never call it from the real-time cycle. It is for
 *     the readiness check (modicasd --check-rt) and diagnostics.
 *   - A virtual interface (vcan) has no bit timing: kind is "vcan",
 *     bitrate 0, has_timing 0. A real CAN controller reports kind "can".
 *   - Returns 0 and fills *out, or -1 with the reason in err (no such
 *     interface, not CAN, netlink refused).
 */
#ifndef MODICAS_CAN_LINK_H
#define MODICAS_CAN_LINK_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    CAN_LINK_ERROR_ACTIVE = 0, /* the values of enum can_state (linux/can/netlink.h) */
    CAN_LINK_ERROR_WARNING = 1,
    CAN_LINK_ERROR_PASSIVE = 2,
    CAN_LINK_BUS_OFF = 3,
    CAN_LINK_STOPPED = 4,
    CAN_LINK_SLEEPING = 5,
    CAN_LINK_STATE_UNKNOWN = 99
} can_link_state;

typedef struct {
    char kind[16];         /* IFLA_INFO_KIND: "can", "vcan", "vxcan", ... */
    int up;                /* IFF_UP set */
    int running;           /* IFF_RUNNING (carrier): a controller not bus-off */
    int mtu;               /* 16 classic, 72 CAN FD */
    uint32_t txqueuelen;
    int has_timing;        /* a controller with bit timing (kind "can") */
    uint32_t bitrate;      /* nominal (arbitration) bit rate [bit/s] */
    uint32_t sample_point; /* tenths of a percent (875 = 87.5 %) */
    uint32_t data_bitrate; /* CAN FD data phase [bit/s], 0 when not FD */
    uint32_t restart_ms;   /* automatic restart after bus-off (0: off) */
    can_link_state state;
    int has_berr;          /* the driver reports error counters */
    uint16_t txerr, rxerr; /* transmit / receive error counters */
    uint64_t rx_errors, tx_errors; /* netdev statistics */
} can_link_info;

/* Fill *out for interface `ifname`. 0 on success, -1 with err. */
int can_link_query(const char *ifname, can_link_info *out, char *err, size_t errlen);

/* The state as `ip -details link` spells it ("ERROR-ACTIVE", "BUS-OFF", ...). */
const char *can_link_state_name(can_link_state s);

#ifdef __cplusplus
}
#endif

#endif
