"""URDF of the WAM (from its DH rows) with the BarrettHand BH8-280 (from hand.yaml), as text.

No free WAM/BarrettHand model is available offline, so the project writes its own from
primitives. The DH convention rotates before it translates, URDF the other way round, so
URDF link i carries the frame ``D_{i-1}·Rz(q_i)`` (joint i's axis is its z) and joint i's
origin is the previous row's constant part ``C_{i-1} = Tz(d)·Tx(a)·Rx(α)``; DH frame i is then
``link_i · C_i``, which is where link i's collision primitives (given in DH frame i) go.

The hand follows ``geometry/hand.py``'s ``link_frames`` exactly: each finger's knuckle frame
has x = d × z, y = d (closing direction), z = palm z; the proximal joint turns about −x
(so +q turns the link from +z towards d); the distal joint sits ``proximal_length`` along
the proximal link and is coupled to it (mimic: ``coupling``·q + ``distal_offset``). F1 and F2
share the spread (F2 mimics F1; each spread axis is ``spread_sign``·z); F3 has no spread.
The base pose is written as a fixed joint from a ``world`` root, so the file loads at the origin.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..core.object_config import WRTConfig
from ..core.pose import frame_along, matrix_rpy, rpy_matrix, se3
from ..core.robot_config import Box, Capsule
from ..geometry.hand import HandModel
from .wam import Robot

WORLD_LINK = "world"
BASE_LINK = "wam_base"
ARM_LINKS = tuple(f"wam_link{i}" for i in range(1, 8))
ARM_JOINTS = tuple(f"wam_j{i}" for i in range(1, 8))
FLANGE_LINK = "wam_flange"
PALM_LINK = "bh_palm"


def proximal_lower_limit() -> float:
    """Lower limit of the proximal finger joints: the most negative ``open_angle`` a WRT may use.

    Objects open the fingers past parallel (negative angles) so a handle fits between the tips;
    the bound is read from :class:`WRTConfig` so the URDF and the YAML schema cannot disagree.
    """
    bounds = [m.ge for m in WRTConfig.model_fields["open_angle"].metadata if getattr(m, "ge", None) is not None]
    return min(0.0, float(min(bounds))) if bounds else 0.0


def finger_link_names(finger: str) -> tuple[str, str, str]:
    """(knuckle, proximal, distal) link names of a finger, e.g. ``f1``."""
    return f"bh_{finger}_knuckle", f"bh_{finger}_proximal", f"bh_{finger}_distal"


def finger_joint_names(finger: str) -> tuple[str, str, str]:
    """(spread, proximal, distal) joint names of a finger (F3's spread joint is fixed)."""
    return f"bh_{finger}_spread", f"bh_{finger}_prox", f"bh_{finger}_dist"


def _fmt(v) -> str:
    return " ".join(f"{float(x):.9g}" for x in np.atleast_1d(v))


def _origin(parent: ET.Element, T: np.ndarray) -> None:
    ET.SubElement(parent, "origin", xyz=_fmt(T[:3, 3]), rpy=_fmt(matrix_rpy(T[:3, :3])))


def _shape(link: ET.Element, T: np.ndarray, geom: str, attrs: dict, rgba: str) -> None:
    for tag in ("visual", "collision"):
        el = ET.SubElement(link, tag)
        _origin(el, T)
        ET.SubElement(ET.SubElement(el, "geometry"), geom, **attrs)
        if tag == "visual":
            ET.SubElement(ET.SubElement(el, "material", name=f"c{rgba.replace(' ', '_')}"), "color", rgba=rgba)


def _inertial(link: ET.Element, mass: float, T: np.ndarray, inertia_diag) -> None:
    """Inertial block: mass at T with principal moments ``inertia_diag`` along T's axes."""
    el = ET.SubElement(link, "inertial")
    _origin(el, T)
    ET.SubElement(el, "mass", value=f"{mass:.9g}")
    ix, iy, iz = (max(float(v), 1e-7) for v in inertia_diag)
    ET.SubElement(el, "inertia", ixx=f"{ix:.9g}", ixy="0", ixz="0", iyy=f"{iy:.9g}", iyz="0", izz=f"{iz:.9g}")


def _cylinder_inertia(m: float, r: float, length: float) -> tuple[float, float, float]:
    side = m * (3 * r * r + length * length) / 12.0
    return side, side, 0.5 * m * r * r


def _box_inertia(m: float, size) -> tuple[float, float, float]:
    x, y, z = size
    return m * (y * y + z * z) / 12.0, m * (x * x + z * z) / 12.0, m * (x * x + y * y) / 12.0


def _dh_constant(robot: Robot, i: int) -> np.ndarray:
    """C_i = Tz(d)·Tx(a)·Rx(α) of DH row i (0-based). -> (4, 4)."""
    dh = robot.dh
    return se3(rpy_matrix((dh["alpha"][i], 0.0, 0.0)), (dh["a"][i], 0.0, dh["d"][i]))


def _arm_link(robot: Robot, name: str, dh_index: int, offset: np.ndarray, mass: float) -> ET.Element:
    """A URDF link with the collision primitives of DH link ``dh_index``; ``offset`` = link ← DH frame."""
    link = ET.Element("link", name=name)
    prims = [c for c in robot.config.collision if c.link == dh_index]
    inertial_done = False
    for c in prims:
        if isinstance(c, Capsule):
            a, b = np.asarray(c.a, float), np.asarray(c.b, float)
            F = offset @ frame_along(a, b)
            length = float(np.linalg.norm(b - a))
            if length > 1e-9:
                _shape(link, F, "cylinder", {"radius": f"{c.radius:.9g}", "length": f"{length:.9g}"}, "0.8 0.8 0.8 1")
            for end in (a, b):
                _shape(link, offset @ se3(np.eye(3), end), "sphere", {"radius": f"{c.radius:.9g}"}, "0.8 0.8 0.8 1")
            if not inertial_done:
                _inertial(link, mass, F, _cylinder_inertia(mass, c.radius, length))
                inertial_done = True
        elif isinstance(c, Box):
            F = offset @ se3(rpy_matrix(c.rpy), c.xyz)
            _shape(link, F, "box", {"size": _fmt(c.size)}, "0.8 0.8 0.8 1")
            if not inertial_done:
                _inertial(link, mass, F, _box_inertia(mass, c.size))
                inertial_done = True
    if not inertial_done:  # a link with no shape of its own (the wrist's middle links)
        r = 0.04
        _inertial(link, mass, offset, (0.4 * mass * r * r,) * 3)
    return link


def _joint(robot_el, name, kind, parent, child, T, axis=None, limits=None, mimic=None) -> ET.Element:
    j = ET.SubElement(robot_el, "joint", name=name, type=kind)
    _origin(j, T)
    ET.SubElement(j, "parent", link=parent)
    ET.SubElement(j, "child", link=child)
    if axis is not None:
        ET.SubElement(j, "axis", xyz=_fmt(axis))
    if limits is not None:
        lo, hi, effort, vel = limits
        ET.SubElement(j, "limit", lower=f"{lo:.9g}", upper=f"{hi:.9g}", effort=f"{effort:.9g}", velocity=f"{vel:.9g}")
    if mimic is not None:
        ET.SubElement(j, "mimic", joint=mimic[0], multiplier=f"{mimic[1]:.9g}", offset=f"{mimic[2]:.9g}")
    return j


def _hand(robot_el: ET.Element, robot: Robot, hand: HandModel) -> None:
    cfg = hand.config
    palm = ET.SubElement(robot_el, "link", name=PALM_LINK)
    hx, hy = cfg.palm.half_extent
    size = (2 * hx, 2 * hy, cfg.palm.depth)
    T = se3(np.eye(3), (0.0, 0.0, -0.5 * cfg.palm.depth))
    _shape(palm, T, "box", {"size": _fmt(size)}, "0.3 0.3 0.3 1")
    _inertial(palm, robot.config.palm_mass, T, _box_inertia(robot.config.palm_mass, size))
    _joint(robot_el, "bh_palm_mount", "fixed", FLANGE_LINK, PALM_LINK, robot.flange_to_palm)

    L = cfg.links
    z = np.array([0.0, 0.0, 1.0])
    master = next((f.name for f in cfg.fingers if f.spread_sign != 0.0), None)
    m_prox, m_dist = 0.1, 0.06  # kg, BH8-280 finger links
    lower = proximal_lower_limit()
    distal_lower = min(0.0, L.distal_offset + L.coupling * lower)  # the coupled distal angle at ``lower``
    for f in cfg.fingers:
        knuckle, proximal, distal = finger_link_names(f.name)
        j_spread, j_prox, j_dist = finger_joint_names(f.name)
        d = np.asarray(f.direction, float)
        d = d / np.linalg.norm(d)
        R = np.stack([np.cross(d, z), d, z], axis=1)
        base = se3(R, f.base)
        k = ET.SubElement(robot_el, "link", name=knuckle)
        _inertial(k, 0.02, np.eye(4), (1e-6, 1e-6, 1e-6))
        if f.spread_sign != 0.0:
            axis = (0.0, 0.0, float(np.sign(f.spread_sign)))
            mimic = None if f.name == master else (j_spread_of(master), 1.0, 0.0)
            _joint(robot_el, j_spread, "revolute", PALM_LINK, knuckle, base, axis, (0.0, np.pi, 2.0, 1.0), mimic)
        else:
            _joint(robot_el, j_spread, "fixed", PALM_LINK, knuckle, base)
        for name, length, mass in ((proximal, L.proximal_length, m_prox), (distal, L.distal_length, m_dist)):
            link = ET.SubElement(robot_el, "link", name=name)
            T = se3(np.eye(3), (0.0, 0.0, 0.5 * length))
            box = (L.width, L.thickness, length)
            _shape(link, T, "box", {"size": _fmt(box)}, "0.5 0.5 0.5 1")
            _inertial(link, mass, T, _box_inertia(mass, box))
        _joint(robot_el, j_prox, "revolute", knuckle, proximal, np.eye(4), (-1.0, 0.0, 0.0), (lower, L.max_angle, 2.0, 1.0))
        _joint(
            robot_el, j_dist, "revolute", proximal, distal, se3(np.eye(3), (0.0, 0.0, L.proximal_length)),
            (-1.0, 0.0, 0.0), (distal_lower, L.distal_offset + L.max_angle, 1.0, 1.0), (j_prox, L.coupling, L.distal_offset),
        )


def j_spread_of(finger: str) -> str:
    return finger_joint_names(finger)[0]


def urdf_text(robot: Robot, hand: HandModel | None = None) -> str:
    """The URDF document of the arm with the hand (default: ``robot.hand``)."""
    hand = robot.hand if hand is None else hand
    cfg = robot.config
    root = ET.Element("robot", name=cfg.name)
    ET.SubElement(root, "link", name=WORLD_LINK)
    root.append(_arm_link(robot, BASE_LINK, 0, np.eye(4), cfg.base_mass))
    _joint(root, "wam_base_mount", "fixed", WORLD_LINK, BASE_LINK, robot.base)
    parent = BASE_LINK
    for i, (joint, link) in enumerate(zip(ARM_JOINTS, ARM_LINKS)):
        jc = cfg.joints[i]
        before = np.eye(4) if i == 0 else _dh_constant(robot, i - 1)
        T = before @ se3(rpy_matrix((0.0, 0.0, robot.dh["theta_offset"][i])), (0.0, 0.0, 0.0))
        root.append(_arm_link(robot, link, i + 1, _dh_constant(robot, i), jc.mass))
        _joint(root, joint, "revolute", parent, link, T, (0.0, 0.0, 1.0), (jc.lower, jc.upper, jc.effort, jc.velocity))
        parent = link
    flange = ET.SubElement(root, "link", name=FLANGE_LINK)
    _inertial(flange, 0.01, np.eye(4), (1e-6, 1e-6, 1e-6))
    _joint(root, "wam_flange_mount", "fixed", ARM_LINKS[-1], FLANGE_LINK, _dh_constant(robot, 6))
    _hand(root, robot, hand)
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_urdf(robot: Robot, hand: HandModel | None, path: str | Path) -> Path:
    """Write :func:`urdf_text` to ``path`` (atomically: temp file + replace). -> the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(urdf_text(robot, hand))
    tmp.replace(path)
    return path
