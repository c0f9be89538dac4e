"""``rrg wrts suggest``: WRTs generated from the mesh (§3.10.4), optionally written to the YAML."""

from __future__ import annotations

import math
from contextlib import nullcontext
from typing import Optional

import typer
from rich.markup import escape
from rich.table import Table

from ..core.errors import ConfigError
from .output import console, emit_json

wrts_app = typer.Typer(help="Generate WRTs for an object.", no_args_is_help=True)


def _vector(option: str, text: str | None, what: str) -> tuple[float, float, float] | None:
    if text is None:
        return None
    try:
        v = tuple(float(p) for p in text.split(","))
    except ValueError:
        v = ()
    if len(v) != 3 or not all(math.isfinite(c) for c in v):
        raise ConfigError(f"{option} '{text}' is not three numbers; give {what} as x,y,z (object frame, "
                          f"e.g. {option} 0,0,0.135).")
    if option == "--goal-approach" and not sum(c * c for c in v) > 1e-12:
        raise ConfigError(f"--goal-approach '{text}' is not a direction; give the way the palm moves in, e.g. 1,0,0.")
    return v


@wrts_app.command("suggest")
def suggest(
    object_name: str = typer.Option(..., "--object", help="Object name or path."),
    count: int = typer.Option(3, "--count", min=1, max=10, help="How many info WRTs to suggest."),
    seed: int = typer.Option(0, "--seed", help="Seed of the surface sampling."),
    uncertainty: str = typer.Option("high", "--uncertainty", help="The preset whose 95 % region and belief are used."),
    goal_point: Optional[str] = typer.Option(None, "--goal-point", help="Also a goal WRT: the grasp centre x,y,z "
                                             "(object frame, m; e.g. on a handle's axis)."),
    goal_approach: Optional[str] = typer.Option(None, "--goal-approach", help="The goal's approach dx,dy,dz "
                                                "(the way the palm moves in)."),
    write: bool = typer.Option(False, "--write", help="Append the suggestions to the object's YAML "
                               "(the old file kept as object.yaml.bak)."),
    replace_info: bool = typer.Option(False, "--replace-info", help="With --write: first remove the "
                                      "hand-written info and sweep WRTs (the goal and reorient WRTs stay)."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object on stdout."),
) -> None:
    """Suggest info WRTs across nearly parallel face pairs, a sweep, and optionally a goal WRT."""
    from ..core.object_config import load_object

    point = _vector("--goal-point", goal_point, "the grasp centre")
    approach = _vector("--goal-approach", goal_approach, "the approach direction")
    if (point is None) != (approach is None):
        missing = "--goal-approach" if approach is None else "--goal-point"
        raise ConfigError(f"a goal grasp needs both --goal-point and --goal-approach; add {missing}.")
    if replace_info and not write:
        raise ConfigError("--replace-info edits the YAML, so it needs --write; add --write (or drop --replace-info "
                          "to only see the suggestions).")
    cfg = load_object(object_name)
    cfg.preset(uncertainty)
    from ..experiments.suggest import GoalRequest, report_json, suggest as run
    from ..experiments.suggest_write import write_suggestions

    goal = GoalRequest(point, approach) if point is not None else None
    with console.status(f"suggesting WRTs for {cfg.name}…") if not json_out else nullcontext():
        report = run(cfg, count=count, seed=seed, level=uncertainty, goal=goal, replace_info=replace_info)
        if write:
            write_suggestions(cfg, report, replace_info)
    if json_out:
        emit_json(report_json(report))
    else:
        _print(report)


def _print(report) -> None:
    t = Table(title=f"{report.object}: suggested WRTs ({report.uncertainty} uncertainty; {report.pairs} face-pair "
                    f"samples, {report.sites} sites, {report.kept} of {report.candidates} grasps pass)")
    for col in ("WRT", "kind", "faces", "width cm", "info nats", "feasible %", "score"):
        t.add_column(col)
    for s in report.suggested:
        faces = " / ".join(str(f["label"]) for f in s.faces) or "-"
        t.add_row(s.wrt.name, s.wrt.kind, faces, "-" if s.width is None else f"{s.width * 100:.1f}",
                  f"{s.gain:.2f}", f"{s.feasible_fraction:.0%}", f"{s.score:.2f}")
    console.print(t)
    for s in report.suggested:
        console.print(f"[bold]{escape(s.wrt.name)}[/]: {escape(s.comment)}")
    dims = ", ".join(f"{d.name} {'ok' if d.informed else 'UNINFORMED'}" for d in report.dimensions)
    console.print(f"§3.10.4 information with the goal: {dims} ({report.seconds:.1f} s)")
    if report.written:
        gone = f"; removed {', '.join(report.replaced)}" if report.replaced else ""
        console.print(f"[green]written[/] {escape(report.written)} (backup {escape(report.written)}.bak{escape(gone)})")
    else:
        console.print("add them to the object's YAML with --write (--replace-info to drop the hand-written info "
                      "and sweep WRTs first)")


def register(app: typer.Typer) -> None:
    app.add_typer(wrts_app, name="wrts")
