#!/usr/bin/env python3
"""Plot a walkerd telemetry CSV: path (reference vs robot vs patient), per-axis velocities,
human-robot displacement with the support radius, and the fall probability when present.

Usage: /usr/bin/python3 tools/plot_run.py RUN.csv -o RUN.png [--support-radius 0.25]
(Debian's python3-matplotlib; the columns are documented in docs/telemetry.md.)
"""
import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from telemetry_csv import read_columns as read  # noqa: E402

MODE_NAMES = {0: "IDLE", 1: "TRACK", 2: "FALL_GUARD", 3: "ACTIVE", 4: "SAFE_STOP"}
PHASE_FALLING = 1


def first_time(cols, key, predicate):
    for t, v in zip(cols["t_s"], cols[key]):
        if predicate(v):
            return t
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--support-radius", type=float, default=0.25)
    args = ap.parse_args()
    c = read(args.csv)
    t = c["t_s"]
    fall_t = first_time(c, "patient_phase", lambda v: v >= PHASE_FALLING)
    guard_t = first_time(c, "mode", lambda v: int(v) == 2)

    fig = plt.figure(figsize=(13, 9))
    ax = fig.add_subplot(2, 2, 1)
    ax.plot(c["ref_x"], c["ref_y"], "k--", lw=1, label="prescribed path")
    ax.plot(c["x"], c["y"], "b-", lw=1.2, label="robot")
    ax.plot(c["patient_x"], c["patient_y"], "g:", lw=1.2, label="patient")
    if fall_t is not None:
        i = t.index(fall_t)
        ax.plot(c["patient_x"][i], c["patient_y"][i], "r*", ms=14, label=f"fall at {fall_t:.1f} s")
    if guard_t is not None:
        i = t.index(guard_t)
        ax.plot(c["x"][i], c["y"][i], "m*", ms=14, label=f"fall predicted {guard_t:.1f} s")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best", fontsize=8)
    ax.set_title("Path tracking (paper 000 Fig. 11)")

    for k, (axis, unit) in enumerate([("x", "m/s"), ("y", "m/s"), ("th", "rad/s")]):
        ax = fig.add_subplot(4, 2, 2 * (k + 1)) if k < 3 else None
        ax.plot(t, c[f"ref_v{axis}"], "k--", lw=1, label="prescribed")
        ax.plot(t, c[f"v{axis}"], "b-", lw=1, label="robot")
        ax.plot(t, c[f"patient_v{axis}"], "g-", lw=0.6, alpha=0.7, label="patient")
        ax.set_ylabel(f"v{axis} ({unit})")
        if fall_t is not None:
            ax.axvline(fall_t, color="r", lw=0.8)
        if guard_t is not None:
            ax.axvline(guard_t, color="m", lw=0.8)
        if k == 0:
            ax.legend(loc="upper right", fontsize=7, ncol=3)
            ax.set_title("Per-axis velocity (paper 000 Fig. 12)")

    ax = fig.add_subplot(4, 2, 8)
    ax.plot(t, c["displacement_m"], "g-", lw=1, label="|patient - support point|")
    ax.axhline(args.support_radius, color="r", ls="--", lw=0.8, label="support radius")
    if any(v > 0 for v in c["fall_probability"]):
        ax2 = ax.twinx()
        ax2.plot(t, c["fall_probability"], "m-", lw=0.8, label="P(fall)")
        ax2.set_ylim(0, 1.05)
        ax2.set_ylabel("P(fall)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("displacement (m)")
    ax.legend(loc="upper left", fontsize=7)

    # The lower-left quadrant: wheel forces.
    ax = fig.add_subplot(2, 2, 3)
    for i in range(1, 5):
        ax.plot(t, c[f"f{i}"], lw=0.8, label=f"f{i}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("wheel force (N)")
    ax.legend(loc="upper right", fontsize=7, ncol=4)
    ax.set_title("Applied wheel forces")

    fig.tight_layout()
    fig.savefig(args.output, dpi=110)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
