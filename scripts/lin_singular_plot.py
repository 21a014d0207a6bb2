#!/usr/bin/env python3
"""lin_singular_plot.py - docs/lin_singular.png: TCP speed and W1/W2 along a
LIN line through the wrist singularity on the MuJoCo plant, beside its twin
away from the singularity (the same translation and rotation).

usage: MODICAS_LIN_PLOT_DIR=build/lin_plot build/bin/unit_tests \\
           --gtest_filter='LinSingularPlant.Through*'
       /usr/bin/python3 scripts/lin_singular_plot.py build/lin_plot [W1_DEG V_MM_S] [OUT.png]

Reads DIR/lin_w1_<W1>_v_<V>_{singular,regular}.csv (written by
tests/unit/test_lin_singular.cpp); default W1 0 deg, 100 mm/s, output
docs/lin_singular.png. Exit codes: 0 written, 1 input missing, 2 usage.
"""
import csv
import os
import sys


def load(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def main():
    args = sys.argv[1:]
    if not args or args[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if args else 2
    d = args[0]
    w1 = args[1] if len(args) > 1 else "0"
    v = args[2] if len(args) > 2 else "100"
    out = args[3] if len(args) > 3 else os.path.join(os.path.dirname(__file__), "..", "docs", "lin_singular.png")
    try:
        s = load(os.path.join(d, f"lin_w1_{w1}_v_{v}_singular.csv"))
        g = load(os.path.join(d, f"lin_w1_{w1}_v_{v}_regular.csv"))
    except (OSError, IndexError) as e:
        print(f"lin_singular_plot: {e}", file=sys.stderr)
        return 1
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    def smooth(x, n=25):
        # the speed from successive telemetry samples (their times are
        # quantised): a centred moving average over n samples
        x = np.asarray(x)
        if len(x) < n:
            return x
        return np.convolve(x, np.ones(n) / n, mode="same")

    fig, ax = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    ax[0].plot(s["t_s"], smooth(s["v_mm_s"]), lw=0.8, label="through W2 = 0")
    ax[0].plot(g["t_s"], smooth(g["v_mm_s"]), lw=0.8, label="twin at W2 = -40 deg")
    ax[0].set_ylabel("TCP speed [mm/s]\n(25-sample mean)")
    ax[1].plot(s["t_s"], s["w1_deg"], lw=0.8, label="W1 (through W2 = 0)")
    ax[1].plot(g["t_s"], g["w1_deg"], lw=0.8, label="W1 (twin)")
    ax[1].set_ylabel("W1 [deg]")
    ax[2].plot(s["t_s"], s["w2_deg"], lw=0.8, label="W2 (through W2 = 0)")
    ax[2].axhline(0.0, color="k", lw=0.5)
    ax[2].set_ylabel("W2 [deg]")
    ax[2].set_xlabel("t since LIN started [s]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle(f"LIN through the wrist singularity (W1 {w1} deg, {v} mm/s, MuJoCo plant, 1 kHz)")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    print(f"lin_singular_plot: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
