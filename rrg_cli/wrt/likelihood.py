"""Observation log-likelihood over every cell of the belief grid (§3.8.3).

For each candidate object pose w (a cell), how well does the object placed at w explain what
the hand saw? Two kinds of evidence, both read from the object's signed-distance field:

- contacts (case 2): each sensed contact is explained by the closest surface point f* (the
  thesis's fast approximation), scored by its distance N(‖c_l − f_l‖; 0, σ_l²) and by the angle
  between the sensed normal and f*'s normal N(∠(c_n, f_n); 0, σ_n²); contacts are independent;
- the swept path (case 1): the hand passed through free space, so an object at w that the
  path enters by d = max(0, −min SDF) is unlikely, N(d; 0, σ_p²) (unnormalised, 0 when free).

The arm's guarded move and each finger's closing are independent sub-actions (§3.8.3), so
their terms add. Everything is vectorised over cells; the swept path, the hot path of belief
tracking, prunes (cell, point) pairs to the object's bounding box before any SDF lookup.
"""

from __future__ import annotations

import numpy as np

from ..core import pose
from ..core.errors import ConfigError
from ..core.observation import Observation
from ..geometry.hand import HandModel
from ..geometry.sdf import SDF, query

_LOG_SQRT_2PI = 0.5 * np.log(2.0 * np.pi)


def gaussian_logpdf(x: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """log N(x; 0, σ²), broadcasting."""
    sigma = np.asarray(sigma, float)
    return -0.5 * (np.asarray(x, float) / sigma) ** 2 - np.log(sigma) - _LOG_SQRT_2PI


def object_frame(cells: np.ndarray, points: np.ndarray) -> np.ndarray:
    """World points seen from an object at each cell: (m, 3), (k, 3) -> (m, k, 3)."""
    inv = pose.inverse(np.asarray(cells, float))
    return pose.apply(inv[:, None, :], np.asarray(points, float)[None, :, :])


# --- contacts (case 2) --------------------------------------------------------------------

def contact_loglik(sdf: SDF, cells: np.ndarray, positions: np.ndarray, normals: np.ndarray,
                   pos_sigma: np.ndarray, nrm_sigma: np.ndarray) -> np.ndarray:
    """Σ over contacts of log N(dist; 0, σ_l²) + log N(angle; 0, σ_n²) at each cell.

    sdf: the object's field (object frame); cells: (m, 3) object poses, in the frame of the
    contacts; positions, normals: (k, 3) sensed contact locations and outward normals;
    pos_sigma, nrm_sigma: (k,) σ_l (m, proprioception included) and σ_n (rad). -> (m,).
    A contact with a zero normal carries no normal information (its angle term is left out).
    The values are log densities: the per-contact constants do not depend on the cell.
    """
    cells = np.asarray(cells, float).reshape(-1, 3)
    pos = np.asarray(positions, float).reshape(-1, 3)
    k = len(pos)
    if k == 0:
        return np.zeros(len(cells))
    nrm = np.asarray(normals, float).reshape(k, 3)
    ps = np.broadcast_to(np.asarray(pos_sigma, float), (k,))
    ns = np.broadcast_to(np.asarray(nrm_sigma, float), (k,))
    m = len(cells)
    local = object_frame(cells, pos)  # (m, k, 3)
    dist, surf_n = query(sdf, local.reshape(-1, 3))
    dist, surf_n = dist.reshape(m, k), surf_n.reshape(m, k, 3)
    length = np.linalg.norm(nrm, axis=1)
    has_n = length > 1e-9
    unit = np.divide(nrm, length[:, None], out=np.zeros_like(nrm), where=has_n[:, None])
    # the sensed normal seen from the object: rotate by −θ of each cell
    local_n = pose.rotate(pose.inverse(cells)[:, None, :], unit[None, :, :])  # (m, k, 3)
    cos = np.clip(np.einsum("mkd,mkd->mk", local_n, surf_n), -1.0, 1.0)
    angle = np.arccos(cos)
    ll = gaussian_logpdf(dist, ps[None, :])
    ll += np.where(has_n[None, :], gaussian_logpdf(angle, ns[None, :]), 0.0)
    return ll.sum(axis=1)


# --- swept path (case 1) ------------------------------------------------------------------

def _theta_groups(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct angles (g,) and each cell's group (m,): the cells of a θ slice differ only by
    translation, so the swept points are rotated once per slice."""
    key = np.round(pose.wrap_angle(theta), 9)
    return np.unique(key, return_inverse=True)


_FIX = 10  # fixed-point bits: voxel coordinates as integers in 1/1024 voxel


def _cell_bands(key: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Expand, per cell j, the sorted entries with lo_j <= key <= hi_j.

    key: (p,) sorted; lo, hi: (c,). -> (entry index (n,), cell (n,)), cell-major (cells in
    order, entries ascending), so a per-cell reduction is one ``reduceat``.
    """
    start = np.searchsorted(key, lo, side="left")
    count = np.maximum(np.searchsorted(key, hi, side="right") - start, 0)
    cell = np.repeat(np.arange(len(lo)), count)
    first = np.cumsum(count) - count
    entry = np.arange(len(cell)) - np.repeat(first - start, count)
    return entry, cell


def _split_fixed(X: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Fixed-point voxel coordinates -> (lower index in [0, n − 2], fraction in [0, 1])."""
    i = X >> _FIX
    f = (X & ((1 << _FIX) - 1)) * (1.0 / (1 << _FIX))
    f = np.where(i < 0, 0.0, np.where(i > n - 2, 1.0, f))  # on the box's faces: clamp
    return np.clip(i, 0, n - 2), f


def _trilinear(flat: np.ndarray, shape, X: np.ndarray, Y: np.ndarray, iz0: np.ndarray,
               fz: np.ndarray) -> np.ndarray:
    """Trilinear field values at fixed-point x, y voxel coordinates and split z ones.

    flat: raveled values of a (nx, ny, nz) field; X, Y: (n,) int voxel coordinates × 2^_FIX;
    iz0: (n,) int lower z index, fz: (n,) float fraction in [0, 1].
    """
    ix, fx = _split_fixed(X, shape[0])
    iy, fy = _split_fixed(Y, shape[1])
    sx, sy = shape[1] * shape[2], shape[2]
    lin = ix * sx + iy * sy + iz0
    out = np.zeros(len(lin))
    for ox, wx in ((0, 1.0 - fx), (sx, fx)):
        for oy, wy in ((0, 1.0 - fy), (sy, fy)):
            at = lin + (ox + oy)
            out += (wx * wy) * ((1.0 - fz) * flat[at] + fz * flat[at + 1])
    return out


def penetration_depth(sdf: SDF, cells: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Deepest penetration max(0, −min SDF) of world points into the object at each cell.

    cells: (m, 3) object poses; points: (p, 3) world points. -> (m,) metres.

    Per θ slice the points are rotated once (R(−θ)p) and the cells differ by a translation,
    so in voxel units object-frame coordinates are a_i − b_j. Both are fixed-point integers:
    a pair's nearest voxel is an integer subtraction and one gather. Pairs are enumerated
    only inside the box around the object's negative voxels (x by binary search over the
    sorted points, y by a mask). The nearest sample bounds the trilinear value within s√3
    (the field is 1-Lipschitz), so only pairs that can reach a cell's deepest point are
    interpolated exactly.
    """
    cells = np.asarray(cells, float).reshape(-1, 3)
    pts = np.asarray(points, float).reshape(-1, 3)
    depth = np.zeros(len(cells))
    lo, hi = sdf.inside_bounds
    if len(cells) == 0 or len(pts) == 0 or np.any(lo > hi):
        return depth
    pts = pts[(pts[:, 2] >= lo[2]) & (pts[:, 2] <= hi[2])]  # planar poses keep z
    if len(pts) == 0:
        return depth
    s, one, half = sdf.spacing, 1 << _FIX, 1 << (_FIX - 1)
    shape = np.asarray(sdf.shape)
    flat = sdf.values.reshape(-1)
    ilo = np.rint((lo - sdf.origin) / s).astype(np.int64)
    ihi = np.rint((hi - sdf.origin) / s).astype(np.int64)
    iz = np.rint((pts[:, 2] - sdf.origin[2]) / s).astype(np.int32)
    # Trilinear weights put at most Σ_c w_c·|c − nearest| ≤ s·(3 + 3√2 + √3)/8 of distance on
    # the other corners (worst at a cell centre), and the field is 1-Lipschitz: that bounds
    # |trilinear − nearest sample|.
    screen = s * (3.0 + 3.0 * np.sqrt(2.0) + np.sqrt(3.0)) / 8.0
    fz = (pts[:, 2] - sdf.origin[2]) / s
    iz0 = np.clip(np.floor(fz).astype(np.int64), 0, shape[2] - 2)
    fz -= iz0
    names, group = _theta_groups(cells[:, 2])
    for g, theta in enumerate(names):
        members = np.flatnonzero(group == g)
        c, sn = np.cos(theta), np.sin(theta)
        rot = np.array([[c, sn], [-sn, c]])  # R(−θ)
        # int32 halves the memory traffic of the pair arrays (coordinates stay below 2^31 / 2^_FIX voxels)
        A = (np.rint(((pts[:, :2] @ rot.T) - sdf.origin[:2]) / s * one) + half).astype(np.int32)
        B = np.rint((cells[members, :2] @ rot.T) / s * one).astype(np.int32)
        # bucket the points into rows of ~1/8 of the box's y extent, sorted by x within a row:
        # each (cell, row) is then one contiguous run of x-sorted points (two binary searches)
        ylo, yhi = B[:, 1] + ilo[1] * one, B[:, 1] + (ihi[1] + 1) * one - 1
        xlo, xhi = B[:, 0] + ilo[0] * one, B[:, 0] + (ihi[0] + 1) * one - 1
        height = max(one, ((ihi[1] - ilo[1] + 1) * one) // 8)
        base = A[:, 1].min()
        row = (A[:, 1] - base) // height
        x0 = int(min(A[:, 0].min(), xlo.min()))
        span = np.int64(max(A[:, 0].max(), xhi.max())) - x0 + 1
        key = row.astype(np.int64) * span + (A[:, 0] - x0)
        order = np.argsort(key, kind="stable")
        key = key[order]
        r0 = np.maximum((ylo - base) // height, 0)
        r1 = np.minimum((yhi - base) // height, row.max())
        nrow = int((r1 - r0).max()) + 1
        if nrow <= 0:
            continue
        rows = r0.astype(np.int64)[:, None] + np.arange(nrow)[None, :]  # (c, nrow), cell-major
        valid = rows <= r1[:, None]
        qlo = np.where(valid, rows * span + (xlo - x0)[:, None], 1).reshape(-1)
        qhi = np.where(valid, rows * span + (xhi - x0)[:, None], 0).reshape(-1)  # empty if invalid
        entry, q = _cell_bands(key, qlo, qhi)
        cj = q // nrow
        pi = order[entry].astype(np.int32)
        iy = (A[pi, 1] - B[cj, 1]) >> _FIX
        keep = (iy >= ilo[1]) & (iy <= ihi[1])
        pi, cj, iy = pi[keep], cj[keep], iy[keep]
        if len(pi) == 0:
            continue
        ix = (A[pi, 0] - B[cj, 0]) >> _FIX
        near = flat[ix * (shape[1] * shape[2]) + iy * shape[2] + iz[pi]]
        # per-cell deepest nearest sample; cj is sorted (cell-major)
        starts = np.flatnonzero(np.r_[True, cj[1:] != cj[:-1]])
        best = np.minimum.reduceat(near, starts)
        bound = np.repeat(best, np.diff(np.r_[starts, len(cj)]))
        cand = np.flatnonzero((near <= bound + 2 * screen) & (near < screen))
        if len(cand) == 0:
            continue
        pc, cc = pi[cand], cj[cand]
        X, Y = A[pc, 0] - half - B[cc, 0], A[pc, 1] - half - B[cc, 1]  # fixed point, floor-able
        d = -_trilinear(flat, shape, X, Y, iz0[pc], fz[pc])
        np.maximum.at(depth, members[cc], np.maximum(d, 0.0))
    return depth


def swept_loglik(sdf: SDF, cells: np.ndarray, points: np.ndarray, sigma_p: float) -> np.ndarray:
    """log N(d; 0, σ_p²) unnormalised (0 when the path misses the object) at each cell.

    cells: (m, 3) object poses; points: (p, 3) world points the hand swept through free
    space; sigma_p: proprioception σ (m). -> (m,). Case 1 of §3.8.3: the path would have to
    shift by at least the deepest penetration d to miss the object at w.
    """
    d = penetration_depth(sdf, cells, points)
    return -0.5 * (d / float(sigma_p)) ** 2


# --- one observation ----------------------------------------------------------------------

def contact_sigmas(hand: HandModel, sensors) -> tuple[np.ndarray, np.ndarray]:
    """σ_l (sensor σ and proprioception in quadrature) and σ_n per contact sensor name."""
    pos_s, nrm_s = hand.sensor_sigma()
    idx = []
    for name in sensors:
        if name not in hand.sensor_names:
            raise ConfigError(f"an observation reports a contact on sensor {name!r}, which the hand model "
                              f"does not have; known sensors: {', '.join(hand.sensor_names)}.")
        idx.append(hand.sensor_names.index(name))
    idx = np.asarray(idx, dtype=int)
    prop = float(hand.config.proprioception_sigma)
    return np.sqrt(pos_s[idx] ** 2 + prop**2), np.asarray(nrm_s, float)[idx]


def observation_loglik(sdf: SDF, hand: HandModel, cells: np.ndarray, obs: Observation,
                       swept: bool) -> np.ndarray:
    """log P(o | w) up to a constant at each cell: contacts plus, if ``swept``, the swept path.

    cells: (m, 3) object poses in the world frame of ``obs``. The arm's move and each
    finger's closing are separate sub-actions (§3.8.3): each stage's contacts and swept
    points give their own terms, which add. Planning passes ``swept=False`` (contacts only,
    §3.8.3 last paragraph); tracking the real belief passes True. -> (m,).
    """
    cells = np.asarray(cells, float).reshape(-1, 3)
    ll = np.zeros(len(cells))
    if obs.contacts:
        pos = np.array([c.position for c in obs.contacts], float).reshape(-1, 3)
        nrm = np.array([c.normal for c in obs.contacts], float).reshape(-1, 3)
        ps, ns = contact_sigmas(hand, [c.sensor for c in obs.contacts])
        ll += contact_loglik(sdf, cells, pos, nrm, ps, ns)
    if swept and len(obs.swept):
        points = np.asarray(obs.swept, float).reshape(-1, 3)
        stage = np.asarray(obs.swept_stage, int).reshape(-1)
        if len(stage) != len(points):
            raise ValueError(f"observation has {len(points)} swept points but {len(stage)} swept_stage labels")
        sigma_p = float(hand.config.proprioception_sigma)
        for st in np.unique(stage):
            ll += swept_loglik(sdf, cells, points[stage == st], sigma_p)
    return ll
