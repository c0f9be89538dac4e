"""RockSample[n, k] (Smith & Simmons 2004), generated from its public definition, as a :class:`POMDP`.

An n × n grid, k rocks at known cells, each good or bad with probability ½ independently.
Actions: north, south, east, west, sample, check-1 … check-k. Moving east off the grid ends the
episode (+10, an absorbing ``exit`` state); other moves into a wall do nothing. ``sample`` on a
rock pays +10 if it is good (it then turns bad) and −10 if bad; sampling where there is no rock
is the illegal action of the definition, −100 here. ``check-i`` reports the rock's quality
correctly with probability (1 + η)/2, η = 2^(−d/d0), d the Euclidean distance to the rock.
Observations: none, good, bad. The layout, start cell and d0 are parameters: the published
value (≈ 18 for [4, 4]) belongs to the original authors' layout, which this module does not
claim to reproduce.

``variant="zmdp"`` follows the generator scripts that ship with Smith's ZMDP (the files other
solvers are benchmarked on): a move into any wall but the east one, and ``sample`` off a rock,
are illegal (−100, and the episode ends in ``exit``); two observations, good and bad, the
non-check actions always reading good; ``check-i`` reads good with probability
η·[rock good] + (1 − η)/2, η = exp(−d) (``d0`` None) or 2^(−d/d0).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .pomdp import POMDP

DEFAULT_ROCKS_4_4 = ((0, 1), (1, 3), (2, 0), (3, 2))


def rocksample(n: int = 4, rocks=DEFAULT_ROCKS_4_4, start: tuple[int, int] = (0, 2),
               d0: float | None = 2.0, discount: float = 0.95, variant: str = "rrg") -> POMDP:
    """The RockSample POMDP: S = n²·2^k + 1 states (index = cell·2^k + rock bits; last = exit)."""
    zmdp = variant == "zmdp"
    rocks = np.asarray(rocks, int).reshape(-1, 2)
    k = len(rocks)
    K = 1 << k
    S = n * n * K + 1
    exit_ = S - 1
    acts = ["north", "south", "east", "west", "sample"] + [f"check-{i + 1}" for i in range(k)]
    A = len(acts)
    idx = np.arange(S - 1)
    cell, bits = idx // K, idx % K
    x, y = cell % n, cell // n
    rock_at = -np.ones((n, n), int)
    rock_at[rocks[:, 0], rocks[:, 1]] = np.arange(k)
    # each action moves a state to one successor: T_a is a 0/1 matrix given by that map (sparse:
    # RockSample[7,8] dense would be 13 × 12,545² floats, 16 GB)
    succ = np.empty((A, S), np.int64)
    R = np.zeros((A, S))
    O = np.zeros((A, S, 3))   # none, good, bad
    for a, (dx, dy) in enumerate([(0, 1), (0, -1), (1, 0), (-1, 0)]):
        nx, ny = x + dx, y + dy
        off_east = nx >= n
        wall = (nx < 0) | (ny < 0) | (ny >= n)
        nx, ny = np.clip(nx, 0, n - 1), np.clip(ny, 0, n - 1)
        to = (ny * n + nx) * K + bits
        succ[a, idx] = np.where(off_east | (wall if zmdp else False), exit_, to)
        R[a, idx] = np.where(off_east, 10.0, np.where(wall, -100.0, 0.0) if zmdp else 0.0)
    r = rock_at[x, y]                                   # rock under the agent, −1 if none
    has = r >= 0
    good = has & ((bits >> np.maximum(r, 0)) & 1).astype(bool)
    new_bits = np.where(good, bits & ~(1 << np.maximum(r, 0)), bits)
    succ[4, idx] = np.where(has | (not zmdp), cell * K + new_bits, exit_)
    R[4, idx] = np.where(has, np.where(good, 10.0, -10.0), -100.0)
    for i in range(k):
        succ[5 + i, idx] = idx
        d = np.hypot(x - rocks[i, 0], y - rocks[i, 1])
        g = ((bits >> i) & 1).astype(bool)
        if zmdp:
            eta = np.exp(-d) if d0 is None else 2.0 ** (-d / d0)
            p = eta * g + (1 - eta) / 2                   # reads good
            O[5 + i, idx, 1], O[5 + i, idx, 2] = p, 1 - p
            continue
        p = (1 + 2.0 ** (-d / d0)) / 2
        O[5 + i, idx, 1] = np.where(g, p, 1 - p)
        O[5 + i, idx, 2] = np.where(g, 1 - p, p)
    succ[:, exit_] = exit_
    if zmdp:  # no "none": every other reading is good
        O = O[:, :, 1:]
        O[:5, :, 0] = 1.0
        O[5:, exit_, :] = (1.0, 0.0)
    else:
        O[:5, :, 0] = 1.0
        O[5:, exit_, :] = 0.0
        O[5:, exit_, 0] = 1.0
    ones, rows = np.ones(S), np.arange(S)
    T = [sp.csr_matrix((ones, (rows, succ[a])), shape=(S, S)) for a in range(A)]
    start_vec = np.zeros(S)
    start_vec[(start[1] * n + start[0]) * K + np.arange(K)] = 1.0 / K
    names = [f"x{c % n}y{c // n}r{b:0{k}b}" for c, b in zip(cell, bits)] + ["exit"]
    return POMDP(tuple(names), tuple(acts), ("good", "bad") if zmdp else ("none", "good", "bad"), T,
                 [sp.csr_matrix(o) for o in O], R, float(discount), start_vec, None,
                 {"generator": f"rocksample(n={n}, rocks={rocks.tolist()}, start={start}, d0={d0}, variant={variant!r})"}
                 ).validate("rocksample")
