"""The upper bound: FIB-style Q vectors plus belief points read by a sawtooth (HSVI2)."""

from __future__ import annotations

import threading
import time

import numpy as np
import scipy.sparse as sp

from .sawtooth import (_indexed_sawtooth_kernel, _prune_kernel, _sawtooth_kernel, _sparse_rows_kernel,
                       _support_bits)


def belief_key(b: np.ndarray) -> bytes:
    """A belief (S,) as a dictionary key, equal for beliefs equal to 1e-10: its support and the
    values there (rounding all S entries cost a tenth of a second per hundred beliefs at 12,545 states)."""
    nz = np.flatnonzero(b)
    return nz.tobytes() + np.round(b[nz], 10).tobytes()


class UpperBound:
    """Upper bound from FIB-style Q vectors plus belief points with per-action values.

    Invariant kept by every update: ``Q[a, s] ≥ Q*(e_s, a)`` (the optimal value of doing ``a``
    when the state is known to be ``s``). Since Q*(·, a) is convex and homogeneous,
    f(x) = max_a Q_a·x ≥ V*(x) for any x ≥ 0 (the FIB bound; QMDP and FIB both satisfy it).

    Points (b_i, q_i) with q_i[a] ≥ Q*(b_i, a) are read by a per-action sawtooth: writing
    x = r b_i + y with y ≥ 0 (r = min_{s ∈ supp b_i} x(s)/b_i(s)), convexity of Q*(·, a) gives
    Q*(x, a) ≤ r q_i[a] + Q_a·y, so

        U(x) = max_a min( Q_a·x,  min_i  Q_a·x + r_i(x) (q_i[a] − Q_a·b_i) ).

    Points are rows ``P`` (k, S) with their supports as bit sets and index lists, values ``q``
    (k, A) and ``qb`` (k, A) = Q_a·b_i; the (belief, point) loop is a compiled kernel.
    Safe to share between threads: changes take ``lock``; a reader takes Q, the gaps and views
    of the first k points together under it (:meth:`snapshot`), and nothing a reader may still
    hold is written in place (Q and a pruned point set are new arrays; new points go past k).

    ε-support (``floor`` given): r need not keep x − r b_i ≥ 0. With ``floor[a, s]`` ≤ α(s) for
    every plan α that starts with a (e.g. R_a + γ T_a L for L the worst policy's value,
    :func:`~.bounds.worst_lower`) and y = x − r b_i = y⁺ − y⁻:

        Q*(x + y⁻, a) ≤ r Q*(b_i, a) + Q*(y⁺, a) ≤ r q_i[a] + Q_a·y⁺        (sublinearity)
        Q*(x + y⁻, a) ≥ α_x·(x + y⁻) ≥ Q*(x, a) + floor_a·y⁻    (α_x ∈ Γ_a maximal at x)

    so Q*(x, a) ≤ Q_a·x + r (q_i[a] − Q_a·b_i) + (Q_a − floor_a)·y⁻ for any r ≥ 0. The kernel
    takes r = the ratio over the states where x > 0, so y⁻ = r b_i on the states where x is 0:
    a point still counts when its support reaches a little mass beyond x's (the model's slips).
    Using the *current* lower bound V̲(e_s) for floor would not be valid: α_x(s) is the value at
    s of a plan chosen for x, which can be far below V*(e_s) when x(s) = 0 (Tiger: the plan
    "open right" chosen at e_left is worth −81.6 at e_right, V*(e_right) ≈ +28.4).
    """

    def __init__(self, Q: np.ndarray, floor: np.ndarray | None = None, max_bytes: float | None = None):
        """Q (A, S) vectors with Q[a, s] ≥ Q*(e_s, a); floor: the ε-support floor; max_bytes: what
        the points may take (None: no limit): past it no point is added (fewer points still
        bound V*), so a long solve of a big model stays within ``rrg solve --max-memory``."""
        self.Q = np.atleast_2d(np.asarray(Q, float)).copy()
        A, S = self.Q.shape
        # a point: its belief (8·S bytes) and support list (4·S), ×3 while its buffers double
        self.max_points = None if max_bytes is None else max(64, int(max_bytes // (3 * 12 * S)))
        self.floor = None if floor is None else np.asarray(floor, float).reshape(A, S)
        self._penalties()
        cap = 64
        self.P = np.zeros((cap, S))
        self.bits = np.zeros((cap, (S + 63) // 64), np.uint64)
        self.idx = np.zeros((cap, S), np.int32)
        self.n = np.zeros(cap, np.int64)
        self.q = np.zeros((cap, A))
        self.qb = np.zeros((cap, A))
        self.key = np.zeros(cap, np.int64)     # the state each point is listed under
        self.count = np.zeros(S, np.int64)     # how many points have each state in their support
        self.k = 0
        self.index: dict[bytes, int] = {}
        self._lists = None                     # (order, start) of the useful points, or None
        self.lock = threading.RLock()
        self._pruning = threading.Lock()

    def action_values(self, B: np.ndarray) -> np.ndarray:
        """(m, A) per-action upper bounds at the rows of B (m, S) (homogeneous: any scale)."""
        B = np.ascontiguousarray(B, dtype=float)
        Q, points, lists, penalties = self.snapshot(B)
        out = B @ Q.T
        if not len(points[0]):
            return out
        P, bits, idx, n, gap = points
        args = (B, _support_bits(B > 0), P, bits, idx, n, gap)
        if lists is not None:
            _indexed_sawtooth_kernel(*args, *lists, out)
        else:
            _sawtooth_kernel(*args, *penalties, out)
        return out

    def snapshot(self, B: np.ndarray):
        """The bound as it is now, for reading at beliefs like the rows of B (m, S): Q (A, S);
        the points (P, bits, idx, n, gap = q − Q·b_i) of the first k; the point lists
        (order, start) if they pay (:meth:`lists_pay`), else None; the ε-support (C, cmin)."""
        with self.lock:
            k = self.k
            gap = self.q[:k] - self.qb[:k]
            lists = self._point_lists(gap) if self.lists_pay(B, gap) else None
            return (self.Q, (self.P[:k], self.bits[:k], self.idx[:k], self.n[:k], gap), lists,
                    (self.C, self.cmin))

    def lists_pay(self, B: np.ndarray, gap: np.ndarray) -> bool:
        """Whether the point lists serve beliefs like the rows of B (m, S) better than a scan of
        every point: they pay when beliefs have small supports (the box); with wide ones
        (RockSample's rock beliefs) they would visit most points anyway, at more cost. Never
        with ε-support, which the lists do not serve."""
        with self.lock:
            if self.floor is not None:
                return False
            order, start = self._point_lists(gap)
        return bool((B > 0).sum(0) @ np.diff(start) < 0.5 * len(B) * len(order))

    def _point_lists(self, gap: np.ndarray):
        """(order, start): the useful points (gap (k, A) < 0 for some action) listed by key
        state, CSR style; kept until the points or their values change."""
        if self._lists is None:
            useful = np.flatnonzero(gap.min(1) < 0.0)
            keys = self.key[useful]
            order = np.argsort(keys, kind="stable")
            self._lists = (useful[order], np.searchsorted(keys[order], np.arange(len(self.count) + 1)))
        return self._lists

    def values(self, B: np.ndarray) -> np.ndarray:
        """(m,) upper bound U at each row of B (m, S)."""
        return self.action_values(B).max(1)

    def values_sparse(self, X: sp.csr_matrix, chunk_entries: int = 1 << 20) -> np.ndarray:
        """(m,) U at each row of X (m, S), a CSR matrix of beliefs (the corner children: ~10⁵
        rows of a few states each on RockSample[7,8], 12 GB as dense rows). Through the point
        lists when there is no ε-support; else in dense blocks of ~``chunk_entries`` entries."""
        m = X.shape[0]
        if self.floor is None:
            with self.lock:  # the points and their lists together: another thread may add points
                k, Q = self.k, self.Q
                gap = self.q[:k] - self.qb[:k]
                points = (self.P[:k], self.bits[:k], self.idx[:k], self.n[:k], gap)
                lists = self._point_lists(gap)
            if not k:
                return np.asarray(X @ Q.T).max(1)
            out = np.empty((m, Q.shape[0]))
            _sparse_rows_kernel(X.indptr.astype(np.int64), X.indices.astype(np.int64), X.data, Q, *points,
                                *lists, out)
            return out.max(1)
        step = max(1, chunk_entries // max(X.shape[1], 1))
        return np.concatenate([self.values(X[lo: lo + step].toarray()) for lo in range(0, m, step)]
                              or [np.zeros(0)])

    def base(self, B: np.ndarray) -> np.ndarray:
        """(m,) the vectors' bound f(x) = max_a Q_a·x alone."""
        return (B @ self.Q.T).max(1)

    def _penalties(self) -> None:
        """C = Q − floor (clipped at 0: a larger penalty is still valid) and its per-state minimum."""
        if self.floor is None:
            self.C, self.cmin = np.zeros((0, self.Q.shape[1])), np.zeros(self.Q.shape[1])
        else:
            self.C = np.maximum(self.Q - self.floor, 0.0)
            self.cmin = self.C.min(0)

    def _refresh(self, state: int | None = None, old: np.ndarray | None = None) -> None:
        """Q changed (at one ``state`` only, from ``old`` (A,), when given): update qb = Q·b_i."""
        k = self.k
        if state is None:
            self.qb[:k] = self.P[:k] @ self.Q.T
        else:  # a corner backup: one column of Q, so a rank-one update (~800 a run on the box)
            self.qb[:k] += self.P[:k, state, None] * (self.Q[:, state] - old)
        self._penalties()
        self._lists = None

    def add(self, b: np.ndarray, q: np.ndarray, check: bool = True) -> bool:
        """Add the point (b, q) with q (A,) ≥ Q*(b, ·); True when the bound changed (``check``:
        skip a new point that is no tighter than the interpolation, False when known to be)."""
        with self.lock:
            return self._add(b, np.asarray(q, float), check)

    def _add(self, b: np.ndarray, q: np.ndarray, check: bool) -> bool:
        support = np.flatnonzero(b > 1e-12)
        if len(support) == 1:  # a corner: Q*(e_s, a) ≤ q[a] tightens the vectors directly
            s = support[0]
            new = np.minimum(self.Q[:, s], q)
            if np.any(new < self.Q[:, s] - 1e-12):
                old = self.Q[:, s].copy()
                self.Q = self.Q.copy()  # a new array: a reader may hold the old one
                self.Q[:, s] = new
                self._refresh(s, old)
                return True
            return False
        key = belief_key(b)
        j = self.index.get(key)
        if j is not None:  # a revisited belief: keep one point with the better values
            new = np.minimum(self.q[j], q)
            if np.any(new < self.q[j] - 1e-12):
                self.q[j] = new
                self._lists = None
                return True
            return False
        if check and q.max() >= self.values(b[None])[0] - 1e-12:
            return False  # no tighter than the interpolation already is
        if self.max_points is not None and self.k >= self.max_points:
            return False  # the points' memory is spent (pruning frees some)
        if self.k == len(self.P):
            for name in ("P", "bits", "idx", "n", "q", "qb", "key"):
                arr = getattr(self, name)
                setattr(self, name, np.concatenate([arr, np.zeros_like(arr)]))
        i = self.k
        self.index[key] = i
        self.P[i] = 0.0
        self.P[i, support] = b[support]
        self.bits[i] = _support_bits((b > 1e-12)[None])[0]
        # heaviest ε-support penalty first (the kernel gives up on a point sooner); the order
        # matters for speed only
        support = support[np.argsort(-(b[support] * self.cmin[support]), kind="stable")]
        self.idx[i, : len(support)] = support
        self.n[i] = len(support)
        self.q[i] = q
        self.qb[i] = self.Q @ self.P[i]
        # listed under its state shared with the fewest points so far: the lists stay short
        self.key[i] = support[np.argmin(self.count[support])]
        self.count[support] += 1
        self.k += 1
        self._lists = None
        return True

    def add_many(self, B: np.ndarray, Qv: np.ndarray) -> int:
        """Add the points (B[j], Qv[j]) (m, S), (m, A) that are tighter than the bound before any
        of them is added (a point that was not cannot become so); returns how many were."""
        tight = Qv.max(1) < self.values(B) - 1e-12
        return sum(self.add(b, q, check=False) for b, q in zip(B[tight], Qv[tight]))  # each under the lock

    def lower_vectors(self, Qnew: np.ndarray) -> bool:
        """Q ← min(Q, Qnew) for Qnew (A, S) with Qnew[a, s] ≥ Q*(e_s, a); True when it changed."""
        with self.lock:
            new = np.minimum(self.Q, Qnew)
            if np.any(new < self.Q - 1e-12):
                self.Q = new
                self._refresh()
                return True
            return False

    def points(self) -> np.ndarray:
        with self.lock:
            return self.P[: self.k]

    def prune(self, deadline: float = np.inf) -> int:
        """Drop points that the other kept points already bound as tightly at their own belief.

        HSVI2's upper-bound pruning. Points are visited from the most useful (lowest value
        below the vectors' bound) down; a point is dropped when some already-kept point gives
        a value at its belief no larger than its own. Any subset of the points is still an
        upper bound, so this only trades a little tightness for a faster sawtooth. Returns
        the number of points dropped. Past ``deadline`` (perf_counter s) the points not yet
        judged are kept.
        """
        with self._pruning:  # one prune at a time: a second would index the points it moved
            with self.lock:
                k = self.k
                if k < 2:
                    return 0
                Q, P, bits, idx, n = self.Q, self.P[:k], self.bits[:k], self.idx[:k], self.n[:k]
                gap = self.q[:k] - self.qb[:k]
                v = self.q[:k].max(1)
                lists = self._point_lists(gap)
            base = P @ Q.T
            kept = np.zeros(k, bool)
            # outside the lock: points added meanwhile (past k) are all kept, and a point whose
            # value fell meanwhile is judged by its old one (a looser but valid choice)
            visit = np.argsort(v - base.max(1), kind="stable")
            step = max(64, len(visit) // 16)
            for lo in range(0, len(visit), step):  # the clock between chunks: points left unvisited are kept
                if time.perf_counter() > deadline:
                    kept[visit[lo:]] = True
                    break
                _prune_kernel(P, bits, idx, n, base, gap, *lists, visit[lo: lo + step], v, kept)
            with self.lock:
                keep = np.concatenate([np.flatnonzero(kept), np.arange(k, self.k)])
                total = self.k
                for name in ("P", "bits", "idx", "n", "q", "qb", "key"):
                    arr = getattr(self, name)
                    new = np.zeros_like(arr)  # a reader may hold views of the old arrays
                    new[: len(keep)] = arr[keep]
                    setattr(self, name, new)
                self.k = len(keep)
                self.count = (self.P[: self.k] > 1e-12).sum(0)
                self._lists = None
                self.index = {belief_key(self.P[i]): i for i in range(self.k)}
                return total - self.k
