"""Input features of the fall network (issue 14), the Python twin of
include/walker/predict/fall_features.hpp: computed per model step, in float64, from the step's
body-frame average, with a state that starts afresh whenever the predictor does.

Feature set 1 (what model-file format 2 stores as `features = 1`), ten channels:

    0–2  acc x, y, z        m/s², body frame (x forward, y left, z up)
    3–5  rate x, y, z       rad/s
    6    |acc|              m/s²: the free fall and the impact, whatever the sensor's tilt
    7    |rate|             rad/s: how fast the trunk turns, about any axis
    8    jerk               m/s³: |acc_k − acc_{k−1}| · rate_hz (0 at the first step)
    9    tilt               rad: angle between body z and gravity, estimated as an exponential
                            average of acc with τ = TILT_TAU_S (starts at the first step's acc)

The LSTM could learn the norms and the difference itself; handing them over spares its 32
units, and the tilt needs a low-pass state the network would otherwise spend units on. Whether
it pays is measured, not assumed (docs/fall_predictor.md, "Training runs").
"""
from __future__ import annotations

import math

import numpy as np

FEATURE_SET = 1
RAW = 6
CHANNELS = 10
TILT_TAU_S = 0.25


def tilt_alpha(rate_hz: float) -> float:
    """The exponential average's gain per model step (the C++ computes the same expression)."""
    return 1.0 - math.exp(-1.0 / (TILT_TAU_S * rate_hz))


def features(x: np.ndarray, rate_hz: float) -> np.ndarray:
    """x: (T, 6) or (B, T, 6) float64 model-step averages from a fresh start → (…, T, 10)."""
    squeeze = x.ndim == 2
    if squeeze:
        x = x[None]
    acc, gyr = x[..., 0:3], x[..., 3:6]
    amag = np.sqrt((acc * acc).sum(axis=-1))
    wmag = np.sqrt((gyr * gyr).sum(axis=-1))
    d = np.zeros_like(acc)
    d[:, 1:] = acc[:, 1:] - acc[:, :-1]
    jerk = np.sqrt((d * d).sum(axis=-1)) * rate_hz
    alpha = tilt_alpha(rate_hz)
    g = np.empty_like(acc)
    if x.shape[1]:
        g[:, 0] = acc[:, 0]
    for k in range(1, x.shape[1]):  # sequential by nature; vectorised over the batch
        g[:, k] = g[:, k - 1] + alpha * (acc[:, k] - g[:, k - 1])
    tilt = np.arctan2(np.sqrt(g[..., 0] ** 2 + g[..., 1] ** 2), g[..., 2])
    out = np.concatenate([x, amag[..., None], wmag[..., None], jerk[..., None], tilt[..., None]],
                         axis=-1)
    return out[0] if squeeze else out
