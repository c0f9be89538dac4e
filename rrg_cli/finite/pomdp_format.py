"""Cassandra's ``.pomdp`` file format: read and write, the whole grammar.

Preamble: ``discount: f``, ``values: reward|cost``, ``states|actions|observations: N | names``,
``start: probs | uniform | name-or-index``, ``start include: ...``, ``start exclude: ...``.
Entries (later lines override earlier ones; ``*`` is a wildcard; states, actions and
observations may be named or given by 0-based index):

    T: a : s : s' f        T: a : s  <row | uniform | reset>    T: a  <matrix | uniform | identity>
    O: a : s' : o f        O: a : s' <row | uniform>            O: a  <matrix | uniform>
    R: a : s : s' : o f    R: a : s : s' <row over o>            R: a : s <matrix s' × o>

``cost`` files are negated on reading so the model always holds rewards to maximise. A
malformed file raises :class:`ModelError` naming the file and the line: numbers must be finite,
probabilities in [0, 1] and each distribution must sum to 1 (to 1e-5), the discount in (0, 1].

Speed: the text is split into tokens line by line with ``str.split`` (no token objects), cut
into statements at each keyword followed by ':', and every entry becomes a few integers in flat
lists; the sparse T and O (:mod:`rrg_cli.finite.pomdp`) are assembled at the end by numpy (a
sort keeps the last write of each entry, as the format says). Memory is estimated from the
entry counts before anything of the model's size is allocated (:func:`model_bytes`): a model
past ``max_bytes`` is refused, so a 25-line file declaring 10⁵ states cannot exhaust the machine.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from ..core.errors import ModelError
from .pomdp import DEFAULT_MAX_BYTES, POMDP, expected_reward, model_bytes

_NUM = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
_ID = re.compile(r"[A-Za-z][A-Za-z0-9_\-]*")
_BAD = re.compile(r"[^A-Za-z0-9_\-+.:*\s]")
_PREAMBLE = {"discount", "values", "states", "actions", "observations", "start"}
_ENTRY = {"T", "O", "R"}
_KEYWORDS = _PREAMBLE | _ENTRY
_MATRIX_WORDS = {"uniform", "identity", "reset"}
_DIMS = {"T": ("actions", "states", "states"), "O": ("actions", "states", "observations"),
         "R": ("actions", "states", "states", "observations")}


def _tokenize(text: str, where: str) -> tuple[list[str], list[int]]:
    """The tokens of the text (names, numbers, ':' and '*') and each one's line number."""
    toks: list[str] = []
    lines: list[int] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        cut = line.find("#")
        if cut >= 0:
            line = line[:cut]
        if ":" in line or "*" in line:
            line = line.replace(":", " : ").replace("*", " * ")
        parts = line.split()
        if not parts:
            continue
        bad = _BAD.search(line)
        if bad:
            raise ModelError(f"{where}: line {lineno}: unexpected character {bad.group()!r}; "
                             f"remove it or fix the syntax.")
        toks += parts
        lines += [lineno] * len(parts)
    return toks, lines


class _Rows:
    """The writes to one table (T or O) in file order: single entries, and whole rows from a
    source (a row of numbers, a matrix, uniform, identity, reset). ``order`` numbers every write."""

    def __init__(self):
        self.a: list[int] = []       # single entries with plain indices
        self.s: list[int] = []
        self.t: list[int] = []
        self.v: list[float] = []
        self.order: list[int] = []
        self.line: list[int] = []
        self.wild: list[tuple] = []  # single entries with a wildcard: (fields, v, order, line)
        self.rows: list[tuple] = []  # (a | None, s | None, source, order, line); None = every


class _Parser:
    def __init__(self, text: str, where: str, max_bytes: int = DEFAULT_MAX_BYTES):
        self.where = where
        self.max_bytes = max_bytes
        self.toks, self.lines = _tokenize(text, where)
        self.names: dict[str, list[str] | None] = {"states": None, "actions": None, "observations": None}
        self.index_of: dict[str, dict[str, int]] = {}
        self.discount: float | None = None
        self.discount_line = 0
        self.cost = False
        self.start_spec: tuple | None = None
        self.tables = {"T": _Rows(), "O": _Rows()}
        self.rewards: list[tuple] = []  # (fields, values | float, order, line)
        self.order = 0

    # -- helpers ---------------------------------------------------------------------------
    def fail(self, line: int | None, msg: str):
        """Raise the file's error; ``line`` None: a problem of the whole file (no line to name)."""
        at = "" if line is None else f" line {line}:"
        if ";" not in msg:  # every message says what would fix it
            msg += "; correct that line (Cassandra's .pomdp format)" if line is not None else "; add it to the file"
        raise ModelError(f"{self.where}:{at} {msg}.")

    def statements(self) -> list[int]:
        """Token indices where statements start: a keyword followed by ':' (or start include/exclude)."""
        toks = self.toks
        n = len(toks)
        return [i for i, t in enumerate(toks) if t in _KEYWORDS and i + 1 < n
                and (toks[i + 1] == ":" or (t == "start" and toks[i + 1] in ("include", "exclude")))]

    def numbers(self, toks: list[str], lo: int, line: int) -> list[float]:
        out = []
        for j, t in enumerate(toks):
            if not _NUM.fullmatch(t):
                self.fail(self.lines[lo + j], f"expected a number, found {t!r}")
            x = float(t)
            if x in (np.inf, -np.inf):
                self.fail(self.lines[lo + j], f"{t} is too large to be a number of the model")
            out.append(x)
        return out

    def ident_list(self, toks: list[str], lo: int) -> list[str]:
        for j, t in enumerate(toks):
            if not (_ID.fullmatch(t) or t.isdigit()):
                self.fail(self.lines[lo + j], f"expected a name, found {t!r}")
        return list(toks)

    # -- statements ------------------------------------------------------------------------
    def parse(self) -> POMDP:
        if not self.toks:
            self.fail(None, "holds no statements (it is empty or only comments); give a Cassandra .pomdp model")
        starts = self.statements()
        if not starts or starts[0] != 0:
            t = self.toks[0]
            self.fail(self.lines[0], f"expected a statement (discount, values, states, actions, "
                                     f"observations, start, T, O or R), found {t!r}")
        starts.append(len(self.toks))
        toks = self.toks
        for k in range(len(starts) - 1):
            i, j = starts[k], starts[k + 1]
            kw, line = toks[i], self.lines[i]
            self.order += 1
            if kw == "start" and toks[i + 1] in ("include", "exclude"):
                if i + 2 >= j or toks[i + 2] != ":":
                    self.fail(line, f"expected ':' after 'start {toks[i + 1]}'")
                self.start_spec = (toks[i + 1], self.ident_list(toks[i + 3: j], i + 3), line)
            elif kw in _ENTRY:
                self.entry(kw, i + 2, j, line)
            else:
                getattr(self, f"stmt_{kw}")(toks[i + 2: j], i + 2, line, kw)
        return self.build()

    def stmt_discount(self, body, lo, line, kw):
        vals = self.numbers(body, lo, line)
        if len(vals) != 1 or not 0 < vals[0] <= 1:
            self.fail(line, "discount needs one number in (0, 1]")
        self.discount, self.discount_line = vals[0], line

    def stmt_values(self, body, lo, line, kw):
        if len(body) != 1 or body[0] not in ("reward", "cost"):
            self.fail(line, f"values must be 'reward' or 'cost', not {' '.join(body)!r}")
        self.cost = body[0] == "cost"

    def stmt_declare(self, body, lo, line, kw):
        if self.rewards or any(t.a or t.wild or t.rows for t in self.tables.values()):
            self.fail(line, f"'{kw}' must come before the first T/O/R entry")
        if body and body[0].isdigit():
            n = int(body[0])
            if n <= 0:
                self.fail(line, f"'{kw}:' count must be positive")
            self.check_memory(line, **{kw: n})  # before listing n names
            if len(body) > 1:
                self.fail(self.lines[lo + 1], f"unexpected {body[1]!r}: expected a statement after '{kw}: {n}'")
            names = [str(k) for k in range(n)]
        else:
            names = self.ident_list(body, lo)
            if not names:
                self.fail(line, f"'{kw}:' needs a count or a list of names")
            if len(set(names)) != len(names):
                self.fail(line, f"duplicate name in '{kw}'")
        self.names[kw] = names
        self.index_of[kw] = {nm: k for k, nm in enumerate(names)}
        self.check_memory(line)

    stmt_states = stmt_actions = stmt_observations = stmt_declare

    def stmt_start(self, body, lo, line, kw):
        if not body:
            self.fail(line, "start needs a distribution, 'uniform' or a state")
        if len(body) == 1 and _ID.fullmatch(body[0]):
            self.start_spec = ("uniform" if body[0] == "uniform" else "state", body[0], line)
        elif len(body) == 1 and body[0].isdigit():
            self.start_spec = ("state", body[0], line)
        else:
            self.start_spec = ("probs", self.numbers(body, lo, line), line)

    def check_memory(self, line: int | None, nnz_T: int | None = None, nnz_O: int | None = None,
                     full_rewards: bool = False, **counts) -> None:
        """Refuse a model whose arrays (and the solver's working set, :func:`model_bytes`) would
        pass ``max_bytes``; undeclared counts are taken as 1 and unknown entry counts as one per
        row, so this holds from the first declaration on."""
        known = {k: counts.get(k, len(v) if v is not None else None) for k, v in self.names.items()}
        n = {k: v or 1 for k, v in known.items()}
        need = model_bytes(n["states"], n["actions"], n["observations"], nnz_T, nnz_O, full_rewards)
        if need > self.max_bytes:
            parts = [f"{v:,} {k}" for k, v in known.items() if v is not None]
            if nnz_T is not None:
                parts.append(f"{nnz_T + nnz_O:,} nonzero T and O entries")
            counts_text = " and ".join([", ".join(parts[:-1]), parts[-1]] if len(parts) > 1 else parts)
            exact = None not in known.values() and nnz_T is not None
            self.fail(line, f"{counts_text} need {'about' if exact else 'at least'} {need / 1e9:,.1f} GB "
                            f"(sparse transitions and observations{', rewards S×S×Z×A' if full_rewards else ''} "
                            f"and the solver's working set), over the limit of {self.max_bytes / 1e9:.1f} GB; "
                            f"use a smaller model or raise the limit (rrg solve --max-memory)")

    # -- entries ---------------------------------------------------------------------------
    def index(self, tok: str, what: str, line: int) -> int | None:
        """The index a field names; None for the wildcard '*'."""
        if tok == "*":
            return None
        k = self.index_of[what].get(tok)
        if k is not None:
            return k
        if tok.isdigit():
            k = int(tok)
            if k < len(self.names[what]):
                return k
            self.fail(line, f"{what[:-1]} index {k} is out of range (there are {len(self.names[what])})")
        if not _ID.fullmatch(tok):
            self.fail(line, f"expected a {what[:-1]}, found {tok!r}")
        self.fail(line, f"unknown {what[:-1]} {tok!r}")

    def entry(self, kw: str, lo: int, hi: int, line: int) -> None:
        dims = _DIMS[kw]
        for w in ("states", "actions") + (("observations",) if kw != "T" else ()):
            if self.names[w] is None:
                self.fail(line, f"'{w}' must be declared before {kw} entries; declare it above this line")
        toks = self.toks
        if lo >= hi:
            self.fail(self.lines[hi - 1], "unexpected end of file" if hi == len(toks) else
                      f"expected a {dims[0][:-1]} after '{kw}:'")
        fields = [self.index(toks[lo], dims[0], self.lines[lo])]
        i = lo + 1
        while len(fields) < len(dims) and i < hi and toks[i] == ":":
            if i + 1 >= hi:
                self.fail(self.lines[i], f"expected a {dims[len(fields)][:-1]} after ':'")
            fields.append(self.index(toks[i + 1], dims[len(fields)], self.lines[i + 1]))
            i += 2
        body = toks[i:hi]
        if kw == "R":
            self.reward(fields, body, i, line)
        else:
            self.probability_entry(kw, fields, body, i, line)

    def probability_entry(self, kw, fields, body, lo, line) -> None:
        S = len(self.names["states"])
        n = S if kw == "T" else len(self.names["observations"])
        tab = self.tables[kw]
        nf = len(fields)
        if len(body) == 1 and body[0] in _MATRIX_WORDS:
            allowed = {"T": {1: {"uniform", "identity"}, 2: {"uniform", "reset"}},
                       "O": {1: {"uniform"}, 2: {"uniform"}}}[kw].get(nf, set())
            if body[0] not in allowed:
                self.fail(self.lines[lo], f"'{body[0]}' is not allowed here")
            tab.rows.append((fields[0], fields[1] if nf == 2 else None, body[0], self.order, line))
            return
        expected = {1: S * n, 2: n, 3: 1}[nf]
        if len(body) != expected:
            self.fail(line, f"{kw} entry needs {expected} number(s), found {len(body)}")
        if nf == 3:
            v = self.number(body, lo, line)
            if not 0.0 <= v <= 1.0:
                self.bad_probability(line, v)
            if fields[0] is None or fields[1] is None or fields[2] is None:
                tab.wild.append((fields, v, self.order, line))
            else:
                tab.a.append(fields[0])
                tab.s.append(fields[1])
                tab.t.append(fields[2])
                tab.v.append(v)
                tab.order.append(self.order)
                tab.line.append(line)
            return
        vals = np.array(self.numbers(body, lo, line))
        outside = vals[(vals < 0) | (vals > 1)]
        if len(outside):
            self.bad_probability(line, outside[0])
        if nf == 2:
            tab.rows.append((fields[0], fields[1], ("row", vals), self.order, line))
        else:
            tab.rows.append((fields[0], None, ("matrix", vals.reshape(S, n)), self.order, line))

    def number(self, body, lo, line) -> float:
        """The one number of an entry (``numbers`` names the bad token and its line)."""
        if not _NUM.fullmatch(body[0]):
            self.numbers(body, lo, line)
        return float(body[0])

    def bad_probability(self, line, v):
        self.fail(line, f"probability {v:g} is outside [0, 1]; give probabilities in [0, 1] that sum to 1")

    def reward(self, fields, body, lo, line) -> None:
        if len(fields) == 1:
            self.fail(line, "an R entry needs at least 'R: action : start-state'")
        S, Z = len(self.names["states"]), len(self.names["observations"])
        expected = {2: S * Z, 3: Z, 4: 1}[len(fields)]
        if len(body) != expected:
            self.fail(line, f"R entry needs {expected} number(s), found {len(body)}")
        if expected == 1:
            v = self.number(body, lo, line)
            if v in (np.inf, -np.inf):
                self.fail(line, f"{body[0]} is too large to be a number of the model")
            self.rewards.append((fields, v, self.order, line))
        else:
            self.rewards.append((fields, np.array(self.numbers(body, lo, line)), self.order, line))

    # -- assembling ------------------------------------------------------------------------
    def build(self) -> POMDP:
        for what in ("states", "actions", "observations"):
            if self.names[what] is None:
                self.fail(None, f"the file never declares '{what}:'")
        if self.discount is None:
            self.fail(None, "the file never declares 'discount:'")
        states, actions, obs = (self.names[k] for k in ("states", "actions", "observations"))
        S, A, Z = len(states), len(actions), len(obs)
        start = self.build_start(states)
        # rewards of (a, s) alone need no (A, S, S', Z) table: the usual case, and 1.2 GB at 12,000 states
        flat = all(self.flat_reward(f, v, S, Z) for f, v, _, _ in self.rewards)
        plans = {k: self.plan(self.tables[k], A, S, S if k == "T" else Z, start) for k in ("T", "O")}
        # a refusal names the line of the write that adds the most entries (e.g. 'T: 0 uniform')
        big = max(plans["T"][-1], plans["O"][-1], key=lambda e: e[0])
        self.check_memory(big[1], plans["T"][-2], plans["O"][-2], full_rewards=not flat)
        Ts = self.assemble("T", plans["T"], A, S, S, actions, states, start)
        Os = self.assemble("O", plans["O"], A, S, Z, actions, states, start)
        R, R4 = self.build_rewards(flat, A, S, Z)
        if self.cost:
            R, R4 = -R, (None if R4 is None else -R4)
        if R4 is not None and np.allclose(R4, R4[:, :, :1, :1]):  # entries that only look (s', o)-dependent
            R, R4 = R4[:, :, 0, 0].copy(), None
        elif R4 is not None:
            R = expected_reward(Ts, Os, R4)
        return POMDP(tuple(states), tuple(actions), tuple(obs), Ts, Os, R, float(self.discount),
                     start, R4, {"discount_line": self.discount_line})

    @staticmethod
    def flat_reward(f, vals, S: int, Z: int) -> bool:
        """Does this R entry give one value to every s' and o of its (a, s)?"""
        covers = (len(f) < 3 or f[2] is None or S == 1) and (len(f) < 4 or f[3] is None or Z == 1)
        return covers and (np.isscalar(vals) or bool(np.all(vals == vals.flat[0])))

    def plan(self, tab: _Rows, A: int, S: int, n: int, start: np.ndarray):
        """Which write holds each row (a, s) last, and the entry count of the assembled table,
        computed without expanding any row: (stamp, source, line, singles, count)."""
        stamp = np.full((A, S), -1, np.int64)   # order of the last whole-row write of (a, s)
        source = np.full((A, S), -1, np.int64)  # its index in tab.rows
        line = np.zeros((A, S), np.int64)
        every = slice(None)
        for k, (a, s, _, order, ln) in enumerate(tab.rows):
            cell = (every if a is None else a, every if s is None else s)
            stamp[cell], source[cell], line[cell] = order, k, ln
        # single entries (the wildcard ones expanded: their count is known before expanding)
        wild_count = sum(int(np.prod([A if f[0] is None else 1, S if f[1] is None else 1,
                                      n if f[2] is None else 1])) for f, *_ in tab.wild)
        count = len(tab.v) + wild_count
        per_row = {"uniform": n, "reset": int(np.count_nonzero(start)), "identity": 1}
        used, cells = np.unique(source[source >= 0], return_counts=True)
        biggest = (0, None)  # the most entries one write adds, and its line
        for k, c in zip(used, cells):
            src = tab.rows[k][2]
            if isinstance(src, str):
                add = int(c) * per_row[src]
            elif src[0] == "row":
                add = int(c) * int(np.count_nonzero(src[1]))
            else:  # a matrix: the rows it still holds, in whichever actions
                add = int(np.count_nonzero(src[1][np.flatnonzero(source.ravel() == k) % S]))
            count += add
            biggest = max(biggest, (add, tab.rows[k][4]), key=lambda e: e[0])
        return stamp, source, line, count, biggest

    def assemble(self, kw: str, plan, A: int, S: int, n: int, actions, states, start) -> tuple:
        """The table as A CSR matrices (S, n): every row's last whole-row write, overridden by the
        single entries written after it (the last one of each (a, s, t) wins); rows checked."""
        tab = self.tables[kw]
        stamp, source, line = plan[:3]
        a = [np.asarray(tab.a, np.int64)]
        s = [np.asarray(tab.s, np.int64)]
        t = [np.asarray(tab.t, np.int64)]
        v = [np.asarray(tab.v, float)]
        order = [np.asarray(tab.order, np.int64)]
        lines = [np.asarray(tab.line, np.int64)]
        for f, val, o, ln in tab.wild:
            grids = np.meshgrid(*[np.arange(m) if x is None else np.array([x]) for x, m in zip(f, (A, S, n))],
                                indexing="ij")
            for lst, g in zip((a, s, t), grids):
                lst.append(g.ravel())
            size = grids[0].size
            v.append(np.full(size, val))
            order.append(np.full(size, o, np.int64))
            lines.append(np.full(size, ln, np.int64))
        a, s, t, v, order, lines = (np.concatenate(x) for x in (a, s, t, v, order, lines))
        later = order > stamp[a, s]  # a single entry before its row's last whole-row write is lost
        a, s, t, v, order, lines = a[later], s[later], t[later], v[later], order[later], lines[later]
        np.maximum.at(line, (a, s), lines)
        # the rows' entries, grouped by the write that holds them
        ra, rs, rt, rv = [a], [s], [t], [v]
        flat = source.ravel()
        held = np.flatnonzero(flat >= 0)
        by = held[np.argsort(flat[held], kind="stable")]
        bounds = np.flatnonzero(np.diff(flat[by])) + 1
        for cells in np.split(by, bounds) if len(by) else []:
            k = int(flat[cells[0]])
            src = tab.rows[k][2]
            ca, cs = np.divmod(cells, S)
            if isinstance(src, str) and src == "identity":
                ra.append(ca), rs.append(cs), rt.append(cs), rv.append(np.ones(len(cells)))
                continue
            if isinstance(src, tuple) and src[0] == "matrix":
                i, tt = np.nonzero(src[1][cs])
                ra.append(ca[i]), rs.append(cs[i]), rt.append(tt), rv.append(src[1][cs][i, tt])
                continue
            row = {"uniform": np.full(n, 1.0 / n), "reset": start}.get(src) if isinstance(src, str) else src[1]
            nz = np.flatnonzero(row)
            ra.append(np.repeat(ca, len(nz))), rs.append(np.repeat(cs, len(nz)))
            rt.append(np.tile(nz, len(cells))), rv.append(np.tile(row[nz], len(cells)))
        nsingle = len(a)
        a, s, t, v = (np.concatenate(x) for x in (ra, rs, rt, rv))
        # the last write of each (a, s, t): singles are later than their row's write, and among
        # themselves ordered by ``order``; rows' entries rank below every single
        rank = np.concatenate([order, np.full(len(a) - nsingle, -1, np.int64)])
        key = (a * S + s) * n + t
        idx = np.lexsort((rank, key))
        key = key[idx]
        last = idx[np.r_[key[1:] != key[:-1], True]] if len(key) else idx
        last = last[v[last] != 0.0]
        a, s, t, v = a[last], s[last], t[last], v[last]   # sorted by (a, s, t)
        sums = np.bincount(a * S + s, weights=v, minlength=A * S).reshape(A, S)
        bad = np.argwhere(np.abs(sums - 1.0) > 1e-5)
        if len(bad):
            ba, bs = bad[0]
            ln = int(line[ba, bs])
            what = "is never given" if ln == 0 else f"sums to {sums[ba, bs]:.6g}, not 1"
            self.fail(ln or None, f"the {kw} distribution for action {actions[ba]!r}, state "
                                  f"{states[bs]!r} {what}; give every row, summing to 1")
        cuts = np.searchsorted(a, np.arange(A + 1))
        out = []
        for k in range(A):
            lo, hi = cuts[k], cuts[k + 1]
            indptr = np.concatenate([[0], np.cumsum(np.bincount(s[lo:hi], minlength=S))])
            out.append(sp.csr_matrix((v[lo:hi], t[lo:hi].astype(np.int32), indptr), shape=(S, n)))
        return tuple(out)

    def build_rewards(self, flat: bool, A: int, S: int, Z: int):
        """R (A, S) and, unless every entry is flat, R_full (A, S, S, Z), writes applied in order."""
        R = np.zeros((A, S))
        if flat:
            plain = [(f[0], f[1], float(np.ravel(v)[0]), o) for f, v, o, _ in self.rewards
                     if f[0] is not None and f[1] is not None]
            wild = [(f, float(np.ravel(v)[0]), o) for f, v, o, _ in self.rewards if f[0] is None or f[1] is None]
            if not wild:  # the usual file: one line per (a, s); the last write wins
                for ai, si, val, _ in plain:
                    R[ai, si] = val
                return R, None
            for f, val, o in sorted(wild + [((p[0], p[1]), p[2], p[3]) for p in plain], key=lambda e: e[2]):
                R[tuple(slice(None) if x is None else x for x in f[:2])] = val
            return R, None
        R4 = np.zeros((A, S, S, Z))
        for f, vals, _, _ in self.rewards:
            ix = tuple(slice(None) if x is None else x for x in f)
            R4[ix] = np.reshape(vals, (S, Z)) if len(f) == 2 else vals  # the rest broadcasts
        return R, R4

    def build_start(self, states: list[str]) -> np.ndarray:
        S = len(states)
        if self.start_spec is None:
            return np.full(S, 1.0 / S)
        mode, arg, line = self.start_spec
        lookup = self.index_of["states"]

        def idx(name):
            if name in lookup:
                return lookup[name]
            if name.isdigit() and int(name) < S:
                return int(name)
            self.fail(line, f"unknown start state {name!r}")

        if mode == "uniform":
            return np.full(S, 1.0 / S)
        if mode == "state":
            b = np.zeros(S)
            b[idx(arg)] = 1.0
            return b
        if mode == "probs":
            if len(arg) != S:
                self.fail(line, f"start needs {S} probabilities, found {len(arg)}")
            b = np.array(arg)
            if ((b < 0) | (b > 1)).any():
                self.fail(line, f"start probability {b[(b < 0) | (b > 1)][0]:g} is outside [0, 1]")
            if abs(b.sum() - 1) > 1e-5:
                self.fail(line, f"start probabilities sum to {b.sum():.6g}, not 1")
            return b
        chosen = np.zeros(S, bool)
        chosen[[idx(n) for n in arg]] = True
        if mode == "exclude":
            chosen = ~chosen
        if not chosen.any():
            self.fail(line, f"'start {mode}' leaves no start state")
        return chosen / chosen.sum()


def parse_pomdp(text: str, where: str = "<string>", max_bytes: int = DEFAULT_MAX_BYTES) -> POMDP:
    """Parse the text of a ``.pomdp`` file; ``where`` names it in error messages; a model whose
    dense arrays would need more than ``max_bytes`` is refused before they are allocated."""
    return _Parser(text, where, max_bytes).parse()


def read_pomdp(path: Path, max_bytes: int = DEFAULT_MAX_BYTES) -> POMDP:
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: file not found; check the path.")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ModelError(f"{path}: byte {exc.start} is not UTF-8 text; give a Cassandra .pomdp file.") from None
    except OSError as exc:
        raise ModelError(f"{path}: cannot be read ({exc.strerror}); check the file's permissions.") from None
    return parse_pomdp(text, str(path), max_bytes)


def require_discounted(m: POMDP, where: str) -> None:
    """HSVI solves infinite-horizon models: the discount must be below 1."""
    if not m.discount < 1:
        line = m.meta.get("discount_line")
        at = f" line {line}:" if line else ""
        raise ModelError(f"{where}:{at} discount {m.discount:g} is not below 1, and HSVI solves discounted "
                         f"infinite-horizon models only; set 'discount:' to a value such as 0.95.")


# the writer, beside the reader for callers that import both from here
from .pomdp_writer import format_pomdp, write_pomdp  # noqa: E402,F401
