"""Test vectors for the C++ predictor (tests/predict/test_fall_vectors.cpp): input sequences at
an IMU rate and PyTorch's P(fall) after every model step.

The inputs are synthetic (SisFall data is never committed): standing, walking with a 1.9 Hz gait,
a forward fall (the trunk pitches 80° in 0.8 s, an impact spike, lying), rotations and noise, and
a burst of large values that saturates the gates. They are written as decimal text and read back
before PyTorch runs, so both sides start from the same doubles. Format (one file per sequence):

    # comment lines
    rate_hz R
    samples N
    N lines: ax ay az gx gy gz      (body frame, m/s² and rad/s; sample i at t = i / R)
    steps M
    M lines: P                      (after model step k, k = 0 … M − 1)
"""
from __future__ import annotations

import math
import os

import numpy as np
import torch

from . import features, sisfall

G = 9.80665


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def walk_and_fall(rate: int, rng: np.random.Generator) -> np.ndarray:
    n = 12 * rate
    t = np.arange(n) / rate
    x = np.zeros((n, 6))
    gait = 2 * math.pi * 1.9 * t
    walking = (t > 2.0) & (t < 7.5)
    for i in range(n):
        pitch = 0.0
        if t[i] >= 7.5:
            pitch = min(1.4, 1.4 * (t[i] - 7.5) / 0.8)  # forward: the body x axis tips down
        acc_world = np.array([0.0, 0.0, G])
        if walking[i]:
            acc_world += [1.2 * math.sin(gait[i]), 0.6 * math.sin(gait[i] / 2), 2.0 * math.cos(gait[i])]
        if 8.3 <= t[i] < 8.36:
            acc_world += [20.0, 3.0, 35.0]  # the impact
        x[i, 0:3] = _rot_y(pitch).T @ acc_world
        rate_pitch = 1.4 / 0.8 if 7.5 <= t[i] < 8.3 else 0.0
        x[i, 3:6] = [0.2 * math.sin(gait[i]) * walking[i], rate_pitch, 0.3 * math.cos(gait[i]) * walking[i]]
    return x + rng.normal(0, [0.05, 0.05, 0.05, 0.01, 0.01, 0.01], x.shape)


def rotations(rate: int, rng: np.random.Generator) -> np.ndarray:
    n = 8 * rate
    t = np.arange(n) / rate
    x = np.zeros((n, 6))
    for i in range(n):
        roll, pitch = 0.8 * math.sin(0.7 * t[i]), 0.5 * math.sin(1.3 * t[i] + 1)
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        x[i, 0:3] = G * np.array([-sp, cp * sr, cp * cr])
        x[i, 3:6] = [0.56 * math.cos(0.7 * t[i]), 0.65 * math.cos(1.3 * t[i] + 1), 0.1]
    return x + rng.normal(0, [0.3, 0.3, 0.3, 0.05, 0.05, 0.05], x.shape)


def extreme(rate: int, rng: np.random.Generator) -> np.ndarray:
    n = 4 * rate
    x = rng.normal(0, [60, 60, 60, 15, 15, 15], (n, 6))
    return np.clip(x, [-156, -156, -156, -34, -34, -34], [156, 156, 156, 34, 34, 34])


SEQUENCES = [("walk_fall_200hz", walk_and_fall, 200), ("rotations_400hz", rotations, 400),
             ("extreme_200hz", extreme, 200)]


def _text(x: np.ndarray) -> list[str]:
    return [" ".join(f"{v:.6f}" for v in row) for row in x]


def write_all(out_dir: str, net, mean, std, model_rate: int, seed: int) -> list[str]:
    os.makedirs(out_dir, exist_ok=True)
    rng = np.random.default_rng(seed + 1000)
    written = []
    net.eval()
    for name, make, rate in SEQUENCES:
        lines = _text(make(rate, rng))
        x = np.array([[float(v) for v in ln.split()] for ln in lines])  # what C++ will read
        steps = features.features(sisfall.block_average(x, rate // model_rate),
                                  model_rate)
        xn = ((steps - mean) / std).astype(np.float32)
        with torch.no_grad():
            p = net.probability(torch.from_numpy(xn).unsqueeze(0))[0].double().numpy()
        path = os.path.join(out_dir, f"{name}.txt")
        with open(path, "w") as f:
            f.write(f"# walkerd fall-model test vector: {name} (synthetic, tools/fall/vectors.py)\n")
            f.write("# P(fall) by PyTorch from config/fall_model.bin's weights after each step\n")
            f.write(f"rate_hz {rate}\nsamples {len(lines)}\n")
            f.write("\n".join(lines) + "\n")
            f.write(f"steps {len(p)}\n")
            f.write("\n".join(f"{v:.9g}" for v in p) + "\n")
        written.append(path)
    return written
