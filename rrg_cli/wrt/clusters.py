"""Reducing the observation branching factor (§3.8.4): cluster, prune, merge.

1. Cells whose observations match contact for contact — same sensors, contact points on the
   object within ``match_distance`` and normals within ``match_angle`` — share a cluster; the
   canonical observation is the cluster's most likely one under the start belief (cells are
   visited most likely first, so the first member is the canonical one).
2. Clusters below ``prune_probability`` at all three uncertainty levels are dropped.
3. Clusters whose canonical observations leave posteriors of similar entropy (within 10 % of
   the maximum) and per-axis spread (ratio 1.2 or 1 cm) are merged.
Each final cluster keeps its member cells, its canonical cell and the contact-only
log-likelihood grid of that canonical observation (what the forward search multiplies in).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..core import pose
from ..core.planner_config import ClusteringParams
from ..geometry.hand import HandModel
from .omega import OmegaTable, grid_offsets


# bump when the clustering changes what it stores (part of every Ω cache key)
CLUSTERING_VERSION = 5  # 3: one proprioception offset shared by a reading's contacts; 4: a contact may slide back onto its face; 5: the whole slide scored


@dataclass(frozen=True)
class ClusterSet:
    """Observation clusters of one WRT on the e₀-centred grid.

    initial: (m,) phase-1 cluster of every cell; labels: (m,) final cluster (-1: pruned);
    canonical: (C,) canonical cell of each final cluster; loglik: (C, m) float32 contact-only
    log-likelihood of that canonical observation at every cell; level_mass: (C, L) prior mass
    of each final cluster at the pruning levels; counts: phase sizes.
    """

    initial: np.ndarray
    labels: np.ndarray
    canonical: np.ndarray
    loglik: np.ndarray
    level_mass: np.ndarray
    entropy: np.ndarray
    std: np.ndarray
    clusters_initial: int
    clusters_pruned: int

    @property
    def clusters_final(self) -> int:
        return len(self.canonical)

    @cached_property
    def assigned(self) -> np.ndarray:
        """Cells in a final cluster (labels ≥ 0). -> (k,) int."""
        return np.flatnonzero(self.labels >= 0)

    @cached_property
    def members(self) -> tuple[np.ndarray, ...]:
        """Member cells of each final cluster, ascending. -> C arrays."""
        order = np.argsort(self.labels, kind="stable")
        bounds = np.searchsorted(self.labels[order], np.arange(self.clusters_final + 1))
        return tuple(order[bounds[c]:bounds[c + 1]] for c in range(self.clusters_final))


def gaussian_prior(grid, sigma) -> np.ndarray:
    """Normalised Gaussian over the grid cells around its centre, σ (3,). -> (m,)."""
    off = grid_offsets(grid)
    z = off / np.maximum(np.asarray(sigma, float), 1e-12)
    logp = -0.5 * np.sum(z**2, axis=1)
    p = np.exp(logp - logp.max())
    return p / p.sum()


def prune_levels(sigma, params: ClusteringParams) -> list[np.ndarray]:
    """σ of the three pruning levels (§3.8.4): the start, 1/5 of it, and an absolute 0.5 cm/0.05 rad."""
    sigma = np.asarray(sigma, float)
    out = [sigma * np.asarray(lv) for lv in params.prune_levels[:-1]]
    out.append(np.asarray(params.prune_levels[-1], float))
    return out


def match_clusters(table: OmegaTable, order: np.ndarray, params: ClusteringParams) -> np.ndarray:
    """Phase 1: leader clustering by matched contacts. order: cells most likely first. -> (m,) labels."""
    m, S = table.sensor.shape
    pos, nrm = table.object_frame_contacts()
    sensor = table.sensor.astype(int)
    # sensors are unique within one observation (a finger's sensors appear at stage 0 or at
    # its own closing, never both), so contacts pair up by sensor id after sorting
    key_sort = np.argsort(np.where(sensor >= 0, sensor, 1 << 20), axis=1, kind="stable")
    pos_s = np.take_along_axis(pos, key_sort[..., None], axis=1)
    nrm_s = np.take_along_axis(nrm, key_sort[..., None], axis=1)
    # an observation's signature is its set of sensors, as a bit mask (sensors are unique)
    signature = np.where(sensor >= 0, np.left_shift(1, np.maximum(sensor, 0)), 0).sum(axis=1)
    n_sensed = (sensor >= 0).sum(axis=1)
    labels = np.full(m, -1, np.int64)
    cos_limit = np.cos(params.match_angle)
    next_label = 0
    # groups of equal signature, ordered by their likeliest member, members most likely first
    _, first, inverse = np.unique(signature[order], return_index=True, return_inverse=True)
    rank = np.argsort(np.argsort(first))[inverse.ravel()]
    ranked = order[np.argsort(rank, kind="stable")]
    starts = np.r_[0, np.flatnonzero(np.diff(np.sort(rank))) + 1, len(ranked)]
    for g0, g1 in zip(starts[:-1], starts[1:]):
        members = ranked[g0:g1]
        k = int(n_sensed[members[0]])
        if k == 0:  # no sensed contact: one cluster (the swept path is not used in planning)
            labels[members] = next_label
            next_label += 1
            continue
        P = pos_s[members, :k]
        N = nrm_s[members, :k]
        free = np.ones(len(members), bool)
        while free.any():
            lead = int(np.flatnonzero(free)[0])
            dist = np.linalg.norm(P - P[lead], axis=2).max(axis=1)
            cosang = np.einsum("gkd,kd->gk", N, N[lead]).min(axis=1)
            join = free & (dist <= params.match_distance) & (cosang >= cos_limit)
            join[lead] = True
            labels[members[join]] = next_label
            free &= ~join
            next_label += 1
    return labels


def canonical_contacts(table: OmegaTable, hand: HandModel, cell: int):
    """The sensed contacts a cell's observation reports. -> (pos (k,3), nrm (k,3), pos σ (k,),
    nrm σ (k,)): each sensor's own σ; the shared proprioception σ is the hand config's."""
    sel = table.sensor[cell] >= 0
    s = table.sensor[cell][sel].astype(int)
    pos_sigma, nrm_sigma = hand.sensor_sigma()
    return (
        table.reported_pos[cell][sel].astype(np.float64),
        table.reported_nrm[cell][sel].astype(np.float64),
        pos_sigma[s],
        nrm_sigma[s],
    )


def posterior_stats(prior: np.ndarray, loglik: np.ndarray, grid) -> tuple[float, np.ndarray]:
    """Entropy (nats) and per-axis std (θ in the 1 cm ≡ 0.1 rad metric) of prior·exp(loglik)."""
    w = prior * np.exp(loglik - loglik.max())
    total = w.sum()
    if total <= 0 or not np.isfinite(total):
        return 0.0, np.zeros(3)
    w = w / total
    nz = w > 0
    entropy = float(-np.sum(w[nz] * np.log(w[nz])))
    off = grid_offsets(grid)
    mean = w @ off
    var = w @ (off - mean) ** 2
    std = np.sqrt(var) * np.array([1.0, 1.0, 1.0 / pose.RAD_PER_METRE])
    return entropy, std


def cluster_observations(table: OmegaTable, hand: HandModel, sdf, sigma, params: ClusteringParams,
                         loglik_fn) -> ClusterSet:
    """All three off-line phases for one Ω table. ``loglik_fn(sdf, cells, pos, nrm, pos_σ, nrm_σ,
    prop_σ)`` is the contact likelihood (:func:`rrg_cli.wrt.likelihood.contact_loglik`)."""
    grid = table.grid
    prior = gaussian_prior(grid, sigma)
    order = np.argsort(-prior, kind="stable")
    initial = match_clusters(table, order, params)
    n_initial = int(initial.max()) + 1

    # phase 2: prior mass of every cluster at the three levels of uncertainty
    levels = [gaussian_prior(grid, s) for s in prune_levels(sigma, params)]
    mass = np.stack([np.bincount(initial, weights=lv, minlength=n_initial) for lv in levels], axis=1)
    keep = np.flatnonzero((mass >= params.prune_probability).any(axis=1))
    # most probable first (start level), so merged groups are led by their likeliest member
    keep = keep[np.argsort(-mass[keep, 0], kind="stable")]
    _, first = np.unique(initial[order], return_index=True)
    first_cell = order[first]  # the most likely cell of each cluster (labels are 0..n-1)

    # phase 3: posterior entropy and spread after each kept cluster's canonical observation
    prop = float(hand.config.proprioception_sigma)
    logliks, ents, stds = [], [], []
    for c in keep:
        pos, nrm, ps, ns = canonical_contacts(table, hand, int(first_cell[c]))
        ll = loglik_fn(sdf, table.cells, pos, nrm, ps, ns, prop) if len(pos) else np.zeros(table.n_cells)
        e, s = posterior_stats(prior, ll, grid)
        logliks.append(ll.astype(np.float32))
        ents.append(e)
        stds.append(s)
    h_max = np.log(table.n_cells)
    groups: list[list[int]] = []
    for i in range(len(keep)):
        for g in groups:
            j = g[0]
            if abs(ents[i] - ents[j]) >= params.merge_entropy_fraction * h_max:
                continue
            a, b = stds[i], stds[j]
            va, vb = a**2, b**2  # the thesis compares variances by ratio, spreads by 1 cm
            ratio_ok = (va <= params.merge_variance_ratio * vb) & (vb <= params.merge_variance_ratio * va)
            if np.all(ratio_ok | (np.abs(a - b) < params.merge_std_abs)):
                g.append(i)
                break
        else:
            groups.append([i])

    labels = np.full(table.n_cells, -1, np.int32)
    remap = np.full(n_initial, -1, np.int32)
    for gi, g in enumerate(groups):
        remap[keep[g]] = gi
    labels[:] = remap[initial]
    # a merged cluster's canonical observation is its most likely member's (the first cell of
    # whichever merged phase-1 cluster holds the likeliest cell), not its heaviest cluster's
    lead = [g[int(np.argmax(prior[first_cell[keep[g]]]))] for g in groups]
    canonical = np.array([first_cell[keep[i]] for i in lead], dtype=np.int64)
    final_mass = np.stack([np.bincount(labels[labels >= 0], weights=lv[labels >= 0], minlength=len(groups))
                           for lv in levels], axis=1) if groups else np.zeros((0, len(levels)))
    return ClusterSet(
        initial=initial.astype(np.int32),
        labels=labels,
        canonical=canonical,
        loglik=np.stack([logliks[i] for i in lead]) if groups else np.zeros((0, table.n_cells), np.float32),
        level_mass=final_mass,
        entropy=np.array([ents[i] for i in lead]),
        std=np.array([stds[i] for i in lead]).reshape(-1, 3),
        clusters_initial=n_initial,
        clusters_pruned=len(keep),
    )
