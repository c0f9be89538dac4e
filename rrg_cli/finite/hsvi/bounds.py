"""The initial bounds of HSVI, over sparse T and O, every loop on the clock.

Each function takes T and O as A per-action matrices (``scipy.sparse`` or dense 2-D) or as one
dense (A, S, K) array, and stops at ``deadline`` (``time.perf_counter`` seconds): every iterate
is a valid bound, so a solve that runs out of time during its set-up still returns bounds.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp


def as_csr(M) -> tuple[sp.csr_matrix, ...]:
    """A dense (A, S, K) array or A matrices → A CSR float64 matrices (no explicit zeros)."""
    out = []
    for m in M:
        c = sp.csr_matrix(m, dtype=float)
        c.eliminate_zeros()
        c.sort_indices()
        out.append(c)
    return tuple(out)


def stacked(Ts) -> sp.csr_matrix:
    """(A·S, S'): the actions' matrices one above the other, so one product serves every action."""
    return sp.vstack(as_csr(Ts), format="csr")


def observed_transitions(Ts, Os, deadline: float = np.inf) -> sp.csr_matrix | None:
    """(A·Z·S, S'): row (a, z, s) holds T[a, s, s'] O[a, s', z] — the unnormalised child of the
    corner e_s after (a, z), and the fast informed bound's matrix. None once ``deadline`` passes
    (nnz(T)·Z entries: seconds on a dense model of thousands of states)."""
    Ts, Os = as_csr(Ts), as_csr(Os)
    blocks = []
    for T, O in zip(Ts, Os):
        Od = O.toarray()
        for z in range(O.shape[1]):
            if time.perf_counter() > deadline:
                return None
            blocks.append(T @ sp.diags(Od[:, z]))
    return sp.vstack(blocks, format="csr")


def blind_lower(T, R: np.ndarray, gamma: float, deadline: float = np.inf, tol: float = 1e-9) -> np.ndarray:
    """Value of each blind policy "always a": α_a = R_a + γ T_a α_a.  R: (A, S) → (A, S).

    Value iteration from R_a,min/(1 − γ), a lower bound from which the iterates rise
    monotonically; stopped at ``deadline`` it is still a lower bound.
    """
    Ts = as_csr(T)
    alpha = np.repeat(R.min(1, keepdims=True) / (1 - gamma), R.shape[1], axis=1)
    for a, Ta in enumerate(Ts):  # one action at a time: each converges at its own pace
        v = alpha[a]
        for _ in range(100_000):
            new = R[a] + gamma * (Ta @ v)
            done = np.max(np.abs(new - v)) < tol * max(1.0, np.abs(v).max())
            v = new
            if done or time.perf_counter() > deadline:
                break
        alpha[a] = v
        if time.perf_counter() > deadline:  # the actions not reached keep R_a,min/(1 − γ)
            break
    return alpha


def worst_lower(T, R: np.ndarray, gamma: float, tol: float = 1e-9, deadline: float = np.inf) -> np.ndarray:
    """floor[a, s] = R[a, s] + γ Σ_s' T[a, s, s'] L(s') with L the worst policy's value (A, S).

    L = min_a (R_a + γ T_a L) by value iteration from R_min/(1−γ): every iterate is below L, so
    ``floor`` is below the value at s of any plan that starts with a (what the ε-support
    sawtooth of the upper bound needs), wherever the iteration stops.
    """
    big = stacked(T)
    A, S = R.shape
    L = np.full(S, R.min() / (1 - gamma))
    for _ in range(100_000):
        newL = (R + gamma * (big @ L).reshape(A, S)).min(0)
        done = np.max(np.abs(newL - L)) < tol * max(1.0, np.abs(L).max())
        L = newL
        if done or time.perf_counter() > deadline:
            break
    return R + gamma * (big @ L).reshape(A, S)


def qmdp_upper(T, R: np.ndarray, gamma: float, tol: float = 1e-9, deadline: float = np.inf) -> np.ndarray:
    """MDP Q-values Q(a, s) by value iteration from R_max/(1−γ) (each iterate is an upper bound,
    so stopping at ``deadline`` is safe)."""
    big = stacked(T)
    A, S = R.shape
    V = np.full(S, R.max() / (1 - gamma))
    for _ in range(100_000):
        Q = R + gamma * (big @ V).reshape(A, S)
        newV = Q.max(0)
        if np.max(np.abs(newV - V)) < tol * max(1.0, np.abs(V).max()) or time.perf_counter() > deadline:
            return Q
        V = newV
    return Q


def fib_upper(T, O, R: np.ndarray, gamma: float, Q: np.ndarray, deadline: float = np.inf,
              tol: float = 1e-7, TO: sp.csr_matrix | None = None) -> np.ndarray:
    """Fast informed bound: Q(a,s) = R(a,s) + γ Σ_z max_a' Σ_s' T[a,s,s'] O[a,s',z] Q(a',s').

    Q: (A, S) an upper bound (QMDP); TO: :func:`observed_transitions` when already built (None:
    built here, and Q returned as it is if the deadline passes meanwhile). Every
    iterate stays an upper bound (the operator is monotone and QMDP dominates its fixed point),
    so stopping at the deadline is safe.
    """
    A, S = R.shape
    TO = observed_transitions(T, O, deadline) if TO is None else TO
    if TO is None:
        return Q
    Z = TO.shape[0] // (A * S)
    for _ in range(100_000):
        M = (TO @ Q.T).reshape(A, Z, S, A)           # [a, z, s, a'] = Σ_s' T O Q[a', s']
        new = np.minimum(Q, R + gamma * M.max(-1).sum(1))
        done = np.max(np.abs(new - Q)) < tol * max(1.0, np.abs(Q).max())
        Q = new
        if done or time.perf_counter() > deadline:
            break
    return Q
