"""The RockSample generator: a valid model that round-trips and pays what its definition says."""

import numpy as np

from rrg_cli.finite.pomdp_format import read_pomdp, write_pomdp
from rrg_cli.finite.rocksample import DEFAULT_ROCKS_4_4, rocksample


def test_rocksample_4_4(tmp_path):
    m = rocksample()
    assert m.shape == (257, 9, 3)
    assert read_pomdp(write_pomdp(m, tmp_path / "rs.pomdp")).same_as(m)
    K = 16
    # rock 1 at (0, 1): sampling there with all rocks good pays +10 and spoils rock 1 only
    s = (1 * 4 + 0) * K + 0b1111
    assert m.R[4, s] == 10 and m.T[4, s, (1 * 4 + 0) * K + 0b1110] == 1
    assert m.R[4, (1 * 4 + 0) * K + 0b1110] == -10
    assert m.R[4, (0 * 4 + 0) * K] == -100          # no rock at (0, 0)
    # east from the east column exits with +10; checking next to a rock is more reliable
    assert m.R[2, (0 * 4 + 3) * K] == 10 and m.T[2, (0 * 4 + 3) * K, 256] == 1
    near = m.O[5, (1 * 4 + 0) * K + 1, 1]
    far = m.O[5, (3 * 4 + 3) * K + 1, 1]
    assert near == 1.0 and 0.5 < far < near
    assert np.isclose(m.start.sum(), 1) and (m.start > 0).sum() == 16
    assert len(DEFAULT_ROCKS_4_4) == 4


def test_the_zmdp_variant_ends_illegal_moves_and_reads_two_observations():
    m = rocksample(4, ((3, 1), (2, 1), (1, 3), (1, 0)), start=(0, 2), d0=None, variant="zmdp")
    assert m.shape == (257, 9, 2) and m.observations == ("good", "bad")
    K, exit_ = 16, 256
    corner = (0 * 4 + 0) * K                          # (0, 0): south and west are walls
    for a in (1, 3):
        assert m.R[a, corner] == -100 and m.T[a, corner, exit_] == 1
    assert m.R[4, corner] == -100 and m.T[4, corner, exit_] == 1   # sample off a rock
    assert m.O[0, corner, 0] == 1.0                   # moves read good
    on_rock = (1 * 4 + 3) * K + 0b0001                # at rock 0, (3, 1), which is good
    assert np.isclose(m.O[5, on_rock, 0], 1.0) and np.isclose(m.O[6, on_rock, 0], 0.5 * (1 - np.exp(-1)))
    m.validate("zmdp")
