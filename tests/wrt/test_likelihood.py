"""Observation likelihood over the belief grid (§3.8.3) on the hand-checkable box."""

import numpy as np
import pytest
import trimesh

from rrg_cli.core import pose
from rrg_cli.core.errors import ConfigError
from rrg_cli.core.hand_config import load_hand
from rrg_cli.core.observation import Contact, Observation
from rrg_cli.geometry.hand import hand_model
from rrg_cli.geometry.sdf import build_sdf, query
from rrg_cli.wrt.likelihood import (contact_loglik, observation_loglik, penetration_depth,
                                    swept_loglik)

EXT = np.array([0.10, 0.06, 0.12])  # the box: +x face at x = 0.05 in its own frame


@pytest.fixture(scope="module")
def sdf():
    m = trimesh.creation.box(extents=EXT)
    m.apply_translation([0, 0, EXT[2] / 2])
    return build_sdf(m, spacing=0.004, margin=0.05)


@pytest.fixture(scope="module")
def hand():
    return hand_model(load_hand())


def grid(n_xy=31, n_th=25, step=0.01, dth=0.1):
    g = (np.arange(n_xy) - n_xy // 2) * step
    t = (np.arange(n_th) - n_th // 2) * dth
    X, Y, T = np.meshgrid(g, g, t, indexing="ij")
    return np.stack([X, Y, T], -1).reshape(-1, 3)


def test_fingertip_contact_peaks_where_the_face_passes_through_it(sdf):
    cells = grid()
    # a fingertip touched the +x face of the box at the grid centre, normal +x
    pos, nrm = np.array([[0.05, 0.0, 0.06]]), np.array([[1.0, 0.0, 0.0]])
    ll = contact_loglik(sdf, cells, pos, nrm, np.array([0.0071]), np.array([0.5236])).reshape(31, 31, 25)
    # θ = 0 slice: the face passes through the contact for x = 0 and any |y| ≤ 3 cm
    zero = ll[:, :, 12]
    assert np.argmax(zero[:, 15]) == 15
    consistent = zero[15, 13:18]  # y ∈ [-2, 2] cm (at ±3 cm the contact sits on an edge)
    assert np.ptp(consistent) < 0.5
    # falls off across the face: a cm either way costs ~ (1 / 0.71)² / 2 ≈ 1
    assert zero[14, 15] < zero[15, 15] - 0.7 and zero[16, 15] < zero[15, 15] - 0.7
    assert zero[12, 15] < zero[15, 15] - 8 and zero[18, 15] < zero[15, 15] - 8
    # the best cells overall all put the face through the contact
    best = cells[np.argsort(ll.reshape(-1))[-5:]]
    face_x = pose.apply(best, np.array([0.05, 0.0, 0.06]))[:, 0]
    np.testing.assert_allclose(face_x, 0.05, atol=0.006)


def test_contact_normal_term_separates_the_faces(sdf):
    """Same location explained by the −x face (box shifted by 10 cm) has the wrong normal."""
    cells = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    pos, nrm = np.array([[0.05, 0.0, 0.06]]), np.array([[1.0, 0.0, 0.0]])
    ll = contact_loglik(sdf, cells, pos, nrm, np.array([0.005]), np.array([0.5236]))
    # both faces pass through the contact, the normal differs by π
    assert ll[0] - ll[1] == pytest.approx(0.5 * (np.pi / 0.5236) ** 2, rel=0.02)


def test_contacts_are_independent(sdf):
    cells = grid(11, 5)
    pos = np.array([[0.05, 0.0, 0.06], [0.0, 0.03, 0.06]])
    nrm = np.array([[1.0, 0, 0], [0, 1.0, 0]])
    ps, ns = np.array([0.007, 0.01]), np.array([0.52, 1.57])
    both = contact_loglik(sdf, cells, pos, nrm, ps, ns)
    one = sum(contact_loglik(sdf, cells, pos[i:i + 1], nrm[i:i + 1], ps[i:i + 1], ns[i:i + 1]) for i in range(2))
    np.testing.assert_allclose(both, one)


def test_swept_path_through_the_box_rules_its_cell_out(sdf):
    cells = grid()
    # a vertical line of points at world x = 0.10: inside the box only if it sits ≥ 5 cm to +x
    z = np.linspace(0.01, 0.11, 30)
    path = np.column_stack([np.full(30, 0.10), np.zeros(30), z])
    ll = swept_loglik(sdf, cells, path, 0.005).reshape(31, 31, 25)
    zero = ll[:, :, 12]
    # box shifted k cm along +x: the path is at x = 10 − k cm in its frame, depth min(5 − |x|, 3) cm
    k = np.arange(4, 16)
    depth = np.clip(np.minimum(0.05 - np.abs(0.10 - 0.01 * k), 0.03), 0, None)
    np.testing.assert_allclose(zero[15 + k, 15], -0.5 * (depth / 0.005) ** 2, atol=0.05)
    assert zero[15 + 10, 15] < -15  # the box centred on the path is ruled out
    assert zero[15, 15] == 0.0 and zero[15 + 4, 15] == 0.0  # the path misses these boxes
    assert zero[15 + 10, 15 + 4] == 0.0  # 4 cm aside in y: misses the 3 cm half-width
    assert np.all(ll <= 0.0)


def test_penetration_depth_matches_brute_force(sdf):
    rng = np.random.default_rng(3)
    cells = np.concatenate([grid(9, 5, 0.02, 0.3), rng.uniform([-0.1, -0.1, -3], [0.1, 0.1, 3], (300, 3))])
    pts = rng.uniform([-0.15, -0.15, -0.02], [0.15, 0.15, 0.14], (400, 3))
    d = penetration_depth(sdf, cells, pts)
    local = pose.apply(pose.inverse(cells)[:, None, :], pts[None])
    ref = np.maximum(0.0, -query(sdf, local.reshape(-1, 3))[0].reshape(len(cells), -1).min(axis=1))
    assert (ref > 0).mean() > 0.3
    np.testing.assert_allclose(d, ref, atol=1e-5)


def test_observation_combines_stages_and_sigmas(sdf, hand):
    cells = grid(11, 5)
    tip = hand.sensor_names[hand.sensor_index("f1_tip")]
    pad = "palm_pad.0"
    c1 = Contact(tip, np.array([0.05, 0.0, 0.06]), np.array([1.0, 0, 0]), stage=0)
    c2 = Contact(pad, np.array([0.0, 0.03, 0.06]), np.array([0, 1.0, 0]), stage=1)
    path = np.column_stack([np.full(10, 0.08), np.zeros(10), np.linspace(0.02, 0.1, 10)])
    obs = Observation(stop_pose=np.eye(4), contacts=(c1, c2), swept=np.concatenate([path, path + [0, 0.05, 0]]),
                      swept_stage=np.r_[np.zeros(10, int), np.ones(10, int)])
    prop = hand.config.proprioception_sigma
    tip_s, pad_s = hand.config.sensors.tip, hand.config.sensors.pad
    expect = contact_loglik(sdf, cells, np.array([c1.position, c2.position]), np.array([c1.normal, c2.normal]),
                            np.array([tip_s.position_sigma, pad_s.position_sigma]),
                            np.array([tip_s.normal_sigma, pad_s.normal_sigma]), prop)
    np.testing.assert_allclose(observation_loglik(sdf, hand, cells, obs, swept=False), expect)
    with_swept = observation_loglik(sdf, hand, cells, obs, swept=True)
    per_stage = swept_loglik(sdf, cells, path, prop) + swept_loglik(sdf, cells, path + [0, 0.05, 0], prop)
    np.testing.assert_allclose(with_swept, expect + per_stage)
    assert (per_stage < 0).any()


def test_unknown_sensor_is_a_clear_error(sdf, hand):
    obs = Observation(stop_pose=np.eye(4), contacts=(Contact("f9_tip", np.zeros(3), np.array([1.0, 0, 0])),))
    with pytest.raises(ConfigError, match="f9_tip"):
        observation_loglik(sdf, hand, grid(3, 1), obs, swept=False)


def test_stage_depths_in_one_pass_match_brute_force_per_stage(sdf):
    """One pass over labelled points equals each stage's brute-force deepest penetration."""
    from rrg_cli.wrt.likelihood import stage_penetration_depth
    rng = np.random.default_rng(5)
    cells = np.concatenate([grid(7, 5, 0.02, 0.3), rng.uniform([-0.1, -0.1, -3], [0.1, 0.1, 3], (200, 3))])
    pts = rng.uniform([-0.15, -0.15, -0.02], [0.15, 0.15, 0.14], (300, 3))
    stage = rng.choice([0, 2, 7], size=300)  # labels need not be contiguous
    labels, d = stage_penetration_depth(sdf, cells, pts, stage)
    assert list(labels) == [0, 2, 7] and d.shape == (len(cells), 3)
    local = pose.apply(pose.inverse(cells)[:, None, :], pts[None])
    field = query(sdf, local.reshape(-1, 3))[0].reshape(len(cells), -1)
    for j, lab in enumerate(labels):
        ref = np.maximum(0.0, -field[:, stage == lab].min(axis=1))
        assert (ref > 0).mean() > 0.2
        np.testing.assert_allclose(d[:, j], ref, atol=1e-5)


def test_an_unsensed_stop_favours_poses_where_the_hand_touches_the_object():
    import trimesh

    from rrg_cli.geometry.sdf import build_sdf
    from rrg_cli.wrt.likelihood import stop_loglik

    box = trimesh.creation.box([0.10, 0.06, 0.12])
    box.apply_translation([0, 0, 0.06])
    sdf = build_sdf(box, 0.004, 0.08)
    # hand points resting on the box top (z = 0.12) around x = 0.03
    points = np.array([[0.03, 0.0, 0.121], [0.05, 0.02, 0.13], [0.01, -0.02, 0.14]])
    cells = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.2, 0.0, 0.0], [0.0, 0.0, 0.5]])
    ll = stop_loglik(sdf, cells, points, 0.005)
    assert ll[0] > -0.5  # a point is on the top face
    assert ll[1] > -0.5  # still under the points
    assert ll[2] < -30  # the object is 10 cm away from every point
    assert ll[3] > -0.5  # turning about z keeps the top under the points


def _trilinear_normals(sdf, pts):
    """The SDF's normal field trilinearly interpolated and normalised at object-frame points."""
    from scipy.ndimage import map_coordinates

    u = (np.clip(pts, sdf.origin, sdf.upper) - sdf.origin) / sdf.spacing
    n = np.stack([map_coordinates(sdf.normals[..., a].astype(float), u.T, order=1, mode="nearest")
                  for a in range(3)], axis=1)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def test_contact_distance_terms_equal_their_numpy_definition(sdf):
    """The compiled kernel against §3.8.3 case 2 written with geometry.sdf.query (contacts
    without normal information: the closest surface point alone)."""
    rng = np.random.default_rng(2)
    cells = grid(n_xy=9, n_th=7, step=0.03, dth=0.4)
    pos = rng.uniform([-0.2, -0.2, -0.05], [0.2, 0.2, 0.25], size=(4, 3))  # some off the field's box
    ps = np.array([0.005, 0.01, 0.007, 0.02])
    local = pose.apply(pose.inverse(cells)[:, None, :], pos[None])
    dist = query(sdf, local.reshape(-1, 3))[0].reshape(len(cells), 4)

    def logn(x, s):
        return -0.5 * (x / s) ** 2 - np.log(s) - 0.5 * np.log(2 * np.pi)

    expect = logn(dist, ps).sum(axis=1)
    np.testing.assert_allclose(contact_loglik(sdf, cells, pos, np.zeros((4, 3)), ps, np.ones(4)), expect,
                               rtol=1e-10, atol=1e-9)


def test_contact_normal_term_on_a_face(sdf):
    """Mid-face, the closest point's normal is the face's: the angle term is the sensed
    normal's tilt from it."""
    cells = np.zeros((1, 3))
    tilt = 0.4
    pos, nrm = np.array([[0.05, 0.0, 0.06]]), np.array([[np.cos(tilt), np.sin(tilt), 0.0]])
    with_n = contact_loglik(sdf, cells, pos, nrm, np.array([0.005]), np.array([0.5]))
    without = contact_loglik(sdf, cells, pos, np.zeros((1, 3)), np.array([0.005]), np.array([0.5]))
    expect = -0.5 * (tilt / 0.5) ** 2 - np.log(0.5) - 0.5 * np.log(2 * np.pi)
    assert with_n[0] - without[0] == pytest.approx(expect, abs=1e-3)


def test_a_contact_near_an_edge_is_explained_by_the_face_its_normal_names(sdf):
    """Fig. 3-6 c, d: a contact just inside the box's top near its −x side, sensed normal up.
    The closest face is the side (normal −x, 90° off); the top, a little farther, has the
    sensed normal: the likelihood is the top's, not the nearest-face approximation's."""
    cells = np.zeros((1, 3))
    pos, nrm = np.array([[-0.047, 0.0, 0.115]]), np.array([[0.0, 0.0, 1.0]])  # 3 mm in from −x, 5 mm below the top
    sl, sn = 0.005, 0.5236
    got = contact_loglik(sdf, cells, pos, nrm, np.array([sl]), np.array([sn]))[0]

    def logn(x, s):
        return -0.5 * (x / s) ** 2 - np.log(s) - 0.5 * np.log(2 * np.pi)

    top = logn(0.005, sl) + logn(0.0, sn)  # 5 mm to the top face, its normal the sensed one
    nearest = logn(0.003, sl) + logn(np.pi / 2, sn)  # 3 mm to the side, 90° off
    # (the field's normals, 4 mm voxels here, blend the two faces within a voxel of the edge)
    assert top - 0.6 <= got <= top + 1e-9
    assert got > nearest + 3.0


def test_a_contact_read_past_a_faces_end_is_explained_by_that_face(sdf):
    """A fingertip flat on the box's −x side with its true point at the side's top edge: noise
    puts the reading 4 mm above the top, on the side's plane, sensed normal −x. The closest
    surface point is the edge, whose normal is 45°–90° off; the side beside it, 4 mm down, has
    the sensed normal. Scored as the side's point (4 mm of position error, no angle), the
    poses that put the edge at the true contact are not ruled out by the noise (in PyBullet
    they lost 5–7 nats a reading, and repeated goal grasps drove the box's belief 2 cm off)."""
    cells = np.zeros((1, 3))
    top = EXT[2]
    pos, nrm = np.array([[-EXT[0] / 2, 0.0, top + 0.004]]), np.array([[-1.0, 0.0, 0.0]])
    sl, sn = 0.005, 0.5236
    got = contact_loglik(sdf, cells, pos, nrm, np.array([sl]), np.array([sn]))[0]

    def logn(x, s):
        return -0.5 * (x / s) ** 2 - np.log(s) - 0.5 * np.log(2 * np.pi)

    side = logn(0.004, sl) + logn(0.0, sn)
    edge = logn(0.004, sl) + logn(np.pi / 4, sn)  # the edge's normal at best halfway round
    # the slide is scored in full, 2 mm past the edge into the field's blend of the normals
    assert logn(0.006, sl) + logn(0.35, sn) - 1e-9 <= got <= side + 1e-9
    assert got > edge + 0.5
    # far past the end (beyond the search's reach) it stays ruled out
    far = contact_loglik(sdf, cells, pos + [0.0, 0.0, 0.04], nrm, np.array([sl]), np.array([sn]))[0]
    assert far < logn(0.03, sl)


def test_shared_offset_loglik_equals_the_joint_gaussian(sdf):
    """One proprioception offset o for all contacts: d = N·o + η, d ~ N(0, D + σ_p² N Nᵀ),
    written out densely with geometry.sdf.query's distances and normals."""
    rng = np.random.default_rng(5)
    cells = grid(n_xy=7, n_th=5, step=0.01, dth=0.2)
    pos = np.array([[0.05, 0.0, 0.06], [0.052, 0.02, 0.05], [-0.049, -0.01, 0.07]])
    nrm = np.zeros((3, 3))  # no normal terms: the distances alone
    ps, prop = np.array([0.005, 0.01, 0.005]), 0.005
    local = pose.apply(pose.inverse(cells)[:, None, :], pos[None]).reshape(-1, 3)
    dist = query(sdf, local)[0].reshape(len(cells), 3)
    surf_n = _trilinear_normals(sdf, local).reshape(len(cells), 3, 3)
    expect = []
    for d, N in zip(dist, surf_n):
        cov = np.diag(ps**2) + prop**2 * N @ N.T
        _, logdet = np.linalg.slogdet(cov)
        expect.append(-0.5 * d @ np.linalg.solve(cov, d) - 0.5 * logdet - 1.5 * np.log(2 * np.pi))
    got = contact_loglik(sdf, cells, pos, nrm, ps, np.ones(3), prop)
    np.testing.assert_allclose(got, expect, rtol=1e-6, atol=1e-6)
    assert rng is not None


def test_contacts_on_one_face_share_the_hands_offset(sdf):
    """Three tips on the +x face: independent errors would pin x to σ/√3; one shared offset
    keeps the posterior's x spread at least the proprioception σ (§4.1.2)."""
    xs = (np.arange(41) - 20) * 0.001
    cells = np.column_stack([xs, np.zeros(41), np.zeros(41)])
    pos = np.array([[0.05, -0.005, 0.04], [0.05, 0.0, 0.06], [0.05, 0.005, 0.08]])  # mid-face
    nrm = np.zeros((3, 3))
    tip, prop = 0.005, 0.005

    def std(ll):
        w = np.exp(ll - ll.max())
        w /= w.sum()
        return float(np.sqrt(w @ xs**2 - (w @ xs) ** 2))

    shared = std(contact_loglik(sdf, cells, pos, nrm, np.full(3, tip), np.ones(3), prop))
    independent = std(contact_loglik(sdf, cells, pos, nrm, np.full(3, np.hypot(tip, prop)), np.ones(3)))
    assert shared == pytest.approx(np.sqrt(prop**2 + tip**2 / 3), rel=0.05)
    assert independent == pytest.approx(np.hypot(tip, prop) / np.sqrt(3), rel=0.05)
    assert shared > 1.4 * independent


def _posterior(prior, ll):
    w = np.where(np.isfinite(ll), prior * np.exp(np.where(np.isfinite(ll), ll, 0.0) - ll[np.isfinite(ll)].max()), 0.0)
    return w / w.sum()


def test_focused_swept_path_gives_the_same_posterior(sdf, hand):
    """Evaluating the swept path only where prior × contact evidence matters loses nothing."""
    cells = grid(21, 9, 0.01, 0.2)
    tip = hand.sensor_names[hand.sensor_index("f1_tip")]
    c1 = Contact(tip, np.array([0.05, 0.0, 0.06]), np.array([1.0, 0, 0]), stage=0)
    path = np.column_stack([np.full(20, 0.07), np.linspace(-0.1, 0.1, 20), np.full(20, 0.06)])
    obs = Observation(stop_pose=np.eye(4), contacts=(c1,), swept=path, swept_stage=np.zeros(20, int))
    prior = np.exp(-0.5 * ((cells[:, :2] / 0.03) ** 2).sum(axis=1) - 0.5 * (cells[:, 2] / 0.5) ** 2)
    prior /= prior.sum()
    full = observation_loglik(sdf, hand, cells, obs, swept=True)
    focused = observation_loglik(sdf, hand, cells, obs, swept=True, prior=prior)
    assert np.isinf(focused).any() and np.isfinite(focused).sum() < len(cells)  # it did skip cells
    np.testing.assert_allclose(_posterior(prior, focused), _posterior(prior, full), atol=1e-12)


def test_focus_falls_back_when_the_swept_path_rules_out_the_focus(sdf, hand):
    cells = grid(21, 9, 0.01, 0.2)
    # the prior is sharp at the centre with a floor 44 nats down (outside the focus), and
    # the arm and a finger both swept a square through every pose near the centre
    g = np.linspace(-0.06, 0.06, 25)
    sq = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    square = np.column_stack([sq, np.full(len(sq), 0.06)])
    obs = Observation(stop_pose=np.eye(4), swept=np.concatenate([square, square]),
                      swept_stage=np.r_[np.zeros(len(sq), int), np.ones(len(sq), int)], reached_end=True)
    prior = np.exp(-0.5 * ((cells[:, :2] / 0.004) ** 2).sum(axis=1)) + 1e-19
    prior /= prior.sum()
    full = observation_loglik(sdf, hand, cells, obs, swept=True)
    focused = observation_loglik(sdf, hand, cells, obs, swept=True, prior=prior)
    np.testing.assert_allclose(focused, full)  # every cell was evaluated


def test_a_predicted_contact_that_did_not_happen_weighs_the_cell_down():
    """The arm reached its end and finger 1 closed on nothing: cells whose stored simulation
    stops the arm, or lands a sensor of finger 1, are weighed down; the lookup is by the
    relative pose e⁻¹·w, whatever e the WRT ran at."""
    from types import SimpleNamespace

    from rrg_cli.core.object_config import GridSpec
    from rrg_cli.core.observation import Observation
    from rrg_cli.wrt.likelihood import MISSED_CONTACT_NATS, missed_contact_loglik
    from rrg_cli.wrt.omega import grid_poses

    grid = GridSpec(shape=(5, 5, 3), spacing=(0.01, 0.01, 0.1))
    e0 = np.array([0.1, 0.0, 0.0])
    m = 75
    cp = np.full((m, 4), -1)
    sensor = np.full((m, 4), -1)
    cp[12, 0] = 5  # the middle cell: the arm stops on the object
    cp[13, 1], sensor[13, 1] = 40, 7  # the next one: finger 1 lands with a sensor
    table = SimpleNamespace(e0=e0, grid=grid, contact_point=cp, sensor=sensor)
    e = np.array([-0.2, 0.3, 1.0])  # the WRT ran elsewhere: the same relative poses about e
    rel = pose.rel(e0, grid_poses(grid, e0))
    cells = pose.compose(e, rel)
    obs = Observation(stop_pose=np.eye(4), reached_end=True)
    ll = missed_contact_loglik(table, cells, e, obs)
    assert ll[12] == -MISSED_CONTACT_NATS and ll[13] == -MISSED_CONTACT_NATS
    assert np.count_nonzero(ll) == 2
    # a contact on finger 1's stage seen: only the arm's prediction weighs
    seen = Observation(stop_pose=np.eye(4), reached_end=True, contacts=(Contact("f1_tip", np.zeros(3), np.ones(3), 1),))
    ll = missed_contact_loglik(table, cells, e, seen)
    assert ll[12] == -MISSED_CONTACT_NATS and ll[13] == 0.0


@pytest.fixture(scope="module")
def handle_sdf():
    # a 1 cm thin handle, 10 cm wide (y) and tall, standing at the object's origin
    m = trimesh.creation.box(extents=(0.01, 0.10, 0.10))
    m.apply_translation([0, 0, 0.05])
    return build_sdf(m, spacing=0.002, margin=0.03)


def _crossing(n_xy=41, step=0.005):
    """A finger path crossing the handle along x at 5 cm height, sampled every 5 mm, and a
    one-slice grid of object poses about the origin."""
    path = np.column_stack([np.arange(-0.05, 0.0501, 0.005), np.zeros(21), np.full(21, 0.05)])
    obs = Observation(stop_pose=np.eye(4), swept=path, swept_stage=np.zeros(len(path), int), reached_end=True)
    return grid(n_xy, 1, step), obs, ((n_xy, n_xy, 1), (step, step, 0.1))


def test_the_sampled_swept_path_rules_out_a_handle_the_finger_crosses(handle_sdf, hand):
    cells, obs, g = _crossing()
    centre = np.flatnonzero(np.all(cells == 0, axis=1))[0]
    aside = np.flatnonzero(np.all(np.isclose(cells, [0.0, 0.09, 0.0]), axis=1))[0]  # the handle 9 cm off in y
    deepest = observation_loglik(handle_sdf, hand, cells, obs, swept=True)
    sampled = observation_loglik(handle_sdf, hand, cells, obs, swept=True, swept_path="sampled", grid=g)
    # the deepest point of a path through a 1 cm handle is at most 5 mm in: about one σ_p
    assert deepest[centre] > -1.0
    assert sampled[centre] < -10.0  # no shift of about σ_p frees a path that crosses it
    assert deepest[aside] == 0.0 and sampled[aside] == 0.0


def test_the_focused_sampled_swept_path_gives_the_same_posterior(handle_sdf, hand):
    cells, obs, g = _crossing(31)  # ±7.5 cm
    prior = np.exp(-0.5 * ((cells[:, :2] / 0.01) ** 2).sum(axis=1))
    prior /= prior.sum()
    full = observation_loglik(handle_sdf, hand, cells, obs, swept=True, swept_path="sampled", grid=g)
    focused = observation_loglik(handle_sdf, hand, cells, obs, swept=True, prior=prior, swept_path="sampled", grid=g)
    np.testing.assert_allclose(_posterior(prior, focused), _posterior(prior, full), atol=1e-12)


def test_the_sampled_swept_path_needs_the_whole_grid(handle_sdf, hand):
    cells, obs, g = _crossing()
    with pytest.raises(ValueError, match="whole grid"):
        observation_loglik(handle_sdf, hand, cells[:10], obs, swept=True, swept_path="sampled", grid=g)
