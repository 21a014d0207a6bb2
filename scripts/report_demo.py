#!/usr/bin/python3
"""report_demo.py - summary, plots and report of a modicasd run.

Reads the telemetry CSV (SI units) and the acknowledgement log of a run,
writes summary.json, report.md and PNG plots into the output folder, and
prints a short table. Millimetres and degrees in everything it writes.

usage: report_demo.py TELEMETRY.csv ACKS.log OUTDIR [PROCEDURE [HOST_TELEMETRY.csv]]

PROCEDURE: the scenario file or the `modicas run` script (for the labels).
HOST_TELEMETRY.csv: what `modicas record` received over DDS; compared with
the target's own recording (rows received, and the same numbers in them).
"""
import csv
import json
import math
import re
import sys
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STATES = ["INITIALIZATION", "CONFIGURATION", "WAIT", "RUNNING", "EXIT"]
SUBSTATES = ["OFF", "INIT", "HOLD", "JVEL", "CVEL", "PTP", "LIN", "GVF", "TRK", "RAMP"]


def load(csv_path):
    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    return rows


def load_acks(path):
    acks = []
    pat = re.compile(r"t=(\S+) seq=(\d+) (\S+) (\S+)(.*)")
    for line in Path(path).read_text().splitlines():
        m = pat.match(line)
        if m:
            acks.append({"t": float(m.group(1)), "seq": int(m.group(2)), "kind": m.group(3),
                         "cmd": m.group(4), "rest": m.group(5).strip()})
    return acks


def line_deviation(rows, t0, t1):
    """Largest distance of the TCP from the straight line between its poses
    at t0 and t1 [mm]."""
    seg = [r for r in rows if t0 <= float(r["time_s"]) <= t1]
    if len(seg) < 2:
        return 0.0
    p0 = [float(seg[0][k]) for k in ("tcp_x_m", "tcp_y_m", "tcp_z_m")]
    p1 = [float(seg[-1][k]) for k in ("tcp_x_m", "tcp_y_m", "tcp_z_m")]
    d = [b - a for a, b in zip(p0, p1)]
    L = math.sqrt(sum(x * x for x in d))
    worst = 0.0
    for r in seg:
        p = [float(r[k]) for k in ("tcp_x_m", "tcp_y_m", "tcp_z_m")]
        v = [b - a for a, b in zip(p0, p)]
        if L > 1e-9:
            along = sum(a * b for a, b in zip(v, d)) / L
            off = [vi - along * di / L for vi, di in zip(v, d)]
        else:
            off = v
        worst = max(worst, math.sqrt(sum(x * x for x in off)))
    return worst * 1e3


def host_check(rows, host_rows):
    """The host's DDS recording against the target's: how many control
    cycles arrived, and whether their numbers are the target's (TCP position
    and the fixture deviation, by tick)."""
    by_tick = {int(r["tick"]): r for r in rows}
    same = 0
    worst = 0.0
    for h in host_rows:
        r = by_tick.get(int(h["tick"]))
        if r is None:
            continue
        # one schema (proto/telemetry_columns.def): the host's columns carry the target's names
        d = max(abs(float(h[k]) - float(r[k])) for k in ("tcp_x_m", "tcp_y_m", "tcp_z_m"))
        d = max(d, abs(float(h["vf_e_pos_m"]) - float(r["vf_e_pos_m"])))
        worst = max(worst, d)
        same += 1
    return {"rows": len(host_rows), "target_rows": len(rows), "matched_ticks": same,
            "largest_difference_m": worst}


def main():
    if len(sys.argv) < 4:
        print(__doc__)
        return 2
    rows = load(sys.argv[1])
    acks = load_acks(sys.argv[2])
    out = Path(sys.argv[3])
    out.mkdir(parents=True, exist_ok=True)
    t = [float(r["time_s"]) for r in rows]

    # the procedure's command lines, in order (for the labels): the k-th
    # command line is the k-th sequence number the acknowledgements show
    labels = {}
    if len(sys.argv) > 4:
        lines = []
        for line in Path(sys.argv[4]).read_text().splitlines():
            tok = line.split("#")[0].split()
            if not tok:
                continue
            if tok[0][0] in "@+" or tok[0].startswith(("t=", "done")):
                tok = tok[1:]  # a scenario line: WHEN first
            if not tok or tok[0] in ("HAND", "HOST", "FAULT", "sleep"):
                continue
            lines.append(" ".join(tok[0:2]))
        seqs = []
        for a in acks:
            if a["seq"] not in seqs:
                seqs.append(a["seq"])
        labels = dict(zip(seqs, lines))

    # guidance: from each GVF's CMD-DONE to the next command's CMD-DONE
    # (SET hand, the simulated surgeon, does not end a fixture)
    starts = sorted((a["t"], a["seq"], a["cmd"]) for a in acks
                    if a["kind"] == "CMD-DONE" and a["cmd"] not in ("SET", "GET"))
    step = {seq: i + 1 for i, seq in enumerate(labels)} if labels else {}
    fixtures = []
    for i, (t0, seq, cmd) in enumerate(starts):
        if cmd != "GVF":
            continue
        t1 = starts[i + 1][0] if i + 1 < len(starts) else 1e9
        seg = [r for r in rows if t0 <= float(r["time_s"]) < t1 and r["substate"] == "7"]
        if not seg:
            continue
        p0 = [float(seg[0][k]) for k in ("tcp_x_m", "tcp_y_m", "tcp_z_m")]
        p1 = [float(seg[-1][k]) for k in ("tcp_x_m", "tcp_y_m", "tcp_z_m")]
        fixtures.append({
            "seq": seq, "step": step.get(seq, 0), "fixture": labels.get(seq, "GVF"), "start_s": t0,
            "duration_s": round(float(seg[-1]["time_s"]) - t0, 3),
            "max_deviation_mm": round(max(float(r["vf_e_pos_m"]) for r in seg) * 1e3, 4),
            "max_deviation_deg": round(math.degrees(max(float(r["vf_e_ori_rad"]) for r in seg)), 4),
            "net_move_mm": round(math.dist(p0, p1) * 1e3, 1),
            "reach_mm": round(max(math.dist(p0, [float(r[k]) for k in ("tcp_x_m", "tcp_y_m", "tcp_z_m")])
                                  for r in seg) * 1e3, 1),
        })

    # moves: from CMD-DONE to TSK-DONE of each waited command
    moves = []
    done = {a["seq"]: a for a in acks if a["kind"] == "TSK-DONE"}
    for a in acks:
        if a["kind"] == "CMD-DONE" and a["cmd"] in ("PTP", "LIN") and a["seq"] in done:
            t0, t1 = a["t"], done[a["seq"]]["t"]
            m = {"seq": a["seq"], "step": step.get(a["seq"], 0), "cmd": a["cmd"], "start_s": t0,
                 "duration_s": round(t1 - t0, 3)}
            if a["cmd"] == "LIN":
                m["max_line_deviation_mm"] = round(line_deviation(rows, t0, t1), 4)
            moves.append(m)
    fails = [a for a in acks if a["kind"] == "CMD-FAIL"]
    faults = sorted({r["faults"] for r in rows if int(r["faults"], 16) != 0})
    lin_dev = max([m.get("max_line_deviation_mm", 0.0) for m in moves] or [0.0])
    summary = {
        "simulated_time_s": round(t[-1], 3) if t else 0.0,
        "cycles": len(rows),
        "final_state": STATES[int(rows[-1]["state"])] if rows else "?",
        "moves": moves,
        "largest_lin_deviation_mm": lin_dev,
        "fixtures": fixtures,
        "refused_commands": [{"seq": a["seq"], "cmd": a["cmd"], "why": a["rest"]} for a in fails],
        "faults": faults or "none",
    }
    host = None
    if len(sys.argv) > 5 and Path(sys.argv[5]).exists():
        host = host_check(rows, load(sys.argv[5]))
        summary["host_telemetry"] = host
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")

    # plots
    fig, ax = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for j in range(6):
        ax[0].plot(t, [math.degrees(float(r[f"q{j+1}_rad"])) for r in rows], label=f"q{j+1}")
        ax[1].plot(t, [math.degrees(float(r[f"qd{j+1}_rad_s"])) for r in rows], label=f"qd{j+1}")
    ax[0].set_ylabel("joint angle [deg]")
    ax[1].set_ylabel("joint velocity [deg/s]")
    ax[1].set_xlabel("time [s]")
    ax[0].legend(ncol=6, fontsize=8)
    ax[0].set_title("Joints (S1, S2, E1, W1, W2, W3)")
    fig.tight_layout()
    fig.savefig(out / "joints.png", dpi=100)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(10, 4))
    for k, name in (("tcp_x_m", "x"), ("tcp_y_m", "y"), ("tcp_z_m", "z")):
        ax.plot(t, [float(r[k]) * 1e3 for r in rows], label=name)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("TCP position [mm]")
    ax.set_title("TCP in the base frame")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "tcp.png", dpi=100)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot([float(r["tcp_x_m"]) * 1e3 for r in rows], [float(r["tcp_y_m"]) * 1e3 for r in rows])
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title("TCP path, seen from above")
    ax.axis("equal")
    fig.tight_layout()
    fig.savefig(out / "tcp_xy.png", dpi=100)
    plt.close(fig)

    if fixtures:
        fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
        g = [r for r in rows if r["substate"] == "7"]
        tg = [float(r["time_s"]) for r in g]
        ax[0].plot(tg, [float(r["vf_e_pos_m"]) * 1e3 for r in g], ".", ms=1, label="position |e_Vp|")
        ax[0].plot(tg, [math.degrees(float(r["vf_e_ori_rad"])) for r in g], ".", ms=1,
                   label="orientation |e_Vr| [deg]")
        for f in fixtures:
            ax[0].axvline(f["start_s"], color="grey", lw=0.5)
            ax[0].text(f["start_s"], ax[0].get_ylim()[1] * 0.9, " " + f["fixture"].replace("GVF ", ""),
                       fontsize=8)
        ax[0].set_ylabel("deviation from the fixture [mm]")
        ax[0].legend(fontsize=8, markerscale=8)
        ax[0].set_title("Guidance: deviation from each fixture (5.31)")
        ax[1].plot(t, [float(r["switches"]) for r in rows], label="enabling switches")
        # TCP speed over 20-cycle windows (a cycle's own difference shows
        # the 1 kHz position quantisation of the plant's servo steps)
        w = 20
        pos = [[float(r[k]) for k in ("tcp_x_m", "tcp_y_m", "tcp_z_m")] for r in rows]
        speed = [math.dist(pos[i], pos[i - w]) / max(t[i] - t[i - w], 1e-9) * 1e3 if i >= w else 0.0
                 for i in range(len(rows))]
        ax2 = ax[1].twinx()
        ax2.plot(t, speed, color="tab:orange", lw=0.7, label="TCP speed")
        ax2.set_ylabel("TCP speed [mm/s]")
        ax[1].set_ylabel("switches held")
        ax[1].set_xlabel("time [s]")
        fig.tight_layout()
        fig.savefig(out / "fixtures.png", dpi=100)
        plt.close(fig)

    # report
    lines = ["# modicas demo report", "",
             f"Simulated time {summary['simulated_time_s']} s, {len(rows)} cycles, final state "
             f"{summary['final_state']}, faults: {summary['faults']}.", "",
             "| step | command | start [s] | duration [s] | largest deviation from the line [mm] |",
             "|---|---|---|---|---|"]
    for m in moves:
        lines.append(f"| {m['step']} | {m['cmd']} | {m['start_s']:.3f} | {m['duration_s']:.3f} | "
                     f"{m.get('max_line_deviation_mm', '-')} |")
    if fixtures:
        lines += ["", "Guidance (the simulated surgeon's hand on the handle):", "",
                  "| step | fixture | start [s] | duration [s] | farthest from the start [mm] | net TCP move [mm] | "
                  "largest deviation from the fixture [mm] / [deg] |", "|---|---|---|---|---|---|---|"]
        for f in fixtures:
            lines.append(f"| {f['step']} | {f['fixture']} | {f['start_s']:.3f} | {f['duration_s']:.3f} | "
                         f"{f['reach_mm']} | {f['net_move_mm']} | {f['max_deviation_mm']} / {f['max_deviation_deg']} |")
    lines += ["", "![arm](arm.png)", "", "![joints](joints.png)", "", "![tcp](tcp.png)", "",
              "![tcp_xy](tcp_xy.png)", ""] + (["![fixtures](fixtures.png)", ""] if fixtures else [])
    if host:
        lines += [f"The host recorded {host['rows']} of the target's {host['target_rows']} telemetry rows over "
                  f"DDS (`modicas record`, reliable); {host['matched_ticks']} matched by tick, largest "
                  f"difference to the target's own values {host['largest_difference_m']:.3g} m.", ""]
    if fails:
        lines += ["Refused commands:", ""] + [f"- seq {a['seq']} {a['cmd']}: {a['rest']}" for a in fails]
    (out / "report.md").write_text("\n".join(lines) + "\n")

    print()
    print(f"{'step':>4} {'command':<8} {'start [s]':>10} {'duration [s]':>13} {'line dev. [mm]':>15}")
    for m in moves:
        dev = m.get("max_line_deviation_mm", "-")
        print(f"{m['step']:>4} {m['cmd']:<8} {m['start_s']:>10.3f} {m['duration_s']:>13.3f} {dev!s:>15}")
    if fixtures:
        print()
        print(f"{'step':>4} {'fixture':<12} {'start [s]':>10} {'duration [s]':>13} {'reach [mm]':>11} {'net move [mm]':>13} {'max dev. [mm]':>14} {'[deg]':>8}")
        for f in fixtures:
            print(f"{f['step']:>4} {f['fixture']:<12} {f['start_s']:>10.3f} {f['duration_s']:>13.3f} "
                  f"{f['reach_mm']:>11} {f['net_move_mm']:>13} {f['max_deviation_mm']:>14} {f['max_deviation_deg']:>8}")
    if host:
        print()
        print(f"host telemetry over DDS: {host['rows']} rows of the target's {host['target_rows']}, "
              f"{host['matched_ticks']} matched by tick, largest difference {host['largest_difference_m']:.3g} m")
    print()
    print(f"summary: {summary['simulated_time_s']} s simulated, {len(moves)} moves, "
          f"largest LIN deviation {lin_dev:.3f} mm, largest fixture deviation "
          f"{max([f['max_deviation_mm'] for f in fixtures] or [0.0]):.3f} mm, refused: {len(fails)}, faults: {summary['faults']}, "
          f"final state {summary['final_state']}")
    return 0 if summary["final_state"] == "EXIT" and not faults and not fails else 1


if __name__ == "__main__":
    sys.exit(main())
