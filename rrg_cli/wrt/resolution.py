"""A variable-resolution belief (§4.2, Fig. 4-8; §5.2.1): a fine grid once the mass fits in it.

At 1 cm / 0.1 rad a narrow goal (the powerdrill's ±1 cm, ±0.1 rad) cannot be certified: most
of the mass can lie between grid points (Fig. 4-8), and a cell straddling the tolerance counts
only by its share (:func:`rrg_cli.core.backend.goal_volume_fraction`). The loop therefore
tracks the belief on a fine grid (``resolution`` in ``configs/planner.yaml``; x and y at the
low-uncertainty grid's 0.25 cm) centred at the most likely state as soon as the coarse belief's
mass inside that window reaches 1 − ``switch_mass``, and plans there with the low-uncertainty
grid's stored Ω and clusters. It goes back to the coarse grid if the fine belief's mass
reaches the window's border (more than ``back_mass`` within ``border_cells`` of it) or an
observation is impossible on the window.

Switching up either re-filters (default: the readings since the start, or since the last
reorientation, run again on the fine cells — the likelihoods themselves have the sub-cell
detail the coarse samples lost) or resamples (each fine cell takes its coarse cell's
density: mass-conserving, no new detail). Switching down sums the fine mass into the coarse
cells (mass-conserving).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..core.object_config import GridSpec
from ..core.pose import wrap_angle
from .belief import BeliefGrid


def _offsets(belief: BeliefGrid, centre) -> np.ndarray:
    """World-aligned offsets of ``belief``'s cells from ``centre`` (θ wrapped). -> (nx, ny, nθ, 3)."""
    off = belief.poses() - np.asarray(centre, float).reshape(3)
    off[..., 2] = wrap_angle(off[..., 2])
    return off


def _half_extent(grid: GridSpec) -> np.ndarray:
    """Half the extent of ``grid``'s cells (to their outer edges). -> (3,)."""
    return np.asarray(grid.shape, float) / 2.0 * np.asarray(grid.spacing, float)


def window_mass(belief: BeliefGrid, centre, grid: GridSpec) -> float:
    """``belief``'s mass inside the box covered by ``grid``'s cells centred at ``centre``, each
    of its cells counted by the fraction of its volume inside (the probability is constant
    over a cell, §3.4.2 footnote 1)."""
    off = _offsets(belief, centre)
    half, side = _half_extent(grid), belief.spacing
    frac = np.ones(belief.shape)
    for a in range(3):
        lo = np.maximum(off[..., a] - side[a] / 2, -half[a])
        hi = np.minimum(off[..., a] + side[a] / 2, half[a])
        frac *= np.clip((hi - lo) / side[a], 0.0, 1.0)
    return float((belief.probs * frac).sum())


def _cells_holding(belief: BeliefGrid, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cell of ``belief``'s grid each pose lies in (clipped) and whether it lies on the
    grid at all. poses: (..., 3) -> (index (..., 3) int, inside (...,) bool)."""
    idx = np.rint(belief.index_of(poses)).astype(int)
    shape = np.asarray(belief.shape)
    if belief.periodic_theta:
        idx[..., 2] %= shape[2]
    inside = np.all((idx >= 0) & (idx < shape), axis=-1)
    return np.clip(idx, 0, shape - 1), inside


def resample(belief: BeliefGrid, centre, grid: GridSpec) -> BeliefGrid:
    """``belief`` on ``grid``'s cells around ``centre``: each fine cell takes the density of the
    coarse cell it lies in. The fine cells inside the window hold the window's mass, renormalised."""
    fine = BeliefGrid.uniform(centre, grid)
    i, inside = _cells_holding(belief, fine.poses())
    dens = np.zeros(fine.shape)
    dens[inside] = belief.probs[i[..., 0], i[..., 1], i[..., 2]][inside]
    return fine.with_probs(dens)


def coarsen(fine: BeliefGrid, centre, grid: GridSpec) -> BeliefGrid:
    """``fine``'s mass summed into the cells of ``grid`` around ``centre`` (each fine cell into
    the coarse cell it lies in; what falls outside the coarse grid is lost, renormalised)."""
    coarse = BeliefGrid.uniform(centre, grid)
    i, inside = _cells_holding(coarse, fine.poses())
    mass = np.zeros(coarse.shape)
    np.add.at(mass, (i[..., 0][inside], i[..., 1][inside], i[..., 2][inside]), fine.probs[inside])
    return coarse.with_probs(mass)


def border_mass(belief: BeliefGrid, cells: int) -> float:
    """Mass within ``cells`` of the grid's x, y or (non-periodic) θ border."""
    p = belief.probs
    inner = np.zeros(p.shape, bool)
    n = belief.shape
    sl = [slice(cells, n[0] - cells), slice(cells, n[1] - cells),
          slice(None) if belief.periodic_theta else slice(cells, n[2] - cells)]
    inner[tuple(sl)] = True
    return float(p[~inner].sum())


def gaussian_on(grid: GridSpec, centre, mean, sigma) -> BeliefGrid:
    """N(mean, diag(σ²)) sampled at the cells of ``grid`` centred at ``centre`` (which need
    not be the mean). sigma: (3,) m, m, rad."""
    b = BeliefGrid.uniform(centre, grid)
    d = _offsets(b, mean) / np.maximum(np.asarray(sigma, float), 1e-12)
    return b.with_probs(np.exp(-0.5 * np.sum(d * d, axis=-1)))


@dataclass(frozen=True)
class Reading:
    """One executed WRT as the belief update saw it, kept to re-filter on a finer grid:
    ``update(belief) -> (belief, zero_likelihood)`` replays its transition and likelihood."""

    update: Callable[[BeliefGrid], tuple[BeliefGrid, bool]]


def refilter(prior: BeliefGrid, readings: list[Reading],
             settle: Callable[[BeliefGrid], BeliefGrid] = lambda b: b) -> tuple[BeliefGrid, bool]:
    """Run ``readings`` again from ``prior``, each result passed through ``settle`` (what the
    loop does to a belief after an update). -> (belief, any observation impossible there)."""
    belief, impossible = prior, False
    for r in readings:
        belief, zero = r.update(belief)
        belief = settle(belief)
        impossible |= zero
    return belief, impossible
