"""WRTs built from geometry (§3.10.4): a grasp across a face pair, a grasp the user names, a
sweep across the region. Waypoints are palm poses in the object frame (``core/object_config``).

A grasp WRT has three waypoints: a start high above (its height is chosen by the caller so
that the hand starts clear of the object anywhere in the 95 % region, App. B.1.1), a point
from which the opened hand moves straight in along the approach with its fingertips 2 cm
short of the part, and the palm at its stand-off from the part (:mod:`..geometry.grasp_frame`);
there the fingers close. Whether they close on the intended faces is then simulated
(:func:`lands_on_faces`).
"""

from __future__ import annotations

import numpy as np

from ..core.object_config import GridSpec, Waypoint, WRTConfig
from ..core.pose import matrix_rpy, rodrigues
from ..geometry.face_pairs import GraspSite
from ..geometry.grasp_frame import Opening, opening, palm_rotation
from ..geometry.hand import HandModel
from ..geometry.sweep import ObjectScene
from .omega import OmegaTable, compute_omega

TIP_SHORT = 0.02  # m: the fingertips stop short of the part by this before the last move in
MIN_MOVE = 0.05  # m: the last move in is at least this long
LAND_ANGLE = np.radians(35.0)  # a finger lands on a face when its contact normal is this close
SWEEP_PITCH_RPY = (2.3562, 0.0, 0.0)  # palm leading, pitched 45° down, moving along -y (configs: box)
F3 = 2  # index of the thumb F3 in configs/hand.yaml (F1, F2 close against it)
F12_OFFSET = 0.025  # m: F1 and F2 sit this far either side of the palm's y axis (configs/hand.yaml)


def waypoint_matrix(w: Waypoint) -> np.ndarray:
    """The palm pose (4, 4) of one waypoint."""
    from ..core.pose import rpy_matrix, se3

    return se3(rpy_matrix(w.rpy), w.xyz)


def _waypoint(T: np.ndarray) -> Waypoint:
    return Waypoint(xyz=tuple(round(float(v), 4) for v in T[:3, 3]),
                    rpy=tuple(round(float(v), 4) for v in matrix_rpy(T[:3, :3])))


def near_surface(scene: ObjectScene, point: np.ndarray, approach: np.ndarray, across: np.ndarray,
                 half_width: float, reach: float = 0.5) -> np.ndarray | None:
    """Where the part between the fingers first meets a hand coming along ``approach`` (3,)
    towards ``point`` (3,): lines along the approach through the chord ``point ± half_width ·
    across`` (3,) and beside it where F1 and F2 close, the earliest hit, on the line through
    the point. -> (3,), or None if every line misses within ``reach`` m of the point (a hollow
    part's inside is never what the hand meets first: its rim is)."""
    a = np.asarray(approach, float) / np.linalg.norm(approach)
    y = np.asarray(across, float) / np.linalg.norm(across)
    x = np.cross(y, a)
    s, t = np.meshgrid(np.linspace(-half_width, half_width, 5), np.array([-F12_OFFSET, 0.0, F12_OFFSET]))
    o = np.asarray(point, float) - reach * a + s.reshape(-1, 1) * y + t.reshape(-1, 1) * x
    tri, dist = scene.cast(o, np.broadcast_to(a, o.shape), np.full(len(o), 2 * reach))
    if not (tri >= 0).any():
        return None
    return np.asarray(point, float) + (float(dist[tri >= 0].min()) - reach) * a


def grasp_poses(scene: ObjectScene, centre: np.ndarray, approach: np.ndarray, thumb: np.ndarray,
                op: Opening, width: float, move: float | None = None) -> np.ndarray | None:
    """Palm poses (2, 4, 4) — the move-in point and the grasp — for closing across the part at
    ``centre`` coming along ``approach`` with F3 towards ``thumb``; None if the approach line
    through the centre misses the object. The move in is ``move`` m long (default: from the
    fingertips TIP_SHORT before the part; shorter ones come down with the part between the
    opened fingers, which a far reach across the table may need)."""
    a = np.asarray(approach, float) / np.linalg.norm(approach)
    s = near_surface(scene, centre, a, thumb, 0.5 * width)
    if s is None:
        return None
    R = palm_rotation(a, thumb)
    final = s - op.entry * a
    if move is None:
        move = max(op.reach + TIP_SHORT, MIN_MOVE)  # the tips end TIP_SHORT before the near surface
    out = np.tile(np.eye(4), (2, 1, 1))
    out[:, :3, :3] = R
    out[0, :3, 3], out[1, :3, 3] = final - move * a, final
    return out


def with_start(poses: np.ndarray, height: float) -> np.ndarray:
    """``poses`` (n, 4, 4) with a start ``height`` m straight above the first. -> (n + 1, 4, 4)."""
    start = poses[0].copy()
    start[2, 3] += height
    return np.concatenate([start[None], poses])


def wrt_from_poses(name: str, kind: str, poses: np.ndarray, open_angle: float, close: bool = True) -> WRTConfig:
    """A WRT through palm poses (n, 4, 4), object frame, rounded to 0.1 mm / 0.1 mrad."""
    return WRTConfig(name=name, kind=kind, waypoints=[_waypoint(T) for T in poses], spread=0.0, close=close,
                     open_angle=open_angle)


def turned(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """``v`` (3,) turned by ``angle`` about the unit ``axis`` (3,)."""
    return rodrigues(np.asarray(axis, float), angle) @ np.asarray(v, float)


def site_grasp(scene: ObjectScene, hand: HandModel, site: GraspSite, approach: np.ndarray, thumb_sign: float,
               yaw: float = 0.0, move: float | None = None) -> tuple[np.ndarray, Opening] | None:
    """The move-in and grasp poses (2, 4, 4) and the opening for a face-pair site, F3 on face a
    (``thumb_sign`` +1) or face b (-1), the hand turned ``yaw`` about the approach from closing
    straight across (turned, F3 and F1/F2 land apart along the part: the thesis's drill grasps
    spread their tips along the motor so that their offsets tell θ); None when the hand cannot
    span the slanted chord (width / cos yaw) or the line misses."""
    width = site.width / np.cos(yaw)
    op = opening(hand, width)
    if op is None:
        return None
    a = np.asarray(approach, float) / np.linalg.norm(approach)
    poses = grasp_poses(scene, site.centre, a, turned(thumb_sign * site.axis, a, yaw), op, width, move)
    return None if poses is None else (poses, op)


def nominal_table(scene: ObjectScene, hand: HandModel, wrt: WRTConfig) -> OmegaTable:
    """The WRT simulated once with the object exactly at its estimate (one cell)."""
    one = GridSpec(shape=(1, 1, 1), spacing=(0.01, 0.01, 0.01))
    return compute_omega(scene, hand, wrt, (0.0, 0.0, 0.0), one)


def lands_on_faces(table: OmegaTable, thumb: np.ndarray) -> bool:
    """At the nominal cell, did the arm reach the end untouched and the closing fingers land
    with sensed contacts on the two faces — F3 on the face whose outward normal is ``thumb``
    (3,), F1 or F2 on the opposite one?"""
    if int(table.contact_point[0, 0]) >= 0:
        return False
    cos = np.cos(LAND_ANGLE)
    t = np.asarray(thumb, float) / np.linalg.norm(thumb)
    nrm, point, sensor = table.contact_nrm[0], table.contact_point[0], table.sensor[0]

    def on(finger: int, direction: np.ndarray) -> bool:
        s = 1 + finger
        return bool(point[s] >= 0 and sensor[s] >= 0 and float(nrm[s] @ direction) >= cos)

    others = [k for k in range(table.finger_angle.shape[1]) if k != F3]
    return on(F3, t) and any(on(k, -t) for k in others)


def width_across(scene: ObjectScene, point: np.ndarray, direction: np.ndarray, reach: float = 0.3) -> float | None:
    """The object's chord (m) along ``direction`` through ``point``: the distance between the
    first surfaces met coming from either side, None if either ray misses."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    p = np.asarray(point, float)
    o = np.stack([p - reach * d, p + reach * d])
    tri, t = scene.cast(o, np.stack([d, -d]), np.full(2, reach))
    if (tri < 0).any():
        return None
    return float(2 * reach - t[0] - t[1])


def point_grasp(scene: ObjectScene, hand: HandModel, point: np.ndarray, approach: np.ndarray,
                move: float | None = None, steps: int = 36) -> tuple[np.ndarray, Opening, np.ndarray, float] | None:
    """A grasp of the part around ``point`` (3,) coming along ``approach`` (3,): F3 and F1/F2
    close across the narrowest chord through the point perpendicular to the approach (searched
    every 180/``steps`` degrees). -> (move-in and grasp poses (2, 4, 4), opening, the thumb
    direction (3,), the width (m)), or None if no chord through the point fits the hand."""
    a = np.asarray(approach, float) / np.linalg.norm(approach)
    u = np.cross(a, [0.0, 0.0, 1.0]) if abs(a[2]) < 0.9 else np.cross(a, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    best = None
    for ang in np.arange(steps) * np.pi / steps:
        d = np.cos(ang) * u + np.sin(ang) * v
        w = width_across(scene, point, d)
        if w is not None and w > 0.005 and (best is None or w < best[0]):
            best = (w, d)
    if best is None:
        return None
    w, d = best
    op = opening(hand, w)
    if op is None:
        return None
    poses = grasp_poses(scene, np.asarray(point, float), a, d, op, w, move)
    return None if poses is None else (poses, op, d, w)


def sweep_poses(height: float, half_span: float, x: float = 0.0, direction: float = -1.0) -> np.ndarray:
    """A sweep along y at ``height`` m (palm leading, pitched 45° down, fingers closed) from
    ``-direction·half_span`` to ``direction·half_span`` through x. -> (2, 4, 4) (the caller adds
    the start above the first)."""
    from ..core.pose import rpy_matrix, se3

    r, p, yaw = SWEEP_PITCH_RPY
    R = rpy_matrix((r, p, yaw)) if direction < 0 else rpy_matrix((r, p, yaw + np.pi))
    y0 = -direction * half_span
    return np.stack([se3(R, (x, y0, height)), se3(R, (x, -y0, height))])
