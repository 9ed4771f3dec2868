"""Reads a walkerd telemetry CSV (docs/telemetry.md) into columns: {name: [float, ...]}.

A simulated run writes the simulator's truth beside its telemetry (RUN.truth.csv next to RUN.csv,
one row per cycle): when that file exists its columns are added, so the plots see both what the
daemon measured and what really happened. Shared by the plot scripts; exits with a message naming
the file when it holds no rows or the two files do not match row for row."""
import csv
import os
import sys


def _read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no telemetry rows")
    return {k: [float(r[k]) for r in rows] for k in rows[0].keys()}


def truth_path(path):
    stem, ext = os.path.splitext(path)
    return (stem if ext else path) + ".truth.csv"


def read_columns(path):
    cols = _read(path)
    truth = truth_path(path)
    if truth != path and os.path.exists(truth):
        extra = _read(truth)
        if len(extra["t_s"]) != len(cols["t_s"]):
            sys.exit(f"{truth}: {len(extra['t_s'])} rows, {path} has {len(cols['t_s'])}")
        for k, v in extra.items():
            cols.setdefault(k, v)
    return cols
