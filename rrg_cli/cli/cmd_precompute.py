"""``rrg precompute``: Ω matrices and observation clusters for an object's WRTs (ch. 3)."""

from __future__ import annotations

from dataclasses import asdict
from typing import Optional

import typer
from rich.table import Table

from ..core.errors import ConfigError
from ..core.object_config import list_objects, load_object
from .output import console, emit_json, progress

UNCERTAINTY_HELP = "Uncertainty preset: high (σ 5 cm, 30°) or low (σ 1 cm, 3°)."


def _check_level(level: str) -> str:
    if level not in ("high", "low"):
        raise ConfigError(f"--uncertainty '{level}' is not a preset; use 'high' or 'low'.")
    return level


def precompute(
    object_name: Optional[str] = typer.Option(None, "--object", help="Object name or path (default: all ten)."),
    uncertainty: str = typer.Option("high", "--uncertainty", help=UNCERTAINTY_HELP),
    wrt: Optional[list[str]] = typer.Option(None, "--wrt", help="Only this WRT (repeatable)."),
    force: bool = typer.Option(False, "--force", help="Recompute even if the cache is valid."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object on stdout."),
) -> None:
    """Simulate every WRT over the belief grid and cluster its observations (cached)."""
    level = _check_level(uncertainty)
    names = [object_name] if object_name else list_objects()
    if not names:
        raise ConfigError("no objects found under objects/; add objects/<name>/object.yaml.")
    cfgs = [load_object(name) for name in names]  # every YAML error before the (slow) imports below
    from ..backends import precompute_collision
    from ..wrt.precompute import precompute_object

    results = []
    for cfg in cfgs:
        wrts = wrt or [w.name for w in cfg.wrts]
        with progress(enabled=not json_out) as bar:
            tasks = {w: bar.add_task(f"{cfg.name} {w}", total=1) for w in wrts}
            hulls = bar.add_task(f"{cfg.name} collision hulls", total=1)

            def on_step(w, state):
                bar.update(tasks[w], description=f"{cfg.name} {w} ({state})")

            records = precompute_object(cfg, level, wrts, force=force, on_step=on_step)
            for r in records:
                bar.update(tasks[r.wrt], completed=1, description=f"{cfg.name} {r.wrt}")
            collision = precompute_collision(cfg)  # the PyBullet world's convex pieces
            bar.update(hulls, completed=1)
        results.append({
            "object": cfg.name, "uncertainty": level,
            "artifacts": [_artifact(r) for r in records if not r.skipped],
            # left out of planning (warned on stderr): they never touch the object
            "skipped_wrts": [{"wrt": r.wrt, "reason": r.skipped} for r in records if r.skipped],
            "collision": asdict(collision),
        })
        if not json_out:
            _print_table(results[-1])
    if json_out:
        emit_json(results[0] if object_name else results)


def _artifact(record) -> dict:
    return {k: v for k, v in asdict(record).items() if k != "skipped"}


def _print_table(result: dict) -> None:
    t = Table(title=f"{result['object']} ({result['uncertainty']} uncertainty)")
    for col in ("WRT", "kind", "cells", "clusters: initial", "pruned", "final", "cached", "seconds"):
        t.add_column(col)
    for a in result["artifacts"]:
        t.add_row(a["wrt"], a["kind"], f"{a['cells']:,}", str(a["clusters_initial"]), str(a["clusters_pruned"]),
                  str(a["clusters_final"]), "yes" if a["cached"] else "no", f"{a['seconds']:.2f}")
    console.print(t)
    for skip in result["skipped_wrts"]:
        console.print(f"[yellow]left out of planning:[/] {skip['wrt']}: {skip['reason']}")
    c = result["collision"]
    console.print(f"collision hulls: {c['hulls']} ({'convex mesh, none needed' if c['path'] is None else c['path']}"
                  f"{', cached' if c['cached'] else ''})")
    if all(a["cached"] for a in result["artifacts"]) and result["collision"]["cached"]:
        console.print("[green]Nothing to do:[/] every artifact is up to date.")


def register(app: typer.Typer) -> None:
    app.command("precompute")(precompute)
