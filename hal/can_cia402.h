/*
 * can_cia402.h - the CiA 402 power drive state machine, both ends of it:
 * the drive's transition function (used by the virtual drives) and the
 * master's decoding of the statusword and choice of the next controlword
 * (used by hal/pa10_can.c). Pure functions, no state of their own.
 *
 *            +--------------------+   13 (fault, from any state)
 *            | NOT READY TO       |-----------------------------+
 *            | SWITCH ON          |                             v
 *            +--------------------+                  +--------------------+
 *                      | 1 (automatic)               | FAULT REACTION     |
 *                      v                             | ACTIVE (brake)     |
 *            +--------------------+  15 fault reset  +--------------------+
 *     +----->| SWITCH ON DISABLED |<---------+                | 14 (automatic)
 *     |      +--------------------+          |                v
 *     |       2 shutdown |  ^ 7 disable      |       +--------------------+
 *     |                  v  | voltage/qstop  +-------| FAULT              |
 *     |      +--------------------+                  +--------------------+
 *     |      | READY TO SWITCH ON |<----------------------+
 *     |      +--------------------+  6 shutdown           |
 *  9, 10, 12  3 switch on |  ^                            | 8 shutdown
 *     |                  v  |                             |
 *     |      +--------------------+                       |
 *     +------| SWITCHED ON        |                       |
 *     |      +--------------------+                       |
 *     |     4 enable op |  ^ 5 disable operation          |
 *     |                 v  |                              |
 *     |      +--------------------+ 11 quick stop +--------------------+
 *     +------| OPERATION ENABLED  |-------------->| QUICK STOP ACTIVE  |
 *            +--------------------+               +--------------------+
 *
 * Guarantees (PA10 semantics, sim_hal/pa10-sim/drive_node.c): the servo
 * loop runs only in OPERATION ENABLED; FAULT REACTION ACTIVE and FAULT
 * apply the brake; QUICK STOP ACTIVE stops at once and falls to SWITCH ON
 * DISABLED at the next cycle (quick stop option code 0: no ramp, the PA10's
 * drive has none). A fault is sticky until a fault reset (rising edge of
 * controlword bit 7), because a drive that clears its own fault hides it.
 */
#ifndef MODICAS_CAN_CIA402_H
#define MODICAS_CAN_CIA402_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    CIA402_NOT_READY = 0,
    CIA402_SWITCH_ON_DISABLED = 1,
    CIA402_READY_TO_SWITCH_ON = 2,
    CIA402_SWITCHED_ON = 3,
    CIA402_OPERATION_ENABLED = 4,
    CIA402_QUICK_STOP_ACTIVE = 5,
    CIA402_FAULT_REACTION_ACTIVE = 6,
    CIA402_FAULT = 7,
    CIA402__COUNT
} cia402_state;

/* Device commands decoded from a controlword. */
typedef enum {
    CIA402_CMD_NONE = 0,            /* no valid command (keeps the state) */
    CIA402_CMD_SHUTDOWN,
    CIA402_CMD_SWITCH_ON,           /* = disable operation */
    CIA402_CMD_ENABLE_OPERATION,    /* = switch on + enable operation */
    CIA402_CMD_DISABLE_VOLTAGE,
    CIA402_CMD_QUICK_STOP,
    CIA402_CMD_FAULT_RESET          /* rising edge of bit 7 */
} cia402_cmd;

const char *cia402_state_name(cia402_state s);

/* ---- the drive's side ---- */

/* Decodes a controlword, given the previous one (the fault reset is an edge). */
cia402_cmd cia402_decode(uint16_t cw, uint16_t prev_cw);

/* One transition of the drive: the state after command cmd in state s.
 * Commands that do not apply in s keep it. NOT READY goes to SWITCH ON
 * DISABLED (1) and FAULT REACTION ACTIVE to FAULT (14) by themselves; a
 * QUICK STOP ACTIVE drive has stopped and goes to SWITCH ON DISABLED (12). */
cia402_state cia402_step(cia402_state s, cia402_cmd cmd);

/* The state bits (0-6) of the statusword for s (bit 4 voltage enabled,
 * bit 5 quick stop inactive as a real drive shows them). */
uint16_t cia402_statusword_bits(cia402_state s);

/* ---- the master's side ---- */

/* The state a statusword reports (CiA 402 table of masks). An undefined
 * pattern reads as NOT READY. */
cia402_state cia402_from_statusword(uint16_t sw);

/* The controlword that moves a drive from s one step toward target, which
 * is OPERATION ENABLED (servo on) or READY TO SWITCH ON (servo off). In
 * FAULT the drive stays unless fault_reset is set: then bit 7 is set (the
 * caller sends it once, after a controlword without it, to make the edge). */
uint16_t cia402_next_controlword(cia402_state s, cia402_state target, int fault_reset);

#ifdef __cplusplus
}
#endif

#endif
