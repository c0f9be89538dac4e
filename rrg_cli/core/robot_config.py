"""Schema of ``configs/robot.yaml``: the 7-DOF Barrett WAM, its base, the table, collision shapes.

Kinematics are standard Denavit–Hartenberg (Barrett WAM manual): the transform from frame
i-1 to frame i is ``Rz(q_i + theta_offset) · Tz(d) · Tx(a) · Rx(alpha)``. Frame 0 is the robot
base (the shoulder, where joints 1–3 meet), placed in the world by ``base``; frame 7 is the
tool flange; ``flange_to_palm`` places the BarrettHand palm frame (``configs/hand.yaml``).
Collision primitives are given in the DH frame of the link they move with (0 = base).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Optional, Union

from pydantic import Field, field_validator, model_validator

from .configio import Strict, load_model, project_root


class Placement(Strict):
    """A rigid transform: translation (m) and fixed-axis roll/pitch/yaw (rad, URDF order)."""

    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


class DHJoint(Strict):
    """One revolute joint: its DH row, limits, and the mass of the link it drives."""

    name: str
    a: float
    alpha: float
    d: float
    theta_offset: float = 0.0
    lower: float
    upper: float
    mass: float = Field(gt=0, description="kg, of the link this joint moves")
    effort: float = Field(30.0, gt=0, description="N·m")
    velocity: float = Field(2.0, gt=0, description="rad/s")

    @model_validator(mode="after")
    def _limits(self):
        if not self.lower < self.upper:
            raise ValueError("'lower' must be less than 'upper'")
        return self


class Capsule(Strict):
    """A capsule: segment a–b (m, in the link's DH frame) swept by a sphere of ``radius``."""

    kind: Literal["capsule"]
    link: int = Field(ge=0, le=7)
    a: tuple[float, float, float]
    b: tuple[float, float, float]
    radius: float = Field(gt=0)


class Box(Strict):
    """A box of full ``size`` (m) centred at ``xyz`` turned by ``rpy``, in the link's DH frame."""

    kind: Literal["box"]
    link: int = Field(ge=0, le=7)
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    size: tuple[float, float, float]

    @field_validator("size")
    @classmethod
    def _positive(cls, v):
        if any(s <= 0 for s in v):
            raise ValueError("box sizes must be positive")
        return v


class TableConfig(Strict):
    """The table box in the world: top face at ``top_z``, extending ``thickness`` below it."""

    top_z: float = 0.0
    x: tuple[float, float]
    y: tuple[float, float]
    thickness: float = Field(gt=0)

    @model_validator(mode="after")
    def _ranges(self):
        if not (self.x[0] < self.x[1] and self.y[0] < self.y[1]):
            raise ValueError("table 'x' and 'y' must be [min, max] with min < max")
        return self


class IKConfig(Strict):
    """Analytic IK over a sweep of joint 3, the redundant joint (App. B.2.2)."""

    sweep_joint: int = Field(2, ge=0, le=6, description="0-based index of the swept joint")
    sweep_step: float = Field(0.1, gt=0, le=1.0, description="rad between sweep samples")
    tolerance: float = Field(1e-6, gt=0, description="FK check of a solution (m and rad)")


class TrajectoryConfig(Strict):
    """Cartesian interpolation (B.2.4) and the waypoint-consistency test (B.2.1)."""

    step: float = Field(0.02, gt=0, description="m between Cartesian subgoals")
    rot_step: float = Field(0.1, gt=0, description="rad between Cartesian subgoals")
    consistency_position: float = Field(0.05, gt=0, description="m, midpoint FK vs Cartesian midpoint")
    consistency_rotation: float = Field(0.5, gt=0, description="rad, midpoint FK vs Cartesian midpoint")
    candidates_per_step: int = Field(6, ge=1, description="nearest IK solutions tried per waypoint")
    start_tries: int = Field(8, ge=1, description="first-waypoint solutions tried")
    max_start_relax: float = Field(
        0.5, ge=0, lt=1, description="B.2.3: fraction of the first segment an unreachable start may slide"
    )
    dls_iterations: int = Field(8, ge=0)
    dls_damping: float = Field(0.02, gt=0)
    max_joint_step: float = Field(0.3, gt=0, description="rad between consecutive subgoals")


class FeasibilityConfig(Strict):
    """Table-collision margins for F_τ(e) (§3.8.2)."""

    arm_clearance: float = Field(0.01, ge=0, description="m the arm links keep above the table")
    finger_allowance: float = Field(
        0.01, ge=0, description="m the open fingers may press into the table (pads touch it in sweeps)"
    )


class RobotConfig(Strict):
    name: str
    base: Placement
    joints: list[DHJoint] = Field(min_length=7, max_length=7)
    flange_to_palm: Placement
    base_mass: float = Field(20.0, gt=0)
    palm_mass: float = Field(1.2, gt=0)
    table: TableConfig
    collision: list[Annotated[Union[Capsule, Box], Field(discriminator="kind")]] = Field(min_length=1)
    home: tuple[float, float, float, float, float, float, float]
    ik: IKConfig = IKConfig()
    trajectory: TrajectoryConfig = TrajectoryConfig()
    feasibility: FeasibilityConfig = FeasibilityConfig()
    path: Optional[str] = None

    @model_validator(mode="after")
    def _home_in_limits(self):
        for i, (q, j) in enumerate(zip(self.home, self.joints)):
            if not j.lower <= q <= j.upper:
                raise ValueError(f"home[{i}] = {q} is outside joint '{j.name}' limits [{j.lower}, {j.upper}]")
        return self


def load_robot(path: str | Path | None = None) -> RobotConfig:
    """Read ``configs/robot.yaml`` (or ``path``) into a validated :class:`RobotConfig`."""
    p = Path(path) if path else project_root() / "configs" / "robot.yaml"
    return load_model(p, RobotConfig, path=str(p))
