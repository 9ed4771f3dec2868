"""One member of the ensemble: trained on crops of the training subjects' trials, the epoch kept
whose validation points fall least short of issue 21's targets (tools/train_fall.py).
"""
from __future__ import annotations

import math
import time

import numpy as np
import torch

from . import features, tiers
from .augment import augment, warped
from .dataset import (IGNORE, MODEL_RATE_HZ, STEP_NS, labels_for, log, model_inputs, normalise,
                      step_weights)
from .model import FallNet
from .report import choose_points, fmt_points, labelled_steps, platt_fit, point_summary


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


def validate(net, val, mean, std, args) -> tuple[dict, dict]:
    """Validation at one epoch: log-odds, Platt fit, both tiers' points on calibrated P."""
    logits = logits_for(net, [t["x"] for t in val], mean, std, args.features)
    fit = platt_fit(*labelled_steps(val, logits, args)[:2])
    return choose_points(val, probabilities(logits, fit["scale"], fit["offset"]), args), fit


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
