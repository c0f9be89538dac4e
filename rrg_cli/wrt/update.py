"""The belief update (§3.7): transition by the contacts made, then weigh by the observation.

b'(w') ∝ P(o|w') · Σ_w P(w'|w, τ(e)) b(w). The likelihood arrives as a log-likelihood grid
(from the contact and swept-path models of §3.8.3); it is shifted by its maximum before
exponentiating so that very unlikely observations do not underflow to an all-zero posterior.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..core.planner_config import TransitionParams
from .belief import BeliefGrid
from .transition import transition_mass


@dataclass(frozen=True)
class UpdateResult:
    """belief: the posterior (or the transitioned prior when the observation was impossible);
    zero_likelihood: True if the observation has zero likelihood on every cell the prior
    allows; lost_mass: probability pushed off the grid by the transition;
    log_evidence: log Σ_w' P(o|w') b⁻(w') for the given log-likelihood (−inf when impossible,
    0 without an observation)."""

    belief: BeliefGrid
    zero_likelihood: bool
    lost_mass: float
    log_evidence: float


def update(belief: BeliefGrid, loglik: np.ndarray | Callable[[np.ndarray], np.ndarray] | None,
           contacts_pos: np.ndarray, contacts_nrm: np.ndarray, com, params: TransitionParams,
           stages: np.ndarray | None = None, ran_at: float | None = None) -> UpdateResult:
    """Transition, then multiply by exp(loglik − max), renormalise.

    belief: prior; loglik: (nx, ny, nθ) log P(o|w') on the belief's grid (−inf allowed), or a
    function of the transitioned prior's probabilities (nx, ny, nθ) returning it (so that it
    can spend its effort where the prior has mass), or None for no observation;
    contacts_pos, contacts_nrm: (k, 3) world contacts that may have moved the object (k = 0:
    it did not move); com: (3,) object frame; stages: (k,) the sub-action of each push (0 the
    arm, 1 + i finger i; see :func:`rrg_cli.wrt.transition.push_forces`); ran_at: the angle of
    the pose the WRT ran at (a squeeze may align the object with it, :func:`transition_mass`).
    """
    mass = transition_mass(belief, contacts_pos, contacts_nrm, com, params, stages, ran_at)
    kept = float(mass.sum())
    prior = belief.with_probs(mass)  # raises EmptyBeliefError if nothing stayed on the grid
    lost = min(max(1.0 - kept, 0.0), 1.0)
    if loglik is None:
        return UpdateResult(prior, False, lost, 0.0)
    if callable(loglik):
        loglik = loglik(prior.probs)

    ll = np.asarray(loglik, dtype=np.float64)
    if ll.shape != belief.shape:
        raise ValueError(f"log-likelihood has shape {ll.shape}, the belief grid is {belief.shape}")
    if np.isnan(ll).any() or np.isposinf(ll).any():
        raise ValueError("log-likelihood contains NaN or +inf")
    possible = (prior.probs > 0) & np.isfinite(ll)
    if not possible.any():
        return UpdateResult(prior, True, lost, float("-inf"))
    top = float(ll[possible].max())
    # exp(0) at the best possible cell keeps at least its prior mass: the sum cannot be 0.
    weights = np.where(possible, prior.probs * np.exp(np.where(possible, ll - top, 0.0)), 0.0)
    total = float(weights.sum())
    return UpdateResult(prior.with_probs(weights), False, lost, top + float(np.log(total)))
