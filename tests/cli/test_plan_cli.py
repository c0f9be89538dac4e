"""``rrg plan --json`` carries the issue's keys; ``rrg bench`` commands print figures."""

import json

import pytest
import yaml

from rrg_cli.cli.app import main

OBJ = {
    "name": "planbox",
    "mesh": {"recipe": {"kind": "box", "size": [0.05, 0.08, 0.12]}},
    "mass": 0.3, "friction": 0.5, "resting_pose": [0.0, 0.0, 0.0],
    "goal": {"x_tol": 0.015, "y_tol": 0.05, "theta_tol": 0.15},
    "wrts": [
        {"name": "goal", "kind": "goal", "open_angle": -0.3, "waypoints": [
            {"xyz": [0, 0, 0.40], "rpy": [3.1416, 0, 1.5708]}, {"xyz": [0, 0, 0.16], "rpy": [3.1416, 0, 1.5708]}]},
        {"name": "poke", "kind": "info", "close": False, "waypoints": [
            {"xyz": [-0.03, 0.07, 0.40], "rpy": [3.1416, 0, 0]}, {"xyz": [-0.03, 0.07, 0.12], "rpy": [3.1416, 0, 0]}]},
    ],
    "uncertainty": {
        "high": {"sigma": [0.02, 0.02, 0.2], "grid": {"shape": [15, 15, 9], "spacing": [0.01, 0.01, 0.1]}},
        "low": {"sigma": [0.01, 0.01, 0.05], "grid": {"shape": [15, 15, 9], "spacing": [0.0025, 0.0025, 0.01]}},
    },
}


def test_plan_json_keys_and_values(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("RRG_CACHE", str(tmp_path / "cache"))
    folder = tmp_path / "planbox"
    folder.mkdir()
    (folder / "object.yaml").write_text(yaml.safe_dump(OBJ))
    with pytest.raises(SystemExit) as exc:
        main(["plan", "--object", str(folder), "--horizon", "2", "--json"])
    assert exc.value.code == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("action", "values", "branches", "seconds", "horizon", "nodes"):
        assert key in out
    assert out["horizon"] == 2 and out["action"] in ("goal", "poke")
    assert set(out["values"]) == set(out["branches"]) == {"goal", "poke"}
    assert out["action"] == max(out["values"], key=out["values"].get)
    assert all(0 < sum(b) <= 1 + 1e-9 for b in out["branches"].values())
    assert out["nodes"] > len(out["values"])


def test_plan_rejects_a_bad_leaf(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["plan", "--object", "box", "--leaf", "variance"])
    assert exc.value.code == 2
    assert "--leaf 'variance'" in capsys.readouterr().err
