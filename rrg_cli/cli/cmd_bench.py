"""``rrg bench``: timings of the hot paths, as figures against a reference in the same run."""

from __future__ import annotations

import typer
from rich.table import Table

from .output import console, emit_json

bench_app = typer.Typer(help="Time the hot paths (figures, never pass/fail).", no_args_is_help=True)


def _show(title: str, result: dict) -> None:
    t = Table(title=title)
    t.add_column("measure")
    t.add_column("value", justify="right")
    for k, v in result.items():
        t.add_row(k, f"{v:.4f}" if isinstance(v, float) else str(v))
    console.print(t)


@bench_app.command("precompute")
def bench_precompute_cmd(
    object_name: str = typer.Option("powerdrill", "--object"),
    wrt: str = typer.Option(None, "--wrt", help="Default: the object's goal WRT."),
    repeats: int = typer.Option(3, "--repeats", min=1),
    json_out: bool = typer.Option(False, "--json"),
) -> None:
    """Ω for one WRT on the 24,025-cell grid vs. embree alone casting the same rays."""
    from ..experiments.bench import bench_precompute

    result = bench_precompute(object_name, wrt, "high", repeats)
    emit_json(result) if json_out else _show("rrg bench precompute", result)


@bench_app.command("plan")
def bench_plan_cmd(
    object_name: str = typer.Option("powerdrill", "--object"),
    threads: int = typer.Option(None, "--threads", min=1, max=64,
                                help="Threads valuing the root's branches (default: planner.yaml search.threads)."),
    swept_path: str = typer.Option(None, "--swept-path",
                                   help="deepest or sampled: the belief update's swept path (default: planner.yaml)."),
    json_out: bool = typer.Option(False, "--json"),
) -> None:
    """First-action planning time at H = 1, 2, 3 and one full belief update (high uncertainty)."""
    from ..core.errors import ConfigError
    from ..experiments.bench import bench_plan

    if swept_path is not None and swept_path not in ("deepest", "sampled"):
        raise ConfigError(f"--swept-path '{swept_path}' is unknown; use 'deepest' or 'sampled'.")
    result = bench_plan(object_name, "high", threads=threads, swept_path=swept_path)
    emit_json(result) if json_out else _show("rrg bench plan", result)


def register(app: typer.Typer) -> None:
    app.add_typer(bench_app, name="bench")
