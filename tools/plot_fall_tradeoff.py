#!/usr/bin/python3
"""The two tiers' trade-off and the calibration on the validation subjects, from the report that
tools/train_fall.py writes (build/fall-train/report.json; issues 14 and 21,
docs/fall_predictor.md):

    /usr/bin/python3 tools/plot_fall_tradeoff.py build/fall-train/report.json -o docs/img/fall

writes PREFIX_tradeoff.png (FALL_GUARD's alarm: precision, sensitivity, specificity and the mean
/ 10th-percentile lead time over the threshold, one line per debounce; CAUTION's operating point
and FALL_GUARD's marked), PREFIX_reliability.png (the reliability diagram before and after
calibration) and prints the Markdown tables docs/fall_predictor.md carries (--markdown FILE
writes them there instead).
"""
from __future__ import annotations

import argparse
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SHOWN_DEBOUNCES = (0.0, 0.04, 0.1, 0.2)
TABLE_THRESHOLDS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)


def by_debounce(grid: list[dict]) -> dict[float, list[dict]]:
    out: dict[float, list[dict]] = {}
    for g in grid:
        out.setdefault(round(g["debounce_s"], 3), []).append(g)
    return out


def plot_tradeoff(report: dict, path: str) -> None:
    curves = by_debounce(report["tradeoff"])
    guard, caution = report["guard"], report["caution"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    styles = dict(zip(SHOWN_DEBOUNCES, ("-", "--", "-.", ":")))
    for d, style in styles.items():
        rows = curves.get(round(d, 3))
        if not rows:
            continue
        th = [r["threshold"] for r in rows]
        for key, colour in (("precision", "C0"), ("sensitivity", "C1"), ("specificity", "C2")):
            axes[0].plot(th, [100 * r["metrics"][key] for r in rows], style, color=colour,
                         label=f"{key}, debounce {d:.2f} s")
        axes[1].plot(th, [1000 * r["metrics"]["lead_time_s"]["mean"] for r in rows], style,
                     color="C3", label=f"mean lead, debounce {d:.2f} s")
        axes[1].plot(th, [1000 * r["metrics"]["lead_time_s"]["p10"] for r in rows], style,
                     color="C4", label=f"10th-percentile lead, debounce {d:.2f} s")
    for y in (95.0, 98.5, 99.0):  # issue 21's FALL_GUARD targets
        axes[0].axhline(y, color="grey", lw=0.6)
    axes[1].axhline(400, color="grey", lw=0.6)
    axes[1].axhline(600, color="grey", lw=0.6, ls="--")  # CAUTION's mean lead target
    for ax in axes:
        ax.axvline(guard["threshold"], color="k", lw=0.8)
        ax.axvline(caution["threshold"], color="k", lw=0.8, ls="--")
        ax.set_xlabel("alarm threshold on calibrated P(fall)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("%")
    axes[0].set_ylim(60, 100.5)
    axes[1].set_ylabel("lead time before impact, ms (true positives)")
    axes[0].legend(fontsize=6, ncol=2, loc="lower right")
    axes[1].legend(fontsize=6, loc="upper right")
    subjects = ",".join(report["split"]["validation"])
    fig.suptitle(f"FALL_GUARD's alarm on the validation subjects ({subjects}); FALL_GUARD "
                 f"{guard['threshold']:.2f} / {guard['debounce_s']:.2f} s (solid), CAUTION "
                 f"{caution['threshold']:.2f} / {caution['debounce_s']:.2f} s (dashed)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_reliability(report: dict, path: str) -> None:
    cal = report["calibration"]
    fig, ax = plt.subplots(figsize=(5.5, 5))
    for key, label in (("reliability_uncalibrated", f"network (ECE {cal['ece_uncalibrated']:.4f})"),
                       ("reliability", f"calibrated (ECE {cal['ece']:.4f})")):
        rows = [r for r in cal[key] if r["steps"]]
        ax.plot([r["mean_p"] for r in rows], [r["positive"] for r in rows], "o-", label=label)
    ax.plot([0, 1], [0, 1], color="grey", lw=0.8)
    ax.set_xlabel("mean predicted P in the bin")
    ax.set_ylabel("fraction of steps in a pre-impact window")
    ax.set_title(f"reliability, validation steps ({cal['steps']:,}; "
                 f"leave-one-subject-out ECE {cal['ece_leave_one_subject_out']:.4f})", fontsize=8)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def table(grid: list[dict], chosen: dict) -> list[str]:
    curves = by_debounce(grid)
    lines = ["| threshold | debounce s | precision % | sensitivity % | specificity % | "
             "mean lead ms | p10 lead ms |", "|---|---|---|---|---|---|---|"]
    for d in SHOWN_DEBOUNCES:
        for r in curves.get(round(d, 3), []):
            pick = abs(r["threshold"] - chosen["threshold"]) < 1e-6 and \
                abs(r["debounce_s"] - chosen["debounce_s"]) < 1e-6
            if not pick and not any(abs(r["threshold"] - t) < 1e-6 for t in TABLE_THRESHOLDS):
                continue
            m = r["metrics"]
            cells = [f"{r['threshold']:.2f}", f"{d:.2f}", f"{100 * m['precision']:.1f}",
                     f"{100 * m['sensitivity']:.1f}", f"{100 * m['specificity']:.1f}",
                     f"{1000 * m['lead_time_s']['mean']:.0f}",
                     f"{1000 * m['lead_time_s']['p10']:.0f}"]
            if pick:
                cells = [f"**{c}**" for c in cells]
            lines.append("| " + " | ".join(cells) + " |")
    return lines


def markdown(report: dict) -> str:
    lines = ["FALL_GUARD's alarm (FALL_PREDICTED):", ""] + table(report["tradeoff"], report["guard"])
    lines += ["", "CAUTION or higher (below FALL_GUARD's threshold; a trial's onset the earlier of "
              "the two alarms'):", ""] + table(report["caution_tradeoff"], report["caution"])
    cal = report["calibration"]
    lines += ["", "| P bin | steps | mean P | fraction in a pre-impact window |",
              "|---|---|---|---|"]
    for r in cal["reliability"]:
        if r["steps"]:
            lines.append(f"| {r['lo']:.2f}–{r['hi']:.2f} | {r['steps']} | {r['mean_p']:.3f} | "
                         f"{r['positive']:.3f} |")
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("report")
    ap.add_argument("-o", "--prefix", required=True, help="PNG path prefix")
    ap.add_argument("--markdown", help="write the tables here instead of printing them")
    args = ap.parse_args()
    with open(args.report) as f:
        report = json.load(f)
    plot_tradeoff(report, f"{args.prefix}_tradeoff.png")
    plot_reliability(report, f"{args.prefix}_reliability.png")
    text = markdown(report)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
