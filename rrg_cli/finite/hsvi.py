"""Heuristic Search Value Iteration (Smith & Simmons 2004, 2005) in numpy (§2.3, thesis ref. [51]).

Two bounds on the optimal value V*:
- lower: a set Γ of alpha vectors, V̲(b) = max_α α·b, initialised by the blind policies
  ("always do a") and grown by point-based backups; pointwise-dominated vectors are pruned;
- upper: corner values c (initialised by QMDP, then tightened by the fast informed bound) plus
  belief points (b_i, v_i), read by sawtooth interpolation.

Trials go depth first from b₀: at each belief take the action with the best upper Q and the
observation with the largest probability-weighted excess gap, stop when the gap at depth t is
below ε γ^(−t), and back up both bounds on the way back. The solver stops when the gap at b₀ is
at most ε or the time limit is reached; the result is an :class:`AlphaPolicy`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import ModelError
from .pomdp import POMDP


@dataclass(frozen=True, eq=False)
class AlphaPolicy:
    """A value function max_i α_i·b with one action per vector.

    vectors: (n, S) float; actions: (n,) int; action_names: the model's action names.
    """

    vectors: np.ndarray
    actions: np.ndarray
    action_names: tuple[str, ...]

    def value(self, belief: np.ndarray) -> float:
        return float(np.max(self.vectors @ belief))

    def decide(self, belief: np.ndarray) -> tuple[int, dict]:
        """The action of the maximising vector, and ``info`` (value, vector index, name)."""
        scores = self.vectors @ belief
        i = int(np.argmax(scores))
        a = int(self.actions[i])
        return a, {"value": float(scores[i]), "alpha": i, "action_name": self.action_names[a]}


@dataclass
class HSVIResult:
    policy: AlphaPolicy
    lower: float
    upper: float
    seconds: float
    trials: int
    backups: int
    upper_points: int
    converged: bool
    history: list = field(default_factory=list)  # (seconds, lower, upper) after each trial


# ---------------------------------------------------------------------------------------------
# initial bounds

def blind_lower(T: np.ndarray, R: np.ndarray, gamma: float) -> np.ndarray:
    """Value of each blind policy "always a": α_a = (I − γ T_a)⁻¹ R_a.  T: (A,S,S), R: (A,S) → (A,S)."""
    A, S, _ = T.shape
    if S <= 3000:
        eye = np.eye(S)
        return np.stack([np.linalg.solve(eye - gamma * T[a], R[a]) for a in range(A)])
    alpha = np.repeat(R.min(1, keepdims=True) / (1 - gamma), S, axis=1)
    for _ in range(10_000):  # from a lower bound, the iterates rise monotonically
        new = R + gamma * np.einsum("ast,at->as", T, alpha)
        if np.max(np.abs(new - alpha)) < 1e-9:
            return new
        alpha = new
    return alpha


def qmdp_upper(T: np.ndarray, R: np.ndarray, gamma: float, tol: float = 1e-9) -> np.ndarray:
    """MDP Q-values Q(a, s) by value iteration from R_max/(1−γ) (each iterate is an upper bound)."""
    V = np.full(T.shape[1], R.max() / (1 - gamma))
    for _ in range(100_000):
        Q = R + gamma * T @ V
        newV = Q.max(0)
        if np.max(np.abs(newV - V)) < tol * max(1.0, np.abs(V).max()):
            return Q
        V = newV
    return Q


def fib_upper(T: np.ndarray, O: np.ndarray, R: np.ndarray, gamma: float, Q: np.ndarray,
              deadline: float, tol: float = 1e-7) -> np.ndarray:
    """Fast informed bound: Q(a,s) = R(a,s) + γ Σ_z max_a' Σ_s' T[a,s,s'] O[a,s',z] Q(a',s').

    T: (A,S,S), O: (A,S,Z), Q: (A,S) an upper bound (QMDP). Every iterate stays an upper bound
    (the operator is monotone and QMDP dominates its fixed point), so stopping at the deadline
    is safe.
    """
    for _ in range(100_000):
        # M[a, s, z, a'] = Σ_s' T[a,s,s'] O[a,s',z] Q[a',s']
        OQ = O[:, :, :, None] * Q.T[None, :, None, :]  # (A, S', Z, A')
        M = np.einsum("ast,atzb->aszb", T, OQ, optimize=True)
        new = np.minimum(Q, R + gamma * M.max(-1).sum(-1))
        if np.max(np.abs(new - Q)) < tol * max(1.0, np.abs(Q).max()) or time.perf_counter() > deadline:
            return new
        Q = new
    return Q


# ---------------------------------------------------------------------------------------------
# the bounds as objects over numpy arrays

class _Lower:
    def __init__(self, vectors: np.ndarray, actions: np.ndarray):
        self.V = vectors.copy()
        self.act = actions.copy()

    def values(self, B: np.ndarray) -> np.ndarray:
        """B: (m, S) beliefs (any scale) → (m,) max_α α·b."""
        return (B @ self.V.T).max(1)

    def add(self, alpha: np.ndarray, action: int) -> None:
        if np.any(np.all(self.V >= alpha - 1e-12, axis=1)):
            return  # dominated pointwise: adds nothing
        keep = ~np.all(alpha >= self.V - 1e-12, axis=1)
        self.V = np.vstack([self.V[keep], alpha])
        self.act = np.append(self.act[keep], action)


class _Upper:
    def __init__(self, corners: np.ndarray):
        self.c = corners.copy()
        S = len(corners)
        self.B = np.zeros((64, S))
        self.v = np.zeros(64)
        self.k = 0
        self.index: dict[bytes, int] = {}

    def values(self, B: np.ndarray) -> np.ndarray:
        """Sawtooth interpolation at B: (m, S) (homogeneous of degree one, so any scale)."""
        cb = B @ self.c
        if self.k == 0:
            return cb
        # a point whose support is not inside b's contributes a ratio of 0 (no correction), so
        # only points supported inside the batch's joint support need the ratio computation
        cols = (B > 0).any(0)
        P = self.B[: self.k]
        inside = ~(P[:, ~cols] > 0).any(1)
        if not inside.any():
            return cb
        P = P[inside][:, cols]
        gap = self.v[: self.k][inside] - self.B[: self.k][inside] @ self.c  # ≤ 0
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(P[None] > 0, B[:, None, cols] / P[None], np.inf).min(-1)  # (m, k')
        return cb + np.minimum(0.0, (ratio * gap[None]).min(1))

    def add(self, b: np.ndarray, value: float) -> None:
        support = np.flatnonzero(b > 1e-12)
        if len(support) == 1:  # a corner: lower its value directly
            s = support[0]
            self.c[s] = min(self.c[s], value)
            return
        key = np.round(b, 10).tobytes()
        j = self.index.get(key)
        if j is not None:  # a revisited belief: keep one point with the better value
            self.v[j] = min(self.v[j], value)
            return
        if value >= self.values(b[None])[0] - 1e-12:
            return  # no tighter than the interpolation already is
        self.index[key] = self.k
        if self.k == len(self.v):
            self.B = np.vstack([self.B, np.zeros_like(self.B)])
            self.v = np.concatenate([self.v, np.zeros_like(self.v)])
        self.B[self.k], self.v[self.k] = b, value
        self.k += 1


# ---------------------------------------------------------------------------------------------

def solve_hsvi(model: POMDP, epsilon: float = 1e-3, timeout: float = 10.0,
               max_depth: int = 1000, start: np.ndarray | None = None) -> HSVIResult:
    """Run HSVI on ``model`` from ``start`` (default ``model.start``) until gap ≤ ε or timeout (s)."""
    t0 = time.perf_counter()
    gamma = float(model.discount)
    if not 0 < gamma < 1:
        raise ModelError(f"HSVI needs a discount strictly between 0 and 1, the model has {gamma}; "
                         f"set 'discount:' below 1.")
    T, R, O = model.T, model.R, model.O
    A, S, _ = T.shape
    Z = O.shape[2]
    b0 = np.asarray(model.start if start is None else start, float)

    alphas = blind_lower(T, R, gamma)
    lower = _Lower(alphas, np.arange(A))
    Q = fib_upper(T, O, R, gamma, qmdp_upper(T, R, gamma), deadline=t0 + 0.1 * timeout)
    upper = _Upper(Q.max(0))
    counts = {"backups": 0}

    def successors(b):
        """P[a, s', z] = P(s', z | b, a) (A, S, Z), its (a, z) support and P(z | b, a) (A, Z)."""
        P = (b @ T)[:, :, None] * O  # T and O factorise: never form the (A, S, S, Z) tensor
        pz = P.sum(1)
        return P, pz, pz > 1e-15

    def upper_q(b, P, live):
        ub = np.zeros((A, Z))
        ub[live] = upper.values(P.transpose(0, 2, 1)[live])
        return b @ R.T + gamma * ub.sum(1)

    def backup(b):
        P, pz, live = successors(b)
        q = upper_q(b, P, live)
        upper.add(b, float(q.max()))
        # lower: for each possible (a, z) the best current vector at the successor belief;
        # impossible pairs may take any vector (every choice is some policy's value)
        best = np.zeros((A, Z), int)
        best[live] = (P.transpose(0, 2, 1)[live] @ lower.V.T).argmax(1)
        W = np.einsum("atz,azt->at", O, lower.V[best])  # Σ_z O[a,s',z] α_{a,z}(s')
        cand = R + gamma * np.einsum("ast,at->as", T, W)
        a = int(np.argmax(cand @ b))
        if cand[a] @ b > lower.values(b[None])[0] + 1e-12:
            lower.add(cand[a], a)
        counts["backups"] += 1

    history = []
    trials = 0
    gap0 = upper.values(b0[None])[0] - lower.values(b0[None])[0]
    while gap0 > epsilon and time.perf_counter() - t0 < timeout:
        b, path = b0, []
        for depth in range(max_depth):
            lo, up = lower.values(b[None])[0], upper.values(b[None])[0]
            if up - lo <= epsilon * gamma ** (-depth) or time.perf_counter() - t0 > timeout:
                break
            path.append(b)
            # backing up on the way down as well as on the way back spreads improvements
            # around cycles (e.g. Tiger's reset to b₀) within one trial
            backup(b)
            P, pz, live = successors(b)
            a = int(np.argmax(upper_q(b, P, live)))
            zs = np.flatnonzero(live[a])
            if len(zs) == 0:
                break
            flat = P[a].T[zs]  # (k, S')
            width = upper.values(flat) - lower.values(flat)  # = pz · gap(b_az): homogeneous
            excess = width - pz[a, zs] * epsilon * gamma ** (-(depth + 1))
            z = zs[int(np.argmax(excess))]
            b = P[a, :, z] / pz[a, z]
        for bb in reversed(path):
            if time.perf_counter() - t0 > timeout:
                break
            backup(bb)
        trials += 1
        lo0, up0 = lower.values(b0[None])[0], upper.values(b0[None])[0]
        gap0 = up0 - lo0
        history.append((time.perf_counter() - t0, float(lo0), float(up0)))
        if not path:
            break
    lo0, up0 = float(lower.values(b0[None])[0]), float(upper.values(b0[None])[0])
    policy = AlphaPolicy(lower.V.copy(), lower.act.copy(), tuple(model.actions))
    return HSVIResult(policy, lo0, up0, time.perf_counter() - t0, trials, counts["backups"],
                      upper.k, bool(up0 - lo0 <= epsilon), history)
