"""Backups at beliefs over sparse T and O: the compiled lower backup (point-based, Γ) and upper
Q-values (through the sawtooth), the one-belief evaluation of a trial, and the corner sweep."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np

from .bounds import as_csr, observed_transitions
from .lower import LowerBound
from .sawtooth import _listed_terms, _support_of
from .upper import UpperBound


def _flat_rows(mats):
    """A CSR matrices (S, K) as per-(a, s) lists of their nonzeros: ptr (A, S+1) into flat column
    indices (int64) and values — T's successors per (a, s), O's observations per (a, s')."""
    ptr = np.stack([m.indptr for m in mats]).astype(np.int64)
    off = np.concatenate([[0], np.cumsum([m.nnz for m in mats])])
    ptr += off[:-1, None]
    cols = np.concatenate([m.indices for m in mats]).astype(np.int64)
    vals = np.concatenate([m.data for m in mats]).astype(float)
    return ptr, cols, vals


@numba.njit(cache=True, inline="always")
def _successors(b, a, tptr, tt, tp, c, supp):  # pragma: no cover - compiled
    """c ← b T_a over T's nonzeros (tptr/tt/tp, :func:`_flat_rows`; c (S,) zero on entry) and
    its support into supp; returns the support's size."""
    for s in range(c.shape[0]):
        bs = b[s]
        if bs > 0.0:
            for e in range(tptr[a, s], tptr[a, s + 1]):
                c[tt[e]] += bs * tp[e]
    return _support_of(c, supp)


@numba.njit(cache=True, nogil=True)
def _upper_q_kernel(B, tptr, tt, tp, R, gamma, optr, oz, op, Q, pbits, P, pidx, pn, gap, order, start,
                    q, pz):  # pragma: no cover - compiled
    """Upper Q-values q[j, a] = R_a·b + γ Σ_z U(τ(b, a, z)) at every row b of B (m, S), U the
    plain indexed sawtooth (:func:`_indexed_sawtooth_kernel`), without building the children.

    Sparse throughout: c_a = b T_a over supp b (T's nonzeros tptr/tt/tp, :func:`_flat_rows`),
    each child x_z = c_a ⊙ O[a, ·, z] as a list over supp c_a (O's nonzeros optr/oz/op), and
    the points visited through the lists of supp x_z. Q (A, S) the vectors; P, pbits, pidx, pn,
    gap, order, start as for the indexed sawtooth. Writes q (m, A) and pz (m, A, Z) =
    P(z | b, a); children with pz ≤ 1e-15 count as 0 (as in :meth:`Backups.evaluate`).
    """
    m, S = B.shape
    A = R.shape[0]
    Z = pz.shape[2]
    W = pbits.shape[1]
    c = np.zeros(S)
    bsupp = np.empty(S, np.int64)
    csupp = np.empty(S, np.int64)
    cnt = np.zeros(Z, np.int64)
    cidx = np.empty((Z, S), np.int64)
    cval = np.empty((Z, S))
    x = np.zeros(S)
    xbits = np.zeros(W, np.uint64)
    base = np.empty(A)
    best = np.empty(A)
    for j in range(m):
        nb = _support_of(B[j], bsupp)
        for a in range(A):
            rb = 0.0
            for p in range(nb):
                s = bsupp[p]
                rb += R[a, s] * B[j, s]
            nc = _successors(B[j], a, tptr, tt, tp, c, csupp)
            cnt[:] = 0
            for p in range(nc):
                t = csupp[p]
                for e in range(optr[a, t], optr[a, t + 1]):
                    z = oz[e]
                    cidx[z, cnt[z]] = t
                    cval[z, cnt[z]] = c[t] * op[e]
                    cnt[z] += 1
                c[t] = 0.0
            total = 0.0
            for z in range(Z):
                n = cnt[z]
                mass = 0.0
                for p in range(n):
                    mass += cval[z, p]
                pz[j, a, z] = mass
                if mass <= 1e-15:
                    continue
                xbits[:] = 0
                for h in range(A):
                    base[h] = 0.0
                for p in range(n):
                    t = cidx[z, p]
                    v = cval[z, p]
                    x[t] = v
                    xbits[t >> 6] |= np.uint64(1) << np.uint64(t & 63)
                    for h in range(A):
                        base[h] += Q[h, t] * v
                best[:] = base
                _listed_terms(x, xbits, cidx[z], n, P, pbits, pidx, pn, gap, order, start, base, best)
                u = best[0]
                for h in range(1, A):
                    if best[h] > u:
                        u = best[h]
                total += u
                for p in range(n):
                    x[cidx[z, p]] = 0.0
            q[j, a] = rb + gamma * total


@numba.njit(cache=True, nogil=True)
def _lower_backup_kernel(B, tptr, tt, tp, R, gamma, optr, oz, op, Vt, n, V, alpha, act, value, lb):  # pragma: no cover
    """Point-based backups of Γ at every row of B (m, S), exploiting sparse beliefs, T and O.

    tptr/tt/tp: T's nonzeros per (a, s) (:func:`_flat_rows`), R (A, S); optr/oz/op: O's
    nonzeros per (a, s') (:func:`_flat_rows`); Vt (S, ≥ n) the vectors as its first n columns (the
    whole buffer is passed: contiguous, it compiles to faster loads than a strided view), V the
    same vectors as rows (≥ n, S): the scores read columns over supp c_a, the new vector reads the
    chosen vectors' rows from end to end (by columns, a cache miss a state: 60 % of the kernel's
    time at 12,545 states). For b = B[j],
    c_a = b T_a, the child (a, z) scores Σ_s' c_a(s') O[a, s', z] α_i(s') are accumulated over
    supp c_a only (a score row is cleared when its z is first reached); with α_{a,z} the best
    vector of each child (vector 0 where P(z | b, a) = 0: any choice keeps a lower bound),
    α_a = R_a + γ T_a Σ_z O[a, ·, z] α_{a,z} and the best a at b are written to alpha[j] (S,),
    act[j], value[j] = α·b; lb[j] (A, Z) gets the lower bound at each unnormalised child.
    """
    m, S = B.shape
    A = R.shape[0]
    Z = lb.shape[2]
    c = np.empty(S)
    sc = np.empty((Z, n))
    pz = np.empty(Z)
    seen = np.empty(Z, np.bool_)
    best = np.empty(Z, np.int64)
    W = np.empty(S)
    cand = np.empty(S)
    supp = np.empty(S, np.int64)
    for j in range(m):
        value[j] = -np.inf
        for a in range(A):
            c[:] = 0.0
            k = _successors(B[j], a, tptr, tt, tp, c, supp)
            pz[:] = 0.0
            seen[:] = False
            for q in range(k):
                t = supp[q]
                for e in range(optr[a, t], optr[a, t + 1]):
                    z = oz[e]
                    if not seen[z]:
                        seen[z] = True
                        sc[z, :] = 0.0
                    w = c[t] * op[e]
                    pz[z] += w
                    for i in range(n):
                        sc[z, i] += w * Vt[t, i]
            for z in range(Z):
                best[z] = 0
                lb[j, a, z] = 0.0
                if seen[z] and pz[z] > 1e-15:
                    bi = 0
                    bv = sc[z, 0]
                    for i in range(1, n):
                        if sc[z, i] > bv:
                            bv = sc[z, i]
                            bi = i
                    best[z] = bi
                    lb[j, a, z] = bv
            for t in range(S):
                w = 0.0
                for e in range(optr[a, t], optr[a, t + 1]):
                    w += op[e] * V[best[oz[e]], t]
                W[t] = w
            v = 0.0
            for s in range(S):
                x = 0.0
                for e in range(tptr[a, s], tptr[a, s + 1]):
                    x += tp[e] * W[tt[e]]
                cand[s] = R[a, s] + gamma * x
                v += cand[s] * B[j, s]
            if v > value[j]:
                value[j] = v
                act[j] = a
                alpha[j, :] = cand


class Backups:
    """Everything one belief's backup needs, computed once from the model's arrays.

    For a belief b, ``P[a, z, s'] = P(s', z | b, a)`` (A, Z, S) holds every child belief
    τ(b, a, z) unnormalised (scaled by P(z | b, a)) in one array, so the upper bound is read at
    all A·Z children in one call; the lower bound's side is a compiled kernel over the sparse
    beliefs and observations (:func:`_lower_backup_kernel`).
    """

    def __init__(self, T, O, R, gamma, threads: int = 1):
        """T, O: per-action matrices (sparse or dense) or dense (A, S, K) arrays; ``threads``: how
        many threads batches of backups may use (a pool of its own, :meth:`close` ends it)."""
        self.Ts, Os = as_csr(T), as_csr(O)
        self.TT = tuple(t.T.tocsr() for t in self.Ts)        # b T_a as T_aᵀ b
        # small models also keep T dense: a scipy product costs ~30 µs of overhead, a third of
        # Tiger's solve, against a few µs for a dense (S,) × (S, S) one
        A, S = len(self.Ts), self.Ts[0].shape[0]
        self.Td = np.stack([t.toarray() for t in self.Ts]) if A * S * S <= 1 << 20 else None
        self.R, self.gamma = np.ascontiguousarray(R, float), gamma
        self.Ot = np.ascontiguousarray(np.stack([o.toarray().T for o in Os]))  # (A, Z, S')
        self.A, self.Z = len(Os), Os[0].shape[1]
        self.optr, self.oz, self.op = _flat_rows(Os)
        self.tptr, self.tt, self.tp = _flat_rows(self.Ts)
        self.workers = max(1, int(threads))
        self.pool = ThreadPoolExecutor(self.workers) if self.workers > 1 else None

    def close(self) -> None:
        """End the pool's threads (the backups then run on the caller's thread)."""
        if self.pool is not None:
            self.pool.shutdown()
            self.pool, self.workers = None, 1

    def successors(self, a: int, B: np.ndarray) -> np.ndarray:
        """B T_a for the rows of B (m, S) → (m, S)."""
        if self.Td is not None:
            return B @ self.Td[a]
        return np.asarray(self.TT[a] @ B.T).T

    def lower_backups(self, B: np.ndarray, lower: LowerBound, threads: bool = True):
        """Point-based backups of Γ at the rows of B (m, S), on the pool's threads if ``threads``.

        Returns alpha (m, S), act (m,), value (m,) = α·b, and lb (m, A, Z) the lower bound at
        each unnormalised child.
        """
        B = np.ascontiguousarray(np.atleast_2d(B), dtype=float)
        m, S = B.shape
        alpha, act = np.empty((m, S)), np.zeros(m, np.int64)
        value, lb = np.empty(m), np.empty((m, self.A, self.Z))
        Vt, n, V = lower.columns()

        def rows(lo, hi):
            _lower_backup_kernel(B[lo:hi], self.tptr, self.tt, self.tp, self.R, float(self.gamma), self.optr,
                                 self.oz, self.op, Vt, n, V, alpha[lo:hi], act[lo:hi], value[lo:hi], lb[lo:hi])

        workers = self.workers if threads and self.pool is not None else 1
        if m < 16 or workers == 1:  # a thread hand-off costs more than a few beliefs' backups
            rows(0, m)
        else:       # the kernel releases the GIL: a share of the rows on each thread
            cuts = np.linspace(0, m, workers + 1).astype(int)
            list(self.pool.map(rows, cuts[:-1], cuts[1:]))
        return alpha, act, value, lb

    def upper_q(self, B: np.ndarray, upper: UpperBound, reach: np.ndarray | None = None, thr: float = 0.0,
                chunk: int = 128, threads: bool = True, halted=None, children_chunk: int | None = None):
        """Upper Q-values (m, A) at the rows of B (m, S) from their children's current bounds.

        With ``reach`` (m,), also the children of each row's greedy action reached with
        probability reach·P(z | b, a) ≥ thr: their beliefs (n, S), normalised, and reaches (n,).
        Rows go ``chunk`` at a time, on the pool's threads if ``threads``: where the point lists pay
        (:meth:`UpperBound.lists_pay`), one compiled kernel over sparse beliefs
        (:func:`_upper_q_kernel`, which releases the GIL); else the live children (~95 of
        the A·Z per belief on the box) are built in numpy and read by the full sawtooth.
        ``halted``: a callable checked before each chunk (one thread only); None is returned
        once it is true; with ``children_chunk`` the children are found that many rows at a time,
        ``halted`` checked between (on a dense model of thousands of states they take seconds).
        """
        B = np.ascontiguousarray(B, dtype=float)
        m = len(B)
        q, pz = np.empty((m, self.A)), np.empty((m, self.A, self.Z))
        Q, points, lists, _ = upper.snapshot(B)
        if lists is not None:
            def part(lo):
                hi = min(lo + chunk, m)
                self._sparse_q(B[lo:hi], Q, points, lists, q[lo:hi], pz[lo:hi])
        else:
            def part(lo):
                Bc = B[lo: lo + chunk]
                C = np.stack([self.successors(a, Bc) for a in range(self.A)])  # (A, mc, S) successors
                pz[lo: lo + chunk] = np.einsum("amt,azt->maz", C, self.Ot)
                a, j, z = np.nonzero(pz[lo: lo + chunk].transpose(1, 0, 2) > 1e-15)
                vals = upper.values(C[a, j] * self.Ot[a, z])
                qc = Bc @ self.R.T                                      # (mc, A)
                qc += self.gamma * np.bincount(j * self.A + a, vals, minlength=qc.size).reshape(qc.shape)
                q[lo: lo + chunk] = qc

        if threads and self.pool is not None:
            list(self.pool.map(part, range(0, m, chunk)))
        else:
            for lo in range(0, m, chunk):
                if halted is not None and halted():
                    return None
                part(lo)
        if reach is None:
            return q
        act = q.argmax(1)
        pa = pz[np.arange(m), act]
        if children_chunk is None:
            return (q, *self.children_of(B, act, reach, thr, pa))
        X, w = [np.zeros((0, B.shape[1]))], [np.zeros(0)]
        for lo in range(0, m, children_chunk):
            if halted is not None and halted():
                return None
            sl = slice(lo, lo + children_chunk)
            Xc, wc = self.children_of(B[sl], act[sl], reach[sl], thr, pa[sl])
            X.append(Xc)
            w.append(wc)
        return q, np.concatenate(X), np.concatenate(w)

    def children_of(self, B: np.ndarray, act: np.ndarray, reach: np.ndarray, thr: float,
                    p: np.ndarray | None = None):
        """The children τ(b, act[j], z) of each row b of B (m, S) reached with probability
        reach[j]·P(z | b, act[j]) ≥ thr: their beliefs (n, S), normalised, and reaches (n,),
        row by row. p (m, Z): those P(z | b, act[j]), when known."""
        if p is None:
            p = np.empty((len(B), self.Z))
            for a in np.unique(act):
                rows = act == a
                p[rows] = self.successors(a, B[rows]) @ self.Ot[a].T
        j, z = np.nonzero((p > 1e-15) & (reach[:, None] * p >= thr))
        X = np.empty((len(j), B.shape[1]))
        for a in np.unique(act[j]):
            rows = np.flatnonzero(act[j] == a)
            X[rows] = self.successors(a, B[j[rows]]) * self.Ot[a, z[rows]] / p[j[rows], z[rows], None]
        return X, reach[j] * p[j, z]

    def _sparse_q(self, B, Q, points, lists, q, pz) -> None:
        """:func:`_upper_q_kernel` at the rows of B with a snapshot of the bound
        (:meth:`UpperBound.snapshot`)."""
        P, bits, idx, n, gap = points
        _upper_q_kernel(B, self.tptr, self.tt, self.tp, self.R, float(self.gamma), self.optr, self.oz, self.op,
                        Q, bits, P, idx, n, gap, *lists, q, pz)

    def children(self, b: np.ndarray):
        """(A, Z, S) unnormalised children and their (A, Z) probabilities."""
        succ = b @ self.Td if self.Td is not None else np.stack([t @ b for t in self.TT])  # (A, S)
        P = succ[:, None, :] * self.Ot
        return P, P.sum(-1)

    def evaluate(self, b, lower: LowerBound, upper: UpperBound):
        """The children of b and both bounds at them.

        Returns a dict: P (A, Z, S) children, pz (A, Z), live (A, Z) mask, flat (m, S) the live
        children, ub/lb (A, Z) the bounds at the children, q_up (A,) the upper Q-values, and
        the lower backup at b: alpha (S,), a_lo its action, v_lo = alpha·b.
        """
        A, Z = self.A, self.Z
        P, pz = self.children(b)
        live = pz > 1e-15
        flat = P[live]                                   # (m, S)
        ub = np.zeros((A, Z))
        ub[live] = upper.values(flat)
        alpha, act, value, lb = self.lower_backups(b[None], lower)
        q_up = self.R @ b + self.gamma * ub.sum(1)
        return dict(P=P, pz=pz, live=live, flat=flat, ub=ub, lb=lb[0], q_up=q_up,
                    alpha=alpha[0], a_lo=int(act[0]), v_lo=float(value[0]))

    def self_consistent(self, b, ev, upper: UpperBound, v0: float, rounds: int = 4) -> np.ndarray:
        """Upper Q-values at b (A,) that account for b's own future value in its children.

        A child x = τ(b, a, z) (unnormalised) with supp b ⊆ supp x is x = r b + y, y ≥ 0, so
        V*(x) ≤ r V*(b) + f(y) (convexity; f the vectors' bound). With u standing for the value
        at b, Q(a) ≤ α_a + β_a u where the children in the "active" set use that sawtooth term
        and the rest their current bound; V*(b) then lies below the fixed point
        u* = max_a α_a / (1 − β_a) (β_a = γ Σ r ≤ γ < 1), which is what a long run of backups at
        an (almost) self-looping belief would converge to — in closed form. Any active set gives
        a valid bound; a few rounds re-pick it at the new u for tightness.
        """
        live, flat, ub = ev["live"], ev["flat"], ev["ub"][ev["live"]]
        q = ev["q_up"]
        supp = b > 1e-12
        sub = flat[:, supp]
        contained = (sub > 0).all(1)
        if not contained.any():
            return q
        r = np.zeros(len(flat))
        r[contained] = (sub[contained] / b[supp]).min(1)
        Q = upper.Q                                           # one Q for both (the sweeps change it)
        fb = Q @ b                                            # (A,)
        kk = (flat @ Q.T - r[:, None] * fb).max(1)            # f(x − r b) ≤ max_a (Q_a·x − r Q_a·b)
        act_of = np.nonzero(live)[0]                          # the action of each live child
        rb = self.R @ b
        u = min(v0, float(q.max()))
        prev = None
        for _ in range(rounds):
            active = contained & (r * u + kk < ub)
            if not active.any() or (prev is not None and np.array_equal(active, prev)):
                break
            prev = active
            terms = np.where(active, kk, ub)
            alpha = rb + self.gamma * np.bincount(act_of, terms, minlength=self.A)
            beta = self.gamma * np.bincount(act_of, np.where(active, r, 0.0), minlength=self.A)
            u_new = float((alpha / (1.0 - beta)).max())
            if u_new >= u - 1e-12:
                break
            u = u_new
            q = np.minimum(q, alpha + beta * u)
        return q


class CornerSweep:
    """Backups of the upper vectors at every corner e_s, all at once (one FIB step with U).

    Q[a, s] ← R[a, s] + γ Σ_z U(τ(e_s, a, z)) keeps the invariant Q[a, s] ≥ Q*(e_s, a) for any
    valid U, and U is tighter than the vectors alone, so this tightens Q as the points improve.
    The corner children never change: they are built once, as a sparse matrix (dense rows of
    RockSample[5,7]'s would take 3 GB).
    """

    def __init__(self, T, O, R, gamma, TO=None):
        """TO: :func:`~.bounds.observed_transitions` of T and O when already built."""
        A, S = R.shape
        self.R, self.gamma, self.S, self.A = R, gamma, S, A
        X = observed_transitions(T, O) if TO is None else TO     # row (a, z, s), CSR
        live = np.flatnonzero(np.asarray(X.sum(1)).ravel() > 1e-15)
        self.X = X[live]                                           # (n, S): the corner children
        Z = X.shape[0] // (A * S)
        self.a, self.s = live // (Z * S), live % S
        self.key = self.a * S + self.s

    def __call__(self, upper: UpperBound) -> bool:
        vals = upper.values_sparse(self.X)
        Qnew = self.R.copy().ravel()
        Qnew += self.gamma * np.bincount(self.key, vals, minlength=self.A * self.S)
        return upper.lower_vectors(Qnew.reshape(self.A, self.S))
