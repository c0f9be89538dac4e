"""A finite POMDP with sparse transition and observation matrices, and the Bayes belief update (§2.3).

Conventions (Cassandra's): ``T[a, s, s']`` = P(s' | s, a); ``O[a, s', o]`` = P(o | s', a);
``R[a, s]`` = expected immediate reward of doing ``a`` in ``s``. When a model's rewards depend on
``s'`` or ``o`` as well, ``R_full[a, s, s', o]`` keeps them and ``R`` is their expectation.

T and O are held as one ``scipy.sparse`` CSR matrix per action (``Ts[a]`` (S, S), ``Os[a]``
(S, Z)): the benchmark models have a few successors per state, and a dense (A, S, S) array of
RockSample[5,7] alone is 1 GB. ``model.T`` / ``model.O`` give the dense arrays, built on first
use, for the small chapter-2 models and the tests.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..core.errors import ModelError

DEFAULT_MAX_BYTES = 2 * 10**9  # what a model and its solve may take unless told otherwise
BELIEF_POINTS = 1000  # belief points and alpha vectors counted in the working set
PROCESS_BYTES = 200 * 10**6  # the interpreter, numpy, numba and the compiled kernels
ENTRY_BYTES = 12  # a CSR entry: float64 value + int32 column


def model_bytes(S: int, A: int, Z: int, nnz_T: int | None = None, nnz_O: int | None = None,
                full_rewards: bool = False) -> int:
    """Estimated peak memory (bytes) of a process reading and solving a sparse model.

    nnz_T / nnz_O: the nonzero entries of T and O over all actions (None: the fewest possible,
    one per row). Counted: the parser's entry lists (~40 bytes an entry: index arrays and the
    sort that keeps the last write) and the CSR matrices; the solver's copies of T's and O's
    rows (16 bytes an entry), its corner children (an entry of T times Z, 12 bytes) and the
    dense (A, Z, S) observation table; ~1,000 belief points (P, support indices: 16·S bytes
    each) and alpha vectors; R_full (A, S, S, Z) when given; and the process itself.
    """
    S, A, Z = int(S), int(A), int(Z)
    nT = A * S if nnz_T is None else int(nnz_T)
    nO = A * S if nnz_O is None else int(nnz_O)
    parse = 40 * (nT + nO)
    stored = ENTRY_BYTES * (nT + nO) + 8 * 2 * A * (S + 1)
    solver = 16 * (nT + nO) + 12 * nT * Z + 8 * 3 * A * Z * S
    working = 3 * BELIEF_POINTS * 16 * S
    rewards = 8 * A * S * S * Z if full_rewards else 0
    return parse + stored + solver + working + rewards + PROCESS_BYTES


def _as_csr_stack(M, rows: int, cols: int, what: str) -> tuple[sp.csr_matrix, ...]:
    """A dense (A, rows, cols) array or a sequence of A (rows, cols) matrices → A CSR float64."""
    if isinstance(M, np.ndarray):
        if M.ndim != 3 or M.shape[1:] != (rows, cols):
            raise ModelError(f"model: {what} has shape {M.shape}, expected (actions, {rows}, {cols}); "
                             f"give one {rows}×{cols} matrix per action.")
        return tuple(sp.csr_matrix(m, dtype=float) for m in M)
    out = tuple(sp.csr_matrix(m, dtype=float) for m in M)
    for m in out:
        if m.shape != (rows, cols):
            raise ModelError(f"model: a {what} matrix has shape {m.shape}, expected ({rows}, {cols}); "
                             f"give one {rows}×{cols} matrix per action.")
        m.sum_duplicates()
        m.eliminate_zeros()
    return out


class POMDP:
    """A finite, discounted POMDP (rewards to maximise), immutable.

    states/actions/observations: names; T: (A, S, S) array or A sparse (S, S) matrices; O: (A, S, Z)
    array or A sparse (S, Z); R: (A, S); start: (S,) initial belief; R_full: (A, S, S, Z) or None.
    """

    __slots__ = ("states", "actions", "observations", "Ts", "Os", "R", "discount", "start", "R_full",
                 "meta", "_dense")

    def __init__(self, states, actions, observations, T, O, R, discount, start, R_full=None, meta=None):
        S, Z = len(states), len(observations)
        values = dict(states=tuple(states), actions=tuple(actions), observations=tuple(observations),
                      Ts=_as_csr_stack(T, S, S, "T"), Os=_as_csr_stack(O, S, Z, "O"),
                      R=np.asarray(R, float), discount=float(discount), start=np.asarray(start, float),
                      R_full=None if R_full is None else np.asarray(R_full, float),
                      meta={} if meta is None else dict(meta), _dense={})
        for k, v in values.items():
            object.__setattr__(self, k, v)

    def __setattr__(self, name, value):
        raise AttributeError("a POMDP is immutable")

    def __reduce__(self):  # pickle and copy through the constructor (attributes cannot be set)
        return (POMDP, (self.states, self.actions, self.observations, self.Ts, self.Os, self.R, self.discount,
                        self.start, self.R_full, self.meta))

    @property
    def shape(self) -> tuple[int, int, int]:
        return len(self.states), len(self.actions), len(self.observations)

    @property
    def nnz(self) -> tuple[int, int]:
        """Nonzero entries of T and of O over all actions."""
        return sum(m.nnz for m in self.Ts), sum(m.nnz for m in self.Os)

    @property
    def T(self) -> np.ndarray:
        """(A, S, S) dense transitions, built on first use (small models only)."""
        return self._densify("T", self.Ts)

    @property
    def O(self) -> np.ndarray:
        """(A, S, Z) dense observation probabilities, built on first use (small models only)."""
        return self._densify("O", self.Os)

    def _densify(self, key: str, mats) -> np.ndarray:
        if key not in self._dense:
            self._dense[key] = np.stack([m.toarray() for m in mats])
        return self._dense[key]

    def validate(self, where: str = "model", tol: float = 1e-5) -> "POMDP":
        """Raise ModelError unless every distribution sums to one."""
        S, A, Z = self.shape
        if len(self.Ts) != A or len(self.Os) != A or self.R.shape != (A, S):
            raise ModelError(f"{where}: {len(self.Ts)} T and {len(self.Os)} O matrices and rewards "
                             f"{self.R.shape} do not match {S} states, {A} actions, {Z} observations.")
        if not 0.0 <= self.discount <= 1.0:
            raise ModelError(f"{where}: discount {self.discount} is outside [0, 1]; set it in (0, 1).")
        for name, mats in (("T", self.Ts), ("O", self.Os)):
            for a, m in enumerate(mats):
                sums = np.asarray(m.sum(1)).ravel()
                if (m.data < 0).any():
                    raise ModelError(f"{where}: {name} for action {self.actions[a]!r} has a negative "
                                     f"probability; give probabilities in [0, 1].")
                bad = np.flatnonzero(np.abs(sums - 1.0) > tol)
                if len(bad):
                    s = bad[0]
                    raise ModelError(f"{where}: {name} row for action {self.actions[a]!r}, state "
                                     f"{self.states[s]!r} sums to {sums[s]:.6g}, not 1.")
        if abs(self.start.sum() - 1.0) > tol or (self.start < 0).any():
            raise ModelError(f"{where}: the start distribution sums to {self.start.sum():.6g}, not 1.")
        return self

    def same_as(self, other: "POMDP", atol: float = 1e-9) -> bool:
        """Equal names, arrays and discount (the round-trip test's notion of equality)."""
        def close(x, y):
            if x is None or y is None:
                return x is None and y is None
            return x.shape == y.shape and np.allclose(x, y, atol=atol)

        def close_sparse(xs, ys):
            return len(xs) == len(ys) and all(x.shape == y.shape and (abs(x - y) > atol).nnz == 0
                                              for x, y in zip(xs, ys))

        return (self.states == other.states and self.actions == other.actions
                and self.observations == other.observations
                and abs(self.discount - other.discount) <= atol
                and close_sparse(self.Ts, other.Ts) and close_sparse(self.Os, other.Os)
                and all(close(x, y) for x, y in ((self.R, other.R), (self.start, other.start),
                                                 (self.R_full, other.R_full))))


def expected_reward(Ts, Os, R_full: np.ndarray) -> np.ndarray:
    """R[a, s] = Σ_{s', o} T[a, s, s'] O[a, s', o] R_full[a, s, s', o] (Ts, Os: per-action
    matrices, dense or sparse).  Returns (A, S)."""
    A, S = R_full.shape[:2]
    R = np.empty((A, S))
    for a in range(A):
        T = Ts[a].toarray() if sp.issparse(Ts[a]) else np.asarray(Ts[a])
        O = Os[a].toarray() if sp.issparse(Os[a]) else np.asarray(Os[a])
        R[a] = np.einsum("st,to,sto->s", T, O, R_full[a])
    return R


def belief_update(model: POMDP, belief: np.ndarray, action: int, obs: int,
                  model_error: float = 0.0) -> tuple[np.ndarray, float]:
    """Bayes filter: b'(s') ∝ O'[a, s', o] Σ_s T[a, s, s'] b(s).  Returns (b' (S,), P(o | b, a)).

    ``model_error`` e mixes a reading the model cannot explain into the observation model,
    O' = (1 − e)·O + e/|Z|: the filter is then Bayes-optimal for "the model, or with
    probability e an arbitrary reading". A reading the model gives probability 0 thus leaves
    the transition prediction (what the actions say) instead of a belief built from the
    reading alone; with e = 0 the plain filter runs, and an impossible reading falls back to
    the prediction too. P is under O' (0 when e = 0 and the reading is impossible).
    """
    pred = model.Ts[action].T @ belief
    like = model.Os[action][:, obs].toarray().ravel()
    if model_error > 0:
        like = (1.0 - model_error) * like + model_error / len(model.observations)
    post = pred * like
    p = float(post.sum())
    if p > 0:
        return post / p, p
    return pred, 0.0
