"""The swept path a backend reports: hand points along the palm poses the hand went through.

§3.8.3 case 1 scores the free space the hand passed through, so the points must be dense
enough that no hand point jumps more than ~1 cm between samples (an object thinner than the
gap could otherwise sit between two samples unnoticed).
"""

from __future__ import annotations

import numpy as np

from ..geometry.hand import HandModel, finger_points
from ..robot.trajectory import interpolate_poses

SWEPT_STEP = 0.01  # m, largest move of any hand point between two swept samples


def densify_poses(local: np.ndarray, poses: np.ndarray, step: float = SWEPT_STEP) -> np.ndarray:
    """Palm poses (n, 4, 4) with poses inserted so that no point of ``local`` (p, 3, palm frame)
    moves more than ``step`` between neighbours (rotation by slerp, position linearly). -> (m, 4, 4)."""
    poses = np.asarray(poses, float).reshape(-1, 4, 4)
    if len(poses) < 2:
        return poses.copy()
    radius = float(np.linalg.norm(local, axis=1).max()) if len(local) else 0.0
    out = [poses[:1]]
    for i in range(len(poses) - 1):
        # arc length of the farthest point ≤ translation + turn angle × its distance from the palm
        R = poses[i, :3, :3].T @ poses[i + 1, :3, :3]
        angle = float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))
        d = float(np.linalg.norm(poses[i + 1, :3, 3] - poses[i, :3, 3])) + angle * radius
        k = max(1, int(np.ceil(d / step)))
        out.append(interpolate_poses(poses[i], poses[i + 1], np.arange(1, k + 1) / k))
    return np.concatenate(out)


def points_along(local: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Palm-frame points (p, 3) placed at every pose (m, 4, 4). -> (m·p, 3) world."""
    poses = np.asarray(poses, float).reshape(-1, 4, 4)
    return (np.einsum("mij,pj->mpi", poses[:, :3, :3], local) + poses[:, None, :3, 3]).reshape(-1, 3)


def finger_angles_dense(hand: HandModel, q0: float, q1: float, step: float = SWEPT_STEP) -> np.ndarray:
    """Closing angles from q0 to q1 spaced so the fingertip moves ≤ ``step``. -> (n,)."""
    L = hand.config.links
    reach = L.proximal_length + L.distal_length
    n = max(1, int(np.ceil(abs(q1 - q0) * reach / step)))
    return np.linspace(q0, q1, n + 1)


def finger_swept(hand: HandModel, finger: int, spread: float, q: np.ndarray, palm: np.ndarray) -> np.ndarray:
    """World points of ``finger`` at closing angles q (n,) with the palm held at ``palm`` (4, 4). -> (n·k, 3)."""
    local = finger_points(hand, finger, spread, np.asarray(q, float)).reshape(-1, 3)
    return local @ palm[:3, :3].T + palm[:3, 3]
