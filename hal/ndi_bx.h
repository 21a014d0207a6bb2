/*
 * ndi_bx.h - the byte level of the NDI Combined API subset modicas speaks
 * (docs/ndi.md is the contract): the CRC16, ASCII commands and replies, and
 * the binary BX reply. Pure functions: no I/O, no allocation, no state; the
 * `ndi` HAL instance (hal/ndi.c), ndi-sim (sim_hal/ndi-sim/) and the tests
 * share them.
 *
 * CRC16: CRC-16/ARC, polynomial x^16 + x^15 + x^2 + 1 (0x8005, processed
 * reflected, i.e. 0xA001 shifted right), initial value 0, no final XOR; the
 * check value of the ASCII string "123456789" is 0xBB3D.
 *
 * ASCII framing: a command is `NAME:ARGS` + 4 upper-case hex digits (the CRC
 * of everything before them, colon included) + CR; `NAME ARGS` + CR (a space:
 * no CRC) is also accepted by ndi_cmd_parse. A reply is PAYLOAD + 4 hex
 * digits (the CRC of PAYLOAD) + CR; an error reply's payload is `ERRORxx`
 * (xx: two hex digits, the code).
 *
 * BX reply (reply option 0x0001 only; little-endian):
 *   0  u16 0xA5C4 (bytes C4 A5)        start sequence
 *   2  u16 L                           length of the body (bytes 6 .. 6+L-1)
 *   4  u16 CRC16 of bytes 0..3         header CRC
 *   6  u8  n                           number of handles
 *      per handle: u8 handle, u8 status (0x01 valid, 0x02 missing,
 *      0x04 disabled); valid: f32 q0 qx qy qz, f32 tx ty tz [mm],
 *      f32 rms [mm]; valid or missing: u32 port status, u32 frame number;
 *      disabled: nothing more
 *      u16 system status
 *   6+L u16 CRC16 of the body (bytes 6 .. 6+L-1)
 */
#ifndef MODICAS_NDI_BX_H
#define MODICAS_NDI_BX_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define NDI_BX_MAGIC 0xA5C4u
#define NDI_BX_HEADER 6             /* start sequence, length, header CRC */
#define NDI_BX_MAX_HANDLES 16       /* more in one reply: NDI_E_MALFORMED */
#define NDI_BX_MAX_BYTES (NDI_BX_HEADER + 1 + NDI_BX_MAX_HANDLES * 42 + 2 + 2)
#define NDI_LINE_MAX 1024           /* longest ASCII command or reply line */

/* BX handle status */
#define NDI_HANDLE_VALID 0x01u
#define NDI_HANDLE_MISSING 0x02u
#define NDI_HANDLE_DISABLED 0x04u

/* port status bits (u32 of a BX handle) */
#define NDI_PORT_OCCUPIED (1u << 0)
#define NDI_PORT_INITIALIZED (1u << 4)
#define NDI_PORT_ENABLED (1u << 5)
#define NDI_PORT_OUT_OF_VOLUME (1u << 6)
#define NDI_PORT_PARTIAL (1u << 7)

/* system status bits (u16 after the handles) */
#define NDI_SYS_COMM_SYNC_ERROR (1u << 0)
#define NDI_SYS_CRC_ERROR (1u << 2)
#define NDI_SYS_HARDWARE_FAILURE (1u << 4)

/* ERROR reply codes used by ndi-sim and named by ndi_error_text */
#define NDI_ERR_INVALID_COMMAND 0x01
#define NDI_ERR_TOO_LONG 0x02
#define NDI_ERR_BAD_CRC 0x04
#define NDI_ERR_PARAMS 0x07
#define NDI_ERR_BAD_HANDLE 0x08
#define NDI_ERR_BAD_MODE 0x0C
#define NDI_ERR_NO_TOOL 0x0D
#define NDI_ERR_NOT_INITIALIZED 0x0E
#define NDI_ERR_NOT_ENABLED 0x0F
#define NDI_ERR_SYSTEM_NOT_INIT 0x10
#define NDI_ERR_START_TRACKING 0x12
#define NDI_ERR_OUT_OF_RANGE 0x23
#define NDI_ERR_NO_HANDLES 0x2D
#define NDI_ERR_TOOL_FILE 0x40

/* Return values */
enum ndi_status {
    NDI_OK = 0,
    NDI_E_SHORT = -1,       /* not enough bytes yet (stream: read more) */
    NDI_E_MAGIC = -2,       /* no 0xA5C4 start sequence */
    NDI_E_HDR_CRC = -3,     /* header CRC mismatch */
    NDI_E_BODY_CRC = -4,    /* body CRC mismatch */
    NDI_E_MALFORMED = -5,   /* lengths, handle status or count do not add up */
    NDI_E_SPACE = -6        /* output buffer too small */
};

typedef struct {
    uint8_t handle;
    uint8_t status;             /* NDI_HANDLE_* */
    float q[4];                 /* q0 qx qy qz (valid only) */
    float t[3];                 /* [mm] (valid only) */
    float rms;                  /* [mm] (valid only) */
    uint32_t port_status;       /* NDI_PORT_* (valid or missing) */
    uint32_t frame_number;      /* (valid or missing) */
} ndi_bx_handle;

typedef struct {
    uint8_t n;
    ndi_bx_handle h[NDI_BX_MAX_HANDLES];
    uint16_t system_status;
} ndi_bx_reply;

/* CRC-16/ARC of n bytes, continuing from crc (start with 0). */
uint16_t ndi_crc16(uint16_t crc, const void *data, size_t n);

/* Stream framing: given the first n bytes of a BX reply, *total is the size
 * of the whole reply (header, body, body CRC). NDI_OK, NDI_E_SHORT (n < 6),
 * NDI_E_MAGIC, NDI_E_HDR_CRC, NDI_E_MALFORMED (body longer than any reply
 * of NDI_BX_MAX_HANDLES handles). */
int ndi_bx_size(const uint8_t *buf, size_t n, size_t *total);
/* Parses one complete BX reply of exactly n bytes into *r. NDI_OK, or an
 * error (then *r is unspecified and the frame must be dropped). */
int ndi_bx_parse(const uint8_t *buf, size_t n, ndi_bx_reply *r);
/* Encodes *r as a BX reply; *len the bytes written. NDI_OK, NDI_E_SPACE,
 * NDI_E_MALFORMED (bad status or count). */
int ndi_bx_encode(const ndi_bx_reply *r, uint8_t *out, size_t cap, size_t *len);

/* Formats the command `name:args` with its CRC and CR (args may be NULL or
 * "": `name:`). Returns the length (without NUL), or 0 if it does not fit. */
size_t ndi_cmd_format(char *out, size_t cap, const char *name, const char *args);
/* Splits one received command line (without its CR, NUL-terminated,
 * modified in place) into *name and *args (args "" when none). A colon form
 * has its CRC checked and stripped. 0, or an NDI_ERR_* code to reply with
 * (NDI_ERR_BAD_CRC, NDI_ERR_INVALID_COMMAND for an empty/garbled line). */
int ndi_cmd_parse(char *line, char **name, char **args);
/* Formats a reply: payload, its CRC, CR. Returns the length, or 0. */
size_t ndi_reply_format(char *out, size_t cap, const char *payload);
/* Checks one received reply line of n bytes (without its CR): the last four
 * characters are the hex CRC of the rest. NDI_OK with *payload_len, or
 * NDI_E_BODY_CRC (mismatch), NDI_E_MALFORMED (shorter than 4, not hex). */
int ndi_reply_check(const char *line, size_t n, size_t *payload_len);
/* The code of an ERRORxx payload (1..255), 0 when the payload is no error
 * reply, -1 when it starts with ERROR but has no two hex digits. */
int ndi_reply_error(const char *payload, size_t n);
/* The meaning of an error code (the codes of the API guide), never NULL. */
const char *ndi_error_text(int code);
/* Text of an ndi_status. */
const char *ndi_strstatus(int status);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_NDI_BX_H */
