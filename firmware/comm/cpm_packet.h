/*
 * cpm_packet.h - the CPM's network front (thesis 4.2.4, Fig. 4.6): one
 * packet from a host, decoded by the MDL (proto/proto.h; translated by cpm_wire.h), then
 * the same checks as every command (cpm_handle: state, owner,
 * plausibility, hand-over). Pure: no DDS, so tests and the fuzz harness
 * run the real path without a network.
 */
#ifndef MODICAS_CPM_PACKET_H
#define MODICAS_CPM_PACKET_H

#include <stddef.h>
#include <stdint.h>

#include "comm/cpm.h"

#ifdef __cplusplus
extern "C" {
#endif

/* host: the sender's identity (0 is reserved: ERR_BAD_ARGUMENT); seq: the
 * sequence number the acknowledgements will carry; flags: PROTO_FLAG_*
 * (unknown bits: ERR_OUT_OF_RANGE). ERR_NONE if handed to the cycle;
 * otherwise the code, with `fail` filled (CMD-FAIL) and nothing changed.
 * If out is not NULL it receives the decoded command (tests). */
cmd_error cpm_handle_packet(cpm *c, const uint8_t *buf, size_t len, uint32_t host, uint32_t seq,
                            uint8_t flags, ack *fail, command *out);

#ifdef __cplusplus
}
#endif

#endif
