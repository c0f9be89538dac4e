"""``calibrate``: the transition model and the goal mask fitted to a world (§3.8.5, §3.4.2).

The planner's models are guesses until the world is asked. For each WRT this stage runs τ(e)
in the world with the object at seeded poses around the estimate e (drawn from an uncertainty
preset), and records the pushes the sensors reported (:func:`observed_pushes`, as the on-line
loop sees them) and where the object really went. The transition parameters are then the
maximum-likelihood fit of those displacements under the mixture of §3.8.5, for both readings
of "the Gaussians spread as the bump grows" (:mod:`rrg_cli.wrt.transition`) and both squeeze
rules; the best-scoring one is kept.

For the goal WRT it maps the world's own judge over relative poses covering the goal region
and one grid cell beyond it, compares it with the planner's goal condition at those poses (the
tolerances and the App. C simulation's contacts) and fits the tolerances' scale per axis so
that the condition the planner uses says "success" only where the world agrees.

The world is any object with the backend contract (``core/backend.py``); this module imports
no backend. Everything random comes from ``seed``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.optimize import minimize

from ..core import pose
from ..core.backend import within_goal_tolerance
from ..core.errors import InfeasibleError
from ..core.object_config import GoalConfig, ObjectConfig
from ..core.planner_config import TransitionParams
from ..core.pose import RAD_PER_METRE
from ..geometry.hand import HandModel
from ..geometry.sensors import reported_contacts
from ..geometry.sweep import ObjectScene, simulate, waypoint_matrices
from .goal import contacts_met
from .goal_reliability import GoalReliability, fit_goal_reliability, reliability_scale
from .transition import STAY_ZONE, observed_pushes, squeezed

# a move without any sensed push larger than this (m, normalised) is an unsensed shove: the
# transition model cannot explain it (it predicts no motion) and it is left out of the fit
UNSENSED_MOVE = 0.005
FITTED = ("p_bump", "sigma_stay", "sigma_bump", "spread_per_bump", "metres_per_force", "radians_per_torque")
BOUNDS = {"p_bump": (1e-3, 0.999), "sigma_stay": (2e-4, 0.05), "sigma_bump": (5e-4, 0.1),
          "spread_per_bump": (0.0, 3.0), "metres_per_force": (0.0, 0.05), "radians_per_torque": (0.0, 5.0)}
GOAL_SCALES = (0.5, 0.75, 1.0, 1.25, 1.5)
# A WRT with at least this many moves with pushes gets its own fit of how often and how far it
# moves the object (p_b, σ_s, σ_b; the push's force and torque scales stay the pooled fit's):
# a power grasp on a handle and a sweep do not disturb an object alike
MIN_WRT_MOVES = 8
PER_WRT = ("p_bump", "sigma_stay", "sigma_bump")


@dataclass
class Move:
    """One execution of a WRT: the object's pose before and after (world, (3,)) and the pushes
    the sensors reported (positions, normals (k, 3), stages (k,))."""

    wrt: str
    before: np.ndarray
    after: np.ndarray
    push_pos: np.ndarray
    push_nrm: np.ndarray
    push_stage: np.ndarray

    @property
    def pushed(self) -> bool:
        return len(self.push_pos) > 0

    @property
    def size(self) -> float:
        """|after − before| in the normalised metric (m)."""
        return float(np.linalg.norm(_delta(self.before, self.after)))


@dataclass
class GoalSample:
    """The goal WRT run at e with the object at e·r: the world's judge and the planner's view."""

    rel: np.ndarray  # (3,) r = e⁻¹·w before the grasp
    world: bool  # the world's judge (held, inside, contacts)
    outcome: str
    contacts_ok: bool  # the App. C simulation at r has the required contacts
    squeezed: bool = False  # the fingers closed on opposite sides (transition.squeezed)
    after: np.ndarray | None = None  # (3,) the relative pose once the fingers had closed (None: not run)


@dataclass
class Calibration:
    """What the stage found: the samples, the fitted transition, the goal map and its fit."""

    moves: list[Move]
    goal: list[GoalSample]
    params: TransitionParams
    loglik_default: float  # mean log-likelihood per move under the starting parameters
    loglik_fitted: float
    candidates: dict = field(default_factory=dict)  # model/squeeze -> mean log-likelihood
    goal_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    goal_agreement_nominal: float = float("nan")
    goal_agreement: float = float("nan")
    goal_reliability: dict = field(default_factory=dict)  # GoalReliability.summary() of the goal map
    per_wrt: dict = field(default_factory=dict)  # WRT -> (its own TransitionParams, log-likelihood)
    unsensed_moves: int = 0
    seconds: float = 0.0


def _delta(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """b − a in the normalised metric (m; θ wrapped, 0.1 rad ≡ 1 cm). -> (..., 3)."""
    d = np.asarray(b, float) - np.asarray(a, float)
    d[..., 2] = pose.wrap_angle(d[..., 2]) / RAD_PER_METRE
    return d


def move_loglik(move: Move, com: np.ndarray, params: TransitionParams) -> float:
    """log P(after | before, pushes) under the mixture of §3.8.5 (normalised coordinates, no
    truncation: the grid's support is widened to 2σ where σ outgrows it). A move without
    pushes is the identity and is not scored here."""
    return float(_batch([move], com, params.squeeze).loglik(params)[0])


@dataclass(frozen=True)
class _Batch:
    """Moves with pushes as arrays, for scoring many parameter sets fast: before, after (n, 3);
    F (n, 2) summed pushes; tau (n,) their torque about each move's own centre of mass c (n, 2)."""

    before: np.ndarray
    after: np.ndarray
    F: np.ndarray
    tau: np.ndarray
    c: np.ndarray

    def loglik(self, params: TransitionParams) -> np.ndarray:
        """(n,) log-likelihood of every move (as :func:`rrg_cli.wrt.transition.bump_poses`)."""
        dth = params.radians_per_torque * self.tau
        cd, sd = np.cos(dth), np.sin(dth)
        ox, oy = self.before[:, 0] - self.c[:, 0], self.before[:, 1] - self.c[:, 1]
        wb = np.stack([self.c[:, 0] + cd * ox - sd * oy + params.metres_per_force * self.F[:, 0],
                       self.c[:, 1] + sd * ox + cd * oy + params.metres_per_force * self.F[:, 1],
                       self.before[:, 2] + dth], axis=1)
        bump = np.linalg.norm(_delta(self.before, wb), axis=1)
        if params.model == "shrink":
            p_stay = (1.0 - params.p_bump) / (1.0 + bump / STAY_ZONE)
            s_stay = np.full(len(bump), params.sigma_stay)
            s_bump = np.full(len(bump), params.sigma_bump)
        else:
            p_stay = np.full(len(bump), 1.0 - params.p_bump)
            s_stay = params.sigma_stay + params.spread_per_bump * bump
            s_bump = params.sigma_bump + params.spread_per_bump * bump

        def log_gauss3(d, sigma):
            return -1.5 * np.log(2 * np.pi * sigma**2) - 0.5 * np.sum(d * d, axis=1) / sigma**2

        stay = np.log(np.maximum(p_stay, 1e-300)) + log_gauss3(_delta(self.before, self.after), s_stay)
        moved = np.log(np.maximum(1.0 - p_stay, 1e-300)) + log_gauss3(_delta(wb, self.after), s_bump)
        return np.logaddexp(stay, moved)


def _batch(moves: list[Move], com: np.ndarray, squeeze: str) -> _Batch:
    from .transition import push_forces

    rule = TransitionParams(p_bump=0.5, sigma_stay=0.01, sigma_bump=0.01, metres_per_force=0.0,
                            radians_per_torque=0.0, squeeze=squeeze, support=(0.02, 0.2),
                            reorient_fail_base=0.0, reorient_fail_per_std=0.0)
    com = np.asarray(com, float).reshape(3)
    before, after, F, tau, c = [], [], [], [], []
    for m in moves:
        if not m.pushed:
            continue
        f, tau0 = push_forces(m.push_pos, m.push_nrm, m.push_stage, rule)
        cw = pose.apply(m.before, com[None])[0, :2]
        before.append(m.before), after.append(m.after), F.append(f), c.append(cw)
        tau.append(tau0 - (cw[0] * f[1] - cw[1] * f[0]))
    if not before:
        z = np.zeros((0, 3))
        return _Batch(z, z, np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)))
    return _Batch(np.array(before, float), np.array(after, float), np.array(F, float), np.array(tau, float),
                  np.array(c, float))


def mean_loglik(moves: list[Move], com: np.ndarray, params: TransitionParams) -> float:
    """Mean log-likelihood per move with pushes (nan when there is none)."""
    ll = _batch(moves, com, params.squeeze).loglik(params)
    return float(np.mean(ll)) if len(ll) else float("nan")


def fit_transition(moves: list[Move], com: np.ndarray, start: TransitionParams,
                   model: str, squeeze: str, seed: int = 0, restarts: int = 4,
                   fitted: tuple[str, ...] = FITTED) -> tuple[TransitionParams, float]:
    """Maximum-likelihood transition parameters for ``model`` and ``squeeze`` from ``moves``
    (those with pushes), from ``start`` and ``restarts`` seeded random starts; only the
    parameters named in ``fitted`` move. -> (parameters, mean log-likelihood per move)."""
    batch = _batch(moves, com, squeeze)
    base = start.model_copy(update={"model": model, "squeeze": squeeze})
    names = [n for n in fitted if not (model == "shrink" and n == "spread_per_bump")]
    lo = np.array([BOUNDS[n][0] for n in names])
    hi = np.array([BOUNDS[n][1] for n in names])

    def params_of(x):
        return base.model_copy(update={n: float(v) for n, v in zip(names, x)})

    def cost(x):
        return -float(np.mean(batch.loglik(params_of(x))))

    rng = np.random.default_rng(seed)
    x0 = np.clip([getattr(base, n) for n in names], lo, hi)
    starts = [x0] + [lo + (hi - lo) * rng.uniform(0.02, 0.5, len(names)) for _ in range(restarts)]
    best = None
    for x in starts:
        r = minimize(cost, x, method="L-BFGS-B", bounds=list(zip(lo, hi)))
        if best is None or r.fun < best.fun:
            best = r
    return params_of(best.x), float(-best.fun)


def collect_moves(cfg: ObjectConfig, backend, level: str, trials: int, seed: int,
                  on_step: Callable[[str, int], None] | None = None) -> list[Move]:
    """Run every non-reorient WRT of ``cfg`` ``trials`` times at e = the resting pose, the
    object at e·r with r drawn from the ``level`` preset (seeded, within its grid)."""
    rng = np.random.default_rng(seed)
    e = np.asarray(cfg.resting_pose, float)
    preset = cfg.preset(level)
    sigma = np.asarray(preset.sigma, float)
    half = (np.asarray(preset.grid.shape) - 1) / 2.0 * np.asarray(preset.grid.spacing)
    moves = []
    for wrt in cfg.wrts:
        if wrt.kind == "reorient":  # moves the object on purpose: §3.10.3's own model
            continue
        for i in range(trials):
            r = np.clip(rng.normal(0.0, 1.0, 3) * sigma, -half, half)
            backend.reset(pose.compose(e, r))
            before = np.asarray(backend.true_pose(), float)
            try:
                obs = backend.execute(wrt, e)
            except InfeasibleError:
                continue
            after = np.asarray(backend.true_pose(), float)
            p, n, s = observed_pushes(obs)
            moves.append(Move(wrt.name, before, after, p, n, s))
            if on_step:
                on_step(wrt.name, i)
    return moves


# the goal map's shares of poses: tight about the estimate (a quarter of the narrowest preset's
# σ: the belief's finest resolution, the fine grid's 0.25 cm), about the estimate (the narrowest
# σ, at most half the tolerance: where the belief is when the loop weighs declaring), uniform
# inside the tolerances (where the planner declares), and over them and one grid cell beyond.
# A grasp that holds only a few millimetres about the estimate (the Brita's and the giant
# teacup's handle grasps, ±1 cm and ±0.1 rad in PyBullet) met 1 and 0 of 120 poses drawn
# uniformly inside their ±5 cm, ±0.5 rad tolerances: the fit then said "never" everywhere; with
# the near share only, the teacup's map had 2 of 120 poses within 3 mm (where 17 of 20 held) and
# its fit said 0.37 at the estimate, so success was never declared however sure the belief.
GOAL_SHARES = (0.25, 0.25, 0.25, 0.25)
TIGHT_FRACTION = 0.25  # the tight share's σ, of the near share's
GOAL_MAP_VERSION = 2  # 2: the tight share (1: near, inside, beyond)


def _goal_reach(cfg: ObjectConfig, level: str) -> tuple[np.ndarray, np.ndarray]:
    """The goal map's tolerances and their reach one ``level`` grid cell beyond (θ over the
    preset's grid when the goal ignores θ). -> ((3,), (3,))"""
    g = cfg.goal
    spacing = np.asarray(cfg.preset(level).grid.spacing, float)
    half = (np.asarray(cfg.preset(level).grid.shape) - 1) / 2.0 * spacing
    tol = reliability_scale(g, half[2])
    return tol, tol + np.array([spacing[0], spacing[1], spacing[2] if g.theta_tol is not None else 0.0])


def near_sigma(cfg: ObjectConfig, level: str) -> np.ndarray:
    """The spread of the goal map's poses about the estimate: the narrowest preset's σ, at most
    half the tolerance. -> (3,)"""
    tol, _ = _goal_reach(cfg, level)
    return np.minimum(np.min([p.sigma for p in cfg.uncertainty.values()], axis=0), tol / 2.0)


def goal_poses(cfg: ObjectConfig, level: str, count: int, seed: int) -> np.ndarray:
    """Relative poses for the goal map, :data:`GOAL_SHARES` of them tight about the estimate,
    about it, inside the tolerances and one ``level`` grid cell beyond (θ over the preset's grid
    when the goal ignores θ), in a seeded shuffled order. -> (count, 3)."""
    rng = np.random.default_rng(seed)
    tol, reach = _goal_reach(cfg, level)
    sigma = near_sigma(cfg, level)
    sizes = np.floor(np.asarray(GOAL_SHARES) * count).astype(int)
    sizes[-1] = count - sizes[:-1].sum()
    tight, near, inside, beyond = sizes
    poses = np.concatenate([np.clip(rng.normal(0.0, TIGHT_FRACTION * sigma, (tight, 3)), -tol, tol),
                            np.clip(rng.normal(0.0, sigma, (near, 3)), -tol, tol),
                            rng.uniform(-tol, tol, (inside, 3)),
                            rng.uniform(-reach, reach, (beyond, 3))])
    return poses[rng.permutation(count)]


def simulated_contacts_ok(scene: ObjectScene, hand: HandModel, cfg: ObjectConfig, rel: np.ndarray) -> np.ndarray:
    """Does the App. C simulation of the goal WRT at each relative pose (n, 3) have the goal's
    required contacts? -> (n,) bool (the contact half of the planner's goal condition)."""
    goal_wrt = cfg.goal_wrt
    rel = np.asarray(rel, float).reshape(-1, 3)
    if not cfg.goal.contacts:
        return np.ones(len(rel), bool)
    sw = simulate(scene, hand, waypoint_matrices(goal_wrt.waypoints), goal_wrt.spread, goal_wrt.close,
                  goal_wrt.open_angle, rel)
    sensor, _, _ = reported_contacts(hand, goal_wrt.spread, goal_wrt.open_angle, sw)
    inv = pose.inverse(rel)[:, None, :]
    obj_pos = pose.apply(inv, sw.contact_pos.astype(float))
    obj_nrm = pose.rotate(inv, sw.contact_nrm.astype(float))
    return contacts_met(cfg.goal, hand, sensor, obj_pos, obj_nrm)


def collect_goal(cfg: ObjectConfig, backend, scene: ObjectScene, hand: HandModel, level: str, count: int,
                 seed: int, on_step: Callable[[int], None] | None = None) -> list[GoalSample]:
    """The world's judge of the goal WRT at e with the object at e·r, for ``count`` poses r."""
    e = np.asarray(cfg.resting_pose, float)
    rel = goal_poses(cfg, level, count, seed)
    sim_ok = simulated_contacts_ok(scene, hand, cfg, rel)
    out = []
    for i, r in enumerate(rel):
        backend.reset(pose.compose(e, r))
        sq, after = False, None
        try:
            # run first to read the contacts; lift_and_check grasps with this execution
            _, cnrm, cstage = observed_pushes(backend.execute(cfg.goal_wrt, e))
            sq = squeezed(cnrm, cstage)
            res = backend.lift_and_check(cfg.goal_wrt, e, cfg.goal)
            world, outcome = bool(res.success), res.outcome
            after = None if res.relative_pose is None else np.asarray(res.relative_pose, float).reshape(3)
        except InfeasibleError:
            world, outcome = False, "infeasible"
        out.append(GoalSample(np.asarray(r, float), world, outcome, bool(sim_ok[i]), sq, after))
        if on_step:
            on_step(i)
    return out


# a squeeze aligned the object when it left it within this of the common angle. Chosen: squeezed
# goal grasps in PyBullet left the teabox within 0.01 rad of the hand (RRG-Goal trial records)
ALIGN_TOL = 0.02  # rad
ALIGN_MIN_SQUEEZES = 10  # squeezes that started farther than ALIGN_TOL from it, to measure it at all
ALIGN_MIN_ALIGNED = 3  # fewer aligned ones are chance


def fit_alignment(samples: list[GoalSample]) -> tuple[float, float]:
    """How often a squeeze of the goal grasp turns the object into line with the hand, and to
    which relative angle: (align_p, align_theta) of TransitionParams; (0, 0) when the goal
    map's squeezes do not show it.

    The angle is the densest ALIGN_TOL-window of the squeezed grasps' angles after closing;
    align_p the share of the squeezes that began outside that window and ended in it, counted
    against one more (the fit claims no more than it saw)."""
    sq = [s for s in samples if s.squeezed and s.after is not None]
    if not sq:
        return 0.0, 0.0
    after = pose.wrap_angle(np.array([s.after[2] for s in sq], float))
    before = pose.wrap_angle(np.array([s.rel[2] for s in sq], float))
    near = np.abs(pose.wrap_angle(after[:, None] - after[None, :])) <= ALIGN_TOL
    centre = float(np.median(after[near[int(np.argmax(near.sum(axis=1)))]]))
    started_off = np.abs(pose.wrap_angle(before - centre)) > ALIGN_TOL
    ended_on = np.abs(pose.wrap_angle(after - centre)) <= ALIGN_TOL
    aligned = int(np.sum(started_off & ended_on))
    if started_off.sum() < ALIGN_MIN_SQUEEZES or aligned < ALIGN_MIN_ALIGNED:
        return 0.0, 0.0
    return aligned / (int(started_off.sum()) + 1), centre


def scaled_goal(goal: GoalConfig, scale) -> GoalConfig:
    """``goal`` with its tolerances multiplied by ``scale`` (x, y, θ)."""
    sx, sy, st = scale
    return goal.model_copy(update={"x_tol": goal.x_tol * sx, "y_tol": goal.y_tol * sy,
                                   "theta_tol": None if goal.theta_tol is None else goal.theta_tol * st})


def goal_predictions(goal: GoalConfig, samples: list[GoalSample], scale=(1.0, 1.0, 1.0)) -> np.ndarray:
    """The planner's goal condition at each sample's pose, tolerances scaled. -> (n,) bool."""
    rel = np.array([s.rel for s in samples]).reshape(-1, 3)
    ok = np.array([s.contacts_ok for s in samples], bool)
    return within_goal_tolerance(scaled_goal(goal, scale), rel) & ok


def fit_goal_scale(goal: GoalConfig, samples: list[GoalSample]) -> tuple[tuple[float, float, float], float]:
    """Per-axis tolerance scales (from GOAL_SCALES) whose goal condition agrees best with the
    world, a false "success" counting twice a false "failure" (a declared success that fails
    costs more than one more grasp); ties go to the scale nearest 1. -> (scale, agreement)."""
    world = np.array([s.world for s in samples], bool)
    thetas = GOAL_SCALES if goal.theta_tol is not None else (1.0,)
    best, best_key = (1.0, 1.0, 1.0), None
    for sx in GOAL_SCALES:
        for sy in GOAL_SCALES:
            for st in thetas:
                pred = goal_predictions(goal, samples, (sx, sy, st))
                cost = 2 * int(np.sum(pred & ~world)) + int(np.sum(~pred & world))
                key = (cost, abs(np.log(sx)) + abs(np.log(sy)) + abs(np.log(st)))
                if best_key is None or key < best_key:
                    best, best_key = (sx, sy, st), key
    agreement = float(np.mean(goal_predictions(goal, samples, best) == world)) if samples else float("nan")
    return best, agreement


def fit_reliability(cfg: ObjectConfig, level: str, samples: list[GoalSample]) -> GoalReliability:
    """The goal grasp's chance of real success over relative poses, fitted to ``samples`` in
    units of the tolerances or of the map's spread about the estimate (θ in the tolerances'
    units when the goal ignores it)."""
    grid = cfg.preset(level).grid
    theta_range = (grid.shape[2] - 1) / 2.0 * grid.spacing[2]
    rel = np.array([s.rel for s in samples], float).reshape(-1, 3)
    narrow = near_sigma(cfg, level)
    if cfg.goal.theta_tol is None:
        narrow[2] = theta_range
    return fit_goal_reliability(cfg.goal, theta_range, rel, np.array([s.contacts_ok for s in samples], bool),
                                np.array([s.world for s in samples], bool), scales=(narrow,))


def calibrate(cfg: ObjectConfig, backend, scene: ObjectScene, hand: HandModel, start: TransitionParams,
              com: np.ndarray, level: str, trials: int, goal_trials: int, seed: int,
              on_step: Callable[[str], None] | None = None) -> Calibration:
    """The whole stage against ``backend``: collect, fit the transition, map and fit the goal."""
    t0 = time.perf_counter()
    moves = collect_moves(cfg, backend, level, trials, seed,
                          None if on_step is None else (lambda w, i: on_step(f"move:{w}")))
    unsensed = sum(1 for m in moves if not m.pushed and m.size > UNSENSED_MOVE)
    default_ll = mean_loglik(moves, com, start)
    candidates, best = {}, None
    if any(m.pushed for m in moves):
        for model in ("spread", "shrink"):
            for squeeze in ("balanced", "unit"):
                params, ll = fit_transition(moves, com, start, model, squeeze, seed)
                candidates[f"{model}/{squeeze}"] = ll
                if best is None or ll > best[1]:
                    best = (params, ll)
    params, fitted_ll = best if best is not None else (start, default_ll)
    per_wrt = {}
    for name in dict.fromkeys(m.wrt for m in moves):
        own = [m for m in moves if m.wrt == name and m.pushed]
        if len(own) >= MIN_WRT_MOVES:
            per_wrt[name] = fit_transition(own, com, params, params.model, params.squeeze, seed, restarts=1,
                                           fitted=PER_WRT)
    goal = collect_goal(cfg, backend, scene, hand, level, goal_trials, seed + 1,
                        None if on_step is None else (lambda i: on_step("goal")))
    align_p, align_theta = fit_alignment(goal) if cfg.goal.theta_tol is not None else (0.0, 0.0)
    if align_p > 0:  # θ that matters only: a goal that ignores it cannot be helped by lining it up
        name = cfg.goal_wrt.name
        own, ll = per_wrt.get(name, (params, fitted_ll))
        per_wrt[name] = (own.model_copy(update={"align_p": align_p, "align_theta": align_theta}), ll)
    world = np.array([s.world for s in goal], bool)
    nominal = float(np.mean(goal_predictions(cfg.goal, goal) == world)) if goal else float("nan")
    scale, agreement = fit_goal_scale(cfg.goal, goal) if goal else ((1.0, 1.0, 1.0), float("nan"))
    reliability = fit_reliability(cfg, level, goal).summary()
    return Calibration(moves=moves, goal=goal, params=params, loglik_default=default_ll,
                       loglik_fitted=fitted_ll, candidates=candidates, goal_scale=scale, goal_reliability=reliability,
                       goal_agreement_nominal=nominal, goal_agreement=agreement, per_wrt=per_wrt,
                       unsensed_moves=unsensed,
                       seconds=time.perf_counter() - t0)
