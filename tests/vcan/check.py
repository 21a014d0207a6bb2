#!/usr/bin/env python3
"""check.py - the verdict on one vcan test run: reads what modicasd and
pa10-sim left in a run directory (telemetry CSV, acknowledgement log,
stderr of both, a candump -L capture, modicasd's exit code) and checks the
expectations given on the command line. Prints one line per check; exit
status 0 if all hold, 1 otherwise.

  check.py DIR [--exit N] [--no-fault] [--fault NAMES --inject-t T --within S]
           [--reaction brakes|ramp] [--reset-fails-at T] [--reset-ok-at T]
           [--final-q DEG,..x6 --tol DEG] [--log REGEX]... [--cycles]
           [--after-exit] [--sync-period S] [--missing-tpdo NODE:N]
           [--fd] [--multi-axis] [--tpdo-node-gap NODE]
           [--link-stats] [--lossless] [--off-within N] [--brakes-within N]
           [--resets KIND,KIND...]

Times are executive time [s] (tick x period). Fault NAMES as in
firmware/core/runtime.h (DRIVE, DRIVE_WATCHDOG, HAL_READ, HAL_WRITE, FTS,
FATAL, ...), joined with '|'.
"""
import argparse
import csv
import math
import os
import re
import sys

FAULT_BITS = {
    "DRIVE": 1 << 0, "DRIVE_WATCHDOG": 1 << 1, "HAL_READ": 1 << 2, "HAL_WRITE": 1 << 3,
    "SAFETY": 1 << 4, "FTS": 1 << 5, "NAV": 1 << 6, "OVERRUN": 1 << 7, "HOST_LOST": 1 << 8,
    "TASK": 1 << 9, "FATAL": 1 << 31,
}
SYS_WAIT, SYS_RUNNING, SYS_EXIT = 2, 3, 4
HAL_DRV_BRAKE_ON = 1 << 1

failures = []


def ok(cond, what):
    print(("  ok    " if cond else "  FAIL  ") + what)
    if not cond:
        failures.append(what)
    return cond


def read_tel(path):
    rows = []
    if not os.path.exists(path):
        return rows
    with open(path) as f:
        for r in csv.DictReader(f):
            rows.append({
                "tick": int(r["tick"]), "t": float(r["time_s"]), "state": int(r["state"]),
                "brakes": int(r["brakes_released"]), "servo": int(r["servo_on"]),
                "faults": int(r["faults"], 16), "drive_bits": int(r["drive_bits"], 16),
                "q": [float(r["q%d_rad" % i]) for i in range(1, 7)],
                "qdcmd": [float(r["qdcmd%d_rad_s" % i]) for i in range(1, 7)],
                "tcp": [float(r["tcp_%s_m" % c]) for c in "xyz"],
            })
    return rows


def read_acks(path):
    acks = []
    if not os.path.exists(path):
        return acks
    pat = re.compile(r't=([\d.]+) seq=(\d+) (\S+) (\S+)(?: code=(\S+))?')
    with open(path) as f:
        for line in f:
            m = pat.match(line)
            if m:
                acks.append({"t": float(m.group(1)), "seq": int(m.group(2)), "kind": m.group(3),
                             "cmd": m.group(4), "code": m.group(5) or "", "line": line.strip()})
    return acks


def read_candump(path):
    """[(t, id, len, is_fd, data_hex, is_err)]"""
    frames = []
    if not os.path.exists(path):
        return frames
    pat = re.compile(r'\((\d+\.\d+)\)\s+(\S+)\s+([0-9A-Fa-f]+)#(#?)([0-9A-Fa-fR]*)')
    with open(path) as f:
        for line in f:
            m = pat.match(line.strip())
            if not m:
                continue
            t = float(m.group(1))
            cid = int(m.group(3), 16)
            fd = m.group(4) == "#"
            data = m.group(5)
            if fd:
                data = data[1:]  # the flags nibble
            err = len(m.group(3)) == 8 and (cid & 0x20000000) != 0
            frames.append((t, cid & 0x1FFFFFFF if err else cid, len(data) // 2, fd, data, err))
    return frames


def main(argv=None):
    global failures
    failures = []
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--exit", type=int)
    ap.add_argument("--host-exit", type=int, help="exit code of the DDS host tool (modicas run)")
    ap.add_argument("--no-fault", action="store_true")
    ap.add_argument("--fault")
    ap.add_argument("--inject-t", type=float)
    ap.add_argument("--within", type=float)
    ap.add_argument("--reaction", choices=["brakes", "ramp"])
    ap.add_argument("--reset-fails-at", type=float, action="append", default=[])
    ap.add_argument("--reset-ok-at", type=float, action="append", default=[])
    ap.add_argument("--final-q")
    ap.add_argument("--tol", type=float, default=0.05)
    ap.add_argument("--final-tcp")
    ap.add_argument("--tol-mm", type=float, default=0.5)
    ap.add_argument("--fatal-within", type=float)
    ap.add_argument("--log", action="append", default=[])
    ap.add_argument("--sim-log", action="append", default=[])
    ap.add_argument("--cycles", action="store_true", help="one SYNC, one RPDO and one TPDO per drive per cycle")
    ap.add_argument("--after-exit", action="store_true", help="only heartbeats after the master's last frame")
    ap.add_argument("--sync-period", type=float)
    ap.add_argument("--missing-tpdo", action="append", default=[], help="NODE:N TPDOs of NODE missing")
    ap.add_argument("--fd", action="store_true", help="PDOs are CAN FD frames (group RPDO)")
    ap.add_argument("--multi-axis", action="store_true",
                    help="the multi-axis profile: per cycle one 32-byte RPDO 0x201 and one 48-byte TPDO 0x181")
    ap.add_argument("--period", type=float, default=0.004)
    # the cases through the SJA1000 driver (tests/vcan/kvaser.sh)
    ap.add_argument("--link-stats", action="store_true",
                    help="can0/can1 up, error-active, error counters 0, no bus error or overrun")
    ap.add_argument("--lossless", action="store_true",
                    help="no frame dropped; each controller received every frame the other sent")
    ap.add_argument("--off-within", type=int,
                    help="first fault at most N cycles after the last SYNC sent before "
                         "the master's controller went off the bus (off_t, candump.log)")
    ap.add_argument("--brakes-within", type=int,
                    help="brakes applied at most N cycles after the first fault, until a RESET is accepted")
    ap.add_argument("--resets", help="the kinds of the RESET acknowledgements in order (CMD-FAIL,CMD-FAIL)")
    a = ap.parse_args(argv)

    d = a.dir
    tel = read_tel(os.path.join(d, "tel.csv"))
    acks = read_acks(os.path.join(d, "acks.log"))
    err = open(os.path.join(d, "modicasd.err")).read() if os.path.exists(os.path.join(d, "modicasd.err")) else ""
    simlog = open(os.path.join(d, "sim.log")).read() if os.path.exists(os.path.join(d, "sim.log")) else ""
    rc = int(open(os.path.join(d, "rc")).read().strip()) if os.path.exists(os.path.join(d, "rc")) else None
    frames = read_candump(os.path.join(d, "candump.log"))

    if a.host_exit is not None:
        p = os.path.join(d, "host_rc")
        hrc = int(open(p).read().strip()) if os.path.exists(p) else None
        ok(hrc == a.host_exit, "modicas (DDS host) exit code %s (expected %d)" % (hrc, a.host_exit))
    if a.exit is not None:
        ok(rc == a.exit, "modicasd exit code %s (expected %d)" % (rc, a.exit))
    if a.no_fault:
        worst = max((r["faults"] for r in tel), default=0)
        ok(len(tel) > 0 and worst == 0, "no fault in %d telemetry rows (max faults 0x%x)" % (len(tel), worst))
    for pat in a.log:
        ok(re.search(pat, err) is not None, "modicasd/pa10_can said /%s/" % pat)
    for pat in a.sim_log:
        ok(re.search(pat, simlog) is not None, "pa10-sim said /%s/" % pat)

    if a.fault:
        want = 0
        for n in a.fault.split("|"):
            want |= FAULT_BITS[n]
        first = next((r for r in tel if r["faults"] & want), None)
        if ok(first is not None, "fault %s raised" % a.fault) and a.inject_t is not None:
            lat = first["t"] - a.inject_t
            ok(-1e-9 <= lat <= a.within + 1e-9,
               "fault %s detected %.3f s after the injection at %.3f s (limit %.3f s)"
               % (a.fault, lat, a.inject_t, a.within))
            i = tel.index(first)
            if a.reaction == "brakes":
                r = tel[i]
                ok(r["brakes"] == 0 and r["state"] != SYS_RUNNING,
                   "reaction: brakes applied and RUNNING left in the detection cycle (state %d, brakes 0x%02x)"
                   % (r["state"], r["brakes"]))
                nxt = tel[i + 1] if i + 1 < len(tel) else r
                ok(nxt["servo"] == 0, "servos off the cycle after")
            elif a.reaction == "ramp":
                before = tel[i - 1] if i > 0 else tel[i]
                speed0 = max(abs(x) for x in before["qdcmd"])
                j = i
                while j < len(tel) and tel[j]["state"] == SYS_RUNNING:
                    j += 1
                ramp = tel[i:j]
                ok(speed0 > 1e-3, "moving when the fault came (|qd_cmd| %.3f rad/s)" % speed0)
                ok(len(ramp) >= 3, "reaction: ramp in RUNNING for %d cycles before the brakes" % len(ramp))
                if ramp:
                    speeds = [max(abs(x) for x in r["qdcmd"]) for r in ramp]
                    ok(all(speeds[k + 1] <= speeds[k] + 1e-9 for k in range(len(speeds) - 1)),
                       "set points decrease monotonically during the ramp")
                    ok(speeds[-1] < 0.2 * max(speed0, 1e-9) + 1e-3, "ramp ends near standstill (%.4f rad/s)" % speeds[-1])
                    ok(all(r["brakes"] == 0x3f for r in ramp), "brakes stay released during the ramp")
                if j < len(tel):
                    ok(tel[j]["brakes"] == 0, "brakes applied when the ramp ends")

    for t in a.reset_fails_at:
        hit = [x for x in acks if x["cmd"] == "RESET" and abs(x["t"] - t) < 0.02 and x["kind"] == "CMD-FAIL"]
        ok(bool(hit), "RESET at %.3f s refused" % t)
    for t in a.reset_ok_at:
        hit = [x for x in acks if x["cmd"] == "RESET" and abs(x["t"] - t) < 0.02 and x["kind"] == "CMD-DONE"]
        ok(bool(hit), "RESET at %.3f s accepted" % t)

    if a.final_q:
        want = [float(x) for x in a.final_q.split(",")]
        if ok(len(tel) > 0, "telemetry present"):
            got = [math.degrees(x) for x in tel[-1]["q"]]
            dev = max(abs(g - w) for g, w in zip(got, want))
            ok(dev <= a.tol, "final joints within %.3f deg of the target (largest deviation %.4f deg)" % (a.tol, dev))

    if a.final_tcp:
        want = [float(x) for x in a.final_tcp.split(",")]
        if ok(len(tel) > 0, "telemetry present"):
            got = [1000.0 * x for x in tel[-1]["tcp"]]
            dev = max(abs(g - w) for g, w in zip(got, want))
            ok(dev <= a.tol_mm, "final TCP within %.2f mm of the target (deviation %.3f mm)" % (a.tol_mm, dev))

    if a.fatal_within is not None and a.inject_t is not None:
        first = next((r for r in tel if r["faults"] & FAULT_BITS["FATAL"]), None)
        if ok(first is not None, "fault FATAL raised"):
            lat = first["t"] - a.inject_t
            ok(lat <= a.fatal_within + 1e-9, "FATAL %.3f s after the injection (limit %.3f s)" % (lat, a.fatal_within))
            ok(tel[-1]["state"] == SYS_EXIT, "the run ended in EXIT")

    if a.cycles or a.after_exit or a.sync_period or a.missing_tpdo or a.fd or a.multi_axis:
        check_bus(a, frames, tel)
    if a.link_stats or a.lossless:
        check_links(a, d)
    if a.off_within is not None or a.brakes_within is not None or a.resets:
        check_off(a, d, tel, acks)

    print("%s: %s" % (os.path.basename(d.rstrip("/")), "PASS" if not failures else "FAIL (%d)" % len(failures)))
    return 0 if not failures else 1


def check_bus(a, frames, tel):
    data = [f for f in frames if not f[5]]
    syncs = [i for i, f in enumerate(data) if f[1] == 0x080]
    if not ok(len(syncs) >= 3, "candump: %d SYNC frames" % len(syncs)):
        return
    cycles = len(tel)
    if cycles:
        # the runtime's cycles plus the one in hal_close
        # the start-up SYNC, one per cycle, then the servo-off write(s) of
        # EXIT and hal_close's own
        ok(cycles + 2 <= len(syncs) <= cycles + 4,
           "one SYNC per control cycle (%d SYNCs: start-up, %d cycles, the close)" % (len(syncs), cycles))
        ctr = [int(data[i][4][:2], 16) for i in syncs]
        n = min(len(ctr), cycles + 1)
        ok(all(ctr[k + 1] == (ctr[k] % 240) + 1 for k in range(n - 1)),
           "SYNC counters of the cycles consecutive 1..240, none lost")
        # the last ones may come from another thread (--clock realtime: the
        # main thread closes) and a capture on another CPU may list them in
        # another order; none may be missing
        tail = sorted(ctr[n:])
        want = sorted(((ctr[n - 1] + i) % 240) + 1 for i in range(len(ctr) - n)) if n else []
        ok(tail == want, "SYNC counters of the close complete (%s)" % tail)
    missing = {}
    for spec in a.missing_tpdo:
        n, c = spec.split(":")
        missing[int(n)] = int(c)
    if a.cycles:
        bad_rpdo = bad_tpdo = 0
        tpdo_count = {n: 0 for n in range(1, 7)}
        # between SYNC k and SYNC k+1: the drives' answers to SYNC k and the
        # set points for cycle k+1 (sent just before SYNC k+1)
        # the cycles' SYNCs only: the ones of EXIT and the close follow each
        # other without a read in between
        last_k = min(len(syncs) - 1, cycles if cycles else len(syncs) - 1)
        for k in range(last_k):
            seg = data[syncs[k] + 1:syncs[k + 1]]
            if a.multi_axis:
                # one device: its RPDO and TPDO, nothing to or from nodes 2..6
                r = sum(1 for f in seg if f[1] == 0x201 and f[2] == 32 and f[3])
                t = sum(1 for f in seg if f[1] == 0x181 and f[2] == 48 and f[3])
                tpdo_count[1] += t
                others = sum(1 for f in seg if f[1] in (0x200,) or 0x202 <= f[1] <= 0x206
                             or 0x182 <= f[1] <= 0x186)
                bad_rpdo += r != 1 or others != 0
                bad_tpdo += t != 1 and 1 not in missing
                continue
            for n in range(1, 7):
                if a.fd:
                    r = sum(1 for f in seg if f[1] == 0x200 and f[2] == 48 and f[3])
                else:
                    r = sum(1 for f in seg if f[1] == 0x200 + n and f[2] == 8)
                t = sum(1 for f in seg if f[1] == 0x180 + n)
                tpdo_count[n] += t
                if r != 1:
                    bad_rpdo += 1
                if t != 1 and n not in missing:
                    bad_tpdo += 1
        unit = "the device" if a.multi_axis else "drive"
        ok(bad_rpdo == 0, "exactly one RPDO per %s per cycle (%d exceptions)" % (unit, bad_rpdo))
        ok(bad_tpdo == 0, "exactly one TPDO per %s per cycle (%d exceptions)" % (unit, bad_tpdo))
        for n, c in missing.items():
            lost = last_k - tpdo_count[n]
            ok(lost == c, "node %d: %d TPDOs missing (expected %d)" % (n, lost, c))
        ft = sum(1 for f in data[syncs[0]:syncs[last_k]] if f[1] in (0x190, 0x290))
        want_ft = (1 if a.fd else 2) * last_k
        ok(ft == want_ft, "FT sensor: %d TPDOs per cycle (%d frames)" % (1 if a.fd else 2, ft))
    if a.fd:
        pdos = [f for f in data if 0x180 <= f[1] < 0x300]
        ok(all(f[3] for f in pdos), "every PDO is a CAN FD frame")
        ok(any(f[1] == 0x190 and f[2] == 16 for f in pdos), "FT sensor: one 16-byte TPDO")
    if a.sync_period:
        per = sorted(data[syncs[k + 1]][0] - data[syncs[k]][0] for k in range(len(syncs) - 1))
        med = per[len(per) // 2]
        ok(abs(med - a.sync_period) <= 0.1 * a.sync_period,
           "SYNC period median %.6f s (nominal %.6f s)" % (med, a.sync_period))
    if a.after_exit:
        master = [i for i, f in enumerate(data) if f[1] in (0x000, 0x080) or 0x200 <= f[1] < 0x280 or 0x600 <= f[1] < 0x680]
        last = master[-1]
        ok(data[last][1] == 0x000 and data[last][4].startswith("80"),
           "the master's last frame is NMT enter pre-operational")
        after = data[last + 1:]
        others = [f for f in after if not (0x700 < f[1] <= 0x77F)]
        ok(len(others) == 0, "after EXIT only heartbeats (%d heartbeats, %d other frames)" % (len(after) - len(others), len(others)))
        # a heartbeat may cross the NMT command on the bus: the last one of
        # each node must say pre-operational
        last_hb = {}
        for f in after:
            if 0x700 < f[1] <= 0x77F:
                last_hb[f[1]] = f[4][:2]
        ok(len(last_hb) == (2 if a.multi_axis else 7) and set(last_hb.values()) == {"7F"},
           "every node's last heartbeat says pre-operational (%s)" % sorted(last_hb.items()))


def read_link(path):
    """One interface of `ip -j -details -statistics link show`: (operstate,
    state, berr (tx, rx), bitrate, xstats dict, stats64 {'rx': {...}, 'tx': {...}})."""
    import json
    with open(path) as f:
        j = json.load(f)[0]
    info = j.get("linkinfo", {})
    data = info.get("info_data", {})
    berr = data.get("berr_counter", {})
    return (j.get("operstate"), data.get("state"), (berr.get("tx"), berr.get("rx")),
            data.get("bittiming", {}).get("bitrate"), info.get("info_xstats", {}),
            j.get("stats64", j.get("stats", {})))


def check_links(a, d):
    links = {}
    for k in (0, 1):
        for when in ("before", "after"):
            p = os.path.join(d, "link%d.%s.json" % (k, when))
            if not ok(os.path.exists(p), "can%d statistics %s the case" % (k, when)):
                return
            links[k, when] = read_link(p)
    delta = {}
    for k in (0, 1):
        oper, state, berr, rate, xs, st = links[k, "after"]
        _, _, _, _, xs0, st0 = links[k, "before"]
        ok(oper == "UP" and state == "ERROR-ACTIVE" and berr == (0, 0),
           "can%d: %s, %s, error counters tx %s rx %s (expected UP, ERROR-ACTIVE, 0, 0)"
           % (k, oper, state, berr[0], berr[1]))
        ok(rate == 1000000, "can%d: bit rate %s (expected 1000000)" % (k, rate))
        xd = {n: xs.get(n, 0) - xs0.get(n, 0) for n in xs}
        ok(len(xd) > 0 and all(v == 0 for v in xd.values()),
           "can%d: no restart, bus error, lost arbitration, warning, error-passive or bus-off (%s)"
           % (k, " ".join("%s %d" % kv for kv in sorted(xd.items()))))
        for dirn in ("rx", "tx"):
            cur, old = st.get(dirn, {}), st0.get(dirn, {})
            for n in cur:
                delta[k, dirn, n] = cur[n] - old.get(n, 0)
        # dropped: frames that arrived while the link went down count here
        # (kv_ctrl_off); a case that keeps the links up asks --lossless
        errs = ("errors", "over_errors", "fifo_errors", "missed", "carrier_errors", "aborted_errors")
        if a.lossless:
            errs += ("dropped",)
        bad = {"%s_%s" % (dn, n): v for (kk, dn, n), v in delta.items() if kk == k and n in errs}
        ok(all(v == 0 for v in bad.values()),
           "can%d: no receive/transmit error or overrun%s (%s)"
           % (k, ", no drop" if a.lossless else "",
              " ".join("%s %d" % kv for kv in sorted(bad.items())) or "none reported"))
    if a.lossless:
        for s_, r_ in ((0, 1), (1, 0)):
            tx, rx = delta.get((s_, "tx", "packets"), 0), delta.get((r_, "rx", "packets"), 0)
            ok(tx > 0 and tx == rx, "can%d sent %d frames, can%d received %d" % (s_, tx, r_, rx))


def check_off(a, d, tel, acks):
    first = next((i for i, r in enumerate(tel) if r["faults"]), None)
    if a.off_within is not None:
        # off_t: before and after `ip link set can0 down`; on_t: before and
        # after `ip link set can0 up` (wall clock, as candump's stamps)
        try:
            t_off = [float(x) for x in open(os.path.join(d, "off_t")).read().split()]
            t_on = [float(x) for x in open(os.path.join(d, "on_t")).read().split()]
        except (OSError, ValueError):
            t_off = t_on = []
        if not ok(len(t_off) == 2 and len(t_on) == 2,
                  "the controller went off the bus and came back (off_t, on_t)"):
            return
        print("  info  ip link set can0 down took %.3f s, up %.3f s, off for %.3f s"
              % (t_off[1] - t_off[0], t_on[1] - t_on[0], t_on[1] - t_off[0]))
        # can0's capture: a SYNC is there once the driver has echoed it,
        # i.e. once it was sent (QEMU put it into can1's FIFO at once)
        frames = read_candump(os.path.join(d, "candump.log"))
        syncs = [f for f in frames if not f[5] and f[1] == 0x080]
        before = sum(1 for f in syncs if f[0] < t_off[1])
        ok(before == len(syncs), "no SYNC sent once can0 was down (%d after)" % (len(syncs) - before))
        # SYNC k (0: the start-up one) is sent by cycle k-1: the first cycle
        # whose SYNC did not cross is cycle `before - 1`
        off_cycle = before - 1
        if ok(first is not None, "a fault was raised"):
            lag = first - off_cycle
            ok(0 <= lag <= a.off_within,
               "first fault in cycle %d, %d cycles after the controller went off (cycle %d; limit %d)"
               % (first, lag, off_cycle, a.off_within))
    reset_ok = [x for x in acks if x["cmd"] == "RESET" and x["kind"] == "CMD-DONE"]
    if a.brakes_within is not None and first is not None:
        j = next((i for i in range(first, len(tel)) if tel[i]["brakes"] == 0), None)
        if ok(j is not None and j - first <= a.brakes_within,
              "brakes applied %s cycles after the fault (limit %d)"
              % ("no" if j is None else j - first, a.brakes_within)):
            t_end = reset_ok[0]["t"] if reset_ok else float("inf")
            held = [r for r in tel[j:] if r["t"] < t_end - 1e-9]
            ok(all(r["brakes"] == 0 and r["state"] != SYS_RUNNING and r["servo"] == 0 for r in held[1:]),
               "brakes applied, servos off and RUNNING left in all %d cycles %s"
               % (len(held), "until the accepted RESET" if reset_ok else "to the end"))
    if a.resets:
        want = a.resets.split(",")
        got = [x["kind"] for x in acks if x["cmd"] == "RESET"]
        ok(got == want, "RESET acknowledgements %s (expected %s)" % (",".join(got), ",".join(want)))


def batch(path):
    """One case per line: NAME DIR CHECK-ARGS... (shell quoting). Prints each
    verdict, then 'PASS n' or 'FAIL k of n: names' as the last line; 0 if
    all passed. One interpreter for every case: starting Python costs
    seconds in the VM."""
    import shlex
    names, failed = [], []
    with open(path) as f:
        for line in f:
            if not line.strip():
                continue
            words = shlex.split(line)
            name, rest = words[0], words[1:]
            print("== check %s" % name)
            names.append(name)
            try:
                rc = main(rest)
            except Exception as e:  # a broken run must fail its case, not the batch
                print("  FAIL  checker error: %r" % e)
                rc = 1
            if rc != 0:
                failed.append(name)
    if failed:
        print("FAIL %d of %d: %s" % (len(failed), len(names), " ".join(failed)))
        return 1
    print("PASS %d" % len(names))
    return 0 if names else 1


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--batch":
        sys.exit(batch(sys.argv[2]))
    sys.exit(main())
