"""Transition model (§3.8.5) and reorientation (§3.10.3)."""

import numpy as np
import pytest

from rrg_cli.core.object_config import GridSpec
from rrg_cli.core.pose import wrap_angle
from rrg_cli.wrt.belief import BeliefGrid
from rrg_cli.wrt.transition import (
    aligned_mass,
    bump_poses,
    push_forces,
    reorient,
    reorient_failure,
    spread_sigmas,
    squeeze_weights,
    squeezed,
    transition,
    transition_mass,
)

from transition_params import COM, GRID, PARAMS


def three_contacts():
    pos = np.array([[-0.05, 0.01, 0.05], [0.04, -0.02, 0.05], [0.0, 0.06, 0.04]])
    nrm = np.array([[-1.0, 0.0, 0.0], [0.8, -0.6, 0.0], [0.0, 1.0, 0.3]])
    return pos, nrm


def test_no_contacts_is_the_identity():
    b = BeliefGrid.gaussian([0.0, 0.0, 0.0], [0.01, 0.01, 0.1], GRID)
    assert transition(b, np.zeros((0, 3)), np.zeros((0, 3)), COM, PARAMS) is b
    np.testing.assert_array_equal(transition_mass(b, np.zeros((0, 3)), np.zeros((0, 3)), COM, PARAMS), b.probs)


def test_mass_is_conserved_before_renormalisation():
    b = BeliefGrid.gaussian([0.0, 0.0, 0.0], [0.008, 0.008, 0.04], GRID)
    pos, nrm = three_contacts()
    m = transition_mass(b, pos, nrm, COM, PARAMS)
    assert np.all(m >= 0)
    assert m.sum() == pytest.approx(1.0, abs=1e-6)
    # and a single strong push conserves it too while the belief stays off the borders (the
    # spread outcomes of a 1 cm push reach the borders of this 7.5 cm grid)
    m1 = transition_mass(b, pos[:1], nrm[:1], COM, PARAMS.model_copy(update={"spread_per_bump": 0.0}))
    assert m1.sum() == pytest.approx(1.0, abs=1e-6)


def test_mass_pushed_off_the_grid_is_lost_not_piled_up():
    b = BeliefGrid.gaussian([0.0, 0.0, 0.0], [0.02, 0.02, 0.1], GRID)
    m = transition_mass(b, [[-0.05, 0.0, 0.05]], [[-1.0, 0.0, 0.0]], COM, PARAMS)
    assert 0.9 < m.sum() < 1.0 - 1e-4


def test_contact_with_normal_minus_x_pushes_towards_plus_x():
    b = BeliefGrid.gaussian([0.0, 0.0, 0.0], [0.008, 0.008, 0.08], GRID)
    # the hand touches the object's -x face at the height of its centre, on its axis
    t = transition(b, [[-0.05, 0.0, 0.05]], [[-1.0, 0.0, 0.0]], COM, PARAMS)
    dx = t.mean()[0] - b.mean()[0]
    assert 0.001 < dx <= PARAMS.metres_per_force
    assert abs(t.mean()[1]) < 1e-6
    assert abs(t.mean()[2]) < 0.02


def test_off_centre_push_turns_the_object():
    b = BeliefGrid.gaussian([0.0, 0.0, 0.0], [0.004, 0.004, 0.04], GRID)
    # +x force applied at y = +3 cm: torque about z is -0.03 N·m, a clockwise turn
    t = transition(b, [[-0.05, 0.03, 0.05]], [[-1.0, 0.0, 0.0]], COM, PARAMS)
    assert t.mean()[2] < -0.002


def test_bump_pose_by_hand():
    params = PARAMS.model_copy(update={"metres_per_force": 0.02, "radians_per_torque": 2.0})
    w = np.array([0.1, 0.0, np.pi / 2])
    com = np.array([0.01, 0.0, 0.05])  # in the object frame: world (0.1, 0.01) at θ = π/2
    wb = bump_poses(w, [[0.1, 0.06, 0.0]], [[0.0, 1.0, 0.0]], com, params)
    # force (0, -1) at (0.1, 0.06); lever from the com (0, 0.05) -> torque 0
    np.testing.assert_allclose(wb, [0.1, -0.02, np.pi / 2], atol=1e-12)
    wb = bump_poses(w, [[0.12, 0.01, 0.0]], [[0.0, 1.0, 0.0]], com, params)
    # lever (0.02, 0) × force (0, -1) = -0.02 -> dθ = -0.04 about the com, then -2 cm in y
    dth = -0.04
    ox, oy = 0.0, -0.01  # origin relative to the com
    expected = [0.1 + np.cos(dth) * ox - np.sin(dth) * oy, 0.01 + np.sin(dth) * ox + np.cos(dth) * oy - 0.02,
                np.pi / 2 + dth]
    np.testing.assert_allclose(wb, expected, atol=1e-12)


@pytest.mark.parametrize("model", ["spread", "shrink"])
@pytest.mark.parametrize("periodic", [False, True])
def test_transition_mass_equals_its_definition_from_bump_poses(periodic, model):
    """The compiled split against §3.8.5 written cell by cell with bump_poses, splat and blur."""
    from rrg_cli.core.pose import RAD_PER_METRE
    from grid_reference import splat
    from rrg_cli.wrt.transition import STAY_ZONE, blur

    params = PARAMS.model_copy(update={"model": model})
    grid = GridSpec(shape=(15, 13, 17), spacing=(0.01, 0.01, 2 * np.pi / 17 if periodic else 0.1))
    b = BeliefGrid.gaussian([0.03, -0.02, 2.9], [0.03, 0.03, 0.4], grid)
    pos, nrm = three_contacts()
    com = np.array([0.015, -0.01, 0.05])
    wb = bump_poses(b.poses(), pos, nrm, com, params)
    d = wb - b.poses()
    d[..., 2] = wrap_angle(d[..., 2])
    size = np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2 + (d[..., 2] / RAD_PER_METRE) ** 2)
    if model == "shrink":
        p_stay = (1.0 - params.p_bump) / (1.0 + size / STAY_ZONE)
        s_stay, s_bump = params.sigma_stay, params.sigma_bump
    else:
        p_stay = np.full(size.shape, 1.0 - params.p_bump)
        live = b.probs > 1e-12 * b.probs.max()
        mean = float((b.probs * size)[live].sum() / b.probs[live].sum())
        s_stay, s_bump = params.sigma_stay + 0.5 * mean, params.sigma_bump + 0.5 * mean
        assert spread_sigmas(params, mean) == pytest.approx((s_stay, s_bump))
    frac = (d / b.spacing).reshape(-1, 3) + np.indices(grid.shape).reshape(3, -1).T
    moved = splat(((1 - p_stay) * b.probs).ravel(), frac, grid.shape, periodic)
    expect = (blur(b.probs * p_stay, b.spacing, s_stay, params, periodic)
              + blur(moved, b.spacing, s_bump, params, periodic))
    # cells below 1e-12 of the peak are not bumped (NEGLIGIBLE): their mass stays put
    np.testing.assert_allclose(transition_mass(b, pos, nrm, com, params), expect, atol=1e-12 * b.probs.max(), rtol=1e-10)


def test_vertical_push_moves_nothing():
    w = np.array([[0.0, 0.0, 0.3]])
    wb = bump_poses(w, [[0.02, 0.0, 0.1]], [[0.0, 0.0, 1.0]], COM, PARAMS)
    np.testing.assert_allclose(wb, w, atol=1e-15)


def _stay_share(params):
    """Mass left within 1 cm / 0.1 rad of a one-cell belief after small and big pushes."""
    b = BeliefGrid.gaussian([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], GRID)  # all mass on one cell
    near = lambda q: (np.abs(q[..., 0]) <= 0.01) & (np.abs(q[..., 1]) <= 0.01) & (np.abs(q[..., 2]) <= 0.1)
    pos, nrm = [[-0.05, 0.0, 0.05]], [[-1.0, 0.0, 0.0]]
    # the share of the stay Gaussian inside the zone, from a transition that always stays
    only_stay = transition(b, pos, nrm, COM, params.model_copy(update={"metres_per_force": 0.0, "p_bump": 0.0}))
    zone = only_stay.mass_within(near)
    small = transition(b, pos, nrm, COM, params.model_copy(update={"metres_per_force": 0.001}))
    big = transition(b, pos, nrm, COM, params.model_copy(update={"metres_per_force": 0.05}))
    return zone, small.mass_within(near), big.mass_within(near)


def test_shrink_model_lowers_the_stay_probability_as_the_bump_grows():
    params = PARAMS.model_copy(update={"model": "shrink"})
    zone, small, big = _stay_share(params)
    assert 0.8 < zone < 1.0
    assert small > (1 - params.p_bump) * zone
    # a 5 cm bump lands outside the zone; without the shrinkage the stay outcome would
    # still keep (1 - p_bump)·zone there
    assert big < 0.5 * (1 - params.p_bump) * zone


def test_spread_model_widens_the_outcomes_as_the_bump_grows():
    # §3.8.5: p_b fixed, the Gaussians spread as the expected bump grows
    zone, small, big = _stay_share(PARAMS)
    assert 0.8 < zone < 1.0
    assert small > 0.95 * (1 - PARAMS.p_bump) * zone  # a 1 mm bump barely widens them
    assert big < 0.5 * (1 - PARAMS.p_bump) * zone  # a 5 cm one spreads "stays" past the zone
    # without spreading, "stays" keeps its share whatever the bump
    _, _, still = _stay_share(PARAMS.model_copy(update={"spread_per_bump": 0.0}))
    assert still == pytest.approx((1 - PARAMS.p_bump) * zone, rel=1e-2)


def test_balanced_squeeze_predicts_no_net_translation():
    # F1 and F2 side by side on the -x face, F3 opposite them on the +x face (a BarrettHand
    # power grasp): a unit push per finger would shove the object one unit towards +x
    pos = np.array([[-0.03, 0.025, 0.05], [-0.03, -0.025, 0.05], [0.03, 0.0, 0.05]])
    nrm = np.array([[-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    stages = np.array([1, 2, 3])
    F, tau = push_forces(pos, nrm, stages, PARAMS)
    np.testing.assert_allclose(F, [0.0, 0.0], atol=1e-12)
    assert tau == pytest.approx(0.0, abs=1e-12)
    w = np.array([[0.0, 0.0, 0.0]])
    np.testing.assert_allclose(bump_poses(w, pos, nrm, COM, PARAMS, stages), w, atol=1e-12)
    # counted as unit pushes, it moves one unit along +x
    unit = PARAMS.model_copy(update={"squeeze": "unit"})
    F, _ = push_forces(pos, nrm, stages, unit)
    np.testing.assert_allclose(F, [1.0, 0.0], atol=1e-12)
    # and the arm's contacts are never a squeeze
    F, _ = push_forces(pos, nrm, np.zeros(3, int), PARAMS)
    np.testing.assert_allclose(F, [1.0, 0.0], atol=1e-12)


def test_offset_opposing_fingers_twist_but_do_not_translate():
    pos = np.array([[-0.03, 0.03, 0.05], [0.03, -0.03, 0.05]])
    nrm = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    F, tau = push_forces(pos, nrm, np.array([1, 3]), PARAMS)
    np.testing.assert_allclose(F, [0.0, 0.0], atol=1e-12)
    assert abs(tau) > 0.05  # a couple: 2 × 3 cm lever


def test_fingers_pressing_one_way_are_a_shove():
    f = np.array([[1.0, 0.0], [0.9, 0.1]])
    np.testing.assert_allclose(squeeze_weights(f), [1.0, 1.0])


def test_theta_wraps_on_a_full_circle_grid():
    grid = GridSpec(shape=(21, 21, 63), spacing=(0.005, 0.005, 2 * np.pi / 63))
    b = BeliefGrid.gaussian([0.0, 0.0, np.pi - 0.02], [0.005, 0.005, 0.05], grid)
    # (not spread: the wider outcomes of a 1 cm push would reach this small grid's x/y borders)
    m = transition_mass(b, [[-0.05, 0.03, 0.05]], [[-1.0, 0.0, 0.0]], COM, PARAMS.model_copy(update={"spread_per_bump": 0.0}))
    assert m.sum() == pytest.approx(1.0, abs=1e-6)


def test_reorient_moves_mean_theta_by_the_successful_part():
    b = BeliefGrid.gaussian([0.02, -0.01, 0.1], [0.005, 0.005, 0.05], GRID)
    p_fail = reorient_failure(b, PARAMS)
    r = reorient(b, 0.3, PARAMS)
    assert 0.05 < p_fail < 0.2
    assert wrap_angle(r.mean()[2] - b.mean()[2]) == pytest.approx(0.3 * (1 - p_fail), abs=0.01)
    np.testing.assert_allclose(r.mean()[:2], b.mean()[:2], atol=1e-6)
    np.testing.assert_allclose(r.centre, [0.02, -0.01, 0.4])


def test_reorient_turns_about_the_centre_of_mass():
    b = BeliefGrid.gaussian([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], GRID)
    params = PARAMS.model_copy(update={"reorient_fail_base": 0.0})
    r = reorient(b, np.pi / 2, params, com=(0.02, 0.0, 0.05))
    # the origin, 2 cm behind the com along -x, ends 2 cm behind it along -y
    np.testing.assert_allclose(r.centre, [0.02, -0.02, np.pi / 2], atol=1e-12)
    np.testing.assert_allclose(r.mean(), r.centre, atol=1e-9)


def test_reorient_failure_grows_with_the_belief_spread():
    narrow = BeliefGrid.gaussian([0.0, 0.0, 0.0], [0.002, 0.002, 0.02], GRID)
    wide = BeliefGrid.gaussian([0.0, 0.0, 0.0], [0.02, 0.02, 0.2], GRID)
    assert PARAMS.reorient_fail_base < reorient_failure(narrow, PARAMS) < reorient_failure(wide, PARAMS)


@pytest.mark.parametrize("periodic", [False, True])
def test_blur_is_the_separable_truncated_gaussian(periodic):
    """The compiled filter against scipy's correlate1d, axis after axis (zero past x/y, θ wraps
    on a circle)."""
    from scipy.ndimage import correlate1d

    from rrg_cli.wrt.transition import blur, gaussian_kernel

    rng = np.random.default_rng(8)
    spacing = np.array([0.01, 0.01, 2 * np.pi / 17 if periodic else 0.1])
    mass = rng.uniform(size=(9, 11, 17))
    expect = mass
    for axis, (sigma, support) in enumerate([(0.01, 0.02), (0.01, 0.02), (0.1, 0.2)]):
        k = gaussian_kernel(sigma, float(spacing[axis]), support)
        mode = "wrap" if axis == 2 and periodic else "constant"
        expect = correlate1d(expect, k, axis=axis, mode=mode, cval=0.0)
    np.testing.assert_allclose(blur(mass, spacing, 0.01, PARAMS, periodic), expect, rtol=1e-12)


@pytest.mark.parametrize("periodic", [False, True])
def test_reorient_mass_equals_splatting_every_cell(periodic):
    """The compiled per-θ shift against the definition: each cell's turned pose, splatted."""
    from grid_reference import splat
    from rrg_cli.wrt.transition import blur, reorient_mass

    grid = GridSpec(shape=(13, 11, 17), spacing=(0.01, 0.01, 2 * np.pi / 17 if periodic else 0.1))
    b = BeliefGrid.gaussian([0.01, -0.02, 0.4], [0.02, 0.02, 0.3], grid)
    com, rot = np.array([0.015, -0.01, 0.05]), 0.7
    centre, mass = reorient_mass(b, rot, PARAMS, com)
    p_fail = reorient_failure(b, PARAMS)
    q = b.poses()
    c, s = np.cos(q[..., 2]), np.sin(q[..., 2])
    cx, cy = q[..., 0] + c * com[0] - s * com[1], q[..., 1] + s * com[0] + c * com[1]
    turned = np.stack([cx + np.cos(rot) * (q[..., 0] - cx) - np.sin(rot) * (q[..., 1] - cy),
                       cy + np.sin(rot) * (q[..., 0] - cx) + np.cos(rot) * (q[..., 1] - cy), q[..., 2] + rot], -1)
    new = BeliefGrid.uniform(centre, grid)
    ok = splat((1 - p_fail) * b.probs.ravel(), new.index_of(turned).reshape(-1, 3), grid.shape, periodic)
    failed = splat(p_fail * b.probs.ravel(), new.index_of(q).reshape(-1, 3), grid.shape, periodic)
    expect = blur(ok, b.spacing, PARAMS.sigma_bump, PARAMS, periodic) + failed
    np.testing.assert_allclose(mass, expect, atol=1e-12 * b.probs.max(), rtol=1e-9)  # NEGLIGIBLE cells stay out


def test_a_held_object_turns_about_the_hand_not_about_itself():
    """§3.10.3 as the worlds do it: the hand holds the object at the estimate's centre of mass
    and turns about that point, so a pose 3 cm off swings round it by the rotation."""
    from rrg_cli.core import pose

    b = BeliefGrid.gaussian([0.03, 0.0, 0.0], [0.002, 0.002, 0.02], GRID)
    params = PARAMS.model_copy(update={"reorient_fail_base": 0.0, "reorient_fail_per_std": 0.0})
    r = reorient(b, 0.4, params, COM, about=[0.0, 0.0])
    want = pose.compose(np.array([0.0, 0.0, 0.4]), np.array([0.03, 0.0, 0.0]))  # (0.03 cos .4, 0.03 sin .4, .4)
    assert np.all(np.abs(r.mean() - want) <= [0.001, 0.001, 0.01]), (r.mean(), want)
    assert r.probs.sum() == pytest.approx(1.0)
    # a failed turn leaves the mass where it was
    fail = PARAMS.model_copy(update={"reorient_fail_base": 1.0})
    assert np.all(np.abs(reorient(b, 0.4, fail, COM, about=[0.0, 0.0]).mean() - b.mean()) <= [1e-3, 1e-3, 1e-2])


def _squeeze():
    # F1 and F2 on the -x face, F3 on the +x face, as in the balanced squeeze above
    pos = np.array([[-0.03, 0.025, 0.05], [-0.03, -0.025, 0.05], [0.03, 0.0, 0.05]])
    nrm = np.array([[-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    return pos, nrm, np.array([1, 2, 3])


def test_a_squeeze_is_fingers_on_opposite_sides():
    pos, nrm, stages = _squeeze()
    assert squeezed(nrm, stages)
    assert not squeezed(nrm[:2], stages[:2])  # two fingers pressing one way: a shove
    assert not squeezed(nrm, np.zeros(3, int))  # the arm's contacts
    assert not squeezed(nrm, None)


def test_an_aligning_squeeze_sends_its_share_to_the_angle_the_wrt_ran_at():
    off = COM.copy()
    off[:2] = [0.01, 0.0]  # off the origin: turning about it moves the origin too
    b = BeliefGrid.gaussian([0.0, 0.0, 0.1], [0.004, 0.004, 0.15], GRID)
    pos, nrm, stages = _squeeze()
    aligning = PARAMS.model_copy(update={"align_p": 0.6, "align_theta": 0.04})
    bumped = transition_mass(b, pos, nrm, off, PARAMS, stages, ran_at=-0.2)
    m = transition_mass(b, pos, nrm, off, aligning, stages, ran_at=-0.2)
    # conserved but for what leaves the grid
    assert m.sum() == pytest.approx(0.6 * aligned_mass(b, -0.16, off).sum() + 0.4 * bumped.sum(), abs=2e-3)
    theta = b.axes()[2]
    mean = lambda mass: float(mass.sum(axis=(0, 1)) @ theta / mass.sum())  # noqa: E731
    # the angle's mean is the mixture's: 0.6 of the mass at ran_at + align_theta (-0.16)
    assert mean(m) == pytest.approx(0.6 * -0.16 + 0.4 * mean(bumped), abs=0.01)
    assert abs(mean(bumped) - 0.1) < 0.05  # the bump model leaves it near where it was
    # without a squeeze, without the angle or with align_p 0 it is the bump model
    np.testing.assert_allclose(transition_mass(b, pos[:2], nrm[:2], off, aligning, stages[:2], ran_at=-0.2),
                               transition_mass(b, pos[:2], nrm[:2], off, PARAMS, stages[:2]))
    np.testing.assert_allclose(transition_mass(b, pos, nrm, off, aligning, stages), bumped)
    # turning about the centre of mass: each slice's centre of mass stays where it was
    a = aligned_mass(b, 0.3, off)
    assert a.sum() == pytest.approx(1.0, abs=1e-6) and a.sum(axis=(0, 1))[int(np.argmin(np.abs(theta - 0.3)))] > 0.99
    poses = b.poses().reshape(-1, 3)
    c = poses[:, :2] + np.stack([np.cos(poses[:, 2]) * off[0] - np.sin(poses[:, 2]) * off[1],
                                 np.sin(poses[:, 2]) * off[0] + np.cos(poses[:, 2]) * off[1]], -1)
    after = b.poses()[..., :2].reshape(-1, 2) + np.array([np.cos(0.3) * off[0], np.sin(0.3) * off[0]])
    np.testing.assert_allclose(a.reshape(-1) @ after, b.probs.reshape(-1) @ c, atol=2e-4)
