"""Where actions run (DESIGN.md §4.5): PyBullet (the default world), geometric (fast, no
physics) and a robot driver over the wire protocol of docs/robot-protocol.md. All satisfy
``core.backend.Backend``."""

from __future__ import annotations

from pathlib import Path

from ..core.errors import RrgError
from ..core.object_config import ObjectConfig

BACKENDS = ("pybullet", "geometric", "robot")


def world_fingerprint(name: str) -> dict:
    """What a world's behaviour depends on besides its inputs (object, hand, robot): its
    version, which each world bumps when a change alters what it does (comments, refactors and
    speed-ups leave it). Calibrations are keyed by it, so that a changed world is calibrated
    again and an unchanged one is not."""
    if name == "pybullet":
        from .pybullet.version import WORLD_VERSION

        return {"backend": name, "version": WORLD_VERSION}
    if name == "geometric":
        from ..geometry.sweep import SIMULATION_VERSION
        from .geometric import WORLD_VERSION

        return {"backend": name, "version": WORLD_VERSION, "simulation": SIMULATION_VERSION}
    return {"backend": name}


def precompute_collision(cfg: ObjectConfig):
    """The PyBullet world's collision artifact of ``cfg`` (convex pieces), made if stale, as a
    ``CollisionRecord``; pybullet is imported here, when asked for."""
    from .pybullet.collision import precompute_collision as build

    return build(cfg)


def check_connect(name: str, connect: str | None) -> None:
    """--connect goes with --backend robot and only with it (checked before any work is done)."""
    if connect is not None and name != "robot":
        raise RrgError("--connect is the address of a robot driver and needs --backend robot; "
                       "drop --connect or add --backend robot.")
    if connect is None and name == "robot":
        raise RrgError("the robot backend needs its driver's address; add --connect HOST:PORT or --connect unix:PATH "
                       "(where 'rrg driver serve' or the lab's driver listens).")
    if connect is not None:
        from .robot import parse_address

        parse_address(connect)


def make_backend(name: str, cfg: ObjectConfig, seed: int, gui: bool = False, record: Path | None = None,
                 connect: str | None = None, level: str = "high"):
    """The backend called ``name`` for object ``cfg``, its noise seeded with ``seed``.

    ``gui`` and ``record`` (a GIF path) only apply to PyBullet; pybullet is imported only here,
    when asked for, so the other backends work without it. ``connect`` (HOST:PORT or
    unix:PATH) is the robot driver's address, needed by the robot backend and by it only; it
    passes ``seed`` and ``level`` on to the driver, which draws its own noise.
    """
    check_connect(name, connect)
    if name == "pybullet":
        from .pybullet import PyBulletBackend

        return PyBulletBackend(cfg, seed, gui=gui, record=record)
    if name == "geometric":
        if gui or record is not None:
            raise RrgError("--gui and --record need the PyBullet world; drop them or use --backend pybullet.")
        from .geometric import GeometricBackend

        return GeometricBackend(cfg, seed)
    if name == "robot":
        if gui or record is not None:
            raise RrgError("--gui and --record need the PyBullet world; drop them (a simulator driver shows its own).")
        from .robot import RobotBackend, parse_address

        return RobotBackend(cfg, parse_address(connect), seed=seed, level=level)
    raise RrgError(f"unknown backend '{name}'; use one of: {', '.join(BACKENDS)}.")
