#!/usr/bin/env python3
"""Plot active training (paper 001 Fig. 1-5) from the per-repetition CSV files that
`walkerctl scenario active --plot DIR` writes (CONTROLLER_KK.csv, columns in docs/telemetry.md
and docs/active_training.md):

  fig1_path.png            path tracking: prescribed path, patient, robot in the first and last
                           repetition (and the compared controller's, when there is one)
  fig2_convergence.png     tracking error per axis over time for several repetitions, and the
                           RMS position error per repetition
  fig3_velocity_x.png      decided velocity vs the patient's velocity, x axis (last repetition)
  fig4_velocity_y.png      the same, y axis
  fig5_velocity_theta.png  the same, rotation

Usage: /usr/bin/python3 tools/plot_active.py DIR [--settle 5]   (Debian's python3-matplotlib)
"""
import argparse
import glob
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from telemetry_csv import read_columns as read  # noqa: E402


def runs(directory, controller):
    found = []
    for p in glob.glob(os.path.join(directory, f"{controller}_*.csv")):
        m = re.search(r"_(\d+)\.csv$", p)
        if m:
            found.append((int(m.group(1)), p))
    return [(k, read(p)) for k, p in sorted(found)]


def rms_after(c, settle):
    e2 = [(x - rx) ** 2 + (y - ry) ** 2
          for t, x, y, rx, ry in zip(c["t_s"], c["x"], c["y"], c["ref_x"], c["ref_y"]) if t >= settle]
    return math.sqrt(sum(e2) / len(e2)) if e2 else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--settle", type=float, default=5.0)
    args = ap.parse_args()
    ilc = runs(args.dir, "ilc")
    if not ilc:
        sys.exit(f"{args.dir}: no ilc_KK.csv files")
    others = sorted({os.path.basename(p).rsplit("_", 1)[0]
                     for p in glob.glob(os.path.join(args.dir, "*_*.csv"))} - {"ilc"})
    compare = runs(args.dir, others[0]) if others else []
    first_k, first = ilc[0]
    last_k, last = ilc[-1]

    # Fig. 1: path tracking.
    fig, ax = plt.subplots(figsize=(7, 6))
    ax.plot(last["ref_x"], last["ref_y"], "k--", lw=1.2, label="prescribed path x_d")
    ax.plot(last["patient_x"], last["patient_y"], "g:", lw=1.2, label="patient (leads)")
    ax.plot(first["x"], first["y"], color="tab:orange", lw=1, label=f"robot, repetition {first_k}")
    ax.plot(last["x"], last["y"], "b-", lw=1.2, label=f"robot, repetition {last_k}")
    if compare:
        ax.plot(compare[-1][1]["x"], compare[-1][1]["y"], "r-.", lw=1,
                label=f"robot, {others[0]} controller")
    ax.plot(last["x"][0], last["y"][0], "bo", label="X(0)")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("Fig. 1 — path tracking (paper 001)")
    ax.axis("equal")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(args.dir, "fig1_path.png"), dpi=110)
    plt.close(fig)

    # Fig. 2: error convergence over repetitions.
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    shown = [r for i, r in enumerate(ilc) if i in (0, 1, 4, len(ilc) - 1)]
    for (col, name, unit), a in zip([("x", "x", "m"), ("y", "y", "m"), ("th", "θ", "rad")],
                                    [axes[0][0], axes[0][1], axes[1][0]]):
        for k, c in shown:
            err = [v - r for v, r in zip(c[col], c["ref_" + col])]
            a.plot(c["t_s"], err, lw=1, label=f"k = {k}")
        a.axhline(0, color="k", lw=0.5)
        a.set_xlabel("t (s)")
        a.set_ylabel(f"e₁ {name} ({unit})")
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    a = axes[1][1]
    ks = [k for k, _ in ilc]
    a.semilogy(ks, [rms_after(c, args.settle) for _, c in ilc], "bo-", label="ilc")
    if compare:
        a.semilogy([k for k, _ in compare], [rms_after(c, args.settle) for _, c in compare],
                   "rs--", label=others[0])
    a.set_xlabel("repetition k")
    a.set_ylabel(f"RMS |p − p_d| after {args.settle:g} s (m)")
    a.grid(True, which="both", alpha=0.3)
    a.legend(fontsize=8)
    fig.suptitle("Fig. 2 — tracking error over the repetitions")
    fig.tight_layout()
    fig.savefig(os.path.join(args.dir, "fig2_convergence.png"), dpi=110)
    plt.close(fig)

    # Fig. 3-5: decided velocity vs the patient's, per axis, last repetition.
    for number, (axis, name, unit) in zip((3, 4, 5), [("x", "x", "m/s"), ("y", "y", "m/s"),
                                                      ("th", "theta", "rad/s")]):
        fig, a = plt.subplots(figsize=(9, 4.5))
        t = last["t_s"]
        a.plot(t, last["patient_meas_v" + axis], color="0.75", lw=0.6, label="patient, IR (trunk)")
        a.plot(t, last["walk_v" + axis], "g-", lw=1.2, label="patient walking velocity (true)")
        a.plot(t, last["decided_v" + axis], "b-", lw=1, label="decided velocity V")
        a.plot(t, last["v" + axis], "m:", lw=1, label="robot velocity")
        if compare:
            a.plot(compare[-1][1]["t_s"], compare[-1][1]["v" + axis], "r-.", lw=0.8,
                   label=f"robot, {others[0]} controller")
        a.set_xlabel("t (s)")
        a.set_ylabel(f"{name} velocity ({unit})")
        a.set_title(f"Fig. {number} — decided velocity, {name} axis (repetition {last_k})")
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(args.dir, f"fig{number}_velocity_{name}.png"), dpi=110)
        plt.close(fig)
    print(f"plot_active: fig1_path.png … fig5_velocity_theta.png in {args.dir}")


if __name__ == "__main__":
    main()
