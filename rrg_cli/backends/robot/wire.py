"""rrg's values as protocol fields and back (docs/robot-protocol.md, "Fields"): WRTs,
goals, observations and grasp outcomes. Pure functions; the rules they rely on are checked
by :mod:`.protocol` before anything here reads a reply."""

from __future__ import annotations

import numpy as np

from ...core.backend import GraspOutcome
from ...core.jsonable import plain
from ...core.object_config import GoalConfig, WRTConfig
from ...core.observation import Contact, Observation
from .protocol import Violation


def pose_or_none(value) -> list | None:
    return None if value is None else [float(v) for v in np.asarray(value, float).reshape(3)]


def wrt_fields(wrt: WRTConfig) -> dict:
    return wrt.model_dump(mode="json")


def wrt_from(fields: dict) -> WRTConfig:
    """The WRT a request carries; an invalid one is a Violation of ``wrt``."""
    try:
        return WRTConfig.model_validate(fields)
    except ValueError as exc:
        raise Violation("wrt", f"not a valid WRT ({str(exc).splitlines()[0]})") from None


def goal_from(fields: dict) -> GoalConfig:
    try:
        return GoalConfig.model_validate(fields)
    except ValueError as exc:
        raise Violation("goal", f"not a valid goal ({str(exc).splitlines()[0]})") from None


def observation_fields(obs: Observation) -> dict:
    return {
        "stop_pose": plain(obs.stop_pose),
        "contacts": [{"sensor": c.sensor, "position": plain(c.position), "normal": plain(c.normal),
                      "stage": int(c.stage)} for c in obs.contacts],
        "swept": plain(np.asarray(obs.swept, float).reshape(-1, 3)),
        "swept_stage": plain(np.asarray(obs.swept_stage, int).reshape(-1)),
        "fingers": finger_fields(obs.finger_angles, obs.finger_contact),
        "reached_end": bool(obs.reached_end),
    }


def finger_fields(angles, on_object) -> list[dict]:
    return [{"angle": float(a), "on_object": bool(c)} for a, c in zip(angles, on_object)]


def observation_from(fields: dict, sensors: list[str], n_fingers: int) -> Observation:
    """The Observation of an execute reply (shapes checked by the protocol); the sensors,
    fingers and stages must be the hand's of the handshake."""
    known = set(sensors)
    for i, c in enumerate(fields["contacts"]):
        if c["sensor"] not in known:
            raise Violation("execute", f"field 'observation.contacts' item {i} names sensor '{c['sensor']}', "
                                       f"which the handshake did not list")
        if not 0 <= c["stage"] <= n_fingers:
            raise Violation("execute", f"field 'observation.contacts' item {i} has stage {c['stage']}; "
                                       f"use 0 (arm) or 1–{n_fingers} (finger k+1 closing)")
    if len(fields["fingers"]) != n_fingers:
        raise Violation("execute", f"field 'observation.fingers' has {len(fields['fingers'])} fingers, "
                                   f"the hand has {n_fingers}")
    if len(fields["swept_stage"]) != len(fields["swept"]):
        raise Violation("execute", "field 'observation.swept_stage' must have one stage per swept point")
    swept = np.asarray(fields["swept"], float).reshape(-1, 3)
    return Observation(
        stop_pose=np.asarray(fields["stop_pose"], float),
        contacts=tuple(Contact(c["sensor"], np.asarray(c["position"], float), np.asarray(c["normal"], float),
                               int(c["stage"])) for c in fields["contacts"]),
        swept=swept,
        swept_stage=np.asarray(fields["swept_stage"], int).reshape(-1),
        finger_angles=np.array([f["angle"] for f in fields["fingers"]], float),
        finger_contact=np.array([f["on_object"] for f in fields["fingers"]], bool),
        reached_end=bool(fields["reached_end"]),
    )


def outcome_fields(out: GraspOutcome) -> dict:
    return {"success": bool(out.success), "outcome": out.outcome, "held": bool(out.held),
            "relative_pose": pose_or_none(out.relative_pose), "contacts": [str(c) for c in out.contacts],
            "details": plain(out.details)}


def outcome_from(fields: dict) -> GraspOutcome:
    rel = fields["relative_pose"]
    return GraspOutcome(success=bool(fields["success"]), outcome=fields["outcome"], held=bool(fields["held"]),
                        relative_pose=None if rel is None else np.asarray(rel, float),
                        contacts=tuple(fields["contacts"]), details=dict(fields["details"]))
