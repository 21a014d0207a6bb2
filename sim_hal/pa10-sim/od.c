/*
 * od.c - object dictionary, SDO server and PDO mapping of the virtual
 * nodes; see od.h.
 */
#include "od.h"

#include <string.h>

#include "can_msg.h"
#include "can_profile.h"
#include "can_sdo.h"

void od_init(od_table *t, void *owner, const uint8_t *nmt)
{
    memset(t, 0, sizeof(*t));
    t->owner = owner;
    t->nmt = nmt;
}

od_entry *od_add(od_table *t, uint16_t index, uint8_t sub, od_type type, uint8_t access,
                 void *ptr, int64_t min, int64_t max, od_check_fn check, const char *name)
{
    if (t->n >= OD_MAX_ENTRIES)
        return NULL;
    od_entry *e = &t->e[t->n++];
    *e = (od_entry){ index, sub, (uint8_t)type, access, ptr, min, max, check, name };
    return e;
}

const od_entry *od_find(const od_table *t, uint16_t index, uint8_t sub, int *index_exists)
{
    int idx = 0;
    for (int i = 0; i < t->n; i++) {
        if (t->e[i].index != index)
            continue;
        idx = 1;
        if (t->e[i].sub == sub) {
            if (index_exists)
                *index_exists = 1;
            return &t->e[i];
        }
    }
    if (index_exists)
        *index_exists = idx;
    return NULL;
}

unsigned od_type_size(od_type type)
{
    switch (type) {
    case OD_U8:
    case OD_I8: return 1;
    case OD_U16:
    case OD_I16: return 2;
    case OD_I24: return 3;
    default: return 4;
    }
}

uint32_t od_get(const od_entry *e)
{
    switch (e->type) {
    case OD_U8: return *(const uint8_t *)e->ptr;
    case OD_I8: return (uint8_t)*(const int8_t *)e->ptr;
    case OD_U16: return *(const uint16_t *)e->ptr;
    case OD_I16: return (uint16_t)*(const int16_t *)e->ptr;
    case OD_U32: return *(const uint32_t *)e->ptr;
    case OD_I32: return (uint32_t)*(const int32_t *)e->ptr;
    case OD_I24: return (uint32_t)*(const int32_t *)e->ptr & 0xFFFFFFu;
    case OD_R32: {
        uint32_t v;
        memcpy(&v, e->ptr, 4);
        return v;
    }
    case OD_STR4: {
        uint8_t b[4] = { 0 };
        memcpy(b, e->ptr, 4);
        return can_get_u32(b);
    }
    default: return 0;
    }
}

void od_set(const od_entry *e, uint32_t raw)
{
    switch (e->type) {
    case OD_U8: *(uint8_t *)e->ptr = (uint8_t)raw; break;
    case OD_I8: *(int8_t *)e->ptr = (int8_t)(uint8_t)raw; break;
    case OD_U16: *(uint16_t *)e->ptr = (uint16_t)raw; break;
    case OD_I16: *(int16_t *)e->ptr = (int16_t)(uint16_t)raw; break;
    case OD_U32: *(uint32_t *)e->ptr = raw; break;
    case OD_I32: *(int32_t *)e->ptr = (int32_t)raw; break;
    case OD_I24:
        *(int32_t *)e->ptr = (raw & 0x800000u) ? (int32_t)(raw | 0xFF000000u)
                                               : (int32_t)(raw & 0xFFFFFFu);
        break;
    case OD_R32: memcpy(e->ptr, &raw, 4); break;
    case OD_STR4: {
        uint8_t b[4];
        can_put_u32(b, raw);
        memcpy(e->ptr, b, 4);
        break;
    }
    default: break;
    }
}

/* The value as a signed/unsigned number for the range check. */
static int64_t as_number(od_type type, uint32_t raw)
{
    switch (type) {
    case OD_I8: return (int8_t)(uint8_t)raw;
    case OD_I16: return (int16_t)(uint16_t)raw;
    case OD_I32: return (int32_t)raw;
    case OD_I24: return (raw & 0x800000u) ? (int64_t)(int32_t)(raw | 0xFF000000u) : (int64_t)raw;
    default: return (int64_t)raw;
    }
}

static uint32_t write_entry(od_table *t, const od_entry *e, const can_sdo *q)
{
    if (!(e->access & OD_W))
        return CAN_SDO_ABORT_READ_ONLY;
    unsigned size = od_type_size((od_type)e->type);
    if (q->size != 0 && q->size != size && !(e->type == OD_STR4 && q->size <= 4))
        return CAN_SDO_ABORT_LENGTH;
    if ((e->access & OD_PREOP) && t->nmt && *t->nmt != CANP_NMT_PREOPERATIONAL)
        return CAN_SDO_ABORT_STATE;
    uint32_t raw = q->value;
    if (size < 4)
        raw &= (1u << (8 * size)) - 1u;
    if (e->min <= e->max && e->type != OD_R32 && e->type != OD_STR4) {
        int64_t v = as_number((od_type)e->type, raw);
        if (v > e->max)
            return CAN_SDO_ABORT_HIGH;
        if (v < e->min)
            return CAN_SDO_ABORT_LOW;
    }
    if (e->check) {
        uint32_t a = e->check(t->owner, e, raw);
        if (a)
            return a;
    }
    od_set(e, raw);
    return 0;
}

int od_sdo_serve(od_table *t, const uint8_t *req, unsigned len, uint8_t rsp[8])
{
    can_sdo q, r;
    memset(&r, 0, sizeof(r));
    if (can_sdo_decode_request(req, len, &q) != 0) {
        r.kind = CAN_SDO_ABORT;
        r.index = len >= 3 ? can_get_u16(req + 1) : 0;
        r.sub = len >= 4 ? req[3] : 0;
        r.abort_code = CAN_SDO_ABORT_COMMAND;
        can_sdo_encode(&r, rsp);
        return 1;
    }
    r.index = q.index;
    r.sub = q.sub;
    if (q.kind == CAN_SDO_ABORT)
        return 0;
    if (q.kind == CAN_SDO_UNSUPPORTED) {
        r.kind = CAN_SDO_ABORT;
        r.abort_code = CAN_SDO_ABORT_COMMAND;
        can_sdo_encode(&r, rsp);
        return 1;
    }
    int idx_exists = 0;
    const od_entry *e = od_find(t, q.index, q.sub, &idx_exists);
    uint32_t abort = 0;
    if (!e) {
        abort = idx_exists ? CAN_SDO_ABORT_NO_SUB : CAN_SDO_ABORT_NO_OBJECT;
    } else if (q.kind == CAN_SDO_UPLOAD_REQ) {
        if (!(e->access & OD_R)) {
            abort = CAN_SDO_ABORT_WRITE_ONLY;
        } else {
            r.kind = CAN_SDO_UPLOAD_RSP;
            r.size = (uint8_t)od_type_size((od_type)e->type);
            r.value = od_get(e);
        }
    } else {
        abort = write_entry(t, e, &q);
        if (!abort)
            r.kind = CAN_SDO_DOWNLOAD_RSP;
    }
    if (abort) {
        r.kind = CAN_SDO_ABORT;
        r.abort_code = abort;
    }
    can_sdo_encode(&r, rsp);
    return 1;
}

static int is_dummy(uint16_t index)
{
    return index >= 0x0002 && index <= 0x0007;
}

static unsigned dummy_bits(uint16_t index)
{
    static const unsigned bits[] = { 0, 0, 8, 16, 32, 8, 16, 32 };
    return bits[index];
}

unsigned od_mapping_bytes(const uint32_t *map, int n)
{
    unsigned bits = 0;
    for (int i = 0; i < n; i++)
        bits += map[i] & 0xFFu;
    return bits / 8;
}

uint32_t od_check_mapping(const od_table *t, const uint32_t *map, int n, unsigned max_bytes)
{
    unsigned bits = 0;
    for (int i = 0; i < n; i++) {
        uint16_t index = (uint16_t)(map[i] >> 16);
        uint8_t sub = (uint8_t)(map[i] >> 8);
        unsigned len = map[i] & 0xFFu;
        if (len == 0 || len % 8 != 0)
            return CAN_SDO_ABORT_NOT_MAPPABLE;
        if (is_dummy(index)) {
            if (len != dummy_bits(index))
                return CAN_SDO_ABORT_NOT_MAPPABLE;
        } else {
            int ix = 0;
            const od_entry *e = od_find(t, index, sub, &ix);
            if (!e)
                return CAN_SDO_ABORT_NO_OBJECT;
            if (!(e->access & OD_MAP) || len != 8 * od_type_size((od_type)e->type))
                return CAN_SDO_ABORT_NOT_MAPPABLE;
        }
        bits += len;
    }
    if (bits > 8 * max_bytes)
        return CAN_SDO_ABORT_PDO_LENGTH;
    return 0;
}

unsigned od_pack(const od_table *t, const uint32_t *map, int n, uint8_t *out)
{
    unsigned pos = 0;
    for (int i = 0; i < n; i++) {
        uint16_t index = (uint16_t)(map[i] >> 16);
        uint8_t sub = (uint8_t)(map[i] >> 8);
        unsigned bytes = (map[i] & 0xFFu) / 8;
        uint32_t v = 0;
        if (!is_dummy(index)) {
            const od_entry *e = od_find(t, index, sub, NULL);
            if (e)
                v = od_get(e);
        }
        for (unsigned b = 0; b < bytes && pos < CAN_MSG_MAX_DATA; b++)
            out[pos++] = (uint8_t)(v >> (8 * b));
    }
    return pos;
}

int od_unpack(const od_table *t, const uint32_t *map, int n, const uint8_t *in, unsigned len)
{
    if (len < od_mapping_bytes(map, n))
        return -1;
    unsigned pos = 0;
    for (int i = 0; i < n; i++) {
        uint16_t index = (uint16_t)(map[i] >> 16);
        uint8_t sub = (uint8_t)(map[i] >> 8);
        unsigned bytes = (map[i] & 0xFFu) / 8;
        uint32_t v = 0;
        for (unsigned b = 0; b < bytes; b++)
            v |= (uint32_t)in[pos + b] << (8 * b);
        pos += bytes;
        if (is_dummy(index))
            continue;
        const od_entry *e = od_find(t, index, sub, NULL);
        if (e)
            od_set(e, v);
    }
    return 0;
}
