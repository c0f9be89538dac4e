"""HSVI's search: trials from b₀, batch lower backups, corner and tree sweeps, all on the clock.

Trials go depth first from b₀: at each belief take the action with the best upper Q and draw
the observation with probability ∝ its child's probability-weighted gap (BRTDP's choice; HSVI's
largest excess gap is an option), stop when the gap at depth t is below ζ·gap(b₀)·γ^(−t)
(HSVI2's adaptive precision, never below ε), and back up both bounds on the way down and back.
Between trials a share of the time goes to batch (PBVI-style) lower backups over the belief tree
of Γ's own greedy policy from b₀, deepest first, which carry new vectors back to b₀. After a
fifth of the time, sweeps back the upper bound (and Γ) up over the upper bound's greedy belief
trees from every corner and from b₀, deepest level first: in a second thread when there is one
(both bounds are shared under a lock), else between trials, for a share of the time. The search stops when the gap at b₀ is at most ε or the time
limit is reached; every phase, the initial bounds included, reads the clock.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import numpy as np
from threadpoolctl import threadpool_limits

from ...core.errors import ModelError
from ..pomdp import POMDP
from .backups import Backups, CornerSweep
from .bounds import blind_lower, fib_upper, observed_transitions, qmdp_upper, worst_lower
from .lower import LowerBound
from .options import HSVISolver
from .policy import AlphaPolicy
from .upper import UpperBound, belief_key


@dataclass
class HSVIResult:
    """What a solve found: the policy (Γ), the bounds at b₀ and how the search went."""

    policy: AlphaPolicy
    lower: float
    upper: float
    seconds: float
    trials: int
    backups: int
    upper_points: int
    converged: bool
    history: list = field(default_factory=list)  # (seconds, lower, upper) after each trial
    depths: list = field(default_factory=list)   # each trial's depth
    upper_bound: object = None                   # the final UpperBound (for checks; not saved)
    sweep_backups: int = 0                       # upper backups made by the sweeps
    threads: int = 1                             # threads the solve used
    cpu_seconds: float = 0.0                     # CPU time of the process during the solve


class _Search:
    """One solve's state: the bounds, the backup tables and the clocks of each activity."""

    def __init__(self, model: POMDP, opts: HSVISolver, start: np.ndarray | None, t0: float):
        self.opts, self.t0 = opts, t0
        self.timeout = float(opts.timeout)
        self.deadline = t0 + self.timeout
        gamma = float(model.discount)
        if not 0 < gamma < 1:
            raise ModelError(f"HSVI needs a discount strictly between 0 and 1, the model has {gamma}; "
                             f"set 'discount:' below 1.")
        self.gamma = gamma
        Ts, Os, R = model.Ts, model.Os, model.R
        A, S = R.shape
        self.A, self.S = A, S
        self.b0 = np.asarray(model.start if start is None else start, float)
        self.threads = opts.thread_count()
        # each initial bound's iteration gets a tenth of the time (every iterate is a valid bound)
        share = 0.1 * self.timeout

        def until():
            return min(time.perf_counter() + share, self.deadline)

        Q = qmdp_upper(Ts, R, gamma, deadline=until())
        TO = observed_transitions(Ts, Os, until())  # None when out of time: no FIB, no corner sweeps
        if TO is not None:
            Q = fib_upper(Ts, Os, R, gamma, Q, deadline=until(), TO=TO)
        self.lower = LowerBound(blind_lower(Ts, R, gamma, until()), np.arange(A))
        self.upper = UpperBound(Q, worst_lower(Ts, R, gamma, deadline=until()) if opts.eps_support else None,
                                opts.max_memory)
        self.bk = Backups(Ts, Os, R, gamma, self.threads)
        self.corners = CornerSweep(Ts, Os, R, gamma, TO) if opts.sweep and TO is not None else None
        # a lower backup visits every successor of the belief's states and their observations
        # (~2 ns each): a batch level of a big model takes seconds, so it goes in chunks of ~2 %
        row_seconds = 2e-9 * len(self.bk.tt) * len(self.bk.oz) / (A * S)
        self.batch_chunk = max(1, int(0.02 * self.timeout / max(row_seconds, 1e-12)))
        # the sweeps' thread reads the clock between chunks of beliefs
        self.sweep_chunk = max(1, min(128, int(2e6 / (A * S))))
        self.counts = {"backups": 0, "pruned_points": 0, "batch_backups": 0, "sweep_backups": 0}
        self.next_upper_prune = 256  # prune the points whenever their number has grown by half
        self.trail: list[np.ndarray] = [self.b0]  # beliefs visited, the witnesses for pruning Γ
        self.batch_clock = 0.0
        self.sweep_clock = 0.0
        # how long the last corner sweep took; before the first, a guess per child entry
        self.corner_seconds = 1e-7 * self.corners.X.nnz if self.corners is not None else 0.0
        self.b0_reach = 1e-3           # the reach of the next round's sweep from b₀
        self.corner_cursor = 0         # the first corner of the next round's block (corner_roots)
        self.stop = threading.Event()  # tells the sweeps' thread to finish
        self.sweeper: threading.Thread | None = None
        self.sweep_error: list[BaseException] = []
        self.batch_share = opts.batch  # halved after each batch that does not raise V̲(b₀)
        self.inline_clock, self.inline_share = 0.0, 0.5  # the sweeps on one thread (inline_sweep)
        self.rng = np.random.default_rng(opts.seed)

    # -- clock -----------------------------------------------------------------------------
    def out_of_time(self) -> bool:
        return time.perf_counter() > self.deadline

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def root(self) -> tuple[float, float]:
        b = self.b0[None]
        return float(self.lower.values(b)[0]), float(self.upper.values(b)[0])

    # -- lower bound -----------------------------------------------------------------------
    def lower_level(self, B: np.ndarray, halted=None) -> None:
        """Back Γ up at every row of B (m, S), adding the vectors that raise the bound there; on
        the pool, or (``halted`` given) on this thread, 512 rows (fewer on a big model, see
        ``batch_chunk``) at a time until halted()."""
        step = max(len(B), 1) if halted is None else min(512, self.batch_chunk)
        for lo in range(0, len(B), step):
            if halted is not None and halted():
                return
            Bc = B[lo: lo + step]
            before = self.lower.values(Bc)
            alpha, act, value, _ = self.bk.lower_backups(Bc, self.lower, threads=halted is None)
            for j in np.flatnonzero(value > before + 1e-12):
                self.lower.add(alpha[j], int(act[j]))

    def batch_backups(self) -> None:
        """Back Γ up over the belief tree of its own greedy policy from b₀ (the beliefs reached
        with probability ≥ 1e-4, at most ``batch_size``), deepest level first, so that a vector
        found deep in one trial reaches b₀ in one sweep: the trials back the lower bound up only
        along their own paths, and the greedy policy on Γ simulates well above V̲(b₀)."""
        t = time.perf_counter()
        lo_before = self.root()[0]

        def greedy_children(B, w):
            V, acts = self.lower.vectors()
            return self.bk.children_of(B, acts[(B @ V.T).argmax(1)], w, 1e-4)

        levels = self.grow_tree(self.b0[None], greedy_children, self.opts.batch_size, self.opts.max_depth,
                                self.deadline)
        for B in reversed(levels):
            for lo in range(0, len(B), self.batch_chunk):
                if self.out_of_time():
                    break
                self.lower_level(B[lo: lo + self.batch_chunk])
            self.counts["batch_backups"] += len(B)
        if len(self.lower.V) > 4 * self.A and not self.out_of_time():
            # the batch adds many vectors: keep those best somewhere reached
            self.lower.prune(np.vstack([np.vstack(levels), self.witnesses()]))
        self.batch_clock += time.perf_counter() - t
        gained = self.root()[0] > lo_before + 1e-9
        self.batch_share = self.opts.batch if gained else self.batch_share / 2

    # -- upper bound -----------------------------------------------------------------------
    def prune_points(self) -> None:
        """Prune the upper points whenever their number has grown by half since the last time
        (the trials' thread or the sweeps', whichever sees it first)."""
        upper = self.upper
        with upper.lock:
            due = upper.k >= self.next_upper_prune
            if due:
                self.next_upper_prune = 1 << 62  # not due for the other thread meanwhile
        if due:
            dropped = upper.prune(self.deadline)
            with upper.lock:
                self.counts["pruned_points"] += dropped
                self.next_upper_prune = max(256, int(1.5 * upper.k))
                cap = upper.max_points
                if cap is not None:  # at the cap, again once the points fill it (if pruning freed a tenth)
                    self.next_upper_prune = min(self.next_upper_prune, cap) if upper.k < 0.9 * cap else 1 << 62

    @staticmethod
    def grow_tree(roots: np.ndarray, children, limit: int, depth: int, until: float = np.inf):
        """The levels of a belief tree from the rows of roots (m, S), a list of (n, S) arrays:
        children(B, w) gives the children (n, S) and reaches (n,) of a level B whose beliefs are
        reached with probabilities w (None: give up, and so does this). A belief met before (to
        1e-10) is not grown again; at most ``limit`` beliefs and ``depth`` levels below the
        roots, and no new level after the time ``until``."""
        levels, reach, total = [roots], [np.ones(len(roots))], len(roots)
        seen = {belief_key(x) for x in roots}
        while total < limit and len(levels) <= depth and time.perf_counter() < until:
            grown = children(levels[-1], reach[-1])
            if grown is None:
                return None
            X, w = grown
            fresh = []
            for i, x in enumerate(X):
                key = belief_key(x)
                if key not in seen:
                    seen.add(key)
                    fresh.append(i)
            if not fresh:
                break
            fresh = fresh[: limit - total]
            levels.append(X[fresh])
            reach.append(w[fresh])
            total += len(fresh)
        return levels

    def upper_sweep(self, roots: np.ndarray, thr: float, limit: int, lower_too: bool, deadline: float,
                    depth: int) -> None:
        """Upper backups over the belief tree of the upper bound's greedy policy from each row of
        roots (m, S): the beliefs reached with probability ≥ thr (at most ``limit``), deepest
        level first, batched by level, on this thread.

        The trials leave most of b₀'s gap in ~10⁴ beliefs reached with probability 1e-6..1e-3 whose
        bounds are read from the points around them and are looser than one backup would make
        them; behind those, in the fully known states' bounds, which every unvisited belief's
        bound is built from. Sweeping from b₀ and from every corner e_s backs each of those
        beliefs up once, in an order that carries the values up in one go. The tree stops
        growing at ``depth`` levels or after a quarter of the time to ``deadline``; the backups
        stop at ``deadline`` or when the solve stops.
        """
        grow_until = time.perf_counter() + (deadline - time.perf_counter()) / 4
        bk, upper, chunk = self.bk, self.upper, self.sweep_chunk

        def halted() -> bool:
            return self.stop.is_set() or time.perf_counter() > deadline

        last = [None, None]  # the last level grown from and its Q-values

        def greedy_children(B, w):
            grown = bk.upper_q(B, upper, w, thr, chunk=chunk, threads=False, halted=halted,
                               children_chunk=chunk)
            if grown is None:
                return None
            last[:] = B, grown[0]
            return grown[1:]

        levels = self.grow_tree(roots, greedy_children, limit, depth, grow_until)
        if levels is None:
            return
        for B in reversed(levels):
            # a deepest level that grew no children was backed up by the growth itself
            q = last[1] if B is last[0] is levels[-1] else bk.upper_q(B, upper, chunk=chunk, threads=False,
                                                                      halted=halted)
            if q is None or halted():
                return
            upper.add_many(B, q)
            self.counts["sweep_backups"] += len(B)
            if lower_too:
                self.lower_level(B, halted)
        if time.perf_counter() < deadline:  # pruning thousands of new points is not free
            self.prune_points()

    def corner_sweep(self) -> None:
        t = time.perf_counter()
        self.corners(self.upper)
        self.corner_seconds = time.perf_counter() - t

    def sweep_round(self, deadline: float) -> bool:
        """One round of tree sweeps: from every corner e_s, one FIB step of the corners, then
        from b₀ (a little deeper each round); True when it cut b₀'s gap by a tenth or more."""
        o = self.opts
        lo, up = self.root()
        self.upper_sweep(self.corner_roots(), o.corner_reach, o.max_sweep, o.corner_lower, deadline, o.corner_depth)
        if self.corners is not None and not self.stop.is_set() \
                and time.perf_counter() + self.corner_seconds < deadline:
            self.corner_sweep()
        self.upper_sweep(self.b0[None], self.b0_reach, o.max_sweep, True, deadline, o.max_depth)
        self.b0_reach /= np.sqrt(10.0)
        lo2, up2 = self.root()
        return up2 - lo2 < 0.9 * (up - lo)

    def corner_roots(self, block: int = 1024) -> np.ndarray:
        """The corners e_s a round sweeps from (k, S): all of them up to ``block`` states, else the
        next ``block`` in turn (an identity of 12,545 states is 1.3 GB and takes seconds to fill)."""
        if self.S <= block:
            return np.eye(self.S)
        states = (self.corner_cursor + np.arange(block)) % self.S
        self.corner_cursor = int(states[-1] + 1) % self.S
        roots = np.zeros((block, self.S))
        roots[np.arange(block), states] = 1.0
        return roots

    def sweep_rounds(self) -> None:
        """Rounds of tree sweeps in their own thread until the time limit or ``stop``.

        A round that cuts b₀'s gap by less than a tenth halves the share of this thread's time
        that the rounds may take (it waits in between); one that cuts more restores it. On
        RockSample[4,4] rounds cut 1–3 % each and their points slow every trial's sawtooth.
        """
        started, busy, share = time.perf_counter(), 0.0, 1.0
        try:
            while not self.stop.is_set() and not self.out_of_time():
                if busy > share * (time.perf_counter() - started):
                    self.stop.wait(0.02)
                    continue
                t = time.perf_counter()
                cut = self.sweep_round(self.deadline)
                busy += time.perf_counter() - t
                share = 1.0 if cut else share / 2
        except BaseException as exc:  # re-raised by the solve, not lost with the thread
            self.sweep_error.append(exc)

    def inline_sweep(self) -> None:
        """On one thread, a sweep round between trials while the rounds have taken under their
        share of the time (half at first, halved by each round that cuts b₀'s gap by less than
        a tenth); each round gets at most a tenth of the time limit."""
        if self.inline_clock >= self.inline_share * self.elapsed():
            return
        t = time.perf_counter()
        cut = self.sweep_round(min(self.deadline, t + 0.1 * self.timeout))
        self.inline_clock += time.perf_counter() - t
        self.inline_share = 0.5 if cut else self.inline_share / 2

    def witnesses(self, most: int = 2000) -> np.ndarray:
        """The beliefs Γ's pruning keeps vectors for: the last ``most`` beliefs the trials
        visited and the last ``most`` upper points (all ~8,000 points of a long RockSample[5,7]
        solve made each pruning a (10⁴ × S) × (S × 10³) product, a tenth of the run)."""
        return np.vstack([np.asarray(self.trail[-most:]), self.upper.points()[-most:]])

    # -- trials ----------------------------------------------------------------------------
    def update(self, b, ev=None, lo=None, up=None):
        """Back up both bounds at b (lo, up: the bounds there, when known); returns the upper
        Q-values (A,) at b after the backup."""
        bk, lower, upper = self.bk, self.lower, self.upper
        ev = bk.evaluate(b, lower, upper) if ev is None else ev
        q = ev["q_up"]
        if self.opts.self_loop:
            q = bk.self_consistent(b, ev, upper, float(upper.values(b[None])[0]) if up is None else up)
        upper.add(b, q)
        if ev["v_lo"] > (lower.values(b[None])[0] if lo is None else lo) + 1e-12:
            lower.add(ev["alpha"], ev["a_lo"])
        self.counts["backups"] += 1
        self.prune_points()
        if self.counts["backups"] % self.opts.prune_every == 0 and len(lower.V) > 4 * self.A:
            lower.prune(self.witnesses())
        return q

    def trial(self, lo0: float, up0: float) -> list:
        """One trial from b₀ down and back up; returns the beliefs it backed up on the way down."""
        o, gamma = self.opts, self.gamma
        b, path = self.b0, []
        # HSVI2's adaptive precision: each trial aims to cut the root gap by the factor ζ, not
        # straight to ε, so early trials stay shallow and cover more branches
        target = max(o.epsilon, o.zeta * (up0 - lo0))
        for depth in range(o.max_depth):
            if self.out_of_time():
                break
            lo, up = self.lower.values(b[None])[0], self.upper.values(b[None])[0]
            if up - lo <= target * gamma ** (-depth):
                break
            path.append(b)
            ev = self.bk.evaluate(b, self.lower, self.upper)
            # backing up on the way down as well as on the way back spreads improvements around
            # cycles (e.g. Tiger's reset to b₀) within one trial; the greedy action is read from
            # the backed-up Q-values, the children's bounds from before the backup
            a = int(np.argmax(self.update(b, ev, lo, up)))
            live, pz, ub, lb = ev["live"], ev["pz"], ev["ub"], ev["lb"]
            zs = np.flatnonzero(live[a])
            if len(zs) == 0:
                break
            # the children's widths are pz·gap(τ(b,a,z)) (the bounds are homogeneous)
            width = ub[a, zs] - lb[a, zs]
            if o.select == "sample" and width.max() > 0:
                # BRTDP-style (McMahan, Likhachev & Gordon 2005): draw z with probability ∝ its
                # width, its share of the gap at b; HSVI's argmax of the excess width passes over
                # the likely children once their gap is under the (growing) threshold
                w = np.maximum(width, 0.0)
                z = zs[int(self.rng.choice(len(zs), p=w / w.sum()))]
            else:
                excess = width - pz[a, zs] * target * gamma ** (-(depth + 1))
                z = zs[int(np.argmax(excess))]
            b = ev["P"][a, z] / pz[a, z]
        self.trail.extend(path)
        for bb in reversed(path):
            if self.out_of_time():
                break
            self.update(bb)
        return path

    def between_trials(self) -> None:
        """The corner sweep, the batch lower backups and the sweeps' thread, each when due."""
        o = self.opts
        now = self.elapsed()
        if self.corners is not None and self.sweep_clock <= o.sweep_share * now \
                and now + self.corner_seconds < self.timeout:
            self.corner_sweep()
            self.sweep_clock += self.corner_seconds
        if o.batch > 0 and self.batch_clock < self.batch_share * self.elapsed() and not self.out_of_time():
            self.batch_backups()
        if not o.tree_sweeps or self.elapsed() <= o.tree_start * self.timeout or self.out_of_time():
            return
        if self.threads == 1:
            self.inline_sweep()
        elif self.sweeper is None:
            self.sweeper = threading.Thread(target=self.sweep_rounds, name="hsvi-sweeps", daemon=True)
            self.sweeper.start()

    def run(self, model: POMDP) -> HSVIResult:
        history, depths, trials = [], [], 0
        lo0, up0 = self.root()
        try:
            # at least one trial, so that the history always has the bounds after the set-up
            while trials == 0 or (up0 - lo0 > self.opts.epsilon and not self.out_of_time()):
                path = self.trial(lo0, up0)
                depths.append(len(path))
                trials += 1
                if not self.out_of_time():
                    self.between_trials()
                lo0, up0 = self.root()
                history.append((self.elapsed(), lo0, up0))
                if not path:
                    break
        finally:
            self.stop.set()
            if self.sweeper is not None:
                self.sweeper.join()
            self.bk.close()
        if self.sweep_error:
            raise self.sweep_error[0]
        lo0, up0 = self.root()
        policy = AlphaPolicy(self.lower.V.copy(), self.lower.act.copy(), tuple(model.actions))
        return HSVIResult(policy, lo0, up0, self.elapsed(), trials, self.counts["backups"], self.upper.k,
                          bool(up0 - lo0 <= self.opts.epsilon), history, depths, self.upper,
                          self.counts["sweep_backups"], self.threads)


def run_search(model: POMDP, opts: HSVISolver, start: np.ndarray | None = None) -> HSVIResult:
    """Solve ``model`` from ``start`` (default ``model.start``) with ``opts``; the clock starts here.

    BLAS runs on one thread meanwhile: the solver's products are small (a belief against Γ), and
    OpenBLAS's own threads, spinning on a loaded machine, made one (1, 3,201) × (3,201, 216)
    product take 8 ms instead of 0.09 ms (a third of RockSample[5,7]'s time); the solver's
    parallel work is its own threads' (``threads``)."""
    t0 = time.perf_counter()
    c0 = time.process_time()
    with threadpool_limits(limits=1, user_api="blas"):
        res = _Search(model, opts, start, t0).run(model)
    res.cpu_seconds = time.process_time() - c0
    return res
