"""Calibration (§3.8.5 fitted to a world): the fit recovers the parameters of moves the model
itself generated, the goal scale says "success" only where the world agrees, and the stage is
a cached CLI command."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rrg_cli.core import pose
from rrg_cli.core.object_config import GoalConfig
from rrg_cli.core.pose import RAD_PER_METRE
from rrg_cli.core.object_config import load_object
from rrg_cli.wrt.calibration import GoalSample, Move, fit_alignment, fit_goal_scale, fit_transition, goal_poses, \
    mean_loglik
from rrg_cli.wrt.transition import bump_poses

from transition_params import COM, PARAMS

TRUTH = PARAMS.model_copy(update={"model": "spread", "squeeze": "balanced", "p_bump": 0.35, "sigma_stay": 0.002,
                                  "sigma_bump": 0.006, "spread_per_bump": 0.4, "metres_per_force": 0.008,
                                  "radians_per_torque": 0.6})


def synthetic_moves(params, n, seed):
    """Moves drawn from the mixture of §3.8.5 itself: a one-sided poke (a shove) or a
    three-finger squeeze, at random poses."""
    rng = np.random.default_rng(seed)
    moves = []
    for i in range(n):
        before = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-0.5, 0.5)])
        if i % 2:
            pos = pose.apply(before, np.array([[-0.05, rng.uniform(-0.03, 0.03), 0.05]]))
            nrm = pose.rotate(before, np.array([[-1.0, 0.0, 0.0]]))
            stages = np.array([0])
        else:
            pos = pose.apply(before, np.array([[-0.04, 0.02, 0.06], [-0.04, -0.02, 0.06], [0.04, rng.uniform(-0.02, 0.02), 0.06]]))
            nrm = pose.rotate(before, np.array([[-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]))
            stages = np.array([1, 2, 3])
        wb = bump_poses(before, pos, nrm, COM, params, stages)
        d = np.linalg.norm(np.r_[wb[:2] - before[:2], pose.wrap_angle(wb[2] - before[2]) / RAD_PER_METRE])
        if rng.random() < params.p_bump:
            centre, sigma = wb, params.sigma_bump + params.spread_per_bump * d
        else:
            centre, sigma = before, params.sigma_stay + params.spread_per_bump * d
        step = rng.normal(0.0, sigma, 3) * np.array([1.0, 1.0, RAD_PER_METRE])
        moves.append(Move("w", before, centre + step, pos, nrm, stages))
    return moves


def test_fit_recovers_the_parameters_of_moves_the_model_made():
    moves = synthetic_moves(TRUTH, 600, seed=1)
    start = PARAMS.model_copy(update={"model": "spread"})
    fitted, ll = fit_transition(moves, COM, start, "spread", "balanced", seed=0)
    assert ll >= mean_loglik(moves, COM, TRUTH) - 1e-6  # the maximum is at least the truth's
    assert fitted.p_bump == pytest.approx(TRUTH.p_bump, abs=0.08)
    assert fitted.sigma_stay == pytest.approx(TRUTH.sigma_stay, rel=0.25)
    assert fitted.sigma_bump == pytest.approx(TRUTH.sigma_bump, rel=0.3)
    assert fitted.metres_per_force == pytest.approx(TRUTH.metres_per_force, rel=0.25)
    assert fitted.radians_per_torque == pytest.approx(TRUTH.radians_per_torque, rel=0.3)
    # and the wrong squeeze rule explains these moves worse
    _, ll_unit = fit_transition(moves, COM, start, "spread", "unit", seed=0)
    assert ll_unit < ll


def test_goal_scale_stops_saying_success_where_the_world_fails():
    # the world succeeds only within ±1 cm in x although the goal says ±2 cm
    goal = GoalConfig(x_tol=0.02, y_tol=0.02, theta_tol=None)
    xs = np.linspace(-0.03, 0.03, 61)
    samples = [GoalSample(np.array([x, 0.0, 0.0]), abs(x) <= 0.01, "success" if abs(x) <= 0.01 else "missed", True)
               for x in xs]
    scale, agreement = fit_goal_scale(goal, samples)
    assert scale[0] == 0.5 and agreement == pytest.approx(1.0)


def test_the_goal_map_samples_the_poses_about_the_estimate_a_narrow_grasp_needs():
    # the Brita's handle grasp holds about ±1 cm, ±0.1 rad of its ±5 cm, ±0.5 rad tolerances:
    # uniform draws put 1 % of the map there, a third about the estimate puts a fifth
    cfg = load_object("brita")
    rel = goal_poses(cfg, "high", 120, seed=1)
    g = cfg.goal
    assert rel.shape == (120, 3)
    assert np.all(np.abs(rel) <= np.array([g.x_tol, g.y_tol, g.theta_tol]) + 0.01 + 0.1)  # one cell beyond at most
    window = np.all(np.abs(rel) <= [0.01, 0.01, 0.1], axis=1)
    assert window.sum() >= 20, window.sum()
    assert np.array_equal(rel, goal_poses(cfg, "high", 120, seed=1))


def test_the_goal_map_resolves_a_grasp_that_holds_only_millimetres_from_the_estimate():
    # the giant teacup's handle grasp in PyBullet held 17 of 20 within ±3 mm, ±0.03 rad and 9 of
    # 20 within ±7 mm, ±0.07 rad; a map with 2 poses in that window fitted 0.37 at the estimate
    cfg = load_object("giant_teacup")
    rel = goal_poses(cfg, "high", 160, seed=1)
    window = np.all(np.abs(rel) <= [0.003, 0.003, 0.03], axis=1)
    assert window.sum() >= 25, window.sum()


def test_calibrate_command_keys_and_cache(tmp_path, small_box):
    """Against the geometric world (fast): the JSON keys, then a rerun that does no work."""
    folder = small_box()
    env = {"RRG_CACHE": str(tmp_path / "cache"), "PATH": "/usr/bin:/bin", "MPLBACKEND": "Agg"}
    rrg = str(Path(sys.executable).parent / "rrg")
    cmd = [rrg, "calibrate", "--object", str(folder), "--backend", "geometric", "--trials", "2",
           "--goal-trials", "4", "--json"]
    first = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert first.returncode == 0, first.stderr
    out = json.loads(first.stdout)
    for key in ("object", "backend", "trials", "params", "loglik_default", "loglik_fitted", "goal_agreement",
                "seconds", "artifact"):
        assert key in out
    assert out["backend"] == "geometric" and out["trials"] == 2 and not out["cached"]
    assert set(out["goal_window"]) >= {"best_rel", "at_best", "at_centre", "recentre", "move_xy", "turn", "peak",
                                       "declarable"}
    assert Path(out["artifact"]).is_file()
    again = json.loads(subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600).stdout)
    assert again["cached"] and again["artifact"] == out["artifact"] and again["params"] == out["params"]


def test_the_calibration_key_does_not_depend_on_where_the_project_lies(small_box, tmp_path, monkeypatch):
    # a clone in another folder (or a snapshot of the checkout) must find the same artifacts
    import shutil

    from rrg_cli.core import robot_config
    from rrg_cli.core.object_config import load_object
    from rrg_cli.experiments import calibrate

    cfg = load_object(small_box("keybox"))
    here = calibrate.calibration_inputs(cfg, "pybullet")
    moved = tmp_path / "elsewhere" / "robot.yaml"
    moved.parent.mkdir()
    shutil.copy(robot_config.project_root() / "configs" / "robot.yaml", moved)
    original = robot_config.load_robot
    monkeypatch.setattr(calibrate, "load_robot", lambda path=None: original(moved))
    assert calibrate.calibration_inputs(cfg, "pybullet") == here


def test_alignment_is_measured_where_squeezes_turned_the_object_into_line():
    rng = np.random.default_rng(5)
    before = rng.uniform(-0.3, 0.3, 60)
    turned = rng.random(60) < 0.7  # 70 % of the squeezes leave it at 0.01 rad to the hand
    after = np.where(turned, 0.01 + rng.normal(0, 0.004, 60), before)
    samples = [GoalSample(np.array([0.0, 0.0, b]), True, "success", True, True, np.array([0.0, 0.0, a]))
               for b, a in zip(before, after)]
    p, theta = fit_alignment(samples)
    assert theta == pytest.approx(0.01, abs=0.005)
    started_off = np.abs(before - theta) > 0.02
    assert p == pytest.approx(np.sum(started_off & turned) / (started_off.sum() + 1), abs=0.05)
    # squeezes that leave the object where it was, or grasps that never squeezed, show none
    still = [GoalSample(s.rel, True, "success", True, True, s.rel.copy()) for s in samples]
    assert fit_alignment(still) == (0.0, 0.0)
    unsqueezed = [GoalSample(s.rel, True, "success", True, False, s.after) for s in samples]
    assert fit_alignment(unsqueezed) == (0.0, 0.0)


def test_a_calibration_for_another_world_is_named_when_auto_falls_back(small_box):
    """'auto' plans with the defaults when the object's calibration was made for an older world
    or object file, and says so (a user who upgraded would otherwise not know)."""
    from rrg_cli.core.object_config import load_object
    from rrg_cli.experiments import calibrate

    cfg = load_object(small_box("stalebox"))
    assert calibrate.resolve_transition(cfg, "geometric", "auto").source == "default"  # none: quiet
    path, _ = calibrate._location(cfg, "geometric")
    path.parent.mkdir(parents=True, exist_ok=True)
    old = path.parent / f"{path.name.rsplit('-', 1)[0]}-0123456789abcdef.h5"
    old.write_bytes(b"made by an older world")
    (path.parent / "stalebox2-geometric-0123456789abcdef.h5").write_bytes(b"another object's")
    with pytest.warns(calibrate.StaleCalibrationWarning, match=old.name):
        choice = calibrate.resolve_transition(cfg, "geometric", "auto")
    assert choice.source == f"default (calibration {old.name} is stale)"
    assert old.read_bytes() == b"made by an older world"  # nothing overwritten
