/*
 * cpm_packet.c - see cpm_packet.h.
 */
#include "comm/cpm_packet.h"

#include <stdio.h>
#include <string.h>

#include "comm/cpm_wire.h"
#include "core/runtime.h"

static cmd_error refuse(cpm *c, cmd_kind kind, uint32_t host, uint32_t seq, cmd_error code,
                        const char *why, ack *fail)
{
    memset(fail, 0, sizeof(*fail));
    fail->kind = ACK_CMD_FAIL;
    fail->cmd = kind;
    fail->seq = seq;
    fail->host = host;
    fail->code = code;
    size_t n = strnlen(why, sizeof(fail->reason) - 1); /* a long reason is cut */
    memcpy(fail->reason, why, n);
    fail->reason[n] = '\0';
    if (c->snap) {
        runtime_snapshot s;
        snapshot_lock_read(c->snap, &s);
        fail->tick = s.tick;
    }
    c->refused++;
    return code;
}

cmd_error cpm_handle_packet(cpm *c, const uint8_t *buf, size_t len, uint32_t host, uint32_t seq,
                            uint8_t flags, ack *fail, command *out)
{
    command cmd;
    char why[160];
    /* For the refusal: which command it was meant to be, if the ID says. */
    cmd_kind kind = CMD_NONE;
    uint16_t id;
    if (proto_header(buf, len, NULL, &id) == 0) {
        const proto_entry *e = proto_find_id(id);
        if (e && e->cls == PC_COMMAND)
            kind = (cmd_kind)e->kind;
    }
    if (out)
        memset(out, 0, sizeof(*out));
    if (host == 0)
        return refuse(c, kind, host, seq, ERR_BAD_ARGUMENT, "host id 0 is reserved", fail);
    if (flags & ~PROTO_FLAGS_KNOWN) {
        snprintf(why, sizeof(why), "unknown flag bits 0x%02x", flags & ~PROTO_FLAGS_KNOWN);
        return refuse(c, kind, host, seq, ERR_OUT_OF_RANGE, why, fail);
    }
    cmd_error rc = cpm_decode_command(buf, len, &cmd, why, sizeof(why));
    if (rc != ERR_NONE)
        return refuse(c, kind, host, seq, rc, why, fail);
    cmd.seq = seq;
    cmd.host = host;
    cmd.wait = (flags & PROTO_FLAG_WAIT) ? 1 : 0;
    if (out)
        *out = cmd;
    return cpm_handle(c, &cmd, fail);
}
