"""Alarm logic and per-trial scoring, the Python twin of include/walker/predict/fall_alarm.hpp
and fall_metrics.hpp: the threshold and debounce are chosen here on validation data with exactly
the rules `walkerctl eval-fall` applies to the same probabilities.

Alarm (per model step): P ≥ threshold for `on_steps` consecutive steps raises it (its onset is
the step that completes the count); P < release_threshold for `off_steps` consecutive steps
clears it (hysteresis). on_steps = 1 + round(debounce_s · rate), off_steps = 1 + round(release_s
· rate).

Scoring (issue 4): impact = |acc| peak of a fall trial. A fall trial whose first alarm starts
within the 3 s before impact is a true positive (lead time = impact − that onset); a first alarm
earlier than that fired during normal activity: a false positive; no alarm before impact: a
false negative. Any alarm in an ADL trial: a false positive, else a true negative.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

WINDOW_NS = 3_000_000_000


def steps_for(seconds: float, rate_hz: float) -> int:
    # The C++ side: 1 + llround(seconds * rate) (round half away from zero); the same here.
    return 1 + int(math.floor(seconds * rate_hz + 0.5))


def alarm_onsets(p: np.ndarray, threshold: float, on_steps: int, release: float,
                 off_steps: int) -> list[int]:
    """Step indices where an alarm episode starts."""
    onsets = []
    active = False
    run = 0
    for i, v in enumerate(p):
        if not active:
            run = run + 1 if v >= threshold else 0
            if run >= on_steps:
                active, run = True, 0
                onsets.append(i)
        else:
            run = run + 1 if v < release else 0
            if run >= off_steps:
                active, run = False, 0
    return onsets


def first_onsets(p: np.ndarray, threshold: float, count: int) -> list[int | None]:
    """The first onset (what scoring needs) for on_steps = 1 … count, from one vectorised
    run-length pass: onset = the first step where P has been ≥ threshold for on_steps steps."""
    above = p >= threshold
    c = np.cumsum(above)
    run = c - np.maximum.accumulate(np.where(~above, c, 0))
    best = np.maximum.accumulate(run)  # longest run so far; first reaching n is the onset
    idx = np.searchsorted(best, np.arange(1, count + 1), side="left")
    return [int(i) if i < len(p) else None for i in idx]


PERCENTILES = (10, 25, 50, 75, 90)


def percentile(sorted_values: list[float], q: int) -> float:
    """Linear interpolation between order statistics (numpy's default), written as the C++
    util::quantile computes it, (1 − f)·a + f·b at position (n − 1) · q / 100."""
    if not sorted_values:
        return 0.0
    pos = (len(sorted_values) - 1) * (q / 100)
    lo = int(math.floor(pos))
    hi = min(lo + 1, len(sorted_values) - 1)
    f = pos - lo
    return float((1.0 - f) * sorted_values[lo] + f * sorted_values[hi])


@dataclasses.dataclass
class Outcome:
    kind: str  # "tp" | "fp" | "fn" | "tn"
    lead_s: float | None = None


def score_trial(is_fall: bool, first_onset_ns: int | None, impact_ns: int | None) -> Outcome:
    """Times in integer nanoseconds from the start of the trial file, as in the C++ scoring, so
    that a tie at exactly 3 s is decided the same way on both sides."""
    if not is_fall:
        return Outcome("fp" if first_onset_ns is not None else "tn")
    if first_onset_ns is None or first_onset_ns >= impact_ns:
        return Outcome("fn")
    if first_onset_ns < impact_ns - WINDOW_NS:
        return Outcome("fp")
    return Outcome("tp", (impact_ns - first_onset_ns) * 1e-9)


def summarise(outcomes: list[Outcome], n_falls: int, n_adls: int) -> dict:
    """Totals as eval-fall prints them. sensitivity = TP / fall trials (a fall whose first alarm
    came too early was not predicted), specificity = TN / ADL trials."""
    tp = sum(o.kind == "tp" for o in outcomes)
    fp = sum(o.kind == "fp" for o in outcomes)
    fn = sum(o.kind == "fn" for o in outcomes)
    tn = sum(o.kind == "tn" for o in outcomes)
    precision = tp / (tp + fp) if tp + fp else 0.0
    sensitivity = tp / n_falls if n_falls else 0.0
    specificity = tn / n_adls if n_adls else 0.0
    f1 = 2 * precision * sensitivity / (precision + sensitivity) if precision + sensitivity else 0.0
    leads = sorted(o.lead_s for o in outcomes if o.kind == "tp")
    lead = {"mean": float(np.mean(leads)) if leads else 0.0,
            "median": float(np.median(leads)) if leads else 0.0,
            "min": float(leads[0]) if leads else 0.0}
    for q in PERCENTILES:
        lead[f"p{q}"] = percentile(leads, q)
    return {"trials": len(outcomes), "falls": n_falls, "adls": n_adls, "tp": tp, "fp": fp,
            "fn": fn, "tn": tn, "precision": precision, "sensitivity": sensitivity,
            "specificity": specificity, "f1": f1, "lead_time_s": lead}
