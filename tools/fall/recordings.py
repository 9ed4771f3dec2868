"""The walkers' own MCAP recordings as fall-model trials (tools/train_fall.py --recordings DIR;
docs/fall_predictor.md, "Retraining on the walkers' own recordings"; the channels and metadata:
docs/telemetry.md, "MCAP recordings (issue 23)").

Per recording (every *.mcap under DIR, recursively, in path order):

* **the IMU**: `/walker/imu`, every raw chest-IMU sample as it arrived (400 Hz, m/s² and rad/s,
  the IMU's own axes, its own receive time `log_time`), rotated into the body frame (x forward,
  y left, z up) by the recording's `imu_mounting` metadata — body = R(rpy) · AxisMap · sensor,
  R = Rz(yaw) Ry(pitch) Rx(roll), as include/walker/predict/imu_mounting.hpp — and averaged
  into 5 ms bins on the recording's clock: 200 Hz, body frame, m/s² and rad/s, exactly what
  tools/fall/sisfall.py gives for a SisFall trial, so dataset.py's 200 → 50 Hz block average
  then gives the 20 ms clock-aligned averages of the C++ resampler (8 samples at 400 Hz). A
  bin left empty by a lost sample holds the previous one; a gap over 0.1 s (fall.max_gap_s,
  where the predictor resets) cuts the recording;
* **the labels**, from `/walker/marks` (`walkerctl mark fall|near-fall|no-fall [--at T]`):
  - `fall` at `at_s` (the fall's onset): the impact is the |acc| peak in [at_s − 1 s,
    at_s + 3 s] (SisFall's rule, the peak, searched near the mark: the onset is 0.5–1 s before
    impact in SisFall playback); the recording is cut 5 s after that impact, and the part up to
    there is a fall trial labelled as SisFall's are (dataset.labels_for: positive in the 1.5 s
    before impact, …). The rest is activity;
  - `near-fall` (a loss of balance without an impact): **excluded** — the 2 s before at_s and
    the 3 s after it are cut out, neither positive nor negative. The network is trained to say
    "an impact within 1.5 s", and a near-fall has no impact to time its labels from; taking its
    steps as negatives would teach it to stay quiet when a patient loses balance;
  - `no-fall`: nothing happened worth a label; the recording's windows are activity (negative);
  - a recording **without marks** gives activity (negative) trials only, and its summary says so;
* **the subject**, from the `walkerd` metadata: (walker_id, patient_id). A patient_id that is a
  SisFall subject id (SA04: what simulated playback of SisFall records) is that SisFall
  subject, in that subject's split — no validation or test subject's data can reach training;
  a SisFall id outside the training list (the subjects kept aside) goes to test. Any other
  patient is split by a stable hash of (walker_id, patient_id): 65 % train, 20 % validation,
  15 % test.

`/usr/bin/python3 tools/fall/recordings.py DIR` prints what each recording gives.
"""
from __future__ import annotations

import glob
import hashlib
import json
import math
import os
import re
import sys

import numpy as np

if __package__ in (None, ""):  # run as a script
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from fall import mcap, sisfall  # noqa: E402
    from fall.dataset import TEST, VALIDATION  # noqa: E402
else:
    from . import mcap, sisfall
    from .dataset import TEST, VALIDATION

IMU_TOPIC = "/walker/imu"
MARKS_TOPIC = "/walker/marks"
LABELS = ("fall", "near-fall", "no-fall")
BIN_NS = 1_000_000_000 // sisfall.RATE_HZ  # 5 ms: SisFall's sample period
PERIOD_NS = 4 * BIN_NS  # the model step (20 ms): segments start on this grid
MAX_GAP_NS = 100_000_000  # fall.max_gap_s: a longer dropout resets the predictor
IMPACT_SEARCH_NS = (-1_000_000_000, 3_000_000_000)  # the impact's search window around a fall mark
FALL_AFTER_NS = 5_000_000_000  # a fall trial ends 5 s after its impact
NEAR_FALL_CUT_NS = (2_000_000_000, 3_000_000_000)  # cut out before / after a near-fall
MIN_SEGMENT_NS = 2_000_000_000  # shorter pieces are left out
# The fall model's SisFall split (dataset.py's VALIDATION and TEST; the rest of shared/ trains).
SISFALL_ID = re.compile(r"^S[AE]\d\d$")
SISFALL_TRAIN = ["SA01", "SA02", "SA05", "SA06", "SA07", "SA10", "SA11", "SA12", "SA14", "SA15",
                 "SE01", "SE03", "SE04", "SE05", "SE09", "SE10"]
HASH_SPLIT = ((65, "train"), (85, "validation"), (100, "test"))  # cumulative % for other patients


def axis_map_matrix(text: str) -> np.ndarray:
    """"z -x -y" → M with body_i = sign_i · sensor_{axis_i}; a mirrored map is refused."""
    parts = text.split()
    if len(parts) != 3:
        raise ValueError(f"axis_map \"{text}\": three entries (body x, y, z), e.g. \"z -x -y\"")
    m = np.zeros((3, 3))
    for i, p in enumerate(parts):
        mt = re.fullmatch(r"([+-]?)([xyz])", p)
        if mt is None:
            raise ValueError(f"axis_map \"{text}\": entry \"{p}\" is not x, y or z with a sign")
        m[i, "xyz".index(mt.group(2))] = -1.0 if mt.group(1) == "-" else 1.0
    if round(abs(np.linalg.det(m))) != 1:
        raise ValueError(f"axis_map \"{text}\": a sensor axis is used twice")
    if np.linalg.det(m) < 0:
        raise ValueError(f"axis_map \"{text}\": the map mirrors the sensor")
    return m


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) · Ry(pitch) · Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def body_from_sensor(axis_map: str, rpy) -> np.ndarray:
    return rpy_matrix(*[float(v) for v in rpy]) @ axis_map_matrix(axis_map)


def mounting_of(metadata: dict) -> tuple[np.ndarray, str]:
    """body_from_sensor from the `imu_mounting` metadata, else the `config` metadata's [fall]
    keys; ValueError when neither says it."""
    md = metadata.get("imu_mounting")
    if md is not None and "axis_map" in md:
        rpy = json.loads(md.get("mount_rpy_rad", "[0, 0, 0]"))
        return body_from_sensor(md["axis_map"], rpy), \
            f"axis_map \"{md['axis_map']}\", mount_rpy_rad {rpy} (imu_mounting)"
    toml = metadata.get("config", {}).get("toml")
    if toml:
        import tomllib
        fall = tomllib.loads(toml).get("fall", {})
        if "axis_map" in fall:
            rpy = fall.get("mount_rpy_rad", [0, 0, 0])
            return body_from_sensor(fall["axis_map"], rpy), \
                f"axis_map \"{fall['axis_map']}\", mount_rpy_rad {rpy} (config [fall])"
    raise ValueError("no imu_mounting metadata (nor fall.axis_map in the config metadata): the "
                     "IMU's frame is unknown")


def split_of(walker_id: str, patient_id: str) -> tuple[str, str, str]:
    """(subject, split, the rule that decided it)."""
    if SISFALL_ID.match(patient_id):
        if patient_id in VALIDATION:
            return patient_id, "validation", f"SisFall subject {patient_id}: its split"
        if patient_id in TEST:
            return patient_id, "test", f"SisFall subject {patient_id}: its split"
        if patient_id in SISFALL_TRAIN:
            return patient_id, "train", f"SisFall subject {patient_id}: its split"
        return patient_id, "test", (f"SisFall subject {patient_id}, kept aside from the model's "
                                    "split: test (never trained on)")
    key = f"{walker_id}\0{patient_id}".encode()
    h = int.from_bytes(hashlib.sha256(key).digest()[:8], "big") % 100
    split = next(name for bound, name in HASH_SPLIT if h < bound)
    return f"{walker_id}/{patient_id}", split, f"hash of (walker, patient) {h} of 100: {split}"


def _subtract(pieces: list, cut: tuple) -> list:
    lo, hi = cut
    out = []
    for a, b in pieces:
        if hi <= a or lo >= b:
            out.append((a, b))
            continue
        if lo > a:
            out.append((a, lo))
        if hi < b:
            out.append((hi, b))
    return out


def resample(t_ns: np.ndarray, body: np.ndarray, start_ns: int, end_ns: int) -> np.ndarray:
    """(N, 6) at 200 Hz: the mean of the samples in each 5 ms bin [start + k · 5 ms, …) up to
    the bin of the last sample ≤ end; an empty bin holds the previous (the first, the next)."""
    sel = (t_ns >= start_ns) & (t_ns <= end_ns)
    t, v = t_ns[sel], body[sel]
    k = (t - start_ns) // BIN_NS
    n = int(k[-1]) + 1
    sums = np.zeros((n, 6))
    np.add.at(sums, k, v)
    counts = np.bincount(k, minlength=n).astype(np.float64)
    have = counts > 0
    out = np.zeros((n, 6))
    out[have] = sums[have] / counts[have, None]
    idx = np.where(have, np.arange(n), -1)
    idx = np.maximum.accumulate(idx)
    first = int(np.argmax(have))
    idx[idx < 0] = first
    return out[idx]


def read_recording(path: str, rel: str) -> dict:
    """{"summary": what the report says of it, "trials": dataset.py trial dicts}."""
    notes: list[str] = []
    summ: dict = {"file": rel, "notes": notes, "trials": 0, "falls": 0}
    try:
        f = mcap.read(path, topics={IMU_TOPIC, MARKS_TOPIC})
    except mcap.McapCorrupt as e:
        if e.partial is None:
            raise
        f = e.partial
        notes.append(f"corrupt at byte {e.offset} ({e.what}): read up to it")
        summ["corrupt"] = {"offset": e.offset, "what": e.what}
    if f.truncated:
        notes.append(f"truncated at byte {f.truncated[0]} ({f.truncated[1]}): read up to its last "
                     f"complete chunk ({f.chunks} chunks)")
        summ["truncated"] = {"offset": f.truncated[0], "what": f.truncated[1]}
    md = f.metadata.get("walkerd", {})
    walker_id, patient_id = md.get("walker_id", ""), md.get("patient_id", "")
    if not walker_id:
        notes.append("no walker_id in the walkerd metadata: taken as walker \"\"")
    if not patient_id:
        notes.append("no patient_id in the walkerd metadata: one unknown patient of this walker")
    subject, split, rule = split_of(walker_id, patient_id)
    summ.update(walker_id=walker_id, patient_id=patient_id, subject=subject, split=split,
                split_rule=rule)
    imu = f.topic(IMU_TOPIC)
    marks = [m.data for m in f.topic(MARKS_TOPIC)]
    summ["marks"] = [{"label": m.get("label"), "at_s": m.get("at_s"), "t_s": m.get("t_s")}
                     for m in marks]
    summ["imu_samples"] = len(imu)
    if len(imu) < 2:
        notes.append(f"{len(imu)} samples on {IMU_TOPIC}: nothing to train on")
        summ["use"] = "nothing"
        return {"summary": summ, "trials": []}
    try:
        rot, how = mounting_of(f.metadata)
    except ValueError as e:
        notes.append(f"{e}: left out")
        summ["use"] = "nothing"
        return {"summary": summ, "trials": []}
    summ["mounting"] = how
    t_ns = np.array([m.log_time for m in imu], dtype=np.int64)
    raw = np.array([[m.data[k] for k in ("ax", "ay", "az", "gx", "gy", "gz")] for m in imu],
                   dtype=np.float64)
    seq = np.array([m.data.get("seq", i) for i, m in enumerate(imu)], dtype=np.int64)
    summ["imu_lost"] = int(seq[-1] - seq[0] + 1 - len(seq))
    if summ["imu_lost"]:
        notes.append(f"{summ['imu_lost']} IMU samples lost (gaps in seq)")
    bad = ~np.isfinite(raw).all(axis=1)
    if bad.any():
        notes.append(f"{int(bad.sum())} IMU samples not finite: left out")
        t_ns, raw = t_ns[~bad], raw[~bad]
    order = np.argsort(t_ns, kind="stable")
    if (order != np.arange(len(order))).any():
        notes.append("IMU time stamps not in order: sorted")
        t_ns, raw = t_ns[order], raw[order]
    body = np.concatenate([raw[:, 0:3] @ rot.T, raw[:, 3:6] @ rot.T], axis=1)
    acc2 = (body[:, 0:3] ** 2).sum(axis=1)
    summ["duration_s"] = round((t_ns[-1] - t_ns[0]) * 1e-9, 3)

    # Pieces of usable signal: split at gaps, then the marks' cuts.
    pieces = []
    gaps = np.nonzero(np.diff(t_ns) > MAX_GAP_NS)[0]
    a = 0
    for g in gaps:
        pieces.append((int(t_ns[a]), int(t_ns[g])))
        a = g + 1
    pieces.append((int(t_ns[a]), int(t_ns[-1])))
    if len(gaps):
        notes.append(f"{len(gaps)} IMU gaps over {MAX_GAP_NS / 1e9} s: cut there")
    impacts = []
    for m in sorted(marks, key=lambda m: float(m.get("at_s", math.nan))):
        label, at = m.get("label"), m.get("at_s")
        if label not in LABELS or not isinstance(at, (int, float)) or not math.isfinite(at):
            notes.append(f"mark {m}: not a known label at a finite at_s, ignored")
            continue
        at_ns = int(round(at * 1e9))
        if m.get("patient_id", patient_id) != patient_id:
            notes.append(f"mark at {at:.3f} s names patient {m.get('patient_id')!r}, the "
                         f"recording {patient_id!r}: the recording's is used")
        if label == "no-fall":
            continue
        if label == "fall":
            lo, hi = at_ns + IMPACT_SEARCH_NS[0], at_ns + IMPACT_SEARCH_NS[1]
            win = np.nonzero((t_ns >= lo) & (t_ns <= hi))[0]
            if len(win) == 0:
                notes.append(f"fall at {at:.3f} s: no IMU samples near it, cut out like a "
                             "near-fall")
            elif impacts and at_ns + IMPACT_SEARCH_NS[0] < impacts[-1][1] + FALL_AFTER_NS:
                notes.append(f"fall at {at:.3f} s: within {FALL_AFTER_NS / 1e9:.0f} s of the "
                             "previous fall's impact, taken as the same fall")
                continue
            else:
                i = int(win[np.argmax(acc2[win])])
                impacts.append((at_ns, int(t_ns[i]), math.sqrt(acc2[i]) / sisfall.G))
                continue
        pieces = _subtract(pieces, (at_ns - NEAR_FALL_CUT_NS[0], at_ns + NEAR_FALL_CUT_NS[1]))
    # Each fall: its trial ends FALL_AFTER after the impact; what follows is activity.
    segments = []  # (start, end, impact or None)
    for a, b in pieces:
        cuts = sorted(imp for _, imp, _ in impacts if a <= imp <= b)
        for imp in cuts:
            end = min(imp + FALL_AFTER_NS, b)
            segments.append((a, end, imp))
            a = end
        if a < b:
            segments.append((a, b, None))
    for at_ns, imp, _ in impacts:
        if not any(s[2] == imp for s in segments):
            notes.append(f"fall at {at_ns / 1e9:.3f} s: its impact lies in a part cut out "
                         "(a gap or a near-fall), left out")
    marked = bool(marks)
    trials = []
    segs = []
    for i, (a, b, imp) in enumerate(segments):
        start = -(-a // PERIOD_NS) * PERIOD_NS  # up to the 20 ms grid, as the resampler's
        if b - start < MIN_SEGMENT_NS or (imp is not None and imp < start):
            if imp is not None:
                notes.append(f"fall with impact at {imp / 1e9:.3f} s: too little before it, "
                             "left out")
            continue
        imu200 = resample(t_ns, body, start, b)
        x = sisfall.block_average(imu200, 4)
        if len(x) < 2:
            continue
        fall = imp is not None
        impact_ns = ((imp - start) // BIN_NS) * BIN_NS if fall else None
        if fall and impact_ns >= (len(x) + 1) * PERIOD_NS:
            notes.append(f"fall with impact at {imp / 1e9:.3f} s: no model step after it, "
                         "left out")
            continue
        act = "REC:fall" if fall else "REC:activity" if marked else "REC:unmarked"
        trials.append({"subject": subject, "activity": act, "file": f"{rel}#{i}", "fall": fall,
                       "x": x.astype(np.float64), "impact_ns": impact_ns, "bad_lines": 0,
                       "source": "recordings", "split": split, "recording": rel,
                       "walker_id": walker_id, "patient_id": patient_id,
                       "start_s": start / 1e9})
        seg = {"start_s": start / 1e9, "end_s": b / 1e9, "steps": len(x), "fall": fall}
        if fall:
            at_ns, _, peak_g = next(v for v in impacts if v[1] == imp)
            seg.update(impact_s=imp / 1e9, mark_at_s=at_ns / 1e9,
                       impact_after_mark_s=round((imp - at_ns) / 1e9, 3),
                       peak_g=round(peak_g, 2))
        segs.append(seg)
    summ["segments"] = segs
    summ["trials"] = len(trials)
    summ["falls"] = sum(t["fall"] for t in trials)
    if not marked:
        summ["use"] = "activity (negative) windows only: no marks"
        notes.append("no marks: activity (negative) windows only")
    elif summ["falls"]:
        summ["use"] = "falls and activity"
    else:
        summ["use"] = "activity (negative) windows only: " + \
            ", ".join(sorted({m.get("label", "?") for m in marks})) + " marks"
    return {"summary": summ, "trials": trials}


def recording_files(root: str) -> list[str]:
    if os.path.isfile(root):
        return [root]
    return sorted(glob.glob(os.path.join(root, "**", "*.mcap"), recursive=True))


def load(root: str, report=print) -> tuple[list[dict], list[dict]]:
    """(trials, per-recording summaries) of every recording under `root`; a file that is not an
    MCAP file is reported and left out."""
    files = recording_files(root)
    if not files:
        raise SystemExit(f"recordings: no *.mcap under {root}")
    trials, summaries = [], []
    for path in files:
        rel = os.path.relpath(path, root) if os.path.isdir(root) else os.path.basename(path)
        try:
            r = read_recording(path, rel)
        except mcap.McapError as e:
            report(f"recordings: {rel}: {e}: left out")
            summaries.append({"file": rel, "use": "nothing", "notes": [str(e)]})
            continue
        s = r["summary"]
        trials.extend(r["trials"])
        summaries.append(s)
        marks = ", ".join(f"{m['label']} at {m['at_s']:.2f} s" for m in s["marks"]) or "no marks"
        report(f"recordings: {rel}: walker {s['walker_id']!r} patient {s['patient_id']!r} → "
               f"{s['split']} ({s['split_rule']}); {s.get('duration_s', 0):.1f} s, {marks}; "
               f"{s['trials']} trials ({s['falls']} falls): {s['use']}" +
               "".join(f"; {n}" for n in s["notes"] if not n.startswith("no marks")))
    return trials, summaries


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: recordings.py DIR")
    ts, _ = load(sys.argv[1])
    print(f"{len(ts)} trials, {sum(t['fall'] for t in ts)} falls")
