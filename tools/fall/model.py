"""The fall network of SPEC §4 (paper 000 §3.1) in PyTorch, trained as it streams.

LSTM layer 1 → LSTM layer 2 → scaled dot-product attention over the layer-2 outputs of the last
W steps (query from the newest output) → fully connected → softmax(2).

Every output at step t depends only on steps ≤ t and sees at most W outputs of layer 2, exactly
as the C++ streaming step does (include/walker/predict/fall_network.hpp): training on whole
sequences is then the same computation as streaming one step per sample, and at the start of a
sequence (t < W − 1) the attention runs over the t + 1 outputs that exist, as the C++ ring
buffer does before it is full.
"""
from __future__ import annotations

import math

import torch
from torch import nn


class FallNet(nn.Module):
    def __init__(self, n_in: int = 6, hidden1: int = 32, hidden2: int = 32, attention: int = 32,
                 window: int = 25, conv: int = 0, kernel: int = 5):
        super().__init__()
        self.n_in, self.hidden1, self.hidden2 = n_in, hidden1, hidden2
        self.attention, self.window = attention, window
        # Optional convolutional front end (issue 21): a causal 1-D convolution over the last
        # `kernel` normalised inputs, ReLU, feeding layer 1. Before the sequence start its
        # inputs are zero (the training mean), as in the C++ ring buffer after a reset.
        self.conv_channels, self.conv_kernel = conv, kernel if conv else 0
        if conv:
            self.conv = nn.Conv1d(n_in, conv, kernel)
        self.lstm1 = nn.LSTM(conv or n_in, hidden1, batch_first=True)
        self.lstm2 = nn.LSTM(hidden1, hidden2, batch_first=True)
        self.wq = nn.Linear(hidden2, attention, bias=False)
        self.wk = nn.Linear(hidden2, attention, bias=False)
        self.wv = nn.Linear(hidden2, attention, bias=False)
        self.fc = nn.Linear(attention, 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x: (B, T, n_in) normalised inputs → logits (B, T, 2)."""
        if self.conv_channels:
            xc = nn.functional.pad(x.transpose(1, 2), (self.conv_kernel - 1, 0))
            x = torch.relu(self.conv(xc)).transpose(1, 2)
        h1, _ = self.lstm1(x)
        h2, _ = self.lstm2(h1)
        return self.fc(windowed_attention(self.wq(h2), self.wk(h2), self.wv(h2), self.window))

    def probability(self, x: torch.Tensor) -> torch.Tensor:
        """P(fall imminent) per step, (B, T)."""
        return torch.softmax(self.forward(x), dim=-1)[..., 1]


class FallEnsemble(nn.Module):
    """Members trained from different seeds, run side by side (issue 21). With the calibration
    folded into each member (calibration.fold_ensemble), P = σ(Σ_m (z₁ − z₀)_m): the members'
    log-odds summed in member order in float32, as include/walker/predict/fall_ensemble.hpp
    does. One member is the single network."""

    def __init__(self, members: list[FallNet]):
        super().__init__()
        self.members = nn.ModuleList(members)
        first = members[0]
        for name in ("n_in", "hidden1", "hidden2", "attention", "window", "conv_channels",
                     "conv_kernel"):
            setattr(self, name, getattr(first, name))

    def log_odds(self, x: torch.Tensor) -> torch.Tensor:
        z = None
        for m in self.members:
            logits = m(x)
            zm = logits[..., 1] - logits[..., 0]
            z = zm if z is None else z + zm
        return z

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """logits (B, T, 2) = (0, Σ_m log-odds): the same softmax as one network."""
        z = self.log_odds(x)
        return torch.stack([torch.zeros_like(z), z], dim=-1)

    def probability(self, x: torch.Tensor) -> torch.Tensor:
        return 1.0 / (1.0 + torch.exp(-self.log_odds(x)))


def windowed_attention(q: torch.Tensor, k: torch.Tensor, v: torch.Tensor,
                       window: int) -> torch.Tensor:
    """Causal attention of each step's query over the keys/values of its last `window` steps.

    score_i = q·k_i/√d, output = Σ softmax(score)_i v_i (SPEC §4); steps before the sequence
    start are masked out, not zero-padded, so short histories match the C++ ring buffer.
    Computed in blocks of `window` queries against the 2·window − 1 keys they can see (a banded
    product), which keeps training memory at O(T·d) instead of O(T·d·W).
    """
    b, t, d = q.shape
    c = window  # queries per block
    n = (t + c - 1) // c
    tp = n * c
    q = nn.functional.pad(q, (0, 0, 0, tp - t))
    # W − 1 steps of history before the first block, then pad to whole blocks.
    k = nn.functional.pad(k, (0, 0, window - 1, tp - t))
    v = nn.functional.pad(v, (0, 0, window - 1, tp - t))
    span = c + window - 1
    kb = k.unfold(1, span, c)  # (B, n, d, span): block j sees steps jc − W + 1 … jc + c − 1
    vb = v.unfold(1, span, c)
    qb = q.reshape(b, n, c, d)
    scores = torch.einsum("bncd,bnds->bncs", qb, kb) / math.sqrt(d)
    # Query i of block j is step jc + i; key s is step jc − W + 1 + s. Visible when
    # 0 ≤ (query step − key step) ≤ W − 1 and the key step is ≥ 0.
    i = torch.arange(c, device=q.device).view(1, c, 1)
    s_ = torch.arange(span, device=q.device).view(1, 1, span)
    j = torch.arange(n, device=q.device).view(n, 1, 1)
    lag = i + window - 1 - s_
    key_step = j * c - window + 1 + s_
    hidden = (lag < 0) | (lag > window - 1) | (key_step < 0)
    scores = scores.masked_fill(hidden.unsqueeze(0), float("-inf"))
    weights = torch.softmax(scores, dim=-1)
    out = torch.einsum("bncs,bnds->bncd", weights, vb).reshape(b, tp, d)
    return out[:, :t]


def reference_attention(q: torch.Tensor, k: torch.Tensor, v: torch.Tensor,
                        window: int) -> torch.Tensor:
    """The same attention written step by step, as the C++ ring buffer computes it (for tests)."""
    b, t, d = q.shape
    out = torch.empty_like(q)
    for step in range(t):
        lo = max(0, step - window + 1)
        scores = torch.einsum("bd,bsd->bs", q[:, step], k[:, lo:step + 1]) / math.sqrt(d)
        out[:, step] = torch.einsum("bs,bsd->bd", torch.softmax(scores, -1), v[:, lo:step + 1])
    return out
