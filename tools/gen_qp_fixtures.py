#!/usr/bin/python3
"""Reference QPs for the walker's active-set solver, solved by an independent solver (CVXOPT).

Writes tests/data/qp/random_qps.jsonl: one QP per line in the `walkerctl qp-solve` format
(SPEC §6: H, g, A, lbA, ubA, lb, ub; null = ±inf) plus "name" and "expected"
{status, x, objective}. The data are small integers, so the file stays compact and every
problem is exactly what CVXOPT solved. Kinds:

  random       H = MᵀM + δI, bounds and rows around a random feasible point, some ±inf,
               some equalities (lb = ub)
  constructed  x* and an active set chosen first (bounds active at x*, equality rows, rows
               active with λ = 0, duplicated active rows); g = −Hx* − Σ yᵢaᵢ makes x* optimal
  scaled       random, with rows and variables scaled by powers of two (up to 2^±6)
  infeasible   crossed bounds, a row no point of the box can meet, or a row twice with
               disjoint ranges: CVXOPT must not report a solution

CVXOPT's interior-point answer is polished on the active set it identifies (one equality-
constrained KKT solve): the polish is kept only if it is proven optimal (feasible to 1e-9 and
stationary to 1e-9 with multipliers of the right signs, found by bounded least squares), does
not raise the objective, and moves x by less than 1e-3 (the largest move is printed: CVXOPT's
own x is often only 1e-4 accurate where constraints are weakly active); otherwise generation fails. Constructed problems must also
agree with their known x*. Needs python3-cvxopt and python3-scipy (an optional tool: `make test` reads the
committed file and never runs this).

Usage: /usr/bin/python3 tools/gen_qp_fixtures.py [--count 520] [--seed 1] [-o FILE]
"""
import argparse
import json
import sys

import numpy as np
from scipy.optimize import lsq_linear

try:
    import cvxopt
    import cvxopt.solvers
except ImportError:  # pragma: no cover
    sys.exit("gen_qp_fixtures: needs python3-cvxopt (apt-get install python3-cvxopt)")

INF = float("inf")
MAX_N, MAX_M = 41, 220  # the default MPC QP: 4·N_c + 1 variables, 4·N_c + 6·N_p rows


def ints(rng, shape, lo, hi, zero_fraction=0.0):
    a = rng.integers(lo, hi + 1, size=shape)
    if zero_fraction > 0:
        a[rng.random(shape) < zero_fraction] = 0
    return a


def spd(rng, n):
    M = ints(rng, (n, n), -2, 2, 0.5)
    return M.T @ M + int(rng.integers(1, 4)) * np.eye(n, dtype=np.int64)


def sizes(rng, big):
    if big:
        return MAX_N, int(rng.integers(150, MAX_M + 1))
    n = int(rng.integers(1, 23))
    return n, int(rng.integers(0, min(MAX_M, 2 * n) + 1))


def around(rng, values, width, inf_fraction):
    """lo ≤ values ≤ hi with integer margins; some sides infinite; margin 0 = equality."""
    k = len(values)
    lo = values - rng.integers(0, width + 1, size=k)
    hi = values + rng.integers(0, width + 1, size=k)
    lo = lo.astype(float)
    hi = hi.astype(float)
    lo[rng.random(k) < inf_fraction] = -INF
    hi[rng.random(k) < inf_fraction] = INF
    return lo, hi


def random_qp(rng, big):
    n, m = sizes(rng, big)
    H = spd(rng, n)
    x0 = ints(rng, n, -3, 3)
    A = ints(rng, (m, n), -3, 3, 0.6)
    lb, ub = around(rng, x0, 3, 0.3)
    lbA, ubA = around(rng, A @ x0, 4, 0.4)
    g = ints(rng, n, -25, 25)
    return dict(H=H, g=g, A=A, lbA=lbA, ubA=ubA, lb=lb, ub=ub)


def constructed_qp(rng, big):
    n, m = sizes(rng, big)
    m = max(m, 2)
    H = spd(rng, n)
    x = ints(rng, n, -3, 3)
    A = ints(rng, (m, n), -3, 3, 0.6)
    ax = A @ x
    lb, ub = around(rng, x, 3, 0.2)
    lbA, ubA = around(rng, ax, 4, 0.3)
    lb[lb == x] -= 1  # only the chosen bounds are active
    ub[ub == x] += 1
    lbA[lbA == ax] -= 1
    ubA[ubA == ax] += 1
    y = np.zeros(n + m, dtype=np.int64)  # signed multipliers, > 0 at an upper side
    for i in rng.choice(n, size=int(rng.integers(0, n // 2 + 1)), replace=False):
        lam = int(rng.integers(0, 4))  # λ = 0: weakly active, the degenerate case
        if rng.random() < 0.5:
            ub[i] = x[i]
            y[i] = lam
        else:
            lb[i] = x[i]
            y[i] = -lam
    for r in rng.choice(m, size=int(rng.integers(1, min(m, n) + 1)), replace=False):
        kind = rng.random()
        if kind < 0.3:
            lbA[r] = ubA[r] = ax[r]
            y[n + r] = int(rng.integers(-3, 4))
        elif kind < 0.65:
            ubA[r] = ax[r]
            y[n + r] = int(rng.integers(0, 4))
        else:
            lbA[r] = ax[r]
            y[n + r] = -int(rng.integers(0, 4))
    # Duplicate some active rows (scaled copies too): redundant constraints at the optimum.
    dup = [r for r in range(m) if lbA[r] == ax[r] or ubA[r] == ax[r]]
    extra_rows, extra_lo, extra_hi = [], [], []
    for r in dup[: int(rng.integers(0, 4))]:
        s = int(rng.choice([1, 2, -1]))
        extra_rows.append(s * A[r])
        lo, hi = (lbA[r], ubA[r]) if s > 0 else (-ubA[r], -lbA[r])
        extra_lo.append(s * lo if s > 0 else lo)
        extra_hi.append(s * hi if s > 0 else hi)
    if extra_rows and m + len(extra_rows) <= MAX_M:
        A = np.vstack([A, np.array(extra_rows)])
        lbA = np.concatenate([lbA, extra_lo])
        ubA = np.concatenate([ubA, extra_hi])
        y = np.concatenate([y, np.zeros(len(extra_rows), dtype=np.int64)])
    g = -(H @ x) - y[:n] - A.T @ y[n:]
    return dict(H=H, g=g, A=A, lbA=lbA, ubA=ubA, lb=lb, ub=ub), x


def scaled_qp(rng, big):
    qp = random_qp(rng, big)
    n, m = len(qp["g"]), len(qp["lbA"])
    s = 2 ** rng.integers(0, 4, size=n)  # x = S x̃: H̃ = SHS, g̃ = Sg, Ã = AS, bounds ÷ S
    r = 2 ** rng.integers(0, 7, size=m)  # rows × r
    qp["H"] = qp["H"] * np.outer(s, s)
    qp["g"] = qp["g"] * s
    qp["A"] = qp["A"] * s[None, :] * r[:, None]
    qp["lbA"] = qp["lbA"] * r
    qp["ubA"] = qp["ubA"] * r
    qp["lb"] = qp["lb"] / s
    qp["ub"] = qp["ub"] / s
    return qp


def infeasible_qp(rng, big):
    qp = random_qp(rng, big)
    n, m = len(qp["g"]), len(qp["lbA"])
    kind = int(rng.integers(0, 3))
    if kind == 0 or m == 0:
        i = int(rng.integers(0, n))
        qp["lb"][i] = (qp["ub"][i] if np.isfinite(qp["ub"][i]) else 0.0) + int(rng.integers(1, 3))
        qp["ub"][i] = qp["lb"][i] - int(rng.integers(1, 3))
        return qp
    # Bounded box, then a row whose lower side no point of the box reaches.
    qp["lb"] = np.where(np.isfinite(qp["lb"]), qp["lb"], -5.0)
    qp["ub"] = np.where(np.isfinite(qp["ub"]), qp["ub"], 5.0)
    r = int(rng.integers(0, m))
    a = qp["A"][r].copy()
    if not a.any():
        a[int(rng.integers(0, n))] = 1
        qp["A"][r] = a
    if kind == 1:
        reach = np.sum(np.maximum(a * qp["lb"], a * qp["ub"]))
        qp["lbA"][r] = reach + int(rng.integers(1, 4))
        qp["ubA"][r] = INF
    else:  # the same row twice, scaled, with disjoint ranges
        qp["A"] = np.vstack([qp["A"], 2 * a])
        qp["lbA"][r], qp["ubA"][r] = -INF, 0.0
        qp["lbA"] = np.append(qp["lbA"], 2.0)
        qp["ubA"] = np.append(qp["ubA"], INF)
    return qp


def to_cvxopt(qp):
    """G x ≤ h for every finite side; independent equalities as A x = b (CVXOPT needs full
    row rank there), consistent dependent ones dropped, inconsistent ones kept as ±rows."""
    H, g, A = [np.asarray(qp[k], dtype=float) for k in ("H", "g", "A")]
    n = len(g)
    A = A.reshape(-1, n)
    rows = [np.eye(n)[i] for i in range(n)] + [A[r] for r in range(A.shape[0])]
    lo = np.concatenate([qp["lb"], qp["lbA"]])
    hi = np.concatenate([qp["ub"], qp["ubA"]])
    G, h, E, b = [], [], [], []
    for a, l, u in zip(rows, lo, hi):
        if l == u:
            cand = np.array(E + [a])
            if np.linalg.matrix_rank(cand) > len(E):
                E.append(a)
                b.append(l)
            elif np.linalg.matrix_rank(np.column_stack([cand, b + [l]])) > len(E):
                G += [a, -a]  # contradicts the others: keep it, CVXOPT must see it
                h += [u, -l]
            continue
        if np.isfinite(u):
            G.append(a)
            h.append(u)
        if np.isfinite(l):
            G.append(-a)
            h.append(-l)
    m = cvxopt.matrix
    args = [m(H), m(g)]
    args += [m(np.array(G)), m(np.array(h))] if G else [None, None]
    args += [m(np.array(E)), m(np.array(b))] if E else [None, None]
    return args


def objective(qp, x):
    H = np.asarray(qp["H"], dtype=float)
    return float(0.5 * x @ H @ x + np.asarray(qp["g"], dtype=float) @ x)


def polish(qp, x, tol=1e-6):
    """Equality-constrained KKT solve on the constraints active at CVXOPT's x, then a proof
    that the result is optimal: feasible, and multipliers of the right signs (bounded least
    squares) that make it stationary. Returns (x, worst KKT residual)."""
    H = np.asarray(qp["H"], dtype=float)
    g = np.asarray(qp["g"], dtype=float)
    n = len(g)
    A = np.asarray(qp["A"], dtype=float).reshape(-1, n)
    rows = np.vstack([np.eye(n), A])
    lo = np.concatenate([qp["lb"], qp["lbA"]])
    hi = np.concatenate([qp["ub"], qp["ubA"]])
    ax = rows @ x
    act, rhs, sign_lo, sign_hi = [], [], [], []
    for i in range(len(lo)):
        scale = max(1.0, abs(lo[i]) if np.isfinite(lo[i]) else 0, abs(hi[i]) if np.isfinite(hi[i]) else 0)
        at_hi = np.isfinite(hi[i]) and abs(ax[i] - hi[i]) <= tol * scale
        at_lo = np.isfinite(lo[i]) and abs(ax[i] - lo[i]) <= tol * scale
        if at_hi or at_lo:
            act.append(rows[i])
            rhs.append(hi[i] if at_hi else lo[i])
            # KKT sign of yᵢ in Hx + g + Σ yᵢaᵢ = 0: ≥ 0 at an upper side, ≤ 0 at a lower one.
            sign_lo.append(-np.inf if lo[i] == hi[i] or at_lo else 0.0)
            sign_hi.append(np.inf if lo[i] == hi[i] or at_hi else 0.0)
    k = len(act)
    Aa = np.array(act).reshape(k, n)
    K = np.block([[H, Aa.T], [Aa, np.zeros((k, k))]])
    xp = np.linalg.lstsq(K, np.concatenate([-g, rhs]), rcond=None)[0][:n]
    axp = rows @ xp
    feas = max(0.0, np.max(axp - hi), np.max(lo - axp))
    grad = H @ xp + g
    if k:
        y = lsq_linear(Aa.T, -grad, bounds=(sign_lo, sign_hi), method="bvls", tol=1e-15).x
        grad = grad + Aa.T @ y
    stat = np.max(np.abs(grad)) / max(1.0, np.max(np.abs(g)))
    return xp, max(feas, stat)


def solve(qp):
    """CVXOPT at tight tolerances; if it stalls there ("unknown"), again at looser ones."""
    status, x = "unknown", None
    for tol in (1e-11, 1e-10, 1e-9, 1e-8):
        cvxopt.solvers.options.update(
            {"show_progress": False, "abstol": tol, "reltol": tol, "feastol": tol,
             "maxiters": 300})
        try:
            sol = cvxopt.solvers.qp(*to_cvxopt(qp))
        except ValueError as e:  # CVXOPT's rank conditions
            return "error: " + str(e), None
        status = sol["status"]
        x = np.array(sol["x"]).ravel() if sol["x"] is not None else None
        if status != "unknown":
            break
    return status, x


def encode(v):
    """JSON number, or null for ±inf; integral values as integers to keep the file small."""
    out = []
    for a in np.asarray(v, dtype=float).ravel():
        if not np.isfinite(a):
            out.append(None)
        elif a == int(a) and abs(a) < 2**53:
            out.append(int(a))
        else:
            out.append(float(a))
    return out


def record(name, qp, status, x, cvxopt_status):
    n = len(qp["g"])
    j = {"name": name, "H": [encode(r) for r in np.asarray(qp["H"]).reshape(n, n)],
         "g": encode(qp["g"]), "lb": encode(qp["lb"]), "ub": encode(qp["ub"])}
    A = np.asarray(qp["A"]).reshape(-1, n)
    if A.shape[0] > 0:
        j["A"] = [encode(r) for r in A]
        j["lbA"] = encode(qp["lbA"])
        j["ubA"] = encode(qp["ubA"])
    j["expected"] = {"status": status, "cvxopt_status": cvxopt_status}
    if x is not None:
        j["expected"]["x"] = [float(v) for v in x]
        j["expected"]["objective"] = objective(qp, x)
    return json.dumps(j, separators=(",", ":"))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--count", type=int, default=520)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("-o", "--output", default="tests/data/qp/random_qps.jsonl")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    kinds = ["random", "constructed", "scaled", "infeasible"]
    weights = [0.35, 0.35, 0.15, 0.15]
    lines, counts, worst = [], {k: 0 for k in kinds}, 0.0
    while len(lines) < args.count:
        kind = str(rng.choice(kinds, p=weights))
        big = rng.random() < 0.03
        known = None
        if kind == "constructed":
            qp, known = constructed_qp(rng, big)
        else:
            qp = {"random": random_qp, "scaled": scaled_qp, "infeasible": infeasible_qp}[kind](rng, big)
        status, x = solve(qp)
        name = f"{kind}-{len(lines):03d}"
        if kind == "infeasible":
            # Infeasible by construction; CVXOPT must not find a solution ("unknown" is its
            # answer when the crossed bounds leave no interior to start from, or an error).
            if status == "optimal" or status == "dual infeasible":
                sys.exit(f"{name}: CVXOPT says {status} for an infeasible problem")
            lines.append(record(name, qp, "infeasible", None, status))
        else:
            if x is None:
                sys.exit(f"{name}: CVXOPT failed ({status})")
            for tol in (1e-6, 1e-5, 1e-4, 1e-7, 1e-8):  # active-set identification; proven below
                xp, kkt = polish(qp, x, tol)
                if kkt <= 1e-9:
                    break
            moved = float(np.max(np.abs(xp - x))) if len(x) else 0.0
            gain = objective(qp, xp) - objective(qp, x)
            if kkt > 1e-9 or moved > 1e-3 or gain > 1e-9 * max(1.0, abs(objective(qp, x))):
                sys.exit(f"{name}: polish rejected (KKT {kkt:.2e}, moved {moved:.2e}, CVXOPT {status})")
            if known is not None and np.max(np.abs(xp - known)) > 1e-7:
                sys.exit(f"{name}: CVXOPT disagrees with the constructed optimum")
            worst = max(worst, moved)
            lines.append(record(name, qp, "optimal", xp, status))
        counts[kind] += 1
    with open(args.output, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"gen_qp_fixtures: {len(lines)} QPs {counts} -> {args.output}; "
          f"largest polish step {worst:.1e}")


if __name__ == "__main__":
    main()
