"""The robot backend: rrg's side of the wire protocol ``rrg-robot/1`` (docs/robot-protocol.md)
and the reference driver that serves it over a simulator.

``protocol`` (rules, framing) and ``wire`` (rrg values ↔ fields) hold no sockets; ``client``
moves lines over one connection; ``backend`` is the Backend protocol over the client;
``server`` is the driver's socket loop and ``sim_driver`` its handler over a simulator;
``check`` is the conformance test a lab runs against its own driver.
"""

from .address import Address, parse_address
from .backend import RobotBackend

__all__ = ["Address", "RobotBackend", "parse_address"]
