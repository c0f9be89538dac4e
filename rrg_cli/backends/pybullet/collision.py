"""Collision shapes of the object (DESIGN.md §4.5): convex pieces, since Bullet collides
convex hulls. A convex mesh is its own piece; a closed concave one is cut by CoACD and its
bulging hulls re-cut, an open one (a scan with holes) by V-HACD. The pieces are cached as an
HDF5 artifact (stage "collision") keyed by the mesh digest and the settings below. ``rrg
precompute`` makes it (:func:`precompute_collision`, imported lazily by ``rrg_cli.backends``)
so trials only read it.
"""

from __future__ import annotations

import shutil
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from ...core.object_config import ObjectConfig
from ...geometry.mesh import load_object_mesh, mesh_digest
from ...store import names
from ...store.h5 import CacheMissWarning, artifact_path, open_artifact, write_array, write_artifact
from ...store.keys import cache_key
from .bullet import pb, quiet_c_stdout

# A closed mesh: CoACD (Wei et al., SIGGRAPH 2022) at concavity 0.04 (its default 0.05), seeded.
# V-HACD (inside pybullet, 200 000 voxels) was used before: measured by 2 000 surface samples
# per hull, its hulls reached 4–6.5 mm outside the mesh on every concave shipped object (the
# taperoll's hole 4 mm narrower, so at 1.4 cm off the thumb's back struck the far wall's top,
# which the App. C model does not see). With CoACD at 0.04 and the re-cut below: taperoll 14
# hulls within 1.6 mm, cup 20 within 1.5, cooler 9 within 1.6, wooden bowl 62 within 2.3,
# powerdrill 9, Brita 69 and giant teacup 118 within 3.7–4.2 (three halvings do not get every
# hull under 2 mm). At 0.02 (taperoll 30 hulls, cup 50) a taperoll grasp took 1.4 s against
# V-HACD's 0.66 s, at 0.04 1.0 s: each hull on the table adds its contacts to every step.
COACD = {"threshold": 0.04, "seed": 0}
# An open mesh: V-HACD, which voxelises and so fills the holes of a scan. CoACD, which remeshes
# it first, took 218 s and 170 hulls on the test suite's scanned mug (V-HACD 8.6 s, 38 hulls).
# V-HACD's defaults (resolution 100 000 voxels, concavity 0.0025, 64 vertices per hull, minimum
# hull volume 1e-4) except, chosen finer (no measurement recorded): twice the voxels and a
# tenth of the minimum hull volume.
VHACD = {"resolution": 200000, "concavity": 0.0025, "maxNumVerticesPerCH": 64, "minVolumePerCH": 1e-5}
# Hulls of a closed mesh whose volume reaches farther than this outside it are re-cut: the mesh
# inside the hull is halved across its longest extent and each half's hull checked again, at
# most REFINE["depth"] times. Chosen: 2 mm, the App. C model's contact accuracy where its rays
# meet a face at a slant; 3 halvings, 300 surface samples per hull.
REFINE = {"max_bulge": 0.002, "depth": 3, "samples": 300, "sampled": "surface"}


def _collision_inputs(digest: str, closed: bool) -> dict:
    if closed:
        return {"mesh": str(digest), "coacd": dict(COACD), "refine": dict(REFINE)}
    return {"mesh": str(digest), "vhacd": dict(VHACD)}


def _coacd(mesh: trimesh.Trimesh) -> list[np.ndarray]:
    """Convex parts of a closed mesh by CoACD. -> list of (k, 3) vertices."""
    import coacd  # a second of import, needed only when a mesh is decomposed

    coacd.set_log_level("error")
    with quiet_c_stdout():  # stdout belongs to --json
        parts = coacd.run_coacd(coacd.Mesh(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, int)), **COACD)
    return [np.asarray(v, float) for v, _ in parts if len(v) >= 4]


def _vhacd(mesh: trimesh.Trimesh) -> list[np.ndarray]:
    """Convex parts of an open mesh by V-HACD (inside pybullet). -> list of (k, 3) vertices."""
    tmp = Path(tempfile.mkdtemp(prefix="rrg-vhacd-"))
    try:
        src, out, log = tmp / "in.obj", tmp / "out.obj", tmp / "log.txt"
        mesh.export(src)
        with quiet_c_stdout():  # V-HACD prints its progress bars on the C stdout
            pb.vhacd(str(src), str(out), str(log), **VHACD)
        hulls, cur = [], []
        for line in out.read_text().splitlines():
            if line.startswith("o ") and cur:
                hulls.append(np.array(cur, float))
                cur = []
            elif line.startswith("v "):
                cur.append([float(v) for v in line.split()[1:4]])
        if cur:
            hulls.append(np.array(cur, float))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return [h for h in hulls if len(h) >= 4]


def _hull_bulge(mesh: trimesh.Trimesh, hull: trimesh.Trimesh, samples: int, seed: int = 0) -> float:
    """How far (m) the convex ``hull`` reaches outside ``mesh``: the farthest of its vertices
    and ``samples`` points drawn on its surface (a hull's farthest point is on its surface;
    points drawn in its volume, as before, found 2 mm where the surface reached 4)."""
    drawn, _ = trimesh.sample.sample_surface(hull, samples, seed=seed)
    pts = np.vstack([hull.vertices, drawn])
    depth = trimesh.proximity.signed_distance(mesh, pts)  # positive inside the mesh
    return float(max(0.0, -depth.min()))


def _halves(piece: trimesh.Trimesh) -> list[trimesh.Trimesh]:
    """``piece`` cut in two, capped, across the middle of its longest bounding-box side."""
    lo, hi = piece.bounds
    axis = int(np.argmax(hi - lo))
    normal = np.zeros(3)
    normal[axis] = 1.0
    centre = (lo + hi) / 2
    out = []
    for n in (normal, -normal):
        half = trimesh.intersections.slice_mesh_plane(piece, n, centre, cap=True)
        if half is not None and len(half.vertices) >= 4 and half.extents.min() > 1e-5:
            out.append(half)
    return out


def _refine_hulls(mesh: trimesh.Trimesh, hulls: list[np.ndarray], max_bulge: float, depth: int,
                 samples: int) -> list[np.ndarray]:
    """Hulls (list of (k, 3) vertices) with every one bulging more than ``max_bulge`` outside
    ``mesh`` replaced by the hulls of halves of the mesh inside it (see REFINE). -> list."""
    out: list[np.ndarray] = []
    for v in hulls:
        hull = trimesh.convex.convex_hull(v)
        if depth <= 0 or _hull_bulge(mesh, hull, samples) <= max_bulge:
            out.append(np.asarray(v, float))
            continue
        try:
            piece = trimesh.boolean.intersection([mesh, hull], engine="manifold")
        except Exception:  # no boolean result: keep the hull rather than lose the part
            piece = None
        if piece is None or piece.is_empty or piece.volume <= 0:
            out.append(np.asarray(v, float))
            continue
        halves = _halves(piece)
        if len(halves) < 2:
            out.append(np.asarray(v, float))
            continue
        out += _refine_hulls(mesh, [np.asarray(h.convex_hull.vertices, float) for h in halves], max_bulge,
                            depth - 1, samples)
    return out


@dataclass(frozen=True)
class CollisionRecord:
    """The collision artifact of one mesh: where (None for a convex mesh, which needs none),
    whether it was already cached, how many hulls, and the seconds it took."""

    path: str | None
    cached: bool
    hulls: int
    seconds: float


def _read_hulls(path: Path, key: str) -> list[np.ndarray] | None:
    f = open_artifact(path, "collision", key)
    if f is None:
        return None
    try:
        with f:
            g = f[names.COLLISION_GROUP]
            verts = np.asarray(g[names.COLLISION_VERTICES][()], float)
            offsets = np.asarray(g[names.COLLISION_OFFSETS][()], int)
        if verts.ndim == 2 and verts.shape[1] == 3 and offsets[0] == 0 and offsets[-1] == len(verts):
            return [verts[a:b] for a, b in zip(offsets[:-1], offsets[1:])]
        raise ValueError(f"vertices {verts.shape} and offsets {offsets.shape} do not fit")
    except (KeyError, ValueError, OSError) as exc:
        warnings.warn(f"{path}: cache file not usable ({exc}); recomputing it.", CacheMissWarning, stacklevel=3)
        return None


def _decompose(mesh: trimesh.Trimesh) -> list[np.ndarray]:
    closed = mesh.is_watertight  # the bulge is measured by inside/outside, which needs a closed mesh
    hulls = _coacd(mesh) if closed else _vhacd(mesh)
    if not hulls:  # nothing usable: one hull is better than no collision at all
        return [np.asarray(mesh.convex_hull.vertices, float)]
    if closed:
        return _refine_hulls(mesh, hulls, REFINE["max_bulge"], REFINE["depth"], REFINE["samples"])
    return hulls


def _collision(mesh: trimesh.Trimesh, digest: str, stem: str) -> tuple[list[np.ndarray], CollisionRecord]:
    t0 = time.perf_counter()
    if mesh.is_watertight and mesh.is_convex:
        return [np.asarray(mesh.vertices, float)], CollisionRecord(None, True, 1, time.perf_counter() - t0)
    inputs = _collision_inputs(digest, mesh.is_watertight)
    key = cache_key("collision", inputs)
    path = artifact_path("collision", key, stem)
    hulls = _read_hulls(path, key)
    cached = hulls is not None
    if hulls is None:
        hulls = _decompose(mesh)
        with write_artifact(path, "collision", key, inputs) as out:
            g = out.create_group(names.COLLISION_GROUP)
            write_array(g, names.COLLISION_VERTICES, np.concatenate(hulls).astype(np.float64))
            write_array(g, names.COLLISION_OFFSETS, np.cumsum([0] + [len(h) for h in hulls]).astype(np.int64))
    return hulls, CollisionRecord(str(path), cached, len(hulls), time.perf_counter() - t0)


def collision_hulls(mesh: trimesh.Trimesh, digest: str, stem: str = "") -> list[np.ndarray]:
    """Convex pieces for the physics of ``mesh`` (object frame): the mesh itself if it is
    convex, else its convex decomposition, cached as an HDF5 artifact keyed by the mesh digest.
    -> list of (k, 3) float vertex arrays."""
    return _collision(mesh, digest, stem)[0]


def precompute_collision(cfg: ObjectConfig) -> CollisionRecord:
    """Make sure the object's collision artifact exists (the ``precompute`` stage calls this,
    so that a trial does not spend its first seconds decomposing the mesh)."""
    return _collision(load_object_mesh(cfg), mesh_digest(cfg), cfg.name)[1]


# Convex pieces standing on the table side by side each bring their own contact manifold: the
# giant teacup's foot, cut into some 23 pieces, rested on 91 contact points, and a step took
# 0.65 ms against 0.24 ms once it had settled on fewer. So the lowest FOOT["band"] of a
# decomposition is one piece, the convex hull of every piece's points there (a ring foot or a
# row of feet becomes one slab: the same support polygon), and the pieces above start at its
# top. Chosen: 2 mm, beyond which Bullet makes no contact points (1.5 mm measured, sensing.py).
FOOT = {"band": 0.002}


def footed(hulls: list[np.ndarray], band: float = FOOT["band"]) -> list[np.ndarray]:
    """Pieces (list of (k, 3) vertices, object frame, z up) whose parts within ``band`` of the
    lowest point are replaced by one slab, the convex hull of those parts. A single piece, or
    a bottom too small for a slab (fewer than 3 points there, or no area), is left as it is.
    -> list of (k, 3) vertices."""
    if len(hulls) < 2:
        return hulls
    z0 = min(float(v[:, 2].min()) for v in hulls)
    top = z0 + band
    base, above = [], []
    for v in hulls:
        if v[:, 2].min() >= top:
            above.append(v)
            continue
        hull = trimesh.convex.convex_hull(v)
        low = trimesh.intersections.slice_mesh_plane(hull, [0, 0, -1], [0, 0, top], cap=True)
        if low is not None and len(low.vertices):
            base.append(np.asarray(low.vertices, float))
        if v[:, 2].max() > top + 1e-6:
            high = trimesh.intersections.slice_mesh_plane(hull, [0, 0, 1], [0, 0, top], cap=True)
            if high is not None and len(high.vertices) >= 4 and high.extents.min() > 1e-6:
                above.append(np.asarray(high.convex_hull.vertices, float))
    pts = np.concatenate(base)
    pts[:, 2] = np.clip(pts[:, 2], z0, top)
    slab = np.concatenate([pts, pts + [0.0, 0.0, band]])
    slab[:, 2] = np.clip(slab[:, 2], z0, top)
    try:
        foot = trimesh.convex.convex_hull(slab)
    except Exception:  # qhull: the bottom is a point or a line, no slab to stand on
        return hulls
    if foot.volume <= 0 or np.ptp(pts[:, :2], axis=0).min() < 1e-4:
        return hulls
    return [np.asarray(foot.vertices, float)] + above


# footed() takes up to 0.4 s (the wooden bowl's 62 pieces) and a world is built for every trial:
# once per mesh and process is enough
_STANDING: dict[str, list[np.ndarray]] = {}


def standing_hulls(mesh: trimesh.Trimesh, digest: str, stem: str = "") -> list[np.ndarray]:
    """:func:`collision_hulls` on one foot (:func:`footed`), the pieces the world collides,
    computed once per mesh digest in this process. -> list of (k, 3) vertex arrays (read only)."""
    if digest not in _STANDING:
        _STANDING[digest] = footed(collision_hulls(mesh, digest, stem))
    return _STANDING[digest]


def hulls_obj(hulls: list[np.ndarray], path: Path) -> None:
    """Write hulls as one OBJ with an ``o`` per hull: pybullet makes a compound of convex hulls."""
    lines, base = [], 1
    for i, v in enumerate(hulls):
        hull = trimesh.convex.convex_hull(v)
        lines.append(f"o hull{i}")
        lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in hull.vertices]
        lines += [f"f {a + base} {b + base} {c + base}" for a, b, c in hull.faces]
        base += len(hull.vertices)
    path.write_text("\n".join(lines) + "\n")


