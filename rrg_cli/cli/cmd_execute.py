"""``rrg execute`` and ``rrg grasp``: the on-line loop against a backend (§3.9, §3.11, ch. 4)."""

from __future__ import annotations

import time
from dataclasses import asdict
from pathlib import Path
from typing import Optional

import typer

from ..core.errors import ConfigError, DriverError, RrgError
from .output import console, emit_json

CONNECT_HELP = ("With --backend robot: the driver's address, HOST:PORT or unix:PATH "
                "(docs/robot-protocol.md; e.g. where 'rrg driver serve' listens).")
STEP_KEYS = ("wrt", "contacts", "entropy", "p_goal", "p_grasp", "plan_seconds", "execute_seconds", "update_seconds")


def _parse_pose(text: str | None):
    if text is None:
        return None
    from ..core.pose import Pose2

    try:
        return Pose2.parse(text).array()
    except ValueError:
        raise ConfigError(f"--true-pose '{text}' is not 'x,y,theta' (metres, metres, radians); write it like 0.02,-0.01,0.1.") from None


def _check_gif_path(record: Path | None) -> None:
    """Refuse a --record path that cannot be written before the trial, not after it."""
    if record is None:
        return
    record = Path(record)
    if record.suffix.lower() != ".gif":
        raise ConfigError(f"--record {record} does not end in .gif; give a file name ending in .gif.")
    if record.is_dir():
        raise ConfigError(f"--record {record} is a folder; give a file name ending in .gif.")
    try:
        record.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--record {record}: its folder cannot be created ({exc.strerror}); "
                          f"give a writable path.") from None


def _finish_backend(backend) -> str | None:
    """Close the backend (PyBullet writes its --record GIF then); the failure's reason, or None."""
    close = getattr(backend, "close", None)
    if close is None:
        return None
    try:
        close()
    except (OSError, ValueError) as exc:
        return getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
    return None


def _models(cfg, uncertainty: str, choice):
    """The planning model of ``cfg`` and, for the variable-resolution belief at high uncertainty,
    the one on the low-uncertainty grid's Ω it plans on once the belief is fine."""
    from ..wrt.planner import planning_model

    model = planning_model(cfg, uncertainty, choice.params, goal=choice.goal_of(cfg),
                           transitions=choice.transitions, goal_reliability=choice.goal_reliability)
    fine = (planning_model(cfg, "low", choice.params, goal=choice.goal_of(cfg), coarse=model,
                           transitions=choice.transitions, goal_reliability=choice.goal_reliability)
            if uncertainty == "high" and choice.params.resolution.enabled else None)
    return model, fine


def _link_summary(backend) -> dict:
    """Who answered a robot trial and what talking to it cost."""
    return {"address": str(backend.address), "driver": backend.hello.get("driver"), "world": backend.world,
            "simulator": backend.simulator, **backend.link.stats.summary()}


def run(object_name: str, strategy: str, horizon: Optional[int], backend_name: str, uncertainty: str,
        seed: int, true_pose: Optional[str], gui: bool, record: Optional[Path], json_out: bool,
        out: Optional[Path], pictures: bool = True, transition: str = "auto", delta: Optional[float] = None,
        leaf: Optional[str] = None, connect: Optional[str] = None) -> dict:
    from ..backends import check_connect, make_backend
    from ..core.object_config import load_object
    from ..core.planner_config import load_planner
    from ..experiments.calibrate import resolve_transition
    from ..report.pictures import belief_pictures
    from ..robot.reach import check_true_pose
    from ..store.run_record import RunRecord, new_run_folder, refuse_existing
    from ..wrt.loop import run_trial, sample_true_pose
    from ..wrt.planner import STRATEGIES, default_robot, with_search

    if strategy not in STRATEGIES:
        raise ConfigError(f"--strategy '{strategy}' is unknown; use one of: {', '.join(STRATEGIES)}.")
    if uncertainty not in ("high", "low"):
        raise ConfigError(f"--uncertainty '{uncertainty}' is not a preset; use 'high' or 'low'.")
    if delta is not None and not 0.0 < delta < 1.0:
        raise ConfigError(f"--delta {delta:g} is outside (0, 1): success is declared when P(G) > 1 − δ; e.g. --delta 0.1.")
    if leaf is not None and leaf not in ("success", "entropy"):
        raise ConfigError(f"--leaf '{leaf}' is unknown; use 'success' or 'entropy'.")
    check_connect(backend_name, connect)
    if out is not None:  # refused before any work; created (exclusively) just before the trial
        refuse_existing(out)
    _check_gif_path(record)
    cfg = load_object(object_name)
    on_robot = backend_name == "robot"
    pose = _parse_pose(true_pose)
    if pose is not None:
        check_true_pose(default_robot(), pose)
    elif not on_robot:  # a robot's object lies where it lies: the driver places it, or knows nothing
        pose = sample_true_pose(cfg, uncertainty, seed)
    params = load_planner()
    if delta is not None:
        params = with_search(params, delta=delta)
    # a driver is asked first: its handshake names the world whose calibration the planner reads
    backend = (make_backend(backend_name, cfg, seed=seed, gui=gui, record=record, connect=connect, level=uncertainty)
               if on_robot else None)
    try:
        choice = resolve_transition(cfg, backend_name, transition, params,
                                    world=backend.world if on_robot else None)
        model, fine = _models(cfg, uncertainty, choice)
    except BaseException:
        _finish_backend(backend)
        raise
    if backend is None:
        backend = make_backend(backend_name, cfg, seed=seed, gui=gui, record=record)
    try:
        if out is None:
            out = new_run_folder(Path("runs"), f"{cfg.name}-{strategy}-s{seed}-{time.strftime('%Y%m%d-%H%M%S')}")
        log = RunRecord(out)
    except BaseException:
        _finish_backend(backend)
        raise
    out_dir = log.folder
    if not json_out:
        where = "placed by the driver" if pose is None else f"true pose ({pose[0]:+.3f}, {pose[1]:+.3f}, {pose[2]:+.3f})"
        console.print(f"[bold]{cfg.name}[/]: {strategy} on {backend_name}, {uncertainty} uncertainty, seed {seed}, "
                      f"{where}; record {log.path}")
        console.print(f"transition model: {choice.source}")
        console.print(f"{'step':>4} {'WRT':<16} {'contacts':>8} {'entropy':>8} {'P(G)':>6} {'plan s':>7} {'exec s':>7} {'update s':>8}")

    finished = []

    def on_step(s, *_):  # the loop passes the step and the belief after it
        finished.append(s.index)
        log.append({"type": "step", **{k: v for k, v in asdict(s).items() if k not in ("belief_xy", "picture")}})
        if not json_out:
            console.print(f"{s.index:>4} {s.wrt:<16} {s.contacts:>8} {s.entropy:>8.2f} {s.p_goal:>6.2f} "
                          f"{s.plan_seconds:>7.2f} {s.execute_seconds:>7.2f} {s.update_seconds:>8.3f}")

    try:
        result = run_trial(cfg, model, strategy, backend, pose, seed, uncertainty, horizon, leaf, on_step,
                           keep_beliefs=pictures, fine_model=fine)
    except BaseException as exc:
        _finish_backend(backend)  # the record keeps the finished steps and, lacking an outcome, says it was cut short
        log.close()
        if isinstance(exc, DriverError):
            raise DriverError(f"{str(exc).rstrip('.')}; the record {log.path} keeps the trial's "
                              f"{len(finished)} finished step(s).") from None
        raise
    # a simulator judges the grasp on the object's true pose; a robot's driver judges what it felt
    source = "driver" if on_robot else "simulator"
    link = _link_summary(backend) if on_robot else None
    summary = result.summary()
    log.append({"type": "outcome", **{k: v for k, v in summary.items() if k != "steps"}, "success_source": source,
                "driver": link})
    log.close()
    gif_failure = _finish_backend(backend)
    try:
        images = [str(p) for p in belief_pictures(result, cfg.goal, out_dir)] if pictures else []
    except OSError as exc:
        raise RrgError(f"{out_dir}: the belief pictures could not be written ({exc.strerror}); the trial "
                       f"finished and its record is kept at {log.path}; free some space or use another --out.") from None
    if gif_failure is not None:
        raise RrgError(f"--record {record}: the GIF could not be written ({gif_failure}); the trial finished "
                       f"and its record is kept at {log.path}; give a writable --record path next time.")
    payload = {
        "object": cfg.name,
        "strategy": strategy,
        "seed": seed,
        "true_pose": result.true_pose,  # a robot driver's trial: what the driver reported (null: unknown)
        "success": result.success,
        "success_source": source,
        "declared_success": result.declared_success,
        "outcome": result.outcome,
        "actions": result.actions,
        "steps": [{k: s[k] for k in STEP_KEYS} for s in summary["steps"]],
        "seconds": result.seconds,
        "record": str(log.path),
        "pictures": images,
        "transition": choice.source,
        # WRTs the planner could not offer: they never touch the object on the grid (precompute)
        "skipped_wrts": [{"wrt": w, "reason": r} for w, r in {**model.skipped, **(fine.skipped if fine else {})}.items()],
        "driver": link,
    }
    if json_out:
        emit_json(payload)
    else:
        colour = "green" if result.success else "red"
        console.print(f"[{colour}]{result.outcome}[/] after {result.actions} action(s), declared success: "
                      f"{result.declared_success}, {result.seconds:.1f} s; record {log.path}")
    return payload


def execute(
    object_name: str = typer.Option(..., "--object", help="Object name or path."),
    strategy: str = typer.Option("rrg-info", "--strategy", help="open-loop, rrg-goal or rrg-info."),
    horizon: Optional[int] = typer.Option(None, "--horizon", min=1, max=4),
    backend: str = typer.Option("pybullet", "--backend", help="pybullet, geometric or robot."),
    uncertainty: str = typer.Option("high", "--uncertainty"),
    seed: int = typer.Option(0, "--seed", min=0, help="Seeds the true pose (unless given) and all sensor noise."),
    true_pose: Optional[str] = typer.Option(None, "--true-pose", help="x,y,theta of the object (default: drawn from the uncertainty)."),
    gui: bool = typer.Option(False, "--gui", help="Show the PyBullet window."),
    record: Optional[Path] = typer.Option(None, "--record", help="Write a GIF of the PyBullet run."),
    out: Optional[Path] = typer.Option(None, "--out", help="New folder for the run record and pictures (never overwritten)."),
    transition: str = typer.Option("auto", "--transition",
                                   help="default, calibrated, or auto (calibrated when 'rrg calibrate' has run)."),
    delta: Optional[float] = typer.Option(None, "--delta", help="Declare success when P(G) > 1 − δ; 0 < δ < 1 (default: configs/planner.yaml, 0.1)."),
    leaf: Optional[str] = typer.Option(None, "--leaf", help="rrg-info's leaf value: success or entropy (default: configs/planner.yaml)."),
    connect: Optional[str] = typer.Option(None, "--connect", help=CONNECT_HELP),
    json_out: bool = typer.Option(False, "--json"),
) -> None:
    """Run the on-line loop once: belief → plan → execute → observe → update, then lift."""
    run(object_name, strategy, horizon, backend, uncertainty, seed, true_pose, gui, record, json_out, out,
        transition=transition, delta=delta, leaf=leaf, connect=connect)


def grasp(
    object_name: str = typer.Option(..., "--object", help="Object name or path."),
    strategy: str = typer.Option("rrg-info", "--strategy"),
    horizon: Optional[int] = typer.Option(2, "--horizon", min=1, max=4),
    backend: str = typer.Option("pybullet", "--backend"),
    uncertainty: str = typer.Option("high", "--uncertainty"),
    seed: int = typer.Option(0, "--seed", min=0),
    true_pose: Optional[str] = typer.Option(None, "--true-pose"),
    gui: bool = typer.Option(False, "--gui"),
    record: Optional[Path] = typer.Option(None, "--record"),
    out: Optional[Path] = typer.Option(None, "--out"),
    transition: str = typer.Option("auto", "--transition", help="default, calibrated or auto."),
    delta: Optional[float] = typer.Option(None, "--delta", help="Declare success when P(G) > 1 − δ; 0 < δ < 1 (default: configs/planner.yaml, 0.1)."),
    leaf: Optional[str] = typer.Option(None, "--leaf", help="rrg-info's leaf value: success or entropy (default: configs/planner.yaml)."),
    connect: Optional[str] = typer.Option(None, "--connect", help=CONNECT_HELP),
    json_out: bool = typer.Option(False, "--json"),
) -> None:
    """Precompute whatever is stale, then grasp (rrg-info, H = 2, PyBullet, high uncertainty, seed 0)."""
    from ..backends import check_connect
    from ..core.object_config import load_object
    from ..store.run_record import refuse_existing
    from ..wrt.precompute import precompute_object

    check_connect(backend, connect)
    if out is not None:
        refuse_existing(out)
    cfg = load_object(object_name)
    records = precompute_object(cfg, uncertainty)
    if uncertainty == "high":  # the variable-resolution belief's fine grid plans on the low grid's Ω
        records += precompute_object(cfg, "low")
    fresh = [r.wrt for r in records if not r.cached]
    if backend == "pybullet":  # the world's convex pieces, so the trial only reads them
        from ..backends import precompute_collision

        if not precompute_collision(cfg).cached:
            fresh.append("collision hulls")
    if not json_out:
        console.print(f"precompute: {'recomputed ' + ', '.join(fresh) if fresh else 'all artifacts up to date'}")
    run(object_name, strategy, horizon, backend, uncertainty, seed, true_pose, gui, record, json_out, out,
        transition=transition, delta=delta, leaf=leaf, connect=connect)


def register(app: typer.Typer) -> None:
    app.command("execute")(execute)
    app.command("grasp")(grasp)
