"""``rrg plan``: one forward-search decision from the initial belief (prints the tree, Fig. 4-13)."""

from __future__ import annotations

from typing import Optional

import typer
from rich.table import Table
from rich.tree import Tree

from ..core.errors import ConfigError
from .output import console, emit_json


def _tree(node: dict, label: str, depth: int, max_depth: int = 2) -> Tree:
    t = Tree(label)
    for name, a in sorted(node.get("actions", {}).items(), key=lambda kv: -kv[1]["value"]):
        at = t.add(f"[bold]{name}[/]  value {a['value']:.3f}")
        for br in a["branches"]:
            lab = f"obs cluster {br['cluster']}  p={br['p']:.3f}  value {br['value']:.3f}"
            if "child" in br and depth + 1 < max_depth:
                at.add(_tree(br["child"], lab, depth + 1, max_depth))
            else:
                at.add(lab)
    return t


def plan(
    object_name: str = typer.Option(..., "--object", help="Object name or path."),
    uncertainty: str = typer.Option("high", "--uncertainty", help="high or low."),
    horizon: Optional[int] = typer.Option(None, "--horizon", min=1, max=4, help="Search depth (default: planner.yaml)."),
    leaf: Optional[str] = typer.Option(None, "--leaf", help="Leaf value: success or entropy."),
    strategy: str = typer.Option("rrg-info", "--strategy", help="open-loop, rrg-goal or rrg-info."),
    backend: str = typer.Option("pybullet", "--backend", help="The world whose calibration to plan with."),
    transition: str = typer.Option("auto", "--transition",
                                   help="default, calibrated, or auto (calibrated when 'rrg calibrate' has run)."),
    json_out: bool = typer.Option(False, "--json"),
) -> None:
    """Choose the first WRT for an object from its initial belief."""
    from ..core.object_config import load_object

    if leaf not in (None, "success", "entropy"):
        raise ConfigError(f"--leaf '{leaf}' is not a leaf value; use 'success' or 'entropy'.")
    if uncertainty not in ("high", "low"):
        raise ConfigError(f"--uncertainty '{uncertainty}' is not a preset; use 'high' or 'low'.")
    cfg = load_object(object_name)  # a bad option or YAML is reported before the slow imports below
    from ..experiments.calibrate import resolve_transition
    from ..wrt.loop import initial_belief
    from ..wrt.planner import make_planner, planning_model

    choice = resolve_transition(cfg, backend, transition)
    model = planning_model(cfg, uncertainty, choice.params, goal=choice.goal_of(cfg),
                           transitions=choice.transitions, goal_reliability=choice.goal_reliability)
    planner = make_planner(strategy, model, horizon, leaf)
    belief = initial_belief(cfg, model, uncertainty)
    action, info = planner.decide(belief)
    if action is None:
        raise ConfigError(f"{cfg.path}: no WRT is feasible at the initial estimate {info['mls']}; "
                          f"add a WRT the arm can reach there or move the object's resting_pose.")
    result = {
        "object": cfg.name,
        "action": action,
        "values": info["values"],
        "branches": info["branches"],
        "seconds": info["seconds"],
        "horizon": info["horizon"],
        "nodes": info["nodes"],
        "mls": info["mls"],
        "p_goal": model.success(belief, belief.mls(model.params.belief)),
        "risks": info.get("risks", {}),
        "transition": choice.source,
    }
    if json_out:
        emit_json(result)
        return
    t = Table(title=f"{cfg.name}: first action ({strategy}, H={info['horizon']})")
    for col in ("WRT", "value", "branches (p)"):
        t.add_column(col)
    for name, v in sorted(info["values"].items(), key=lambda kv: -kv[1]):
        mark = " ←" if name == action else ""
        t.add_row(name + mark, f"{v:.4f}", ", ".join(f"{p:.2f}" for p in info["branches"][name]))
    console.print(t)
    if info["tree"]:
        console.print(_tree(info["tree"], "belief", 0))
    console.print(f"chosen: [bold]{action}[/]  nodes {info['nodes']}  {info['seconds']:.3f} s")
    console.print(f"transition model: {choice.source}")


def register(app: typer.Typer) -> None:
    app.command("plan")(plan)
