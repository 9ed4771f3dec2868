"""The fall-model file (docs/fall_predictor.md, "Model file"): written here, read by
src/app/fall_model_file.cpp. Little-endian throughout. Format 2 (issue 14); format 1 (six raw
inputs, a 128-byte header) is refused by the reader, naming both versions.

    offset size  field
    0      8     magic "WALKFALL"
    8      2     u16 format version (2)
    10     2     u16 header size in bytes (192): the weights start here
    12     2     u16 inputs (10)         14  2  u16 hidden1      16  2  u16 hidden2
    18     2     u16 attention dim       20  2  u16 window W (model steps)   22  2  u16 classes (2)
    24     2     u16 feature set (1: features.py)                26  2  reserved, zero
    28     4     f32 model rate (Hz)
    32     4     f32 alarm threshold     36  4  f32 debounce (s)
    40     4     f32 release threshold   44  4  f32 release time (s)
    48     40    f32 input mean[10]      88  40 f32 input std[10]
    128    4     f32 tilt time constant (s)
    132    4     u32 number of float32 weights that follow the header
    136    4     u32 bytes of UTF-8 metadata (JSON) that follow the weights
    140    52    reserved, zero
    192    4·n   weights, float32, in the order of WEIGHT_ORDER, each row-major
    …      m     metadata
    end−4  4     u32 CRC-32 (IEEE 802.3, as zlib's crc32) of every byte before it
"""
from __future__ import annotations

import json
import struct
import zlib

import numpy as np

from . import features

MAGIC = b"WALKFALL"
VERSION = 2
HEADER_BYTES = 192
_HEADER = struct.Struct("<8s10H5f10f10ffII")


def weight_order(net) -> list[tuple[str, np.ndarray]]:
    """(name, float32 array) in file order. LSTM gate rows are PyTorch's i, f, g, o; the two
    PyTorch biases of a layer are stored summed (b_ih + b_hh)."""
    def f32(t):
        return t.detach().cpu().numpy().astype(np.float32)

    out = []
    for name, lstm in (("lstm1", net.lstm1), ("lstm2", net.lstm2)):
        out.append((f"{name}.w_ih", f32(lstm.weight_ih_l0)))
        out.append((f"{name}.w_hh", f32(lstm.weight_hh_l0)))
        out.append((f"{name}.bias", f32(lstm.bias_ih_l0) + f32(lstm.bias_hh_l0)))
    out.append(("attention.w_q", f32(net.wq.weight)))
    out.append(("attention.w_k", f32(net.wk.weight)))
    out.append(("attention.w_v", f32(net.wv.weight)))
    out.append(("fc.weight", f32(net.fc.weight)))
    out.append(("fc.bias", f32(net.fc.bias)))
    return out


def write(path: str, net, rate_hz: float, mean, std, alarm: dict, metadata: dict) -> bytes:
    weights = np.concatenate([a.reshape(-1) for _, a in weight_order(net)]).astype("<f4")
    meta = json.dumps(metadata, sort_keys=True, separators=(",", ":")).encode("utf-8")
    header = _HEADER.pack(MAGIC, VERSION, HEADER_BYTES, net.n_in, net.hidden1, net.hidden2,
                          net.attention, net.window, 2, features.FEATURE_SET, 0, rate_hz,
                          alarm["threshold"], alarm["debounce_s"], alarm["release_threshold"],
                          alarm["release_s"], *[float(v) for v in mean], *[float(v) for v in std],
                          features.TILT_TAU_S, weights.size, len(meta))
    assert len(header) == 140, len(header)
    header += b"\0" * (HEADER_BYTES - len(header))
    body = header + weights.tobytes() + meta
    blob = body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)
    with open(path, "wb") as f:
        f.write(blob)
    return blob


def stored_normalisation(mean, std) -> tuple[np.ndarray, np.ndarray]:
    """The mean and std exactly as the file stores them (float32), as float64 for numpy."""
    return (np.asarray(mean, dtype=np.float32).astype(np.float64),
            np.asarray(std, dtype=np.float32).astype(np.float64))
