#!/usr/bin/python3
"""Checks that SisFall's gyroscope axes are the accelerometer's (docs/fall_predictor.md, "Axes").

    /usr/bin/python3 tools/fall/check_axes.py ../shared/data/sisfall SA01

Between two still instants (gravity alone on the accelerometer) 0.5–3 s apart with a posture
change of > 20°, integrating the rate under every signed axis permutation must carry the first
gravity direction onto the second for the right one. Prints the median angular error of the
best candidates; the identity (gyro x, y, z = acc x, y, z) should win by a wide margin.
"""
import itertools
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from fall import sisfall  # noqa: E402


def expm(w: np.ndarray) -> np.ndarray:
    th = np.linalg.norm(w)
    k = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    if th < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + np.sin(th) / th * k + (1 - np.cos(th)) / th ** 2 * (k @ k)


def main() -> int:
    data, subject = sys.argv[1], sys.argv[2]
    pieces = []
    for t in sisfall.iter_trials(data, subjects={subject}, report=lambda m: None):
        if t.activity not in ("D07", "D08", "D09", "D12", "D13", "D14", "D15", "D16"):
            continue
        # Sensor axes in g and rad/s (undo the body map: this checks the raw sensor frames).
        acc = t.counts[:, 0:3] * sisfall.ADXL345_G_PER_COUNT
        gyr = np.deg2rad(t.counts[:, 3:6] * sisfall.ITG3200_DPS_PER_COUNT)
        k = np.ones(41) / 41
        g = np.stack([np.convolve(acc[:, i], k, "same") for i in range(3)], 1)
        sd = np.sqrt(np.stack([np.convolve((acc[:, i] - g[:, i]) ** 2, k, "same")
                               for i in range(3)], 1).sum(1))
        still = np.nonzero((sd < 0.03) & (abs(np.linalg.norm(g, axis=1) - 1) < 0.05))[0]
        still = still[(still > 40) & (still < len(acc) - 40)]
        pieces.append((g, gyr, still))
    results = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product([1, -1], repeat=3):
            errs = []
            for g, gyr, still in pieces:
                w = gyr[:, perm] * np.array(signs)
                for i in still[::50]:
                    later = still[(still > i + 100) & (still < i + 600)]
                    if not len(later):
                        continue
                    j = later[0]
                    cos0 = g[i] @ g[j] / np.linalg.norm(g[i]) / np.linalg.norm(g[j])
                    if np.degrees(np.arccos(np.clip(cos0, -1, 1))) < 20:
                        continue
                    r = np.eye(3)
                    for s in range(i, j):
                        r = r @ expm(w[s] / sisfall.RATE_HZ)
                    p = r.T @ g[i]
                    c = p @ g[j] / np.linalg.norm(p) / np.linalg.norm(g[j])
                    errs.append(np.degrees(np.arccos(np.clip(c, -1, 1))))
            if errs:
                results.append((float(np.median(errs)), len(errs), perm, signs))
    results.sort()
    for err, n, perm, signs in results[:4]:
        axes = " ".join(("-" if s < 0 else "+") + "xyz"[p] for p, s in zip(perm, signs))
        print(f"gyro = ({axes}) of the accelerometer frame: median error {err:.1f} deg over {n} pairs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
