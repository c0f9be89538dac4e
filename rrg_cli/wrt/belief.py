"""The belief grid over an object's planar pose (x, y, θ) (§3.4, DESIGN §3).

A belief is a probability per cell of a regular grid of absolute world poses around a centre.
Cell (i, j, k) is the pose ``centre + ((i, j, k) - (n - 1)/2) · spacing`` (θ wrapped): the
axes are world-aligned, not rotated by the centre's θ. The θ axis is periodic when the grid
spans the full circle (nθ·dθ = 2π), otherwise mass beyond its ends is outside the grid.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Callable, Union

import numpy as np
from scipy.optimize import fmin

from ..core.errors import RrgError
from ..core.object_config import GridSpec, ObjectConfig
from ..core.planner_config import BeliefParams
from ..core.pose import compose, inverse, wrap_angle

Region = Union[np.ndarray, Callable[[np.ndarray], np.ndarray]]

_SUM_TOL = 1e-6


class EmptyBeliefError(RrgError):
    """No probability mass is left on the grid (it all fell off), so there is no belief."""


def spans_circle(n: int, spacing: float) -> bool:
    """True if ``n`` cells of ``spacing`` rad cover the full circle, making θ periodic."""
    return n > 1 and abs(n * spacing - 2.0 * np.pi) < 1e-6 * 2.0 * np.pi


@lru_cache(maxsize=32)
def _grid_poses(centre: tuple, spacing: tuple, shape: tuple) -> np.ndarray:
    axes = [
        c + (np.arange(n) - (n - 1) / 2.0) * d for c, d, n in zip(centre, spacing, shape)
    ]
    gx, gy, gt = np.meshgrid(*axes, indexing="ij")
    poses = np.stack([gx, gy, wrap_angle(gt)], axis=-1)
    poses.setflags(write=False)  # shared between beliefs on the same grid
    return poses


def fractional_index(
    centre: np.ndarray, spacing: np.ndarray, shape: tuple, poses: np.ndarray
) -> np.ndarray:
    """Continuous grid indices of world poses. poses: (..., 3) -> (..., 3) float.

    θ is measured from the centre's θ, wrapped to [-π, π), so an index outside [0, n-1] on a
    periodic axis must be taken modulo n by the caller.
    """
    d = np.asarray(poses, float) - centre
    d[..., 2] = wrap_angle(d[..., 2])
    return d / spacing + (np.asarray(shape, float) - 1.0) / 2.0


def _corners(frac: np.ndarray, shape: tuple, periodic_theta: bool):
    """The 8 trilinear corners of fractional indices.

    frac: (m, 3) -> (flat (8, m) int cell index, weight (8, m), inside (8, m) bool).
    """
    base = np.floor(frac)
    t = frac - base
    base = base.astype(np.int64)
    nx, ny, nt = shape
    flats, weights, insides = [], [], []
    for ox in (0, 1):
        for oy in (0, 1):
            for ot in (0, 1):
                i, j, k = base[:, 0] + ox, base[:, 1] + oy, base[:, 2] + ot
                w = (
                    (t[:, 0] if ox else 1.0 - t[:, 0])
                    * (t[:, 1] if oy else 1.0 - t[:, 1])
                    * (t[:, 2] if ot else 1.0 - t[:, 2])
                )
                if periodic_theta:
                    k = np.mod(k, nt)
                inside = (i >= 0) & (i < nx) & (j >= 0) & (j < ny) & (k >= 0) & (k < nt)
                flat = (np.clip(i, 0, nx - 1) * ny + np.clip(j, 0, ny - 1)) * nt + np.clip(k, 0, nt - 1)
                flats.append(flat)
                weights.append(w)
                insides.append(inside)
    return np.stack(flats), np.stack(weights), np.stack(insides)


def interpolate(
    values: np.ndarray, frac: np.ndarray, periodic_theta: bool
) -> np.ndarray:
    """Trilinear interpolation of a grid at fractional indices, zero outside the grid.

    values: (nx, ny, nθ); frac: (..., 3) -> (...,).
    """
    lead = frac.shape[:-1]
    flat, w, inside = _corners(frac.reshape(-1, 3), values.shape, periodic_theta)
    out = (values.reshape(-1)[flat] * w * inside).sum(axis=0)
    return out.reshape(lead)


def splat(
    mass: np.ndarray, frac: np.ndarray, shape: tuple, periodic_theta: bool
) -> np.ndarray:
    """Deposit masses at fractional indices trilinearly (the adjoint of :func:`interpolate`).

    mass: (m,), frac: (m, 3) -> (nx, ny, nθ); mass landing outside the grid is dropped.
    """
    flat, w, inside = _corners(np.asarray(frac, float).reshape(-1, 3), shape, periodic_theta)
    contrib = (w * np.asarray(mass, float).reshape(1, -1)) * inside
    n = shape[0] * shape[1] * shape[2]
    return np.bincount(flat.ravel(), weights=contrib.ravel(), minlength=n).reshape(shape)


@dataclass(frozen=True, eq=False)
class BeliefGrid:
    """Probabilities over a world-aligned grid of planar poses (§3.4).

    centre: (3,) world pose of the middle cell; spacing: (3,) dx, dy (m), dθ (rad);
    probs: (nx, ny, nθ) float64, non-negative, summing to 1.
    """

    centre: np.ndarray
    spacing: np.ndarray
    probs: np.ndarray

    def __post_init__(self):
        centre = np.asarray(self.centre, dtype=float).reshape(3).copy()
        centre[2] = wrap_angle(centre[2])
        spacing = np.asarray(self.spacing, dtype=float).reshape(3).copy()
        probs = np.array(self.probs, dtype=np.float64)
        if probs.ndim != 3:
            raise ValueError(f"probs must be (nx, ny, nθ), got shape {probs.shape}")
        if np.any(spacing <= 0):
            raise ValueError(f"grid spacings must be positive, got {spacing}")
        if not np.all(np.isfinite(probs)) or np.any(probs < 0):
            raise ValueError("probabilities must be finite and non-negative")
        total = probs.sum()
        if abs(total - 1.0) > _SUM_TOL:
            raise ValueError(f"probabilities must sum to 1, got {total:.9g}; use BeliefGrid.normalised")
        for a in (centre, spacing, probs):
            a.setflags(write=False)
        object.__setattr__(self, "centre", centre)
        object.__setattr__(self, "spacing", spacing)
        object.__setattr__(self, "probs", probs)

    # --- construction -------------------------------------------------------------------

    @classmethod
    def normalised(cls, centre, spacing, weights: np.ndarray) -> "BeliefGrid":
        """A belief from non-negative weights (nx, ny, nθ), scaled to sum to 1."""
        w = np.asarray(weights, dtype=np.float64)
        total = w.sum()
        if not total > 0:
            raise EmptyBeliefError("the belief has no probability mass left on its grid.")
        return cls(centre, spacing, w / total)

    def with_probs(self, weights: np.ndarray) -> "BeliefGrid":
        """The same grid with new (unnormalised, non-negative) weights."""
        return BeliefGrid.normalised(self.centre, self.spacing, weights)

    # --- grid geometry ------------------------------------------------------------------

    @property
    def shape(self) -> tuple[int, int, int]:
        return tuple(int(n) for n in self.probs.shape)

    @property
    def cells(self) -> int:
        return int(self.probs.size)

    @property
    def periodic_theta(self) -> bool:
        return spans_circle(self.shape[2], float(self.spacing[2]))

    @property
    def grid(self) -> GridSpec:
        return GridSpec(shape=self.shape, spacing=tuple(float(s) for s in self.spacing))

    def poses(self) -> np.ndarray:
        """World pose of every cell, read-only and cached per grid. -> (nx, ny, nθ, 3)."""
        return _grid_poses(tuple(self.centre.tolist()), tuple(self.spacing.tolist()), self.shape)

    def index_of(self, poses: np.ndarray) -> np.ndarray:
        """Fractional grid indices of world poses. (..., 3) -> (..., 3)."""
        return fractional_index(self.centre, self.spacing, self.shape, poses)

    # --- statistics ---------------------------------------------------------------------

    def entropy(self) -> float:
        """Shannon entropy in nats, −Σ p log p over cells."""
        p = self.probs[self.probs > 0]
        return float(-(p * np.log(p)).sum())

    def max_entropy(self) -> float:
        """Entropy of the uniform belief on this grid, log(cells)."""
        return float(np.log(self.cells))

    def mean(self) -> np.ndarray:
        """Mean pose (3,): x, y weighted means, θ the circular mean."""
        q = self.poses().reshape(-1, 3)
        p = self.probs.reshape(-1)
        x, y = p @ q[:, 0], p @ q[:, 1]
        th = np.arctan2(p @ np.sin(q[:, 2]), p @ np.cos(q[:, 2]))
        return np.array([x, y, float(wrap_angle(th))])

    def cov(self) -> np.ndarray:
        """Covariance (3, 3) about :meth:`mean`, with θ deviations wrapped to [-π, π)."""
        q = self.poses().reshape(-1, 3)
        p = self.probs.reshape(-1)
        d = q - self.mean()
        d[:, 2] = wrap_angle(d[:, 2])
        return (d * p[:, None]).T @ d

    def best_cell(self) -> tuple[int, int, int]:
        """Index (i, j, k) of the most probable cell (the first one on ties)."""
        return tuple(int(v) for v in np.unravel_index(int(np.argmax(self.probs)), self.shape))

    def mls(self, params: BeliefParams | None = None) -> np.ndarray:
        """Smoothed most-likely state (§3.4.1), a world pose (3,).

        Sums Gaussians of variance ``mls_variance_cells`` (in squared grid spacings) centred at
        every cell within ±``mls_radius_cells`` of the best cell, weighted by their
        probabilities, and finds the peak of that sum with ``scipy.optimize.fmin`` started at
        the best cell: between grid points where the sampled function is smooth, never pulled
        to the far edge of the block the way a weighted mean is (Fig. 3-2).
        """
        params = params or BeliefParams()
        r, var = params.mls_radius_cells, params.mls_variance_cells
        best = np.array(self.best_cell())
        offs = np.arange(-r, r + 1)
        ox, oy, ot = np.meshgrid(offs, offs, offs, indexing="ij")
        off = np.stack([ox.ravel(), oy.ravel(), ot.ravel()], axis=1)
        idx = best + off
        n = np.array(self.shape)
        if self.periodic_theta:
            idx[:, 2] = np.mod(idx[:, 2], n[2])
        keep = np.all((idx >= 0) & (idx < n), axis=1)
        off, idx = off[keep].astype(float), idx[keep]
        w = self.probs[idx[:, 0], idx[:, 1], idx[:, 2]]
        w = w / w.sum()  # the best cell is in the block and has mass, so the sum is > 0
        inv2v = 0.5 / var

        def neg_smoothed(u: np.ndarray) -> float:
            d2 = ((off - u) ** 2).sum(axis=1)
            return -float(w @ np.exp(-d2 * inv2v))

        # The sum is normalised to a peak near 1, so absolute tolerances are meaningful.
        u = fmin(neg_smoothed, np.zeros(3), xtol=1e-4, ftol=1e-10, disp=False)
        pose = self.poses()[tuple(best)] + u * self.spacing
        pose[2] = wrap_angle(pose[2])
        return pose

    def mass_within(self, region: Region) -> float:
        """Probability of a region: a boolean mask (nx, ny, nθ) or a callable on poses.

        The callable receives the cell poses (nx, ny, nθ, 3) and returns a boolean
        (nx, ny, nθ) array (§3.4.2: P_b(G) = Σ_w b(w)·I[G(w)]).
        """
        mask = region(self.poses()) if callable(region) else region
        mask = np.asarray(mask)
        if mask.shape != self.shape:
            raise ValueError(f"region mask has shape {mask.shape}, the grid is {self.shape}")
        return float(self.probs[mask.astype(bool)].sum())

    # --- re-expression (§3.11.2) --------------------------------------------------------

    def shifted(self, e, e0, grid: GridSpec) -> tuple["BeliefGrid", float]:
        """This belief re-expressed relative to the reference estimate ``e0`` (§3.11.2).

        The stored observation outcomes of a WRT were simulated for τ(e0); to use them for
        τ(e) the belief is moved so that poses relative to e become the same poses relative
        to e0: cell w' of the new grid (centred at e0, shape/spacing ``grid``) takes the value
        b(e·e0⁻¹·w') by trilinear interpolation (θ periodic if this grid spans 2π, zero
        outside). Returns the renormalised belief and the mass that fell off: the
        probability of the cells whose image e0·e⁻¹·w lands outside the new grid's cells.
        Raises EmptyBeliefError if nothing lands on the new grid.
        """
        e = np.asarray(e, float).reshape(3)
        e0 = np.asarray(e0, float).reshape(3)
        target = _grid_poses(tuple(e0.tolist()), tuple(float(s) for s in grid.spacing), tuple(grid.shape))
        back = compose(e, inverse(e0))  # maps the e0 grid onto this belief's poses
        values = interpolate(self.probs, self.index_of(compose(back, target)), self.periodic_theta)

        # Where each of our cells lands on the new grid decides whether its mass survives.
        fwd = compose(compose(e0, inverse(e)), self.poses())
        frac = fractional_index(e0, np.asarray(grid.spacing, float), tuple(grid.shape), fwd)
        n = np.asarray(grid.shape, float)
        on = (frac >= -0.5) & (frac < n - 0.5)
        if spans_circle(grid.shape[2], grid.spacing[2]):
            on[..., 2] = True
        lost = float(self.probs[~np.all(on, axis=-1)].sum())
        if not values.sum() > 0:
            raise EmptyBeliefError(
                "the belief lies entirely outside the grid around the reference estimate; "
                "recompute the observation outcomes at a nearer reference."
            )
        return BeliefGrid.normalised(e0, grid.spacing, values), min(max(lost, 0.0), 1.0)

    # --- initial beliefs ----------------------------------------------------------------

    @classmethod
    def gaussian(cls, centre, sigma, grid: GridSpec) -> "BeliefGrid":
        """Gaussian N(centre, diag(σ²)) sampled at the cells of ``grid`` centred at ``centre``.

        sigma: (3,) σx, σy (m), σθ (rad); a zero σ puts that axis's mass on the middle cell.
        """
        sigma = np.asarray(sigma, float).reshape(3)
        if np.any(sigma < 0):
            raise ValueError(f"sigma must be non-negative, got {sigma}")
        factors = []
        for n, d, s in zip(grid.shape, grid.spacing, sigma):
            off = (np.arange(n) - (n - 1) / 2.0) * d
            if n == 1 or s == 0:
                f = (np.arange(n) == (n - 1) // 2).astype(float)
            else:
                if spans_circle(n, d):
                    off = wrap_angle(off)
                f = np.exp(-0.5 * (off / s) ** 2)
            factors.append(f / f.sum())
        probs = factors[0][:, None, None] * factors[1][None, :, None] * factors[2][None, None, :]
        return cls.normalised(centre, grid.spacing, probs)

    @classmethod
    def uniform(cls, centre, grid: GridSpec) -> "BeliefGrid":
        """Equal probability on every cell of ``grid`` centred at ``centre``."""
        probs = np.full(tuple(grid.shape), 1.0 / grid.cells)
        return cls.normalised(centre, grid.spacing, probs)

    @classmethod
    def from_preset(cls, obj_cfg: ObjectConfig, level: str) -> "BeliefGrid":
        """The initial Gaussian belief of an object's uncertainty preset, at its resting pose."""
        preset = obj_cfg.preset(level)
        return cls.gaussian(obj_cfg.resting_pose, preset.sigma, preset.grid)
