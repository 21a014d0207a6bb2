/*
 * can_msg.h - one CAN frame as the pure CAN logic sees it (classic or FD),
 * without Linux types, so that the codecs, the CiA 402 state machine and
 * the virtual nodes can be tested on any host. hal/can_io.c converts to and
 * from SocketCAN's struct can_frame / canfd_frame.
 */
#ifndef MODICAS_CAN_MSG_H
#define MODICAS_CAN_MSG_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CAN_MSG_MAX_DATA 64

enum can_msg_flags {
    CAN_MSG_FD = 1u << 0,   /* a CAN FD frame */
    CAN_MSG_BRS = 1u << 1,  /* FD: bit-rate switch in the data phase */
    CAN_MSG_ERR = 1u << 2,  /* a SocketCAN error frame: id = error class, data = details */
    CAN_MSG_RTR = 1u << 3   /* remote frame (not used by the profile) */
};

typedef struct {
    uint32_t id;            /* 11-bit identifier (or the error class) */
    uint8_t len;            /* 0..8 classic, 0..64 FD (a valid FD length) */
    uint8_t flags;          /* can_msg_flags */
    uint8_t data[CAN_MSG_MAX_DATA];
} can_msg;

/* Little-endian field access (CANopen byte order). */
static inline void can_put_u16(uint8_t *p, uint16_t v) { p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); }
static inline void can_put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); p[2] = (uint8_t)(v >> 16); p[3] = (uint8_t)(v >> 24);
}
static inline uint16_t can_get_u16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static inline uint32_t can_get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

/* The smallest valid CAN FD length >= n (0..8, 12, 16, 20, 24, 32, 48, 64); 0 if n > 64. */
uint8_t can_fd_len_round(unsigned n);

#ifdef __cplusplus
}
#endif

#endif
