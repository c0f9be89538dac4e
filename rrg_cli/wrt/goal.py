"""The belief-state goal condition (§3.4.2, Fig. 4-5): P_b(G) for a goal WRT run at e.

G(τ_g(e), w) holds when the object's pose relative to the estimate, e⁻¹·w, lies within the
goal tolerances and the goal WRT's simulated outcome at that relative pose has every required
contact. Both parts depend only on e⁻¹·w, so one mask over the stored Ω grid answers for any
e: shift the belief so that it is relative to e (§3.11.2) and sum it over the mask.
"""

from __future__ import annotations

import numpy as np

from ..core.backend import within_goal_tolerance
from ..core.object_config import GoalConfig
from ..geometry.hand import HandModel
from .belief import BeliefGrid
from .omega import OmegaTable


def contacts_satisfied(goal: GoalConfig, hand: HandModel, table: OmegaTable) -> np.ndarray:
    """Cells of ``table`` whose outcome has every required contact. -> (m,) bool."""
    ok = np.ones(table.n_cells, bool)
    if not goal.contacts:
        return ok
    pos, _ = table.object_frame_contacts()
    for req in goal.contacts:
        ids = [hand.sensor_index(s) for s in req.sensors]
        touch = np.isin(table.sensor, ids)
        if req.near is not None:
            touch &= np.linalg.norm(pos - np.asarray(req.near), axis=2) <= req.radius
        ok &= touch.any(axis=1)
    return ok


def goal_mask(goal: GoalConfig, hand: HandModel, table: OmegaTable) -> np.ndarray:
    """G over the stored grid of the goal WRT. -> (nx, ny, nθ) bool."""
    mask = within_goal_tolerance(goal, table.cells) & contacts_satisfied(goal, hand, table)
    return mask.reshape(table.grid.shape)


def p_goal(belief: BeliefGrid, e, table: OmegaTable, mask) -> float:
    """P_b(G(τ_g(e), w)): the belief's mass on the poses where the goal WRT run at e succeeds.

    mask: :func:`goal_mask`, or its ``np.nonzero`` indices."""
    # mass that falls off the stored grid is far from e, so outside the goal: it counts as failure
    return belief.shifted_probability(e, table.e0, table.grid, mask)
