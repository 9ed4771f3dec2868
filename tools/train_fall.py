#!/usr/bin/python3
"""Retrains walkerd's fall model from the raw SisFall archives (SPEC §4, issues 4, 14 and 21).

    /usr/bin/python3 tools/train_fall.py --data ../shared/data/sisfall      (= make train)

Reads every trial (fall/sisfall.py), maps it into the body frame in m/s² and rad/s, resamples
200 Hz → 50 Hz by block averaging (what the C++ resampler does), computes the ten input channels
(fall/features.py), splits by subject into train / validation / test and labels each model step
(fall/dataset.py); trains the ensemble's members — the 2-layer LSTM + attention network on
whole crops, so streaming is what is trained (fall/training.py, fall/augment.py) — each from its
own seed, `--jobs` at a time in processes of their own; calibrates the members' mean log-odds on
the validation subjects and folds it into every member (fall/calibration.py), chooses FALL_GUARD's
and CAUTION's operating points there by the product rule (fall/tiers.py), reports the untouched
test subjects once (fall/report.py), and exports the model file (format 3, fall/modelfile.py)
and the C++ test vectors (fall/vectors.py). Seeds are fixed and torch runs single-threaded, so a
rerun on the same data gives the same file however many members ran at once.

    /usr/bin/python3 tools/train_fall.py --recordings DIR        (= make train-recordings)

adds the walkers' own MCAP recordings under DIR (fall/recordings.py: the raw IMU in the body
frame, the therapist's marks as labels, each recording's subject (walker, patient) in its split)
to SisFall's trials and reports the validation (and test) figures per source. Such a run writes
into build/fall-train-recordings/ — the model, its vectors, the report — and never over
config/fall_model.bin or tests/data/fall/ unless --model-out / --vectors-out say so.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fall import alarm, calibration, features, modelfile, tiers, vectors  # noqa: E402
from fall.dataset import MODEL_RATE_HZ, STEP_NS, log, prepare, source_of  # noqa: E402
from fall.model import FallEnsemble, FallNet  # noqa: E402
from fall.report import (calibration_report, choose_points, fmt, fmt_points, labelled_steps,  # noqa: E402
                         per_type, point_summary)
from fall.training import logits_for, member_net, probabilities, train_member  # noqa: E402

RELEASE_FRACTION = 0.5  # hysteresis: the alarm clears below half the threshold …
RELEASE_S = 1.0  # … held for 1 s (not tuned)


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


def parse_args(root: str):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default=os.path.join(root, "..", "shared", "data", "sisfall"))
    ap.add_argument("--recordings", metavar="DIR",
                    help="the walkers' MCAP recordings (*.mcap under DIR) trained on with "
                         "SisFall (fall/recordings.py); the outputs then default to "
                         "build/fall-train-recordings/, never the shipped model")
    ap.add_argument("--model-out", help="default config/fall_model.bin; with --recordings "
                                        "build/fall-train-recordings/fall_model.bin")
    ap.add_argument("--vectors-out", help="default tests/data/fall; with --recordings "
                                          "build/fall-train-recordings/vectors")
    ap.add_argument("--report", help="default build/fall-train/report.json; with --recordings "
                                     "build/fall-train-recordings/report.json")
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
    args = ap.parse_args()
    # The shipped model and its test vectors are written only by a SisFall-only run, or where
    # --model-out / --vectors-out name them: a run with recordings keeps to its own folder.
    out = os.path.join(root, "build", "fall-train-recordings" if args.recordings else "fall-train")
    if args.model_out is None:
        args.model_out = os.path.join(out, "fall_model.bin") if args.recordings else \
            os.path.join(root, "config", "fall_model.bin")
    if args.vectors_out is None:
        args.vectors_out = os.path.join(out, "vectors") if args.recordings else \
            os.path.join(root, "tests", "data", "fall")
    if args.report is None:
        args.report = os.path.join(out, "report.json")
    return args


def per_source(trials, probs, points) -> dict:
    """Both tiers' totals at the chosen points, SisFall's trials and the recordings' apart."""
    out = {}
    for src in ("sisfall", "recordings"):
        idx = [i for i, t in enumerate(trials) if source_of(t) == src]
        if not idx:
            out[src] = None
            continue
        sub = [trials[i] for i in idx]
        r = tiers.at_points(sub, [probs[i] for i in idx], points, STEP_NS, MODEL_RATE_HZ)
        r["subjects"] = sorted({t["subject"] for t in sub})
        out[src] = r
    return out


def log_per_source(name: str, figures: dict) -> None:
    for src, label in (("sisfall", "SisFall"), ("recordings", "recordings")):
        r = figures[src]
        if r is None:
            log(f"{name} {label}: no trials")
            continue
        g = r["guard"]
        what = f"{len(r['subjects'])} subjects, {g['trials']} trials, {g['falls']} falls" + \
            ("" if g["falls"] else " (no falls: sensitivity and lead undefined)")
        log(f"{name} {label} ({what}): FALL_GUARD {fmt(g)}; CAUTION {fmt(r['caution'])}")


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


def validation_logits(args, tool: str):
    """The validation trials and the ensemble's mean log-odds on them, from the member files of
    --members-from: what the analysis tools (fall_lean.py, fall_calibrations.py) start from."""
    if not args.members_from:
        sys.exit(f"{tool}: --members-from FILE[,FILE…] (member files of make train)")
    data = prepare(args)
    val = data["split"]["validation"]
    members = [m for path in args.members_from.split(",") for m in load_members(path, args)]
    nets = [member_net(m) for m in members]
    return val, ensemble_logits(nets, val, data["mean"], data["std"], args)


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
    with_recordings = "recordings" in data
    if with_recordings:
        val_sources = per_source(val, val_probs, points)
        log_per_source("VALIDATION", val_sources)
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
    if with_recordings:
        report["validation_per_source"] = val_sources
        report["recordings"] = data["recordings"]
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
        if with_recordings:
            report["test_per_source"] = per_source(test, test_probs, points)
            log_per_source("TEST", report["test_per_source"])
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
    if with_recordings:
        used = [r for r in data["recordings"] if r.get("trials")]
        metadata["dataset"] += (f" + {len(used)} walker recordings (MCAP, "
                                f"{sum(r['trials'] for r in used)} trials, "
                                f"{sum(r['falls'] for r in used)} falls)")
        metadata["validation_per_source"] = {
            src: None if r is None else {k: {q: r[k][q] for q in ("trials", "falls", "precision",
                                                                  "sensitivity", "specificity")}
                                         for k in ("guard", "caution")}
            for src, r in val_sources.items()}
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
