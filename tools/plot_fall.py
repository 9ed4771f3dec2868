#!/usr/bin/env python3
"""Paper 000 Fig. 11-12 and the relative displacement, from one Monte-Carlo run of
`walkerctl scenario incoordination|recorded --plot DIR` (the product's controller and, with
--baseline, the same run under the baseline controller).

  fig11_paths.png         paths: the prescription, the baseline robot, the PSR-MPC robot and
                          the patient (both runs), with the alarm instant
  fig12_velocity.png      x-velocity of both robots and of the patient (IR and walking), the alarm
  displacement.png        |patient - support point| of both runs against the support radius

Usage: /usr/bin/python3 tools/plot_fall.py DIR --main MAIN.csv [--baseline BASE.csv]
       [--support-radius 0.25] [--window 10]
Each CSV is the daemon's telemetry (docs/telemetry.md) with the simulator's truth beside it
(MAIN.truth.csv); the figures use the truth for the robot and the patient, the telemetry for
the mode, the alarm and the IR measurement.
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from telemetry_csv import read_columns as read  # noqa: E402

FALL_GUARD = 2
PHASE_FALLING = 1


def truth_path(csv):
    stem = csv[:-4] if csv.endswith(".csv") else csv
    return stem + ".truth.csv"


def first(ts, values, predicate):
    for t, v in zip(ts, values):
        if predicate(v):
            return t
    return None


def load(csv):
    tel = read(csv)
    tru = read(truth_path(csv))
    return {
        "tel": tel,
        "tru": tru,
        "alarm": first(tel["t_s"], tel["fall_alarm"], lambda v: v != 0),
        "guard": first(tel["t_s"], tel["mode"], lambda v: int(v) == FALL_GUARD),
        "fall": first(tru["t_s"], tru["patient_phase"], lambda v: int(v) >= PHASE_FALLING),
    }


def window(run, ts, centre, half):
    if centre is None:
        return list(range(len(ts)))
    return [i for i, t in enumerate(ts) if centre - half <= t <= centre + half]


def pick(seq, idx):
    return [seq[i] for i in idx]


def mark(ax, run, label_prefix, colour):
    if run["alarm"] is not None:
        ax.axvline(run["alarm"], color=colour, ls="--", lw=1, label=f"{label_prefix} alarm")
    if run["fall"] is not None:
        ax.axvline(run["fall"], color=colour, ls=":", lw=1, label=f"{label_prefix} loss of balance")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--main", required=True)
    ap.add_argument("--baseline")
    ap.add_argument("--support-radius", type=float, default=0.25)
    ap.add_argument("--window", type=float, default=10.0, help="seconds each side of the alarm")
    a = ap.parse_args()
    m = load(a.main)
    b = load(a.baseline) if a.baseline else None
    centre = m["alarm"] if m["alarm"] is not None else (b["fall"] if b else None)
    name_m = os.path.splitext(os.path.basename(a.main))[0]
    name_b = os.path.splitext(os.path.basename(a.baseline))[0] if b else None

    # Fig. 11: paths.
    fig, ax = plt.subplots(figsize=(7, 6))
    ref = b["tel"] if b else m["tel"]
    ax.plot(ref["ref_x"], ref["ref_y"], color="0.6", lw=1, label="prescription")
    for run, name, colour in ((b, name_b, "tab:red"), (m, name_m, "tab:blue")):
        if run is None:
            continue
        tr = run["tru"]
        idx = window(run, tr["t_s"], centre, a.window)
        ax.plot(pick(tr["x"], idx), pick(tr["y"], idx), color=colour, lw=1.5, label=f"robot, {name}")
        ax.plot(pick(tr["patient_x"], idx), pick(tr["patient_y"], idx), color=colour, lw=0.8,
                ls="--", label=f"patient, {name}")
    if m["alarm"] is not None:
        tr = m["tru"]
        k = min(range(len(tr["t_s"])), key=lambda i: abs(tr["t_s"][i] - m["alarm"]))
        ax.plot([tr["x"][k]], [tr["y"][k]], "k*", ms=12, label=f"alarm {m['alarm']:.2f} s")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("Paper 000 Fig. 11: paths around the predicted fall")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(a.dir, "fig11_paths.png"), dpi=120)
    plt.close(fig)

    # Fig. 12: x-velocity.
    fig, ax = plt.subplots(figsize=(9, 4))
    tr = m["tru"]
    idx = window(m, tr["t_s"], centre, a.window)
    tel = m["tel"]
    ax.plot(pick(tel["t_s"], idx), pick(tel["patient_meas_vx"], idx), color="0.7", lw=0.6,
            label="patient, IR")
    ax.plot(pick(tr["t_s"], idx), pick(tr["walk_vx"], idx), color="k", lw=1,
            label="patient, walking (truth)")
    ax.plot(pick(tr["t_s"], idx), pick(tr["vx"], idx), color="tab:blue", lw=1.5,
            label=f"robot, {name_m}")
    if b:
        trb = b["tru"]
        idb = window(b, trb["t_s"], centre, a.window)
        ax.plot(pick(trb["t_s"], idb), pick(trb["vx"], idb), color="tab:red", lw=1.5,
                label=f"robot, {name_b}")
    mark(ax, m, name_m, "tab:blue")
    if b:
        mark(ax, b, name_b, "tab:red")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("vx (m/s)")
    ax.set_title("Paper 000 Fig. 12: x-velocity of the robots and the patient")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(os.path.join(a.dir, "fig12_velocity.png"), dpi=120)
    plt.close(fig)

    # Relative displacement against the support radius.
    fig, ax = plt.subplots(figsize=(9, 4))
    for run, name, colour in ((b, name_b, "tab:red"), (m, name_m, "tab:blue")):
        if run is None:
            continue
        tr = run["tru"]
        idx = window(run, tr["t_s"], centre, a.window)
        ax.plot(pick(tr["t_s"], idx), pick(tr["displacement_m"], idx), color=colour, lw=1.2,
                label=name)
        mark(ax, run, name, colour)
    ax.axhline(a.support_radius, color="k", lw=1, label="support radius")
    ax.set_ylim(0, max(0.6, 1.5 * a.support_radius))
    ax.set_xlabel("t (s)")
    ax.set_ylabel("|patient - support point| (m)")
    ax.set_title("Relative human-robot displacement")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(a.dir, "displacement.png"), dpi=120)
    plt.close(fig)
    print(f"plot_fall: {a.dir}/fig11_paths.png, fig12_velocity.png, displacement.png")


if __name__ == "__main__":
    main()
