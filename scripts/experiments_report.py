#!/usr/bin/python3
"""experiments_report.py DIR - plots and report.md of `make experiments`.

Reads DIR/results.json, DIR/kd_sweep.json, DIR/runs.json and the CSV of
every run (written by build/bin/modicas-experiments), writes DIR/*.png and
DIR/report.md with our numbers beside the thesis's (docs/experiments.md).
If DIR/canfd/results.json exists (the CAN path's part: make
experiments-canfd), its "at_*_canfd" tables are merged into
DIR/results.json and the report compares them with the direct plant's.
Needs matplotlib: run it with Debian's /usr/bin/python3.
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# The dissertation's tables (5.1, 5.2, 5.3, 6.1, 6.2 and the text of 6.5.2).
THESIS = {
    "table_5_1": {"none": (6.4582, 0.3044), "manual": (0.1006, 0.3492), "autonomous": (0.1012, 0.0831)},
    "table_5_2": {"none": (3.1758, 2.4977), "manual": (3.4864, 0.0440), "autonomous": (0.435, 0.0495)},
    "table_5_3": {
        "sinus": {"manual": (0.6123, 0.1186), "autonomous": (0.2618, 0.0478)},
        "circle": {"manual": (0.8978, 0.0719), "autonomous": (0.2998, 0.0477)},
    },
    # max pos, mean pos, max ori, mean ori
    "table_6_1": {"dls": (2.1651, 0.5029, 0.3226, 0.1386), "adjoint": (0.7864, 0.3189, 0.2263, 0.0957)},
    "table_6_2": {"dls": (10.38, 1.3835, 9.4944, 2.9962), "adjoint": (0.6467, 0.2412, 1.101, 0.5775)},
    "escape_6_5_2": {"dls": (7.9, 24.0), "adjoint": (0.86, 0.36)},
}


def load_csv(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    cols = {k: [float(r[k]) for r in rows] for k in rows[0].keys()} if rows else {}
    return cols


def f4(x):
    return "-" if x is None else f"{x:.4f}"


def canfd_section(w, res, can_res, can_runs):
    """The CAN path vs the direct plant at 1 kHz: the same tables, side by side."""
    c = can_res.get("at_1khz_canfd")
    if not c:
        return
    d = res.get("at_1khz", {})
    w("\n## CAN path vs direct plant at 1 kHz\n")
    w("`at_1khz_canfd`: the same experiments with modicasd's HAL `pa10_can` on vcan0 (CAN FD, the "
      "multi-axis profile, lockstep) and pa10-sim's MuJoCo backend as the plant, in the vcan VM "
      "(docs/experiments.md, \"On the CAN path\"). Only the runs listed here ran on the CAN path.\n")
    w("| table | variant | mean pos direct (mm) | mean pos CAN | max pos direct | max pos CAN | "
      "mean ori direct (deg) | mean ori CAN | max ori direct | max ori CAN |")
    w("|---|---|---|---|---|---|---|---|---|---|")

    def rows(tk, sub, a, b):
        for v, m in a.items():
            if not isinstance(m, dict) or "mean_pos_mm" not in m:
                continue
            o = b.get(v, {}) if isinstance(b, dict) else {}
            name = tk + (f" {sub}" if sub else "")
            w(f"| {name} | {v} | {f4(o['mean_pos_mm']) if o else '-'} | {f4(m['mean_pos_mm'])} | "
              f"{f4(o['max_pos_mm']) if o and 'max_pos_mm' in o else '-'} | "
              f"{f4(m['max_pos_mm']) if 'max_pos_mm' in m else '-'} | "
              f"{f4(o['mean_ori_deg']) if o else '-'} | {f4(m['mean_ori_deg'])} | "
              f"{f4(o['max_ori_deg']) if o and 'max_ori_deg' in o else '-'} | "
              f"{f4(m['max_ori_deg']) if 'max_ori_deg' in m else '-'} |")

    for tk, tv in c.items():
        if tk == "table_5_3":
            for sub, sv in tv.items():
                rows(tk, sub, sv, d.get(tk, {}).get(sub, {}))
        else:
            rows(tk, None, tv, d.get(tk, {}))
    if can_runs:
        w("\n| CAN run | attempts | cycles | frames sent / received | late TPDOs | lockstep waits ran out | error |")
        w("|---|---|---|---|---|---|---|")
        for r in can_runs:
            cs = r.get("can", {})
            w(f"| {r['name']} | {cs.get('attempts', 1)} | {cs.get('cycles', '-')} | "
              f"{cs.get('tx_frames', '-')} / {cs.get('rx_frames', '-')} | {cs.get('tpdo_late', '-')} | "
              f"{cs.get('lockstep_timeouts', '-')} | {r.get('error') or '-'} |")
            for why in cs.get("failed_attempts", []):
                w(f"|  | (an earlier attempt: {why}) | | | | | |")


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "build/experiments"
    runs = json.load(open(os.path.join(out, "runs.json")))
    res = json.load(open(os.path.join(out, "results.json"))) if os.path.exists(os.path.join(out, "results.json")) else {}
    kd = json.load(open(os.path.join(out, "kd_sweep.json"))) if os.path.exists(os.path.join(out, "kd_sweep.json")) else {}
    # the CAN path's tables (a VM run of their own): merged under their keys
    can_res, can_runs = {}, []
    cdir = os.path.join(out, "canfd")
    if os.path.exists(os.path.join(cdir, "results.json")):
        can_res = {k: v for k, v in json.load(open(os.path.join(cdir, "results.json"))).items()
                   if k.startswith("at_") and k.endswith("_canfd")}
        if os.path.exists(os.path.join(cdir, "runs.json")):
            can_runs = json.load(open(os.path.join(cdir, "runs.json"))).get("runs", [])
        if res and can_res:
            for k in [k for k in res if k.endswith("_canfd")]:
                del res[k]
            res.update(can_res)
            with open(os.path.join(out, "results.json"), "w") as f:
                f.write(json.dumps(res, indent=2) + "\n")
    by = {}
    for r in runs["runs"]:
        by.setdefault((r["name"], int(r["rate_hz"])), r)
    data = {}

    def get(name, rate):
        key = (name, rate)
        if key not in by:
            return None, None
        if key not in data:
            data[key] = load_csv(os.path.join(out, by[key]["csv"]))
        return by[key], data[key]

    pngs = []

    def gvf_part(c, r):
        idx = [i for i, t in enumerate(c["t_s"]) if c["gvf"][i] > 0 and r["t_gvf"] <= t <= r["t_release"] + 0.5]
        return idx

    def plot_group(fname, title, names, rate, what, ref=None):
        """what: list of (column(s), ylabel) panels."""
        avail = [(n, *get(n, rate)) for n in names]
        avail = [(n, r, c) for n, r, c in avail if r]
        if not avail:
            return
        fig, axes = plt.subplots(len(what), 1, figsize=(10, 2.6 * len(what)), sharex=True)
        if len(what) == 1:
            axes = [axes]
        for ax, (cols, ylabel) in zip(axes, what):
            for n, r, c in avail:
                idx = gvf_part(c, r)
                t = [c["t_s"][i] for i in idx]
                for col in cols:
                    lab = f"{r['variant']}" + (f" {col.split('_')[0]}" if len(cols) > 1 else "")
                    ax.plot(t, [c[col][i] for i in idx], lw=1.0, label=lab)
            if ref and ylabel in ref:
                for v in ref[ylabel]:
                    ax.axhline(v, color="k", ls="--", lw=0.8)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, ncol=4, loc="best")
        axes[-1].set_xlabel("t [s]")
        fig.suptitle(f"{title} ({rate} Hz)")
        fig.tight_layout()
        p = os.path.join(out, fname)
        fig.savefig(p, dpi=90)
        plt.close(fig)
        pngs.append(fname)

    rates = sorted({int(r["rate_hz"]) for r in runs["runs"]})
    for rate in rates:
        sfx = f"_{rate}hz"
        # 5.9.1 (Fig. 5.14-5.16)
        kdn = [f"kd_{k:02d}" for k in (0, 10, 30, 50, 70, 90, 99)]
        r0, _ = get("kd_00", rate)
        ref = None
        if r0:
            tp = r0["fixture"]["T_TAR"]["p_mm"]
            ref = {"z [mm]": [tp[2]]}
        plot_group(f"fig_5_14_16_kd_sweep{sfx}.png", "5.9.1 manual compensation, k_d sweep, 6 mm start offset",
                   kdn, rate, [(["z_mm"], "z [mm]"), (["roll_deg", "pitch_deg", "yaw_deg"], "rpy [deg]"),
                               (["e_pos_mm"], "|e_p| [mm]"), (["e_ori_deg"], "|e_r| [deg]")], ref)
        # 5.9.2.1 (Fig. 5.17-5.19)
        n51 = ["t51_none", "t51_manual", "t51_autonomous"]
        plot_group(f"fig_5_17_19_translational{sfx}.png", "5.9.2.1 translational VF (along the thesis's Y = our -X)",
                   n51, rate, [(["x_mm"], "x [mm]"), (["y_mm"], "y [mm]"), (["z_mm"], "z [mm]"),
                               (["e_pos_mm"], "|e_p| [mm]"), (["e_ori_deg"], "|e_r| [deg]")])
        # 5.9.2.2 (Fig. 5.21-5.23): TCP position in 3D around the pivot + errors
        n52 = ["t52_none", "t52_manual", "t52_autonomous"]
        av = [(n, *get(n, rate)) for n in n52]
        av = [(n, r, c) for n, r, c in av if r]
        if av:
            fig = plt.figure(figsize=(12, 8))
            ax3 = fig.add_subplot(2, 2, 1, projection="3d")
            for n, r, c in av:
                idx = gvf_part(c, r)
                ax3.plot([c["x_mm"][i] for i in idx], [c["y_mm"][i] for i in idx], [c["z_mm"][i] for i in idx],
                         lw=0.8, label=r["variant"])
            tp = av[0][1]["fixture"]["T_TAR"]["p_mm"]
            ax3.scatter([tp[0]], [tp[1]], [tp[2]], color="k", s=20, label="pivot (T_TAR)")
            ax3.set_xlabel("x [mm]")
            ax3.set_ylabel("y [mm]")
            ax3.set_zlabel("z [mm]")
            ax3.legend(fontsize=7)
            ax3.set_title("TCP position during the pivot rotation")
            axq = fig.add_subplot(2, 2, 2)
            for n, r, c in av:
                idx = gvf_part(c, r)
                axq.plot([c["t_s"][i] for i in idx], [c["progress"][i] * 57.29578 for i in idx], lw=0.8, label=r["variant"])
            axq.set_ylabel("rotation about base z [deg]")
            axq.grid(alpha=0.3)
            axq.legend(fontsize=7)
            for k, (col, lab) in enumerate([("e_pos_mm", "|e_p| [mm]"), ("e_ori_deg", "|e_r| [deg]")]):
                ax = fig.add_subplot(2, 2, 3 + k)
                for n, r, c in av:
                    idx = gvf_part(c, r)
                    ax.plot([c["t_s"][i] for i in idx], [c[col][i] for i in idx], lw=0.8, label=r["variant"])
                ax.set_ylabel(lab)
                ax.set_xlabel("t [s]")
                ax.grid(alpha=0.3)
                ax.legend(fontsize=7)
            fig.suptitle(f"5.9.2.2 rotational VF about base Z, EE_T_TCP and T_TAR of the thesis ({rate} Hz)")
            fig.tight_layout()
            fname = f"fig_5_21_23_rotational{sfx}.png"
            fig.savefig(os.path.join(out, fname), dpi=90)
            plt.close(fig)
            pngs.append(fname)
        # 5.9.3 (Fig. 5.24-5.27): path against the reference curve, error profile
        for shape, plane in (("sinus", ("y_mm", "z_mm")), ("circle", ("x_mm", "y_mm"))):
            names = [f"t53_{shape}_manual", f"t53_{shape}_autonomous"]
            av = [(n, *get(n, rate)) for n in names]
            av = [(n, r, c) for n, r, c in av if r]
            if not av:
                continue
            fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
            pts = av[0][1]["fixture"]["pts_mm"]
            ia, ib = {"x_mm": 0, "y_mm": 1, "z_mm": 2}[plane[0]], {"x_mm": 0, "y_mm": 1, "z_mm": 2}[plane[1]]
            off = 3 - ia - ib
            offcol = ["x_mm", "y_mm", "z_mm"][off]
            axes[0].plot([p[ia] for p in pts], [p[ib] for p in pts], "k.--", lw=0.6, label="spline points")
            for n, r, c in av:
                idx = gvf_part(c, r)
                axes[0].plot([c[plane[0]][i] for i in idx], [c[plane[1]][i] for i in idx], lw=0.8, label=r["variant"])
                axes[1].plot([c["t_s"][i] for i in idx], [c[offcol][i] for i in idx], lw=0.8, label=r["variant"])
                axes[2].plot([c["t_s"][i] for i in idx], [c["e_pos_mm"][i] for i in idx], lw=0.8, label=r["variant"] + " |e_p| mm")
                axes[2].plot([c["t_s"][i] for i in idx], [c["e_ori_deg"][i] for i in idx], lw=0.8, ls=":", label=r["variant"] + " |e_r| deg")
            axes[0].set_xlabel(plane[0].replace("_mm", " [mm]"))
            axes[0].set_ylabel(plane[1].replace("_mm", " [mm]"))
            axes[0].set_aspect("equal", adjustable="datalim")
            axes[1].axhline(pts[0][off], color="k", ls="--", lw=0.8)
            axes[1].set_ylabel(offcol.replace("_mm", " [mm]") + " (off the curve's plane)")
            axes[1].set_xlabel("t [s]")
            axes[2].set_xlabel("t [s]")
            axes[2].set_ylabel("error norm")
            for a in axes:
                a.grid(alpha=0.3)
                a.legend(fontsize=7)
            fig.suptitle(f"5.9.3 reference trajectory: {shape} ({rate} Hz); the thesis's ZX is our ZY")
            fig.tight_layout()
            fname = f"fig_5_24_27_{shape}{sfx}.png"
            fig.savefig(os.path.join(out, fname), dpi=90)
            plt.close(fig)
            pngs.append(fname)
        # 6.5 (Fig. 6.6-6.21)
        for key, title, fig_id in (("t61", "6.5.1 through the wrist singularity, VF along base Z", "6_6_10"),
                                   ("e652", "6.5.2 escape from the singularity, VF along the thesis's Y (our -X)", "6_11_16"),
                                   ("t62", "6.5.3 near the singularity, VF along the thesis's Y (our -X)", "6_17_21")):
            names = [f"{key}_dls", f"{key}_adjoint"]
            if key == "t62":  # the thesis's damping beside ours (Fig. 6.20, 6.21)
                names.append("t62_dls_thesis")
            plot_group(f"fig_{fig_id}_{key}_cartesian{sfx}.png", title + ": TCP and errors", names, rate,
                       [(["x_mm"], "x [mm]"), (["y_mm"], "y [mm]"), (["z_mm"], "z [mm]"),
                        (["roll_deg", "pitch_deg", "yaw_deg"], "rpy [deg]"),
                        (["e_pos_mm"], "|e_p| [mm]"), (["e_ori_deg"], "|e_r| [deg]")])
            jcols = ["q1_deg", "q2_deg", "q3_deg", "q4_deg", "q5_deg", "q6_deg"] if key == "e652" else ["q4_deg", "q5_deg", "q6_deg"]
            plot_group(f"fig_{fig_id}_{key}_joints{sfx}.png", title + ": joints", names, rate,
                       [([c], c.replace("_deg", " [deg]")) for c in jcols] +
                       [([c], c.replace("_deg_s", " [deg/s]")) for c in ["qd4_deg_s", "qd5_deg_s", "qd6_deg_s"]])

    # ---- report.md --------------------------------------------------------------
    L = []
    w = L.append
    w("# The thesis's experiments on the MuJoCo plant (`make experiments`)\n")
    w("Generated by `scripts/experiments_report.py` from `results.json`, `kd_sweep.json` and `runs.json` "
      "(build/bin/modicas-experiments). Setup, hand model and the reasons for every difference: "
      "docs/experiments.md; the essentials are repeated here.\n")
    w(f"{len(runs['runs'])} runs, {runs['wall_s']:.1f} s wall for all simulations.\n")
    h = runs["hand"]
    w("**Simulated hand** (the same in every run): drive along the fixture's free direction with a hand speed "
      f"of {h['speed_profile']} (20-50 mm/s) through the admittance gain (k_force 0.005 m/(N s): 4-10 N); "
      f"an off-fixture force of {h['off_fixture_fraction']*100:.0f} % of the drive, turning in the plane normal to it "
      f"(period 2.3 s); a torque disturbance of {h['torque_disturbance_nm']} N m turning in 3D (period 5.3 s); "
      f"tremor {h['tremor_n']} N at {h['tremor_hz']:.0f} Hz along (1,1,1)/sqrt(3); FT sensor noise "
      f"{h['sensor_noise_n']} N 1-sigma (torques 0.005 N m); back and forth between fixed leg ends, the force "
      "reversing over 0.6 s. Rotation fixture: torque about the axis for 20-50 mm/s at the handle's lever "
      "(|EE_T_TCP p| = 254 mm), off-fixture force 30 % of torque/lever.\n")
    w("**Frames.** The thesis's base frame has the arm reaching along +X at S1 = 0; ours (firmware/kin) along +Y. "
      "The thesis's own numbers show it: its 5.9.1 target (621, 0, 548) mm, rpy (-90, 0, -90) is the pose of "
      "q = {0, 15, 100, 0, -25, 0} (6.5.1) in that frame, and at {0, 10, 80, 0, 0, 0} it calls the singular "
      "direction 'parallel to Y', which is our X. Every Cartesian quantity of the thesis is mapped by "
      "our = Rz(+90 deg) * thesis; 'along Y' is our -X, 'ZX plane' is our ZY.\n")
    w("Errors: the (5.31) norms along V as GVF computes them (telemetry vf_e_pos, vf_e_ori), over every control "
      "cycle from the fixture's start until the hand lets go. Fixtures are hard (c_V = 0), 5.10 thresholds "
      "2 mm / 2 deg, k_d = 0.9, k_V = 5 1/s as in 5.9.2.\n")

    def rate_block(rk):
        return res if rk == 200 else res.get("at_1khz" if rk == 1000 else f"at_{rk}hz", {})

    def mean_table(title, tkey, sub=None):
        w(f"\n### {title}\n")
        w("| control | thesis mean pos (mm) | ours 200 Hz | ours 1 kHz | thesis mean ori (deg) | ours 200 Hz | ours 1 kHz |")
        w("|---|---|---|---|---|---|---|")
        th = THESIS[tkey] if sub is None else THESIS[tkey][sub]
        for v, (tp, to) in th.items():
            vals = []
            for rk in (200, 1000):
                b = rate_block(rk).get(tkey, {})
                if sub:
                    b = b.get(sub, {})
                vals.append(b.get(v))
            w(f"| {v} | {tp} | {f4(vals[0]['mean_pos_mm']) if vals[0] else '-'} | "
              f"{f4(vals[1]['mean_pos_mm']) if vals[1] else '-'} | {to} | "
              f"{f4(vals[0]['mean_ori_deg']) if vals[0] else '-'} | {f4(vals[1]['mean_ori_deg']) if vals[1] else '-'} |")

    def sing_table(title, tkey):
        w(f"\n### {title}\n")
        w("| approach | rate | max pos (mm) | mean pos (mm) | max ori (deg) | mean ori (deg) |")
        w("|---|---|---|---|---|---|")
        for v, t in THESIS[tkey].items():
            w(f"| {v} | thesis (200 Hz) | {t[0]} | {t[1]} | {t[2]} | {t[3]} |")
            for rk in (200, 1000):
                b = rate_block(rk).get(tkey, {}).get(v)
                if b:
                    w(f"| {v} | ours {rk} Hz | {f4(b['max_pos_mm'])} | {f4(b['mean_pos_mm'])} | "
                      f"{f4(b['max_ori_deg'])} | {f4(b['mean_ori_deg'])} |")
        # variants of ours the thesis has no row for (6.5.3: the DLS damped as
        # the thesis's result needs, docs/kinematics.md "Table 6.2")
        for rk in (200, 1000):
            for v, b in rate_block(rk).get(tkey, {}).items():
                if v not in THESIS[tkey] and isinstance(b, dict) and "max_pos_mm" in b:
                    w(f"| {v} | ours {rk} Hz | {f4(b['max_pos_mm'])} | {f4(b['mean_pos_mm'])} | "
                      f"{f4(b['max_ori_deg'])} | {f4(b['mean_ori_deg'])} |")

    w("\n## Tables\n")
    # 5.9.1
    w("\n### 5.9.1 k_d sweep (manual compensation, 6 mm start offset; no table in the thesis)\n")
    w("The thesis shows it as Figs. 5.14-5.16: faster compensation of the z offset with larger k_d, little gain "
      "above 0.9, orientation not influenced by k_d.\n")
    w("| k_d | mean pos 200 Hz (mm) | mean pos 1 kHz | mean ori 200 Hz (deg) | mean ori 1 kHz |")
    w("|---|---|---|---|---|")
    for v in (kd.keys() if kd else []):
        if v.startswith("at_"):
            continue
        a = kd[v]
        b = kd.get("at_1khz", {}).get(v)
        w(f"| {v.split('=')[1]}{' (none)' if v == 'kd=0.00' else ''} | {f4(a['mean_pos_mm'])} | {f4(b['mean_pos_mm']) if b else '-'} | "
          f"{f4(a['mean_ori_deg'])} | {f4(b['mean_ori_deg']) if b else '-'} |")
    mean_table("Table 5.1 - translational VF (5.9.2.1)", "table_5_1")
    mean_table("Table 5.2 - rotational VF (5.9.2.2)", "table_5_2")
    mean_table("Table 5.3 - reference trajectory, sinus (5.9.3)", "table_5_3", "sinus")
    mean_table("Table 5.3 - reference trajectory, circle (5.9.3)", "table_5_3", "circle")
    sing_table("Table 6.1 - through the wrist singularity (6.5.1)", "table_6_1")
    w("\n### 6.5.2 - escape from the singularity along the singular direction\n")
    w("Besides the errors: how far the TCP travelled along the line (range of the hand's progress), how often "
      "the commanded qd4 and qd6 changed sign (outside +-3 deg/s: the chattering square wave of the adjoint "
      "before the held escape decision of kin_ik.h counted > 100), the adjoint's cycles of type A (null motion) "
      "and type B (escape), and the time from the hand's first push until the TCP had moved 10 mm along the line.\n")
    w("| approach | rate | max pos (mm) | max ori (deg) | travel (mm) | qd4/qd6 sign changes | type A/B cycles | escape after (s) |")
    w("|---|---|---|---|---|---|---|---|")
    for v, t in THESIS["escape_6_5_2"].items():
        w(f"| {v} | thesis (200 Hz) | {t[0]} | {t[1]} | - | - | - | - |")
        for rk in (200, 1000):
            b = rate_block(rk).get("escape_6_5_2", {}).get(v)
            if b:
                rr = by.get((f"e652_{v}", rk), {})
                m = rr.get("metrics", {})
                wr = rr.get("wrist") or {}
                trav = f"{m['travel'] * 1e3:.1f}" if "travel" in m else "-"
                fl = f"{wr['qd4_sign_changes']}/{wr['qd6_sign_changes']}" if wr else "-"
                ab = f"{wr['type_a_cycles']}/{wr['type_b_cycles']}" if wr and v == "adjoint" else "-"
                te = (f"{wr['t_escape_s']:.1f}" if wr['t_escape_s'] >= 0 else "never") if wr else "-"
                w(f"| {v} | ours {rk} Hz | {f4(b['max_pos_mm'])} | {f4(b['max_ori_deg'])} | {trav} | {fl} | {ab} | {te} |")
    sing_table("Table 6.2 - near the wrist singularity (6.5.3)", "table_6_2")

    # run details
    canfd_section(w, res, can_res, can_runs)
    w("\n## Runs\n")
    w("| run | rate | legs done/planned | stuck reversals | travel | mean TCP speed (mm/s) | error |")
    w("|---|---|---|---|---|---|---|")
    for r in runs["runs"]:
        m = r["metrics"]
        unit = "deg" if r["table"] == "table_5_2" else "mm"
        trav = m["travel"] * (57.29578 if unit == "deg" else 1e3)
        w(f"| {r['name']} | {int(r['rate_hz'])} | {r['legs']}/{r['legs_planned']} | {r['stuck_reversals']} | "
          f"{trav:.0f} {unit} | {m['mean_speed_mm_s']:.1f} | {r['error'] or '-'} |")
    w("\n## Setup (poses, start configurations)\n")
    w("```json\n" + json.dumps(runs["setup"], indent=1) + "\n```\n")

    notes_path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs", "experiments.md")
    w("\n## Where we differ and why\n")
    if os.path.exists(notes_path):
        txt = open(notes_path).read()
        marker = "<!-- differences -->"
        if marker in txt:
            w(txt.split(marker, 1)[1].strip() + "\n")
        else:
            w("See docs/experiments.md.\n")
    w("\n## Plots\n")
    for p in pngs:
        w(f"- [{p}]({p})")
    open(os.path.join(out, "report.md"), "w").write("\n".join(L) + "\n")
    print(f"experiments_report: {len(pngs)} plots and report.md in {out}")


if __name__ == "__main__":
    main()
