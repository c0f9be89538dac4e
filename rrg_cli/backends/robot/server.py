"""The driver side of ``rrg-robot/1``: a listening socket that serves one connection at a
time, reads request lines, checks them and hands each to a *handler* — the part a lab
writes for its robot (:mod:`.sim_driver` is the reference one, over a simulator).

A handler has the methods ``hello() -> dict``, ``reset(req) -> dict``, ``execute(req) -> dict``
and ``lift(req) -> dict`` (req: the request's fields, checked) returning the reply's fields,
and raises :class:`DriverFault` to refuse or fail one. Its state outlives a connection: a
client that reconnects between WRTs finds its trial where it left it; ``reset`` starts the
next trial.
"""

from __future__ import annotations

import socket
import time
from typing import Callable, Protocol

from .protocol import MAX_LINE, PROTOCOL, Violation, check_request, decode, encode, refusal, reply


class DriverFault(Exception):
    """A request the driver refuses or fails: ``code`` is one of ``protocol.ERROR_CODES``."""

    def __init__(self, code: str, message: str):
        super().__init__(message)
        self.code = code


class Handler(Protocol):
    def hello(self) -> dict: ...
    def reset(self, req: dict) -> dict: ...
    def execute(self, req: dict) -> dict: ...
    def lift(self, req: dict) -> dict: ...


def answer(handler: Handler, line: bytes, greeted: bool,
           on_internal: Callable[[Exception], None] | None = None) -> tuple[dict, bool]:
    """The reply to one request line, and whether the connection has now shaken hands.
    Requests before ``hello`` are refused: the client must first see whom it talks to. An
    unexpected exception in the handler is an ``internal`` error: a bug in it must not take
    the driver down."""
    try:
        msg = decode(line, "request")
    except Violation as v:
        return refusal(None, "bad_request", v.rule), greeted
    rid = msg.get("id")
    try:
        kind = check_request(msg)
    except Violation as v:
        return refusal(rid if isinstance(rid, int) else None, "bad_request", str(v)), greeted
    if kind != "hello" and not greeted:
        return refusal(rid, "bad_request", f"'{kind}' before 'hello'; shake hands first"), greeted
    t0 = time.perf_counter()
    try:
        body = handler.hello() if kind == "hello" else getattr(handler, kind)(msg)
    except DriverFault as f:
        return refusal(rid, f.code, str(f)), greeted
    except Violation as v:
        return refusal(rid, "bad_request", str(v)), greeted
    except Exception as exc:
        if on_internal:
            on_internal(exc)
        return refusal(rid, "internal", f"{type(exc).__name__}: {exc}"), greeted
    body = {"protocol": PROTOCOL, **body} if kind == "hello" else body
    # the time spent working, so the client can tell it from the protocol's own overhead
    return reply(rid, {**body, "busy_seconds": time.perf_counter() - t0}), greeted or kind == "hello"


def serve_connection(conn: socket.socket, handler: Handler,
                     on_internal: Callable[[Exception], None] | None = None) -> None:
    """Answer requests on ``conn`` until the client closes it."""
    buffer, greeted = b"", False
    while True:
        try:
            chunk = conn.recv(1 << 20)
        except OSError:
            return
        if not chunk:
            return
        buffer += chunk
        if len(buffer) > MAX_LINE and b"\n" not in buffer:
            conn.sendall(encode(refusal(None, "bad_request", f"a line longer than {MAX_LINE} bytes")))
            return
        while b"\n" in buffer:
            line, _, buffer = buffer.partition(b"\n")
            out, greeted = answer(handler, line, greeted, on_internal)
            try:
                conn.sendall(encode(out))
            except OSError:
                return


def serve(listener: socket.socket, handler: Handler, on_connection: Callable[[str], None] | None = None,
          on_internal: Callable[[Exception], None] | None = None) -> None:
    """Serve connections in sequence, forever (stop the process to stop it)."""
    while True:
        conn, peer = listener.accept()
        if on_connection:
            on_connection(str(peer) or "unix socket")
        with conn:
            serve_connection(conn, handler, on_internal)
