"""The collision hulls are a precompute artifact: made once, keyed by the mesh, and a trial's
world only reads them."""

import pytest

from backend_objects import box_config

pytestmark = pytest.mark.slow


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("RRG_CACHE", str(tmp_path / "cache"))


def ring_config():
    """A tape roll: concave, so it needs a decomposition."""
    return box_config(name="testring", mesh={"recipe": {"kind": "tube", "outer_radius": 0.05, "inner_radius": 0.038,
                                                        "height": 0.048}})


def test_precompute_makes_the_hulls_and_the_world_only_reads_them(monkeypatch):
    from rrg_cli.backends import precompute_collision
    from rrg_cli.backends.pybullet import PyBulletBackend, collision

    first = precompute_collision(ring_config())
    assert first.path is not None and not first.cached and first.hulls > 1
    again = precompute_collision(ring_config())
    assert again.cached and again.path == first.path and again.hulls == first.hulls

    def no_decomposition(mesh):
        raise AssertionError("the trial decomposed the mesh")

    monkeypatch.setattr(collision, "_decompose", no_decomposition)
    with PyBulletBackend(ring_config(), 0):
        pass  # built the world from the cached hulls


def test_a_convex_mesh_needs_no_artifact():
    from rrg_cli.backends import precompute_collision

    rec = precompute_collision(box_config())
    assert rec.path is None and rec.hulls == 1


def test_the_ring_s_hulls_keep_its_hole_open():
    """The physics collides the hulls, the belief's model the mesh: where they part, a finger
    the model sees pass strikes a wall in the world. Each hull's surface stays within 2.5 mm of
    the ring (V-HACD's reached 4 mm into the hole)."""
    import numpy as np
    import trimesh

    from rrg_cli.backends.pybullet.collision import collision_hulls
    from rrg_cli.geometry.mesh import load_object_mesh, mesh_digest

    cfg = ring_config()
    mesh = load_object_mesh(cfg)
    for v in collision_hulls(mesh, mesh_digest(cfg), cfg.name):
        points, _ = trimesh.sample.sample_surface(trimesh.convex.convex_hull(v), 500, seed=0)
        outside = -trimesh.proximity.signed_distance(mesh, points)
        assert outside.max() < 0.0025


def test_a_decomposition_stands_on_one_foot():
    """Pieces side by side on the table become one slab in their lowest 2 mm (one contact
    manifold instead of one per piece), with the same support polygon; above it the pieces
    are as they were; a single piece is left alone (collision.footed)."""
    import numpy as np
    import trimesh

    from rrg_cli.backends.pybullet.collision import FOOT, footed

    band = FOOT["band"]
    left = trimesh.creation.box([0.02, 0.04, 0.05]).vertices + [-0.02, 0.0, 0.025]
    right = trimesh.creation.box([0.02, 0.04, 0.03]).vertices + [0.02, 0.0, 0.015]
    top = trimesh.creation.box([0.06, 0.04, 0.01]).vertices + [0.0, 0.0, 0.06]
    out = footed([left, right, top])
    foot = trimesh.convex.convex_hull(out[0])
    assert np.allclose(foot.bounds, [[-0.03, -0.02, 0.0], [0.03, 0.02, band]])  # spans both feet
    assert len(out) == 4
    for v, h in zip(out[1:3], (0.05, 0.03)):
        assert v[:, 2].min() == pytest.approx(band) and v[:, 2].max() == pytest.approx(h)
    assert out[3] is top
    single = [left]
    assert footed(single) is single
