"""``rrg driver serve`` (the reference driver: a simulator behind ``rrg-robot/1``) and
``rrg driver check`` (a driver's conformance test), docs/robot-protocol.md."""

from __future__ import annotations

import os
import signal
from typing import Optional

import typer

from ..core.errors import ConfigError, DriverError
from .output import console, emit_json

SIMULATORS = ("pybullet", "geometric")
driver_app = typer.Typer(help="Robot drivers: serve a simulator over the wire protocol, or check a driver.",
                         no_args_is_help=True)


@driver_app.command("serve")
def serve(
    sim: str = typer.Option(..., "--sim", help="The simulator behind the protocol: pybullet or geometric."),
    listen: str = typer.Option("127.0.0.1:0", "--listen", help="HOST:PORT (port 0: any free port) or unix:PATH."),
    object_name: str = typer.Option("powerdrill", "--object", help="Object name or path."),
    true_pose: Optional[str] = typer.Option(None, "--true-pose", help="x,y,theta of the object in every trial."),
    seed: Optional[int] = typer.Option(None, "--seed", min=0,
                                       help="Every trial as 'rrg execute --seed S' draws it: pose and sensor noise."),
    uncertainty: Optional[str] = typer.Option(None, "--uncertainty", help="high or low: the preset --seed draws from."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object once listening (its address)."),
) -> None:
    """Serve trials of a simulated world over rrg-robot/1, one connection at a time, until stopped.

    Unless fixed here, each trial is placed as the client's reset asks (its --true-pose or --seed)."""
    from ..backends.robot.address import listen as listen_on, parse_address
    from ..backends.robot.protocol import PROTOCOL
    from ..backends.robot.server import serve as serve_forever
    from ..backends.robot.sim_driver import SimulatorDriver
    from ..core.object_config import load_object
    from .cmd_execute import _parse_pose

    if sim not in SIMULATORS:
        raise ConfigError(f"--sim '{sim}' is not a simulator; use one of: {', '.join(SIMULATORS)}.")
    if true_pose is not None and seed is not None:
        raise ConfigError("--true-pose and --seed both place the object; give one of them.")
    if uncertainty is not None and uncertainty not in ("high", "low"):
        raise ConfigError(f"--uncertainty '{uncertainty}' is not a preset; use 'high' or 'low'.")
    address = parse_address(listen, "--listen")
    cfg = load_object(object_name)
    handler = SimulatorDriver(sim, cfg, true_pose=_parse_pose(true_pose), seed=seed, level=uncertainty)
    sock, real = listen_on(address)

    def stop(*_):  # SIGTERM ends the driver like Ctrl-C: the simulator closed, the socket file removed
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)
    console.print(f"rrg driver: {sim} world with '{cfg.name}' over {PROTOCOL}, listening on {real}", highlight=False, soft_wrap=True)
    if json_out:
        emit_json({"listening": str(real), "protocol": PROTOCOL, "sim": sim, "object": cfg.name, "pid": os.getpid()})
    try:
        serve_forever(sock, handler,
                      on_connection=lambda peer: console.print(f"rrg driver: connection from {peer}", highlight=False),
                      on_internal=lambda exc: console.print(f"rrg driver: internal error {type(exc).__name__}: {exc}",
                                                            highlight=False))
    except KeyboardInterrupt:
        pass
    finally:
        handler.close()
        sock.close()
        if real.path is not None and os.path.exists(real.path):
            os.unlink(real.path)


@driver_app.command("check")
def check(
    address: str = typer.Argument(..., help="The driver's HOST:PORT or unix:PATH."),
    object_name: str = typer.Option("powerdrill", "--object",
                                    help="The object the check's trial grasps (on a robot: at its resting pose)."),
    timeout: Optional[float] = typer.Option(None, "--timeout", min=0.001,
                                            help="Seconds each reply may take (default: configs/robot_link.yaml)."),
    json_out: bool = typer.Option(False, "--json"),
) -> None:
    """Check that the driver at ADDRESS follows rrg-robot/1; exit 0 if it does, else name the broken rule."""
    from ..backends.robot.address import parse_address
    from ..backends.robot.check import check_driver, report
    from ..core.link_config import load_link
    from ..core.object_config import load_object

    where = parse_address(address, "ADDRESS")
    cfg = load_object(object_name)
    link = load_link()
    if timeout is not None:
        link = link.model_copy(update={"timeouts": link.timeouts.uniform(timeout)})
    findings = check_driver(where, cfg, link)
    result = {"address": str(where), **report(findings)}
    if json_out:
        emit_json(result)
    else:
        for f in findings:
            mark = "[green]ok[/]  " if f.ok else "[red]FAIL[/]"
            console.print(f"{mark} {f.message}: {f.rule}" + (f" — {f.detail}" if f.detail else ""), highlight=False)
    bad = result["failed"]
    if bad is not None:
        raise DriverError(f"the driver at {where} does not follow {result['protocol']}: message '{bad['message']}' "
                          f"breaks the rule \"{bad['rule']}\" ({bad['detail']}); fix the driver and check again.")
    if not json_out:
        console.print(f"[green]the driver at {where} follows {result['protocol']}[/] ({len(findings)} rules kept)")


def register(app: typer.Typer) -> None:
    app.add_typer(driver_app, name="driver")
