"""How much one WRT is expected to tell about the pose: a one-step (H = 1) look-ahead (§3.11).

From the initial belief of an uncertainty preset at e₀, run the WRT once: the observation is
one of its clusters (§3.8.4) with the prior mass of the cluster's cells, and the belief after
it is the prior times the cluster's canonical contact likelihood, exactly as the forward
search expands a node. The expected information is the prior entropy minus the expected
posterior entropy (nats); per axis, the expected posterior standard deviation (θ in the
1 cm ≡ 0.1 rad metric). A cluster without sensed contacts, and the cells the clustering
pruned, leave the prior unchanged: they count as no information.

The grid is the preset's extent at a coarser spacing (:data:`SCORE_SHAPE`): cheap enough to
score dozens of candidate WRTs, fine enough to rank them (the precompute later uses the
preset's own grid).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.object_config import GridSpec, WRTConfig
from ..core.planner_config import ClusteringParams
from .clusters import cluster_observations, gaussian_prior, posterior_stats
from .likelihood import contact_loglik
from .omega import compute_omega

SCORE_SHAPE = (11, 11, 9)  # cells along x, y, θ over the preset's extent


@dataclass(frozen=True)
class Information:
    """gain: prior entropy minus the expected posterior entropy (nats); std: (3,) expected
    posterior σ along x, y (m) and θ (in metres, 1 cm ≡ 0.1 rad); prior_std: (3,) the prior's;
    touch: prior mass of the cells whose observation has a sensed contact."""

    gain: float
    std: np.ndarray
    prior_std: np.ndarray
    touch: float


def score_grid(grid: GridSpec, shape=SCORE_SHAPE) -> GridSpec:
    """``grid``'s extent (centre cell to the outermost cell) at ``shape`` cells (odd)."""
    spacing = [d * (n - 1) / max(k - 1, 1) for d, n, k in zip(grid.spacing, grid.shape, shape)]
    return GridSpec(shape=tuple(shape), spacing=tuple(float(s) for s in spacing))


def expected_information(model, wrt: WRTConfig, sigma, grid: GridSpec, clustering: ClusteringParams) -> Information:
    """The H = 1 information of ``wrt`` (object model ``model``: scene, SDF, hand) from the
    Gaussian belief σ (3,) at the object's resting pose, on ``grid``."""
    e0 = model.config.resting_pose
    table = compute_omega(model.scene, model.hand, wrt, e0, grid)
    prior = gaussian_prior(grid, sigma)
    h0, s0 = posterior_stats(prior, np.zeros(len(prior)), grid)
    cl = cluster_observations(table, model.hand, model.sdf, sigma, clustering, contact_loglik)
    sensed = (np.asarray(table.sensor) >= 0).any(axis=1)
    mass = np.array([prior[m].sum() for m in cl.members]) if cl.clusters_final else np.zeros(0)
    informative = np.array([sensed[c] for c in cl.canonical], bool) if cl.clusters_final else np.zeros(0, bool)
    ent = np.where(informative, cl.entropy, h0) if len(mass) else np.zeros(0)
    std = np.where(informative[:, None], cl.std, s0[None, :]) if len(mass) else np.zeros((0, 3))
    rest = max(0.0, 1.0 - float(mass.sum()))
    expected_h = float(mass @ ent) + rest * h0
    expected_std = (mass @ std if len(mass) else np.zeros(3)) + rest * s0
    return Information(gain=max(0.0, h0 - expected_h), std=np.asarray(expected_std, float), prior_std=s0,
                       touch=float(prior[sensed].sum()))
