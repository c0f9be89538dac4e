"""Is a WRT set informative enough to reach the goal? The test of §3.10.4.

Ignore the hand and pretend that running every WRT is observing its nominal contacts (the
sensed contacts the noise-free simulation makes with the object at its nominal pose), all at
once and without noise (as if each were observed infinitely often). A pose of the object that
explains every one of those contacts — each lies on the surface of the object placed there —
cannot be told from the nominal pose. If such a pose lies outside the goal tolerance along x,
y or θ, no sequence of these WRTs can confirm the goal along that dimension: the set leaves
it uninformed.

"Explains" is judged with the object's signed-distance field: every contact within
``CONTACT_TOLERANCE`` of the surface of the pose. The candidate poses are the cells of the
uncertainty preset's grid inside its 95 % region.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import pose
from ..core.object_config import GoalConfig
from ..geometry.sdf import SDF, query

# How far from the surface a noise-free contact may be and still be explained: the SDF's own
# error (trilinear over 4 mm voxels: exact on flat faces, about 1 mm at edges and on curves)
# with a margin. 3 mm already lets a 0.2 rad turn of the box pass its goal grasp's contacts
# (measured on the shipped objects: 1-2 mm give the same verdicts, 3 mm flags the box).
CONTACT_TOLERANCE = 0.002
DIMENSIONS = ("x", "y", "theta")


@dataclass(frozen=True)
class DimensionVerdict:
    """One dimension: the widest offset among poses that explain every contact, against the
    goal tolerance (None: the goal does not constrain it)."""

    name: str
    tolerance: float | None
    widest: float
    informed: bool


def explained(sdf: SDF, contacts: np.ndarray, cells: np.ndarray, tol: float = CONTACT_TOLERANCE) -> np.ndarray:
    """Which relative poses place the object so that every contact lies on its surface.

    contacts: (k, 3) in the nominal object frame; cells: (m, 3) object poses relative to the
    nominal. -> (m,) bool (all True when k = 0: nothing constrains the pose).
    """
    if len(contacts) == 0:
        return np.ones(len(cells), bool)
    inv = pose.inverse(cells)[:, None, :]  # the contact in the frame of the object placed at the cell
    local = pose.apply(inv, np.broadcast_to(contacts, (len(cells), *contacts.shape)))
    dist, _ = query(sdf, local.reshape(-1, 3))
    return (np.abs(dist.reshape(len(cells), -1)) <= tol).all(axis=1)


def verdicts(goal: GoalConfig, cells: np.ndarray, ok: np.ndarray) -> list[DimensionVerdict]:
    """Per dimension x, y, θ: does every explained pose lie within the goal tolerance?"""
    tolerances = (goal.x_tol, goal.y_tol, goal.theta_tol)
    out = []
    for d, (name, tol) in enumerate(zip(DIMENSIONS, tolerances)):
        offsets = np.abs(pose.wrap_angle(cells[ok, d]) if d == 2 else cells[ok, d])
        widest = float(offsets.max()) if len(offsets) else 0.0
        out.append(DimensionVerdict(name, tol, widest, tol is None or widest <= tol + 1e-9))
    return out


def region_cells(cells: np.ndarray, sigma, quantile_chi2: float) -> np.ndarray:
    """The cells (m, 3) whose Mahalanobis distance² under σ is at most ``quantile_chi2``. -> bool (m,)."""
    z = np.asarray(cells, float) / np.asarray(sigma, float)
    z[:, 2] = pose.wrap_angle(np.asarray(cells, float)[:, 2]) / float(sigma[2])
    return (z ** 2).sum(axis=1) <= quantile_chi2
