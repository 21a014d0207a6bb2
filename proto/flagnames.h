/*
 * flagnames.h - the text of a set of flags: the names of the bits that are
 * set, joined by '|' ("DRIVE|SAFETY", "bus-off|no-ack"), "none" if none of
 * the named bits is set. The runtime's faults (runtime_fault_string) and
 * the CAN bus events (hal/can_fault.c) are written with it. A leaf of proto/
 * (it includes nothing of firmware/ or hal/): the firmware, the HAL drivers
 * and the hosts may all use it.
 *
 * Pure: no allocation, no global state; safe in the cycle (snprintf only).
 */
#ifndef MODICAS_FLAGNAMES_H
#define MODICAS_FLAGNAMES_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint32_t bit;
    const char *name;
} flag_name;

/* The names of names[0..n-1] whose bit is set in flags, in table order,
 * into buf (len bytes, NUL-terminated if len > 0; len 0: buf untouched).
 * If buf is too short the text is cut off where it ends ("AAA|B") and no
 * name follows; "none", cut to len, if no bit of the table is set or not
 * even the first set name fits whole. Cannot fail: returns buf. */
const char *flag_names_str(uint32_t flags, const flag_name *names, size_t n, char *buf,
                           size_t len);

#ifdef __cplusplus
}
#endif

#endif
