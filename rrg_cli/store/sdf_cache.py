"""The signed-distance field of a mesh as a cached HDF5 artifact (stage ``"sdf"``).

Key = sha256 of {mesh digest, spacing, margin}: the field is built once per mesh and
resolution. A file that is corrupt, foreign or malformed is a warned cache miss and is
rebuilt (DESIGN.md §5); the write is atomic (:func:`rrg_cli.store.h5.write_artifact`).
"""

from __future__ import annotations

import warnings

import numpy as np

from ..geometry.sdf import DEFAULT_MARGIN, DEFAULT_SPACING, SDF, build_sdf
from . import names
from .h5 import CacheMissWarning, artifact_path, open_artifact, write_array, write_artifact
from .keys import cache_key


def sdf_inputs(mesh_digest: str, spacing: float, margin: float) -> dict:
    """Everything the field depends on (the cache key's inputs and the file's config)."""
    return {"mesh": str(mesh_digest), "spacing": float(spacing), "margin": float(margin)}


def sdf_key(mesh_digest: str, spacing: float, margin: float) -> str:
    return cache_key("sdf", sdf_inputs(mesh_digest, spacing, margin))


def write_sdf(f, sdf: SDF) -> None:
    """Store ``sdf`` into an open, writable h5py File (read back by :func:`read_sdf`)."""
    g = f.create_group(names.SDF_GROUP)
    g.attrs[names.SDF_ORIGIN] = np.asarray(sdf.origin, float)
    g.attrs[names.SDF_SPACING] = float(sdf.spacing)
    write_array(g, names.SDF_VALUES, np.asarray(sdf.values, np.float32))
    write_array(g, names.SDF_NORMALS, np.asarray(sdf.normals, np.float32))


def read_sdf(f) -> SDF:
    """Load the SDF of an open h5py File; raises KeyError/ValueError/OSError if malformed."""
    g = f[names.SDF_GROUP]
    origin = np.asarray(g.attrs[names.SDF_ORIGIN], float).reshape(3)
    spacing = float(g.attrs[names.SDF_SPACING])
    values = np.asarray(g[names.SDF_VALUES][()], np.float32)
    normals = np.asarray(g[names.SDF_NORMALS][()], np.float32)
    if values.ndim != 3 or normals.shape != values.shape + (3,) or not spacing > 0:
        raise ValueError(f"values {values.shape}, normals {normals.shape} and spacing {spacing} are inconsistent")
    if not (np.isfinite(values).all() and np.isfinite(origin).all()):
        raise ValueError("the field holds non-finite values")
    return SDF(origin=origin, spacing=spacing, values=values, normals=normals)


def load_or_build_sdf(mesh, mesh_digest: str, spacing: float = DEFAULT_SPACING,
                      margin: float = DEFAULT_MARGIN, stem: str = "") -> SDF:
    """The cached SDF of ``mesh`` (identified by ``mesh_digest``), built and stored on a miss.

    mesh: trimesh-like (vertices, faces), object frame, metres; stem: optional readable
    prefix of the file name (e.g. the object's name).
    """
    key = sdf_key(mesh_digest, spacing, margin)
    path = artifact_path("sdf", key, stem)
    f = open_artifact(path, "sdf", key)
    if f is not None:
        try:
            with f:
                return read_sdf(f)
        except (KeyError, ValueError, OSError) as exc:
            warnings.warn(f"{path}: cache file not usable ({exc}); recomputing it.", CacheMissWarning, stacklevel=2)
    sdf = build_sdf(mesh, spacing, margin)
    with write_artifact(path, "sdf", key, sdf_inputs(mesh_digest, spacing, margin)) as out:
        write_sdf(out, sdf)
    return sdf
