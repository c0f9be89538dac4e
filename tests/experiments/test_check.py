"""``rrg check`` names, at once, every WRT that misses, cannot run, or starts inside the
object, and a set that leaves a goal dimension uninformed (§3.10.4)."""

from __future__ import annotations

import json

import pytest
import yaml

from rrg_cli.cli.app import main
from rrg_cli.core.object_config import load_object
from rrg_cli.experiments.check import check_object


def run_check(folder, capsys, *extra):
    with pytest.raises(SystemExit) as exc:
        main(["check", "--object", str(folder), "--json", *extra])
    captured = capsys.readouterr()
    return exc.value.code, json.loads(captured.out), captured.err


@pytest.fixture
def checked_box(small_box):
    """The small box with a good goal grasp, a WRT coming down 40 cm beside the box, one that
    climbs out of the arm's reach on its way, and one starting inside the box."""
    td = small_box.top_down

    def make(**kw):
        up_and_down = td("detour", "info", -0.04, 0.0, 0.15, 0.0)
        up_and_down["waypoints"].insert(1, {"xyz": [-0.04, 0.0, 1.60], "rpy": [3.1416, 0.0, 0.0]})
        inside = td("buried", "info", 0.0, 0.0, 0.15, 0.0)
        inside["waypoints"][0]["xyz"] = [0.0, 0.0, 0.06]
        return small_box("checkbox", size=(0.06, 0.10, 0.12), wrts=[
            td("goal", "goal", 0.0, 0.0, 0.15, 1.5708, open_angle=-0.3), td("astray", "info", 0.40, 0.0, 0.15, 0.0),
            up_and_down, inside], **kw)

    return make


def test_every_failing_wrt_is_named_with_its_check_and_fix(checked_box, capsys):
    code, out, err = run_check(checked_box(), capsys, "--no-pictures")
    assert code == 1 and not out["ok"]
    failed = {(f["wrt"], f["check"]) for f in out["failures"]}
    assert ("astray", "touch") in failed
    assert ("detour", "feasible") in failed
    assert ("buried", "start") in failed
    assert ("goal", "touch") not in failed and ("goal", "feasible") not in failed
    for f in out["failures"]:
        assert f["reason"] and f["fix"]
    detour = next(f for f in out["failures"] if f["wrt"] == "detour")
    assert "waypoint" in detour["reason"]
    # one sentence on stderr naming the object and the failed WRTs, no traceback
    assert "error:" in err and "astray" in err and "detour" in err and "Traceback" not in err


def test_a_round_object_leaves_theta_uninformed(checked_box, capsys):
    folder = checked_box()
    data = yaml.safe_load((folder / "object.yaml").read_text())
    data["mesh"] = {"recipe": {"kind": "cylinder", "radius": 0.03, "height": 0.12}}
    data["wrts"] = data["wrts"][:1]  # the goal grasp alone
    (folder / "object.yaml").write_text(yaml.safe_dump(data))
    report = check_object(load_object(folder))
    dims = {d.name: d for d in report.dimensions}
    assert not dims["theta"].informed and dims["x"].informed and dims["y"].informed
    assert [(f.wrt, f.check) for f in report.failures] == [(None, "information")]
    assert "theta" in report.failures[0].reason

    # with θ free in the goal (a symmetric object) the same set passes
    data["goal"]["theta_tol"] = None
    (folder / "object.yaml").write_text(yaml.safe_dump(data))
    assert check_object(load_object(folder)).ok


def test_a_good_object_passes_and_gets_a_picture_per_wrt(small_box, capsys, tmp_path):
    td = small_box.top_down
    # grasps across both pairs of faces pin x, y and θ
    folder = small_box("goodbox", size=(0.06, 0.06, 0.12), wrts=[
        td("goal", "goal", 0.0, 0.0, 0.15, 1.5708, open_angle=-0.3), td("across", "info", 0.0, 0.0, 0.15, 0.0,
                                                                       open_angle=-0.3)])
    code, out, _ = run_check(folder, capsys, "--pictures", str(tmp_path / "pics"))
    assert code == 0 and out["ok"] and out["failures"] == []
    assert out["goal"]["success"]
    pictures = [w["picture"] for w in out["wrts"]]
    assert all(p.endswith(".png") for p in pictures)
    assert all((tmp_path / "pics" / f"{n}.png").stat().st_size > 1000 for n in ("goal", "across"))


def test_an_unknown_preset_is_one_sentence(small_box, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["check", "--object", str(small_box("presetbox")), "--uncertainty", "medium", "--json"])
    captured = capsys.readouterr()
    assert exc.value.code != 0 and captured.out == ""
    assert "medium" in captured.err and "Traceback" not in captured.err
