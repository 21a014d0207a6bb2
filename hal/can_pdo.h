/*
 * can_pdo.h - the profile's frames as bytes and back: the drive's RPDO and
 * TPDO, the FT sensor's TPDOs, SYNC, EMCY, NMT and heartbeat, and the wire
 * units (proto/can_profile.h). Pure functions; no state.
 *
 * Byte layouts (little-endian, CANopen order):
 *
 *   drive RPDO1 (0x200+node, 8 bytes; FD group RPDO 0x200: six of these,
 *   joint order, 48 bytes)
 *     0-1 controlword 0x6040   2-5 target velocity 0x60FF [urad/s]
 *     6   PA10 command 0x2000 (bit 0 servo-ON, bit 1 brake release)
 *     7   set point counter 0x2001
 *   drive TPDO1 (0x180+node, 8 bytes)
 *     0-1 statusword 0x6041 (bit 8 brake applied, bits 14-15 SYNC echo)
 *     2-5 position actual 0x6064 [urad]   6-7 velocity actual 0x2002 [mrad/s]
 *   FT TPDO1 (0x180+16, classic, 8 bytes)
 *     0-5 raw Fx Fy Fz (0x2100:1..3, i16)  6 status 0x2101  7 sample 0x2103
 *   FT TPDO2 (0x280+16, classic, 8 bytes)
 *     0-5 raw Tx Ty Tz (0x2100:4..6)        6 switches 0x2102  7 sample 0x2103
 *   FT TPDO1 in CAN FD mode (16 bytes)
 *     0-11 raw 1..6   12 status   13 switches   14 sample   15 0
 *   SYNC (0x080, 1 byte): counter 1..CANP_SYNC_OVERFLOW
 *   EMCY (0x080+node, 8 bytes): 0-1 error code, 2 error register,
 *     3 detail (e.g. missed cycles), 4-7 0
 *   NMT (0x000, 2 bytes): command, node (0 = all)
 *   heartbeat (0x700+node, 1 byte): NMT state
 *
 * Parsers zero their output first, check the exact minimum length and reject
 * the whole frame on any error (-1).
 */
#ifndef MODICAS_CAN_PDO_H
#define MODICAS_CAN_PDO_H

#include <stdint.h>

#include "can_msg.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint16_t controlword;
    int32_t target_velocity;   /* [urad/s] */
    uint8_t pa10;              /* CANP_PA10_* */
    uint8_t counter;
} canp_drive_rx;

typedef struct {
    uint16_t statusword;
    int32_t position;          /* [urad] */
    int16_t velocity;          /* [mrad/s] */
} canp_drive_tx;

typedef struct {
    int16_t raw[6];            /* counts */
    uint8_t status;            /* CANP_FTS_ST_* */
    uint8_t switches;
    uint8_t sample;            /* the SYNC counter the sample answers */
} canp_fts_tx;

#define CANP_DRIVE_PDO_LEN 8
#define CANP_GROUP_RPDO_LEN (8 * 6)
#define CANP_FTS_FD_LEN 16
#define CANP_MAXIS_RPDO_LEN 32

/* The multi-axis device's RPDO (32 bytes): axis k at 5k: controlword (2),
 * target velocity INTEGER24 [urad/s] (3, saturated at +-CANP_I24_MAX);
 * byte 30 command (bit 0 servo-ON: of rx[0]; bit 1+k brake release of axis
 * k), byte 31 set point counter (rx[0]'s). Unpack: rx[k].pa10 and .counter
 * from those two bytes. */
void canp_pack_maxis_rx(const canp_drive_rx rx[6], uint8_t out[32]);
int canp_unpack_maxis_rx(const uint8_t *in, unsigned len, canp_drive_rx rx[6]);

void canp_pack_drive_rx(const canp_drive_rx *rx, uint8_t out[8]);
int canp_unpack_drive_rx(const uint8_t *in, unsigned len, canp_drive_rx *rx);
void canp_pack_drive_tx(const canp_drive_tx *tx, uint8_t out[8]);
int canp_unpack_drive_tx(const uint8_t *in, unsigned len, canp_drive_tx *tx);

/* FT: classic pair (TPDO1: raw 0-2 + status, TPDO2: raw 3-5 + switches) */
void canp_pack_fts_tpdo1(const canp_fts_tx *s, uint8_t out[8]);
void canp_pack_fts_tpdo2(const canp_fts_tx *s, uint8_t out[8]);
/* Merge one classic TPDO into s (which = 1 or 2); the sample byte of both
 * halves must agree for a complete sample (the caller checks). */
int canp_unpack_fts_tpdo1(const uint8_t *in, unsigned len, canp_fts_tx *s);
int canp_unpack_fts_tpdo2(const uint8_t *in, unsigned len, canp_fts_tx *s);
void canp_pack_fts_fd(const canp_fts_tx *s, uint8_t out[16]);
int canp_unpack_fts_fd(const uint8_t *in, unsigned len, canp_fts_tx *s);

/* Whole frames */
void canp_sync_msg(uint8_t counter, int fd, can_msg *m);
void canp_nmt_msg(uint8_t cmd, uint8_t node, can_msg *m);
void canp_heartbeat_msg(uint8_t node, uint8_t state, can_msg *m);
void canp_emcy_msg(uint8_t node, uint16_t code, uint8_t err_reg, uint8_t detail, can_msg *m);
int canp_parse_emcy(const can_msg *m, uint16_t *code, uint8_t *err_reg, uint8_t *detail);

/* The next SYNC counter after c (1..CANP_SYNC_OVERFLOW, then 1 again). */
uint8_t canp_sync_next(uint8_t c);

/* Wire units: round to nearest, saturate at the type's range, NaN -> 0. */
int32_t canp_rad_to_pos(double rad);
double canp_pos_to_rad(int32_t pos);
int32_t canp_rads_to_vel(double rad_s);
double canp_vel_to_rads(int32_t vel);
int16_t canp_rads_to_vel16(double rad_s);
double canp_vel16_to_rads(int16_t v);
/* A raw value in counts (scale = unit per count); sets *sat if it clips. */
int16_t canp_raw_to_counts(double raw, double scale, int *sat);

#ifdef __cplusplus
}
#endif

#endif
