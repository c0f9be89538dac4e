"""The belief-state goal condition (§3.4.2, Fig. 4-5): P_b(G) for a goal WRT run at e.

G(τ_g(e), w) holds when the object's pose relative to the estimate, e⁻¹·w, lies within the
goal tolerances and the goal WRT's simulated outcome at that relative pose has every required
contact (the right finger, near the right place, on the right side of the object). Both parts
depend only on e⁻¹·w, so one weight grid over the stored Ω grid answers for any e: shift the
belief so that it is relative to e (§3.11.2) and sum it against the weights.

A cell's weight is the fraction of its volume inside the tolerances (§3.4.2 footnote 1: the
probability is constant over a cell) when its simulated outcome has the contacts, else 0; with
a calibration, the fraction times the measured chance that the grasp there really succeeds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..core.backend import goal_volume_fraction
from ..core.object_config import GoalConfig
from ..geometry.hand import HandModel
from .belief import BeliefGrid
from .omega import OmegaTable


def sensor_ids(hand: HandModel, names: list[str]) -> list[int]:
    """Indices of the sensors a required contact names: a sensor's name, or a group such as
    ``f1_prox_pad`` for every ``f1_prox_pad.<i>``."""
    return [i for i, s in enumerate(hand.sensor_names) if any(s == n or s.startswith(n + ".") for n in names)]


def contacts_met(goal: GoalConfig, hand: HandModel, sensor: np.ndarray, obj_pos: np.ndarray,
                 obj_nrm: np.ndarray) -> np.ndarray:
    """Which simulated outcomes have every required contact.

    sensor: (m, S) sensor index per cell and stage (-1 none); obj_pos, obj_nrm: (m, S, 3) each
    contact and the object's outward normal there, in the cell's own object frame. -> (m,) bool.
    """
    ok = np.ones(len(sensor), bool)
    for req in goal.contacts:
        touch = np.isin(sensor, sensor_ids(hand, req.sensors))
        if req.near is not None:
            touch &= np.linalg.norm(obj_pos - np.asarray(req.near), axis=2) <= req.radius
        if req.normal is not None:
            want = np.asarray(req.normal, float) / np.linalg.norm(req.normal)
            length = np.maximum(np.linalg.norm(obj_nrm, axis=2), 1e-12)
            touch &= (obj_nrm @ want) / length >= np.cos(req.max_angle)
        ok &= touch.any(axis=1)
    return ok


def contacts_satisfied(goal: GoalConfig, hand: HandModel, table: OmegaTable) -> np.ndarray:
    """Cells of ``table`` whose outcome has every required contact. -> (m,) bool."""
    if not goal.contacts:
        return np.ones(table.n_cells, bool)
    pos, nrm = table.object_frame_contacts()  # (m, S, 3) each
    return contacts_met(goal, hand, table.sensor, pos, nrm)


def goal_mask(goal: GoalConfig, table: OmegaTable, weight: np.ndarray) -> np.ndarray:
    """G's weight per cell of the goal WRT's stored grid: the share of the cell inside the
    tolerances times ``weight`` (:func:`goal_weight_grid`). -> (nx, ny, nθ) float in [0, 1]."""
    inside = goal_volume_fraction(goal, table.cells, table.grid.spacing).reshape(table.grid.shape)
    return inside * np.asarray(weight, float).reshape(table.grid.shape)


@dataclass(frozen=True)
class GoalCells:
    """The cells of a goal mask that carry weight: indices (i, j, k) (r,) each, weights (r,)."""

    index: tuple[np.ndarray, np.ndarray, np.ndarray]
    weight: np.ndarray

    @classmethod
    def of(cls, mask: np.ndarray) -> "GoalCells":
        mask = np.asarray(mask, float)
        index = np.nonzero(mask > 0)
        return cls(index, np.ascontiguousarray(mask[index]))


def goal_weight_grid(goal: GoalConfig, hand: HandModel, table: OmegaTable, failed: np.ndarray | None = None,
                     reliability: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None) -> np.ndarray:
    """How much each of the table's relative poses counts as the goal grasp's success, the
    tolerances aside: 1 where its simulated grasp has the required contacts, else 0 — or, given
    the calibration's ``reliability`` (:class:`~rrg_cli.wrt.goal_reliability.GoalReliability`),
    the measured chance of success there; 0 where ``failed`` (m,) bool (a first touch by an
    unsensed part, R_τ). -> table-shaped float in [0, 1]."""
    ok = contacts_satisfied(goal, hand, table)
    weight = ok.astype(float) if reliability is None else np.asarray(reliability(table.cells, ok), float)
    if failed is not None:
        weight = np.where(failed, 0.0, weight)
    return weight.reshape(table.grid.shape)


# cells below this fraction of the peak mass cannot change P(G) at the precision δ asks for
_GOAL_FLOOR = 1e-12


def goal_probability(belief: BeliefGrid, e, goal: GoalConfig, table: OmegaTable, ok: np.ndarray) -> float:
    """P_b(G(τ_g(e), w)) on the belief's own cells (§3.4.2): each cell counts by the share of its
    volume inside the tolerances around e times the weight ``ok`` (:func:`goal_weight_grid`) of
    the nearest stored cell of ``table`` at that relative pose. No resampling onto the stored
    grid: on a fine belief grid the tolerances are certified at the belief's resolution, not
    the table's.
    """
    from . import kernels  # numba: imported when first needed

    x, y, th = belief.axes()
    tol = np.array([goal.x_tol, goal.y_tol, goal.theta_tol if goal.theta_tol is not None else -1.0])
    tshape = table.grid.shape
    from .belief import spans_circle

    return float(kernels.goal_mass(belief.probs, x, y, th, np.asarray(e, float).reshape(3), belief.spacing, tol,
                                   np.ascontiguousarray(ok, dtype=np.float64), np.asarray(table.e0, float),
                                   np.asarray(table.grid.spacing, float),
                                   spans_circle(int(tshape[2]), float(table.grid.spacing[2])),
                                   _GOAL_FLOOR * float(belief.probs.max())))


def p_goal(belief: BeliefGrid, e, table: OmegaTable, mask) -> float:
    """P_b(G(τ_g(e), w)): the belief's mass on the poses where the goal WRT run at e succeeds.

    mask: :func:`goal_mask`, or its :class:`GoalCells` (what a caller asking thousands of times keeps)."""
    cells = mask if isinstance(mask, GoalCells) else GoalCells.of(mask)
    # mass that falls off the stored grid is far from e, so outside the goal: it counts as failure
    return belief.shifted_probability(e, table.e0, table.grid, cells.index, cells.weight)
