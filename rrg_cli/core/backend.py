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
    def reset(self, true_pose: np.ndarray) -> None:
        """Place the object at ``true_pose`` (simulators) and the arm at home."""

    def execute(self, wrt: WRTConfig, e: np.ndarray) -> Observation:
        """Run τ(e) with guarded moves, close the fingers, report what the sensors felt (world frame).
        The hand stays where it stopped; the next call backs out along the path first (§3.9)."""

    def lift_and_check(self, wrt: WRTConfig, e: np.ndarray, goal: GoalConfig) -> GraspOutcome:
        """Grasp with goal WRT ``wrt`` at ``e`` (re-running it if the hand is elsewhere), lift
        10 cm and judge the grasp against ``goal``."""

    def true_pose(self) -> np.ndarray:
        """The object's actual pose (simulators only)."""


def within_goal_tolerance(goal: GoalConfig, rel: np.ndarray) -> np.ndarray:
    """Relative poses e⁻¹·w (..., 3) inside the goal tolerances (boundaries included). -> (...,) bool."""
    rel = np.asarray(rel, float)
    eps = 1e-9
    ok = (np.abs(rel[..., 0]) <= goal.x_tol + eps) & (np.abs(rel[..., 1]) <= goal.y_tol + eps)
    if goal.theta_tol is not None:
        ok &= np.abs((rel[..., 2] + np.pi) % (2 * np.pi) - np.pi) <= goal.theta_tol + eps
    return ok


def contacts_meet_goal(goal: GoalConfig, sensors: list[str], positions: np.ndarray) -> bool:
    """Do the touching ``sensors`` (names) at object-frame ``positions`` (k, 3) give every
    required contact of ``goal``?"""
    positions = np.asarray(positions, float).reshape(-1, 3)
    for req in goal.contacts:
        ok = False
        for s, p in zip(sensors, positions):
            if s in req.sensors and (req.near is None or np.linalg.norm(p - np.asarray(req.near)) <= req.radius):
                ok = True
                break
        if not ok:
            return False
    return True
