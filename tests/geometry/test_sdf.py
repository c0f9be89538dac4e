"""The signed-distance field: a box against its analytic distance, normals, open meshes, cache."""

import warnings

import numpy as np
import pytest
import trimesh

from rrg_cli.geometry.sdf import build_sdf, query
from rrg_cli.store.h5 import CacheMissWarning
from rrg_cli.store.sdf_cache import load_or_build_sdf, sdf_key
from rrg_cli.store.h5 import artifact_path

EXT = np.array([0.10, 0.06, 0.12])


def box_mesh():
    m = trimesh.creation.box(extents=EXT)
    m.apply_translation([0, 0, EXT[2] / 2])  # resting on the table, z in [0, 0.12]
    return m


def box_distance(p):
    """Exact signed distance to the box [-a, a] × [-b, b] × [0, 2c]."""
    h = EXT / 2
    q = np.abs(p - np.array([0, 0, h[2]])) - h
    outside = np.linalg.norm(np.maximum(q, 0), axis=1)
    inside = np.minimum(q.max(axis=1), 0)
    return outside + inside


@pytest.fixture(scope="module")
def box_sdf():
    return build_sdf(box_mesh(), spacing=0.004, margin=0.05)


def test_box_distance_matches_analytic_inside_and_outside(box_sdf):
    rng = np.random.default_rng(1)
    p = rng.uniform([-0.09, -0.07, -0.04], [0.09, 0.07, 0.16], size=(4000, 3))
    d, _ = query(box_sdf, p)
    ref = box_distance(p)
    assert (ref < 0).sum() > 300 and (ref > 0).sum() > 300
    assert np.abs(d - ref).max() < box_sdf.spacing  # within a voxel
    assert np.all(np.sign(d[np.abs(ref) > box_sdf.spacing]) == np.sign(ref[np.abs(ref) > box_sdf.spacing]))


def test_far_points_outside_the_box_stay_far(box_sdf):
    d, _ = query(box_sdf, np.array([[1.0, 0.0, 0.06], [0.0, -2.0, 0.06]]))
    np.testing.assert_allclose(d, [0.95, 1.97], atol=box_sdf.spacing)


def test_face_normals_point_outward(box_sdf):
    p = np.array([[0.05, 0.0, 0.06], [0.052, 0.01, 0.04], [0.045, 0.0, 0.06],  # +x face, out and in
                  [0.0, -0.03, 0.06], [0.0, 0.0, 0.122], [0.01, 0.0, 0.0]])
    _, n = query(box_sdf, p)
    expect = np.array([[1, 0, 0], [1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    np.testing.assert_allclose(n, expect, atol=1e-6)


def test_non_watertight_two_part_mesh_gets_sensible_signs():
    box = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
    open_box = trimesh.Trimesh(box.vertices, box.faces[box.face_normals[:, 2] < 0.5])  # no lid
    ball = trimesh.creation.icosphere(3, radius=0.03)
    ball.apply_translation([0.15, 0, 0])
    mesh = trimesh.util.concatenate([open_box, ball])
    assert not mesh.is_watertight
    sdf = build_sdf(mesh, spacing=0.004, margin=0.04)
    d, _ = query(sdf, np.array([[0, 0, 0], [0, 0, 0.03], [0.15, 0, 0], [0.09, 0, 0], [0, 0, 0.09], [0.25, 0, 0]]))
    assert d[0] < -0.04 and d[1] < -0.01  # inside the open box, even just under the missing lid
    assert d[2] < -0.025  # inside the ball
    assert d[3] > 0.03 and d[4] > 0.03 and d[5] > 0.06  # between the parts, above the lid, beyond
    # magnitudes are true distances (not scaled by the winding number)
    np.testing.assert_allclose(d[0], -0.05, atol=0.004)


def test_corrupt_cache_file_is_rebuilt(tmp_path, monkeypatch):
    monkeypatch.setenv("RRG_CACHE", str(tmp_path))
    mesh = box_mesh()
    first = load_or_build_sdf(mesh, "digest-box", 0.008, 0.02)
    path = artifact_path("sdf", sdf_key("digest-box", 0.008, 0.02))
    assert path.exists()
    again = load_or_build_sdf(mesh, "digest-box", 0.008, 0.02)  # a hit
    np.testing.assert_array_equal(again.values, first.values)
    np.testing.assert_allclose(again.origin, first.origin)
    path.write_bytes(b"not an hdf5 file")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rebuilt = load_or_build_sdf(mesh, "digest-box", 0.008, 0.02)
    assert any(issubclass(w.category, CacheMissWarning) for w in caught)
    np.testing.assert_array_equal(rebuilt.values, first.values)
    assert load_or_build_sdf(mesh, "digest-box", 0.008, 0.02).shape == first.shape  # file is valid again


def test_mesh_in_millimetres_is_a_clear_error():
    from rrg_cli.core.errors import MeshError

    big = box_mesh()
    big.apply_scale(1000.0)
    with pytest.raises(MeshError, match="scale"):
        build_sdf(big)
