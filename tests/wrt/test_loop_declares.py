"""Success is declared on what the last goal grasp sensed, never on its prediction (§3.4.2),
and of the pose that grasp met, not of where its squeeze may have pushed the object."""

import numpy as np
import pytest

from rrg_cli.backends import make_backend
from rrg_cli.core.object_config import load_object
from rrg_cli.core.planner_config import load_planner
from rrg_cli.wrt.belief import BeliefGrid
from rrg_cli.wrt.loop import observation_reading, repeat_weight, run_trial, same_place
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
    met, _ = observation_reading(model, cfg.wrt("goal"), world.observations[-1], last.e, moves=False,
                                 weight=last.weight).update(beliefs[-2])
    believed = model.success(met, np.asarray(last.e))
    assert last.p_grasp == pytest.approx(believed)
    assert result.declared_success == (believed > 0.5), (result.declared_success, believed)


@pytest.mark.parametrize("ratio", [0.0, 1.0])
def test_a_grasp_run_again_where_it_just_ran_counts_for_less(small_box, ratio):
    """RRG-Goal at δ = 0.01 grasps to its last action, mostly where it just grasped: each
    reading counts as :func:`repeat_weight` of its place in the run says."""
    cfg = load_object(small_box("repeatbox"))
    base = with_search(load_planner(), delta=0.01)
    params = base.model_copy(update={"belief": base.belief.model_copy(update={"repeat_model_error": ratio})})
    model = planning_model(cfg, "high", params=params)
    result = run_trial(cfg, model, "rrg-goal", make_backend("geometric", cfg, seed=3), np.array([0.01, -0.01, 0.05]),
                       seed=3)
    sigma = model.hand.config.proprioception_sigma
    run, runs = 0, []
    for before, step in zip([None] + result.steps[:-1], result.steps):
        run = run + 1 if before is not None and same_place(before.wrt, before.e, step.wrt, step.e, sigma) else 1
        runs.append(run)
        assert step.weight == pytest.approx(repeat_weight(run, ratio))
    assert max(runs) >= 3  # the case this test is for: a run of repeated grasps
    if ratio == 0.0:
        assert all(s.weight == 1.0 for s in result.steps)


def test_repeated_readings_add_up_to_at_most_one_over_the_ratio_more():
    for ratio in (0.25, 1.0, 4.0):
        weights = [repeat_weight(k, ratio) for k in range(1, 400)]
        assert weights[0] == 1.0 and all(a > b for a, b in zip(weights, weights[1:]))
        # k readings together hold k / (1 + k·r) of a noise-only reading's information
        assert sum(weights[:5]) == pytest.approx(5 / (1 + 5 * ratio) * (1 + ratio))
        assert sum(weights) < 1 + 1 / ratio
    assert [repeat_weight(k, 1.0) for k in (1, 2, 3)] == pytest.approx([1.0, 1 / 3, 1 / 6])
    assert repeat_weight(7, 0.0) == 1.0


def test_a_reading_is_the_same_place_only_for_the_same_wrt_within_two_sigma_and_a_tenth_radian():
    e = np.array([0.1, 0.0, 3.1])
    assert same_place("goal", e, "goal", e + [0.009, -0.009, 0.09], 0.005)
    assert same_place("goal", e, "goal", [0.1, 0.0, -3.1], 0.005)  # θ across ±π
    assert not same_place("goal", e, "info1", e, 0.005)
    assert not same_place("goal", e, "goal", e + [0.011, 0, 0], 0.005)
    assert not same_place("goal", e, "goal", e + [0, 0, 0.11], 0.005)
