"""Planar object poses (x, y, θ) on the table and the SE(3) helpers around them.

Poses are arrays ``(..., 3)`` so that a whole belief grid composes in one call. The frame of
an object at pose ``w`` is the world frame translated by ``(x, y, 0)`` and turned by ``θ``
about +z. ``rel(e, w) = e⁻¹·w`` is what an observation depends on (§3.8.1, Fig. 3-4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# §3.8.5: 1 cm of translation weighs as much as 0.1 rad of rotation.
RAD_PER_METRE = 10.0


def wrap_angle(theta: np.ndarray | float) -> np.ndarray:
    """Wrap angles to [-π, π)."""
    return (np.asarray(theta) + np.pi) % (2.0 * np.pi) - np.pi


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a·b for planar poses. a, b: (..., 3) broadcastable -> (..., 3)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = a[..., 0] + c * b[..., 0] - s * b[..., 1]
    y = a[..., 1] + s * b[..., 0] + c * b[..., 1]
    return np.stack([x, y, wrap_angle(a[..., 2] + b[..., 2])], axis=-1)


def inverse(a: np.ndarray) -> np.ndarray:
    """a⁻¹ for planar poses. a: (..., 3) -> (..., 3)."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = -(c * a[..., 0] + s * a[..., 1])
    y = -(-s * a[..., 0] + c * a[..., 1])
    return np.stack([x, y, wrap_angle(-a[..., 2])], axis=-1)


def rel(e: np.ndarray, w: np.ndarray) -> np.ndarray:
    """e⁻¹·w: the pose of w seen from e. (..., 3) -> (..., 3)."""
    return compose(inverse(e), w)


def distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Normalised Euclidean distance with 1 cm ≡ 0.1 rad (§3.8.5), in metres."""
    d = np.asarray(a, float) - np.asarray(b, float)
    dth = wrap_angle(d[..., 2]) / RAD_PER_METRE
    return np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2 + dth**2)


def matrix(p: np.ndarray) -> np.ndarray:
    """Homogeneous 4×4 transform(s) of planar pose(s). (..., 3) -> (..., 4, 4)."""
    p = np.asarray(p, dtype=float)
    c, s = np.cos(p[..., 2]), np.sin(p[..., 2])
    m = np.zeros(p.shape[:-1] + (4, 4))
    m[..., 0, 0], m[..., 0, 1], m[..., 1, 0], m[..., 1, 1] = c, -s, s, c
    m[..., 2, 2] = m[..., 3, 3] = 1.0
    m[..., 0, 3], m[..., 1, 3] = p[..., 0], p[..., 1]
    return m


def apply(p: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Transform 3-D points by planar pose(s). p: (..., 3), points: (..., 3) -> (..., 3)."""
    p = np.asarray(p, dtype=float)
    q = np.asarray(points, dtype=float)
    c, s = np.cos(p[..., 2]), np.sin(p[..., 2])
    x = p[..., 0] + c * q[..., 0] - s * q[..., 1]
    y = p[..., 1] + s * q[..., 0] + c * q[..., 1]
    return np.stack([x, y, np.broadcast_to(q[..., 2], x.shape)], axis=-1)


def rotate(p: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Rotate 3-D vectors by the θ of planar pose(s). (..., 3), (..., 3) -> (..., 3)."""
    p = np.asarray(p, dtype=float)
    v = np.asarray(vectors, dtype=float)
    c, s = np.cos(p[..., 2]), np.sin(p[..., 2])
    x = c * v[..., 0] - s * v[..., 1]
    y = s * v[..., 0] + c * v[..., 1]
    return np.stack([x, y, np.broadcast_to(v[..., 2], x.shape)], axis=-1)


@dataclass(frozen=True)
class Pose2:
    """An object pose on the table: x, y in metres, θ in radians."""

    x: float
    y: float
    theta: float

    @classmethod
    def of(cls, a) -> "Pose2":
        a = np.asarray(a, dtype=float).reshape(3)
        return cls(float(a[0]), float(a[1]), float(wrap_angle(a[2])))

    @classmethod
    def parse(cls, text: str) -> "Pose2":
        """Parse ``"x,y,θ"`` (metres, metres, radians)."""
        parts = [p for p in text.replace(" ", "").split(",") if p]
        if len(parts) != 3:
            raise ValueError(f"expected 'x,y,theta', got {text!r}")
        return cls.of([float(p) for p in parts])

    def array(self) -> np.ndarray:
        return np.array([self.x, self.y, self.theta])

    def __matmul__(self, other: "Pose2") -> "Pose2":
        return Pose2.of(compose(self.array(), other.array()))

    def inverse(self) -> "Pose2":
        return Pose2.of(inverse(self.array()))

    def as_list(self) -> list[float]:
        return [self.x, self.y, self.theta]


# --- SE(3) helpers for hand poses -------------------------------------------------------

def rpy_matrix(rpy) -> np.ndarray:
    """Rotation matrix of fixed-axis roll, pitch, yaw (URDF convention: R = Rz·Ry·Rx). (3,) -> (3, 3)."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_rpy(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`rpy_matrix`. (3, 3) -> (3,)."""
    sp = -R[2, 0]
    p = np.arcsin(np.clip(sp, -1.0, 1.0))
    if abs(sp) < 1 - 1e-9:
        r = np.arctan2(R[2, 1], R[2, 2])
        y = np.arctan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: put everything into yaw
        r = 0.0
        y = np.arctan2(-R[0, 1], R[1, 1])
    return np.array([r, p, y])


def se3(R: np.ndarray, t) -> np.ndarray:
    """4×4 from rotation (3, 3) and translation (3,)."""
    m = np.eye(4)
    m[:3, :3] = R
    m[:3, 3] = np.asarray(t, dtype=float)
    return m


def axis_angle(R: np.ndarray) -> tuple[np.ndarray, float]:
    """Axis (3,) and angle of a rotation matrix."""
    angle = float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))
    if angle < 1e-9:
        return np.array([0.0, 0.0, 1.0]), 0.0
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    n = np.linalg.norm(axis)
    if n < 1e-9:  # angle ≈ π: axis from the symmetric part
        w, v = np.linalg.eigh((R + np.eye(3)) / 2.0)
        axis = v[:, np.argmax(w)]
    else:
        axis = axis / n
    return axis, angle


def rodrigues(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix about a unit axis. (3,), float -> (3, 3)."""
    a = np.asarray(axis, dtype=float)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def frame_along(a, b) -> np.ndarray:
    """4×4 frame at the midpoint of segment a–b whose z axis points from a to b (a capsule's
    or cylinder's own frame). a, b: (3,) -> (4, 4)."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    z = b - a
    n = np.linalg.norm(z)
    z = z / n if n > 1e-12 else np.array([0.0, 0.0, 1.0])
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return se3(np.stack([x, np.cross(z, x), z], axis=1), 0.5 * (a + b))
