"""``rrg check``: judge an object's WRTs before any precompute (touch, reach, start, §3.10.4)."""

from __future__ import annotations

from contextlib import nullcontext
from pathlib import Path
from typing import Optional

import typer
from rich.markup import escape
from rich.table import Table

from ..core.errors import ConfigError, RrgError
from .output import console, emit_json


class CheckFailed(RrgError):
    """At least one check failed (the report lists them all)."""

    exit_code = 1


def check(
    object_name: str = typer.Option(..., "--object", help="Object name or path."),
    uncertainty: str = typer.Option("high", "--uncertainty", help="The preset whose 95 % region is checked."),
    pictures: Optional[Path] = typer.Option(None, "--pictures", help="Folder for one PNG per WRT "
                                            "(default: runs/check-<object>)."),
    no_pictures: bool = typer.Option(False, "--no-pictures", help="Skip the pictures."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object on stdout."),
) -> None:
    """Check every WRT of an object at its nominal pose and over the belief's 95 % region."""
    from ..core.object_config import load_object

    cfg = load_object(object_name)
    cfg.preset(uncertainty)  # an unknown preset is reported before the slow imports below
    from ..experiments.check import check_object, report_json
    from ..geometry.mesh import load_object_mesh
    from ..report.check_pictures import wrt_picture
    from ..wrt.precompute import object_model

    with console.status(f"checking {cfg.name}…") if not json_out else nullcontext():
        report = check_object(cfg, uncertainty)
        if not no_pictures:
            folder = pictures or Path("runs") / f"check-{cfg.name}"
            mesh, hand = load_object_mesh(cfg), object_model(cfg).hand
            for c in report.wrts:
                try:
                    c.picture = str(wrt_picture(mesh, hand, c, cfg.wrt(c.name), folder / f"{c.name}.png"))
                except OSError as exc:
                    raise ConfigError(f"--pictures {folder}: cannot write the pictures ({exc.strerror}); "
                                      f"give a writable folder or --no-pictures.") from None
    payload = report_json(report)
    if json_out:
        emit_json(payload)
    else:
        _print(report)
    if not report.ok:
        names = sorted({f.wrt or "the WRT set" for f in report.failures})
        raise CheckFailed(f"{cfg.path}: {len(report.failures)} check(s) failed ({', '.join(names)}); fix each as "
                          f"listed above and run 'rrg check --object {object_name}' again.")


def _print(report) -> None:
    t = Table(title=f"{report.object}: WRTs ({report.uncertainty} uncertainty, 95 % region)")
    for col in ("WRT", "kind", "touches", "touch %", "feasible", "feasible %", "start clear m", "pins", "picture"):
        t.add_column(col)
    for w in report.wrts:
        t.add_row(w.name, w.kind, _mark(w.touches), f"{w.touch_fraction:.0%}", _mark(w.feasible),
                  f"{w.feasible_fraction:.0%}", f"{w.start_clearance:+.3f}", ", ".join(w.informs) or "-",
                  w.picture or "")
    console.print(t)
    dims = ", ".join(f"{d.name} {'ok' if d.informed else 'UNINFORMED'} (widest {d.widest:.3f}"
                     f"{'' if d.tolerance is None else f', tol {d.tolerance:g}'})" for d in report.dimensions)
    console.print(f"§3.10.4 information: {dims}")
    console.print(f"goal grasp at the nominal pose (geometric world): {report.goal_outcome}")
    for w in report.warnings:
        console.print(f"[yellow]warning:[/] {escape(w)}")
    for f in report.failures:
        where = f"{f.wrt or 'the set'} ({f.check})"
        console.print(f"[red]FAIL[/] {escape(where)}: {escape(f.reason)}; fix: {escape(f.fix)}.")
    if report.ok:
        console.print(f"[green]all checks pass[/] ({report.seconds:.1f} s)")


def _mark(ok: bool) -> str:
    return "[green]yes[/]" if ok else "[red]NO[/]"


def register(app: typer.Typer) -> None:
    app.command("check")(check)
