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

import weakref

import numpy as np

from ..core import pose
from ..core.errors import ConfigError
from ..core.observation import Observation
from ..geometry.hand import HandModel
from ..geometry.sdf import SDF, query

def object_frame(cells: np.ndarray, points: np.ndarray) -> np.ndarray:
    """World points seen from an object at each cell: (m, 3), (k, 3) -> (m, k, 3)."""
    inv = pose.inverse(np.asarray(cells, float))
    return pose.apply(inv[:, None, :], np.asarray(points, float)[None, :, :])


# --- contacts (case 2) --------------------------------------------------------------------

def contact_loglik(sdf: SDF, cells: np.ndarray, positions: np.ndarray, normals: np.ndarray,
                   pos_sigma: np.ndarray, nrm_sigma: np.ndarray, prop_sigma: float = 0.0) -> np.ndarray:
    """log P(contacts | w) at each cell: the distances to the surface and the normals' angles.

    sdf: the object's field (object frame); cells: (m, 3) object poses, in the frame of the
    contacts; positions, normals: (k, 3) sensed contact locations and outward normals;
    pos_sigma, nrm_sigma: (k,) each sensor's σ_l (m) and σ_n (rad); prop_sigma: σ of the one
    proprioception offset every contact of the reading shares (§4.1.2: the encoders move the
    whole hand), so that k contacts do not count it k times; 0 treats the contacts as
    independent. -> (m,) log densities (the per-contact constants do not depend on the cell).

    Each contact is explained by the closest surface point f* (the thesis's fast
    approximation): its distance d along f*'s normal n is n·o plus the sensor's own error,
    and the angle between the sensed normal and n is N(0, σ_n²). A contact with a zero normal
    carries no normal information (its angle term is left out).
    """
    from . import kernels  # numba: imported when first needed

    cells = np.asarray(cells, float).reshape(-1, 3)
    pos = np.asarray(positions, float).reshape(-1, 3)
    k = len(pos)
    if k == 0:
        return np.zeros(len(cells))
    nrm = np.asarray(normals, float).reshape(k, 3)
    ps = np.broadcast_to(np.asarray(pos_sigma, float), (k,))
    ns = np.broadcast_to(np.asarray(nrm_sigma, float), (k,))
    length = np.linalg.norm(nrm, axis=1)
    has_n = length > 1e-9
    unit = np.divide(nrm, length[:, None], out=np.zeros_like(nrm), where=has_n[:, None])
    out = np.empty(len(cells))
    # one compiled pass per contact and cell: the closest-point distance (trilinear, plus the
    # distance past the field's box, as geometry.sdf.query) and the angle to that voxel's
    # normal; then per cell the shared offset's quadratic form
    kernels.contact_loglik(np.ascontiguousarray(cells), np.ascontiguousarray(pos), unit, has_n,
                           np.ascontiguousarray(ps), np.ascontiguousarray(ns), float(prop_sigma), sdf.values,
                           sdf.normals, np.asarray(sdf.origin, float), float(sdf.spacing),
                           np.asarray(sdf.upper, float), out)
    return out


# --- swept path (case 1) ------------------------------------------------------------------

def _theta_groups(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct angles (g,) and each cell's group (m,): the cells of a θ slice differ only by
    translation, so the swept points are rotated once per slice."""
    key = np.round(pose.wrap_angle(theta), 9)
    return np.unique(key, return_inverse=True)


_BIN = 0.01  # m, x bins of the rotated swept points


def _corner_min(sdf: SDF) -> np.ndarray:
    """The least of each voxel cube's 8 samples, (nx − 1, ny − 1, nz − 1), cached per field: a
    lower bound of every trilinear value inside the cube."""
    cm = _CORNER_MIN.get(sdf)
    if cm is None:
        v = np.asarray(sdf.values, np.float64)
        n = v.shape
        cm = np.minimum.reduce([v[a:n[0] - 1 + a, b:n[1] - 1 + b, c:n[2] - 1 + c]
                                for a in (0, 1) for b in (0, 1) for c in (0, 1)])
        _CORNER_MIN[sdf] = cm
    return cm


_CORNER_MIN: "weakref.WeakKeyDictionary[SDF, np.ndarray]" = weakref.WeakKeyDictionary()


def stage_penetration_depth(sdf: SDF, cells: np.ndarray, points: np.ndarray,
                            stage: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Deepest penetration max(0, −min SDF) of each stage's world points at each cell.

    cells: (m, 3) object poses; points: (p, 3) world points; stage: (p,) int labels (the
    sub-actions of §3.8.3). -> (labels (k,) sorted, depth (m, k) metres), one pass for all.

    Per θ slice the points are rotated once and the cells differ by a translation; only
    points inside the object's inside box (:attr:`SDF.inside_bounds`) are looked at, and only
    those whose voxel cube can go below the stage's current least are interpolated
    (:func:`rrg_cli.wrt.kernels.swept_min_sdf`).
    """
    from . import kernels  # numba: imported when first needed

    cells = np.asarray(cells, float).reshape(-1, 3)
    pts = np.asarray(points, float).reshape(-1, 3)
    lab = np.asarray(stage).reshape(-1)
    if len(lab) != len(pts):
        raise ValueError(f"{len(pts)} swept points but {len(lab)} stage labels")
    labels, sidx = np.unique(lab, return_inverse=True)
    k, m = len(labels), len(cells)
    least = np.zeros((m, k))
    lo, hi = sdf.inside_bounds
    inz = (pts[:, 2] >= lo[2]) & (pts[:, 2] <= hi[2])  # planar poses keep z
    if m == 0 or k == 0 or not np.all(lo <= hi) or not inz.any():
        return labels, least
    names, group = _theta_groups(cells[:, 2])
    order = np.argsort(group, kind="stable")
    starts = np.searchsorted(group[order], np.arange(len(names) + 1))
    kernels.swept_min_sdf(np.ascontiguousarray(cells[order, :2]), starts, np.asarray(names, float),
                          np.ascontiguousarray(pts[inz]), sidx[inz].astype(np.int64), sdf.values, _corner_min(sdf),
                          np.asarray(sdf.origin, float), float(sdf.spacing), np.asarray(lo, float),
                          np.asarray(hi, float), _BIN, least)  # rows in ``order``
    depth = np.empty_like(least)
    depth[order] = -least
    return labels, depth


def penetration_depth(sdf: SDF, cells: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Deepest penetration max(0, −min SDF) of world points into the object at each cell.

    cells: (m, 3) object poses; points: (p, 3) world points. -> (m,) metres.
    (One stage of :func:`stage_penetration_depth`.)
    """
    pts = np.asarray(points, float).reshape(-1, 3)
    depth = stage_penetration_depth(sdf, cells, pts, np.zeros(len(pts), int))[1]
    return depth[:, 0] if depth.shape[1] else np.zeros(len(depth))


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
    """Each contact sensor's own σ_l and σ_n by name (the shared proprioception σ is
    ``hand.config.proprioception_sigma``, passed to :func:`contact_loglik` apart)."""
    pos_s, nrm_s = hand.sensor_sigma()
    idx = []
    for name in sensors:
        if name not in hand.sensor_names:
            raise ConfigError(f"an observation reports a contact on sensor {name!r}, which the hand model "
                              f"does not have; known sensors: {', '.join(hand.sensor_names)}.")
        idx.append(hand.sensor_names.index(name))
    idx = np.asarray(idx, dtype=int)
    return np.asarray(pos_s, float)[idx], np.asarray(nrm_s, float)[idx]


def stop_loglik(sdf: SDF, cells: np.ndarray, points: np.ndarray, sigma: float) -> np.ndarray:
    """The arm stopped at φ without any sensor firing: some unsensed part of the hand touches
    the object there. log N(min_i |SDF(p_i)|; 0, σ²) (unnormalised) at each cell.

    This is P_contact(φ|w) of §3.8.3 case 2 when no sensor says which hand point touched, so
    the nearest of all of them stands in. cells: (m, 3); points: (k, 3) world hand points at
    the stop pose; sigma: proprioception σ. -> (m,). Cells whose object box is more than
    8 σ from every point skip the field lookup (their term is below −32 either way).
    """
    cells = np.asarray(cells, float).reshape(-1, 3)
    pts = np.asarray(points, float).reshape(-1, 3)
    out = np.zeros(len(cells))
    if len(pts) == 0 or len(cells) == 0:
        return out
    local = object_frame(cells, pts)  # (m, k, 3)
    lo, hi = sdf.origin, sdf.upper
    gap = np.maximum(np.maximum(lo - local, local - hi), 0.0)
    box_gap = np.sqrt((gap**2).sum(axis=2)).min(axis=1)
    near = box_gap < 8.0 * sigma
    d = np.full(len(cells), np.inf)
    if near.any():
        dist, _ = query(sdf, local[near].reshape(-1, 3))
        d[near] = np.abs(dist).reshape(int(near.sum()), len(pts)).min(axis=1)
    d = np.where(near, d, np.maximum(box_gap, 8.0 * sigma))
    return -0.5 * (d / float(sigma)) ** 2


# A sub-action ended without the contact the App. C simulation (rays against the mesh: it sees
# a 3 mm cup wall or a 1 cm handle that the deepest-point swept term barely feels) predicts
# there: the arm reached the WRT's end untouched where the simulation stops it on the object,
# or a finger closed without a sensed touch where the simulation's finger lands on it. Soft,
# not −inf: the world's path and the simulated one differ by the proprioception error and the
# grid's resolution. Chosen: 3 nats (e^−3 ≈ 0.05) per such sub-action.
MISSED_CONTACT_NATS = 3.0


def missed_contact_loglik(table, cells: np.ndarray, e, obs: Observation) -> np.ndarray:
    """−MISSED_CONTACT_NATS per sub-action of ``obs`` that saw no contact at the cells whose
    simulated τ(e) (``table``, the WRT's stored Ω, looked up at the nearest stored relative
    pose) has one there; 0 off the table (τ cannot reach the object there). cells: (m, 3) -> (m,).
    """
    cells = np.asarray(cells, float).reshape(-1, 3)
    out = np.zeros(len(cells))
    sensed_stages = {c.stage for c in obs.contacts}
    stages = [0] if obs.reached_end else []
    stages += [s for s in range(1, table.contact_point.shape[1]) if s not in sensed_stages]
    if not stages:
        return out
    rel = pose.rel(np.asarray(e, float), cells)  # e⁻¹·w
    w0 = pose.compose(np.asarray(table.e0, float), rel)  # the same relative pose about e0
    off = w0 - np.asarray(table.e0, float)
    off[:, 2] = pose.wrap_angle(off[:, 2])
    shape = np.asarray(table.grid.shape)
    idx = np.rint(off / np.asarray(table.grid.spacing) + (shape - 1) / 2.0).astype(int)
    inside = np.all((idx >= 0) & (idx < shape), axis=1)
    flat = np.ravel_multi_index(tuple(np.clip(idx, 0, shape - 1).T), tuple(shape))
    for s in stages:
        # the arm stops at any touch (App. C); a finger is expected where a sensor would feel it
        predicted = table.contact_point[:, 0] >= 0 if s == 0 else table.sensor[:, s] >= 0
        out -= MISSED_CONTACT_NATS * (np.asarray(predicted)[flat] & inside)
    return out


# A cell whose prior × contact evidence is this many nats below the best cannot matter after
# the swept path (which only lowers the likelihood) unless the path rules out every better
# cell; FOCUS_MARGIN checks that it did not. What is dropped weighs below e^−25 ≈ 1e-11 of
# the posterior's best cell each, under 3e-7 of it on a 24,025-cell grid.
FOCUS_NATS = 40.0
FOCUS_MARGIN = 25.0


# --- the sampled-trajectory swept path (§3.8.3 eq. before 3-5, §5.2.1) -----------------

# a swept point deeper than this in the object at w is a collision of the path with it: a
# finger that stops on a surface ends a hair inside it (the stop's own contact, not a crossing)
SWEPT_COLLISION = 0.001
# P_free below this is "the path crosses the object here": as −13.8 nats, like a deepest-point
# penetration of 5.3 σ_p, a ruled-out cell rather than an impossible one (the world's path and
# the planned one differ by more than the shifts modelled)
P_FREE_FLOOR = 1e-6


def sampled_swept_loglik(depth: np.ndarray, shape, spacing, sigma_p: float) -> np.ndarray:
    """Σ over sub-actions of log P_free(w) by the thesis's sampled trajectories (§3.8.3): the
    planned path shifted by s ~ N(0, σ_p²) in x and y misses the object at w with probability
    Σ_s N(s)·free(w − s), a Gaussian blur of the cells whose nominal path is free. Unlike the
    deepest point it sees a thin handle the path crosses: no small shift frees such a path.

    depth: (m, k) each stage's deepest penetration at every cell of a grid of ``shape``
    (nx, ny, nθ; C order) and cell sides ``spacing`` (3,). -> (m,)."""
    from scipy.ndimage import gaussian_filter

    m, k = depth.shape
    free = (depth <= SWEPT_COLLISION).astype(float).reshape(*tuple(shape), k)
    sig = (sigma_p / spacing[0], sigma_p / spacing[1], 0.0, 0.0)
    p_free = gaussian_filter(free, sig, mode="nearest", truncate=3.0)
    return np.log(np.maximum(p_free, P_FREE_FLOOR)).reshape(m, k).sum(axis=1)


def _blur_reach(shape, spacing, sigma_p: float) -> tuple[int, int]:
    """How many cells in x and y :func:`sampled_swept_loglik`'s blur reaches (3 σ_p)."""
    return tuple(int(np.ceil(3.0 * sigma_p / spacing[i])) for i in (0, 1))


def observation_loglik(sdf: SDF, hand: HandModel, cells: np.ndarray, obs: Observation,
                       swept: bool, stop_points: np.ndarray | None = None,
                       prior: np.ndarray | None = None, swept_path: str = "deepest",
                       grid: tuple | None = None) -> np.ndarray:
    """log P(o | w) up to a constant at each cell: contacts plus, if ``swept``, the swept path.

    cells: (m, 3) object poses in the world frame of ``obs``. The arm's move and each
    finger's closing are separate sub-actions (§3.8.3): each stage's contacts and swept
    points give their own terms, which add. Planning passes ``swept=False`` (contacts only,
    §3.8.3 last paragraph); tracking the real belief passes True. ``stop_points`` (k, 3), the
    hand's points at the stop pose, add :func:`stop_loglik` when the arm stopped early with
    no sensed contact of its own (an unsensed part of the hand hit the object). -> (m,).

    ``swept_path``: 'deepest', the thesis's N(d; 0, σ_p²) of the deepest penetration, or
    'sampled', :func:`sampled_swept_loglik` (then ``grid`` = (shape, spacing) of the cells,
    which must be a whole belief grid in C order).

    ``prior`` (m,), the probabilities this likelihood is about to weigh, focuses the swept
    path (the costly term) on the cells where prior·P(contacts) is within FOCUS_NATS of its
    best; the others get −inf (posterior weight below e^−FOCUS_MARGIN of the best, checked —
    if the swept path rules out too much, every cell is evaluated).
    """
    cells = np.asarray(cells, float).reshape(-1, 3)
    ll = np.zeros(len(cells))
    arm_sensed = any(c.stage == 0 for c in obs.contacts)
    if stop_points is not None and not obs.reached_end and not arm_sensed:
        ll += stop_loglik(sdf, cells, stop_points, float(hand.config.proprioception_sigma))
    if obs.contacts:
        pos = np.array([c.position for c in obs.contacts], float).reshape(-1, 3)
        nrm = np.array([c.normal for c in obs.contacts], float).reshape(-1, 3)
        ps, ns = contact_sigmas(hand, [c.sensor for c in obs.contacts])
        ll += contact_loglik(sdf, cells, pos, nrm, ps, ns, float(hand.config.proprioception_sigma))
    if swept and len(obs.swept):
        points = np.asarray(obs.swept, float).reshape(-1, 3)
        stage = np.asarray(obs.swept_stage, int).reshape(-1)
        if len(stage) != len(points):
            raise ValueError(f"observation has {len(points)} swept points but {len(stage)} swept_stage labels")
        sigma_p = float(hand.config.proprioception_sigma)
        if swept_path == "sampled":
            if grid is None or int(np.prod(grid[0])) != len(cells):
                raise ValueError("the sampled swept path needs the cells' whole grid (shape, spacing)")
            shape, spacing = tuple(int(n) for n in grid[0]), np.asarray(grid[1], float)
            reach = _blur_reach(shape, spacing, sigma_p)

        def swept_term(sel: np.ndarray) -> np.ndarray:  # sel: (m,) bool, the cells wanted
            if swept_path != "sampled":
                return (-0.5 * (stage_penetration_depth(sdf, cells[sel], points, stage)[1] / sigma_p) ** 2).sum(axis=1)
            from scipy.ndimage import maximum_filter

            # the blur at a wanted cell reads its neighbours' paths, out to 3 σ_p
            need = maximum_filter(sel.reshape(shape), size=(2 * reach[0] + 1, 2 * reach[1] + 1, 1),
                                  mode="constant").reshape(-1)
            labels, d = stage_penetration_depth(sdf, cells[need], points, stage)
            depth = np.zeros((len(cells), len(labels)))
            depth[need] = d
            return sampled_swept_loglik(depth, shape, spacing, sigma_p)[sel]

        every = np.ones(len(cells), bool)
        if prior is None:
            ll += swept_term(every)
            return ll
        with np.errstate(divide="ignore"):
            logp = np.log(np.asarray(prior, float).reshape(-1))
        score = logp + ll
        best = float(score.max())
        if not np.isfinite(best):  # nothing the prior allows: no focus to be had
            ll += swept_term(every)
            return ll
        focus = score >= best - FOCUS_NATS
        ll[focus] += swept_term(focus)
        # every other cell scores below best − FOCUS_NATS whatever its swept term, so it is
        # negligible unless the swept path brought the focus cells down near that level
        rest = ~focus
        if rest.any() and float((logp[focus] + ll[focus]).max()) < best - FOCUS_NATS + FOCUS_MARGIN:
            ll[rest] += swept_term(rest)
        else:
            ll[rest] = -np.inf
    return ll
