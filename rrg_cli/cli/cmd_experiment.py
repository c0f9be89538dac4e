"""``rrg experiment CONFIG``: an experiment's trials, resumable, on this machine or a Dask cluster."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from ..core.errors import ConfigError
from .output import console, emit_json, progress


def experiment(
    config: Path = typer.Argument(..., help="An experiment YAML, e.g. configs/experiments/fig4_7.yaml."),
    workers: Optional[int] = typer.Option(None, "--workers", min=1, help=(
        "Worker processes on this machine (default: what is free now, the cores minus the other "
        "processes' runnable threads, at least 1).")),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help=(
        "Run on the Dask cluster whose scheduler is at this address (tcp://HOST:PORT) instead.")),
    results: Optional[Path] = typer.Option(None, "--results", help=(
        "Folder of the trial records (default: results/<config name>/).")),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object on stdout."),
) -> None:
    """Run every trial of CONFIG that has no record yet (a killed run resumes where it was)."""
    from ..experiments.config import default_results, load_experiment
    from ..experiments.results import ResultStore
    from ..experiments.summary import summarise
    from ..core.cores import free_cores
    from ..experiments.sweep import run_experiment

    if scheduler and workers is not None:
        raise ConfigError("--workers is for this machine and --scheduler for a Dask cluster; give one of them.")
    exp = load_experiment(config)
    folder = Path(results) if results else default_results(config)
    n = workers or free_cores()
    with progress(enabled=not json_out, eta=True) as bar:
        task = bar.add_task(f"{exp.name}: precompute", total=None)
        where = scheduler or f"{n} worker(s)"
        failed = [0]

        def on_precompute(obj, level):
            bar.update(task, description=f"{exp.name}: precompute {obj} ({level})")

        def on_start(todo):
            bar.update(task, total=todo, description=f"{exp.name} on {where}")

        def on_record(rec):
            failed[0] += rec["status"] != "ok"
            note = f", [red]{failed[0]} failed[/]" if failed[0] else ""
            bar.update(task, advance=1, description=f"{exp.name} on {where}{note}")

        res = run_experiment(exp, folder, n, scheduler, on_precompute, on_start, on_record)
    summary = summarise(ResultStore(folder).records(res.keys))
    payload = {"config": str(config), "trials": res.trials, "ran": res.ran, "reused": res.reused,
               "failed": res.failed, "results": str(folder), "seconds": res.seconds, "summary": summary}
    if json_out:
        emit_json(payload)
        return
    _print_summary(summary)
    console.print(f"{res.trials} trials: {res.ran} ran ({res.failed} failed), {res.reused} reused; "
                  f"{res.seconds:.0f} s; records in {folder}")


def _print_summary(rows: list[dict]) -> None:
    levels = sorted({r["uncertainty"] for r in rows})
    one_level = len(levels) == 1
    # 'declared': the rate of declared success; 'right': the fraction of those that succeeded.
    # Numbers keep their width; on a narrow terminal the names wrap instead.
    t = Table(title="success per setting" + (f" ({levels[0]} uncertainty)" if one_level else ""), box=None,
              padding=(0, 1), pad_edge=False)
    t.add_column("object")
    t.add_column("strategy")
    numbers = ([] if one_level else ["σ"]) + ["δ", "n", "success", "declared", "right", "actions", "s"]
    for col in numbers:
        t.add_column(col, justify="right", no_wrap=True)

    def pct(v):
        return "—" if v is None else f"{100 * v:.0f}%"

    for r in rows:
        label = r["strategy"] + (f" H{r['horizon']}" if r["horizon"] else "") + (
            f" {r['leaf']}" if r["leaf"] not in (None, "success") else "")
        cells = [] if one_level else [r["uncertainty"]]
        cells += ["—" if r["delta"] is None else f"{r['delta']:g}", str(r["trials"]), pct(r["success_rate"]),
                  pct(r["declared_rate"]), pct(r["declared_precision"]),
                  "—" if r["mean_actions"] is None else f"{r['mean_actions']:.1f}",
                  "—" if r["mean_seconds"] is None else f"{r['mean_seconds']:.1f}"]
        t.add_row(r["object"], label, *cells)
    console.print(t)


def register(app: typer.Typer) -> None:
    app.command("experiment")(experiment)
