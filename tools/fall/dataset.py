"""SisFall at the fall model's rate, split by subject, labelled (tools/train_fall.py; docs/
fall_predictor.md, "Data", "Labels and training", "Split by subject").

The split is fixed before any training: validation chooses the epoch, the calibration and both
tiers' operating points; test is evaluated once, at the end, and never tunes anything.
"""
from __future__ import annotations

import hashlib
import os
import pickle
import time

import numpy as np

from . import features, modelfile, sisfall

VALIDATION = ["SA04", "SA08", "SA13", "SE02", "SE08"]
TEST = ["SA03", "SA09", "SA16", "SE07"]

MODEL_RATE_HZ = 50
RATIO = sisfall.RATE_HZ // MODEL_RATE_HZ
STEP_NS = RATIO * 1_000_000_000 // sisfall.RATE_HZ  # one model step = 20 ms
SAMPLE_NS = 1_000_000_000 // sisfall.RATE_HZ
IGNORE = -1
CACHE_VERSION = 1  # bump when load_dataset() changes what it stores


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def load_dataset(data_dir: str, cache_dir: str, subjects=None) -> list[dict]:
    """Every trial at the model rate, cached (the cache key is the archives' names, sizes and
    times, the reader's source and CACHE_VERSION)."""
    entries = sorted(os.listdir(data_dir))
    key = hashlib.sha256()
    for e in entries:
        st = os.stat(os.path.join(data_dir, e))
        key.update(f"{e}:{st.st_size}:{int(st.st_mtime)};".encode())
    with open(sisfall.__file__, "rb") as f:
        key.update(hashlib.sha256(f.read()).digest())
    key.update(f"{CACHE_VERSION}:{RATIO}".encode())
    key.update(repr(sorted(subjects) if subjects else None).encode())
    os.makedirs(cache_dir, exist_ok=True)
    cache = os.path.join(cache_dir, f"sisfall-{key.hexdigest()[:16]}.pkl")
    if os.path.exists(cache):
        with open(cache, "rb") as f:
            trials = pickle.load(f)
        log(f"data: {len(trials)} trials from cache {cache}")
        return trials
    notes: list[str] = []
    trials = []
    t0 = time.time()
    for t in sisfall.iter_trials(data_dir, subjects=subjects, report=notes.append):
        impact = sisfall.impact_index(t.counts) if t.is_fall else None
        trials.append({
            "subject": t.subject, "activity": t.activity, "file": t.file, "fall": t.is_fall,
            "x": sisfall.block_average(t.imu, RATIO).astype(np.float64),
            "impact_ns": impact * SAMPLE_NS if impact is not None else None,
            "bad_lines": len(t.bad_lines),
        })
        if len(trials) % 500 == 0:
            log(f"data: {len(trials)} trials read ({time.time() - t0:.0f} s)")
    for n in notes:
        log(f"data: {n}")
    log(f"data: {len(trials)} trials read in {time.time() - t0:.0f} s")
    with open(cache, "wb") as f:
        pickle.dump(trials, f)
    return trials


def step_times_ns(n_steps: int) -> np.ndarray:
    """Decision time of each model step from the start of the trial: the C++ resampler emits
    step k when the first sample of block k + 1 arrives, i.e. at (k + 1) · 20 ms."""
    return (np.arange(n_steps, dtype=np.int64) + 1) * STEP_NS


def labels_for(trial: dict, args) -> np.ndarray:
    """Per-step labels: 1 = fall imminent (the pre-impact window), 0 = not, −1 = ignored.

    The falling phase of a SisFall fall lasts ~0.5–1 s. Positive: [impact − pre, impact];
    ignored: a grey zone before it (the fall's onset is not marked) and the first second after
    impact (the impact itself); everything else, ADL trials whole, negative."""
    n = len(trial["x"])
    y = np.zeros(n, dtype=np.int64)
    if not trial["fall"]:
        return y
    t = step_times_ns(n)
    imp = trial["impact_ns"]
    pre, grey, post = (int(v * 1e9) for v in (args.pre_s, args.grey_s, args.post_ignore_s))
    y[(t >= imp - pre - grey) & (t < imp - pre)] = IGNORE
    y[(t >= imp - pre) & (t <= imp)] = 1
    y[(t > imp) & (t <= imp + post)] = IGNORE
    return y


def step_weights(trial: dict, y: np.ndarray, args) -> np.ndarray:
    """Loss weight of each step: 0 where ignored, 1 for negatives, and for positives pos_weight
    × (1 + early_weight · time before impact / pre_s): an alarm is worth more the earlier it
    comes (a loss that weighs time-to-impact, issue 14), so the network is pushed to commit
    at the start of the falling phase rather than near the impact."""
    w = np.where(y == IGNORE, 0.0, 1.0)
    if trial["fall"]:
        before = np.clip((trial["impact_ns"] - step_times_ns(len(y))) * 1e-9, 0.0, None)
        pos = args.pos_weight * (1.0 + args.early_weight * before / args.pre_s)
        w = np.where(y == 1, pos, w)
    return w.astype(np.float32)


def normalise(x: np.ndarray, mean: np.ndarray, std: np.ndarray) -> np.ndarray:
    """float64 arithmetic on the file's float32 mean/std, then float32: the C++ predictor does
    the same (resampled average in double, normalised in double, cast to float)."""
    return ((x - mean) / std).astype(np.float32)


def model_inputs(xb: np.ndarray, feature_set: int) -> np.ndarray:
    """(B, T, 6) raw model-step averages, each row from a fresh start → the network's channels
    (features.py; feature set 0 = the six raw channels of format 1, kept for comparison runs)."""
    return features.features(xb, MODEL_RATE_HZ) if feature_set else xb


def source_of(trial: dict) -> str:
    """"sisfall", or "recordings" for a walker's own recording (recordings.py)."""
    return trial.get("source", "sisfall")


def prepare(args) -> dict:
    """The data, split by subject, the normalisation and the labels: the same for every member.

    With `args.recordings` (train_fall.py --recordings DIR) the walkers' recordings join
    SisFall's trials, each in the split recordings.split_of() gave its subject."""
    subjects = set(args.subjects.split(",")) if args.subjects else None
    trials = load_dataset(args.data, args.cache, subjects)
    summaries = None
    if getattr(args, "recordings", None):
        from . import recordings
        rec_trials, summaries = recordings.load(args.recordings, report=log)
        trials = trials + rec_trials
    split = {"train": [], "validation": [], "test": []}
    for t in trials:
        if "split" in t:
            s = t["split"]
        else:
            s = "validation" if t["subject"] in VALIDATION else "test" if t["subject"] in TEST \
                else "train"
        split[s].append(t)
    for name, ts in split.items():
        subj = sorted({t["subject"] for t in ts})
        log(f"split {name}: {len(subj)} subjects {','.join(subj)}; {len(ts)} trials, "
            f"{sum(t['fall'] for t in ts)} falls, {sum(len(t['x']) for t in ts)} steps")
        if summaries is not None:
            for src in ("sisfall", "recordings"):
                st = [t for t in ts if source_of(t) == src]
                log(f"  {src}: {len({t['subject'] for t in st})} subjects, {len(st)} trials, "
                    f"{sum(t['fall'] for t in st)} falls")
    train = split["train"]
    allx = np.concatenate([model_inputs(t["x"][None], args.features)[0] for t in train]) \
        if train else np.zeros((1, features.CHANNELS))
    mean, std = modelfile.stored_normalisation(allx.mean(axis=0), allx.std(axis=0))
    out = {"split": split, "mean": mean, "std": std, "channels": allx.shape[1]}
    if summaries is not None:
        out["recordings"] = summaries
    return out
