"""SisFall reader for the fall-model training pipeline (Sucerquia et al., Sensors 17(1):198, 2017).

Reads the dataset as distributed: `SUBJECT.tar.xz` archives (read with tarfile, never unpacked
to disk) or plain `SUBJECT/<ACT>_<SUBJ>_<TRIAL>.txt` folders. Every decision here has a twin in
the C++ reader (src/app/sisfall_reader.cpp) so that training and `walkerctl eval-fall` see the
same numbers:

* the subject of a trial is its folder, not its file name (SA15/ holds five files named
  D17_SE15_R0x.txt that are SA15's own D17 trials);
* anything that is not `<Dnn|Fnn>_<subject>_Rnn.txt` (desktop.ini, images.rar) is skipped and
  reported;
* a line that is not nine comma-separated integers ending in ';' is reported with file and line
  and left out (the sample clock still advances, so later samples keep their time);
* units: the ADXL345 (13 bit, ±16 g) acceleration and the ITG3200 (16 bit, ±2000 °/s) rate; the
  MMA8451Q (±8 g) saturates in falls and is not used;
* axes: the SisFall board at the belt buckle has y pointing down, z forward (anterior) and x to
  the subject's right. The body frame of walkerd (msg::ImuSample) is x forward, y left, z up,
  so body = (z, −x, −y) for both acceleration and rate (a proper rotation, det = +1);
* acceleration leaves here in m/s² (specific force, +9.81 on z when upright), rate in rad/s.
"""
from __future__ import annotations

import dataclasses
import os
import re
import sys
import tarfile
from typing import Iterator

import numpy as np

RATE_HZ = 200
G = 9.80665
ADXL345_G_PER_COUNT = 32.0 / 8192.0  # (2 · 16 g) / 2^13
ITG3200_DPS_PER_COUNT = 4000.0 / 65536.0  # (2 · 2000 °/s) / 2^16
TRIAL_NAME = re.compile(r"^([DF])(\d\d)_(S[AE]\d\d)_R(\d\d)\.txt$")
SUBJECT_NAME = re.compile(r"^S[AE]\d\d$")

# Sensor axes → body axes: body_i = SIGN[i] · sensor[AXIS[i]]  (x fwd = +z_s, y left = −x_s,
# z up = −y_s). The same map is SisFallAxisMap in src/app/sisfall_reader.cpp.
BODY_FROM_SENSOR_AXIS = (2, 0, 1)
BODY_FROM_SENSOR_SIGN = (1.0, -1.0, -1.0)


@dataclasses.dataclass
class Trial:
    subject: str  # from the folder
    activity: str  # "F01" … "D19"
    trial: int
    file: str  # the file's own name, as in the archive
    counts: np.ndarray  # (N, 6) int64: ADXL345 x,y,z and ITG3200 x,y,z counts, sensor axes
    bad_lines: list  # [(line number, text)] left out

    @property
    def imu(self) -> np.ndarray:
        """(N, 6) float64: acc x,y,z (m/s²), gyro x,y,z (rad/s), body frame, 200 Hz."""
        return to_body(self.counts)

    @property
    def is_fall(self) -> bool:
        return self.activity.startswith("F")


def to_body(counts: np.ndarray) -> np.ndarray:
    counts = counts.astype(np.float64)
    acc = counts[:, 0:3] * ADXL345_G_PER_COUNT * G
    gyr = np.deg2rad(counts[:, 3:6] * ITG3200_DPS_PER_COUNT)
    idx = list(BODY_FROM_SENSOR_AXIS)
    sign = np.array(BODY_FROM_SENSOR_SIGN)
    return np.concatenate([acc[:, idx] * sign, gyr[:, idx] * sign], axis=1)


def parse_trial_text(text: str, name: str, report=None) -> tuple[np.ndarray, list]:
    """Parses one trial's text into (N, 6) integer counts (the nine columns' first six); bad
    lines are reported and hold the previous good row."""
    lines = [ln for ln in text.splitlines() if ln.strip()]
    # Fast path (the whole file is well formed: every line has exactly 8 commas and one ';' at
    # its end and nothing but integers): numpy parses it in C.
    if (text.count(";") == len(lines) and text.count(",") == 8 * len(lines)
            and all(ln.rstrip().endswith(";") for ln in lines)):
        flat = np.fromstring(text.replace(";", " ").replace(",", " "), dtype=np.int64, sep=" ")
        if flat.size == 9 * len(lines):
            return flat.reshape(-1, 9)[:, :6].copy(), []
    rows = []
    bad = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        ok = line.endswith(";")
        fields = line[:-1].split(",") if ok else []
        values = None
        if ok and len(fields) == 9:
            try:
                values = [int(f) for f in fields]
            except ValueError:
                values = None
        if values is None:
            bad.append((lineno, raw[:60]))
            if report is not None:
                report(f"{name}:{lineno}: malformed line (expected 9 integers ending in ';')")
            rows.append(None)
            continue
        rows.append(values[:6])
    # A bad line keeps its time slot: it is filled by the previous good sample so that the
    # timeline (and the impact time) stays that of the file. The C++ reader does the same.
    out = np.zeros((len(rows), 6), dtype=np.int64)
    last = None
    for i, r in enumerate(rows):
        if r is None:
            r = last if last is not None else [0, 0, 0, 0, 0, 0]
        out[i] = r
        last = r
    return out, bad


def _classify(member_path: str) -> tuple[str | None, str | None, str]:
    """(subject from folder, trial-name match or None, base name) for a path inside the data."""
    parts = member_path.replace("\\", "/").strip("/").split("/")
    base = parts[-1]
    folder = parts[-2] if len(parts) >= 2 else None
    return folder, TRIAL_NAME.match(base), base


def iter_trials(root: str, subjects=None, report=print) -> Iterator[Trial]:
    """Every trial under `root`: SUBJECT.tar.xz archives and SUBJECT/ folders, sorted by name.

    `subjects`: only these subject ids (folder names). Stray files are reported and skipped.
    """
    entries = sorted(os.listdir(root))
    for entry in entries:
        path = os.path.join(root, entry)
        if entry.endswith(".tar.xz"):
            subject = entry[: -len(".tar.xz")]
            if subjects is not None and subject not in subjects:
                continue
            # One sequential pass ("r|xz"): seeking back in an xz stream decompresses it again
            # from the start. Members are then handled in name order, like a folder.
            files = {}
            with tarfile.open(path, "r|xz") as tar:
                for m in tar:
                    if m.isfile():
                        files[m.name] = tar.extractfile(m).read()
            for name in sorted(files):
                trial = _make_trial(name, lambda name=name: files[name], report)
                if trial is not None:
                    yield trial
        elif os.path.isdir(path) and SUBJECT_NAME.match(entry):
            if subjects is not None and entry not in subjects:
                continue
            for name in sorted(os.listdir(path)):
                full = os.path.join(path, name)
                if os.path.isfile(full):
                    trial = _make_trial(f"{entry}/{name}",
                                        lambda full=full: open(full, "rb").read(), report)
                    if trial is not None:
                        yield trial


def _make_trial(member: str, read, report) -> Trial | None:
    folder, match, base = _classify(member)
    if match is None or folder is None or not SUBJECT_NAME.match(folder):
        report(f"skipped {member}: not a trial file")
        return None
    if match.group(3) != folder:
        report(f"{member}: named for {match.group(3)}, taken as a trial of {folder} (its folder)")
    text = read().decode("latin-1")
    counts, bad = parse_trial_text(text, member, report)
    if len(counts) < 2:
        report(f"skipped {member}: fewer than 2 samples")
        return None
    return Trial(subject=folder, activity=match.group(1) + match.group(2),
                 trial=int(match.group(4)), file=base, counts=counts, bad_lines=bad)


def impact_index(counts: np.ndarray) -> int:
    """Impact = the peak of |acc| in the trial (the field's convention; SisFall has no labels).

    Computed on the integer counts (exact), first index of the maximum: the same tie rule as the
    C++ evaluation (predict::impactIndex)."""
    return int(np.argmax((counts[:, 0:3].astype(np.int64) ** 2).sum(axis=1)))


def block_average(imu: np.ndarray, ratio: int) -> np.ndarray:
    """Resamples by averaging each block of `ratio` input samples (a boxcar anti-alias filter).

    Only complete blocks that the streaming resampler has emitted are kept: the C++ resampler
    emits block k when the first sample of block k+1 arrives, so the last block never leaves.
    """
    n = (len(imu) - 1) // ratio
    return imu[: n * ratio].reshape(n, ratio, imu.shape[1]).mean(axis=1)


if __name__ == "__main__":  # python3 tools/fall/sisfall.py DIR: counts, for a quick look
    counts: dict = {}
    for t in iter_trials(sys.argv[1], report=lambda m: print(m, file=sys.stderr)):
        counts.setdefault(t.subject, [0, 0, 0])
        counts[t.subject][0 if t.is_fall else 1] += 1
        counts[t.subject][2] += len(t.counts)
    for s, (f, d, n) in counts.items():
        print(f"{s}: {f} falls, {d} ADLs, {n / RATE_HZ / 60:.1f} min")
