"""Geometric WRT simulation (App. C), vectorised over many relative object poses.

The hand is its labelled point set (:mod:`rrg_cli.geometry.hand`). A WRT is broken into
rotations about the palm centre, translations, and finger closings (Fig. C-2). Every motion
is cut into straight chords, and each hand point's chord is a ray cast with embree against
the object placed at every relative pose ``r = e⁻¹·w`` (§3.8.1: the observation depends only
on r, so one simulation of τ(e₀) over the grid gives all of Ω). The arm stops at the first
contact, sensed or not; then each finger closes until it touches or reaches its limit.

Everything is expressed in the frame of the estimate e (the object frame at e): a cell with
relative pose r holds the object at r, and a point p of that object frame sits at
``pose.apply(r, p)`` in the e-frame.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import trimesh
from embreex import rtcore_scene
from embreex.mesh_construction import TriangleMesh

from ..core.pose import axis_angle, rodrigues, rpy_matrix, se3
from .hand import HandModel, finger_points, hand_points

# Part of every Ω cache key: bump it whenever a change here changes what simulate() returns.
SIMULATION_VERSION = 1
ROTATION_STEP = 0.15  # rad per chord when the palm turns (points ≤ 0.2 m out: ≤ 0.6 mm sagitta)
FINGER_STEP = 0.15  # rad per chord while a finger closes (tip sagitta ≈ 0.4 mm)


class ObjectScene:
    """An embree scene of one mesh in its object frame, with face normals and bounds."""

    def __init__(self, mesh: trimesh.Trimesh):
        self.mesh = mesh
        # grown a little so that grazing chords (exactly on a face plane) still reach embree
        self.lo = (mesh.bounds[0] - 1e-4).astype(np.float32)
        self.hi = (mesh.bounds[1] + 1e-4).astype(np.float32)
        self.face_normals = np.asarray(mesh.face_normals, dtype=np.float32)
        self._scene = rtcore_scene.EmbreeScene()
        TriangleMesh(
            scene=self._scene,
            vertices=np.ascontiguousarray(mesh.vertices, dtype=np.float32),
            indices=np.ascontiguousarray(mesh.faces, dtype=np.int32),
        )
        self.rays_cast = 0
        self.ray_seconds = 0.0
        self.record: list | None = None  # set to [] to keep every batch (for the bench)

    def cast(self, origins: np.ndarray, dirs: np.ndarray, lengths: np.ndarray):
        """First hits of rays. origins, dirs (unit): (k, 3) float32; lengths: (k,) -> (tri (k,), t (k,))."""
        if len(origins) == 0:
            return np.zeros(0, np.int32), np.zeros(0, np.float32)
        o = np.ascontiguousarray(origins, dtype=np.float32)
        d = np.ascontiguousarray(dirs, dtype=np.float32)
        L = np.ascontiguousarray(lengths, dtype=np.float32)
        if self.record is not None:
            self.record.append((o, d, L))
        t0 = time.perf_counter()
        out = self._scene.run(o, d, dists=L.copy(), output=1)
        self.ray_seconds += time.perf_counter() - t0
        self.rays_cast += len(o)
        return out["primID"], out["tfar"]

    def replay_seconds(self) -> float:
        """Time embree alone takes to cast every recorded batch again."""
        t0 = time.perf_counter()
        for o, d, L in self.record or []:
            self._scene.run(o, d, dists=L.copy(), output=1)
        return time.perf_counter() - t0


@dataclass(frozen=True)
class Chord:
    """One straight piece of palm motion: palm poses (4, 4) at its start and end, e-frame."""

    start: np.ndarray
    end: np.ndarray
    segment: int  # which waypoint-to-waypoint segment it belongs to
    rotation: bool


def waypoint_matrices(waypoints) -> np.ndarray:
    """Palm poses of WRT waypoints (objects with ``xyz``/``rpy``) in the object frame -> (n, 4, 4)."""
    return np.stack([se3(rpy_matrix(w.rpy), w.xyz) for w in waypoints])


def arm_chords(poses: np.ndarray) -> list[Chord]:
    """Split a waypoint sequence into rotate-then-translate chords (App. C, Fig. C-2)."""
    chords: list[Chord] = []
    for i in range(1, len(poses)):
        a, b = poses[i - 1], poses[i]
        axis, angle = axis_angle(a[:3, :3].T @ b[:3, :3])
        n_rot = int(np.ceil(angle / ROTATION_STEP)) if angle > 1e-6 else 0
        prev = a
        for j in range(1, n_rot + 1):
            R = a[:3, :3] @ rodrigues(axis, angle * j / n_rot)
            cur = se3(R, a[:3, 3])
            chords.append(Chord(prev, cur, i - 1, True))
            prev = cur
        end = se3(b[:3, :3], b[:3, 3])
        if np.linalg.norm(b[:3, 3] - a[:3, 3]) > 1e-9:
            chords.append(Chord(prev, end, i - 1, False))
    return chords


# Points travel as struct-of-arrays: a tuple (x, y, z) of (m, k) float32 arrays, so that every
# transform and bounding-box test is a handful of contiguous elementwise passes.

def _to_cells(cells: np.ndarray, pts: np.ndarray):
    """e-frame points into each cell's object frame. cells (m, 3), pts (k, 3) -> (x, y, z) (m, k)."""
    c = np.cos(cells[:, 2]).astype(np.float32)[:, None]
    s = np.sin(cells[:, 2]).astype(np.float32)[:, None]
    pts = np.asarray(pts, np.float32)
    dx = pts[None, :, 0] - cells[:, 0, None].astype(np.float32)
    dy = pts[None, :, 1] - cells[:, 1, None].astype(np.float32)
    z = np.broadcast_to(pts[None, :, 2], dx.shape)
    return c * dx + s * dy, c * dy - s * dx, z


def _vec_to_cells(cells: np.ndarray, vec: np.ndarray):
    """Rotate e-frame vectors (k, 3) into each cell's object frame. -> (x, y, z) (m, k)."""
    c = np.cos(cells[:, 2]).astype(np.float32)[:, None]
    s = np.sin(cells[:, 2]).astype(np.float32)[:, None]
    v = np.asarray(vec, np.float32)
    vx, vy = v[None, :, 0], v[None, :, 1]
    z = np.broadcast_to(v[None, :, 2], (len(cells), len(v)))
    return c * vx + s * vy, c * vy - s * vx, z


def _framed(R: np.ndarray, T: np.ndarray | None, pts: np.ndarray):
    """Points (k, 3) through per-cell frames R (m, 3, 3), T (m, 3) (None: vectors). -> (x, y, z) (m, k)."""
    out = []
    for ax in range(3):
        v = R[:, ax, 0, None] * pts[None, :, 0] + R[:, ax, 1, None] * pts[None, :, 1] + R[:, ax, 2, None] * pts[None, :, 2]
        out.append(v if T is None else v + T[:, ax, None])
    return tuple(out)


def _from_cells(cells: np.ndarray, pts: np.ndarray, vectors: bool = False):
    """Object-frame points (or vectors) of each cell back into the e-frame. (m, 3), (m, 3)."""
    c, s = np.cos(cells[:, 2]), np.sin(cells[:, 2])
    out = np.empty_like(pts, dtype=np.float64)
    out[:, 0] = c * pts[:, 0] - s * pts[:, 1] + (0 if vectors else cells[:, 0])
    out[:, 1] = s * pts[:, 0] + c * pts[:, 1] + (0 if vectors else cells[:, 1])
    out[:, 2] = pts[:, 2]
    return out


def _near_box(cells, centre_a, centre_b, radius, lo, hi):
    """Cells where a sphere of ``radius`` swept from centre_a to centre_b (e-frame, (3,)) can
    touch the object's bounding box. -> (m,) bool. Conservative: tests the segment's bounding
    box in each cell's frame against the object box grown by the radius."""
    pa = _to_cells(cells, centre_a[None, :])
    pb = _to_cells(cells, centre_b[None, :])
    ok = np.ones(len(cells), bool)
    for ax in range(3):
        ok &= (np.maximum(pa[ax][:, 0], pb[ax][:, 0]) + radius >= lo[ax])
        ok &= (np.minimum(pa[ax][:, 0], pb[ax][:, 0]) - radius <= hi[ax])
    return ok


@dataclass(frozen=True)
class Hits:
    """The first hit of each cell that was hit: rows into the cast cells, and per row the
    hand point, the fraction t along the chord, the object-frame position and normal."""

    rows: np.ndarray
    point: np.ndarray
    t: np.ndarray
    pos: np.ndarray
    nrm: np.ndarray


def _cast(scene: ObjectScene, o, d) -> Hits:
    """Cast chords given in the cells' object frames: starts ``o`` and displacements ``d``,
    each (x, y, z) of (m, k). Only chords whose bounding box meets the object's go to embree;
    then each cell keeps its earliest hit."""
    m, k = o[0].shape
    lo, hi = scene.lo, scene.hi
    maybe = None
    for ax in range(3):
        a, b = o[ax], o[ax] + d[ax]
        cond = (np.maximum(a, b) >= lo[ax]) & (np.minimum(a, b) <= hi[ax])
        maybe = cond if maybe is None else maybe & cond
    idx = np.flatnonzero(maybe)
    empty = Hits(np.zeros(0, int), np.zeros(0, int), np.zeros(0, np.float32), np.zeros((0, 3)), np.zeros((0, 3)))
    if not len(idx):
        return empty
    O = np.stack([c.reshape(-1)[idx] for c in o], axis=1)
    D = np.stack([c.reshape(-1)[idx] for c in d], axis=1)
    L = np.sqrt(np.einsum("ij,ij->i", D, D))
    moving = L > 1e-7
    if not moving.all():
        idx, O, D, L = idx[moving], O[moving], D[moving], L[moving]
    tri, dist = scene.cast(O, D / L[:, None], L)
    hit = tri >= 0
    if not hit.any():
        return empty
    idx, tri, t, O, D = idx[hit], tri[hit], dist[hit] / L[hit], O[hit], D[hit]
    rows, point = idx // k, idx % k
    order = np.lexsort((t, rows))
    first = order[np.unique(rows[order], return_index=True)[1]]
    nrm = scene.face_normals[tri[first]].copy()
    # a scan's faces may point either way: the contact normal faces back along the motion
    flip = np.einsum("ij,ij->i", nrm, D[first]) > 0
    nrm[flip] *= -1
    pos = O[first] + t[first, None] * D[first]
    return Hits(rows[first], point[first], t[first], pos, nrm)


def _interp_pose(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Palm poses a fraction t (m,) along the chord a→b (position lerp, rotation slerp). -> (m, 4, 4)."""
    axis, angle = axis_angle(a[:3, :3].T @ b[:3, :3])
    out = np.tile(np.eye(4), (len(t), 1, 1))
    out[:, :3, 3] = a[:3, 3] + t[:, None] * (b[:3, 3] - a[:3, 3])
    if angle < 1e-9:
        out[:, :3, :3] = a[:3, :3]
    else:  # Rodrigues for every fraction at once
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        th = angle * np.asarray(t, float)[:, None, None]
        turn = np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * (K @ K)
        out[:, :3, :3] = a[:3, :3] @ turn
    return out


@dataclass
class SweepResult:
    """Per cell, what τ(e) does to the object at relative pose r (all in the e-frame).

    Stage 0 is the arm's guarded move; stage 1 + k is finger k closing.
    contact_point: (m, 1 + f) int, index of the touching hand point (-1: no contact);
    contact_pos, contact_nrm: (m, 1 + f, 3) position and outward object normal;
    stop_pose: (m, 4, 4) palm pose where the arm stopped; stop_chord: (m,) int (-1: reached
    the end); finger_angle: (m, f).
    """

    cells: np.ndarray
    stop_pose: np.ndarray
    stop_chord: np.ndarray
    contact_point: np.ndarray
    contact_pos: np.ndarray
    contact_nrm: np.ndarray
    finger_angle: np.ndarray
    stats: dict = field(default_factory=dict)

    @property
    def reached_end(self) -> np.ndarray:
        return self.stop_chord < 0


def simulate(
    scene: ObjectScene,
    hand: HandModel,
    waypoints: np.ndarray,
    spread: float,
    close: bool,
    open_angle: float,
    cells: np.ndarray,
) -> SweepResult:
    """Simulate one WRT, given as palm poses ``waypoints`` (n, 4, 4) in the e-frame, against
    the object at every relative pose in ``cells`` (m, 3)."""
    t_start = time.perf_counter()
    cells = np.asarray(cells, dtype=np.float64)
    m, F = len(cells), hand.n_fingers
    opened = np.full(F, open_angle)
    local = hand_points(hand, spread, opened)  # (n, 3) palm frame
    reach = float(np.max(np.linalg.norm(local, axis=1))) + 1e-3
    point_finger = hand.point_finger

    stop_chord = np.full(m, -1, np.int32)
    contact_point = np.full((m, 1 + F), -1, np.int16)
    contact_pos = np.zeros((m, 1 + F, 3), np.float32)
    contact_nrm = np.zeros((m, 1 + F, 3), np.float32)
    stop_pose = np.broadcast_to(waypoints[-1], (m, 4, 4)).copy()
    active = np.ones(m, bool)

    chords = arm_chords(waypoints)
    # each link's points move as one small rigid group: test the groups, not the whole hand,
    # against each cell's object box, and transform only the points that can reach it
    groups = [np.flatnonzero((point_finger == f) & (hand.point_link == link))
              for f in range(-1, F) for link in range(3)]
    groups = [g for g in groups if len(g)]
    for ci, ch in enumerate(chords):
        idx = np.flatnonzero(active)
        if not len(idx):
            break
        near = _near_box(cells[idx], ch.start[:3, 3], ch.end[:3, 3], reach, scene.lo, scene.hi)
        idx = idx[near]
        if not len(idx):
            continue
        pa = local @ ch.start[:3, :3].T + ch.start[:3, 3]
        pb = local @ ch.end[:3, :3].T + ch.end[:3, 3]
        found = []
        for g in groups:
            ca, cb = pa[g].mean(axis=0), pb[g].mean(axis=0)
            radius = float(max(np.linalg.norm(pa[g] - ca, axis=1).max(), np.linalg.norm(pb[g] - cb, axis=1).max())) + 1e-3
            sub = idx[_near_box(cells[idx], ca, cb, radius, scene.lo, scene.hi)]
            if not len(sub):
                continue
            h = _cast(scene, _to_cells(cells[sub], pa[g]), _vec_to_cells(cells[sub], pb[g] - pa[g]))
            if len(h.rows):
                found.append((sub[h.rows], g[h.point], h.t, h.pos, h.nrm))
        if not found:
            continue
        cell_of, point, t, pos, nrm = (np.concatenate(a) for a in zip(*found))
        order = np.lexsort((t, cell_of))  # each cell's earliest hit over all groups
        first = order[np.unique(cell_of[order], return_index=True)[1]]
        hit = cell_of[first]
        active[hit] = False
        stop_chord[hit] = ci
        contact_point[hit, 0] = point[first]
        contact_pos[hit, 0] = _from_cells(cells[hit], pos[first])
        contact_nrm[hit, 0] = _from_cells(cells[hit], nrm[first], vectors=True)
        stop_pose[hit] = _interp_pose(ch.start, ch.end, t[first].astype(np.float64))

    finger_angle = np.tile(opened, (m, 1)).astype(np.float32)
    if close:
        _close_fingers(scene, hand, spread, open_angle, cells, stop_pose, contact_point,
                       contact_pos, contact_nrm, finger_angle, point_finger)
    return SweepResult(
        cells=cells,
        stop_pose=stop_pose.astype(np.float32),
        stop_chord=stop_chord,
        contact_point=contact_point,
        contact_pos=contact_pos,
        contact_nrm=contact_nrm,
        finger_angle=finger_angle,
        stats={"seconds": time.perf_counter() - t_start, "chords": len(chords)},
    )


def _cell_frames(cells: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Palm poses (m, 4, 4) in the e-frame seen from each cell's object frame: T(r)⁻¹·P. -> (m, 4, 4) f32."""
    c, s = np.cos(cells[:, 2]), np.sin(cells[:, 2])
    inv = np.zeros((len(cells), 4, 4))
    inv[:, 0, 0], inv[:, 0, 1], inv[:, 1, 0], inv[:, 1, 1] = c, s, -s, c
    inv[:, 2, 2] = inv[:, 3, 3] = 1.0
    inv[:, 0, 3] = -(c * cells[:, 0] + s * cells[:, 1])
    inv[:, 1, 3] = -(-s * cells[:, 0] + c * cells[:, 1])
    return (inv @ poses).astype(np.float32)


def _close_fingers(scene, hand, spread, open_angle, cells, stop_pose, contact_point,
                   contact_pos, contact_nrm, finger_angle, point_finger):
    """Close each finger from ``open_angle`` in chords until it touches (§3.8.3: each finger is
    its own sub-action, with the palm held at the stop pose)."""
    q_max = hand.config.links.max_angle
    n_steps = max(1, int(np.ceil((q_max - open_angle) / FINGER_STEP)))
    qs = np.linspace(open_angle, q_max, n_steps + 1)
    frames = _cell_frames(cells, stop_pose)  # palm in each cell's object frame
    R, T = frames[:, :3, :3], frames[:, :3, 3]
    for k in range(hand.n_fingers):
        local = finger_points(hand, k, spread, qs).astype(np.float32)  # (steps + 1, p, 3)
        first_index = np.flatnonzero(point_finger == k)[0]
        # a finger that made the arm's first contact is already pressed against the object
        live = (contact_point[:, 0] < 0) | (point_finger[np.maximum(contact_point[:, 0], 0)] != k)
        finger_angle[live, k] = q_max
        # per closing chord and link, a sphere around the link's points, placed in every cell
        # at once: only the links that can reach a cell's object box are transformed
        link_of = np.array([spec.link for spec in hand.finger_specs[k]])
        links = [np.flatnonzero(link_of == lk) for lk in np.unique(link_of)]
        near_all = []
        for g in links:
            both = np.concatenate([local[:-1, g], local[1:, g]], axis=1)  # (steps, 2|g|, 3)
            centres = both.mean(axis=1)
            radii = np.max(np.linalg.norm(both - centres[:, None], axis=2), axis=1) + 1e-3
            cc = R @ centres.T.astype(np.float32) + T[:, :, None]  # (m, 3, steps)
            ok = np.ones(cc[:, 0].shape, bool)
            for ax in range(3):
                ok &= (cc[:, ax] + radii >= scene.lo[ax]) & (cc[:, ax] - radii <= scene.hi[ax])
            near_all.append(ok)
        for j in range(n_steps):
            found = []
            for g, ok in zip(links, near_all):
                near = np.flatnonzero(live & ok[:, j])
                if not len(near):
                    continue
                a, b = local[j, g], local[j + 1, g]
                h = _cast(scene, _framed(R[near], T[near], a), _framed(R[near], None, b - a))
                if len(h.rows):
                    found.append((near[h.rows], g[h.point], h.t, h.pos, h.nrm))
            if not found:
                continue
            cell_of, point, t, pos, nrm = (np.concatenate(x) for x in zip(*found))
            order = np.lexsort((t, cell_of))
            first = order[np.unique(cell_of[order], return_index=True)[1]]
            hit = cell_of[first]
            finger_angle[hit, k] = qs[j] + t[first] * (qs[j + 1] - qs[j])
            contact_point[hit, 1 + k] = first_index + point[first]
            contact_pos[hit, 1 + k] = _from_cells(cells[hit], pos[first])
            contact_nrm[hit, 1 + k] = _from_cells(cells[hit], nrm[first], vectors=True)
            live[hit] = False
