"""The lower bound Γ: alpha vectors with their actions, max_α α·b ≤ V*(b)."""

from __future__ import annotations

import threading

import numba
import numpy as np


class LowerBound:
    """Γ: (n, S) alpha vectors and their actions; max_α α·b is a lower bound on V*.

    The vectors live in the first n rows of a buffer that doubles when full, and as the first n
    columns of a second one (S, capacity) for the backup kernel: trials add a vector at almost
    every backup, and copying all of Γ each time had cost a sixth of the box's run (rows) and
    a ninth of RockSample[5,7]'s (columns). Safe to share between threads (the trials and the
    sweeps): changes take ``lock``, and nothing a reader may still hold (a view of the first n
    rows or columns) is written in place.
    """

    def __init__(self, vectors: np.ndarray, actions: np.ndarray):
        self._set(np.array(vectors, float), np.array(actions), len(vectors))
        self.lock = threading.RLock()

    def _set(self, V: np.ndarray, act: np.ndarray, n: int) -> None:
        """New buffers holding the n rows of V (capacity len(V)) and their actions."""
        self._buf, self._act, self._n = V, act, n
        self._cols = np.empty((V.shape[1], len(V)))
        self._cols[:, :n] = V[:n].T

    @property
    def V(self) -> np.ndarray:
        """(n, S) the vectors (a view: valid until Γ changes)."""
        with self.lock:
            return self._buf[: self._n]

    @property
    def act(self) -> np.ndarray:
        """(n,) each vector's action."""
        with self.lock:
            return self._act[: self._n]

    @property
    def Vt(self) -> np.ndarray:
        """(S, n) the vectors as columns (for the backup kernel; a view: valid until Γ changes)."""
        with self.lock:
            return self._cols[:, : self._n]

    def columns(self) -> tuple[np.ndarray, int, np.ndarray]:
        """(C, n, V): the column buffer (S, capacity), whose first n columns are the vectors, n,
        and the row buffer (capacity, S) likewise (past n, another thread may write meanwhile;
        the first n are not written)."""
        with self.lock:
            return self._cols, self._n, self._buf

    def vectors(self) -> tuple[np.ndarray, np.ndarray]:
        """(V, act) taken together (the sweeps' thread may add a vector between two reads)."""
        with self.lock:
            return self.V, self.act

    def values(self, B: np.ndarray) -> np.ndarray:
        """B: (m, S) beliefs (any scale) → (m,) max_α α·b."""
        return (B @ self.V.T).max(1)

    def add(self, alpha: np.ndarray, action: int) -> None:
        """Add α unless a vector of Γ dominates it pointwise; drop the vectors α dominates."""
        with self.lock:
            keep = np.empty(self._n, np.bool_)
            if _dominance(self.V, alpha, 1e-12, keep):
                return
            if not keep.all():  # into new buffers: a reader may hold a view of the old ones
                k = int(keep.sum())
                buf, act = np.empty_like(self._buf), np.empty_like(self._act)
                buf[:k], act[:k] = self.V[keep], self.act[keep]
                self._set(buf, act, k)
            if self._n == len(self._buf):
                self._set(np.concatenate([self._buf, np.empty_like(self._buf)]),
                          np.concatenate([self._act, np.empty_like(self._act)]), self._n)
            self._buf[self._n], self._act[self._n] = alpha, action
            self._cols[:, self._n] = alpha
            self._n += 1

    def prune(self, witnesses: np.ndarray) -> None:
        """Keep the vectors that are best at some witness belief (m, S) (HSVI2's passive pruning).

        Any subset of Γ is still a lower bound, so this only trades tightness away from the
        beliefs the search has visited for speed at the ones it has.
        """
        with self.lock:
            best = np.unique((witnesses @ self.V.T).argmax(1))
            self._set(self.V[best], self.act[best], len(best))


@numba.njit(cache=True)
def _dominance(V, alpha, tol, keep):  # pragma: no cover - compiled
    """True if a row of V (n, S) is ≥ alpha − tol everywhere (alpha adds nothing); else fills
    keep (n,) with whether each row survives alpha (is not ≤ alpha + tol everywhere)."""
    n, S = V.shape
    for i in range(n):
        covers, covered = True, True
        for s in range(S):
            if V[i, s] < alpha[s] - tol:
                covers = False
            if alpha[s] < V[i, s] - tol:
                covered = False
            if not covers and not covered:
                break
        if covers:
            return True
        keep[i] = not covered
    return False

