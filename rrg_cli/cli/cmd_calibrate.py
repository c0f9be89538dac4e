"""``rrg calibrate``: the transition model and goal mask of an object fitted to a world."""

from __future__ import annotations

import typer
from rich.table import Table

from ..core.errors import ConfigError
from ..core.object_config import load_object
from .output import console, emit_json, progress


def calibrate(
    object_name: str = typer.Option(..., "--object", help="Object name or path."),
    backend: str = typer.Option("pybullet", "--backend", help="The world to fit: pybullet or geometric."),
    uncertainty: str = typer.Option("high", "--uncertainty", help="Preset the object's poses are drawn from."),
    trials: int = typer.Option(20, "--trials", min=1, max=10000, help="Executions per WRT."),
    goal_trials: int = typer.Option(160, "--goal-trials", min=1, max=10000,
                                    help="Goal grasps mapping the goal region and one cell beyond."),
    seed: int = typer.Option(0, "--seed", min=0, help="Seeds every pose drawn and the world's noise."),
    force: bool = typer.Option(False, "--force", help="Recalibrate even if the artifact is up to date."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object on stdout."),
) -> None:
    """Run each WRT in the world, fit the transition model to how the object moved, and map the
    goal grasp's real success over the goal region (cached per object and world)."""
    from ..experiments.calibrate import goal_window, run_calibration

    if uncertainty not in ("high", "low"):
        raise ConfigError(f"--uncertainty '{uncertainty}' is not a preset; use 'high' or 'low'.")
    if backend not in ("pybullet", "geometric"):
        raise ConfigError(f"--backend '{backend}' cannot be calibrated here; use 'pybullet' or 'geometric'.")
    cfg = load_object(object_name)
    moving = [w for w in cfg.wrts if w.kind != "reorient"]
    with progress(enabled=not json_out) as bar:
        task = bar.add_task(f"{cfg.name}: WRTs", total=len(moving) * trials + goal_trials)

        def on_step(what: str) -> None:
            bar.update(task, advance=1, description=f"{cfg.name}: {what}")

        run = run_calibration(cfg, backend, uncertainty, trials, goal_trials, seed, force, on_step)
        bar.update(task, completed=len(moving) * trials + goal_trials)
    rec = run.record
    res = rec.result
    payload = {
        "object": cfg.name, "backend": backend, "trials": trials,
        "params": res["params"], "loglik_default": res["loglik_default"], "loglik_fitted": res["loglik_fitted"],
        "goal_agreement": res["goal_agreement"], "seconds": res["seconds"], "artifact": str(rec.path),
        "cached": run.cached, "goal_agreement_nominal": res["goal_agreement_nominal"],
        "goal_scale": res["goal_scale"], "candidates": res["candidates"], "unsensed_moves": res["unsensed_moves"],
        "per_wrt": res.get("per_wrt", {}),
        "goal_reliability": res.get("goal_reliability", {}),
        "goal_window": goal_window(cfg, rec),
    }
    if json_out:
        emit_json(payload)
        return
    t = Table(title=f"{cfg.name} calibrated in {backend} ({'cached' if run.cached else 'fitted now'})")
    t.add_column("measure")
    t.add_column("value", justify="right")
    p = res["params"]
    for k in ("model", "squeeze", "p_bump", "sigma_stay", "sigma_bump", "spread_per_bump", "metres_per_force",
              "radians_per_torque"):
        t.add_row(k, f"{p[k]:.4g}" if isinstance(p[k], float) else str(p[k]))
    t.add_row("log-likelihood per move: default → fitted", f"{res['loglik_default']:.2f} → {res['loglik_fitted']:.2f}")
    t.add_row("moves with pushes / all", f"{res['moves_pushed']} / {res['moves']}")
    t.add_row("unsensed shoves (no push, moved > 5 mm)", str(res["unsensed_moves"]))
    t.add_row("goal agreement: nominal → fitted", f"{res['goal_agreement_nominal']:.2f} → {res['goal_agreement']:.2f}")
    t.add_row("goal tolerance scale (x, y, θ)", ", ".join(f"{v:g}" for v in res["goal_scale"]))
    rel = res.get("goal_reliability", {})
    if rel:
        t.add_row("goal grasp: successes / samples, fitted P(success) at the estimate",
                  f"{rel['successes']} / {rel['samples']}, {rel['at_centre']:.2f}")
    for w, v in res.get("per_wrt", {}).items():
        q = v["params"]
        t.add_row(f"  {w}: p_bump, σ_s, σ_b", f"{q['p_bump']:.2f}, {q['sigma_stay'] * 1000:.1f} mm, {q['sigma_bump'] * 1000:.1f} mm")
        if q.get("align_p", 0.0) > 0:
            t.add_row(f"  {w}: a squeeze lines the object up with the hand (P, at θ)",
                      f"{q['align_p']:.2f}, {q['align_theta']:+.3f} rad")
    win = payload["goal_window"]
    if win:
        b = win["best_rel"]
        t.add_row("goal grasp holds best at e⁻¹·w (x, y, θ)",
                  f"{b[0] * 100:+.1f} cm, {b[1] * 100:+.1f} cm, {b[2]:+.2f} rad: P {win['at_best']:.2f}")
        t.add_row("goal grasp's highest fitted P(success): success declarable", f"{win['peak']:.2f}: "
                  + ("yes" if win["declarable"] else "no"))
    t.add_row("seconds", f"{res['seconds']:.1f}")
    console.print(t)
    console.print(f"artifact: {rec.path}")
    if win and not win["declarable"]:
        rel = res.get("goal_reliability", {})
        console.print(f"The planner can never declare success with this goal grasp: its fitted chance of success "
                      f"peaks at {win['peak']:.2f}, not above 1 − δ (planner.yaml search.delta)"
                      + (f"; it held at {rel['successes']} of {rel['samples']} poses" if rel else "")
                      + ". Make the goal WRT hold over a wider window of poses (or narrow the goal's tolerances "
                      "to where it holds, which the goal map then samples), then recalibrate; until then no trial is "
                      "declared a success: the loop runs the goal grasp, undeclared, once P(G) nears that peak or at "
                      "its last action.")
    if win and win["recentre"]:
        m = win["move_xy"]
        console.print(f"The goal grasp succeeds most often with the object off its estimate (P {win['at_best']:.2f}, "
                      f"{win['at_centre']:.2f} at the estimate): moving the goal WRT's waypoints by "
                      f"({m[0] * 100:+.1f} cm, {m[1] * 100:+.1f} cm) in the object frame"
                      + (f" and turning them {win['turn']:+.2f} rad about its z axis" if abs(win["turn"]) >= 0.01 else "")
                      + " centres it; then recalibrate.")


def register(app: typer.Typer) -> None:
    app.command("calibrate")(calibrate)
