"""The two tiers' operating points by the product rule (issue 21), chosen on validation:

* FALL_GUARD (FALL_PREDICTED): of every (threshold, debounce) of the grid whose daily-activity
  specificity is ≥ 99 %, the one with the largest mean lead — the walker ends a session for
  nothing in at most one activity in a hundred, and within that, warns as early as it can;
* CAUTION: the same at specificity ≥ 95 %, scored as the daemon's tier is (include/walker/
  control/risk_tier.hpp): a trial's CAUTION onset is its first step at CAUTION *or higher*, i.e.
  the earlier of the caution alarm's and FALL_GUARD's onsets; its threshold lies below
  FALL_GUARD's.

Ties (equal mean lead) go to the higher sensitivity, then to the higher threshold. The epoch is
chosen by the shortfall of these two points against the issue's targets (tier_shortfall).

The grid is the trade-off curve: thresholds 0.05 … 0.99 by 0.01 (as float32, the value the model
file stores and the C++ compares) × debounce 0 … max_debounce_steps model steps.
"""
from __future__ import annotations

import numpy as np

from . import alarm

GUARD_MIN_SPECIFICITY = 0.99
CAUTION_MIN_SPECIFICITY = 0.95
# Issue 21's acceptance targets on the validation subjects (rates as fractions, leads in s).
TARGETS = {"guard": {"precision": 0.985, "sensitivity": 0.95, "lead": 0.40},
           "caution": {"sensitivity": 0.98, "lead": 0.60}}
NO_POINT = 10.0  # the shortfall of a tier with no admissible point


def thresholds(threshold_min: float) -> list[float]:
    return [float(np.float32(t)) for t in np.round(np.arange(threshold_min, 0.9901, 0.01), 2)]


def first_onsets_grid(probs, threshold_min: float, max_debounce_steps: int) -> dict:
    """{threshold: [per trial: [first onset step for on_steps 1 … max + 1]]}: one run-length
    pass per trial and threshold."""
    count = max_debounce_steps + 1
    return {t: [alarm.first_onsets(p, t, count) for p in probs] for t in thresholds(threshold_min)}


def score(trials, onsets, step_ns: int) -> dict:
    """Totals of one alarm given each trial's first onset step (None: none)."""
    falls = sum(t["fall"] for t in trials)
    outs = [alarm.score_trial(t["fall"], None if o is None else (o + 1) * step_ns, t["impact_ns"])
            for t, o in zip(trials, onsets)]
    return alarm.summarise(outs, falls, len(trials) - falls)


def grid(trials, onsets_by_threshold: dict, step_ns: int, rate_hz: float) -> list[dict]:
    """Every (threshold, debounce) with its metrics: the trade-off curve of one alarm."""
    out = []
    for t, per_trial in onsets_by_threshold.items():
        for d in range(len(per_trial[0]) if per_trial else 0):
            out.append({"threshold": t, "debounce_s": d / rate_hz,
                        "metrics": score(trials, [o[d] for o in per_trial], step_ns)})
    return out


def _best(points: list[dict], min_spec: float) -> dict | None:
    ok = [g for g in points if g["metrics"]["specificity"] >= min_spec and g["metrics"]["tp"] > 0]
    if not ok:
        return None
    return max(ok, key=lambda g: (round(g["metrics"]["lead_time_s"]["mean"], 9),
                                  round(g["metrics"]["sensitivity"], 9), g["threshold"]))


def caution_grid(trials, onsets_by_threshold: dict, guard: dict, step_ns: int,
                 rate_hz: float) -> list[dict]:
    """CAUTION's candidates below FALL_GUARD's threshold, each trial's onset the earlier of the
    candidate's and FALL_GUARD's (the tier is CAUTION or higher)."""
    g_steps = int(round(guard["debounce_s"] * rate_hz))
    g_onsets = [o[g_steps] for o in onsets_by_threshold[guard["threshold"]]]
    out = []
    for t, per_trial in onsets_by_threshold.items():
        if t >= guard["threshold"]:
            continue
        for d in range(len(per_trial[0]) if per_trial else 0):
            both = [min((x for x in (o[d], g) if x is not None), default=None)
                    for o, g in zip(per_trial, g_onsets)]
            out.append({"threshold": t, "debounce_s": d / rate_hz,
                        "metrics": score(trials, both, step_ns)})
    return out


def tier_points(trials, probs, step_ns: int, rate_hz: float, threshold_min: float,
                max_debounce_steps: int) -> dict:
    """{"guard": point, "caution": point, "guard_grid": [...], "caution_grid": [...]}; a point is
    {"threshold", "debounce_s", "metrics"} or None when no grid point is admissible."""
    onsets = first_onsets_grid(probs, threshold_min, max_debounce_steps)
    g_grid = grid(trials, onsets, step_ns, rate_hz)
    guard = _best(g_grid, GUARD_MIN_SPECIFICITY)
    c_grid = caution_grid(trials, onsets, guard, step_ns, rate_hz) if guard else []
    caution = _best(c_grid, CAUTION_MIN_SPECIFICITY)
    return {"guard": guard, "caution": caution, "guard_grid": g_grid, "caution_grid": c_grid}


def tier_shortfall(points: dict) -> float:
    """Σ max(0, target − value) over both tiers' targets; NO_POINT for a missing tier."""
    total = 0.0
    for tier, want in TARGETS.items():
        p = points[tier]
        if p is None:
            total += NO_POINT
            continue
        m = p["metrics"]
        have = {"precision": m["precision"], "sensitivity": m["sensitivity"],
                "lead": m["lead_time_s"]["mean"]}
        total += sum(max(0.0, v - have[k]) for k, v in want.items())
    return total


def at_points(trials, probs, points: dict, step_ns: int, rate_hz: float) -> dict:
    """Both tiers' totals on other trials (the test subjects) at points chosen elsewhere."""
    def onsets(point):
        d = int(round(point["debounce_s"] * rate_hz))
        return [alarm.first_onsets(p, point["threshold"], d + 1)[d] for p in probs]
    guard = onsets(points["guard"])
    caution = [min((x for x in (c, g) if x is not None), default=None)
               for c, g in zip(onsets(points["caution"]), guard)]
    return {"guard": score(trials, guard, step_ns), "caution": score(trials, caution, step_ns)}
