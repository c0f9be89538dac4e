"""The PyBullet world: grasps, offsets, knock-overs, agreement with the geometric backend."""

import numpy as np
import pytest

from backend_objects import HERE, block_config, box_config, quiet_hand, tower_config

E0 = np.array(HERE)

pytestmark = pytest.mark.slow


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("RRG_CACHE", str(tmp_path / "cache"))


def world(cfg, seed=0, **kw):
    from rrg_cli.backends.pybullet import PyBulletBackend

    return PyBulletBackend(cfg, seed, **kw)


def test_box_grasp_at_the_estimate_succeeds():
    cfg = box_config()
    with world(cfg) as b:
        b.reset(E0)
        obs = b.execute(cfg.goal_wrt, E0)
        assert obs.reached_end
        sensors = {c.sensor for c in obs.contacts}
        assert "f3_tip" in sensors and sensors & {"f1_tip", "f2_tip"}
        assert all(c.stage > 0 for c in obs.contacts) and obs.finger_contact.all()
        out = b.lift_and_check(cfg.goal_wrt, E0, cfg.goal)
        assert out.outcome == "success" and out.success and out.held
        assert out.details["object_height"] > 0.08


def test_a_good_grasp_of_an_object_that_slid_far_is_a_success():
    """Sliding on the table is no failure when the grasp then holds it in the goal region; the
    same slide with a missed grasp is reported as pushed out of the workspace."""
    from rrg_cli.backends.pybullet import WORKSPACE_RADIUS

    cfg = box_config()
    with world(cfg) as b:
        b.reset(E0)
        b.execute(cfg.goal_wrt, E0)
        b.world.max_travel = WORKSPACE_RADIUS + 0.05  # as if an earlier WRT had shoved it this far
        out = b.lift_and_check(cfg.goal_wrt, E0, cfg.goal)
        assert out.outcome == "success"
        b.reset(E0 + [0.0, 0.2, 0.0])  # the hand closes on nothing
        b.world.max_travel = WORKSPACE_RADIUS + 0.05
        out = b.lift_and_check(cfg.goal_wrt, E0, cfg.goal)
    assert out.outcome == "out_of_workspace" and not out.success


def test_true_pose_3cm_off_moves_the_sensed_contact_3cm():
    cfg = block_config()
    with world(cfg, hand=quiet_hand()) as b:
        b.reset(E0)
        a = b.execute(cfg.wrt("poke"), E0)
        b.reset(E0 + [0.03, 0.0, 0.0])
        c = b.execute(cfg.wrt("poke"), E0)
    assert [x.sensor for x in a.contacts] == [x.sensor for x in c.contacts] == ["f3_tip"]
    assert not a.reached_end and not c.reached_end
    d = np.linalg.norm(c.contacts[0].position - a.contacts[0].position)
    assert d == pytest.approx(0.03, abs=0.005)
    assert c.stop_pose[0, 3] - a.stop_pose[0, 3] == pytest.approx(0.03, abs=0.005)


def test_the_arm_comes_to_rest_within_a_millimetre_of_its_first_sensed_contact():
    """The guarded stop (control.Controller.guarded): the step that senses a contact ends the
    move, and the held arm travels no farther than a step's 1 mm after it."""
    cfg = block_config()
    with world(cfg, hand=quiet_hand()) as b:
        b.reset(E0)
        obs = b.execute(cfg.wrt("poke"), E0)
        for _ in range(120):
            b.world.step()
        rest = b.world.palm_matrix()
    assert not obs.reached_end and [c.sensor for c in obs.contacts] == ["f3_tip"]
    assert np.linalg.norm(rest[:3, 3] - obs.stop_pose[:3, 3]) < 1e-3


def test_a_guarded_move_strides_only_where_it_cannot_touch(monkeypatch):
    """Farther than FAST_CLEARANCE from the object a guarded move strides at ARM_SPEED; over
    its last centimetres before the contact the palm moves at GUARDED_SPEED, as the impact
    needs (control.Controller.guarded)."""
    from rrg_cli.backends.pybullet import control

    moves = []
    plain = control.Controller.guarded

    def recorded(self, path):
        out = plain(self, path)
        moves.append(out[1])
        return out

    monkeypatch.setattr(control.Controller, "guarded", recorded)
    cfg = block_config()
    with world(cfg, hand=quiet_hand()) as b:
        b.reset(E0)
        obs = b.execute(cfg.wrt("poke"), E0)
        palm = b.robot.palm_pose(np.asarray(moves[0]))[:, :3, 3]
    assert not obs.reached_end and [c.sensor for c in obs.contacts] == ["f3_tip"]
    per_step = np.linalg.norm(np.diff(palm, axis=0), axis=1)
    slow = control.GUARDED_SPEED * control.DT
    assert per_step.max() > 3 * slow  # it strode where the block was far
    travelled = np.cumsum(per_step[::-1])  # from the contact backwards
    near = per_step[::-1][travelled < control.FAST_CLEARANCE - 0.004]
    assert len(near) > 10 and near.max() < 1.5 * slow
    assert len(per_step) < 0.8 * np.linalg.norm(palm[-1] - palm[0]) / slow


def test_a_shoved_tall_object_is_knocked_over():
    cfg = tower_config()
    with world(cfg) as b:
        b.reset(E0)
        obs = b.execute(cfg.wrt("shove"), E0)
        assert obs.reached_end and not obs.contacts  # only the unsensed palm side touched it
        assert b.world.max_tilt > np.radians(45)
        out = b.lift_and_check(cfg.goal_wrt, E0, cfg.goal)
    assert out.outcome == "knocked_over" and not out.success


def test_geometric_and_pybullet_agree_on_the_first_contact():
    from rrg_cli.backends.geometric import GeometricBackend

    cfg = block_config()
    g = GeometricBackend(cfg, seed=1, hand=quiet_hand())
    g.reset(E0)
    og = g.execute(cfg.wrt("poke"), E0)
    with world(cfg, seed=1, hand=quiet_hand()) as b:
        b.reset(E0)
        op = b.execute(cfg.wrt("poke"), E0)
    kind = lambda s: s.rsplit("_", 1)[-1]  # noqa: E731 - tip / pad
    assert og.contacts and op.contacts
    assert kind(og.contacts[0].sensor) == kind(op.contacts[0].sensor) == "tip"
    assert np.linalg.norm(og.contacts[0].position - op.contacts[0].position) < 0.015
    assert np.linalg.norm(og.stop_pose[:3, 3] - op.stop_pose[:3, 3]) < 0.015


def test_infeasible_estimate_raises():
    from rrg_cli.core.errors import InfeasibleError

    cfg = box_config()
    with world(cfg) as b:
        with pytest.raises(InfeasibleError, match="infeasible at the estimate"):
            b.execute(cfg.goal_wrt, np.array([2.0, 0.0, 0.0]))


def test_record_writes_a_gif(tmp_path):
    from PIL import Image

    cfg = box_config()
    gif = tmp_path / "run.gif"
    with world(cfg, record=gif) as b:
        b.reset(E0)
        b.execute(cfg.goal_wrt, E0)
    im = Image.open(gif)
    assert im.n_frames > 10 and im.size == (320, 240)


def test_a_closed_hand_sweep_stops_at_its_outer_pads():
    """The drill's sweep leads with the backs of the closed fingers: their pads (Fig. A-1) stop
    the arm, so the drill is touched, not shoved across the table."""
    from rrg_cli.core.object_config import load_object

    cfg = load_object("powerdrill")
    e = np.asarray(cfg.resting_pose, float)
    with world(cfg) as b:
        b.reset(e)
        obs = b.execute(cfg.wrt("sweep"), e)
        moved = np.linalg.norm(b.true_pose()[:2] - e[:2])
    assert not obs.reached_end and obs.contacts
    assert all("_out." in c.sensor for c in obs.contacts if c.stage == 0)
    assert moved < 0.02


def test_a_finger_the_other_two_push_holds_during_the_squeeze():
    """The BH8's worm drive (control.WORM_HOLD): the shipped box's pinch, 1 cm off towards the
    thumb, puts F1 and F2 (4 N·m each) against F3 alone. Measured: without the drive F3 opened
    0.16 rad during the squeeze and F1 lost the box; with it F3 gives 0.04 rad, then holds."""
    from rrg_cli.core import pose
    from rrg_cli.core.object_config import load_object

    cfg = load_object("box")
    e = np.asarray(cfg.resting_pose, float)
    with world(cfg) as b:
        b.reset(pose.compose(e, np.array([0.01, 0.0, 0.0])))
        b.execute(cfg.goal_wrt, e)
        before = b.world.finger_angles()
        b.control.squeeze()
        after = b.world.finger_angles()
        assert after[2] >= before[2] - 0.06, (before, after)
        assert b.sensing.touching_fingers() == 3
