"""Success is declared on what the last goal grasp sensed, never on its prediction (§3.4.2),
and of the pose that grasp met, not of where its squeeze may have pushed the object."""

import numpy as np
import pytest

from rrg_cli.backends import make_backend
from rrg_cli.core.object_config import load_object
from rrg_cli.core.planner_config import load_planner
from rrg_cli.wrt.belief import BeliefGrid
from rrg_cli.wrt.loop import observation_reading, run_trial
from rrg_cli.wrt.planner import planning_model, with_search


@pytest.fixture
def loose_box(small_box):
    """The loop's box with δ = 0.5: the goal grasp is run as soon as half the belief lies inside
    the goal, long before the belief knows where the box is."""
    cfg = load_object(small_box("declarebox"))
    return cfg, planning_model(cfg, "high", params=with_search(load_planner(), delta=0.5))


class _Recording:
    """A backend that keeps every observation it returns."""

    def __init__(self, backend):
        self.backend, self.observations = backend, []

    def execute(self, wrt, e):
        self.observations.append(self.backend.execute(wrt, e))
        return self.observations[-1]

    def __getattr__(self, name):
        return getattr(self.backend, name)


@pytest.mark.parametrize("seed", range(6))
def test_a_declared_success_is_one_the_last_grasp_s_readings_believe(loose_box, seed):
    cfg, model = loose_box
    rng = np.random.default_rng(seed)
    truth = np.array([rng.uniform(-0.04, 0.04), rng.uniform(-0.04, 0.04), rng.uniform(-0.3, 0.3)])
    beliefs = [BeliefGrid.from_preset(cfg, "high")]
    world = _Recording(make_backend("geometric", cfg, seed=seed))
    result = run_trial(cfg, model, "rrg-goal", world, truth, seed=seed,
                       on_step=lambda rec, belief: beliefs.append(belief))
    last = result.steps[-1]
    if last.wrt != "goal":  # lifted with no goal grasp just run: nothing to declare
        assert not result.declared_success
        return
    # P(G) of that grasp: the belief before it, weighed by what it sensed, the object unmoved
    met, _ = observation_reading(model, cfg.wrt("goal"), world.observations[-1], last.e, moves=False).update(beliefs[-2])
    believed = model.success(met, np.asarray(last.e))
    assert last.p_grasp == pytest.approx(believed)
    assert result.declared_success == (believed > 0.5), (result.declared_success, believed)
