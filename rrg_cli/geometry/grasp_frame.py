"""Where the open BarrettHand must be to close across a part of given width (palm frame,
``configs/hand.yaml``: +z out of the palm, F3 on +y closing towards -y, F1 and F2 on -y).

A part of width ``w`` between two faces whose normals are ±palm-y enters the open hand along
+z. It may come up to the palm only as far as no finger point lies within ``w/2 + clearance``
of the hand's centre plane y = 0 (the opened fingers must pass outside the faces): that is its
*entry*, the palm's stand-off from the part. The fingers then reach ``tip - entry`` past the
near surface of the part, which must be enough to close onto its faces. Opening the fingers
wider (a more negative ``open_angle``, App. C) lets a wider part in, with the fingertips less
far out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .hand import HandModel, hand_points

# Finger angles a suggested grasp may move with (rad; the least opened that fits is used).
OPEN_ANGLES = (-0.3, -0.5, -0.8, -1.0)
CLEARANCE = 0.01  # m between an opened finger and the face it will close onto
ENTRY_GAP = 0.01  # m: the palm stops this far short of where the part would meet the hand
MIN_REACH = 0.04  # m the fingertips must reach past the part's near surface to hold it


@dataclass(frozen=True)
class Opening:
    """How the hand opens for one width: the finger angle, the palm stand-off from the part's
    near surface (m) and how far past that surface the fingertips reach (m)."""

    open_angle: float
    entry: float
    reach: float


def opening(hand: HandModel, width: float, clearance: float = CLEARANCE) -> Opening | None:
    """The least-opened :data:`OPEN_ANGLES` that lets a part of ``width`` (m) in with the
    fingertips :data:`MIN_REACH` beyond its near surface, or None if none does."""
    fingers = hand.point_finger >= 0
    for angle in OPEN_ANGLES:
        pts = hand_points(hand, 0.0, np.full(hand.n_fingers, angle))[fingers]
        tip = float(pts[:, 2].max())
        inside = np.abs(pts[:, 1]) < 0.5 * width + clearance
        entry = (float(pts[inside, 2].max()) if inside.any() else 0.0) + ENTRY_GAP
        if tip - entry >= MIN_REACH:
            return Opening(angle, entry, tip - entry)
    return None


def max_width(hand: HandModel, step: float = 0.005) -> float:
    """The widest part (m, to ``step``) some opening of the hand can close across."""
    w = step
    while opening(hand, w + step) is not None:
        w += step
    return w


def approach_directions(axis: np.ndarray, angles) -> np.ndarray:
    """Unit approach directions perpendicular to the closing ``axis`` (3,): angle 0 comes down
    from above (against the part of +z perpendicular to the axis), ±π/2 come in horizontally.
    angles (k,) rad -> (k, 3)."""
    n = np.asarray(axis, float) / np.linalg.norm(axis)
    up = np.array([0.0, 0.0, 1.0]) - n[2] * n
    up = up / np.linalg.norm(up) if np.linalg.norm(up) > 1e-6 else np.array([1.0, 0.0, 0.0])
    side = np.cross(n, up)
    a = np.asarray(angles, float)[:, None]
    return -np.cos(a) * up + np.sin(a) * side


def palm_rotation(approach: np.ndarray, thumb: np.ndarray) -> np.ndarray:
    """Palm orientation (3, 3) with +z along ``approach`` and +y (towards F3) along ``thumb``
    made perpendicular to it."""
    z = np.asarray(approach, float) / np.linalg.norm(approach)
    y = np.asarray(thumb, float) - np.dot(thumb, z) * z
    y /= np.linalg.norm(y)
    return np.column_stack([np.cross(y, z), y, z])
