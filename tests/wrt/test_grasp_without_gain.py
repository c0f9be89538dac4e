"""When the search expects every WRT to lose, the loop runs the goal grasp (search.grasp_without_gain)."""

from types import SimpleNamespace

import numpy as np
import pytest

from rrg_cli.core.planner_config import load_planner
from rrg_cli.wrt.loop import goal_if_no_gain


def _model(p_goal: float, on: bool = True):
    params = load_planner()
    params = params.model_copy(update={"search": params.search.model_copy(update={"grasp_without_gain": on})})
    return SimpleNamespace(params=params, success=lambda belief, e: p_goal)


@pytest.mark.parametrize("p_goal, values, on, expected", [
    (0.63, {"goal": 0.52, "sweep": 0.57, "info1": 0.56}, True, "goal"),  # every WRT expected to lose
    (0.63, {"goal": 0.52, "sweep": 0.57, "info1": 0.56}, False, "sweep"),  # the thesis's: the best WRT
    (0.50, {"goal": 0.45, "sweep": 0.57, "info1": 0.56}, True, "sweep"),  # the sweep is expected to gain
    (0.575, {"goal": 0.45, "sweep": 0.57}, True, "sweep"),  # within one action's cost: the sweep stands
    (0.0, {"goal": 0.0, "sweep": 0.01}, True, "sweep"),  # the goal grasp cannot run here
])
def test_the_goal_grasp_replaces_a_wrt_the_search_expects_to_lose(p_goal, values, on, expected):
    chosen = max(values, key=values.get)
    info = {"values": values}
    assert goal_if_no_gain(chosen, info, _model(p_goal, on), None, np.zeros(3), "goal") == expected
    assert ("without_gain" in info) == (expected != chosen)


def test_a_strategy_without_values_is_left_alone():
    assert goal_if_no_gain("goal", {"values": {}}, _model(0.9), None, np.zeros(3), "goal") == "goal"
    assert goal_if_no_gain(None, {"values": {"info1": 0.1}}, _model(0.9), None, np.zeros(3), "goal") is None
