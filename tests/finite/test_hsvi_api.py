"""The solver API (HSVISolver, solve, solve_info, warm_up), sparse against dense models, the time
limit, threads, and the policy's files and simulation."""

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from rrg_cli.core.errors import ModelError
from rrg_cli.finite.hsvi import (AlphaPolicy, Backups, HSVISolver, LowerBound, UpperBound, blind_lower, fib_upper,
                                 free_cores, qmdp_upper, read_policy, simulate, solve, solve_info, warm_up,
                                 worst_lower, write_policy)
from rrg_cli.finite.pomdp import POMDP
from rrg_cli.finite.pomdp_format import read_pomdp

from exact2 import exact_value_at, exact_values

DATA = Path(__file__).parent / "data"


def random_model(S=9, A=3, Z=4, seed=5, gamma=0.9, density=0.4):
    rng = np.random.default_rng(seed)
    T = rng.dirichlet(np.ones(S), (A, S)) * (rng.random((A, S, S)) < density)
    T[np.arange(A)[:, None], np.arange(S)[None], rng.integers(0, S, (A, S))] += 0.05  # no empty row
    T /= T.sum(-1, keepdims=True)
    O = rng.dirichlet(np.ones(Z), (A, S)) * (rng.random((A, S, Z)) < 0.6)
    O[..., 0] += 1e-2
    O /= O.sum(-1, keepdims=True)
    R = rng.uniform(-5, 5, (A, S))
    return T, O, R, gamma


def test_sparse_and_dense_inputs_give_the_same_bounds_and_backups():
    T, O, R, g = random_model()
    Ts, Os = [sp.csr_matrix(t) for t in T], [sp.csr_matrix(o) for o in O]
    np.testing.assert_allclose(blind_lower(T, R, g), blind_lower(Ts, R, g))
    qd, qs = qmdp_upper(T, R, g), qmdp_upper(Ts, R, g)
    np.testing.assert_allclose(qd, qs)
    np.testing.assert_allclose(fib_upper(T, O, R, g, qd), fib_upper(Ts, Os, R, g, qs))
    np.testing.assert_allclose(worst_lower(T, R, g), worst_lower(Ts, R, g))
    b = np.random.default_rng(1).dirichlet(np.ones(T.shape[1]))
    evs = []
    for TT, OO in ((T, O), (Ts, Os)):
        bk = Backups(TT, OO, R, g)
        evs.append(bk.evaluate(b, LowerBound(blind_lower(T, R, g), np.arange(3)), UpperBound(qd)))
    for key in ("P", "pz", "ub", "lb", "q_up", "alpha", "v_lo"):
        np.testing.assert_allclose(evs[0][key], evs[1][key])
    # the value iteration's fixed point: the blind policies' values solve α_a = R_a + γ T_a α_a
    alpha = blind_lower(Ts, R, g)
    for a in range(3):
        np.testing.assert_allclose(alpha[a], np.linalg.solve(np.eye(len(b)) - g * T[a], R[a]), atol=1e-6)


def test_a_model_from_dense_arrays_and_one_from_sparse_matrices_solve_alike():
    T, O, R, g = random_model(S=2, seed=2, density=0.5)   # two states: exact2 gives V*
    start = np.array([0.3, 0.7])
    dense = POMDP(tuple("ab"), ("x", "y", "z"), ("o0", "o1", "o2", "o3"), T, O, R, g, start)
    sparse = POMDP(tuple("ab"), ("x", "y", "z"), ("o0", "o1", "o2", "o3"),
                   [sp.csr_matrix(t) for t in T], [sp.csr_matrix(o) for o in O], R, g, start)
    assert dense.same_as(sparse)
    exact = exact_value_at(exact_values(T, O, R, g), start)
    for m in (dense, sparse):
        _, res = solve_info(HSVISolver(epsilon=1e-3, timeout=20, threads=1), m)
        assert res.converged and res.lower - 1e-6 <= exact <= res.upper + 1e-6


def test_the_api_with_non_default_options():
    m = read_pomdp(DATA / "tiger.pomdp")
    opts = HSVISolver(epsilon=0.05, timeout=10, select="hsvi", zeta=0.9, batch=0.0, tree_sweeps=False,
                      self_loop=False, sweep=False, threads=1, seed=3, warm=False)
    with pytest.raises(AttributeError):
        opts.epsilon = 1.0                                    # frozen
    warm_up()
    policy = solve(opts, m)
    assert isinstance(policy, AlphaPolicy)
    assert m.actions[policy.decide(m.start)[0]] == "listen"
    policy2, res = solve_info(opts, m)
    assert res.threads == 1 and res.sweep_backups == 0 and res.upper - res.lower <= 0.05
    exact = exact_value_at(exact_values(m.T, m.O, m.R, m.discount), m.start)
    assert res.lower - 1e-6 <= exact <= res.upper + 1e-6
    assert policy2.value(m.start) <= exact + 1e-6


@pytest.mark.parametrize("bad", [{"select": "max"}, {"timeout": 0.0}, {"threads": 0}])
def test_bad_options_are_one_sentence_errors(bad):
    with pytest.raises(ModelError) as err:
        HSVISolver(**bad)
    assert str(err.value).endswith(".") and ";" in str(err.value)


def test_two_threads_keep_the_bounds_around_the_exact_value():
    m = read_pomdp(DATA / "chain2.pomdp")
    _, res = solve_info(HSVISolver(epsilon=0.0, timeout=1.0, threads=2, tree_start=0.0), m)
    exact = exact_value_at(exact_values(m.T, m.O, m.R, m.discount), m.start)
    assert res.threads == 2 and res.sweep_backups > 0
    assert res.lower - 1e-6 <= exact <= res.upper + 1e-6


def test_free_cores_is_between_one_and_the_affinity_set():
    import os

    assert 1 <= free_cores() <= len(os.sched_getaffinity(0))


def slow_start_model(S=3000, A=8, Z=8, gamma=0.99999, seed=0):
    """Five successors a state and a discount of 0.99999: value iteration to 1e-9 alone (QMDP,
    then FIB, then the blind policies) would run for minutes."""
    rng = np.random.default_rng(seed)
    rows = np.repeat(np.arange(S), 5)
    Ts = []
    for _ in range(A):
        cols = rng.integers(0, S, 5 * S)
        Ts.append(sp.csr_matrix((rng.dirichlet(np.ones(5), S).ravel(), (rows, cols)), shape=(S, S)))
    O = rng.dirichlet(np.ones(Z), (A, S))
    R = rng.uniform(-1, 1, (A, S))
    return POMDP(tuple(map(str, range(S))), tuple(map(str, range(A))), tuple(map(str, range(Z))), Ts,
                 [sp.csr_matrix(o) for o in O], R, gamma, np.full(S, 1 / S))


def test_the_time_limit_holds_when_the_initial_bounds_alone_take_longer():
    m = slow_start_model()
    warm_up()
    _, res = solve_info(HSVISolver(timeout=1.0, threads=1), m)
    # the initial bounds are cut short and still bounds: the blind value is at least R_min/(1 − γ)
    assert not res.converged
    assert -1 / (1 - m.discount) - 1e-6 <= res.lower <= res.upper <= 1 / (1 - m.discount) + 1e-6
    assert res.seconds < 2.0  # 1 s asked; unbounded, QMDP alone runs for minutes


@pytest.mark.parametrize("ext", [".policy", ".h5"])
def test_the_policy_file_round_trips_through_the_reader(tmp_path, ext):
    m = read_pomdp(DATA / "tiger.pomdp")
    policy = solve(HSVISolver(epsilon=0.01, timeout=5, threads=1), m)
    path = write_policy(policy, tmp_path / f"tiger{ext}", "tiger.pomdp")
    again = read_policy(path, m.actions)
    np.testing.assert_array_equal(again.vectors, policy.vectors)   # repr() keeps every bit
    np.testing.assert_array_equal(again.actions, policy.actions)
    assert again.action_names == m.actions
    if ext == ".policy":
        text = path.read_text()
        assert '<AlphaVector vectorLength="2" numObsValue="1"' in text
        assert text.count("<Vector action=") == len(policy.vectors)


def test_the_policy_reader_takes_sarsop_sparse_vectors(tmp_path):
    path = tmp_path / "s.policy"
    path.write_text('<?xml version="1.0" encoding="ISO-8859-1"?>\n<Policy version="0.1" type="value" model="m">\n'
                    '<AlphaVector vectorLength="3" numObsValue="1" numVectors="2">\n'
                    '<Vector action="1" obsValue="0">1 2 3 </Vector>\n'
                    '<SparseVector action="0" obsValue="0"><Entry>2 -4.5</Entry></SparseVector>\n'
                    '</AlphaVector>\n</Policy>\n')
    p = read_policy(path)
    np.testing.assert_array_equal(p.vectors, [[1, 2, 3], [0, 0, -4.5]])
    np.testing.assert_array_equal(p.actions, [1, 0])


def test_an_unknown_policy_extension_is_refused(tmp_path):
    policy = AlphaPolicy(np.zeros((1, 2)), np.zeros(1, np.int64), ("a",))
    with pytest.raises(ModelError, match=r"\.policy \(SARSOP XML\) or \.h5"):
        write_policy(policy, tmp_path / "p.txt")


def test_simulated_reward_of_tigers_policy_brackets_its_value():
    m = read_pomdp(DATA / "tiger.pomdp")
    policy = solve(HSVISolver(epsilon=0.01, timeout=5, threads=1), m)
    out = simulate(policy, m, 2000, seed=4)
    exact = exact_value_at(exact_values(m.T, m.O, m.R, m.discount), m.start)
    lo, hi = out["ci95"]
    assert lo < exact < hi and hi - lo < 4.0
    assert out["runs"] == 2000 and out["horizon"] > 100
    # a worse policy (always listen: −1 a step, −20 in all) simulates far below
    listen = simulate(AlphaPolicy(np.zeros((1, 2)), np.zeros(1, np.int64), m.actions), m, 200, seed=4)
    assert abs(listen["mean"] + 20) < 0.1 and listen["ci95"][1] < lo


def test_a_memory_cap_on_the_points_keeps_valid_bounds():
    m = read_pomdp(DATA / "tiger.pomdp")
    _, res = solve_info(HSVISolver(epsilon=0.0, timeout=1.0, threads=1, max_memory=1.0), m)  # 64 points
    exact = exact_value_at(exact_values(m.T, m.O, m.R, m.discount), m.start)
    assert res.upper_bound.max_points == 64 and res.upper_points <= 64
    assert res.lower - 1e-6 <= exact <= res.upper + 1e-6
    up = UpperBound(np.full((3, 2), 100.0), max_bytes=1.0)
    added = sum(up.add(np.array([p, 1 - p]), np.full(3, 90.0 - p), check=False) for p in np.linspace(0.01, 0.99, 100))
    assert added == 64 and up.k == 64
