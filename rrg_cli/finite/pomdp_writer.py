"""Cassandra's ``.pomdp`` format, written: the inverse of :mod:`rrg_cli.finite.pomdp_format`'s reader
(sparse T/O rows as single entries, rewards by (a, s) or in full), written atomically."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..core.atomic import atomic_write
from .pomdp import POMDP
from .pomdp_format import _ENTRY, _MATRIX_WORDS, _PREAMBLE


def _fmt(x: float) -> str:
    return repr(float(x)) if not float(x).is_integer() else str(int(x)) if abs(x) < 1e15 else repr(float(x))


def _safe_name(name: str) -> bool:
    return re.fullmatch(r"[A-Za-z][A-Za-z0-9_\-]*", name) is not None and name not in _PREAMBLE | _ENTRY | _MATRIX_WORDS


def format_pomdp(m: POMDP) -> str:
    """The model as ``.pomdp`` text: sparse T/O entries (matrix rows), R by (a, s) or in full."""
    S, A, Z = m.shape
    lines = [f"# written by rrg: {S} states, {A} actions, {Z} observations",
             f"discount: {_fmt(m.discount)}", "values: reward"]

    def decl(key, names):
        if all(_safe_name(n) for n in names) and not all(n == str(k) for k, n in enumerate(names)):
            lines.append(f"{key}: " + " ".join(names))
        else:
            lines.append(f"{key}: {len(names)}")

    decl("states", m.states)
    decl("actions", m.actions)
    decl("observations", m.observations)
    lines.append("start: " + " ".join(_fmt(p) for p in m.start))
    st = [n if _safe_name(n) else str(k) for k, n in enumerate(m.states)]
    ac = [n if _safe_name(n) else str(k) for k, n in enumerate(m.actions)]
    ob = [n if _safe_name(n) else str(k) for k, n in enumerate(m.observations)]
    # sparse rows as single entries, dense ones as a row of numbers
    # sparse rows as single entries, dense ones (a quarter or more of the row nonzero) as numbers
    for key, mats, targets in (("T", m.Ts, st), ("O", m.Os, ob)):
        for a in range(A):
            M = mats[a]
            width = M.shape[1]
            for s in range(S):
                lo, hi = M.indptr[s], M.indptr[s + 1]
                cols, vals = M.indices[lo:hi], M.data[lo:hi]
                if len(cols) <= 3 or 4 * len(cols) < width:
                    lines += [f"{key}: {ac[a]} : {st[s]} : {targets[j]} {_fmt(p)}" for j, p in zip(cols, vals)]
                else:
                    row = np.zeros(width)
                    row[cols] = vals
                    lines += [f"{key}: {ac[a]} : {st[s]}", " ".join(_fmt(p) for p in row)]
    if m.R_full is None:
        for a in range(A):
            for s in np.flatnonzero(m.R[a]):
                lines.append(f"R: {ac[a]} : {st[s]} : * : * {_fmt(m.R[a, s])}")
    else:
        for a, s, t in zip(*np.nonzero(np.abs(m.R_full).sum(-1))):
            lines += [f"R: {ac[a]} : {st[s]} : {st[t]}", " ".join(_fmt(v) for v in m.R_full[a, s, t])]
    return "\n".join(lines) + "\n"


def write_pomdp(m: POMDP, path: Path) -> Path:
    """Write atomically (:func:`rrg_cli.core.atomic.atomic_write`)."""
    return atomic_write(path, lambda tmp: tmp.write_text(format_pomdp(m)))
