import numpy as np
import pytest

from rrg_cli.core.errors import ConfigError
from rrg_cli.core.robot_config import load_robot


def test_config_matches_published_wam_dh(robot):
    dh = robot.dh
    np.testing.assert_allclose(dh["a"], [0, 0, 0.045, -0.045, 0, 0, 0])
    np.testing.assert_allclose(dh["d"], [0, 0, 0.55, 0, 0.3, 0, 0.06])
    np.testing.assert_allclose(dh["alpha"], np.pi / 2 * np.array([-1, 1, -1, 1, -1, 1, 0]))
    np.testing.assert_allclose(robot.base[:3, 3], [-0.65, 0.0, 0.30])


def test_fk_at_zero_is_the_arm_straight_up(robot):
    f = robot.fk(np.zeros(7))
    # shoulder at the base, elbow 0.55 up and 0.045 forward, wrist 0.3 above, flange 0.06 more
    np.testing.assert_allclose(f[3, :3, 3], [-0.65 + 0.045, 0, 0.85], atol=1e-12)
    np.testing.assert_allclose(f[5, :3, 3], [-0.65, 0, 1.15], atol=1e-12)
    np.testing.assert_allclose(robot.palm_pose(np.zeros(7))[:3, 3], [-0.65, 0, 1.35], atol=1e-12)


def test_fk_is_vectorised(robot, rng):
    q = rng.uniform(robot.lower, robot.upper, size=(5, 3, 7))
    batch = robot.palm_pose(q)
    assert batch.shape == (5, 3, 4, 4)
    np.testing.assert_allclose(batch[2, 1], robot.palm_pose(q[2, 1]), atol=1e-14)


def test_jacobian_matches_finite_differences(robot, rng):
    from rrg_cli.robot.ik import pose_error

    q = rng.uniform(robot.lower, robot.upper, size=(4, 7))
    J = robot.jacobian(q)
    h = 1e-6
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = h
        num = pose_error(robot.palm_pose(q + dq), robot.palm_pose(q - dq)) / (2 * h)
        np.testing.assert_allclose(J[:, :, i], num, atol=1e-6)


def test_bad_robot_yaml_names_the_field(tmp_path):
    text = open(load_robot().path).read().replace("lower: -0.9,", "lower: 3.5,")
    p = tmp_path / "robot.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_robot(p)
    msg = str(err.value)
    assert "joints.3" in msg and str(p) in msg and "\n" not in msg
