"""The socket side of the robot backend: one connection to a driver, requests with ids,
a timeout per message, and a connection dropped between requests re-made.

What is sent and how replies are judged is :mod:`.protocol`'s; this module only moves lines.
A request whose reply never comes is not re-sent: the driver may have moved the arm, so
rrg cannot know the robot's state and ends the trial instead (:class:`DriverError`).
"""

from __future__ import annotations

import select
import socket
import time
from dataclasses import dataclass
from typing import Callable

from ...core.errors import DriverError
from ...core.link_config import LinkConfig
from .address import Address, connect
from .protocol import MAX_LINE, PROTOCOL, Violation, check_reply, decode, encode


class LinkTimeout(DriverError):
    """A reply did not come within its message's timeout."""


class LinkClosed(DriverError):
    """The driver closed the connection (or it broke) before its reply."""


@dataclass
class LinkStats:
    """Where a session's time went: ``roundtrip`` is request sent → reply read; ``busy`` the
    part the driver says it spent working (its replies' ``busy_seconds``); ``codec`` rrg's
    encoding and checking of the messages. The protocol's overhead is roundtrip − busy +
    codec: sockets and JSON on both sides."""

    messages: int = 0
    bytes_sent: int = 0
    bytes_received: int = 0
    roundtrip: float = 0.0
    busy: float = 0.0
    codec: float = 0.0
    reconnects: int = 0

    @property
    def overhead(self) -> float:
        return max(self.roundtrip - self.busy, 0.0) + self.codec

    def summary(self) -> dict:
        return {"messages": self.messages, "bytes_sent": self.bytes_sent, "bytes_received": self.bytes_received,
                "roundtrip_seconds": self.roundtrip, "driver_busy_seconds": self.busy, "codec_seconds": self.codec,
                "overhead_seconds": self.overhead, "reconnects": self.reconnects}


class Link:
    """A connection to the driver at ``address``. ``on_connect(link)`` runs after every
    (re)connection, before any other request: the handshake."""

    def __init__(self, address: Address, config: LinkConfig, on_connect: Callable[["Link"], None]):
        self.address, self.config, self.on_connect = address, config, on_connect
        self.stats = LinkStats()
        self._sock: socket.socket | None = None
        self._buffer = b""
        self._next_id = 1

    @property
    def next_id(self) -> int:
        """The id the next request will carry."""
        return self._next_id

    # --- connection ---------------------------------------------------------------------
    def open(self) -> None:
        """Connect (retrying as configured) and shake hands."""
        r = self.config.reconnect
        for attempt in range(r.attempts + 1):
            try:
                self._sock = connect(self.address, self.config.timeouts.connect)
                break
            except OSError as exc:
                if attempt == r.attempts:
                    raise DriverError(f"no robot driver answers at {self.address} ({exc.strerror or exc}); start one "
                                      f"(such as 'rrg driver serve --sim pybullet --listen {self.address}') or fix --connect.") from None
                time.sleep(r.wait)
        self._buffer = b""
        try:
            self.on_connect(self)
        except BaseException:  # a refused handshake leaves no connection open
            self.close()
            raise

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    def _dropped(self) -> bool:
        """Did the driver close the connection since the last reply? (Unasked-for bytes count as
        a drop too: the stream can no longer be trusted.)"""
        if self._sock is None:
            return True
        try:
            readable, _, _ = select.select([self._sock], [], [], 0)
        except (OSError, ValueError):
            return True
        return bool(readable) or bool(self._buffer)

    # --- requests -------------------------------------------------------------------------
    def request(self, kind: str, body: dict, context: str = "") -> dict:
        """Send request ``kind`` and return its checked reply (``{"error": ...}`` for a refusal).
        ``context`` ("WRT 'goal', step 2") makes error sentences say what was running."""
        if self._dropped():
            if self._sock is not None:  # between requests: nothing was lost yet, connect again
                self.close()
                self.stats.reconnects += 1
            self.open()
        return self.send(kind, body, context)

    def send(self, kind: str, body: dict, context: str = "") -> dict:
        """The request on the open connection, without reconnecting (the handshake uses it)."""
        what = f"'{kind}'" + (f" ({context})" if context else "")
        t0 = time.perf_counter()
        line = encode({"id": self._next_id, "type": kind, **body})
        self.stats.codec += time.perf_counter() - t0
        rid, raw = self.exchange(line, kind, what)
        t1 = time.perf_counter()
        try:
            msg = check_reply(kind, rid, decode(raw, kind))
        except Violation as v:
            self.close()  # a peer that broke the protocol once cannot be trusted with the next line
            raise DriverError(f"the robot driver at {self.address} broke {PROTOCOL} in its reply to {what}: "
                              f"{v.rule}; fix the driver ('rrg driver check {self.address}' tests every rule).") from None
        self.stats.codec += time.perf_counter() - t1
        busy = msg.get("busy_seconds")
        if isinstance(busy, (int, float)) and not isinstance(busy, bool) and busy >= 0:
            self.stats.busy += float(busy)
        return msg

    def exchange(self, line: bytes, kind: str, what: str) -> tuple[int, bytes]:
        """Send one encoded request ``line`` (its id is the next one) and read one reply line,
        within the timeout of message ``kind``. -> (the id used, the raw reply)."""
        rid, self._next_id = self._next_id, self._next_id + 1
        timeout = self.config.timeouts.of(kind)
        t0 = time.perf_counter()
        try:
            self._sock.sendall(line)
        except OSError as exc:
            self.close()
            raise LinkClosed(f"the robot driver at {self.address} dropped the connection as rrg sent {what} "
                             f"({exc.strerror or exc}); check the driver and run the trial again.") from None
        raw = self._read_line(what, timeout, t0)
        self.stats.roundtrip += time.perf_counter() - t0
        self.stats.messages += 1
        self.stats.bytes_sent += len(line)
        self.stats.bytes_received += len(raw) + 1
        return rid, raw

    def _read_line(self, what: str, timeout: float, t0: float) -> bytes:
        deadline = t0 + timeout
        while b"\n" not in self._buffer:
            left = deadline - time.perf_counter()
            if left <= 0:
                self.close()  # a late reply would answer the wrong request
                raise LinkTimeout(f"the robot driver at {self.address} did not answer {what} within {timeout:g} s "
                                  f"(configs/robot_link.yaml, timeouts); check the driver, or raise that timeout.")
            self._sock.settimeout(left)
            try:
                chunk = self._sock.recv(1 << 20)
            except socket.timeout:
                continue
            except OSError as exc:
                chunk, reason = b"", exc.strerror or str(exc)
            else:
                reason = "it closed the connection"
            if not chunk:
                self.close()
                raise LinkClosed(f"the robot driver at {self.address} went away while answering {what} ({reason}); "
                                  f"the robot's state is unknown, so the trial ends here: check the driver, then run "
                                  f"the trial again.")
            self._buffer += chunk
            if len(self._buffer) > MAX_LINE:
                self.close()
                raise DriverError(f"the robot driver at {self.address} sent more than {MAX_LINE >> 20} MB without a "
                                  f"newline in reply to {what}; fix the driver (one JSON object per line).")
        raw, _, self._buffer = self._buffer.partition(b"\n")
        return raw

