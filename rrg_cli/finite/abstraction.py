"""Model construction (§2.2.2): sampled ⟨s, a, s'⟩ triples, clustering, region splitting.

From start configurations at the top of the workspace, every move is tried from every reached
state; reached states with equal contacts (sensor readings and limit flags) closer than a
threshold form one cluster (the primitive state); a cluster's successor under an action is the
most frequent cluster its sampled members move to. Region splitting then finds the coarsest
partition uniform in reward and observation whose regions are deterministically uniform under
every action — Moore's refinement, vectorised over clusters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import ModelError
from .config import FiniteConfig
from .moves import actions_for, guarded_move
from .world import World, at_goal, encode, observation_bits


@dataclass(frozen=True, eq=False)
class Samples:
    """Clusters of sampled configurations and their most frequent successors.

    reps: (k, 3) first member of each cluster; codes: (k,) observation codes; succ: (k, M)
    successor cluster per move action; goal: (k,) bool; start_counts: (k,) start samples per
    cluster; moves: the move action names (lift excluded).
    """

    reps: np.ndarray
    codes: np.ndarray
    succ: np.ndarray
    goal: np.ndarray
    start_counts: np.ndarray
    moves: tuple[str, ...]


def sample_clusters(w: World, cfg: FiniteConfig, rng: np.random.Generator,
                    max_clusters: int = 20000) -> Samples:
    s = cfg.sampling
    moves = tuple(a for a in actions_for(w) if a != "lift")
    x0, x1 = w.x_limits
    starts = np.stack([rng.uniform(x0, x1, s.starts), np.full(s.starts, s.start_height),
                       np.full(s.starts, w.open_gap if w.fingers == 2 else 0.0)], 1)
    reps: list[np.ndarray] = []
    codes: list[int] = []
    simulated: list[int] = []
    by_code: dict[int, list[int]] = {}
    counts: list[dict] = []  # per cluster: {(action, next): n}

    def assign(q: np.ndarray, code: int) -> tuple[int, bool]:
        """Cluster of q (leader clustering); second value: should q be simulated?"""
        members = by_code.setdefault(code, [])
        if members:
            R = np.asarray([reps[i] for i in members])
            d = np.abs(R - q).max(1)
            j = int(np.argmin(d))
            if d[j] < s.cluster_distance:
                c = members[j]
                if simulated[c] < s.samples_per_cluster:
                    simulated[c] += 1
                    return c, True
                return c, False
        c = len(reps)
        if c >= max_clusters:
            raise ModelError(f"{cfg.name}: more than {max_clusters} sampled clusters; raise "
                             f"sampling.cluster_distance or simplify the world.")
        reps.append(q.copy())
        codes.append(code)
        simulated.append(1)
        counts.append({})
        members.append(c)
        return c, True

    start_codes = encode(observation_bits(w, starts))
    start_cluster = []
    frontier_q, frontier_c = [], []
    for q, code in zip(starts, start_codes):
        c, sim = assign(q, int(code))
        start_cluster.append(c)
        if sim:
            frontier_q.append(q)
            frontier_c.append(c)
    while frontier_q:
        Q = np.asarray(frontier_q)
        C = np.asarray(frontier_c)
        frontier_q, frontier_c = [], []
        for ai, a in enumerate(moves):
            nxt = guarded_move(w, Q, a, stop_past=s.stop_past_event)
            nc = encode(observation_bits(w, nxt))
            for q, code, c in zip(nxt, nc, C):
                c2, sim = assign(q, int(code))
                counts[c][(ai, c2)] = counts[c].get((ai, c2), 0) + 1
                if sim:
                    frontier_q.append(q)
                    frontier_c.append(c2)
    k = len(reps)
    succ = np.full((k, len(moves)), -1, int)
    for c, table in enumerate(counts):
        for (ai, c2), n in sorted(table.items(), key=lambda kv: -kv[1]):
            if succ[c, ai] < 0:
                succ[c, ai] = c2  # the most frequent outcome is the successor
    R = np.asarray(reps)
    goal = at_goal(w, R, cfg.goal.kind, cfg.goal.point, cfg.goal.tolerance)
    start_counts = np.bincount(np.asarray(start_cluster), minlength=k)
    return Samples(R, np.asarray(codes), succ, goal, start_counts, moves)


def split_regions(labels0: np.ndarray, succ: np.ndarray) -> np.ndarray:
    """Coarsest refinement of ``labels0`` (k,) in which every region is deterministically uniform.

    succ: (k, M) successor index per action (all ≥ 0). Returns (k,) region labels 0..r−1.
    Each round splits regions by the regions their members' successors fall in, until stable.
    """
    _, labels = np.unique(labels0, return_inverse=True)
    while True:
        sig = np.column_stack([labels, labels[succ]])
        _, new = np.unique(sig, axis=0, return_inverse=True)
        new = new.ravel()
        if new.max() == labels.max():
            return new
        labels = new


def is_uniform(labels: np.ndarray, keys: np.ndarray, succ: np.ndarray) -> bool:
    """Check a partition: per region one key (reward/observation) and one successor region per action."""
    for r in np.unique(labels):
        m = labels == r
        if len(np.unique(keys[m])) != 1:
            return False
        if any(len(np.unique(labels[succ[m, a]])) != 1 for a in range(succ.shape[1])):
            return False
    return True


def unstable_clusters(w: World, cfg: FiniteConfig, reps: np.ndarray, moves) -> np.ndarray:
    """(k,) bool: some move leaves the state after less than ``unstable_margin`` (§2.3.2).

    Those are the single-point, just-past-a-corner states that a real robot easily overshoots.
    """
    margin = cfg.noise.unstable_margin
    out = np.zeros(len(reps), bool)
    for a in moves:
        if a in ("open", "close"):
            continue
        nxt = guarded_move(w, reps, a, stop_past=cfg.sampling.stop_past_event)
        d = np.abs(nxt - reps).max(1)
        out |= (d > 1e-9) & (d < margin)
    return out
