"""Test objects (recipe meshes) with simple WRTs, shared by the backend tests.

The hand model's open fingertips curl to ±1.1 cm of the palm centre (42° distal offset), so a
top-down grasp straddles a thin plate: F3 on one face, F1 and F2 on the other.
"""

import numpy as np

from rrg_cli.core.object_config import ObjectConfig

DOWN = [float(np.pi), 0.0, 0.0]  # palm +z pointing at the table, thumb F3 towards world -y
# palm +z along world +x, thumb F3 up, pitched 0.2 rad so F3's tip leads
PUSH = [float(np.pi / 2 + 0.2), 0.0, float(np.pi / 2)]
# palm +z along world +y (fingers reach across the path), thumb F3 up: moving along +x, the
# link sides lead
SIDE = [float(-np.pi / 2), 0.0, 0.0]


def box_config(**over) -> ObjectConfig:
    data = dict(
        name="testbox",
        mesh={"recipe": {"kind": "box", "size": [0.10, 0.004, 0.12]}},
        mass=0.15,
        friction=0.8,
        resting_pose=(0.0, 0.0, 0.0),
        goal={"x_tol": 0.015, "y_tol": 0.015, "theta_tol": 0.1,
              "contacts": [{"sensors": ["f3_tip", "f3_dist_pad", "f3_prox_pad"]},
                           {"sensors": ["f1_tip", "f1_dist_pad", "f1_prox_pad", "f2_tip", "f2_dist_pad", "f2_prox_pad"]}]},
        wrts=[
            {"name": "grasp", "kind": "goal", "spread": 0.0, "close": True,
             "waypoints": [{"xyz": [0.0, 0.0, 0.40], "rpy": DOWN}, {"xyz": [0.0, 0.0, 0.14], "rpy": DOWN}]},
            {"name": "touchdown", "kind": "info", "close": False,
             "waypoints": [{"xyz": [0.0, 0.0, 0.40], "rpy": DOWN}, {"xyz": [0.0, 0.0, 0.10], "rpy": DOWN}]},
            {"name": "sideswipe", "kind": "sweep", "close": False,
             "waypoints": [{"xyz": [0.0, -0.25, 0.12], "rpy": [float(np.pi / 2), 0.0, 0.0]},
                           {"xyz": [0.0, 0.15, 0.12], "rpy": [float(np.pi / 2), 0.0, 0.0]}]},
        ],
        uncertainty={
            "high": {"sigma": [0.02, 0.02, 0.1], "grid": {"shape": [7, 7, 5], "spacing": [0.01, 0.01, 0.05]}},
            "low": {"sigma": [0.01, 0.01, 0.05], "grid": {"shape": [7, 7, 5], "spacing": [0.005, 0.005, 0.025]}},
        },
    )
    data.update(over)
    return ObjectConfig(**data)


def block_config() -> ObjectConfig:
    """A wide block and a horizontal poke along +x at its -x face, thumb F3 up and tilted
    forward so that F3's fingertip touches first."""
    poke = {"name": "poke", "kind": "info", "close": False,
            "waypoints": [{"xyz": [-0.30, 0.0, 0.07], "rpy": PUSH}, {"xyz": [-0.08, 0.0, 0.07], "rpy": PUSH}]}
    return box_config(name="testblock", mesh={"recipe": {"kind": "box", "size": [0.06, 0.10, 0.12]}},
                      mass=0.5, wrts=[box_config().goal_wrt.model_dump(), poke])


def tower_config() -> ObjectConfig:
    """A tall light box and a side sweep that hits it with the sides of the fingers (unsensed)."""
    sweep = {"name": "shove", "kind": "sweep", "close": False,
             "waypoints": [{"xyz": [-0.25, -0.03, 0.15], "rpy": SIDE}, {"xyz": [0.15, -0.03, 0.15], "rpy": SIDE}]}
    return box_config(name="testtower", mesh={"recipe": {"kind": "box", "size": [0.04, 0.04, 0.26]}},
                      mass=0.05, wrts=[box_config().goal_wrt.model_dump(), sweep])
