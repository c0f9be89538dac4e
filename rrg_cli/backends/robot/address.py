"""Where a driver listens: ``HOST:PORT`` (TCP) or ``unix:PATH`` (a Unix socket), parsed once
and turned into connected or listening sockets."""

from __future__ import annotations

import os
import socket
from dataclasses import dataclass

from ...core.errors import ConfigError


@dataclass(frozen=True)
class Address:
    """A TCP ``host``/``port`` or a Unix socket ``path`` (exactly one of the two kinds)."""

    host: str | None = None
    port: int | None = None
    path: str | None = None

    def __str__(self) -> str:
        return f"unix:{self.path}" if self.path is not None else f"{self.host}:{self.port}"


def parse_address(text: str, option: str = "--connect") -> Address:
    """``HOST:PORT`` or ``unix:PATH`` -> :class:`Address`; a bad one is a ConfigError naming ``option``."""
    text = (text or "").strip()
    if text.startswith("unix:"):
        path = text[len("unix:"):]
        if not path:
            raise ConfigError(f"{option} '{text}' has no socket path; write it like unix:/tmp/rrg-driver.sock.")
        return Address(path=path)
    host, sep, port = text.rpartition(":")
    host = host.strip("[]")  # [::1]:7000
    if not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ConfigError(f"{option} '{text}' is not HOST:PORT (port 0–65535) or unix:PATH; "
                          f"write it like 127.0.0.1:7000 or unix:/tmp/rrg-driver.sock.")
    return Address(host=host, port=int(port))


def connect(address: Address, timeout: float) -> socket.socket:
    """A socket connected to ``address`` (OSError if nothing answers within ``timeout`` s)."""
    if address.path is not None:
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        sock.settimeout(timeout)
        try:
            sock.connect(address.path)
        except BaseException:
            sock.close()
            raise
        return sock
    sock = socket.create_connection((address.host, address.port), timeout=timeout)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)  # small replies must not wait for Nagle
    return sock


def listen(address: Address) -> tuple[socket.socket, Address]:
    """A listening socket at ``address`` and the address it really has (port 0 -> a free port)."""
    if address.path is not None:
        if os.path.exists(address.path):  # a stale socket of a driver that died; a live one refuses below
            probe = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            try:
                probe.connect(address.path)
            except OSError:
                os.unlink(address.path)
            else:
                probe.close()
                raise ConfigError(f"--listen {address}: another driver is listening there; stop it or give another path.")
            finally:
                probe.close()
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            sock.bind(address.path)
        except OSError as exc:
            sock.close()
            raise ConfigError(f"--listen {address}: cannot bind ({exc.strerror}); give a writable path.") from None
        sock.listen(1)
        return sock, address
    family = socket.AF_INET6 if ":" in address.host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((address.host, address.port))
    except OSError as exc:
        sock.close()
        raise ConfigError(f"--listen {address}: cannot bind ({exc.strerror}); give a free port, or 0 for any.") from None
    sock.listen(1)
    return sock, Address(host=address.host, port=sock.getsockname()[1])
