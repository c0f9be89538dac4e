"""The goal grasp's measured chance of success (rrg_cli/wrt/goal_reliability.py): the fit finds
a success region it is shown, stays finite when every grasp failed, and P_b(G) weighs each
cell by it."""

from types import SimpleNamespace

import numpy as np
import pytest

from rrg_cli.core.object_config import GoalConfig, GridSpec
from rrg_cli.wrt.belief import BeliefGrid
from rrg_cli.wrt.goal import goal_probability
from rrg_cli.wrt.goal_reliability import fit_goal_reliability

GOAL = GoalConfig(x_tol=0.01, y_tol=0.02, theta_tol=0.2)


def _samples(n, seed, succeeds):
    rng = np.random.default_rng(seed)
    rel = rng.uniform(-1.5, 1.5, (n, 3)) * [GOAL.x_tol, GOAL.y_tol, GOAL.theta_tol]
    return rel, np.ones(n, bool), succeeds(rel)


def test_the_fit_finds_a_success_region_smaller_than_the_tolerances():
    # the world's grasp holds only within half the x tolerance; y and θ do not matter
    rel, contacts, world = _samples(300, 0, lambda r: np.abs(r[:, 0]) < 0.005)
    rel_fit = fit_goal_reliability(GOAL, 0.3, rel, contacts, world)
    p = rel_fit(np.array([[0.0, 0.0, 0.0], [0.009, 0.0, 0.0], [0.0, 0.018, 0.18]]))
    assert p[0] > 0.9, p
    assert p[1] < 0.3, p  # inside the tolerance box, outside where the world succeeds
    assert p[2] > 0.7, p  # y and θ near their tolerances do not hurt
    assert rel_fit.summary()["samples"] == 300 and rel_fit.summary()["successes"] == int(world.sum())


def test_a_grasp_that_holds_millimetres_from_the_estimate_is_fitted_in_a_narrower_scale():
    # like the giant teacup's handle grasp: it holds within 3 mm and 0.03 rad of a ±5 cm, ±0.5 rad
    # box; the map has a quarter of its poses there, a quarter about it, half over the box
    goal = GoalConfig(x_tol=0.05, y_tol=0.05, theta_tol=0.5)
    rng = np.random.default_rng(3)
    tight = rng.normal(0.0, [0.0025, 0.0025, 0.013], (40, 3))
    near = rng.normal(0.0, [0.01, 0.01, 0.052], (40, 3))
    wide = rng.uniform(-1, 1, (80, 3)) * [0.05, 0.05, 0.5]
    rel = np.concatenate([tight, near, wide])
    world = np.all(np.abs(rel) < [0.003, 0.003, 0.03], axis=1)
    contacts = np.ones(len(rel), bool)
    narrow = np.array([0.01, 0.01, 0.052])
    in_tolerances = fit_goal_reliability(goal, 0.5, rel, contacts, world)
    fit = fit_goal_reliability(goal, 0.5, rel, contacts, world, scales=(narrow,))
    assert np.allclose(fit.scale, narrow) and np.allclose(in_tolerances.scale, [0.05, 0.05, 0.5])
    assert fit(np.zeros((1, 3)))[0] > 0.85 > in_tolerances(np.zeros((1, 3)))[0]
    assert fit(np.array([[0.01, 0.0, 0.0]]))[0] < 0.2  # 1 cm off, where nothing held
    where, _ = fit.peak()
    assert np.all(np.abs(where) <= [0.005, 0.005, 0.05]), where  # the peak where the grasps held


def test_a_map_whose_grasps_all_failed_says_so_without_diverging():
    rel, contacts, world = _samples(40, 1, lambda r: np.zeros(len(r), bool))
    fit = fit_goal_reliability(GOAL, 0.3, rel, contacts, world)
    assert np.all(np.isfinite(fit.coef))
    assert fit(np.zeros((1, 3)))[0] < 0.05


def test_missing_contacts_lower_the_chance_where_the_world_needs_them():
    rng = np.random.default_rng(2)
    rel = rng.uniform(-1, 1, (200, 3)) * [GOAL.x_tol, GOAL.y_tol, GOAL.theta_tol]
    contacts = rng.random(200) < 0.5
    fit = fit_goal_reliability(GOAL, 0.3, rel, contacts, contacts.copy())  # success iff the contacts
    with_c, without = fit(np.zeros((2, 3)), np.array([True, False]))
    assert with_c > 0.8 and without < 0.2


def test_p_goal_weighs_each_cell_by_its_measured_chance():
    grid = GridSpec(shape=(5, 5, 3), spacing=(0.01, 0.01, 0.1))
    table = SimpleNamespace(e0=np.zeros(3), grid=grid)  # all P_b(G) reads of the goal WRT's table
    probs = np.zeros(grid.shape)
    probs[2, 2, 1] = 0.5  # the centre cell, fully inside
    probs[3, 2, 1] = 0.5  # 1 cm off in x: half inside a ±1 cm tolerance
    belief = BeliefGrid.normalised([0.0, 0.0, 0.0], grid.spacing, probs)
    goal = GoalConfig(x_tol=0.01, y_tol=0.01, theta_tol=0.1)
    certain = np.ones(grid.shape)
    assert goal_probability(belief, np.zeros(3), goal, table, certain) == pytest.approx(0.75)
    measured = np.ones(grid.shape)
    measured[2, 2, 1], measured[3, 2, 1] = 0.9, 0.4
    assert goal_probability(belief, np.zeros(3), goal, table, measured) == pytest.approx(0.5 * 0.9 + 0.25 * 0.4)


def test_a_grasp_that_holds_off_its_line_is_found_and_the_move_that_recentres_it_given():
    # the world's grasp holds for object offsets of -2 to +14 mm in y: it is centred at +6 mm
    rel, contacts, world = _samples(300, 2, lambda r: np.abs(r[:, 1] - 0.006) < 0.008)
    from rrg_cli.core.object_config import load_object
    from rrg_cli.experiments.calibrate import goal_window
    from rrg_cli.wrt.calibration import GoalSample

    cfg = load_object("box").model_copy(update={"goal": GOAL})
    samples = [GoalSample(r, bool(w), "success" if w else "missed", True) for r, w in zip(rel, world)]
    win = goal_window(cfg, SimpleNamespace(goal=samples, settings={"level": "high"}))
    assert abs(win["best_rel"][1] - 0.006) <= 0.003 and abs(win["best_rel"][0]) <= 0.003, win
    assert win["recentre"] and win["at_best"] > win["at_centre"]
    # the hand moves to where the object sat when the grasp held: −y in the object frame
    assert abs(win["move_xy"][1] + 0.006) <= 0.003 and abs(win["move_xy"][0]) <= 0.003, win


def test_a_centred_grasp_is_not_moved():
    rel, contacts, world = _samples(300, 3, lambda r: np.abs(r[:, 1]) < 0.008)
    from rrg_cli.core.object_config import load_object
    from rrg_cli.experiments.calibrate import goal_window
    from rrg_cli.wrt.calibration import GoalSample

    cfg = load_object("box").model_copy(update={"goal": GOAL})
    samples = [GoalSample(r, bool(w), "success" if w else "missed", True) for r, w in zip(rel, world)]
    assert not goal_window(cfg, SimpleNamespace(goal=samples, settings={"level": "high"}))["recentre"]


def test_a_grasp_that_rarely_holds_is_reported_as_never_declarable():
    # the world's grasp holds in a sliver of the box (|x| < 1 mm): its fitted peak stays far
    # below 1 − δ, so the planner could never declare success with it
    from rrg_cli.core.object_config import load_object
    from rrg_cli.experiments.calibrate import goal_window
    from rrg_cli.wrt.calibration import GoalSample

    cfg = load_object("box").model_copy(update={"goal": GOAL})
    for holds, declarable in ((lambda r: np.abs(r[:, 0]) < 0.001, False), (lambda r: np.abs(r[:, 1]) < 0.015, True)):
        rel, contacts, world = _samples(120, 4, holds)
        fit = fit_goal_reliability(GOAL, 0.3, rel, contacts, world)
        where, peak = fit.peak()
        assert peak >= fit(np.zeros((1, 3)))[0] - 1e-12 and peak == pytest.approx(float(fit(where[None])[0]))
        samples = [GoalSample(r, bool(w), "success" if w else "missed", True) for r, w in zip(rel, world)]
        win = goal_window(cfg, SimpleNamespace(goal=samples, settings={"level": "high"}))
        assert win["declarable"] is declarable, (win["peak"], int(world.sum()))


def test_the_advice_to_move_a_grasp_follows_where_it_held_not_the_fits_peak():
    # the Brita's goal map in world 6 (rrg calibrate --object brita, seed 0): 14 of 120 held, about
    # the estimate; the fit peaks 1.3 cm, 0.6 cm and 0.13 rad away, where the grasp moved held 0 of 120
    from pathlib import Path

    from rrg_cli.core.object_config import load_object
    from rrg_cli.experiments.calibrate import goal_window
    from rrg_cli.wrt.calibration import GoalSample

    data = np.load(Path(__file__).parent / "data" / "brita_goal_map.npz")
    samples = [GoalSample(r, bool(w), "success" if w else "missed", bool(c))
               for r, w, c in zip(data["rel"], data["world"], data["contacts"])]
    cfg = load_object("brita")
    win = goal_window(cfg, SimpleNamespace(goal=samples, settings={"level": "high"}))
    fit_peak, _ = fit_goal_reliability(cfg.goal, 1.2, data["rel"], data["contacts"], data["world"]).peak()
    assert np.abs(fit_peak[:2]).max() > 0.005  # the fit's peak is off where the grasps held ...
    assert not win["recentre"] and np.abs(win["move_xy"]).max() < 0.003, win  # ... the advice is not
