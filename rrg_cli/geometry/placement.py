"""Placing a loaded mesh in the object frame: the steps of ``mesh:`` in the order documented in
``rrg_cli/core/mesh_spec.py`` (units/scale, up_axis, rotation, stable_pose, origin/axis,
translation). Pure functions on trimesh meshes; errors name the field and the fix.
"""

from __future__ import annotations

import numpy as np
import trimesh

from ..core.mesh_spec import AxisSpec, MeshSpec, RotationSpec

# rotation taking each possible up axis to +z
UP = {
    "+z": np.eye(3),
    "-z": np.diag([1.0, -1.0, -1.0]),
    "+y": np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),
    "-y": np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]]),
    "+x": np.array([[0.0, 0, -1], [0, 1, 0], [1, 0, 0]]),
    "-x": np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]]),
}
UNITS = {"m": 1.0, "mm": 0.001}
# side-wall faces for the cylinder fit: normals within 60° of horizontal
SIDE_WALL_NZ = 0.5


class PlacementError(ValueError):
    """A placement step cannot be done: ``field`` (under ``mesh.``), the problem, the fix."""

    def __init__(self, field: str, problem: str, fix: str):
        super().__init__(f"{field}: {problem}")
        self.field, self.problem, self.fix = field, problem, fix


def rotation_matrix(r: RotationSpec) -> np.ndarray:
    """(3, 3) of a rotation spec: fixed-axis roll, pitch, yaw in degrees, or [x, y, z, w]."""
    if r.rpy_deg is not None:
        roll, pitch, yaw = np.radians(r.rpy_deg)
        return trimesh.transformations.euler_matrix(roll, pitch, yaw, "sxyz")[:3, :3]
    x, y, z, w = np.asarray(r.quaternion, float) / np.linalg.norm(r.quaternion)
    return trimesh.transformations.quaternion_matrix([w, x, y, z])[:3, :3]  # trimesh: scalar first


def stable_transform(mesh: trimesh.Trimesh) -> np.ndarray:
    """(4, 4) putting ``mesh`` in its most probable stable resting pose on the plane z = 0
    (quasi-static drop of the convex hull; the centroid of a non-closed scan is its surface's)."""
    com = mesh.center_mass if mesh.is_watertight else surface_centroid(mesh)
    transforms, probs = trimesh.poses.compute_stable_poses(mesh, center_mass=com)
    if len(transforms) == 0:
        raise PlacementError("stable_pose", "no stable resting pose was found (the mesh is flat or degenerate)",
                             "remove 'stable_pose' and give 'rotation' instead")
    return np.asarray(transforms[int(np.argmax(probs))], float)


def surface_centroid(mesh: trimesh.Trimesh) -> np.ndarray:
    """Area-weighted centroid of the faces. -> (3,)"""
    w = mesh.area_faces
    return (mesh.triangles_center * w[:, None]).sum(0) / max(float(w.sum()), 1e-300)


def reference_point(mesh: trimesh.Trimesh, origin) -> np.ndarray:
    """The point ``origin`` names, moved to (0, 0, 0). -> (3,)"""
    lo, hi = mesh.bounds
    if origin == "as_is":
        return np.zeros(3)
    if origin == "bottom_center":
        return np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])
    if origin == "com":
        c = mesh.center_mass if mesh.is_watertight else surface_centroid(mesh)
        return np.array([c[0], c[1], lo[2]])
    return np.asarray(origin, float)


def parts_by_area(mesh: trimesh.Trimesh) -> list[trimesh.Trimesh]:
    """Connected pieces, largest surface area first."""
    parts = mesh.split(only_watertight=False)
    return sorted(parts, key=lambda p: -p.area) if len(parts) else [mesh]


def fit_circle(xy: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares (Kåsa) circle through points xy: (n, 2). -> (centre (2,), radius)."""
    A = np.column_stack([2.0 * xy, np.ones(len(xy))])
    b = (xy ** 2).sum(1)
    (cx, cy, c), *_ = np.linalg.lstsq(A, b, rcond=None)
    return np.array([cx, cy]), float(np.sqrt(max(c + cx * cx + cy * cy, 0.0)))


def axis_point(mesh: trimesh.Trimesh, axis: AxisSpec) -> np.ndarray:
    """(x, y) the vertical axis passes through. -> (2,)"""
    if axis.through is not None:
        return np.asarray(axis.through, float)
    parts = [mesh] if axis.cylinder == "all" else parts_by_area(mesh)
    k = 0 if axis.cylinder == "all" else int(axis.cylinder)
    if k >= len(parts):
        raise PlacementError("axis.cylinder", f"part {k} does not exist: the mesh has {len(parts)} connected "
                             f"part(s)", f"use a part index from 0 to {len(parts) - 1}, or 'all'")
    part = parts[k]
    side = np.abs(part.face_normals[:, 2]) < SIDE_WALL_NZ
    verts = np.unique(part.faces[side].ravel())
    if len(verts) < 3:
        raise PlacementError("axis.cylinder", f"part {k} has no vertical side wall to fit a cylinder to",
                             "give the axis as 'through: [x, y]' instead")
    centre, _ = fit_circle(part.vertices[verts, :2])
    return centre


def place(mesh: trimesh.Trimesh, m: MeshSpec) -> trimesh.Trimesh:
    """Apply every placement step of ``m`` to ``mesh`` (in place) and return it."""
    T = np.eye(4)
    T[:3, :3] = UP[m.up_axis] * (UNITS[m.units] * float(m.scale))
    mesh.apply_transform(T)
    if m.rotation is not None:
        R = np.eye(4)
        R[:3, :3] = rotation_matrix(m.rotation)
        mesh.apply_transform(R)
    if m.stable_pose:
        mesh.apply_transform(stable_transform(mesh))
    p = reference_point(mesh, m.origin)
    if m.axis is not None:
        p[:2] = axis_point(mesh, m.axis)
    if p.any():  # as_is: not even a zero translation, so old meshes stay bit-identical
        mesh.apply_translation(-p)
    if any(m.translation):
        mesh.apply_translation(np.asarray(m.translation, float))
    return mesh
