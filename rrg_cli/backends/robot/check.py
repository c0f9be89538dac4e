"""``rrg driver check``: does a driver follow ``rrg-robot/1``? (docs/robot-protocol.md, "Conformance")

The check plays one short trial with the object's goal WRT at its resting pose — on a robot,
put the object there — and judges every reply by the rules of :mod:`.protocol`: the
handshake, each message type, the fields and their types, a reply within the message's
timeout, the refusals of bad requests, and a trial that outlives its connection. It stops
at the first broken rule (the later ones depend on it) and names the message and the rule.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ...core.errors import DriverError
from ...core.link_config import LinkConfig
from ...core.object_config import ObjectConfig
from ...robot.feasibility import feasible
from ...robot.wam import Robot
from .address import Address
from .client import Link, LinkClosed, LinkTimeout
from .protocol import PROTOCOL, Violation, check_reply, config_hash, decode, encode
from .wire import observation_from, plain, wrt_fields


@dataclass(frozen=True)
class Finding:
    """One rule of one message, kept or broken (``detail`` says how)."""

    message: str
    rule: str
    ok: bool
    detail: str = ""


class Broken(Exception):
    def __init__(self, finding: Finding):
        super().__init__(finding.detail)
        self.finding = finding


class _Probe:
    """One connection used to ask and judge, without the backend's reconnecting."""

    def __init__(self, address: Address, link: LinkConfig):
        self.link = Link(address, link, on_connect=lambda _: None)
        self.found: list[Finding] = []

    def ok(self, message: str, rule: str) -> None:
        self.found.append(Finding(message, rule, True))

    def fail(self, message: str, rule: str, detail: str):
        raise Broken(Finding(message, rule, False, detail))

    def ask(self, kind: str, body: dict | None = None, line: bytes | None = None, label: str | None = None) -> dict:
        """Send request ``kind`` (or the raw ``line``) and return the reply, the transport rules judged."""
        name = label or kind
        timeout = self.link.config.timeouts.of(kind)
        raw_line = line if line is not None else encode({"id": self.link.next_id, "type": kind, **(body or {})})
        try:
            rid, raw = self.link.exchange(raw_line, kind, f"'{name}'")
        except LinkTimeout:
            self.fail(name, f"a reply within {timeout:g} s", f"no reply within {timeout:g} s")
        except LinkClosed as exc:
            self.fail(name, "the connection stays open", str(exc))
        self.ok(name, f"a reply within {timeout:g} s")
        try:
            msg = decode(raw, name)
        except Violation as v:
            self.fail(name, "one JSON object per line", v.rule)
        self.ok(name, "one JSON object per line")
        msg["_rid"] = rid
        return msg

    def reply(self, kind: str, body: dict) -> dict:
        """A request that must succeed: its reply's fields and types judged."""
        msg = self.ask(kind, body)
        try:
            msg = check_reply(kind, msg.pop("_rid"), msg)
        except Violation as v:
            self.fail(kind, "the reply's fields and types (docs/robot-protocol.md)", v.rule)
        if "error" in msg:
            self.fail(kind, "the request is answered, not refused", f"{msg['error']['code']}: {msg['error']['message']}")
        self.ok(kind, "the reply's fields and types (docs/robot-protocol.md)")
        return msg

    def refused(self, kind: str, label: str, line: bytes, want_id) -> None:
        """A bad request that must be refused with bad_request (echoing ``want_id``)."""
        msg = self.ask(kind, line=line, label=label)
        rule = "a bad request is refused with code 'bad_request'"
        err = msg.get("error") if msg.get("ok") is False else None
        if not isinstance(err, dict) or err.get("code") != "bad_request":
            self.fail(label, rule, f"the reply was {str({k: v for k, v in msg.items() if k != '_rid'})[:120]}")
        if msg.get("id") != want_id:
            self.fail(label, f"the refusal's id is {want_id}", f"it is {msg.get('id')!r}")
        self.ok(label, rule)


def check_driver(address: Address, cfg: ObjectConfig, link: LinkConfig) -> list[Finding]:
    """Every rule checked in order against the driver at ``address``; the last finding is the
    first broken rule, if any. A driver that cannot be reached is a DriverError."""
    robot = Robot.load()
    probe = _Probe(address, link)
    probe.link.open()
    try:
        _run(probe, robot, cfg)
    except Broken as b:
        probe.found.append(b.finding)
    finally:
        probe.link.close()
    return probe.found


def _run(probe: _Probe, robot: Robot, cfg: ObjectConfig) -> None:
    ours = config_hash()
    hello = probe.reply("hello", {"protocol": PROTOCOL, "config_hash": ours})
    for rule, good, detail in (
        (f"protocol is '{PROTOCOL}'", hello["protocol"] == PROTOCOL, f"it is '{hello['protocol']}'"),
        ("config_hash is rrg's robot+hand configuration hash", hello["config_hash"] == ours,
         f"{hello['config_hash'][:12]} is not {ours[:12]}"),
        ("sensors are configs/hand.yaml's, in its order", hello["sensors"] == list(robot.hand.sensor_names),
         f"{len(hello['sensors'])} sensors, configs/hand.yaml has {len(robot.hand.sensor_names)}"),
        ("fingers is the hand's finger count", hello["fingers"] == robot.hand.n_fingers,
         f"{hello['fingers']}, the hand has {robot.hand.n_fingers}"),
    ):
        if not good:
            probe.fail("hello", rule, detail)
        probe.ok("hello", rule)
    rest = np.asarray(cfg.resting_pose, float)
    reset = probe.reply("reset", {"object": cfg.name, "true_pose": plain(rest), "seed": 0, "uncertainty": "high"})
    wrt = cfg.goal_wrt
    feas = feasible(robot, wrt, rest)
    if not feas.ok:
        raise DriverError(f"object '{cfg.name}': its goal WRT is infeasible at the resting pose ({feas.reason}); "
                          f"check with another --object.")
    motion = {"wrt": wrt_fields(wrt), "estimate": plain(rest), "palm_waypoints": plain(feas.poses),
              "joint_path": plain(feas.path), "path_segment": plain(feas.path_segment)}
    done = probe.reply("execute", {"step": 1, **motion})
    try:
        observation_from(done["observation"], list(robot.hand.sensor_names), robot.hand.n_fingers)
    except Violation as v:
        probe.fail("execute", "sensors, stages and fingers are the handshake's hand", v.rule)
    probe.ok("execute", "sensors, stages and fingers are the handshake's hand")
    probe.reply("lift", {**motion, "goal": cfg.goal.model_dump(mode="json"), "height": 0.10})
    rid = probe.link.next_id
    probe.refused("hello", "unknown type", encode({"id": rid, "type": "dance"}), rid)
    probe.refused("hello", "malformed line", b"{this is not json\n", None)
    # a connection dropped between WRTs is re-made by rrg: the driver must keep the trial
    probe.link.close()
    probe.link.open()
    again = probe.reply("hello", {"protocol": PROTOCOL, "config_hash": ours})
    if again["trial"] != reset["trial"]:
        probe.fail("hello", "a trial outlives its connection (reconnecting finds the same trial)",
                   f"trial {again['trial']!r} after reconnecting, reset gave {reset['trial']!r}")
    probe.ok("hello", "a trial outlives its connection (reconnecting finds the same trial)")


def report(findings: list[Finding]) -> dict:
    broken = [f for f in findings if not f.ok]
    return {"conforms": not broken, "protocol": PROTOCOL, "checked": len(findings),
            "failed": asdict(broken[0]) if broken else None, "findings": [asdict(f) for f in findings]}
