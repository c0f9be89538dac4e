"""``rrg check``'s pictures: per WRT, the mesh with the hand at each waypoint (grey) and where
the noise-free simulation stops it at the nominal pose, fingers closed as far as they got
(red). Object frame, matplotlib 3-D on the Agg backend (no display)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from ..geometry.hand import HandModel, hand_points

MAX_FACES = 4000  # a scan's million triangles would take minutes to draw; the outline is enough


def _hand(hand: HandModel, T: np.ndarray, spread: float, angles) -> np.ndarray:
    local = hand_points(hand, spread, np.asarray(angles, float))
    return local @ T[:3, :3].T + T[:3, 3]


def wrt_picture(mesh: trimesh.Trimesh, hand: HandModel, check, wrt, path: Path) -> Path:
    """Draw one WRT's check (``rrg_cli.experiments.check.WRTCheck``) to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(6, 5), dpi=100)
    ax = fig.add_subplot(projection="3d")
    faces = mesh.faces
    if len(faces) > MAX_FACES:
        faces = faces[np.linspace(0, len(faces) - 1, MAX_FACES).astype(int)]
    v = mesh.vertices
    ax.plot_trisurf(v[:, 0], v[:, 1], v[:, 2], triangles=faces, color=(0.2, 0.5, 0.85), alpha=0.35, linewidth=0)
    opened = np.full(hand.n_fingers, wrt.open_angle)
    shown = [v]
    for i, T in enumerate(check.waypoints):
        p = _hand(hand, T, wrt.spread, opened)
        ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=3, color="0.45")
        ax.text(*T[:3, 3], f"{i}", color="0.2", fontsize=8)
        shown.append(p)
    stop = _hand(hand, check.stop, wrt.spread, check.finger_angles)
    ax.scatter(stop[:, 0], stop[:, 1], stop[:, 2], s=5, color="crimson")
    shown.append(stop)
    path_xyz = np.array([T[:3, 3] for T in check.waypoints])
    ax.plot(path_xyz[:, 0], path_xyz[:, 1], path_xyz[:, 2], color="0.3", linewidth=0.8)
    pts = np.concatenate(shown)
    lo, hi = pts.min(0), pts.max(0)
    half = (hi - lo).max() / 2
    mid = (lo + hi) / 2
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(max(mid[2] - half, -0.01), max(mid[2] - half, -0.01) + 2 * half)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    verdict = "ok" if check.touches and check.feasible and check.start_clearance >= 0 else "FAILS"
    ax.set_title(f"{wrt.name} ({wrt.kind}): {verdict} — grey waypoints, red stop", fontsize=9)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(path)
    return path
