"""Calibration of the fall probability (issue 14): P should mean what it says, so that the
supervisor's thresholds are probabilities and not arbitrary scores.

What P means: the probability that the impact of a fall comes within the label window
(`pre_s`, tools/train_fall.py) of this model step. It is scored on every labelled step of the
validation subjects (the grey zones before the window and after impact carry no label).

Platt scaling: P = σ(scale · z + offset) on the network's log-odds z = z₁ − z₀, fitted by
Newton's method on the mean log-loss (two parameters, float64, deterministic). It is monotone,
so it changes no alarm decision, only what the numbers mean; it is folded into the output layer
(fold()), so the C++ network computes the calibrated P with no extra step.

ECE: expected calibration error over equal-width bins, Σ_b (n_b / n) · |mean P_b − positive
fraction_b| (Guo et al. 2017).
"""
from __future__ import annotations

import numpy as np
import torch

BINS = 15


def fit_platt(z: np.ndarray, y: np.ndarray, iterations: int = 50) -> tuple[float, float]:
    """(scale, offset) minimising the mean log-loss of σ(scale · z + offset) against y ∈ {0, 1}."""
    z = np.asarray(z, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    a, b = 1.0, 0.0
    for _ in range(iterations):
        p = 1.0 / (1.0 + np.exp(-(a * z + b)))
        r = p - y
        w = np.maximum(p * (1.0 - p), 1e-12)
        grad = np.array([(r * z).mean(), r.mean()])
        hess = np.array([[(w * z * z).mean(), (w * z).mean()], [(w * z).mean(), w.mean()]])
        hess += 1e-9 * np.eye(2)
        step = np.linalg.solve(hess, grad)
        a, b = a - step[0], b - step[1]
        if abs(step[0]) < 1e-10 and abs(step[1]) < 1e-10:
            break
    return float(a), float(b)


def reliability(p: np.ndarray, y: np.ndarray, bins: int = BINS) -> list[dict]:
    """Per equal-width bin of P: steps, mean P, fraction positive (the reliability diagram)."""
    p = np.asarray(p, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    idx = np.minimum((p * bins).astype(np.int64), bins - 1)
    rows = []
    for b in range(bins):
        m = idx == b
        n = int(m.sum())
        rows.append({"lo": b / bins, "hi": (b + 1) / bins, "steps": n,
                     "mean_p": float(p[m].mean()) if n else None,
                     "positive": float(y[m].mean()) if n else None})
    return rows


def ece(p: np.ndarray, y: np.ndarray, bins: int = BINS) -> float:
    n = len(p)
    return float(sum(r["steps"] / n * abs(r["mean_p"] - r["positive"])
                     for r in reliability(p, y, bins) if r["steps"]))


def fold(net, scale: float, offset: float) -> None:
    """Makes the network's softmax output σ(scale · z + offset): with two classes only
    z₁ − z₀ matters, so class 0's row becomes 0 and class 1's carries the calibrated log-odds."""
    with torch.no_grad():
        w = net.fc.weight.double()
        b = net.fc.bias.double()
        w1 = scale * (w[1] - w[0])
        b1 = scale * (b[1] - b[0]) + offset
        net.fc.weight.copy_(torch.stack([torch.zeros_like(w1), w1]).to(net.fc.weight.dtype))
        net.fc.bias.copy_(torch.stack([torch.zeros_like(b1), b1]).to(net.fc.bias.dtype))


def fold_ensemble(members, scale: float, offset: float) -> None:
    """The calibration σ(scale · mean_m z_m + offset) folded into M members: each carries
    (scale/M) · z_m + offset/M, so that their sum is the calibrated log-odds
    (include/walker/predict/fall_ensemble.hpp). One member: fold()."""
    n = len(members)
    for m in members:
        fold(m, scale / n, offset / n)
