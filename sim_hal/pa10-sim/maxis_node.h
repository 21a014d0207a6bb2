/*
 * maxis_node.h - the multi-axis profile's device: the PA10's servo
 * controller as one CiA 402 multi-axis device (node 1) with six axes, each
 * a drive_node (drive_node.h) whose application objects live in the
 * device's dictionary at +axis x 0x800 (proto/can_profile.h,
 * CANP_AXIS_OBJ). docs/can-profile.md, "The multi-axis profile".
 *
 * The device has one NMT state, one heartbeat, one SDO server, one RPDO
 * (default 0x201, 32 bytes: the six axes' controlword and target velocity
 * as INTEGER24 (0x2004 + k x 0x800, a view of 0x60FF), then the device's
 * command byte 0x2010 (servo-ON, the six brake bits) and set point counter
 * 0x2011, which it hands to every axis as its 0x2000 / 0x2001) and one TPDO (default 0x181: the six
 * axes' statusword, position and 16-bit velocity, 48 bytes). Each axis keeps
 * its own CiA 402 machine, watchdog, brake and SYNC echo; its EMCY comes
 * from node 1 with the axis (1..6) in byte 4.
 *
 * Per SYNC (bus_sim.c): drive_node_sync() of every axis, the plant's step,
 * drive_node_report() of every axis that is not silent (a silent axis keeps
 * its last values and SYNC echo: the master sees it stale), then
 * maxis_node_tpdo(). Pure logic: frames in, frames out.
 */
#ifndef PA10SIM_MAXIS_NODE_H
#define PA10SIM_MAXIS_NODE_H

#include <stdint.h>

#include "can_msg.h"
#include "drive_node.h"
#include "node.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MAXIS_AXES 6

typedef struct {
    node_base base;             /* first: the dictionary's owner is the device */
    drive_node *axis[MAXIS_AXES];
    uint32_t axis_type[MAXIS_AXES];   /* 0x67FF + k x 0x800 */
    uint8_t wrong_identity;
    uint8_t command, counter;   /* 0x2010, 0x2011 of the last RPDO */
} maxis_node;

/* Sets the device up over six drive_nodes (already drive_node_init'ed):
 * their objects go into the device's dictionary, their EMCYs name the axis. */
void maxis_node_init(maxis_node *m, drive_node *axes[MAXIS_AXES]);
/* NMT reset node: the device and every axis back to power-on. */
void maxis_node_reset(maxis_node *m);
/* An NMT command for this node: every axis follows the device's state.
 * Writes the boot-up frame and returns 1 after a reset, else 0. */
int maxis_node_nmt(maxis_node *m, uint8_t cmd, can_msg *out);
/* The device's RPDO. drop: bit k set = axis k loses this set point (an
 * injected fault). Returns the number of axes that took a new set point,
 * -1 if the frame was not taken at all (short, not operational). */
int maxis_node_rpdo(maxis_node *m, const can_msg *f, unsigned drop);
/* The device's TPDO if due at this SYNC; 1 if built. */
int maxis_node_tpdo(maxis_node *m, int fd_frames, can_msg *out);

#ifdef __cplusplus
}
#endif

#endif
