"""Policy graphs (Figs 2-8, 2-12): nodes are actions at beliefs, arcs are observations.

The graph unrolls the alpha-vector policy from the start belief with the Bayes filter; beliefs
that coincide (to 1e-9) share a node, so a deterministic policy folds into a small graph. Arcs
whose path probability falls below ``min_prob`` are dropped (as for Fig. 2-12, "remove any paths
with probability less than 0.01"), which leaves some nodes without descendants.
"""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import ModelError
from .hsvi import AlphaPolicy
from .pomdp import POMDP


@dataclass(frozen=True)
class PolicyGraph:
    """nodes: (action name, path probability) per node; edges: (from, to, observation, P(o | b, a))."""

    nodes: tuple[tuple[str, float], ...]
    edges: tuple[tuple[int, int, str, float], ...]


def policy_graph(model: POMDP, policy: AlphaPolicy, min_prob: float = 0.01, max_nodes: int = 500,
                 start: np.ndarray | None = None, terminal: tuple[str, ...] = ("lift",)) -> PolicyGraph:
    """Unroll ``policy`` from ``start`` (default the model's), breadth first, up to ``max_nodes``.

    A node's probability is the probability mass that reaches it along the kept arcs (in a
    cyclic graph, the expected number of visits); ``terminal`` actions end a branch.
    """
    b0 = np.asarray(model.start if start is None else start, float)
    index: dict[bytes, int] = {}
    nodes: list[list] = []   # [action, probability]
    edges: list[tuple[int, int, str, float]] = []
    queue: list[tuple[int, np.ndarray]] = []

    def node(b: np.ndarray, p: float) -> tuple[int, bool]:
        key = np.round(b, 9).tobytes()
        j = index.get(key)
        if j is not None:
            nodes[j][1] += p
            return j, False
        a, _ = policy.decide(b)
        index[key] = len(nodes)
        nodes.append([model.actions[a], p])
        return len(nodes) - 1, True

    root, _ = node(b0, 1.0)
    queue.append((root, b0))
    head = 0
    while head < len(queue) and len(nodes) < max_nodes:
        i, b = queue[head]
        head += 1
        if nodes[i][0] in terminal:
            continue
        a = model.actions.index(nodes[i][0])
        pred = b @ model.T[a]                       # (S,)
        joint = pred[:, None] * model.O[a]          # (S, Z): P(s', z | b, a)
        pz = joint.sum(0)
        p_here = nodes[i][1]
        for z in np.flatnonzero(pz > 0):
            if p_here * pz[z] < min_prob:
                continue
            child = joint[:, z] / pz[z]
            j, new = node(child, p_here * pz[z])
            edges.append((i, j, model.observations[z], float(pz[z])))
            if new:
                queue.append((j, child))
    return PolicyGraph(tuple((n[0], float(n[1])) for n in nodes), tuple(edges))


def to_dot(g: PolicyGraph, title: str = "policy") -> str:
    """Graphviz DOT text: one box per node (its action), one labelled arc per observation."""
    lines = [f'digraph "{title}" {{', "  rankdir=TB;", '  node [shape=box, fontname="Helvetica"];',
             '  edge [fontname="Helvetica", fontsize=10];']
    for i, (action, p) in enumerate(g.nodes):
        style = ', style="bold"' if i == 0 else ""
        lines.append(f'  n{i} [label="{action}"{style}, tooltip="P={p:.3g}"];')
    for i, j, obs, p in g.edges:
        label = obs.replace("_", ",")
        lines.append(f'  n{i} -> n{j} [label="{label}\\n{p:.2f}"];')
    lines.append("}")
    return "\n".join(lines) + "\n"


def write_graph(g: PolicyGraph, path: Path, title: str = "policy") -> dict:
    """Write ``path`` (.dot) and, when Graphviz's ``dot`` is installed, ``path`` with .png."""
    path = Path(path)
    if path.suffix != ".dot":
        raise ModelError(f"--graph {path}: the policy graph is written as Graphviz DOT; give a file "
                         f"name ending in .dot.")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(to_dot(g, title))
    out = {"dot": str(path), "png": None, "nodes": len(g.nodes), "edges": len(g.edges)}
    exe = shutil.which("dot")
    if exe:
        png = path.with_suffix(".png")
        subprocess.run([exe, "-Tpng", str(path), "-o", str(png)], check=True, capture_output=True)
        out["png"] = str(png)
    return out
