"""Where actions run: the small protocol the on-line loop is handed (DESIGN.md §3, §4.5).

``wrt`` never imports a backend; a backend (PyBullet, geometric, a robot driver) is any
object with these methods. Poses are planar world poses (x, y, θ) of the object.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from .object_config import GoalConfig, WRTConfig
from .observation import Observation

OUTCOMES = ("success", "wrong_grasp", "dropped", "missed", "knocked_over", "out_of_workspace", "infeasible")


@dataclass(frozen=True)
class GraspOutcome:
    """What lifting showed. ``outcome`` is one of :data:`OUTCOMES`; ``success`` means held and
    inside the goal region with the required contacts (Fig. 4-5)."""

    success: bool
    outcome: str
    held: bool = False
    relative_pose: np.ndarray | None = None  # object pose error e⁻¹·w in the object frame, (3,)
    contacts: tuple[str, ...] = ()
    details: dict = field(default_factory=dict)


class Backend(Protocol):
    def reset(self, true_pose: np.ndarray | None) -> None:
        """Place the object at ``true_pose`` (simulators) and the arm at home. None: a robot's
        trial, the object lies where it lies."""

    def execute(self, wrt: WRTConfig, e: np.ndarray) -> Observation:
        """Run τ(e) with guarded moves, close the fingers, report what the sensors felt (world frame).
        The hand stays where it stopped; the next call backs out along the path first (§3.9)."""

    def lift_and_check(self, wrt: WRTConfig, e: np.ndarray, goal: GoalConfig) -> GraspOutcome:
        """Grasp with goal WRT ``wrt`` at ``e`` (re-running it if the hand is elsewhere), lift
        10 cm and judge the grasp against ``goal``."""

    def true_pose(self) -> np.ndarray | None:
        """The object's actual pose (simulators only: a robot's backend answers None)."""


def within_goal_tolerance(goal: GoalConfig, rel: np.ndarray) -> np.ndarray:
    """Relative poses e⁻¹·w (..., 3) inside the goal tolerances. -> (...,) bool.

    For a pose itself (the world's judge). A grid cell stands for a volume, not a point: the
    belief's goal condition weighs cells by :func:`goal_volume_fraction` instead.
    """
    rel = np.asarray(rel, float)
    ok = (np.abs(rel[..., 0]) <= goal.x_tol) & (np.abs(rel[..., 1]) <= goal.y_tol)
    if goal.theta_tol is not None:
        ok &= np.abs((rel[..., 2] + np.pi) % (2 * np.pi) - np.pi) <= goal.theta_tol
    return ok


def goal_volume_fraction(goal: GoalConfig, cells: np.ndarray, spacing) -> np.ndarray:
    """Fraction of each grid cell's volume inside the goal tolerances (§3.4.2). -> (m,) in [0, 1].

    cells: (m, 3) cell centres as relative poses e⁻¹·w; spacing: (3,) the cells' sides. The
    thesis treats the probability as constant over a cell (§3.4.2, footnote 1); a cell that
    straddles the tolerance's edge then holds only its inside share of the goal: on a 1 cm
    grid a ±1 cm tolerance covers ±1 cm, not the ±1.5 cm of counting every boundary cell.
    """
    cells = np.asarray(cells, float).reshape(-1, 3)
    spacing = np.asarray(spacing, float).reshape(3)

    def overlap(centre, side, tol):
        lo, hi = np.maximum(centre - side / 2, -tol), np.minimum(centre + side / 2, tol)
        return np.clip((hi - lo) / side, 0.0, 1.0)

    frac = overlap(cells[:, 0], spacing[0], goal.x_tol) * overlap(cells[:, 1], spacing[1], goal.y_tol)
    if goal.theta_tol is not None:
        theta = (cells[:, 2] + np.pi) % (2 * np.pi) - np.pi
        frac *= overlap(theta, spacing[2], goal.theta_tol)
    return frac


def _names_match(required: list[str], sensor: str) -> bool:
    """A required name is a sensor's name or its group: ``f1_prox_pad`` is every pad
    ``f1_prox_pad.<i>`` along that link's inner face."""
    return any(sensor == r or sensor.startswith(r + ".") for r in required)


def contact_meets(req, sensor: str, position: np.ndarray, normal: np.ndarray | None) -> bool:
    """Does one touch (sensor name, object-frame position (3,) and outward normal (3,) or None)
    give the required contact ``req`` (a :class:`~rrg_cli.core.object_config.RequiredContact`)?
    A side requirement is unmet by a touch whose normal is unknown."""
    if not _names_match(req.sensors, sensor):
        return False
    if req.near is not None and np.linalg.norm(np.asarray(position, float) - np.asarray(req.near)) > req.radius:
        return False
    if req.normal is not None:
        if normal is None:
            return False
        n, want = np.asarray(normal, float), np.asarray(req.normal, float)
        cos = float(n @ want) / max(float(np.linalg.norm(n) * np.linalg.norm(want)), 1e-12)
        if cos < np.cos(req.max_angle):
            return False
    return True


def contacts_meet_goal(goal: GoalConfig, sensors: list[str], positions: np.ndarray,
                       normals: np.ndarray | None = None) -> bool:
    """Do the touching ``sensors`` (names) at object-frame ``positions`` (k, 3), with the
    object's outward ``normals`` (k, 3) there, give every required contact of ``goal``?"""
    positions = np.asarray(positions, float).reshape(-1, 3)
    nrm = None if normals is None else np.asarray(normals, float).reshape(-1, 3)
    for req in goal.contacts:
        if not any(contact_meets(req, s, positions[i], None if nrm is None else nrm[i])
                   for i, s in enumerate(sensors)):
            return False
    return True
