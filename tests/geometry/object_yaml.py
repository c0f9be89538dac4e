"""An object.yaml around a given mesh block, for the mesh and placement tests."""

from rrg_cli.core.object_config import load_object

# everything of an object.yaml but its mesh
REST = """\
name: t
mass: 0.3
friction: 0.5
resting_pose: [0.0, 0.0, 0.0]
goal: {x_tol: 0.02, y_tol: 0.02}
wrts:
  - {name: goal, kind: goal, waypoints: [{xyz: [0, 0, 0.3]}, {xyz: [0, 0, 0.2]}]}
uncertainty:
  high: {sigma: [0.05, 0.05, 0.5236], grid: {shape: [31, 31, 25], spacing: [0.01, 0.01, 0.1]}}
  low:  {sigma: [0.01, 0.01, 0.0524], grid: {shape: [31, 31, 25], spacing: [0.0025, 0.0025, 0.01]}}
"""


def one_sentence(msg: str) -> bool:
    return "\n" not in msg and msg.endswith(".") and ". " not in msg.rstrip(".")


def write_object(folder, mesh_block: str):
    """Write an object.yaml with ``mesh_block`` as its mesh into ``folder`` and load it."""
    (folder / "object.yaml").write_text(mesh_block + REST)
    return load_object(folder)
