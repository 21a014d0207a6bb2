/*
 * can_sdo.h - the expedited SDO protocol of CiA 301 (transfers of up to 4
 * bytes, which is every object of the profile), both directions, as a pure
 * codec: request/response <-> the 8 data bytes of the frame.
 *
 *   client -> server (COB 0x600 + node)        server -> client (0x580 + node)
 *   upload request     0x40 idx sub 0 0 0 0    upload response  0x43/47/4B/4F idx sub data
 *   download request   0x23/27/2B/2F idx sub data  download response 0x60 idx sub 0..
 *   abort              0x80 idx sub code       abort            0x80 idx sub code
 *
 * (0x43: 4 bytes, 0x47: 3, 0x4B: 2, 0x4F: 1; likewise 0x23..0x2F.)
 * A segmented transfer (0x41 without the e bit, or 0x21) decodes as
 * CAN_SDO_UNSUPPORTED; the profile never needs one.
 */
#ifndef MODICAS_CAN_SDO_H
#define MODICAS_CAN_SDO_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    CAN_SDO_INVALID = 0,
    CAN_SDO_UPLOAD_REQ,       /* read request */
    CAN_SDO_DOWNLOAD_REQ,     /* expedited write */
    CAN_SDO_UPLOAD_RSP,       /* expedited read answer */
    CAN_SDO_DOWNLOAD_RSP,     /* write confirmed */
    CAN_SDO_ABORT,
    CAN_SDO_UNSUPPORTED       /* segmented/block transfer */
} can_sdo_kind;

typedef struct {
    can_sdo_kind kind;
    uint16_t index;
    uint8_t sub;
    uint8_t size;             /* 1..4 data bytes; 0: size not indicated */
    uint32_t value;           /* data, little-endian, zero-extended */
    uint32_t abort_code;
} can_sdo;

/* Common abort codes */
#define CAN_SDO_ABORT_TIMEOUT 0x05040000u
#define CAN_SDO_ABORT_COMMAND 0x05040001u        /* command specifier not valid */
#define CAN_SDO_ABORT_UNSUPPORTED 0x06010000u    /* unsupported access to an object */
#define CAN_SDO_ABORT_WRITE_ONLY 0x06010001u
#define CAN_SDO_ABORT_READ_ONLY 0x06010002u
#define CAN_SDO_ABORT_NO_OBJECT 0x06020000u
#define CAN_SDO_ABORT_NOT_MAPPABLE 0x06040041u
#define CAN_SDO_ABORT_PDO_LENGTH 0x06040042u
#define CAN_SDO_ABORT_LENGTH 0x06070010u         /* data type length does not match */
#define CAN_SDO_ABORT_NO_SUB 0x06090011u
#define CAN_SDO_ABORT_RANGE 0x06090030u          /* value range exceeded */
#define CAN_SDO_ABORT_HIGH 0x06090031u
#define CAN_SDO_ABORT_LOW 0x06090032u
#define CAN_SDO_ABORT_GENERAL 0x08000000u
#define CAN_SDO_ABORT_STATE 0x08000022u          /* not in the present device state */

/* Writes the 8 data bytes of s (any kind but INVALID/UNSUPPORTED).
 * Returns 0, or -1 for a kind or size that cannot be encoded. */
int can_sdo_encode(const can_sdo *s, uint8_t out[8]);

/* Decodes a client -> server frame (requests, abort). 0 or -1 (len != 8,
 * unknown command specifier: kind INVALID). */
int can_sdo_decode_request(const uint8_t *in, unsigned len, can_sdo *s);
/* Decodes a server -> client frame (responses, abort). 0 or -1. */
int can_sdo_decode_response(const uint8_t *in, unsigned len, can_sdo *s);

/* Text of an abort code ("value range of parameter exceeded"). */
const char *can_sdo_abort_text(uint32_t code);

#ifdef __cplusplus
}
#endif

#endif
