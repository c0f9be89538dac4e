"""Nearly parallel pairs of object surfaces a hand could grasp across (§3.10.4).

"We constructed information-gain trajectories by finding hand positions that place the
fingers on nearly parallel pairs of object surfaces." A pair is found as antipodal surface
points: a point ``a`` on the surface with outward normal ``n``; a ray cast back towards it
along ``n`` from ``max_width`` beyond it, on the far side, first meets the object's outermost
surface across, at ``b``; the pair counts when that face's outward normal is within
``tolerance`` of ``-n`` and the width |b - a| lies in the asked range (a hollow part is
spanned outside wall to outside wall, as a hand closing on it from outside would).
Casting rays rather than matching faces works the same on flat facets and on curved sides,
and on open scans (a ray that escapes through a hole finds no partner and is dropped).

Each sampled pair is then labelled by its two *faces*: the trimesh facets (coplanar groups of
triangles) its points lie on, or the single triangle when that triangle is in no facet.
:func:`grasp_sites` merges pairs of the same two faces and nearby centres into sites, the
candidates the WRT suggestion works from.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from .sweep import ObjectScene

PAIR_TOLERANCE = np.radians(10.0)  # antiparallel within this: "nearly parallel" surfaces
INSET = 1e-4  # m: the back-cast ray runs this far past the width, to meet the point's own face


@dataclass(frozen=True)
class FacePairs:
    """Antipodal point pairs. a, b: (n, 3) points on the two faces (object frame); normal: (n, 3)
    outward unit normal at a (at b it is within the tolerance of -normal); width: (n,) |b - a|;
    face_a, face_b: (n,) face labels (:func:`face_labels`)."""

    a: np.ndarray
    b: np.ndarray
    normal: np.ndarray
    width: np.ndarray
    face_a: np.ndarray
    face_b: np.ndarray

    def __len__(self) -> int:
        return len(self.width)

    @property
    def centre(self) -> np.ndarray:
        """(n, 3) midpoints between the fingers' faces."""
        return 0.5 * (self.a + self.b)


def face_labels(mesh: trimesh.Trimesh) -> np.ndarray:
    """A label per triangle: the index of its facet (coplanar neighbours), or, for a triangle
    in no facet, ``len(facets) + its index``. -> (t,) int."""
    labels = np.full(len(mesh.faces), -1, np.int64)
    for i, group in enumerate(mesh.facets):
        labels[group] = i
    rest = labels < 0
    labels[rest] = len(mesh.facets) + np.flatnonzero(rest)
    return labels


def face_normal(mesh: trimesh.Trimesh, label: int) -> np.ndarray:
    """Outward normal (3,) of a face label: its facet's normal or its triangle's."""
    n_facets = len(mesh.facets)
    if label < n_facets:
        return np.asarray(mesh.facets_normal[label], float)
    return np.asarray(mesh.face_normals[label - n_facets], float)


def sample_surface(mesh: trimesh.Trimesh, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``count`` points spread over the surface by area. -> (points (count, 3), triangle (count,))."""
    area = np.asarray(mesh.area_faces, float)
    tri = rng.choice(len(area), size=count, p=area / area.sum())
    u, v = rng.random(count), rng.random(count)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    t = np.asarray(mesh.triangles, float)[tri]
    return t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0]), tri


def antipodal_pairs(scene: ObjectScene, points: np.ndarray, triangles: np.ndarray, min_width: float,
                    max_width: float, tolerance: float = PAIR_TOLERANCE) -> FacePairs:
    """The pairs through surface ``points`` (n, 3) on ``triangles`` (n,) whose partner face is
    antiparallel within ``tolerance`` (rad) and ``min_width`` ≤ width ≤ ``max_width`` (m)."""
    mesh = scene.mesh
    labels = face_labels(mesh)
    normal = np.asarray(mesh.face_normals, float)[triangles]
    # from outside, max_width beyond the point, back towards it: the first surface met is the
    # outermost one across (what a finger closing from outside touches: a cup's outer wall,
    # not its inner one); meeting only the point's own face means nothing lies across
    far = max_width + INSET
    tri, dist = scene.cast(points - far * normal, normal, np.full(len(points), far))
    hit = tri >= 0
    other = np.zeros_like(normal)
    other[hit] = np.asarray(mesh.face_normals, float)[tri[hit]]
    width = np.where(hit, far - dist, 0.0)
    facing = np.einsum("ij,ij->i", other, -normal) >= np.cos(tolerance)
    ok = hit & facing & (width >= min_width) & (width <= max_width)
    a = points[ok]
    return FacePairs(a=a, b=a - width[ok, None] * normal[ok], normal=normal[ok], width=width[ok],
                     face_a=labels[triangles[ok]], face_b=labels[tri[ok]])


def keep(pairs: FacePairs, mask: np.ndarray) -> FacePairs:
    """The pairs where ``mask`` (n,) is True."""
    return FacePairs(pairs.a[mask], pairs.b[mask], pairs.normal[mask], pairs.width[mask],
                     pairs.face_a[mask], pairs.face_b[mask])


def unordered(pairs: FacePairs) -> FacePairs:
    """Each pair written with the smaller face label as ``a``: a pair found from either side
    reads the same."""
    swap = pairs.face_a > pairs.face_b
    s = swap[:, None]
    return FacePairs(np.where(s, pairs.b, pairs.a), np.where(s, pairs.a, pairs.b),
                     np.where(s, -pairs.normal, pairs.normal), pairs.width,
                     np.where(swap, pairs.face_b, pairs.face_a), np.where(swap, pairs.face_a, pairs.face_b))


@dataclass(frozen=True)
class GraspSite:
    """Pairs merged into one place to grasp: the two faces, the closing axis (outward at face a),
    the centre between the faces and the width there, and how many sampled pairs support it."""

    face_a: int
    face_b: int
    axis: np.ndarray  # (3,)
    centre: np.ndarray  # (3,)
    width: float
    support: int


def grasp_sites(pairs: FacePairs, radius: float, axis_tolerance: float = PAIR_TOLERANCE) -> list[GraspSite]:
    """Leader clustering of the pairs, best supported first: a pair joins a site whose centre is
    within ``radius`` (m) and whose axis is within ``axis_tolerance`` (rad, either sign); a
    site's centre is the member nearest its members' mean (a real pair, never a point between
    two faces that are not there). Sites come most supported first."""
    pairs = unordered(pairs)
    n = len(pairs)
    if n == 0:
        return []
    c = pairs.centre
    # density: how many pairs lie within the radius with a similar axis (the leader order)
    d2 = ((c[:, None, :] - c[None, :, :]) ** 2).sum(-1)
    same_axis = np.abs(pairs.normal @ pairs.normal.T) >= np.cos(axis_tolerance)
    near = (d2 <= radius * radius) & same_axis
    order = np.argsort(-near.sum(1), kind="stable")
    free = np.ones(n, bool)
    sites = []
    for lead in order:
        if not free[lead]:
            continue
        members = np.flatnonzero(free & near[lead])
        free[members] = False
        mean = c[members].mean(0)
        rep = members[np.argmin(((c[members] - mean) ** 2).sum(1))]
        fa = np.unique(pairs.face_a[members], return_counts=True)
        fb = np.unique(pairs.face_b[members], return_counts=True)
        sites.append(GraspSite(face_a=int(fa[0][np.argmax(fa[1])]), face_b=int(fb[0][np.argmax(fb[1])]),
                               axis=pairs.normal[rep].copy(), centre=c[rep].copy(), width=float(pairs.width[rep]),
                               support=len(members)))
    return sorted(sites, key=lambda s: -s.support)
