"""Schema of ``objects/<name>/object.yaml``: mesh, physics, resting pose, goal, WRTs, uncertainty.

Frames: the object frame has its origin on the table surface (z = 0 is the table) at the
object's reference point; a pose (x, y, θ) places that frame in the world (table) frame.
WRT waypoints are palm-frame poses in the object frame (see ``configs/hand.yaml`` for the
palm frame: origin at the palm centre, +z out of the palm, +y towards the thumb F3).
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal, Optional

from pydantic import Field, field_validator, model_validator

from .configio import SafeName, Strict, load_model, project_root
from .errors import ConfigError
from .mesh_spec import MeshSpec

WRTKind = Literal["goal", "info", "reorient", "sweep"]

# Memory a grid cell costs (measured with /usr/bin/time -v on the box, 24,025 → 207,025 cells:
# precompute +0.5 kB a cell for one WRT, plan +1.3 kB a cell for three WRTs), rounded up: each
# WRT's Ω table and cluster likelihoods, plus the search's beliefs and likelihood grids.
OMEGA_BYTES_PER_CELL = 600
SEARCH_BYTES_PER_CELL = 512
MAX_GRID_BYTES = 2 * 1024**3  # what the grid arrays may take (the libraries need ~0.3 GB more)


def grid_bytes(cells: int, n_wrts: int) -> int:
    """Estimated memory (bytes) of precompute and planning over a grid of ``cells`` cells."""
    return cells * (OMEGA_BYTES_PER_CELL * n_wrts + SEARCH_BYTES_PER_CELL)


class Waypoint(Strict):
    """Palm pose in the object frame: position (m) and fixed-axis roll/pitch/yaw (rad, URDF order)."""

    xyz: tuple[float, float, float] = Field(description="palm centre in the object frame, m")
    rpy: tuple[float, float, float] = Field((0.0, 0.0, 0.0), description="palm orientation: fixed-axis roll, "
                                            "pitch, yaw, RADIANS (URDF order); [3.1416, 0, 0] faces down")


class WRTConfig(Strict):
    """A world-relative trajectory (§3.6): waypoints relative to the object, fingers, kind."""

    name: SafeName = Field(description="unique within the object; letters, digits, '_' and '-'")
    kind: WRTKind = Field(description="goal (the grasp; the first goal WRT is the one used), info (a touch to "
                                      "learn the pose), reorient (lift and turn the object), sweep")
    waypoints: list[Waypoint] = Field(min_length=2, description="at least two palm poses, first to last; the "
                                                                "hand moves in straight lines between them and "
                                                                "stops at the first contact")
    spread: float = Field(0.0, ge=0.0, le=3.1416, description="BarrettHand spread angle, rad")
    close: bool = Field(True, description="close the fingers at the last waypoint (or at the stop)")
    # Negative: proximal links opened past parallel to the palm normal (the BH8-280 proximal joint
    # opens out towards the palm plane), which widens the mouth between the inward-bent fingertips
    # enough for a handle or a can to enter the hand (App. C hand model).
    open_angle: float = Field(0.0, ge=-1.0, le=1.5, description="finger angle while moving, rad")
    rotation: Optional[float] = Field(None, description="reorient only: object rotation about +z, rad")
    lift: float = Field(0.05, ge=0.0, description="reorient only: lift height before rotating, m")

    @model_validator(mode="after")
    def _rotation_iff_reorient(self):
        if self.kind == "reorient" and self.rotation is None:
            raise ValueError("a 'reorient' WRT needs 'rotation' (rad)")
        if self.kind != "reorient" and self.rotation is not None:
            raise ValueError("'rotation' is only for kind 'reorient'")
        return self


class RequiredContact(Strict):
    """One contact the goal needs (Fig. 4-5): any of ``sensors`` touching the object, optionally
    within ``radius`` of ``near`` (object frame, m) and on the side of the object whose outward
    normal is within ``max_angle`` of ``normal`` (object frame): where a power grasp puts that
    finger, not merely somewhere near it."""

    sensors: list[str] = Field(min_length=1, description="sensor names of configs/hand.yaml, any one of which "
                                                         "must touch")
    near: Optional[tuple[float, float, float]] = Field(None, description="where the contact must be, object "
                                                                         "frame, m (null: anywhere)")
    radius: float = Field(0.04, gt=0, description="how far from 'near' the contact may be, m")
    normal: Optional[tuple[float, float, float]] = Field(None, description="outward surface normal the "
                                                                           "contact must face (null: any)")
    max_angle: float = Field(1.0472, gt=0, le=3.1416, description="rad, about normal (default 60°)")

    @field_validator("normal")
    @classmethod
    def _unit_normal(cls, v):
        if v is not None and not sum(c * c for c in v) > 1e-12:
            raise ValueError("a required contact's normal must be a non-zero direction")
        return v


class GoalConfig(Strict):
    """Goal region of Fig. 4-5: tolerances on e⁻¹·w, and the required contacts."""

    x_tol: float = Field(gt=0, description="success needs |x| of e⁻¹·w within this, m")
    y_tol: float = Field(gt=0, description="success needs |y| of e⁻¹·w within this, m")
    theta_tol: Optional[float] = Field(None, gt=0, description="and |θ| within this, rad (null: any θ, for a "
                                                               "rotationally symmetric object)")
    contacts: list[RequiredContact] = Field(default_factory=list, description="contacts the grasp must make")


class GridSpec(Strict):
    """The belief grid around the estimate: cells along x, y, θ and their spacing."""

    shape: tuple[int, int, int] = Field(description="cells along x, y, θ; odd, so the estimate is a cell")
    spacing: tuple[float, float, float] = Field(description="cell size along x (m), y (m), θ (rad)")

    @field_validator("shape")
    @classmethod
    def _odd_positive(cls, v):
        if any(n < 1 or n % 2 == 0 for n in v):
            raise ValueError("each grid dimension must be a positive odd number so the estimate is a cell")
        return v

    @field_validator("spacing")
    @classmethod
    def _positive(cls, v):
        if any(s <= 0 for s in v):
            raise ValueError("grid spacings must be positive")
        return v

    @property
    def cells(self) -> int:
        return self.shape[0] * self.shape[1] * self.shape[2]


class UncertaintyPreset(Strict):
    """Initial Gaussian belief (σx, σy, σθ) and its grid."""

    sigma: tuple[float, float, float] = Field(description="standard deviations σx (m), σy (m), σθ (rad)")
    grid: GridSpec = Field(description="the belief grid of this preset")

    @field_validator("sigma")
    @classmethod
    def _sigma_positive(cls, v):
        if any(s <= 0 for s in v):
            raise ValueError("every σ (x m, y m, θ rad) must be positive")
        return v


class ObjectConfig(Strict):
    """One object: ``objects/<name>/object.yaml`` (or any folder holding an ``object.yaml``)."""

    name: SafeName = Field(description="the object's name, used in artifact and run file names")
    description: str = Field("", description="free text")
    mesh: MeshSpec = Field(description="the shape and its placement in the object frame")
    mass: float = Field(gt=0, description="kg (the physics backend)")
    friction: float = Field(gt=0, description="Coulomb friction coefficient against the hand and table")
    com: Optional[tuple[float, float, float]] = Field(None, description="centre of mass in the object frame, m "
                                                                        "(null: the origin)")
    resting_pose: tuple[float, float, float] = Field(description="nominal pose (x m, y m, θ rad) on the table, "
                                                                 "world frame: the initial estimate e₀")
    goal: GoalConfig = Field(description="the goal region and required contacts (Fig. 4-5)")
    wrts: list[WRTConfig] = Field(min_length=1, description="the world-relative trajectories (§3.6): names "
                                                            "unique, at least one of kind 'goal'")
    uncertainty: dict[str, UncertaintyPreset] = Field(description="named initial beliefs; 'high' and 'low' "
                                                                  "are required")
    folder: Optional[str] = Field(None, description="set by the loader (do not write it)")

    @model_validator(mode="after")
    def _wrts(self):
        names = [w.name for w in self.wrts]
        if len(set(names)) != len(names):
            raise ValueError("WRT names must be unique")
        if not any(w.kind == "goal" for w in self.wrts):
            raise ValueError("at least one WRT must have kind 'goal'")
        if "high" not in self.uncertainty or "low" not in self.uncertainty:
            raise ValueError("uncertainty needs the presets 'high' and 'low'")
        return self

    def key_dump(self, exclude: set[str] = frozenset()) -> dict:
        """The config as cache keys read it (JSON types): ``model_dump`` with the mesh block's
        newer placement fields only when set (:meth:`MeshSpec.key_dump`)."""
        out = self.model_dump(mode="json", exclude=set(exclude) | {"mesh"})
        return {**out, "mesh": self.mesh.key_dump()} if "mesh" not in exclude else out

    @property
    def goal_wrt(self) -> WRTConfig:
        return next(w for w in self.wrts if w.kind == "goal")

    def wrt(self, name: str) -> WRTConfig:
        for w in self.wrts:
            if w.name == name:
                return w
        raise ConfigError(
            f"object '{self.name}' has no WRT '{name}'; choose one of: {', '.join(x.name for x in self.wrts)}."
        )

    def preset(self, level: str) -> UncertaintyPreset:
        if level not in self.uncertainty:
            raise ConfigError(
                f"object '{self.name}' has no uncertainty preset '{level}'; choose one of: "
                f"{', '.join(self.uncertainty)}."
            )
        return self.uncertainty[level]

    @property
    def path(self) -> Path:
        return Path(self.folder) / "object.yaml"


def objects_dir() -> Path:
    return project_root() / "objects"


def list_objects() -> list[str]:
    d = objects_dir()
    return sorted(p.parent.name for p in d.glob("*/object.yaml"))


def load_object(name_or_path: str | Path) -> ObjectConfig:
    """Load an object by name (``objects/<name>/object.yaml``) or by a path to its YAML or folder."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") and p.is_file():
        path = p
    elif p.is_dir() and (p / "object.yaml").is_file():
        path = p / "object.yaml"
    else:
        path = objects_dir() / str(name_or_path) / "object.yaml"
        if not path.is_file():
            known = ", ".join(list_objects()) or "(none)"
            raise ConfigError(
                f"unknown object '{name_or_path}': no {path}; use one of: {known}, or a path to an object.yaml."
            )
    cfg = load_model(path, ObjectConfig, folder=str(path.parent.resolve()))
    _check_grid_memory(cfg, path)
    return cfg


def _check_grid_memory(cfg: ObjectConfig, path: Path) -> None:
    for level, preset in cfg.uncertainty.items():
        need = grid_bytes(preset.grid.cells, len(cfg.wrts))
        if need > MAX_GRID_BYTES:
            raise ConfigError(
                f"{path}: field 'uncertainty.{level}.grid.shape': {preset.grid.cells:,} cells with "
                f"{len(cfg.wrts)} WRT(s) need about {need / 1024**3:,.1f} GB, too large for memory "
                f"(at most {MAX_GRID_BYTES / 1024**3:.0f} GB); use fewer cells or a coarser spacing."
            )
