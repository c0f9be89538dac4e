"""``rrg check``: an object's WRT set judged before any precompute.

Per WRT, at the nominal pose (the resting pose, the object exactly where it is thought to be)
and over the 95 % region of an uncertainty preset's initial belief:

- *touch*: the noise-free App. C simulation of the WRT touches the object at the nominal pose
  (and the fraction of the region where it does);
- *feasible*: F_τ(e₀) — IK, joint limits, table (App. B.2) — and the fraction of estimates in
  the region where it holds;
- *start*: the hand at the first waypoint is clear of the object wherever the object may be in
  the region (a WRT that starts inside the object cannot be run).

For the set: the §3.10.4 sufficiency test (:mod:`rrg_cli.wrt.sufficiency`) along x, y, θ, and
the goal grasp at the nominal pose judged in the geometric world. Every failure is listed at
once with its reason and its fix. Costs the object's SDF (cached, shared with precompute) and
a few hundred simulated poses per WRT.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..backends.geometric import GeometricBackend
from ..core import pose
from ..core.object_config import GoalConfig, GridSpec, ObjectConfig, WRTConfig
from ..geometry.hand import hand_points
from ..geometry.sdf import query
from ..geometry.sweep import waypoint_matrices
from ..robot.feasibility import feasible
from ..robot.wam import Robot
from ..wrt import sufficiency
from ..wrt.omega import OmegaTable, compute_omega, grid_poses
from ..wrt.precompute import ObjectModel, object_model

CHI2_3_95 = 7.8147  # the 95 % quantile of χ² with 3 degrees of freedom: the region's boundary
REGION_SHAPE = (9, 9, 9)  # cells over the region's bounding box, per dimension (odd: the nominal is one)
FEASIBLE_SAMPLES = 16  # estimates in the region at which F_τ is asked (an IK solve each, ~5 ms)
LOW_FEASIBLE = 0.5  # below this fraction of the region a WRT is feasible too rarely to help: a warning


@dataclass(frozen=True)
class Failure:
    """One failed check: which WRT (None: the set), which check, why, and what would fix it."""

    wrt: str | None
    check: str
    reason: str
    fix: str


@dataclass
class WRTCheck:
    name: str
    kind: str
    touches: bool
    touch_fraction: float  # of the region's poses
    feasible: bool
    feasible_reason: str
    feasible_fraction: float  # of sampled estimates in the region
    start_clearance: float  # m: the least signed distance of the hand at waypoint 0 over the region
    informs: list[str]  # the dimensions its nominal contacts alone pin
    picture: str | None = None
    # for the pictures (not in the JSON): waypoints (n, 4, 4) and the stop (4, 4), object frame
    waypoints: np.ndarray = field(default=None, repr=False)
    stop: np.ndarray = field(default=None, repr=False)
    finger_angles: np.ndarray = field(default=None, repr=False)


@dataclass
class CheckReport:
    object: str
    uncertainty: str
    wrts: list[WRTCheck]
    dimensions: list[sufficiency.DimensionVerdict]
    goal_success: bool
    goal_outcome: str
    failures: list[Failure]
    warnings: list[str]
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.failures


def region_grid(sigma) -> GridSpec:
    """A REGION_SHAPE grid spanning the bounding box of the 95 % ellipsoid (θ at most a turn)."""
    half = np.sqrt(CHI2_3_95) * np.asarray(sigma, float)
    half[2] = min(half[2], np.pi * (1 - 1 / REGION_SHAPE[2]))
    spacing = 2 * half / (np.asarray(REGION_SHAPE) - 1)
    return GridSpec(shape=REGION_SHAPE, spacing=tuple(float(s) for s in spacing))


@dataclass(frozen=True)
class Region:
    """The preset's 95 % region around e₀: ``grid`` (:func:`region_grid`), its cells as poses
    relative to e₀ (m, 3), which lie ``inside`` the ellipsoid (m,) bool, and the
    :data:`FEASIBLE_SAMPLES` absolute estimates (k, 3) inside it at which F_τ is asked."""

    grid: GridSpec
    cells: np.ndarray
    inside: np.ndarray
    estimates: np.ndarray


def region(cfg: ObjectConfig, level: str) -> Region:
    """The 95 % region of ``cfg``'s ``level`` preset around its resting pose."""
    preset = cfg.preset(level)
    e0 = np.asarray(cfg.resting_pose, float)
    grid = region_grid(preset.sigma)
    cells = pose.rel(e0, grid_poses(grid, e0))
    inside = sufficiency.region_cells(cells, preset.sigma, CHI2_3_95)
    estimates = grid_poses(grid, e0)[np.flatnonzero(inside)]
    estimates = estimates[np.linspace(0, len(estimates) - 1, FEASIBLE_SAMPLES).round().astype(int)]
    return Region(grid, cells, inside, estimates)


def sufficiency_cells(cfg: ObjectConfig, level: str) -> np.ndarray:
    """The candidate poses of the §3.10.4 test: the ``level`` preset's grid cells inside its
    95 % region, relative to the resting pose. -> (m, 3)"""
    preset = cfg.preset(level)
    e0 = np.asarray(cfg.resting_pose, float)
    cells = pose.rel(e0, grid_poses(preset.grid, e0))
    return cells[sufficiency.region_cells(cells, preset.sigma, CHI2_3_95)]


def nominal_goal_outcome(cfg: ObjectConfig, model: ObjectModel, wrt: WRTConfig, goal: GoalConfig):
    """The goal grasp ``wrt`` judged against ``goal`` at the resting pose in the noise-free
    geometric world. -> GraspOutcome"""
    e0 = np.asarray(cfg.resting_pose, float)
    world = GeometricBackend(cfg, seed=0, hand=model.hand)
    world.reset(e0)
    return world.lift_and_check(wrt, e0, goal)


def feasible_fraction(robot: Robot, wrt: WRTConfig, estimates: np.ndarray) -> float:
    """Fraction of the estimates (k, 3) at which the arm can run ``wrt`` (F_τ, App. B.2)."""
    return float(np.mean([feasible(robot, wrt, e).ok for e in estimates]))


def start_clearance(model: ObjectModel, wrt: WRTConfig, cells: np.ndarray) -> float:
    """Least signed distance (m) from the object of the open hand at waypoint 0, over the
    object's relative poses ``cells`` (m, 3)."""
    local = hand_points(model.hand, wrt.spread, np.full(model.hand.n_fingers, wrt.open_angle))
    W = waypoint_matrices(wrt.waypoints)[0]
    pts = local @ W[:3, :3].T + W[:3, 3]  # nominal object frame
    inv = pose.inverse(cells)[:, None, :]
    dist, _ = query(model.sdf, pose.apply(inv, np.broadcast_to(pts, (len(cells), *pts.shape))).reshape(-1, 3))
    return float(dist.min())


def nominal_contacts(table: OmegaTable, centre: int) -> np.ndarray:
    """The sensed contacts (k, 3) at the nominal cell, in the object frame."""
    sensed = np.asarray(table.sensor[centre]) >= 0
    return np.asarray(table.contact_pos[centre][sensed], float)


def _wrt_failures(c: WRTCheck, wrt: WRTConfig, model: ObjectModel, level: str) -> list[Failure]:
    out = []
    if not c.touches:
        end = np.asarray(wrt.waypoints[-1].xyz, float)
        gap = float(query(model.sdf, end[None])[0][0])
        out.append(Failure(c.name, "touch", f"it does not touch the object at the nominal pose (its last waypoint's "
                           f"palm centre {end.round(3).tolist()} is {gap:.3f} m from the surface; it touches at "
                           f"{c.touch_fraction:.0%} of the {level}-uncertainty 95 % region)",
                           "move its waypoints so that the hand ends on the object"))
    if not c.feasible:
        out.append(Failure(c.name, "feasible", f"the arm cannot run it at the nominal pose: {c.feasible_reason}",
                           "move its waypoints within the arm's reach and above the table, or move the "
                           "object's resting_pose towards the arm"))
    if c.start_clearance < 0:
        out.append(Failure(c.name, "start", f"its first waypoint puts the hand {-c.start_clearance:.3f} m inside the "
                           f"object for some pose in the {level}-uncertainty 95 % region",
                           "start it farther from the object (raise or pull back waypoint 0)"))
    return out


def _set_failures(report_dims, wrts: list[WRTCheck]) -> list[Failure]:
    out = []
    for d in report_dims:
        if not d.informed:
            by = [w.name for w in wrts if d.name in w.informs]
            out.append(Failure(None, "information", f"the WRT set leaves {d.name} uninformed: poses up to "
                               f"{d.widest:.3f} {'rad' if d.name == 'theta' else 'm'} off along {d.name} explain every "
                               f"nominal contact, beyond the goal's tolerance {d.tolerance:g} (§3.10.4)",
                               "add an info WRT whose sensed contacts lie on a face across "
                               f"{d.name}{' (a face away from the turning axis)' if d.name == 'theta' else ''}"
                               + (f"; only {', '.join(by)} pin it alone" if by else "")))
    return out


def check_object(cfg: ObjectConfig, level: str = "high", robot: Robot | None = None) -> CheckReport:
    """Every check of the module docstring on ``cfg`` with the ``level`` preset."""
    t0 = time.perf_counter()
    robot = robot or Robot.load()
    model = object_model(cfg)
    e0 = np.asarray(cfg.resting_pose, float)
    reg = region(cfg, level)
    grid, cells, inside, estimates = reg.grid, reg.cells, reg.inside, reg.estimates
    centre = len(cells) // 2
    candidates = sufficiency_cells(cfg, level)

    checks, failures, warnings, contacts = [], [], [], []
    for wrt in cfg.wrts:
        table = compute_omega(model.scene, model.hand, wrt, e0, grid)
        touched = (np.asarray(table.contact_point) >= 0).any(axis=1)
        here = feasible(robot, wrt, e0)
        mine = nominal_contacts(table, centre)
        contacts.append(mine)
        alone = sufficiency.verdicts(cfg.goal, candidates, sufficiency.explained(model.sdf, mine, candidates))
        c = WRTCheck(
            name=wrt.name, kind=wrt.kind, touches=bool(touched[centre]),
            touch_fraction=float(touched[inside].mean()), feasible=bool(here.ok), feasible_reason=here.reason,
            feasible_fraction=feasible_fraction(robot, wrt, estimates),
            start_clearance=start_clearance(model, wrt, cells[inside]),
            informs=[d.name for d in alone if d.informed and d.tolerance is not None and len(mine)],
            waypoints=waypoint_matrices(wrt.waypoints), stop=np.asarray(table.stop_pose[centre], float),
            finger_angles=np.asarray(table.finger_angle[centre], float),
        )
        checks.append(c)
        failures += _wrt_failures(c, wrt, model, level)
        if c.feasible and c.feasible_fraction < LOW_FEASIBLE:
            warnings.append(f"WRT '{wrt.name}' is feasible at only {c.feasible_fraction:.0%} of the sampled estimates "
                            f"in the 95 % region: the planner can seldom use it away from the nominal pose.")

    everything = np.concatenate(contacts) if contacts else np.zeros((0, 3))
    dims = sufficiency.verdicts(cfg.goal, candidates, sufficiency.explained(model.sdf, everything, candidates))
    failures += _set_failures(dims, checks)

    outcome = nominal_goal_outcome(cfg, model, cfg.goal_wrt, cfg.goal)
    if not outcome.success:
        failures.append(Failure(cfg.goal_wrt.name, "goal", f"the goal grasp at the nominal pose ends '{outcome.outcome}' "
                                f"in the geometric world (contacts: {', '.join(outcome.contacts) or 'none'})",
                                "adjust its waypoints or the goal's required contacts until it holds the object there"))
    return CheckReport(cfg.name, level, checks, dims, bool(outcome.success), outcome.outcome, failures, warnings,
                       time.perf_counter() - t0)


def report_json(report: CheckReport) -> dict:
    """The report as one JSON-able mapping (without the pictures' arrays)."""
    hidden = ("waypoints", "stop", "finger_angles")
    return {
        "object": report.object, "uncertainty": report.uncertainty, "ok": report.ok,
        "wrts": [{k: v for k, v in vars(w).items() if k not in hidden} for w in report.wrts],
        "dimensions": [vars(d) for d in report.dimensions],
        "goal": {"success": report.goal_success, "outcome": report.goal_outcome},
        "failures": [vars(f) for f in report.failures],
        "warnings": list(report.warnings),
        "seconds": report.seconds,
    }
