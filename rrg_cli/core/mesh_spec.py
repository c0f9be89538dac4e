"""Schema of ``object.yaml``'s ``mesh:`` block: where the mesh comes from and how it is placed
in the object frame (z = 0 on the table, +z up, the origin at the object's reference point).

Placement runs in this fixed order (``rrg_cli/geometry/placement.py``), each step in the frame
the previous one left:

1. ``units`` and ``scale``: coordinates × (0.001 if ``units: mm``) × ``scale``, to metres;
2. ``up_axis``: the named file axis turned to +z (a quarter or half turn);
3. ``rotation``: any further rotation (roll-pitch-yaw in degrees, or a quaternion);
4. ``stable_pose``: the most probable resting pose on a plane (trimesh), if asked;
5. ``origin`` then ``axis``: the reference point (``origin``; ``axis`` replaces its x and y)
   moves to (0, 0, 0);
6. ``translation``: a last shift in the object frame, metres.

A YAML that uses none of the fields added after ``up_axis``/``origin`` places the mesh, and
hashes it (``mesh_digest``), exactly as before they existed: no cache is invalidated.
"""

from __future__ import annotations

import math
from typing import Literal, Optional, Union

from pydantic import Field, StrictInt, field_validator, model_validator

from .configio import Strict

UpAxis = Literal["+z", "+y", "-y", "+x", "-x", "-z"]
ORIGINS = ("bottom_center", "as_is", "com")


class RotationSpec(Strict):
    """A rotation of the mesh (step 3): exactly one of ``rpy_deg`` or ``quaternion``."""

    rpy_deg: Optional[tuple[float, float, float]] = Field(
        None, description="roll, pitch, yaw in DEGREES about the fixed x, y, z axes, applied in that order "
                          "(the URDF convention)")
    quaternion: Optional[tuple[float, float, float, float]] = Field(
        None, description="unit quaternion [x, y, z, w] (scalar last, as ROS and scipy write it); normalised")

    @model_validator(mode="after")
    def _one(self):
        if (self.rpy_deg is None) == (self.quaternion is None):
            raise ValueError("give exactly one of 'rpy_deg' or 'quaternion'")
        if self.quaternion is not None and not sum(q * q for q in self.quaternion) > 1e-12:
            raise ValueError("a quaternion must not be all zeros")
        return self


class AxisSpec(Strict):
    """The object's vertical z axis (step 5): exactly one of ``through`` or ``cylinder``."""

    through: Optional[tuple[float, float]] = Field(
        None, description="[x, y] in metres, in the frame after steps 1-4: the vertical line through this "
                          "point becomes the z axis")
    cylinder: Optional[Union[Literal["all"], StrictInt]] = Field(
        None, description="fit the axis to a cylinder-like part: 'all' (the whole mesh) or a part index "
                          "(0 = the connected piece with the largest surface area, 1 the next, ...); the axis "
                          "is the centre of a least-squares circle through the part's side-wall vertices "
                          "(faces within 60 deg of vertical), so a scan open on one side still centres")

    @model_validator(mode="after")
    def _one(self):
        if (self.through is None) == (self.cylinder is None):
            raise ValueError("give exactly one of 'through' or 'cylinder'")
        return self

    @field_validator("cylinder", mode="before")
    @classmethod
    def _index(cls, v):
        # one sentence here rather than pydantic's one per member of the union
        if v is not None and v != "all" and (isinstance(v, bool) or not isinstance(v, int) or v < 0):
            raise ValueError(f"{v!r} is not a part; give 'all' or a part index counted from 0, the largest part")
        return v


class MeshSpec(Strict):
    """A mesh file or a parametric recipe, and how it is placed in the object frame."""

    file: Optional[str] = Field(
        None, description="mesh file (OBJ, STL, PLY, GLB/glTF, OFF), open or several bodies allowed; a relative "
                          "path is relative to the object's folder (and must stay inside it or the project)")
    recipe: Optional[dict] = Field(
        None, description="a parametric shape instead of a file: 'kind' (box, cylinder, tube, cup, bowl, teacup, "
                          "pitcher, cooler, power_drill) and that kind's sizes in metres (rrg_cli/geometry/recipes.py)")
    units: Literal["m", "mm"] = Field("m", description="the file's length unit (step 1)")
    scale: float = Field(1.0, gt=0, description="extra factor on the coordinates after 'units' (step 1)")
    up_axis: UpAxis = Field("+z", description="the file axis that points up, turned to +z (step 2)")
    rotation: Optional[RotationSpec] = Field(None, description="a further rotation (step 3)")
    stable_pose: bool = Field(
        False, description="rest the mesh in its most probable stable pose on a plane, by "
                           "trimesh.poses.compute_stable_poses on its convex hull (step 4)")
    origin: Union[Literal["bottom_center", "as_is", "com"], tuple[float, float, float]] = Field(
        "bottom_center", description="the reference point moved to (0, 0, 0) (step 5): 'bottom_center' (centre of the "
                                     "bounding box's bottom), 'com' (centroid in x, y at the bottom's height: the "
                                     "volume centroid of a closed mesh, else the surface's), 'as_is' (none), or a "
                                     "point [x, y, z] in metres in the frame after step 4")
    axis: Optional[AxisSpec] = Field(None, description="the vertical axis the object turns about: replaces the "
                                                       "x and y of 'origin' (step 5)")
    translation: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.0), description="a last shift of the placed mesh, metres, object frame (step 6)")

    @field_validator("origin", mode="before")
    @classmethod
    def _origin(cls, v):
        point = isinstance(v, (list, tuple)) and len(v) == 3 and all(
            isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in v)
        if (v not in ORIGINS) if isinstance(v, str) else not point:
            raise ValueError(f"{v!r} is not an origin; use one of {', '.join(ORIGINS)} or a point [x, y, z] of finite numbers, metres")
        return v

    @model_validator(mode="after")
    def _one_source(self):
        if (self.file is None) == (self.recipe is None):
            raise ValueError("give exactly one of 'file' or 'recipe'")
        if self.recipe is not None and "kind" not in self.recipe:
            raise ValueError("a recipe needs a 'kind'")
        return self

    def key_dump(self) -> dict:
        """The mesh block as cache keys read it: the fields it had before placement (file,
        recipe, scale, up_axis, origin), plus each newer one that is not at its default, so
        that a YAML written before them keeps its calibration and trial keys."""
        out = self.model_dump(mode="json", include={"file", "recipe", "scale", "up_axis", "origin"})
        out.update({k: v for k, v in self.placement_digest_fields().items() if k not in out})
        return out

    def placement_digest_fields(self) -> dict:
        """The placement fields a cache key reads. The three older fields always; a newer one
        only when it differs from its default, so that a YAML written before it existed keeps
        its digest (and every cache made from it)."""
        out: dict = {"scale": float(self.scale), "up_axis": self.up_axis,
                     "origin": self.origin if isinstance(self.origin, str) else [float(v) for v in self.origin]}
        if self.units != "m":
            out["units"] = self.units
        if self.rotation is not None:
            out["rotation"] = self.rotation.model_dump(mode="json", exclude_none=True)
        if self.stable_pose:
            out["stable_pose"] = True
        if self.axis is not None:
            out["axis"] = self.axis.model_dump(mode="json", exclude_none=True)
        if any(self.translation):
            out["translation"] = [float(v) for v in self.translation]
        if set(out) - {"scale", "up_axis", "origin"} or not isinstance(self.origin, str) or self.origin == "com":
            out["placement_version"] = PLACEMENT_VERSION
        return out


# Bump when the meaning of a newer placement field changes (the older three never do).
PLACEMENT_VERSION = 1
