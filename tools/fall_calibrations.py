#!/usr/bin/python3
"""Platt, temperature and isotonic calibration of an ensemble's mean log-odds, compared on the
validation subjects leaving one subject out (issue 21; docs/fall_predictor.md, "Calibration"):

    /usr/bin/python3 tools/fall_calibrations.py \\
        --members-from build/fall-train/member-seed1.pt,build/fall-train/member-seed2.pt,...

(the member files `make train` leaves in build/fall-train/). Each calibration is fitted on four
validation subjects' labelled steps and applied to the fifth; the pooled held-out steps give the
ECE and the middle bins of the reliability diagram.
"""
from __future__ import annotations

import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import train_fall  # noqa: E402
from fall import calibration  # noqa: E402
from fall.report import labelled_steps  # noqa: E402


def isotonic_fit(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pool adjacent violators: (right edges, values) of the non-decreasing step function."""
    order = np.argsort(x, kind="stable")
    values, weights, right = [], [], []
    for xi, yi in zip(x[order], y[order]):
        values.append(float(yi))
        weights.append(1.0)
        right.append(float(xi))
        while len(values) > 1 and values[-2] >= values[-1]:
            w = weights[-2] + weights[-1]
            values[-2:] = [(values[-2] * weights[-2] + values[-1] * weights[-1]) / w]
            weights[-2:] = [w]
            right[-2:] = [right[-1]]
    return np.array(right), np.array(values)


def isotonic_apply(model, x: np.ndarray) -> np.ndarray:
    right, values = model
    return values[np.clip(np.searchsorted(right, x, side="left"), 0, len(values) - 1)]


def temperature_fit(z: np.ndarray, y: np.ndarray) -> float:
    """The temperature T of σ(z / T) with the least log-loss (a grid: one parameter)."""
    best = None
    for t in np.exp(np.linspace(-3, 3, 601)):
        p = np.clip(1 / (1 + np.exp(-z / t)), 1e-12, 1 - 1e-12)
        loss = -(y * np.log(p) + (1 - y) * np.log(1 - p)).mean()
        if best is None or loss < best[0]:
            best = (loss, t)
    return best[1]


def held_out(kind: str, z: np.ndarray, y: np.ndarray, subjects: np.ndarray) -> np.ndarray:
    out = np.empty_like(z)
    for s in sorted(set(subjects)):
        fit, use = subjects != s, subjects == s
        if kind == "platt":
            a, b = calibration.fit_platt(z[fit], y[fit])
            out[use] = 1 / (1 + np.exp(-(a * z[use] + b)))
        elif kind == "temperature":
            out[use] = 1 / (1 + np.exp(-z[use] / temperature_fit(z[fit], y[fit])))
        else:
            out[use] = isotonic_apply(isotonic_fit(z[fit], y[fit]), z[use])
    return out


def main() -> int:
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    args = train_fall.parse_args(root)
    val, z = train_fall.validation_logits(args, "fall_calibrations")
    z, y, subjects = labelled_steps(val, z, args)
    print("| calibration | ECE, leave one subject out | middle bins, mean P → fraction positive |")
    print("|---|---|---|")
    for kind in ("platt", "temperature", "isotonic"):
        p = held_out(kind, z, y, subjects)
        middle = [r for r in calibration.reliability(p, y) if r["steps"] and 0.3 <= r["lo"] < 0.7]
        bins = ", ".join(f"{r['mean_p']:.2f} → {r['positive']:.2f}" for r in middle)
        print(f"| {kind} | {calibration.ece(p, y):.4f} | {bins} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
