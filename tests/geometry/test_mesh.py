"""Mesh loading: files of every format, scans as they are, placement, digests, cache, errors."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from rrg_cli.core.errors import MeshError
from rrg_cli.core.object_config import load_object
from rrg_cli.geometry import mesh as meshmod
from rrg_cli.geometry.mesh import clear_mesh_cache, load_object_mesh, mesh_digest


from object_yaml import one_sentence, write_object


def test_scanned_object_loads(scanned_object_dir):
    cfg = load_object(scanned_object_dir)
    m = load_object_mesh(cfg)
    assert not m.is_watertight  # taken as it is, not repaired
    assert m.body_count >= 2
    lo, hi = m.bounds
    # mm → m, +y up → +z up, bbox bottom-centre at the origin
    assert lo[2] == pytest.approx(0.0, abs=1e-9)
    assert (lo[:2] + hi[:2]) / 2 == pytest.approx([0.0, 0.0], abs=1e-9)
    assert hi[2] == pytest.approx(0.100, abs=0.003)  # the cylinder is 100 mm tall
    assert hi[0] - lo[0] == pytest.approx(0.033 + 0.066, abs=0.003)  # cylinder plus blob along x


@pytest.mark.parametrize("ext", ["obj", "stl", "ply", "glb", "off"])
def test_every_format_loads_the_same_shape(tmp_path, ext):
    box = trimesh.creation.box(extents=[40.0, 60.0, 80.0])
    box.export(tmp_path / f"m.{ext}")
    cfg = write_object(tmp_path, f"mesh: {{file: m.{ext}, scale: 0.001}}\n")
    m = load_object_mesh(cfg)
    assert m.extents == pytest.approx([0.04, 0.06, 0.08], abs=1e-6)
    assert m.bounds[0] == pytest.approx([-0.02, -0.03, 0.0], abs=1e-6)


def test_multi_part_glb_scene_is_concatenated(tmp_path):
    a = trimesh.creation.box(extents=[0.02, 0.02, 0.02])
    b = trimesh.creation.box(extents=[0.02, 0.02, 0.02])
    b.apply_translation([0.1, 0, 0])
    trimesh.Scene({"a": a, "b": b}).export(tmp_path / "two.glb")
    m = load_object_mesh(write_object(tmp_path, "mesh: {file: two.glb}\n"))
    assert len(m.faces) == 24 and m.body_count == 2
    assert m.extents[0] == pytest.approx(0.12)


@pytest.mark.parametrize(
    "up, expect",
    [("+z", [0.01, 0.02, 0.03]), ("+y", [0.01, 0.03, 0.02]), ("-x", [0.03, 0.02, 0.01]), ("-z", [0.01, 0.02, 0.03])],
)
def test_up_axis_turns_that_axis_to_z(tmp_path, up, expect):
    trimesh.creation.box(extents=[0.01, 0.02, 0.03]).export(tmp_path / "b.stl")
    m = load_object_mesh(write_object(tmp_path, f'mesh: {{file: b.stl, up_axis: "{up}"}}\n'))
    assert m.extents == pytest.approx(expect, abs=1e-9)


def test_origin_as_is_keeps_file_coordinates(tmp_path):
    box = trimesh.creation.box(extents=[0.02, 0.02, 0.02])
    box.apply_translation([0.5, 0.0, 0.01])
    box.export(tmp_path / "b.stl")
    m = load_object_mesh(write_object(tmp_path, "mesh: {file: b.stl, origin: as_is}\n"))
    assert m.bounds[0] == pytest.approx([0.49, -0.01, 0.0])


def test_degenerate_faces_dropped_nothing_else(tmp_path):
    box = trimesh.creation.box(extents=[0.02, 0.02, 0.02])
    v = np.vstack([box.vertices, [[0.0, 0.0, 0.0]]])
    f = np.vstack([box.faces, [[0, 0, 1], [2, 2, 2]]])  # two zero-area triangles
    trimesh.Trimesh(v, f, process=False).export(tmp_path / "d.obj")
    m = load_object_mesh(write_object(tmp_path, "mesh: {file: d.obj}\n"))
    assert len(m.faces) == 12 and m.is_watertight


def test_digest_follows_exactly_the_inputs(tmp_path):
    trimesh.creation.box(extents=[0.02, 0.02, 0.02]).export(tmp_path / "b.stl")
    base = mesh_digest(write_object(tmp_path, "mesh: {file: b.stl}\n"))
    assert mesh_digest(write_object(tmp_path, "mesh: {file: b.stl}\n")) == base
    assert mesh_digest(write_object(tmp_path, "mesh: {file: b.stl, scale: 2.0}\n")) != base
    assert mesh_digest(write_object(tmp_path, 'mesh: {file: b.stl, up_axis: "+y"}\n')) != base
    assert mesh_digest(write_object(tmp_path, "mesh: {file: b.stl, origin: as_is}\n")) != base
    # other fields of object.yaml do not enter the mesh digest
    cfg = write_object(tmp_path, "mesh: {file: b.stl}\n")
    assert mesh_digest(cfg.model_copy(update={"mass": 9.0, "friction": 0.1})) == base
    # new file content → new digest (same path, same size)
    trimesh.creation.box(extents=[0.02, 0.02, 0.03]).export(tmp_path / "b.stl")
    assert mesh_digest(write_object(tmp_path, "mesh: {file: b.stl}\n")) != base


def test_recipe_digest_is_canonical(tmp_path):
    a = write_object(tmp_path, "mesh: {recipe: {kind: box, size: [0.1, 0.2, 0.3]}}\n")
    b = write_object(tmp_path, "mesh: {recipe: {size: [0.1, 0.2, 0.3], kind: box}}\n")
    c = write_object(tmp_path, "mesh: {recipe: {kind: box, size: [0.1, 0.2, 0.31]}}\n")
    assert mesh_digest(a) == mesh_digest(b) != mesh_digest(c)


def test_in_process_cache_reuses_and_returns_copies(tmp_path, monkeypatch):
    clear_mesh_cache()
    cfg = write_object(tmp_path, "mesh: {recipe: {kind: cylinder, radius: 0.03, height: 0.1}}\n")
    builds = []
    real = meshmod._build
    monkeypatch.setattr(meshmod, "_build", lambda c: builds.append(1) or real(c))
    m1 = load_object_mesh(cfg)
    m1.apply_translation([1.0, 0, 0])  # a caller's edit must not reach the cache
    m2 = load_object_mesh(cfg)
    assert len(builds) == 1
    assert m2.bounds[0][0] == pytest.approx(-0.03, abs=1e-3)


@pytest.mark.parametrize(
    "setup, mesh_block, field",
    [
        (None, "mesh: {file: nothere.ply}\n", "mesh.file"),
        ("garbage", "mesh: {file: bad.stl}\n", "mesh.file"),
        ("garbage", "mesh: {file: bad.glb}\n", "mesh.file"),
        ("empty", "mesh: {file: empty.obj}\n", "mesh.file"),
        ("points", "mesh: {file: cloud.ply}\n", "mesh.file"),
        (None, "mesh: {file: model.fbx}\n", "mesh.file"),
        (None, "mesh: {recipe: {kind: blob}}\n", "mesh.recipe.kind"),
        (None, "mesh: {recipe: {kind: box, size: [0.1, -0.2, 0.3]}}\n", "mesh.recipe.size"),
        (None, "mesh: {recipe: {kind: cylinder, radius: 0.03, hieght: 0.1}}\n", "mesh.recipe.hieght"),
        (None, "mesh: {recipe: {kind: cylinder, radius: 0.03}}\n", "mesh.recipe.height"),
        (None, "mesh: {recipe: {kind: cylinder, radius: abc, height: 0.1}}\n", "mesh.recipe.radius"),
    ],
)
def test_mesh_errors_are_one_sentence_naming_yaml_and_field(tmp_path, setup, mesh_block, field):
    if setup == "garbage":
        for name in ("bad.stl", "bad.glb"):
            (tmp_path / name).write_bytes(b"solid?\x00\x01\x02 this is not a mesh" * 7)
    elif setup == "empty":
        (tmp_path / "empty.obj").write_text("# no geometry\n")
    elif setup == "points":
        trimesh.PointCloud(np.random.default_rng(0).random((50, 3))).export(tmp_path / "cloud.ply")
    cfg = write_object(tmp_path, mesh_block)
    clear_mesh_cache()
    with pytest.raises(MeshError) as err:
        load_object_mesh(cfg)
    msg = str(err.value)
    assert one_sentence(msg), msg
    assert "object.yaml" in msg and f"'{field}'" in msg, msg
