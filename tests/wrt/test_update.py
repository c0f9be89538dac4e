"""Belief update (§3.7): transition, then observation, renormalised."""

import warnings

import numpy as np
import pytest

from rrg_cli.core.object_config import GridSpec
from rrg_cli.wrt.belief import BeliefGrid
from rrg_cli.wrt.transition import transition
from rrg_cli.wrt.update import update

from transition_params import COM, GRID, PARAMS
NONE = np.zeros((0, 3))


def prior():
    return BeliefGrid.gaussian([0.0, 0.0, 0.0], [0.015, 0.015, 0.15], GRID)


def test_posterior_is_prior_times_likelihood():
    b = prior()
    q = b.poses()
    # a contact that says "the face is at x = +1 cm": Gaussian in x only
    ll = -0.5 * ((q[..., 0] - 0.01) / 0.003) ** 2
    r = update(b, ll, NONE, NONE, COM, PARAMS)
    assert not r.zero_likelihood and r.lost_mass == 0.0
    expected = b.probs * np.exp(ll)
    np.testing.assert_allclose(r.belief.probs, expected / expected.sum(), rtol=1e-10, atol=1e-300)
    assert r.log_evidence == pytest.approx(np.log(expected.sum()))
    assert r.belief.mean()[0] > 0.008 and r.belief.entropy() < b.entropy()


def test_no_observation_returns_the_transitioned_prior():
    b = prior()
    pos, nrm = [[-0.05, 0.0, 0.05]], [[-1.0, 0.0, 0.0]]
    r = update(b, None, pos, nrm, COM, PARAMS)
    np.testing.assert_allclose(r.belief.probs, transition(b, pos, nrm, COM, PARAMS).probs)
    assert not r.zero_likelihood


def test_transition_comes_before_the_observation():
    b = prior()
    q = b.poses()
    ll = -0.5 * (q[..., 1] / 0.004) ** 2
    pos, nrm = [[-0.05, 0.0, 0.05]], [[-1.0, 0.0, 0.0]]
    r = update(b, ll, pos, nrm, COM, PARAMS)
    t = transition(b, pos, nrm, COM, PARAMS).probs * np.exp(ll)
    np.testing.assert_allclose(r.belief.probs, t / t.sum(), rtol=1e-9, atol=1e-300)


def test_all_zero_likelihood_is_reported_not_divided_by():
    b = prior()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a 0/0 would warn
        r = update(b, np.full(GRID.shape, -np.inf), NONE, NONE, COM, PARAMS)
    assert r.zero_likelihood
    assert r.log_evidence == -np.inf
    np.testing.assert_allclose(r.belief.probs, b.probs)
    assert np.all(np.isfinite(r.belief.probs))


def test_likelihood_only_where_the_prior_is_zero_is_zero_likelihood():
    grid = GridSpec(shape=(31, 31, 25), spacing=(0.005, 0.005, 0.04))
    b = BeliefGrid.gaussian([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], grid)  # one cell
    ll = np.zeros(grid.shape)
    ll[15, 15, 12] = -np.inf
    r = update(b, ll, NONE, NONE, COM, PARAMS)
    assert r.zero_likelihood


def test_tiny_likelihoods_do_not_underflow():
    b = prior()
    ll = np.full(GRID.shape, -1e5)
    ll[20, 15, 12] = -1e5 + 3.0
    r = update(b, ll, NONE, NONE, COM, PARAMS)
    assert not r.zero_likelihood
    assert r.belief.probs.sum() == pytest.approx(1.0)
    assert r.belief.best_cell() == (20, 15, 12)
    assert r.log_evidence < -9e4


def test_lost_mass_of_the_transition_is_reported():
    b = BeliefGrid.gaussian([0.0, 0.0, 0.0], [0.03, 0.03, 0.1], GRID)
    r = update(b, None, [[-0.05, 0.0, 0.05]], [[-1.0, 0.0, 0.0]], COM, PARAMS)
    assert 1e-3 < r.lost_mass < 0.5
    assert r.belief.probs.sum() == pytest.approx(1.0)


def test_bad_likelihood_arrays_are_rejected():
    b = prior()
    with pytest.raises(ValueError):
        update(b, np.zeros((3, 3, 3)), NONE, NONE, COM, PARAMS)
    ll = np.zeros(GRID.shape)
    ll[0, 0, 0] = np.nan
    with pytest.raises(ValueError):
        update(b, ll, NONE, NONE, COM, PARAMS)


def test_box_fingertip_contact_concentrates_mass_on_consistent_poses():
    # A 10 cm × 20 cm box; a fingertip reports a contact at world x = +4 cm, y = 0 with the
    # box's outward normal +x. Poses consistent with it have their +x face through the contact
    # (x_w + 0.05 ≈ 0.04 at θ ≈ 0); the y position along the face stays unknown.
    half = np.array([0.05, 0.10])
    b = BeliefGrid.gaussian([0.0, 0.0, 0.0], [0.02, 0.02, 0.2], GRID)
    q = b.poses()
    c, s = np.cos(q[..., 2]), np.sin(q[..., 2])
    px, py = 0.04 - q[..., 0], 0.0 - q[..., 1]
    lx, ly = c * px + s * py, -s * px + c * py  # the contact in each cell's box frame
    d = np.hypot(lx - half[0], np.maximum(np.abs(ly) - half[1], 0.0))  # to the +x face
    angle = np.abs(q[..., 2])  # the +x face normal turned by θ vs the sensed +x normal
    ll = -0.5 * (d / 0.005) ** 2 - 0.5 * (angle / 0.5236) ** 2
    r = update(b, ll, NONE, NONE, COM, PARAMS)
    post = r.belief
    consistent = d < 0.01  # the +x face within 2 σ of the contact
    assert b.mass_within(consistent) < 0.4
    assert post.mass_within(consistent) > 0.9
    assert post.mean()[0] == pytest.approx(-0.01, abs=0.003)
    sx, sy = np.sqrt(np.diag(post.cov()))[:2]
    assert sx < 0.006 and sy > 0.015  # x is pinned down, y along the face is not
