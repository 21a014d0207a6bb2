/*
 * proto.h - the modicas command protocol's codec (thesis 4.2.1, Fig. 4.3):
 * packets, the Meta Data List (MDL, Fig. 4.2), and the encoders and
 * decoders of both sides. Pure C: no DDS, no allocation, no globals that
 * change. Part of libmodicas_proto (proto/), the protocol's leaf library:
 * it includes only the C library and proto/ itself, and is shared by the
 * firmware (whose CPM translates the wire structs of proto_wire.h to its
 * own types: firmware/comm/cpm_wire.h), the host library (host_tools/lib),
 * the tests and the fuzz harness.
 *
 * The table of every command instance, acknowledgement and telemetry packet
 * is proto/commands.def; docs/protocol.md explains it with examples.
 *
 * Packet (Fig. 4.3), little-endian throughout:
 *
 *     offset 0  u32  data size N (bytes of payload, header excluded)
 *     offset 4  u16  command ID (the MDL entry)
 *     offset 6  N bytes of payload, the entry's type definition in order
 *
 * Type definitions (the MDL's text form, one per entry):
 *
 *     typedef := "" | field ("," field)*
 *     field   := name ":" type [ "[" count "]" | "[<=" max "]" ] [ "@" unit ]
 *     type    := u8 | u16 | u32 | u64 | f64 | str
 *
 * e.g. "q:f64[6]@rad,vmax:f64[6]@rad/s,amax:f64[6]@rad/s2". A fixed array is
 * its elements back to back; "[<=max]" is a u8 count then that many
 * elements; "str[<=max]" is a u8 length then that many bytes (no NUL).
 *
 * Two ways to encode and decode:
 *   - compiled (this build's table, by struct): the target decodes commands
 *     and encodes acknowledgements and telemetry this way;
 *   - by layout (a type definition parsed at run time, by field name): the
 *     host encodes commands and decodes acknowledgements and telemetry by
 *     the MDL it received from the target, so that a difference between the
 *     two builds is an error that names the field, never a silent misread.
 *
 * Every function that can fail returns an error code; a decoder zeroes its
 * output first and rejects the whole packet on any error.
 */
#ifndef MODICAS_PROTO_H
#define MODICAS_PROTO_H

#include <stddef.h>
#include <stdint.h>

#include "proto_wire.h"

#ifdef __cplusplus
extern "C" {
#endif

#define PROTO_VERSION 1
#define PROTO_HEADER_SIZE 6        /* u32 size + u16 id: the 48 bits of Fig. 4.3 */
#define PROTO_PACKET_MAX 2048      /* the DDS sequence bound (proto/modicas_dds.idl) */
#define PROTO_TYPEDEF_MAX 1024     /* longest type definition string */
#define PROTO_NAME_MAX 24
#define PROTO_UNIT_MAX 12
#define PROTO_MAX_FIELDS 32
#define PROTO_MAX_SLOTS 192        /* numbers in one decoded packet */
#define PROTO_STR_MAX 255

/* Command flags (the DDS Command sample's `flags`). */
#define PROTO_FLAG_WAIT 0x01u      /* wait until done: the host wants TSK-DONE */
#define PROTO_FLAGS_KNOWN 0x01u

/* Internal sequence numbers the target assigns to network commands start
 * here; scenario files use 1, 2, ... (docs/protocol.md, "Sequence numbers"). */
#define PROTO_SEQ_NET_BASE 0x80000000u

typedef enum { PC_COMMAND = 0, PC_ACK = 1, PC_TELEMETRY = 2 } proto_class;
typedef enum { PW_U8 = 1, PW_U16, PW_U32, PW_U64, PW_F64, PW_STR } proto_wire;
typedef enum { PS_U8 = 1, PS_U32, PS_U64, PS_F64, PS_ENUM, PS_STR } proto_store;

#define PROTO_FL_KEEP 0x01u        /* F64: all NaN means "keep" */

/* What the compiled table describes: one record holds any packet (the
 * members commands.def names: cmd.*, ack.*, tel.*). */
typedef struct {
    proto_command cmd;
    proto_ack ack;
    proto_telemetry tel;
} proto_record;

typedef struct {
    const char *name;
    uint8_t wire;                  /* proto_wire */
    uint8_t store;                 /* proto_store */
    uint8_t var;                   /* 1: u8 count prefix, count <= n */
    uint8_t flags;                 /* PROTO_FL_* */
    uint16_t n;                    /* count, or the maximum */
    size_t off;                    /* offsetof(proto_record, member) */
    size_t count_off;              /* var: offset of the uint8_t count */
    double lo, hi;                 /* integers: accepted range */
    const char *unit, *doc;
} proto_field;

typedef struct {
    uint16_t id;
    const char *tag;
    uint8_t cls;                   /* proto_class */
    int kind;                      /* proto_cmd_kind / proto_ack_kind / task loop */
    uint16_t instance;             /* commands */
    const char *reply;             /* GET: type definition of the CMD-DONE data */
    const char *doc;
    const proto_field *fields;     /* terminated by name == NULL */
    int nfields;
} proto_entry;

/* ---- the compiled table ----------------------------------------------------- */

int proto_entry_count(void);
const proto_entry *proto_entry_at(int i);
const proto_entry *proto_find_id(uint16_t id);
const proto_entry *proto_find_tag(const char *tag);
/* The instance of a command (kind + instance, PTP by has_profile, INIT by
 * whether any configuration is given). NULL if there is none. */
const proto_entry *proto_entry_of_command(const proto_command *c);
const proto_entry *proto_entry_of_ack(int ack_kind);
/* Bytes of a fixed-size entry's payload (commands); -1 if variable. */
int proto_payload_size(const proto_entry *e);

/* The MDL text of an entry's type definition. 0, or -1 if cap is short. */
int proto_typedef_string(const proto_entry *e, char *buf, size_t cap);

const char *proto_class_name(int cls);
const char *proto_wire_name(int wire);       /* "u8", ..., "str" (proto_wire); "?" */

/* ---- packets ---------------------------------------------------------------- */

/* Reads the 48-bit header. 0, or -1 if len < PROTO_HEADER_SIZE. */
int proto_header(const uint8_t *buf, size_t len, uint32_t *size, uint16_t *id);

/* The target's decoder: a packet from the network into a wire command (kind,
 * instance, arguments; seq, host and wait are the transport's). Checks, in
 * this order, each with its own code (why: for a person):
 *   shorter than the header                        PROTO_ERR_TRUNCATED
 *   longer than PROTO_PACKET_MAX                   PROTO_ERR_OVERSIZED
 *   size field != bytes after the header           PROTO_ERR_SIZE_MISMATCH
 *   ID not in the table / not a command            PROTO_ERR_UNKNOWN_ID
 *   payload shorter / longer than its type         PROTO_ERR_TRUNCATED / _OVERSIZED
 *   a NaN or Inf (outside an all-NaN KEEP field)   PROTO_ERR_NOT_FINITE
 *   an integer outside its range                   PROTO_ERR_OUT_OF_RANGE
 * What an instance implies is filled in: INIT/START keep fields NaN,
 * PTP_QVA has_profile 3, GET/SET var; LIN_RPY keeps its rpy (the CPM turns
 * it into a rotation matrix). Plausibility (limits, workspace, state) is
 * the CPM's. cmd is zeroed first and left zeroed (kind PROTO_CMD_NONE) on
 * error. Returns a proto_error. */
int proto_decode_command(const uint8_t *buf, size_t len, proto_command *cmd, char *why,
                         size_t whylen);

/* Compiled encoders: the target's acks and telemetry, and commands (tests,
 * golden vectors). Return the packet length, or -1 (no entry, cap short,
 * a value that does not fit its wire type). */
int proto_encode_command(const proto_command *c, uint8_t *buf, size_t cap);
int proto_encode_ack(const proto_ack *a, uint8_t *buf, size_t cap);
int proto_encode_telemetry(int loop, const proto_telemetry *s, uint8_t *buf, size_t cap);
/* Compiled decoders of the target's packets (hosts, tests, fuzzing). 0 or -1. */
int proto_decode_ack(const uint8_t *buf, size_t len, proto_ack *a);
int proto_decode_telemetry(const uint8_t *buf, size_t len, int *loop, proto_telemetry *s);

/* Any entry's record <-> packet (golden vectors, docs, tests). decode: the
 * entry is found by the ID; commands get the value checks of
 * proto_decode_command (without its implied fix-ups), the others only
 * the structural ones. */
int proto_encode_record(const proto_entry *e, const proto_record *r, uint8_t *buf, size_t cap);
int proto_decode_record(const uint8_t *buf, size_t len, const proto_entry **e,
                              proto_record *r, char *why, size_t whylen);
/* Deterministic example values for an entry (docs/protocol.md, golden
 * vectors): element j of field k is (k + 1) + (j + 1) / 8 for F64, an
 * in-range integer for the others, "example" for strings, 3 elements of a
 * variable array. */
void proto_example(const proto_entry *e, proto_record *r);

/* ---- layouts: a type definition parsed at run time (the host's side) -------- */

typedef struct {
    char name[PROTO_NAME_MAX];
    char unit[PROTO_UNIT_MAX];
    uint8_t wire;                  /* proto_wire */
    uint8_t var;
    uint16_t n;                    /* count or maximum */
    uint16_t slot;                 /* first index in proto_values.v */
} proto_lfield;

typedef struct {
    int nfields;
    uint16_t nslots;
    int has_str;
    proto_lfield f[PROTO_MAX_FIELDS];
} proto_layout;

/* Decoded numbers are held as doubles: exact for every f64 and for integers
 * up to 2^53 (a u64 tick count above that is rounded). */
typedef struct {
    double v[PROTO_MAX_SLOTS];
    uint16_t count[PROTO_MAX_FIELDS];   /* elements present, per field */
    char str[PROTO_STR_MAX + 1];        /* the (one) string field */
} proto_values;

/* A value given by name (host encoder). */
typedef struct {
    const char *name;
    const double *v;
    int n;
    const char *s;                 /* string fields */
} proto_named;

/* Parses a type definition. 0, or -1 with why. */
int proto_layout_parse(const char *typedef_text, proto_layout *L, char *why, size_t whylen);
/* Index of a field by name, or -1. */
int proto_layout_find(const proto_layout *L, const char *name);

/* Encodes a packet with ID `id` by layout from named values: every field
 * of the layout must be given (with its count), and every given value must
 * be a field of the layout; integers must be integral and fit their wire
 * type. Returns the packet length, or -1 with why naming the field. */
int proto_layout_encode(const proto_layout *L, uint16_t id, const proto_named *vals, int nvals,
                        uint8_t *buf, size_t cap, char *why, size_t whylen);
/* Decodes the payload of a packet by layout (header checked against
 * expect_id unless it is 0). 0, or -1 with why. */
int proto_layout_decode(const proto_layout *L, uint16_t expect_id, const uint8_t *buf,
                        size_t len, proto_values *out, char *why, size_t whylen);
/* Values of a field by name: pointer into out->v and the count; NULL if
 * the layout has no such field. */
const double *proto_values_get(const proto_layout *L, const proto_values *vals,
                               const char *name, int *n);

/* The compiled table's view of a command as named values (host: `modicas
 * run` parses scenario syntax into a proto_command (proto_text.h), then
 * encodes it by the MDL).
 * storage holds the numbers; out gets up to PROTO_MAX_FIELDS entries.
 * Returns the number of values, or -1 if the command has no entry. */
int proto_command_named(const proto_command *c, const proto_entry **entry, proto_named *out,
                        double *storage, int storage_n);

#ifdef __cplusplus
}
#endif

#endif
