#!/usr/bin/env python3
"""tests/fuzz/can_maxis/seeds.py - writes the seed inputs of fuzz_can_maxis
(pa10-sim's multi-axis device, tests/fuzz/fuzz_can_maxis.c) into
tests/fuzz/can_maxis/corpus/ (run from the repository root). The frames are
the multi-axis profile's (docs/can-profile.md, proto/pa10_maxis.eds): the
master's start-up SDOs, its 32-byte RPDO 0x201, SYNC; the record format is
the harness's."""
import os
import struct
import sys

out = sys.argv[1] if len(sys.argv) > 1 else "tests/fuzz/can_maxis/corpus"
os.makedirs(out, exist_ok=True)

# object list indices of the harness (objs[])
O_TYPE, O_SW, O_CW, O_POS, O_TV24, O_TV, O_MODE = 0, 1, 2, 3, 4, 5, 6
O_CMD, O_CNT, O_1000, O_1018 = 8, 9, 10, 11


def frame(cob, data, fd=True):
    return bytes([32 if fd else 0, cob & 0xFF, cob >> 8, len(data)]) + bytes(data)


def sdo(axis, obj, sub=0, download=False, value=0):
    return bytes([1, axis, obj, sub, 1 if download else 0]) + struct.pack("<I", value & 0xFFFFFFFF)


def sync(c):
    return bytes([2, c])


def wait(ms):
    return bytes([3, ms])


def rpdo(cws, vels, cmd, counter):
    b = b""
    for cw, v in zip(cws, vels):
        b += struct.pack("<H", cw) + struct.pack("<i", v)[:3]
    return frame(0x201, b + bytes([cmd, counter]))


def put(name, first, body):
    with open(os.path.join(out, name), "wb") as f:
        f.write(bytes([first]) + body)


# start-up as the master does it: the axes' device types, the identity, NMT start
put("startup_sdo", 0, b"".join(sdo(k, O_TYPE) for k in range(8)) + sdo(0, O_1018, 2) + sdo(0, O_1000))
# operational: enable every axis, set points with signs, SYNCs
enable = [0x06, 0x07, 0x0F]
body = b""
for c, cw in enumerate(enable, start=1):
    body += rpdo([cw] * 6, [0] * 6, 0x7F, c) + sync(c)
body += rpdo([0x0F] * 6, [1000, -1000, 8388607, -8388607, 0, 123456], 0x7F, 4) + sync(4)
body += b"".join(sdo(k, O_SW) for k in range(6)) + sdo(6, O_SW)
put("enable_move", 1, body)
# a repeated counter: not a new set point for any axis
put("rpdo_repeat", 1, rpdo([0x0F] * 6, [5] * 6, 0x01, 9) + rpdo([0x0F] * 6, [7] * 6, 0x01, 9) + sync(1))
# a short RPDO (31 bytes: FD length 32 not reached) and a classic one
put("rpdo_short", 1, frame(0x201, bytes(24)) + frame(0x201, bytes(8), fd=False) + sync(1))
# downloads to axis objects, the device command, then heartbeats
put("sdo_download", 0, sdo(2, O_TV24, 0, True, -5000) + sdo(5, O_MODE, 0, True, 9) + sdo(0, O_CMD, 0, True, 0x7F)
    + sdo(3, O_CW, 0, True, 0x80) + wait(200) + wait(200))
# NMT stop: no SDO answers, then preop again
put("nmt_stop", 1, frame(0x000, [0x02, 0x01], fd=False) + sdo(1, O_SW) + frame(0x000, [0x80, 0x00], fd=False) + sdo(1, O_SW))
