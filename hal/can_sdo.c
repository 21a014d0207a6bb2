/*
 * can_sdo.c - expedited SDO codec; see can_sdo.h.
 */
#include "can_sdo.h"

#include <string.h>

#include "can_msg.h"

static void put_mux(uint8_t *out, const can_sdo *s)
{
    can_put_u16(out + 1, s->index);
    out[3] = s->sub;
}

int can_sdo_encode(const can_sdo *s, uint8_t out[8])
{
    memset(out, 0, 8);
    put_mux(out, s);
    switch (s->kind) {
    case CAN_SDO_UPLOAD_REQ:
        out[0] = 0x40;
        return 0;
    case CAN_SDO_DOWNLOAD_REQ:
    case CAN_SDO_UPLOAD_RSP:
        if (s->size < 1 || s->size > 4)
            return -1;
        /* ccs 1 (download) / scs 2 (upload), n = 4 - size, e = 1, s = 1 */
        out[0] = (uint8_t)((s->kind == CAN_SDO_DOWNLOAD_REQ ? 0x20 : 0x40) |
                           ((4 - s->size) << 2) | 0x03);
        can_put_u32(out + 4, s->value);
        /* bytes beyond size are 0 */
        for (int i = 4 + s->size; i < 8; i++)
            out[i] = 0;
        return 0;
    case CAN_SDO_DOWNLOAD_RSP:
        out[0] = 0x60;
        return 0;
    case CAN_SDO_ABORT:
        out[0] = 0x80;
        can_put_u32(out + 4, s->abort_code);
        return 0;
    default:
        return -1;
    }
}

static void get_value(const uint8_t *in, can_sdo *s)
{
    uint8_t b0 = in[0];
    s->size = (b0 & 0x01) ? (uint8_t)(4 - ((b0 >> 2) & 3)) : 0;
    uint32_t v = can_get_u32(in + 4);
    if (s->size > 0 && s->size < 4)
        v &= (1u << (8 * s->size)) - 1u;
    s->value = v;
}

static void get_mux(const uint8_t *in, can_sdo *s)
{
    s->index = can_get_u16(in + 1);
    s->sub = in[3];
}

int can_sdo_decode_request(const uint8_t *in, unsigned len, can_sdo *s)
{
    memset(s, 0, sizeof(*s));
    if (len != 8)
        return -1;
    get_mux(in, s);
    uint8_t ccs = in[0] >> 5;
    switch (ccs) {
    case 1: /* initiate download */
        if (!(in[0] & 0x02)) {
            s->kind = CAN_SDO_UNSUPPORTED;
            return 0;
        }
        s->kind = CAN_SDO_DOWNLOAD_REQ;
        get_value(in, s);
        return 0;
    case 2: /* initiate upload */
        s->kind = CAN_SDO_UPLOAD_REQ;
        return 0;
    case 4:
        s->kind = CAN_SDO_ABORT;
        s->abort_code = can_get_u32(in + 4);
        return 0;
    case 0: /* download segment */
    case 3: /* upload segment */
    case 5: /* block upload */
    case 6: /* block download */
        s->kind = CAN_SDO_UNSUPPORTED;
        return 0;
    default:
        return -1;
    }
}

int can_sdo_decode_response(const uint8_t *in, unsigned len, can_sdo *s)
{
    memset(s, 0, sizeof(*s));
    if (len != 8)
        return -1;
    get_mux(in, s);
    uint8_t scs = in[0] >> 5;
    switch (scs) {
    case 2: /* initiate upload response */
        if (!(in[0] & 0x02)) {
            s->kind = CAN_SDO_UNSUPPORTED;
            return 0;
        }
        s->kind = CAN_SDO_UPLOAD_RSP;
        get_value(in, s);
        return 0;
    case 3:
        s->kind = CAN_SDO_DOWNLOAD_RSP;
        return 0;
    case 4:
        s->kind = CAN_SDO_ABORT;
        s->abort_code = can_get_u32(in + 4);
        return 0;
    case 0:
    case 1:
    case 5:
    case 6:
        s->kind = CAN_SDO_UNSUPPORTED;
        return 0;
    default:
        return -1;
    }
}

const char *can_sdo_abort_text(uint32_t code)
{
    switch (code) {
    case CAN_SDO_ABORT_TIMEOUT: return "SDO protocol timed out";
    case CAN_SDO_ABORT_COMMAND: return "command specifier not valid";
    case CAN_SDO_ABORT_UNSUPPORTED: return "unsupported access to an object";
    case CAN_SDO_ABORT_WRITE_ONLY: return "attempt to read a write only object";
    case CAN_SDO_ABORT_READ_ONLY: return "attempt to write a read only object";
    case CAN_SDO_ABORT_NO_OBJECT: return "object does not exist in the object dictionary";
    case CAN_SDO_ABORT_NOT_MAPPABLE: return "object cannot be mapped to the PDO";
    case CAN_SDO_ABORT_PDO_LENGTH: return "number and length of mapped objects exceed the PDO length";
    case CAN_SDO_ABORT_LENGTH: return "data type does not match, length of service parameter does not match";
    case CAN_SDO_ABORT_NO_SUB: return "sub-index does not exist";
    case CAN_SDO_ABORT_RANGE: return "value range of parameter exceeded";
    case CAN_SDO_ABORT_HIGH: return "value of parameter written too high";
    case CAN_SDO_ABORT_LOW: return "value of parameter written too low";
    case CAN_SDO_ABORT_GENERAL: return "general error";
    case CAN_SDO_ABORT_STATE: return "data cannot be transferred because of the present device state";
    default: return "unknown abort code";
    }
}
