/*
 * proto.c - see proto.h. The table is proto/commands.def, expanded twice:
 * once into the field lists, once into the entry table.
 *
 * Nothing here allocates or keeps state; every function is re-entrant.
 * The decoders read only inside [buf, buf + len) and check every length
 * before reading (fuzzed by tests/fuzz/fuzz_proto.c).
 */
#include "proto.h"

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

_Static_assert(sizeof(((proto_ack *)0)->cmd) == sizeof(unsigned), "ENUM fields are stored as unsigned");
_Static_assert(sizeof(((proto_ack *)0)->code) == sizeof(unsigned), "ENUM fields are stored as unsigned");
_Static_assert(sizeof(((proto_ack *)0)->reason) > 95, "ack reason holds the S(reason, 95) field");

/* ---- the table ---------------------------------------------------------------- */

#define FL_0 0u
#define FL_KEEP PROTO_FL_KEEP

#define F(name, wire, store, n, member, lo, hi, flags, unit, doc)                          \
    { #name, PW_##wire, PS_##store, 0, FL_##flags, n, offsetof(proto_record, member), 0,  \
      lo, hi, unit, doc },
#define V(name, wire, store, max, member, count_member, unit, doc)                        \
    { #name, PW_##wire, PS_##store, 1, 0, max, offsetof(proto_record, member),            \
      offsetof(proto_record, count_member), 0, 0, unit, doc },
#define S(name, max, member, doc)                                                         \
    { #name, PW_STR, PS_STR, 1, 0, max, offsetof(proto_record, member), 0, 0, 0, "", doc },

#define PROTO_CMD(id, tag, kind, inst, reply, doc, fields) \
    static const proto_field f_##tag[] = { fields { 0 } };
#define PROTO_ACK(id, tag, kind, doc, fields) static const proto_field f_##tag[] = { fields { 0 } };
#define PROTO_TEL(id, tag, loop, doc, fields) static const proto_field f_##tag[] = { fields { 0 } };
#include "commands.def"
#undef PROTO_CMD
#undef PROTO_ACK
#undef PROTO_TEL

#define NF(tag) ((int)(sizeof f_##tag / sizeof f_##tag[0]) - 1)
#define PROTO_CMD(id, tag, kind, inst, reply, doc, fields) \
    { id, #tag, PC_COMMAND, kind, inst, reply, doc, f_##tag, NF(tag) },
#define PROTO_ACK(id, tag, kind, doc, fields) { id, #tag, PC_ACK, kind, 0, "", doc, f_##tag, NF(tag) },
#define PROTO_TEL(id, tag, loop, doc, fields) \
    { id, #tag, PC_TELEMETRY, loop, 0, "", doc, f_##tag, NF(tag) },
static const proto_entry table[] = {
#include "commands.def"
};
#undef PROTO_CMD
#undef PROTO_ACK
#undef PROTO_TEL
#undef F
#undef V
#undef S

#define NENTRIES ((int)(sizeof table / sizeof table[0]))

int proto_entry_count(void)
{
    return NENTRIES;
}

const proto_entry *proto_entry_at(int i)
{
    return (i >= 0 && i < NENTRIES) ? &table[i] : NULL;
}

const proto_entry *proto_find_id(uint16_t id)
{
    for (int i = 0; i < NENTRIES; i++)
        if (table[i].id == id)
            return &table[i];
    return NULL;
}

const proto_entry *proto_find_tag(const char *tag)
{
    if (!tag)
        return NULL;
    for (int i = 0; i < NENTRIES; i++)
        if (strcmp(table[i].tag, tag) == 0)
            return &table[i];
    return NULL;
}

static const proto_entry *find_cmd(int kind, int inst)
{
    for (int i = 0; i < NENTRIES; i++)
        if (table[i].cls == PC_COMMAND && table[i].kind == kind && table[i].instance == inst)
            return &table[i];
    return NULL;
}

static int any_finite(const double *x, int n)
{
    for (int i = 0; i < n; i++)
        if (isfinite(x[i]))
            return 1;
    return 0;
}

const proto_entry *proto_entry_of_command(const proto_command *c)
{
    if (!c)
        return NULL;
    switch (c->kind) {
    case PROTO_CMD_PTP:
        return find_cmd(PROTO_CMD_PTP, c->u.ptp.has_profile ? 1 : 0);
    case PROTO_CMD_LIN:
        return find_cmd(PROTO_CMD_LIN, c->instance == 1 ? 1 : 0);
    case PROTO_CMD_GET:
        return find_cmd(PROTO_CMD_GET, c->u.get.var);
    case PROTO_CMD_SET:
        return find_cmd(PROTO_CMD_SET, c->u.set.var);
    case PROTO_CMD_INIT: {
        int cfg = c->u.config.loops != 0 || any_finite(c->u.config.tcp, 6) ||
                  isfinite(c->u.config.tool_mass) || any_finite(c->u.config.tool_com, 3);
        return find_cmd(PROTO_CMD_INIT, cfg ? 1 : 0);
    }
    case PROTO_CMD_START:
        return find_cmd(PROTO_CMD_START, c->instance == PROTO_INST_START_CFG ? PROTO_INST_START_CFG : 0);
    default:
        return find_cmd(c->kind, 0);
    }
}

const proto_entry *proto_entry_of_ack(int k)
{
    for (int i = 0; i < NENTRIES; i++)
        if (table[i].cls == PC_ACK && table[i].kind == k)
            return &table[i];
    return NULL;
}

static size_t wire_size(int w)
{
    switch (w) {
    case PW_U8: return 1;
    case PW_U16: return 2;
    case PW_U32: return 4;
    case PW_U64: return 8;
    case PW_F64: return 8;
    default: return 1;
    }
}

static size_t store_size(int s)
{
    switch (s) {
    case PS_U8: return 1;
    case PS_U32: return 4;
    case PS_U64: return 8;
    case PS_F64: return 8;
    case PS_ENUM: return sizeof(unsigned);
    default: return 1;
    }
}

const char *proto_wire_name(int w)
{
    switch (w) {
    case PW_U8: return "u8";
    case PW_U16: return "u16";
    case PW_U32: return "u32";
    case PW_U64: return "u64";
    case PW_F64: return "f64";
    case PW_STR: return "str";
    default: return "?";
    }
}

/* 2^bits: the first value an unsigned wire type cannot hold (exact in a
 * double, unlike 2^64 - 1). */
static double wire_end(int w)
{
    switch (w) {
    case PW_U8: return 256.0;
    case PW_U16: return 65536.0;
    case PW_U32: return 4294967296.0;
    case PW_U64: return 18446744073709551616.0;
    default: return INFINITY;
    }
}

int proto_payload_size(const proto_entry *e)
{
    if (!e)
        return -1;
    size_t n = 0;
    for (int i = 0; i < e->nfields; i++) {
        const proto_field *f = &e->fields[i];
        if (f->var || f->wire == PW_STR)
            return -1;
        n += wire_size(f->wire) * f->n;
    }
    return (int)n;
}

int proto_typedef_string(const proto_entry *e, char *buf, size_t cap)
{
    if (!e || !buf || cap == 0)
        return -1;
    size_t used = 0;
    buf[0] = '\0';
    for (int i = 0; i < e->nfields; i++) {
        const proto_field *f = &e->fields[i];
        char dim[16] = "";
        if (f->var)
            snprintf(dim, sizeof dim, "[<=%u]", (unsigned)f->n);
        else if (f->n != 1)
            snprintf(dim, sizeof dim, "[%u]", (unsigned)f->n);
        int w = snprintf(buf + used, cap - used, "%s%s:%s%s%s%s", i ? "," : "", f->name,
                         proto_wire_name(f->wire), dim, f->unit[0] ? "@" : "", f->unit);
        if (w < 0 || (size_t)w >= cap - used)
            return -1;
        used += (size_t)w;
    }
    return 0;
}

const char *proto_class_name(int cls)
{
    switch (cls) {
    case PC_COMMAND: return "command";
    case PC_ACK: return "ack";
    case PC_TELEMETRY: return "telemetry";
    default: return "?";
    }
}

/* ---- little-endian primitives --------------------------------------------------- */

static void put_le(uint8_t *p, uint64_t v, size_t n)
{
    for (size_t i = 0; i < n; i++)
        p[i] = (uint8_t)(v >> (8 * i));
}

static uint64_t get_le(const uint8_t *p, size_t n)
{
    uint64_t v = 0;
    for (size_t i = 0; i < n; i++)
        v |= (uint64_t)p[i] << (8 * i);
    return v;
}

static uint64_t f64_bits(double d)
{
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    return u;
}

static double bits_f64(uint64_t u)
{
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

int proto_header(const uint8_t *buf, size_t len, uint32_t *size, uint16_t *id)
{
    if (!buf || len < PROTO_HEADER_SIZE)
        return -1;
    if (size)
        *size = (uint32_t)get_le(buf, 4);
    if (id)
        *id = (uint16_t)get_le(buf + 4, 2);
    return 0;
}

static void set_why(char *why, size_t whylen, const char *fmt, ...)
{
    if (!why || whylen == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, whylen, fmt, ap);
    va_end(ap);
}

/* ---- compiled encode / decode of a record ----------------------------------------- */

/* Stored element i of field f as a number (integers exact up to 2^64). */
static void load_elem(const proto_field *f, const unsigned char *base, int i, double *d,
                      uint64_t *u)
{
    const unsigned char *p = base + (size_t)i * store_size(f->store);
    switch (f->store) {
    case PS_U8: *u = *p; *d = (double)*u; break;
    case PS_U32: { uint32_t x; memcpy(&x, p, 4); *u = x; *d = x; break; }
    case PS_U64: { uint64_t x; memcpy(&x, p, 8); *u = x; *d = (double)x; break; }
    case PS_ENUM: { unsigned x; memcpy(&x, p, sizeof x); *u = x; *d = x; break; }
    case PS_F64: default: {
        memcpy(d, p, 8);
        *u = (*d >= 0.0 && *d < 18446744073709551616.0) ? (uint64_t)*d : UINT64_MAX;
        break;
    }
    }
}

static void store_elem(const proto_field *f, unsigned char *base, int i, double d, uint64_t u)
{
    unsigned char *p = base + (size_t)i * store_size(f->store);
    switch (f->store) {
    case PS_U8: *p = (uint8_t)u; break;
    case PS_U32: { uint32_t x = (uint32_t)u; memcpy(p, &x, 4); break; }
    case PS_U64: memcpy(p, &u, 8); break;
    case PS_ENUM: { unsigned x = (unsigned)u; memcpy(p, &x, sizeof x); break; }
    case PS_F64: default: memcpy(p, &d, 8); break;
    }
}

static int rec_encode(const proto_entry *e, const proto_record *r, uint8_t *buf, size_t cap)
{
    if (!e || !buf || cap < PROTO_HEADER_SIZE)
        return -1;
    size_t pos = PROTO_HEADER_SIZE;
    const unsigned char *rb = (const unsigned char *)r;
    for (int k = 0; k < e->nfields; k++) {
        const proto_field *f = &e->fields[k];
        const unsigned char *base = rb + f->off;
        if (f->wire == PW_STR) {
            size_t n = strnlen((const char *)base, f->n);
            if (pos + 1 + n > cap)
                return -1;
            buf[pos++] = (uint8_t)n;
            memcpy(buf + pos, base, n);
            pos += n;
            continue;
        }
        int count = f->n;
        if (f->var) {
            count = rb[f->count_off];
            if (count > f->n || pos + 1 > cap)
                return -1;
            buf[pos++] = (uint8_t)count;
        }
        size_t ws = wire_size(f->wire);
        if (pos + ws * (size_t)count > cap)
            return -1;
        for (int i = 0; i < count; i++) {
            double d;
            uint64_t u;
            load_elem(f, base, i, &d, &u);
            if (f->wire == PW_F64) {
                put_le(buf + pos, f64_bits(d), 8);
            } else {
                if (f->store == PS_F64 && (!(d >= 0.0) || d != floor(d) || d >= wire_end(f->wire)))
                    return -1;
                if (f->wire != PW_U64 && (double)u >= wire_end(f->wire))
                    return -1;
                put_le(buf + pos, u, ws);
            }
            pos += ws;
        }
    }
    if (pos - PROTO_HEADER_SIZE > PROTO_PACKET_MAX - PROTO_HEADER_SIZE)
        return -1;
    put_le(buf, pos - PROTO_HEADER_SIZE, 4);
    put_le(buf + 4, e->id, 2);
    return (int)pos;
}

/* Decodes the payload p[0..n) of entry e into r. checks: command-side value
 * checks (finite, ranges). */
static int rec_decode(const proto_entry *e, const uint8_t *p, size_t n, proto_record *r,
                            int checks, char *why, size_t whylen)
{
    size_t pos = 0;
    unsigned char *rb = (unsigned char *)r;
    for (int k = 0; k < e->nfields; k++) {
        const proto_field *f = &e->fields[k];
        unsigned char *base = rb + f->off;
        if (f->wire == PW_STR) {
            if (pos + 1 > n) {
                set_why(why, whylen, "%s: truncated in field '%s'", e->tag, f->name);
                return PROTO_ERR_TRUNCATED;
            }
            size_t len = p[pos++];
            if (len > f->n) {
                set_why(why, whylen, "%s: string '%s' longer than %u", e->tag, f->name,
                        (unsigned)f->n);
                return PROTO_ERR_OUT_OF_RANGE;
            }
            if (pos + len > n) {
                set_why(why, whylen, "%s: truncated in field '%s'", e->tag, f->name);
                return PROTO_ERR_TRUNCATED;
            }
            memcpy(base, p + pos, len);
            base[len] = '\0';
            pos += len;
            continue;
        }
        int count = f->n;
        if (f->var) {
            if (pos + 1 > n) {
                set_why(why, whylen, "%s: truncated in field '%s'", e->tag, f->name);
                return PROTO_ERR_TRUNCATED;
            }
            count = p[pos++];
            if (count > f->n) {
                set_why(why, whylen, "%s: field '%s' has %d elements, at most %u", e->tag,
                        f->name, count, (unsigned)f->n);
                return PROTO_ERR_OUT_OF_RANGE;
            }
            rb[f->count_off] = (uint8_t)count;
        }
        size_t ws = wire_size(f->wire);
        if (pos + ws * (size_t)count > n) {
            set_why(why, whylen, "%s: truncated in field '%s'", e->tag, f->name);
            return PROTO_ERR_TRUNCATED;
        }
        /* KEEP fields: all NaN is "keep"; otherwise all must be finite. */
        int all_nan = 1;
        if (f->wire == PW_F64)
            for (int i = 0; i < count; i++)
                all_nan &= isnan(bits_f64(get_le(p + pos + 8 * (size_t)i, 8)));
        for (int i = 0; i < count; i++) {
            uint64_t u = get_le(p + pos, ws);
            double d = f->wire == PW_F64 ? bits_f64(u) : (double)u;
            if (checks) {
                if (f->wire == PW_F64 && !isfinite(d) && !((f->flags & PROTO_FL_KEEP) && all_nan)) {
                    set_why(why, whylen, "%s: '%s'[%d] is not finite", e->tag, f->name, i);
                    return PROTO_ERR_NOT_FINITE;
                }
                if (f->wire != PW_F64 && (d < f->lo || d > f->hi)) {
                    set_why(why, whylen, "%s: '%s'[%d] = %.0f outside [%.0f, %.0f]", e->tag,
                            f->name, i, d, f->lo, f->hi);
                    return PROTO_ERR_OUT_OF_RANGE;
                }
            }
            store_elem(f, base, i, d, u);
            pos += ws;
        }
    }
    if (pos != n) {
        set_why(why, whylen, "%s: %zu bytes beyond its type definition", e->tag, n - pos);
        return PROTO_ERR_OVERSIZED;
    }
    return PROTO_ERR_NONE;
}

/* Checks the frame (header, size field, id) and finds the entry. */
static int frame(const uint8_t *buf, size_t len, const proto_entry **e, char *why,
                       size_t whylen)
{
    uint32_t size;
    uint16_t id;
    if (!buf || len < PROTO_HEADER_SIZE) {
        set_why(why, whylen, "packet of %zu bytes is shorter than the %d-byte header", len,
                PROTO_HEADER_SIZE);
        return PROTO_ERR_TRUNCATED;
    }
    if (len > PROTO_PACKET_MAX) {
        set_why(why, whylen, "packet of %zu bytes is longer than the largest (%d)", len,
                PROTO_PACKET_MAX);
        return PROTO_ERR_OVERSIZED;
    }
    proto_header(buf, len, &size, &id);
    if (size != len - PROTO_HEADER_SIZE) {
        set_why(why, whylen, "size field says %u bytes, %zu follow the header", size,
                len - PROTO_HEADER_SIZE);
        return PROTO_ERR_SIZE_MISMATCH;
    }
    *e = proto_find_id(id);
    if (!*e) {
        set_why(why, whylen, "unknown ID 0x%04x", id);
        return PROTO_ERR_UNKNOWN_ID;
    }
    return PROTO_ERR_NONE;
}

static void keep_config(proto_command *c)
{
    for (int i = 0; i < 6; i++)
        c->u.config.tcp[i] = NAN;
    c->u.config.tool_mass = NAN;
    for (int i = 0; i < 3; i++)
        c->u.config.tool_com[i] = NAN;
}

int proto_decode_command(const uint8_t *buf, size_t len, proto_command *cmd, char *why,
                         size_t whylen)
{
    if (!cmd)
        return PROTO_ERR_BAD_ARGUMENT;
    memset(cmd, 0, sizeof(*cmd));
    if (why && whylen)
        why[0] = '\0';
    const proto_entry *e = NULL;
    int rc = frame(buf, len, &e, why, whylen);
    if (rc != PROTO_ERR_NONE)
        return rc;
    if (e->cls != PC_COMMAND) {
        set_why(why, whylen, "ID 0x%04x (%s) is not a command", e->id, e->tag);
        return PROTO_ERR_UNKNOWN_ID;
    }
    size_t n = len - PROTO_HEADER_SIZE;
    int want = proto_payload_size(e);
    if (want < 0 || n < (size_t)want) {
        set_why(why, whylen, "%s: payload of %zu bytes, its type needs %d", e->tag, n, want);
        return PROTO_ERR_TRUNCATED;
    }
    if (n > (size_t)want) {
        set_why(why, whylen, "%s: payload of %zu bytes, its type has %d", e->tag, n, want);
        return PROTO_ERR_OVERSIZED;
    }
    static const proto_record zero;
    proto_record r = zero;
    r.cmd.kind = (uint16_t)e->kind;
    r.cmd.instance = e->instance;
    if (e->kind == PROTO_CMD_INIT || e->kind == PROTO_CMD_START)
        keep_config(&r.cmd);
    rc = rec_decode(e, buf + PROTO_HEADER_SIZE, n, &r, 1, why, whylen);
    if (rc != PROTO_ERR_NONE)
        return rc;
    /* What the type definition implies beyond its fields (the handlers'
     * half of an instance, see commands.def). */
    switch (e->kind) {
    case PROTO_CMD_PTP:
        r.cmd.u.ptp.has_profile = e->instance == 1 ? 3 : 0;
        break;
    case PROTO_CMD_GET:
        r.cmd.u.get.var = (uint8_t)e->instance;
        break;
    case PROTO_CMD_SET:
        r.cmd.u.set.var = (uint8_t)e->instance;
        break;
    default:
        break;
    }
    *cmd = r.cmd;
    return PROTO_ERR_NONE;
}

int proto_encode_record(const proto_entry *e, const proto_record *r, uint8_t *buf, size_t cap)
{
    if (!e || !r)
        return -1;
    return rec_encode(e, r, buf, cap);
}

int proto_decode_record(const uint8_t *buf, size_t len, const proto_entry **e,
                              proto_record *r, char *why, size_t whylen)
{
    static const proto_record zero;
    if (!e || !r)
        return PROTO_ERR_BAD_ARGUMENT;
    *r = zero;
    *e = NULL;
    const proto_entry *x = NULL;
    int rc = frame(buf, len, &x, why, whylen);
    if (rc != PROTO_ERR_NONE)
        return rc;
    rc = rec_decode(x, buf + PROTO_HEADER_SIZE, len - PROTO_HEADER_SIZE, r, x->cls == PC_COMMAND,
                    why, whylen);
    if (rc != PROTO_ERR_NONE) {
        *r = zero;
        return rc;
    }
    *e = x;
    return PROTO_ERR_NONE;
}

void proto_example(const proto_entry *e, proto_record *r)
{
    static const proto_record zero;
    *r = zero;
    if (!e)
        return;
    unsigned char *rb = (unsigned char *)r;
    for (int k = 0; k < e->nfields; k++) {
        const proto_field *f = &e->fields[k];
        unsigned char *base = rb + f->off;
        if (f->wire == PW_STR) {
            snprintf((char *)base, (size_t)f->n + 1, "example");
            continue;
        }
        int count = f->n;
        if (f->var) {
            count = f->n < 3 ? f->n : 3;
            rb[f->count_off] = (uint8_t)count;
        }
        for (int j = 0; j < count; j++) {
            if (f->wire == PW_F64 && f->store == PS_F64) {
                store_elem(f, base, j, (k + 1) + (j + 1) / 8.0, 0);
            } else {
                double lo = f->lo, hi = f->hi;
                if (!(hi > lo)) {
                    lo = 0;
                    hi = 1000;
                }
                double span = hi - lo + 1;
                double v = lo + fmod((double)(k + j + 1), span);
                store_elem(f, base, j, v, (uint64_t)v);
            }
        }
    }
}

/* The record of a command. */
static void command_record(const proto_command *c, proto_record *r)
{
    static const proto_record zero;
    *r = zero;
    r->cmd = *c;
}

int proto_encode_command(const proto_command *c, uint8_t *buf, size_t cap)
{
    const proto_entry *e = proto_entry_of_command(c);
    if (!e)
        return -1;
    proto_record r;
    command_record(c, &r);
    return rec_encode(e, &r, buf, cap);
}

int proto_encode_ack(const proto_ack *a, uint8_t *buf, size_t cap)
{
    if (!a)
        return -1;
    const proto_entry *e = proto_entry_of_ack(a->kind);
    if (!e)
        return -1;
    static const proto_record zero;
    proto_record r = zero;
    r.ack = *a;
    if (r.ack.ndata > PROTO_ACK_MAX_DATA)
        return -1;
    r.ack.reason[sizeof(r.ack.reason) - 1] = '\0';
    return rec_encode(e, &r, buf, cap);
}

int proto_encode_telemetry(int loop, const proto_telemetry *s, uint8_t *buf, size_t cap)
{
    if (!s)
        return -1;
    const proto_entry *e = NULL;
    for (int i = 0; i < NENTRIES; i++)
        if (table[i].cls == PC_TELEMETRY && table[i].kind == loop)
            e = &table[i];
    if (!e)
        return -1;
    static const proto_record zero;
    proto_record r = zero;
    r.tel = *s;
    return rec_encode(e, &r, buf, cap);
}

/* An acknowledgement or telemetry packet (class cls, not a command: no
 * strict checks) into *r, its entry in *e: 0, or -1. */
static int decode_reply(const uint8_t *buf, size_t len, int cls, const proto_entry **e,
                        proto_record *r)
{
    if (frame(buf, len, e, NULL, 0) != PROTO_ERR_NONE || (*e)->cls != cls)
        return -1;
    static const proto_record zero;
    *r = zero;
    if (rec_decode(*e, buf + PROTO_HEADER_SIZE, len - PROTO_HEADER_SIZE, r, 0, NULL, 0) !=
        PROTO_ERR_NONE)
        return -1;
    return 0;
}

int proto_decode_ack(const uint8_t *buf, size_t len, proto_ack *a)
{
    if (!a)
        return -1;
    memset(a, 0, sizeof(*a));
    const proto_entry *e = NULL;
    proto_record r;
    if (decode_reply(buf, len, PC_ACK, &e, &r) != 0)
        return -1;
    r.ack.kind = (uint16_t)e->kind;
    *a = r.ack;
    return 0;
}

int proto_decode_telemetry(const uint8_t *buf, size_t len, int *loop, proto_telemetry *s)
{
    if (!s || !loop)
        return -1;
    memset(s, 0, sizeof(*s));
    const proto_entry *e = NULL;
    proto_record r;
    if (decode_reply(buf, len, PC_TELEMETRY, &e, &r) != 0)
        return -1;
    *loop = e->kind;
    *s = r.tel;
    return 0;
}

int proto_command_named(const proto_command *c, const proto_entry **entry, proto_named *out,
                        double *storage, int storage_n)
{
    const proto_entry *e = proto_entry_of_command(c);
    if (entry)
        *entry = e;
    if (!e || !out || !storage)
        return -1;
    proto_record r;
    command_record(c, &r);
    int used = 0;
    const unsigned char *rb = (const unsigned char *)&r;
    for (int k = 0; k < e->nfields && k < PROTO_MAX_FIELDS; k++) {
        const proto_field *f = &e->fields[k];
        if (f->var || f->wire == PW_STR || used + f->n > storage_n)
            return -1; /* commands have neither */
        for (int i = 0; i < f->n; i++) {
            uint64_t u;
            load_elem(f, rb + f->off, i, &storage[used + i], &u);
        }
        out[k].name = f->name;
        out[k].v = &storage[used];
        out[k].n = f->n;
        out[k].s = NULL;
        used += f->n;
    }
    return e->nfields;
}

/* ---- layouts ----------------------------------------------------------------------- */

static int is_name_char(char ch, int first)
{
    return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || ch == '_' ||
           (!first && ch >= '0' && ch <= '9');
}

int proto_layout_parse(const char *text, proto_layout *L, char *why, size_t whylen)
{
    if (!L || !text) {
        set_why(why, whylen, "no type definition");
        return -1;
    }
    memset(L, 0, sizeof(*L));
    const char *p = text;
    if (*p == '\0')
        return 0;
    for (;;) {
        if (L->nfields >= PROTO_MAX_FIELDS) {
            set_why(why, whylen, "more than %d fields", PROTO_MAX_FIELDS);
            return -1;
        }
        proto_lfield *f = &L->f[L->nfields];
        size_t k = 0;
        while (is_name_char(*p, k == 0)) {
            if (k + 1 >= sizeof f->name) {
                set_why(why, whylen, "field name too long at '%.20s'", p);
                return -1;
            }
            f->name[k++] = *p++;
        }
        if (k == 0 || *p != ':') {
            set_why(why, whylen, "expected NAME:TYPE at '%.20s'", p);
            return -1;
        }
        p++;
        static const struct { const char *s; int w; } types[] = {
            { "u8", PW_U8 }, { "u16", PW_U16 }, { "u32", PW_U32 },
            { "u64", PW_U64 }, { "f64", PW_F64 }, { "str", PW_STR },
        };
        f->wire = 0;
        for (size_t t = 0; t < sizeof types / sizeof types[0]; t++) {
            size_t tl = strlen(types[t].s);
            if (strncmp(p, types[t].s, tl) == 0 && !is_name_char(p[tl], 0)) {
                f->wire = (uint8_t)types[t].w;
                p += tl;
                break;
            }
        }
        if (!f->wire) {
            set_why(why, whylen, "field '%s': unknown type at '%.10s'", f->name, p);
            return -1;
        }
        f->n = 1;
        if (*p == '[') {
            p++;
            if (p[0] == '<' && p[1] == '=') {
                f->var = 1;
                p += 2;
            }
            unsigned long n = 0;
            int digits = 0;
            while (*p >= '0' && *p <= '9' && digits < 4) {
                n = n * 10 + (unsigned long)(*p++ - '0');
                digits++;
            }
            if (!digits || *p != ']' || n == 0 || n > (f->var ? 255u : PROTO_MAX_SLOTS)) {
                set_why(why, whylen, "field '%s': bad count", f->name);
                return -1;
            }
            p++;
            f->n = (uint16_t)n;
        }
        if (f->wire == PW_STR && (!f->var || L->has_str)) {
            set_why(why, whylen, "field '%s': a string is str[<=N], at most one per entry",
                    f->name);
            return -1;
        }
        if (*p == '@') {
            p++;
            size_t u = 0;
            while (*p && *p != ',') {
                if (u + 1 >= sizeof f->unit) {
                    set_why(why, whylen, "field '%s': unit too long", f->name);
                    return -1;
                }
                f->unit[u++] = *p++;
            }
        }
        for (int j = 0; j < L->nfields; j++)
            if (strcmp(L->f[j].name, f->name) == 0) {
                set_why(why, whylen, "field '%s' appears twice", f->name);
                return -1;
            }
        if (f->wire == PW_STR) {
            L->has_str = 1;
        } else {
            if (L->nslots + f->n > PROTO_MAX_SLOTS) {
                set_why(why, whylen, "more than %d numbers", PROTO_MAX_SLOTS);
                return -1;
            }
            f->slot = L->nslots;
            L->nslots = (uint16_t)(L->nslots + f->n);
        }
        L->nfields++;
        if (*p == '\0')
            return 0;
        if (*p != ',') {
            set_why(why, whylen, "expected ',' at '%.20s'", p);
            return -1;
        }
        p++;
    }
}

int proto_layout_find(const proto_layout *L, const char *name)
{
    if (!L || !name)
        return -1;
    for (int i = 0; i < L->nfields; i++)
        if (strcmp(L->f[i].name, name) == 0)
            return i;
    return -1;
}

int proto_layout_encode(const proto_layout *L, uint16_t id, const proto_named *vals, int nvals,
                        uint8_t *buf, size_t cap, char *why, size_t whylen)
{
    if (!L || !buf || cap < PROTO_HEADER_SIZE || (nvals > 0 && !vals)) {
        set_why(why, whylen, "bad arguments");
        return -1;
    }
    for (int j = 0; j < nvals; j++)
        if (!vals[j].name || proto_layout_find(L, vals[j].name) < 0) {
            set_why(why, whylen, "'%s' is not a field of the target's type definition",
                    vals[j].name ? vals[j].name : "(null)");
            return -1;
        }
    size_t pos = PROTO_HEADER_SIZE;
    for (int i = 0; i < L->nfields; i++) {
        const proto_lfield *f = &L->f[i];
        const proto_named *v = NULL;
        for (int j = 0; j < nvals; j++)
            if (strcmp(vals[j].name, f->name) == 0)
                v = &vals[j];
        if (!v) {
            set_why(why, whylen, "the target's field '%s' is not given", f->name);
            return -1;
        }
        if (f->wire == PW_STR) {
            size_t n = v->s ? strlen(v->s) : 0;
            if (n > f->n || pos + 1 + n > cap) {
                set_why(why, whylen, "field '%s': string longer than %u", f->name, (unsigned)f->n);
                return -1;
            }
            buf[pos++] = (uint8_t)n;
            memcpy(buf + pos, v->s, n);
            pos += n;
            continue;
        }
        if (v->n < 0 || (v->n > 0 && !v->v) || (f->var ? v->n > f->n : v->n != f->n)) {
            set_why(why, whylen, "field '%s' takes %s%u values, %d given", f->name,
                    f->var ? "at most " : "", (unsigned)f->n, v->n);
            return -1;
        }
        size_t ws = wire_size(f->wire);
        if (pos + (f->var ? 1 : 0) + ws * (size_t)v->n > cap) {
            set_why(why, whylen, "packet longer than %zu bytes", cap);
            return -1;
        }
        if (f->var)
            buf[pos++] = (uint8_t)v->n;
        for (int k = 0; k < v->n; k++) {
            double d = v->v[k];
            if (f->wire == PW_F64) {
                put_le(buf + pos, f64_bits(d), 8);
            } else {
                if (!(d >= 0.0) || d != floor(d) || d >= wire_end(f->wire)) {
                    set_why(why, whylen, "field '%s': %g is not a %s", f->name, d,
                            proto_wire_name(f->wire));
                    return -1;
                }
                put_le(buf + pos, (uint64_t)d, ws);
            }
            pos += ws;
        }
    }
    if (pos > PROTO_PACKET_MAX) {
        set_why(why, whylen, "packet of %zu bytes is longer than the largest (%d)", pos,
                PROTO_PACKET_MAX);
        return -1;
    }
    put_le(buf, pos - PROTO_HEADER_SIZE, 4);
    put_le(buf + 4, id, 2);
    return (int)pos;
}

int proto_layout_decode(const proto_layout *L, uint16_t expect_id, const uint8_t *buf,
                        size_t len, proto_values *out, char *why, size_t whylen)
{
    if (!L || !out) {
        set_why(why, whylen, "bad arguments");
        return -1;
    }
    memset(out, 0, sizeof(*out));
    uint32_t size;
    uint16_t id;
    if (proto_header(buf, len, &size, &id) != 0) {
        set_why(why, whylen, "shorter than the header");
        return -1;
    }
    if (size != len - PROTO_HEADER_SIZE) {
        set_why(why, whylen, "size field says %u, %zu bytes follow", size, len - PROTO_HEADER_SIZE);
        return -1;
    }
    if (expect_id && id != expect_id) {
        set_why(why, whylen, "ID 0x%04x, expected 0x%04x", id, expect_id);
        return -1;
    }
    size_t pos = PROTO_HEADER_SIZE;
    for (int i = 0; i < L->nfields; i++) {
        const proto_lfield *f = &L->f[i];
        int count = f->n;
        if (f->var || f->wire == PW_STR) {
            if (pos + 1 > len) {
                set_why(why, whylen, "truncated in '%s'", f->name);
                return -1;
            }
            count = buf[pos++];
            if (count > f->n) {
                set_why(why, whylen, "'%s': %d elements, at most %u", f->name, count,
                        (unsigned)f->n);
                return -1;
            }
        }
        if (f->wire == PW_STR) {
            if (pos + (size_t)count > len || count > PROTO_STR_MAX) {
                set_why(why, whylen, "truncated in '%s'", f->name);
                return -1;
            }
            memcpy(out->str, buf + pos, (size_t)count);
            out->str[count] = '\0';
            out->count[i] = (uint16_t)count;
            pos += (size_t)count;
            continue;
        }
        size_t ws = wire_size(f->wire);
        if (pos + ws * (size_t)count > len) {
            set_why(why, whylen, "truncated in '%s'", f->name);
            return -1;
        }
        for (int k = 0; k < count; k++) {
            uint64_t u = get_le(buf + pos, ws);
            out->v[f->slot + k] = f->wire == PW_F64 ? bits_f64(u) : (double)u;
            pos += ws;
        }
        out->count[i] = (uint16_t)count;
    }
    if (pos != len) {
        set_why(why, whylen, "%zu bytes beyond the type definition", len - pos);
        return -1;
    }
    return 0;
}

const double *proto_values_get(const proto_layout *L, const proto_values *vals, const char *name,
                               int *n)
{
    int i = proto_layout_find(L, name);
    if (i < 0 || !vals || L->f[i].wire == PW_STR) {
        if (n)
            *n = 0;
        return NULL;
    }
    if (n)
        *n = vals->count[i];
    return &vals->v[L->f[i].slot];
}
