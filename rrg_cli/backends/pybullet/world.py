"""The PyBullet world's set-up and state: the table, the WAM + BarrettHand from our URDF, the
object as a dynamic body, stepping, and what the object went through (tilt, travel, off the
table) since it was placed.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Callable

import numpy as np

from ...core import pose
from ...core.errors import RrgError
from ...core.object_config import ObjectConfig
from ...geometry.hand import HandModel
from ...geometry.mesh import load_object_mesh, mesh_digest
from ...robot.urdf import ARM_JOINTS, PALM_LINK, finger_joint_names, finger_link_names, write_urdf
from ...robot.wam import Robot
from .bullet import bullet_client, c_stdout_to_stderr, pb, pose_matrix, quat
from .collision import hulls_obj, standing_hulls

# Each constant says where its value comes from: the thesis, a datasheet, a measurement, or
# "chosen" with the reason. The thesis's own simulation used ODE and states none of these (§4.1.1).
DT = 1.0 / 240.0  # s per step: pybullet's default; with control.py's speeds nothing moves more
#                   than ~1 mm per step (no tunnelling, measured in issue 4)
SOLVER_ITERATIONS = 50  # pybullet's default, set explicitly so a pybullet upgrade cannot change it
GRAVITY = -9.81  # m/s², standard gravity
# Bullet combines two bodies' lateral frictions by their product (btManifoldResult::
# calculateCombinedFriction), and spinning/rolling friction as spin₁·μ₂ + spin₂·μ₁.
TABLE_FRICTION = 0.5  # chosen: object on table μ = 0.5 · the object's ``friction`` (a smooth,
#                      laminated table top; the objects' yaml ``friction`` is against the fingers)
ROBOT_FRICTION = 1.0  # chosen: finger or palm on object μ = the object's ``friction`` itself
# Chosen, small: resist an object spinning or rolling in place on the table or in the hand
# (spinning 0.0005 m against the table, 0.001 m against the fingers; pybullet's default is 0)
SPINNING_FRICTION = 0.001  # m
ROLLING_FRICTION = 0.0001  # m
# Bullet pads every convex hull by its collision margin; pybullet's default is 1 mm (measured:
# getDynamicsInfo). Chosen: half of it, so the object is at most 0.5 mm fatter than its mesh
OBJECT_MARGIN = 0.0005  # m
DROP_HEIGHT = 1e-4  # m above the table an object is placed at, then let settle. Chosen
SETTLE_STEPS = 30  # 0.125 s for a placed object to come to rest on the table. Chosen
OFF_TABLE_DROP = 0.05  # m below the table top at which an object has fallen off. Chosen


def planar(T: np.ndarray) -> np.ndarray:
    """The table-plane pose (x, y, yaw) of a 4×4 (yaw of its x axis). -> (3,)."""
    return np.array([T[0, 3], T[1, 3], np.arctan2(T[1, 0], T[0, 0])])


def tilt(T: np.ndarray) -> float:
    """Angle between a body's z axis and the vertical, rad."""
    return float(np.arccos(np.clip(T[2, 2], -1.0, 1.0)))


class World:
    """One PyBullet client holding the table, the robot and the object of ``cfg``.

    Body and joint handles: ``table``, ``body`` (the robot), ``obj``; ``arm`` (7 joint
    indices), ``palm_link``, ``spread_joint`` (per finger, None where it has none),
    ``prox_joint``, ``dist_joint``; ``link_part`` maps a robot link to (finger k, segment:
    1 proximal, 2 distal), the palm to (-1, 0); ``finger_links[k]`` lists finger k's links.

    State since :meth:`place`: ``max_tilt``, ``max_travel`` (m from the placed pose),
    ``off_table``; ``steps`` counts every simulated step. ``on_step`` (if set) is called
    after each.
    """

    def __init__(self, cfg: ObjectConfig, robot: Robot, gui: bool = False):
        self.cfg = cfg
        self.robot = robot
        self.hand: HandModel = robot.hand
        self.mesh = load_object_mesh(cfg)
        self.steps = 0
        self.on_step: Callable[[World], None] | None = None
        try:
            with c_stdout_to_stderr():
                self.sim = bullet_client.BulletClient(connection_mode=pb.GUI if gui else pb.DIRECT)
        except Exception as exc:  # pybullet raises a bare error when no display is there
            raise RrgError(f"cannot open the PyBullet {'window' if gui else 'world'} ({exc}); "
                           f"drop --gui on a machine without a display.") from None
        s = self.sim
        s.setGravity(0, 0, GRAVITY)
        s.setTimeStep(DT)
        s.setPhysicsEngineParameter(numSolverIterations=SOLVER_ITERATIONS)
        self._build_table()
        self._build_robot()
        self._build_object()
        self.placed = np.asarray(cfg.resting_pose, float)
        self.max_tilt = 0.0
        self.max_travel = 0.0
        self.off_table = False

    # --- set-up ------------------------------------------------------------------------
    def _build_table(self) -> None:
        t = self.robot.config.table
        half = [(t.x[1] - t.x[0]) / 2, (t.y[1] - t.y[0]) / 2, t.thickness / 2]
        centre = [(t.x[1] + t.x[0]) / 2, (t.y[1] + t.y[0]) / 2, t.top_z - t.thickness / 2]
        s = self.sim
        col = s.createCollisionShape(pb.GEOM_BOX, halfExtents=half)
        vis = s.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=[0.55, 0.4, 0.25, 1])
        self.table = s.createMultiBody(0, col, vis, basePosition=centre)
        s.changeDynamics(self.table, -1, lateralFriction=TABLE_FRICTION)
        self.table_top = t.top_z

    def _build_robot(self) -> None:
        s = self.sim
        tmp = Path(tempfile.mkdtemp(prefix="rrg-urdf-"))
        try:
            path = write_urdf(self.robot, None, tmp / "wam_bh.urdf")
            self.body = s.loadURDF(str(path), useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        joints, links = {}, {}
        for j in range(s.getNumJoints(self.body)):
            info = s.getJointInfo(self.body, j)
            joints[info[1].decode()] = j
            links[info[12].decode()] = j
        self.arm = [joints[n] for n in ARM_JOINTS]
        self.palm_link = links[PALM_LINK]
        F = self.hand.n_fingers
        spread = [joints.get(finger_joint_names(f.name)[0]) for f in self.hand.config.fingers]
        self.spread_joint = [j if j is not None and s.getJointInfo(self.body, j)[2] == pb.JOINT_REVOLUTE else None
                             for j in spread]
        self.prox_joint = [joints[finger_joint_names(f.name)[1]] for f in self.hand.config.fingers]
        self.dist_joint = [joints[finger_joint_names(f.name)[2]] for f in self.hand.config.fingers]
        # which link is which part of which finger, for mapping contacts to sensors
        self.link_part: dict[int, tuple[int, int]] = {self.palm_link: (-1, 0)}
        for k, f in enumerate(self.hand.config.fingers):
            _, prox, dist = finger_link_names(f.name)
            self.link_part[links[prox]] = (k, 1)
            self.link_part[links[dist]] = (k, 2)
        self.finger_links = [[l for l, (k, _) in self.link_part.items() if k == f] for f in range(F)]
        for j in range(s.getNumJoints(self.body)):
            s.changeDynamics(self.body, j, lateralFriction=ROBOT_FRICTION)

    def _build_object(self) -> None:
        s = self.sim
        cfg, mesh = self.cfg, self.mesh
        hulls = standing_hulls(mesh, mesh_digest(cfg), stem=cfg.name)
        tmp = Path(tempfile.mkdtemp(prefix="rrg-obj-"))
        try:
            obj = tmp / "hulls.obj"
            hulls_obj(hulls, obj)
            col = s.createCollisionShape(pb.GEOM_MESH, fileName=str(obj))
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        vis = s.createVisualShape(pb.GEOM_MESH, vertices=np.asarray(mesh.vertices).tolist(),
                                  indices=np.asarray(mesh.faces).reshape(-1).tolist(), rgbaColor=[0.2, 0.5, 0.85, 1])
        if cfg.com is not None:
            com = np.asarray(cfg.com, float)
        elif mesh.is_watertight and mesh.volume > 0:
            com = np.asarray(mesh.center_mass, float)
        else:
            com = np.asarray(mesh.bounds.mean(axis=0), float)
        self.com = com
        self.obj = s.createMultiBody(cfg.mass, col, vis, basePosition=[0, 0, 0], baseInertialFramePosition=com.tolist())
        # mass: the object's yaml; inertia: a solid box of the mesh's extent about the centre of
        # mass (chosen, a hollow cup or pitcher has more); centre of mass: the yaml's ``com``, else
        # the mesh's at uniform density
        ext = mesh.bounds[1] - mesh.bounds[0]
        inertia = cfg.mass / 12.0 * np.array([ext[1] ** 2 + ext[2] ** 2, ext[0] ** 2 + ext[2] ** 2, ext[0] ** 2 + ext[1] ** 2])
        s.changeDynamics(self.obj, -1, lateralFriction=cfg.friction, localInertiaDiagonal=inertia.tolist(),
                         spinningFriction=SPINNING_FRICTION, rollingFriction=ROLLING_FRICTION,
                         collisionMargin=OBJECT_MARGIN)

    # --- placing -----------------------------------------------------------------------
    def place(self, true_pose: np.ndarray, arm_q: np.ndarray) -> None:
        """Object at ``true_pose`` (3,) just above the table, at rest; arm joints at ``arm_q``
        (7,); the object's history (tilt, travel, off table) starts again."""
        s = self.sim
        self.placed = np.asarray(true_pose, float).reshape(3).copy()
        T = pose.matrix(self.placed)
        T[2, 3] = self.table_top + DROP_HEIGHT
        # pybullet places a body by its inertial frame (the centre of mass)
        s.resetBasePositionAndOrientation(self.obj, (T[:3, :3] @ self.com + T[:3, 3]).tolist(), quat(T[:3, :3]))
        s.resetBaseVelocity(self.obj, [0, 0, 0], [0, 0, 0])
        for j, q in zip(self.arm, arm_q):
            s.resetJointState(self.body, j, float(q))
        self.max_tilt = 0.0
        self.max_travel = 0.0
        self.off_table = False

    # --- stepping and state ------------------------------------------------------------
    def step(self) -> None:
        """One simulated step; the object's history updated."""
        self.sim.stepSimulation()
        self.steps += 1
        W = self.object_matrix()
        self.max_tilt = max(self.max_tilt, tilt(W))
        self.max_travel = max(self.max_travel, float(np.linalg.norm(W[:2, 3] - self.placed[:2])))
        t = self.robot.config.table
        on_top = t.x[0] <= W[0, 3] <= t.x[1] and t.y[0] <= W[1, 3] <= t.y[1]
        if not on_top or W[2, 3] < self.table_top - OFF_TABLE_DROP:
            self.off_table = True
        if self.on_step is not None:
            self.on_step(self)

    def object_matrix(self) -> np.ndarray:
        """The object's frame (its mesh origin, not its centre of mass) in the world. -> (4, 4)."""
        pos, orn = self.sim.getBasePositionAndOrientation(self.obj)  # of the centre of mass
        T = pose_matrix(pos, orn)
        T[:3, 3] -= T[:3, :3] @ self.com
        return T

    def palm_matrix(self) -> np.ndarray:
        """The palm frame in the world. -> (4, 4)."""
        return self.link_matrix(self.palm_link)

    def link_matrix(self, link: int) -> np.ndarray:
        """A robot link's frame in the world. -> (4, 4)."""
        st = self.sim.getLinkState(self.body, link, computeForwardKinematics=True)
        return pose_matrix(st[4], st[5])

    def arm_q(self) -> np.ndarray:
        """The arm's joint angles now. -> (7,)."""
        return np.array([st[0] for st in self.sim.getJointStates(self.body, self.arm)])

    def finger_angles(self) -> np.ndarray:
        """Each finger's proximal joint angle now. -> (f,)."""
        return np.array([st[0] for st in self.sim.getJointStates(self.body, self.prox_joint)])

    def finger_of(self, link: int) -> int:
        """The finger a robot link belongs to; -1 for the palm and the arm."""
        return self.link_part.get(link, (-1, 0))[0]

    def close(self) -> None:
        try:
            self.sim.disconnect()
        except Exception:
            pass
