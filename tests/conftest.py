"""Shared fixtures."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

SCANNED_YAML = """\
name: scanned_mug
description: scanned-style test object (open, noisy, two parts), in millimetres
mesh:
  file: scan.ply
  scale: 0.001
  up_axis: "+y"
mass: 0.3
friction: 0.5
resting_pose: [0.0, 0.0, 0.0]
goal: {x_tol: 0.02, y_tol: 0.02, theta_tol: null, contacts: []}
wrts:
  - name: goal
    kind: goal
    waypoints:
      - {xyz: [-0.35, 0.0, 0.30], rpy: [0.0, 1.5708, 0.0]}
      - {xyz: [-0.30, 0.0, 0.05], rpy: [0.0, 1.5708, 0.0]}
      - {xyz: [-0.045, 0.0, 0.05], rpy: [0.0, 1.5708, 0.0]}
    open_angle: -0.3
  - name: info1
    kind: info
    waypoints:
      - {xyz: [0.0, 0.0, 0.30], rpy: [3.1416, 0.0, 0.0]}
      - {xyz: [0.0, 0.0, 0.24], rpy: [3.1416, 0.0, 0.0]}
      - {xyz: [0.0, 0.0, 0.18], rpy: [3.1416, 0.0, 0.0]}
uncertainty:
  high: {sigma: [0.05, 0.05, 0.5236], grid: {shape: [31, 31, 25], spacing: [0.01, 0.01, 0.1]}}
  low:  {sigma: [0.01, 0.01, 0.0524], grid: {shape: [31, 31, 25], spacing: [0.0025, 0.0025, 0.01]}}
"""


def scanned_mesh(seed: int = 0) -> trimesh.Trimesh:
    """A scan-like mesh in millimetres with +y up: a 66 mm × 100 mm cylinder whose surface
    has holes punched in it and 0.3 mm vertex noise, plus a separate 12 mm blob (two parts).
    """
    rng = np.random.default_rng(seed)
    body = trimesh.creation.cylinder(radius=33.0, height=100.0, sections=48)
    body = body.subdivide()
    body.apply_translation([0, 0, 50.0])
    keep = rng.random(len(body.faces)) > 0.04  # punch holes: the scan is not watertight
    body.update_faces(keep)
    body.remove_unreferenced_vertices()
    body.vertices += rng.normal(0.0, 0.3, body.vertices.shape)
    blob = trimesh.creation.icosphere(subdivisions=1, radius=6.0)
    blob.apply_translation([60.0, 0.0, 6.0])
    mesh = trimesh.util.concatenate([body, blob])
    # stored with +y up, as many scanners and DCC tools write it
    mesh.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))
    return mesh


@pytest.fixture
def scanned_object_dir(tmp_path: Path) -> Path:
    """A folder with ``scan.ply`` (non-watertight, noisy, 2 parts, mm, +y up) and its ``object.yaml``."""
    folder = tmp_path / "scanned_mug"
    folder.mkdir()
    scanned_mesh().export(folder / "scan.ply")
    (folder / "object.yaml").write_text(SCANNED_YAML)
    return folder
