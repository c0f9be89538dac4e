"""The on-line loop on the geometric backend: contacts move the belief towards the truth."""

import json

import numpy as np
import pytest

from rrg_cli.backends import make_backend
from rrg_cli.core.object_config import load_object
from rrg_cli.wrt.belief import BeliefGrid
from rrg_cli.wrt.loop import run_trial, sample_true_pose
from rrg_cli.wrt.planner import planning_model

@pytest.fixture
def box_cfg(small_box):
    # top-down, fingers closing across the 5 cm side: F3 on one face, F1/F2 on the other
    return load_object(small_box("loopbox"))


def test_three_cm_off_gives_contacts_that_move_the_estimate_towards_the_truth(box_cfg):
    model = planning_model(box_cfg, "high")
    truth = np.array([0.03, 0.0, 0.0])
    backend = make_backend("geometric", box_cfg, seed=1)
    steps = []
    result = run_trial(box_cfg, model, "rrg-goal", backend, truth, seed=1,
                       on_step=lambda rec, belief: steps.append(rec))
    first = steps[0]
    assert first.contacts > 0
    start = BeliefGrid.from_preset(box_cfg, "high").mls()
    after = np.asarray(first.mean)
    assert np.linalg.norm(after[:2] - truth[:2]) < np.linalg.norm(start[:2] - truth[:2]) - 0.01
    assert result.actions == len(steps) >= 1


def test_true_pose_at_the_estimate_succeeds_in_one_action(box_cfg):
    model = planning_model(box_cfg, "high")
    result = run_trial(box_cfg, model, "open-loop", make_backend("geometric", box_cfg, seed=0), np.zeros(3), seed=0)
    assert result.success and result.outcome == "success" and result.actions == 1


def test_rrg_goal_declares_success_once_the_belief_is_inside_the_goal(box_cfg):
    # the fingers pin x and θ but not y along the 8 cm face (the §3.9 box): a y tolerance
    # wider than that ambiguity lets the belief reach 1 − δ
    cfg = box_cfg.model_copy(update={"goal": box_cfg.goal.model_copy(update={"y_tol": 0.05})})
    model = planning_model(cfg, "high")
    result = run_trial(cfg, model, "rrg-goal", make_backend("geometric", cfg, seed=3), np.array([0.01, 0.0, 0.05]), seed=3)
    assert result.declared_success and result.success
    assert result.actions < 10


def test_a_goal_grasp_that_cannot_reach_one_minus_delta_is_run_undeclared_near_its_ceiling(box_cfg):
    # the same trial as above with a calibration saying the grasp holds 60 % of the time even
    # where it is aimed exactly: success cannot be declared, and the loop grasps once P(G) is
    # within 1 − δ of that ceiling instead of gathering information up to the tenth action
    cfg = box_cfg.model_copy(update={"goal": box_cfg.goal.model_copy(update={"y_tol": 0.05})})
    model = planning_model(cfg, "high", goal_reliability=lambda rel, ok: np.where(ok, 0.6, 0.0))
    assert model.goal_ceiling() == pytest.approx(0.6)
    result = run_trial(cfg, model, "rrg-goal", make_backend("geometric", cfg, seed=3), np.array([0.01, 0.0, 0.05]), seed=3)
    assert not result.declared_success
    assert result.steps[-1].wrt == "goal" and result.actions < 9
    assert result.steps[-1].p_goal > 0.9 * 0.6 * 0.9  # grasped close to the ceiling, not before


def test_open_loop_runs_exactly_one_goal_action(box_cfg):
    model = planning_model(box_cfg, "high")
    result = run_trial(box_cfg, model, "open-loop", make_backend("geometric", box_cfg, seed=2),
                       np.array([0.04, 0.04, 0.3]), seed=2)
    assert result.actions == 1 and result.steps[0].wrt == "goal"


def test_true_poses_are_reproducible_from_the_seed(box_cfg):
    a, b = sample_true_pose(box_cfg, "high", 7), sample_true_pose(box_cfg, "high", 7)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, sample_true_pose(box_cfg, "high", 8))


def test_grasp_json_has_the_issue_keys(box_cfg, tmp_path, capsys):
    from rrg_cli.cli.app import main

    with pytest.raises(SystemExit) as exc:
        main(["grasp", "--object", box_cfg.folder, "--backend", "geometric", "--strategy", "rrg-goal",
              "--out", str(tmp_path / "run"), "--json"])
    assert exc.value.code == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("object", "strategy", "seed", "true_pose", "success", "declared_success", "outcome", "actions",
                "steps", "seconds"):
        assert key in out
    assert set(out["steps"][0]) == {"wrt", "contacts", "entropy", "p_goal", "p_grasp", "plan_seconds", "execute_seconds",
                                    "update_seconds"}
    lines = (tmp_path / "run" / "run.jsonl").read_text().splitlines()
    assert json.loads(lines[-1])["type"] == "outcome" and len(lines) == out["actions"] + 1
    assert (tmp_path / "run" / "step01.png").is_file()


def test_transition_sees_one_push_per_sub_action():
    """A finger landing with pad and tip together is one push (§3.8.5, Ω's one contact per
    sub-action); a sub-action whose normals cancel pushes nothing."""
    from rrg_cli.core.observation import Contact, Observation
    from rrg_cli.wrt.transition import observed_pushes

    cs = (Contact("f1_prox_pad", np.array([0.0, 0.0, 0.1]), np.array([0.0, 1.0, 0.0]), 1),
          Contact("f1_tip", np.array([0.02, 0.0, 0.1]), np.array([1.0, 0.0, 0.0]), 1),
          Contact("palm_pad", np.array([0.0, 0.0, 0.2]), np.array([0.0, 0.0, 1.0]), 0),
          Contact("f3_prox_pad", np.array([0.0, 0.1, 0.1]), np.array([0.0, 1.0, 0.0]), 3),
          Contact("f3_tip", np.array([0.0, 0.1, 0.1]), np.array([0.0, -1.0, 0.0]), 3))
    obs = Observation(stop_pose=np.eye(4), contacts=cs)
    pos, nrm, stages = observed_pushes(obs)
    np.testing.assert_array_equal(stages, [0, 1])
    np.testing.assert_allclose(pos, [[0.0, 0.0, 0.2], [0.01, 0.0, 0.1]])
    np.testing.assert_allclose(nrm, [[0.0, 0.0, 1.0], [np.sqrt(0.5), np.sqrt(0.5), 0.0]])
    assert observed_pushes(Observation(stop_pose=np.eye(4)))[0].shape == (0, 3)


def test_the_belief_moves_to_the_fine_grid_once_it_fits_and_declares_there(box_cfg):
    """§4.2, §5.2.1: after a grasp or two the belief fits the fine window; the loop tracks it
    there and certifies the goal on the low grid's Ω (geometric world, rrg-goal)."""
    model = planning_model(box_cfg, "high")
    fine = planning_model(box_cfg, "low", coarse=model)
    records, beliefs = [], []
    result = run_trial(box_cfg, model, "rrg-goal", make_backend("geometric", box_cfg, seed=2),
                       np.array([0.012, 0.004, 0.06]), seed=2, fine_model=fine,
                       on_step=lambda rec, belief: (records.append(rec), beliefs.append(belief)))
    levels = [r.resolution for r in records]
    assert "fine" in levels  # here the first grasp already localises it enough
    first_fine = levels.index("fine")
    assert np.allclose(beliefs[first_fine].spacing, model.params.resolution.fine_spacing)
    assert result.declared_success and result.success
    # with the variable resolution off, the same trial stays on the coarse grid
    off = model.params.model_copy(update={"resolution": model.params.resolution.model_copy(update={"enabled": False})})
    coarse_only = []
    run_trial(box_cfg, planning_model(box_cfg, "high", off), "rrg-goal", make_backend("geometric", box_cfg, seed=2),
              np.array([0.012, 0.004, 0.06]), seed=2, fine_model=fine,
              on_step=lambda rec, belief: coarse_only.append(rec.resolution))
    assert set(coarse_only) == {"coarse"}


def test_each_steps_picture_is_drawn_on_its_own_grid_with_the_objects_pose_then(box_cfg, tmp_path):
    """A picture after the switch to the fine grid spans the fine grid, not the coarse one."""
    from rrg_cli.report.pictures import belief_pictures

    model = planning_model(box_cfg, "high")
    fine = planning_model(box_cfg, "low", coarse=model)
    backend = make_backend("geometric", box_cfg, seed=2)
    result = run_trial(box_cfg, model, "rrg-goal", backend, np.array([0.012, 0.004, 0.06]), seed=2,
                       fine_model=fine, keep_beliefs=True)
    for step in result.steps:
        frame = step.picture
        assert np.shape(step.belief_xy) == tuple(frame["shape"][:2])
        spacing = fine.params.resolution.fine_spacing if step.resolution == "fine" else BeliefGrid.from_preset(box_cfg, "high").spacing
        assert np.allclose(frame["spacing"], spacing)
    assert result.steps[-1].picture["true_pose"] == pytest.approx(list(backend.true_pose()))
    assert "picture" not in result.summary()["steps"][0]
    assert len(belief_pictures(result, box_cfg.goal, tmp_path)) == len(result.steps)


def test_the_observer_sees_each_steps_updated_belief(box_cfg):
    model = planning_model(box_cfg, "high")
    seen = []
    result = run_trial(box_cfg, model, "rrg-goal", make_backend("geometric", box_cfg, seed=4),
                       np.array([0.02, -0.01, 0.1]), seed=4, on_step=lambda rec, belief: seen.append((rec, belief)))
    assert len(seen) == result.actions >= 1
    for rec, belief in seen:
        assert isinstance(belief, BeliefGrid)
        assert belief.entropy() == pytest.approx(rec.entropy)
        np.testing.assert_allclose(belief.mean(), rec.mean)
    # each step's belief is its own (the loop makes a new one per update)
    assert len({id(b) for _, b in seen}) == len(seen)


def _execute_json(argv, capsys):
    from rrg_cli.cli.app import main

    with pytest.raises(SystemExit) as exc:
        main(["execute", "--backend", "geometric", "--json", *argv])
    out = capsys.readouterr()
    return exc.value.code, out


def test_execute_delta_changes_when_success_is_declared(box_cfg, tmp_path, capsys):
    # P(G) > 1 − δ: with δ = 0.99 any belief with 1 % of its mass in the goal declares
    common = ["--object", box_cfg.folder, "--strategy", "rrg-goal", "--seed", "5", "--true-pose", "0.01,0.005,0.05"]
    code, out = _execute_json([*common, "--delta", "0.99", "--out", str(tmp_path / "a")], capsys)
    assert code == 0, out.err
    loose = json.loads(out.out)
    code, out = _execute_json([*common, "--delta", "0.001", "--out", str(tmp_path / "b")], capsys)
    strict = json.loads(out.out)
    assert loose["declared_success"] and loose["actions"] <= 2
    assert not strict["declared_success"] and strict["actions"] == 10


def test_execute_leaf_entropy_values_actions_by_information(box_cfg, tmp_path, capsys):
    code, out = _execute_json(["--object", box_cfg.folder, "--strategy", "rrg-info", "--horizon", "1",
                               "--leaf", "entropy", "--out", str(tmp_path / "e")], capsys)
    assert code == 0, out.err
    steps = [json.loads(x) for x in (tmp_path / "e" / "run.jsonl").read_text().splitlines()[:-1]]
    values = [v for s in steps for v in s["values"].values()]
    # the success leaf is a probability (≤ 1); the entropy leaf is H_max − H in nats (several)
    assert values and max(values) > 1.0


@pytest.mark.parametrize("argv, needle", [(["--delta", "1.5"], "--delta"), (["--delta", "0"], "--delta"),
                                          (["--leaf", "gain"], "--leaf")])
def test_execute_rejects_bad_delta_and_leaf(argv, needle, box_cfg, capsys):
    code, out = _execute_json(["--object", box_cfg.folder, *argv], capsys)
    lines = [ln for ln in out.err.splitlines() if ln.startswith("error:")]
    assert code != 0 and len(lines) == 1 and needle in lines[0] and "Traceback" not in out.err
