#!/usr/bin/python3
"""Retrains walkerd's fall model from the raw SisFall archives (SPEC §4, issues 4 and 14).

    /usr/bin/python3 tools/train_fall.py --data ../shared/data/sisfall      (= make train)

Reads every trial (tools/fall/sisfall.py), maps it into the body frame in m/s² and rad/s,
resamples 200 Hz → 50 Hz by block averaging (what the C++ resampler does), computes the ten
input channels (fall/features.py), splits by subject into train / validation / test, labels
each model step, trains the 2-layer LSTM + attention network on whole sequences (so streaming
is what is trained), calibrates P and chooses the alarm threshold and debounce on the
validation subjects (fall/calibration.py; the point closest to issue 14's targets), reports the
untouched test subjects once, and exports the model file (format 2) and the C++ test vectors. Seeds are fixed and torch runs single-threaded, so a rerun
on the same data gives the same file.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import pickle
import subprocess
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fall import alarm, calibration, features, modelfile, sisfall, tiers, vectors  # noqa: E402
from fall.model import FallEnsemble, FallNet  # noqa: E402

# Subject split, fixed before any training (docs/fall_predictor.md). Validation chooses the
# epoch, threshold and debounce; test is evaluated once, at the end, and never tunes anything.
VALIDATION = ["SA04", "SA08", "SA13", "SE02", "SE08"]
TEST = ["SA03", "SA09", "SA16", "SE07"]

MODEL_RATE_HZ = 50
RATIO = sisfall.RATE_HZ // MODEL_RATE_HZ
STEP_NS = RATIO * 1_000_000_000 // sisfall.RATE_HZ  # one model step = 20 ms
SAMPLE_NS = 1_000_000_000 // sisfall.RATE_HZ
IGNORE = -1
CACHE_VERSION = 1  # bump when load_dataset() changes what it stores
RELEASE_FRACTION = 0.5  # hysteresis: the alarm clears below half the threshold …
RELEASE_S = 1.0  # … held for 1 s (not tuned)


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


# ---------------------------------------------------------------------------------------------
# Data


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


# ---------------------------------------------------------------------------------------------
# Placement: SisFall is a waist (belt) sensor, the walker's IMU is on the chest.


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


# ---------------------------------------------------------------------------------------------
# Training


def make_crops(trials: list[dict], length: int, rng: np.random.Generator) -> list[tuple]:
    """(trial index, start, stop) windows of at most `length` steps for one epoch.

    The CPU budget (a 2-core machine shared with four other engineers) rules out whole trials
    every epoch, so each fall trial gives one window with its impact at a random 50–85 % of the
    window (the walking or sitting before it, the fall, the first seconds on the floor), and
    each ADL trial one random window per 2.5 windows of its length (at least one). Windows start
    from a zero state at an arbitrary point of the activity, which makes the network indifferent
    to where a recording starts; validation streams whole trials from their start, as the
    daemon does.
    """
    crops = []
    for i, t in enumerate(trials):
        n = len(t["x"])
        if n <= length:
            crops.append((i, 0, n))
            continue
        if t["fall"]:
            impact = int(t["impact_ns"] // STEP_NS)
            s = impact - int(rng.uniform(0.5, 0.85) * length)
            s = min(max(s, 0), n - length)
            crops.append((i, s, s + length))
            continue
        for _ in range(max(1, round(n / (2.5 * length)))):
            s = int(rng.integers(0, n - length + 1))
            crops.append((i, s, s + length))
    return crops


def batches(crops: list[tuple], batch: int, rng: np.random.Generator) -> list[list[tuple]]:
    order = rng.permutation(len(crops))
    crops = [crops[i] for i in order]
    crops.sort(key=lambda c: c[2] - c[1])  # stable: equal lengths stay shuffled
    out = [crops[i:i + batch] for i in range(0, len(crops), batch)]
    return [out[i] for i in rng.permutation(len(out))]


def normalise(x: np.ndarray, mean: np.ndarray, std: np.ndarray) -> np.ndarray:
    """float64 arithmetic on the file's float32 mean/std, then float32: the C++ predictor does
    the same (resampled average in double, normalised in double, cast to float)."""
    return ((x - mean) / std).astype(np.float32)


def model_inputs(xb: np.ndarray, feature_set: int) -> np.ndarray:
    """(B, T, 6) raw model-step averages, each row from a fresh start → the network's channels
    (features.py; feature set 0 = the six raw channels of format 1, kept for comparison runs)."""
    return features.features(xb, MODEL_RATE_HZ) if feature_set else xb


def logits_for(net: FallNet, xs: list[np.ndarray], mean, std, feature_set: int,
               batch: int = 64) -> list[np.ndarray]:
    """z₁ − z₀ (the log-odds of a fall) per step for whole sequences (streaming-equivalent)."""
    net.eval()
    out: list = [None] * len(xs)
    order = sorted(range(len(xs)), key=lambda i: len(xs[i]))
    with torch.no_grad():
        for b in range(0, len(order), batch):
            idx = order[b:b + batch]
            tmax = max(len(xs[i]) for i in idx)
            xb = np.zeros((len(idx), tmax, 6))
            for j, i in enumerate(idx):
                xb[j, :len(xs[i])] = xs[i]
            z = net(torch.from_numpy(normalise(model_inputs(xb, feature_set), mean, std)))
            z = (z[..., 1] - z[..., 0]).double().numpy()
            for j, i in enumerate(idx):
                out[i] = z[j, :len(xs[i])]
    return out


def probabilities(logits: list[np.ndarray], scale: float = 1.0, offset: float = 0.0):
    """P = σ(scale · z + offset) in float32, as the exported network computes it after the
    calibration is folded into its output layer."""
    return [(1.0 / (1.0 + np.exp(-(scale * z + offset)))).astype(np.float32).astype(np.float64)
            for z in logits]


def trial_level_loss(logits: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """The per-trial metric counts a trial by its extremes: one confident step anywhere in an
    ADL is a false positive, one in the pre-impact window a detection. So beside the per-step
    loss, each window is also scored by its most fall-like negative step, −log(1 − P), and its
    most fall-like positive step, −log P (multiple-instance learning on the log-odds)."""
    z = logits[..., 1] - logits[..., 0]
    big = torch.finfo(z.dtype).max
    neg = torch.where(y == 0, z, torch.full_like(z, -big)).amax(dim=1)
    pos = torch.where(y == 1, z, torch.full_like(z, -big)).amax(dim=1)
    has_neg, has_pos = (y == 0).any(dim=1), (y == 1).any(dim=1)
    terms = []
    if has_neg.any():
        terms.append(torch.nn.functional.softplus(neg[has_neg]))
    if has_pos.any():
        terms.append(torch.nn.functional.softplus(-pos[has_pos]))
    return torch.cat(terms).mean()


# ---------------------------------------------------------------------------------------------
# Metrics and calibration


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


def validate(net, val, mean, std, args) -> tuple[dict, dict]:
    """Validation at one epoch: log-odds, Platt fit, both tiers' points on calibrated P."""
    logits = logits_for(net, [t["x"] for t in val], mean, std, args.features)
    fit = platt_fit(*labelled_steps(val, logits, args)[:2])
    return choose_points(val, probabilities(logits, fit["scale"], fit["offset"]), args), fit


def point_summary(p: dict | None) -> dict | None:
    return None if p is None else {"threshold": p["threshold"], "debounce_s": p["debounce_s"],
                                   "metrics": p["metrics"]}


# ---------------------------------------------------------------------------------------------
# One member


def prepare(args) -> dict:
    """The data, split by subject, the normalisation and the labels: the same for every member."""
    subjects = set(args.subjects.split(",")) if args.subjects else None
    trials = load_dataset(args.data, args.cache, subjects)
    split = {"train": [], "validation": [], "test": []}
    for t in trials:
        s = "validation" if t["subject"] in VALIDATION else "test" if t["subject"] in TEST \
            else "train"
        split[s].append(t)
    for name, ts in split.items():
        subj = sorted({t["subject"] for t in ts})
        log(f"split {name}: {len(subj)} subjects {','.join(subj)}; {len(ts)} trials, "
            f"{sum(t['fall'] for t in ts)} falls, {sum(len(t['x']) for t in ts)} steps")
    train = split["train"]
    allx = np.concatenate([model_inputs(t["x"][None], args.features)[0] for t in train]) \
        if train else np.zeros((1, features.CHANNELS))
    mean, std = modelfile.stored_normalisation(allx.mean(axis=0), allx.std(axis=0))
    return {"split": split, "mean": mean, "std": std, "channels": allx.shape[1]}


def train_member(args, data: dict, seed: int) -> dict:
    """Trains one network from `seed` (torch single-threaded, seeds fixed: the same file on a
    rerun) and keeps the epoch whose validation points fall least short of the targets."""
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    train, val = data["split"]["train"], data["split"]["validation"]
    mean, std = data["mean"], data["std"]
    ys = [labels_for(t, args) for t in train]
    ws = [step_weights(t, y, args) for t, y in zip(train, ys)]
    pos = sum(int((y == 1).sum()) for y in ys)
    log(f"member seed {seed}: {pos} positive steps of {sum(len(y) for y in ys)} "
        f"(pre {args.pre_s} s, grey {args.grey_s} s, post-ignore {args.post_ignore_s} s, "
        f"early weight {args.early_weight}); {data['channels']} input channels")
    window = int(round(args.window_s * MODEL_RATE_HZ))
    net = FallNet(data["channels"], args.hidden, args.hidden, args.hidden, window, args.conv,
                  args.conv_kernel)
    opt = torch.optim.Adam(net.parameters(), lr=args.lr)
    per_epoch = math.ceil(len(make_crops(train, args.crop_steps, np.random.default_rng(0)))
                          / args.batch)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=args.lr, pct_start=0.15,
                                                total_steps=args.epochs * per_epoch)
    best = None
    history = []
    for epoch in range(1, args.epochs + 1):
        net.train()
        t0 = time.time()
        total, count = 0.0, 0
        bl = batches(make_crops(train, args.crop_steps, rng), args.batch, rng)
        for bi, b in enumerate(bl):
            tmax = max(c[2] - c[1] for c in b)
            xr = np.zeros((len(b), tmax, 6))
            yb = np.full((len(b), tmax), IGNORE, dtype=np.int64)
            wb = np.zeros((len(b), tmax), dtype=np.float32)
            for j, (i, s, e) in enumerate(b):
                if args.time_warp > 0:
                    x, y, w = warped(train[i], s, e, rng, args)
                else:
                    x, y, w = train[i]["x"][s:e], ys[i][s:e], ws[i][s:e]
                xr[j, :e - s] = augment(x, rng, args)
                yb[j, :e - s] = y
                wb[j, :e - s] = w
            xb = normalise(model_inputs(xr, args.features), mean, std)
            logits = net(torch.from_numpy(xb))
            yt = torch.from_numpy(yb)
            wt = torch.from_numpy(wb)
            ce = torch.nn.functional.cross_entropy(logits.reshape(-1, 2),
                                                   yt.clamp(min=0).reshape(-1), reduction="none")
            loss = (ce * wt.reshape(-1)).sum() / wt.sum()
            if args.mil_weight > 0:
                loss = loss + args.mil_weight * trial_level_loss(logits, yt)
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(net.parameters(), 1.0)
            opt.step()
            sched.step()
            total += float(loss) * len(b)
            count += len(b)
            if (bi + 1) % 20 == 0:
                log(f"seed {seed} epoch {epoch}: batch {bi + 1}/{len(bl)} loss {total / count:.4f}")
        if (epoch < args.validate_from or epoch % args.validate_every) and epoch != args.epochs:
            log(f"seed {seed} epoch {epoch}/{args.epochs} ({time.time() - t0:.0f} s): loss "
                f"{total / count:.4f}")
            continue
        t1 = time.time()
        points, cal = validate(net, val, mean, std, args)
        short = tiers.tier_shortfall(points)
        history.append({"epoch": epoch, "loss": total / count, "ece": cal["ece"],
                        "shortfall": short, "guard": point_summary(points["guard"]),
                        "caution": point_summary(points["caution"])})
        log(f"seed {seed} epoch {epoch}/{args.epochs} (training {t1 - t0:.0f} s, validation "
            f"{time.time() - t1:.0f} s): loss {total / count:.4f}; {fmt_points(points)}; "
            f"ECE {cal['ece']:.4f}; shortfall {short:.4f}")
        key = -round(short, 6)
        if best is None or key > best[0]:
            best = (key, epoch, {k: v.clone() for k, v in net.state_dict().items()})
    _, epoch, state = best
    return {"state": state, "epoch": epoch, "seed": seed, "history": history, "mean": mean,
            "std": std, "args": vars(args)}


def member_net(member: dict) -> FallNet:
    a = member["args"]
    net = FallNet(features.CHANNELS if a["features"] else 6, a["hidden"], a["hidden"], a["hidden"],
                  int(round(a["window_s"] * MODEL_RATE_HZ)), a.get("conv", 0),
                  a.get("conv_kernel", 5))
    net.load_state_dict(member["state"])
    return net


def train_members(args, data: dict, root: str) -> list[dict]:
    """Every member: in this process (jobs 1), or one process per member, `jobs` at a time —
    each deterministic on its own, so the file does not depend on how many ran at once."""
    seeds = [args.seed + i for i in range(args.members)]
    out_dir = os.path.dirname(os.path.abspath(args.report))
    os.makedirs(out_dir, exist_ok=True)
    paths = {s: os.path.join(out_dir, f"member-seed{s}.pt") for s in seeds}
    if args.jobs <= 1 or len(seeds) == 1:
        for s in seeds:
            torch.save(train_member(args, data, s), paths[s])
    else:
        running: list = []
        todo = list(seeds)
        while todo or running:
            while todo and len(running) < args.jobs:
                s = todo.pop(0)
                cmd = [sys.executable, os.path.abspath(__file__), *sys.argv[1:], "--seed", str(s),
                       "--member-out", paths[s]]
                log(f"member seed {s}: {' '.join(cmd[1:])}")
                logf = open(paths[s] + ".log", "w")
                running.append((s, subprocess.Popen(cmd, stdout=logf, stderr=subprocess.STDOUT),
                                logf))
            time.sleep(5)
            for r in list(running):
                if r[1].poll() is not None:
                    r[2].close()
                    running.remove(r)
                    if r[1].returncode != 0:
                        raise SystemExit(f"member seed {r[0]} failed (rc {r[1].returncode}): "
                                         f"see {paths[r[0]]}.log")
                    log(f"member seed {r[0]} done")
    return [torch.load(paths[s]) for s in seeds]


# ---------------------------------------------------------------------------------------------


def parse_args(root: str):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default=os.path.join(root, "..", "shared", "data", "sisfall"))
    ap.add_argument("--model-out", default=os.path.join(root, "config", "fall_model.bin"))
    ap.add_argument("--vectors-out", default=os.path.join(root, "tests", "data", "fall"))
    ap.add_argument("--report", default=os.path.join(root, "build", "fall-train", "report.json"))
    ap.add_argument("--cache", default=os.path.join(root, "build", "fall-train", "cache"))
    ap.add_argument("--epochs", type=int, default=50)
    ap.add_argument("--seed", type=int, default=1, help="the first member's seed")
    ap.add_argument("--members", type=int, default=4,
                    help="ensemble members, seeds seed … seed + members − 1")
    ap.add_argument("--jobs", type=int, default=2, help="members trained at once, one process "
                                                        "(and one thread) each")
    ap.add_argument("--member-out", help=argparse.SUPPRESS)  # a member process: train, save, exit
    ap.add_argument("--members-from", help="comma-separated member files (.pt) to combine "
                                           "instead of training (comparison runs)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--crop-steps", type=int, default=400)
    ap.add_argument("--lr", type=float, default=3e-3)
    ap.add_argument("--features", type=int, choices=(0, features.FEATURE_SET),
                    default=features.FEATURE_SET,
                    help="input feature set (0: the six raw channels, for comparison runs only: "
                         "the model file stores feature set 1)")
    ap.add_argument("--pos-weight", type=float, default=2.0)
    ap.add_argument("--early-weight", type=float, default=1.0,
                    help="positive steps weigh pos_weight · (1 + this · time before impact "
                         "/ pre_s)")
    ap.add_argument("--mil-weight", type=float, default=1.0,
                    help="weight of the per-window extreme-step loss (trial_level_loss)")
    ap.add_argument("--hidden", type=int, default=32)
    ap.add_argument("--conv", type=int, default=0,
                    help="channels of a causal convolutional front end (0: none)")
    ap.add_argument("--conv-kernel", type=int, default=5)
    ap.add_argument("--time-warp", type=float, default=0.0,
                    help="training windows played up to this fraction faster or slower")
    ap.add_argument("--gyro-scale", type=float, default=0.0,
                    help="the rate scaled by U(1 − this, 1 + this)")
    ap.add_argument("--window-s", type=float, default=0.5)
    ap.add_argument("--pre-s", type=float, default=1.5)
    ap.add_argument("--grey-s", type=float, default=0.5)
    ap.add_argument("--post-ignore-s", type=float, default=1.0)
    ap.add_argument("--yaw-deg", type=float, default=20.0)
    ap.add_argument("--tilt-deg", type=float, default=20.0)
    ap.add_argument("--acc-scale-min", type=float, default=0.8)
    ap.add_argument("--acc-scale-max", type=float, default=1.4)
    ap.add_argument("--clean-fraction", type=float, default=0.2)
    ap.add_argument("--threshold-min", type=float, default=0.05)
    ap.add_argument("--max-debounce-steps", type=int, default=10)
    ap.add_argument("--subjects", help="comma-separated subset (quick pipeline checks)")
    ap.add_argument("--validate-every", type=int, default=2, help="epochs between validations")
    ap.add_argument("--validate-from", type=int, default=30,
                    help="the first epoch validated: the one-cycle schedule's best epochs come "
                         "late (issue 4: 46 of 50, issue 14: 44), and each validation streams "
                         "every validation trial")
    ap.add_argument("--no-export", action="store_true", help="train and report only")
    ap.add_argument("--no-test", action="store_true",
                    help="leave the test subjects unevaluated (comparison runs: the test subjects "
                         "are evaluated once, on the model finally chosen)")
    return ap.parse_args()


def load_members(path: str, args) -> list[dict]:
    """Members to combine from a member file (.pt: train_member's, or a report's weights) or
    from a model file (every member of its ensemble, its calibration folded in: the combination
    calibrates again on top)."""
    if path.endswith(".bin"):
        f = modelfile.read(path)
        meta = f["metadata"]
        seeds = [m["seed"] for m in meta.get("members", [{"seed": meta.get("seed")}])]
        epochs = [m["epoch"] for m in meta.get("members", [{"epoch": meta.get("epoch")}])]
        out = []
        for net, seed, epoch in zip(f["ensemble"].members, seeds, epochs):
            a = {**vars(args), "hidden": net.hidden1, "conv": net.conv_channels,
                 "conv_kernel": net.conv_kernel or 5, "window_s": net.window / MODEL_RATE_HZ}
            out.append({"state": net.state_dict(), "mean": f["mean"], "std": f["std"], "args": a,
                        "seed": seed, "epoch": epoch, "history": [], "source": path})
        return out
    m = torch.load(path)
    m.setdefault("seed", m.get("args", {}).get("seed"))
    m.setdefault("epoch", None)
    m.setdefault("history", [])
    m["source"] = path
    return [m]


def ensemble_logits(nets: list[FallNet], trials, mean, std, args) -> list[np.ndarray]:
    """The members' mean log-odds per step (what the calibration is fitted on)."""
    per = [logits_for(n, [t["x"] for t in trials], mean, std, args.features) for n in nets]
    return [np.mean([p[i] for p in per], axis=0) for i in range(len(trials))]


def combine(args, data: dict, members: list[dict]) -> int:
    """The ensemble: calibrated on the validation subjects (Platt on the members' mean
    log-odds, folded into every member), both tiers' points chosen by the product rule on what
    the exported network computes (float32, as the C++ does), the test subjects scored once, the
    model file and the test vectors written."""
    split = data["split"]
    val, test = split["validation"], split["test"]
    mean, std = data["mean"], data["std"]
    for m in members:
        if not (np.array_equal(m["mean"], mean) and np.array_equal(m["std"], std)):
            raise SystemExit(f"member seed {m['seed']}: another normalisation (other data?)")
    nets = [member_net(m) for m in members]
    cal = calibration_report(val, ensemble_logits(nets, val, mean, std, args), args)
    calibration.fold_ensemble(nets, cal["scale"], cal["offset"])
    ensemble = FallEnsemble(nets)
    val_probs = probabilities(logits_for(ensemble, [t["x"] for t in val], mean, std,
                                         args.features))
    points = choose_points(val, val_probs, args)
    log(f"chosen: members {[m['seed'] for m in members]} at epochs "
        f"{[m['epoch'] for m in members]}; calibration scale {cal['scale']:.4f} offset "
        f"{cal['offset']:.4f}: ECE {cal['ece_uncalibrated']:.4f} → {cal['ece']:.4f} "
        f"(leave one subject out {cal['ece_leave_one_subject_out']:.4f})")
    log(f"VALIDATION ({','.join(sorted({t['subject'] for t in val}))}): {fmt_points(points)}; "
        f"shortfall {tiers.tier_shortfall(points):.4f}")
    if points["guard"] is None or points["caution"] is None:
        log("no admissible operating point for a tier: nothing exported")
        return 1
    on = {k: alarm.steps_for(points[k]["debounce_s"], MODEL_RATE_HZ) for k in ("guard", "caution")}
    report = {"split": {k: sorted({t["subject"] for t in v}) for k, v in split.items()},
              "members": [{"seed": m["seed"], "epoch": m["epoch"], "history": m["history"]}
                          for m in members],
              "args": vars(args), "calibration": cal,
              "guard": point_summary(points["guard"]), "caution": point_summary(points["caution"]),
              "shortfall": tiers.tier_shortfall(points),
              "tradeoff": points["guard_grid"], "caution_tradeoff": points["caution_grid"],
              "validation_per_type": per_type(val, val_probs, points["guard"]["threshold"],
                                              on["guard"])}
    if test and not args.no_test:
        test_probs = probabilities(logits_for(ensemble, [t["x"] for t in test], mean, std,
                                              args.features))
        report["test"] = tiers.at_points(test, test_probs, points, STEP_NS, MODEL_RATE_HZ)
        report["test_per_type"] = per_type(test, test_probs, points["guard"]["threshold"],
                                           on["guard"])
        zs, ty, _ = labelled_steps(test, test_probs, args)
        report["test_ece"] = calibration.ece(zs, ty)
        log(f"TEST ({','.join(report['split']['test'])}): FALL_GUARD "
            f"{fmt(report['test']['guard'])}; CAUTION {fmt(report['test']['caution'])}; "
            f"ECE {report['test_ece']:.4f}")
    os.makedirs(os.path.dirname(os.path.abspath(args.report)), exist_ok=True)
    with open(args.report, "w") as f:
        json.dump(report, f, indent=1)
    log(f"report: {args.report}")
    if args.no_export:
        return 0
    if args.features != features.FEATURE_SET:
        log(f"not exported: the model file stores feature set {features.FEATURE_SET}")
        return 0
    alarms = {k: {"threshold": points[k]["threshold"], "debounce_s": points[k]["debounce_s"],
                  "release_threshold": float(np.float32(RELEASE_FRACTION *
                                                        points[k]["threshold"])),
                  "release_s": RELEASE_S} for k in ("guard", "caution")}
    metadata = {"trainer": "tools/train_fall.py", "dataset": "SisFall (Sucerquia et al. 2017)",
                "split": report["split"],
                "members": [{"seed": m["seed"], "epoch": m["epoch"]} for m in members],
                "torch": torch.__version__,
                "architecture": {"conv": args.conv, "conv_kernel": args.conv_kernel if args.conv
                                 else 0, "hidden": args.hidden},
                "labels": {"pre_s": args.pre_s, "grey_s": args.grey_s,
                           "post_ignore_s": args.post_ignore_s},
                "probability": f"P(impact within {args.pre_s} s), Platt-calibrated on validation",
                "calibration": {k: cal[k] for k in ("scale", "offset", "ece",
                                                     "ece_leave_one_subject_out")},
                "operating_points": "FALL_GUARD: the largest mean lead at activity specificity "
                                    ">= 99 %; CAUTION: the same at >= 95 % (validation)",
                "validation": {k: {q: points[k]["metrics"][q] for q in
                                   ("precision", "sensitivity", "specificity", "f1",
                                    "lead_time_s")} for k in ("guard", "caution")},
                "units": "acc m/s^2, gyro rad/s, body frame x fwd y left z up"}
    modelfile.write(args.model_out, ensemble, MODEL_RATE_HZ, mean, std, alarms["guard"],
                    alarms["caution"], metadata)
    log(f"model: {args.model_out} ({os.path.getsize(args.model_out)} bytes)")
    written = vectors.write_all(args.vectors_out, ensemble, mean, std, MODEL_RATE_HZ,
                                seed=args.seed)
    log(f"test vectors: {', '.join(written)}")
    return 0


def main() -> int:
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(here)
    args = parse_args(root)
    torch.set_num_threads(args.threads)
    data = prepare(args)
    if not data["split"]["train"] or not data["split"]["validation"]:
        log("need training and validation subjects")
        return 2
    if args.member_out:
        torch.save(train_member(args, data, args.seed), args.member_out)
        return 0
    if args.members_from:
        members = []
        for path in args.members_from.split(","):
            members.extend(load_members(path, args))
    else:
        members = train_members(args, data, root)
    return combine(args, data, members)


if __name__ == "__main__":
    sys.exit(main())
