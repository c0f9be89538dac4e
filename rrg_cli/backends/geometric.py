"""A fast world without physics: the App. C simulation of one relative pose, plus sensor noise.

τ(e) is simulated by :func:`rrg_cli.geometry.sweep.simulate` against the object at the one
cell r = e⁻¹·w (w the true pose), exactly as Ω is precomputed, so what this backend reports
is what the planner's model predicts, plus the noise of §4.1.2–§4.1.3. The object never
moves — the arm stops at the first contact, sensed or not (App. C) — except for a
``reorient`` WRT that ends with the object held, which turns it by ``wrt.rotation`` about
the estimate's centre of mass, where the hand holds it (§3.10.3). Kinematic feasibility is not checked here: the on-line loop
checks F_τ(e) before executing.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..core import pose
from ..core.backend import GraspOutcome
from ..core.judge import GraspFacts, judge_grasp
from ..core.hand_config import load_hand
from ..core.object_config import GoalConfig, ObjectConfig, WRTConfig
from ..core.observation import Observation, reorient_holds
from ..geometry.hand import HandModel, hand_model, hand_points
from ..geometry.mesh import load_object_mesh
from ..geometry.sensors import reported_contacts
from ..geometry.sweep import ObjectScene, SweepResult, arm_chords, simulate, waypoint_matrices
from .noise import noisy_observation

# Bump when a change alters what this world does (calibrations are keyed by it). 2: a reorient
# turns the object about the estimate's centre of mass.
WORLD_VERSION = 2
from .swept import densify_poses, finger_angles_dense, finger_swept, points_along


def held_fingers(hand: HandModel, sweep: SweepResult, cell: int = 0) -> np.ndarray:
    """Which fingers rest on the object after closing: their own closing stopped on it, or
    they made the arm's first contact. -> (f,) bool."""
    cp = sweep.contact_point[cell].astype(int)
    out = cp[1:] >= 0
    if cp[0] >= 0:
        k = int(hand.point_finger[cp[0]])
        if k >= 0:
            out[k] = True
    return out


def arm_swept_poses(waypoints: np.ndarray, stop_chord: int, stop_pose: np.ndarray) -> np.ndarray:
    """Palm poses the arm passed through: the chords of ``waypoints`` (n, 4, 4) up to the stop
    (``stop_chord`` -1: the whole path), ending at ``stop_pose`` (4, 4). -> (k, 4, 4)."""
    chords = arm_chords(waypoints)
    n = len(chords) if stop_chord < 0 else stop_chord
    poses = [waypoints[0]] + [c.end for c in chords[:n]]
    if stop_chord >= 0:
        poses.append(stop_pose)
    return np.stack(poses)


class GeometricBackend:
    """Backend protocol (``core/backend.py``) over the App. C simulation, no physics."""

    def __init__(self, cfg: ObjectConfig, seed: int, hand: HandModel | None = None):
        self.cfg = cfg
        self.hand = hand if hand is not None else hand_model(load_hand())
        self.scene = ObjectScene(load_object_mesh(cfg))
        self.rng = np.random.default_rng(seed)
        self._true = np.asarray(cfg.resting_pose, float)
        self.com = np.asarray(cfg.com if cfg.com is not None else (0.0, 0.0, 0.0), float)
        self._last: tuple[tuple, SweepResult] | None = None  # execute then lift_and_check: one simulation

    # --- protocol ----------------------------------------------------------------------
    def reset(self, true_pose: np.ndarray) -> None:
        self._true = np.asarray(true_pose, float).reshape(3).copy()

    def true_pose(self) -> np.ndarray:
        return self._true.copy()

    def simulate(self, wrt: WRTConfig, e) -> SweepResult:
        """The noise-free App. C outcome of τ(e) against the true pose, in the e-frame (one cell)."""
        e = np.asarray(e, float)
        r = pose.rel(e, self._true)
        key = (wrt.model_dump_json(), e.tobytes(), r.tobytes())
        if self._last is None or self._last[0] != key:
            self._last = (key, simulate(self.scene, self.hand, waypoint_matrices(wrt.waypoints), wrt.spread,
                                        wrt.close, wrt.open_angle, r[None]))
        return self._last[1]

    def execute(self, wrt: WRTConfig, e) -> Observation:
        e = np.asarray(e, float)
        hand = self.hand
        sw = self.simulate(wrt, e)
        E = pose.matrix(e)
        wps = waypoint_matrices(wrt.waypoints)
        stop_e = sw.stop_pose[0].astype(float)
        stop = E @ stop_e

        # swept path: the open hand along the chords up to the stop, then each closing finger
        local = hand_points(hand, wrt.spread, np.full(hand.n_fingers, wrt.open_angle))
        arm = densify_poses(local, E[None] @ arm_swept_poses(wps, int(sw.stop_chord[0]), stop_e))
        parts, stages = [points_along(local, arm)], [np.zeros(len(arm) * len(local), int)]
        held = held_fingers(hand, sw)
        if wrt.close:
            for k in range(hand.n_fingers):
                if sw.contact_point[0, 0] >= 0 and hand.point_finger[sw.contact_point[0, 0]] == k:
                    continue  # it made the arm's contact and stays pressed there
                q = finger_angles_dense(hand, wrt.open_angle, float(sw.finger_angle[0, k]))
                pts = finger_swept(hand, k, wrt.spread, q, stop)
                parts.append(pts)
                stages.append(np.full(len(pts), 1 + k))

        sensor, rpos, rnrm = reported_contacts(hand, wrt.spread, wrt.open_angle, sw)
        st = np.flatnonzero(sensor[0] >= 0)
        obs = noisy_observation(
            self.rng, hand, stop,
            sensors=sensor[0, st],
            positions=pose.apply(e, rpos[0, st]),
            normals=pose.rotate(e, rnrm[0, st]),
            stages=st,
            swept=np.concatenate(parts),
            swept_stage=np.concatenate(stages),
            finger_angles=sw.finger_angle[0],
            finger_contact=held,
            reached_end=bool(sw.reached_end[0]),
        )
        if wrt.kind == "reorient" and reorient_holds(held):
            self._true = self._turned(float(wrt.rotation), e)
        return obs

    def lift_and_check(self, wrt: WRTConfig, e, goal: GoalConfig) -> GraspOutcome:
        """Judge the grasp of goal WRT ``wrt`` at ``e`` on the true relative pose and the
        simulated (noise-free) contacts, by :func:`rrg_cli.core.judge.judge_grasp`."""
        e = np.asarray(e, float)
        sw = self.simulate(wrt, e)
        r = pose.rel(e, self._true)
        fingers = held_fingers(self.hand, sw)
        sensor, _, _ = reported_contacts(self.hand, wrt.spread, wrt.open_angle, sw)
        touched = np.flatnonzero(sensor[0] >= 0)
        names = [self.hand.sensor_names[s] for s in sensor[0, touched]]
        obj_pos = pose.apply(pose.inverse(r), sw.contact_pos[0, touched].astype(float))
        obj_nrm = pose.rotate(pose.inverse(r), sw.contact_nrm[0, touched].astype(float))
        # no lift: held means two fingers or more on the object; it never tilts or slides
        facts = GraspFacts(held=int(fingers.sum()) >= 2, fingers_before_lift=int(fingers.sum()), relative_pose=r,
                           sensors=tuple(names), positions=obj_pos, normals=obj_nrm, tilt_before_lift=None, max_tilt=None,
                           max_travel=None, off_table=False)
        out = judge_grasp(goal, facts)
        return replace(out, details={**out.details, "fingers_on_object": int(fingers.sum())})

    # --- helpers -----------------------------------------------------------------------
    def _turned(self, rotation: float, e: np.ndarray) -> np.ndarray:
        """The true pose turned by ``rotation`` about the vertical through the estimate's centre
        of mass, where the hand holds it (as the PyBullet world and the belief turn it)."""
        c = pose.apply(np.asarray(e, float), self.com[None])[0]
        turn = np.array([c[0], c[1], rotation])
        back = np.array([-c[0], -c[1], 0.0])
        return pose.compose(turn, pose.compose(back, self._true))
