"""Parametric object meshes at real-world dimensions (metres), for objects without a mesh file.

A recipe is the ``mesh.recipe`` mapping of an ``object.yaml``: ``kind`` plus that kind's
parameters. Every recipe builds a closed (watertight) solid standing on z = 0, centred on the
z axis or, for the power drill, with the handle axis on the z axis. Parts that overlap are
joined with a manifold boolean union so the result is one closed surface (the simulations of
App. C cast rays against it and test points for being inside it).

Open containers (bowl, cup, teacup, pitcher) are walled solids of revolution: the cavity is
outside the mesh, so fingers may enter it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import trimesh

from ..core.pose import rpy_matrix, se3

# Bump when a recipe's geometry changes, so cached artifacts keyed by a mesh digest go stale.
RECIPES_VERSION = 1

SECTIONS = 64  # facets around a solid of revolution: < 0.2 mm chord error at 7 cm radius


class RecipeError(ValueError):
    """A bad recipe: ``field`` is the offending key (``kind`` or a parameter name)."""

    def __init__(self, field: str, problem: str, fix: str):
        super().__init__(f"{field}: {problem}; {fix}")
        self.field, self.problem, self.fix = field, problem, fix


_REQUIRED = object()


@dataclass(frozen=True)
class Param:
    """One recipe parameter: ``length`` (> 0 m), ``size3`` (three lengths) or ``angle`` (rad)."""

    kind: str
    default: object = _REQUIRED
    doc: str = ""

    @property
    def required(self) -> bool:
        return self.default is _REQUIRED


@dataclass(frozen=True)
class Recipe:
    build: Callable[..., trimesh.Trimesh]
    params: dict[str, Param]
    doc: str


# --- small builders -------------------------------------------------------------------------


def _union(parts: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    out = trimesh.boolean.union(parts, engine="manifold")
    return out


def _revolve(profile_rz: np.ndarray) -> trimesh.Trimesh:
    """Solid of revolution about +z of a closed (r, z) profile that starts and ends on the axis."""
    m = trimesh.creation.revolve(np.asarray(profile_rz, float), sections=SECTIONS)
    if m.volume < 0:
        m.invert()
    return m


def _cylinder_x(radius: float, x0: float, x1: float, z: float) -> trimesh.Trimesh:
    """Cylinder along +x from x0 to x1 at height z (axis through y = 0)."""
    c = trimesh.creation.cylinder(radius=radius, height=x1 - x0, sections=SECTIONS)
    c.apply_transform(se3(rpy_matrix([0.0, np.pi / 2, 0.0]), [(x0 + x1) / 2, 0.0, z]))
    return c


def _box(size, centre) -> trimesh.Trimesh:
    b = trimesh.creation.box(extents=np.asarray(size, float))
    b.apply_translation(np.asarray(centre, float))
    return b


def _walled_profile(top_radius, bottom_radius, height, wall, bottom) -> np.ndarray:
    """(r, z) outline of an open, walled vessel: outer wall, rim, inner wall, inner floor."""
    slope = (top_radius - bottom_radius) / height
    inner_bottom = bottom_radius - wall + slope * bottom
    return np.array(
        [
            [0.0, 0.0],
            [bottom_radius, 0.0],
            [top_radius, height],
            [top_radius - wall, height],
            [inner_bottom, bottom],
            [0.0, bottom],
        ]
    )


def _vessel_checks(top_radius, bottom_radius, height, wall, bottom):
    if wall >= min(top_radius, bottom_radius):
        raise RecipeError("wall", f"{wall} m is not thinner than the radius", "use a wall thinner than the radius")
    if bottom >= height:
        raise RecipeError("bottom", f"floor thickness {bottom} m is not below the height {height} m", "make it thinner than the height")


def _outer_radius_at(top_radius, bottom_radius, height, z) -> float:
    return bottom_radius + (top_radius - bottom_radius) * z / height


def _radial_frame(azimuth: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit radial u and tangential v of a handle at ``azimuth`` about +z (from +x)."""
    u = np.array([np.cos(azimuth), np.sin(azimuth), 0.0])
    v = np.array([-np.sin(azimuth), np.cos(azimuth), 0.0])
    return u, v


# --- recipes ---------------------------------------------------------------------------------


def box(size) -> trimesh.Trimesh:
    """A rectangular block ``size`` = (x, y, z) standing on z = 0."""
    return _box(size, [0.0, 0.0, size[2] / 2])


def cylinder(radius, height) -> trimesh.Trimesh:
    """A solid upright cylinder (a can)."""
    return _revolve([[0, 0], [radius, 0], [radius, height], [0, height]])


def tube(outer_radius, inner_radius, height) -> trimesh.Trimesh:
    """An upright ring with a through hole (a roll of tape)."""
    if inner_radius >= outer_radius:
        raise RecipeError("inner_radius", f"{inner_radius} m is not below outer_radius {outer_radius} m", "make the hole smaller than the ring")
    m = trimesh.creation.annulus(r_min=inner_radius, r_max=outer_radius, height=height, sections=SECTIONS)
    m.apply_translation([0, 0, height / 2])
    return m


def bowl(top_radius, bottom_radius, height, wall, bottom) -> trimesh.Trimesh:
    """An open bowl: a flared wall of thickness ``wall`` on a floor ``bottom`` thick."""
    _vessel_checks(top_radius, bottom_radius, height, wall, bottom)
    return _revolve(_walled_profile(top_radius, bottom_radius, height, wall, bottom))


def cup(top_radius, bottom_radius, height, wall, bottom) -> trimesh.Trimesh:
    """An open cup without a handle (same solid as a bowl, usually taller than wide)."""
    return bowl(top_radius, bottom_radius, height, wall, bottom)


def teacup(
    top_radius, bottom_radius, height, wall, bottom, handle_radius, handle_thickness, handle_height, handle_offset,
    handle_azimuth,
) -> trimesh.Trimesh:
    """An open cup with a ring handle in the vertical plane at ``handle_azimuth``.

    The handle is the part outside the cup of a torus (major radius ``handle_radius``, round
    section of diameter ``handle_thickness``) centred ``handle_offset`` out from the outer wall at
    ``handle_height``: an offset > 0 makes the usual ear shape with a wider opening.
    """
    _vessel_checks(top_radius, bottom_radius, height, wall, bottom)
    if abs(handle_offset) >= handle_radius:
        raise RecipeError("handle_offset", f"{handle_offset} m is not within ±handle_radius ({handle_radius} m)", "keep the ring crossing the wall")
    if handle_height - handle_radius - handle_thickness / 2 < 0 or handle_height + handle_radius + handle_thickness / 2 > height:
        raise RecipeError(
            "handle_height", f"the handle ring (radius {handle_radius} m) at {handle_height} m does not fit on the {height} m cup",
            "lower handle_radius or centre the handle on the wall",
        )
    body = _revolve(_walled_profile(top_radius, bottom_radius, height, wall, bottom))
    outer_solid = _revolve(
        [[0, -0.01], [bottom_radius - 0.01 * (top_radius - bottom_radius) / height, -0.01], [top_radius, height], [0, height]]
    )
    u, _ = _radial_frame(handle_azimuth)
    r_at = _outer_radius_at(top_radius, bottom_radius, height, handle_height)
    ring = trimesh.creation.torus(major_radius=handle_radius, minor_radius=handle_thickness / 2, major_sections=48, minor_sections=16)
    # the torus lies in its xy-plane; stand it in the plane of u and z, centred on the outer wall
    ring.apply_transform(se3(rpy_matrix([np.pi / 2, 0.0, handle_azimuth]), u * (r_at + handle_offset) + [0, 0, handle_height]))
    handle = trimesh.boolean.difference([ring, outer_solid], engine="manifold")
    return _union([body, handle])


def pitcher(
    radius, height, wall, bottom, handle_gap, handle_width, handle_depth, handle_bottom, handle_top, handle_azimuth
) -> trimesh.Trimesh:
    """An open jug with a D handle: a vertical bar ``handle_gap`` out from the wall on two struts.

    The bar is ``handle_width`` across (tangential) and ``handle_depth`` deep (radial); the
    struts, as wide and ``handle_depth`` tall, join the wall at ``handle_bottom`` and ``handle_top``.
    """
    _vessel_checks(radius, radius, height, wall, bottom)
    if not (0 < handle_bottom < handle_top - 2 * handle_depth) or handle_top > height:
        raise RecipeError(
            "handle_top", f"the handle span {handle_bottom}..{handle_top} m does not fit on the {height} m body",
            "keep 0 < handle_bottom < handle_top <= height with room for two struts",
        )
    body = _revolve(_walled_profile(radius, radius, height, wall, bottom))
    u, v = _radial_frame(handle_azimuth)
    yaw = rpy_matrix([0.0, 0.0, handle_azimuth])
    r_bar = radius + handle_gap + handle_depth / 2
    bar = _box([handle_depth, handle_width, handle_top - handle_bottom], [0, 0, 0])
    bar.apply_transform(se3(yaw, u * r_bar + [0, 0, (handle_top + handle_bottom) / 2]))
    parts = [body, bar]
    r0 = radius - wall / 2  # struts end inside the wall, never in the cavity
    length = r_bar + handle_depth / 2 - r0
    for zc in (handle_bottom + handle_depth / 2, handle_top - handle_depth / 2):
        s = _box([length, handle_width, handle_depth], [0, 0, 0])
        s.apply_transform(se3(yaw, u * (r0 + length / 2) + [0, 0, zc]))
        parts.append(s)
    return _union(parts)


def cooler(size, handle_height, handle_length, handle_radius, post_radius) -> trimesh.Trimesh:
    """A closed box ``size`` with a carrying bar along x, ``handle_height`` above the lid (bar axis)."""
    sx, sy, sz = size
    if handle_length + 2 * post_radius > sx:
        raise RecipeError("handle_length", f"{handle_length} m with its posts is longer than the lid ({sx} m)", "shorten the handle")
    if handle_height <= handle_radius:
        raise RecipeError("handle_height", f"{handle_height} m leaves no gap under the bar", "raise it above handle_radius")
    body = box(size)
    zb = sz + handle_height
    bar = _cylinder_x(handle_radius, -handle_length / 2 - post_radius, handle_length / 2 + post_radius, zb)
    parts = [body, bar]
    for x in (-handle_length / 2, handle_length / 2):
        p = trimesh.creation.cylinder(radius=post_radius, height=handle_height + 0.01, sections=32)
        p.apply_translation([x, 0.0, sz - 0.005 + (handle_height + 0.01) / 2])
        parts.append(p)
    return _union(parts)


def power_drill(
    battery_size, battery_offset, handle_radius, handle_length, motor_radius, motor_length, motor_rear,
    chuck_radius, chuck_length,
) -> trimesh.Trimesh:
    """A cordless drill standing on its battery pack, handle axis vertical on the z axis.

    Battery block (``battery_size``, centre ``battery_offset`` along x) on the table; a
    cylindrical handle of ``handle_length`` on it; the motor body, a cylinder along +x from
    ``motor_rear`` behind the handle axis, resting on the handle top; the chuck in front.
    """
    bx, by, bz = battery_size
    if handle_radius >= by / 2:
        raise RecipeError("handle_radius", f"{handle_radius} m is wider than the battery", "use a handle narrower than battery_size[1]")
    if motor_rear >= motor_length:
        raise RecipeError("motor_rear", f"{motor_rear} m is not less than motor_length {motor_length} m", "make the motor reach in front of the handle")
    if chuck_radius > motor_radius:
        raise RecipeError("chuck_radius", f"{chuck_radius} m is wider than the motor", "use chuck_radius <= motor_radius")
    battery = _box(battery_size, [battery_offset, 0.0, bz / 2])
    z_motor = bz + handle_length + motor_radius
    overlap = 0.01  # parts interpenetrate so the union is one closed surface
    handle = trimesh.creation.cylinder(radius=handle_radius, height=handle_length + 2 * overlap, sections=SECTIONS)
    handle.apply_translation([0.0, 0.0, bz + handle_length / 2])
    motor = _cylinder_x(motor_radius, -motor_rear, motor_length - motor_rear, z_motor)
    x_front = motor_length - motor_rear
    chuck = _cylinder_x(chuck_radius, x_front - overlap, x_front + chuck_length, z_motor)
    return _union([battery, handle, motor, chuck])


L = "length"
RECIPES: dict[str, Recipe] = {
    "box": Recipe(box, {"size": Param("size3")}, "rectangular block"),
    "cylinder": Recipe(cylinder, {"radius": Param(L), "height": Param(L)}, "solid cylinder"),
    "tube": Recipe(tube, {"outer_radius": Param(L), "inner_radius": Param(L), "height": Param(L)}, "ring / tape roll"),
    "bowl": Recipe(
        bowl, {"top_radius": Param(L), "bottom_radius": Param(L), "height": Param(L), "wall": Param(L), "bottom": Param(L)}, "open bowl"
    ),
    "cup": Recipe(
        cup, {"top_radius": Param(L), "bottom_radius": Param(L), "height": Param(L), "wall": Param(L), "bottom": Param(L)}, "open cup"
    ),
    "teacup": Recipe(
        teacup,
        {
            "top_radius": Param(L), "bottom_radius": Param(L), "height": Param(L), "wall": Param(L), "bottom": Param(L),
            "handle_radius": Param(L), "handle_thickness": Param(L), "handle_height": Param(L),
            "handle_offset": Param("offset", 0.0), "handle_azimuth": Param("angle", -np.pi / 2),
        },
        "open cup with a ring handle",
    ),
    "pitcher": Recipe(
        pitcher,
        {
            "radius": Param(L), "height": Param(L), "wall": Param(L), "bottom": Param(L), "handle_gap": Param(L),
            "handle_width": Param(L), "handle_depth": Param(L), "handle_bottom": Param(L), "handle_top": Param(L),
            "handle_azimuth": Param("angle", -np.pi / 2),
        },
        "jug with a D handle",
    ),
    "cooler": Recipe(
        cooler,
        {"size": Param("size3"), "handle_height": Param(L), "handle_length": Param(L), "handle_radius": Param(L), "post_radius": Param(L)},
        "box with a carrying bar on top",
    ),
    "power_drill": Recipe(
        power_drill,
        {
            "battery_size": Param("size3"), "battery_offset": Param("offset", 0.0), "handle_radius": Param(L),
            "handle_length": Param(L), "motor_radius": Param(L), "motor_length": Param(L), "motor_rear": Param(L),
            "chuck_radius": Param(L), "chuck_length": Param(L),
        },
        "cordless drill on its battery",
    ),
}
RECIPES["ring"] = RECIPES["tube"]


def _check_value(name: str, p: Param, v):
    def number(x) -> float:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not np.isfinite(x):
            raise RecipeError(name, f"{x!r} is not a number", "give a number in metres" if p.kind != "angle" else "give an angle in radians")
        return float(x)

    if p.kind == "size3":
        if not isinstance(v, (list, tuple)) or len(v) != 3:
            raise RecipeError(name, f"{v!r} is not three sizes", "write [x, y, z] in metres")
        out = [number(x) for x in v]
        if min(out) <= 0:
            raise RecipeError(name, f"{v!r} has a size that is not positive", "make every size > 0 m")
        if max(out) > 5.0:
            raise RecipeError(name, f"{v!r} is over 5 m", "give sizes in metres, not millimetres")
        return tuple(out)
    x = number(v)
    if p.kind == L:
        if x <= 0:
            raise RecipeError(name, f"{x} is not positive", "give a length > 0 in metres")
        if x > 5.0:
            raise RecipeError(name, f"{x} m is over 5 m", "give lengths in metres, not millimetres")
    return x


def canonical_recipe(recipe: dict) -> dict:
    """Validated recipe with every parameter (defaults filled, numbers as floats), for hashing."""
    if not isinstance(recipe, dict) or "kind" not in recipe:
        raise RecipeError("kind", "the recipe has no kind", f"add 'kind: <one of {', '.join(sorted(RECIPES))}>'")
    kind = recipe["kind"]
    if kind not in RECIPES:
        raise RecipeError("kind", f"unknown recipe kind {kind!r}", f"use one of {', '.join(sorted(RECIPES))}")
    spec = RECIPES[kind].params
    unknown = sorted(set(recipe) - set(spec) - {"kind"})
    if unknown:
        raise RecipeError(unknown[0], f"'{kind}' has no parameter {unknown[0]!r}", f"use only {', '.join(spec)}")
    out: dict = {"kind": "tube" if kind == "ring" else kind}
    for name, p in spec.items():
        if name not in recipe:
            if p.default is _REQUIRED:
                raise RecipeError(name, f"'{kind}' needs {name!r}", f"add {name} ({'[x, y, z] m' if p.kind == 'size3' else 'm'})")
            out[name] = float(p.default)
        else:
            out[name] = _check_value(name, p, recipe[name])
    return out


def build_recipe(recipe: dict) -> trimesh.Trimesh:
    """Mesh of a recipe mapping (``kind`` + parameters). Raises :class:`RecipeError`."""
    c = canonical_recipe(recipe)
    params = {k: v for k, v in c.items() if k != "kind"}
    mesh = RECIPES[c["kind"]].build(**params)
    if len(mesh.faces) == 0 or not mesh.is_volume:
        raise RecipeError("kind", f"the '{c['kind']}' parameters produce no closed solid", "check the parameters' proportions")
    return mesh
