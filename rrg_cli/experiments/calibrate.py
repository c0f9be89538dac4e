"""The ``calibrate`` stage (DESIGN.md §1): the transition model and goal mask of one object
fitted to a world, cached, and what the planner then uses (``--transition``).

This layer makes the world (a backend) and hands it to :mod:`rrg_cli.wrt.calibration`, which
only talks to it through the backend contract; a lab's robot driver is calibrated the same way.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from ..backends import make_backend, world_fingerprint
from ..core.errors import ConfigError
from ..core.object_config import ObjectConfig
from ..core.planner_config import PlannerConfig, TransitionParams, load_planner
from ..core.pose import wrap_angle
from ..core.robot_config import load_robot
from ..wrt.calibration import GOAL_MAP_VERSION, GoalSample, calibrate, fit_reliability, scaled_goal
from ..wrt.goal_reliability import GoalReliability
from ..wrt.calibration_artifact import CalibrationRecord, calibration_location, read_calibration, write_calibration
from ..wrt.precompute import hand_layout, object_model

TRANSITION_CHOICES = ("auto", "default", "calibrated")


def calibration_inputs(cfg: ObjectConfig, backend: str, world: dict | None = None) -> dict:
    """What a calibration is of: the object, the hand, the robot and the world (``world``: the
    fingerprint a robot driver states in its handshake; default: ``backend``'s own)."""
    model = object_model(cfg)
    return {
        "object": cfg.key_dump(exclude={"folder", "description"}),
        "mesh": model.mesh_digest,
        "hand": model.hand_config.model_dump(mode="json", exclude={"path"}),
        "hand_points": hand_layout(model.hand),  # the goal map's simulated contacts use them
        # not where the project lies: a clone elsewhere keeps its calibrations
        "robot": load_robot().model_dump(mode="json", exclude={"path"}),
        "world": world or world_fingerprint(backend),
    }


def _location(cfg: ObjectConfig, backend: str, world: dict | None = None):
    # a driver wrapping PyBullet states PyBullet's fingerprint: the world is the same, so is its calibration
    world = world or world_fingerprint(backend)
    return calibration_location(calibration_inputs(cfg, backend, world), f"{cfg.name}-{world['backend']}")


def calibration_key(cfg: ObjectConfig, backend: str) -> str | None:
    """The key of ``cfg``'s calibration in ``backend`` if a usable one exists, else None."""
    path, key = _location(cfg, backend)
    if not path.exists():
        return None
    return key if read_calibration(path, key) is not None else None


@dataclass(frozen=True)
class CalibrationRun:
    record: CalibrationRecord
    cached: bool


def run_calibration(cfg: ObjectConfig, backend: str = "pybullet", level: str = "high", trials: int = 20,
                    goal_trials: int = 160, seed: int = 0, force: bool = False,
                    on_step: Callable[[str], None] | None = None) -> CalibrationRun:
    """Calibrate ``cfg`` in ``backend`` unless an artifact made with the same settings exists."""
    params = load_planner()
    settings = {"level": level, "trials": int(trials), "goal_trials": int(goal_trials), "seed": int(seed),
                "goal_map": GOAL_MAP_VERSION,
                "start": params.transition.model_dump(mode="json")}
    path, key = _location(cfg, backend)
    if not force:
        rec = read_calibration(path, key)
        if rec is not None and rec.settings == settings:
            return CalibrationRun(rec, True)
    model = object_model(cfg)
    world = make_backend(backend, cfg, seed=seed)
    try:
        com = np.asarray(cfg.com if cfg.com is not None else (0.0, 0.0, 0.0), float)
        cal = calibrate(cfg, world, model.scene, model.hand, params.transition, com, level, trials, goal_trials,
                        seed, on_step)
    finally:
        close = getattr(world, "close", None)
        if close:
            close()
    write_calibration(path, key, cal, settings, calibration_inputs(cfg, backend))
    rec = read_calibration(path, key)
    return CalibrationRun(rec, False)


@dataclass(frozen=True)
class TransitionChoice:
    """The planner's parameters for one object and world, and where they came from."""

    params: PlannerConfig
    goal_scale: tuple[float, float, float]
    source: str  # "default" or "calibrated: <artifact>; goal: <goal_condition>"
    transitions: dict = field(default_factory=dict)  # WRT -> its own fitted TransitionParams
    # the goal grasp's measured chance of success per relative pose (planner.yaml goal.condition)
    goal_reliability: GoalReliability | None = None

    def goal_of(self, cfg: ObjectConfig):
        return scaled_goal(cfg.goal, self.goal_scale)

    @property
    def goal_condition(self) -> str:
        """What P(G) counts: 'reliability', 'scaled' or 'tolerance' (planner.yaml goal.condition)."""
        if self.goal_reliability is not None:
            return "reliability"
        return "scaled" if self.goal_scale != (1.0, 1.0, 1.0) else "tolerance"


def _other_calibrations(path) -> list[str]:
    """Names of the calibration artifacts beside ``path`` made for the same object and
    backend under other keys (an older world, schema or object file), the newest last."""
    stem = path.name.rsplit("-", 1)[0]
    if not path.parent.is_dir():
        return []
    others = [p for p in path.parent.glob(f"{stem}-*.h5")
              if p != path and all(c in "0123456789abcdef" for c in p.stem[len(stem) + 1:])]
    return [p.name for p in sorted(others, key=lambda p: p.stat().st_mtime)]


class StaleCalibrationWarning(UserWarning):
    """An object has a calibration, but not for this world and object file: 'auto' plans
    with the default transition model."""


def resolve_transition(cfg: ObjectConfig, backend: str, mode: str = "auto",
                       params: PlannerConfig | None = None, world: dict | None = None) -> TransitionChoice:
    """The planner's transition parameters and goal condition for ``cfg`` in ``backend``
    (whose world is ``world``, for a robot driver): 'calibrated' needs the artifact, 'default'
    ignores it, 'auto' uses it when it exists."""
    if mode not in TRANSITION_CHOICES:
        raise ConfigError(f"--transition '{mode}' is unknown; use one of: {', '.join(TRANSITION_CHOICES)}.")
    params = params or load_planner()
    if mode == "default":
        return TransitionChoice(params, (1.0, 1.0, 1.0), "default")
    path, key = _location(cfg, backend, world)
    rec = read_calibration(path, key) if path.exists() else None
    if rec is None:
        if mode == "calibrated":
            raise ConfigError(f"object '{cfg.name}' has no calibration for the {backend} world (or it is stale); "
                              f"run 'rrg calibrate --object {cfg.name} --backend {backend}' first.")
        stale = _other_calibrations(path)
        if stale:
            warnings.warn(StaleCalibrationWarning(
                f"object '{cfg.name}': the calibration {stale[-1]} was made for an older world or object file, "
                f"so the planner uses the default transition model; run 'rrg calibrate --object {cfg.name} "
                f"--backend {backend}' to fit it again."), stacklevel=2)
            return TransitionChoice(params, (1.0, 1.0, 1.0), f"default (calibration {stale[-1]} is stale)")
        return TransitionChoice(params, (1.0, 1.0, 1.0), "default")
    # the world's fit replaces the transition's physics; reorientation keeps its own (§3.10.3)
    keep = {"support": params.transition.support, "reorient_fail_base": params.transition.reorient_fail_base,
            "reorient_fail_per_std": params.transition.reorient_fail_per_std}
    fitted: TransitionParams = rec.params.model_copy(update=keep)
    own = {w: p.model_copy(update=keep) for w, p in rec.per_wrt.items()}
    condition = params.goal.condition
    scale = rec.goal_scale if condition == "scaled" else (1.0, 1.0, 1.0)
    reliability = (fit_reliability(cfg, rec.settings.get("level", "high"), rec.goal)
                   if condition == "reliability" and rec.goal else None)
    choice = TransitionChoice(params.model_copy(update={"transition": fitted}), scale, "", own, reliability)
    return replace(choice, source=f"calibrated: {rec.path}; goal: {choice.goal_condition}")


# a goal grasp is worth re-centring when its holding window's centre lies this far out in its
# tolerance box on some axis. Chosen from 90-pose goal maps in PyBullet: the powerdrill's and the
# taperoll's lopsided windows sat at 25 % and 32 % (moved, they held 88 and 66 of 90, not 61 and
# 46), the other shipped grasps' at ≤ 17 %
RECENTRE_FRACTION = 0.2
RECENTRE_MIN_SUCCESSES = 10  # a window needs grasps that held (the giant teacup's 1 of 120 has none)


def held_centre(samples: list[GoalSample]) -> np.ndarray | None:
    """The centre of the goal grasp's holding window: the median relative pose e⁻¹·w (θ wrapped)
    of the goal map's grasps that held, per axis. -> (3,), None when fewer than
    RECENTRE_MIN_SUCCESSES held.

    The data, not the fit: the logistic fit's peak can lie where no grasp held. The Brita's
    (world 6, seed 0: 14 of 120 held, their median within 1 mm and 0.02 rad of 0) peaked at
    (−1.3 cm, −0.6 cm, −0.13 rad); its goal WRT moved there held in 0 of 120."""
    held = np.array([s.rel for s in samples if s.world], float).reshape(-1, 3)
    if len(held) < RECENTRE_MIN_SUCCESSES:
        return None
    held[:, 2] = wrap_angle(held[:, 2])
    return np.median(held, axis=0)


def goal_window(cfg: ObjectConfig, rec: CalibrationRecord) -> dict:
    """Where the calibrated goal grasp holds: the centre of its holding window
    (:func:`held_centre`), the fitted P there and at the estimate, the move of the goal WRT's
    waypoints (object frame) that would put that centre at the estimate, and the fit's peak P:
    success can be declared only if that exceeds 1 − δ (planner.yaml search.delta). {} without
    a goal map."""
    if not rec.goal:
        return {}
    fit = fit_reliability(cfg, rec.settings.get("level", "high"), rec.goal)
    symmetric = cfg.goal.theta_tol is None
    held = held_centre(rec.goal)
    centre = np.zeros(3) if held is None else held
    if symmetric:
        centre[2] = 0.0
    at_best = float(fit(centre[None])[0])
    _, peak = fit.peak(symmetric=symmetric)
    delta = load_planner().search.delta
    at_centre = fit.summary()["at_centre"]
    recentre = bool(held is not None and np.any(np.abs(centre) >= RECENTRE_FRACTION * fit.box))  # the tolerances, not the fit's units
    # the hand relative to the object in the best case is r*⁻¹·H: translate by −R(−θ*)·t*, turn by −θ*
    c, s = np.cos(-centre[2]), np.sin(-centre[2])
    move = -np.array([c * centre[0] - s * centre[1], s * centre[0] + c * centre[1]])
    return {"best_rel": [float(v) for v in centre], "at_best": at_best, "at_centre": at_centre,
            "recentre": recentre, "move_xy": [float(v) for v in move], "turn": float(-centre[2]),
            "peak": peak, "declarable": bool(peak > 1.0 - delta)}
