"""HSVI bounds bracket the exact value; Tiger's known value and first action."""

from pathlib import Path

import numpy as np
import pytest

from rrg_cli.finite.hsvi import blind_lower, fib_upper, qmdp_upper, solve_hsvi
from rrg_cli.finite.pomdp_format import read_pomdp

from exact2 import exact_value_at, exact_values

DATA = Path(__file__).parent / "data"
# the exact-VI error bound at tol 1e-10 is far below this slack
SLACK = 1e-6


@pytest.mark.parametrize("name", ["tiger.pomdp", "chain2.pomdp"])
@pytest.mark.parametrize("opts", [{}, {"batch": 0.0}, {"batch": 0.6, "eps_support": True},
                                  {"select": "hsvi", "zeta": 0.95}, {"seed": 7, "zeta": 0.3}])
def test_bounds_bracket_the_exact_value(name, opts):
    m = read_pomdp(DATA / name)
    exact = exact_value_at(exact_values(m.T, m.O, m.R, m.discount), m.start)
    res = solve_hsvi(m, epsilon=1e-3, timeout=20, **opts)
    assert res.converged
    assert res.lower - SLACK <= exact <= res.upper + SLACK
    assert res.upper - res.lower <= 1e-3
    # the policy's own vectors are achievable values: never above the exact optimum
    assert res.policy.value(m.start) <= exact + SLACK


def test_tiger_value_and_first_action():
    m = read_pomdp(DATA / "tiger.pomdp")
    res = solve_hsvi(m, epsilon=0.01, timeout=5)
    assert abs(res.lower - 19.37) < 0.01 and abs(res.upper - 19.37) < 0.02
    action, info = res.policy.decide(m.start)
    assert m.actions[action] == "listen" and info["action_name"] == "listen"
    # sure of the tiger's side, open the other door
    assert m.actions[res.policy.decide(np.array([1.0, 0.0]))[0]] == "open-right"


def test_initial_bounds_are_bounds():
    m = read_pomdp(DATA / "tiger.pomdp")
    G = exact_values(m.T, m.O, m.R, m.discount)
    beliefs = np.stack([np.linspace(0, 1, 21)[::-1], np.linspace(0, 1, 21)], 1)
    exact = (beliefs @ G.T).max(1)
    low = (beliefs @ blind_lower(m.T, m.R, m.discount).T).max(1)
    qm = qmdp_upper(m.T, m.R, m.discount)
    fib = fib_upper(m.T, m.O, m.R, m.discount, qm, deadline=float("inf"))
    assert np.all(low <= exact + SLACK)
    assert np.all((beliefs @ fib.T).max(1) >= exact - SLACK)
    assert np.all(fib <= qm + 1e-9)


def test_upper_point_pruning_keeps_the_stored_values():
    """After pruning, the sawtooth is still at most v_i at every stored belief, and never tighter."""
    from rrg_cli.finite.hsvi import UpperBound

    rng = np.random.default_rng(3)
    S = 6
    corners = rng.uniform(5, 10, S)
    up = UpperBound(corners)
    beliefs, values = [], []
    for _ in range(120):
        b = rng.dirichlet(np.ones(S) * 0.3) * (rng.random(S) < 0.6)
        if b.sum() == 0:
            continue
        b /= b.sum()
        v = float(b @ corners - rng.uniform(0, 3))
        if up.add(b, v):
            beliefs.append(b)
            values.append(v)
    B, v = np.array(beliefs), np.array(values)
    probe = np.vstack([B, rng.dirichlet(np.ones(S), 50)])
    before = up.values(probe)
    k = up.k
    dropped = up.prune()
    assert dropped > 0 and up.k == k - dropped
    after = up.values(probe)
    assert np.all(after >= before - 1e-9)           # a subset of the points: never tighter
    assert np.all(after[: len(B)] <= v + 1e-9)      # every stored belief keeps its bound


def test_box_bounds_stay_ordered_after_a_short_solve():
    from rrg_cli.finite.abstraction import sample_clusters
    from rrg_cli.finite.config import load_finite_config
    from rrg_cli.finite.stochastic import abstract_model
    from rrg_cli.finite.world import make_world

    cfg = load_finite_config(Path(__file__).resolve().parents[2] / "configs" / "finite" / "box.yaml")
    w = make_world(cfg)
    m = abstract_model(w, cfg, sample_clusters(w, cfg, np.random.default_rng(0))).pomdp
    res = solve_hsvi(m, epsilon=0.01, timeout=2.0)
    assert res.lower <= res.upper
    assert res.policy.value(m.start) <= res.upper + 1e-9
    # the lower bound only ever rises from the blind policies' value
    assert res.lower >= (blind_lower(m.T, m.R, m.discount) @ m.start).max() - 1e-9
    hist = np.array([h[1:] for h in res.history])
    assert np.all(np.diff(hist[:, 0]) >= -1e-9) and np.all(hist[:, 0] <= hist[:, 1] + 1e-9)


def _grid2(n=41):
    p = np.linspace(0, 1, n)
    return np.stack([1 - p, p], 1)


@pytest.mark.parametrize("name", ["tiger.pomdp", "chain2.pomdp"])
@pytest.mark.parametrize("self_loop,eps_support", [(True, False), (False, False), (True, True)])
def test_final_upper_bound_is_above_the_exact_value_everywhere(name, self_loop, eps_support):
    """Per-action sawtooth over the Q vectors, corner sweeps, self-loop solving and the
    ε-support sawtooth (the grid's end points lie outside every interior point's support)
    stay valid at every belief, not only at b₀."""
    m = read_pomdp(DATA / name)
    G = exact_values(m.T, m.O, m.R, m.discount)
    res = solve_hsvi(m, epsilon=1e-3, timeout=20, self_loop=self_loop, eps_support=eps_support)
    B = _grid2()
    exact = (B @ G.T).max(1)
    up = res.upper_bound
    assert np.all(up.values(B) >= exact - SLACK)
    # per-action values bound the exact Q-values too: their max is the value
    assert np.allclose(up.action_values(B).max(1), up.values(B))
    # the vectors keep Q[a, s] ≥ Q*(e_s, a), so their bound alone is valid as well
    assert np.all(up.base(B) >= exact - SLACK)
    assert np.all(res.policy.vectors @ B.T <= exact[None] + SLACK)


def test_self_consistent_backup_solves_a_self_loop_in_closed_form():
    """Two actions that both leave an uninformative belief unchanged: the self-consistent
    backup reaches the exact value from a very loose bound in one step, where a plain backup
    only moves by a factor γ."""
    from rrg_cli.finite.hsvi import Backups, LowerBound, UpperBound, blind_lower

    g = 0.95
    T = np.stack([np.eye(2), np.eye(2)])       # both actions stay put
    O = np.ones((2, 2, 1))                     # and say nothing
    R = np.array([[-1.0, -1.0], [0.0, -3.0]])  # "wait" −1 everywhere; "stop" 0 in s0, −3 in s1
    b = np.array([0.5, 0.5])
    exact = max(R @ b) / (1 - g)               # the belief never changes: the best blind policy
    up = UpperBound(np.full((2, 2), 10.0))         # a valid but very loose Q
    bk = Backups(T, O, R, g)
    ev = bk.evaluate(b, LowerBound(blind_lower(T, R, g), np.arange(2)), up)
    plain = ev["q_up"].max()
    q = bk.self_consistent(b, ev, up, float(up.values(b[None])[0]))
    assert plain > 8.0                          # −1 + 0.95·10
    assert abs(q.max() - exact) < 1e-9          # the fixed point u = max_a R_a·b + γ u
    assert np.all(q >= R @ b / (1 - g) - 1e-9)  # each action's value stays an upper bound


def test_sawtooth_kernel_matches_the_formula():
    """U(x) = max_a min(Q_a·x, min_i Q_a·x + r_i(x)(q_i[a] − Q_a·b_i)) over contained points,
    written out with numpy loops, against the compiled kernel (and the pruning kernel)."""
    from rrg_cli.finite.hsvi import UpperBound

    rng = np.random.default_rng(5)
    A, S = 3, 70  # more than 64 states: the support bit sets span two words
    Q = rng.uniform(0, 10, (A, S))
    up = UpperBound(Q)
    for _ in range(60):
        b = rng.dirichlet(np.ones(S)) * (rng.random(S) < 0.15)
        if (b > 0).sum() < 2:
            continue
        b /= b.sum()
        up.add(b, Q @ b - rng.uniform(0, 4, A))
    X = rng.dirichlet(np.ones(S), 40) * (rng.random((40, S)) < 0.7)
    X = np.vstack([X, up.points()[:10] * 2.0 + 0.01 * (rng.random((10, S)) < 0.3)])

    def reference(x):
        vals = Q @ x
        best = vals.copy()
        for i in range(up.k):
            bi = up.P[i]
            s = bi > 0
            if np.all(x[s] > 0):
                r = np.min(x[s] / bi[s])
                best = np.minimum(best, vals + r * (up.q[i] - Q @ bi))
        return best

    ref = np.array([reference(x) for x in X])
    assert np.allclose(up.action_values(X), ref)
    # pruning: mixtures of two points contain both; some are looser than what the two give
    # there (to be dropped), some tighter (to be kept)
    for t in range(20):
        i, j = rng.choice(up.k, 2, replace=False)
        x = 0.5 * up.P[i] + 0.5 * up.P[j]
        up.add(x, up.action_values(x[None])[0] + (0.01 if t % 2 else -1.0), check=False)
    P, k = up.points().copy(), up.k
    pv = np.empty((k, k))  # the bound at point i from the vectors and point j alone
    for i in range(k):
        for j in range(k):
            s = P[j] > 0
            contained = np.all(P[i][s] > 0)
            r = np.min(P[i][s] / P[j][s]) if contained else 0.0
            pv[i, j] = np.max(Q @ P[i] + r * np.minimum(up.q[j] - Q @ P[j], 0.0))
    np.fill_diagonal(pv, np.inf)
    v = up.q[:k].max(1)
    kept = np.zeros(k, bool)
    for i in np.argsort(v - (P @ Q.T).max(1), kind="stable"):
        kept[i] = not (pv[i, kept] <= v[i] + 1e-12).any()
    assert 0 < kept.sum() < k
    assert up.prune() == k - kept.sum()
    assert {r.tobytes() for r in up.points()} == {r.tobytes() for r in P[kept]}


def test_eps_support_sawtooth_matches_the_formula_and_only_tightens():
    """With a floor, a point whose support reaches states where x is 0 gives
    Q_a·x + r (gap_a + Σ_{x(s)=0} b_i(s)(Q_a(s) − floor_a(s))), r over x's states, when that is
    below Q_a·x; written out with numpy loops against the kernel."""
    from rrg_cli.finite.hsvi import UpperBound

    rng = np.random.default_rng(8)
    A, S = 3, 70
    Q = rng.uniform(0, 10, (A, S))
    floor = Q - rng.uniform(5, 40, (A, S))
    plain, eps = UpperBound(Q), UpperBound(Q, floor)
    for _ in range(60):
        b = rng.dirichlet(np.ones(S)) * (rng.random(S) < 0.15)
        if (b > 0).sum() < 2:
            continue
        b /= b.sum()
        q = Q @ b - rng.uniform(0, 4, A)
        plain.add(b, q)
        eps.add(b, q)
    P = eps.points()
    # beliefs that miss a little of some points' supports
    X = np.vstack([P[:20] + 0.01 * (rng.random((20, S)) < 0.3), rng.dirichlet(np.ones(S), 20)])
    for i in range(20):
        s = np.flatnonzero(P[i] > 0)
        X[i, s[np.argmin(P[i, s])]] = 0.0

    def reference(x):
        vals = Q @ x
        best = vals.copy()
        for i in range(eps.k):
            bi = eps.P[i]
            s = bi > 0
            gap = eps.q[i] - Q @ bi
            if np.all(x[s] > 0):
                best = np.minimum(best, vals + np.min(x[s] / bi[s]) * gap)
                continue
            present = s & (x > 0)
            if not present.any():
                continue
            r = np.min(x[present] / bi[present])
            pen = gap + (np.maximum(Q - floor, 0)[:, s & (x <= 0)] * bi[s & (x <= 0)]).sum(1)
            best = np.minimum(best, np.where(pen < 0, vals + r * pen, vals))
        return best

    ref = np.array([reference(x) for x in X])
    got = eps.action_values(X)
    assert np.allclose(got, ref)
    assert np.all(got <= plain.action_values(X) + 1e-9)
    assert (got < plain.action_values(X) - 1e-6).any()   # the missing-support case does occur


def test_worst_floor_is_below_every_plan_that_starts_with_the_action():
    from rrg_cli.finite.hsvi import worst_lower

    for name in ("tiger.pomdp", "chain2.pomdp"):
        m = read_pomdp(DATA / name)
        floor = worst_lower(m.T, m.R, m.discount)
        # "always a" is such a plan; so is every vector of the exact value function, for its action
        assert np.all(floor <= blind_lower(m.T, m.R, m.discount) + 1e-9)
        assert np.all(floor.min(0) <= exact_values(m.T, m.O, m.R, m.discount).min(0) + 1e-9)
        assert floor.min() >= m.R.min() / (1 - m.discount) - 1e-9


def test_lower_backup_kernel_matches_the_dense_formula():
    """The sparse compiled backup against α_a = R_a + γ T_a Σ_z O_az α_{a,z} with dense numpy."""
    from rrg_cli.finite.hsvi import Backups, LowerBound

    rng = np.random.default_rng(2)
    A, S, Z, n = 3, 9, 5, 12
    T = rng.dirichlet(np.ones(S) * 0.3, (A, S))
    O = rng.dirichlet(np.ones(Z) * 0.3, (A, S)) * (rng.random((A, S, Z)) < 0.6)
    O[..., 0] += 1e-3
    O /= O.sum(-1, keepdims=True)
    R = rng.normal(size=(A, S))
    V = rng.normal(size=(n, S))
    g = 0.9
    bk, low = Backups(T, O, R, g), LowerBound(V, np.zeros(n, int))
    B = rng.dirichlet(np.ones(S) * 0.5, 15) * (rng.random((15, S)) < 0.7)
    B = B[B.sum(1) > 0]
    B /= B.sum(1, keepdims=True)
    alpha, act, value, lb = bk.lower_backups(B, low)
    for j, b in enumerate(B):
        C = (b @ T)[:, None, :] * O.transpose(0, 2, 1)           # (A, Z, S) children
        scores = C @ V.T                                         # (A, Z, n)
        best = np.where(C.sum(-1) > 1e-15, scores.argmax(-1), 0)
        W = np.einsum("azt,azt->at", O.transpose(0, 2, 1), V[best])
        cand = R + g * np.einsum("ast,at->as", T, W)
        a = int(np.argmax(cand @ b))
        assert act[j] == a and np.allclose(alpha[j], cand[a]) and np.isclose(value[j], cand[a] @ b)
        assert np.allclose(lb[j], np.where(C.sum(-1) > 1e-15, scores.max(-1), 0.0))


def test_sweeps_keep_the_bounds_around_the_exact_value():
    """With ε = 0 the solver runs to its time limit; sweeps from the start (most of the time)
    must leave lower ≤ V* ≤ upper at b₀ and the upper bound above V* at every belief."""
    m = read_pomdp(DATA / "tiger.pomdp")
    G = exact_values(m.T, m.O, m.R, m.discount)
    res = solve_hsvi(m, epsilon=0.0, timeout=1.5, tree_sweeps=True, tree_start=0.0)
    assert res.sweep_backups > 0
    exact = exact_value_at(G, m.start)
    assert res.lower - SLACK <= exact <= res.upper + SLACK
    beliefs = np.stack([np.linspace(0, 1, 41)[::-1], np.linspace(0, 1, 41)], 1)
    assert np.all(res.upper_bound.values(beliefs) >= (beliefs @ G.T).max(1) - SLACK)


def test_batched_upper_q_matches_the_one_belief_backup():
    """Backups.upper_q (chunked, on threads) gives each belief's upper Q-values as evaluate does,
    and the greedy children it returns are normalised children of the greedy action."""
    from rrg_cli.finite.hsvi import Backups, LowerBound, UpperBound

    rng = np.random.default_rng(11)
    A, S, Z, g = 3, 7, 4, 0.9
    T = rng.dirichlet(np.ones(S), (A, S)) * (rng.random((A, S, S)) < 0.5)
    T[..., 0] += 1e-3
    T /= T.sum(-1, keepdims=True)
    O = rng.dirichlet(np.ones(Z), (A, S)) * (rng.random((A, S, Z)) < 0.6)
    O[..., 0] += 1e-3
    O /= O.sum(-1, keepdims=True)
    R = rng.uniform(-5, 5, (A, S))
    up = UpperBound(qmdp_upper(T, R, g))
    for _ in range(20):
        b = rng.dirichlet(np.ones(S)) * (rng.random(S) < 0.6)
        if b.sum() > 0:
            up.add(b / b.sum(), up.action_values((b / b.sum())[None])[0] - rng.uniform(0, 1, A))
    bk = Backups(T, O, R, g, threads=2)
    lower = LowerBound(blind_lower(T, R, g), np.arange(A))
    gap = up.q[: up.k] - up.qb[: up.k]
    wide = rng.dirichlet(np.ones(S), 300)             # 300 rows: three chunks, two threads
    narrow = np.zeros((300, S))                       # two states each: the compiled sparse path
    for j in range(300):
        narrow[j, rng.choice(S, 2, replace=False)] = rng.dirichlet(np.ones(2))
    assert not up.lists_pay(wide, gap) and up.lists_pay(narrow, gap)
    for B in (wide, narrow):
        q, X, w = bk.upper_q(B, up, np.ones(len(B)), 0.0)
        for j in range(0, 300, 37):
            assert np.allclose(q[j], bk.evaluate(B[j], lower, up)["q_up"])
        assert np.allclose(bk.upper_q(B, up), q)
        assert np.allclose(X.sum(1), 1.0) and np.all(w > 0)
        assert len(X) == sum(int((bk.children(B[j])[1][int(np.argmax(q[j]))] > 1e-15).sum()) for j in range(300))
        picked = 0
        for j in range(300):   # each greedy child in order: its belief and its reach
            a = int(np.argmax(q[j]))
            P, pz = bk.children(B[j])
            for z in np.flatnonzero(pz[a] > 1e-15):
                assert np.allclose(X[picked], P[a, z] / pz[a, z]) and np.isclose(w[picked], pz[a, z])
                picked += 1


def test_a_corner_point_keeps_the_points_vector_values():
    """Adding a corner lowers one column of Q; the points' Q·b_i (qb) follow it exactly."""
    from rrg_cli.finite.hsvi import UpperBound

    rng = np.random.default_rng(3)
    A, S = 3, 6
    up = UpperBound(rng.uniform(5, 10, (A, S)))
    for _ in range(12):
        b = rng.dirichlet(np.ones(S)) * (rng.random(S) < 0.7)
        if b.sum() > 0:
            up.add(b / b.sum(), up.action_values((b / b.sum())[None])[0] - 1.0)
    assert up.add(np.eye(S)[2], up.Q[:, 2] - rng.uniform(0.5, 1.0, A))
    assert np.allclose(up.qb[: up.k], up.P[: up.k] @ up.Q.T)


def test_the_upper_bound_stays_valid_while_threads_change_it():
    """Readers on other threads never see a torn bound: with per-action linear values f_a
    (convex, so any sawtooth over points q_i ≥ f_a(b_i) and vectors Q ≥ f_a(e_s) bounds them),
    a writer adds points and corners and prunes while readers check U_a(x) ≥ f_a(x)."""
    import threading

    from rrg_cli.finite.hsvi import UpperBound

    rng = np.random.default_rng(5)
    A, S = 3, 12
    F = rng.uniform(-5, 5, (A, S))                       # f_a(x) = F_a·x
    up = UpperBound(F + 20.0)

    def belief(r):
        b = r.dirichlet(np.ones(S)) * (r.random(S) < 0.4)
        return b / b.sum() if b.sum() > 0 else np.eye(S)[0]

    stop, bad = threading.Event(), []

    def reader(seed):
        r = np.random.default_rng(seed)
        while not stop.is_set():
            X = np.stack([belief(r) for _ in range(256)])
            if np.any(up.action_values(X) < X @ F.T - 1e-9):
                bad.append(seed)

    readers = [threading.Thread(target=reader, args=(i,)) for i in range(2)]
    for t in readers:
        t.start()
    for i in range(3000):
        b = belief(rng)
        up.add(b, F @ b + rng.uniform(0, 0.5, A), check=False)
        if i % 3 == 0:
            s = rng.integers(S)
            up.add(np.eye(S)[s], F[:, s] + rng.uniform(0, 20.0 * (1 - i / 3000), A))
        if i % 500 == 499:
            up.prune()
    stop.set()
    for t in readers:
        t.join()
    assert not bad and up.k > 0
