#!/usr/bin/env python3
"""Independent cross-check of walkerd's mutual-information estimator (SPEC §5).

Generates Lorenz x (sigma=10, rho=28, beta=8/3, dt=0.01, RK4) with numpy, computes the delayed
mutual information I(x_n; x_{n+tau}) with its own histogram code (equal-width bins over each
series' full range, the documented walkerd bin rule), finds the first local minimum, and
compares the whole curve and tau with what `walkerctl psr --mi` reports on the same file.

Usage: /usr/bin/python3 tools/psr_mi_check.py --walkerctl build/bin/walkerctl
           [--config config/walkerd.toml] [--bins 16 32 64] [--n 10000] [--workdir DIR]
Exit 0 when every curve agrees to 1e-9 bits, tau agrees and lies in 0.16-0.18 time units.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile

import numpy as np


def lorenz_x(n, dt=0.01, transient=1000):
    def f(v):
        x, y, z = v
        return np.array([10.0 * (y - x), x * (28.0 - z) - y, x * y - 8.0 / 3.0 * z])

    v = np.array([1.0, 1.0, 1.0])
    out = np.empty(n)
    for i in range(n + transient):
        k1 = f(v)
        k2 = f(v + dt / 2 * k1)
        k3 = f(v + dt / 2 * k2)
        k4 = f(v + dt * k3)
        v = v + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if i >= transient:
            out[i - transient] = v[0]
    return out


def bin_index(v, bins):
    lo, hi = v.min(), v.max()
    width = (hi - lo) / bins
    return np.clip(np.floor((v - lo) / width).astype(np.int64), 0, bins - 1)


def entropy(counts):
    p = counts[counts > 0] / counts.sum()
    return -(p * np.log2(p)).sum()


def delayed_mi(x, y, max_delay, bins):
    bx, by = bin_index(x, bins), bin_index(y, bins)
    n = len(x)
    curve = []
    for tau in range(max_delay + 1):
        a, b = bx[: n - tau], by[tau:]
        joint = np.bincount(a * bins + b, minlength=bins * bins)
        curve.append(max(0.0, entropy(np.bincount(a, minlength=bins))
                         + entropy(np.bincount(b, minlength=bins)) - entropy(joint)))
    return np.array(curve)


def first_local_minimum(curve, half_window, min_drop):
    needed = min_drop * (curve.max() - curve.min())
    for t in range(1, len(curve) - half_window):
        lo = max(0, t - half_window)
        if (curve[t] < curve[t - 1] and curve[:t].max() - curve[t] >= needed
                and curve[t] <= curve[lo:t + half_window + 1].min()):
            return t
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--walkerctl", required=True)
    ap.add_argument("--config", default="config/walkerd.toml")
    ap.add_argument("--bins", type=int, nargs="+", default=[16, 32, 64])
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--workdir", default=None)
    args = ap.parse_args()
    work = args.workdir or tempfile.mkdtemp(prefix="psr_mi_check_")
    os.makedirs(work, exist_ok=True)
    x = lorenz_x(args.n)
    series = os.path.join(work, "lorenz.csv")
    with open(series, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_s", "x"])
        for i, v in enumerate(x):
            w.writerow([repr(i * 0.01), repr(float(v))])
    ok = True
    report = []
    for bins in args.bins:
        mi_file = os.path.join(work, f"mi_{bins}.csv")
        out = subprocess.run([args.walkerctl, "psr", "--csv", series, "--x", "x", "--y", "x",
                              "--rate", "100", "--config", args.config,
                              "--set", f"psr.mi_bins={bins}", "--mi", mi_file, "--json"],
                             capture_output=True, text=True)
        if out.returncode != 0:
            print(f"walkerctl failed ({out.returncode}): {out.stderr}", file=sys.stderr)
            return 1
        cpp = json.loads(out.stdout)
        with open(mi_file) as f:
            cpp_curve = np.array([float(r["mi_bits"]) for r in csv.DictReader(f)])
        py_curve = delayed_mi(x, x, len(cpp_curve) - 1, bins)
        diff = float(np.abs(py_curve - cpp_curve).max())
        tau_py = first_local_minimum(py_curve, 2, 0.1)
        tau_textbook = first_local_minimum(py_curve, 1, 0.0)
        row = {"bins": bins, "tau_cpp": cpp["tau_samples"], "k_cpp": cpp["k"], "tau_numpy": tau_py,
               "tau_numpy_textbook": tau_textbook, "max_abs_diff_bits": diff}
        report.append(row)
        good = (diff <= 1e-9 and tau_py == cpp["tau_samples"] and tau_py is not None
                and 16 <= tau_py <= 18)
        ok = ok and good
    print(json.dumps({"ok": ok, "n": args.n, "results": report}))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
