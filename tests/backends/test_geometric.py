"""The geometric backend: App. C outcomes at the true pose, noise of §4.1.2–§4.1.3."""

import numpy as np
import pytest
import trimesh

from rrg_cli.backends import make_backend
from rrg_cli.backends.geometric import GeometricBackend
from rrg_cli.backends.noise import perturb_directions
from rrg_cli.backends.swept import densify_poses, points_along
from rrg_cli.core.errors import RrgError
from rrg_cli.core.hand_config import load_hand
from rrg_cli.geometry.hand import hand_model
from rrg_cli.geometry.mesh import load_object_mesh
from rrg_cli.core.pose import rpy_matrix, se3

from backend_objects import block_config, quiet_hand


def test_grasp_at_the_true_pose_succeeds(box_cfg):
    b = GeometricBackend(box_cfg, seed=0)
    b.reset(np.zeros(3))
    obs = b.execute(box_cfg.goal_wrt, np.zeros(3))
    assert obs.reached_end
    assert {c.sensor for c in obs.contacts} == {"f1_tip", "f2_tip", "f3_tip"}
    assert all(c.stage > 0 for c in obs.contacts)
    assert obs.finger_contact.all()
    out = b.lift_and_check(box_cfg.goal_wrt, np.zeros(3), box_cfg.goal)
    assert out.success and out.outcome == "success" and out.held


def test_offset_true_pose_moves_the_contacts_and_fails_the_goal(box_cfg):
    block = block_config()
    b = GeometricBackend(block, seed=0, hand=quiet_hand())
    b.reset(np.zeros(3))
    nominal = b.execute(block.wrt("poke"), np.zeros(3)).contacts
    b.reset(np.array([0.03, 0.0, 0.0]))  # the poked face is 3 cm farther along the poke
    moved = b.execute(block.wrt("poke"), np.zeros(3)).contacts
    assert [c.sensor for c in nominal] == [c.sensor for c in moved] == ["f3_tip"]
    assert nominal[0].position[0] == pytest.approx(-0.03, abs=1e-3)
    assert np.linalg.norm(moved[0].position - nominal[0].position) == pytest.approx(0.03, abs=0.005)
    b = GeometricBackend(box_cfg, seed=0, hand=quiet_hand())
    b.reset(np.array([0.03, 0.0, 0.0]))  # the plate 3 cm along its length: held, outside the goal
    out = b.lift_and_check(box_cfg.goal_wrt, np.zeros(3), box_cfg.goal)
    assert out.outcome == "wrong_grasp" and out.held and not out.success
    np.testing.assert_allclose(out.relative_pose, [0.03, 0.0, 0.0], atol=1e-9)
    b.reset(np.array([0.0, 0.2, 0.0]))
    assert b.lift_and_check(box_cfg.goal_wrt, np.zeros(3), box_cfg.goal).outcome == "missed"


def test_observations_are_reported_in_the_world_frame(box_cfg):
    """Executing at e with the object at e·r reports the e = 0 observation moved by e."""
    hand = quiet_hand()
    b = GeometricBackend(box_cfg, seed=0, hand=hand)
    r = np.array([0.004, 0.003, 0.05])
    b.reset(r)
    ref = b.execute(box_cfg.goal_wrt, np.zeros(3))
    e = np.array([0.1, -0.2, 0.7])
    from rrg_cli.core import pose
    b.reset(pose.compose(e, r))
    obs = b.execute(box_cfg.goal_wrt, e)
    assert [c.sensor for c in obs.contacts] == [c.sensor for c in ref.contacts]
    for a, c in zip(obs.contacts, ref.contacts):
        np.testing.assert_allclose(a.position, pose.apply(e, c.position), atol=2e-4)
        np.testing.assert_allclose(a.normal, pose.rotate(e, c.normal), atol=2e-3)
    np.testing.assert_allclose(obs.swept, pose.apply(e, ref.swept), atol=2e-4)


def test_swept_points_are_dense_and_stay_outside_the_object():
    block = block_config()
    b = GeometricBackend(block, seed=0, hand=quiet_hand())
    b.reset(np.zeros(3))
    wrt = block.wrt("poke").model_copy(update={"close": True})  # stops on F3's tip, then closes F1, F2
    obs = b.execute(wrt, np.zeros(3))
    assert not obs.reached_end
    mesh = load_object_mesh(block)
    pts = obs.swept
    assert len(pts) == len(obs.swept_stage) and set(np.unique(obs.swept_stage)) == {0, 1, 2}  # F3 made the stop
    depth = trimesh.proximity.signed_distance(mesh, pts)  # positive inside
    assert depth.max() < 2e-3
    arm = pts[obs.swept_stage == 0]
    n = b.hand.n_points
    steps = np.linalg.norm(np.diff(arm.reshape(-1, n, 3), axis=0), axis=2)
    assert steps.max() <= 0.0101
    # the last arm sample is the hand where it stopped
    from rrg_cli.geometry.hand import hand_points

    local = hand_points(b.hand, wrt.spread, np.full(b.hand.n_fingers, wrt.open_angle))
    np.testing.assert_allclose(arm.reshape(-1, n, 3)[-1], local @ obs.stop_pose[:3, :3].T + obs.stop_pose[:3, 3], atol=1e-6)


def test_densify_poses_bounds_every_points_step():
    local = np.array([[0.0, 0.0, 0.0], [0.2, 0.0, 0.0]])
    a = np.eye(4)
    b = se3(rpy_matrix([0.0, 0.0, 1.0]), [0.05, 0.0, 0.0])
    poses = densify_poses(local, np.stack([a, b]), step=0.01)
    pts = points_along(local, poses).reshape(len(poses), 2, 3)
    assert np.linalg.norm(np.diff(pts, axis=0), axis=2).max() <= 0.01 + 1e-9
    np.testing.assert_allclose(poses[-1], b, atol=1e-12)


def test_noise_has_the_sigmas_of_the_hand_config(box_cfg):
    hand = hand_model(load_hand())
    b = GeometricBackend(box_cfg, seed=3, hand=hand)
    quiet = GeometricBackend(box_cfg, seed=3, hand=quiet_hand())
    b.reset(np.zeros(3))
    quiet.reset(np.zeros(3))
    truth = {c.sensor: c.position for c in quiet.execute(box_cfg.goal_wrt, np.zeros(3)).contacts}
    err, stops = [], []
    for _ in range(300):
        obs = b.execute(box_cfg.goal_wrt, np.zeros(3))
        err += [c.position - truth[c.sensor] for c in obs.contacts if c.sensor == "f3_tip"]
        stops.append(obs.stop_pose[:3, 3] - np.array([0.0, 0.0, 0.14]))
    tip = hand.config.sensors.tip.position_sigma
    prop = hand.config.proprioception_sigma
    assert np.std(err, axis=0) == pytest.approx([np.hypot(tip, prop)] * 3, rel=0.2)
    assert np.std(stops, axis=0) == pytest.approx([prop] * 3, rel=0.2)


def test_perturbed_normals_spread_by_sigma():
    rng = np.random.default_rng(0)
    n = np.tile([0.0, 0.0, 1.0], (4000, 1))
    out = perturb_directions(rng, n, np.full(4000, np.radians(30)))
    assert np.allclose(np.linalg.norm(out, axis=1), 1.0)
    angle = np.arccos(np.clip(out[:, 2], -1, 1))
    # tilt of a 2-D tangent Gaussian of σ = tan⁻¹ scale: median ≈ atan(σ·√(2 ln 2))
    assert np.median(angle) == pytest.approx(np.arctan(np.radians(30) * np.sqrt(2 * np.log(2))), rel=0.1)


def test_reorient_turns_a_held_object_about_its_com(box_cfg):
    cfg = box_cfg.model_copy(update={"wrts": box_cfg.wrts + [box_cfg.goal_wrt.model_copy(
        update={"name": "turn", "kind": "reorient", "rotation": 0.5})]})
    b = GeometricBackend(cfg, seed=0)
    b.reset(np.array([0.1, 0.0, 0.0]))
    b.execute(cfg.wrt("turn"), np.array([0.1, 0.0, 0.0]))
    np.testing.assert_allclose(b.true_pose(), [0.1, 0.0, 0.5], atol=1e-12)
    b.reset(np.array([0.3, 0.3, 0.0]))  # nowhere near: nothing held, nothing turns
    b.execute(cfg.wrt("turn"), np.zeros(3))
    np.testing.assert_allclose(b.true_pose(), [0.3, 0.3, 0.0])


def test_make_backend_names(box_cfg):
    assert isinstance(make_backend("geometric", box_cfg, 0), GeometricBackend)
    with pytest.raises(RrgError, match="the robot backend needs its driver.s address"):
        make_backend("robot", box_cfg, 0)
    with pytest.raises(RrgError, match="unknown backend 'bogus'"):
        make_backend("bogus", box_cfg, 0)
    with pytest.raises(RrgError, match="PyBullet"):
        make_backend("geometric", box_cfg, 0, gui=True)

