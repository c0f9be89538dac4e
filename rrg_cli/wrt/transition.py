"""The transition model: where the contacts of a WRT may have pushed the object (§3.8.5, §3.10.3).

P(w'|w, τ(e)) = (1 − p_b)·N(δ(w, w'); 0, σ_s²) + p_b·N(δ(w_b(w), w'); 0, σ_b²), with δ the
normalised distance (1 cm ≡ 0.1 rad) and w_b the "bumped" pose: unit pushes along −normal at
the contacts, summed, translate the object a fixed distance per unit force and turn it a fixed
angle per unit torque about its centre of mass.

§3.8.5: "as the size of the expected bump in the bump outcome grows, we lower the probability
of leaving the object within the 1 cm/.1 radian zone ... we expect the possible range of motion
to spread out farther in all directions": p_b stays fixed and both Gaussians widen with the
expected bump, σ = σ₀ + ``spread_per_bump``·|w_b − w| (model ``spread``, the default). The
earlier reading, which kept σ and lowered the weight of "stays" as the bump grows
(p_s = (1 − p_b)/(1 + |bump|/zone)), is model ``shrink``; ``rrg calibrate`` scores both on
what the world does.

Contacts are pushes per sub-action (the arm's stop, each finger's closing). Fingers that close
on opposite sides of the object squeeze it (``squeeze: balanced``): their pushes along the
axis of opposition are scaled so that the sides balance, the hand holding the object rather
than shoving it, and only what does not oppose (and the couple of offset fingers) moves it;
``squeeze: unit`` counts every finger as one unit push.

A squeeze may also align the object with the hand (``align_p``, measured by ``rrg calibrate``,
0 in the thesis's model): that share of the belief is turned about the centre of mass to the
relative angle ``align_theta`` from the pose the WRT ran at, then blurred by σ_s.

Both Gaussians are truncated to the support box (default 2 cm, 2 cm, 0.2 rad, widened to 2σ
when σ grows past half of it) and are separable in x, y, θ, so the "stays" part is three
1-D filters, and the "bumped" part splats each cell's mass at its w_b and then filters. Mass
pushed past the grid's x/y borders (or past the θ ends of a grid that does not span 2π) is
lost; everything else is conserved.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..core.planner_config import TransitionParams
from ..core.pose import RAD_PER_METRE, wrap_angle
from ..core.observation import Observation
from .belief import BeliefGrid, EmptyBeliefError

# model 'shrink': the stay outcome is the object remaining in its 1 cm / 0.1 rad zone, the
# larger the expected bump the less likely: p_stay = (1 − p_b) / (1 + |bump| / zone).
STAY_ZONE = 0.01  # m, in the normalised metric
NEGLIGIBLE = 1e-12  # cells below this fraction of the peak mass are not bumped or turned


@lru_cache(maxsize=64)
def gaussian_kernel(sigma: float, spacing: float, support: float) -> np.ndarray:
    """Discrete Gaussian N(0, σ²) on cells of ``spacing``, truncated to ±support, sum 1. -> (2h+1,),
    read-only (cached: the planner asks for the same few kernels thousands of times)."""
    h = int(np.floor(support / spacing + 1e-9))
    x = np.arange(-h, h + 1) * spacing
    k = np.exp(-0.5 * (x / sigma) ** 2)
    k /= k.sum()
    k.setflags(write=False)
    return k


def blur(mass: np.ndarray, spacing: np.ndarray, sigma: float, params: TransitionParams,
         periodic_theta: bool, add_to: np.ndarray | None = None) -> np.ndarray:
    """Separable truncated Gaussian filter of σ (m; σ·10 rad on θ). mass: (nx, ny, nθ) -> same,
    or added into ``add_to`` (C-contiguous float64 of that shape), which is returned.

    Mass filtered past the x/y borders is lost (mode 'constant'); θ wraps on a full circle.
    The support is ``params.support``, or 2σ where that is wider.
    """
    from . import kernels  # numba: imported when first needed

    sup_xy, sup_t = params.support
    sigmas = (sigma, sigma, sigma * RAD_PER_METRE)
    supports = (max(sup_xy, 2 * sigma), max(sup_xy, 2 * sigma), max(sup_t, 2 * sigma * RAD_PER_METRE))
    k = [gaussian_kernel(sigmas[a], float(spacing[a]), supports[a]) for a in range(3)]
    # The kernels are symmetric, so correlating scatters as much as it gathers.
    src = np.ascontiguousarray(mass, dtype=np.float64)
    out = np.empty_like(src) if add_to is None else add_to
    return kernels.blur3(src, k[0], k[1], k[2], bool(periodic_theta), np.empty_like(src), out, add_to is not None)


def _unit_pushes(contacts_nrm: np.ndarray) -> np.ndarray:
    """Planar unit pushes −n (k, 2) of contacts with outward normals (k, 3); a vertical
    component pushes into the table and moves nothing."""
    n = np.asarray(contacts_nrm, float).reshape(-1, 3)
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    if np.any(norm < 1e-12):
        raise ValueError("contacts need one non-zero normal per position")
    return (-n / norm)[:, :2]


def squeeze_weights(pushes: np.ndarray) -> np.ndarray:
    """Scale of each finger's unit push (k, 2) when the fingers squeeze (§3.8.5, balanced).

    Along the axis u of opposition (the pushes' principal direction), fingers on the two
    sides hold the object between them: each side's pushes are scaled so that both sides
    press with the weaker side's total, and their components along u cancel. Pushes that
    all press one way are a shove, not a squeeze: weight 1. -> (k,) in (0, 1].
    """
    f = np.asarray(pushes, float).reshape(-1, 2)
    w = np.ones(len(f))
    if len(f) < 2:
        return w
    vals, vecs = np.linalg.eigh(f.T @ f)
    u = vecs[:, int(np.argmax(vals))]
    along = f @ u
    pos, neg = along > 1e-9, along < -1e-9
    a, b = float(along[pos].sum()), float(-along[neg].sum())
    if a <= 0 or b <= 0:
        return w
    m = min(a, b)
    w[pos], w[neg] = m / a, m / b
    return w


def push_forces(contacts_pos: np.ndarray, contacts_nrm: np.ndarray, stages: np.ndarray | None,
                params: TransitionParams) -> tuple[np.ndarray, float]:
    """Summed planar force F (2,) and world-origin torque Σ p_j × f_j of the pushes.

    contacts_pos, contacts_nrm: (k, 3) world; stages: (k,) sub-action of each push (0 the
    arm, 1 + i finger i; None: all the arm's). Finger pushes are weighted by
    :func:`squeeze_weights` when ``params.squeeze`` is 'balanced'.
    """
    p = np.asarray(contacts_pos, float).reshape(-1, 3)[:, :2]
    f = _unit_pushes(contacts_nrm)
    if f.shape[0] != p.shape[0]:
        raise ValueError("contacts need one non-zero normal per position")
    if stages is not None and params.squeeze == "balanced":
        fingers = np.asarray(stages, int).reshape(-1) >= 1
        if fingers.sum() >= 2:
            f = f.copy()
            f[fingers] *= squeeze_weights(f[fingers])[:, None]
    return f.sum(axis=0), float(np.sum(p[:, 0] * f[:, 1] - p[:, 1] * f[:, 0]))


def observed_pushes(obs: Observation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pushes the transition model sees (§3.8.5): one per sub-action (the arm's stop, each
    finger's closing), at the mean of its contacts along their summed normal. -> positions,
    normals (k, 3), stages (k,).

    Ω and the search's predicted observations hold one contact per sub-action (App. C: first
    contact per finger); a real finger that lands with its pad, link and tip together is still
    one push, so counting each sensor as its own unit force would bump the object 2-3 times
    farther on execution than in planning.
    """
    pos, nrm, stages = [], [], []
    for stage in sorted({c.stage for c in obs.contacts}):
        cs = [c for c in obs.contacts if c.stage == stage]
        n = np.sum([np.asarray(c.normal, float) for c in cs], axis=0)
        if np.linalg.norm(n) < 1e-9:  # opposite normals cancel: no net push
            continue
        pos.append(np.mean([c.position for c in cs], axis=0))
        nrm.append(n / np.linalg.norm(n))
        stages.append(stage)
    if not pos:
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, int)
    return np.array(pos, float), np.array(nrm, float), np.array(stages, int)


def bump_poses(poses: np.ndarray, contacts_pos: np.ndarray, contacts_nrm: np.ndarray,
               com: np.ndarray, params: TransitionParams, stages: np.ndarray | None = None) -> np.ndarray:
    """w_b(w, φ, c) for any poses (§3.8.5).

    poses: (..., 3) world; contacts_pos, contacts_nrm: (k, 3) world (normals are the object's
    outward normals, so the hand pushes along −normal); com: (3,) object frame; stages: (k,)
    as :func:`push_forces` -> (..., 3).
    """
    F, tau0 = push_forces(contacts_pos, contacts_nrm, stages, params)
    com = np.asarray(com, float).reshape(3)
    poses = np.asarray(poses, float)
    c, s = np.cos(poses[..., 2]), np.sin(poses[..., 2])
    cx = poses[..., 0] + c * com[0] - s * com[1]
    cy = poses[..., 1] + s * com[0] + c * com[1]
    # The contacts are fixed in the world, so F is the same for every w and only the lever
    # arm changes: τ = Σ (p_j − c)×f_j = Σ p_j×f_j − c×F.
    dth = params.radians_per_torque * (tau0 - (cx * F[1] - cy * F[0]))
    # Turn about the centre of mass by dθ, then translate along the force.
    cd, sd = np.cos(dth), np.sin(dth)
    ox, oy = poses[..., 0] - cx, poses[..., 1] - cy
    bx = cx + cd * ox - sd * oy + params.metres_per_force * F[0]
    by = cy + sd * ox + cd * oy + params.metres_per_force * F[1]
    return np.stack([bx, by, wrap_angle(poses[..., 2] + dth)], axis=-1)


def spread_sigmas(params: TransitionParams, bump: float) -> tuple[float, float]:
    """σ_s, σ_b of the two outcomes for an expected bump of size ``bump`` (m, normalised)."""
    if params.model == "shrink":
        return params.sigma_stay, params.sigma_bump
    grow = params.spread_per_bump * bump
    return params.sigma_stay + grow, params.sigma_bump + grow


def squeezed(contacts_nrm: np.ndarray, stages: np.ndarray | None) -> bool:
    """Did fingers close on opposite sides of the object? (two finger pushes or more, some of
    them opposing: :func:`squeeze_weights` scales one below 1). contacts_nrm: (k, 3) outward
    normals; stages: (k,) as :func:`push_forces` (None: all the arm's, no squeeze)."""
    if stages is None:
        return False
    fingers = np.asarray(stages, int).reshape(-1) >= 1
    if fingers.sum() < 2:
        return False
    return bool(np.any(squeeze_weights(_unit_pushes(contacts_nrm)[fingers]) < 1.0))


def aligned_mass(belief: BeliefGrid, theta: float, com) -> np.ndarray:
    """Every pose of the belief turned about its centre of mass ``com`` ((3,) object frame) to
    the angle ``theta``, on the same grid. -> (nx, ny, nθ), the belief's mass less what lands
    off the grid."""
    from . import kernels  # numba: imported when first needed

    com = np.asarray(com, float).reshape(3)
    shape, spacing = belief.shape, belief.spacing
    half = (np.asarray(shape, float) - 1.0) / 2.0
    angles = belief.centre[2] + (np.arange(shape[2]) - half[2]) * spacing[2]
    turn = wrap_angle(theta - angles)  # (nθ,): a slice's turn depends on its angle alone
    gx = np.cos(angles) * com[0] - np.sin(angles) * com[1]
    gy = np.sin(angles) * com[0] + np.cos(angles) * com[1]
    # turning about c = o + R(θ)·com moves the origin by (I − R(turn))·R(θ)·com
    dx = gx - (np.cos(turn) * gx - np.sin(turn) * gy)
    dy = gy - (np.sin(turn) * gx + np.cos(turn) * gy)
    ot = wrap_angle(theta - belief.centre[2]) / spacing[2] + half[2] + np.zeros(shape[2])
    out = kernels.shift_splat(belief.probs, 1.0, dx / spacing[0], dy / spacing[1], ot, belief.periodic_theta,
                              0.0, np.zeros(belief.cells))
    return out.reshape(shape)


def transition_mass(belief: BeliefGrid, contacts_pos: np.ndarray, contacts_nrm: np.ndarray,
                    com, params: TransitionParams, stages: np.ndarray | None = None,
                    ran_at: float | None = None) -> np.ndarray:
    """The transition step before renormalisation: Σ_w P(w'|w)·b(w) on the same grid.

    Each cell keeps p_s of its mass where it is ("stays", blurred by σ_s) and sends the rest
    to its bumped pose w_b (:func:`bump_poses`, splatted trilinearly, blurred by σ_b). Model
    'spread': p_s = 1 − p_b and σ grows with the belief's mean expected bump (the bump of a
    cell differs from the mean only through its lever arm); model 'shrink':
    p_s = (1 − p_b)/(1 + |w_b − w|/STAY_ZONE) per cell. stages: (k,) as :func:`push_forces`.
    ran_at: the angle θ of the pose the WRT ran at; when the contacts squeeze the object and
    ``params.align_p`` > 0, that share goes to :func:`aligned_mass` at ran_at + align_theta.
    -> (nx, ny, nθ), summing to 1 minus the mass pushed off the grid. No contacts: b itself.
    """
    contacts_pos = np.asarray(contacts_pos, float).reshape(-1, 3)
    if contacts_pos.shape[0] == 0:
        return belief.probs.copy()
    bumped = _bump_mass(belief, contacts_pos, contacts_nrm, com, params, stages)
    if params.align_p <= 0 or ran_at is None or not squeezed(contacts_nrm, stages):
        return bumped
    aligned = aligned_mass(belief, ran_at + params.align_theta, com)
    out = blur(aligned, belief.spacing, params.sigma_stay, params, belief.periodic_theta)
    return params.align_p * out + (1.0 - params.align_p) * bumped


def _bump_mass(belief: BeliefGrid, contacts_pos: np.ndarray, contacts_nrm: np.ndarray, com,
               params: TransitionParams, stages: np.ndarray | None) -> np.ndarray:
    """The bump model's part of :func:`transition_mass` (contacts_pos (k ≥ 1, 3))."""
    from . import kernels  # numba: imported when first needed

    F, tau0 = push_forces(contacts_pos, contacts_nrm, stages, params)
    x, y, th = belief.axes()
    stays, moved = np.zeros(belief.cells), np.zeros(belief.cells)
    # one compiled pass computes every cell's w_b and splits its mass (the grid's axes are
    # separable, so w_b needs only the cell's x, y, θ); cells below NEGLIGIBLE of the peak
    # are left in place
    bump = kernels.bump_split(belief.probs, x, y, th, F, tau0, np.asarray(com, float).reshape(3),
                              params.metres_per_force, params.radians_per_torque, params.p_bump,
                              params.model == "shrink", STAY_ZONE, RAD_PER_METRE, belief.spacing,
                              belief.periodic_theta, NEGLIGIBLE * float(belief.probs.max()), stays, moved)
    sigma_s, sigma_b = spread_sigmas(params, bump)
    periodic = belief.periodic_theta
    out = blur(stays.reshape(belief.shape), belief.spacing, sigma_s, params, periodic)
    return blur(moved.reshape(belief.shape), belief.spacing, sigma_b, params, periodic, add_to=out)


def transition(belief: BeliefGrid, contacts_pos: np.ndarray, contacts_nrm: np.ndarray,
               com, params: TransitionParams, stages: np.ndarray | None = None,
               ran_at: float | None = None) -> BeliefGrid:
    """The belief after the contacts of a WRT may have moved the object (§3.8.5), renormalised.

    contacts_pos, contacts_nrm: (k, 3) world; com: (3,) object frame; stages: (k,) as
    :func:`push_forces`; ran_at as :func:`transition_mass`. k = 0 is the identity.
    """
    if np.asarray(contacts_pos).size == 0:
        return belief
    return belief.with_probs(transition_mass(belief, contacts_pos, contacts_nrm, com, params, stages, ran_at))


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
    cr, sr = np.cos(rotation), np.sin(rotation)

    def origin_shift(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # Turning about c = o + R(θ)·com moves the origin by (I − R(rot))·R(θ)·com.
        gx = np.cos(theta) * com[0] - np.sin(theta) * com[1]
        gy = np.sin(theta) * com[0] + np.cos(theta) * com[1]
        return gx - (cr * gx - sr * gy), gy - (sr * gx + cr * gy)

    sx, sy = origin_shift(np.asarray(belief.centre[2]))
    centre = np.array([belief.centre[0] + sx, belief.centre[1] + sy, wrap_angle(belief.centre[2] + rotation)])
    shape, spacing, periodic = belief.shape, belief.spacing, belief.periodic_theta
    half = (np.asarray(shape, float) - 1.0) / 2.0
    x, y, theta = (belief.centre[a] + (np.arange(shape[a]) - half[a]) * spacing[a] for a in range(3))
    dx, dy = origin_shift(theta)  # (nθ,): the origin's shift depends on the cell's θ alone

    from . import kernels  # numba: imported when first needed

    def onto_new_grid(ddx, ddy, dth):
        """Fractional offsets on the new grid of a move by (ddx, ddy, dth) of the cells of
        angle θ_k: x and y as i + ox[k], j + oy[k], θ as the absolute index ot[k]."""
        ox = np.broadcast_to((x[0] + ddx - centre[0]) / spacing[0] + half[0], shape[2:]).astype(float)
        oy = np.broadcast_to((y[0] + ddy - centre[1]) / spacing[1] + half[1], shape[2:]).astype(float)
        ot = wrap_angle(theta + dth - centre[2]) / spacing[2] + half[2]
        return ox, oy, np.asarray(ot, float)

    n = int(np.prod(shape))
    floor = NEGLIGIBLE * float(belief.probs.max())  # negligible cells are not worth moving
    ok = kernels.shift_splat(belief.probs, 1.0 - p_fail, *onto_new_grid(dx, dy, rotation), periodic, floor,
                             np.zeros(n))
    failed = kernels.shift_splat(belief.probs, p_fail, *onto_new_grid(0.0, 0.0, 0.0), periodic, floor, np.zeros(n))
    return centre, blur(ok.reshape(shape), spacing, params.sigma_bump, params, periodic, add_to=failed.reshape(shape))


def reorient_about_mass(belief: BeliefGrid, rotation: float, params: TransitionParams,
                        about) -> tuple[np.ndarray, np.ndarray]:
    """The reorient step when the hand turns the object it holds about the world point
    ``about`` (2,) (§3.10.3): every pose w goes to M·w, M the turn by ``rotation`` about it,
    so a pose far from the hand swings farther. -> (new centre (3,), mass (nx, ny, nθ)).

    With probability 1 − p_fail the belief turns (blurred by σ_b), else it stays; the grid
    follows the turn of its centre pose.
    """
    p_fail = reorient_failure(belief, params)
    a = np.asarray(about, float).reshape(-1)[:2]
    c, s = np.cos(rotation), np.sin(rotation)
    M = np.array([a[0] - (c * a[0] - s * a[1]), a[1] - (s * a[0] + c * a[1]), float(rotation)])
    from ..core.pose import compose

    centre = compose(M, belief.centre)
    grid = belief.grid
    # b'(w') = b(M⁻¹·w'): the rigid pull with e·e0⁻¹ = M⁻¹, e = the old centre, e0 = the new
    turned, lost_t = belief.shifted(belief.centre, centre, grid)
    stayed, lost_s = belief.shifted(centre, centre, grid)
    ok = blur(turned.probs * ((1.0 - p_fail) * (1.0 - lost_t)), belief.spacing, params.sigma_bump, params,
              belief.periodic_theta)
    return centre, ok + stayed.probs * (p_fail * (1.0 - lost_s))


def reorient(belief: BeliefGrid, rotation: float, params: TransitionParams,
             com=(0.0, 0.0, 0.0), about=None) -> BeliefGrid:
    """The belief after a reorient WRT turning the object by ``rotation`` rad (§3.10.3).

    about: (2,) world point the hand turns the held object about (the estimate's centre of
    mass, where the WRT grasped it; :func:`reorient_about_mass`); None turns every pose about
    its own centre of mass ``com`` ((3,) object frame, :func:`reorient_mass`). The result's
    grid is centred at the turned centre pose; renormalised.
    """
    if about is not None:
        centre, mass = reorient_about_mass(belief, rotation, params, about)
    else:
        centre, mass = reorient_mass(belief, rotation, params, com)
    if not mass.sum() > 0:
        raise EmptyBeliefError("the reoriented belief has no mass left on its grid.")
    return BeliefGrid.normalised(centre, belief.spacing, mass)
