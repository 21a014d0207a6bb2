#!/usr/bin/env python3
"""gen_maxis_eds.py - writes proto/pa10_maxis.eds, the EDS (CiA 306) of the
multi-axis profile's device (docs/can-profile.md, "The multi-axis profile"),
from proto/pa10_drive.eds: the same communication objects with the device's
identity and its 48-byte PDO mappings, and every application object of the
single-axis drive six times, axis k at index + k x 0x800 (CiA 402), with
axis k's own defaults (0x607D, 0x607F: joint k's data sheet values), plus
0x67FF + k x 0x800, the device type of axis k.

    python3 proto/gen_maxis_eds.py [OUT]     (default proto/pa10_maxis.eds)

tests/unit/test_can_eds.cpp checks the result against pa10-sim's device."""
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
JOINTS = ["S1", "S2", "E1", "W1", "W2", "W3"]
LIMIT_DEG = [177.0, 91.0, 137.0, 255.0, 165.0, 255.0]   # proto/can_profile.h CANP_LIMIT_DEG
VMAX_DEG_S = [57.0, 57.0, 114.0, 360.0, 360.0, 360.0]   # CANP_VMAX_DEG_S
PRODUCT = 0x000A1060                                     # CANP_MAXIS_PRODUCT
SERIAL = 0x00002000                                      # pa10-sim's device (maxis_node.c)


def read(path):
    secs, cur = [], None
    for line in open(path):
        line = line.rstrip("\r\n")
        if line.startswith("["):
            cur = [line[1:line.index("]")], []]
            secs.append(cur)
        elif cur is not None and "=" in line:
            k, v = line.split("=", 1)
            cur[1].append([k, v])
    return secs


def get(secs, name):
    for n, kv in secs:
        if n == name:
            return kv
    raise KeyError(name)


def setv(kv, key, val):
    for p in kv:
        if p[0] == key:
            p[1] = val
            return
    kv.append([key, val])


def rnd(x):  # llround: half away from zero
    return int(math.floor(abs(x) + 0.5)) * (1 if x >= 0 else -1)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "pa10_maxis.eds")
    drive = read(os.path.join(HERE, "pa10_drive.eds"))
    res = []

    def add(name, kv):
        res.append([name, [list(p) for p in kv]])

    fi = [list(p) for p in get(drive, "FileInfo")]
    setv(fi, "FileName", "pa10_maxis.eds")
    setv(fi, "Description", "PA10-6C servo controller: CiA 402 multi-axis device, six axes "
         "(axis k at +k x 0x800), cyclic synchronous velocity mode (docs/can-profile.md)")
    add("FileInfo", fi)
    di = [list(p) for p in get(drive, "DeviceInfo")]
    setv(di, "ProductName", "PA10-6C servo controller (six axes)")
    setv(di, "ProductNumber", "0x%08X" % PRODUCT)
    setv(di, "OrderCode", "PA10-6C servo controller")
    add("DeviceInfo", di)
    add("DummyUsage", get(drive, "DummyUsage"))
    add("Comments", [["Lines", "6"],
                     ["Line1", "PA10-6C servo controller of the modicas project, node 1: one CiA 402 device, axes 1..6 = joints S1 S2 E1 W1 W2 W3."],
                     ["Line2", "Axis k (0..5): CiA 402 objects 0x6000..0x67FF and the manufacturer objects 0x2000..0x2003 at index + k x 0x800; 0x67FF + k x 0x800 its device type."],
                     ["Line3", "CAN FD only: RPDO1 0x201 (32 bytes: per axis controlword and target velocity 24 bit 0x2004, then device command 0x2010 and counter 0x2011), TPDO1 0x181 (48 bytes: per axis statusword, position, velocity 16 bit)."],
                     ["Line4", "Per-axis semantics as pa10_drive.eds (servo-ON and brake release in every set point, 3 SYNCs without one: FAULT, brake, EMCY 0x8250); EMCY byte 4 = the axis 1..6 (0: the device)."],
                     ["Line5", "Defaults of 0x607D and 0x607F are each axis's own joint's data sheet values."],
                     ["Line6", "CAN profile: multi_axis (modicasd [hal] can = IFACE,fd,multi_axis); the per_joint profile's drives are pa10_drive.eds."]])
    add("MandatoryObjects", get(drive, "MandatoryObjects"))
    comm = [v for k, v in get(drive, "OptionalObjects") if k != "SupportedObjects" and int(v, 16) < 0x2000]
    app = [int(v, 16) for k, v in get(drive, "OptionalObjects") if k != "SupportedObjects" and int(v, 16) >= 0x6000]
    manu = [int(v, 16) for k, v in get(drive, "ManufacturerObjects") if k != "SupportedObjects"]
    opt = comm + ["0x%04X" % (i + 0x800 * k) for k in range(6) for i in app + [0x67FF]]
    add("OptionalObjects", [["SupportedObjects", str(len(opt))]] + [[str(i + 1), v] for i, v in enumerate(opt)])
    man = ["0x%04X" % (i + 0x800 * k) for k in range(6) for i in manu + [0x2004]] + ["0x2010", "0x2011"]
    add("ManufacturerObjects", [["SupportedObjects", str(len(man))]] + [[str(i + 1), v] for i, v in enumerate(man)])

    rmap, tmap = [], []
    for k in range(6):
        o = 0x800 * k
        rmap += [(0x6040 + o) << 16 | 16, (0x2004 + o) << 16 | 24]
        tmap += [(0x6041 + o) << 16 | 16, (0x6064 + o) << 16 | 32, (0x2002 + o) << 16 | 16]
    rmap += [0x2010 << 16 | 8, 0x2011 << 16 | 8]
    ncap = 24
    for name, kv in drive:
        if not name[:4].isalnum() or not all(c in "0123456789ABCDEF" for c in name[:4]):
            continue
        idx = int(name[:4], 16)
        if idx >= 0x2000:
            continue
        base = name[:4]
        if base in ("1600", "1A00"):
            continue  # written below, 24 entries
        kv = [list(p) for p in kv]
        if name == "1018sub2":
            setv(kv, "DefaultValue", "0x%08X" % PRODUCT)
        if name == "1018sub4":
            setv(kv, "DefaultValue", "0x%08X" % SERIAL)
        add(name, kv)
    # mapping parameters: insert after their communication parameters, in index order
    for mname, title, entries in (("1600", "RPDO1 mapping parameter", rmap), ("1A00", "TPDO1 mapping parameter", tmap)):
        block = [[mname, [["ParameterName", title], ["ObjectType", "0x9"], ["SubNumber", str(ncap + 1)]]],
                 [mname + "sub0", [["ParameterName", "Number of mapped objects"], ["ObjectType", "0x7"],
                                   ["DataType", "0x0005"], ["AccessType", "rw"], ["DefaultValue", str(len(entries))],
                                   ["LowLimit", "0"], ["HighLimit", str(ncap)], ["PDOMapping", "0"]]]]
        for i in range(ncap):
            v = entries[i] if i < len(entries) else 0
            block.append(["%ssub%X" % (mname, i + 1),
                          [["ParameterName", "Mapped object %d" % (i + 1)], ["ObjectType", "0x7"],
                           ["DataType", "0x0007"], ["AccessType", "rw"], ["DefaultValue", "0x%08X" % v],
                           ["PDOMapping", "0"]]])
        pos = next((i for i, (n, _) in enumerate(res) if len(n) >= 4 and
                    all(c in "0123456789ABCDEF" for c in n[:4]) and int(n[:4], 16) > int(mname, 16)),
                   len(res))
        res[pos:pos] = block
    for k in range(6):
        o = 0x800 * k
        lim = rnd(LIMIT_DEG[k] * math.pi / 180.0 * 1e6)
        vmax = rnd(VMAX_DEG_S[k] * math.pi / 180.0 * 1e6)
        for name, kv in drive:
            if not all(c in "0123456789ABCDEF" for c in name[:4]) or len(name) < 4:
                continue
            idx = int(name[:4], 16)
            if idx < 0x2000:
                continue
            kv = [list(p) for p in kv]
            for p in kv:
                if p[0] == "ParameterName":
                    p[1] = "Axis %d (%s): %s" % (k + 1, JOINTS[k], p[1])
            if name == "607Dsub1":
                setv(kv, "DefaultValue", str(-lim))
            if name == "607Dsub2":
                setv(kv, "DefaultValue", str(lim))
            if name == "607F":
                setv(kv, "DefaultValue", str(vmax))
            add("%04X%s" % (idx + o, name[4:]), kv)
        add("%04X" % (0x2004 + o), [["ParameterName", "Axis %d (%s): target velocity 24 bit [urad/s] (INTEGER24 view of 0x%04X)" % (k + 1, JOINTS[k], 0x60FF + o)],
                                    ["ObjectType", "0x7"], ["DataType", "0x0010"], ["AccessType", "rww"],
                                    ["DefaultValue", "0"], ["PDOMapping", "1"]])
        add("%04X" % (0x67FF + o), [["ParameterName", "Axis %d (%s): device type (CiA 402 servo drive)" % (k + 1, JOINTS[k])],
                                    ["ObjectType", "0x7"], ["DataType", "0x0007"], ["AccessType", "ro"],
                                    ["DefaultValue", "0x00020192"], ["PDOMapping", "0"]])
    add("2010", [["ParameterName", "Device command (bit 0 servo-ON, bit 1+k brake release of axis k)"],
                 ["ObjectType", "0x7"], ["DataType", "0x0005"], ["AccessType", "rww"],
                 ["DefaultValue", "0"], ["PDOMapping", "1"]])
    add("2011", [["ParameterName", "Device set point counter"], ["ObjectType", "0x7"],
                 ["DataType", "0x0005"], ["AccessType", "rww"], ["DefaultValue", "0"], ["PDOMapping", "1"]])
    with open(out, "w") as f:
        for i, (name, kv) in enumerate(res):
            if i:
                f.write("\n")
            f.write("[%s]\n" % name)
            for k, v in kv:
                f.write("%s=%s\n" % (k, v))


if __name__ == "__main__":
    main()
