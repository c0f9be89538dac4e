"""Shared fixtures."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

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


def _top_down(name: str, kind: str, x: float, y: float, z_end: float, yaw: float, **extra) -> dict:
    """A WRT coming straight down over (x, y) to palm height z_end, palm yaw ``yaw``."""
    rpy = [3.1416, 0.0, yaw]
    return {"name": name, "kind": kind, **extra, "waypoints": [
        {"xyz": [x, y, 0.40], "rpy": rpy}, {"xyz": [x, y, 0.30], "rpy": rpy}, {"xyz": [x, y, z_end], "rpy": rpy}]}


@pytest.fixture
def small_box(tmp_path, monkeypatch):
    """Writes a small box object (a coarse grid, top-down WRTs) into tmp_path and returns its
    folder; RRG_CACHE points into tmp_path. Call ``small_box(name, wrts=..., size=..., ...)``
    with WRT dicts, e.g. from ``small_box.top_down(...)``."""
    monkeypatch.setenv("RRG_CACHE", str(tmp_path / "cache"))

    def make(name="smallbox", wrts=None, size=(0.05, 0.08, 0.12), goal=None, shape=(15, 15, 9),
             sigma=(0.02, 0.02, 0.2)) -> Path:
        data = {
            "name": name, "mesh": {"recipe": {"kind": "box", "size": list(size)}},
            "mass": 0.3, "friction": 0.5, "resting_pose": [0.0, 0.0, 0.0],
            "goal": goal or {"x_tol": 0.015, "y_tol": 0.015, "theta_tol": 0.15},
            "wrts": wrts or [_top_down("goal", "goal", 0.0, 0.0, 0.16, 1.5708, open_angle=-0.3)],
            "uncertainty": {
                "high": {"sigma": list(sigma), "grid": {"shape": list(shape), "spacing": [0.01, 0.01, 0.1]}},
                "low": {"sigma": [0.01, 0.01, 0.05], "grid": {"shape": list(shape), "spacing": [0.0025, 0.0025, 0.01]}},
            },
        }
        folder = tmp_path / name
        folder.mkdir(exist_ok=True)
        (folder / "object.yaml").write_text(yaml.safe_dump(data))
        return folder

    make.top_down = _top_down
    return make
