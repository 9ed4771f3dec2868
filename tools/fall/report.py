"""Scoring, calibration and the operating points on whole trials (the trainer's validation and
its report): the same rules as walkerctl eval-fall (tools/fall/alarm.py, tools/fall/tiers.py).
"""
from __future__ import annotations

import numpy as np

from . import alarm, calibration, tiers
from .dataset import IGNORE, MODEL_RATE_HZ, STEP_NS, labels_for


def outcomes_for(trials, probs, threshold, on_steps) -> list:
    res = []
    for t, p in zip(trials, probs):
        k = alarm.first_onsets(p, threshold, on_steps)[on_steps - 1]
        onset_ns = int((k + 1) * STEP_NS) if k is not None else None
        res.append(alarm.score_trial(t["fall"], onset_ns, t["impact_ns"]))
    return res


def metrics_for(trials, probs, threshold, on_steps) -> dict:
    falls = sum(t["fall"] for t in trials)
    return alarm.summarise(outcomes_for(trials, probs, threshold, on_steps), falls,
                           len(trials) - falls)


def per_type(trials, probs, threshold, on_steps) -> dict:
    rows: dict = {}
    for t, o in zip(trials, outcomes_for(trials, probs, threshold, on_steps)):
        r = rows.setdefault(t["activity"], {"trials": 0, "tp": 0, "fp": 0, "fn": 0, "tn": 0})
        r["trials"] += 1
        r[o.kind] += 1
    return dict(sorted(rows.items()))


def fmt(m: dict) -> str:
    lead = m["lead_time_s"]
    return (f"precision {100 * m['precision']:.1f} %, sensitivity {100 * m['sensitivity']:.1f} %, "
            f"specificity {100 * m['specificity']:.1f} %, F1 {m['f1']:.3f}, lead time mean "
            f"{lead['mean']:.3f} s (p10 {lead['p10']:.3f}, median {lead['median']:.3f}, min "
            f"{lead['min']:.3f}); TP {m['tp']} FP {m['fp']} FN {m['fn']} TN {m['tn']}")


def fmt_points(points: dict) -> str:
    out = []
    for tier in ("guard", "caution"):
        p = points[tier]
        out.append(f"{tier} " + ("none admissible" if p is None else
                                 f"{p['threshold']:.2f}/{p['debounce_s']:.2f} s: "
                                 f"{fmt(p['metrics'])}"))
    return "; ".join(out)


def labelled_steps(trials, values, args) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(values, labels, subjects) of every labelled step (ignored steps dropped), trial after
    trial."""
    vs, ys, subjects = [], [], []
    for t, v in zip(trials, values):
        y = labels_for(t, args)
        keep = y != IGNORE
        vs.append(v[keep])
        ys.append(y[keep])
        subjects.append(np.full(int(keep.sum()), t["subject"]))
    return np.concatenate(vs), np.concatenate(ys).astype(np.float64), np.concatenate(subjects)


def platt_fit(z: np.ndarray, y: np.ndarray) -> dict:
    """The Platt fit on these labelled steps (what the file ships) and its ECE there."""
    scale, offset = calibration.fit_platt(z, y)
    return {"scale": scale, "offset": offset,
            "ece": calibration.ece(1.0 / (1.0 + np.exp(-(scale * z + offset))), y)}


def calibration_report(trials, logits, args) -> dict:
    """platt_fit on all the validation subjects with the reliability diagram there, and the
    honest figure: each subject's steps calibrated by a fit on the other validation subjects
    only (leave one subject out), pooled. Once, for the chosen model; each validation epoch
    needs only platt_fit."""
    z, y, subjects = labelled_steps(trials, logits, args)
    fit = platt_fit(z, y)
    raw = 1.0 / (1.0 + np.exp(-z))
    cal = 1.0 / (1.0 + np.exp(-(fit["scale"] * z + fit["offset"])))
    crossed = np.empty_like(cal)
    for s in sorted(set(subjects)):
        a, b = calibration.fit_platt(z[subjects != s], y[subjects != s])
        crossed[subjects == s] = 1.0 / (1.0 + np.exp(-(a * z[subjects == s] + b)))
    return {**fit, "steps": len(z), "positive_steps": int(y.sum()),
            "ece_uncalibrated": calibration.ece(raw, y),
            "ece_leave_one_subject_out": calibration.ece(crossed, y),
            "reliability": calibration.reliability(cal, y),
            "reliability_uncalibrated": calibration.reliability(raw, y)}


def choose_points(trials, probs, args) -> dict:
    return tiers.tier_points(trials, probs, STEP_NS, MODEL_RATE_HZ, args.threshold_min,
                             args.max_debounce_steps)


def point_summary(p: dict | None) -> dict | None:
    return None if p is None else {"threshold": p["threshold"], "debounce_s": p["debounce_s"],
                                   "metrics": p["metrics"]}
