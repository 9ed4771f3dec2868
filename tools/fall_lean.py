#!/usr/bin/python3
"""Does the trunk's lean add to P for FALL_GUARD? (issue 21: "a high P, or a context source, or
the two together — the combination is yours to choose and to justify on validation";
docs/fall_predictor.md, "Issue 21").

    /usr/bin/python3 tools/fall_lean.py \\
        --members-from build/fall-train/member-seed1.pt,build/fall-train/member-seed2.pt,...

On the validation subjects, with the ensemble calibrated as the trainer does: FALL_GUARD by the
product rule on P alone, then on "P ≥ threshold, or P ≥ c and the tilt ≥ L" (the tilt the
predictor's tilt channel computes) over a grid of c and L, the best point of each by the same
rule (the largest mean lead at ≥ 99 % activity specificity). What SisFall can drive: P and the
lean (the walker's lag and speed gap need a walker).
"""
from __future__ import annotations

import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import train_fall  # noqa: E402
from fall import alarm, features, tiers  # noqa: E402
from fall.dataset import STEP_NS  # noqa: E402
from fall.report import fmt, labelled_steps, platt_fit  # noqa: E402


def main() -> int:
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    args = train_fall.parse_args(root)
    val, z = train_fall.validation_logits(args, "fall_lean")
    fit = platt_fit(*labelled_steps(val, z, args)[:2])
    probs = train_fall.probabilities(z, fit["scale"], fit["offset"])
    tilts = [features.features(t["x"][None], 50)[0][:, features.CHANNELS - 1] for t in val]
    points = train_fall.choose_points(val, probs, args)
    print(f"P alone: FALL_GUARD {points['guard']['threshold']:.2f} / "
          f"{points['guard']['debounce_s']:.2f} s: {fmt(points['guard']['metrics'])}")
    best = None
    for c in (0.3, 0.4, 0.5, 0.6, 0.7):
        for lean in (0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2):
            for t in tiers.thresholds(0.5):
                onsets = []
                for p, tilt in zip(probs, tilts):
                    high = alarm.first_onsets(p, t, 1)[0]
                    both = np.flatnonzero((p >= c) & (tilt >= lean))
                    both = int(both[0]) if len(both) else None
                    onsets.append(min((o for o in (high, both) if o is not None), default=None))
                m = tiers.score(val, onsets, STEP_NS)
                key = (m["lead_time_s"]["mean"], m["sensitivity"])
                if m["specificity"] >= tiers.GUARD_MIN_SPECIFICITY and m["tp"] and \
                        (best is None or key > best[0]):
                    best = (key, c, lean, t, m)
    _, c, lean, t, m = best
    print(f"P >= {t:.2f}, or P >= {c:.2f} and the tilt >= {lean:.1f} rad: {fmt(m)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
