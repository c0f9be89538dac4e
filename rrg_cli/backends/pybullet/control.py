"""Moving the robot in the PyBullet world (App. B): joint servos, guarded moves along a WRT's
path, transfers between WRTs, finger closing, squeezing, backing out and reorienting.

All motions are position-controlled joint targets, one per simulated step (B.3.1 uses joint
PID controllers; the trapezoidal velocity profile of B.3 is not modelled: targets advance at
a constant speed). What stops a guarded move or a closing finger is the first step after
which :class:`.sensing.Sensing` reports a sensed contact — a sensor region within
``CONTACT_SLACK`` of the object, at any force: there is no force threshold (the pads of
§4.1.3 are "very sensitive to light contacts").

Each constant says where its value comes from: the thesis, a Barrett datasheet or manual, a
measurement (how), or "chosen" with the reason.
"""

from __future__ import annotations

import numpy as np

from ...core import pose
from ...core.object_config import WRTConfig
from ...core.observation import reorient_holds
from ...core.pose import rpy_matrix, se3
from ...robot.ik import solve_ik
from ...robot.trajectory import interpolate_poses
from ...robot.wam import Robot
from .bullet import pb
from .sensing import Sensing, Touch
from .world import DT, World

# --- speeds. Chosen so that nothing moves more than about 1 mm per 1/240 s step: discrete
# collision detection then cannot pass a 2 cm finger through a 1 cm handle (measured in
# issue 4). The thesis gives no speeds (its 10-action grasps took half an hour, §4.1.4).
ARM_SPEED = 0.24  # m/s of the palm on unguarded Cartesian moves: 1 mm per step. Chosen
GUARDED_SPEED = 0.05  # m/s of the palm on guarded moves, where it may strike the object.
#                       An object struck at speed v slides v²/(2μg) further after the hand has
#                       stopped: at 0.24 m/s the box (μ 0.25 on the table) slid 5–11 mm on
#                       every sweep, unsensed, and RRG-Info at low uncertainty fell to 0/20; at
#                       0.05 m/s the slide is ≤ 0.5 mm (≤ 0.2 mm travel per step). Chosen
FAST_CLEARANCE = 0.015  # m: a guarded move farther than this from the object strides at
#                         ARM_SPEED: no contact can happen there, so the speed changes nothing
#                         the object does (59 % of a giant-teacup trial's steps were guarded
#                         moves). Chosen: measured, the palm is down to GUARDED_SPEED ≤ 4 mm
#                         after the stride ends (tests/backends/test_pybullet.py)
FAST_LOOKAHEAD = 0.15  # m: how far the nearest-distance query looks. Chosen
SLOW_RECHECK = 25  # guarded steps (5 mm) near the object between two distance queries. Chosen
ROTATION_REACH = 0.15  # m: a palm turn of 1 rad counts as 15 cm of travel, so the fingertips
#                        (12.8 cm from the palm) also move ≤ 1 mm per step. Chosen
TRANSFER_SPEED = 1.2  # rad/s of the fastest joint on moves between WRTs. Chosen: below the
#                       2 rad/s joint velocity limit of the robot config (core/robot_config.py)
CLOSE_SPEED = 2.0  # rad/s of a closing finger: its tip, 12.8 cm out, moves 1.07 mm per step.
#                    Chosen; the BH8's own closing speed is not modelled
FINGER_VELOCITY_CAP = 1.5 * CLOSE_SPEED  # rad/s servo limit: headroom to keep up with the
#                                          ramping target. Chosen

# --- servos (pybullet POSITION_CONTROL: a joint velocity constraint towards the target, at
# most ``force`` of torque)
ARM_FORCE = 300.0  # N·m per arm joint. Chosen: stiff, so the arm holds its path under gravity
#                    and through contacts. The WAM's joints peak at 5–60 N·m (configs/robot.yaml
#                    ``effort``) and are backdrivable: the real arm yields to a bump, this one not
ARM_GAIN = 0.3  # position gain of the arm servos. Chosen with ARM_FORCE; measured: the palm
#                 comes to rest within 0.3 mm of where a guarded move senses its contact
SPREAD_FORCE = 20.0  # N·m of the F1/F2 spread servo. Chosen: holds the spread against contacts
FINGER_FORCE = 4.0  # N·m of each finger joint servo (proximal and distal alike). Chosen. The
#                     BH8's load limit is 2 kg ≈ 20 N per finger (Barrett wiki, BH8 safety; its
#                     fingertip torque sensor spans ±1 N·m, "2 kg at 5 cm"): 2.2–2.6 N·m at the
#                     proximal joint for a tip 11–13 cm out, so 4 N·m grips ~1.5–2× harder.
#                     Measured: 18–93 N per finger (normal forces over its links) at the end of
#                     the squeeze of goal grasps of the powerdrill, box, can and Brita
SQUEEZE = 0.25  # rad a finger is driven past where it stopped: the position error saturates
#                 its servo at FINGER_FORCE (a firm grip). Chosen
# The BH8 drives each finger joint through a single-start worm into a 50-tooth worm gear
# (Barrett wiki, BH8-280 kinematics: 125:1 to the proximal joint), a self-locking drive that a
# load on the link does not turn back; our servos could be. Modelled during the squeeze, where
# two fingers at FINGER_FORCE push against one: a finger pushed open by more than
# BACKDRIVE_TOL below the furthest it has closed is driven back there at WORM_HOLD (the servo's
# default position gain). Measured on the box 1 cm off: its thumb gives 0.04 rad, then holds
# (0.16 rad and a lost finger without); at gain 1.0 it gives 0.01 rad, but the goal maps held
# 185 of 300 against 184, so the default stays. Goal maps (30 grasps per object inside the
# tolerance box, seed 7): box 15 → 25, teabox 10 → 8, wooden bowl 30 → 29, powerdrill
# 20 → 19, six objects unchanged. Not modelled once the squeeze is over: held through the lift,
# the wooden bowl's rim pinch fell to 22 of 30 (the lift relies on the servos' torque, as the
# BH8 does with its motors kept on).
WORM_HOLD = 40.0  # N·m. Chosen: ten times FINGER_FORCE, beyond what two fingers can push
BACKDRIVE_TOL = 0.003  # rad. Chosen: a step's servo jitter is below 0.001 rad
# The BH8's TorqueSwitch (BH8-series user manual, firmware 4.4, Fig. 30: when the proximal link
# is stopped the clutch breaks away and the distal link closes on alone) is not modelled: the
# distal joint always follows the proximal target by configs/hand.yaml's coupling (a third of
# the proximal angle, from 42°), and a blocked finger stalls (STALL) where it is.

# --- waiting (B.3.1: "we wait for the joint angles to stop moving")
HAND_WAIT_STEPS = 240  # at most 1 s for the hand to spread and open, until within HAND_TOL
HAND_TOL = 0.01  # rad
ARM_SETTLE_STEPS = 60  # at most 0.25 s for the arm to reach a target, until within ARM_TOL
ARM_TOL = 2e-3  # rad
FOLLOW_SETTLE_STEPS = 30  # 0.125 s at the end of an unguarded Cartesian move
SQUEEZE_STEPS = 90  # 0.375 s for a squeeze to take hold
CLOSE_EXTRA_STEPS = 60  # 0.25 s beyond what a free finger needs to reach its limit
STALL = 0.3  # rad a finger may lag its target before it counts as blocked. Chosen
LIMIT_TOL = 0.01  # rad from max_angle at which a finger has reached its limit
# All chosen: long enough for the servos above to arrive (measured: the arm settles in ≤ 5
# steps after a guarded stop), short enough to keep trials fast.

SAFE_CLEARANCE = 0.22  # m above the object's top for moves between WRTs. Chosen: the 12.8 cm
#                        fingers clear it by 9 cm (B.1.1: no unmodeled collisions on the way)
CARTESIAN_STEP = 0.01  # m between IK subgoals of a straight palm move (B.2.4). Chosen
RETREAT_BACK = 0.12  # m the open hand backs off along −approach after a reorientation. Chosen:
#                      a finger length, clear of the object


def shifted(T: np.ndarray, d) -> np.ndarray:
    """The pose T (4, 4) translated by d (3,) in the world. -> (4, 4)."""
    out = T.copy()
    out[:3, 3] += np.asarray(d, float)
    return out


def dense_targets(robot: Robot, qs: np.ndarray, cartesian: bool, speed: float = ARM_SPEED) -> np.ndarray:
    """Joint targets per simulation step along the joint path qs (m, 7): the palm moves
    ≤ speed·DT per step (``cartesian``), or the fastest joint ≤ TRANSFER_SPEED·DT. -> (n, 7)."""
    qs = np.asarray(qs, float)
    if len(qs) < 2:
        return qs
    if cartesian:
        T = robot.palm_pose(qs)
        d = np.linalg.norm(np.diff(T[:, :3, 3], axis=0), axis=1)
        R = np.einsum("nji,njk->nik", T[:-1, :3, :3], T[1:, :3, :3])
        ang = np.arccos(np.clip((np.trace(R, axis1=1, axis2=2) - 1) / 2, -1, 1))
        n = np.maximum(1, np.ceil(np.maximum(d, ROTATION_REACH * ang) / (speed * DT))).astype(int)
    else:
        n = np.maximum(1, np.ceil(np.abs(np.diff(qs, axis=0)).max(axis=1) / (TRANSFER_SPEED * DT))).astype(int)
    out = [qs[:1]]
    for i, k in enumerate(n):
        f = (np.arange(1, k + 1) / k)[:, None]
        out.append((1 - f) * qs[i] + f * qs[i + 1])
    return np.concatenate(out)


class Controller:
    """The arm and hand of ``world``, moved step by step. ``retreat`` is the joint path the
    next WRT backs out along (§3.9), ``opened`` the (spread, open angle) it backs out with."""

    def __init__(self, world: World, sensing: Sensing):
        self.world = world
        self.sensing = sensing
        self.robot = world.robot
        self.hand = world.hand
        self.retreat: list[np.ndarray] = []
        self.opened = (0.0, 0.0)

    # --- servos ------------------------------------------------------------------------
    def hold_arm(self, q: np.ndarray) -> None:
        """Servo the arm's joints to ``q`` (7,)."""
        w = self.world
        w.sim.setJointMotorControlArray(w.body, w.arm, pb.POSITION_CONTROL, targetPositions=list(map(float, q)),
                                        forces=[ARM_FORCE] * len(w.arm), positionGains=[ARM_GAIN] * len(w.arm))

    def finger_targets(self, k: int, q: float, force: float = FINGER_FORCE) -> None:
        """Servo finger k's proximal joint to ``q`` and its distal joint to the coupled angle."""
        L = self.hand.config.links
        w = self.world
        s = w.sim
        s.setJointMotorControl2(w.body, w.prox_joint[k], pb.POSITION_CONTROL, targetPosition=float(q), force=force,
                                maxVelocity=FINGER_VELOCITY_CAP)
        s.setJointMotorControl2(w.body, w.dist_joint[k], pb.POSITION_CONTROL,
                                targetPosition=float(L.distal_offset + L.coupling * q), force=force,
                                maxVelocity=FINGER_VELOCITY_CAP)

    def set_hand(self, spread: float, angles: np.ndarray, reset: bool = False) -> None:
        """Spread and open the fingers (teleported on reset, else driven and waited for)."""
        w = self.world
        s = w.sim
        L = self.hand.config.links
        for k, j in enumerate(w.spread_joint):
            if j is not None:
                if reset:
                    s.resetJointState(w.body, j, float(spread))
                s.setJointMotorControl2(w.body, j, pb.POSITION_CONTROL, targetPosition=float(spread),
                                        force=SPREAD_FORCE)
        for k, q in enumerate(angles):
            if reset:
                s.resetJointState(w.body, w.prox_joint[k], float(q))
                s.resetJointState(w.body, w.dist_joint[k], float(L.distal_offset + L.coupling * q))
            self.finger_targets(k, q)
        if not reset:
            for _ in range(HAND_WAIT_STEPS):
                w.step()
                qs = w.finger_angles()
                if np.all(np.abs(qs - angles) < HAND_TOL):
                    break

    def settle_arm(self, q: np.ndarray, steps: int = ARM_SETTLE_STEPS) -> None:
        """Hold ``q`` until the arm is within ARM_TOL of it, at most ``steps`` steps."""
        self.hold_arm(q)
        for _ in range(steps):
            self.world.step()
            if np.abs(self.world.arm_q() - q).max() < ARM_TOL:
                break

    def _drive(self, qs: np.ndarray, cartesian: bool) -> None:
        """Servo along the joint path qs (m, 7), one dense target per step."""
        for q in dense_targets(self.robot, qs, cartesian=cartesian):
            self.hold_arm(q)
            self.world.step()

    # --- arm motions -------------------------------------------------------------------
    def transfer(self, q_goal: np.ndarray) -> None:
        """Unguarded move to the start of a WRT (placed clear of the object, B.1.1): straight up
        to a safe height, a joint-space move to above the start, straight down (a stand-in for
        B.2.5's planned path: the hand turns only where it cannot sweep over the object)."""
        w = self.world
        safe = w.table_top + float(w.mesh.bounds[1, 2]) + SAFE_CLEARANCE
        here = w.palm_matrix()
        goal = self.robot.palm_pose(q_goal)
        if here[2, 3] < safe:
            self.cartesian(here, shifted(here, [0, 0, safe - here[2, 3]]))
        above = shifted(goal, [0, 0, max(0.0, safe - goal[2, 3])])
        q_above = solve_ik(self.robot, above, seed=q_goal) if above[2, 3] > goal[2, 3] else q_goal
        if q_above is None:
            q_above = q_goal
        self._drive(np.stack([w.arm_q(), q_above]), cartesian=False)
        self.settle_arm(q_above)
        if q_above is not q_goal:
            # straight down in 11 IK subgoals (chosen: ≤ 2 cm apart for the 22 cm clearance)
            qs = self.cartesian_joints(interpolate_poses(above, goal, np.linspace(0, 1, 12)[1:]))
            path = qs if qs is not None else np.stack([w.arm_q(), q_goal])
            self._drive(np.concatenate([path, q_goal[None]]), cartesian=False)
        self.settle_arm(q_goal)

    def guarded(self, path: np.ndarray) -> tuple[bool, list, list[Touch]]:
        """Follow ``path`` (m, 7) until a sensed contact. -> (stopped, visited q list, touches).

        The stop: after each step, the palm's and fingers' contacts with the object are read;
        at the first step where one lies on a sensor region (within CONTACT_SLACK, any force)
        the arm is servoed to the joint angles it has then. Measured (25 stops: every WRT of
        the powerdrill, box, Brita and can at three true poses, the palm's travel from the
        contact step for 240 further steps, at the former 0.24 m/s): the palm comes to rest
        0.0–0.3 mm beyond the contact step's pose within 0–5 steps (≤ 21 ms). But the contact
        step is already an impact — the arm does not yield: Bullet's normal force over that
        step was 7–290 N (median 30 N), and the object struck moved 0–11 mm in all (sweeps'
        outer-pad hits 5–11 mm, the others ≤ 2.4 mm), most of it sliding after the hand had
        stopped. Hence guarded moves run at GUARDED_SPEED.
        """
        w = self.world
        visited = [w.arm_q()]
        fingers = {l for ls in w.finger_links for l in ls} | {w.palm_link}
        targets = dense_targets(self.robot, path, cartesian=True, speed=GUARDED_SPEED)
        stride = max(1, int(ARM_SPEED / GUARDED_SPEED))
        i, fast, slow = 0, 0, 0
        while i < len(targets):
            self.hold_arm(targets[i])
            w.step()
            visited.append(w.arm_q())
            touches = self.sensing.touches(fingers)
            if any(t.sensor >= 0 for t in touches):
                self.hold_arm(w.arm_q())
                return True, visited, [t for t in touches if t.sensor >= 0]
            if i == len(targets) - 1:
                break
            if fast <= 0 and slow <= 0:
                fast = self._fast_steps()
                slow = 0 if fast else SLOW_RECHECK
            if fast > 0:
                fast -= 1
                i = min(i + stride, len(targets) - 1)
            else:
                slow -= 1
                i += 1
        self.settle_arm(path[-1])
        visited.append(w.arm_q())
        return False, visited, []

    def _fast_steps(self) -> int:
        """Steps the hand may take at ARM_SPEED before it can come within FAST_CLEARANCE of
        the object: the robot's nearest distance to it, less the margin, over twice a step's
        palm travel (the links away from the palm may move faster). -> 0 when near."""
        w = self.world
        near = w.sim.getClosestPoints(bodyA=w.body, bodyB=w.obj, distance=FAST_LOOKAHEAD)
        d = min((p[8] for p in near), default=FAST_LOOKAHEAD)
        return max(0, int((d - FAST_CLEARANCE) / (2 * ARM_SPEED * DT)))

    def cartesian_joints(self, poses: np.ndarray) -> np.ndarray | None:
        """Joint path through palm poses (n, 4, 4) from the current arm configuration, each
        solved nearest the previous; None if one is unreachable or needs a jump. -> (n + 1, 7)."""
        q = self.world.arm_q()
        out = [q]
        for T in poses:
            nxt = solve_ik(self.robot, T, seed=out[-1])
            if nxt is None or np.abs(nxt - out[-1]).max() > self.robot.config.trajectory.max_joint_step:
                return None
            out.append(nxt)
        return np.stack(out)

    def cartesian(self, start: np.ndarray, end: np.ndarray) -> bool:
        """Straight palm move start → end (4, 4), CARTESIAN_STEP subgoals. -> whether it was possible."""
        n = max(1, int(np.ceil(np.linalg.norm(end[:3, 3] - start[:3, 3]) / CARTESIAN_STEP)))
        return self.follow_poses(interpolate_poses(start, end, np.arange(1, n + 1) / n))

    def follow_poses(self, poses: np.ndarray) -> bool:
        """Unguarded palm path through poses (n, 4, 4). -> whether it was reachable."""
        qs = self.cartesian_joints(poses)
        if qs is None:
            return False
        self._drive(qs, cartesian=True)
        self.settle_arm(qs[-1], steps=FOLLOW_SETTLE_STEPS)
        self.retreat = []  # the hand moved off its WRT path: back out from here
        return True

    def back_out(self) -> None:
        """Open the hand and retrace the previous WRT's path to its start (§3.9)."""
        if not self.retreat:
            return
        spread, open_angle = self.opened
        self.set_hand(spread, np.full(self.hand.n_fingers, open_angle))  # as the WRT came in
        back = np.asarray(self.retreat[::-1])
        # at most 60 of the visited configurations (chosen): the path, without every step's jitter
        back = back[np.r_[0, np.unique(np.linspace(0, len(back) - 1, min(len(back), 60)).astype(int))]]
        self._drive(back, cartesian=True)
        self.retreat = []

    # --- hand motions ------------------------------------------------------------------
    def close_fingers(self, fingers: list[int]) -> dict[int, tuple[list[float], list[Touch]]]:
        """Close ``fingers`` together at CLOSE_SPEED; each stops at its own first sensed touch,
        its limit, or a stall (an unsensed touch blocks the motor). Each finger is still its own
        sub-action for the observation (§3.8.3). -> {k: (proximal angles visited, touches)}."""
        w = self.world
        q_max = self.hand.config.links.max_angle
        angles = w.finger_angles()
        target = {k: float(angles[k]) for k in fingers}
        visited = {k: [float(angles[k])] for k in fingers}
        done: dict[int, list[Touch]] = {}
        links = {k: set(w.finger_links[k]) for k in fingers}
        travel = max([q_max - target[k] for k in fingers], default=0.0)
        n = int(np.ceil(travel / (CLOSE_SPEED * DT))) + CLOSE_EXTRA_STEPS
        for _ in range(n):
            moving = [k for k in fingers if k not in done]
            if not moving:
                break
            for k in moving:
                target[k] = min(q_max, target[k] + CLOSE_SPEED * DT)
                self.finger_targets(k, target[k])
            w.step()
            now = w.finger_angles()
            for k in moving:
                visited[k].append(float(now[k]))
                touches = self.sensing.sensed(links[k])
                if touches:
                    self.finger_targets(k, float(now[k]))
                    done[k] = touches
                elif (target[k] >= q_max and abs(now[k] - q_max) < LIMIT_TOL) or target[k] - now[k] > STALL:
                    done[k] = []
        return {k: (visited[k], done.get(k, [])) for k in fingers}

    def squeeze(self) -> None:
        """Drive every finger a little past where it stopped, at full force (a firm grip); a
        finger the others push open is driven back to where it had got to (the worm drive)."""
        w = self.world
        reached = w.finger_angles()
        target = np.minimum(self.hand.config.links.max_angle, reached + SQUEEZE)
        held = np.zeros(len(reached), bool)
        for k in range(len(reached)):
            self.finger_targets(k, float(target[k]), force=FINGER_FORCE)
        for _ in range(SQUEEZE_STEPS):
            w.step()
            now = w.finger_angles()
            reached = np.maximum(reached, now)
            pushed_open = now < reached - BACKDRIVE_TOL
            for k in np.flatnonzero(pushed_open != held):
                if pushed_open[k]:
                    self.finger_targets(k, float(reached[k]), force=WORM_HOLD)
                else:
                    self.finger_targets(k, float(target[k]), force=FINGER_FORCE)
            held = pushed_open
        for k in np.flatnonzero(held):  # the lift holds with the servos' torque
            self.finger_targets(k, float(target[k]), force=FINGER_FORCE)

    def reorient(self, wrt: WRTConfig, e: np.ndarray, on_object: np.ndarray) -> None:
        """Grasped (``on_object`` (f,) bool, two fingers or more): lift by ``wrt.lift``, turn
        about the vertical through the estimated centre of mass by ``wrt.rotation``, put down;
        then open and back off along −approach (§3.10.3)."""
        w = self.world
        if reorient_holds(on_object):
            self.squeeze()
            P = w.palm_matrix()
            up = shifted(P, [0, 0, wrt.lift])
            if self.cartesian(P, up):
                c = pose.apply(e, w.com[None])[0]
                n = max(2, int(np.ceil(abs(wrt.rotation) / 0.1)))  # IK subgoals ≤ 0.1 rad apart (chosen)
                turns = []
                for a in np.linspace(0, wrt.rotation, n + 1)[1:]:
                    Rz = se3(rpy_matrix([0, 0, a]), [0, 0, 0])
                    Tc = se3(np.eye(3), [c[0], c[1], 0.0])
                    turns.append(Tc @ Rz @ np.linalg.inv(Tc) @ up)
                if self.follow_poses(np.stack(turns)):
                    top = w.palm_matrix()
                    # put down to 5 mm above where it was lifted from (chosen): it drops, not presses
                    self.cartesian(top, shifted(top, [0, 0, -wrt.lift + 0.005]))
        self.set_hand(wrt.spread, np.full(self.hand.n_fingers, wrt.open_angle))
        P = w.palm_matrix()
        away = P.copy()
        away[:3, 3] -= RETREAT_BACK * P[:3, 2]  # straight back out of the grasp, along -approach
        self.cartesian(P, away)
        self.retreat = []
