"""Bad object YAML, meshes, planner/hand/robot configs: each through the installed ``rrg``.

A case is (id, how to build its input and arguments, words the error sentence must hold).
To add one, append to CASES; ``obj`` edits the tiny object (a dotted field path and a value,
``DELETE`` to drop it), ``obj_text`` writes raw YAML, ``mesh`` gives the object a mesh file,
``cfg`` edits a copy of configs/<file> in a copy of the project (RRG_ROOT; no option points
at those files).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import pytest
import yaml
from harness import DELETE, TINY, assert_error, assert_nothing_lost, copy_project, edited, rrg, snapshot, write_yaml

NAN, INF = float("nan"), float("inf")


@dataclass(frozen=True)
class Case:
    id: str
    make: Callable  # (world, case folder) -> (argv, extra env)
    needles: tuple

    def __repr__(self) -> str:
        return self.id


def obj(id, path, value, *needles, cmd="precompute"):
    def make(world, d):
        folder = d / "obj"
        write_yaml(folder / "object.yaml", edited(TINY, path, value))
        return [cmd, "--object", folder], {}
    return Case(id, make, ("object.yaml", *needles))


def obj_text(id, text, *needles):
    def make(world, d):
        (d / "obj").mkdir()
        (d / "obj" / "object.yaml").write_bytes(text if isinstance(text, bytes) else text.encode())
        return ["precompute", "--object", d / "obj"], {}
    return Case(id, make, ("object.yaml", *needles))


def mesh(id, name, content, *needles, file=None):
    """The tiny object with mesh.file = ``file or name``; ``content`` written at ``name``
    (relative to the object folder; bytes, or a callable writing the file)."""
    def make(world, d):
        folder = d / "deep" / "obj"  # '../../x' from here is this case's folder: outside the project
        write_yaml(folder / "object.yaml", edited(TINY, "mesh", {"file": file or name}))
        target = folder / name
        target.parent.mkdir(parents=True, exist_ok=True)
        content(target) if callable(content) else target.write_bytes(content)
        return ["precompute", "--object", folder], {}
    return Case(id, make, ("mesh.file", *needles))


PLAN = ["plan", "--object", "tiny", "--json"]


def cfg(id, file, path, value, *needles, args=PLAN):
    def make(world, d):
        root = copy_project(world.root, d / "proj")
        target = root / "configs" / file
        if path is None:
            target.unlink()
        else:
            write_yaml(target, edited(yaml.safe_load(target.read_text()), path, value))
        return args, {"RRG_ROOT": str(root)}
    return Case(id, make, (file, *needles))


def cfg_text(id, file, text, *needles):
    def make(world, d):
        root = copy_project(world.root, d / "proj")
        (root / "configs" / file).write_text(text)
        return PLAN, {"RRG_ROOT": str(root)}
    return Case(id, make, (file, *needles))


def _obj_file(text: str):
    return lambda p: p.write_text(text)


def _point_cloud(p: Path):
    p.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                 "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n")


def _outside(p: Path):
    """A valid mesh two folders above the object folder (outside it and the project)."""
    import trimesh
    trimesh.creation.box(extents=[0.05, 0.05, 0.1]).export(p)


GARBAGE = bytes(range(256)) * 12

CASES = [
    # --- object.yaml: syntax and schema ---------------------------------------------------
    obj_text("yaml-syntax", "name: [tiny\nmass: 1\n", "line", "YAML syntax"),
    obj_text("yaml-tab", "name: tiny\n\tmass: 1\n", "line"),
    obj_text("yaml-top-level-list", "- name\n- tiny\n", "mapping"),
    obj_text("yaml-empty", "", "mapping"),
    obj_text("yaml-not-utf8", "name: tiny\ndescription: caf\xe9\n".encode("latin-1"), "UTF-8"),
    obj_text("yaml-python-tag", "name: !!python/object:os.system ls\n", "line"),
    obj("unknown-field", "frictoin", 0.5, "frictoin", "unknown field", "spelling"),
    obj("missing-field", "goal", DELETE, "'goal'", "missing", "add it"),
    obj("mass-text", "mass", "heavy", "'mass'", "correct its value"),
    obj("mass-nan", "mass", NAN, "'mass'", "finite"),
    obj("mass-inf", "mass", INF, "'mass'", "finite"),
    obj("mass-negative", "mass", -1.0, "'mass'", "greater than 0"),
    obj("friction-inf", "friction", INF, "'friction'", "finite"),
    obj("friction-zero", "friction", 0.0, "'friction'", "greater than 0"),
    obj("waypoint-nan", "wrts.0.waypoints.1.xyz.2", NAN, "wrts.0.waypoints.1.xyz.2", "finite"),
    obj("waypoint-rpy-inf", "wrts.1.waypoints.0.rpy.0", -INF, "wrts.1.waypoints.0.rpy.0", "finite"),
    obj("waypoint-short", "wrts.0.waypoints.1.xyz", [0.0, 0.1], "wrts.0.waypoints.1.xyz"),
    obj("one-waypoint", "wrts.0.waypoints", [TINY["wrts"][0]["waypoints"][0]], "wrts.0.waypoints"),
    obj("spread-range", "wrts.0.spread", 4.0, "wrts.0.spread"),
    obj("open-angle-nan", "wrts.0.open_angle", NAN, "wrts.0.open_angle", "finite"),
    obj("wrt-kind", "wrts.0.kind", "grab", "wrts.0.kind"),
    obj("wrt-name-path", "wrts.1.name", "../../info", "wrts.1.name", "letters, digits"),
    obj("wrt-names-twice", "wrts.1.name", "goal", "unique"),
    obj("no-goal-wrt", "wrts.0.kind", "info", "kind 'goal'"),
    obj("reorient-no-rotation", "wrts.1.kind", "reorient", "rotation"),
    obj("name-dotdot", "name", "../../escape", "'name'", "letters, digits"),
    obj("name-slash", "name", "a/b", "'name'", "letters, digits"),
    obj("name-empty", "name", "", "'name'"),
    obj("sigma-negative", "uncertainty.high.sigma", [-0.02, 0.02, 0.2], "uncertainty.high.sigma", "positive"),
    obj("sigma-zero", "uncertainty.low.sigma.2", 0.0, "uncertainty.low.sigma", "positive"),
    obj("sigma-nan", "uncertainty.high.sigma.0", NAN, "uncertainty.high.sigma.0", "finite"),
    obj("spacing-negative", "uncertainty.high.grid.spacing.0", -0.01, "uncertainty.high.grid.spacing", "positive"),
    obj("spacing-inf", "uncertainty.high.grid.spacing.1", INF, "uncertainty.high.grid.spacing.1", "finite"),
    obj("grid-even", "uncertainty.high.grid.shape", [8, 7, 5], "uncertainty.high.grid.shape", "odd"),
    obj("grid-huge", "uncertainty.high.grid.shape", [2001, 2001, 25], "uncertainty.high.grid.shape",
        "too large for memory", "GB"),
    obj("grid-off-table", "uncertainty.high.grid.spacing", [0.2, 0.2, 0.1], "uncertainty.high.grid",
        "off the table"),
    obj("preset-missing", "uncertainty.low", DELETE, "'high' and 'low'"),
    obj("preset-extra-key", "uncertainty.high.spread", 1, "uncertainty.high.spread", "unknown field"),
    obj("resting-far", "resting_pose", [0.44, 0.59, 0.0], "resting_pose", "reach", "move the object"),
    obj("resting-off-table", "resting_pose", [1.5, 0.0, 0.0], "resting_pose", "off the table"),
    obj("resting-nan", "resting_pose.1", NAN, "resting_pose.1", "finite"),
    obj("goal-tol-zero", "goal.x_tol", 0.0, "goal.x_tol"),
    obj("goal-tol-nan", "goal.y_tol", NAN, "goal.y_tol", "finite"),
    obj("goal-contacts-empty", "goal.contacts", [{"sensors": []}], "goal.contacts.0.sensors"),
    obj("com-inf", "com", [0.0, INF, 0.1], "com.1", "finite"),
    obj("never-touches", "wrts.0.waypoints", [{"xyz": [0.6, 0, 0.40], "rpy": [3.1416, 0, 0]},
                                              {"xyz": [0.6, 0, 0.35], "rpy": [3.1416, 0, 0]}], "never touches"),
    # --- meshes ---------------------------------------------------------------------------
    obj("mesh-two-sources", "mesh.file", "x.stl", "mesh", "exactly one"),
    obj("recipe-kind", "mesh.recipe.kind", "blob", "mesh.recipe.kind", "use one of"),
    obj("recipe-size-negative", "mesh.recipe.size", [0.05, -0.08, 0.21], "mesh.recipe.size", "positive"),
    obj("recipe-size-nan", "mesh.recipe.size", [0.05, NAN, 0.21], "mesh.recipe.size", "not a number"),
    obj("recipe-mm", "mesh.recipe.size", [50, 80, 210], "mesh.recipe.size", "metres"),
    obj("mesh-scale-zero", "mesh.scale", 0.0, "mesh.scale"),
    obj("mesh-scale-inf", "mesh.scale", INF, "mesh.scale", "finite"),
    obj("mesh-up-axis", "mesh.up_axis", "up", "mesh.up_axis"),
    obj("mesh-units", "mesh.units", "cm", "mesh.units"),
    obj("mesh-rotation-both", "mesh.rotation", {"rpy_deg": [0, 0, 90], "quaternion": [0, 0, 0, 1]}, "mesh.rotation",
        "exactly one"),
    obj("mesh-quaternion-zero", "mesh.rotation", {"quaternion": [0, 0, 0, 0]}, "mesh.rotation", "zeros"),
    obj("mesh-axis-part", "mesh.axis", {"cylinder": 4}, "mesh.axis.cylinder", "part index from 0 to 0"),
    mesh("mesh-missing", "here.stl", lambda p: None, "not found", "missing.stl", file="missing.stl"),
    mesh("mesh-garbage-obj", "junk.obj", GARBAGE, "junk.obj", "re-export"),
    mesh("mesh-garbage-stl", "junk.stl", GARBAGE, "junk.stl", "re-export"),
    mesh("mesh-garbage-ply", "junk.ply", GARBAGE, "junk.ply", "re-export"),
    mesh("mesh-garbage-off", "junk.off", GARBAGE, "junk.off", "re-export"),
    mesh("mesh-empty-file", "empty.obj", b"", "empty.obj", "triangle"),
    mesh("mesh-point-cloud", "cloud.ply", _point_cloud, "cloud.ply", "triangle"),
    mesh("mesh-nan-vertices", "nan.obj", _obj_file("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), "nan.obj", "triangles"),
    mesh("mesh-degenerate", "flat.obj", _obj_file("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"), "flat.obj"),
    mesh("mesh-format", "model.fbx", b"Kaydara FBX Binary", "model.fbx", "convert it"),
    mesh("mesh-is-folder", "dir.stl/keep", b"", "dir.stl", "not found", file="dir.stl"),
    mesh("mesh-outside", "../../outside.stl", _outside, "outside the object's folder", "absolute path"),
    # --- configs/planner.yaml, hand.yaml, robot.yaml (a copy of the project) -------------
    cfg("planner-unknown", "planner.yaml", "search.horizn", 2, "search.horizn", "unknown field"),
    cfg("planner-p-bump", "planner.yaml", "transition.p_bump", 1.5, "transition.p_bump"),
    cfg("planner-sigma-nan", "planner.yaml", "transition.sigma_stay", NAN, "transition.sigma_stay", "finite"),
    cfg("planner-horizon-0", "planner.yaml", "search.horizon", 0, "search.horizon"),
    cfg("planner-leaf", "planner.yaml", "search.leaf", "value", "search.leaf"),
    cfg("planner-threads-0", "planner.yaml", "search.threads", 0, "search.threads"),
    cfg("planner-missing", "planner.yaml", None, None, "not found"),
    cfg_text("planner-syntax", "planner.yaml", "belief: {mls_radius_cells: 2\n", "line"),
    cfg("hand-sigma-negative", "hand.yaml", "sensors.tip.position_sigma", -0.005, "sensors.tip.position_sigma"),
    cfg("hand-length-nan", "hand.yaml", "links.proximal_length", NAN, "links.proximal_length", "finite"),
    cfg("hand-no-fingers", "hand.yaml", "fingers", [], "fingers"),
    cfg("hand-missing-sensors", "hand.yaml", "sensors", DELETE, "sensors", "missing"),
    cfg("robot-limits", "robot.yaml", "joints.0.lower", 3.0, "joints.0", "less than"),
    cfg("robot-dh-nan", "robot.yaml", "joints.2.d", NAN, "joints.2.d", "finite"),
    cfg("robot-table", "robot.yaml", "table.x", [0.45, -0.45], "table"),
    cfg("robot-home", "robot.yaml", "home.1", 5.0, "home[1]"),
    cfg("robot-six-joints", "robot.yaml", "joints.6", DELETE, "joints"),
    cfg("robot-base-inf", "robot.yaml", "base.xyz.2", INF, "base.xyz.2", "finite"),
    cfg("robot-dh-structure", "robot.yaml", "joints.1.alpha", 0.0, "joints", "DH"),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_config_is_one_clear_sentence(case, world, case_dir, unchanged):
    args, env = case.make(world, case_dir)
    mine = snapshot(case_dir)
    res = rrg(args, {**world.env, **env}, cwd=case_dir)
    assert_error(res, *case.needles)
    assert_nothing_lost(mine, snapshot(case_dir), (case_dir,))
    assert res.out == ""  # no result on stdout for a failure


def test_a_dotdot_name_writes_nothing_outside_the_cache(world, case_dir, unchanged):
    """The issue's case: name '../x' had written artifacts outside the cache folder. The
    ``unchanged`` fixture fails this test if any file appears outside the cache or this folder."""
    data = dict(TINY, name="..")
    folder = write_yaml(case_dir / "obj" / "object.yaml", data).parent
    assert_error(rrg(["precompute", "--object", folder], world.env, cwd=case_dir), "'name'")
    assert not list(Path(world.cache).parent.glob("*.h5"))
