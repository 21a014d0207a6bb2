#!/usr/bin/env python3
"""tests/fuzz/can_frames/seeds.py - writes the seed inputs of fuzz_can_frames
into tests/fuzz/can_frames/corpus/ (run from the repository root). The
frames are the profile's own (docs/can-profile.md, proto/*.eds) as the CAN
unit tests use them (tests/unit/test_can_pdo.cpp, test_can_sdo.cpp). The
first byte of each seed selects the decoder (see fuzz_can_frames.c)."""
import os
import struct
import sys

out = sys.argv[1] if len(sys.argv) > 1 else "tests/fuzz/can_frames/corpus"
os.makedirs(out, exist_ok=True)


def put(name, mode, data):
    with open(os.path.join(out, name), "wb") as f:
        f.write(bytes([mode]) + bytes(data))


# 0 drive RPDO: enable operation, -1 rad/s, servo on + brake released, counter 0x42
rpdo = struct.pack("<HiBB", 0x000F, -1000000, 3, 0x42)
put("rpdo_enable", 0, rpdo)
put("rpdo_group_fd", 0, rpdo * 6)
put("rpdo_short", 0, rpdo[:7])
# 1 drive TPDO: operation enabled, brake, echo 2, 1.570796 rad, -0.523 rad/s
put("tpdo_op_enabled", 1, struct.pack("<Hih", 0x0127 | (2 << 14), 1570796, -523))
put("tpdo_fault", 1, struct.pack("<Hih", 0x0108, -2000000, 0))
put("tpdo_switch_on_disabled", 1, struct.pack("<Hih", 0x0140 | (1 << 14), 0, 0))
# 2 FT sensor: classic TPDO1 (raw Fx Fy Fz, status valid, sample 7) and FD frame
put("fts_tpdo1", 2, struct.pack("<hhhBB", 100, -200, 3000, 1, 7))
put("fts_fd", 2, struct.pack("<hhhhhhBBBB", 1, -2, 3, -4, 5, -6, 1, 3, 9, 0))
# 3 SDO: upload request 0x1018:2, responses, abort, segmented
put("sdo_upload_req", 3, [0x40, 0x18, 0x10, 0x02, 0, 0, 0, 0])
put("sdo_upload_rsp4", 3, [0x43, 0x18, 0x10, 0x02, 0x06, 0x10, 0x0A, 0x00])
put("sdo_upload_rsp1", 3, [0x4F, 0x61, 0x60, 0x00, 0x09, 0, 0, 0])
put("sdo_download_req2", 3, [0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0, 0])
put("sdo_download_rsp", 3, [0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0])
put("sdo_abort_range", 3, [0x80, 0x60, 0x60, 0x00, 0x30, 0x00, 0x09, 0x06])
put("sdo_segmented", 3, [0x41, 0x08, 0x10, 0x00, 20, 0, 0, 0])
put("sdo_bad", 3, [0xE0, 0, 0, 0, 0, 0, 0, 0])
# 4 EMCY: flags byte, then the 8 data bytes (watchdog 0x8250, reg 0x11, 3 cycles)
put("emcy_watchdog", 4, [0x00, 0x50, 0x82, 0x11, 3, 0, 0, 0, 0])
put("emcy_overcurrent", 4, [0x00, 0x10, 0x23, 0x03, 0, 0, 0, 0, 0])
put("emcy_reset", 4, [0x00, 0, 0, 0, 0, 0, 0, 0, 0])
# 5 error frames: class (u32), ERR flag, data: bus-off; controller error-passive
put("err_busoff", 5, struct.pack("<IB", 0x40, 1) + bytes(8))
put("err_crtl_passive", 5, struct.pack("<IB", 0x04, 1) + bytes([0, 0x30, 0, 0, 0, 0, 0, 0]))
put("err_restarted", 5, struct.pack("<IB", 0x100, 1) + bytes(8))


# 6 raw socket frames (struct can_frame 16 bytes, struct canfd_frame 72 bytes)
def can_frame(can_id, data):
    return struct.pack("<IBBBB", can_id, len(data), 0, 0, 0) + bytes(data).ljust(8, b"\0")


def canfd_frame(can_id, data, brs=1):
    return struct.pack("<IBBBB", can_id, len(data), brs, 0, 0) + bytes(data).ljust(64, b"\0")


put("raw_tpdo", 6, can_frame(0x183, struct.pack("<Hih", 0x0127, 1570796, -523)))
put("raw_heartbeat", 6, can_frame(0x703, [0x05]))
put("raw_fts_fd", 6, canfd_frame(0x190, struct.pack("<hhhhhhBBBB", 1, -2, 3, -4, 5, -6, 1, 3, 9, 0)))
put("raw_error_busoff", 6, can_frame(0x20000040, bytes(8)))
put("raw_rtr", 6, can_frame(0x40000183, []))
# 7 NMT start all, heartbeat operational, SYNC 7
put("nmt_start", 7, [0x01, 0x00, 0x05])
put("nmt_reset", 7, [0x81, 0x10, 0x7F])


# 8 multi-axis RPDO (32 bytes): enable operation on every axis, set points
# with both signs and the INTEGER24 ends, servo-ON + all brakes, counter 9
def maxis_rpdo(vels, cmd=0x7F, counter=9):
    b = b""
    for v in vels:
        b += struct.pack("<H", 0x000F) + struct.pack("<i", v)[:3]
    return b + bytes([cmd, counter])


put("maxis_rpdo", 8, maxis_rpdo([1000, -1000, 8388607, -8388607, -8388608, 0]))
put("maxis_rpdo_brakes", 8, maxis_rpdo([0] * 6, cmd=0x0A, counter=240))
put("maxis_rpdo_short", 8, maxis_rpdo([0] * 6)[:31])
# 9 multi-axis TPDO (48 bytes): six axis payloads, operation enabled, echo 1
put("maxis_tpdo", 9, b"".join(struct.pack("<Hih", 0x0127 | (1 << 14), 100000 * k, -10 * k) for k in range(6)))
