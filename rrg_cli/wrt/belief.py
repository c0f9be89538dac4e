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
from scipy.optimize import minimize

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


def rigid_frac(
    motion: np.ndarray, src_centre, src_spacing, src_shape: tuple, dst_centre, dst_spacing, dst_shape: tuple
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fractional indices on grid ``dst`` of ``motion·w`` for every cell w of grid ``src``.

    A planar rigid motion keeps the grid's structure: x, y indices are affine in (i, j) and
    the θ index depends on k alone, so this needs no per-cell trigonometry.
    motion: (3,) planar pose -> (X (nx, ny, 1), Y (nx, ny, 1), Θ (1, 1, nθ)), broadcastable.
    """
    m = np.asarray(motion, float).reshape(3)
    cs, ss = np.asarray(src_centre, float), np.asarray(src_spacing, float)
    cd, sd = np.asarray(dst_centre, float), np.asarray(dst_spacing, float)
    u = (np.arange(src_shape[0]) - (src_shape[0] - 1) / 2.0) * ss[0]
    v = (np.arange(src_shape[1]) - (src_shape[1] - 1) / 2.0) * ss[1]
    th = cs[2] + (np.arange(src_shape[2]) - (src_shape[2] - 1) / 2.0) * ss[2]
    c, s = np.cos(m[2]), np.sin(m[2])
    bx = m[0] + c * cs[0] - s * cs[1] - cd[0]
    by = m[1] + s * cs[0] + c * cs[1] - cd[1]
    X = (bx + c * u[:, None] - s * v[None, :]) / sd[0] + (dst_shape[0] - 1) / 2.0
    Y = (by + s * u[:, None] + c * v[None, :]) / sd[1] + (dst_shape[1] - 1) / 2.0
    T = wrap_angle(th + m[2] - cd[2]) / sd[2] + (dst_shape[2] - 1) / 2.0
    return X[:, :, None], Y[:, :, None], T[None, None, :]


@lru_cache(maxsize=4)
def _block_offsets(r: int) -> np.ndarray:
    """Offsets (i, j, k) of the cells of a ±r block, C order, as floats. -> ((2r+1)³, 3), read-only."""
    offs = np.arange(-r, r + 1, dtype=float)
    off = np.stack(np.meshgrid(offs, offs, offs, indexing="ij"), axis=-1).reshape(-1, 3)
    off.setflags(write=False)
    return off


def _peak_nelder_mead(off: np.ndarray, w: np.ndarray, inv2v: float) -> np.ndarray:
    """Peak near 0 of Σ_i w_i exp(−|u − off_i|²·inv2v) by Nelder–Mead. off: (n, 3), w: (n,) -> (3,)."""

    def neg_smoothed(u: np.ndarray) -> float:
        d2 = ((off - u) ** 2).sum(axis=1)
        return -float(w @ np.exp(-d2 * inv2v))

    # The sum is normalised to a peak near 1, so absolute tolerances are meaningful.
    # Nelder–Mead (fmin's method) from the best cell, with a starting simplex of 0.3 cells
    # rather than fmin's 0.025 % one, which needs ~2.5× the evaluations to reach the peak
    simplex = np.vstack([np.zeros(3), 0.3 * np.eye(3)])
    return minimize(neg_smoothed, np.zeros(3), method="Nelder-Mead",
                    options={"initial_simplex": simplex, "xatol": 1e-3, "fatol": 1e-8}).x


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
        self._settle(copy=True)

    def _settle(self, copy: bool, normalised: bool = False) -> None:
        """Validate and freeze the fields (``copy=False``: ``probs`` is a fresh array nobody else
        holds; ``normalised``: it was just scaled from weights checked finite and non-negative)."""
        centre = np.asarray(self.centre, dtype=float).reshape(3).copy()
        centre[2] = wrap_angle(centre[2])
        spacing = np.asarray(self.spacing, dtype=float).reshape(3).copy()
        probs = np.array(self.probs, dtype=np.float64, copy=copy)
        if probs.ndim != 3:
            raise ValueError(f"probs must be (nx, ny, nθ), got shape {probs.shape}")
        if np.any(spacing <= 0):
            raise ValueError(f"grid spacings must be positive, got {spacing}")
        if not normalised:
            total = probs.sum()  # NaN or ±inf anywhere makes the sum non-finite
            if not np.isfinite(total) or (probs < 0).any():
                raise ValueError("probabilities must be finite and non-negative")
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
        total = w.sum()  # NaN or ±inf anywhere makes the sum non-finite
        if not np.isfinite(total) or w.min() < 0:
            raise ValueError("weights must be finite and non-negative")
        if not total > 0:
            raise EmptyBeliefError("the belief has no probability mass left on its grid.")
        belief = object.__new__(cls)
        object.__setattr__(belief, "centre", centre)
        object.__setattr__(belief, "spacing", spacing)
        object.__setattr__(belief, "probs", w / total)
        belief._settle(copy=False, normalised=True)  # w / total is a new array: no second copy
        return belief

    def with_probs(self, weights: np.ndarray) -> "BeliefGrid":
        """The same grid with new (unnormalised, non-negative) weights."""
        return BeliefGrid.normalised(self.centre, self.spacing, weights)

    def folded_theta(self) -> "BeliefGrid":
        """The belief over x, y alone: every θ's mass moved onto the middle θ cell (the grid
        centre's θ), for an object whose θ no contact can tell and no goal needs."""
        probs = np.zeros(self.shape)
        probs[:, :, (self.shape[2] - 1) // 2] = self.probs.sum(axis=2)
        return BeliefGrid.normalised(self.centre, self.spacing, probs)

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

    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cell coordinates along each axis: x (nx,), y (ny,), θ (nθ,) (θ not wrapped)."""
        return tuple(
            self.centre[a] + (np.arange(n) - (n - 1) / 2.0) * self.spacing[a]
            for a, n in enumerate(self.shape)
        )

    def mean(self) -> np.ndarray:
        """Mean pose (3,): x, y weighted means, θ the circular mean."""
        x, y, th = self.axes()
        p = self.probs
        pt = p.sum(axis=(0, 1))
        mt = np.arctan2(pt @ np.sin(th), pt @ np.cos(th))
        return np.array([p.sum(axis=(1, 2)) @ x, p.sum(axis=(0, 2)) @ y, float(wrap_angle(mt))])

    def cov(self) -> np.ndarray:
        """Covariance (3, 3) about :meth:`mean`, with θ deviations wrapped to [-π, π)."""
        m = self.mean()
        x, y, th = self.axes()
        d = (x - m[0], y - m[1], wrap_angle(th - m[2]))
        p = self.probs
        # Second moments from the 2-D marginals: no per-cell arrays needed.
        pxy, pxt, pyt = p.sum(axis=2), p.sum(axis=1), p.sum(axis=0)
        c = np.empty((3, 3))
        c[0, 0] = pxy.sum(axis=1) @ d[0] ** 2
        c[1, 1] = pxy.sum(axis=0) @ d[1] ** 2
        c[2, 2] = pxt.sum(axis=0) @ d[2] ** 2
        c[0, 1] = c[1, 0] = d[0] @ pxy @ d[1]
        c[0, 2] = c[2, 0] = d[0] @ pxt @ d[2]
        c[1, 2] = c[2, 1] = d[1] @ pyt @ d[2]
        return c

    def best_cell(self) -> tuple[int, int, int]:
        """Index (i, j, k) of the most probable cell (the first one on ties)."""
        return tuple(int(v) for v in np.unravel_index(int(np.argmax(self.probs)), self.shape))

    def mls(self, params: BeliefParams | None = None) -> np.ndarray:
        """Smoothed most-likely state (§3.4.1), a world pose (3,).

        Sums Gaussians of variance ``mls_variance_cells`` (in squared grid spacings) centred at
        every cell within ±``mls_radius_cells`` of the best cell, weighted by their
        probabilities, and finds the peak of that sum started at the best cell, by mean-shift
        or by Nelder–Mead (``scipy.optimize.fmin``'s method, the thesis's) as
        ``params.mls_method`` says: between grid points where the sampled function is smooth,
        never pulled to the far edge of the block the way a weighted mean is (Fig. 3-2).
        """
        params = params or BeliefParams()
        r, var = params.mls_radius_cells, params.mls_variance_cells
        best = np.array(self.best_cell())
        off = _block_offsets(r)
        n = np.array(self.shape)
        if np.all(best >= r) and np.all(best < n - r):  # the usual case: a plain slice
            w = self.probs[tuple(slice(b - r, b + r + 1) for b in best)].ravel()
        else:
            idx = best + off.astype(np.intp)
            if self.periodic_theta:
                idx[:, 2] = np.mod(idx[:, 2], n[2])
            keep = np.all((idx >= 0) & (idx < n), axis=1)
            off, idx = off[keep], idx[keep]
            w = self.probs[idx[:, 0], idx[:, 1], idx[:, 2]]
        w = w / w.sum()  # the best cell is in the block and has mass, so the sum is > 0
        inv2v = 0.5 / var
        if params.mls_method == "fmin":
            u = _peak_nelder_mead(off, w, inv2v)
        else:
            from . import kernels  # numba: imported when first needed

            u = kernels.peak_mean_shift(off, w, inv2v, 1e-4, 100)
        pose = self.centre + (best + u - (n - 1) / 2.0) * self.spacing  # the cell pose, moved by u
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
        from . import kernels  # numba: imported when first needed

        X, Y, T = self._pull_frac(e, e0, grid)
        values = kernels.rigid_pull(self.probs, X, Y, T, self.periodic_theta, np.empty(tuple(grid.shape)))
        if not values.sum() > 0:
            raise EmptyBeliefError(
                "the belief lies entirely outside the grid around the reference estimate; "
                "recompute the observation outcomes at a nearer reference."
            )
        return BeliefGrid.normalised(e0, grid.spacing, values), self._lost_to(e, e0, grid)

    def shifted_probability(self, e, e0, grid: GridSpec, region: np.ndarray,
                            weights: np.ndarray | None = None) -> float:
        """P(region) under :meth:`shifted`, times the mass kept: ``(s.probs[region]·weights).sum()·(1 − lost)``
        for ``s, lost = self.shifted(e, e0, grid)``, without building the shifted grid.

        region: (nx, ny, nθ) bool on ``grid`` (a goal region holds a few dozen cells, §3.4.2), or
        its cells' indices ``np.nonzero(region)`` (what a caller asking thousands of times keeps);
        weights: (r,) each indexed cell's share in the region (default 1).
        """
        from . import kernels  # numba: imported when first needed

        X, Y, T = self._pull_frac(e, e0, grid)
        i, j, k = region if isinstance(region, tuple) else np.nonzero(np.asarray(region, bool))
        w = np.ones(len(i)) if weights is None else np.ascontiguousarray(weights, dtype=np.float64)
        inside, total = kernels.rigid_region_mass(self.probs, X, Y, T, self.periodic_theta, i, j, k, w)
        if not total > 0:
            return 0.0
        return float(inside) / float(total) * (1.0 - self._lost_to(e, e0, grid))

    def _pull_frac(self, e, e0, grid: GridSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Our fractional indices of e·e0⁻¹·w' for the cells w' of ``grid`` around e0:
        X, Y (nx', ny'), Θ (nθ',) (the pull of :meth:`shifted`)."""
        e, e0 = np.asarray(e, float).reshape(3), np.asarray(e0, float).reshape(3)
        X, Y, T = rigid_frac(compose(e, inverse(e0)), e0, grid.spacing, tuple(grid.shape),
                             self.centre, self.spacing, self.shape)
        return X[..., 0], Y[..., 0], T.reshape(-1)

    def _lost_to(self, e, e0, grid: GridSpec) -> float:
        """Probability of our cells whose image e0·e⁻¹·w falls outside ``grid``'s cells around e0."""
        from . import kernels  # numba: imported when first needed

        e, e0 = np.asarray(e, float).reshape(3), np.asarray(e0, float).reshape(3)
        shape = tuple(int(n) for n in grid.shape)
        X, Y, T = rigid_frac(compose(e0, inverse(e)), self.centre, self.spacing, self.shape, e0, grid.spacing, shape)
        kept = kernels.rigid_kept(self.probs, X[..., 0], Y[..., 0], T.reshape(-1), *shape,
                                  spans_circle(shape[2], float(grid.spacing[2])))
        return min(max(1.0 - float(kept), 0.0), 1.0)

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
