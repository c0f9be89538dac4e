"""The three strategies of ch. 4 behind one verb, ``decide(belief) -> (action, info)``.

- ``open-loop``: the goal WRT once, at the most likely state.
- ``rrg-goal`` (§3.9): the goal WRT at the most likely state, again and again; a reorient WRT
  when the goal WRT is infeasible there.
- ``rrg-info`` (§3.11): forward search over every feasible WRT (:mod:`rrg_cli.wrt.search`).
Declaring success (P_b(G) > 1 − δ) and the action cap belong to the on-line loop.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np

from ..core import pose
from ..core.object_config import GoalConfig, ObjectConfig, WRTConfig
from ..core.planner_config import PlannerConfig, load_planner
from ..robot.feasibility import feasible as robot_feasible
from ..robot.wam import Robot
from .belief import BeliefGrid
from .precompute import load_omegas, object_model
from .search import Feasible, ForwardSearch, PlanningModel

STRATEGIES = ("open-loop", "rrg-goal", "rrg-info")


@lru_cache(maxsize=1)
def default_robot() -> Robot:
    return Robot.load()


class FeasibilityCache:
    """F_τ(e) memoised on e rounded to ``resolution`` (5 mm / 0.02 rad by default): the search
    asks the same e repeatedly. ``snap``: judge F_τ at the rounded e itself, so that the answer
    for a cell does not depend on which e asked first (the search's threads ask in no fixed
    order); otherwise at the first e asked."""

    def __init__(self, robot: Robot, resolution=(0.005, 0.005, 0.02), snap: bool = False):
        self.robot = robot
        self.resolution = np.asarray(resolution, float)
        self.snap = snap
        self._memo: dict = {}

    def __call__(self, wrt: WRTConfig, e: np.ndarray) -> bool:
        cell = np.round(np.asarray(e, float) / self.resolution).astype(int)
        key = (wrt.name, *cell.tolist())
        if key not in self._memo:
            at = cell * self.resolution if self.snap else e
            self._memo[key] = bool(robot_feasible(self.robot, wrt, at).ok)
        return self._memo[key]


# turns of a symmetric object's estimate tried, nearest first, up to a half turn each way.
# Chosen: the high grid's θ cell; beside the robot the can's goal grasp is infeasible within
# ±0.1 rad of θ = 0
TURN_STEP = 0.1  # rad


class SymmetricAim:
    """F_τ for an object that looks the same turned about its vertical axis: a WRT is feasible
    at e when ``base`` finds it so at e turned by some angle, and :meth:`aim` gives the nearest
    such e (memoised on e rounded to ``resolution``, as ``base`` rounds it)."""

    def __init__(self, base: Feasible, resolution, step: float = TURN_STEP):
        self.base = base
        self.resolution = np.asarray(resolution, float)
        k = np.arange(1, int(np.floor(np.pi / step)) + 1)
        self.turns = np.concatenate([[0.0], np.stack([k * step, -k * step], axis=1).reshape(-1)])
        self._memo: dict = {}

    def aim(self, wrt: WRTConfig, e: np.ndarray) -> np.ndarray | None:
        """The pose nearest e (turned about z) at which ``wrt`` is feasible, or None. -> (3,)"""
        e = np.asarray(e, float)
        key = (wrt.name, *np.round(e / self.resolution).astype(int).tolist())
        if key not in self._memo:
            self._memo[key] = next((d for d in self.turns if self.base(wrt, self._turned(e, d))), None)
        d = self._memo[key]
        return None if d is None else self._turned(e, d)

    @staticmethod
    def _turned(e: np.ndarray, d: float) -> np.ndarray:
        return np.array([e[0], e[1], float(pose.wrap_angle(e[2] + d))])

    def __call__(self, wrt: WRTConfig, e: np.ndarray) -> bool:
        return self.aim(wrt, e) is not None


def feasibility(cfg: ObjectConfig, params: PlannerConfig, robot: Robot,
                wrap: Callable[[Feasible], Feasible] = lambda f: f) -> tuple[Feasible, Feasible]:
    """Fresh F_τ for ``cfg``: exact at the search's root, coarser below it (each passed through
    ``wrap``, e.g. a timer); turned about the axis of an object whose goal ignores θ unless
    ``search.turn_symmetric`` is off."""
    exact, tree = FeasibilityCache(robot), tree_feasibility(robot)
    pair = (wrap(exact), wrap(tree))
    if params.search.turn_symmetric and cfg.goal.theta_tol is None:
        return SymmetricAim(pair[0], exact.resolution), SymmetricAim(pair[1], tree.resolution)
    return pair


def tree_feasibility(robot: Robot) -> FeasibilityCache:
    """F_τ below the search's root: there it only asks whether a WRT could run near a predicted
    estimate, and 2 cm / 0.1 rad (one grid cell) is fine enough and saves most IK solves; the
    loop checks F_τ(e) exactly before anything runs."""
    return FeasibilityCache(robot, (0.02, 0.02, 0.1), snap=True)


def with_search(params: PlannerConfig, **update) -> PlannerConfig:
    """``params`` with some ``search`` fields replaced (δ, leaf, horizon, threads), validated."""
    search = {**params.search.model_dump(), **update}
    return PlannerConfig.model_validate({**params.model_dump(), "search": search})


def planning_model(cfg: ObjectConfig, level: str = "high", params: PlannerConfig | None = None,
                   robot: Robot | None = None, goal: GoalConfig | None = None,
                   coarse: PlanningModel | None = None, transitions: dict | None = None,
                   goal_reliability=None) -> PlanningModel:
    """Load (computing what is stale) everything the planner reads for ``cfg`` (its WRTs that
    never touch the object left out, in ``skipped``); ``goal``: the
    goal condition to plan with (default the object's; a calibration may scale it);
    ``goal_reliability``: the calibration's chance of real success per relative pose (or None);
    ``coarse``: for a fine-grid model, the coarse model whose tables the goal condition reads;
    ``transitions``: per WRT, its own fitted transition (a calibration's).

    Ends with one horizon-1 decision from the initial belief: it loads the compiled kernels
    (numba's machine-code cache, ~1–3 s once per process), so that decisions time the search
    and not the loading.
    """
    model = object_model(cfg)
    omegas, skipped = load_omegas(cfg, level)
    if coarse is not None:  # a fine model offers only what the coarse one can replay too
        skipped = {**{w: r for w, r in coarse.skipped.items() if w in omegas}, **skipped}
        omegas = {w: a for w, a in omegas.items() if w not in skipped}
    # the search offers only the WRTs with an Ω (a WRT that never touches is left out)
    planned = cfg if not skipped else cfg.model_copy(update={"wrts": [w for w in cfg.wrts if w.name in omegas]})
    params = params or load_planner()
    exact, tree = feasibility(cfg, params, robot or default_robot())
    planning = PlanningModel(
        object=planned,
        hand=model.hand,
        sdf=model.sdf,
        omegas=omegas,
        skipped=skipped,
        params=params,
        feasible=exact,
        tree_feasible=tree,
        goal=goal,
        goal_tables=None if coarse is None else coarse.goal_tables,
        transitions=dict(transitions or {}),
        goal_reliability=goal_reliability,
    )
    ForwardSearch(planning, horizon=1).decide(BeliefGrid.from_preset(cfg, level))
    return planning


@dataclass
class GoalStrategy:
    """open-loop and rrg-goal: no search, the goal WRT (or a reorient when it is infeasible)."""

    model: PlanningModel
    reorient: bool = True

    def decide(self, belief):
        t0 = time.perf_counter()
        e = belief.mls(self.model.params.belief)
        goal = self.model.object.goal_wrt
        action = goal.name
        if self.reorient and not self.model.feasible(goal, e):
            options = [w for w in self.model.object.wrts if w.kind == "reorient" and self.model.feasible(w, e)]
            if options:
                action = options[0].name
        return action, {"values": {}, "branches": {}, "tree": {}, "nodes": 0, "mls": e.tolist(),
                        "seconds": time.perf_counter() - t0, "horizon": 0}


def make_planner(strategy: str, model: PlanningModel, horizon: int | None = None, leaf: str | None = None):
    if strategy == "rrg-info":
        return ForwardSearch(model, horizon, leaf)
    if strategy == "rrg-goal":
        return GoalStrategy(model, reorient=True)
    if strategy == "open-loop":
        return GoalStrategy(model, reorient=False)
    from ..core.errors import ConfigError

    raise ConfigError(f"unknown strategy '{strategy}'; use one of: {', '.join(STRATEGIES)}.")
