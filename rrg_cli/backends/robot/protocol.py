"""The wire protocol ``rrg-robot/1`` (docs/robot-protocol.md): message names, error codes,
the configuration hash of the handshake, and the rules every message must follow.

No sockets here: this module turns lines into messages and says which rule a message
breaks, so that the client, the reference driver and ``rrg driver check`` judge alike.
A rule is broken by raising :class:`Violation`, which names the message and the field.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from typing import Any, Callable

from ...core.backend import OUTCOMES
from ...core.hand_config import load_hand
from ...core.robot_config import load_robot
from ...store.keys import canonical_json

PROTOCOL = "rrg-robot/1"
# what rrg asks of a driver; each reply's timeout is configs/robot_link.yaml's entry of that name
MESSAGES = ("hello", "reset", "execute", "lift")
# why a driver refuses or fails a request: 'unreachable' means the motion cannot be run (the
# trial records the WRT as infeasible, as a simulator does); the others end the trial
ERROR_CODES = ("unreachable", "collision", "estop", "timeout", "bad_request", "internal")
MAX_LINE = 64 * 1024 * 1024  # bytes in one message: a swept path is ~1 MB; far more is a broken peer
_SAFE = re.compile(r"^[A-Za-z0-9_-]{1,100}$")


class Violation(Exception):
    """A message breaks a rule of the protocol: ``message`` (its type), ``rule`` (what is wrong)."""

    def __init__(self, message: str, rule: str):
        super().__init__(f"{message}: {rule}")
        self.message, self.rule = message, rule


def config_hash() -> str:
    """sha256 of the robot and hand configuration rrg loads, as the calibrations key them
    (``experiments/calibrate.py``): the place of the files does not count, their content does."""
    content = {"robot": load_robot().model_dump(mode="json", exclude={"path"}),
               "hand": load_hand().model_dump(mode="json", exclude={"path"})}
    return hashlib.sha256(canonical_json(content).encode()).hexdigest()


# --- framing --------------------------------------------------------------------------------
def encode(message: dict) -> bytes:
    """One message as one line. Floats are written by ``repr`` and read back bit for bit, so a
    simulator behind the protocol sees exactly the numbers rrg computed; NaN is not JSON."""
    return (json.dumps(message, allow_nan=False, separators=(",", ":")) + "\n").encode()


def decode(line: bytes, what: str) -> dict:
    """A received line (without its newline) as a message; ``what`` names it for the Violation."""
    try:
        obj = json.loads(line.decode("utf-8"), parse_constant=_no_constant)
    except (UnicodeDecodeError, ValueError) as exc:
        raise Violation(what, f"the line is not JSON ({_short(str(exc))})") from None
    if not isinstance(obj, dict):
        raise Violation(what, "a message must be a JSON object")
    return obj


def _no_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


def _short(text: str, limit: int = 80) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


# --- field rules ----------------------------------------------------------------------------
# A check takes a value and returns a problem ("must be ...") or None.
Check = Callable[[Any], "str | None"]


def _is_num(v) -> bool:
    # type(), not isinstance(): a bool is an int to isinstance; and this runs on every swept number
    t = type(v)
    return (t is float or t is int) and math.isfinite(v)


def number(v):
    return None if _is_num(v) else "must be a finite number"


def integer(v):
    return None if isinstance(v, int) and not isinstance(v, bool) else "must be an integer"


def boolean(v):
    return None if isinstance(v, bool) else "must be true or false"


def string(v):
    return None if isinstance(v, str) else "must be a string"


def safe_name(v):
    return None if isinstance(v, str) and _SAFE.match(v) else "must be a plain name (letters, digits, '_', '-')"


def one_of(options) -> Check:
    return lambda v: None if v in options else f"must be one of: {', '.join(map(str, options))}"


def optional(check: Check) -> Check:
    return lambda v: None if v is None else check(v)


def vector(n: int) -> Check:
    def check(v):
        ok = type(v) is list and len(v) == n and all(map(_is_num, v))
        return None if ok else f"must be a list of {n} numbers"
    return check


def points(v):
    """A list of [x, y, z] (the swept path: thousands, so checked in one pass)."""
    if type(v) is not list:
        return "must be a list of points [x, y, z]"
    if all(type(p) is list and len(p) == 3 and all(map(_is_num, p)) for p in v):
        return None
    bad = next(i for i, p in enumerate(v) if vector(3)(p) is not None)
    return f"item {bad} must be a list of 3 numbers"


def matrix(rows: int, cols: int) -> Check:
    def check(v):
        ok = isinstance(v, list) and len(v) == rows and all(vector(cols)(r) is None for r in v)
        return None if ok else f"must be {rows} lists of {cols} numbers"
    return check


def list_of(item: Check, what: str) -> Check:
    def check(v):
        if not isinstance(v, list):
            return f"must be a list of {what}"
        for i, x in enumerate(v):
            p = item(x)
            if p is not None:
                return f"item {i} {p}"
        return None
    return check


def fields(spec: dict[str, Check]) -> Check:
    """An object holding every field of ``spec`` (more fields are allowed: a later minor version
    may add some)."""
    def check(v):
        if not isinstance(v, dict):
            return "must be an object"
        for name, rule in spec.items():
            if name not in v:
                return f"field '{name}' is missing"
            p = rule(v[name])
            if p is not None:
                return f"field '{name}' {p}"
        return None
    return check


CONTACT = fields({"sensor": string, "position": vector(3), "normal": vector(3), "stage": integer})
FINGER = fields({"angle": number, "on_object": boolean})
OBSERVATION = fields({
    "stop_pose": matrix(4, 4),
    "contacts": list_of(CONTACT, "contacts"),
    "swept": points,
    "swept_stage": list_of(integer, "integers"),
    "fingers": list_of(FINGER, "finger states"),
    "reached_end": boolean,
})
OUTCOME = fields({
    "success": boolean, "outcome": one_of(OUTCOMES), "held": boolean, "relative_pose": optional(vector(3)),
    "contacts": list_of(string, "sensor names"), "details": lambda v: None if isinstance(v, dict) else "must be an object",
})
ERROR = fields({"code": one_of(ERROR_CODES), "message": string})
REPLIES: dict[str, dict[str, Check]] = {
    "hello": {"protocol": string, "driver": string, "config_hash": string,
              "sensors": list_of(string, "sensor names"), "fingers": integer, "simulator": boolean,
              "world": fields({"backend": safe_name}), "trial": optional(string)},
    "reset": {"trial": string, "true_pose": optional(vector(3))},
    "execute": {"observation": OBSERVATION, "true_pose": optional(vector(3))},
    "lift": {"outcome": OUTCOME, "true_pose": optional(vector(3))},
}
WRT = fields({"name": safe_name, "kind": string, "waypoints": list_of(fields({"xyz": vector(3), "rpy": vector(3)}), "waypoints"),
              "spread": number, "close": boolean, "open_angle": number})
MOTION = {"wrt": WRT, "estimate": vector(3), "palm_waypoints": list_of(matrix(4, 4), "4×4 poses"),
          "joint_path": list_of(vector(7), "7-joint configurations"), "path_segment": list_of(integer, "integers")}
REQUESTS: dict[str, dict[str, Check]] = {
    "hello": {"protocol": string, "config_hash": string},
    "reset": {"object": string, "true_pose": optional(vector(3)), "seed": optional(integer),
              "uncertainty": optional(one_of(("high", "low")))},
    "execute": {"step": integer, **MOTION},
    "lift": {**MOTION, "goal": lambda v: None if isinstance(v, dict) else "must be an object", "height": number},
}


def check_request(msg: dict) -> str:
    """The type of a well-formed request; a Violation names what is wrong with it."""
    kind = msg.get("type")
    if integer(msg.get("id")) is not None:
        raise Violation(str(kind or "request"), "field 'id' must be an integer")
    if kind not in REQUESTS:
        raise Violation(str(kind), f"unknown message type; use one of: {', '.join(MESSAGES)}")
    problem = fields(REQUESTS[kind])(msg)
    if problem is not None:
        raise Violation(kind, problem)
    return kind


def check_reply(kind: str, request_id: int, msg: dict) -> dict:
    """A reply to request ``kind``/``request_id`` checked: its body when ``ok``; a driver's
    refusal is returned as ``{"error": {...}}`` after its own check."""
    if msg.get("id") != request_id:
        raise Violation(kind, f"field 'id' must echo the request's id {request_id}, not {_short(repr(msg.get('id')), 20)}")
    if boolean(msg.get("ok")) is not None:
        raise Violation(kind, "field 'ok' must be true or false")
    if not msg["ok"]:
        problem = fields({"error": ERROR})(msg)
        if problem is not None:
            raise Violation(kind, problem)
        return {"error": msg["error"]}
    problem = fields(REPLIES[kind])(msg)
    if problem is not None:
        raise Violation(kind, problem)
    return msg


def reply(request_id, body: dict) -> dict:
    return {"id": request_id, "ok": True, **body}


def refusal(request_id, code: str, message: str) -> dict:
    return {"id": request_id, "ok": False, "error": {"code": code, "message": message}}
