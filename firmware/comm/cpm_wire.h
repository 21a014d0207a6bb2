/*
 * cpm_wire.h - the CPM's translation between the protocol's wire structs
 * (proto/proto_wire.h, libmodicas_proto) and the firmware's own types
 * (core/command.h, vf/vf_spec.h, core/telemetry.h), and the firmware's
 * codec on its own types (the wire codec, proto/proto.h, plus this
 * translation).
 *
 * Contract:
 *   - The wire structs are the host ABI; the firmware's types may change
 *     with any refactor. Only this module knows both. Every enum the two
 *     share is checked at compile time against proto/names.def and
 *     proto_wire.h (cpm_wire.c), the names by a unit test (CpmWire.*).
 *   - cpm_from_wire: a decoded wire command into a firmware command. What
 *     the wire carries in another form is converted here: LIN_RPY's
 *     roll-pitch-yaw into the rotation matrix (kin_rpy_to_rot).
 *   - cpm_to_wire: the reverse (tests, golden vectors, the soak's host):
 *     LIN's roll-pitch-yaw instance gets the angles of its matrix
 *     (kin_rot_to_rpy), so it crosses the wire to rounding.
 *   - cpm_ack_to_wire / cpm_tel_to_wire: the target's acknowledgements
 *     and telemetry; _from_wire: the reverse (tests).
 *   - No allocation, no blocking: callable from the real-time cycle.
 */
#ifndef MODICAS_CPM_WIRE_H
#define MODICAS_CPM_WIRE_H

#include <stddef.h>
#include <stdint.h>

#include "core/command.h"
#include "core/telemetry.h"
#include "proto.h"

#ifdef __cplusplus
extern "C" {
#endif

void cpm_from_wire(const proto_command *w, command *c);
void cpm_to_wire(const command *c, proto_command *w);
void cpm_fixture_from_wire(const proto_fixture *w, vf_spec *s);
void cpm_fixture_to_wire(const vf_spec *s, proto_fixture *w);
void cpm_ack_to_wire(const ack *a, proto_ack *w);
void cpm_ack_from_wire(const proto_ack *w, ack *a);
void cpm_tel_to_wire(const telemetry_sample *s, proto_telemetry *w);
void cpm_tel_from_wire(const proto_telemetry *w, telemetry_sample *s);

/* The codec on firmware types: proto_* with the translation. Return values
 * as proto.h's functions of the same name. */
cmd_error cpm_decode_command(const uint8_t *buf, size_t len, command *cmd, char *why,
                             size_t whylen);
int cpm_encode_command(const command *c, uint8_t *buf, size_t cap);
int cpm_encode_ack(const ack *a, uint8_t *buf, size_t cap);
int cpm_encode_telemetry(int loop, const telemetry_sample *s, uint8_t *buf, size_t cap);
int cpm_decode_ack(const uint8_t *buf, size_t len, ack *a);
int cpm_decode_telemetry(const uint8_t *buf, size_t len, int *loop, telemetry_sample *s);
/* The entry of a firmware command (proto_entry_of_command of its wire form). */
const proto_entry *cpm_entry_of_command(const command *c);

#ifdef __cplusplus
}
#endif

#endif
