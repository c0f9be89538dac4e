"""App. C geometric simulation: a box checked by hand, and pruning that never loses a hit."""

import numpy as np
import pytest
import trimesh

from rrg_cli.core.hand_config import load_hand
from rrg_cli.core.pose import rpy_matrix, se3
from rrg_cli.geometry import sweep
from rrg_cli.geometry.hand import hand_model, hand_points

TOP_DOWN = rpy_matrix([np.pi, 0.0, 0.0])  # palm +z along world -z, thumb towards world -y


@pytest.fixture(scope="module")
def hand():
    return hand_model(load_hand())


@pytest.fixture(scope="module")
def box_scene():
    box = trimesh.creation.box([0.10, 0.06, 0.12])
    box.apply_translation([0, 0, 0.06])  # resting on the table, top at z = 0.12
    return sweep.ObjectScene(box)


def tip_reach(hand):
    """How far below the palm the open fingertips reach (palm frame +z)."""
    return float(hand_points(hand, 0.0, [0, 0, 0])[:, 2].max())


def test_top_down_onto_box_stops_at_first_fingertip_contact(hand, box_scene):
    wps = np.stack([se3(TOP_DOWN, [0, 0, 0.45]), se3(TOP_DOWN, [0, 0, 0.05])])
    r = sweep.simulate(box_scene, hand, wps, 0.0, False, 0.0, np.zeros((1, 3)))
    assert r.stop_chord[0] == 0
    # the palm stops exactly when the lowest hand point reaches the top face
    assert r.stop_pose[0, 2, 3] == pytest.approx(0.12 + tip_reach(hand), abs=1e-4)
    p = int(r.contact_point[0, 0])
    assert hand.sensor_names[hand.point_sensor[p]].endswith("_tip")
    assert r.contact_pos[0, 0, 2] == pytest.approx(0.12, abs=1e-4)
    np.testing.assert_allclose(r.contact_nrm[0, 0], [0, 0, 1], atol=1e-5)


def test_side_approach_hits_the_near_face_with_outward_normal(hand, box_scene):
    side = rpy_matrix([0.0, np.pi / 2, 0.0])  # palm +z along world +x
    wps = np.stack([se3(side, [-0.40, 0, 0.06]), se3(side, [-0.02, 0, 0.06])])
    # the object shifted by +3 cm: first contact 3 cm later along the path
    cells = np.array([[0.0, 0.0, 0.0], [0.03, 0.0, 0.0]])
    r = sweep.simulate(box_scene, hand, wps, 0.0, False, 0.0, cells)
    assert np.all(r.stop_chord == 0)
    np.testing.assert_allclose(r.contact_pos[:, 0, 0], [-0.05, -0.02], atol=1e-4)
    np.testing.assert_allclose(r.contact_nrm[:, 0], [[-1, 0, 0], [-1, 0, 0]], atol=1e-5)
    assert r.stop_pose[1, 0, 3] - r.stop_pose[0, 0, 3] == pytest.approx(0.03, abs=1e-4)


def test_missing_the_object_reaches_the_end(hand, box_scene):
    wps = np.stack([se3(TOP_DOWN, [0, 0, 0.45]), se3(TOP_DOWN, [0, 0, 0.05])])
    r = sweep.simulate(box_scene, hand, wps, 0.0, True, 0.0, np.array([[0.4, 0.0, 0.0]]))
    assert r.reached_end[0]
    assert np.all(r.contact_point[0] < 0)
    np.testing.assert_allclose(r.finger_angle[0], hand.config.links.max_angle)


def test_fingers_close_onto_the_box_sides(hand, box_scene):
    # palm just above a thin wall, fingers (whose open tips curl in to |y| ≈ 1.1 cm) straddling it
    wps = np.stack([se3(TOP_DOWN, [0, 0, 0.40]), se3(TOP_DOWN, [0, 0, 0.13])])
    narrow = trimesh.creation.box([0.08, 0.012, 0.12])  # a thin wall across F1/F2 and F3
    narrow.apply_translation([0, 0, 0.06])
    scene = sweep.ObjectScene(narrow)
    r = sweep.simulate(scene, hand, wps, 0.0, True, 0.0, np.zeros((1, 3)))
    assert r.reached_end[0]  # the open hand passes around the wall
    touched = r.contact_point[0, 1:] >= 0
    assert touched.all()
    # F3 sits at palm +y, which the top-down palm maps to world -y: it lands on the -y face
    np.testing.assert_allclose(r.contact_nrm[0, 3], [0, -1, 0], atol=1e-5)
    np.testing.assert_allclose(r.contact_nrm[0, 1:3], [[0, 1, 0], [0, 1, 0]], atol=1e-5)
    assert r.contact_pos[0, 3, 1] == pytest.approx(-0.006, abs=1e-4)
    assert np.all(r.finger_angle[0] < hand.config.links.max_angle)


def test_pruned_casting_finds_every_hit_of_the_full_ray_set(hand):
    rng = np.random.default_rng(3)
    mesh = trimesh.creation.icosphere(subdivisions=2, radius=0.05)
    mesh.apply_translation([0, 0, 0.05])
    scene = sweep.ObjectScene(mesh)
    wps = np.stack([se3(TOP_DOWN, [0.0, -0.2, 0.30]), se3(rpy_matrix([np.pi, 0.3, 0.5]), [0.0, 0.0, 0.08])])
    cells = np.column_stack([rng.uniform(-0.12, 0.12, 300), rng.uniform(-0.12, 0.12, 300), rng.uniform(-1, 1, 300)])
    r = sweep.simulate(scene, hand, wps, 0.0, False, 0.0, cells)
    # brute force: every point's every chord, no pruning
    local = hand_points(hand, 0.0, [0, 0, 0])
    first = np.full(len(cells), np.inf)
    for ci, ch in enumerate(sweep.arm_chords(wps)):
        pa = local @ ch.start[:3, :3].T + ch.start[:3, 3]
        pb = local @ ch.end[:3, :3].T + ch.end[:3, 3]
        oa = np.stack(sweep._to_cells(cells, pa), axis=-1)
        dv = np.stack(sweep._vec_to_cells(cells, pb - pa), axis=-1)
        L = np.maximum(np.linalg.norm(dv, axis=2), 1e-12)
        tri, d = scene.cast(oa.reshape(-1, 3), (dv / L[..., None]).reshape(-1, 3), L.ravel())
        hit = (tri.reshape(L.shape) >= 0).any(axis=1)
        first = np.where(np.isinf(first) & hit, ci, first)
    expect = np.where(np.isinf(first), -1, first).astype(int)
    np.testing.assert_array_equal(r.stop_chord, expect)


def test_arm_chords_rotate_then_translate():
    a = se3(np.eye(3), [0, 0, 0.3])
    b = se3(rpy_matrix([0, 0, 0.5]), [0.1, 0, 0.3])
    chords = sweep.arm_chords(np.stack([a, b]))
    assert [c.rotation for c in chords] == [True] * 4 + [False]
    np.testing.assert_allclose(chords[-2].end[:3, 3], a[:3, 3])  # rotation in place first
    np.testing.assert_allclose(chords[-1].end, b, atol=1e-12)
