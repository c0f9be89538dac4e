"""The solver's entry points in the POMDPs.jl manner: ``solve(HSVISolver(...), model)``.

The numba kernels compile (first run on a machine, several seconds) or load from their cache
(later runs) on first use; :func:`warm_up` does that once per process, on a two-state model, so
that a solve's ``timeout`` times the search only. :func:`solve` calls it before the clock
starts unless ``HSVISolver(warm=False)``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..pomdp import POMDP
from .backups import Backups
from .lower import LowerBound
from .options import HSVISolver
from .policy import AlphaPolicy
from .search import HSVIResult, run_search
from .sawtooth import _indexed_sawtooth_kernel, _support_bits
from .upper import UpperBound

_WARM = False


def warm_up() -> None:
    """Compile or load every kernel once in this process: the lower backup and its dominance
    test, both sawtooths, the upper Q kernel, the sparse-rows sawtooth and the point pruning (on
    Tiger's arrays and hand-made points; no solve)."""
    global _WARM
    if _WARM:
        return
    T = np.stack([np.eye(2), np.full((2, 2), 0.5), np.full((2, 2), 0.5)])
    O = np.stack([np.array([[0.85, 0.15], [0.15, 0.85]]), np.full((2, 2), 0.5), np.full((2, 2), 0.5)])
    R = np.array([[-1.0, -1.0], [-100.0, 10.0], [10.0, -100.0]])
    Q = np.full((3, 2), 200.0)
    bk = Backups(T, O, R, 0.95)
    B = np.array([[0.3, 0.7], [0.6, 0.4]])
    for eps in (None, np.zeros((3, 2))):
        up = UpperBound(Q, eps)
        for i in range(260):  # the pruning kernel runs from 256 points on
            p = 0.02 + 0.96 * i / 259
            up.add(np.array([p, 1 - p]), np.full(3, 150.0 - i * 0.1), check=False)
        up.values(B)
        if eps is None:
            up.values_sparse(sp.csr_matrix(B))
            bk.upper_q(B, up, threads=False)
            _, points, _, _ = up.snapshot(B)   # Tiger's beliefs are too wide for the lists to pay
            bk._sparse_q(B, up.Q, points, up._point_lists(points[4]), np.empty((2, 3)), np.empty((2, 3, 2)))
            _indexed_sawtooth_kernel(B, _support_bits(B > 0), *points, *up._point_lists(points[4]), B @ up.Q.T)
            up.prune()
    low = LowerBound(np.zeros((1, 2)), np.zeros(1, np.int64))
    low.add(np.ones(2), 0)
    bk.lower_backups(B, low, threads=False)   # Γ's columns fill their buffer: contiguous
    low.add(np.array([2.0, 0.0]), 1)
    bk.lower_backups(B, low, threads=False)   # and with room left: strided
    _WARM = True


def solve_info(solver: HSVISolver, model: POMDP, start: np.ndarray | None = None) -> tuple[AlphaPolicy, HSVIResult]:
    """Solve ``model`` from ``start`` (default its start belief): the policy and the solve's
    record (bounds at b₀, time, trials, history)."""
    if solver.warm:
        warm_up()
    res = run_search(model, solver, start)
    return res.policy, res


def solve(solver: HSVISolver, model: POMDP) -> AlphaPolicy:
    """The alpha-vector policy HSVI finds for ``model`` within ``solver.timeout`` seconds."""
    return solve_info(solver, model)[0]


def solve_hsvi(model: POMDP, epsilon: float = 1e-3, timeout: float = 10.0, start: np.ndarray | None = None,
               **options) -> HSVIResult:
    """``solve_info`` with the options as keywords (:class:`HSVISolver`'s fields); the record."""
    return solve_info(HSVISolver(epsilon=epsilon, timeout=timeout, **options), model, start)[1]
