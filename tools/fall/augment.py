"""Training-time augmentation (docs/fall_predictor.md, "Axes and placement"; issue 21's time
warp and rate amplitude): what a chest IMU on another person records of the same movement.
"""
from __future__ import annotations

import math

import numpy as np

from .dataset import MODEL_RATE_HZ, STEP_NS, labels_for, step_weights


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def augment(x: np.ndarray, rng: np.random.Generator, args) -> np.ndarray:
    """Training-time placement augmentation (docs/fall_predictor.md, "Placement"):

    * a random mounting rotation (yaw ±yaw_deg, tilt up to tilt_deg about a random horizontal
      axis) applied to acceleration and rate alike: a chest sensor sits at another angle than a
      belt buckle, and neither is mounted exactly;
    * the dynamic part of the acceleration (minus its 1 s moving average, ~gravity) scaled by
      U(acc_scale_min, acc_scale_max): on a rigid trunk the rate is the same everywhere but the
      tangential and centripetal acceleration grow with the distance from the hip (~1.3× at the
      chest), and the trunk is not rigid;
    * sensor noise and turn-on biases of a consumer MEMS IMU.
    """
    if rng.random() < args.clean_fraction:
        return x
    r = rotation(np.array([0.0, 0.0, 1.0]), math.radians(rng.uniform(-args.yaw_deg, args.yaw_deg)))
    phi = rng.uniform(0, 2 * math.pi)
    r = rotation(np.array([math.cos(phi), math.sin(phi), 0.0]),
                 math.radians(rng.uniform(0, args.tilt_deg))) @ r
    acc, gyr = x[:, 0:3], x[:, 3:6]
    k = min(MODEL_RATE_HZ, len(x))
    kernel = np.ones(k) / k
    slow = np.stack([np.convolve(acc[:, i], kernel, mode="same") /
                     np.convolve(np.ones(len(x)), kernel, mode="same") for i in range(3)], axis=1)
    acc = slow + rng.uniform(args.acc_scale_min, args.acc_scale_max) * (acc - slow)
    acc = acc @ r.T + rng.normal(0, 0.2, 3) + rng.normal(0, 0.05, acc.shape)
    if args.gyro_scale > 0:
        gyr = gyr * rng.uniform(1.0 - args.gyro_scale, 1.0 + args.gyro_scale)
    gyr = gyr @ r.T + rng.normal(0, 0.01, 3) + rng.normal(0, 0.01, gyr.shape)
    return np.concatenate([acc, gyr], axis=1)


def warped(trial: dict, s: int, e: int, rng: np.random.Generator, args):
    """The crop [s, e) played r ∈ U(1 − time_warp, 1 + time_warp) times as fast (issue 21): the
    same movement by a quicker or slower person. The recording around the crop is resampled
    linearly onto e − s steps, the rate scaled by r and the dynamic acceleration (minus its 1 s
    average) by r²; the labels and weights are those of the warped time line (the impact moves
    with it, the label window stays 1.5 s of the new time)."""
    n = e - s
    r = rng.uniform(1.0 - args.time_warp, 1.0 + args.time_warp)
    x0 = trial["x"]
    src = s + np.arange(n) * r
    if src[-1] > len(x0) - 1:  # keep the crop inside the recording
        src -= src[-1] - (len(x0) - 1)
    src = np.clip(src, 0, len(x0) - 1)
    lo = np.floor(src).astype(np.int64)
    hi = np.minimum(lo + 1, len(x0) - 1)
    f = (src - lo)[:, None]
    x = (1 - f) * x0[lo] + f * x0[hi]
    k = min(MODEL_RATE_HZ, n)
    kernel = np.ones(k) / k
    norm = np.convolve(np.ones(n), kernel, mode="same")
    slow = np.stack([np.convolve(x[:, c], kernel, mode="same") / norm for c in range(3)], axis=1)
    x = np.concatenate([slow + r * r * (x[:, 0:3] - slow), r * x[:, 3:6]], axis=1)
    pseudo = dict(trial)
    pseudo["x"] = x
    if trial["fall"]:
        # Step k decides at (k + 1) · 20 ms; the impact's step on the warped line, from the
        # first output step's source position.
        k_impact = (trial["impact_ns"] / STEP_NS - 1 - src[0]) / r
        pseudo["impact_ns"] = int(round((k_impact + 1) * STEP_NS))
    y = labels_for(pseudo, args)
    return x, y, step_weights(pseudo, y, args)
