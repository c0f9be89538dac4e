"""Signed-distance fields of object meshes, sampled on a regular voxel grid (§3.8.3, DESIGN §4.3).

The observation model asks, for thousands of (cell, point) pairs at once, "how far is this
object-frame point from the surface, and what is the surface normal there". A field sampled
once per mesh turns each question into a few array lookups. Distances come from libigl with a
winding-number sign, so scanned, non-watertight and multi-part meshes still get a sensible
inside/outside; normals are the closest face's normal, turned to point away from the inside.

Caching (stage ``"sdf"``) lives in :mod:`rrg_cli.store.sdf_cache`: geometry sits below store
in the import order, so this module stays pure numpy + libigl.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..core.errors import MeshError

DEFAULT_SPACING = 0.004  # m; below the 5 mm proprioception σ (§4.1.2)
DEFAULT_MARGIN = 0.08  # m of free space sampled around the mesh bounding box
MAX_VOXELS = 40_000_000  # ~0.6 GB of values + normals; beyond it the units are probably wrong


@dataclass(frozen=True, eq=False)
class SDF:
    """A signed-distance field on the grid ``origin + spacing · (i, j, k)``.

    origin: (3,) float, the centre of voxel (0, 0, 0), object frame, metres.
    spacing: voxel size, metres.
    values: (nx, ny, nz) float32, signed distance to the surface, negative inside.
    normals: (nx, ny, nz, 3) float32, outward unit normal of each voxel's closest surface point.
    """

    origin: np.ndarray
    spacing: float
    values: np.ndarray
    normals: np.ndarray

    @property
    def shape(self) -> tuple[int, int, int]:
        return tuple(int(n) for n in self.values.shape)

    @property
    def upper(self) -> np.ndarray:
        """(3,) centre of the last voxel: the box is [origin, upper]."""
        return self.origin + self.spacing * (np.asarray(self.shape) - 1)

    @cached_property
    def inside_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Object-frame box ((3,), (3,)) outside which the interpolated field is never negative.

        Trilinear interpolation of non-negative samples is non-negative, so only points within
        one voxel of a negative sample can be inside the object. Clipped to the sampled box;
        empty object: lo > hi.
        """
        neg = np.argwhere(self.values < 0)
        if len(neg) == 0:
            return np.full(3, np.inf), np.full(3, -np.inf)
        top = np.asarray(self.shape) - 1
        lo = self.origin + self.spacing * np.maximum(neg.min(axis=0) - 1, 0)
        hi = self.origin + self.spacing * np.minimum(neg.max(axis=0) + 1, top)
        return lo, hi


# --- building -----------------------------------------------------------------------------

def _mesh_arrays(mesh) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (v, 3) float64 and triangles (f, 3) int64 of a trimesh-like object."""
    try:
        V = np.ascontiguousarray(np.asarray(mesh.vertices, dtype=np.float64))
        F = np.ascontiguousarray(np.asarray(mesh.faces, dtype=np.int64))
    except (AttributeError, TypeError, ValueError):
        raise MeshError("the object's mesh has no usable vertices/faces arrays; "
                        "load it with trimesh (a Trimesh, not a Scene or point cloud).") from None
    if V.ndim != 2 or V.shape[1] != 3 or F.ndim != 2 or F.shape[1] != 3 or len(V) == 0 or len(F) == 0:
        raise MeshError(f"the object's mesh has {len(V)} vertices and {len(F)} triangles; "
                        f"a signed-distance field needs a non-empty triangle mesh.")
    if not np.isfinite(V).all():
        raise MeshError("the object's mesh has non-finite vertex coordinates; repair or re-export the mesh.")
    if F.min() < 0 or F.max() >= len(V):
        raise MeshError("the object's mesh has faces referring to missing vertices; repair or re-export the mesh.")
    return V, F


def grid_axes(lo: np.ndarray, hi: np.ndarray, spacing: float) -> tuple[np.ndarray, tuple[int, int, int]]:
    """Origin (3,) and voxel counts of a grid of ``spacing`` covering [lo, hi], centred on it."""
    ext = np.asarray(hi, float) - np.asarray(lo, float)
    n = np.ceil(ext / spacing - 1e-9).astype(int) + 1
    origin = 0.5 * (np.asarray(lo) + np.asarray(hi)) - 0.5 * spacing * (n - 1)
    return origin, (int(n[0]), int(n[1]), int(n[2]))


def _face_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Unit normals (f, 3) of the triangles as wound; degenerate faces get (0, 0, 0)."""
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)


def _face_orientation(n_faces: int, face: np.ndarray, dist: np.ndarray, along: np.ndarray,
                      eps: float) -> np.ndarray:
    """±1 per face so that its normal points out of the inside the winding number defines.

    Scanned meshes may wind faces either way. Each voxel off the surface votes for its closest
    face: outside (dist > 0) the outward normal points along (p − c), inside against it; a
    face's sign is its majority vote (its winding when nobody votes). Voting per face rather
    than per voxel keeps voxels lying on the surface, where p − c vanishes, consistent.
    face: (n,) closest face, dist: (n,) signed distance, along: (n,) n_f · (p − c).
    """
    vote = np.where((np.abs(dist) > eps) & (np.abs(along) > eps), np.sign(along) * np.sign(dist), 0.0)
    tally = np.bincount(face, weights=vote, minlength=n_faces)
    return np.where(tally < 0, -1.0, 1.0)


def _winding_number(igl, V, F, P, dist, spacing) -> np.ndarray:
    """Generalised winding number (n,) of each point: > 0.5 inside, even across holes.

    libigl's winding-number *signed distance* scales the distance by (1 − 2w) on open
    meshes, so we take the sign from w and the magnitude from the unsigned distance. The
    fast (Barnes–Hut) winding number is used everywhere, and the exact one re-evaluated
    within a voxel of the surface, where the approximation can err.
    """
    w = igl.fast_winding_number(V, F, P)
    near = np.flatnonzero(dist < spacing)
    if len(near):
        w[near] = igl.winding_number(V, F, np.ascontiguousarray(P[near]))
    return w


def build_sdf(mesh, spacing: float = DEFAULT_SPACING, margin: float = DEFAULT_MARGIN) -> SDF:
    """Sample the signed distance of ``mesh`` (object frame, metres) over its bbox + margin."""
    import igl  # heavy native import, only when a field is actually built

    if not (spacing > 0 and margin >= 0):
        raise ValueError(f"spacing must be > 0 and margin >= 0, got {spacing}, {margin}")
    V, F = _mesh_arrays(mesh)
    lo, hi = V.min(axis=0) - margin, V.max(axis=0) + margin
    origin, shape = grid_axes(lo, hi, spacing)
    count = int(np.prod(shape, dtype=np.int64))
    if count > MAX_VOXELS:
        size = " × ".join(f"{e:.3g}" for e in V.max(axis=0) - V.min(axis=0))
        raise MeshError(f"the mesh spans {size} m, which needs {count:,} voxels at {spacing} m spacing; "
                        f"check that the mesh 'scale' turns its units into metres, or use a coarser spacing.")
    axes = [origin[d] + spacing * np.arange(shape[d]) for d in range(3)]
    P = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    D, I, C = igl.signed_distance(P, V, F, igl.SIGNED_DISTANCE_TYPE_UNSIGNED)[:3]
    S = np.where(_winding_number(igl, V, F, P, D, spacing) > 0.5, -D, D)
    fn = _face_normals(V, F)
    fn *= _face_orientation(len(F), I, S, np.einsum("ij,ij->i", fn[I], P - C), 1e-3 * spacing)[:, None]
    N = fn[I]
    return SDF(
        origin=origin,
        spacing=float(spacing),
        values=S.reshape(shape).astype(np.float32),
        normals=N.reshape(shape + (3,)).astype(np.float32),
    )


# --- queries ------------------------------------------------------------------------------

def query(sdf: SDF, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance and outward normal at object-frame points.

    points: (n, 3) float -> (dist (n,) float, normal (n, 3) float). Distance is trilinear in
    the voxel samples; the normal is the nearest voxel's. A point outside the sampled box gets
    the box boundary's value plus its distance to the box, so far points stay far.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    shape = np.asarray(sdf.shape)
    clamped = np.clip(p, sdf.origin, sdf.upper)
    beyond = np.linalg.norm(p - clamped, axis=1)
    u = (clamped - sdf.origin) / sdf.spacing
    i0 = np.clip(np.floor(u).astype(np.int64), 0, np.maximum(shape - 2, 0))
    f = np.clip(u - i0, 0.0, 1.0)
    i1 = np.minimum(i0 + 1, shape - 1)  # a one-voxel-thick axis interpolates with itself
    vals = sdf.values
    dist = np.zeros(len(p))
    for dx in (0, 1):
        ix = i1[:, 0] if dx else i0[:, 0]
        wx = f[:, 0] if dx else 1.0 - f[:, 0]
        for dy in (0, 1):
            iy = i1[:, 1] if dy else i0[:, 1]
            wy = f[:, 1] if dy else 1.0 - f[:, 1]
            for dz in (0, 1):
                iz = i1[:, 2] if dz else i0[:, 2]
                wz = f[:, 2] if dz else 1.0 - f[:, 2]
                dist += (wx * wy * wz) * vals[ix, iy, iz]
    near = np.clip(np.rint(u).astype(np.int64), 0, shape - 1)
    normal = sdf.normals[near[:, 0], near[:, 1], near[:, 2]].astype(float)
    return dist + beyond, normal


# --- symmetry -----------------------------------------------------------------------------

# Measured on the shipped fields (4 mm voxels): turned points are interpolated between voxels,
# which on the cup's 3 mm wall moves their distance by up to 1.9 mm (the can 0.8, the bowl
# 1.7); the least round shipped shape, the teabox, differs by 7.5 mm a quarter turn on. Chosen:
# three quarters of a voxel, and eight turns (a square prism differs at an eighth of a turn)
TURN_TOLERANCE = 0.75  # voxels
TURNS = 8
_TURN_SAMPLES = 20_000


def turn_invariant(sdf: SDF, tolerance: float = TURN_TOLERANCE, turns: int = TURNS) -> bool:
    """Does the object look the same turned about the vertical axis through its frame's origin?

    Checked on the field's voxels within two voxels of the surface (at most 20,000, evenly
    picked): turned by each of ``turns`` − 1 fractions of a full turn, each keeps its signed
    distance within ``tolerance`` voxels. A cylinder, a cup or a bowl centred on its axis is; a box,
    a mug with a handle, or a cylinder off the origin is not.
    """
    near = np.argwhere(np.abs(sdf.values) <= 2.0 * sdf.spacing)
    if len(near) == 0:
        return False
    near = near[np.linspace(0, len(near) - 1, min(len(near), _TURN_SAMPLES)).astype(int)]
    pts = sdf.origin + sdf.spacing * near
    d0 = sdf.values[near[:, 0], near[:, 1], near[:, 2]].astype(float)
    for k in range(1, turns):
        a = 2.0 * np.pi * k / turns
        c, s = np.cos(a), np.sin(a)
        turned = np.column_stack([c * pts[:, 0] - s * pts[:, 1], s * pts[:, 0] + c * pts[:, 1], pts[:, 2]])
        d, _ = query(sdf, turned)
        if np.max(np.abs(d - d0)) > tolerance * sdf.spacing:
            return False
    return True
