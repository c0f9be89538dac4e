"""mesh: placement fields move a hand-made box where the documented order says, and old YAML
keeps its digest."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from rrg_cli.core.errors import ConfigError, MeshError
from rrg_cli.geometry.mesh import load_object_mesh, mesh_digest

from object_yaml import one_sentence, write_object

# a 1 × 2 × 3 cm box whose centre sits at (0.1, 0.2, 0.3) in the file
EXTENTS = np.array([0.01, 0.02, 0.03])
CENTRE = np.array([0.1, 0.2, 0.3])


def box_file(folder, scale=1.0, name="b.stl"):
    b = trimesh.creation.box(extents=EXTENTS * scale)
    b.apply_translation(CENTRE * scale)
    b.export(folder / name)
    return name


def placed(folder, fields: str, scale=1.0):
    name = box_file(folder, scale)
    cfg = write_object(folder, f"mesh: {{file: {name}, {fields}}}\n")
    return load_object_mesh(cfg), cfg


def test_units_mm_is_a_thousandth(tmp_path):
    m, _ = placed(tmp_path, "units: mm, origin: as_is", scale=1000.0)
    assert m.extents == pytest.approx(EXTENTS, abs=1e-6)
    assert m.bounds.mean(0) == pytest.approx(CENTRE, abs=1e-6)


def test_rotation_rpy_in_degrees_turns_the_box(tmp_path):
    # yaw 90°: x extent ↔ y extent; the centre turns about the file origin
    m, _ = placed(tmp_path, "rotation: {rpy_deg: [0, 0, 90]}, origin: as_is")
    assert m.extents == pytest.approx([0.02, 0.01, 0.03], abs=1e-6)
    assert m.bounds.mean(0) == pytest.approx([-0.2, 0.1, 0.3], abs=1e-6)


def test_rotation_quaternion_xyzw_matches_rpy(tmp_path):
    s = np.sqrt(0.5)
    q, _ = placed(tmp_path, f"rotation: {{quaternion: [{s}, 0, 0, {s}]}}, origin: as_is")  # 90° about x
    r, _ = placed(tmp_path, "rotation: {rpy_deg: [90, 0, 0]}, origin: as_is")
    assert q.bounds == pytest.approx(r.bounds, abs=1e-6)
    assert q.extents == pytest.approx([0.01, 0.03, 0.02], abs=1e-6)


def test_translation_is_applied_last_in_the_object_frame(tmp_path):
    m, _ = placed(tmp_path, "translation: [0.05, 0, 0.01]")
    # bottom_center first (box bottom centre at 0), then the shift
    assert m.bounds[0] == pytest.approx([0.05 - 0.005, -0.01, 0.01], abs=1e-6)


def test_origin_point_moves_to_zero(tmp_path):
    m, _ = placed(tmp_path, "origin: [0.1, 0.2, 0.285]")
    assert m.bounds[0] == pytest.approx([-0.005, -0.01, 0.0], abs=1e-6)


def test_origin_com_is_centroid_in_xy_at_the_bottom(tmp_path):
    # an L of two boxes: the bbox centre and the centroid differ
    a = trimesh.creation.box(extents=[0.04, 0.02, 0.02])
    b = trimesh.creation.box(extents=[0.02, 0.02, 0.02])
    b.apply_translation([0.03, 0.0, 0.0])
    trimesh.util.concatenate([a, b]).export(tmp_path / "l.stl")
    m = load_object_mesh(write_object(tmp_path, "mesh: {file: l.stl, origin: com}\n"))
    # two shells touching is not a closed mesh: the surface centroid, a's 0.004 m² at x 0 and
    # b's 0.0024 m² at x 0.03 (the volume centroid would be at x 0.01)
    cx = 0.0024 * 0.03 / (0.004 + 0.0024)
    assert m.bounds[0][0] == pytest.approx(-0.02 - cx, abs=1e-6)
    assert m.bounds[0][2] == pytest.approx(0.0, abs=1e-9)


def test_axis_through_replaces_the_origins_x_y(tmp_path):
    m, _ = placed(tmp_path, "axis: {through: [0.1, 0.195]}")
    assert m.bounds.mean(0)[:2] == pytest.approx([0.0, 0.005], abs=1e-6)
    assert m.bounds[0][2] == pytest.approx(0.0, abs=1e-9)  # the origin still decides z


def test_axis_cylinder_fits_an_open_scan_and_picks_parts_by_area(tmp_path):
    # a cylinder of radius 3 cm at (0.05, -0.02) with half its wall missing, and a small box
    cyl = trimesh.creation.cylinder(radius=0.03, height=0.1, sections=64)
    keep = (cyl.triangles_center[:, 0] > -0.01) | (np.abs(cyl.face_normals[:, 2]) > 0.5)
    cyl.update_faces(keep)
    cyl.apply_translation([0.05, -0.02, 0.05])
    small = trimesh.creation.box(extents=[0.02, 0.02, 0.02])
    small.apply_translation([0.2, 0.1, 0.01])
    trimesh.util.concatenate([cyl, small]).export(tmp_path / "scan.ply")
    m = load_object_mesh(write_object(tmp_path, "mesh: {file: scan.ply, axis: {cylinder: 0}}\n"))
    # the cylinder's axis is now the z axis: its wall is 3 cm from it
    wall = m.vertices[(np.abs(m.vertices[:, 2] - 0.05) < 0.049) & (m.vertices[:, 0] < 0.1)]
    assert np.hypot(wall[:, 0], wall[:, 1]) == pytest.approx(0.03, abs=1e-4)
    # part 1 is the box: its side-wall vertices fit a circle about its centre
    m1 = load_object_mesh(write_object(tmp_path, "mesh: {file: scan.ply, axis: {cylinder: 1}}\n"))
    assert m1.vertices.max(0)[0] == pytest.approx(0.01, abs=1e-6)


def test_stable_pose_lays_a_standing_box_on_its_largest_face(tmp_path):
    m, _ = placed(tmp_path, "stable_pose: true")
    assert sorted(m.extents) == pytest.approx(sorted(EXTENTS), abs=1e-6)
    assert m.extents[2] == pytest.approx(0.01, abs=1e-6)  # lying on the 2 × 3 cm face
    assert m.bounds[0][2] == pytest.approx(0.0, abs=1e-6)


def test_old_fields_keep_their_digest_and_new_fields_change_it(tmp_path):
    _, plain = placed(tmp_path, "scale: 1.0")
    base = mesh_digest(plain)
    # spelling out a newer field at its default does not change the digest
    _, same = placed(tmp_path, "units: m, translation: [0, 0, 0], stable_pose: false")
    assert mesh_digest(same) == base
    digests = {base}
    for fields in ("units: mm", "rotation: {rpy_deg: [0, 0, 90]}", "stable_pose: true", "origin: com",
                   "origin: [0, 0, 0]", "axis: {through: [0, 0]}", "translation: [0, 0, 0.01]"):
        _, cfg = placed(tmp_path, fields)
        digests.add(mesh_digest(cfg))
    assert len(digests) == 8


@pytest.mark.parametrize("fields, field", [
    ("rotation: {rpy_deg: [0, 0, 90], quaternion: [0, 0, 0, 1]}", "mesh.rotation"),
    ("rotation: {quaternion: [0, 0, 0, 0]}", "mesh.rotation"),
    ("axis: {}", "mesh.axis"),
    ("units: cm", "mesh.units"),
    ("axis: {cylinder: -1}", "mesh.axis.cylinder"),
    ("axis: {cylinder: true}", "mesh.axis.cylinder"),
    ("origin: center", "mesh.origin'"),
    ("origin: [0, 0, .nan]", "mesh.origin'"),
    ("origin: [0, 0]", "mesh.origin'"),
])
def test_bad_placement_fields_are_one_sentence_naming_the_field(tmp_path, fields, field):
    with pytest.raises(ConfigError) as exc:
        placed(tmp_path, fields)
    assert f"field '{field}" in str(exc.value) and one_sentence(str(exc.value))


def test_a_missing_part_names_the_field_and_the_range(tmp_path):
    with pytest.raises(MeshError, match=r"mesh\.axis\.cylinder.*from 0 to 0") as exc:
        placed(tmp_path, "axis: {cylinder: 3}")
    assert one_sentence(str(exc.value))


def test_cache_keys_read_a_mesh_without_placement_fields_as_before():
    # a YAML written before the placement fields keeps its calibration and trial keys
    from rrg_cli.core.object_config import load_object

    dump = load_object("powerdrill").key_dump(exclude={"folder"})
    assert set(dump["mesh"]) == {"file", "recipe", "scale", "up_axis", "origin"}
    assert "folder" not in dump and "wrts" in dump
