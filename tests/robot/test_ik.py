import numpy as np
import pytest

from rrg_cli.core.pose import rpy_matrix, se3
from rrg_cli.robot.ik import ik_candidates, refine_dls, solve_ik, sweep_values


def _angle(Ra, Rb):
    return np.arccos(np.clip((np.trace(Ra.T @ Rb) - 1) / 2, -1, 1))


def test_round_trip_on_random_reachable_poses(robot, rng):
    q = rng.uniform(robot.lower, robot.upper, size=(60, 7))
    T = robot.palm_pose(q)
    solved = 0
    for Ti in T:
        s = solve_ik(robot, Ti)
        if s is None:
            continue
        solved += 1
        P = robot.palm_pose(s)
        assert np.linalg.norm(P[:3, 3] - Ti[:3, 3]) < 1e-3
        assert _angle(P[:3, :3], Ti[:3, :3]) < 0.01
        assert np.all(s >= robot.lower) and np.all(s <= robot.upper)
    assert solved >= 58  # every pose here is reachable; the joint-3 sweep may miss a rare sliver


def test_seed_that_solves_the_pose_is_returned(robot, rng):
    q = rng.uniform(robot.lower, robot.upper, size=7)
    s = solve_ik(robot, robot.palm_pose(q), seed=q)
    np.testing.assert_allclose(s, q, atol=1e-9)


def test_solution_set_contains_several_branches(robot):
    T = se3(rpy_matrix((np.pi, 0, 0)), (0.0, 0.0, 0.15))  # top-down over the table centre
    q, reached, ok = ik_candidates(robot, T, sweep_values(robot))
    assert ok.sum() > 20
    sols = q[ok]
    assert set(np.sign(sols[:, 5])) == {-1.0, 1.0}  # both wrist branches (θ6 = ±β)
    np.testing.assert_allclose(robot.palm_pose(sols)[:, :3, 3], np.broadcast_to(T[:3, 3], (len(sols), 3)), atol=1e-9)
    assert np.all(robot.within_limits(sols))


def test_out_of_reach_is_none(robot):
    assert solve_ik(robot, se3(rpy_matrix((np.pi, 0, 0)), (2.0, 0.0, 0.15))) is None
    assert solve_ik(robot, se3(np.eye(3), (-0.65, 0.0, 0.30))) is None  # inside the shoulder


def test_limits_are_respected_when_only_some_solutions_are_within_limits(robot):
    # joint 4 at -1.5 is beyond its lower limit (-0.9): that elbow branch must be dropped
    q = np.array([0.3, 0.5, 0.2, -1.5, 0.1, 0.4, 0.2])
    T = robot.palm_pose(q)
    cand, reached, ok = ik_candidates(robot, T, sweep_values(robot, q[2:3]))
    assert reached.sum() > ok.sum() > 0
    assert not robot.within_limits(cand[reached & ~ok]).any()
    s = solve_ik(robot, T)
    assert robot.within_limits(s) and s[3] > 0
    np.testing.assert_allclose(robot.palm_pose(s), T, atol=1e-9)


def test_dls_converges_from_nearby(robot, rng):
    q = rng.uniform(robot.lower + 0.3, robot.upper - 0.3, size=(20, 7))
    T = robot.palm_pose(q)
    q1 = refine_dls(robot, T, q + rng.normal(0, 0.03, q.shape), iterations=30)
    err = np.linalg.norm(robot.palm_pose(q1)[:, :3, 3] - T[:, :3, 3], axis=-1)
    assert np.median(err) < 1e-4


def test_reach_band_bounds_the_wrist_distance(robot, rng):
    from rrg_cli.robot.ik import reach_band, wrist_distance

    lo, hi = reach_band(robot)
    assert hi == pytest.approx(np.hypot(0.55 + 0.3, 0.0), abs=0.01)
    q = rng.uniform(robot.lower, robot.upper, size=(200, 7))
    d = wrist_distance(robot, robot.palm_pose(q))
    np.testing.assert_allclose(d, np.linalg.norm(robot.fk(q)[:, 5, :3, 3] - robot.base[:3, 3], axis=-1), atol=1e-12)
    assert np.all((d >= lo - 1e-12) & (d <= hi + 1e-12))
