"""The written URDF against our own kinematics, with pybullet as the independent check."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from rrg_cli.geometry.hand import link_frames
from rrg_cli.robot import urdf as U

pybullet = pytest.importorskip("pybullet")


@pytest.fixture
def sim(robot, tmp_path):
    path = U.write_urdf(robot, robot.hand, tmp_path / "wam.urdf")
    cid = pybullet.connect(pybullet.DIRECT)
    body = pybullet.loadURDF(str(path), useFixedBase=True, physicsClientId=cid)
    joints, links = {}, {}
    for j in range(pybullet.getNumJoints(body, physicsClientId=cid)):
        info = pybullet.getJointInfo(body, j, physicsClientId=cid)
        joints[info[1].decode()] = j
        links[info[12].decode()] = j  # a link's index is its parent joint's
    yield cid, body, joints, links
    pybullet.disconnect(cid)


def _frame(cid, body, link):
    s = pybullet.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=cid)
    T = np.eye(4)
    T[:3, :3] = np.array(pybullet.getMatrixFromQuaternion(s[5])).reshape(3, 3)
    T[:3, 3] = s[4]
    return T


def test_urdf_is_well_formed_with_named_parts(robot):
    root = ET.fromstring(U.urdf_text(robot))
    names = {l.get("name") for l in root.iter("link")}
    assert {U.BASE_LINK, U.PALM_LINK, U.FLANGE_LINK, *U.ARM_LINKS} <= names
    for f in robot.hand.config.fingers:
        assert set(U.finger_link_names(f.name)) <= names
    mimics = {j.get("name"): j.find("mimic") for j in root.iter("joint")}
    assert mimics["bh_f2_spread"].get("joint") == "bh_f1_spread"
    assert mimics["bh_f1_spread"] is None
    assert float(mimics["bh_f1_dist"].get("multiplier")) == pytest.approx(robot.hand.config.links.coupling)
    assert {j.get("name"): j.get("type") for j in root.iter("joint")}["bh_f3_spread"] == "fixed"
    for link in root.iter("link"):
        if link.get("name") != U.WORLD_LINK:
            assert float(link.find("inertial/mass").get("value")) > 0


def test_pybullet_palm_fk_matches_ours(robot, sim, rng):
    cid, body, joints, links = sim
    for _ in range(10):
        q = rng.uniform(robot.lower, robot.upper)
        for name, v in zip(U.ARM_JOINTS, q):
            pybullet.resetJointState(body, joints[name], v, physicsClientId=cid)
        np.testing.assert_allclose(_frame(cid, body, links[U.PALM_LINK]), robot.palm_pose(q), atol=1e-6)
        f = robot.fk(q)
        np.testing.assert_allclose(_frame(cid, body, links[U.FLANGE_LINK]), f[7], atol=1e-6)
        # URDF link i carries DH frame i-1 turned by q_i: same origin, same z axis
        for i, name in enumerate(U.ARM_LINKS):
            T = _frame(cid, body, links[name])
            np.testing.assert_allclose(T[:3, 3], f[i, :3, 3], atol=1e-6)
            np.testing.assert_allclose(T[:3, 2], f[i, :3, 2], atol=1e-6)


def test_proximal_joints_open_as_far_as_the_wrts_may(robot):
    """Objects use negative open_angle down to WRTConfig's bound (-1 rad): the URDF must allow it."""
    root = ET.fromstring(U.urdf_text(robot))
    limits = {j.get("name"): j.find("limit") for j in root.iter("joint")}
    L = robot.hand.config.links
    for f in robot.hand.config.fingers:
        _, j_prox, j_dist = U.finger_joint_names(f.name)
        assert float(limits[j_prox].get("lower")) == pytest.approx(-1.0)
        assert float(limits[j_prox].get("upper")) == pytest.approx(L.max_angle)
        # the coupled distal joint stays inside its own limits at the proximal lower limit
        assert float(limits[j_dist].get("lower")) <= L.distal_offset - L.coupling + 1e-9

def test_pybullet_finger_links_match_the_hand_point_model(robot, sim):
    cid, body, joints, links = sim
    hand = robot.hand
    L = hand.config.links
    q = robot.home
    for name, v in zip(U.ARM_JOINTS, q):
        pybullet.resetJointState(body, joints[name], v, physicsClientId=cid)
    spread, angle = 0.6, 0.8
    palm = robot.palm_pose(q)
    for k, f in enumerate(hand.config.fingers):
        j_spread, j_prox, j_dist = U.finger_joint_names(f.name)
        if f.spread_sign != 0:
            pybullet.resetJointState(body, joints[j_spread], spread, physicsClientId=cid)
        pybullet.resetJointState(body, joints[j_prox], angle, physicsClientId=cid)
        # pybullet ignores <mimic>; set the coupled distal joint as the URDF prescribes
        pybullet.resetJointState(body, joints[j_dist], L.distal_offset + L.coupling * angle, physicsClientId=cid)
    for k, f in enumerate(hand.config.fingers):
        _, proximal, distal = U.finger_link_names(f.name)
        fr = link_frames(hand, k, spread, np.array([angle]))
        for link, part in ((proximal, "proximal"), (distal, "distal")):
            o, a, n = (v[0] for v in fr[part])
            T = _frame(cid, body, links[link])
            np.testing.assert_allclose(T[:3, 3], palm[:3, :3] @ o + palm[:3, 3], atol=1e-6)
            np.testing.assert_allclose(T[:3, 2], palm[:3, :3] @ a, atol=1e-6)  # along the link
            np.testing.assert_allclose(T[:3, 1], palm[:3, :3] @ n, atol=1e-6)  # inner normal


def test_robot_modules_do_not_import_pybullet():
    from pathlib import Path

    import rrg_cli.robot as pkg

    for f in Path(pkg.__file__).parent.glob("*.py"):
        assert "import pybullet" not in f.read_text(), f
