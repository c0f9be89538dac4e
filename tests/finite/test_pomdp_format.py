"""The .pomdp reader/writer: every grammar form, round trips, errors with line numbers."""

from pathlib import Path

import numpy as np
import pytest

from rrg_cli.core.errors import ModelError
from rrg_cli.finite.pomdp_format import format_pomdp, parse_pomdp, read_pomdp, write_pomdp

DATA = Path(__file__).parent / "data"


def test_tiger_reads_as_published():
    m = read_pomdp(DATA / "tiger.pomdp")
    assert m.states == ("tiger-left", "tiger-right")
    assert m.actions == ("listen", "open-left", "open-right")
    assert m.discount == 0.95
    np.testing.assert_allclose(m.T[0], np.eye(2))
    np.testing.assert_allclose(m.T[1], 0.5)
    np.testing.assert_allclose(m.O[0], [[0.85, 0.15], [0.15, 0.85]])
    np.testing.assert_allclose(m.R, [[-1, -1], [-100, 10], [10, -100]])
    np.testing.assert_allclose(m.start, [0.5, 0.5])
    assert m.R_full is None


def test_every_form_gives_the_right_numbers():
    m = read_pomdp(DATA / "forms.pomdp")
    assert m.states == ("0", "1", "2") and m.observations == ("0", "1")
    assert m.discount == 0.5
    np.testing.assert_allclose(m.start, [0.5, 0, 0.5])                 # start include
    np.testing.assert_allclose(m.T[0], np.eye(3))                      # identity
    np.testing.assert_allclose(m.T[1], np.full((3, 3), 1 / 3))         # uniform matrix
    np.testing.assert_allclose(m.T[2], [[0.5, 0, 0.5],                 # reset row = start
                                        [0, 0.25, 0.75],               # explicit row
                                        [0.2, 0.2, 0.6]])              # wildcard then override
    np.testing.assert_allclose(m.O[0], [[1, 0], [0, 1], [1, 0]])       # matrix, 1.0e0
    np.testing.assert_allclose(m.O[1], [[.5, .5], [.5, .5], [.3, .7]])  # uniform then entries
    np.testing.assert_allclose(m.O[2], 0.5)
    R4 = m.R_full
    assert R4 is not None                                               # rewards depend on s', o
    # values: cost → rewards are negated
    assert R4[0, 0, 0, 0] == -1
    np.testing.assert_allclose(R4[0, 1], -np.array([[1, 2], [3, 4], [5, 6]]))  # R matrix
    np.testing.assert_allclose(R4[1, 0, 2], [-7, -8])                   # R row
    assert R4[2, 2, 1, 1] == -9 and R4[2, 2, 1, 0] == -1               # single entry
    # the expected reward folds in T and O
    assert m.R[0, 1] == pytest.approx(-(1 * 1 + 4 * 1 + 5 * 1) * 0 - 4)  # identity: s'=1, O=(0,1)


@pytest.mark.parametrize("line", (DATA / "start_forms.txt").read_text().splitlines())
def test_every_start_form(line):
    spec, expected = line.split("|")
    text = f"discount: 0.9\nstates: s0 s1 s2\nactions: 1\nobservations: 1\n{spec}\nT: * identity\nO: * uniform\n"
    m = parse_pomdp(text)
    np.testing.assert_allclose(m.start, [float(x) for x in expected.split()], atol=1e-9)


@pytest.mark.parametrize("name", ["tiger.pomdp", "chain2.pomdp", "forms.pomdp"])
def test_round_trip(tmp_path, name):
    m = read_pomdp(DATA / name)
    out = write_pomdp(m, tmp_path / name)
    again = read_pomdp(out)
    assert m.same_as(again)
    assert format_pomdp(again) == format_pomdp(m)


def test_round_trip_of_a_random_dense_model(tmp_path):
    rng = np.random.default_rng(3)
    text = ["discount: 0.9", "states: 6", "actions: 3", "observations: 4", "start: uniform"]
    for a in range(3):
        for s in range(6):
            p = rng.dirichlet(np.ones(6))
            text += [f"T: {a} : {s}", " ".join(repr(float(x)) for x in p)]
            q = rng.dirichlet(np.ones(4))
            text += [f"O: {a} : {s}", " ".join(repr(float(x)) for x in q)]
            text.append(f"R: {a} : {s} : * : * {rng.normal():.17g}")
    m = parse_pomdp("\n".join(text))
    again = read_pomdp(write_pomdp(m, tmp_path / "r.pomdp"))
    assert m.same_as(again, atol=1e-12)


@pytest.mark.parametrize("body, line, words", [
    ("discount: 0.9\nstates: 2\nactions: 1\nobservations: 1\nT: 0 : 0 : 0 1\nT: 0 : 1 : 0 0.5\nO: * uniform\n", 6, "sums to 0.5"),
    ("discount: 0.9\nstates: 2\nactions: 1\nobservations: 1\nT: 0 identity\nO: 0 : 7 : 0 1\n", 6, "out of range"),
    ("discount: 0.9\nstates: a b\nactions: 1\nobservations: 1\nT: 0 identity\nO: 0 : c : 0 1\n", 6, "unknown state"),
    ("discount: 0.9\nstates: 2\nactions: 1\nobservations: 1\nT: 0\n1 0 0\nO: * uniform\n", 5, "needs 4 number"),
    ("discount: 0.9\nstates: 2\nactions: 1\nobservations: 1\n\nT: 0 identity\nO: 0 : 0 : 0 x1 ?\n", 7, "unexpected character"),
    ("discount: 1.5\nstates: 2\n", 1, "discount"),
    ("discount: 0.9\nstates: 2\nactions: 1\nobservations: 1\nT: 0 identity\nO: 0 identity\n", 6, "not allowed"),
    ("discount: 0.9\nstates: 2\nactions: 1\nobservations: 1\nfoo: 3\n", 5, "unexpected 'foo'"),
    ("discount: 0.9\nstates: 2\nactions: 1\nobservations: 1\nstart: 0.5 0.6\n", 5, "sum to 1.1"),
])
def test_malformed_file_names_file_and_line(tmp_path, body, line, words):
    path = tmp_path / "bad.pomdp"
    path.write_text(body)
    with pytest.raises(ModelError) as err:
        read_pomdp(path)
    msg = str(err.value)
    assert str(path) in msg and f"line {line}:" in msg and words in msg


def test_missing_file_is_a_model_error(tmp_path):
    with pytest.raises(ModelError, match="file not found"):
        read_pomdp(tmp_path / "nope.pomdp")


def _uniform_text(S: int, t_spec: str) -> str:
    return (f"discount: 0.95\nstates: {S}\nactions: 2\nobservations: 2\nstart: uniform\n"
            f"T: * {t_spec}\nO: * uniform\nR: * : * : * : * 1\n")


def test_a_12000_state_uniform_model_parses_sparse_in_bounded_memory():
    import tracemalloc

    tracemalloc.start()
    m = parse_pomdp(_uniform_text(12_000, "identity"))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert m.shape == (12_000, 2, 2)
    assert m.nnz == (2 * 12_000, 2 * 2 * 12_000)   # identity and uniform rows, never dense S × S
    assert peak < 40e6                             # dense T alone would be 2.3 GB
    assert m.Ts[1][5, 5] == 1.0 and m.Os[0][7, 1] == 0.5


def test_a_12000_state_uniform_transition_is_refused_before_allocation():
    import tracemalloc

    tracemalloc.start()
    with pytest.raises(ModelError) as err:
        parse_pomdp(_uniform_text(12_000, "uniform"), "big.pomdp")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    msg = str(err.value)
    assert msg.startswith("big.pomdp:") and "--max-memory" in msg and "288,048,000 nonzero" in msg
    assert peak < 40e6


def test_the_memory_limit_is_configurable():
    text = _uniform_text(2_000, "uniform")   # 8M transition entries
    with pytest.raises(ModelError, match="over the limit of 0.5 GB"):
        parse_pomdp(text, max_bytes=int(0.5e9))
    m = parse_pomdp(text, max_bytes=int(3e9))
    assert m.nnz[0] == 2 * 2_000 ** 2


def test_a_model_pickles_and_copies_and_stays_immutable():
    import copy
    import pickle

    m = read_pomdp(DATA / "forms.pomdp")
    for again in (pickle.loads(pickle.dumps(m)), copy.deepcopy(m)):
        assert again.same_as(m) and again.meta == m.meta
    with pytest.raises(AttributeError):
        m.discount = 0.1
