/*
 * drive_node.h - one virtual PA10 joint drive: a CiA 402 servo drive in
 * cyclic synchronous velocity mode with the PA10's semantics (servo-ON and
 * brake release in every set point; 3 SYNCs without a set point stop the
 * joint, apply its brake and latch FAULT with EMCY 0x8250).
 *
 * Per SYNC (bus_sim.c calls these in this order):
 *   drive_node_sync()   the set point received since the last SYNC takes
 *                       effect: watchdog, CiA 402 transition of the
 *                       controlword, the joint command for the plant
 *   (the plant steps by one period)
 *   drive_node_report() position, velocity, statusword (with the brake, the
 *                       limit and the SYNC echo bits) into the TPDO
 *
 * Guarantees: the joint moves only in OPERATION ENABLED with servo-ON set;
 * the brake is released only while the last set point asks for it and the
 * drive is not in FAULT; leaving NMT operational disables the drive.
 * Pure logic: frames in, frames out.
 */
#ifndef PA10SIM_DRIVE_NODE_H
#define PA10SIM_DRIVE_NODE_H

#include <stdint.h>

#include "can_cia402.h"
#include "can_msg.h"
#include "node.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What the drive asks of its joint for the next period. */
typedef struct {
    uint8_t servo;          /* the velocity loop runs */
    uint8_t brake_release;  /* the brake is released */
    double qd;              /* set point [rad/s] (0 unless servo) */
} drive_joint_cmd;

typedef struct {
    node_base base;         /* first: the dictionary's owner is the node */
    int joint;
    cia402_state state;
    /* application objects */
    uint16_t cw, sw, err_code;
    int8_t mode, mode_display;
    int32_t pos, vel, target_vel;
    int16_t vel16;
    uint8_t lim_n;
    int32_t lim[2];
    uint32_t vmax;
    uint32_t supported_modes;
    uint8_t pa10, counter;
    uint8_t wd_cycles;
    /* set point handling */
    uint8_t rx_fresh;       /* a set point arrived since the last SYNC */
    uint8_t have_counter, last_counter;
    uint16_t cw_prev;       /* controlword applied at the previous SYNC */
    uint32_t missed;        /* SYNCs without a set point */
    uint8_t echo;           /* SYNC counter mod 4 for the statusword */
    uint8_t brake_applied, at_limit;
    uint8_t wrong_identity; /* injected: answers 0x1018:2 with the PA10-7's product code */
    uint32_t rx_stale;      /* set points dropped as duplicates/older */
    uint32_t rx_short;      /* RPDOs too short for the mapping */
    uint8_t emcy_axis;      /* EMCY byte 4: 0, or the axis 1..6 in a multi-axis device */
} drive_node;

/* The set point objects of an RPDO (to undo one that is not taken). */
typedef struct {
    uint16_t cw;
    int32_t target_vel;
    uint8_t pa10, counter;
} drive_setpoint;

void drive_node_init(drive_node *d, int joint, int fd_capable);
/* Adds the drive's application objects (CiA 402 and 0x2000..0x2003) to o,
 * at their own indices (axis 0) or at +axis x 0x800 (a multi-axis device's
 * dictionary; drive_node_init adds them to the drive's own). */
void drive_node_add_objects(drive_node *d, od_table *o, int axis);
/* NMT reset node: application and communication back to power-on. */
void drive_node_reset(drive_node *d);

/* An NMT command (already checked to address this node). Writes the
 * boot-up frame to out and returns 1 after a reset, else 0. */
int drive_node_nmt(drive_node *d, uint8_t cmd, can_msg *out);
/* An RPDO (a frame whose COB-ID is this drive's RPDO). Returns 0 if it was
 * taken as the next set point, -1 if dropped (short, stale, not operational). */
int drive_node_rpdo(drive_node *d, const can_msg *m);
/* The parts of drive_node_rpdo, for a device that unpacks one RPDO into
 * several axes: save the set point objects before the unpack, then accept
 * (0: a new set point) or undo (-1: a duplicate or older counter). */
void drive_node_save(const drive_node *d, drive_setpoint *s);
void drive_node_restore(drive_node *d, const drive_setpoint *s);
int drive_node_accept(drive_node *d, const drive_setpoint *prev);
/* SYNC with its counter. Fills the joint command; writes an EMCY to *emcy
 * and returns 1 when the drive raises one (watchdog, fault reset). */
int drive_node_sync(drive_node *d, uint8_t counter, drive_joint_cmd *cmd, can_msg *emcy);
/* After the plant's step: the joint's state and the plant's drive bits
 * (HAL_DRV_BRAKE_ON, HAL_DRV_LIMIT). Returns 1 with the TPDO in *tpdo. */
int drive_node_report(drive_node *d, double q, double qd, uint32_t plant_bits, int fd_frames,
                      can_msg *tpdo);
/* Enters FAULT with an EMCY (injected faults); returns 1 with the EMCY. */
int drive_node_fault(drive_node *d, uint16_t code, uint8_t detail, can_msg *emcy);

#ifdef __cplusplus
}
#endif

#endif
