"""POMDP forward search over WRTs (§3.2, §3.3, §3.11): ``decide(belief) -> (action, info)``.

At a belief b the candidate actions are the WRTs feasible at its most likely state e = w*(b).
An action's observation branches are its stored clusters: the belief is shifted to be
relative to the WRT's reference e₀ (§3.11.2), each cluster's probability is the shifted mass
on its member cells, branches are kept most likely first until their cumulative probability
passes ``branch_cumulative`` (0.5), each branch's canonical observation is re-chosen as its
currently most likely member, and the branch belief is the transition by that observation's
contacts then its contact-only likelihood (§3.8.3: no swept path while planning). Leaves are
valued by the probability of success of the best goal WRT at their most likely state
(§3.11.1, default) or by H_max − H(b); an action costs ``action_cost``.
"""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import cached_property
from typing import Callable

import numpy as np

from ..core import pose
from ..core.object_config import GoalConfig, ObjectConfig, WRTConfig
from ..core.observation import reorient_holds
from ..core.planner_config import PlannerConfig
from ..geometry.hand import HandModel
from ..geometry.sdf import SDF, turn_invariant
from .artifact import OmegaArtifact
from .belief import BeliefGrid, EmptyBeliefError
from .clusters import canonical_contacts
from .goal import goal_mask, goal_probability, goal_weight_grid
from .likelihood import contact_loglik
from .transition import reorient, transition_mass

Feasible = Callable[[WRTConfig, np.ndarray], bool]
LIVE = 1e-12  # cells below this fraction of the peak mass carry nothing worth scoring
# a re-chosen canonical within this fraction of the stored one's probability is a tie (a
# belief shifted by a hair off e₀ reorders symmetric cells), and the stored one, whose
# log-likelihood grid is precomputed, stands
CANONICAL_TIE = 1e-3


def risk_cells(hand: HandModel, table) -> np.ndarray:
    """R_τ over a stored table (§5.2.1): cells whose first arm contact is a failure point of
    the hand (unsensed: the arm does not stop there). -> (m,) bool."""
    cp = np.asarray(table.contact_point[:, 0], int)
    return (cp >= 0) & hand.point_failure[np.maximum(cp, 0)]


@dataclass
class PlanningModel:
    """What the planner reads: the object, its hand/SDF and the stored Ω of every WRT."""

    object: ObjectConfig
    hand: HandModel
    sdf: SDF
    omegas: dict[str, OmegaArtifact]
    params: PlannerConfig
    feasible: Feasible
    tree_feasible: Feasible | None = None  # a coarser F_τ below the root (default: ``feasible``)
    goal: GoalConfig | None = None  # the goal condition the planner uses (default: the object's)
    # the stored tables whose simulated contacts the goal condition reads (default: ``omegas``;
    # a fine-grid model reads the coarse tables', which cover every θ)
    goal_tables: dict | None = None
    # per WRT, the transition fitted to that WRT's own moves (``rrg calibrate``); the others use
    # params.transition
    transitions: dict = field(default_factory=dict)
    # the goal grasp's measured chance of success at a relative pose and with the simulated
    # contacts met or not, (m, 3), (m,) -> (m,) (:class:`~rrg_cli.wrt.goal_reliability.GoalReliability`);
    # None: every pose inside the tolerances with the contacts succeeds (§3.4.2)
    goal_reliability: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    skipped: dict[str, str] = field(default_factory=dict)  # WRTs left out of planning: why (precompute)
    goal_masks: dict[str, np.ndarray] = field(default_factory=dict)
    _goal_ok: dict = field(default_factory=dict)  # per goal WRT: (table-shaped) weight of its cells
    _loglik_cache: dict = field(default_factory=dict)
    _stored_keys: set = field(default_factory=set)  # cache keys holding a stored, complete grid
    _pushes: dict = field(default_factory=dict)
    _risk_cells: dict = field(default_factory=dict)  # per WRT: (m,) bool R_τ of its stored cells

    def __post_init__(self):
        if self.goal is None:
            self.goal = self.object.goal
        for name, art in self.omegas.items():
            self._risk_cells[name] = risk_cells(self.hand, art.table)
        if self.goal_tables is None:
            self.goal_tables = {name: art.table for name, art in self.omegas.items()}
        for w in self.object.wrts:
            if w.kind == "goal":
                table = self.goal_tables[w.name]
                # a goal grasp that shoves the object with an unsensed part fails (R_τ)
                failed = risk_cells(self.hand, table) if self.params.search.catastrophic else None
                self._goal_ok[w.name] = goal_weight_grid(self.goal, self.hand, table, failed, self.goal_reliability)
                self.goal_masks[w.name] = goal_mask(self.goal, table, self._goal_ok[w.name])

    @cached_property
    def turn_invariant(self) -> bool:
        """Is θ neither seen nor needed? The goal ignores θ and the object looks the same turned
        about its vertical axis (:func:`~rrg_cli.geometry.sdf.turn_invariant`): no contact can
        tell θ and every θ succeeds alike, so the loop may fold its belief over θ
        (``belief.symmetric_theta``)."""
        return self.goal.theta_tol is None and turn_invariant(self.sdf)

    @property
    def com(self) -> np.ndarray:
        return np.asarray(self.object.com if self.object.com is not None else (0.0, 0.0, 0.0), float)

    def cell_loglik(self, wrt: str, cell: int, mass: np.ndarray | None = None) -> np.ndarray:
        """Contact-only log-likelihood over the stored grid of the observation at ``cell``.

        A canonical observation's grid is stored with its cluster. Any other is computed where
        the prior ``mass`` (nx, ny, nθ; default: everywhere) holds more than LIVE of its peak
        and it is not known yet, and remembered: deep in the tree beliefs are narrow, cells
        without mass cannot change the posterior, and the same observation recurs under other
        nodes. Cells never computed are NaN (weightless to :func:`rrg_cli.wrt.kernels.weigh`).
        """
        key = (wrt, int(cell))
        known = self._loglik_cache.get(key)
        if known is not None and key in self._stored_keys:
            return known
        art = self.omegas[wrt]
        table, clusters = art.table, art.clusters
        if known is None:
            hit = np.flatnonzero(clusters.canonical == cell)
            if len(hit):
                known = clusters.loglik[hit[0]].astype(np.float64).reshape(table.grid.shape)
                self._loglik_cache[key] = known
                self._stored_keys.add(key)
                return known
            known = np.full(table.grid.shape, np.nan)
            self._loglik_cache[key] = known
        need = np.isnan(known) if mass is None else (np.isnan(known) & (mass > LIVE * mass.max()))
        if need.any():
            p, n, ps, ns = canonical_contacts(table, self.hand, int(cell))
            sel = need.ravel()
            prop = float(self.hand.config.proprioception_sigma)
            known.reshape(-1)[sel] = contact_loglik(self.sdf, table.cells[sel], p, n, ps, ns, prop) if len(p) else 0.0
        return known

    def canonical_pushes(self, wrt: str, cell: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The contacts (positions, normals (k, 3), sub-action stages (k,)) of the observation
        at ``cell`` of ``wrt``'s stored table, placed in its e₀-frame: what the transition model
        pushes with. Cached."""
        key = (wrt, int(cell))
        if key not in self._pushes:
            table = self.omegas[wrt].table
            sel = table.sensor[cell] >= 0
            self._pushes[key] = (pose.apply(table.e0, table.reported_pos[cell][sel].astype(float)),
                                 pose.rotate(table.e0, table.reported_nrm[cell][sel].astype(float)),
                                 np.flatnonzero(sel))
        return self._pushes[key]

    def transition_for(self, wrt: str):
        """The transition parameters of ``wrt``'s pushes (§3.8.5)."""
        return self.transitions.get(wrt, self.params.transition)

    def risk(self, belief: BeliefGrid, e: np.ndarray, wrt: str) -> float:
        """R_τ (§5.2.1): the probability that ``wrt`` run at e first touches the object with an
        unsensed part of the hand (0 when ``search.catastrophic`` is off)."""
        cells = self._risk_cells[wrt]
        if not self.params.search.catastrophic or not cells.any():
            return 0.0
        table = self.omegas[wrt].table
        return belief.shifted_probability(e, table.e0, table.grid, np.nonzero(cells.reshape(table.grid.shape)))

    def aim(self, wrt: WRTConfig, e: np.ndarray) -> np.ndarray:
        """Where ``wrt`` runs for the estimate e: e itself, or for a symmetric object e turned
        about its axis to the nearest feasible angle (:class:`~rrg_cli.wrt.planner.SymmetricAim`)."""
        turned = getattr(self.feasible, "aim", None)
        at = None if turned is None else turned(wrt, e)
        return np.asarray(e, float) if at is None else at

    def goal_ceiling(self) -> float:
        """The highest P(G) any belief can reach: the largest weight of a cell inside the goal
        tolerances (1 but for a calibrated goal grasp that fails somewhat even where it is aimed
        exactly)."""
        return max((float(np.max(self._goal_ok[n], where=self.goal_masks[n] > 0, initial=0.0))
                    for n in self._goal_ok), default=0.0)

    def goal_probability(self, belief: BeliefGrid, e: np.ndarray, wrt: str | None = None) -> float:
        """P_b(G) of goal WRT ``wrt`` (default: the object's) run at e, feasible or not."""
        name = wrt or self.object.goal_wrt.name
        return goal_probability(belief, e, self.goal, self.goal_tables[name], self._goal_ok[name])

    def success(self, belief: BeliefGrid, e: np.ndarray, to_world: np.ndarray | None = None) -> float:
        """max over feasible goal WRTs of P_b(G(τ_g(e))) (§3.11.1).

        ``belief`` and ``e`` may live in another frame than the world's (the search keeps
        branch beliefs in their WRT's stored frame): ``to_world`` maps that frame's poses to
        the world, where feasibility is judged. P_b(G) itself depends only on e⁻¹·w.
        """
        e_world = e if to_world is None else pose.compose(to_world, e)
        feasible = self.feasible if to_world is None or self.tree_feasible is None else self.tree_feasible
        best = 0.0
        for name, ok in self._goal_ok.items():
            if feasible(self.object.wrt(name), e_world):
                best = max(best, goal_probability(belief, e, self.goal, self.goal_tables[name], ok))
        return best


@dataclass
class Branch:
    cluster: int
    probability: float
    canonical_cell: int
    value: float = 0.0
    child: dict | None = None


class ForwardSearch:
    """RRG-Info's planner (§3.11). ``decide(belief)`` -> (WRT name, info)."""

    def __init__(self, model: PlanningModel, horizon: int | None = None, leaf: str | None = None):
        self.model = model
        self.horizon = horizon or model.params.search.horizon
        self.leaf = leaf or model.params.search.leaf
        self.nodes = 0
        self._count = threading.Lock()  # root branches run on several threads
        self.threads = model.params.search.thread_count()  # once: reading the run queue takes 40 ms

    # --- values -------------------------------------------------------------------------

    def leaf_value(self, belief: BeliefGrid, m: np.ndarray, to_world: np.ndarray) -> float:
        if self.leaf == "entropy":
            return belief.max_entropy() - belief.entropy()
        return self.model.success(belief, m, to_world)

    def candidates(self, e_world: np.ndarray, root: bool = True) -> list[WRTConfig]:
        """The WRTs feasible at e; below the root (predicted estimates) by the coarser F_τ."""
        feasible = self.model.feasible if root or self.model.tree_feasible is None else self.model.tree_feasible
        return [w for w in self.model.object.wrts if feasible(w, e_world)]

    def branches(self, belief: BeliefGrid, m: np.ndarray, wrt: WRTConfig):
        """Kept observation branches of ``wrt`` run at the belief's most likely state m, the
        belief shifted to be relative to the WRT's reference e₀ (§3.11.2), and R_τ: the
        probability of a first touch by an unsensed part of the hand (§5.2.1), whose cells no
        branch holds."""
        art = self.model.omegas[wrt.name]
        shifted, lost = belief.shifted(m, art.table.e0, art.table.grid)
        b = shifted.probs.ravel() * (1.0 - lost)
        risky = self.model._risk_cells[wrt.name] if self.model.params.search.catastrophic else None
        risk = 0.0
        if risky is not None and risky.any():
            risk = float(b[risky].sum())
            b = np.where(risky, 0.0, b)  # a shove is no observation to plan on: it is failure
        clusters = art.clusters
        cells = clusters.assigned
        probs = np.bincount(clusters.labels[cells], weights=b[cells], minlength=clusters.clusters_final)
        order = np.argsort(-probs, kind="stable")
        kept, total = [], 0.0
        for c in order:
            if probs[c] <= 0 or total >= self.model.params.search.branch_cumulative:
                break
            members = clusters.members[c]
            best = int(members[np.argmax(b[members])])
            stored = int(clusters.canonical[c])
            if b[stored] >= (1.0 - CANONICAL_TIE) * b[best]:  # as likely: keep the stored grid
                best = stored
            kept.append(Branch(int(c), float(probs[c]), best))
            total += probs[c]
        return kept, shifted, risk

    def branch_belief(self, shifted: BeliefGrid, wrt: WRTConfig, br: Branch) -> BeliefGrid:
        """The belief after observing branch ``br``'s canonical observation, in the e₀-frame of
        ``shifted`` (no interpolation back: the next level shifts from there directly)."""
        from . import kernels  # numba: imported when first needed

        cpos, cnrm, cstage = self.model.canonical_pushes(wrt.name, br.canonical_cell)
        e0 = self.model.omegas[wrt.name].table.e0  # in the e₀-frame τ ran at e₀
        mass = transition_mass(shifted, cpos, cnrm, self.model.com, self.model.transition_for(wrt.name), cstage,
                               ran_at=float(e0[2]))
        ll = self.model.cell_loglik(wrt.name, br.canonical_cell, mass)
        w = np.empty(mass.size)
        # the cells cell_loglik computes for this mass, and only those (others may hold values
        # other nodes asked for, and must not make the answer depend on the order of the search)
        total = kernels.weigh(mass.ravel(), ll.ravel(), LIVE * float(mass.max()), w)
        post = shifted.with_probs(w.reshape(mass.shape) if total > 0 else mass)
        table = self.model.omegas[wrt.name].table
        if wrt.kind == "reorient" and reorient_holds(table.held_fingers(self.model.hand.point_finger, br.canonical_cell)):
            # in the e₀-frame τ ran at e₀: the hand turns the object about e₀'s centre of mass
            about = pose.apply(table.e0, self.model.com[None])[0, :2]
            post = reorient(post, wrt.rotation, self.model.params.transition, self.model.com, about=about)
        return post

    def expand(self, belief: BeliefGrid, m: np.ndarray, to_world: np.ndarray, wrt: WRTConfig):
        """``wrt``'s kept branches at the node, the belief shifted to its e₀-frame, the map
        from that frame to the world, and R_τ."""
        kept, shifted, risk = self.branches(belief, m, wrt)
        e0 = self.model.omegas[wrt.name].table.e0
        # a pose w' of the e₀-frame is the pose (to_world·m·e₀⁻¹)·w' of the world
        return kept, shifted, pose.compose(pose.compose(to_world, m), pose.inverse(e0)), risk

    def branch_value(self, shifted: BeliefGrid, child_to_world: np.ndarray, wrt: WRTConfig, br: Branch,
                     depth: int, record: bool) -> None:
        """Value ``br`` (sets ``br.value`` and, when recording, ``br.child``): the leaf value of
        its belief at depth 1, else the best action's value below it."""
        with self._count:
            self.nodes += 1
        try:
            child = self.branch_belief(shifted, wrt, br)
            cm = child.mls(self.model.params.belief)
        except EmptyBeliefError:
            br.value = 0.0
            return
        if depth <= 1:
            br.value = self.leaf_value(child, cm, child_to_world)
        else:
            br.value, sub = self.value(child, cm, child_to_world, depth - 1, record)
            if record:
                br.child = sub

    def q_value(self, belief: BeliefGrid, m: np.ndarray, to_world: np.ndarray, wrt: WRTConfig,
                depth: int, record: bool):
        """Expected value of ``wrt`` at the node (belief in a frame mapped to the world by
        ``to_world``, most likely state m in that frame), minus the action cost."""
        kept, shifted, child_to_world, risk = self.expand(belief, m, to_world, wrt)
        for br in kept:
            self.branch_value(shifted, child_to_world, wrt, br, depth, record)
        return self.q_of(kept, risk), kept

    def q_of(self, kept: list[Branch], risk: float = 0.0) -> float:
        """The branches' probability-weighted value (renormalised over the kept ones), scaled
        by the chance 1 − R_τ of not shoving the object, − cost."""
        total = sum(br.probability for br in kept)
        value = sum(br.probability / total * br.value for br in kept) if total > 0 else 0.0
        return (1.0 - risk) * value - self.model.params.search.action_cost

    def value(self, belief: BeliefGrid, m: np.ndarray, to_world: np.ndarray, depth: int, record: bool = False):
        e_world = pose.compose(to_world, m)
        best, tree = -np.inf, {"mls": e_world.tolist(), "actions": {}}
        for wrt in self.candidates(e_world, root=False):
            q, kept = self.q_value(belief, m, to_world, wrt, depth, record and depth > 1)
            tree["actions"][wrt.name] = _tree_entry(q, kept)
            best = max(best, q)
        if best == -np.inf:  # nothing feasible here: the leaf value stands
            best = self.leaf_value(belief, m, to_world)
        return best, tree

    # --- the verb -----------------------------------------------------------------------

    def decide(self, belief: BeliefGrid):
        """The best WRT at ``belief`` and the search's record. The root's branches are valued
        on ``search.threads`` threads: the compiled kernels release the GIL, every cache the
        branches share memoises a deterministic function, and each branch writes only its own
        record, so the answer does not depend on the thread count or the scheduling."""
        t0 = time.perf_counter()
        self.nodes = 0
        e = belief.mls(self.model.params.belief)
        identity = np.zeros(3)
        roots = [(wrt, *self.expand(belief, e, identity, wrt)) for wrt in self.candidates(e)]
        jobs = [(shifted, to_world, wrt, br, self.horizon, True) for wrt, kept, shifted, to_world, _ in roots
                for br in kept]
        # at H = 1 the root's branches are leaves, each too small to pay for a thread hand-off
        threads = self.threads if self.horizon > 1 and len(jobs) > 1 else 1
        if threads > 1:
            with ThreadPoolExecutor(threads) as pool:
                for done in [pool.submit(self.branch_value, *job) for job in jobs]:
                    done.result()  # re-raises a branch's error here
        else:
            for job in jobs:
                self.branch_value(*job)
        values, branches, risks, tree = {}, {}, {}, {"mls": e.tolist(), "actions": {}}
        for wrt, kept, _, _, risk in roots:
            q = self.q_of(kept, risk)
            values[wrt.name] = q
            branches[wrt.name] = [br.probability for br in kept]
            risks[wrt.name] = risk
            tree["actions"][wrt.name] = _tree_entry(q, kept)
        info = {"values": values, "branches": branches, "risks": risks, "tree": tree, "nodes": self.nodes,
                "mls": e.tolist(), "horizon": self.horizon, "threads": threads}
        action = max(values, key=values.get) if values else None
        info["seconds"] = time.perf_counter() - t0
        return action, info


def _tree_entry(q: float, kept: list[Branch]) -> dict:
    return {"value": q, "branches": [{"p": br.probability, "value": br.value, "cluster": br.cluster,
                                      **({"child": br.child} if br.child else {})} for br in kept]}
