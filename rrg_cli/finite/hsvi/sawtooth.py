"""The compiled sawtooth of the upper bound (:class:`~.upper.UpperBound`) and its point pruning.

Beliefs and points carry their supports as bit sets (W = ⌈S/64⌉ uint64 words) and index lists,
so a containment test is a few word operations and a ratio visits the point's support only.
"""

from __future__ import annotations

import numba
import numpy as np


def _support_bits(mask: np.ndarray) -> np.ndarray:
    """(m, S) bool → (m, W) uint64 bit sets (W = ⌈S/64⌉), for containment tests in the kernels."""
    m, S = mask.shape
    W = (S + 63) // 64
    padded = np.zeros((m, W * 64), bool)
    padded[:, :S] = mask
    return np.packbits(padded, axis=1, bitorder="little").view(np.uint64).reshape(m, W)


@numba.njit(cache=True, inline="always")
def _within(sub, sup):  # pragma: no cover - compiled
    """Whether the support bit set ``sub`` (W,) lies within ``sup`` (W,)."""
    for w in range(sub.shape[0]):
        if sub[w] & ~sup[w]:
            return False
    return True


@numba.njit(cache=True, inline="always")
def _least_ratio(num, den, idx, n):  # pragma: no cover - compiled
    """min over the first n states s of idx of num[s] / den[s] (the sawtooth's scale)."""
    r = np.inf
    for p in range(n):
        s = idx[p]
        t = num[s] / den[s]
        if t < r:
            r = t
    return r


@numba.njit(cache=True, inline="always")
def _support_of(x, supp):  # pragma: no cover - compiled
    """The states where x (S,) > 0, into the first entries of supp (S,); returns how many."""
    n = 0
    for s in range(x.shape[0]):
        if x[s] > 0.0:
            supp[n] = s
            n += 1
    return n


@numba.njit(cache=True, inline="always")
def _listed_terms(x, xbits, supp, n, P, pbits, pidx, pn, gap, order, start, base, best):  # pragma: no cover
    """best[a] ← min(best[a], base[a] + r_i(x) gap[i, a]) over the listed points i whose support
    lies within x's (supp: the n states of x's support, xbits its bit set): the sawtooth at one
    belief x (S,) through the point lists (see :func:`_indexed_sawtooth_kernel`)."""
    A = best.shape[0]
    for p in range(n):
        t = supp[p]
        for ii in range(start[t], start[t + 1]):
            i = order[ii]
            if not _within(pbits[i], xbits):
                continue
            r = _least_ratio(x, P[i], pidx[i], pn[i])
            for a in range(A):
                v = base[a] + r * gap[i, a]
                if v < best[a]:
                    best[a] = v


@numba.njit(cache=True, nogil=True)
def _sawtooth_kernel(X, xbits, P, pbits, pidx, pn, gap, C, cmin, out):  # pragma: no cover - compiled
    """out[j, a] ← min(out[j, a], the sawtooth terms of every point at x_j) (see :class:`~.upper.UpperBound`).

    X (m, S) beliefs, xbits (m, W) their supports; P (k, S) points, pbits (k, W), pidx (k, S)
    with pn (k,) the support indices; gap (k, A) = q_i − Q·b_i; out (m, A) holds Q·x_j on entry.
    A point is contained when its support bits are a subset of x's (a few word operations), and
    then its term is Q_a·x + r gap[i, a] with r = min_{s ∈ supp b_i} x(s)/b_i(s). C (A, S) ≥ 0
    are the ε-support penalties Q_a − L_a and cmin (S,) their minimum over a (C empty: plain
    sawtooth): a point whose support reaches states where x is 0 still gives
    Q_a·x + r (gap[i, a] + Σ_{s: x(s)=0} b_i(s) C[a, s]), with r the ratio over the states
    where x > 0, once the missing mass is cheap enough for some action.
    """
    m, A = out.shape
    k = pbits.shape[0]
    eps = C.shape[0] > 0
    base = out.copy()
    mingap = np.empty(k)
    minpen = np.zeros(k)
    pa = np.empty(A)
    for i in range(k):
        g = np.inf
        for a in range(A):
            g = min(g, gap[i, a])
        mingap[i] = g
        if eps:
            c = np.inf
            for p in range(pn[i]):
                s = pidx[i, p]
                c = min(c, P[i, s] * cmin[s])
            minpen[i] = c
    for j in range(m):
        for i in range(k):
            if mingap[i] >= 0.0:
                continue  # no action's term is below the vectors' bound
            if _within(pbits[i], xbits[j]):
                r = _least_ratio(X[j], P[i], pidx[i], pn[i])
                for a in range(A):
                    v = base[j, a] + r * gap[i, a]
                    if v < out[j, a]:
                        out[j, a] = v
                continue
            if not eps or mingap[i] + minpen[i] >= 0.0:
                continue  # even its cheapest state, missing, costs more than the point gains
            # ε-support: one pass over supp b_i (heaviest penalties first, so that a hopeless
            # point is usually given up at its first missing state) for r over the present
            # states and the cheapest penalty of the missing ones
            r = np.inf
            pen = 0.0
            for p in range(pn[i]):
                s = pidx[i, p]
                if X[j, s] > 0.0:
                    t = X[j, s] / P[i, s]
                    if t < r:
                        r = t
                else:
                    pen += P[i, s] * cmin[s]
                    if mingap[i] + pen >= 0.0:
                        break
            if mingap[i] + pen >= 0.0 or r == np.inf:
                continue
            for a in range(A):
                pa[a] = gap[i, a]
            for p in range(pn[i]):
                s = pidx[i, p]
                if X[j, s] <= 0.0:
                    for a in range(A):
                        pa[a] += P[i, s] * C[a, s]
            for a in range(A):
                if pa[a] < 0.0:
                    v = base[j, a] + r * pa[a]
                    if v < out[j, a]:
                        out[j, a] = v


@numba.njit(cache=True, nogil=True)
def _indexed_sawtooth_kernel(X, xbits, P, pbits, pidx, pn, gap, order, start, out):  # pragma: no cover
    """The plain sawtooth of :func:`_sawtooth_kernel` (no ε-support) over candidate points only.

    order/start: the useful points (some gap < 0) listed by key state, CSR style (the points
    keyed to state s are order[start[s]:start[s+1]]). Each point is keyed to one state of its
    own support, so a point whose support lies within x's is listed under one of x's states:
    visiting the lists of supp x finds every contained point once, and only ~1 % of the points
    are candidates on the box (against a containment test for every point).
    """
    m, S = X.shape
    base = out.copy()
    supp = np.empty(S, np.int64)
    for j in range(m):
        n = _support_of(X[j], supp)
        _listed_terms(X[j], xbits[j], supp, n, P, pbits, pidx, pn, gap, order, start, base[j], out[j])


@numba.njit(cache=True, nogil=True)
def _prune_kernel(P, pbits, pidx, pn, base, gap, order, start, visit, v, kept):  # pragma: no cover
    """HSVI2's point pruning (:meth:`~.upper.UpperBound.prune`) without the (k, k) table of pair values.

    Visiting the points in ``visit`` order, point i is dropped when some point j kept before it
    bounds its belief as tightly: max_a (base[i, a] + r_j(b_i) min(gap[j, a], 0)) ≤ v[i] when
    supp b_j ⊆ supp b_i, else max_a base[i, a] ≤ v[i]. P (k, S); base (k, A) = Q·b_i; v (k,) the
    points' values; order/start list the useful points (as for :func:`_indexed_sawtooth_kernel`:
    any other j gives max_a base[i, a]); kept (k,) the survivors so far on entry (False for the
    points in ``visit``), the survivors on exit.
    """
    k, A = base.shape
    nkept = 0  # kept by an earlier call over a first part of the visit order
    for i in range(k):
        if kept[i]:
            nkept += 1
    for i in visit:
        top = -np.inf
        for a in range(A):
            top = max(top, base[i, a])
        drop = nkept > 0 and top <= v[i] + 1e-12
        p = 0
        while not drop and p < pn[i]:
            s = pidx[i, p]
            p += 1
            for jj in range(start[s], start[s + 1]):
                j = order[jj]
                if not kept[j] or not _within(pbits[j], pbits[i]):
                    continue
                r = _least_ratio(P[i], P[j], pidx[j], pn[j])
                best = -np.inf
                for a in range(A):
                    best = max(best, base[i, a] + r * min(gap[j, a], 0.0))
                if best <= v[i] + 1e-12:
                    drop = True
                    break
        if not drop:
            kept[i] = True
            nkept += 1


@numba.njit(cache=True, nogil=True)
def _sparse_rows_kernel(indptr, indices, data, Q, P, pbits, pidx, pn, gap, order, start, out):  # pragma: no cover
    """The plain sawtooth at each row of a CSR matrix (indptr, indices, data) of beliefs, through the
    point lists (as :func:`_indexed_sawtooth_kernel`), without a dense copy of the rows: each row
    is scattered into one dense buffer and cleared after. Q (A, S); out (m, A) gets the values."""
    m, A = out.shape
    S = Q.shape[1]
    W = pbits.shape[1]
    x = np.zeros(S)
    xbits = np.zeros(W, np.uint64)
    supp = np.empty(S, np.int64)
    base = np.empty(A)
    for j in range(m):
        xbits[:] = 0
        base[:] = 0.0
        n = 0
        for e in range(indptr[j], indptr[j + 1]):
            t = indices[e]
            v = data[e]
            if v <= 0.0:
                continue
            x[t] = v
            supp[n] = t
            n += 1
            xbits[t >> 6] |= np.uint64(1) << np.uint64(t & 63)
            for h in range(A):
                base[h] += Q[h, t] * v
        out[j, :] = base
        _listed_terms(x, xbits, supp, n, P, pbits, pidx, pn, gap, order, start, base, out[j])
        for p in range(n):
            x[supp[p]] = 0.0
