"""The numba FK / IK kernels against their numpy formulations (tests/robot/robot_reference.py)."""

import numpy as np

from rrg_cli.robot.ik import ik_candidates, refine_dls, sweep_values
from rrg_cli.core.object_config import load_object
from rrg_cli.robot import kernels
from rrg_cli.robot.feasibility import feasible, table_checker
from rrg_cli.robot.trajectory import _diverse_order, cartesian_path, consistent_chains, waypoint_solutions, wrt_world_poses
from robot_reference import (
    cartesian_path_reference,
    consistent_chains_reference,
    fk_reference,
    ik_candidates_reference,
    palm_reference,
    refine_dls_reference,
    table_overlaps_reference,
)


def test_fk_kernel_matches_numpy(robot, rng):
    q = rng.uniform(robot.lower, robot.upper, size=(4, 3, 7))
    np.testing.assert_allclose(robot.fk(q), fk_reference(robot, q), atol=1e-13)
    np.testing.assert_allclose(robot.palm_pose(q), palm_reference(robot, q), atol=1e-13)
    np.testing.assert_allclose(robot.palm_pose(q[0, 0]), palm_reference(robot, q[0, 0]), atol=1e-13)


def test_ik_kernel_matches_numpy_on_random_poses(robot, rng):
    # poses from random configurations (reachable) and random shifts of them (some not)
    q = rng.uniform(robot.lower, robot.upper, size=(40, 7))
    T = robot.palm_pose(q)
    T[20:, :3, 3] += rng.normal(0.0, 0.3, (20, 3))
    sweep = sweep_values(robot, robot.home[2:3])
    a = ik_candidates(robot, T, sweep)
    b = ik_candidates_reference(robot, T, sweep)
    assert a[2].any() and not a[1].all()  # both solved and unreachable candidates occur
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(a[2], b[2])
    np.testing.assert_allclose(a[0][a[1]], b[0][b[1]], atol=1e-9)


def test_ik_kernel_broadcasts_per_pose_joint3(robot, rng):
    q = rng.uniform(robot.lower, robot.upper, size=(6, 7))
    T = robot.palm_pose(q)
    a = ik_candidates(robot, T, q[:, 2:3])
    b = ik_candidates_reference(robot, T, q[:, 2:3])
    assert a[0].shape == (6, 8, 7)
    np.testing.assert_array_equal(a[2], b[2])
    np.testing.assert_allclose(a[0][a[2]], b[0][b[2]], atol=1e-9)
    # each pose's own configuration is among its solutions at its own joint 3
    hit = np.linalg.norm(a[0] - q[:, None], axis=-1).min(axis=-1)
    assert np.all(hit < 1e-9)
    one = ik_candidates(robot, T[0], q[0, 2:3])
    np.testing.assert_array_equal(one[2], a[2][0])


def test_dls_kernel_matches_numpy(robot, rng):
    # targets near and far from the start (the step limit binds), and starts on the limits
    q = rng.uniform(robot.lower, robot.upper, size=(30, 7))
    T = robot.palm_pose(q)
    q0 = q + rng.normal(0.0, 0.05, q.shape)
    q0[10:20] += rng.normal(0.0, 0.8, (10, 7))
    q0[20:] = np.where(rng.random((10, 7)) < 0.5, robot.lower, robot.upper)
    for iterations, damping in ((8, 0.02), (30, 0.02), (5, 0.2)):
        a = refine_dls(robot, T, q0, iterations=iterations, damping=damping)
        b = refine_dls_reference(robot, T, q0, iterations, damping)
        np.testing.assert_allclose(a, b, atol=1e-10)
    assert np.abs(a - q0).max() > 0.01  # the steps do move the arm
    assert refine_dls(robot, T[0], q0[0]).shape == (7,)


def _path_cases(robot, rng):
    """Waypoint chains whose paths take every branch: exact IK, DLS where it jumps, the
    interpolation kept, continuous or not. -> list of (poses (n, 4, 4), joints (n, 7))."""
    cases = []
    for _ in range(12):
        qa = rng.uniform(robot.lower, robot.upper)
        qs = [qa]
        for _ in range(int(rng.integers(1, 4))):
            qs.append(np.clip(qs[-1] + rng.normal(0.0, rng.choice([0.05, 0.3, 1.0]), 7), robot.lower, robot.upper))
        q = np.stack(qs)
        cases.append((robot.palm_pose(q), q))
    return cases


def test_cartesian_path_kernel_matches_numpy(robot, rng):
    seen_dls = seen_jump = seen_smooth = False
    for poses, joints in _path_cases(robot, rng):
        p = cartesian_path(robot, poses, joints)
        q, segment, err, continuous, refined = cartesian_path_reference(robot, poses, joints)
        np.testing.assert_array_equal(p.segment, segment)
        np.testing.assert_allclose(p.q, q, atol=1e-10)
        np.testing.assert_allclose(p.error, err, atol=1e-10)
        assert p.continuous == continuous
        seen_smooth |= continuous
        seen_jump |= not continuous
        seen_dls |= bool(refined.any())
    assert seen_smooth and seen_jump and seen_dls


def test_consistent_chains_kernel_matches_numpy(robot, rng):
    # the drill's WRTs at estimates around its resting pose (some starts fail, some chains
    # break) and random reachable waypoint chains
    obj = load_object("powerdrill")
    es = np.asarray(obj.resting_pose) + rng.normal(0.0, 1.0, (6, 3)) * np.array([0.05, 0.05, 0.5])
    cases = [wrt_world_poses(w, e) for w in obj.wrts for e in es]
    cases += [p for p, _ in _path_cases(robot, rng)]
    n_chains, broken = 0, 0
    for poses in cases:
        sols = waypoint_solutions(robot, poses)
        if sols.unreachable():
            continue
        got = list(consistent_chains(robot, poses, sols))
        ref = consistent_chains_reference(robot, poses, sols)
        assert len(got) == len(ref)
        for a, b in zip(got, ref):
            np.testing.assert_allclose(a, b, atol=1e-10)
        n_chains += len(got)
        starts = sols.q[0][sols.ok[0]]
        broken += len(_diverse_order(starts, robot.home, robot.config.trajectory.start_tries)) > len(got)
    assert n_chains > 20 and broken > 0


def test_table_broad_phase_kernel_matches_numpy(robot, rng):
    checker = table_checker(robot)
    shapes = checker._shapes(0.3, 0.2)
    # random configurations: the low links always overlap the table slab's AABB, the hand sometimes
    q = rng.uniform(robot.lower, robot.upper, size=(200, 7))
    world, overlap = kernels.table_overlaps(q, *shapes[1:4], *shapes[5:7], *robot.kinematics, robot.flange_to_palm)
    w_ref, o_ref = table_overlaps_reference(robot, shapes, q)
    np.testing.assert_allclose(world, w_ref, atol=1e-12)
    np.testing.assert_array_equal(overlap, o_ref)
    assert overlap.any() and not overlap.all()
    assert overlap[:, -1].any() and not overlap[:, -1].all()  # a finger capsule both ways


def test_kernels_see_one_array_type_per_argument(robot):
    # read-only or non-contiguous inputs would make numba load another specialisation on
    # first use inside F_τ(e) (a one-off ~10 ms stall in the search)
    obj = load_object("powerdrill")
    es = np.asarray(obj.resting_pose) + np.random.default_rng(0).normal(0.0, 1.0, (40, 3)) * np.array([0.05, 0.05, 0.5])
    for w in obj.wrts:
        for e in es:
            feasible(robot, w, e)
    # feasibility may not need forward kinematics; the search and the worlds do, one
    # configuration or a batch at a time (run alone, nothing else here called it)
    robot.fk(np.zeros(7))
    robot.fk(np.zeros((5, 7)))
    for name in ("ik_solutions", "cartesian_path", "consistent_chain", "table_overlaps", "interpolate", "fk_frames", "palm_poses"):
        sigs = getattr(kernels, name).signatures
        assert len(sigs) == 1, (name, sigs)
