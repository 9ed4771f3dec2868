#!/usr/bin/python3
"""Checks of tools/fall/mcap.py (the trainer's MCAP reader) and tools/fall/recordings.py (the
recordings as fall-model trials) on files this script writes itself with a minimal MCAP writer
(below; the spec's records, uncompressed or zstd chunks). CTest: cli.fall_mcap_reader_and_recordings.

    /usr/bin/python3 tests/fall/recordings_checks.py

Exit 0 when every check holds, 1 naming the first that does not, 77 (skipped) without numpy.
The zstd checks are skipped, saying so, without python3-zstandard.
"""
from __future__ import annotations

import json
import math
import os
import struct
import sys
import tempfile
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools"))
try:
    import numpy as np
except ImportError:
    print("SKIPPED: recordings_checks.py needs numpy (python3-numpy)")
    sys.exit(77)
from fall import mcap, recordings  # noqa: E402

try:
    import zstandard
except ImportError:
    zstandard = None

MAGIC = b"\x89MCAP0\r\n"


def _s(text: str) -> bytes:
    b = text.encode()
    return struct.pack("<I", len(b)) + b


def _map(d: dict) -> bytes:
    body = b"".join(_s(k) + _s(v) for k, v in sorted(d.items()))
    return struct.pack("<I", len(body)) + body


def _rec(op: int, content: bytes) -> bytes:
    return struct.pack("<BQ", op, len(content)) + content


class Writer:
    """Magic, header, schemas, channels and metadata at once; chunks of `chunk_messages`
    messages, each followed by its message index; on close the data end (with its CRC), a
    summary (schemas, channels, statistics, chunk indexes), the footer (summary CRC), magic."""

    def __init__(self, path: str, compression: str = "", chunk_messages: int = 200):
        self.path, self.compression, self.per_chunk = path, compression, chunk_messages
        self.buf = bytearray(MAGIC) + _rec(0x01, _s("") + _s("recordings_checks"))
        self.schemas, self.channels, self.pending, self.chunk_index = [], [], [], []
        self.seq: dict = {}

    def channel(self, topic: str, schema: str) -> int:
        sid = len(self.schemas) + 1
        rec = _rec(0x03, struct.pack("<H", sid) + _s(schema) + _s("jsonschema") +
                   _s('{"type": "object"}'))
        self.schemas.append(rec)
        self.buf += rec
        cid = len(self.channels) + 1
        rec = _rec(0x04, struct.pack("<HH", cid, sid) + _s(topic) + _s("json") + _map({}))
        self.channels.append(rec)
        self.buf += rec
        return cid

    def metadata(self, name: str, md: dict):
        self.buf += _rec(0x0C, _s(name) + _map(md))

    def message(self, cid: int, t_ns: int, data: dict):
        seq = self.seq.get(cid, 0)
        self.seq[cid] = seq + 1
        self.pending.append((cid, t_ns, struct.pack("<HIQQ", cid, seq, t_ns, t_ns) +
                             json.dumps(data).encode()))
        if len(self.pending) >= self.per_chunk:
            self.flush()

    def flush(self):
        if not self.pending:
            return
        raw = bytearray()
        index: dict = {}
        for cid, t, content in self.pending:
            index.setdefault(cid, []).append((t, len(raw)))
            raw += _rec(0x05, content)
        data = bytes(raw) if self.compression == "" else \
            zstandard.ZstdCompressor().compress(bytes(raw))
        t0, t1 = min(p[1] for p in self.pending), max(p[1] for p in self.pending)
        start = len(self.buf)
        self.buf += _rec(0x06, struct.pack("<QQQI", t0, t1, len(raw), zlib.crc32(raw)) +
                         _s(self.compression) + struct.pack("<Q", len(data)) + data)
        chunk_len = len(self.buf) - start
        for cid, entries in index.items():
            arr = b"".join(struct.pack("<QQ", t, o) for t, o in entries)
            self.buf += _rec(0x07, struct.pack("<HI", cid, len(arr)) + arr)
        self.chunk_index.append(_rec(0x08, struct.pack("<QQQQ", t0, t1, start, chunk_len) +
                                     struct.pack("<I", 0) + struct.pack("<QQ", 0, 0) +
                                     _s(self.compression) +
                                     struct.pack("<QQ", len(data), len(raw))))
        self.pending = []

    def close(self) -> bytes:
        self.flush()
        self.buf += _rec(0x0F, struct.pack("<I", zlib.crc32(self.buf)))
        summary_start = len(self.buf)
        for r in self.schemas + self.channels + self.chunk_index:
            self.buf += r
        footer = struct.pack("<BQ", 0x02, 20) + struct.pack("<QQ", summary_start, 0)
        crc = zlib.crc32(bytes(self.buf[summary_start:]) + footer)
        self.buf += footer + struct.pack("<I", crc) + MAGIC
        with open(self.path, "wb") as f:
            f.write(self.buf)
        return bytes(self.buf)


def write_recording(path: str, t_s: np.ndarray, body: np.ndarray, marks: list, walker_id: str,
                    patient_id: str, axis_map: str = "x y z", rpy=(0.0, 0.0, 0.0),
                    compression: str = "", lost: set = frozenset()):
    """A walkerd-like recording: body-frame samples (N, 6) at times t_s rotated into the sensor
    frame of the mounting, on /walker/imu; marks [(label, at_s)] on /walker/marks."""
    w = Writer(path, compression)
    rot = recordings.body_from_sensor(axis_map, rpy)
    imu = w.channel("/walker/imu", "walker.ImuSample")
    mk = w.channel("/walker/marks", "walker.Mark")
    cyc = w.channel("/walker/cycle", "walker.CycleRecord")
    w.metadata("walkerd", {"version": "test", "source": "sim", "walker_id": walker_id,
                           "patient_id": patient_id, "imu_rate_hz": "400", "loop_rate_hz": "100"})
    w.metadata("imu_mounting", {"axis_map": axis_map, "mount_rpy_rad": json.dumps(list(rpy))})
    sensor = np.concatenate([body[:, 0:3] @ rot, body[:, 3:6] @ rot], axis=1)  # rotᵀ · v
    for i, (t, v) in enumerate(zip(t_s, sensor)):
        if i in lost:
            continue
        w.message(imu, int(round(t * 1e9)), {"seq": i, "t_s": float(t),
                                            **dict(zip(("ax", "ay", "az", "gx", "gy", "gz"),
                                                       map(float, v))),
                                            "roll": 0.0, "pitch": 0.0, "yaw": 0.0})
        if i % 4 == 0:
            w.message(cyc, int(round(t * 1e9)), {"t_s": float(t), "mode": 1})
    for label, at in marks:
        w.message(mk, int(round((at + 0.5) * 1e9)), {"t_s": at + 0.5, "at_s": at, "label": label,
                                                    "patient_id": patient_id})
    return w.close()


def walk_and_fall(duration_s: float, fall_at_s: float | None, rate_hz: int = 400, seed: int = 0):
    """Body-frame IMU: upright walking (gravity on z, a 2 Hz sway), and from fall_at_s a fall:
    0.7 s of free fall tipping forward, an impact of 5 g, then lying on the front."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(duration_s * rate_hz)) / rate_hz
    body = np.zeros((len(t), 6))
    body[:, 2] = 9.80665 + 0.8 * np.sin(2 * math.pi * 2 * t)
    body[:, 0] = 0.5 * np.sin(2 * math.pi * 1 * t)
    body[:, 3:6] = 0.05 * rng.standard_normal((len(t), 3))
    if fall_at_s is not None:
        f = (t >= fall_at_s) & (t < fall_at_s + 0.7)
        body[f, 2] = 2.0
        body[f, 4] = 2.0
        hit = (t >= fall_at_s + 0.7) & (t < fall_at_s + 0.75)
        body[hit, 0] = 5 * 9.80665
        lie = t >= fall_at_s + 0.75
        body[lie, 0] = 9.80665
        body[lie, 2] = 0.0
    return t, body


FAILED = []


def check(cond: bool, what: str):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        FAILED.append(what)


def reader_checks(tmp: str):
    t, body = walk_and_fall(10.0, None)
    path = os.path.join(tmp, "plain.mcap")
    data = write_recording(path, t, body, [("no-fall", 3.0)], "W1", "P1")
    f = mcap.read(path)
    check(f.complete and f.truncated is None, "a closed file: complete, not truncated")
    check(len(f.topic("/walker/imu")) == len(t), f"every IMU sample read ({len(t)})")
    check(f.metadata["walkerd"]["patient_id"] == "P1", "metadata read")
    m = f.topic("/walker/imu")[123]
    check(m.log_time == int(round(t[123] * 1e9)) and m.data["seq"] == 123,
          "a message's log_time and JSON fields")
    check(f.topic("/walker/marks")[0].data["label"] == "no-fall", "the mark read")
    check({c.topic for c in f.channels.values()} == {"/walker/imu", "/walker/marks",
                                                    "/walker/cycle"}, "the channels")
    only = mcap.read(path, topics={"/walker/marks"})
    check(len(only.messages) == 1 and only.skipped.get("/walker/imu") == len(t),
          "a topic filter: the others counted, not decoded")

    # Cut off inside the 3rd chunk: the first two chunks' messages, the offset of the third.
    starts = []
    pos = len(MAGIC)
    while pos < len(data):
        op, n = struct.unpack_from("<BQ", data, pos)
        if op == 0x06:
            starts.append(pos)
        if op == 0x0F:
            break
        pos += 9 + n
    cut = os.path.join(tmp, "cut.mcap")
    with open(cut, "wb") as fh:
        fh.write(data[:starts[2] + 100])
    f = mcap.read(cut)
    check(f.truncated is not None and f.truncated[0] == starts[2] and f.chunks == 2 and
          not f.complete, f"truncated inside chunk 3: read 2 chunks, offset {starts[2]} named "
                          f"({f.truncated})")
    check(len(f.messages) == 400, "the two complete chunks' messages, no more")
    with open(cut, "wb") as fh:
        fh.write(data[:starts[2] + 4])
    check(mcap.read(cut).truncated[0] == starts[2], "cut inside a record header: its offset")

    # A flipped byte inside chunk 2's records: CRC mismatch, raised with the chunk's offset.
    bad = bytearray(data)
    bad[starts[1] + 200] ^= 0x01
    with open(cut, "wb") as fh:
        fh.write(bad)
    try:
        mcap.read(cut)
        check(False, "a corrupt chunk raises")
    except mcap.McapCorrupt as e:
        check(e.offset == starts[1] and "CRC" in e.what and e.partial.chunks == 1,
              f"a corrupt chunk raises at its offset: {e}")
    bad = bytearray(data)
    bad[starts[1]] = 0x42
    with open(cut, "wb") as fh:
        fh.write(bad)
    try:
        mcap.read(cut)
        check(False, "a bad opcode raises")
    except mcap.McapCorrupt as e:
        check(e.offset == starts[1] and "opcode 0x42" in e.what, f"a bad opcode: {e}")
    with open(cut, "wb") as fh:
        fh.write(b"not an mcap file")
    try:
        mcap.read(cut)
        check(False, "no magic raises")
    except mcap.McapCorrupt:
        check(False, "no magic: McapError, not McapCorrupt")
    except mcap.McapError as e:
        check("not an MCAP file" in str(e), "no magic: not an MCAP file")

    if zstandard is None:
        print("SKIPPED: zstd chunks (python3-zstandard is not installed)")
        return
    z = os.path.join(tmp, "zstd.mcap")
    zdata = write_recording(z, t, body, [], "W1", "P1", compression="zstd")
    f = mcap.read(z)
    check(f.complete and len(f.topic("/walker/imu")) == len(t) and len(zdata) < len(data) / 2,
          f"zstd chunks: every sample, {len(data)} → {len(zdata)} bytes")
    with open(cut, "wb") as fh:
        fh.write(zdata[:len(zdata) // 2])
    f = mcap.read(cut)
    check(f.truncated is not None and 0 < f.chunks and not f.complete,
          f"zstd, cut in half: {f.chunks} chunks read, {f.truncated}")


def recordings_checks(tmp: str):
    d = os.path.join(tmp, "recs")
    os.makedirs(os.path.join(d, "sub"))
    t, body = walk_and_fall(30.0, 20.0)
    # Mounted as SisFall's belt board (body = (z, −x, −y)) and tilted: the reader undoes it.
    write_recording(os.path.join(d, "sub", "fall.mcap"), t, body, [("fall", 20.0)], "W1", "SA06",
                    axis_map="z -x -y", rpy=(0.1, -0.2, 0.3))
    write_recording(os.path.join(d, "unmarked.mcap"), *walk_and_fall(12.0, None), [], "W1", "SA04")
    write_recording(os.path.join(d, "near.mcap"), *walk_and_fall(20.0, None),
                    [("near-fall", 10.0)], "W2", "P017", lost={1000, 1001, 1002})
    notes = []
    trials, summ = recordings.load(d, report=notes.append)
    by = {s["file"]: s for s in summ}
    fall = [x for x in trials if x["fall"]]
    check(len(fall) == 1, "one fall trial")
    ft = fall[0]
    imp_s = ft["start_s"] + ft["impact_ns"] * 1e-9
    check(abs(imp_s - 20.7) < 0.01, f"impact found after the mark: {imp_s:.3f} s")
    check(ft["split"] == "train" and ft["subject"] == "SA06", "SA06 recorded: SA06's split (train)")
    # Back in the body frame: the 50 Hz walking averages have gravity on +z, whatever the mount.
    x = ft["x"]
    check(abs(x[:500, 2].mean() - 9.80665) < 0.05 and abs(x[:500, 1].mean()) < 0.05,
          f"the mounting undone: walking z {x[:500, 2].mean():.3f} m/s², y {x[:500, 1].mean():.3f}")
    # The 50 Hz step k is the mean of the 8 raw samples of [20k, 20k + 20) ms.
    k = 100
    t0 = ft["start_s"]
    sel = (t >= t0 + k * 0.02 - 1e-9) & (t < t0 + (k + 1) * 0.02 - 1e-9)
    check(np.allclose(x[k], body[sel].mean(axis=0), atol=1e-9) and sel.sum() == 8,
          "a model step = the 20 ms mean of 8 samples at 400 Hz")
    check(abs(ft["start_s"] * 50 - round(ft["start_s"] * 50)) < 1e-9, "starts on the 20 ms grid")
    check(by[os.path.join("sub", "fall.mcap")]["falls"] == 1 and
          any(x["activity"] == "REC:activity" for x in trials if x["recording"].endswith("fall.mcap")),
          "after the fall: activity")
    u = by["unmarked.mcap"]
    check(u["use"].startswith("activity (negative) windows only") and
          "no marks" in " ".join(u["notes"]) and u["split"] == "validation",
          f"unmarked: negatives only, says so; SA04 → validation ({u['use']})")
    check(any("unmarked.mcap" in n and "no marks" in n for n in notes), "the report line says so")
    n = by["near.mcap"]
    segs = n["segments"]
    check(len(segs) == 2 and segs[0]["end_s"] <= 8.0 + 1e-9 and segs[1]["start_s"] >= 13.0 - 1e-9,
          f"near-fall: [8, 13] s cut out ({segs})")
    check(n["imu_lost"] == 3 and n["subject"] == "W2/P017" and n["split"] in
          ("train", "validation", "test"), f"lost samples counted, hash split ({n['split']})")
    check(recordings.split_of("W2", "P017") == recordings.split_of("W2", "P017"),
          "the hash split is stable")
    check(recordings.split_of("W9", "SA20")[1] == "test", "a SisFall subject kept aside: test")
    try:
        recordings.axis_map_matrix("x y -z")
        check(False, "a mirrored axis map is refused")
    except ValueError as e:
        check("mirrors" in str(e), "a mirrored axis map is refused")


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        reader_checks(tmp)
        recordings_checks(tmp)
    if FAILED:
        print(f"{len(FAILED)} checks failed; the first: {FAILED[0]}")
        return 1
    print("all checks hold")
    return 0


if __name__ == "__main__":
    sys.exit(main())
