"""The planar world of ch. 2: rectangles on a table, a 2-DOF Cartesian hand, contact sensors (§2.1.2, §2.5.1).

A configuration is ``q = (cx, y, gap)``: the hand centre x, the finger bottoms' height, and the
gap between the inner faces (two fingers; 0 for one finger). Contacts are face contacts with an
overlap longer than ``EPS`` — touching only at a corner is no contact, as for a real pad.
Sensors per finger: tip, inside, outside (two fingers) or tip, left, right (one finger), plus
the workspace-limit flags −x, +x, +y.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import FiniteConfig

EPS = 1e-7
TABLE = (-10.0, -1.0, 10.0, 0.0)


@dataclass(frozen=True, eq=False)
class World:
    """obstacles: (m, 4) [x0, y0, x1, y1] (objects, then the table); n_objects: how many are objects."""

    obstacles: np.ndarray
    n_objects: int
    fingers: int
    finger_width: float
    finger_length: float
    open_gap: float
    x_limits: tuple[float, float]
    y_top: float

    @property
    def sensor_names(self) -> list[str]:
        per = ["tip", "in", "out"] if self.fingers == 2 else ["tip", "left", "right"]
        sides = ["L", "R"] if self.fingers == 2 else ["F"]
        # names are valid .pomdp identifiers
        return [f"{s}-{p}" for s in sides for p in per] + ["xneg", "xpos", "ypos"]

    @property
    def n_contact_bits(self) -> int:
        return 3 * self.fingers


def make_world(cfg: FiniteConfig, objects=None, finger_width=None, finger_length=None) -> World:
    """The world of a config (the evaluation passes other object rectangles and finger sizes)."""
    objs = np.asarray(cfg.objects if objects is None else objects, float).reshape(-1, 4)
    return World(np.vstack([objs, np.array(TABLE)]), len(objs), cfg.robot.fingers,
                 cfg.robot.finger_width if finger_width is None else finger_width,
                 cfg.robot.finger_length if finger_length is None else finger_length,
                 cfg.robot.open_gap, tuple(cfg.workspace.x), cfg.workspace.y_top)


def finger_boxes(w: World, q: np.ndarray) -> np.ndarray:
    """q: (n, 3) → (n, F, 4) finger rectangles [x0, y0, x1, y1] (left finger first)."""
    cx, y, g = q[:, 0], q[:, 1], q[:, 2]
    fw, L = w.finger_width, w.finger_length
    if w.fingers == 1:
        lo = (cx - fw / 2)[:, None]
    else:
        lo = np.stack([cx - g / 2 - fw, cx + g / 2], 1)
    y0 = np.broadcast_to(y[:, None], lo.shape)
    return np.stack([lo, y0, lo + fw, y0 + L], -1)


def _overlap(a0, a1, b0, b1):
    return np.minimum(a1, b1) - np.maximum(a0, b0)


def face_contacts(w: World, q: np.ndarray, upto: int | None = None) -> np.ndarray:
    """(n, F, 3) bool: [below the tip, against the left face, against the right face].

    ``upto`` limits the obstacles to the first ``upto`` (e.g. objects only, for the goal test).
    """
    f = finger_boxes(w, q)[:, :, None, :]  # (n, F, 1, 4)
    o = w.obstacles[:upto][None, None]     # (1, 1, m, 4)
    xo = _overlap(f[..., 0], f[..., 2], o[..., 0], o[..., 2]) > EPS
    yo = _overlap(f[..., 1], f[..., 3], o[..., 1], o[..., 3]) > EPS
    tip = (np.abs(f[..., 1] - o[..., 3]) < 1e-6) & xo
    left = (np.abs(f[..., 0] - o[..., 2]) < 1e-6) & yo
    right = (np.abs(f[..., 2] - o[..., 0]) < 1e-6) & yo
    return np.stack([tip.any(-1), left.any(-1), right.any(-1)], -1)


def contact_bits(w: World, q: np.ndarray) -> np.ndarray:
    """(n, 3F) bool sensor readings (noise-free): per finger tip, inside, outside (or tip, left, right)."""
    c = face_contacts(w, q)
    if w.fingers == 2:
        # left finger: inside = right face; right finger: inside = left face
        c = np.stack([c[:, 0, [0, 2, 1]], c[:, 1, [0, 1, 2]]], 1)
    return c.reshape(len(q), -1)


def limit_bits(w: World, q: np.ndarray) -> np.ndarray:
    """(n, 3) bool: at the −x, +x and +y workspace limits."""
    return np.stack([q[:, 0] <= w.x_limits[0] + 1e-6, q[:, 0] >= w.x_limits[1] - 1e-6,
                     q[:, 1] >= w.y_top - 1e-6], 1)


def observation_bits(w: World, q: np.ndarray) -> np.ndarray:
    return np.concatenate([contact_bits(w, q), limit_bits(w, q)], 1)


def encode(bits: np.ndarray) -> np.ndarray:
    """(n, k) bool → (n,) int codes (bit i ↦ 2^i)."""
    return (bits.astype(np.int64) << np.arange(bits.shape[1])).sum(1)


def code_name(w: World, code: int) -> str:
    on = [n for i, n in enumerate(w.sensor_names) if code >> i & 1]
    return "_".join(on) if on else "none"


def collides(w: World, q: np.ndarray) -> np.ndarray:
    """(n,) bool: a finger overlaps an obstacle's interior."""
    f = finger_boxes(w, q)[:, :, None, :]
    o = w.obstacles[None, None]
    xo = _overlap(f[..., 0], f[..., 2], o[..., 0], o[..., 2]) > 1e-6
    yo = _overlap(f[..., 1], f[..., 3], o[..., 1], o[..., 3]) > 1e-6
    return (xo & yo).any((1, 2))


def at_goal(w: World, q: np.ndarray, goal_kind: str, point=None, tol: float = 0.005) -> np.ndarray:
    """(n,) bool: the lift would succeed (§2.1.2 grasp; §2.4 finger in the step's corner)."""
    c = face_contacts(w, q, upto=w.n_objects)
    if goal_kind == "grasp":
        closed_on = c[:, 0, 2] & c[:, 1, 1]  # both inner faces on an object
        return closed_on
    f = finger_boxes(w, q)[:, 0]
    full = face_contacts(w, q)
    near = (np.abs(f[:, 2] - point[0]) < tol) & (np.abs(f[:, 1] - point[1]) < tol)
    return near & full[:, 0, 0] & full[:, 0, 2]
