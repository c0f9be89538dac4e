"""The backend protocol (``core/backend.py``) on a robot: each call is a request to a driver
process over ``rrg-robot/1`` (docs/robot-protocol.md).

rrg plans; the driver moves. For each WRT rrg sends everything needed to run it without
rrg's code — the WRT, the estimate, the world-frame palm waypoints and the joint path of
rrg's own IK (F_τ(e), the path the planner judged feasible) — and reads back what the
sensors felt. There is no true pose on a robot: whether the grasp succeeded is what the
driver reports after the lift, and a true pose is known only if the driver is a simulator.
"""

from __future__ import annotations

import time

import numpy as np

from ...core.backend import GraspOutcome
from ...core.errors import DriverError, InfeasibleError
from ...core.link_config import LinkConfig, load_link
from ...core.object_config import GoalConfig, ObjectConfig, WRTConfig
from ...core.observation import Observation
from ...robot.feasibility import feasible
from ...robot.wam import Robot
from .address import Address
from .client import Link
from .protocol import PROTOCOL, config_hash
from .wire import observation_from, outcome_from, plain, pose_or_none, wrt_fields

LIFT_HEIGHT = 0.10  # m, the backend protocol's judging lift (core/backend.py)


class RobotBackend:
    """Backend protocol over a connection to the driver at ``address``.

    ``seed`` and ``level`` go to the driver in ``reset`` (a simulator draws its pose and noise
    from them; a robot ignores them). ``hello`` holds the driver's handshake after connecting.
    """

    def __init__(self, cfg: ObjectConfig, address: Address, seed: int = 0, level: str = "high",
                 link: LinkConfig | None = None):
        self.cfg, self.address, self.seed, self.level = cfg, address, int(seed), level
        self.robot = Robot.load()
        self.sensors = list(self.robot.hand.sensor_names)
        self.n_fingers = self.robot.hand.n_fingers
        self.hash = config_hash()
        self.hello: dict = {}
        self._trial: str | None = None  # the driver's id of the trial reset started
        self._true: np.ndarray | None = None
        self._step = 0
        self.link = Link(address, link or load_link(), self._handshake)
        self.link.open()

    @property
    def world(self) -> dict:
        """The driver's world, as calibrations key it (``{"backend": ..., ...}``)."""
        return dict(self.hello["world"])

    @property
    def simulator(self) -> bool:
        return bool(self.hello.get("simulator"))

    def _handshake(self, link: Link) -> None:
        """hello: refuse a driver of another protocol version, robot/hand configuration or hand;
        after a reconnection, one that no longer runs our trial."""
        msg = link.send("hello", {"protocol": PROTOCOL, "config_hash": self.hash})
        where = f"the robot driver at {self.address}"
        if "error" in msg:
            raise DriverError(f"{where} refused the handshake ({msg['error']['code']}: {msg['error']['message']}); "
                              f"run a driver that speaks {PROTOCOL}.")
        if msg["protocol"] != PROTOCOL:
            raise DriverError(f"{where} speaks '{msg['protocol']}' but rrg speaks '{PROTOCOL}'; run a driver built "
                              f"for {PROTOCOL} (docs/robot-protocol.md).")
        if msg["config_hash"] != self.hash:
            raise DriverError(f"{where} was built for robot/hand configuration {msg['config_hash'][:12]}, rrg loads "
                              f"{self.hash[:12]} (configs/robot.yaml and configs/hand.yaml); use the same configs on both sides.")
        if msg["sensors"] != self.sensors or msg["fingers"] != self.n_fingers:
            theirs = set(msg["sensors"]) ^ set(self.sensors)
            diff = f"such as '{sorted(theirs)[0]}'" if theirs else "in another order"
            raise DriverError(f"{where} reports a hand with {msg['fingers']} fingers and other sensors than "
                              f"configs/hand.yaml ({diff}); list the hand's sensors in the order of configs/hand.yaml.")
        if self._trial is not None and msg["trial"] != self._trial:
            raise DriverError(f"{where} came back after a dropped connection without trial {self._trial} "
                              f"(it restarted?); the robot's state is unknown, run the trial again.")
        self.hello = msg

    # --- protocol ----------------------------------------------------------------------
    def reset(self, true_pose: np.ndarray | None) -> None:
        """Arm home, hand open, a new trial; ``true_pose`` (if any) is for a simulator driver."""
        self._trial = None
        msg = self._ask("reset", {"object": self.cfg.name, "true_pose": pose_or_none(true_pose),
                                  "seed": self.seed, "uncertainty": self.level}, "starting a trial")
        self._trial = msg["trial"]
        self._true = None if msg["true_pose"] is None else np.asarray(msg["true_pose"], float)
        self._step = 0

    def true_pose(self) -> np.ndarray | None:
        """The object's pose as the driver last reported it: None on a robot, which cannot know it."""
        return None if self._true is None else self._true.copy()

    def execute(self, wrt: WRTConfig, e) -> Observation:
        e = np.asarray(e, float)
        self._step += 1
        msg = self._ask("execute", {"step": self._step, **self._motion(wrt, e, strict=True)},
                        f"WRT '{wrt.name}', step {self._step}")
        self._track(msg)
        t0 = time.perf_counter()
        obs = observation_from(msg["observation"], self.sensors, self.n_fingers)
        self.link.stats.codec += time.perf_counter() - t0  # turning fields into arrays is the protocol's cost too
        return obs

    def lift_and_check(self, wrt: WRTConfig, e, goal: GoalConfig) -> GraspOutcome:
        """The driver grasps with ``wrt`` at ``e`` (running it again if the hand is elsewhere),
        lifts and reports the outcome: its judgement, not the world's."""
        e = np.asarray(e, float)
        try:
            msg = self._ask("lift", {**self._motion(wrt, e, strict=False), "goal": goal.model_dump(mode="json"),
                                     "height": LIFT_HEIGHT}, f"lifting with WRT '{wrt.name}'")
        except InfeasibleError as exc:
            return GraspOutcome(False, "infeasible", details={"reason": str(exc)})
        self._track(msg)
        return outcome_from(msg["outcome"])

    def close(self) -> None:
        self.link.close()

    # --- helpers -----------------------------------------------------------------------
    def _motion(self, wrt: WRTConfig, e: np.ndarray, strict: bool) -> dict:
        """The WRT as a driver runs it: its object-frame definition and estimate, and rrg's F_τ(e)
        as world palm waypoints and joint path. ``strict``: an infeasible WRT is refused here,
        as the simulators refuse it (else it is sent with an empty path, for a driver whose hand
        is already there)."""
        feas = feasible(self.robot, wrt, e)
        if strict and not feas.ok:
            raise InfeasibleError(
                f"WRT '{wrt.name}' is infeasible at the estimate ({e[0]:.3f}, {e[1]:.3f}, {e[2]:.3f}): "
                f"{feas.reason}; pick a feasible WRT for this estimate (the loop checks F_τ(e) first).")
        return {"wrt": wrt_fields(wrt), "estimate": plain(e), "palm_waypoints": plain(feas.poses),
                "joint_path": plain(feas.path), "path_segment": plain(feas.path_segment)}

    def _ask(self, kind: str, body: dict, context: str) -> dict:
        msg = self.link.request(kind, body, context)
        if "error" in msg:
            code, text = msg["error"]["code"], msg["error"]["message"]
            if code == "unreachable":  # the motion cannot run: the loop records it as infeasible
                raise InfeasibleError(f"the robot driver cannot run {context}: {text}")
            raise DriverError(f"the robot driver at {self.address} failed {context} ({code}: {text}); "
                              f"the trial ends here, check the robot before the next one.")
        return msg

    def _track(self, msg: dict) -> None:
        if msg.get("true_pose") is not None:
            self._true = np.asarray(msg["true_pose"], float)
