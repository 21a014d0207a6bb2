/*
 * pa10_can.h - the `pa10_can` HAL instance: the PA10-6C's six joint drives
 * and its force/torque sensor as CANopen nodes on a SocketCAN interface
 * (can0 on the robot, vcan0 with sim_hal/pa10-sim in tests). The profile is
 * proto/can_profile.h; docs/can-profile.md describes it, the start-up, the
 * cycle, every fault with its detection time and reaction, and the bus-load
 * budget.
 *
 * Selected with `--hal pa10_can --can SPEC` (or [hal] can = SPEC), where
 *
 *     SPEC = IFACE[,fd][,lockstep][,per_joint|,multi_axis]
 *       fd        CAN FD: one 48-byte group RPDO, FD frames with bit-rate
 *                 switch for PDOs and SYNC (the interface needs MTU 72)
 *       per_joint the profile: six single-axis drives, nodes 1..6 (default)
 *       multi_axis the profile: one CiA 402 multi-axis device, node 1, axis k's
 *                 objects at +k x 0x800; one 32-byte RPDO and one 48-byte
 *                 TPDO per cycle for all six joints (needs fd)
 *       lockstep  for --clock sim against virtual drives: robot_read waits
 *                 (up to 250 ms) until every node has answered the last
 *                 SYNC, so that the run does not depend on how fast the
 *                 machine is. The one place where the cycle may block; never
 *                 use it on a real arm.
 *
 * Lifecycle (hal.h): open = NMT reset, boot-up of all seven nodes, SDO
 * configuration with identity and mode verification, NMT start, a start-up
 * cycle that every node must answer with its TPDOs (the first state); the
 * CiA 402 power state machine goes to OPERATION ENABLED only
 * while the firmware writes servo_on, one state per cycle. close = servos
 * off and brakes in one last RPDO + SYNC, NMT pre-operational to all nodes
 * (afterwards the nodes send nothing but heartbeats).
 */
#ifndef MODICAS_PA10_CAN_H
#define MODICAS_PA10_CAN_H

#include <stddef.h>
#include <stdint.h>

#include "can_fault.h"
#include "can_io.h"
#include "hal.h"

#ifdef __cplusplus
extern "C" {
#endif

#define PA10_CAN_IFACE_LEN 16
#define PA10_CAN_LOCKSTEP_TIMEOUT_MS 250
#define PA10_CAN_SDO_TIMEOUT_MS 500
#define PA10_CAN_BOOT_TIMEOUT_MS 2000
#define PA10_CAN_MAX_LOG 32

typedef struct {
    char iface[PA10_CAN_IFACE_LEN];
    uint8_t fd;
    uint8_t lockstep;
    uint8_t multi_axis;
} pa10_can_spec;

/* Parses "IFACE[,fd][,lockstep][,per_joint|,multi_axis]". 0, or -1 with a
 * message (multi_axis without fd is refused: its PDOs are 48 bytes). */
int pa10_can_parse_spec(const char *s, pa10_can_spec *out, char *err, size_t errlen);

typedef struct {
    uint64_t cycles;              /* SYNCs sent */
    uint64_t tx_frames, rx_frames;
    uint64_t tx_errors;           /* frames that could not be queued */
    uint64_t tpdo_late;           /* cycles a drive's TPDO was missing or stale (each counted) */
    uint64_t error_frames;
    uint64_t lockstep_timeouts;   /* lockstep waits that ran out */
    uint64_t rx_other;            /* frames of no interest (foreign SYNC, unknown COB-IDs) */
    uint32_t bus_events;          /* OR of every can_bus_event seen */
} pa10_can_stats;

/* The system-call table for the next hal_open() (NULL: the real one). */
void pa10_can_set_sys(const can_sys *sys);

/* The instance's statistics and fault log (from outside the cycle). */
int pa10_can_stats_get(pa10_can_stats *s);
int pa10_can_fault_count(void);
int pa10_can_fault_get(int i, can_fault_event *e);

hal_instance *hal_pa10_can_instance(void);

#ifdef __cplusplus
}
#endif

#endif
