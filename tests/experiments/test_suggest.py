"""``rrg wrts suggest`` (§3.10.4): grasps across the box's two parallel face pairs and none
across other faces, a sweep, ``--write`` that keeps the user's file and goal, bad input."""

from __future__ import annotations

import contextlib
import io
import json
import shutil

import numpy as np
import pytest
import yaml

from rrg_cli.cli.app import main
from rrg_cli.core.configio import project_root
from rrg_cli.core.object_config import load_object
from rrg_cli.experiments.check import check_object


def run(capsys, *args):
    with pytest.raises(SystemExit) as exc:
        main(["wrts", "suggest", *args])
    captured = capsys.readouterr()
    return exc.value.code, captured.out, captured.err


@pytest.fixture(scope="module")
def written_box(tmp_path_factory):
    """The shipped box copied aside, then ``suggest --count 4 --write --replace-info --json``
    on it (once for the module). -> (folder, original text, the JSON report)."""
    folder = tmp_path_factory.mktemp("suggest") / "box"
    shutil.copytree(project_root() / "objects" / "box", folder)
    original = (folder / "object.yaml").read_text()
    mp = pytest.MonkeyPatch()
    mp.setenv("RRG_CACHE", str(folder.parent / "cache"))
    out = io.StringIO()
    with pytest.raises(SystemExit) as exc, contextlib.redirect_stdout(out):
        main(["wrts", "suggest", "--object", str(folder), "--count", "4", "--write", "--replace-info", "--json"])
    assert exc.value.code == 0
    yield folder, original, json.loads(out.getvalue())
    mp.undo()


def test_grasps_go_across_both_parallel_face_pairs_and_no_others(written_box):
    _, _, report = written_box
    infos = [s for s in report["suggested"] if s["kind"] == "info"]
    assert infos and all(s["score"] > 0 and 0 < s["feasible_fraction"] <= 1 for s in infos)
    axes = set()
    for s in infos:
        a, b = (np.asarray(f["normal"]) for f in s["faces"])
        assert a @ b < -0.98  # antiparallel faces only
        axes.add(tuple(np.abs(np.round(a)).astype(int)))
    assert axes == {(1, 0, 0), (0, 1, 0)}  # the 5 cm and the 8 cm pair; 21 cm is beyond the hand
    assert [s["kind"] for s in report["suggested"]].count("sweep") == 1
    assert report["written"].endswith("object.yaml") and set(report["replaced"]) == {"info1", "sweep"}


def test_write_keeps_a_backup_and_the_goal_and_passes_check(written_box):
    folder, original, _ = written_box
    assert (folder / "object.yaml.bak").read_text() == original
    text = (folder / "object.yaml").read_text()
    before, after = yaml.safe_load(original), yaml.safe_load(text)
    assert after["wrts"][0] == before["wrts"][0]  # the goal WRT, untouched
    assert "# Top-down over the box's top" in text  # the user's comments stay
    assert "# Suggested by 'rrg wrts suggest'" in text
    names = [w["name"] for w in after["wrts"]]
    assert "info1" not in names and "sweep" not in names  # --replace-info dropped the hand-written ones
    kinds = [w["kind"] for w in after["wrts"]]
    assert kinds.count("info") >= 1 and kinds.count("sweep") == 1
    assert {k: v for k, v in after.items() if k != "wrts"} == {k: v for k, v in before.items() if k != "wrts"}
    assert check_object(load_object(folder)).ok


def test_bad_input_is_one_sentence_and_a_nonzero_exit(small_box, capsys):
    code, out, err = run(capsys, "--object", "no_such_object")
    assert code != 0 and out == "" and "Traceback" not in err and "unknown object 'no_such_object'" in err
    code, out, err = run(capsys, "--object", "box", "--goal-point", "0,0", "--goal-approach", "1,0,0")
    assert code != 0 and "--goal-point '0,0' is not three numbers" in err and err.count("\n") == 1
    code, out, err = run(capsys, "--object", "box", "--goal-point", "0,0,0.1")
    assert code != 0 and "add --goal-approach" in err
    # a 30 cm cube: no pair of faces the open hand spans
    folder = small_box("widebox", size=(0.3, 0.3, 0.1))
    before = (folder / "object.yaml").read_text()
    code, out, err = run(capsys, "--object", str(folder), "--write", "--json")
    assert code != 0 and out == "" and "field 'mesh': no pair of nearly parallel faces" in err
    assert err.count("\n") == 1 and (folder / "object.yaml").read_text() == before
    assert not (folder / "object.yaml.bak").exists()


def test_a_named_goal_grasp_replaces_the_goal_and_its_contacts(small_box, capsys):
    td = small_box.top_down
    folder = small_box("goalbox", size=(0.05, 0.08, 0.12), wrts=[td("goal", "goal", 0.03, 0.0, 0.16, 0.0)])
    code, out, err = run(capsys, "--object", str(folder), "--count", "1", "--goal-point", "0,0,0.09",
                         "--goal-approach", "0,0,-1", "--write", "--json")
    assert code == 0, err
    report = json.loads(out)
    (goal,) = [s for s in report["suggested"] if s["kind"] == "goal"]
    assert goal["name"] == "goal" and abs(goal["width"] - 0.05) < 1e-3  # across the 5 cm, the narrowest chord
    cfg = load_object(folder)
    assert [w.name for w in cfg.wrts if w.kind == "goal"] == ["goal"]
    assert cfg.goal_wrt.waypoints[-1].xyz[:2] == (0.0, 0.0)
    assert {tuple(c.sensors) for c in cfg.goal.contacts} >= {("f3_prox_pad", "f3_dist_pad", "f3_tip")}
    assert check_object(cfg).ok
