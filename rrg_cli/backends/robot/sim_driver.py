"""The reference driver: a simulator backend (PyBullet or geometric) behind ``rrg-robot/1``.

A lab copies this as the template of its own handler: what each request asks and what its
reply must hold is here; the simulator calls are the parts a robot replaces (run the joint
path with guarded moves, read the sensors, lift and judge). This handler does not play the
sent joint path: it gives the simulator the WRT and the estimate, from which the simulator
derives the very same path (the same IK, deterministically), so that a trial over the
protocol is the in-process trial, action for action.

Each ``reset`` builds a fresh simulator, seeded as ``make_backend(sim, cfg, seed)`` seeds
it, and places the object as ``rrg execute`` would. The driver's own ``--true-pose`` or
``--seed`` win over what the reset asks for (rrg's ``--true-pose`` and ``--seed``): a driver
started for one seed serves that seed's trial whatever the client says.
"""

from __future__ import annotations

import itertools
import os

import numpy as np

from ...core.errors import InfeasibleError
from ...core.object_config import ObjectConfig
from ...robot.wam import Robot
from ...wrt.loop import sample_true_pose
from .protocol import config_hash
from .server import DriverFault
from .wire import goal_from, observation_fields, outcome_fields, pose_or_none, wrt_from


class SimulatorDriver:
    """Handler (``server.Handler``) over the simulator ``sim`` ("pybullet" or "geometric") with
    object ``cfg``. ``true_pose``, ``seed`` and ``level`` fixed here win over a reset's."""

    def __init__(self, sim: str, cfg: ObjectConfig, true_pose: np.ndarray | None = None,
                 seed: int | None = None, level: str | None = None):
        from .. import world_fingerprint

        self.sim, self.cfg = sim, cfg
        self.fixed_pose, self.fixed_seed, self.fixed_level = true_pose, seed, level
        hand = Robot.load().hand
        self._hello = {"driver": f"rrg reference driver ({sim})", "config_hash": config_hash(),
                       "sensors": list(hand.sensor_names), "fingers": hand.n_fingers, "simulator": True,
                       "world": world_fingerprint(sim)}
        self._ids = itertools.count(1)
        self.trial: str | None = None
        self.world = None  # the simulator backend of the current trial

    # --- requests ----------------------------------------------------------------------
    def hello(self) -> dict:
        return {**self._hello, "trial": self.trial}

    def reset(self, req: dict) -> dict:
        """A new trial: a fresh simulator, the object placed, the arm at home."""
        from .. import make_backend

        if req["object"] != self.cfg.name:
            raise DriverFault("bad_request", f"this driver simulates object '{self.cfg.name}', not '{req['object']}'; "
                                             f"start it with --object {req['object']}")
        seed = self.fixed_seed if self.fixed_seed is not None else (req["seed"] if req["seed"] is not None else 0)
        level = self.fixed_level or req["uncertainty"] or "high"
        if self.fixed_pose is not None:
            pose = self.fixed_pose
        elif req["true_pose"] is not None and self.fixed_seed is None:
            pose = np.asarray(req["true_pose"], float)
        else:
            pose = sample_true_pose(self.cfg, level, seed)
        self.close()
        self.world = make_backend(self.sim, self.cfg, seed=seed)
        self.world.reset(pose)
        self.trial = f"{os.getpid()}-{next(self._ids)}"
        return {"trial": self.trial, "true_pose": pose_or_none(pose)}

    def execute(self, req: dict) -> dict:
        world = self._world()
        try:
            obs = world.execute(wrt_from(req["wrt"]), np.asarray(req["estimate"], float))
        except InfeasibleError as exc:
            raise DriverFault("unreachable", str(exc)) from None
        return {"observation": observation_fields(obs), "true_pose": pose_or_none(world.true_pose())}

    def lift(self, req: dict) -> dict:
        # the simulators lift by their own LIFT, the 0.10 m rrg sends as "height"
        world = self._world()
        out = world.lift_and_check(wrt_from(req["wrt"]), np.asarray(req["estimate"], float), goal_from(req["goal"]))
        return {"outcome": outcome_fields(out), "true_pose": pose_or_none(world.true_pose())}

    # --- helpers -----------------------------------------------------------------------
    def _world(self):
        if self.world is None:
            raise DriverFault("bad_request", "no trial: send 'reset' first")
        return self.world

    def close(self) -> None:
        close = getattr(self.world, "close", None)
        if close is not None:
            close()
        self.world = None
