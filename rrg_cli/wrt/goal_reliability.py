"""How often the goal grasp really succeeds at a relative pose: P(success | e⁻¹·w), fitted to
the world's judge of the calibration's goal grasps (``rrg calibrate``).

The thesis's goal condition G (§3.4.2) is a set: inside the tolerances with the required
contacts, success. A physical world is not so kind: a grasp inside the tolerances can still
slip, tip or pinch a handle wrongly, and a planner that counts such poses as certain declares
successes that fail. Weighting each relative pose by the measured chance of success makes
P_b(G) the probability that the grasp succeeds, which is what "declared success" must mean.

The model is a logistic regression on the relative pose in units of a scale, with linear,
square and cross terms (a shifted, tilted ellipsoid of success) and whether the App. C
simulation there has the required contacts; an L2 penalty keeps it smooth where the samples
are few, and where every sample failed it stays low rather than diverging. Cross-validation
chooses the penalty's weight and the scale: the tolerances, or a narrower one offered by the
caller (the goal map's spread about the estimate) for a grasp that holds only millimetres from
it, whose peak a quadratic in tolerance units cannot follow (the giant teacup's handle grasp in
PyBullet: 29 of 30 held within 3 mm; in tolerance units the fit said 0.82 at the estimate and
peaked at 0.98 0.1 rad away, where few grasps were tried; in units of the map's spread, 0.93
with its peak 0.03 rad away and a held-out log-loss of 0.15 per grasp against 0.21).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize
from scipy.special import expit  # the logistic without exp overflow warnings at large margins

from ..core.object_config import GoalConfig

# candidate weights of the penalty on every coefficient but the intercept (the prior that
# success varies smoothly over the goal region); 5-fold cross-validation picks one. The two
# smallest let a window a fifth of the tolerances wide rise to the ~0.9 it holds (0.6-0.7 at 0.01,
# on outcomes drawn from such a window)
PENALTIES = (0.001, 0.003, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0)
FOLDS = 5
# the intercept's own penalty: without it a goal map whose samples all failed (or all
# succeeded) sends it to ∓∞; with it such a map says ≈ 2 % (98 %) at its centre
INTERCEPT_PENALTY = 0.05
# poses per axis of the tolerance box over which the peak is sought (odd: 0 is one)
WINDOW_STEPS = 21


def _units(rel: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """(n, 3) relative poses (θ wrapped) divided by the tolerances ``scale`` (3,)."""
    rel = np.asarray(rel, float).reshape(-1, 3).copy()
    rel[:, 2] = (rel[:, 2] + np.pi) % (2 * np.pi) - np.pi
    return rel / scale


def _features(z: np.ndarray, contacts: np.ndarray) -> np.ndarray:
    """(n, 3) poses in tolerance units and (n,) contact flags -> (n, 11) design matrix."""
    x, y, t = z[:, 0], z[:, 1], z[:, 2]
    return np.column_stack([np.ones(len(z)), x, y, t, x * x, y * y, t * t, x * y, x * t, y * t,
                            contacts.astype(float)])


@dataclass(frozen=True)
class GoalReliability:
    """P(the goal grasp succeeds | relative pose, simulated contacts) (§3.4.2 weighted by the world)."""

    coef: np.ndarray  # (11,) logistic coefficients of :func:`_features`
    scale: np.ndarray  # (3,) what the poses are divided by: the tolerances or a narrower scale
    box: np.ndarray  # (3,) the tolerances (θ: the preset's range when none)
    samples: int
    successes: int
    penalty: float  # the cross-validated L2 weight

    def __call__(self, rel: np.ndarray, contacts: np.ndarray | None = None) -> np.ndarray:
        """rel (m, 3) relative poses e⁻¹·w; contacts (m,) bool (default all met). -> (m,) in (0, 1)."""
        z = _units(rel, self.scale)
        c = np.ones(len(z), bool) if contacts is None else np.asarray(contacts, bool).reshape(-1)
        return expit(_features(z, c) @ self.coef)

    def summary(self) -> dict:
        return {"samples": self.samples, "successes": self.successes, "penalty": self.penalty,
                "scale": [float(v) for v in self.scale], "at_centre": float(self(np.zeros((1, 3)))[0])}

    def peak(self, symmetric: bool = False, steps: int = WINDOW_STEPS) -> tuple[np.ndarray, float]:
        """The most likely success over the tolerance box, on a grid of ``steps`` poses per axis
        (θ held at 0 for an object ``symmetric`` about z): ((3,) e⁻¹·w, P there). P_b(G) of any
        belief is at most about this (the loop's goal ceiling), so a peak at or below 1 − δ means
        success is never declared."""
        rel = _box_grid(self.box, symmetric, steps)
        p = self(rel)
        k = int(np.argmax(p))
        return rel[k], float(p[k])


def _box_grid(scale: np.ndarray, symmetric: bool, steps: int) -> np.ndarray:
    """``steps`` poses per axis over the tolerance box ±``scale`` (θ = 0 only when ``symmetric``). -> (n, 3)"""
    u = np.linspace(-1.0, 1.0, steps)
    grid = np.stack(np.meshgrid(u, u, np.zeros(1) if symmetric else u, indexing="ij"), -1)
    return grid.reshape(-1, 3) * scale


def reliability_scale(goal: GoalConfig, theta_range: float) -> np.ndarray:
    """The tolerances that make a relative pose unitless: (3,)."""
    return np.array([goal.x_tol, goal.y_tol, goal.theta_tol if goal.theta_tol is not None else theta_range], float)


def fit_goal_reliability(goal: GoalConfig, theta_range: float, rel: np.ndarray, contacts: np.ndarray,
                         world: np.ndarray, scales: tuple[np.ndarray, ...] = ()) -> GoalReliability:
    """Penalised maximum likelihood of the world's outcomes ``world`` (n,) bool at relative poses
    ``rel`` (n, 3) with simulated contacts ``contacts`` (n,) bool, in units of the tolerances or
    of one of ``scales`` ((3,) each), whichever predicts held-out outcomes best."""
    y = np.asarray(world, float).reshape(-1)
    box = reliability_scale(goal, theta_range)
    best = None
    for scale in (box, *(np.asarray(s, float) for s in scales)):
        X = _features(_units(rel, scale), np.asarray(contacts, bool))
        penalty, loss = _cross_validated(X, y)
        if best is None or loss < best[0] - 1e-9:
            best = (loss, scale, X, penalty)
    _, scale, X, penalty = best
    return GoalReliability(_fit(X, y, penalty), scale, box, int(len(y)), int(y.sum()), penalty)


def _fit(X: np.ndarray, y: np.ndarray, penalty: float) -> np.ndarray:
    """Penalised maximum-likelihood logistic coefficients. -> (p,)"""
    if not len(y):
        return np.zeros(X.shape[1])
    pen = np.full(X.shape[1], penalty)
    pen[0] = INTERCEPT_PENALTY

    def loss(b):
        s = X @ b
        nll = np.sum(np.logaddexp(0.0, s) - y * s)  # log(1 + e^s) − y·s, stable for large |s|
        grad = X.T @ (expit(s) - y)
        return nll + 0.5 * np.sum(pen * b * b), grad + pen * b

    return minimize(loss, np.zeros(X.shape[1]), jac=True, method="L-BFGS-B").x


def _cross_validated(X: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """The penalty of :data:`PENALTIES` whose fits predict held-out outcomes best (summed log-loss
    over :data:`FOLDS` folds, dealt in order: the calibration's poses are already shuffled), and
    that loss; the largest penalty (loss ∞) when there are too few samples or one outcome only."""
    n = len(y)
    if n < 2 * FOLDS or y.min() == y.max():
        return PENALTIES[-1], np.inf
    fold = np.arange(n) % FOLDS
    best, best_loss = PENALTIES[-1], np.inf
    for penalty in PENALTIES:
        loss = 0.0
        for k in range(FOLDS):
            test = fold == k
            s = X[test] @ _fit(X[~test], y[~test], penalty)
            loss += np.sum(np.logaddexp(0.0, s) - y[test] * s)
        if loss < best_loss - 1e-9:
            best, best_loss = penalty, loss
    return best, best_loss
