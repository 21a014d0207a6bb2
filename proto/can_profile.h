/*
 * can_profile.h - the CANopen profile of the PA10-6C on CAN: six CiA 402
 * joint drives and one force/torque sensor node (docs/can-profile.md is the
 * prose version of this file, with the bus-load budget; proto/pa10_drive.eds
 * and proto/pa10_fts.eds describe the nodes for standard CANopen tools).
 *
 * Everything here is data shared by the master (hal/pa10_can.c) and the
 * virtual nodes (sim_hal/pa10-sim): node IDs, COB-IDs, object indices, bit
 * assignments, wire units, identities and the default timings. Nothing in
 * this header depends on Linux.
 *
 * Nodes: drives S1, S2, E1, W1, W2, W3 are nodes 1..6 (joint i = node i+1);
 * the FT sensor is node 16.
 *
 * Per control cycle (classic CAN), in bus order:
 *   master -> RPDO1 0x201..0x206 (8 bytes each), then SYNC 0x080 (1 byte)
 *   drives -> TPDO1 0x181..0x186 (8 bytes each), answering that SYNC
 *   FT     -> TPDO1 0x190 and TPDO2 0x290 (8 bytes each), same SYNC
 * CAN FD option: the six RPDOs become one 48-byte group RPDO 0x200 (each
 * drive maps its own 8-byte slot, the rest as dummies), the FT node sends
 * one 16-byte TPDO1, and PDOs and SYNC are FD frames with bit-rate switch.
 *
 * Multi-axis profile (CAN FD only, `--can IFACE,fd,multi_axis`): the six
 * joints are the six axes of one CiA 402 multi-axis device, node 1 (the
 * PA10's servo controller is one unit for all axes). Axis k's objects are
 * the single-axis ones offset by k x 0x800 (CANP_AXIS_OBJ): CiA 402's rule
 * for 0x6000..0x67FF, applied to the manufacturer objects 0x2000..0x2003 too.
 * Per control cycle: RPDO1 0x201 (32 bytes: per axis controlword and target
 * velocity as INTEGER24, then one command byte with servo-ON and the six
 * brake bits and one set point counter), SYNC, TPDO1 0x181 (48 bytes: the six per-axis TPDO
 * payloads), FT TPDO1 0x190 (16 bytes): 4 frames instead of 9 (FD) or 15.
 * EMCY of the device: byte 4 names the axis (1..6; 0: the device).
 *
 * Units on the wire: position [1 urad], target velocity [1 urad/s],
 * velocity actual (16 bit) [1 mrad/s], FT raw [counts] with per-channel
 * scale factors in object 0x2110 (REAL32, N or N m per count).
 */
#ifndef MODICAS_CAN_PROFILE_H
#define MODICAS_CAN_PROFILE_H

#include <stdint.h>

/* ---- nodes ------------------------------------------------------------------- */

#define CANP_NUM_DRIVES 6
#define CANP_NODE_DRIVE(j) ((uint8_t)((j) + 1))      /* joint 0..5 -> node 1..6 */
#define CANP_NODE_FTS 16u
#define CANP_NUM_NODES (CANP_NUM_DRIVES + 1)         /* six drives + the FT sensor */

/* Multi-axis profile: one device for all six joints (axis k = joint k) */
#define CANP_NODE_MAXIS 1u
#define CANP_AXIS_OFFSET 0x800u
#define CANP_AXIS_OBJ(idx, k) ((uint16_t)((idx) + CANP_AXIS_OFFSET * (unsigned)(k)))
#define CANP_OD_AXIS_DEVICE_TYPE 0x67FFu   /* + k x 0x800: device type of axis k (CiA 402) */
#define CANP_EMCY_AXIS_BYTE 4              /* EMCY byte naming the axis (1..6) */
/* its compact RPDO (32 bytes): per axis controlword + 0x2004, then 0x2010, 0x2011 */
#define CANP_OD_TARGET_VELOCITY_24 0x2004u /* + k x 0x800: INTEGER24 view of 0x60FF [urad/s] */
#define CANP_OD_MAXIS_COMMAND 0x2010u      /* u8: bit 0 servo-ON, bit 1+k brake release of axis k */
#define CANP_OD_MAXIS_COUNTER 0x2011u      /* u8: set point counter of the device */
#define CANP_MAXIS_BRAKE(k) (1u << (1 + (k)))
#define CANP_I24_MAX 8388607               /* INTEGER24: +-8.39 rad/s in urad/s */

/* ---- COB-IDs (CiA 301 pre-defined connection set) ------------------------------ */

#define CANP_COB_NMT 0x000u
#define CANP_COB_SYNC 0x080u
#define CANP_COB_EMCY 0x080u        /* + node */
#define CANP_COB_TPDO1 0x180u       /* + node */
#define CANP_COB_RPDO1 0x200u       /* + node */
#define CANP_COB_TPDO2 0x280u       /* + node */
#define CANP_COB_SDO_TX 0x580u      /* + node: server (node) -> client (master) */
#define CANP_COB_SDO_RX 0x600u      /* + node: client -> server */
#define CANP_COB_HEARTBEAT 0x700u   /* + node */
#define CANP_COB_RPDO_GROUP 0x200u  /* CAN FD: one RPDO for all drives (node 0 does not exist) */
#define CANP_COB_PDO_DISABLED 0x80000000u /* bit 31 of a PDO COB-ID: PDO not valid */

/* ---- NMT ------------------------------------------------------------------------ */

enum canp_nmt_cmd {
    CANP_NMT_START = 0x01,
    CANP_NMT_STOP = 0x02,
    CANP_NMT_PREOP = 0x80,
    CANP_NMT_RESET_NODE = 0x81,
    CANP_NMT_RESET_COMM = 0x82
};

/* NMT states as sent in the heartbeat */
enum canp_nmt_state {
    CANP_NMT_BOOTUP = 0x00,
    CANP_NMT_STOPPED = 0x04,
    CANP_NMT_OPERATIONAL = 0x05,
    CANP_NMT_PREOPERATIONAL = 0x7F
};

/* ---- objects ---------------------------------------------------------------------- */

#define CANP_OD_DEVICE_TYPE 0x1000u        /* u32 */
#define CANP_OD_ERROR_REGISTER 0x1001u     /* u8 */
#define CANP_OD_COB_SYNC 0x1005u           /* u32 */
#define CANP_OD_CYCLE_PERIOD 0x1006u       /* u32 [us], 0: unknown */
#define CANP_OD_DEVICE_NAME 0x1008u        /* visible string, 4 chars (expedited) */
#define CANP_OD_HB_CONSUMER 0x1016u        /* not used by the nodes (the drive watchdog is SYNC-based) */
#define CANP_OD_HB_PRODUCER 0x1017u        /* u16 [ms] */
#define CANP_OD_IDENTITY 0x1018u           /* :1 vendor, :2 product, :3 revision, :4 serial (u32) */
#define CANP_OD_SYNC_OVERFLOW 0x1019u      /* u8, writable only while 0x1006 = 0 */
#define CANP_OD_RPDO1_COMM 0x1400u         /* :1 COB-ID u32, :2 transmission type u8 */
#define CANP_OD_RPDO1_MAP 0x1600u          /* :0 count u8, :1.. entries u32 */
#define CANP_OD_TPDO1_COMM 0x1800u
#define CANP_OD_TPDO2_COMM 0x1801u
#define CANP_OD_TPDO1_MAP 0x1A00u
#define CANP_OD_TPDO2_MAP 0x1A01u

/* manufacturer objects of the drive */
#define CANP_OD_PA10_COMMAND 0x2000u       /* u8, RPDO: bit 0 servo-ON, bit 1 brake release */
#define CANP_OD_PA10_COUNTER 0x2001u       /* u8, RPDO: set point counter (+1 every cycle) */
#define CANP_OD_VELOCITY_SHORT 0x2002u     /* i16, TPDO: velocity actual [1 mrad/s] */
#define CANP_OD_WATCHDOG_CYCLES 0x2003u    /* u8, SYNCs without a set point that trip (3) */

/* manufacturer objects of the FT sensor */
#define CANP_OD_FTS_RAW 0x2100u            /* :1..:6 i16 counts (Fx Fy Fz Tx Ty Tz gauges) */
#define CANP_OD_FTS_STATUS 0x2101u         /* u8: bit 0 valid, bit 1 saturated */
#define CANP_OD_FTS_SWITCHES 0x2102u       /* u8: the handle's enabling switches (bits 0, 1) */
#define CANP_OD_FTS_SAMPLE 0x2103u         /* u8: counter of the SYNC the sample answers */
#define CANP_OD_FTS_SCALE 0x2110u          /* :1..:6 REAL32: raw unit (N, N m) per count */

/* CiA 402 objects */
#define CANP_OD_ERROR_CODE 0x603Fu         /* u16, last EMCY code */
#define CANP_OD_CONTROLWORD 0x6040u        /* u16 */
#define CANP_OD_STATUSWORD 0x6041u         /* u16 */
#define CANP_OD_MODES 0x6060u              /* i8 */
#define CANP_OD_MODES_DISPLAY 0x6061u      /* i8 */
#define CANP_OD_POSITION_ACTUAL 0x6064u    /* i32 [urad] */
#define CANP_OD_VELOCITY_ACTUAL 0x606Cu    /* i32 [urad/s] */
#define CANP_OD_SW_POSITION_LIMIT 0x607Du  /* :1 min, :2 max, i32 [urad] */
#define CANP_OD_MAX_PROFILE_VELOCITY 0x607Fu /* u32 [urad/s] */
#define CANP_OD_TARGET_VELOCITY 0x60FFu    /* i32 [urad/s] */
#define CANP_OD_SUPPORTED_MODES 0x6502u    /* u32 */

/* Mode of operation: cyclic synchronous velocity (CiA 402-2). The profile
 * velocity mode (3) would add the drive's own ramp (0x6083/0x6084) to set
 * points that the controller has already limited; csv takes 0x60FF as it is
 * at every SYNC, which is what the PA10's own drive does. */
#define CANP_MODE_CSV 9
#define CANP_SUPPORTED_MODES_CSV (1u << 8)

/* PDO mapping entries: index << 16 | sub << 8 | bits */
#define CANP_MAP(idx, sub, bits) (((uint32_t)(idx) << 16) | ((uint32_t)(sub) << 8) | (uint32_t)(bits))
#define CANP_MAP_DUMMY32 CANP_MAP(0x0007, 0, 32)   /* UNSIGNED32 dummy */

/* ---- identities (the master checks these; see docs/can-profile.md) -------------------- */

/* Not a CiA-assigned vendor ID: a placeholder until a real drive's own
 * identity goes here (0x1018 of that drive). */
#define CANP_VENDOR_ID 0x00FFA10Cu
#define CANP_DRIVE_DEVICE_TYPE 0x00020192u  /* CiA 402 (0x192), servo drive (0x02) */
#define CANP_DRIVE_PRODUCT 0x000A1006u      /* "PA10-6" */
#define CANP_DRIVE_REVISION 0x00010000u     /* major 1, minor 0: the master checks the major */
#define CANP_MAXIS_PRODUCT 0x000A1060u      /* "PA10-6, six-axis servo controller" */
#define CANP_FTS_DEVICE_TYPE 0x00000194u    /* CiA 404 measuring device */
#define CANP_FTS_PRODUCT 0x000F7506u        /* "FT 6-axis" */
#define CANP_FTS_REVISION 0x00010000u
#define CANP_REVISION_MAJOR_MASK 0xFFFF0000u

/* ---- CiA 402 controlword / statusword ----------------------------------------------------- */

#define CANP_CW_SWITCH_ON (1u << 0)
#define CANP_CW_ENABLE_VOLTAGE (1u << 1)
#define CANP_CW_QUICK_STOP (1u << 2)       /* active low */
#define CANP_CW_ENABLE_OPERATION (1u << 3)
#define CANP_CW_FAULT_RESET (1u << 7)      /* rising edge */
#define CANP_CW_HALT (1u << 8)

#define CANP_CW_SHUTDOWN 0x0006u
#define CANP_CW_SWITCH_ON_CMD 0x0007u      /* also "disable operation" */
#define CANP_CW_ENABLE_OP_CMD 0x000Fu
#define CANP_CW_DISABLE_VOLTAGE 0x0000u
#define CANP_CW_QUICK_STOP_CMD 0x0002u

#define CANP_SW_READY_TO_SWITCH_ON (1u << 0)
#define CANP_SW_SWITCHED_ON (1u << 1)
#define CANP_SW_OPERATION_ENABLED (1u << 2)
#define CANP_SW_FAULT (1u << 3)
#define CANP_SW_VOLTAGE_ENABLED (1u << 4)
#define CANP_SW_QUICK_STOP (1u << 5)       /* 1: no quick stop active */
#define CANP_SW_SWITCH_ON_DISABLED (1u << 6)
#define CANP_SW_WARNING (1u << 7)
#define CANP_SW_BRAKE_APPLIED (1u << 8)    /* manufacturer: the joint's brake holds (PA10) */
#define CANP_SW_REMOTE (1u << 9)
#define CANP_SW_TARGET_REACHED (1u << 10)
#define CANP_SW_INTERNAL_LIMIT (1u << 11)  /* at a position limit */
#define CANP_SW_FOLLOWING (1u << 12)       /* csv: the drive follows the set point */
#define CANP_SW_SYNC_ECHO_SHIFT 14         /* manufacturer bits 14-15: SYNC counter mod 4 */
#define CANP_SW_SYNC_ECHO_MASK (3u << 14)

/* PA10 command byte (0x2000), in every RPDO */
#define CANP_PA10_SERVO_ON (1u << 0)
#define CANP_PA10_BRAKE_RELEASE (1u << 1)

/* FT status byte (0x2101) */
#define CANP_FTS_ST_VALID (1u << 0)
#define CANP_FTS_ST_SATURATED (1u << 1)

/* ---- EMCY (CiA 301 / 402 error codes used by the nodes) -------------------------------------- */

#define CANP_EMCY_NONE 0x0000u             /* error reset / no error */
#define CANP_EMCY_OVERCURRENT 0x2310u      /* continuous over-current */
#define CANP_EMCY_VOLTAGE 0x3210u          /* DC link over-voltage */
#define CANP_EMCY_TEMPERATURE 0x4310u      /* drive over-temperature */
#define CANP_EMCY_ENCODER 0x7305u          /* incremental sensor 1 fault */
#define CANP_EMCY_COMM 0x8100u             /* communication, generic */
#define CANP_EMCY_HEARTBEAT 0x8130u        /* life guard / heartbeat error */
#define CANP_EMCY_PDO_LENGTH 0x8210u       /* PDO not processed: length error */
#define CANP_EMCY_RPDO_TIMEOUT 0x8250u     /* the drive watchdog: 3 SYNCs without a set point */
#define CANP_EMCY_FOLLOWING 0x8611u        /* following error */
#define CANP_EMCY_BRAKE 0xFF01u            /* manufacturer: brake fault */

/* error register (0x1001) bits */
#define CANP_ERR_REG_GENERIC (1u << 0)
#define CANP_ERR_REG_CURRENT (1u << 1)
#define CANP_ERR_REG_VOLTAGE (1u << 2)
#define CANP_ERR_REG_TEMPERATURE (1u << 3)
#define CANP_ERR_REG_COMM (1u << 4)
#define CANP_ERR_REG_MANUFACTURER (1u << 7)

/* ---- timings and wire units ------------------------------------------------------------------------ */

#define CANP_HB_PRODUCER_MS 100u           /* every node's heartbeat period */
#define CANP_HB_CONSUMER_MS 250u           /* the master's timeout (2.5 periods) */
#define CANP_SYNC_OVERFLOW 240u            /* SYNC counter 1..240 (a multiple of 4: echo stays continuous) */
#define CANP_WATCHDOG_CYCLES 3u            /* the PA10's 3 missed cycles */
#define CANP_TPDO_MISS_LIMIT 3u            /* master: cycles without a fresh TPDO that are a fault */

#define CANP_POS_UNIT 1e-6                 /* [rad] per count of 0x6064, 0x607D */
#define CANP_VEL_UNIT 1e-6                 /* [rad/s] per count of 0x60FF, 0x606C, 0x607F */
#define CANP_VEL_SHORT_UNIT 1e-3           /* [rad/s] per count of 0x2002 */
#define CANP_FTS_FORCE_SCALE 0.02          /* default 0x2110:1..3 [N per count] */
#define CANP_FTS_TORQUE_SCALE 0.001        /* default 0x2110:4..6 [N m per count] */

/* The drives' own limits (0x607D, 0x607F), from the data sheet: joint ranges
 * and the joint speeds often quoted for the PA10 (57/114/360 deg/s). */
#define CANP_LIMIT_DEG { 177.0, 91.0, 137.0, 255.0, 165.0, 255.0 }
#define CANP_VMAX_DEG_S { 57.0, 57.0, 114.0, 360.0, 360.0, 360.0 }

#endif /* MODICAS_CAN_PROFILE_H */
