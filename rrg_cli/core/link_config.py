"""Schema of ``configs/robot_link.yaml``: how long rrg waits for a robot driver's replies and
how it re-makes a dropped connection (docs/robot-protocol.md)."""

from __future__ import annotations

from pathlib import Path

from pydantic import Field

from .configio import Strict, load_model, project_root


class LinkTimeouts(Strict):
    """Seconds a reply to each message may take before rrg gives up on it."""

    connect: float = Field(10.0, gt=0)
    hello: float = Field(10.0, gt=0)
    reset: float = Field(120.0, gt=0)
    execute: float = Field(300.0, gt=0)
    lift: float = Field(300.0, gt=0)

    def of(self, message: str) -> float:
        return float(getattr(self, message))

    def uniform(self, seconds: float) -> "LinkTimeouts":
        """Every timeout set to ``seconds`` (``rrg driver check --timeout``)."""
        return LinkTimeouts(**{k: seconds for k in LinkTimeouts.model_fields})


class Reconnect(Strict):
    attempts: int = Field(3, ge=0)
    wait: float = Field(1.0, ge=0)


class LinkConfig(Strict):
    timeouts: LinkTimeouts = LinkTimeouts()
    reconnect: Reconnect = Reconnect()
    path: str | None = Field(None, description="set by the loader")


def load_link(path: str | Path | None = None) -> LinkConfig:
    p = Path(path) if path else project_root() / "configs" / "robot_link.yaml"
    if not p.is_file() and path is None:  # the file is optional: the defaults above are its content
        return LinkConfig()
    return load_model(p, LinkConfig, path=str(p))
