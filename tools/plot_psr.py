#!/usr/bin/env python3
"""Paper 000 Fig. 8-10 from a simulator run: measured vs PSR-predicted patient velocity per axis.

Runs `walkerctl psr` walk-forward on the three axis pairs of a telemetry CSV (world-frame IMU
rate imu_wx/imu_wy/imu_wz with the IR velocity patient_meas_vx/vy/vth) and draws, per axis,
the measured velocity and the forecast made `--horizon` seconds earlier for that instant (the
MPC's reference at the end of its window), with the RMSE of PSR and of persistence.

Usage: /usr/bin/python3 tools/plot_psr.py RUN.csv -o psr.png [--walkerctl build/bin/walkerctl]
           [--config config/walkerd.toml] [--horizon 0.3] [--rate 100] [--from 0] [--to inf]
(Debian's python3-matplotlib; telemetry columns in docs/telemetry.md.)
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from telemetry_csv import read_columns as read  # noqa: E402

AXES = [("imu_wx", "patient_meas_vx", "x velocity (m/s)", "Fig. 8: x axis"),
        ("imu_wy", "patient_meas_vy", "y velocity (m/s)", "Fig. 9: y axis"),
        ("imu_wz", "patient_meas_vth", "rotation rate (rad/s)", "Fig. 10: rotation")]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--walkerctl", default="build/bin/walkerctl")
    ap.add_argument("--config", default="config/walkerd.toml")
    ap.add_argument("--horizon", type=float, default=0.3)
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--from", dest="t0", type=float, default=0.0)
    ap.add_argument("--to", dest="t1", type=float, default=math.inf)
    args = ap.parse_args()

    fig, panels = plt.subplots(3, 1, figsize=(12, 10), sharex=True)
    with tempfile.TemporaryDirectory() as work:
        for panel, (x, y, label, title) in zip(panels, AXES):
            pred = os.path.join(work, f"{y}.csv")
            out = subprocess.run([args.walkerctl, "psr", "--csv", args.csv, "--x", x, "--y", y,
                                  "--rate", str(args.rate), "--horizon", str(args.horizon),
                                  "--config", args.config, "--predictions", pred, "--json"],
                                 capture_output=True, text=True)
            if out.returncode != 0:
                sys.exit(f"walkerctl psr failed for {y}: {out.stderr.strip()}")
            result = json.loads(out.stdout)
            rmse = result["horizons"][-1]["rmse"]
            p = read(pred)
            column = [k for k in p if k.startswith("psr_")][-1]
            keep = [i for i, t in enumerate(p["t_s"]) if args.t0 <= t <= args.t1]
            t = [p["t_s"][i] for i in keep]
            panel.plot(t, [p["y"][i] for i in keep], "k-", lw=0.9, label="measured (IR)")
            panel.plot(t, [p[column][i] for i in keep], "r-", lw=0.9,
                       label=f"PSR, predicted {result['horizons'][-1]['h_s']:.2f} s ahead")
            panel.set_ylabel(label)
            panel.set_title(f"{title} - tau = {result['tau_samples']} samples, k = {result['k']};"
                            f" RMSE PSR {rmse['psr']:.4f}, persistence {rmse['persistence']:.4f}")
            panel.grid(alpha=0.3)
            panel.legend(loc="upper right", fontsize=8)
    panels[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(args.output, dpi=110)
    print(f"plot_psr: wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
