"""An object's mesh in its object frame, from a file (OBJ/STL/PLY/GLB/OFF) or a recipe.

The object frame (``core/object_config.py``) has z = 0 on the table. A file or a recipe is
then placed by the steps of ``mesh:`` (units, up axis, rotation, stable pose, origin, axis,
translation: ``core/mesh_spec.py``, done by ``placement.py``).
Scans are taken as they are — open, noisy, in several parts: only degenerate (zero-area)
faces are dropped, nothing is "repaired" into a different shape.

``mesh_digest`` hashes exactly what determines the mesh, for cache keys; loads are cached in
process by that digest.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from pathlib import Path

import numpy as np
import trimesh

from ..core.configio import project_root
from ..core.errors import MeshError
from ..core.object_config import ObjectConfig
from . import placement, recipes

FORMATS = (".obj", ".stl", ".ply", ".glb", ".gltf", ".off")

_MESHES: dict[str, trimesh.Trimesh] = {}
_FILE_HASHES: dict[tuple, str] = {}


def _where(cfg: ObjectConfig) -> str:
    return str(cfg.path) if cfg.folder else f"object '{cfg.name}'"


def mesh_file_path(cfg: ObjectConfig) -> Path:
    """Absolute path of ``mesh.file`` (relative paths are relative to the object folder, with
    '..' collapsed)."""
    p = Path(cfg.mesh.file)
    if not p.is_absolute() and cfg.folder:
        p = Path(os.path.normpath(Path(cfg.folder) / p))
    return p


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def _file_sha256(path: Path) -> str:
    st = path.stat()
    memo = (str(path.resolve()), st.st_ino, st.st_mtime_ns, st.st_size)
    if memo in _FILE_HASHES:
        return _FILE_HASHES[memo]
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    # A file modified within the timestamp granularity could change again under the same
    # (mtime, size): remember only settled files, as git does with its index ("racy git").
    if time.time() - st.st_mtime > 2.0:
        _FILE_HASHES[memo] = h.hexdigest()
    return h.hexdigest()


def _recipe_error(cfg: ObjectConfig, exc: recipes.RecipeError) -> MeshError:
    return MeshError(f"{_where(cfg)}: field 'mesh.recipe.{exc.field}': {exc.problem}; {exc.fix}.")


def _check_file(cfg: ObjectConfig) -> Path:
    path = mesh_file_path(cfg)
    # A relative path stays inside the object's folder or the project (a '../../' path in a
    # shared object.yaml must not read files elsewhere); an absolute path is taken on purpose.
    if not Path(cfg.mesh.file).is_absolute() and cfg.folder:
        folder, root = Path(cfg.folder), Path(os.path.normpath(project_root().resolve()))
        if not (_inside(path, folder) or _inside(path, root)):
            raise MeshError(
                f"{_where(cfg)}: field 'mesh.file': '{cfg.mesh.file}' points to {path}, outside the "
                f"object's folder and the project; move the mesh into {folder}, or give its absolute "
                f"path if you mean that file."
            )
    if path.suffix.lower() not in FORMATS:
        raise MeshError(
            f"{_where(cfg)}: field 'mesh.file': '{cfg.mesh.file}' is not a supported mesh format; "
            f"convert it to one of {', '.join(FORMATS)}."
        )
    if not path.is_file():
        raise MeshError(
            f"{_where(cfg)}: field 'mesh.file': '{cfg.mesh.file}' not found at {path}; "
            f"put the mesh there or correct the path (relative to the object folder)."
        )
    return path


def mesh_digest(cfg: ObjectConfig) -> str:
    """sha256 of what determines the mesh: file bytes or canonical recipe, plus its placement."""
    m = cfg.mesh
    if m.file is not None:
        source = {"file_sha256": _file_sha256(_check_file(cfg))}
    else:
        try:
            source = {"recipe": recipes.canonical_recipe(m.recipe), "recipes_version": recipes.RECIPES_VERSION}
        except recipes.RecipeError as exc:
            raise _recipe_error(cfg, exc) from None
    source.update(m.placement_digest_fields())
    text = json.dumps(source, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _read_file(cfg: ObjectConfig, path: Path) -> trimesh.Trimesh:
    try:
        loaded = trimesh.load(str(path), force="mesh", process=True)
    except ImportError:
        # trimesh guesses the text encoding of a non-UTF-8 file with an optional package; a
        # mesh that is neither UTF-8 text nor its format's binary layout is simply unreadable
        raise MeshError(
            f"{_where(cfg)}: field 'mesh.file': cannot read '{cfg.mesh.file}' (neither UTF-8 text "
            f"nor a binary {path.suffix.lower()} file); re-export it as a valid {', '.join(FORMATS)} file."
        ) from None
    except Exception as exc:  # trimesh raises many types for corrupt files
        reason = str(exc).splitlines()[0].rstrip(". ") if str(exc) else type(exc).__name__
        raise MeshError(
            f"{_where(cfg)}: field 'mesh.file': cannot read '{cfg.mesh.file}' ({reason}); "
            f"re-export it as a valid {', '.join(FORMATS)} file."
        ) from None
    if isinstance(loaded, trimesh.Scene):  # an empty scene survives force="mesh"
        geoms = [g for g in loaded.geometry.values() if isinstance(g, trimesh.Trimesh)]
        loaded = trimesh.util.concatenate(geoms) if geoms else trimesh.Trimesh()
    if not isinstance(loaded, trimesh.Trimesh):
        loaded = trimesh.Trimesh()
    return loaded


def _drop_degenerate(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Remove zero-area faces and unused vertices; nothing else about the surface changes."""
    keep = mesh.nondegenerate_faces(height=1e-12)
    if not keep.all():
        mesh.update_faces(keep)
    mesh.remove_unreferenced_vertices()
    return mesh


def _place(cfg: ObjectConfig, mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    try:
        return placement.place(mesh, cfg.mesh)
    except placement.PlacementError as exc:
        raise MeshError(f"{_where(cfg)}: field 'mesh.{exc.field}': {exc.problem}; {exc.fix}.") from None


def _build(cfg: ObjectConfig) -> trimesh.Trimesh:
    if cfg.mesh.file is not None:
        mesh = _read_file(cfg, _check_file(cfg))
    else:
        try:
            mesh = recipes.build_recipe(cfg.mesh.recipe)
        except recipes.RecipeError as exc:
            raise _recipe_error(cfg, exc) from None
    if not np.isfinite(mesh.vertices).all():
        raise MeshError(
            f"{_where(cfg)}: field 'mesh.file': '{cfg.mesh.file}' has vertices that are not finite numbers "
            f"(nan or inf); re-export the mesh with real coordinates."
        )
    if len(mesh.faces) == 0:
        raise MeshError(
            f"{_where(cfg)}: field 'mesh.file': '{cfg.mesh.file}' holds no usable triangles; "
            f"export the object as a triangle mesh (not a point cloud)."
        )
    mesh = _drop_degenerate(mesh)
    if len(mesh.faces) == 0:
        raise MeshError(
            f"{_where(cfg)}: field 'mesh.file': every triangle of '{cfg.mesh.file}' has zero area; "
            f"re-export the mesh with its real faces."
        )
    return _place(cfg, mesh)


def load_object_mesh(cfg: ObjectConfig) -> trimesh.Trimesh:
    """The object's mesh in the object frame (metres, z = 0 on the table). A copy: modify freely."""
    key = mesh_digest(cfg)
    if key not in _MESHES:
        _MESHES[key] = _build(cfg)
    return _MESHES[key].copy()


def clear_mesh_cache() -> None:
    """Forget every loaded mesh (tests; a long-lived process that edits meshes)."""
    _MESHES.clear()
    _FILE_HASHES.clear()
