"""The fall-model file (docs/fall_predictor.md, "Model file"): written here, read by
src/app/fall_model_file.cpp. Little-endian throughout. Format 3 (issue 21); formats 1 (six raw
inputs) and 2 (issue 14: one operating point) are refused by the reader, naming both versions.

    offset size  field
    0      8     magic "WALKFALL"
    8      2     u16 format version (3)
    10     2     u16 header size in bytes (256): the weights start here
    12     2     u16 inputs (10)         14  2  u16 hidden1      16  2  u16 hidden2
    18     2     u16 attention dim       20  2  u16 window W (model steps)   22  2  u16 classes (2)
    24     2     u16 feature set (1: features.py)
    26     2     u16 convolution channels (0: no front end)      28  2  u16 convolution kernel
    30     2     u16 ensemble members (≥ 1)
    32     4     f32 model rate (Hz)
    36     16    f32 × 4 FALL_GUARD's operating point: threshold, debounce (s), release
                 threshold, release time (s)
    52     16    f32 × 4 CAUTION's operating point, the same four (threshold below FALL_GUARD's)
    68     40    f32 input mean[10]      108 40 f32 input std[10]
    148    4     f32 tilt time constant (s)
    152    4     u32 number of float32 weights that follow the header
    156    4     u32 bytes of UTF-8 metadata (JSON) that follow the weights
    160    96    reserved, zero
    256    4·n   weights, float32: each member's block in member order, each in the order of
                 weight_order(), each array row-major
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
VERSION = 3
HEADER_BYTES = 256
_HEADER = struct.Struct("<8s12Hf4f4f10f10ffII")


def weight_order(net) -> list[tuple[str, np.ndarray]]:
    """(name, float32 array) in file order. LSTM gate rows are PyTorch's i, f, g, o; the two
    PyTorch biases of a layer are stored summed (b_ih + b_hh)."""
    def f32(t):
        return t.detach().cpu().numpy().astype(np.float32)

    out = []
    if net.conv_channels:
        out.append(("conv.weight", f32(net.conv.weight)))  # (C, In, K)
        out.append(("conv.bias", f32(net.conv.bias)))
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


def _point(alarm: dict) -> list[float]:
    return [alarm["threshold"], alarm["debounce_s"], alarm["release_threshold"],
            alarm["release_s"]]


def write(path: str, ensemble, rate_hz: float, mean, std, guard: dict, caution: dict,
          metadata: dict) -> bytes:
    """`ensemble`: a model.FallEnsemble (its members' calibration folded in)."""
    members = list(ensemble.members)
    weights = np.concatenate([a.reshape(-1) for net in members
                              for _, a in weight_order(net)]).astype("<f4")
    meta = json.dumps(metadata, sort_keys=True, separators=(",", ":")).encode("utf-8")
    net = members[0]
    header = _HEADER.pack(MAGIC, VERSION, HEADER_BYTES, net.n_in, net.hidden1, net.hidden2,
                          net.attention, net.window, 2, features.FEATURE_SET, net.conv_channels,
                          net.conv_kernel, len(members), rate_hz, *_point(guard),
                          *_point(caution), *[float(v) for v in mean], *[float(v) for v in std],
                          features.TILT_TAU_S, weights.size, len(meta))
    assert len(header) == 160, len(header)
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


_HEADER_V2 = struct.Struct("<8s10H5f10f10ffII")


def read(path: str) -> dict:
    """A model file of format 2 or 3 back into a model.FallEnsemble and its parameters (for
    tools: re-scoring a shipped model, rebuilding a file). The CRC is checked."""
    import torch

    from .model import FallEnsemble, FallNet

    blob = open(path, "rb").read()
    if blob[:8] != MAGIC:
        raise ValueError(f"{path}: not a walkerd fall-model file")
    if zlib.crc32(blob[:-4]) & 0xFFFFFFFF != struct.unpack("<I", blob[-4:])[0]:
        raise ValueError(f"{path}: CRC mismatch")
    version = struct.unpack("<H", blob[8:10])[0]
    if version == 2:
        f = _HEADER_V2.unpack(blob[:_HEADER_V2.size])
        n_in, h1, h2, att, win, _, fs, _, rate = f[3:12]
        conv, kernel, members = 0, 0, 1
        points = {"guard": list(f[12:16])}
        mean, std = f[16:26], f[26:36]
        n_weights, n_meta, header = f[37], f[38], 192
    elif version == VERSION:
        f = _HEADER.unpack(blob[:_HEADER.size])
        n_in, h1, h2, att, win, _, fs, conv, kernel, members, rate = f[3:14]
        points = {"guard": list(f[14:18]), "caution": list(f[18:22])}
        mean, std = f[22:32], f[32:42]
        n_weights, n_meta, header = f[43], f[44], HEADER_BYTES
    else:
        raise ValueError(f"{path}: format version {version}")
    flat = np.frombuffer(blob[header:header + 4 * n_weights], dtype="<f4")
    nets, at = [], 0
    for _ in range(members):
        net = FallNet(n_in, h1, h2, att, win, conv, kernel or 5)
        for name, a in weight_order(net):
            n = a.size
            value = torch.from_numpy(flat[at:at + n].reshape(a.shape).copy())
            at += n
            obj, attr = name.split(".")
            if obj in ("lstm1", "lstm2"):
                lstm = getattr(net, obj)
                with torch.no_grad():
                    if attr == "bias":  # stored summed: b_ih carries it, b_hh is zero
                        lstm.bias_ih_l0.copy_(value)
                        lstm.bias_hh_l0.zero_()
                    else:
                        getattr(lstm, f"weight_{attr[2:]}_l0").copy_(value)
            else:
                module = {"attention": None, "fc": net.fc, "conv": getattr(net, "conv", None)}[obj]
                if obj == "attention":
                    module = {"w_q": net.wq, "w_k": net.wk, "w_v": net.wv}[attr]
                    attr = "weight"
                with torch.no_grad():
                    getattr(module, attr).copy_(value)
        nets.append(net)
    names = ("threshold", "debounce_s", "release_threshold", "release_s")
    return {"version": version, "ensemble": FallEnsemble(nets), "rate_hz": rate,
            "feature_set": fs, "mean": np.array(mean, dtype=np.float64),
            "std": np.array(std, dtype=np.float64),
            "points": {k: dict(zip(names, (float(x) for x in v))) for k, v in points.items()},
            "metadata": json.loads(blob[header + 4 * n_weights:header + 4 * n_weights + n_meta])}
