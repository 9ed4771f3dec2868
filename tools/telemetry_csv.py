"""Reads a walkerd telemetry CSV (docs/telemetry.md) into columns: {name: [float, ...]}.

Shared by the plot scripts; exits with a message naming the file when it holds no rows."""
import csv
import sys


def read_columns(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no telemetry rows")
    return {k: [float(r[k]) for r in rows] for k in rows[0].keys()}
