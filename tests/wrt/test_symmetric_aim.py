"""A symmetric object's estimate turned about its axis to where a WRT is feasible
(rrg_cli/wrt/planner.py::SymmetricAim, planner.yaml search.turn_symmetric)."""

import numpy as np
import pytest

from rrg_cli.backends import make_backend
from rrg_cli.core.object_config import load_object
from rrg_cli.core.planner_config import load_planner
from rrg_cli.wrt.loop import run_trial
from rrg_cli.wrt.planner import SymmetricAim, default_robot, feasibility, planning_model, with_search

WRT = load_object("can").goal_wrt


def _window(lo, hi, calls):
    def feasible(wrt, e):
        calls.append(float(e[2]))
        return lo <= e[2] <= hi
    return feasible


def test_the_nearest_feasible_turn_is_found_and_remembered():
    calls = []
    aim = SymmetricAim(_window(0.25, 0.45, calls), resolution=(0.005, 0.005, 0.02))
    e = np.array([0.04, -0.04, 0.0])
    # turns tried nearest first: 0, +0.1, −0.1, +0.2, −0.2, +0.3 -> feasible
    assert aim.aim(WRT, e) == pytest.approx([0.04, -0.04, 0.3])
    assert aim(WRT, e) and len(calls) == 6  # the second ask is remembered
    assert aim.aim(WRT, [0.04, -0.04, 0.35]) == pytest.approx([0.04, -0.04, 0.35])  # feasible as it is


def test_no_feasible_turn_leaves_the_wrt_infeasible():
    aim = SymmetricAim(_window(5.0, 6.0, []), resolution=(0.005, 0.005, 0.02))
    assert aim.aim(WRT, np.zeros(3)) is None and not aim(WRT, np.zeros(3))
    assert np.all(np.abs(aim.turns) <= np.pi) and aim.turns[0] == 0.0


@pytest.mark.parametrize("turn", [True, False])
def test_a_can_beside_the_robot_is_grasped_only_when_its_estimate_may_turn(turn):
    # 7 cm towards the robot the can's goal grasp is out of the WAM's joint limits within
    # ±0.1 rad of θ = 0; the can looks the same turned, so its grasp may run at θ = 0.1
    cfg = load_object("can").model_copy(update={"resting_pose": (0.04, -0.04, 0.0)})
    model = planning_model(cfg, "low", with_search(load_planner(), turn_symmetric=turn))
    result = run_trial(cfg, model, "open-loop", make_backend("geometric", cfg, seed=0), np.array([0.04, -0.04, 0.0]),
                       seed=0, level="low")
    if turn:
        assert result.success and abs(result.steps[0].e[2]) >= 0.1
    else:
        assert result.outcome == "infeasible" and not result.steps


def test_only_an_object_whose_goal_ignores_theta_is_turned_and_only_when_asked():
    params = load_planner()
    box, can = load_object("box"), load_object("can")
    assert box.goal.theta_tol is not None and can.goal.theta_tol is None
    robot = default_robot()
    assert all(isinstance(f, SymmetricAim) for f in feasibility(can, params, robot))
    assert not any(isinstance(f, SymmetricAim) for f in feasibility(box, params, robot))
    off = with_search(params, turn_symmetric=False)
    assert not any(isinstance(f, SymmetricAim) for f in feasibility(can, off, robot))
