/*
 * od.h - a small CANopen object dictionary for the virtual nodes: typed
 * entries that point at the node's own variables, an expedited SDO server
 * on top of it (hal/can_sdo.h), and PDO packing/unpacking by a mapping list
 * (CiA 301 mapping entries index << 16 | sub << 8 | bits, dummy entries
 * 0x0002..0x0007 included). Pure logic: no sockets, no clock.
 */
#ifndef PA10SIM_OD_H
#define PA10SIM_OD_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { OD_U8 = 1, OD_I8, OD_U16, OD_I16, OD_U32, OD_I32, OD_R32, OD_STR4, OD_I24 } od_type;
/* OD_I24 (INTEGER24): stored in an int32_t, 3 bytes on the wire */

enum od_access {
    OD_R = 1u << 0,
    OD_W = 1u << 1,
    OD_RW = OD_R | OD_W,
    OD_MAP = 1u << 2,           /* may be mapped into a PDO */
    OD_PREOP = 1u << 3          /* writable only in NMT pre-operational */
};

struct od_entry;
/* Called before a write is stored: 0 to accept, or an SDO abort code. */
typedef uint32_t (*od_check_fn)(void *owner, const struct od_entry *e, uint32_t value);

typedef struct od_entry {
    uint16_t index;
    uint8_t sub;
    uint8_t type;               /* od_type */
    uint8_t access;             /* od_access */
    void *ptr;
    int64_t min, max;           /* accepted range of a write (min > max: any) */
    od_check_fn check;
    const char *name;
} od_entry;

#define OD_MAX_ENTRIES 192          /* the multi-axis device has about 180 */

typedef struct {
    od_entry e[OD_MAX_ENTRIES];
    int n;
    void *owner;                /* passed to the check functions */
    const uint8_t *nmt;         /* the node's NMT state (for OD_PREOP) */
} od_table;

void od_init(od_table *t, void *owner, const uint8_t *nmt);
/* Adds an entry; returns it (NULL when the table is full). */
od_entry *od_add(od_table *t, uint16_t index, uint8_t sub, od_type type, uint8_t access,
                 void *ptr, int64_t min, int64_t max, od_check_fn check, const char *name);
/* The entry, or NULL; *index_exists tells "no object" from "no sub-index". */
const od_entry *od_find(const od_table *t, uint16_t index, uint8_t sub, int *index_exists);

unsigned od_type_size(od_type type);
/* The entry's value as the bytes on the wire (zero-extended). */
uint32_t od_get(const od_entry *e);
void od_set(const od_entry *e, uint32_t raw);

/* Serves one SDO request (8 bytes from 0x600+node). Writes the answer and
 * returns 1, or 0 when nothing is to be answered (a client's abort). */
int od_sdo_serve(od_table *t, const uint8_t *req, unsigned len, uint8_t rsp[8]);

/* Checks a mapping: every entry exists (or is a dummy), is mappable, has
 * its full size, is byte-aligned, and all fit max_bytes. 0 or an abort code. */
uint32_t od_check_mapping(const od_table *t, const uint32_t *map, int n, unsigned max_bytes);
/* Bytes of a mapping. */
unsigned od_mapping_bytes(const uint32_t *map, int n);
/* Packs the mapped objects into out; returns the length. */
unsigned od_pack(const od_table *t, const uint32_t *map, int n, uint8_t *out);
/* Unpacks in (len bytes) into the mapped objects; -1 (nothing written) if
 * len is shorter than the mapping. Longer frames are accepted (CiA 301). */
int od_unpack(const od_table *t, const uint32_t *map, int n, const uint8_t *in, unsigned len);

#ifdef __cplusplus
}
#endif

#endif
