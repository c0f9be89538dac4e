"""Editing an object.yaml's WRT list as text keeps what the user wrote."""

from __future__ import annotations

import pytest
import yaml

from rrg_cli.core.errors import ConfigError
from rrg_cli.core.wrt_yaml import edit_wrts, goal_contacts_lines, write_object_yaml

TEXT = """\
name: t  # a name
goal:
  x_tol: 0.01
  contacts:   # hand-written
    - {sensors: [f3_tip]}
wrts:
# the grasp
- name: goal
  kind: goal
  waypoints:
  - {xyz: [0, 0, 0.3]}
  - {xyz: [0, 0, 0.2]}
# an old touch
- name: old
  kind: info
  waypoints: [{xyz: [0, 0, 0.3]}, {xyz: [0, 0, 0.2]}]
# what follows the list
uncertainty: {}
"""
NEW = {"name": "info_s1", "kind": "info", "waypoints": [{"xyz": [0.0, 0.0, 0.3], "rpy": [3.1416, 0.0, 0.0]},
                                                       {"xyz": [0.0, -0.0, 0.2], "rpy": [3.1416, 0.0, 0.0]}],
       "spread": 0.0, "close": True, "open_angle": -0.3}


def test_remove_and_append_keep_comments_and_order():
    out = edit_wrts(TEXT, "t.yaml", [(NEW, "made here\nsecond line")], remove={"old"})
    data = yaml.safe_load(out)
    assert [w["name"] for w in data["wrts"]] == ["goal", "info_s1"]
    assert data["wrts"][1]["waypoints"][1]["xyz"] == [0.0, 0.0, 0.2]
    assert "# the grasp" in out and "# an old touch" not in out and "# what follows the list" in out
    assert "# made here\n# second line\n- name: info_s1" in out
    assert out.startswith("name: t  # a name\n")


def test_goal_contacts_are_replaced_under_goal():
    out = goal_contacts_lines(TEXT, [{"sensors": ["f1_tip"], "near": [0.0, 0.01, 0.1], "radius": 0.04}], "new")
    data = yaml.safe_load(out)
    assert data["goal"]["contacts"] == [{"sensors": ["f1_tip"], "near": [0.0, 0.01, 0.1], "radius": 0.04}]
    assert data["goal"]["x_tol"] == 0.01 and [w["name"] for w in data["wrts"]] == ["goal", "old"]


def test_a_flow_style_list_is_refused_in_one_sentence():
    with pytest.raises(ConfigError, match="field 'wrts' is not a block list"):
        edit_wrts("name: t\nwrts: [{name: goal, kind: goal}]\n", "t.yaml", [(NEW, "x")])


def test_a_rejected_write_leaves_the_file_and_no_backup(tmp_path):
    path = tmp_path / "object.yaml"
    path.write_text(TEXT)

    def refuse(tmp):
        raise ConfigError("bad")

    with pytest.raises(ConfigError):
        write_object_yaml(path, "garbage", refuse)
    assert path.read_text() == TEXT and not (tmp_path / "object.yaml.bak").exists()
    assert list(tmp_path.iterdir()) == [path]
    backup = write_object_yaml(path, TEXT + "# more\n", lambda tmp: None)
    assert backup.read_text() == TEXT and path.read_text().endswith("# more\n")
