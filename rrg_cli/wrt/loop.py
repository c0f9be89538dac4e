"""The on-line loop (§3.9, §3.11, §4.1.4): belief → decide → execute → observe → update.

It stops when the belief says the goal WRT at the most likely state succeeds with
probability above 1 − δ, or at the action cap (after the 9th action the goal WRT runs
open-loop); then the backend lifts and judges the grasp. The backend is any object with the
:class:`rrg_cli.core.backend.Backend` methods: this module never imports one.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Callable

import numpy as np

from ..core import pose
from ..core.backend import Backend, GraspOutcome
from ..core.errors import InfeasibleError
from ..core.object_config import ObjectConfig
from ..core.observation import Observation, reorient_holds
from ..geometry.hand import hand_points
from ..core.object_config import GridSpec
from .belief import BeliefGrid, EmptyBeliefError
from .likelihood import missed_contact_loglik, observation_loglik
from .planner import make_planner
from .resolution import Reading, border_mass, coarsen, gaussian_on, refilter, resample, window_mass
from .search import PlanningModel
from .transition import observed_pushes, reorient
from .update import update


@dataclass
class StepRecord:
    index: int
    wrt: str
    kind: str
    e: list
    contacts: int
    sensors: list
    entropy: float
    mean: list
    cov: list
    p_goal: float
    plan_seconds: float
    execute_seconds: float
    update_seconds: float
    zero_likelihood: bool = False
    risk: float = 0.0  # R_τ at e before the WRT ran: P(first touch by an unsensed part) (§5.2.1)
    resolution: str = "coarse"  # the grid the belief is on after the step (coarse or fine)
    # a goal grasp's P(G) judged by its readings on the pose it met (what declares it); else None
    p_grasp: float | None = None
    values: dict = field(default_factory=dict)
    belief_xy: list | None = None  # the belief summed over θ, for pictures
    # for pictures: the grid belief_xy lies on (centre, spacing, shape: it changes with the
    # resolution) and the object's pose after the step where the world knows it
    picture: dict | None = None


@dataclass
class TrialResult:
    object: str
    strategy: str
    seed: int
    true_pose: list | None
    success: bool
    declared_success: bool
    outcome: str
    actions: int
    steps: list[StepRecord]
    seconds: float
    grid: dict
    final_mls: list
    details: dict = field(default_factory=dict)

    def summary(self) -> dict:
        d = asdict(self)
        for s in d["steps"]:
            s.pop("belief_xy", None)
            s.pop("picture", None)
        return d


def observation_reading(model: PlanningModel, wrt, obs: Observation, e, moves: bool = True) -> Reading:
    """The belief update (§3.7) of ``wrt`` executed at ``e`` with observation ``obs``,
    replayable on any grid: the pushes' transition, then the contacts, the swept path, an
    unsensed stop and the contacts the simulation predicted but the world did not show.
    ``moves=False`` leaves out the transition: the readings then weigh the pose the WRT met."""
    params = model.params
    e = np.asarray(e, float)
    local = hand_points(model.hand, wrt.spread, np.full(model.hand.n_fingers, wrt.open_angle))
    stop_points = local @ obs.stop_pose[:3, :3].T + obs.stop_pose[:3, 3]
    cpos, cnrm, cstage = observed_pushes(obs) if moves else (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, int))
    table = (model.goal_tables or {}).get(wrt.name) or model.omegas[wrt.name].table  # a table covering every θ

    def apply(b: BeliefGrid):
        cells = b.poses().reshape(-1, 3)
        missed = missed_contact_loglik(table, cells, e, obs)

        def loglik(prior: np.ndarray) -> np.ndarray:
            return (observation_loglik(model.sdf, model.hand, cells, obs, swept=True, stop_points=stop_points,
                                       prior=prior.ravel(), swept_path=params.belief.swept_path,
                                       grid=(b.shape, b.spacing)) + missed).reshape(prior.shape)

        res = update(b, loglik, cpos, cnrm, model.com, model.transition_for(wrt.name), cstage, ran_at=float(e[2]))
        return res.belief, res.zero_likelihood

    return Reading(apply)


def folds_theta(model: PlanningModel) -> bool:
    """Does the loop keep ``model``'s belief over x, y only? (``belief.symmetric_theta: fold``
    and an object whose θ no contact can tell and no goal needs, ``model.turn_invariant``.)"""
    return model.params.belief.symmetric_theta == "fold" and model.turn_invariant


def initial_belief(cfg: ObjectConfig, model: PlanningModel, level: str) -> BeliefGrid:
    """The belief a trial of ``cfg`` starts from: the ``level`` preset's Gaussian at the resting
    pose, θ folded onto the resting pose's when :func:`folds_theta`."""
    belief = BeliefGrid.from_preset(cfg, level)
    return belief.folded_theta() if folds_theta(model) else belief


def run_trial(
    cfg: ObjectConfig,
    model: PlanningModel,
    strategy: str,
    backend: Backend,
    true_pose,
    seed: int,
    level: str = "high",
    horizon: int | None = None,
    leaf: str | None = None,
    on_step: Callable[[StepRecord, BeliefGrid], None] | None = None,
    keep_beliefs: bool = False,
    fine_model: PlanningModel | None = None,
) -> TrialResult:
    """One grasp attempt of ``cfg`` from its ``level`` initial belief, the object truly at ``true_pose``
    (None: where the world put it — a robot's — and the result's ``true_pose`` is what the
    backend then reports, None when it cannot know).

    ``on_step(record, belief)`` is called after every executed WRT with its record and the
    updated belief (the one the next decision reads), so diagnostics see the belief without
    reaching into the loop; it must not modify the belief.
    ``fine_model``: the planning model on the low-uncertainty grid's Ω; with it (and
    ``resolution.enabled``) a high-uncertainty belief moves to a fine grid once its mass fits
    there (:mod:`rrg_cli.wrt.resolution`).
    """
    t_start = time.perf_counter()
    params = model.params
    res_params = params.resolution
    models = {"coarse": model, "fine": fine_model}
    planners = {"coarse": make_planner(strategy, model, horizon, leaf)}
    variable = fine_model is not None and res_params.enabled and level == "high"
    if variable:
        planners["fine"] = make_planner(strategy, fine_model, horizon, leaf)
    fine_grid = GridSpec(shape=tuple(res_params.fine_shape), spacing=tuple(res_params.fine_spacing))
    fold = folds_theta(model)
    belief = initial_belief(cfg, model, level)
    coarse_frame = (belief.centre, belief.grid)  # where the coarse belief lives
    resolution = "coarse"
    readings: list[Reading] = []  # since the last reorientation, for re-filtering on a fine grid
    restart: BeliefGrid | None = None  # the belief right after the last reorientation
    goal = cfg.goal_wrt
    backend.reset(None if true_pose is None else np.asarray(true_pose, float))
    if true_pose is None:  # a robot's trial: the driver places the object; a simulator driver says where
        true_pose = backend.true_pose()
    steps: list[StepRecord] = []
    declared = False
    outcome: GraspOutcome | None = None
    last = None  # (wrt name, e) of the last execution
    max_actions = params.search.max_actions
    delta = params.search.delta
    # a goal grasp whose measured chance of success is below 1 − δ even where the pose is known
    # exactly can never be declared a success; it is run (undeclared) once P(G) comes as close
    # to that ceiling as 1 − δ asks of a certain one, rather than gathering information to the
    # last action for a confidence no information can give
    ceiling = model.goal_ceiling()
    grasp_at = 1.0 - delta if ceiling >= 1.0 - delta else (1.0 - delta) * ceiling

    def settle(b: BeliefGrid) -> BeliefGrid:
        """The belief as the loop keeps it: over x, y only for a folded θ."""
        return b.folded_theta() if fold else b

    def reading(wrt, obs, e) -> Reading:
        return observation_reading(model, wrt, obs, e)

    def rescale(zero: bool) -> bool:
        """Move the belief between grids (§4.2, §5.2.1). -> whether the last observation was
        impossible on the grid the belief ends on."""
        nonlocal belief, resolution
        if not variable:
            return zero
        if resolution == "coarse" and not zero:
            m = belief.mls(params.belief)
            if window_mass(belief, m, fine_grid) >= 1.0 - res_params.switch_mass:
                fine = switch_up(m)
                if fine is not None:
                    belief, resolution = fine, "fine"
            return zero
        if resolution == "fine" and (zero or border_mass(belief, res_params.border_cells) > res_params.back_mass):
            # the mass drifted to the window's border: a window re-centred on it, else coarse
            recentred = None if zero else switch_up(belief.mls(params.belief))
            if recentred is not None and border_mass(recentred, res_params.border_cells) <= res_params.back_mass:
                belief = recentred
            else:
                belief, resolution = settle(coarsen(belief, *coarse_frame)), "coarse"
        return zero

    def switch_up(m) -> BeliefGrid | None:
        """The belief on the fine window centred at m (re-filtered or resampled), or None when
        the window holds none of it (the belief since the last reorientation can lie elsewhere)."""
        try:
            if res_params.method == "resample":
                return settle(resample(belief, m, fine_grid))
            prior = (resample(restart, m, fine_grid) if restart is not None else
                     gaussian_on(fine_grid, m, cfg.resting_pose, cfg.preset(level).sigma))
            fine, impossible = refilter(settle(prior), readings, settle)
        except EmptyBeliefError:
            return None
        return None if impossible else fine

    def act(wrt, e, info, plan_s):
        """Execute ``wrt`` at ``e``, update the belief; returns False if it could not run."""
        nonlocal belief, last, outcome, restart, coarse_frame
        now = models[resolution]
        e = now.aim(wrt, e)
        if not now.feasible(wrt, e):  # F_τ(e) (§3.8.2), for every backend alike
            outcome = GraspOutcome(False, "infeasible", details={"reason": f"WRT '{wrt.name}' is infeasible at the MLS",
                                                                  "wrt": wrt.name, "mls": np.asarray(e).tolist()})
            return False
        risk = now.risk(belief, e, wrt.name)
        t1 = time.perf_counter()
        try:
            obs = backend.execute(wrt, e)
        except InfeasibleError as exc:
            outcome = GraspOutcome(False, "infeasible", details={"reason": str(exc), "wrt": wrt.name, "mls": e.tolist()})
            return False
        exec_s = time.perf_counter() - t1
        t2 = time.perf_counter()
        p_grasp = None
        if wrt.name == goal.name and strategy != "open-loop":
            # G (§3.4.2) is a property of the pose the grasp met, and the goal map (App. C, and
            # the calibration's world outcomes) is indexed by it: judged with the readings but
            # without the squeeze's transition, which would count the grasp's push twice
            met, impossible = observation_reading(model, wrt, obs, e, moves=False).update(belief)
            # a folded belief holds θ on its middle cell: judged there, not at e's turn for reach
            judged = np.array([e[0], e[1], met.centre[2]]) if fold else np.asarray(e, float)
            p_grasp = 0.0 if impossible else now.success(met, judged)
        r = reading(wrt, obs, np.asarray(e, float))
        belief, zero = r.update(belief)
        belief = settle(belief)
        readings.append(r)
        if wrt.kind == "reorient" and reorient_holds(obs.finger_contact):
            # the hand turns what it holds about the estimate's centre of mass (§3.10.3)
            about = pose.apply(np.asarray(e, float), model.com[None])[0, :2]
            belief = settle(reorient(belief, wrt.rotation, params.transition, model.com, about=about))
            readings.clear()
            restart = belief
            if resolution == "coarse":
                coarse_frame = (belief.centre, belief.grid)
        zero = rescale(zero)
        upd_s = time.perf_counter() - t2
        now = models[resolution]
        last = (wrt.name, np.asarray(e, float))
        rec = StepRecord(
            index=len(steps) + 1, wrt=wrt.name, kind=wrt.kind, e=np.asarray(e).tolist(), contacts=len(obs.contacts),
            sensors=[c.sensor for c in obs.contacts], entropy=belief.entropy(), mean=belief.mean().tolist(),
            cov=belief.cov().tolist(), p_goal=now.success(belief, belief.mls(params.belief)),
            plan_seconds=plan_s, execute_seconds=exec_s, update_seconds=upd_s,
            zero_likelihood=zero, risk=risk, resolution=resolution, p_grasp=p_grasp, values=info.get("values", {}),
            belief_xy=belief.probs.sum(axis=2).tolist() if keep_beliefs else None,
            picture=_picture_frame(belief, backend) if keep_beliefs else None,
        )
        steps.append(rec)
        if on_step:
            on_step(rec, belief)
        return True

    def last_goal_p() -> float | None:
        """P(G) of the goal grasp just run, judged with its readings; None when the last action
        was no goal grasp (or the strategy, open-loop, declares nothing)."""
        return steps[-1].p_grasp if steps else None

    while len(steps) < max_actions and outcome is None:
        now = models[resolution]
        e = belief.mls(params.belief)
        if strategy != "open-loop" and steps:
            # §3.4.2: the goal WRT just run at e_last, judged with the updated belief ...
            if (p := last_goal_p()) is not None and p > grasp_at:
                declared = p > 1.0 - delta
                break
            # ... or the goal WRT at the new most likely state: run it, and judge it as above by
            # what it sensed (declared on its prediction instead, 4 of the powerdrill's 5 declared
            # failures at low uncertainty were such a grasp that then felt one or two contacts)
            if now.success(belief, e) > grasp_at:
                act(goal, e, {"values": {}}, 0.0)
                continue
        if strategy == "open-loop" and steps:
            break
        t0 = time.perf_counter()
        if len(steps) == max_actions - 1:  # §4.1.4: the 10th action is the goal WRT, open-loop
            action, info = goal.name, {"values": {}}
        else:
            action, info = planners[resolution].decide(belief)
        plan_s = time.perf_counter() - t0
        if action is None:
            outcome = GraspOutcome(False, "infeasible", details={"reason": "no WRT is feasible at the MLS", "mls": e.tolist()})
            break
        act(cfg.wrt(action), e, info, plan_s)

    final_e = belief.mls(params.belief)
    if outcome is None and not declared and (p := last_goal_p()) is not None:  # max_actions ended on a goal grasp
        declared = p > 1.0 - delta
    if outcome is None:
        e_goal = last[1] if last is not None and last[0] == goal.name else models[resolution].aim(goal, final_e)
        try:
            outcome = backend.lift_and_check(goal, e_goal, cfg.goal)
        except InfeasibleError as exc:
            outcome = GraspOutcome(False, "infeasible", details={"reason": str(exc)})
    return TrialResult(
        object=cfg.name, strategy=strategy, seed=int(seed),
        true_pose=None if true_pose is None else [float(v) for v in true_pose],
        success=bool(outcome.success), declared_success=declared, outcome=outcome.outcome,
        actions=len(steps), steps=steps, seconds=time.perf_counter() - t_start,
        grid={"centre": belief.centre.tolist(), "spacing": belief.spacing.tolist(), "shape": list(belief.shape)},
        final_mls=final_e.tolist(), details=outcome.details,
    )


def _picture_frame(belief, backend) -> dict:
    """The belief's grid and, if the world can tell, the object's pose now (a pushed object
    is no longer where the trial put it)."""
    truth = getattr(backend, "true_pose", None)
    now = None if truth is None else truth()  # a robot's backend answers None
    return {"centre": belief.centre.tolist(), "spacing": belief.spacing.tolist(), "shape": list(belief.shape),
            "true_pose": None if now is None else [float(v) for v in now]}


def sample_true_pose(cfg: ObjectConfig, level: str, seed: int) -> np.ndarray:
    """A true pose drawn from the initial uncertainty (§4.2: 'placed at random positions drawn
    from the same distribution as the initial uncertainty'), reproducible from ``seed``.

    Draws are truncated to the belief grid (redrawn until inside): a pose the grid cannot
    represent can never be found, which would measure the grid's extent, not the method.
    """
    rng = np.random.default_rng(seed)
    preset = cfg.preset(level)
    sigma = np.asarray(preset.sigma, float)
    half = (np.asarray(preset.grid.shape) - 1) / 2.0 * np.asarray(preset.grid.spacing)
    while True:
        offset = rng.normal(0.0, 1.0, 3) * sigma
        if np.all(np.abs(offset) <= half):
            return np.asarray(cfg.resting_pose, float) + offset
