"""The transition model: where the contacts of a WRT may have pushed the object (§3.8.5, §3.10.3).

P(w'|w, τ(e)) = (1 − p_b)·N(δ(w, w'); 0, σ_s²) + p_b·N(δ(w_b(w), w'); 0, σ_b²), with δ the
normalised distance (1 cm ≡ 0.1 rad) and w_b the "bumped" pose: unit forces pushing along
−normal at the contacts, summed, translate the object a fixed distance per unit force and
turn it a fixed angle per unit torque about its centre of mass.

Both Gaussians are truncated to the support box (2 cm, 2 cm, 0.2 rad) and are separable in
x, y, θ, so the "stays" part is three 1-D filters, and the "bumped" part splats each cell's
mass at its w_b and then filters. Mass pushed past the grid's x/y borders (or past the θ ends
of a grid that does not span 2π) is lost; everything else is conserved.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import correlate1d

from ..core.planner_config import TransitionParams
from ..core.pose import RAD_PER_METRE, wrap_angle
from .belief import BeliefGrid, EmptyBeliefError, fractional_index, splat

# §3.8.5 last paragraph: the stay outcome is the object remaining in its 1 cm / 0.1 rad zone;
# the larger the expected bump, the less likely that is. p_stay = (1 − p_b) / (1 + |bump| / zone).
STAY_ZONE = 0.01  # m, in the normalised metric


def gaussian_kernel(sigma: float, spacing: float, support: float) -> np.ndarray:
    """Discrete Gaussian N(0, σ²) on cells of ``spacing``, truncated to ±support, sum 1. -> (2h+1,)."""
    h = int(np.floor(support / spacing + 1e-9))
    x = np.arange(-h, h + 1) * spacing
    k = np.exp(-0.5 * (x / sigma) ** 2)
    return k / k.sum()


def blur(mass: np.ndarray, spacing: np.ndarray, sigma: float, params: TransitionParams,
         periodic_theta: bool) -> np.ndarray:
    """Separable truncated Gaussian filter of σ (m; σ·10 rad on θ). mass: (nx, ny, nθ) -> same.

    Mass filtered past the x/y borders is lost (mode 'constant'); θ wraps on a full circle.
    """
    sup_xy, sup_t = params.support
    sigmas = (sigma, sigma, sigma * RAD_PER_METRE)
    supports = (sup_xy, sup_xy, sup_t)
    out = mass
    for axis in range(3):
        k = gaussian_kernel(sigmas[axis], float(spacing[axis]), supports[axis])
        if k.size == 1:
            continue
        mode = "wrap" if (axis == 2 and periodic_theta) else "constant"
        # The kernel is symmetric, so correlating scatters as much as it gathers.
        out = correlate1d(out, k, axis=axis, mode=mode, cval=0.0)
    return out


def bump_poses(poses: np.ndarray, contacts_pos: np.ndarray, contacts_nrm: np.ndarray,
               com: np.ndarray, params: TransitionParams) -> np.ndarray:
    """w_b(w, φ, c) for every cell pose (§3.8.5).

    poses: (..., 3) world; contacts_pos, contacts_nrm: (k, 3) world (normals are the object's
    outward normals, so the hand pushes along −normal); com: (3,) object frame -> (..., 3).
    Vertical force components push into the table and move nothing.
    """
    p = np.asarray(contacts_pos, float).reshape(-1, 3)[:, :2]
    n = np.asarray(contacts_nrm, float).reshape(-1, 3)
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    if n.shape[0] != p.shape[0] or np.any(norm < 1e-12):
        raise ValueError("contacts need one non-zero normal per position")
    f = -n / norm
    f = f[:, :2]
    F = f.sum(axis=0)  # (2,), the same for every w: the contacts are fixed in the world
    poses = np.asarray(poses, float)
    c, s = np.cos(poses[..., 2]), np.sin(poses[..., 2])
    cx = poses[..., 0] + c * com[0] - s * com[1]
    cy = poses[..., 1] + s * com[0] + c * com[1]
    # τ = Σ (p_j − c)×f_j = Σ p_j×f_j − c×F
    tau0 = float(np.sum(p[:, 0] * f[:, 1] - p[:, 1] * f[:, 0]))
    tau = tau0 - (cx * F[1] - cy * F[0])
    dth = params.radians_per_torque * tau
    # Turn about the centre of mass by dθ, then translate by the force.
    cd, sd = np.cos(dth), np.sin(dth)
    ox, oy = poses[..., 0] - cx, poses[..., 1] - cy
    bx = cx + cd * ox - sd * oy + params.metres_per_force * F[0]
    by = cy + sd * ox + cd * oy + params.metres_per_force * F[1]
    return np.stack([bx, by, wrap_angle(poses[..., 2] + dth)], axis=-1)


def transition_mass(belief: BeliefGrid, contacts_pos: np.ndarray, contacts_nrm: np.ndarray,
                    com, params: TransitionParams) -> np.ndarray:
    """The transition step before renormalisation: Σ_w P(w'|w)·b(w) on the same grid.

    -> (nx, ny, nθ), summing to 1 minus the mass pushed off the grid. No contacts: b itself.
    """
    contacts_pos = np.asarray(contacts_pos, float).reshape(-1, 3)
    if contacts_pos.shape[0] == 0:
        return belief.probs.copy()
    com = np.asarray(com, float).reshape(3)
    poses = belief.poses()
    wb = bump_poses(poses, contacts_pos, contacts_nrm, com, params)
    d = wb - poses
    size = np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2 + (wrap_angle(d[..., 2]) / RAD_PER_METRE) ** 2)
    p_stay = (1.0 - params.p_bump) / (1.0 + size / STAY_ZONE)
    b = belief.probs
    periodic = belief.periodic_theta
    stays = blur(b * p_stay, belief.spacing, params.sigma_stay, params, periodic)
    moved = splat(((1.0 - p_stay) * b).ravel(), belief.index_of(wb).reshape(-1, 3), belief.shape, periodic)
    bumped = blur(moved, belief.spacing, params.sigma_bump, params, periodic)
    return stays + bumped


def transition(belief: BeliefGrid, contacts_pos: np.ndarray, contacts_nrm: np.ndarray,
               com, params: TransitionParams) -> BeliefGrid:
    """The belief after the contacts of a WRT may have moved the object (§3.8.5), renormalised.

    contacts_pos, contacts_nrm: (k, 3) world; com: (3,) object frame. k = 0 is the identity.
    """
    if np.asarray(contacts_pos).size == 0:
        return belief
    return belief.with_probs(transition_mass(belief, contacts_pos, contacts_nrm, com, params))


def reorient_failure(belief: BeliefGrid, params: TransitionParams) -> float:
    """Probability that a reorient fails (§3.10.3): base + per_std · s, s the normalised std.

    s = sqrt(σx² + σy² + (σθ/10)²) in metres (1 cm ≡ 0.1 rad), clipped to [0, 1].
    """
    c = belief.cov()
    s = float(np.sqrt(max(c[0, 0] + c[1, 1] + c[2, 2] / RAD_PER_METRE**2, 0.0)))
    return float(np.clip(params.reorient_fail_base + params.reorient_fail_per_std * s, 0.0, 1.0))


def reorient_mass(belief: BeliefGrid, rotation: float, params: TransitionParams,
                  com=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """The reorient step before renormalisation (§3.10.3) -> (new centre (3,), mass (nx, ny, nθ)).

    With probability 1 − p_fail the object turns by ``rotation`` about its centre of mass
    (blurred by σ_b, the turn being an unreliable motion like a bump); otherwise it stays put.
    The grid follows the turn, centred where its centre pose turns to, so that a large
    rotation does not carry the belief off a grid that does not span 2π; the part that failed
    is re-sampled onto it (and may fall off its θ ends).
    """
    p_fail = reorient_failure(belief, params)
    com = np.asarray(com, float).reshape(3)
    rotation = float(rotation)

    def turned(poses: np.ndarray) -> np.ndarray:
        c, s = np.cos(poses[..., 2]), np.sin(poses[..., 2])
        cx = poses[..., 0] + c * com[0] - s * com[1]
        cy = poses[..., 1] + s * com[0] + c * com[1]
        cr, sr = np.cos(rotation), np.sin(rotation)
        ox, oy = poses[..., 0] - cx, poses[..., 1] - cy
        return np.stack([cx + cr * ox - sr * oy, cy + sr * ox + cr * oy,
                         wrap_angle(poses[..., 2] + rotation)], axis=-1)

    centre = turned(belief.centre)
    poses = belief.poses().reshape(-1, 3)
    periodic = belief.periodic_theta
    b = belief.probs.ravel()

    def index(q: np.ndarray) -> np.ndarray:
        return fractional_index(centre, belief.spacing, belief.shape, q)

    ok = splat((1.0 - p_fail) * b, index(turned(poses)), belief.shape, periodic)
    ok = blur(ok, belief.spacing, params.sigma_bump, params, periodic)
    failed = splat(p_fail * b, index(poses), belief.shape, periodic)
    return centre, ok + failed


def reorient(belief: BeliefGrid, rotation: float, params: TransitionParams,
             com=(0.0, 0.0, 0.0)) -> BeliefGrid:
    """The belief after a reorient WRT turning the object by ``rotation`` rad (§3.10.3).

    com: (3,) object-frame centre of mass the object turns about. The result's grid is centred
    at the turned centre pose (see :func:`reorient_mass`); renormalised.
    """
    centre, mass = reorient_mass(belief, rotation, params, com)
    if not mass.sum() > 0:
        raise EmptyBeliefError("the reoriented belief has no mass left on its grid.")
    return BeliefGrid.normalised(centre, belief.spacing, mass)
