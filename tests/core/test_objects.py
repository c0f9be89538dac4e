"""The object library: every object.yaml loads, its mesh is real-sized, and its WRTs work on it.

The WRT checks use the App. C hand point model (geometry/hand.py) against the object mesh:
the goal grasp's final pose leaves the hand outside the object, closing each finger in small
steps brings the required sensors onto the object's surface before ``max_angle`` (the grasp
really closes on the object), the goal trajectory reaches its end at the nominal pose without
touching anything, and every WRT's start is clear of the object anywhere in the 95 % region
of the high uncertainty (App. B.1.1).
"""

from __future__ import annotations

import igl
import numpy as np
import pytest

from rrg_cli.core import pose
from rrg_cli.core.errors import ConfigError
from rrg_cli.core.hand_config import load_hand
from rrg_cli.core.object_config import list_objects, load_object
from rrg_cli.core.pose import axis_angle, rodrigues, rpy_matrix, se3
from rrg_cli.geometry.hand import finger_points, hand_model, hand_points
from rrg_cli.geometry.mesh import load_object_mesh

OBJECTS = ["box", "brita", "can", "cooler", "cup", "giant_teacup", "powerdrill", "taperoll", "teabox", "wooden_bowl"]

# Fig. 4-5: x (m), y (m), θ (rad or None), contacts required
FIG_4_5 = {
    "cooler": (0.03, 0.03, 0.15, True),
    "taperoll": (0.02, 0.02, None, False),
    "can": (0.03, 0.03, None, False),
    "wooden_bowl": (0.02, 0.02, None, False),
    "cup": (0.01, 0.01, None, False),
    "teabox": (0.015, 0.025, 0.15, True),
    "box": (0.015, 0.015, 0.1, True),
    "giant_teacup": (0.05, 0.05, 0.5, True),
    "brita": (0.05, 0.05, 0.5, True),
    "powerdrill": (0.01, 0.01, 0.1, True),
}

# plausible real sizes: (min, max) of the bounding-box extents x, y, z in metres
SIZES = {
    "cooler": ((0.2, 0.45), (0.15, 0.35), (0.2, 0.45)),
    "taperoll": ((0.07, 0.15), (0.07, 0.15), (0.01, 0.06)),
    "can": ((0.06, 0.07), (0.06, 0.07), (0.11, 0.13)),
    "wooden_bowl": ((0.12, 0.30), (0.12, 0.30), (0.04, 0.12)),
    "cup": ((0.05, 0.10), (0.05, 0.10), (0.07, 0.15)),
    "teabox": ((0.04, 0.15), (0.05, 0.15), (0.05, 0.20)),
    "box": ((0.04, 0.30), (0.05, 0.30), (0.05, 0.35)),
    "giant_teacup": ((0.12, 0.30), (0.15, 0.35), (0.10, 0.20)),
    "brita": ((0.10, 0.30), (0.15, 0.30), (0.23, 0.28)),
    "powerdrill": ((0.18, 0.30), (0.05, 0.10), (0.20, 0.30)),
}

HIGH = {"sigma": (0.05, 0.05, 0.5236), "shape": (31, 31, 25), "spacing": (0.01, 0.01, 0.1)}
LOW = {"sigma": (0.01, 0.01, 0.0524), "shape": (31, 31, 25), "spacing": (0.0025, 0.0025, 0.01)}

TOUCH = 0.002  # a point this close to the surface is in contact (m)
FINGER_STEP = 0.005  # rad per closing step: < 1 mm of fingertip travel
PATH_STEP = 0.004  # m per translation step along the goal trajectory


@pytest.fixture(scope="module")
def hand():
    return hand_model(load_hand())


_MESHES: dict = {}


def obj(name):
    if name not in _MESHES:
        cfg = load_object(name)
        _MESHES[name] = (cfg, load_object_mesh(cfg))
    return _MESHES[name]


def signed_distance(mesh, pts: np.ndarray) -> np.ndarray:
    """Signed distance (negative inside) of points (n, 3) to a closed mesh -> (n,)."""
    V = np.asarray(mesh.vertices, float)
    F = np.asarray(mesh.faces, np.int64)
    return igl.signed_distance(np.ascontiguousarray(pts, float), V, F)[0]


def palm_matrix(wp) -> np.ndarray:
    return se3(rpy_matrix(wp.rpy), wp.xyz)


def to_object(T: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return pts @ T[:3, :3].T + T[:3, 3]


def hand_at(hand, wrt, wp) -> np.ndarray:
    """Object-frame hand points (n, 3) at waypoint ``wp`` with the fingers at ``open_angle``."""
    return to_object(palm_matrix(wp), hand_points(hand, wrt.spread, [wrt.open_angle] * hand.n_fingers))


def trajectory_points(hand, wrt) -> np.ndarray:
    """Hand points along the WRT at the nominal pose: each segment rotates, then translates (App. C)."""
    local = hand_points(hand, wrt.spread, [wrt.open_angle] * hand.n_fingers)
    out = []
    for a, b in zip(wrt.waypoints[:-1], wrt.waypoints[1:]):
        Ra, Rb = rpy_matrix(a.rpy), rpy_matrix(b.rpy)
        axis, angle = axis_angle(Rb @ Ra.T)
        for s in np.linspace(0.0, 1.0, max(2, int(np.ceil(angle * 0.15 / PATH_STEP)) + 1)):
            out.append(local @ (rodrigues(axis, s * angle) @ Ra).T + np.asarray(a.xyz))
        d = np.subtract(b.xyz, a.xyz)
        for s in np.linspace(0.0, 1.0, max(2, int(np.ceil(np.linalg.norm(d) / PATH_STEP)) + 1)):
            out.append(local @ Rb.T + np.asarray(a.xyz) + s * d)
    return np.concatenate(out)


def close_finger(mesh, hand, wrt, k):
    """Close finger k from ``open_angle`` at the final waypoint until a point reaches the surface.

    -> (angle of first contact or None, names of the sensors touching, their mean contact point).
    """
    T = palm_matrix(wrt.waypoints[-1])
    qs = np.arange(wrt.open_angle, hand.config.links.max_angle + 1e-9, FINGER_STEP)
    pts = to_object(T, finger_points(hand, k, wrt.spread, qs).reshape(-1, 3)).reshape(len(qs), -1, 3)
    d = signed_distance(mesh, pts.reshape(-1, 3)).reshape(len(qs), -1)
    hit = np.nonzero((d <= 0.0).any(axis=1))[0]
    if len(hit) == 0:
        return None, set(), None
    i = hit[0]
    touching = np.nonzero(d[i] <= TOUCH)[0]
    specs = hand.finger_specs[k]
    sensors = {hand.sensor_names[specs[j].sensor] for j in touching if specs[j].sensor >= 0}
    return float(qs[i]), sensors, pts[i, touching].mean(axis=0)


def poses_in_95_region(n=200, seed=0):
    """Object poses (n, 3) relative to the estimate: within 12 cm and ±60° (≈ 2σ of 'high')."""
    rng = np.random.default_rng(seed)
    r = 0.12 * np.sqrt(rng.random(n))
    a = rng.random(n) * 2 * np.pi
    corners = np.array([[0.12, 0, np.pi / 3], [-0.12, 0, -np.pi / 3], [0, 0.12, np.pi / 3], [0, -0.12, -np.pi / 3]])
    return np.vstack([np.stack([r * np.cos(a), r * np.sin(a), rng.uniform(-np.pi / 3, np.pi / 3, n)], 1), corners])


# --- the library ------------------------------------------------------------------------------


def test_the_ten_objects_are_there():
    assert set(OBJECTS) <= set(list_objects())


@pytest.mark.parametrize("name", OBJECTS)
def test_object_loads_with_presets_and_real_size(name):
    cfg, mesh = obj(name)
    assert cfg.name == name and cfg.mass > 0 and cfg.friction > 0
    assert abs(cfg.resting_pose[0]) <= 0.1 and abs(cfg.resting_pose[1]) <= 0.1
    for level, want in (("high", HIGH), ("low", LOW)):
        p = cfg.preset(level)
        assert p.sigma == want["sigma"] and p.grid.shape == want["shape"] and p.grid.spacing == want["spacing"]
    assert cfg.preset("high").grid.cells == 24_025
    assert mesh.bounds[0][2] == pytest.approx(0.0, abs=1e-6)  # resting on the table
    for extent, (lo, hi) in zip(mesh.extents, SIZES[name]):
        assert lo <= extent <= hi, (name, mesh.extents)


@pytest.mark.parametrize("name", OBJECTS)
def test_goal_region_is_fig_4_5(name, hand):
    cfg, _ = obj(name)
    x, y, th, needs_contacts = FIG_4_5[name]
    g = cfg.goal
    assert (g.x_tol, g.y_tol) == (x, y)
    assert g.theta_tol == th
    assert bool(g.contacts) == needs_contacts
    from rrg_cli.wrt.goal import sensor_ids

    for c in g.contacts:
        for s in c.sensors:
            assert sensor_ids(hand, [s]), s  # a sensor, or a group of pads


# grasps kept only as reorientations: the Brita's rim pinch misled its estimate as an info grasp
REORIENT_ONLY = {("brita", "info3_reorient")}


@pytest.mark.parametrize("name", OBJECTS)
def test_wrt_set(name):
    cfg, _ = obj(name)
    kinds = [w.kind for w in cfg.wrts]
    assert kinds.count("goal") >= 1 and kinds.count("info") >= 1
    for w in cfg.wrts:
        if w.kind == "reorient" and (name, w.name) not in REORIENT_ONLY:
            twin = [v for v in cfg.wrts if v.kind == "info" and v.waypoints == w.waypoints]
            assert twin, f"{name}: reorient WRT {w.name} should repeat an info WRT's grasp"


def test_powerdrill_has_the_five_wrts_of_fig_4_3():
    cfg, _ = obj("powerdrill")
    assert [(w.name, w.kind) for w in cfg.wrts] == [
        ("goal", "goal"), ("info1", "info"), ("info2", "info"), ("info2_reorient", "reorient"), ("sweep", "sweep"),
    ]
    goal, info2, reo, sweep = cfg.wrt("goal"), cfg.wrt("info2"), cfg.wrt("info2_reorient"), cfg.wrt("sweep")
    assert reo.waypoints == info2.waypoints and reo.rotation == pytest.approx(0.5)
    # goal: from behind, palm +z along world +x, thumb F3 to +y, fingers close at the end
    R = rpy_matrix(goal.waypoints[-1].rpy)
    assert R[:, 2] == pytest.approx([1, 0, 0], abs=1e-4) and R[:, 1] == pytest.approx([0, 1, 0], abs=1e-4)
    assert goal.close and goal.waypoints[0].xyz[0] < goal.waypoints[-1].xyz[0]
    # sweep: horizontal, low, fingers closed
    assert sweep.waypoints[-1].xyz[2] == sweep.waypoints[-2].xyz[2] <= 0.08
    assert not sweep.close and sweep.open_angle >= 1.0


def test_brita_has_five_wrts_none_across_its_handle_strut_and_its_rim_pinch_only_to_turn_it():
    cfg, _ = obj("brita")
    kinds = [w.kind for w in cfg.wrts]
    assert len(cfg.wrts) == 5
    names = {w.name for w in cfg.wrts}
    assert "info4" not in names  # it shoved or tipped the jug (objects/brita)
    assert "info3" not in names  # its readings misled the estimate at low uncertainty (objects/brita)
    assert kinds.count("goal") == 1 and kinds.count("reorient") == 1 and kinds.count("sweep") == 1
    assert {"info1", "info2", "info3_reorient"} <= names


# --- the WRTs on the geometry -------------------------------------------------------------------


@pytest.mark.parametrize("name", OBJECTS)
def test_goal_final_pose_leaves_the_hand_outside(name, hand):
    cfg, mesh = obj(name)
    pts = hand_at(hand, cfg.goal_wrt, cfg.goal_wrt.waypoints[-1])
    assert signed_distance(mesh, pts).min() > 0.0
    assert pts[:, 2].min() > 0.0  # and above the table


@pytest.mark.parametrize("name", OBJECTS)
def test_goal_trajectory_reaches_its_end_untouched_at_nominal(name, hand):
    cfg, mesh = obj(name)
    pts = trajectory_points(hand, cfg.goal_wrt)
    assert signed_distance(mesh, pts).min() > 0.0
    assert pts[:, 2].min() > 0.0


@pytest.mark.parametrize("name", OBJECTS)
def test_goal_grasp_closes_on_the_object(name, hand):
    cfg, mesh = obj(name)
    wrt = cfg.goal_wrt
    assert wrt.close
    result = [close_finger(mesh, hand, wrt, k) for k in range(hand.n_fingers)]
    if not cfg.goal.contacts:  # Fig. 4-5 'n': still, every finger must end on the object
        assert all(q is not None for q, _, _ in result), (name, result)
    for c in cfg.goal.contacts:
        ok = [
            q is not None and any(n == r or n.startswith(r + ".") for n in sensors for r in c.sensors)
            and (c.near is None or np.linalg.norm(p - c.near) <= c.radius)
            for q, sensors, p in result
        ]
        assert any(ok), (name, c, result)


@pytest.mark.parametrize("name", OBJECTS)
def test_every_start_is_outside_the_95_percent_region(name, hand):
    cfg, mesh = obj(name)
    rel = poses_in_95_region()
    inv = pose.inverse(rel)
    for w in cfg.wrts:
        pts = hand_at(hand, w, w.waypoints[0])
        # the object at relative pose rel: hand points in that object's frame
        seen = pose.apply(inv[:, None, :], pts[None, :, :]).reshape(-1, 3)
        assert signed_distance(mesh, seen).min() > 0.02, (name, w.name)


# --- bad YAML ------------------------------------------------------------------------------------


def _edited(tmp_path, old, new):
    text = (load_object("can").path).read_text()
    assert old in text
    d = tmp_path / "can"
    d.mkdir()
    (d / "object.yaml").write_text(text.replace(old, new, 1))
    return d


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("friction: 0.5", "fricton: 0.5", "fric"),  # names 'friction' (missing) or 'fricton' (unknown)
        ("description:", "descripton:", "descripton"),
        ("mass: 0.39", "mass: heavy", "mass"),
        ("    close: true", "    clos: true", "wrts.0.clos"),
        ("    spread: 0.0", "    spread: wide", "wrts.0.spread"),
        ("  x_tol: 0.03", "  x_tol: -0.03", "goal.x_tol"),
        ("resting_pose: [0.1, 0, 0]", "resting_pose: [0.1, 0]", "resting_pose"),
        ("shape: [31, 31, 25], spacing: [0.01", "shape: [31, 30, 25], spacing: [0.01", "uncertainty.high.grid.shape"),
    ],
)
def test_bad_yaml_is_a_one_line_config_error_naming_the_field(tmp_path, old, new, field):
    folder = _edited(tmp_path, old, new)
    with pytest.raises(ConfigError) as err:
        load_object(folder)
    msg = str(err.value)
    assert "\n" not in msg and msg.endswith(".")
    assert str(folder / "object.yaml") in msg and f"'{field}" in msg, msg
