"""Policy graphs: Tiger's known policy (listen until two net observations agree, then open)."""

from pathlib import Path

import numpy as np

from rrg_cli.finite.graph import policy_graph, to_dot, write_graph
from rrg_cli.finite.hsvi import solve_hsvi
from rrg_cli.finite.pomdp_format import read_pomdp

DATA = Path(__file__).parent / "data"


def test_tiger_policy_graph_and_pruning(tmp_path):
    m = read_pomdp(DATA / "tiger.pomdp")
    pol = solve_hsvi(m, epsilon=0.01, timeout=5).policy
    g = policy_graph(m, pol, min_prob=0.01)
    actions = [a for a, _ in g.nodes]
    assert actions[0] == "listen" and sorted(actions) == ["listen"] * 3 + ["open-left", "open-right"]
    # opening resets to the start belief: those arcs return to the root
    opens = [i for i, a in enumerate(actions) if a.startswith("open")]
    assert all(j == 0 for i, j, _, _ in g.edges if i in opens)
    # every node's outgoing arc probabilities sum to one when nothing is pruned
    out = np.zeros(len(g.nodes))
    for i, _, _, p in g.edges:
        out[i] += p
    np.testing.assert_allclose(out, 1.0)
    # a high threshold drops the branches: only the root and its likely children survive
    small = policy_graph(m, pol, min_prob=0.4)
    assert len(small.nodes) < len(g.nodes)
    dot = to_dot(g, "tiger")
    assert dot.count("->") == len(g.edges) and 'n0 [label="listen"' in dot
    info = write_graph(g, tmp_path / "tiger.dot", "tiger")
    assert (tmp_path / "tiger.dot").read_text() == dot
    assert info["png"] is None or Path(info["png"]).exists()
