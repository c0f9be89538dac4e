"""Antipodal face pairs (§3.10.4): found across parallel faces only, as wide as the hand spans."""

from __future__ import annotations

import numpy as np
import trimesh

from rrg_cli.geometry import face_pairs as fp
from rrg_cli.geometry.sweep import ObjectScene


def _pairs(mesh, max_width, count=1500):
    pts, tri = fp.sample_surface(mesh, count, np.random.default_rng(0))
    return fp.antipodal_pairs(ObjectScene(mesh), pts, tri, 0.01, max_width)


def test_a_box_pairs_only_its_parallel_faces_within_the_span():
    box = trimesh.creation.box((0.05, 0.08, 0.21))
    pairs = _pairs(box, 0.16)
    axes = np.abs(np.round(pairs.normal, 6))
    assert set(map(tuple, np.unique(axes, axis=0))) == {(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)}
    assert np.allclose(np.sort(np.unique(np.round(pairs.width, 4))), [0.05, 0.08])
    na = np.array([fp.face_normal(box, a) for a in pairs.face_a])
    nb = np.array([fp.face_normal(box, b) for b in pairs.face_b])
    assert (np.einsum("ij,ij->i", na, nb) < -0.99).all()
    # the 21 cm top-bottom pair is parallel too: only its width kept it out
    assert (np.abs(_pairs(box, 0.3).normal[:, 2]) > 0.99).any()


def test_non_parallel_faces_make_no_pair():
    # a triangular prism lying on a side: its three side faces meet at 60°, only the two end
    # triangles are parallel
    prism = trimesh.creation.extrude_triangulation(
        np.array([[0.0, 0.0], [0.06, 0.0], [0.03, 0.052]]), np.array([[0, 1, 2]]), height=0.08)
    pairs = _pairs(prism, 0.16)
    assert len(pairs) > 0 and (np.abs(np.abs(pairs.normal[:, 2]) - 1) < 1e-6).all()
    assert np.allclose(pairs.width, 0.08)


def test_sites_merge_pairs_of_the_same_faces():
    box = trimesh.creation.box((0.05, 0.08, 0.21))
    sites = fp.grasp_sites(_pairs(box, 0.16), radius=0.03)
    assert {tuple(sorted((s.face_a, s.face_b))) for s in sites} == {
        tuple(sorted((fp.face_labels(box)[np.argmax(box.face_normals @ n)],
                      fp.face_labels(box)[np.argmax(-box.face_normals @ n)]))) for n in np.eye(3)[:2]}
    assert sum(s.support for s in sites) == len(_pairs(box, 0.16))
